//! # sprung: vehicle-vibration models as `no_std` Rust
//!
//! The facade for Rust users: [`model!`] writes a model in the `.sprung` language inline.
//! A build script does the same for model files with `sprung-build` (into `OUT_DIR`). Both
//! give the same kind of module, from the same parser, exact derivation and emitter, and it
//! needs nothing beyond `core`.
//!
//! ```
//! sprung::model! {
//!     //! One mass on a spring and a damper, driven by the ground.
//!     model bounce;
//!     /// Mass.
//!     param m: kg = 10;
//!     /// Stiffness.
//!     param k: N/m = 1000;
//!     /// Damping.
//!     param c: N*s/m = 20;
//!     /// Mass displacement, up positive.
//!     mass x = m;
//!     /// Ground.
//!     road y;
//!     /// Mount to the ground: a spring and a damper.
//!     tyre mount: x -- y = k, damping c;
//!     /// Mass acceleration.
//!     output acc = accel(x);
//! }
//! let model = bounce::Model::new(&bounce::Params::default()).unwrap();
//! // Natural frequency sqrt(k/m) = 10 rad/s: A[1][0] = -k/m.
//! assert_eq!(model.state_matrix()[0][1], -100.0);
//! ```
//!
//! The module's items (sizes and name lists, the index constants `bounce::state::X_DOT`,
//! `bounce::output::ACC`, `bounce::param::K`, `Params`, `Model`, `Discrete`, the error
//! types `ParamError` and `DiscretizationError`) are described for firmware engineers in
//! `docs/emitted-api.md` in sprung's repository.
//!
//! # Errors in an inline model
//! A mistake in the model does not compile: it is a `compile_error!` at the offending token
//! with the compiler-style message of the model language, `model!:LINE:COL: error: ...`,
//! where the line and column are those of the invoking file (here the unit `furlong`):
//!
//! ```compile_fail
//! sprung::model! {
//!     model bad;
//!     param m: kg = 1;
//!     param k: furlong = 3;
//!     mass x = m;
//!     road y;
//!     tyre t: x -- y = k;
//! }
//! ```
//!
//! Errors without a place (no `model NAME;`, default parameters that give no usable model)
//! are reported at the whole invocation. Warnings of the model are not reported: a
//! procedural macro cannot emit warnings on stable Rust. See `sprung_macros` for details.
#![no_std]
#![forbid(unsafe_code)]

pub use sprung_macros::model;
