//! The nonlinear elements of a model (tyre lift-off, bump and rebound stops, asymmetric
//! and tabulated dampers) in the emitted code, with the semantics of
//! [`crate::numeric::Numeric::rhs`] and [`crate::numeric::Numeric::outputs_at`]:
//!
//! `x' = A x + B u + sum_e w_e delta_e(c_e, c'_e)`,
//! `y = C x + D u + sum_e dy_e delta_e + y0`,
//!
//! with `c = -(J q + J_u u)` the compression of element `e` (its rate `c'` from `q'` and
//! the road velocities), `delta_e` its law's force minus the linearisation that `K` and
//! `C` hold, `w_e = [0; M^-1 J^T]`, `dy_e` its weight in each output (the `force` or
//! `load` output of the element itself, and the accelerations through `w_e`), and `y0` the
//! static loads of `load` outputs.
//!
//! [`NlPlan`] is computed once (by [`super::plan::Plan::new`]); `Model::new` fills the
//! arrays `jac` (the compression coefficients that are not exact constants), `law` (the
//! law constants: static loads, gaps, stiffnesses, half differences of damping), `w`
//! (the structural non-zeros of `M^-1 J^T`), `dy` and `y0`, after solving the static
//! equilibrium `K q0 = g * gravity` by a fixed-size elimination with partial pivoting when
//! a lift-off tyre or a `load` output needs it. `Model::corrections` evaluates every
//! `delta_e` branch-free (`ramp(x) = max(0, x)` as a select, `abs`); `derivative` and
//! `outputs` add them along their rows. A linear model has no `NlPlan`, and its module is
//! unchanged.

use std::collections::{BTreeMap, BTreeSet};

use model_dsl::Rational;
use proc_macro2::{Ident, TokenStream};
use quote::quote;

use super::api::{self, ident};
use super::plan::{note, Names};
use super::tokens::{doc, expr, int, paren_if_sum, Prec};
use crate::expr::{Expr, Mono};
use crate::lagrange::{Derivation, NlLaw};

/// A coefficient of a compression row: an exact constant, or entry `k` of `jac`.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Coef {
    Const(Rational),
    Stored(usize),
}

/// One nonlinear element.
#[derive(Clone, Debug)]
pub(super) struct NlElem {
    /// Its name.
    pub(super) name: String,
    /// Its law.
    pub(super) law: NlLaw,
    /// `J` over the coordinates: `(coordinate, J_i)`, structural non-zeros.
    pub(super) jq: Vec<(usize, Expr)>,
    /// Terms of `c` over the state (positions) and the inputs (road displacements).
    pub(super) cx: Vec<(usize, Coef)>,
    pub(super) cu: Vec<(usize, Coef)>,
    /// Terms of `c'` over the state (velocities) and the inputs (road velocities).
    pub(super) cdx: Vec<(usize, Coef)>,
    pub(super) cdu: Vec<(usize, Coef)>,
    /// First index of its constants in `law`.
    pub(super) law_at: usize,
    /// Structural non-zeros of `M^-1 J^T`: `(coordinate, index in w)`, shared by the
    /// elements of its group.
    pub(super) w: Vec<(usize, usize)>,
    /// Its group: the elements on one kinematic row (a corner's damper and stops) share
    /// their compression and `w`, and their corrections are summed before `w` applies.
    pub(super) group: usize,
}

impl NlElem {
    /// Whether the law reads the compression, and its rate.
    pub(super) fn reads(&self) -> (bool, bool) {
        match &self.law {
            NlLaw::LiftOff { d, .. } => (true, !d.is_zero()),
            NlLaw::Stop { .. } => (true, false),
            NlLaw::Asymmetric { .. } | NlLaw::Table { .. } => (false, true),
        }
    }

    /// How many constants of `law` it has.
    fn n_law(&self) -> usize {
        match &self.law {
            NlLaw::LiftOff { d, .. } => {
                if d.is_zero() {
                    2
                } else {
                    3
                }
            }
            NlLaw::Stop { .. } => 2,
            NlLaw::Asymmetric { .. } => 1,
            NlLaw::Table { .. } => 0,
        }
    }
}

/// The weight of element `elem`'s correction in output `row`.
#[derive(Clone, Debug)]
pub(super) struct DyEntry {
    pub(super) row: usize,
    pub(super) elem: usize,
    /// An exact constant, or entry `k` of `dy` with its direct part and its `q''` weights
    /// on entries of `w`.
    pub(super) konst: Option<Rational>,
    pub(super) k: usize,
    pub(super) direct: Expr,
    pub(super) via: Vec<(Expr, usize)>,
}

/// What the nonlinear part of a module needs.
#[derive(Clone, Debug)]
pub(super) struct NlPlan {
    pub(super) elems: Vec<NlElem>,
    /// The groups of elements on one row, each listing its elements.
    pub(super) groups: Vec<Vec<usize>>,
    /// The element form of the derivative, when it applies.
    pub(super) ef: Option<EfPlan>,
    /// The expressions of `jac`.
    pub(super) jac: Vec<Expr>,
    pub(super) n_law: usize,
    pub(super) n_w: usize,
    pub(super) dy: Vec<DyEntry>,
    pub(super) n_dy: usize,
    /// Outputs with a static load: `(output, index in y0)`.
    pub(super) y0: Vec<(usize, usize)>,
    /// `load` outputs of lift-off tyres, clamped at zero.
    pub(super) clamp: BTreeSet<usize>,
    /// Whether `Model::new` solves the static equilibrium.
    pub(super) needs_static: bool,
    /// Locals of `Model::new`: the arrays and the equilibrium's scratch.
    pub(super) locals: BTreeMap<&'static str, Ident>,
}

impl NlPlan {
    pub(super) fn get(&self, k: &str) -> &Ident {
        &self.locals[k]
    }
}

/// One kinematic row of the element form: every element on it (springs, dampers, tyres,
/// bars, the nonlinear ones), their stiffnesses and dampings summed.
#[derive(Clone, Debug)]
pub(super) struct EfGroup {
    /// `J` over the coordinates.
    pub(super) jq: Vec<(usize, Expr)>,
    /// Stiffness and damping, summed (zero when none).
    pub(super) k: Expr,
    pub(super) c: Expr,
    /// Terms of the compression and its rate, as in [`NlElem`].
    pub(super) cx: Vec<(usize, Coef)>,
    pub(super) cu: Vec<(usize, Coef)>,
    pub(super) cdx: Vec<(usize, Coef)>,
    pub(super) cdu: Vec<(usize, Coef)>,
    /// The nonlinear elements on the row.
    pub(super) nl: Vec<usize>,
    /// Indices in `ef` of the stiffness and the damping (when non-zero).
    pub(super) at_k: Option<usize>,
    pub(super) at_c: Option<usize>,
    /// `M^-1 J^T`: `(coordinate, index in ef)`.
    pub(super) w: Vec<(usize, usize)>,
}

