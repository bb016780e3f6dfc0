//! The master algorithm: fixed communication step, t_k = t0 + k·h.
//!
//! 1. Instantiate every FMU (file order), fmi2SetupExperiment(t0, stop), set the start values,
//!    fmi2EnterInitializationMode on all (FMPy's order).
//! 2. Apply the external signals at t0 and exchange the connections, then
//!    fmi2ExitInitializationMode on all.
//! 3. For k = 0..n: apply the external signals at t_k; exchange the connections in dependency
//!    order (a connection is exchanged after every connection that feeds an input its source
//!    output depends on directly, so a feedthrough such as the controller's u from y sees this
//!    step's y); record; fmi2DoStep(t_k, h) on every instance (file order).
//! 4. At t_n: signals, exchange, record; fmi2Terminate; free.
//!
//! A Discard, Error or Fatal from any call stops the run; the rows recorded so far are kept and
//! the reason names the instance, the function, the time and the status.

use crate::description::ValueType;
use crate::loader::{Instance, LogSink, Status};
use crate::signals::EventSignal;
use crate::system::{System, Value, VarRef};
use crate::MasterError;
use serde::Serialize;

#[derive(Clone, Debug, Serialize)]
pub struct StopReason {
    pub instance: String,
    pub function: String,
    pub time: f64,
    pub status: String,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} returned {} at t = {} s",
            self.instance, self.function, self.status, self.time
        )
    }
}

/// The recorded trajectories: `names[0]` is "time"; `data` is row-major.
#[derive(Clone, Debug)]
pub struct Trajectories {
    pub names: Vec<String>,
    /// Per column: an Integer or Boolean variable, written as a whole number (2, 0/1) as
    /// fmpy writes them, not as 2.0.
    pub whole: Vec<bool>,
    /// Per column: its unit (`System::unit_of`; "s" for time), None where nothing gives one.
    pub units: Vec<Option<String>>,
    pub data: Vec<f64>,
    pub stopped: Option<StopReason>,
    /// An FMU ended the simulation before the stop time (fmi2Discard, then
    /// fmi2Terminated): a clean end, with a last row at its last successful time.
    pub ended: Option<Ended>,
}

/// An FMU that ended the simulation early, as FMI 2.0 lets a slave do (4.2.3): its
/// fmi2DoStep answered fmi2Discard and fmi2GetBooleanStatus(fmi2Terminated) true.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Ended {
    pub instance: String,
    /// fmi2LastSuccessfulTime (the step's start where the FMU cannot say).
    pub time: f64,
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ended the simulation at t = {} s (fmi2Discard with fmi2Terminated; as fmpy does, the run ends \
             there with a last row)",
            self.instance, self.time
        )
    }
}

impl Trajectories {
    pub fn columns(&self) -> usize {
        self.names.len()
    }

    pub fn rows(&self) -> usize {
        self.data.len() / self.columns()
    }

    /// The unit of a column, where one is known.
    pub fn unit(&self, name: &str) -> Option<&str> {
        let c = self.names.iter().position(|n| n == name)?;
        self.units.get(c)?.as_deref()
    }

    /// Column name to unit, for the columns that have one.
    pub fn unit_map(&self) -> std::collections::BTreeMap<String, String> {
        self.names
            .iter()
            .zip(&self.units)
            .filter_map(|(n, u)| Some((n.clone(), u.clone()?)))
            .collect()
    }

