//! # sprung-lti: the LTI toolbox
//!
//! Continuous state spaces and their exact discretisation (ZOH, FOH) and RK4 ([`lti`]), by
//! the one guarded matrix exponential ([`expm`]),
//! time responses to sampled or road inputs ([`sim`]), step metrics computed exactly
//! ([`stepinfo`]) and an adaptive Dormand–Prince integrator with located events for
//! piecewise-smooth systems ([`ode`]). It knows no vehicles: a state space has names for
//! its states, inputs and outputs, nothing more. `sprung-ride` builds vehicles on it.
//!
//! A first-order lag `x' = -2 x + 2 u`, its exact step metrics and a sampled response:
//!
//! ```
//! use nalgebra::DMatrix;
//! use sprung_lti::{lti::Lti, sim, stepinfo};
//! let m = |x: f64| DMatrix::from_element(1, 1, x);
//! let lag = Lti::new(m(-2.0), m(2.0), m(1.0), m(0.0)).unwrap();
//!
//! let info = stepinfo::stepinfo(&lag, 0, 0, &stepinfo::StepOptions::default()).unwrap();
//! assert!((info.steady_state - 1.0).abs() < 1e-12);
//! // 10-90 % rise time of a first-order lag: ln 9 / 2 s.
//! assert!((info.rise_time.unwrap() - 9f64.ln() / 2.0).abs() < 1e-6);
//!
//! let grid = sim::Grid { dt: 1e-3, duration: 1.0, method: sim::Method::Zoh };
//! let r = sim::step_response(&lag, 0, 1.0, &[0], &grid).unwrap();
//! let last = *r.y[0].last().unwrap();
//! assert!((last - (1.0 - (-2.0f64).exp())).abs() < 1e-12);
//! ```

pub mod expm;
pub mod kernel;
pub mod lti;
pub mod ode;
pub mod sim;
pub mod stepinfo;

/// The roads that [`sim::simulate_road`] drives over.
pub use sprung_road as road;
