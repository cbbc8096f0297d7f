//! The Lagrange equations, applied exactly.
//!
//! From the typed model this builds the kinetic energy `T(q')`, the potential energy
//! `V(q, u)` and the Rayleigh dissipation function `D(q', u')` as explicit quadratic
//! forms with exact coefficients, then takes their second derivatives:
//!
//! ```text
//! M = d2T/dq'dq'    C = d2D/dq'dq'    K = d2V/dqdq
//! F = -d2V/dqdu     G = -d2D/dq'du'   E = d(stretch)/dq  (actuators)
//! ```
//!
//! so that `M q'' + C q' + K q = F u + G u' + E f`, with `u` the road displacements and
//! `f` the actuator forces. For linear elements these are exactly the Lagrange equations
//! `d/dt dT/dq' - dT/dq + dD/dq' + dV/dq = Q`. Every element contributes `1/2 k s^2` (or
//! `1/2 c s'^2`) where its stretch `s` is a linear form of coordinates and inputs; a body
//! point at `(x, y)` moves by `z = heave + y*roll - x*pitch` (ISO 8855, docs/conventions.md).

use sprung_dsl::{DofKind, ElementKind, Model, OutputKind, Owner, Rational, Var};

use crate::expr::{Expr, Overflow};

/// A dense matrix of exact expressions, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SymMatrix {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Entries, row-major.
    pub data: Vec<Expr>,
}

impl SymMatrix {
    /// A zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> SymMatrix {
        SymMatrix {
            rows,
            cols,
            data: zeros(rows * cols),
        }
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> &Expr {
        &self.data[i * self.cols + j]
    }

    /// Mutable entry `(i, j)`.
    pub fn at(&mut self, i: usize, j: usize) -> &mut Expr {
        &mut self.data[i * self.cols + j]
    }

    /// Whether every off-diagonal entry is zero (square matrices).
    pub fn is_diagonal(&self) -> bool {
        (0..self.rows).all(|i| (0..self.cols).all(|j| i == j || self.get(i, j).is_zero()))
    }

    /// Whether it equals its transpose.
    pub fn is_symmetric(&self) -> bool {
        self.rows == self.cols
            && (0..self.rows).all(|i| (0..i).all(|j| self.get(i, j) == self.get(j, i)))
    }

    /// Evaluates every entry.
    pub fn eval(&self, v: &[f64]) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(self.rows, self.cols, |i, j| self.get(i, j).eval(v))
    }

    /// Number of non-zero entries.
    pub fn nnz(&self) -> usize {
        self.data.iter().filter(|e| !e.is_zero()).count()
    }
}

/// `n` zero expressions (built directly: cloning an empty `Vec` costs more than making one).
fn zeros(n: usize) -> Vec<Expr> {
    std::iter::repeat_with(Expr::zero).take(n).collect()
}

/// A quadratic form `sum_{i<=j} c_ij v_i v_j` in named variables, kept for display.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Quadratic {
    /// Variable names.
    pub vars: Vec<String>,
    /// Coefficients of `v_i v_j`, dense and row-major (`vars.len()` squared); only the
    /// upper triangle `i <= j` is used, the rest stays zero. See [`Quadratic::coef`].
    coef: Vec<Expr>,
}

impl Quadratic {
    fn new(vars: Vec<String>) -> Quadratic {
        let n = vars.len();
        Quadratic {
            vars,
            coef: zeros(n * n),
        }
    }

    /// The coefficient of `v_i v_j` (the same for `(j, i)`); `None` when `i` or `j` is
    /// not a variable of the form.
    pub fn coef(&self, i: usize, j: usize) -> Option<&Expr> {
        let n = self.vars.len();
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        if j >= n {
            return None;
        }
        self.coef.get(i * n + j)
    }

    /// The non-zero coefficients `((i, j), c_ij)` with `i <= j`, in row-major order.
    pub fn terms(&self) -> impl Iterator<Item = ((usize, usize), &Expr)> {
        let n = self.vars.len();
        self.coef
            .iter()
            .enumerate()
            .filter(|(_, c)| !c.is_zero())
            .map(move |(x, c)| ((x / n, x % n), c))
    }

