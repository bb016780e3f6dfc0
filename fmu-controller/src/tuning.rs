//! The tuning objective of eq. 8 on a sampled closed loop, and the GA tuning of PID and
//! FOPID controllers on it.
//!
//! The loop, sample k at `t_k = k h`: `e_k = r - y(t_k)`, `u_k = C(e)_k` (the controller's
//! output with direct feedthrough), then the plant advances exactly over `[t_k, t_k + h]`
//! under the held `u_k`. This is what a master does with the two FMUs, so a controller
//! gives in the FMUs the J it was tuned for.
//!
//! `J = sum_k h (w1 t_k |e_k| + w2 u_k^2)` over `k < T/h`: left rectangles, exact for the
//! piecewise-constant u.

use crate::fo::Approximation;
use crate::fopid::{Fopid, FopidParams};
use crate::ga::{self, GaSettings};
use plant_science::numerics::optim::{Bounds, NelderMead};
use plant_science::{Process, ProcessSimulator, SoptdModel};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostSettings {
    /// The controller's sample step, the same as the FMU's communication step.
    pub h: f64,
    /// Horizon `T = horizon_factor * (L + tau1 + tau2)` of the plant's SOPTD model, at
    /// least `min_horizon`, rounded up to whole steps.
    pub horizon_factor: f64,
    pub min_horizon: f64,
    pub w1: f64,
    pub w2: f64,
    pub approximation: Approximation,
    /// Which control penalty: eq. 8's `u^2` (the paper's, the default) or `(K u)^2`.
    #[serde(default, skip_serializing_if = "CostKind::is_paper")]
    pub kind: CostKind,
}

/// The control term of the cost.
///
/// Eq. 8's `w2 u^2` has the unit of u squared: with u in % instead of 0-1 it weighs 10^4
/// times more, so its optimum depends on the unit of u and, for a small process gain K,
/// is a controller that does not control (the steady state alone costs `T / K^2`).
/// `Normalized` penalizes `(K u)^2` instead, the control signal in the unit of the output:
/// scaling u by c scales the optimal gains by exactly 1/c, a negative K gives the same loop
/// with gains of the other sign, and for K = 1 (the test bench) it is eq. 8 itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CostKind {
    /// Eq. 8: `w1 t |e| + w2 u^2`.
    #[default]
    Paper,
    /// `w1 t |e| + w2 (K u)^2`, K the process's DC gain.
    Normalized,
}

impl CostKind {
    pub fn is_paper(&self) -> bool {
        *self == CostKind::Paper
    }
}

impl Default for CostSettings {
    fn default() -> Self {
        CostSettings {
            h: 0.05,
            horizon_factor: 10.0,
            min_horizon: 10.0,
            w1: 1.0,
            w2: 1.0,
            approximation: Approximation::default(),
            kind: CostKind::Paper,
        }
    }
}

impl CostSettings {
    pub fn horizon(&self, model: &SoptdModel) -> f64 {
        let t = (self.horizon_factor * model.residence_time()).max(self.min_horizon);
        (t / self.h).ceil() * self.h
    }

    pub fn steps(&self, horizon: f64) -> usize {
        (horizon / self.h).round() as usize
    }
}

/// Eq. 8 and its parts for one closed-loop run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    #[serde(rename = "J")]
    pub j: f64,
    pub itae: f64,
    /// The integral of the squared control term: `u^2` (eq. 8) or `(K u)^2` (normalized).
    pub isco: f64,
    /// `isco - T / K^2` (eq. 8; `isco - T` normalized): the control effort beyond the
    /// steady state's.
    pub isco_transient: f64,
    /// The loop diverged (|e| > 1e3) before the horizon: J is then the penalty
    /// `1e12 (2 - t_div / T)`, finite and larger the earlier the divergence, so a GA whose
    /// whole population is unstable still has a direction to move in.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub diverged: bool,
}

/// One sample of the loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub t: f64,
    pub r: f64,
    pub y: f64,
    pub u: f64,
    pub e: f64,
}

