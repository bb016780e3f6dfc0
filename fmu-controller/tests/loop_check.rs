//! The supervisor's loop check against simulation of the loop as it runs: the realized
//! controller (`Fopid`) and the exact sampled process (`ProcessSimulator`) stepped the way a
//! master steps the two FMUs. "Stable" must mean bounded and "unstable" growing, and the gain
//! margin must be where simulation finds the boundary.

use controller_science::fo::Approximation;
use controller_science::fopid::{Fopid, FopidParams};
use controller_science::supervisor::{analyze, check_loop_on, LoopAnalysis};
use plant_science::{Family, Plant, Process, ProcessSimulator, SoptdModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const H: f64 = 0.05;

/// Loops whose Nyquist curve passes within this distance of -1 are near the stability
/// boundary: their growth or decay is too slow to classify by a finite simulation.
const BOUNDARY_BAND: f64 = 0.05;

/// Simulates the unit-step loop for `samples` and says whether |e| grows: the peak of the
/// last quarter against the peak of the quarter before it.
fn grows(p: &FopidParams, approximation: Approximation, process: &Process, samples: usize) -> bool {
    let mut c = Fopid::new(*p, approximation, H).expect("valid controller");
    let mut plant = ProcessSimulator::new(process);
    let (mut third, mut fourth) = (0.0f64, 0.0f64);
    for k in 0..samples {
        let e = 1.0 - plant.output();
        if !e.is_finite() || e.abs() > 1e12 {
            return true;
        }
        if k >= samples / 2 && k < 3 * samples / 4 {
            third = third.max(e.abs());
        } else if k >= 3 * samples / 4 {
            fourth = fourth.max(e.abs());
        }
        plant.advance(k as f64 * H, c.step(e), H);
    }
    fourth > 1.2 * third + 1e-9
}

fn samples_for(process: &Process) -> usize {
    let residence = process.lag_time() + process.delay;
    ((80.0 * residence / H) as usize).clamp(20_000, 80_000)
}

fn random_plant(rng: &mut ChaCha8Rng) -> Plant {
    if rng.random_bool(0.5) {
        let tau1 = 10f64.powf(rng.random_range(-1.0..1.0));
        Plant::soptd(SoptdModel {
            k: 10f64.powf(rng.random_range(-1.5..1.5)),
            l: rng.random_range(0.0..3.0),
            tau1,
            tau2: rng.random_range(0.0..1.0) * tau1,
        })
        .unwrap()
    } else {
        let family = Family::TEST_BENCH[rng.random_range(0..4)];
        let (lo, hi) = family.parameter_range();
        let hi = if family == Family::P1 { 20.0 } else { hi };
        let mut parameter = rng.random_range(lo..=hi);
        if family == Family::P1 {
            parameter = parameter.round();
        }
        Plant::test_bench(family, parameter).unwrap()
    }
}

fn random_controller(rng: &mut ChaCha8Rng, k: f64) -> FopidParams {
    let kd = if rng.random_bool(0.3) {
        0.0
    } else {
        10f64.powf(rng.random_range(-2.0..0.7))
    };
    FopidParams {
        kp: 10f64.powf(rng.random_range(-1.5..1.0)) / k,
        ki: 10f64.powf(rng.random_range(-2.0..0.5)) / k,
        kd: kd / k,
        lambda: rng.random_range(0.0..2.0),
        mu: rng.random_range(0.0..2.0),
    }
}

fn analysis(p: &FopidParams, approximation: Approximation, process: &Process) -> LoopAnalysis {
    analyze(p, &approximation, process, H).expect("a checkable loop")
}

/// `loops` random controllers (gains over three decades, both orders over [0, 2]) on
/// random SOPTD models and test-bench plants, both approximations: the check's verdict must
/// be the simulation's for every loop outside the boundary band, and the sample must hold
/// stable and unstable loops in numbers (at least 15 % each), or it tests nothing.
fn check_agrees_with_simulation(loops: usize, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut agree, mut banded, mut stable_count) = (0, 0, 0);
    let mut wrong = Vec::new();
    for i in 0..loops {
        let plant = random_plant(&mut rng);
        let process = plant.process();
        let p = random_controller(&mut rng, process.gain);
        let approximation = if i % 10 == 9 {
            Approximation::GrunwaldLetnikov { memory: 5.0 }
        } else {
            Approximation::default()
        };
        let a = analysis(&p, approximation, &process);
        if a.distance < BOUNDARY_BAND {
            banded += 1;
            continue;
        }
        let simulated_growth = grows(&p, approximation, &process, samples_for(&process));
        if a.check.stable != simulated_growth {
            agree += 1;
            stable_count += a.check.stable as usize;
        } else {
            wrong.push(format!(
                "{plant} {p:?} {approximation:?}: check stable = {} (poles outside {}, distance {:.3}), simulation grows = {simulated_growth}",
                a.check.stable, a.unstable_poles, a.distance
            ));
        }
    }
    eprintln!("{agree} agree ({stable_count} stable), {banded} in the boundary band");
    assert!(wrong.is_empty(), "{} disagreements:\n{}", wrong.len(), wrong.join("\n"));
    let enough = (0.15 * loops as f64) as usize;
    assert!(
        stable_count > enough && agree - stable_count > enough,
        "{stable_count} stable of {agree}"
    );
    assert!(banded < loops / 10, "{banded} in the band");
}

