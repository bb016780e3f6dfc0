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
pub const FMUS: [FmuSpec; 4] = [
    FmuSpec {
        model_identifier: "FopidController",
        package: "fopid-controller-fmu",
        library: include_bytes!(env!("FOPID_FMU_LIBRARY_FOPID_CONTROLLER_FMU")),
        model_description: include_str!("../../modelDescription/FopidController.xml"),
        resources: &[
            ("rbf.json", Resource::Data("rbf.json")),
            ("schedule.json", Resource::Data("schedule.json")),
            ("scheduling.json", Resource::OptionalData("scheduling.json")),
            (START_VALUES, Resource::OptionalData(START_VALUES)),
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
    FmuSpec {
        model_identifier: "SoptdEstimator",
        package: "soptd-estimator-fmu",
        library: include_bytes!(env!("FOPID_FMU_LIBRARY_SOPTD_ESTIMATOR_FMU")),
        model_description: include_str!("../../modelDescription/SoptdEstimator.xml"),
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

/// A packaged FMU's own start values (the FMI layer's `description::StartOverrides`): a
/// design's actuator limits and action.
pub const START_VALUES: &str = "start-values.json";

/// The model description with the start values of `start-values.json` (a JSON object of
/// parameter names to values) and the GUID of that text: what the FMI layer's
/// `description::model_description_with` writes, by which its binary checks the GUID at
/// fmi2Instantiate. The layer is not linked here, so this edits the built description:
/// each named variable's `start` attribute, then the GUID, FNV-1a (128 bit) of the text
/// with an empty GUID, the layer's `description::guid`. The tests instantiate designed
/// FMUs, so a difference between the two is a refused GUID there.
pub fn with_start_values(description: &str, json: &str) -> Result<String> {
    let map: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(json).with_context(|| format!("{START_VALUES} is not a JSON object"))?;
    let mut text = description.to_string();
    for (name, value) in &map {
        let tag = format!("<ScalarVariable name=\"{name}\" ");
        let at = text
            .find(&tag)
            .with_context(|| format!("{START_VALUES}: {name:?} is not a variable of the model description"))?;
        let element = text[at..]
            .find("\n      <")
            .map(|i| at + i + 8)
            .with_context(|| format!("{START_VALUES}: {name:?} has no type element"))?;
        let line_end = element + text[element..].find('\n').unwrap_or(text.len() - element);
        let line = &text[element..line_end];
        let formatted = match (line.split([' ', '/']).next(), value) {
            (Some("Real"), serde_json::Value::Number(n)) => n.as_f64().map(|x| format!("{x:?}")),
            (Some("Integer"), serde_json::Value::Number(n)) => n.as_i64().map(|x| x.to_string()),
            (Some("Boolean"), serde_json::Value::Bool(b)) => Some(b.to_string()),
            _ => None,
        }
        .with_context(|| format!("{START_VALUES}: {name:?} = {value} does not fit its type ({line})"))?;
        let start = line
            .find(" start=\"")
            .with_context(|| format!("{START_VALUES}: {name:?} has no start value to replace"))?;
        let close = line[start + 8..].find('"').expect("a closed attribute") + start + 8;
        let new_line = format!("{}{formatted}{}", &line[..start + 8], &line[close..]);
        text.replace_range(element..line_end, &new_line);
    }
    let guid_at = text.find(" guid=\"").context("the model description has no guid")? + 7;
    let guid_end = guid_at + text[guid_at..].find('"').context("an unclosed guid")?;
    text.replace_range(guid_at..guid_end, "");
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013b;
    let h = text.bytes().fold(OFFSET, |h, b| (h ^ b as u128).wrapping_mul(PRIME));
    let x = format!("{h:032x}");
    let guid = format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    );
    text.insert_str(guid_at, &guid);
    Ok(text)
}

/// Writes one .fmu: fixed timestamps and sorted entries, so equal inputs give equal bytes.
pub fn write_fmu(path: &Path, spec: &FmuSpec, data: &Path) -> Result<()> {
    let id = spec.model_identifier;
    let description = match spec.resources.iter().any(|(name, _)| *name == START_VALUES) {
        true => match std::fs::read_to_string(data.join(START_VALUES)) {
            Ok(json) => with_start_values(spec.model_description, &json)
                .with_context(|| format!("{}", data.join(START_VALUES).display()))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => spec.model_description.to_string(),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", data.join(START_VALUES).display())),
        },
        false => spec.model_description.to_string(),
    };
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), description.into_bytes()),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> &'static str {
        FMUS.iter()
            .find(|f| f.model_identifier == "FopidController")
            .expect("the controller")
            .model_description
    }

    fn guid_of(xml: &str) -> &str {
        let at = xml.find(" guid=\"").unwrap() + 7;
        &xml[at..at + xml[at..].find('"').unwrap()]
    }

    #[test]
    fn no_start_values_give_back_the_layers_guid() {
        // The layer wrote these descriptions and their GUIDs: recomputed here over the same
        // text, each must come out the same, or designed FMUs would be refused.
        for f in &FMUS {
            let again = with_start_values(f.model_description, "{}").unwrap();
            assert_eq!(again, f.model_description, "{}", f.model_identifier);
        }
    }

    #[test]
    fn start_values_change_the_starts_and_the_guid() {
        let xml = with_start_values(
            controller(),
            r#"{"limitOutput": true, "uMin": 0.0, "uMax": 36.5, "action": -1}"#,
        )
        .unwrap();
        assert_ne!(guid_of(&xml), guid_of(controller()));
        for (name, start) in [
            ("limitOutput", "true"),
            ("uMin", "0.0"),
            ("uMax", "36.5"),
            ("action", "-1"),
        ] {
            let at = xml.find(&format!("<ScalarVariable name=\"{name}\" ")).unwrap();
            let line = xml[at..].lines().nth(1).unwrap();
            assert!(line.contains(&format!(" start=\"{start}\"")), "{name}: {line}");
        }
        // Only those four lines and the GUID differ.
        let changed = xml.lines().zip(controller().lines()).filter(|(a, b)| a != b).count();
        assert_eq!(changed, 5);
        let e = with_start_values(controller(), r#"{"uMax": true}"#).unwrap_err();
        assert!(format!("{e:#}").contains("does not fit its type"), "{e:#}");
        let e = with_start_values(controller(), r#"{"uMaxx": 1.0}"#).unwrap_err();
        assert!(format!("{e:#}").contains("is not a variable"), "{e:#}");
    }
}
