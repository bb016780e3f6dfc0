//! The `FopidController` co-simulation model behind the FMI layer (`fmi2-slave`): safe
//! Rust, exported as a C ABI by the `fopid-controller-fmu` crate (a cdylib).
//!
//! Inputs: set-point `r`, measurement `y`, and the supervisor's SOPTD model `K`, `L`,
//! `tau1`, `tau2`. Outputs: `u`, `e = r - y`, the parameters in force `Kp`, `Ki`, `Kd`,
//! `lambda`, `mu`, and the supervisor's `inDomain`, `fallback`, `Ms`, `gainMargin`,
//! `phaseMargin`. With `scheduling` on, the scheduler (`Scheduler::schedule_realized`: the
//! generalizing map of `resources/schedule.json` with `network` 0, the paper's RBF network
//! of `resources/rbf.json` with 1, the PID with `controllerType` 0, the FOPID with 1, under
//! the supervisor's check of the loop as realized) maps the SOPTD inputs to the parameters;
//! off, the `fixed_*` parameters apply (a PID uses lambda = mu = 1). `action` = -1 (direct
//! acting) works on `y - r` and schedules for the model with `-K`.
//!
//! Time: a sampled-data controller at its own fixed rate (`controller_science::sampling`,
//! where these semantics are implemented and unit-tested). It samples its inputs at
//! `s_j = t0 + j * sampleStep` (t0 the start time, never accumulated) and holds u between
//! samples, whatever communication steps the importer makes:
//! - at a communication point that is a sample instant (within `SAMPLE_TOLERANCE` times
//!   `sampleStep`), u has direct feedthrough: it is computed from the controller's memory
//!   and the inputs as they are when it is read (so a master that sets y and then reads u
//!   gets this step's u);
//! - between sample instants, u is the value of the last sample, held;
//! - fmi2DoStep(t, H) takes every sample instant in [t, t + H) (less the tolerance) with
//!   the inputs as they are over the step (held at their values at t, as FMI 2.0 defines
//!   them) and advances the memory one sample each, exactly as `tuning::closed_loop` does.
//!
//! So at a communication step equal to `sampleStep` (0.05 s, the tuning step) the loop
//! gives the J the controller was tuned for; two step sequences that reach the same time
//! give the same output; tiny, wobbling, shortened or uneven steps change nothing but when
//! the importer looks. The operators are discretized once, for `sampleStep`, and the
//! Oustaloup band's top edge (`wHigh` = 0) is 2 / `sampleStep`, never tied to the current
//! step. With `bumpless` on, a change of the parameters moves the integral so that u does
//! not jump; off (default), the switching transients of the paper's Figs. 11-12 appear.

use controller_science::fo::{Approximation, Settle, MAX_ORDER};
use controller_science::fopid::{Fopid, FopidParams, Limits};
use controller_science::measured::{MeasuredSchedule, NODES};
use controller_science::monitor::{Actuator, Alarm, Monitor, MonitorSettings};
use controller_science::sampling::SampleClock;
use controller_science::schedule::{Decision, MapScheduler, Network, RbfScheduler, Scheduler, Source};
use fmi2_slave::{
    Causality, CoSimulation, InstantiateContext, LogMessage, ModelInfo, ModelResult, Unit, VarType, Variability,
    Variable,
};
use plant_science::SoptdModel;
use serde::{Deserialize, Serialize};

/// What a schedule follows: the SOPTD inputs, or the measured w.
const SCHEDULING_INPUTS: &[u32] = &[vr::K, vr::L, vr::TAU1, vr::TAU2, vr::W];
const ERROR_INPUTS: &[u32] = &[vr::R, vr::Y];
const ALL_INPUTS: &[u32] = &[vr::R, vr::Y, vr::K, vr::L, vr::TAU1, vr::TAU2, vr::W];

use Causality::{Input, Output, Parameter};
use VarType::{Boolean, Integer, Real};
use Variability::{Continuous, Discrete, Fixed, Tunable};

