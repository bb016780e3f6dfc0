//! `fopid simulate`: the paper's scheduling scenarios, comparison, metrics and plots on top
//! of the general FMI 2.0 co-simulation master (the `fmi-master` crate, re-exported here).

pub use fmi_master::{description, loader, run, signals, system, MasterError};
pub mod metrics;
pub mod plot;
pub mod scenario;
pub mod tables;

use crate::out::number;
use loader::LogSink;
use metrics::{Comparison, RunMetrics};
use rayon::prelude::*;
use run::{RunOptions, StopReason, Trajectories};
use scenario::Realization;
use serde::Serialize;
use std::path::{Path, PathBuf};
use system::System;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Controller {
    Pid,
    Fopid,
}

impl Controller {
    pub fn parse(s: &str) -> Result<Controller, MasterError> {
        match s.trim().to_lowercase().as_str() {
            "pid" => Ok(Controller::Pid),
            "fopid" => Ok(Controller::Fopid),
            other => Err(MasterError::Config(format!(
                "--compare: unknown controller {other:?}; use pid, fopid or pid,fopid"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Controller::Pid => "pid",
            Controller::Fopid => "fopid",
        }
    }
}

pub struct SimulateOptions {
    pub compare: Vec<Controller>,
    pub runs: usize,
    pub seed: Option<u64>,
    pub out: PathBuf,
    pub quiet: bool,
    pub sink: LogSink,
}

#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    pub seed: Option<u64>,
    pub controller: Option<Controller>,
    pub rows: usize,
    pub stopped: Option<StopReason>,
    /// An FMU ended the simulation early, cleanly (see `run::Ended`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ended: Option<run::Ended>,
    pub metrics: Option<RunMetrics>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RealizationReport {
    pub seed: Option<u64>,
    pub realization: Option<Realization>,
    pub runs: Vec<RunReport>,
    pub comparison: Option<Comparison>,
}

/// The distribution over seeds of one metric's FOPID/PID ratio.
#[derive(Clone, Debug, Serialize)]
pub struct RatioDistribution {
    pub metric: metrics::Metric,
    pub min: f64,
    pub q25: f64,
    pub median: f64,
    pub q75: f64,
    pub max: f64,
    /// Realizations in which the FOPID's sum over the switch segments was smaller.
    pub fopid_smaller_in_runs: usize,
    /// Realizations with a ratio (those counted above).
    pub runs: usize,
    /// Realizations without one: the PID's sum over the switch segments is 0 (no overshoot
    /// at any switch, say) or there was no switch, so FOPID/PID is undefined.
    pub left_out: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct SimulateReport {
    pub system: PathBuf,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// The unit of each CSV column that has one (from the model descriptions or the
    /// system's `[units]`): the CSV keeps fmpy's plain names, its units are here.
    pub units: std::collections::BTreeMap<String, String>,
    pub files: Vec<PathBuf>,
    pub realizations: Vec<RealizationReport>,
    pub distribution: Vec<RatioDistribution>,
}

impl SimulateReport {
    /// The runs whose loop diverged in some segment: (seed, controller name).
    pub fn diverged(&self) -> Vec<(Option<u64>, String)> {
        self.realizations
            .iter()
            .flat_map(|r| {
                r.runs
                    .iter()
                    .filter(|x| x.metrics.as_ref().is_some_and(|m| m.whole.diverged))
                    .map(|x| {
                        (
                            x.seed,
                            x.controller
                                .map(|c| c.name().to_string())
                                .unwrap_or_else(|| "run".into()),
                        )
                    })
            })
            .collect()
    }

    /// The runs an FMU ended early (a clean end, not a failure).
    pub fn ended(&self) -> Vec<&run::Ended> {
        self.realizations
            .iter()
            .flat_map(|r| r.runs.iter().filter_map(|x| x.ended.as_ref()))
            .collect()
    }

    pub fn stopped(&self) -> Vec<&StopReason> {
        self.realizations
            .iter()
            .flat_map(|r| r.runs.iter().filter_map(|x| x.stopped.as_ref()))
            .collect()
    }
}

struct Outcome {
    report: RealizationReport,
    trajectories: Vec<(Option<Controller>, Trajectories)>,
}

fn run_realization(
    system: &System,
    tables: &tables::PaperTables,
    seed: Option<u64>,
    controllers: &[Option<Controller>],
    sink: &LogSink,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<Outcome, MasterError> {
    let realization = match (&tables.scenario, seed) {
        (Some(s), Some(seed)) => Some(s.realize(seed, system.step, system.steps)),
        _ => None,
    };
    let events = match &realization {
        Some(r) => tables.scenario_signals(system, r)?,
        None => Vec::new(),
    };
    let mut runs = Vec::new();
    let mut trajectories = Vec::new();
    for &controller in controllers {
        let mut overrides = Vec::new();
        if let Some(c) = controller {
            let cmp = tables.compare.as_ref().expect("checked before");
            let v = system.resolve_name(&cmp.variable)?;
            let code = match c {
                Controller::Pid => cmp.pid,
                Controller::Fopid => cmp.fopid,
            };
            overrides.push((v, tables::code_value(v.ty, code)));
        }
        let traj = run::run(
            system,
            RunOptions {
                overrides,
                events: events.clone(),
                sink: sink.clone(),
                progress: progress.map(|pb| {
                    let pb = pb.clone();
                    std::sync::Arc::new(move |n: u64| pb.inc(n)) as run::Progress
                }),
            },
        )?;
        let metrics = tables.metrics.as_ref().map(|m| {
            let col = |n: &str| traj.column(n).unwrap_or_default();
            let (t, r, y, u) = (col("time"), col(&m.setpoint), col(&m.output), col(&m.control));
            let switches = match &realization {
                Some(real) => real.switch_steps(),
                None => (1..r.len()).filter(|&k| r[k] != r[k - 1]).collect(),
            };
            metrics::compute(&t, &r, &y, &u, system.step, &switches)
        });
        runs.push(RunReport {
            seed,
            controller,
            rows: traj.rows(),
            stopped: traj.stopped.clone(),
            ended: traj.ended.clone(),
            metrics,
        });
        trajectories.push((controller, traj));
    }
    let comparison = match (
        runs.iter().find(|r| r.controller == Some(Controller::Pid)),
        runs.iter().find(|r| r.controller == Some(Controller::Fopid)),
    ) {
        (Some(p), Some(f)) => match (&p.metrics, &f.metrics) {
            (Some(pm), Some(fm)) => Some(metrics::compare(pm, fm)),
            _ => None,
        },
        _ => None,
    };
    Ok(Outcome {
        report: RealizationReport {
            seed,
            realization,
            runs,
            comparison,
        },
        trajectories,
    })
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

fn distribution(realizations: &[RealizationReport]) -> Vec<RatioDistribution> {
    metrics::COMPARED
        .iter()
        .filter_map(|&m| {
            let mut ratios = Vec::new();
            let mut smaller = 0;
            let mut left_out = 0;
            for r in realizations {
                if let Some(mc) = r
                    .comparison
                    .as_ref()
                    .and_then(|c| c.metrics.iter().find(|x| x.metric == m))
                {
                    if mc.ratio.is_finite() {
                        ratios.push(mc.ratio);
                        if mc.fopid < mc.pid {
                            smaller += 1;
                        }
                    } else {
                        left_out += 1;
                    }
                }
            }
            if ratios.is_empty() {
                return None;
            }
            ratios.sort_by(f64::total_cmp);
            Some(RatioDistribution {
                metric: m,
                min: ratios[0],
                q25: quantile(&ratios, 0.25),
                median: quantile(&ratios, 0.5),
                q75: quantile(&ratios, 0.75),
                max: ratios[ratios.len() - 1],
                fopid_smaller_in_runs: smaller,
                runs: ratios.len(),
                left_out,
            })
        })
        .collect()
}

/// Loads the system, runs it (per controller, per seed), writes CSV, plots and metrics JSON.
pub fn simulate(system_path: &Path, options: &SimulateOptions) -> Result<SimulateReport, MasterError> {
    let mut system = System::load(system_path, &tables::TABLES)?;
    let tables = tables::PaperTables::read(&mut system)?;
    if options.runs == 0 {
        return Err(MasterError::Config("--runs must be at least 1".into()));
    }
    crate::out::writable_dir(&options.out, "--out").map_err(|e| MasterError::Config(format!("{e:#}")))?;
    if (tables.metrics.is_some() || tables.scenario.is_some())
        && (system.last_step != system.step || system.record_every != 1 || system.record.is_empty())
    {
        return Err(MasterError::Config(format!(
            "{}: the [scenario] and [metrics] tables need every communication point recorded at a fixed step: a \
             stop time t0 + n·step, no output_interval and a record list (the metrics integrate over every step)",
            system_path.display()
        )));
    }
    if !options.compare.is_empty() && tables.compare.is_none() {
        return Err(MasterError::Config(format!(
            "--compare needs a [compare] table in {} naming the parameter that selects the controller, e.g.\n\
             [compare]\nvariable = \"controller.controllerType\"\npid = 0\nfopid = 1",
            system_path.display()
        )));
    }
    if let Some(c) = options
        .compare
        .iter()
        .enumerate()
        .find_map(|(i, c)| options.compare[..i].contains(c).then_some(c))
    {
        return Err(MasterError::Config(format!(
            "--compare names {} twice; name each controller once, e.g. pid,fopid",
            c.name()
        )));
    }
    if options.seed.is_some() && tables.scenario.is_none() {
        return Err(MasterError::Config(format!(
            "--seed sets the seed of the [scenario], and {} has none: nothing in the run is random",
            system_path.display()
        )));
    }
    let controllers: Vec<Option<Controller>> = if options.compare.is_empty() {
        vec![None]
    } else {
        options.compare.iter().map(|&c| Some(c)).collect()
    };
    let base_seed = options.seed.or(tables.scenario.as_ref().map(|s| s.seed));
    let seeds: Vec<Option<u64>> = match base_seed {
        Some(s) if tables.scenario.is_some() => (0..options.runs as u64).map(|i| Some(s.wrapping_add(i))).collect(),
        _ => vec![None; options.runs.min(1)],
    };
    if options.runs > 1 && tables.scenario.is_none() {
        return Err(MasterError::Config(
            "--runs > 1 needs a [scenario] (each run is one random realization)".into(),
        ));
    }
    let total = seeds.len() * controllers.len() * system.steps;
    let progress = (!options.quiet).then(|| crate::pipeline::progress(total, "simulating", false));
    let one = |(i, &seed): (usize, &Option<u64>)| {
        let mut o = run_realization(&system, &tables, seed, &controllers, &options.sink, progress.as_ref())?;
        if i > 0 {
            // Only the first realization's trajectories are written; keep memory flat.
            o.trajectories.clear();
        }
        Ok(o)
    };
    // An FMU that may be instantiated only once per process cannot run realizations in parallel.
    let sequential = system.instances.iter().any(|i| i.fmu.once_per_process);
    let outcomes: Vec<Result<Outcome, MasterError>> = if sequential {
        seeds.iter().enumerate().map(one).collect()
    } else {
        seeds.par_iter().enumerate().map(one).collect()
    };
    if let Some(pb) = &progress {
        pb.finish_and_clear();
    }
    let mut outcomes = outcomes.into_iter().collect::<Result<Vec<_>, _>>()?;
    std::fs::create_dir_all(&options.out)
        .map_err(|e| MasterError::Io(format!("cannot create {}: {e}", options.out.display())))?;
    let stem = system_path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("system")
        .to_string();
    let mut files = Vec::new();
    let first = &outcomes[0];
    // `record = []`: nothing recorded, so no CSV and no figure (the metrics JSON still is).
    let recorded = !system.record.is_empty();
    for (controller, traj) in first.trajectories.iter().filter(|_| recorded) {
        let name = match controller {
            Some(c) => format!("{stem}-{}.csv", c.name()),
            None => format!("{stem}.csv"),
        };
        let path = options.out.join(name);
        traj.write_csv(&path)?;
        files.push(path);
    }
    let titles: Vec<String> = first
        .trajectories
        .iter()
        .map(
            |(c, _)| match (c, tables.metrics.as_ref().and_then(|m| m.title.as_ref())) {
                (Some(Controller::Pid), None) => "RBF-scheduled PID (gain scheduling, Fig. 11)".to_string(),
                (Some(Controller::Fopid), None) => {
                    "RBF-scheduled FOPID (gain and order scheduling, Fig. 12)".to_string()
                }
                (Some(Controller::Pid), Some(t)) => format!("{t}: RBF-scheduled PID (gain scheduling)"),
                (Some(Controller::Fopid), Some(t)) => format!("{t}: RBF-scheduled FOPID (gain and order scheduling)"),
                (None, Some(t)) => t.clone(),
                (None, None) => stem.clone(),
            },
        )
        .collect();
    let columns: Vec<(&str, &Trajectories)> = titles
        .iter()
        .map(|s| s.as_str())
        .zip(first.trajectories.iter().map(|(_, t)| t))
        .collect();
    let path = options.out.join(format!("{stem}.svg"));
    match &tables.metrics {
        _ if !recorded => {}
        Some(m) => {
            let switch_times: Vec<f64> = match &first.report.realization {
                Some(r) => r
                    .switch_steps()
                    .iter()
                    .map(|&k| system.start + k as f64 * system.step)
                    .collect(),
                None => Vec::new(),
            };
            plot::scenario_figure(&path, &columns, m, &switch_times).map_err(|e| in_file(&path, e))?;
        }
        None => plot::recorded_figure(&path, &columns).map_err(|e| in_file(&path, e))?,
    }
    if recorded {
        files.push(path);
    }
    let first_units = first
        .trajectories
        .first()
        .map(|(_, t)| t.unit_map())
        .unwrap_or_default();
    let realizations: Vec<RealizationReport> = outcomes.drain(..).map(|o| o.report).collect();
    let distribution = distribution(&realizations);
    let metrics_path = options.out.join(format!("{stem}-metrics.json"));
    files.push(metrics_path.clone());
    let report = SimulateReport {
        system: system_path.to_path_buf(),
        start: system.start,
        stop: system.stop,
        step: system.step,
        units: first_units,
        files,
        realizations,
        distribution,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| MasterError::Io(e.to_string()))?;
    std::fs::write(&metrics_path, json + "\n")
        .map_err(|e| MasterError::Io(format!("cannot write {}: {e}", metrics_path.display())))?;
    Ok(report)
}

/// A figure's error with the file it was for.
fn in_file(path: &Path, e: MasterError) -> MasterError {
    MasterError::Io(format!("cannot write {}: {e}", path.display()))
}

/// The report as text: per realization the comparison table, with --runs the distribution.
fn ratio_text(v: f64) -> String {
    number(v, 3)
}

pub fn summary(report: &SimulateReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "system {} : t = {} .. {} s, step {} s",
        report.system.display(),
        report.start,
        report.stop,
        report.step
    );
    for r in report
        .realizations
        .iter()
        .take(if report.realizations.len() > 1 { 0 } else { 1 })
    {
        for run in &r.runs {
            let who = run
                .controller
                .map(|c| c.name().to_uppercase())
                .unwrap_or_else(|| "run".into());
            if let Some(m) = &run.metrics {
                let _ = writeln!(
                    s,
                    "{who:>6}: {} segments, ITAE {}, ISE {}, ISCO {}, TV(u) {}, max u jump {}{}",
                    m.segments.len(),
                    number(m.whole.itae, 4),
                    number(m.whole.ise, 4),
                    number(m.whole.isco, 4),
                    number(m.whole.total_variation, 4),
                    number(m.whole.u_jump.unwrap_or(f64::NAN), 4),
                    if m.whole.diverged { "  DIVERGED" } else { "" }
                );
            } else {
                let _ = writeln!(s, "{who:>6}: {} rows", run.rows);
            }
        }
        if let Some(c) = &r.comparison {
            let _ = writeln!(
                s,
                "switching transients over {} switches (sum over the segments after each switch):",
                c.switches
            );
            let _ = writeln!(
                s,
                "  {:<16} {:>12} {:>12} {:>12}  FOPID smaller in",
                "metric", "PID", "FOPID", "FOPID/PID"
            );
            for m in &c.metrics {
                let _ = writeln!(
                    s,
                    "  {:<16} {:>12} {:>12} {:>12}  {}/{}",
                    m.metric,
                    number(m.pid, 4),
                    number(m.fopid, 4),
                    ratio_text(m.ratio),
                    m.fopid_smaller_in,
                    c.switches
                );
            }
        }
    }
    if report.realizations.len() > 1 {
        let _ = writeln!(
            s,
            "FOPID/PID ratio of the switching transients over {} realizations:",
            report.realizations.len()
        );
        let _ = writeln!(
            s,
            "  {:<16} {:>8} {:>8} {:>8} {:>8} {:>8}  FOPID smaller in",
            "metric", "min", "q25", "median", "q75", "max"
        );
        for d in &report.distribution {
            let left = if d.left_out > 0 {
                format!(
                    " ({} left out: no finite ratio, a sum over the switch segments being 0 or not finite)",
                    d.left_out
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "  {:<16} {:>8} {:>8} {:>8} {:>8} {:>8}  {}/{} runs{left}",
                d.metric,
                ratio_text(d.min),
                ratio_text(d.q25),
                ratio_text(d.median),
                ratio_text(d.q75),
                ratio_text(d.max),
                d.fopid_smaller_in_runs,
                d.runs
            );
        }
    }
    let diverged = report.diverged();
    let runs: usize = report.realizations.iter().map(|r| r.runs.len()).sum();
    let realizations = report.realizations.len();
    let counted = if runs == 1 {
        "1 run".to_string()
    } else if realizations > 1 && runs != realizations {
        format!("{realizations} realizations, {runs} runs")
    } else {
        format!("{runs} runs")
    };
    let judged = report
        .realizations
        .iter()
        .flat_map(|r| &r.runs)
        .any(|r| r.metrics.is_some());
    if !judged {
        let _ = writeln!(
            s,
            "no loop judged ({counted}; the system file has no [metrics] table naming a set-point, output and control)"
        );
    } else if diverged.is_empty() {
        let _ = writeln!(s, "no loop diverged ({counted})");
    } else {
        let _ = writeln!(
            s,
            "DIVERGED: {} of {runs} runs have a segment whose loop diverged (non-finite, |e| > 1e3, or a growing error envelope):",
            diverged.len()
        );
        for (seed, who) in diverged.iter().take(20) {
            let _ = writeln!(s, "  seed {}, {who}", seed.map_or("-".into(), |v| v.to_string()));
        }
        if diverged.len() > 20 {
            let _ = writeln!(s, "  ... and {} more (see the metrics JSON)", diverged.len() - 20);
        }
    }
    for f in &report.files {
        let _ = writeln!(s, "wrote {}", f.display());
    }
    s
}
