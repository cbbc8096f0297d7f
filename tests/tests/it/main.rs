//! One integration-test binary for the workspace, split into modules.

mod analysis;
mod bad_input;
mod common;
mod derive;
mod docs;
mod emit_compile;
mod fmu;
mod frequency;
mod generated;
mod nonlinear;
mod random_models;
