//! The emission plan: what a model's module holds, computed once from the derivation and
//! independent of the precision. The item emitters only turn it into tokens.
//!
//! - the lower block `X = M^-1 [-K -C F G_v E]` of `A` and `B`: its right-hand side as
//!   exact expressions and its structural non-zeros (rows of `M^-1` reach every row coupled
//!   to them through `M`);
//! - every entry of the output matrices `C` and `D`: an exact constant written into the
//!   step, a plain copy (with sign) of an entry of `X` (an acceleration output, stored once),
//!   or a coefficient of its own;
//! - the locals of `Model::new`: one per inverse mass, per entry of `X` and per output
//!   coefficient, and the shared monomials (products and quotients of parameters computed
//!   once), in the order `Model::new` computes them, with names that clash neither with
//!   parameters nor with each other.

use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Ident, Span};
use sprung_dsl::{ParamKind, Rational};

use super::nonlinear::NlPlan;
use super::tokens::is_shared;
use crate::expr::{Expr, Mono};
use crate::info::Ir;
use crate::info::ModelInfo;
use crate::lagrange::{Derivation, OutputRow};

/// Allocates local names that clash neither with parameters nor with each other.
#[derive(Clone, Debug)]
pub(super) struct Names {
    used: BTreeSet<String>,
}

impl Names {
    /// Names that avoid the parameters.
    pub(super) fn new(d: &Derivation) -> Names {
        Names {
            used: d.params.iter().cloned().collect(),
        }
    }

    /// `base`, or `base_`, `base__`, ... (or `local_N` for a base that is no identifier).
    pub(super) fn fresh(&mut self, base: &str) -> Ident {
        let mut s = base.to_string();
        if syn::parse_str::<Ident>(&s).is_err() {
            s = format!("local_{}", self.used.len());
        }
        while self.used.contains(&s) {
            s.push('_');
        }
        self.used.insert(s.clone());
        Ident::new(&s, Span::call_site())
    }
}

/// Where the value of an output-matrix entry comes from.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Entry {
    /// An exact constant, written into the step.
    Const(Rational),
    /// Entry `k` of the stored `a` (state columns) or `b` (input columns) coefficients,
    /// negated when `neg`: the acceleration rows, stored once.
    Copy { of_b: bool, k: usize, neg: bool },
    /// Coefficient `k` of the output's own array (`c` for `C`, `d` for `D`).
    Coef(usize),
}

/// One structural non-zero of `C` or `D`.
#[derive(Clone, Debug)]
pub(super) struct OutEntry {
    /// Output row.
    pub(super) row: usize,
    /// Column (a state for `C`, an input for `D`).
    pub(super) col: usize,
    /// Where the value comes from.
    pub(super) entry: Entry,
    /// For `Entry::Coef`: the part not through `q''`, and the `q''` weights with the index
    /// (into `Plan::xnz`) of the entry of `X` they multiply.
    pub(super) direct: Expr,
    pub(super) via: Vec<(Expr, usize)>,
}

/// The plan of one model's module.
pub(super) struct Plan<'a> {
    pub(super) d: &'a Derivation,
    pub(super) info: &'a ModelInfo,
    /// Parameter identifiers, indexed like the parameters.
    pub(super) pid: Vec<Ident>,
    pub(super) n: usize,
    pub(super) nr: usize,
    pub(super) nv: usize,
    pub(super) na: usize,
    /// Right-hand side `[-K -C F G_v E]`, column `j`, row `i` at `rhs[j][i]`.
    pub(super) rhs: Vec<Vec<Expr>>,
    /// Whether the mass matrix is diagonal (else `Model::new` solves by Cholesky).
    pub(super) diagonal: bool,
    /// Structural non-zeros of `X`, `(row, column)`, row by row.
    pub(super) xnz: Vec<(usize, usize)>,
    /// Position of each `xnz` entry in the stored `a` (columns `< 2n`) or `b` array.
    pub(super) xpos: Vec<usize>,
    /// Entries of `C` and `D`, row by row.
    pub(super) c: Vec<OutEntry>,
    pub(super) dd: Vec<OutEntry>,
    /// Locals of `Model::new`.
    pub(super) locals: Locals,
    /// The nonlinear elements and static loads; `None` for a linear model.
    pub(super) nl: Option<NlPlan>,
}

