//! The parallel FOPID of eq. 7, `C(s) = Kp + Ki s^-lambda + Kd s^mu`, sampled at `h`.
//! The PID is the same code with lambda = mu = 1.

use crate::fo::{Approximation, FoError, FractionalOperator, Settle};
use serde::{Deserialize, Serialize};

/// Gains and orders of eq. 7.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FopidParams {
    #[serde(rename = "Kp")]
    pub kp: f64,
    #[serde(rename = "Ki")]
    pub ki: f64,
    #[serde(rename = "Kd")]
    pub kd: f64,
    pub lambda: f64,
    pub mu: f64,
}

impl FopidParams {
    pub fn pid(kp: f64, ki: f64, kd: f64) -> Self {
        FopidParams {
            kp,
            ki,
            kd,
            lambda: 1.0,
            mu: 1.0,
        }
    }

    /// The same orders with `f` applied to each gain: a change of the unit of u (`g / K`) or of
    /// the controller's action (`-g`).
    pub fn map_gains(self, f: impl Fn(f64) -> f64) -> Self {
        FopidParams {
            kp: f(self.kp),
            ki: f(self.ki),
            kd: f(self.kd),
            ..self
        }
    }

    pub fn to_vec(self) -> Vec<f64> {
        vec![self.kp, self.ki, self.kd, self.lambda, self.mu]
    }

    /// From `[Kp, Ki, Kd]` (a PID) or `[Kp, Ki, Kd, lambda, mu]`.
    pub fn from_slice(v: &[f64]) -> Self {
        match v.len() {
            3 => Self::pid(v[0], v[1], v[2]),
            5 => FopidParams {
                kp: v[0],
                ki: v[1],
                kd: v[2],
                lambda: v[3],
                mu: v[4],
            },
            n => panic!("FOPID parameters take 3 or 5 values, got {n}"),
        }
    }
}

/// Output limits; while the output is held at a limit, the integral stops integrating an
/// error that would drive it further out (conditional integration anti-windup).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    pub min: f64,
    pub max: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Fopid {
    params: FopidParams,
    integral: FractionalOperator,
    derivative: FractionalOperator,
    limits: Option<Limits>,
}

/// The unlimited output's shares: `Kp e`, `Ki I^lambda e` and `Kd D^mu e`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shares {
    pub proportional: f64,
    pub integral: f64,
    pub derivative: f64,
}

impl Shares {
    /// The unlimited output (summed in the order the controller always summed it).
    #[inline]
    pub fn total(&self) -> f64 {
        self.proportional + self.integral + self.derivative
    }
}

impl Fopid {
    pub fn new(params: FopidParams, approximation: Approximation, h: f64) -> Result<Self, FoError> {
        check_params(&params)?;
        Ok(Fopid {
            params,
            integral: FractionalOperator::new(-params.lambda, approximation, h)?,
            derivative: FractionalOperator::new(params.mu, approximation, h)?,
            limits: None,
        })
    }

    pub fn with_limits(mut self, limits: Option<Limits>) -> Self {
        self.limits = limits;
        self
    }

    pub fn params(&self) -> FopidParams {
        self.params
    }

    /// New gains and orders; the operators keep their memory (see `fo`).
    pub fn set_params(&mut self, params: FopidParams) -> Result<(), FoError> {
        check_params(&params)?;
        self.integral.set_order(-params.lambda)?;
        self.derivative.set_order(params.mu)?;
        self.params = params;
        Ok(())
    }

    /// `set_params` for a controller whose error is `e` now: the operators whose order
    /// changes start sections at rest for `e` as `settle` says, so a bumpless change does
    /// not kick u at the next samples.
    pub fn set_params_at(&mut self, params: FopidParams, e: f64, settle: Settle) -> Result<(), FoError> {
        check_params(&params)?;
        self.integral.set_order_at(-params.lambda, e, settle)?;
        self.derivative.set_order_at(params.mu, e, settle)?;
        self.params = params;
        Ok(())
    }

    /// The control signal for the error `e` at the current sample, before limits.
    #[inline]
    pub fn unlimited_output(&self, e: f64) -> f64 {
        self.shares(e).total()
    }

