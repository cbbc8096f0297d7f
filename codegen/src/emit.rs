//! Emission of specialised, allocation-free `#![no_std]` Rust for one model.
//!
//! [`module`] turns a model and its exact [`Derivation`] into the text of one Rust file that
//! needs nothing beyond `core`: the file `generated/build.rs` writes to `OUT_DIR` for every
//! `models/*.sprung`, and what `sprung codegen MODEL` prints. Code is built as tokens with
//! `quote!`, checked by `syn::parse_file` and laid out by `prettyplease`.
//!
//! # What the emitted module holds
//! - `NAME`, `DOF`, `STATES`, `INPUTS`, `OUTPUTS`, `ROADS`, `ROAD_RATES`, `ACTUATORS` and the
//!   name lists `COORDINATES`, `STATE_NAMES`, `INPUT_NAMES`, `OUTPUT_NAMES`, `PARAMETER_NAMES`,
//!   `PARAMETER_UNITS` (`&[&str]`), and `ParamError`, a small `#[non_exhaustive]` error;
//! - two copies of the numeric code, `f64` and `f32` (each with `type Real`): `Params` (one
//!   documented field per base parameter, `Params::DEFAULT`, `validate()`, one method per
//!   derived parameter, the matrices `mass_matrix` .. `actuator_matrix`), `Model` (all
//!   parameter-only work done in `Model::new`; `derivative`, `outputs`, `rk4_step`,
//!   `discretize`, the dense `state_matrix` .. `feedthrough_matrix`), `Discrete` (`step`), and
//!   the build-time `PHI`, `GAMMA`, `DISCRETE` of the default parameters at `SAMPLE_TIME`.
//!
//! Two copies rather than a scalar trait: every literal is then typed and rounded for its
//! precision, the code reads like hand-written firmware (no trait bounds, no `T::from`), and a
//! firmware crate that needs only one precision drops the other module.
//!
//! # Layout and specialisation
//! Matrices are column-major nested arrays, `[[Real; ROWS]; COLS]`, as nalgebra stores them:
//! entry (row `i`, column `j`) is `m[j][i]`. The hot derivative and output functions are
//! straight-line code over the structurally non-zero entries of the lower block of `A`, of
//! `B`, `C` and `D`, read from coefficient arrays that `Model::new` fills once: products of
//! parameters (monomials) are computed once each, then every coefficient from them. A mass
//! matrix that is not diagonal is factorised there by a fixed-size Cholesky decomposition.
//! The zero-order-hold step is dense (`Phi` is dense) and written as column `axpy`s, which
//! LLVM vectorises.
//!
//! # Exactness of literals
//! Every float literal is the shortest decimal that round-trips (Rust's `{:?}`) of the value
//! in the module's precision, so parsing it gives back exactly the computed number.
//!
//! Written with quote rather than a template engine because the structure (which entries are
//! non-zero, which monomials are shared) is data-dependent; no crate emits this.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use model_dsl::{Model, PExpr, ParamKind, Rational};
use nalgebra::DMatrix;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};

use crate::expr::{Expr, Mono};
use crate::lagrange::Derivation;
use crate::numeric::{Numeric, NumericError};

/// Why a module could not be emitted.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A name in the model cannot be a Rust identifier (a keyword, say).
    Name(String),
    /// The default parameters do not give a usable model.
    Numeric(NumericError),
    /// The build-time discretisation gave non-finite numbers.
    NonFinite(String),
    /// The emitted tokens did not parse (a bug in the emitter).
    Syntax(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Name(n) => write!(
                f,
                "`{n}` cannot be used as a Rust name in generated code: expected an identifier that is not a Rust keyword"
            ),
            Error::Numeric(e) => write!(f, "at the default parameter values: {e}"),
            Error::NonFinite(w) => write!(
                f,
                "{w} is not finite at the default parameters and sample time: expected a finite discretisation"
            ),
            Error::Syntax(e) => write!(f, "internal error: emitted code does not parse: {e}"),
        }
    }
}

impl std::error::Error for Error {}

/// Checked identifier: refuses keywords and anything else `syn` would not accept.
fn ident(s: &str) -> Result<Ident, Error> {
    syn::parse_str::<Ident>(s).map_err(|_| Error::Name(s.to_string()))
}

/// The scalar precision of one copy of the numeric code.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Prec {
    F64,
    F32,
}

impl Prec {
    fn name(self) -> Ident {
        match self {
            Prec::F64 => format_ident!("f64"),
            Prec::F32 => format_ident!("f32"),
        }
    }

