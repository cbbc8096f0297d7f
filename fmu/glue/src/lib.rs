//! # sprung-fmi: the FMU glue of `sprung fmu`, as a crate
//!
//! The FMI functions of an FMU exported by `sprung-fmu`, written once over one
//! FMI-independent core ([`common`]: the model behind the value references, the
//! zero-order-hold step cache, every variable's get and set, the modes and the calls
//! allowed in each, status and logging, and the registry of live instances), with thin
//! shims of the C signatures per version ([`fmi3`], [`fmi2`]).
//!
//! The glue reads its model from two modules: `model` (the emitted `f64` module) and
//! `constants` (identifier, token, inputs, the road velocities' columns and the
//! discretisation). Here they are the quarter car with tyre damping, written by
//! `build.rs` with `sprung_fmu::parts`, so that cargo and clippy (the workspace's `-D
//! warnings`) check the glue against a real model. At export, `sprung_fmu::glue::source`
//! includes these same files as text (`mod common { .. }`, `mod fmi3 { .. }` or `mod
//! fmi2 { .. }`) beside that model's `mod model` and `mod constants`, one rustc source
//! that needs no cargo.
//!
//! `unsafe` is confined to the C boundary: the shims turn the importer's pointers into
//! slices (null checked); an instance is a handle into [`common`]'s registry, never
//! dereferenced, so that a freed or unknown instance is an error status, not a read of
//! freed memory. Both shims are in this crate for the check; an FMU holds one.

// The emitted module has no panic path of its own (its loops index within their ranges).
#[allow(
    dead_code,
    clippy::all,
    clippy::indexing_slicing,
    clippy::arithmetic_side_effects
)]
mod model {
    include!(concat!(env!("OUT_DIR"), "/model.rs"));
}

/// The fixture's constants (as `sprung fmu` writes them for the quarter car with tyre damping).
pub mod constants {
    include!(concat!(env!("OUT_DIR"), "/constants.rs"));
}

#[path = "../../src/glue/common.rs"]
pub mod common;
#[path = "../../src/glue/fmi2.rs"]
pub mod fmi2;
#[path = "../../src/glue/fmi3.rs"]
pub mod fmi3;
