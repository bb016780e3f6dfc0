//! Scheduling, the paper's Fig. 2: the SOPTD model `{K, L, tau1, tau2}` of the current
//! process in, the PID or FOPID parameters out. Two networks: the paper's exact RBF
//! interpolation (`RbfScheduler`, `data/rbf.json`) and the generalizing map
//! (`MapScheduler`, `data/schedule.json`), both under the hierarchical supervisor
//! (`Scheduler::schedule`).

use crate::fo::Approximation;
use crate::fopid::FopidParams;
use crate::map::ScheduleMap;
use crate::rbf::RbfNetwork;
use crate::supervisor::{check_realized, simc, structure_failure, LoopCheck, Requirements};
use crate::tuning::CostSettings;
use plant_science::SoptdModel;
use serde::{Deserialize, Serialize};

pub const PID_OUTPUTS: [&str; 3] = ["Kp", "Ki", "Kd"];
pub const FOPID_OUTPUTS: [&str; 5] = ["Kp", "Ki", "Kd", "lambda", "mu"];

/// The two networks and the settings of the tuning they learned from (the sample step h).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfScheduler {
    pub cost: CostSettings,
    pub pid: RbfNetwork,
    pub fopid: RbfNetwork,
}

/// The network input `{K, L, tau1, tau2}`.
pub fn soptd_input(m: &SoptdModel) -> [f64; 4] {
    [m.k, m.l, m.tau1, m.tau2]
}

impl RbfScheduler {
    pub fn from_json(text: &str) -> Result<Self, String> {
        let s: RbfScheduler = serde_json::from_str(text).map_err(|e| format!("not a valid rbf.json: {e}"))?;
        if s.pid.outputs != PID_OUTPUTS || s.fopid.outputs != FOPID_OUTPUTS {
            return Err(
                "rbf.json: the networks' outputs must be Kp, Ki, Kd (PID) and Kp, Ki, Kd, lambda, mu (FOPID)".into(),
            );
        }
        Ok(s)
    }

    pub fn pid_params(&self, m: &SoptdModel) -> FopidParams {
        let mut out = [0.0; 3];
        self.pid.evaluate(&soptd_input(m), &mut out);
        FopidParams::from_slice(&out)
    }

    pub fn fopid_params(&self, m: &SoptdModel) -> FopidParams {
        let mut out = [0.0; 5];
        self.fopid.evaluate(&soptd_input(m), &mut out);
        FopidParams::from_slice(&out)
    }
}

/// The generalizing maps (`map`) with the settings they were tuned and checked at: this is
/// `data/schedule.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapScheduler {
    pub cost: CostSettings,
    pub requirements: Requirements,
    pub pid: ScheduleMap,
    pub fopid: ScheduleMap,
}

impl MapScheduler {
    pub fn from_json(text: &str) -> Result<Self, String> {
        let s: MapScheduler = serde_json::from_str(text).map_err(|e| format!("not a valid schedule.json: {e}"))?;
        if s.pid.fractional || !s.fopid.fractional {
            return Err("schedule.json: the maps must be the PID map then the FOPID map".into());
        }
        Ok(s)
    }
}

/// Which network schedules the parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Network {
    /// The generalizing map (`data/schedule.json`), the default.
    #[default]
    Map,
    /// The paper's exact 38-point RBF network of eqs. 9-10 (`data/rbf.json`).
    Paper,
}

/// Where the parameters in force came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Source {
    /// The network, inside its domain and (when supervised) passing the loop check.
    Network,
    /// The supervisor's robust fallback (SIMC) replaced the network's answer.
    Fallback,
    /// The SOPTD inputs cannot be scheduled (K = 0, a negative or non-finite delay or lag):
    /// the parameters in force stay.
    Kept,
}

/// One scheduling decision: the parameters and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub params: FopidParams,
    pub source: Source,
    pub in_domain: bool,
    /// The loop check of the parameters chosen (None for `Kept`).
    pub check: Option<LoopCheck>,
    /// Why the network's answer was not used (empty when it was).
    pub reason: String,
}

impl Decision {
    pub fn fallback(&self) -> bool {
        self.source != Source::Network
    }
}

/// The networks, the maps and the supervisor: what the controller FMU, `fopid evaluate`
/// and the master's reports all schedule with.
#[derive(Clone, Debug, PartialEq)]
pub struct Scheduler {
    pub maps: MapScheduler,
    pub paper: RbfScheduler,
}

