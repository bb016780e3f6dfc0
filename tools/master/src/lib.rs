//! A general FMI 2.0 co-simulation master, the import-side twin of the export layer
//! (`fmi2-slave`): it loads FMUs (`loader`, the crate's only `unsafe`), reads their model
//! descriptions (`description`, ModelStructure with a real XML parser), resolves a system
//! file (`system`: instances, start values, connections ordered by their feedthrough,
//! recorded variables, a CSV input), and steps it at a fixed communication step (`run`,
//! with event signals from `signals`). It knows nothing of the paper: an application (the
//! `fopid simulate` scenarios) adds its own tables to the system file and its own signals.

// The only unsafe code is the FMU loading (loader.rs), which allows it.
#![deny(unsafe_code)]

pub mod description;
pub mod loader;
pub mod run;
pub mod signals;
pub mod system;

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    /// A problem in the system file or its inputs: the user fixes the file.
    #[error("{0}")]
    Config(String),
    /// An FMU that cannot be used, with the reason and what to do.
    #[error("{}: {reason}", path.display())]
    Fmu { path: PathBuf, reason: String },
    /// An FMU refused a call before the first step.
    #[error("initialization failed: {0}")]
    Init(String),
    #[error("{0}")]
    Io(String),
}
