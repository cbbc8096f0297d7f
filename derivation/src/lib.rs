//! # sprung-derivation: the exact derivation of a model and its numbers
//!
//! The second stage of the workspace. It takes a typed [`sprung_dsl::Model`] and
//! 1. builds the energies `T`, `V`, `D` and applies the Lagrange equations exactly
//!    ([`lagrange`]), with the hand-written exact algebra of [`expr`];
//! 2. evaluates the result at parameter values, forming the state space by a Cholesky
//!    solve ([`numeric`]): the *runtime path*;
//! 3. checks the structure of the state space exactly, in the prime field ([`structure`]).
//!
//! It compiles neither quote nor prettyplease (the language's parser below it uses syn for
//! parsing only): the emitter and the printers of the derivation are `sprung-codegen`, the
//! crate above this one.
//!
//! ```
//! let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/fcm.sprung")).unwrap();
//! let model = sprung_dsl::parse(&src, "fcm.sprung").unwrap();
//! let d = sprung_derivation::Derivation::new(&model).unwrap();
//! let names = d.names();
//! // The front-left wheel's diagonal stiffness, exact: spring, tyre and bar.
//! assert_eq!(d.k.get(3, 3).display(&names).to_string(), "kf + ktf + kR/w^2");
//! let num = sprung_derivation::Numeric::new(&d, &model.defaults()).unwrap();
//! assert_eq!(num.k[(3, 3)], 20000.0 + 200000.0 + 10000.0 / 1.5f64.powi(2));
//! ```
//!
//! # Errors
//! [`Error`] gathers what can go wrong from text to numbers: model diagnostics,
//! overflow of the exact arithmetic, and non-physical parameter values. Each is a
//! [`Diagnostics`] of the model file ([`Error::diagnostics`]), the one diagnostic type of
//! every stage, located where the stage knows a place; its `Display` is that list
//! rendered, for callers that only print it.

pub use sprung_exact::expr;
pub mod lagrange;
pub mod numeric;
pub mod structure;

pub use expr::Expr;
pub use lagrange::{Derivation, DeriveError, OutputRow, Quadratic, SymMatrix, SymStateSpace};
pub use numeric::{Numeric, NumericError};
pub use sprung_dsl::{Diagnostic, Diagnostics, Model};

/// Anything that stops a model from becoming numbers.
#[derive(Debug)]
pub enum Error {
    /// The model file or the parameter values are invalid.
    Model(Diagnostics),
    /// The exact derivation failed (the file, the cause).
    Derive(String, DeriveError),
    /// The numeric evaluation failed (the file, the cause).
    Numeric(String, NumericError),
    /// The values pass every rule of [`Model::check_values`], but the numbers refuse them
    /// at a place in the file: a mass matrix that cannot be factored at double precision,
    /// located at the coordinate whose pivot fails.
    Values(Diagnostics),
}

impl Error {
    /// The model file the error is about.
    pub fn file(&self) -> &str {
        match self {
            Error::Model(d) | Error::Values(d) => &d.file,
            Error::Derive(file, _) | Error::Numeric(file, _) => file,
        }
    }

    /// Whether the numbers refused values that pass every rule of the model (a mass matrix
    /// that cannot be factored, a state matrix that overflows): a caller that chose the
    /// values (the command line's `--set`) says which were in force.
    pub fn is_refusal(&self) -> bool {
        matches!(self, Error::Numeric(..) | Error::Values(_))
    }

    /// The error as diagnostics of its file: the model's own, or one error without a place
    /// for a failure of the derivation or of the numbers that has none.
    pub fn diagnostics(&self) -> Diagnostics {
        match self {
            Error::Model(d) | Error::Values(d) => d.clone(),
            Error::Derive(file, e) => Diagnostics::single(file, e.to_string()),
            Error::Numeric(file, e) => Diagnostics::single(file, e.to_string()),
        }
    }

    /// [`Error::diagnostics`], without a copy.
    pub fn into_diagnostics(self) -> Diagnostics {
        match self {
            Error::Model(d) | Error::Values(d) => d,
            e => e.diagnostics(),
        }
    }
}

impl From<Diagnostics> for Error {
    fn from(d: Diagnostics) -> Self {
        Error::Model(d)
    }
}

impl From<Error> for Diagnostics {
    fn from(e: Error) -> Self {
        e.into_diagnostics()
    }
}

/// The diagnostics rendered ([`Diagnostics::render`]), without the final newline.
impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.diagnostics().render().trim_end())
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Model(_) | Error::Values(_) => None,
            Error::Derive(_, e) => Some(e),
            Error::Numeric(_, e) => Some(e),
        }
    }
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

/// From text to numeric matrices, with `--set` style overrides.
///
/// # Errors
/// See [`Error`].
pub fn evaluate_source(
    source: &str,
    file: &str,
    overrides: &[(String, f64)],
) -> Result<Evaluated, Error> {
    let model = sprung_dsl::parse(source, file)?;
    evaluate(model, overrides)
}

