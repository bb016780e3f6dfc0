//! Linear time-invariant SISO systems as cascades of first-order sections,
//! and their exact zero-order-hold (ZOH) discretization.
//!
//! Every model in this project (the test-bench processes, the SOPTD template and the
//! Oustaloup filters of the controller) is a product of first-order factors. Realizing
//! the product as a chain of sections keeps the state matrix lower triangular and well
//! conditioned, where an expanded polynomial (for instance (1+s)^20) is not.

use nalgebra::{Complex, DMatrix};

/// One first-order SISO section: `x' = a x + b v`, `w = c x + d v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
}

impl Section {
    /// `1 / (tau s + 1)`, `tau > 0`.
    pub fn lag(tau: f64) -> Self {
        Self::lead_lag(0.0, 1.0, tau)
    }

    /// `(b1 s + b0) / (tau s + 1)`, `tau > 0`.
    pub fn lead_lag(b1: f64, b0: f64, tau: f64) -> Self {
        Section {
            a: -1.0 / tau,
            b: 1.0 / tau,
            c: b0 - b1 / tau,
            d: b1 / tau,
        }
    }

    /// `(s + z) / (s + p)`, the factor of Oustaloup's approximation.
    pub fn zero_pole(z: f64, p: f64) -> Self {
        Section {
            a: -p,
            b: 1.0,
            c: z - p,
            d: 1.0,
        }
    }

    /// `1 / s`.
    pub fn integrator() -> Self {
        Section {
            a: 0.0,
            b: 1.0,
            c: 1.0,
            d: 0.0,
        }
    }

    /// `s wf / (s + wf)`: a derivative filtered above `wf`.
    pub fn filtered_derivative(wf: f64) -> Self {
        Section {
            a: -wf,
            b: 1.0,
            c: -wf * wf,
            d: wf,
        }
    }

    pub fn response(&self, s: Complex<f64>) -> Complex<f64> {
        self.d + self.c * self.b / (s - self.a)
    }
}

/// A continuous-time SISO state-space model `x' = A x + B u`, `y = C x + D u`.
#[derive(Clone, Debug)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub d: f64,
}

impl StateSpace {
    /// Realizes `gain * S_n(s) ... S_1(s)`, the input entering `sections[0]`.
    pub fn cascade(sections: &[Section], gain: f64) -> Self {
        let n = sections.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = vec![0.0; n];
        // The input of the current section as a combination of the states (row) and of u (q).
        let mut row = vec![0.0; n];
        let mut q = 1.0;
        for (i, s) in sections.iter().enumerate() {
            for j in 0..i {
                a[(i, j)] = s.b * row[j];
            }
            a[(i, i)] = s.a;
            b[i] = s.b * q;
            for r in row.iter_mut().take(i) {
                *r *= s.d;
            }
            row[i] = s.c;
            q *= s.d;
        }
        StateSpace {
            a,
            b,
            c: row.iter().map(|r| r * gain).collect(),
            d: q * gain,
        }
    }

    /// Realizes `gain * G_n(s) ... G_1(s)` for state-space blocks, the input entering
    /// `blocks[0]`: the general form of `cascade` (block lower triangular).
    pub fn series(blocks: &[StateSpace], gain: f64) -> Self {
        let n: usize = blocks.iter().map(StateSpace::order).sum();
        let mut a = DMatrix::zeros(n, n);
        let mut b = vec![0.0; n];
        // The current block's input as a combination of the states (row) and of u (q).
        let mut row = vec![0.0; n];
        let mut q = 1.0;
        let mut at = 0;
        for block in blocks {
            let m = block.order();
            for i in 0..m {
                for j in 0..at {
                    a[(at + i, j)] = block.b[i] * row[j];
                }
                for j in 0..m {
                    a[(at + i, at + j)] = block.a[(i, j)];
                }
                b[at + i] = block.b[i] * q;
            }
            for r in row.iter_mut().take(at) {
                *r *= block.d;
            }
            row[at..at + m].copy_from_slice(&block.c);
            q *= block.d;
            at += m;
        }
        StateSpace {
            a,
            b,
            c: row.iter().map(|r| r * gain).collect(),
            d: q * gain,
        }
    }

    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// Exact ZOH discretization over a step `h`: the input is held constant over the step.
    pub fn zoh(&self, h: f64) -> DiscreteStateSpace {
        let n = self.order();
        // exp([[A, B], [0, 0]] h) = [[Phi, Gamma], [0, 1]]
        let mut m = DMatrix::zeros(n + 1, n + 1);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = self.a[(i, j)] * h;
            }
            m[(i, n)] = self.b[i] * h;
        }
        let e = m.exp();
        let mut phi = vec![0.0; n * n];
        let mut gamma = vec![0.0; n];
        for i in 0..n {
            for j in 0..n {
                phi[i * n + j] = e[(i, j)];
            }
            gamma[i] = e[(i, n)];
        }
        DiscreteStateSpace {
            n,
            lower_triangular: is_lower_triangular(&self.a),
            phi,
            gamma,
            c: self.c.clone(),
            d: self.d,
        }
    }
}

