//! The paper's tables of a system file, read by `fopid simulate` on top of the general
//! master: `[scenario]` (the random set-point and plant switching), `[process-scenario]` (a
//! real process's moving operating point, disturbances and set-points), `[compare]` (the
//! parameter `--compare pid,fopid` sets, and the fixed PID's start values) and `[metrics]`
//! (the loop's signals).

use super::process_scenario::{ProcessRealization, ProcessScenarioConfig};
use super::scenario::{Realization, ScenarioConfig};
use fmi_master::description::ValueType;
use fmi_master::signals::EventSignal;
use fmi_master::system::{System, Value, VarRef};
use fmi_master::MasterError;
use serde::Deserialize;

/// The table names this application adds to the system file.
pub const TABLES: [&str; 4] = ["scenario", "process-scenario", "compare", "metrics"];

/// The parameter that `--compare pid,fopid` sets to choose the controller.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CompareEntry {
    pub variable: String,
    pub pid: i64,
    pub fopid: i64,
    /// `--compare fixed-pid`: start values by `instance.variable` that make the controller
    /// the fixed PID (e.g. `"controller.scheduling" = false` and its gains), set with the
    /// PID's code of `variable`.
    #[serde(default, rename = "fixed-pid")]
    pub fixed_pid: Option<toml::Table>,
}

/// The loop's signals, by `instance.variable`, for the metrics and plots.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct MetricsEntry {
    pub setpoint: String,
    pub output: String,
    pub control: String,
    /// Scheduled parameters to plot under the responses (Kp, Ki, Kd, then the orders).
    #[serde(default)]
    pub schedule: Vec<String>,
    /// What the figure's columns are titled after (a user's process); default: the
    /// paper's Figs. 11 and 12.
    #[serde(default)]
    pub title: Option<String>,
    /// The actuator's limits [min, max] in the control's unit: the metrics report the time
    /// u spends at them.
    #[serde(default)]
    pub limits: Option<[f64; 2]>,
    /// Segments shorter than this (s) are not judged by the growing-envelope test (see
    /// `metrics`): a process scenario's moves can come seconds apart. Default 0.
    #[serde(default)]
    pub envelope_min: f64,
    /// The growing-envelope test counts growth only above this error, in the output's
    /// unit (see `metrics`): a process's disturbance level. Default 0.
    #[serde(default)]
    pub envelope_floor: f64,
}

/// The paper's tables of one system, checked against it.
#[derive(Debug, Clone, Default)]
pub struct PaperTables {
    pub scenario: Option<ScenarioConfig>,
    pub process_scenario: Option<ProcessScenarioConfig>,
    pub compare: Option<CompareEntry>,
    pub metrics: Option<MetricsEntry>,
}

fn table<T: for<'de> Deserialize<'de>>(system: &System, name: &str) -> Result<Option<T>, MasterError> {
    match system.extensions.get(name) {
        None => Ok(None),
        Some(v) => v
            .clone()
            .try_into()
            .map(Some)
            .map_err(|e: toml::de::Error| MasterError::Config(format!("[{name}]: {}", e.to_string().trim_end()))),
    }
}

