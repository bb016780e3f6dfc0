//! Rational transfer functions in factored time-constant form, for processes other than the
//! test bench: `(T s + 1)` and `(a2 s^2 + a1 s + 1)` factors, their polynomials, the
//! factoring of coefficient lists by their roots, and a state-space realization as a
//! cascade of low-order blocks.
//!
//! Why factors: a product of low-order factors is evaluated and realized accurately where
//! the expanded polynomial is not (`(s + 1)^20` has coefficients up to 1.8e5). Coefficient
//! input is factored by its roots (the companion matrix's eigenvalues, backward stable, so
//! the product of the factors reproduces the polynomial to rounding even where repeated
//! roots themselves are ill-conditioned).

use crate::numerics::lti::StateSpace;
use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

/// One factor with constant term 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Factor {
    /// `T s + 1`: a lag (in a denominator) or a lead (in a numerator); `T < 0` in a
    /// numerator is a right-half-plane zero.
    Lag(f64),
    /// `a2 s^2 + a1 s + 1`, a complex pair.
    Quadratic(f64, f64),
}

impl Factor {
    pub fn degree(&self) -> usize {
        match self {
            Factor::Lag(_) => 1,
            Factor::Quadratic(..) => 2,
        }
    }

    pub fn response(&self, s: Complex<f64>) -> Complex<f64> {
        match *self {
            Factor::Lag(t) => s * t + 1.0,
            Factor::Quadratic(a2, a1) => s * s * a2 + s * a1 + 1.0,
        }
    }

    /// The coefficient of s: the factor's contribution to the mean residence time.
    pub fn first_moment(&self) -> f64 {
        match *self {
            Factor::Lag(t) => t,
            Factor::Quadratic(_, a1) => a1,
        }
    }

    /// Ascending coefficients `[1, a1, (a2)]`.
    fn ascending(&self) -> Vec<f64> {
        match *self {
            Factor::Lag(t) => vec![1.0, t],
            Factor::Quadratic(a2, a1) => vec![1.0, a1, a2],
        }
    }

    /// The factor's roots, one of a complex pair (Im > 0) standing for both.
    pub fn roots(&self) -> Vec<Complex<f64>> {
        match *self {
            Factor::Lag(t) => vec![Complex::new(-1.0 / t, 0.0)],
            Factor::Quadratic(a2, a1) => {
                let re = -a1 / (2.0 * a2);
                let disc = 1.0 / a2 - re * re;
                if disc >= 0.0 {
                    vec![Complex::new(re, disc.sqrt())]
                } else {
                    vec![
                        Complex::new(re + (-disc).sqrt(), 0.0),
                        Complex::new(re - (-disc).sqrt(), 0.0),
                    ]
                }
            }
        }
    }

    /// The factor with roots `r` (and its conjugate when complex), constant term 1.
    /// None for a root at 0, which has no such form.
    pub fn from_root(r: Complex<f64>) -> Option<Factor> {
        if r.norm() == 0.0 {
            return None;
        }
        Some(if r.im == 0.0 {
            Factor::Lag(-1.0 / r.re)
        } else {
            let m2 = r.norm_sqr();
            Factor::Quadratic(1.0 / m2, -2.0 * r.re / m2)
        })
    }
}

/// A root written for people: `-0.5` or `-0.5 ± 2i`.
pub fn format_root(r: Complex<f64>) -> String {
    let n = |v: f64| {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    };
    if r.im == 0.0 {
        format!("s = {}", n(r.re))
    } else {
        format!("s = {} ± {}i", n(r.re), n(r.im.abs()))
    }
}

