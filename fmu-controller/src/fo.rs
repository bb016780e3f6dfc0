//! The fractional operator `s^r` for real `r`, discretized for a sample step `h`.
//!
//! `s^r = s^w * s^f` (`split_order`): the integer part `w` is exact (integrators for r < 0,
//! so the integral action is real and the steady-state error zero) or a derivative filtered
//! at the band's top edge (r > 0); the fractional part `|f| < 1` is approximated by
//! Oustaloup's recursive filter (default) or by Grünwald-Letnikov with a short memory.
//!
//! An integral `s^-lambda` with lambda in (0, 2) always has exactly one exact integrator:
//! `s^-1 * s^(1 - lambda)`, a fractional derivative below 1 and a fractional integral above.
//! So the realization is continuous across lambda = 1 (the fractional factor tends to 1 from
//! both sides). Splitting at the floor instead (`s^-2 * s^(2 - lambda)` above 1) made J jump
//! by up to 4 % between lambda = 1 and 1.001: a double integrator times a near-s filter that
//! is poorly approximated below the band.
//!
//! The order may change at run time (the paper's order scheduling). What the operator
//! remembers across a change:
//! - Oustaloup: the discretization is rebuilt for the new order and the state vector is
//!   kept as it is (the filter's poles and zeros move, its states stay), so the output
//!   jumps at the change like the controller's gains do; an integrator that exists in both
//!   the old and the new realization keeps its value, one that is added starts at zero.
//! - Grünwald-Letnikov: the input history is kept and only the weights change.
//!
//! An order within `INTEGER_SNAP` of an integer is that integer. Over the approximation band a
//! fractional part f changes the gain by a factor w^f, below 1e-5 relative for |f| <= 1e-6 —
//! nothing a loop can tell apart — but it would change the realization's structure (s^-1.0000001
//! is s^-2 · s^0.9999999): an RBF that schedules λ = 1 ± 1e-9 would then add and remove an
//! integrator at every switch, with a state that does not carry over.

use nalgebra::Complex;
use plant_science::numerics::lti::{solve_shifted, DiscreteStateSpace, Section, StateSpace};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// How `s^f` (0 < f < 1) is approximated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum Approximation {
    /// Oustaloup's filter of `2N+1` zero-pole pairs over `[w_low, w_high]` rad/s.
    /// `w_high = None` takes `2/h`, the highest a sampled filter can follow: its poles
    /// stay below the Nyquist frequency `pi/h`.
    Oustaloup { n: usize, w_low: f64, w_high: Option<f64> },
    /// Grünwald-Letnikov over the last `memory` seconds (the short-memory principle).
    GrunwaldLetnikov { memory: f64 },
}

