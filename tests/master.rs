//! The master on the project's FMUs (built by `fopid package` into dist/): it reproduces the
//! library's closed loop (so the controller's feedthrough u(y) gets this step's y, no extra
//! delay), and a scenario run is the same bytes for the same seed.
#![forbid(unsafe_code)]

use controller_science::fopid::FopidParams;
use controller_science::tuning::{closed_loop, CostSettings};
use fopid_tests::{dist, root};
use fopid_tools::simulate::{self, loader, system::System, Controller, SimulateOptions};
use plant_science::{Plant, SoptdModel};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fopid-master-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn quiet() -> loader::LogSink {
    Arc::new(|_: &loader::LogRecord| {})
}

fn soptd_loop_toml(m: &SoptdModel, p: &FopidParams, h: f64, stop: f64) -> String {
    format!(
        r#"record = ["controller.e", "controller.u"]
[experiment]
stop = {stop:?}
step = {h:?}
[[fmu]]
name = "plant"
path = "{plant}"
start = {{ family = 0, soptd_K = {K:?}, soptd_L = {L:?}, soptd_tau1 = {t1:?}, soptd_tau2 = {t2:?} }}
[[fmu]]
name = "controller"
path = "{ctrl}"
start = {{ r = 1.0, sampleStep = {h:?}, controllerType = 1, scheduling = false, fixed_Kp = {kp:?}, fixed_Ki = {ki:?}, fixed_Kd = {kd:?}, fixed_lambda = {la:?}, fixed_mu = {mu:?} }}
[[connection]]
from = "controller.u"
to = "plant.u"
[[connection]]
from = "plant.y"
to = "controller.y"
"#,
        plant = dist("TestBenchPlant.fmu").display(),
        ctrl = dist("FopidController.fmu").display(),
        K = m.k,
        L = m.l,
        t1 = m.tau1,
        t2 = m.tau2,
        kp = p.kp,
        ki = p.ki,
        kd = p.kd,
        la = p.lambda,
        mu = p.mu,
    )
}

#[test]
fn master_closed_loop_reproduces_the_library_cost() {
    let model = SoptdModel {
        k: 0.97,
        l: 0.83,
        tau1: 1.9,
        tau2: 0.37,
    };
    let params = FopidParams {
        kp: 0.9,
        ki: 0.45,
        kd: 0.3,
        lambda: 0.93,
        mu: 0.61,
    };
    let settings = CostSettings::default();
    let horizon = settings.horizon(&model);
    let steps = settings.steps(horizon);
    let expected = closed_loop(
        &Plant::soptd(model).unwrap().process(),
        &params,
        &settings,
        horizon,
        None,
    );
    let dir = scratch("loop");
    let file = dir.join("loop.toml");
    // The connections are listed in the "wrong" order on purpose: the master must order them.
    std::fs::write(
        &file,
        soptd_loop_toml(&model, &params, settings.h, steps as f64 * settings.h),
    )
    .unwrap();
    let system = System::load(&file, &[]).unwrap();
    let traj = simulate::run::run(
        &system,
        simulate::run::RunOptions {
            overrides: vec![],
            events: vec![],
            sink: quiet(),
            progress: None,
        },
    )
    .unwrap();
    assert!(traj.stopped.is_none());
    let (t, e, u) = (
        traj.column("time").unwrap(),
        traj.column("controller.e").unwrap(),
        traj.column("controller.u").unwrap(),
    );
    assert_eq!(t.len(), steps + 1);
    let j: f64 = (0..steps).map(|k| settings.h * (t[k] * e[k].abs() + u[k] * u[k])).sum();
    assert!(
        (j - expected.j).abs() < 1e-9,
        "master J = {j}, library J = {}",
        expected.j
    );
    // t_k = t0 + k h exactly, not accumulated.
    for (k, tk) in t.iter().enumerate() {
        assert_eq!(*tk, k as f64 * settings.h);
    }
}

fn simulate(out: &Path, seed: u64) -> simulate::SimulateReport {
    let options = SimulateOptions {
        compare: vec![Controller::Pid, Controller::Fopid],
        runs: 1,
        seed: Some(seed),
        out: out.to_path_buf(),
        quiet: true,
        sink: quiet(),
    };
    dist("TestBenchPlant.fmu");
    dist("FopidController.fmu");
    simulate::simulate(&root().join("scenarios/paper.toml"), &options).unwrap()
}

