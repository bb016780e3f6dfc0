//! The SoptdEstimator FMU: every `fmi2*` function, from the one FMI layer.
pub mod model;

fmi2_slave::export_fmi2!(model::SoptdEstimator);

#[cfg(test)]
mod tests {
    // samplePeriod, bandwidth and maxDelay are also checked together (the filter slower
    // than the grid, the delay history bounded) at the end of initialization.
    fmi2_slave::fmu_crate_tests!(
        crate::model::SoptdEstimator,
        ".",
        joint = ["samplePeriod", "bandwidth", "maxDelay"],
        descriptions = "../../modelDescription",
        readme = "../../README.md",
        needs_resources = false
    );
}
