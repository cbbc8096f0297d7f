//! # codegen: exact derivation, numeric evaluation, and emission of Rust
//!
//! The second stage of the workspace. It takes a typed [`model_dsl::Model`] and
//! 1. builds the energies `T`, `V`, `D` and applies the Lagrange equations exactly
//!    ([`lagrange`]), with the hand-written exact algebra of [`expr`];
//! 2. evaluates the result at parameter values, forming the state space by a Cholesky
//!    solve ([`numeric`]): the *runtime path*;
//! 3. prints it for people and tools ([`print`](mod@print)).
//!
//! ```
//! let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/fcm.sprung")).unwrap();
//! let model = model_dsl::parse(&src, "fcm.sprung").unwrap();
//! let d = codegen::Derivation::new(&model).unwrap();
//! let names = d.names();
//! // The front-left wheel's diagonal stiffness, exact: spring, tyre and bar.
//! assert_eq!(d.k.get(3, 3).display(&names).to_string(), "kf + ktf + kR/w^2");
//! let num = codegen::Numeric::new(&d, &model.defaults()).unwrap();
//! assert_eq!(num.k[(3, 3)], 20000.0 + 200000.0 + 10000.0 / 1.5f64.powi(2));
//! ```
//!
//! # Errors
//! [`Error`] gathers what can go wrong from text to numbers: model diagnostics,
//! overflow of the exact arithmetic, and non-physical parameter values.

pub mod emit;
pub use exact::expr;
pub mod info;
pub mod lagrange;
pub mod numeric;
pub mod print;
pub mod structure;

pub use expr::Expr;
pub use info::{Ir, ModelInfo};
pub use lagrange::{Derivation, DeriveError, OutputRow, Quadratic, SymMatrix, SymStateSpace};
pub use model_dsl::{Diagnostics, Model};
pub use numeric::{Numeric, NumericError};

/// Anything that stops a model from becoming numbers.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The model file or the parameter values are invalid.
    #[error("{}", .0.render().trim_end())]
    Model(#[from] Diagnostics),
    /// The exact derivation failed (the file, the cause).
    #[error("{0}: error: {1}")]
    Derive(String, #[source] DeriveError),
    /// The numeric evaluation failed (the file, the cause).
    #[error("{0}: error: {1}")]
    Numeric(String, #[source] NumericError),
}

/// A model carried from text to numbers: the typed model, its exact derivation, and the
/// numeric matrices at the chosen parameter values.
#[derive(Clone, Debug)]
pub struct Evaluated {
    /// The typed model.
    pub model: Model,
    /// Its exact equations of motion.
    pub derivation: Derivation,
    /// The numbers at the chosen values.
    pub numeric: Numeric,
}

/// Derives a parsed model exactly.
///
/// # Errors
/// See [`Error`].
pub fn derive(model: &Model) -> Result<Derivation, Error> {
    Derivation::new(model).map_err(|e| Error::Derive(model.file.clone(), e))
}

/// Derives a model for emission: the [`Ir`] that [`emit::module`] reads.
///
/// # Errors
/// See [`Error`].
pub fn lower(model: &Model) -> Result<Ir, Error> {
    Ir::new(model).map_err(|e| Error::Derive(model.file.clone(), e))
}

/// From text to numeric matrices, with `--set` style overrides.
///
/// # Errors
/// See [`Error`].
pub fn evaluate_source(
    source: &str,
    file: &str,
    overrides: &[(String, f64)],
) -> Result<Evaluated, Error> {
    let model = model_dsl::parse(source, file)?;
    evaluate(model, overrides)
}

/// From a parsed model to numeric matrices.
///
/// # Errors
/// See [`Error`].
pub fn evaluate(model: Model, overrides: &[(String, f64)]) -> Result<Evaluated, Error> {
    let values = model.values_with(overrides)?;
    let derivation = derive(&model)?;
    let numeric =
        Numeric::new(&derivation, &values).map_err(|e| Error::Numeric(model.file.clone(), e))?;
    Ok(Evaluated {
        model,
        derivation,
        numeric,
    })
}

/// Reads a model file and evaluates it.
///
/// # Errors
/// See [`Error`].
pub fn evaluate_file(
    path: &std::path::Path,
    overrides: &[(String, f64)],
) -> Result<Evaluated, Error> {
    let model = model_dsl::load(path)?;
    evaluate(model, overrides)
}
