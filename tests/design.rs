//! `fopid design` on the test bench written as transfer functions (it must give the shipped
//! test-bench results) and on the shipped example (its scheduled controller judged between
//! its points, with the full process in the loop).
#![forbid(unsafe_code)]

use fopid_tests::{data, root};
use fopid_tools::design::{self, file, report};
use fopid_tools::mapfit;
use fopid_tools::pipeline::{self, RbfScheduler, ReducedPlant, TunedFile};
use plant_science::{Family, Plant};

/// Descending coefficients of a product of ascending factor lists.
fn descending(factors: &[Vec<f64>]) -> Vec<f64> {
    let mut acc = vec![1.0];
    for f in factors {
        let mut out = vec![0.0; acc.len() + f.len() - 1];
        for (i, a) in acc.iter().enumerate() {
            for (j, b) in f.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        acc = out;
    }
    acc.reverse();
    acc
}

/// The paper's 38 plants as `num`/`den` coefficient lists, expanded: how a user who has the
/// transfer functions writes them.
fn bench_as_transfer_functions() -> String {
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    // Eq. 8 as published: the shipped test-bench results were tuned with it.
    let mut text = String::from("name = \"test bench as transfer functions\"\n[design]\ncost = \"paper\"\n");
    for plant in Plant::paper_bench() {
        let Plant::TestBench { family, parameter: p } = plant else {
            unreachable!()
        };
        let (num, lags): (Vec<f64>, Vec<f64>) = match family {
            Family::P1 => (vec![1.0], vec![1.0; p as usize]),
            Family::P2 => (vec![1.0], vec![1.0, p, p * p, p * p * p]),
            Family::P3 => (vec![1.0], vec![1.0, p, p]),
            Family::P4 => (vec![-p, 1.0], vec![1.0; 3]),
            Family::Soptd => unreachable!(),
        };
        let den = descending(&lags.iter().map(|&t| vec![1.0, t]).collect::<Vec<_>>());
        text.push_str(&format!(
            "[[point]]\nname = \"{plant}\"\nnum = [{}]\nden = [{}]\n",
            list(&num),
            list(&den)
        ));
    }
    text
}

const PARAMETERS: [&str; 5] = ["Kp", "Ki", "Kd", "lambda", "mu"];

/// The largest relative difference seen per kind of quantity, printed and then checked.
#[derive(Default)]
struct Worst(std::collections::BTreeMap<&'static str, (f64, String)>);

impl Worst {
    fn see(&mut self, kind: &'static str, a: f64, b: f64, what: &str) {
        let d = (a - b).abs() / b.abs().max(1e-3);
        let e = self.0.entry(kind).or_insert((0.0, String::new()));
        if d.is_nan() || d > e.0 {
            *e = (d, format!("{what}: {a} vs {b}"));
        }
    }

    fn check(&self, kind: &'static str, limit: f64) {
        let (d, what) = &self.0[kind];
        eprintln!("{kind}: largest relative difference {d:.3e} ({what})");
        assert!(*d <= limit, "{kind}: {d:e} > {limit:e} at {what}");
    }
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn the_test_bench_as_transfer_functions_gives_the_shipped_results() {
    let file = file::parse(&bench_as_transfer_functions()).unwrap();
    assert_eq!(file.points.len(), 38);
    let d = design::compute(&file, 1, true).unwrap();
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&data("reduced.json")).unwrap();
    let tuned: TunedFile = pipeline::read_json(&data("tuned.json")).unwrap();
    // The settings are the paper's: every bench gain is 1, so no bound is raised.
    assert_eq!(d.tuned.settings, tuned.settings);
    let mut w = Worst::default();
    // (s + 1)^20 and its kin are factored from their coefficients, so the processes agree
    // with the bench's to rounding (about 1e-11 relative for n = 20), and so do the fits.
    for ((got, want), t) in d.points.iter().zip(&reduced).zip(&tuned.plants) {
        let name = &got.point.name;
        let (g, r) = (got.reduced.model, want.model);
        for (a, b, what) in [
            (g.k, r.k, "K"),
            (g.l, r.l, "L"),
            (g.tau1, r.tau1, "tau1"),
            (g.tau2, r.tau2, "tau2"),
        ] {
            w.see("reduction", a, b, &format!("{name} {what}"));
        }
        w.see(
            "J_nyquist",
            got.reduced.j_nyquist,
            want.j_nyquist,
            &format!("{name} J_nyquist"),
        );
        for (c, e, what) in [(got.tuned.pid, t.pid, "PID"), (got.tuned.fopid, t.fopid, "FOPID")] {
            let (a, b) = (c.params.to_vec(), e.params.to_vec());
            // mu of a loop whose Kd K / T is below the map's MU_WEIGHT_SCALE does not matter
            // (the map leaves it to the neighbours for that reason), and the GA's is arbitrary.
            let mu_matters = e.params.kd * r.k / r.residence_time() >= controller_science::map::MU_WEIGHT_SCALE;
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                if k == 4 && !mu_matters {
                    continue;
                }
                w.see(PARAMETERS[k], *x, *y, &format!("{name} {what} {}", PARAMETERS[k]));
            }
            w.see("J", c.cost.j, e.cost.j, &format!("{name} {what} J"));
            w.see(
                "J_full",
                c.j_full.unwrap(),
                e.j_full.unwrap(),
                &format!("{name} {what} J_full"),
            );
        }
    }
    // Measured: reductions 5.8e-8 (the Nelder-Mead tolerance on a target that differs by
    // rounding), J 2.4e-7 (the GA + polish's convergence, 2.5e-7 in the README), parameters
    // up to 2e-3 where the optimum is flat (P3(10)'s PID), J_full 9.6e-6.
    let limits = [
        ("reduction", 1e-6),
        ("J_nyquist", 1e-8),
        ("Kp", 1e-2),
        ("Ki", 1e-2),
        ("Kd", 1e-2),
        ("lambda", 1e-4),
        ("mu", 1e-3),
        ("J", 1e-6),
        ("J_full", 1e-4),
    ];
    for (kind, limit) in limits {
        w.check(kind, limit);
    }
    // The networks: the paper's (exact interpolation of the 38 optima) and the map fitted
    // as `fopid train --network map --tuned data/tuned.json` fits it. Where an output does
    // not matter (mu with Kd ~ 0) or the optimum is flat, parameters differ as above; what
    // the networks schedule is compared by its J at the 38 points.
    let shipped: RbfScheduler = pipeline::read_json(&data("rbf.json")).unwrap();
    for (a, b) in d.scheduler.paper.fopid.centers.iter().zip(&shipped.fopid.centers) {
        for (x, y) in a.iter().zip(b) {
            w.see("network centre", *x, *y, "paper network centre");
        }
    }
    let (maps, _) = mapfit::train_maps(&tuned, true).unwrap();
    assert_eq!(
        (d.scheduler.maps.pid.spread, d.scheduler.maps.pid.ridge),
        (maps.pid.spread, maps.pid.ridge)
    );
    assert_eq!(
        (d.scheduler.maps.fopid.spread, d.scheduler.maps.fopid.ridge),
        (maps.fopid.spread, maps.fopid.ridge)
    );
    let cost = &tuned.settings.cost;
    let j = |p: &controller_science::fopid::FopidParams, m: &plant_science::SoptdModel| {
        controller_science::tuning::closed_loop(&Plant::Soptd(*m).process(), p, cost, cost.horizon(m), None).j
    };
    for r in &reduced {
        let m = r.model;
        let name = format!("P{}({})", r.family, r.parameter);
        for (kind, a, b) in [
            (
                "paper network J",
                d.scheduler.paper.pid_params(&m),
                shipped.pid_params(&m),
            ),
            (
                "paper network J",
                d.scheduler.paper.fopid_params(&m),
                shipped.fopid_params(&m),
            ),
            (
                "map J",
                d.scheduler.maps.pid.evaluate(&m).unwrap().params,
                maps.pid.evaluate(&m).unwrap().params,
            ),
            (
                "map J",
                d.scheduler.maps.fopid.evaluate(&m).unwrap().params,
                maps.fopid.evaluate(&m).unwrap().params,
            ),
        ] {
            w.see(kind, j(&a, &m), j(&b, &m), &name);
        }
    }
    // Measured: centres 5e-6, J of the scheduled controllers 2.4e-7 (paper) and 7.8e-7 (map).
    for (kind, limit) in [("network centre", 1e-4), ("paper network J", 1e-6), ("map J", 1e-5)] {
        w.check(kind, limit);
    }
    reproduces_its_points(&d, "the test bench");
}

/// Every line of a Markdown table in `md` has as many unescaped `|` as its header.
fn tables_are_well_formed(md: &str) {
    let cells = |line: &str| line.replace("\\|", "").matches('|').count();
    let mut header = None;
    for line in md.lines() {
        match (line.starts_with('|'), header) {
            (true, None) => header = Some(cells(line)),
            (true, Some(n)) => assert_eq!(cells(line), n, "{line}"),
            (false, _) => header = None,
        }
    }
}

/// The map at its own design points: J within 1.02 of the GA optimum's, no fallback, and
/// the scheduled loops track (the report's 'The map at its design points').
fn reproduces_its_points(d: &design::Design, what: &str) {
    for fractional in [false, true] {
        let own = report::own_points(d, fractional);
        assert!(own.reproduces, "{what}: {own:?}");
    }
}

#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn the_example_schedules_well_between_its_points() {
    let (file, mut d) = example_scaled(1.0);
    // A name with the table's separator must not break report.md (names reach only the
    // report, so the design is the example's, renamed after).
    d.checks[0].point.name = "0.0625 L/s | low".into();
    assert_eq!(file.points.len(), 6);
    assert!(file.checks.len() >= 5);
    let gains: Vec<f64> = file.points.iter().map(|p| p.process.gain).collect();
    assert!(
        gains.iter().any(|&k| k > 2.0) && gains.iter().any(|&k| k < 1.0),
        "{gains:?}"
    );
    for p in &d.points {
        assert!(p.pid.check.stable && p.fopid.check.stable, "{}", p.point.name);
        assert!(
            p.reduced.step_error < 0.05,
            "{}: {}",
            p.point.name,
            p.reduced.step_error
        );
    }
    for c in &d.checks {
        for k in [&c.pid, &c.fopid] {
            assert!(!k.diverged && k.check.stable, "{}", c.point.name);
            assert!(k.in_domain, "{} lies between the design points", c.point.name);
        }
    }
    // The FOPID, the controller the FMU schedules, meets every target; the PID meets the
    // median and the in-domain maximum (its worst check is in the README).
    let fopid = report::quality(&d.checks, true).unwrap();
    assert!(fopid.meets_targets, "{fopid:?}");
    let pid = report::quality(&d.checks, false).unwrap();
    assert!(pid.median <= report::TARGETS.median, "{pid:?}");
    assert!(pid.max_in_domain <= report::TARGETS.max_in_domain, "{pid:?}");
    assert_eq!(pid.unstable, 0);
    // Judged against the optimum on the full process, which the SOPTD optimum and the
    // scheduled controller cannot beat.
    for c in &d.checks {
        for k in [&c.pid, &c.fopid] {
            let opt = k.j_opt_full.unwrap();
            assert!(opt <= k.j_full && opt <= k.j_ga_full, "{}: {k:?}", c.point.name);
        }
    }
    reproduces_its_points(&d, "the example");
    assert!(
        report::problems(&d, None).is_empty(),
        "{:?}",
        report::problems(&d, None)
    );
    let md = report::markdown(&d, None);
    assert!(md.contains("| 0.0625 L/s \\| low |"), "the name escaped");
    tables_are_well_formed(&md);
}

