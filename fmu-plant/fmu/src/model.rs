//! The `TestBenchPlant` co-simulation model: the adapter between the plant science
//! (`fmu-plant`, which knows nothing of FMI) and the FMI layer (`fmi2-slave`), safe Rust;
//! `lib.rs` exports it as the C ABI.
//!
//! Inputs `u`, `family` (0 = the SOPTD model of the `soptd_*` parameters, 1-4 = P1-P4,
//! 5 = a user's operating point) and `plantParameter` (n, alpha or T; the point's number
//! 1-N for family 5). The operating points are `resources/processes.json`, which
//! `fopid design` writes: the user's processes and their reductions (the FMU shipped for
//! the test bench has none). Outputs `y` and the current process's reduced SOPTD
//! model `K`, `L`, `tau1`, `tau2` (the supervisor of the paper's Fig. 2): the shipped table
//! for grid values, an on-line reduction (eq. 1, default options) for any other value.
//!
//! A switch takes effect at the communication point where the new `family` or
//! `plantParameter` is first used (the next fmi2DoStep or read of an output), so a master
//! may set the two one after the other. The process selected at initialization starts from
//! zero state (y = 0); at a later switch `switchMode` says what the new process starts from:
//! 1 (default) at rest under the current input u (so y stays continuous when the loop is at
//! rest and the DC gains agree, as they do on the test bench), 0 from zero state.

use fmi2_slave::{
    Causality, CoSimulation, InstantiateContext, LogMessage, ModelInfo, ModelResult, Unit, VarType, Variability,
    Variable,
};
use plant_science::points::{OperatingPointEntry, OperatingPoints};
use plant_science::process::{Family, Plant, Process, SoptdModel, OPERATING_POINT_FAMILY};
use plant_science::reduction::{reduce, ReductionOptions};
use plant_science::sim::ProcessSimulator;
use serde::{Deserialize, Serialize};

const SELECTION: &[u32] = &[vr::FAMILY, vr::PARAMETER];

use Causality::{Input, Output, Parameter};
use VarType::{Integer, Real};
use Variability::{Continuous, Discrete, Fixed, Tunable};

fmi2_slave::variables! {
    pub const VARIABLES in mod vr {
        U = 0 => Variable::named("u", Real, Input, Continuous)
            .start(0.0)
            .describe("Process input (the controller's output), held over each step"),
        FAMILY = 1 => Variable::named("family", Integer, Input, Discrete)
            .start(1.0)
            .range(0.0, 5.0)
            .describe("Process: 0 = SOPTD from the soptd_* parameters, 1-4 = P1-P4 (eqs. 3-6), 5 = operating point plantParameter of resources/processes.json"),
        PARAMETER = 2 => Variable::named("plantParameter", Real, Input, Discrete)
            .start(3.0)
            .describe("n of P1 (integer, 1-40), alpha of P2 (0.01-1) or P4 (0-1.5), T of P3 (0.001-20), the operating point's number (1-N) for family 5"),
        SOPTD_K = 3 => Variable::named("soptd_K", Real, Parameter, Tunable)
            .start(SoptdModel::DEFAULT_START.k)
            .describe("Gain K of the SOPTD process (family 0)"),
        SOPTD_L = 4 => Variable::named("soptd_L", Real, Parameter, Tunable)
            .start(SoptdModel::DEFAULT_START.l)
            .unit("s")
            .describe("Delay L of the SOPTD process (family 0)"),
        SOPTD_TAU1 = 5 => Variable::named("soptd_tau1", Real, Parameter, Tunable)
            .start(SoptdModel::DEFAULT_START.tau1)
            .unit("s")
            .describe("Time constant tau1 of the SOPTD process (family 0)"),
        SOPTD_TAU2 = 6 => Variable::named("soptd_tau2", Real, Parameter, Tunable)
            .start(SoptdModel::DEFAULT_START.tau2)
            .unit("s")
            .describe("Time constant tau2 of the SOPTD process (family 0)"),
        SWITCH_MODE = 7 => Variable::named("switchMode", Integer, Parameter, Fixed)
            .start(1.0)
            .range(0.0, 1.0)
            .describe("State after a switch: 1 = at rest under the current u, 0 = zero"),
        Y = 10 => Variable::named("y", Real, Output, Continuous)
            .depends_on(&[])
            .describe("Process output"),
        K = 11 => Variable::named("K", Real, Output, Discrete)
            .depends_on(SELECTION)
            .describe("Gain of the current process's reduced SOPTD model"),
        L = 12 => Variable::named("L", Real, Output, Discrete)
            .depends_on(SELECTION)
            .unit("s")
            .describe("Delay of the reduced SOPTD model"),
        TAU1 = 13 => Variable::named("tau1", Real, Output, Discrete)
            .depends_on(SELECTION)
            .unit("s")
            .describe("First time constant of the reduced SOPTD model"),
        TAU2 = 14 => Variable::named("tau2", Real, Output, Discrete)
            .depends_on(SELECTION)
            .unit("s")
            .describe("Second time constant of the reduced SOPTD model"),
    }
}

