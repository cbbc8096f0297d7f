//! Time responses of a state space to road profiles or any input signals.
//!
//! The default method is the exact zero-order-hold map ([`Lti::zoh`]): exact for inputs
//! held over each step (steps, cleats sampled at their edges). [`Method::Foh`] is exact
//! for inputs linear between samples, the better choice for smooth roads (a ZOH input
//! lags the road by half a step). [`Method::Rk4`] integrates with the road read at the
//! start, middle and end of each step; it is stable only for steps that keep every
//! `lambda dt` in its stability region, and [`rk4_warning`] says when a step is not.
//!
//! Road velocity inputs (`y'`, tyre damping) are never fed to the states: they are
//! eliminated exactly ([`Lti::eliminate_velocity_inputs`]), so the Dirac impulse of a
//! step or cleat edge acts exactly (the state jumps by `B_v h`). Outputs that read the
//! road velocity directly (the force of a damped tyre) get the analytic derivative of
//! the profile (`v dz/dx`, zero on the flat parts of a step or cleat); the impulse of an
//! edge itself cannot be sampled and is not in those samples.
//!
//! A model with an eigenvalue in the right half plane is an error, never a response
//! growing to infinity; a response that is not finite is an error too.

use sprung_exact::fmt::num;
use std::sync::{Arc, Mutex};

use nalgebra::DMatrix;

use crate::lti::{Lti, LtiError};
use crate::road::{Placement, Realise, RoadError, RoadSpec, Tracks};

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Exact zero-order hold (default).
    #[default]
    Zoh,
    /// Exact first-order hold.
    Foh,
    /// Classical Runge-Kutta, 4th order.
    Rk4,
}

impl Method {
    /// Parses `zoh|foh|rk4`.
    ///
    /// # Errors
    /// Any other word.
    pub fn parse(s: &str) -> Result<Method, SimError> {
        match s {
            "zoh" => Ok(Method::Zoh),
            "foh" => Ok(Method::Foh),
            "rk4" => Ok(Method::Rk4),
            _ => Err(SimError::Method(s.to_string())),
        }
    }
}

/// Why a simulation cannot be run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// An unknown integration method.
    #[error("--method {0}: expected zoh, foh or rk4")]
    Method(String),
    /// A time step that is not positive and finite, s.
    #[error("--dt {v0}: expected a positive time step (s)", v0 = num(*.0))]
    Step(f64),
    /// A duration that is not positive and finite, s.
    #[error("--duration {v0}: expected a positive duration (s)", v0 = num(*.0))]
    Duration(f64),
    /// More values than a run may store.
    #[error("--duration {duration_n} --dt {dt_n}: {steps_n} steps of {outputs} outputs; expected at most {max} values in all", duration_n = num(*.duration), dt_n = num(*.dt), steps_n = num(*.steps))]
    TooManyValues {
        /// The duration, s.
        duration: f64,
        /// The time step, s.
        dt: f64,
        /// The steps it makes.
        steps: f64,
        /// The outputs stored.
        outputs: usize,
        /// The most values a run stores.
        max: usize,
    },
    /// A road run of no step or too many, refused before the road is realised.
    #[error("--duration {duration_n} --dt {dt_n}: {steps_n} steps; expected at least one and at most {max} steps", duration_n = num(*.duration), dt_n = num(*.dt), steps_n = num(*.steps))]
    Steps {
        /// The duration, s.
        duration: f64,
        /// The time step, s.
        dt: f64,
        /// The steps asked for.
        steps: f64,
        /// The most steps.
        max: usize,
    },
    /// Road heights asked for on a grid that is not positive or too long.
    #[error("--duration {duration_n} --dt {dt_n}: expected positive values and at most {max} samples", duration_n = num(*.duration), dt_n = num(*.dt))]
    Samples {
        /// The duration, s.
        duration: f64,
        /// The time step, s.
        dt: f64,
        /// The most samples.
        max: usize,
    },
    /// A speed that is not positive and finite, m/s.
    #[error("--speed {v0}: expected a positive speed (m/s)", v0 = num(*.0))]
    Speed(f64),
    /// The response overflowed at a time, s.
    #[error("the response is not finite at t = {v0} s; expected a stable model and a finite road", v0 = num(*.0))]
    NonFiniteAt(f64),
    /// The response overflowed.
    #[error("the response is not finite; expected a stable model and a finite road")]
    NonFinite,
    /// An initial state of the wrong length or not finite.
    #[error("initial state of {found} values; expected {expected} finite values, one per state")]
    InitialState {
        /// The states of the model.
        expected: usize,
        /// The values given.
        found: usize,
    },
    /// A step asked of a road velocity input.
    #[error("input `{0}` is a road velocity; step the road displacement instead (its velocity impulse is included)")]
    VelocityInput(String),
    /// From the state space (an unknown name, an unstable model, ...).
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// From the road.
    #[error(transparent)]
    Road(#[from] RoadError),
}

