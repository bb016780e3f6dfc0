//! The performance monitor: the second half of the paper's supervisor ("to monitor the
//! closed loop performance of the process and at the onset of instability corrective actions
//! may be taken"). It watches the loop it is in through the control error alone, so it
//! needs no model and sees what the model check cannot: a loop that the model it was handed
//! calls stable and that the real process makes unstable.
//!
//! The error is cut into half-waves at its zero crossings; each half-wave's peak |e| is kept
//! (at least `floor`, so noise around a settled loop makes no peaks). A healthy transient's
//! half-waves shrink: after a set-point step the first is the step itself, the overshoot
//! smaller, the next smaller still. The monitor fires
//! - on **growth**: a run of growing half-wave peaks (each more than 2 % above the one before,
//!   at least two rises) whose current peak has reached `growth` (1.5) times the run's first
//!   one: an unstable loop, caught while |e| is some 2.3 times the step, not 1e3. One rise is
//!   not enough: the paper's plant switches (bumpless off, the new process at rest under the
//!   old u) give healthy loops an overshoot of 2.8 times the set-point step, which then
//!   decays;
//! - on **sustained oscillation**: `sustained` (10) half-waves above the floor since the last
//!   set-point change, a loop that is at best barely stable, or in a limit cycle at the
//!   actuator's limits;
//! - on **runaway**: |e| beyond `runaway` (30) times the loop's scale (the larger of the last
//!   set-point step and |r|), and again at 4 times the |e| of the last alarm: a loop
//!   diverging without oscillating makes no half-waves to compare (aggressive gains on a
//!   process with an inverse response: |e| from 0.5 to 500 in 1.5 s, the monitor silent).
//!   Healthy loops of the paper's continuous scenario reach 16 times (its plant switches
//!   with bumpless off; 40 seeds), and at 10 times the monitor fired in 16 of 729 healthy
//!   segments.
//!
//! Once it has fired, the monitor is in an **episode** (until `end_episode`): the loop was
//! found unstable, so any half-wave that grows beyond the one before fires again (the
//! corrective action was not enough). It fires at most once per half-wave. A set-point change
//! starts a new chain (its step is a new transient, not a growth). The floor is 25 % of the
//! larger of the last set-point step and |r|: what counts as a real excursion in the loop's own
//! scale (at 10 % a plant switch's small output jump followed by an inverse response, P4's,
//! looked like a growth in the paper's scenario). Memory is a fixed array of the last `PEAKS` half-wave peaks.

use serde::{Deserialize, Serialize};

/// Half-wave peaks kept (the growth test looks at a run of at most this many).
pub const PEAKS: usize = 16;

/// After an alarm, the factor on |e| at which runaway fires again.
const RUNAWAY_REPEAT: f64 = 4.0;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorSettings {
    /// The current peak over the growing run's first that fires (factor).
    pub growth: f64,
    /// A rise between half-wave peaks counts when above this factor (noise margin).
    pub rise: f64,
    /// Half-waves above the floor since the last set-point change that fire.
    pub sustained: usize,
    /// The floor, as a fraction of max(|last set-point step|, |r|).
    pub floor_fraction: f64,
    /// |e| over max(|last set-point step|, |r|) that fires whatever the half-waves.
    pub runaway: f64,
}

impl Default for MonitorSettings {
    fn default() -> Self {
        MonitorSettings {
            growth: 1.5,
            rise: 1.02,
            sustained: 10,
            floor_fraction: 0.25,
            runaway: 30.0,
        }
    }
}

/// Why the monitor fired.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Alarm {
    Growth,
    Sustained,
    Runaway,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Monitor {
    pub settings: MonitorSettings,
    r: f64,
    step: f64,
    /// The sign of the current half-wave (0: none yet).
    sign: i8,
    /// The current half-wave's peak |e| so far.
    peak: f64,
    /// Completed half-wave peaks of this chain, oldest first (`count` of them, at most PEAKS).
    peaks: [f64; PEAKS],
    count: usize,
    /// Completed half-waves above the floor in this chain.
    above: usize,
    started: bool,
    /// It fired in the current half-wave (at most once per half-wave).
    fired: bool,
    /// It has fired since the last `end_episode`.
    episode: bool,
    /// The |e| at which runaway fires next (0 before an alarm of this chain: `runaway`
    /// times the scale).
    runaway_at: f64,
    /// Zero crossings seen so far (the half-waves' boundaries, for a caller that averages
    /// over them).
    pub crossings: u64,
}

