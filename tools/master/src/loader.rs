//! Loading FMI 2.0 co-simulation FMUs and calling them: the only `unsafe` code of the master.
//!
//! `fmi` (rust-fmi) unzips the archive, parses the model description and opens the shared
//! library; this module checks what the master needs before anything is called (FMI version,
//! co-simulation interface, a linux64 binary, every function it calls), copies the function
//! pointers into a plain table (no per-call `Result` matching in the stepping loop) and owns
//! the callback struct and the logger.

#![allow(unsafe_code)]

use crate::description::ModelDescription;
use crate::MasterError;
use fmi::fmi2::binding as ffi;
use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// An fmi2Status as the master reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
}

impl Status {
    fn from_raw(code: ffi::fmi2Status) -> Status {
        match code {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => Status::Fatal,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "OK",
            Status::Warning => "Warning",
            Status::Discard => "Discard",
            Status::Error => "Error",
            Status::Fatal => "Fatal",
            Status::Pending => "Pending",
        }
    }

    /// Whether the master may go on after a call returned this status.
    pub fn is_ok(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

/// One message an FMU sent through the logger callback.
#[derive(Clone, Debug)]
pub struct LogRecord {
    pub instance: String,
    pub status: Status,
    pub category: String,
    pub message: String,
}

/// Where an instance's log messages go.
pub type LogSink = Arc<dyn Fn(&LogRecord) + Send + Sync>;

/// Prints each message to stderr as `[instance] STATUS category: message`.
pub fn stderr_sink() -> LogSink {
    Arc::new(|r: &LogRecord| eprintln!("[{}] {} {}: {}", r.instance, r.status.name(), r.category, r.message))
}

struct LogTarget {
    instance: String,
    sink: LogSink,
}

extern "C" {
    fn fmi_master_logger(
        env: ffi::fmi2ComponentEnvironment,
        instance: ffi::fmi2String,
        status: ffi::fmi2Status,
        category: ffi::fmi2String,
        format: ffi::fmi2String,
        ...
    );
}

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// Called by the C shim with the formatted message; must not unwind into C.
#[no_mangle]
extern "C" fn fopid_master_log(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: env is the LogTarget this module boxed for the instance; it outlives the instance.
        let target = unsafe { &*(env as *const LogTarget) };
        let record = LogRecord {
            instance: {
                // SAFETY: the shim passes the FMU's own C strings (or NULL, which `text` maps
                // to ""), valid for the duration of this call.
                let name = unsafe { text(instance) };
                if name.is_empty() {
                    target.instance.clone()
                } else {
                    name
                }
            },
            status: Status::from_raw(status as ffi::fmi2Status),
            // SAFETY: as for the instance name: C strings or NULL, valid during the call.
            category: unsafe { text(category) },
            // SAFETY: the message the shim formatted into its own buffer, NUL-terminated.
            message: unsafe { text(message) },
        };
        (target.sink)(&record);
    });
}

type GetReal = unsafe extern "C" fn(ffi::fmi2Component, *const u32, usize, *mut f64) -> ffi::fmi2Status;
type SetReal = unsafe extern "C" fn(ffi::fmi2Component, *const u32, usize, *const f64) -> ffi::fmi2Status;
type GetInt = unsafe extern "C" fn(ffi::fmi2Component, *const u32, usize, *mut c_int) -> ffi::fmi2Status;
type SetInt = unsafe extern "C" fn(ffi::fmi2Component, *const u32, usize, *const c_int) -> ffi::fmi2Status;

/// The functions the master calls, checked present when the FMU is loaded.
#[derive(Clone, Copy)]
struct Functions {
    instantiate: unsafe extern "C" fn(
        ffi::fmi2String,
        ffi::fmi2Type,
        ffi::fmi2String,
        ffi::fmi2String,
        *const ffi::fmi2CallbackFunctions,
        ffi::fmi2Boolean,
        ffi::fmi2Boolean,
    ) -> ffi::fmi2Component,
    free_instance: unsafe extern "C" fn(ffi::fmi2Component),
    setup_experiment:
        unsafe extern "C" fn(ffi::fmi2Component, ffi::fmi2Boolean, f64, f64, ffi::fmi2Boolean, f64) -> ffi::fmi2Status,
    enter_initialization_mode: unsafe extern "C" fn(ffi::fmi2Component) -> ffi::fmi2Status,
    exit_initialization_mode: unsafe extern "C" fn(ffi::fmi2Component) -> ffi::fmi2Status,
    terminate: unsafe extern "C" fn(ffi::fmi2Component) -> ffi::fmi2Status,
    get_real: GetReal,
    set_real: SetReal,
    get_integer: GetInt,
    set_integer: SetInt,
    get_boolean: GetInt,
    set_boolean: SetInt,
    do_step: unsafe extern "C" fn(ffi::fmi2Component, f64, f64, ffi::fmi2Boolean) -> ffi::fmi2Status,
    get_real_status: unsafe extern "C" fn(ffi::fmi2Component, ffi::fmi2StatusKind, *mut f64) -> ffi::fmi2Status,
    get_boolean_status:
        unsafe extern "C" fn(ffi::fmi2Component, ffi::fmi2StatusKind, *mut ffi::fmi2Boolean) -> ffi::fmi2Status,
}

