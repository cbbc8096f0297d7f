//! Explicit ODE integrators for right-hand sides with kinks: adaptive Dormand–Prince
//! 5(4) with dense output, event location and hard breakpoints, and fixed-step classic
//! RK4. Generic over [`System`]; nothing here knows about vehicles.
//!
//! # Why not a crate
//! The candidates looked at (docs.rs, December 2026) were `ode_solvers` (Dopri5 and
//! Dop853 with dense output, no event location, state as an nalgebra vector moved by
//! value, so every stage allocates for dynamic sizes), `differential-equations` (events
//! and dense output, but a young API that changed between minor versions, generic state
//! traits that allocate for `DVector`), `diffsol` (implicit solvers and events, heavy
//! dependency tree, built around sparse Jacobians we do not need) and `russell_ode`
//! (solid, but pulls a BLAS/LAPACK system library through `russell_lab`). None of them
//! does what the nonlinear vehicle needs at every kink: *freeze the branch of every
//! `max`/select over a step*, end the step exactly at the located switching time and
//! restart in the other branch, so that no step ever integrates across a kink of the
//! right-hand side, and stop at road edges (hard breakpoints) where the input jumps.
//! With the branch frozen each step integrates a smooth (for our laws: linear) field,
//! which keeps the full order of the method; a solver that merely reports events still
//! steps through the kink with the stages on both sides. The whole integrator is a few
//! hundred lines, runs on caller-owned flat buffers (no heap in the step loop), and the
//! crate registry is not reachable from this build environment anyway. So it is written
//! here, and tested against closed forms below.
//!
//! # Dormand–Prince 5(4)
//! The classic 7-stage pair (Dormand & Prince 1980) with FSAL (the last stage of an
//! accepted step is the first of the next), error `err = ||(y5 - y4) / (atol_i + rtol
//! max(|x_i|, |x1_i|))||_rms`, a PI step-size controller (`h err^(-0.7/5) err_old^(0.4/5)`,
//! safety 0.9, growth 0.2..10, no growth right after a rejection), and the 4th-order
//! continuous extension of Shampine (1986) for output at any time inside a step.
//!
//! # Switches, events and breakpoints
//! A [`System`] has `switch_count()` switching functions `g_i(t, x)`; its right-hand
//! side is evaluated on the *side* `g_i > 0` given to it (the branch is frozen for the
//! whole step). After every accepted step the sign of each `g_i` at the end and at the
//! middle of the step (on the dense output) is compared with its side; on a mismatch the
//! earliest root on the dense output is found by the Illinois method to [`Options::
//! event_tol`] s, the step is taken again to end exactly there, and the side flips
//! ([`Observer::event`]). Breakpoints are times where the system is not smooth in `t`
//! (a road edge): the integration ends a step on each, calls [`System::at_breakpoint`]
//! (impulsive state changes), re-reads every side, and restarts (a fresh derivative).
//! [`System::begin_piece`] tells the system the open interval it is being evaluated on,
//! so that stage evaluations at a piece's end read the input's left limit.

use sprung_exact::fmt::num;

/// A right-hand side with switching functions.
pub trait System {
    /// Number of states.
    fn dim(&self) -> usize;

    /// Number of switching functions (default none).
    fn switch_count(&self) -> usize {
        0
    }

    /// `x' = f(t, x)` with every switch on the branch `side[i]` (`true`: `g_i > 0`).
    fn rhs(&self, t: f64, x: &[f64], side: &[bool], dx: &mut [f64]);

    /// The switching functions at `(t, x)` (default none).
    fn switches(&self, _t: f64, _x: &[f64], _g: &mut [f64]) {}

    /// Switching function `i` alone at `(t, x)`, for root finding (default: all of them,
    /// into `scratch`, of length [`System::switch_count`]).
    fn switch(&self, t: f64, x: &[f64], i: usize, scratch: &mut [f64]) -> f64 {
        self.switches(t, x, scratch);
        scratch[i]
    }

    /// The integration is about to run on `[ta, tb]` (between two breakpoints).
    fn begin_piece(&mut self, _ta: f64, _tb: f64) {}

    /// An impulsive change of the state at breakpoint `t` (default none).
    fn at_breakpoint(&mut self, _t: f64, _x: &mut [f64]) {}
}

/// What the integrators report.
pub trait Observer {
    /// The initial state and sides.
    fn start(&mut self, _t: f64, _x: &[f64], _side: &[bool]) {}
    /// An accepted adaptive step, with its dense output.
    fn step(&mut self, _s: &Dense<'_>) {}
    /// A state of a fixed-step run at time `t` (RK4).
    fn point(&mut self, _t: f64, _x: &[f64]) {}
    /// Switch `index` changed to `side` at time `t`.
    fn event(&mut self, _t: f64, _index: usize, _side: bool) {}
    /// A breakpoint was crossed at `t`; `x` is the state after [`System::at_breakpoint`].
    fn breakpoint(&mut self, _t: f64, _x: &[f64]) {}
}

/// The dense output of one Dormand–Prince step on `[t0, t1]`.
pub struct Dense<'a> {
    /// Start of the step, s.
    pub t0: f64,
    /// End of the step, s.
    pub t1: f64,
    /// The sides the step was integrated on.
    pub side: &'a [bool],
    /// State at `t1`.
    pub x1: &'a [f64],
    r: &'a [f64],
}

