//! The FMI 2.0 C ABI: every exported `fmi2*` function of both FMUs is one of these generic
//! functions, instantiated for a model by `export_fmi2!`. This is the one place with
//! `unsafe` on the FMU side. Each function
//! - finds its instance in a registry of live instances (so a freed or foreign pointer is
//!   answered with fmi2Error, not dereferenced),
//! - checks the call against the mask of states it is allowed in,
//! - checks pointers, value references and values,
//! - runs the model inside `catch_unwind`, so a panic becomes fmi2Error and a log message,
//! - and reports through the importer's logger with its componentEnvironment.

use crate::fmi2::*;
use crate::model::{CoSimulation, InstantiateContext, LogMessage, ModelError, ModelResult, VarType, VariableIndex};
use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::hash::BuildHasherDefault;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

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
    fn name(self) -> &'static str {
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

const INSTANTIATED: u32 = State::Instantiated as u32;
const INIT: u32 = State::InitializationMode as u32;
const STEP_COMPLETE: u32 = State::StepComplete as u32;
const STEP_FAILED: u32 = State::StepFailed as u32;
const TERMINATED: u32 = State::Terminated as u32;
const ERROR: u32 = State::Error as u32;
const ANY: u32 = INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR;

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
}

/// What a registered address is: the registry tells an instance from an FMU state, so
/// neither can be passed where the other is expected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Instance,
    State,
}

/// Registry of live instances and FMU states (addresses), so every call can tell a valid
/// pointer from a freed or foreign one before it dereferences anything.
fn registry() -> &'static Mutex<HashMap<usize, Kind, BuildHasherDefault<AddressHasher>>> {
    static LIVE: OnceLock<Mutex<HashMap<usize, Kind, BuildHasherDefault<AddressHasher>>>> = OnceLock::new();
    LIVE.get_or_init(|| Mutex::new(HashMap::default()))
}

/// Addresses are already well spread; a multiply-shift is all the hashing they need.
#[derive(Default)]
struct AddressHasher(u64);

impl std::hash::Hasher for AddressHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8 | b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_usize(&mut self, n: usize) {
        self.0 = (n as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_right(29);
    }
}

/// Instances found live recently, so the hot path (a master calls get/set/doStep on the same
/// few instances every step) needs no lock. Entries are written under the registry lock and
/// all cleared, under the same lock, whenever an address leaves the registry: a freed (and
/// perhaps reused) address is never answered from here.
static RECENT: [AtomicUsize; 8] = [const { AtomicUsize::new(0) }; 8];

fn slot(address: usize) -> usize {
    (address >> 4) % RECENT.len()
}

fn is_live(p: *const c_void, kind: Kind) -> bool {
    registry()
        .lock()
        .map(|s| s.get(&(p as usize)) == Some(&kind))
        .unwrap_or(false)
}

fn is_instance(p: *const c_void) -> bool {
    let address = p as usize;
    if RECENT[slot(address)].load(Ordering::Acquire) == address {
        return true;
    }
    registry()
        .lock()
        .map(|s| {
            let live = s.get(&address) == Some(&Kind::Instance);
            if live {
                RECENT[slot(address)].store(address, Ordering::Release);
            }
            live
        })
        .unwrap_or(false)
}

fn register(p: *const c_void, kind: Kind) {
    if let Ok(mut s) = registry().lock() {
        s.insert(p as usize, kind);
    }
}

fn unregister(p: *const c_void, kind: Kind) -> bool {
    registry()
        .lock()
        .map(|mut s| {
            if s.get(&(p as usize)) == Some(&kind) {
                s.remove(&(p as usize));
                for entry in &RECENT {
                    entry.store(0, Ordering::Release);
                }
                true
            } else {
                false
            }
        })
        .unwrap_or(false)
}

/// The importer's logger for one instance, with the instance's category switches.
struct Reporter {
    name: CString,
    environment: fmi2ComponentEnvironment,
    logger: fmi2CallbackLogger,
    logging_on: bool,
    categories_on: Vec<bool>,
}