/// The product of ascending coefficient lists.
pub fn multiply(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// Ascending coefficients of a product of factors.
pub fn expand(factors: &[Factor]) -> Vec<f64> {
    factors.iter().fold(vec![1.0], |acc, f| multiply(&acc, &f.ascending()))
}

/// The roots of the polynomial with descending coefficients `c` (leading first, nonzero):
/// the eigenvalues of its companion matrix, complex pairs made exact conjugates.
pub fn roots(c: &[f64]) -> Vec<Complex<f64>> {
    let n = c.len() - 1;
    if n == 0 {
        return Vec::new();
    }
    let lead = c[0];
    let m = DMatrix::from_fn(n, n, |i, j| {
        if i == 0 {
            -c[j + 1] / lead
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let mut r: Vec<Complex<f64>> = m.complex_eigenvalues().iter().copied().collect();
    // Pair each root of positive imaginary part with its conjugate; tiny imaginary parts
    // left by rounding of a real root are dropped.
    for z in r.iter_mut() {
        if z.im.abs() <= 1e-12 * z.norm().max(1.0) {
            z.im = 0.0;
        }
    }
    r.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    r
}

/// The factors of the polynomial with descending coefficients `c` and the roots at s = 0
/// it has (factors have constant term 1, so those are counted apart). Each complex pair
/// gives one quadratic factor.
pub fn factor(c: &[f64]) -> (Vec<Factor>, usize) {
    let mut c = c.to_vec();
    let mut at_zero = 0;
    while c.len() > 1 && c[c.len() - 1] == 0.0 {
        c.pop();
        at_zero += 1;
    }
    let factors = roots(&c)
        .into_iter()
        .filter(|z| z.im >= 0.0)
        .filter_map(Factor::from_root)
        .collect();
    (factors, at_zero)
}

/// `gain * N(s) / D(s)` (N, D products of factors, deg N <= deg D) as a cascade of blocks:
/// each denominator factor is a block, and each numerator factor joins the last block
/// with room for it (two blocks merge when none has). Blocks are realized in controllable
/// canonical form, the input entering the first.
pub fn realize(numerator: &[Factor], denominator: &[Factor], gain: f64) -> StateSpace {
    // (numerator, denominator) ascending coefficients of each block.
    let mut blocks: Vec<(Vec<f64>, Vec<f64>)> = denominator.iter().map(|f| (vec![1.0], f.ascending())).collect();
    let mut sorted: Vec<&Factor> = numerator.iter().collect();
    sorted.sort_by_key(|f| std::cmp::Reverse(f.degree()));
    for f in sorted {
        let room = |b: &(Vec<f64>, Vec<f64>)| b.1.len() - b.0.len();
        let slot = loop {
            if let Some(i) = blocks.iter().rposition(|b| room(b) >= f.degree()) {
                break i;
            }
            // Merge the last two blocks with room: their product has the room of both.
            let with_room: Vec<usize> = (0..blocks.len()).filter(|&i| room(&blocks[i]) > 0).collect();
            let (i, j) = (with_room[with_room.len() - 2], with_room[with_room.len() - 1]);
            let b = blocks.remove(j);
            let a = &mut blocks[i];
            a.0 = multiply(&a.0, &b.0);
            a.1 = multiply(&a.1, &b.1);
        };
        blocks[slot].0 = multiply(&blocks[slot].0, &f.ascending());
    }
    let parts: Vec<StateSpace> = blocks.iter().map(|(n, d)| canonical(n, d)).collect();
    StateSpace::series(&parts, gain)
}

/// Controllable canonical form of `n(s) / d(s)` (ascending coefficients, deg n <= deg d).
fn canonical(n: &[f64], d: &[f64]) -> StateSpace {
    let order = d.len() - 1;
    let lead = d[order];
    let a_coef: Vec<f64> = d.iter().map(|v| v / lead).collect();
    let mut b_coef: Vec<f64> = n.iter().map(|v| v / lead).collect();
    b_coef.resize(order + 1, 0.0);
    let feedthrough = b_coef[order];
    let mut a = DMatrix::zeros(order, order);
    for i in 0..order.saturating_sub(1) {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..order {
        a[(order - 1, j)] = -a_coef[j];
    }
    let mut b = vec![0.0; order];
    b[order - 1] = 1.0;
    let c = (0..order).map(|j| b_coef[j] - feedthrough * a_coef[j]).collect();
    StateSpace {
        a,
        b,
        c,
        d: feedthrough,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn response(num: &[Factor], den: &[Factor], gain: f64, w: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w);
        let n: Complex<f64> = num.iter().map(|f| f.response(s)).product();
        let d: Complex<f64> = den.iter().map(|f| f.response(s)).product();
        n / d * gain
    }

    fn state_space_response(ss: &StateSpace, w: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w);
        let n = ss.order();
        let m = DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j { s } else { Complex::new(0.0, 0.0) };
            diag - Complex::new(ss.a[(i, j)], 0.0)
        });
        let b = nalgebra::DVector::from_iterator(n, ss.b.iter().map(|&v| Complex::new(v, 0.0)));
        let x = m.lu().solve(&b).unwrap();
        ss.c.iter().zip(x.iter()).map(|(c, xi)| xi * *c).sum::<Complex<f64>>() + ss.d
    }

    #[test]
    fn factoring_reproduces_the_polynomial() {
        // 2 (s^2 + 0.4 s + 4)(3 s + 1)(s + 2): descending coefficients.
        let desc: Vec<f64> = {
            let asc = multiply(&multiply(&[4.0, 0.4, 1.0], &[1.0, 3.0]), &[2.0, 1.0]);
            asc.iter().rev().map(|v| 2.0 * v).collect()
        };
        let (f, zeros) = factor(&desc);
        assert_eq!(zeros, 0);
        assert_eq!(f.iter().map(Factor::degree).sum::<usize>(), 4);
        let dc = desc[desc.len() - 1];
        let back: Vec<f64> = expand(&f).iter().map(|v| v * dc).collect();
        for (a, b) in back.iter().zip(desc.iter().rev()) {
            assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{back:?} vs {desc:?}");
        }
    }

    #[test]
    fn roots_at_zero_are_counted() {
        let (f, zeros) = factor(&[1.0, 3.0, 0.0, 0.0]);
        assert_eq!(zeros, 2);
        assert_eq!(f, vec![Factor::Lag(1.0 / 3.0)]);
    }

    #[test]
    fn realization_matches_the_factored_response() {
        let num = [Factor::Quadratic(0.25, 0.1), Factor::Lag(-0.5), Factor::Lag(2.0)];
        let den = [
            Factor::Lag(1.0),
            Factor::Quadratic(1.0, 0.6),
            Factor::Lag(0.3),
            Factor::Lag(4.0),
            Factor::Lag(0.1),
        ];
        let ss = realize(&num, &den, 1.7);
        assert_eq!(ss.order(), 6);
        for w in [0.0, 0.01, 0.3, 1.0, 5.0, 40.0] {
            let exact = response(&num, &den, 1.7, w);
            let got = state_space_response(&ss, w);
            assert!(
                (got - exact).norm() < 1e-10 * exact.norm().max(1.0),
                "w={w}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn a_quadratic_numerator_over_lags_merges_blocks() {
        let num = [Factor::Quadratic(0.5, 0.2)];
        let den = [Factor::Lag(1.0), Factor::Lag(2.0), Factor::Lag(3.0)];
        let ss = realize(&num, &den, 0.8);
        for w in [0.0, 0.2, 2.0, 20.0] {
            let exact = response(&num, &den, 0.8, w);
            assert!((state_space_response(&ss, w) - exact).norm() < 1e-10 * exact.norm().max(1.0));
        }
    }

    #[test]
    fn roots_are_named() {
        assert_eq!(format_root(Complex::new(0.5, 0.0)), "s = 0.5");
        assert_eq!(format_root(Complex::new(-0.25, -2.0)), "s = -0.25 ± 2i");
    }
}
