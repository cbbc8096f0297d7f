//! Time responses of models with nonlinear elements: tyre lift-off, bump and rebound
//! stops, asymmetric and tabulated dampers.
//!
//! A quarter car written as numbers whose tyre lifts off: dropped 0.1 m, the wheel leaves
//! the road for a located interval, where the linear model would pull it down.
//!
//! ```
//! use nalgebra::DMatrix;
//! use sprung_ride::lti::Lti;
//! use sprung_ride::nonlinear::{self, ElementData, Law, NlMethod, Plant};
//! // State [xs, xu, xs', xu'], input [y]: 500 kg on 50 kg, ks 20 kN/m, cs 2 kN s/m,
//! // a tyre of 200 kN/m carrying the static load (ms + mu) g.
//! let (ms, mu, ks, cs, kt) = (500.0, 50.0, 2e4, 2e3, 2e5);
//! let a = DMatrix::from_row_slice(4, 4, &[
//!     0.0, 0.0, 1.0, 0.0,
//!     0.0, 0.0, 0.0, 1.0,
//!     -ks / ms, ks / ms, -cs / ms, cs / ms,
//!     ks / mu, -(ks + kt) / mu, cs / mu, -cs / mu,
//! ]);
//! let b = DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 0.0, kt / mu]);
//! let lti = Lti::new(a, b, DMatrix::identity(2, 4), DMatrix::zeros(2, 1)).unwrap();
//! // The tyre's compression is y - xu; its force acts on the wheel through w.
//! let tyre = ElementData {
//!     name: "tyre".into(),
//!     law: Law::LiftOff { ft0: (ms + mu) * 9.81, k: kt, d: 0.0 },
//!     cx: vec![0.0, -1.0, 0.0, 0.0],
//!     cu: vec![1.0],
//!     cdx: vec![0.0, 0.0, 0.0, -1.0],
//!     cdu: vec![0.0],
//!     w: vec![0.0, 0.0, 0.0, 1.0 / mu],
//!     dy: vec![0.0, 0.0],
//! };
//! let plant = Plant::new(&lti, vec![tyre], vec![]).unwrap();
//! // The road drops 0.1 m at t = 0 (its rate is zero away from the edge).
//! let drop = |_t: f64, v: &mut [f64], r: &mut [f64]| {
//!     v[0] = -0.1;
//!     r[0] = 0.0;
//! };
//! let run = nonlinear::simulate(&plant, &drop, &[], &[0, 1], 1e-3, 1.0, NlMethod::default())
//!     .unwrap();
//! let tyre = &run.summary.elements[0];
//! // Airborne for a few tens of milliseconds, the contact force never below zero.
//! assert!(tyre.active_s > 0.01 && tyre.active_s < 0.2, "{}", tyre.active_s);
//! assert!(tyre.contact_force.unwrap().0 >= 0.0);
//! ```
//!
//! # The system
//! The derivation gives the linearisation at static equilibrium (stops open, tyres in
//! contact, the damper slopes of [`Law::linear`]) as the state space `x' = A x + B u`,
//! `y = C x + D u` of [`Lti`], and for every nonlinear element its compression
//! `c = cx . x + cu . u`, its rate `c' = cdx . x + cdu . u` and the correction
//! `force - (k_lin c + d_lin c')` of its law, which acts through `w` on the states and
//! `dy` on the outputs:
//!
//! `x' = A x + B u + sum_e w_e corr_e(c_e, c'_e)`,
//! `y = C x + D u + sum_e dy_e corr_e(c_e, c'_e) + y0`.
//!
//! # Branches
//! Every law is piecewise linear in `(c, c')`; its kinks are the zeros of its switching
//! functions (the lift-off argument `ft0 + k c + d c'`, the stop penetration `c - gap` or
//! `-c - gap`, the damper rate `c'`, the rate minus each inner knot of a table). The
//! integrator ([`crate::ode`]) holds every branch fixed over a step, so each step
//! integrates a linear field; when a switching function changes sign the step is cut
//! at its root (located on the dense output) and the branch flips there. No step
//! straddles a kink, and the located times are the exact contact, lift-off and stop
//! times that the summaries add up.
//!
//! # Inputs
//! The road is evaluated at each stage time (never held over a step): height and
//! velocity under every road input from [`Placement::at`]. Its edges (a step, the start
//! and end of each bump, per wheel with its wheelbase delay, [`Profile::breakpoints`](crate::road::Profile::breakpoints)) are
//! hard breakpoints: no step crosses one, and a stage at a piece's end reads the
//! left limit of the road (the piece's own formula).
//!
//! # Road edges
//! A jump `dh` of a road whose velocity is an input (a damper or a damped tyre touches
//! it) is the limit of ever steeper ramps, and it moves the velocities at once by the
//! impulse that each element's law allows (derived in `sprung_laws`, "Road edges"):
//! `B_v dh` of the linear part (the linearisation's damping, as the linear path does,
//! [`Lti::eliminate_velocity_inputs`]) plus, for every nonlinear element, `w_e`
//! times [`Law::correction_impulse`] of `s_e = cdu_e . dh` (its compression's change
//! through the road velocities). Through a damped tyre that lifts off, a step up pushes
//! with `d s` and a step down pulls with nothing (the linear `B_v dh` alone would pull
//! the wheel down through a tyre carrying 0 N); an asymmetric damper gives the
//! coefficient of the branch the edge drives; a table its end slope. A start from rest on
//! a raised road is the same edge at `t = 0`. A kink of the road (its slope jumps, its
//! height does not) is a breakpoint only: `dh = 0`, no jump.
//!
//! # Methods
//! [`NlMethod::Dopri`] (the default, `--method dopri`): adaptive Dormand–Prince 5(4)
//! at `rtol` (default [`DEFAULT_RTOL`]) and `atol` (default `rtol` times
//! [`ATOL_SCALE`] in the state's unit), output on the requested uniform grid from the
//! dense output (the sample times are exact, the step sizes independent of them).
//! [`NlMethod::Rk4`]: classic RK4 on the output grid, the road read at the stage times,
//! every branch read at every stage (the kinks inside a step are not located: RK4 at 1 ms
//! is about 6e-6 m off on the quarter car's road step, as the peer's RK4). A road edge
//! that falls on a grid instant ends a step (its stage there reads the left limit); one
//! between grid instants is not resolved: that step reads the piece it starts on,
//! extended. ZOH and FOH are exact only for the linearisation and are refused
//! ([`NlError::Method`]).
//!
//! # Accuracy (`analysis/tests/nonlinear.rs` against the scipy reference of the peers)
//! At the default `rtol` 1e-8 every signal of every reference case (quarter car step
//! up and down, full car bump under both or the left wheels) is within 2.3e-9 of its
//! peak, every contact and stop interval end within 6e-11 s of the reference's events,
//! and the energy balance closes to 2e-12 of the work.
//!
//! # Speed
//! With every branch frozen the field is affine: the integrator's right-hand side is the
//! linear part with each kinematic group's correction folded into the rows it acts on
//! (rebuilt when a side changes), one small dense kernel ([`crate::kernel`]) on the lower
//! rows of a second-order state space; the switching functions are one affine map of
//! `(x, u)`. The road is read directly and held on pieces where it is flat; nothing is
//! allocated per step or per evaluation ([`Plant::rhs`] keeps the element-by-element
//! form as the reference; figures in `analysis/benches/nonlinear.rs` and BENCHMARKS.md).

use nalgebra::DMatrix;

use crate::lti::Lti;
use crate::ode::{self, Dense, Observer, OdeError, Options, Stats, System};
use crate::road::{Placement, Realise, RoadSpec, TrackPair};
use crate::sim::{Grid, Method, Response, RoadRun, Signals, SimError, MAX_VALUES};

pub use sprung_laws::Law;

/// Default relative tolerance of [`NlMethod::Dopri`].
pub const DEFAULT_RTOL: f64 = 1e-8;

/// Default absolute tolerance as a multiple of the relative one (m, rad, m/s, rad/s).
pub const ATOL_SCALE: f64 = 1e-3;

/// Integration method of a nonlinear model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NlMethod {
    /// Adaptive Dormand–Prince 5(4), dense output, event location.
    Dopri {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (state units).
        atol: f64,
    },
    /// Classic RK4 at the output step.
    Rk4,
}

impl Default for NlMethod {
    fn default() -> Self {
        NlMethod::Dopri {
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_RTOL * ATOL_SCALE,
        }
    }
}

