//! The FMI 3.0 functions (Model Exchange and Co-Simulation): the C signatures of
//! `fmi3Functions.h`, each translating its pointers to slices and calling the shared
//! [`crate::common`] functions.

use std::ffi::{c_char, c_void};

use crate::common::{
    cstring, free, instance_name, register, rust_str, slice, slice_mut, with, Api, Env, Instance,
    Kind, Log, Mode, Status, ERROR, OK,
};
use crate::common::{fmu_state_bytes, fmu_states, instance_only, state_vectors, unsupported};
use crate::constants::SWITCHES;
use crate::model::STATES;

/// `fmi3LogMessageCallback`.
pub type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

/// The names in FMI 3.0's messages.
const API: Api = Api {
    set_time: "fmi3SetTime",
    real: "Float64",
    token: "instantiation token",
};

/// The shared logger over the importer's callback: every message prefixed by the instance name.
fn logger(f: LogMessage, env: Env, name: String) -> Log {
    Box::new(move |status, category, message| {
        let c = cstring(category);
        let m = cstring(&format!("{name}: {message}"));
        // SAFETY: the callback and environment are the importer's, given at instantiation.
        unsafe { f(env.get(), status, c.as_ptr(), m.as_ptr()) }
    })
}

/// Sets each non-null flag to `false`.
///
/// # Safety
/// Each non-null pointer must point to a writable `bool`.
unsafe fn clear(flags: &[*mut bool]) {
    for p in flags {
        if !p.is_null() {
            // SAFETY: the caller's promise.
            unsafe { **p = false };
        }
    }
}

/// # Safety
/// `name` and `token` null or NUL-terminated strings (the FMI standard's rule).
unsafe fn instantiate(
    kind: Kind,
    name: *const c_char,
    token: *const c_char,
    logging: bool,
    env: *mut c_void,
    log: Option<LogMessage>,
) -> *mut c_void {
    // SAFETY: the caller's promise.
    let (name, token) = unsafe { (instance_name(name), rust_str(token)) };
    let log = log.map(|f| logger(f, Env::new(env), name.clone()));
    match Instance::new(kind, token.as_deref(), log, logging, API) {
        Ok(i) => register(i),
        Err((log, e)) => {
            if let Some(f) = log {
                f(ERROR, "logStatusError", &format!("fmi3Instantiate: {e}"));
            }
            std::ptr::null_mut()
        }
    }
}

