//! A user's operating points as the plant FMU plays them (`resources/processes.json`,
//! written by `fopid design`): each point's full process and its reduced SOPTD model.

use crate::process::{Process, SoptdModel};
use serde::{Deserialize, Serialize};

/// One of a user's operating points, an entry of `resources/processes.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperatingPointEntry {
    pub name: String,
    pub process: Process,
    /// The point's reduced SOPTD model, the supervisor outputs while it is selected.
    pub reduced: SoptdModel,
}

/// `resources/processes.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OperatingPoints {
    pub name: String,
    pub points: Vec<OperatingPointEntry>,
}