impl Scheduler {
    /// Schedules a PID (`fractional` false: lambda = mu = 1) or a FOPID for the SOPTD model
    /// `m` at the sample step `h`. With `supervise`, the network's answer must lie in the
    /// map's domain and pass the loop check (`supervisor`), or the robust fallback is used;
    /// without, the network's answer is taken as it is (the paper's scheme).
    pub fn schedule(&self, network: Network, fractional: bool, supervise: bool, m: &SoptdModel, h: f64) -> Decision {
        let approximation = self.maps.cost.approximation;
        self.schedule_realized(network, fractional, supervise, m, h, &approximation)
    }

    /// `schedule` for a controller realized with `approximation`: the loop check is of that
    /// realization (the controller FMU's own setting).
    pub fn schedule_realized(
        &self,
        network: Network,
        fractional: bool,
        supervise: bool,
        m: &SoptdModel,
        h: f64,
        approximation: &Approximation,
    ) -> Decision {
        let map = if fractional { &self.maps.fopid } else { &self.maps.pid };
        if m.k < 0.0 && m.validate().is_ok() {
            // The process acts against the controller's action (a sign change at run time, or
            // a direct-acting process behind a reverse-acting controller): the networks know
            // positive gains only, and their answer would be positive feedback. SIMC of the
            // model itself has the right sign; flagged whether or not the supervisor is on.
            let (params, check) = robust_fallback(m, h, &self.maps.requirements, approximation);
            return Decision {
                params,
                source: Source::Fallback,
                in_domain: false,
                check: Some(check),
                reason: format!(
                    "the SOPTD gain K = {} is negative: the process's output falls as u rises, against the controller's action (set action = -1, direct acting, for such a process); the SIMC fallback of the right sign is in force",
                    m.k
                ),
            };
        }
        let Some(out) = map.evaluate(m) else {
            return Decision {
                params: FopidParams::pid(0.0, 0.0, 0.0),
                source: Source::Kept,
                in_domain: false,
                check: None,
                reason: format!(
                    "the SOPTD model K = {}, L = {}, tau1 = {}, tau2 = {} cannot be scheduled (K must be > 0, L, tau1, tau2 >= 0 and finite, L + tau1 + tau2 > 0)",
                    m.k, m.l, m.tau1, m.tau2
                ),
            };
        };
        let mut params = match network {
            Network::Map => out.params,
            Network::Paper if fractional => self.paper.fopid_params(m),
            Network::Paper => self.paper.pid_params(m),
        };
        if !fractional {
            params.lambda = 1.0;
            params.mu = 1.0;
        }
        let process = plant_science::Plant::Soptd(*m).process();
        let check = check_realized(&params, approximation, &process, h);
        let req = &self.maps.requirements;
        let refused = structure_failure(&params);
        if !supervise || (out.in_domain && check.meets(req) && refused.is_none()) {
            return Decision {
                params,
                source: Source::Network,
                in_domain: out.in_domain,
                check: Some(check),
                reason: String::new(),
            };
        }
        let reason = if let (true, Some(refused)) = (out.in_domain, &refused) {
            format!("the scheduled parameters are refused: {refused}")
        } else if out.in_domain {
            format!("the scheduled loop fails the check: {}", check.failures(req))
        } else {
            format!(
                "the SOPTD model is outside the training domain (distance {:.2} > {:.2})",
                out.distance, map.domain_radius
            )
        };
        let (params, check) = robust_fallback(m, h, req, approximation);
        Decision {
            params,
            source: Source::Fallback,
            in_domain: out.in_domain,
            check: Some(check),
            reason,
        }
    }
}

/// SIMC with tau_c = L + h/2, doubled until the loop meets the requirements (at most five
/// times; the last is used either way and its check says so).
/// The loops are checked with the controller realized with `approximation`.
pub fn robust_fallback(
    m: &SoptdModel,
    h: f64,
    req: &Requirements,
    approximation: &Approximation,
) -> (FopidParams, LoopCheck) {
    let process = plant_science::Plant::Soptd(*m).process();
    let mut tau_c = (m.l + 0.5 * h).max(0.1 * m.tau1.max(m.tau2));
    let mut best = None;
    for _ in 0..6 {
        let p = simc(m, h, tau_c);
        let c = check_realized(&p, approximation, &process, h);
        best = Some((p, c));
        if c.meets(req) {
            break;
        }
        tau_c *= 2.0;
    }
    best.expect("at least one try")
}