    /// The three shares of the unlimited output for the error `e` now (each operator
    /// evaluated once, for a caller that needs a share and the whole).
    #[inline]
    pub fn shares(&self, e: f64) -> Shares {
        let p = &self.params;
        Shares {
            proportional: p.kp * e,
            integral: p.ki * self.integral.output(e),
            derivative: p.kd * self.derivative.output(e),
        }
    }

    /// The derivative's share of the output for the error `e` now, `Kd D^mu e`.
    pub fn derivative_term(&self, e: f64) -> f64 {
        self.params.kd * self.derivative.output(e)
    }

    #[inline]
    pub fn output(&self, e: f64) -> f64 {
        let u = self.unlimited_output(e);
        match self.limits {
            Some(l) => u.clamp(l.min, l.max),
            None => u,
        }
    }

    /// Advances the operators over one sample with `e` held.
    #[inline]
    pub fn advance(&mut self, e: f64) {
        let integrate = match self.limits {
            None => true,
            Some(l) => {
                let u = self.unlimited_output(e);
                let push = self.params.ki * e;
                !((u > l.max && push > 0.0) || (u < l.min && push < 0.0))
            }
        };
        if integrate {
            self.integral.advance(e);
        }
        self.derivative.advance(e);
    }

    /// `output` then `advance`.
    #[inline]
    pub fn step(&mut self, e: f64) -> f64 {
        let u = self.output(e);
        self.advance(e);
        u
    }

    /// The controller's transfer function `U(z)/E(z)` as realized (no limits): `Kp + Ki
    /// I(z) + Kd D(z)` with the discrete operators that run.
    pub fn response(&self, z: nalgebra::Complex<f64>) -> nalgebra::Complex<f64> {
        let p = &self.params;
        self.integral.response(z) * p.ki + self.derivative.response(z) * p.kd + p.kp
    }

    pub fn reset(&mut self) {
        self.integral.reset();
        self.derivative.reset();
    }

    /// Shifts the integral so that `unlimited_output(e)` equals `target` (bumpless change).
    /// Returns false when Ki or the integral's output gain is zero and nothing can move.
    pub fn match_output(&mut self, e: f64, target: f64) -> bool {
        let ki = self.params.ki;
        if ki == 0.0 {
            return false;
        }
        let missing = (target - self.unlimited_output(e)) / ki;
        self.integral.shift_output(missing)
    }

    pub fn memory(&self) -> (Vec<f64>, Vec<f64>) {
        (self.integral.memory(), self.derivative.memory())
    }

    pub fn set_memory(&mut self, integral: &[f64], derivative: &[f64]) -> Result<(), FoError> {
        self.integral.set_memory(integral)?;
        self.derivative.set_memory(derivative)
    }
}