/// The names `Model::new` uses, allocated once.
pub(super) struct Locals {
    /// The `&Params` argument.
    pub(super) arg: Ident,
    /// Per coordinate: its mass and inverse mass (diagonal `M` only).
    pub(super) mass: Vec<(Ident, Ident)>,
    /// Per `xnz` entry.
    pub(super) x: Vec<Ident>,
    /// Per output coefficient, `C` then `D`.
    pub(super) c: Vec<Ident>,
    pub(super) d: Vec<Ident>,
    /// Shared monomials, in canonical order.
    pub(super) shared: BTreeMap<Mono, Ident>,
    /// Parameters `Model::new` reads (`params::bind` adds the inputs of derived ones).
    pub(super) used: BTreeSet<usize>,
    /// Scratch names: the mass list and its extremes, the dense `M` and right-hand side of
    /// the Cholesky path, the stored arrays.
    pub(super) scratch: BTreeMap<&'static str, Ident>,
}

impl Locals {
    pub(super) fn get(&self, k: &str) -> &Ident {
        &self.scratch[k]
    }
}

/// The feed-through part of an output row that does not come through `q''`.
pub(super) fn direct_d(d: &Derivation, row: &OutputRow, j: usize) -> Expr {
    let nr = d.roads.len();
    let nv = d.vel_inputs.len();
    if j < nr {
        row.u[j].clone()
    } else if j < nr + nv {
        row.ud[d.vel_inputs[j - nr]].clone()
    } else {
        Expr::zero()
    }
}

/// Records the parameters and shared monomials an expression needs.
pub(super) fn note(
    e: &Expr,
    names: &mut Names,
    shared: &mut BTreeMap<Mono, Ident>,
    used: &mut BTreeSet<usize>,
    d: &Derivation,
) {
    for (m, _) in e.terms() {
        used.extend(m.iter().map(|&(i, _)| i as usize));
        if is_shared(m) && !shared.contains_key(m) {
            let mut pos = Vec::new();
            let mut neg = Vec::new();
            for &(i, e) in m {
                let nm = &d.params[i as usize];
                let s = match e.unsigned_abs() {
                    1 => nm.clone(),
                    2 => format!("{nm}_sq"),
                    3 => format!("{nm}_cube"),
                    k => format!("{nm}_pow{k}"),
                };
                if e > 0 {
                    pos.push(s)
                } else {
                    neg.push(s)
                }
            }
            let base = match (pos.is_empty(), neg.is_empty()) {
                (false, true) => pos.join("_"),
                (true, false) => format!("inv_{}", neg.join("_")),
                _ => format!("{}_per_{}", pos.join("_"), neg.join("_")),
            };
            shared.insert(m.clone(), names.fresh(&base));
        }
    }
}

