//! The hierarchical supervisor of the paper's Section I: before scheduled parameters go
//! into force, check the loop they give with the model the controller was handed.
//!
//! The check is of the loop that runs, not of an ideal continuous one: the controller is the
//! discrete realization of eq. 7 that `Fopid` steps (Oustaloup's filters or Grünwald-Letnikov
//! weights, the exact integrator, the filtered derivative, all sampled at `h`), and the
//! process is sampled with the zero-order hold and its exact delay (`SampledProcess`, the
//! modified z-transform). The loop is `L(z) = C(z) P(z)` with `e_k = r - y_k`, `u_k = C e_k`
//! (feedthrough), `y_{k+1}` from the plant: negative feedback, closed-loop poles at the zeros
//! of `1 + L(z)`.
//!
//! Stability is the discrete Nyquist criterion as an argument-principle count on the circle
//! `|z| = 1 + 1e-7`: every open-loop pole lies inside it (the stable process, the
//! controller's integrators at `z = 1`, its filters' poles, the delay's at `z = 0`), and
//! `1 + L(infinity) = 1`, so the number of closed-loop poles outside the circle is minus the
//! winding number of `1 + L` about 0, twice the phase change over the upper half circle
//! divided by `2 pi`. The loop is stable when that number is zero. Poles between the unit
//! circle and the contour (growth below 1e-7 per sample) count as stable.
//!
//! The response is evaluated exactly on a log grid of the angle `theta` that is refined until
//! the delay-free part `L(z) z^d` is log-linear between neighbours within `GRID_TOLERANCE`;
//! between grid points that smooth part is interpolated and the delay's `z^-d` applied exactly,
//! in steps of at most `MAX_ROTATION` radians, so a long delay costs cheap steps only. The
//! margins are the classical ones over `0 < theta <= pi` (up to the Nyquist frequency):
//! gain margin from the crossings of the negative real axis inside the unit circle (a number
//! wherever such a crossing exists), phase margin from the gain crossovers, `Ms = max |1/(1 + L)|`.

use crate::fo::Approximation;
use crate::fopid::{Fopid, FopidParams};
use nalgebra::Complex;
use plant_science::{Process, SampledProcess, SoptdModel};
use serde::{Deserialize, Serialize};

/// What the frequency-domain check found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopCheck {
    pub stable: bool,
    /// Gain margin (factor, `inf` when the curve never crosses the negative real axis
    /// inside the unit circle).
    pub gain_margin: f64,
    /// Phase margin in degrees (`inf` without a gain crossover).
    pub phase_margin: f64,
    /// Maximum sensitivity `max |1/(1 + L(jw))|` (`inf` when unstable).
    #[serde(rename = "Ms")]
    pub ms: f64,
}

/// The robustness a scheduled loop must have to go into force.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Requirements {
    #[serde(rename = "Ms_max")]
    pub ms_max: f64,
    pub gain_margin_min: f64,
    /// Degrees.
    pub phase_margin_min: f64,
}

impl Default for Requirements {
    /// Ms <= 2 is the textbook limit of a robust loop (it implies a gain margin of at least
    /// 2 and a phase margin of at least 29 degrees); the margins here are that implication,
    /// stated so that the report says which of the three failed.
    fn default() -> Self {
        Requirements {
            ms_max: 2.0,
            gain_margin_min: 2.0,
            phase_margin_min: 29.0,
        }
    }
}

impl LoopCheck {
    pub fn meets(&self, r: &Requirements) -> bool {
        self.stable
            && self.ms <= r.ms_max
            && self.gain_margin >= r.gain_margin_min
            && self.phase_margin >= r.phase_margin_min
    }

    /// What fails, in words (empty when everything holds).
    pub fn failures(&self, r: &Requirements) -> String {
        let mut out = Vec::new();
        if !self.stable {
            out.push("the closed loop is unstable".to_string());
        } else {
            if self.ms > r.ms_max {
                out.push(format!("Ms = {:.3} > {}", self.ms, r.ms_max));
            }
            if self.gain_margin < r.gain_margin_min {
                out.push(format!("gain margin {:.3} < {}", self.gain_margin, r.gain_margin_min));
            }
            if self.phase_margin < r.phase_margin_min {
                out.push(format!(
                    "phase margin {:.1} deg < {}",
                    self.phase_margin, r.phase_margin_min
                ));
            }
        }
        out.join(", ")
    }
}

