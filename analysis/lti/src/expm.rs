//! The one guarded matrix exponential of the workspace.
//!
//! Every exponential that sprung computes (the ZOH and FOH discretisations of [`crate::lti`],
//! the exact step responses of [`crate::stepinfo`], and the build-time `PHI`, `GAMMA` that
//! `codegen` emits) goes through [`expm`]. It is nalgebra's scaling and squaring with Padé
//! approximants ([`nalgebra::DMatrix::exp`]) behind two guards:
//!
//! - a **non-finite entry** is refused (nalgebra's norm estimates of an infinite matrix
//!   ask for `u64::MAX` squarings: the call never returns);
//! - a **1-norm above [`MAX_NORM`] = 2^50 ≈ 1.1e15** is refused. The entries of `A dt` are
//!   rounded to one part in 2^52, so at a norm of 2^50 the angle an oscillating mode turns
//!   through in one step is uncertain by about a quarter of a radian: no algorithm can give
//!   a meaningful exponential beyond it. The bound also caps the work: nalgebra squares
//!   `ceil(log2(norm / 4.25))` times plus a few, at most 50 squarings here, and its
//!   estimates of `||A^10||^(1/10)` stay far from overflow (an unguarded norm above ~1e30
//!   overflows them, and above ~1e77 the estimates are infinite and the squarings never
//!   end: the hang of a stiffness of 1e85).
//!
//! The error says why; the caller says which matrix (the ZOH discretisation of a model at
//! its step) and what to change, a smaller step or the parameters that make `A` so large.

use nalgebra::DMatrix;

use sprung_exact::fmt::num;

/// The largest 1-norm of a matrix whose exponential [`expm`] computes: `2^50`.
pub const MAX_NORM: f64 = 1_125_899_906_842_624.0;

/// Why [`expm`] refused a matrix.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ExpmError {
    /// An entry is NaN or infinite.
    #[error("the matrix has a non-finite entry")]
    NonFinite,
    /// The 1-norm is above [`MAX_NORM`].
    #[error("its 1-norm is {}, above 2^50 = {} (at that size the rounding of its entries alone leaves an oscillation's phase over the step undetermined)", num(*.norm), num(MAX_NORM))]
    TooLarge {
        /// The 1-norm (largest absolute column sum).
        norm: f64,
    },
    /// The exponential overflowed (a growing mode over a long step).
    #[error("the exponential overflows (a mode grows by more than 1e308 over the step)")]
    Overflow,
}

/// The 1-norm of a matrix: its largest absolute column sum (NaN if an entry is NaN).
pub fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, |a: f64, b| if b.is_nan() { b } else { a.max(b) })
}

/// `e^m`, refused when `m` has a non-finite entry or a 1-norm above [`MAX_NORM`] (see the
/// module docs), and when the result is not finite.
///
/// # Errors
/// [`ExpmError`]: why the exponential was not computed.
pub fn expm(m: &DMatrix<f64>) -> Result<DMatrix<f64>, ExpmError> {
    if m.iter().any(|x| !x.is_finite()) {
        return Err(ExpmError::NonFinite);
    }
    let norm = norm1(m);
    if norm > MAX_NORM {
        return Err(ExpmError::TooLarge { norm });
    }
    let e = m.exp();
    if e.iter().any(|x| !x.is_finite()) {
        return Err(ExpmError::Overflow);
    }
    Ok(e)
}

/// `Phi = e^(A dt)` and `Gamma = int_0^dt e^(A s) ds B` from one exponential of the
/// augmented matrix `[[A, B], [0, 0]] dt`: the zero-order hold of [`crate::lti::Lti::zoh`]
/// and of the build-time discretisation that `codegen` emits (one definition).
///
/// # Errors
/// [`ExpmError`] from [`expm`].
pub fn zoh_matrices(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), ExpmError> {
    let n = a.nrows();
    let m = b.ncols();
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = expm(&aug)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_nalgebra_inside_the_bound() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.4]);
        assert_eq!(expm(&a).unwrap(), a.exp());
        let (phi, gamma) = zoh_matrices(&a, &DMatrix::from_element(2, 1, 1.0), 0.01).unwrap();
        assert_eq!(phi, (&a * 0.01).exp());
        assert_eq!(gamma.shape(), (2, 1));
    }

    #[test]
    fn refuses_non_finite_and_huge_matrices_at_once() {
        let mut a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e85, -1.0]);
        match expm(&a) {
            Err(ExpmError::TooLarge { norm }) => assert_eq!(norm, 1e85),
            other => panic!("{other:?}"),
        }
        a[(1, 0)] = f64::INFINITY;
        assert_eq!(expm(&a), Err(ExpmError::NonFinite));
        a[(1, 0)] = f64::NAN;
        assert_eq!(expm(&a), Err(ExpmError::NonFinite));
        // Just above and just below the bound.
        let big = DMatrix::from_row_slice(2, 2, &[-MAX_NORM * 1.01, 0.0, 0.0, -1.0]);
        assert!(matches!(expm(&big), Err(ExpmError::TooLarge { .. })));
        let edge = DMatrix::from_row_slice(2, 2, &[-MAX_NORM, 0.0, 0.0, -1.0]);
        let e = expm(&edge).unwrap();
        // Computed (in at most ~50 squarings), though the slow entry is only roughly
        // e^-1 at that norm: the rounding the bound is about.
        assert_eq!(e[(0, 0)], 0.0);
        assert!(e[(1, 1)] > 0.3 && e[(1, 1)] < 0.45, "{}", e[(1, 1)]);
    }

    #[test]
    fn a_growing_exponential_that_overflows_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[800.0, 0.0, 0.0, 1.0]);
        assert_eq!(expm(&a), Err(ExpmError::Overflow));
    }

    #[test]
    fn the_message_names_the_norm_in_engineering_notation() {
        let e = ExpmError::TooLarge { norm: 2.2e82 };
        let s = e.to_string();
        assert!(s.contains("2.2e82"), "{s}");
        assert!(s.contains("1.126e15"), "{s}");
    }

    #[test]
    fn the_discretisations_say_which_matrix_and_what_to_change() {
        use crate::lti::{Lti, LtiError};
        let m = |x: f64| DMatrix::from_element(1, 1, x);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e85, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1e85]);
        let lti = Lti::new(a, b, DMatrix::from_row_slice(1, 2, &[1.0, 0.0]), m(0.0)).unwrap();
        for r in [lti.zoh(1e-3), lti.foh(1e-3)] {
            let e = r.unwrap_err();
            assert!(matches!(e, LtiError::Exponential { .. }), "{e:?}");
            let s = e.to_string();
            assert!(s.contains("dt = 0.001 s") && s.contains("1e82"), "{s}");
            assert!(s.contains("expected a smaller step dt"), "{s}");
        }
    }
}