impl Dense<'_> {
    /// The state at `t` in `[t0, t1]` (4th-order continuous extension).
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let n = out.len();
        let h = self.t1 - self.t0;
        let th = if h > 0.0 { (t - self.t0) / h } else { 1.0 };
        interp(self.r, n, th, out);
    }
}

impl Dense<'_> {
    /// The step fraction of `t` (where the coefficients of [`Dense::coeffs`] are read).
    #[inline]
    pub fn theta(&self, t: f64) -> f64 {
        let h = self.t1 - self.t0;
        if h > 0.0 {
            (t - self.t0) / h
        } else {
            1.0
        }
    }

    /// The continuous extension's coefficients of component `i`: at step fraction `th`
    /// ([`Dense::theta`]) it is `c0 + th (c1 + th1 (c2 + th (c3 + th1 c4)))`, `th1 = 1 - th`.
    #[inline]
    pub fn coeffs(&self, i: usize) -> [f64; 5] {
        let n = self.x1.len();
        let r = self.r;
        [r[i], r[n + i], r[2 * n + i], r[3 * n + i], r[4 * n + i]]
    }

    /// Components `idx` of the state at `t` (the others of `out` untouched).
    #[inline]
    pub fn eval_some(&self, t: f64, idx: &[usize], out: &mut [f64]) {
        let n = out.len();
        let h = self.t1 - self.t0;
        let th = if h > 0.0 { (t - self.t0) / h } else { 1.0 };
        let th1 = 1.0 - th;
        let r = self.r;
        for &i in idx {
            out[i] = r[i]
                + th * (r[n + i] + th1 * (r[2 * n + i] + th * (r[3 * n + i] + th1 * r[4 * n + i])));
        }
    }
}

fn interp(r: &[f64], n: usize, th: f64, out: &mut [f64]) {
    let th1 = 1.0 - th;
    let (r1, rest) = r.split_at(n);
    let (r2, rest) = rest.split_at(n);
    let (r3, rest) = rest.split_at(n);
    let (r4, r5) = rest.split_at(n);
    let (r5, out) = (&r5[..n], &mut out[..n]);
    for i in 0..n {
        out[i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])));
    }
}

/// Tolerances and limits of [`dopri`].
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance per state (one value for all when of length 1).
    pub atol: Vec<f64>,
    /// Largest step, s (`f64::INFINITY` for none).
    pub h_max: f64,
    /// First step, s (0: chosen from the derivative).
    pub h_init: f64,
    /// Most steps (accepted and rejected) before giving up.
    pub max_steps: usize,
    /// Width to which event times are located, s.
    pub event_tol: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rtol: 1e-8,
            atol: vec![1e-10],
            h_max: f64::INFINITY,
            h_init: 0.0,
            max_steps: 10_000_000,
            event_tol: 1e-13,
        }
    }
}

/// Counts of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand side evaluations.
    pub evaluations: usize,
    /// Located events.
    pub events: usize,
}

/// Why an integration stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OdeError {
    /// Bad tolerances or interval.
    #[error("bad integration settings: {0}")]
    Settings(String),
    /// The step size fell below the resolution of `t`.
    #[error("step size {h_n} s too small at t = {t_n} s (a singularity, or tolerances the arithmetic cannot meet)", h_n = num(*.h), t_n = num(*.t))]
    StepTooSmall {
        /// Time, s.
        t: f64,
        /// Step, s.
        h: f64,
    },
    /// More steps than [`Options::max_steps`].
    #[error("more than {max} steps before t = {t_n} s", t_n = num(*.t))]
    TooManySteps {
        /// Time reached, s.
        t: f64,
        /// The limit.
        max: usize,
    },
    /// The state is not finite.
    #[error("the state is not finite at t = {v0} s", v0 = num(*.0))]
    NonFinite(f64),
}

// Dormand–Prince 5(4) coefficients.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Shampine's dense output.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Working storage of [`dopri`]: allocate once, reuse across runs.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    k: Vec<f64>,
    x: Vec<f64>,
    x1: Vec<f64>,
    tmp: Vec<f64>,
    r: Vec<f64>,
    g0: Vec<f64>,
    g1: Vec<f64>,
    g2: Vec<f64>,
    side: Vec<bool>,
}

impl Workspace {
    fn size(&mut self, n: usize, m: usize) {
        self.k.resize(7 * n, 0.0);
        self.x.resize(n, 0.0);
        self.x1.resize(n, 0.0);
        self.tmp.resize(n, 0.0);
        self.r.resize(5 * n, 0.0);
        self.g0.resize(m, 0.0);
        self.g1.resize(m, 0.0);
        self.g2.resize(m, 0.0);
        self.side.resize(m, false);
    }
}

