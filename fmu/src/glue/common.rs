//! The FMI-independent part of the glue, written once for both FMI versions: the model
//! behind the value references, its parameters, inputs and states, the zero-order-hold
//! step cache, every variable's get and set, the instance's modes and the calls allowed in
//! each, status and logging, and the registry of live instances. `fmi3` and `fmi2` only
//! translate their C signatures to these functions.
//!
//! The model-specific parts come from two sibling modules: `crate::model` (the emitted
//! `f64` module) and `crate::constants` (the FMU's constants, written by `sprung fmu`).

use std::ffi::{c_char, c_void};
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::constants::{
    discretize, switches, Disc, INPUT_NAMES_HELD, INSTANTIATION_TOKEN, MODEL_IDENTIFIER, NONLINEAR,
    RATE_COLUMN, SWITCHES, W,
};
use crate::model::{
    Model, Params, INPUTS, OUTPUTS, OUTPUT_NAMES, PARAMETERS, PARAMETER_NAMES, ROADS, ROAD_RATES,
    STATES, STATE_NAMES,
};

/// A state vector (the held state `x~ = x - B_v y` when the model has road velocities).
pub type State = [f64; STATES];
/// The FMU's inputs: road displacements, then actuator forces.
pub type Held = [f64; W];

/// Value reference of `time`.
pub const VR_TIME: u32 = 0;
/// First value reference of the parameters (in `PARAMETER_NAMES` order).
pub const VR_PARAM: u32 = 1;
/// First value reference of the inputs.
pub const VR_INPUT: u32 = VR_PARAM + PARAMETERS as u32;
/// First value reference of the outputs.
pub const VR_OUTPUT: u32 = VR_INPUT + W as u32;
/// First value reference of the continuous states.
pub const VR_STATE: u32 = VR_OUTPUT + OUTPUTS as u32;
/// First value reference of the state derivatives.
pub const VR_DER: u32 = VR_STATE + STATES as u32;
/// First value reference of the road velocities (inputs).
pub const VR_RATE: u32 = VR_DER + STATES as u32;
/// First value reference of the switching functions (event indicators).
pub const VR_SWITCH: u32 = VR_RATE + ROAD_RATES as u32;
/// One past the last value reference.
pub const VR_END: u32 = VR_SWITCH + SWITCHES as u32;

/// The road velocities, in `RATE_COLUMN`'s order (the columns of `B` after the roads).
pub type Rates = [f64; ROAD_RATES];

/// The longest Co-Simulation substep of a nonlinear model, s: RK4 of this length errs by
/// about `(w h)^4 / 120` per unit time at a frequency `w` (the bisection on the switching
/// functions keeps each substep on one branch).
pub const SUBSTEP: f64 = 1e-4;

/// The longest Co-Simulation step of a nonlinear model, s (ten million substeps), so that
/// no call runs for hours.
pub const LONGEST_STEP: f64 = 1e3;

/// What a value reference names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    Time,
    Param(usize),
    Input(usize),
    Output(usize),
    State(usize),
    Der(usize),
    Rate(usize),
    Switch(usize),
}

/// The variable of a value reference, `None` for one this FMU does not have.
pub fn var(vr: u32) -> Option<Var> {
    let i = |base: u32| vr.saturating_sub(base) as usize;
    if vr == VR_TIME {
        Some(Var::Time)
    } else if vr < VR_INPUT {
        Some(Var::Param(i(VR_PARAM)))
    } else if vr < VR_OUTPUT {
        Some(Var::Input(i(VR_INPUT)))
    } else if vr < VR_STATE {
        Some(Var::Output(i(VR_OUTPUT)))
    } else if vr < VR_DER {
        Some(Var::State(i(VR_STATE)))
    } else if vr < VR_RATE {
        Some(Var::Der(i(VR_DER)))
    } else if vr < VR_SWITCH {
        Some(Var::Rate(i(VR_RATE)))
    } else if vr < VR_END {
        Some(Var::Switch(i(VR_SWITCH)))
    } else {
        None
    }
}

/// The message for a value reference this FMU does not have.
pub fn unknown_vr(vr: u32) -> String {
    format!(
        "value reference {vr} does not exist: this FMU has value references 0 to {}",
        VR_END - 1
    )
}

/// Per road, the column of `B` on its velocity (zeros for a road no damper touches).
fn rate_columns(m: &Model) -> [State; ROADS] {
    let b = m.input_matrix();
    let mut bv = [[0.0; STATES]; ROADS];
    for (col, rate) in bv.iter_mut().zip(RATE_COLUMN.iter()) {
        if let Some(c) = rate.and_then(|c| b.get(c)) {
            *col = *c;
        }
    }
    bv
}

/// `Ok(v)` when every value is finite, else the message naming the first that is not
/// (`what` and its name): never a NaN or an infinity with an OK status.
fn finite<const N: usize>(v: [f64; N], what: &str, names: &[&str]) -> Result<[f64; N], String> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(v),
        Some(i) => Err(format!(
            "the {what} `{}` is {}: the model overflows at this state, input and parameters (a parameter too large, a state or input too large, or an unstable run that has diverged)",
            names.get(i).copied().unwrap_or("?"),
            v.get(i).copied().unwrap_or(f64::NAN)
        )),
    }
}

/// The model's state and inputs, with its discretisation cached (a snapshot of it is an
/// FMU state).
#[derive(Clone)]
pub struct Core {
    params: Params,
    model: Model,
    bv: [State; ROADS],
    x: State,
    w: Held,
    v: Rates,
    /// The time, s.
    pub time: f64,
    /// The last discretisation, for the communication step it was made for.
    disc: Option<Disc>,
}

impl Core {
    /// The model at its default parameters, at rest.
    pub fn new() -> Result<Core, String> {
        let params = Params::DEFAULT;
        let model = Model::new(&params).map_err(|e| format!("the default parameters: {e}"))?;
        Ok(Core {
            params,
            bv: rate_columns(&model),
            model,
            x: [0.0; STATES],
            w: [0.0; W],
            v: [0.0; ROAD_RATES],
            time: 0.0,
            disc: None,
        })
    }