/// The orders a scheduled or tuned controller may have: the tuning's bounds of lambda and
/// mu. Outside them the realization is still checked honestly, but the supervisor refuses
/// the parameters (`order_failure`).
pub const ORDER_BOUNDS: (f64, f64) = (0.0, 2.0);

/// Why the orders of `p` are refused, if they are (None when within `ORDER_BOUNDS`).
pub fn order_failure(p: &FopidParams) -> Option<String> {
    let (lo, hi) = ORDER_BOUNDS;
    let bad: Vec<String> = [("lambda", p.lambda), ("mu", p.mu)]
        .into_iter()
        .filter(|(_, v)| !(*v >= lo && *v <= hi))
        .map(|(name, v)| format!("{name} = {v} is outside the tuning bounds [{lo}, {hi}]"))
        .collect();
    (!bad.is_empty()).then(|| bad.join(", "))
}

/// Why the supervisor refuses `p` whatever its loop check says, if it does: orders outside
/// `ORDER_BOUNDS` (`order_failure`), or no integral action (Ki <= 0 or lambda <= 0). A loop
/// without it can be stable with every margin and still never reach its set-point: the
/// paper's own network gives the PID Ki = 0 on P1(34) to P1(38), and supervised in the
/// continuous scenario it ran on P1(35) with Kp = Ki = 0: the loop check called it stable
/// (it was: u was the derivative's alone) and y fell to 0.
pub fn structure_failure(p: &FopidParams) -> Option<String> {
    let integral = (!(p.ki > 0.0 && p.lambda > 0.0)).then(|| {
        format!(
            "Ki = {}, lambda = {}: no integral action, the loop would not reach its set-point",
            p.ki, p.lambda
        )
    });
    match (order_failure(p), integral) {
        (Some(a), Some(b)) => Some(format!("{a}, {b}")),
        (a, b) => a.or(b),
    }
}

/// The radius of the counting contour minus 1 (see the module docs).
const CONTOUR_MARGIN: f64 = 1e-7;
/// Largest relative error of the log-linear interpolation of the delay-free loop response
/// between grid points.
const GRID_TOLERANCE: f64 = 2e-4;
/// Largest rotation of the delay factor `z^-d` between two evaluated points (radians).
const MAX_ROTATION: f64 = 0.05;
/// A phase change of `1 + L` larger than this between two points is resolved by bisection.
const MAX_PHASE_STEP: f64 = 0.5;
/// Loops whose delay has more samples than this are not checked (reported unstable): the
/// count would need more than some 10^8 steps.
const MAX_DELAY_SAMPLES: usize = 2_000_000;

/// Checks the loop of `p` (default approximation) with the SOPTD model `m` at the sample
/// step `h`. A model that is not finite, has `K = 0` or a negative delay or lag gives an
/// unstable result; a negative `K` is checked as it is (positive gains then make it unstable).
pub fn check_loop(p: &FopidParams, m: &SoptdModel, h: f64) -> LoopCheck {
    let values = [m.k, m.l, m.tau1, m.tau2];
    if values.iter().any(|v| !v.is_finite()) || m.k == 0.0 || m.l < 0.0 || m.tau1 < 0.0 || m.tau2 < 0.0 {
        return UNSTABLE;
    }
    check_loop_on(p, &plant_science::Plant::Soptd(*m).process(), h)
}

/// Checks the loop of `p` (default approximation) with a whole (stable) process, not its
/// SOPTD model: the margins and Ms a user's tool sees with the real plant.
pub fn check_loop_on(p: &FopidParams, process: &Process, h: f64) -> LoopCheck {
    check_realized(p, &Approximation::default(), process, h)
}

/// Checks the loop of `p` realized with `approximation`, sampled at `h`, on `process`.
pub fn check_realized(p: &FopidParams, approximation: &Approximation, process: &Process, h: f64) -> LoopCheck {
    analyze(p, approximation, process, h).map_or(UNSTABLE, |a| a.check)
}

/// The full analysis of a realized loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopAnalysis {
    pub check: LoopCheck,
    /// Closed-loop poles outside the unit circle (the Nyquist count); 0 when stable.
    pub unstable_poles: i64,
    /// `min |1 + L|` over the half circle: the distance of the Nyquist curve from -1
    /// (`1/Ms` for a stable loop), small near the stability boundary.
    pub distance: f64,
}

