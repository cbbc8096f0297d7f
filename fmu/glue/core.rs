// ---- core.rs: the model behind both FMI versions (no FMI types here) ----

use model::{
    Model, Params, INPUTS, OUTPUTS, OUTPUT_NAMES, PARAMETERS, PARAMETER_NAMES, ROADS, ROAD_RATES,
    STATES, STATE_NAMES,
};

/// A state vector (the held state `x~ = x - B_v y` when the model has road velocities).
type State = [f64; STATES];
/// The FMU's inputs: road displacements, then actuator forces.
type Held = [f64; W];

/// Value reference of `time`.
const VR_TIME: u32 = 0;
/// First value reference of the parameters (in `PARAMETER_NAMES` order).
const VR_PARAM: u32 = 1;
/// First value reference of the inputs.
const VR_INPUT: u32 = VR_PARAM + PARAMETERS as u32;
/// First value reference of the outputs.
const VR_OUTPUT: u32 = VR_INPUT + W as u32;
/// First value reference of the continuous states.
const VR_STATE: u32 = VR_OUTPUT + OUTPUTS as u32;
/// First value reference of the state derivatives.
const VR_DER: u32 = VR_STATE + STATES as u32;
/// One past the last value reference.
const VR_END: u32 = VR_DER + STATES as u32;

/// What a value reference names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    Time,
    Param(usize),
    Input(usize),
    Output(usize),
    State(usize),
    Der(usize),
}

/// The variable of a value reference, `None` for one this FMU does not have.
fn var(vr: u32) -> Option<Var> {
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
    } else if vr < VR_END {
        Some(Var::Der(i(VR_DER)))
    } else {
        None
    }
}

/// The message for a value reference this FMU does not have.
fn unknown_vr(vr: u32) -> String {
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

/// The model's state and inputs, with its discretisation cached.
struct Core {
    params: Params,
    model: Model,
    bv: [State; ROADS],
    x: State,
    w: Held,
    time: f64,
    /// The last discretisation, for the communication step it was made for.
    disc: Option<Disc>,
}

impl Core {
    /// The model at its default parameters, at rest.
    fn new() -> Result<Core, String> {
        let params = Params::DEFAULT;
        let model = Model::new(&params).map_err(|e| format!("the default parameters: {e}"))?;
        Ok(Core {
            params,
            bv: rate_columns(&model),
            model,
            x: [0.0; STATES],
            w: [0.0; W],
            time: 0.0,
            disc: None,
        })
    }

    /// Sets base parameter `i`; the model is rebuilt at once, so a value that does not give
    /// a usable model is refused and the previous value kept. The physical state is kept.
    fn set_param(&mut self, i: usize, v: f64) -> Result<(), String> {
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

    fn set_input(&mut self, i: usize, v: f64) -> Result<(), String> {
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

    fn set_state(&mut self, i: usize, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("state {i} = {v}: expected a finite number"));
        }
        match self.x.get_mut(i) {
            Some(s) => *s = v,
            None => return Err(format!("state {i} does not exist")),
        }
        Ok(())
    }

    fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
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

    /// The full input `u` of the inputs: road velocities zero (they are eliminated).
    fn full_input_of(w: &Held) -> [f64; INPUTS] {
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

    /// `x~' = A x~ + (B_y + A B_v) y + B_f f`, as the emitted derivative of the physical state.
    fn derivative_at(&self, x: &State, w: &Held) -> State {
        self.model
            .derivative(&self.physical_of(x, w), &Core::full_input_of(w))
    }

    fn outputs_at(&self, x: &State, w: &Held) -> [f64; OUTPUTS] {
        self.model
            .outputs(&self.physical_of(x, w), &Core::full_input_of(w))
    }

    /// The state derivative at the current state and inputs, every entry finite.
    fn derivatives(&self) -> Result<State, String> {
        finite(
            self.derivative_at(&self.x, &self.w),
            "derivative of state",
            STATE_NAMES,
        )
    }

    /// The outputs at the current state and inputs, every entry finite.
    fn outputs(&self) -> Result<[f64; OUTPUTS], String> {
        finite(self.outputs_at(&self.x, &self.w), "output", OUTPUT_NAMES)
    }

    /// The (held) state, every entry finite.
    fn states(&self) -> Result<State, String> {
        finite(self.x, "state", STATE_NAMES)
    }

    fn get(&self, vr: u32) -> Result<f64, String> {
        let missing = || unknown_vr(vr);
        match var(vr) {
            Some(Var::Time) => Ok(self.time),
            Some(Var::Param(i)) => self.params.to_array().get(i).copied().ok_or_else(missing),
            Some(Var::Input(i)) => self.w.get(i).copied().ok_or_else(missing),
            Some(Var::Output(i)) => self.outputs()?.get(i).copied().ok_or_else(missing),
            Some(Var::State(i)) => self.states()?.get(i).copied().ok_or_else(missing),
            Some(Var::Der(i)) => self.derivatives()?.get(i).copied().ok_or_else(missing),
            None => Err(missing()),
        }
    }

    /// One exact zero-order-hold step of `h` seconds, the inputs held; the discretisation
    /// is made again only when `h` (or a parameter) changed since the last step.
    fn step(&mut self, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communication step size {h}: expected a finite positive number of seconds"
            ));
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

    /// Directional derivatives of outputs and state derivatives with respect to states and
    /// inputs: the maps are linear, so the derivative along `seed` is the map at `seed`.
    fn directional(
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
        let mut x = [0.0; STATES];
        let mut w = [0.0; W];
        for (vr, s) in knowns.iter().zip(seed) {
            let slot = match var(*vr) {
                Some(Var::State(i)) => x.get_mut(i),
                Some(Var::Input(i)) => w.get_mut(i),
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
        let der = self.derivative_at(&x, &w);
        let y = self.outputs_at(&x, &w);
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
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || !fits::<T>(n) {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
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
/// As [`slice`], and the values must not be aliased during the call.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || !fits::<T>(n) {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

/// A C string for a message (interior NULs replaced).
fn cstring(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// A Rust string of a C string, `None` for null.
///
/// # Safety
/// A non-null `p` must be a NUL-terminated string.
unsafe fn rust_str(p: *const std::ffi::c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned())
    }
}

/// The addresses of the live instances: an entry point looks its instance up here before it
/// touches it, so that a freed (or never instantiated) instance is refused without reading
/// its memory.
static LIVE: std::sync::Mutex<Vec<usize>> = std::sync::Mutex::new(Vec::new());

/// The registry, even if a thread panicked while holding it (the list stays consistent:
/// every change is a single push or swap_remove).
fn live() -> std::sync::MutexGuard<'static, Vec<usize>> {
    LIVE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Records a new instance as live.
fn register(p: *mut std::ffi::c_void) {
    live().push(p as usize);
}

/// Whether `p` is a live instance.
fn is_live(p: *mut std::ffi::c_void) -> bool {
    !p.is_null() && live().contains(&(p as usize))
}

/// Removes `p` from the live instances: `true` when it was live (the caller frees it).
fn unregister(p: *mut std::ffi::c_void) -> bool {
    let mut l = live();
    match l.iter().position(|a| *a == p as usize) {
        Some(k) => {
            l.swap_remove(k);
            true
        }
        None => false,
    }
}