    /// Sets base parameter `i`; the model is rebuilt at once, so a value that does not give
    /// a usable model is refused and the previous value kept. The physical state is kept.
    pub fn set_param(&mut self, i: usize, v: f64) -> Result<(), String> {
        let name = PARAMETER_NAMES.get(i).copied().unwrap_or("?");
        if !v.is_finite() {
            return Err(format!(
                "parameter `{name}` = {v}: expected a finite number"
            ));
        }
        let mut p = self.params;
        p.set(name, v)
            .map_err(|e| format!("parameter `{name}`: {e}"))?;
        let m = Model::new(&p).map_err(|e| format!("parameter `{name}` = {v}: {e}"))?;
        // The physical state `x~ + B_v y` is kept: a damping changed mid-run moves no
        // velocity (the held state follows the new `B_v`).
        let physical = self.physical_of(&self.x, &self.w);
        self.params = p;
        self.bv = rate_columns(&m);
        self.model = m;
        self.disc = None;
        self.x = self.held_of(&physical, &self.w);
        Ok(())
    }

    pub fn set_input(&mut self, i: usize, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!(
                "input `{}` = {v}: expected a finite number",
                input_name(i)
            ));
        }
        match self.w.get_mut(i) {
            Some(s) => *s = v,
            None => return Err(format!("input {i} does not exist")),
        }
        Ok(())
    }

    pub fn set_rate(&mut self, i: usize, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("road velocity {i} = {v}: expected a finite number"));
        }
        match self.v.get_mut(i) {
            Some(s) => *s = v,
            None => return Err(format!("road velocity {i} does not exist")),
        }
        Ok(())
    }

    pub fn set_state(&mut self, i: usize, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("state {i} = {v}: expected a finite number"));
        }
        match self.x.get_mut(i) {
            Some(s) => *s = v,
            None => return Err(format!("state {i} does not exist")),
        }
        Ok(())
    }

    pub fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        if x.len() != STATES {
            return Err(format!("{} states given: this model has {STATES}", x.len()));
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err("a state is not a finite number".to_string());
        }
        for (s, v) in self.x.iter_mut().zip(x) {
            *s = *v;
        }
        Ok(())
    }

    /// The full input `u` of the inputs `w` and the road velocities `v`.
    fn full_input_of(w: &Held, v: &Rates) -> [f64; INPUTS] {
        let mut u = [0.0; INPUTS];
        for (i, wi) in w.iter().enumerate() {
            // Roads keep their place; actuators come after the road velocities.
            let j = if i < ROADS {
                Some(i)
            } else {
                i.checked_add(ROAD_RATES)
            };
            if let Some(s) = j.and_then(|j| u.get_mut(j)) {
                *s = *wi;
            }
        }
        for (k, vk) in v.iter().enumerate() {
            if let Some(s) = k.checked_add(ROADS).and_then(|j| u.get_mut(j)) {
                *s = *vk;
            }
        }
        u
    }

    /// The physical state `x = x~ + B_v y`.
    fn physical_of(&self, x: &State, w: &Held) -> State {
        let mut out = *x;
        for (col, y) in self.bv.iter().zip(w.iter()) {
            for (o, b) in out.iter_mut().zip(col) {
                *o += b * y;
            }
        }
        out
    }

    /// The held state `x~ = x - B_v y` of a physical state.
    fn held_of(&self, x: &State, w: &Held) -> State {
        let mut out = *x;
        for (col, y) in self.bv.iter().zip(w.iter()) {
            for (o, b) in out.iter_mut().zip(col) {
                *o -= b * y;
            }
        }
        out
    }

    /// The held derivative `x~' = x' - B_v y'`: for a linear model `A x~ + (B_y + A B_v) y
    /// + B_f f` (the emitted derivative of the physical state with `y' = 0`, which it does
    /// not read), for a nonlinear one the emitted derivative at the road velocities `v`
    /// (its laws read them) minus `B_v v`.
    fn derivative_at(&self, x: &State, w: &Held, v: &Rates) -> State {
        let v = if NONLINEAR { *v } else { [0.0; ROAD_RATES] };
        let mut d = self
            .model
            .derivative(&self.physical_of(x, w), &Core::full_input_of(w, &v));
        for (col, rate) in self.bv.iter().zip(RATE_COLUMN.iter()) {
            let Some(vk) = rate
                .and_then(|c| c.checked_sub(ROADS))
                .and_then(|k| v.get(k))
            else {
                continue;
            };
            for (o, b) in d.iter_mut().zip(col) {
                *o -= b * vk;
            }
        }
        d
    }

    /// The outputs of the physical state, the road velocities included.
    fn outputs_at(&self, x: &State, w: &Held, v: &Rates) -> [f64; OUTPUTS] {
        self.model
            .outputs(&self.physical_of(x, w), &Core::full_input_of(w, v))
    }

    /// The switching functions at the physical state.
    fn switches_at(&self, x: &State, w: &Held, v: &Rates) -> [f64; SWITCHES] {
        switches(
            &self.model,
            &self.physical_of(x, w),
            &Core::full_input_of(w, v),
        )
    }

    /// The state derivative at the current state and inputs, every entry finite.
    pub fn derivatives(&self) -> Result<State, String> {
        finite(
            self.derivative_at(&self.x, &self.w, &self.v),
            "derivative of state",
            STATE_NAMES,
        )
    }

    /// The outputs at the current state and inputs, every entry finite.
    pub fn outputs(&self) -> Result<[f64; OUTPUTS], String> {
        finite(
            self.outputs_at(&self.x, &self.w, &self.v),
            "output",
            OUTPUT_NAMES,
        )
    }

    /// The switching functions (event indicators) at the current state and inputs, every
    /// entry finite.
    pub fn switches(&self) -> Result<[f64; SWITCHES], String> {
        finite(
            self.switches_at(&self.x, &self.w, &self.v),
            "event indicator",
            &[],
        )
    }

    /// The (held) state, every entry finite.
    pub fn states(&self) -> Result<State, String> {
        finite(self.x, "state", STATE_NAMES)
    }

    pub fn get(&self, vr: u32) -> Result<f64, String> {
        let missing = || unknown_vr(vr);
        match var(vr) {
            Some(Var::Time) => Ok(self.time),
            Some(Var::Param(i)) => self.params.to_array().get(i).copied().ok_or_else(missing),
            Some(Var::Input(i)) => self.w.get(i).copied().ok_or_else(missing),
            Some(Var::Output(i)) => self.outputs()?.get(i).copied().ok_or_else(missing),
            Some(Var::State(i)) => self.states()?.get(i).copied().ok_or_else(missing),
            Some(Var::Der(i)) => self.derivatives()?.get(i).copied().ok_or_else(missing),
            Some(Var::Rate(i)) => self.v.get(i).copied().ok_or_else(missing),
            Some(Var::Switch(i)) => self.switches()?.get(i).copied().ok_or_else(missing),
            None => Err(missing()),
        }
    }

    /// The serialised form of this snapshot: the instantiation token, then the time, the
    /// parameters, the (held) state, the inputs and the road velocities as little-endian
    /// `f64`s.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = INSTANTIATION_TOKEN.as_bytes().to_vec();
        let values = std::iter::once(self.time)
            .chain(self.params.to_array())
            .chain(self.x)
            .chain(self.w)
            .chain(self.v);
        for v in values {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// A snapshot from [`Core::to_bytes`]; refused when the bytes are not one of this
    /// FMU's (length, token), a value is not finite, or the parameters do not give a model.
    pub fn from_bytes(b: &[u8]) -> Result<Core, String> {
        let token = INSTANTIATION_TOKEN.as_bytes();
        let n = 1 + PARAMETERS + STATES + W + ROAD_RATES;
        let want = n.checked_mul(8).and_then(|k| k.checked_add(token.len()));
        if Some(b.len()) != want || !b.starts_with(token) {
            return Err(format!(
                "{} bytes that are not a serialised state of this FMU (expected {want:?} bytes starting with its instantiation token)",
                b.len()
            ));
        }
        let mut values = b
            .get(token.len()..)
            .unwrap_or_default()
            .chunks_exact(8)
            .map(|c| {
                let mut a = [0u8; 8];
                a.copy_from_slice(c);
                f64::from_le_bytes(a)
            });
        if values.clone().any(|v| !v.is_finite()) {
            return Err("a value of the serialised state is not finite".to_string());
        }
        let mut next = || values.next().unwrap_or(f64::NAN);
        let time = next();
        let mut p = [0.0; PARAMETERS];
        let mut x = [0.0; STATES];
        let mut w = [0.0; W];
        let mut v = [0.0; ROAD_RATES];
        for slot in p
            .iter_mut()
            .chain(x.iter_mut())
            .chain(w.iter_mut())
            .chain(v.iter_mut())
        {
            *slot = next();
        }
        let params = Params::from_array(p);
        let model = Model::new(&params).map_err(|e| format!("the serialised parameters: {e}"))?;
        Ok(Core {
            params,
            bv: rate_columns(&model),
            model,
            x,
            w,
            v,
            time,
            disc: None,
        })
    }

    /// One exact zero-order-hold step of `h` seconds, the inputs held; the discretisation
    /// is made again only when `h` (or a parameter) changed since the last step.
    pub fn step(&mut self, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communication step size {h}: expected a finite positive number of seconds"
            ));
        }
        if NONLINEAR {
            if h > LONGEST_STEP {
                return Err(format!(
                    "communication step size {h} s: a nonlinear model is integrated in substeps of at most {SUBSTEP} s; expected at most {LONGEST_STEP} s"
                ));
            }
            self.x = finite(self.integrate(h), "state", STATE_NAMES)
                .map_err(|e| format!("step of {h} s: {e}"))?;
            self.time += h;
            return Ok(());
        }
        let d = match self.disc {
            Some(d) if d.dt == h => d,
            _ => {
                let d = discretize(&self.model, h).map_err(|e| format!("step size {h}: {e}"))?;
                self.disc = Some(d);
                d
            }
        };
        // A state that overflows is refused and the step not taken.
        self.x = finite(d.step(&self.x, &self.w), "state", STATE_NAMES)
            .map_err(|e| format!("step of {h} s: {e}"))?;
        self.time += h;
        Ok(())
    }

    /// One RK4 step of `dt` of the held state, the inputs held.
    fn rk4(&self, x: &State, dt: f64) -> State {
        let f = |x: &State| self.derivative_at(x, &self.w, &self.v);
        let along = |k: &State, a: f64| {
            let mut y = *x;
            for (y, k) in y.iter_mut().zip(k) {
                *y += a * k;
            }
            y
        };
        let k1 = f(x);
        let k2 = f(&along(&k1, 0.5 * dt));
        let k3 = f(&along(&k2, 0.5 * dt));
        let k4 = f(&along(&k3, dt));
        let mut y = *x;
        for ((((y, a), b), c), d) in y.iter_mut().zip(&k1).zip(&k2).zip(&k3).zip(&k4) {
            *y += dt / 6.0 * (a + 2.0 * (b + c) + d);
        }
        y
    }

    /// The sides of the switching functions at `x` (`true` where positive).
    fn sides(&self, x: &State) -> [bool; SWITCHES] {
        self.switches_at(x, &self.w, &self.v).map(|g| g > 0.0)
    }

    /// The nonlinear model integrated over `h` seconds, the inputs held: RK4 substeps of at
    /// most [`SUBSTEP`], each ended early where a switching function changes sign (located
    /// by bisection to 1e-13 s), so that every RK4 step lies on one branch of every law and
    /// keeps its fourth order.
    fn integrate(&self, h: f64) -> State {
        let mut x = self.x;
        let mut left = h;
        // A bound on the located events of one step (chattering at a kink): past it, the
        // substeps go on without locating.
        let mut events = 0u32;
        while left > 0.0 {
            let dt = left.min(SUBSTEP);
            let side = self.sides(&x);
            let mut y = self.rk4(&x, dt);
            let mut taken = dt;
            if events < 10_000 && self.sides(&y) != side {
                events = events.saturating_add(1);
                let (mut lo, mut hi) = (0.0, dt);
                while hi - lo > 1e-13 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if self.sides(&self.rk4(&x, mid)) == side {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                taken = hi;
                y = self.rk4(&x, hi);
            }
            if !y.iter().all(|v| v.is_finite()) {
                return y;
            }
            x = y;
            left = if taken >= left { 0.0 } else { left - taken };
        }
        x
    }

    /// Directional derivatives of outputs and state derivatives with respect to states and
    /// inputs: the maps are linear, so the derivative along `seed` is the map at `seed`.
    /// A nonlinear model has none (`providesDirectionalDerivatives` is false): its maps are
    /// not linear, and the linearisation at equilibrium is not their derivative elsewhere.
    pub fn directional(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        if seed.len() != knowns.len() || out.len() != unknowns.len() {
            return Err(format!(
                "{} seeds for {} knowns and {} sensitivities for {} unknowns: expected equal counts",
                seed.len(),
                knowns.len(),
                out.len(),
                unknowns.len()
            ));
        }
        if NONLINEAR {
            return Err("providesDirectionalDerivatives is false: the model is nonlinear (its laws have kinks), so its derivatives are not the linearisation's".to_string());
        }
        let mut x = [0.0; STATES];
        let mut w = [0.0; W];
        let mut v = [0.0; ROAD_RATES];
        for (vr, s) in knowns.iter().zip(seed) {
            let slot = match var(*vr) {
                Some(Var::State(i)) => x.get_mut(i),
                Some(Var::Input(i)) => w.get_mut(i),
                Some(Var::Rate(i)) => v.get_mut(i),
                Some(_) => {
                    return Err(format!(
                        "known value reference {vr}: expected a continuous state or an input"
                    ))
                }
                None => return Err(unknown_vr(*vr)),
            };
            if let Some(v) = slot {
                *v += s;
            }
        }
        let der = self.derivative_at(&x, &w, &v);
        let y = self.outputs_at(&x, &w, &v);
        for (vr, o) in unknowns.iter().zip(out.iter_mut()) {
            let v = match var(*vr) {
                Some(Var::Der(i)) => der.get(i).copied(),
                Some(Var::Output(i)) => y.get(i).copied(),
                Some(_) => {
                    return Err(format!(
                        "unknown value reference {vr}: expected an output or a state derivative"
                    ))
                }
                None => return Err(unknown_vr(*vr)),
            };
            let v = v.ok_or_else(|| unknown_vr(*vr))?;
            if !v.is_finite() {
                return Err(format!(
                    "the directional derivative of value reference {vr} is {v}: the seed or a parameter is too large"
                ));
            }
            *o = v;
        }
        Ok(())
    }
}