/// From a parsed model to numeric matrices.
///
/// # Errors
/// See [`Error`].
pub fn evaluate(model: Model, overrides: &[(String, f64)]) -> Result<Evaluated, Error> {
    let values = model.values_with(overrides)?;
    let derivation = derive(&model)?;
    let numeric = Numeric::new(&derivation, &values).map_err(|e| match e {
        NumericError::SingularMass => mass_failure(&model, &derivation, &values)
            .map(Error::Values)
            .unwrap_or_else(|| Error::Numeric(model.file.clone(), e)),
        e => Error::Numeric(model.file.clone(), e),
    })?;
    Ok(Evaluated {
        model,
        derivation,
        numeric,
    })
}

/// Why the mass matrix of `model` cannot be factored at `values`, at the declaration of the
/// coordinate whose pivot fails (see [`numeric::factor_mass`]): its mass or inertia, and
/// the span of all of them when they are far apart. `None` when it can be factored.
fn mass_failure(model: &Model, d: &Derivation, values: &[f64]) -> Option<Diagnostics> {
    let m = d.m.eval(values);
    let pivot = numeric::factor_mass(&m).err()?;
    let i = pivot.coord;
    let co = model.coords.get(i)?;
    let num = sprung_exact::fmt::num;
    let names = model.param_names();
    let what = match co.kind {
        sprung_dsl::DofKind::Heave => "mass",
        sprung_dsl::DofKind::Roll => "roll moment of inertia",
        sprung_dsl::DofKind::Pitch => "pitch moment of inertia",
    };
    let x = m[(i, i)];
    let message = if x < f64::MIN_POSITIVE {
        format!(
            "the {what} of `{}`, `{}` = {}, is positive but below the smallest normal double-precision number, {}: its pivot in the mass matrix has lost its digits and its inverse overflows, so M cannot be factored; expected masses and inertias within double precision of each other",
            co.name,
            co.inertia.show(&names),
            num(co.inertia.eval(values)),
            num(f64::MIN_POSITIVE)
        )
    } else {
        format!(
            "the mass matrix cannot be factored at double precision at `{}` (its {what} `{}` = {}): the coordinates before it already carry all but a share {} of its diagonal entry {} (at or below 1e-14), so its pivot vanishes to rounding; expected a {what} not swamped by its coupling to the others (a moment of inertia far below mass x offset^2, or masses far out of scale)",
            co.name,
            co.inertia.show(&names),
            num(co.inertia.eval(values)),
            num(pivot.share.max(0.0)),
            num(x)
        )
    };
    let all: Vec<(&str, f64)> = model
        .coords
        .iter()
        .enumerate()
        .map(|(j, c)| (c.name.as_str(), m[(j, j)]))
        .collect();
    let mut diag = sprung_dsl::Diagnostic::error(co.loc, message);
    if let Some(span) = sprung_exact::fmt::span("masses and inertias", &all) {
        diag = diag.note(span);
    }
    let mut out = Diagnostics::new(&model.file, &model.source);
    out.push(diag);
    Some(out)
}

/// Reads a model file and evaluates it.
///
/// # Errors
/// See [`Error`].
pub fn evaluate_file(
    path: &std::path::Path,
    overrides: &[(String, f64)],
) -> Result<Evaluated, Error> {
    let model = sprung_dsl::load(path)?;
    evaluate(model, overrides)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_of_the_numbers_is_a_located_diagnostic_of_its_file() {
        // Positive inertia, so accepted by the value rules, but swamped at double precision.
        let src = "model thin;\nparam m: kg = 100;\nparam I: kg*m^2 = 1e-30;\nparam k: N/m = 1000;\nparam yc: m = 0.5;\nbody b {\n    mass m;\n    cg at (0, yc);\n    heave z;\n    roll r, inertia I;\n    point p at (0, 1);\n    point q at (0, -1);\n}\nspring s1: b.p -- ground = k;\nspring s2: b.q -- ground = k;\n";
        let e = evaluate_source(src, "thin.sprung", &[]).unwrap_err();
        assert!(e.is_refusal(), "{e}");
        assert_eq!(e.file(), "thin.sprung");
        let d = e.diagnostics();
        let errors: Vec<&Diagnostic> = d.errors().collect();
        assert_eq!(errors.len(), 1, "{e}");
        // At the coordinate whose pivot fails, `roll r` (line 10, column 10).
        assert_eq!(
            errors[0].loc.map(|l| (l.line, l.col)),
            Some((10, 10)),
            "{e}"
        );
        // `Display` is the rendering of the same diagnostics, nothing of its own.
        assert_eq!(e.to_string(), d.render().trim_end());
        // A model error is not a refusal of the numbers.
        let bad = evaluate_source("model b;\nmass x = m;\n", "b.sprung", &[]).unwrap_err();
        assert!(!bad.is_refusal());
        assert_eq!(bad.diagnostics().file, "b.sprung");
    }
}
