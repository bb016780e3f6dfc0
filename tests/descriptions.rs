//! The checked-in modelDescription/*.xml are exactly what the Rust variable tables generate.

use fmi2_slave::description::model_description;
use fopid_tests::root;

#[test]
fn checked_in_model_descriptions_match_the_variable_tables() {
    for info in [&fmu_plant::fmu::INFO, &fmu_controller::fmu::INFO] {
        let path = root()
            .join("modelDescription")
            .join(format!("{}.xml", info.model_identifier));
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == model_description(info),
            "{} differs from the variable table of {}: run `fopid package` to regenerate it",
            path.display(),
            info.model_identifier
        );
    }
}

#[test]
fn value_references_are_unique_and_inputs_have_starts() {
    for info in [&fmu_plant::fmu::INFO, &fmu_controller::fmu::INFO] {
        let mut seen = std::collections::HashSet::new();
        for v in info.variables {
            assert!(
                seen.insert((v.vr, v.ty as u8)),
                "{}: value reference {} used twice",
                info.model_identifier,
                v.vr
            );
            if matches!(
                v.causality,
                fmi2_slave::Causality::Input | fmi2_slave::Causality::Parameter
            ) {
                assert!(
                    v.start.is_some(),
                    "{}.{} needs a start value",
                    info.model_identifier,
                    v.name
                );
            }
        }
    }
}
