//! The offline pipeline of the paper: reduce the 38 test-bench plants (eq. 1), tune a PID
//! and a FOPID on each reduced model (eq. 8), train the two RBF networks (eqs. 9-10).
//! The results are the JSON files in `data/` that every later command reads.

use anyhow::{bail, Context, Result};
use controller_science::rbf::{RbfNetwork, DEFAULT_SPACING};
pub use controller_science::schedule::{
    soptd_input, MapScheduler, RbfScheduler, Scheduler, FOPID_OUTPUTS, PID_OUTPUTS,
};
use controller_science::tuning::{self, closed_loop, TunedController, TuningSettings};
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressStyle};
use plant_science::{reduce, Family, Plant, Process, ReductionOptions, SoptdModel};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One reduced plant, as in `data/reduced.json`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReducedPlant {
    pub family: u8,
    pub parameter: f64,
    #[serde(flatten)]
    pub model: SoptdModel,
    pub j_nyquist: f64,
    pub step_error: f64,
}

impl ReducedPlant {
    pub fn plant(&self) -> Result<Plant> {
        Ok(Plant::test_bench(
            Family::from_number(self.family as i64)?,
            self.parameter,
        )?)
    }
}

/// One tuned plant, an entry of `data/tuned.json`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TunedPlant {
    pub family: u8,
    pub parameter: f64,
    #[serde(flatten)]
    pub model: SoptdModel,
    /// The horizon T of eq. 8 for this plant.
    pub horizon: f64,
    pub pid: TunedController,
    pub fopid: TunedController,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TunedFile {
    pub settings: TuningSettings,
    pub seed: u64,
    pub plants: Vec<TunedPlant>,
}

/// The shipped `data/` files, built into the binary: a default path `data/NAME` that does
/// not exist where `fopid` runs falls back to them, so the CLI works from any directory (and
/// installed with `cargo install --path tools`). A path that exists always wins.
const SHIPPED: [(&str, &str); 7] = [
    ("data/reduced.json", include_str!("../../data/reduced.json")),
    ("data/tuned.json", include_str!("../../data/tuned.json")),
    ("data/rbf.json", include_str!("../../data/rbf.json")),
    (
        "data/training-reduced.json",
        include_str!("../../data/training-reduced.json"),
    ),
    (
        "data/training-tuned.json",
        include_str!("../../data/training-tuned.json"),
    ),
    ("data/schedule.json", include_str!("../../data/schedule.json")),
    (
        "data/schedule-report.json",
        include_str!("../../data/schedule-report.json"),
    ),
];

