//! A real process's random scenario (`[process-scenario]`): an operating point that moves
//! continuously (a flow, a load) by ramps and steps and a slow random walk, disturbances
//! that do the same, and set-point steps, all in the process's own units. Where the paper's
//! `[scenario]` switches among linear plants, this one drives a nonlinear plant's physical
//! inputs.
//!
//! Each signal is a list of knots (t, value), linear between them, a repeated time a step
//! (fmpy's input layout), sampled at every communication point. A signal moves after a hold
//! drawn from `hold` to a level drawn from `range` (uniformly, or uniformly in the logarithm
//! with `log`), by a step with probability `step_fraction`, else by a ramp whose duration is
//! drawn from `ramp`. With `walk` > 0 a random walk multiplies the level (`log`) or is added
//! to it: an AR(1) process with stationary standard deviation `walk` (in the logarithm, or in
//! the signal's unit) and correlation time `walk_time`, with a knot every `walk_time` / 6.
//! Every knot is clamped to `range`, so the signal never leaves it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SignalConfig {
    /// The inputs this signal drives, e.g. ["heater.q", "controller.w"]: a measured
    /// scheduling variable is the same signal as the process input it measures.
    pub targets: Vec<String>,
    pub range: [f64; 2],
    /// The value at the start (default: the middle of the range, in the logarithm with `log`).
    #[serde(default)]
    pub start: Option<f64>,
    /// Time between moves (s), [min, max].
    pub hold: [f64; 2],
    /// Duration of a ramp (s), [min, max]; absent: every move is a step.
    #[serde(default)]
    pub ramp: Option<[f64; 2]>,
    /// The probability that a move is a step (with `ramp`; default 0.5).
    #[serde(default = "half")]
    pub step_fraction: f64,
    /// Levels uniform in the logarithm and the walk multiplicative (for a positive range).
    #[serde(default)]
    pub log: bool,
    /// The random walk's stationary standard deviation (0: none).
    #[serde(default)]
    pub walk: f64,
    /// The random walk's correlation time (s).
    #[serde(default = "default_walk_time")]
    pub walk_time: f64,
}

fn half() -> f64 {
    0.5
}
fn default_walk_time() -> f64 {
    120.0
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct ProcessScenarioConfig {
    #[serde(default)]
    pub seed: u64,
    /// The set-point: its moves start segments of the metrics (set-point responses).
    pub setpoint: SignalConfig,
    /// The operating point (what the schedule follows): its moves start segments too, and
    /// the metrics report the largest |e| after them.
    pub operating_point: SignalConfig,
    /// Disturbances (an inlet temperature): their moves start segments too (each is a
    /// transient of its own, and judging a quiet segment's envelope across one would call
    /// the disturbance's response a divergence).
    #[serde(default)]
    pub disturbance: Vec<SignalConfig>,
}

/// Why a segment of the metrics starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Cause {
    Setpoint,
    OperatingPoint,
    Disturbance,
}

/// One signal of a realization: its knots, linear between them, a repeated time a step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SignalRealization {
    pub targets: Vec<String>,
    pub knots: Vec<(f64, f64)>,
    /// The times its moves start (a step or the start of a ramp).
    pub moves: Vec<f64>,
}

