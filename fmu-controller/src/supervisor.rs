//! The hierarchical supervisor of the paper's Section I: before scheduled parameters go
//! into force, check the loop they give with the SOPTD model the controller was handed.
//!
//! The check uses the exact fractional-order frequency response
//! `L(jw) = (Kp + Ki (jw)^-lambda + Kd (jw)^mu) K e^{-jw (L + h/2)} / ((1 + jw tau1)(1 + jw tau2))`,
//! where `h/2` is the delay of the sample-and-hold (the controller is sampled at `h`), over
//! `0 < w <= pi/h` (above the Nyquist frequency a sampled controller has no response of its
//! own). The SOPTD model is open-loop stable and the integral's branch point at `s = 0`
//! maps to an arc that never crosses the negative real axis for lambda < 2, so the closed
//! loop is stable exactly when the net number of crossings of the negative real axis left
//! of -1 is zero (Nyquist). The margins are the classical ones; `Ms = max |1/(1 + L)|`.

use crate::fopid::FopidParams;
use fmu_plant::{Process, SoptdModel};
use nalgebra::Complex;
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

/// `(jw)^r` for w > 0.
fn jw_pow(w: f64, r: f64) -> Complex<f64> {
    Complex::from_polar(w.powf(r), r * std::f64::consts::FRAC_PI_2)
}

/// The loop's frequency response at `w` (see the module docs).
pub fn loop_response(p: &FopidParams, m: &SoptdModel, h: f64, w: f64) -> Complex<f64> {
    let c = Complex::new(p.kp, 0.0) + jw_pow(w, -p.lambda) * p.ki + jw_pow(w, p.mu) * p.kd;
    let delay = Complex::from_polar(1.0, -w * (m.l + 0.5 * h));
    let lag = Complex::new(1.0, w * m.tau1) * Complex::new(1.0, w * m.tau2);
    c * delay * m.k / lag
}

/// An upper bound of |L(jw)| without the delay's rotation: where it is small, nothing of
/// interest happens and the grid can stay coarse.
fn loop_bound(p: &FopidParams, m: &SoptdModel, w: f64) -> f64 {
    let c = p.kp.abs() + p.ki.abs() * w.powf(-p.lambda) + p.kd.abs() * w.powf(p.mu);
    c * m.k.abs() / ((1.0 + (w * m.tau1).powi(2)) * (1.0 + (w * m.tau2).powi(2))).sqrt()
}

/// Below this bound of |L| the curve can neither encircle -1 nor give |S| above 1/(1 - 0.05).
const NEGLIGIBLE: f64 = 0.05;

/// Checks the loop of `p` with the model `m` at the sample step `h`. An invalid model or
/// non-finite parameters give an unstable result.
pub fn check_loop(p: &FopidParams, m: &SoptdModel, h: f64) -> LoopCheck {
    let values = [p.kp, p.ki, p.kd, p.lambda, p.mu, m.k, m.l, m.tau1, m.tau2, h];
    if values.iter().any(|v| !v.is_finite()) || m.k <= 0.0 || m.l < 0.0 || m.tau1 < 0.0 || m.tau2 < 0.0 || h <= 0.0 {
        return UNSTABLE;
    }
    check_response(
        h,
        m.residence_time().max(h),
        m.l + 0.5 * h,
        |w| loop_response(p, m, h, w),
        |w| loop_bound(p, m, w),
    )
}

/// Checks the loop of `p` with a whole (stable) process, not its SOPTD model: the margins
/// and Ms a user's tool sees with the real plant.
pub fn check_loop_on(p: &FopidParams, process: &Process, h: f64) -> LoopCheck {
    let values = [p.kp, p.ki, p.kd, p.lambda, p.mu, process.gain, process.delay, h];
    if values.iter().any(|v| !v.is_finite()) || h <= 0.0 {
        return UNSTABLE;
    }
    let controller = |w: f64| Complex::new(p.kp, 0.0) + jw_pow(w, -p.lambda) * p.ki + jw_pow(w, p.mu) * p.kd;
    let bound = |w: f64| p.kp.abs() + p.ki.abs() * w.powf(-p.lambda) + p.kd.abs() * w.powf(p.mu);
    check_response(
        h,
        (process.lag_time() + process.delay).max(h),
        process.delay + 0.5 * h,
        |w| controller(w) * process.frequency_response(w) * Complex::from_polar(1.0, -0.5 * w * h),
        |w| bound(w) * process.frequency_response(w).norm(),
    )
}

const UNSTABLE: LoopCheck = LoopCheck {
    stable: false,
    gain_margin: 0.0,
    phase_margin: f64::NEG_INFINITY,
    ms: f64::INFINITY,
};

