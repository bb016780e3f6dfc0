//! The `SoptdEstimator` co-simulation model: the adapter between the online identifier
//! (`soptd-estimator`, which knows nothing of FMI) and the FMI layer (`fmi2-slave`), safe
//! Rust; `lib.rs` exports it as the C ABI.
//!
//! Inputs: the controller's output `u` and the measured process output `y`, connected
//! beside any controller, and optionally the loop's set-point `r` (a change of it starts a
//! new experiment). Outputs: the identified SOPTD model `K`, `L`, `tau1`, `tau2` (to
//! connect to a scheduled controller's model inputs, the FopidController's of the same
//! names), `valid`, `identified` and the fit's measures. The outputs change only at
//! fmi2DoStep (no direct feedthrough): a step from t uses the samples up to t.

use fmi2_slave::{
    Causality, CoSimulation, InstantiateContext, LogMessage, ModelInfo, ModelResult, Unit, VarType, Variability,
    Variable,
};
use plant_science::SoptdModel;
use soptd_estimator::{Estimator, Settings};

use Causality::{Input, Output, Parameter};
use VarType::{Boolean, Integer, Real};
use Variability::{Continuous, Discrete, Fixed};

const DEFAULT: Settings = Settings::DEFAULT;

fmi2_slave::variables! {
    pub const VARIABLES in mod vr {
        U = 0 => Variable::named("u", Real, Input, Continuous)
            .start(0.0)
            .describe("The process input as applied (the controller's output, held over each step)"),
        Y = 1 => Variable::named("y", Real, Input, Continuous)
            .start(0.0)
            .describe("The measured process output"),
        SAMPLE_PERIOD = 2 => Variable::named("samplePeriod", Real, Parameter, Fixed)
            .start(DEFAULT.sample_period)
            .unit("s")
            .describe("Period of the identification grid (any communication step is resampled to it), > 0"),
        BANDWIDTH = 3 => Variable::named("bandwidth", Real, Parameter, Fixed)
            .start(DEFAULT.bandwidth)
            .unit("rad/s")
            .describe("Bandwidth of the state-variable filter, about the loop's crossover; bandwidth * samplePeriod <= 1"),
        MAX_DELAY = 4 => Variable::named("maxDelay", Real, Parameter, Fixed)
            .start(DEFAULT.max_delay)
            .unit("s")
            .describe("Largest delay the bank considers, >= 0 (maxDelay / samplePeriod <= 65533)"),
        DELAYS = 5 => Variable::named("delays", Integer, Parameter, Fixed)
            .start(DEFAULT.delays as f64)
            .describe("Candidate delays in the bank, 0 to maxDelay quadratically spaced, 2 to 256"),
        MEMORY = 6 => Variable::named("memory", Real, Parameter, Fixed)
            .start(DEFAULT.memory)
            .unit("s")
            .describe("Time constant of forgetting, in seconds of excited data (nothing is forgotten at rest), > 0"),
        FIT_TOLERANCE = 7 => Variable::named("fitTolerance", Real, Parameter, Fixed)
            .start(DEFAULT.fit_tolerance)
            .describe("Largest residual of a valid fit, as a fraction of the excited data's variance, > 0"),
        GAIN_TOLERANCE = 8 => Variable::named("gainTolerance", Real, Parameter, Fixed)
            .start(DEFAULT.gain_tolerance)
            .describe("Largest relative standard error of K in a valid fit, > 0"),
        MIN_EXCITED_TIME = 9 => Variable::named("minExcitedTime", Real, Parameter, Fixed)
            .start(DEFAULT.min_excited_time)
            .unit("s")
            .describe("Least excited data in memory for a valid fit, >= 0"),
        K0 = 10 => Variable::named("K0", Real, Parameter, Fixed)
            .start(DEFAULT.initial.k)
            .describe("Model output before the first valid estimate: the gain, != 0"),
        L0 = 11 => Variable::named("L0", Real, Parameter, Fixed)
            .start(DEFAULT.initial.l)
            .unit("s")
            .describe("Model output before the first valid estimate: the delay, >= 0"),
        TAU1_0 = 12 => Variable::named("tau1_0", Real, Parameter, Fixed)
            .start(DEFAULT.initial.tau1)
            .unit("s")
            .describe("Model output before the first valid estimate: the first time constant, >= 0"),
        TAU2_0 = 13 => Variable::named("tau2_0", Real, Parameter, Fixed)
            .start(DEFAULT.initial.tau2)
            .unit("s")
            .describe("Model output before the first valid estimate: the second time constant, >= 0"),
        K = 14 => Variable::named("K", Real, Output, Discrete)
            .depends_on(&[])
            .describe("Identified SOPTD gain (eq. 2): the last valid estimate, or K0 before one"),
        L = 15 => Variable::named("L", Real, Output, Discrete)
            .depends_on(&[])
            .unit("s")
            .describe("Identified SOPTD delay"),
        TAU1 = 16 => Variable::named("tau1", Real, Output, Discrete)
            .depends_on(&[])
            .unit("s")
            .describe("Identified SOPTD time constant, the larger"),
        TAU2 = 17 => Variable::named("tau2", Real, Output, Discrete)
            .depends_on(&[])
            .unit("s")
            .describe("Identified SOPTD time constant, the smaller"),
        VALID = 18 => Variable::named("valid", Boolean, Output, Discrete)
            .depends_on(&[])
            .describe("true: the latest fit passed every check and is the model output; false: the last good model is held"),
        IDENTIFIED = 19 => Variable::named("identified", Boolean, Output, Discrete)
            .depends_on(&[])
            .describe("true once the model output comes from data (not K0, L0, tau1_0, tau2_0)"),
        FIT_ERROR = 20 => Variable::named("fitError", Real, Output, Continuous)
            .depends_on(&[])
            .describe("Residual of the latest fit over the variance of the excited data in memory (1: nothing explained)"),
        GAIN_ERROR = 21 => Variable::named("gainError", Real, Output, Continuous)
            .depends_on(&[])
            .describe("Relative standard error of the latest fit's K (the confidence)"),
        EXCITED_TIME = 22 => Variable::named("excitedTime", Real, Output, Continuous)
            .depends_on(&[])
            .unit("s")
            .describe("Excited data in memory, s (the measure of excitation; at most about memory)"),
        R = 23 => Variable::named("r", Real, Input, Continuous)
            .start(0.0)
            .describe("The loop's set-point (optional): a change starts a new experiment, the data before it keep 2 % of their weight; unconnected, only 5 s of rest starts one"),
        START_AT_REST = 24 => Variable::named("startAtRest", Boolean, Parameter, Fixed)
            .start(0.0)
            .describe("true: before the first step the process rested under u = uRest (a cold start, e.g. a plant simulated from its initial state), and the first step is identified; false: under the first u (a bumpless start), and the filters' first 12/bandwidth s are not fitted"),
        U_REST = 25 => Variable::named("uRest", Real, Parameter, Fixed)
            .start(0.0)
            .describe("The input the process rested under before the first step, when startAtRest"),
    }
}

