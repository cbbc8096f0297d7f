//! The items both precisions share: sizes, names, units, the index modules (`state`,
//! `input`, `held_input`, `output`, `param`) and the error types `ParamError` and
//! `DiscretizationError`.

use proc_macro2::TokenStream;
use quote::quote;

use super::api::{self, ident};
use super::plan::Plan;
use super::tokens::{doc, docs, escape_doc, int, str_list};

/// One index constant: its model name (as `STATE_NAMES` etc. spell it), its unit and what
/// it is, in prose.
struct Entry {
    name: String,
    unit: String,
    what: String,
}

/// `doc` as the end of a sentence, or `none` when empty.
fn prose(doc: &str, none: String) -> String {
    let d = doc.trim();
    if d.is_empty() {
        none
    } else {
        escape_doc(d.trim_end_matches('.'))
    }
}

/// One index module: `pub mod NAME { pub const X: usize = 0; ... }`, the constants named by
/// [`api::index_names`] from `keys` (the name each is made from), each documented with
/// its model name, unit and meaning.
fn index_module(
    module: &str,
    module_doc: &str,
    entries: &[(String, Entry)],
    fallback: &str,
) -> TokenStream {
    let keys: Vec<String> = entries.iter().map(|(k, _)| k.clone()).collect();
    let names = api::index_names(&keys, fallback);
    let mut consts = TokenStream::new();
    for (i, ((key, e), konst)) in entries.iter().zip(&names).enumerate() {
        let upper = api::screaming(key.strip_prefix("r#").unwrap_or(key));
        let renamed = if *konst != upper && !konst.starts_with(&format!("{fallback}_")) {
            format!(" (`{konst}`: an earlier name is `{upper}` in upper case)")
        } else {
            String::new()
        };
        let d = docs(&format!("`{}`, {}: {}.{renamed}", e.name, e.unit, e.what));
        let id = ident(konst);
        let i = int(i);
        consts.extend(quote! {
            #d
            pub const #id: usize = #i;
        });
    }
    let m = ident(module);
    let mdoc = docs(module_doc);
    quote! {
        #mdoc
        #[allow(dead_code)]
        pub mod #m {
            #consts
        }
    }
}

