//! The names of the emitted API, in one list.
//!
//! Every item, associated item and method the emitter writes takes its identifier from
//! [`ident`] over the constants below, and [`check`] refuses a model whose names would
//! clash with them. A test parses every emitted module and checks that each name it
//! declares is in [`ALL`], so the list cannot drift from the code again.
//!
//! # The rule for model names
//! - The model name becomes a module (`mod truck`) and a file (`truck.rs`): it must be a
//!   snake_case identifier (lower-case letters, digits, `_`) that is neither a Rust keyword
//!   nor a name of the prelude or a primitive type.
//! - A parameter becomes a field of `Params` (base) or a method of `Params` (derived), and
//!   a local variable in the emitted code: it must not be a Rust keyword, a prelude or
//!   primitive name, or the name of an item of the emitted module; a derived parameter
//!   must also not be a method or constant of `Params` (`validate`, `get`, `DEFAULT`, ...
//!   and the derived traits' `clone`, `eq`, `fmt`, `default`).
//! - Outputs, coordinates, roads and elements appear only as strings and in locals the
//!   emitter names itself: any name the language accepts works.
//! - Coordinates, roads, actuators, outputs and base parameters also name the constants of
//!   the index modules (`state::XS_DOT`, `output::SEAT_ACC`): in upper snake case, told
//!   apart in order when two meet ([`index_names`]), so none is refused for them.
//!
//! Names are refused (a located error at the declaration), never renamed: a field of
//! `Params` is part of the user's API, and a silent rename would surprise.

use proc_macro2::{Ident, Span};
use sprung_dsl::{Diagnostic, Diagnostics, ParamKind};

use crate::info::ModelInfo;

/// Where an emitted name lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// An item of the model's module or of its `f64`/`f32` modules (constants, statics,
    /// types, functions).
    Item,
    /// An associated item of `Params` (or a trait method its derives bring).
    Params,
    /// A method of `Model`, `Discrete`, `HeldDiscrete` or a workspace.
    Method,
    /// A module of index constants at the top of the model's module (`state`, `input`,
    /// ...). Its constants are named after the model's own names ([`index_names`]); the
    /// module's name never reaches the precision modules, where parameters become locals,
    /// so a parameter may share it.
    Index,
}

macro_rules! names {
    ($($konst:ident = $text:literal in $scope:ident;)*) => {
        $(
            #[doc = concat!("`", $text, "`.")]
            pub const $konst: &str = $text;
        )*
        /// Every emitted name with its scope.
        pub const ALL: &[(&str, Scope)] = &[$(($text, Scope::$scope)),*];
    };
}

