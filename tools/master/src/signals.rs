//! Signals the master applies to inputs: fmpy-style input CSV files and event lists.

use crate::description::ValueType;
use crate::system::{InstanceSpec, VarRef};
use crate::MasterError;
use fmi::fmi2::schema::{Causality, Variability};
use std::path::Path;

/// An input table in fmpy's layout: a header `time,<instance.variable>,...`, one row per time,
/// times non-decreasing; a repeated time is a jump. Continuous Real inputs are interpolated
/// linearly, every other input holds the value of the last row at or before t (as fmpy does).
/// A row applies from its time on, with a tolerance of 1e-9 steps for t0 + k·h rounding.
#[derive(Clone, Debug)]
pub struct CsvInput {
    pub times: Vec<f64>,
    pub columns: Vec<CsvColumn>,
}

#[derive(Clone, Debug)]
pub struct CsvColumn {
    pub target: VarRef,
    pub interpolate: bool,
    pub values: Vec<f64>,
}

impl CsvInput {
    pub fn load(
        path: &Path,
        lookup: &dyn Fn(&str) -> Result<VarRef, MasterError>,
        instances: &[InstanceSpec],
    ) -> Result<CsvInput, MasterError> {
        let bad = |m: String| MasterError::Config(format!("input file {}: {m}", path.display()));
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(|e| bad(format!("cannot read it: {e}")))?;
        let headers = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
        if headers.get(0) != Some("time") {
            return Err(bad("the first column must be named time (fmpy's input layout)".into()));
        }
        let mut columns = Vec::new();
        for name in headers.iter().skip(1) {
            let target = lookup(name)?;
            let info = &instances[target.instance].fmu.info.variables[target.index];
            if info.causality != Causality::Input {
                return Err(bad(format!("column {name}: the variable is not an input")));
            }
            if !matches!(target.ty, ValueType::Real | ValueType::Integer | ValueType::Boolean) {
                return Err(bad(format!(
                    "column {name}: {} inputs are not supported",
                    target.ty.name()
                )));
            }
            let interpolate = target.ty == ValueType::Real && info.variability == Variability::Continuous;
            columns.push(CsvColumn {
                target,
                interpolate,
                values: Vec::new(),
            });
        }
        let mut times = Vec::new();
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| bad(e.to_string()))?;
            let parse = |i: usize| -> Result<f64, MasterError> {
                let s = record.get(i).unwrap_or("");
                s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    bad(format!(
                        "row {}: column {} is {s:?}, not a finite number",
                        row + 2,
                        i + 1
                    ))
                })
            };
            let t = parse(0)?;
            if let Some(&last) = times.last() {
                if t < last {
                    return Err(bad(format!(
                        "row {}: time {t} is before the previous row's {last}",
                        row + 2
                    )));
                }
            }
            times.push(t);
            for (i, c) in columns.iter_mut().enumerate() {
                c.values.push(parse(i + 1)?);
            }
        }
        if times.is_empty() {
            return Err(bad("it has no rows".into()));
        }
        Ok(CsvInput { times, columns })
    }

    /// The row index in effect at t: the last row whose time is ≤ t (0 before the first row).
    pub fn row_at(&self, t: f64, tolerance: f64, cursor: &mut usize) -> usize {
        if *cursor >= self.times.len() || self.times[*cursor] > t + tolerance {
            *cursor = 0;
        }
        while *cursor + 1 < self.times.len() && self.times[*cursor + 1] <= t + tolerance {
            *cursor += 1;
        }
        *cursor
    }

    pub fn value(&self, column: usize, row: usize, t: f64) -> f64 {
        let c = &self.columns[column];
        let v = c.values[row];
        if !c.interpolate || row + 1 >= self.times.len() || t <= self.times[row] {
            return v;
        }
        let (t0, t1) = (self.times[row], self.times[row + 1]);
        v + (c.values[row + 1] - v) * (t - t0) / (t1 - t0)
    }
}

/// A piecewise-constant signal on the step grid: (first step index, value), sorted by step.
#[derive(Clone, Debug, PartialEq)]
pub struct EventSignal {
    pub target: VarRef,
    pub events: Vec<(usize, f64)>,
}

impl EventSignal {
    pub fn value_at(&self, k: usize, cursor: &mut usize) -> f64 {
        while *cursor + 1 < self.events.len() && self.events[*cursor + 1].0 <= k {
            *cursor += 1;
        }
        self.events.get(*cursor).map(|e| e.1).unwrap_or(0.0)
    }
}