    /// Whether a column holds an Integer or Boolean variable.
    pub fn is_whole(&self, name: &str) -> bool {
        self.names.iter().position(|n| n == name).is_some_and(|c| self.whole[c])
    }

    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.names.iter().position(|n| n == name)?;
        Some(self.data.chunks_exact(self.columns()).map(|r| r[c]).collect())
    }

    /// fmpy's result layout: a header of names, time first, one row per communication point.
    /// The names are quoted (they hold dots and may hold commas), the numbers are Rust's
    /// shortest round-trip form, unquoted.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<(), MasterError> {
        let csv_error = |e: csv::Error| MasterError::Io(format!("{}: {e}", path.display()));
        let mut header = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Always)
            .from_writer(Vec::with_capacity(self.data.len() * 12));
        header.write_record(&self.names).map_err(csv_error)?;
        let bytes = header
            .into_inner()
            .map_err(|e| MasterError::Io(format!("{}: {e}", path.display())))?;
        let mut rows = csv::WriterBuilder::new().from_writer(bytes);
        for row in self.data.chunks_exact(self.columns()) {
            rows.write_record(row.iter().zip(&self.whole).map(|(v, &whole)| {
                if whole && v.is_finite() {
                    format!("{}", *v as i64)
                } else {
                    format!("{v:?}")
                }
            }))
            .map_err(csv_error)?;
        }
        let bytes = rows
            .into_inner()
            .map_err(|e| MasterError::Io(format!("{}: {e}", path.display())))?;
        std::fs::write(path, bytes).map_err(|e| MasterError::Io(format!("{}: {e}", path.display())))
    }
}

/// What one run changes on top of the system file.
pub struct RunOptions {
    /// Start values applied after the file's (e.g. the controller type of `--compare`).
    pub overrides: Vec<(VarRef, Value)>,
    /// Event signals (the scenario), applied after the CSV input.
    pub events: Vec<EventSignal>,
    pub sink: LogSink,
    /// Told how many more steps are done, every few thousand steps and at the end (the
    /// application draws its own progress).
    pub progress: Option<Progress>,
}

/// A progress callback: the number of steps just completed.
pub type Progress = std::sync::Arc<dyn Fn(u64) + Send + Sync>;

/// A batch of values of one type moved to or from one instance in one call.
struct Batch {
    instance: usize,
    ty: ValueType,
    vrs: Vec<u32>,
    /// For gets and sets of connections: slots in the connection buffer; for records: columns.
    slots: Vec<usize>,
    real: Vec<f64>,
    int: Vec<i32>,
}

impl Batch {
    fn new(instance: usize, ty: ValueType) -> Batch {
        Batch {
            instance,
            ty,
            vrs: Vec::new(),
            slots: Vec::new(),
            real: Vec::new(),
            int: Vec::new(),
        }
    }

    fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
        self.real.push(0.0);
        self.int.push(0);
    }

    fn get(&mut self, instances: &mut [Instance]) -> Status {
        let inst = &mut instances[self.instance];
        match self.ty {
            ValueType::Real => inst.get_real(&self.vrs, &mut self.real),
            ValueType::Integer => inst.get_integer(&self.vrs, &mut self.int),
            _ => inst.get_boolean(&self.vrs, &mut self.int),
        }
    }

    fn set(&mut self, instances: &mut [Instance]) -> Status {
        let inst = &mut instances[self.instance];
        match self.ty {
            ValueType::Real => inst.set_real(&self.vrs, &self.real),
            ValueType::Integer => inst.set_integer(&self.vrs, &self.int),
            _ => inst.set_boolean(&self.vrs, &self.int),
        }
    }

    fn value(&self, i: usize) -> f64 {
        match self.ty {
            ValueType::Real => self.real[i],
            _ => self.int[i] as f64,
        }
    }

    fn store(&mut self, i: usize, v: f64) {
        match self.ty {
            ValueType::Real => self.real[i] = v,
            _ => self.int[i] = v.round() as i32,
        }
    }
}

fn group(items: impl IntoIterator<Item = (usize, ValueType, u32, usize)>) -> Vec<Batch> {
    let mut batches: Vec<Batch> = Vec::new();
    for (instance, ty, vr, slot) in items {
        match batches.iter_mut().find(|b| b.instance == instance && b.ty == ty) {
            Some(b) => b.push(vr, slot),
            None => {
                let mut b = Batch::new(instance, ty);
                b.push(vr, slot);
                batches.push(b);
            }
        }
    }
    batches
}

struct Level {
    gets: Vec<Batch>,
    sets: Vec<Batch>,
}

enum Source {
    Csv(usize),
    Events(usize),
}