/// The shipped copy of `name` (`data/NAME`) built into the binary.
pub fn shipped(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The text of `path`, or of the shipped copy for a default `data/` path missing here. A
/// `data/NAME` here that differs from the built-in copy is used, with a note on stderr
/// (once per file): the pipeline reads what its previous step wrote, and a stray
/// `./data/schedule.json` does not replace the built-in map unnoticed.
pub fn read_text(path: &Path) -> Result<String> {
    match std::fs::read_to_string(path) {
        Ok(text) => {
            if let Some((name, built_in)) = SHIPPED.iter().find(|(name, _)| Path::new(name) == path) {
                if *built_in != text {
                    note_once(format!(
                        "note: using {name} of this directory, which differs from the copy built into fopid \
                         (give it as ./{name} to use it without this note; run fopid elsewhere for the built-in one)"
                    ));
                }
            }
            Ok(text)
        }
        Err(e) => {
            if let Some((_, text)) = SHIPPED.iter().find(|(name, _)| Path::new(name) == path) {
                return Ok(text.to_string());
            }
            Err(e).with_context(|| {
                format!(
                    "cannot read {} (run the pipeline step that writes it, or pass another path)",
                    path.display()
                )
            })
        }
    }
}

/// Prints a note on stderr the first time it is given.
fn note_once(note: String) {
    static SAID: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let mut said = SAID.lock().unwrap_or_else(|e| e.into_inner());
    if !said.contains(&note) {
        eprintln!("{note}");
        said.push(note);
    }
}

pub fn read_json<T: for<'a> Deserialize<'a>>(path: &Path) -> Result<T> {
    let text = read_text(path)?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a valid file of this kind", path.display()))
}

pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
    }
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    // A file that already holds these bytes is left alone: the shipped data/ is built into
    // the binary, and rewriting it unchanged would make cargo rebuild `fopid`.
    if std::fs::read(path).is_ok_and(|old| old == text.as_bytes()) {
        return Ok(());
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// The scheduler of the controller FMU: the generalizing maps and the paper's networks.
pub fn load_scheduler(schedule: &Path, rbf: &Path) -> Result<Scheduler> {
    let maps =
        MapScheduler::from_json(&read_text(schedule)?).map_err(|e| anyhow::anyhow!("{}: {e}", schedule.display()))?;
    let paper = RbfScheduler::from_json(&read_text(rbf)?).map_err(|e| anyhow::anyhow!("{}: {e}", rbf.display()))?;
    Ok(Scheduler { maps, paper })
}

/// Progress for a log, where stderr is no terminal (CI, `2> log`): the bar's line as plain
/// text, the first at once and then at most one every `LOG_INTERVAL`.
#[derive(Debug, Default)]
struct LogLines {
    state: std::sync::Mutex<(String, Option<std::time::Instant>)>,
}

const LOG_INTERVAL: std::time::Duration = std::time::Duration::from_secs(10);

impl indicatif::TermLike for LogLines {
    fn width(&self) -> u16 {
        100
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.state.lock().expect("not poisoned").0.push_str(s);
        Ok(())
    }
    fn clear_line(&self) -> std::io::Result<()> {
        self.state.lock().expect("not poisoned").0.clear();
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        let mut state = self.state.lock().expect("not poisoned");
        let (line, last) = &mut *state;
        if !line.trim().is_empty() && last.is_none_or(|t| t.elapsed() >= LOG_INTERVAL) {
            eprintln!("{}", line.trim_end());
            *last = Some(std::time::Instant::now());
        }
        line.clear();
        Ok(())
    }
}

pub fn progress(len: usize, what: &str, quiet: bool) -> ProgressBar {
    use std::io::IsTerminal;
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::new(len as u64)
    } else {
        ProgressBar::with_draw_target(
            Some(len as u64),
            indicatif::ProgressDrawTarget::term_like_with_hz(Box::new(LogLines::default()), 1),
        )
    };
    // The ETA from the mean rate since the start: indicatif's own {eta} follows the last
    // seconds' rate, which jumps (48 s, 8 min, 2 min) when items cost very different times
    // (a P1(40) loop is 20 times a P3 loop's).
    bar.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {mean_eta})")
            .expect("static template")
            .with_key(
                "mean_eta",
                |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(
                        w,
                        "{}",
                        mean_eta(state.elapsed().as_secs_f64(), state.pos(), state.len())
                    );
                },
            )
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// The time left at the mean rate so far: `elapsed (len - done) / done`, "?" before the
/// first item ends.
pub fn mean_eta(elapsed: f64, done: u64, len: Option<u64>) -> String {
    match len {
        Some(len) if done > 0 => {
            let left = elapsed * len.saturating_sub(done) as f64 / done as f64;
            let s = left.round() as u64;
            if s >= 60 {
                format!("{}m {:02}s", s / 60, s % 60)
            } else {
                format!("{s}s")
            }
        }
        _ => "?".into(),
    }
}

/// A seed for one plant, independent of the order threads take the plants in.
pub fn plant_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index as u64 * 1_000_003)
}

pub fn reduce_one(plant: &Plant, options: &ReductionOptions) -> ReducedPlant {
    let r = reduce(&plant.process(), options);
    ReducedPlant {
        family: plant.family().number(),
        parameter: plant.parameter(),
        model: r.model,
        j_nyquist: r.j_nyquist,
        step_error: r.step_error,
    }
}

pub fn reduce_all(plants: &[Plant], options: &ReductionOptions, quiet: bool) -> Vec<ReducedPlant> {
    let labelled: Vec<(Process, u8, f64)> = plants
        .iter()
        .map(|p| (p.process(), p.family().number(), p.parameter()))
        .collect();
    reduce_processes(&labelled, options, 0, "reduce", quiet)
}