names! {
    NAME = "NAME" in Item;
    DOF = "DOF" in Item;
    STATES = "STATES" in Item;
    INPUTS = "INPUTS" in Item;
    OUTPUTS = "OUTPUTS" in Item;
    ROADS = "ROADS" in Item;
    ROAD_RATES = "ROAD_RATES" in Item;
    ACTUATORS = "ACTUATORS" in Item;
    HELD_INPUTS = "HELD_INPUTS" in Item;
    PARAMETERS = "PARAMETERS" in Item;
    COORDINATES = "COORDINATES" in Item;
    STATE_NAMES = "STATE_NAMES" in Item;
    INPUT_NAMES = "INPUT_NAMES" in Item;
    OUTPUT_NAMES = "OUTPUT_NAMES" in Item;
    PARAMETER_NAMES = "PARAMETER_NAMES" in Item;
    PARAMETER_UNITS = "PARAMETER_UNITS" in Item;
    PARAM_ERROR = "ParamError" in Item;
    DISCRETIZATION_ERROR = "DiscretizationError" in Item;
    STATE_INDEX = "state" in Index;
    INPUT_INDEX = "input" in Index;
    HELD_INPUT_INDEX = "held_input" in Index;
    OUTPUT_INDEX = "output" in Index;
    PARAM_INDEX = "param" in Index;
    F64 = "f64" in Item;
    F32 = "f32" in Item;
    REAL = "Real" in Item;
    STATE = "State" in Item;
    INPUT = "Input" in Item;
    HELD_INPUT = "HeldInput" in Item;
    OUTPUT = "Output" in Item;
    PARAMS = "Params" in Item;
    MODEL = "Model" in Item;
    DISCRETE_TYPE = "Discrete" in Item;
    HELD_DISCRETE = "HeldDiscrete" in Item;
    WORKSPACE = "Workspace" in Item;
    PHI = "PHI" in Item;
    GAMMA = "GAMMA" in Item;
    DISCRETE = "DISCRETE" in Item;
    SAMPLE_TIME = "SAMPLE_TIME" in Item;
    AUG = "AUG" in Item;
    POSITIVE = "positive" in Item;
    ALL_FINITE = "all_finite" in Item;
    ABS = "abs" in Item;
    ADD_SCALED = "add_scaled" in Item;
    MAT_MUL = "mat_mul" in Item;
    MAT_ADD_SCALED = "mat_add_scaled" in Item;
    ADD_IDENTITY = "add_identity" in Item;
    SOLVE_IN_PLACE = "solve_in_place" in Item;
    EXPM = "expm" in Item;
    SCALE_DOWN = "scale_down" in Item;
    CHOLESKY_SOLVE = "cholesky_solve" in Item;
    SQRT = "sqrt" in Item;
    NONLINEAR_ELEMENT_COUNT = "NONLINEAR_ELEMENT_COUNT" in Item;
    NONLINEAR_ELEMENTS = "NONLINEAR_ELEMENTS" in Item;
    SWITCHES = "SWITCHES" in Item;
    RAMP = "ramp" in Item;
    SOLVE_PIVOTED = "solve_pivoted" in Item;
    DEFAULT = "DEFAULT" in Params;
    FROM_ARRAY = "from_array" in Params;
    TO_ARRAY = "to_array" in Params;
    SET = "set" in Params;
    GET = "get" in Params;
    VALIDATE = "validate" in Params;
    MASS_MATRIX = "mass_matrix" in Params;
    DAMPING_MATRIX = "damping_matrix" in Params;
    STIFFNESS_MATRIX = "stiffness_matrix" in Params;
    ROAD_MATRIX = "road_matrix" in Params;
    ROAD_RATE_MATRIX = "road_rate_matrix" in Params;
    ACTUATOR_MATRIX = "actuator_matrix" in Params;
    TRAIT_DEFAULT = "default" in Params;
    TRAIT_CLONE = "clone" in Params;
    TRAIT_CLONE_FROM = "clone_from" in Params;
    TRAIT_EQ = "eq" in Params;
    TRAIT_NE = "ne" in Params;
    TRAIT_FMT = "fmt" in Params;
    NEW = "new" in Method;
    PARAMS_OF = "params" in Method;
    DERIVATIVE = "derivative" in Method;
    OUTPUTS_OF = "outputs" in Method;
    RK4_STEP = "rk4_step" in Method;
    CORRECTIONS = "corrections" in Method;
    ROAD_EDGE = "road_edge" in Method;
    SWITCHES_OF = "switches" in Method;
    STATE_MATRIX = "state_matrix" in Method;
    INPUT_MATRIX = "input_matrix" in Method;
    OUTPUT_MATRIX = "output_matrix" in Method;
    FEEDTHROUGH_MATRIX = "feedthrough_matrix" in Method;
    DISCRETIZE = "discretize" in Method;
    DISCRETIZE_WITH = "discretize_with" in Method;
    RK4_DISCRETIZE = "rk4_discretize" in Method;
    RK4_DISCRETIZE_WITH = "rk4_discretize_with" in Method;
    DISCRETIZE_HELD = "discretize_held" in Method;
    DISCRETIZE_HELD_WITH = "discretize_held_with" in Method;
    AUGMENTED = "augmented" in Method;
    FROM_AUGMENTED = "from_augmented" in Method;
    STEP = "step" in Method;
    HELD_STATE = "held_state" in Method;
    PHYSICAL_STATE = "physical_state" in Method;
    FULL_INPUT = "full_input" in Method;
    BYTES = "BYTES" in Method;
}

/// Names of Rust's prelude, the extern prelude and the primitive types: a local or module
/// of one of these names would shadow what code around it expects.
pub const PRELUDE: &[&str] = &[
    "Option",
    "Some",
    "None",
    "Result",
    "Ok",
    "Err",
    "Copy",
    "Clone",
    "Send",
    "Sized",
    "Sync",
    "Unpin",
    "Drop",
    "Fn",
    "FnMut",
    "FnOnce",
    "drop",
    "Default",
    "Eq",
    "PartialEq",
    "Ord",
    "PartialOrd",
    "Iterator",
    "IntoIterator",
    "Extend",
    "DoubleEndedIterator",
    "ExactSizeIterator",
    "AsRef",
    "AsMut",
    "Into",
    "From",
    "TryFrom",
    "TryInto",
    "FromIterator",
    "Debug",
    "Hash",
    "core",
    "std",
    "alloc",
    "f32",
    "f64",
    "i8",
    "i16",
    "i32",
    "i64",
    "i128",
    "isize",
    "u8",
    "u16",
    "u32",
    "u64",
    "u128",
    "usize",
    "bool",
    "char",
    "str",
];

