//! # sprung-ride: what a suspension engineer asks of a vehicle
//!
//! Ride analyses of a numeric [`vehicle::Vehicle`] (its state space and the names and
//! places of its parts): modes named after what moves ([`modes`], [`labels`]), frequency
//! responses ([`frf`]), random-road output spectra ([`spectral`]), ISO 2631-1 comfort,
//! suspension travel and tyre load ([`comfort`]), parameter sweeps ([`sweep`]), and the
//! time responses and step metrics of models with nonlinear elements (tyre lift-off,
//! stops, asymmetric and tabulated dampers: [`nonlinear`], [`nlstep`], their laws from
//! `sprung-laws`). It
//! stands on `sprung-lti` (state spaces, simulation, step metrics) and `sprung-road`
//! (profiles), and knows nothing of the language or the derivation: `analysis` builds a
//! vehicle from a derived model, a user's crate may build one from its own numbers.
//!
//! A quarter car written as numbers, its modes and its response to a road:
//!
//! ```
//! use nalgebra::DMatrix;
//! use sprung_ride::vehicle::*;
//! use sprung_ride::{lti::Lti, modes, road, sim};
//! // M q'' + C q' + K q = F y: a 500 kg body on 50 kg wheel, ks 20 kN/m, cs 2 kN s/m,
//! // kt 200 kN/m.
//! let (ms, mu, ks, cs, kt) = (500.0, 50.0, 2e4, 2e3, 2e5);
//! let m = DMatrix::from_row_slice(2, 2, &[ms, 0.0, 0.0, mu]);
//! let k = DMatrix::from_row_slice(2, 2, &[ks, -ks, -ks, ks + kt]);
//! let c = DMatrix::from_row_slice(2, 2, &[cs, -cs, -cs, cs]);
//! let f = DMatrix::from_row_slice(2, 1, &[0.0, kt]);
//! let mi = m.clone().try_inverse().unwrap();
//! let mut a = DMatrix::zeros(4, 4);
//! a.view_mut((0, 2), (2, 2)).fill_with_identity();
//! a.view_mut((2, 0), (2, 2)).copy_from(&(-&mi * &k));
//! a.view_mut((2, 2), (2, 2)).copy_from(&(-&mi * &c));
//! let mut b = DMatrix::zeros(4, 1);
//! b.view_mut((2, 0), (2, 1)).copy_from(&(&mi * &f));
//! let mut lti = Lti::new(a.clone(), b.clone(), DMatrix::identity(2, 4), DMatrix::zeros(2, 1)).unwrap();
//! lti.outputs = vec!["xs".into(), "xu".into()];
//! let coord = |name: &str, owner| Coord { name: name.into(), kind: DofKind::Heave, owner };
//! let car = Vehicle {
//!     name: "quarter".into(),
//!     params: vec![],
//!     coords: vec![coord("xs", Owner::Body(0)), coord("xu", Owner::Mass(0))],
//!     bodies: vec![Body { name: "body".into(), heave: Some(0), roll: None, pitch: None }],
//!     roads: vec![RoadInput { name: "y".into(), x: 0.0, y: 0.0, placed: false }],
//!     elements: vec![Element {
//!         name: "tyre".into(),
//!         kind: ElementKind::Tyre,
//!         stretch: vec![(Var::Road(0), 1.0), (Var::Coord(1), -1.0)],
//!         angular: false,
//!         stiffness: Some(kt),
//!         damping: None,
//!     }],
//!     outputs: vec![],
//!     vel_inputs: vec![],
//!     m, c, k, a, b,
//!     cy: DMatrix::zeros(0, 4),
//!     dy: DMatrix::zeros(0, 1),
//!     gravity: vec![-ms, -mu],
//!     lti,
//! };
//!
//! // Body bounce near 1 Hz, wheel hop near 10 Hz, named after what moves.
//! let modes = modes::modes(&car, false).unwrap();
//! assert_eq!(modes.modes.len(), 2);
//! let (bounce, hop) = (&modes.modes[0], &modes.modes[1]);
//! assert!(bounce.frequency_hz > 0.9 && bounce.frequency_hz < 1.1);
//! assert!(hop.frequency_hz > 9.0 && hop.frequency_hz < 11.0);
//! assert_eq!(hop.label, "wheel hop xu");
//!
//! // A 5 cm step at 10 m/s: the body settles on the new road level.
//! let step = road::parse("step:0.05").unwrap();
//! let r = sim::simulate_road(&car.placement(), &car.lti, &step, &[0], &Default::default()).unwrap();
//! assert!((r.y[0].last().unwrap() - 0.05).abs() < 1e-4);
//! ```

pub mod comfort;
pub mod frf;
pub mod inputs;
pub mod labels;
pub mod modes;
pub mod nlcomfort;
pub mod nlstep;
pub mod nonlinear;
pub mod spectral;
pub mod sweep;
pub mod vehicle;

pub use sprung_lti::{kernel, lti, ode, sim, stepinfo};
pub use sprung_road as road;