impl Default for Approximation {
    fn default() -> Self {
        Approximation::Oustaloup {
            n: 5,
            w_low: 1e-3,
            w_high: None,
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FoError {
    #[error("the sample step must be finite and > 0, got {0}")]
    BadStep(f64),
    #[error("the order must be finite and within [-3, 3], got {0}")]
    BadOrder(f64),
    #[error("invalid approximation: {0}")]
    BadApproximation(String),
}

impl Approximation {
    pub fn validate(&self, h: f64) -> Result<(), FoError> {
        match *self {
            Approximation::Oustaloup { n, w_low, w_high } => {
                let wh = w_high.unwrap_or(2.0 / h);
                if n == 0 || n > 20 {
                    return Err(FoError::BadApproximation(format!(
                        "Oustaloup N must be in 1..=20, got {n}"
                    )));
                }
                if !(w_low > 0.0 && w_low.is_finite() && wh.is_finite() && wh > w_low * 10.0) {
                    return Err(FoError::BadApproximation(format!(
                        "Oustaloup band needs 0 < w_low and w_high >= 10 w_low, got [{w_low}, {wh}]"
                    )));
                }
                Ok(())
            }
            Approximation::GrunwaldLetnikov { memory } => {
                if !(memory.is_finite() && memory >= h) {
                    return Err(FoError::BadApproximation(format!(
                        "Grünwald-Letnikov memory must be >= the step {h}, got {memory}"
                    )));
                }
                Ok(())
            }
        }
    }
}

/// Oustaloup's recursive approximation of `s^r`, `|r| < 1`, with FOMCON's formulas.
#[derive(Clone, Debug, PartialEq)]
pub struct Oustaloup {
    pub gain: f64,
    pub zeros: Vec<f64>,
    pub poles: Vec<f64>,
}

impl Oustaloup {
    pub fn new(r: f64, n: usize, w_low: f64, w_high: f64) -> Self {
        let ratio = w_high / w_low;
        let m = (2 * n + 1) as f64;
        let at = |e: f64| w_low * ratio.powf(e / m);
        let ks = -(n as i64)..=(n as i64);
        let zeros = ks.clone().map(|k| at(k as f64 + n as f64 + (1.0 - r) / 2.0)).collect();
        let poles = ks.map(|k| at(k as f64 + n as f64 + (1.0 + r) / 2.0)).collect();
        Oustaloup {
            gain: w_high.powf(r),
            zeros,
            poles,
        }
    }

    pub fn sections(&self) -> Vec<Section> {
        self.zeros
            .iter()
            .zip(&self.poles)
            .map(|(&z, &p)| Section::zero_pole(z, p))
            .collect()
    }

    pub fn frequency_response(&self, w: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w);
        self.zeros
            .iter()
            .zip(&self.poles)
            .map(|(z, p)| (s + z) / (s + p))
            .product::<Complex<f64>>()
            * self.gain
    }
}

/// The continuous realization of `s^r` under an Oustaloup approximation.
pub fn oustaloup_realization(r: f64, n: usize, w_low: f64, w_high: f64) -> StateSpace {
    let (whole, frac) = split_order(r);
    let mut sections = Vec::new();
    let mut gain = 1.0;
    if frac != 0.0 {
        let o = Oustaloup::new(frac, n, w_low, w_high);
        gain = o.gain;
        sections.extend(o.sections());
    }
    for _ in 0..whole.unsigned_abs() {
        sections.push(if whole < 0 {
            Section::integrator()
        } else {
            Section::filtered_derivative(w_high)
        });
    }
    StateSpace::cascade(&sections, gain)
}

/// `r = whole + frac` with `|frac| < 1`: an integer order is itself; a negative order keeps
/// at least one exact integrator and takes `frac` in (-1, 1) (`-1.3 = -1 - 0.3`,
/// `-0.7 = -1 + 0.3`, `-2.5 = -2 - 0.5`); a positive one splits at the floor (`1.3 = 1 + 0.3`).
pub fn split_order(r: f64) -> (i32, f64) {
    if r == r.round() {
        (r as i32, 0.0)
    } else if r < 0.0 {
        let integrators = ((-r).ceil() - 1.0).max(1.0);
        (-(integrators as i32), r + integrators)
    } else {
        (r.floor() as i32, r - r.floor())
    }
}

/// Which sections a change of order at run time (`set_order_at`) starts at rest for the
/// input now; the others keep their states as `set_order` documents.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Settle {
    /// Only when the realization's structure changes (a fractional part appears or
    /// vanishes, the integer part changes: an order snapping to or from a whole number):
    /// the sections the old state cannot be carried to. Zero is rest only for an input that
    /// was 0: a derivative started at zero under e != 0 sees a step of e at its next sample
    /// (a bumpless change of mu from 0.47 to 1 kicked u by -12 one sample after the match).
    /// For an order that moves a little every sample (scheduled on w), which keeps its
    /// memory.
    StructureChange,
    /// At every change: after a jump of the order (a new model). The states `set_order`
    /// keeps belong to the old poles and zeros; under the new ones they are no rest at all
    /// but a transient that decays as slowly as the lowest section (mu from 0.44 to 0.87
    /// under e = 12: the derivative read -312 and took minutes to decay, the bumpless match
    /// carried it into the integral). The derivative's memory of how e moved is lost, which
    /// is what a jump of its order means.
    AnyChange,
}

/// `s^r` for one sample step, ready to be stepped.
#[derive(Clone, Debug, PartialEq)]
pub struct FractionalOperator {
    order: f64,
    h: f64,
    approximation: Approximation,
    kind: Kind,
    memo: Memo,
}

/// Oustaloup discretizations built before, by order: a new order costs a matrix exponential
/// (about 20 µs at N = 5), and an order scheduled before (as w moves back and forth over the
/// controller's grid) is taken from here, bit for bit what building it gives. Not state:
/// equal operators may remember different ones.
#[derive(Clone, Debug, Default)]
struct Memo(Vec<(f64, DiscreteStateSpace)>);

/// The most orders an operator remembers (the controller's grid of w has 128 nodes).
const MEMO_SIZE: usize = 160;

impl PartialEq for Memo {
    fn eq(&self, _: &Memo) -> bool {
        true
    }
}

impl Memo {
    /// The discretization of `order`, out of the memo.
    fn take(&mut self, order: f64) -> Option<DiscreteStateSpace> {
        let i = self.0.iter().position(|(o, _)| *o == order)?;
        Some(self.0.swap_remove(i).1)
    }