/// Time grid and method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Time step, s.
    pub dt: f64,
    /// Duration, s (samples at `0, dt, .., duration`).
    pub duration: f64,
    /// Method.
    pub method: Method,
}

/// Options of a road simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadRun {
    /// Time grid and method.
    pub grid: Grid,
    /// Vehicle speed, m/s.
    pub speed: f64,
    /// Seed of random roads.
    pub seed: u64,
    /// Left/right track relation of random roads.
    pub tracks: Tracks,
}

impl Default for RoadRun {
    fn default() -> Self {
        RoadRun {
            grid: Grid {
                dt: 1e-3,
                duration: 5.0,
                method: Method::Zoh,
            },
            speed: 10.0,
            seed: 1,
            tracks: Tracks::Identical,
        }
    }
}

/// Most samples times outputs one run may store.
pub const MAX_VALUES: usize = 50_000_000;

/// A sampled time response.
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Column names.
    pub names: Vec<String>,
    /// Column units.
    pub units: Vec<String>,
    /// Columns, one per name, each as long as `t`.
    pub y: Vec<Vec<f64>>,
}

impl Response {
    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.y[i].as_slice())
    }

    /// Largest absolute value of a column.
    pub fn peak(&self, name: &str) -> Option<f64> {
        self.column(name)
            .map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
    }

    /// Root mean square of a column.
    pub fn rms(&self, name: &str) -> Option<f64> {
        self.column(name)
            .map(|c| (c.iter().map(|v| v * v).sum::<f64>() / c.len().max(1) as f64).sqrt())
    }
}