impl Reporter {
    fn log(&self, categories: &[(&str, &str)], status: fmi2Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let always =
            status == fmi2Status_fmi2Error || status == fmi2Status_fmi2Warning || status == fmi2Status_fmi2Fatal;
        let enabled = self.logging_on
            && categories
                .iter()
                .position(|(c, _)| *c == category)
                .is_none_or(|i| self.categories_on[i]);
        if !always && !enabled {
            return;
        }
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the logger is the importer's callback for this instance; "%s" keeps a
        // '%' in the message from being read as a format directive.
        unsafe {
            logger(
                self.environment,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

pub struct Instance<M: CoSimulation> {
    model: M,
    reporter: Reporter,
    state: State,
    time: f64,
    start_time: f64,
    busy: AtomicBool,
    variables: VariableIndex,
}

struct SavedState<M: CoSimulation> {
    model: M::State,
    state: State,
    time: f64,
    start_time: f64,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct SerializedState<S> {
    model_identifier: String,
    guid: String,
    state: String,
    time: f64,
    start_time: f64,
    model: S,
}

/// How close (relative to max(1, |t|)) a communication point must be to the FMU's time.
const TIME_TOLERANCE: f64 = 1e-9;

impl<M: CoSimulation> Instance<M> {
    fn log(&self, status: fmi2Status, category: &str, message: &str) {
        self.reporter.log(M::info().log_categories, status, category, message);
    }

    fn error(&self, function: &str, message: &str) -> fmi2Status {
        self.log(
            fmi2Status_fmi2Error,
            "logStatusError",
            &format!("{function}: {message}"),
        );
        fmi2Status_fmi2Error
    }

    /// Reports a model function's result: (whether the call did its work, the status to
    /// return). A warning is logged and the call counts as done; a discard or an error is
    /// logged with its status.
    fn outcome(&self, function: &str, result: ModelResult<()>) -> (bool, fmi2Status) {
        match result {
            Ok(()) => (true, fmi2Status_fmi2OK),
            Err(ModelError::Warning(m)) => {
                self.log(fmi2Status_fmi2Warning, "logStatusWarning", &format!("{function}: {m}"));
                (true, fmi2Status_fmi2Warning)
            }
            Err(ModelError::Discard(m)) => {
                self.log(fmi2Status_fmi2Discard, "logStatusError", &format!("{function}: {m}"));
                (false, fmi2Status_fmi2Discard)
            }
            Err(ModelError::Error(m)) => (false, self.error(function, &m)),
        }
    }

    /// A failed getter: a warning cannot come with a value, so it counts as an error.
    fn failed(&self, function: &str, e: ModelError) -> fmi2Status {
        match e {
            ModelError::Discard(m) => self.outcome(function, Err(ModelError::Discard(m))).1,
            other => self.error(function, other.message()),
        }
    }

    fn flush_messages(&mut self) {
        for LogMessage {
            category,
            warning,
            text,
        } in self.model.take_messages()
        {
            let status = if warning {
                fmi2Status_fmi2Warning
            } else {
                fmi2Status_fmi2OK
            };
            self.log(status, category, &text);
        }
    }

    fn check_state(&self, function: &str, mask: u32) -> Result<(), fmi2Status> {
        if self.state as u32 & mask == 0 {
            Err(self.error(function, &format!("not allowed in state {}", self.state.name())))
        } else {
            Ok(())
        }
    }
}

/// Runs `body` on a live instance: registry check, re-entrancy guard, state mask, panic
/// catching. A panic puts the instance in the Error state.
///
/// # Safety
/// `c` is whatever the importer passed; it is only dereferenced once the registry says it
/// is a live instance of this layer.
unsafe fn with_instance<M: CoSimulation>(
    c: fmi2Component,
    function: &str,
    mask: u32,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    if c.is_null() || !is_instance(c) {
        return fmi2Status_fmi2Error;
    }
    // SAFETY: registered pointers come from Box::into_raw in instantiate and stay valid
    // until free_instance unregisters them.
    let instance = unsafe { &mut *(c as *mut Instance<M>) };
    if instance.busy.swap(true, Ordering::Acquire) {
        // Another thread is inside this instance: FMI forbids it; answer without touching it.
        return fmi2Status_fmi2Error;
    }
    let status = match instance.check_state(function, mask) {
        Err(s) => s,
        Ok(()) => match catch_unwind(AssertUnwindSafe(|| body(&mut *instance))) {
            Ok(s) => s,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                instance.state = State::Error;
                instance.error(
                    function,
                    &format!("internal error (panic): {what}; the instance is now in the Error state"),
                )
            }
        },
    };
    instance.flush_messages();
    instance.busy.store(false, Ordering::Release);
    status
}

fn to_string(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null strings from the importer are NUL-terminated (FMI 2.0 2.1.2).
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// Builds a slice from an importer's (pointer, length); `None` for NULL with n > 0.
///
/// # Safety
/// When non-null, `p` points to `n` valid elements (the FMI contract).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// When non-null, `p` points to `n` writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0 contract for fmi2Instantiate; every pointer may be NULL or invalid-as-declared
/// only in the ways the function checks for.
pub unsafe fn instantiate<M: CoSimulation>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: functions is checked for NULL; the struct is the importer's.
        let callbacks = if functions.is_null() {
            None
        } else {
            Some(unsafe { &*functions })
        };
        let name = to_string(instance_name).unwrap_or_default();
        let info = M::info();
        let reporter = Reporter {
            name: CString::new(name.clone()).unwrap_or_default(),
            environment: callbacks.map_or(std::ptr::null_mut(), |f| f.componentEnvironment),
            logger: callbacks.and_then(|f| f.logger),
            logging_on: logging_on != 0,
            categories_on: vec![true; info.log_categories.len()],
        };
        let fail = |why: String| -> fmi2Component {
            reporter.log(
                info.log_categories,
                fmi2Status_fmi2Error,
                "logStatusError",
                &format!("fmi2Instantiate: {why}"),
            );
            std::ptr::null_mut()
        };
        // FMI 2.0 (2.1.5) requires the callbacks struct with a logger and the memory
        // functions, even where the FMU does not allocate through them; the Reference FMUs
        // refuse a missing struct too. Without a logger the message reaches no one, but the
        // NULL return says it.
        match callbacks {
            None => return fail("functions (fmi2CallbackFunctions) is NULL; FMI 2.0 requires it".into()),
            Some(f) if f.logger.is_none() => {
                return fail("functions->logger is NULL; FMI 2.0 requires a logger".into())
            }
            Some(f) if f.allocateMemory.is_none() || f.freeMemory.is_none() => {
                return fail("functions->allocateMemory or functions->freeMemory is NULL; FMI 2.0 requires both".into())
            }
            Some(_) => {}
        }
        if instance_name.is_null() || name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return fail(format!(
                "{} supports only Co-Simulation (fmuType = fmi2CoSimulation)",
                info.model_identifier
            ));
        }
        match to_string(guid) {
            Some(g) if g == info.guid => {}
            Some(g) => {
                return fail(format!(
                    "GUID '{g}' does not match this FMU's '{}': the modelDescription.xml and the binary come from different builds",
                    info.guid
                ))
            }
            None => return fail("fmuGUID is NULL".into()),
        }
        let resources = match to_string(resource_location) {
            Some(uri) => match crate::uri::resource_path(&uri) {
                Ok(p) => Some(p),
                Err(e) => return fail(e),
            },
            None => None,
        };
        let model = match M::instantiate(&InstantiateContext {
            instance_name: name,
            resources,
        }) {
            Ok(m) => m,
            Err(e) => return fail(e.message().to_string()),
        };
        let mut instance = Instance::<M> {
            model,
            reporter,
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            busy: AtomicBool::new(false),
            variables: VariableIndex::new(M::info()),
        };
        instance.flush_messages();
        let p = Box::into_raw(Box::new(instance)) as fmi2Component;
        register(p, Kind::Instance);
        p
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is what fmi2Instantiate returned, or anything else (then nothing happens).
pub unsafe fn free_instance<M: CoSimulation>(c: fmi2Component) {
    if c.is_null() || !unregister(c, Kind::Instance) {
        return;
    }
    // SAFETY: c was registered, so it is a Box<Instance<M>> from instantiate, and it was
    // just unregistered, so no later call can reach it.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) })
    }));
}

/// # Safety
/// FMI 2.0 contract for fmi2SetDebugLogging.
pub unsafe fn set_debug_logging<M: CoSimulation>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
            let Some(names) = slice(categories, n) else {
                return inst.error("fmi2SetDebugLogging", "categories is NULL with nCategories > 0");
            };
            let on = logging_on != 0;
            let known = M::info().log_categories;
            if names.is_empty() {
                inst.reporter.logging_on = on;
                inst.reporter.categories_on.iter_mut().for_each(|c| *c = on);
                return fmi2Status_fmi2OK;
            }
            for &p in names {
                let Some(name) = to_string(p) else {
                    return inst.error("fmi2SetDebugLogging", "a category is NULL");
                };
                match known.iter().position(|(c, _)| *c == name) {
                    Some(i) => inst.reporter.categories_on[i] = on,
                    None => {
                        let list: Vec<&str> = known.iter().map(|(c, _)| *c).collect();
                        return inst.error(
                            "fmi2SetDebugLogging",
                            &format!("unknown log category '{name}' (known: {})", list.join(", ")),
                        );
                    }
                }
            }
            if on {
                inst.reporter.logging_on = true;
            }
            fmi2Status_fmi2OK
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn setup_experiment<M: CoSimulation>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            if !start.is_finite() {
                return inst.error("fmi2SetupExperiment", &format!("startTime must be finite, got {start}"));
            }
            if stop_defined != 0 && (stop.is_nan() || stop < start) {
                return inst.error(
                    "fmi2SetupExperiment",
                    &format!("stopTime {stop} is before startTime {start}"),
                );
            }
            inst.start_time = start;
            inst.time = start;
            fmi2Status_fmi2OK
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_initialization_mode<M: CoSimulation>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
            |inst| {
                inst.state = State::InitializationMode;
                fmi2Status_fmi2OK
            },
        )
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn exit_initialization_mode<M: CoSimulation>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2ExitInitializationMode",
            mask::EXIT_INITIALIZATION_MODE,
            |inst| {
                let result = inst.model.exit_initialization(inst.start_time);
                let (done, status) = inst.outcome("fmi2ExitInitializationMode", result);
                if done {
                    inst.state = State::StepComplete;
                }
                status
            },
        )
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn terminate<M: CoSimulation>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2Terminate", mask::TERMINATE, |inst| {
            inst.state = State::Terminated;
            fmi2Status_fmi2OK
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn reset<M: CoSimulation>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2Reset", mask::RESET, |inst| {
            let result = inst.model.reset();
            let (done, status) = inst.outcome("fmi2Reset", result);
            if done {
                inst.state = State::Instantiated;
                inst.time = 0.0;
                inst.start_time = 0.0;
            }
            status
        })
    }
}

