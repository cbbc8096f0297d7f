//! Lanes: the element form's rows that have the same shape (a car's four corners, its
//! four tyres) computed side by side, lane `l` of a loop over `0..LANES`.
//!
//! A nonlinear model's RK4 step is bound by the latency of its four dependent stages, not
//! by its count of operations. Written lane by lane, with each row's constants gathered
//! in lane order once in `Model::new` (the field `lanes`), the compressions, the forces
//! and the accelerations of the wheels become operations on whole vectors, and the sums
//! are trees whose result is ready earliest ([`sum_tree`]). On the full car this made the
//! emitted RK4 step 13 % faster than the same rows written one by one (measured with
//! `target-cpu=native`, see BENCHMARKS.md); the rows one by one with the same trees were
//! slower, so rows outside lanes keep their form.
//!
//! Rows are lanes of one set when they have the same stiffness and damping terms, the
//! same laws in the same order (a table has knots of its own: never in a lane), and
//! compression terms over the same columns (the same coefficient, or one per lane) or
//! over a run of consecutive columns (a wheel's own coordinate, its own road). A
//! coordinate that every lane of a set drives (the body's heave, roll and pitch) sums the
//! lanes; a run of consecutive coordinates driven lane by lane (the wheels) is itself
//! computed in a loop. Everything else is written as before, so a model without two rows
//! of one shape has the same code as without this module.
//!
//! A law's terms in a lane are the same walk over its correction form
//! (`sprung_laws::Law::correction_form`, [`super::nonlinear::form_terms`]) as the general
//! form's, each coefficient a lane array: rows are lanes of one set when their laws' forms
//! have the same shape (the same terms, the same signs). To benchmark the general form
//! against the lanes, set [`ENABLED`] to `false` and rebuild: every model is then emitted
//! row by row (the lanes' one switch).

use std::collections::BTreeMap;

use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};
use sprung_dsl::Rational;

use super::api::ident;
use super::nonlinear::{form_terms, CTok, Coef, EfPlan, Kt, NlElem, NlPlan};
use super::tokens::{int, sum_tree, Prec, Term};
use sprung_laws::Form;

/// Where an entry of a lane array comes from in `Model::new`.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Src {
    /// `jac[k]`.
    Jac(usize),
    /// `law[k]`.
    Law(usize),
    /// `ef[k]`.
    Ef(usize),
    /// An exact constant.
    Lit(Rational),
    /// A number (a law's literal).
    Num(f64),
    /// No contribution in this lane.
    Zero,
}

/// The lanes of one model: their width, and the arrays of `Model::lanes`.
#[derive(Clone, Debug)]
pub(super) struct Lanes {
    pub(super) width: usize,
    pub(super) arrays: Vec<Vec<Src>>,
    /// The derivative's bindings: the rows outside lanes, the lane loops.
    pub(super) lets: TokenStream,
    /// Per coordinate, the terms of its acceleration.
    pub(super) rows: Vec<Vec<TokenStream>>,
    /// Whether a row outside the lanes reads `Model::corrections`.
    pub(super) needs_corrections: bool,
}

/// A coefficient of a law's emitted form across lanes: what the rows of a set must share.
#[derive(Clone, Debug, PartialEq)]
enum Pat {
    /// A literal zero.
    Zero,
    /// `+1` or `-1` (negated).
    One(bool),
    /// One value per lane (negated when the flag is set).
    Var(bool),
}

fn pat(k: &Kt) -> Pat {
    match k {
        Kt::Lit(v) if *v == 0.0 => Pat::Zero,
        Kt::Lit(v) if v.abs() == 1.0 => Pat::One(*v < 0.0),
        Kt::Lit(v) => Pat::Var(*v < 0.0),
        Kt::Law(_, neg) => Pat::Var(*neg),
    }
}

/// The shape of a law's correction form, what lanes must share.
type Kind = Form<Pat>;

fn kind(e: &NlElem) -> Option<Kind> {
    e.form.try_map(|k| Some(pat(k)))
}

/// A law's coefficient in a set: as its [`Pat`], a `Var` in lane array `slot`.
#[derive(Clone, Debug, PartialEq)]
enum LawCoef {
    Zero,
    One(bool),
    Slot(usize, bool),
}

