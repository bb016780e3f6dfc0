//! The system file (TOML): FMUs, start values, connections, signals, what to record.
//!
//! ```toml
//! record = ["controller.r", "plant.y", "controller.u"]   # before any [table]
//!
//! [experiment]
//! start = 0.0
//! stop = 600.0
//! step = 0.05
//!
//! [[fmu]]
//! name = "plant"
//! path = "../dist/TestBenchPlant.fmu"    # relative to this file
//! start = { switchMode = 1 }
//!
//! [[connection]]
//! from = "plant.y"
//! to = "controller.y"
//!
//! [noise]                                 # optional: measurement noise on outputs, as
//! "plant.y" = { sd = 0.01, seed = 1 }     # their connections see them (recorded: noise-free)
//!
//! [input]                                 # optional: signals in fmpy's input CSV layout
//! csv = "input.csv"                       # columns: time, then instance.variable names
//!
//! [scenario]                              # an application's own tables (here, fopid's
//! [compare]                               # scenario, comparison and metrics), named by
//! [metrics]                               # the application when it loads the file
//! ```

use crate::description::{ModelDescription, ValueType};
use crate::loader::Fmu;
use crate::MasterError;
use fmi::fmi2::schema::{Causality, Variability};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The file as written. Keys other than these are the application's tables
/// (`System::load`'s `extensions`); any other key is an error.
#[derive(Debug, Deserialize)]
pub struct SystemFile {
    pub experiment: Experiment,
    /// None: every output (fmpy's default); `record = []`: nothing.
    #[serde(default)]
    pub record: Option<Vec<String>>,
    #[serde(rename = "fmu")]
    pub fmus: Vec<FmuEntry>,
    #[serde(default, rename = "connection")]
    pub connections: Vec<ConnectionEntry>,
    pub input: Option<InputEntry>,
    /// `"instance.variable" = { sd, seed }`: white Gaussian measurement noise added to a Real
    /// output where its connections read it.
    #[serde(default)]
    pub noise: std::collections::BTreeMap<String, NoiseEntry>,
    /// `"instance.variable" = "unit"`: units the model descriptions do not give (a generic
    /// controller FMU in a user's process), or that replace theirs, for the plots' axes and
    /// the units written beside the CSV.
    #[serde(default)]
    pub units: std::collections::BTreeMap<String, String>,
    #[serde(flatten)]
    pub extensions: toml::Table,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    #[serde(default)]
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// Record every this many seconds (a multiple of `step`; fmpy's `output_interval`),
    /// and the last row. Default: every step.
    #[serde(default)]
    pub output_interval: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuEntry {
    pub name: String,
    pub path: PathBuf,
    #[serde(default)]
    pub start: toml::Table,
    /// Turns the FMU's debug logging on (all categories).
    #[serde(default)]
    pub logging: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConnectionEntry {
    pub from: String,
    pub to: String,
}

/// Measurement noise on one output: standard deviation (in the output's unit) and seed.
#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct NoiseEntry {
    pub sd: f64,
    #[serde(default)]
    pub seed: u64,
}

/// Noise on a connection source, resolved.
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    pub source: VarRef,
    pub sd: f64,
    pub seed: u64,
}

