//! The layer turns a model's typed errors into FMI statuses: a warning is done and
//! reported, a discard leaves the step failed but the instance readable, an error fails.

use crate::fmi2::{fmi2Status_fmi2Discard, fmi2Status_fmi2Error, fmi2Status_fmi2OK, fmi2Status_fmi2Warning};
use crate::model::*;
use crate::testing::Target;

pub mod vr {
    pub const MODE: u32 = 0;
    pub const Y: u32 = 1;
}

const VARIABLES: &[Variable] = &[
    Variable::new("mode", vr::MODE, VarType::Real, Causality::Input, Variability::Discrete)
        .start(0.0)
        .describe("What the next call reports: 0 OK, 1 warning, 2 discard, 3 error"),
    Variable::new("y", vr::Y, VarType::Real, Causality::Output, Variability::Continuous)
        .depends_on(&[])
        .describe("Steps taken"),
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Statuses",
    model_identifier: "Statuses",
    description: "A model whose calls report what its mode says",
    generation_tool: "fmi2-slave tests",
    version: "0",
    variables: VARIABLES,
    units: &[],
    log_categories: &[("logStatusWarning", "Warnings"), ("logStatusError", "Errors")],
    default_experiment: (0.0, 1.0, 0.1),
};

struct Statuses {
    mode: f64,
    steps: f64,
}

impl Statuses {
    fn report(&self) -> ModelResult<()> {
        match self.mode as i32 {
            1 => Err(ModelError::Warning("a warning".into())),
            2 => Err(ModelError::Discard("a discard".into())),
            3 => Err("an error".into()),
            _ => Ok(()),
        }
    }
}

impl CoSimulation for Statuses {
    type State = (f64, f64);

    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn instantiate(_: &InstantiateContext) -> ModelResult<Self> {
        Ok(Statuses { mode: 0.0, steps: 0.0 })
    }
    fn get_real(&mut self, vr: u32) -> ModelResult<f64> {
        Ok(if vr == vr::MODE { self.mode } else { self.steps })
    }
    fn set_real(&mut self, _: u32, value: f64) -> ModelResult<()> {
        self.mode = value;
        self.report()
    }
    fn exit_initialization(&mut self, _: f64) -> ModelResult<()> {
        Ok(())
    }
    fn do_step(&mut self, _: f64, _: f64) -> ModelResult<()> {
        // A warning comes with a step taken; a discard or an error without.
        if self.mode < 2.0 {
            self.steps += 1.0;
        }
        self.report()
    }
    fn reset(&mut self) -> ModelResult<()> {
        *self = Statuses { mode: 0.0, steps: 0.0 };
        Ok(())
    }
    fn state(&self) -> Self::State {
        (self.mode, self.steps)
    }
    fn set_state(&mut self, s: &Self::State) -> ModelResult<()> {
        (self.mode, self.steps) = *s;
        Ok(())
    }
}

crate::export_fmi2!(Statuses);

fn target() -> Target {
    Target {
        api: fmi2_exports::api(),
        info: &INFO,
        resources: std::env::temp_dir(),
        joint: &[],
        needs_resources: true,
    }
}

/// A live instance of the test model, initialized at t = 0 (stepping).
fn stepping() -> (crate::ffi::Api, crate::fmi2::fmi2Component) {
    let t = target();
    let api = t.api;
    let c = t.instantiate(false, false);
    assert!(!c.is_null());
    // SAFETY: c is a live instance of this model.
    unsafe {
        assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        assert_eq!((api.enter_initialization_mode)(c), fmi2Status_fmi2OK);
        assert_eq!((api.exit_initialization_mode)(c), fmi2Status_fmi2OK);
    }
    (api, c)
}

#[test]
fn warnings_are_done_discards_fail_the_step_and_leave_the_instance_readable() {
    let (api, c) = stepping();
    let (mode, y) = (vr::MODE, vr::Y);
    let mut v = 0.0;
    // SAFETY: c is a live instance of this model; every buffer holds one value.
    unsafe {
        // A setter's warning: the value is set, the status says so.
        assert_eq!((api.set_real)(c, &mode, 1, &1.0), fmi2Status_fmi2Warning);
        assert_eq!((api.get_real)(c, &mode, 1, &mut v), fmi2Status_fmi2OK);
        assert_eq!(v, 1.0);
        // A step's warning: the step is taken and the time advances.
        assert_eq!((api.do_step)(c, 0.0, 0.1, 1), fmi2Status_fmi2Warning);
        assert_eq!((api.get_real)(c, &y, 1, &mut v), fmi2Status_fmi2OK);
        assert_eq!(v, 1.0);
        assert_eq!((api.set_real)(c, &mode, 1, &0.0), fmi2Status_fmi2OK);
        assert_eq!(
            (api.do_step)(c, 0.1, 0.1, 1),
            fmi2Status_fmi2OK,
            "the time advanced after the warning"
        );
        // A step's discard: not taken, the instance still answers getters, no further step.
        assert_eq!((api.set_real)(c, &mode, 1, &2.0), fmi2Status_fmi2Discard);
        assert_eq!((api.do_step)(c, 0.2, 0.1, 1), fmi2Status_fmi2Discard);
        assert_eq!((api.get_real)(c, &y, 1, &mut v), fmi2Status_fmi2OK);
        assert_eq!(v, 2.0, "the discarded step was not taken");
        assert_eq!(
            (api.do_step)(c, 0.2, 0.1, 1),
            fmi2Status_fmi2Error,
            "a failed step ends stepping"
        );
        // Reset, then an error: fmi2Error.
        assert_eq!((api.reset)(c), fmi2Status_fmi2OK);
        assert_eq!((api.set_real)(c, &mode, 1, &3.0), fmi2Status_fmi2Error);
        (api.free_instance)(c);
    }
}