/// Getter and setter for one of the three scalar types.
trait Scalar: Copy {
    const TYPE: VarType;
    const NAME: &'static str;
    fn get<M: CoSimulation>(m: &mut M, vr: u32) -> ModelResult<Self>;
    fn set<M: CoSimulation>(m: &mut M, vr: u32, v: Self) -> ModelResult<()>;
    fn check(self) -> Result<(), String>;
}

impl Scalar for fmi2Real {
    const TYPE: VarType = VarType::Real;
    const NAME: &'static str = "Real";
    fn get<M: CoSimulation>(m: &mut M, vr: u32) -> ModelResult<Self> {
        m.get_real(vr)
    }
    fn set<M: CoSimulation>(m: &mut M, vr: u32, v: Self) -> ModelResult<()> {
        m.set_real(vr, v)
    }
    fn check(self) -> Result<(), String> {
        if self.is_finite() {
            Ok(())
        } else {
            Err(format!("value {self} is not finite"))
        }
    }
}

/// fmi2Integer and fmi2Boolean are both C ints; a wrapper tells them apart.
#[derive(Clone, Copy)]
#[repr(transparent)]
struct Boolean(fmi2Boolean);

impl Scalar for fmi2Integer {
    const TYPE: VarType = VarType::Integer;
    const NAME: &'static str = "Integer";
    fn get<M: CoSimulation>(m: &mut M, vr: u32) -> ModelResult<Self> {
        m.get_integer(vr)
    }
    fn set<M: CoSimulation>(m: &mut M, vr: u32, v: Self) -> ModelResult<()> {
        m.set_integer(vr, v)
    }
    fn check(self) -> Result<(), String> {
        Ok(())
    }
}

