//! The README quotes generated things; these fail when they drift from their sources.

use fmi2_slave::CoSimulation;
use fopid_tests::{data, root};
use fopid_tools::pipeline::{read_json, ReducedPlant, TunedFile};
use fopid_tools::report::markdown_table;

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).expect("README.md")
}

#[test]
fn readme_table_is_the_shipped_data() {
    let reduced: Vec<ReducedPlant> = read_json(&data("reduced.json")).unwrap();
    let tuned: TunedFile = read_json(&data("tuned.json")).unwrap();
    let table = markdown_table(&reduced, &tuned);
    assert!(
        readme().contains(&table),
        "README.md's table differs from `fopid table`; paste its output"
    );
}

#[test]
fn readme_lists_every_fmu_variable() {
    let text = readme();
    for info in [
        fmu_plant::fmu::TestBenchPlant::info(),
        fmu_controller::fmu::FopidController::info(),
    ] {
        for v in info.variables {
            let row = format!("| `{}` | {} |", v.name, v.vr);
            assert!(
                text.contains(&row),
                "README.md has no row for {} (vr {}) of {}",
                v.name,
                v.vr,
                info.model_name
            );
        }
    }
}
