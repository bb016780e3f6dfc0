//! Helpers shared by the cross-crate tests.
#![forbid(unsafe_code)]
use std::path::PathBuf;

/// The workspace root (the tests read the shipped `data/`).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

pub fn data(name: &str) -> PathBuf {
    root().join("data").join(name)
}

/// `dist/NAME`, the packaged FMU the master tests run. When the FMUs are missing (a plain
/// `cargo test` in a fresh clone) they are packaged first, once per test process, as
/// `fopid package` does (from the libraries `tools/build.rs` built into the tools crate).
/// Present FMUs are used as they are: `tools/run-tests.sh` packages them before the tests.
pub fn dist(name: &str) -> PathBuf {
    static PACKAGED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    let dir = root().join("dist");
    let all_there = fopid_tools::package::FMUS
        .iter()
        .all(|f| dir.join(format!("{}.fmu", f.model_identifier)).is_file());
    if !all_there {
        let packaged = PACKAGED.get_or_init(|| {
            fopid_tools::package::package(&dir, &root().join("data"))
                .map(|_| ())
                .map_err(|e| format!("{e:#}"))
        });
        if let Err(e) = packaged {
            panic!("dist/ has no FMUs and packaging them failed: {e} (run `fopid package`)");
        }
    }
    let p = dir.join(name);
    assert!(p.is_file(), "{} is missing after packaging", p.display());
    p
}
