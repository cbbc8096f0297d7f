//! # verify: proofs that the derivation is right
//!
//! Hand-derived reference matrices of the thesis models, the thesis's printed matrices
//! with their errata, closed forms and invariants.
