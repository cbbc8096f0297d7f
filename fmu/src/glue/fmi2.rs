//! The FMI 2.0 functions (Model Exchange and Co-Simulation): the C signatures of
//! `fmi2Functions.h`, each translating its pointers to slices and calling the shared
//! [`crate::common`] functions.

use std::ffi::{c_char, c_int, c_void, CString};

use crate::common::{
    cstring, free, instance_name, register, rust_str, slice, slice_mut, with, Api, Env, Instance,
    Kind, Log, Status, ERROR, OK,
};
use crate::common::{fmu_state_bytes, fmu_states, instance_only, state_vectors, unsupported};

/// `fmi2Boolean`.
pub type Boolean = c_int;

/// `fmi2CallbackLogger`, a C variadic function: every message goes through `"%s"`.
pub type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// The logger.
    pub logger: Option<Logger>,
    /// Unused: the FMU allocates with Rust's allocator.
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// Unused.
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Unused: steps are never asynchronous.
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    /// The logger's environment.
    pub component_environment: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: Boolean,
    terminate_simulation: Boolean,
    nominals_of_continuous_states_changed: Boolean,
    values_of_continuous_states_changed: Boolean,
    next_event_time_defined: Boolean,
    next_event_time: f64,
}

/// The names in FMI 2.0's messages.
const API: Api = Api {
    set_time: "fmi2SetTime",
    real: "Real",
    token: "GUID",
};