impl Scalar for Boolean {
    const TYPE: VarType = VarType::Boolean;
    const NAME: &'static str = "Boolean";
    fn get<M: CoSimulation>(m: &mut M, vr: u32) -> ModelResult<Self> {
        m.get_boolean(vr).map(|b| Boolean(b as fmi2Boolean))
    }
    fn set<M: CoSimulation>(m: &mut M, vr: u32, v: Self) -> ModelResult<()> {
        m.set_boolean(vr, v.0 != 0)
    }
    fn check(self) -> Result<(), String> {
        Ok(())
    }
}

unsafe fn get_values<M: CoSimulation, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T,
    function: &str,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, mask::GET, |inst| {
            let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(value, n)) else {
                return inst.error(function, "vr or value is NULL with nvr > 0");
            };
            for (r, o) in vrs.iter().zip(out.iter_mut()) {
                if inst.variables.get(*r, T::TYPE).is_none() {
                    return inst.error(function, &format!("no {} variable with value reference {r}", T::NAME));
                }
                match T::get(&mut inst.model, *r) {
                    Ok(v) => *o = v,
                    Err(e) => return inst.failed(function, e),
                }
            }
            fmi2Status_fmi2OK
        })
    }
}

unsafe fn set_values<M: CoSimulation, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T,
    function: &str,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, mask::SET, |inst| {
            let (Some(vrs), Some(values)) = (slice(vr, n), slice(value, n)) else {
                return inst.error(function, "vr or value is NULL with nvr > 0");
            };
            let initialized = inst.state == State::StepComplete;
            // Check all before setting any, so a rejected call changes nothing.
            for (r, v) in vrs.iter().zip(values) {
                let Some(var) = inst.variables.get(*r, T::TYPE) else {
                    return inst.error(function, &format!("no {} variable with value reference {r}", T::NAME));
                };
                if !var.settable(initialized) {
                    return inst.error(
                        function,
                        &format!(
                            "{} ({:?} {:?}) cannot be set in state {}",
                            var.name,
                            var.causality,
                            var.variability,
                            inst.state.name()
                        ),
                    );
                }
                if let Err(e) = v.check() {
                    return inst.error(function, &format!("{}: {e}", var.name));
                }
            }
            let mut status = fmi2Status_fmi2OK;
            for (r, v) in vrs.iter().zip(values) {
                let result = T::set(&mut inst.model, *r, *v);
                match inst.outcome(function, result) {
                    (true, s) => status = status.max(s),
                    (false, s) => return s,
                }
            }
            status
        })
    }
}

