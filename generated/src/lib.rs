//! # generated: the models of `models/*.sprung` as `#![no_std]` Rust
//!
//! `build.rs` compiles every model file with `sprung-build` (the crate users call from their
//! own build scripts, see the README's "Your own model in your crate") and includes one
//! module per model, named after the model (`generated::fcm`, `generated::qcm_tyre_damping`,
//! ...). Each module is the text `sprung codegen models/<file>.sprung` prints, one
//! self-contained file that needs nothing beyond `core`: no heap, no `unsafe`, no panics.
//!
//! Every model module has the sizes and names (`DOF`, `STATES`, `INPUTS`, `OUTPUTS`,
//! `ROADS`, `ROAD_RATES`, `ACTUATORS`, `PARAMETERS`, `COORDINATES`, `STATE_NAMES`,
//! `INPUT_NAMES`, `OUTPUT_NAMES`, `PARAMETER_NAMES`, `PARAMETER_UNITS`), the index
//! constants of every vector (`fcm::state::X`, `fcm::output::TRAVEL_FL`,
//! `qcm_tyre_damping::input::Y_DOT`, `qcm::param::KS`, in the modules `state`, `input`,
//! `held_input`, `output`, `param`), the error types `ParamError` (parameter values) and
//! `DiscretizationError` (a sample time), both `core::error::Error`, and two precisions,
//! `f64` (re-exported at the top of the module) and `f32`, each with:
//! - `Params`: one field per base parameter (SI units), `Params::DEFAULT`, `from_array`,
//!   `to_array`, `set`/`get` by name, `validate`, one method per derived parameter, and the
//!   matrices `mass_matrix`, `damping_matrix`, `stiffness_matrix`, `road_matrix` (F),
//!   `road_rate_matrix` (G), `actuator_matrix` (E);
//! - `Model::new(&Params)`: all parameter-only work once; then `derivative(x, u)`,
//!   `outputs(x, u)`, `rk4_step(x, u, dt)`, `discretize(dt) -> Discrete`,
//!   `rk4_discretize(dt)`, their `_with` forms that take a caller's `Workspace`, and the
//!   dense `state_matrix`, `input_matrix`, `output_matrix`, `feedthrough_matrix`;
//! - `Discrete { phi, gamma, dt }` with `step(x, u)`; the statics `DISCRETE` (and `PHI`,
//!   `GAMMA`, references to its tables) and `SAMPLE_TIME`: the default parameters
//!   discretised at build time;
//! - in models with road velocities (tyre damping), `Model::discretize_held(dt) ->
//!   HeldDiscrete`: the road velocities eliminated exactly (`x~ = x - B_v y`), so firmware
//!   feeds road displacements and actuator forces only.
//!
//! The nonlinear models (`qcm_nonlinear`, `fcm_nonlinear`: tyres that leave the road, bump
//! and rebound stops, asymmetric dampers) have the same items, and also `NONLINEAR_ELEMENT_COUNT`,
//! `NONLINEAR_ELEMENTS` and `Model::corrections`; `Model::new` solves their static
//! equilibrium under gravity (the static tyre loads), `derivative`, `outputs` and `rk4_step`
//! are the nonlinear model's, and the matrices, `discretize`, `rk4_discretize` and
//! `DISCRETE` its linearisation's at equilibrium.
//!
//! # Stack use
//! Measured on the full car (`fcm`, x86_64, release) by `examples/stack_use.rs`, to one
//! frame of 576 bytes; `tests/stack.rs` measures, in every CI run, the stack every
//! discretisation of the largest models touches (to about 250 bytes, result included) and
//! holds it within 32 KiB (`f64`) and 16 KiB (`f32`): 18,816 B and 9,520 B for `fcm`'s
//! `discretize`.
//!
//! | function | `f64` | `f32` |
//! |---|---|---|
//! | `Params::validate`, `Model::derivative`, `outputs`, `rk4_step`, `Discrete::step`, `state_matrix` | < 576 B | < 576 B |
//! | `Model::new` | 1152 B | < 576 B |
//! | `Model::discretize`, `rk4_discretize` (a `Workspace` of 10,368 B / 5,184 B inside) | 14,400 B | 6,336 B |
//!
//! The `_with` forms take the workspace from the caller (`Workspace::new()` is `const`, for
//! a `static`); each emitted `Workspace` states its size for its model.
//!
//! Every item, vector order and matrix layout is described for firmware engineers in
//! `docs/emitted-api.md` (its examples compiled and run by `tests/tests/it/emitted_api.rs`).
//!
//! Matrices are column-major nested arrays (`[[Real; ROWS]; COLS]`, entry (row `i`, column
//! `j`) at `m[j][i]`), as nalgebra stores them.
//!
//! # Features
//! Both are off by default, so that a firmware crate gets the models and nothing else.
//! - `sources`: `SOURCES`, the emitted text of every module as `(module name, source)`
//!   sorted by name (about 1 MB of text), for tests that compare emissions.
//! - `fixtures`: also compiles five test models of `fixtures/` (a coupled mass matrix,
//!   clashing names, the smallest shapes, every nonlinear law, a nonlinear bicycle whose
//!   corners are lanes), for the workspace tests only.
//!
//! ```
//! use generated::fcm;
//! let model = fcm::Model::new(&fcm::Params::default()).unwrap();
//! let u = [0.01, 0.0, 0.0, 0.0]; // a 1 cm step under the front-left wheel
//! let mut x = [0.0; fcm::STATES];
//! let mut z = x;
//! for _ in 0..100 {
//!     x = model.rk4_step(&x, &u, fcm::SAMPLE_TIME);
//!     z = fcm::DISCRETE.step(&z, &u);
//! }
//! // The exact discretisation and RK4 agree closely at 1 ms.
//! assert!((x[3] - z[3]).abs() < 1e-6);
//! // Parameters are checked before any number is produced.
//! let bad = fcm::Params { m: -1.0, ..fcm::Params::DEFAULT };
//! assert!(fcm::Model::new(&bad).is_err());
//! // Entries by name, checked by the compiler.
//! assert_eq!(fcm::OUTPUT_NAMES[fcm::output::TRAVEL_FL], "travel_fl");
//! assert_eq!(x[fcm::state::X], x[0]);
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