    /// Adds `1/2 k (sum a_i v_i)^2`: `1/2 k a_i^2` to `c_ii` and `k a_i a_j` to `c_ij`,
    /// accumulated in place.
    fn add_half_square(&mut self, k: &Expr, a: &[(usize, Expr)]) -> Result<(), Overflow> {
        let half = Rational::new(1, 2).ok_or(Overflow)?;
        let n = self.vars.len();
        for (x, (i, ai)) in a.iter().enumerate() {
            if ai.is_zero() {
                continue;
            }
            // k a_i once, then times each a_j (a product of a sum and a lever arm).
            let kai = k.mul(ai)?;
            for (j, aj) in &a[x..] {
                let (r, key) = if i == j {
                    (half, i * n + j)
                } else if i < j {
                    (Rational::ONE, i * n + j)
                } else {
                    (Rational::ONE, j * n + i)
                };
                self.coef[key].add_product(&kai, aj, r)?;
            }
        }
        Ok(())
    }

    /// The Hessian entry `d2/dv_i dv_j`, negated when `neg`.
    fn hessian_signed(&self, i: usize, j: usize, neg: bool) -> Result<Expr, Overflow> {
        let Some(c) = self.coef(i, j).filter(|c| !c.is_zero()) else {
            return Ok(Expr::zero());
        };
        let r = match (i == j, neg) {
            (true, false) => Rational::int(2),
            (true, true) => Rational::int(-2),
            (false, false) => return Ok(c.clone()),
            (false, true) => Rational::int(-1),
        };
        c.scale(r)
    }

    /// The Hessian entry `d2/dv_i dv_j` (zero when `i` or `j` is not a variable).
    pub fn hessian(&self, i: usize, j: usize) -> Result<Expr, Overflow> {
        self.hessian_signed(i, j, false)
    }

    /// LaTeX form, `\frac{m}{2} \dot{x}^{2} + ...` (`c v_i v_j` terms; a variable `x'`
    /// is `\dot{x}`, names spelled by [`crate::expr::latex_name`]).
    pub fn latex(&self, names: &[&str]) -> String {
        let var = |v: &str| -> String {
            match v.strip_suffix('\'') {
                Some(base) => {
                    let l = crate::expr::latex_name(base);
                    match l.split_once("_{") {
                        Some((head, rest)) => format!("\\dot{{{head}}}_{{{rest}"),
                        None => format!("\\dot{{{l}}}"),
                    }
                }
                None => crate::expr::latex_name(v),
            }
        };
        let mut parts = Vec::new();
        for ((i, j), c) in self.terms() {
            let vars = if i == j {
                format!("{}^{{2}}", var(&self.vars[i]))
            } else {
                format!("{} {}", var(&self.vars[i]), var(&self.vars[j]))
            };
            parts.push(crate::expr::latex_term(c, names, &vars));
        }
        if parts.is_empty() {
            "0".to_string()
        } else {
            parts.join(" + ").replace("+ -", "- ")
        }
    }

    /// Plain-text form, `1/2*m*x'^2 + ...` style (`c * v_i * v_j` terms).
    pub fn display(&self, names: &[&str]) -> String {
        let mut parts = Vec::new();
        for ((i, j), c) in self.terms() {
            let vars = if i == j {
                format!("{}^2", self.vars[i])
            } else {
                format!("{}*{}", self.vars[i], self.vars[j])
            };
            let c = c.display(names).to_string();
            let c = if c.contains(" + ") || c.contains(" - ") {
                format!("({c})")
            } else {
                c
            };
            parts.push(format!("{c}*{vars}"));
        }
        if parts.is_empty() {
            "0".to_string()
        } else {
            parts.join(" + ").replace("+ -", "- ")
        }
    }
}

/// One named output as a linear combination of positions, velocities and accelerations
/// of the coordinates, road displacements and velocities, and actuator forces.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputRow {
    /// Coefficients of `q`.
    pub q: Vec<Expr>,
    /// Coefficients of `q'`.
    pub qd: Vec<Expr>,
    /// Coefficients of `q''`.
    pub qdd: Vec<Expr>,
    /// Coefficients of the road displacements.
    pub u: Vec<Expr>,
    /// Coefficients of the road velocities.
    pub ud: Vec<Expr>,
    /// Direct coefficients of the nonlinear corrections, one per [`Derivation::nl`]
    /// entry (1 in the `force` or `load` output of that element; the corrections'
    /// effect through `q''` comes from `qdd`).
    pub delta: Vec<Expr>,
    /// The element whose static load under gravity is added (a `load` output).
    pub static_load: Option<usize>,
}

