//! # exact: the one exact algebra of sprung
//!
//! Below the language (`sprung-dsl`) and the derivation (`sprung-derivation`), so that both use the
//! same numbers and nothing before `sprung_derivation::Numeric` uses floating point:
//! - [`Rational`]: exact rationals on `i128` with checked arithmetic ([`rational`]);
//! - [`Expr`]: Laurent polynomials in the parameters with rational coefficients, the
//!   entries of every exact matrix ([`expr`]);
//! - [`modp`]: exact evaluation of those polynomials modulo the prime `2^61 - 1` at a point
//!   in general position, and exact ranks there, for the language's structural checks
//!   (rigid-body modes, rank): exact arithmetic where the old checks used floating point
//!   and tolerances;
//! - [`names::did_you_mean`]: the typo suggestion of every "unknown name" message (the one
//!   thing here that is not algebra: it must sit below both the language and the numeric
//!   crates);
//! - [`fmt::num`]: the one formatter of numbers in messages (4 significant digits, plain
//!   or scientific), below every crate that writes a message;
//! - [`rng::SplitMix64`]: the one seeded generator of the workspace (road phases, generic
//!   points, the tests' random parameters).
//!
//! ```
//! use sprung_exact::{Expr, Rational};
//! // kR / w^2 + 2 kR / w^2 - 3 kR / w^2 is exactly zero.
//! let kr = Expr::param(0).unwrap();
//! let w2 = Expr::param(1).unwrap().mul(&Expr::param(1).unwrap()).unwrap();
//! let t = kr.div(&w2).unwrap().unwrap();
//! let sum = t.scale(Rational::int(3)).unwrap().sub(&t.scale(Rational::int(3)).unwrap()).unwrap();
//! assert!(sum.is_zero());
//! ```

pub mod expr;
pub mod fmt;
mod laws;
pub mod modp;
pub mod names;
pub mod rational;
pub mod rng;

pub use expr::{Expr, Mono, Overflow};
pub use rational::Rational;