#[test]
fn a_step_error_leaves_the_instance_in_the_error_state() {
    let (api, c) = stepping();
    let (mode, y) = (vr::MODE, vr::Y);
    let mut v = 0.0;
    // SAFETY: c is a live instance of this model; every buffer holds one value.
    unsafe {
        assert_eq!((api.do_step)(c, 0.0, 0.1, 1), fmi2Status_fmi2OK);
        // fmi2CancelStep: there is never an asynchronous step to cancel.
        assert_eq!((api.cancel_step)(c), fmi2Status_fmi2Error);
        assert_eq!(
            (api.do_step)(c, 0.1, 0.1, 1),
            fmi2Status_fmi2OK,
            "cancel changed nothing"
        );
        let mut saved: crate::fmi2::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!((api.get_fmu_state)(c, &mut saved), fmi2Status_fmi2OK);
        // The model's error in a step: fmi2Error, and the Error state (FMI 2.0, 4.2.4),
        // not StepFailed: no terminate, no setter, no step; getters and reset still answer.
        assert_eq!((api.set_real)(c, &mode, 1, &3.0), fmi2Status_fmi2Error);
        assert_eq!((api.do_step)(c, 0.2, 0.1, 1), fmi2Status_fmi2Error);
        assert_eq!(
            (api.terminate)(c),
            fmi2Status_fmi2Error,
            "terminate is not allowed in Error"
        );
        assert_eq!(
            (api.set_real)(c, &mode, 1, &0.0),
            fmi2Status_fmi2Error,
            "no setter in Error"
        );
        assert_eq!((api.do_step)(c, 0.2, 0.1, 1), fmi2Status_fmi2Error);
        assert_eq!(
            (api.get_real)(c, &y, 1, &mut v),
            fmi2Status_fmi2OK,
            "getters for diagnosis"
        );
        assert_eq!(v, 2.0, "the failed step was not taken");
        // A state saved before the error restores the instance (FMI 2.0, 2.1.3).
        assert_eq!((api.set_fmu_state)(c, saved), fmi2Status_fmi2OK);
        assert_eq!(
            (api.do_step)(c, 0.2, 0.1, 1),
            fmi2Status_fmi2OK,
            "restored to StepComplete"
        );
        assert_eq!((api.free_fmu_state)(c, &mut saved), fmi2Status_fmi2OK);
        // And after another error, reset leads on.
        assert_eq!((api.set_real)(c, &mode, 1, &3.0), fmi2Status_fmi2Error);
        assert_eq!((api.do_step)(c, 0.3, 0.1, 1), fmi2Status_fmi2Error);
        assert_eq!((api.reset)(c), fmi2Status_fmi2OK);
        assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        (api.free_instance)(c);
    }
}

/// The GUID is a hash of the model description: the same table gives the same GUID, and a
/// change of one variable (a start value, a new variable) gives another, so a binary and a
/// modelDescription.xml of different tables are told apart at fmi2Instantiate.
#[test]
fn the_guid_follows_the_variable_table() {
    use crate::description::{guid, model_description};
    let g = guid(&INFO);
    assert_eq!(g, guid(&INFO));
    assert!(model_description(&INFO).contains(&format!("guid=\"{g}\"")));
    assert_eq!(g.len(), 38, "{g}: a braced UUID");
    static CHANGED_START: [Variable; 2] = [
        Variable::new("mode", vr::MODE, VarType::Real, Causality::Input, Variability::Discrete)
            .start(1.0)
            .describe("What the next call reports: 0 OK, 1 warning, 2 discard, 3 error"),
        VARIABLES[1],
    ];
    static ONE_MORE: [Variable; 3] = [
        VARIABLES[0],
        VARIABLES[1],
        Variable::new("z", 2, VarType::Real, Causality::Output, Variability::Continuous).depends_on(&[]),
    ];
    for variables in [&CHANGED_START[..], &ONE_MORE[..], &VARIABLES[..1]] {
        let other = ModelInfo { variables, ..INFO };
        assert_ne!(guid(&other), g, "{} variables", variables.len());
    }
    // And a binary refuses the XML of another table.
    let t = target();
    let c = t.instantiate(true, false);
    assert!(c.is_null());
}
