//! One instance behind an `fmi2Component`: the model, its state in the FMI state machine,
//! the importer's logger; and the checked entry every function goes through
//! (`with_instance`: registry, state mask, `catch_unwind`).

use super::*;

/// The importer's logger for one instance, with the instance's category switches.
pub(crate) struct Reporter {
    pub(crate) name: CString,
    pub(crate) environment: fmi2ComponentEnvironment,
    pub(crate) logger: fmi2CallbackLogger,
    pub(crate) logging_on: bool,
    pub(crate) categories_on: Vec<bool>,
}

impl Reporter {
    pub(crate) fn log(&self, categories: &[(&str, &str)], status: fmi2Status, category: &str, message: &str) {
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
    pub(crate) model: M,
    pub(crate) reporter: Reporter,
    pub(crate) state: State,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) busy: AtomicBool,
    pub(crate) variables: VariableIndex,
    /// The packaged start values (`StartOverrides`), applied again at fmi2Reset.
    pub(crate) starts: crate::description::StartOverrides,
}

pub(crate) struct SavedState<M: CoSimulation> {
    pub(crate) model: M::State,
    pub(crate) state: State,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
}

#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct SerializedState<S> {
    pub(crate) model_identifier: String,
    pub(crate) guid: String,
    pub(crate) state: String,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) model: S,
}

/// How close (relative to max(1, |t|)) a communication point must be to the FMU's time.
pub(crate) const TIME_TOLERANCE: f64 = 1e-9;

impl<M: CoSimulation> Instance<M> {
    pub(crate) fn log(&self, status: fmi2Status, category: &str, message: &str) {
        self.reporter.log(M::info().log_categories, status, category, message);
    }

    pub(crate) fn error(&self, function: &str, message: &str) -> fmi2Status {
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
    pub(crate) fn outcome(&self, function: &str, result: ModelResult<()>) -> (bool, fmi2Status) {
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
    pub(crate) fn failed(&self, function: &str, e: ModelError) -> fmi2Status {
        match e {
            ModelError::Discard(m) => self.outcome(function, Err(ModelError::Discard(m))).1,
            other => self.error(function, other.message()),
        }
    }

    pub(crate) fn flush_messages(&mut self) {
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

    pub(crate) fn check_state(&self, function: &str, mask: u32) -> Result<(), fmi2Status> {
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
pub(crate) unsafe fn with_instance<M: CoSimulation>(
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

pub(crate) fn to_string(p: fmi2String) -> Option<String> {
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
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: p is not NULL and, by this function's contract, points to n valid elements.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// When non-null, `p` points to `n` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: p is not NULL and, by this function's contract, points to n writable
        // elements that nothing else references during the call.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}