/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_real<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe { get_values::<M, fmi2Real>(c, vr, nvr, value, "fmi2GetReal") }
}
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_integer<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { get_values::<M, fmi2Integer>(c, vr, nvr, value, "fmi2GetInteger") }
}
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_boolean<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe { get_values::<M, Boolean>(c, vr, nvr, value as *mut Boolean, "fmi2GetBoolean") }
}
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_real<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe { set_values::<M, fmi2Real>(c, vr, nvr, value, "fmi2SetReal") }
}
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_integer<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe { set_values::<M, fmi2Integer>(c, vr, nvr, value, "fmi2SetInteger") }
}
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_boolean<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe { set_values::<M, Boolean>(c, vr, nvr, value as *const Boolean, "fmi2SetBoolean") }
}

/// # Safety
/// FMI 2.0 contract. The models have no String variables: any value reference is unknown.
pub unsafe fn get_string<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetString", mask::GET, |inst| {
            if nvr == 0 {
                return fmi2Status_fmi2OK;
            }
            let first = slice(vr, nvr).and_then(|v| v.first().copied());
            inst.error(
                "fmi2GetString",
                &format!(
                    "no String variable with value reference {}",
                    first.map_or("NULL".into(), |v| v.to_string())
                ),
            )
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_string<M: CoSimulation>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetString", mask::SET, |inst| {
            if nvr == 0 {
                return fmi2Status_fmi2OK;
            }
            let first = slice(vr, nvr).and_then(|v| v.first().copied());
            inst.error(
                "fmi2SetString",
                &format!(
                    "no String variable with value reference {}",
                    first.map_or("NULL".into(), |v| v.to_string())
                ),
            )
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn do_step<M: CoSimulation>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2DoStep", mask::DO_STEP, |inst| {
            if !(h > 0.0 && h.is_finite()) {
                return inst.error(
                    "fmi2DoStep",
                    &format!("communicationStepSize must be > 0 and finite, got {h}"),
                );
            }
            if !t.is_finite() || (t - inst.time).abs() > TIME_TOLERANCE * inst.time.abs().max(1.0) {
                return inst.error(
                    "fmi2DoStep",
                    &format!(
                        "currentCommunicationPoint {t} does not match the FMU's time {}",
                        inst.time
                    ),
                );
            }
            let result = inst.model.do_step(t, h);
            let (done, status) = inst.outcome("fmi2DoStep", result);
            if done {
                // The importer's t_k + h is the new time: no drift from summing steps here.
                inst.time = t + h;
            } else {
                inst.state = State::StepFailed;
            }
            status
        })
    }
}

