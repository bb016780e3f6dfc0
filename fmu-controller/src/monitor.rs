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
//!   decays. Nor does a half-wave more than 3 times the one before count as growth when the
//!   controller's parameters changed with a jump of u since the last set-point change
//!   (`note_kick`), a switch kicks a loop by that much at once, or when the half-wave before
//!   was below twice the floor, no real excursion. Otherwise it is growth,
//!   the fastest there is (a cold start under a wrong model, the identified continuous
//!   scenario's seed 2: half-waves 0.55, 3.6 and 10 with u between its limits, the monitor
//!   silent, since the run started at the forced 3.6 and 10 was one rise);
//! - on **sustained oscillation**: `sustained` (10) half-waves above the floor since the last
//!   set-point change, regular (the longest at most 3 times the shortest) and the last still at
//!   least half the first of them: a loop that is at best barely stable, or in a limit cycle at the
//!   actuator's limits;
//! - on **runaway**: |e| beyond `runaway` (30) times the loop's scale (the larger of the last
//!   set-point step and |r|), and again at 4 times the |e| of the last alarm (at least the
//!   first threshold again): a loop
//!   diverging without oscillating makes no half-waves to compare (aggressive gains on a
//!   process with an inverse response: |e| from 0.5 to 500 in 1.5 s, the monitor silent).
//!   Healthy loops of the paper's continuous scenario reach 16 times (its plant switches
//!   with bumpless off; 40 seeds), and at 10 times the monitor fired in 16 of 729 healthy
//!   segments.
//! - on a **limit cycle**: u swinging from one actuator limit to the other `LIMIT_SWINGS` (8)
//!   times since the last set-point change (and again after as many more), when the caller
//!   says where u is (`observe_actuator`): a relay-like oscillation at the limits can keep e on
//!   one side of zero, where the half-wave tests see nothing (the identified continuous
//!   scenario's seed 77: u between -10 and 10 every 0.75 s for 64 s, e between 0.57 and 1.47).
//!
//! Once it has fired, the monitor is in an **episode** (until `end_episode`, a new model):
//! the loop was found unstable, so any half-wave that grows beyond the one before fires
//! again (the corrective action was not enough). A new model ends the episode, not the chain
//! of half-waves. It fires at most once per half-wave. A set-point change
//! starts a new chain (its step is a new transient, not a growth). In an episode it says when
//! the loop is **calm** (`calm`: |e| has set no new high for `CALM_HALF_WAVES` of the
//! oscillation's half-waves), for a caller that eases its corrective action.
//!
//! **The floor** is what counts as a real excursion: the larger of 25 % of the last set-point
//! step and `noise_factor` (5) times the noise on e, the sd estimated from the median of |e's
//! second difference| over the last `NOISE_WINDOW` samples (a loop's own motion between
//! samples is smooth, white measurement noise is not; the median ignores the few samples a
//! switch or a kick moves). It is the loop's own scale, in e's unit, whatever the unit or the
//! operating point: it was 25 % of the larger of the step and |r|, and a heater at 45 °C got an
//! 11 °C floor, a bench loop at r = 1.56 after a step of 0.26 one of 0.39, so an oscillation
//! that started at 0.02 and grew by 15 % a half-wave was first seen at 0.67 (the identified
//! continuous scenario, seed 11). Memory is a fixed array of the last `PEAKS` half-wave
//! peaks and one of the last `NOISE_WINDOW` second differences.

use serde::{Deserialize, Serialize};

/// Half-wave peaks kept (the growth test looks at a run of at most this many).
pub const PEAKS: usize = 16;

/// Swings of u from one actuator limit to the other since the last set-point change that
/// fire: four periods of a limit cycle at the limits. A healthy transient's kick and
/// overshoot reach each limit once or twice.
pub const LIMIT_SWINGS: usize = 8;

/// After an alarm the loop is calm when |e| has set no new high (since the alarm) for this
/// many of its half-waves: the lower median length of the chain's completed half-waves at the
/// alarm (all of them since the last set-point change; the median, so that one quasi-static
/// half-wave in the chain, a lock's own, does not set the wait).
pub const CALM_HALF_WAVES: u32 = 8;

