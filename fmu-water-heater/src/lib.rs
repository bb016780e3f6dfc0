//! An inline electric water heater, the nonlinear process behind `examples/water-heater.toml`:
//! water flows at q (L/s) through a well-mixed chamber heated by an element of power P (kW),
//! then through a pipe to a temperature sensor. Plain safe Rust, no FMI.
//!
//! - **Element**: the heat reaching the water lags the electrical power, `tau_e Pe' = P - Pe`,
//!   with P limited to [0, Pmax] (an element gives no negative power).
//! - **Chamber** (volume Vc): `rho_cp Vc Tc' = rho_cp q (T_in - Tc) + Pe`. At a constant flow
//!   its gain from Pe is `1 / (rho_cp q)` (°C per kW) and its lag `Vc / q`: the process is
//!   linear in P and T_in, nonlinear through q.
//! - **Pipe** (volume Vp), plug flow: the water leaving at t entered when the pipe's volume
//!   had passed since, `∫_{t-D}^{t} q dt = Vp`, so the delay follows the flow's history. The
//!   chamber's outlet is recorded against the volume passed, at most one record per
//!   `Vp / PIPE_CELLS` of volume: bounded memory whatever the flow or the step.
//! - **Sensor**: `tau_s Tm' = T_pipe - Tm`; Tm is the measured outlet temperature.
//!
//! Between two communication points the inputs are held (as an FMU's are). The element and
//! the chamber are integrated exactly (their equations are linear with constant
//! coefficients over a sub-step); the sensor exactly for an input linear over a sub-step.
//! Sub-steps are short enough that the water moves at most one pipe cell, and at most
//! `MAX_SUB_STEP` long.
#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The volumetric heat capacity of water, kJ/(L °C) (the example's `rho c_p`).
pub const RHO_CP_WATER: f64 = 4.186;

/// Pipe cells: the resolution of the delay is `Vp / PIPE_CELLS / q` (1 mL, 3.3 ms at
/// 0.3 L/s for the example's 0.4 L).
pub const PIPE_CELLS: usize = 400;

/// The longest sub-step (s): the sensor's input is taken as linear over a sub-step.
pub const MAX_SUB_STEP: f64 = 0.05;

/// The most sub-steps of one call of `advance`: a step of a day at a high flow is split
/// coarser (each sub-step moves more than a pipe cell) rather than taking minutes.
pub const MAX_SUB_STEPS: usize = 20_000;

/// The heater's construction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    /// Chamber volume (L), > 0.
    pub v_chamber: f64,
    /// Pipe volume from the chamber to the sensor (L), >= 0.
    pub v_pipe: f64,
    /// The element's thermal lag (s), >= 0.
    pub tau_element: f64,
    /// The sensor's lag (s), >= 0.
    pub tau_sensor: f64,
    /// The element's rated power (kW), >= 0: P is limited to [0, p_max].
    pub p_max: f64,
    /// Volumetric heat capacity of the fluid, kJ/(L °C), > 0.
    pub rho_cp: f64,
}

impl Parameters {
    /// The example's heater (`examples/water-heater.toml`).
    pub const EXAMPLE: Parameters = Parameters {
        v_chamber: 0.6,
        v_pipe: 0.4,
        tau_element: 2.0,
        tau_sensor: 1.5,
        p_max: 36.0,
        rho_cp: RHO_CP_WATER,
    };

    /// The first parameter that makes no heater, with what it must be.
    pub fn check(&self) -> Result<(), String> {
        let positive = [("V_chamber", self.v_chamber), ("rho_cp", self.rho_cp)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be a positive number, got {v}"));
            }
        }
        let non_negative = [
            ("V_pipe", self.v_pipe),
            ("tau_element", self.tau_element),
            ("tau_sensor", self.tau_sensor),
            ("P_max", self.p_max),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be a number >= 0, got {v}"));
            }
        }
        Ok(())
    }

    /// The small-signal model from P to Tm at a constant flow q > 0: gain (°C/kW), lags
    /// (element, chamber, sensor; s) and the transport delay (s), as the example writes them.
    pub fn linearized(&self, q: f64) -> (f64, [f64; 3], f64) {
        (
            1.0 / (self.rho_cp * q),
            [self.tau_element, self.v_chamber / q, self.tau_sensor],
            self.v_pipe / q,
        )
    }
}