    /// Remembers a copy of a discretization (unless its order is remembered already).
    fn put(&mut self, order: f64, discrete: &DiscreteStateSpace) {
        if !self.0.iter().any(|(o, _)| *o == order) {
            self.keep(order, discrete.clone());
        }
    }

    /// Remembers a discretization, forgetting one when full.
    fn keep(&mut self, order: f64, discrete: DiscreteStateSpace) {
        if self.0.len() >= MEMO_SIZE {
            self.0.swap_remove(0);
        }
        self.0.push((order, discrete));
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Oustaloup {
        discrete: DiscreteStateSpace,
        x: Vec<f64>,
    },
    GrunwaldLetnikov {
        /// Weights of the fractional part (or of the whole order for r >= 0).
        weights: Vec<f64>,
        scale: f64,
        /// Input samples, newest first, at most `weights.len()`.
        history: VecDeque<f64>,
        /// Exact integrators after the GL part for r < 0 (one or more).
        integrators: Vec<f64>,
    },
}

impl FractionalOperator {
    pub fn new(order: f64, approximation: Approximation, h: f64) -> Result<Self, FoError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(FoError::BadStep(h));
        }
        approximation.validate(h)?;
        let order = check_order(order)?;
        let kind = build(order, &approximation, h, None);
        Ok(FractionalOperator {
            order,
            h,
            approximation,
            kind,
            memo: Memo::default(),
        })
    }

    pub fn order(&self) -> f64 {
        self.order
    }

    /// Changes the order, keeping the operator's memory as the module documents.
    pub fn set_order(&mut self, order: f64) -> Result<(), FoError> {
        let order = check_order(order)?;
        if order == self.order {
            return Ok(());
        }
        if let (Approximation::Oustaloup { n, .. }, Kind::Oustaloup { discrete, x }) =
            (self.approximation, &mut self.kind)
        {
            if let Some(mut known) = self.memo.take(order) {
                let mut carried = vec![0.0; known.order()];
                carry_oustaloup_state(self.order, x, order, &mut carried, n);
                // The one in force goes into the memo, the remembered one into force: moved,
                // not copied.
                std::mem::swap(discrete, &mut known);
                *x = carried;
                self.memo.keep(self.order, known);
                self.order = order;
                return Ok(());
            }
            self.memo.put(self.order, discrete);
        }
        {
            let old = std::mem::replace(
                &mut self.kind,
                Kind::Oustaloup {
                    discrete: StateSpace::cascade(&[], 1.0).zoh(self.h),
                    x: vec![],
                },
            );
            self.kind = build(order, &self.approximation, self.h, Some((self.order, old)));
            self.order = order;
        }
        Ok(())
    }

    /// `set_order` for an operator whose input is `v` now, with the sections put at rest for
    /// `v` as `settle` says (see `Settle`).
    pub fn set_order_at(&mut self, order: f64, v: f64, settle: Settle) -> Result<(), FoError> {
        let order = check_order(order)?;
        if order == self.order {
            return Ok(());
        }
        let (old, new) = (split_order(self.order), split_order(order));
        let structure_changed = (old.1 != 0.0) != (new.1 != 0.0) || old.0 != new.0;
        self.set_order(order)?;
        if structure_changed || settle == Settle::AnyChange {
            self.settle(v);
        }
        Ok(())
    }

