//! Random call sequences through an FMU's exported C functions (feature `testing`): a
//! reference of the FMI 2.0 state machine says which calls must fail and which must
//! succeed, and every call must answer without crashing. Also a save/restore continuation
//! check.
//!
//! Strictness: a call the reference says is legal must return fmi2OK, until the sequence
//! has given the model a reason to refuse: an earlier refusal, or a non-start value of one
//! of the target's `joint` variables, which the model checks together with others when it
//! uses them (the plant validates a family and its parameter together at the next step;
//! the controller checks wLow below wHigh at the end of initialization). From then on a
//! legal call may answer fmi2OK or fmi2Error. A value the model accepted for any other
//! variable keeps the oracle strict, and an illegal call must fail always.

use crate::ffi::Api;
use crate::fmi2::*;
use crate::model::{Causality, ModelInfo, VarType};
use proptest::prelude::*;
use std::ffi::{c_char, c_void, CString};

/// A logger that drops every message. FMI's logger is variadic, which stable Rust cannot
/// define; this one takes the five fixed arguments and ignores the rest.
fn quiet_logger() -> fmi2CallbackLogger {
    unsafe extern "C" fn ignore(_: *mut c_void, _: fmi2String, _: fmi2Status, _: fmi2String, _: fmi2String) {}
    type Fixed = unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String);
    // SAFETY: on the C calling conventions of the supported platforms (x86-64 System V,
    // AArch64) a variadic call passes the fixed arguments exactly as a call of the
    // non-variadic function with those parameters does, and the callee that reads none of
    // the variadic ones is unaffected by them; the FMUs under test pass "%s" and one string.
    Some(unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(ignore)
    })
}

// The C library's memory functions (std links it), which FMI 2.0 requires an importer to
// hand over.
extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

unsafe extern "C" fn test_calloc(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc's own contract; any sizes are allowed (it returns NULL when it fails).
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn test_free(p: *mut c_void) {
    // SAFETY: p is NULL or came from test_calloc.
    unsafe { free(p) }
}

/// One call of a random sequence.
#[derive(Clone, Debug)]
pub enum Call {
    Instantiate { bad_guid: bool, bad_location: bool },
    Free,
    UseAfterFree,
    Setup { start: f64 },
    EnterInit,
    ExitInit,
    DoStep { offset: f64, h: f64 },
    SetReal { index: usize, value: f64 },
    GetReal { index: usize },
    SetInteger { index: usize, value: i32 },
    UnknownReference,
    NullArguments,
    Terminate,
    Reset,
    SaveRestore,
    DebugLogging { index: usize, on: bool },
}

pub fn call() -> impl Strategy<Value = Call> {
    let value = prop_oneof![
        3 => -5.0f64..5.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(0.0),
    ];
    prop_oneof![
        2 => (any::<bool>(), any::<bool>()).prop_map(|(a, b)| Call::Instantiate { bad_guid: a && b, bad_location: a && !b }),
        1 => Just(Call::Free),
        1 => Just(Call::UseAfterFree),
        2 => prop_oneof![Just(0.0), -1.0f64..1.0, Just(f64::NAN)].prop_map(|start| Call::Setup { start }),
        2 => Just(Call::EnterInit),
        2 => Just(Call::ExitInit),
        6 => (prop_oneof![4 => Just(0.0), 1 => -0.5f64..0.5], prop_oneof![4 => 0.01f64..0.3, 1 => Just(0.0), 1 => Just(-0.1), 1 => Just(f64::NAN)])
            .prop_map(|(offset, h)| Call::DoStep { offset, h }),
        4 => (0usize..64, value).prop_map(|(index, value)| Call::SetReal { index, value }),
        3 => (0usize..64).prop_map(|index| Call::GetReal { index }),
        2 => (0usize..64, -2i32..6).prop_map(|(index, value)| Call::SetInteger { index, value }),
        1 => Just(Call::UnknownReference),
        1 => Just(Call::NullArguments),
        1 => Just(Call::Terminate),
        1 => Just(Call::Reset),
        1 => Just(Call::SaveRestore),
        1 => (0usize..8, any::<bool>()).prop_map(|(index, on)| Call::DebugLogging { index, on }),
    ]
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    /// After a step's fmi2Error. (StepFailed, after fmi2Discard, does not occur: a model
    /// under this oracle may answer a legal call only with OK or Error.)
    Error,
}

/// An FMU under test: its exports, model description and resources.
pub struct Target {
    pub api: Api,
    pub info: &'static ModelInfo,
    pub resources: std::path::PathBuf,
    /// Variables the model checks together with others, when it uses them (at the end of
    /// initialization or at the next step), so an accepted value may still make a later
    /// legal call fail: setting one of them to a value other than its start taints the
    /// sequence. Any other accepted set keeps the oracle strict.
    pub joint: &'static [&'static str],
    /// Whether the model reads files from its resource location: then an unusable location
    /// must fail the instantiation; a model that reads none instantiates anyway.
    pub needs_resources: bool,
}

