//! Derivative-free minimization in a box: Nelder-Mead with projection onto the bounds.
//! Used by the Nyquist reduction and by the local polish after the GA.

/// A box `lower[i] <= x[i] <= upper[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Bounds {
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Self {
        assert_eq!(lower.len(), upper.len());
        assert!(lower.iter().zip(&upper).all(|(l, u)| l <= u), "empty box");
        Bounds { lower, upper }
    }

    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    pub fn clamp(&self, x: &mut [f64]) {
        for ((v, l), u) in x.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*l, *u);
        }
    }

    /// The point at fractions `f` (each in [0, 1]) of the box.
    pub fn at(&self, f: &[f64]) -> Vec<f64> {
        f.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(f, (l, u))| l + f * (u - l))
            .collect()
    }
}

#[derive(Clone, Copy, Debug)]
pub struct NelderMead {
    pub max_evaluations: usize,
    /// Stop when the simplex's values agree to this relative spread.
    pub tolerance: f64,
    /// Initial simplex edge as a fraction of each bound's width.
    pub initial_step: f64,
}

impl Default for NelderMead {
    fn default() -> Self {
        NelderMead {
            max_evaluations: 4000,
            tolerance: 1e-12,
            initial_step: 0.1,
        }
    }
}

/// Result of a minimization: the point, its value and the evaluations spent.
#[derive(Clone, Debug, PartialEq)]
pub struct Minimum {
    pub x: Vec<f64>,
    pub value: f64,
    pub evaluations: usize,
}

impl NelderMead {
    /// Minimizes `f` from `start`, restarting the simplex at the best point until a
    /// restart gains nothing (a collapsed simplex is the usual failure of plain NM).
    pub fn minimize(&self, f: &mut dyn FnMut(&[f64]) -> f64, start: &[f64], bounds: &Bounds) -> Minimum {
        let mut best = self.run(f, start, bounds, self.initial_step);
        let mut step = self.initial_step;
        while best.evaluations < self.max_evaluations {
            step *= 0.5;
            let again = self.run(f, &best.x, bounds, step.max(1e-6));
            let used = best.evaluations + again.evaluations;
            let gained = best.value - again.value > self.tolerance * best.value.abs().max(1e-300);
            if again.value < best.value {
                best = Minimum {
                    evaluations: used,
                    ..again
                };
            } else {
                best.evaluations = used;
            }
            if !gained {
                break;
            }
        }
        best
    }

    fn run(&self, f: &mut dyn FnMut(&[f64]) -> f64, start: &[f64], bounds: &Bounds, step: f64) -> Minimum {
        let n = start.len();
        let mut evaluations = 0usize;
        let mut eval = |x: &mut Vec<f64>, evaluations: &mut usize| {
            bounds.clamp(x);
            *evaluations += 1;
            let v = f(x);
            if v.is_nan() {
                f64::INFINITY
            } else {
                v
            }
        };
        let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
        let mut x0 = start.to_vec();
        let v0 = eval(&mut x0, &mut evaluations);
        simplex.push((x0.clone(), v0));
        for i in 0..n {
            let width = bounds.upper[i] - bounds.lower[i];
            let mut x = x0.clone();
            let delta = step * width;
            // Step away from the nearer bound so the vertex is distinct after clamping.
            x[i] += if x[i] + delta > bounds.upper[i] { -delta } else { delta };
            let v = eval(&mut x, &mut evaluations);
            simplex.push((x, v));
        }
        let budget = self.max_evaluations.max(n + 2);
        while evaluations < budget {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let (lo, hi) = (simplex[0].1, simplex[n].1);
            if (hi - lo).abs() <= self.tolerance * lo.abs().max(1e-300) {
                break;
            }
            let centroid: Vec<f64> = (0..n)
                .map(|j| simplex[..n].iter().map(|p| p.0[j]).sum::<f64>() / n as f64)
                .collect();
            let along = |t: f64| -> Vec<f64> {
                centroid
                    .iter()
                    .zip(&simplex[n].0)
                    .map(|(c, w)| c + t * (c - w))
                    .collect()
            };
            let mut xr = along(1.0);
            let vr = eval(&mut xr, &mut evaluations);
            if vr < simplex[0].1 {
                let mut xe = along(2.0);
                let ve = eval(&mut xe, &mut evaluations);
                simplex[n] = if ve < vr { (xe, ve) } else { (xr, vr) };
            } else if vr < simplex[n - 1].1 {
                simplex[n] = (xr, vr);
            } else {
                let t = if vr < simplex[n].1 { 0.5 } else { -0.5 };
                let mut xc = along(t);
                let vc = eval(&mut xc, &mut evaluations);
                if vc < simplex[n].1.min(vr) {
                    simplex[n] = (xc, vc);
                } else {
                    let best = simplex[0].0.clone();
                    for p in simplex.iter_mut().skip(1) {
                        let mut x: Vec<f64> = p.0.iter().zip(&best).map(|(a, b)| b + 0.5 * (a - b)).collect();
                        let v = eval(&mut x, &mut evaluations);
                        *p = (x, v);
                    }
                }
            }
        }
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (x, value) = simplex.swap_remove(0);
        Minimum { x, value, evaluations }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_rosenbrock_minimum() {
        let b = Bounds::new(vec![-2.0, -2.0], vec![2.0, 2.0]);
        let mut f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let m = NelderMead {
            max_evaluations: 20000,
            ..Default::default()
        }
        .minimize(&mut f, &[-1.2, 1.0], &b);
        assert!((m.x[0] - 1.0).abs() < 1e-5 && (m.x[1] - 1.0).abs() < 1e-5, "{m:?}");
    }

    #[test]
    fn respects_bounds() {
        let b = Bounds::new(vec![1.0], vec![3.0]);
        let mut f = |x: &[f64]| x[0] * x[0];
        let m = NelderMead::default().minimize(&mut f, &[2.0], &b);
        assert_eq!(m.x[0], 1.0);
    }
}