/// A nonlinear element in the derivation: its law with exact coefficients and its
/// exact kinematic row. Its compression is `c = -(J q + J_u u)` and its rate
/// `c' = -(J q' + J_u u')`; the force correction `delta = F(c, c') - F_lin(c, c')`
/// (the law's force minus its linearisation, which `K` and `C` hold) acts on the
/// coordinates as the generalised force `J^T delta`.
#[derive(Clone, Debug, PartialEq)]
pub struct NlRow {
    /// Index of the element in the model.
    pub element: usize,
    /// Its name.
    pub name: String,
    /// Its law.
    pub law: NlLaw,
    /// `J`: coefficients of the stretch over the coordinates.
    pub q: Vec<Expr>,
    /// `J_u`: coefficients of the stretch over the road displacements.
    pub u: Vec<Expr>,
}

/// A nonlinear law with exact coefficients: `sprung_laws::Law`, the one definition of each
/// law, over the derivation's Laurent polynomials, a tyre's static load not yet known
/// (`Numeric` solves the static equilibrium and fills it in with `Law::with_load`).
pub type NlLaw = sprung_laws::Law<Expr, ()>;

/// Something went wrong in the derivation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DeriveError {
    /// Exact arithmetic overflowed while deriving the named part.
    #[error("{what}: {source}")]
    Overflow {
        /// The part being derived.
        what: String,
        /// The overflow.
        #[source]
        source: Overflow,
    },
    /// A coefficient divides by a sum, which the exact algebra cannot hold.
    #[error("{0}: divides by a sum of parameters, which is not exact; declare a derived parameter and divide by it")]
    NotLaurent(String),
}

/// The exact equations of motion of a model: `M q'' + C q' + K q = F u + G u' + E f`.
#[derive(Clone, Debug, PartialEq)]
pub struct Derivation {
    /// The model's name.
    pub name: String,
    /// Parameter names, indexed like the model's parameters.
    pub params: Vec<String>,
    /// Coordinate names (the order of `q`).
    pub coords: Vec<String>,
    /// Road input names (the order of `u`).
    pub roads: Vec<String>,
    /// Actuator names (the order of `f`).
    pub actuators: Vec<String>,
    /// Roads whose velocity is a state-space input (a damper touches them, or an output
    /// reads their velocity), by road index.
    pub vel_inputs: Vec<usize>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Kinetic energy in the coordinate rates.
    pub t: Quadratic,
    /// Potential energy in coordinates and road displacements.
    pub v: Quadratic,
    /// Rayleigh dissipation in coordinate rates and road velocities.
    pub d: Quadratic,
    /// Mass matrix.
    pub m: SymMatrix,
    /// Damping matrix.
    pub c: SymMatrix,
    /// Stiffness matrix.
    pub k: SymMatrix,
    /// Road displacement input matrix.
    pub f: SymMatrix,
    /// Road velocity input matrix (all roads; see `vel_inputs` for the state-space ones).
    pub g: SymMatrix,
    /// Actuator force input matrix.
    pub e: SymMatrix,
    /// Output rows.
    pub out_rows: Vec<OutputRow>,
    /// Generalised gravity load on each coordinate per unit `g`: `-m dz/dq` summed over
    /// the masses (minus the mass on heave coordinates; on rotations, minus the mass times
    /// the centre of gravity's lever arm when the body's `cg` is offset, else zero).
    pub gravity: Vec<Expr>,
    /// `gravity = g;`: the gravitational acceleration, when the model gives it.
    pub g_accel: Option<Expr>,
    /// The nonlinear elements, in declaration order.
    pub nl: Vec<NlRow>,
}

