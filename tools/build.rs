// Builds the FMU libraries (every cdylib of the workspace) and hands their paths to the
// `fopid` code, which embeds them (`package::FMUS`): an installed `fopid` packages FMUs
// with no source tree and no Rust toolchain at run time, after the clone is moved or gone.
//
// The libraries are built by a nested `cargo build --release` in a target directory of
// their own (`target/fmu-embedded`): the outer cargo holds the lock of `target/release`,
// so the same directory would deadlock. The build is cached there; this script reruns
// when a source of an FMU library (its crate or a workspace crate it depends on) changes.
use cargo_metadata::{Message, MetadataCommand, Package};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = manifest.parent().expect("tools/ is in the workspace").to_path_buf();
    let metadata = MetadataCommand::new()
        .manifest_path(root.join("Cargo.toml"))
        .no_deps()
        .exec()
        .expect("cargo metadata of the workspace");
    let members: Vec<&Package> = metadata.workspace_packages();
    let is_cdylib = |p: &Package| {
        p.targets
            .iter()
            .any(|t| t.kind.iter().any(|k| k.to_string() == "cdylib"))
    };
    let libraries: Vec<&Package> = members.iter().copied().filter(|p| is_cdylib(p)).collect();
    for dir in sources(&members, &libraries) {
        println!("cargo:rerun-if-changed={}", dir.display());
    }
    for file in ["Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", root.join(file).display());
    }
    let target = root.join("target").join("fmu-embedded");
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(&root)
        .args([
            "build",
            "--release",
            "--message-format=json-render-diagnostics",
            "--target-dir",
        ])
        .arg(&target);
    for p in &libraries {
        cmd.args(["-p", p.name.as_str()]);
    }
    // The outer build's settings are not the libraries': under `cargo clippy` a wrapper and
    // its arguments, the outer target's flags.
    for var in [
        "CARGO_TARGET_DIR",
        "RUSTC_WRAPPER",
        "RUSTC_WORKSPACE_WRAPPER",
        "CLIPPY_ARGS",
        "CARGO_ENCODED_RUSTFLAGS",
    ] {
        cmd.env_remove(var);
    }
    let out = cmd.output().expect("cannot run cargo to build the FMU libraries");
    if !out.status.success() {
        panic!(
            "building the FMU libraries failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut built = BTreeSet::new();
    for message in Message::parse_stream(out.stdout.as_slice()) {
        let Ok(Message::CompilerArtifact(artifact)) = message else {
            continue;
        };
        let Some(package) = libraries.iter().find(|p| p.id == artifact.package_id) else {
            continue;
        };
        if let Some(file) = artifact.filenames.iter().find(|f| f.as_str().ends_with(".so")) {
            println!("cargo:rustc-env={}={}", library_env(&package.name), file);
            built.insert(package.name.to_string());
        }
    }
    for p in &libraries {
        assert!(
            built.contains(p.name.as_str()),
            "cargo built no shared library for {}",
            p.name
        );
    }
}

/// The variable that names a package's built library: `FOPID_FMU_LIBRARY_` and the package
/// name in capitals, `-` as `_` (`package::FMUS` reads it with `env!`).
fn library_env(package: &str) -> String {
    format!("FOPID_FMU_LIBRARY_{}", package.to_uppercase().replace('-', "_"))
}

/// The folders of the libraries' crates and of every workspace crate they depend on.
fn sources(members: &[&Package], libraries: &[&Package]) -> Vec<PathBuf> {
    let mut todo: Vec<&Package> = libraries.to_vec();
    let mut seen: BTreeSet<String> = BTreeSet::new();
    let mut dirs = Vec::new();
    while let Some(p) = todo.pop() {
        if !seen.insert(p.name.to_string()) {
            continue;
        }
        if let Some(dir) = Path::new(p.manifest_path.as_std_path()).parent() {
            dirs.push(dir.to_path_buf());
        }
        for d in &p.dependencies {
            if let Some(m) = members.iter().find(|m| m.name.as_str() == d.name) {
                todo.push(m);
            }
        }
    }
    dirs.sort();
    dirs
}
