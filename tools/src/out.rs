//! Standard output for the command line: a reader that closes the pipe early
//! (`fopid evaluate | head -2`) ends the program quietly with status 0, where `println!`
//! would panic.

use std::io::{ErrorKind, Write};

/// Writes `text` to stdout; on a closed pipe exits with status 0, on another error with 2.
pub fn emit(text: &str) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(2);
    }
}

/// `println!` through `emit`.
#[macro_export]
macro_rules! say {
    () => { $crate::out::emit("\n") };
    ($($arg:tt)*) => {{
        let mut line = format!($($arg)*);
        line.push('\n');
        $crate::out::emit(&line)
    }};
}

/// A number for a text table: `decimals` places in a readable range, scientific outside it
/// (a diverged run's ratio is `3.3e171`, not 172 digits), "-" when undefined.
pub fn number(v: f64, decimals: usize) -> String {
    if v.is_nan() {
        "-".into()
    } else if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:.2e}")
    } else {
        format!("{v:.decimals$}")
    }
}

/// A number for people: up to 6 significant decimals without trailing zeros
/// (`38.300000000000004` is `38.3`), scientific when very large or small.
pub fn trimmed(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v != 0.0 && !(1e-4..1e7).contains(&v.abs()) {
        return format!("{v:.4e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Checks, before any work, that files can be written into `dir` (creating it): a long
/// computation must not end in "cannot write". The probe file is removed again.
pub fn writable_dir(dir: &std::path::Path, option: &str) -> anyhow::Result<()> {
    let dir = if dir.as_os_str().is_empty() {
        std::path::Path::new(".")
    } else {
        dir
    };
    let fail =
        |e: std::io::Error| anyhow::anyhow!("cannot write into {} ({e}); choose another {option}", dir.display());
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(format!(".fopid-write-check-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(fail)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// `writable_dir` for the folder a file goes into.
pub fn writable_file(path: &std::path::Path, option: &str) -> anyhow::Result<()> {
    writable_dir(path.parent().unwrap_or(std::path::Path::new(".")), option)
}