/// The name of input `i`.
fn input_name(i: usize) -> &'static str {
    INPUT_NAMES_HELD.get(i).copied().unwrap_or("?")
}

/// A slice from a C array; `None` for a null pointer with a non-zero length.
///
/// # Safety
/// A non-null `p` must point to `n` valid values, as the FMI standard requires of the caller.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || !fits::<T>(n) {
        None
    } else {
        // SAFETY: `p` is not null and points to `n` values (the caller's promise).
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Whether `n` values of `T` fit in a slice (at most `isize::MAX` bytes).
fn fits<T>(n: usize) -> bool {
    n.checked_mul(std::mem::size_of::<T>().max(1))
        .is_some_and(|b| b <= isize::MAX as usize)
}

/// A mutable slice from a C array; `None` for a null pointer with a non-zero length.
///
/// # Safety
/// As [`slice()`], and the values must not be aliased during the call.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || !fits::<T>(n) {
        None
    } else {
        // SAFETY: as above, and not aliased (the caller's promise).
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A C string for a message (interior NULs replaced).
pub fn cstring(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// A Rust string of a C string, `None` for null.
///
/// # Safety
/// A non-null `p` must be a NUL-terminated string.
pub unsafe fn rust_str(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a NUL-terminated string (the caller's promise).
        Some(
            unsafe { std::ffi::CStr::from_ptr(p) }
                .to_string_lossy()
                .into_owned(),
        )
    }
}

/// A status, as both FMI versions number them (`fmi3Status`, `fmi2Status`: C enums).
pub type Status = i32;
/// `fmi3OK`, `fmi2OK`.
pub const OK: Status = 0;
/// `fmi3Error`, `fmi2Error`.
pub const ERROR: Status = 3;

/// The interface an instance was made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Model Exchange.
    ModelExchange,
    /// Co-Simulation.
    CoSimulation,
}

/// The mode an instance is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// After instantiation (and reset).
    Instantiated,
    /// Initialisation mode.
    Initialization,
    /// Event mode (Model Exchange).
    Event,
    /// Continuous-time mode (Model Exchange).
    Continuous,
    /// Step mode (Co-Simulation).
    Step,
    /// After terminate.
    Terminated,
}