    /// Puts the sections that have a rest for a held input at that rest for `v`: every
    /// section of a derivative, the fractional sections of an integral (its integrators,
    /// after them, keep their state: they hold the integral). The Grünwald-Letnikov form
    /// keeps its input history, which is the rest it has.
    fn settle(&mut self, v: f64) {
        let fractional = split_order(self.order).1 != 0.0;
        let (Approximation::Oustaloup { n, .. }, Kind::Oustaloup { discrete, x }) =
            (self.approximation, &mut self.kind)
        else {
            return;
        };
        let k = if self.order >= 0.0 {
            x.len()
        } else if fractional {
            (2 * n + 1).min(x.len())
        } else {
            0
        };
        if k == 0 {
            return;
        }
        let gamma = discrete.gamma();
        // (I - Phi) x = Gamma v by forward substitution: the leading sections do not read
        // the integrators after them, so a singular integrator row leaves them exact.
        let rest = solve_shifted(x.len(), discrete.phi(), Complex::new(1.0, 0.0), |i| {
            Complex::new(gamma[i] * v, 0.0)
        });
        for (xi, r) in x.iter_mut().zip(&rest).take(k) {
            if r.re.is_finite() {
                *xi = r.re;
            }
        }
    }

    /// The output at the current sample for the input `v` (the state is not changed).
    #[inline]
    pub fn output(&self, v: f64) -> f64 {
        match &self.kind {
            Kind::Oustaloup { discrete, x } => discrete.output(x, v),
            Kind::GrunwaldLetnikov {
                weights,
                scale,
                history,
                integrators,
            } => {
                if let Some(last) = integrators.last() {
                    *last
                } else {
                    scale * gl_sum(weights, v, history)
                }
            }
        }
    }

    /// Advances the state over one sample with the input `v` held.
    #[inline]
    pub fn advance(&mut self, v: f64) {
        let h = self.h;
        match &mut self.kind {
            Kind::Oustaloup { discrete, x } => discrete.advance(x, v),
            Kind::GrunwaldLetnikov {
                weights,
                scale,
                history,
                integrators,
            } => {
                if !integrators.is_empty() {
                    // Exact ZOH of a chain of integrators under the held GL output g.
                    let g = *scale * gl_sum(weights, v, history);
                    let old = integrators.clone();
                    for (i, xi) in integrators.iter_mut().enumerate() {
                        // x_i(t+h) = sum_{j<=i} x_j h^(i-j)/(i-j)! + g h^(i+1)/(i+1)!
                        let mut acc = 0.0;
                        let mut c = 1.0;
                        for (m, xj) in old[..=i].iter().rev().enumerate() {
                            acc += xj * c;
                            c *= h / (m + 1) as f64;
                        }
                        *xi = acc + g * c;
                    }
                }
                if weights.len() > 1 {
                    if history.len() + 1 >= weights.len() {
                        history.pop_back();
                    }
                    history.push_front(v);
                }
            }
        }
    }

    /// `output` then `advance`: one sample of the operator.
    #[inline]
    pub fn step(&mut self, v: f64) -> f64 {
        let y = self.output(v);
        self.advance(v);
        y
    }

    /// Moves the output by `delta` through the last integrator, the only state whose change
    /// needs no other to follow. False (nothing changed) when the order has no integrator.
    pub fn shift_output(&mut self, delta: f64) -> bool {
        if split_order(self.order).0 >= 0 {
            return false;
        }
        match &mut self.kind {
            Kind::Oustaloup { discrete, x } => {
                let c = discrete.output_row().last().copied().unwrap_or(0.0);
                if c == 0.0 {
                    return false;
                }
                if let Some(last) = x.last_mut() {
                    *last += delta / c;
                }
            }
            Kind::GrunwaldLetnikov { integrators, .. } => {
                if let Some(last) = integrators.last_mut() {
                    *last += delta;
                }
            }
        }
        true
    }

