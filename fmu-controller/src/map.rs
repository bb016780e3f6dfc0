//! The generalizing scheduling map: SOPTD model in, PID or FOPID parameters out, built to
//! hold between and beyond the training points (the paper's exact-interpolation network,
//! `rbf`, is kept for reproduction).
//!
//! Why each ingredient (the README's "scheduling map" section has the measurements):
//! - **Gain-normalized targets.** Every test-bench process has DC gain 1, so the K of a
//!   fitted SOPTD is only a fitting artefact (spread 0.6 %); as a network input it became
//!   the most sensitive one. The map learns `Kp K`, `Ki K T`, `Kd K / T` (T = L + tau1 +
//!   tau2, the residence time) and divides by K afterwards: a process with another gain
//!   gets the same loop gain, which is what a gain change calls for.
//! - **Dimensionless inputs.** `ln T` (the time scale, relative to the fixed sample step),
//!   `L / T` (how delay-dominated) and `tau_min / tau_max` (how second-order); tau1 and
//!   tau2 are interchangeable in eq. 2, and this ordering makes the map symmetric in them.
//! - **Logs of the positive gains**, so the map cannot schedule a negative Kp or Ki.
//! - **A regularized fit**: Gaussian units at the training points plus an affine tail, the
//!   Gaussian weights penalized by a ridge; spread and ridge chosen by leave-one-out
//!   cross-validation on J (`tools::pipeline`), not on parameter error.
//! - **Weighted targets where an order does not matter**: where `Kd K / T` is near 0, mu has
//!   no effect on the loop and the GA's mu is arbitrary; each mu target is weighted by
//!   `d / (d + 0.01)` with `d = Kd K / T`, so those points leave mu to their neighbours.
//! - **A validity domain**: the normalized inputs within `domain_radius` of a training
//!   point. Outside it the supervisor does not trust the map (see `schedule`).

use crate::fopid::FopidParams;
use nalgebra::{DMatrix, DVector};
use plant_science::SoptdModel;
use serde::{Deserialize, Serialize};

/// Number of map inputs (features).
pub const FEATURES: usize = 3;
pub const FEATURE_NAMES: [&str; FEATURES] = ["ln(L + tau1 + tau2)", "L / (L + tau1 + tau2)", "tau_min / tau_max"];

/// Where `Kd K / T` is this small, mu hardly matters: the mu target's weight is
/// `d / (d + MU_WEIGHT_SCALE)`.
pub const MU_WEIGHT_SCALE: f64 = 0.01;

/// The lowest normalized gain a log target takes (Kp = 0 would have no logarithm).
const LOG_FLOOR: f64 = 1e-4;

/// The dimensionless description of a SOPTD model, or None when the model cannot be
/// scheduled (K <= 0, negative or non-finite parameters, no time scale).
pub fn features(m: &SoptdModel) -> Option<[f64; FEATURES]> {
    let values = [m.k, m.l, m.tau1, m.tau2];
    if values.iter().any(|v| !v.is_finite()) || m.k <= 0.0 || m.l < 0.0 || m.tau1 < 0.0 || m.tau2 < 0.0 {
        return None;
    }
    let t = m.residence_time();
    if t <= 0.0 {
        return None;
    }
    let (hi, lo) = (m.tau1.max(m.tau2), m.tau1.min(m.tau2));
    let ratio = if hi > 0.0 { lo / hi } else { 0.0 };
    Some([t.ln(), m.l / t, ratio])
}

/// Controller parameters to the map's targets for the model `m`.
pub fn targets(p: &FopidParams, m: &SoptdModel, fractional: bool) -> Vec<f64> {
    let t = m.residence_time();
    let mut y = vec![
        (p.kp * m.k).max(LOG_FLOOR).ln(),
        (p.ki * m.k * t).max(LOG_FLOOR).ln(),
        p.kd * m.k / t,
    ];
    if fractional {
        y.extend([p.lambda, p.mu]);
    }
    y
}

