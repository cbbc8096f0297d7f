//! # sprung-fmu: a `.sprung` model as an FMU
//!
//! [`export`] turns a model into a Functional Mock-up Unit (FMI 3.0 or 2.0) with both
//! interfaces, Model Exchange and Co-Simulation, for the host platform
//! (`binaries/x86_64-linux/<model>.so` in FMI 3.0, `binaries/linux64/<model>.so` in 2.0):
//!
//! - `modelDescription.xml` ([`xml`]): every base parameter as a tunable parameter with its
//!   unit and doc comment, the road displacements and actuator forces as inputs, the outputs
//!   with units, the continuous states and their derivatives, the model's doc as the
//!   description, unit definitions, and a `ModelStructure` whose dependencies are the
//!   non-zeros of the exact matrices ([`layout`]).
//! - The binary: the emitted `#![no_std]` `f64` module (`sprung_codegen::emit::module`) and FMI glue
//!   ([`glue`]), compiled into a `cdylib` by the local `rustc` ([`compile`]) with
//!   `panic = abort`, cached by a hash of its source.
//!
//! Model Exchange gives the state derivatives, the outputs and, for a linear model, exact
//! directional derivatives (the maps are linear, so the derivative along a seed is the map at the seed:
//! the exact `A`, `B`, `C`, `D` of the emitted module, to rounding). Co-Simulation steps by the
//! exact zero-order hold (`Model::discretize`, or `discretize_held` for a model with road
//! velocities), made again only when the communication step size or a parameter changes.
//!
//! A model with road velocities `y'` (a damped tyre) runs in the held state `x~ = x - B_v y`
//! of the emitted `HeldDiscrete`, whose linear part needs only the road displacements and is
//! exact for a road held over each step; the velocities it changes are named `NAME'~`
//! ([`layout`]). The road velocities are inputs of their own, `NAME'` (start 0, value
//! references after the derivatives): the outputs that read `y'` itself (a damped tyre's
//! force `ct y'`) and the laws of a nonlinear model read them. A parameter changed mid-run
//! keeps the physical state (the held state follows the new `B_v`), so a damping change
//! moves no velocity.
//!
//! ## Nonlinear models
//! Model Exchange has the switching functions of the laws (the emitted `Model::switches`,
//! positive on the branch each names) as event indicators: FMI 3.0 `EventIndicator`
//! variables, FMI 2.0 `numberOfEventIndicators` (they are readable locals in both). The
//! forces are continuous across a kink, so an event changes no state. There are no
//! directional derivatives (`providesDirectionalDerivatives` is false), and every output
//! and derivative is declared to depend on every state and input. Co-Simulation integrates
//! inside the FMU: classical RK4 substeps of at most 0.1 ms (`SUBSTEP` of the glue), each
//! cut short where a switching function changes sign (bisection to 1e-13 s), so that every
//! RK4 step lies on one branch of every law; the inputs are held over the step. On the
//! nonlinear quarter car over a 0.1 m step down, a 1 ms communication step is within 2e-11
//! of the peak of `sprung simulate` at rtol 1e-12 (`tests/check_fmpy.py`). A road
//! displacement changed between steps moves the physical state by the held state's linear
//! jump `B_v dh`, which through a damped lift-off tyre pulls on a step down (`sprung
//! simulate`'s road edge does not): such a road is best given as a ramp.
//!
//! ## FMU state
//! `fmi3GetFMUState`, `fmi3SetFMUState`, `fmi3FreeFMUState` (and FMI 2.0's) for every
//! model: a snapshot of the parameters, state, inputs and time, held by the instance under
//! a handle (slot and generation, as instances), so that a freed or foreign handle is an
//! error; setting one keeps the instance's mode. Serialised (`canSerializeFMUState`) as the
//! instantiation token, then the time, parameters, state, inputs and road velocities as
//! little-endian `f64`s; bytes of another length or token, a value that is not finite, or
//! parameters `Model::new` refuses are refused when read back.
//!
//! The description and glue of the quarter car (no compiler needed), then, with
//! [`export`], the archive itself:
//!
//! ```no_run
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/qcm.sprung");
//! let model = sprung_dsl::load(std::path::Path::new(path)).unwrap();
//! let p = sprung_fmu::parts(&model, &sprung_fmu::Options::default()).unwrap();
//! assert!(p.model_description.contains("fmiVersion=\"3.0\""));
//! assert!(p.model_description.contains("name=\"ms\""));
//! // Builds the cdylib with the local rustc (cached) and zips the FMU, then writes it by
//! // the commands' write path (no link or existing file at the target is written over).
//! let fmu = sprung_fmu::export(&model, &sprung_fmu::Options::default()).unwrap();
//! sprung_write::write(std::path::Path::new("qcm.fmu"), &fmu.bytes, false).unwrap();
//! ```
//!
//! ## Why hand-written glue rather than `fmi-export`
//! The FMU's binary is built on the user's machine at export time, with no network and no
//! crate download: the glue crate has no dependency at all, only `std`, and is compiled by
//! `rustc` directly. `fmi-export` (rust-fmi) would pull its crates (and their FMI header
//! bindings) into every build, for a model that is plain `core` arithmetic with a dozen
//! states. The glue is the crate `sprung-fmi` (`fmu/glue/`): one FMI-independent core
//! (`common.rs`) and a thin shim of the C signatures per version (`fmi3.rs`, `fmi2.rs`),
//! which cargo and clippy check in the workspace against the quarter car with tyre damping;
//! [`glue::source`] includes those files unchanged, beside the emitted module and the
//! model's constants ([`glue::constants`]), in the one file rustc compiles.
//!
//! ## The C boundary
//! The glue needs `unsafe` (raw pointers from the importer, `extern "C"` entry points, FMI
//! 2.0's variadic logger); the workspace's `unsafe_code = "forbid"` holds for this crate,
//! which only writes the glue's text, and `sprung-fmi` opts out of it in its own lints,
//! with `unsafe_op_in_unsafe_fn` denied. An instance is a handle into a process-wide
//! registry (a slot index and a generation, never a pointer): every entry point looks its
//! instance up there, so that a null, freed or unknown instance returns the error status
//! without any memory being read through it (`freeInstance` of one is a no-op), and an
//! instance is checked out for the length of a call, so that a call into it from the
//! importer's logger is refused rather than aliased. Every entry point also checks its
//! arrays (null with a non-zero length), the
//! value references, the counts, the interface and the mode the instance is in, and refuses
//! non-finite values, parameter values the model file's checks refuse (`Model::new`, through
//! the emitted `Params::validate`), and any derivative, output, state or step result that
//! is not finite; each failure returns the FMI error status and logs a message through
//! the importer's logger (an instance that is not live has no logger: the status alone).
//! The glue denies clippy's `indexing_slicing`, `unwrap_used`,
//! `expect_used`, `panic`, `unreachable` and `arithmetic_side_effects` ([`glue::LINTS`], the
//! same as `sprung-fmi`'s `[lints]`), which the workspace's clippy checks on the crate and
//! the tests check with `clippy-driver` on exported sources; the binary is built with
//! `panic = abort` besides.
//!
//! ## Proof
//! `tests/it.rs` parses the model descriptions of every bundled model and checks the
//! exported symbols of a built library against the headers' function lists;
//! `tests/values.rs` compiles the glue with a driver and checks that a parameter is refused
//! exactly when `--set` refuses it (the emitted `Params::validate`, written from
//! `Model::value_checks`), that no derivative, output or step returns a non-finite number
//! with OK, and that doc comments with characters XML forbids are refused at their place;
//! `tests/check_fmpy.py` (run by `.ci/run`) validates the FMUs with FMPy, compares Model
//! Exchange and Co-Simulation with `sprung simulate`, `start_values` with `--set`, the
//! directional derivatives with `sprung derive --numeric`, and makes bad calls through ctypes.
//!
//! Not provided: directional derivatives of nonlinear models,
//! derived parameters as calculated parameters, `f32` binaries, platforms other than the
//! host.