/// After an alarm, the factor on |e| at which runaway fires again.
const RUNAWAY_REPEAT: f64 = 4.0;

/// A half-wave more than this times the one before is forced, not grown: a growing run
/// starts there. The paper's plant switches (bumpless off) kick u from 1.7 to 11 on P4, whose
/// inverse response takes e from the step's -0.3 to +1.3 and -7.4 before it settles; an
/// unstable loop's half-waves grow by less (1.9 times each at a growth of 3.5 per period).
const FORCED: f64 = 3.0;

/// A half-wave below this many times the floor is no real excursion to grow from: one more
/// than `FORCED` times it is forced, kick or not.
const SUBSTANTIAL: f64 = 2.0;

/// A run of `sustained` half-waves is sustained while its last peak is at least this
/// fraction of its first.
const SUSTAINED_DECAY: f64 = 0.5;

/// The half-waves of a sustained oscillation: the longest at most this times the shortest.
const REGULAR: f64 = 3.0;

/// Samples of e's second difference the noise estimate takes its median over.
pub const NOISE_WINDOW: usize = 32;

/// Median |second difference| of white noise over its sd: sqrt(6) (the sd of
/// n_k - 2 n_(k-1) + n_(k-2)) times 0.6745 (a normal's median |x| over its sd).
const MEDIAN_D2_PER_SD: f64 = 2.449_489_742_783_178 * 0.674_489_750_196_081_7;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorSettings {
    /// The current peak over the growing run's first that fires (factor).
    pub growth: f64,
    /// A rise between half-wave peaks counts when above this factor (noise margin).
    pub rise: f64,
    /// Half-waves above the floor since the last set-point change that fire.
    pub sustained: usize,
    /// The floor's part from the set-point, as a fraction of |last set-point step|.
    pub floor_fraction: f64,
    /// The floor's part from the noise on e, as a multiple of its estimated sd.
    pub noise_factor: f64,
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
            noise_factor: 5.0,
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
    /// u swings between the actuator's limits (`LIMIT_SWINGS` times since the last
    /// set-point change).
    LimitCycle,
}