/// A number for CSV: 12 significant digits, shortest form, exponent for very small or
/// large magnitudes (`1.5e-6`), `0` for zero.
pub fn fmt_csv(v: f64) -> String {
    let r: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    if r == 0.0 {
        return "0".into();
    }
    let a = r.abs();
    if (1e-4..1e15).contains(&a) {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}

/// Input signals: `u(t, value, rate)` (see [`simulate`]).
pub type Signals<'a> = &'a dyn Fn(f64, &mut [f64], &mut [f64]);

/// Simulates `lti` from rest under input signals.
///
/// `u(t, value, rate)` writes every input that is not a road velocity (in the order of
/// `lti.inputs` with the `y'` inputs left out) and its time derivative (used only where
/// an output reads a road velocity directly). `outputs` are indices into `lti.outputs`.
///
/// # Errors
/// An unstable model, a bad time grid, too many samples, a non-finite response.
pub fn simulate(
    lti: &Lti,
    u: Signals<'_>,
    outputs: &[usize],
    grid: &Grid,
) -> Result<Response, SimError> {
    simulate_from(lti, &[], u, outputs, grid).map(|(r, _)| r)
}

/// As [`simulate`], from the state `x0` (`[q; q']` in the order of [`Lti::states`];
/// empty: rest) and with the final state: `x0` is the state at `t = 0-`, before the
/// inputs' values at `t = 0` act (a road that starts raised under a damper is an edge
/// at `t = 0` as from rest: its impulse `B_v h(0)` adds to `x0`), and the final state is
/// the physical state at the last sample (the road-velocity impulses included,
/// [`Lti::restore_state`]).
///
/// # Errors
/// As [`simulate`], and an `x0` of the wrong length or not finite.
pub fn simulate_from(
    lti: &Lti,
    x0: &[f64],
    u: Signals<'_>,
    outputs: &[usize],
    grid: &Grid,
) -> Result<(Response, Vec<f64>), SimError> {
    if !x0.is_empty() && (x0.len() != lti.n() || x0.iter().any(|v| !v.is_finite())) {
        return Err(SimError::InitialState {
            expected: lti.n(),
            found: x0.len(),
        });
    }
    lti.check_stable()?;
    let Grid {
        dt,
        duration,
        method,
    } = *grid;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SimError::Step(dt));
    }
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(SimError::Duration(duration));
    }
    let steps = (duration / dt).round();
    if steps < 1.0 || (steps + 1.0) * (outputs.len().max(1) as f64) > MAX_VALUES as f64 {
        return Err(SimError::TooManyValues {
            duration,
            dt,
            steps,
            outputs: outputs.len(),
            max: MAX_VALUES,
        });
    }
    let steps = steps as usize;
    let (red, dv) = lti.eliminate_velocity_inputs();
    let m = red.b.ncols();
    let n = red.n();
    let pick = |mat: &DMatrix<f64>| {
        let mut r = DMatrix::zeros(outputs.len(), mat.ncols());
        for (k, &o) in outputs.iter().enumerate() {
            r.set_row(k, &mat.row(o));
        }
        r
    };
    let (c, d, dv) = (pick(&red.c), pick(&red.d), pick(&dv));
    let use_rate = dv.iter().any(|v| *v != 0.0);
    let disc = match method {
        Method::Zoh => Some(red.zoh(dt)?),
        Method::Foh => Some(red.foh(dt)?),
        Method::Rk4 => None,
    };
    // Fixed-size column-major kernels (crate::kernel): the sums of nalgebra's gemv, term
    // for term. State `x+ = Phi x + [Gamma0 | Gamma1] [u0; u1]`, output `y = C x +
    // [D | Dv] [u0; r0]`.
    let state = crate::kernel::affine(n);
    let out = crate::kernel::affine(outputs.len());
    let cs = c.as_slice();
    let dd: Vec<f64> = if use_rate {
        d.as_slice().iter().chain(dv.as_slice()).copied().collect()
    } else {
        d.as_slice().to_vec()
    };
    let gam: Vec<f64> = match (&disc, method) {
        (Some(z), Method::Foh) => z
            .gamma0
            .as_slice()
            .iter()
            .chain(z.gamma1.as_slice())
            .copied()
            .collect(),
        (Some(z), _) => z.gamma0.as_slice().to_vec(),
        (None, _) => Vec::new(),
    };
    let (a, b) = (red.a.as_slice(), red.b.as_slice());
    let mut x = if x0.is_empty() {
        vec![0.0; n]
    } else {
        x0.to_vec()
    };
    let mut xn = vec![0.0; n];
    let (mut u0, mut r0) = (vec![0.0; m], vec![0.0; m]);
    let (mut u1, mut r1) = (vec![0.0; m], vec![0.0; m]);
    let (mut um, mut rm) = (vec![0.0; m], vec![0.0; m]);
    // [u0; r0] for the output, [u0; u1] for a FOH step.
    let mut uo = vec![0.0; 2 * m];
    let mut k4 = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let (mut ax, mut xs) = (vec![0.0; n], vec![0.0; n]);
    // One allocation per column (`vec![v; n]` would clone the empty vector without its
    // capacity, and all but one column would grow by doubling).
    let mut y: Vec<Vec<f64>> = (0..outputs.len())
        .map(|_| Vec::with_capacity(steps + 1))
        .collect();
    let mut yk = vec![0.0; outputs.len()];
    let mut t = Vec::with_capacity(steps + 1);
    u(0.0, &mut u0, &mut r0);
    for k in 0..=steps {
        let tk = k as f64 * dt;
        t.push(tk);
        if use_rate {
            uo[..m].copy_from_slice(&u0);
            uo[m..].copy_from_slice(&r0);
            out(cs, &x, &dd, &uo, &[], &mut yk);
        } else {
            out(cs, &x, &dd, &u0, &[], &mut yk);
        }
        for (col, v) in y.iter_mut().zip(yk.iter()) {
            col.push(*v);
        }
        if k == steps {
            break;
        }
        let t1 = (k + 1) as f64 * dt;
        u(t1, &mut u1, &mut r1);
        match &disc {
            Some(z) => {
                if method == Method::Foh {
                    uo[..m].copy_from_slice(&u0);
                    uo[m..].copy_from_slice(&u1);
                    state(z.phi.as_slice(), &x, &gam, &uo, &[], &mut xn);
                } else {
                    state(z.phi.as_slice(), &x, &gam, &u0, &[], &mut xn);
                }
                std::mem::swap(&mut x, &mut xn);
            }
            None => {
                u(tk + 0.5 * dt, &mut um, &mut rm);
                // Lti::rk4_step's arithmetic: f = (A x) + (B u), each a gemv.
                let mut f = |xx: &[f64], uu: &[f64], kk: &mut [f64]| {
                    state(a, xx, &[], &[], &[], &mut ax);
                    state(b, uu, &[], &[], &[], kk);
                    for (ki, ai) in kk.iter_mut().zip(&ax) {
                        *ki += *ai;
                    }
                };
                let [k1, k2, k3, kf] = &mut k4;
                f(&x, &u0, k1);
                for ((s, xi), ki) in xs.iter_mut().zip(&x).zip(k1.iter()) {
                    *s = xi + ki * (dt / 2.0);
                }
                f(&xs, &um, k2);
                for ((s, xi), ki) in xs.iter_mut().zip(&x).zip(k2.iter()) {
                    *s = xi + ki * (dt / 2.0);
                }
                f(&xs, &um, k3);
                for ((s, xi), ki) in xs.iter_mut().zip(&x).zip(k3.iter()) {
                    *s = xi + ki * dt;
                }
                f(&xs, &u1, kf);
                for i in 0..n {
                    x[i] += (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + kf[i]) * (dt / 6.0);
                }
            }
        }
        std::mem::swap(&mut u0, &mut u1);
        std::mem::swap(&mut r0, &mut r1);
        if k % 1024 == 0 && x.iter().any(|v| !v.is_finite()) {
            return Err(SimError::NonFiniteAt(tk));
        }
    }
    if y.iter().any(|col| col.iter().any(|v| !v.is_finite())) {
        return Err(SimError::NonFinite);
    }
    // `u0` holds the inputs at the last sample (the loop ends before the swap).
    let last = lti
        .restore_state(
            &nalgebra::DVector::from_column_slice(&x),
            &nalgebra::DVector::from_column_slice(&u0),
        )
        .as_slice()
        .to_vec();
    if last.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite);
    }
    Ok((
        Response {
            t,
            names: outputs.iter().map(|&o| lti.outputs[o].clone()).collect(),
            units: outputs
                .iter()
                .map(|&o| lti.output_units[o].clone())
                .collect(),
            y,
        },
        last,
    ))
}