/// The held inputs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Heating power demanded (kW); the element gives it limited to [0, Pmax].
    pub power: f64,
    /// Flow (L/s), >= 0.
    pub flow: f64,
    /// Inlet temperature (°C).
    pub t_in: f64,
}

/// One record of the chamber's outlet: the volume passed since the start (L), the time (s)
/// and the temperature (°C).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub volume: f64,
    pub time: f64,
    pub temperature: f64,
}

/// The heater's whole dynamic state (serializable: the FMU's saved state).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaterHeater {
    pub parameters: Parameters,
    /// Heat flow from the element into the water (kW).
    pub element: f64,
    /// Chamber (and chamber outlet) temperature (°C).
    pub chamber: f64,
    /// The measured outlet temperature (°C).
    pub sensor: f64,
    /// Volume passed through the chamber since the start (L).
    pub volume: f64,
    pub time: f64,
    /// The chamber's outlet over the last pipe volume, oldest first (see `pipe_outlet`).
    pub pipe: VecDeque<Record>,
}

/// `expm1(x) / x`, 1 at 0.
fn phi(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        1.0 + 0.5 * x
    } else {
        x.exp_m1() / x
    }
}

/// `∫_0^t exp(-a (t - s)) exp(-b s) ds`, for a, b >= 0 (b may be infinite: 0), without
/// overflow or cancellation.
fn convolved_decays(a: f64, b: f64, t: f64) -> f64 {
    if b.is_infinite() || a.is_infinite() {
        return 0.0;
    }
    let (slow, fast) = if a <= b { (a, b) } else { (b, a) };
    (-slow * t).exp() * t * phi(-(fast - slow) * t)
}

/// A first-order lag `tau y' = u - y` over `dt`, with u linear from `u0` to `u1`.
fn lag_with_ramp(y0: f64, u0: f64, u1: f64, tau: f64, dt: f64) -> f64 {
    if tau <= 0.0 {
        return u1;
    }
    let x = dt / tau;
    let decay = (-x).exp();
    // (1 - e^-x) / x, the ramp's lag.
    let lagged = phi(-x);
    u1 - (u1 - u0) * lagged + (y0 - u0) * decay
}

impl WaterHeater {
    /// At steady state for `inputs` (the chamber at `T_in + P / (rho_cp q)`, the pipe and the
    /// sensor at the same temperature); with no flow the water is at the inlet temperature.
    pub fn at_steady_state(parameters: Parameters, inputs: Inputs, time: f64) -> Result<WaterHeater, String> {
        parameters.check()?;
        check_inputs(&inputs)?;
        let power = inputs.power.clamp(0.0, parameters.p_max);
        let chamber = if inputs.flow > 0.0 {
            inputs.t_in + power / (parameters.rho_cp * inputs.flow)
        } else {
            inputs.t_in
        };
        let mut pipe = VecDeque::with_capacity(PIPE_CELLS + 3);
        // The pipe full of water at the chamber's temperature, as if the flow had been
        // steady: records one cell apart from a pipe volume back to now.
        for i in 0..=PIPE_CELLS {
            let volume = -parameters.v_pipe * (PIPE_CELLS - i) as f64 / PIPE_CELLS as f64;
            let entered = if inputs.flow > 0.0 {
                time + volume / inputs.flow
            } else {
                time
            };
            pipe.push_back(Record {
                volume,
                time: entered,
                temperature: chamber,
            });
        }
        Ok(WaterHeater {
            parameters,
            element: power,
            chamber,
            sensor: chamber,
            volume: 0.0,
            time,
            pipe,
        })
    }