/// Why a nonlinear simulation cannot be run.
#[derive(Debug, thiserror::Error)]
pub enum NlError {
    /// A method that is exact only for the linearisation.
    #[error("--method {0} is exact only for linear models; this model has nonlinear elements ({1}): use dopri (adaptive, the default) or rk4 with --dt")]
    Method(String, String),
    /// A tolerance that is not a positive finite number.
    #[error("--{0} {1}: expected a positive tolerance")]
    Tolerance(&'static str, f64),
    /// The model's nonlinear data do not fit its state space.
    #[error("nonlinear element `{0}`: {1}")]
    Shape(String, String),
    /// From the time grid, the road or the state space.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// From the integrator.
    #[error(transparent)]
    Ode(#[from] OdeError),
    /// The model is too stiff for the explicit Dormand–Prince integrator over this run.
    #[error("{}", stiff_message(.0))]
    Stiff(Box<Stiffness>),
}

/// What makes a run too stiff for Dormand–Prince: its fastest pole and the steps it forces.
#[derive(Clone, Debug, PartialEq)]
pub struct Stiffness {
    /// The fastest eigenvalue of the linear part, 1/s.
    pub eigenvalue: nalgebra::Complex<f64>,
    /// The coordinate (or state) its eigenvector moves most.
    pub moves: String,
    /// The largest step Dormand–Prince can take for it (see [`Plant::stiffness`]), s.
    pub h_stable: f64,
    /// Steps that the run would take at that step.
    pub steps: f64,
    /// The most steps allowed.
    pub max_steps: usize,
    /// Where the integrator stopped, when it ran into the limit (else it was not started).
    pub stopped_at: Option<f64>,
    /// Whether the model is linear (then `--method zoh` is exact at any step).
    pub linear: bool,
    /// The largest stable RK4 step for the linear part, s.
    pub rk4_dt: Option<f64>,
}

/// The message of [`NlError::Stiff`].
fn stiff_message(s: &Stiffness) -> String {
    use sprung_exact::fmt::num;
    let l = s.eigenvalue;
    let hz = l.norm() / (2.0 * std::f64::consts::PI);
    let what = if l.im == 0.0 {
        format!("a real pole at {} 1/s ({} Hz)", num(l.re), num(hz))
    } else {
        format!(
            "a mode at {} Hz (eigenvalue {} {} {}i 1/s)",
            num(hz),
            num(l.re),
            if l.im < 0.0 { '-' } else { '+' },
            num(l.im.abs())
        )
    };
    let at = match s.stopped_at {
        Some(t) => format!(
            "it stopped at the limit of {} steps at t = {} s",
            num(s.max_steps as f64),
            num(t)
        ),
        None => format!(
            "about {} steps, more than the limit of {}, so it was not started",
            num(s.steps.ceil()),
            num(s.max_steps as f64)
        ),
    };
    let rk4 = s
        .rk4_dt
        .map(|h| format!("--method rk4 with --dt at most {} s", num(h)));
    let fix = match (s.linear, rk4) {
        (true, Some(r)) => {
            format!("use --method zoh (exact at any --dt for this linear model) or {r}")
        }
        (true, None) => "use --method zoh (exact at any --dt for this linear model)".to_string(),
        (false, Some(r)) => format!("use {r}"),
        (false, None) => "use --method rk4 with a small --dt".to_string(),
    };
    format!(
        "stiff: the fastest mode of the model, {what}, mostly `{}`, limits Dormand-Prince (--method dopri) to steps of about {} s: {at}; {fix}, or check the parameters that make this mode so fast",
        s.moves,
        num(s.h_stable),
    )
}

/// Dormand–Prince 5(4)'s stability limit `|h lambda|` on the negative real axis.
const DOPRI_STABLE: f64 = 3.3;

/// A sparse vector: (index, value) pairs.
#[derive(Clone, Debug, Default, PartialEq)]
struct Sparse {
    idx: Vec<usize>,
    val: Vec<f64>,
    pairs: Vec<(usize, f64)>,
}

impl Sparse {
    fn of(v: &[f64]) -> Sparse {
        let mut s = Sparse::default();
        for (i, &x) in v.iter().enumerate() {
            if x != 0.0 {
                s.idx.push(i);
                s.val.push(x);
                s.pairs.push((i, x));
            }
        }
        s
    }

    #[inline]
    fn dot(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for &(i, v) in &self.pairs {
            s += v * x[i];
        }
        s
    }

    #[inline]
    fn axpy(&self, a: f64, y: &mut [f64]) {
        for &(i, v) in &self.pairs {
            y[i] += a * v;
        }
    }
}

/// A sparse matrix by rows.
#[derive(Clone, Debug, Default, PartialEq)]
struct Csr {
    start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl Csr {
    fn of(m: &DMatrix<f64>) -> Csr {
        let mut c = Csr {
            start: vec![0],
            ..Csr::default()
        };
        for r in 0..m.nrows() {
            for j in 0..m.ncols() {
                let v = m[(r, j)];
                if v != 0.0 {
                    c.col.push(j);
                    c.val.push(v);
                }
            }
            c.start.push(c.col.len());
        }
        c
    }

    /// The dense matrix with `ncols` columns.
    fn dense(&self, ncols: usize) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.start.len() - 1, ncols);
        for r in 0..self.start.len() - 1 {
            for k in self.start[r]..self.start[r + 1] {
                m[(r, self.col[k])] = self.val[k];
            }
        }
        m
    }

    /// `y = M x` (`add`: `y += M x`).
    #[inline]
    fn mul(&self, x: &[f64], y: &mut [f64], add: bool) {
        for (r, yr) in y.iter_mut().enumerate() {
            let (a, b) = (self.start[r], self.start[r + 1]);
            let mut s = if add { *yr } else { 0.0 };
            for k in a..b {
                s += self.val[k] * x[self.col[k]];
            }
            *yr = s;
        }
    }
}

/// One nonlinear element of a [`Plant`].
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// Its name in the model.
    pub name: String,
    /// Its force law.
    pub law: Law,
    cx: Sparse,
    cu: Sparse,
    cdx: Sparse,
    cdu: Sparse,
    w: Sparse,
    /// Weights on the plant's outputs (index into [`Lti::outputs`]).
    dy: Sparse,
    /// Linearisation (stiffness, damping).
    lin: (f64, f64),
    /// First switching function.
    sw0: usize,
    /// Number of switching functions.
    ns: usize,
    /// The group of elements on the same kinematic rows.
    group: usize,
}

/// Elements on the same rows (a corner's damper and stops): the stretch is computed once.
#[derive(Clone, Debug, PartialEq)]
struct Group {
    cx: Sparse,
    cu: Sparse,
    cdx: Sparse,
    cdu: Sparse,
    w: Sparse,
    members: Vec<usize>,
}

impl Group {
    #[inline]
    fn stretch(&self, x: &[f64], u: &[f64]) -> (f64, f64) {
        (
            self.cx.dot(x) + self.cu.dot(u),
            self.cdx.dot(x) + self.cdu.dot(u),
        )
    }

    /// Adds `a` times the compression row plus `b` times the rate row into row `r` of
    /// two column-major blocks with `rows` rows: the state part into `x`, the input part
    /// into `u` (the affine map `a c + b c'` of a law's linear piece).
    fn scatter(&self, a: f64, b: f64, r: usize, rows: usize, x: &mut [f64], u: &mut [f64]) {
        for &(i, v) in &self.cx.pairs {
            x[i * rows + r] += a * v;
        }
        for &(i, v) in &self.cdx.pairs {
            x[i * rows + r] += b * v;
        }
        for &(i, v) in &self.cu.pairs {
            u[i * rows + r] += a * v;
        }
        for &(i, v) in &self.cdu.pairs {
            u[i * rows + r] += b * v;
        }
    }
}

/// The lower blocks of a second-order state space, column-major.
#[derive(Clone, Debug, PartialEq)]
struct Second {
    nq: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    w: Vec<f64>,
}

impl Second {
    fn of(lti: &Lti, groups: &[Group]) -> Option<Second> {
        let n = lti.n();
        if !n.is_multiple_of(2) {
            return None;
        }
        let nq = n / 2;
        for i in 0..nq {
            for j in 0..n {
                if lti.a[(i, j)] != if j == nq + i { 1.0 } else { 0.0 } {
                    return None;
                }
            }
            if lti.b.row(i).iter().any(|v| *v != 0.0) {
                return None;
            }
        }
        if groups.iter().any(|g| g.w.idx.iter().any(|&i| i < nq)) {
            return None;
        }
        let col = |m: &DMatrix<f64>| {
            let mut v = Vec::with_capacity(m.ncols() * nq);
            for j in 0..m.ncols() {
                for r in 0..nq {
                    v.push(m[(nq + r, j)]);
                }
            }
            v
        };
        let mut w = vec![0.0; groups.len() * nq];
        for (g, gr) in groups.iter().enumerate() {
            for (i, v) in gr.w.idx.iter().zip(&gr.w.val) {
                w[g * nq + i - nq] = *v;
            }
        }
        Some(Second {
            nq,
            a: col(&lti.a),
            b: col(&lti.b),
            w,
        })
    }
}

/// `y += m v` for a column-major block of `y.len()` rows.
#[inline]
fn gaxpy(m: &[f64], v: &[f64], y: &mut [f64]) {
    let r = y.len();
    for (col, &vj) in m.chunks_exact(r).zip(v) {
        if vj != 0.0 {
            for (yi, mi) in y.iter_mut().zip(col) {
                *yi += mi * vj;
            }
        }
    }
}

/// Where each state-space input comes from: a source's value or rate.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Feed {
    Value(usize),
    Rate(usize),
    Zero,
}

/// What an element is, for summaries.
fn kind(law: &Law) -> &'static str {
    match law {
        Law::LiftOff { .. } => "tyre",
        Law::Stop {
            compression: true, ..
        } => "bump_stop",
        Law::Stop { .. } => "rebound_stop",
        Law::Asymmetric { .. } | Law::Table { .. } => "damper",
    }
}

