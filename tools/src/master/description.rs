//! What the master needs from a model description: the variables and the output dependencies.

use fmi::fmi2::schema::{Causality, Fmi2ModelDescription, ScalarVariableElement, Variability};
use std::collections::HashMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

#[derive(Clone, Debug)]
pub struct VarInfo {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// For outputs: the indices (into `variables`) of the inputs it depends on directly.
    /// `None` for non-outputs. An output without a `dependencies` attribute depends on every input.
    pub depends_on: Option<Vec<usize>>,
}

#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub model_name: String,
    pub variables: Vec<VarInfo>,
    by_name: HashMap<String, usize>,
}

impl ModelInfo {
    /// `xml` is the raw modelDescription.xml: the parsed schema folds an absent `dependencies`
    /// attribute (depends on all) and an empty one (depends on none) together, so the
    /// ModelStructure is read from the text.
    pub fn from_description(md: &Fmi2ModelDescription, xml: &str) -> Result<ModelInfo, String> {
        let mut variables: Vec<VarInfo> = md
            .model_variables
            .variables
            .iter()
            .map(|v| VarInfo {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: match v.elem {
                    ScalarVariableElement::Real(_) => VarType::Real,
                    ScalarVariableElement::Integer(_) => VarType::Integer,
                    ScalarVariableElement::Boolean(_) => VarType::Boolean,
                    ScalarVariableElement::String => VarType::String,
                    ScalarVariableElement::Enumeration => VarType::Enumeration,
                },
                causality: v.causality.clone(),
                variability: v.variability.unwrap_or(Variability::Continuous),
                depends_on: None,
            })
            .collect();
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
        Ok(ModelInfo {
            model_name: md.model_name.clone(),
            variables,
            by_name,
        })
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }
}

/// One `<Unknown>` of `<Outputs>`: its 1-based index, and its dependencies (None when the
/// attribute is absent, which means "all").
type OutputUnknown = (usize, Option<Vec<usize>>);

fn output_dependencies(xml: &str) -> Result<Vec<OutputUnknown>, String> {
    let Some(start) = xml.find("<ModelStructure") else {
        return Err("modelDescription.xml has no <ModelStructure>".into());
    };
    let structure = &xml[start..];
    let end = structure.find("</ModelStructure>").unwrap_or(structure.len());
    let structure = &structure[..end];
    let Some(outputs_start) = structure.find("<Outputs") else {
        return Ok(Vec::new());
    };
    let outputs = &structure[outputs_start..];
    if outputs[..outputs.find('>').unwrap_or(0)].ends_with('/') {
        return Ok(Vec::new());
    }
    let outputs = &outputs[..outputs.find("</Outputs>").ok_or("<Outputs> is not closed")?];
    let mut result = Vec::new();
    let mut rest = outputs;
    while let Some(p) = rest.find("<Unknown") {
        let tag = &rest[p + "<Unknown".len()..];
        let close = tag.find('>').ok_or("an <Unknown> tag is not closed")?;
        let attrs = parse_attributes(&tag[..close])?;
        let index = attrs
            .get("index")
            .ok_or("an <Unknown> in <Outputs> has no index")?
            .parse::<usize>()
            .map_err(|_| "an <Unknown> index is not a number".to_string())?;
        let deps = match attrs.get("dependencies") {
            None => None,
            Some(list) => Some(
                list.split_whitespace()
                    .map(|d| d.parse::<usize>().map_err(|_| format!("bad dependency index {d:?}")))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        result.push((index, deps));
        rest = &tag[close..];
    }
    Ok(result)
}

fn parse_attributes(s: &str) -> Result<HashMap<String, String>, String> {
    let mut attrs = HashMap::new();
    let mut rest = s.trim_start();
    while !rest.is_empty() && !rest.starts_with('/') {
        let eq = rest.find('=').ok_or_else(|| format!("malformed attributes {s:?}"))?;
        let key = rest[..eq].trim().to_string();
        let after = rest[eq + 1..].trim_start();
        let quote = after
            .chars()
            .next()
            .ok_or_else(|| format!("malformed attributes {s:?}"))?;
        if quote != '"' && quote != '\'' {
            return Err(format!("malformed attributes {s:?}"));
        }
        let value_end = after[1..]
            .find(quote)
            .ok_or_else(|| format!("malformed attributes {s:?}"))?;
        attrs.insert(key, after[1..1 + value_end].to_string());
        rest = after[value_end + 2..].trim_start();
    }
    Ok(attrs)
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
}