/// State-space matrices in exact form (when `M` is diagonal with monomial entries).
#[derive(Clone, Debug, PartialEq)]
pub struct SymStateSpace {
    /// `A = [[0, I], [-M^-1 K, -M^-1 C]]`.
    pub a: SymMatrix,
    /// `B = [[0], [M^-1 F, M^-1 G_v, M^-1 E]]`.
    pub b: SymMatrix,
    /// Output matrix over the state `[q; q']`.
    pub cy: SymMatrix,
    /// Feed-through over the inputs.
    pub dy: SymMatrix,
}

fn ctx<T>(r: Result<T, Overflow>, what: impl FnOnce() -> String) -> Result<T, DeriveError> {
    r.map_err(|source| DeriveError::Overflow {
        what: what(),
        source,
    })
}

/// A stretch as a dense list of `(variable index, coefficient)`: coordinates `0..n`, roads
/// `n..n+r`, coefficients summed exactly and zeros dropped. `what` names the part in an
/// error message (built only on error).
pub fn stretch_coeffs(
    model: &Model,
    lin: &sprung_dsl::Lin,
    what: impl Fn() -> String,
) -> Result<Vec<(usize, Expr)>, DeriveError> {
    let n = model.coords.len();
    let mut acc: Vec<(usize, Expr)> = Vec::with_capacity(lin.terms.len());
    for (v, c) in &lin.terms {
        let idx = match v {
            Var::Coord(i) => *i,
            Var::Road(r) => n + r,
        };
        let c = coefficient(c, &what)?;
        match acc.binary_search_by_key(&idx, |(i, _)| *i) {
            Ok(x) => ctx(acc[x].1.add_assign(&c), &what)?,
            Err(x) => acc.insert(x, (idx, c)),
        }
    }
    acc.retain(|(_, e)| !e.is_zero());
    Ok(acc)
}

/// A parameter expression as an exact Laurent polynomial in the parameters, or
/// [`DeriveError::NotLaurent`] naming `what` (built only on error).
pub fn coefficient(p: &sprung_dsl::PExpr, what: impl Fn() -> String) -> Result<Expr, DeriveError> {
    ctx(p.to_expr(), &what)?.ok_or_else(|| DeriveError::NotLaurent(what()))
}