impl Noise {
    /// The noise at communication point k: a function of (seed, source, k) only, so every
    /// connection from the source sees the same value, and a run reproduces bit for bit.
    pub fn at(&self, k: usize) -> f64 {
        let key = self.seed ^ ((self.source.instance as u64) << 48) ^ ((self.source.vr as u64) << 20);
        let u1 = unit_interval(splitmix(
            key.wrapping_add((2 * k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)),
        ));
        let u2 = unit_interval(splitmix(
            key.wrapping_add((2 * k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)),
        ));
        self.sd * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// SplitMix64's output function: a counter-based generator (no state to carry between steps).
fn splitmix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// (0, 1]: never 0, so its logarithm is finite.
fn unit_interval(bits: u64) -> f64 {
    ((bits >> 11) as f64 + 1.0) / (1u64 << 53) as f64
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputEntry {
    pub csv: PathBuf,
}

/// A variable of one instance, resolved against its model description.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VarRef {
    pub instance: usize,
    pub index: usize,
    pub vr: u32,
    pub ty: ValueType,
}

#[derive(Clone, Copy, Debug)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

pub struct InstanceSpec {
    pub name: String,
    pub fmu: Arc<Fmu>,
    pub starts: Vec<(VarRef, Value)>,
    pub logging: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct Connection {
    pub from: VarRef,
    pub to: VarRef,
}

/// The most communication steps a run takes (its trajectories are kept in memory).
pub const MAX_STEPS: f64 = 1e9;

/// A system ready to run: everything named in the file is resolved and type-checked.
pub struct System {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// Communication steps to the stop time, the last `last_step` long: shorter than `step`
    /// when stop - start is no whole number of steps (as fmpy and OMSimulator do).
    pub steps: usize,
    pub last_step: f64,
    /// Rows are recorded at every `record_every`-th communication point and at the last.
    pub record_every: usize,
    pub instances: Vec<InstanceSpec>,
    /// Sorted so that every connection comes after those feeding the inputs its source output
    /// depends on directly (see `order_connections`).
    pub connections: Vec<Connection>,
    pub levels: Vec<usize>,
    pub record: Vec<VarRef>,
    pub csv_input: Option<crate::signals::CsvInput>,
    /// The file's `[units]`, resolved (see `unit_of`).
    pub units: HashMap<VarRef, String>,
    /// The file's `[noise]`, resolved: each source a Real output feeding a connection.
    pub noise: Vec<Noise>,
    /// The application's tables of the file, by name, unresolved.
    pub extensions: toml::Table,
}

fn config(msg: impl Into<String>) -> MasterError {
    MasterError::Config(msg.into())
}

impl System {
    /// The k-th communication point: `start + k step`, and the stop time itself at the end
    /// of a shortened last step.
    pub fn time(&self, k: usize) -> f64 {
        if k == self.steps && self.last_step != self.step {
            self.stop
        } else {
            self.start + k as f64 * self.step
        }
    }

    /// The length of the communication step from point k.
    pub fn step_at(&self, k: usize) -> f64 {
        if k + 1 == self.steps {
            self.last_step
        } else {
            self.step
        }
    }

    /// Whether the row of point k is recorded.
    pub fn records(&self, k: usize) -> bool {
        k.is_multiple_of(self.record_every) || k == self.steps
    }

    /// Loads and resolves a system file; `extensions` names the tables the application
    /// reads itself (kept in `System::extensions`), any other unknown key is an error.
    pub fn load(path: &Path, extensions: &[&str]) -> Result<System, MasterError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| config(format!("cannot read the system file {}: {e}", path.display())))?;
        let file: SystemFile =
            toml::from_str(&text).map_err(|e| config(format!("{}: {}", path.display(), e.to_string().trim_end())))?;
        if let Some(key) = file.extensions.keys().find(|k| !extensions.contains(&k.as_str())) {
            let mut known = vec!["record", "experiment", "fmu", "connection", "input"];
            known.extend(extensions);
            return Err(config(format!(
                "{}: unknown key `{key}`, expected one of {}",
                path.display(),
                known.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
            )));
        }
        let base = path.parent().unwrap_or(Path::new("."));
        Self::resolve(file, base)
    }

    pub fn resolve(file: SystemFile, base: &Path) -> Result<System, MasterError> {
        let Experiment {
            start,
            stop,
            step,
            output_interval,
        } = file.experiment;
        if !(step.is_finite() && step > 0.0) {
            return Err(config(format!(
                "[experiment] step = {step}: the communication step must be > 0"
            )));
        }
        if !(start.is_finite() && stop.is_finite() && stop > start) {
            return Err(config(format!(
                "[experiment] needs finite start < stop (got start = {start}, stop = {stop})"
            )));
        }
        let exact = (stop - start) / step;
        let whole = (exact - exact.round()).abs() <= 1e-9 * exact.max(1.0);
        // Off the step grid, the last step is shortened to end at the stop time.
        let steps = if whole {
            exact.round() as usize
        } else {
            exact.ceil() as usize
        };
        let last_step = if whole {
            step
        } else {
            stop - (start + (steps - 1) as f64 * step)
        };
        if steps as f64 > MAX_STEPS {
            return Err(config(format!(
                "[experiment] (stop - start) / step = {exact:e} steps, more than {MAX_STEPS:e}: choose a longer step"
            )));
        }
        let record_every = match output_interval {
            None => 1,
            Some(interval) => {
                let m = interval / step;
                if !(interval.is_finite() && m >= 1.0 - 1e-9 && (m - m.round()).abs() <= 1e-9 * m) {
                    return Err(config(format!(
                        "[experiment] output_interval = {interval}: it must be a whole multiple of step = {step}"
                    )));
                }
                m.round() as usize
            }
        };
        if file.fmus.is_empty() {
            return Err(config("the system has no [[fmu]]"));
        }
        let mut loaded: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
        let mut instances = Vec::new();
        let mut names: HashMap<String, usize> = HashMap::new();
        for entry in &file.fmus {
            if entry.name.is_empty() || entry.name.contains('.') {
                return Err(config(format!(
                    "instance name {:?} must be non-empty and contain no '.'",
                    entry.name
                )));
            }
            if names.insert(entry.name.clone(), instances.len()).is_some() {
                return Err(config(format!("two [[fmu]] entries are named {:?}", entry.name)));
            }
            let fmu_path = base.join(&entry.path);
            let key = std::fs::canonicalize(&fmu_path).unwrap_or(fmu_path.clone());
            let fmu = match loaded.get(&key) {
                Some(f) => Arc::clone(f),
                None => {
                    let f = Fmu::load(&fmu_path)?;
                    loaded.insert(key, Arc::clone(&f));
                    f
                }
            };
            if fmu.once_per_process && instances.iter().any(|i: &InstanceSpec| Arc::ptr_eq(&i.fmu, &fmu)) {
                return Err(config(format!(
                    "{} declares canBeInstantiatedOnlyOncePerProcess, so it cannot have a second instance ({:?})",
                    fmu_path.display(),
                    entry.name
                )));
            }
            instances.push(InstanceSpec {
                name: entry.name.clone(),
                fmu,
                starts: Vec::new(),
                logging: entry.logging,
            });
        }
        let lookup =
            |full: &str, what: &str| -> Result<VarRef, MasterError> { resolve_name(full, what, &names, &instances) };
        let mut starts: Vec<Vec<(VarRef, Value)>> = vec![Vec::new(); instances.len()];
        for (i, entry) in file.fmus.iter().enumerate() {
            for (name, value) in &entry.start {
                let var = lookup(&format!("{}.{}", entry.name, name), "start value")?;
                let info = &instances[i].fmu.info.variables[var.index];
                if info.variability == Variability::Constant || info.causality == Causality::Output {
                    return Err(config(format!(
                        "start value for {}.{name}: it is a {:?} {:?} variable, which cannot be set",
                        entry.name, info.variability, info.causality
                    )));
                }
                let value = toml_value(value, var.ty)
                    .map_err(|e| config(format!("start value for {}.{name}: {e}", entry.name)))?;
                starts[i].push((var, value));
            }
        }
        let mut connections = Vec::new();
        for c in &file.connections {
            let from = lookup(&c.from, "connection source")?;
            let to = lookup(&c.to, "connection target")?;
            let fi = &instances[from.instance].fmu.info.variables[from.index];
            let ti = &instances[to.instance].fmu.info.variables[to.index];
            if fi.causality != Causality::Output {
                return Err(config(format!(
                    "connection {} -> {}: {} is not an output (causality {:?})",
                    c.from, c.to, c.from, fi.causality
                )));
            }
            if ti.causality != Causality::Input {
                return Err(config(format!(
                    "connection {} -> {}: {} is not an input (causality {:?})",
                    c.from, c.to, c.to, ti.causality
                )));
            }
            if fi.ty != ti.ty || !matches!(fi.ty, ValueType::Real | ValueType::Integer | ValueType::Boolean) {
                return Err(config(format!(
                    "connection {} -> {}: type mismatch, {} is {} but {} is {}; connect variables of the same \
                     type (Real, Integer or Boolean)",
                    c.from,
                    c.to,
                    c.from,
                    fi.ty.name(),
                    c.to,
                    ti.ty.name()
                )));
            }
            if connections.iter().any(|k: &Connection| k.to == to) {
                return Err(config(format!("{} is the target of more than one connection", c.to)));
            }
            connections.push(Connection { from, to });
        }
        let (connections, levels) = order_connections(&connections, &instances)?;
        let mut noise = Vec::new();
        for (name, entry) in &file.noise {
            let source = lookup(name, "noise source")?;
            if source.ty != ValueType::Real || !connections.iter().any(|c| c.from == source) {
                return Err(config(format!(
                    "[noise] {name}: noise is added where connections read an output; {name} must be a Real \
                     output that is the source of a connection"
                )));
            }
            if !(entry.sd.is_finite() && entry.sd >= 0.0) {
                return Err(config(format!(
                    "[noise] {name}: sd = {} must be finite and >= 0",
                    entry.sd
                )));
            }
            noise.push(Noise {
                source,
                sd: entry.sd,
                seed: entry.seed,
            });
        }
        let mut record = Vec::new();
        for name in file.record.iter().flatten() {
            let v = lookup(name, "recorded variable")?;
            if !matches!(v.ty, ValueType::Real | ValueType::Integer | ValueType::Boolean) {
                return Err(config(format!(
                    "{name} is a {} variable; only Real, Integer, Boolean are recorded",
                    v.ty.name()
                )));
            }
            record.push(v);
        }
        if file.record.is_none() {
            // Default: every output, as fmpy records outputs by default.
            for (i, inst) in instances.iter().enumerate() {
                for (j, v) in inst.fmu.info.variables.iter().enumerate() {
                    if v.causality == Causality::Output
                        && matches!(v.ty, ValueType::Real | ValueType::Integer | ValueType::Boolean)
                    {
                        record.push(VarRef {
                            instance: i,
                            index: j,
                            vr: v.vr,
                            ty: v.ty,
                        });
                    }
                }
            }
        }
        let csv_input = match &file.input {
            None => None,
            Some(entry) => Some(crate::signals::CsvInput::load(
                &base.join(&entry.csv),
                &|n| lookup(n, "input column"),
                &instances,
            )?),
        };
        if let Some(csv) = &csv_input {
            for c in &csv.columns {
                not_connected(
                    &connections,
                    c.target,
                    &full_name(c.target, &instances),
                    "the input file",
                )?;
            }
        }
        let mut units = HashMap::new();
        for (name, unit) in &file.units {
            units.insert(lookup(name, "variable in [units]")?, unit.clone());
        }
        for (inst, s) in instances.iter_mut().zip(starts) {
            inst.starts = s;
        }
        Ok(System {
            start,
            stop,
            step,
            steps,
            last_step,
            record_every,
            instances,
            connections,
            levels,
            record,
            csv_input,
            units,
            noise,
            extensions: file.extensions,
        })
    }

    pub fn resolve_name(&self, full: &str) -> Result<VarRef, MasterError> {
        self.lookup(full, "variable")
    }

    /// Resolves `instance.variable`; `what` says in the error what the name was for.
    pub fn lookup(&self, full: &str, what: &str) -> Result<VarRef, MasterError> {
        let names: HashMap<String, usize> = self
            .instances
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.clone(), i))
            .collect();
        resolve_name(full, what, &names, &self.instances)
    }

    /// A start value an application sets on top of the file's (`instance.variable` and a
    /// TOML value), checked as the file's `start` tables are: the variable exists, can be
    /// set, and the value has its type.
    pub fn start_value(&self, full: &str, value: &toml::Value, what: &str) -> Result<(VarRef, Value), MasterError> {
        let var = self.lookup(full, what)?;
        let info = &self.instances[var.instance].fmu.info.variables[var.index];
        if info.variability == Variability::Constant || info.causality == Causality::Output {
            return Err(config(format!(
                "{what} {full}: it is a {:?} {:?} variable, which cannot be set",
                info.variability, info.causality
            )));
        }
        let value = toml_value(value, var.ty).map_err(|e| config(format!("{what} {full}: {e}")))?;
        Ok((var, value))
    }

    pub fn is_input(&self, v: VarRef) -> bool {
        self.instances[v.instance].fmu.info.variables[v.index].causality == Causality::Input
    }

    /// Refuses a second driver of an input that a connection drives already.
    pub fn check_not_connected(&self, v: VarRef, name: &str, by: &str) -> Result<(), MasterError> {
        not_connected(&self.connections, v, name, by)
    }

    pub fn name_of(&self, v: VarRef) -> String {
        full_name(v, &self.instances)
    }

    /// The unit of a variable: the file's `[units]`, else its model description's.
    pub fn unit_of(&self, v: VarRef) -> Option<String> {
        self.units
            .get(&v)
            .cloned()
            .or_else(|| self.instances[v.instance].fmu.info.variables[v.index].unit.clone())
    }
}

