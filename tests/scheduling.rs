//! The scheduling off its training points (the shipped `data/schedule.json`): random plants
//! over every family's whole range, gain robustness, smoothness, leave-one-out, the
//! continuous scenario; and the shipped training data against the code that made it.
#![forbid(unsafe_code)]

use fopid_tests::{data, dist, root};
use fopid_tools::mapfit::{self, MapReport};
use fopid_tools::offgrid;
use fopid_tools::pipeline::{self, MapScheduler, ReducedPlant, TunedFile};
use fopid_tools::simulate::{self, loader, Controller, SimulateOptions};
use plant_science::{Plant, ReductionOptions};
use std::sync::Arc;

fn scheduler() -> pipeline::Scheduler {
    pipeline::load_scheduler(&data("schedule.json"), &data("rbf.json")).unwrap()
}

fn training() -> TunedFile {
    pipeline::read_json(&data("training-tuned.json")).unwrap()
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn shipped_training_set_and_maps_are_what_the_pipeline_writes() {
    // Reduction, GA + polish on the 94 training plants (about 90 s on two cores in
    // release) and the cross-validated fit of both maps, compared byte for byte.
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&data("training-reduced.json")).unwrap();
    let fresh = pipeline::reduce_all(&Plant::training_bench(), &ReductionOptions::default(), true);
    assert_eq!(
        serde_json::to_string(&fresh).unwrap(),
        serde_json::to_string(&reduced).unwrap(),
        "data/training-reduced.json is stale: run `bash tools/bless.sh` (or `fopid reduce --set training`)"
    );
    let tuned = training();
    let again = pipeline::tune_all(&reduced, &tuned.settings, tuned.seed, true).unwrap();
    assert_eq!(
        serde_json::to_string(&again).unwrap(),
        serde_json::to_string(&tuned).unwrap(),
        "data/training-tuned.json is stale: run `bash tools/bless.sh` (or `fopid tune --set training`)"
    );
    let shipped: MapScheduler = pipeline::read_json(&data("schedule.json")).unwrap();
    let (maps, report) = mapfit::train_maps(&tuned, true).unwrap();
    assert_eq!(
        shipped, maps,
        "data/schedule.json is stale: run `bash tools/bless.sh` (or `fopid train`)"
    );
    let shipped_report: MapReport = pipeline::read_json(&data("schedule-report.json")).unwrap();
    assert_eq!(
        shipped_report, report,
        "data/schedule-report.json is stale: run `bash tools/bless.sh` (or `fopid train`)"
    );
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn off_grid_plants_gain_changes_and_small_input_changes() {
    // 64 random plants (16 per family, none a training point), each reduced and GA-tuned.
    let r = offgrid::run(&scheduler(), &training(), 16, 7, true);
    assert_eq!(r.points.len(), 64);
    for (name, s) in [("PID", &r.map_pid), ("FOPID", &r.map_fopid)] {
        assert!(s.median <= 1.005, "{name}: median J ratio {}", s.median);
        assert!(s.p95 <= 1.02, "{name}: 95th percentile {}", s.p95);
        assert!(
            s.max_in_domain <= 1.05,
            "{name}: max inside the domain {}",
            s.max_in_domain
        );
        assert_eq!(s.unstable, 0, "{name}: unstable loops");
    }
    // K scaled by 0.5 ... 2 at every training point: J at most 5 % above the GA
    // controller with its gains divided by the factor, every loop stable.
    assert_eq!(r.gain.len(), 94 * offgrid::GAIN_FACTORS.len());
    assert!(r.gain_max_ratio <= 1.05, "gain robustness {}", r.gain_max_ratio);
    assert_eq!(r.gain_unstable, 0);
    // A 0.1 % change of any input moves no gain by more than 5 % (of itself, or of 1 % of
    // the largest normalized gain) and no order by more than 0.05.
    for s in [&r.smoothness.map_pid, &r.smoothness.map_fopid] {
        assert!(s.value <= 50.0, "{s:?}");
    }
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn leave_one_out_penalty_is_small() {
    let report: MapReport = pipeline::read_json(&data("schedule-report.json")).unwrap();
    for (name, r) in [("PID", &report.pid), ("FOPID", &report.fopid)] {
        let mut v: Vec<f64> = r.leave_one_out.iter().map(|l| l.ratio).collect();
        v.sort_by(f64::total_cmp);
        assert_eq!(v.len(), 94);
        assert!(v[v.len() / 2] <= 1.005, "{name}: LOO median {}", v[v.len() / 2]);
        assert!(v[v.len() - 1] <= 1.1, "{name}: LOO max {}", v[v.len() - 1]);
    }
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn continuous_scenario_never_diverges() {
    for fmu in ["TestBenchPlant.fmu", "FopidController.fmu"] {
        dist(fmu);
    }
    let out = std::env::temp_dir().join(format!("fopid-continuous-{}", std::process::id()));
    let options = SimulateOptions {
        compare: vec![Controller::Pid, Controller::Fopid],
        runs: 100,
        seed: Some(1),
        out: out.clone(),
        quiet: true,
        sink: Arc::new(|_: &loader::LogRecord| {}),
    };
    let report = simulate::simulate(&root().join("scenarios/paper-continuous.toml"), &options).unwrap();
    assert_eq!(report.realizations.len(), 100);
    assert!(report.stopped().is_empty());
    assert_eq!(report.diverged(), vec![], "diverged runs");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn p2_maps_steep_bend_near_alpha_0_456_is_the_reductions_poles_meeting() {
    // figures/pid-p2.svg and fopid-p2.svg bend sharply near alpha = 0.456. The cause is
    // the input, not the map: eq. 1's fit of P2 has two distinct poles below, and past
    // the point where they meet it keeps them equal (eq. 2's poles are real; the free
    // optimum would be a complex pair), so tau1 and tau2 approach each other like a
    // square root. The map follows continuously: fine steps of alpha move Kp by little.
    use controller_science::schedule::Network;
    use plant_science::Family;
    let scheduler = scheduler();
    let options = ReductionOptions::default();
    let mut merged_at = None;
    let mut previous: Option<f64> = None;
    let mut largest_step = 0.0f64;
    for i in 0..=120 {
        let alpha = 0.450 + 1e-4 * i as f64;
        let model = pipeline::reduce_one(
            &Plant::TestBench {
                family: Family::P2,
                parameter: alpha,
            },
            &options,
        )
        .model;
        if merged_at.is_none() && (model.tau1 - model.tau2).abs() < 1e-6 * model.tau1 {
            merged_at = Some(alpha);
        }
        let kp = scheduler.schedule(Network::Map, false, true, &model, 0.05).params.kp;
        if let Some(p) = previous {
            largest_step = largest_step.max((kp - p).abs() / p);
        }
        previous = Some(kp);
    }
    let merged_at = merged_at.expect("tau1 and tau2 meet between alpha 0.450 and 0.462");
    assert!((0.455..0.458).contains(&merged_at), "poles meet at {merged_at}");
    // A jump would show as one step of alpha moving Kp by percent; across the bend
    // Kp moves 0.3 % in 0.001 of alpha (0.6957 -> 0.7015), so 1e-4 steps stay below 0.5 %.
    assert!(largest_step < 5e-3, "largest relative Kp step {largest_step}");
}
