//! A process as a sampled-data loop sees it: the input held over each sample step `h`
//! (zero-order hold), the output read at the sample instants, the delay exact.
//!
//! With `L = d h + eps`, `0 <= eps < h`, the delayed input over `[t_k, t_k + h]` is
//! `u_{k-d-1}` for the first `eps` and `u_{k-d}` after, so
//! `x_{k+1} = Phi x_k + Gamma_a u_{k-d-1} + Gamma_b u_{k-d}` with `Phi = e^{A h}`,
//! `Gamma_b = int_0^{h-eps} e^{A s} ds B`, `Gamma_a = e^{A (h-eps)} int_0^eps e^{A s} ds B`,
//! and `y_k = C x_k`: the transfer function
//! `P(z) = C (zI - Phi)^-1 (Gamma_b + Gamma_a z^-1) z^-d`. This is the modified z-transform
//! of the process, and exactly what `ProcessSimulator` computes at a constant step.

use crate::numerics::lti::{solve_shifted, DiscreteStateSpace};
use crate::process::Process;
use nalgebra::Complex;

/// Delays within this fraction of a step of a whole number of steps are that number (the
/// simulator snaps its breakpoints the same way).
const SNAP: f64 = 1e-9;

#[derive(Clone, Debug)]
pub struct SampledProcess {
    step: DiscreteStateSpace,
    gamma_a: Vec<f64>,
    gamma_b: Vec<f64>,
    c: Vec<f64>,
    d: f64,
    delay_samples: usize,
    fractional_delay: bool,
}

impl SampledProcess {
    /// `h > 0` and a finite delay `>= 0` (the caller checks).
    pub fn new(process: &Process, h: f64) -> Self {
        let ss = process.state_space();
        let q = process.delay / h;
        let mut whole = (q + SNAP).floor();
        let mut eps = process.delay - whole * h;
        if eps < SNAP * h {
            eps = 0.0;
        } else if h - eps < SNAP * h {
            whole += 1.0;
            eps = 0.0;
        }
        let step = ss.zoh(h);
        let (gamma_a, gamma_b) = if eps == 0.0 {
            (vec![0.0; ss.order()], step.gamma().to_vec())
        } else {
            let late = ss.zoh(h - eps);
            let early = ss.zoh(eps);
            let n = ss.order();
            let phi = late.phi();
            let a = (0..n)
                .map(|i| (0..n).map(|j| phi[i * n + j] * early.gamma()[j]).sum())
                .collect();
            (a, late.gamma().to_vec())
        };
        SampledProcess {
            step,
            gamma_a,
            gamma_b,
            c: ss.c.clone(),
            d: ss.d,
            delay_samples: whole as usize,
            fractional_delay: eps != 0.0,
        }
    }

    /// The whole samples of delay, `d`.
    pub fn delay_samples(&self) -> usize {
        self.delay_samples
    }

    /// `P(z) z^d`: the response without the whole samples of delay (smooth in z).
    pub fn response_without_delay(&self, z: Complex<f64>) -> Complex<f64> {
        let zi = z.inv();
        let n = self.step.order();
        let x = solve_shifted(n, self.step.phi(), z, |i| self.gamma_b[i] + zi * self.gamma_a[i]);
        let through = if self.fractional_delay {
            zi * self.d
        } else {
            Complex::new(self.d, 0.0)
        };
        self.c.iter().zip(&x).map(|(c, xi)| xi * *c).sum::<Complex<f64>>() + through
    }

    /// `P(z)`.
    pub fn response(&self, z: Complex<f64>) -> Complex<f64> {
        self.response_without_delay(z) * z.powi(-(self.delay_samples as i32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::process::{Plant, SoptdModel};
    use crate::sim::ProcessSimulator;

    /// The z-transform of the simulated pulse response equals `response`, for delays on and
    /// off the step grid and a process with a zero.
    #[test]
    fn response_is_the_z_transform_of_the_simulated_pulse_response() {
        let h = 0.1;
        let plants = [
            Plant::soptd(SoptdModel {
                k: 1.3,
                l: 0.737,
                tau1: 2.0,
                tau2: 0.5,
            })
            .unwrap(),
            Plant::soptd(SoptdModel {
                k: 0.4,
                l: 0.3,
                tau1: 1.0,
                tau2: 0.0,
            })
            .unwrap(),
            Plant::parse("P4:0.7").unwrap(),
        ];
        for plant in plants {
            let process = plant.process();
            let sampled = SampledProcess::new(&process, h);
            let mut sim = ProcessSimulator::new(&process);
            let z = Complex::from_polar(1.1, 0.7);
            let mut sum = Complex::new(0.0, 0.0);
            for k in 0..600 {
                sum += sim.output() * z.powi(-k);
                let u = if k == 0 { 1.0 } else { 0.0 };
                sim.advance(k as f64 * h, u, h);
            }
            let got = sampled.response(z);
            assert!((got - sum).norm() < 1e-9 * sum.norm(), "{plant}: {got} vs {sum}");
        }
    }
}