    /// Cold: the element off and all the water at the inlet temperature, whatever the power
    /// demanded (a heater switched on at `time`).
    pub fn cold(parameters: Parameters, inputs: Inputs, time: f64) -> Result<WaterHeater, String> {
        // The steady state with the element off: everything at T_in, no heat flowing.
        WaterHeater::at_steady_state(parameters, Inputs { power: 0.0, ..inputs }, time)
    }

    /// The power the element is given for a demand (kW).
    pub fn applied_power(&self, demand: f64) -> f64 {
        demand.clamp(0.0, self.parameters.p_max)
    }

    /// The temperature leaving the pipe now (°C): the chamber's outlet when the volume
    /// passed was a pipe volume less, interpolated between records.
    pub fn pipe_outlet(&self) -> f64 {
        self.at_volume(self.volume - self.parameters.v_pipe).temperature
    }

    /// The transport delay now (s): how long ago the water leaving the pipe left the
    /// chamber (for the start's water, as if the start's flow had always been; with no flow
    /// at the start, the time since the start).
    pub fn delay(&self) -> f64 {
        self.time - self.at_volume(self.volume - self.parameters.v_pipe).time
    }

    /// The chamber's outlet at a volume mark, between the records around it (the newest
    /// record is the present).
    fn at_volume(&self, target: f64) -> Record {
        let now = Record {
            volume: self.volume,
            time: self.time,
            temperature: self.chamber,
        };
        if self.parameters.v_pipe == 0.0 {
            return now;
        }
        let mut before = self.pipe.front().copied().unwrap_or(now);
        if target <= before.volume {
            return before;
        }
        for r in self.pipe.iter().skip(1).copied().chain(std::iter::once(now)) {
            if r.volume >= target {
                let span = r.volume - before.volume;
                let f = if span > 0.0 {
                    (target - before.volume) / span
                } else {
                    1.0
                };
                return Record {
                    volume: target,
                    time: before.time + f * (r.time - before.time),
                    temperature: before.temperature + f * (r.temperature - before.temperature),
                };
            }
            before = r;
        }
        now
    }

    /// Advances by `h` > 0 under held inputs.
    pub fn advance(&mut self, inputs: Inputs, h: f64) -> Result<(), String> {
        check_inputs(&inputs)?;
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("the step must be a positive number of seconds, got {h}"));
        }
        let p = self.parameters;
        let power = self.applied_power(inputs.power);
        let cell = p.v_pipe / PIPE_CELLS as f64;
        let mut longest = MAX_SUB_STEP;
        if inputs.flow > 0.0 && cell > 0.0 {
            longest = longest.min(cell / inputs.flow);
        }
        let n = ((h / longest).ceil() as usize).clamp(1, MAX_SUB_STEPS);
        let dt = h / n as f64;
        let a = inputs.flow / p.v_chamber;
        let b = 1.0 / (p.rho_cp * p.v_chamber);
        let beta = if p.tau_element > 0.0 {
            1.0 / p.tau_element
        } else {
            f64::INFINITY
        };
        let t0 = self.time;
        // The pipe's outlet at the sub-step's start: the last one's end, carried over.
        let mut outlet_before = self.pipe_outlet();
        for k in 0..n {
            let d = if beta.is_finite() { self.element - power } else { 0.0 };
            // The chamber, exactly, with the element's heat power + d exp(-beta s).
            let relax = -(-a * dt).exp_m1();
            self.chamber += relax * (inputs.t_in - self.chamber)
                + b * power * dt * phi(-a * dt)
                + b * d * convolved_decays(a, beta, dt);
            self.element = if beta.is_finite() {
                power + d * (-beta * dt).exp()
            } else {
                power
            };
            self.volume += inputs.flow * dt;
            // The last sub-step ends on the communication point itself.
            self.time = if k + 1 == n { t0 + h } else { t0 + (k + 1) as f64 * dt };
            self.record();
            let outlet_after = self.pipe_outlet();
            self.sensor = lag_with_ramp(self.sensor, outlet_before, outlet_after, p.tau_sensor, dt);
            outlet_before = outlet_after;
        }
        if ![self.chamber, self.element, self.sensor].iter().all(|v| v.is_finite()) {
            return Err(format!(
                "the heater's temperatures are no longer finite at t = {} s (flow {} L/s, power {} kW)",
                self.time, inputs.flow, power
            ));
        }
        Ok(())
    }

    /// Keeps the chamber's outlet against the volume passed: a record when a pipe cell has
    /// passed since the last, and none older than needed for the pipe's outlet.
    fn record(&mut self) {
        let p = self.parameters;
        let cell = p.v_pipe / PIPE_CELLS as f64;
        let last = self.pipe.back().map_or(f64::NEG_INFINITY, |r| r.volume);
        if self.volume - last >= cell || self.pipe.is_empty() {
            self.pipe.push_back(Record {
                volume: self.volume,
                time: self.time,
                temperature: self.chamber,
            });
        }
        // The outlet lies between the first two records at most: drop the older ones.
        let target = self.volume - p.v_pipe;
        while self.pipe.len() > 2 && self.pipe[1].volume <= target {
            self.pipe.pop_front();
        }
    }
}

