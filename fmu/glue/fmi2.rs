// ---- fmi2.rs: the FMI 2.0 functions (Model Exchange and Co-Simulation) ----

use std::ffi::{c_char, c_int, c_void};

type Status = c_int;
const OK: Status = 0;
const ERROR: Status = 3;
type Boolean = c_int;

/// `fmi2CallbackLogger`, a C variadic function: every message goes through `"%s"`.
type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: Boolean,
    terminate_simulation: Boolean,
    nominals_of_continuous_states_changed: Boolean,
    values_of_continuous_states_changed: Boolean,
    next_event_time_defined: Boolean,
    next_event_time: f64,
}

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
    name: std::ffi::CString,
    env: *mut c_void,
    log: Option<Logger>,
    logging: bool,
}

unsafe fn log_to(
    log: Option<Logger>,
    env: *mut c_void,
    name: *const c_char,
    status: Status,
    category: &str,
    message: &str,
) {
    if let Some(f) = log {
        let c = cstring(category);
        let m = cstring(message);
        f(env, name, status, c.as_ptr(), c"%s".as_ptr(), m.as_ptr());
    }
}

impl Instance {
    fn log(&self, status: Status, category: &str, message: &str) {
        if status >= ERROR || self.logging {
            // SAFETY: the callback and environment are the importer's, given at instantiation.
            unsafe {
                log_to(
                    self.log,
                    self.env,
                    self.name.as_ptr(),
                    status,
                    category,
                    message,
                )
            }
        }
    }