/// A loaded FMU: its unpacked archive, parsed description and shared library. Instances
/// share it (`Arc`), so several instances of one FMU, and runs on several threads, load it once.
pub struct Fmu {
    pub info: ModelDescription,
    pub path: PathBuf,
    /// `canBeInstantiatedOnlyOncePerProcess`: one instance at a time, so no parallel runs.
    pub once_per_process: bool,
    resource_uri: CString,
    guid: CString,
    functions: Functions,
    // Keeps the library mapped (and the unpacked directory alive) while instances exist.
    _binding: ffi::Fmi2Binding,
    _import: Fmi2Import,
}

// SAFETY: the function table holds plain code pointers; FMI 2.0 allows instances of one FMU on
// different threads as long as each instance is used by one thread at a time, which `Instance`
// (not Sync) guarantees.
unsafe impl Send for Fmu {}
// SAFETY: shared references only read the function table and call functions that take an
// instance pointer; each instance is driven by the one thread that owns its `Instance`.
unsafe impl Sync for Fmu {}

fn fail(path: &Path, what: impl Into<String>) -> MasterError {
    MasterError::Fmu {
        path: path.to_path_buf(),
        reason: what.into(),
    }
}

impl Fmu {
    /// Loads an FMU, refusing with a message that says what is wrong and what to do about it.
    pub fn load(path: &Path) -> Result<Arc<Fmu>, MasterError> {
        if !path.exists() {
            return Err(fail(
                path,
                "no such file; check the path (relative paths are relative to the system file)",
            ));
        }
        let mut magic = [0u8; 2];
        std::fs::File::open(path)
            .and_then(|mut f| std::io::Read::read(&mut f, &mut magic))
            .map_err(|e| fail(path, format!("cannot read it: {e}")))?;
        if &magic != b"PK" {
            return Err(fail(
                path,
                "is not a zip archive; an FMU is a zip file with modelDescription.xml at its root",
            ));
        }
        let min = fmi::import::peek_descr_path(path).map_err(|e| {
            fail(
                path,
                format!("has no readable modelDescription.xml at its root ({e}); is it really an FMU?"),
            )
        })?;
        let version = min.fmi_version.trim().to_string();
        if version.starts_with('1') {
            return Err(fail(
                path,
                format!("is an FMI {version} FMU; this master runs FMI 2.0 co-simulation FMUs only (re-export it as FMI 2.0)"),
            ));
        }
        if version.starts_with('3') {
            return Err(fail(
                path,
                format!(
                    "is an FMI {version} FMU; this master runs FMI 2.0 co-simulation FMUs only (export it as FMI 2.0)"
                ),
            ));
        }
        if !version.starts_with("2.") {
            return Err(fail(
                path,
                format!("declares fmiVersion=\"{version}\"; expected \"2.0\""),
            ));
        }
        let import: Fmi2Import = fmi::import::from_path(path)
            .map_err(|e| fail(path, format!("its modelDescription.xml could not be parsed: {e}")))?;
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
            .map_err(|e| fail(path, format!("cannot read the unpacked modelDescription.xml: {e}")))?;
        let md = import.model_description();
        let Some(cs) = md.co_simulation.as_ref() else {
            return Err(fail(
                path,
                "is a model-exchange-only FMU (no <CoSimulation> element); this master needs co-simulation: \
                 export the model for co-simulation, or wrap it with a solver",
            ));
        };
        let identifier = cs.model_identifier.clone();
        let once_per_process = cs.can_be_instantiated_only_once_per_process.unwrap_or(false);
        let info = ModelDescription::from_description(md, &xml).map_err(|e| fail(path, e))?;
        let library = import
            .archive_path()
            .join("binaries/linux64")
            .join(format!("{identifier}.so"));
        if !library.is_file() {
            let platforms: Vec<String> = std::fs::read_dir(import.archive_path().join("binaries"))
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            return Err(fail(
                path,
                format!(
                    "has no binaries/linux64/{identifier}.so (platforms in the archive: {}); rebuild it for Linux x86_64",
                    if platforms.is_empty() { "none".to_string() } else { platforms.join(", ") }
                ),
            ));
        }
        let binding = import.binding(&identifier).map_err(|e| {
            fail(
                path,
                format!("binaries/linux64/{identifier}.so could not be loaded: {e}"),
            )
        })?;
        let functions = Self::functions(&binding).map_err(|missing| {
            fail(
                path,
                format!(
                    "its library does not export the mandatory FMI 2.0 functions {}",
                    missing.join(", ")
                ),
            )
        })?;
        let resource_uri = CString::new(import.canonical_resource_path_string())
            .map_err(|_| fail(path, "its resource path contains a NUL byte"))?;
        let guid = CString::new(md.guid.clone()).map_err(|_| fail(path, "its GUID contains a NUL byte"))?;
        Ok(Arc::new(Fmu {
            info,
            path: path.to_path_buf(),
            once_per_process,
            resource_uri,
            guid,
            functions,
            _binding: binding,
            _import: import,
        }))
    }

