//! What the master needs from a model description: the variables and the output dependencies.

use fmi::fmi2::schema::{Causality, Fmi2ModelDescription, ScalarVariableElement, Variability};
use std::collections::HashMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl ValueType {
    pub fn name(self) -> &'static str {
        match self {
            ValueType::Real => "Real",
            ValueType::Integer => "Integer",
            ValueType::Boolean => "Boolean",
            ValueType::String => "String",
            ValueType::Enumeration => "Enumeration",
        }
    }
}

#[derive(Clone, Debug)]
pub struct VarInfo {
    pub name: String,
    pub vr: u32,
    pub ty: ValueType,
    pub causality: Causality,
    pub variability: Variability,
    /// For outputs: the indices (into `variables`) of the inputs it depends on directly.
    /// `None` for non-outputs. An output without a `dependencies` attribute depends on every input.
    pub depends_on: Option<Vec<usize>>,
    /// A Real's `unit`, its own or its declared type's (None: the description gives none).
    pub unit: Option<String>,
}

#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub model_name: String,
    pub variables: Vec<VarInfo>,
    by_name: HashMap<String, usize>,
}

impl ModelDescription {
    /// `xml` is the raw modelDescription.xml: the parsed schema folds an absent `dependencies`
    /// attribute (depends on all) and an empty one (depends on none) together, so the
    /// ModelStructure is read from the text.
    pub fn from_description(md: &Fmi2ModelDescription, xml: &str) -> Result<ModelDescription, String> {
        let mut variables: Vec<VarInfo> = md
            .model_variables
            .variables
            .iter()
            .map(|v| VarInfo {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: match v.elem {
                    ScalarVariableElement::Real(_) => ValueType::Real,
                    ScalarVariableElement::Integer(_) => ValueType::Integer,
                    ScalarVariableElement::Boolean(_) => ValueType::Boolean,
                    ScalarVariableElement::String => ValueType::String,
                    ScalarVariableElement::Enumeration => ValueType::Enumeration,
                },
                causality: v.causality.clone(),
                variability: v.variability.unwrap_or(Variability::Continuous),
                depends_on: None,
                unit: None,
            })
            .collect();
        for (i, unit) in variable_units(xml)?.into_iter().enumerate() {
            if let Some(v) = variables.get_mut(i) {
                v.unit = unit;
            }
        }
        let inputs: Vec<usize> = (0..variables.len())
            .filter(|&i| variables[i].causality == Causality::Input)
            .collect();
        for (index, deps) in output_dependencies(xml)? {
            let i = index.checked_sub(1).filter(|&i| i < variables.len()).ok_or_else(|| {
                format!(
                    "ModelStructure/Outputs names index {index}, but there are {} variables",
                    variables.len()
                )
            })?;
            variables[i].depends_on = Some(match deps {
                None => inputs.clone(),
                Some(list) => {
                    let mut known = Vec::new();
                    for d in list {
                        let j = d.checked_sub(1).filter(|&j| j < variables.len()).ok_or_else(|| {
                            format!("ModelStructure/Outputs: dependency index {d} does not name a variable")
                        })?;
                        // Only inputs matter for the exchange order (states and parameters do not).
                        if variables[j].causality == Causality::Input {
                            known.push(j);
                        }
                    }
                    known
                }
            });
        }
        for v in variables.iter_mut() {
            if v.causality == Causality::Output && v.depends_on.is_none() {
                // Not listed in ModelStructure (an invalid description): assume the worst.
                v.depends_on = Some(inputs.clone());
            }
        }
        let by_name = variables.iter().enumerate().map(|(i, v)| (v.name.clone(), i)).collect();
        Ok(ModelDescription {
            model_name: md.model_name.clone(),
            variables,
            by_name,
        })
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }
}

/// Each ScalarVariable's unit in document order: the `unit` of its `<Real>`, else that of
/// the `<SimpleType>` its `declaredType` names (FMI 2.0, 2.2.3 and 2.2.7).
fn variable_units(xml: &str) -> Result<Vec<Option<String>>, String> {
    let doc =
        roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml is not well-formed XML: {e}"))?;
    let type_units: HashMap<&str, &str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("SimpleType"))
        .filter_map(|t| {
            let real = t.children().find(|c| c.has_tag_name("Real"))?;
            Some((t.attribute("name")?, real.attribute("unit")?))
        })
        .collect();
    let Some(variables) = doc.descendants().find(|n| n.has_tag_name("ModelVariables")) else {
        return Ok(Vec::new());
    };
    Ok(variables
        .children()
        .filter(|n| n.has_tag_name("ScalarVariable"))
        .map(|v| {
            let real = v.children().find(|c| c.has_tag_name("Real"))?;
            real.attribute("unit")
                .or_else(|| real.attribute("declaredType").and_then(|t| type_units.get(t).copied()))
                .filter(|u| !u.is_empty())
                .map(str::to_string)
        })
        .collect())
}