/// The rows of `A`, `B` that the frozen-branch field of [`Plant::fold`] changes: all of
/// them, or the lower half of a second-order state space (the upper half is `x' = v`).
/// Column-major, `rows` values per column.
#[derive(Clone, Debug, PartialEq)]
struct Lower {
    /// First row.
    off: usize,
    rows: usize,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Lower {
    fn of(lti: &Lti, second: bool) -> Lower {
        let n = lti.n();
        let off = if second { n / 2 } else { 0 };
        let col = |m: &DMatrix<f64>| {
            let mut v = Vec::with_capacity(m.ncols() * (n - off));
            for j in 0..m.ncols() {
                for r in off..n {
                    v.push(m[(r, j)]);
                }
            }
            v
        };
        Lower {
            off,
            rows: n - off,
            a: col(&lti.a),
            b: col(&lti.b),
        }
    }
}

/// The right-hand side with every branch frozen, folded into one affine field of the
/// changed rows: `x'[off..] = J x + G u + h` (column-major, [`Lower`]'s layout), and
/// `x'[..off] = x[off..2 off]`. Rebuilt when a side changes.
struct Folded {
    side: Vec<bool>,
    valid: bool,
    j: Vec<f64>,
    g: Vec<f64>,
    h: Vec<f64>,
    kernel: crate::kernel::Affine,
}

/// The linear system and the nonlinear elements of a model, flattened for the
/// integrator (sparse rows, no allocation per evaluation).
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    n: usize,
    nu: usize,
    a: Csr,
    b: Csr,
    c: Csr,
    d: Csr,
    y0: Vec<f64>,
    /// The nonlinear elements.
    pub elements: Vec<Element>,
    switches: usize,
    /// For each input: `Some(j)` when it is the velocity of displacement input `j`.
    velocity_of: Vec<Option<usize>>,
    /// `B_v` columns by source input: the state jump per unit jump of the source.
    jump: Vec<(usize, Vec<f64>)>,
    /// State names (those of the [`Lti`]).
    states: Vec<String>,
    /// Per group whose rate reads a road velocity: the group and its rate's terms
    /// `(source index, coefficient)`, `s = sum coefficient dh[source]` at an edge.
    edge: Vec<(usize, Vec<(usize, f64)>)>,
    /// Output names and units (those of the [`Lti`]).
    pub outputs: Vec<String>,
    /// Output units.
    pub output_units: Vec<String>,
    /// Indices of the non-velocity inputs (what a [`Signals`] function writes).
    sources: Vec<usize>,
    groups: Vec<Group>,
    /// Second-order form (`A = [[0, I], [A21, A22]]`, `B = [[0], [B2]]`): the lower
    /// blocks column by column (`nq` values per column) and each group's `w` lower half;
    /// `None` for a general state space (then `a`, `b`, `w` by rows).
    second: Option<Second>,
    feed: Vec<Feed>,
    /// Per output: the elements whose correction it reads, with their weights.
    out_elems: Vec<Vec<(usize, f64)>>,
    /// Per output that is the contact force of a lift-off tyre: the tyre's switching
    /// function (its row in `switch_rows`, positive in the air), where the output is
    /// exactly 0; in contact it is clamped at 0.
    clamp: Vec<Option<usize>>,
    /// Per switching function: its element and its index among the element's.
    owner: Vec<(usize, usize)>,
    /// The rows of `A`, `B` that the elements act on, for [`Plant::fold`].
    lower: Lower,
    /// Every switching function as an affine map of `(x, u)`.
    switch_rows: SwitchRows,
}

/// The switching functions, each affine in `(c, c')` and so in `(x, u)`: `g = g0 + Gx x +
/// Gu u`, `Gx`, `Gu` column-major with one row per switch (for the dense kernel), and
/// each row's nonzero terms in the kernel's order (for one switch alone: the same sum,
/// so the same sign).
#[derive(Clone, Debug, Default, PartialEq)]
struct SwitchRows {
    g0: Vec<f64>,
    gx: Vec<f64>,
    gu: Vec<f64>,
    /// Per row: `(x terms, u terms)`.
    terms: Vec<(Terms, Terms)>,
}

impl SwitchRows {
    fn of(elements: &[Element], groups: &[Group], m: usize, n: usize, nu: usize) -> SwitchRows {
        let mut s = SwitchRows {
            g0: vec![0.0; m],
            gx: vec![0.0; m * n],
            gu: vec![0.0; m * nu],
            terms: Vec::with_capacity(m),
        };
        for el in elements {
            let g = &groups[el.group];
            for k in 0..el.ns {
                let (s0, sc, sd) = el.law.switch_affine(k);
                let r = el.sw0 + k;
                s.g0[r] = s0;
                g.scatter(sc, sd, r, m, &mut s.gx, &mut s.gu);
            }
        }
        for r in 0..m {
            let row = |mat: &[f64], cols: usize| -> Vec<(usize, f64)> {
                (0..cols)
                    .map(|j| (j, mat[j * m + r]))
                    .filter(|(_, v)| *v != 0.0)
                    .collect()
            };
            s.terms.push((row(&s.gx, n), row(&s.gu, nu)));
        }
        s
    }

    /// Every switch into `g`.
    #[inline]
    fn all(&self, x: &[f64], u: &[f64], g: &mut [f64]) {
        crate::kernel::affine(g.len())(&self.gx, x, &self.gu, u, &self.g0, g);
    }

    /// Switch `r` alone: the kernel's sum without its zero terms (which add nothing
    /// to a finite sum but the sign of a zero).
    #[inline]
    fn one(&self, r: usize, x: &[f64], u: &[f64]) -> f64 {
        let (tx, tu) = &self.terms[r];
        let mut s = self.g0[r];
        for &(j, v) in tx {
            s += v * x[j];
        }
        for &(j, v) in tu {
            s += v * u[j];
        }
        s
    }
}

/// Nonzero terms of a row: (index, coefficient).
type Terms = Vec<(usize, f64)>;

/// Data of one nonlinear element in the state space's coordinates (dense vectors).
#[derive(Clone, Debug, PartialEq)]
pub struct ElementData {
    /// Name.
    pub name: String,
    /// Law.
    pub law: Law,
    /// `c = cx . x + cu . u`.
    pub cx: Vec<f64>,
    /// See `cx`.
    pub cu: Vec<f64>,
    /// `c' = cdx . x + cdu . u`.
    pub cdx: Vec<f64>,
    /// See `cdx`.
    pub cdu: Vec<f64>,
    /// `x' += w corr`.
    pub w: Vec<f64>,
    /// `y += dy corr`, one per output of the [`Lti`].
    pub dy: Vec<f64>,
}

