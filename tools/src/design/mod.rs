//! `fopid design`: from a file of a user's operating points to a scheduled FOPID design.
//! The paper's pipeline on the user's points (reduce by eq. 1, tune by the GA on eq. 8,
//! train the generalizing map and the paper's network), judged on the full processes and
//! at the file's check points, then packaged as FMUs with a scenario.

pub mod figures;
pub mod file;
pub mod report;

use crate::mapfit;
use crate::pipeline::{self, ReducedPlant, Scheduler, TunedFile, TunedPlant};
use anyhow::{Context, Result};
use file::{OperatingPoint, ProcessFile};
use fmu_controller::schedule::{Decision, Network, Source};
use fmu_controller::supervisor::{check_loop_on, LoopCheck};
use fmu_controller::tuning::{closed_loop, CostKind, TunedController, TuningSettings};
use fmu_plant::points::{OperatingPointEntry, OperatingPoints};
use fmu_plant::process::OPERATING_POINT_FAMILY;
use fmu_plant::ReductionOptions;
use fmu_plant::{Process, SoptdModel};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Seeds of the check points' reductions and GA runs start here (the design points use
/// 0..N), so adding check points changes nothing of the design.
const CHECK_SEED_OFFSET: usize = 1_000_000;

pub struct DesignOptions {
    pub out: PathBuf,
    /// Overrides the file's `[design] seed`.
    pub seed: Option<u64>,
    /// Build the FMUs and run the scenario (needs the workspace and cargo).
    pub package: bool,
    pub quiet: bool,
}

/// One tuned loop judged on the full process.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FullLoop {
    #[serde(rename = "J_full")]
    pub j_full: f64,
    pub check: LoopCheck,
}

/// A design point: its reduction, its GA optima and their loops on the full process.
#[derive(Clone, Debug, Serialize)]
pub struct PointResult {
    pub point: OperatingPoint,
    pub reduced: ReducedPlant,
    pub tuned: TunedPlant,
    pub pid: FullLoop,
    pub fopid: FullLoop,
}

/// The scheduled controller at a check point, against the GA tuned for that point.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerCheck {
    pub source: Source,
    pub in_domain: bool,
    pub params: fmu_controller::fopid::FopidParams,
    /// J of the scheduled controller on the full process.
    #[serde(rename = "J_full")]
    pub j_full: f64,
    /// J of the GA optimum for this point's reduced model, on the full process.
    #[serde(rename = "J_ga_full")]
    pub j_ga_full: f64,
    pub ratio: f64,
    pub diverged: bool,
    pub check: LoopCheck,
}

#[derive(Clone, Debug, Serialize)]
pub struct CheckResult {
    pub point: OperatingPoint,
    pub reduced: ReducedPlant,
    pub pid: ControllerCheck,
    pub fopid: ControllerCheck,
}

/// Everything a design computed (report.json).
#[derive(Clone, Debug, Serialize)]
pub struct Design {
    pub name: String,
    pub description: String,
    pub scheduling: Option<file::SchedulingSpec>,
    pub seed: u64,
    pub h: f64,
    /// The tuning cost the design used.
    pub cost: CostKind,
    /// The controller's action: 1 reverse (K > 0), -1 direct (K < 0; `action` = -1 in the FMU).
    pub action: f64,
    pub points: Vec<PointResult>,
    pub checks: Vec<CheckResult>,
    pub map: mapfit::MapReport,
    #[serde(skip)]
    pub tuned: TunedFile,
    #[serde(skip)]
    pub scheduler: Scheduler,
}

/// The tuning settings of a design. With the normalized cost (the default) the bounds are
/// the paper's, on the gains times K; with eq. 8 the gains' upper bound is raised for a DC
/// gain below 1 (Kp K is what the optimum fixes, so Kp grows as 1/K).
pub fn settings_for(points: &[OperatingPoint], cost: CostKind) -> TuningSettings {
    let mut s = TuningSettings::default();
    s.cost.kind = cost;
    if cost == CostKind::Paper {
        let k_min = points.iter().map(|p| p.process.gain.abs()).fold(1.0, f64::min);
        s.gain_bounds.1 /= k_min;
    }
    s
}