fmi2_slave::variables! {
    pub const VARIABLES in mod vr {
        R = 0 => Variable::named("r", Real, Input, Continuous)
            .start(0.0)
            .describe("Set-point"),
        Y = 1 => Variable::named("y", Real, Input, Continuous)
            .start(0.0)
            .describe("Measured process output"),
        K = 2 => Variable::named("K", Real, Input, Discrete)
            .start(SoptdModel::DEFAULT_START.k)
            .describe("Supervisor: gain of the process's SOPTD model"),
        L = 3 => Variable::named("L", Real, Input, Discrete)
            .start(SoptdModel::DEFAULT_START.l)
            .unit("s")
            .describe("Supervisor: delay of the SOPTD model"),
        TAU1 = 4 => Variable::named("tau1", Real, Input, Discrete)
            .start(SoptdModel::DEFAULT_START.tau1)
            .unit("s")
            .describe("Supervisor: first time constant of the SOPTD model"),
        TAU2 = 5 => Variable::named("tau2", Real, Input, Discrete)
            .start(SoptdModel::DEFAULT_START.tau2)
            .unit("s")
            .describe("Supervisor: second time constant of the SOPTD model"),
        W = 6 => Variable::named("w", Real, Input, Continuous)
            .start(0.0)
            .describe("Measured scheduling variable (a flow, a load, a speed): with schedulingSource = 1 the process model at w comes from the design's operating points"),
        U = 10 => Variable::named("u", Real, Output, Continuous)
            .depends_on(ALL_INPUTS)
            .describe("Control signal Kp e + Ki D^-lambda e + Kd D^mu e (limited if limitOutput)"),
        E = 11 => Variable::named("e", Real, Output, Continuous)
            .depends_on(ERROR_INPUTS)
            .describe("Control error r - y"),
        KP = 12 => Variable::named("Kp", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Proportional gain in force"),
        KI = 13 => Variable::named("Ki", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Integral gain in force"),
        KD = 14 => Variable::named("Kd", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Derivative gain in force"),
        LAMBDA = 15 => Variable::named("lambda", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Integral order in force"),
        MU = 16 => Variable::named("mu", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Derivative order in force"),
        IN_DOMAIN = 40 => Variable::named("inDomain", Boolean, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("The SOPTD inputs lie in the scheduling map's training domain"),
        FALLBACK = 41 => Variable::named("fallback", Boolean, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("The supervisor replaced the network's parameters (outside the domain, or the loop check failed)"),
        MS = 42 => Variable::named("Ms", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Maximum sensitivity of the parameters in force with the SOPTD model (0 when unknown)"),
        GAIN_MARGIN = 43 => Variable::named("gainMargin", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .describe("Gain margin of the parameters in force with the SOPTD model (1e300 when infinite, 0 when unknown)"),
        PHASE_MARGIN = 44 => Variable::named("phaseMargin", Real, Output, Discrete)
            .depends_on(SCHEDULING_INPUTS)
            .unit("deg")
            .describe("Phase margin of the parameters in force with the SOPTD model (1e300 when infinite, 0 when unknown)"),
        CONTROLLER_TYPE = 20 => Variable::named("controllerType", Integer, Parameter, Fixed)
            .start(1.0)
            .range(0.0, 1.0)
            .describe("0 = PID (lambda = mu = 1), 1 = FOPID"),
        SCHEDULING = 21 => Variable::named("scheduling", Boolean, Parameter, Fixed)
            .start(1.0)
            .describe("Parameters from the RBF network of the SOPTD inputs (true) or the fixed_* parameters (false)"),
        FIXED_KP = 22 => Variable::named("fixed_Kp", Real, Parameter, Tunable)
            .start(1.0)
            .describe("Kp when scheduling is off"),
        FIXED_KI = 23 => Variable::named("fixed_Ki", Real, Parameter, Tunable)
            .start(0.5)
            .describe("Ki when scheduling is off"),
        FIXED_KD = 24 => Variable::named("fixed_Kd", Real, Parameter, Tunable)
            .start(0.1)
            .describe("Kd when scheduling is off"),
        FIXED_LAMBDA = 25 => Variable::named("fixed_lambda", Real, Parameter, Tunable)
            .start(1.0)
            .describe("lambda when scheduling is off (FOPID)"),
        FIXED_MU = 26 => Variable::named("fixed_mu", Real, Parameter, Tunable)
            .start(1.0)
            .describe("mu when scheduling is off (FOPID)"),
        APPROXIMATION = 27 => Variable::named("approximation", Integer, Parameter, Fixed)
            .start(0.0)
            .range(0.0, 1.0)
            .describe("Fractional operators: 0 = Oustaloup, 1 = Grunwald-Letnikov"),
        OUSTALOUP_N = 28 => Variable::named("oustaloupN", Integer, Parameter, Fixed)
            .start(5.0)
            .range(1.0, 20.0)
            .describe("Oustaloup: 2N+1 zero-pole pairs"),
        W_LOW = 29 => Variable::named("wLow", Real, Parameter, Fixed)
            .start(1e-3)
            .unit("rad/s")
            .describe("Oustaloup: lower band edge"),
        W_HIGH = 30 => Variable::named("wHigh", Real, Parameter, Fixed)
            .start(0.0)
            .unit("rad/s")
            .describe("Oustaloup: upper band edge; 0 = 2/sampleStep"),
        GL_MEMORY = 31 => Variable::named("glMemory", Real, Parameter, Fixed)
            .start(10.0)
            .unit("s")
            .describe("Grunwald-Letnikov: memory length"),
        LIMIT_OUTPUT = 32 => Variable::named("limitOutput", Boolean, Parameter, Fixed)
            .start(0.0)
            .describe("Clamp u to [uMin, uMax] with anti-windup"),
        U_MIN = 33 => Variable::named("uMin", Real, Parameter, Fixed)
            .start(-100.0)
            .describe("Lower limit of u"),
        U_MAX = 34 => Variable::named("uMax", Real, Parameter, Fixed)
            .start(100.0)
            .describe("Upper limit of u"),
        BUMPLESS = 35 => Variable::named("bumpless", Boolean, Parameter, Fixed)
            .start(0.0)
            .describe("Keep u continuous when the parameters change: scheduled on w, u as a whole; on the SOPTD inputs (a new model comes in a jump, often with a set-point step), the integral's share, and u moves by the new gains' proportional and derivative shares of the error now"),
        SAMPLE_STEP = 36 => Variable::named("sampleStep", Real, Parameter, Fixed)
            .start(0.05)
            .unit("s")
            .describe("The controller's sample period: inputs sampled and u held at t0 + k sampleStep, for any communication step"),
        NETWORK = 37 => Variable::named("network", Integer, Parameter, Fixed)
            .start(0.0)
            .range(0.0, 1.0)
            .describe("0 = the generalizing map (schedule.json), 1 = the paper's exact RBF network (rbf.json)"),
        SUPERVISOR = 38 => Variable::named("supervisor", Boolean, Parameter, Fixed)
            .start(1.0)
            .describe("Check every schedule (domain, stability, margins, Ms) and fall back to a robust SIMC controller when it fails"),
        ACTION = 39 => Variable::named("action", Integer, Parameter, Fixed)
            .start(1.0)
            .range(-1.0, 1.0)
            .describe("1 = reverse acting (u rises while y is below r: a process whose output rises with u, K > 0), -1 = direct acting (a process whose output falls as u rises, K < 0: cooling, a valve that closes on signal)"),
        MONITOR = 46 => Variable::named("monitor", Boolean, Parameter, Fixed)
            .start(0.0)
            .describe("Performance monitor: watch the control error for a growing or sustained oscillation, and u for a limit cycle between its limits, and quarter the gains in force at each alarm (bumpless), until the SOPTD inputs change; after a chain of alarms a calm loop gets the gains back a step at a time, up to the first alarm's quarter"),
        MONITOR_ALARM = 47 => Variable::named("monitorAlarm", Boolean, Output, Discrete)
            .depends_on(&[])
            .describe("The performance monitor fired: the gains in force are the schedule's times monitorBackoff"),
        MONITOR_BACKOFF = 48 => Variable::named("monitorBackoff", Real, Output, Discrete)
            .depends_on(&[])
            .describe("The factor the monitor put on the gains (1 until it fires, a quarter of it at each alarm, at least 1/256; four times it when the loop is calm, at most 1/4)"),
        SCHEDULING_SOURCE = 45 => Variable::named("schedulingSource", Integer, Parameter, Fixed)
            .start(0.0)
            .range(0.0, 1.0)
            .describe("What the schedule follows: 0 = the SOPTD inputs K, L, tau1, tau2; 1 = the measured w, through the design's points (resources/scheduling.json; parameter changes bumpless)"),
    }
}

pub const INFO: ModelInfo = ModelInfo {
    model_name: "FopidController",
    model_identifier: "FopidController",
    description: "RBF-scheduled PID / FOPID controller Kp + Ki/s^lambda + Kd s^mu (Das et al., 2011)",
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
        Unit {
            name: "deg",
            ..Unit::ONE
        },
    ],
    log_categories: &[
        ("logEvents", "Parameter schedules and the supervisor's decisions"),
        ("logStatusWarning", "Warnings"),
        ("logStatusError", "Errors"),
    ],
    default_experiment: (0.0, 100.0, 0.05),
};

/// The settings fixed at initialization.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Settings {
    fractional: bool,
    scheduling: bool,
    approximation: i32,
    oustaloup_n: i32,
    w_low: f64,
    w_high: f64,
    gl_memory: f64,
    limit_output: bool,
    u_min: f64,
    u_max: f64,
    bumpless: bool,
    sample_step: f64,
    network: i32,
    supervisor: bool,
    /// 1 reverse acting, -1 direct acting (the controller works on `action (r - y)` and
    /// schedules for the model `action K`, so a direct-acting design reads K < 0).
    action: i32,
    /// 0 the SOPTD inputs, 1 the measured w (`measured`).
    #[serde(default)]
    scheduling_source: i32,
    /// The performance monitor is on.
    #[serde(default)]
    monitor: bool,
}

/// What one alarm multiplies the gains by: a quarter, 12 dB of gain margin, since the loop
/// keeps moving for a while after the alarm (a slow process's lags) and a halving, 6 dB,
/// came too late on P1(12) handed K x 0.2 (|e| 5.2 after the second halving).
const BACKOFF_STEP: f64 = 0.25;
/// The smallest factor the monitor puts on the gains (four alarms).
const MIN_BACKOFF: f64 = 1.0 / 256.0;

/// Where a corrective action of the monitor puts the unlimited u.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hold {
    /// u as a whole: the back-off's end, u as it is.
    Whole(f64),
    /// u less the derivative's share: an alarm, the oscillation's midline.
    Midline(f64),
}

/// The shares of u a parameter change leaves out of what it keeps: the new parameters give
/// their own shares of the error now instead.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Spare {
    Nothing,
    Derivative,
    ProportionalAndDerivative,
}

impl Spare {
    /// The shares left out, of `c`'s output for the error `e`.
    fn of(self, c: &Fopid, e: f64) -> f64 {
        match self {
            Spare::Nothing => 0.0,
            Spare::Derivative => c.derivative_term(e),
            Spare::ProportionalAndDerivative => c.params().kp * e + c.derivative_term(e),
        }
    }
}

/// The performance monitor's state in the controller: what it has seen and the factor on
/// the gains it set.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Watch {
    monitor: Monitor,
    backoff: f64,
    /// The SOPTD inputs the back-off was set under: new ones (a new model) end the episode.
    soptd: [f64; 4],
    /// u's mean over e's half-waves (a runaway's hold: no oscillation to average over).
    half_waves: Midline,
    /// The integral's share of u over e's half-waves: its mean over the last completed
    /// period is the oscillation's midline, where u is put at a growth or sustained
    /// oscillation's alarm (see `watch_loop`).
    #[serde(default)]
    integrals: Midline,
    /// 1 at the samples where u was at a limit, over e's half-waves: the share of a period
    /// in which the anti-windup held the integral.
    #[serde(default)]
    saturated: Midline,
    /// u's mean over the last two swings between the actuator's limits (one period of a
    /// limit cycle), where u is put at a limit-cycle alarm: e may never cross zero there.
    #[serde(default)]
    swings: Midline,
    /// The largest back-off a calm loop eases back to in this episode: the first alarm's
    /// (the schedule's own gains were found wrong, and only a new model brings them back),
    /// and after an alarm at a level eased back to, that alarm's (a level that failed twice
    /// is not tried a third time: no hunting between two levels).
    #[serde(default = "first_alarm_backoff")]
    ceiling: f64,
    /// The back-off in force was reached by easing (a calm loop), not by an alarm.
    #[serde(default)]
    eased: bool,
}

fn first_alarm_backoff() -> f64 {
    BACKOFF_STEP
}

impl Watch {
    fn new(soptd: [f64; 4]) -> Watch {
        Watch {
            monitor: Monitor::new(MonitorSettings::default()),
            backoff: 1.0,
            soptd,
            half_waves: Midline::default(),
            integrals: Midline::default(),
            saturated: Midline::default(),
            swings: Midline::default(),
            ceiling: first_alarm_backoff(),
            eased: false,
        }
    }
}

/// The mean of u (or of a share of it) over the intervals between boundaries the monitor
/// counts (its zero crossings of e, or its swings between the limits).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Midline {
    /// Sum and count of u over the current interval, the one before and the one before that.
    current: (f64, u32),
    previous: (f64, u32),
    #[serde(default)]
    earlier: (f64, u32),
    /// The monitor's count of boundaries at the current interval's start.
    boundaries: u64,
}

impl Midline {
    /// One sample of u, with the monitor's count of boundaries so far.
    fn note(&mut self, boundaries: u64, u: f64) {
        if boundaries != self.boundaries {
            self.boundaries = boundaries;
            self.earlier = self.previous;
            self.previous = self.current;
            self.current = (0.0, 0);
        }
        if u.is_finite() {
            self.current.0 += u;
            self.current.1 = self.current.1.saturating_add(1);
        }
    }

    /// The mean of u over the current interval and the one before (None before any sample):
    /// a growth alarm comes within a half-wave.
    fn mean(&self) -> Option<f64> {
        Self::mean_of(self.current, self.previous)
    }

    /// The mean of u over the two intervals completed before the current one: a limit-cycle
    /// alarm comes at a swing, the current interval's first sample, and the two before it are
    /// one period (with the current one, half a period at one limit and a sample: y went to
    /// -6.5 for a set-point of 1.79).
    fn last_period(&self) -> Option<f64> {
        Self::mean_of(self.previous, self.earlier).or_else(|| self.mean())
    }

    fn mean_of(a: (f64, u32), b: (f64, u32)) -> Option<f64> {
        let (s, n) = (a.0 + b.0, a.1 + b.1);
        (n > 0).then(|| s / n as f64)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    settings: Settings,
    fixed: FopidParams,
    r: f64,
    y: f64,
    soptd: [f64; 4],
    #[serde(default)]
    w: f64,
    clock: SampleClock,
    /// The parameters in force and the controller's memory, once initialized.
    running: Option<(FopidParams, Vec<f64>, Vec<f64>)>,
    #[serde(default)]
    watch: Option<Watch>,
}

/// What a decision was made for: the SOPTD inputs, or a value of w.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ScheduleKey {
    Soptd([f64; 4]),
    Measured(f64),
}

pub struct FopidController {
    scheduler: Scheduler,
    /// The design's operating points against w (`resources/scheduling.json`), if it has them.
    measured: Option<MeasuredSchedule>,
    settings: Settings,
    fixed: FopidParams,
    r: f64,
    y: f64,
    soptd: [f64; 4],
    w: f64,
    clock: SampleClock,
    controller: Option<Fopid>,
    /// The scheduling input and the scheduler's decision for it: it runs only on a change.
    scheduled: Option<(ScheduleKey, Decision)>,
    /// With schedulingSource = 1: the decision at each grid node of w, made when first needed.
    nodes: Vec<Option<Decision>>,
    /// The supervisor is in a fallback episode (one warning per episode).
    in_fallback: bool,
    /// The performance monitor (with `monitor` on, from the end of initialization).
    watch: Option<Watch>,
    messages: Vec<LogMessage>,
    /// u for the current inputs and state: a master reads u for the connection and again to
    /// record it. Cleared by every call that changes an input, a parameter or the state.
    u_cache: Option<f64>,
}

impl FopidController {
    pub fn new(scheduler: Scheduler, measured: Option<MeasuredSchedule>) -> Self {
        FopidController {
            scheduler,
            measured,
            settings: Settings {
                fractional: start(vr::CONTROLLER_TYPE) != 0.0,
                scheduling: start(vr::SCHEDULING) != 0.0,
                approximation: start(vr::APPROXIMATION) as i32,
                oustaloup_n: start(vr::OUSTALOUP_N) as i32,
                w_low: start(vr::W_LOW),
                w_high: start(vr::W_HIGH),
                gl_memory: start(vr::GL_MEMORY),
                limit_output: start(vr::LIMIT_OUTPUT) != 0.0,
                u_min: start(vr::U_MIN),
                u_max: start(vr::U_MAX),
                bumpless: start(vr::BUMPLESS) != 0.0,
                sample_step: start(vr::SAMPLE_STEP),
                network: start(vr::NETWORK) as i32,
                supervisor: start(vr::SUPERVISOR) != 0.0,
                action: start(vr::ACTION) as i32,
                scheduling_source: start(vr::SCHEDULING_SOURCE) as i32,
                monitor: start(vr::MONITOR) != 0.0,
            },
            fixed: FopidParams {
                kp: start(vr::FIXED_KP),
                ki: start(vr::FIXED_KI),
                kd: start(vr::FIXED_KD),
                lambda: start(vr::FIXED_LAMBDA),
                mu: start(vr::FIXED_MU),
            },
            r: start(vr::R),
            y: start(vr::Y),
            soptd: [vr::K, vr::L, vr::TAU1, vr::TAU2].map(start),
            w: start(vr::W),
            clock: SampleClock::new(0.0),
            controller: None,
            scheduled: None,
            nodes: Vec::new(),
            in_fallback: false,
            watch: None,
            messages: Vec::new(),
            u_cache: None,
        }
    }

    fn approximation(&self) -> Approximation {
        let s = &self.settings;
        match s.approximation {
            1 => Approximation::GrunwaldLetnikov { memory: s.gl_memory },
            _ => Approximation::Oustaloup {
                n: s.oustaloup_n as usize,
                w_low: s.w_low,
                w_high: (s.w_high > 0.0).then_some(s.w_high),
            },
        }
    }

    /// The map and the supervisor for one SOPTD model, as the process has it (a direct-acting
    /// controller negates the error, which is the loop of the process with -K).
    fn schedule_model(&self, m: SoptdModel) -> Decision {
        let m = SoptdModel {
            k: m.k * self.settings.action as f64,
            ..m
        };
        let network = if self.settings.network == 1 {
            Network::Paper
        } else {
            Network::Map
        };
        self.scheduler.schedule_realized(
            network,
            self.settings.fractional,
            self.settings.supervisor,
            &m,
            self.settings.sample_step,
            &self.approximation(),
        )
    }

    /// Makes the decision at grid node `i` of w, once.
    fn decide_node(&mut self, i: usize) {
        if self.nodes.len() != NODES {
            self.nodes = vec![None; NODES];
        }
        if self.nodes[i].is_none() {
            let s = self
                .measured
                .as_ref()
                .expect("schedulingSource = 1 is refused without a schedule");
            let (m, _) = s.model_at(s.node_w(i));
            self.nodes[i] = Some(self.schedule_model(m));
        }
    }

    /// The decision for w: the grid nodes on either side decide (map and supervisor), and
    /// w between them interpolates their gains; the orders are the nearer node's (a new
    /// order re-discretizes the fractional operators, 20 µs for Oustaloup's, so they change
    /// only where w passes half-way between nodes). Where either node fell back, the nearer
    /// node's decision holds. A clamped w is outside the domain.
    fn measured_decision(&mut self) -> Decision {
        let s = self
            .measured
            .as_ref()
            .expect("schedulingSource = 1 is refused without a schedule");
        let (_, clamped) = s.clamp(self.w);
        let (i, f) = s.node_of(self.w);
        self.decide_node(i);
        self.decide_node(i + 1);
        let (a, b) = (
            self.nodes[i].as_ref().expect("decided"),
            self.nodes[i + 1].as_ref().expect("decided"),
        );
        let nearer = if f < 0.5 { a } else { b };
        let mut d = if a.source == Source::Network && b.source == Source::Network {
            let (p, q) = (a.params, b.params);
            let mix = |x: f64, y: f64| x + f * (y - x);
            Decision {
                params: FopidParams {
                    kp: mix(p.kp, q.kp),
                    ki: mix(p.ki, q.ki),
                    kd: mix(p.kd, q.kd),
                    lambda: nearer.params.lambda,
                    mu: nearer.params.mu,
                },
                in_domain: a.in_domain && b.in_domain,
                ..nearer.clone()
            }
        } else {
            nearer.clone()
        };
        if clamped {
            d.in_domain = false;
        }
        d
    }

    /// The scheduler's decision for the current scheduling input (run only when it changes).
    fn decision(&mut self) -> &Decision {
        let measured = self.settings.scheduling_source == 1;
        let key = if measured {
            ScheduleKey::Measured(self.w)
        } else {
            ScheduleKey::Soptd(self.soptd)
        };
        let fresh = !matches!(&self.scheduled, Some((k, _)) if *k == key);
        if fresh {
            let [k, l, tau1, tau2] = self.soptd;
            let mut d = if measured {
                self.measured_decision()
            } else {
                self.schedule_model(SoptdModel { k, l, tau1, tau2 })
            };
            if d.source == Source::Kept {
                // Nothing to schedule from: the parameters in force stay (the fixed ones
                // before any are in force).
                d.params = self.controller.as_ref().map_or(self.fixed, |c| c.params());
            }
            if d.fallback() && !self.in_fallback {
                self.messages.push(LogMessage {
                    category: "logStatusWarning",
                    warning: true,
                    text: format!(
                        "supervisor: {}; using {} Kp = {:.5}, Ki = {:.5}, Kd = {:.5} until the scheduling inputs are back in the domain (one warning per episode)",
                        d.reason,
                        if d.source == Source::Kept { "the parameters in force" } else { "the robust SIMC fallback" },
                        d.params.kp,
                        d.params.ki,
                        d.params.kd
                    ),
                });
            } else if !d.fallback() && self.in_fallback {
                self.messages.push(LogMessage {
                    category: "logEvents",
                    warning: false,
                    text: "supervisor: the network's parameters are back in force".into(),
                });
            }
            self.in_fallback = d.fallback();
            // Scheduled on w the parameters move at every sample: no message for each.
            if self.scheduled.is_some() && !measured {
                let p = d.params;
                self.messages.push(LogMessage {
                    category: "logEvents",
                    warning: false,
                    text: format!(
                        "scheduled Kp = {:.5}, Ki = {:.5}, Kd = {:.5}, lambda = {:.5}, mu = {:.5} for SOPTD {:?}",
                        p.kp, p.ki, p.kd, p.lambda, p.mu, self.soptd
                    ),
                });
            }
            self.scheduled = Some((key, d));
        }
        &self.scheduled.as_ref().expect("just scheduled").1
    }

    /// Scheduled on w: the decision at every grid node now (at the end of initialization,
    /// and after a restored state), so a moving w costs a step no loop check.
    fn decide_every_node(&mut self) {
        if self.settings.scheduling && self.settings.scheduling_source == 1 {
            for i in 0..NODES {
                self.decide_node(i);
            }
        }
    }

    /// A setting the decisions depend on changed: they are made again when needed.
    fn forget_decisions(&mut self) {
        self.scheduled = None;
        self.nodes.clear();
    }

    /// The factor the monitor puts on the gains now (1 without an alarm).
    fn backoff(&self) -> f64 {
        self.watch.map_or(1.0, |w| w.backoff)
    }

    /// The parameters the inputs call for now (the monitor's back-off included).
    fn target_params(&mut self) -> FopidParams {
        let backoff = self.backoff();
        let p = if self.settings.scheduling {
            self.decision().params
        } else {
            self.fixed
        };
        let p = if backoff < 1.0 { p.map_gains(|g| g * backoff) } else { p };
        if self.settings.fractional {
            p
        } else {
            FopidParams {
                lambda: 1.0,
                mu: 1.0,
                ..p
            }
        }
    }

    /// The supervisor's outputs: (inDomain, fallback, Ms, gain margin, phase margin).
    fn supervision(&mut self) -> (bool, bool, [f64; 3]) {
        if !self.settings.scheduling {
            return (false, false, [0.0; 3]);
        }
        let d = self.decision();
        let finite = |v: f64| if v.is_finite() { v } else { 1e300 };
        let numbers = d.check.map_or([0.0; 3], |c| {
            [finite(c.ms), finite(c.gain_margin), finite(c.phase_margin)]
        });
        (d.in_domain, d.fallback(), numbers)
    }

    fn build(&self, params: FopidParams, h: f64) -> Result<Fopid, String> {
        if self.settings.limit_output
            && self.settings.u_min.partial_cmp(&self.settings.u_max) != Some(std::cmp::Ordering::Less)
        {
            return Err(format!(
                "uMin ({}) must be below uMax ({})",
                self.settings.u_min, self.settings.u_max
            ));
        }
        let limits = self.settings.limit_output.then_some(Limits {
            min: self.settings.u_min,
            max: self.settings.u_max,
        });
        Fopid::new(params, self.approximation(), h)
            .map(|c| c.with_limits(limits))
            .map_err(|e| e.to_string())
    }

    /// The error the controller works on: `r - y` reverse acting, `y - r` direct acting.
    fn acting_error(&self) -> f64 {
        self.settings.action as f64 * (self.r - self.y)
    }

    /// Brings the controller's parameters up to date with the inputs.
    fn refresh(&mut self) -> Result<&mut Fopid, String> {
        self.refresh_holding(None)
    }

    /// `refresh`; with `hold`, a parameter change puts the unlimited u where it says (the
    /// monitor's corrective actions) whatever `bumpless` says.
    fn refresh_holding(&mut self, hold: Option<Hold>) -> Result<&mut Fopid, String> {
        let target = self.target_params();
        let e = self.acting_error();
        // Scheduled on w, the parameters move with every sample of w: always bumpless; and
        // the monitor's back-off never kicks the actuator.
        let bumpless = self.settings.bumpless || self.settings.scheduling_source == 1 || self.backoff() < 1.0;
        let c = self
            .controller
            .as_mut()
            .ok_or("the controller is not initialized (call fmi2ExitInitializationMode)")?;
        if c.params() != target {
            // The unlimited output: matching the limited one would move the integral by
            // whatever the limit cut off (a set-point step's derivative kick clamped to the
            // limit became windup of the other sign). Scheduled on the SOPTD inputs, also
            // without the derivative's share: a new model comes in a jump, often with a
            // set-point step (a plant switch, an identified model), when the derivative holds
            // the step's kick, which decays; matching it would leave the kick's negative in
            // the integral for good (the model switching to P1(20) at a step, Kd 0.11 ->
            // 0.81, wound u to -7.9 and the loop diverged). The derivative's change then
            // bumps u and decays. Scheduled on w, the parameters move a little every sample
            // and the whole u is matched (a step of w moves no u). The back-off's end is
            // where the whole u goes; an alarm's midline is where u goes less the
            // derivative's share: the derivative of an oscillating error swings about zero,
            // and matched at the alarm's sample its snapshot stayed in the integral (Kd 43 in
            // a limit cycle on P2(0.67), a set-point of 1.79: y fell to -1.1 after the alarm,
            // with the derivative spared to -0.09).
            //
            // Scheduled on the SOPTD inputs, the proportional share is spared as well: it too
            // is the step's, Kp e with e as large as the step right after it, and it decays as
            // the loop responds. Matched, the old gain's share stayed in the integral: a model
            // of Kp 15.7 (P3(18.4) fitted with L = 0.36 s), a step of -1.11 into P1(33) and
            // the response watch's raise to L = 22 s, Kp 0.70 and Ki 0.020, put (15.7 - 0.70)
            // e = -16 in the integral; u stayed at its limit of -10 for 26 s, then the
            // integral took it hundreds of seconds to unwind, and y fell to -9.9 for a
            // set-point of 0.72 (the identified continuous scenario with the cold start
            // identified, seed 55). So what is kept is the integral's share, and u moves by
            // the new gains' proportional and derivative shares of the error now.
            // `before`: the u to keep, less the shares `spare` names (the new parameters'
            // shares are then added to it).
            let (before, spare) = match hold {
                None if self.settings.scheduling_source == 0 => {
                    let spare = Spare::ProportionalAndDerivative;
                    (c.unlimited_output(e) - spare.of(c, e), spare)
                }
                None => (c.unlimited_output(e), Spare::Nothing),
                Some(Hold::Whole(u)) => (u, Spare::Nothing),
                Some(Hold::Midline(u)) => (u, Spare::Derivative),
            };
            if bumpless || hold.is_some() {
                // A new SOPTD model is a jump: the operators whose order changes start at
                // rest (the old realization's states are no rest under the new one). On w
                // the orders move a little every sample and keep their states.
                let settle = if self.settings.scheduling_source == 0 {
                    Settle::AnyChange
                } else {
                    Settle::StructureChange
                };
                c.set_params_at(target, e, settle).map_err(|err| err.to_string())?;
                c.match_output(e, before + spare.of(c, e));
            } else {
                c.set_params(target).map_err(|err| err.to_string())?;
                // u jumps: the monitor takes a half-wave 3 times the one before for the
                // kick's, not for growth, until the next set-point change.
                if let Some(watch) = self.watch.as_mut() {
                    watch.monitor.note_kick();
                }
            }
        }
        Ok(c)
    }

    /// The performance monitor's sample: on an alarm the gains in force are multiplied by
    /// `BACKOFF_STEP` (at most down to `MIN_BACKOFF`), one warning per episode; a calm loop
    /// divides it out again, up to the episode's ceiling; new SOPTD inputs (a new model,
    /// scheduling on them) end the episode. Returns where a change of the back-off puts u:
    /// at an alarm the oscillation's midline (the integral's share over e's last period, u
    /// over its last half-waves where that period was mostly at u's limits, a limit cycle's u
    /// over its last period between the limits) less the derivative's share, a runaway's u
    /// over its last half-waves, when the back-off
    /// eases or ends u as it is (the gains return bumplessly, or the integral, grown to hold u
    /// under the smaller gains, would kick u by their ratio).
    fn watch_loop(&mut self, e: f64, u: f64) -> Option<Hold> {
        if !self.settings.monitor {
            return None;
        }
        // Each operator evaluated once: the whole u for a hold, its integral's share noted.
        let shares = self.controller.as_ref().map(|c| c.shares(e));
        let unlimited = shares.map(|s| s.total());
        let soptd = self.soptd;
        let r = self.r;
        let new_model = self.settings.scheduling_source == 0;
        let limits = self
            .settings
            .limit_output
            .then_some((self.settings.u_min, self.settings.u_max));
        let watch = self.watch.get_or_insert_with(|| Watch::new(soptd));
        let mut hold = None;
        if new_model && watch.soptd != soptd {
            if watch.backoff < 1.0 {
                hold = unlimited.map(Hold::Whole);
                self.messages.push(LogMessage {
                    category: "logEvents",
                    warning: false,
                    text: "monitor: new SOPTD inputs, the schedule's gains are back in force".into(),
                });
            }
            watch.monitor.end_episode();
            watch.backoff = 1.0;
            watch.ceiling = first_alarm_backoff();
            watch.eased = false;
            watch.soptd = soptd;
        }
        let actuator = match limits {
            Some((min, _)) if u <= min => Actuator::AtMin,
            Some((_, max)) if u >= max => Actuator::AtMax,
            _ => Actuator::Free,
        };
        let alarm = watch.monitor.observe_actuator(e, r, actuator);
        watch.half_waves.note(watch.monitor.crossings, u);
        if let Some(s) = shares {
            watch.integrals.note(watch.monitor.crossings, s.integral);
        }
        let at_limit = if actuator == Actuator::Free { 0.0 } else { 1.0 };
        watch.saturated.note(watch.monitor.crossings, at_limit);
        watch.swings.note(watch.monitor.swing_count, u);
        let Some(alarm) = alarm else {
            // A calm loop after more than one alarm: the gains return a step (bumplessly,
            // u as it is), up to the ceiling. An alarm's hold may have put u off where the
            // process needs it, and under a sixteenth of the gains or less the integral takes
            // hundreds of seconds to correct it.
            if watch.backoff < watch.ceiling && watch.monitor.calm() {
                let before = watch.backoff;
                watch.backoff = (watch.backoff / BACKOFF_STEP).min(watch.ceiling);
                watch.eased = true;
                watch.monitor.note_eased(e);
                self.messages.push(LogMessage {
                    category: "logEvents",
                    warning: false,
                    text: format!(
                        "monitor: the loop is calm at t = {:.3} s; the gains in force are the schedule's times {} (were {})",
                        self.clock.time, watch.backoff, before
                    ),
                });
                self.u_cache = None;
                return unlimited.map(Hold::Whole);
            }
            return hold;
        };
        // The gains fall, and u goes to the oscillation's midline (where the loop was
        // oscillating about), not kept where the swing had carried it: the integral holds
        // that u, and with gains a quarter as large it would hold it four times as long.
        //
        // An oscillation's midline is the integral's share of u averaged over the last
        // completed period of e (two half-waves). Not u's mean over the current half-wave and
        // the one before: a growth alarm comes part-way through the half-wave that grew, where
        // u is at its swing's extreme; on P2(0.60) under a model of P3 (Kp 4.0, Kd 4.4, u
        // swinging from -6 to 8 every 1.3 s under noise on y) that mean was 3.1 where the
        // process needs 1.0, and y went to 2.05 (the identified grid scenario with noise,
        // seed 65; the integral's share gives 0.89). Nor u's mean over the last period: the
        // proportional and derivative shares of y's noise are in it (0.72 there). The
        // integral's share has little of the noise, and its mean over a period removes its
        // own swing, large in a slow oscillation (Ki A / omega).
        //
        // While u is at a limit the anti-windup holds the integral. For a period spent mostly
        // at the limits (a cycle between them) its share says little of the midline, and nor
        // does u's mean (an identified P3's gains on P4(0.73), u at a limit for 88 % of the
        // period: -0.43 and -0.08 where the process needs 1.3; the identified continuous
        // scenario's seed 19): there u's mean over the current half-wave and the one before
        // is kept, as before. A period at a limit for a part of it (38 % in
        // `a_growth_alarm_holds_u_at_the_integral_s_midline`) still gives the integral's.
        // A limit cycle between u's limits is averaged over its last period of swings (e may
        // never cross zero there); a runaway has no period, and u's mean over the current
        // half-wave and the one before is kept.
        let saturated = watch.saturated.last_period().is_some_and(|share| share > 0.5);
        let hold = match alarm {
            Alarm::LimitCycle => watch.swings.last_period(),
            Alarm::Growth | Alarm::Sustained if !saturated => watch.integrals.last_period(),
            Alarm::Growth | Alarm::Sustained | Alarm::Runaway => watch.half_waves.mean(),
        }
        .map(Hold::Midline);
        let first = watch.backoff == 1.0;
        let before = watch.backoff;
        watch.backoff = (watch.backoff * BACKOFF_STEP).max(MIN_BACKOFF);
        if watch.eased {
            watch.ceiling = watch.backoff;
            watch.eased = false;
        }
        let why = match alarm {
            Alarm::Growth => "a growing oscillation of the control error",
            Alarm::Sustained => "a sustained oscillation of the control error",
            Alarm::Runaway => "a control error 30 times the set-point's scale and growing",
            Alarm::LimitCycle => "u swinging between its limits",
        };
        let text = format!(
            "monitor: {why} at t = {:.3} s; the gains in force are the schedule's times {} (were {}){}",
            self.clock.time,
            watch.backoff,
            before,
            if first {
                " (one warning per episode; it ends when the SOPTD inputs change)"
            } else {
                ""
            }
        );
        self.messages.push(LogMessage {
            category: if first { "logStatusWarning" } else { "logEvents" },
            warning: first,
            text,
        });
        self.u_cache = None;
        hold
    }

    fn output(&mut self, vr: u32) -> ModelResult<f64> {
        let e = self.acting_error();
        let (clock, ts) = (self.clock, self.settings.sample_step);
        let c = self.refresh()?;
        let p = c.params();
        Ok(match vr {
            vr::U => {
                let u = clock.output(c, e, ts);
                self.u_cache = Some(u);
                u
            }
            vr::E => self.r - self.y,
            vr::KP => p.kp,
            vr::KI => p.ki,
            vr::KD => p.kd,
            vr::LAMBDA => p.lambda,
            _ => p.mu,
        })
    }
}

impl CoSimulation for FopidController {
    type State = ControllerState;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn instantiate(context: &InstantiateContext) -> ModelResult<Self> {
        let dir = context
            .resources
            .as_ref()
            .ok_or("no resource location: the controller needs resources/rbf.json")?;
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))
                .map(|text| (path, text))
        };
        let (path, text) = read("rbf.json")?;
        let paper = RbfScheduler::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let (path, text) = read("schedule.json")?;
        let maps = MapScheduler::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let measured = match read("scheduling.json") {
            Ok((path, text)) => {
                Some(MeasuredSchedule::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?)
            }
            Err(_) if !dir.join("scheduling.json").exists() => None,
            Err(e) => return Err(e.into()),
        };
        Ok(FopidController::new(Scheduler { maps, paper }, measured))
    }

    fn get_real(&mut self, vr: u32) -> ModelResult<f64> {
        if let (vr::U, Some(u)) = (vr, self.u_cache) {
            return Ok(u);
        }
        let s = &self.settings;
        Ok(match vr {
            vr::R => self.r,
            vr::Y => self.y,
            vr::K..=vr::TAU2 => self.soptd[(vr - vr::K) as usize],
            vr::W => self.w,
            vr::U..=vr::MU => {
                if self.controller.is_none() {
                    // Initialization mode: outputs from a controller at rest with the inputs so far.
                    let p = self.target_params();
                    let c = self.build(p, self.settings.sample_step)?;
                    self.controller = Some(c);
                    let v = self.output(vr);
                    self.controller = None;
                    return v;
                }
                return self.output(vr);
            }
            vr::MS..=vr::PHASE_MARGIN => self.supervision().2[(vr - vr::MS) as usize],
            vr::MONITOR_BACKOFF => self.backoff(),
            vr::FIXED_KP => self.fixed.kp,
            vr::FIXED_KI => self.fixed.ki,
            vr::FIXED_KD => self.fixed.kd,
            vr::FIXED_LAMBDA => self.fixed.lambda,
            vr::FIXED_MU => self.fixed.mu,
            vr::W_LOW => s.w_low,
            vr::W_HIGH => s.w_high,
            vr::GL_MEMORY => s.gl_memory,
            vr::U_MIN => s.u_min,
            vr::U_MAX => s.u_max,
            vr::SAMPLE_STEP => s.sample_step,
            _ => return Err(format!("no Real variable {vr}").into()),
        })
    }

    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult<()> {
        self.u_cache = None;
        let realizable_order = |name: &str, order: f64| {
            if (-MAX_ORDER..=MAX_ORDER).contains(&order) {
                Ok(order)
            } else {
                Err(format!(
                    "{name} must be within [-{MAX_ORDER}, {MAX_ORDER}] (the orders the fractional operators realize), got {order}"
                ))
            }
        };
        let positive = |name: &str| {
            if value > 0.0 {
                Ok(value)
            } else {
                Err(format!("{name} must be > 0, got {value}"))
            }
        };
        match vr {
            vr::R => self.r = value,
            vr::Y => self.y = value,
            vr::K..=vr::TAU2 => self.soptd[(vr - vr::K) as usize] = value,
            vr::W => self.w = value,
            vr::FIXED_KP => self.fixed.kp = value,
            vr::FIXED_KI => self.fixed.ki = value,
            vr::FIXED_KD => self.fixed.kd = value,
            // Refused here, not when the parameters are first used (at the end of
            // initialization, or at a fallback that keeps them): an order the operators
            // cannot realize is this variable's error alone.
            vr::FIXED_LAMBDA => self.fixed.lambda = realizable_order("fixed_lambda", value)?,
            vr::FIXED_MU => self.fixed.mu = realizable_order("fixed_mu", value)?,
            vr::W_LOW => self.settings.w_low = positive("wLow")?,
            vr::W_HIGH => self.settings.w_high = value.max(0.0),
            vr::GL_MEMORY => self.settings.gl_memory = positive("glMemory")?,
            vr::U_MIN => self.settings.u_min = value,
            vr::U_MAX => self.settings.u_max = value,
            vr::SAMPLE_STEP => self.settings.sample_step = positive("sampleStep")?,
            _ => return Err(format!("Real variable {vr} cannot be set").into()),
        }
        if matches!(vr, vr::W_LOW | vr::W_HIGH | vr::GL_MEMORY | vr::SAMPLE_STEP) {
            // The supervisor checks the loop as realized: a new band, memory or sample step is
            // a new realization, so the decision is made again.
            self.forget_decisions();
        }
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> ModelResult<i32> {
        match vr {
            vr::CONTROLLER_TYPE => Ok(self.settings.fractional as i32),
            vr::APPROXIMATION => Ok(self.settings.approximation),
            vr::OUSTALOUP_N => Ok(self.settings.oustaloup_n),
            vr::NETWORK => Ok(self.settings.network),
            vr::ACTION => Ok(self.settings.action),
            vr::SCHEDULING_SOURCE => Ok(self.settings.scheduling_source),
            _ => Err(format!("no Integer variable {vr}").into()),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> ModelResult<()> {
        self.u_cache = None;
        match vr {
            vr::CONTROLLER_TYPE if (0..=1).contains(&value) => self.settings.fractional = value == 1,
            vr::APPROXIMATION if (0..=1).contains(&value) => self.settings.approximation = value,
            vr::OUSTALOUP_N if (1..=20).contains(&value) => self.settings.oustaloup_n = value,
            vr::NETWORK if (0..=1).contains(&value) => self.settings.network = value,
            vr::NETWORK => return Err(format!("network must be 0 (map) or 1 (paper), got {value}").into()),
            vr::ACTION if value == 1 || value == -1 => self.settings.action = value,
            vr::SCHEDULING_SOURCE if value == 0 => self.settings.scheduling_source = 0,
            vr::SCHEDULING_SOURCE if value == 1 && self.measured.is_some() => self.settings.scheduling_source = 1,
            vr::SCHEDULING_SOURCE if value == 1 => {
                return Err("schedulingSource = 1 schedules on the measured w through the design's operating points, \
                            and this FMU has none (resources/scheduling.json): use the controller FMU of a `fopid design` \
                            whose points give `at`"
                    .into())
            }
            vr::SCHEDULING_SOURCE => {
                return Err(format!("schedulingSource must be 0 (the SOPTD inputs) or 1 (the measured w), got {value}").into())
            }
            vr::ACTION => {
                return Err(format!(
                    "action must be 1 (reverse acting, for a process whose output rises with u) or -1 (direct acting, for one whose output falls), got {value}"
                )
                .into())
            }
            vr::CONTROLLER_TYPE => {
                return Err(format!("controllerType must be 0 (PID) or 1 (FOPID), got {value}").into())
            }
            vr::APPROXIMATION => {
                return Err(format!("approximation must be 0 (Oustaloup) or 1 (Grunwald-Letnikov), got {value}").into())
            }
            vr::OUSTALOUP_N => return Err(format!("oustaloupN must be in 1..=20, got {value}").into()),
            _ => return Err(format!("Integer variable {vr} cannot be set").into()),
        }
        self.forget_decisions();
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> ModelResult<bool> {
        match vr {
            vr::SCHEDULING => Ok(self.settings.scheduling),
            vr::LIMIT_OUTPUT => Ok(self.settings.limit_output),
            vr::BUMPLESS => Ok(self.settings.bumpless),
            vr::SUPERVISOR => Ok(self.settings.supervisor),
            vr::IN_DOMAIN => Ok(self.supervision().0),
            vr::FALLBACK => Ok(self.supervision().1),
            vr::MONITOR => Ok(self.settings.monitor),
            vr::MONITOR_ALARM => Ok(self.backoff() < 1.0),
            _ => Err(format!("no Boolean variable {vr}").into()),
        }
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> ModelResult<()> {
        self.u_cache = None;
        match vr {
            vr::SCHEDULING => self.settings.scheduling = value,
            vr::LIMIT_OUTPUT => self.settings.limit_output = value,
            vr::BUMPLESS => self.settings.bumpless = value,
            vr::SUPERVISOR => self.settings.supervisor = value,
            vr::MONITOR => self.settings.monitor = value,
            _ => return Err(format!("Boolean variable {vr} cannot be set").into()),
        }
        self.forget_decisions();
        Ok(())
    }

    fn exit_initialization(&mut self, start_time: f64) -> ModelResult<()> {
        self.clock = SampleClock::new(start_time);
        self.u_cache = None;
        self.decide_every_node();
        let p = self.target_params();
        let mut c = self.build(p, self.settings.sample_step)?;
        // Scheduled on w, every node's orders are discretized now, while the operators are
        // at rest (their memo keeps them: a moving w then re-discretizes nothing).
        if self.settings.fractional {
            for d in self.nodes.iter().flatten() {
                let orders = FopidParams {
                    lambda: d.params.lambda,
                    mu: d.params.mu,
                    ..p
                };
                c.set_params(orders).map_err(|e| e.to_string())?;
            }
            c.set_params(p).map_err(|e| e.to_string())?;
        }
        self.controller = Some(c);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> ModelResult<()> {
        self.u_cache = None;
        let ts = self.settings.sample_step;
        // Refused before anything moves (the sampled-data semantics: `SampleClock`).
        self.clock.time = t;
        self.clock.samples_in(t, h, ts).map_err(|e| e.to_string())?;
        // The inputs are held over the step: every sample in it sees the same error.
        let e = self.acting_error();
        if self.settings.monitor && self.clock.samples_in(t, h, ts).map_err(|e| e.to_string())? > 0 {
            let u = self.refresh()?.output(e);
            if let Some(hold) = self.watch_loop(e, u) {
                self.refresh_holding(Some(hold))?;
            }
        }
        let mut clock = self.clock;
        let c = self.refresh()?;
        clock.step(c, e, t, h, ts).map_err(|e| e.to_string())?;
        self.clock = clock;
        Ok(())
    }

    fn reset(&mut self) -> ModelResult<()> {
        let scheduler = self.scheduler.clone();
        let measured = self.measured.take();
        *self = FopidController::new(scheduler, measured);
        Ok(())
    }

    fn state(&self) -> ControllerState {
        ControllerState {
            settings: self.settings,
            fixed: self.fixed,
            r: self.r,
            y: self.y,
            soptd: self.soptd,
            w: self.w,
            clock: self.clock,
            running: self.controller.as_ref().map(|c| {
                let (i, d) = c.memory();
                (c.params(), i, d)
            }),
            watch: self.watch,
        }
    }

    fn set_state(&mut self, s: &ControllerState) -> ModelResult<()> {
        if s.settings.scheduling_source == 1 && self.measured.is_none() {
            return Err("the saved state schedules on w, and this FMU has no operating points against w".into());
        }
        self.u_cache = None;
        // The decisions depend on the settings alone: a state saved under the same ones
        // keeps them (fmi2SetFMUstate in a loop must not re-run 128 loop checks each time).
        let same_settings = s.settings == self.settings;
        self.settings = s.settings;
        self.fixed = s.fixed;
        self.r = s.r;
        self.y = s.y;
        self.soptd = s.soptd;
        self.w = s.w;
        self.clock = s.clock;
        self.watch = s.watch;
        if same_settings {
            self.scheduled = None;
        } else {
            self.forget_decisions();
            self.decide_every_node();
        }
        self.controller = match &s.running {
            None => None,
            Some((p, i, d)) => {
                let mut c = self.build(*p, s.settings.sample_step)?;
                c.set_memory(i, d).map_err(|e| e.to_string())?;
                Some(c)
            }
        };
        Ok(())
    }

    fn take_messages(&mut self) -> Vec<LogMessage> {
        std::mem::take(&mut self.messages)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The water-heater example's controller (its map and its points against the flow).
    fn heater_controller(fractional: bool) -> FopidController {
        let mut c = heater_controller_instantiated(fractional);
        c.exit_initialization(0.0).unwrap();
        c
    }

    /// The test bench's controller (the shipped map, `data/`) before the end of
    /// initialization.
    fn bench_controller_instantiated() -> FopidController {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
        let context = InstantiateContext {
            instance_name: "c".into(),
            resources: Some(dir.canonicalize().unwrap()),
        };
        FopidController::instantiate(&context).unwrap()
    }

    /// Hands the controller the SOPTD model `m` = [K, L, tau1, tau2].
    fn set_model(c: &mut FopidController, m: [f64; 4]) {
        for (v, x) in [vr::K, vr::L, vr::TAU1, vr::TAU2].into_iter().zip(m) {
            c.set_real(v, x).unwrap();
        }
    }

    /// `heater_controller` before the end of initialization (parameters still settable).
    fn heater_controller_instantiated(fractional: bool) -> FopidController {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/water-heater");
        let context = InstantiateContext {
            instance_name: "c".into(),
            resources: Some(dir.canonicalize().unwrap()),
        };
        let mut c = FopidController::instantiate(&context).unwrap();
        c.set_integer(vr::SCHEDULING_SOURCE, 1).unwrap();
        c.set_integer(vr::CONTROLLER_TYPE, fractional as i32).unwrap();
        c.set_real(vr::W, 0.05).unwrap();
        c
    }

    /// u over a ramp of w from 0.05 to 0.3 L/s in `seconds` with r and y held (error `e`),
    /// after an error of 1 drove the integral for 10 s and the loop then held `e` for 60 s at
    /// constant w (so the derivative's response to that change has faded).
    fn ramp(fractional: bool, e: f64, seconds: f64) -> Vec<f64> {
        let mut c = heater_controller(fractional);
        c.set_real(vr::R, 1.0).unwrap();
        let mut t = 0.0;
        let mut step = |c: &mut FopidController| {
            c.do_step(t, 0.05).unwrap();
            t += 0.05;
        };
        for _ in 0..200 {
            step(&mut c);
        }
        c.set_real(vr::Y, 1.0 - e).unwrap();
        for _ in 0..1200 {
            step(&mut c);
        }
        let n = (seconds / 0.05) as usize;
        let mut u = Vec::new();
        for k in 0..=n {
            let w = 0.05 * (6.0f64).powf(k as f64 / n as f64);
            c.set_real(vr::W, w).unwrap();
            u.push(c.get_real(vr::U).unwrap());
            step(&mut c);
        }
        u
    }

    #[test]
    fn a_ramp_of_w_alone_moves_no_u() {
        // r = y: only the parameters move, across the whole range in 30 s (600 samples),
        // and the PID's u stays where the integral left it (its derivative has settled).
        let u = ramp(false, 0.0, 30.0);
        let (first, worst) = (u[0], u.iter().map(|v| (v - u[0]).abs()).fold(0.0, f64::max));
        assert!(first.abs() > 0.1, "the integral holds u away from 0: {first}");
        assert!(worst <= 1e-9 * first.abs(), "u moved by {worst}");
        // The FOPID's fractional derivative still remembers the change of e 60 s ago (its
        // memory is long), so u drifts a little with the parameters; per sample it barely
        // moves.
        let u = ramp(true, 0.0, 30.0);
        let worst = u.windows(2).map(|p| (p[1] - p[0]).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-3 * u[0].abs(), "a jump of {worst} in one sample");
    }

    #[test]
    fn with_an_error_u_changes_by_under_one_percent_of_the_actuators_range_per_sample() {
        // e = 0.5 degC held while the flow ramps over the whole range in 30 s, and in 10 s
        // (the random operating days' fastest ramp, examples/water-heater-nonlinear/
        // random.toml): u moves as the integral and the scheduled gains say, smoothly (range:
        // the heater's 36 kW).
        for seconds in [30.0, 10.0] {
            for fractional in [false, true] {
                let u = ramp(fractional, 0.5, seconds);
                let worst = u.windows(2).map(|p| (p[1] - p[0]).abs()).fold(0.0, f64::max);
                assert!(
                    worst <= 0.01 * 36.0,
                    "{seconds} s, fractional {fractional}: a jump of {worst} kW in one sample"
                );
            }
        }
    }

    /// A new model that moves the FOPID's orders within the same structure (the initial
    /// model's mu 0.44 to P1(20)'s 0.87) under a large error held, bumpless: u continues
    /// where it was. The derivative's states of the old realization, carried to the new
    /// one, read -312 and the match put their negative into the integral: u went from 1.6
    /// to -20 and, once the monitor's back-off ended, to 330 (identified scenario, seed 2,
    /// noise 0.01).
    #[test]
    fn a_new_model_that_moves_the_orders_keeps_u_where_it_was() {
        let mut c = bench_controller_instantiated();
        c.set_integer(vr::CONTROLLER_TYPE, 1).unwrap();
        c.set_boolean(vr::BUMPLESS, true).unwrap();
        set_model(&mut c, [1.0, 0.5, 1.0, 0.5]);
        c.set_real(vr::R, 1.3).unwrap();
        c.set_real(vr::Y, -10.7).unwrap();
        c.exit_initialization(0.0).unwrap();
        let (h, mut t) = (0.05, 0.0);
        for _ in 0..600 {
            c.do_step(t, h).unwrap();
            t += h;
        }
        let mu_before = c.get_real(vr::MU).unwrap();
        let before = c.get_real(vr::U).unwrap();
        set_model(&mut c, [0.87, 13.3, 3.17, 3.17]);
        let after = c.get_real(vr::U).unwrap();
        let mu_after = c.get_real(vr::MU).unwrap();
        assert!(
            mu_before < 0.6 && mu_after > 0.8,
            "the orders must move: mu {mu_before} -> {mu_after}"
        );
        assert!((after - before).abs() < 0.5, "u jumped from {before} to {after}");
        // Then only the new integral's ramp, Ki e (e = 12), moves u.
        let ki = c.get_real(vr::KI).unwrap();
        for _ in 0..100 {
            c.do_step(t, h).unwrap();
            t += h;
        }
        let drift = c.get_real(vr::U).unwrap() - after - ki * 12.0 * 5.0;
        assert!(drift.abs() < 1.0, "u drifted {drift} beyond the integral's ramp in 5 s");
    }

    /// A new SOPTD model with a set-point step in the same sample (a plant switch of the
    /// paper's scenario, bumpless on): P4(1)'s model to P1(20)'s, Kd six-fold, r 0.63 ->
    /// 0.94 with y at rest at 0.63. The error is positive from then on, so u must not fall
    /// below where it was before the step; matching the derivative's decaying kick into the
    /// integral sent it to -7.9 within a second (the oracle scenario's seed 35).
    #[test]
    fn a_new_model_with_a_set_point_step_winds_nothing_up() {
        for fractional in [false, true] {
            let mut c = bench_controller_instantiated();
            c.set_integer(vr::CONTROLLER_TYPE, fractional as i32).unwrap();
            c.set_boolean(vr::BUMPLESS, true).unwrap();
            set_model(&mut c, [1.03, 1.35, 1.23, 1.23]);
            c.set_real(vr::R, 0.631).unwrap();
            c.set_real(vr::Y, 0.631).unwrap();
            c.exit_initialization(0.0).unwrap();
            let mut t = 0.0;
            for _ in 0..2000 {
                c.do_step(t, 0.05).unwrap();
                t += 0.05;
            }
            let before = c.get_real(vr::U).unwrap();
            set_model(&mut c, [1.01, 13.3, 3.76, 3.76]);
            c.set_real(vr::R, 0.942).unwrap();
            let mut lowest = f64::INFINITY;
            for _ in 0..40 {
                lowest = lowest.min(c.get_real(vr::U).unwrap());
                c.do_step(t, 0.05).unwrap();
                t += 0.05;
            }
            assert!(
                lowest >= before - 1e-9,
                "fractional {fractional}: u fell from {before} to {lowest}"
            );
        }
    }

    /// A new SOPTD model at a large error keeps the integral's share of u, not the old gain's
    /// proportional share. The identified continuous scenario's seed 55 (the FOPID, u limited
    /// to +-10): P3(18.4) fitted with L = 0.36 s (Kp 15.7, Kd 101 from the fallback), a
    /// set-point step of -1.11 into P1(33), whose delay of 25 s the response watch raised 4 s
    /// later (L 21.9 s: Kp 0.70, Ki 0.020). With the proportional share matched, the old
    /// gain's (15.7 - 0.70) e = -16 stayed in the integral: u at -10 while y waited, and
    /// for hundreds of seconds after (Ki e = 0.02 a second).
    #[test]
    fn a_new_model_at_a_large_error_keeps_no_old_proportional_share() {
        for fractional in [false, true] {
            let mut c = bench_controller_instantiated();
            c.set_integer(vr::CONTROLLER_TYPE, fractional as i32).unwrap();
            c.set_boolean(vr::BUMPLESS, true).unwrap();
            c.set_boolean(vr::LIMIT_OUTPUT, true).unwrap();
            c.set_real(vr::U_MIN, -10.0).unwrap();
            c.set_real(vr::U_MAX, 10.0).unwrap();
            set_model(&mut c, [1.162, 0.363, 26.782, 13.379]);
            c.set_real(vr::R, 1.829).unwrap();
            c.set_real(vr::Y, 1.829).unwrap();
            c.exit_initialization(0.0).unwrap();
            let mut t = 0.0;
            let mut step = |c: &mut FopidController, seconds: f64| {
                let mut lowest = f64::INFINITY;
                for _ in 0..(seconds / 0.05).round() as usize {
                    c.do_step(t, 0.05).unwrap();
                    t += 0.05;
                    lowest = lowest.min(c.get_real(vr::U).unwrap());
                }
                lowest
            };
            step(&mut c, 100.0);
            let rest = c.get_real(vr::U).unwrap();
            // The step; y waits out the new process's delay.
            c.set_real(vr::R, 0.717).unwrap();
            assert_eq!(
                step(&mut c, 4.0),
                -10.0,
                "fractional {fractional}: the old gains' u at its limit"
            );
            set_model(&mut c, [1.162, 21.857, 31.305, 4.333]);
            let kp = c.get_real(vr::KP).unwrap();
            assert!(kp < 1.0, "the raised model's Kp {kp}");
            // The new gains' own action on e = -1.11 from about where the integral was: u
            // off its limit at once, and down only by the new integral's ramp while y waits.
            let lowest = step(&mut c, 20.0);
            assert!(
                lowest > rest + 2.0 * kp * (0.717 - 1.829) - 1.0,
                "fractional {fractional}: u at {lowest} from a rest at {rest}"
            );
        }
    }

    #[test]
    fn a_step_of_w_across_the_range_moves_no_u() {
        // The operating days' flow steps too (one move in three): w from 0.05 to 0.3 L/s in
        // one sample with r = y, the parameters jump six-fold and u stays (bumpless).
        for fractional in [false, true] {
            let u = ramp(fractional, 0.0, 0.05);
            let jump = (u[1] - u[0]).abs();
            assert!(
                jump <= 1e-3 * u[0].abs(),
                "fractional {fractional}: u {} -> {} at the step",
                u[0],
                u[1]
            );
        }
    }

    #[test]
    fn a_set_point_fall_at_the_limit_while_w_moves_winds_nothing_up() {
        // Found in the random operating days: with u limited to the element's 0-36 kW, a
        // set-point step of -14 degC while the flow moved (so the parameters changed in the
        // same sample) drove u to +36 kW and the outlet to 115 degC. The bumpless match had
        // kept the *limited* output (0, the derivative's kick clamped) and moved the integral
        // to make the new parameters give it: +40 kW of windup. It must keep the unlimited
        // output, so a parameter change moves nothing, limited or not.
        for fractional in [false, true] {
            let mut c = heater_controller_instantiated(fractional);
            c.set_boolean(vr::LIMIT_OUTPUT, true).unwrap();
            c.set_real(vr::U_MIN, 0.0).unwrap();
            c.set_real(vr::U_MAX, 36.0).unwrap();
            c.exit_initialization(0.0).unwrap();
            c.set_real(vr::W, 0.06).unwrap();
            c.set_real(vr::R, 49.8).unwrap();
            c.set_real(vr::Y, 49.0).unwrap();
            let mut t = 0.0;
            // 200 s below the set-point: the integral builds u up (within the limits).
            for _ in 0..4000 {
                c.do_step(t, 0.05).unwrap();
                t += 0.05;
            }
            let before = c.get_real(vr::U).unwrap();
            assert!(before > 1.0, "{before}");
            // The set-point falls below y while w keeps moving: u may only fall.
            c.set_real(vr::R, 36.0).unwrap();
            for k in 0..400 {
                c.set_real(vr::W, 0.06 - 1e-5 * k as f64).unwrap();
                let u = c.get_real(vr::U).unwrap();
                assert!(
                    u <= before + 1e-9,
                    "fractional {fractional}, sample {k}: u rose from {before} to {u}"
                );
                c.do_step(t, 0.05).unwrap();
                t += 0.05;
            }
        }
    }

    /// Eq. 1's SOPTD model {K, L, tau1, tau2} of a training plant (data/training-reduced.json).
    fn training_reduced(family: i64, parameter: f64) -> [f64; 4] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data");
        let reduced: Vec<serde_json::Value> =
            serde_json::from_str(&std::fs::read_to_string(dir.join("training-reduced.json")).unwrap()).unwrap();
        let m = reduced
            .iter()
            .find(|p| p["family"] == family && p["parameter"] == parameter)
            .unwrap_or_else(|| panic!("P{family}({parameter}) in data/training-reduced.json"));
        ["K", "L", "tau1", "tau2"].map(|n| m[n].as_f64().unwrap())
    }

    /// The test bench's controller (the shipped map) handed P1(12)'s SOPTD model of eq. 1
    /// (the training set's) with its gain times `k_factor`, in a loop with P1(12) itself, or
    /// with that SOPTD model with its delay times `delay_factor` when that is not 1: a unit
    /// set-point step at t = 0 for 600 s. Returns max |e| up to the monitor's first warning
    /// (all of it without one), max |e| over the run, max |e| over the last 100 s, the
    /// back-off and the warnings.
    fn wrong_model(k_factor: f64, delay_factor: f64, monitor: bool, fractional: bool) -> (f64, f64, f64, f64, usize) {
        use plant_science::{Family, Plant, ProcessSimulator};
        let mut c = bench_controller_instantiated();
        c.set_integer(vr::CONTROLLER_TYPE, fractional as i32).unwrap();
        c.set_boolean(vr::MONITOR, monitor).unwrap();
        let [k, l, tau1, tau2] = training_reduced(1, 12.0);
        set_model(&mut c, [k * k_factor, l, tau1, tau2]);
        c.exit_initialization(0.0).unwrap();
        c.take_messages();
        let process = if delay_factor == 1.0 {
            Plant::TestBench {
                family: Family::P1,
                parameter: 12.0,
            }
            .process()
        } else {
            Plant::Soptd(SoptdModel {
                k,
                l: l * delay_factor,
                tau1,
                tau2,
            })
            .process()
        };
        let mut plant = ProcessSimulator::new(&process);
        c.set_real(vr::R, 1.0).unwrap();
        let (h, n) = (0.05, 12_000);
        let (mut worst, mut late, mut before_alarm) = (0.0f64, 0.0f64, 0.0f64);
        let mut warnings = 0;
        for k in 0..n {
            let t = k as f64 * h;
            let y = plant.output();
            let e = (1.0 - y).abs();
            if !e.is_finite() || e > 1e6 {
                return (f64::INFINITY, f64::INFINITY, f64::INFINITY, c.backoff(), warnings);
            }
            worst = worst.max(e);
            if warnings == 0 {
                before_alarm = worst;
            }
            if k >= n - 2000 {
                late = late.max(e);
            }
            c.set_real(vr::Y, y).unwrap();
            let u = c.get_real(vr::U).unwrap();
            c.do_step(t, h).unwrap();
            warnings += c.take_messages().iter().filter(|m| m.warning).count();
            plant.advance(t, u, h);
        }
        (before_alarm, worst, late, c.backoff(), warnings)
    }

    /// The bench controller of `controller_type`, `monitor` on or off, u limited to +-10 as in
    /// the identified scenario, handed the SOPTD `model` and initialized, and the P2 process
    /// of `parameter` it runs in (the identified continuous scenario's switches to P2 under
    /// an old process's model).
    fn limited_loop(
        controller_type: i32,
        monitor: bool,
        model: [f64; 4],
        parameter: f64,
    ) -> (FopidController, plant_science::Process) {
        use plant_science::{Family, Plant};
        let mut c = bench_controller_instantiated();
        c.set_integer(vr::CONTROLLER_TYPE, controller_type).unwrap();
        c.set_boolean(vr::MONITOR, monitor).unwrap();
        c.set_boolean(vr::LIMIT_OUTPUT, true).unwrap();
        c.set_real(vr::U_MIN, -10.0).unwrap();
        c.set_real(vr::U_MAX, 10.0).unwrap();
        set_model(&mut c, model);
        c.exit_initialization(0.0).unwrap();
        c.take_messages();
        let process = Plant::TestBench {
            family: Family::P2,
            parameter,
        }
        .process();
        (c, process)
    }

    /// The identified continuous scenario's seed 77: the FOPID handed P3(14.6)'s identified
    /// model (lags of 27 and 7.6 s: Kp 8.5, Kd 43) in a loop with P2(0.67), u limited to
    /// +-10, a set-point step from rest to 1.788 for 600 s. Returns max |e| after the
    /// monitor's first warning, max |e| over the last 100 s, the swings of u between its
    /// limits in them, and the warnings' texts.
    fn limit_cycle_loop(monitor: bool) -> (f64, f64, usize, Vec<String>) {
        use plant_science::ProcessSimulator;
        let (mut c, process) = limited_loop(1, monitor, [1.292, 1.008, 27.421, 7.630], 0.668);
        let mut plant = ProcessSimulator::new(&process);
        let r = 1.788;
        c.set_real(vr::R, r).unwrap();
        let (h, n) = (0.05, 12_000);
        let (mut after_alarm, mut late, mut swings, mut side) = (0.0f64, 0.0f64, 0, 0.0f64);
        let mut warnings = Vec::new();
        for k in 0..n {
            let t = k as f64 * h;
            let y = plant.output();
            c.set_real(vr::Y, y).unwrap();
            let u = c.get_real(vr::U).unwrap();
            if !warnings.is_empty() {
                after_alarm = after_alarm.max((r - y).abs());
            }
            if k >= n - 2000 {
                late = late.max((r - y).abs());
                let at = if u >= 10.0 {
                    1.0
                } else if u <= -10.0 {
                    -1.0
                } else {
                    0.0
                };
                swings += (at != 0.0 && side != 0.0 && at != side) as usize;
                if at != 0.0 {
                    side = at;
                }
            }
            c.do_step(t, h).unwrap();
            warnings.extend(c.take_messages().into_iter().filter(|m| m.warning).map(|m| m.text));
            plant.advance(t, u, h);
        }
        (after_alarm, late, swings, warnings)
    }

    /// The identified continuous scenario's seed 41 (PID): the controller handed an identified
    /// P3(16) model (K 0.893, L 4.03 s, lags 19.2 and 10.0 s; the supervisor's SIMC fallback,
    /// Kp 2.7 and Kd 17.7) when the plant switches to P2(0.80) at rest under u = 0.89, the
    /// set-point 0.50, u limited to +-10, the model never replaced. Returns the back-off's
    /// smallest value and its value at the end, max |e| over the last 100 s of 300 s, and
    /// the events logged.
    fn backoff_lock_loop() -> (f64, f64, f64, Vec<String>) {
        use plant_science::ProcessSimulator;
        let (mut c, process) = limited_loop(0, true, [0.893, 4.031, 19.222, 10.024], 0.801);
        let mut plant = ProcessSimulator::new(&process);
        plant.set_rest(0.89);
        let r = 0.501;
        c.set_real(vr::R, r).unwrap();
        let (h, n) = (0.05, 6_000);
        let (mut least, mut late) = (1.0f64, 0.0f64);
        let mut events = Vec::new();
        for k in 0..n {
            let t = k as f64 * h;
            let y = plant.output();
            c.set_real(vr::Y, y).unwrap();
            let u = c.get_real(vr::U).unwrap();
            if k >= n - 2000 {
                late = late.max((r - y).abs());
            }
            c.do_step(t, h).unwrap();
            least = least.min(c.backoff());
            events.extend(c.take_messages().into_iter().map(|m| m.text));
            plant.advance(t, u, h);
        }
        (least, c.backoff(), late, events)
    }

    #[test]
    fn a_calm_loop_eases_the_back_off_of_a_chain_of_alarms() {
        // Three alarms in 3 s take the gains to 1/64; the third fired on y's response to the
        // second's hold (u put at 3.6 where the process needs 0.5: u's mean over the last
        // half-waves, u having been at a limit for 51 % of the last period, where the
        // integral's share is held by the anti-windup; its mean there was -0.04), and held at
        // 1/64 the loop sat at y = 3 with |e| above 2.0 to the end. Calm, the gains come back a
        // step at a time to the first alarm's quarter, no further (the schedule's gains were
        // found unstable), and the loop tracks.
        let (least, end, late, events) = backoff_lock_loop();
        let eased = events.iter().filter(|e| e.contains("the loop is calm")).count();
        assert!(least <= 1.0 / 64.0, "the gains went only to {least}: {events:?}");
        assert!(
            end == 0.25 && eased == 2,
            "back-off {end} at the end, eased {eased} times: {events:?}"
        );
        assert!(late < 0.5, "|e| {late} in the last 100 s (2.0 without easing)");
        // Gains 20 to 330 times too high: an easing that fires again lowers the ceiling to
        // the level below it, so the gains do not hunt between two levels, and the loop settles.
        for k_factor in [0.05, 0.01, 0.003] {
            let (_, _, late, backoff, warnings) = wrong_model(k_factor, 1.0, true, false);
            assert!(
                late < 0.05 && warnings == 1,
                "K x {k_factor}: |e| {late} in the last 100 s, back-off {backoff}, {warnings} warnings"
            );
        }
    }

    /// The identified grid scenario with noise, seed 65 (PID): the controller handed a model
    /// of P3(2.0) fitted with too short a delay (K 1.318, L 0.252 s, lags 3.42 and 1.62 s; the
    /// reduction's L is 0.66 s: the SIMC fallback's Kp 4.0, Ki 0.79 and Kd 4.4) runs P3(2.0)
    /// at a set-point of 1.18 for 60 s, then the plant switches to P2(0.60) at rest there, and
    /// the set-point to 0.998, for 30 s; white noise of sd 0.01 on the measured y (seeded), u
    /// limited to +-10, the model never replaced. Returns the time of the first alarm, max |e|
    /// from 2 s after it to the end, and the events logged.
    fn noisy_growth_loop() -> (f64, f64, Vec<String>) {
        use plant_science::{Family, Plant, ProcessSimulator};
        let (mut c, switched_to) = limited_loop(0, true, [1.318, 0.252, 3.421, 1.616], 0.60);
        let fitted_on = Plant::TestBench {
            family: Family::P3,
            parameter: 2.0,
        }
        .process();
        let mut plant = ProcessSimulator::new(&fitted_on);
        plant.set_rest(1.18);
        let mut r = 1.18;
        c.set_real(vr::R, r).unwrap();
        // Gaussian noise from a fixed xorshift generator (Box-Muller): the same every run.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (h, switch, n) = (0.05, 1_200, 1_800);
        let (mut alarm, mut after) = (None, 0.0f64);
        let mut events = Vec::new();
        for k in 0..n {
            let t = k as f64 * h;
            if k == switch {
                // At rest under u's mean (u swings within +-3 of it on y's noise).
                plant = ProcessSimulator::new(&switched_to);
                plant.set_rest(1.18);
                r = 0.998;
                c.set_real(vr::R, r).unwrap();
            }
            let noise = 0.01 * (-2.0 * (1.0 - uniform()).ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
            let y = plant.output();
            c.set_real(vr::Y, y + noise).unwrap();
            let u = c.get_real(vr::U).unwrap();
            if alarm.is_some_and(|a| t >= a + 2.0) {
                after = after.max((r - y).abs());
            }
            c.do_step(t, h).unwrap();
            let messages: Vec<String> = c.take_messages().into_iter().map(|m| m.text).collect();
            if alarm.is_none() && messages.iter().any(|m| m.contains("monitor: ")) {
                alarm = Some(t + h);
            }
            events.extend(messages);
            plant.advance(t, u, h);
        }
        (alarm.unwrap_or(f64::NAN), after, events)
    }

    #[test]
    fn a_growth_alarm_holds_u_at_the_integral_s_midline() {
        // The P3 model's gains swing P2(0.60) (u from -10 to 10 every 1.3 s, at a limit for
        // 38 % of the last period) and the monitor fires on growth 6 s after the switch. Held
        // at u's mean over the half-wave that grew and the one before (3.0, where the process
        // needs 1.0), y rose to 2.5 within 4 s under the backed-off gains (and a second
        // alarm's 1/16); held at the integral's share over the last period (0.97), y stays
        // within 0.18 of the set-point from 2 s after the alarm, the step being 0.18.
        let (alarm, after, events) = noisy_growth_loop();
        assert!(alarm > 60.0 && alarm < 80.0, "the first alarm at {alarm} s: {events:?}");
        assert!(
            after < 1.5 * 0.182,
            "|e| {after} from 2 s after the alarm at {alarm} s: {events:?}"
        );
    }

    #[test]
    fn the_monitor_catches_a_limit_cycle_about_an_offset() {
        // Without the monitor u swings between its limits to the end, e on one side of zero.
        let (_, late, swings, warnings) = limit_cycle_loop(false);
        assert!(
            late > 0.25 && swings > 50,
            "without the monitor: |e| {late} and {swings} swings in the last 100 s"
        );
        assert_eq!(warnings, Vec::<String>::new());
        // With it the limit cycle fires (one warning per episode), and u goes to the cycle's
        // midline less the derivative's share: |e| stays within 1.25 times the step (1.88;
        // held at the half-period's mean, y went to -6.5, |e| 8.3; with the derivative's
        // snapshot, to -1.1, |e| 2.9) and the loop settles under the backed-off gains.
        let (after_alarm, late, swings, warnings) = limit_cycle_loop(true);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("u swinging between its limits"), "{warnings:?}");
        assert!(after_alarm < 1.25 * 1.788, "|e| {after_alarm} after the alarm");
        assert!(
            late < 0.01 && swings == 0,
            "|e| {late} and {swings} swings in the last 100 s"
        );
    }

    #[test]
    fn the_supervisor_refuses_a_schedule_without_integral_action() {
        // The paper's network schedules the PID with Ki = 0 on P1(34) (eq. 1's model of the
        // training set): stable, and it would never reach a set-point. Supervised, the
        // fallback is in force, with integral action; unsupervised (the paper's scheme) the
        // network's answer stands.
        for supervisor in [true, false] {
            let mut c = bench_controller_instantiated();
            c.set_integer(vr::CONTROLLER_TYPE, 0).unwrap();
            c.set_integer(vr::NETWORK, 1).unwrap();
            c.set_boolean(vr::SUPERVISOR, supervisor).unwrap();
            set_model(&mut c, training_reduced(1, 34.0));
            c.exit_initialization(0.0).unwrap();
            let ki = c.get_real(vr::KI).unwrap();
            let fallback = c.get_boolean(vr::FALLBACK).unwrap();
            if supervisor {
                assert!(fallback && ki > 0.0, "supervised: fallback {fallback}, Ki {ki}");
            } else {
                assert!(!fallback && ki == 0.0, "the paper's network gives Ki = {ki} here");
            }
        }
    }

    #[test]
    fn the_monitor_acts_before_a_wrong_model_destabilizes_the_loop() {
        // The model check passes (it sees only the model it was handed), the real loop is
        // unstable: K x 0.2 (gains 5x too high), and a process whose delay is 5 times the
        // model's.
        for (k_factor, l_factor) in [(0.2, 1.0), (1.0, 5.0)] {
            for fractional in [false, true] {
                let (_, unmonitored, _, _, _) = wrong_model(k_factor, l_factor, false, fractional);
                let worst = unmonitored;
                assert!(
                    worst > 10.0,
                    "K x {k_factor}, L x {l_factor}, fractional {fractional}: without the monitor |e| peaks at only {worst}"
                );
                let (at_alarm, worst, late, backoff, warnings) = wrong_model(k_factor, l_factor, true, fractional);
                assert!(
                    at_alarm < 3.0,
                    "K x {k_factor}, L x {l_factor}, fractional {fractional}: |e| reached {at_alarm} before the alarm (3 x the step allowed)"
                );
                // The half-wave in progress runs its course (P1(12)'s twelve lags), then the
                // loop settles.
                assert!(
                    worst < 10.0,
                    "K x {k_factor}, L x {l_factor}, fractional {fractional}: |e| {worst}"
                );
                eprintln!(
                    "monitor: K x {k_factor}, delay x {l_factor}, fractional {fractional}: without it |e| {unmonitored:.3e}; \
                     with it |e| {at_alarm:.3} at the alarm, peak {worst:.3}, backoff {backoff}"
                );
                assert!(
                    late < 0.05,
                    "K x {k_factor}, L x {l_factor}, fractional {fractional}: no recovery, |e| {late} in the last 100 s"
                );
                assert!(backoff < 1.0 && warnings == 1, "backoff {backoff}, {warnings} warnings");
            }
        }
        // The right model: the monitor never fires.
        for fractional in [false, true] {
            let (_, worst, late, backoff, warnings) = wrong_model(1.0, 1.0, true, fractional);
            assert!(
                backoff == 1.0 && warnings == 0 && late < 0.01,
                "{worst} {late} {backoff}"
            );
        }
    }

    #[test]
    fn a_restored_state_scheduled_on_w_continues_bit_for_bit() {
        // B saves and restores its state half-way (the decisions per node kept, the same
        // settings); A runs through. u agrees to the bit.
        let (mut a, mut b) = (heater_controller(true), heater_controller(true));
        a.set_real(vr::R, 1.0).unwrap();
        b.set_real(vr::R, 1.0).unwrap();
        for k in 0..400 {
            let w = 0.05 + 0.25 * (k as f64 / 400.0);
            if k == 200 {
                let saved = b.state();
                b.set_state(&saved).unwrap();
            }
            for c in [&mut a, &mut b] {
                c.set_real(vr::W, w).unwrap();
                c.set_real(vr::Y, 0.5 * (k as f64 * 0.01).sin()).unwrap();
            }
            assert_eq!(
                a.get_real(vr::U).unwrap().to_bits(),
                b.get_real(vr::U).unwrap().to_bits(),
                "{k}"
            );
            a.do_step(k as f64 * 0.05, 0.05).unwrap();
            b.do_step(k as f64 * 0.05, 0.05).unwrap();
        }
    }

    #[test]
    fn between_nodes_the_interpolated_loop_meets_the_supervisors_requirements() {
        // The supervisor checks the loop at the grid's nodes; between them the controller
        // runs interpolated gains. At every midpoint, with the model at that w, the loop as
        // realized (Oustaloup at the sample step) is stable with the margins a node needs.
        for fractional in [false, true] {
            let mut c = heater_controller(fractional);
            let s = c.measured.clone().unwrap();
            let requirements = c.scheduler.maps.requirements;
            for i in 0..NODES - 1 {
                c.w = (s.node_w(i) * s.node_w(i + 1)).sqrt();
                let d = c.measured_decision();
                assert_eq!(d.source, Source::Network, "node {i}");
                let check = controller_science::supervisor::check_loop(&d.params, &s.model_at(c.w).0, 0.05);
                assert!(
                    check.meets(&requirements),
                    "fractional {fractional}, w = {}: {check:?}",
                    c.w
                );
            }
        }
    }

    #[test]
    fn w_outside_the_points_is_clamped_and_flagged() {
        let mut c = heater_controller(true);
        c.set_real(vr::W, 0.1).unwrap();
        assert!(c.get_boolean(vr::IN_DOMAIN).unwrap());
        let inside = c.get_real(vr::KP).unwrap();
        c.set_real(vr::W, 0.3).unwrap();
        let top = c.get_real(vr::KP).unwrap();
        c.set_real(vr::W, 3.0).unwrap();
        assert!(!c.get_boolean(vr::IN_DOMAIN).unwrap());
        assert_eq!(c.get_real(vr::KP).unwrap(), top);
        assert_ne!(inside, top);
    }

    #[test]
    fn without_points_against_w_the_source_is_refused() {
        let mut c = bench_controller_instantiated();
        let e = c.set_integer(vr::SCHEDULING_SOURCE, 1).unwrap_err();
        assert!(e.message().contains("resources/scheduling.json"), "{e}");
    }
}
