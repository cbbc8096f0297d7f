//! Comparison helpers: a relative distance between matrices, the list of entries where two
//! matrices differ, and a small deterministic random generator for generic parameters.

use nalgebra::DMatrix;

/// Largest absolute entry of a matrix, ignoring non-finite entries.
pub fn max_abs(a: &DMatrix<f64>) -> f64 {
    a.iter()
        .filter(|x| x.is_finite())
        .fold(0.0, |m, x| m.max(x.abs()))
}

/// `max |a - b| / max(max |b|, max |a|)`: the distance of `a` from `b` relative to the
/// matrix norm (the max-entry norm). Zero when both are zero; infinite when the shapes
/// differ or an entry is not finite.
pub fn rel_dist(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    if a.shape() != b.shape() {
        return f64::INFINITY;
    }
    let scale = max_abs(a).max(max_abs(b));
    let mut d: f64 = 0.0;
    for (x, y) in a.iter().zip(b.iter()) {
        if !x.is_finite() || !y.is_finite() {
            return f64::INFINITY;
        }
        d = d.max((x - y).abs());
    }
    if d == 0.0 {
        0.0
    } else {
        d / scale
    }
}

/// The entries (1-based `(row, column)`, as the thesis numbers them) where `printed`
/// differs from `derived` by more than `1e-12` of the larger matrix norm. A non-finite
/// entry (the marker of a symbol the thesis never defines) always differs.
///
/// # Panics
/// If the shapes differ (a test bug, not an input).
pub fn differing(printed: &DMatrix<f64>, derived: &DMatrix<f64>) -> Vec<(usize, usize)> {
    assert_eq!(printed.shape(), derived.shape(), "shapes differ");
    let tol = 1e-12 * max_abs(printed).max(max_abs(derived));
    let mut out = Vec::new();
    for i in 0..printed.nrows() {
        for j in 0..printed.ncols() {
            let (p, d) = (printed[(i, j)], derived[(i, j)]);
            if !p.is_finite() || !d.is_finite() || (p - d).abs() > tol {
                out.push((i + 1, j + 1));
            }
        }
    }
    out
}

/// The workspace's seeded generator (`sprung_exact::rng::SplitMix64`): deterministic generic
/// parameter values for tests that must not depend on a seed file (the errata tests).
pub use sprung_exact::rng::SplitMix64 as Rng;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differing_lists_one_based_entries_and_undefined_symbols() {
        let d = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]);
        let mut p = d.clone();
        assert!(differing(&p, &d).is_empty());
        p[(0, 1)] = -2.0;
        p[(1, 1)] = f64::NAN;
        assert_eq!(differing(&p, &d), vec![(1, 2), (2, 2)]);
        // Rounding-level differences are not differences.
        let mut q = d.clone();
        q[(1, 0)] += 1e-15;
        assert!(differing(&q, &d).is_empty());
    }

    #[test]
    fn rel_dist_is_relative_to_the_matrix_norm() {
        let a = DMatrix::from_row_slice(1, 2, &[100.0, 1.0]);
        let b = DMatrix::from_row_slice(1, 2, &[100.0, 2.0]);
        assert_eq!(rel_dist(&a, &b), 0.01);
        assert_eq!(rel_dist(&a, &a), 0.0);
        assert_eq!(rel_dist(&a, &DMatrix::zeros(2, 1)), f64::INFINITY);
        let n = DMatrix::from_row_slice(1, 2, &[100.0, f64::NAN]);
        assert_eq!(rel_dist(&n, &a), f64::INFINITY);
    }

    #[test]
    fn rng_is_deterministic_and_in_range() {
        let (mut a, mut b) = (Rng::new(42), Rng::new(42));
        for _ in 0..1000 {
            let x = a.range(2.0, 3.0);
            assert_eq!(x, b.range(2.0, 3.0));
            assert!((2.0..3.0).contains(&x));
        }
        assert_ne!(Rng::new(1).next_f64(), Rng::new(2).next_f64());
    }
}