struct Live {
    c: fmi2Component,
    state: S,
    time: f64,
    /// The model may refuse legal calls from here on (see the module docs).
    tainted: bool,
}

impl Live {
    /// A legal call's status: OK before the sequence is tainted, OK or Error after.
    fn legal(&self, status: fmi2Status, what: &str) -> Result<(), String> {
        if self.tainted {
            check(status, what)
        } else {
            must_pass(status, what)
        }
    }
}

/// FMI 2.0's rule for who may set a variable in a state (co-simulation), written apart
/// from the layer's own: inputs and tunable parameters until a step fails or the slave
/// terminates, fixed parameters before initialization ends, nothing else ever.
fn reference_settable(v: &crate::model::Variable, state: S) -> bool {
    use crate::model::Variability;
    let before_end_of_init = matches!(state, S::Instantiated | S::Init);
    match (v.causality, v.variability) {
        (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => {
            before_end_of_init || state == S::StepComplete
        }
        (Causality::Parameter, Variability::Fixed) => before_end_of_init,
        _ => false,
    }
}

fn check(status: fmi2Status, what: &str) -> Result<(), String> {
    if status == fmi2Status_fmi2OK || status == fmi2Status_fmi2Error {
        Ok(())
    } else {
        Err(format!("{what} returned status {status}, expected OK or Error"))
    }
}

fn must_fail(status: fmi2Status, what: &str) -> Result<(), String> {
    if status == fmi2Status_fmi2Error {
        Ok(())
    } else {
        Err(format!("{what} must fail, returned {status}"))
    }
}

fn must_pass(status: fmi2Status, what: &str) -> Result<(), String> {
    if status == fmi2Status_fmi2OK {
        Ok(())
    } else {
        Err(format!("{what} must succeed, returned {status}"))
    }
}

impl Target {
    /// Whether an accepted set of `value` may make the model refuse a later legal call: a
    /// non-start value of a `joint` variable.
    fn may_taint(&self, v: &crate::model::Variable, value: f64) -> bool {
        self.joint.contains(&v.name) && v.start != Some(value)
    }

    fn of_type(&self, ty: VarType) -> Vec<&'static crate::model::Variable> {
        self.info.variables.iter().filter(|v| v.ty == ty).collect()
    }

    fn outputs(&self) -> Vec<u32> {
        self.info
            .variables
            .iter()
            .filter(|v| v.ty == VarType::Real && v.causality == Causality::Output)
            .map(|v| v.vr)
            .collect()
    }

    fn location(&self) -> CString {
        CString::new(format!("file://{}", self.resources.display())).expect("path without NUL")
    }

    /// Instantiates; NULL where the GUID or the location is wrong.
    pub fn instantiate(&self, bad_guid: bool, bad_location: bool) -> fmi2Component {
        let own = crate::description::guid(self.info);
        let location = if bad_location {
            CString::new("file:///no/such/place").expect("static")
        } else {
            self.location()
        };
        self.instantiate_at(if bad_guid { "{not-the-guid}" } else { own.as_str() }, &location)
    }

    /// Instantiates with this GUID and resource location.
    fn instantiate_at(&self, guid: &str, location: &CString) -> fmi2Component {
        let name = c"test";
        let guid = CString::new(guid).expect("guid");
        let callbacks = fmi2CallbackFunctions {
            logger: quiet_logger(),
            allocateMemory: Some(test_calloc),
            freeMemory: Some(test_free),
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        // SAFETY: all pointers are valid C strings or a valid callbacks struct.
        unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                location.as_ptr(),
                &callbacks,
                0,
                0,
            )
        }
    }

    /// # Safety
    /// `c` is a live instance of this target.
    unsafe fn outputs_now(&self, c: fmi2Component) -> Vec<u64> {
        let vrs = self.outputs();
        let mut values = vec![0.0; vrs.len()];
        // SAFETY: c is live; the buffers hold vrs.len() elements.
        let status = unsafe { (self.api.get_real)(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        if status != fmi2Status_fmi2OK {
            return vec![u64::MAX];
        }
        values.iter().map(|v| v.to_bits()).collect()
    }

    /// Saves the state, steps, restores (directly and through serialization), steps again:
    /// the continuations must agree bit for bit.
    ///
    /// # Safety
    /// `c` is a live, initialized instance of this target at time `t`.
    pub unsafe fn save_restore(&self, c: fmi2Component, t: f64) -> Result<(), String> {
        let api = &self.api;
        let steps = |from: f64| -> Vec<Vec<u64>> {
            (0..4)
                .map(|k| {
                    // SAFETY: c is live (the caller's contract).
                    unsafe {
                        (api.do_step)(c, from + k as f64 * 0.1, 0.1, 1);
                        self.outputs_now(c)
                    }
                })
                .collect()
        };
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: c is live; state is a valid out pointer.
        unsafe {
            must_pass((api.get_fmu_state)(c, &mut state), "fmi2GetFMUstate")?;
            let mut size = 0usize;
            must_pass(
                (api.serialized_fmu_state_size)(c, state, &mut size),
                "fmi2SerializedFMUstateSize",
            )?;
            let mut bytes = vec![0 as c_char; size];
            must_pass(
                (api.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), size),
                "fmi2SerializeFMUstate",
            )?;
            must_fail(
                (api.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), size.saturating_sub(1)),
                "fmi2SerializeFMUstate, short buffer",
            )?;
            let first = steps(t);
            must_pass((api.set_fmu_state)(c, state), "fmi2SetFMUstate")?;
            let second = steps(t);
            let mut copy: fmi2FMUstate = std::ptr::null_mut();
            must_pass(
                (api.deserialize_fmu_state)(c, bytes.as_ptr(), size, &mut copy),
                "fmi2DeSerializeFMUstate",
            )?;
            must_pass((api.set_fmu_state)(c, copy), "fmi2SetFMUstate (deserialized)")?;
            let third = steps(t);
            must_fail(
                (api.deserialize_fmu_state)(c, bytes.as_ptr(), size / 2, &mut std::ptr::null_mut()),
                "fmi2DeSerializeFMUstate, truncated",
            )?;
            must_pass((api.free_fmu_state)(c, &mut state), "fmi2FreeFMUstate")?;
            let mut dangling = copy;
            must_pass((api.free_fmu_state)(c, &mut copy), "fmi2FreeFMUstate")?;
            must_fail((api.free_fmu_state)(c, &mut dangling), "fmi2FreeFMUstate twice")?;
            must_fail((api.set_fmu_state)(c, dangling), "fmi2SetFMUstate after free")?;
            if first != second || first != third {
                return Err(format!(
                    "restored continuation differs: {first:?} / {second:?} / {third:?}"
                ));
            }
        }
        Ok(())
    }

    /// Every variable with a declared start reads back exactly that start after
    /// instantiation (in initialization mode, the first state getters are allowed in).
    pub fn check_starts(&self) -> Result<(), String> {
        self.check_starts_at(
            &crate::description::guid(self.info),
            &self.location(),
            &crate::description::StartOverrides::default(),
            false,
        )
    }

    /// A packaged FMU's start values (`description::StartOverrides`): with
    /// `resources/start-values.json` = `json` in a copy of the resources folder, the FMU is
    /// refused under its plain GUID and accepted under the GUID of the description with those
    /// starts; every variable then reads the start that description writes, and again after
    /// fmi2Reset.
    pub fn check_start_overrides(&self, json: &str) -> Result<(), String> {
        use crate::description::{guid, guid_with, StartOverrides};
        let starts = StartOverrides::parse(self.info, json)?;
        if starts.values.is_empty() {
            return Err("the overrides are empty: they would test nothing".into());
        }
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!("fmi2-slave-starts-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        for entry in std::fs::read_dir(&self.resources).map_err(|e| e.to_string())? {
            let entry = entry.map_err(|e| e.to_string())?;
            if entry.path().is_file() {
                std::fs::copy(entry.path(), dir.join(entry.file_name())).map_err(|e| e.to_string())?;
            }
        }
        std::fs::write(dir.join(StartOverrides::FILE), json).map_err(|e| e.to_string())?;
        let location = CString::new(format!("file://{}", dir.display())).expect("path without NUL");
        let plain = self.instantiate_at(&guid(self.info), &location);
        let result = if !plain.is_null() {
            // SAFETY: a live instance from instantiate_at.
            unsafe { (self.api.free_instance)(plain) };
            Err("the plain GUID was accepted beside start-values.json".to_string())
        } else {
            self.check_starts_at(&guid_with(self.info, &starts), &location, &starts, true)
        };
        let _ = std::fs::remove_dir_all(&dir);
        result
    }

    fn check_starts_at(
        &self,
        guid: &str,
        location: &CString,
        starts: &crate::description::StartOverrides,
        reset_too: bool,
    ) -> Result<(), String> {
        let c = self.instantiate_at(guid, location);
        if c.is_null() {
            return Err("instantiate gave NULL".into());
        }
        let mut result = self.read_starts(c, starts);
        if result.is_ok() && reset_too {
            // SAFETY: c is live; after fmi2Reset it is in the Instantiated state again.
            let status = unsafe { (self.api.reset)(c) };
            result = if status == fmi2Status_fmi2OK {
                self.read_starts(c, starts).map_err(|e| format!("after fmi2Reset: {e}"))
            } else {
                Err(format!("fmi2Reset returned {status}"))
            };
        }
        // SAFETY: c is live; nothing uses it after.
        unsafe { (self.api.free_instance)(c) };
        result
    }

    /// Enters initialization and reads every variable with a start: each must be the start
    /// the description (with `starts`) writes. Leaves `c` in initialization mode.
    fn read_starts(&self, c: fmi2Component, starts: &crate::description::StartOverrides) -> Result<(), String> {
        let api = &self.api;
        let mut result = Ok(());
        // SAFETY: c is live (the caller frees it); every buffer holds the one value asked for.
        unsafe {
            if (api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0) != fmi2Status_fmi2OK
                || (api.enter_initialization_mode)(c) != fmi2Status_fmi2OK
            {
                result = Err("setup or entering initialization failed".to_string());
            }
            for (i, v) in self
                .info
                .variables
                .iter()
                .enumerate()
                .filter(|(_, v)| v.start.is_some())
            {
                if result.is_err() {
                    break;
                }
                let start = starts
                    .values
                    .iter()
                    .find(|e| e.0 == i)
                    .map_or(v.start.expect("filtered"), |e| e.1);
                let (status, got) = match v.ty {
                    VarType::Real => {
                        let mut x = f64::NAN;
                        ((api.get_real)(c, &v.vr, 1, &mut x), x)
                    }
                    VarType::Integer => {
                        let mut x = 0;
                        ((api.get_integer)(c, &v.vr, 1, &mut x), x as f64)
                    }
                    VarType::Boolean => {
                        let mut x = 0;
                        ((api.get_boolean)(c, &v.vr, 1, &mut x), if x != 0 { 1.0 } else { 0.0 })
                    }
                };
                if status != fmi2Status_fmi2OK || got.to_bits() != start.to_bits() {
                    result = Err(format!(
                        "{} reads {got} (status {status}) after instantiation; its declared start is {start}",
                        v.name
                    ));
                }
            }
        }
        result
    }

    /// Runs one random sequence; Err says which call broke the contract.
    pub fn run(&self, calls: &[Call]) -> Result<(), String> {
        let api = &self.api;
        let reals = self.of_type(VarType::Real);
        let integers = self.of_type(VarType::Integer);
        let mut live: Option<Live> = None;
        let mut stale: fmi2Component = std::ptr::null_mut();
        for (i, call) in calls.iter().enumerate() {
            let what = format!("call {i} {call:?}");
            // SAFETY: every pointer handed over is either live, NULL, or a freed one the layer
            // must recognize; buffers hold the element counts passed.
            unsafe {
                match (call, live.as_mut()) {
                    (Call::Instantiate { bad_guid, bad_location }, None) => {
                        let c = self.instantiate(*bad_guid, *bad_location);
                        if *bad_guid || (*bad_location && self.needs_resources) {
                            if !c.is_null() {
                                return Err(format!("{what}: instantiate must give NULL"));
                            }
                        } else if c.is_null() {
                            return Err(format!("{what}: instantiate gave NULL"));
                        } else {
                            live = Some(Live {
                                c,
                                state: S::Instantiated,
                                time: 0.0,
                                tainted: false,
                            });
                        }
                    }
                    (Call::Instantiate { .. }, Some(_)) => {
                        // A second instance alongside, independent, freed at once.
                        let c = self.instantiate(false, false);
                        if c.is_null() {
                            return Err(format!("{what}: second instance gave NULL"));
                        }
                        (api.free_instance)(c);
                    }
                    (Call::Free, Some(l)) => {
                        (api.free_instance)(l.c);
                        stale = l.c;
                        live = None;
                    }
                    (Call::Free, None) => (api.free_instance)(stale),
                    (Call::UseAfterFree, _) => {
                        if !stale.is_null() && live.as_ref().is_none_or(|l| l.c != stale) {
                            must_fail((api.do_step)(stale, 0.0, 0.1, 1), &what)?;
                            must_fail((api.terminate)(stale), &what)?;
                        }
                        must_fail((api.do_step)(std::ptr::null_mut(), 0.0, 0.1, 1), &what)?;
                    }
                    (_, None) => {}
                    (Call::Setup { start }, Some(l)) => {
                        let s = (api.setup_experiment)(l.c, 0, 0.0, *start, 0, 0.0);
                        if l.state == S::Instantiated && start.is_finite() {
                            must_pass(s, &what)?;
                            l.time = *start;
                        } else {
                            must_fail(s, &what)?;
                        }
                    }
                    (Call::EnterInit, Some(l)) => {
                        let s = (api.enter_initialization_mode)(l.c);
                        if l.state == S::Instantiated {
                            must_pass(s, &what)?;
                            l.state = S::Init;
                        } else {
                            must_fail(s, &what)?;
                        }
                    }
                    (Call::ExitInit, Some(l)) => {
                        let s = (api.exit_initialization_mode)(l.c);
                        if l.state == S::Init {
                            l.legal(s, &what)?;
                            if s == fmi2Status_fmi2OK {
                                l.state = S::StepComplete;
                            } else {
                                l.tainted = true;
                            }
                        } else {
                            must_fail(s, &what)?;
                        }
                    }
                    (Call::DoStep { offset, h }, Some(l)) => {
                        let t = l.time + offset;
                        let s = (api.do_step)(l.c, t, *h, 1);
                        let good_args = *h > 0.0 && h.is_finite() && *offset == 0.0;
                        if l.state == S::StepComplete && good_args {
                            l.legal(s, &what)?;
                            if s == fmi2Status_fmi2OK {
                                l.time = t + h;
                            } else {
                                // A step's fmi2Error: the Error state (FMI 2.0, 4.2.4).
                                l.state = S::Error;
                            }
                        } else {
                            must_fail(s, &what)?;
                        }
                    }
                    (Call::SetReal { index, value }, Some(l)) => {
                        let var = reals[index % reals.len()];
                        let s = (api.set_real)(l.c, &var.vr, 1, value);
                        if !value.is_finite() || !reference_settable(var, l.state) {
                            must_fail(s, &what)?;
                        } else {
                            // The model may refuse a value (a negative sample step).
                            check(s, &what)?;
                            l.tainted |= s != fmi2Status_fmi2OK || self.may_taint(var, *value);
                        }
                    }
                    (Call::GetReal { index }, Some(l)) => {
                        let var = reals[index % reals.len()];
                        let mut v = 0.0;
                        let s = (api.get_real)(l.c, &var.vr, 1, &mut v);
                        if l.state == S::Instantiated {
                            must_fail(s, &what)?;
                        } else {
                            l.legal(s, &what)?;
                            l.tainted |= s != fmi2Status_fmi2OK;
                        }
                    }
                    (Call::SetInteger { index, value }, Some(l)) => {
                        if integers.is_empty() {
                            continue;
                        }
                        let var = integers[index % integers.len()];
                        let s = (api.set_integer)(l.c, &var.vr, 1, value);
                        if !reference_settable(var, l.state) {
                            must_fail(s, &what)?;
                        } else {
                            check(s, &what)?;
                            l.tainted |= s != fmi2Status_fmi2OK || self.may_taint(var, *value as f64);
                        }
                    }
                    (Call::UnknownReference, Some(l)) => {
                        let vr = 987_654u32;
                        let mut v = 0.0;
                        must_fail((api.get_real)(l.c, &vr, 1, &mut v), &what)?;
                        must_fail((api.set_real)(l.c, &vr, 1, &1.0), &what)?;
                        let mut n = 0;
                        must_fail((api.get_integer)(l.c, &vr, 1, &mut n), &what)?;
                    }
                    (Call::NullArguments, Some(l)) => {
                        must_fail((api.get_real)(l.c, std::ptr::null(), 2, std::ptr::null_mut()), &what)?;
                        must_fail((api.set_real)(l.c, std::ptr::null(), 1, std::ptr::null()), &what)?;
                        must_fail((api.get_fmu_state)(l.c, std::ptr::null_mut()), &what)?;
                        must_fail((api.set_debug_logging)(l.c, 1, 1, std::ptr::null()), &what)?;
                        // nvr = 0 with NULL arrays is a valid empty call.
                        must_pass_or_state(
                            (api.get_real)(l.c, std::ptr::null(), 0, std::ptr::null_mut()),
                            l.state != S::Instantiated,
                            &what,
                        )?;
                    }
                    (Call::Terminate, Some(l)) => {
                        let s = (api.terminate)(l.c);
                        if l.state == S::StepComplete {
                            must_pass(s, &what)?;
                            l.state = S::Terminated;
                        } else {
                            must_fail(s, &what)?;
                        }
                    }
                    (Call::Reset, Some(l)) => {
                        must_pass((api.reset)(l.c), &what)?;
                        l.state = S::Instantiated;
                        l.time = 0.0;
                        // Back to the start values: nothing the model could refuse.
                        l.tainted = false;
                    }
                    (Call::SaveRestore, Some(l)) => {
                        if l.state == S::StepComplete {
                            let probe = (api.do_step)(l.c, l.time, 0.1, 1);
                            l.legal(probe, &what)?;
                            if probe == fmi2Status_fmi2OK {
                                l.time += 0.1;
                                self.save_restore(l.c, l.time).map_err(|e| format!("{what}: {e}"))?;
                                // save_restore left the FMU 0.4 s on.
                                l.time += 0.4;
                            } else {
                                l.state = S::Error;
                            }
                        }
                    }
                    (Call::DebugLogging { index, on }, Some(l)) => {
                        let names: Vec<CString> = self
                            .info
                            .log_categories
                            .iter()
                            .map(|(n, _)| CString::new(*n).expect("name"))
                            .collect();
                        let unknown = c"noSuchCategory";
                        let p = names.get(*index).map_or(unknown.as_ptr(), |n| n.as_ptr());
                        let s = (api.set_debug_logging)(l.c, *on as fmi2Boolean, 1, &p);
                        if *index < names.len() {
                            must_pass(s, &what)?;
                        } else {
                            must_fail(s, &what)?;
                        }
                    }
                }
            }
        }
        if let Some(l) = live {
            // SAFETY: l.c is live.
            unsafe { (api.free_instance)(l.c) };
        }
        Ok(())
    }
}