fn is_lower_triangular(a: &DMatrix<f64>) -> bool {
    (0..a.nrows()).all(|i| (i + 1..a.ncols()).all(|j| a[(i, j)] == 0.0))
}

/// `x[k+1] = Phi x[k] + Gamma u[k]`, `y[k] = C x[k] + D u[k]`, row-major `Phi`.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteStateSpace {
    n: usize,
    lower_triangular: bool,
    phi: Vec<f64>,
    gamma: Vec<f64>,
    c: Vec<f64>,
    d: f64,
}

impl DiscreteStateSpace {
    pub fn order(&self) -> usize {
        self.n
    }

    pub fn output(&self, x: &[f64], u: f64) -> f64 {
        dot(&self.c, x) + self.d * u
    }

    pub fn output_row(&self) -> &[f64] {
        &self.c
    }

    /// Advances `x` by one step under the held input `u`, in place.
    #[inline]
    pub fn advance(&self, x: &mut [f64], u: f64) {
        let n = self.n;
        debug_assert_eq!(x.len(), n);
        if self.lower_triangular {
            // Row i only reads x[0..=i]: going from the last row up, those are still old.
            for i in (0..n).rev() {
                let row = &self.phi[i * n..i * n + i + 1];
                x[i] = dot(row, &x[..=i]) + self.gamma[i] * u;
            }
        } else {
            let old = x.to_vec();
            for ((xi, row), g) in x.iter_mut().zip(self.phi.chunks_exact(n)).zip(&self.gamma) {
                *xi = dot(row, &old) + g * u;
            }
        }
    }
}

impl DiscreteStateSpace {
    /// The transfer function `D + C (zI - Phi)^-1 Gamma` at a complex `z`: the sampled
    /// system exactly as `advance`/`output` run it (input held over each step).
    pub fn response(&self, z: Complex<f64>) -> Complex<f64> {
        let x = solve_shifted(self.n, &self.phi, z, |i| Complex::new(self.gamma[i], 0.0));
        self.c.iter().zip(&x).map(|(c, xi)| xi * *c).sum::<Complex<f64>>() + self.d
    }

    /// `Phi` (row-major), for building larger sampled systems from this one.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    pub fn gamma(&self) -> &[f64] {
        &self.gamma
    }

    pub fn feedthrough(&self) -> f64 {
        self.d
    }
}

