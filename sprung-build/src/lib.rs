//! # sprung-build: `.sprung` models compiled into your crate at build time
//!
//! The prost-build of `.sprung`: a build script hands model files to [`compile`] (or to a
//! [`Config`] with options), and each becomes `$OUT_DIR/<model name>.rs`, the self-contained
//! `#![no_std]` module that `sprung codegen` prints, which the crate then includes:
//!
//! ```toml
//! [build-dependencies]
//! sprung-build = "0.1" # or, from a clone: { path = "path/to/sprung/sprung-build" }
//! ```
//!
//! ```no_run
//! // build.rs
//! fn main() {
//!     if let Err(e) = sprung_build::compile(&["models/truck.sprung"]) {
//!         eprintln!("{e}");
//!         std::process::exit(1);
//!     }
//! }
//! ```
//!
//! ```text
//! // src/lib.rs
//! mod truck {
//!     include!(concat!(env!("OUT_DIR"), "/truck.rs"));
//! }
//! ```
//!
//! The module holds the model's sizes and name lists, index constants for every vector
//! (`truck::state::ZS_DOT`, `truck::input::Y1`, `truck::output::SEAT_ACC`,
//! `truck::param::KS`), `Params`, `Model` (derivative, outputs, RK4, the exact
//! zero-order hold `discretize` and, when a damper touches a road, `discretize_held`),
//! `Discrete`, the build-time `DISCRETE`, and two error types, `ParamError` and
//! `DiscretizationError`, in `f64` and `f32`. The page for firmware engineers,
//! `docs/emitted-api.md` in sprung's repository, describes every item, the order of every
//! vector and the layout of every matrix, with examples that a test compiles and runs.
//!
//! Each file goes through the pipeline of the `sprung` tools: the parser, the parameter
//! overrides (checked as the command line's `--set` checks them), the exact derivation and
//! the emitter. A file is
//! rewritten only when its content changed, so that an unchanged model does not recompile the
//! crate, and Cargo is told to rerun the build script when a model file changes
//! (`cargo:rerun-if-changed`). Only the `<model name>.rs` files are written; nothing else in
//! the output folder is touched.
//!
//! # Errors in a build script
//! Errors come back as an [`Error`] value, never as a panic. A problem of a model file (it
//! does not parse, an override is refused, it does not derive or emit) is
//! [`Error::Model`], a [`ModelError`]: the file and each [`Problem`] with its line, column,
//! message and notes, as values. Its `Display` is the message the `sprung` command line
//! prints, `file:line:col: error: ...` with the offending line and a caret under the place.
//! The recommended form is the one above: print the error with `eprintln!("{e}")` and exit
//! with code 1, so that Cargo shows exactly the located message. Returning it from
//! `fn main() -> Result<(), Box<dyn std::error::Error>>` prints its `Debug` instead, the
//! structure (variant, file, problems), with Rust's `Error: ` in front.
//!
//! # Options
//! ```
//! use sprung_build::{Config, Precision};
//!
//! let out = std::env::temp_dir().join(format!("sprung-build-doc-{}", std::process::id()));
//! let written = Config::new()
//!     .precision(Precision::F32) // only `pub mod f32`, re-exported at the top
//!     .sample_time(0.002) // SAMPLE_TIME, PHI, GAMMA at 2 ms
//!     .set("ms", 550.0) // Params::DEFAULT.ms, checked like `--set ms=550`
//!     .out_dir(&out) // instead of $OUT_DIR
//!     .write(&["../models/qcm.sprung"])?;
//! let qcm = &written.files[0];
//! assert_eq!(qcm.emitted.name, "qcm");
//! assert_eq!(qcm.path, out.join("qcm.rs"));
//! assert!(qcm.emitted.text.contains("ms: 550.0,"));
//! assert!(!qcm.emitted.text.contains("pub mod f64"));
//! assert_eq!(written.directives, ["cargo:rerun-if-changed=../models/qcm.sprung"]);
//!
//! // A parameter the model does not have is refused, with the names it does have.
//! let e = Config::new().set("mss", 550.0).emit("../models/qcm.sprung").unwrap_err();
//! assert!(e.to_string().starts_with(
//!     "../models/qcm.sprung: error: the parameter override mss=550: unknown parameter `mss`"
//! ));
//! let sprung_build::Error::Model(m) = &e else { unreachable!() };
//! assert_eq!(m.file(), "../models/qcm.sprung");
//! assert_eq!(m.problems()[0].line, None); // an override has no place in the file
//! assert_eq!(m.problems()[0].notes, ["did you mean `ms`?"]);
//! # std::fs::remove_dir_all(&out).unwrap();
//! # Ok::<(), sprung_build::Error>(())
//! ```

