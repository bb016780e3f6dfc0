//! The plant side of the Das et al. (2011) test bench: the higher-order processes P1-P4
//! (eqs. 3-6), the SOPTD template (eq. 2), their exact simulation under piecewise-constant
//! input, and the Nyquist-plane reduction of eq. 1, on generic numerics (`numerics`). Plain
//! safe Rust, no FFI.
#![forbid(unsafe_code)]

pub mod numerics;
pub mod points;
pub mod process;
pub mod reduction;
pub mod sampled;
pub mod sim;
pub mod transfer;

pub use process::{Family, Plant, PlantError, Process, SoptdModel};
pub use reduction::{reduce, FrequencyGrid, Reduction, ReductionOptions};
pub use sampled::SampledProcess;
pub use sim::{step_response, ProcessSimulator};
pub use transfer::Factor;
