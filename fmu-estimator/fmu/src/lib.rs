//! The SoptdEstimator FMU: every `fmi2*` function, from the one FMI layer.
pub mod model;

fmi2_slave::export_fmi2!(model::SoptdEstimator);

#[cfg(test)]
mod tests {
    // samplePeriod, bandwidth and maxDelay are also checked together (the filter slower
    // than the grid, the delay history bounded) at the end of initialization, and so are
    // the initial model's lags (one of them > 0: each alone may be 0, and the random call
    // sequences found tau1_0 = tau2_0 = 0 refused there, as it must be).
    fmi2_slave::fmu_crate_tests!(
        crate::model::SoptdEstimator,
        ".",
        joint = ["samplePeriod", "bandwidth", "maxDelay", "tau1_0", "tau2_0"],
        descriptions = "../../modelDescription",
        readme = "../../README.md",
        needs_resources = false
    );
}