/// The map's outputs back to controller parameters for the model `m`.
pub fn params_from_targets(y: &[f64], m: &SoptdModel) -> FopidParams {
    let t = m.residence_time();
    let kp = y[0].exp() / m.k;
    let ki = y[1].exp() / (m.k * t);
    let kd = (y[2] * t / m.k).max(0.0);
    if y.len() == 5 {
        FopidParams {
            kp,
            ki,
            kd,
            lambda: y[3].clamp(0.0, 2.0),
            mu: y[4].clamp(0.0, 2.0),
        }
    } else {
        FopidParams::pid(kp, ki, kd)
    }
}

/// The weight of each target of one training point (mu's weight falls where Kd ~ 0).
pub fn target_weights(y: &[f64]) -> Vec<f64> {
    let mut w = vec![1.0; y.len()];
    if y.len() == 5 {
        let d = y[2].max(0.0);
        w[4] = d / (d + MU_WEIGHT_SCALE);
    }
    w
}

/// The fitted map (`data/schedule.json` holds one for the PID and one for the FOPID).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScheduleMap {
    pub fractional: bool,
    /// Inputs are normalized as `(feature - mean) / scale` (training set's mean and sd).
    pub mean: [f64; FEATURES],
    pub scale: [f64; FEATURES],
    /// Spread of the Gaussian units in normalized units, and the ridge on their weights.
    pub spread: f64,
    pub ridge: f64,
    /// Normalized training points: the units' centres.
    pub centers: Vec<[f64; FEATURES]>,
    /// `weights[j][i]`: unit i to output j.
    pub weights: Vec<Vec<f64>>,
    /// `affine[j] = [c, a_1, a_2, a_3]`: output j's `c + a . z`.
    pub affine: Vec<[f64; FEATURES + 1]>,
    /// An input is in the domain when its normalized distance to the nearest centre is at
    /// most this.
    pub domain_radius: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MapError {
    #[error("the training set needs at least {0} points with a valid SOPTD model, got {1}")]
    TooFewPoints(usize, usize),
    #[error("training point {0}: the SOPTD model cannot be scheduled (K <= 0, a negative or non-finite parameter)")]
    BadModel(usize),
    #[error("the map's linear system is singular (spread {0}, ridge {1})")]
    Singular(f64, f64),
}

/// What the map says for one model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapOutput {
    pub params: FopidParams,
    /// Normalized distance to the nearest training point.
    pub distance: f64,
    pub in_domain: bool,
}