pub const INFO: ModelInfo = ModelInfo {
    model_name: "SoptdEstimator",
    model_identifier: "SoptdEstimator",
    description: "Online closed-loop identification of the SOPTD model of eq. 2 from u and y: state-variable-filter least squares with a bank of delays, excitation-gated forgetting, the last good model held",
    version: env!("CARGO_PKG_VERSION"),
    generation_tool: concat!("fopid-fmu ", env!("CARGO_PKG_VERSION")),
    variables: VARIABLES,
    units: &[
        Unit {
            name: "s",
            s: 1,
            ..Unit::ONE
        },
        Unit {
            name: "rad/s",
            s: -1,
            ..Unit::ONE
        },
    ],
    log_categories: &[
        ("logStatusWarning", "Warnings"),
        ("logStatusError", "Errors"),
    ],
    default_experiment: (0.0, 600.0, 0.05),
};

pub struct SoptdEstimator {
    settings: Settings,
    u: f64,
    y: f64,
    r: f64,
    /// uRest, kept while startAtRest is false (the settings' rest input is then None).
    u_rest: f64,
    /// The identifier from the end of initialization on.
    estimator: Option<Estimator>,
}

/// What fmi2GetFMUstate saves.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct EstimatorState {
    settings: Settings,
    u: f64,
    y: f64,
    #[serde(default)]
    r: f64,
    #[serde(default)]
    u_rest: f64,
    estimator: Option<Estimator>,
}