/// Which sides disagree with the sign of `g`.
#[inline]
fn mismatch(g: f64, side: bool) -> bool {
    (g > 0.0) != side
}

/// Integrates `sys` from `x0` at `t0` to `t1` by Dormand–Prince 5(4), stopping at each
/// breakpoint in `(t0, t1)` (any order; others ignored), reporting to `obs`. Returns the
/// final state in `x0`.
///
/// # Errors
/// Bad settings, a step size that collapses, too many steps, a non-finite state.
#[allow(clippy::too_many_arguments)]
pub fn dopri<S: System, O: Observer>(
    sys: &mut S,
    x0: &mut [f64],
    t0: f64,
    t1: f64,
    breaks: &[f64],
    opts: &Options,
    ws: &mut Workspace,
    obs: &mut O,
) -> Result<Stats, OdeError> {
    let n = sys.dim();
    let m = sys.switch_count();
    if x0.len() != n {
        return Err(OdeError::Settings(format!(
            "{} initial values for {n} states",
            x0.len()
        )));
    }
    if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
        return Err(OdeError::Settings(format!("interval [{t0}, {t1}]")));
    }
    if !(opts.rtol > 0.0 && opts.rtol.is_finite()) {
        return Err(OdeError::Settings(format!("rtol {}", opts.rtol)));
    }
    if !(opts.atol.len() == 1 || opts.atol.len() == n)
        || opts.atol.iter().any(|a| !(*a > 0.0 && a.is_finite()))
    {
        return Err(OdeError::Settings(
            "atol: expected one positive value or one per state".into(),
        ));
    }
    if opts.h_max.is_nan()
        || opts.h_max <= 0.0
        || opts.h_init < 0.0
        || opts.event_tol.is_nan()
        || opts.event_tol <= 0.0
    {
        return Err(OdeError::Settings("h_max, h_init or event_tol".into()));
    }
    ws.size(n, m);
    let mut cuts: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|b| b.is_finite() && *b > t0 && *b < t1)
        .collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts.push(t1);
    let Workspace {
        k,
        x,
        x1,
        tmp,
        r,
        g0,
        g1,
        g2,
        side,
    } = ws;
    x.copy_from_slice(x0);
    let atol = |i: usize| {
        if opts.atol.len() == 1 {
            opts.atol[0]
        } else {
            opts.atol[i]
        }
    };
    let mut st = Stats::default();
    let mut t = t0;
    let mut h = opts.h_init;
    let mut err_old: f64 = 1e-4;
    let mut ta = t0;
    for (piece, &tb) in cuts.iter().enumerate() {
        sys.begin_piece(ta, tb);
        if piece > 0 {
            sys.at_breakpoint(ta, x);
            obs.breakpoint(ta, x);
        }
        // Sides from the signs at the start of the piece.
        sys.switches(t, x, g0);
        for i in 0..m {
            let s = g0[i] > 0.0;
            if piece == 0 {
                side[i] = s;
            } else if s != side[i] {
                side[i] = s;
                st.events += 1;
                obs.event(t, i, s);
            }
        }
        if piece == 0 {
            obs.start(t, x, side);
        }
        let (k1, _) = k.split_at_mut(n);
        sys.rhs(t, x, side, k1);
        st.evaluations += 1;
        if h <= 0.0 {
            h = initial_step(sys, t, x, side, k, tmp, opts, &atol, &mut st);
        }
        h = h.min(opts.h_max);
        let mut zero_flips = 0usize;
        let mut rejected_last = false;
        // Event being landed on: (switch, step that was taken for it).
        let mut target: Option<usize> = None;
        let mut natural = h;
        while t < tb {
            if st.accepted + st.rejected >= opts.max_steps {
                return Err(OdeError::TooManySteps {
                    t,
                    max: opts.max_steps,
                });
            }
            let mut last = false;
            let mut hs = h;
            if target.is_none() && t + 1.01 * hs >= tb {
                hs = tb - t;
                last = true;
            }
            if !hs.is_finite() || hs <= 4.0 * f64::EPSILON * t.abs().max(1e-300) {
                if last || target.is_some() {
                    // The piece end (or an event) is closer than the arithmetic resolves.
                    t = if last { tb } else { t };
                    if let Some(i) = target.take() {
                        side[i] = !side[i];
                        st.events += 1;
                        obs.event(t, i, side[i]);
                    }
                    if last {
                        break;
                    }
                    continue;
                }
                return Err(OdeError::StepTooSmall { t, h: hs });
            }
            let err = stages(sys, t, hs, x, side, k, tmp, x1, n, opts.rtol, &opts.atol);
            st.evaluations += 6;
            if !err.is_finite() {
                if x1.iter().all(|v| v.is_finite()) {
                    return Err(OdeError::NonFinite(t));
                }
                // Overflow in the trial step: shrink hard.
                h = 0.1 * hs;
                st.rejected += 1;
                rejected_last = true;
                target = None;
                continue;
            }
            if err > 1.0 {
                st.rejected += 1;
                h = hs * (0.9 * err.powf(-0.2)).max(0.2);
                rejected_last = true;
                target = None;
                continue;
            }
            // Dense output coefficients.
            dense_coeffs(k, x, x1, hs, n, r);
            // Switches at the end (and middle) of the step.
            let mut event: Option<(usize, f64)> = None;
            if m > 0 && target.is_none() {
                sys.switches(t + hs, x1, g1);
                let mut any = false;
                for i in 0..m {
                    if mismatch(g1[i], side[i]) {
                        any = true;
                    }
                }
                let mut th_hi = 1.0;
                if !any {
                    interp(r, n, 0.5, tmp);
                    sys.switches(t + 0.5 * hs, tmp, g1);
                    if (0..m).any(|i| mismatch(g1[i], side[i])) {
                        any = true;
                        th_hi = 0.5;
                    }
                }
                if any {
                    event = earliest_root(sys, t, hs, th_hi, r, n, side, g0, g1, g2, tmp, opts);
                }
            }
            if let Some((i, te)) = event {
                if te - t <= opts.event_tol || zero_flips > 2 * m + 4 {
                    if zero_flips > 2 * m + 4 {
                        // Chattering at one instant: accept the step as it is.
                    } else {
                        // The switch is already on its new side at the start of the step.
                        side[i] = !side[i];
                        st.events += 1;
                        obs.event(t, i, side[i]);
                        zero_flips += 1;
                        let (k1, _) = k.split_at_mut(n);
                        sys.rhs(t, x, side, k1);
                        st.evaluations += 1;
                        continue;
                    }
                } else {
                    // Take the step again to end exactly at the event.
                    natural = hs;
                    h = te - t;
                    target = Some(i);
                    continue;
                }
            }
            // Accept.
            st.accepted += 1;
            let t_new = if last { tb } else { t + hs };
            obs.step(&Dense {
                t0: t,
                t1: t_new,
                side,
                x1,
                r,
            });
            t = t_new;
            x.copy_from_slice(x1);
            if x.iter().any(|v| !v.is_finite()) {
                return Err(OdeError::NonFinite(t));
            }
            let (k1, rest) = k.split_at_mut(n);
            k1.copy_from_slice(&rest[5 * n..6 * n]);
            let mut fac = 0.9 * err.max(1e-10).powf(-0.7 / 5.0) * err_old.powf(0.4 / 5.0);
            fac = fac.clamp(0.2, 10.0);
            if rejected_last {
                fac = fac.min(1.0);
            }
            err_old = err.max(1e-4);
            rejected_last = false;
            if let Some(i) = target.take() {
                side[i] = !side[i];
                st.events += 1;
                obs.event(t, i, side[i]);
                zero_flips = 0;
                sys.rhs(t, x, side, k1);
                st.evaluations += 1;
                // The step was cut for the event: resume with the last natural proposal.
                h = natural.min(opts.h_max);
            } else {
                zero_flips = 0;
                if last {
                    // Cut at the piece end: keep what the controller would have used.
                    h = (hs * fac).max(h).min(opts.h_max);
                } else {
                    h = (hs * fac).min(opts.h_max);
                }
            }
        }
        t = tb;
        ta = tb;
    }
    x0.copy_from_slice(x);
    Ok(st)
}