/// What rows of one set must share (`None`: a row that is never a lane).
type Signature = (bool, bool, Vec<Kind>, [usize; 4], usize);

fn signature(ef: &EfPlan, elems: &[NlElem], g: usize) -> Option<Signature> {
    let gr = &ef.groups[g];
    let kinds = gr
        .nl
        .iter()
        .map(|&e| kind(&elems[e]))
        .collect::<Option<Vec<_>>>()?;
    Some((
        gr.at_k.is_some(),
        gr.at_c.is_some(),
        kinds,
        [gr.cx.len(), gr.cu.len(), gr.cdx.len(), gr.cdu.len()],
        gr.w.len(),
    ))
}

/// The column of one term across the lanes.
#[derive(Clone, Debug)]
enum Col {
    Shared(usize),
    /// Lane `l` reads column `c0 + l`.
    Run(usize),
}

/// The coefficient of one term across the lanes.
#[derive(Clone, Debug)]
enum LCoef {
    /// `+1` or `-1` (negated) in every lane.
    Unit(bool),
    /// Lane array `k`.
    Slot(usize),
}

/// The lane arrays being gathered (each distinct array once) and their width.
struct Builder {
    width: usize,
    arrays: Vec<Vec<Src>>,
}

impl Builder {
    fn slot(&mut self, v: Vec<Src>) -> usize {
        if let Some(k) = self.arrays.iter().position(|a| *a == v) {
            return k;
        }
        self.arrays.push(v);
        self.arrays.len() - 1
    }

    /// One term list (`cx`, `cu`, ...) of the rows of a set, lane by lane.
    fn terms(&mut self, lists: &[&[(usize, Coef)]]) -> Option<Vec<(Col, LCoef)>> {
        let len = lists[0].len();
        let mut out = Vec::with_capacity(len);
        for t in 0..len {
            let cols: Vec<usize> = lists.iter().map(|l| l[t].0).collect();
            let col = if cols.iter().all(|&c| c == cols[0]) {
                Col::Shared(cols[0])
            } else if cols.iter().enumerate().all(|(l, &c)| c == cols[0] + l) {
                Col::Run(cols[0])
            } else {
                return None;
            };
            let coefs: Vec<&Coef> = lists.iter().map(|l| &l[t].1).collect();
            let unit = |r: Rational| coefs.iter().all(|c| **c == Coef::Const(r));
            let coef = if unit(Rational::ONE) {
                LCoef::Unit(false)
            } else if unit(Rational::int(-1)) {
                LCoef::Unit(true)
            } else {
                let v = coefs
                    .iter()
                    .map(|c| match c {
                        Coef::Const(r) => Src::Lit(*r),
                        Coef::Stored(k) => Src::Jac(*k),
                    })
                    .collect();
                LCoef::Slot(self.slot(v))
            };
            out.push((col, coef));
        }
        Some(out)
    }
}

/// One set of lanes: its rows (groups) in lane order and its terms.
struct Set {
    groups: Vec<usize>,
    c: Vec<(Col, LCoef)>,
    cd: Vec<(Col, LCoef)>,
    /// `c` over the state then the inputs: how many of `c` are over the state.
    c_state: usize,
    cd_state: usize,
    k: Option<usize>,
    d: Option<usize>,
    /// Per law of the row: its correction form, each coefficient a lane slot.
    laws: Vec<Form<LawCoef>>,
}

/// Whether the emitter writes lanes at all: `false` emits every model row by row (the
/// general element form). Off since 22 Dec 2026: measured side by side (BENCHMARKS.md),
/// the lanes no longer pay: the full car's emitted `rk4_step` takes 96.4 ns with them and
/// 96.0 ns without (`target-cpu=native`), 128.9 against 107.4 ns on the default target,
/// where a specialised form must show 1.3x to stay. Kept for one session so that the
/// next can delete this file and its call sites in `model.rs` with a benchmark at hand.
pub(super) const ENABLED: bool = false;

