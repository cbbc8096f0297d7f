//! Numeric evaluation of a derivation at parameter values: the runtime path.
//!
//! `M` is factorised once (Cholesky, since a physical mass matrix is symmetric positive
//! definite) and the state-space blocks are obtained by solving `M X = [K C F G E]`,
//! never by forming `M^-1`. A mass matrix that is not positive definite is an error here,
//! before any number reaches a user.

use nalgebra::DMatrix;

use crate::lagrange::Derivation;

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
}

/// The values do not give a usable model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NumericError {
    /// `M` is singular or not positive definite.
    #[error("the mass matrix is singular or not positive definite at these parameter values: expected positive masses and inertias")]
    SingularMass,
    /// Some matrix entry evaluated to a non-finite number.
    #[error("{0} has a non-finite entry at these parameter values")]
    NonFinite(String),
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
        let chol = m.clone().cholesky().ok_or(NumericError::SingularMass)?;
        // Relative conditioning guard: a positive definite but numerically singular M.
        let diag_max = (0..n).map(|i| m[(i, i)].abs()).fold(0.0, f64::max);
        // Only the diagonal is read: the factor in place, without a copy.
        let l = chol.l_dirty();
        let piv_min = (0..n)
            .map(|i| l[(i, i)] * l[(i, i)])
            .fold(f64::INFINITY, f64::min);
        if piv_min.is_nan() || piv_min <= diag_max * 1e-14 {
            return Err(NumericError::SingularMass);
        }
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
        Ok(Numeric {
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