#[allow(clippy::too_many_arguments)]
fn initial_step<S: System>(
    sys: &S,
    t: f64,
    x: &[f64],
    side: &[bool],
    k: &mut [f64],
    tmp: &mut [f64],
    opts: &Options,
    atol: &dyn Fn(usize) -> f64,
    st: &mut Stats,
) -> f64 {
    // Hairer, Nørsett & Wanner, Solving ODEs I, II.4: h from ||x|| / ||f||, then a
    // second-derivative estimate.
    let n = x.len();
    let (k1, rest) = k.split_at_mut(n);
    let (k2, _) = rest.split_at_mut(n);
    let sc = |i: usize| atol(i) + opts.rtol * x[i].abs();
    let rms = |v: &dyn Fn(usize) -> f64| {
        ((0..n).map(|i| v(i).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt()
    };
    let d0 = rms(&|i| x[i] / sc(i));
    let d1 = rms(&|i| k1[i] / sc(i));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    for i in 0..n {
        tmp[i] = x[i] + h0 * k1[i];
    }
    sys.rhs(t + h0, tmp, side, k2);
    st.evaluations += 1;
    let d2 = rms(&|i| (k2[i] - k1[i]) / sc(i)) / h0;
    let dm = d1.max(d2);
    let h1 = if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(0.2)
    };
    (100.0 * h0).min(h1).min(opts.h_max)
}

/// One Dormand–Prince step of size `h` from `(t, x)` with `k1` in `k[0..n]`: `x1`,
/// stages `k2..k7` in `k`, returns the scaled error norm.
#[allow(clippy::too_many_arguments)]
#[inline]
fn stages<S: System>(
    sys: &S,
    t: f64,
    h: f64,
    x: &[f64],
    side: &[bool],
    k: &mut [f64],
    tmp: &mut [f64],
    x1: &mut [f64],
    n: usize,
    rtol: f64,
    atol: &[f64],
) -> f64 {
    let (k1, rest) = k.split_at_mut(n);
    let (k2, rest) = rest.split_at_mut(n);
    let (k3, rest) = rest.split_at_mut(n);
    let (k4, rest) = rest.split_at_mut(n);
    let (k5, rest) = rest.split_at_mut(n);
    let (k6, k7) = rest.split_at_mut(n);
    // Every slice of length n, visibly (no bounds checks in the loops below).
    let (x, tmp, x1, k7) = (&x[..n], &mut tmp[..n], &mut x1[..n], &mut k7[..n]);
    for i in 0..n {
        tmp[i] = x[i] + h * A21 * k1[i];
    }
    sys.rhs(t + C2 * h, tmp, side, k2);
    for i in 0..n {
        tmp[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
    }
    sys.rhs(t + C3 * h, tmp, side, k3);
    for i in 0..n {
        tmp[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    }
    sys.rhs(t + C4 * h, tmp, side, k4);
    for i in 0..n {
        tmp[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    }
    sys.rhs(t + C5 * h, tmp, side, k5);
    for i in 0..n {
        tmp[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    }
    sys.rhs(t + h, tmp, side, k6);
    for i in 0..n {
        x1[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
    }
    sys.rhs(t + h, x1, side, k7);
    let mut s = 0.0;
    let one = (atol.len() == 1).then(|| atol[0]);
    for i in 0..n {
        let e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        let a = one.unwrap_or_else(|| atol[i]);
        let sc = a + rtol * x[i].abs().max(x1[i].abs());
        s += (e / sc) * (e / sc);
    }
    (s / n.max(1) as f64).sqrt()
}

fn dense_coeffs(k: &[f64], x: &[f64], x1: &[f64], h: f64, n: usize, r: &mut [f64]) {
    let k1 = &k[0..n];
    let k3 = &k[2 * n..3 * n];
    let k4 = &k[3 * n..4 * n];
    let k5 = &k[4 * n..5 * n];
    let k6 = &k[5 * n..6 * n];
    let k7 = &k[6 * n..7 * n];
    let (r1, rest) = r.split_at_mut(n);
    let (r2, rest) = rest.split_at_mut(n);
    let (r3, rest) = rest.split_at_mut(n);
    let (r4, r5) = rest.split_at_mut(n);
    let (x, x1, r5) = (&x[..n], &x1[..n], &mut r5[..n]);
    for i in 0..n {
        let dy = x1[i] - x[i];
        let bs = h * k1[i] - dy;
        r1[i] = x[i];
        r2[i] = dy;
        r3[i] = bs;
        r4[i] = dy - h * k7[i] - bs;
        r5[i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
    }
}

/// The earliest time in `(t, t + th_hi h]` at which some switch leaves its side, on the
/// dense output: `(switch, time)`, the time just past the crossing (on the new side).
#[allow(clippy::too_many_arguments)]
fn earliest_root<S: System>(
    sys: &S,
    t: f64,
    h: f64,
    th_hi: f64,
    r: &[f64],
    n: usize,
    side: &[bool],
    ga: &mut [f64],
    gb: &mut [f64],
    scratch: &mut [f64],
    tmp: &mut [f64],
    opts: &Options,
) -> Option<(usize, f64)> {
    let m = side.len();
    // Signed so that a crossing goes from <= 0 to > 0 (for side true: from g > 0 to g <= 0).
    let signed = |g: f64, s: bool| if s { -g } else { g };
    let at = |th: f64, g: &mut [f64], tmp: &mut [f64]| {
        interp(r, n, th, tmp);
        sys.switches(t + th * h, tmp, g);
    };
    at(th_hi, gb, tmp);
    at(0.0, ga, tmp);
    let mut best: Option<(usize, f64)> = None;
    let tol = opts.event_tol / h.max(1e-300);
    for i in 0..m {
        if !mismatch(gb[i], side[i]) {
            continue;
        }
        // Bracket [a, b]: not crossed at a (forced at the step start), crossed at b.
        let (mut a, mut b) = (0.0f64, best.map_or(th_hi, |(_, tb)| (tb - t) / h));
        let mut fa = signed(ga[i], side[i]).min(0.0);
        let mut one = |th: f64| {
            interp(r, n, th, tmp);
            sys.switch(t + th * h, tmp, i, scratch)
        };
        let mut fb = {
            let gi = one(b);
            if !mismatch(gi, side[i]) {
                // Crosses only after the current best.
                continue;
            }
            let v = signed(gi, side[i]);
            if side[i] {
                v.max(f64::MIN_POSITIVE)
            } else {
                v
            }
        };
        let mut last_side = 0i8;
        for _ in 0..200 {
            if b - a <= tol {
                break;
            }
            let mut c = if fb - fa > 0.0 {
                b - fb * (b - a) / (fb - fa)
            } else {
                0.5 * (a + b)
            };
            if !(c > a && c < b) {
                c = 0.5 * (a + b);
            }
            // Keep the bracket shrinking at least geometrically.
            let w = b - a;
            c = c.clamp(
                a + 0.01 * w.min(tol.max(w * 1e-3)),
                b - 0.01 * w.min(tol.max(w * 1e-3)),
            );
            let gi = one(c);
            let crossed = mismatch(gi, side[i]);
            let fc = signed(gi, side[i]);
            if crossed {
                b = c;
                fb = if side[i] {
                    fc.max(f64::MIN_POSITIVE)
                } else {
                    fc
                };
                if last_side == 1 {
                    fa *= 0.5;
                }
                last_side = 1;
            } else {
                a = c;
                fa = fc.min(0.0);
                if last_side == -1 {
                    fb *= 0.5;
                }
                last_side = -1;
            }
        }
        let te = t + b * h;
        if best.is_none_or(|(_, tb)| te < tb) {
            best = Some((i, te));
        }
    }
    best
}

/// Classic fixed-step RK4 from `x0` at `t0` for `steps` steps of `dt`; every switch is
/// read at each stage (no frozen sides). Pieces follow `breaks` (a step that ends on a
/// breakpoint reads the input's left limit there); reports every state by
/// [`Observer::point`]. Returns the final state in `x0`.
///
/// # Errors
/// Bad settings or a non-finite state.
#[allow(clippy::too_many_arguments)]
pub fn rk4<S: System, O: Observer>(
    sys: &mut S,
    x0: &mut [f64],
    t0: f64,
    dt: f64,
    steps: usize,
    breaks: &[f64],
    ws: &mut Workspace,
    obs: &mut O,
) -> Result<(), OdeError> {
    let n = sys.dim();
    let m = sys.switch_count();
    if x0.len() != n {
        return Err(OdeError::Settings(format!(
            "{} initial values for {n} states",
            x0.len()
        )));
    }
    if !(dt > 0.0 && dt.is_finite() && t0.is_finite()) {
        return Err(OdeError::Settings(format!("dt {dt}")));
    }
    ws.size(n, m);
    let mut cuts: Vec<f64> = breaks.iter().copied().filter(|b| b.is_finite()).collect();
    cuts.sort_by(f64::total_cmp);
    let Workspace {
        k,
        x,
        tmp,
        g0,
        side,
        ..
    } = ws;
    x.copy_from_slice(x0);
    let t_end = t0 + steps as f64 * dt;
    let piece_of = |t: f64| -> (f64, f64) {
        // The piece containing [t, t + dt) (a breakpoint within rounding of t starts it).
        let eps = 1e-9 * dt;
        let a = cuts
            .iter()
            .rev()
            .find(|&&b| b <= t + eps)
            .copied()
            .unwrap_or(f64::NEG_INFINITY);
        let b = cuts
            .iter()
            .find(|&&b| b > t + eps)
            .copied()
            .unwrap_or(f64::INFINITY);
        (a.max(t0), b.min(t_end.max(t0 + dt)))
    };
    sys.switches(t0, x, g0);
    for i in 0..m {
        side[i] = g0[i] > 0.0;
    }
    obs.start(t0, x, side);
    obs.point(t0, x);
    let mut current = (f64::NAN, f64::NAN);
    for s in 0..steps {
        let t = t0 + s as f64 * dt;
        let p = piece_of(t);
        if p != current {
            if s > 0 && p.0 > current.0 {
                sys.at_breakpoint(p.0, x);
                obs.breakpoint(p.0, x);
            }
            sys.begin_piece(p.0, p.1);
            current = p;
        }
        let (k1, rest) = k.split_at_mut(n);
        let (k2, rest) = rest.split_at_mut(n);
        let (k3, rest) = rest.split_at_mut(n);
        let (k4, _) = rest.split_at_mut(n);
        let mut eval = |tt: f64, xx: &[f64], out: &mut [f64]| {
            sys.switches(tt, xx, g0);
            for i in 0..m {
                side[i] = g0[i] > 0.0;
            }
            sys.rhs(tt, xx, side, out);
        };
        eval(t, x, k1);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * dt * k1[i];
        }
        eval(t + 0.5 * dt, tmp, k2);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * dt * k2[i];
        }
        eval(t + 0.5 * dt, tmp, k3);
        for i in 0..n {
            tmp[i] = x[i] + dt * k3[i];
        }
        eval(t + dt, tmp, k4);
        for i in 0..n {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(OdeError::NonFinite(t + dt));
        }
        obs.point(t0 + (s + 1) as f64 * dt, x);
    }
    x0.copy_from_slice(x);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x'' = -w^2 x.
    struct Osc(f64);
    impl System for Osc {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, x: &[f64], _s: &[bool], dx: &mut [f64]) {
            dx[0] = x[1];
            dx[1] = -self.0 * self.0 * x[0];
        }
    }

    #[derive(Default)]
    struct Log {
        steps: Vec<(f64, f64)>,
        events: Vec<(f64, usize, bool)>,
        samples: Vec<(f64, Vec<f64>)>,
        grid: Vec<f64>,
        points: Vec<(f64, Vec<f64>)>,
    }
    impl Observer for Log {
        fn step(&mut self, s: &Dense<'_>) {
            self.steps.push((s.t0, s.t1));
            for &t in &self.grid {
                if t >= s.t0 && t <= s.t1 {
                    let mut o = vec![0.0; s.x1.len()];
                    s.eval(t, &mut o);
                    self.samples.push((t, o));
                }
            }
        }
        fn event(&mut self, t: f64, i: usize, side: bool) {
            self.events.push((t, i, side));
        }
        fn point(&mut self, t: f64, x: &[f64]) {
            self.points.push((t, x.to_vec()));
        }
    }

    #[test]
    fn harmonic_oscillator_to_1e10_with_dense_output() {
        let w = 3.0;
        let mut x = [1.0, 0.0];
        let opts = Options {
            rtol: 1e-12,
            atol: vec![1e-14],
            ..Options::default()
        };
        let mut log = Log {
            grid: (0..=1000).map(|k| k as f64 * 0.01).collect(),
            ..Log::default()
        };
        let st = dopri(
            &mut Osc(w),
            &mut x,
            0.0,
            10.0,
            &[],
            &opts,
            &mut Workspace::default(),
            &mut log,
        )
        .unwrap();
        assert!((x[0] - (w * 10.0).cos()).abs() < 1e-10, "{}", x[0]);
        assert!((x[1] + w * (w * 10.0).sin()).abs() < 1e-9, "{}", x[1]);
        // Dense output between the steps, at a tolerance where steps are long.
        let mut worst: f64 = 0.0;
        for (t, o) in &log.samples {
            worst = worst.max((o[0] - (w * t).cos()).abs());
        }
        assert!(worst < 1e-10, "dense output error {worst}");
        assert!(st.accepted > 10 && st.rejected < st.accepted);
        // Loose tolerance, long steps: dense output still tracks to about the tolerance.
        let mut log = Log {
            grid: (0..=1000).map(|k| k as f64 * 0.01).collect(),
            ..Log::default()
        };
        let mut x = [1.0, 0.0];
        let opts = Options {
            rtol: 1e-6,
            atol: vec![1e-8],
            ..Options::default()
        };
        dopri(
            &mut Osc(w),
            &mut x,
            0.0,
            10.0,
            &[],
            &opts,
            &mut Workspace::default(),
            &mut log,
        )
        .unwrap();
        let worst = log
            .samples
            .iter()
            .map(|(t, o)| (o[0] - (w * t).cos()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "{worst}");
        let longest = log.steps.iter().map(|(a, b)| b - a).fold(0.0, f64::max);
        assert!(longest > 0.05, "steps {longest}");
    }

    /// A ball on a stiff one-sided floor: x'' = -g + max(0, -k x)/m (contact while x < 0).
    struct Ball {
        g: f64,
        k: f64,
    }
    impl System for Ball {
        fn dim(&self) -> usize {
            2
        }
        fn switch_count(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, x: &[f64], s: &[bool], dx: &mut [f64]) {
            dx[0] = x[1];
            // side true: contact (g = -x > 0).
            dx[1] = -self.g + if s[0] { -self.k * x[0] } else { 0.0 };
        }
        fn switches(&self, _t: f64, x: &[f64], g: &mut [f64]) {
            g[0] = -x[0];
        }
    }

    #[test]
    fn impact_and_release_times_to_1e12() {
        // Dropped from 1 m: free fall to x = 0 at t1 = sqrt(2/g); then contact, a harmonic
        // half wave of w = sqrt(k) from velocity -g t1, leaving at t1 + pi/w with +g t1.
        let (g, k) = (9.81f64, 1e4f64);
        let w = k.sqrt();
        let t1 = (2.0f64 / g).sqrt();
        let v1 = g * t1;
        // In contact: x = -g/k + A cos(w s) + B sin(w s), x(0) = 0, x'(0) = -v1. Release
        // when x returns to 0: solve on the closed form.
        let a = g / k;
        let b = -v1 / w;
        let xc = |s: f64| -a + a * (w * s).cos() + b * (w * s).sin();
        // Root of xc in (pi/(2w), 2 pi/w) by bisection on the closed form.
        let (mut lo, mut hi) = (
            0.5 * std::f64::consts::PI / w,
            1.5 * std::f64::consts::PI / w,
        );
        assert!(xc(lo) < 0.0 && xc(hi) > 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if xc(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let t2 = t1 + 0.5 * (lo + hi);
        let mut x = [1.0, 0.0];
        let opts = Options {
            rtol: 1e-12,
            atol: vec![1e-14],
            ..Options::default()
        };
        let mut log = Log::default();
        dopri(
            &mut Ball { g, k },
            &mut x,
            0.0,
            t2 + 0.01,
            &[],
            &opts,
            &mut Workspace::default(),
            &mut log,
        )
        .unwrap();
        assert_eq!(log.events.len(), 2, "{:?}", log.events);
        let (te1, i1, s1) = log.events[0];
        let (te2, _, s2) = log.events[1];
        assert!(i1 == 0 && s1 && !s2);
        assert!((te1 - t1).abs() < 1e-12, "impact {te1} vs {t1}");
        assert!((te2 - t2).abs() < 1e-12, "release {te2} vs {t2}");
        // No step straddles an event.
        for (a, b) in &log.steps {
            for (te, _, _) in &log.events {
                assert!(!(a < te && te < b), "step [{a}, {b}] straddles {te}");
            }
        }
    }

    /// x' = cos(t) + jump at breakpoints: x' = 1 for t < 1, x' = -1 after (kink in t).
    struct Ramp {
        tb: f64,
        piece: (f64, f64),
    }
    impl System for Ramp {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, _x: &[f64], _s: &[bool], dx: &mut [f64]) {
            // Right-continuous in t; the piece says which side a stage at an edge reads.
            let _ = t;
            dx[0] = if self.piece.1 <= self.tb { 1.0 } else { -1.0 };
        }
        fn begin_piece(&mut self, ta: f64, tb: f64) {
            self.piece = (ta, tb);
        }
    }

    #[test]
    fn breakpoints_end_steps_exactly() {
        let mut x = [0.0];
        let mut log = Log::default();
        dopri(
            &mut Ramp {
                tb: 1.0,
                piece: (0.0, 0.0),
            },
            &mut x,
            0.0,
            3.0,
            &[1.0],
            &Options::default(),
            &mut Workspace::default(),
            &mut log,
        )
        .unwrap();
        // Exact: 1 - 2 = -1, with a handful of steps (the field is constant on each piece).
        assert!((x[0] + 1.0).abs() < 1e-13, "{}", x[0]);
        assert!(log.steps.iter().any(|&(_, b)| b == 1.0));
        assert!(log.steps.len() < 20, "{}", log.steps.len());
    }

    /// x' = -x + sin(3 t), x(0) = 1: x = a e^-t + (sin 3t - 3 cos 3t)/10.
    struct Forced;
    impl System for Forced {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, x: &[f64], _s: &[bool], dx: &mut [f64]) {
            dx[0] = -x[0] + (3.0 * t).sin();
        }
    }
    fn forced_exact(t: f64) -> f64 {
        1.3 * (-t).exp() + ((3.0 * t).sin() - 3.0 * (3.0 * t).cos()) / 10.0
    }

    #[test]
    fn rk4_converges_at_order_4() {
        let err = |steps: usize| {
            let mut x = [1.0];
            rk4(
                &mut Forced,
                &mut x,
                0.0,
                2.0 / steps as f64,
                steps,
                &[],
                &mut Workspace::default(),
                &mut Log::default(),
            )
            .unwrap();
            (x[0] - forced_exact(2.0)).abs()
        };
        let (e1, e2) = (err(50), err(100));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "order {order} ({e1}, {e2})");
    }

    #[test]
    fn dopri_converges_at_order_5() {
        // Fixed steps (h_max = h_init, tolerances loose enough to accept all).
        let err = |steps: usize| {
            let h = 2.0 / steps as f64;
            let mut x = [1.0];
            let opts = Options {
                rtol: 1.0,
                atol: vec![1.0],
                h_max: h,
                h_init: h,
                ..Options::default()
            };
            let mut log = Log::default();
            dopri(
                &mut Forced,
                &mut x,
                0.0,
                2.0,
                &[],
                &opts,
                &mut Workspace::default(),
                &mut log,
            )
            .unwrap();
            assert_eq!(log.steps.len(), steps);
            (x[0] - forced_exact(2.0)).abs()
        };
        let (e1, e2) = (err(20), err(40));
        let order = (e1 / e2).log2();
        assert!((order - 5.0).abs() < 0.2, "order {order} ({e1}, {e2})");
    }

    #[test]
    fn bad_settings_are_errors() {
        let mut x = [1.0, 0.0];
        let ws = &mut Workspace::default();
        let o = Options {
            rtol: -1.0,
            ..Options::default()
        };
        assert!(dopri(
            &mut Osc(1.0),
            &mut x,
            0.0,
            1.0,
            &[],
            &o,
            ws,
            &mut Log::default()
        )
        .is_err());
        let o = Options::default();
        assert!(dopri(
            &mut Osc(1.0),
            &mut x,
            1.0,
            0.0,
            &[],
            &o,
            ws,
            &mut Log::default()
        )
        .is_err());
        assert!(dopri(
            &mut Osc(1.0),
            &mut [0.0],
            0.0,
            1.0,
            &[],
            &o,
            ws,
            &mut Log::default()
        )
        .is_err());
        let o = Options {
            max_steps: 3,
            ..Options::default()
        };
        assert!(matches!(
            dopri(
                &mut Osc(1.0),
                &mut x,
                0.0,
                100.0,
                &[],
                &o,
                ws,
                &mut Log::default()
            ),
            Err(OdeError::TooManySteps { .. })
        ));
    }
}
