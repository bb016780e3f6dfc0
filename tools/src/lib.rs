//! The `fopid` command line's building blocks, also used by the tests and benchmarks.
// No unsafe code: the FMU loading lives in the fmi-master crate (tools/master).
#![forbid(unsafe_code)]

pub mod design;
pub mod exit;
pub mod figures;
pub mod mapfit;
pub mod offgrid;
pub mod out;
pub mod package;
pub mod palette;
pub mod pipeline;
pub mod report;
pub mod simulate;