/// Why a classical RK4 run of `lti` at step `dt` will blow up, or `None` when it will not:
/// some `lambda dt` lies outside RK4's stability region `|1 + z + z^2/2 + z^3/6 + z^4/24|
/// <= 1` ([`Lti::rk4_stable`]). The message names the eigenvalue that is furthest out and
/// the largest stable step ([`Lti::rk4_max_dt`], rounded down to 4 significant digits so
/// that the step quoted is stable itself). An unstable model is not RK4's fault and gets
/// no warning ([`simulate`] refuses it).
pub fn rk4_warning(lti: &Lti, dt: f64) -> Option<String> {
    if !(dt > 0.0 && dt.is_finite()) || lti.check_stable().is_err() || lti.rk4_stable(dt) {
        return None;
    }
    let worst = lti.eigenvalues().into_iter().max_by(|a, b| {
        let g = |e: &(f64, f64)| crate::lti::rk4_gain_sq(nalgebra::Complex::new(e.0, e.1) * dt);
        g(a).total_cmp(&g(b))
    })?;
    let gain = crate::lti::rk4_gain_sq(nalgebra::Complex::new(worst.0, worst.1) * dt).sqrt();
    let limit = match lti.rk4_max_dt() {
        Some(m) => format!("the largest stable step is {} s", floor_sig4(m)),
        None => "no step is stable".to_string(),
    };
    Some(format!(
        "--dt {dt} s is outside the stability region of RK4 for this model: at its \
         eigenvalue {} {} {}i 1/s, |R(lambda dt)| = {} > 1 (R(z) = 1 + z + z^2/2 + z^3/6 + \
         z^4/24), so the response grows by that factor every step whatever the road; {limit} \
         (zoh and foh are exact at any step)",
        crate::stepinfo::fmt_g(worst.0),
        if worst.1 < 0.0 { "-" } else { "+" },
        crate::stepinfo::fmt_g(worst.1.abs()),
        crate::stepinfo::fmt_g(gain)
    ))
}