impl ScheduleMap {
    /// Fits the map to the tuned controllers `params` of the models `models`.
    pub fn train(
        models: &[SoptdModel],
        params: &[FopidParams],
        fractional: bool,
        spread: f64,
        ridge: f64,
    ) -> Result<Self, MapError> {
        let n = models.len();
        let min_points = FEATURES + 2;
        if n < min_points || params.len() != n {
            return Err(MapError::TooFewPoints(min_points, n.min(params.len())));
        }
        let x: Vec<[f64; FEATURES]> = models
            .iter()
            .enumerate()
            .map(|(i, m)| features(m).ok_or(MapError::BadModel(i)))
            .collect::<Result<_, _>>()?;
        let mut mean = [0.0; FEATURES];
        let mut scale = [1.0; FEATURES];
        for d in 0..FEATURES {
            let mu = x.iter().map(|v| v[d]).sum::<f64>() / n as f64;
            let var = x.iter().map(|v| (v[d] - mu).powi(2)).sum::<f64>() / n as f64;
            mean[d] = mu;
            scale[d] = if var.sqrt() > 1e-9 { var.sqrt() } else { 1.0 };
        }
        let centers: Vec<[f64; FEATURES]> = x.iter().map(|v| normalize(v, &mean, &scale)).collect();
        let y: Vec<Vec<f64>> = models
            .iter()
            .zip(params)
            .map(|(m, p)| targets(p, m, fractional))
            .collect();
        let outputs = y[0].len();
        // [Gaussians | 1 | z]: the design matrix.
        let cols = n + FEATURES + 1;
        let a = DMatrix::from_fn(n, cols, |r, c| basis(&centers[r], &centers, spread, c));
        let mut weights = Vec::with_capacity(outputs);
        let mut affine = Vec::with_capacity(outputs);
        for j in 0..outputs {
            let w: Vec<f64> = y.iter().map(|t| target_weights(t)[j]).collect();
            let mut normal = DMatrix::zeros(cols, cols);
            let mut rhs = DVector::zeros(cols);
            for r in 0..n {
                let row = a.row(r);
                normal += w[r] * row.transpose() * row;
                rhs += w[r] * y[r][j] * row.transpose();
            }
            for c in 0..cols {
                // The ridge on the Gaussian weights; a trace of it on the affine part keeps
                // the system definite when few points carry weight.
                normal[(c, c)] += if c < n { ridge } else { 1e-10 };
            }
            let theta = normal.lu().solve(&rhs).ok_or(MapError::Singular(spread, ridge))?;
            if theta.iter().any(|v| !v.is_finite()) {
                return Err(MapError::Singular(spread, ridge));
            }
            weights.push(theta.as_slice()[..n].to_vec());
            let mut aff = [0.0; FEATURES + 1];
            aff.copy_from_slice(&theta.as_slice()[n..]);
            affine.push(aff);
        }
        // The domain: within 1.5 times the largest nearest-neighbour distance of the
        // training set, so every gap between neighbouring training points is inside.
        let nearest_other = |i: usize| {
            centers
                .iter()
                .enumerate()
                .filter(|&(k, _)| k != i)
                .map(|(_, c)| distance(c, &centers[i]))
                .fold(f64::INFINITY, f64::min)
        };
        let domain_radius = 1.5 * (0..n).map(nearest_other).fold(0.0, f64::max);
        Ok(ScheduleMap {
            fractional,
            mean,
            scale,
            spread,
            ridge,
            centers,
            weights,
            affine,
            domain_radius,
        })
    }

    /// The map's raw outputs (targets) for normalized inputs `z`.
    fn raw(&self, z: &[f64; FEATURES]) -> Vec<f64> {
        let g: Vec<f64> = self.centers.iter().map(|c| gaussian(z, c, self.spread)).collect();
        self.weights
            .iter()
            .zip(&self.affine)
            .map(|(w, aff)| {
                let mut v = aff[0] + (0..FEATURES).map(|d| aff[d + 1] * z[d]).sum::<f64>();
                v += w.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>();
                v
            })
            .collect()
    }

    /// The scheduled parameters for `m`, or None when `m` cannot be scheduled at all.
    pub fn evaluate(&self, m: &SoptdModel) -> Option<MapOutput> {
        let x = features(m)?;
        let z = normalize(&x, &self.mean, &self.scale);
        let distance = self
            .centers
            .iter()
            .map(|c| distance(c, &z))
            .fold(f64::INFINITY, f64::min);
        let y = self.raw(&z);
        if y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some(MapOutput {
            params: params_from_targets(&y, m),
            distance,
            in_domain: distance <= self.domain_radius,
        })
    }
}

fn normalize(x: &[f64; FEATURES], mean: &[f64; FEATURES], scale: &[f64; FEATURES]) -> [f64; FEATURES] {
    let mut z = [0.0; FEATURES];
    for d in 0..FEATURES {
        z[d] = (x[d] - mean[d]) / scale[d];
    }
    z
}

fn distance(a: &[f64; FEATURES], b: &[f64; FEATURES]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>().sqrt()
}

fn gaussian(a: &[f64; FEATURES], b: &[f64; FEATURES], spread: f64) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum();
    (-d2 / (2.0 * spread * spread)).exp()
}