/// The index modules: `state`, `input`, `held_input` (with road velocities only),
/// `output`, `param`.
fn index_modules(plan: &Plan) -> TokenStream {
    let d = plan.d;
    let info = plan.info;
    let coord = |i: usize| info.coords.get(i);
    let mut states: Vec<(String, Entry)> = Vec::new();
    for (i, name) in d.coords.iter().enumerate() {
        let (doc, unit) = coord(i).map_or(("", "m"), |c| (c.doc.as_str(), c.unit));
        states.push((
            name.clone(),
            Entry {
                name: name.clone(),
                unit: unit.to_string(),
                what: prose(doc, format!("coordinate `{name}`")),
            },
        ));
    }
    for (i, name) in d.coords.iter().enumerate() {
        let unit = coord(i).map_or("m", |c| c.unit);
        states.push((
            format!("{name}_dot"),
            Entry {
                name: format!("{name}'"),
                unit: format!("{unit}/s"),
                what: format!("the rate of `{name}`"),
            },
        ));
    }
    let road = |r: usize| {
        let name = d.roads.get(r).cloned().unwrap_or_default();
        let doc = info
            .roads
            .get(r)
            .filter(|x| x.name == name)
            .map_or("", |x| x.doc.as_str());
        let what = match prose(doc, String::new()) {
            w if w.is_empty() => format!("the displacement of road `{name}`"),
            w => format!("the displacement of road `{name}`. {w}"),
        };
        (
            name.clone(),
            Entry {
                name,
                unit: "m".to_string(),
                what,
            },
        )
    };
    let actuator = |k: usize| {
        let name = d.actuators.get(k).cloned().unwrap_or_default();
        let a = info.actuators.get(k).filter(|x| x.name == name);
        let doc = a.map_or("", |x| x.doc.as_str());
        let what = match prose(doc, String::new()) {
            w if w.is_empty() => format!("the force of actuator `{name}`"),
            w => format!("the force of actuator `{name}`. {w}"),
        };
        (
            name.clone(),
            Entry {
                name,
                unit: a.map_or("N", |x| x.unit).to_string(),
                what,
            },
        )
    };
    let mut inputs: Vec<(String, Entry)> = (0..plan.nr).map(road).collect();
    for &r in &d.vel_inputs {
        let name = d.roads.get(r).cloned().unwrap_or_default();
        inputs.push((
            format!("{name}_dot"),
            Entry {
                name: format!("{name}'"),
                unit: "m/s".to_string(),
                what: format!("the velocity of road `{name}` (a damper touches it)"),
            },
        ));
    }
    inputs.extend((0..plan.na).map(actuator));
    let outputs: Vec<(String, Entry)> = info
        .outputs
        .iter()
        .map(|o| {
            (
                o.name.clone(),
                Entry {
                    name: o.name.clone(),
                    unit: if o.unit.is_empty() {
                        "1".to_string()
                    } else {
                        o.unit.clone()
                    },
                    what: prose(&o.doc, format!("output `{}`", o.name)),
                },
            )
        })
        .collect();
    let params: Vec<(String, Entry)> = info
        .base_params()
        .map(|(_, p)| {
            let default = match &p.kind {
                sprung_dsl::ParamKind::Base { default } => format!(" (default {default})"),
                sprung_dsl::ParamKind::Derived { .. } => String::new(),
            };
            (
                p.name.clone(),
                Entry {
                    name: p.name.clone(),
                    unit: if p.unit.is_empty() {
                        "1".to_string()
                    } else {
                        p.unit.clone()
                    },
                    what: format!(
                        "{}{default}",
                        prose(&p.doc, format!("parameter `{}`", p.name))
                    ),
                },
            )
        })
        .collect();
    let mut out = index_module(
        api::STATE_INDEX,
        "Indices into the state `x = [q; q']` (`State`, `STATE_NAMES`): the coordinates, then their rates (`_DOT`).\n\nEach constant is named after the model's name in upper snake case (`kR` is `K_R`); two names that still meet are told apart by `_2`, `_3`, ... in the order of the vector.",
        &states,
        "STATE",
    );
    out.extend(index_module(
        api::INPUT_INDEX,
        "Indices into the input `u` (`Input`, `INPUT_NAMES`): road displacements, road velocities (`_DOT`, only for the roads a damper touches), actuator forces.",
        &inputs,
        "INPUT",
    ));
    if plan.nv > 0 {
        let held: Vec<(String, Entry)> = (0..plan.nr)
            .map(road)
            .chain((0..plan.na).map(actuator))
            .collect();
        out.extend(index_module(
            api::HELD_INPUT_INDEX,
            "Indices into the input `w` of `HeldDiscrete` (`HeldInput`): road displacements, then actuator forces; no road velocities.",
            &held,
            "INPUT",
        ));
    }
    out.extend(index_module(
        api::OUTPUT_INDEX,
        "Indices into the outputs `y` (`Output`, `OUTPUT_NAMES`).",
        &outputs,
        "OUTPUT",
    ));
    out.extend(index_module(
        api::PARAM_INDEX,
        "Indices into the base parameters in the order of `PARAMETER_NAMES`, `PARAMETER_UNITS`, `Params::to_array` and `Params::from_array`.",
        &params,
        "PARAM",
    ));
    out
}