/// The default run's sample: 150 loops (a few seconds unoptimized).
#[test]
fn stable_means_bounded_and_unstable_means_growing() {
    check_agrees_with_simulation(150, 11);
}

/// The full sample: 2 000 loops (measured: 1 840 agree, 865 of them stable, 160 in the band).
#[test]
#[ignore = "slow characterization: run by tools/run-tests.sh (cargo test --release -- --include-ignored)"]
fn stable_means_bounded_and_unstable_means_growing_over_2000_loops() {
    check_agrees_with_simulation(2000, 2024);
}

/// Scaling the gains by 0.97 x the gain margin keeps the loop bounded, by 1.03 x makes it
/// grow: the margin is where simulation finds the boundary.
#[test]
fn the_gain_margin_is_where_simulation_finds_the_boundary() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut tested = 0;
    while tested < 60 {
        let plant = random_plant(&mut rng);
        let process = plant.process();
        let p = random_controller(&mut rng, process.gain);
        let a = analysis(&p, Approximation::default(), &process);
        if !a.check.stable || !a.check.gain_margin.is_finite() || a.check.gain_margin > 20.0 {
            continue;
        }
        let gm = a.check.gain_margin;
        let scaled = |f: f64| p.map_gains(|g| g * f);
        for (factor, expect_growth) in [(0.97, false), (1.03, true)] {
            let q = scaled(factor * gm);
            let samples = samples_for(&process) * 3;
            assert_eq!(
                grows(&q, Approximation::default(), &process, samples),
                expect_growth,
                "{plant} {p:?}: GM {gm}, gains x {factor} GM"
            );
        }
        tested += 1;
    }
}

/// The cases the continuous check called stable: the paper network's mu = 2.0 on P1(12),
/// mu >= 1.8 with the same gains, and lambda = 3. Each is checked against simulation.
#[test]
fn the_cases_the_ideal_check_missed() {
    let p1_12 = Plant::parse("P1:12").unwrap().process();
    let heater = Plant::soptd(SoptdModel {
        k: 1.0,
        l: 1.0,
        tau1: 3.0,
        tau2: 1.0,
    })
    .unwrap()
    .process();
    let mut cases = Vec::new();
    for mu in [1.8, 1.9, 2.0] {
        cases.push((
            FopidParams {
                kp: 0.5714,
                ki: 0.0796,
                kd: 0.6466,
                lambda: 0.9979,
                mu,
            },
            &p1_12,
        ));
    }
    cases.push((
        FopidParams {
            kp: 0.8,
            ki: 0.4,
            kd: 0.3,
            lambda: 3.0,
            mu: 0.6,
        },
        &heater,
    ));
    for (p, process) in cases {
        let check = check_loop_on(&p, process, H);
        let growth = grows(&p, Approximation::default(), process, 40_000);
        assert!(
            growth,
            "{p:?} must diverge in simulation (else the case is not the one named)"
        );
        assert!(!check.stable, "{p:?}: {check:?}");
    }
}
