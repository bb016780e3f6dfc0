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
use controller_science::fixed::{best_fixed, FixedController, FixedPoint};
use controller_science::measured::{MeasuredPoint, MeasuredSchedule};
use controller_science::schedule::{Decision, Network, Source};
use controller_science::supervisor::{check_loop_on, LoopCheck, Requirements};
use controller_science::tuning::{
    closed_loop, closed_loop_tracked, final_error, optimize_on_process, CostKind, TunedController, TuningSettings,
};
use file::{OperatingPoint, ProcessFile};
use indicatif::ParallelProgressIterator;
use plant_science::points::{OperatingPointEntry, OperatingPoints};
use plant_science::process::OPERATING_POINT_FAMILY;
use plant_science::ReductionOptions;
use plant_science::{Process, SoptdModel};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Seeds of the check points' reductions and GA runs start here (the design points use
/// 0..N), so adding check points changes nothing of the design.
const CHECK_SEED_OFFSET: usize = 1_000_000;

/// The final error a loop may leave at the horizon, as a fraction of the unit step: a
/// designed or scheduled loop with more does not hold its set-point (flagged, exit 3).
pub const TRACKING_TOLERANCE: f64 = 0.01;

/// The map at its own design points: J of the scheduled controller within this factor of
/// the GA optimum's, on the full process, and no fallback.
pub const OWN_POINT_RATIO: f64 = 1.02;

/// Nelder-Mead evaluations from each start of the full-process optimum at a check point.
const FULL_OPTIMUM_EVALUATIONS: usize = 1500;

pub struct DesignOptions {
    pub out: PathBuf,
    /// Overrides the file's `[design] seed`.
    pub seed: Option<u64>,
    /// Build the FMUs and run the scenario (needs the workspace and cargo).
    pub package: bool,
    pub quiet: bool,
    /// Refuse to start when `estimate_seconds` exceeds this.
    pub time_limit: Option<f64>,
}

/// The closed-loop evaluations a design spends on one design point and on one check point:
/// the GA and Nelder-Mead for PID and FOPID, the map's cross-validation (each candidate
/// schedules each point once, per controller), and at a check point the full-process optimum.
fn evaluations_per_point(settings: &TuningSettings) -> (f64, f64) {
    let ga = (settings.ga.population * settings.ga.generations + settings.polish_evaluations) as f64;
    let cv = (mapfit::SPREADS.len() * mapfit::RIDGES.len()) as f64;
    (2.0 * (ga + cv), 2.0 * (ga + 2.0 * FULL_OPTIMUM_EVALUATIONS as f64))
}

/// The design's run time in seconds, estimated before it starts: one unit-step loop timed
/// on each point's process (nearly all the work is such loops), times the evaluations a
/// point costs (`evaluations_per_point`), over the threads, and the fixed PID's search (one
/// thread, at its whole budget: an upper bound, its GA and simplex usually stop earlier). On
/// this project's 2-core machine it came to 19 s for the example's 17 s and 58 s for a
/// 40-point design's 53 s before the fixed PID was added; with it, 61 s for the example's
/// 33 s (the fixed search stopped after 2 876 of its 5 000 evaluations). The reductions and
/// the map's fits, left out, are small beside the loops.
pub fn estimate_seconds(file: &ProcessFile) -> f64 {
    let settings = settings_for(&file.points, file.design.cost);
    let (per_point, per_check) = evaluations_per_point(&settings);
    let timed = |p: &OperatingPoint| {
        let horizon =
            (settings.cost.horizon_factor * (p.process.lag_time() + p.process.delay)).max(settings.cost.min_horizon);
        let params = controller_science::fopid::FopidParams::pid(1.0 / p.process.gain, 0.1 / p.process.gain, 0.0);
        let started = std::time::Instant::now();
        closed_loop(&p.process, &params, &settings.cost, horizon, None);
        started.elapsed().as_secs_f64()
    };
    let loops: f64 = file.points.iter().map(timed).sum();
    let points = loops * per_point;
    let checks: f64 = file.checks.iter().map(timed).sum::<f64>() * per_check;
    // The fixed PID's search runs on one thread: every evaluation is a loop and a loop
    // check at each point (the checks cost the more).
    let check_time: f64 = file
        .points
        .iter()
        .map(|p| {
            let params = controller_science::fopid::FopidParams::pid(0.5 / p.process.gain, 0.05 / p.process.gain, 0.0);
            let started = std::time::Instant::now();
            check_loop_on(&params, &p.process, settings.cost.h);
            started.elapsed().as_secs_f64()
        })
        .sum();
    let fixed =
        (settings.ga.population * settings.ga.generations + settings.polish_evaluations) as f64 * (loops + check_time);
    (points + checks) / rayon::current_num_threads() as f64 + fixed
}

