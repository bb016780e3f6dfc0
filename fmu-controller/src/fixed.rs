//! The best fixed controller for a set of operating points: one PID (or FOPID) for all of
//! them, the baseline a scheduled controller has to beat.
//!
//! "Best" is the min-max of the relative cost: the controller minimizes the largest
//! `J_i / J_i*` over the points, `J_i` its eq. 8 cost on point i's full process and `J_i*`
//! that point's own optimum (what a controller tuned for it alone reaches). A plain sum of J
//! would be a sum of numbers of different sizes (ITAE grows with the square of a point's
//! time scale), so the slowest point would choose the controller alone; the ratio weighs
//! every point by what it could have had. A candidate must also meet the supervisor's
//! requirements (stability, gain and phase margin, Ms, on the sampled full process) at
//! every point, the same that a scheduled controller must meet to go into force.
//!
//! The search: the GA from the points' own optima and detuned copies of them, then
//! Nelder-Mead, on the gains as they are (the processes carry their own units; the bounds scale with the
//! smallest |K|, as `settings_for` does for eq. 8).

use crate::fopid::FopidParams;
use crate::ga;
use crate::supervisor::{check_loop_on, LoopCheck, Requirements};
use crate::tuning::{closed_loop, polisher, TuningSettings};
use plant_science::Process;
use serde::Serialize;

/// One operating point as the fixed controller's search sees it.
#[derive(Clone, Debug)]
pub struct FixedPoint {
    /// The full process (in the sign the controller acts on: K > 0).
    pub process: Process,
    /// The horizon of eq. 8 at this point.
    pub horizon: f64,
    /// The point's own optimum's J on the full process, the denominator of the ratio.
    pub j_best: f64,
}

/// The fixed controller and how it does at each point.
#[derive(Clone, Debug, Serialize)]
pub struct FixedController {
    #[serde(flatten)]
    pub params: FopidParams,
    /// The largest `J_i / J_i*` over the points: what the search minimized.
    pub worst_ratio: f64,
    /// Per point: `J_i / J_i*`.
    pub ratios: Vec<f64>,
    /// Per point: the loop check on the full process.
    pub checks: Vec<LoopCheck>,
    /// Every point's check meets the requirements.
    pub meets_requirements: bool,
    pub evaluations: usize,
}

/// A candidate that fails the requirements somewhere costs at least this (plus its worst
/// ratio, so the search still sees which infeasible candidate is nearer).
const INFEASIBLE: f64 = 1e6;

