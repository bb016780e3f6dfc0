//! `fopid simulate`: the paper's scheduling scenarios, comparison, metrics and plots on top
//! of the general FMI 2.0 co-simulation master (the `fmi-master` crate, re-exported here).

pub use fmi_master::{description, loader, run, signals, system, MasterError};
pub mod metrics;
pub mod plot;
pub mod process_scenario;
pub mod scenario;
pub mod tables;

use crate::out::number;
use loader::LogSink;
use metrics::{Comparison, ProcessMetric, ProcessMetrics, RunMetrics};
use process_scenario::{Cause, ProcessRealization};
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
    /// One PID for every operating point: `[compare.fixed-pid]`'s start values.
    #[serde(rename = "fixed-pid")]
    FixedPid,
}

impl Controller {
    pub fn parse(s: &str) -> Result<Controller, MasterError> {
        match s.trim().to_lowercase().as_str() {
            "pid" => Ok(Controller::Pid),
            "fopid" => Ok(Controller::Fopid),
            "fixed-pid" | "fixed" => Ok(Controller::FixedPid),
            other => Err(MasterError::Config(format!(
                "--compare: unknown controller {other:?}; use pid, fopid, fixed-pid or a list such as pid,fopid"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Controller::Pid => "pid",
            Controller::Fopid => "fopid",
            Controller::FixedPid => "fixed-pid",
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
    /// With a `[process-scenario]`: the process's metrics of the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub process: Option<ProcessMetrics>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RealizationReport {
    pub seed: Option<u64>,
    pub realization: Option<Realization>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub process_realization: Option<ProcessRealization>,
    pub runs: Vec<RunReport>,
    pub comparison: Option<Comparison>,
    /// With a fixed PID among the runs of a `[process-scenario]`: each other controller's
    /// process metrics over the fixed PID's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub versus_fixed: Vec<FixedRatio>,
    /// The controller with the smallest ITAE in this realization (a process scenario).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smallest_itae: Option<Controller>,
}

/// A controller's process metric over the fixed PID's in one realization.
#[derive(Clone, Debug, Serialize)]
pub struct FixedRatio {
    pub controller: Controller,
    pub metric: ProcessMetric,
    pub fixed: f64,
    pub value: f64,
    /// value / fixed: below 1, the controller did better than the fixed PID.
    pub ratio: f64,
}

/// Quantiles of a sample.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Spread {
    pub min: f64,
    pub q25: f64,
    pub median: f64,
    pub q75: f64,
    pub max: f64,
}

impl Spread {
    /// The five numbers as the summary's columns (8 wide each, one space apart).
    fn cells(&self) -> String {
        [self.min, self.q25, self.median, self.q75, self.max]
            .map(|v| format!("{:>8}", ratio_text(v)))
            .join(" ")
    }

    /// Of a sample, sorted here (None when it is empty).
    pub fn of(mut values: Vec<f64>) -> Option<Spread> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        Some(Spread {
            min: values[0],
            q25: quantile(&values, 0.25),
            median: quantile(&values, 0.5),
            q75: quantile(&values, 0.75),
            max: values[values.len() - 1],
        })
    }
}

/// The distribution over realizations of a controller's process metric over the fixed PID's.
#[derive(Clone, Debug, Serialize)]
pub struct FixedRatioDistribution {
    pub controller: Controller,
    pub metric: ProcessMetric,
    #[serde(flatten)]
    pub spread: Spread,
    /// Realizations in which the controller's value was smaller than the fixed PID's.
    pub smaller_in_runs: usize,
    pub runs: usize,
    /// Realizations without a finite ratio (the fixed PID's value 0 or undefined).
    pub left_out: usize,
}

/// The distribution over seeds of one metric's FOPID/PID ratio.
#[derive(Clone, Debug, Serialize)]
pub struct RatioDistribution {
    pub metric: metrics::Metric,
    #[serde(flatten)]
    pub spread: Spread,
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
    /// With a fixed PID in a process scenario: the ratios' distributions.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub versus_fixed: Vec<FixedRatioDistribution>,
    /// With a process scenario and several controllers: in how many realizations each had
    /// the smallest ITAE.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub smallest_itae_in: Vec<(Controller, usize)>,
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
    let process = match (&tables.process_scenario, seed) {
        (Some(s), Some(seed)) => Some(s.realize(seed, system.start, system.stop)),
        _ => None,
    };
    let events = match (&realization, &process) {
        (Some(r), _) => tables.scenario_signals(system, r)?,
        (None, Some(p)) => tables.process_signals(system, p)?,
        (None, None) => Vec::new(),
    };
    let segments = process
        .as_ref()
        .map(|p| p.segments(system.start, system.step, system.steps));
    let mut runs = Vec::new();
    let mut trajectories = Vec::new();
    for &controller in controllers {
        let mut overrides = Vec::new();
        if let Some(c) = controller {
            let cmp = tables.compare.as_ref().expect("checked before");
            let v = system.resolve_name(&cmp.variable)?;
            let code = match c {
                Controller::Pid | Controller::FixedPid => cmp.pid,
                Controller::Fopid => cmp.fopid,
            };
            overrides.push((v, tables::code_value(v.ty, code)));
            if c == Controller::FixedPid {
                overrides.extend(tables.fixed_pid_starts(system)?);
            }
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
            let switches = match (&realization, &segments) {
                (Some(real), _) => real.switch_steps(),
                (None, Some(seg)) => seg.iter().map(|s| s.0).collect(),
                (None, None) => (1..r.len()).filter(|&k| r[k] != r[k - 1]).collect(),
            };
            let judge = metrics::Judge {
                envelope_min: (m.envelope_min / system.step).round() as usize,
                envelope_floor: m.envelope_floor,
            };
            let run = metrics::compute_judged(&t, &r, &y, &u, system.step, &switches, judge);
            let process = segments.as_ref().map(|seg| {
                let causes: Vec<Cause> = seg.iter().map(|s| s.1).collect();
                metrics::process_metrics(&run, &y, &r, &u, system.step, &causes, m.limits)
            });
            (run, process)
        });
        let (metrics, process_metrics) = match metrics {
            Some((run, process)) => (Some(run), process),
            None => (None, None),
        };
        runs.push(RunReport {
            seed,
            controller,
            rows: traj.rows(),
            stopped: traj.stopped.clone(),
            ended: traj.ended.clone(),
            metrics,
            process: process_metrics,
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
    let versus_fixed = versus_fixed(&runs);
    let smallest_itae = runs
        .iter()
        .filter_map(|r| Some((r.controller?, r.process.as_ref()?.itae)))
        .filter(|_| runs.len() > 1)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c);
    Ok(Outcome {
        report: RealizationReport {
            seed,
            realization,
            process_realization: process,
            runs,
            comparison,
            versus_fixed,
            smallest_itae,
        },
        trajectories,
    })
}

/// Every other controller's process metrics over the fixed PID's, when it ran.
fn versus_fixed(runs: &[RunReport]) -> Vec<FixedRatio> {
    let Some(fixed) = runs
        .iter()
        .find(|r| r.controller == Some(Controller::FixedPid))
        .and_then(|r| r.process.as_ref())
    else {
        return Vec::new();
    };
    runs.iter()
        .filter(|r| r.controller != Some(Controller::FixedPid))
        .filter_map(|r| Some((r.controller?, r.process.as_ref()?)))
        .flat_map(|(c, m)| {
            ProcessMetric::ALL.iter().filter_map(move |&metric| {
                let (f, v) = (metric.of(fixed)?, metric.of(m)?);
                Some(FixedRatio {
                    controller: c,
                    metric,
                    fixed: f,
                    value: v,
                    ratio: if f > 0.0 { v / f } else { f64::NAN },
                })
            })
        })
        .collect()
}

/// The distributions of `versus_fixed` over the realizations, per controller and metric.
fn fixed_distribution(realizations: &[RealizationReport]) -> Vec<FixedRatioDistribution> {
    let mut keys: Vec<(Controller, ProcessMetric)> = Vec::new();
    for x in realizations.iter().flat_map(|r| &r.versus_fixed) {
        if !keys.contains(&(x.controller, x.metric)) {
            keys.push((x.controller, x.metric));
        }
    }
    keys.into_iter()
        .filter_map(|(controller, metric)| {
            let all: Vec<&FixedRatio> = realizations
                .iter()
                .flat_map(|r| &r.versus_fixed)
                .filter(|x| x.controller == controller && x.metric == metric)
                .collect();
            let finite: Vec<f64> = all.iter().map(|x| x.ratio).filter(|r| r.is_finite()).collect();
            let runs = finite.len();
            Some(FixedRatioDistribution {
                controller,
                metric,
                smaller_in_runs: all.iter().filter(|x| x.ratio.is_finite() && x.value < x.fixed).count(),
                runs,
                left_out: all.len() - runs,
                spread: Spread::of(finite)?,
            })
        })
        .collect()
}

/// In how many realizations each controller had the smallest ITAE.
fn itae_wins(realizations: &[RealizationReport]) -> Vec<(Controller, usize)> {
    let mut wins: Vec<(Controller, usize)> = Vec::new();
    for r in realizations {
        for c in r.runs.iter().filter_map(|x| x.controller) {
            if !wins.iter().any(|w| w.0 == c) {
                wins.push((c, 0));
            }
        }
        if let Some(c) = r.smallest_itae {
            if let Some(w) = wins.iter_mut().find(|w| w.0 == c) {
                w.1 += 1;
            }
        }
    }
    if realizations.iter().all(|r| r.smallest_itae.is_none()) {
        return Vec::new();
    }
    wins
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
            let runs = ratios.len();
            Some(RatioDistribution {
                metric: m,
                spread: Spread::of(ratios)?,
                fopid_smaller_in_runs: smaller,
                runs,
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
    if (tables.metrics.is_some() || tables.scenario.is_some() || tables.process_scenario.is_some())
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
    if options.compare.contains(&Controller::FixedPid) && tables.compare.as_ref().is_some_and(|c| c.fixed_pid.is_none())
    {
        return Err(MasterError::Config(format!(
            "--compare fixed-pid needs a [compare.fixed-pid] table in {} with the start values that make the \
             controller the fixed PID, e.g.\n[compare.fixed-pid]\n\"controller.scheduling\" = false\n\
             \"controller.fixed_Kp\" = 0.26\n\"controller.fixed_Ki\" = 0.034\n\"controller.fixed_Kd\" = 0.74\n\
             (`fopid design` reports the best fixed PID of a design's points)",
            system_path.display()
        )));
    }
    let random = tables.scenario.is_some() || tables.process_scenario.is_some();
    if options.seed.is_some() && !random {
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
    let base_seed = options.seed.or(tables
        .scenario
        .as_ref()
        .map(|s| s.seed)
        .or(tables.process_scenario.as_ref().map(|s| s.seed)));
    let seeds: Vec<Option<u64>> = match base_seed {
        Some(s) if random => (0..options.runs as u64).map(|i| Some(s.wrapping_add(i))).collect(),
        _ => vec![None; options.runs.min(1)],
    };
    if options.runs > 1 && !random {
        return Err(MasterError::Config(
            "--runs > 1 needs a [scenario] or [process-scenario] (each run is one random realization)".into(),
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
                (Some(Controller::FixedPid), None) => "best fixed PID (no scheduling)".to_string(),
                (Some(Controller::FixedPid), Some(t)) => format!("{t}: best fixed PID (no scheduling)"),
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
            let switch_times: Vec<f64> = match (&first.report.realization, &first.report.process_realization) {
                (Some(r), _) => r
                    .switch_steps()
                    .iter()
                    .map(|&k| system.start + k as f64 * system.step)
                    .collect(),
                (None, Some(p)) => p
                    .segments(system.start, system.step, system.steps)
                    .iter()
                    .map(|&(k, _)| system.time(k))
                    .collect(),
                (None, None) => Vec::new(),
            };
            let mark = if tables.process_scenario.is_some() {
                "move"
            } else {
                "switch"
            };
            plot::scenario_figure(&path, &columns, m, &switch_times, mark).map_err(|e| in_file(&path, e))?;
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
    if let (Some(_), Some(m)) = (&tables.process_scenario, &tables.metrics) {
        let csv_path = options.out.join(format!("{stem}-process.csv"));
        write_process_csv(&csv_path, &realizations)?;
        files.push(csv_path);
        let svg_path = options.out.join(format!("{stem}-process.svg"));
        let unit = |name: &str| first_units.get(name).map_or("-", |u| u.as_str()).to_string();
        let title = format!(
            "{}: {} realization(s)",
            m.title.as_deref().unwrap_or(&stem),
            realizations.len()
        );
        plot::process_figure(
            &svg_path,
            &title,
            &process_series(&realizations),
            &unit(&m.output),
            &unit(&m.control),
        )
        .map_err(|e| in_file(&svg_path, e))?;
        files.push(svg_path);
    }
    let distribution = distribution(&realizations);
    let versus_fixed = fixed_distribution(&realizations);
    let smallest_itae_in = itae_wins(&realizations);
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
        versus_fixed,
        smallest_itae_in,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| MasterError::Io(e.to_string()))?;
    std::fs::write(&metrics_path, json + "\n")
        .map_err(|e| MasterError::Io(format!("cannot write {}: {e}", metrics_path.display())))?;
    Ok(report)
}

/// The process metrics of every run, a row per realization and controller.
fn write_process_csv(path: &Path, realizations: &[RealizationReport]) -> Result<(), MasterError> {
    let err = |e: csv::Error| MasterError::Io(format!("cannot write {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record([
        "seed",
        "controller",
        "itae",
        "overshoot",
        "total_variation",
        "time_at_limit",
        "max_abs_e_after_move",
        "u_min",
        "u_max",
        "moves",
        "setpoint_changes",
        "disturbances",
        "diverged",
    ])
    .map_err(err)?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in realizations {
        for run in &r.runs {
            let Some(p) = &run.process else { continue };
            w.write_record([
                r.seed.map_or(String::new(), |s| s.to_string()),
                run.controller.map_or("run".to_string(), |c| c.name().to_string()),
                p.itae.to_string(),
                opt(p.overshoot),
                p.total_variation.to_string(),
                opt(p.time_at_limit),
                opt(p.max_abs_e_after_move),
                p.u_min.to_string(),
                p.u_max.to_string(),
                p.moves.to_string(),
                p.setpoint_changes.to_string(),
                p.disturbances.to_string(),
                run.metrics.as_ref().is_some_and(|m| m.whole.diverged).to_string(),
            ])
            .map_err(err)?;
        }
    }
    w.flush()
        .map_err(|e| MasterError::Io(format!("cannot write {}: {e}", path.display())))
}

/// Per controller (in the order they ran), its process metrics per realization.
fn process_series(realizations: &[RealizationReport]) -> Vec<plot::ProcessSeries> {
    let names: Vec<Option<Controller>> = realizations
        .first()
        .map(|r| r.runs.iter().map(|x| x.controller).collect())
        .unwrap_or_default();
    names
        .iter()
        .map(|&c| plot::ProcessSeries {
            name: c.map_or("run".to_string(), |c| match c {
                Controller::FixedPid => "best fixed PID".to_string(),
                Controller::Pid => "scheduled PID".to_string(),
                Controller::Fopid => "scheduled FOPID".to_string(),
            }),
            values: realizations
                .iter()
                .map(|r| {
                    let p = r
                        .runs
                        .iter()
                        .find(|x| x.controller == c)
                        .and_then(|x| x.process.as_ref());
                    p.map_or([f64::NAN; 5], |p| {
                        [
                            p.itae,
                            p.max_abs_e_after_move.unwrap_or(f64::NAN),
                            p.total_variation,
                            p.time_at_limit.unwrap_or(f64::NAN),
                            p.overshoot.unwrap_or(f64::NAN),
                        ]
                    })
                })
                .collect(),
        })
        .collect()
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
            if let Some(p) = &run.process {
                let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| number(x, 4));
                let _ = writeln!(
                    s,
                    "{:>6}  process: ITAE over the segments {}, largest overshoot {} %, TV(u) {}, at the limits {} s, \
                     largest |e| after an operating-point move {} ({} moves, {} set-point changes, {} disturbances)",
                    "",
                    number(p.itae, 4),
                    opt(p.overshoot),
                    number(p.total_variation, 4),
                    opt(p.time_at_limit),
                    opt(p.max_abs_e_after_move),
                    p.moves,
                    p.setpoint_changes,
                    p.disturbances
                );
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
                "  {:<16} {}  {}/{} runs{left}",
                d.metric,
                d.spread.cells(),
                d.fopid_smaller_in_runs,
                d.runs
            );
        }
    }
    if !report.versus_fixed.is_empty() {
        let _ = writeln!(
            s,
            "against the best fixed PID over {} realization(s) (value / fixed PID's; below 1 is better):",
            report.realizations.len()
        );
        let _ = writeln!(
            s,
            "  {:<10} {:<22} {:>8} {:>8} {:>8} {:>8} {:>8}  smaller in",
            "controller", "metric", "min", "q25", "median", "q75", "max"
        );
        for d in &report.versus_fixed {
            let _ = writeln!(
                s,
                "  {:<10} {:<22} {}  {}/{} runs",
                d.controller.name(),
                d.metric,
                d.spread.cells(),
                d.smaller_in_runs,
                d.runs
            );
        }
    }
    if !report.smallest_itae_in.is_empty() {
        let wins: Vec<String> = report
            .smallest_itae_in
            .iter()
            .map(|(c, n)| format!("{} {n}", c.name()))
            .collect();
        let _ = writeln!(
            s,
            "smallest ITAE in {} realization(s): {}",
            report.realizations.len(),
            wins.join(", ")
        );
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
            "DIVERGED: {} of {runs} runs have a segment whose loop diverged (non-finite, |e| > 1e3, a growing error envelope, or an error swung 3 times the loop's scale away and not decaying):",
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
