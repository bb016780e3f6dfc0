//! Helpers shared by the cross-crate tests.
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