    /// The operator's transfer function at a complex `z`, exactly as `output`/`advance`
    /// realize it (the discrete system, not the ideal `s^r`): what the loop check uses.
    pub fn response(&self, z: Complex<f64>) -> Complex<f64> {
        match &self.kind {
            Kind::Oustaloup { discrete, .. } => discrete.response(z),
            Kind::GrunwaldLetnikov {
                weights,
                scale,
                integrators,
                ..
            } => {
                // g = scale sum_j w_j z^-j v; then the integrator chain of `advance`:
                // (z - 1) X_i = sum_{j<i} c_{i-j} X_j + c_{i+1} g, c_m = h^m / m!.
                let zi = z.inv();
                let mut g = Complex::new(0.0, 0.0);
                let mut power = Complex::new(1.0, 0.0);
                for w in weights {
                    g += power * *w;
                    power *= zi;
                }
                g *= *scale;
                if integrators.is_empty() {
                    return g;
                }
                let h = self.h;
                let coefficient = |m: usize| (1..=m).fold(1.0, |acc, k| acc * h / k as f64);
                let mut x: Vec<Complex<f64>> = Vec::with_capacity(integrators.len());
                for i in 0..integrators.len() {
                    let mut acc = g * coefficient(i + 1);
                    for (j, xj) in x.iter().enumerate() {
                        acc += xj * coefficient(i - j);
                    }
                    x.push(acc / (z - 1.0));
                }
                *x.last().expect("non-empty")
            }
        }
    }

    /// Back to rest: zero state, empty history.
    pub fn reset(&mut self) {
        match &mut self.kind {
            Kind::Oustaloup { x, .. } => x.iter_mut().for_each(|v| *v = 0.0),
            Kind::GrunwaldLetnikov {
                history, integrators, ..
            } => {
                history.clear();
                integrators.iter_mut().for_each(|v| *v = 0.0);
            }
        }
    }

    /// The whole memory, flattened (for FMU state save/restore).
    pub fn memory(&self) -> Vec<f64> {
        match &self.kind {
            Kind::Oustaloup { x, .. } => x.clone(),
            Kind::GrunwaldLetnikov {
                history, integrators, ..
            } => {
                let mut m = integrators.clone();
                m.extend(history.iter());
                m
            }
        }
    }

    /// Restores what `memory` returned for the same order and approximation.
    pub fn set_memory(&mut self, m: &[f64]) -> Result<(), FoError> {
        match &mut self.kind {
            Kind::Oustaloup { x, .. } => {
                if m.len() != x.len() {
                    return Err(FoError::BadApproximation("state size mismatch".into()));
                }
                x.copy_from_slice(m);
            }
            Kind::GrunwaldLetnikov {
                history,
                integrators,
                weights,
                ..
            } => {
                let k = integrators.len();
                if m.len() < k || m.len() - k > weights.len().saturating_sub(1) {
                    return Err(FoError::BadApproximation("state size mismatch".into()));
                }
                integrators.copy_from_slice(&m[..k]);
                *history = m[k..].iter().copied().collect();
            }
        }
        Ok(())
    }
}

/// The Grünwald-Letnikov memory holds at most this many samples (160 kB of weights): below
/// a step of `memory / MAX_GL_SAMPLES` the memory is shorter than `memory` seconds.
pub const MAX_GL_SAMPLES: usize = 20_000;

/// Orders closer than this to an integer are implemented as the integer (see the module docs).
pub const INTEGER_SNAP: f64 = 1e-6;

/// `order`, or the integer within `INTEGER_SNAP` of it: the order the operator realizes.
pub fn snap_order(order: f64) -> f64 {
    let nearest = order.round();
    if (order - nearest).abs() <= INTEGER_SNAP {
        nearest
    } else {
        order
    }
}

/// The largest |order| an operator realizes.
pub const MAX_ORDER: f64 = 3.0;

fn check_order(order: f64) -> Result<f64, FoError> {
    if order.is_finite() && (-MAX_ORDER..=MAX_ORDER).contains(&order) {
        Ok(snap_order(order))
    } else {
        Err(FoError::BadOrder(order))
    }
}

fn gl_sum(weights: &[f64], v: f64, history: &VecDeque<f64>) -> f64 {
    weights[0] * v + weights[1..].iter().zip(history).map(|(w, x)| w * x).sum::<f64>()
}