/// The modes in which states and derivatives can be read.
pub const STATE_MODES: &[Mode] = &[
    Mode::Initialization,
    Mode::Event,
    Mode::Continuous,
    Mode::Terminated,
];

/// The modes in which directional derivatives can be asked for.
const JACOBIAN_MODES: &[Mode] = &[
    Mode::Initialization,
    Mode::Event,
    Mode::Continuous,
    Mode::Step,
    Mode::Terminated,
];

/// The importer's logger, as the version's shim calls it: `(status, category, message)`.
pub type Log = Box<dyn Fn(Status, &str, &str) + Send>;

/// A pointer of the importer's (its logger's environment), which the FMU only hands back.
#[derive(Clone, Copy, Debug)]
pub struct Env(*mut c_void);

// SAFETY: FMI lets an importer call an instance from any thread, one call at a time; the
// environment pointer is never dereferenced here, only passed back to the importer's logger.
unsafe impl Send for Env {}

impl Env {
    /// Wraps the importer's pointer.
    pub fn new(p: *mut c_void) -> Env {
        Env(p)
    }

    /// The importer's pointer (a method, so that a closure captures the whole `Env`).
    pub fn get(self) -> *mut c_void {
        self.0
    }
}

/// What differs between the versions in the messages of the shared functions.
#[derive(Clone, Copy, Debug)]
pub struct Api {
    /// The function that sets the time (`fmi3SetTime`).
    pub set_time: &'static str,
    /// The name of the one variable type (`Float64`, `Real`).
    pub real: &'static str,
    /// What the standard calls the instantiation token (`GUID` in FMI 2.0).
    pub token: &'static str,
}

/// One FMU instance: its interface, mode, model, and the importer's logger.
pub struct Instance {
    /// Model Exchange or Co-Simulation.
    pub kind: Kind,
    /// The current mode.
    pub mode: Mode,
    /// The model and its state.
    pub core: Core,
    log: Option<Log>,
    /// Whether messages below the error status are logged.
    pub logging: bool,
    api: Api,
    /// The FMU states of this instance, by handle (slot and generation, as instances).
    states: Vec<(usize, Option<Box<Core>>)>,
}

impl Instance {
    /// A new instance at the model's defaults, in the instantiated mode; `Err` the message
    /// of a token that does not match or of defaults that do not give a model.
    pub fn new(
        kind: Kind,
        token: Option<&str>,
        log: Option<Log>,
        logging: bool,
        api: Api,
    ) -> Result<Instance, (Option<Log>, String)> {
        if token != Some(INSTANTIATION_TOKEN) {
            return Err((
                log,
                format!(
                    "{} {token:?} does not match this binary's {INSTANTIATION_TOKEN}",
                    api.token
                ),
            ));
        }
        match Core::new() {
            Ok(core) => Ok(Instance {
                kind,
                mode: Mode::Instantiated,
                core,
                log,
                logging,
                api,
                states: Vec::new(),
            }),
            Err(e) => Err((log, e)),
        }
    }

    /// Logs through the importer's logger (errors always, the rest when logging is on).
    pub fn log(&self, status: Status, category: &str, message: &str) {
        if let Some(f) = &self.log {
            if status >= ERROR || self.logging {
                f(status, category, message);
            }
        }
    }