/// A loop diverged: its error left [-1e3, 1e3].
const DIVERGED: f64 = 1e3;
/// J of a diverged loop is at least this (see `Cost::diverged`).
pub const DIVERGED_COST: f64 = 1e12;

/// Runs the unit-step loop and returns eq. 8; `record` sees every sample.
pub fn closed_loop(
    process: &Process,
    params: &FopidParams,
    settings: &CostSettings,
    horizon: f64,
    mut record: Option<&mut dyn FnMut(Sample)>,
) -> Cost {
    let h = settings.h;
    let steps = settings.steps(horizon);
    let diverged = |k: usize, itae: f64, isco: f64| Cost {
        j: DIVERGED_COST * (2.0 - k as f64 / steps as f64),
        itae,
        isco,
        isco_transient: f64::NAN,
        diverged: true,
    };
    let Ok(mut controller) = Fopid::new(*params, settings.approximation, h) else {
        return diverged(0, 0.0, 0.0);
    };
    let mut plant = ProcessSimulator::new(process);
    // The control penalty's scale: 1 for eq. 8, K for the normalized cost.
    let scale = match settings.kind {
        CostKind::Paper => 1.0,
        CostKind::Normalized => process.dc_gain(),
    };
    let (mut itae, mut isco) = (0.0, 0.0);
    for k in 0..steps {
        let t = k as f64 * h;
        let y = plant.output();
        let e = 1.0 - y;
        if e.is_nan() || e.abs() >= DIVERGED {
            return diverged(k, itae, isco);
        }
        let u = controller.step(e);
        itae += h * t * e.abs();
        isco += h * (scale * u) * (scale * u);
        if let Some(rec) = record.as_mut() {
            rec(Sample { t, r: 1.0, y, u, e });
        }
        plant.advance(t, u, h);
    }
    let k = process.dc_gain();
    Cost {
        j: settings.w1 * itae + settings.w2 * isco,
        itae,
        isco,
        isco_transient: isco - steps as f64 * h * (scale * scale) / (k * k),
        diverged: false,
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuningSettings {
    pub cost: CostSettings,
    /// Bounds of [Kp, Ki, Kd] for both controllers.
    pub gain_bounds: (f64, f64),
    /// Bounds of lambda and mu.
    pub order_bounds: (f64, f64),
    pub ga: GaSettings,
    /// Nelder-Mead from the GA's best; off for a paper-only run.
    pub polish: bool,
    pub polish_evaluations: usize,
}

impl Default for TuningSettings {
    fn default() -> Self {
        TuningSettings {
            cost: CostSettings::default(),
            gain_bounds: (0.0, 20.0),
            order_bounds: (0.0, 2.0),
            ga: GaSettings::default(),
            polish: true,
            polish_evaluations: 3000,
        }
    }
}

impl TuningSettings {
    pub fn bounds(&self, fractional: bool) -> Bounds {
        let (g0, g1) = self.gain_bounds;
        let (o0, o1) = self.order_bounds;
        let mut lower = vec![g0; 3];
        let mut upper = vec![g1; 3];
        if fractional {
            lower.extend([o0, o0]);
            upper.extend([o1, o1]);
        }
        Bounds::new(lower, upper)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TunedController {
    #[serde(flatten)]
    pub params: FopidParams,
    #[serde(flatten)]
    pub cost: Cost,
    /// Eq. 8 of the same controller on the full higher-order process.
    #[serde(rename = "J_full", skip_serializing_if = "Option::is_none", default)]
    pub j_full: Option<f64>,
    pub evaluations: usize,
}

impl TunedController {
    /// The tuned loop diverged on the model it was tuned on, or on the full process (J_full
    /// at the divergence penalty or not finite).
    pub fn diverged(&self) -> bool {
        self.cost.diverged || self.diverged_full()
    }

    /// The loop diverged on the full process: J_full at the divergence penalty or not finite.
    pub fn diverged_full(&self) -> bool {
        self.j_full.is_some_and(|j| !j.is_finite() || j >= DIVERGED_COST)
    }
}

/// Skogestad's SIMC PID for a SOPTD model (tau_c = L, at least a tenth of tau1), in the
/// parallel form of eq. 7, and two detuned copies: stable starts for the GA, whose random
/// individuals are mostly unstable on plants with a long delay.
pub fn simc_seeds(model: &SoptdModel, fractional: bool) -> Vec<Vec<f64>> {
    let tau_c = model.l.max(0.1 * model.tau1);
    let kc = model.tau1 / (model.k * (tau_c + model.l));
    let ti = model.tau1.min(4.0 * (tau_c + model.l));
    let td = model.tau2;
    [1.0, 0.5, 0.25]
        .iter()
        .map(|f| {
            let c = kc * f;
            let mut v = vec![c * (1.0 + td / ti), c / ti, c * td];
            if fractional {
                v.extend([1.0, 1.0]);
            }
            v
        })
        .collect()
}

/// The local search after the GA, and on a full process (`optimize_on_process`) and for the
/// fixed controller (`fixed`): small steps (2 % of each bound's width) from a point already
/// near the optimum.
pub(crate) fn polisher(max_evaluations: usize) -> NelderMead {
    NelderMead {
        max_evaluations,
        tolerance: 1e-10,
        initial_step: 0.02,
    }
}

/// Tunes one controller on `model`: the GA, then (if enabled) Nelder-Mead.
pub fn tune(
    model: &SoptdModel,
    fractional: bool,
    seeds: &[Vec<f64>],
    settings: &TuningSettings,
    seed: u64,
) -> TunedController {
    if settings.cost.kind == CostKind::Normalized && model.k != 1.0 {
        return tune_normalized(model, fractional, seeds, settings, seed);
    }
    let process = plant_science::Plant::Soptd(*model).process();
    let horizon = settings.cost.horizon(model);
    let mut f = |x: &[f64]| closed_loop(&process, &FopidParams::from_slice(x), &settings.cost, horizon, None).j;
    let bounds = settings.bounds(fractional);
    let mut starts = seeds.to_vec();
    starts.extend(simc_seeds(model, fractional));
    let ga = ga::minimize(&mut f, &bounds, &starts, &settings.ga, seed);
    let (mut best, mut evaluations) = (ga.best, ga.evaluations);
    if settings.polish {
        let m = polisher(settings.polish_evaluations).minimize(&mut f, &best, &bounds);
        evaluations += m.evaluations;
        if m.value < ga.value {
            best = m.x;
        }
    }
    let mut params = FopidParams::from_slice(&best);
    // Report the orders the operators realize (an order within 1e-6 of an integer is it).
    params.lambda = crate::fo::snap_order(params.lambda);
    params.mu = crate::fo::snap_order(params.mu);
    TunedController {
        params,
        cost: closed_loop(&process, &params, &settings.cost, horizon, None),
        j_full: None,
        evaluations,
    }
}

/// The normalized cost's optimum for `model` is `1/K` times its optimum for the same model
/// with K = 1 (see `CostKind`): tuned there, so the result does not depend on the unit of u
/// to the last bit of the search, and the gain bounds apply to the gains times K.
fn tune_normalized(
    model: &SoptdModel,
    fractional: bool,
    seeds: &[Vec<f64>],
    settings: &TuningSettings,
    seed: u64,
) -> TunedController {
    let k = model.k;
    let unit = SoptdModel { k: 1.0, ..*model };
    let unit_seeds: Vec<Vec<f64>> = seeds
        .iter()
        .map(|v| {
            v.iter()
                .enumerate()
                .map(|(i, x)| if i < 3 { x * k } else { *x })
                .collect()
        })
        .collect();
    let found = tune(&unit, fractional, &unit_seeds, settings, seed);
    let params = found.params.map_gains(|g| g / k);
    let process = plant_science::Plant::Soptd(*model).process();
    TunedController {
        params,
        cost: closed_loop(&process, &params, &settings.cost, settings.cost.horizon(model), None),
        j_full: None,
        evaluations: found.evaluations,
    }
}

/// The final tracking error of the unit-step loop: `|r - y|` at the horizon's last sample
/// (NaN for a loop that diverged). A loop can have a finite J and still not control (eq. 8
/// with a small K makes "do nothing" cheap), so every designed loop is checked for this too.
pub fn final_error(process: &Process, params: &FopidParams, settings: &CostSettings, horizon: f64) -> f64 {
    closed_loop_tracked(process, params, settings, horizon).1
}

/// `closed_loop` and `final_error` from one run of the loop.
pub fn closed_loop_tracked(
    process: &Process,
    params: &FopidParams,
    settings: &CostSettings,
    horizon: f64,
) -> (Cost, f64) {
    let mut last = f64::NAN;
    let mut record = |s: Sample| last = s.e;
    let c = closed_loop(process, params, settings, horizon, Some(&mut record));
    let e = if c.diverged { f64::NAN } else { last.abs() };
    (c, e)
}

/// The optimum of the cost on `process` itself (a full, higher-order process rather than its
/// SOPTD model) near `starts`: Nelder-Mead from each start, the best kept. The search runs on
/// the gains times K for the normalized cost (times the sign of K for eq. 8), where the
/// tuning bounds apply and the simplex's steps are the same for any unit of u. Used to judge
/// a scheduled controller against the best one for the process it runs on, not against the
/// SOPTD optimum, which sits above it by the reduction's error.
pub fn optimize_on_process(
    process: &Process,
    fractional: bool,
    starts: &[FopidParams],
    settings: &TuningSettings,
    horizon: f64,
    evaluations: usize,
) -> TunedController {
    let k = process.dc_gain();
    let scale = match settings.cost.kind {
        CostKind::Normalized => k,
        CostKind::Paper => k.signum(),
    };
    let from_z = |z: &[f64]| FopidParams::from_slice(z).map_gains(|g| g / scale);
    let mut f = |z: &[f64]| closed_loop(process, &from_z(z), &settings.cost, horizon, None).j;
    let bounds = settings.bounds(fractional);
    let nm = polisher(evaluations);
    let mut best: Option<(Vec<f64>, f64)> = None;
    let mut used = 0;
    for start in starts {
        let mut z = start.map_gains(|g| g * scale).to_vec();
        if !fractional {
            z.truncate(3);
        }
        bounds.clamp(&mut z);
        let m = nm.minimize(&mut f, &z, &bounds);
        used += m.evaluations;
        if best.as_ref().is_none_or(|b| m.value < b.1) {
            best = Some((m.x, m.value));
        }
    }
    let (z, _) = best.expect("at least one start");
    let params = from_z(&z);
    TunedController {
        params,
        cost: closed_loop(process, &params, &settings.cost, horizon, None),
        j_full: None,
        evaluations: used,
    }
}

/// PID first, then the FOPID seeded with the PID optimum (lambda = mu = 1), so the FOPID's
/// J is never above the PID's.
pub fn tune_both(model: &SoptdModel, settings: &TuningSettings, seed: u64) -> (TunedController, TunedController) {
    let pid = tune(model, false, &[], settings, seed);
    let p = pid.params;
    let start = vec![p.kp, p.ki, p.kd, 1.0, 1.0];
    let fopid = tune(model, true, &[start], settings, seed.wrapping_add(1));
    (pid, fopid)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> SoptdModel {
        SoptdModel {
            k: 1.0,
            l: 0.5,
            tau1: 1.2,
            tau2: 0.3,
        }
    }

    #[test]
    fn cost_parts_add_up_and_steady_state_is_reached() {
        let s = CostSettings::default();
        let p = plant_science::Plant::Soptd(model()).process();
        let mut last = None;
        let mut rec = |x: Sample| last = Some(x);
        let c = closed_loop(
            &p,
            &FopidParams::pid(1.0, 0.5, 0.2),
            &s,
            s.horizon(&model()),
            Some(&mut rec),
        );
        assert!((c.j - (c.itae + c.isco)).abs() < 1e-12);
        let last = last.unwrap();
        assert!(last.e.abs() < 1e-3, "{last:?}");
        assert!((last.u - 1.0).abs() < 1e-3);
    }

    #[test]
    fn unstable_loop_costs_infinity() {
        let s = CostSettings::default();
        let p = plant_science::Plant::Soptd(model()).process();
        let c = closed_loop(&p, &FopidParams::pid(20.0, 20.0, 0.0), &s, s.horizon(&model()), None);
        assert!(c.diverged && c.j >= DIVERGED_COST);
    }

    #[test]
    /// `tune_both` seeds the FOPID's GA with the PID optimum, so the FOPID never ends above
    /// it: this checks the seeding is there (without it a 10-generation FOPID run on this
    /// model ends above the PID), and that a seed reproduces the run.
    fn tune_both_seeds_the_fopid_with_the_pid_optimum_and_is_deterministic() {
        let settings = TuningSettings {
            ga: GaSettings {
                generations: 10,
                ..Default::default()
            },
            polish_evaluations: 200,
            ..Default::default()
        };
        let (pid, fopid) = tune_both(&model(), &settings, 3);
        assert!(fopid.cost.j <= pid.cost.j);
        let again = tune_both(&model(), &settings, 3);
        assert_eq!((pid, fopid), again);
    }
}

#[cfg(test)]
mod continuity {
    use super::*;

    /// J as the integral order crosses 1 and the derivative order crosses 1. The old
    /// realization (s^-2 * s^(2 - lambda) above 1) jumped by 1.3-4 % between lambda = 1 and
    /// 1.001; now J changes by O(d) and nothing more across lambda = 1. Across mu = 1 a
    /// small step remains, within the 0.1 % asked (measured 8.6e-5 for P1(3), 7.9e-4 for
    /// P3(10) with its large Kd): below 1, Oustaloup's s^mu tends to w_h (s + w_l)/(s + w_h),
    /// at 1 the derivative is s w_h/(s + w_h); they differ by the zero at w_l = 1e-3 rad/s,
    /// a proportional gain of Kd w_l.
    #[test]
    fn j_is_continuous_across_integer_orders() {
        let s = CostSettings::default();
        let cases = [
            // (model, Kp, Ki, Kd, mu): near the optima of P1(3), P2(0.3) and P3(10).
            (
                SoptdModel {
                    k: 1.0032,
                    l: 0.455,
                    tau1: 1.3201,
                    tau2: 1.3201,
                },
                0.797,
                0.415,
                0.232,
                0.455,
            ),
            (
                SoptdModel {
                    k: 0.9997,
                    l: 0.0944,
                    tau1: 1.0174,
                    tau2: 0.3031,
                },
                0.759,
                0.743,
                0.0,
                1.0,
            ),
            (
                SoptdModel {
                    k: 1.0,
                    l: 0.92,
                    tau1: 10.06,
                    tau2: 10.06,
                },
                1.328,
                0.107,
                1.86,
                0.428,
            ),
        ];
        for (m, kp, ki, kd, mu) in cases {
            let process = plant_science::Plant::Soptd(m).process();
            let horizon = s.horizon(&m);
            let j = |lambda: f64, mu: f64| {
                closed_loop(&process, &FopidParams { kp, ki, kd, lambda, mu }, &s, horizon, None).j
            };
            let (j_lambda, j_mu) = (j(1.0, mu), j(0.99, 1.0));
            for d in [1e-3, 1e-4, 1e-5] {
                // A jump would not shrink with d; a continuous J moves by at most its slope times d
                // (the steepest of these cases, P3(10), moves 0.83 % per 1e-3 of lambda).
                let bound = 10.0 * d;
                for lambda in [1.0 - d, 1.0 + d] {
                    let rel = (j(lambda, mu) / j_lambda - 1.0).abs();
                    assert!(rel <= bound, "{m:?}: lambda {lambda}: J moved {rel:e}");
                }
                for mu in [1.0 - d, 1.0 + d] {
                    let rel = (j(0.99, mu) / j_mu - 1.0).abs();
                    assert!(rel <= bound + 1e-3, "{m:?}: mu {mu}: J moved {rel:e}");
                }
            }
        }
    }
}