/// Grünwald-Letnikov binomial weights `w_j = (-1)^j C(r, j)`, j = 0..count.
pub fn gl_weights(r: f64, count: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(count);
    let mut c = 1.0;
    for j in 0..count {
        if j > 0 {
            c *= 1.0 - (r + 1.0) / j as f64;
        }
        w.push(c);
    }
    w
}

fn build(order: f64, approximation: &Approximation, h: f64, previous: Option<(f64, Kind)>) -> Kind {
    match *approximation {
        Approximation::Oustaloup { n, w_low, w_high } => {
            let wh = w_high.unwrap_or(2.0 / h);
            let discrete = oustaloup_realization(order, n, w_low, wh).zoh(h);
            let mut x = vec![0.0; discrete.order()];
            if let Some((old_order, Kind::Oustaloup { x: old_x, .. })) = previous {
                carry_oustaloup_state(old_order, &old_x, order, &mut x, n);
            }
            Kind::Oustaloup { discrete, x }
        }
        Approximation::GrunwaldLetnikov { memory } => {
            // Capped by a sample count, not by memory / h: a tiny step must not allocate
            // without bound (an allocation failure aborts the host, catch_unwind cannot help).
            let count = ((memory / h).round().min(MAX_GL_SAMPLES as f64) as usize).max(1) + 1;
            let (r, k) = if order < 0.0 {
                let (whole, frac) = split_order(order);
                (frac, whole.unsigned_abs() as usize)
            } else {
                (order, 0)
            };
            let weights = if r == 0.0 { vec![1.0] } else { gl_weights(r, count) };
            let mut history = VecDeque::new();
            let mut integrators = vec![0.0; k];
            if let Some((
                _,
                Kind::GrunwaldLetnikov {
                    history: old_h,
                    integrators: old_i,
                    ..
                },
            )) = previous
            {
                history = old_h;
                history.truncate(weights.len().saturating_sub(1));
                for (new, old) in integrators.iter_mut().zip(old_i) {
                    *new = old;
                }
            }
            Kind::GrunwaldLetnikov {
                weights,
                scale: h.powf(-r),
                history,
                integrators,
            }
        }
    }
}

