//! Numeric evaluation of a derivation at parameter values: the runtime path.
//!
//! `M` is factorised once (Cholesky, since a physical mass matrix is symmetric positive
//! definite) and the state-space blocks are obtained by solving `M X = [K C F G E]`,
//! never by forming `M^-1`. A mass matrix that is not positive definite is an error here,
//! before any number reaches a user.

use nalgebra::{DMatrix, DVector};

use crate::lagrange::Derivation;

pub use sprung_laws::Law;

/// A nonlinear element at parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct NlElement {
    /// Its name.
    pub name: String,
    /// Index of the element in the model.
    pub element: usize,
    /// Its law.
    pub law: Law,
    /// `c = cx . x + cu . u` over the state `[q; q']` and the state-space inputs.
    pub cx: DVector<f64>,
    /// See `cx`.
    pub cu: DVector<f64>,
    /// `c' = cdx . x + cdu . u`.
    pub cdx: DVector<f64>,
    /// See `cdx`.
    pub cdu: DVector<f64>,
    /// `x' += w * correction`: `w = [0; M^-1 J^T]`.
    pub w: DVector<f64>,
    /// `y += dy * correction`.
    pub dy: DVector<f64>,
}

/// The numeric equations of motion and state space at one set of parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct Numeric {
    /// Parameter values used (derived ones included), indexed like the model's.
    pub values: Vec<f64>,
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Damping matrix.
    pub c: DMatrix<f64>,
    /// Stiffness matrix.
    pub k: DMatrix<f64>,
    /// Road displacement input matrix.
    pub f: DMatrix<f64>,
    /// Road velocity input matrix (all roads).
    pub g: DMatrix<f64>,
    /// Actuator input matrix.
    pub e: DMatrix<f64>,
    /// State matrix over `[q; q']`.
    pub a: DMatrix<f64>,
    /// Input matrix over [`Derivation::inputs`].
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub cy: DMatrix<f64>,
    /// Feed-through matrix.
    pub dy: DMatrix<f64>,
    /// The nonlinear elements: `x' = A x + B u + sum w_e delta_e`,
    /// `y = Cy x + Dy u + sum dy_e delta_e + y0`, with `delta_e` the correction of
    /// element `e` at its compression and rate (see [`Law::correction`]). Empty for a
    /// linear model.
    pub nl: Vec<NlElement>,
    /// Constant output offsets: the static loads of `load` outputs (zero elsewhere).
    pub y0: DVector<f64>,
    /// Per output: whether it is the contact force of a lift-off tyre, `max(0, ...)`
    /// exactly, clamped at zero where its terms cancel to rounding in the air.
    pub clamp: Vec<bool>,
    /// The static equilibrium under gravity (deviation of the unloaded springs), when
    /// the model gives `gravity`: `K q0 = g * gravity`.
    pub q_static: Option<DVector<f64>>,
}

/// The values do not give a usable model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NumericError {
    /// `M` is singular or not positive definite.
    #[error("the mass matrix cannot be factored at double precision at these parameter values (a pivot of its Cholesky factor vanishes to rounding or underflows): expected masses and inertias within double precision of each other and of their couplings")]
    SingularMass,
    /// Some matrix entry evaluated to a non-finite number.
    #[error("{0} has a non-finite entry at these parameter values (a sum or product of them overflows): expected values well inside the double-precision range (magnitudes below about 1e300)")]
    NonFinite(String),
    /// A static load is needed but `K` has no unique equilibrium under gravity.
    #[error("the static loads under gravity are not defined: the stiffness matrix is singular (a rigid-body mode); expected springs or tyres that hold every coordinate")]
    NoEquilibrium,
}