/// +1 for a design of processes with a positive gain (reverse-acting controllers), -1 for
/// negative gains (direct acting: the controller FMU runs with `action` = -1).
pub fn action_of(points: &[OperatingPoint]) -> f64 {
    if points.first().is_some_and(|p| p.process.gain < 0.0) {
        -1.0
    } else {
        1.0
    }
}

/// The tuned file as a controller with `action` sees it: the models' K and the gains times
/// the action, so both are positive for either kind of process (what the networks learn).
fn as_acting(tuned: &TunedFile, action: f64) -> TunedFile {
    let flip = |c: &TunedController| TunedController {
        params: c.params.map_gains(|g| g * action),
        ..*c
    };
    TunedFile {
        plants: tuned
            .plants
            .iter()
            .map(|t| TunedPlant {
                model: SoptdModel {
                    k: t.model.k * action,
                    ..t.model
                },
                pid: flip(&t.pid),
                fopid: flip(&t.fopid),
                ..*t
            })
            .collect(),
        ..tuned.clone()
    }
}

fn reduce_points(points: &[OperatingPoint], seed: u64, offset: usize, what: &str, quiet: bool) -> Vec<ReducedPlant> {
    // A point is family 5, parameter its number 1-N: what the plant FMU selects it by. Each
    // process is reduced with its DC gain set to 1 and the gain put back after, so the
    // reduction (and everything after it) does not depend on the unit of u or on the sign.
    let labelled: Vec<_> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let unit = Process {
                gain: 1.0,
                ..p.process.clone()
            };
            (unit, OPERATING_POINT_FAMILY as u8, (i + 1) as f64)
        })
        .collect();
    let options = ReductionOptions {
        seed,
        ..Default::default()
    };
    let mut reduced = pipeline::reduce_processes(&labelled, &options, offset, what, quiet);
    for (r, p) in reduced.iter_mut().zip(points) {
        let gain = p.process.gain;
        r.model.k *= gain;
        r.j_nyquist *= gain.abs();
        r.step_error *= gain.abs();
    }
    reduced
}

/// The scheduler's decision for a user's model, in the user's sign: the networks see the
/// model and the gains times `action`.
fn schedule_user(scheduler: &Scheduler, model: &SoptdModel, fractional: bool, h: f64, action: f64) -> Decision {
    let acting = SoptdModel {
        k: model.k * action,
        ..*model
    };
    let mut d = scheduler.schedule(Network::Map, fractional, true, &acting, h);
    d.params = d.params.map_gains(|g| g * action);
    d
}

fn tune_points(
    points: &[OperatingPoint],
    reduced: &[ReducedPlant],
    settings: &TuningSettings,
    seed: u64,
    offset: usize,
    what: &str,
    quiet: bool,
) -> Vec<TunedPlant> {
    let processes: Vec<_> = points.iter().map(|p| p.process.clone()).collect();
    pipeline::tune_processes(reduced, &processes, settings, seed, offset, what, quiet)
}

/// The scheduled controller and the GA's at one check point, both on the full process.
fn judge(
    scheduler: &Scheduler,
    point: &OperatingPoint,
    reduced: &ReducedPlant,
    ga: &TunedPlant,
    settings: &TuningSettings,
    fractional: bool,
    action: f64,
) -> ControllerCheck {
    let cost = &settings.cost;
    let d = schedule_user(scheduler, &reduced.model, fractional, cost.h, action);
    let horizon = cost.horizon(&reduced.model);
    let on_full = closed_loop(&point.process, &d.params, cost, horizon, None);
    let ga_params = if fractional { ga.fopid.params } else { ga.pid.params };
    let ga_full = closed_loop(&point.process, &ga_params, cost, horizon, None);
    let check = check_loop_on(&d.params, &point.process, cost.h);
    ControllerCheck {
        source: d.source,
        in_domain: d.in_domain,
        params: d.params,
        j_full: on_full.j,
        j_ga_full: ga_full.j,
        ratio: on_full.j / ga_full.j,
        diverged: on_full.diverged || !check.stable,
        check,
    }
}

fn full_loop(point: &OperatingPoint, tuned: &TunedPlant, fractional: bool, h: f64) -> FullLoop {
    let c = if fractional { tuned.fopid } else { tuned.pid };
    FullLoop {
        j_full: c.j_full.unwrap_or(f64::NAN),
        check: check_loop_on(&c.params, &point.process, h),
    }
}