pub const INFO: ModelInfo = ModelInfo {
    model_name: "TestBenchPlant",
    model_identifier: "TestBenchPlant",
    description:
        "Switchable test bench of higher-order processes P1-P4 (Das et al., 2011) with their reduced SOPTD models",
    version: env!("CARGO_PKG_VERSION"),
    generation_tool: concat!("fopid-fmu ", env!("CARGO_PKG_VERSION")),
    variables: VARIABLES,
    units: &[Unit {
        name: "s",
        s: 1,
        ..Unit::ONE
    }],
    log_categories: &[
        ("logEvents", "Process switches and on-line reductions"),
        ("logStatusWarning", "Warnings"),
        ("logStatusError", "Errors"),
    ],
    default_experiment: (0.0, 100.0, 0.05),
};

/// The most input changes the delay may hold (about 1.6 MB): a delay of 100 s at steps of
/// 1e-3 s still fits.
pub const MAX_PENDING_INPUTS: usize = 100_000;

/// The shipped reduced models of the grid, as in `data/reduced.json`.
#[derive(Clone, Debug, Deserialize)]
struct TableEntry {
    family: u8,
    parameter: f64,
    #[serde(rename = "K")]
    k: f64,
    #[serde(rename = "L")]
    l: f64,
    tau1: f64,
    tau2: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    family: i32,
    parameter: f64,
    soptd: [f64; 4],
    switch_mode: i32,
    u: f64,
    pending: bool,
    active: Option<(i32, f64, [f64; 4])>,
    reduced: [f64; 4],
    x: Vec<f64>,
    initial_input: f64,
    history: Vec<(f64, f64)>,
    time: f64,
}

pub struct TestBenchPlant {
    table: Vec<TableEntry>,
    points: OperatingPoints,
    family: i32,
    parameter: f64,
    soptd: [f64; 4],
    switch_mode: i32,
    u: f64,
    /// The selection changed since it was last applied.
    pending: bool,
    /// The selection the simulator runs: (family, parameter, SOPTD parameters).
    active: Option<(i32, f64, [f64; 4])>,
    reduced: SoptdModel,
    sim: Option<ProcessSimulator>,
    messages: Vec<LogMessage>,
    /// The communication time (the start until the first step): a switch applied by a
    /// getter between steps is logged with it.
    time: f64,
}

impl TestBenchPlant {
    /// The plant with the test bench's table (`reduced.json`) and, when given, a user's
    /// operating points (`processes.json`).
    pub fn new(table_json: &str, points_json: Option<&str>) -> ModelResult<Self> {
        let table: Vec<TableEntry> =
            serde_json::from_str(table_json).map_err(|e| format!("reduced.json is corrupt: {e}"))?;
        let points = match points_json {
            Some(text) => serde_json::from_str(text).map_err(|e| format!("processes.json is corrupt: {e}"))?,
            None => OperatingPoints::default(),
        };
        Ok(TestBenchPlant {
            table,
            points,
            family: start(vr::FAMILY) as i32,
            parameter: start(vr::PARAMETER),
            soptd: [vr::SOPTD_K, vr::SOPTD_L, vr::SOPTD_TAU1, vr::SOPTD_TAU2].map(start),
            switch_mode: start(vr::SWITCH_MODE) as i32,
            u: start(vr::U),
            pending: true,
            active: None,
            reduced: SoptdModel {
                k: 1.0,
                l: 0.0,
                tau1: 1.0,
                tau2: 0.0,
            },
            sim: None,
            messages: Vec::new(),
            time: 0.0,
        })
    }

    /// The selected operating point (family 5), by its number 1-N.
    fn selected_point(&self) -> Result<&OperatingPointEntry, String> {
        let n = self.points.points.len();
        if n == 0 {
            return Err(
                "family 5 plays a user's operating points, and this FMU has none (resources/processes.json \
                        is missing): use an FMU packaged by `fopid design`"
                    .into(),
            );
        }
        let p = self.parameter;
        if !(p.fract() == 0.0 && p >= 1.0 && p <= n as f64) {
            return Err(format!(
                "plantParameter = {p}: with family 5 it is the operating point's number, an integer 1-{n}"
            ));
        }
        Ok(&self.points.points[p as usize - 1])
    }

    /// The selected process: an operating point's, or the test bench's or SOPTD plant's.
    fn selected_process(&self) -> Result<Process, String> {
        if self.family as i64 == OPERATING_POINT_FAMILY {
            Ok(self.selected_point()?.process.clone())
        } else {
            Ok(self.selected_plant()?.process())
        }
    }