fn check_inputs(inputs: &Inputs) -> Result<(), String> {
    if !inputs.power.is_finite() || !inputs.t_in.is_finite() {
        return Err("the power and the inlet temperature must be finite numbers".into());
    }
    if !(inputs.flow.is_finite() && inputs.flow >= 0.0) {
        return Err(format!("the flow must be a number >= 0 (L/s), got {}", inputs.flow));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(power: f64, flow: f64, t_in: f64) -> Inputs {
        Inputs { power, flow, t_in }
    }

    #[test]
    fn it_starts_and_stays_at_steady_state() {
        let u = inputs(10.0, 0.1, 15.0);
        let mut w = WaterHeater::at_steady_state(Parameters::EXAMPLE, u, 0.0).unwrap();
        let expected = 15.0 + 10.0 / (RHO_CP_WATER * 0.1);
        assert!((w.sensor - expected).abs() < 1e-12);
        for _ in 0..200 {
            w.advance(u, 0.05).unwrap();
        }
        assert!((w.sensor - expected).abs() < 1e-9, "{}", w.sensor);
        assert!((w.pipe_outlet() - expected).abs() < 1e-9);
    }

    #[test]
    fn a_cold_start_is_at_the_inlet_temperature_and_heats_up() {
        let mut w = WaterHeater::cold(Parameters::EXAMPLE, inputs(20.0, 0.1, 15.0), 0.0).unwrap();
        assert_eq!((w.sensor, w.chamber, w.element), (15.0, 15.0, 0.0));
        for _ in 0..2000 {
            w.advance(inputs(20.0, 0.1, 15.0), 0.05).unwrap();
        }
        assert!(
            (w.sensor - (15.0 + 20.0 / (RHO_CP_WATER * 0.1))).abs() < 1e-3,
            "{}",
            w.sensor
        );
    }

    #[test]
    fn the_power_is_limited_to_the_element() {
        let w = WaterHeater::at_steady_state(Parameters::EXAMPLE, inputs(-5.0, 0.1, 15.0), 0.0).unwrap();
        assert_eq!(w.element, 0.0);
        assert_eq!(w.sensor, 15.0);
        assert_eq!(w.applied_power(100.0), 36.0);
    }

    #[test]
    fn the_delay_is_the_time_the_pipe_volume_took_to_pass() {
        // A flow that ramps: the delay is where the integral of q over it is V_pipe.
        let p = Parameters::EXAMPLE;
        let mut w = WaterHeater::at_steady_state(p, inputs(5.0, 0.1, 15.0), 0.0).unwrap();
        let flow = |t: f64| 0.1 + 0.002 * t;
        let h = 0.01;
        let mut history = vec![(0.0, 0.0)];
        let mut volume = 0.0;
        for k in 0..6000 {
            let t = k as f64 * h;
            w.advance(inputs(5.0, flow(t), 15.0), h).unwrap();
            volume += flow(t) * h;
            history.push((t + h, volume));
        }
        // Find when the volume passed was V_pipe less than now.
        let target = volume - p.v_pipe;
        let i = history.iter().position(|&(_, v)| v >= target).unwrap();
        let (t0, v0) = history[i - 1];
        let (t1, v1) = history[i];
        let entered = t0 + (t1 - t0) * (target - v0) / (v1 - v0);
        let expected = w.time - entered;
        assert!((w.delay() - expected).abs() < 1e-3, "delay {} vs {expected}", w.delay());
        // At t = 60 s the flow is 0.22 L/s: about 0.4 / 0.22 = 1.8 s.
        assert!((1.7..1.9).contains(&expected), "{expected}");
    }

    #[test]
    fn the_pipe_keeps_a_bounded_number_of_records() {
        let mut w = WaterHeater::at_steady_state(Parameters::EXAMPLE, inputs(5.0, 0.3, 15.0), 0.0).unwrap();
        for k in 0..20_000 {
            // A flow that varies and a tiny step: many sub-steps, few records.
            let q = if k % 1000 < 500 { 0.3 } else { 1e-6 };
            w.advance(inputs(5.0 + (k % 7) as f64, q, 15.0), 1e-3).unwrap();
            assert!(w.pipe.len() <= PIPE_CELLS + 3, "{}", w.pipe.len());
        }
    }

    #[test]
    fn no_flow_heats_the_chamber_at_p_over_rho_cp_v() {
        let p = Parameters {
            tau_element: 0.0,
            ..Parameters::EXAMPLE
        };
        let mut w = WaterHeater::at_steady_state(p, inputs(0.0, 0.0, 15.0), 0.0).unwrap();
        w.advance(inputs(6.0, 0.0, 15.0), 10.0).unwrap();
        let rise = 6.0 * 10.0 / (RHO_CP_WATER * 0.6);
        assert!((w.chamber - 15.0 - rise).abs() < 1e-9, "{}", w.chamber);
        // Nothing flows: the pipe's outlet and the sensor stay where they were.
        assert_eq!(w.pipe_outlet(), 15.0);
        assert!((w.sensor - 15.0).abs() < 1e-12);
    }

    #[test]
    fn one_long_step_and_many_short_ones_agree() {
        let u = inputs(20.0, 0.15, 12.0);
        let start = inputs(5.0, 0.15, 12.0);
        let mut long = WaterHeater::at_steady_state(Parameters::EXAMPLE, start, 0.0).unwrap();
        let mut short = long.clone();
        long.advance(u, 3.0).unwrap();
        for _ in 0..300 {
            short.advance(u, 0.01).unwrap();
        }
        assert!((long.chamber - short.chamber).abs() < 1e-9);
        // The pipe's outlet is interpolated between records a cell (1 mL, 7 ms here) apart,
        // placed differently by the two step patterns: microkelvins on a 2.7 K rise.
        assert!(
            (long.sensor - short.sensor).abs() < 1e-5,
            "{} {}",
            long.sensor,
            short.sensor
        );
        assert!((long.time - 3.0).abs() < 1e-12);
    }

    #[test]
    fn bad_parameters_and_inputs_are_refused() {
        let bad = Parameters {
            v_chamber: 0.0,
            ..Parameters::EXAMPLE
        };
        assert!(bad.check().unwrap_err().contains("V_chamber"));
        let mut w = WaterHeater::at_steady_state(Parameters::EXAMPLE, inputs(1.0, 0.1, 15.0), 0.0).unwrap();
        assert!(w.advance(inputs(1.0, -0.1, 15.0), 0.05).unwrap_err().contains("flow"));
        assert!(w.advance(inputs(1.0, 0.1, 15.0), 0.0).is_err());
    }
}