    /// A float literal that round-trips exactly in this precision.
    fn lit(self, x: f64) -> TokenStream {
        let neg = x < 0.0;
        let a = x.abs();
        let text = match self {
            Prec::F64 => format!("{a:?}"),
            Prec::F32 => format!("{:?}", a as f32),
        };
        let text = if a == 0.0 { "0.0".to_string() } else { text };
        let l = text
            .parse::<proc_macro2::Literal>()
            .unwrap_or_else(|_| proc_macro2::Literal::f64_unsuffixed(a));
        if neg {
            quote!(-#l)
        } else {
            quote!(#l)
        }
    }
}

/// Allocates local names that clash neither with parameters nor with each other.
struct Names {
    used: BTreeSet<String>,
}

impl Names {
    fn fresh(&mut self, base: &str) -> Ident {
        let mut s = base.to_string();
        while self.used.contains(&s) || syn::parse_str::<Ident>(&s).is_err() {
            s.push('_');
        }
        self.used.insert(s.clone());
        Ident::new(&s, Span::call_site())
    }
}

/// What one model needs for emission, computed once.
struct Plan<'a> {
    model: &'a Model,
    d: &'a Derivation,
    /// Parameter identifiers, indexed like the model's parameters.
    pid: Vec<Ident>,
    n: usize,
    nr: usize,
    nv: usize,
    na: usize,
    /// Columns of the lower block `X = M^-1 [-K -C F G_v E]`.
    nx: usize,
    /// Right-hand side `[-K -C F G_v E]` as exact expressions, column `j`, row `i` at
    /// `rhs[j][i]`.
    rhs: Vec<Vec<Expr>>,
    /// Whether the mass matrix is diagonal.
    diagonal: bool,
    /// Structural non-zeros of `X`, `(row, column)` in row-major order.
    xnz: Vec<(usize, usize)>,
    /// Structural non-zeros of the output matrix `C` (over the state) and `D`.
    cnz: Vec<(usize, usize)>,
    dnz: Vec<(usize, usize)>,
}

impl<'a> Plan<'a> {
    fn new(model: &'a Model, d: &'a Derivation) -> Result<Plan<'a>, Error> {
        let pid = d
            .params
            .iter()
            .map(|p| ident(p))
            .collect::<Result<Vec<_>, _>>()?;
        let n = d.dof();
        let nr = d.roads.len();
        let nv = d.vel_inputs.len();
        let na = d.actuators.len();
        let nx = 2 * n + nr + nv + na;
        let neg = |e: &Expr| e.neg().unwrap_or_default();
        let mut rhs: Vec<Vec<Expr>> = Vec::with_capacity(nx);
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
                let nz = (0..n).any(|k| comp[k] == comp[i] && !col[k].is_zero());
                if nz {
                    xnz.push((i, j));
                }
            }
        }
        let xset: BTreeSet<(usize, usize)> = xnz.iter().copied().collect();
        let mut cnz = Vec::new();
        let mut dnz = Vec::new();
        for (o, row) in d.out_rows.iter().enumerate() {
            for j in 0..2 * n {
                let direct = if j < n { &row.q[j] } else { &row.qd[j - n] };
                let via = (0..n).any(|i| !row.qdd[i].is_zero() && xset.contains(&(i, j)));
                if !direct.is_zero() || via {
                    cnz.push((o, j));
                }
            }
            for j in 0..nr + nv + na {
                let direct = direct_d(d, row, j);
                let via = (0..n).any(|i| !row.qdd[i].is_zero() && xset.contains(&(i, 2 * n + j)));
                if !direct.is_zero() || via {
                    dnz.push((o, j));
                }
            }
        }
        Ok(Plan {
            model,
            d,
            pid,
            n,
            nr,
            nv,
            na,
            nx,
            rhs,
            diagonal,
            xnz,
            cnz,
            dnz,
        })
    }

    fn ni(&self) -> usize {
        self.nr + self.nv + self.na
    }

    fn names(&self) -> Names {
        Names {
            used: self.d.params.iter().cloned().collect(),
        }
    }

    /// `let Params { a, b, .. } = *src;` plus the derived parameters the given set needs.
    fn bind(&self, used: &BTreeSet<usize>, src: TokenStream, p: Prec) -> TokenStream {
        // Close over derived dependencies.
        let mut need = used.clone();
        loop {
            let mut more = need.clone();
            for &i in &need {
                if let ParamKind::Derived { expr } = &self.model.params[i].kind {
                    let mut v = Vec::new();
                    expr.params(&mut v);
                    more.extend(v);
                }
            }
            if more == need {
                break;
            }
            need = more;
        }
        let base: Vec<&Ident> = need
            .iter()
            .filter(|&&i| matches!(self.model.params[i].kind, ParamKind::Base { .. }))
            .map(|&i| &self.pid[i])
            .collect();
        let mut out = TokenStream::new();
        if !base.is_empty() {
            let all_base = self
                .model
                .params
                .iter()
                .filter(|q| matches!(q.kind, ParamKind::Base { .. }))
                .count();
            let rest = if base.len() == all_base {
                quote!()
            } else {
                quote!(, ..)
            };
            out.extend(quote!(let Params { #(#base),* #rest } = *#src;));
        }
        for &i in &self.model.derived_order {
            if need.contains(&i) {
                if let ParamKind::Derived { expr } = &self.model.params[i].kind {
                    let id = &self.pid[i];
                    let e = self.pexpr_top(expr, p);
                    out.extend(quote!(let #id = #e;));
                }
            }
        }
        out
    }

    /// A parameter expression as a complete expression, parenthesised only where the
    /// precedence needs it (the evaluation order is the file's).
    fn pexpr_top(&self, e: &PExpr, p: Prec) -> TokenStream {
        self.pexpr(e, p).0
    }

    /// A parameter expression usable as a method receiver: one token, or in parentheses.
    fn pexpr_atom(&self, e: &PExpr, p: Prec) -> TokenStream {
        let (t, prec) = self.pexpr(e, p);
        if prec >= ATOM && t.clone().into_iter().count() == 1 {
            t
        } else {
            quote!((#t))
        }
    }

    /// A parameter expression as tokens over the bound parameter names, with its
    /// precedence: 1 sum, 2 product, 3 negation, 4 atom.
    fn pexpr(&self, e: &PExpr, p: Prec) -> (TokenStream, u8) {
        let wrap = |e: &PExpr, min: u8| {
            let (t, prec) = self.pexpr(e, p);
            if prec < min {
                quote!((#t))
            } else {
                t
            }
        };
        match e {
            PExpr::Num(r) => {
                let v = r.to_f64();
                (p.lit(v), if v < 0.0 { 3 } else { ATOM })
            }
            PExpr::Param(i) => {
                let id = &self.pid[*i];
                (quote!(#id), ATOM)
            }
            PExpr::Neg(a) => {
                let a = wrap(a, 3);
                (quote!(-#a), 3)
            }
            PExpr::Add(a, b) => {
                let (a, b) = (wrap(a, 1), wrap(b, 2));
                (quote!(#a + #b), 1)
            }
            PExpr::Sub(a, b) => {
                let (a, b) = (wrap(a, 1), wrap(b, 2));
                (quote!(#a - #b), 1)
            }
            PExpr::Mul(a, b) => {
                let (a, b) = (wrap(a, 2), wrap(b, 3));
                (quote!(#a * #b), 2)
            }
            PExpr::Div(a, b) => {
                let (a, b) = (wrap(a, 2), wrap(b, 3));
                (quote!(#a / #b), 2)
            }
            PExpr::Pow(a, k) => {
                let one = p.lit(1.0);
                match k.unsigned_abs() {
                    0 => (one, ATOM),
                    1 if *k > 0 => self.pexpr(a, p),
                    n => {
                        let f = wrap(a, 3);
                        let fs = (0..n).map(|_| f.clone());
                        let prod = quote!(#(#fs)*);
                        let prod = interleave_mul(prod);
                        if *k > 0 {
                            (prod, 2)
                        } else if n == 1 {
                            (quote!(#one / #f), 2)
                        } else {
                            (quote!(#one / (#prod)), 2)
                        }
                    }
                }
            }
        }
    }

    /// Parameters a PExpr uses.
    fn pexpr_params(e: &PExpr, out: &mut BTreeSet<usize>) {
        let mut v = Vec::new();
        e.params(&mut v);
        out.extend(v);
    }

    /// Numerator and denominator factors of a monomial.
    fn mono_factors(&self, m: &Mono) -> (Vec<TokenStream>, Vec<TokenStream>) {
        let mut num = Vec::new();
        let mut den = Vec::new();
        for &(i, e) in m {
            let id = &self.pid[i as usize];
            for _ in 0..e.unsigned_abs() {
                if e > 0 {
                    num.push(quote!(#id));
                } else {
                    den.push(quote!(#id));
                }
            }
        }
        (num, den)
    }

    /// An exact expression as tokens. With a recorder, monomials of degree above one (or
    /// with negative powers) become shared locals, and the parameters used are noted.
    fn expr(&self, e: &Expr, p: Prec, rec: Option<&Rec>) -> TokenStream {
        if e.is_zero() {
            return p.lit(0.0);
        }
        let mut out = TokenStream::new();
        for (k, (m, c)) in e.terms().iter().enumerate() {
            let neg = c.numer() < 0;
            let c = c.abs();
            let body = if m.is_empty() {
                p.lit(c.to_f64())
            } else {
                let (mut num, den) = match rec {
                    Some(r) => r.mono(self, m),
                    None => self.mono_factors(m),
                };
                if !c.is_one() {
                    num.insert(0, p.lit(c.to_f64()));
                }
                let head = if num.is_empty() {
                    p.lit(1.0)
                } else {
                    quote!(#(#num)*)
                };
                match den.len() {
                    0 => head,
                    1 => {
                        let d = &den[0];
                        quote!(#head / #d)
                    }
                    _ => quote!(#head / (#(#den)*)),
                }
            };
            let body = interleave_mul(body);
            out.extend(match (k, neg) {
                (0, false) => body,
                (0, true) => quote!(-#body),
                (_, false) => quote!(+ #body),
                (_, true) => quote!(- #body),
            });
        }
        out
    }
}

/// Records, while `Model::new` is emitted, which monomials are shared and which parameters
/// are used, so that only what is used gets bound.
struct Rec {
    shared: RefCell<BTreeMap<Mono, Ident>>,
    used: RefCell<BTreeSet<usize>>,
    names: RefCell<Names>,
}

impl Rec {
    fn fresh(&self, base: &str) -> Ident {
        self.names.borrow_mut().fresh(base)
    }

    /// The factors of a monomial: a shared local when it is worth one.
    fn mono(&self, plan: &Plan, m: &Mono) -> (Vec<TokenStream>, Vec<TokenStream>) {
        self.used
            .borrow_mut()
            .extend(m.iter().map(|&(i, _)| i as usize));
        let deg: usize = m.iter().map(|&(_, e)| e.unsigned_abs() as usize).sum();
        if deg <= 1 && m.iter().all(|&(_, e)| e > 0) {
            return plan.mono_factors(m);
        }
        if let Some(id) = self.shared.borrow().get(m) {
            return (vec![quote!(#id)], Vec::new());
        }
        let mut pos = Vec::new();
        let mut neg = Vec::new();
        for &(i, e) in m {
            let nm = &plan.d.params[i as usize];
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
        let id = self.fresh(&base);
        self.shared.borrow_mut().insert(m.clone(), id.clone());
        (vec![quote!(#id)], Vec::new())
    }

    /// The `let` of every shared monomial, in canonical order.
    fn lets(&self, plan: &Plan, p: Prec) -> TokenStream {
        let mut out = TokenStream::new();
        for (mo, id) in self.shared.borrow().iter() {
            let (num, den) = plan.mono_factors(mo);
            let head = if num.is_empty() {
                p.lit(1.0)
            } else {
                interleave_mul(quote!(#(#num)*))
            };
            let v = match den.len() {
                0 => head,
                1 => {
                    let dd = &den[0];
                    quote!(#head / #dd)
                }
                _ => {
                    let dd = interleave_mul(quote!(#(#den)*));
                    quote!(#head / (#dd))
                }
            };
            out.extend(quote!(let #id = #v;));
        }
        out
    }
}

/// `quote!(#(#v)*)` above juxtaposes factors; this inserts the `*` between them. Factors are
/// single identifiers or literals, so adjacent ones are always products.
fn interleave_mul(ts: TokenStream) -> TokenStream {
    let mut out = TokenStream::new();
    let mut prev_operand = false;
    for tt in ts {
        let operand = matches!(
            tt,
            proc_macro2::TokenTree::Ident(_) | proc_macro2::TokenTree::Literal(_)
        ) || matches!(&tt, proc_macro2::TokenTree::Group(_));
        if operand && prev_operand {
            out.extend(quote!(*));
        }
        prev_operand = operand;
        match tt {
            proc_macro2::TokenTree::Group(g) => {
                let inner = interleave_mul(g.stream());
                let mut ng = proc_macro2::Group::new(g.delimiter(), inner);
                ng.set_span(g.span());
                out.extend(std::iter::once(proc_macro2::TokenTree::Group(ng)));
            }
            other => out.extend(std::iter::once(other)),
        }
    }
    out
}

/// Drops the `usize` suffix `quote!` puts on interpolated integers (`3usize` -> `3`).
fn unsuffix(ts: TokenStream) -> TokenStream {
    ts.into_iter()
        .map(|tt| match tt {
            proc_macro2::TokenTree::Literal(l) => {
                let s = l.to_string();
                match s
                    .strip_suffix("usize")
                    .and_then(|n| n.parse::<usize>().ok())
                {
                    Some(n) => {
                        let mut nl = proc_macro2::Literal::usize_unsuffixed(n);
                        nl.set_span(l.span());
                        proc_macro2::TokenTree::Literal(nl)
                    }
                    None => proc_macro2::TokenTree::Literal(l),
                }
            }
            proc_macro2::TokenTree::Group(g) => {
                let mut ng = proc_macro2::Group::new(g.delimiter(), unsuffix(g.stream()));
                ng.set_span(g.span());
                proc_macro2::TokenTree::Group(ng)
            }
            other => other,
        })
        .collect()
}

/// Precedence of a single token or a parenthesised group.
const ATOM: u8 = 4;

/// Parenthesises the tokens of an expression with more than one term.
fn paren_if_sum(e: &Expr, t: TokenStream) -> TokenStream {
    if e.terms().len() > 1 {
        quote!((#t))
    } else {
        t
    }
}

/// The feed-through part of an output row that does not come through `q''`.
fn direct_d(d: &Derivation, row: &crate::lagrange::OutputRow, j: usize) -> Expr {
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

/// Model-file prose in a doc comment: brackets are not intra-doc links.
fn escape_doc(s: &str) -> String {
    s.replace('[', "\\[").replace(']', "\\]")
}

fn doc(s: &str) -> TokenStream {
    let s = format!(" {}", s.trim());
    quote!(#[doc = #s])
}

fn docs(s: &str) -> TokenStream {
    let mut out = TokenStream::new();
    for line in s.trim().lines() {
        let l = if line.trim().is_empty() {
            String::new()
        } else {
            format!(" {}", line.trim_end())
        };
        out.extend(quote!(#[doc = #l]));
    }
    out
}

fn str_list(v: &[String]) -> TokenStream {
    quote!(&[#(#v),*])
}

/// The base name of a model file, for the header (independent of where it was read from).
fn file_name(model: &Model) -> String {
    std::path::Path::new(&model.file)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| model.file.clone())
}

/// The Rust module name of a model.
///
/// # Errors
/// When the model name is not a usable identifier.
pub fn module_name(model: &Model) -> Result<String, Error> {
    ident(&model.name).map(|i| i.to_string())
}

/// Emits the module for one model: the text `generated/build.rs` writes and
/// `sprung codegen` prints.
///
/// # Errors
/// A name that cannot be a Rust identifier, default parameters that do not give a usable
/// model, or a non-finite build-time discretisation.
pub fn module(model: &Model, d: &Derivation) -> Result<String, Error> {
    let plan = Plan::new(model, d)?;
    let values = model.defaults();
    let num = Numeric::new(d, &values).map_err(Error::Numeric)?;
    let (phi, gamma) = zoh(&num.a, &num.b, model.sample_time)?;
    let common = common_items(&plan);
    let p64 = precision(&plan, Prec::F64, &phi, &gamma)?;
    let p32 = precision(&plan, Prec::F32, &phi, &gamma)?;
    let doc64 = docs(
        "The model in double precision (`f64`).\n\nThe same code as `f32` with `Real = f64`; its items are re-exported at the top of this module.",
    );
    let doc32 = docs(
        "The model in single precision (`f32`), for microcontrollers with a single-precision FPU.\n\nLiterals are the `f32` roundings of the exact values; `PHI` and `GAMMA` are computed in `f64` at build time and rounded once.",
    );
    let tokens = quote! {
        #common
        #doc64
        pub mod f64 {
            #p64
        }
        #doc32
        pub mod f32 {
            #p32
        }
        pub use self::f64::{
            Discrete, Input, Model, Output, Params, Real, State, DISCRETE, GAMMA, PHI, SAMPLE_TIME,
        };
    };
    let file =
        syn::parse2::<syn::File>(unsuffix(tokens)).map_err(|e| Error::Syntax(e.to_string()))?;
    let body = prettyplease::unparse(&file);
    let mut head = format!(
        "// @generated by sprung codegen from {}: do not edit.\n// Regenerate with `sprung codegen {}`, or rebuild the `generated` crate.\n",
        file_name(model),
        file_name(model)
    );
    if !model.doc.trim().is_empty() {
        head.push_str("//\n");
        for line in model.doc.trim().lines() {
            let l = line.trim_end();
            if l.is_empty() {
                head.push_str("//\n");
            } else {
                head.push_str(&format!("// {l}\n"));
            }
        }
    }
    head.push('\n');
    Ok(head + &body)
}

/// `Phi = e^(A dt)` and `Gamma = int_0^dt e^(A s) ds B` by the exponential of the augmented
/// matrix `[[A, B], [0, 0]] dt` (nalgebra, scaling and squaring with Padé).
///
/// # Errors
/// A non-finite result.
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), Error> {
    let ns = a.nrows();
    let ni = b.ncols();
    let mut aug = DMatrix::<f64>::zeros(ns + ni, ns + ni);
    aug.view_mut((0, 0), (ns, ns)).copy_from(&(a * dt));
    aug.view_mut((0, ns), (ns, ni)).copy_from(&(b * dt));
    let e = aug.exp();
    let phi = e.view((0, 0), (ns, ns)).into_owned();
    let gamma = e.view((0, ns), (ns, ni)).into_owned();
    if phi.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite("Phi".into()));
    }
    if gamma.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite("Gamma".into()));
    }
    Ok((phi, gamma))
}

/// The items shared by both precisions: sizes, names, the error type.
fn common_items(plan: &Plan) -> TokenStream {
    let d = plan.d;
    let m = plan.model;
    let name = &m.name;
    let (n, ns, ni, no) = (plan.n, 2 * plan.n, plan.ni(), d.outputs.len());
    let (nr, nv, na) = (plan.nr, plan.nv, plan.na);
    let coords = str_list(&d.coords);
    let states = str_list(&d.states());
    let inputs = str_list(&d.inputs());
    let outputs = str_list(&d.outputs);
    let base: Vec<&model_dsl::Param> = m
        .params
        .iter()
        .filter(|p| matches!(p.kind, ParamKind::Base { .. }))
        .collect();
    let pnames = str_list(&base.iter().map(|p| p.name.clone()).collect::<Vec<_>>());
    let punits = str_list(&base.iter().map(|p| p.unit.clone()).collect::<Vec<_>>());
    let npar = base.len();
    let file = file_name(m);
    let name_doc = doc(&format!("The model's name, from `{file}`."));
    quote! {
        #name_doc
        pub const NAME: &str = #name;
        /// Degrees of freedom: the length of the coordinate vector `q`.
        pub const DOF: usize = #n;
        /// Length of the state `x = [q; q']`.
        pub const STATES: usize = #ns;
        /// Length of the input `u`: road displacements, road velocities, actuator forces.
        pub const INPUTS: usize = #ni;
        /// Length of the output `y`.
        pub const OUTPUTS: usize = #no;
        /// Number of road displacement inputs (the first entries of `u`, m).
        pub const ROADS: usize = #nr;
        /// Number of road velocity inputs (after the displacements, m/s); non-zero when a damper touches a road.
        pub const ROAD_RATES: usize = #nv;
        /// Number of actuator force inputs (the last entries of `u`, N or N*m).
        pub const ACTUATORS: usize = #na;
        /// Coordinate names, the order of `q`.
        pub const COORDINATES: &[&str] = #coords;
        /// State names, the order of `x = [q; q']`.
        pub const STATE_NAMES: &[&str] = #states;
        /// Input names, the order of `u` (`y1'` is the velocity of road `y1`).
        pub const INPUT_NAMES: &[&str] = #inputs;
        /// Output names, the order of `y`.
        pub const OUTPUT_NAMES: &[&str] = #outputs;
        /// Number of base parameters (the fields of `Params`).
        pub const PARAMETERS: usize = #npar;
        /// Base parameter names, the order of the fields of `Params`.
        pub const PARAMETER_NAMES: &[&str] = #pnames;
        /// SI units of the base parameters, like `PARAMETER_NAMES`.
        pub const PARAMETER_UNITS: &[&str] = #punits;

        /// Parameter values that do not give a usable model.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum ParamError {
            /// A parameter, base or derived, is not a finite number.
            NonFinite {
                /// The parameter's name.
                name: &'static str,
            },
            /// A mass or moment of inertia is not positive.
            NonPositiveInertia {
                /// The coordinate whose inertia it is.
                coordinate: &'static str,
            },
            /// An anti-roll bar's track width is zero.
            ZeroTrackWidth {
                /// The anti-roll bar.
                element: &'static str,
            },
            /// An element's stiffness or damping is not finite.
            NonFiniteCoefficient {
                /// The element.
                element: &'static str,
            },
            /// The mass matrix is singular or not positive definite (to working precision).
            SingularMass,
            /// A matrix entry overflowed to a non-finite number.
            NonFiniteMatrix,
            /// The sample time is not a finite positive number of seconds.
            InvalidSampleTime,
            /// The discretisation overflowed to non-finite numbers.
            NonFiniteDiscretisation,
        }

        #[automatically_derived]
        impl ::core::fmt::Display for ParamError {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                match self {
                    ParamError::NonFinite { name } => {
                        ::core::write!(f, "parameter `{}` is not a finite number", name)
                    }
                    ParamError::NonPositiveInertia { coordinate } => ::core::write!(
                        f,
                        "the mass or moment of inertia of `{}` is not positive",
                        coordinate
                    ),
                    ParamError::ZeroTrackWidth { element } => {
                        ::core::write!(f, "anti-roll bar `{}` has a zero track width", element)
                    }
                    ParamError::NonFiniteCoefficient { element } => ::core::write!(
                        f,
                        "element `{}` has a non-finite stiffness or damping",
                        element
                    ),
                    ParamError::SingularMass => {
                        f.write_str("the mass matrix is singular or not positive definite")
                    }
                    ParamError::NonFiniteMatrix => {
                        f.write_str("a matrix entry is not finite at these parameter values")
                    }
                    ParamError::InvalidSampleTime => {
                        f.write_str("the sample time is not a finite positive number")
                    }
                    ParamError::NonFiniteDiscretisation => {
                        f.write_str("the discretisation is not finite at this sample time")
                    }
                }
            }
        }
    }
}

/// A column-major constant array literal of a numeric matrix.
fn const_matrix(m: &DMatrix<f64>, p: Prec) -> TokenStream {
    let cols = (0..m.ncols()).map(|j| {
        let col = (0..m.nrows()).map(|i| p.lit(m[(i, j)]));
        quote!([#(#col),*])
    });
    quote!([#(#cols),*])
}

/// Methods of the emitted `Params` that derived parameters must not shadow.
const RESERVED_METHODS: &[&str] = &[
    "validate",
    "mass_matrix",
    "damping_matrix",
    "stiffness_matrix",
    "road_matrix",
    "road_rate_matrix",
    "actuator_matrix",
    "default",
    "clone",
    "eq",
    "ne",
    "fmt",
];

/// One precision's copy of the numeric code.
fn precision(
    plan: &Plan,
    p: Prec,
    phi: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
) -> Result<TokenStream, Error> {
    let real = p.name();
    let m = plan.model;
    let d = plan.d;
    let n = plan.n;
    let dt = p.lit(m.sample_time);
    let dt_doc = doc(&format!(
        "Default sample time of the discrete model, s ({}, from the model file or 1 ms).",
        m.sample_time
    ));

    // Params.
    let mut fields = TokenStream::new();
    let mut defaults = TokenStream::new();
    let mut derived = TokenStream::new();
    let mut validate_checks = TokenStream::new();
    for (i, prm) in m.params.iter().enumerate() {
        let id = &plan.pid[i];
        let name = &prm.name;
        let meaning = if prm.doc.trim().is_empty() {
            format!("Parameter `{name}`")
        } else {
            escape_doc(prm.doc.trim().trim_end_matches('.'))
        };
        match &prm.kind {
            ParamKind::Base { default } => {
                let fdoc = docs(&format!(
                    "{meaning}, {} (default {default}).",
                    if prm.unit.is_empty() { "1" } else { &prm.unit }
                ));
                fields.extend(quote!(#fdoc pub #id: Real,));
                let v = p.lit(*default);
                defaults.extend(quote!(#id: #v,));
            }
            ParamKind::Derived { expr } => {
                if RESERVED_METHODS.contains(&name.as_str()) {
                    return Err(Error::Name(format!(
                        "{name}` (a derived parameter's method would clash with `Params::{name}`; rename it)`"
                    )));
                }
                let mut used = BTreeSet::new();
                Plan::pexpr_params(expr, &mut used);
                let bind = plan.bind(&used, quote!(self), p);
                let e = plan.pexpr_top(expr, p);
                let ddoc = docs(&format!(
                    "{meaning}, {}: derived, `{name} = {}`.",
                    if prm.unit.is_empty() { "1" } else { &prm.unit },
                    expr.show(&m.param_names())
                ));
                derived.extend(quote! {
                    #ddoc
                    #[must_use]
                    pub fn #id(&self) -> Real {
                        #bind
                        #e
                    }
                });
            }
        }
        validate_checks.extend(quote! {
            if !#id.is_finite() {
                return ::core::result::Result::Err(ParamError::NonFinite { name: #name });
            }
        });
    }
    let mut seen = BTreeSet::new();
    // Parameters themselves are checked finite above.
    let mut seen_coef: BTreeSet<String> = plan.pid.iter().map(|i| i.to_string()).collect();
    for c in &m.coords {
        let e = plan.pexpr_top(&c.inertia, p);
        let cname = &c.name;
        if !seen.insert(e.to_string()) {
            continue;
        }
        validate_checks.extend(quote! {
            if !positive(#e) {
                return ::core::result::Result::Err(ParamError::NonPositiveInertia { coordinate: #cname });
            }
        });
    }
    for el in &m.elements {
        let ename = &el.name;
        if let Some(t) = &el.track {
            let e = plan.pexpr_top(t, p);
            let track = plan.names().fresh("track");
            validate_checks.extend(quote! {
                let #track = #e;
                if #track == 0.0 || !#track.is_finite() {
                    return ::core::result::Result::Err(ParamError::ZeroTrackWidth { element: #ename });
                }
            });
        }
        for k in [&el.stiffness, &el.damping].into_iter().flatten() {
            let e = plan.pexpr_atom(k, p);
            if !seen_coef.insert(e.to_string()) {
                continue;
            }
            validate_checks.extend(quote! {
                if !#e.is_finite() {
                    return ::core::result::Result::Err(ParamError::NonFiniteCoefficient { element: #ename });
                }
            });
        }
    }
    let base_ids: Vec<&Ident> = m
        .params
        .iter()
        .zip(&plan.pid)
        .filter(|(q, _)| matches!(q.kind, ParamKind::Base { .. }))
        .map(|(_, id)| id)
        .collect();
    let all: BTreeSet<usize> = (0..m.params.len()).collect();
    let bind_all = plan.bind(&all, quote!(self), p);

    // Matrices of Params.
    let mat_fn =
        |fname: &str, what: &str, dims: (usize, usize), get: &dyn Fn(usize, usize) -> Expr| {
            let (rows, cols) = dims;
            let rows_t = if rows == n {
                quote!(DOF)
            } else {
                quote!(#rows)
            };
            let cols_t = match fname {
                "road_matrix" | "road_rate_matrix" => quote!(ROADS),
                "actuator_matrix" => quote!(ACTUATORS),
                _ => quote!(DOF),
            };
            let _ = cols;
            let fname = format_ident!("{}", fname);
            let out = plan.names().fresh("out");
            let mut used = BTreeSet::new();
            let mut sets = TokenStream::new();
            let mut any = false;
            for j in 0..cols {
                for i in 0..rows {
                    let e = get(i, j);
                    if e.is_zero() {
                        continue;
                    }
                    any = true;
                    used.extend(e.params());
                    let v = plan.expr(&e, p, None);
                    sets.extend(quote!(#out[#j][#i] = #v;));
                }
            }
            let bind = plan.bind(&used, quote!(self), p);
            let fdoc = docs(what);
            let body = if any {
                quote! {
                    #bind
                    let mut #out = [[0.0; #rows_t]; #cols_t];
                    #sets
                    #out
                }
            } else {
                quote!([[0.0; #rows_t]; #cols_t])
            };
            quote! {
                #fdoc
                #[must_use]
                pub fn #fname(&self) -> [[Real; #rows_t]; #cols_t] {
                    #body
                }
            }
        };
    let nr = plan.nr;
    let na = plan.na;
    let mass = mat_fn(
        "mass_matrix",
        "The mass matrix `M` (kg, kg*m^2), column-major: entry (row `i`, column `j`) is `m[j][i]`.",
        (n, n),
        &|i, j| d.m.get(i, j).clone(),
    );
    let damping = mat_fn(
        "damping_matrix",
        "The damping matrix `C` (N*s/m and the like), column-major.",
        (n, n),
        &|i, j| d.c.get(i, j).clone(),
    );
    let stiffness = mat_fn(
        "stiffness_matrix",
        "The stiffness matrix `K` (N/m and the like), column-major.",
        (n, n),
        &|i, j| d.k.get(i, j).clone(),
    );
    let road = mat_fn(
        "road_matrix",
        "The road displacement input matrix `F` (`DOF` x `ROADS`), column-major: `M q'' + C q' + K q = F y + G y' + E f`.",
        (n, nr),
        &|i, j| d.f.get(i, j).clone(),
    );
    let road_rate = mat_fn(
        "road_rate_matrix",
        "The road velocity input matrix `G` over every road (`DOF` x `ROADS`), column-major.",
        (n, nr),
        &|i, j| d.g.get(i, j).clone(),
    );
    let actuator = mat_fn(
        "actuator_matrix",
        "The actuator force input matrix `E` (`DOF` x `ACTUATORS`), column-major.",
        (n, na),
        &|i, j| d.e.get(i, j).clone(),
    );

    // Model::new: shared monomials, lower block X, C, D. The body is emitted first, with a
    // recorder; the bindings and shared monomials it needs are put in front of it.
    let rec = Rec {
        shared: RefCell::new(BTreeMap::new()),
        used: RefCell::new(BTreeSet::new()),
        names: RefCell::new(plan.names()),
    };
    let arg = rec.fresh("params");
    let mut new_body = TokenStream::new();
    // Mass matrix and the lower block.
    let mut xid: BTreeMap<(usize, usize), Ident> = BTreeMap::new();
    let mut helpers = TokenStream::new();
    if plan.diagonal {
        let mut inv = Vec::new();
        let mut masses = Vec::new();
        for i in 0..n {
            let mid = rec.fresh(&format!("mass_{}", d.coords[i]));
            let iid = rec.fresh(&format!("inv_mass_{}", d.coords[i]));
            let e = plan.expr(d.m.get(i, i), p, Some(&rec));
            let one = p.lit(1.0);
            new_body.extend(quote!(let #mid = #e; let #iid = #one / #mid;));
            masses.push(mid);
            inv.push(iid);
        }
        let tiny = p.lit(1e-14);
        let (all, lo, hi, v) = (
            rec.fresh("masses"),
            rec.fresh("min_mass"),
            rec.fresh("max_mass"),
            rec.fresh("mass"),
        );
        if n > 0 {
            new_body.extend(quote! {
                // A positive but numerically singular mass matrix is refused, like the
                // runtime path does.
                let #all = [#(#masses),*];
                let mut #lo = Real::INFINITY;
                let mut #hi: Real = 0.0;
                for &#v in &#all {
                    if #v < #lo {
                        #lo = #v;
                    }
                    if #v > #hi {
                        #hi = #v;
                    }
                }
                if !(positive(#lo) && #lo > #hi * #tiny) {
                    return ::core::result::Result::Err(ParamError::SingularMass);
                }
            });
        }
        for &(i, j) in &plan.xnz {
            let id = rec.fresh(&format!("x_{i}_{j}"));
            let e = plan.expr(&plan.rhs[j][i], p, Some(&rec));
            let iv = &inv[i];
            let v = match plan.rhs[j][i].as_constant() {
                Some(c) if c == Rational::ONE => quote!(#iv),
                Some(c) if c == Rational::int(-1) => quote!(-#iv),
                _ => {
                    let e = paren_if_sum(&plan.rhs[j][i], e);
                    quote!(#e * #iv)
                }
            };
            new_body.extend(quote!(let #id = #v;));
            xid.insert((i, j), id);
        }
    } else {
        let nx = plan.nx;
        let (mass, rhs) = (rec.fresh("mass"), rec.fresh("rhs"));
        let mut sets = TokenStream::new();
        for j in 0..n {
            for i in 0..n {
                let e = d.m.get(i, j);
                if !e.is_zero() {
                    let v = plan.expr(e, p, Some(&rec));
                    sets.extend(quote!(#mass[#j][#i] = #v;));
                }
            }
        }
        for (j, col) in plan.rhs.iter().enumerate() {
            for (i, e) in col.iter().enumerate() {
                if !e.is_zero() {
                    let v = plan.expr(e, p, Some(&rec));
                    sets.extend(quote!(#rhs[#j][#i] = #v;));
                }
            }
        }
        new_body.extend(quote! {
            let mut #mass = [[0.0; DOF]; DOF];
            let mut #rhs = [[0.0; DOF]; #nx];
            #sets
            if !cholesky_solve(&mut #mass, &mut #rhs) {
                return ::core::result::Result::Err(ParamError::SingularMass);
            }
        });
        for &(i, j) in &plan.xnz {
            let id = rec.fresh(&format!("x_{i}_{j}"));
            new_body.extend(quote!(let #id = #rhs[#j][#i];));
            xid.insert((i, j), id);
        }
        helpers.extend(cholesky_helper());
    }
    // Outputs. An entry that is an exact constant (a travel `x - x1`, say) is written into
    // the step itself; the others become coefficients.
    let mut cids = Vec::new();
    let mut dids = Vec::new();
    let mut cconst: Vec<Option<Rational>> = Vec::new();
    let mut dconst: Vec<Option<Rational>> = Vec::new();
    for (list, is_c, ids, consts) in [
        (&plan.cnz, true, &mut cids, &mut cconst),
        (&plan.dnz, false, &mut dids, &mut dconst),
    ] {
        for &(o, j) in list {
            let row = &d.out_rows[o];
            let direct = if is_c {
                if j < n {
                    row.q[j].clone()
                } else {
                    row.qd[j - n].clone()
                }
            } else {
                direct_d(d, row, j)
            };
            let xj = if is_c { j } else { 2 * n + j };
            let via: Vec<(&Expr, &Ident)> = (0..n)
                .filter(|&i| !row.qdd[i].is_zero())
                .filter_map(|i| xid.get(&(i, xj)).map(|x| (&row.qdd[i], x)))
                .collect();
            if via.is_empty() {
                if let Some(c) = direct.as_constant() {
                    consts.push(Some(c));
                    continue;
                }
            }
            consts.push(None);
            let mut terms = Vec::new();
            if !direct.is_zero() {
                terms.push(plan.expr(&direct, p, Some(&rec)));
            }
            for (w, x) in via {
                let term = match w.as_constant() {
                    Some(c) if c == Rational::ONE => quote!(#x),
                    Some(c) if c == Rational::int(-1) => quote!(-#x),
                    _ => {
                        let we = paren_if_sum(w, plan.expr(w, p, Some(&rec)));
                        quote!(#we * #x)
                    }
                };
                terms.push(term);
            }
            let id = rec.fresh(&format!("{}_{o}_{j}", if is_c { "c" } else { "d" }));
            new_body.extend(quote!(let #id = #(#terms)+*;));
            ids.push(id);
        }
    }
    let na_coef = plan.xnz.iter().filter(|(_, j)| *j < 2 * n).count();
    let nb_coef = plan.xnz.len() - na_coef;
    let a_ids: Vec<&Ident> = plan
        .xnz
        .iter()
        .filter(|(_, j)| *j < 2 * n)
        .map(|k| &xid[k])
        .collect();
    let b_ids: Vec<&Ident> = plan
        .xnz
        .iter()
        .filter(|(_, j)| *j >= 2 * n)
        .map(|k| &xid[k])
        .collect();
    let (nc_coef, nd_coef) = (cids.len(), dids.len());
    let a_doc = doc(&format!(
        "Non-zero entries of rows `DOF..STATES` of `A`, row by row: {}.",
        pairs(
            plan.xnz
                .iter()
                .filter(|(_, j)| *j < 2 * n)
                .map(|&(i, j)| (n + i, j))
        )
    ));
    let b_doc = doc(&format!(
        "Non-zero entries of rows `DOF..STATES` of `B`, row by row: {}.",
        pairs(
            plan.xnz
                .iter()
                .filter(|(_, j)| *j >= 2 * n)
                .map(|&(i, j)| (n + i, j - 2 * n))
        )
    ));
    let c_doc = doc(&format!(
        "Non-zero entries of the output matrix `C` that depend on the parameters, row by row: {}.",
        pairs(
            plan.cnz
                .iter()
                .zip(&cconst)
                .filter(|(_, c)| c.is_none())
                .map(|(k, _)| *k)
        )
    ));
    let d_doc = doc(&format!(
        "Non-zero entries of the feed-through matrix `D` that depend on the parameters, row by row: {}.",
        pairs(
            plan.dnz
                .iter()
                .zip(&dconst)
                .filter(|(_, c)| c.is_none())
                .map(|(k, _)| *k)
        )
    ));
    let (va, vb, vc, vd) = (
        rec.fresh("a"),
        rec.fresh("b"),
        rec.fresh("c"),
        rec.fresh("d"),
    );
    let fields_init: Vec<TokenStream> = [("a", &va), ("b", &vb), ("c", &vc), ("d", &vd)]
        .into_iter()
        .map(|(f, v)| {
            let f = format_ident!("{}", f);
            if f == *v {
                quote!(#f)
            } else {
                quote!(#f: #v)
            }
        })
        .collect();
    new_body.extend(quote! {
        let #va = [#(#a_ids),*];
        let #vb = [#(#b_ids),*];
        let #vc = [#(#cids),*];
        let #vd = [#(#dids),*];
        if !(all_finite(&#va) && all_finite(&#vb) && all_finite(&#vc) && all_finite(&#vd)) {
            return ::core::result::Result::Err(ParamError::NonFiniteMatrix);
        }
        ::core::result::Result::Ok(Model { params: *#arg, #(#fields_init),* })
    });
    let new_body = {
        let bind = plan.bind(&rec.used.borrow(), quote!(#arg), p);
        let lets = rec.lets(plan, p);
        quote!(#bind #lets #new_body)
    };

    // Straight-line derivative.
    let ns = 2 * n;
    let mut rows: Vec<Vec<TokenStream>> = vec![Vec::new(); n];
    let mut ka = 0usize;
    let mut kb = 0usize;
    for &(i, j) in &plan.xnz {
        if j < 2 * n {
            rows[i].push(quote!(a[#ka] * x[#j]));
            ka += 1;
        } else {
            let uj = j - 2 * n;
            rows[i].push(quote!(b[#kb] * u[#uj]));
            kb += 1;
        }
    }
    let top = (0..n).map(|i| {
        let k = n + i;
        quote!(x[#k])
    });
    let zero = p.lit(0.0);
    let bottom = rows.iter().map(|r| {
        if r.is_empty() {
            zero.clone()
        } else {
            quote!(#(#r)+*)
        }
    });
    // Output rows: (negative?, term) pairs so that constants read `x[0] - x[3]`.
    let mut orows: Vec<Vec<(bool, TokenStream)>> = vec![Vec::new(); d.outputs.len()];
    let (mut x_used, mut u_used) = (false, false);
    for (list, consts, coef, var) in [
        (&plan.cnz, &cconst, quote!(c), quote!(x)),
        (&plan.dnz, &dconst, quote!(d), quote!(u)),
    ] {
        let mut k = 0usize;
        for (&(o, j), c) in list.iter().zip(consts) {
            let is_x = var.to_string() == "x";
            if is_x {
                x_used = true;
            } else {
                u_used = true;
            }
            let t = match c {
                None => {
                    let t = (false, quote!(#coef[#k] * #var[#j]));
                    k += 1;
                    t
                }
                Some(c) if *c == Rational::ONE => (false, quote!(#var[#j])),
                Some(c) if *c == Rational::int(-1) => (true, quote!(#var[#j])),
                Some(c) => {
                    let l = p.lit(c.abs().to_f64());
                    (c.numer() < 0, quote!(#l * #var[#j]))
                }
            };
            orows[o].push(t);
        }
    }
    let ovals = orows.iter().map(|r| {
        let mut out = TokenStream::new();
        for (k, (neg, t)) in r.iter().enumerate() {
            out.extend(match (k, neg) {
                (0, false) => quote!(#t),
                (0, true) => quote!(-#t),
                (_, false) => quote!(+ #t),
                (_, true) => quote!(- #t),
            });
        }
        if out.is_empty() {
            zero.clone()
        } else {
            out
        }
    });
    let uses_a = na_coef > 0;
    let uses_b = nb_coef > 0;
    let bind_a = if uses_a {
        quote!(let a = &self.a;)
    } else {
        quote!()
    };
    let bind_b = if uses_b {
        quote!(let b = &self.b;)
    } else {
        quote!()
    };
    let uses_u = uses_b;
    let u_arg = if uses_u { quote!(u) } else { quote!(_u) };
    let bind_c = if nc_coef > 0 {
        quote!(let c = &self.c;)
    } else {
        quote!()
    };
    let bind_d = if nd_coef > 0 {
        quote!(let d = &self.d;)
    } else {
        quote!()
    };
    let (ox, ou) = (
        if x_used { quote!(x) } else { quote!(_x) },
        if u_used { quote!(u) } else { quote!(_u) },
    );

    // Dense A, B, C, D.
    let mut a_sets = TokenStream::new();
    for i in 0..n {
        let col = n + i;
        let one = p.lit(1.0);
        a_sets.extend(quote!(m[#col][#i] = #one;));
    }
    let (mut kb2, mut ka2) = (0usize, 0usize);
    let mut b_sets = TokenStream::new();
    for &(i, j) in &plan.xnz {
        let row = n + i;
        if j < 2 * n {
            a_sets.extend(quote!(m[#j][#row] = self.a[#ka2];));
            ka2 += 1;
        } else {
            let uj = j - 2 * n;
            b_sets.extend(quote!(m[#uj][#row] = self.b[#kb2];));
            kb2 += 1;
        }
    }
    let mut c_sets = TokenStream::new();
    let mut d_sets = TokenStream::new();
    for (list, consts, coef, sets) in [
        (&plan.cnz, &cconst, quote!(c), &mut c_sets),
        (&plan.dnz, &dconst, quote!(d), &mut d_sets),
    ] {
        let mut k = 0usize;
        for (&(o, j), c) in list.iter().zip(consts) {
            let v = match c {
                None => {
                    let v = quote!(self.#coef[#k]);
                    k += 1;
                    v
                }
                Some(c) => p.lit(c.to_f64()),
            };
            sets.extend(quote!(m[#j][#o] = #v;));
        }
    }
    let dense = |sets: TokenStream, rows: TokenStream, cols: TokenStream| {
        if sets.is_empty() {
            quote!([[0.0; #rows]; #cols])
        } else {
            quote! {
                let mut m = [[0.0; #rows]; #cols];
                #sets
                m
            }
        }
    };
    let a_dense = dense(a_sets, quote!(STATES), quote!(STATES));
    let b_dense = dense(b_sets, quote!(STATES), quote!(INPUTS));
    let c_dense = dense(c_sets, quote!(OUTPUTS), quote!(STATES));
    let d_dense = dense(d_sets, quote!(OUTPUTS), quote!(INPUTS));

    let phi_c = const_matrix(phi, p);
    let gamma_c = const_matrix(gamma, p);
    let helpers_common = numeric_helpers();
    let _ = ns;
    let file = file_name(m);
    let model_doc = docs(&format!(
        "The `{}` model at one set of parameter values, ready to step.\n\n`Model::new` does all parameter-only work once (inverse masses, products of parameters, `M^-1 K`, `M^-1 C`, `M^-1 F`, the output rows); the steps then read only the non-zero coefficients. Built from `{file}`.",
        m.name
    ));
    let params_doc = docs(&format!(
        "The base parameters of `{}`, SI units. `Params::DEFAULT` holds the values of `{file}`; change fields with struct update syntax, `Params {{ .., ..Params::DEFAULT }}`.",
        m.name
    ));
    let validate_doc = docs("Checks the values before any number is produced: every parameter (base and derived) finite, every mass and moment of inertia positive, every anti-roll bar track width non-zero, every stiffness and damping finite.\n\n# Errors\nThe first violation found, as a `ParamError`.");
    Ok(quote! {
        use super::{ParamError, ACTUATORS, DOF, INPUTS, OUTPUTS, PARAMETERS, ROADS, STATES};

        /// The scalar type of this module.
        pub type Real = #real;
        /// A state vector `x = [q; q']` (m, rad, m/s, rad/s), ordered like `STATE_NAMES`.
        pub type State = [Real; STATES];
        /// An input vector `u`, ordered like `INPUT_NAMES`: road displacements (m), road velocities (m/s), actuator forces (N).
        pub type Input = [Real; INPUTS];
        /// An output vector `y`, ordered like `OUTPUT_NAMES`.
        pub type Output = [Real; OUTPUTS];

        #dt_doc
        pub const SAMPLE_TIME: Real = #dt;

        #params_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(non_snake_case)]
        pub struct Params {
            #fields
        }

        #[allow(non_snake_case)]
        impl Params {
            /// The values of the model file.
            pub const DEFAULT: Params = Params { #defaults };

            /// The parameters from their values in the order of `PARAMETER_NAMES`.
            #[must_use]
            pub const fn from_array(values: [Real; PARAMETERS]) -> Params {
                let [#(#base_ids),*] = values;
                Params { #(#base_ids),* }
            }

            /// The values in the order of `PARAMETER_NAMES`.
            #[must_use]
            pub const fn to_array(&self) -> [Real; PARAMETERS] {
                [#(self.#base_ids),*]
            }

            #validate_doc
            pub fn validate(&self) -> ::core::result::Result<(), ParamError> {
                #bind_all
                #validate_checks
                ::core::result::Result::Ok(())
            }

            #derived
            #mass
            #damping
            #stiffness
            #road
            #road_rate
            #actuator
        }

        #[automatically_derived]
        impl ::core::default::Default for Params {
            fn default() -> Params {
                Params::DEFAULT
            }
        }

        #model_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Model {
            params: Params,
            #a_doc
            a: [Real; #na_coef],
            #b_doc
            b: [Real; #nb_coef],
            #c_doc
            c: [Real; #nc_coef],
            #d_doc
            d: [Real; #nd_coef],
        }

        #[allow(non_snake_case)]
        impl Model {
            /// Validates the parameters and does all parameter-only work.
            ///
            /// # Errors
            /// Invalid parameters (see `Params::validate`), a singular mass matrix, or a
            /// matrix entry that overflows.
            pub fn new(#arg: &Params) -> ::core::result::Result<Model, ParamError> {
                #arg.validate()?;
                #new_body
            }

            /// The parameters this model was built from.
            #[must_use]
            pub fn params(&self) -> &Params {
                &self.params
            }

            /// The state derivative `x' = A x + B u`, straight-line over the non-zero entries.
            #[inline]
            #[must_use]
            pub fn derivative(&self, x: &State, #u_arg: &Input) -> State {
                #bind_a
                #bind_b
                [#(#top,)* #(#bottom),*]
            }

            /// The outputs `y = C x + D u`.
            #[inline]
            #[must_use]
            pub fn outputs(&self, #ox: &State, #ou: &Input) -> Output {
                #bind_c
                #bind_d
                [#(#ovals),*]
            }

            /// One classical Runge-Kutta (RK4) step of length `dt` (s), the input held over the step.
            #[inline]
            #[must_use]
            pub fn rk4_step(&self, x: &State, u: &Input, dt: Real) -> State {
                let h = 0.5 * dt;
                let k1 = self.derivative(x, u);
                let k2 = self.derivative(&add_scaled(x, h, &k1), u);
                let k3 = self.derivative(&add_scaled(x, h, &k2), u);
                let k4 = self.derivative(&add_scaled(x, dt, &k3), u);
                let w = dt / 6.0;
                let mut out = *x;
                for ((((o, a), b), c), d) in out.iter_mut().zip(&k1).zip(&k2).zip(&k3).zip(&k4) {
                    *o += w * (a + 2.0 * (b + c) + d);
                }
                out
            }

            /// The state matrix `A` (`STATES` x `STATES`), dense, column-major.
            #[must_use]
            pub fn state_matrix(&self) -> [[Real; STATES]; STATES] {
                #a_dense
            }

            /// The input matrix `B` (`STATES` x `INPUTS`), dense, column-major.
            #[must_use]
            pub fn input_matrix(&self) -> [[Real; STATES]; INPUTS] {
                #b_dense
            }

            /// The output matrix `C` (`OUTPUTS` x `STATES`), dense, column-major.
            #[must_use]
            pub fn output_matrix(&self) -> [[Real; OUTPUTS]; STATES] {
                #c_dense
            }

            /// The feed-through matrix `D` (`OUTPUTS` x `INPUTS`), dense, column-major.
            #[must_use]
            pub fn feedthrough_matrix(&self) -> [[Real; OUTPUTS]; INPUTS] {
                #d_dense
            }

            /// The exact zero-order-hold discretisation at sample time `dt` (s):
            /// `Phi = e^(A dt)`, `Gamma = int_0^dt e^(A s) ds B`, from the exponential of
            /// the augmented matrix `[[A, B], [0, 0]] dt` by scaling and squaring with a
            /// (6, 6) Padé approximant, on fixed-size arrays.
            ///
            /// # Errors
            /// `InvalidSampleTime` unless `dt` is finite and positive;
            /// `NonFiniteDiscretisation` if the result overflows.
            pub fn discretize(&self, dt: Real) -> ::core::result::Result<Discrete, ParamError> {
                if !positive(dt) {
                    return ::core::result::Result::Err(ParamError::InvalidSampleTime);
                }
                let a = self.state_matrix();
                let b = self.input_matrix();
                let mut aug = [[0.0; AUG]; AUG];
                for (dst, src) in aug.iter_mut().zip(a.iter().chain(b.iter())) {
                    for (x, y) in dst.iter_mut().zip(src) {
                        *x = y * dt;
                    }
                }
                let e = expm(&aug).ok_or(ParamError::NonFiniteDiscretisation)?;
                let mut phi = [[0.0; STATES]; STATES];
                let mut gamma = [[0.0; STATES]; INPUTS];
                for (dst, src) in phi.iter_mut().chain(gamma.iter_mut()).zip(&e) {
                    for (x, y) in dst.iter_mut().zip(src) {
                        *x = *y;
                    }
                }
                ::core::result::Result::Ok(Discrete { phi, gamma, dt })
            }
        }

        /// A discrete-time model `x[k+1] = Phi x[k] + Gamma u[k]` (zero-order hold).
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Discrete {
            /// `Phi = e^(A dt)`, column-major.
            pub phi: [[Real; STATES]; STATES],
            /// `Gamma`, column-major.
            pub gamma: [[Real; STATES]; INPUTS],
            /// The sample time, s.
            pub dt: Real,
        }

        impl Discrete {
            /// One step `x' = Phi x + Gamma u`, dense, as column `axpy`s.
            #[inline]
            #[must_use]
            pub fn step(&self, x: &State, u: &Input) -> State {
                let mut out = [0.0; STATES];
                for (col, xj) in self.phi.iter().zip(x) {
                    for (o, a) in out.iter_mut().zip(col) {
                        *o += a * xj;
                    }
                }
                for (col, uj) in self.gamma.iter().zip(u) {
                    for (o, g) in out.iter_mut().zip(col) {
                        *o += g * uj;
                    }
                }
                out
            }
        }

        /// `Phi` of the default parameters at `SAMPLE_TIME`, computed at build time.
        pub const PHI: [[Real; STATES]; STATES] = #phi_c;
        /// `Gamma` of the default parameters at `SAMPLE_TIME`, computed at build time.
        pub const GAMMA: [[Real; STATES]; INPUTS] = #gamma_c;
        /// The discrete model of the default parameters at `SAMPLE_TIME`.
        pub const DISCRETE: Discrete = Discrete { phi: PHI, gamma: GAMMA, dt: SAMPLE_TIME };

        const AUG: usize = STATES + INPUTS;

        #helpers_common
        #helpers
    })
}

fn pairs(it: impl Iterator<Item = (usize, usize)>) -> String {
    let v: Vec<String> = it.map(|(i, j)| format!("({i}, {j})")).collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

/// Helpers every precision module carries: checks, vector and matrix operations, `expm`.
fn numeric_helpers() -> TokenStream {
    quote! {
        /// Whether `x` is finite and positive.
        fn positive(x: Real) -> bool {
            x.is_finite() && x > 0.0
        }

        fn all_finite(v: &[Real]) -> bool {
            v.iter().all(|x| x.is_finite())
        }

        fn abs(x: Real) -> Real {
            if x < 0.0 { -x } else { x }
        }

        /// `x + h k`.
        #[inline]
        fn add_scaled(x: &State, h: Real, k: &State) -> State {
            let mut out = *x;
            for (o, k) in out.iter_mut().zip(k) {
                *o += h * k;
            }
            out
        }

        /// `a b` for column-major square matrices.
        fn mat_mul<const N: usize>(a: &[[Real; N]; N], b: &[[Real; N]; N]) -> [[Real; N]; N] {
            let mut c = [[0.0; N]; N];
            for (cc, bc) in c.iter_mut().zip(b) {
                for (ac, bkj) in a.iter().zip(bc) {
                    for (cij, aik) in cc.iter_mut().zip(ac) {
                        *cij += aik * bkj;
                    }
                }
            }
            c
        }

        /// `x + w y`, element-wise.
        fn mat_add_scaled<const N: usize>(x: &mut [[Real; N]; N], w: Real, y: &[[Real; N]; N]) {
            for (xc, yc) in x.iter_mut().zip(y) {
                for (a, b) in xc.iter_mut().zip(yc) {
                    *a += w * b;
                }
            }
        }

        /// Adds `w` to the diagonal.
        fn add_identity<const N: usize>(x: &mut [[Real; N]; N], w: Real) {
            for (j, col) in x.iter_mut().enumerate() {
                if let ::core::option::Option::Some(v) = col.get_mut(j) {
                    *v += w;
                }
            }
        }

        /// Solves `q r = p` in place (`p` becomes `r`) by Gaussian elimination without
        /// pivoting. Called only with `q` = the Padé denominator of a matrix of 1-norm at
        /// most 1/2, for which `|| q - I ||_1 < 0.29`: `q` is strictly column diagonally
        /// dominant, so elimination without pivoting is stable and every pivot is non-zero.
        #[allow(clippy::needless_range_loop)]
        fn solve_in_place<const N: usize>(q: &mut [[Real; N]; N], p: &mut [[Real; N]; N]) {
            for k in 0..N {
                let inv = 1.0 / q[k][k];
                for i in (k + 1)..N {
                    let f = q[k][i] * inv;
                    for j in k..N {
                        q[j][i] -= f * q[j][k];
                    }
                    for j in 0..N {
                        p[j][i] -= f * p[j][k];
                    }
                }
            }
            for k in (0..N).rev() {
                let inv = 1.0 / q[k][k];
                for j in 0..N {
                    p[j][k] *= inv;
                }
                for i in 0..k {
                    let f = q[k][i];
                    for j in 0..N {
                        p[j][i] -= f * p[j][k];
                    }
                }
            }
        }

        /// The matrix exponential by scaling and squaring with the (6, 6) Padé approximant
        /// (truncation error below 1e-17 relative once the 1-norm is at most 1/2). `None`
        /// when an entry is not finite.
        fn expm<const N: usize>(a: &[[Real; N]; N]) -> ::core::option::Option<[[Real; N]; N]> {
            let mut norm: Real = 0.0;
            for col in a {
                let mut s: Real = 0.0;
                for &v in col {
                    if !v.is_finite() {
                        return ::core::option::Option::None;
                    }
                    s += abs(v);
                }
                if s > norm {
                    norm = s;
                }
            }
            if !norm.is_finite() {
                return ::core::option::Option::None;
            }
            let mut squarings = 0u32;
            let mut scale: Real = 1.0;
            while norm * scale > 0.5 {
                scale *= 0.5;
                squarings += 1;
            }
            let mut x = *a;
            for col in x.iter_mut() {
                for v in col.iter_mut() {
                    *v *= scale;
                }
            }
            let x2 = mat_mul(&x, &x);
            let x4 = mat_mul(&x2, &x2);
            let x6 = mat_mul(&x4, &x2);
            // Padé (6, 6) coefficients: (12 - k)! 6! / (12! k! (6 - k)!).
            let c = [
                1.0,
                0.5,
                5.0 / 44.0,
                1.0 / 66.0,
                1.0 / 792.0,
                1.0 / 15840.0,
                1.0 / 665280.0,
            ];
            let mut odd = [[0.0; N]; N];
            add_identity(&mut odd, c[1]);
            mat_add_scaled(&mut odd, c[3], &x2);
            mat_add_scaled(&mut odd, c[5], &x4);
            let u = mat_mul(&x, &odd);
            let mut v = [[0.0; N]; N];
            add_identity(&mut v, c[0]);
            mat_add_scaled(&mut v, c[2], &x2);
            mat_add_scaled(&mut v, c[4], &x4);
            mat_add_scaled(&mut v, c[6], &x6);
            let mut num = v;
            mat_add_scaled(&mut num, 1.0, &u);
            let mut den = v;
            mat_add_scaled(&mut den, -1.0, &u);
            solve_in_place(&mut den, &mut num);
            let mut r = num;
            for _ in 0..squarings {
                r = mat_mul(&r, &r);
            }
            if r.iter().all(|col| all_finite(col)) {
                ::core::option::Option::Some(r)
            } else {
                ::core::option::Option::None
            }
        }
    }
}

/// The fixed-size Cholesky solve emitted for models whose mass matrix is not diagonal.
fn cholesky_helper() -> TokenStream {
    quote! {
        /// Solves `m x = rhs` in place by a Cholesky factorisation `m = L L^T` (`m` is
        /// overwritten by `L` in its lower triangle). `false` when `m` is not positive
        /// definite to working precision (the same relative test as the runtime path).
        #[allow(clippy::needless_range_loop)]
        fn cholesky_solve<const N: usize, const K: usize>(
            m: &mut [[Real; N]; N],
            rhs: &mut [[Real; N]; K],
        ) -> bool {
            let mut diag_max: Real = 0.0;
            for j in 0..N {
                if abs(m[j][j]) > diag_max {
                    diag_max = abs(m[j][j]);
                }
            }
            for j in 0..N {
                let mut s = m[j][j];
                for k in 0..j {
                    s -= m[k][j] * m[k][j];
                }
                if !(positive(s) && s > diag_max * 1e-14) {
                    return false;
                }
                let l = sqrt(s);
                m[j][j] = l;
                for i in (j + 1)..N {
                    let mut t = m[j][i];
                    for k in 0..j {
                        t -= m[k][i] * m[k][j];
                    }
                    m[j][i] = t / l;
                }
            }
            for c in 0..K {
                for i in 0..N {
                    let mut t = rhs[c][i];
                    for k in 0..i {
                        t -= m[k][i] * rhs[c][k];
                    }
                    rhs[c][i] = t / m[i][i];
                }
                for i in (0..N).rev() {
                    let mut t = rhs[c][i];
                    for k in (i + 1)..N {
                        t -= m[i][k] * rhs[c][k];
                    }
                    rhs[c][i] = t / m[i][i];
                }
            }
            true
        }

        /// The square root of a positive finite number by Newton's iteration (`core` has
        /// no `sqrt` without `std`); exact to the last bit or one below.
        fn sqrt(s: Real) -> Real {
            let mut x = if s > 1.0 { s } else { 1.0 };
            for _ in 0..2048 {
                let next = 0.5 * (x + s / x);
                if next >= x {
                    break;
                }
                x = next;
            }
            x
        }
    }
}

/// The index file `generated/build.rs` writes: one documented `pub mod` per model that
/// includes its emitted file, and `SOURCES`, the emitted texts.
///
/// `models` holds `(module name, doc, file name in OUT_DIR)`, sorted.
pub fn index(models: &[(String, String, String)]) -> Result<String, Error> {
    let mut items = TokenStream::new();
    let mut srcs = Vec::new();
    for (name, d, file) in models {
        let id = ident(name)?;
        let dd = if d.trim().is_empty() {
            docs(&format!("The `{name}` model."))
        } else {
            docs(&escape_doc(d))
        };
        items.extend(quote! {
            #dd
            pub mod #id {
                ::core::include!(::core::concat!(::core::env!("OUT_DIR"), "/", #file));
            }
        });
        srcs.push(quote! {
            (#name, ::core::include_str!(::core::concat!(::core::env!("OUT_DIR"), "/", #file)))
        });
    }
    let tokens = quote! {
        #items
        /// The emitted text of every module, `(module name, source)`, sorted by name.
        pub const SOURCES: &[(&str, &str)] = &[#(#srcs),*];
    };
    let file = syn::parse2::<syn::File>(tokens).map_err(|e| Error::Syntax(e.to_string()))?;
    Ok(format!(
        "// @generated by generated/build.rs: do not edit.\n\n{}",
        prettyplease::unparse(&file)
    ))
}
