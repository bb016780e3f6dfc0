//! The FopidController FMU: every `fmi2*` function, from the one FMI layer.
fmi2_slave::export_fmi2!(fmu_controller::fmu::FopidController);