/// One tuned loop judged on the full process.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FullLoop {
    #[serde(rename = "J_full")]
    pub j_full: f64,
    /// |r - y| at the horizon on the full process (NaN: diverged).
    pub final_error: f64,
    /// The final error is within `TRACKING_TOLERANCE`.
    pub tracks: bool,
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
    /// What the map schedules at this point (its own training point), against the GA's
    /// controller here: `ratio` is J over the GA optimum's J, both on the full process.
    pub pid_map: ControllerCheck,
    pub fopid_map: ControllerCheck,
}

/// The scheduled controller at a point, against the best controller there.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerCheck {
    pub source: Source,
    pub in_domain: bool,
    pub params: controller_science::fopid::FopidParams,
    /// J of the scheduled controller on the full process.
    #[serde(rename = "J_full")]
    pub j_full: f64,
    /// J of the GA optimum for this point's SOPTD model, on the full process.
    #[serde(rename = "J_ga_full")]
    pub j_ga_full: f64,
    /// J of the optimum on the full process itself (check points: Nelder-Mead on the full
    /// process from the SOPTD optimum and from the scheduled controller). None at a design
    /// point, where the reference is the GA's controller the map was trained on.
    #[serde(rename = "J_opt_full", skip_serializing_if = "Option::is_none")]
    pub j_opt_full: Option<f64>,
    /// `J_full` over the reference: `J_opt_full` at a check point, `J_ga_full` at a design point.
    pub ratio: f64,
    /// |r - y| at the horizon on the full process (NaN: diverged).
    pub final_error: f64,
    pub tracks: bool,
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
    /// The measured output and the actuator (u), as the process file names them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<file::SignalSpec>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuator: Option<file::SignalSpec>,
    pub seed: u64,
    pub h: f64,
    /// The tuning cost the design used.
    pub cost: CostKind,
    /// The controller's action: 1 reverse (K > 0), -1 direct (K < 0; `action` = -1 in the FMU).
    pub action: f64,
    pub points: Vec<PointResult>,
    pub checks: Vec<CheckResult>,
    pub map: mapfit::MapReport,
    /// The best fixed PID: one controller for every design point, the baseline the
    /// scheduled ones are compared with (`controller_science::fixed`).
    pub fixed_pid: FixedController,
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

/// A tuned point as a controller with `action` sees it: the model's K and the gains times
/// the action, so both are positive for either kind of process (what the networks learn
/// and the GA searches). Its own inverse.
fn acting_plant(t: &TunedPlant, action: f64) -> TunedPlant {
    let flip = |c: &TunedController| TunedController {
        params: c.params.map_gains(|g| g * action),
        ..*c
    };
    TunedPlant {
        model: SoptdModel {
            k: t.model.k * action,
            ..t.model
        },
        pid: flip(&t.pid),
        fopid: flip(&t.fopid),
        ..*t
    }
}