/// Reduces processes labelled (process, family, parameter) in parallel; process i takes the
/// seed `plant_seed(options.seed, offset + i)`, whatever thread runs it.
pub fn reduce_processes(
    processes: &[(Process, u8, f64)],
    options: &ReductionOptions,
    offset: usize,
    what: &str,
    quiet: bool,
) -> Vec<ReducedPlant> {
    let bar = progress(processes.len(), what, quiet);
    let out = processes
        .par_iter()
        .enumerate()
        .progress_with(bar.clone())
        .map(|(i, (process, family, parameter))| {
            let r = reduce(
                process,
                &ReductionOptions {
                    seed: plant_seed(options.seed, offset + i),
                    ..*options
                },
            );
            ReducedPlant {
                family: *family,
                parameter: *parameter,
                model: r.model,
                j_nyquist: r.j_nyquist,
                step_error: r.step_error,
            }
        })
        .collect();
    bar.finish_and_clear();
    out
}

/// Tunes both controllers on one reduced plant and evaluates them on the full process.
pub fn tune_one(reduced: &ReducedPlant, full: Option<&Process>, settings: &TuningSettings, seed: u64) -> TunedPlant {
    let (mut pid, mut fopid) = tuning::tune_both(&reduced.model, settings, seed);
    let horizon = settings.cost.horizon(&reduced.model);
    if let Some(process) = full {
        pid.j_full = Some(closed_loop(process, &pid.params, &settings.cost, horizon, None).j);
        fopid.j_full = Some(closed_loop(process, &fopid.params, &settings.cost, horizon, None).j);
    }
    TunedPlant {
        family: reduced.family,
        parameter: reduced.parameter,
        model: reduced.model,
        horizon,
        pid,
        fopid,
    }
}

pub fn tune_all(reduced: &[ReducedPlant], settings: &TuningSettings, seed: u64, quiet: bool) -> Result<TunedFile> {
    let processes: Vec<Process> = reduced
        .iter()
        .map(|r| Ok(r.plant()?.process()))
        .collect::<Result<_>>()?;
    Ok(TunedFile {
        settings: settings.clone(),
        seed,
        plants: tune_processes(reduced, &processes, settings, seed, 0, "tune", quiet),
    })
}

/// Tunes each reduced plant in parallel, J_full on its process; plant i takes the seed
/// `plant_seed(seed, offset + i)`, whatever thread runs it.
pub fn tune_processes(
    reduced: &[ReducedPlant],
    processes: &[Process],
    settings: &TuningSettings,
    seed: u64,
    offset: usize,
    what: &str,
    quiet: bool,
) -> Vec<TunedPlant> {
    let bar = progress(reduced.len(), what, quiet);
    let tuned = reduced
        .par_iter()
        .zip(processes.par_iter())
        .enumerate()
        .progress_with(bar.clone())
        .map(|(i, (r, p))| tune_one(r, Some(p), settings, plant_seed(seed, offset + i)))
        .collect();
    bar.finish_and_clear();
    tuned
}

pub fn train(tuned: &TunedFile) -> Result<RbfScheduler> {
    if tuned.plants.is_empty() {
        bail!("the tuned set is empty: run `fopid tune` first");
    }
    let inputs: Vec<[f64; 4]> = tuned.plants.iter().map(|p| soptd_input(&p.model)).collect();
    let s = &tuned.settings;
    let g = [s.gain_bounds.0, s.gain_bounds.1];
    let o = [s.order_bounds.0, s.order_bounds.1];
    let pid_targets: Vec<Vec<f64>> = tuned
        .plants
        .iter()
        .map(|p| p.pid.params.to_vec()[..3].to_vec())
        .collect();
    let fopid_targets: Vec<Vec<f64>> = tuned.plants.iter().map(|p| p.fopid.params.to_vec()).collect();
    Ok(RbfScheduler {
        cost: s.cost,
        pid: RbfNetwork::train(&inputs, &pid_targets, &PID_OUTPUTS, &[g, g, g], DEFAULT_SPACING)?,
        fopid: RbfNetwork::train(
            &inputs,
            &fopid_targets,
            &FOPID_OUTPUTS,
            &[g, g, g, o, o],
            DEFAULT_SPACING,
        )?,
    })
}

#[cfg(test)]
mod tests {
    use super::mean_eta;

    #[test]
    fn the_eta_is_the_mean_rate_so_far() {
        assert_eq!(mean_eta(5.0, 0, Some(10)), "?");
        // 4 of 10 in 40 s: 60 s left at the same mean rate.
        assert_eq!(mean_eta(40.0, 4, Some(10)), "1m 00s");
        assert_eq!(mean_eta(10.0, 5, Some(10)), "10s");
        assert_eq!(mean_eta(10.0, 10, Some(10)), "0s");
    }
}