/// The element form of a nonlinear model's derivative: `q'' = M^-1 (sum_g J_g^T phi_g + E f)`
/// with `phi_g = k_g c_g + d_g c'_g + sum delta` the force along row `g` (positive pushing
/// its ends apart). It needs a diagonal mass matrix and `K`, `C`, `F`, `G` that are exactly
/// the sums over the elements' rows (checked exactly at emission; else the matrix form).
/// It shares each row's compression between the linear and the nonlinear elements on it
/// (a corner's spring, damper and stops), where the matrix form sums every coupling.
#[derive(Clone, Debug)]
pub(super) struct EfPlan {
    pub(super) groups: Vec<EfGroup>,
    /// Length of `ef`.
    pub(super) n_ef: usize,
}

/// A row of the element form while it is gathered: `J`, stiffness, damping, nonlinear
/// elements.
type Row = (Vec<(usize, Expr)>, Expr, Expr, Vec<usize>);

/// A table's hinge form: constant, slope, and `(knot, change of slope)` at each interior knot.
type Hinges = (Rational, Rational, Vec<(Rational, Rational)>);

/// The element form, when it applies (see [`EfPlan`]).
fn element_form(
    d: &Derivation,
    info: &crate::info::ModelInfo,
    diagonal: bool,
    elems: &[NlElem],
    coef: &mut dyn FnMut(Expr) -> Coef,
) -> Option<EfPlan> {
    if !diagonal || elems.is_empty() {
        return None;
    }
    let n = d.dof();
    let nr = d.roads.len();
    // Every element with a stiffness, a damping or a law, grouped by its row.
    let mut rows: Vec<Row> = Vec::new();
    for (ei, el) in info.elements.iter().enumerate() {
        let nl: Option<usize> = d.nl.iter().position(|r| r.element == ei);
        if el.k.is_none() && el.c.is_none() && nl.is_none() {
            continue;
        }
        if el.row.is_empty() {
            return None;
        }
        let k = el.k.clone().unwrap_or_default();
        let c = el.c.clone().unwrap_or_default();
        match rows.iter_mut().find(|r| r.0 == el.row) {
            Some(r) => {
                r.1.add_assign(&k).ok()?;
                r.2.add_assign(&c).ok()?;
                r.3.extend(nl);
            }
            None => rows.push((el.row.clone(), k, c, nl.into_iter().collect())),
        }
    }
    // Exactly the matrices of the derivation: K, C over the coordinates, F, G over roads.
    let (mut kk, mut cc) = (
        vec![vec![Expr::zero(); n]; n],
        vec![vec![Expr::zero(); n]; n],
    );
    let (mut ff, mut gg) = (
        vec![vec![Expr::zero(); nr]; n],
        vec![vec![Expr::zero(); nr]; n],
    );
    let m1 = Rational::int(-1);
    for (row, k, c, _) in &rows {
        for (i, a) in row.iter().filter(|(i, _)| *i < n) {
            for (j, b) in row {
                let ab = a.mul(b).ok()?;
                if *j < n {
                    kk[*i][*j].add_product(k, &ab, Rational::ONE).ok()?;
                    cc[*i][*j].add_product(c, &ab, Rational::ONE).ok()?;
                } else {
                    ff[*i][j - n].add_product(k, &ab, m1).ok()?;
                    gg[*i][j - n].add_product(c, &ab, m1).ok()?;
                }
            }
        }
    }
    for i in 0..n {
        for j in 0..n {
            if kk[i][j] != *d.k.get(i, j) || cc[i][j] != *d.c.get(i, j) {
                return None;
            }
        }
        for r in 0..nr {
            if ff[i][r] != *d.f.get(i, r) || gg[i][r] != *d.g.get(i, r) {
                return None;
            }
        }
    }
    // A damped row on a road needs that road's velocity among the inputs.
    let neg = |e: &Expr| e.neg().unwrap_or_default();
    let mut groups = Vec::new();
    let mut n_ef = 0;
    for (row, k, c, nl) in rows {
        let jq: Vec<(usize, Expr)> = row.iter().filter(|(i, _)| *i < n).cloned().collect();
        let mut g = EfGroup {
            cx: jq.iter().map(|(i, j)| (*i, coef(neg(j)))).collect(),
            cdx: jq.iter().map(|(i, j)| (n + i, coef(neg(j)))).collect(),
            cu: Vec::new(),
            cdu: Vec::new(),
            jq,
            at_k: None,
            at_c: None,
            w: Vec::new(),
            nl,
            k,
            c,
        };
        for (r, b) in row.iter().filter(|(i, _)| *i >= n) {
            g.cu.push((r - n, coef(neg(b))));
            if let Some(v) = d.vel_inputs.iter().position(|&x| x == r - n) {
                g.cdu.push((nr + v, coef(neg(b))));
            } else if !g.c.is_zero() {
                return None;
            }
        }
        if !g.k.is_zero() {
            g.at_k = Some(n_ef);
            n_ef += 1;
        }
        if !g.c.is_zero() {
            g.at_c = Some(n_ef);
            n_ef += 1;
        }
        groups.push(g);
    }
    for g in &mut groups {
        for (i, _) in &g.jq {
            g.w.push((*i, n_ef));
            n_ef += 1;
        }
    }
    // A nonlinear element's compression terms are the group's (so that the two
    // computations are the same expression).
    for g in &groups {
        for &e in &g.nl {
            if elems[e].cx != g.cx || elems[e].cu != g.cu {
                return None;
            }
        }
    }
    Some(EfPlan { groups, n_ef })
}

/// Whether a derivation needs the nonlinear part: nonlinear elements, or a static load.
pub(super) fn is_nonlinear(d: &Derivation) -> bool {
    !d.nl.is_empty() || d.out_rows.iter().any(|o| o.static_load.is_some())
}