/// The example with every process gain times `factor` (u in another unit, or a reverse
/// sign), designed with the default cost; each factor is designed once per test run (the
/// tests share the designs, as a design takes some seconds).
fn example_scaled(factor: f64) -> (file::ProcessFile, design::Design) {
    use std::sync::{Arc, Mutex, OnceLock};
    type Cell = Arc<OnceLock<(file::ProcessFile, design::Design)>>;
    static DESIGNS: Mutex<Vec<(u64, Cell)>> = Mutex::new(Vec::new());
    let cell = {
        let mut all = DESIGNS.lock().unwrap();
        match all.iter().find(|(bits, _)| *bits == factor.to_bits()) {
            Some((_, c)) => c.clone(),
            None => {
                let c: Cell = Arc::default();
                all.push((factor.to_bits(), c.clone()));
                c
            }
        }
    };
    cell.get_or_init(|| design_scaled(factor)).clone()
}

fn design_scaled(factor: f64) -> (file::ProcessFile, design::Design) {
    let mut f = file::read(&root().join("examples/water-heater.toml")).unwrap();
    assert_eq!(
        f.design.cost,
        controller_science::tuning::CostKind::Normalized,
        "the default cost"
    );
    for p in f.points.iter_mut().chain(f.checks.iter_mut()) {
        p.process.gain *= factor;
    }
    let d = design::compute(&f, f.design.seed, true).unwrap();
    (f, d)
}