pub mod compile;
pub mod glue;
pub mod layout;
pub mod xml;
mod zip;

use std::fmt;
use std::path::PathBuf;

pub use layout::Layout;

/// FMI version.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Fmi {
    /// FMI 2.0.
    V2,
    /// FMI 3.0.
    #[default]
    V3,
}

/// How to export.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// The FMI version.
    pub fmi: Fmi,
    /// The default experiment's step size and the emitted `SAMPLE_TIME`, s (the model's when
    /// `None`).
    pub sample_time: Option<f64>,
    /// Where built libraries are cached ([`compile::default_cache`] when `None`).
    pub cache: Option<PathBuf>,
}

/// Why an export failed.
#[derive(Debug)]
pub enum Error {
    /// The model cannot be exported (the message, without the file: a nonlinear model, a
    /// clash of variable names, text that XML forbids).
    Model(String),
    /// The emitter refused the model.
    Emit(sprung_codegen::emit::Error),
    /// The model does not derive.
    Derive(sprung_derivation::Error),
    /// The host has no FMI platform name (only 64-bit Linux, macOS and Windows do).
    Platform(String),
    /// The binary did not build.
    Build(String),
    /// The archive could not be written.
    Io(std::io::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Model(m) | Error::Platform(m) | Error::Build(m) => f.write_str(m),
            Error::Emit(e) => write!(f, "{e}"),
            Error::Derive(e) => write!(f, "{e}"),
            Error::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for Error {}

/// The FMI platform folder of the host: (`x86_64-linux`, `linux64`) and the like.
///
/// # Errors
/// A host FMI does not name.
pub fn platform(fmi: Fmi) -> Result<String, Error> {
    let (arch, os) = (std::env::consts::ARCH, std::env::consts::OS);
    let os3 = match os {
        "linux" => "linux",
        "macos" => "darwin",
        "windows" => "windows",
        o => {
            return Err(Error::Platform(format!(
                "FMI has no platform name for `{o}`"
            )))
        }
    };
    match fmi {
        Fmi::V3 => Ok(format!("{arch}-{os3}")),
        Fmi::V2 if arch == "x86_64" || arch == "aarch64" => Ok(format!(
            "{}64",
            match os3 {
                "windows" => "win",
                o => o,
            }
        )),
        Fmi::V2 => Err(Error::Platform(format!(
            "FMI 2.0 has no platform name for `{arch}`"
        ))),
    }
}

/// What an export made.
#[derive(Debug)]
pub struct Fmu {
    /// The zip archive.
    pub bytes: Vec<u8>,
    /// Its `modelDescription.xml`.
    pub model_description: String,
    /// The binary's path inside the archive.
    pub binary_path: String,
    /// Whether the binary came from the cache.
    pub cached: bool,
    /// Notes for stderr: a cache entry that failed its check and was rebuilt.
    pub notes: Vec<String>,
}

/// The parts of an FMU before the build: layout, description, glue source.
#[derive(Debug)]
pub struct Parts {
    /// The variables.
    pub layout: Layout,
    /// `modelDescription.xml`.
    pub model_description: String,
    /// The binary's source ([`glue::source`]).
    pub source: String,
    /// The emitted `f64` module it holds (`mod model`).
    pub module: String,
    /// The model's constants it holds (`mod constants`, [`glue::constants`]).
    pub constants: String,
}

/// The description and glue source of a model (no compiler needed).
///
/// # Errors
/// See [`Error`].
pub fn parts(model: &sprung_dsl::Model, opts: &Options) -> Result<Parts, Error> {
    let d = sprung_codegen::lower(model).map_err(Error::Derive)?;
    xml::check_text(model).map_err(Error::Model)?;
    let layout = Layout::of(model, &d)?;
    let module = sprung_codegen::emit::module(
        &d,
        &sprung_codegen::emit::Options {
            precision: sprung_codegen::emit::Precision::F64,
            sample_time: opts.sample_time,
        },
    )
    .map_err(Error::Emit)?;
    let dt = opts.sample_time.unwrap_or(model.sample_time);
    let version = match opts.fmi {
        Fmi::V3 => "3",
        Fmi::V2 => "2",
    };
    let h = compile::fnv(&[
        module.as_bytes(),
        version.as_bytes(),
        env!("CARGO_PKG_VERSION").as_bytes(),
    ]);
    let h2 = compile::fnv(&[&h.to_le_bytes(), module.as_bytes()]);
    let token = format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        h >> 32,
        (h >> 16) & 0xffff,
        h & 0xffff,
        h2 >> 48,
        h2 & 0xffff_ffff_ffff
    );
    let model_description = xml::model_description(&layout, opts.fmi, &token, dt);
    let constants = glue::constants(&layout, &token);
    let source = glue::source(&layout, &module, &constants, opts.fmi);
    Ok(Parts {
        layout,
        model_description,
        source,
        module,
        constants,
    })
}

/// Exports a model (its defaults as the parameters' start values) as an FMU.
///
/// # Errors
/// See [`Error`].
pub fn export(model: &sprung_dsl::Model, opts: &Options) -> Result<Fmu, Error> {
    let p = parts(model, opts)?;
    let platform = platform(opts.fmi)?;
    let cache = opts.cache.clone().unwrap_or_else(compile::default_cache);
    let built = compile::build(&p.source, &p.layout.name, &cache)?;
    let lib = built.bytes;
    let binary_path = format!(
        "binaries/{platform}/{}{}",
        p.layout.name,
        compile::dll_suffix()
    );
    let bytes = zip::archive(&[
        ("modelDescription.xml", p.model_description.as_bytes()),
        (&binary_path, &lib),
    ])
    .map_err(Error::Io)?;
    Ok(Fmu {
        bytes,
        model_description: p.model_description,
        binary_path,
        cached: built.cached,
        notes: built.note.into_iter().collect(),
    })
}
