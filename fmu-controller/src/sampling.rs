//! The controller's sampled-data semantics, whatever communication steps an importer makes:
//! the controller samples its error at `t0 + j Ts` (Ts its own sample step, t0 the start
//! time) and holds u between samples. At a communication point that is a sample instant u
//! is the fresh sample's output, with the error's direct feedthrough; between sample
//! instants it is the u held since the last sample. A communication step `[t, t + h]` takes
//! every sample instant in `[t, t + h)`, each with the error held over the step (the inputs
//! an importer set at t).
//!
//! Time is compared with a tolerance of `SAMPLE_TOLERANCE Ts`: an importer's accumulated
//! time (t += h lands 7e-14 s short of 30 s) or fmpy's 1e-17 wobble must not make a sample
//! of its own. Sample instants are `t0 + j Ts` for a counted j, never a sum of steps.

use crate::fopid::Fopid;
use serde::{Deserialize, Serialize};

/// Communication points within this fraction of the sample step of a sample instant are
/// that instant.
pub const SAMPLE_TOLERANCE: f64 = 1e-6;

/// At most this many samples in one communication step (about 0.6 s of work): a step of
/// 1e4 s at a sample step of 1e-9 s is refused with a message instead of hanging the importer.
pub const MAX_SAMPLES_PER_STEP: f64 = 1e7;

/// Where the controller is in time: the communication time, the start, the next sample
/// not yet taken and the output held since the last one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleClock {
    pub start: f64,
    pub time: f64,
    pub next_sample: u64,
    pub held_u: f64,
}

/// A communication step that spans more than `MAX_SAMPLES_PER_STEP` samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooManySamples {
    pub h: f64,
    pub samples: f64,
    pub sample_step: f64,
}

impl std::fmt::Display for TooManySamples {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "a step of {} s spans {:e} samples of sampleStep = {} s, more than {MAX_SAMPLES_PER_STEP:e}: use shorter communication steps or a longer sampleStep",
            self.h, self.samples, self.sample_step
        )
    }
}

impl std::error::Error for TooManySamples {}

impl SampleClock {
    pub fn new(start: f64) -> Self {
        SampleClock {
            start,
            time: start,
            next_sample: 0,
            held_u: 0.0,
        }
    }

    /// The instant of sample j.
    pub fn sample_time(&self, j: u64, ts: f64) -> f64 {
        self.start + j as f64 * ts
    }

    /// The communication time is the next sample instant.
    pub fn at_sample(&self, ts: f64) -> bool {
        (self.time - self.sample_time(self.next_sample, ts)).abs() <= SAMPLE_TOLERANCE * ts
    }

    /// The samples to take in a step to `end`: those before `end` less the tolerance.
    pub fn samples_before(&self, end: f64, ts: f64) -> f64 {
        let last = ((end - self.start) / ts - SAMPLE_TOLERANCE).ceil();
        (last - self.next_sample as f64).max(0.0)
    }

    /// u at the communication time for the error `e`: the fresh sample's output at a sample
    /// instant, the held u between them.
    pub fn output(&self, c: &Fopid, e: f64, ts: f64) -> f64 {
        if self.at_sample(ts) {
            c.output(e)
        } else {
            self.held_u
        }
    }

    /// The samples a communication step `[t, t + h]` would take, or the refusal when they
    /// are more than `MAX_SAMPLES_PER_STEP`. Changes nothing.
    pub fn samples_in(&self, t: f64, h: f64, ts: f64) -> Result<u64, TooManySamples> {
        let at_t = SampleClock { time: t, ..*self };
        let samples = at_t.samples_before(t + h, ts);
        if samples > MAX_SAMPLES_PER_STEP {
            return Err(TooManySamples {
                h,
                samples,
                sample_step: ts,
            });
        }
        Ok(samples as u64)
    }

