//! The one FMI 2.0 co-simulation export layer of this project.
//!
//! A model implements [`model::CoSimulation`] and describes its variables in a
//! [`model::ModelInfo`]; `export_fmi2!(Model)` exports every mandatory `fmi2*` function
//! (common and co-simulation) with the C types of `fmi-sys`. The layer checks the call
//! order against the standard's state machine, every pointer and value reference, rejects
//! non-finite inputs and bad steps, catches panics, and reports through the importer's
//! logger. `description::model_description` writes the modelDescription.xml from the same
//! table, so the two cannot drift.

pub mod description;
pub mod ffi;
pub mod model;
#[cfg(test)]
mod status_tests;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod uri;

pub use fmi_sys::fmi2;
pub use model::{
    Causality, CoSimulation, Initial, InstantiateContext, LogMessage, ModelError, ModelInfo, ModelResult, Unit,
    VarType, Variability, Variable,
};