impl Derivation {
    /// Derives the equations of motion of a validated model.
    ///
    /// # Errors
    /// Overflow of the exact arithmetic, or a coefficient that is not a Laurent
    /// polynomial (both are refused by the validator in practice).
    pub fn new(model: &Model) -> Result<Derivation, DeriveError> {
        let n = model.coords.len();
        let r = model.roads.len();
        let coords: Vec<String> = model.coords.iter().map(|c| c.name.clone()).collect();
        let roads: Vec<String> = model.roads.iter().map(|c| c.name.clone()).collect();
        let dot = |v: &[String]| v.iter().map(|s| format!("{s}'")).collect::<Vec<_>>();
        let mut t = Quadratic::new(dot(&coords));
        let mut v = Quadratic::new(coords.iter().chain(&roads).cloned().collect());
        let mut d = Quadratic::new(dot(&coords).into_iter().chain(dot(&roads)).collect());
        let mut gravity = zeros(n);
        for (i, c) in model.coords.iter().enumerate() {
            let what = || format!("the inertia of `{}`", c.name);
            let m = coefficient(&c.inertia, what)?;
            // The heave coordinate of a body whose centre of gravity is offset from its
            // reference point: the CG moves by z = heave + yc*roll - xc*pitch, so its
            // kinetic energy 1/2 m z'^2 couples the three, and gravity acts along z.
            let body_cg = match c.owner {
                Owner::Body(b) if c.kind == DofKind::Heave => {
                    let body = &model.bodies[b];
                    body.cg.as_ref().map(|cg| (body, cg))
                }
                _ => None,
            };
            let mut lin = vec![(i, Expr::one())];
            if let Some((body, (xc, yc))) = body_cg {
                if let Some(r) = body.roll {
                    lin.push((r, coefficient(yc, what)?));
                }
                if let Some(p) = body.pitch {
                    lin.push((p, ctx(coefficient(xc, what)?.neg(), what)?));
                }
            }
            ctx(t.add_half_square(&m, &lin), what)?;
            if c.kind == DofKind::Heave {
                for (j, a) in &lin {
                    ctx(gravity[*j].add_product(&m, a, Rational::int(-1)), what)?;
                }
            }
        }
        let actuators: Vec<usize> = model.actuators();
        let mut e = SymMatrix::zeros(n, actuators.len());
        for el in &model.elements {
            let what = || format!("{} `{}`", el.kind.keyword(), el.name);
            let s = stretch_coeffs(model, &el.stretch, what)?;
            if let Some(k) = &el.stiffness {
                let k = coefficient(k, what)?;
                ctx(v.add_half_square(&k, &s), what)?;
            }
            if let Some(c) = &el.damping {
                let c = coefficient(c, what)?;
                ctx(d.add_half_square(&c, &s), what)?;
            }
            if el.kind == ElementKind::Actuator {
                let col = actuators
                    .iter()
                    .position(|&a| model.elements[a].name == el.name)
                    .unwrap_or(0);
                for (i, a) in &s {
                    if *i < n {
                        *e.at(*i, col) = a.clone();
                    }
                }
            }
        }
        let hess = |qf: &Quadratic,
                    rows: std::ops::Range<usize>,
                    cols: std::ops::Range<usize>,
                    neg: bool,
                    what: &str| {
            let mut m = SymMatrix::zeros(rows.len(), cols.len());
            for (a, i) in rows.clone().enumerate() {
                for (b, j) in cols.clone().enumerate() {
                    *m.at(a, b) = ctx(qf.hessian_signed(i, j, neg), || what.to_string())?;
                }
            }
            Ok::<_, DeriveError>(m)
        };
        let mm = hess(&t, 0..n, 0..n, false, "M")?;
        let k = hess(&v, 0..n, 0..n, false, "K")?;
        let f = hess(&v, 0..n, n..n + r, true, "F")?;
        let c = hess(&d, 0..n, 0..n, false, "C")?;
        let g = hess(&d, 0..n, n..n + r, true, "G")?;

        // Nonlinear elements: their laws and kinematic rows.
        let mut nl = Vec::new();
        for (ei, el) in model.elements.iter().enumerate() {
            let Some(law) = &el.law else { continue };
            let what = || format!("{} `{}`", el.kind.keyword(), el.name);
            let s = stretch_coeffs(model, &el.stretch, what)?;
            let (mut q, mut u) = (zeros(n), zeros(r));
            for (i, a) in s {
                if i < n {
                    q[i] = a;
                } else {
                    u[i - n] = a;
                }
            }
            let mut refused = None;
            let mapped = law.try_map(
                |p| coefficient(p, what).map_err(|e| refused = Some(e)).ok(),
                |_| Some(()),
            );
            let law = match (mapped, refused) {
                (Some(law), _) => law,
                (None, Some(e)) => return Err(e),
                (None, None) => return Err(DeriveError::NotLaurent(what())),
            };
            nl.push(NlRow {
                element: ei,
                name: el.name.clone(),
                law,
                q,
                u,
            });
        }
        let g_accel = match &model.gravity {
            Some((g, _)) => Some(coefficient(g, || "gravity".to_string())?),
            None => None,
        };

        // Outputs.
        let mut out_rows = Vec::new();
        for o in &model.outputs {
            let what = || format!("output `{}`", o.name);
            let mut row = OutputRow {
                q: zeros(n),
                qd: zeros(n),
                qdd: zeros(n),
                u: zeros(r),
                ud: zeros(r),
                delta: zeros(nl.len()),
                static_load: None,
            };
            // Adds `scale * coefs` to the row's `q` (coordinates) and `u` (roads) parts.
            let put = |coefs: &[(usize, Expr)],
                       q: &mut Vec<Expr>,
                       u: &mut Vec<Expr>,
                       scale: &Expr|
             -> Result<(), DeriveError> {
                for (i, a) in coefs {
                    let slot = if *i < n { &mut q[*i] } else { &mut u[*i - n] };
                    ctx(slot.add_product(a, scale, Rational::ONE), what)?;
                }
                Ok(())
            };
            let one = Expr::one();
            let minus = Expr::constant(Rational::int(-1));
            match &o.kind {
                OutputKind::Disp(l) => put(
                    &stretch_coeffs(model, l, what)?,
                    &mut row.q,
                    &mut row.u,
                    &one,
                )?,
                OutputKind::Vel(l) => put(
                    &stretch_coeffs(model, l, what)?,
                    &mut row.qd,
                    &mut row.ud,
                    &one,
                )?,
                OutputKind::Accel(l) => {
                    let mut dummy = zeros(r);
                    put(
                        &stretch_coeffs(model, l, what)?,
                        &mut row.qdd,
                        &mut dummy,
                        &one,
                    )?
                }
                OutputKind::Deflection(ei) => {
                    let el = &model.elements[*ei];
                    put(
                        &stretch_coeffs(model, &el.stretch, what)?,
                        &mut row.q,
                        &mut row.u,
                        &minus,
                    )?
                }
                OutputKind::Force(ei) | OutputKind::Load(ei) => {
                    if let Some(x) = nl.iter().position(|e| e.element == *ei) {
                        row.delta[x] = Expr::one();
                    }
                    if let OutputKind::Load(_) = &o.kind {
                        row.static_load = Some(*ei);
                    }
                    let el = &model.elements[*ei];
                    let s = stretch_coeffs(model, &el.stretch, what)?;
                    if let Some(k) = &el.stiffness {
                        let k = ctx(coefficient(k, what)?.neg(), what)?;
                        put(&s, &mut row.q, &mut row.u, &k)?;
                    }
                    if let Some(c) = &el.damping {
                        let c = ctx(coefficient(c, what)?.neg(), what)?;
                        put(&s, &mut row.qd, &mut row.ud, &c)?;
                    }
                }
            }
            out_rows.push(row);
        }
        let vel_inputs: Vec<usize> = (0..r)
            .filter(|&j| {
                (0..n).any(|i| !g.get(i, j).is_zero())
                    || out_rows.iter().any(|o| !o.ud[j].is_zero())
            })
            .collect();
        Ok(Derivation {
            name: model.name.clone(),
            params: model.params.iter().map(|p| p.name.clone()).collect(),
            coords,
            roads,
            actuators: actuators
                .iter()
                .map(|&a| model.elements[a].name.clone())
                .collect(),
            vel_inputs,
            outputs: model.outputs.iter().map(|o| o.name.clone()).collect(),
            t,
            v,
            d,
            m: mm,
            c,
            k,
            f,
            g,
            e,
            out_rows,
            gravity,
            g_accel,
            nl,
        })
    }