fn as_acting(tuned: &TunedFile, action: f64) -> TunedFile {
    TunedFile {
        plants: tuned.plants.iter().map(|t| acting_plant(t, action)).collect(),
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

/// The GA optima at the points, tuned as the controller acts (K and the gains positive,
/// the tuning bounds' sign) and returned in the user's sign: each cost is the same for a
/// loop and its mirror (-K, -gains), so this is exact for eq. 8 and the normalized cost.
#[allow(clippy::too_many_arguments)]
fn tune_points(
    points: &[OperatingPoint],
    reduced: &[ReducedPlant],
    settings: &TuningSettings,
    action: f64,
    seed: u64,
    offset: usize,
    what: &str,
    quiet: bool,
) -> Vec<TunedPlant> {
    let processes: Vec<_> = points
        .iter()
        .map(|p| Process {
            gain: p.process.gain * action,
            ..p.process.clone()
        })
        .collect();
    let acting: Vec<ReducedPlant> = reduced
        .iter()
        .map(|r| ReducedPlant {
            model: SoptdModel {
                k: r.model.k * action,
                ..r.model
            },
            ..*r
        })
        .collect();
    pipeline::tune_processes(&acting, &processes, settings, seed, offset, what, quiet)
        .iter()
        .map(|t| acting_plant(t, action))
        .collect()
}

/// The scheduled controller at a point, on the full process, against the GA's controller
/// there (`full_optimum` false: a design point) or against the optimum on the full process
/// (true: a check point; the GA's SOPTD optimum is kept beside it).
#[allow(clippy::too_many_arguments)]
fn judge(
    scheduler: &Scheduler,
    point: &OperatingPoint,
    reduced: &ReducedPlant,
    ga: &TunedPlant,
    settings: &TuningSettings,
    fractional: bool,
    action: f64,
    full_optimum: bool,
) -> ControllerCheck {
    let cost = &settings.cost;
    let d = schedule_user(scheduler, &reduced.model, fractional, cost.h, action);
    let horizon = cost.horizon(&reduced.model);
    let (on_full, final_error) = closed_loop_tracked(&point.process, &d.params, cost, horizon);
    let ga_params = if fractional { ga.fopid.params } else { ga.pid.params };
    let ga_full = closed_loop(&point.process, &ga_params, cost, horizon, None);
    let j_opt_full = full_optimum.then(|| {
        let opt = optimize_on_process(
            &point.process,
            fractional,
            &[ga_params, d.params],
            settings,
            horizon,
            FULL_OPTIMUM_EVALUATIONS,
        );
        opt.cost.j.min(ga_full.j).min(on_full.j)
    });
    let check = check_loop_on(&d.params, &point.process, cost.h);
    ControllerCheck {
        source: d.source,
        in_domain: d.in_domain,
        params: d.params,
        j_full: on_full.j,
        j_ga_full: ga_full.j,
        j_opt_full,
        ratio: on_full.j / j_opt_full.unwrap_or(ga_full.j),
        final_error,
        tracks: final_error <= TRACKING_TOLERANCE,
        diverged: on_full.diverged || !check.stable,
        check,
    }
}

fn full_loop(point: &OperatingPoint, tuned: &TunedPlant, fractional: bool, settings: &TuningSettings) -> FullLoop {
    let c = if fractional { tuned.fopid } else { tuned.pid };
    let final_error = final_error(&point.process, &c.params, &settings.cost, tuned.horizon);
    FullLoop {
        j_full: c.j_full.unwrap_or(f64::NAN),
        final_error,
        tracks: final_error <= TRACKING_TOLERANCE,
        check: check_loop_on(&c.params, &point.process, settings.cost.h),
    }
}

/// Runs the design of a checked process file (no file is written here).
pub fn compute(file: &ProcessFile, seed: u64, quiet: bool) -> Result<Design> {
    let reduced = reduce_points(&file.points, seed, 0, "reduce", quiet);
    let settings = settings_for(&file.points, file.design.cost);
    let action = action_of(&file.points);
    let tuned_plants = tune_points(&file.points, &reduced, &settings, action, seed, 0, "tune", quiet);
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
        .par_iter()
        .zip(&reduced)
        .zip(&tuned.plants)
        .map(|((p, r), t)| PointResult {
            point: p.clone(),
            reduced: *r,
            tuned: *t,
            pid: full_loop(p, t, false, &settings),
            fopid: full_loop(p, t, true, &settings),
            pid_map: judge(&scheduler, p, r, t, &settings, false, action, false),
            fopid_map: judge(&scheduler, p, r, t, &settings, true, action, false),
        })
        .collect();
    let check_reduced = reduce_points(&file.checks, seed, CHECK_SEED_OFFSET, "check", quiet);
    let check_tuned = tune_points(
        &file.checks,
        &check_reduced,
        &settings,
        action,
        seed,
        CHECK_SEED_OFFSET,
        "check GA",
        quiet,
    );
    let bar = pipeline::progress(file.checks.len(), "check optimum", quiet);
    let checks = file
        .checks
        .par_iter()
        .zip(&check_reduced)
        .zip(&check_tuned)
        .progress_with(bar.clone())
        .map(|((p, r), t)| CheckResult {
            point: p.clone(),
            reduced: *r,
            pid: judge(&scheduler, p, r, t, &settings, false, action, true),
            fopid: judge(&scheduler, p, r, t, &settings, true, action, true),
        })
        .collect();
    bar.finish_and_clear();
    let fixed_pid = fixed_pid(&file.points, &tuned, &settings, action, seed);
    Ok(Design {
        name: file.name.clone(),
        description: file.description.clone(),
        scheduling: file.scheduling.clone(),
        output: file.output.clone(),
        actuator: file.actuator.clone(),
        seed,
        h,
        cost: file.design.cost,
        action,
        points,
        checks,
        map: map_report,
        fixed_pid,
        tuned,
        scheduler,
    })
}

/// Seed offset of the fixed PID's GA (after the points' and the check points' seeds).
const FIXED_SEED_OFFSET: u64 = 2_000_000;

/// The best fixed PID over the design points, searched as the controller acts (K > 0) from
/// every point's own PID optimum, returned in the user's sign.
fn fixed_pid(
    points: &[OperatingPoint],
    tuned: &TunedFile,
    settings: &TuningSettings,
    action: f64,
    seed: u64,
) -> FixedController {
    let fixed_points: Vec<FixedPoint> = points
        .iter()
        .zip(&tuned.plants)
        .map(|(p, t)| FixedPoint {
            process: Process {
                gain: p.process.gain * action,
                ..p.process.clone()
            },
            horizon: t.horizon,
            j_best: t.pid.j_full.unwrap_or(t.pid.cost.j),
        })
        .collect();
    let starts: Vec<_> = tuned
        .plants
        .iter()
        .map(|t| t.pid.params.map_gains(|g| g * action))
        .collect();
    let mut found = best_fixed(
        &fixed_points,
        &starts,
        false,
        settings,
        &Requirements::default(),
        seed.wrapping_add(FIXED_SEED_OFFSET),
    );
    found.params = found.params.map_gains(|g| g * action);
    found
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

/// The controller FMU's `scheduling.json` for a design whose points give `at`: each
/// point's value of the scheduling variable and its reduced model (`schedulingSource` = 1
/// schedules on a measured w through it). None when the points give no `at`.
pub fn measured_schedule(design: &Design) -> Result<Option<MeasuredSchedule>> {
    let points: Option<Vec<MeasuredPoint>> = design
        .points
        .iter()
        .map(|p| {
            p.point.at.map(|at| MeasuredPoint {
                at,
                model: p.reduced.model,
            })
        })
        .collect();
    let Some(points) = points else {
        return Ok(None);
    };
    let (name, unit) = design
        .scheduling
        .as_ref()
        .map_or(("w", ""), |s| (s.name.as_str(), s.unit.as_str()));
    Ok(Some(
        MeasuredSchedule::new(name, unit, points).map_err(|e| anyhow::anyhow!("the points against `at`: {e}"))?,
    ))
}

/// The controller FMU's own start values for a design (`resources/start-values.json`, see
/// `fmi2_slave::description::StartOverrides`): the actuator's limits as `uMin`/`uMax` with
/// `limitOutput` (anti-windup included), and `action` = -1 for a direct-acting design, so
/// the designed FMU is right for the process in any tool without a parameter set.
pub fn start_values(design: &Design) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    if let Some((lo, hi)) = design.actuator.as_ref().and_then(|a| Some((a.min?, a.max?))) {
        m.insert("limitOutput".into(), true.into());
        m.insert("uMin".into(), lo.into());
        m.insert("uMax".into(), hi.into());
    }
    if design.action < 0.0 {
        m.insert("action".into(), (-1).into());
    }
    m
}

/// Writes the design's data files into `out` (the formats of `data/`, plus
/// `processes.json` and, when the points give `at`, `scheduling.json`) and returns their paths.
pub fn write_data(design: &Design, out: &Path) -> Result<Vec<PathBuf>> {
    let reduced: Vec<ReducedPlant> = design.points.iter().map(|p| p.reduced).collect();
    let mut files: Vec<(&str, serde_json::Value)> = vec![
        ("reduced.json", serde_json::to_value(&reduced)?),
        ("tuned.json", serde_json::to_value(&design.tuned)?),
        ("rbf.json", serde_json::to_value(&design.scheduler.paper)?),
        ("schedule.json", serde_json::to_value(&design.scheduler.maps)?),
        ("schedule-report.json", serde_json::to_value(&design.map)?),
        ("processes.json", serde_json::to_value(operating_points(design))?),
    ];
    if let Some(m) = measured_schedule(design)? {
        files.push(("scheduling.json", serde_json::to_value(&m)?));
    }
    let starts = start_values(design);
    if starts.is_empty() {
        // A folder designed before with other limits keeps no stale defaults.
        let stale = out.join("start-values.json");
        if stale.exists() {
            std::fs::remove_file(&stale).with_context(|| format!("cannot remove {}", stale.display()))?;
        }
    } else {
        files.push(("start-values.json", serde_json::Value::Object(starts)));
    }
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
# The points are linearized models in deviation variables: u = 0 is each point's own
# operating input and r, y are deviations from its output, so the actuator's absolute limits
# (the controller FMU's defaults when the process file gives [actuator] min and max) do not
# apply here, and the controller runs unlimited (limitOutput = false). A nonlinear model of
# the process is where the limits act.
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
start = {{ controllerType = 1, scheduling = true, bumpless = false, limitOutput = false{action} }}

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
title = {title}
setpoint = "controller.r"
output = "plant.y"
control = "controller.u"
schedule = ["controller.Kp", "controller.Ki", "controller.Kd", "controller.lambda", "controller.mu"]
{units}"#,
        units = units_table(design),
        title = toml_string(&design.name),
        name = design.name,
        n = design.points.len(),
        h = design.h,
        seed = design.seed,
        wiring = crate::package::LOOP_CONNECTIONS,
        action = if design.action < 0.0 { ", action = -1" } else { "" },
    )
}

/// A TOML basic string, quoted and escaped.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// The scenario's `[units]`: the process file's output and actuator units on the signals
/// that carry them (the generic FMUs' descriptions know none), empty when it gives none.
fn units_table(design: &Design) -> String {
    let y = file::SignalSpec::unit_of(design.output.as_ref());
    let u = file::SignalSpec::unit_of(design.actuator.as_ref());
    let mut rows = Vec::new();
    let mut row = |v: &str, unit: String| rows.push(format!("\"{v}\" = {}", toml_string(&unit)));
    if let Some(y) = y {
        for v in ["controller.r", "plant.y", "controller.e"] {
            row(v, y.to_string());
        }
    }
    if let Some(u) = u {
        row("controller.u", u.to_string());
    }
    if let (Some(y), Some(u)) = (y, u) {
        row("controller.Kp", format!("{u}/{y}"));
        row("plant.K", format!("{y}/{u}"));
    }
    if rows.is_empty() {
        return String::new();
    }
    format!(
        "\n# The process file's units (for the figure's axes and beside the CSV).\n[units]\n{}\n",
        rows.join("\n")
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
    let estimate = estimate_seconds(&file);
    if let Some(limit) = options.time_limit {
        anyhow::ensure!(
            estimate <= limit,
            "{}: the design of {} points and {} check points would take about {} (estimated), more than \
             --time-limit {limit} s; remove points, or raise the limit",
            path.display(),
            file.points.len(),
            file.checks.len(),
            duration(estimate)
        );
    }
    if !options.quiet && estimate > 30.0 {
        eprintln!(
            "designing {} points and {} check points: about {} (estimated on this machine's {} threads)",
            file.points.len(),
            file.checks.len(),
            duration(estimate),
            rayon::current_num_threads()
        );
    }
    // Checked before the work (the file's and the limit's errors first: they write nothing).
    crate::out::writable_dir(&options.out, "--out")?;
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
        // The scheduled controller with the user's map and the plant playing the points
        // (a design's process has no physical model of its own here).
        written.extend(crate::package::package_these(
            out,
            out,
            &["FopidController", "TestBenchPlant"],
        )?);
        simulation = Some(run_scenario(&scenario, &out.join("scenario"), options.quiet)?);
    }
    written.extend(report::write(&design, simulation.as_ref(), out)?);
    Ok(DesignRun {
        design,
        written,
        scenario: simulation,
    })
}

fn duration(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{seconds:.0} s")
    } else {
        format!("{:.1} min", seconds / 60.0)
    }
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
    use crate::simulate::{self, Controller, SimulateOptions};
    let all = simulate::loader::stderr_sink();
    let sink: simulate::loader::LogSink = std::sync::Arc::new(move |r: &simulate::loader::LogRecord| {
        use simulate::loader::Status;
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
    let report = simulate::simulate(scenario, &options).map_err(|e| anyhow::anyhow!("{}: {e}", scenario.display()))?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    Ok(ScenarioOutcome {
        summary: simulate::summary(&report),
        diverged: report.diverged().len(),
        stopped: report.stopped().len(),
        files,
    })
}