/// The nonlinear plan, `None` for a linear model. `comp` are the connected components of
/// the coordinates through `M`; names, shared monomials and used parameters are noted.
pub(super) fn plan(
    d: &Derivation,
    info: &crate::info::ModelInfo,
    diagonal: bool,
    comp: &[usize],
    names: &mut Names,
    shared: &mut BTreeMap<Mono, Ident>,
    used: &mut BTreeSet<usize>,
) -> Option<NlPlan> {
    if !is_nonlinear(d) {
        return None;
    }
    let n = d.dof();
    let nr = d.roads.len();
    let neg = |e: &Expr| e.neg().unwrap_or_default();
    let mut jac: Vec<Expr> = Vec::new();
    let coef = |e: Expr, jac: &mut Vec<Expr>| -> Coef {
        match e.as_constant() {
            Some(c) => Coef::Const(c),
            None => {
                if let Some(k) = jac.iter().position(|x| *x == e) {
                    Coef::Stored(k)
                } else {
                    jac.push(e);
                    Coef::Stored(jac.len() - 1)
                }
            }
        }
    };
    let (mut n_law, mut n_w) = (0, 0);
    let mut elems: Vec<NlElem> = Vec::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for row in &d.nl {
        let jq: Vec<(usize, Expr)> = (0..n)
            .filter(|&i| !row.q[i].is_zero())
            .map(|i| (i, row.q[i].clone()))
            .collect();
        let mut cx = Vec::new();
        let mut cdx = Vec::new();
        for (i, j) in &jq {
            let c = coef(neg(j), &mut jac);
            cx.push((*i, c.clone()));
            cdx.push((n + i, c));
        }
        let mut cu = Vec::new();
        for j in 0..nr {
            if !row.u[j].is_zero() {
                cu.push((j, coef(neg(&row.u[j]), &mut jac)));
            }
        }
        let mut cdu = Vec::new();
        for (v, &j) in d.vel_inputs.iter().enumerate() {
            if !row.u[j].is_zero() {
                cdu.push((nr + v, coef(neg(&row.u[j]), &mut jac)));
            }
        }
        // An earlier element on the same row (same J and J_u) gives its group.
        let same = groups.iter().position(|g| {
            let f = &d.nl[g[0]];
            f.q == row.q && f.u == row.u
        });
        let (w, group) = match same {
            Some(g) => {
                groups[g].push(elems.len());
                (elems[groups[g][0]].w.clone(), g)
            }
            None => {
                let mut w = Vec::new();
                for i in 0..n {
                    if jq.iter().any(|(k, _)| comp[*k] == comp[i]) {
                        w.push((i, n_w));
                        n_w += 1;
                    }
                }
                groups.push(vec![elems.len()]);
                (w, groups.len() - 1)
            }
        };
        let e = NlElem {
            group,
            name: row.name.clone(),
            law: row.law.clone(),
            jq,
            cx,
            cu,
            cdx,
            cdu,
            law_at: n_law,
            w,
        };
        n_law += e.n_law();
        elems.push(e);
    }
    let ef = element_form(d, info, diagonal, &elems, &mut |e| coef(e, &mut jac));
    if let Some(ef) = &ef {
        for g in &ef.groups {
            note(&g.k, names, shared, used, d);
            note(&g.c, names, shared, used, d);
            for (_, j) in &g.jq {
                note(j, names, shared, used, d);
            }
        }
    }
    for e in &jac {
        note(e, names, shared, used, d);
    }
    for e in &elems {
        for (_, j) in &e.jq {
            note(j, names, shared, used, d);
        }
        match &e.law {
            NlLaw::LiftOff { k, d: damp } => {
                note(k, names, shared, used, d);
                note(damp, names, shared, used, d);
            }
            NlLaw::Stop { gap, k, .. } => {
                note(gap, names, shared, used, d);
                note(k, names, shared, used, d);
            }
            NlLaw::Asymmetric { comp, reb } => {
                note(comp, names, shared, used, d);
                note(reb, names, shared, used, d);
            }
            NlLaw::Table { .. } => {}
        }
    }
    // Output weights of the corrections.
    let mut dy = Vec::new();
    let mut n_dy = 0;
    let mut y0 = Vec::new();
    let mut clamp = BTreeSet::new();
    for (o, row) in d.out_rows.iter().enumerate() {
        for (x, e) in elems.iter().enumerate() {
            let direct = row.delta[x].clone();
            let via: Vec<(Expr, usize)> =
                e.w.iter()
                    .filter(|(i, _)| !row.qdd[*i].is_zero())
                    .map(|(i, k)| (row.qdd[*i].clone(), *k))
                    .collect();
            if direct.is_zero() && via.is_empty() {
                continue;
            }
            let konst = if via.is_empty() {
                direct.as_constant()
            } else {
                None
            };
            let k = if konst.is_none() {
                note(&direct, names, shared, used, d);
                for (w, _) in &via {
                    note(w, names, shared, used, d);
                }
                n_dy += 1;
                n_dy - 1
            } else {
                0
            };
            dy.push(DyEntry {
                row: o,
                elem: x,
                konst,
                k,
                direct,
                via,
            });
        }
        if let Some(ei) = row.static_load {
            for q in &row.q {
                note(q, names, shared, used, d);
            }
            y0.push((o, y0.len()));
            if d.nl
                .iter()
                .any(|e| e.element == ei && matches!(e.law, NlLaw::LiftOff { .. }))
            {
                clamp.insert(o);
            }
        }
    }
    let needs_static =
        elems.iter().any(|e| matches!(e.law, NlLaw::LiftOff { .. })) || !y0.is_empty();
    if needs_static {
        for j in 0..n {
            for i in 0..n {
                note(d.k.get(i, j), names, shared, used, d);
            }
        }
        for g in &d.gravity {
            note(g, names, shared, used, d);
        }
    }
    // Gravity is read only by the static loads (`Params::validate` checks its value).
    let loaded = needs_static && d.gravity.iter().any(|g| !g.is_zero());
    if let Some(g) = d.g_accel.as_ref().filter(|_| loaded) {
        note(g, names, shared, used, d);
    }
    let mut locals = BTreeMap::new();
    for k in [
        "stiffness",
        "q_static",
        "jac",
        "law",
        "w",
        "dy",
        "y0",
        "gravity",
        "ef",
        "lanes",
    ] {
        locals.insert(k, names.fresh(k));
    }
    Some(NlPlan {
        elems,
        groups,
        ef,
        jac,
        n_law,
        n_w,
        dy,
        n_dy,
        y0,
        clamp,
        needs_static,
        locals,
    })
}