    fn fail(&self, f: &str, message: &str) -> Status {
        self.log(ERROR, "logStatusError", &format!("{f}: {message}"));
        ERROR
    }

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
/// A non-null `p` must come from `fmi2Instantiate` (the FMI standard's rule).
unsafe fn instance<'a>(p: *mut c_void) -> Option<&'a mut Instance> {
    if is_live(p) {
        Some(&mut *(p as *mut Instance))
    } else {
        None
    }
}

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

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: Boolean,
    _n: usize,
    _cat: *const *const c_char,
) -> Status {
    with!(c, |i| {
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
    let (log, env) = ((*functions).logger, (*functions).component_environment);
    let name_c = cstring(&rust_str(name).unwrap_or_else(|| MODEL_IDENTIFIER.to_string()));
    let fail = |m: &str| {
        log_to(
            log,
            env,
            name_c.as_ptr(),
            ERROR,
            "logStatusError",
            &format!("fmi2Instantiate: {m}"),
        );
        std::ptr::null_mut()
    };
    let kind = match fmu_type {
        0 => Kind::ModelExchange,
        1 => Kind::CoSimulation,
        t => {
            return fail(&format!(
                "fmuType {t}: expected 0 (Model Exchange) or 1 (Co-Simulation)"
            ))
        }
    };
    match rust_str(guid) {
        Some(g) if g == INSTANTIATION_TOKEN => {}
        g => {
            return fail(&format!(
                "GUID {g:?} does not match this binary's {INSTANTIATION_TOKEN}"
            ))
        }
    }
    let core = match Core::new() {
        Ok(c) => c,
        Err(e) => return fail(&e),
    };
    let i = Box::new(Instance {
        kind,
        mode: Mode::Instantiated,
        core,
        name: name_c.clone(),
        env,
        log,
        logging: logging_on != 0,
    });
    let p = Box::into_raw(i) as *mut c_void;
    register(p);
    p
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    // A freed or unknown instance is not touched (a no-op, as for null).
    if unregister(c) {
        drop(Box::from_raw(c as *mut Instance));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_defined: Boolean,
    _stop_time: f64,
) -> Status {
    with!(c, |i| {
        i.require_mode("fmi2SetupExperiment", &[Mode::Instantiated])?;
        if !start_time.is_finite() {
            return Err(i.fail(
                "fmi2SetupExperiment",
                &format!("start time {start_time}: expected a finite number"),
            ));
        }
        i.core.time = start_time;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with!(c, |i| {
        i.require_mode("fmi2EnterInitializationMode", &[Mode::Instantiated])?;
        i.mode = Mode::Initialization;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with!(c, |i| {
        i.require_mode("fmi2ExitInitializationMode", &[Mode::Initialization])?;
        i.mode = match i.kind {
            Kind::ModelExchange => Mode::Event,
            Kind::CoSimulation => Mode::Step,
        };
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with!(c, |i| {
        i.require_mode(
            "fmi2Terminate",
            &[Mode::Event, Mode::Continuous, Mode::Step],
        )?;
        i.mode = Mode::Terminated;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with!(c, |i| {
        match Core::new() {
            Ok(core) => i.core = core,
            Err(e) => return Err(i.fail("fmi2Reset", &e)),
        }
        i.mode = Mode::Instantiated;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *mut f64,
) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2GetReal";
        let (Some(vrs), Some(out)) = (slice(vrs, n), slice_mut(values, n)) else {
            return Err(i.fail(F, "a null array"));
        };
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = i.core.get(*vr).map_err(|e| i.fail(F, &e))?;
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *const f64,
) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2SetReal";
        let (Some(vrs), Some(vals)) = (slice(vrs, n), slice(values, n)) else {
            return Err(i.fail(F, "a null array"));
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
                    "value reference 0 is `time`, which is set by fmi2SetTime or the step"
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

unsafe fn no_variable(i: &Instance, f: &str, vrs: *const u32, n: usize) -> Result<Status, Status> {
    if n == 0 {
        return Ok(OK);
    }
    let first = slice(vrs, n).and_then(|v| v.first().copied());
    Err(i.fail(
        f,
        &format!("value reference {first:?}: this FMU has only Real variables"),
    ))
}

macro_rules! no_variables {
    ($($get:ident, $set:ident, $t:ty;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: *mut c_void, vrs: *const u32, n: usize, _values: *mut $t) -> Status {
            with!(c, |i| { no_variable(i, stringify!($get), vrs, n) })
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: *mut c_void, vrs: *const u32, n: usize, _values: *const $t) -> Status {
            with!(c, |i| { no_variable(i, stringify!($set), vrs, n) })
        }
    )*};
}

no_variables! {
    fmi2GetInteger, fmi2SetInteger, c_int;
    fmi2GetBoolean, fmi2SetBoolean, Boolean;
    fmi2GetString, fmi2SetString, *const c_char;
}

macro_rules! unsupported {
    ($($f:ident($($a:ident: $t:ty),*) $why:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(c: *mut c_void $(, $a: $t)*) -> Status {
            $(let _ = $a;)*
            with!(c, |i| { Err(i.fail(stringify!($f), $why)) })
        }
    )*};
}

unsupported! {
    fmi2GetFMUstate(_s: *mut *mut c_void) "canGetAndSetFMUstate is false";
    fmi2SetFMUstate(_s: *mut c_void) "canGetAndSetFMUstate is false";
    fmi2FreeFMUstate(_s: *mut *mut c_void) "canGetAndSetFMUstate is false";
    fmi2SerializedFMUstateSize(_s: *mut c_void, _n: *mut usize) "canSerializeFMUstate is false";
    fmi2SerializeFMUstate(_s: *mut c_void, _b: *mut u8, _n: usize) "canSerializeFMUstate is false";
    fmi2DeSerializeFMUstate(_b: *const u8, _n: usize, _s: *mut *mut c_void) "canSerializeFMUstate is false";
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
    with!(c, |i| {
        if kind != 2 || value.is_null() {
            return Err(i.fail(
                "fmi2GetRealStatus",
                &format!("status kind {kind}: only fmi2LastSuccessfulTime (2) is a real status"),
            ));
        }
        *value = i.core.time;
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
    with!(c, |i| {
        if kind != 3 || value.is_null() {
            return Err(i.fail(
                "fmi2GetBooleanStatus",
                &format!("status kind {kind}: only fmi2Terminated (3) is a boolean status"),
            ));
        }
        *value = 0;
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
    with!(c, |i| {
        const F: &str = "fmi2GetDirectionalDerivative";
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
            slice(dv_known, n_knowns),
            slice_mut(dv_unknown, n_unknowns),
        ) else {
            return Err(i.fail(F, "a null array"));
        };
        i.core.directional(u, k, s, o).map_err(|e| i.fail(F, &e))?;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Status {
    with!(c, |i| {
        i.require_kind("fmi2EnterEventMode", Kind::ModelExchange)?;
        i.require_mode("fmi2EnterEventMode", &[Mode::Event, Mode::Continuous])?;
        i.mode = Mode::Event;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Status {
    with!(c, |i| {
        i.require_kind("fmi2NewDiscreteStates", Kind::ModelExchange)?;
        i.require_mode("fmi2NewDiscreteStates", &[Mode::Event])?;
        if info.is_null() {
            return Err(i.fail("fmi2NewDiscreteStates", "eventInfo is null"));
        }
        *info = EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_of_continuous_states_changed: 0,
            values_of_continuous_states_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Status {
    with!(c, |i| {
        i.require_kind("fmi2EnterContinuousTimeMode", Kind::ModelExchange)?;
        i.require_mode("fmi2EnterContinuousTimeMode", &[Mode::Event])?;
        i.mode = Mode::Continuous;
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
    with!(c, |i| {
        i.require_kind("fmi2CompletedIntegratorStep", Kind::ModelExchange)?;
        i.require_mode("fmi2CompletedIntegratorStep", &[Mode::Continuous])?;
        for p in [enter_event_mode, terminate] {
            if !p.is_null() {
                *p = 0;
            }
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, time: f64) -> Status {
    with!(c, |i| {
        i.require_kind("fmi2SetTime", Kind::ModelExchange)?;
        i.require_mode("fmi2SetTime", &[Mode::Event, Mode::Continuous])?;
        if !time.is_finite() {
            return Err(i.fail(
                "fmi2SetTime",
                &format!("time {time}: expected a finite number"),
            ));
        }
        i.core.time = time;
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(
    c: *mut c_void,
    x: *const f64,
    n: usize,
) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2SetContinuousStates";
        i.require_kind(F, Kind::ModelExchange)?;
        i.require_mode(F, &[Mode::Continuous])?;
        let Some(x) = slice(x, n) else {
            return Err(i.fail(F, "x is null"));
        };
        i.core.set_states(x).map_err(|e| i.fail(F, &e))?;
        Ok(OK)
    })
}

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
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, out: *mut f64, n: usize) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2GetDerivatives";
        i.require_kind(F, Kind::ModelExchange)?;
        i.require_mode(F, STATE_MODES)?;
        let d = i.core.derivatives().map_err(|e| i.fail(F, &e))?;
        write_states(i, F, &d, out, n)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(
    c: *mut c_void,
    out: *mut f64,
    n: usize,
) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2GetContinuousStates";
        i.require_kind(F, Kind::ModelExchange)?;
        i.require_mode(F, STATE_MODES)?;
        let x = i.core.states().map_err(|e| i.fail(F, &e))?;
        write_states(i, F, &x, out, n)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: *mut c_void,
    out: *mut f64,
    n: usize,
) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        i.require_kind(F, Kind::ModelExchange)?;
        write_states(i, F, &[1.0; STATES], out, n)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(
    c: *mut c_void,
    _out: *mut f64,
    n: usize,
) -> Status {
    with!(c, |i| {
        if n != 0 {
            return Err(i.fail(
                "fmi2GetEventIndicators",
                &format!("{n} event indicators asked for: this model has none"),
            ));
        }
        Ok(OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current: f64,
    step: f64,
    _no_set_prior: Boolean,
) -> Status {
    with!(c, |i| {
        const F: &str = "fmi2DoStep";
        i.require_kind(F, Kind::CoSimulation)?;
        i.require_mode(F, &[Mode::Step])?;
        let t = i.core.time;
        if !(current.is_finite() && (current - t).abs() <= 1e-9 * (1.0 + t.abs())) {
            return Err(i.fail(
                F,
                &format!("currentCommunicationPoint {current}: expected the FMU's time {t}"),
            ));
        }
        i.core.time = current;
        i.core.step(step).map_err(|e| i.fail(F, &e))?;
        Ok(OK)
    })
}
