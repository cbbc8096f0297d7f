//! `Model`: `Model::new` does the parameter-only work once (inverse masses or a Cholesky
//! solve, shared monomials, the coefficients of `X`, `C`, `D`); the hot functions
//! `derivative`, `outputs` and `rk4_step` are straight-line code over the stored
//! coefficients; `state_matrix` .. `feedthrough_matrix` give the dense matrices.

use proc_macro2::{Ident, TokenStream};
use quote::quote;

use super::api::{self, ident};
use super::params::bind;
use super::plan::{Entry, OutEntry, Plan};
use super::tokens::{doc, docs, expr, int, mono_factors, paren_if_sum, quotient, Prec};
use sprung_dsl::Rational;

fn pairs(it: impl Iterator<Item = (usize, usize)>) -> String {
    let v: Vec<String> = it.map(|(i, j)| format!("({i}, {j})")).collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

/// `x`, `-x` or `w * x` for a weight `w`.
fn weighted(w: &Expr, x: TokenStream, plan: &Plan, p: Prec) -> TokenStream {
    match w.as_constant() {
        Some(c) if c == Rational::ONE => x,
        Some(c) if c == Rational::int(-1) => quote!(-#x),
        _ => {
            let we = paren_if_sum(w, expr(w, p, &plan.pid, &plan.locals.shared));
            quote!(#we * #x)
        }
    }
}

use crate::expr::Expr;

/// The body of `Model::new` after validation.
fn new_body(plan: &Plan, p: Prec, lanes: Option<&super::lanes::Lanes>) -> TokenStream {
    let d = plan.d;
    let l = &plan.locals;
    let n = plan.n;
    let sh = &l.shared;
    let mut body = TokenStream::new();
    let one = p.lit(1.0);
    if plan.diagonal {
        for (i, (mid, iid)) in l.mass.iter().enumerate() {
            let e = expr(d.m.get(i, i), p, &plan.pid, sh);
            body.extend(quote!(let #mid = #e;));
            // A row of X with no entry (a coordinate nothing acts on) needs no inverse.
            let nl_row = plan.nl.as_ref().is_some_and(|nl| {
                nl.elems.iter().any(|e| e.w.iter().any(|&(r, _)| r == i))
                    || nl.ef.as_ref().is_some_and(|ef| {
                        ef.groups.iter().any(|g| g.w.iter().any(|&(r, _)| r == i))
                    })
            });
            if plan.xnz.iter().any(|&(r, _)| r == i) || nl_row {
                body.extend(quote!(let #iid = #one / #mid;));
            }
        }
        let masses = l.mass.iter().map(|(m, _)| m);
        let (all, lo, hi, v) = (
            l.get("masses"),
            l.get("min_mass"),
            l.get("max_mass"),
            l.get("mass"),
        );
        let tiny = p.lit(p.singular_ratio());
        if n > 0 {
            body.extend(quote! {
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
        for (k, &(i, j)) in plan.xnz.iter().enumerate() {
            let id = &l.x[k];
            let iv = &l.mass[i].1;
            let rhs = &plan.rhs[j][i];
            let v = weighted(rhs, quote!(#iv), plan, p);
            body.extend(quote!(let #id = #v;));
        }
    } else {
        let (mass, rhs) = (l.get("mass"), l.get("rhs"));
        // A nonlinear model solves for `M^-1 J^T` too: one more column per element.
        let n_nl = plan.nl.as_ref().map_or(0, |nl| nl.groups.len());
        let nx = int(plan.rhs.len() + n_nl);
        let mut sets = TokenStream::new();
        for j in 0..n {
            for i in 0..n {
                let e = d.m.get(i, j);
                if !e.is_zero() {
                    let v = expr(e, p, &plan.pid, sh);
                    let (ji, ii) = (int(j), int(i));
                    sets.extend(quote!(#mass[#ji][#ii] = #v;));
                }
            }
        }
        for (j, col) in plan.rhs.iter().enumerate() {
            for (i, e) in col.iter().enumerate() {
                if !e.is_zero() {
                    let v = expr(e, p, &plan.pid, sh);
                    let (ji, ii) = (int(j), int(i));
                    sets.extend(quote!(#rhs[#ji][#ii] = #v;));
                }
            }
        }
        if let Some(nl) = &plan.nl {
            for (x, g) in nl.groups.iter().enumerate() {
                for (i, j) in &nl.elems[g[0]].jq {
                    let v = expr(j, p, &plan.pid, sh);
                    let (ji, ii) = (int(plan.rhs.len() + x), int(*i));
                    sets.extend(quote!(#rhs[#ji][#ii] = #v;));
                }
            }
        }
        body.extend(quote! {
            let mut #mass = [[0.0; DOF]; DOF];
            let mut #rhs = [[0.0; DOF]; #nx];
            #sets
            if !cholesky_solve(&mut #mass, &mut #rhs) {
                return ::core::result::Result::Err(ParamError::SingularMass);
            }
        });
        for (k, &(i, j)) in plan.xnz.iter().enumerate() {
            let id = &l.x[k];
            let (ji, ii) = (int(j), int(i));
            body.extend(quote!(let #id = #rhs[#ji][#ii];));
        }
    }
    // Output coefficients of their own.
    for (entries, ids) in [(&plan.c, &l.c), (&plan.dd, &l.d)] {
        for e in entries {
            if let Entry::Coef(k) = e.entry {
                let mut terms = Vec::new();
                if !e.direct.is_zero() {
                    terms.push(expr(&e.direct, p, &plan.pid, sh));
                }
                for (w, x) in &e.via {
                    let xid = &l.x[*x];
                    terms.push(weighted(w, quote!(#xid), plan, p));
                }
                let id = &ids[k];
                body.extend(quote!(let #id = #(#terms)+*;));
            }
        }
    }
    let a_ids = plan
        .xnz
        .iter()
        .zip(&l.x)
        .filter(|((_, j), _)| *j < 2 * n)
        .map(|(_, id)| id);
    let b_ids = plan
        .xnz
        .iter()
        .zip(&l.x)
        .filter(|((_, j), _)| *j >= 2 * n)
        .map(|(_, id)| id);
    let (c_ids, d_ids) = (&l.c, &l.d);
    let (va, vb, vc, vd) = (l.get("a"), l.get("b"), l.get("c"), l.get("d"));
    if let Some(nl) = &plan.nl {
        // `w = M^-1 J^T`: `J_i / M_ii`, or the solved extra columns.
        let w_entry = |i: usize, x: usize, j: &Expr| -> TokenStream {
            if plan.diagonal {
                let iv = &l.mass[i].1;
                weighted(j, quote!(#iv), plan, p)
            } else {
                let rhs = l.get("rhs");
                let (ji, ii) = (int(plan.rhs.len() + x), int(i));
                quote!(#rhs[#ji][#ii])
            }
        };
        body.extend(super::nonlinear::new_body(
            d, nl, p, &plan.pid, sh, &w_entry,
        ));
    }
    let mut fields_init: Vec<TokenStream> = [("a", va), ("b", vb), ("c", vc), ("d", vd)]
        .into_iter()
        .map(|(f, v)| {
            let f = ident(f);
            if f == *v {
                quote!(#f)
            } else {
                quote!(#f: #v)
            }
        })
        .collect();
    if let Some(nl) = &plan.nl {
        if let Some(l) = lanes {
            body.extend(super::lanes::init(l, nl, p));
        }
        fields_init.extend(super::nonlinear::fields_init(nl, lanes.is_some()));
    }
    let arg = &l.arg;
    body.extend(quote! {
        let #va = [#(#a_ids),*];
        let #vb = [#(#b_ids),*];
        let #vc = [#(#c_ids),*];
        let #vd = [#(#d_ids),*];
        if !(all_finite(&#va) && all_finite(&#vb) && all_finite(&#vc) && all_finite(&#vd)) {
            return ::core::result::Result::Err(ParamError::NonFiniteMatrix);
        }
        ::core::result::Result::Ok(Model { params: *#arg, #(#fields_init),* })
    });
    let b = bind(plan, &l.used, quote!(#arg), p);
    let lets = sh.iter().map(|(mo, id)| {
        let (num, den) = mono_factors(mo, &plan.pid);
        let v = quotient(&num, &den, &one);
        quote!(let #id = #v;)
    });
    quote!(#b #(#lets)* #body)
}

/// The value of an output entry in the step (`coef * var`) and whether it is negated.
fn out_term(e: &OutEntry, own: &Ident, var: &Ident, p: Prec) -> (bool, TokenStream) {
    let j = int(e.col);
    match &e.entry {
        Entry::Coef(k) => {
            let k = int(*k);
            (false, quote!(#own[#k] * #var[#j]))
        }
        Entry::Copy { of_b, k, neg } => {
            let arr = if *of_b { ident("b") } else { ident("a") };
            let k = int(*k);
            (*neg, quote!(#arr[#k] * #var[#j]))
        }
        Entry::Const(c) if *c == Rational::ONE => (false, quote!(#var[#j])),
        Entry::Const(c) if *c == Rational::int(-1) => (true, quote!(#var[#j])),
        Entry::Const(c) => {
            let l = p.lit(c.abs().to_f64());
            (c.numer() < 0, quote!(#l * #var[#j]))
        }
    }
}

/// The value of an output entry in a dense matrix.
fn out_dense(e: &OutEntry, own: &Ident, p: Prec) -> TokenStream {
    match &e.entry {
        Entry::Coef(k) => {
            let k = int(*k);
            quote!(self.#own[#k])
        }
        Entry::Copy { of_b, k, neg } => {
            let arr = if *of_b { ident("b") } else { ident("a") };
            let k = int(*k);
            if *neg {
                quote!(-self.#arr[#k])
            } else {
                quote!(self.#arr[#k])
            }
        }
        Entry::Const(c) => p.lit(c.to_f64()),
    }
}

/// The `Model` struct and its methods (`discretize` and friends come from `discrete`).
pub(super) fn items(plan: &Plan, p: Prec) -> TokenStream {
    let d = plan.d;
    let info = plan.info;
    let n = plan.n;
    let (na, nb) = (plan.n_a(), plan.n_b());
    let n_coef = |v: &[OutEntry]| {
        v.iter()
            .filter(|e| matches!(e.entry, Entry::Coef(_)))
            .count()
    };
    let (nc, nd) = (n_coef(&plan.c), n_coef(&plan.dd));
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
    let own = |v: &[OutEntry]| {
        pairs(
            v.iter()
                .filter(|e| matches!(e.entry, Entry::Coef(_)))
                .map(|e| (e.row, e.col)),
        )
    };
    let c_doc = doc(&format!(
        "Entries of the output matrix `C` with coefficients of their own, row by row: {} (acceleration rows read `a`).",
        own(&plan.c)
    ));
    let d_doc = doc(&format!(
        "Entries of the feed-through matrix `D` with coefficients of their own, row by row: {} (acceleration rows read `b`).",
        own(&plan.dd)
    ));
    let arg = &plan.locals.arg;
    // The lanes of the element form, planned once for `Model::new`, the derivative and the
    // fields.
    let lanes = lanes_of(plan, p);
    let new_body = new_body(plan, p, lanes.as_ref());

    // Straight-line derivative.
    let mut rows: Vec<Vec<TokenStream>> = vec![Vec::new(); n];
    for (k, &(i, j)) in plan.xnz.iter().enumerate() {
        let kk = int(plan.xpos[k]);
        if j < 2 * n {
            let jj = int(j);
            rows[i].push(quote!(a[#kk] * x[#jj]));
        } else {
            let uj = int(j - 2 * n);
            rows[i].push(quote!(b[#kk] * u[#uj]));
        }
    }
    // The corrections along their rows: a group's summed once (`s<g>`), then times `w`.
    let mut sums = TokenStream::new();
    if let Some(nl) = &plan.nl {
        for (gi, g) in nl.groups.iter().enumerate() {
            let members: Vec<TokenStream> = g
                .iter()
                .map(|&x| {
                    let x = int(x);
                    quote!(f[#x])
                })
                .collect();
            let v = if members.len() == 1 {
                members[0].clone()
            } else {
                let sid = quote::format_ident!("s{}", gi);
                sums.extend(quote!(let #sid = #(#members)+*;));
                quote!(#sid)
            };
            for &(i, k) in &nl.elems[g[0]].w {
                let k = int(k);
                rows[i].push(quote!(w[#k] * #v));
            }
        }
    }
    // The element form replaces the matrix rows (keeping the actuators' columns of `B`).
    let ef_form = plan
        .nl
        .as_ref()
        .and_then(|nl| nl.ef.as_ref().map(|ef| (nl, ef)));
    if let Some((nl, ef)) = ef_form {
        let (lets, erows) = match &lanes {
            Some(l) => (l.lets.clone(), l.rows.clone()),
            None => super::nonlinear::ef_rows(nl, ef, n, p),
        };
        let first_actuator = 2 * n + plan.nr + plan.nv;
        rows = vec![Vec::new(); n];
        for (k, &(i, j)) in plan.xnz.iter().enumerate() {
            if j >= first_actuator {
                let kk = int(plan.xpos[k]);
                let uj = int(j - 2 * n);
                rows[i].push(quote!(b[#kk] * u[#uj]));
            }
        }
        for (i, r) in erows.into_iter().enumerate() {
            rows[i].extend(r);
        }
        sums = lets;
    }
    let top = (0..n).map(|i| {
        let k = int(n + i);
        quote!(x[#k])
    });
    let zero = p.lit(0.0);
    let tree = plan.nl.as_ref().is_some_and(|nl| !nl.elems.is_empty());
    let bottom = rows.iter().map(|r| {
        if r.is_empty() {
            zero.clone()
        } else if tree {
            // A nonlinear model's rows as balanced sums: the stages' critical path is
            // the depth of the tree, not the length of the row.
            balanced(r)
        } else {
            quote!(#(#r)+*)
        }
    });
    let (ia, ib, ic, id, ix, iu) = (
        ident("a"),
        ident("b"),
        ident("c"),
        ident("d"),
        ident("x"),
        ident("u"),
    );
    // Outputs.
    let mut orows: Vec<Vec<(bool, TokenStream)>> = vec![Vec::new(); d.outputs.len()];
    let mut reads = [false; 6]; // a, b, c, d, x, u
    for e in &plan.c {
        orows[e.row].push(out_term(e, &ic, &ix, p));
        reads[4] = true;
        match e.entry {
            Entry::Coef(_) => reads[2] = true,
            Entry::Copy { of_b, .. } => reads[usize::from(of_b)] = true,
            Entry::Const(_) => {}
        }
    }
    for e in &plan.dd {
        orows[e.row].push(out_term(e, &id, &iu, p));
        reads[5] = true;
        match e.entry {
            Entry::Coef(_) => reads[3] = true,
            Entry::Copy { of_b, .. } => reads[usize::from(of_b)] = true,
            Entry::Const(_) => {}
        }
    }
    let clamp = plan
        .nl
        .as_ref()
        .map(|nl| nl.clamp.clone())
        .unwrap_or_default();
    if let Some(nl) = &plan.nl {
        // Then the static load and the corrections.
        for &(o, k) in &nl.y0 {
            let k = int(k);
            orows[o].push((false, quote!(y0[#k])));
        }
        for e in &nl.dy {
            let x = int(e.elem);
            let t = match e.konst {
                Some(c) if c == Rational::ONE => (false, quote!(f[#x])),
                Some(c) if c == Rational::int(-1) => (true, quote!(f[#x])),
                Some(c) => {
                    let l = p.lit(c.abs().to_f64());
                    (c.numer() < 0, quote!(#l * f[#x]))
                }
                None => {
                    let k = int(e.k);
                    (false, quote!(dy[#k] * f[#x]))
                }
            };
            orows[e.row].push(t);
        }
    }
    // Keep each row in column order: C (state) terms, then D (input) terms.
    let ovals = orows.iter().enumerate().map(|(o, r)| {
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
        } else if clamp.contains(&o) {
            let ramp = ident(api::RAMP);
            quote!(#ramp(#out))
        } else {
            out
        }
    });
    let bind_if = |on: bool, v: &Ident| {
        if on {
            quote!(let #v = &self.#v;)
        } else {
            quote!()
        }
    };
    let (bind_a, bind_b) = match ef_form {
        Some(_) => (
            quote!(),
            bind_if(
                rows.iter()
                    .flatten()
                    .any(|t| t.to_string().starts_with("b [")),
                &ib,
            ),
        ),
        None => (bind_if(na > 0, &ia), bind_if(nb > 0, &ib)),
    };
    let u_arg = if nb > 0 || plan.nl.is_some() {
        quote!(u)
    } else {
        quote!(_u)
    };
    let obind = [&ia, &ib, &ic, &id]
        .iter()
        .enumerate()
        .map(|(k, v)| bind_if(reads[k], v))
        .collect::<Vec<_>>();
    let ox = if reads[4] || plan.nl.is_some() {
        quote!(x)
    } else {
        quote!(_x)
    };
    let ou = if reads[5] || plan.nl.is_some() {
        quote!(u)
    } else {
        quote!(_u)
    };

    // Dense A, B, C, D.
    let mut a_sets = TokenStream::new();
    for i in 0..n {
        let (col, ii) = (int(n + i), int(i));
        let one = p.lit(1.0);
        a_sets.extend(quote!(m[#col][#ii] = #one;));
    }
    let mut b_sets = TokenStream::new();
    for (k, &(i, j)) in plan.xnz.iter().enumerate() {
        let row = int(n + i);
        let kk = int(plan.xpos[k]);
        if j < 2 * n {
            let jj = int(j);
            a_sets.extend(quote!(m[#jj][#row] = self.a[#kk];));
        } else {
            let uj = int(j - 2 * n);
            b_sets.extend(quote!(m[#uj][#row] = self.b[#kk];));
        }
    }
    let mut c_sets = TokenStream::new();
    for e in &plan.c {
        let (j, o) = (int(e.col), int(e.row));
        let v = out_dense(e, &ic, p);
        c_sets.extend(quote!(m[#j][#o] = #v;));
    }
    let mut d_sets = TokenStream::new();
    for e in &plan.dd {
        let (j, o) = (int(e.col), int(e.row));
        let v = out_dense(e, &id, p);
        d_sets.extend(quote!(m[#j][#o] = #v;));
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
    let model_doc = docs(&format!(
        "The `{}` model at one set of parameter values, ready to step.\n\n`Model::new` does all parameter-only work once (inverse masses, products of parameters, `M^-1 K`, `M^-1 C`, `M^-1 F`, the output rows); the steps then read only the non-zero coefficients. Built from `{}`.",
        info.name,
        super::file_name(info)
    ));
    let [new, params, derivative, outputs, rk4_step, state_matrix, input_matrix, output_matrix, feedthrough_matrix] =
        [
            api::NEW,
            api::PARAMS_OF,
            api::DERIVATIVE,
            api::OUTPUTS_OF,
            api::RK4_STEP,
            api::STATE_MATRIX,
            api::INPUT_MATRIX,
            api::OUTPUT_MATRIX,
            api::FEEDTHROUGH_MATRIX,
        ]
        .map(ident);
    let (na, nb, nc, nd) = (int(na), int(nb), int(nc), int(nd));
    let (ob_a, ob_b, ob_c, ob_d) = (&obind[0], &obind[1], &obind[2], &obind[3]);
    let nlt = nl_tokens(plan, p, &sums, lanes.as_ref());
    let NlTokens {
        fields: nl_fields,
        model_doc: nl_model_doc,
        new_doc: nl_new_doc,
        derivative_doc: nl_derivative_doc,
        derivative_bind: nl_derivative_bind,
        outputs_doc: nl_outputs_doc,
        outputs_bind: nl_outputs_bind,
        methods: nl_methods,
        lin_note,
    } = &nlt;
    quote! {
        #model_doc
        #nl_model_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Model {
            params: Params,
            #a_doc
            a: [Real; #na],
            #b_doc
            b: [Real; #nb],
            #c_doc
            c: [Real; #nc],
            #d_doc
            d: [Real; #nd],
            #nl_fields
        }

        #[allow(non_snake_case)]
        impl Model {
            /// Validates the parameters and does all parameter-only work.
            ///
            /// # Errors
            /// Invalid parameters (see `Params::validate`), a singular mass matrix, or a
            /// matrix entry that overflows.
            #nl_new_doc
            pub fn #new(#arg: &Params) -> ::core::result::Result<Model, ParamError> {
                #arg.validate()?;
                #new_body
            }

            /// The parameters this model was built from.
            #[must_use]
            pub fn #params(&self) -> &Params {
                &self.params
            }

            /// The state derivative `x' = A x + B u`, straight-line over the non-zero entries.
            /// Always inlined, so that the four stages of [`Model::rk4_step`] share the
            /// input terms `B u` and keep the stage vectors in registers (a plain `#[inline]`
            /// made the full car's RK4 step 28 % slower, measured).
            #nl_derivative_doc
            #[inline(always)]
            #[must_use]
            pub fn #derivative(&self, x: &State, #u_arg: &Input) -> State {
                #bind_a
                #bind_b
                #nl_derivative_bind
                [#(#top,)* #(#bottom),*]
            }

            /// The outputs `y = C x + D u`; acceleration outputs read the rows of `A` and
            /// `B` themselves.
            #nl_outputs_doc
            #[inline]
            #[must_use]
            pub fn #outputs(&self, #ox: &State, #ou: &Input) -> Output {
                #ob_a
                #ob_b
                #ob_c
                #ob_d
                #nl_outputs_bind
                [#(#ovals),*]
            }

            #nl_methods

            /// One classical Runge-Kutta (RK4) step of length `dt` (s), the input held over the step.
            #[inline]
            #[must_use]
            pub fn #rk4_step(&self, x: &State, u: &Input, dt: Real) -> State {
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
            #lin_note
            #[must_use]
            pub fn #state_matrix(&self) -> [[Real; STATES]; STATES] {
                #a_dense
            }

            /// The input matrix `B` (`STATES` x `INPUTS`), dense, column-major.
            #lin_note
            #[must_use]
            pub fn #input_matrix(&self) -> [[Real; STATES]; INPUTS] {
                #b_dense
            }

            /// The output matrix `C` (`OUTPUTS` x `STATES`), dense, column-major.
            #lin_note
            #[must_use]
            pub fn #output_matrix(&self) -> [[Real; OUTPUTS]; STATES] {
                #c_dense
            }

            /// The feed-through matrix `D` (`OUTPUTS` x `INPUTS`), dense, column-major.
            #lin_note
            #[must_use]
            pub fn #feedthrough_matrix(&self) -> [[Real; OUTPUTS]; INPUTS] {
                #d_dense
            }
        }
    }
}

/// The lanes of a nonlinear model in element form (see `lanes.rs`), if it has rows of one
/// shape.
fn lanes_of(plan: &Plan, p: Prec) -> Option<super::lanes::Lanes> {
    let nl = plan.nl.as_ref()?;
    let ef = nl.ef.as_ref()?;
    super::lanes::plan(nl, ef, plan.n, p)
}

/// `t0 + t1 + ...` as a balanced tree of additions, `(t0 + t1) + (t2 + t3)`.
fn balanced(terms: &[TokenStream]) -> TokenStream {
    match terms {
        [] => quote!(0.0),
        // A parenthesised sum alone needs no parentheses.
        [t] => {
            let mut it = t.clone().into_iter();
            match (it.next(), it.next()) {
                (Some(proc_macro2::TokenTree::Group(g)), None)
                    if g.delimiter() == proc_macro2::Delimiter::Parenthesis =>
                {
                    g.stream()
                }
                _ => t.clone(),
            }
        }
        [a, b] => quote!(#a + #b),
        _ => {
            let (l, r) = terms.split_at(terms.len().div_ceil(2));
            let (l, r) = (balanced(l), balanced(r));
            quote!((#l) + (#r))
        }
    }
}

/// The nonlinear model's additions to `Model` (all empty for a linear model).
#[derive(Default)]
struct NlTokens {
    fields: TokenStream,
    model_doc: TokenStream,
    new_doc: TokenStream,
    derivative_doc: TokenStream,
    derivative_bind: TokenStream,
    outputs_doc: TokenStream,
    outputs_bind: TokenStream,
    methods: TokenStream,
    lin_note: TokenStream,
}

fn nl_tokens(
    plan: &Plan,
    p: Prec,
    sums: &TokenStream,
    lanes: Option<&super::lanes::Lanes>,
) -> NlTokens {
    let Some(nl) = &plan.nl else {
        return NlTokens::default();
    };
    let info = plan.info;
    let names = info.param_names();
    // The laws' parameters with their units.
    let mut used = std::collections::BTreeSet::new();
    for e in &nl.elems {
        for c in e.law.coefficients() {
            used.extend(c.params());
        }
    }
    if let Some(g) = &plan.d.g_accel {
        used.extend(g.params());
    }
    let units: Vec<(String, String)> = used
        .iter()
        .map(|&i| {
            let prm = &info.params[i];
            let u = if prm.unit.is_empty() { "1" } else { &prm.unit };
            (prm.name.clone(), u.to_string())
        })
        .collect();
    let blank = doc("");
    let model_doc = docs(&super::nonlinear::model_doc(nl, &names, &units));
    let model_doc = quote!(#blank #model_doc);
    let has = !nl.elems.is_empty();
    let (n_jac, n_law, n_w, n_dy, n_y0) = (
        int(nl.jac.len()),
        int(nl.n_law),
        int(nl.n_w),
        int(nl.n_dy),
        int(nl.y0.len()),
    );
    let fields = quote! {
        /// Coefficients of the nonlinear elements' compressions that are not exact constants.
        jac: [Real; #n_jac],
        /// The laws' constants, element by element (a lift-off tyre: static load, stiffness and damping if any; a stop: gap, stiffness; an asymmetric damper: half the compression coefficient minus the rebound one).
        law: [Real; #n_law],
        /// Structural non-zeros of `M^-1 J^T`, element by element: the corrections' weights in the accelerations.
        w: [Real; #n_w],
        /// Weights of the corrections in the outputs that are not exact constants.
        dy: [Real; #n_dy],
        /// Static loads of the `load` outputs (N), in output order.
        y0: [Real; #n_y0],
    };
    let fields = match &nl.ef {
        Some(ef) => {
            let n_ef = int(ef.n_ef);
            let lane_field = match &lanes {
                Some(l) => {
                    let (w, k) = (int(l.width), int(l.arrays.len()));
                    quote! {
                        /// The constants of the element form's rows that share a shape (see [`Model::derivative`]), gathered in lane order: each row is one lane.
                        lanes: [[Real; #w]; #k],
                    }
                }
                None => quote!(),
            };
            quote! {
                #fields
                /// The element form of the derivative, row by row of the elements: each row's summed stiffness and damping, then `M^-1 J^T` of every row.
                ef: [Real; #n_ef],
                #lane_field
            }
        }
        None => fields,
    };
    let derivative_doc = docs("For this nonlinear model: `x' = A x + B u + sum_e w_e delta_e`, the corrections of [`Model::corrections`] along their rows (see [`Model`]).");
    let derivative_doc = match &lanes {
        Some(l) => {
            let more = docs(&format!("The rows of one shape (a car's corners, its tyres) are computed side by side, {} lanes of a loop, from the constants of `lanes`: the same forces, in vectors.", l.width));
            quote!(#derivative_doc #blank #more #[allow(clippy::needless_range_loop)])
        }
        None => derivative_doc,
    };
    let outputs_doc = docs("For this nonlinear model: `y = C x + D u + sum_e dy_e delta_e + y0`, the static loads `y0` of the `load` outputs included (see [`Model`]).");
    let (derivative_doc, outputs_doc) =
        (quote!(#blank #derivative_doc), quote!(#blank #outputs_doc));
    let new_doc = docs("For this nonlinear model also: `InvalidLaw` for a stop with a negative gap or stiffness, `InvalidGravity` for a gravitational acceleration that is not positive, `NoEquilibrium` when the static equilibrium `K q0 = g * gravity` (the static loads) has no unique solution.");
    let new_doc = quote!(#blank #new_doc);
    let derivative_bind = if lanes.as_ref().is_some_and(|l| !l.needs_corrections) {
        quote!(#sums)
    } else if has && nl.ef.is_some() {
        quote! {
            let f = self.corrections(x, u);
            #sums
        }
    } else if has {
        quote! {
            let w = &self.w;
            let f = self.corrections(x, u);
            #sums
        }
    } else {
        quote!()
    };
    let mut outputs_bind = TokenStream::new();
    if has {
        outputs_bind.extend(quote!(let f = self.corrections(x, u);));
    }
    if nl.dy.iter().any(|e| e.konst.is_none()) {
        outputs_bind.extend(quote!(let dy = &self.dy;));
    }
    if !nl.y0.is_empty() {
        outputs_bind.extend(quote!(let y0 = &self.y0;));
    }
    let methods = if has {
        let body = super::nonlinear::corrections_body(nl, p);
        let reads_x = nl.elems.iter().any(|e| {
            let (c, cd) = e.reads();
            (c && !e.cx.is_empty()) || (cd && !e.cdx.is_empty())
        });
        let reads_u = nl.elems.iter().any(|e| {
            let (c, cd) = e.reads();
            (c && !e.cu.is_empty()) || (cd && !e.cdu.is_empty())
        });
        let xa = if reads_x { quote!(x) } else { quote!(_x) };
        let ua = if reads_u { quote!(u) } else { quote!(_u) };
        let name = ident(api::CORRECTIONS);
        let road_edge = super::nonlinear::road_edge_method(plan, nl, p);
        let switches = super::nonlinear::switches_method(nl, p);
        quote! {
            #road_edge
            #switches

            /// The force corrections `delta_e` of the nonlinear elements (N, or N*m for an
            /// angle) at state `x` and input `u`, in the order of `NONLINEAR_ELEMENTS`: each
            /// law's force minus its linearisation (see [`Model`]). Branch-free: `ramp` is a
            /// select, `abs` a bit operation.
            #[inline(always)]
            #[must_use]
            pub fn #name(&self, #xa: &State, #ua: &Input) -> [Real; NONLINEAR_ELEMENT_COUNT] {
                #body
            }
        }
    } else {
        quote!()
    };
    NlTokens {
        fields,
        model_doc,
        new_doc,
        derivative_doc,
        derivative_bind,
        outputs_doc,
        outputs_bind,
        methods,
        lin_note: super::nonlinear::lin_note(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(file: &str, p: Prec) -> String {
        super::super::tests::emitted(file, |plan| items(plan, p))
    }

    #[test]
    fn quarter_car_model() {
        let t = text("qcm.sprung", Prec::F64);
        // Straight-line derivative over the 8 + 1 non-zero coefficients.
        assert!(
            t.contains("a[0] * x[0] + a[1] * x[1] + a[2] * x[2] + a[3] * x[3]"),
            "{t}"
        );
        assert!(
            t.contains("a[4] * x[0] + a[5] * x[1] + a[6] * x[2] + a[7] * x[3] + b[0] * u[0]"),
            "{t}"
        );
        // Inverse masses once, and the acceleration output read from `a`, not copied.
        assert!(t.contains("let inv_mass_xs = 1.0 / mass_xs;"), "{t}");
        assert!(t.contains("c: [Real; 1],"), "{t}");
        assert!(t.contains("let a = &self.a;"), "{t}");
        // travel = xs - xu, exact.
        assert!(t.contains("x[0] - x[1]"), "{t}");
    }

    #[test]
    fn coupled_mass_matrix_goes_through_cholesky() {
        let t = text("bcm-front-reference.sprung", Prec::F32);
        assert!(t.contains("if !cholesky_solve(&mut mass, &mut rhs)"), "{t}");
        assert!(!t.contains("inv_mass"), "{t}");
    }
}