/// A signed sum of `coef * v[i]` terms, `0.0` when empty.
pub(super) fn lin(terms: &[(usize, Coef)], v: &Ident, jac: &Ident, p: Prec) -> TokenStream {
    let mut out = TokenStream::new();
    for (k, (i, c)) in terms.iter().enumerate() {
        let ii = int(*i);
        let (neg, t) = match c {
            Coef::Const(r) if *r == Rational::ONE => (false, quote!(#v[#ii])),
            Coef::Const(r) if *r == Rational::int(-1) => (true, quote!(#v[#ii])),
            Coef::Const(r) => {
                let l = p.lit(r.abs().to_f64());
                (r.numer() < 0, quote!(#l * #v[#ii]))
            }
            Coef::Stored(s) => {
                let s = int(*s);
                (false, quote!(#jac[#s] * #v[#ii]))
            }
        };
        out.extend(match (k, neg) {
            (0, false) => t,
            (0, true) => quote!(-#t),
            (_, false) => quote!(+ #t),
            (_, true) => quote!(- #t),
        });
    }
    if out.is_empty() {
        p.lit(0.0)
    } else {
        out
    }
}

/// `a + b` of two signed sums, dropping a literal zero.
fn plus(a: TokenStream, b: TokenStream, p: Prec) -> TokenStream {
    let zero = p.lit(0.0).to_string();
    match (a.to_string() == zero, b.to_string() == zero) {
        (true, _) => b,
        (false, true) => a,
        _ => quote!(#a + #b),
    }
}

/// The terms of a table's correction `F(v) - slope v` in hinge form:
/// `a + b v + sum_i d_i max(0, v - v_i)` over the interior knots, exact.
pub(super) fn table_terms(points: &[(Rational, Rational)], slope: Rational) -> Option<Hinges> {
    let s = |i: usize| -> Option<Rational> {
        let (v0, f0) = points.get(i)?;
        let (v1, f1) = points.get(i + 1)?;
        f1.checked_sub(*f0)?.checked_div(v1.checked_sub(*v0)?)
    };
    let (v0, f0) = *points.first()?;
    let s0 = s(0)?;
    let a = f0.checked_sub(s0.checked_mul(v0)?)?;
    let b = s0.checked_sub(slope)?;
    let mut knees = Vec::new();
    for (i, (v, _)) in points
        .iter()
        .enumerate()
        .take(points.len().saturating_sub(1))
        .skip(1)
    {
        let dd = s(i)?.checked_sub(s(i - 1)?)?;
        if !dd.is_zero() {
            knees.push((*v, dd));
        }
    }
    Some((a, b, knees))
}

/// `Model::road_edge` (emitted when a damper or a damped tyre touches a road): the state
/// just after the roads' heights jump, with the impulse each law allows (see
/// `sprung_laws`, "Road edges"): `B_v dh` of the linearisation plus, per kinematic
/// group, `M^-1 J^T` times the correction impulse of its laws at `s = cdu . dh` (a
/// lift-off tyre `ramp(-d s)`, an asymmetric damper `(comp - reb)/2 |s|`, a table
/// `b s + (sum of its knees) ramp(s)` in hinge form, a stop nothing). What
/// `sprung_ride::nonlinear::Plant::edge_jump` applies at a road edge.
pub(super) fn road_edge_method(plan: &super::plan::Plan, nl: &NlPlan, p: Prec) -> TokenStream {
    let d = plan.d;
    let (n, nr, nv) = (plan.n, plan.nr, plan.nv);
    if nv == 0 {
        return quote!();
    }
    let (dh, j, l, b, w, out) = (
        ident("dh"),
        ident("j"),
        ident("l"),
        ident("b"),
        ident("w"),
        ident("out"),
    );
    let ramp = ident(api::RAMP);
    let mut body = TokenStream::new();
    let mut reads = [false; 4]; // jac, law, b, w
                                // B_v dh: the entries of B on the road velocities.
    for (k, &(i, col)) in plan.xnz.iter().enumerate() {
        if col >= 2 * n + nr && col < 2 * n + nr + nv {
            let road = int(d.vel_inputs[col - 2 * n - nr]);
            let (kk, row) = (int(plan.xpos[k]), int(n + i));
            body.extend(quote!(#out[#row] += #b[#kk] * #dh[#road];));
            reads[2] = true;
        }
    }
    for (gi, g) in nl.groups.iter().enumerate() {
        let first = &nl.elems[g[0]];
        // The rate's terms on the road velocities, as terms of dh.
        let terms: Vec<(usize, Coef)> = first
            .cdu
            .iter()
            .filter(|(i, _)| *i >= nr && *i < nr + nv)
            .map(|(i, c)| (d.vel_inputs[i - nr], c.clone()))
            .collect();
        if terms.is_empty() {
            continue;
        }
        let mut imps = Vec::new();
        for &k in g {
            let e = &nl.elems[k];
            let at = |i: usize| int(e.law_at + i);
            let sg = quote::format_ident!("s{}", gi);
            match &e.law {
                NlLaw::LiftOff { d, .. } if !d.is_zero() => {
                    let dd = at(2);
                    reads[1] = true;
                    imps.push(quote!(#ramp(-(#l[#dd] * #sg))));
                }
                NlLaw::Asymmetric { .. } => {
                    let h = at(0);
                    reads[1] = true;
                    imps.push(quote!(#l[#h] * #sg.abs()));
                }
                NlLaw::Table { points, slope } => {
                    let (bb, knees) = match table_terms(points, *slope) {
                        Some((_, bb, k)) => (
                            bb.to_f64(),
                            k.iter().map(|(_, dd)| dd.to_f64()).sum::<f64>(),
                        ),
                        None => {
                            let v: Vec<(f64, f64)> = points
                                .iter()
                                .map(|(v, f)| (v.to_f64(), f.to_f64()))
                                .collect();
                            let sl = |i: usize| (v[i + 1].1 - v[i].1) / (v[i + 1].0 - v[i].0);
                            let last = v.len().saturating_sub(2);
                            (sl(0) - slope.to_f64(), sl(last) - sl(0))
                        }
                    };
                    let (bl, kl) = (p.lit(bb), p.lit(knees));
                    imps.push(quote!(#bl * #sg + #kl * #ramp(#sg)));
                }
                _ => {}
            }
        }
        if imps.is_empty() {
            continue;
        }
        if terms.iter().any(|(_, c)| matches!(c, Coef::Stored(_))) {
            reads[0] = true;
        }
        let sg = quote::format_ident!("s{}", gi);
        let pg = quote::format_ident!("p{}", gi);
        let sv = lin(&terms, &dh, &j, p);
        body.extend(quote! {
            let #sg = #sv;
            let #pg = #(#imps)+*;
        });
        for &(i, k) in &first.w {
            let (row, k) = (int(n + i), int(k));
            body.extend(quote!(#out[#row] += #w[#k] * #pg;));
            reads[3] = true;
        }
    }
    let mut binds = TokenStream::new();
    for (r, (name, field)) in reads
        .iter()
        .zip([(&j, "jac"), (&l, "law"), (&b, "b"), (&w, "w")])
    {
        if *r {
            let f = ident(field);
            binds.extend(quote!(let #name = &self.#f;));
        }
    }
    let name = ident(api::ROAD_EDGE);
    let docs = doc("The state just after the roads' heights jump by `dh` (m, in `ROAD_NAMES` order: right limit minus left limit) at one instant: a step, a pothole's or a cleat's edge. Positions do not move; velocities move by the impulse each element's law allows, the limit of ever steeper ramps: a damped lift-off tyre pushes with `ct dh` on a step up and never pulls on a step down, an asymmetric damper gives the coefficient of the branch the edge drives, a table its end slope, the linear dampers `B_v dh`. What `sprung simulate` applies at a road edge.\n\nHow to step over a road with edges: pass `y` (right-continuous: the new height from the edge's instant on) and `y'` (zero on a flat piece; never the edge's `dh / dt`) to `rk4_step`, and at a sample instant where a road jumps call `x = road_edge(&x, &dh)` before the step that starts there. An edge between two samples is best moved to a sample instant (as `sprung simulate --method rk4` does when the edge falls on its grid).");
    quote! {
        #docs
        #[must_use]
        pub fn #name(&self, x: &State, #dh: &[Real; ROADS]) -> State {
            #binds
            let mut #out = *x;
            #body
            #out
        }
    }
}

/// The body of `Model::corrections`: one `delta` per element, branch-free.
pub(super) fn corrections_body(nl: &NlPlan, p: Prec) -> TokenStream {
    let (x, u, j, l) = (ident("x"), ident("u"), ident("j"), ident("l"));
    let ramp = ident(api::RAMP);
    let mut body = TokenStream::new();
    let mut outs = Vec::new();
    let reads_jac = !nl.jac.is_empty();
    let reads_law = nl.n_law > 0;
    if reads_jac {
        body.extend(quote!(let #j = &self.jac;));
    }
    if reads_law {
        body.extend(quote!(let #l = &self.law;));
    }
    // A group's compression and rate, computed once, where its first element needs them.
    let (mut have_c, mut have_cd) = (BTreeSet::new(), BTreeSet::new());
    for (k, e) in nl.elems.iter().enumerate() {
        let (rc, rcd) = e.reads();
        let c = quote::format_ident!("c{}", e.group);
        let cd = quote::format_ident!("cd{}", e.group);
        let f = quote::format_ident!("f{}", k);
        if rc && have_c.insert(e.group) {
            let v = plus(lin(&e.cx, &x, &j, p), lin(&e.cu, &u, &j, p), p);
            body.extend(quote!(let #c = #v;));
        }
        if rcd && have_cd.insert(e.group) {
            let v = plus(lin(&e.cdx, &x, &j, p), lin(&e.cdu, &u, &j, p), p);
            body.extend(quote!(let #cd = #v;));
        }
        let at = |i: usize| int(e.law_at + i);
        let v = match &e.law {
            NlLaw::LiftOff { d, .. } => {
                let (ft0, kk) = (at(0), at(1));
                if d.is_zero() {
                    quote!(#ramp(-(#l[#ft0] + #l[#kk] * #c)))
                } else {
                    let dd = at(2);
                    quote!(#ramp(-(#l[#ft0] + #l[#kk] * #c + #l[#dd] * #cd)))
                }
            }
            NlLaw::Stop { compression, .. } => {
                let (gap, kk) = (at(0), at(1));
                if *compression {
                    quote!(#l[#kk] * #ramp(#c - #l[#gap]))
                } else {
                    quote!(-#l[#kk] * #ramp(-#c - #l[#gap]))
                }
            }
            NlLaw::Asymmetric { .. } => {
                let h = at(0);
                quote!(#l[#h] * #cd.abs())
            }
            NlLaw::Table { points, slope } => table_tokens(points, *slope, &cd, p),
        };
        body.extend(quote!(let #f = #v;));
        outs.push(f);
    }
    quote! {
        #body
        [#(#outs),*]
    }
}

/// A table's correction at `cd`, from the exact hinge form (or, should the exact
/// arithmetic overflow, the same form in floating point).
fn table_tokens(
    points: &[(Rational, Rational)],
    slope: Rational,
    cd: &Ident,
    p: Prec,
) -> TokenStream {
    let ramp = ident(api::RAMP);
    let (a, b, knees): (f64, f64, Vec<(f64, f64)>) = match table_terms(points, slope) {
        Some((a, b, k)) => (
            a.to_f64(),
            b.to_f64(),
            k.iter().map(|(v, d)| (v.to_f64(), d.to_f64())).collect(),
        ),
        None => {
            let v: Vec<(f64, f64)> = points
                .iter()
                .map(|(v, f)| (v.to_f64(), f.to_f64()))
                .collect();
            let s = |i: usize| (v[i + 1].1 - v[i].1) / (v[i + 1].0 - v[i].0);
            let knees = (1..v.len().saturating_sub(1))
                .map(|i| (v[i].0, s(i) - s(i - 1)))
                .collect();
            (v[0].1 - s(0) * v[0].0, s(0) - slope.to_f64(), knees)
        }
    };
    let mut terms: Vec<TokenStream> = Vec::new();
    if a != 0.0 {
        terms.push(p.lit(a));
    }
    if b != 0.0 {
        let bl = p.lit(b);
        terms.push(quote!(#bl * #cd));
    }
    for (v, dd) in knees {
        let (vl, dl) = (p.lit(v), p.lit(dd));
        terms.push(quote!(#dl * #ramp(#cd - #vl)));
    }
    if terms.is_empty() {
        p.lit(0.0)
    } else {
        quote!(#(#terms)+*)
    }
}

/// `Model::new`'s nonlinear part: validity of the laws, the static equilibrium, the
/// arrays `jac`, `law`, `w`, `dy`, `y0`. `w_entry(i, group, J_i)` gives the tokens of entry
/// `i` of a group's `M^-1 J^T`: `J_i / M_ii` (diagonal mass) or the solved extra
/// right-hand side (coupled mass).
pub(super) fn new_body(
    d: &Derivation,
    nl: &NlPlan,
    p: Prec,
    pid: &[Ident],
    sh: &BTreeMap<Mono, Ident>,
    w_entry: &dyn Fn(usize, usize, &Expr) -> TokenStream,
) -> TokenStream {
    let n = d.dof();
    let ex = |e: &Expr| expr(e, p, pid, sh);
    let mut body = TokenStream::new();
    // The laws' constants and gravity were checked by `Params::validate`, which
    // `Model::new` calls first (the model file's checks, `ModelInfo::checks`).
    let (stiff, q0, gv) = (nl.get("stiffness"), nl.get("q_static"), nl.get("gravity"));
    if nl.needs_static {
        let mut sets = TokenStream::new();
        for j in 0..n {
            for i in 0..n {
                let e = d.k.get(i, j);
                if !e.is_zero() {
                    let v = ex(e);
                    let (ji, ii) = (int(j), int(i));
                    sets.extend(quote!(#stiff[#ji][#ii] = #v;));
                }
            }
        }
        let mut loads = TokenStream::new();
        if d.g_accel.is_some() {
            for (i, e) in d.gravity.iter().enumerate() {
                if !e.is_zero() {
                    let v = paren_if_sum(e, ex(e));
                    let ii = int(i);
                    loads.extend(quote!(#q0[#ii] = #gv * #v;));
                }
            }
        }
        if let Some(g) = d.g_accel.as_ref().filter(|_| !loads.is_empty()) {
            let g = ex(g);
            body.extend(quote!(let #gv = #g;));
        }
        let tiny = p.lit(p.singular_ratio());
        let solve = ident(api::SOLVE_PIVOTED);
        body.extend(quote! {
            // The static equilibrium under gravity, `K q0 = g * gravity`.
            let mut #stiff = [[0.0; DOF]; DOF];
            #sets
            let mut #q0: [Real; DOF] = [0.0; DOF];
            #loads
            if !#solve(&mut #stiff, &mut #q0, #tiny) {
                return ::core::result::Result::Err(ParamError::NoEquilibrium);
            }
        });
    }
    // jac
    let jac_v = nl.jac.iter().map(&ex);
    let (jac, law, w, dy, y0) = (
        nl.get("jac"),
        nl.get("law"),
        nl.get("w"),
        nl.get("dy"),
        nl.get("y0"),
    );
    body.extend(quote!(let #jac = [#(#jac_v),*];));
    // law
    let mut law_v = Vec::new();
    for e in &nl.elems {
        match &e.law {
            NlLaw::LiftOff { k, d: damp } => {
                // ft0 = k c0, c0 = -(J q0).
                let terms = e.jq.iter().enumerate().map(|(t, (i, j))| {
                    let ii = int(*i);
                    let v = quote!(#q0[#ii]);
                    let (neg, v) = match j.as_constant() {
                        Some(c) if c == Rational::ONE => (false, v),
                        Some(c) if c == Rational::int(-1) => (true, v),
                        _ => {
                            let jt = paren_if_sum(j, ex(j));
                            (false, quote!(#jt * #v))
                        }
                    };
                    match (t, neg) {
                        (0, false) => v,
                        (0, true) => quote!(-#v),
                        (_, false) => quote!(+ #v),
                        (_, true) => quote!(- #v),
                    }
                });
                let kt = paren_if_sum(k, ex(k));
                law_v.push(quote!(#kt * -(#(#terms)*)));
                law_v.push(ex(k));
                if !damp.is_zero() {
                    law_v.push(ex(damp));
                }
            }
            NlLaw::Stop { gap, k, .. } => {
                law_v.push(ex(gap));
                law_v.push(ex(k));
            }
            NlLaw::Asymmetric { comp, reb } => {
                let (c, r) = (paren_if_sum(comp, ex(comp)), paren_if_sum(reb, ex(reb)));
                law_v.push(quote!(0.5 * (#c - #r)));
            }
            NlLaw::Table { .. } => {}
        }
    }
    body.extend(quote!(let #law = [#(#law_v),*];));
    // w
    let mut w_v = Vec::new();
    for (x, g) in nl.groups.iter().enumerate() {
        let e = &nl.elems[g[0]];
        for (i, _) in &e.w {
            let j =
                e.jq.iter()
                    .find(|(k, _)| k == i)
                    .map(|(_, j)| j.clone())
                    .unwrap_or_default();
            w_v.push(w_entry(*i, x, &j));
        }
    }
    body.extend(quote!(let #w = [#(#w_v),*];));
    // ef: the element form's stiffnesses, dampings and `M^-1 J^T` per row.
    let mut ef_fin = quote!();
    if let Some(efp) = &nl.ef {
        let mut v: Vec<(usize, TokenStream)> = Vec::new();
        for g in &efp.groups {
            if let Some(k) = g.at_k {
                v.push((k, ex(&g.k)));
            }
            if let Some(k) = g.at_c {
                v.push((k, ex(&g.c)));
            }
            for ((i, k), (_, j)) in g.w.iter().zip(&g.jq) {
                v.push((*k, w_entry(*i, 0, j)));
            }
        }
        v.sort_by_key(|(k, _)| *k);
        let ef = nl.get("ef");
        let vals = v.into_iter().map(|(_, t)| t);
        body.extend(quote!(let #ef = [#(#vals),*];));
        ef_fin = quote!(&& all_finite(&#ef));
    }
    // dy
    let mut dy_v = Vec::new();
    for e in nl.dy.iter().filter(|e| e.konst.is_none()) {
        let mut terms = Vec::new();
        if !e.direct.is_zero() {
            terms.push(ex(&e.direct));
        }
        for (wt, k) in &e.via {
            let k = int(*k);
            let wv = quote!(#w[#k]);
            terms.push(match wt.as_constant() {
                Some(c) if c == Rational::ONE => wv,
                Some(c) if c == Rational::int(-1) => quote!(-#wv),
                _ => {
                    let t = paren_if_sum(wt, ex(wt));
                    quote!(#t * #wv)
                }
            });
        }
        dy_v.push(quote!(#(#terms)+*));
    }
    body.extend(quote!(let #dy = [#(#dy_v),*];));
    // y0: the static loads of `load` outputs, the row's stiffness part at q0.
    let mut y0_v = Vec::new();
    for (o, _) in &nl.y0 {
        let row = &d.out_rows[*o];
        let terms: Vec<TokenStream> = (0..n)
            .filter(|&i| !row.q[i].is_zero())
            .map(|i| {
                let ii = int(i);
                let qt = paren_if_sum(&row.q[i], ex(&row.q[i]));
                quote!(#qt * #q0[#ii])
            })
            .collect();
        y0_v.push(if terms.is_empty() {
            p.lit(0.0)
        } else {
            quote!(#(#terms)+*)
        });
    }
    body.extend(quote! {
        let #y0 = [#(#y0_v),*];
        if !(all_finite(&#jac) && all_finite(&#law) && all_finite(&#w) && all_finite(&#dy) && all_finite(&#y0) #ef_fin) {
            return ::core::result::Result::Err(ParamError::NonFiniteMatrix);
        }
    });
    body
}

/// The fields' initialisers of `Model { .. }`.
pub(super) fn fields_init(nl: &NlPlan, lanes: bool) -> Vec<TokenStream> {
    let ef: &[&str] = match (nl.ef.is_some(), lanes) {
        (true, true) => &["ef", "lanes"],
        (true, false) => &["ef"],
        _ => &[],
    };
    ["jac", "law", "w", "dy", "y0"]
        .into_iter()
        .chain(ef.iter().copied())
        .map(|f| {
            let (fi, v) = (ident(f), nl.get(f));
            if fi == *v {
                quote!(#fi)
            } else {
                quote!(#fi: #v)
            }
        })
        .collect()
}

/// A law in words, for the docs: its force as a deviation from static equilibrium.
pub(super) fn law_doc(e: &NlElem, names: &[&str]) -> String {
    // A sum in parentheses, a single term as it is.
    let show = |x: &Expr| {
        let t = x.display(names).to_string();
        if x.terms().len() > 1 {
            format!("({t})")
        } else {
            t
        }
    };
    match &e.law {
        NlLaw::LiftOff { k, d } => {
            let damp = if d.is_zero() {
                String::new()
            } else {
                format!(" + {} c'", show(d))
            };
            format!(
                "tyre with lift-off: contact force `max(0, F0 + {} c{damp})`, correction `max(0, -(F0 + {} c{damp}))`, `F0` its static load (from `K q0 = g * gravity`, computed by `Model::new`)",
                show(k),
                show(k)
            )
        }
        NlLaw::Stop {
            compression: true,
            gap,
            k,
        } => format!(
            "bump stop: `{} max(0, c - {})`",
            show(k),
            show(gap)
        ),
        NlLaw::Stop { gap, k, .. } => format!(
            "rebound stop: `-{} max(0, -c - {})`",
            show(k),
            show(gap)
        ),
        NlLaw::Asymmetric { comp, reb } => format!(
            "asymmetric damper: `{} c'` for `c' > 0` (compression), `{} c'` otherwise, linearised at the mean; correction `({} - {}) / 2 |c'|`",
            show(comp),
            show(reb),
            show(comp),
            show(reb)
        ),
        NlLaw::Table { points, slope } => {
            let pts: Vec<String> = points
                .iter()
                .map(|(v, f)| format!("({}, {})", v.to_f64(), f.to_f64()))
                .collect();
            format!(
                "tabulated damper: `F(c')` piecewise linear through `[{}]` (m/s, N), extended linearly, linearised at slope {} N*s/m; correction `F(c') - {} c'`",
                pts.join(", "),
                slope.to_f64(),
                slope.to_f64()
            )
        }
    }
}

/// The `Model` docs of a nonlinear model: the equations, each law with its parameters'
/// units, and what stays the linearisation's.
pub(super) fn model_doc(nl: &NlPlan, names: &[&str], units: &[(String, String)]) -> String {
    let mut s = String::from(
        "# Nonlinear elements\n`derivative` is `x' = A x + B u + sum_e w_e delta_e` and `outputs` is `y = C x + D u + sum_e dy_e delta_e + y0`, with `delta_e` the force correction of element `e` (its law's force minus the linearisation that `A` holds, N or N*m, see [`Model::corrections`]), `w_e = [0; M^-1 J_e^T]`, `dy_e` its weight in each output and `y0` the static loads of the `load` outputs. `c` is an element's compression (m, or rad for an angle; positive when its ends close), `c = -(J q + J_u y)`, and `c'` its rate (m/s or rad/s) from `q'` and the road velocities; every force is a deviation from static equilibrium, positive pushing the ends apart. The elements, in the order of `NONLINEAR_ELEMENTS`:\n",
    );
    for e in &nl.elems {
        s.push_str(&format!("- `{}`, {}.\n", e.name, law_doc(e, names)));
    }
    if !units.is_empty() {
        let u: Vec<String> = units.iter().map(|(n, u)| format!("`{n}` {u}")).collect();
        s.push_str(&format!(
            "\nUnits of the laws' parameters: {}.\n",
            u.join(", ")
        ));
    }
    if !nl.clamp.is_empty() {
        s.push_str("\nThe `load` output of a lift-off tyre is its total contact force, `max(0, ...)`: clamped at zero, so that rounding never makes it negative.\n");
    }
    s.push_str("\n`rk4_step` integrates the nonlinear model. `state_matrix`, `input_matrix`, `output_matrix`, `feedthrough_matrix`, `discretize`, `rk4_discretize` (and `discretize_held`), `DISCRETE`, `PHI` and `GAMMA` are the linearisation's at static equilibrium: tyres in contact, stops open, dampers at their linearised slope.");
    s
}

/// The docs line the linearisation's items carry in a nonlinear model.
pub(super) fn lin_note() -> TokenStream {
    let a = doc("");
    let b = doc("This model is nonlinear: this is its linearisation at static equilibrium (tyres in contact, stops open, dampers at their linearised slope), not the nonlinear model that `Model::derivative` and `Model::rk4_step` integrate.");
    quote!(#a #b)
}

/// The element form's derivative rows: each row's force `p<g>` (stiffness times
/// compression, damping times its rate, the corrections of its nonlinear elements) and,
/// per coordinate, the terms `ef[w] * p<g>`. `lets` binds the compressions and forces.
pub(super) fn ef_rows(
    nl: &NlPlan,
    ef: &EfPlan,
    n: usize,
    p: Prec,
) -> (TokenStream, Vec<Vec<TokenStream>>) {
    let (j, e) = (ident("j"), ident("ef"));
    let mut lets = TokenStream::new();
    if !nl.jac.is_empty() {
        lets.extend(quote!(let #j = &self.jac;));
    }
    lets.extend(quote!(let #e = &self.ef;));
    let (body, rows) = ef_rows_of(n, ef, p, &|_| true);
    lets.extend(body);
    (lets, rows)
}

/// [`ef_rows`] of the rows `keep` accepts, without binding `j` and `ef`.
pub(super) fn ef_rows_of(
    n: usize,
    ef: &EfPlan,
    p: Prec,
    keep: &dyn Fn(usize) -> bool,
) -> (TokenStream, Vec<Vec<TokenStream>>) {
    let (x, u, j, e) = (ident("x"), ident("u"), ident("j"), ident("ef"));
    let mut lets = TokenStream::new();
    let mut rows: Vec<Vec<TokenStream>> = vec![Vec::new(); n];
    for (gi, g) in ef.groups.iter().enumerate().filter(|(gi, _)| keep(*gi)) {
        let c = quote::format_ident!("c{}", gi);
        let cd = quote::format_ident!("cd{}", gi);
        let pg = quote::format_ident!("p{}", gi);
        let mut terms = Vec::new();
        if let Some(k) = g.at_k {
            let v = plus(lin(&g.cx, &x, &j, p), lin(&g.cu, &u, &j, p), p);
            lets.extend(quote!(let #c = #v;));
            let k = int(k);
            terms.push(quote!(#e[#k] * #c));
        }
        if let Some(k) = g.at_c {
            let v = plus(lin(&g.cdx, &x, &j, p), lin(&g.cdu, &u, &j, p), p);
            lets.extend(quote!(let #cd = #v;));
            let k = int(k);
            terms.push(quote!(#e[#k] * #cd));
        }
        for &m in &g.nl {
            let m = int(m);
            terms.push(quote!(f[#m]));
        }
        let v = if terms.is_empty() {
            p.lit(0.0)
        } else {
            quote!(#(#terms)+*)
        };
        lets.extend(quote!(let #pg = #v;));
        for (i, k) in &g.w {
            let k = int(*k);
            rows[*i].push(quote!(#e[#k] * #pg));
        }
    }
    (lets, rows)
}

/// The private helpers of a nonlinear model: `ramp` and, when the static equilibrium is
/// solved, `solve_pivoted`.
pub(super) fn helpers(nl: &NlPlan) -> TokenStream {
    let mut out = quote! {
        /// `max(0, x)` as a select (one `max` instruction where the target has one; `0`
        /// for NaN, like `Real::max`).
        #[inline(always)]
        fn ramp(x: Real) -> Real {
            if x > 0.0 { x } else { 0.0 }
        }
    };
    if nl.needs_static {
        out.extend(quote! {
            /// Solves `k q = b` in place (`b` becomes `q`) by Gaussian elimination with
            /// partial pivoting on a column-major `k`. `false` when a pivot is below
            /// `tiny` times the largest entry (no unique solution: a rigid-body mode) or
            /// when an entry or the solution is not finite.
            #[allow(clippy::needless_range_loop, clippy::manual_swap, clippy::neg_cmp_op_on_partial_ord)]
            fn solve_pivoted<const N: usize>(k: &mut [[Real; N]; N], b: &mut [Real; N], tiny: Real) -> bool {
                let mut scale: Real = 0.0;
                for col in k.iter() {
                    for &v in col {
                        if !v.is_finite() {
                            return false;
                        }
                        if abs(v) > scale {
                            scale = abs(v);
                        }
                    }
                }
                if !all_finite(b) {
                    return false;
                }
                for c in 0..N {
                    let mut piv = c;
                    let mut best = abs(k[c][c]);
                    for r in (c + 1)..N {
                        if abs(k[c][r]) > best {
                            best = abs(k[c][r]);
                            piv = r;
                        }
                    }
                    if !(best > scale * tiny) {
                        return false;
                    }
                    if piv != c {
                        for j in 0..N {
                            let t = k[j][c];
                            k[j][c] = k[j][piv];
                            k[j][piv] = t;
                        }
                        let t = b[c];
                        b[c] = b[piv];
                        b[piv] = t;
                    }
                    let inv = 1.0 / k[c][c];
                    for r in (c + 1)..N {
                        let f = k[c][r] * inv;
                        for j in c..N {
                            k[j][r] -= f * k[j][c];
                        }
                        b[r] -= f * b[c];
                    }
                }
                for r in (0..N).rev() {
                    let mut t = b[r];
                    for j in (r + 1)..N {
                        t -= k[j][r] * b[j];
                    }
                    b[r] = t / k[r][r];
                }
                all_finite(b)
            }
        });
    }
    out.extend(switches_items(nl));
    out
}

/// `SWITCHES` and `Model::switches`: every nonlinear element's switching functions (in
/// declaration order, each law's in `sprung_laws::Law::switches` order), positive on the
/// branch they name: a lift-off tyre airborne `-(F0 + k c + d c')`, a stop engaged
/// `c - gap` (`-c - gap` in extension), an asymmetric damper compressing `c'`, a table
/// above an inner knot `c' - v_k`. Their sign changes are the kinks of the forces: the
/// event indicators of an FMU. Nothing for a model without nonlinear elements.
fn switches_items(nl: &NlPlan) -> TokenStream {
    if nl.elems.is_empty() {
        return quote!();
    }
    let (x, u, j, l) = (ident("x"), ident("u"), ident("j"), ident("l"));
    let lit = |v: f64| {
        let a = proc_macro2::Literal::f64_unsuffixed(v.abs());
        if v < 0.0 {
            quote!(-#a)
        } else {
            quote!(#a)
        }
    };
    let mut body = quote!(let _ = (&#x, &#u););
    if !nl.jac.is_empty() {
        body.extend(quote!(let #j = &self.jac;));
    }
    if nl.n_law > 0 {
        body.extend(quote!(let #l = &self.law;));
    }
    let (mut have_c, mut have_cd) = (BTreeSet::new(), BTreeSet::new());
    let mut outs = Vec::new();
    for e in &nl.elems {
        let c = quote::format_ident!("c{}", e.group);
        let cd = quote::format_ident!("cd{}", e.group);
        let needs_c = matches!(e.law, NlLaw::LiftOff { .. } | NlLaw::Stop { .. });
        let needs_cd = match &e.law {
            NlLaw::LiftOff { d, .. } => !d.is_zero(),
            NlLaw::Stop { .. } => false,
            NlLaw::Asymmetric { .. } | NlLaw::Table { .. } => true,
        };
        if needs_c && have_c.insert(e.group) {
            let v = plus(
                lin(&e.cx, &x, &j, Prec::F64),
                lin(&e.cu, &u, &j, Prec::F64),
                Prec::F64,
            );
            body.extend(quote!(let #c: Real = #v;));
        }
        if needs_cd && have_cd.insert(e.group) {
            let v = plus(
                lin(&e.cdx, &x, &j, Prec::F64),
                lin(&e.cdu, &u, &j, Prec::F64),
                Prec::F64,
            );
            body.extend(quote!(let #cd: Real = #v;));
        }
        let at = |i: usize| int(e.law_at + i);
        match &e.law {
            NlLaw::LiftOff { d, .. } => {
                let (ft0, kk) = (at(0), at(1));
                outs.push(if d.is_zero() {
                    quote!(-(#l[#ft0] + #l[#kk] * #c))
                } else {
                    let dd = at(2);
                    quote!(-(#l[#ft0] + #l[#kk] * #c + #l[#dd] * #cd))
                });
            }
            NlLaw::Stop { compression, .. } => {
                let gap = at(0);
                outs.push(if *compression {
                    quote!(#c - #l[#gap])
                } else {
                    quote!(-#c - #l[#gap])
                });
            }
            NlLaw::Asymmetric { .. } => outs.push(quote!(#cd)),
            NlLaw::Table { points, .. } => {
                for (v, _) in points.iter().take(points.len().saturating_sub(1)).skip(1) {
                    let vl = lit(v.to_f64());
                    outs.push(quote!(#cd - #vl));
                }
            }
        }
    }
    let count = int(outs.len());
    quote! {
        /// Number of switching functions of the nonlinear elements: the length of
        /// `Model::switches`.
        pub const SWITCHES: usize = #count;

        impl Model {
            /// The switching functions of the nonlinear elements at state `x` and input
            /// `u`: per element in the order of `NONLINEAR_ELEMENTS`, each law's in the
            /// order of `sprung_laws::Law::switches`, positive on the branch it names (a
            /// lift-off tyre airborne, a stop engaged, an asymmetric damper compressing, a
            /// table above an inner knot). Each changes sign where its force has a kink.
            #[must_use]
            pub fn switches(&self, x: &State, u: &Input) -> [Real; SWITCHES] {
                #body
                [#(#outs),*]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::plan::Plan;
    use super::*;

    fn r(n: i128, d: i128) -> Rational {
        Rational::new(n, d).unwrap()
    }

    #[test]
    fn table_in_hinge_form_is_the_interpolation_minus_the_slope() {
        // Slopes 6000 and 1000 meet at the origin (mean 3500), 500 beyond 0.2.
        let pts = [
            (r(-1, 1), r(-3000, 1)),
            (r(-1, 10), r(-600, 1)),
            (r(0, 1), r(0, 1)),
            (r(1, 5), r(200, 1)),
            (r(1, 1), r(600, 1)),
        ];
        let (a, b, knees) = table_terms(&pts, r(3500, 1)).unwrap();
        let f = |v: f64| {
            a.to_f64()
                + b.to_f64() * v
                + knees
                    .iter()
                    .map(|(k, d)| d.to_f64() * (v - k.to_f64()).max(0.0))
                    .sum::<f64>()
        };
        for (v, want) in [
            (0.1, 100.0),
            (0.6, 400.0),
            (-0.05, -300.0),
            (-2.0, -3000.0 - 2400.0 / 0.9),
        ] {
            assert!((f(v) - (want - 3500.0 * v)).abs() < 1e-9, "{v}");
        }
    }

    #[test]
    fn quarter_car_corrections_are_branch_free_and_loads_clamped() {
        let d = super::super::tests::derivation("qcm-nonlinear.sprung");
        let plan = Plan::new(&d);
        let nl = plan.nl.as_ref().unwrap();
        assert!(nl.needs_static);
        assert_eq!(nl.elems.len(), 4);
        let body = corrections_body(nl, Prec::F64).to_string();
        assert!(!body.contains("if "), "{body}");
        assert!(body.contains("ramp"), "{body}");
        assert!(body.contains("abs ()"), "{body}");
        let tyre = d.outputs.iter().position(|o| o == "tyre_load").unwrap();
        assert!(nl.clamp.contains(&tyre));
        // A linear model has no nonlinear plan.
        let lin = super::super::tests::derivation("qcm.sprung");
        assert!(Plan::new(&lin).nl.is_none());
    }

    #[test]
    fn switches_are_one_per_law_positive_on_the_branch() {
        let d = super::super::tests::derivation("qcm-nonlinear.sprung");
        let plan = Plan::new(&d);
        let text = switches_items(plan.nl.as_ref().unwrap()).to_string();
        // shock, bump, rebound, tyre: one each.
        assert!(text.contains("SWITCHES : usize = 4"), "{text}");
        // The damper compressing, the stops engaged, the tyre airborne.
        assert!(
            text.contains("[cd0 , c0 - l [1] , - c0 - l [3] , - (l [5] + l [6] * c1)]"),
            "{text}"
        );
    }
}
