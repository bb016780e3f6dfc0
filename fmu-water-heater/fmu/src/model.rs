//! The `WaterHeater` co-simulation model: the adapter between the heater's physics
//! (`water-heater-science`, which knows nothing of FMI) and the FMI layer (`fmi2-slave`),
//! safe Rust; `lib.rs` exports it as the C ABI.
//!
//! Inputs: the heating power demanded `P` (kW; the element gives it limited to
//! [0, `P_max`]), the flow `q` (L/s, >= 0) and the inlet temperature `T_in` (°C). Output: the
//! measured outlet temperature `T` (°C), and for the curious the chamber's temperature, the
//! power applied and the transport delay now. The heater starts at steady state for the
//! inputs it has at the end of initialization, or cold (`steadyStart` = false: the element
//! off, the water at `T_in`), as a loop whose controller's first u is a proportional kick
//! needs.

use fmi2_slave::{
    Causality, CoSimulation, InstantiateContext, LogMessage, ModelInfo, ModelResult, Unit, VarType, Variability,
    Variable,
};
use water_heater_science::{Inputs, Parameters, WaterHeater as Physics};

use Causality::{Input, Output, Parameter};
use VarType::{Boolean, Real};
use Variability::{Continuous, Fixed};

fmi2_slave::variables! {
    pub const VARIABLES in mod vr {
        P = 0 => Variable::named("P", Real, Input, Continuous)
            .start(0.0)
            .unit("kW")
            .describe("Heating power demanded (the controller's u); the element gives it limited to [0, P_max]"),
        Q = 1 => Variable::named("q", Real, Input, Continuous)
            .start(0.1)
            .unit("L/s")
            .describe("Flow through the heater, >= 0"),
        T_IN = 2 => Variable::named("T_in", Real, Input, Continuous)
            .start(15.0)
            .unit("degC")
            .describe("Inlet water temperature"),
        V_CHAMBER = 3 => Variable::named("V_chamber", Real, Parameter, Fixed)
            .start(Parameters::EXAMPLE.v_chamber)
            .unit("L")
            .describe("Volume of the well-mixed heating chamber, > 0"),
        V_PIPE = 4 => Variable::named("V_pipe", Real, Parameter, Fixed)
            .start(Parameters::EXAMPLE.v_pipe)
            .unit("L")
            .describe("Volume of the pipe from the chamber to the sensor (plug flow: the delay), >= 0"),
        TAU_ELEMENT = 5 => Variable::named("tau_element", Real, Parameter, Fixed)
            .start(Parameters::EXAMPLE.tau_element)
            .unit("s")
            .describe("Thermal lag of the heating element, >= 0"),
        TAU_SENSOR = 6 => Variable::named("tau_sensor", Real, Parameter, Fixed)
            .start(Parameters::EXAMPLE.tau_sensor)
            .unit("s")
            .describe("Lag of the temperature sensor, >= 0"),
        P_MAX = 7 => Variable::named("P_max", Real, Parameter, Fixed)
            .start(Parameters::EXAMPLE.p_max)
            .unit("kW")
            .describe("Rated power of the element, >= 0"),
        RHO_CP = 8 => Variable::named("rho_cp", Real, Parameter, Fixed)
            .start(Parameters::EXAMPLE.rho_cp)
            .unit("kJ/(L.K)")
            .describe("Volumetric heat capacity of the water, > 0"),
        STEADY_START = 9 => Variable::named("steadyStart", Boolean, Parameter, Fixed)
            .start(1.0)
            .describe("true: start at steady state for the inputs at the end of initialization; false: start cold (the element off, all water at T_in)"),
        T = 10 => Variable::named("T", Real, Output, Continuous)
            .depends_on(&[])
            .unit("degC")
            .describe("Measured outlet temperature (the sensor's)"),
        T_CHAMBER = 11 => Variable::named("T_chamber", Real, Output, Continuous)
            .depends_on(&[])
            .unit("degC")
            .describe("Temperature in the chamber"),
        P_APPLIED = 12 => Variable::named("P_applied", Real, Output, Continuous)
            .depends_on(&[vr::P])
            .unit("kW")
            .describe("Power the element is given: P limited to [0, P_max]"),
        DELAY = 13 => Variable::named("delay", Real, Output, Continuous)
            .depends_on(&[])
            .unit("s")
            .describe("Transport delay now: how long ago the water at the pipe's end left the chamber"),
    }
}

pub const INFO: ModelInfo = ModelInfo {
    model_name: "WaterHeater",
    model_identifier: "WaterHeater",
    description: "Inline electric water heater: element lag, mixed chamber with a time-varying flow, plug-flow pipe, sensor lag (the nonlinear process of examples/water-heater.toml)",
    version: env!("CARGO_PKG_VERSION"),
    generation_tool: concat!("fopid-fmu ", env!("CARGO_PKG_VERSION")),
    variables: VARIABLES,
    units: &[
        Unit {
            name: "kW",
            kg: 1,
            m: 2,
            s: -3,
            factor: 1000.0,
            ..Unit::ONE
        },
        Unit {
            name: "L/s",
            m: 3,
            s: -1,
            factor: 1e-3,
            ..Unit::ONE
        },
        Unit {
            name: "L",
            m: 3,
            factor: 1e-3,
            ..Unit::ONE
        },
        Unit {
            name: "degC",
            k: 1,
            offset: 273.15,
            ..Unit::ONE
        },
        Unit {
            name: "s",
            s: 1,
            ..Unit::ONE
        },
        Unit {
            name: "kJ/(L.K)",
            kg: 1,
            m: -1,
            s: -2,
            k: -1,
            factor: 1e6,
            ..Unit::ONE
        },
    ],
    log_categories: &[
        ("logStatusWarning", "Warnings"),
        ("logStatusError", "Errors"),
    ],
    default_experiment: (0.0, 600.0, 0.05),
};

