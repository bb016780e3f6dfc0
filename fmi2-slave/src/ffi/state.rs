//! The FMI 2.0 co-simulation states and, for every function, the mask of states it may
//! be called in.

/// The FMI 2.0 co-simulation states (FMI 2.0 section 4.2.4), as bits for masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
}

impl State {
    pub(crate) fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepFailed => "StepFailed",
            State::Terminated => "Terminated",
            State::Error => "Error",
        }
    }
}

pub(crate) const INSTANTIATED: u32 = State::Instantiated as u32;
pub(crate) const INIT: u32 = State::InitializationMode as u32;
pub(crate) const STEP_COMPLETE: u32 = State::StepComplete as u32;
pub(crate) const STEP_FAILED: u32 = State::StepFailed as u32;
pub(crate) const TERMINATED: u32 = State::Terminated as u32;
pub(crate) const ERROR: u32 = State::Error as u32;
pub(crate) const ANY: u32 = INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;

/// Which states each function may be called in.
pub mod mask {
    use super::*;
    pub const SET_DEBUG_LOGGING: u32 = ANY;
    pub const SETUP_EXPERIMENT: u32 = INSTANTIATED;
    pub const ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
    pub const EXIT_INITIALIZATION_MODE: u32 = INIT;
    pub const TERMINATE: u32 = STEP_COMPLETE | STEP_FAILED;
    pub const RESET: u32 = ANY;
    pub const GET: u32 = INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;
    pub const SET: u32 = INSTANTIATED | INIT | STEP_COMPLETE;
    pub const GET_FMU_STATE: u32 = INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;
    pub const SET_FMU_STATE: u32 = INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;
    pub const DO_STEP: u32 = STEP_COMPLETE;
    pub const GET_STATUS: u32 = STEP_COMPLETE | STEP_FAILED | TERMINATED;
    /// Any state: the function itself answers every call with fmi2Error (see `cancel_step`).
    pub const CANCEL_STEP: u32 = ANY;
}