::core::include!(::core::concat!(::core::env!("OUT_DIR"), "/models.rs"));

/// Test fixture (feature `fixtures`): `fixtures/coupled.sprung`, the full car with its
/// centre of gravity away from the body's reference point (`cg at`), so that the mass matrix
/// is not diagonal and the tests cover the emitted fixed-size Cholesky path.
#[cfg(feature = "fixtures")]
#[doc(hidden)]
pub mod fixture_coupled_fcm {
    ::core::include!(::core::concat!(
        ::core::env!("OUT_DIR"),
        "/fixtures/coupled_fcm.rs"
    ));
}

/// Test fixture (feature `fixtures`): `fixtures/clash.sprung`, whose parameter names clash
/// with the emitter's own locals, with a derived parameter of powers and quotients, an
/// anti-roll bar, an actuator and tyre damping.
#[cfg(feature = "fixtures")]
#[doc(hidden)]
pub mod fixture_clash {
    ::core::include!(::core::concat!(
        ::core::env!("OUT_DIR"),
        "/fixtures/clash.rs"
    ));
}

/// Test fixture (feature `fixtures`): `fixtures/free.sprung`, one mass, no road, no outputs.
#[cfg(feature = "fixtures")]
#[doc(hidden)]
pub mod fixture_free {
    ::core::include!(::core::concat!(
        ::core::env!("OUT_DIR"),
        "/fixtures/free.rs"
    ));
}

/// Test fixture (feature `fixtures`): `fixtures/nonlinear-bicycle.sprung`, a nonlinear
/// bicycle car written corner by corner, whose two corners the emitted derivative computes
/// as two lanes while its tyres (damped in front, undamped at the rear) stay rows of their
/// own.
#[cfg(feature = "fixtures")]
#[doc(hidden)]
pub mod fixture_nonlinear_bicycle {
    ::core::include!(::core::concat!(
        ::core::env!("OUT_DIR"),
        "/fixtures/nonlinear_bicycle.rs"
    ));
}

/// Test fixture (feature `fixtures`): `fixtures/nonlinear-coupled.sprung`, the coupled full
/// car with every nonlinear law (tabulated and asymmetric dampers, damped and undamped
/// lift-off tyres, bump and rebound stops, gravity and `load` outputs), so that the tests
/// cover the nonlinear path through the emitted Cholesky solve and road velocities.
#[cfg(feature = "fixtures")]
#[doc(hidden)]
pub mod fixture_nonlinear_coupled {
    ::core::include!(::core::concat!(
        ::core::env!("OUT_DIR"),
        "/fixtures/nonlinear_coupled.rs"
    ));
}