/// The shared logger over the importer's callback, the instance name passed apart.
fn logger(f: Logger, env: Env, name: CString) -> Log {
    Box::new(move |status, category, message| {
        let c = cstring(category);
        let m = cstring(message);
        // SAFETY: the callback and environment are the importer's, given at instantiation;
        // the message goes through "%s", so that no `%` in it is read as a format.
        unsafe {
            f(
                env.get(),
                name.as_ptr(),
                status,
                c.as_ptr(),
                c"%s".as_ptr(),
                m.as_ptr(),
            )
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: Boolean,
    _n: usize,
    _cat: *const *const c_char,
) -> Status {
    with(c, |i| {
        i.logging = logging_on != 0;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    _resources: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> *mut c_void {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: not null, the importer's callbacks and strings (the standard's rule).
    let (log, env, name, guid) = unsafe {
        (
            (*functions).logger,
            (*functions).component_environment,
            instance_name(name),
            rust_str(guid),
        )
    };
    let log = log.map(|f| logger(f, Env::new(env), cstring(&name)));
    let fail = |log: Option<Log>, m: &str| {
        if let Some(f) = log {
            f(ERROR, "logStatusError", &format!("fmi2Instantiate: {m}"));
        }
        std::ptr::null_mut()
    };
    let kind = match fmu_type {
        0 => Kind::ModelExchange,
        1 => Kind::CoSimulation,
        t => {
            return fail(
                log,
                &format!("fmuType {t}: expected 0 (Model Exchange) or 1 (Co-Simulation)"),
            )
        }
    };
    match Instance::new(kind, guid.as_deref(), log, logging_on != 0, API) {
        Ok(i) => register(i),
        Err((log, e)) => fail(log, &e),
    }
}

/// Frees an instance; a null, freed or unknown one is a no-op.
#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    free(c);
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_defined: Boolean,
    _stop_time: f64,
) -> Status {
    with(c, |i| i.set_start_time("fmi2SetupExperiment", start_time))
}

instance_only! {
    fmi2EnterInitializationMode => enter_initialization;
    fmi2ExitInitializationMode => exit_initialization;
    fmi2EnterEventMode => enter_event_mode;
    fmi2EnterContinuousTimeMode => enter_continuous_time_mode;
    fmi2Terminate => terminate;
    fmi2Reset => reset;
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *mut f64,
) -> Status {
    // SAFETY: the importer's arrays of `n` values (the standard's rule).
    let arrays = unsafe { (slice(vrs, n), slice_mut(values, n)) };
    with(c, |i| match arrays {
        (Some(vrs), Some(out)) => i.get_reals("fmi2GetReal", vrs, out),
        _ => Err(i.fail("fmi2GetReal", "a null array")),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *const f64,
) -> Status {
    // SAFETY: the importer's arrays of `n` values (the standard's rule).
    let arrays = unsafe { (slice(vrs, n), slice(values, n)) };
    with(c, |i| match arrays {
        (Some(vrs), Some(vals)) => i.set_reals("fmi2SetReal", vrs, vals),
        _ => Err(i.fail("fmi2SetReal", "a null array")),
    })
}

/// Getters and setters of types this FMU has no variable of: zero references are fine,
/// any reference is an error.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $t:ty;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: *mut c_void, vrs: *const u32, n: usize, _values: *mut $t) -> Status {
            // SAFETY: the importer's array (the standard's rule).
            let first = unsafe { slice(vrs, n) }.and_then(|v| v.first().copied());
            with(c, |i| i.no_variable(stringify!($get), n, first))
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: *mut c_void, vrs: *const u32, n: usize, _values: *const $t) -> Status {
            // SAFETY: the importer's array (the standard's rule).
            let first = unsafe { slice(vrs, n) }.and_then(|v| v.first().copied());
            with(c, |i| i.no_variable(stringify!($set), n, first))
        }
    )*};
}

no_variables! {
    fmi2GetInteger, fmi2SetInteger, c_int;
    fmi2GetBoolean, fmi2SetBoolean, Boolean;
    fmi2GetString, fmi2SetString, *const c_char;
}

unsupported! {
    fmi2SetRealInputDerivatives(_v: *const u32, _n: usize, _o: *const c_int, _x: *const f64) "canInterpolateInputs is false";
    fmi2GetRealOutputDerivatives(_v: *const u32, _n: usize, _o: *const c_int, _x: *mut f64) "maxOutputDerivativeOrder is 0";
    fmi2CancelStep() "canRunAsynchronuously is false: there is no pending step";
    fmi2GetStatus(_k: c_int, _s: *mut Status) "canRunAsynchronuously is false: there is no pending status";
    fmi2GetIntegerStatus(_k: c_int, _s: *mut c_int) "no integer status is defined";
    fmi2GetStringStatus(_k: c_int, _s: *mut *const c_char) "canRunAsynchronuously is false: there is no pending status";
}

/// `fmi2LastSuccessfulTime` (2): the time the last step reached.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Status {
    with(c, |i| {
        if kind != 2 || value.is_null() {
            return Err(i.fail(
                "fmi2GetRealStatus",
                &format!("status kind {kind}: only fmi2LastSuccessfulTime (2) is a real status"),
            ));
        }
        // SAFETY: not null, the importer's out-parameter (the standard's rule).
        unsafe { *value = i.core.time };
        Ok(OK)
    })
}

/// `fmi2Terminated` (3): never, the model runs for ever.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut Boolean,
) -> Status {
    with(c, |i| {
        if kind != 3 || value.is_null() {
            return Err(i.fail(
                "fmi2GetBooleanStatus",
                &format!("status kind {kind}: only fmi2Terminated (3) is a boolean status"),
            ));
        }
        // SAFETY: not null, the importer's out-parameter (the standard's rule).
        unsafe { *value = 0 };
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> Status {
    // SAFETY: the importer's arrays of the lengths it gives (the standard's rule).
    let arrays = unsafe {
        match (
            slice(unknowns, n_unknowns),
            slice(knowns, n_knowns),
            slice(dv_known, n_knowns),
            slice_mut(dv_unknown, n_unknowns),
        ) {
            (Some(u), Some(k), Some(s), Some(o)) => Some((u, k, s, o)),
            _ => None,
        }
    };
    with(c, |i| i.directional("fmi2GetDirectionalDerivative", arrays))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Status {
    const F: &str = "fmi2NewDiscreteStates";
    with(c, |i| {
        i.require_kind(F, Kind::ModelExchange)?;
        i.update_discrete_states(F)?;
        if info.is_null() {
            return Err(i.fail(F, "eventInfo is null"));
        }
        // SAFETY: not null, the importer's out-parameter (the standard's rule).
        unsafe {
            *info = EventInfo {
                new_discrete_states_needed: 0,
                terminate_simulation: 0,
                nominals_of_continuous_states_changed: 0,
                values_of_continuous_states_changed: 0,
                next_event_time_defined: 0,
                next_event_time: 0.0,
            }
        };
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set_prior: Boolean,
    enter_event_mode: *mut Boolean,
    terminate: *mut Boolean,
) -> Status {
    with(c, |i| {
        i.completed_integrator_step("fmi2CompletedIntegratorStep")?;
        for p in [enter_event_mode, terminate] {
            if !p.is_null() {
                // SAFETY: not null, the importer's out-parameter (the standard's rule).
                unsafe { *p = 0 };
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetTime(c: *mut c_void, time: f64) -> Status {
    with(c, |i| i.set_time("fmi2SetTime", time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: *mut c_void,
    x: *const f64,
    n: usize,
) -> Status {
    // SAFETY: the importer's array of the length it gives (the standard's rule).
    let x = unsafe { slice(x, n) };
    with(c, |i| i.set_states("fmi2SetContinuousStates", x, "x"))
}

state_vectors! {
    fmi2GetDerivatives => Derivatives;
    fmi2GetContinuousStates => States;
    fmi2GetNominalsOfContinuousStates => Nominals;
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: *mut c_void, out: *mut f64, n: usize) -> Status {
    // SAFETY: the importer's array of the length it gives (the standard's rule).
    let out = unsafe { slice_mut(out, n) };
    with(c, |i| i.event_indicators("fmi2GetEventIndicators", out, n))
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current: f64,
    step: f64,
    _no_set_prior: Boolean,
) -> Status {
    with(c, |i| i.do_step("fmi2DoStep", current, step))
}

fmu_states!(fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate);
fmu_state_bytes!(
    fmi2SerializedFMUstateSize,
    fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate
);