    fn selected_plant(&self) -> Result<Plant, String> {
        let family = Family::from_number(self.family as i64).map_err(|e| e.to_string())?;
        if family == Family::Soptd {
            let [k, l, tau1, tau2] = self.soptd;
            Plant::soptd(SoptdModel { k, l, tau1, tau2 }).map_err(|e| e.to_string())
        } else {
            Plant::test_bench(family, self.parameter).map_err(|e| e.to_string())
        }
    }

    fn reduced_model(&mut self, plant: &Plant) -> SoptdModel {
        match plant {
            Plant::Soptd(m) => *m,
            Plant::TestBench { family, parameter } => {
                let hit = self
                    .table
                    .iter()
                    .find(|e| e.family == family.number() && e.parameter == *parameter);
                match hit {
                    Some(e) => SoptdModel {
                        k: e.k,
                        l: e.l,
                        tau1: e.tau1,
                        tau2: e.tau2,
                    },
                    None => {
                        let r = reduce(&plant.process(), &ReductionOptions::default());
                        self.messages.push(LogMessage {
                            category: "logEvents",
                            warning: false,
                            text: format!(
                                "{plant} is not in the shipped table: reduced on line (J_nyquist = {:.3e})",
                                r.j_nyquist
                            ),
                        });
                        r.model
                    }
                }
            }
        }
    }

    /// Switches to the selected process if the selection changed.
    fn apply(&mut self, t: f64) -> ModelResult<()> {
        if !self.pending {
            return Ok(());
        }
        let (name, reduced) = if self.family as i64 == OPERATING_POINT_FAMILY {
            let p = self.selected_point()?;
            (format!("operating point {} ('{}')", self.parameter, p.name), None)
        } else {
            let plant = self.selected_plant()?;
            (plant.to_string(), Some(plant))
        };
        let process = self.selected_process()?;
        let key = (self.family, self.parameter, self.soptd);
        if self.active == Some(key) {
            self.pending = false;
            return Ok(());
        }
        let mut sim = ProcessSimulator::new(&process);
        // The first process starts from zero state; a switch follows switchMode.
        if self.active.is_some() && self.switch_mode == 1 {
            sim.set_rest(self.u);
        }
        self.reduced = match reduced {
            Some(plant) => self.reduced_model(&plant),
            None => self.selected_point()?.reduced,
        };
        if self.active.is_some() {
            let m = self.reduced;
            self.messages.push(LogMessage {
                category: "logEvents",
                warning: false,
                text: format!(
                    "t = {t}: switched to {name} (SOPTD K = {:.4}, L = {:.4}, tau1 = {:.4}, tau2 = {:.4})",
                    m.k, m.l, m.tau1, m.tau2
                ),
            });
        }
        self.sim = Some(sim);
        self.active = Some(key);
        self.pending = false;
        Ok(())
    }
}

impl CoSimulation for TestBenchPlant {
    type State = PlantState;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn instantiate(context: &InstantiateContext) -> ModelResult<Self> {
        let dir = context
            .resources
            .as_ref()
            .ok_or("no resource location: the plant needs resources/reduced.json")?;
        let path = dir.join("reduced.json");
        let text = std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let points_path = dir.join("processes.json");
        let points = match std::fs::read_to_string(&points_path) {
            Ok(text) => Some(text),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(format!("cannot read {}: {e}", points_path.display()).into()),
        };
        TestBenchPlant::new(&text, points.as_deref())
    }