/// The lanes of a nonlinear model in element form, or `None` when no two rows share a
/// shape (then the rows are written one by one) or lanes are off ([`ENABLED`]).
pub(super) fn plan(nl: &NlPlan, ef: &EfPlan, n: usize, p: Prec) -> Option<Lanes> {
    if !ENABLED {
        return None;
    }
    let elems = &nl.elems;
    // Rows by shape, in the order of their first row.
    let mut classes: Vec<(Signature, Vec<usize>)> = Vec::new();
    for g in 0..ef.groups.len() {
        if let Some(s) = signature(ef, elems, g) {
            match classes.iter_mut().find(|(t, _)| *t == s) {
                Some((_, v)) => v.push(g),
                None => classes.push((s, vec![g])),
            }
        }
    }
    let most = classes.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
    let width = if most >= 4 {
        4
    } else if most >= 2 {
        2
    } else {
        return None;
    };
    let mut b = Builder {
        width,
        arrays: Vec::new(),
    };
    let mut sets: Vec<Set> = Vec::new();
    for (_, members) in &classes {
        for chunk in members.chunks_exact(width) {
            let grs: Vec<_> = chunk.iter().map(|&g| &ef.groups[g]).collect();
            let mut cat = |a: fn(&super::nonlinear::EfGroup) -> &[(usize, Coef)],
                           u: fn(&super::nonlinear::EfGroup) -> &[(usize, Coef)]|
             -> Option<(Vec<(Col, LCoef)>, usize)> {
                let xs: Vec<&[(usize, Coef)]> = grs.iter().map(|g| a(g)).collect();
                let us: Vec<&[(usize, Coef)]> = grs.iter().map(|g| u(g)).collect();
                let mut t = b.terms(&xs)?;
                let nx = t.len();
                t.extend(b.terms(&us)?);
                Some((t, nx))
            };
            let Some((c, c_state)) = cat(|g| &g.cx, |g| &g.cu) else {
                continue;
            };
            let Some((cd, cd_state)) = cat(|g| &g.cdx, |g| &g.cdu) else {
                continue;
            };
            let k = grs[0]
                .at_k
                .map(|_| b.slot(grs.iter().map(|g| Src::Ef(g.at_k.unwrap_or(0))).collect()));
            let d = grs[0]
                .at_c
                .map(|_| b.slot(grs.iter().map(|g| Src::Ef(g.at_c.unwrap_or(0))).collect()));
            let mut laws = Vec::new();
            for m in 0..grs[0].nl.len() {
                let es: Vec<&NlElem> = grs.iter().map(|g| &elems[g.nl[m]]).collect();
                // Coefficient `i` of the form in every lane: a lane array of the values.
                let cols: Vec<Vec<Kt>> = es
                    .iter()
                    .map(|e| {
                        let mut v = Vec::new();
                        e.form.try_map(|k| {
                            v.push(k.clone());
                            Some(())
                        });
                        v
                    })
                    .collect();
                let mut i = 0;
                let Some(form) = es[0].form.try_map(|k| {
                    let c = match pat(k) {
                        Pat::Zero => LawCoef::Zero,
                        Pat::One(neg) => LawCoef::One(neg),
                        Pat::Var(neg) => {
                            let v = cols
                                .iter()
                                .map(|col| match &col[i] {
                                    Kt::Lit(x) => Src::Num(x.abs()),
                                    Kt::Law(k, _) => Src::Law(*k),
                                })
                                .collect();
                            LawCoef::Slot(b.slot(v), neg)
                        }
                    };
                    i += 1;
                    Some(c)
                }) else {
                    continue;
                };
                laws.push(form);
            }
            sets.push(Set {
                groups: chunk.to_vec(),
                c,
                cd,
                c_state,
                cd_state,
                k,
                d,
                laws,
            });
        }
    }
    if sets.is_empty() {
        return None;
    }
    Some(emit(ef, n, p, b, &sets))
}

/// Who drives a coordinate: lane `l` of set `s`, or row `g` outside the lanes; `k` the
/// weight's index in `ef`.
#[derive(Clone, Copy, Debug)]
enum From {
    Lane { s: usize, l: usize, k: usize },
    Row { g: usize, k: usize },
}

/// The weight's index in `ef` when lane `l` of set `s` drives the coordinate whose
/// drivers are `from`.
fn drives(from: &[From], s: usize, l: usize) -> Option<usize> {
    from.iter().find_map(|f| match *f {
        From::Lane { s: q, l: m, k } if q == s && m == l => Some(k),
        _ => None,
    })
}