/// The Cholesky factor of a mass matrix, or the index of the first coordinate whose pivot
/// fails: the one test of whether `M` can be factored at double precision.
///
/// Scale-aware: each pivot against its own diagonal entry, `L_ii^2 / M_ii`, the pivots of
/// the equilibrated `D^-1/2 M D^-1/2`: the share of coordinate i's inertia that the
/// coordinates before it do not already carry. A body of 1e17 kg beside a wheel of 50 kg
/// is no singular matrix (the old test compared every pivot with the largest diagonal
/// entry); a coordinate whose inertia is all coupling, to rounding, is (a share at or below
/// 1e-14). A pivot below the smallest normal number (a mass of 1e-320 kg) has lost its
/// digits to underflow and its inverse overflows: singular at double precision too.
///
/// # Errors
/// The index of the coordinate whose pivot fails, with its share (0 or `NaN` when the
/// factorisation itself breaks down there).
pub fn factor_mass(m: &DMatrix<f64>) -> Result<nalgebra::Cholesky<f64, nalgebra::Dyn>, MassPivot> {
    let n = m.nrows();
    let Some(chol) = m.clone().cholesky() else {
        return Err(first_failed_pivot(m));
    };
    // Only the diagonal is read: the factor in place, without a copy.
    let l = chol.l_dirty();
    for i in 0..n {
        let p = l[(i, i)] * l[(i, i)];
        let share = p / m[(i, i)];
        if p < f64::MIN_POSITIVE || share.is_nan() || share <= 1e-14 {
            return Err(MassPivot { coord: i, share });
        }
    }
    Ok(chol)
}

/// The coordinate whose Cholesky pivot fails (see [`factor_mass`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassPivot {
    /// Index of the coordinate (in the order of `q`).
    pub coord: usize,
    /// The share `L_ii^2 / M_ii` of its inertia left in its pivot (at or below 1e-14, or
    /// `NaN`, or a pivot below the smallest normal number).
    pub share: f64,
}

/// Where nalgebra's factorisation broke down: the first pivot that is not positive, by the
/// same recurrence (an error path only; `n` is small).
fn first_failed_pivot(m: &DMatrix<f64>) -> MassPivot {
    let n = m.nrows();
    let mut l = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let d = m[(j, j)] - (0..j).map(|k| l[(j, k)] * l[(j, k)]).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return MassPivot {
                coord: j,
                share: d / m[(j, j)],
            };
        }
        l[(j, j)] = d.sqrt();
        for i in j + 1..n {
            let s = m[(i, j)] - (0..j).map(|k| l[(i, k)] * l[(j, k)]).sum::<f64>();
            l[(i, j)] = s / l[(j, j)];
        }
    }
    MassPivot {
        coord: n.saturating_sub(1),
        share: f64::NAN,
    }
}

