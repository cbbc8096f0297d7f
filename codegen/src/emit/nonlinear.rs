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

use proc_macro2::{Ident, TokenStream};
use quote::quote;
use sprung_dsl::Rational;

use super::api::{self, ident};
use super::plan::{note, Names};
use super::tokens::{doc, expr, int, paren_if_sum, Prec};
use crate::expr::{Expr, Mono};
use crate::lagrange::{Derivation, NlLaw};
use sprung_laws::{Affine, Form};

/// A coefficient of a compression row: an exact constant, or entry `k` of `jac`.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Coef {
    Const(Rational),
    Stored(usize),
}

/// A law's coefficient while the emitter walks its pieces: `load * F0(elem) + e`, exact
/// (`F0` the static load of element `elem`, known only once `Model::new` has solved the
/// static equilibrium), or a number (the fallback when exact arithmetic overflows on a
/// law whose coefficients are all constants).
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Sym {
    Exact {
        load: Rational,
        elem: usize,
        e: Expr,
    },
    Num(f64),
}

impl Sym {
    fn exact(e: Expr) -> Sym {
        Sym::Exact {
            load: Rational::ZERO,
            elem: 0,
            e,
        }
    }

    /// The exact constant, when it is one.
    fn constant(&self) -> Option<Rational> {
        match self {
            Sym::Exact { load, e, .. } if load.is_zero() => e.as_constant(),
            _ => None,
        }
    }

    /// As a number, when it is one (an exact constant or a number).
    fn number(&self) -> Option<f64> {
        match self {
            Sym::Num(v) => Some(*v),
            _ => self.constant().map(Rational::to_f64),
        }
    }

    fn scale(&self, r: Rational) -> Option<Sym> {
        match self {
            Sym::Exact { load, elem, e } => Some(Sym::Exact {
                load: load.checked_mul(r)?,
                elem: *elem,
                e: e.scale(r).ok()?,
            }),
            Sym::Num(v) => Some(Sym::Num(v * r.to_f64())),
        }
    }
}

impl sprung_laws::Coef for Sym {
    fn zero() -> Sym {
        Sym::exact(Expr::zero())
    }
    fn one() -> Sym {
        Sym::exact(Expr::one())
    }
    fn add(&self, o: &Sym) -> Option<Sym> {
        match (self, o) {
            (
                Sym::Exact { load, elem, e },
                Sym::Exact {
                    load: l2,
                    elem: m2,
                    e: e2,
                },
            ) => {
                if !load.is_zero() && !l2.is_zero() && elem != m2 {
                    return None;
                }
                Some(Sym::Exact {
                    load: load.checked_add(*l2)?,
                    elem: if load.is_zero() { *m2 } else { *elem },
                    e: e.add(e2).ok()?,
                })
            }
            _ => Some(Sym::Num(self.number()? + o.number()?)),
        }
    }
    fn neg(&self) -> Option<Sym> {
        self.scale(Rational::int(-1))
    }
    fn mul(&self, o: &Sym) -> Option<Sym> {
        if let (Sym::Num(_), _) | (_, Sym::Num(_)) = (self, o) {
            return Some(Sym::Num(self.number()? * o.number()?));
        }
        if let Some(r) = self.constant() {
            return o.scale(r);
        }
        if let Some(r) = o.constant() {
            return self.scale(r);
        }
        match (self, o) {
            (
                Sym::Exact { load, e, .. },
                Sym::Exact {
                    load: l2, e: e2, ..
                },
            ) if load.is_zero() && l2.is_zero() => Some(Sym::exact(e.mul(e2).ok()?)),
            _ => None,
        }
    }
    fn div(&self, o: &Sym) -> Option<Sym> {
        if let (Sym::Num(_), _) | (_, Sym::Num(_)) = (self, o) {
            return Some(Sym::Num(self.number()? / o.number()?));
        }
        if let Some(r) = o.constant() {
            return self.scale(r.checked_recip()?);
        }
        match (self, o) {
            (
                Sym::Exact { load, e, .. },
                Sym::Exact {
                    load: l2, e: e2, ..
                },
            ) if load.is_zero() && l2.is_zero() => Some(Sym::exact(e.div(e2).ok()??)),
            _ => None,
        }
    }
    fn is_zero(&self) -> bool {
        match self {
            Sym::Exact { load, e, .. } => load.is_zero() && e.is_zero(),
            Sym::Num(v) => *v == 0.0,
        }
    }
}