/// `v` rounded toward zero to 4 significant digits, as plain decimal text.
fn floor_sig4(v: f64) -> String {
    if !(v > 0.0 && v.is_finite()) {
        return v.to_string();
    }
    let e = v.log10().floor() as i32;
    let decimals = (3 - e).max(0) as usize;
    let scale = 10f64.powi(3 - e);
    let mut f = (v * scale).floor() / scale;
    // log10 can be off by one right at a power of ten.
    if f > v {
        f = ((v * scale).floor() - 1.0) / scale;
    }
    format!("{f:.decimals$}")
}

/// Indices of named outputs (all when `names` is empty).
///
/// # Errors
/// An unknown name, with the list of outputs.
pub fn output_indices(lti: &Lti, names: &[String]) -> Result<Vec<usize>, SimError> {
    if names.is_empty() {
        return Ok((0..lti.outputs.len()).collect());
    }
    names
        .iter()
        .map(|n| lti.output_index(n).map_err(SimError::from))
        .collect()
}

/// Sampled random-road tables, most recent last: synthesising a random road (about a
/// thousand harmonics at every sample) costs far more than simulating a model on it, and
/// sweeps and reports drive many parameter sets over the same road.
static TABLES: Mutex<Vec<(String, Arc<Vec<f64>>)>> = Mutex::new(Vec::new());

/// Tables kept.
const TABLES_KEPT: usize = 32;

/// The samples of one input's profile, from the cache for random roads (the key holds
/// every number they depend on, so a hit is the same table bit for bit).
fn sampled(
    road: &RoadSpec,
    realise: &Realise,
    right: bool,
    delay: f64,
    step: f64,
    count: usize,
    f: impl FnOnce() -> Vec<f64>,
) -> Arc<Vec<f64>> {
    // Only random roads are worth keeping, and only tables up to 8 MB each.
    if !matches!(road.shape, crate::road::Shape::Iso(_)) || count > 1_000_000 {
        return Arc::new(f());
    }
    let key = format!(
        "{:?}|{:?}|{:?}|{right}|{:?}|{:?}|{count}",
        road.shape,
        road.side,
        realise,
        delay.to_bits(),
        step.to_bits()
    );
    if let Ok(c) = TABLES.lock() {
        if let Some((_, t)) = c.iter().find(|(k, _)| *k == key) {
            return Arc::clone(t);
        }
    }
    let t = Arc::new(f());
    if let Ok(mut c) = TABLES.lock() {
        c.push((key, Arc::clone(&t)));
        if c.len() > TABLES_KEPT {
            c.remove(0);
        }
    }
    t
}