/// An input has one driver: a connection, or a signal `by`, not both.
fn not_connected(connections: &[Connection], v: VarRef, name: &str, by: &str) -> Result<(), MasterError> {
    if connections.iter().any(|c| c.to == v) {
        return Err(config(format!(
            "{name} is set both by a connection and by {by}; keep one"
        )));
    }
    Ok(())
}

/// `instance.variable`, as the system file and the CSV header write it.
fn full_name(v: VarRef, instances: &[InstanceSpec]) -> String {
    format!(
        "{}.{}",
        instances[v.instance].name, instances[v.instance].fmu.info.variables[v.index].name
    )
}

fn resolve_name(
    full: &str,
    what: &str,
    names: &HashMap<String, usize>,
    instances: &[InstanceSpec],
) -> Result<VarRef, MasterError> {
    let Some((inst, var)) = full.split_once('.') else {
        return Err(config(format!(
            "{what} {full:?}: write it as instance.variable, e.g. plant.y"
        )));
    };
    let Some(&i) = names.get(inst) else {
        let mut known: Vec<&str> = names.keys().map(|s| s.as_str()).collect();
        known.sort();
        return Err(config(format!(
            "{what} {full:?}: no instance {inst:?}{} (instances: {})",
            did_you_mean(inst, known.iter().copied()),
            known.join(", ")
        )));
    };
    let info: &ModelDescription = &instances[i].fmu.info;
    let Some(j) = info.index(var) else {
        return Err(config(format!(
            "{what} {full:?}: {} ({}) has no variable {var:?}{}",
            inst,
            info.model_name,
            did_you_mean(var, info.variables.iter().map(|v| v.name.as_str()))
        )));
    };
    let v = &info.variables[j];
    Ok(VarRef {
        instance: i,
        index: j,
        vr: v.vr,
        ty: v.ty,
    })
}

