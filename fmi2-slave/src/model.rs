//! What a model provides to the FMI layer: its variable table and a small trait. Safe Rust.

use serde::{de::DeserializeOwned, Serialize};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

/// One scalar variable of the model description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// Start value (Integer and Boolean as whole numbers, Boolean 0 or 1).
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    /// For outputs: the value references of the inputs the output depends on directly
    /// (ModelStructure). `None` means all of them.
    pub depends_on: Option<&'static [u32]>,
}

impl Variable {
    /// A variable with no start, unit, range or description yet; outputs get
    /// `initial = calculated` and no dependency until `depends_on` says otherwise.
    pub const fn new(name: &'static str, vr: u32, ty: VarType, causality: Causality, variability: Variability) -> Self {
        let output = matches!(causality, Causality::Output);
        Variable {
            name,
            vr,
            ty,
            causality,
            variability,
            initial: if output { Some(Initial::Calculated) } else { None },
            start: None,
            unit: None,
            min: None,
            max: None,
            description: "",
            depends_on: None,
        }
    }

    /// A variable whose value reference `variables!` fills in.
    pub const fn named(name: &'static str, ty: VarType, causality: Causality, variability: Variability) -> Self {
        Self::new(name, u32::MAX, ty, causality, variability)
    }

    pub const fn with_vr(self, vr: u32) -> Self {
        Variable { vr, ..self }
    }

    pub const fn start(self, start: f64) -> Self {
        Variable {
            start: Some(start),
            ..self
        }
    }

    pub const fn unit(self, unit: &'static str) -> Self {
        Variable {
            unit: Some(unit),
            ..self
        }
    }

    pub const fn range(self, min: f64, max: f64) -> Self {
        Variable {
            min: Some(min),
            max: Some(max),
            ..self
        }
    }

    pub const fn describe(self, description: &'static str) -> Self {
        Variable { description, ..self }
    }

    pub const fn depends_on(self, inputs: &'static [u32]) -> Self {
        Variable {
            depends_on: Some(inputs),
            ..self
        }
    }

    /// Whether the layer lets an importer set it in the given phase.
    pub fn settable(&self, initialized: bool) -> bool {
        match (self.causality, self.variability) {
            (Causality::Input, _) => true,
            (Causality::Parameter, Variability::Tunable) => true,
            (Causality::Parameter, Variability::Fixed) => !initialized,
            _ => false,
        }
    }
}

/// A unit and its SI base units (FMI 2.0, 2.2.2): `value_SI = factor * value + offset`
/// in kg^kg m^m s^s K^k. Write `Unit { name: "L/s", m: 3, s: -1, factor: 1e-3, ..Unit::ONE }`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    /// Exponent of the kelvin.
    pub k: i32,
    pub factor: f64,
    pub offset: f64,
}

impl Unit {
    /// A dimensionless unit named "1", the base of the struct-update form.
    pub const ONE: Unit = Unit {
        name: "1",
        kg: 0,
        m: 0,
        s: 0,
        k: 0,
        factor: 1.0,
        offset: 0.0,
    };

    /// Whether the unit has a `<BaseUnit>` to write (not a plain dimensionless name).
    pub fn has_base(&self) -> bool {
        (self.kg, self.m, self.s, self.k) != (0, 0, 0, 0) || self.factor != 1.0 || self.offset != 0.0
    }
}

/// Everything the model description says about a model, and what the layer checks.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    /// The model description's `generationTool` (the exporting project, not this layer).
    pub generation_tool: &'static str,
    pub version: &'static str,
    pub variables: &'static [Variable],
    pub units: &'static [Unit],
    /// (name, description) of each log category.
    pub log_categories: &'static [(&'static str, &'static str)],
    /// (start, stop, step) of the DefaultExperiment.
    pub default_experiment: (f64, f64, f64),
}

/// Declares a model's variables once: each entry is the value reference's constant, its
/// number and the variable; the macro writes `mod <vr>` with the constants and the table
/// with every variable's value reference filled in. Start values are read back from the
/// table (the generated `start(vr)`), so a model's initial state is not written a second time.
#[macro_export]
macro_rules! variables {
    ($vis:vis const $table:ident in mod $vr:ident { $($name:ident = $num:literal => $decl:expr),* $(,)? }) => {
        /// The value references, as `variables!` declared them.
        $vis mod $vr {
            $(pub const $name: u32 = $num;)*
        }
        $vis const $table: &[$crate::Variable] = &[$($decl.with_vr($vr::$name)),*];

        /// The declared start of a variable (the table is the one place a start is written).
        #[allow(dead_code)]
        fn start(vr: u32) -> f64 {
            $crate::model::start_in($table, vr)
        }
    };
}

/// The declared start of the variable with value reference `vr` in `table` (a Boolean's as
/// 0/1). Panics when it has none: a model reads only starts its table declares, and its
/// crate's tests read every one.
pub fn start_in(table: &[Variable], vr: u32) -> f64 {
    table
        .iter()
        .find(|v| v.vr == vr && v.start.is_some())
        .and_then(|v| v.start)
        .unwrap_or_else(|| panic!("no start value for value reference {vr}"))
}