#[test]
fn same_seed_same_bytes_and_fopid_metrics_are_reported() {
    let (a, b, c) = (scratch("a"), scratch("b"), scratch("c"));
    let ra = simulate(&a, 5);
    simulate(&b, 5);
    simulate(&c, 6);
    for name in ["paper-pid.csv", "paper-fopid.csv", "paper.svg"] {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(x == y, "{name} differs between two runs with the same seed");
    }
    // The metrics JSON names the files it wrote (which include the output directory).
    let metrics = |d: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("paper-metrics.json")).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("files");
        v
    };
    assert_eq!(metrics(&a), metrics(&b));
    assert_ne!(
        std::fs::read(a.join("paper-fopid.csv")).unwrap(),
        std::fs::read(c.join("paper-fopid.csv")).unwrap()
    );
    let r = &ra.realizations[0];
    let real = r.realization.as_ref().unwrap();
    let cmp = r.comparison.as_ref().unwrap();
    assert_eq!(cmp.switches, real.switch_steps().len());
    // Holds of at most 120 s put set-point changes, and with them switches, before 120,
    // 240, 360 and 480 s: at least 4 in 600 s.
    assert!(
        cmp.switches >= 4,
        "600 s with holds of 60-120 s has at least 4 switches, got {}",
        cmp.switches
    );
    for run in &r.runs {
        assert!(run.stopped.is_none());
        assert_eq!(run.metrics.as_ref().unwrap().segments.len(), cmp.switches + 1);
    }
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn the_default_scenario_gives_the_shipped_results_byte_for_byte() {
    // The golden files of `tools/run-main.sh`'s first run: a redesign must keep them.
    let out = scratch("golden");
    simulate(&out, 1);
    let shipped = root().join("results");
    assert!(
        std::fs::read(out.join("paper.svg")).unwrap() == std::fs::read(shipped.join("paper.svg")).unwrap(),
        "results/paper.svg differs from what the default scenario draws now: run `bash tools/bless.sh`"
    );
    // The metrics JSON names the system file and the files it wrote as given (run-main.sh
    // runs from the root with relative paths; this test passes absolute ones).
    let written = std::fs::read_to_string(out.join("paper-metrics.json"))
        .unwrap()
        .replace(&format!("{}/", out.display()), "results/")
        .replace(&format!("{}/", root().display()), "");
    assert!(
        written == std::fs::read_to_string(shipped.join("paper-metrics.json")).unwrap(),
        "results/paper-metrics.json differs from what the default scenario measures now: run `bash tools/bless.sh`"
    );
}

/// The paper's exact network schedules loops that diverge (scenarios/paper-network.toml);
/// under the supervisor's check of the realized loop, in the continuous scenario over 100
/// seeds, every such schedule is caught and falls back: no realization diverges, PID or
/// FOPID. (With the ideal continuous-time check, 15 of 40 FOPID realizations diverged.)
#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn the_supervisor_catches_every_diverging_schedule_of_the_paper_network() {
    dist("TestBenchPlant.fmu");
    dist("FopidController.fmu");
    let out = scratch("paper-network-supervised");
    let options = SimulateOptions {
        compare: vec![Controller::Pid, Controller::Fopid],
        runs: 100,
        seed: None,
        out: out.clone(),
        quiet: true,
        sink: quiet(),
    };
    let r = simulate::simulate(&root().join("scenarios/paper-network-supervised.toml"), &options).unwrap();
    assert_eq!(r.realizations.len(), 100);
    assert!(r.diverged().is_empty(), "diverged: {:?}", r.diverged());
    // The network's answers were refused somewhere: the test is of the supervisor, not of a
    // scenario in which the network happened to behave.
    let fallbacks = std::fs::read_to_string(out.join("paper-network-supervised-fopid.csv")).unwrap();
    let header: Vec<&str> = fallbacks.lines().next().unwrap().split(',').collect();
    let column = header.iter().position(|h| *h == "\"controller.fallback\"").unwrap();
    assert!(
        fallbacks
            .lines()
            .skip(1)
            .any(|l| l.split(',').nth(column).is_some_and(|v| v.parse::<f64>() == Ok(1.0))),
        "no fallback in the last realization's FOPID run"
    );
}
