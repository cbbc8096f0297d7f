//! Continuous linear time-invariant state space of a model, and its exact discretisation.
//!
//! [`Lti`] holds `x' = A x + B u`, `y = C y x + D u` with names for states, inputs and
//! outputs, built from raw matrices ([`Lti::new`], [`tf`]) or, by `analysis`, from a
//! derived model. A model's outputs are, in this order (contract, `docs/json.md`):
//! 1. every coordinate under its own name, as its displacement (`xs`, `theta`, ...);
//! 2. the model's named outputs (`body_acc`, `travel`, ...). A named output that has
//!    the same name as a coordinate replaces the coordinate's row.
//!
//! The inputs are those of `Derivation::inputs`: road displacements, then road
//! velocities (`y'`, only for roads a damper touches, e.g. tyre damping), then actuator
//! forces.
//!
//! # Road velocity inputs
//! A road velocity `u_v = u_d'` is not an independent signal. [`Lti::eliminate_velocity_inputs`]
//! removes it exactly with the change of state `x~ = x - B_v u_d`:
//! `x~' = A x~ + (B_d + A B_v) u_d`, `y = C x~ + (D_d + C B_v) u_d + D_v u_d'`. The states
//! then never see a derivative of the road, so a step or a cleat edge (whose derivative
//! is a Dirac impulse) is handled exactly: at a jump of height `h` the physical state
//! jumps by `B_v h`. Only outputs that read the road velocity directly (`D_v != 0`, e.g.
//! the force of a damped tyre) still carry the regular part of `u_d'`; their Dirac part
//! cannot be sampled and is left out (documented in `sim` and `stepinfo`).
//!
//! # Discretisation
//! [`Lti::zoh`] is the exact zero-order-hold map `Phi = e^(A dt)`,
//! `Gamma = int_0^dt e^(A s) ds B`, both read off one exponential of the augmented matrix
//! `[[A, B], [0, 0]] dt` ([`crate::expm::zoh_matrices`]: nalgebra's Padé `exp` behind the
//! guards of [`crate::expm`], which refuse a matrix so large that no exponential of it
//! means anything). [`Lti::foh`] is the exact first-order
//! hold (inputs linear between samples), from `[[A, B, 0], [0, 0, I/dt], [0, 0, 0]] dt`.
//! [`Lti::rk4_step`] is the classical Runge-Kutta alternative, stable only for steps that
//! keep every `lambda dt` inside its stability region ([`Lti::rk4_stable`],
//! [`Lti::rk4_max_dt`]).

use nalgebra::{Complex, DMatrix, DVector};
use sprung_exact::fmt::num;

use crate::expm::{expm, zoh_matrices, ExpmError};

/// A continuous linear state space with names.
#[derive(Clone, Debug, PartialEq)]
pub struct Lti {
    /// State matrix (n x n).
    pub a: DMatrix<f64>,
    /// Input matrix (n x m).
    pub b: DMatrix<f64>,
    /// Output matrix (p x n).
    pub c: DMatrix<f64>,
    /// Feed-through matrix (p x m).
    pub d: DMatrix<f64>,
    /// State names (`xs`, `xu`, `xs'`, `xu'`).
    pub states: Vec<String>,
    /// Input names (`y`, `y'`, `u`).
    pub inputs: Vec<String>,
    /// SI unit of each input.
    pub input_units: Vec<String>,
    /// Output names: coordinates, then the model's named outputs.
    pub outputs: Vec<String>,
    /// SI unit of each output.
    pub output_units: Vec<String>,
    /// For each input: `Some(j)` when it is the velocity of displacement input `j`.
    pub velocity_of: Vec<Option<usize>>,
}