fn must_pass_or_state(status: fmi2Status, allowed: bool, what: &str) -> Result<(), String> {
    if allowed {
        must_pass(status, what)
    } else {
        must_fail(status, what)
    }
}

/// What an environment variable set to 1 makes `check_generated_files` do: write
/// `modelDescription/<id>.xml` from the table instead of comparing.
pub const WRITE_DESCRIPTIONS: &str = "WRITE_MODEL_DESCRIPTIONS";

/// The checks every FMU crate runs on what is generated from its variable table:
/// `<descriptions>/<id>.xml` is the table's model description (with
/// `WRITE_MODEL_DESCRIPTIONS=1` it is written instead), value references are unique per
/// type, every input and parameter has a start value, and, when the crate names a
/// document (`readme`), it has a row ``| `name` | vr |`` for every variable. Where the
/// files live is the exporting project's choice, passed in.
pub fn check_generated_files(
    info: &ModelInfo,
    descriptions: &std::path::Path,
    readme: Option<&std::path::Path>,
) -> Result<(), String> {
    let id = info.model_identifier;
    let path = descriptions.join(format!("{id}.xml"));
    let generated = crate::description::model_description(info);
    if std::env::var(WRITE_DESCRIPTIONS).as_deref() == Ok("1") {
        std::fs::write(&path, &generated).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    } else if std::fs::read_to_string(&path).unwrap_or_default() != generated {
        return Err(format!(
            "{} differs from the variable table of {id}: regenerate it with {WRITE_DESCRIPTIONS}=1 cargo test",
            path.display()
        ));
    }
    let mut seen = std::collections::HashSet::new();
    for v in info.variables {
        if !seen.insert((v.vr, v.ty as u8)) {
            return Err(format!("{id}: value reference {} used twice", v.vr));
        }
        if matches!(v.causality, Causality::Input | Causality::Parameter) && v.start.is_none() {
            return Err(format!("{id}.{} needs a start value", v.name));
        }
    }
    if let Some(readme) = readme {
        let text = std::fs::read_to_string(readme).map_err(|e| format!("{}: {e}", readme.display()))?;
        for v in info.variables {
            if !text.contains(&format!("| `{}` | {} |", v.name, v.vr)) {
                return Err(format!(
                    "{} has no row for {} (vr {}) of {id}",
                    readme.display(),
                    v.name,
                    v.vr
                ));
            }
        }
    }
    Ok(())
}

