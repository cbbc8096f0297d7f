// ---- fmi3.rs: the FMI 3.0 functions (Model Exchange and Co-Simulation) ----

use std::ffi::{c_char, c_void};

type Status = i32;
const OK: Status = 0;
const ERROR: Status = 3;

type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    ModelExchange,
    CoSimulation,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    Event,
    Continuous,
    Step,
    Terminated,
}

struct Instance {
    kind: Kind,
    mode: Mode,
    core: Core,
    name: String,
    env: *mut c_void,
    log: Option<LogMessage>,
    logging: bool,
}

impl Instance {
    fn log(&self, status: Status, category: &str, message: &str) {
        if let Some(f) = self.log {
            if status >= ERROR || self.logging {
                let c = cstring(category);
                let m = cstring(&format!("{}: {message}", self.name));
                // SAFETY: the callback and environment are the importer's, given at instantiation.
                unsafe { f(self.env, status, c.as_ptr(), m.as_ptr()) }
            }
        }
    }

    /// Logs an error of function `f` and returns `fmi3Error`.
    fn fail(&self, f: &str, message: &str) -> Status {
        self.log(ERROR, "logStatusError", &format!("{f}: {message}"));
        ERROR
    }

    /// `Ok` when the instance is in one of `modes`, else the logged error.
    fn require_mode(&self, f: &str, modes: &[Mode]) -> Result<(), Status> {
        if modes.contains(&self.mode) {
            Ok(())
        } else {
            Err(self.fail(
                f,
                &format!(
                    "not allowed in {:?} mode (allowed in {:?})",
                    self.mode, modes
                ),
            ))
        }
    }

    fn require_kind(&self, f: &str, kind: Kind) -> Result<(), Status> {
        if self.kind == kind {
            Ok(())
        } else {
            Err(self.fail(
                f,
                &format!("only for {kind:?}: this instance is {:?}", self.kind),
            ))
        }
    }
}

/// The instance behind a pointer, `None` for null or a pointer that is not a live instance.
///
/// # Safety
/// A non-null `p` must come from `fmi3Instantiate*` (the FMI standard's rule).
unsafe fn instance<'a>(p: *mut c_void) -> Option<&'a mut Instance> {
    if is_live(p) {
        Some(&mut *(p as *mut Instance))
    } else {
        None
    }
}

/// Runs `body` on a live instance; `fmi3Error` for a null or dead one.
macro_rules! with {
    ($p:expr, |$i:ident| $body:block) => {{
        match instance($p) {
            Some($i) => {
                let r: Result<Status, Status> = (|| $body)();
                match r {
                    Ok(s) | Err(s) => s,
                }
            }
            None => ERROR,
        }
    }};
}

/// Log an error through the importer's callback before an instance exists.
unsafe fn log_early(log: Option<LogMessage>, env: *mut c_void, message: &str) {
    if let Some(f) = log {
        let c = cstring("logStatusError");
        let m = cstring(message);
        f(env, ERROR, c.as_ptr(), m.as_ptr());
    }
}