/// Every keyword of Rust 2015 to 2024, strict and reserved (`r#` cannot be used for the
/// ones that are paths: `self`, `Self`, `super`, `crate`).
pub const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union", "_",
];

/// An identifier of the emitted API.
pub fn ident(name: &str) -> Ident {
    Ident::new(name, Span::call_site())
}

/// `name` in upper snake case: each letter in upper case, with a `_` where a lower-case
/// letter or a digit meets an upper-case one (`kR` is `K_R`, `Iy` is `IY`, `xs` is `XS`).
pub fn screaming(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 2);
    let mut prev_lower = false;
    for c in name.chars() {
        if c.is_uppercase() && prev_lower {
            out.push('_');
        }
        prev_lower = c.is_lowercase() || c.is_ascii_digit();
        out.extend(c.to_uppercase());
    }
    out
}

/// The names of the index constants of one index module (`state::XS`, `output::SEAT_ACC`),
/// one per model name given, in order: each name in upper snake case ([`screaming`]: `xs`
/// is `XS`, `kR` is `K_R`; a raw identifier's `r#` dropped; a name with no upper-case form that is an
/// identifier becomes `{fallback}_{i}`, `i` its index). Two names that meet in upper case
/// (`a1` and `A1`, or a coordinate `x_dot` and the velocity of `x`) are told apart
/// deterministically: the first in order keeps the name, each later one gets the first free
/// `_2`, `_3`, ... that is no other name's own. Upper-case names are never Rust keywords, so
/// none is refused.
pub fn index_names(names: &[String], fallback: &str) -> Vec<String> {
    let natural: Vec<String> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let upper = screaming(n.strip_prefix("r#").unwrap_or(n));
            if upper != "_" && syn::parse_str::<Ident>(&upper).is_ok() {
                upper
            } else {
                format!("{fallback}_{i}")
            }
        })
        .collect();
    let own: std::collections::BTreeSet<&str> = natural.iter().map(String::as_str).collect();
    let mut used: std::collections::BTreeSet<String> = std::collections::BTreeSet::new();
    let mut out = Vec::with_capacity(natural.len());
    for n in &natural {
        let name = if used.contains(n) {
            (2..)
                .map(|k| format!("{n}_{k}"))
                .find(|c| !used.contains(c) && !own.contains(c.as_str()))
                .unwrap_or_default()
        } else {
            n.clone()
        };
        used.insert(name.clone());
        out.push(name);
    }
    out
}