    /// Steps `c` over the communication step `[t, t + h]` with the error `e` held: each
    /// sample in it advances the controller, the output of the last one is held when the
    /// step ends between samples, and the clock moves to `t + h`. On a refusal
    /// (`samples_in`) nothing changes but the clock's time, which is set to t.
    pub fn step(&mut self, c: &mut Fopid, e: f64, t: f64, h: f64, ts: f64) -> Result<u64, TooManySamples> {
        self.time = t;
        let n = self.samples_in(t, h, ts)?;
        // The held u of the last sample is read only when the step ends between samples (at
        // a sample instant u is computed afresh), so it is computed only then.
        let ends_between = {
            let after = SampleClock {
                time: t + h,
                next_sample: self.next_sample + n,
                ..*self
            };
            !after.at_sample(ts)
        };
        let mut held = self.held_u;
        for i in 0..n {
            if ends_between && i + 1 == n {
                held = c.output(e);
            }
            c.advance(e);
        }
        self.held_u = held;
        self.next_sample += n;
        self.time = t + h;
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fo::Approximation;
    use crate::fopid::FopidParams;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const TS: f64 = 0.05;

    /// A PI with Kp = 2, Ki = 1: at sample k its output is `2 e_k + Ts sum_{j<k} e_j`, so u
    /// tells how many samples were taken and which error the last one saw.
    fn pi() -> Fopid {
        Fopid::new(FopidParams::pid(2.0, 1.0, 0.0), Approximation::default(), TS).unwrap()
    }

    /// The samples strictly before `t` (less the tolerance), from `start`.
    fn expected_taken(start: f64, t: f64) -> u64 {
        (((t - start) / TS - SAMPLE_TOLERANCE).ceil()).max(0.0) as u64
    }

    #[test]
    fn samples_are_taken_at_t0_plus_j_ts_for_any_steps() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let start = 0.3;
        let (mut clock, mut c) = (SampleClock::new(start), pi());
        let mut t = start;
        while t < start + 20.0 {
            let h = if rng.random_bool(0.2) {
                10f64.powf(rng.random_range(-12.0..-7.0))
            } else {
                rng.random_range(0.001..0.2)
            };
            clock.step(&mut c, 1.0, t, h, TS).unwrap();
            t += h;
            assert_eq!(clock.next_sample, expected_taken(start, t), "t = {t}");
            // With e = 1 throughout, the integral is Ts times the samples taken.
            let j = clock.next_sample;
            let at = (t - clock.sample_time(j, TS)).abs() <= SAMPLE_TOLERANCE * TS;
            assert_eq!(clock.at_sample(TS), at);
            let u = clock.output(&c, 1.0, TS);
            let want = if at {
                2.0 + TS * j as f64
            } else {
                2.0 + TS * (j - 1) as f64
            };
            assert!((u - want).abs() < 1e-9, "t = {t}: u = {u}, want {want}");
        }
    }

    #[test]
    fn u_is_held_between_samples_and_fed_through_at_them() {
        let (mut clock, mut c) = (SampleClock::new(0.0), pi());
        // To 0.12: samples at 0 and 0.05 and 0.1 taken with e = 1; 0.12 lies between samples.
        clock.step(&mut c, 1.0, 0.0, 0.12, TS).unwrap();
        assert_eq!(clock.next_sample, 3);
        let held = clock.output(&c, 1.0, TS);
        assert!((held - (2.0 + 2.0 * TS)).abs() < 1e-12, "{held}");
        // Between samples a new error does not reach u: it is held.
        assert_eq!(clock.output(&c, 5.0, TS), held);
        // To 0.15, a sample instant: u is the fresh sample's, with the error fed through.
        clock.step(&mut c, 1.0, 0.12, 0.03, TS).unwrap();
        assert!(clock.at_sample(TS));
        let fresh = clock.output(&c, 5.0, TS);
        assert!((fresh - (2.0 * 5.0 + 3.0 * TS)).abs() < 1e-12, "{fresh}");
    }

    #[test]
    fn an_accumulated_time_a_hair_short_of_a_sample_is_the_sample() {
        let (mut clock, mut c) = (SampleClock::new(0.0), pi());
        let mut t = 0.0;
        for _ in 0..150 {
            clock.step(&mut c, 1.0, t, 0.2, TS).unwrap();
            t += 0.2;
        }
        assert!((t - 30.0).abs() < 1e-12 && t != 30.0, "{t}: accumulated, not exact");
        assert!(clock.at_sample(TS));
        assert_eq!(clock.next_sample, 600, "no sample of its own for the rounding");
        // A last step of what is left (OMSimulator) takes no sample.
        assert_eq!(clock.step(&mut c, 1.0, t, 30.0 - t, TS).unwrap(), 0);
    }

    #[test]
    fn steps_of_one_sample_are_the_tuning_loop() {
        // h = Ts: the clock's u sequence is `Fopid::step`'s, the semantics eq. 8 was tuned on.
        let p = FopidParams {
            kp: 0.8,
            ki: 0.4,
            kd: 0.3,
            lambda: 0.9,
            mu: 0.6,
        };
        let mut direct = Fopid::new(p, Approximation::default(), TS).unwrap();
        let mut sampled = Fopid::new(p, Approximation::default(), TS).unwrap();
        let mut clock = SampleClock::new(0.0);
        for k in 0..400 {
            let e = (0.03 * k as f64).sin();
            let u = clock.output(&sampled, e, TS);
            assert_eq!(u, direct.step(e), "sample {k}");
            clock.step(&mut sampled, e, k as f64 * TS, TS, TS).unwrap();
        }
    }

    #[test]
    fn a_step_of_too_many_samples_is_refused_and_changes_nothing() {
        let (mut clock, mut c) = (SampleClock::new(0.0), pi());
        clock.step(&mut c, 1.0, 0.0, 0.12, TS).unwrap();
        let (before, u) = (clock, clock.output(&c, 1.0, TS));
        let too_long = TS * (MAX_SAMPLES_PER_STEP + 10.0);
        let err = clock.step(&mut c, 1.0, 0.12, too_long, TS).unwrap_err();
        assert!(err.to_string().contains("use shorter communication steps"), "{err}");
        assert_eq!(clock, before);
        assert_eq!(clock.output(&c, 1.0, TS), u);
        // Exactly the cap is allowed (computed, not taken: samples_in changes nothing).
        let cap = clock.samples_in(0.12, TS * (MAX_SAMPLES_PER_STEP - 1.0), TS).unwrap();
        assert!(cap as f64 <= MAX_SAMPLES_PER_STEP);
    }
}