/// # Safety
/// FMI 2.0 contract. Steps never run asynchronously, so there is nothing to cancel.
pub unsafe fn cancel_step<M: CoSimulation>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2CancelStep", 0, |_| fmi2Status_fmi2Error) }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_status<M: CoSimulation>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetStatus", mask::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error("fmi2GetStatus", "value is NULL");
            }
            if kind == fmi2StatusKind_fmi2DoStepStatus {
                *value = if inst.state == State::StepFailed {
                    fmi2Status_fmi2Error
                } else {
                    fmi2Status_fmi2OK
                };
                fmi2Status_fmi2OK
            } else {
                inst.error(
                    "fmi2GetStatus",
                    "only fmi2DoStepStatus is available (steps are synchronous)",
                )
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_real_status<M: CoSimulation>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetRealStatus", mask::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error("fmi2GetRealStatus", "value is NULL");
            }
            if kind == fmi2StatusKind_fmi2LastSuccessfulTime {
                *value = inst.time;
                fmi2Status_fmi2OK
            } else {
                inst.error("fmi2GetRealStatus", "only fmi2LastSuccessfulTime is available")
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_integer_status<M: CoSimulation>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetIntegerStatus", mask::GET_STATUS, |inst| {
            inst.error("fmi2GetIntegerStatus", "no Integer status is defined")
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_boolean_status<M: CoSimulation>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetBooleanStatus", mask::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error("fmi2GetBooleanStatus", "value is NULL");
            }
            if kind == fmi2StatusKind_fmi2Terminated {
                *value = 0;
                fmi2Status_fmi2OK
            } else {
                inst.error("fmi2GetBooleanStatus", "only fmi2Terminated is available")
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_string_status<M: CoSimulation>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    _value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetStringStatus", mask::GET_STATUS, |inst| {
            inst.error("fmi2GetStringStatus", "no String status is defined")
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_real_input_derivatives<M: CoSimulation>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetRealInputDerivatives", ANY, |inst| {
            inst.error("fmi2SetRealInputDerivatives", "canInterpolateInputs is false")
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_real_output_derivatives<M: CoSimulation>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetRealOutputDerivatives", ANY, |inst| {
            inst.error("fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0")
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_directional_derivative<M: CoSimulation>(
    c: fmi2Component,
    _u: *const fmi2ValueReference,
    _nu: usize,
    _z: *const fmi2ValueReference,
    _nz: usize,
    _dv: *const fmi2Real,
    _dz: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetDirectionalDerivative", ANY, |inst| {
            inst.error("fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false")
        })
    }
}

fn saved<M: CoSimulation>(inst: &Instance<M>) -> SavedState<M> {
    SavedState {
        model: inst.model.state(),
        state: inst.state,
        time: inst.time,
        start_time: inst.start_time,
    }
}