fn emit(ef: &EfPlan, n: usize, p: Prec, mut b: Builder, sets: &[Set]) -> Lanes {
    let width = b.width;
    let (x, u, e, ln, l) = (ident("x"), ident("u"), ident("ef"), ident("ln"), ident("l"));
    let in_lane: BTreeMap<usize, (usize, usize)> = sets
        .iter()
        .enumerate()
        .flat_map(|(s, set)| {
            set.groups
                .iter()
                .enumerate()
                .map(move |(l, &g)| (g, (s, l)))
        })
        .collect();
    // The rows outside the lanes, as before.
    let (mut lets, _) = super::nonlinear::ef_rows_of(n, ef, p, &|g| !in_lane.contains_key(&g));
    let needs_corrections = ef
        .groups
        .iter()
        .enumerate()
        .any(|(g, gr)| !in_lane.contains_key(&g) && !gr.nl.is_empty());
    let zero = p.lit(0.0);
    let w_lit = int(width);
    // A term of a compression in lane `l`.
    let term = |(col, coef): &(Col, LCoef), v: &Ident| -> Term {
        let at = match col {
            Col::Shared(c) => {
                let c = int(*c);
                quote!(#v[#c])
            }
            Col::Run(0) => quote!(#v[#l]),
            Col::Run(c) => {
                let c = int(*c);
                quote!(#v[#c + #l])
            }
        };
        match coef {
            LCoef::Unit(neg) => Term::leaf(*neg, 0, at),
            LCoef::Slot(k) => {
                let k = int(*k);
                Term::leaf(false, 1, quote!(#ln[#k][#l] * #at))
            }
        }
    };
    let a = |k: usize| {
        let k = int(k);
        quote!(#ln[#k][#l])
    };
    // The forces of each set, lane by lane.
    for (s, set) in sets.iter().enumerate() {
        let pl = format_ident!("pl{}", s);
        let reads = |f: &Form<LawCoef>| {
            let mut r = (false, false);
            let mut or = |g: &sprung_laws::Affine<LawCoef>| {
                r.0 |= g.b != LawCoef::Zero;
                r.1 |= g.d != LawCoef::Zero;
            };
            match f {
                Form::Hinge { affine, ramps } => {
                    or(affine);
                    ramps.iter().for_each(|(_, g)| or(g));
                }
                Form::Abs { g, .. } => or(g),
            }
            r
        };
        let reads_c = set.k.is_some() || set.laws.iter().any(|f| reads(f).0);
        let reads_cd = set.d.is_some() || set.laws.iter().any(|f| reads(f).1);
        let mut body = TokenStream::new();
        let stretch = |ts: &[(Col, LCoef)], nx: usize| {
            let terms = ts
                .iter()
                .enumerate()
                .map(|(i, t)| term(t, if i < nx { &x } else { &u }))
                .collect();
            sum_tree(terms).unwrap_or_else(|| zero.clone())
        };
        if reads_c {
            let v = stretch(&set.c, set.c_state);
            body.extend(quote!(let c = #v;));
        }
        if reads_cd {
            let v = stretch(&set.cd, set.cd_state);
            body.extend(quote!(let cd = #v;));
        }
        let mut terms = Vec::new();
        if let Some(k) = set.k {
            let k = a(k);
            terms.push(Term::leaf(false, 1, quote!(#k * c)));
        }
        if let Some(d) = set.d {
            let d = a(d);
            terms.push(Term::leaf(false, 1, quote!(#d * cd)));
        }
        let coef = |k: &LawCoef| -> CTok {
            match k {
                LawCoef::Zero => None,
                LawCoef::One(neg) => Some((*neg, None)),
                LawCoef::Slot(s, neg) => Some((*neg, Some(a(*s)))),
            }
        };
        let abs = |x: TokenStream| quote!(abs(#x));
        let (cv, cdv) = (quote!(c), quote!(cd));
        for f in &set.laws {
            for (neg, depth, t) in form_terms(f, &cv, &cdv, &coef, &abs, p) {
                terms.push(Term::leaf(neg, depth, t));
            }
        }
        let v = sum_tree(terms).unwrap_or_else(|| zero.clone());
        lets.extend(quote! {
            let mut #pl = [#zero; #w_lit];
            for #l in 0..#w_lit {
                #body
                #pl[#l] = #v;
            }
        });
    }
    // Who drives each coordinate.
    let mut from: Vec<Vec<From>> = vec![Vec::new(); n];
    for (g, gr) in ef.groups.iter().enumerate() {
        for &(i, k) in &gr.w {
            from[i].push(match in_lane.get(&g) {
                Some(&(s, l)) => From::Lane { s, l, k },
                None => From::Row { g, k },
            });
        }
    }
    let all_lanes = |s: usize, i: usize| (0..width).all(|l| drives(&from[i], s, l).is_some());
    // Runs of coordinates driven lane by lane: set s aligned at r0 when its lane l drives
    // r0 + l, and no set drives one of them with all its lanes.
    let mut run_at: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    let mut in_run = vec![false; n];
    for (s, set) in sets.iter().enumerate() {
        let g0 = set.groups[0];
        for &(r0, _) in &ef.groups[g0].w {
            if r0 + width > n || in_run[r0..r0 + width].iter().any(|v| *v) {
                continue;
            }
            let aligned = |t: usize| (0..width).all(|l| drives(&from[r0 + l], t, l).is_some());
            let shared = (r0..r0 + width).any(|i| (0..sets.len()).any(|t| all_lanes(t, i)));
            if aligned(s) && !shared {
                let al: Vec<usize> = (0..sets.len()).filter(|&t| aligned(t)).collect();
                in_run[r0..r0 + width].iter_mut().for_each(|v| *v = true);
                run_at.insert(r0, al);
            }
        }
    }
    let mut rows: Vec<Vec<TokenStream>> = vec![Vec::new(); n];
    for (&r0, aligned) in &run_at {
        // Terms of the run: an aligned set's own lane, or a value with a weight per lane.
        let mut terms: Vec<Term> = Vec::new();
        for &s in aligned {
            let v: Vec<Src> = (0..width)
                .map(|l| drives(&from[r0 + l], s, l).map_or(Src::Zero, Src::Ef))
                .collect();
            let w = a(b.slot(v));
            let pl = format_ident!("pl{}", s);
            terms.push(Term::leaf(false, 1, quote!(#w * #pl[#l])));
        }
        // Values driving some lanes of the run: rows outside lanes, other lanes.
        let mut values: Vec<(TokenStream, Vec<Src>)> = Vec::new();
        for l in 0..width {
            for f in &from[r0 + l] {
                let (tok, k) = match *f {
                    From::Lane { s, l: m, .. } if aligned.contains(&s) && m == l => continue,
                    From::Lane { s, l: m, k } => {
                        let pl = format_ident!("pl{}", s);
                        let m = int(m);
                        (quote!(#pl[#m]), k)
                    }
                    From::Row { g, k } => {
                        let pg = format_ident!("p{}", g);
                        (quote!(#pg), k)
                    }
                };
                let key = tok.to_string();
                match values.iter_mut().find(|(t, _)| t.to_string() == key) {
                    Some((_, w)) => w[l] = Src::Ef(k),
                    None => {
                        let mut w = vec![Src::Zero; width];
                        w[l] = Src::Ef(k);
                        values.push((tok, w));
                    }
                }
            }
        }
        for (tok, w) in values {
            let w = a(b.slot(w));
            terms.push(Term::leaf(false, 1, quote!(#w * #tok)));
        }
        let al = format_ident!("al{}", r0);
        let v = sum_tree(terms).unwrap_or_else(|| zero.clone());
        lets.extend(quote! {
            let mut #al = [#zero; #w_lit];
            for #l in 0..#w_lit {
                #al[#l] = #v;
            }
        });
        for m in 0..width {
            let mm = int(m);
            rows[r0 + m].push(quote!(#al[#mm]));
        }
    }
    // The other coordinates: a set driving one with all its lanes sums them.
    for i in (0..n).filter(|&i| !in_run[i]) {
        let mut done = vec![false; sets.len()];
        for f in &from[i] {
            match *f {
                From::Lane { s, .. } if all_lanes(s, i) => {
                    if done[s] {
                        continue;
                    }
                    done[s] = true;
                    let v: Vec<Src> = (0..width)
                        .map(|l| drives(&from[i], s, l).map_or(Src::Zero, Src::Ef))
                        .collect();
                    // One term: the lanes summed first (a horizontal sum of one vector),
                    // then the rest of the row (measured: 12 % on the full car's step
                    // against the lanes spread over the row's tree).
                    let w = int(b.slot(v));
                    let pl = format_ident!("pl{}", s);
                    let lanes = (0..width)
                        .map(|m| {
                            let m = int(m);
                            Term::leaf(false, 1, quote!(#ln[#w][#m] * #pl[#m]))
                        })
                        .collect();
                    if let Some(t) = sum_tree(lanes) {
                        rows[i].push(if width > 1 { quote!((#t)) } else { t });
                    }
                }
                From::Lane { s, l: m, k } => {
                    let (pl, m, k) = (format_ident!("pl{}", s), int(m), int(k));
                    rows[i].push(quote!(#e[#k] * #pl[#m]));
                }
                From::Row { g, k } => {
                    let (pg, k) = (format_ident!("p{}", g), int(k));
                    rows[i].push(quote!(#e[#k] * #pg));
                }
            }
        }
    }
    // Bind what the rows read.
    let mut bind = TokenStream::new();
    let body = quote!(#lets #(#(#rows)*)*);
    for (name, field) in [("j", "jac"), ("ef", "ef"), ("ln", "lanes")] {
        if reads(&body, name) {
            let (v, f) = (ident(name), ident(field));
            bind.extend(quote!(let #v = &self.#f;));
        }
    }
    Lanes {
        width,
        arrays: b.arrays,
        lets: quote!(#bind #lets),
        rows,
        needs_corrections,
    }
}

/// Whether `tokens` read the identifier `name`.
fn reads(tokens: &TokenStream, name: &str) -> bool {
    tokens.clone().into_iter().any(|t| match t {
        proc_macro2::TokenTree::Ident(i) => i == name,
        proc_macro2::TokenTree::Group(g) => reads(&g.stream(), name),
        _ => false,
    })
}

/// `Model::new`'s `lanes`: each array's entries, gathered from `jac`, `law` and `ef`.
pub(super) fn init(lanes: &Lanes, nl: &NlPlan, p: Prec) -> TokenStream {
    let (jac, law, ef) = (nl.get("jac"), nl.get("law"), nl.get("ef"));
    let rows = lanes.arrays.iter().map(|a| {
        let v = a.iter().map(|s| match s {
            Src::Jac(k) => {
                let k = int(*k);
                quote!(#jac[#k])
            }
            Src::Law(k) => {
                let k = int(*k);
                quote!(#law[#k])
            }
            Src::Ef(k) => {
                let k = int(*k);
                quote!(#ef[#k])
            }
            Src::Lit(r) => p.lit(r.to_f64()),
            Src::Num(v) => p.lit(*v),
            Src::Zero => p.lit(0.0),
        });
        quote!([#(#v),*])
    });
    let name = nl.get("lanes");
    quote!(let #name = [#(#rows),*];)
}

#[cfg(test)]
mod tests {
    use super::super::model::items;
    use super::super::tests::emitted;
    use super::*;

    fn derivative(file: &str) -> String {
        let t = emitted(file, |plan| items(plan, Prec::F64));
        let at = t.find("pub fn derivative").unwrap();
        let end = at + t[at..].find("\n    }\n").unwrap();
        t[at..end].to_string()
    }

    #[test]
    fn a_row_of_its_own_shape_is_no_lane() {
        // One corner: nothing to put side by side, the rows as before.
        let d = derivative("qcm-nonlinear.sprung");
        assert!(!d.contains("for l in"), "{d}");
        assert!(d.contains("self.corrections(x, u)"), "{d}");
    }

    #[test]
    fn sum_trees_add_what_is_ready_first() {
        let t = |neg, depth, s: &str| Term::leaf(neg, depth, s.parse().unwrap());
        let s = sum_tree(vec![
            t(true, 0, "x [0]"),
            t(false, 1, "j [0] * x [1]"),
            t(false, 1, "j [1] * x [2]"),
            t(false, 0, "x [3]"),
        ])
        .unwrap();
        assert_eq!(
            s.to_string(),
            "(x [3] - x [0]) + (j [0] * x [1] + j [1] * x [2])"
        );
        // All negative: one negation outside.
        let s = sum_tree(vec![t(true, 0, "a"), t(true, 0, "b")]).unwrap();
        assert_eq!(s.to_string(), "- (a + b)");
        assert!(sum_tree(Vec::new()).is_none());
    }
}