/// Solves `(z I - Phi) x = rhs` for an `n x n` row-major `Phi`. Block lower triangular
/// matrices with blocks of at most 2 x 2 (every realization in this project: cascades of
/// first- and second-order sections) are solved by block forward substitution in O(n^2);
/// anything else by a dense LU.
pub fn solve_shifted(n: usize, phi: &[f64], z: Complex<f64>, rhs: impl Fn(usize) -> Complex<f64>) -> Vec<Complex<f64>> {
    let zero = Complex::new(0.0, 0.0);
    let at = |i: usize, j: usize| phi[i * n + j];
    // Block sizes: row i opens a 2 x 2 block when Phi[i][i+1] != 0; nothing else may lie
    // above the diagonal.
    let mut blocks = Vec::new();
    let mut i = 0;
    let mut structured = true;
    while i < n {
        let size = if i + 1 < n && at(i, i + 1) != 0.0 { 2 } else { 1 };
        for r in i..i + size {
            if (i + size..n).any(|c| at(r, c) != 0.0) {
                structured = false;
            }
        }
        blocks.push((i, size));
        i += size;
    }
    if !structured {
        let m = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j { z } else { zero };
            diag - Complex::new(at(i, j), 0.0)
        });
        let b = nalgebra::DVector::from_fn(n, |i, _| rhs(i));
        return match m.lu().solve(&b) {
            Some(x) => x.iter().copied().collect(),
            None => vec![Complex::new(f64::INFINITY, 0.0); n],
        };
    }
    let mut x = vec![zero; n];
    for (i, size) in blocks {
        let mut r = [zero; 2];
        for (k, rk) in r.iter_mut().enumerate().take(size) {
            let row = i + k;
            *rk = rhs(row) + (0..i).map(|j| x[j] * at(row, j)).sum::<Complex<f64>>();
        }
        if size == 1 {
            x[i] = r[0] / (z - at(i, i));
        } else {
            // [[z - a, -b], [-c, z - d]] x = r
            let (a, b, c, d) = (z - at(i, i), -at(i, i + 1), -at(i + 1, i), z - at(i + 1, i + 1));
            let det = a * d - b * c;
            x[i] = (r[0] * d - b * r[1]) / det;
            x[i + 1] = (a * r[1] - c * r[0]) / det;
        }
    }
    x
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cascade_matches_product_of_sections() {
        let sections = [
            Section::lag(2.0),
            Section::zero_pole(0.3, 4.0),
            Section::lead_lag(-0.5, 1.0, 1.0),
            Section::integrator(),
            Section::filtered_derivative(7.0),
        ];
        let ss = StateSpace::cascade(&sections, 1.7);
        for w in [0.01, 0.3, 1.0, 5.0, 40.0] {
            let s = Complex::new(0.0, w);
            let expected: Complex<f64> = sections.iter().map(|x| x.response(s)).product::<Complex<f64>>() * 1.7;
            // C (sI - A)^-1 B + D
            let n = ss.order();
            let m = DMatrix::from_fn(n, n, |i, j| {
                let diag = if i == j { s } else { Complex::new(0.0, 0.0) };
                diag - Complex::new(ss.a[(i, j)], 0.0)
            });
            let bvec = nalgebra::DVector::from_iterator(n, ss.b.iter().map(|&v| Complex::new(v, 0.0)));
            let x = m.lu().solve(&bvec).unwrap();
            let got: Complex<f64> = ss.c.iter().zip(x.iter()).map(|(c, xi)| xi * *c).sum::<Complex<f64>>() + ss.d;
            assert!(
                (got - expected).norm() < 1e-10 * expected.norm().max(1.0),
                "w={w}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn discrete_response_is_the_z_transform_of_the_impulse_response() {
        // Sum_k g_k z^-k of the simulated impulse response (u = 1 at k = 0) against
        // `response`, at |z| = 1.2 where the sum converges fast; a second-order block makes
        // the structure 2 x 2 blocked, the general path is checked with a full matrix.
        let lagged = StateSpace::cascade(&[Section::lag(0.7), Section::lead_lag(0.3, 1.0, 2.0)], 1.5);
        let resonant = StateSpace {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]),
            b: vec![0.0, 1.0],
            c: vec![2.0, 0.5],
            d: 0.0,
        };
        let full = StateSpace {
            a: DMatrix::from_row_slice(3, 3, &[-1.0, 0.2, 0.3, 0.1, -2.0, 0.5, 0.0, 0.4, -0.7]),
            b: vec![1.0, 0.0, 0.5],
            c: vec![0.3, 1.0, -0.2],
            d: 0.1,
        };
        for ss in [lagged, resonant, full] {
            let d = ss.zoh(0.1);
            let z = Complex::from_polar(1.2, 0.9);
            let mut x = vec![0.0; d.order()];
            let mut sum = Complex::new(0.0, 0.0);
            for k in 0..400 {
                let u = if k == 0 { 1.0 } else { 0.0 };
                sum += d.output(&x, u) * z.powi(-k);
                d.advance(&mut x, u);
            }
            let got = d.response(z);
            assert!((got - sum).norm() < 1e-10 * sum.norm(), "{got} vs {sum}");
        }
    }

    #[test]
    fn zoh_of_a_lag_is_exact() {
        let ss = StateSpace::cascade(&[Section::lag(2.0)], 1.0);
        let d = ss.zoh(0.1);
        let mut x = vec![0.0];
        for _ in 0..10 {
            d.advance(&mut x, 1.0);
        }
        let exact = 1.0 - (-1.0f64 / 2.0).exp();
        assert!((x[0] - exact).abs() < 1e-14);
    }
}
