//! Exact time simulation of a process under piecewise-constant input.
//!
//! The delay-free part is advanced by its ZOH discretization; a delay that is not a
//! multiple of the step is handled exactly by splitting a step at the instants where the
//! delayed input changes (sub-interval integration), so no rounding of L to the grid.

use crate::numerics::lti::{DiscreteStateSpace, StateSpace};
use crate::process::Process;
use std::collections::VecDeque;

/// How many distinct step lengths keep their discretization. A fixed communication step
/// with a fractional delay needs three (h, the fraction, and h minus the fraction).
const CACHE_SIZE: usize = 8;

/// Breakpoints closer than this fraction of a step to a step's end are taken at that end:
/// a delay that is a multiple of h, after rounding of t + L, then stays one whole step.
const SNAP: f64 = 1e-9;

/// Step lengths are rounded to a multiple of 2^-44 s (about 6e-14 s) before discretizing.
const QUANTUM: f64 = 1.0 / 17_592_186_044_416.0;

#[derive(Clone, Debug)]
pub struct ProcessSimulator {
    continuous: StateSpace,
    delay: f64,
    x: Vec<f64>,
    cache: Vec<(f64, DiscreteStateSpace)>,
    next_slot: usize,
    /// (start time, value) of the inputs applied since `t - delay`, oldest first.
    history: VecDeque<(f64, f64)>,
    /// The input before the first recorded one (the value at rest).
    initial_input: f64,
}

impl ProcessSimulator {
    pub fn new(process: &Process) -> Self {
        let continuous = process.state_space();
        let n = continuous.order();
        ProcessSimulator {
            continuous,
            delay: process.delay,
            x: vec![0.0; n],
            cache: Vec::with_capacity(CACHE_SIZE),
            next_slot: 0,
            history: VecDeque::new(),
            initial_input: 0.0,
        }
    }

    pub fn state(&self) -> &[f64] {
        &self.x
    }

    pub fn set_state(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }

    pub fn order(&self) -> usize {
        self.x.len()
    }

    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// Puts the process at rest under the constant input `u` (x at steady state).
    pub fn set_rest(&mut self, u: f64) {
        let dc = steady_state(&self.continuous, u);
        self.x.copy_from_slice(&dc);
        self.history.clear();
        self.initial_input = u;
    }

    /// The output `y(t)` from the current state (no direct feedthrough: D = 0 for all
    /// strictly proper models; the D term uses the delayed input at t when present).
    pub fn output(&self) -> f64 {
        let d = self.continuous.d;
        let c: f64 = self.continuous.c.iter().zip(&self.x).map(|(c, x)| c * x).sum();
        if d == 0.0 {
            c
        } else {
            c + d * self.history.back().map_or(self.initial_input, |h| h.1)
        }
    }

    /// Advances from `t` to `t + h` under the input `u` held over that interval.
    pub fn advance(&mut self, t: f64, u: f64, h: f64) {
        if self.delay == 0.0 {
            let i = self.discrete(h);
            self.cache[i].1.advance(&mut self.x, u);
            return;
        }
        if self.history.back().is_none_or(|&(_, v)| v != u) {
            self.history.push_back((t, u));
        }
        let end = t + h;
        let mut from = t;
        // Walk the delayed input's pieces that overlap [t, t + h].
        while from < end {
            let value = self.delayed_value(from, h);
            // The history's times increase: binary searches keep a step O(log n) in the
            // number of pending inputs.
            let first_later = self
                .history
                .partition_point(|&(s, _)| s + self.delay <= from + SNAP * h);
            let next_change = self
                .history
                .get(first_later)
                .map_or(f64::INFINITY, |&(s, _)| s + self.delay);
            let to = if next_change >= end - SNAP * h {
                end
            } else {
                next_change
            };
            let i = self.discrete(to - from);
            self.cache[i].1.advance(&mut self.x, value);
            from = to;
        }
        self.prune(end);
    }

    /// The delayed input `u(s - L)` just after `s`.
    fn delayed_value(&self, s: f64, h: f64) -> f64 {
        let past = s - self.delay + SNAP * h;
        match self.history.partition_point(|&(start, _)| start <= past) {
            0 => self.initial_input,
            i => self.history[i - 1].1,
        }
    }

    /// Drops the inputs that can no longer be seen through the delay after `t`.
    fn prune(&mut self, t: f64) {
        let horizon = t - self.delay;
        while self.history.len() >= 2 && self.history[1].0 <= horizon {
            let (_, v) = self.history.pop_front().expect("len >= 2");
            self.initial_input = v;
        }
        if self.history.len() == 1 && self.history[0].0 <= horizon {
            self.initial_input = self.history[0].1;
        }
    }

    /// How many input changes the delay holds now (each one a piece of the delayed input).
    pub fn pending_inputs(&self) -> usize {
        self.history.len()
    }

    /// The input history, for saving and restoring the simulator's whole state.
    pub fn history(&self) -> (f64, Vec<(f64, f64)>) {
        (self.initial_input, self.history.iter().copied().collect())
    }

    pub fn set_history(&mut self, initial_input: f64, history: &[(f64, f64)]) {
        self.initial_input = initial_input;
        self.history = history.iter().copied().collect();
    }