fn evaluate(p: &FopidParams, points: &[FixedPoint], settings: &TuningSettings) -> (Vec<f64>, Vec<LoopCheck>) {
    let ratios = points
        .iter()
        .map(|pt| {
            let j = closed_loop(&pt.process, p, &settings.cost, pt.horizon, None).j;
            if j.is_finite() {
                j / pt.j_best
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let checks = points
        .iter()
        .map(|pt| check_loop_on(p, &pt.process, settings.cost.h))
        .collect();
    (ratios, checks)
}

/// The min-max fixed controller over `points` (see the module docs). `starts` are
/// candidates the GA begins with, e.g. each point's own optimum; `fractional` searches the
/// orders too. Deterministic for a seed.
pub fn best_fixed(
    points: &[FixedPoint],
    starts: &[FopidParams],
    fractional: bool,
    settings: &TuningSettings,
    requirements: &Requirements,
    seed: u64,
) -> FixedController {
    assert!(!points.is_empty(), "a fixed controller needs at least one point");
    let k_min = points
        .iter()
        .map(|p| p.process.dc_gain().abs())
        .fold(f64::INFINITY, f64::min);
    // The tuning bounds hold the gains times K (the normalized cost's search space): a fixed
    // controller's gains may reach them at the point with the smallest gain.
    let mut bounds = settings.bounds(fractional);
    for i in 0..3 {
        bounds.lower[i] /= k_min;
        bounds.upper[i] /= k_min;
    }
    let mut objective = |x: &[f64]| {
        let p = FopidParams::from_slice(x);
        let worst = points
            .iter()
            .map(|pt| closed_loop(&pt.process, &p, &settings.cost, pt.horizon, None).j / pt.j_best)
            .fold(0.0, f64::max);
        if !worst.is_finite() {
            return f64::MAX;
        }
        let feasible = points
            .iter()
            .all(|pt| check_loop_on(&p, &pt.process, settings.cost.h).meets(requirements));
        if feasible {
            worst
        } else {
            INFEASIBLE + worst
        }
    };
    let mut seeds: Vec<Vec<f64>> = starts
        .iter()
        .map(|p| {
            let mut v = p.to_vec();
            if !fractional {
                v.truncate(3);
            }
            bounds.clamp(&mut v);
            v
        })
        .collect();
    // Detuned copies of every start: a point's own optimum is often too aggressive for the
    // point of the largest gain, and half of it a feasible place to begin.
    let detuned: Vec<Vec<f64>> = seeds
        .iter()
        .flat_map(|v| {
            [0.5, 0.25].map(|f| {
                v.iter()
                    .enumerate()
                    .map(|(i, x)| if i < 3 { x * f } else { *x })
                    .collect::<Vec<f64>>()
            })
        })
        .collect();
    seeds.extend(detuned);
    let found = ga::minimize(&mut objective, &bounds, &seeds, &settings.ga, seed);
    let (mut best, mut value, mut evaluations) = (found.best, found.value, found.evaluations);
    if settings.polish {
        let m = polisher(settings.polish_evaluations).minimize(&mut objective, &best, &bounds);
        evaluations += m.evaluations;
        if m.value < value {
            best = m.x;
            value = m.value;
        }
    }
    let params = FopidParams::from_slice(&best);
    let (ratios, checks) = evaluate(&params, points, settings);
    let worst_ratio = ratios.iter().copied().fold(0.0, f64::max);
    debug_assert!(value >= INFEASIBLE || (worst_ratio - value).abs() <= 1e-9 * value.abs());
    FixedController {
        params,
        worst_ratio,
        meets_requirements: checks.iter().all(|c| c.meets(requirements)),
        ratios,
        checks,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tuning::tune;
    use plant_science::{Plant, SoptdModel};

    fn point(model: SoptdModel, settings: &TuningSettings) -> (FixedPoint, FopidParams) {
        let own = tune(&model, false, &[], settings, 3);
        let process = Plant::Soptd(model).process();
        let horizon = settings.cost.horizon(&model);
        let j_best = closed_loop(&process, &own.params, &settings.cost, horizon, None).j;
        (
            FixedPoint {
                process,
                horizon,
                j_best,
            },
            own.params,
        )
    }

    fn quick() -> TuningSettings {
        let mut s = TuningSettings::default();
        s.ga.generations = 30;
        s.polish_evaluations = 600;
        s
    }

    #[test]
    fn one_point_gives_back_its_own_optimum() {
        let s = quick();
        let m = SoptdModel {
            k: 1.0,
            l: 0.5,
            tau1: 2.0,
            tau2: 0.5,
        };
        let (p, own) = point(m, &s);
        let fixed = best_fixed(&[p], &[own], false, &s, &Requirements::default(), 1);
        // The point's own optimum is a start, so the min-max cannot be worse than 1; the
        // requirements may exclude the optimum itself, and then it is the best feasible.
        assert!(fixed.meets_requirements);
        assert!(fixed.worst_ratio >= 1.0 - 1e-9, "{}", fixed.worst_ratio);
        assert!(fixed.worst_ratio < 1.15, "{}", fixed.worst_ratio);
    }

    #[test]
    fn two_points_share_the_loss_and_meet_the_requirements_at_both() {
        // A gain that changes by 6x: one controller cannot be optimal at both, and the
        // min-max balances the two ratios (the worst is no worse than either own optimum
        // used at the other point, and both checks hold).
        let s = quick();
        let slow = SoptdModel {
            k: 4.8,
            l: 8.0,
            tau1: 12.0,
            tau2: 2.0,
        };
        let fast = SoptdModel {
            k: 0.8,
            l: 1.3,
            tau1: 2.5,
            tau2: 1.0,
        };
        let (a, own_a) = point(slow, &s);
        let (b, own_b) = point(fast, &s);
        let points = [a, b];
        let req = Requirements::default();
        let fixed = best_fixed(&points, &[own_a, own_b], false, &s, &req, 1);
        assert!(fixed.meets_requirements, "{:?}", fixed.checks);
        assert!(fixed.checks.iter().all(|c| c.meets(&req)));
        assert!(fixed.ratios.iter().all(|&r| r >= 1.0 - 1e-6), "{:?}", fixed.ratios);
        for own in [own_a, own_b] {
            let (ratios, checks) = evaluate(&own, &points, &s);
            let worst = ratios.iter().copied().fold(0.0, f64::max);
            let feasible = checks.iter().all(|c| c.meets(&req));
            assert!(
                !feasible || fixed.worst_ratio <= worst * (1.0 + 1e-9),
                "{} vs {worst}",
                fixed.worst_ratio
            );
        }
        // Deterministic for its seed.
        let again = best_fixed(&points, &[own_a, own_b], false, &s, &req, 1);
        assert_eq!(again.params, fixed.params);
    }
}