/// The same design in another unit of u (gains x100 and x0.01) gives the same controllers up
/// to the unit: gains within 1 % (times the unit's factor), orders within 0.01, at every
/// point, PID and FOPID; the scheduled check points likewise. A reverse-acting copy (gains
/// x -1) gives the gains of the other sign, each loop the same.
#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn the_default_cost_gives_the_same_controllers_in_any_unit_of_u() {
    let (_, base) = example_scaled(1.0);
    for factor in [100.0, 0.01, -1.0] {
        let (_, d) = example_scaled(factor);
        let pairs = base.points.iter().zip(&d.points).flat_map(|(a, b)| {
            [
                (a.point.name.clone(), a.tuned.pid.params, b.tuned.pid.params),
                (a.point.name.clone(), a.tuned.fopid.params, b.tuned.fopid.params),
            ]
        });
        let checks = base.checks.iter().zip(&d.checks).flat_map(|(a, b)| {
            [
                (a.point.name.clone(), a.pid.params, b.pid.params),
                (a.point.name.clone(), a.fopid.params, b.fopid.params),
            ]
        });
        for (name, a, b) in pairs.chain(checks) {
            for (what, x, y) in [("Kp", a.kp, b.kp), ("Ki", a.ki, b.ki), ("Kd", a.kd, b.kd)] {
                let expected = x / factor;
                assert!(
                    (y - expected).abs() <= 0.01 * expected.abs() + 1e-12,
                    "x{factor} {name}: {what} {y} vs {expected}"
                );
            }
            assert!((a.lambda - b.lambda).abs() <= 0.01, "x{factor} {name}: lambda");
            assert!((a.mu - b.mu).abs() <= 0.01, "x{factor} {name}: mu");
        }
        assert_eq!(d.action, factor.signum());
    }
}

