//! # analysis: what a suspension engineer runs every day
//!
//! Road profiles, time responses, step metrics, modes, frequency responses, ride
//! comfort, parameter sweeps, plots and the thesis study report, all on the numeric
//! state space of a model (the runtime path of `codegen`).

pub mod labels;
pub mod modes;

pub mod comfort;
pub mod frf;
pub mod lti;
pub mod plot;
pub mod report;
pub mod road;
pub mod sim;
pub mod spectral;
pub mod stepinfo;
pub mod sweep;