pub struct WaterHeater {
    parameters: Parameters,
    steady_start: bool,
    inputs: Inputs,
    /// The physics from the end of initialization on.
    physics: Option<Physics>,
}

/// What fmi2GetFMUstate saves.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct HeaterState {
    parameters: Parameters,
    steady_start: bool,
    inputs: Inputs,
    physics: Option<Physics>,
}

impl WaterHeater {
    pub fn new() -> WaterHeater {
        WaterHeater {
            parameters: Parameters {
                v_chamber: start(vr::V_CHAMBER),
                v_pipe: start(vr::V_PIPE),
                tau_element: start(vr::TAU_ELEMENT),
                tau_sensor: start(vr::TAU_SENSOR),
                p_max: start(vr::P_MAX),
                rho_cp: start(vr::RHO_CP),
            },
            steady_start: start(vr::STEADY_START) != 0.0,
            inputs: Inputs {
                power: start(vr::P),
                flow: start(vr::Q),
                t_in: start(vr::T_IN),
            },
            physics: None,
        }
    }

    /// The heater as it starts at `time` for the current inputs (`steadyStart`).
    fn starting(&self, time: f64) -> ModelResult<Physics> {
        Ok(if self.steady_start {
            Physics::at_steady_state(self.parameters, self.inputs, time)?
        } else {
            Physics::cold(self.parameters, self.inputs, time)?
        })
    }

    /// An output of the physics now, or of the heater as it would start with the current
    /// inputs before initialization ends (what the outputs show in initialization mode).
    fn output(&self, of: impl Fn(&Physics) -> f64) -> ModelResult<f64> {
        match &self.physics {
            Some(p) => Ok(of(p)),
            None => Ok(of(&self.starting(0.0)?)),
        }
    }
}

impl Default for WaterHeater {
    fn default() -> Self {
        WaterHeater::new()
    }
}

impl CoSimulation for WaterHeater {
    type State = HeaterState;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn instantiate(_context: &InstantiateContext) -> ModelResult<Self> {
        Ok(WaterHeater::new())
    }

    fn get_real(&mut self, vr: u32) -> ModelResult<f64> {
        let p = &self.parameters;
        Ok(match vr {
            vr::P => self.inputs.power,
            vr::Q => self.inputs.flow,
            vr::T_IN => self.inputs.t_in,
            vr::V_CHAMBER => p.v_chamber,
            vr::V_PIPE => p.v_pipe,
            vr::TAU_ELEMENT => p.tau_element,
            vr::TAU_SENSOR => p.tau_sensor,
            vr::P_MAX => p.p_max,
            vr::RHO_CP => p.rho_cp,
            vr::P_APPLIED => self.inputs.power.clamp(0.0, p.p_max),
            vr::T => self.output(|h| h.sensor)?,
            vr::T_CHAMBER => self.output(|h| h.chamber)?,
            vr::DELAY => self.output(Physics::delay)?,
            _ => return Err(format!("no Real variable {vr}").into()),
        })
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult<()> {
        // Each parameter is checked alone, when it is set: a value the heater cannot have
        // is refused here, not at the end of initialization.
        let mut p = self.parameters;
        match vr {
            vr::P => self.inputs.power = value,
            vr::Q => {
                if value < 0.0 {
                    return Err(
                        format!("q = {value}: the flow must be >= 0 L/s (the heater does not run backwards)").into(),
                    );
                }
                self.inputs.flow = value;
            }
            vr::T_IN => self.inputs.t_in = value,
            vr::V_CHAMBER => p.v_chamber = value,
            vr::V_PIPE => p.v_pipe = value,
            vr::TAU_ELEMENT => p.tau_element = value,
            vr::TAU_SENSOR => p.tau_sensor = value,
            vr::P_MAX => p.p_max = value,
            vr::RHO_CP => p.rho_cp = value,
            _ => return Err(format!("Real variable {vr} cannot be set").into()),
        }
        if p != self.parameters {
            p.check()?;
            self.parameters = p;
        }
        Ok(())
    }

    fn exit_initialization(&mut self, start_time: f64) -> ModelResult<()> {
        self.physics = Some(self.starting(start_time)?);
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> ModelResult<()> {
        let physics = self.physics.as_mut().ok_or("the heater was not initialized")?;
        physics.advance(self.inputs, h)?;
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> ModelResult<bool> {
        match vr {
            vr::STEADY_START => Ok(self.steady_start),
            _ => Err(format!("no Boolean variable {vr}").into()),
        }
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult<()> {
        match vr {
            vr::STEADY_START => self.steady_start = value,
            _ => return Err(format!("Boolean variable {vr} cannot be set").into()),
        }
        Ok(())
    }

    fn reset(&mut self) -> ModelResult<()> {
        *self = WaterHeater::new();
        Ok(())
    }

    fn state(&self) -> HeaterState {
        HeaterState {
            parameters: self.parameters,
            steady_start: self.steady_start,
            inputs: self.inputs,
            physics: self.physics.clone(),
        }
    }

    fn set_state(&mut self, s: &HeaterState) -> ModelResult<()> {
        s.parameters.check()?;
        if let Some(p) = &s.physics {
            if p.pipe.len() > water_heater_science::PIPE_CELLS + 3 {
                return Err("the saved state's pipe holds more records than a heater keeps".into());
            }
        }
        self.parameters = s.parameters;
        self.steady_start = s.steady_start;
        self.inputs = s.inputs;
        self.physics = s.physics.clone();
        Ok(())
    }

    fn take_messages(&mut self) -> Vec<LogMessage> {
        Vec::new()
    }
}