impl SignalRealization {
    /// The value at t: linear between knots; at a repeated time, the value after the step.
    pub fn value(&self, t: f64) -> f64 {
        let k = &self.knots;
        // The last knot at or before t (the later of a step's two).
        let i = k.partition_point(|&(tk, _)| tk <= t);
        if i == 0 {
            return k[0].1;
        }
        if i == k.len() {
            return k[i - 1].1;
        }
        let (t0, v0) = k[i - 1];
        let (t1, v1) = k[i];
        if t1 <= t0 {
            return v1;
        }
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProcessRealization {
    pub seed: u64,
    pub setpoint: SignalRealization,
    pub operating_point: SignalRealization,
    pub disturbance: Vec<SignalRealization>,
}

impl ProcessRealization {
    /// Step indices (> 0) where a segment starts, with its cause (in one step a set-point
    /// change wins over an operating-point move, which wins over a disturbance), for the
    /// grid t_k = t0 + k h.
    pub fn segments(&self, t0: f64, h: f64, steps: usize) -> Vec<(usize, Cause)> {
        let index = |t: f64| ((t - t0) / h).round() as usize;
        let mut out: Vec<(usize, Cause)> = self
            .setpoint
            .moves
            .iter()
            .map(|&t| (index(t), Cause::Setpoint))
            .chain(
                self.operating_point
                    .moves
                    .iter()
                    .map(|&t| (index(t), Cause::OperatingPoint)),
            )
            .chain(
                self.disturbance
                    .iter()
                    .flat_map(|d| d.moves.iter().map(|&t| (index(t), Cause::Disturbance))),
            )
            .filter(|&(k, _)| k > 0 && k <= steps)
            .collect();
        out.sort_by_key(|&(k, c)| (k, c as u8));
        out.dedup_by_key(|e| e.0);
        out
    }

    pub fn signals(&self) -> impl Iterator<Item = &SignalRealization> {
        [&self.setpoint, &self.operating_point]
            .into_iter()
            .chain(self.disturbance.iter())
    }
}

impl SignalConfig {
    fn validate(&self, what: &str) -> Result<(), String> {
        let [lo, hi] = self.range;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(format!(
                "[process-scenario.{what}] range = {:?}: need min <= max",
                self.range
            ));
        }
        if self.log && lo <= 0.0 {
            return Err(format!(
                "[process-scenario.{what}] log = true needs a positive range, got {:?}",
                self.range
            ));
        }
        let positive = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] > 0.0 && r[0] <= r[1];
        if !positive(self.hold) {
            return Err(format!(
                "[process-scenario.{what}] hold = {:?}: need 0 < min <= max (s)",
                self.hold
            ));
        }
        if let Some(r) = self.ramp {
            if !positive(r) {
                return Err(format!(
                    "[process-scenario.{what}] ramp = {r:?}: need 0 < min <= max (s)"
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.step_fraction) {
            return Err(format!(
                "[process-scenario.{what}] step_fraction = {}: need a probability in [0, 1]",
                self.step_fraction
            ));
        }
        if !(self.walk.is_finite() && self.walk >= 0.0 && self.walk_time.is_finite() && self.walk_time > 0.0) {
            return Err(format!(
                "[process-scenario.{what}] walk = {}, walk_time = {}: need walk >= 0 and walk_time > 0",
                self.walk, self.walk_time
            ));
        }
        if let Some(s) = self.start {
            if !(lo..=hi).contains(&s) {
                return Err(format!(
                    "[process-scenario.{what}] start = {s} is outside range {:?}",
                    self.range
                ));
            }
        }
        if self.targets.is_empty() {
            return Err(format!(
                "[process-scenario.{what}] targets is empty: name the inputs it drives"
            ));
        }
        Ok(())
    }

    fn draw_level(&self, rng: &mut ChaCha8Rng) -> f64 {
        let [lo, hi] = self.range;
        if hi <= lo {
            lo
        } else if self.log {
            rng.random_range(lo.ln()..=hi.ln()).exp()
        } else {
            rng.random_range(lo..=hi)
        }
    }

    /// The signal over [t0, stop].
    fn realize(&self, rng: &mut ChaCha8Rng, t0: f64, stop: f64) -> SignalRealization {
        let [lo, hi] = self.range;
        let draw = |rng: &mut ChaCha8Rng, r: [f64; 2]| {
            if r[1] <= r[0] {
                r[0]
            } else {
                rng.random_range(r[0]..=r[1])
            }
        };
        let start = self.start.unwrap_or(if self.log {
            (0.5 * (lo.ln() + hi.ln())).exp()
        } else {
            0.5 * (lo + hi)
        });
        // The level: knots of steps and ramps.
        let mut level = vec![(t0, start)];
        let mut moves = Vec::new();
        let mut t = t0 + draw(rng, self.hold);
        let mut current = start;
        while t < stop {
            let next = self.draw_level(rng);
            moves.push(t);
            let ramp = match self.ramp {
                Some(r) if rng.random::<f64>() >= self.step_fraction => draw(rng, r),
                _ => 0.0,
            };
            level.push((t, current));
            level.push((t + ramp, next));
            current = next;
            t += ramp + draw(rng, self.hold);
        }
        level.push((stop.max(t0), current));
        let level = SignalRealization {
            targets: Vec::new(),
            knots: level,
            moves: Vec::new(),
        };
        // The walk: an AR(1) sequence on its own knots.
        let mut walk = Vec::new();
        if self.walk > 0.0 {
            let dt = self.walk_time / 6.0;
            let a = (-dt / self.walk_time).exp();
            let innovation = self.walk * (1.0 - a * a).sqrt();
            let mut w = 0.0;
            let mut t = t0;
            while t <= stop + dt {
                walk.push((t, w));
                w = a * w + innovation * super::scenario::standard_normal(rng);
                t += dt;
            }
        }
        let walk = SignalRealization {
            targets: Vec::new(),
            knots: walk,
            moves: Vec::new(),
        };
        // The union of both sets of knot times; a step of the level keeps its two knots.
        let mut knots: Vec<(f64, f64)> = Vec::with_capacity(level.knots.len() + walk.knots.len());
        let combine = |t: f64, l: f64| {
            let v = if walk.knots.is_empty() {
                l
            } else if self.log {
                l * walk.value(t).exp()
            } else {
                l + walk.value(t)
            };
            v.clamp(lo, hi)
        };
        let mut j = 0;
        for (i, &(tl, vl)) in level.knots.iter().enumerate() {
            while j < walk.knots.len() && walk.knots[j].0 < tl {
                let tw = walk.knots[j].0;
                // Walk knots strictly between the level's previous knot and this one.
                if i > 0 && tw > level.knots[i - 1].0 && tw <= stop {
                    knots.push((tw, combine(tw, level.value(tw))));
                }
                j += 1;
            }
            knots.push((tl, combine(tl, vl)));
        }
        SignalRealization {
            targets: self.targets.clone(),
            knots,
            moves,
        }
    }
}

impl ProcessScenarioConfig {
    pub fn validate(&self) -> Result<(), String> {
        self.setpoint.validate("setpoint")?;
        self.operating_point.validate("operating-point")?;
        for d in &self.disturbance {
            d.validate("disturbance")?;
        }
        Ok(())
    }

    /// Every input a signal drives, with the table that names it.
    pub fn targets(&self) -> impl Iterator<Item = &String> {
        [&self.setpoint, &self.operating_point]
            .into_iter()
            .chain(self.disturbance.iter())
            .flat_map(|s| s.targets.iter())
    }

    /// One realization over [t0, stop]; the same seed gives the same one, bit for bit. Each
    /// signal draws from its own stream (seed, signal index), so adding a disturbance does
    /// not change the set-point or the operating point.
    pub fn realize(&self, seed: u64, t0: f64, stop: f64) -> ProcessRealization {
        let stream = |i: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i);
            rng
        };
        ProcessRealization {
            seed,
            setpoint: self.setpoint.realize(&mut stream(0), t0, stop),
            operating_point: self.operating_point.realize(&mut stream(1), t0, stop),
            disturbance: self
                .disturbance
                .iter()
                .enumerate()
                .map(|(i, d)| d.realize(&mut stream(2 + i as u64), t0, stop))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ProcessScenarioConfig {
        toml::from_str(
            r#"
            [setpoint]
            targets = ["c.r"]
            range = [35.0, 50.0]
            start = 40.0
            hold = [150.0, 300.0]

            [operating-point]
            targets = ["p.q", "c.w"]
            range = [0.05, 0.3]
            start = 0.1
            hold = [40.0, 120.0]
            ramp = [10.0, 60.0]
            step_fraction = 0.3
            log = true
            walk = 0.1
            walk_time = 120.0

            [[disturbance]]
            targets = ["p.T_in"]
            range = [10.0, 20.0]
            start = 15.0
            hold = [100.0, 300.0]
            ramp = [5.0, 30.0]
            "#,
        )
        .unwrap()
    }

    #[test]
    fn same_seed_same_realization_within_range() {
        let c = config();
        c.validate().unwrap();
        let a = c.realize(3, 0.0, 2000.0);
        assert_eq!(a, c.realize(3, 0.0, 2000.0));
        assert_ne!(a, c.realize(4, 0.0, 2000.0));
        for s in a.signals() {
            assert!(s.knots.windows(2).all(|w| w[0].0 <= w[1].0), "sorted knots");
            assert_eq!(s.knots[0].0, 0.0);
        }
        let q = &a.operating_point;
        assert!(q.moves.len() >= 10, "{}", q.moves.len());
        for k in 0..=40_000 {
            let t = k as f64 * 0.05;
            let v = q.value(t);
            assert!((0.05..=0.3).contains(&v), "{v} at {t}");
            let r = a.setpoint.value(t);
            assert!((35.0..=50.0).contains(&r));
        }
        assert_eq!(q.value(0.0), 0.1, "starts at start (the walk starts at 0)");
        // The set-point only steps: between its moves it is constant.
        let m = &a.setpoint.moves;
        assert!(m.len() >= 4);
        assert_eq!(a.setpoint.value(m[0] - 1.0), a.setpoint.value(0.0));
        // The flow covers most of its range over a long run, in both halves of the log range.
        let long = c.realize(3, 0.0, 20_000.0).operating_point;
        let values: Vec<f64> = (0..4000).map(|k| long.value(k as f64 * 5.0)).collect();
        assert!(values.iter().any(|&v| v < 0.07) && values.iter().any(|&v| v > 0.22));
    }

    #[test]
    fn a_step_is_two_knots_at_one_time_and_the_value_after_it() {
        let s = SignalRealization {
            targets: vec![],
            knots: vec![(0.0, 1.0), (10.0, 1.0), (10.0, 2.0), (20.0, 4.0)],
            moves: vec![10.0],
        };
        assert_eq!(s.value(9.99), 1.0);
        assert_eq!(s.value(10.0), 2.0);
        assert_eq!(s.value(15.0), 3.0);
        assert_eq!(s.value(25.0), 4.0);
    }

    #[test]
    fn segments_start_at_setpoint_and_operating_point_moves() {
        let a = config().realize(5, 0.0, 3000.0);
        let seg = a.segments(0.0, 0.05, 60_000);
        assert!(seg.windows(2).all(|w| w[0].0 < w[1].0));
        let n_sp = seg.iter().filter(|s| s.1 == Cause::Setpoint).count();
        assert_eq!(n_sp, a.setpoint.moves.len());
        assert!(seg.iter().any(|s| s.1 == Cause::OperatingPoint));
        assert!(seg.iter().any(|s| s.1 == Cause::Disturbance));
        let all = a.setpoint.moves.len() + a.operating_point.moves.len() + a.disturbance[0].moves.len();
        assert!(seg.len() <= all && seg.len() + 2 >= all, "{} of {all}", seg.len());
    }

    #[test]
    fn bad_tables_say_what_to_fix() {
        let mut c = config();
        c.operating_point.range = [0.0, 0.3];
        assert!(c.validate().unwrap_err().contains("log = true needs a positive range"));
        let mut c = config();
        c.setpoint.hold = [0.0, 1.0];
        assert!(c.validate().unwrap_err().contains("hold"));
        let mut c = config();
        c.disturbance[0].start = Some(30.0);
        assert!(c.validate().unwrap_err().contains("outside range"));
    }
}