/// One `<Unknown>` of `<Outputs>`: its 1-based index, and its dependencies (None when the
/// attribute is absent, which means "all").
type OutputUnknown = (usize, Option<Vec<usize>>);

fn output_dependencies(xml: &str) -> Result<Vec<OutputUnknown>, String> {
    // A real XML parser: comments, CDATA, entities and attribute order are the parser's
    // business, not a text search's.
    let doc =
        roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml is not well-formed XML: {e}"))?;
    let structure = doc
        .descendants()
        .find(|n| n.has_tag_name("ModelStructure"))
        .ok_or("modelDescription.xml has no <ModelStructure>")?;
    let Some(outputs) = structure.children().find(|n| n.has_tag_name("Outputs")) else {
        return Ok(Vec::new());
    };
    outputs
        .children()
        .filter(|n| n.has_tag_name("Unknown"))
        .map(|unknown| {
            let index = unknown
                .attribute("index")
                .ok_or("an <Unknown> in <Outputs> has no index")?
                .parse::<usize>()
                .map_err(|_| "an <Unknown> index is not a number".to_string())?;
            let deps = match unknown.attribute("dependencies") {
                None => None,
                Some(list) => Some(
                    list.split_whitespace()
                        .map(|d| d.parse::<usize>().map_err(|_| format!("bad dependency index {d:?}")))
                        .collect::<Result<Vec<_>, _>>()?,
                ),
            };
            Ok((index, deps))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absent_and_empty_dependencies_differ() {
        let xml = r#"<ModelStructure><Outputs>
            <Unknown index="3"/>
            <Unknown index='4' dependencies=""/>
            <Unknown index="5" dependencies="1 2" dependenciesKind="dependent dependent"/>
          </Outputs><InitialUnknowns><Unknown index="9"/></InitialUnknowns></ModelStructure>"#;
        let deps = output_dependencies(xml).unwrap();
        assert_eq!(deps, vec![(3, None), (4, Some(vec![])), (5, Some(vec![1, 2]))]);
    }

    #[test]
    fn comments_entities_and_a_commented_out_structure_are_read_as_xml() {
        // A text search took the commented-out block for the real one and stopped at the
        // ">" inside the attribute value.
        let xml = r#"<fmiModelDescription>
          <!-- <ModelStructure><Outputs><Unknown index="7"/></Outputs></ModelStructure> -->
          <ModelStructure>
            <Outputs>
              <!-- y depends on u -->
              <Unknown dependencies="1&#x20;2" index="3" description="a &gt; b"/>
            </Outputs>
          </ModelStructure></fmiModelDescription>"#;
        assert_eq!(output_dependencies(xml).unwrap(), vec![(3, Some(vec![1, 2]))]);
    }

    #[test]
    fn a_unit_is_the_reals_own_or_its_declared_types() {
        let xml = r#"<fmiModelDescription>
          <TypeDefinitions><SimpleType name="Temperature"><Real unit="K"/></SimpleType></TypeDefinitions>
          <ModelVariables>
            <ScalarVariable name="a" valueReference="0"><Real unit="s"/></ScalarVariable>
            <ScalarVariable name="b" valueReference="1"><Real declaredType="Temperature"/></ScalarVariable>
            <ScalarVariable name="c" valueReference="2"><Real declaredType="Temperature" unit="degC"/></ScalarVariable>
            <ScalarVariable name="d" valueReference="3"><Integer/></ScalarVariable>
            <ScalarVariable name="e" valueReference="4"><Real/></ScalarVariable>
          </ModelVariables></fmiModelDescription>"#;
        let units = variable_units(xml).unwrap();
        let expected = [Some("s"), Some("K"), Some("degC"), None, None];
        assert_eq!(units, expected.map(|u| u.map(str::to_string)).to_vec());
        assert!(output_dependencies("<a><b></a>")
            .unwrap_err()
            .contains("not well-formed"));
    }
}