/// (value reference, type) -> variable in O(1): every get and set checks each value
/// reference, and a linear search of the table was a visible part of a master's step.
#[derive(Clone, Debug)]
pub struct VariableIndex {
    variables: &'static [Variable],
    /// By value reference: the variable's position for Real, Integer, Boolean (u16::MAX: none).
    table: Vec<[u16; 3]>,
}

impl VariableIndex {
    /// Value references above this are looked up by scanning (none in this project's models).
    const DENSE_LIMIT: u32 = 4096;

    pub fn new(info: &ModelInfo) -> VariableIndex {
        let size = info
            .variables
            .iter()
            .map(|v| v.vr + 1)
            .filter(|&n| n <= Self::DENSE_LIMIT)
            .max()
            .unwrap_or(0);
        let mut table = vec![[u16::MAX; 3]; size as usize];
        for (i, v) in info.variables.iter().enumerate() {
            if v.vr < size {
                table[v.vr as usize][v.ty as usize] = i as u16;
            }
        }
        VariableIndex {
            variables: info.variables,
            table,
        }
    }

    #[inline]
    pub fn get(&self, vr: u32, ty: VarType) -> Option<&'static Variable> {
        match self.table.get(vr as usize) {
            Some(slots) => self.variables.get(slots[ty as usize] as usize),
            None if vr >= Self::DENSE_LIMIT => self.variables.iter().find(|v| v.vr == vr && v.ty == ty),
            None => None,
        }
    }
}

/// Where the model finds what it needs at instantiation.
#[derive(Clone, Debug, PartialEq)]
pub struct InstantiateContext {
    pub instance_name: String,
    /// The FMU's `resources/` directory, if the importer gave a usable location.
    pub resources: Option<PathBuf>,
}

/// A message for the importer's logger, with one of the model's log categories.
#[derive(Clone, Debug, PartialEq)]
pub struct LogMessage {
    pub category: &'static str,
    pub warning: bool,
    pub text: String,
}

/// Why a model function did not simply succeed; each kind is an FMI status.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelError {
    /// The call did its work, and the importer should know something (fmi2Warning). Only
    /// for calls without a value to return (setters, exit_initialization, do_step, reset,
    /// set_state); a getter that would warn logs a warning message and returns its value.
    Warning(String),
    /// The call could not do what was asked and the instance is still usable (fmi2Discard):
    /// a step not completed, which the importer may stop at or retry.
    Discard(String),
    /// The call failed (fmi2Error).
    Error(String),
}

impl ModelError {
    pub fn message(&self) -> &str {
        match self {
            ModelError::Warning(m) | ModelError::Discard(m) | ModelError::Error(m) => m,
        }
    }
}

/// A plain message is an error.
impl From<String> for ModelError {
    fn from(message: String) -> Self {
        ModelError::Error(message)
    }
}

impl From<&str> for ModelError {
    fn from(message: &str) -> Self {
        ModelError::Error(message.to_string())
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

/// The result of a model function.
pub type ModelResult<T> = Result<T, ModelError>;

/// A co-simulation model behind the FMI layer. Value references have been checked against
/// the variable table before a getter or setter is called, and inputs are finite.
pub trait CoSimulation: Sized + Send + 'static {
    /// The model's whole dynamic state, for fmi2Get/SetFMUstate and serialization.
    type State: Clone + Serialize + DeserializeOwned + Send;

    fn info() -> &'static ModelInfo;

    fn instantiate(context: &InstantiateContext) -> ModelResult<Self>;

    fn get_real(&mut self, vr: u32) -> ModelResult<f64>;
    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult<()>;

    fn get_integer(&mut self, vr: u32) -> ModelResult<i32> {
        Err(format!("no Integer variable with value reference {vr}").into())
    }
    fn set_integer(&mut self, vr: u32, _value: i32) -> ModelResult<()> {
        Err(format!("no Integer variable with value reference {vr}").into())
    }
    fn get_boolean(&mut self, vr: u32) -> ModelResult<bool> {
        Err(format!("no Boolean variable with value reference {vr}").into())
    }
    fn set_boolean(&mut self, vr: u32, _value: bool) -> ModelResult<()> {
        Err(format!("no Boolean variable with value reference {vr}").into())
    }

    /// End of initialization: parameters are final, the model computes its initial outputs.
    fn exit_initialization(&mut self, start_time: f64) -> ModelResult<()>;

    /// Advances from `t` to `t + h` under the inputs held since they were last set.
    fn do_step(&mut self, t: f64, h: f64) -> ModelResult<()>;

    /// Back to the state right after instantiation.
    fn reset(&mut self) -> ModelResult<()>;

    fn state(&self) -> Self::State;
    fn set_state(&mut self, state: &Self::State) -> ModelResult<()>;

    /// Messages produced since the last call, for the logger.
    fn take_messages(&mut self) -> Vec<LogMessage> {
        Vec::new()
    }
}