    /// Number of coordinates.
    pub fn dof(&self) -> usize {
        self.coords.len()
    }

    /// State names: the coordinates, then their rates (`x'`).
    pub fn states(&self) -> Vec<String> {
        self.coords
            .iter()
            .cloned()
            .chain(self.coords.iter().map(|c| format!("{c}'")))
            .collect()
    }

    /// State-space input names: road displacements, the road velocities in
    /// [`Derivation::vel_inputs`] (as `y'`), then actuator forces.
    pub fn inputs(&self) -> Vec<String> {
        let mut v = self.roads.clone();
        v.extend(
            self.vel_inputs
                .iter()
                .map(|&j| format!("{}'", self.roads[j])),
        );
        v.extend(self.actuators.iter().cloned());
        v
    }

    /// Parameter names as `&str`, for printing.
    pub fn names(&self) -> Vec<&str> {
        self.params.iter().map(String::as_str).collect()
    }

    /// The exact state space, when `M` is diagonal with monomial entries.
    ///
    /// # Errors
    /// Overflow of the exact arithmetic.
    pub fn symbolic_state_space(&self) -> Result<Option<SymStateSpace>, DeriveError> {
        let n = self.dof();
        if !self.m.is_diagonal() {
            return Ok(None);
        }
        let mut minv = Vec::with_capacity(n);
        for i in 0..n {
            match ctx(Expr::one().div(self.m.get(i, i)), || "M^-1".to_string())? {
                Some(x) => minv.push(x),
                None => return Ok(None),
            }
        }
        let nr = self.roads.len();
        let nv = self.vel_inputs.len();
        let ni = nr + nv + self.actuators.len();
        // Rows of M^-1 [ -K | -C | F | G_v | E ].
        let mut a = SymMatrix::zeros(2 * n, 2 * n);
        let mut b = SymMatrix::zeros(2 * n, ni);
        let err = |w: &str| DeriveError::Overflow {
            what: w.to_string(),
            source: Overflow,
        };
        for (i, minv_i) in minv.iter().enumerate() {
            *a.at(i, n + i) = Expr::one();
            let neg_minv_i = minv_i.neg().map_err(|_| err("A"))?;
            for j in 0..n {
                *a.at(n + i, j) = neg_minv_i.mul(self.k.get(i, j)).map_err(|_| err("A"))?;
                *a.at(n + i, n + j) = neg_minv_i.mul(self.c.get(i, j)).map_err(|_| err("A"))?;
            }
            for j in 0..nr {
                *b.at(n + i, j) = minv_i.mul(self.f.get(i, j)).map_err(|_| err("B"))?;
            }
            for (x, &j) in self.vel_inputs.iter().enumerate() {
                *b.at(n + i, nr + x) = minv_i.mul(self.g.get(i, j)).map_err(|_| err("B"))?;
            }
            for j in 0..self.actuators.len() {
                *b.at(n + i, nr + nv + j) = minv_i.mul(self.e.get(i, j)).map_err(|_| err("B"))?;
            }
        }
        let no = self.out_rows.len();
        let mut cy = SymMatrix::zeros(no, 2 * n);
        let mut dy = SymMatrix::zeros(no, ni);
        for (o, row) in self.out_rows.iter().enumerate() {
            let w = || format!("output `{}`", self.outputs[o]);
            let qdd: Vec<(usize, &Expr)> = row
                .qdd
                .iter()
                .enumerate()
                .filter(|(_, a)| !a.is_zero())
                .collect();
            for j in 0..2 * n {
                let mut acc = if j < n {
                    row.q[j].clone()
                } else {
                    row.qd[j - n].clone()
                };
                for &(i, a_i) in &qdd {
                    ctx(acc.add_product(a_i, a.get(n + i, j), Rational::ONE), w)?;
                }
                *cy.at(o, j) = acc;
            }
            for j in 0..ni {
                let mut acc = if j < nr {
                    row.u[j].clone()
                } else if j < nr + nv {
                    row.ud[self.vel_inputs[j - nr]].clone()
                } else {
                    Expr::zero()
                };
                for &(i, a_i) in &qdd {
                    ctx(acc.add_product(a_i, b.get(n + i, j), Rational::ONE), w)?;
                }
                *dy.at(o, j) = acc;
            }
        }
        Ok(Some(SymStateSpace { a, b, cy, dy }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_squares_accumulate_in_place() {
        let names = ["k", "a"];
        let k = Expr::param(0).unwrap();
        let a = Expr::param(1).unwrap();
        let mut q = Quadratic::new(vec!["x".into(), "y".into(), "z".into()]);
        // 1/2 k (x - a y)^2, twice over: the coefficients add up.
        let lin = [(0, Expr::one()), (1, a.neg().unwrap())];
        q.add_half_square(&k, &lin).unwrap();
        q.add_half_square(&k, &lin).unwrap();
        let show = |e: &Expr| e.display(&names).to_string();
        let coef = |i, j| q.coef(i, j).map(show);
        assert_eq!(coef(0, 0).as_deref(), Some("k"));
        assert_eq!(coef(1, 0).as_deref(), Some("-2*k*a"));
        assert_eq!(coef(1, 1).as_deref(), Some("k*a^2"));
        assert_eq!(coef(2, 2).as_deref(), Some("0"));
        assert_eq!(coef(3, 0), None);
        assert!(q.hessian(0, 3).unwrap().is_zero());
        assert_eq!(show(&q.hessian(1, 1).unwrap()), "2*k*a^2");
        assert_eq!(show(&q.hessian_signed(0, 1, true).unwrap()), "2*k*a");
        assert_eq!(show(&q.hessian_signed(0, 0, true).unwrap()), "-2*k");
        assert_eq!(q.display(&names), "k*x^2 - 2*k*a*x*y + k*a^2*y^2");
        // An opposite half square cancels to nothing.
        let mut two_k = k.clone();
        two_k.add_assign(&k).unwrap();
        q.add_half_square(&two_k.neg().unwrap(), &lin).unwrap();
        assert_eq!(q.terms().count(), 0);
        assert_eq!(q.display(&names), "0");
    }
}
