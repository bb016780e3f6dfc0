//! The FMI 2.0 C ABI: every exported `fmi2*` function of both FMUs is one of these generic
//! functions, instantiated for a model by `export_fmi2!`. With the layer's C-ABI test
//! drivers (`testing`), this is where the FMU side's `unsafe` lives. Each function
//! - finds its instance in a registry of live instances (so a freed or foreign pointer is
//!   answered with fmi2Error, not dereferenced),
//! - checks the call against the mask of states it is allowed in,
//! - checks pointers, value references and values,
//! - runs the model inside `catch_unwind`, so a panic becomes fmi2Error and a log message,
//! - and reports through the importer's logger with its componentEnvironment.

mod export;
mod functions;
mod instance;
mod registry;
mod state;

pub use export::Api;
pub use functions::*;
use instance::*;
use registry::*;
use state::*;
pub use state::{mask, State};

use crate::description::StartOverrides;
use crate::fmi2::*;
use crate::model::{
    CoSimulation, InstantiateContext, LogMessage, ModelError, ModelInfo, ModelResult, VarType, VariableIndex,
};
use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::hash::BuildHasherDefault;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
