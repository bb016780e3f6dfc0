//! The paper's tables of a system file, read by `fopid simulate` on top of the general
//! master: `[scenario]` (the random set-point and plant switching), `[compare]` (the
//! parameter `--compare pid,fopid` sets) and `[metrics]` (the loop's signals).

use super::scenario::{Realization, ScenarioConfig};
use fmi_master::description::ValueType;
use fmi_master::signals::EventSignal;
use fmi_master::system::System;
use fmi_master::MasterError;
use serde::Deserialize;

/// The table names this application adds to the system file.
pub const TABLES: [&str; 3] = ["scenario", "compare", "metrics"];

/// The parameter that `--compare pid,fopid` sets to choose the controller.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CompareEntry {
    pub variable: String,
    pub pid: i64,
    pub fopid: i64,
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
}

/// The paper's tables of one system, checked against it.
#[derive(Debug, Clone, Default)]
pub struct PaperTables {
    pub scenario: Option<ScenarioConfig>,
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
        if let Some(c) = &tables.compare {
            system.lookup(&c.variable, "[compare] variable")?;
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
        Ok(vec![
            EventSignal {
                target: system.resolve_name(&s.setpoint)?,
                events: realization.setpoint.clone(),
            },
            EventSignal {
                target: system.resolve_name(&s.family)?,
                events: realization.plant.iter().map(|&(k, f, _)| (k, f as f64)).collect(),
            },
            EventSignal {
                target: system.resolve_name(&s.parameter)?,
                events: realization.plant.iter().map(|&(k, _, p)| (k, p)).collect(),
            },
        ])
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