impl SoptdEstimator {
    pub fn new() -> SoptdEstimator {
        SoptdEstimator {
            settings: Settings {
                sample_period: start(vr::SAMPLE_PERIOD),
                bandwidth: start(vr::BANDWIDTH),
                max_delay: start(vr::MAX_DELAY),
                delays: start(vr::DELAYS) as usize,
                memory: start(vr::MEMORY),
                fit_tolerance: start(vr::FIT_TOLERANCE),
                gain_tolerance: start(vr::GAIN_TOLERANCE),
                min_excited_time: start(vr::MIN_EXCITED_TIME),
                initial: SoptdModel {
                    k: start(vr::K0),
                    l: start(vr::L0),
                    tau1: start(vr::TAU1_0),
                    tau2: start(vr::TAU2_0),
                },
                rest_input: (start(vr::START_AT_REST) != 0.0).then_some(start(vr::U_REST)),
            },
            u: start(vr::U),
            y: start(vr::Y),
            r: start(vr::R),
            u_rest: start(vr::U_REST),
            estimator: None,
        }
    }

    /// The model output: the estimator's, or the initial model before initialization ends.
    fn model(&self) -> SoptdModel {
        self.estimator.as_ref().map_or(self.settings.initial, Estimator::model)
    }
}

impl Default for SoptdEstimator {
    fn default() -> Self {
        SoptdEstimator::new()
    }
}

/// Refuses a parameter value that no setting allows, whatever the others are.
fn check_alone(name: &str, value: f64, zero_allowed: bool) -> ModelResult<()> {
    let ok = value.is_finite() && (value > 0.0 || (zero_allowed && value == 0.0));
    if ok {
        Ok(())
    } else {
        let bound = if zero_allowed { ">= 0" } else { "> 0" };
        Err(format!("{name} = {value}: must be finite and {bound}").into())
    }
}

impl CoSimulation for SoptdEstimator {
    type State = EstimatorState;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn instantiate(_context: &InstantiateContext) -> ModelResult<Self> {
        Ok(SoptdEstimator::new())
    }