/// Something is wrong with a state space or what is asked of it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LtiError {
    /// Matrix sizes do not agree.
    #[error("state-space shapes do not agree: {0}")]
    Shape(String),
    /// An eigenvalue of `A` has a positive real part.
    #[error("unstable: eigenvalue with real part {} > 0 (1/s; the eigenvalue {}, above the tolerance {} of rounding and scale); expected a stable model (check the signs of stiffness and damping parameters)", num(*.real_part), eigen_text(*.real_part, *.imag_part), num(*.bound))]
    Unstable {
        /// The largest real part, 1/s.
        real_part: f64,
        /// The imaginary part of that eigenvalue (non-negative), 1/s.
        imag_part: f64,
        /// The bound it exceeds ([`Lti::check_stable`]), 1/s.
        bound: f64,
    },
    /// `A` is singular (a rigid-body mode or an integrator): no finite steady state.
    #[error("the state matrix A is singular (a rigid-body mode or a free coordinate): the model has no finite steady state; expected every coordinate held by a spring")]
    Singular,
    /// `A` is regular but so close to singular (relative to its own, balanced, scales)
    /// that its static gain cannot be trusted.
    #[error("ill-conditioned: the state matrix A is singular to rounding (condition estimate {}, the ratio of its largest entry to its smallest pivot, balanced; above 1e12 fewer than four digits of the static gain survive double-precision rounding); check the parameters: a stiffness, damping or mass far out of scale with the others (or a coordinate that only a very soft spring holds)", num(*.condition))]
    IllConditioned {
        /// The estimate: largest entry over smallest pivot of the balanced `A`.
        condition: f64,
    },
    /// A name that is not an input or output.
    #[error("unknown {what} `{name}`; expected one of: {}{}", .expected.join(", "), suggestion(.name, .expected))]
    UnknownName {
        /// `input` or `output`.
        what: &'static str,
        /// The name asked for.
        name: String,
        /// The names there are.
        expected: Vec<String>,
    },
    /// A time step or horizon that is not a positive finite number.
    #[error("time step or duration {v0}: expected a positive finite number of seconds", v0 = num(*.0))]
    BadStep(f64),
    /// A computed number is not finite.
    #[error("{0} is not finite")]
    NonFinite(String),
    /// A matrix exponential was refused ([`crate::expm::expm`]): which one, at which step.
    #[error("{what} at dt = {} s cannot be computed: {cause}; expected a smaller step dt, or check the parameters (a stiffness, damping or mass far out of scale makes the state matrix this large)", num(*.dt))]
    Exponential {
        /// Which matrix, e.g. `the zero-order-hold discretisation e^(A dt)`.
        what: String,
        /// The step, s.
        dt: f64,
        /// Why it was refused.
        cause: ExpmError,
    },
}

/// An exact discrete map `x[k+1] = phi x[k] + gamma0 u[k] + gamma1 u[k+1]`.
///
/// For zero-order hold `gamma1` is zero.
#[derive(Clone, Debug, PartialEq)]
pub struct Discrete {
    /// Time step, s.
    pub dt: f64,
    /// `e^(A dt)`.
    pub phi: DMatrix<f64>,
    /// Weight of the input at the start of the step.
    pub gamma0: DMatrix<f64>,
    /// Weight of the input at the end of the step (first-order hold only).
    pub gamma1: DMatrix<f64>,
}

/// Relative tolerance on the real part of eigenvalues for [`Lti::check_stable`].
pub const STABILITY_TOL: f64 = 1e-9;

/// Relative tolerance of [`Lti::rk4_stable`] on `|R(z)|^2`.
const RK4_TOL: f64 = 1e-9;

/// `|R(z)|^2` for the stability polynomial of classical RK4,
/// `R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`.
pub fn rk4_gain_sq(z: Complex<f64>) -> f64 {
    let r = Complex::new(1.0, 0.0) + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
    r.norm_sqr()
}

