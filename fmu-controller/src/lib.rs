//! The controller side of Das et al. (2011): fractional operators, the FOPID of eq. 7,
//! the tuning cost of eq. 8, a genetic algorithm, and the RBF network of eqs. 9-10.
//! Plain safe Rust, no FFI.
#![forbid(unsafe_code)]

pub mod fixed;
pub mod fo;
pub mod fopid;
pub mod ga;
pub mod map;
pub mod measured;
pub mod monitor;
pub mod rbf;
pub mod sampling;
pub mod schedule;
pub mod supervisor;
pub mod tuning;