    fn get_real(&mut self, vr: u32) -> ModelResult<f64> {
        let s = &self.settings;
        let e = self.estimator.as_ref();
        let m = self.model();
        Ok(match vr {
            vr::U => self.u,
            vr::Y => self.y,
            vr::R => self.r,
            vr::SAMPLE_PERIOD => s.sample_period,
            vr::BANDWIDTH => s.bandwidth,
            vr::MAX_DELAY => s.max_delay,
            vr::MEMORY => s.memory,
            vr::FIT_TOLERANCE => s.fit_tolerance,
            vr::GAIN_TOLERANCE => s.gain_tolerance,
            vr::MIN_EXCITED_TIME => s.min_excited_time,
            vr::K0 => s.initial.k,
            vr::L0 => s.initial.l,
            vr::TAU1_0 => s.initial.tau1,
            vr::TAU2_0 => s.initial.tau2,
            vr::U_REST => self.u_rest,
            vr::K => m.k,
            vr::L => m.l,
            vr::TAU1 => m.tau1,
            vr::TAU2 => m.tau2,
            vr::FIT_ERROR => e.map_or(1.0, Estimator::fit_error),
            // f64::MAX before any fit: "no confidence" as a finite number (a plot or a CSV
            // reader may not take an infinity).
            vr::GAIN_ERROR => e.map_or(f64::MAX, Estimator::gain_error),
            vr::EXCITED_TIME => e.map_or(0.0, Estimator::excited_time),
            _ => return Err(format!("no Real variable {vr}").into()),
        })
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult<()> {
        let s = &mut self.settings;
        match vr {
            vr::U => self.u = value,
            vr::Y => self.y = value,
            vr::R => self.r = value,
            vr::SAMPLE_PERIOD => {
                check_alone("samplePeriod", value, false)?;
                s.sample_period = value;
            }
            vr::BANDWIDTH => {
                check_alone("bandwidth", value, false)?;
                s.bandwidth = value;
            }
            vr::MAX_DELAY => {
                check_alone("maxDelay", value, true)?;
                s.max_delay = value;
            }
            vr::MEMORY => {
                check_alone("memory", value, false)?;
                s.memory = value;
            }
            vr::FIT_TOLERANCE => {
                check_alone("fitTolerance", value, false)?;
                s.fit_tolerance = value;
            }
            vr::GAIN_TOLERANCE => {
                check_alone("gainTolerance", value, false)?;
                s.gain_tolerance = value;
            }
            vr::MIN_EXCITED_TIME => {
                check_alone("minExcitedTime", value, true)?;
                s.min_excited_time = value;
            }
            vr::U_REST => {
                if !value.is_finite() {
                    return Err(format!("uRest = {value}: must be finite").into());
                }
                self.u_rest = value;
                if s.rest_input.is_some() {
                    s.rest_input = Some(value);
                }
            }
            vr::K0 | vr::L0 | vr::TAU1_0 | vr::TAU2_0 => {
                let mut m = s.initial;
                match vr {
                    vr::K0 => m.k = value,
                    vr::L0 => m.l = value,
                    vr::TAU1_0 => m.tau1 = value,
                    _ => m.tau2 = value,
                }
                if vr == vr::K0 && value == 0.0 {
                    return Err("K0 = 0: the initial model's gain must be != 0".into());
                }
                // tau1_0 = tau2_0 = 0 is refused only together (at the end of
                // initialization): one may be set to 0 before the other is raised.
                if m.l < 0.0 || m.tau1 < 0.0 || m.tau2 < 0.0 {
                    return Err(format!("{value}: the initial model's L and time constants must be >= 0").into());
                }
                s.initial = m;
            }
            _ => return Err(format!("Real variable {vr} cannot be set").into()),
        }
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> ModelResult<i32> {
        match vr {
            vr::DELAYS => Ok(self.settings.delays as i32),
            _ => Err(format!("no Integer variable {vr}").into()),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult<()> {
        match vr {
            vr::DELAYS => {
                if !(2..=256).contains(&value) {
                    return Err(format!("delays = {value}: the bank holds 2 to 256 candidates").into());
                }
                self.settings.delays = value as usize;
                Ok(())
            }
            _ => Err(format!("Integer variable {vr} cannot be set").into()),
        }
    }

    fn get_boolean(&mut self, vr: u32) -> ModelResult<bool> {
        let e = self.estimator.as_ref();
        match vr {
            vr::VALID => Ok(e.is_some_and(Estimator::valid)),
            vr::IDENTIFIED => Ok(e.is_some_and(Estimator::identified)),
            vr::START_AT_REST => Ok(self.settings.rest_input.is_some()),
            _ => Err(format!("no Boolean variable {vr}").into()),
        }
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult<()> {
        match vr {
            vr::START_AT_REST => {
                self.settings.rest_input = value.then_some(self.u_rest);
                Ok(())
            }
            _ => Err(format!("Boolean variable {vr} cannot be set").into()),
        }
    }

    fn exit_initialization(&mut self, _start_time: f64) -> ModelResult<()> {
        self.estimator = Some(Estimator::new(self.settings).map_err(|e| e.to_string())?);
        Ok(())
    }

    fn do_step(&mut self, t: f64, _h: f64) -> ModelResult<()> {
        let e = self.estimator.as_mut().ok_or("the estimator was not initialized")?;
        // The samples at t (the inputs set for this step); a refused sample changes nothing.
        e.sample_with_setpoint(t, self.u, self.y, self.r)
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    fn reset(&mut self) -> ModelResult<()> {
        *self = SoptdEstimator::new();
        Ok(())
    }

    fn state(&self) -> EstimatorState {
        EstimatorState {
            settings: self.settings,
            u: self.u,
            y: self.y,
            r: self.r,
            u_rest: self.u_rest,
            estimator: self.estimator.clone(),
        }
    }

    fn set_state(&mut self, s: &EstimatorState) -> ModelResult<()> {
        if let Some(e) = &s.estimator {
            e.check_state().map_err(|e| e.to_string())?;
        }
        self.settings = s.settings;
        self.u = s.u;
        self.y = s.y;
        self.r = s.r;
        self.u_rest = s.u_rest;
        self.estimator = s.estimator.clone();
        Ok(())
    }

    fn take_messages(&mut self) -> Vec<LogMessage> {
        Vec::new()
    }
}
