//! The house rule for file headers, checked: every source file opens with what it is. Rust
//! files begin with a `//!` module comment (`//` in a build script, which has no module
//! docs), shell scripts with a `#` comment after the shebang, Python files with a
//! docstring, C files with a comment. Grep-able: `head -1` (`sed -n 2p` for shell) shows it.
#![forbid(unsafe_code)]

use fopid_tests::root;
use std::path::{Path, PathBuf};

/// Folders that hold no source of the project's own.
const SKIPPED: [&str; 6] = ["target", ".venv", "dist", ".git", "__pycache__", "proptest-regressions"];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().to_string();
        if path.is_dir() {
            // Hidden folders at the root are tools' (.git, .venv), except the CI script's.
            let hidden = dir == root() && name.starts_with('.') && name != ".ci";
            if !(SKIPPED.contains(&name.as_str()) || hidden) {
                sources(&path, out);
            }
        } else if ["rs", "sh", "py", "c"].iter().any(|e| name.ends_with(&format!(".{e}"))) || name == "run" {
            out.push(path);
        }
    }
}

fn header_ok(path: &Path, text: &str) -> bool {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or("");
    let name = path.file_name().unwrap().to_string_lossy();
    match path.extension().and_then(|e| e.to_str()) {
        Some("rs") if name == "build.rs" => first.starts_with("// "),
        Some("rs") => first.starts_with("//!"),
        Some("py") => first.starts_with("\"\"\""),
        Some("c") => first.starts_with("/*") || first.starts_with("// "),
        _ => first.starts_with("#!") && lines.next().is_some_and(|l| l.starts_with("# ")),
    }
}

#[test]
fn every_source_file_opens_with_what_it_is() {
    let mut files = Vec::new();
    sources(&root(), &mut files);
    assert!(files.len() > 50, "found only {} files", files.len());
    let bad: Vec<String> = files
        .iter()
        .filter(|p| !header_ok(p, &std::fs::read_to_string(p).unwrap_or_default()))
        .map(|p| p.strip_prefix(root()).unwrap().display().to_string())
        .collect();
    assert!(
        bad.is_empty(),
        "files without a header comment saying what they are: {bad:?}"
    );
}