/// The analysis of the loop of `p` realized with `approximation` at `h` on `process`;
/// None when the loop cannot be built or counted (non-finite values, a step or delay out of
/// range, an approximation the controller refuses).
pub fn analyze(p: &FopidParams, approximation: &Approximation, process: &Process, h: f64) -> Option<LoopAnalysis> {
    let values = [p.kp, p.ki, p.kd, p.lambda, p.mu, process.gain, process.delay, h];
    if values.iter().any(|v| !v.is_finite()) || h <= 0.0 || process.delay < 0.0 || process.gain == 0.0 {
        return None;
    }
    let controller = Fopid::new(*p, *approximation, h).ok()?;
    let plant = SampledProcess::new(process, h);
    let d = plant.delay_samples();
    if d > MAX_DELAY_SAMPLES {
        return None;
    }
    let smooth = |z: Complex<f64>| controller.response(z) * plant.response_without_delay(z);
    count_and_margins(d, smooth)
}

const UNSTABLE: LoopCheck = LoopCheck {
    stable: false,
    gain_margin: 0.0,
    phase_margin: f64::NEG_INFINITY,
    ms: f64::INFINITY,
};

/// What the walk along the half circle collects.
struct Walk {
    previous: Complex<f64>,
    phase: f64,
    distance: f64,
    gain_margin: f64,
    phase_margin: f64,
}