unsafe fn instantiate(
    kind: Kind,
    name: *const c_char,
    token: *const c_char,
    logging: bool,
    env: *mut c_void,
    log: Option<LogMessage>,
) -> *mut c_void {
    let name = rust_str(name).unwrap_or_else(|| MODEL_IDENTIFIER.to_string());
    match rust_str(token) {
        Some(t) if t == INSTANTIATION_TOKEN => {}
        t => {
            log_early(
                log,
                env,
                &format!(
                    "{name}: fmi3Instantiate: instantiation token {t:?} does not match this binary's {INSTANTIATION_TOKEN}"
                ),
            );
            return std::ptr::null_mut();
        }
    }
    let core = match Core::new() {
        Ok(c) => c,
        Err(e) => {
            log_early(log, env, &format!("{name}: fmi3Instantiate: {e}"));
            return std::ptr::null_mut();
        }
    };
    let i = Box::new(Instance {
        kind,
        mode: Mode::Instantiated,
        core,
        name,
        env,
        log,
        logging,
    });
    let p = Box::into_raw(i) as *mut c_void;
    register(p);
    p
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    inst: *mut c_void,
    logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with!(inst, |i| {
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
    instantiate(Kind::ModelExchange, name, token, logging_on, env, log)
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
        log_early(
            log,
            env,
            "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode is false)",
        );
        return std::ptr::null_mut();
    }
    instantiate(Kind::CoSimulation, name, token, logging_on, env, log)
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
    log_early(
        log,
        env,
        "fmi3InstantiateScheduledExecution: this FMU has no Scheduled Execution interface",
    );
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(inst: *mut c_void) {
    // A freed or unknown instance is not touched (a no-op, as for null).
    if unregister(inst) {
        drop(Box::from_raw(inst as *mut Instance));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    inst: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_defined: bool,
    _stop_time: f64,
) -> Status {
    with!(inst, |i| {
        i.require_mode("fmi3EnterInitializationMode", &[Mode::Instantiated])?;
        if !start_time.is_finite() {
            return Err(i.fail(
                "fmi3EnterInitializationMode",
                &format!("start time {start_time}: expected a finite number"),
            ));
        }
        i.core.time = start_time;
        i.mode = Mode::Initialization;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(inst: *mut c_void) -> Status {
    with!(inst, |i| {
        i.require_mode("fmi3ExitInitializationMode", &[Mode::Initialization])?;
        i.mode = match i.kind {
            Kind::ModelExchange => Mode::Event,
            Kind::CoSimulation => Mode::Step,
        };
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(inst: *mut c_void) -> Status {
    with!(inst, |i| {
        i.require_kind("fmi3EnterEventMode", Kind::ModelExchange)?;
        i.require_mode("fmi3EnterEventMode", &[Mode::Continuous, Mode::Event])?;
        i.mode = Mode::Event;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(inst: *mut c_void) -> Status {
    with!(inst, |i| {
        i.require_mode(
            "fmi3Terminate",
            &[Mode::Event, Mode::Continuous, Mode::Step],
        )?;
        i.mode = Mode::Terminated;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(inst: *mut c_void) -> Status {
    with!(inst, |i| {
        match Core::new() {
            Ok(c) => i.core = c,
            Err(e) => return Err(i.fail("fmi3Reset", &e)),
        }
        i.mode = Mode::Instantiated;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    inst: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *mut f64,
    n_values: usize,
) -> Status {
    with!(inst, |i| {
        const F: &str = "fmi3GetFloat64";
        if n_values != n_vrs {
            return Err(i.fail(
                F,
                &format!(
                    "{n_values} values for {n_vrs} value references: every variable is a scalar"
                ),
            ));
        }
        let Some(vrs) = slice(vrs, n_vrs) else {
            return Err(i.fail(F, "valueReferences is null"));
        };
        let Some(out) = slice_mut(values, n_values) else {
            return Err(i.fail(F, "values is null"));
        };
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = i.core.get(*vr).map_err(|e| i.fail(F, &e))?;
        }
        Ok(OK)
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
    with!(inst, |i| {
        const F: &str = "fmi3SetFloat64";
        if n_values != n_vrs {
            return Err(i.fail(
                F,
                &format!(
                    "{n_values} values for {n_vrs} value references: every variable is a scalar"
                ),
            ));
        }
        let Some(vrs) = slice(vrs, n_vrs) else {
            return Err(i.fail(F, "valueReferences is null"));
        };
        let Some(vals) = slice(values, n_values) else {
            return Err(i.fail(F, "values is null"));
        };
        let tunable_now = match i.kind {
            Kind::ModelExchange => Mode::Event,
            Kind::CoSimulation => Mode::Step,
        };
        for (vr, v) in vrs.iter().zip(vals) {
            let r = match var(*vr) {
                Some(Var::Param(p)) => {
                    i.require_mode(F, &[Mode::Instantiated, Mode::Initialization, tunable_now])?;
                    i.core.set_param(p, *v)
                }
                Some(Var::Input(k)) => {
                    i.require_mode(
                        F,
                        &[
                            Mode::Instantiated,
                            Mode::Initialization,
                            Mode::Event,
                            Mode::Continuous,
                            Mode::Step,
                        ],
                    )?;
                    i.core.set_input(k, *v)
                }
                Some(Var::State(k)) => {
                    i.require_mode(F, &[Mode::Instantiated, Mode::Initialization])?;
                    i.core.set_state(k, *v)
                }
                Some(Var::Time) => Err(
                    "value reference 0 is `time`, which is set by fmi3SetTime or the step"
                        .to_string(),
                ),
                Some(Var::Output(_)) | Some(Var::Der(_)) => Err(format!(
                    "value reference {vr} is calculated by the FMU and cannot be set"
                )),
                None => Err(unknown_vr(*vr)),
            };
            r.map_err(|e| i.fail(F, &e))?;
        }
        Ok(OK)
    })
}

/// Getters and setters of types this FMU has no variable of: zero references are fine,
/// any reference is an error.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $t:ty;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(inst: *mut c_void, vrs: *const u32, n_vrs: usize, _values: *mut $t, _n: usize) -> Status {
            with!(inst, |i| { no_variable(i, stringify!($get), vrs, n_vrs) })
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(inst: *mut c_void, vrs: *const u32, n_vrs: usize, _values: *const $t, _n: usize) -> Status {
            with!(inst, |i| { no_variable(i, stringify!($set), vrs, n_vrs) })
        }
    )*};
}

unsafe fn no_variable(i: &Instance, f: &str, vrs: *const u32, n: usize) -> Result<Status, Status> {
    if n == 0 {
        return Ok(OK);
    }
    let first = slice(vrs, n).and_then(|v| v.first().copied());
    Err(i.fail(
        f,
        &format!("value reference {first:?}: this FMU has only Float64 variables"),
    ))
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

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    inst: *mut c_void,
    vrs: *const u32,
    n: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n_values: usize,
) -> Status {
    with!(inst, |i| { no_variable(i, "fmi3GetBinary", vrs, n) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    inst: *mut c_void,
    vrs: *const u32,
    n: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n_values: usize,
) -> Status {
    with!(inst, |i| { no_variable(i, "fmi3SetBinary", vrs, n) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    inst: *mut c_void,
    vrs: *const u32,
    n: usize,
    _v: *mut bool,
) -> Status {
    with!(inst, |i| { no_variable(i, "fmi3GetClock", vrs, n) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    inst: *mut c_void,
    vrs: *const u32,
    n: usize,
    _v: *const bool,
) -> Status {
    with!(inst, |i| { no_variable(i, "fmi3SetClock", vrs, n) })
}

/// Functions of capabilities this FMU does not declare: an error and a message.
macro_rules! unsupported {
    ($($f:ident($($a:ident: $t:ty),*) $why:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(inst: *mut c_void $(, $a: $t)*) -> Status {
            $(let _ = $a;)*
            with!(inst, |i| { Err(i.fail(stringify!($f), $why)) })
        }
    )*};
}

unsupported! {
    fmi3GetNumberOfVariableDependencies(_vr: u32, _n: *mut usize) "variable dependencies are in modelDescription.xml";
    fmi3GetVariableDependencies(_d: u32, _e: *mut usize, _i: *mut u32, _ei: *mut usize, _k: *mut i32, _n: usize) "variable dependencies are in modelDescription.xml";
    fmi3GetFMUState(_s: *mut *mut c_void) "canGetAndSetFMUState is false";
    fmi3SetFMUState(_s: *mut c_void) "canGetAndSetFMUState is false";
    fmi3FreeFMUState(_s: *mut *mut c_void) "canGetAndSetFMUState is false";
    fmi3SerializedFMUStateSize(_s: *mut c_void, _n: *mut usize) "canSerializeFMUState is false";
    fmi3SerializeFMUState(_s: *mut c_void, _b: *mut u8, _n: usize) "canSerializeFMUState is false";
    fmi3DeserializeFMUState(_b: *const u8, _n: usize, _s: *mut *mut c_void) "canSerializeFMUState is false";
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
    with!(inst, |i| {
        const F: &str = "fmi3GetDirectionalDerivative";
        i.require_mode(
            F,
            &[
                Mode::Initialization,
                Mode::Event,
                Mode::Continuous,
                Mode::Step,
                Mode::Terminated,
            ],
        )?;
        let (Some(u), Some(k), Some(s), Some(o)) = (
            slice(unknowns, n_unknowns),
            slice(knowns, n_knowns),
            slice(seed, n_seed),
            slice_mut(sensitivity, n_sensitivity),
        ) else {
            return Err(i.fail(F, "a null array"));
        };
        i.core.directional(u, k, s, o).map_err(|e| i.fail(F, &e))?;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(inst: *mut c_void) -> Status {
    with!(inst, |i| {
        i.require_mode("fmi3EvaluateDiscreteStates", &[Mode::Event, Mode::Step])?;
        Ok(OK)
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
    with!(inst, |i| {
        i.require_mode("fmi3UpdateDiscreteStates", &[Mode::Event])?;
        for p in [
            discrete_states_need_update,
            terminate,
            nominals_changed,
            values_changed,
            next_event_time_defined,
        ] {
            if !p.is_null() {
                *p = false;
            }
        }
        if !next_event_time.is_null() {
            *next_event_time = 0.0;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(inst: *mut c_void) -> Status {
    with!(inst, |i| {
        i.require_kind("fmi3EnterContinuousTimeMode", Kind::ModelExchange)?;
        i.require_mode("fmi3EnterContinuousTimeMode", &[Mode::Event])?;
        i.mode = Mode::Continuous;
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
    with!(inst, |i| {
        i.require_kind("fmi3CompletedIntegratorStep", Kind::ModelExchange)?;
        i.require_mode("fmi3CompletedIntegratorStep", &[Mode::Continuous])?;
        for p in [enter_event_mode, terminate] {
            if !p.is_null() {
                *p = false;
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(inst: *mut c_void, time: f64) -> Status {
    with!(inst, |i| {
        i.require_kind("fmi3SetTime", Kind::ModelExchange)?;
        i.require_mode("fmi3SetTime", &[Mode::Event, Mode::Continuous])?;
        if !time.is_finite() {
            return Err(i.fail(
                "fmi3SetTime",
                &format!("time {time}: expected a finite number"),
            ));
        }
        i.core.time = time;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(
    inst: *mut c_void,
    x: *const f64,
    n: usize,
) -> Status {
    with!(inst, |i| {
        const F: &str = "fmi3SetContinuousStates";
        i.require_kind(F, Kind::ModelExchange)?;
        i.require_mode(F, &[Mode::Continuous])?;
        let Some(x) = slice(x, n) else {
            return Err(i.fail(F, "continuousStates is null"));
        };
        i.core.set_states(x).map_err(|e| i.fail(F, &e))?;
        Ok(OK)
    })
}

/// Copies a state-sized vector into a C array of `n` values.
unsafe fn write_states(
    i: &Instance,
    f: &str,
    v: &[f64],
    out: *mut f64,
    n: usize,
) -> Result<Status, Status> {
    if n != v.len() {
        return Err(i.fail(
            f,
            &format!(
                "{n} values asked for: this model has {} continuous states",
                v.len()
            ),
        ));
    }
    let Some(out) = slice_mut(out, n) else {
        return Err(i.fail(f, "the array is null"));
    };
    for (o, x) in out.iter_mut().zip(v) {
        *o = *x;
    }
    Ok(OK)
}

const STATE_MODES: &[Mode] = &[
    Mode::Initialization,
    Mode::Event,
    Mode::Continuous,
    Mode::Terminated,
];

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    inst: *mut c_void,
    out: *mut f64,
    n: usize,
) -> Status {
    with!(inst, |i| {
        const F: &str = "fmi3GetContinuousStateDerivatives";
        i.require_kind(F, Kind::ModelExchange)?;
        i.require_mode(F, STATE_MODES)?;
        let d = i.core.derivatives().map_err(|e| i.fail(F, &e))?;
        write_states(i, F, &d, out, n)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(
    inst: *mut c_void,
    out: *mut f64,
    n: usize,
) -> Status {
    with!(inst, |i| {
        const F: &str = "fmi3GetContinuousStates";
        i.require_kind(F, Kind::ModelExchange)?;
        i.require_mode(F, STATE_MODES)?;
        let x = i.core.states().map_err(|e| i.fail(F, &e))?;
        write_states(i, F, &x, out, n)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    inst: *mut c_void,
    out: *mut f64,
    n: usize,
) -> Status {
    with!(inst, |i| {
        const F: &str = "fmi3GetNominalsOfContinuousStates";
        i.require_kind(F, Kind::ModelExchange)?;
        write_states(i, F, &[1.0; STATES], out, n)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    inst: *mut c_void,
    _out: *mut f64,
    n: usize,
) -> Status {
    with!(inst, |i| {
        if n != 0 {
            return Err(i.fail(
                "fmi3GetEventIndicators",
                &format!("{n} event indicators asked for: this model has none"),
            ));
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
    inst: *mut c_void,
    n: *mut usize,
) -> Status {
    with!(inst, |i| {
        if n.is_null() {
            return Err(i.fail("fmi3GetNumberOfEventIndicators", "the pointer is null"));
        }
        *n = 0;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
    inst: *mut c_void,
    n: *mut usize,
) -> Status {
    with!(inst, |i| {
        if n.is_null() {
            return Err(i.fail("fmi3GetNumberOfContinuousStates", "the pointer is null"));
        }
        *n = STATES;
        Ok(OK)
    })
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
    with!(inst, |i| {
        const F: &str = "fmi3DoStep";
        i.require_kind(F, Kind::CoSimulation)?;
        i.require_mode(F, &[Mode::Step])?;
        for p in [event_handling_needed, terminate, early_return] {
            if !p.is_null() {
                *p = false;
            }
        }
        let t = i.core.time;
        if !(current.is_finite() && (current - t).abs() <= 1e-9 * (1.0 + t.abs())) {
            return Err(i.fail(
                F,
                &format!("currentCommunicationPoint {current}: expected the FMU's time {t}"),
            ));
        }
        i.core.time = current;
        i.core.step(step).map_err(|e| i.fail(F, &e))?;
        if !last_successful_time.is_null() {
            *last_successful_time = i.core.time;
        }
        Ok(OK)
    })
}