impl Plant {
    /// A plant from a state space and its nonlinear elements; `y0` is the constant added
    /// to each output (empty for none).
    ///
    /// # Errors
    /// Vectors whose lengths do not fit the state space.
    pub fn new(lti: &Lti, elements: Vec<ElementData>, y0: Vec<f64>) -> Result<Plant, NlError> {
        let n = lti.n();
        let nu = lti.b.ncols();
        let p = lti.c.nrows();
        let mut out = Vec::with_capacity(elements.len());
        let mut sw = 0;
        for e in elements {
            let bad = e.cx.len() != n
                || e.cdx.len() != n
                || e.w.len() != n
                || e.cu.len() != nu
                || e.cdu.len() != nu
                || e.dy.len() != p;
            if bad {
                return Err(NlError::Shape(
                    e.name,
                    format!("vectors do not fit {n} states, {nu} inputs, {p} outputs"),
                ));
            }
            if let Law::Table { points, .. } = &e.law {
                if points.len() < 2
                    || points
                        .windows(2)
                        .any(|w| w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater))
                {
                    return Err(NlError::Shape(
                        e.name,
                        "a table needs at least two points with increasing rates".into(),
                    ));
                }
            }
            let ns = e.law.switch_count();
            out.push(Element {
                ns,
                group: 0,
                lin: e.law.linear(),
                cx: Sparse::of(&e.cx),
                cu: Sparse::of(&e.cu),
                cdx: Sparse::of(&e.cdx),
                cdu: Sparse::of(&e.cdu),
                w: Sparse::of(&e.w),
                dy: Sparse::of(&e.dy),
                sw0: sw,
                name: e.name,
                law: e.law,
            });
            sw += ns;
        }
        if !(y0.is_empty() || y0.len() == p) {
            return Err(NlError::Shape(
                "y0".into(),
                format!("{} values for {p} outputs", y0.len()),
            ));
        }
        // Group the elements that share all their rows.
        let mut groups: Vec<Group> = Vec::new();
        for (k, el) in out.iter_mut().enumerate() {
            let same = |g: &Group| {
                g.cx == el.cx && g.cu == el.cu && g.cdx == el.cdx && g.cdu == el.cdu && g.w == el.w
            };
            match groups.iter().position(same) {
                Some(g) => {
                    groups[g].members.push(k);
                    el.group = g;
                }
                None => {
                    el.group = groups.len();
                    groups.push(Group {
                        cx: el.cx.clone(),
                        cu: el.cu.clone(),
                        cdx: el.cdx.clone(),
                        cdu: el.cdu.clone(),
                        w: el.w.clone(),
                        members: vec![k],
                    });
                }
            }
        }
        let switch_rows = SwitchRows::of(&out, &groups, sw, n, nu);
        let sources: Vec<usize> = (0..nu).filter(|&j| lti.velocity_of[j].is_none()).collect();
        let feed = (0..nu)
            .map(|j| match lti.velocity_of[j] {
                Some(src) => sources
                    .iter()
                    .position(|&s| s == src)
                    .map_or(Feed::Zero, Feed::Rate),
                None => sources
                    .iter()
                    .position(|&s| s == j)
                    .map_or(Feed::Zero, Feed::Value),
            })
            .collect();
        let owner: Vec<(usize, usize)> = out
            .iter()
            .enumerate()
            .flat_map(|(e, el)| (0..el.ns).map(move |k| (e, k)))
            .collect();
        let mut out_elems = vec![Vec::new(); p];
        for (k, el) in out.iter().enumerate() {
            for (o, w) in el.dy.idx.iter().zip(&el.dy.val) {
                out_elems[*o].push((k, *w));
            }
        }
        let jump = lti
            .velocity_of
            .iter()
            .enumerate()
            .filter_map(|(j, v)| v.map(|src| (src, lti.b.column(j).iter().copied().collect())))
            .collect();
        let edge = groups
            .iter()
            .enumerate()
            .filter_map(|(gi, g)| {
                let terms: Vec<(usize, f64)> = g
                    .cdu
                    .pairs
                    .iter()
                    .filter_map(|&(j, c)| {
                        let src = lti.velocity_of[j]?;
                        sources.iter().position(|&s| s == src).map(|k| (k, c))
                    })
                    .collect();
                (!terms.is_empty()).then_some((gi, terms))
            })
            .collect();
        let y0 = if y0.is_empty() { vec![0.0; p] } else { y0 };
        // The load of a lift-off tyre (its static load plus its force, the whole
        // correction) is `max(0, ...)` exactly; in the air its terms cancel only to
        // rounding (a few 1e-13 N), so there it is the exact 0 the law gives, read from
        // the tyre's own switching function (the one the integrator locates lift-off
        // by); in contact it is clamped at zero.
        let clamp = (0..p)
            .map(|o| {
                if y0[o] == 0.0 {
                    return None;
                }
                out_elems[o].iter().find_map(|&(k, w)| {
                    (out[k].law.has_load() && out[k].ns == 1 && (w - 1.0).abs() < 1e-12)
                        .then_some(out[k].sw0)
                })
            })
            .collect();
        Ok(Plant {
            clamp,
            n,
            nu,
            a: Csr::of(&lti.a),
            b: Csr::of(&lti.b),
            c: Csr::of(&lti.c),
            d: Csr::of(&lti.d),
            y0,
            elements: out,
            switches: sw,
            velocity_of: lti.velocity_of.clone(),
            jump,
            states: lti.states.clone(),
            edge,
            outputs: lti.outputs.clone(),
            output_units: lti.output_units.clone(),
            sources,
            lower: Lower::of(lti, Second::of(lti, &groups).is_some()),
            switch_rows,
            second: Second::of(lti, &groups),
            owner,
            groups,
            feed,
            out_elems,
        })
    }

    /// The stiffness of a Dormand–Prince run of `duration` s at relative tolerance `rtol`
    /// and at most `max_steps` steps: the pole of the linear part that forces the smallest
    /// step, the state its eigenvector moves most, and the steps it forces. Every pole
    /// limits the step to Dormand–Prince's stability limit `3.3 / |lambda|`; a lightly
    /// damped pair (damping ratio below 0.5, which a step or a road keeps ringing) also to
    /// the accuracy limit `3 rtol^(1/5) / |lambda|` (the error per step grows as
    /// `(h |lambda|)^5`; the factor 3 is measured on a quarter car with a tyre of 1e16 N/m).
    pub fn stiffness(&self, duration: f64, rtol: f64, max_steps: usize) -> Option<Stiffness> {
        let lti = Lti::new(
            self.a.dense(self.n),
            DMatrix::zeros(self.n, 0),
            DMatrix::zeros(0, self.n),
            DMatrix::zeros(0, 0),
        )
        .ok()?;
        let limit = |&(re, im): &(f64, f64)| {
            let mag = re.hypot(im);
            let ringing = im != 0.0 && -re < 0.5 * mag;
            let h = DOPRI_STABLE / mag;
            if ringing {
                h.min(3.0 * rtol.powf(0.2) / mag)
            } else {
                h
            }
        };
        let ev = lti.eigenvalues();
        let worst = ev
            .iter()
            .filter(|e| e.0.hypot(e.1) > 0.0)
            .min_by(|x, y| limit(x).total_cmp(&limit(y)))?;
        let h_stable = limit(worst);
        let (re, im) = *worst;
        let lambda = nalgebra::Complex::new(re, im.abs());
        let mag = lambda.norm();
        if !(mag.is_finite() && mag > 0.0) {
            return None;
        }
        let ac = lti.a.map(|x| nalgebra::Complex::new(x, 0.0));
        let v = crate::modes::eigenvector(&ac, lambda, mag);
        let k = (0..v.len())
            .max_by(|&i, &j| v[i].norm().total_cmp(&v[j].norm()))
            .unwrap_or(0);
        let name = self.states.get(k).cloned().unwrap_or_default();
        let moves = name.strip_suffix('\'').unwrap_or(&name).to_string();
        Some(Stiffness {
            eigenvalue: lambda,
            moves,
            h_stable,
            steps: duration / h_stable,
            max_steps,
            stopped_at: None,
            linear: !self.is_nonlinear(),
            rk4_dt: lti.rk4_max_dt(),
        })
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of switching functions.
    pub fn switch_count(&self) -> usize {
        self.switches
    }

    /// Whether the model has nonlinear elements.
    pub fn is_nonlinear(&self) -> bool {
        !self.elements.is_empty()
    }

    /// Names of the nonlinear elements, for messages.
    pub fn element_names(&self) -> String {
        self.elements
            .iter()
            .map(|e| e.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The summed correction (law force minus linearisation) of the elements of one
    /// kinematic row at `(x, u)`, each on its branches in `side`.
    #[inline]
    fn group_correction(&self, g: &Group, x: &[f64], u: &[f64], side: &[bool]) -> f64 {
        let (c, cd) = g.stretch(x, u);
        let mut corr = 0.0;
        for &e in &g.members {
            let el = &self.elements[e];
            let f = el.law.force_on(c, cd, &side[el.sw0..el.sw0 + el.ns]);
            corr += f - (el.lin.0 * c + el.lin.1 * cd);
        }
        corr
    }

    /// Compression and rate of element `e` at `(x, u)`.
    #[inline]
    pub fn stretch(&self, e: usize, x: &[f64], u: &[f64]) -> (f64, f64) {
        let el = &self.elements[e];
        (el.cx.dot(x) + el.cu.dot(u), el.cdx.dot(x) + el.cdu.dot(u))
    }

    /// The deviation force of element `e` (its law at the actual branch).
    pub fn force(&self, e: usize, x: &[f64], u: &[f64]) -> f64 {
        let (c, cd) = self.stretch(e, x, u);
        self.elements[e].law.force(c, cd)
    }

    /// `x' = f(x, u)` with each element on the branch `side`.
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], side: &[bool], dx: &mut [f64]) {
        if let Some(s) = &self.second {
            let (up, low) = dx.split_at_mut(s.nq);
            up.copy_from_slice(&x[s.nq..]);
            low.iter_mut().for_each(|v| *v = 0.0);
            gaxpy(&s.a, x, low);
            gaxpy(&s.b, u, low);
            for (gi, g) in self.groups.iter().enumerate() {
                let corr = self.group_correction(g, x, u, side);
                if corr != 0.0 {
                    for (yi, wi) in low.iter_mut().zip(&s.w[gi * s.nq..(gi + 1) * s.nq]) {
                        *yi += wi * corr;
                    }
                }
            }
            return;
        }
        self.a.mul(x, dx, false);
        self.b.mul(u, dx, true);
        for g in &self.groups {
            let corr = self.group_correction(g, x, u, side);
            if corr != 0.0 {
                g.w.axpy(corr, dx);
            }
        }
    }

    /// The frozen-branch field of `side` into `f` (see [`Folded`]): each group's
    /// correction `sum (f0 + fc c + fd c') - (k_lin c + d_lin c')`, with `c`, `c'` linear in
    /// `x`, `u`, added to the rows of `A`, `B` it acts on.
    fn fold(&self, side: &[bool], f: &mut Folded) {
        let lo = &self.lower;
        let rows = lo.rows;
        f.j.clear();
        f.j.extend_from_slice(&lo.a);
        f.g.clear();
        f.g.extend_from_slice(&lo.b);
        f.h.clear();
        f.h.resize(rows, 0.0);
        for g in &self.groups {
            let (mut f0, mut fc, mut fd) = (0.0, 0.0, 0.0);
            for &e in &g.members {
                let el = &self.elements[e];
                let (a0, ac, ad) = el.law.affine_on(&side[el.sw0..el.sw0 + el.ns]);
                f0 += a0;
                fc += ac - el.lin.0;
                fd += ad - el.lin.1;
            }
            if f0 == 0.0 && fc == 0.0 && fd == 0.0 {
                continue;
            }
            for &(r, w) in &g.w.pairs {
                let Some(r) = r.checked_sub(lo.off) else {
                    continue;
                };
                f.h[r] += w * f0;
                g.scatter(w * fc, w * fd, r, rows, &mut f.j, &mut f.g);
            }
        }
        f.side.clear();
        f.side.extend_from_slice(side);
        f.valid = true;
    }

    fn folded(&self) -> Folded {
        Folded {
            side: Vec::with_capacity(self.switches),
            valid: false,
            j: Vec::with_capacity(self.lower.a.len()),
            g: Vec::with_capacity(self.lower.b.len()),
            h: Vec::with_capacity(self.lower.rows),
            kernel: crate::kernel::affine2(self.lower.rows),
        }
    }

    /// `x' = f(x, u)` on the frozen-branch field `f` (kept up to date with `side`).
    #[inline]
    fn rhs_folded(&self, f: &mut Folded, x: &[f64], u: &[f64], side: &[bool], dx: &mut [f64]) {
        if !f.valid || f.side != side {
            self.fold(side, f);
        }
        let off = self.lower.off;
        let (up, low) = dx.split_at_mut(off);
        up.copy_from_slice(&x[off..2 * off]);
        (f.kernel)(&f.j, x, &f.g, u, &f.h, low);
    }

    /// `x' = f(x, u)` on the actual branches.
    pub fn rhs_actual(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.a.mul(x, dx, false);
        self.b.mul(u, dx, true);
        for g in &self.groups {
            let (c, cd) = g.stretch(x, u);
            let corr: f64 = g
                .members
                .iter()
                .map(|&e| self.elements[e].law.correction(c, cd))
                .sum();
            g.w.axpy(corr, dx);
        }
    }

    /// Every switching function at `(x, u)`.
    #[inline]
    pub fn switches(&self, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.switch_rows.all(x, u, &mut g[..self.switches]);
    }

    /// Switching function `i` alone at `(x, u)`.
    #[inline]
    pub fn switch_one(&self, x: &[f64], u: &[f64], i: usize) -> f64 {
        self.switch_rows.one(i, x, u)
    }

    /// The correction and the deviation force of every element at `(x, u)` (actual
    /// branches).
    fn element_forces(&self, x: &[f64], u: &[f64], corr: &mut [f64], force: &mut [f64]) {
        for g in &self.groups {
            let (c, cd) = g.stretch(x, u);
            for &e in &g.members {
                let law = &self.elements[e].law;
                force[e] = law.force(c, cd);
                corr[e] = law.correction(c, cd);
            }
        }
    }

    /// Output `o` at `(x, u)` from the corrections of every element.
    #[inline]
    fn output_with(&self, o: usize, x: &[f64], u: &[f64], corr: &[f64]) -> f64 {
        let row = |m: &Csr, v: &[f64]| {
            let mut s = 0.0;
            for k in m.start[o]..m.start[o + 1] {
                s += m.val[k] * v[m.col[k]];
            }
            s
        };
        let mut y = row(&self.c, x) + row(&self.d, u) + self.y0[o];
        for &(e, w) in &self.out_elems[o] {
            y += w * corr[e];
        }
        match self.clamp[o] {
            Some(r) if self.switch_rows.one(r, x, u) >= 0.0 => 0.0,
            Some(_) => y.max(0.0),
            None => y,
        }
    }

    /// Output `o` at `(x, u)` on the actual branches.
    pub fn output(&self, o: usize, x: &[f64], u: &[f64]) -> f64 {
        let m = self.elements.len();
        let (mut corr, mut force) = (vec![0.0; m], vec![0.0; m]);
        self.element_forces(x, u, &mut corr, &mut force);
        self.output_with(o, x, u, &corr)
    }

    /// The number of sources: the inputs that are not road velocities (road
    /// displacements, then actuators), the values and rates a signal writes.
    pub fn source_count(&self) -> usize {
        self.sources.len()
    }

    /// The full input vector (velocity inputs from the rates of their sources) from the
    /// values and rates of the non-velocity inputs.
    #[inline]
    fn assemble(&self, val: &[f64], rate: &[f64], u: &mut [f64]) {
        for (uj, f) in u.iter_mut().zip(&self.feed) {
            *uj = match *f {
                Feed::Value(k) => val[k],
                Feed::Rate(k) => rate[k],
                Feed::Zero => 0.0,
            };
        }
    }

    /// The state jump at a road edge where the sources jump by `dh` (right limit minus
    /// left limit, one per source): `B_v dh` plus each nonlinear element's
    /// [`Law::correction_impulse`] along its weights (see "Road edges" above).
    pub fn edge_jump(&self, dh: &[f64], x: &mut [f64]) {
        for (src, col) in &self.jump {
            if let Some(k) = self.sources.iter().position(|s| s == src) {
                let h = dh.get(k).copied().unwrap_or(0.0);
                if h != 0.0 {
                    for (xi, bi) in x.iter_mut().zip(col) {
                        *xi += bi * h;
                    }
                }
            }
        }
        for (gi, terms) in &self.edge {
            let s: f64 = terms
                .iter()
                .map(|&(k, c)| c * dh.get(k).copied().unwrap_or(0.0))
                .sum();
            if s == 0.0 {
                continue;
            }
            let g = &self.groups[*gi];
            let p: f64 = g
                .members
                .iter()
                .map(|&e| self.elements[e].law.correction_impulse(s))
                .sum();
            if p != 0.0 {
                g.w.axpy(p, x);
            }
        }
    }
}