#![deny(missing_docs)]
// The first example is a build script, whose whole point is its `main`.
#![allow(clippy::needless_doctest_main)]

use std::fmt;
use std::path::{Path, PathBuf};

use sprung_codegen::emit::Options;
pub use sprung_codegen::emit::Precision;
use sprung_dsl::{Diagnostics, OverrideFrom, Severity};

/// Compiles model files with the default [`Config`]: both precisions, the models' own
/// sample times and defaults, into `$OUT_DIR`; prints the `cargo:` directives.
///
/// # Errors
/// See [`Config::write`].
pub fn compile(files: &[impl AsRef<Path>]) -> Result<(), Error> {
    Config::new().compile(files)
}

/// The options of a compilation, set builder-style:
/// `Config::new().precision(Precision::F32).set("ms", 550.0).compile(&files)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Config {
    precision: Precision,
    sample_time: Option<f64>,
    overrides: Vec<(String, f64)>,
    out_dir: Option<PathBuf>,
}

impl Config {
    /// The defaults: both precisions (`f64` re-exported at the top of the module), each
    /// model's own sample time (`sample_time = ...;` in the file, else 1 ms) and parameter
    /// defaults, output in `$OUT_DIR`.
    pub fn new() -> Config {
        Config::default()
    }

    /// The precisions to emit: `pub mod f64`, `pub mod f32` or both. The items of the first
    /// one emitted are re-exported at the top of the module.
    pub fn precision(&mut self, precision: Precision) -> &mut Config {
        self.precision = precision;
        self
    }

    /// The sample time in seconds of `SAMPLE_TIME` and of the build-time `PHI`, `GAMMA`,
    /// `DISCRETE`, instead of the model file's. It must be finite and above zero, else
    /// emission fails with [`Error::SampleTime`].
    pub fn sample_time(&mut self, seconds: f64) -> &mut Config {
        self.sample_time = Some(seconds);
        self
    }

    /// Overrides the default of the base parameter `name` (SI units), checked exactly like
    /// the command line's `--set name=value`: the emitted `Params::DEFAULT` and the
    /// build-time discretisation use it, derived parameters follow. Unknown and derived
    /// names and non-physical values are errors ([`Error::Model`], which names it "the
    /// parameter override `name=value`"). The same override applies to every
    /// file of the compilation; a later `set` of the same name wins.
    pub fn set(&mut self, name: impl Into<String>, value: f64) -> &mut Config {
        self.overrides.push((name.into(), value));
        self
    }

    /// Writes into `dir` (created if missing) instead of `$OUT_DIR`.
    pub fn out_dir(&mut self, dir: impl Into<PathBuf>) -> &mut Config {
        self.out_dir = Some(dir.into());
        self
    }

    /// Compiles model files: [`Config::write`], then prints its [`Written::directives`]
    /// (`cargo:rerun-if-changed=<file>` for each file, `cargo:warning=` for the models'
    /// warnings) for Cargo.
    ///
    /// # Errors
    /// See [`Config::write`].
    pub fn compile(&self, files: &[impl AsRef<Path>]) -> Result<(), Error> {
        let written = self.write(files)?;
        for line in &written.directives {
            println!("{line}");
        }
        Ok(())
    }