impl Lti {
    /// A state space from raw matrices, with generated names (`x1..`, `u1..`, `y1..`).
    ///
    /// # Errors
    /// [`LtiError::Shape`] when the sizes disagree, [`LtiError::NonFinite`] for a
    /// non-finite entry.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Lti, LtiError> {
        let n = a.nrows();
        if a.ncols() != n || b.nrows() != n || c.ncols() != n || d.nrows() != c.nrows() {
            return Err(LtiError::Shape(format!(
                "A {}x{}, B {}x{}, C {}x{}, D {}x{}",
                a.nrows(),
                a.ncols(),
                b.nrows(),
                b.ncols(),
                c.nrows(),
                c.ncols(),
                d.nrows(),
                d.ncols()
            )));
        }
        if d.ncols() != b.ncols() {
            return Err(LtiError::Shape(format!(
                "B has {} inputs, D {}",
                b.ncols(),
                d.ncols()
            )));
        }
        for (w, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if m.iter().any(|x| !x.is_finite()) {
                return Err(LtiError::NonFinite(format!("matrix {w}")));
            }
        }
        let names = |p: &str, k: usize| (1..=k).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
        Ok(Lti {
            states: names("x", n),
            inputs: names("u", b.ncols()),
            input_units: vec![String::new(); b.ncols()],
            outputs: names("y", c.nrows()),
            output_units: vec![String::new(); c.nrows()],
            velocity_of: vec![None; b.ncols()],
            a,
            b,
            c,
            d,
        })
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Index of an input by name.
    ///
    /// # Errors
    /// [`LtiError::UnknownName`] listing the inputs.
    pub fn input_index(&self, name: &str) -> Result<usize, LtiError> {
        self.inputs
            .iter()
            .position(|s| s == name)
            .ok_or_else(|| LtiError::UnknownName {
                what: "input",
                name: name.to_string(),
                expected: self.inputs.clone(),
            })
    }

    /// Index of an output by name.
    ///
    /// # Errors
    /// [`LtiError::UnknownName`] listing the outputs.
    pub fn output_index(&self, name: &str) -> Result<usize, LtiError> {
        self.outputs
            .iter()
            .position(|s| s == name)
            .ok_or_else(|| LtiError::UnknownName {
                what: "output",
                name: name.to_string(),
                expected: self.outputs.clone(),
            })
    }