/// Half-width of the band at a piece's ends inside which inputs are read at the band's
/// edge and extrapolated with their rate (the left / right limit of the piece), s.
const EDGE: f64 = 1e-10;

/// A road under every road input, read directly (the road path of [`simulate_road`]).
struct RoadSrc<'a> {
    place: &'a Placement,
    tracks: &'a TrackPair,
    v: f64,
}

impl RoadSrc<'_> {
    /// Source `k` is road input `k` (zero beyond the road inputs): height and velocity.
    #[inline]
    fn write(&self, t: f64, val: &mut [f64], rate: &mut [f64]) {
        let nr = self.place.delay.len();
        for (k, (vk, rk)) in val.iter_mut().zip(rate.iter_mut()).enumerate() {
            if k < nr {
                let p = self.place.profile(self.tracks, k);
                let (h, s) = p.eval(self.v * t - self.place.delay[k]);
                *vk = h;
                *rk = s * self.v;
            } else {
                *vk = 0.0;
                *rk = 0.0;
            }
        }
    }

    /// Whether every source is constant (zero rate) at every time in `[t0, t1]`.
    fn constant_on(&self, t0: f64, t1: f64, m: usize) -> bool {
        let nr = self.place.delay.len();
        (0..m.min(nr)).all(|k| {
            let d = self.place.delay[k];
            self.place
                .profile(self.tracks, k)
                .is_flat_on(self.v * t0 - d, self.v * t1 - d)
        })
    }
}

/// Where the inputs come from.
#[derive(Clone, Copy)]
enum Src<'a> {
    Signals(Signals<'a>),
    Road(&'a RoadSrc<'a>),
}

/// Inputs over time, read piece by piece.
struct Inputs<'a> {
    plant: &'a Plant,
    u: Src<'a>,
    /// Scratch: values, rates of the sources.
    val: std::cell::RefCell<(Vec<f64>, Vec<f64>)>,
}

impl Inputs<'_> {
    /// The time a read at `t` inside the piece `[ta, tb]` is taken at (its one-sided
    /// limits at the ends).
    #[inline]
    fn clamped(t: f64, piece: (f64, f64)) -> f64 {
        let (ta, tb) = piece;
        let lo = ta + EDGE;
        let hi = tb - EDGE;
        if hi > lo {
            t.clamp(lo, hi)
        } else {
            0.5 * (ta + tb)
        }
    }

    /// The full input vector at `t` inside the piece `[ta, tb]` (its one-sided limits at
    /// the ends).
    fn at(&self, t: f64, piece: (f64, f64), u: &mut [f64]) {
        let tc = Self::clamped(t, piece);
        let mut s = self.val.borrow_mut();
        let (val, rate) = &mut *s;
        self.raw(tc, val, rate);
        if tc != t {
            let dt = t - tc;
            for (v, r) in val.iter_mut().zip(rate.iter()) {
                *v += dt * r;
            }
        }
        self.plant.assemble(val, rate, u);
    }

    /// Whether the inputs are constant over the piece `[ta, tb]` (known for roads).
    fn constant_on(&self, piece: (f64, f64)) -> bool {
        match self.u {
            Src::Signals(_) => false,
            Src::Road(r) => {
                let (a, b) = (Self::clamped(piece.0, piece), Self::clamped(piece.1, piece));
                r.constant_on(a, b, self.plant.sources.len())
            }
        }
    }

    /// The right-continuous sources at `t` (no piece).
    #[inline]
    fn raw(&self, t: f64, val: &mut [f64], rate: &mut [f64]) {
        match self.u {
            Src::Signals(u) => u(t, val, rate),
            Src::Road(r) => r.write(t, val, rate),
        }
    }
}

/// What [`Driven`] keeps between evaluations.
struct DrivenState {
    u: Vec<f64>,
    /// `(t, piece)` that `u` was read at (stages 6 and 7 of a step and the switch check at
    /// its end share one time).
    u_at: (f64, f64, f64),
    /// The inputs are constant over the current piece: `u` holds them.
    held: bool,
    fold: Folded,
}

/// The plant driven by its inputs: what the integrator sees.
struct Driven<'a> {
    inp: Inputs<'a>,
    piece: (f64, f64),
    st: std::cell::RefCell<DrivenState>,
}

impl Driven<'_> {
    #[inline]
    fn inputs(&self, st: &mut DrivenState, t: f64) {
        if st.held {
            return;
        }
        let key = (t, self.piece.0, self.piece.1);
        if st.u_at != key {
            self.inp.at(t, self.piece, &mut st.u);
            st.u_at = key;
        }
    }
}