impl<'a> Plan<'a> {
    /// The plan of a derivation whose names were checked ([`super::api::check`]).
    pub(super) fn new(ir: &'a Ir) -> Plan<'a> {
        let info = &ir.info;
        let d = &ir.derivation;
        let pid = d
            .params
            .iter()
            .map(|p| Ident::new(p, Span::call_site()))
            .collect();
        let n = d.dof();
        let nr = d.roads.len();
        let nv = d.vel_inputs.len();
        let na = d.actuators.len();
        let neg = |e: &Expr| e.neg().unwrap_or_default();
        let mut rhs: Vec<Vec<Expr>> = Vec::with_capacity(2 * n + nr + nv + na);
        for j in 0..n {
            rhs.push((0..n).map(|i| neg(d.k.get(i, j))).collect());
        }
        for j in 0..n {
            rhs.push((0..n).map(|i| neg(d.c.get(i, j))).collect());
        }
        for j in 0..nr {
            rhs.push((0..n).map(|i| d.f.get(i, j).clone()).collect());
        }
        for &j in &d.vel_inputs {
            rhs.push((0..n).map(|i| d.g.get(i, j).clone()).collect());
        }
        for j in 0..na {
            rhs.push((0..n).map(|i| d.e.get(i, j).clone()).collect());
        }
        let diagonal = d.m.is_diagonal();
        // Rows of M^-1 reach every row coupled to them through M (connected components).
        let mut comp: Vec<usize> = (0..n).collect();
        for _ in 0..n {
            for i in 0..n {
                for j in 0..n {
                    if !d.m.get(i, j).is_zero() {
                        let c = comp[i].min(comp[j]);
                        comp[i] = c;
                        comp[j] = c;
                    }
                }
            }
        }
        let mut xnz = Vec::new();
        for i in 0..n {
            for (j, col) in rhs.iter().enumerate() {
                if (0..n).any(|k| comp[k] == comp[i] && !col[k].is_zero()) {
                    xnz.push((i, j));
                }
            }
        }
        let (mut ka, mut kb) = (0, 0);
        let xpos: Vec<usize> = xnz
            .iter()
            .map(|&(_, j)| {
                let k = if j < 2 * n { &mut ka } else { &mut kb };
                *k += 1;
                *k - 1
            })
            .collect();
        let xindex: BTreeMap<(usize, usize), usize> =
            xnz.iter().enumerate().map(|(k, &e)| (e, k)).collect();

        // Locals of Model::new, allocated in the order it computes them.
        let mut names = Names::new(d);
        let mut shared = BTreeMap::new();
        let mut used = BTreeSet::new();
        let arg = names.fresh("params");
        let mut scratch = BTreeMap::new();
        let mut mass = Vec::new();
        let mut x = Vec::new();
        if diagonal {
            for i in 0..n {
                let mid = names.fresh(&format!("mass_{}", d.coords[i]));
                let iid = names.fresh(&format!("inv_mass_{}", d.coords[i]));
                note(d.m.get(i, i), &mut names, &mut shared, &mut used, d);
                mass.push((mid, iid));
            }
            for k in ["masses", "min_mass", "max_mass", "mass"] {
                scratch.insert(k, names.fresh(k));
            }
            for &(i, j) in &xnz {
                x.push(names.fresh(&format!("x_{i}_{j}")));
                note(&rhs[j][i], &mut names, &mut shared, &mut used, d);
            }
        } else {
            for k in ["mass", "rhs"] {
                scratch.insert(k, names.fresh(k));
            }
            for j in 0..n {
                for i in 0..n {
                    note(d.m.get(i, j), &mut names, &mut shared, &mut used, d);
                }
            }
            for col in &rhs {
                for e in col {
                    note(e, &mut names, &mut shared, &mut used, d);
                }
            }
            for &(i, j) in &xnz {
                x.push(names.fresh(&format!("x_{i}_{j}")));
            }
        }

        // Output entries.
        let xset: BTreeSet<(usize, usize)> = xnz.iter().copied().collect();
        let mut c = Vec::new();
        let mut dd = Vec::new();
        let (mut cids, mut dids) = (Vec::new(), Vec::new());
        for (o, row) in d.out_rows.iter().enumerate() {
            for is_c in [true, false] {
                let cols = if is_c { 2 * n } else { nr + nv + na };
                for j in 0..cols {
                    let direct = if !is_c {
                        direct_d(d, row, j)
                    } else if j < n {
                        row.q[j].clone()
                    } else {
                        row.qd[j - n].clone()
                    };
                    let xj = if is_c { j } else { 2 * n + j };
                    let via: Vec<(Expr, usize)> = (0..n)
                        .filter(|&i| !row.qdd[i].is_zero() && xset.contains(&(i, xj)))
                        .map(|i| (row.qdd[i].clone(), xindex[&(i, xj)]))
                        .collect();
                    if direct.is_zero() && via.is_empty() {
                        continue;
                    }
                    let (list, ids) = if is_c {
                        (&mut c, &mut cids)
                    } else {
                        (&mut dd, &mut dids)
                    };
                    let entry = match (direct.as_constant(), via.as_slice()) {
                        (Some(k), []) => Entry::Const(k),
                        (_, [(w, k)]) if direct.is_zero() => match w.as_constant() {
                            Some(s) if s == Rational::ONE || s == Rational::int(-1) => {
                                Entry::Copy {
                                    of_b: !is_c,
                                    k: xpos[*k],
                                    neg: s != Rational::ONE,
                                }
                            }
                            _ => Entry::Coef(ids.len()),
                        },
                        _ => Entry::Coef(ids.len()),
                    };
                    if matches!(entry, Entry::Coef(_)) {
                        note(&direct, &mut names, &mut shared, &mut used, d);
                        for (w, _) in &via {
                            note(w, &mut names, &mut shared, &mut used, d);
                        }
                        let tag = if is_c { "c" } else { "d" };
                        ids.push(names.fresh(&format!("{tag}_{o}_{j}")));
                    }
                    list.push(OutEntry {
                        row: o,
                        col: j,
                        entry,
                        direct,
                        via,
                    });
                }
            }
        }
        for k in ["a", "b", "c", "d"] {
            scratch.insert(k, names.fresh(k));
        }
        let nl =
            super::nonlinear::plan(d, info, diagonal, &comp, &mut names, &mut shared, &mut used);
        Plan {
            d,
            info,
            pid,
            n,
            nr,
            nv,
            na,
            rhs,
            diagonal,
            xnz,
            xpos,
            c,
            dd,
            nl,
            locals: Locals {
                arg,
                mass,
                x,
                c: cids,
                d: dids,
                shared,
                used,
                scratch,
            },
        }
    }

    /// Number of inputs.
    pub(super) fn ni(&self) -> usize {
        self.nr + self.nv + self.na
    }

    /// Number of stored `a` coefficients (entries of `X` over the state).
    pub(super) fn n_a(&self) -> usize {
        self.xnz.iter().filter(|(_, j)| *j < 2 * self.n).count()
    }

    /// Number of stored `b` coefficients.
    pub(super) fn n_b(&self) -> usize {
        self.xnz.len() - self.n_a()
    }

    /// Parameters a set needs, closed over derived parameters' inputs.
    pub(super) fn closure(&self, used: &BTreeSet<usize>) -> BTreeSet<usize> {
        let mut need = used.clone();
        loop {
            let mut more = need.clone();
            for &i in &need {
                if let ParamKind::Derived { expr } = &self.info.params[i].kind {
                    let mut v = Vec::new();
                    expr.params(&mut v);
                    more.extend(v);
                }
            }
            if more == need {
                return need;
            }
            need = more;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan_of(file: &str) -> Ir {
        let path = format!("{}/../models/{file}", env!("CARGO_MANIFEST_DIR"));
        let m = sprung_dsl::load(std::path::Path::new(&path)).unwrap();
        Ir::new(&m).unwrap()
    }

    #[test]
    fn quarter_car_plan() {
        let d = plan_of("qcm.sprung");
        let p = Plan::new(&d);
        assert_eq!((p.n, p.nr, p.nv, p.na), (2, 1, 0, 0));
        assert!(p.diagonal);
        // X = M^-1 [-K -C F]: every entry of the 2x4 state part and the tyre's road column
        // on the wheel only.
        assert_eq!(
            p.xnz,
            [
                (0, 0),
                (0, 1),
                (0, 2),
                (0, 3),
                (1, 0),
                (1, 1),
                (1, 2),
                (1, 3),
                (1, 4)
            ]
        );
        assert_eq!((p.n_a(), p.n_b()), (8, 1));
        // body_acc = accel(xs) is row 0 of X: copies, not coefficients of its own.
        let acc = d.outputs.iter().position(|o| o == "body_acc").unwrap();
        let copies: Vec<&OutEntry> = p.c.iter().filter(|e| e.row == acc).collect();
        assert_eq!(copies.len(), 4);
        for (k, e) in copies.iter().enumerate() {
            assert_eq!(
                e.entry,
                Entry::Copy {
                    of_b: false,
                    k,
                    neg: false
                }
            );
        }
        // travel = disp(xs - xu): exact constants 1 and -1.
        let tr = d.outputs.iter().position(|o| o == "travel").unwrap();
        let t: Vec<&Entry> =
            p.c.iter()
                .filter(|e| e.row == tr)
                .map(|e| &e.entry)
                .collect();
        assert_eq!(
            t,
            [
                &Entry::Const(Rational::ONE),
                &Entry::Const(Rational::int(-1))
            ]
        );
        // One local per X entry; a diagonal M of single parameters shares no monomial
        // (X reads the inverse masses).
        assert_eq!(p.locals.x.len(), p.xnz.len());
        assert!(p.locals.shared.is_empty());
        assert_eq!(p.locals.mass[0].1.to_string(), "inv_mass_xs");
    }

    #[test]
    fn coupled_mass_matrix_fills_coupled_rows() {
        let d = plan_of("bcm-front-reference.sprung");
        let p = Plan::new(&d);
        assert!(!p.diagonal);
        // Heave and pitch are coupled through M: both rows reach every column either reaches.
        let row = |i| {
            p.xnz
                .iter()
                .filter(|e| e.0 == i)
                .map(|e| e.1)
                .collect::<Vec<_>>()
        };
        assert_eq!(row(0), row(1));
        assert!(p.locals.mass.is_empty());
        assert!(p.locals.scratch.contains_key("rhs"));
    }

    #[test]
    fn locals_never_clash_with_parameters() {
        let path = format!(
            "{}/../generated/fixtures/clash.sprung",
            env!("CARGO_MANIFEST_DIR")
        );
        let m = sprung_dsl::load(std::path::Path::new(&path)).unwrap();
        let d = Ir::new(&m).unwrap();
        let p = Plan::new(&d);
        let params: BTreeSet<&str> = d.params.iter().map(String::as_str).collect();
        let mut all: Vec<String> = p
            .locals
            .x
            .iter()
            .chain(&p.locals.c)
            .chain(&p.locals.d)
            .chain(p.locals.shared.values())
            .chain(p.locals.scratch.values())
            .map(|i| i.to_string())
            .collect();
        all.push(p.locals.arg.to_string());
        for (a, b) in &p.locals.mass {
            all.push(a.to_string());
            all.push(b.to_string());
        }
        let unique: BTreeSet<&String> = all.iter().collect();
        assert_eq!(unique.len(), all.len(), "{all:?}");
        for l in &all {
            assert!(!params.contains(l.as_str()), "{l} clashes");
        }
        // The parameter `params` pushed the argument's name aside.
        assert_eq!(p.locals.arg.to_string(), "params_");
    }
}