/// Maps the old state onto the new realization: the Oustaloup sections (first 2N+1 states
/// when the fractional part is non-zero) and the integer sections after them.
fn carry_oustaloup_state(old_order: f64, old: &[f64], order: f64, new: &mut [f64], n: usize) {
    let parts = |r: f64, len: usize| {
        let frac_len = if split_order(r).1 != 0.0 { 2 * n + 1 } else { 0 };
        (frac_len, len - frac_len)
    };
    let (of, oi) = parts(old_order, old.len());
    let (nf, ni) = parts(order, new.len());
    if of == nf {
        new[..nf].copy_from_slice(&old[..of]);
    }
    if split_order(old_order).0.signum() == split_order(order).0.signum() {
        let k = oi.min(ni);
        new[nf..nf + k].copy_from_slice(&old[of..of + k]);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_remembered_order_is_bit_for_bit_a_built_one_and_keeps_the_state_semantics() {
        let h = 0.05;
        let a = Approximation::default();
        let mut op = FractionalOperator::new(0.5, a, h).unwrap();
        let mut plain = FractionalOperator::new(0.5, a, h).unwrap();
        for k in 0..400 {
            let v = (k as f64 * 0.1).sin();
            // Orders that come back: from the second round on, op takes them from its memo.
            let order = [0.5, 0.7, 0.62][(k / 40) % 3];
            op.set_order(order).unwrap();
            plain.memo = Memo::default();
            plain.set_order(order).unwrap();
            assert_eq!(op.output(v).to_bits(), plain.output(v).to_bits(), "sample {k}");
            op.advance(v);
            plain.advance(v);
        }
        assert!(op.memo.0.len() >= 2);
    }

    use super::*;
    use std::f64::consts::PI;

    fn db(z: Complex<f64>) -> f64 {
        20.0 * z.norm().log10()
    }

    #[test]
    fn oustaloup_bode_inside_the_band() {
        let (wb, wh) = (1e-3, 1e2);
        for r in [-0.9, -0.5, -0.2, 0.1, 0.3, 0.5, 0.7, 0.95] {
            let o = Oustaloup::new(r, 5, wb, wh);
            for i in 0..=100 {
                let w = (1e-1f64).ln() + ((1.0f64).ln() - (1e-1f64).ln()) * i as f64 / 100.0;
                let w = w.exp();
                let got = o.frequency_response(w);
                let mag_err = (db(got) - 20.0 * r * w.log10()).abs();
                let phase_err = (got.arg() - r * PI / 2.0).abs().to_degrees();
                assert!(mag_err < 0.1, "r={r} w={w}: {mag_err} dB");
                assert!(phase_err < 1.0, "r={r} w={w}: {phase_err} deg");
            }
        }
    }

    #[test]
    fn realization_matches_oustaloup_and_integer_parts() {
        let (wb, wh) = (1e-3, 1e2);
        for r in [-2.5, -1.6, -1.0, -0.4, 0.0, 0.6, 1.0, 1.3] {
            let ss = oustaloup_realization(r, 5, wb, wh);
            let (whole, frac) = split_order(r);
            let o = Oustaloup::new(frac, 5, wb, wh);
            let w: f64 = 0.37;
            let s = Complex::new(0.0, w);
            let mut expected = if frac != 0.0 {
                o.frequency_response(w)
            } else {
                Complex::new(1.0, 0.0)
            };
            for _ in 0..whole.unsigned_abs() {
                expected *= if r < 0.0 { 1.0 / s } else { s * wh / (s + wh) };
            }
            let n = ss.order();
            let m = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                (if i == j { s } else { Complex::new(0.0, 0.0) }) - Complex::new(ss.a[(i, j)], 0.0)
            });
            let b = nalgebra::DVector::from_iterator(n, ss.b.iter().map(|&v| Complex::new(v, 0.0)));
            let got = if n == 0 {
                Complex::new(ss.d, 0.0)
            } else {
                let x = m.lu().solve(&b).unwrap();
                ss.c.iter().zip(x.iter()).map(|(c, xi)| xi * *c).sum::<Complex<f64>>() + ss.d
            };
            assert!((got - expected).norm() < 1e-9 * expected.norm(), "r={r}");
        }
    }

    /// Unit step response of 1/(s^0.5 + 1): 1 - e^t erfc(sqrt t).
    const MITTAG_LEFFLER: [(f64, f64); 4] = [
        (0.5, 0.476843416269753),
        (1.0, 0.572416423844193),
        (2.0, 0.663795997553659),
        (5.0, 0.767673705623535),
    ];

    fn loop_step(approx: Approximation, h: f64) -> Vec<(f64, f64)> {
        // y = s^-0.5 (1 - y): unity feedback around s^-0.5, which has no feedthrough.
        let mut op = FractionalOperator::new(-0.5, approx, h).unwrap();
        assert_eq!(op.output(123.0), op.output(0.0), "s^-0.5 must not feed through");
        let mut out = Vec::new();
        let steps = (5.0 / h).round() as usize;
        for k in 0..=steps {
            let t = k as f64 * h;
            let y = op.output(0.0);
            if MITTAG_LEFFLER.iter().any(|(tt, _)| (tt - t).abs() < h / 2.0) {
                out.push((t, y));
            }
            op.advance(1.0 - y);
        }
        out
    }

    #[test]
    fn step_of_half_order_loop_oustaloup() {
        for (t, y) in loop_step(Approximation::default(), 0.01) {
            let exact = MITTAG_LEFFLER.iter().find(|(tt, _)| (tt - t).abs() < 1e-9).unwrap().1;
            assert!((y - exact).abs() < 1e-2, "t={t}: {y} vs {exact}");
        }
    }

    #[test]
    fn step_of_half_order_loop_grunwald_letnikov() {
        for (t, y) in loop_step(Approximation::GrunwaldLetnikov { memory: 10.0 }, 0.01) {
            let exact = MITTAG_LEFFLER.iter().find(|(tt, _)| (tt - t).abs() < 1e-9).unwrap().1;
            assert!((y - exact).abs() < 1e-2, "t={t}: {y} vs {exact}");
        }
    }

    /// D^0.5 of the ramp t, sampled every h and held, at t = 1: `(left, right)`, the
    /// output with the held input of the last interval (1 - h) and with the new sample 1.
    fn half_derivative_of_ramp(approx: Approximation, h: f64) -> (f64, f64) {
        let mut op = FractionalOperator::new(0.5, approx, h).unwrap();
        let steps = (1.0 / h).round() as usize;
        for k in 0..steps {
            op.advance(k as f64 * h);
        }
        (op.output(1.0 - h), op.output(1.0))
    }

    #[test]
    fn half_derivative_of_t_at_one() {
        let exact = 2.0 / PI.sqrt();
        let close = |v: f64| (v / exact - 1.0).abs() < 0.01;
        // The biproper Oustaloup filter sees a staircase: at each jump its output moves by
        // D (v_k - v_{k-1}) = sqrt(2/h) h, so the sample itself converges like sqrt(h).
        let (_, right) = half_derivative_of_ramp(Approximation::default(), 1e-4);
        assert!(close(right), "Oustaloup h=1e-4: {right}");
        // At the controller's step the mean of the two limits (the staircase's centre) is
        // within 1%; the limits alone are not (about -6% and +7% at h = 0.01).
        let (left, right) = half_derivative_of_ramp(Approximation::default(), 0.01);
        assert!(close(0.5 * (left + right)), "Oustaloup h=0.01: {left} {right}");
        let (_, gl) = half_derivative_of_ramp(Approximation::GrunwaldLetnikov { memory: 2.0 }, 0.001);
        assert!(close(gl), "GL {gl}");
    }

    #[test]
    fn integer_orders_are_exact() {
        // s^-1 of a unit step sampled: output h*k; s^-2: (h k)^2 / 2.
        for approx in [
            Approximation::default(),
            Approximation::GrunwaldLetnikov { memory: 1.0 },
        ] {
            let h = 0.1;
            let mut i1 = FractionalOperator::new(-1.0, approx, h).unwrap();
            let mut i2 = FractionalOperator::new(-2.0, approx, h).unwrap();
            for k in 0..50 {
                let t = k as f64 * h;
                assert!((i1.step(1.0) - t).abs() < 1e-10, "{approx:?}");
                assert!((i2.step(1.0) - t * t / 2.0).abs() < 1e-10, "{approx:?}");
            }
        }
    }

    #[test]
    fn order_change_keeps_integrator_memory() {
        let h = 0.05;
        let mut op = FractionalOperator::new(-1.0, Approximation::default(), h).unwrap();
        for _ in 0..20 {
            op.advance(1.0);
        }
        let before = op.output(0.0);
        op.set_order(-0.8).unwrap();
        op.set_order(-1.0).unwrap();
        // The fractional filter's states were zero and are dropped; the integral stays.
        assert!((op.output(0.0) - before).abs() < 1e-12);
    }

    /// `response` is the z-transform of the operator's own pulse response (|z| > 1, so the
    /// integrators' sums converge), for both approximations, integral and derivative orders.
    #[test]
    fn response_is_the_z_transform_of_the_realization() {
        let h = 0.1;
        let z = Complex::from_polar(1.08, 0.6);
        for approx in [
            Approximation::default(),
            Approximation::GrunwaldLetnikov { memory: 3.0 },
        ] {
            for r in [-2.4, -1.5, -1.0, -0.6, 0.4, 1.0, 1.7] {
                let mut op = FractionalOperator::new(r, approx, h).unwrap();
                let expected = op.response(z);
                let mut sum = Complex::new(0.0, 0.0);
                for k in 0..2500 {
                    let v = if k == 0 { 1.0 } else { 0.0 };
                    sum += op.step(v) * z.powi(-k);
                }
                assert!(
                    (expected - sum).norm() < 1e-8 * sum.norm(),
                    "{approx:?} r={r}: {expected} vs {sum}"
                );
            }
        }
    }

    #[test]
    fn rejects_bad_arguments() {
        assert!(FractionalOperator::new(0.5, Approximation::default(), 0.0).is_err());
        assert!(FractionalOperator::new(f64::NAN, Approximation::default(), 0.1).is_err());
        let bad = Approximation::Oustaloup {
            n: 5,
            w_low: 1.0,
            w_high: Some(2.0),
        };
        assert!(FractionalOperator::new(0.5, bad, 0.1).is_err());
    }
}