fn scope_of(name: &str) -> Option<Scope> {
    ALL.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// Why a name is no plain Rust identifier, if it is not.
fn not_plain(name: &str) -> Option<String> {
    if KEYWORDS.contains(&name) {
        return Some(format!("`{name}` is a Rust keyword"));
    }
    if name.starts_with("r#") {
        return Some(format!("`{name}` is a raw identifier"));
    }
    if syn::parse_str::<Ident>(name).is_err() {
        return Some(format!("`{name}` is not a Rust identifier"));
    }
    None
}

/// Why a name cannot be a parameter, if it cannot.
fn param_clash(name: &str, derived: bool) -> Option<String> {
    if let Some(why) = not_plain(name) {
        return Some(why);
    }
    if PRELUDE.contains(&name) {
        return Some(format!(
            "`{name}` is a name of Rust's prelude or a primitive type"
        ));
    }
    match scope_of(name) {
        Some(Scope::Item) => Some(format!("the generated module has an item `{name}`")),
        Some(Scope::Params) if derived => Some(format!(
            "a derived parameter becomes a method of `Params`, which has `Params::{name}`"
        )),
        _ => None,
    }
}

/// Why a name cannot be a model (module) name, if it cannot.
fn module_clash(name: &str) -> Option<String> {
    if let Some(why) = not_plain(name) {
        return Some(why);
    }
    if PRELUDE.contains(&name) {
        return Some(format!(
            "`{name}` is a name of Rust's prelude or a primitive type"
        ));
    }
    let snake = name.starts_with(|c: char| c.is_ascii_lowercase() || c == '_')
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !snake {
        return Some(format!(
            "`{name}` is not a snake_case Rust module name (lower-case letters, digits and `_`)"
        ));
    }
    None
}

/// Checks the model's names against the rule in the module docs.
///
/// # Errors
/// Every clash, each at its declaration.
pub fn check(info: &ModelInfo) -> Result<(), Diagnostics> {
    let mut diags = info.diagnostics();
    if let Some(why) = module_clash(&info.name) {
        let msg = format!(
            "model name `{}` cannot name the generated Rust module: {why}; expected another name",
            info.name
        );
        diags.push(match info.name_loc {
            Some(loc) => Diagnostic::error(loc, msg),
            None => Diagnostic::global(format!(
                "{msg} (the name is the file's; give one with `model NAME;`)"
            )),
        });
    }
    for p in &info.params {
        let derived = matches!(p.kind, ParamKind::Derived { .. });
        if let Some(why) = param_clash(&p.name, derived) {
            diags.push(Diagnostic::error(
                p.loc,
                format!(
                    "parameter `{}` cannot be used in the generated Rust code: {why}; expected another name",
                    p.name
                ),
            ));
        }
    }
    if diags.has_errors() {
        Err(diags)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loc_of(info: &ModelInfo, name: &str) -> sprung_dsl::Loc {
        info.params
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.loc)
            .unwrap()
    }

    fn info(src: &str) -> ModelInfo {
        let m = sprung_dsl::parse(src, "t.sprung").unwrap();
        ModelInfo::of(&m)
    }

    const BASE: &str = "model t;\nparam m: kg = 1;\nparam k: N/m = 1;\nmass x = m;\nroad y;\ntyre t: x -- y = k;\n";

    #[test]
    fn names_are_unique_and_scoped() {
        let mut seen = std::collections::BTreeSet::new();
        for (n, _) in ALL {
            assert!(seen.insert(*n), "{n} twice");
            assert!(!KEYWORDS.contains(n) || *n == "f64", "{n}");
        }
        assert_eq!(scope_of(GET), Some(Scope::Params));
        assert_eq!(scope_of(DOF), Some(Scope::Item));
        assert_eq!(scope_of("ks"), None);
    }

    #[test]
    fn index_names_are_upper_case_and_told_apart_in_order() {
        let v = |names: &[&str]| {
            let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
            index_names(&names, "STATE")
        };
        assert_eq!(
            v(&["xs", "Iy", "r#type", "_x", "kr", "kR", "a1B"]),
            ["XS", "IY", "TYPE", "_X", "KR", "K_R", "A1_B"]
        );
        // `X` first keeps its name; the later `x` skips `X_2`, another name's own.
        assert_eq!(v(&["X", "x", "X_2"]), ["X", "X_3", "X_2"]);
        assert_eq!(v(&["a", "A", "a"]), ["A", "A_2", "A_3"]);
        assert_eq!(v(&["x_dot", "X_DOT"]), ["X_DOT", "X_DOT_2"]);
        // Deterministic: the same names, the same constants.
        assert_eq!(v(&["b", "B"]), v(&["b", "B"]));
    }

    #[test]
    fn a_derived_parameter_named_like_a_params_method_is_refused_at_its_declaration() {
        for name in [
            "get",
            "set",
            "to_array",
            "from_array",
            "validate",
            "DEFAULT",
            "clone",
        ] {
            let src = format!("{BASE}param {name}: N/m = 2 * k;\n");
            let i = info(&src);
            let e = check(&i).unwrap_err().render();
            let loc = loc_of(&i, name);
            assert_eq!((loc.line, loc.col), (7, 7));
            assert!(e.contains("t.sprung:7:7: error: parameter"), "{e}");
            assert!(e.contains(&format!("`Params::{name}`")), "{e}");
            // As a base parameter it is a field, which may share a method's name.
            let src = format!("{BASE}param {name}: N/m = 2;\n");
            check(&info(&src)).unwrap();
        }
    }

    #[test]
    fn items_prelude_and_module_names_are_refused() {
        for name in ["DOF", "positive", "expm", "Some", "usize", "Real"] {
            let src = format!("{BASE}param {name}: N/m = 2;\n");
            let e = check(&info(&src)).unwrap_err().render();
            assert!(e.contains("7:7"), "{name}: {e}");
        }
        for name in ["Truck", "f64", "core", "Some"] {
            let src = BASE.replace("model t;", &format!("model {name};"));
            let e = check(&info(&src)).unwrap_err().render();
            assert!(e.contains("t.sprung:1:7: error: model name"), "{name}: {e}");
        }
        check(&info(BASE)).unwrap();
        check(&info(&BASE.replace("model t;", "model truck_2;"))).unwrap();
    }
}