    fn functions(b: &ffi::Fmi2Binding) -> Result<Functions, Vec<&'static str>> {
        let mut missing = Vec::new();
        macro_rules! take {
            ($field:ident) => {
                match &b.$field {
                    Ok(f) => Some(*f),
                    Err(_) => {
                        missing.push(stringify!($field));
                        None
                    }
                }
            };
        }
        let instantiate = take!(fmi2Instantiate);
        let free_instance = take!(fmi2FreeInstance);
        let setup_experiment = take!(fmi2SetupExperiment);
        let enter = take!(fmi2EnterInitializationMode);
        let exit = take!(fmi2ExitInitializationMode);
        let terminate = take!(fmi2Terminate);
        let get_real = take!(fmi2GetReal);
        let set_real = take!(fmi2SetReal);
        let get_integer = take!(fmi2GetInteger);
        let set_integer = take!(fmi2SetInteger);
        let get_boolean = take!(fmi2GetBoolean);
        let set_boolean = take!(fmi2SetBoolean);
        let do_step = take!(fmi2DoStep);
        let get_real_status = take!(fmi2GetRealStatus);
        let get_boolean_status = take!(fmi2GetBooleanStatus);
        if !missing.is_empty() {
            return Err(missing);
        }
        Ok(Functions {
            instantiate: instantiate.unwrap(),
            free_instance: free_instance.unwrap(),
            setup_experiment: setup_experiment.unwrap(),
            enter_initialization_mode: enter.unwrap(),
            exit_initialization_mode: exit.unwrap(),
            terminate: terminate.unwrap(),
            get_real: get_real.unwrap(),
            set_real: set_real.unwrap(),
            get_integer: get_integer.unwrap(),
            set_integer: set_integer.unwrap(),
            get_boolean: get_boolean.unwrap(),
            set_boolean: set_boolean.unwrap(),
            do_step: do_step.unwrap(),
            get_real_status: get_real_status.unwrap(),
            get_boolean_status: get_boolean_status.unwrap(),
        })
    }

    /// Instantiates the FMU for co-simulation; logging on sends every category to `sink`.
    pub fn instantiate(self: &Arc<Self>, name: &str, logging_on: bool, sink: LogSink) -> Result<Instance, MasterError> {
        let cname = CString::new(name).map_err(|_| MasterError::Config(format!("instance name {name:?} has a NUL")))?;
        let target = Box::new(LogTarget {
            instance: name.to_string(),
            sink,
        });
        let callbacks = Box::new(ffi::fmi2CallbackFunctions {
            // SAFETY: the shim has the fmi2CallbackLogger signature (variadic, same argument types).
            logger: Some(fmi_master_logger),
            allocateMemory: Some(libc_calloc),
            freeMemory: Some(libc_free),
            stepFinished: None,
            componentEnvironment: &*target as *const LogTarget as *mut c_void,
        });
        // SAFETY: every pointer passed is valid for the call; the callbacks and log target are
        // boxed and kept in the Instance, which the FMU may reference until fmi2FreeInstance.
        let component = unsafe {
            (self.functions.instantiate)(
                cname.as_ptr(),
                ffi::fmi2Type_fmi2CoSimulation,
                self.guid.as_ptr(),
                self.resource_uri.as_ptr(),
                &*callbacks,
                0,
                logging_on as ffi::fmi2Boolean,
            )
        };
        if component.is_null() {
            return Err(MasterError::Fmu {
                path: self.path.clone(),
                reason: format!("fmi2Instantiate of instance {name:?} returned NULL (see the FMU's log above)"),
            });
        }
        Ok(Instance {
            fmu: Arc::clone(self),
            component,
            name: name.to_string(),
            fatal: false,
            _callbacks: callbacks,
            _target: target,
        })
    }
}