/// # Safety
/// FMI 2.0 contract: `state` points to an fmi2FMUstate that is NULL or one from this FMU.
pub unsafe fn get_fmu_state<M: CoSimulation>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetFMUstate", mask::GET_FMU_STATE, |inst| {
            if state.is_null() {
                return inst.error("fmi2GetFMUstate", "FMUstate is NULL");
            }
            let existing = *state;
            if !existing.is_null() {
                if !is_live(existing, Kind::State) {
                    return inst.error("fmi2GetFMUstate", "*FMUstate is neither NULL nor a state of this FMU");
                }
                *(existing as *mut SavedState<M>) = saved(inst);
            } else {
                let p = Box::into_raw(Box::new(saved(inst))) as fmi2FMUstate;
                register(p, Kind::State);
                *state = p;
            }
            fmi2Status_fmi2OK
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: CoSimulation>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetFMUstate", mask::SET_FMU_STATE, |inst| {
            if state.is_null() || !is_live(state, Kind::State) || state == c {
                return inst.error(
                    "fmi2SetFMUstate",
                    "FMUstate is not a state of this FMU (NULL, freed or foreign)",
                );
            }
            let s = &*(state as *const SavedState<M>);
            let result = inst.model.set_state(&s.model);
            let (done, status) = inst.outcome("fmi2SetFMUstate", result);
            if done {
                inst.state = s.state;
                inst.time = s.time;
                inst.start_time = s.start_time;
            }
            status
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: CoSimulation>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2FreeFMUstate", ANY, |inst| {
            if state.is_null() {
                return inst.error("fmi2FreeFMUstate", "FMUstate is NULL");
            }
            let p = *state;
            if p.is_null() {
                return fmi2Status_fmi2OK;
            }
            if p == c || !unregister(p, Kind::State) {
                return inst.error(
                    "fmi2FreeFMUstate",
                    "*FMUstate is not a live state of this FMU (freed twice?)",
                );
            }
            drop(Box::from_raw(p as *mut SavedState<M>));
            *state = std::ptr::null_mut();
            fmi2Status_fmi2OK
        })
    }
}

