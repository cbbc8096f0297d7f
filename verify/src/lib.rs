//! # verify: proofs that the derivation is right
//!
//! The point of this crate is that a user can trust a matrix produced by `codegen` more
//! than one printed in a thesis or a textbook. It holds:
//!
//! - [`reference`](mod@reference): the corrected matrices of the thesis models (quarter car, bicycle car,
//!   half car with both anti-roll-bar models, full car with none, one or two bars) and
//!   their state-space forms, written out entry by entry by hand as functions of the
//!   parameters, independently of `codegen`;
//! - [`printed`]: the thesis's matrices, equations of motion and energies *exactly as
//!   printed* (chapter 3), misprints included, so that tests can prove where the print is
//!   wrong (the list is `verify/ERRATA.md`);
//! - [`roads`]: the road formulas of chapter 4 as printed and as corrected;
//! - [`compare`]: the comparison helpers the tests use (relative distance, differing
//!   entries, random generic parameters).
//!
//! The tests in `verify/tests/` compare the runtime path (`sprung_derivation::evaluate_file`) with
//! the references at thousands of random parameter sets, check closed forms and
//! invariants on every model in `models/`, snapshot the symbolic matrices, and show that
//! mutated models are caught.
//!
//! ```
//! use verify::reference::Qcm;
//! let p = Qcm::default();
//! let r = p.matrices();
//! assert_eq!(r.k[(1, 1)], p.ks + p.kt);
//! ```
//!
//! Nothing here needs a crate beyond `nalgebra`: the references are plain arithmetic, and
//! the pseudo-random generator of [`compare::Rng`] is the workspace's one seeded
//! SplitMix64 (`sprung_exact::rng`), so that the errata tests are deterministic.

pub mod compare;
pub mod printed;
pub mod reference;
pub mod roads;

pub use compare::{differing, rel_dist, Rng};
pub use reference::{Bar, Bcm, Fcm, FcmVariant, Hcm, Mats, Qcm, StateSpace};
