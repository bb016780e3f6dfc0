//! The README quotes generated things; these fail when they drift from their sources (each
//! FMU crate checks the README's rows of its variables itself).
#![forbid(unsafe_code)]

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
        "README.md's table differs from `fopid table`: run `bash tools/bless.sh`"
    );
}