unsafe extern "C" fn libc_calloc(n: usize, size: usize) -> *mut c_void {
    extern "C" {
        fn calloc(n: usize, size: usize) -> *mut c_void;
    }
    calloc(n, size)
}

unsafe extern "C" fn libc_free(p: *mut c_void) {
    extern "C" {
        fn free(p: *mut c_void);
    }
    free(p)
}

/// One instance of an FMU. Not `Sync`: one thread at a time, as FMI 2.0 requires.
pub struct Instance {
    fmu: Arc<Fmu>,
    component: ffi::fmi2Component,
    pub name: String,
    /// A call returned fmi2Fatal: FMI 2.0 (2.1.3) allows no further call of the instance,
    /// not even fmi2FreeInstance, so every method answers Fatal without calling, and the
    /// instance is leaked rather than freed.
    fatal: bool,
    _callbacks: Box<ffi::fmi2CallbackFunctions>,
    _target: Box<LogTarget>,
}

// SAFETY: an instance may move between threads between calls (FMI 2.0, section 2.1.5).
unsafe impl Send for Instance {}

impl Instance {
    /// Calls the FMU unless an earlier call returned fmi2Fatal; remembers a Fatal.
    #[inline]
    fn call(&mut self, f: impl FnOnce(ffi::fmi2Component) -> ffi::fmi2Status) -> Status {
        if self.fatal {
            return Status::Fatal;
        }
        let status = Status::from_raw(f(self.component));
        self.fatal = status == Status::Fatal;
        status
    }

    /// An earlier call returned fmi2Fatal; the instance takes no further call.
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        let f = self.fmu.functions.setup_experiment;
        // SAFETY: component is live (freed only in Drop).
        self.call(|c| unsafe {
            f(
                c,
                0,
                0.0,
                start,
                stop.is_some() as ffi::fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        let f = self.fmu.functions.enter_initialization_mode;
        // SAFETY: component is live.
        self.call(|c| unsafe { f(c) })
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        let f = self.fmu.functions.exit_initialization_mode;
        // SAFETY: component is live.
        self.call(|c| unsafe { f(c) })
    }

    pub fn terminate(&mut self) -> Status {
        let f = self.fmu.functions.terminate;
        // SAFETY: component is live.
        self.call(|c| unsafe { f(c) })
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let f = self.fmu.functions.get_real;
        // SAFETY: both slices have vrs.len() elements.
        self.call(|c| unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let f = self.fmu.functions.set_real;
        // SAFETY: both slices have vrs.len() elements.
        self.call(|c| unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) })
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let f = self.fmu.functions.get_integer;
        // SAFETY: both slices have vrs.len() elements.
        self.call(|c| unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
    }

    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let f = self.fmu.functions.set_integer;
        // SAFETY: both slices have vrs.len() elements.
        self.call(|c| unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) })
    }

    /// fmi2Boolean is a C int.
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let f = self.fmu.functions.get_boolean;
        // SAFETY: both slices have vrs.len() elements.
        self.call(|c| unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
    }

    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let f = self.fmu.functions.set_boolean;
        // SAFETY: both slices have vrs.len() elements.
        self.call(|c| unsafe { f(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) })
    }

    /// After a Discard from fmi2DoStep: whether the FMU says it ended the simulation
    /// (`fmi2GetBooleanStatus(fmi2Terminated)`), and if so `fmi2LastSuccessfulTime` (None
    /// where the FMU cannot say).
    pub fn terminated_at(&mut self) -> Option<Option<f64>> {
        let f = self.fmu.functions.get_boolean_status;
        let mut terminated: ffi::fmi2Boolean = 0;
        // SAFETY: component is live; the value is one fmi2Boolean.
        let status = self.call(|c| unsafe { f(c, ffi::fmi2StatusKind_fmi2Terminated, &mut terminated) });
        if !status.is_ok() || terminated == 0 {
            return None;
        }
        let g = self.fmu.functions.get_real_status;
        let mut time = f64::NAN;
        // SAFETY: component is live; the value is one fmi2Real.
        let status = self.call(|c| unsafe { g(c, ffi::fmi2StatusKind_fmi2LastSuccessfulTime, &mut time) });
        Some((status.is_ok() && time.is_finite()).then_some(time))
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        let f = self.fmu.functions.do_step;
        // SAFETY: component is live.
        self.call(|c| unsafe { f(c, t, h, 1) })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.fatal {
            // FMI 2.0 (2.1.3): after fmi2Fatal "no further function call is allowed",
            // fmi2FreeInstance included; the instance's memory is the FMU's to lose.
            return;
        }
        // SAFETY: component came from fmi2Instantiate and is freed exactly once, here.
        unsafe { (self.fmu.functions.free_instance)(self.component) }
    }
}