    /// Logs an error of function `f` and returns the error status.
    pub fn fail(&self, f: &str, message: &str) -> Status {
        self.log(ERROR, "logStatusError", &format!("{f}: {message}"));
        ERROR
    }

    /// `Ok` when the instance is in one of `modes`, else the logged error.
    pub fn require_mode(&self, f: &str, modes: &[Mode]) -> Result<(), Status> {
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

    /// `Ok` for an instance of `kind`, else the logged error.
    pub fn require_kind(&self, f: &str, kind: Kind) -> Result<(), Status> {
        if self.kind == kind {
            Ok(())
        } else {
            Err(self.fail(
                f,
                &format!("only for {kind:?}: this instance is {:?}", self.kind),
            ))
        }
    }

    /// The mode in which tunable parameters may change after initialisation.
    fn tunable_mode(&self) -> Mode {
        match self.kind {
            Kind::ModelExchange => Mode::Event,
            Kind::CoSimulation => Mode::Step,
        }
    }

    /// The start time (before initialisation).
    pub fn set_start_time(&mut self, f: &str, start_time: f64) -> Result<Status, Status> {
        self.require_mode(f, &[Mode::Instantiated])?;
        if !start_time.is_finite() {
            return Err(self.fail(
                f,
                &format!("start time {start_time}: expected a finite number"),
            ));
        }
        self.core.time = start_time;
        Ok(OK)
    }

    /// Enters initialisation mode.
    pub fn enter_initialization(&mut self, f: &str) -> Result<Status, Status> {
        self.require_mode(f, &[Mode::Instantiated])?;
        self.mode = Mode::Initialization;
        Ok(OK)
    }

    /// Leaves initialisation mode: event mode (Model Exchange) or step mode.
    pub fn exit_initialization(&mut self, f: &str) -> Result<Status, Status> {
        self.require_mode(f, &[Mode::Initialization])?;
        self.mode = match self.kind {
            Kind::ModelExchange => Mode::Event,
            Kind::CoSimulation => Mode::Step,
        };
        Ok(OK)
    }

    /// Enters event mode (Model Exchange).
    pub fn enter_event_mode(&mut self, f: &str) -> Result<Status, Status> {
        self.require_kind(f, Kind::ModelExchange)?;
        self.require_mode(f, &[Mode::Continuous, Mode::Event])?;
        self.mode = Mode::Event;
        Ok(OK)
    }

    /// Event mode's update: nothing changes (the models are linear, without events).
    pub fn update_discrete_states(&mut self, f: &str) -> Result<Status, Status> {
        self.require_mode(f, &[Mode::Event])?;
        Ok(OK)
    }

    /// Enters continuous-time mode (Model Exchange).
    pub fn enter_continuous_time_mode(&mut self, f: &str) -> Result<Status, Status> {
        self.require_kind(f, Kind::ModelExchange)?;
        self.require_mode(f, &[Mode::Event])?;
        self.mode = Mode::Continuous;
        Ok(OK)
    }

    /// An integrator step completed (Model Exchange): no event, no termination.
    pub fn completed_integrator_step(&mut self, f: &str) -> Result<Status, Status> {
        self.require_kind(f, Kind::ModelExchange)?;
        self.require_mode(f, &[Mode::Continuous])?;
        Ok(OK)
    }

    /// Terminates.
    pub fn terminate(&mut self, f: &str) -> Result<Status, Status> {
        self.require_mode(f, &[Mode::Event, Mode::Continuous, Mode::Step])?;
        self.mode = Mode::Terminated;
        Ok(OK)
    }

    /// Back to the defaults, at rest, in the instantiated mode.
    pub fn reset(&mut self, f: &str) -> Result<Status, Status> {
        match Core::new() {
            Ok(c) => self.core = c,
            Err(e) => return Err(self.fail(f, &e)),
        }
        self.mode = Mode::Instantiated;
        Ok(OK)
    }

    /// The values of `vrs` into `out`.
    pub fn get_reals(&self, f: &str, vrs: &[u32], out: &mut [f64]) -> Result<Status, Status> {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.core.get(*vr).map_err(|e| self.fail(f, &e))?;
        }
        Ok(OK)
    }

    /// Sets `vrs` to `vals`: parameters, inputs and (before initialisation ends) states.
    pub fn set_reals(&mut self, f: &str, vrs: &[u32], vals: &[f64]) -> Result<Status, Status> {
        let tunable_now = self.tunable_mode();
        for (vr, v) in vrs.iter().zip(vals) {
            let r = match var(*vr) {
                Some(Var::Param(p)) => {
                    self.require_mode(f, &[Mode::Instantiated, Mode::Initialization, tunable_now])?;
                    self.core.set_param(p, *v)
                }
                Some(Var::Input(_)) | Some(Var::Rate(_)) => {
                    self.require_mode(
                        f,
                        &[
                            Mode::Instantiated,
                            Mode::Initialization,
                            Mode::Event,
                            Mode::Continuous,
                            Mode::Step,
                        ],
                    )?;
                    match var(*vr) {
                        Some(Var::Rate(k)) => self.core.set_rate(k, *v),
                        Some(Var::Input(k)) => self.core.set_input(k, *v),
                        _ => Err(unknown_vr(*vr)),
                    }
                }
                Some(Var::State(k)) => {
                    self.require_mode(f, &[Mode::Instantiated, Mode::Initialization])?;
                    self.core.set_state(k, *v)
                }
                Some(Var::Time) => Err(format!(
                    "value reference 0 is `time`, which is set by {} or the step",
                    self.api.set_time
                )),
                Some(Var::Output(_)) | Some(Var::Der(_)) | Some(Var::Switch(_)) => Err(format!(
                    "value reference {vr} is calculated by the FMU and cannot be set"
                )),
                None => Err(unknown_vr(*vr)),
            };
            r.map_err(|e| self.fail(f, &e))?;
        }
        Ok(OK)
    }

    /// A getter or setter of a type this FMU has no variable of: zero references are
    /// fine, any reference (`first`) is an error.
    pub fn no_variable(&self, f: &str, n: usize, first: Option<u32>) -> Result<Status, Status> {
        if n == 0 {
            return Ok(OK);
        }
        Err(self.fail(
            f,
            &format!(
                "value reference {first:?}: this FMU has only {} variables",
                self.api.real
            ),
        ))
    }

    /// A function of a capability this FMU does not declare.
    pub fn unsupported(&self, f: &str, why: &str) -> Result<Status, Status> {
        Err(self.fail(f, why))
    }

