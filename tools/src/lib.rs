//! The `fopid` command line's building blocks, also used by the tests and benchmarks.
#![forbid(unsafe_code)]

pub mod figures;
pub mod package;
pub mod pipeline;
