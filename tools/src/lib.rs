//! The `fopid` command line's building blocks, also used by the tests and benchmarks.
// The only unsafe code is the master's FMU loading (master/loader.rs), which allows it.
#![deny(unsafe_code)]

pub mod design;
pub mod figures;
pub mod mapfit;
pub mod master;
pub mod offgrid;
pub mod out;
pub mod package;
pub mod pipeline;
pub mod report;