struct Plan {
    levels: Vec<Level>,
    buffer: Vec<f64>,
    inputs: Vec<Batch>,
    input_sources: Vec<Source>,
    record: Vec<Batch>,
    /// (column, connection slot) of recorded connection sources.
    record_from_buffer: Vec<(usize, usize)>,
    /// By connection slot: the measurement noise its source's readers see.
    noise: Vec<Option<crate::system::Noise>>,
}

fn plan(system: &System, events: &[EventSignal]) -> Plan {
    let mut levels = Vec::new();
    let mut i = 0;
    while i < system.connections.len() {
        let level = system.levels[i];
        let mut j = i;
        while j < system.connections.len() && system.levels[j] == level {
            j += 1;
        }
        let range = i..j;
        let gets = group(range.clone().map(|c| {
            let v = system.connections[c].from;
            (v.instance, v.ty, v.vr, c)
        }));
        let sets = group(range.map(|c| {
            let v = system.connections[c].to;
            (v.instance, v.ty, v.vr, c)
        }));
        levels.push(Level { gets, sets });
        i = j;
    }
    // External inputs: the CSV's columns, then the event signals; a later source for the same
    // variable replaces an earlier one.
    let mut sources: Vec<(VarRef, Source)> = Vec::new();
    let csv_columns = system.csv_input.iter().flat_map(|csv| csv.columns.iter().enumerate());
    let all = csv_columns.map(|(c, col)| (col.target, Source::Csv(c))).chain(
        events
            .iter()
            .enumerate()
            .map(|(e, signal)| (signal.target, Source::Events(e))),
    );
    for (v, source) in all {
        match sources.iter_mut().find(|u| u.0 == v) {
            Some(u) => u.1 = source,
            None => sources.push((v, source)),
        }
    }
    // Each input batch's slots index `input_sources`.
    let inputs = group(
        sources
            .iter()
            .enumerate()
            .map(|(n, (v, _))| (v.instance, v.ty, v.vr, n)),
    );
    let input_sources = sources.into_iter().map(|u| u.1).collect();
    // A recorded output that is also a connection source was read in this step's exchange, and
    // nothing it depends on was set after that read (its feeders are exchanged before it), so
    // the value is still current: take it from the buffer instead of calling the FMU again.
    let mut record_from_buffer = Vec::new();
    let mut fetched = Vec::new();
    for (c, v) in system.record.iter().enumerate() {
        match system.connections.iter().position(|k| k.from == *v) {
            Some(slot) => record_from_buffer.push((c + 1, slot)),
            None => fetched.push((v.instance, v.ty, v.vr, c + 1)),
        }
    }
    let record = group(fetched);
    let noise = system
        .connections
        .iter()
        .map(|c| system.noise.iter().find(|n| n.source == c.from).copied())
        .collect();
    Plan {
        noise,
        levels,
        buffer: vec![0.0; system.connections.len()],
        inputs,
        input_sources,
        record,
        record_from_buffer,
    }
}

struct Runner<'a> {
    system: &'a System,
    instances: Vec<Instance>,
    plan: Plan,
    events: &'a [EventSignal],
    csv_cursor: usize,
    event_cursors: Vec<usize>,
}

