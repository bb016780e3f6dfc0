//! Every FMI 2.0 common and co-simulation function, generic over the model; `export_fmi2!`
//! instantiates each as an `extern "C" fn fmi2*`.

use super::*;

/// Generic over the model only so that every export comes from one list.
pub fn get_types_platform<M: CoSimulation>() -> *const c_char {
    c"default".as_ptr()
}

/// Generic over the model only so that every export comes from one list.
pub fn get_version<M: CoSimulation>() -> *const c_char {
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
            // SAFETY: not NULL (checked above), and the callbacks struct is the importer's, valid for the call.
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
        // FMI 2.0 (2.1.5) requires the callbacks struct and its logger. The memory functions
        // it lets go: with canNotUseMemoryManagementFunctions = true (every FMU of this layer
        // declares it) "allocateMemory is not used in the FMU and a void pointer can be
        // provided", and an importer such as fmusim 0.8 passes NULL for both. They are
        // never called here. Without a logger the message reaches no one, but the NULL
        // return says it.
        match callbacks {
            None => return fail("functions (fmi2CallbackFunctions) is NULL; FMI 2.0 requires it".into()),
            Some(f) if f.logger.is_none() => {
                return fail("functions->logger is NULL; FMI 2.0 requires a logger".into())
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
        let resources = match to_string(resource_location) {
            Some(uri) => match crate::uri::resource_path(&uri) {
                Ok(p) => Some(p),
                Err(e) => return fail(e),
            },
            None => None,
        };
        // A packaged FMU's start values (resources/start-values.json) are part of what its
        // model description says, so of its GUID.
        let starts = match StartOverrides::read(info, resources.as_deref()) {
            Ok(s) => s,
            Err(e) => return fail(e),
        };
        let own_guid = crate::description::guid_with(info, &starts);
        match to_string(guid) {
            Some(g) if g == own_guid => {}
            Some(g) => {
                return fail(format!(
                "GUID '{g}' does not match this FMU's '{own_guid}': the modelDescription.xml was not generated from \
                     this binary's variable table (the GUID is a hash of it); rebuild the FMU so the two match"
            ))
            }
            None => return fail("fmuGUID is NULL".into()),
        }
        let mut model = match M::instantiate(&InstantiateContext {
            instance_name: name,
            resources,
        }) {
            Ok(m) => m,
            Err(e) => return fail(e.message().to_string()),
        };
        if let Err(e) = apply_starts(&mut model, info, &starts) {
            return fail(format!("resources/{}: {e}", StartOverrides::FILE));
        }
        let mut instance = Instance::<M> {
            model,
            reporter,
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            busy: AtomicBool::new(false),
            variables: VariableIndex::new(M::info()),
            starts,
        };
        instance.flush_messages();
        let p = Box::into_raw(Box::new(instance)) as fmi2Component;
        register(p, Kind::Instance);
        p
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// Sets the packaged start values on a model just made or reset, as an importer would set
/// them in the Instantiated state.
fn apply_starts<M: CoSimulation>(model: &mut M, info: &ModelInfo, starts: &StartOverrides) -> ModelResult<()> {
    for &(i, value) in &starts.values {
        let v = &info.variables[i];
        match v.ty {
            VarType::Real => model.set_real(v.vr, value)?,
            VarType::Integer => model.set_integer(v.vr, value as i32)?,
            VarType::Boolean => model.set_boolean(v.vr, value != 0.0)?,
        }
    }
    Ok(())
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
    unsafe {
        with_instance::<M>(c, "fmi2Reset", mask::RESET, |inst| {
            // The state after fmi2Instantiate includes the packaged start values.
            let result = inst
                .model
                .reset()
                .and_then(|()| apply_starts(&mut inst.model, M::info(), &inst.starts));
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
pub(crate) trait Scalar: Copy {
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
pub(crate) struct Boolean(fmi2Boolean);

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

pub(crate) unsafe fn get_values<M: CoSimulation, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T,
    function: &str,
) -> fmi2Status {
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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

pub(crate) unsafe fn set_values<M: CoSimulation, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T,
    function: &str,
) -> fmi2Status {
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: forwarded under this function's contract: `vr` and `value` hold `nvr` elements.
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
    // SAFETY: forwarded under this function's contract: `vr` and `value` hold `nvr` elements.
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
    // SAFETY: forwarded under this function's contract: `vr` and `value` hold `nvr` elements.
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
    // SAFETY: forwarded under this function's contract: `vr` and `value` hold `nvr` elements.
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
    // SAFETY: forwarded under this function's contract: `vr` and `value` hold `nvr` elements.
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
    // SAFETY: forwarded under this function's contract: `vr` and `value` hold `nvr` elements.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
            let failed = matches!(result, Err(ModelError::Error(_)));
            let (done, status) = inst.outcome("fmi2DoStep", result);
            if done {
                // The importer's t_k + h is the new time: no drift from summing steps here.
                inst.time = t + h;
            } else if failed {
                // FMI 2.0 (4.2.4, the state machine): a step that returns fmi2Error leaves
                // the slave in the error state, from which only fmi2Reset, fmi2SetFMUstate,
                // fmi2FreeInstance and the getters (for diagnosis) lead on.
                inst.state = State::Error;
            } else {
                // fmi2Discard: stepFailed, where the master asks the status functions.
                inst.state = State::StepFailed;
            }
            status
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
///
/// FMI 2.0 (4.2.3) allows fmi2CancelStep only after fmi2DoStep returned fmi2Pending. These
/// FMUs' steps are synchronous (`canRunAsynchronuously = false`), so that never happens and
/// every call is a call out of order: fmi2Error with a message, the instance untouched.
pub unsafe fn cancel_step<M: CoSimulation>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `with_instance` finds `c` in the registry before using it.
    unsafe {
        with_instance::<M>(c, "fmi2CancelStep", mask::CANCEL_STEP, |inst| {
            inst.error(
                "fmi2CancelStep",
                "allowed only after fmi2DoStep returned fmi2Pending; this FMU's steps are synchronous \
                 (canRunAsynchronuously = false), so there is no step to cancel",
            )
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_status<M: CoSimulation>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
    unsafe {
        with_instance::<M>(c, "fmi2GetDirectionalDerivative", ANY, |inst| {
            inst.error("fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false")
        })
    }
}

pub(crate) fn saved<M: CoSimulation>(inst: &Instance<M>) -> SavedState<M> {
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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

pub(crate) fn serialize<M: CoSimulation>(s: &SavedState<M>) -> Result<Vec<u8>, String> {
    let info = M::info();
    let doc = SerializedState {
        model_identifier: info.model_identifier.to_string(),
        guid: crate::description::guid(info),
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
    // SAFETY: the importer's contract for this function (its `# Safety`); `with_instance`
    // finds `c` in the registry before using it, and every other pointer is checked for
    // NULL before it is read, sized by the count passed with it.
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
            if doc.model_identifier != info.model_identifier || doc.guid != crate::description::guid(info) {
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