impl System for Driven<'_> {
    fn dim(&self) -> usize {
        self.inp.plant.n
    }

    fn switch_count(&self) -> usize {
        self.inp.plant.switches
    }

    #[inline]
    fn rhs(&self, t: f64, x: &[f64], side: &[bool], dx: &mut [f64]) {
        let mut st = self.st.borrow_mut();
        let st = &mut *st;
        self.inputs(st, t);
        self.inp.plant.rhs_folded(&mut st.fold, x, &st.u, side, dx);
    }

    #[inline]
    fn switches(&self, t: f64, x: &[f64], g: &mut [f64]) {
        let mut st = self.st.borrow_mut();
        self.inputs(&mut st, t);
        self.inp.plant.switches(x, &st.u, g);
    }

    #[inline]
    fn switch(&self, t: f64, x: &[f64], i: usize, _scratch: &mut [f64]) -> f64 {
        let mut st = self.st.borrow_mut();
        self.inputs(&mut st, t);
        self.inp.plant.switch_one(x, &st.u, i)
    }

    fn begin_piece(&mut self, ta: f64, tb: f64) {
        self.piece = (ta, tb);
        let st = self.st.get_mut();
        st.u_at = (f64::NAN, f64::NAN, f64::NAN);
        st.held = false;
        if self.inp.constant_on(self.piece) {
            self.inp.at(0.5 * (ta + tb), self.piece, &mut st.u);
            st.held = true;
        }
    }

    fn at_breakpoint(&mut self, t: f64, x: &mut [f64]) {
        let p = self.inp.plant;
        if p.jump.is_empty() {
            return;
        }
        // The jump of each source across t: right limit minus left limit (each read
        // EDGE away and carried to t along its rate). At a kink the two limits agree to
        // rounding of the height: a difference within that is no jump.
        let m = p.sources.len();
        let (mut v0, mut r0) = (vec![0.0; m], vec![0.0; m]);
        let (mut v1, mut r1) = (vec![0.0; m], vec![0.0; m]);
        self.inp.raw(t - EDGE, &mut v0, &mut r0);
        self.inp.raw(t + EDGE, &mut v1, &mut r1);
        let dh: Vec<f64> = (0..m)
            .map(|k| {
                let (a, b) = (v0[k] + EDGE * r0[k], v1[k] - EDGE * r1[k]);
                let round = 8.0 * f64::EPSILON * (v0[k].abs() + v1[k].abs());
                if (b - a).abs() <= round {
                    0.0
                } else {
                    b - a
                }
            })
            .collect();
        p.edge_jump(&dh, x);
    }
}

/// A time interval, s.
pub type Interval = (f64, f64);

/// What happened to one nonlinear element over a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ElementSummary {
    /// Element name.
    pub name: String,
    /// `tyre`, `bump_stop`, `rebound_stop` or `damper`.
    pub kind: &'static str,
    /// Tyre: time in the air; stop: time engaged; damper: time in compression, s.
    pub active_s: f64,
    /// The intervals that add up to `active_s`, from the located events, s.
    pub intervals: Vec<Interval>,
    /// Smallest deviation force on the output grid, N.
    pub min_force: f64,
    /// Largest deviation force on the output grid, N.
    pub max_force: f64,
    /// Largest `|force|` on the output grid, N (a stop's peak force).
    pub peak_force: f64,
    /// Tyre only: the smallest and largest total contact force on the output grid, N.
    pub contact_force: Option<(f64, f64)>,
}

/// Summary of a nonlinear run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Per element.
    pub elements: Vec<ElementSummary>,
    /// Largest `|body_acc|` on the output grid and its time, when the model has that
    /// output.
    pub peak_body_acc: Option<(f64, f64)>,
    /// Integrator counts.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Right-hand side evaluations.
    pub evaluations: usize,
    /// Located branch changes.
    pub events: usize,
}

/// A nonlinear response: the sampled outputs and the summary.
#[derive(Clone, Debug, PartialEq)]
pub struct NlResponse {
    /// Samples on the output grid.
    pub response: Response,
    /// Events and extremes.
    pub summary: Summary,
    /// The state at the last sample (`[q; q']`, deviations from static equilibrium), the
    /// initial state of a run that continues this one ([`simulate_from`]).
    pub final_state: Vec<f64>,
}

/// Collects samples on the uniform grid and the branch history.
struct Collect<'a> {
    inp: &'a Inputs<'a>,
    cuts: Vec<f64>,
    t_end: f64,
    dt: f64,
    steps: usize,
    next: usize,
    outputs: &'a [usize],
    /// Samples: per requested output.
    y: Vec<Vec<f64>>,
    /// Per requested output: the state it is, when it is one (a coordinate).
    direct: Vec<Option<usize>>,
    /// Extremes for the summary (forces, body acceleration) on every sample.
    extremes: bool,
    /// The state components the samples read (all when `extremes`).
    need: Vec<usize>,
    /// Every requested output is a state and nothing else is sampled: those states.
    plain: Option<Vec<usize>>,
    /// Scratch: the dense output's basis at one step's samples.
    ths: Vec<[f64; 4]>,
    /// Whether the samples read the inputs and the element corrections.
    need_u: bool,
    need_corr: bool,
    /// Per element: min and max force.
    forces: Vec<(f64, f64)>,
    body: Option<usize>,
    body_peak: (f64, f64),
    /// Per switch: side history (time, side), starting with the initial side.
    history: Vec<Vec<(f64, bool)>>,
    xs: Vec<f64>,
    us: Vec<f64>,
    corr: Vec<f64>,
    force: Vec<f64>,
}

impl<'a> Collect<'a> {
    #[allow(clippy::too_many_arguments)]
    fn new(
        inp: &'a Inputs<'a>,
        cuts: Vec<f64>,
        t_end: f64,
        dt: f64,
        steps: usize,
        outputs: &'a [usize],
        extremes: bool,
    ) -> Collect<'a> {
        let p = inp.plant;
        let body = p.outputs.iter().position(|o| o == "body_acc");
        let mut rows: Vec<usize> = outputs.to_vec();
        if extremes {
            rows.extend(body);
        }
        let mut need_u = extremes;
        let mut need_corr = extremes;
        let mut mark = vec![extremes; p.n];
        for &o in &rows {
            for k in p.c.start[o]..p.c.start[o + 1] {
                mark[p.c.col[k]] = true;
            }
            need_u |= p.d.start[o + 1] > p.d.start[o];
            if !p.out_elems[o].is_empty() {
                need_u = true;
                need_corr = true;
            }
        }
        if need_corr {
            for g in &p.groups {
                for &i in g.cx.idx.iter().chain(&g.cdx.idx) {
                    mark[i] = true;
                }
            }
        }
        let m = p.elements.len();
        let direct: Vec<Option<usize>> = outputs
            .iter()
            .map(|&o| {
                let (a, b) = (p.c.start[o], p.c.start[o + 1]);
                let unit = b == a + 1
                    && p.c.val[a] == 1.0
                    && p.d.start[o + 1] == p.d.start[o]
                    && p.out_elems[o].is_empty()
                    && p.y0[o] == 0.0;
                unit.then(|| p.c.col[a])
            })
            .collect();
        let plain = if extremes {
            None
        } else {
            direct.iter().copied().collect::<Option<Vec<usize>>>()
        };
        Collect {
            plain,
            ths: Vec::new(),
            inp,
            cuts,
            t_end,
            dt,
            steps,
            next: 0,
            outputs,
            y: (0..outputs.len())
                .map(|_| Vec::with_capacity(steps + 1))
                .collect(),
            direct,
            extremes,
            need: (0..p.n).filter(|&i| mark[i]).collect(),
            need_u,
            need_corr,
            forces: vec![(f64::INFINITY, f64::NEG_INFINITY); m],
            body,
            body_peak: (0.0, 0.0),
            history: Vec::new(),
            xs: vec![0.0; p.n],
            us: vec![0.0; p.nu],
            corr: vec![0.0; m],
            force: vec![0.0; m],
        }
    }

    fn piece(&self, t: f64) -> (f64, f64) {
        // The piece whose half-open interval [ta, tb) holds t (the last one is closed).
        let mut ta = 0.0;
        for &c in &self.cuts {
            if t < c {
                return (ta, c);
            }
            ta = c;
        }
        (ta, self.t_end)
    }

    fn sample(&mut self, t: f64, x: &[f64]) {
        let p = self.inp.plant;
        if self.need_u {
            let piece = self.piece(t);
            self.inp.at(t, piece, &mut self.us);
        }
        let u = &self.us;
        if self.need_corr {
            p.element_forces(x, u, &mut self.corr, &mut self.force);
        }
        for ((col, &o), d) in self.y.iter_mut().zip(self.outputs).zip(&self.direct) {
            col.push(match d {
                Some(i) => x[*i],
                None => p.output_with(o, x, u, &self.corr),
            });
        }
        if self.extremes {
            for (f, v) in self.forces.iter_mut().zip(&self.force) {
                f.0 = f.0.min(*v);
                f.1 = f.1.max(*v);
            }
            if let Some(b) = self.body {
                let v = p.output_with(b, x, u, &self.corr);
                if v.abs() > self.body_peak.0.abs() {
                    self.body_peak = (v, t);
                }
            }
        }
        self.next += 1;
    }

    fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }
}