/// Column `c` of the design matrix at the normalized point `z`.
fn basis(z: &[f64; FEATURES], centers: &[[f64; FEATURES]], spread: f64, c: usize) -> f64 {
    let n = centers.len();
    if c < n {
        gaussian(z, &centers[c], spread)
    } else if c == n {
        1.0
    } else {
        z[c - n - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(k: f64, l: f64, tau1: f64, tau2: f64) -> SoptdModel {
        SoptdModel { k, l, tau1, tau2 }
    }

    /// A smooth synthetic "optimal controller" of the model, dimensionless.
    fn truth(m: &SoptdModel) -> FopidParams {
        let t = m.residence_time();
        let theta = m.l / t;
        FopidParams {
            kp: (0.9 - 0.5 * theta) / m.k,
            ki: (1.2 - 0.3 * theta) / (m.k * t),
            kd: 0.05 * t * (1.0 - theta) / m.k,
            lambda: 0.99 + 0.005 * theta,
            mu: 0.4 + 0.5 * theta,
        }
    }

    fn training() -> Vec<SoptdModel> {
        let mut v = Vec::new();
        for i in 0..8 {
            for j in 0..5 {
                let t = 1.0 + 3.0 * i as f64;
                let theta = 0.1 * j as f64;
                v.push(model(1.0, theta * t, 0.6 * (1.0 - theta) * t, 0.4 * (1.0 - theta) * t));
            }
        }
        v
    }

    #[test]
    fn gain_scaling_divides_the_gains_and_keeps_the_orders() {
        let models = training();
        let params: Vec<FopidParams> = models.iter().map(truth).collect();
        let map = ScheduleMap::train(&models, &params, true, 0.7, 1e-6).unwrap();
        let m = models[7];
        let a = map.evaluate(&m).unwrap().params;
        let b = map.evaluate(&SoptdModel { k: 2.5, ..m }).unwrap().params;
        assert!((a.kp / b.kp - 2.5).abs() < 1e-12 && (a.ki / b.ki - 2.5).abs() < 1e-12);
        assert!((a.kd / b.kd - 2.5).abs() < 1e-12);
        assert_eq!((a.lambda, a.mu), (b.lambda, b.mu));
        // tau1 and tau2 are interchangeable.
        let c = map
            .evaluate(&SoptdModel {
                tau1: m.tau2,
                tau2: m.tau1,
                ..m
            })
            .unwrap();
        assert_eq!(c.params, a);
    }

    #[test]
    fn reproduces_a_smooth_truth_between_the_training_points() {
        let models = training();
        let params: Vec<FopidParams> = models.iter().map(truth).collect();
        let map = ScheduleMap::train(&models, &params, true, 0.7, 1e-8).unwrap();
        let m = model(1.0, 0.15 * 8.5, 0.6 * 0.85 * 8.5, 0.4 * 0.85 * 8.5);
        let got = map.evaluate(&m).unwrap();
        let want = truth(&m);
        assert!(got.in_domain, "{got:?}");
        for (g, w) in got.params.to_vec().iter().zip(want.to_vec()) {
            assert!((g - w).abs() <= 2e-3 * w.abs().max(0.05), "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn far_inputs_are_outside_the_domain_and_invalid_ones_unschedulable() {
        let models = training();
        let params: Vec<FopidParams> = models.iter().map(truth).collect();
        let map = ScheduleMap::train(&models, &params, false, 0.7, 1e-6).unwrap();
        let far = map.evaluate(&model(5.0, 100.0, 0.001, 0.0)).unwrap();
        assert!(!far.in_domain);
        assert!(far.params.kp.is_finite() && far.params.ki > 0.0);
        for bad in [
            model(-1.0, 1.0, 1.0, 1.0),
            model(1.0, f64::NAN, 1.0, 1.0),
            model(1.0, 0.0, 0.0, 0.0),
        ] {
            assert!(map.evaluate(&bad).is_none(), "{bad:?}");
        }
    }

    #[test]
    fn mu_is_left_to_the_neighbours_where_kd_vanishes() {
        let models = training();
        let mut params: Vec<FopidParams> = models.iter().map(truth).collect();
        // One point with no derivative action and an arbitrary mu.
        params[12].kd = 0.0;
        params[12].mu = 1.9;
        let map = ScheduleMap::train(&models, &params, true, 0.7, 1e-8).unwrap();
        let got = map.evaluate(&models[12]).unwrap().params.mu;
        let want = truth(&models[12]).mu;
        assert!((got - want).abs() < 0.05, "{got} vs {want}");
    }
}
