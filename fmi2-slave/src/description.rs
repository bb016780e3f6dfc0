//! The modelDescription.xml of a model, generated from its variable table, so the two
//! never drift apart. Safe Rust.

use crate::model::{Causality, Initial, ModelInfo, VarType, Variability, Variable};
use std::fmt::Write;
use std::path::Path;

/// Start values that a packaged FMU's `resources/start-values.json` gives some of its
/// parameters in place of the variable table's: what a design knows of its process (the
/// actuator's limits) becomes the FMU's own defaults. The model description says those
/// starts (`model_description_with`), its GUID is the hash of that description, and the
/// layer applies them right after the model is made and after every fmi2Reset, so the FMU
/// starts where its description says. The file is a JSON object of parameter names to
/// values: `{"limitOutput": true, "uMin": 0.0, "uMax": 36.0}`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StartOverrides {
    /// (index in the variable table, value as the table writes starts: Booleans 0/1).
    pub values: Vec<(usize, f64)>,
}

impl StartOverrides {
    /// The resource file's name.
    pub const FILE: &'static str = "start-values.json";

    /// Reads `resources/start-values.json` when the FMU has one (none: no overrides).
    pub fn read(info: &ModelInfo, resources: Option<&Path>) -> Result<StartOverrides, String> {
        let Some(dir) = resources else {
            return Ok(StartOverrides::default());
        };
        let path = dir.join(Self::FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => Self::parse(info, &text).map_err(|e| format!("resources/{}: {e}", Self::FILE)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(StartOverrides::default()),
            Err(e) => Err(format!("cannot read resources/{}: {e}", Self::FILE)),
        }
    }

    /// Checks every entry: a parameter of the table with a start, a value of its type within
    /// its min and max.
    pub fn parse(info: &ModelInfo, text: &str) -> Result<StartOverrides, String> {
        let map: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(text).map_err(|e| format!("not a JSON object of parameter names to values: {e}"))?;
        let mut values = Vec::new();
        for (name, value) in &map {
            let (i, v) = info
                .variables
                .iter()
                .enumerate()
                .find(|(_, v)| v.name == name)
                .ok_or_else(|| format!("{name:?} is not a variable of {}", info.model_identifier))?;
            if v.causality != Causality::Parameter || v.start.is_none() {
                return Err(format!("{name:?} is not a parameter with a start value"));
            }
            let x = match (v.ty, value) {
                (VarType::Real, serde_json::Value::Number(n)) => n.as_f64().filter(|x| x.is_finite()),
                (VarType::Integer, serde_json::Value::Number(n)) => {
                    n.as_i64().filter(|x| i32::try_from(*x).is_ok()).map(|x| x as f64)
                }
                (VarType::Boolean, serde_json::Value::Bool(b)) => Some(if *b { 1.0 } else { 0.0 }),
                _ => None,
            }
            .ok_or_else(|| format!("{name:?} = {value}: not a {:?} value", v.ty))?;
            if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
                return Err(format!("{name:?} = {value} is outside its range"));
            }
            values.push((i, x));
        }
        values.sort_by_key(|e| e.0);
        Ok(StartOverrides { values })
    }

