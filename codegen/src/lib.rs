//! # sprung-codegen: the emitter and the printers of a derivation
//!
//! Reads the exact derivation of [`sprung_derivation`] and
//! 1. lowers it with the model's names, docs and units to the [`Ir`] ([`info`], [`lower`]);
//! 2. emits one `#![no_std]` Rust module from it ([`emit`]): the *generated path*;
//! 3. prints the derivation for people and tools ([`print`](mod@print)).
//!
//! The derivation and the numbers live in `sprung-derivation`, which needs none of syn,
//! quote, proc-macro2 or prettyplease; this crate is the only one of the two that does.

pub mod emit;
pub mod info;
pub mod print;

pub use info::{Ir, ModelInfo};
// The derivation's modules, under the paths this crate's modules name them by.
use sprung_derivation::{expr, lagrange, numeric};
use sprung_derivation::{Error, Model};

/// Derives a model for emission: the [`Ir`] that [`emit::module`] reads.
///
/// # Errors
/// See [`Error`].
pub fn lower(model: &Model) -> Result<Ir, Error> {
    Ir::new(model).map_err(|e| Error::Derive(model.file.clone(), e))
}