impl Numeric {
    /// Evaluates at `values` (derived parameters already computed, see
    /// `Model::values_with`).
    ///
    /// # Errors
    /// A mass matrix that is not positive definite, or a non-finite entry.
    pub fn new(d: &Derivation, values: &[f64]) -> Result<Numeric, NumericError> {
        let n = d.dof();
        let m = d.m.eval(values);
        let c = d.c.eval(values);
        let k = d.k.eval(values);
        let f = d.f.eval(values);
        let g = d.g.eval(values);
        let e = d.e.eval(values);
        for (name, x) in [
            ("M", &m),
            ("C", &c),
            ("K", &k),
            ("F", &f),
            ("G", &g),
            ("E", &e),
        ] {
            if x.iter().any(|v| !v.is_finite()) {
                return Err(NumericError::NonFinite(name.to_string()));
            }
        }
        let chol = factor_mass(&m).map_err(|_| NumericError::SingularMass)?;
        let nr = d.roads.len();
        let nv = d.vel_inputs.len();
        let na = d.actuators.len();
        let ni = nr + nv + na;
        // rhs = [ -K | -C | F | G_v | E ]
        let mut rhs = DMatrix::<f64>::zeros(n, 2 * n + ni);
        // Copied then negated in place (no negated temporaries; the same values).
        rhs.view_mut((0, 0), (n, n)).copy_from(&k);
        rhs.view_mut((0, n), (n, n)).copy_from(&c);
        rhs.view_mut((0, 0), (n, 2 * n)).neg_mut();
        rhs.view_mut((0, 2 * n), (n, nr)).copy_from(&f);
        for (x, &j) in d.vel_inputs.iter().enumerate() {
            rhs.view_mut((0, 2 * n + nr + x), (n, 1))
                .copy_from(&g.column(j));
        }
        rhs.view_mut((0, 2 * n + nr + nv), (n, na)).copy_from(&e);
        // Solved in place (what `solve` does on a copy).
        chol.solve_mut(&mut rhs);
        let sol = rhs;
        // A positive mass far below the stiffnesses (1e-308 kg on a spring of 21 kN/m)
        // factors, but `M^-1 K` overflows.
        if sol.iter().any(|v| !v.is_finite()) {
            return Err(NumericError::NonFinite(
                "the state matrix `A` (`M^-1 K`, `M^-1 C`) or the input matrix `B`".into(),
            ));
        }
        let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
        let mut b = DMatrix::<f64>::zeros(2 * n, ni);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
        }
        a.view_mut((n, 0), (n, 2 * n))
            .copy_from(&sol.view((0, 0), (n, 2 * n)));
        b.view_mut((n, 0), (n, ni))
            .copy_from(&sol.view((0, 2 * n), (n, ni)));
        let no = d.out_rows.len();
        let mut cy = DMatrix::<f64>::zeros(no, 2 * n);
        let mut dy = DMatrix::<f64>::zeros(no, ni);
        for (o, row) in d.out_rows.iter().enumerate() {
            let qdd: Vec<f64> = row.qdd.iter().map(|x| x.eval(values)).collect();
            for j in 0..2 * n {
                let mut acc = if j < n {
                    row.q[j].eval(values)
                } else {
                    row.qd[j - n].eval(values)
                };
                for (i, w) in qdd.iter().enumerate() {
                    acc += w * a[(n + i, j)];
                }
                cy[(o, j)] = acc;
            }
            for j in 0..ni {
                let mut acc = if j < nr {
                    row.u[j].eval(values)
                } else if j < nr + nv {
                    row.ud[d.vel_inputs[j - nr]].eval(values)
                } else {
                    0.0
                };
                for (i, w) in qdd.iter().enumerate() {
                    acc += w * b[(n + i, j)];
                }
                dy[(o, j)] = acc;
            }
        }
        if cy.iter().chain(dy.iter()).any(|v| !v.is_finite()) {
            return Err(NumericError::NonFinite(
                "the output matrices `C`, `D`".into(),
            ));
        }
        let (nl, y0, q_static) = nonlinear(d, values, &chol, ni, no, &k)?;
        let clamp = d
            .out_rows
            .iter()
            .map(|row| {
                row.static_load
                    .is_some_and(|ei| d.nl.iter().any(|e| e.element == ei && e.law.has_load()))
            })
            .collect();
        Ok(Numeric {
            nl,
            clamp,
            y0,
            q_static,
            values: values.to_vec(),
            m,
            c,
            k,
            f,
            g,
            e,
            a,
            b,
            cy,
            dy,
        })
    }
}

impl Numeric {
    /// Whether the model has nonlinear elements.
    pub fn is_nonlinear(&self) -> bool {
        !self.nl.is_empty()
    }

    /// The nonlinear state derivative `x' = A x + B u + sum w_e delta_e` at state `x`
    /// (`[q; q']`) and state-space inputs `u`, written to `dx`: the plain reference
    /// (dense, allocation-free); the analyses have faster kernels.
    pub fn rhs(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        for (i, o) in dx.iter_mut().enumerate().take(self.a.nrows()) {
            let mut acc = 0.0;
            for (j, xj) in x.iter().enumerate() {
                acc += self.a[(i, j)] * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                acc += self.b[(i, j)] * uj;
            }
            *o = acc;
        }
        for e in &self.nl {
            let delta = e.correction_at(x, u);
            for (o, w) in dx.iter_mut().zip(e.w.iter()) {
                *o += w * delta;
            }
        }
    }

    /// The outputs `y = Cy x + Dy u + sum dy_e delta_e + y0`, written to `y`.
    pub fn outputs_at(&self, x: &[f64], u: &[f64], y: &mut [f64]) {
        for (i, o) in y.iter_mut().enumerate().take(self.cy.nrows()) {
            let mut acc = self.y0[i];
            for (j, xj) in x.iter().enumerate() {
                acc += self.cy[(i, j)] * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                acc += self.dy[(i, j)] * uj;
            }
            *o = acc;
        }
        for e in &self.nl {
            let delta = e.correction_at(x, u);
            for (o, w) in y.iter_mut().zip(e.dy.iter()) {
                *o += w * delta;
            }
        }
        for (o, c) in y.iter_mut().zip(&self.clamp) {
            if *c {
                *o = o.max(0.0);
            }
        }
    }
}

impl NlElement {
    /// The compression `c` and its rate at a state and inputs.
    #[inline]
    pub fn compression_at(&self, x: &[f64], u: &[f64]) -> (f64, f64) {
        let dot = |a: &DVector<f64>, v: &[f64]| a.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        (
            dot(&self.cx, x) + dot(&self.cu, u),
            dot(&self.cdx, x) + dot(&self.cdu, u),
        )
    }