/// Runs the design of a checked process file (no file is written here).
pub fn compute(file: &ProcessFile, seed: u64, quiet: bool) -> Result<Design> {
    let reduced = reduce_points(&file.points, seed, 0, "reduce", quiet);
    let settings = settings_for(&file.points, file.design.cost);
    let action = action_of(&file.points);
    let tuned_plants = tune_points(&file.points, &reduced, &settings, seed, 0, "tune", quiet);
    let tuned = TunedFile {
        settings: settings.clone(),
        seed,
        plants: tuned_plants,
    };
    let acting = as_acting(&tuned, action);
    let paper = pipeline::train(&acting)?;
    let (maps, map_report) = mapfit::train_maps(&acting, quiet)?;
    let scheduler = Scheduler { maps, paper };
    let h = settings.cost.h;
    let points = file
        .points
        .iter()
        .zip(&reduced)
        .zip(&tuned.plants)
        .map(|((p, r), t)| PointResult {
            point: p.clone(),
            reduced: *r,
            tuned: *t,
            pid: full_loop(p, t, false, h),
            fopid: full_loop(p, t, true, h),
        })
        .collect();
    let check_reduced = reduce_points(&file.checks, seed, CHECK_SEED_OFFSET, "check", quiet);
    let check_tuned = tune_points(
        &file.checks,
        &check_reduced,
        &settings,
        seed,
        CHECK_SEED_OFFSET,
        "check GA",
        quiet,
    );
    let checks = file
        .checks
        .iter()
        .zip(&check_reduced)
        .zip(&check_tuned)
        .map(|((p, r), t)| CheckResult {
            point: p.clone(),
            reduced: *r,
            pid: judge(&scheduler, p, r, t, &settings, false, action),
            fopid: judge(&scheduler, p, r, t, &settings, true, action),
        })
        .collect();
    Ok(Design {
        name: file.name.clone(),
        description: file.description.clone(),
        scheduling: file.scheduling.clone(),
        seed,
        h,
        cost: file.design.cost,
        action,
        points,
        checks,
        map: map_report,
        tuned,
        scheduler,
    })
}

/// The plant FMU's `processes.json` for a design.
pub fn operating_points(design: &Design) -> OperatingPoints {
    OperatingPoints {
        name: design.name.clone(),
        points: design
            .points
            .iter()
            .map(|p| OperatingPointEntry {
                name: p.point.name.clone(),
                process: p.point.process.clone(),
                reduced: p.reduced.model,
            })
            .collect(),
    }
}

/// Writes the design's data files into `out` (the formats of `data/`, plus
/// `processes.json`) and returns their paths.
pub fn write_data(design: &Design, out: &Path) -> Result<Vec<PathBuf>> {
    let reduced: Vec<ReducedPlant> = design.points.iter().map(|p| p.reduced).collect();
    let files: [(&str, serde_json::Value); 6] = [
        ("reduced.json", serde_json::to_value(&reduced)?),
        ("tuned.json", serde_json::to_value(&design.tuned)?),
        ("rbf.json", serde_json::to_value(&design.scheduler.paper)?),
        ("schedule.json", serde_json::to_value(&design.scheduler.maps)?),
        ("schedule-report.json", serde_json::to_value(&design.map)?),
        ("processes.json", serde_json::to_value(operating_points(design))?),
    ];
    files
        .iter()
        .map(|(name, value)| {
            let path = out.join(name);
            pipeline::write_json(&path, value)?;
            Ok(path)
        })
        .collect()
}