/// Where u is against the actuator's limits, as the caller that limits it knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Actuator {
    /// Within its limits, or not limited.
    Free,
    AtMin,
    AtMax,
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
    /// Their lengths in samples, in the same order.
    lengths: [u32; PEAKS],
    /// Samples in the current half-wave so far.
    length: u32,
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
    /// The last two samples of e since the set-point changed (`recent` of them, at most 2),
    /// newest first: their second difference is noise, a set-point step is not.
    last_e: [f64; 2],
    recent: usize,
    /// |second difference of e| over the last NOISE_WINDOW samples (a ring; `noise_count`
    /// filled, the next at `noise_next`).
    noise: [f64; NOISE_WINDOW],
    noise_count: usize,
    noise_next: usize,
    /// Zero crossings seen so far (the half-waves' boundaries, for a caller that averages
    /// over them).
    pub crossings: u64,
    /// The controller's parameters changed with a jump of u since the last set-point change
    /// (a forced half-wave is then no growth).
    #[serde(default)]
    kicked: bool,
    /// A jump noted by `note_kick`, taken in at the next sample (after the set-point change
    /// that sample may bring).
    #[serde(default)]
    kick_pending: bool,
    /// The limit u was at last since the last set-point change (-1 the lower, 1 the upper,
    /// 0 none yet).
    #[serde(default)]
    limit: i8,
    /// Swings from one limit to the other since the last set-point change or limit-cycle
    /// alarm.
    #[serde(default)]
    swings: usize,
    /// Swings seen so far (the limit cycle's half-periods' boundaries, for a caller that
    /// averages over them).
    #[serde(default)]
    pub swing_count: u64,
    /// Samples without a new high of |e| that make the loop calm after the last alarm or
    /// easing (0: not in an episode).
    #[serde(default)]
    calm_needed: u32,
    /// The largest |e| since the last alarm, easing or set-point change, and the samples
    /// since it was set.
    #[serde(default)]
    high: f64,
    #[serde(default)]
    since_high: u32,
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
            lengths: [0; PEAKS],
            length: 0,
            count: 0,
            above: 0,
            started: false,
            fired: false,
            episode: false,
            runaway_at: 0.0,
            last_e: [0.0; 2],
            recent: 0,
            noise: [0.0; NOISE_WINDOW],
            noise_count: 0,
            noise_next: 0,
            crossings: 0,
            kicked: false,
            kick_pending: false,
            limit: 0,
            swings: 0,
            swing_count: 0,
            calm_needed: 0,
            high: 0.0,
            since_high: 0,
        }
    }

    fn restart(&mut self) {
        self.limit = 0;
        self.swings = 0;
        self.sign = 0;
        self.peak = 0.0;
        self.length = 0;
        self.count = 0;
        self.above = 0;
        self.fired = false;
        self.runaway_at = 0.0;
    }

    /// The corrective action is over (a new model): the next alarm needs the full evidence
    /// of a growing run again. The half-waves seen so far stay in the chain: a new model
    /// that leaves the oscillation growing has corrected nothing. (Restarting the chain at
    /// each new model lost all evidence in a loop whose identified delay was raised at
    /// every sample: the continuous identified scenario's seed 33 grew from 0.65 to 1.9
    /// with the monitor silent.)
    pub fn end_episode(&mut self) {
        self.episode = false;
        self.runaway_at = 0.0;
        self.calm_needed = 0;
    }

    /// In an episode, the loop is calm: |e| has set no new high for `CALM_HALF_WAVES` of the
    /// half-waves before the last alarm since that alarm or the last easing (`note_eased`).
    /// The corrective action may then be eased: an alarm's hold puts u at an estimate of the
    /// oscillation's midline, and when that estimate is off, y settles on it under gains too
    /// small to correct it (the identified continuous scenario's seed 41: a third alarm, 1 s
    /// after the second, fired on y's response to the second's hold at u = 3.6 where the
    /// process needed 0.5, and put u at 2.3 under 1/64 of the gains: y sat at 2.9 for a
    /// set-point of 0.5 for the segment's 95 s).
    pub fn calm(&self) -> bool {
        self.episode && self.calm_needed > 0 && self.since_high >= self.calm_needed
    }

    /// The caller eased its corrective action: calm is judged afresh from now.
    pub fn note_eased(&mut self, e: f64) {
        self.high = e.abs();
        self.since_high = 0;
    }

    pub fn in_episode(&self) -> bool {
        self.episode
    }

    /// The loop's scale for the runaway test: the larger of the last set-point step and |r|.
    fn scale(&self) -> f64 {
        self.step.max(self.r.abs())
    }

    /// The estimated sd of the noise on e (0 before three samples).
    pub fn noise_sd(&self) -> f64 {
        if self.noise_count == 0 {
            return 0.0;
        }
        let mut d = self.noise;
        let d = &mut d[..self.noise_count];
        let (_, median, _) = d.select_nth_unstable_by(self.noise_count / 2, f64::total_cmp);
        *median / MEDIAN_D2_PER_SD
    }

    fn floor(&self) -> f64 {
        (self.settings.floor_fraction * self.step).max(self.settings.noise_factor * self.noise_sd())
    }

    /// Takes e's second difference into the noise estimate (none across a set-point change).
    fn note_noise(&mut self, e: f64) {
        if self.recent == 2 {
            let d2 = (e - 2.0 * self.last_e[0] + self.last_e[1]).abs();
            self.noise[self.noise_next] = d2;
            self.noise_next = (self.noise_next + 1) % NOISE_WINDOW;
            self.noise_count = (self.noise_count + 1).min(NOISE_WINDOW);
        }
        self.last_e = [e, self.last_e[0]];
        self.recent = (self.recent + 1).min(2);
    }

    /// The controller's parameters changed with a jump of u (not bumplessly): until the next
    /// set-point change a half-wave more than `FORCED` times the one before is the kick's,
    /// not growth. Noted for the next `observe`, which may bring the set-point change the
    /// kick came with.
    pub fn note_kick(&mut self) {
        self.kick_pending = true;
    }

    /// One sample of the loop: the acting error and the set-point. Returns the alarm, if the
    /// sample completes one (the chain then starts again).
    pub fn observe(&mut self, e: f64, r: f64) -> Option<Alarm> {
        self.observe_actuator(e, r, Actuator::Free)
    }

    /// `observe`, with where u is against its limits: a limit cycle between them is seen
    /// even when e never crosses zero (the identified continuous scenario's seed 77: Kp 8.5
    /// and Kd 43 on P2(0.67) swung u between -10 and 10 every 0.75 s for 64 s, with e between
    /// 0.57 and 1.47, so the half-wave tests had nothing to compare).
    pub fn observe_actuator(&mut self, e: f64, r: f64, actuator: Actuator) -> Option<Alarm> {
        if !(e.is_finite() && r.is_finite()) {
            return None;
        }
        if !self.started || r != self.r {
            self.step = if self.started { (r - self.r).abs() } else { r.abs() };
            self.r = r;
            self.started = true;
            self.recent = 0;
            self.kicked = false;
            self.high = 0.0;
            self.restart();
        }
        // After the set-point change it came with (a plant switch is one, and its new
        // schedule kicks u at the same sample).
        self.kicked |= std::mem::take(&mut self.kick_pending);
        self.note_noise(e);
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
                self.lengths.copy_within(1.., 0);
                self.count -= 1;
            }
            self.peaks[self.count] = p;
            self.lengths[self.count] = self.length;
            self.count += 1;
            self.peak = 0.0;
            self.length = 0;
            self.fired = false;
            self.crossings += 1;
        }
        if e.abs() > self.high {
            self.high = e.abs();
            self.since_high = 0;
        } else {
            self.since_high = self.since_high.saturating_add(1);
        }
        self.sign = s;
        self.peak = self.peak.max(e.abs());
        self.length = self.length.saturating_add(1);
        let side = match actuator {
            Actuator::Free => 0,
            Actuator::AtMin => -1,
            Actuator::AtMax => 1,
        };
        if side != 0 && side != self.limit {
            if self.limit != 0 {
                self.swings += 1;
                self.swing_count += 1;
            }
            self.limit = side;
        }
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
        } else if self.swings >= LIMIT_SWINGS {
            // Not once per half-wave: a limit cycle about an offset has no zero crossings.
            Some(Alarm::LimitCycle)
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
            // Never below `runaway` times the scale: after a growth alarm at a small |e|,
            // four times it is no runaway but the slow response to the u the alarm held (the
            // paper's continuous scenario with the monitor, seed 19: a false alarm at |e| 0.6
            // on P4(0.83) after a switch's kick, runaway then at 2.4 and 9.6 as y followed
            // u = 14, and the gains at 1/64 left e at -12 for the 90 s segment).
            self.runaway_at = self
                .runaway_at
                .max(RUNAWAY_REPEAT * e.abs())
                .max(self.settings.runaway * scale);
            if a == Alarm::Sustained {
                self.above = 0;
            }
            // Calm is judged on the oscillation's time scale: the lower median of the chain's
            // completed half-waves' lengths (a runaway without crossings: the time it took).
            // Not their mean: one quasi-static half-wave in the chain (y settling on where an
            // alarm's hold put u, under gains too small to move it) set the wait (the identified
            // continuous scenario's seed 41, the FOPID: half-waves of 31, 28 and 817 samples,
            // and the wait was 117 s for an oscillation whose half-wave is 1.5 s).
            let mut done = self.lengths;
            let done = &mut done[..self.count];
            let typical = if done.is_empty() {
                self.length
            } else {
                *done.select_nth_unstable((done.len() - 1) / 2).1
            };
            self.calm_needed = CALM_HALF_WAVES.saturating_mul(typical.max(1));
            self.high = e.abs();
            self.since_high = 0;
            // A cycle that goes on after the corrective action fires again after as many.
            self.swings = 0;
        }
        alarm
    }

    fn judge(&self, floor: f64) -> Option<Alarm> {
        // (Half-waves above the floor are completed ones of this chain: with `sustained`
        // >= 1 there is at least one peak here.)
        if self.above >= self.settings.sustained && self.count > 0 {
            // Sustained: the last of those half-waves is still half the size of the one
            // `sustained` before it (or larger), and they are regular (the longest at most
            // REGULAR times the shortest). A healthy loop's ringing decays faster than that
            // (damping 0.1: to 6 %), whatever the floor lets it count; noise past the floor
            // now and then over an hour at one set-point makes half-waves of any length.
            let n = self.settings.sustained.clamp(1, self.count);
            let run = self.count - n..self.count;
            let (peaks, lengths) = (&self.peaks[run.clone()], &self.lengths[run]);
            let (shortest, longest) = lengths.iter().fold((u32::MAX, 0), |(a, b), &l| (a.min(l), b.max(l)));
            let regular = longest as f64 <= REGULAR * shortest as f64;
            if regular && peaks[n - 1] >= SUSTAINED_DECAY * peaks[0] {
                return Some(Alarm::Sustained);
            }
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
        // After a kick, a half-wave more than FORCED times the one before is forced (a plant
        // switch's kick, an inverse response to it), not grown: the run starts there. So is
        // one after a half-wave below SUBSTANTIAL times the floor, kick or not: a growth
        // multiplies a real excursion, and the floor's noise estimate (a median of 32
        // samples) dips now and then, so that noise makes half-waves a little above it.
        let forced = |before: f64| {
            if self.kicked || before < SUBSTANTIAL * floor {
                FORCED * before
            } else {
                f64::INFINITY
            }
        };
        if current > forced(done[done.len() - 1]) {
            return None;
        }
        let mut first = done.len() - 1;
        while first > 0 && done[first] > rise * done[first - 1] && done[first] <= forced(done[first - 1]) {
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
    fn a_loop_is_calm_after_eight_half_waves_without_a_new_high() {
        // Growing half-waves pi s long (63 samples) until the alarm, then a decay from the
        // alarm's |e|: calm 8 half-waves after the alarm (|e| set no new high since), not
        // before; judged afresh after an easing; never outside an episode.
        let h = 0.05;
        let mut m = Monitor::new(MonitorSettings::default());
        let mut t = 0.0f64;
        while m.observe((0.2 * t).exp() * t.sin(), 1.0).is_none() {
            assert!(!m.calm());
            t += h;
        }
        let (alarm, at) = (t, (0.2 * t).exp());
        let half_wave = std::f64::consts::PI / h;
        let mut calm_at = None;
        while t < alarm + 60.0 {
            t += h;
            let e = at * (-0.5 * (t - alarm)).exp() * t.sin();
            m.observe(e, 1.0);
            if m.calm() {
                calm_at = Some(t);
                break;
            }
        }
        let waited = (calm_at.expect("never calm") - alarm) / h;
        let needed = CALM_HALF_WAVES as f64 * half_wave;
        assert!(
            (waited - needed).abs() < 0.1 * needed,
            "calm after {waited} samples, {needed} expected"
        );
        m.note_eased(0.0);
        assert!(!m.calm());
        m.end_episode();
        for _ in 0..(2.0 * needed) as usize {
            t += h;
            m.observe(1e-3 * t.cos(), 1.0);
            assert!(!m.calm());
        }
    }

    #[test]
    fn a_quasi_static_half_wave_does_not_set_the_calm_wait() {
        // An oscillation of 40-sample half-waves fires, then one half-wave of 800 samples
        // (y settling where an alarm's hold put u), then a growing one fires again: calm
        // comes 8 of the oscillation's half-waves after that one's peak, not 8 of their mean
        // (1 536 samples).
        let mut m = Monitor::new(MonitorSettings::default());
        let r = 2.0;
        let alarms = half_waves(&mut m, &[0.6, -0.9, 1.4, -2.2], r);
        assert_eq!(alarms.len(), 2, "{alarms:?}");
        for k in 0..800 {
            let e = (std::f64::consts::PI * (k as f64 + 0.5) / 800.0).sin();
            assert_eq!(m.observe(e, r), None, "the quasi-static half-wave fired at sample {k}");
        }
        let mut fired = false;
        for k in 0..20 {
            let e = -1.6 * (std::f64::consts::PI * (k as f64 + 0.5) / 40.0).sin();
            fired |= m.observe(e, r).is_some();
        }
        assert!(fired, "the growing half-wave after the quasi-static one did not fire");
        let mut waited = 0usize;
        for k in 20..2000usize {
            // The firing half-wave's fall (its peak at sample 19), then half-waves of 40
            // samples decaying from 0.8 by half each.
            let peak = if k < 40 {
                -1.6
            } else {
                0.8 * (-0.5f64).powi((k / 40) as i32 - 1)
            };
            let e = peak * (std::f64::consts::PI * ((k % 40) as f64 + 0.5) / 40.0).sin();
            m.observe(e, r);
            waited += 1;
            if m.calm() {
                break;
            }
        }
        // The floor's hysteresis moves a half-wave's ends by a few samples.
        let needed = CALM_HALF_WAVES as usize * 40;
        assert!(
            waited >= needed * 9 / 10 && waited <= needed * 5 / 4,
            "calm {waited} samples after the peak, {needed} expected"
        );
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
    fn after_a_growth_alarm_runaway_waits_for_its_own_threshold() {
        // A settled loop at r = 1.852, a step to 1.456 (-0.396) and two half-waves of 0.4 and
        // 0.45, a third that passes 0.6 (growth fires), then e runs monotonically to -12 (the
        // process following a held u): 4 times the growth alarm's |e| is no runaway; 30 times
        // the scale (|r| = 1.456) is.
        let mut m = Monitor::new(MonitorSettings::default());
        let r = 1.456;
        for _ in 0..10 {
            assert_eq!(m.observe(0.0, 1.852), None);
        }
        let mut alarms = Vec::new();
        let first = [-0.2, -0.4, -0.2, 0.2, 0.45, 0.2, -0.2, -0.4, -0.6, -0.8];
        let following = (0..200).map(|k| -0.8 - 0.06 * k as f64);
        for e in first.into_iter().chain(following) {
            alarms.extend(m.observe(e, r).map(|a| (e.abs(), a)));
        }
        assert_eq!(alarms.len(), 1, "{alarms:?}");
        assert_eq!(alarms[0].1, Alarm::Growth);
        for e in (0..400).map(|k| -13.0 - 0.1 * k as f64) {
            alarms.extend(m.observe(e, r).map(|a| (e.abs(), a)));
        }
        assert_eq!(alarms.len(), 2, "{alarms:?}");
        assert!(alarms[1].1 == Alarm::Runaway && alarms[1].0 > 30.0 * r, "{alarms:?}");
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

    /// Deterministic normal noise for the tests (an LCG and Box-Muller).
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn sample(&mut self, sd: f64) -> f64 {
            let (a, b) = (self.uniform(), self.uniform());
            sd * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    #[test]
    fn the_noise_estimate_finds_white_noise_under_a_moving_loop() {
        // A slow transient (a decaying oscillation of a unit step) with normal noise: the
        // estimate is the noise's sd within 25 %, and 0 without noise.
        for sd in [0.0, 0.003, 0.01, 0.05] {
            let mut m = Monitor::new(MonitorSettings::default());
            let mut n = Normal(7);
            for k in 0..2000 {
                let t = k as f64 * 0.05;
                m.observe((-0.1 * t).exp() * (0.5 * t).cos() + n.sample(sd), 1.0);
            }
            let got = m.noise_sd();
            assert!((got - sd).abs() <= 0.25 * sd + 1e-4, "sd {sd}: estimated {got}");
        }
    }

    #[test]
    fn a_small_step_under_noise_makes_no_alarm() {
        // A settled loop at r = 1.5 after a step of 0.005, normal noise of sd 0.01 on e for
        // an hour: the floor is the noise's (5 sd), not the step's, and nothing fires.
        let mut m = Monitor::new(MonitorSettings::default());
        let mut n = Normal(11);
        m.observe(0.0, 1.495);
        for k in 0..72_000 {
            assert_eq!(m.observe(n.sample(0.01), 1.5), None, "sample {k}");
        }
    }

    /// The identified continuous scenario's seed 11: settled at r = 1.56 after a step of
    /// 0.26, a wrong model makes the loop oscillate from |e| = 0.02, growing 15 % a half-wave.
    /// With a floor of a quarter of |r| (0.39) the monitor first saw it at 0.67; with the
    /// step's (0.064) it fires before |e| is 0.2.
    #[test]
    fn a_slow_oscillation_after_a_small_step_fires_while_it_is_small() {
        let mut m = Monitor::new(MonitorSettings::default());
        m.observe(0.0, 1.3);
        let omega = std::f64::consts::PI / 2.5; // half-waves of 2.5 s
        let sigma = 1.15f64.ln() / 2.5;
        let mut fired = None;
        for k in 0..4000 {
            let t = k as f64 * 0.05;
            // The step's transient first (0.26, decaying), then the growing oscillation.
            let e = 0.26 * (-0.5 * t).exp() + 0.02 * (sigma * t).exp() * (omega * t).sin();
            if let Some(a) = m.observe(e, 1.56) {
                fired = Some((a, e.abs()));
                break;
            }
        }
        let (a, e) = fired.expect("no alarm");
        assert_eq!(a, Alarm::Growth);
        assert!(e < 0.2, "fired at |e| = {e}");
    }

    /// Feeds `m` one half-wave per peak, each a half-sine of 40 samples (2 s) to its peak, at
    /// the set-point `r`; returns the alarms with the index of the half-wave they came in.
    fn half_waves(m: &mut Monitor, peaks: &[f64], r: f64) -> Vec<(usize, Alarm)> {
        let mut alarms = Vec::new();
        for (i, p) in peaks.iter().enumerate() {
            for k in 0..40 {
                let e = p * (std::f64::consts::PI * (k as f64 + 0.5) / 40.0).sin();
                alarms.extend(m.observe(e, r).map(|a| (i, a)));
            }
        }
        alarms
    }

    /// The paper's scenario, seed 3 (continuous, bumpless off): the switch to P4 kicks u from
    /// 1.7 to 11, and P4's inverse response takes e from the step's -0.30 to +1.30 and -7.4,
    /// then the loop settles. The second half-wave is forced (more than 3 times the first),
    /// so the growth that follows is one rise, not two: no alarm.
    #[test]
    fn a_switch_kick_through_an_inverse_response_is_not_growth() {
        // The paper's switch to P4 with bumpless off: the new schedule kicks u at the
        // set-point change, and e runs -0.3, 1.3, -7.4 before it decays. Without the kick
        // the same half-waves are growth (a loop that grew by itself).
        for kicked in [true, false] {
            let mut m = Monitor::new(MonitorSettings::default());
            m.observe(0.0, 1.708);
            if kicked {
                m.note_kick();
            }
            let alarms = half_waves(&mut m, &[-0.30, 1.30, -7.4, 3.0, -1.2, 0.5, -0.2], 1.402);
            if kicked {
                assert_eq!(alarms, [], "kicked");
            } else {
                assert_eq!(alarms.first(), Some(&(2, Alarm::Growth)), "not kicked: {alarms:?}");
            }
        }
    }

    #[test]
    fn a_kick_counts_until_the_next_set_point_change() {
        // A kick at one set-point change does not excuse a forced half-wave after the next.
        let mut m = Monitor::new(MonitorSettings::default());
        m.observe(0.0, 1.0);
        m.note_kick();
        m.observe(0.0, 1.5);
        let alarms = half_waves(&mut m, &[0.5, -1.7, 5.5], 2.0);
        assert_eq!(alarms.first(), Some(&(2, Alarm::Growth)), "{alarms:?}");
    }

    /// Feeds `m` a relay-like limit cycle: u at `max` for 15 samples, at `min` for 15, for
    /// `periods` periods, with e between 0.57 and 1.47 (never crossing zero) at r = 1.788;
    /// returns the alarms with the sample they came in.
    fn limit_cycle(m: &mut Monitor, periods: usize) -> Vec<(usize, Alarm)> {
        let mut alarms = Vec::new();
        for k in 0..30 * periods {
            let e = 1.02 + 0.45 * (std::f64::consts::PI * k as f64 / 15.0).sin();
            let at = if (k / 15) % 2 == 0 {
                Actuator::AtMax
            } else {
                Actuator::AtMin
            };
            alarms.extend(m.observe_actuator(e, 1.788, at).map(|a| (k, a)));
        }
        alarms
    }

    /// The identified continuous scenario's seed 77: u between its limits every 0.75 s, e on
    /// one side of zero. The half-wave tests see nothing (no alarm when the monitor is not
    /// told where u is); the limit cycle fires at the eighth swing and again after eight more.
    #[test]
    fn a_limit_cycle_at_the_actuator_limits_fires_without_zero_crossings() {
        let mut blind = Monitor::new(MonitorSettings::default());
        blind.observe(0.0, 0.773);
        let mut cycles = 0;
        for k in 0..600 {
            let e = 1.02 + 0.45 * (std::f64::consts::PI * k as f64 / 15.0).sin();
            cycles += blind.observe(e, 1.788).is_some() as usize;
        }
        assert_eq!(cycles, 0, "without the actuator's side");
        let mut m = Monitor::new(MonitorSettings::default());
        m.observe(0.0, 0.773);
        let alarms = limit_cycle(&mut m, 10);
        // The first swing is at sample 15, the eighth at 8 x 15 = 120, the sixteenth at 240.
        assert_eq!(alarms.first(), Some(&(120, Alarm::LimitCycle)), "{alarms:?}");
        assert_eq!(alarms.get(1), Some(&(240, Alarm::LimitCycle)), "{alarms:?}");
        assert_eq!(m.swing_count, 19);
    }

    #[test]
    fn a_transient_that_touches_each_limit_a_few_times_makes_no_alarm() {
        // A step's kick to the upper limit, an overshoot to the lower, and back three times
        // (7 swings), then a set-point change: the count starts again, and 7 more make none.
        let mut m = Monitor::new(MonitorSettings::default());
        m.observe(0.0, 1.0);
        let mut alarms = Vec::new();
        for r in [1.5, 0.8] {
            for k in 0..8 * 15 {
                let e = 0.3 * (-0.01 * k as f64).exp() * (std::f64::consts::PI * k as f64 / 15.0).cos();
                let at = if (k / 15) % 2 == 0 {
                    Actuator::AtMax
                } else {
                    Actuator::AtMin
                };
                alarms.extend(m.observe_actuator(e, r, at));
            }
        }
        assert_eq!(alarms, []);
        assert_eq!(m.swing_count, 14);
    }

    /// A new model at every sample (the estimator raising its delay while the response is
    /// awaited) ends no chain: the oscillation that keeps growing through the changes fires
    /// as it would without them.
    #[test]
    fn new_models_do_not_hide_a_growing_oscillation() {
        let mut plain = Monitor::new(MonitorSettings::default());
        let mut renewed = Monitor::new(MonitorSettings::default());
        let (mut first_plain, mut first_renewed) = (None, None);
        for k in 0..4000 {
            let t = k as f64 * 0.05;
            let e = (0.05 * t).exp() * t.cos();
            renewed.end_episode();
            if plain.observe(e, 1.0).is_some() && first_plain.is_none() {
                first_plain = Some(t);
            }
            if renewed.observe(e, 1.0).is_some() && first_renewed.is_none() {
                first_renewed = Some(t);
            }
        }
        assert!(first_plain.is_some());
        assert_eq!(first_plain, first_renewed);
    }
}
