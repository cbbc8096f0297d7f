//! `Params`: the base parameters as fields, their defaults, by-name access, validation,
//! one method per derived parameter, and the second-order matrices `M`, `C`, `K`, `F`,
//! `G`, `E`.

use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Ident, TokenStream};
use quote::quote;
use sprung_dsl::{ParamKind, ValueOf, ValueRule};

use super::api::{self, ident};
use super::plan::{Names, Plan};
use super::tokens::{docs, escape_doc, expr, int, pexpr, pexpr_atom, Prec};
use crate::expr::Expr;

/// `let Params { a, b, .. } = *src;` and the derived parameters the set needs, in order.
pub(super) fn bind(plan: &Plan, used: &BTreeSet<usize>, src: TokenStream, p: Prec) -> TokenStream {
    let info = plan.info;
    let need = plan.closure(used);
    let base: Vec<&Ident> = need
        .iter()
        .filter(|&&i| matches!(info.params[i].kind, ParamKind::Base { .. }))
        .map(|&i| &plan.pid[i])
        .collect();
    let mut out = TokenStream::new();
    if !base.is_empty() {
        let rest = if base.len() == info.base_params().count() {
            quote!()
        } else {
            quote!(, ..)
        };
        out.extend(quote!(let Params { #(#base),* #rest } = *#src;));
    }
    for &i in &info.derived_order {
        if need.contains(&i) {
            if let ParamKind::Derived { expr } = &info.params[i].kind {
                let id = &plan.pid[i];
                let e = pexpr(expr, p, &plan.pid);
                out.extend(quote!(let #id = #e;));
            }
        }
    }
    out
}

fn unit(u: &str) -> &str {
    if u.is_empty() {
        "1"
    } else {
        u
    }
}

/// The `Params` struct, its inherent methods and `Default`.
pub(super) fn items(plan: &Plan, p: Prec) -> TokenStream {
    let info = plan.info;
    let file = super::file_name(info);
    let mut fields = TokenStream::new();
    let mut defaults = TokenStream::new();
    let mut derived = TokenStream::new();
    for (i, prm) in info.params.iter().enumerate() {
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
                    unit(&prm.unit)
                ));
                fields.extend(quote!(#fdoc pub #id: Real,));
                let v = p.lit(*default);
                defaults.extend(quote!(#id: #v,));
            }
            ParamKind::Derived { expr } => {
                let mut used = Vec::new();
                expr.params(&mut used);
                let b = bind(plan, &used.into_iter().collect(), quote!(self), p);
                let e = pexpr(expr, p, &plan.pid);
                let ddoc = docs(&format!(
                    "{meaning}, {}: derived, `{name} = {}`.",
                    unit(&prm.unit),
                    expr.show(&info.param_names())
                ));
                derived.extend(quote! {
                    #ddoc
                    #[must_use]
                    pub fn #id(&self) -> Real {
                        #b
                        #e
                    }
                });
            }
        }
    }
    let base_ids: Vec<&Ident> = info.base_params().map(|(i, _)| &plan.pid[i]).collect();
    let base_names: Vec<&str> = info.base_params().map(|(_, q)| q.name.as_str()).collect();
    let validate = validate(plan, p);
    let matrices = matrices(plan, p);
    let params_doc = docs(&format!(
        "The base parameters of `{}`, SI units. `Params::DEFAULT` holds the values of `{file}`; change fields with struct update syntax, `Params {{ .., ..Params::DEFAULT }}`.",
        info.name
    ));
    let [default, from_array, to_array, set, get] = [
        api::DEFAULT,
        api::FROM_ARRAY,
        api::TO_ARRAY,
        api::SET,
        api::GET,
    ]
    .map(ident);
    quote! {
        #params_doc
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(non_snake_case)]
        pub struct Params {
            #fields
        }

        #[allow(non_snake_case)]
        impl Params {
            /// The values of the model file.
            pub const #default: Params = Params { #defaults };

            /// The parameters from their values in the order of `PARAMETER_NAMES`.
            #[must_use]
            pub const fn #from_array(values: [Real; PARAMETERS]) -> Params {
                let [#(#base_ids),*] = values;
                Params { #(#base_ids),* }
            }

            /// The values in the order of `PARAMETER_NAMES`.
            #[must_use]
            pub const fn #to_array(self) -> [Real; PARAMETERS] {
                [#(self.#base_ids),*]
            }

            /// Sets a base parameter by name (as in `PARAMETER_NAMES`), for configuration
            /// read at run time. The value is checked by `validate` / `Model::new`.
            ///
            /// # Errors
            /// `UnknownParameter` for a name that is not a base parameter (derived ones
            /// follow from the base ones).
            pub fn #set(&mut self, name: &str, value: Real) -> ::core::result::Result<(), ParamError> {
                match name {
                    #(#base_names => self.#base_ids = value,)*
                    _ => return ::core::result::Result::Err(ParamError::UnknownParameter),
                }
                ::core::result::Result::Ok(())
            }

            /// A base parameter by name, `None` for an unknown name.
            #[must_use]
            pub fn #get(&self, name: &str) -> ::core::option::Option<Real> {
                match name {
                    #(#base_names => ::core::option::Option::Some(self.#base_ids),)*
                    _ => ::core::option::Option::None,
                }
            }

            #validate
            #derived
            #matrices
        }

        #[automatically_derived]
        impl ::core::default::Default for Params {
            fn default() -> Params {
                Params::DEFAULT
            }
        }
    }
}

/// `Params::validate`: the model's value checks ([`ModelInfo::checks`], the rules of
/// `Model::check_values` that the CLI applies to `--set`), in their order, each as the
/// `ParamError` that names what failed. A check of a constant (a literal stiffness, a table
/// damper's slope) is decided here: one that holds needs no code, one that fails is written
/// over a typed local and always refuses, as the CLI does. Each distinct test is written
/// once, and a value already known finite (a parameter, a checked expression) is not tested
/// for finiteness again.
///
/// [`ModelInfo::checks`]: crate::info::ModelInfo::checks
fn validate(plan: &Plan, p: Prec) -> TokenStream {
    let info = plan.info;
    let mut names = Names::new(plan.d);
    let (track, value) = (names.fresh("track"), names.fresh("value"));
    let mut checks = TokenStream::new();
    // Expressions (as tokens) known finite at this point, and the tests already written.
    let mut finite: BTreeSet<String> = BTreeSet::new();
    let mut written: BTreeSet<String> = BTreeSet::new();
    // Expressions known to be zero or more, and known positive.
    let mut non_negative: BTreeSet<String> = BTreeSet::new();
    let mut positives: BTreeSet<String> = BTreeSet::new();
    let mut emit = |checks: &mut TokenStream, t: TokenStream| {
        if written.insert(t.to_string()) {
            checks.extend(t);
        }
    };
    let element = |i: usize| info.elements.get(i).map_or("?", |e| e.name.as_str());
    for c in &info.checks {
        let mut ps = Vec::new();
        c.value.params(&mut ps);
        // The value as tokens: a constant that holds is never tested; one that fails is
        // bound to a typed local (an unsuffixed literal has no `is_finite` to call).
        let (bound, atom, whole) = if ps.is_empty() {
            if c.rule.holds(c.value.eval(&[])) {
                continue;
            }
            let e = pexpr(&c.value, p, &plan.pid);
            (
                quote!(let #value: Real = #e;),
                quote!(#value),
                quote!(#value),
            )
        } else {
            (
                quote!(),
                pexpr_atom(&c.value, p, &plan.pid),
                pexpr(&c.value, p, &plan.pid),
            )
        };
        let key = atom.to_string();
        let known = finite.contains(&key);
        let known_non_negative = non_negative.contains(&key);
        if c.rule == ValueRule::Positive && positives.contains(&key) {
            continue;
        }
        let fail = |err: TokenStream| quote!(return ::core::result::Result::Err(ParamError::#err););
        let not_finite = quote!(!#atom.is_finite());
        let t = match c.of {
            ValueOf::Param(i) => {
                let name = &info.params[i].name;
                let e = fail(quote!(NonFinite { name: #name }));
                quote!(if #not_finite { #e })
            }
            ValueOf::Inertia(i) => {
                let cname = &info.coords[i].name;
                let e = fail(quote!(NonPositiveInertia { coordinate: #cname }));
                quote!(#bound if !positive(#whole) { #e })
            }
            ValueOf::TrackWidth(i) => {
                let ename = element(i);
                let e = fail(quote!(ZeroTrackWidth { element: #ename }));
                quote! {
                    #bound
                    let #track = #whole;
                    if #track == 0.0 || !#track.is_finite() { #e }
                }
            }
            ValueOf::Stiffness(i) | ValueOf::Damping(i) => {
                let ename = element(i);
                let mut t = bound;
                if !known {
                    let e = fail(quote!(NonFiniteCoefficient { element: #ename }));
                    t.extend(quote!(if #not_finite { #e }));
                }
                if matches!(c.of, ValueOf::Stiffness(_)) && !known_non_negative {
                    let e = fail(quote!(NegativeStiffness { element: #ename }));
                    t.extend(quote!(if #atom < 0.0 { #e }));
                }
                t
            }
            ValueOf::StopGap(i)
            | ValueOf::StopStiffness(i)
            | ValueOf::CompressionDamping(i)
            | ValueOf::ReboundDamping(i) => {
                let ename = element(i);
                let e = fail(quote!(InvalidLaw { element: #ename }));
                let test = match (c.rule == ValueRule::NonNegative, known) {
                    (true, true) => quote!(#atom < 0.0),
                    (true, false) => quote!(#atom < 0.0 || #not_finite),
                    (false, _) => quote!(#not_finite),
                };
                if !known || (c.rule == ValueRule::NonNegative && !known_non_negative) {
                    quote!(#bound if #test { #e })
                } else {
                    continue;
                }
            }
            ValueOf::Gravity => {
                let e = fail(quote!(InvalidGravity));
                quote!(#bound if !positive(#whole) { #e })
            }
        };
        emit(&mut checks, t);
        if ps.is_empty() {
            continue;
        }
        if c.rule == ValueRule::Positive {
            positives.insert(key.clone());
        }
        if c.rule != ValueRule::Finite && c.rule != ValueRule::NonZero {
            non_negative.insert(key.clone());
        }
        finite.insert(key);
    }
    let all: BTreeSet<usize> = (0..info.params.len()).collect();
    let b = bind(plan, &all, quote!(self), p);
    let vdoc = docs(&validate_doc(plan));
    let validate = ident(api::VALIDATE);
    quote! {
        #vdoc
        pub fn #validate(&self) -> ::core::result::Result<(), ParamError> {
            #b
            #checks
            ::core::result::Result::Ok(())
        }
    }
}

/// The doc of `validate`, written from the model's value checks (the ones `validate`
/// tests): what it checks of this model, by element, with the `ParamError` of each rule.
fn validate_doc(plan: &Plan) -> String {
    let info = plan.info;
    let mut groups: [(Vec<String>, &str); 7] = Default::default();
    let phrases = [
        "the masses and moments of inertia of {} positive (`NonPositiveInertia`)",
        "the track widths of the anti-roll bars {} finite and non-zero (`ZeroTrackWidth`)",
        "the stiffnesses of {} finite (`NonFiniteCoefficient`) and zero or more (`NegativeStiffness`)",
        "the damping coefficients of {} finite (`NonFiniteCoefficient`); a negative one is allowed, as `sprung` allows it with a warning",
        "the gaps and stiffnesses of the stops {} finite and zero or more (`InvalidLaw`)",
        "the compression and rebound coefficients of the asymmetric dampers {} finite (`InvalidLaw`)",
        "the gravitational acceleration finite and positive (`InvalidGravity`)",
    ];
    for (g, p) in groups.iter_mut().zip(phrases) {
        g.1 = p;
    }
    let mut push = |k: usize, name: String| {
        let g = &mut groups[k].0;
        if !g.contains(&name) {
            g.push(name);
        }
    };
    let element = |i: usize| {
        format!(
            "`{}`",
            info.elements.get(i).map_or("?", |e| e.name.as_str())
        )
    };
    for c in &info.checks {
        match c.of {
            ValueOf::Param(_) => {}
            ValueOf::Inertia(i) => push(
                0,
                format!("`{}`", info.coords.get(i).map_or("?", |c| c.name.as_str())),
            ),
            ValueOf::TrackWidth(i) => push(1, element(i)),
            ValueOf::Stiffness(i) => push(2, element(i)),
            ValueOf::Damping(i) => push(3, element(i)),
            ValueOf::StopGap(i) | ValueOf::StopStiffness(i) => push(4, element(i)),
            ValueOf::CompressionDamping(i) | ValueOf::ReboundDamping(i) => push(5, element(i)),
            ValueOf::Gravity => push(6, String::new()),
        }
    }
    let mut items =
        vec!["every parameter, base and derived, a finite number (`NonFinite`)".to_string()];
    for (names, phrase) in &groups {
        if !names.is_empty() {
            items.push(phrase.replace("{}", &names.join(", ")));
        }
    }
    let list: String = items.iter().map(|i| format!("- {i};\n")).collect();
    let list = list.trim_end_matches(";\n").to_string() + ".";
    format!(
        "Checks the values before any number is produced, by the rules of the model file's checks (`sprung --set` refuses the same values):\n{list}\n\nA value of the model file that is a constant and satisfies its rule is not tested again.\n\n# Errors\nThe first violation found, as a `ParamError`."
    )
}

/// `mass_matrix` .. `actuator_matrix`: the exact entries over the parameters.
fn matrices(plan: &Plan, p: Prec) -> TokenStream {
    let d = plan.d;
    let n = plan.n;
    let one = |fname: &str,
               what: &str,
               cols: (usize, TokenStream),
               get: &dyn Fn(usize, usize) -> Expr| {
        let (ncols, cols_t) = cols;
        let fname = ident(fname);
        let out = Names::new(d).fresh("out");
        let mut used = BTreeSet::new();
        let mut sets = TokenStream::new();
        for j in 0..ncols {
            for i in 0..n {
                let e = get(i, j);
                if e.is_zero() {
                    continue;
                }
                used.extend(e.params());
                let v = expr(&e, p, &plan.pid, &BTreeMap::new());
                let (ji, ii) = (int(j), int(i));
                sets.extend(quote!(#out[#ji][#ii] = #v;));
            }
        }
        let fdoc = docs(what);
        let body = if sets.is_empty() {
            quote!([[0.0; DOF]; #cols_t])
        } else {
            let b = bind(plan, &used, quote!(self), p);
            quote! {
                #b
                let mut #out = [[0.0; DOF]; #cols_t];
                #sets
                #out
            }
        };
        quote! {
            #fdoc
            #[must_use]
            pub fn #fname(&self) -> [[Real; DOF]; #cols_t] {
                #body
            }
        }
    };
    let (nr, na) = (plan.nr, plan.na);
    let mut out = TokenStream::new();
    out.extend(one(
        api::MASS_MATRIX,
        "The mass matrix `M` (kg, kg*m^2), column-major: entry (row `i`, column `j`) is `m[j][i]`.",
        (n, quote!(DOF)),
        &|i, j| d.m.get(i, j).clone(),
    ));
    out.extend(one(
        api::DAMPING_MATRIX,
        "The damping matrix `C` (N*s/m and the like), column-major.",
        (n, quote!(DOF)),
        &|i, j| d.c.get(i, j).clone(),
    ));
    out.extend(one(
        api::STIFFNESS_MATRIX,
        "The stiffness matrix `K` (N/m and the like), column-major.",
        (n, quote!(DOF)),
        &|i, j| d.k.get(i, j).clone(),
    ));
    out.extend(one(
        api::ROAD_MATRIX,
        "The road displacement input matrix `F` (`DOF` x `ROADS`), column-major: `M q'' + C q' + K q = F y + G y' + E f`.",
        (nr, quote!(ROADS)),
        &|i, j| d.f.get(i, j).clone(),
    ));
    out.extend(one(
        api::ROAD_RATE_MATRIX,
        "The road velocity input matrix `G` over every road (`DOF` x `ROADS`), column-major.",
        (nr, quote!(ROADS)),
        &|i, j| d.g.get(i, j).clone(),
    ));
    out.extend(one(
        api::ACTUATOR_MATRIX,
        "The actuator force input matrix `E` (`DOF` x `ACTUATORS`), column-major.",
        (na, quote!(ACTUATORS)),
        &|i, j| d.e.get(i, j).clone(),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(file: &str, p: Prec) -> String {
        super::super::tests::emitted(file, |plan| items(plan, p))
    }

    #[test]
    fn quarter_car_params() {
        let t = text("qcm.sprung", Prec::F64);
        assert!(t.contains("pub ms: Real,"), "{t}");
        assert!(t.contains("ms: 500.0,"), "{t}");
        assert!(t.contains(r#""ks" => self.ks = value,"#), "{t}");
        assert!(
            t.contains("NonPositiveInertia {\n                coordinate: \"xs\","),
            "{t}"
        );
        // K of the quarter car, exact: [[ks, -ks], [-ks, ks + kt]].
        assert!(t.contains("out[1][1] = ks + kt;"), "{t}");
        assert!(t.contains("out[0][1] = -ks;"), "{t}");
        // No road rate: G is all zeros, written without a binding.
        assert!(t.contains("pub fn road_rate_matrix(&self) -> [[Real; DOF]; ROADS] {\n        [[0.0; DOF]; ROADS]"), "{t}");
    }

    /// `validate` checks what `Model::check_values` checks: a negative stiffness is refused
    /// (the CLI's `--set ks=-5` is), a negative damping is not (the CLI warns), each
    /// inertia once.
    #[test]
    fn validate_follows_the_model_file_checks() {
        let t = text("qcm.sprung", Prec::F64);
        let v = &t[t.find("pub fn validate").unwrap()..];
        let v = &v[..v.find("::core::result::Result::Ok(())").unwrap()];
        for k in ["ks", "kt"] {
            assert!(v.contains(&format!("if {k} < 0.0 {{")), "{v}");
        }
        let flat: String = v.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            flat.contains("if ks < 0.0 { return ::core::result::Result::Err(ParamError::NegativeStiffness { element: \"susp\", }); }"),
            "{v}"
        );
        assert!(!v.contains("cs < 0.0"), "{v}");
        // A parameter is checked finite once, as a parameter.
        assert_eq!(v.matches("ks.is_finite()").count(), 1, "{v}");
        // fcm: the front corners share `mf`, checked once.
        let t = text("fcm.sprung", Prec::F32);
        let v = &t[t.find("pub fn validate").unwrap()..];
        assert_eq!(v.matches("if !positive(mf)").count(), 1, "{v}");
    }

    #[test]
    fn derived_parameters_are_methods_over_their_inputs() {
        let t = text("fcm.sprung", Prec::F32);
        // `w = b1 + b2`, a derived track width: a method and a bound local.
        assert!(t.contains("pub fn w(&self) -> Real {"), "{t}");
        assert!(t.contains("let w = b1 + b2;"), "{t}");
        assert!(t.contains("ParamError::ZeroTrackWidth"), "{t}");
    }

    /// `validate`'s doc lists what this model's `validate` checks, element by element.
    #[test]
    fn validate_says_what_it_checks_of_this_model() {
        let doc_of = |file: &str| {
            let t = text(file, Prec::F64);
            let end = t.find("pub fn validate").unwrap();
            let start = t[..end].rfind("/// Checks the values").unwrap();
            t[start..end]
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ")
        };
        let q = doc_of("qcm.sprung");
        assert!(q.contains("the stiffnesses of `susp`, `tyre` finite (`NonFiniteCoefficient`) and zero or more (`NegativeStiffness`)"), "{q}");
        assert!(
            q.contains("the damping coefficients of `shock` finite"),
            "{q}"
        );
        assert!(q.contains("inertia of `xs`, `xu` positive"), "{q}");
        assert!(
            !q.contains("anti-roll") && !q.contains("gravitational") && !q.contains("stops"),
            "{q}"
        );
        let f = doc_of("fcm.sprung");
        assert!(f.contains("the track widths of the anti-roll bars"), "{f}");
        let n = doc_of("qcm-nonlinear.sprung");
        assert!(n.contains("the stops `bump`, `rebound`"), "{n}");
        assert!(n.contains("the asymmetric dampers `shock`"), "{n}");
        assert!(
            n.contains("gravitational acceleration finite and positive (`InvalidGravity`)"),
            "{n}"
        );
    }
}
