//! The items both precisions share: sizes, names, units and `ParamError`.

use proc_macro2::TokenStream;
use quote::quote;

use super::api::{self, ident};
use super::plan::Plan;
use super::tokens::{doc, int, str_list};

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
    let base: Vec<&model_dsl::Param> = info.base_params().map(|(_, p)| p).collect();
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
            .any(|c| c.of == model_dsl::ValueOf::Gravity) =>
        {
            (quote!(), gravity_variant, gravity_arm)
        }
        None => (quote!(), quote!(), quote!()),
        Some(nl) => {
            let names: Vec<String> = nl.elems.iter().map(|e| e.name.clone()).collect();
            let list = str_list(&names);
            let count = int(names.len());
            let (k_nl, k_nle) = (ident(api::NONLINEAR), ident(api::NONLINEAR_ELEMENTS));
            let (k_sw, n_sw) = (
                ident(api::SWITCHES),
                int(super::nonlinear::switch_count(nl)),
            );
            (
                quote! {
                    /// Number of nonlinear elements: the length of `Model::corrections`.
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
            /// The sample time is not a finite positive number of seconds.
            InvalidSampleTime,
            /// The discretisation overflowed to non-finite numbers.
            NonFiniteDiscretisation,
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
                    ParamError::InvalidSampleTime => {
                        f.write_str("the sample time is not a finite positive number")
                    }
                    ParamError::NonFiniteDiscretisation => {
                        f.write_str("the discretisation is not finite at this sample time")
                    }
                    ParamError::UnknownParameter => {
                        f.write_str("unknown parameter name: expected one of `PARAMETER_NAMES`")
                    }
                    #nl_arms
                }
            }
        }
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
}