    /// Directional derivatives (see [`Core::directional`]): the importer's unknowns,
    /// knowns, seed and sensitivities, `None` when one of its arrays is null.
    pub fn directional(&self, f: &str, arrays: Option<Jacobian<'_>>) -> Result<Status, Status> {
        self.require_mode(f, JACOBIAN_MODES)?;
        let Some((unknowns, knowns, seed, out)) = arrays else {
            return Err(self.fail(f, "a null array"));
        };
        self.core
            .directional(unknowns, knowns, seed, out)
            .map_err(|e| self.fail(f, &e))?;
        Ok(OK)
    }

    /// Evaluates discrete states (FMI 3.0): nothing to do (no discrete states).
    pub fn evaluate_discrete_states(&mut self, f: &str) -> Result<Status, Status> {
        self.require_mode(f, &[Mode::Event, Mode::Step])?;
        Ok(OK)
    }

    /// Sets the time (Model Exchange).
    pub fn set_time(&mut self, f: &str, time: f64) -> Result<Status, Status> {
        self.require_kind(f, Kind::ModelExchange)?;
        self.require_mode(f, &[Mode::Event, Mode::Continuous])?;
        if !time.is_finite() {
            return Err(self.fail(f, &format!("time {time}: expected a finite number")));
        }
        self.core.time = time;
        Ok(OK)
    }

    /// Sets the continuous states (Model Exchange); `x` is `None` for a null array.
    pub fn set_states(&mut self, f: &str, x: Option<&[f64]>, what: &str) -> Result<Status, Status> {
        self.require_kind(f, Kind::ModelExchange)?;
        self.require_mode(f, &[Mode::Continuous])?;
        let Some(x) = x else {
            return Err(self.fail(f, &format!("{what} is null")));
        };
        self.core.set_states(x).map_err(|e| self.fail(f, &e))?;
        Ok(OK)
    }

    /// What Model Exchange reads per state: derivatives, states, nominals.
    pub fn state_vector(&self, f: &str, which: StateVector) -> Result<State, Status> {
        self.require_kind(f, Kind::ModelExchange)?;
        if which != StateVector::Nominals {
            self.require_mode(f, STATE_MODES)?;
        }
        match which {
            StateVector::Derivatives => self.core.derivatives(),
            StateVector::States => self.core.states(),
            StateVector::Nominals => Ok([1.0; STATES]),
        }
        .map_err(|e| self.fail(f, &e))
    }

    /// Copies a state-sized vector into an array of the importer's (`None` for null) of `n`
    /// values.
    pub fn write_states(
        &self,
        f: &str,
        v: &[f64],
        out: Option<&mut [f64]>,
        n: usize,
    ) -> Result<Status, Status> {
        if n != v.len() {
            return Err(self.fail(
                f,
                &format!(
                    "{n} values asked for: this model has {} continuous states",
                    v.len()
                ),
            ));
        }
        let Some(out) = out else {
            return Err(self.fail(f, "the array is null"));
        };
        for (o, x) in out.iter_mut().zip(v) {
            *o = *x;
        }
        Ok(OK)
    }

    /// The event indicators (the switching functions of the nonlinear elements, none for
    /// a linear model) into the importer's array (`None` for null) of `n` values.
    pub fn event_indicators(
        &self,
        f: &str,
        out: Option<&mut [f64]>,
        n: usize,
    ) -> Result<Status, Status> {
        if n != SWITCHES {
            return Err(self.fail(
                f,
                &format!("{n} event indicators asked for: this model has {SWITCHES}"),
            ));
        }
        if n == 0 {
            return Ok(OK);
        }
        self.require_kind(f, Kind::ModelExchange)?;
        self.require_mode(f, STATE_MODES)?;
        let g = self.core.switches().map_err(|e| self.fail(f, &e))?;
        let Some(out) = out else {
            return Err(self.fail(f, "the array is null"));
        };
        for (o, x) in out.iter_mut().zip(g.iter()) {
            *o = *x;
        }
        Ok(OK)
    }

    /// `fmi*GetFMUState`: a snapshot of the model's state, inputs, parameters and time into
    /// `existing` (a state of this instance, overwritten) or a new one; its handle.
    pub fn get_fmu_state(&mut self, f: &str, existing: *mut c_void) -> Result<*mut c_void, Status> {
        let snapshot = Box::new(self.core.clone());
        if existing.is_null() {
            return store(&mut self.states, snapshot)
                .ok_or_else(|| self.fail(f, "too many FMU states"));
        }
        match lookup(&mut self.states, existing) {
            Some(slot) => {
                *slot = snapshot;
                Ok(existing)
            }
            None => Err(self.fail(
                f,
                "the FMU state is not one of this instance's (freed, or never made)",
            )),
        }
    }

    /// `fmi*SetFMUState`: the model back to a snapshot (the mode is kept).
    pub fn set_fmu_state(&mut self, f: &str, state: *mut c_void) -> Result<Status, Status> {
        match lookup(&mut self.states, state) {
            Some(slot) => {
                self.core = (**slot).clone();
                Ok(OK)
            }
            None => Err(self.fail(
                f,
                "the FMU state is not one of this instance's (null, freed, or never made)",
            )),
        }
    }

    /// `fmi*SerializedFMUStateSize`.
    pub fn serialized_size(&mut self, f: &str, state: *mut c_void) -> Result<usize, Status> {
        match lookup(&mut self.states, state) {
            Some(c) => Ok(c.to_bytes().len()),
            None => Err(self.fail(f, "the FMU state is not one of this instance's")),
        }
    }

    /// `fmi*SerializeFMUState` into the importer's buffer (`None` for null) of its size.
    pub fn serialize(
        &mut self,
        f: &str,
        state: *mut c_void,
        out: Option<&mut [u8]>,
    ) -> Result<Status, Status> {
        let Some(bytes) = lookup(&mut self.states, state).map(|c| c.to_bytes()) else {
            return Err(self.fail(f, "the FMU state is not one of this instance's"));
        };
        let Some(out) = out else {
            return Err(self.fail(f, "the buffer is null"));
        };
        if out.len() != bytes.len() {
            return Err(self.fail(
                f,
                &format!(
                    "a buffer of {} bytes: the state takes {} (its SerializedFMUStateSize)",
                    out.len(),
                    bytes.len()
                ),
            ));
        }
        out.copy_from_slice(&bytes);
        Ok(OK)
    }

