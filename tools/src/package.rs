//! `fopid package`: builds the FMU shared libraries and writes `dist/*.fmu` with their
//! model descriptions, `modelDescription/<id>.xml`, which each FMU crate generates from its
//! variable table and checks in its own tests (`fmi2_slave::testing::check_generated_files`).
//! This crate knows the FMUs only by this list: it links no FMU and no FMI export layer.

use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where a resource file comes from.
pub enum Resource {
    /// This file of the data directory (`--data`).
    Data(&'static str),
    /// This file of the data directory when it has one (a design's `processes.json`).
    OptionalData(&'static str),
    /// The test bench's shipped file, whatever the data directory: a design's folder has
    /// its own `reduced.json`, of the user's points, and the plant still needs the bench's.
    Bench(&'static str),
}

/// One FMU: its model identifier, the cargo package of its library, its resources.
pub struct FmuSpec {
    pub model_identifier: &'static str,
    pub package: &'static str,
    /// (name in resources/, where it comes from)
    pub resources: &'static [(&'static str, Resource)],
}

/// The project's FMUs: the one list packaging and the tests use. A new FMU is a folder with
/// its crate (a cdylib with `export_fmi2!`, see README's architecture) and a line here.
pub const FMUS: [FmuSpec; 2] = [
    FmuSpec {
        model_identifier: "FopidController",
        package: "fopid-controller-fmu",
        resources: &[
            ("rbf.json", Resource::Data("rbf.json")),
            ("schedule.json", Resource::Data("schedule.json")),
        ],
    },
    FmuSpec {
        model_identifier: "TestBenchPlant",
        package: "test-bench-plant-fmu",
        resources: &[
            ("reduced.json", Resource::Bench("data/reduced.json")),
            ("processes.json", Resource::OptionalData("processes.json")),
        ],
    },
];

/// The connections of the paper's loop (Fig. 2) between the two FMUs, instances `plant`
/// and `controller`, as system-file TOML: y and the supervisor's SOPTD model to the
/// controller, u to the plant.
pub const LOOP_CONNECTIONS: &str = r#"[[connection]]
from = "plant.y"
to = "controller.y"

[[connection]]
from = "plant.K"
to = "controller.K"

[[connection]]
from = "plant.L"
to = "controller.L"

[[connection]]
from = "plant.tau1"
to = "controller.tau1"

[[connection]]
from = "plant.tau2"
to = "controller.tau2"

[[connection]]
from = "controller.u"
to = "plant.u"
"#;

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ is in the workspace")
        .to_path_buf()
}

/// Builds the cdylibs in release mode and returns each package's library path.
pub fn build_libraries(root: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(root)
        .args(["build", "--release", "--message-format=json-render-diagnostics"]);
    for f in &FMUS {
        cmd.args(["-p", f.package]);
    }
    eprintln!("package: building the FMU libraries (cargo build --release; up to a minute the first time)");
    let out = cmd
        .output()
        .context("cannot run cargo to build the FMU libraries (is cargo on PATH?)")?;
    if !out.status.success() {
        bail!(
            "building the FMU libraries failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut libs = Vec::new();
    for message in cargo_metadata::Message::parse_stream(out.stdout.as_slice()) {
        let message = message.context("cannot read cargo's build messages")?;
        let cargo_metadata::Message::CompilerArtifact(artifact) = message else {
            continue;
        };
        if !artifact.target.kind.iter().any(|k| k.to_string() == "cdylib") {
            continue;
        }
        let Some(spec) = FMUS
            .iter()
            .find(|f| artifact.target.name == f.package.replace('-', "_"))
        else {
            continue;
        };
        if let Some(file) = artifact.filenames.iter().find(|f| f.as_str().ends_with(".so")) {
            libs.push((spec.package.to_string(), PathBuf::from(file.as_std_path())));
        }
    }
    for f in &FMUS {
        if !libs.iter().any(|(p, _)| p == f.package) {
            bail!("cargo built no shared library for {}", f.package);
        }
    }
    Ok(libs)
}

/// Writes one .fmu: fixed timestamps and sorted entries, so equal inputs give equal bytes.
pub fn write_fmu(path: &Path, spec: &FmuSpec, library: &Path, data: &Path) -> Result<()> {
    let id = spec.model_identifier;
    let description = workspace_root().join("modelDescription").join(format!("{id}.xml"));
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            std::fs::read(&description).with_context(|| format!("cannot read {}", description.display()))?,
        ),
        (
            format!("binaries/linux64/{id}.so"),
            std::fs::read(library).with_context(|| format!("cannot read {}", library.display()))?,
        ),
    ];
    for (name, source) in spec.resources {
        let bytes = match source {
            Resource::Data(file) => {
                let src = data.join(file);
                std::fs::read(&src).with_context(|| {
                    format!(
                        "cannot read {} (run the pipeline first: fopid reduce, tune, train; or fopid design)",
                        src.display()
                    )
                })?
            }
            Resource::OptionalData(file) => match std::fs::read(data.join(file)) {
                Ok(bytes) => bytes,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(e).with_context(|| format!("cannot read {}", data.join(file).display())),
            },
            Resource::Bench(file) => crate::pipeline::read_text(&workspace_root().join(file))?.into_bytes(),
        };
        entries.push((format!("resources/{name}"), bytes));
    }
    entries.sort();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let file = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut dirs: Vec<String> = Vec::new();
    for (name, bytes) in &entries {
        // Directory entries first, as many importers expect them.
        let mut prefix = String::new();
        for part in name.split('/').collect::<Vec<_>>().iter().rev().skip(1).rev() {
            prefix.push_str(part);
            prefix.push('/');
            if !dirs.contains(&prefix) {
                zip.add_directory(prefix.as_str(), options.unix_permissions(0o755))?;
                dirs.push(prefix.clone());
            }
        }
        zip.start_file(name.as_str(), options)?;
        zip.write_all(bytes)?;
    }
    zip.finish()?;
    Ok(())
}

pub fn package(out: &Path, data: &Path) -> Result<Vec<PathBuf>> {
    let root = workspace_root();
    let libs = build_libraries(&root)?;
    FMUS.iter()
        .map(|spec| {
            let lib = &libs
                .iter()
                .find(|(p, _)| p == spec.package)
                .expect("checked in build_libraries")
                .1;
            let path = out.join(format!("{}.fmu", spec.model_identifier));
            write_fmu(&path, spec, lib, data)?;
            Ok(path)
        })
        .collect()
}