/// "; did you mean X?" for the candidate closest to `name` (Damerau-Levenshtein, so a
/// transposition is one edit, ignoring case), when it is within a third of the name's
/// length (at least one edit); empty otherwise. The one suggestion function of the master.
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let lower = name.to_lowercase();
    let best = candidates
        .map(|c| (strsim::damerau_levenshtein(&lower, &c.to_lowercase()), c))
        .min_by_key(|&(d, c)| (d, c.len()));
    match best {
        Some((d, c)) if d <= (name.chars().count() / 3).max(1) => format!("; did you mean {c:?}?"),
        _ => String::new(),
    }
}

fn toml_value(value: &toml::Value, ty: ValueType) -> Result<Value, String> {
    match (ty, value) {
        (ValueType::Real, toml::Value::Float(x)) => Ok(Value::Real(*x)),
        (ValueType::Real, toml::Value::Integer(x)) => Ok(Value::Real(*x as f64)),
        (ValueType::Integer, toml::Value::Integer(x)) => i32::try_from(*x)
            .map(Value::Integer)
            .map_err(|_| format!("{x} does not fit a 32-bit Integer")),
        (ValueType::Boolean, toml::Value::Boolean(b)) => Ok(Value::Boolean(*b)),
        (ValueType::Boolean, toml::Value::Integer(x)) => Err(format!(
            "type mismatch: the variable is Boolean but the value is the integer {x}: write true or false"
        )),
        (ty, v) => Err(format!(
            "type mismatch: the variable is {} but the value is {} ({v})",
            ty.name(),
            v.type_str()
        )),
    }
}