/// The Nyquist count, margins and Ms of a loop response `response(w)` over
/// `0 < w <= pi/h`; `bound(w) >= |L(jw)|`, `scale` the plant's time scale and `delay` its
/// delay including the hold's (both set the grid).
fn check_response(
    h: f64,
    scale: f64,
    delay: f64,
    response: impl Fn(f64) -> Complex<f64>,
    bound: impl Fn(f64) -> f64,
) -> LoopCheck {
    let w_hi = std::f64::consts::PI / h;
    let w_lo = (1e-4 / scale).min(w_hi * 1e-6);
    // Coarse log grid: where the bound is negligible from some frequency on, stop there.
    let coarse: Vec<f64> = (0..=400).map(|i| w_lo * (w_hi / w_lo).powf(i as f64 / 400.0)).collect();
    let mut w_end = w_lo;
    for &w in coarse.iter().rev() {
        if bound(w) >= NEGLIGIBLE {
            w_end = w;
            break;
        }
    }
    let w_end = (w_end * 1.1).min(w_hi);
    // Fine grid: log spacing of 0.5 %, and steps short enough for the delay's rotation.
    let max_rotation = 0.02;
    let mut crossings = 0i32;
    let mut gain_margin = f64::INFINITY;
    let mut phase_margin = f64::INFINITY;
    let mut ms: f64 = 1.0;
    let mut w = w_lo;
    let mut prev = response(w);
    let mut points = 0usize;
    while w < w_end && points < 200_000 {
        points += 1;
        let dw = (w * 0.005).min(max_rotation / delay).max(w * 1e-6);
        let w_next = (w + dw).min(w_end);
        let next = response(w_next);
        ms = ms.max(1.0 / (Complex::new(1.0, 0.0) + next).norm());
        // A crossing of the real axis on the negative side.
        if (prev.im > 0.0) != (next.im > 0.0) {
            let f = prev.im / (prev.im - next.im);
            let re = prev.re + f * (next.re - prev.re);
            if re < -1.0 {
                // Downwards (Im from + to -) is clockwise about -1.
                crossings += if prev.im > 0.0 { 1 } else { -1 };
            } else if re < 0.0 {
                gain_margin = gain_margin.min(-1.0 / re);
            }
        }
        // A gain crossover.
        if (prev.norm() >= 1.0) != (next.norm() >= 1.0) {
            let f = (prev.norm() - 1.0) / (prev.norm() - next.norm());
            let at = prev + (next - prev) * f;
            let pm = 180.0 + at.arg().to_degrees();
            let pm = if pm > 180.0 { pm - 360.0 } else { pm };
            phase_margin = phase_margin.min(pm);
        }
        prev = next;
        w = w_next;
    }
    if crossings != 0 || !ms.is_finite() {
        return UNSTABLE;
    }
    LoopCheck {
        stable: true,
        gain_margin,
        phase_margin,
        ms,
    }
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
        let b = check_loop_on(&p, &fmu_plant::Plant::Soptd(m).process(), 0.05);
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
    fn proportional_control_of_a_lag_has_the_textbook_margins() {
        // L(s) = 1 / (s + 1), no delay, h tiny: never unstable, no phase crossover, Ms = 1.
        let c = check_loop(&FopidParams::pid(1.0, 0.0, 0.0), &model(1.0, 0.0, 1.0, 0.0), 1e-6);
        assert!(c.stable);
        assert!(c.gain_margin.is_infinite());
        // |L| = 1 only at w = 0: no crossover inside the grid.
        assert!(c.ms <= 1.0 + 1e-9, "{c:?}");
    }

    #[test]
    fn integrating_delay_loop_matches_the_analytic_margins() {
        // L(s) = k e^{-s} / s (Ki = k, tau1 = tau2 = 0 is not a valid SOPTD, so use a
        // tiny lag). Phase crossover at w = pi/2: GM = pi/(2k); gain crossover at w = k:
        // PM = 90 - k * 180/pi degrees.
        let k = 0.5;
        let h = 1e-6;
        let c = check_loop(&FopidParams::pid(0.0, k, 0.0), &model(1.0, 1.0 - 0.5 * h, 1e-9, 0.0), h);
        assert!(c.stable);
        assert!((c.gain_margin - std::f64::consts::PI / (2.0 * k)).abs() < 1e-3, "{c:?}");
        assert!((c.phase_margin - (90.0 - k.to_degrees())).abs() < 0.05, "{c:?}");
        // Above k = pi/2 the loop is unstable.
        let c = check_loop(
            &FopidParams::pid(0.0, 1.7, 0.0),
            &model(1.0, 1.0 - 0.5 * h, 1e-9, 0.0),
            h,
        );
        assert!(!c.stable, "{c:?}");
    }

    #[test]
    fn simc_is_robust_on_typical_models() {
        let h = 0.05;
        for m in [
            model(1.0, 0.5, 2.0, 0.5),
            model(2.0, 3.0, 1.0, 0.2),
            model(0.3, 0.1, 10.0, 1.0),
            model(5.0, 20.0, 3.0, 0.0),
        ] {
            let c = check_loop(&simc(&m, h, m.l + 0.5 * h), &m, h);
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