/// A coefficient of an emitted law: a literal, or entry `k` of `law` (negated when the
/// flag is set: `law` holds each value once, with a positive leading term).
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Kt {
    Lit(f64),
    Law(usize, bool),
}

/// A law's emitted forms: its correction, its impulse, its switching functions.
type LawForms = (Form<Kt>, Form<Kt>, Vec<Affine<Kt>>);

/// The emitted forms of one law from its exact data: the correction, the impulse and the
/// switching functions, each coefficient a literal or an entry of `law` (interned into
/// `stored`). Exact first; should the exact arithmetic overflow, with the law's constant
/// coefficients as numbers.
fn law_forms(law: &NlLaw, elem: usize, stored: &mut Vec<Sym>) -> Option<LawForms> {
    let load = || {
        Some(Sym::Exact {
            load: Rational::ONE,
            elem,
            e: Expr::zero(),
        })
    };
    let exact = law.try_map(|e| Some(Sym::exact(e.clone())), |_| load())?;
    let numbers = law.try_map(
        |e| {
            Some(match e.as_constant() {
                Some(r) => Sym::Num(r.to_f64()),
                None => Sym::exact(e.clone()),
            })
        },
        |_| load(),
    )?;
    let forms = |l: &sprung_laws::Law<Sym>| {
        let sw = (0..l.switch_count())
            .map(|k| l.switch(k))
            .collect::<Option<Vec<_>>>()?;
        Some((l.correction_form()?, l.impulse_form()?, sw))
    };
    let (f, i, sw) = forms(&exact).or_else(|| forms(&numbers))?;
    let mut intern = |s: &Sym| -> Option<Kt> {
        if let Some(v) = s.number() {
            return Some(Kt::Lit(v));
        }
        let Sym::Exact { load, e, .. } = s else {
            return None;
        };
        let lead = if load.is_zero() {
            e.terms().first().map(|t| t.1)?
        } else {
            *load
        };
        let (v, neg) = if lead.numer() < 0 {
            (sprung_laws::Coef::neg(s)?, true)
        } else {
            (s.clone(), false)
        };
        let k = match stored.iter().position(|x| *x == v) {
            Some(k) => k,
            None => {
                stored.push(v);
                stored.len() - 1
            }
        };
        Some(Kt::Law(k, neg))
    };
    let f = f.try_map(&mut intern)?;
    let i = i.try_map(&mut intern)?;
    let sw = sw
        .iter()
        .map(|g| g.try_map(&mut intern))
        .collect::<Option<Vec<_>>>()?;
    Some((f, i, sw))
}

/// A coefficient as tokens: `None` for zero, `(negated, None)` for one, `(negated,
/// Some(factor))` otherwise.
pub(super) type CTok = Option<(bool, Option<TokenStream>)>;