/// Orders connections so that each is exchanged after every connection feeding an input that
/// its source output depends on directly (ModelStructure); returns the order and each
/// connection's level. A cycle through direct feedthroughs is an algebraic loop.
fn order_connections(
    connections: &[Connection],
    instances: &[InstanceSpec],
) -> Result<(Vec<Connection>, Vec<usize>), MasterError> {
    let n = connections.len();
    // feeders[c] = connections whose target is an input that c's source output depends on.
    let feeders: Vec<Vec<usize>> = connections
        .iter()
        .map(|c| {
            let deps = instances[c.from.instance].fmu.info.variables[c.from.index]
                .depends_on
                .clone()
                .unwrap_or_default();
            (0..n)
                .filter(|&d| connections[d].to.instance == c.from.instance && deps.contains(&connections[d].to.index))
                .collect()
        })
        .collect();
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Active,
        Done,
    }
    let mut mark = vec![Mark::New; n];
    let mut level = vec![0usize; n];
    let mut order = Vec::with_capacity(n);
    fn visit(
        c: usize,
        feeders: &[Vec<usize>],
        mark: &mut [Mark],
        level: &mut [usize],
        order: &mut Vec<usize>,
        stack: &mut Vec<usize>,
    ) -> Result<(), Vec<usize>> {
        match mark[c] {
            Mark::Done => return Ok(()),
            Mark::Active => {
                let from = stack.iter().position(|&s| s == c).unwrap_or(0);
                return Err(stack[from..].to_vec());
            }
            Mark::New => {}
        }
        mark[c] = Mark::Active;
        stack.push(c);
        let mut l = 0;
        for &f in &feeders[c] {
            visit(f, feeders, mark, level, order, stack)?;
            l = l.max(level[f] + 1);
        }
        stack.pop();
        mark[c] = Mark::Done;
        level[c] = l;
        order.push(c);
        Ok(())
    }
    for c in 0..n {
        let mut stack = Vec::new();
        if let Err(cycle) = visit(c, &feeders, &mut mark, &mut level, &mut order, &mut stack) {
            let path: Vec<String> = cycle
                .iter()
                .map(|&k| {
                    format!(
                        "{} -> {}",
                        full_name(connections[k].from, instances),
                        full_name(connections[k].to, instances)
                    )
                })
                .collect();
            return Err(config(format!(
                "algebraic loop: {} closes a loop of direct feedthroughs (each output depends directly on the \
                 input before it, per the ModelStructure). This master does not iterate algebraic loops; break \
                 the loop with a component that has no direct feedthrough",
                path.join(", ")
            )));
        }
    }
    order.sort_by_key(|&c| (level[c], c));
    Ok((
        order.iter().map(|&c| connections[c]).collect(),
        order.iter().map(|&c| level[c]).collect(),
    ))
}

#[cfg(test)]
mod extension_tests {
    use super::*;

    #[test]
    fn application_tables_pass_only_when_named() {
        let dir = std::env::temp_dir().join(format!("fmi-master-ext-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("system.toml");
        std::fs::write(
            &path,
            "[experiment]\nstop = 1.0\nstep = 0.1\n[[fmu]]\nname = \"a\"\npath = \"missing.fmu\"\n[colour]\nhue = 3\n",
        )
        .unwrap();
        let err = System::load(&path, &[]).err().expect("an unknown table").to_string();
        assert!(err.contains("unknown key `colour`") && err.contains("`input`"), "{err}");
        // Named by the application, the table passes; the next error is the missing FMU.
        let err = System::load(&path, &["colour"])
            .err()
            .expect("a missing FMU")
            .to_string();
        assert!(err.contains("missing.fmu"), "{err}");
        assert!(!err.contains("colour"), "{err}");
    }
}