    fn get_real(&mut self, vr: u32) -> ModelResult<f64> {
        if matches!(vr, vr::Y | vr::K | vr::L | vr::TAU1 | vr::TAU2) {
            self.apply(self.time)?;
        }
        Ok(match vr {
            vr::U => self.u,
            vr::PARAMETER => self.parameter,
            vr::SOPTD_K => self.soptd[0],
            vr::SOPTD_L => self.soptd[1],
            vr::SOPTD_TAU1 => self.soptd[2],
            vr::SOPTD_TAU2 => self.soptd[3],
            vr::Y => self.sim.as_ref().map_or(0.0, |s| s.output()),
            vr::K => self.reduced.k,
            vr::L => self.reduced.l,
            vr::TAU1 => self.reduced.tau1,
            vr::TAU2 => self.reduced.tau2,
            _ => return Err(format!("no Real variable {vr}").into()),
        })
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult<()> {
        match vr {
            vr::U => self.u = value,
            vr::PARAMETER => {
                self.pending |= value != self.parameter;
                self.parameter = value;
            }
            vr::SOPTD_K..=vr::SOPTD_TAU2 => {
                let i = (vr - vr::SOPTD_K) as usize;
                self.pending |= value != self.soptd[i];
                self.soptd[i] = value;
            }
            _ => return Err(format!("Real variable {vr} cannot be set").into()),
        }
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> ModelResult<i32> {
        match vr {
            vr::FAMILY => Ok(self.family),
            vr::SWITCH_MODE => Ok(self.switch_mode),
            _ => Err(format!("no Integer variable {vr}").into()),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult<()> {
        match vr {
            vr::FAMILY => {
                if !(0..=OPERATING_POINT_FAMILY as i32).contains(&value) {
                    return Err(format!(
                        "family must be 0 (SOPTD), 1-4 (P1-P4) or 5 (an operating point), got {value}"
                    )
                    .into());
                }
                self.pending |= value != self.family;
                self.family = value;
            }
            vr::SWITCH_MODE => {
                if !(0..=1).contains(&value) {
                    return Err(format!("switchMode must be 0 or 1, got {value}").into());
                }
                self.switch_mode = value;
            }
            _ => return Err(format!("Integer variable {vr} cannot be set").into()),
        }
        Ok(())
    }

    fn exit_initialization(&mut self, start_time: f64) -> ModelResult<()> {
        self.time = start_time;
        self.apply(start_time)
    }

    fn do_step(&mut self, t: f64, h: f64) -> ModelResult<()> {
        self.apply(t)?;
        let sim = self.sim.as_mut().ok_or("the plant was not initialized")?;
        // The delay keeps every input change it has not delivered yet: memory that grows
        // with delay / step. Bounded, with a message, rather than left to grow.
        if sim.pending_inputs() >= MAX_PENDING_INPUTS {
            return Err(format!(
                "the delay L = {} s already holds {MAX_PENDING_INPUTS} input changes (steps of about {h} s): use longer communication steps",
                sim.delay()
            ).into());
        }
        sim.advance(t, self.u, h);
        self.time = t + h;
        Ok(())
    }

    fn reset(&mut self) -> ModelResult<()> {
        let table = std::mem::take(&mut self.table);
        let points = std::mem::take(&mut self.points);
        *self = TestBenchPlant {
            table,
            points,
            ..TestBenchPlant::new("[]", None)?
        };
        Ok(())
    }

    fn state(&self) -> PlantState {
        let (initial_input, history) = self.sim.as_ref().map_or((0.0, vec![]), |s| s.history());
        PlantState {
            family: self.family,
            parameter: self.parameter,
            soptd: self.soptd,
            switch_mode: self.switch_mode,
            u: self.u,
            pending: self.pending,
            active: self.active,
            reduced: [self.reduced.k, self.reduced.l, self.reduced.tau1, self.reduced.tau2],
            x: self.sim.as_ref().map_or(vec![], |s| s.state().to_vec()),
            initial_input,
            history,
            time: self.time,
        }
    }

    fn set_state(&mut self, s: &PlantState) -> ModelResult<()> {
        self.sim = match s.active {
            None => None,
            Some((family, parameter, soptd)) => {
                let saved = (self.family, self.parameter, self.soptd);
                (self.family, self.parameter, self.soptd) = (family, parameter, soptd);
                let process = self.selected_process();
                (self.family, self.parameter, self.soptd) = saved;
                let mut sim = ProcessSimulator::new(&process?);
                if sim.order() != s.x.len() {
                    return Err("the saved state does not fit its process".into());
                }
                sim.set_state(&s.x);
                sim.set_history(s.initial_input, &s.history);
                Some(sim)
            }
        };
        self.family = s.family;
        self.parameter = s.parameter;
        self.soptd = s.soptd;
        self.switch_mode = s.switch_mode;
        self.u = s.u;
        self.pending = s.pending;
        self.active = s.active;
        let [k, l, tau1, tau2] = s.reduced;
        self.reduced = SoptdModel { k, l, tau1, tau2 };
        self.time = s.time;
        Ok(())
    }

    fn take_messages(&mut self) -> Vec<LogMessage> {
        std::mem::take(&mut self.messages)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_holding_too_many_input_changes_is_refused_not_grown() {
        let mut p = TestBenchPlant::new("[]", None).unwrap();
        p.set_integer(vr::FAMILY, 0).unwrap();
        p.set_real(vr::SOPTD_L, 100.0).unwrap();
        p.exit_initialization(0.0).unwrap();
        let h = 1e-4;
        let mut refused = None;
        for k in 0..MAX_PENDING_INPUTS + 10 {
            // An input that changes every step: each change is kept for 100 s.
            p.set_real(vr::U, (k % 2) as f64).unwrap();
            if let Err(e) = p.do_step(k as f64 * h, h) {
                refused = Some((k, e));
                break;
            }
        }
        let (k, e) = refused.expect("the plant must refuse to hold more input changes");
        assert_eq!(k, MAX_PENDING_INPUTS);
        assert!(e.message().contains("use longer communication steps"), "{e}");
    }
}
