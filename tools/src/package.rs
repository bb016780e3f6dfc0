//! `fopid package`: writes `dist/*.fmu` from what is built into `fopid`: each FMU's shared
//! library (built by `tools/build.rs`) and its model description, `modelDescription/<id>.xml`,
//! which each FMU crate generates from its variable table and checks in its own tests
//! (`fmi2_slave::testing::check_generated_files`). So an installed `fopid` packages with no
//! source tree and no Rust toolchain. This crate knows the FMUs only by this list: it links
//! no FMU and no FMI export layer.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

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

/// One FMU: its model identifier, the cargo package of its library, the library and the
/// model description as built, its resources.
pub struct FmuSpec {
    pub model_identifier: &'static str,
    pub package: &'static str,
    /// The shared library, as `tools/build.rs` built it for this machine's platform.
    pub library: &'static [u8],
    pub model_description: &'static str,
    /// (name in resources/, where it comes from)
    pub resources: &'static [(&'static str, Resource)],
}

/// The project's FMUs: the one list packaging and the tests use. A new FMU is a folder with
/// its crate (a cdylib with `export_fmi2!`, see README's architecture) and an entry here
/// (`tools/build.rs` builds every cdylib of the workspace and names it
/// `FOPID_FMU_LIBRARY_<PACKAGE>`).
pub const FMUS: [FmuSpec; 3] = [
    FmuSpec {
        model_identifier: "FopidController",
        package: "fopid-controller-fmu",
        library: include_bytes!(env!("FOPID_FMU_LIBRARY_FOPID_CONTROLLER_FMU")),
        model_description: include_str!("../../modelDescription/FopidController.xml"),
        resources: &[
            ("rbf.json", Resource::Data("rbf.json")),
            ("schedule.json", Resource::Data("schedule.json")),
            ("scheduling.json", Resource::OptionalData("scheduling.json")),
        ],
    },
    FmuSpec {
        model_identifier: "TestBenchPlant",
        package: "test-bench-plant-fmu",
        library: include_bytes!(env!("FOPID_FMU_LIBRARY_TEST_BENCH_PLANT_FMU")),
        model_description: include_str!("../../modelDescription/TestBenchPlant.xml"),
        resources: &[
            ("reduced.json", Resource::Bench("data/reduced.json")),
            ("processes.json", Resource::OptionalData("processes.json")),
        ],
    },
    FmuSpec {
        model_identifier: "WaterHeater",
        package: "water-heater-fmu",
        library: include_bytes!(env!("FOPID_FMU_LIBRARY_WATER_HEATER_FMU")),
        model_description: include_str!("../../modelDescription/WaterHeater.xml"),
        resources: &[],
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

/// Writes one .fmu: fixed timestamps and sorted entries, so equal inputs give equal bytes.
pub fn write_fmu(path: &Path, spec: &FmuSpec, data: &Path) -> Result<()> {
    let id = spec.model_identifier;
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            spec.model_description.as_bytes().to_vec(),
        ),
        (format!("binaries/linux64/{id}.so"), spec.library.to_vec()),
    ];
    for (name, source) in spec.resources {
        let bytes = match source {
            // The default data/ falls back to the copy built into fopid (pipeline::read_text).
            Resource::Data(file) => crate::pipeline::read_text(&data.join(file))
                .with_context(|| "run the pipeline first (fopid reduce, tune, train) or fopid design, or pass --data")?
                .into_bytes(),
            Resource::OptionalData(file) => match std::fs::read(data.join(file)) {
                Ok(bytes) => bytes,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(e).with_context(|| format!("cannot read {}", data.join(file).display())),
            },
            Resource::Bench(file) => crate::pipeline::shipped(file)
                .with_context(|| format!("{file} is not built into fopid"))?
                .as_bytes()
                .to_vec(),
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

/// Writes every FMU into `out` with the resources of `data`.
pub fn package(out: &Path, data: &Path) -> Result<Vec<PathBuf>> {
    package_these(out, data, &FMUS.iter().map(|f| f.model_identifier).collect::<Vec<_>>())
}

/// Writes the FMUs of these model identifiers into `out` with the resources of `data`.
pub fn package_these(out: &Path, data: &Path, identifiers: &[&str]) -> Result<Vec<PathBuf>> {
    FMUS.iter()
        .filter(|spec| identifiers.contains(&spec.model_identifier))
        .map(|spec| {
            let path = out.join(format!("{}.fmu", spec.model_identifier));
            write_fmu(&path, spec, data)?;
            Ok(path)
        })
        .collect()
}