impl Runner<'_> {
    fn check(&self, instance: usize, function: &str, time: f64, status: Status) -> Result<(), StopReason> {
        if status.is_ok() {
            Ok(())
        } else {
            Err(StopReason {
                instance: self.system.instances[instance].name.clone(),
                function: function.to_string(),
                time,
                status: status.name().to_string(),
            })
        }
    }

    fn apply_inputs(&mut self, k: usize, t: f64) -> Result<(), StopReason> {
        let tolerance = 1e-9 * self.system.step;
        let row = match &self.system.csv_input {
            Some(csv) => csv.row_at(t, tolerance, &mut self.csv_cursor),
            None => 0,
        };
        for b in 0..self.plan.inputs.len() {
            for i in 0..self.plan.inputs[b].vrs.len() {
                let value = match self.plan.input_sources[self.plan.inputs[b].slots[i]] {
                    Source::Csv(c) => self.system.csv_input.as_ref().expect("csv source").value(c, row, t),
                    Source::Events(e) => self.events[e].value_at(k, &mut self.event_cursors[e]),
                };
                self.plan.inputs[b].store(i, value);
            }
            let status = self.plan.inputs[b].set(&mut self.instances);
            let instance = self.plan.inputs[b].instance;
            self.check(instance, "fmi2Set (input signal)", t, status)?;
        }
        Ok(())
    }

    /// The connections at communication point k (time t). The buffer keeps the outputs as
    /// read (recorded noise-free); a noisy source's readers are set the value plus its noise.
    fn exchange(&mut self, k: usize, t: f64) -> Result<(), StopReason> {
        for l in 0..self.plan.levels.len() {
            for b in 0..self.plan.levels[l].gets.len() {
                let status = self.plan.levels[l].gets[b].get(&mut self.instances);
                self.check(self.plan.levels[l].gets[b].instance, "fmi2Get (connection)", t, status)?;
                let batch = &self.plan.levels[l].gets[b];
                for i in 0..batch.slots.len() {
                    self.plan.buffer[batch.slots[i]] = batch.value(i);
                }
            }
            for b in 0..self.plan.levels[l].sets.len() {
                let batch = &mut self.plan.levels[l].sets[b];
                for i in 0..batch.slots.len() {
                    let slot = batch.slots[i];
                    let noise = self.plan.noise[slot].map_or(0.0, |n| n.at(k));
                    batch.store(i, self.plan.buffer[slot] + noise);
                }
                let status = batch.set(&mut self.instances);
                let instance = batch.instance;
                self.check(instance, "fmi2Set (connection)", t, status)?;
            }
        }
        Ok(())
    }

    fn record(&mut self, t: f64, row: &mut [f64]) -> Result<(), StopReason> {
        row[0] = t;
        for &(column, slot) in &self.plan.record_from_buffer {
            row[column] = self.plan.buffer[slot];
        }
        for b in 0..self.plan.record.len() {
            let status = self.plan.record[b].get(&mut self.instances);
            self.check(self.plan.record[b].instance, "fmi2Get (record)", t, status)?;
            let batch = &self.plan.record[b];
            for i in 0..batch.slots.len() {
                row[batch.slots[i]] = batch.value(i);
            }
        }
        Ok(())
    }
}