/// Simulates a state space driving over a road at constant speed, its road inputs
/// (the first inputs, one per contact) placed by `place`: every road input sees the
/// profile of its track delayed by its distance behind the front-most input; actuator
/// forces are zero.
///
/// # Errors
/// As [`simulate`], plus a non-positive speed and road realisation errors.
pub fn simulate_road(
    place: &Placement,
    lti: &Lti,
    road: &RoadSpec,
    outputs: &[usize],
    run: &RoadRun,
) -> Result<Response, SimError> {
    let v = run.speed;
    if !(v > 0.0 && v.is_finite()) {
        return Err(SimError::Speed(v));
    }
    let nr = place.delay.len();
    let wheelbase = place.delay.iter().copied().fold(0.0, f64::max);
    // The grid is checked before the road is realised: a random road realised over a
    // huge duration is itself too large to build.
    let dt = run.grid.dt;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SimError::Step(dt));
    }
    let steps = (run.grid.duration / run.grid.dt).round();
    if !(steps >= 1.0 && steps * (nr.max(1) as f64) < MAX_VALUES as f64) {
        return Err(SimError::Steps {
            duration: run.grid.duration,
            dt: run.grid.dt,
            steps,
            max: MAX_VALUES,
        });
    }
    let tracks = road.realise(&Realise {
        seed: run.seed,
        tracks: run.tracks,
        dx: v * run.grid.dt,
        length: v * run.grid.duration + wheelbase,
    })?;
    // Heights on a half-step grid (what ZOH, FOH and RK4 read), sampled fast; rates
    // only where an output reads a road velocity.
    let half = 0.5 * dt;
    let count = 2 * steps as usize + 1;
    let realise = Realise {
        seed: run.seed,
        tracks: run.tracks,
        dx: v * run.grid.dt,
        length: v * run.grid.duration + wheelbase,
    };
    let heights: Vec<Arc<Vec<f64>>> = (0..nr)
        .map(|i| {
            sampled(
                road,
                &realise,
                place.right[i],
                place.delay[i],
                v * half,
                count,
                || {
                    place
                        .profile(&tracks, i)
                        .sample(-place.delay[i], v * half, count)
                },
            )
        })
        .collect();
    let rates: Option<Vec<Vec<f64>>> = lti.has_velocity_inputs().then(|| {
        (0..nr)
            .map(|i| {
                let (_, d) =
                    place
                        .profile(&tracks, i)
                        .sample_with_slope(-place.delay[i], v * half, count);
                d.into_iter().map(|x| v * x).collect()
            })
            .collect()
    });
    let u = |t: f64, val: &mut [f64], rate: &mut [f64]| {
        val.iter_mut().for_each(|x| *x = 0.0);
        rate.iter_mut().for_each(|x| *x = 0.0);
        let k = ((t / half).round().max(0.0) as usize).min(count - 1);
        for i in 0..nr {
            val[i] = heights[i][k];
            if let Some(r) = &rates {
                rate[i] = r[i][k];
            }
        }
    };
    simulate(lti, &u, outputs, &run.grid)
}

/// The road heights under each road input over the run (columns named `names`, one
/// per input of `place`, unit m), for plots and checks.
///
/// # Errors
/// A non-positive speed, a bad grid, road realisation errors.
pub fn road_heights(
    place: &Placement,
    names: &[String],
    road: &RoadSpec,
    run: &RoadRun,
) -> Result<Response, SimError> {
    let v = run.speed;
    let Grid { dt, duration, .. } = run.grid;
    if !(v > 0.0 && v.is_finite()) {
        return Err(SimError::Speed(v));
    }
    if !(dt > 0.0 && duration > 0.0 && (duration / dt) < MAX_VALUES as f64) {
        return Err(SimError::Samples {
            duration,
            dt,
            max: MAX_VALUES,
        });
    }
    let nr = place.delay.len();
    let wheelbase = place.delay.iter().copied().fold(0.0, f64::max);
    let tracks = road.realise(&Realise {
        seed: run.seed,
        tracks: run.tracks,
        dx: v * dt,
        length: v * duration + wheelbase,
    })?;
    let steps = (duration / dt).round() as usize;
    let y: Vec<Vec<f64>> = (0..nr)
        .map(|i| {
            let realise = Realise {
                seed: run.seed,
                tracks: run.tracks,
                dx: v * dt,
                length: v * duration + wheelbase,
            };
            sampled(
                road,
                &realise,
                place.right[i],
                place.delay[i],
                v * dt,
                steps + 1,
                || {
                    place
                        .profile(&tracks, i)
                        .sample(-place.delay[i], v * dt, steps + 1)
                },
            )
            .to_vec()
        })
        .collect();
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    Ok(Response {
        t,
        names: names.to_vec(),
        units: vec!["m".into(); nr],
        y,
    })
}

/// The step response of one output to a step of `amplitude` on one input at `t = 0`, on
/// a grid (for plots; [`crate::stepinfo`] computes metrics exactly).
///
/// # Errors
/// As [`simulate`]; a road-velocity input cannot be stepped alone.
pub fn step_response(
    lti: &Lti,
    input: usize,
    amplitude: f64,
    outputs: &[usize],
    grid: &Grid,
) -> Result<Response, SimError> {
    if lti.velocity_of[input].is_some() {
        return Err(SimError::VelocityInput(lti.inputs[input].clone()));
    }
    let k = (0..input).filter(|&j| lti.velocity_of[j].is_none()).count();
    let u = |_t: f64, val: &mut [f64], rate: &mut [f64]| {
        val.iter_mut().for_each(|x| *x = 0.0);
        rate.iter_mut().for_each(|x| *x = 0.0);
        val[k] = amplitude;
    };
    simulate(lti, &u, outputs, grid)
}