impl Observer for Collect<'_> {
    fn start(&mut self, t: f64, _x: &[f64], side: &[bool]) {
        self.history = side.iter().map(|&s| vec![(t, s)]).collect();
    }

    fn step(&mut self, s: &Dense<'_>) {
        if let Some(idx) = &self.plain {
            // States only: the step's samples column by column from the dense output.
            self.ths.clear();
            while self.next <= self.steps {
                let tk = self.time(self.next);
                let last = self.next == self.steps && s.t1 >= self.t_end;
                if tk < s.t0 || !(tk < s.t1 || last) {
                    break;
                }
                // The continuous extension's basis at the sample:
                // x = c0 + th c1 + th th1 c2 + th^2 th1 c3 + th^2 th1^2 c4.
                let th = s.theta(tk.min(s.t1));
                let b2 = th * (1.0 - th);
                let b3 = b2 * th;
                self.ths.push([th, b2, b3, b3 * (1.0 - th)]);
                self.next += 1;
            }
            for (col, &i) in self.y.iter_mut().zip(idx) {
                let c = s.coeffs(i);
                col.extend(
                    self.ths
                        .iter()
                        .map(|b| c[0] + (b[0] * c[1] + b[1] * c[2]) + (b[2] * c[3] + b[3] * c[4])),
                );
            }
            return;
        }
        let mut xs = std::mem::take(&mut self.xs);
        while self.next <= self.steps {
            let tk = self.time(self.next);
            let last = self.next == self.steps && s.t1 >= self.t_end;
            if tk < s.t0 || !(tk < s.t1 || last) {
                break;
            }
            s.eval_some(tk.min(s.t1), &self.need, &mut xs);
            self.sample(tk, &xs);
        }
        self.xs = xs;
    }

    fn point(&mut self, t: f64, x: &[f64]) {
        if self.next <= self.steps {
            self.sample(t, x);
        }
    }

    fn event(&mut self, t: f64, index: usize, side: bool) {
        if let Some(h) = self.history.get_mut(index) {
            h.push((t, side));
        }
    }
}

/// The intervals of `[t0, t1]` on which a switch was on side `true`.
fn intervals(h: &[(f64, bool)], t1: f64) -> Vec<Interval> {
    let mut out: Vec<Interval> = Vec::new();
    let mut on: Option<f64> = None;
    for &(t, s) in h {
        match (on, s) {
            (None, true) => on = Some(t),
            (Some(a), false) => {
                if t > a {
                    out.push((a, t));
                }
                on = None;
            }
            _ => {}
        }
    }
    if let Some(a) = on {
        if t1 > a {
            out.push((a, t1));
        }
    }
    out
}

/// Checks a grid as the linear path does; returns the number of steps.
fn check_grid(dt: f64, duration: f64, outputs: usize) -> Result<usize, NlError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SimError::Step(dt).into());
    }
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(SimError::Duration(duration).into());
    }
    let steps = (duration / dt).round();
    if steps < 1.0 || (steps + 1.0) * (outputs.max(1) as f64) > MAX_VALUES as f64 {
        return Err(SimError::TooManyValues {
            duration,
            dt,
            steps,
            outputs,
            max: MAX_VALUES,
        }
        .into());
    }
    Ok(steps as usize)
}

/// Simulates the plant from rest (static equilibrium) under input signals, on the grid
/// `0, dt, .., duration`.
///
/// `u(t, value, rate)` writes every input that is not a road velocity and its time
/// derivative (as [`crate::sim::simulate`] takes them; here the rates also drive the
/// velocity inputs). `breaks` are the times where the signals are not smooth. `outputs`
/// index [`Plant::outputs`].
///
/// # Errors
/// A bad grid or tolerance, an integrator failure, a non-finite response.
pub fn simulate(
    plant: &Plant,
    u: Signals<'_>,
    breaks: &[f64],
    outputs: &[usize],
    dt: f64,
    duration: f64,
    method: NlMethod,
) -> Result<NlResponse, NlError> {
    simulate_with(plant, u, breaks, outputs, dt, duration, method, true)
}

/// As [`simulate`]; without `extremes` the summary has the located intervals only (its
/// forces and `peak_body_acc` are not sampled: `NaN` and `None`), and the samples read
/// only the state components the outputs need.
///
/// # Errors
/// As [`simulate`].
#[allow(clippy::too_many_arguments)]
pub fn simulate_with(
    plant: &Plant,
    u: Signals<'_>,
    breaks: &[f64],
    outputs: &[usize],
    dt: f64,
    duration: f64,
    method: NlMethod,
    extremes: bool,
) -> Result<NlResponse, NlError> {
    simulate_from(
        plant,
        &[],
        u,
        breaks,
        outputs,
        dt,
        duration,
        method,
        extremes,
    )
}

/// As [`simulate_with`], from the state `x0` (`[q; q']`, deviations from static
/// equilibrium; empty: rest) at `t = 0-`: the inputs' jump from zero to their values at
/// `t = 0` (a road that starts raised) acts on it as on rest ([`Plant::edge_jump`]).
///
/// # Errors
/// As [`simulate`], and an `x0` of the wrong length or not finite.
#[allow(clippy::too_many_arguments)]
pub fn simulate_from(
    plant: &Plant,
    x0: &[f64],
    u: Signals<'_>,
    breaks: &[f64],
    outputs: &[usize],
    dt: f64,
    duration: f64,
    method: NlMethod,
    extremes: bool,
) -> Result<NlResponse, NlError> {
    if !x0.is_empty() && (x0.len() != plant.n || x0.iter().any(|v| !v.is_finite())) {
        return Err(SimError::InitialState {
            expected: plant.n,
            found: x0.len(),
        }
        .into());
    }
    run_src(
        plant,
        x0,
        Src::Signals(u),
        breaks,
        outputs,
        dt,
        duration,
        method,
        extremes,
    )
}

/// [`simulate_with`] on any source of inputs, from `x0` (empty: rest).
#[allow(clippy::too_many_arguments)]
fn run_src(
    plant: &Plant,
    x0: &[f64],
    u: Src<'_>,
    breaks: &[f64],
    outputs: &[usize],
    dt: f64,
    duration: f64,
    method: NlMethod,
    extremes: bool,
) -> Result<NlResponse, NlError> {
    let steps = check_grid(dt, duration, outputs.len())?;
    if let Some(&o) = outputs.iter().find(|&&o| o >= plant.outputs.len()) {
        return Err(NlError::Shape(
            "outputs".into(),
            format!("index {o} of {}", plant.outputs.len()),
        ));
    }
    let t_end = steps as f64 * dt;
    let m = plant.sources.len();
    let inp = Inputs {
        plant,
        u,
        val: std::cell::RefCell::new((vec![0.0; m], vec![0.0; m])),
    };
    let mut cuts: Vec<f64> = breaks
        .iter()
        .copied()
        .filter(|b| b.is_finite() && *b > 0.0 && *b < t_end)
        .collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut sys = Driven {
        inp: Inputs {
            plant,
            u,
            val: std::cell::RefCell::new((vec![0.0; m], vec![0.0; m])),
        },
        piece: (0.0, t_end),
        st: std::cell::RefCell::new(DrivenState {
            u: vec![0.0; plant.nu],
            u_at: (f64::NAN, f64::NAN, f64::NAN),
            held: false,
            fold: plant.folded(),
        }),
    };
    // From rest (or x0): the edge from a flat road to u(0+) (a road that starts raised).
    let mut x = if x0.is_empty() {
        vec![0.0; plant.n]
    } else {
        x0.to_vec()
    };
    {
        let (mut v, mut r) = (vec![0.0; m], vec![0.0; m]);
        inp.raw(0.0, &mut v, &mut r);
        plant.edge_jump(&v, &mut x);
    }
    let mut obs = Collect::new(&inp, cuts.clone(), t_end, dt, steps, outputs, extremes);
    let mut ws = ode::Workspace::default();
    let stats = match method {
        NlMethod::Dopri { rtol, atol } => {
            if !(rtol > 0.0 && rtol.is_finite()) {
                return Err(NlError::Tolerance("rtol", rtol));
            }
            if !(atol > 0.0 && atol.is_finite()) {
                return Err(NlError::Tolerance("atol", atol));
            }
            let opts = Options {
                rtol,
                atol: vec![atol],
                ..Options::default()
            };
            // A run that the fastest mode's stability limit alone makes longer than the
            // step limit is refused at once, with the mode and what to do instead.
            if let Some(st) = plant.stiffness(t_end, rtol, opts.max_steps) {
                if st.steps > opts.max_steps as f64 {
                    return Err(NlError::Stiff(Box::new(st)));
                }
            }
            match ode::dopri(
                &mut sys, &mut x, 0.0, t_end, &cuts, &opts, &mut ws, &mut obs,
            ) {
                Ok(s) => s,
                Err(OdeError::TooManySteps { t, max }) => {
                    return Err(match plant.stiffness(t_end, rtol, max) {
                        Some(st) => NlError::Stiff(Box::new(Stiffness {
                            stopped_at: Some(t),
                            ..st
                        })),
                        None => OdeError::TooManySteps { t, max }.into(),
                    })
                }
                Err(e) => return Err(e.into()),
            }
        }
        NlMethod::Rk4 => {
            ode::rk4(&mut sys, &mut x, 0.0, dt, steps, &cuts, &mut ws, &mut obs)?;
            Stats {
                accepted: steps,
                evaluations: 4 * steps,
                ..Stats::default()
            }
        }
    };
    // A last sample the steps did not reach (rounding at the very end).
    while obs.next <= steps {
        let tk = obs.time(obs.next);
        obs.sample(tk, &x);
    }
    if obs.y.iter().any(|col| col.iter().any(|v| !v.is_finite())) {
        return Err(SimError::NonFinite.into());
    }
    let mut elements = Vec::with_capacity(plant.elements.len());
    for (e, el) in plant.elements.iter().enumerate() {
        let k = kind(&el.law);
        let (lo, hi) = if extremes {
            obs.forces[e]
        } else {
            (f64::NAN, f64::NAN)
        };
        let iv = if el.law.switch_count() == 1 {
            obs.history
                .get(el.sw0)
                .map_or_else(Vec::new, |h| intervals(h, t_end))
        } else {
            Vec::new()
        };
        let contact = match &el.law {
            Law::LiftOff { ft0, .. } => Some(((ft0 + lo).max(0.0), (ft0 + hi).max(0.0))),
            _ => None,
        };
        elements.push(ElementSummary {
            name: el.name.clone(),
            kind: k,
            active_s: iv.iter().fold(0.0, |s, (a, b)| s + (b - a)),
            intervals: iv,
            min_force: lo + 0.0,
            max_force: hi + 0.0,
            peak_force: lo.abs().max(hi.abs()),
            contact_force: contact,
        });
    }
    let summary = Summary {
        elements,
        peak_body_acc: obs.body.filter(|_| extremes).map(|_| obs.body_peak),
        accepted_steps: stats.accepted,
        rejected_steps: stats.rejected,
        evaluations: stats.evaluations,
        events: stats.events,
    };
    let t = (0..=steps).map(|k| k as f64 * dt).collect();
    Ok(NlResponse {
        response: Response {
            t,
            names: outputs.iter().map(|&o| plant.outputs[o].clone()).collect(),
            units: outputs
                .iter()
                .map(|&o| plant.output_units[o].clone())
                .collect(),
            y: obs.y,
        },
        summary,
        final_state: x,
    })
}