fn check_params(p: &FopidParams) -> Result<(), FoError> {
    for (name, v) in [("Kp", p.kp), ("Ki", p.ki), ("Kd", p.kd)] {
        if !v.is_finite() {
            return Err(FoError::BadApproximation(format!("{name} must be finite, got {v}")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_is_the_textbook_sampled_pid() {
        // lambda = mu = 1: u = Kp e + Ki h sum_{j<k} e_j + Kd * filtered derivative.
        let h = 0.01;
        let mut c = Fopid::new(FopidParams::pid(2.0, 3.0, 0.0), Approximation::default(), h).unwrap();
        let mut sum = 0.0;
        for k in 0..100 {
            let e = (k as f64 * 0.1).sin();
            let u = c.step(e);
            assert!((u - (2.0 * e + 3.0 * sum)).abs() < 1e-12);
            sum += h * e;
        }
    }

    #[test]
    fn limits_and_anti_windup() {
        let h = 0.1;
        let limits = Some(Limits { min: -1.0, max: 1.0 });
        let mut c = Fopid::new(FopidParams::pid(0.5, 1.0, 0.0), Approximation::default(), h)
            .unwrap()
            .with_limits(limits);
        for _ in 0..100 {
            assert!(c.step(1.0) <= 1.0);
        }
        // The integral stopped near the limit instead of winding up to 10.
        assert!(c.unlimited_output(0.0) < 1.2, "{}", c.unlimited_output(0.0));
        // Reversing the error leaves saturation at once.
        assert!(c.step(-1.0) < 1.0);
    }

    /// The identified scenario's kick (seed 2): mu 0.47 -> 1 under e = 1.3. After the match
    /// u must stay where it was at the next samples too (e held: only the integral moves,
    /// by Ki e h a sample); with the derivative's new section started at zero instead of at
    /// rest, the next sample's u moved by Kd e / h-sized amounts.
    #[test]
    fn a_bumpless_order_change_does_not_kick_at_the_next_sample() {
        let h = 0.05;
        let old = FopidParams {
            kp: 0.54,
            ki: 0.49,
            kd: 0.3,
            lambda: 0.9935,
            mu: 0.4435,
        };
        let new = FopidParams {
            kp: 0.8,
            ki: 0.53,
            kd: 0.35,
            lambda: 1.0,
            mu: 1.0,
        };
        let run = |settled: bool| {
            let mut c = Fopid::new(old, Approximation::default(), h).unwrap();
            let e = 1.3;
            for _ in 0..16 {
                c.advance(e);
            }
            let before = c.unlimited_output(e);
            if settled {
                c.set_params_at(new, e, Settle::StructureChange).unwrap();
            } else {
                c.set_params(new).unwrap();
            }
            c.match_output(e, before);
            assert!((c.unlimited_output(e) - before).abs() < 1e-9);
            let mut worst: f64 = 0.0;
            let mut last = before;
            for _ in 0..5 {
                c.advance(e);
                let u = c.unlimited_output(e);
                worst = worst.max((u - last).abs());
                last = u;
            }
            worst
        };
        let (kicked, settled) = (run(false), run(true));
        assert!(settled < 2.0 * 0.53 * 1.3 * h, "settled: u moved {settled} in a sample");
        assert!(
            kicked > 10.0 * settled,
            "the unsettled change should kick ({kicked} vs {settled})"
        );
    }

    /// A jump of the orders within the same structure (mu 0.44 -> 0.87, lambda 0.9935 ->
    /// 0.9988: the identified scenario's seed 2 with noise) under e = 12 held: matched, u then
    /// moves only by the integral's ramp. The states of the old realization carried to the
    /// new one are no rest: the derivative read -312 and the matched integral held its
    /// negative as it decayed.
    #[test]
    fn a_jump_of_the_orders_starts_them_at_rest() {
        let h = 0.05;
        let old = FopidParams {
            kp: 0.54,
            ki: 0.49,
            kd: 0.1,
            lambda: 0.9935,
            mu: 0.4435,
        };
        let new = FopidParams {
            kp: 0.55,
            ki: 0.057,
            kd: 1.13,
            lambda: 0.9988,
            mu: 0.87,
        };
        let e = 12.0;
        let run = |at_rest: bool| {
            let mut c = Fopid::new(old, Approximation::default(), h).unwrap();
            for _ in 0..600 {
                c.advance(e);
            }
            let before = c.unlimited_output(e);
            if at_rest {
                c.set_params_at(new, e, Settle::AnyChange).unwrap();
            } else {
                c.set_params_at(new, e, Settle::StructureChange).unwrap();
            }
            c.match_output(e, before);
            for _ in 0..100 {
                c.advance(e);
            }
            // What the new integral adds over 5 s of e held, about Ki e t.
            c.unlimited_output(e) - before - new.ki * e * 5.0
        };
        let (carried, at_rest) = (run(false), run(true));
        assert!(
            at_rest.abs() < 0.5,
            "at rest: u moved {at_rest} beyond the integral's ramp in 5 s"
        );
        assert!(
            carried.abs() > 10.0,
            "carried states should drift ({carried} vs {at_rest})"
        );
    }

    #[test]
    fn bumpless_match() {
        let h = 0.05;
        let mut c = Fopid::new(
            FopidParams {
                kp: 1.0,
                ki: 0.5,
                kd: 0.2,
                lambda: 0.9,
                mu: 0.6,
            },
            Approximation::default(),
            h,
        )
        .unwrap();
        for _ in 0..40 {
            c.step(0.3);
        }
        let before = c.output(0.3);
        c.set_params(FopidParams {
            kp: 3.0,
            ki: 1.5,
            kd: 0.1,
            lambda: 1.1,
            mu: 0.4,
        })
        .unwrap();
        assert!((c.output(0.3) - before).abs() > 1e-3);
        assert!(c.match_output(0.3, before));
        assert!((c.output(0.3) - before).abs() < 1e-9);
    }
}
