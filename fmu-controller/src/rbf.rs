//! The Gaussian RBF network of eqs. 9-10: `y_j = w_0j + sum_i w_ij exp(-|X - x_i|^2 / (2 sigma^2))`
//! with sigma = 1, centres at the training points, a bias, and weights by least squares
//! (SVD, minimum norm), so the network interpolates its training set.
//!
//! Inputs `{K, L, tau1, tau2}` differ in scale by orders of magnitude, so the network
//! works on normalized inputs, and the normalization is stored with it: for each input
//! `z = (ln(x + offset) - mean) / scale` (`offset` > 0 keeps L = 0 and tau2 = 0 finite), or
//! `z = (x - mean) / scale` where `log` is false. `mean` and `scale` are the training set's
//! mean and standard deviation of the (log) feature, times `spacing`, which spreads the
//! points so the Gaussians of spread 1 stay distinguishable (see `train`).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub const INPUTS: [&str; 4] = ["K", "L", "tau1", "tau2"];

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputNormalization {
    pub log: [bool; 4],
    pub offset: [f64; 4],
    pub mean: [f64; 4],
    pub scale: [f64; 4],
}

impl InputNormalization {
    pub fn apply(&self, x: &[f64; 4]) -> [f64; 4] {
        let mut z = [0.0; 4];
        for d in 0..4 {
            let f = if self.log[d] { (x[d].max(0.0) + self.offset[d]).ln() } else { x[d] };
            z[d] = (f - self.mean[d]) / self.scale[d];
        }
        z
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfNetwork {
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub spread: f64,
    pub normalization: InputNormalization,
    /// Normalized centres, one per training point.
    pub centers: Vec<[f64; 4]>,
    /// Bias weight of each output.
    pub bias: Vec<f64>,
    /// `weights[i][j]`: centre i to output j.
    pub weights: Vec<Vec<f64>>,
    /// Each output is clamped to `[min, max]`: the tuning bounds.
    pub output_bounds: Vec<[f64; 2]>,
}

#[derive(Debug, thiserror::Error)]
pub enum RbfError {
    #[error("the training set is empty or its rows differ in length")]
    BadTrainingSet,
    #[error("the training inputs must be finite")]
    NotFinite,
}

/// How far apart the training points are pushed: the per-input standard deviation maps to
/// this many spreads. Chosen so the nearest neighbours of the shipped set are a fraction
/// of a spread apart (smooth interpolation) while the Gram matrix stays well conditioned.
pub const DEFAULT_SPACING: f64 = 1.5;

impl RbfNetwork {
    /// Fits the network to `(inputs, targets)`. Inputs are `{K, L, tau1, tau2}`.
    pub fn train(
        inputs: &[[f64; 4]],
        targets: &[Vec<f64>],
        output_names: &[&str],
        output_bounds: &[[f64; 2]],
        spacing: f64,
    ) -> Result<Self, RbfError> {
        let n = inputs.len();
        let m = output_names.len();
        if n == 0 || targets.len() != n || targets.iter().any(|t| t.len() != m) || output_bounds.len() != m {
            return Err(RbfError::BadTrainingSet);
        }
        if inputs.iter().flatten().any(|v| !v.is_finite()) {
            return Err(RbfError::NotFinite);
        }
        let log = [false, true, true, true];
        let offset = [0.0, 0.1, 0.1, 0.1];
        let mut mean = [0.0; 4];
        let mut scale = [1.0; 4];
        for d in 0..4 {
            let f: Vec<f64> = inputs
                .iter()
                .map(|x| if log[d] { (x[d].max(0.0) + offset[d]).ln() } else { x[d] })
                .collect();
            let mu = f.iter().sum::<f64>() / n as f64;
            let var = f.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n as f64;
            mean[d] = mu;
            let sd = var.sqrt();
            scale[d] = if sd > 1e-12 { sd / spacing } else { 1.0 };
        }
        let normalization = InputNormalization { log, offset, mean, scale };
        let centers: Vec<[f64; 4]> = inputs.iter().map(|x| normalization.apply(x)).collect();
        let spread = 1.0;
        let phi = DMatrix::from_fn(n, n + 1, |r, c| {
            if c == 0 {
                1.0
            } else {
                gaussian(&centers[r], &centers[c - 1], spread)
            }
        });
        let svd = phi.svd(true, true);
        let mut bias = vec![0.0; m];
        let mut weights = vec![vec![0.0; m]; n];
        for j in 0..m {
            let y = DVector::from_iterator(n, targets.iter().map(|t| t[j]));
            let w = svd.solve(&y, 0.0).expect("SVD was computed with U and V");
            bias[j] = w[0];
            for i in 0..n {
                weights[i][j] = w[i + 1];
            }
        }
        Ok(RbfNetwork {
            inputs: INPUTS.iter().map(|s| s.to_string()).collect(),
            outputs: output_names.iter().map(|s| s.to_string()).collect(),
            spread,
            normalization,
            centers,
            bias,
            weights,
            output_bounds: output_bounds.to_vec(),
        })
    }

    /// The raw network output (no clamping), into `out` (one value per output).
    pub fn evaluate_unclamped(&self, x: &[f64; 4], out: &mut [f64]) {
        let z = self.normalization.apply(x);
        out.copy_from_slice(&self.bias);
        for (c, w) in self.centers.iter().zip(&self.weights) {
            let g = gaussian(&z, c, self.spread);
            for (o, wi) in out.iter_mut().zip(w) {
                *o += wi * g;
            }
        }
    }

    /// The network output clamped to the tuning bounds. A non-finite input gives the
    /// bias (clamped): the far field of every Gaussian.
    pub fn evaluate(&self, x: &[f64; 4], out: &mut [f64]) {
        if x.iter().all(|v| v.is_finite()) {
            self.evaluate_unclamped(x, out);
        } else {
            out.copy_from_slice(&self.bias);
        }
        for (o, b) in out.iter_mut().zip(&self.output_bounds) {
            *o = if o.is_finite() { o.clamp(b[0], b[1]) } else { b[0] };
        }
    }
}

#[inline]
fn gaussian(a: &[f64; 4], b: &[f64; 4], spread: f64) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
    (-d2 / (2.0 * spread * spread)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn toy() -> (Vec<[f64; 4]>, Vec<Vec<f64>>) {
        let inputs: Vec<[f64; 4]> = (0..12)
            .map(|i| {
                let a = i as f64 / 11.0;
                [1.0 - 0.05 * a, 0.2 + 8.0 * a * a, 1.0 + 3.0 * a, 0.01 + a]
            })
            .collect();
        let targets = inputs.iter().map(|x| vec![1.0 / (x[1] + x[2]), x[2].sqrt()]).collect();
        (inputs, targets)
    }

    #[test]
    fn interpolates_the_training_points() {
        let (x, y) = toy();
        let net = RbfNetwork::train(&x, &y, &["a", "b"], &[[-1e9, 1e9]; 2], DEFAULT_SPACING).unwrap();
        let mut out = [0.0; 2];
        for (xi, yi) in x.iter().zip(&y) {
            net.evaluate(xi, &mut out);
            for j in 0..2 {
                assert!((out[j] - yi[j]).abs() <= 1e-6 * yi[j].abs(), "{out:?} vs {yi:?}");
            }
        }
    }

    proptest! {
        #[test]
        fn finite_and_clamped_for_any_input(k in -1e6f64..1e6, l in -1e6f64..1e6, t1 in -1e6f64..1e6, t2 in -1e300f64..1e300) {
            let (x, y) = toy();
            let net = RbfNetwork::train(&x, &y, &["a", "b"], &[[0.0, 2.0]; 2], DEFAULT_SPACING).unwrap();
            let mut out = [0.0; 2];
            net.evaluate(&[k, l, t1, t2], &mut out);
            prop_assert!(out.iter().all(|v| v.is_finite() && (0.0..=2.0).contains(v)));
        }
    }
}
