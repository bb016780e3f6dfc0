//! Reduction of a process to the SOPTD template by the Nyquist-plane fit of eq. 1:
//! `J = w1 ||Re P - Re P~|| + w2 ||Im P - Im P~||` (2-norms over a frequency grid,
//! w1 = w2 = 1), minimized by a seeded global sampling of the box followed by
//! Nelder-Mead from the best samples.

use crate::numerics::optim::{Bounds, NelderMead};
use crate::process::{Process, SoptdModel};
use crate::sim::step_response;
use nalgebra::Complex;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// `points` frequencies spaced evenly in log between `w_min` and `w_max` (rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrequencyGrid {
    pub w_min: f64,
    pub w_max: f64,
    pub points: usize,
}

impl Default for FrequencyGrid {
    /// 1e-2 to 1e2 rad/s: from well below the slowest corner of the bench (P3 with T = 10,
    /// 0.1 rad/s) to where every member's gain is below 1e-2.
    fn default() -> Self {
        FrequencyGrid {
            w_min: 1e-2,
            w_max: 1e2,
            points: 300,
        }
    }
}

impl FrequencyGrid {
    pub fn frequencies(&self) -> Vec<f64> {
        let (a, b) = (self.w_min.ln(), self.w_max.ln());
        (0..self.points)
            .map(|i| (a + (b - a) * i as f64 / (self.points - 1) as f64).exp())
            .collect()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReductionOptions {
    pub grid: FrequencyGrid,
    /// Pin K to the process's DC gain instead of fitting it.
    pub pin_gain: bool,
    /// Random points sampled in the box before the local searches.
    pub samples: usize,
    /// Nelder-Mead searches started from the best samples.
    pub starts: usize,
    pub seed: u64,
}

impl Default for ReductionOptions {
    fn default() -> Self {
        ReductionOptions {
            grid: FrequencyGrid::default(),
            pin_gain: false,
            samples: 400,
            starts: 8,
            seed: 1,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reduction {
    pub model: SoptdModel,
    pub j_nyquist: f64,
    /// max |y_full(t) - y_reduced(t)| over the unit step responses.
    pub step_error: f64,
}

/// The eq. 1 cost of a SOPTD model against the process's response on the grid.
pub struct NyquistCost {
    frequencies: Vec<f64>,
    target: Vec<Complex<f64>>,
}

impl NyquistCost {
    pub fn new(process: &Process, grid: &FrequencyGrid) -> Self {
        let frequencies = grid.frequencies();
        let target = frequencies.iter().map(|&w| process.frequency_response(w)).collect();
        NyquistCost { frequencies, target }
    }

    pub fn eval(&self, m: &SoptdModel) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for (&w, p) in self.frequencies.iter().zip(&self.target) {
            let den = Complex::new(1.0 - w * w * m.tau1 * m.tau2, w * (m.tau1 + m.tau2));
            let q = Complex::from_polar(m.k, -w * m.l) / den;
            re += (p.re - q.re).powi(2);
            im += (p.im - q.im).powi(2);
        }
        re.sqrt() + im.sqrt()
    }
}

/// The box searched, from the process's DC gain K0, the mean residence time T of its
/// delay-free part and its delay D: K in [0.5, 1.5] K0, tau1 in [1e-3, 2] T (searched in
/// log), tau2 = r tau1 with r in [0, 1] (so tau1 >= tau2 >= 0), L in [0, 1.5 T + D].
fn search_box(process: &Process) -> (Bounds, f64, f64) {
    let k0 = process.dc_gain();
    let t = process.lag_time().max(1e-3);
    let bounds = Bounds::new(
        vec![0.5 * k0, (1e-3 * t).ln(), 0.0, 0.0],
        vec![1.5 * k0, (2.0 * t).ln(), 1.0, 1.5 * t + process.delay],
    );
    (bounds, k0, t)
}

fn decode(x: &[f64], pinned: Option<f64>) -> SoptdModel {
    let tau1 = x[1].exp();
    SoptdModel {
        k: pinned.unwrap_or(x[0]),
        tau1,
        tau2: x[2] * tau1,
        l: x[3],
    }
}

pub fn reduce(process: &Process, options: &ReductionOptions) -> Reduction {
    let cost = NyquistCost::new(process, &options.grid);
    let (bounds, k0, t) = search_box(process);
    let pinned = options.pin_gain.then_some(k0);
    let mut f = |x: &[f64]| cost.eval(&decode(x, pinned));

    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut samples: Vec<(Vec<f64>, f64)> = (0..options.samples.max(1))
        .map(|_| {
            let frac: Vec<f64> = (0..bounds.dim()).map(|_| rng.random::<f64>()).collect();
            let mut x = bounds.at(&frac);
            if pinned.is_some() {
                x[0] = k0;
            }
            let v = f(&x);
            (x, v)
        })
        .collect();
    samples.sort_by(|a, b| a.1.total_cmp(&b.1));

    let mut local_bounds = bounds.clone();
    if pinned.is_some() {
        local_bounds.lower[0] = k0;
        local_bounds.upper[0] = k0;
    }
    let nm = NelderMead {
        max_evaluations: 6000,
        tolerance: 1e-13,
        initial_step: 0.05,
    };
    let best = samples
        .iter()
        .take(options.starts.max(1))
        .map(|(x, _)| nm.minimize(&mut f, x, &local_bounds))
        .min_by(|a, b| a.value.total_cmp(&b.value))
        .expect("at least one start");

    let model = decode(&best.x, pinned);
    let h = t / 1000.0;
    let horizon = 10.0 * t + process.delay;
    let full = step_response(process, h, horizon);
    let reduced_process = crate::process::Plant::Soptd(model).process();
    let reduced = step_response(&reduced_process, h, horizon);
    let step_error = full
        .iter()
        .zip(&reduced)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Reduction {
        model,
        j_nyquist: best.value,
        step_error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::process::Plant;

    #[test]
    fn a_soptd_reduces_to_itself() {
        let m = SoptdModel {
            k: 1.2,
            l: 0.6,
            tau1: 2.0,
            tau2: 0.4,
        };
        let r = reduce(&Plant::Soptd(m).process(), &ReductionOptions::default());
        assert!(r.j_nyquist < 1e-6, "{r:?}");
        assert!(
            (r.model.k - 1.2).abs() < 1e-5 && (r.model.l - 0.6).abs() < 1e-4,
            "{r:?}"
        );
        assert!(r.step_error < 1e-4);
    }

    #[test]
    fn pinned_gain_is_the_dc_gain() {
        let p = Plant::parse("P4:1.1").unwrap().process();
        let opts = ReductionOptions {
            pin_gain: true,
            ..Default::default()
        };
        assert_eq!(reduce(&p, &opts).model.k, 1.0);
    }

    #[test]
    fn same_seed_same_result() {
        let p = Plant::parse("P2:0.5").unwrap().process();
        let a = reduce(&p, &ReductionOptions::default());
        let b = reduce(&p, &ReductionOptions::default());
        assert_eq!(a, b);
    }
}