/// The times in `(0, t_end)` where the road under some input of the model is not
/// smooth: each edge of the profile, per input with its delay.
pub fn road_breakpoints(
    place: &Placement,
    tracks: &crate::road::TrackPair,
    speed: f64,
    t_end: f64,
) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..place.delay.len() {
        let p = place.profile(tracks, i);
        let x1 = speed * t_end - place.delay[i];
        for x in p.breakpoints(-place.delay[i], x1) {
            let t = (x + place.delay[i]) / speed;
            if t > 0.0 && t < t_end {
                out.push(t);
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// Simulates a nonlinear model driving over a road at constant speed (as
/// [`crate::sim::simulate_road`]; `run.grid.method` is ignored in favour of `method`).
///
/// # Errors
/// As [`simulate`], plus a bad speed and road realisation errors.
pub fn simulate_road(
    place: &Placement,
    plant: &Plant,
    road: &RoadSpec,
    outputs: &[usize],
    run: &RoadRun,
    method: NlMethod,
) -> Result<NlResponse, NlError> {
    simulate_road_with(place, plant, road, outputs, run, method, true)
}

/// As [`simulate_road`], with or without the sampled extremes (see [`simulate_with`]).
///
/// # Errors
/// As [`simulate_road`].
#[allow(clippy::too_many_arguments)]
pub fn simulate_road_with(
    place: &Placement,
    plant: &Plant,
    road: &RoadSpec,
    outputs: &[usize],
    run: &RoadRun,
    method: NlMethod,
    extremes: bool,
) -> Result<NlResponse, NlError> {
    let v = run.speed;
    if !(v > 0.0 && v.is_finite()) {
        return Err(SimError::Speed(v).into());
    }
    let Grid { dt, duration, .. } = run.grid;
    check_grid(dt, duration, outputs.len())?;
    let wheelbase = place.delay.iter().copied().fold(0.0, f64::max);
    let tracks = road
        .realise(&Realise {
            seed: run.seed,
            tracks: run.tracks,
            dx: v * dt,
            length: v * duration + wheelbase,
        })
        .map_err(SimError::from)?;
    let breaks = road_breakpoints(place, &tracks, v, duration);
    let src = RoadSrc {
        place,
        tracks: &tracks,
        v,
    };
    run_src(
        plant,
        &[],
        Src::Road(&src),
        &breaks,
        outputs,
        dt,
        duration,
        method,
        extremes,
    )
}

/// The method of a [`crate::sim::Method`] for a nonlinear model: RK4 is RK4; ZOH and FOH
/// are refused.
///
/// # Errors
/// [`NlError::Method`] for ZOH and FOH.
pub fn method_of(m: Method, plant: &Plant) -> Result<NlMethod, NlError> {
    match m {
        Method::Rk4 => Ok(NlMethod::Rk4),
        Method::Zoh => Err(NlError::Method("zoh".into(), plant.element_names())),
        Method::Foh => Err(NlError::Method("foh".into(), plant.element_names())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quarter car as numbers (500 kg on 50 kg) on a damped tyre that lifts off:
    /// state `[xs, xu, xs', xu']`, inputs `[y, y']`.
    fn damped_quarter_car(ct: f64) -> Plant {
        let (ms, mu, ks, cs, kt) = (500.0, 50.0, 2e4, 2e3, 2e5);
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0,
                0.0,
                1.0,
                0.0, //
                0.0,
                0.0,
                0.0,
                1.0, //
                -ks / ms,
                ks / ms,
                -cs / ms,
                cs / ms, //
                ks / mu,
                -(ks + kt) / mu,
                cs / mu,
                -(cs + ct) / mu,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, kt / mu, ct / mu]);
        let mut lti = Lti::new(a, b, DMatrix::identity(4, 4), DMatrix::zeros(4, 2)).unwrap();
        lti.velocity_of = vec![None, Some(0)];
        let tyre = ElementData {
            name: "tyre".into(),
            law: Law::LiftOff {
                ft0: (ms + mu) * 9.81,
                k: kt,
                d: ct,
            },
            cx: vec![0.0, -1.0, 0.0, 0.0],
            cu: vec![1.0, 0.0],
            cdx: vec![0.0, 0.0, 0.0, -1.0],
            cdu: vec![0.0, 1.0],
            w: vec![0.0, 0.0, 0.0, 1.0 / mu],
            dy: vec![0.0; 4],
        };
        Plant::new(&lti, vec![tyre], vec![]).unwrap()
    }

    /// By hand: a 0.05 m step under the damped tyre (300 N s/m on 50 kg) moves the
    /// wheel up at 0.3 m/s (the push `ct dh / mu`, the linear jump), and a step down
    /// moves nothing (the linear jump would pull it down at 0.3 m/s through a tyre
    /// carrying 0 N). Positions never jump.
    #[test]
    fn a_road_edge_through_a_lift_off_tyre_pushes_and_never_pulls() {
        let p = damped_quarter_car(300.0);
        let mut x = vec![0.0; 4];
        p.edge_jump(&[0.05], &mut x);
        assert_eq!(&x[..3], &[0.0, 0.0, 0.0]);
        assert!((x[3] - 0.3).abs() < 1e-15, "{x:?}");
        let mut x = vec![0.0; 4];
        p.edge_jump(&[-0.05], &mut x);
        assert!(x.iter().all(|v| v.abs() < 1e-15), "{x:?}");
        // From any state: the jump adds to the velocities only, and a kink (no height
        // jump) adds nothing.
        let mut x = vec![0.01, -0.02, 0.5, -1.5];
        p.edge_jump(&[0.0], &mut x);
        assert_eq!(x, vec![0.01, -0.02, 0.5, -1.5]);
    }

    /// The step is the limit of ramps: runs over ramps of 1e-3, 1e-4 and 1e-5 s
    /// converge to the run over the step. Down by 0.05 m the tyre leaves the road at the
    /// ramp's first instant (its damper's pull outweighs the static load) and the wheel
    /// flies free over the whole ramp: every ramp is the step to the integrator's
    /// tolerance, and the wheel falls from rest (the linear jump would have thrown it down
    /// at 0.3 m/s). Up by 0.05 m the ramps approach the step's push as the ramp shortens.
    #[test]
    fn ramps_converge_to_the_step_through_a_lift_off_tyre() {
        let p = damped_quarter_car(300.0);
        let t0 = 0.01;
        let run = |dh: f64, tau: f64| {
            let road = move |t: f64, v: &mut [f64], r: &mut [f64]| {
                let f = if tau > 0.0 {
                    ((t - t0) / tau).clamp(0.0, 1.0)
                } else if t >= t0 {
                    1.0
                } else {
                    0.0
                };
                v[0] = dh * f;
                r[0] = if tau > 0.0 && t >= t0 && t < t0 + tau {
                    dh / tau
                } else {
                    0.0
                };
            };
            let breaks = if tau > 0.0 {
                vec![t0, t0 + tau]
            } else {
                vec![t0]
            };
            let m = NlMethod::Dopri {
                rtol: 1e-10,
                atol: 1e-13,
            };
            simulate(&p, &road, &breaks, &[0, 1], 1e-3, 0.3, m).unwrap()
        };
        for dh in [-0.05, 0.05] {
            let step = run(dh, 0.0);
            let peak = step.response.y[1]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let err = |r: &NlResponse| {
                r.response.y[1]
                    .iter()
                    .zip(&step.response.y[1])
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                    / peak
            };
            let errs: Vec<f64> = [1e-3, 1e-4, 1e-5]
                .iter()
                .map(|&tau| err(&run(dh, tau)))
                .collect();
            eprintln!("step {dh}: ramp errors relative to the wheel's peak {errs:?}");
            if dh < 0.0 {
                assert!(errs.iter().all(|e| *e < 1e-8), "{errs:?}");
                // 1 ms after the edge the wheel has fallen from rest under its static
                // load, 108 m/s^2: 54 um (thrown down at 0.3 m/s it would be 0.35 mm).
                let xu = step.response.y[1][11];
                assert!(xu < 0.0 && xu > -1e-4, "{xu}");
                let first = step.summary.elements[0].intervals[0];
                assert!((first.0 - t0).abs() < 1e-9, "{first:?}");
            } else {
                assert!(
                    errs[0] > 5.0 * errs[1] && errs[1] > 5.0 * errs[2],
                    "{errs:?}"
                );
                assert!(errs[2] < 1e-3, "{errs:?}");
            }
        }
    }
}