impl Monitor {
    pub fn new(settings: MonitorSettings) -> Monitor {
        Monitor {
            settings,
            r: 0.0,
            step: 0.0,
            sign: 0,
            peak: 0.0,
            peaks: [0.0; PEAKS],
            count: 0,
            above: 0,
            started: false,
            fired: false,
            episode: false,
            runaway_at: 0.0,
            crossings: 0,
        }
    }

    fn restart(&mut self) {
        self.sign = 0;
        self.peak = 0.0;
        self.count = 0;
        self.above = 0;
        self.fired = false;
        self.runaway_at = 0.0;
    }

    /// The corrective action is over (a new model): the next alarm needs the full evidence.
    pub fn end_episode(&mut self) {
        self.episode = false;
        self.restart();
    }

    pub fn in_episode(&self) -> bool {
        self.episode
    }

    /// The loop's scale: the larger of the last set-point step and |r|.
    fn scale(&self) -> f64 {
        self.step.max(self.r.abs())
    }

    fn floor(&self) -> f64 {
        self.settings.floor_fraction * self.scale()
    }

    /// One sample of the loop: the acting error and the set-point. Returns the alarm, if the
    /// sample completes one (the chain then starts again).
    pub fn observe(&mut self, e: f64, r: f64) -> Option<Alarm> {
        if !(e.is_finite() && r.is_finite()) {
            return None;
        }
        if !self.started || r != self.r {
            self.step = if self.started { (r - self.r).abs() } else { r.abs() };
            self.r = r;
            self.started = true;
            self.restart();
        }
        let floor = self.floor();
        // A zero crossing with hysteresis: the sign changes only where |e| leaves the floor's
        // band, so noise about a settled loop or a slow crossing makes no half-waves.
        let s: i8 = if e > floor {
            1
        } else if e < -floor {
            -1
        } else {
            self.sign
        };
        if s != self.sign && self.sign != 0 {
            // A zero crossing: the half-wave before it is complete.
            let p = self.peak.max(floor);
            if self.peak > floor {
                self.above += 1;
            }
            if self.count == PEAKS {
                self.peaks.copy_within(1.., 0);
                self.count -= 1;
            }
            self.peaks[self.count] = p;
            self.count += 1;
            self.peak = 0.0;
            self.fired = false;
            self.crossings += 1;
        }
        self.sign = s;
        self.peak = self.peak.max(e.abs());
        let scale = self.scale();
        // Before any alarm of this chain at `runaway` times the scale; after one at
        // RUNAWAY_REPEAT times the |e| it fired at.
        let runaway_at = if self.runaway_at > 0.0 {
            self.runaway_at
        } else {
            self.settings.runaway * scale
        };
        let alarm = if scale > 0.0 && e.abs() > runaway_at {
            Some(Alarm::Runaway)
        } else if self.fired {
            None
        } else {
            self.judge(floor)
        };
        if let Some(a) = alarm {
            self.fired = true;
            self.episode = true;
            // Runaway again only at RUNAWAY_REPEAT times this |e| (or the largest alarm's):
            // a corrective action that is not enough acts again, an oscillation's
            // half-waves stay the growth test's.
            self.runaway_at = self.runaway_at.max(RUNAWAY_REPEAT * e.abs());
            if a == Alarm::Sustained {
                self.above = 0;
            }
        }
        alarm
    }