fn serialize<M: CoSimulation>(s: &SavedState<M>) -> Result<Vec<u8>, String> {
    let info = M::info();
    let doc = SerializedState {
        model_identifier: info.model_identifier.to_string(),
        guid: info.guid.to_string(),
        state: s.state.name().to_string(),
        time: s.time,
        start_time: s.start_time,
        model: s.model.clone(),
    };
    serde_json::to_vec(&doc).map_err(|e| format!("cannot serialize the state: {e}"))
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimulation>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SerializedFMUstateSize", mask::GET_FMU_STATE, |inst| {
            if size.is_null() || state.is_null() || state == c || !is_live(state, Kind::State) {
                return inst.error(
                    "fmi2SerializedFMUstateSize",
                    "size is NULL or FMUstate is not a live state of this FMU",
                );
            }
            match serialize::<M>(&*(state as *const SavedState<M>)) {
                Ok(bytes) => {
                    *size = bytes.len();
                    fmi2Status_fmi2OK
                }
                Err(e) => inst.error("fmi2SerializedFMUstateSize", &e),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract: `bytes` has `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: CoSimulation>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SerializeFMUstate", mask::GET_FMU_STATE, |inst| {
            if state.is_null() || state == c || !is_live(state, Kind::State) {
                return inst.error("fmi2SerializeFMUstate", "FMUstate is not a live state of this FMU");
            }
            let data = match serialize::<M>(&*(state as *const SavedState<M>)) {
                Ok(d) => d,
                Err(e) => return inst.error("fmi2SerializeFMUstate", &e),
            };
            let Some(out) = slice_mut(bytes as *mut u8, size) else {
                return inst.error("fmi2SerializeFMUstate", "serializedState is NULL");
            };
            if out.len() != data.len() {
                return inst.error(
                    "fmi2SerializeFMUstate",
                    &format!(
                        "size is {}, the state needs {} (ask fmi2SerializedFMUstateSize)",
                        out.len(),
                        data.len()
                    ),
                );
            }
            out.copy_from_slice(&data);
            fmi2Status_fmi2OK
        })
    }
}

/// # Safety
/// FMI 2.0 contract: `bytes` has `size` readable bytes.
pub unsafe fn deserialize_fmu_state<M: CoSimulation>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2DeSerializeFMUstate", mask::SET_FMU_STATE, |inst| {
            let (Some(data), false) = (slice(bytes as *const u8, size), state.is_null()) else {
                return inst.error("fmi2DeSerializeFMUstate", "serializedState or FMUstate is NULL");
            };
            let doc: SerializedState<M::State> = match serde_json::from_slice(data) {
                Ok(d) => d,
                Err(e) => {
                    return inst.error(
                        "fmi2DeSerializeFMUstate",
                        &format!("not a serialized state of this FMU: {e}"),
                    )
                }
            };
            let info = M::info();
            if doc.model_identifier != info.model_identifier || doc.guid != info.guid {
                return inst.error(
                    "fmi2DeSerializeFMUstate",
                    &format!(
                        "the state belongs to {} ({}), not to this FMU",
                        doc.model_identifier, doc.guid
                    ),
                );
            }
            let fmi_state = match doc.state.as_str() {
                "Instantiated" => State::Instantiated,
                "InitializationMode" => State::InitializationMode,
                "StepComplete" => State::StepComplete,
                "StepFailed" => State::StepFailed,
                "Terminated" => State::Terminated,
                "Error" => State::Error,
                other => return inst.error("fmi2DeSerializeFMUstate", &format!("unknown state '{other}'")),
            };
            let s = SavedState::<M> {
                model: doc.model,
                state: fmi_state,
                time: doc.time,
                start_time: doc.start_time,
            };
            let existing = *state;
            if !existing.is_null() && existing != c && is_live(existing, Kind::State) {
                *(existing as *mut SavedState<M>) = s;
            } else {
                let p = Box::into_raw(Box::new(s)) as fmi2FMUstate;
                register(p, Kind::State);
                *state = p;
            }
            fmi2Status_fmi2OK
        })
    }
}

/// The exported functions as Rust function pointers, for the layer's own tests
/// (`testing`), which drive an FMU through exactly the C ABI an importer uses.
#[derive(Clone, Copy)]
pub struct Api {
    pub instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub set_debug_logging: unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub setup_experiment:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status,
    pub enter_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub exit_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    pub set_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    pub get_integer:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status,
    pub set_integer:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status,
    pub set_boolean:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub get_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize_fmu_state:
        unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
}

/// Exports every FMI 2.0 common and co-simulation function for a model type.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod fmi2_exports {
            use super::*;
            use ::std::ffi::c_char;
            use $crate::ffi;
            use $crate::fmi2::*;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                ffi::get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                ffi::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                res: fmi2String,
                f: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging: fmi2Boolean,
            ) -> fmi2Component {
                unsafe { ffi::instantiate::<M>(name, ty, guid, res, f, visible, logging) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { ffi::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                td: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                sd: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::setup_experiment::<M>(c, td, tol, start, sd, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
                unsafe { ffi::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                b: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { ffi::serialize_fmu_state::<M>(c, s, b, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                b: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { ffi::deserialize_fmu_state::<M>(c, b, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                u: *const fmi2ValueReference,
                nu: usize,
                z: *const fmi2ValueReference,
                nz: usize,
                dv: *const fmi2Real,
                dz: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_directional_derivative::<M>(c, u, nu, z, nz, dv, dz) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                o: *const fmi2Integer,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::set_real_input_derivatives::<M>(c, vr, n, o, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                o: *const fmi2Integer,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_real_output_derivatives::<M>(c, vr, n, o, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                np: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::do_step::<M>(c, t, h, np) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe { ffi::cancel_step::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { ffi::get_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { ffi::get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { ffi::get_integer_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { ffi::get_boolean_status::<M>(c, k, v) }
            }
            /// The exports as function pointers, for `fmi2_slave::testing`.
            pub fn api() -> ffi::Api {
                ffi::Api {
                    instantiate: fmi2Instantiate,
                    free_instance: fmi2FreeInstance,
                    set_debug_logging: fmi2SetDebugLogging,
                    setup_experiment: fmi2SetupExperiment,
                    enter_initialization_mode: fmi2EnterInitializationMode,
                    exit_initialization_mode: fmi2ExitInitializationMode,
                    terminate: fmi2Terminate,
                    reset: fmi2Reset,
                    get_real: fmi2GetReal,
                    set_real: fmi2SetReal,
                    get_integer: fmi2GetInteger,
                    set_integer: fmi2SetInteger,
                    set_boolean: fmi2SetBoolean,
                    do_step: fmi2DoStep,
                    get_fmu_state: fmi2GetFMUstate,
                    set_fmu_state: fmi2SetFMUstate,
                    free_fmu_state: fmi2FreeFMUstate,
                    serialized_fmu_state_size: fmi2SerializedFMUstateSize,
                    serialize_fmu_state: fmi2SerializeFMUstate,
                    deserialize_fmu_state: fmi2DeSerializeFMUstate,
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                k: fmi2StatusKind,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { ffi::get_string_status::<M>(c, k, v) }
            }
        }
    };
}