/// Sizes, name lists and the error type, at the top of the model's module.
pub(super) fn items(plan: &Plan) -> TokenStream {
    let d = plan.d;
    let info = plan.info;
    let name = &info.name;
    let (n, ns, ni, no) = (
        int(plan.n),
        int(2 * plan.n),
        int(plan.ni()),
        int(d.outputs.len()),
    );
    let (nr, nv, na, nh) = (
        int(plan.nr),
        int(plan.nv),
        int(plan.na),
        int(plan.nr + plan.na),
    );
    let coords = str_list(&d.coords);
    let states = str_list(&d.states());
    let inputs = str_list(&d.inputs());
    let outputs = str_list(&d.outputs);
    let base: Vec<&sprung_dsl::Param> = info.base_params().map(|(_, p)| p).collect();
    let pnames = str_list(&base.iter().map(|p| p.name.clone()).collect::<Vec<_>>());
    let punits = str_list(&base.iter().map(|p| p.unit.clone()).collect::<Vec<_>>());
    let npar = int(base.len());
    let name_doc = doc(&format!(
        "The model's name, from `{}`.",
        super::file_name(info)
    ));
    let [k_name, k_dof, k_states, k_inputs, k_outputs, k_roads, k_rates, k_act, k_held, k_coords, k_snames, k_inames, k_onames, k_npar, k_pnames, k_punits, k_err] =
        [
            api::NAME,
            api::DOF,
            api::STATES,
            api::INPUTS,
            api::OUTPUTS,
            api::ROADS,
            api::ROAD_RATES,
            api::ACTUATORS,
            api::HELD_INPUTS,
            api::COORDINATES,
            api::STATE_NAMES,
            api::INPUT_NAMES,
            api::OUTPUT_NAMES,
            api::PARAMETERS,
            api::PARAMETER_NAMES,
            api::PARAMETER_UNITS,
            api::PARAM_ERROR,
        ]
        .map(ident);
    let k_derr = ident(api::DISCRETIZATION_ERROR);
    let indices = index_modules(plan);
    let gravity_variant = quote! {
        /// The gravitational acceleration is not a finite positive number.
        InvalidGravity,
    };
    let gravity_arm = quote! {
        ParamError::InvalidGravity => {
            f.write_str("the gravitational acceleration is not a finite positive number")
        }
    };
    let (nl_consts, nl_variants, nl_arms) = match &plan.nl {
        // A linear model may declare gravity (its static deflection): checked all the same.
        None if info
            .checks
            .iter()
            .any(|c| c.of == sprung_dsl::ValueOf::Gravity) =>
        {
            (quote!(), gravity_variant, gravity_arm)
        }
        None => (quote!(), quote!(), quote!()),
        Some(nl) => {
            let names: Vec<String> = nl.elems.iter().map(|e| e.name.clone()).collect();
            let list = str_list(&names);
            let count = int(names.len());
            let (k_nl, k_nle) = (
                ident(api::NONLINEAR_ELEMENT_COUNT),
                ident(api::NONLINEAR_ELEMENTS),
            );
            let (k_sw, n_sw) = (
                ident(api::SWITCHES),
                int(super::nonlinear::switch_count(nl)),
            );
            (
                quote! {
                    /// Number of nonlinear elements: the length of `NONLINEAR_ELEMENTS` and of `Model::corrections`.
                    #[allow(dead_code)]
                    pub const #k_nl: usize = #count;
                    /// Names of the nonlinear elements, the order of `Model::corrections`.
                    #[allow(dead_code)]
                    pub const #k_nle: &[&str] = #list;
                    /// Number of switching functions of the nonlinear elements: the length
                    /// of `Model::switches` (each element's in the order of
                    /// `NONLINEAR_ELEMENTS`; one per tyre, stop or asymmetric damper, one per
                    /// inner knot of a table).
                    #[allow(dead_code)]
                    pub const #k_sw: usize = #n_sw;
                },
                quote! {
                    /// The static equilibrium under gravity, `K q0 = g * gravity`, has no
                    /// unique solution (the stiffness matrix is singular: a rigid-body
                    /// mode), so the static loads are not defined.
                    NoEquilibrium,
                    /// A law's constant is out of range: a stop's gap or stiffness negative
                    /// or not finite, an asymmetric damper's coefficient not finite.
                    InvalidLaw {
                        /// The element.
                        element: &'static str,
                    },
                    #gravity_variant
                },
                quote! {
                    ParamError::NoEquilibrium => f.write_str(
                        "the static loads under gravity are not defined: the stiffness matrix is singular (a rigid-body mode)"
                    ),
                    ParamError::InvalidLaw { element } => ::core::write!(
                        f,
                        "element `{}` has a law constant out of range: expected a stop's gap and stiffness finite and zero or more, an asymmetric damper's coefficients finite",
                        element
                    ),
                    #gravity_arm
                },
            )
        }
    };
    quote! {
        #name_doc
        #[allow(dead_code)]
        pub const #k_name: &str = #name;
        /// Degrees of freedom: the length of the coordinate vector `q`.
        #[allow(dead_code)]
        pub const #k_dof: usize = #n;
        /// Length of the state `x = [q; q']`.
        #[allow(dead_code)]
        pub const #k_states: usize = #ns;
        /// Length of the input `u`: road displacements, road velocities, actuator forces.
        #[allow(dead_code)]
        pub const #k_inputs: usize = #ni;
        /// Length of the output `y`.
        #[allow(dead_code)]
        pub const #k_outputs: usize = #no;
        /// Number of road displacement inputs (the first entries of `u`, m).
        #[allow(dead_code)]
        pub const #k_roads: usize = #nr;
        /// Number of road velocity inputs (after the displacements, m/s); non-zero when a damper touches a road.
        #[allow(dead_code)]
        pub const #k_rates: usize = #nv;
        /// Number of actuator force inputs (the last entries of `u`, N or N*m).
        #[allow(dead_code)]
        pub const #k_act: usize = #na;
        /// Length of the input without road velocities (`ROADS + ACTUATORS`): what `HeldDiscrete` takes.
        #[allow(dead_code)]
        pub const #k_held: usize = #nh;
        /// Coordinate names, the order of `q`.
        #[allow(dead_code)]
        pub const #k_coords: &[&str] = #coords;
        /// State names, the order of `x = [q; q']`.
        #[allow(dead_code)]
        pub const #k_snames: &[&str] = #states;
        /// Input names, the order of `u` (`y1'` is the velocity of road `y1`).
        #[allow(dead_code)]
        pub const #k_inames: &[&str] = #inputs;
        /// Output names, the order of `y`.
        #[allow(dead_code)]
        pub const #k_onames: &[&str] = #outputs;
        /// Number of base parameters (the fields of `Params`).
        #[allow(dead_code)]
        pub const #k_npar: usize = #npar;
        /// Base parameter names, the order of the fields of `Params`.
        #[allow(dead_code)]
        pub const #k_pnames: &[&str] = #pnames;
        /// SI units of the base parameters, like `PARAMETER_NAMES`.
        #[allow(dead_code)]
        pub const #k_punits: &[&str] = #punits;
        #nl_consts

        /// Parameter values that do not give a usable model.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        #[allow(dead_code)]
        pub enum #k_err {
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
            /// An element's stiffness is negative (it would make the model statically
            /// unstable).
            NegativeStiffness {
                /// The element.
                element: &'static str,
            },
            /// The mass matrix is singular or not positive definite (to working precision).
            SingularMass,
            /// A matrix entry overflowed to a non-finite number.
            NonFiniteMatrix,
            /// `Params::set` was given a name that is not a base parameter.
            UnknownParameter,
            #nl_variants
        }

        #[automatically_derived]
        impl ::core::fmt::Display for #k_err {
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
                    ParamError::NegativeStiffness { element } => ::core::write!(
                        f,
                        "element `{}` has a negative stiffness: expected zero or more (a negative stiffness makes the model statically unstable)",
                        element
                    ),
                    ParamError::SingularMass => {
                        f.write_str("the mass matrix is singular or not positive definite")
                    }
                    ParamError::NonFiniteMatrix => {
                        f.write_str("a matrix entry is not finite at these parameter values")
                    }
                    ParamError::UnknownParameter => {
                        f.write_str("unknown parameter name: expected one of `PARAMETER_NAMES`")
                    }
                    #nl_arms
                }
            }
        }

        #[automatically_derived]
        impl ::core::error::Error for #k_err {}

        /// A sample time that gives no discrete model: what `Model::discretize`,
        /// `rk4_discretize` and `discretize_held` refuse (the parameters were checked by
        /// `Model::new`; these are errors of the sample time at these parameters).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        #[allow(dead_code)]
        pub enum #k_derr {
            /// The sample time is not a finite positive number of seconds.
            InvalidSampleTime,
            /// The discrete matrices overflowed to non-finite numbers: a sample time too
            /// long for an unstable model (a negative damping, say) in this precision.
            NonFinite,
        }

        #[automatically_derived]
        impl ::core::fmt::Display for #k_derr {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                match self {
                    DiscretizationError::InvalidSampleTime => {
                        f.write_str("the sample time is not a finite positive number of seconds")
                    }
                    DiscretizationError::NonFinite => f.write_str(
                        "the discrete model is not finite at this sample time: expected a shorter sample time",
                    ),
                }
            }
        }

        #[automatically_derived]
        impl ::core::error::Error for #k_derr {}

        #indices
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_names_of_the_quarter_car() {
        let text = super::super::tests::emitted("qcm.sprung", items);
        assert!(text.contains("pub const DOF: usize = 2;"), "{text}");
        assert!(text.contains("pub const STATES: usize = 4;"), "{text}");
        assert!(text.contains("pub const HELD_INPUTS: usize = 1;"), "{text}");
        assert!(
            text.contains(r#"pub const COORDINATES: &[&str] = &["xs", "xu"];"#),
            "{text}"
        );
        assert!(
            text.contains(r#"pub const PARAMETER_UNITS: &[&str] = &["kg", "kg", "N/m""#),
            "{text}"
        );
        assert!(text.contains("pub enum ParamError"), "{text}");
    }

    #[test]
    fn index_modules_and_both_error_types() {
        let text = super::super::tests::emitted("qcm-tyre-damping.sprung", items);
        let flat: String = text.split_whitespace().collect::<Vec<_>>().join(" ");
        for want in [
            "pub mod state {",
            "/// `xs'`, m/s: the rate of `xs`. pub const XS_DOT: usize = 2;",
            "pub const Y_DOT: usize = 1;",
            "pub mod held_input { /// `y`, m: the displacement of road `y`. Road height under the tyre. pub const Y: usize = 0; }",
            "/// `tyre_force`, N: Dynamic tyre load (spring and damper), compression positive. pub const TYRE_FORCE: usize = 3;",
            "/// `ks`, N/m: Suspension spring stiffness (default 21000). pub const KS: usize = 2;",
            "impl ::core::error::Error for ParamError {}",
            "impl ::core::error::Error for DiscretizationError {}",
        ] {
            assert!(flat.contains(want), "{want}\n{text}");
        }
        // Sample-time errors are no parameter errors any more.
        let param_error = &flat[flat.find("pub enum ParamError").unwrap()..];
        let param_error = &param_error[..param_error.find('}').unwrap()];
        assert!(!param_error.contains("SampleTime"), "{param_error}");
        let text = super::super::tests::emitted("qcm.sprung", items);
        assert!(!text.contains("pub mod held_input"), "{text}");
        assert!(!text.contains("NONLINEAR"), "{text}");
        let text = super::super::tests::emitted("qcm-nonlinear.sprung", items);
        assert!(
            text.contains("pub const NONLINEAR_ELEMENT_COUNT: usize = 4;"),
            "{text}"
        );
    }
}