    /// The cache slot holding the discretization for a step `h`, made on a miss.
    ///
    /// The step is first rounded to a multiple of `QUANTUM`, and the matrices are those of
    /// the rounded step, so a sub-step whose length differs in the last bits from one step
    /// to the next (t + L - t_k) maps to the same matrices whether or not they were cached:
    /// the result never depends on the cache's history, and a restored state continues
    /// bit for bit.
    fn discrete(&mut self, h: f64) -> usize {
        let h = (h / QUANTUM).round() * QUANTUM;
        if let Some(i) = self.cache.iter().position(|(dh, _)| *dh == h) {
            return i;
        }
        let d = self.continuous.zoh(h);
        if self.cache.len() < CACHE_SIZE {
            self.cache.push((h, d));
            self.cache.len() - 1
        } else {
            let slot = self.next_slot;
            self.next_slot = (slot + 1) % CACHE_SIZE;
            self.cache[slot] = (h, d);
            slot
        }
    }
}

/// The state at rest under constant input u: `0 = A x + B u`.
fn steady_state(ss: &StateSpace, u: f64) -> Vec<f64> {
    let n = ss.order();
    if n == 0 {
        return Vec::new();
    }
    let b = nalgebra::DVector::from_iterator(n, ss.b.iter().map(|v| -v * u));
    match ss.a.clone().lu().solve(&b) {
        Some(x) => x.iter().copied().collect(),
        None => vec![0.0; n],
    }
}

/// The unit step response sampled every `h` up to `horizon` (y at t = 0, h, 2h, ...).
pub fn step_response(process: &Process, h: f64, horizon: f64) -> Vec<f64> {
    let steps = (horizon / h).round() as usize;
    let mut sim = ProcessSimulator::new(process);
    let mut y = Vec::with_capacity(steps + 1);
    y.push(sim.output());
    for k in 0..steps {
        sim.advance(k as f64 * h, 1.0, h);
        y.push(sim.output());
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::process::{Plant, SoptdModel};

    /// Unit step response of 1/(s+1)^n: 1 - e^-t sum_{k<n} t^k/k!.
    fn p1_step(n: usize, t: f64) -> f64 {
        let mut term = 1.0;
        let mut sum = 0.0;
        for k in 0..n {
            if k > 0 {
                term *= t / k as f64;
            }
            sum += term;
        }
        1.0 - (-t).exp() * sum
    }

    #[test]
    fn p1_n20_step_is_exact() {
        let p = Plant::parse("P1:20").unwrap().process();
        let h = 0.1;
        let y = step_response(&p, h, 60.0);
        for (k, yk) in y.iter().enumerate() {
            let t = k as f64 * h;
            assert!((yk - p1_step(20, t)).abs() < 1e-12, "t={t}: {yk} vs {}", p1_step(20, t));
        }
    }

    /// Unit step response of K e^{-Ls}/((t1 s+1)(t2 s+1)), t1 != t2.
    fn soptd_step(m: &SoptdModel, t: f64) -> f64 {
        let s = t - m.l;
        if s <= 0.0 {
            return 0.0;
        }
        let (a, b) = (m.tau1, m.tau2);
        m.k * (1.0 - (a * (-s / a).exp() - b * (-s / b).exp()) / (a - b))
    }

    #[test]
    fn fractional_delay_is_exact_at_any_step() {
        let m = SoptdModel {
            k: 1.3,
            l: 0.737,
            tau1: 2.0,
            tau2: 0.5,
        };
        let p = Plant::soptd(m).unwrap().process();
        for h in [0.01, 0.1, 0.3, 1.0] {
            let y = step_response(&p, h, 10.0);
            for (k, yk) in y.iter().enumerate() {
                let t = k as f64 * h;
                assert!((yk - soptd_step(&m, t)).abs() < 1e-12, "h={h} t={t}");
            }
        }
    }

    #[test]
    fn variable_steps_and_pulses_with_delay() {
        // A pulse of width 0.35 through a delay of 0.8 with uneven steps, against the
        // superposition of two exact step responses.
        let m = SoptdModel {
            k: 1.0,
            l: 0.8,
            tau1: 1.5,
            tau2: 0.2,
        };
        let p = Plant::soptd(m).unwrap().process();
        let mut sim = ProcessSimulator::new(&p);
        let steps = [0.1, 0.25, 0.05, 0.3, 0.17, 0.4, 0.6, 1.0, 0.33];
        let mut t = 0.0;
        for h in steps {
            let u = if t < 0.35 - 1e-12 { 1.0 } else { 0.0 };
            sim.advance(t, u, h);
            t += h;
            let exact = soptd_step(&m, t) - soptd_step(&m, t - 0.35);
            assert!((sim.output() - exact).abs() < 1e-12, "t={t}");
        }
    }

    #[test]
    fn rest_state_gives_the_dc_output() {
        let p = Plant::parse("P4:0.7").unwrap().process();
        let mut sim = ProcessSimulator::new(&p);
        sim.set_rest(2.0);
        assert!((sim.output() - 2.0).abs() < 1e-12);
        sim.advance(0.0, 2.0, 0.5);
        assert!((sim.output() - 2.0).abs() < 1e-12);
    }
}