/// The tests every FMU crate has, in its `#[cfg(test)] mod tests`: `target()` (the crate's
/// exported functions, its model's table, the resources in `$resources` relative to the
/// crate), random call sequences against the FMI state machine (`joint`: see `Target`),
/// and the generated files' checks (`check_generated_files`, with the model descriptions'
/// folder and the document that lists the variables, both relative to the crate).
/// `needs_resources = false` for a model that reads no resource files (see `Target`).
#[macro_export]
macro_rules! fmu_crate_tests {
    (
        $model:ty,
        $resources:literal,
        joint = [$($joint:literal),* $(,)?],
        descriptions = $descriptions:literal,
        readme = $readme:literal
        $(, needs_resources = $needs:literal)? $(,)?
    ) => {
        fn target() -> $crate::testing::Target {
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join($resources);
            $crate::testing::Target {
                api: super::fmi2_exports::api(),
                info: <$model as $crate::CoSimulation>::info(),
                resources: dir.canonicalize().expect("the resources folder exists"),
                joint: &[$($joint),*],
                needs_resources: true $(&& $needs)?,
            }
        }

        proptest::proptest! {
            #![proptest_config(proptest::prelude::ProptestConfig { cases: 1000, ..Default::default() })]
            #[test]
            fn random_call_sequences_keep_the_contract(calls in proptest::collection::vec($crate::testing::call(), 1..60)) {
                proptest::prop_assert_eq!(target().run(&calls), Ok(()));
            }
        }

        #[test]
        fn every_start_reads_back_after_instantiation() {
            assert_eq!(target().check_starts(), Ok(()));
        }

        #[test]
        fn generated_files_are_current() {
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
            let info = <$model as $crate::CoSimulation>::info();
            assert_eq!(
                $crate::testing::check_generated_files(info, &dir.join($descriptions), Some(&dir.join($readme))),
                Ok(())
            );
        }
    };
}