/// A scalar coefficient: a literal, or `l[k]`.
fn scalar_coef(k: &Kt, l: &Ident, p: Prec) -> CTok {
    match k {
        Kt::Lit(v) if *v == 0.0 => None,
        Kt::Lit(v) if v.abs() == 1.0 => Some((*v < 0.0, None)),
        Kt::Lit(v) => Some((*v < 0.0, Some(p.lit(v.abs())))),
        Kt::Law(k, neg) => {
            let k = int(*k);
            Some((*neg, Some(quote!(#l[#k]))))
        }
    }
}

/// The signed terms of `a + b c + d c'` (in that order).
pub(super) fn affine_terms<X>(
    g: &Affine<X>,
    c: &TokenStream,
    cd: &TokenStream,
    coef: &dyn Fn(&X) -> CTok,
    p: Prec,
) -> Vec<(bool, TokenStream)> {
    let mut out = Vec::new();
    if let Some((neg, f)) = coef(&g.a) {
        out.push((neg, f.unwrap_or_else(|| p.lit(1.0))));
    }
    for (x, v) in [(&g.b, c), (&g.d, cd)] {
        if let Some((neg, f)) = coef(x) {
            out.push((neg, f.map_or_else(|| v.clone(), |f| quote!(#f * #v))));
        }
    }
    out
}

/// A signed sum: `(true, s)` when every term is negative (the value is `-s`), else the
/// first positive term first. `None` for no terms.
pub(super) fn signed_sum(mut terms: Vec<(bool, TokenStream)>) -> Option<(bool, TokenStream)> {
    if terms.is_empty() {
        return None;
    }
    let all_neg = terms.iter().all(|(n, _)| *n);
    if all_neg {
        terms.iter_mut().for_each(|t| t.0 = false);
    } else if let Some(i) = terms.iter().position(|(n, _)| !n) {
        let t = terms.remove(i);
        terms.insert(0, t);
    }
    let mut out = TokenStream::new();
    for (i, (neg, t)) in terms.iter().enumerate() {
        out.extend(match (i, neg) {
            (0, _) => quote!(#t),
            (_, false) => quote!(+ #t),
            (_, true) => quote!(- #t),
        });
    }
    let out = if terms.len() > 1 && all_neg {
        quote!((#out))
    } else {
        out
    };
    Some((all_neg, out))
}

/// A signed sum as a value: `-s` when every term is negative, `0.0` for no terms.
pub(super) fn value_of(terms: Vec<(bool, TokenStream)>, p: Prec) -> TokenStream {
    match signed_sum(terms) {
        None => p.lit(0.0),
        Some((true, s)) => quote!(-#s),
        Some((false, s)) => s,
    }
}

/// The signed terms of a hinge form: its affine part (each a term of depth 1), then each
/// `scale ramp(g)` or `scale abs(g)` (a term of depth 3), `abs` as `abs(x)` gives it.
pub(super) fn form_terms<X>(
    f: &Form<X>,
    c: &TokenStream,
    cd: &TokenStream,
    coef: &dyn Fn(&X) -> CTok,
    abs: &dyn Fn(TokenStream) -> TokenStream,
    p: Prec,
) -> Vec<(bool, u32, TokenStream)> {
    let ramp = ident(api::RAMP);
    let scaled = |s: &X, v: TokenStream| -> Option<(bool, u32, TokenStream)> {
        let (neg, f) = coef(s)?;
        Some((neg, 3, f.map_or_else(|| v.clone(), |f| quote!(#f * #v))))
    };
    match f {
        Form::Hinge { affine, ramps } => {
            let mut out: Vec<(bool, u32, TokenStream)> = affine_terms(affine, c, cd, coef, p)
                .into_iter()
                .map(|(n, t)| (n, 1, t))
                .collect();
            for (s, g) in ramps {
                let arg = value_of(affine_terms(g, c, cd, coef, p), p);
                out.extend(scaled(s, quote!(#ramp(#arg))));
            }
            out
        }
        Form::Abs { scale, g } => {
            // `|-x| = |x|`: the sum without its overall sign.
            let arg = match signed_sum(affine_terms(g, c, cd, coef, p)) {
                Some((_, s)) => s,
                None => p.lit(0.0),
            };
            scaled(scale, abs(arg)).into_iter().collect()
        }
    }
}

/// Whether a coefficient is a literal zero.
fn kt_zero(k: &Kt) -> bool {
    matches!(k, Kt::Lit(v) if *v == 0.0)
}

/// Whether an affine function reads the compression, and its rate.
pub(super) fn affine_reads(g: &Affine<Kt>) -> (bool, bool) {
    (!kt_zero(&g.b), !kt_zero(&g.d))
}

/// Whether a form reads the compression, and its rate.
pub(super) fn form_reads(f: &Form<Kt>) -> (bool, bool) {
    let or = |x: (bool, bool), g: &Affine<Kt>| {
        let y = affine_reads(g);
        (x.0 || y.0, x.1 || y.1)
    };
    match f {
        Form::Hinge { affine, ramps } => ramps
            .iter()
            .fold(or((false, false), affine), |x, (_, g)| or(x, g)),
        Form::Abs { g, .. } => or((false, false), g),
    }
}

/// Whether a form reads an entry of `law`.
pub(super) fn uses_law(f: &Form<Kt>) -> bool {
    let mut any = false;
    f.try_map(|k| {
        any |= matches!(k, Kt::Law(..));
        Some(())
    });
    any
}

/// A form as one scalar value with `l` the law constants.
fn form_value(f: &Form<Kt>, c: &TokenStream, cd: &TokenStream, l: &Ident, p: Prec) -> TokenStream {
    let abs = |x: TokenStream| {
        let simple = x.clone().into_iter().count() == 1;
        if simple {
            quote!(#x.abs())
        } else {
            quote!((#x).abs())
        }
    };
    let terms = form_terms(f, c, cd, &|k| scalar_coef(k, l, p), &abs, p)
        .into_iter()
        .map(|(n, _, t)| (n, t))
        .collect();
    value_of(terms, p)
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
    /// Its correction (force minus linearisation) in hinge form, each coefficient a
    /// literal or an entry of `law` (from `sprung_laws::Law::correction_form`).
    pub(super) form: Form<Kt>,
    /// The correction's impulse at a road edge over `s`, in hinge form
    /// (`sprung_laws::Law::impulse_form`).
    pub(super) imp: Form<Kt>,
    /// Its switching functions (`sprung_laws::Law::switch`), in the laws' order.
    pub(super) sw: Vec<Affine<Kt>>,
    /// Structural non-zeros of `M^-1 J^T`: `(coordinate, index in w)`, shared by the
    /// elements of its group.
    pub(super) w: Vec<(usize, usize)>,
    /// Its group: the elements on one kinematic row (a corner's damper and stops) share
    /// their compression and `w`, and their corrections are summed before `w` applies.
    pub(super) group: usize,
}

impl NlElem {
    /// Whether the correction reads the compression, and its rate.
    pub(super) fn reads(&self) -> (bool, bool) {
        form_reads(&self.form)
    }

    /// Whether the switching functions read the compression, and its rate.
    pub(super) fn switch_reads(&self) -> (bool, bool) {
        self.sw.iter().fold((false, false), |(c, cd), g| {
            let (a, b) = affine_reads(g);
            (c || a, cd || b)
        })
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
    /// The values of `law`: the laws' coefficients that are no literal, each once.
    pub(super) law: Vec<Sym>,
    /// Length of `law`.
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
    let mut n_w = 0;
    let mut stored: Vec<Sym> = Vec::new();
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
        // Unreachable in practice (the exact arithmetic of a negation, a difference or a
        // half overflowing on a validated law; a table falls back to numbers): a law whose
        // forms cannot be written corrects nothing.
        let (form, imp, sw) = law_forms(&row.law, elems.len(), &mut stored).unwrap_or_else(|| {
            let zero = Form::Hinge {
                affine: Affine {
                    a: Kt::Lit(0.0),
                    b: Kt::Lit(0.0),
                    d: Kt::Lit(0.0),
                },
                ramps: Vec::new(),
            };
            let sw = (0..row.law.switch_count())
                .map(|_| Affine {
                    a: Kt::Lit(0.0),
                    b: Kt::Lit(0.0),
                    d: Kt::Lit(0.0),
                })
                .collect();
            (zero.clone(), zero, sw)
        });
        let e = NlElem {
            group,
            name: row.name.clone(),
            law: row.law.clone(),
            jq,
            cx,
            cu,
            cdx,
            cdu,
            form,
            imp,
            sw,
            w,
        };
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
    }
    // The laws' stored constants, and the stiffness of each static load they read.
    for s in &stored {
        if let Sym::Exact { load, elem, e } = s {
            note(e, names, shared, used, d);
            if !load.is_zero() {
                if let Some((k, _)) = elems[*elem].law.linearisation() {
                    note(&k, names, shared, used, d);
                }
            }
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
            if d.nl.iter().any(|e| e.element == ei && e.law.has_load()) {
                clamp.insert(o);
            }
        }
    }
    let reads_load = stored
        .iter()
        .any(|s| matches!(s, Sym::Exact { load, .. } if !load.is_zero()));
    let needs_static = reads_load || !y0.is_empty();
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
        n_law: stored.len(),
        law: stored,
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
        let sg = quote::format_ident!("s{}", gi);
        let none = quote!();
        for &k in g {
            let e = &nl.elems[k];
            if !form_reads(&e.imp).1 {
                continue;
            }
            reads[1] |= uses_law(&e.imp);
            imps.push(form_value(&e.imp, &none, &quote!(#sg), &l, p));
        }
        if imps.is_empty() {
            continue;
        }
        if terms.iter().any(|(_, c)| matches!(c, Coef::Stored(_))) {
            reads[0] = true;
        }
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
    per_element(nl, p, NlElem::reads, &|e, c, cd, l| {
        vec![form_value(&e.form, c, cd, l, p)]
    })
}

/// A body over the elements: each group's compression and rate computed once, where its
/// first element that `reads` them needs them; then `values` of each element, returned
/// as one array in element order (`jac` and `law` bound only when read).
fn per_element(
    nl: &NlPlan,
    p: Prec,
    reads: fn(&NlElem) -> (bool, bool),
    values: &dyn Fn(&NlElem, &TokenStream, &TokenStream, &Ident) -> Vec<TokenStream>,
) -> TokenStream {
    let (x, u, j, l) = (ident("x"), ident("u"), ident("j"), ident("l"));
    let mut body = TokenStream::new();
    let mut outs = Vec::new();
    let (mut have_c, mut have_cd) = (BTreeSet::new(), BTreeSet::new());
    for (k, e) in nl.elems.iter().enumerate() {
        let (rc, rcd) = reads(e);
        let c = quote::format_ident!("c{}", e.group);
        let cd = quote::format_ident!("cd{}", e.group);
        if rc && have_c.insert(e.group) {
            let v = plus(lin(&e.cx, &x, &j, p), lin(&e.cu, &u, &j, p), p);
            body.extend(quote!(let #c = #v;));
        }
        if rcd && have_cd.insert(e.group) {
            let v = plus(lin(&e.cdx, &x, &j, p), lin(&e.cdu, &u, &j, p), p);
            body.extend(quote!(let #cd = #v;));
        }
        let vs = values(e, &quote!(#c), &quote!(#cd), &l);
        let many = vs.len() > 1;
        for (i, v) in vs.into_iter().enumerate() {
            let f = if many {
                quote::format_ident!("f{}_{}", k, i)
            } else {
                quote::format_ident!("f{}", k)
            };
            body.extend(quote!(let #f = #v;));
            outs.push(f);
        }
    }
    let mut bind = TokenStream::new();
    for (name, field) in [(&j, "jac"), (&l, "law")] {
        if token_reads(&body, &name.to_string()) {
            let f = ident(field);
            bind.extend(quote!(let #name = &self.#f;));
        }
    }
    quote! {
        #bind
        #body
        [#(#outs),*]
    }
}

/// Whether `tokens` read the identifier `name`.
pub(super) fn token_reads(tokens: &TokenStream, name: &str) -> bool {
    tokens.clone().into_iter().any(|t| match t {
        proc_macro2::TokenTree::Ident(i) => i == name,
        proc_macro2::TokenTree::Group(g) => token_reads(&g.stream(), name),
        _ => false,
    })
}

/// `Model::switches`: the switching functions of every nonlinear element at `(x, u)`, in
/// `NONLINEAR_ELEMENTS` order and each law's order (`sprung_laws::Law::switch`), positive
/// on the branch they name: the FMU's event indicators. Empty for no elements.
pub(super) fn switches_method(nl: &NlPlan, p: Prec) -> TokenStream {
    if nl.elems.is_empty() {
        return quote!();
    }
    let body = per_element(nl, p, NlElem::switch_reads, &|e, c, cd, l| {
        e.sw.iter()
            .map(|g| value_of(affine_terms(g, c, cd, &|k| scalar_coef(k, l, p), p), p))
            .collect()
    });
    let xa = if token_reads(&body, "x") {
        quote!(x)
    } else {
        quote!(_x)
    };
    let ua = if token_reads(&body, "u") {
        quote!(u)
    } else {
        quote!(_u)
    };
    let name = ident(api::SWITCHES_OF);
    quote! {
        /// The switching functions of the nonlinear elements at state `x` and input `u`
        /// (`SWITCHES` of them): each element's in the order of `NONLINEAR_ELEMENTS`, one
        /// for a lift-off tyre (positive while airborne: its contact force `F0 + k c + d
        /// c'` negative), a stop (positive while engaged) and an asymmetric damper
        /// (positive in compression, `c' > 0`), one per inner knot of a table (positive
        /// above the knot's rate). Each changes sign where its law has a kink: the event
        /// indicators of a simulation that locates them. Branch-free.
        #[inline]
        #[must_use]
        pub fn #name(&self, #xa: &State, #ua: &Input) -> [Real; SWITCHES] {
            #body
        }
    }
}

/// The number of switching functions (`SWITCHES`).
pub(super) fn switch_count(nl: &NlPlan) -> usize {
    nl.elems.iter().map(|e| e.sw.len()).sum()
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
    // law: each stored coefficient, `load * F0 + e`; a static load `F0 = k c0` with
    // `c0 = -(J q0)` the static compression and `k` the law's linearised stiffness.
    let ft0 = |x: usize| -> TokenStream {
        let e = &nl.elems[x];
        let k = e.law.linearisation().map_or_else(Expr::zero, |(k, _)| k);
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
        let kt = paren_if_sum(&k, ex(&k));
        quote!(#kt * -(#(#terms)*))
    };
    let mut law_v = Vec::new();
    for s in &nl.law {
        law_v.push(match s {
            Sym::Exact { load, elem, e } => {
                let f = if load.is_zero() {
                    None
                } else if *load == Rational::ONE {
                    Some(ft0(*elem))
                } else {
                    let (r, f) = (p.lit(load.to_f64()), ft0(*elem));
                    Some(quote!(#r * #f))
                };
                match (f, e.is_zero()) {
                    (Some(f), true) => f,
                    (Some(f), false) => {
                        let e = ex(e);
                        quote!(#f + #e)
                    }
                    (None, _) => ex(e),
                }
            }
            Sym::Num(v) => p.lit(*v),
        });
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
        NlLaw::LiftOff { k, d, .. } => {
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
        NlLaw::Asymmetric {
            compression,
            rebound,
        } => format!(
            "asymmetric damper: `{} c'` for `c' > 0` (compression), `{} c'` otherwise, linearised at the mean; correction `({} - {}) / 2 |c'|`",
            show(compression),
            show(rebound),
            show(compression),
            show(rebound)
        ),
        NlLaw::Table { points, slope } => {
            let num = |e: &Expr| e.as_constant().map_or(f64::NAN, Rational::to_f64);
            let pts: Vec<String> = points
                .iter()
                .map(|(v, f)| format!("({}, {})", num(v), num(f)))
                .collect();
            format!(
                "tabulated damper: `F(c')` piecewise linear through `[{}]` (m/s, N), extended linearly, linearised at slope {} N*s/m; correction `F(c') - {} c'`",
                pts.join(", "),
                num(slope),
                num(slope)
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
    out
}

#[cfg(test)]
mod tests {
    use super::super::plan::Plan;
    use super::*;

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
}