/// Runs the system once. Errors before the first step (instantiation, start values,
/// initialization) are `MasterError`s; a failure while stepping ends the run early and is
/// reported in `Trajectories::stopped` with everything recorded up to it.
pub fn run(system: &System, options: RunOptions) -> Result<Trajectories, MasterError> {
    let mut names = vec!["time".to_string()];
    names.extend(system.record.iter().map(|&v| system.name_of(v)));
    let mut whole = vec![false];
    whole.extend(
        system
            .record
            .iter()
            .map(|v| matches!(v.ty, ValueType::Integer | ValueType::Boolean)),
    );
    let mut units = vec![Some("s".to_string())];
    units.extend(system.record.iter().map(|&v| system.unit_of(v)));
    let columns = names.len();
    let mut instances = Vec::with_capacity(system.instances.len());
    for spec in &system.instances {
        instances.push(spec.fmu.instantiate(&spec.name, spec.logging, options.sink.clone())?);
    }
    let init_error = |inst: &str, what: &str, status: Status| {
        MasterError::Init(format!(
            "{inst}: {what} returned {}; see the FMU's log messages above",
            status.name()
        ))
    };
    for (spec, inst) in system.instances.iter().zip(instances.iter_mut()) {
        let status = inst.setup_experiment(system.start, Some(system.stop));
        if !status.is_ok() {
            return Err(init_error(&spec.name, "fmi2SetupExperiment", status));
        }
    }
    let mut starts: Vec<(VarRef, Value)> = system.instances.iter().flat_map(|s| s.starts.iter().copied()).collect();
    starts.extend(options.overrides.iter().copied());
    for (v, value) in starts {
        let inst = &mut instances[v.instance];
        let status = match value {
            Value::Real(x) => inst.set_real(&[v.vr], &[x]),
            Value::Integer(x) => inst.set_integer(&[v.vr], &[x]),
            Value::Boolean(b) => inst.set_boolean(&[v.vr], &[b as i32]),
        };
        if !status.is_ok() {
            return Err(init_error(
                &system.instances[v.instance].name,
                &format!("setting the start value of {} to {value:?}", system.name_of(v)),
                status,
            ));
        }
    }
    for (spec, inst) in system.instances.iter().zip(instances.iter_mut()) {
        let status = inst.enter_initialization_mode();
        if !status.is_ok() {
            return Err(init_error(&spec.name, "fmi2EnterInitializationMode", status));
        }
    }
    let plan = plan(system, &options.events);
    let mut runner = Runner {
        system,
        instances,
        plan,
        events: &options.events,
        csv_cursor: 0,
        event_cursors: vec![0; options.events.len()],
    };
    let t0 = system.start;
    if let Err(reason) = runner.apply_inputs(0, t0).and_then(|_| runner.exchange(0, t0)) {
        return Err(MasterError::Init(format!("during initialization, {reason}")));
    }
    for (spec, inst) in system.instances.iter().zip(runner.instances.iter_mut()) {
        let status = inst.exit_initialization_mode();
        if !status.is_ok() {
            return Err(init_error(&spec.name, "fmi2ExitInitializationMode", status));
        }
    }
    let n = system.steps;
    // The rows that will be recorded: every record_every-th point, the last, and an FMU's
    // early end. Nothing when the system records no variable (`record = []`).
    let capacity = if system.record.is_empty() {
        0
    } else {
        n / system.record_every + 3
    };
    let mut data = vec![0.0; capacity * columns];
    let mut rows = 0;
    let mut stopped = None;
    let mut ended = None;
    const TICK: usize = 4096;
    let mut ticked = 0;
    for k in 0..=n {
        let t = system.time(k);
        let step = runner.apply_inputs(k, t).and_then(|_| runner.exchange(k, t));
        let step = step.and_then(|_| {
            if capacity > 0 && system.records(k) {
                let row = &mut data[rows * columns..(rows + 1) * columns];
                runner.record(t, row)?;
                rows += 1;
            }
            Ok(())
        });
        if let Err(reason) = step {
            stopped = Some(reason);
            break;
        }
        if k == n {
            break;
        }
        let h = system.step_at(k);
        let mut failed = None;
        for i in 0..runner.instances.len() {
            let status = runner.instances[i].do_step(t, h);
            if status == Status::Discard {
                if let Some(at) = runner.instances[i].terminated_at() {
                    ended = Some(Ended {
                        instance: system.instances[i].name.clone(),
                        time: at.unwrap_or(t),
                    });
                    break;
                }
            }
            if let Err(reason) = runner.check(i, "fmi2DoStep", t, status) {
                failed = Some(reason);
                break;
            }
        }
        if let Some(end) = &ended {
            // The values the FMU computed up to its end, at that time (fmpy's last row).
            if capacity > 0 {
                let row = &mut data[rows * columns..(rows + 1) * columns];
                match runner.record(end.time, row) {
                    Ok(()) => rows += 1,
                    Err(reason) => stopped = Some(reason),
                }
            }
            break;
        }
        if failed.is_some() {
            stopped = failed;
            break;
        }
        if k % TICK == TICK - 1 {
            if let Some(pb) = &options.progress {
                pb(TICK as u64);
                ticked += TICK;
            }
        }
    }
    if let Some(pb) = &options.progress {
        // The bar counts every run's n steps, also those a stopped run never took.
        pb((n - ticked) as u64);
    }
    if stopped.is_none() {
        for (spec, inst) in system.instances.iter().zip(runner.instances.iter_mut()) {
            let status = inst.terminate();
            if !status.is_ok() {
                stopped = Some(StopReason {
                    instance: spec.name.clone(),
                    function: "fmi2Terminate".into(),
                    time: system.time(n),
                    status: status.name().into(),
                });
            }
        }
    }
    data.truncate(rows * columns);
    Ok(Trajectories {
        names,
        whole,
        units,
        data,
        stopped,
        ended,
    })
}