/// Small and large gains with the default cost: every tuned and scheduled loop tracks on the
/// full process (final error within 1 % of the step at the horizon) and is stable, and the
/// map schedules its own design points without a fallback.
#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn small_and_large_gains_control_with_the_default_cost() {
    use controller_science::tuning::closed_loop;
    for factor in [0.01, 25.0] {
        let (f, d) = example_scaled(factor);
        let cost = &d.tuned.settings.cost;
        let gains: Vec<f64> = f.points.iter().map(|p| p.process.gain).collect();
        assert!(
            gains.iter().all(|k| if factor < 1.0 { *k <= 0.05 } else { *k >= 19.9 }),
            "{gains:?}"
        );
        for (p, t) in f.points.iter().zip(&d.tuned.plants) {
            let horizon = cost.horizon(&t.model);
            for c in [t.pid.params, t.fopid.params] {
                let mut last = None;
                let mut rec = |s: controller_science::tuning::Sample| last = Some(s);
                let run = closed_loop(&p.process, &c, cost, horizon, Some(&mut rec));
                assert!(!run.diverged, "x{factor} {}: diverged", p.name);
                let e = last.unwrap().e;
                assert!(e.abs() <= 0.01, "x{factor} {}: final error {e} of a unit step", p.name);
            }
        }
        for c in &d.checks {
            for k in [&c.pid, &c.fopid] {
                assert!(!k.diverged && k.check.stable, "x{factor} {}", c.point.name);
                assert!(k.tracks, "x{factor} {}: final error {}", c.point.name, k.final_error);
            }
        }
        // The check points meet the scheduling targets against the full-process optimum,
        // and the map reproduces its own points.
        for fractional in [false, true] {
            let q = report::quality(&d.checks, fractional).unwrap();
            assert!(q.meets_targets, "x{factor} fractional {fractional}: {q:?}");
        }
        reproduces_its_points(&d, &format!("x{factor}"));
        assert!(
            report::problems(&d, None).is_empty(),
            "x{factor}: {:?}",
            report::problems(&d, None)
        );
    }
}

/// Eq. 8 on a small-gain family (the steam heater of the design issue: K 0.04-0.24) gives
/// loops that do not hold their set-point; the design must say so, not pass them. The
/// same family with the default cost tracks (the test above).
#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn loops_that_do_not_track_are_flagged() {
    let mut f = file::read(&root().join("examples/water-heater.toml")).unwrap();
    f.design.cost = controller_science::tuning::CostKind::Paper;
    for p in f.points.iter_mut().chain(f.checks.iter_mut()) {
        p.process.gain *= 0.05;
    }
    let d = design::compute(&f, f.design.seed, true).unwrap();
    let untracked: Vec<&str> = d
        .points
        .iter()
        .filter(|p| !p.pid.tracks || !p.fopid.tracks)
        .map(|p| p.point.name.as_str())
        .collect();
    assert!(
        !untracked.is_empty(),
        "eq. 8 at K = 0.04 gives a controller that does not control"
    );
    let problems = report::problems(&d, None);
    for name in untracked {
        assert!(
            problems
                .iter()
                .any(|p| p.starts_with(name) && p.contains("does not track")),
            "{name}: {problems:?}"
        );
    }
    assert!(report::markdown(&d, None).contains("NO TRACKING"));
}