    /// Eigenvalues of `A` as `(re, im)` pairs, computed on the balanced matrix
    /// ([`balance`]), so that their rounding error is of the order of
    /// [`Lti::eigen_tolerance`], whatever the scales of the model.
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        if self.n() == 0 {
            return Vec::new();
        }
        balance(&self.a)
            .0
            .complex_eigenvalues()
            .iter()
            .map(|z| (z.re, z.im))
            .collect()
    }

    /// The rounding bound of the eigenvalues of `A`, 1/s: `1000 n eps ||A_b||_1` with `A_b`
    /// the balanced `A` ([`balance`]). A real part smaller in magnitude than this cannot
    /// be told from zero; it is relative to the model's own scales (a stiffness of 1e18
    /// N/m or a mass of 1e-6 kg moves it with them), where a fixed tolerance is not.
    pub fn eigen_tolerance(&self) -> f64 {
        eigen_tolerance(&self.a)
    }

    /// The largest real part of the eigenvalues of `A` (1/s); `-inf` without states.
    pub fn max_real_part(&self) -> f64 {
        self.eigenvalues()
            .iter()
            .map(|e| e.0)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Checks that no eigenvalue has a real part above `STABILITY_TOL` times the spectral
    /// scale or the rounding bound [`Lti::eigen_tolerance`], whichever is larger (marginal
    /// modes, e.g. rigid-body ones, pass; so does a real part that rounding alone made
    /// positive in a model of extreme scales).
    ///
    /// # Errors
    /// [`LtiError::Unstable`] with the largest real part.
    pub fn check_stable(&self) -> Result<(), LtiError> {
        let ev = self.eigenvalues();
        let scale = ev.iter().map(|(r, i)| r.hypot(*i)).fold(1.0, f64::max);
        let Some(&(re, im)) = ev.iter().max_by(|x, y| x.0.total_cmp(&y.0)) else {
            return Ok(());
        };
        if !re.is_finite() {
            return Err(LtiError::NonFinite("an eigenvalue of A".into()));
        }
        let bound = (STABILITY_TOL * scale).max(self.eigen_tolerance());
        if re > bound {
            return Err(LtiError::Unstable {
                real_part: re,
                imag_part: im.abs(),
                bound,
            });
        }
        Ok(())
    }

    /// The DC gain `-C A^-1 B + D` (p x m).
    ///
    /// # Errors
    /// [`LtiError::Singular`] when `A` is singular, [`LtiError::IllConditioned`] when it is
    /// singular to rounding.
    pub fn dc_gain(&self) -> Result<DMatrix<f64>, LtiError> {
        // Solved on the balanced A_b = D^-1 A D (`balance`): A^-1 B = D A_b^-1 D^-1 B, so
        // that the singularity test below compares pivots with the model's own scales
        // (a tyre of 1e18 N/m or of 1e-12 N/m is not a singular matrix).
        let (ab, d) = balance(&self.a);
        let lu = ab.clone().lu();
        let db = DMatrix::from_fn(self.b.nrows(), self.b.ncols(), |i, j| self.b[(i, j)] / d[i]);
        let xb = lu.solve(&db).ok_or(LtiError::Singular)?;
        let x = DMatrix::from_fn(xb.nrows(), xb.ncols(), |i, j| xb[(i, j)] * d[i]);
        let g = &self.d - &self.c * x;
        // A nearly singular A gives huge, meaningless gains.
        let scale = ab.amax().max(1e-300);
        let piv = lu
            .u()
            .diagonal()
            .iter()
            .map(|v| v.abs())
            .fold(f64::INFINITY, f64::min);
        if piv == 0.0 || g.iter().any(|v| !v.is_finite()) {
            return Err(LtiError::Singular);
        }
        if piv < scale * 1e-12 {
            return Err(LtiError::IllConditioned {
                condition: scale / piv,
            });
        }
        Ok(g)
    }

    /// Exact zero-order-hold discretisation at step `dt`.
    ///
    /// # Errors
    /// [`LtiError::BadStep`] for a non-positive or non-finite `dt`;
    /// [`LtiError::Exponential`] when `A dt` is too large for any exponential to mean
    /// something ([`crate::expm`]).
    pub fn zoh(&self, dt: f64) -> Result<Discrete, LtiError> {
        check_dt(dt)?;
        let n = self.n();
        let m = self.b.ncols();
        let (phi, gamma0) =
            zoh_matrices(&self.a, &self.b, dt).map_err(|cause| LtiError::Exponential {
                what: "the zero-order-hold discretisation e^(A dt)".into(),
                dt,
                cause,
            })?;
        finite(&phi, "e^(A dt)")?;
        finite(&gamma0, "the ZOH input matrix")?;
        Ok(Discrete {
            dt,
            phi,
            gamma0,
            gamma1: DMatrix::zeros(n, m),
        })
    }

    /// Exact first-order-hold (triangle-hold) discretisation: inputs linear between samples.
    ///
    /// # Errors
    /// [`LtiError::BadStep`] for a non-positive or non-finite `dt`;
    /// [`LtiError::Exponential`] as for [`Lti::zoh`].
    pub fn foh(&self, dt: f64) -> Result<Discrete, LtiError> {
        check_dt(dt)?;
        let n = self.n();
        let m = self.b.ncols();
        let mut aug = DMatrix::zeros(n + 2 * m, n + 2 * m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * dt));
        aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * dt));
        for i in 0..m {
            aug[(n + i, n + m + i)] = 1.0;
        }
        let e = expm(&aug).map_err(|cause| LtiError::Exponential {
            what: "the first-order-hold discretisation e^(A dt)".into(),
            dt,
            cause,
        })?;
        let phi = e.view((0, 0), (n, n)).into_owned();
        // e = [[Phi, G1, G2], ...]: x+ = Phi x + G1 u0 + G2 (u1 - u0).
        let g1 = e.view((0, n), (n, m)).into_owned();
        let g2 = e.view((0, n + m), (n, m)).into_owned();
        let gamma0 = &g1 - &g2;
        finite(&phi, "e^(A dt)")?;
        finite(&gamma0, "the FOH input matrix")?;
        finite(&g2, "the FOH input matrix")?;
        Ok(Discrete {
            dt,
            phi,
            gamma0,
            gamma1: g2,
        })
    }

    /// One classical Runge-Kutta step of `x' = A x + B u(t)` with the inputs at the
    /// start, middle and end of the step.
    pub fn rk4_step(
        &self,
        x: &DVector<f64>,
        u0: &DVector<f64>,
        um: &DVector<f64>,
        u1: &DVector<f64>,
        dt: f64,
    ) -> DVector<f64> {
        let f = |x: &DVector<f64>, u: &DVector<f64>| &self.a * x + &self.b * u;
        let k1 = f(x, u0);
        let k2 = f(&(x + &k1 * (dt / 2.0)), um);
        let k3 = f(&(x + &k2 * (dt / 2.0)), um);
        let k4 = f(&(x + &k3 * dt), u1);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
    }

    /// Whether a classical RK4 step of `dt` is stable for every eigenvalue `lambda` of `A`:
    /// `|R(lambda dt)| <= 1` with the stability polynomial `R(z) = 1 + z + z^2/2 + z^3/6 +
    /// z^4/24` (within a relative `1e-9`, so that zero and imaginary eigenvalues on the
    /// boundary pass). Outside it the simulated response grows without bound whatever the
    /// input. A model without states is stable at any step.
    pub fn rk4_stable(&self, dt: f64) -> bool {
        dt.is_finite()
            && dt >= 0.0
            && self
                .eigenvalues()
                .iter()
                .all(|&(re, im)| rk4_gain_sq(Complex::new(re, im) * dt) <= 1.0 + RK4_TOL)
    }

    /// The largest step `dt` for which classical RK4 is stable (see [`Lti::rk4_stable`])
    /// at `dt` and at every smaller step: for each eigenvalue the first exit of the ray
    /// `lambda dt` from the stability region, by a scan and a bisection, and the smallest
    /// of them. `None` when no eigenvalue limits the step (no states, or only zero
    /// eigenvalues) or when even the smallest steps are unstable (an eigenvalue in the
    /// right half-plane: the model itself is unstable).
    pub fn rk4_max_dt(&self) -> Option<f64> {
        let ev = self.eigenvalues();
        let scale = ev.iter().map(|(r, i)| r.hypot(*i)).fold(1.0, f64::max);
        if ev
            .iter()
            .any(|e| e.0.is_nan() || e.0 > STABILITY_TOL * scale)
        {
            return None;
        }
        let mut best: Option<f64> = None;
        for (re, im) in ev {
            let lambda = Complex::new(re, im);
            let mag = lambda.norm();
            if !(mag > 0.0 && mag.is_finite()) {
                continue;
            }
            let ok = |r: f64| rk4_gain_sq(lambda * (r / mag)) <= 1.0 + RK4_TOL;
            // The stability region lies inside |z| < 2.97: the ray leaves it by |z| = 4.
            const STEPS: usize = 4000;
            let h = 4.0 / STEPS as f64;
            let Some(k) = (1..=STEPS).find(|&k| !ok(k as f64 * h)) else {
                continue;
            };
            let (mut lo, mut hi) = ((k - 1) as f64 * h, k as f64 * h);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if ok(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let dt = lo / mag;
            best = Some(best.map_or(dt, |b: f64| b.min(dt)));
        }
        best
    }

    /// A single-input system driven by `sum_i w_i u_i` over the given (non-velocity)
    /// inputs, named `name`: e.g. all four roads of a full car stepped together. The
    /// velocities of those inputs combine the same way (input `name'`). Other inputs are
    /// dropped.
    ///
    /// # Errors
    /// An index out of range or a velocity input in `inputs`.
    pub fn combine_inputs(&self, inputs: &[(usize, f64)], name: &str) -> Result<Lti, LtiError> {
        let m = self.inputs.len();
        for &(i, _) in inputs {
            if i >= m || self.velocity_of[i].is_some() {
                return Err(LtiError::Shape(format!(
                    "input {i}: expected a road displacement or actuator input"
                )));
            }
        }
        let has_vel = self
            .velocity_of
            .iter()
            .any(|v| v.is_some_and(|src| inputs.iter().any(|&(i, _)| i == src)));
        let cols = if has_vel { 2 } else { 1 };
        let n = self.n();
        let p = self.c.nrows();
        let mut b = DMatrix::zeros(n, cols);
        let mut d = DMatrix::zeros(p, cols);
        for &(i, w) in inputs {
            for r in 0..n {
                b[(r, 0)] += w * self.b[(r, i)];
            }
            for r in 0..p {
                d[(r, 0)] += w * self.d[(r, i)];
            }
            if let Some(j) = self.velocity_of.iter().position(|v| *v == Some(i)) {
                for r in 0..n {
                    b[(r, 1)] += w * self.b[(r, j)];
                }
                for r in 0..p {
                    d[(r, 1)] += w * self.d[(r, j)];
                }
            }
        }
        let mut inputs_n = vec![name.to_string()];
        let mut units = vec![self.input_units[inputs.first().map_or(0, |x| x.0)].clone()];
        let mut vel = vec![None];
        if has_vel {
            inputs_n.push(format!("{name}'"));
            units.push(format!("{}/s", units[0]));
            vel.push(Some(0));
        }
        Ok(Lti {
            a: self.a.clone(),
            b,
            c: self.c.clone(),
            d,
            states: self.states.clone(),
            inputs: inputs_n,
            input_units: units,
            outputs: self.outputs.clone(),
            output_units: self.output_units.clone(),
            velocity_of: vel,
        })
    }

    /// Whether any input is a road velocity.
    pub fn has_velocity_inputs(&self) -> bool {
        self.velocity_of.iter().any(Option::is_some)
    }

    /// Removes the road-velocity inputs exactly (module docs): returns the system over
    /// the remaining inputs (in their original order) in the state `x~ = x - B_v u_d`,
    /// and the matrix `D_v` (p x m') by which the outputs still read the derivative of
    /// each remaining input (zero columns for inputs without a velocity).
    ///
    /// The returned system's [`Lti::states`] keep their names; its state is `x~`. Use
    /// [`Lti::restore_state`] to get the physical state back.
    pub fn eliminate_velocity_inputs(&self) -> (Lti, DMatrix<f64>) {
        let keep: Vec<usize> = (0..self.inputs.len())
            .filter(|&j| self.velocity_of[j].is_none())
            .collect();
        let pos = |j: usize| keep.iter().position(|&k| k == j);
        let n = self.n();
        let p = self.c.nrows();
        let mut b = DMatrix::zeros(n, keep.len());
        let mut d = DMatrix::zeros(p, keep.len());
        let mut dv = DMatrix::zeros(p, keep.len());
        for (new, &old) in keep.iter().enumerate() {
            b.set_column(new, &self.b.column(old));
            d.set_column(new, &self.d.column(old));
        }
        for (j, v) in self.velocity_of.iter().enumerate() {
            if let Some(src) = v {
                let Some(k) = pos(*src) else { continue };
                let bv = self.b.column(j).into_owned();
                let ab = &self.a * &bv;
                let cb = &self.c * &bv;
                for i in 0..n {
                    b[(i, k)] += ab[i];
                }
                for i in 0..p {
                    d[(i, k)] += cb[i];
                    dv[(i, k)] += self.d[(i, j)];
                }
            }
        }
        let red = Lti {
            a: self.a.clone(),
            b,
            c: self.c.clone(),
            d,
            states: self.states.clone(),
            inputs: keep.iter().map(|&j| self.inputs[j].clone()).collect(),
            input_units: keep.iter().map(|&j| self.input_units[j].clone()).collect(),
            outputs: self.outputs.clone(),
            output_units: self.output_units.clone(),
            velocity_of: vec![None; keep.len()],
        };
        (red, dv)
    }

    /// The physical state `x = x~ + B_v u_d` from the state of
    /// [`Lti::eliminate_velocity_inputs`] and the remaining inputs `u` (in their order).
    pub fn restore_state(&self, xt: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        let keep: Vec<usize> = (0..self.inputs.len())
            .filter(|&j| self.velocity_of[j].is_none())
            .collect();
        let mut x = xt.clone();
        for (j, v) in self.velocity_of.iter().enumerate() {
            if let Some(src) = v {
                if let Some(k) = keep.iter().position(|&q| q == *src) {
                    x += self.b.column(j) * u[k];
                }
            }
        }
        x
    }
}