/// The scenario file of a design: the paper's random set-point and plant switching among
/// the user's points, PID against FOPID. Hold times scale with the slowest point.
pub fn scenario_text(design: &Design) -> String {
    let slowest = design
        .points
        .iter()
        .map(|p| p.reduced.model.residence_time())
        .fold(0.0, f64::max);
    let hold_min = (4.0 * slowest).ceil().max(10.0);
    let hold_max = 2.0 * hold_min;
    let stop = 10.0 * hold_max;
    format!(
        r#"# The paper's random scenario (Figs. 11-12) on the operating points of '{name}', written by
# `fopid design`: the set-point changes every {hold_min}-{hold_max} s (4-8 residence times of the
# slowest point), and with it the plant switches to another of the {n} points (family 5 of the
# plant FMU plays them; plantParameter is the point's number).
#
#   fopid simulate scenario.toml --compare pid,fopid --out scenario
#
# Paths are relative to this file.

record = [
  "controller.r", "plant.y", "controller.u", "controller.e",
  "controller.Kp", "controller.Ki", "controller.Kd", "controller.lambda", "controller.mu",
  "plant.family", "plant.plantParameter", "plant.K", "plant.L", "plant.tau1", "plant.tau2",
  "controller.inDomain", "controller.fallback", "controller.Ms",
]

[experiment]
start = 0.0
stop = {stop}
step = {h}

[[fmu]]
name = "plant"
path = "TestBenchPlant.fmu"
start = {{ family = 5, plantParameter = 1, switchMode = 1 }}

[[fmu]]
name = "controller"
path = "FopidController.fmu"
start = {{ controllerType = 1, scheduling = true, bumpless = false{action} }}

{wiring}
[scenario]
setpoint = "controller.r"
family = "plant.family"
parameter = "plant.plantParameter"
seed = {seed}
hold = [{hold_min}, {hold_max}]
setpoint_range = [0.5, 2.0]
plants = "points"
points = {n}

[compare]
variable = "controller.controllerType"
pid = 0
fopid = 1

[metrics]
setpoint = "controller.r"
output = "plant.y"
control = "controller.u"
schedule = ["controller.Kp", "controller.Ki", "controller.Kd", "controller.lambda", "controller.mu"]
"#,
        name = design.name,
        n = design.points.len(),
        h = design.h,
        seed = design.seed,
        wiring = crate::package::LOOP_CONNECTIONS,
        action = if design.action < 0.0 { ", action = -1" } else { "" },
    )
}

/// `fopid design`: check the file (nothing is written when it fails), compute, write the
/// data, figures and report, then package the FMUs and run the scenario.
/// What `run` did: the design, the files written, the scenario run (with packaging).
pub struct DesignRun {
    pub design: Design,
    pub written: Vec<PathBuf>,
    pub scenario: Option<ScenarioOutcome>,
}

pub fn run(path: &Path, options: &DesignOptions) -> Result<DesignRun> {
    let file = file::read(path)?;
    let seed = options.seed.unwrap_or(file.design.seed);
    let design = compute(&file, seed, options.quiet)?;
    let out = &options.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = write_data(&design, out)?;
    let scenario = out.join("scenario.toml");
    std::fs::write(&scenario, scenario_text(&design))
        .with_context(|| format!("cannot write {}", scenario.display()))?;
    written.push(scenario.clone());
    written.extend(figures::write_all(&design, &out.join("figures"))?);
    let mut simulation = None;
    if options.package {
        written.extend(crate::package::package(out, out)?);
        simulation = Some(run_scenario(&scenario, &out.join("scenario"), options.quiet)?);
    }
    written.extend(report::write(&design, simulation.as_ref(), out)?);
    Ok(DesignRun {
        design,
        written,
        scenario: simulation,
    })
}

/// What the design's scenario run gave (for the report).
#[derive(Clone, Debug, Serialize)]
pub struct ScenarioOutcome {
    pub summary: String,
    pub diverged: usize,
    pub stopped: usize,
    pub files: Vec<PathBuf>,
}

fn run_scenario(scenario: &Path, out: &Path, quiet: bool) -> Result<ScenarioOutcome> {
    use crate::master::{self, Controller, SimulateOptions};
    let all = master::loader::stderr_sink();
    let sink: master::loader::LogSink = std::sync::Arc::new(move |r: &master::loader::LogRecord| {
        use master::loader::Status;
        if matches!(r.status, Status::Error | Status::Fatal | Status::Discard) {
            all(r)
        }
    });
    let options = SimulateOptions {
        compare: vec![Controller::Pid, Controller::Fopid],
        runs: 1,
        seed: None,
        out: out.to_path_buf(),
        quiet,
        sink,
    };
    let report = master::simulate(scenario, &options).map_err(|e| anyhow::anyhow!("{}: {e}", scenario.display()))?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    Ok(ScenarioOutcome {
        summary: master::summary(&report),
        diverged: report.diverged().len(),
        stopped: report.stopped().len(),
        files,
    })
}