impl Walk {
    /// Moves from the current point to `l = eval(s1)`, the current point being `eval(s0)`:
    /// a crossing of the negative real axis or of the unit circle is located by bisection
    /// of `eval`, so the margins do not depend on the walk's step.
    fn visit(&mut self, eval: &impl Fn(f64) -> Complex<f64>, s0: f64, s1: f64, l: Complex<f64>) {
        let prev = self.previous;
        self.phase += ((l + 1.0) / (prev + 1.0)).arg();
        self.distance = self.distance.min((l + 1.0).norm());
        let bisect = |inside: &dyn Fn(Complex<f64>) -> bool| {
            let (mut lo, mut hi) = (s0, s1);
            let start = inside(prev);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if inside(eval(mid)) == start {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            eval(0.5 * (lo + hi))
        };
        if (prev.im > 0.0) != (l.im > 0.0) {
            let at = bisect(&|v| v.im > 0.0);
            if at.re < 0.0 && at.re > -1.0 {
                self.gain_margin = self.gain_margin.min(-1.0 / at.re);
            }
        }
        if (prev.norm() >= 1.0) != (l.norm() >= 1.0) {
            let at = bisect(&|v| v.norm() >= 1.0);
            let pm = 180.0 + at.arg().to_degrees();
            let pm = if pm > 180.0 { pm - 360.0 } else { pm };
            self.phase_margin = self.phase_margin.min(pm);
        }
        self.previous = l;
    }
}

/// The Nyquist count and the margins of `L(z) = smooth(z) z^-d` (see the module docs).
fn count_and_margins(d: usize, smooth: impl Fn(Complex<f64>) -> Complex<f64>) -> Option<LoopAnalysis> {
    let rho = 1.0 + CONTOUR_MARGIN;
    let at = |theta: f64| smooth(Complex::from_polar(rho, theta));
    let pi = std::f64::consts::PI;
    // The coarse grid: theta = 0, then geometric from a hundredth of the contour's distance
    // from the integrators' pole to pi, refined where log-linear interpolation is not good
    // enough (checked at each interval's geometric midpoint).
    let first = CONTOUR_MARGIN * 1e-2;
    let ratio: f64 = 1.05;
    let count = ((pi / first).ln() / ratio.ln()).ceil() as usize;
    let mut grid: Vec<(f64, Complex<f64>)> = Vec::with_capacity(4 * count);
    grid.push((0.0, at(0.0)));
    let mut theta = first;
    let mut g = at(theta);
    grid.push((theta, g));
    for i in 1..=count {
        let next_theta = if i == count { pi } else { first * ratio.powi(i as i32) };
        let next_g = at(next_theta);
        refine(&at, (theta, g), (next_theta, next_g), 0, &mut grid);
        theta = next_theta;
        g = next_g;
    }
    if grid.iter().any(|(_, g)| too_large(*g)) || grid.len() >= MAX_GRID {
        return None;
    }
    let rho_d = rho.powf(-(d as f64));
    let delay = |theta: f64| Complex::from_polar(rho_d, -(d as f64) * theta);
    let l0 = grid[0].1 * delay(0.0);
    let mut walk = Walk {
        previous: l0,
        phase: 0.0,
        distance: (l0 + 1.0).norm(),
        gain_margin: f64::INFINITY,
        phase_margin: f64::INFINITY,
    };
    for pair in grid.windows(2) {
        let ((ta, ga), (tb, gb)) = (pair[0], pair[1]);
        // L at the fraction s of the interval: ln G interpolated linearly in ln theta (exact
        // for the power laws of s^r), or in theta on the first interval, which starts at 0;
        // the delay's rotation exact.
        let ratio_g = (gb / ga).ln();
        let eval = |s: f64| -> Complex<f64> {
            if s >= 1.0 {
                return gb * delay(tb);
            }
            let theta = if ta > 0.0 {
                ta * (tb / ta).powf(s)
            } else {
                ta + (tb - ta) * s
            };
            ga * (ratio_g * s).exp() * delay(theta)
        };
        let steps = ((d as f64 * (tb - ta) / MAX_ROTATION).ceil() as usize).max(1);
        for k in 1..=steps {
            let (s0, s1) = ((k - 1) as f64 / steps as f64, k as f64 / steps as f64);
            let l = eval(s1);
            let jump = ((l + 1.0) / (walk.previous + 1.0)).arg().abs();
            if jump > MAX_PHASE_STEP {
                // 1 + L passes close to 0: walk this step in finer pieces.
                let pieces = 64;
                for q in 1..=pieces {
                    let a = s0 + (s1 - s0) * (q - 1) as f64 / pieces as f64;
                    let b = s0 + (s1 - s0) * q as f64 / pieces as f64;
                    walk.visit(&eval, a, b, if q == pieces { l } else { eval(b) });
                }
            } else {
                walk.visit(&eval, s0, s1, l);
            }
        }
    }
    // At theta = pi, L is real: a value in (-1, 0) there is a phase crossover at the
    // Nyquist frequency.
    let last = walk.previous;
    if last.re < 0.0 && last.re > -1.0 && last.im.abs() <= 1e-9 * last.norm().max(1e-300) {
        walk.gain_margin = walk.gain_margin.min(-1.0 / last.re);
    }
    let winding = walk.phase / pi;
    let rounded = winding.round();
    if (winding - rounded).abs() > 0.25 {
        // Not a whole count: the curve passes too close to -1 to tell (fail safe).
        return Some(LoopAnalysis {
            check: UNSTABLE,
            unstable_poles: -1,
            distance: walk.distance,
        });
    }
    let unstable_poles = -(rounded as i64);
    let check = if unstable_poles == 0 {
        LoopCheck {
            stable: true,
            gain_margin: walk.gain_margin,
            phase_margin: walk.phase_margin,
            ms: 1.0 / walk.distance,
        }
    } else {
        UNSTABLE
    };
    Some(LoopAnalysis {
        check,
        unstable_poles,
        distance: walk.distance,
    })
}

/// A loop response this large (or not finite) is no loop to analyze: the gains or the
/// model overflow (next to the integrators' pole the contour keeps 1e-7 away, so even an
/// order-3 integral part with K Ki = 1e3 stays below 1e25).
const HUGE_RESPONSE: f64 = 1e150;

/// A response at or above `HUGE_RESPONSE`, or not a number.
fn too_large(g: Complex<f64>) -> bool {
    let n = g.norm();
    n.is_nan() || n >= HUGE_RESPONSE
}

/// The most frequency points the check takes; a real loop needs a few thousand.
const MAX_GRID: usize = 200_000;

/// Appends the grid points after `a` up to and including `b`, splitting the interval while
/// the log-linear interpolation misses the response at its geometric midpoint.
fn refine(
    at: &impl Fn(f64) -> Complex<f64>,
    a: (f64, Complex<f64>),
    b: (f64, Complex<f64>),
    depth: usize,
    grid: &mut Vec<(f64, Complex<f64>)>,
) {
    let mid = (a.0 * b.0).sqrt();
    if depth < 24 && mid > a.0 && mid < b.0 {
        let g = at(mid);
        if too_large(g) || grid.len() >= MAX_GRID {
            // An overflowing response (a gain of 1e308, a model gain of 1e-300) is refused by
            // the caller; refining it would split 2^24 times per interval (minutes,
            // gigabytes), as its interpolation error is inf / inf. The grid's size is bounded
            // whatever the response does.
            grid.push((mid, g));
            grid.push(b);
            return;
        }
        let guess = a.1 * ((b.1 / a.1).ln() * 0.5).exp();
        let error = (g - guess).norm() / g.norm().max(guess.norm()).max(1e-300);
        // Also split where the smooth part turns fast: its phase over the interval must stay
        // small enough for the principal logarithm to be the right branch.
        let turn = (b.1 / a.1).arg().abs();
        // A NaN error refines too (until the depth runs out), hence not `error > tolerance`.
        if error.is_nan() || error > GRID_TOLERANCE || turn > 0.5 {
            refine(at, a, (mid, g), depth + 1, grid);
            refine(at, (mid, g), b, depth + 1, grid);
            return;
        }
    }
    grid.push(b);
}

/// Skogestad's SIMC rule for a SOPTD model, in the parallel form of eq. 7: `tau_c` is the
/// closed-loop time constant, the delay includes the sample-and-hold's `h/2`. The robust
/// fallback of the supervisor (`tau_c = L` gives Ms about 1.6-1.7).
pub fn simc(m: &SoptdModel, h: f64, tau_c: f64) -> FopidParams {
    let (tau1, tau2) = if m.tau1 >= m.tau2 {
        (m.tau1, m.tau2)
    } else {
        (m.tau2, m.tau1)
    };
    let l = m.l + 0.5 * h;
    if tau1 == 0.0 {
        // A pure delay (tau1 = tau2 = 0): SIMC's integral controller, Ki = 1 / (K (tau_c +
        // L)), the limit of Kc / Ti as tau1 -> 0 (the general formula gives 0 / 0).
        return FopidParams::pid(0.0, 1.0 / (m.k * (tau_c + l)), 0.0);
    }
    let kc = tau1 / (m.k * (tau_c + l));
    let ti = tau1.min(4.0 * (tau_c + l));
    let td = tau2;
    FopidParams::pid(kc * (1.0 + td / ti), kc / ti, kc * td)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(k: f64, l: f64, tau1: f64, tau2: f64) -> SoptdModel {
        SoptdModel { k, l, tau1, tau2 }
    }

    /// A pure delay (the random call sequences found tau1 = tau2 = 0 giving NaN gains): the
    /// fallback is SIMC's integral controller, finite, stable, and the limit of the general
    /// formula as the lags vanish.
    #[test]
    fn the_fallback_for_a_pure_delay_is_an_integral_controller() {
        let h = 0.05;
        let m = model(1.5, 2.0, 0.0, 0.0);
        let (p, c) = crate::schedule::robust_fallback(&m, h, &Requirements::default(), &Approximation::default());
        assert!(p.kp == 0.0 && p.kd == 0.0 && p.ki > 0.0 && p.ki.is_finite(), "{p:?}");
        assert!(c.stable, "{c:?}");
        let near = simc(&model(1.5, 2.0, 1e-9, 0.0), h, 2.0 + 0.5 * h);
        let at = simc(&m, h, 2.0 + 0.5 * h);
        assert!(
            (near.ki - at.ki).abs() <= 1e-6 * at.ki && near.kp < 1e-6,
            "{near:?} vs {at:?}"
        );
    }

    #[test]
    fn the_whole_process_check_agrees_with_the_soptd_check_on_a_soptd_process() {
        let m = model(1.8, 0.7, 2.5, 0.4);
        let p = FopidParams {
            kp: 1.1,
            ki: 0.45,
            kd: 0.3,
            lambda: 0.95,
            mu: 0.8,
        };
        let a = check_loop(&p, &m, 0.05);
        let b = check_loop_on(&p, &plant_science::Plant::Soptd(m).process(), 0.05);
        assert!(a.stable && b.stable);
        for (x, y) in [
            (a.ms, b.ms),
            (a.gain_margin, b.gain_margin),
            (a.phase_margin, b.phase_margin),
        ] {
            assert!((x - y).abs() < 1e-9 * x.abs(), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn proportional_control_of_a_lag_has_the_discrete_margins() {
        // C = 1, P = 1/(s + 1) sampled at h: L(z) = (1 - q)/(z - q), q = e^-h. No delay, so
        // the only phase crossover is at the Nyquist frequency, L(-1) = -(1 - q)/(1 + q):
        // GM = (1 + q)/(1 - q), and |1 + L| is smallest there: Ms = (1 + q)/(2 q).
        let h: f64 = 0.1;
        let q = (-h).exp();
        let c = check_loop(&FopidParams::pid(1.0, 0.0, 0.0), &model(1.0, 0.0, 1.0, 0.0), h);
        assert!(c.stable, "{c:?}");
        assert!((c.gain_margin / ((1.0 + q) / (1.0 - q)) - 1.0).abs() < 1e-6, "{c:?}");
        assert!((c.ms / ((1.0 + q) / (2.0 * q)) - 1.0).abs() < 1e-6, "{c:?}");
        // |L| < 1 everywhere but at z = 1, where it is 1: no gain crossover inside.
        assert!(c.phase_margin.is_infinite(), "{c:?}");
    }

    #[test]
    fn an_overflowing_loop_is_refused_at_once() {
        // Kp = 1e308: the response overflows at every frequency. The check answers (not
        // stable) instead of refining the grid 2^24 times per interval.
        let c = check_loop(&FopidParams::pid(1e308, 0.4, 0.3), &model(1.0, 0.1, 1.0, 0.4), 0.05);
        assert!(!c.stable);
        let c = check_loop(&FopidParams::pid(1.0, 0.4, 0.3), &model(1e300, 0.1, 1.0, 0.4), 0.05);
        assert!(!c.stable);
    }

    #[test]
    fn integrating_delay_loop_matches_the_analytic_margins() {
        // C = k/s (the exact integrator: h/(z - 1)), P = e^{-s} with a negligible lag
        // (z^-101 at h = 0.01: the sampled lag adds a sample): L(z) = k h z^-101 / (z - 1).
        // With z - 1 = 2j sin(theta/2) e^{j theta/2}: arg L = -pi/2 - 101.5 theta,
        // |L| = k h / (2 sin(theta/2)).
        let h = 0.01;
        let k = 0.5;
        let plant = model(1.0, 1.0, 1e-9, 0.0);
        let c = check_loop(&FopidParams::pid(0.0, k, 0.0), &plant, h);
        assert!(c.stable, "{c:?}");
        let theta_pc = std::f64::consts::FRAC_PI_2 / 101.5;
        let gm = 2.0 * (theta_pc / 2.0).sin() / (k * h);
        assert!((c.gain_margin / gm - 1.0).abs() < 1e-4, "{c:?} vs GM {gm}");
        let theta_gc = 2.0 * (k * h / 2.0).asin();
        let pm = 90.0 - (101.5 * theta_gc).to_degrees();
        assert!((c.phase_margin - pm).abs() < 0.01, "{c:?} vs PM {pm}");
        // Past the gain margin the loop is unstable.
        for (factor, stable) in [(0.99, true), (1.01, false)] {
            let c = check_loop(&FopidParams::pid(0.0, k * gm * factor, 0.0), &plant, h);
            assert_eq!(c.stable, stable, "x{factor}: {c:?}");
        }
    }

    #[test]
    fn the_robust_fallback_meets_the_requirements_on_typical_models() {
        // SIMC itself (tau_c = L + h/2) can miss Ms <= 2 on the realized loop: its filtered
        // derivative has about twice the ideal gain at the Nyquist frequency. The fallback
        // detunes until the requirements hold.
        let h = 0.05;
        for m in [
            model(1.0, 0.5, 2.0, 0.5),
            model(2.0, 3.0, 1.0, 0.2),
            model(0.3, 0.1, 10.0, 1.0),
            model(5.0, 20.0, 3.0, 0.0),
        ] {
            let (_, c) = crate::schedule::robust_fallback(&m, h, &Requirements::default(), &Approximation::default());
            assert!(c.meets(&Requirements::default()), "{m:?}: {c:?}");
        }
    }

    #[test]
    fn invalid_models_are_unstable() {
        let p = FopidParams::pid(1.0, 1.0, 0.0);
        for m in [model(-1.0, 1.0, 1.0, 0.0), model(f64::NAN, 1.0, 1.0, 0.0)] {
            assert!(!check_loop(&p, &m, 0.05).stable);
        }
    }
}