/// An eigenvalue as messages print it: `-1.175 + 6.02i` (the `+` pair member), or the real
/// number alone.
pub fn eigen_text(re: f64, im: f64) -> String {
    if im == 0.0 {
        num(re).to_string()
    } else {
        format!(
            "{} {} {}i",
            num(re),
            if im < 0.0 { '-' } else { '+' },
            num(im.abs())
        )
    }
}

/// Balances a square matrix by an exact diagonal similarity `A_b = D^-1 A D` with powers
/// of two in `D` (Parlett and Reinsch, as LAPACK's `dgebal` without permutations), so that
/// each row and column have comparable norms: returns `(A_b, d)`. The eigenvalues are
/// those of `A`, but computed on `A_b` their rounding error is `eps ||A_b||` instead of
/// `eps ||A||`: for a state space `[[0, I], [-M^-1 K, -M^-1 C]]` of a stiff model these
/// differ by the ratio of a stiffness-to-mass to its square root (a 1e18 N/m tyre: ~1e9).
/// An eigenvector `v_b` of `A_b` is `D^-1 v` for the eigenvector `v` of `A`. nalgebra has
/// no balancing, hence this one (twenty lines, no rounding: powers of two are exact).
pub fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = a.nrows();
    let mut m = a.clone();
    let mut d = vec![1.0; n];
    if m.iter().any(|x| !x.is_finite()) {
        return (m, d);
    }
    for _sweep in 0..64 {
        let mut done = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / 2.0;
            while c < g {
                f *= 2.0;
                c *= 4.0;
                g /= 4.0;
            }
            g = r * 2.0;
            while c > g {
                f /= 2.0;
                c /= 4.0;
                g *= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                d[i] *= f;
                for j in 0..n {
                    m[(i, j)] /= f;
                    m[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    (m, d)
}

/// The rounding bound of the eigenvalues of `a` (see [`Lti::eigen_tolerance`]).
pub fn eigen_tolerance(a: &DMatrix<f64>) -> f64 {
    let n = a.nrows().max(1) as f64;
    1e3 * n * f64::EPSILON * crate::expm::norm1(&balance(a).0)
}

fn check_dt(dt: f64) -> Result<(), LtiError> {
    if dt > 0.0 && dt.is_finite() {
        Ok(())
    } else {
        Err(LtiError::BadStep(dt))
    }
}

fn finite(m: &DMatrix<f64>, what: &str) -> Result<(), LtiError> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(LtiError::NonFinite(what.to_string()))
    }
}

/// A state space in controllable canonical form for `num(s)/den(s)` (coefficients from
/// the highest power; `den` monic or not, proper `num`): used to check metrics against
/// MATLAB transfer functions.
///
/// # Errors
/// [`LtiError::Shape`] when `num` has more coefficients than `den` or `den[0] == 0`.
pub fn tf(num: &[f64], den: &[f64]) -> Result<Lti, LtiError> {
    if den.is_empty() || den[0] == 0.0 || num.len() > den.len() {
        return Err(LtiError::Shape(
            "expected a proper transfer function with a non-zero leading denominator".into(),
        ));
    }
    let n = den.len() - 1;
    let a0 = den[0];
    let den: Vec<f64> = den.iter().map(|v| v / a0).collect();
    let mut num_full = vec![0.0; n + 1];
    for (i, v) in num.iter().enumerate() {
        num_full[n + 1 - num.len() + i] = v / a0;
    }
    let d0 = num_full[0];
    // Strictly proper remainder: num - d0 * den.
    let r: Vec<f64> = (0..=n).map(|i| num_full[i] - d0 * den[i]).collect();
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n.saturating_sub(1) {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -den[n - j];
    }
    let mut b = DMatrix::zeros(n, 1);
    if n > 0 {
        b[(n - 1, 0)] = 1.0;
    }
    let mut c = DMatrix::zeros(1, n);
    for j in 0..n {
        c[(0, j)] = r[n - j];
    }
    let d = DMatrix::from_element(1, 1, d0);
    Lti::new(a, b, c, d)
}

/// `"; did you mean `x`?"` when a name is close to one of `names`, else empty: the
/// tail of every unknown-input and unknown-output message.
pub fn suggestion(name: &str, names: &[String]) -> String {
    match sprung_exact::names::did_you_mean(name, names.iter().map(String::as_str)) {
        Some(s) => format!("; did you mean `{s}`?"),
        None => String::new(),
    }
}