    /// `fmi*DeserializeFMUState`: the FMU state of these bytes (`None` for null), into
    /// `existing` (a state of this instance, overwritten) or a new one; its handle.
    pub fn deserialize(
        &mut self,
        f: &str,
        b: Option<&[u8]>,
        existing: *mut c_void,
    ) -> Result<*mut c_void, Status> {
        let Some(b) = b else {
            return Err(self.fail(f, "the serialised state is null"));
        };
        let c = Box::new(Core::from_bytes(b).map_err(|e| self.fail(f, &e))?);
        if existing.is_null() {
            return store(&mut self.states, c).ok_or_else(|| self.fail(f, "too many FMU states"));
        }
        match lookup(&mut self.states, existing) {
            Some(slot) => {
                *slot = c;
                Ok(existing)
            }
            None => Err(self.fail(
                f,
                "the FMU state is not one of this instance's (freed, or never made)",
            )),
        }
    }

    /// `fmi*FreeFMUState`: frees a snapshot; a null one is a no-op.
    pub fn free_fmu_state(&mut self, f: &str, state: *mut c_void) -> Result<Status, Status> {
        if state.is_null() {
            return Ok(OK);
        }
        if release(&mut self.states, state) {
            Ok(OK)
        } else {
            Err(self.fail(
                f,
                "the FMU state is not one of this instance's (freed, or never made)",
            ))
        }
    }

    /// One Co-Simulation step of `step` seconds from `current` (the FMU's time).
    pub fn do_step(&mut self, f: &str, current: f64, step: f64) -> Result<Status, Status> {
        self.require_kind(f, Kind::CoSimulation)?;
        self.require_mode(f, &[Mode::Step])?;
        let t = self.core.time;
        if !(current.is_finite() && (current - t).abs() <= 1e-9 * (1.0 + t.abs())) {
            return Err(self.fail(
                f,
                &format!("currentCommunicationPoint {current}: expected the FMU's time {t}"),
            ));
        }
        self.core.time = current;
        self.core.step(step).map_err(|e| self.fail(f, &e))?;
        Ok(OK)
    }
}

/// The arrays of a directional derivative: unknowns, knowns, seed, sensitivities.
pub type Jacobian<'a> = (&'a [u32], &'a [u32], &'a [f64], &'a mut [f64]);

/// The per-state vectors Model Exchange reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateVector {
    /// The state derivatives.
    Derivatives,
    /// The (held) states.
    States,
    /// The states' nominal values (all 1).
    Nominals,
}

/// The name an instance logs under: the importer's, or the model identifier.
///
/// # Safety
/// A non-null `p` must be a NUL-terminated string.
pub unsafe fn instance_name(p: *const c_char) -> String {
    // SAFETY: the caller's promise.
    unsafe { rust_str(p) }.unwrap_or_else(|| MODEL_IDENTIFIER.to_string())
}

// ---- the registry of live instances ----

/// A slot of the registry.
enum Slot {
    /// No instance (never used, or freed).
    Free,
    /// A live instance, not in a call.
    Live(Box<Instance>),
    /// A live instance in a call (checked out by [`with`]).
    Busy,
}

/// The registry: the importer's handle of an instance is its slot's index (plus one) and
/// the slot's generation, never a pointer, so that a freed or unknown handle is refused
/// without any memory of the importer's or the FMU's being read through it, even after
/// the slot is used again (its generation then differs).
static SLOTS: Mutex<Vec<(usize, Slot)>> = Mutex::new(Vec::new());

/// The bits of a handle for the index (low) and the generation (high).
const HALF: u32 = usize::BITS / 2;
/// The mask of one half.
const MASK: usize = usize::MAX >> HALF;

/// The registry, even if a thread panicked while holding it (each change is one
/// assignment, so the slots stay consistent).
fn slots() -> MutexGuard<'static, Vec<(usize, Slot)>> {
    SLOTS.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The handle of slot `index` at `generation`: never null.
fn handle(index: usize, generation: usize) -> *mut c_void {
    let low = index.checked_add(1).unwrap_or(0) & MASK;
    (low | (generation & MASK).wrapping_shl(HALF)) as *mut c_void
}

/// The slot index and generation of a handle; `None` for null.
fn parse(h: *mut c_void) -> Option<(usize, usize)> {
    let h = h as usize;
    let index = (h & MASK).checked_sub(1)?;
    Some((index, h.wrapping_shr(HALF) & MASK))
}

/// Stores an FMU state in an instance's slots; its handle (never null), `None` when full.
fn store(slots: &mut Vec<(usize, Option<Box<Core>>)>, c: Box<Core>) -> Option<*mut c_void> {
    let index = match slots.iter().position(|(_, s)| s.is_none()) {
        Some(k) => k,
        None if slots.len() < MASK => {
            slots.push((0, None));
            slots.len().checked_sub(1)?
        }
        None => return None,
    };
    let (generation, slot) = slots.get_mut(index)?;
    *slot = Some(c);
    Some(handle(index, *generation))
}

/// The live FMU state of handle `h`, `None` for a null, freed or unknown one.
fn lookup(slots: &mut [(usize, Option<Box<Core>>)], h: *mut c_void) -> Option<&mut Box<Core>> {
    let (index, generation) = parse(h)?;
    match slots.get_mut(index) {
        Some((g, Some(c))) if *g == generation => Some(c),
        _ => None,
    }
}

/// Frees the FMU state of handle `h`; `false` for a freed or unknown one.
fn release(slots: &mut [(usize, Option<Box<Core>>)], h: *mut c_void) -> bool {
    let Some((index, generation)) = parse(h) else {
        return false;
    };
    match slots.get_mut(index) {
        Some((g, slot)) if *g == generation && slot.is_some() => {
            *slot = None;
            *g = g.wrapping_add(1) & MASK;
            true
        }
        _ => false,
    }
}

/// Records a new instance; its handle, or null when the registry is full.
pub fn register(i: Instance) -> *mut c_void {
    let mut s = slots();
    let free = s.iter().position(|(_, slot)| matches!(slot, Slot::Free));
    let index = match free {
        Some(k) => k,
        None if s.len() < MASK => {
            s.push((0, Slot::Free));
            s.len().saturating_sub(1)
        }
        None => return std::ptr::null_mut(),
    };
    match s.get_mut(index) {
        Some((generation, slot)) => {
            *slot = Slot::Live(Box::new(i));
            handle(index, *generation)
        }
        None => std::ptr::null_mut(),
    }
}

/// Frees the instance of `h`; a null, freed or unknown handle is a no-op. An instance in a
/// call (freed from its logger) is freed when the call returns.
pub fn free(h: *mut c_void) {
    let Some((index, generation)) = parse(h) else {
        return;
    };
    let mut s = slots();
    if let Some((g, slot)) = s.get_mut(index) {
        if *g == generation && !matches!(slot, Slot::Free) {
            *slot = Slot::Free;
            *g = g.wrapping_add(1) & MASK;
        }
    }
}