    fn judge(&self, floor: f64) -> Option<Alarm> {
        if self.above >= self.settings.sustained {
            return Some(Alarm::Sustained);
        }
        let current = self.peak;
        if current <= floor || self.count == 0 {
            return None;
        }
        // The growing run that ends in the current half-wave.
        let rise = self.settings.rise;
        let done = &self.peaks[..self.count];
        if current <= rise * done[done.len() - 1] {
            return None;
        }
        if self.episode {
            return Some(Alarm::Growth);
        }
        let mut first = done.len() - 1;
        while first > 0 && done[first] > rise * done[first - 1] {
            first -= 1;
        }
        let rises = done.len() - first; // the current half-wave's rise included
        (rises >= 2 && current >= self.settings.growth * done[first]).then_some(Alarm::Growth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A second-order loop's error after a unit set-point step: e(t) = exp(σ t) cos(ω t).
    fn run(sigma: f64, omega: f64, seconds: f64, noise: f64) -> (Option<(f64, Alarm)>, f64) {
        let h = 0.05;
        let mut m = Monitor::new(MonitorSettings::default());
        let mut seed = 12345u64;
        let mut peak = 0.0f64;
        for k in 0..(seconds / h) as usize {
            let t = k as f64 * h;
            // A small LCG: deterministic noise for the test.
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let n = noise * (((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0);
            let e = (sigma * t).exp() * (omega * t).cos() + n;
            peak = peak.max(e.abs());
            if let Some(a) = m.observe(e, 1.0) {
                return (Some((t, a)), peak);
            }
        }
        (None, peak)
    }

    #[test]
    fn a_growing_oscillation_fires_before_the_error_is_two_and_a_half_steps() {
        // Fast growth (x3.5 per period) and slow growth (x1.13 per period), after a unit
        // step; the identification issue's bound is 3 steps.
        for sigma in [0.2, 0.02] {
            let (alarm, peak) = run(sigma, 1.0, 600.0, 0.0);
            let (_, a) = alarm.unwrap_or_else(|| panic!("sigma {sigma}: no alarm, |e| reached {peak}"));
            assert_eq!(a, Alarm::Growth);
            assert!(peak < 2.5, "sigma {sigma}: |e| reached {peak} before the alarm");
        }
    }

    #[test]
    fn a_decaying_transient_never_fires_with_or_without_noise() {
        for (sigma, omega) in [(-0.5, 1.0), (-0.1, 1.0), (-0.05, 0.5), (-1.0, 0.0)] {
            for noise in [0.0, 0.01, 0.03] {
                assert_eq!(
                    run(sigma, omega, 3000.0, noise).0,
                    None,
                    "sigma {sigma} omega {omega} noise {noise}"
                );
            }
        }
    }

    #[test]
    fn in_an_episode_every_growing_half_wave_fires_once() {
        // After the first alarm, a loop still growing fires again in each half-wave that
        // grows (once each); a decaying one does not; end_episode asks for full evidence.
        let mut m = Monitor::new(MonitorSettings::default());
        let (mut alarms, mut t) = (Vec::new(), 0.0f64);
        while t < 40.0 {
            let e = (0.2 * t).exp() * t.cos();
            if m.observe(e, 1.0).is_some() {
                alarms.push(t);
            }
            t += 0.05;
        }
        assert!(m.in_episode());
        // Half-waves are pi long: at most one alarm in each, and one in every later one.
        assert!(alarms.windows(2).all(|w| w[1] - w[0] > 1.0), "{alarms:?}");
        assert!(alarms.len() >= 10, "{alarms:?}");
        m.end_episode();
        assert!(!m.in_episode());
    }

    /// The identified scenario's seed 95: aggressive gains on a process with an inverse
    /// response, |e| growing from 0.5 without a zero crossing. Runaway fires at 30 times the
    /// scale (the unit step), then at each fourfold growth; the healthy transients of the
    /// other tests never reach it.
    #[test]
    fn a_monotonic_divergence_fires_as_runaway_and_again_as_it_grows() {
        let mut m = Monitor::new(MonitorSettings::default());
        let mut alarms = Vec::new();
        for k in 0..100 {
            let e = -0.5 * (0.1 * k as f64).exp();
            if let Some(a) = m.observe(e, 1.0) {
                alarms.push((e.abs(), a));
            }
        }
        assert!(alarms.iter().all(|a| a.1 == Alarm::Runaway), "{alarms:?}");
        assert!(alarms[0].0 > 30.0 && alarms[0].0 < 33.2, "{alarms:?}");
        for w in alarms.windows(2) {
            assert!(w[1].0 > 4.0 * w[0].0 && w[1].0 < 4.5 * w[0].0, "{alarms:?}");
        }
        assert!(alarms.len() >= 3, "{alarms:?}");
    }

    #[test]
    fn a_sustained_oscillation_fires() {
        let (alarm, _) = run(0.0, 1.0, 600.0, 0.0);
        assert_eq!(alarm.map(|a| a.1), Some(Alarm::Sustained));
    }

    #[test]
    fn a_set_point_change_starts_a_new_chain() {
        // Each set-point change brings a decaying transient 1.6 times the one before: the
        // half-waves grow across the changes, not within a chain, so no alarm. (Four times:
        // an error many times the set-point's scale is a runaway whatever the chain.)
        let mut m = Monitor::new(MonitorSettings::default());
        let (mut r, mut a) = (1.0, 1.0);
        for k in 0..4000 {
            let t = k as f64 * 0.05;
            if k % 400 == 0 && k > 0 {
                r += 0.5;
                if k <= 1600 {
                    a *= 1.6;
                }
            }
            let tau = t % 20.0;
            let e = a * (-0.3 * tau).exp() * tau.cos();
            assert_eq!(m.observe(e, r), None, "{t}");
        }
    }
}
