//! One integration-test binary for the workspace, split into modules.

mod analysis;
mod bad_input;
mod common;
mod derive;
mod docs;
mod emit_compile;
mod emit_nonlinear;
mod emitted_api;
mod extremes;
mod fmu;
mod frequency;
mod generated;
mod hostile_inputs;
mod inputs;
mod language;
mod messages;
mod nonlinear;
mod random_evaluators;
mod random_models;
mod report;
mod report_models;
mod writes;
