//! The shipped pipeline data against the code that made it.
#![forbid(unsafe_code)]

use controller_science::tuning::closed_loop;
use fopid_tests::data;
use fopid_tools::pipeline::{self, RbfScheduler, ReducedPlant, TunedFile};
use plant_science::{reduce, Plant, ReductionOptions};

fn shipped() -> (Vec<ReducedPlant>, TunedFile, RbfScheduler) {
    (
        pipeline::read_json(&data("reduced.json")).unwrap(),
        pipeline::read_json(&data("tuned.json")).unwrap(),
        pipeline::read_json(&data("rbf.json")).unwrap(),
    )
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn shipped_reduction_is_what_reduce_writes() {
    let (reduced, _, _) = shipped();
    let fresh = pipeline::reduce_all(&Plant::paper_bench(), &ReductionOptions::default(), true);
    assert_eq!(
        serde_json::to_string(&fresh).unwrap(),
        serde_json::to_string(&reduced).unwrap(),
        "data/reduced.json is stale: run `bash tools/bless.sh` (or `fopid reduce` for this file alone)"
    );
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn each_reduction_is_the_best_fit_of_eq1() {
    // A search ten times longer (10x samples and starts, other seeds) finds nothing
    // better by more than 1e-6 relative, on a sample of plants from every family.
    let (reduced, _, _) = shipped();
    for r in reduced.iter().step_by(4) {
        let plant = r.plant().unwrap();
        let long = ReductionOptions {
            samples: 4000,
            starts: 80,
            seed: 99,
            ..Default::default()
        };
        let best = reduce(&plant.process(), &long);
        assert!(
            best.j_nyquist >= r.j_nyquist * (1.0 - 1e-6),
            "{plant}: shipped J = {}, a longer search found {}",
            r.j_nyquist,
            best.j_nyquist
        );
    }
}

/// The paper's finding on the shipped optima: the FOPID improves on the PID. The GA seeds the
/// FOPID with the PID optimum (`tune_both`), so "no worse" holds by construction; what this
/// checks is that the fractional orders buy something: J at least 0.1 % lower at 35 of the
/// 38 plants and 1 % lower at 25 (measured: 35 and 25, median ratio 0.982). The numbers are
/// the code's, not only the file's: `shipped_tuning_is_what_tune_writes` re-runs the GA and
/// compares the bytes.
#[test]
fn the_shipped_fopid_optima_improve_on_the_pid_optima() {
    let (_, tuned, _) = shipped();
    assert_eq!(tuned.plants.len(), 38);
    let ratios: Vec<f64> = tuned.plants.iter().map(|p| p.fopid.cost.j / p.pid.cost.j).collect();
    for (p, r) in tuned.plants.iter().zip(&ratios) {
        assert!(*r <= 1.0, "{}:{} FOPID/PID J = {r}", p.family, p.parameter);
    }
    let better = |by: f64| ratios.iter().filter(|&&r| r < 1.0 - by).count();
    assert!(better(1e-3) >= 35, "FOPID 0.1 % better at {} plants", better(1e-3));
    assert!(better(1e-2) >= 25, "FOPID 1 % better at {} plants", better(1e-2));
}

#[test]
fn shipped_costs_are_reproduced_by_the_loop() {
    let (_, tuned, _) = shipped();
    for p in tuned.plants.iter().step_by(5) {
        let process = Plant::Soptd(p.model).process();
        for c in [p.pid, p.fopid] {
            let again = closed_loop(&process, &c.params, &tuned.settings.cost, p.horizon, None);
            assert_eq!(again.j, c.cost.j);
        }
    }
}

/// Relative error at most 1e-6; a target that is exactly zero (mu where the GA set Kd to 0)
/// is measured against 1e-4 instead of itself.
fn close(got: f64, want: f64) -> bool {
    (got - want).abs() <= 1e-6 * want.abs().max(1e-4)
}

#[test]
fn rbf_is_exact_at_the_training_points() {
    let (_, tuned, rbf) = shipped();
    assert_eq!(
        rbf,
        pipeline::train(&tuned).unwrap(),
        "data/rbf.json is stale: run `bash tools/bless.sh` (or `fopid train --network paper`)"
    );
    for p in &tuned.plants {
        let got = rbf.fopid_params(&p.model).to_vec();
        let want = p.fopid.params.to_vec();
        for (g, w) in got.iter().zip(&want) {
            assert!(close(*g, *w), "{}:{} {got:?} vs {want:?}", p.family, p.parameter);
        }
        let got = rbf.pid_params(&p.model).to_vec();
        let want = p.pid.params.to_vec();
        for (g, w) in got.iter().zip(&want).take(3) {
            assert!(close(*g, *w), "{}:{} {got:?} vs {want:?}", p.family, p.parameter);
        }
    }
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn same_seed_same_bytes() {
    let (reduced, tuned, _) = shipped();
    let sample: Vec<ReducedPlant> = reduced.iter().copied().step_by(9).collect();
    let mut settings = tuned.settings.clone();
    settings.ga.generations = 15;
    let a = pipeline::tune_all(&sample, &settings, 5, true).unwrap();
    let b = pipeline::tune_all(&sample, &settings, 5, true).unwrap();
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn shipped_tuning_is_what_tune_writes() {
    // The whole GA + polish on all 38 plants again (about 15 s on two cores in release).
    let (reduced, tuned, _) = shipped();
    let fresh = pipeline::tune_all(&reduced, &tuned.settings, tuned.seed, true).unwrap();
    assert_eq!(
        serde_json::to_string(&fresh).unwrap(),
        serde_json::to_string(&tuned).unwrap(),
        "data/tuned.json is stale: run `bash tools/bless.sh` (or `fopid tune`)"
    );
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn shipped_figures_are_what_figures_draws() {
    // figures/*.svg (Figs. 3-10 and the step responses) are golden files: `fopid figures`
    // must draw them byte for byte from the shipped data.
    let (reduced, tuned, _) = shipped();
    let scheduler = pipeline::load_scheduler(&data("schedule.json"), &data("rbf.json")).unwrap();
    let out = std::env::temp_dir().join(format!("fopid-figures-{}", std::process::id()));
    let written =
        fopid_tools::figures::write_all(&reduced, &tuned, &scheduler.paper, &scheduler.maps, &out, true).unwrap();
    assert_eq!(written.len(), 9);
    for path in written {
        let name = path.file_name().unwrap();
        let shipped = fopid_tests::root().join("figures").join(name);
        assert!(
            std::fs::read(&path).unwrap() == std::fs::read(&shipped).unwrap(),
            "{} differs from what `fopid figures` draws now: run `bash tools/bless.sh`",
            shipped.display()
        );
    }
}