    /// The start the description writes for the table's variable `i`.
    fn start(&self, i: usize, v: &Variable) -> Option<f64> {
        self.values.iter().find(|e| e.0 == i).map(|e| e.1).or(v.start)
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn number(v: f64, ty: VarType) -> String {
    match ty {
        VarType::Real => format!("{v:?}"),
        VarType::Integer => format!("{}", v as i64),
        VarType::Boolean => (if v != 0.0 { "true" } else { "false" }).to_string(),
    }
}

/// The model's GUID: a 128-bit FNV-1a hash of its model description written with an empty
/// GUID, so any change of the variable table (or of anything else the description says)
/// gives another GUID, and an FMU whose binary and modelDescription.xml come from different
/// tables is refused at fmi2Instantiate. (A name for a version, not a security measure.)
pub fn guid(info: &ModelInfo) -> String {
    guid_with(info, &StartOverrides::default())
}

/// The GUID of the model description with these start values (`StartOverrides`).
pub fn guid_with(info: &ModelInfo, starts: &StartOverrides) -> String {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013b;
    let h = write(info, "", starts)
        .bytes()
        .fold(OFFSET, |h, b| (h ^ b as u128).wrapping_mul(PRIME));
    let x = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

/// The model description, with the GUID derived from it (`guid`).
pub fn model_description(info: &ModelInfo) -> String {
    model_description_with(info, &StartOverrides::default())
}

/// The model description with these start values, and its GUID.
pub fn model_description_with(info: &ModelInfo, starts: &StartOverrides) -> String {
    write(info, &guid_with(info, starts), starts)
}

fn write(info: &ModelInfo, guid: &str, starts: &StartOverrides) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" version="{}" generationTool="{}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        escape(info.model_name),
        escape(guid),
        escape(info.description),
        escape(info.version),
        escape(info.generation_tool),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        escape(info.model_identifier)
    );
    if !info.units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in info.units {
            if !u.has_base() {
                let _ = writeln!(x, r#"    <Unit name="{}"/>"#, escape(u.name));
            } else {
                let _ = writeln!(x, r#"    <Unit name="{}">"#, escape(u.name));
                let mut base = String::new();
                for (attribute, exponent) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("K", u.k)] {
                    if exponent != 0 {
                        let _ = write!(base, r#" {attribute}="{exponent}""#);
                    }
                }
                if u.factor != 1.0 {
                    let _ = write!(base, r#" factor="{:?}""#, u.factor);
                }
                if u.offset != 0.0 {
                    let _ = write!(base, r#" offset="{:?}""#, u.offset);
                }
                let _ = writeln!(x, r#"      <BaseUnit{base}/>"#);
                let _ = writeln!(x, "    </Unit>");
            }
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    for (name, description) in info.log_categories {
        let _ = writeln!(
            x,
            r#"    <Category name="{}" description="{}"/>"#,
            escape(name),
            escape(description)
        );
    }
    let _ = writeln!(x, "  </LogCategories>");
    let (start, stop, step) = info.default_experiment;
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="{start:?}" stopTime="{stop:?}" stepSize="{step:?}"/>"#
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in info.variables.iter().enumerate() {
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        };
        let variability = match v.variability {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        };
        let mut attrs = format!(
            r#"name="{}" valueReference="{}" causality="{causality}" variability="{variability}""#,
            escape(v.name),
            v.vr
        );
        if let Some(initial) = v.initial {
            let _ = write!(
                attrs,
                r#" initial="{}""#,
                if initial == Initial::Exact {
                    "exact"
                } else {
                    "calculated"
                }
            );
        }
        if !v.description.is_empty() {
            let _ = write!(attrs, r#" description="{}""#, escape(v.description));
        }
        let _ = writeln!(x, "    <!-- index {} -->", i + 1);
        let _ = writeln!(x, "    <ScalarVariable {attrs}>");
        let tag = match v.ty {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        let mut t = String::new();
        if let Some(unit) = v.unit {
            let _ = write!(t, r#" unit="{}""#, escape(unit));
        }
        if let Some(min) = v.min {
            let _ = write!(t, r#" min="{}""#, number(min, v.ty));
        }
        if let Some(max) = v.max {
            let _ = write!(t, r#" max="{}""#, number(max, v.ty));
        }
        if let Some(start) = starts.start(i, v) {
            let _ = write!(t, r#" start="{}""#, number(start, v.ty));
        }
        let _ = writeln!(x, "      <{tag}{t}/>");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let index = |vr: u32, ty: VarType| {
        info.variables
            .iter()
            .position(|v| v.vr == vr && v.ty == ty)
            .map(|i| i + 1)
    };
    let inputs: Vec<usize> = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input)
        .map(|(i, _)| i + 1)
        .collect();
    let deps = |v: &crate::model::Variable| -> Vec<usize> {
        match v.depends_on {
            None => inputs.clone(),
            Some(vrs) => {
                let mut d: Vec<usize> = vrs
                    .iter()
                    .filter_map(|&vr| {
                        info.variables
                            .iter()
                            .position(|w| w.vr == vr && w.causality == Causality::Input)
                            .map(|i| i + 1)
                    })
                    .collect();
                d.sort_unstable();
                d
            }
        }
    };
    let outputs: Vec<&crate::model::Variable> = info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .collect();
    let _ = writeln!(x, "    <Outputs>");
    for v in &outputs {
        let d = deps(v);
        let list = d.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ");
        let kinds = d.iter().map(|_| "dependent").collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{list}" dependenciesKind="{kinds}"/>"#,
            index(v.vr, v.ty).expect("output is in the table")
        );
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for v in &outputs {
        // At initialization an output may depend on the inputs and on every parameter.
        let mut d = deps(v);
        d.extend(
            info.variables
                .iter()
                .enumerate()
                .filter(|(_, w)| w.causality == Causality::Parameter)
                .map(|(i, _)| i + 1),
        );
        d.sort_unstable();
        let list = d.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ");
        let kinds = d.iter().map(|_| "dependent").collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{list}" dependenciesKind="{kinds}"/>"#,
            index(v.vr, v.ty).expect("output is in the table")
        );
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}
