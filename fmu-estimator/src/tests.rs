//! The estimator against analytic and test-bench processes in closed loop.

use super::*;
use plant_science::{reduce, Family, Plant, Process, ProcessSimulator, ReductionOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A PI loop (SIMC tuning from `model`, the controller's knowledge) around `process`,
/// stepped at `h`, with set-points `steps` (time, value), noise of sd `noise` on the
/// measured y, which is measured about `offset` (0 unless set). Calls `each(t, estimator)`
/// after every sample.
pub(crate) struct Loop {
    pub sim: ProcessSimulator,
    pub kc: f64,
    pub ti: f64,
    pub integral: f64,
    pub u: f64,
    pub rng: ChaCha8Rng,
    pub noise: f64,
    pub offset: f64,
}

impl Loop {
    /// SIMC's PI for `model` (gain, integral time).
    fn tuning(model: &SoptdModel) -> (f64, f64) {
        let tc = model.l.max(0.3 * model.tau1).max(0.1);
        let kc = model.tau1 / (model.k * (tc + model.l));
        let ti = model.tau1.min(4.0 * (tc + model.l)).max(0.05);
        (kc, ti)
    }

    /// SIMC's PI for `model` from the next step on, bumpless: the integral is set so that u
    /// at the error `e` is what the old gains would make of it.
    fn retune(&mut self, model: &SoptdModel, e: f64) {
        let (kc, ti) = Self::tuning(model);
        let u = self.kc * (e + self.integral / self.ti);
        self.integral = (u / kc - e) * ti;
        (self.kc, self.ti) = (kc, ti);
    }

    pub fn new(process: &Process, model: &SoptdModel, noise: f64, seed: u64) -> Loop {
        let (kc, ti) = Self::tuning(model);
        let mut sim = ProcessSimulator::new(process);
        sim.set_rest(0.0);
        Loop {
            sim,
            kc,
            ti,
            integral: 0.0,
            u: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise,
            offset: 0.0,
        }
    }

    /// One step: measures y at t, computes u, feeds the estimator, advances the process.
    pub fn step(&mut self, t: f64, h: f64, r: f64, est: &mut Estimator) {
        let n: f64 = if self.noise > 0.0 {
            crate::tests::normal(&mut self.rng) * self.noise
        } else {
            0.0
        };
        let y = self.offset + self.sim.output() + n;
        let e = r - y;
        self.u = self.kc * (e + self.integral / self.ti);
        self.integral += e * h;
        est.sample(t, self.u, y).unwrap();
        self.sim.advance(t, self.u, h);
    }
}

pub(crate) fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn soptd_process(m: SoptdModel) -> Process {
    Plant::soptd(m).unwrap().process()
}

/// Runs a PI loop at step h for `seconds` with set-point `r(t)`; returns the estimator.
fn closed_loop(process: &Process, model: &SoptdModel, noise: f64, seconds: f64, r: impl Fn(f64) -> f64) -> Estimator {
    let mut lp = Loop::new(process, model, noise, 7);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    run_loop(&mut lp, &mut est, seconds, r);
    est
}

/// Steps `lp` at 0.05 s for `seconds` with set-point `r(t)`, feeding `est`; returns the
/// time of the first sample after which the estimate was valid (None: never).
fn run_loop(lp: &mut Loop, est: &mut Estimator, seconds: f64, r: impl Fn(f64) -> f64) -> Option<f64> {
    let h = 0.05;
    let mut valid_at = None;
    for k in 0..(seconds / h) as usize {
        let t = k as f64 * h;
        lp.step(t, h, r(t), est);
        if est.valid() && valid_at.is_none() {
            valid_at = Some(t);
        }
    }
    valid_at
}

fn steps(t: f64) -> f64 {
    if t < 100.0 {
        1.0
    } else {
        1.5
    }
}

#[test]
fn a_true_soptd_is_recovered_in_closed_loop() {
    let m = SoptdModel {
        k: 2.0,
        l: 1.3,
        tau1: 3.0,
        tau2: 0.7,
    };
    let est = closed_loop(&soptd_process(m), &m, 0.0, 200.0, steps);
    let e = est.model();
    assert!(est.valid() && est.identified());
    assert!((e.k / m.k - 1.0).abs() < 2e-3, "{e:?}");
    assert!((e.l - m.l).abs() < 0.05, "{e:?}");
    assert!((e.tau1 + e.tau2 - m.tau1 - m.tau2).abs() < 0.05, "{e:?}");
}

#[test]
fn an_open_loop_step_of_a_soptd_is_recovered_to_1e_3_with_a_fine_bank() {
    // 256 candidates up to 4 s: 16 ms apart at 1.3 s, resolved between them.
    let m = SoptdModel {
        k: 2.0,
        l: 1.3,
        tau1: 3.0,
        tau2: 0.7,
    };
    let mut sim = ProcessSimulator::new(&soptd_process(m));
    sim.set_rest(0.0);
    let mut est = Estimator::new(Settings {
        delays: 256,
        max_delay: 4.0,
        ..Settings::DEFAULT
    })
    .unwrap();
    let h = 0.05;
    for k in 0..2000 {
        let t = k as f64 * h;
        let u = if t < 20.0 {
            0.0
        } else if t < 50.0 {
            1.0
        } else {
            0.3
        };
        est.sample(t, u, sim.output()).unwrap();
        sim.advance(t, u, h);
    }
    let e = est.estimate().unwrap().model;
    for (got, want) in [(e.k, m.k), (e.l, m.l), (e.tau1, m.tau1), (e.tau2, m.tau2)] {
        assert!((got - want).abs() < 1e-3 * want.max(1.0), "{e:?}");
    }
}

/// The test bench's members in closed loop, against eq. 1's reduction: K within 5 %, with
/// and without noise of sd 0.01 on y.
#[test]
fn test_bench_members_are_identified_near_their_reduction() {
    for plant in [
        Plant::test_bench(Family::P1, 8.0).unwrap(),
        Plant::test_bench(Family::P2, 0.3).unwrap(),
        Plant::test_bench(Family::P3, 0.05).unwrap(),
        Plant::test_bench(Family::P4, 0.7).unwrap(),
    ] {
        let process = plant.process();
        let red = reduce(&process, &ReductionOptions::default()).model;
        for noise in [0.0, 0.01] {
            let est = closed_loop(&process, &red, noise, 200.0, steps);
            let e = est.model();
            assert!(est.identified(), "{plant} noise {noise}: never valid");
            assert!(
                (e.k / red.k - 1.0).abs() < 0.05,
                "{plant} noise {noise}: {e:?} against {red:?}"
            );
            let (tar, want) = (e.residence_time(), red.residence_time());
            assert!(
                (tar / want - 1.0).abs() < 0.35,
                "{plant} noise {noise}: {e:?} against {red:?}"
            );
        }
    }
}

/// No information, no drift: 10 000 s at a constant set-point after one identified step,
/// with and without noise: the published model moves by less than 5 % and the covariance
/// stays bounded (the gain's standard error at most what it was after the step, times 2).
#[test]
fn a_constant_set_point_for_10000_s_moves_nothing() {
    let m = SoptdModel {
        k: 1.5,
        l: 0.8,
        tau1: 2.0,
        tau2: 0.5,
    };
    for noise in [0.0, 0.01] {
        let mut lp = Loop::new(&soptd_process(m), &m, noise, 3);
        let mut est = Estimator::new(Settings::DEFAULT).unwrap();
        let h = 0.05;
        let mut after_step = None;
        let mut worst_move: f64 = 0.0;
        let mut worst_cov: f64 = 0.0;
        for k in 0..((10_100.0 / h) as usize) {
            let t = k as f64 * h;
            lp.step(t, h, if t < 50.0 { 1.0 } else { 2.0 }, &mut est);
            if t >= 100.0 {
                let (m0, c0) = *after_step.get_or_insert((est.model(), est.covariance_scale()));
                let now = est.model();
                for (a, b) in [
                    (now.k, m0.k),
                    (now.residence_time(), m0.residence_time()),
                    (now.l + 1.0, m0.l + 1.0),
                ] {
                    worst_move = worst_move.max((a / b - 1.0).abs());
                }
                if k % 200 == 0 {
                    worst_cov = worst_cov.max(est.covariance_scale() / c0);
                }
            }
        }
        assert!(est.identified());
        assert!(worst_move < 0.05, "noise {noise}: the model moved by {worst_move}");
        assert!(worst_cov <= 2.0, "noise {noise}: the covariance grew {worst_cov}-fold");
    }
}

#[test]
fn non_finite_measurements_are_refused_and_change_nothing() {
    let m = SoptdModel {
        k: 1.0,
        l: 0.5,
        tau1: 1.0,
        tau2: 0.3,
    };
    let mut lp = Loop::new(&soptd_process(m), &m, 0.0, 1);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    for k in 0..600 {
        let t = k as f64 * 0.05;
        lp.step(t, 0.05, 1.0, &mut est);
    }
    let before = serde_json::to_string(&est).unwrap();
    for (u, y) in [(f64::NAN, 1.0), (1.0, f64::INFINITY), (f64::NEG_INFINITY, f64::NAN)] {
        let err = est.sample(30.0, u, y).unwrap_err();
        assert!(err.to_string().contains("must be finite"), "{err}");
    }
    assert!(est.sample(10.0, 1.0, 1.0).is_err(), "time backwards is refused");
    assert_eq!(serde_json::to_string(&est).unwrap(), before);
}

/// Uneven communication steps (0.013 s to 0.31 s) give the estimate of even 0.05 s steps:
/// the grid and the exact propagation make the identification step-independent.
#[test]
fn uneven_steps_identify_the_same_model() {
    let m = SoptdModel {
        k: 2.0,
        l: 1.3,
        tau1: 3.0,
        tau2: 0.7,
    };
    let run = |uneven: bool| {
        let mut sim = ProcessSimulator::new(&soptd_process(m));
        sim.set_rest(0.0);
        let mut est = Estimator::new(Settings::DEFAULT).unwrap();
        let mut t = 0.0;
        let mut k = 0usize;
        while t < 100.0 {
            let h = if uneven {
                [0.013, 0.31, 0.05, 0.127][k % 4]
            } else {
                0.05
            };
            let u = if t < 20.0 {
                0.0
            } else if t < 60.0 {
                1.0
            } else {
                0.4
            };
            est.sample(t, u, sim.output()).unwrap();
            sim.advance(t, u, h);
            t += h;
            k += 1;
        }
        est.estimate().unwrap().model
    };
    let (even, uneven) = (run(false), run(true));
    for (a, b) in [
        (even.k, uneven.k),
        (even.l, uneven.l),
        (even.residence_time(), uneven.residence_time()),
    ] {
        assert!((a - b).abs() < 0.02 * a.abs().max(1.0), "{even:?} against {uneven:?}");
    }
}

#[test]
fn unphysical_fits_are_not_models() {
    assert!(soptd_of(1.0, -1.0, 1.0, 0.5).is_none());
    assert!(soptd_of(-1.0, 1.0, 1.0, 0.5).is_none());
    assert_eq!(soptd_of(-1e-5, 1.0, 1.0, 0.5).unwrap().tau2, 0.0);
    // Complex poles: the critically damped pair of the same sum.
    let m = soptd_of(1.0, 1.0, 1.0, 0.5).unwrap();
    assert_eq!((m.tau1, m.tau2), (0.5, 0.5));
}

#[test]
fn bad_settings_are_refused_with_what_to_change() {
    for (s, what) in [
        (
            Settings {
                sample_period: 0.0,
                ..Settings::DEFAULT
            },
            "samplePeriod",
        ),
        (
            Settings {
                bandwidth: 50.0,
                ..Settings::DEFAULT
            },
            "bandwidth * samplePeriod",
        ),
        (
            Settings {
                max_delay: 1e6,
                ..Settings::DEFAULT
            },
            "maxDelay / samplePeriod",
        ),
        (
            Settings {
                delays: 1,
                ..Settings::DEFAULT
            },
            "delays",
        ),
        (
            Settings {
                rest_input: Some(f64::NAN),
                ..Settings::DEFAULT
            },
            "uRest",
        ),
    ] {
        let err = Estimator::new(s).unwrap_err().to_string();
        assert!(err.contains(what), "{err}");
    }
}

/// The PI loop of `Loop` whose process switches at `switch` to `after` (at rest under the
/// u then, y continuous for equal gains), with set-point `r(t)`; the estimator gets the
/// set-point when `with_setpoint`. Calls `each(t, estimator)` after every sample.
fn switching_loop(
    (before, after): (SoptdModel, SoptdModel),
    switch: f64,
    seconds: f64,
    r: impl Fn(f64) -> f64,
    with_setpoint: bool,
    mut each: impl FnMut(f64, &Estimator),
) {
    let mut lp = Loop::new(&soptd_process(before), &before, 0.0, 5);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    let h = 0.05;
    let mut switched = false;
    for k in 0..(seconds / h) as usize {
        let t = k as f64 * h;
        if t >= switch && !switched {
            switched = true;
            lp.sim = ProcessSimulator::new(&soptd_process(after));
            lp.sim.set_rest(lp.u);
        }
        let (rt, y) = (r(t), lp.sim.output());
        let e = rt - y;
        lp.u = lp.kc * (e + lp.integral / lp.ti);
        lp.integral += e * h;
        if with_setpoint {
            est.sample_with_setpoint(t, lp.u, y, rt).unwrap();
        } else {
            est.sample(t, lp.u, y).unwrap();
        }
        lp.sim.advance(t, lp.u, h);
        each(t, &est);
    }
}

/// The fast process the switches below leave (L 0.5 s, lags 1.2 and 0.4 s).
const FAST: SoptdModel = SoptdModel {
    k: 1.0,
    l: 0.5,
    tau1: 1.2,
    tau2: 0.4,
};

/// The published model 9 s after the process `before_switch` (K = 1, identified from
/// open-loop steps in the first 100 s, checked by `identified` at 99 s) gives way at 100 s
/// to one whose response does not come: y stays at `held`. From 100 s on `after(t)` gives u
/// and the set-point (None: the estimator is given none, before 100 s either); `noise` is
/// the sd on y.
fn model_9_s_after(
    before_switch: SoptdModel,
    after: impl Fn(f64) -> (f64, Option<f64>),
    held: f64,
    noise: f64,
    seed: u64,
    identified: impl Fn(&SoptdModel) -> bool,
) -> SoptdModel {
    models_after(before_switch, after, held, noise, seed, identified, &[109.0])[0]
}

/// `model_9_s_after`, the published model read at each of `read_at` (times after 100 s, in
/// increasing order; the run ends 1 s after the last).
fn models_after(
    before_switch: SoptdModel,
    after: impl Fn(f64) -> (f64, Option<f64>),
    held: f64,
    noise: f64,
    seed: u64,
    identified: impl Fn(&SoptdModel) -> bool,
    read_at: &[f64],
) -> Vec<SoptdModel> {
    let mut sim = ProcessSimulator::new(&soptd_process(before_switch));
    sim.set_rest(1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    let h = 0.05;
    let mut read = Vec::new();
    let end = read_at.last().copied().unwrap_or(109.0) + 1.0;
    for k in 0..(end / h) as usize {
        let t = k as f64 * h;
        // Before 100 s the set-point (the input's level) is given when it is given after.
        let before = |u: f64| (u, after(100.0).1.map(|_| u));
        let (u, r) = match t {
            t if t < 20.0 => before(1.0),
            t if t < 50.0 => before(2.0),
            t if t < 100.0 - 1e-9 => before(1.0),
            t => after(t),
        };
        let y = if t < 100.0 { sim.output() } else { held } + normal(&mut rng) * noise;
        match r {
            Some(r) => est.sample_with_setpoint(t, u, y, r).unwrap(),
            None => est.sample(t, u, y).unwrap(),
        }
        if t < 100.0 {
            sim.advance(t, u, h);
        }
        if (t - 99.0).abs() < 0.025 {
            assert!(est.identified() && identified(&est.model()), "{:?}", est.model());
        }
        if read_at.iter().any(|&at| (t - at).abs() < 0.025) {
            read.push(est.model());
        }
    }
    assert_eq!(read.len(), read_at.len());
    read
}

/// A switch to a process with a 20 times longer delay at a set-point step, noise of sd
/// 0.001 on y: until its response comes (10 s later), the published delay grows with
/// twice the time elapsed. The input is what a PID makes of the step (seed 86 of the identified
/// scenario): a kick that decays in two samples, then the integral's ramp, which carries u
/// back through where it was when the gate opened; the experiment must start from u before
/// the step (from after the kick it judged the change too small to wait for, and the
/// delay stayed at the old 0.5 s for all 10 s).
#[test]
fn a_response_that_does_not_come_raises_the_delay_from_before_the_step() {
    // From 100 s on the process is one with a 10 s delay: y stays where it was. No set-point
    // is given (the experiment starts at the gate).
    let after = |t: f64| {
        let u = match t {
            t if t < 100.05 - 1e-9 => 1.1,
            t if t < 100.1 - 1e-9 => 1.03,
            t => 1.02 + 0.01 * (t - 100.1),
        };
        (u, None)
    };
    let m = model_9_s_after(FAST, after, 1.0, 0.001, 11, |m| (m.l - 0.5).abs() < 0.1);
    // Twice the time the response has been late (about 8.5 s of the 9: from the step, less
    // the lags' start), not the time itself: that is only what the delay is at least.
    assert!(
        m.l > 2.0 * 7.0 && m.l < 2.0 * 9.0,
        "9 s after the switch, no response yet, the published delay is {} (twice the 7-9 s \
         it has been late)",
        m.l
    );
    // Lags below a quarter of the raised delay are kept (1.2 and 0.4 identified).
    assert!((m.tau2 - 0.4).abs() < 0.05 && (m.tau1 - 1.2).abs() < 0.05, "{m:?}");
}

/// A cold start: the loop's first set-point (0.548) under the initial model, noise of sd
/// 0.01 on y, and a slow process (P1(21)) that does not answer for 10 s while the initial
/// model's PI winds u up. 8 s in, the published delay is raised. Before the noise level was
/// primed, the difference of two noise samples ended the watch at the first sample as a
/// response, and the initial 0.5 s delay stayed in force (the continuous scenario with noise,
/// seed 2).
#[test]
fn a_cold_start_under_noise_raises_the_delay_while_the_response_is_awaited() {
    for (noise, seed) in [(0.01, 2), (0.01, 3), (0.0, 0)] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut est = Estimator::new(Settings::DEFAULT).unwrap();
        let h = 0.05;
        for k in 0..=160 {
            let t = k as f64 * h;
            let u = 0.675 + 0.27 * t;
            est.sample_with_setpoint(t, u, noise * normal(&mut rng), 0.548).unwrap();
        }
        let m = est.model();
        assert!(
            m.l > 5.0,
            "noise {noise}, seed {seed}: 8 s in, no response yet, the published delay is {}",
            m.l
        );
    }
}

/// A raised delay is a bound from one experiment's late response, not an identified model:
/// the next set-point change starts from the model before the raise, and its own watch raises
/// the delay again while the response is still late. Kept until a valid fit, the cautious
/// controller a raised model schedules moved u too little for the gate to open on the fast
/// processes that followed, and no fit was valid again (the continuous scenario with noise,
/// seed 5: 27 and 29 s raised on P1(35) and P1(30), held through P4(0.18) to the run's end).
#[test]
fn a_raised_delay_holds_until_the_next_set_point_change() {
    // A set-point step at 100 s into a process whose response does not come (the input's
    // integral ramp), another at 115 s (a kick, then the ramp again).
    let after = |t: f64| {
        if t < 115.0 - 1e-9 {
            (1.02 + 0.01 * (t - 100.0), Some(1.1))
        } else {
            (1.3 + 0.01 * (t - 115.0), Some(1.2))
        }
    };
    let read = models_after(
        FAST,
        after,
        1.0,
        0.001,
        11,
        |m| (m.l - 0.5).abs() < 0.1,
        &[114.0, 115.0, 124.0],
    );
    assert!(read[0].l > 7.0, "14 s without a response: the delay is {}", read[0].l);
    assert!(
        (read[1].l - 0.5).abs() < 0.1 && (read[1].tau1 - 1.2).abs() < 0.05,
        "at the next set-point change the model before the raise is back: {:?}",
        read[1]
    );
    assert!(
        read[2].l > 7.0,
        "9 s after it, still no response: the delay is {}",
        read[2].l
    );
}

/// A set-point change too small for its response to be judged in the noise (below twice
/// the 8 sd that can be seen) keeps a raised delay: its own watch could never raise it
/// again, and the model before the raise ran unguarded on the new process (the continuous
/// scenario with noise, seeds 69 and 94: steps of -0.0025 and 0.014 put the initial 0.5 s
/// delay back on P1(15) and P1(33)). The next change large enough to judge puts the model
/// before the raise back.
#[test]
fn a_set_point_change_too_small_to_judge_keeps_a_raised_delay() {
    // Noise of sd 0.01 (8 sd: 0.08). A step at 100 s into a process whose response does not
    // come, a change of 0.003 at 115 s, one of 0.4 at 130 s.
    let after = |t: f64| match t {
        t if t < 115.0 - 1e-9 => (1.3 + 0.05 * (t - 100.0), Some(1.1)),
        t if t < 130.0 - 1e-9 => (2.05 + 0.01 * (t - 115.0), Some(1.103)),
        t => (2.5 + 0.01 * (t - 130.0), Some(1.503)),
    };
    let read = models_after(
        FAST,
        after,
        1.0,
        0.01,
        11,
        |m| (m.l - 0.5).abs() < 0.1,
        &[114.0, 115.5, 130.0],
    );
    assert!(read[0].l > 7.0, "14 s without a response: the delay is {}", read[0].l);
    assert!(
        read[1].l >= read[0].l,
        "a change of 0.003 under noise of sd 0.01 keeps the raised delay: {:?}",
        read[1]
    );
    assert!(
        (read[2].l - 0.5).abs() < 0.1 && (read[2].tau1 - 1.2).abs() < 0.05,
        "a change of 0.4 puts the model before the raise back: {:?}",
        read[2]
    );
}

/// A state read back from outside is refused when the model a set-point change would put
/// back is not a model (it would be published unchecked), and accepted when it is.
#[test]
fn a_state_whose_model_before_the_raise_is_no_model_is_refused() {
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    est.unraised = Some(FAST);
    assert!(est.check_state().is_ok());
    est.unraised = Some(SoptdModel { l: f64::NAN, ..FAST });
    let err = est.check_state().unwrap_err().to_string();
    assert!(err.contains("model before the raised delay"), "{err}");
}

/// A late response from a process with long lags (4 s and 3 s, identified first): the watch
/// caps the smaller lag at a quarter of the raised delay and folds the excess by the half
/// rule (half into the delay, half into the larger lag), so the schedule's derivative time
/// is no longer the old process's. Kept, the old lags with the raised delay scheduled SIMC's
/// derivative time tau2: after a switch from P3(16.8) to P1(24), Kd 7.0 and a loop that
/// oscillated to 3.6 times the step (the continuous scenario's seeds 8 and 47). Small lags
/// stay as they are (`a_response_that_does_not_come_...`, lags 1.2 and 0.4).
#[test]
fn a_late_response_caps_a_long_smaller_lag_at_a_quarter_of_the_delay() {
    let lagged = SoptdModel {
        k: 1.0,
        l: 0.5,
        tau1: 4.0,
        tau2: 3.0,
    };
    let after = |t: f64| (1.0 + 0.05 * (t - 100.0), Some(1.1));
    // (The model before the switch: L is identified to 0.15 s here, the lags to 2 %.)
    let m = model_9_s_after(lagged, after, 1.0, 0.001, 13, |m| {
        (m.l - 0.5).abs() < 0.2 && (m.tau2 - 3.0).abs() < 0.1 && (m.tau1 - 4.0).abs() < 0.1
    });
    assert!(
        m.l > 6.0,
        "9 s after the switch, no response yet, the published delay is {}",
        m.l
    );
    // The smaller lag capped: tau2 = a quarter of the bound, the delay being twice the
    // bound plus the half of the excess folded into it.
    let bound = (m.l - 0.5 * (3.0 - m.tau2)) / Estimator::LATE_DELAY_FACTOR;
    assert!(
        m.tau2 < 2.5 && (m.tau2 - 0.25 * bound).abs() < 0.1,
        "the smaller lag is not capped: {m:?}"
    );
    // The half rule keeps tau1 + tau2 / 2 (4 + 3 / 2).
    assert!(
        (m.tau1 + 0.5 * m.tau2 - 5.5).abs() < 0.15,
        "the excess is not folded by the half rule: {m:?}"
    );
}

/// A process with lags about its delay (P4-like: L = 1 s, tau 1.2 s), identified, then a
/// set-point step and its own response, which comes on time: the watch never changes the
/// published model (new fits of the same process move it by less than 0.1 s). Compared
/// with the old delay, the raised model's delay (the bound plus the fold's half) passed it
/// 0.5 s before the response could be late, and the model was capped at every set-point
/// change (the grid scenario's P4 medians 1.30 to 1.46).
#[test]
fn a_response_on_time_leaves_a_model_with_lags_about_its_delay_as_it_was() {
    let process = SoptdModel {
        k: 1.0,
        l: 1.0,
        tau1: 1.2,
        tau2: 1.2,
    };
    let mut sim = ProcessSimulator::new(&soptd_process(process));
    sim.set_rest(1.0);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    let h = 0.05;
    let mut identified = None;
    for k in 0..(110.0 / h) as usize {
        let t = k as f64 * h;
        let u = match t {
            t if t < 20.0 => 1.0,
            t if t < 50.0 => 2.0,
            t if t < 100.0 - 1e-9 => 1.0,
            _ => 1.5,
        };
        est.sample_with_setpoint(t, u, sim.output(), u).unwrap();
        sim.advance(t, u, h);
        if (t - 99.0).abs() < 0.025 {
            assert!(
                est.identified() && (est.model().l - 1.0).abs() < 0.2,
                "{:?}",
                est.model()
            );
            identified = Some(est.model());
        }
        if t > 100.0 {
            let (m, before) = (est.model(), identified.unwrap());
            // (A new fit of the same process may move it a little.)
            assert!(
                m.l <= before.l + 0.1 && (m.tau2 - before.tau2).abs() <= 0.1,
                "t = {t:.2}: the published model moved from {before:?} to {m:?}"
            );
        }
    }
}

/// As above, but the process switched with a set-point change starts at rest under the
/// input of that moment, so y jumps there (+0.25) and then waits out a 10 s delay, under
/// noise of sd 0.01. The response is judged from y at the set-point change: judged from
/// before it, the jump (25 noise sd) ended the watch at once and the old 0.5 s delay stayed.
#[test]
fn an_output_jump_at_the_set_point_change_is_no_response() {
    let after = |t: f64| (1.25 + 0.05 * (t - 100.0), Some(1.1));
    let m = model_9_s_after(FAST, after, 1.25, 0.01, 5, |m| m.l < 2.0);
    assert!(
        m.l > 7.0,
        "9 s after the switch, no response yet, the published delay is {}",
        m.l
    );
}

/// The continuous scenario's seed 93: after a set-point step of -0.012 into P1(35) (a delay
/// of 26 s) the change of u starts at 0.006, below what the noise level (still raised by the
/// first step's transient) lets the watch judge, and the integral ramps it to 0.15 while y
/// waits. The watch stays armed until the change is large enough and then raises the delay;
/// dropped at its first sample, it left the old delay in force.
#[test]
fn a_change_too_small_to_judge_at_first_is_judged_when_it_has_grown() {
    let m = model_after_seed_93s_step(1.223, 0.0, 22.65);
    assert!(
        m.l > 10.0,
        "23 s after the step, no response yet, the published delay is {}",
        m.l
    );
}

/// The same step under noise of sd 0.01 on y, which the loop's proportional gain (0.655)
/// passes to u: the step's kick (0.008) does not open the gate, which then opens and shuts
/// with the noise (each opening after a rest would start a new watch), so the watch runs
/// from the set-point change itself; and the integral's ramp passes twice what the noise lets
/// be seen of a sample (0.155) about 30 s after the step, and its average over 1 s twice what
/// can be seen of y's average (0.025, see `MeanWatch`) about 12 s after it. So 45 s after the
/// step, y still waiting, the delay is raised, judged from when the change could be seen
/// (a bound of 33 s; on samples alone, 14 s), not from the step (40 s, max_delay: in the
/// scenario's seed 93 the schedule stayed there for 300 s). The watch armed only where the
/// gate opens: 6.5 s; kept only while no rest restarts it: 0.5 s.
#[test]
fn a_small_change_under_noise_is_judged_from_when_it_could_be_seen() {
    // The step's kick, Kp times the step.
    let m = model_after_seed_93s_step(1.238 - SEED_93_KP * 0.012, 0.01, 45.0);
    let bound = m.l / Estimator::LATE_DELAY_FACTOR;
    assert!(
        bound > 8.0 && bound < 36.0,
        "45 s after the step, no response yet, the published delay is {} (twice a bound \
         judged from when the change could be seen: about 33 s)",
        m.l
    );
}

/// The same step with the integral's ramp at 0.0025 per s: 45 s after the step the change
/// of u is 0.12, below the 0.16 that a sample of y under noise of sd 0.01 needs to judge
/// it (twice 8 sd), as in the identified continuous scenario's seed 34 (a step of -0.011
/// into P1(24) under P2's model: 0.15 at most, and P2's gains swung the loop). Its average
/// over 1 s passes twice what the noise lets be seen of y's average about 16 s after the
/// step, and 45 s after it the delay is raised to 56 s (a bound of 28 s); judged on samples
/// alone, the initial model's 0.5 s stayed.
#[test]
fn a_change_too_small_for_a_sample_under_noise_is_judged_on_averages() {
    let m = model_after_a_small_step(1.238 - SEED_93_KP * 0.012, 0.0025, 0.01, 45.0);
    let bound = m.l / Estimator::LATE_DELAY_FACTOR;
    assert!(
        bound > 20.0 && bound < 40.0,
        "45 s after the step, no response yet, the published delay is {} (twice a bound \
         judged from when the change could be seen on averages: about 30 s)",
        m.l
    );
}

/// The loop's proportional gain in seed 93 (it passes y's noise to u).
const SEED_93_KP: f64 = 0.655;

/// Seed 93's step: a fast process (L 0.1 s) at u = r = 1.238 until 67.35 s, then a
/// set-point step to 1.226, u from `u_after` ramped down by the integral (0.0057 per s) and
/// y held at 1.238 (a process with a long delay); noise of sd `noise` on y, passed to u by
/// the proportional gain. The published model `after` s after the step.
fn model_after_seed_93s_step(u_after: f64, noise: f64, after: f64) -> SoptdModel {
    model_after_a_small_step(u_after, SEED_93_RAMP, noise, after)
}

/// u's ramp after seed 93's step (the integral's), per s.
const SEED_93_RAMP: f64 = 0.0057;

/// Seed 93's step with u ramped by `ramp` per s after it.
fn model_after_a_small_step(u_after: f64, ramp: f64, noise: f64, after: f64) -> SoptdModel {
    let fast = SoptdModel {
        k: 1.0,
        l: 0.1,
        tau1: 0.9,
        tau2: 0.2,
    };
    let mut sim = ProcessSimulator::new(&soptd_process(fast));
    sim.set_rest(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(93);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    let (h, step) = (0.05, 67.35);
    let mut at = None;
    for k in 0..((step + after + 1.0) / h) as usize {
        let t = k as f64 * h;
        let n = noise * normal(&mut rng);
        let (u, r) = match t {
            t if t < step - 1e-9 => (1.238 - SEED_93_KP * n, 1.238),
            t => (u_after - ramp * (t - step) - SEED_93_KP * n, 1.226),
        };
        let y = if t < step - 1e-9 { sim.output() } else { 1.238 } + n;
        est.sample_with_setpoint(t, u, y, r).unwrap();
        sim.advance(t, u, h);
        if (t - (step + after)).abs() < 0.025 {
            at = Some(est.model());
        }
    }
    at.unwrap()
}

/// The continuous scenario with noise, seed 60: a PID with a derivative (Kd 0.23) on y
/// noise of sd 0.01 makes u's second differences large, though little of that noise reaches
/// the filtered derivative; a set-point step of -0.14 into a process with a 13 s delay then
/// stayed below the gate's threshold, no experiment started and the old delay stayed. Judged
/// by u's own level at rest, the step opens the gate and the watch raises the delay.
#[test]
fn a_small_step_under_a_derivative_on_noise_opens_the_gate() {
    let fast = SoptdModel {
        k: 1.0,
        l: 0.7,
        tau1: 1.15,
        tau2: 0.3,
    };
    let mut sim = ProcessSimulator::new(&soptd_process(fast));
    sim.set_rest(0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(60);
    let mut est = Estimator::new(Settings::DEFAULT).unwrap();
    let (kp, ki, kd, h) = (0.698, 0.465, 0.233, 0.05);
    let (mut integral, mut e_before) = (0.0, 0.0);
    let mut held = None;
    let mut at_12 = None;
    for k in 0..(90.0 / h) as usize {
        let t = k as f64 * h;
        let r = if t < 72.0 - 1e-9 { 1.24 } else { 1.104 };
        // From the step on, the process is one with a 13 s delay: y stays where it was.
        let clean = if t < 72.0 - 1e-9 {
            sim.output()
        } else {
            *held.get_or_insert(sim.output())
        };
        let y = clean + normal(&mut rng) * 0.01;
        let e = r - y;
        integral += e * h;
        let u = kp * e + ki * integral + kd * (e - e_before) / h;
        e_before = e;
        est.sample_with_setpoint(t, u, y, r).unwrap();
        sim.advance(t, u, h);
        if (t - 84.0).abs() < 0.025 {
            at_12 = Some(est.model());
        }
    }
    let m = at_12.unwrap();
    assert!(
        m.l > 6.0,
        "12 s after the step, no response yet, the published delay is {}",
        m.l
    );
}

/// A loop that never rests (set-point steps every 4 s) switches process with a step: given
/// the set-point, the estimator starts a new experiment there (the model is not re-judged
/// on the old process's data) and identifies the new one; without it, the old data stay.
#[test]
fn a_set_point_change_starts_a_new_experiment_in_a_loop_that_never_rests() {
    let a = SoptdModel {
        k: 1.0,
        l: 0.3,
        tau1: 1.0,
        tau2: 0.3,
    };
    let b = SoptdModel {
        k: 1.0,
        l: 1.2,
        tau1: 2.5,
        tau2: 0.6,
    };
    let r = |t: f64| {
        if t < 20.0 {
            0.0
        } else {
            1.0 + 0.3 * ((t / 4.0).floor() % 2.0)
        }
    };
    for with_setpoint in [true, false] {
        let mut valid_after = false;
        let mut last = None;
        switching_loop((a, b), 100.0, 160.0, r, with_setpoint, |t, est| {
            if t > 100.0 && t < 100.5 {
                valid_after |= est.valid();
            }
            last = Some(est.model());
        });
        let m = last.unwrap();
        if with_setpoint {
            assert!(
                !valid_after,
                "a model was judged valid in the first 0.5 s after the switch"
            );
            assert!(
                (m.k - 1.0).abs() < 0.05 && (m.residence_time() / b.residence_time() - 1.0).abs() < 0.1,
                "{m:?}"
            );
        } else {
            assert!(
                valid_after,
                "without the set-point the switch cannot be seen: the test shows nothing"
            );
        }
    }
}

/// A cold start: a PI loop closed at t = 0 on a process at rest under u = 0, its output
/// measured about an offset (y = 15 + the process's), one set-point step and nothing after.
/// Told the rest input, the estimator sees the first step through its filters and
/// identifies the process from it; not told, it takes the rest to have been under the first
/// u (the PI's kick), does not fit the filters' start-up, and the one step is lost.
#[test]
fn a_cold_start_from_a_known_rest_is_identified_from_its_first_step() {
    let m = SoptdModel {
        k: 2.0,
        l: 1.3,
        tau1: 3.0,
        tau2: 0.7,
    };
    let run = |rest_input: Option<f64>| {
        let mut lp = Loop::new(&soptd_process(m), &m, 0.0, 7);
        lp.offset = 15.0;
        let mut est = Estimator::new(Settings {
            rest_input,
            ..Settings::DEFAULT
        })
        .unwrap();
        let valid_at = run_loop(&mut lp, &mut est, 60.0, |_| 16.0);
        (valid_at, est.model(), est.identified())
    };
    let (valid_at, e, _) = run(Some(0.0));
    let valid_at = valid_at.expect("the first step identified");
    assert!(valid_at < 10.0, "valid at {valid_at} s");
    assert!((e.k / m.k - 1.0).abs() < 0.02, "{e:?}");
    assert!((e.residence_time() / m.residence_time() - 1.0).abs() < 0.05, "{e:?}");
    // (The response watch may still raise the initial model's delay.)
    let (valid_at, e, identified) = run(None);
    assert!(valid_at.is_none() && !identified, "{valid_at:?} {e:?}");
}

/// Judged in the user's units: a gain of 0.03 or 30 (u in another unit) and the set-point
/// scaled by sqrt(K), so u and y move by different factors. The fit, the gate and judging
/// at rest are relative, so the same model is published at the same time, K scaled.
#[test]
fn a_gain_far_from_1_is_identified_as_a_gain_of_1() {
    let run = |k: f64| {
        let m = SoptdModel {
            k,
            l: 1.3,
            tau1: 3.0,
            tau2: 0.7,
        };
        let mut lp = Loop::new(&soptd_process(m), &m, 0.0, 7);
        let mut est = Estimator::new(Settings {
            initial: SoptdModel {
                k,
                ..SoptdModel::DEFAULT_START
            },
            rest_input: Some(0.0),
            ..Settings::DEFAULT
        })
        .unwrap();
        let valid_at = run_loop(&mut lp, &mut est, 200.0, |t| steps(t) * k.sqrt());
        (valid_at.expect("identified"), est.model())
    };
    let (at_1, one) = run(1.0);
    assert!((one.k - 1.0).abs() < 2e-3 && (one.l - 1.3).abs() < 0.05, "{one:?}");
    for k in [0.03, 30.0] {
        let (at, e) = run(k);
        assert_eq!(at, at_1, "K {k}: valid at {at} s, at {at_1} s for K = 1");
        assert!((e.k / k / one.k - 1.0).abs() < 1e-6, "K {k}: {e:?} against {one:?}");
        for (a, b) in [(e.l, one.l), (e.tau1, one.tau1), (e.tau2, one.tau2)] {
            assert!((a / b - 1.0).abs() < 1e-6, "K {k}: {e:?} against {one:?}");
        }
    }
}

/// A cold start on a process with a long delay (L = 16.7 s, lags of 4.1 s: P1(24)'s
/// reduction), its SIMC PI scheduled on the published model at every step (bumpless), from
/// the initial model (L = 0.5 s; u reaches 2.2 in the 1 s before the watch can judge). While
/// y waits, the watch raises the delay and the integral goes on winding u up: with the delay
/// published at the time waited itself (`LATE_DELAY_FACTOR` 1) u rose to 3.72 and y to 3.61
/// for a set-point of 1; at twice it, 2.99 and 2.94.
#[test]
fn a_cold_start_on_a_long_delay_winds_up_less_with_twice_the_time_waited() {
    let process = soptd_process(SoptdModel {
        k: 1.0,
        l: 16.7,
        tau1: 4.1,
        tau2: 4.1,
    });
    let initial = SoptdModel::DEFAULT_START;
    let mut lp = Loop::new(&process, &initial, 0.0, 1);
    let mut est = Estimator::new(Settings {
        rest_input: Some(0.0),
        ..Settings::DEFAULT
    })
    .unwrap();
    let (h, r) = (0.05, 1.0);
    let (mut model, mut peak_y, mut peak_u) = (initial, 0.0f64, 0.0f64);
    for k in 0..(120.0 / h) as usize {
        lp.step(k as f64 * h, h, r, &mut est);
        peak_u = peak_u.max(lp.u);
        peak_y = peak_y.max(lp.sim.output());
        if est.model() != model {
            model = est.model();
            lp.retune(&model, r - lp.sim.output());
        }
    }
    assert!(
        peak_y < 3.3,
        "y overshot to {peak_y:.3} (u to {peak_u:.3}) for a set-point of 1"
    );
}