impl PaperTables {
    /// Reads and checks the tables; the metrics' signals join the recorded variables.
    pub fn read(system: &mut System) -> Result<PaperTables, MasterError> {
        let tables = PaperTables {
            scenario: table(system, "scenario")?,
            process_scenario: table(system, "process-scenario")?,
            compare: table(system, "compare")?,
            metrics: table(system, "metrics")?,
        };
        if let Some(s) = &tables.scenario {
            for name in [&s.setpoint, &s.family, &s.parameter] {
                let v = system.lookup(name, "scenario signal")?;
                system.check_not_connected(v, name, "the [scenario]")?;
                if !system.is_input(v) {
                    return Err(MasterError::Config(format!("[scenario]: {name} is not an input")));
                }
            }
            s.validate().map_err(MasterError::Config)?;
        }
        if let Some(s) = &tables.process_scenario {
            if tables.scenario.is_some() {
                return Err(MasterError::Config(
                    "a system file has one random scenario: [scenario] (the paper's plant switching) or \
                     [process-scenario] (a process's moving inputs), not both"
                        .into(),
                ));
            }
            s.validate().map_err(MasterError::Config)?;
            let mut seen = std::collections::HashSet::new();
            for name in s.targets() {
                if !seen.insert(name) {
                    return Err(MasterError::Config(format!(
                        "[process-scenario]: {name} is the target of two signals; give each input one signal"
                    )));
                }
                let v = system.lookup(name, "[process-scenario] target")?;
                system.check_not_connected(v, name, "the [process-scenario]")?;
                if !system.is_input(v) || v.ty != ValueType::Real {
                    return Err(MasterError::Config(format!(
                        "[process-scenario]: {name} is not a Real input"
                    )));
                }
            }
        }
        if let Some(c) = &tables.compare {
            system.lookup(&c.variable, "[compare] variable")?;
            tables.fixed_pid_starts(system)?;
        }
        if let Some(m) = tables.metrics.as_ref() {
            for (name, v) in [("envelope_min", m.envelope_min), ("envelope_floor", m.envelope_floor)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(MasterError::Config(format!(
                        "[metrics] {name} = {v}: need a finite value >= 0"
                    )));
                }
            }
        }
        if let Some([lo, hi]) = tables.metrics.as_ref().and_then(|m| m.limits) {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(MasterError::Config(format!(
                    "[metrics] limits = [{lo}, {hi}]: need finite min < max"
                )));
            }
        }
        if let Some(m) = &tables.metrics {
            for name in [&m.setpoint, &m.output, &m.control]
                .into_iter()
                .chain(m.schedule.iter())
            {
                let v = system.lookup(name, "[metrics] signal")?;
                if !system.record.contains(&v) {
                    system.record.push(v);
                }
            }
        }
        Ok(tables)
    }

    /// The fixed PID's start values of `[compare.fixed-pid]`, checked (empty without one).
    pub fn fixed_pid_starts(&self, system: &System) -> Result<Vec<(VarRef, Value)>, MasterError> {
        let Some(table) = self.compare.as_ref().and_then(|c| c.fixed_pid.as_ref()) else {
            return Ok(Vec::new());
        };
        table
            .iter()
            .map(|(name, value)| system.start_value(name, value, "[compare.fixed-pid]"))
            .collect()
    }

    /// A process realization's signals sampled at every communication point, one per target.
    pub fn process_signals(
        &self,
        system: &System,
        realization: &ProcessRealization,
    ) -> Result<Vec<EventSignal>, MasterError> {
        let mut out = Vec::new();
        for signal in realization.signals() {
            let mut events: Vec<(usize, f64)> = Vec::new();
            for k in 0..=system.steps {
                let v = signal.value(system.time(k));
                if events.last().is_none_or(|e| e.1 != v) {
                    events.push((k, v));
                }
            }
            for name in &signal.targets {
                out.push(EventSignal {
                    target: system.resolve_name(name)?,
                    events: events.clone(),
                });
            }
        }
        Ok(out)
    }

    /// The scenario realization's event signals on its three inputs.
    pub fn scenario_signals(
        &self,
        system: &System,
        realization: &Realization,
    ) -> Result<Vec<EventSignal>, MasterError> {
        let s = self
            .scenario
            .as_ref()
            .ok_or_else(|| MasterError::Config("the system has no [scenario]".into()))?;
        // The set-point to `setpoint` and to every input of `setpoint_also`.
        let mut out = std::iter::once(&s.setpoint)
            .chain(&s.setpoint_also)
            .map(|name| {
                Ok(EventSignal {
                    target: system.resolve_name(name)?,
                    events: realization.setpoint.clone(),
                })
            })
            .collect::<Result<Vec<_>, MasterError>>()?;
        out.extend([
            EventSignal {
                target: system.resolve_name(&s.family)?,
                events: realization.plant.iter().map(|&(k, f, _)| (k, f as f64)).collect(),
            },
            EventSignal {
                target: system.resolve_name(&s.parameter)?,
                events: realization.plant.iter().map(|&(k, _, p)| (k, p)).collect(),
            },
        ]);
        Ok(out)
    }
}

/// The value of `--compare`'s parameter for a controller code, in the variable's type.
pub fn code_value(ty: ValueType, code: i64) -> fmi_master::system::Value {
    use fmi_master::system::Value;
    match ty {
        ValueType::Integer => Value::Integer(code as i32),
        ValueType::Boolean => Value::Boolean(code != 0),
        _ => Value::Real(code as f64),
    }
}
