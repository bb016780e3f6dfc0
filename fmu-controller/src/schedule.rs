//! The scheduling networks of the paper's Fig. 2: the SOPTD model `{K, L, tau1, tau2}` of
//! the current process in, the PID or FOPID parameters out. This is `data/rbf.json`.

use crate::fopid::FopidParams;
use crate::rbf::RbfNetwork;
use crate::tuning::CostSettings;
use fmu_plant::SoptdModel;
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