    /// Emits every file, then writes each module to `<out>/<model name>.rs` where its content
    /// changed, and returns what was written and the `cargo:` lines to print, without printing
    /// them. Nothing is written unless every file emits.
    ///
    /// # Errors
    /// No output folder ([`Error::NoOutDir`]), any error of [`Config::emit`], two files that
    /// declare the same model name ([`Error::DuplicateModel`]), a folder or file that cannot
    /// be written ([`Error::Io`]).
    pub fn write(&self, files: &[impl AsRef<Path>]) -> Result<Written, Error> {
        let out = match &self.out_dir {
            Some(dir) => dir.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(Error::NoOutDir)?,
        };
        let mut emitted: Vec<Emitted> = Vec::with_capacity(files.len());
        for file in files {
            let e = self.emit(file)?;
            if let Some(first) = emitted.iter().find(|x| x.name == e.name) {
                return Err(Error::DuplicateModel {
                    name: e.name,
                    first: first.file.clone(),
                    second: e.file,
                });
            }
            emitted.push(e);
        }
        let mut written = Written {
            files: Vec::with_capacity(emitted.len()),
            directives: Vec::new(),
        };
        if !emitted.is_empty() {
            std::fs::create_dir_all(&out).map_err(|error| Error::Io {
                path: out.clone(),
                error,
            })?;
        }
        for e in emitted {
            let path = out.join(format!("{}.rs", e.name));
            let changed = write_if_changed(&path, &e.text)?;
            written
                .directives
                .push(format!("cargo:rerun-if-changed={}", e.file.display()));
            for line in e.warnings.lines() {
                written.directives.push(format!("cargo:warning={line}"));
            }
            written.files.push(WrittenFile {
                emitted: e,
                path,
                changed,
            });
        }
        Ok(written)
    }

    /// Emits one model file with these options and returns the module's text, without
    /// writing anything (the output folder is not needed).
    ///
    /// # Errors
    /// An invalid sample time ([`Error::SampleTime`]); a file that cannot be read or is not
    /// a valid model, a refused override, a failed derivation, or a model that cannot be
    /// emitted (a name that is not a Rust identifier, defaults that do not give a usable
    /// model): [`Error::Model`].
    pub fn emit(&self, file: impl AsRef<Path>) -> Result<Emitted, Error> {
        let path = file.as_ref();
        if let Some(dt) = self.sample_time {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(Error::SampleTime(dt));
            }
        }
        let model = sprung_dsl::load(path)
            .and_then(|m| m.defaults_from(&self.overrides, OverrideFrom::BuildScript))
            .map_err(ModelError::of)?;
        let d = sprung_codegen::lower(&model).map_err(|e| ModelError::of(e.into_diagnostics()))?;
        let emit_error =
            |error: sprung_codegen::emit::Error| ModelError::of(error.diagnostics(&model.file));
        let name = sprung_codegen::emit::module_name(&d).map_err(emit_error)?;
        let options = Options {
            precision: self.precision,
            sample_time: self.sample_time,
        };
        let text = sprung_codegen::emit::module(&d, &options).map_err(emit_error)?;
        let mut warnings = Diagnostics::new(&model.file, &model.source);
        warnings.items = model.warnings.clone();
        warnings
            .items
            .extend(model.value_warnings(&model.defaults()));
        Ok(Emitted {
            name,
            doc: model.doc.clone(),
            file: path.to_path_buf(),
            text,
            warnings: warnings.render(),
        })
    }
}

/// Writes `text` to `path` unless the file already holds exactly that; whether it wrote.
fn write_if_changed(path: &Path, text: &str) -> Result<bool, Error> {
    if std::fs::read(path).is_ok_and(|old| old == text.as_bytes()) {
        return Ok(false);
    }
    std::fs::write(path, text).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(true)
}

/// One emitted module, not yet written.
#[derive(Clone, Debug, PartialEq)]
pub struct Emitted {
    /// The module name: the model's `model NAME;`, also the output file's stem.
    pub name: String,
    /// The model's doc comment (`//!` lines), empty when it has none.
    pub doc: String,
    /// The model file, as given.
    pub file: PathBuf,
    /// The module's Rust source, what `sprung codegen` prints for the same options.
    pub text: String,
    /// The model's warnings (rigid-body modes, active elements, ...), rendered like the
    /// command line's with `file:line:col`; empty when there are none.
    pub warnings: String,
}

/// What [`Config::write`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// One entry per model file, in the order given.
    pub files: Vec<WrittenFile>,
    /// The lines for Cargo, which [`Config::compile`] prints: for each file in order,
    /// `cargo:rerun-if-changed=<file>`, then one `cargo:warning=<line>` per line of its
    /// warnings.
    pub directives: Vec<String>,
}

