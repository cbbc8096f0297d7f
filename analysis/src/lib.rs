//! # analysis: what a suspension engineer runs every day
//!
//! Road profiles, time responses, step metrics, modes, frequency responses, ride
//! comfort, parameter sweeps, plots and the thesis study report, all on the numeric
//! state space of a model (the runtime path of `codegen`).
//!
//! A road, a simulation over it and the step metrics of the quarter car:
//!
//! ```
//! use analysis::{lti::Lti, road, sim, stepinfo};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/qcm.sprung");
//! let ev = codegen::evaluate_file(std::path::Path::new(path), &[]).unwrap();
//! let lti = Lti::from_evaluated(&ev);
//!
//! // A 10 cm bump, 3.7 m long, driven over at 10 m/s: the body's displacement.
//! let bump = road::parse("bump:h=0.1,l=3.7").unwrap();
//! let xs = sim::output_indices(&lti, &["xs".to_string()]).unwrap();
//! let run = sim::RoadRun::default();
//! let r = sim::simulate_road(&ev.model, &ev.numeric.values, &lti, &bump, &xs, &run).unwrap();
//! let peak = r.column("xs").unwrap().iter().fold(0.0f64, |m, v| m.max(v.abs()));
//! assert!(peak > 0.05 && peak < 0.2, "peak body displacement {peak} m");
//!
//! // A 10 cm road step: the body settles at the step's height (MATLAB `stepinfo`).
//! let o = stepinfo::StepOptions { amplitude: 0.1, ..Default::default() };
//! let (y, body) = (lti.input_index("y").unwrap(), lti.output_index("xs").unwrap());
//! let info = stepinfo::stepinfo(&lti, y, body, &o).unwrap();
//! assert!((info.steady_state - 0.1).abs() < 1e-9);
//! assert!(info.overshoot.unwrap() > 0.0 && info.rise_time.unwrap() < 0.5);
//! ```

pub mod kernel;
pub mod labels;
pub mod modes;
pub mod nlstep;
pub mod nonlinear;
pub mod ode;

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