    /// The correction of the law at a state and inputs.
    #[inline]
    pub fn correction_at(&self, x: &[f64], u: &[f64]) -> f64 {
        let (c, cd) = self.compression_at(x, u);
        self.law.correction(c, cd)
    }
}

/// The nonlinear elements, the output offsets and the static equilibrium.
#[allow(clippy::type_complexity)]
fn nonlinear(
    d: &Derivation,
    values: &[f64],
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    ni: usize,
    no: usize,
    k: &DMatrix<f64>,
) -> Result<(Vec<NlElement>, DVector<f64>, Option<DVector<f64>>), NumericError> {
    let n = d.dof();
    let nr = d.roads.len();

    // Static equilibrium under gravity: K q0 = g * gravity.
    let q_static = match &d.g_accel {
        Some(g) => {
            let gv = g.eval(values);
            let rhs = DVector::from_iterator(n, d.gravity.iter().map(|x| gv * x.eval(values)));
            k.clone()
                .lu()
                .solve(&rhs)
                .filter(|q| q.iter().all(|x| x.is_finite()))
        }
        None => None,
    };
    let needs_static =
        d.nl.iter().any(|e| e.law.has_load()) || d.out_rows.iter().any(|o| o.static_load.is_some());
    if needs_static && q_static.is_none() {
        return Err(NumericError::NoEquilibrium);
    }
    let mut out = Vec::with_capacity(d.nl.len());
    let mut y0 = DVector::zeros(no);
    for (x, e) in d.nl.iter().enumerate() {
        let jq: Vec<f64> = e.q.iter().map(|c| c.eval(values)).collect();
        let ju: Vec<f64> = e.u.iter().map(|c| c.eval(values)).collect();
        let mut cx = DVector::zeros(2 * n);
        let mut cdx = DVector::zeros(2 * n);
        for i in 0..n {
            cx[i] = -jq[i];
            cdx[n + i] = -jq[i];
        }
        let mut cu = DVector::zeros(ni);
        let mut cdu = DVector::zeros(ni);
        for j in 0..nr {
            cu[j] = -ju[j];
        }
        for (v, &j) in d.vel_inputs.iter().enumerate() {
            cdu[nr + v] = -ju[j];
        }
        // The law at the values; a static load (a tyre's `ft0`) is the linearised
        // stiffness times the static compression `c0 = -(J q0)`.
        let law = e
            .law
            .try_map(|c| Some(c.eval(values)), |_| Some(()))
            .map(|l| {
                let k = l.linearisation().map_or(0.0, |x| x.0);
                let c0 = q_static
                    .as_ref()
                    .map(|q0| -(0..n).map(|i| jq[i] * q0[i]).sum::<f64>())
                    .unwrap_or(0.0);
                l.with_load(k * c0)
            });
        let Some(law) = law else {
            return Err(NumericError::NonFinite(format!("the law of `{}`", e.name)));
        };
        // q'' += M^-1 J^T delta.
        let mut minv_jt = DVector::from_vec(jq.clone());
        chol.solve_mut(&mut minv_jt);
        let mut w = DVector::zeros(2 * n);
        for i in 0..n {
            w[n + i] = minv_jt[i];
        }
        let mut dy = DVector::zeros(no);
        for (o, row) in d.out_rows.iter().enumerate() {
            let mut acc = row.delta[x].eval(values);
            for i in 0..n {
                acc += row.qdd[i].eval(values) * minv_jt[i];
            }
            dy[o] = acc;
        }
        if w.iter().chain(dy.iter()).any(|v| !v.is_finite()) {
            return Err(NumericError::NonFinite(format!("the row of `{}`", e.name)));
        }
        out.push(NlElement {
            name: e.name.clone(),
            element: e.element,
            law,
            cx,
            cu,
            cdx,
            cdu,
            w,
            dy,
        });
    }
    // Static loads of `load` outputs: the row's stiffness part (`-k J` over q) at q0.
    for (o, row) in d.out_rows.iter().enumerate() {
        let (Some(_), Some(q0)) = (row.static_load, &q_static) else {
            continue;
        };
        y0[o] = (0..n).map(|i| row.q[i].eval(values) * q0[i]).sum();
    }
    Ok((out, y0, q_static))
}