/// One module written (or left as it was) by [`Config::write`].
#[derive(Clone, Debug, PartialEq)]
pub struct WrittenFile {
    /// The emitted module.
    pub emitted: Emitted,
    /// Where it is: `<out>/<name>.rs`.
    pub path: PathBuf,
    /// Whether the file was written (`false`: it already held exactly this text).
    pub changed: bool,
}

/// Why a compilation failed.
///
/// `Display` gives a compiler-style message, `file:line:col: error: ...` with the source
/// line and a caret where the error has a place in a model file, `file: error: ...`
/// otherwise; `Debug` gives the structure.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A model file cannot be read, is not a valid model, does not derive or cannot be
    /// emitted, or an override was refused (unknown or derived name, non-physical value).
    Model(ModelError),
    /// Two files of one compilation declare the same model name, so both would be
    /// `<name>.rs`.
    DuplicateModel {
        /// The model name.
        name: String,
        /// The file that declared it first.
        first: PathBuf,
        /// The file that declared it again.
        second: PathBuf,
    },
    /// [`Config::sample_time`] was not finite or not above zero.
    SampleTime(f64),
    /// No output folder: `OUT_DIR` is not set (outside a build script) and no
    /// [`Config::out_dir`] was given.
    NoOutDir,
    /// The output folder or a file in it could not be written.
    Io {
        /// The folder or file.
        path: PathBuf,
        /// The cause.
        error: std::io::Error,
    },
}

/// The problems of one model file, each with its place when it has one: what the parser,
/// the value checks, the derivation or the emitter found. `Display` renders them as the
/// `sprung` command line does, with the source lines and carets.
#[derive(Clone, PartialEq)]
pub struct ModelError {
    /// The diagnostics, kept private: the public view is [`ModelError::problems`].
    diagnostics: Diagnostics,
}

impl ModelError {
    fn of(diagnostics: Diagnostics) -> ModelError {
        ModelError { diagnostics }
    }

    /// The model file, as given.
    pub fn file(&self) -> &str {
        &self.diagnostics.file
    }

    /// Every problem, errors and warnings, in the order of the file.
    pub fn problems(&self) -> Vec<Problem> {
        self.diagnostics
            .items
            .iter()
            .map(|d| Problem {
                error: d.severity == Severity::Error,
                line: d.loc.map(|l| l.line),
                column: d.loc.map(|l| l.col),
                message: d.message.clone(),
                notes: d.notes.clone(),
            })
            .collect()
    }
}

impl From<ModelError> for Error {
    fn from(e: ModelError) -> Self {
        Error::Model(e)
    }
}

/// One problem of a model file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// An error (`false`: a warning).
    pub error: bool,
    /// The 1-based line, when the problem has a place in the file.
    pub line: Option<u32>,
    /// The 1-based column, in characters, when the problem has a place in the file.
    pub column: Option<u32>,
    /// What is wrong and what was expected.
    pub message: String,
    /// Further notes ("did you mean", "first defined here", ...).
    pub notes: Vec<String>,
}

impl fmt::Debug for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ModelError")
            .field("file", &self.file())
            .field("problems", &self.problems())
            .finish()
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.diagnostics.render().trim_end())
    }
}

impl std::error::Error for ModelError {}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Model(m) => fmt::Display::fmt(m, f),
            Error::DuplicateModel {
                name,
                first,
                second,
            } => write!(
                f,
                "{}: error: model `{name}` is already declared by {}: expected one model name per file, each compiled to `{name}.rs`",
                second.display(),
                first.display()
            ),
            Error::SampleTime(dt) => write!(
                f,
                "error: sample time {dt} s: expected a finite number of seconds above zero"
            ),
            Error::NoOutDir => f.write_str(
                "error: OUT_DIR is not set: expected to run in a build script, or an output folder given with Config::out_dir",
            ),
            Error::Io { path, error } => {
                write!(f, "{}: error: cannot write: {error}", path.display())
            }
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Model(m) => Some(m),
            Error::Io { error, .. } => Some(error),
            Error::DuplicateModel { .. } | Error::SampleTime(_) | Error::NoOutDir => None,
        }
    }
}