/// Logs an error through the importer's callback before an instance exists.
///
/// # Safety
/// `log` and `env` are the importer's.
unsafe fn log_early(log: Option<LogMessage>, env: *mut c_void, message: &str) {
    if let Some(f) = log {
        let c = cstring("logStatusError");
        let m = cstring(message);
        // SAFETY: the caller's promise.
        unsafe { f(env, ERROR, c.as_ptr(), m.as_ptr()) }
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi3SetDebugLogging(
    inst: *mut c_void,
    logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(inst, |i| {
        i.logging = logging_on;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    name: *const c_char,
    token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    logging_on: bool,
    env: *mut c_void,
    log: Option<LogMessage>,
) -> *mut c_void {
    // SAFETY: the importer's strings (the standard's rule).
    unsafe { instantiate(Kind::ModelExchange, name, token, logging_on, env, log) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required: *const u32,
    _n_required: usize,
    env: *mut c_void,
    log: Option<LogMessage>,
    _intermediate: *const c_void,
) -> *mut c_void {
    if event_mode_used {
        // SAFETY: the importer's callback.
        unsafe {
            log_early(
                log,
                env,
                "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode is false)",
            )
        };
        return std::ptr::null_mut();
    }
    // SAFETY: the importer's strings (the standard's rule).
    unsafe { instantiate(Kind::CoSimulation, name, token, logging_on, env, log) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: Option<LogMessage>,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> *mut c_void {
    // SAFETY: the importer's callback.
    unsafe {
        log_early(
            log,
            env,
            "fmi3InstantiateScheduledExecution: this FMU has no Scheduled Execution interface",
        )
    };
    std::ptr::null_mut()
}

/// Frees an instance; a null, freed or unknown one is a no-op.
#[no_mangle]
pub extern "C" fn fmi3FreeInstance(inst: *mut c_void) {
    free(inst);
}

#[no_mangle]
pub extern "C" fn fmi3EnterInitializationMode(
    inst: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_defined: bool,
    _stop_time: f64,
) -> Status {
    const F: &str = "fmi3EnterInitializationMode";
    with(inst, |i| {
        i.set_start_time(F, start_time)?;
        i.enter_initialization(F)
    })
}

instance_only! {
    fmi3ExitInitializationMode => exit_initialization;
    fmi3EnterEventMode => enter_event_mode;
    fmi3Terminate => terminate;
    fmi3Reset => reset;
    fmi3EvaluateDiscreteStates => evaluate_discrete_states;
    fmi3EnterContinuousTimeMode => enter_continuous_time_mode;
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    inst: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *mut f64,
    n_values: usize,
) -> Status {
    const F: &str = "fmi3GetFloat64";
    with(inst, |i| {
        scalars(i, F, n_vrs, n_values)?;
        // SAFETY: the importer's arrays of the lengths it gives (the standard's rule).
        let (vrs, out) = unsafe { (slice(vrs, n_vrs), slice_mut(values, n_values)) };
        let Some(vrs) = vrs else {
            return Err(i.fail(F, "valueReferences is null"));
        };
        let Some(out) = out else {
            return Err(i.fail(F, "values is null"));
        };
        i.get_reals(F, vrs, out)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    inst: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *const f64,
    n_values: usize,
) -> Status {
    const F: &str = "fmi3SetFloat64";
    with(inst, |i| {
        scalars(i, F, n_vrs, n_values)?;
        // SAFETY: the importer's arrays of the lengths it gives (the standard's rule).
        let (vrs, vals) = unsafe { (slice(vrs, n_vrs), slice(values, n_values)) };
        let Some(vrs) = vrs else {
            return Err(i.fail(F, "valueReferences is null"));
        };
        let Some(vals) = vals else {
            return Err(i.fail(F, "values is null"));
        };
        i.set_reals(F, vrs, vals)
    })
}

/// `Ok` when there is one value per value reference (every variable is a scalar).
fn scalars(i: &Instance, f: &str, n_vrs: usize, n_values: usize) -> Result<(), Status> {
    if n_values == n_vrs {
        Ok(())
    } else {
        Err(i.fail(
            f,
            &format!("{n_values} values for {n_vrs} value references: every variable is a scalar"),
        ))
    }
}

/// The first of `n` value references, for a message.
///
/// # Safety
/// As [`slice()`].
unsafe fn first(vrs: *const u32, n: usize) -> Option<u32> {
    // SAFETY: the caller's promise.
    unsafe { slice(vrs, n) }.and_then(|v| v.first().copied())
}

/// Getters and setters of types this FMU has no variable of: zero references are fine,
/// any reference is an error.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $t:ty;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(inst: *mut c_void, vrs: *const u32, n_vrs: usize, _values: *mut $t, _n: usize) -> Status {
            // SAFETY: the importer's array (the standard's rule).
            let first = unsafe { first(vrs, n_vrs) };
            with(inst, |i| i.no_variable(stringify!($get), n_vrs, first))
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(inst: *mut c_void, vrs: *const u32, n_vrs: usize, _values: *const $t, _n: usize) -> Status {
            // SAFETY: the importer's array (the standard's rule).
            let first = unsafe { first(vrs, n_vrs) };
            with(inst, |i| i.no_variable(stringify!($set), n_vrs, first))
        }
    )*};
}

no_variables! {
    fmi3GetFloat32, fmi3SetFloat32, f32;
    fmi3GetInt8, fmi3SetInt8, i8;
    fmi3GetUInt8, fmi3SetUInt8, u8;
    fmi3GetInt16, fmi3SetInt16, i16;
    fmi3GetUInt16, fmi3SetUInt16, u16;
    fmi3GetInt32, fmi3SetInt32, i32;
    fmi3GetUInt32, fmi3SetUInt32, u32;
    fmi3GetInt64, fmi3SetInt64, i64;
    fmi3GetUInt64, fmi3SetUInt64, u64;
    fmi3GetBoolean, fmi3SetBoolean, bool;
    fmi3GetString, fmi3SetString, *const c_char;
}

/// The binary and clock getters and setters (other signatures, no variables either).
macro_rules! no_variables_of {
    ($($f:ident($($a:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(inst: *mut c_void, vrs: *const u32, n: usize $(, $a: $t)*) -> Status {
            $(let _ = $a;)*
            // SAFETY: the importer's array (the standard's rule).
            let first = unsafe { first(vrs, n) };
            with(inst, |i| i.no_variable(stringify!($f), n, first))
        }
    )*};
}

no_variables_of! {
    fmi3GetBinary(_sizes: *mut usize, _values: *mut *const u8, _n_values: usize);
    fmi3SetBinary(_sizes: *const usize, _values: *const *const u8, _n_values: usize);
    fmi3GetClock(_v: *mut bool);
    fmi3SetClock(_v: *const bool);
}

unsupported! {
    fmi3GetNumberOfVariableDependencies(_vr: u32, _n: *mut usize) "variable dependencies are in modelDescription.xml";
    fmi3GetVariableDependencies(_d: u32, _e: *mut usize, _i: *mut u32, _ei: *mut usize, _k: *mut i32, _n: usize) "variable dependencies are in modelDescription.xml";
    fmi3GetAdjointDerivative(_u: *const u32, _nu: usize, _k: *const u32, _nk: usize, _s: *const f64, _ns: usize, _o: *mut f64, _no: usize) "providesAdjointDerivatives is false";
    fmi3EnterConfigurationMode() "this FMU has no structural parameters";
    fmi3ExitConfigurationMode() "this FMU has no structural parameters";
    fmi3GetIntervalDecimal(_v: *const u32, _n: usize, _i: *mut f64, _q: *mut i32) "this FMU has no clocks";
    fmi3GetIntervalFraction(_v: *const u32, _n: usize, _c: *mut u64, _r: *mut u64, _q: *mut i32) "this FMU has no clocks";
    fmi3GetShiftDecimal(_v: *const u32, _n: usize, _s: *mut f64) "this FMU has no clocks";
    fmi3GetShiftFraction(_v: *const u32, _n: usize, _c: *mut u64, _r: *mut u64) "this FMU has no clocks";
    fmi3SetIntervalDecimal(_v: *const u32, _n: usize, _i: *const f64) "this FMU has no clocks";
    fmi3SetIntervalFraction(_v: *const u32, _n: usize, _c: *const u64, _r: *const u64) "this FMU has no clocks";
    fmi3SetShiftDecimal(_v: *const u32, _n: usize, _s: *const f64) "this FMU has no clocks";
    fmi3SetShiftFraction(_v: *const u32, _n: usize, _c: *const u64, _r: *const u64) "this FMU has no clocks";
    fmi3ActivateModelPartition(_c: u32, _t: f64) "this FMU has no Scheduled Execution interface";
    fmi3EnterStepMode() "hasEventMode is false: Co-Simulation is always in step mode";
    fmi3GetOutputDerivatives(_v: *const u32, _n: usize, _o: *const i32, _x: *mut f64, _nx: usize) "maxOutputDerivativeOrder is 0";
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    inst: *mut c_void,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Status {
    const F: &str = "fmi3GetDirectionalDerivative";
    with(inst, |i| {
        // SAFETY: the importer's arrays of the lengths it gives (the standard's rule).
        let arrays = unsafe {
            (
                slice(unknowns, n_unknowns),
                slice(knowns, n_knowns),
                slice(seed, n_seed),
                slice_mut(sensitivity, n_sensitivity),
            )
        };
        let arrays = match arrays {
            (Some(u), Some(k), Some(s), Some(o)) => Some((u, k, s, o)),
            _ => None,
        };
        i.directional(F, arrays)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    inst: *mut c_void,
    discrete_states_need_update: *mut bool,
    terminate: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> Status {
    with(inst, |i| {
        i.update_discrete_states("fmi3UpdateDiscreteStates")?;
        // SAFETY: the importer's out-parameters (the standard's rule).
        unsafe {
            clear(&[
                discrete_states_need_update,
                terminate,
                nominals_changed,
                values_changed,
                next_event_time_defined,
            ]);
            if !next_event_time.is_null() {
                *next_event_time = 0.0;
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    inst: *mut c_void,
    _no_set_prior: bool,
    enter_event_mode: *mut bool,
    terminate: *mut bool,
) -> Status {
    with(inst, |i| {
        i.completed_integrator_step("fmi3CompletedIntegratorStep")?;
        // SAFETY: the importer's out-parameters (the standard's rule).
        unsafe { clear(&[enter_event_mode, terminate]) };
        Ok(OK)
    })
}

#[no_mangle]
pub extern "C" fn fmi3SetTime(inst: *mut c_void, time: f64) -> Status {
    with(inst, |i| i.set_time("fmi3SetTime", time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    inst: *mut c_void,
    x: *const f64,
    n: usize,
) -> Status {
    // SAFETY: the importer's array of the length it gives (the standard's rule).
    let x = unsafe { slice(x, n) };
    with(inst, |i| {
        i.set_states("fmi3SetContinuousStates", x, "continuousStates")
    })
}

state_vectors! {
    fmi3GetContinuousStateDerivatives => Derivatives;
    fmi3GetContinuousStates => States;
    fmi3GetNominalsOfContinuousStates => Nominals;
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    inst: *mut c_void,
    out: *mut f64,
    n: usize,
) -> Status {
    // SAFETY: the importer's array of the length it gives (the standard's rule).
    let out = unsafe { slice_mut(out, n) };
    with(inst, |i| {
        i.event_indicators("fmi3GetEventIndicators", out, n)
    })
}

/// The counts of event indicators and continuous states.
macro_rules! counts {
    ($($f:ident => $n:expr;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(inst: *mut c_void, n: *mut usize) -> Status {
            with(inst, |i| {
                if n.is_null() {
                    return Err(i.fail(stringify!($f), "the pointer is null"));
                }
                // SAFETY: not null, the importer's out-parameter (the standard's rule).
                unsafe { *n = $n };
                Ok(OK)
            })
        }
    )*};
}

counts! {
    fmi3GetNumberOfEventIndicators => SWITCHES;
    fmi3GetNumberOfContinuousStates => STATES;
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    inst: *mut c_void,
    current: f64,
    step: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    with(inst, |i| {
        i.require_kind("fmi3DoStep", Kind::CoSimulation)?;
        i.require_mode("fmi3DoStep", &[Mode::Step])?;
        // SAFETY: the importer's out-parameters (the standard's rule).
        unsafe { clear(&[event_handling_needed, terminate, early_return]) };
        i.do_step("fmi3DoStep", current, step)?;
        if !last_successful_time.is_null() {
            // SAFETY: not null, the importer's out-parameter.
            unsafe { *last_successful_time = i.core.time };
        }
        Ok(OK)
    })
}

fmu_states!(fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState);
fmu_state_bytes!(
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState
);
