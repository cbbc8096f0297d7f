//! # analysis: what a suspension engineer runs every day
//!
//! The analyses of a model written in the language: this crate turns a derived and
//! evaluated model ([`sprung_derivation::Evaluated`]) into the numeric vehicle ([`FromEvaluated`])
//! that the numeric crates read, and re-exports them under one roof:
//! - [`road`] (`sprung-road`): road profiles, ISO 8608 random roads;
//! - [`lti`], [`sim`], [`stepinfo`], [`ode`] (`sprung-lti`): the LTI toolbox, which knows
//!   no vehicles;
//! - [`vehicle`], [`modes`], [`labels`], [`frf`], [`spectral`], [`comfort`], the core of
//!   [`sweep`], and the simulation of models with nonlinear elements ([`nonlinear`],
//!   [`nlstep`]) (`sprung-ride`): ride analyses of a numeric vehicle.
//!
//! Its own modules sit on top: [`sweep`] over a model's parameters, the nonlinear runs of
//! a model read from its file ([`nonlinear::simulate_road`] at its placement; the plant by
//! [`PlantFromEvaluated`]), plots ([`plot`]). The reports (the thesis study, the study of
//! any model) are the crate above, `sprung-report`.
//!
//! A road, a simulation over it and the step metrics of the quarter car:
//!
//! ```
//! use sprung_analysis::{lti::Lti, road, sim, stepinfo, vehicle::Vehicle, FromEvaluated};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/qcm.sprung");
//! let ev = sprung_derivation::evaluate_file(std::path::Path::new(path), &[]).unwrap();
//! let car = Vehicle::from_evaluated(&ev);
//! let lti = &car.lti;
//!
//! // A 10 cm bump, 3.7 m long, driven over at 10 m/s: the body's displacement.
//! let bump = road::parse("bump:h=0.1,l=3.7").unwrap();
//! let xs = sim::output_indices(lti, &["xs".to_string()]).unwrap();
//! let run = sim::RoadRun::default();
//! let r = sim::simulate_road(&car.placement(), lti, &bump, &xs, &run).unwrap();
//! let peak = r.column("xs").unwrap().iter().fold(0.0f64, |m, v| m.max(v.abs()));
//! assert!(peak > 0.05 && peak < 0.2, "peak body displacement {peak} m");
//!
//! // A 10 cm road step: the body settles at the step's height (MATLAB `stepinfo`).
//! let o = stepinfo::StepOptions { amplitude: 0.1, ..Default::default() };
//! let (y, body) = (lti.input_index("y").unwrap(), lti.output_index("xs").unwrap());
//! let info = stepinfo::stepinfo(lti, y, body, &o).unwrap();
//! assert!((info.steady_state - 0.1).abs() < 1e-9);
//! assert!(info.overshoot.unwrap() > 0.0 && info.rise_time.unwrap() < 0.5);
//! ```

mod bridge;
pub mod figures;
pub mod nonlinear;
pub mod plot;
pub mod present;
pub mod sweep;

pub use bridge::{
    lti_from_parts, placement, road_names, vehicle_from_parts, FromEvaluated, PlantFromEvaluated,
};
pub use sprung_lti::{kernel, lti, ode, sim, stepinfo};
pub use sprung_ride::{comfort, frf, inputs, labels, modes, nlcomfort, nlstep, spectral, vehicle};
pub use sprung_road as road;