/// Runs `body` on the live instance of `h`; the error status for a null, freed or unknown
/// handle, or one already in a call (a call from the importer's logger, or from two
/// threads at once, which FMI forbids). The registry is not locked while `body` runs.
pub fn with(h: *mut c_void, body: impl FnOnce(&mut Instance) -> Result<Status, Status>) -> Status {
    let Some((index, generation)) = parse(h) else {
        return ERROR;
    };
    let taken = {
        let mut s = slots();
        match s.get_mut(index) {
            Some((g, slot)) if *g == generation && matches!(slot, Slot::Live(_)) => {
                match std::mem::replace(slot, Slot::Busy) {
                    Slot::Live(i) => Some(i),
                    _ => None,
                }
            }
            _ => None,
        }
    };
    let Some(mut i) = taken else {
        return ERROR;
    };
    let status = match body(&mut i) {
        Ok(s) | Err(s) => s,
    };
    let mut s = slots();
    if let Some((g, slot)) = s.get_mut(index) {
        if *g == generation && matches!(slot, Slot::Busy) {
            *slot = Slot::Live(i);
        }
    }
    status
}

// ---- the entry points of the same shape in both versions ----

/// Functions that take the instance alone, and the shared [`Instance`] method each calls.
macro_rules! instance_only {
    ($($f:ident => $m:ident;)*) => {$(
        #[no_mangle]
        pub extern "C" fn $f(inst: *mut ::std::ffi::c_void) -> $crate::common::Status {
            $crate::common::with(inst, |i| i.$m(stringify!($f)))
        }
    )*};
}
pub(crate) use instance_only;

/// Functions of capabilities this FMU does not declare: an error and a message.
macro_rules! unsupported {
    ($($f:ident($($a:ident: $t:ty),*) $why:literal;)*) => {$(
        #[no_mangle]
        pub extern "C" fn $f(inst: *mut ::std::ffi::c_void $(, $a: $t)*) -> $crate::common::Status {
            $(let _ = $a;)*
            $crate::common::with(inst, |i| i.unsupported(stringify!($f), $why))
        }
    )*};
}
pub(crate) use unsupported;

/// The per-state vectors of Model Exchange, read into the importer's array.
macro_rules! state_vectors {
    ($($f:ident => $which:ident;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(inst: *mut ::std::ffi::c_void, out: *mut f64, n: usize) -> $crate::common::Status {
            // SAFETY: the importer's array of the length it gives (the standard's rule).
            let out = unsafe { $crate::common::slice_mut(out, n) };
            $crate::common::with(inst, |i| {
                let v = i.state_vector(stringify!($f), $crate::common::StateVector::$which)?;
                i.write_states(stringify!($f), &v, out, n)
            })
        }
    )*};
}
pub(crate) use state_vectors;

/// The FMU state functions (the same shapes in both versions): get into `*state` (a new
/// state when it is null, else the one it names, overwritten), set from `state`, free
/// `*state` (then set to null; a null one is a no-op).
macro_rules! fmu_states {
    ($get:ident, $set:ident, $free:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            inst: *mut ::std::ffi::c_void,
            state: *mut *mut ::std::ffi::c_void,
        ) -> $crate::common::Status {
            $crate::common::with(inst, |i| {
                if state.is_null() {
                    return Err(i.fail(stringify!($get), "the FMU state pointer is null"));
                }
                // SAFETY: not null, the importer's in-out parameter (the standard's rule).
                let existing = unsafe { *state };
                let h = i.get_fmu_state(stringify!($get), existing)?;
                // SAFETY: as above.
                unsafe { *state = h };
                Ok($crate::common::OK)
            })
        }

        #[no_mangle]
        pub extern "C" fn $set(
            inst: *mut ::std::ffi::c_void,
            state: *mut ::std::ffi::c_void,
        ) -> $crate::common::Status {
            $crate::common::with(inst, |i| i.set_fmu_state(stringify!($set), state))
        }

        #[no_mangle]
        pub unsafe extern "C" fn $free(
            inst: *mut ::std::ffi::c_void,
            state: *mut *mut ::std::ffi::c_void,
        ) -> $crate::common::Status {
            $crate::common::with(inst, |i| {
                if state.is_null() {
                    return Ok($crate::common::OK);
                }
                // SAFETY: not null, the importer's in-out parameter (the standard's rule).
                let h = unsafe { *state };
                i.free_fmu_state(stringify!($free), h)?;
                // SAFETY: as above.
                unsafe { *state = ::std::ptr::null_mut() };
                Ok($crate::common::OK)
            })
        }
    };
}
pub(crate) use fmu_states;

/// The FMU state serialisation functions (the same shapes in both versions).
macro_rules! fmu_state_bytes {
    ($size:ident, $ser:ident, $de:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $size(
            inst: *mut ::std::ffi::c_void,
            state: *mut ::std::ffi::c_void,
            size: *mut usize,
        ) -> $crate::common::Status {
            $crate::common::with(inst, |i| {
                let n = i.serialized_size(stringify!($size), state)?;
                if size.is_null() {
                    return Err(i.fail(stringify!($size), "the size pointer is null"));
                }
                // SAFETY: not null, the importer's out-parameter (the standard's rule).
                unsafe { *size = n };
                Ok($crate::common::OK)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $ser(
            inst: *mut ::std::ffi::c_void,
            state: *mut ::std::ffi::c_void,
            bytes: *mut u8,
            size: usize,
        ) -> $crate::common::Status {
            // SAFETY: the importer's buffer of the size it gives (the standard's rule).
            let out = unsafe { $crate::common::slice_mut(bytes, size) };
            $crate::common::with(inst, |i| i.serialize(stringify!($ser), state, out))
        }

        #[no_mangle]
        pub unsafe extern "C" fn $de(
            inst: *mut ::std::ffi::c_void,
            bytes: *const u8,
            size: usize,
            state: *mut *mut ::std::ffi::c_void,
        ) -> $crate::common::Status {
            // SAFETY: the importer's buffer of the size it gives (the standard's rule).
            let b = unsafe { $crate::common::slice(bytes, size) };
            $crate::common::with(inst, |i| {
                if state.is_null() {
                    return Err(i.fail(stringify!($de), "the FMU state pointer is null"));
                }
                // SAFETY: not null, the importer's in-out parameter (the standard's rule).
                let existing = unsafe { *state };
                let h = i.deserialize(stringify!($de), b, existing)?;
                // SAFETY: not null, the importer's out-parameter (the standard's rule).
                unsafe { *state = h };
                Ok($crate::common::OK)
            })
        }
    };
}
pub(crate) use fmu_state_bytes;
