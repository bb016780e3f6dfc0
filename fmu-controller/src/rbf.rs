//! The Gaussian RBF network of eqs. 9-10: `y_j = w_0j + sum_i w_ij exp(-|X - x_i|^2 / (2 sigma^2))`
//! with sigma = 1, centres at the training points, a bias, and weights by least squares
//! (SVD, minimum norm), so the network interpolates its training set.
//!
//! Inputs `{K, L, tau1, tau2}` differ in scale by orders of magnitude, so the network
//! works on normalized inputs, and the normalization is stored with it: for each input
//! `z = (ln(x + offset) - mean) / scale` (`offset` > 0 keeps L = 0 and tau2 = 0 finite), or
//! `z = (x - mean) / scale` where `log` is false. `mean` is the training set's mean of the
//! (log) feature and `scale` its standard deviation divided by `spacing` (1.5), which spreads
//! the points so the Gaussians of spread 1 stay distinguishable (see `train`).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

pub const INPUTS: [&str; 4] = ["K", "L", "tau1", "tau2"];

/// Networks up to this many centres evaluate without allocating.
const MAX_CENTERS_ON_STACK: usize = 64;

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
            let f = if self.log[d] {
                (x[d].max(0.0) + self.offset[d]).ln()
            } else {
                x[d]
            };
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
    /// `weights[j][i]`: centre i to output j.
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
        let normalization = InputNormalization {
            log,
            offset,
            mean,
            scale,
        };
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
        let mut weights = vec![vec![0.0; n]; m];
        for j in 0..m {
            let y = DVector::from_iterator(n, targets.iter().map(|t| t[j]));
            let w = svd.solve(&y, 0.0).expect("SVD was computed with U and V");
            bias[j] = w[0];
            weights[j].copy_from_slice(&w.as_slice()[1..]);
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
        let scale = -0.5 / (self.spread * self.spread);
        // Distances first, then the exponentials in one pass, then the weighted sums: three
        // simple loops the compiler vectorizes, where one fused loop did not.
        let mut g = [0.0; MAX_CENTERS_ON_STACK];
        let mut heap = Vec::new();
        let g: &mut [f64] = if self.centers.len() <= MAX_CENTERS_ON_STACK {
            &mut g[..self.centers.len()]
        } else {
            heap.resize(self.centers.len(), 0.0);
            &mut heap
        };
        for (gi, c) in g.iter_mut().zip(&self.centers) {
            let d2 = (z[0] - c[0]).powi(2) + (z[1] - c[1]).powi(2) + (z[2] - c[2]).powi(2) + (z[3] - c[3]).powi(2);
            *gi = d2 * scale;
        }
        for gi in g.iter_mut() {
            *gi = exp_nonpositive(*gi);
        }
        for (o, w) in out.iter_mut().zip(&self.weights) {
            *o += w.iter().zip(g.iter()).map(|(a, b)| a * b).sum::<f64>();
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

/// `e^x` for `x <= 0` (larger x are not needed), written so the compiler can vectorize a
/// loop of them: Cody-Waite reduction `x = k ln2 + r`, `|r| <= ln2/2`, then fdlibm's (musl's)
/// rational form `e^r = 1 + r + r c / (2 - c)` with `c = r - r^2 P(r^2)`, P of degree 5
/// (below 1 ulp on the interval: one division instead of a degree-12 polynomial), and `2^k`
/// built from the exponent bits with the round-to-integer trick instead of an f64-to-integer
/// conversion. Below -708 the result is clamped at about 3e-308 instead of underflowing to 0.
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    const P1: f64 = 0.166_666_666_666_666_02;
    const P2: f64 = -2.777_777_777_701_559_3e-3;
    const P3: f64 = 6.613_756_321_437_934e-5;
    const P4: f64 = -1.653_390_220_546_525_2e-6;
    const P5: f64 = 4.138_136_797_057_238_5e-8;
    let x = x.clamp(-708.0, 0.0);
    let t = x * std::f64::consts::LOG2_E + SHIFTER;
    let k = t - SHIFTER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let r2 = r * r;
    let c = r - r2 * (P1 + r2 * (P2 + r2 * (P3 + r2 * (P4 + r2 * P5))));
    let p = 1.0 + (r + r * c / (2.0 - c));
    let bits = t.to_bits().wrapping_sub(SHIFTER.to_bits()).wrapping_add(1023) << 52;
    p * f64::from_bits(bits)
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

    #[test]
    fn fast_exp_matches_std() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x = -(i as f64) * 0.0035;
            let rel = (exp_nonpositive(x) / x.exp() - 1.0).abs();
            worst = worst.max(rel);
        }
        assert!(worst < 1e-15, "{worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e6) < 1e-300);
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
