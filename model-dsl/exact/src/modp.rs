//! Exact arithmetic modulo the Mersenne prime `p = 2^61 - 1`, for structural checks.
//!
//! Whether a linear combination of coordinates vanishes for *every* parameter value, or
//! what rank a matrix of parameter expressions has for generic values, is a question about
//! polynomials. Evaluating them at one point in general position answers it exactly unless
//! the point lies on the zero set of a non-zero polynomial of the entries; with the point's
//! coordinates drawn from 2^61 residues (a fixed, seeded sequence, so the answer is
//! deterministic), the Schwartz-Zippel bound puts the chance of that below `degree / 2^61`,
//! about `1e-16` for the degrees of vehicle models. Unlike the floating-point evaluation with
//! tolerances it replaces, there is no rounding: equal is equal.
//!
//! Hand-written (about 100 lines): the prime field needs only `+ - * /` and Gaussian
//! elimination, and a big-integer or modular crate would bring far more than that.

use crate::{Expr, Rational};

/// The prime `2^61 - 1`.
pub const P: u64 = (1 << 61) - 1;

/// A residue modulo [`P`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Fp(u64);

impl Fp {
    /// Zero.
    pub const ZERO: Fp = Fp(0);
    /// One.
    pub const ONE: Fp = Fp(1);

    /// The residue of an integer.
    pub fn int(n: i128) -> Fp {
        let r = n.rem_euclid(i128::from(P));
        Fp(r as u64)
    }

    /// The residue of a rational, `None` when its denominator is a multiple of `P`.
    pub fn rational(r: Rational) -> Option<Fp> {
        Fp::int(r.numer()).div(Fp::int(r.denom()))
    }

    /// The residue, in `0..P`.
    pub fn value(self) -> u64 {
        self.0
    }

    /// Whether this is zero.
    pub fn is_zero(self) -> bool {
        self.0 == 0
    }

    /// `self + o`.
    #[allow(clippy::should_implement_trait)]
    pub fn add(self, o: Fp) -> Fp {
        let s = self.0 + o.0;
        Fp(if s >= P { s - P } else { s })
    }

    /// `self - o`.
    #[allow(clippy::should_implement_trait)]
    pub fn sub(self, o: Fp) -> Fp {
        Fp(if self.0 >= o.0 {
            self.0 - o.0
        } else {
            self.0 + P - o.0
        })
    }

    /// `self * o`.
    #[allow(clippy::should_implement_trait)]
    pub fn mul(self, o: Fp) -> Fp {
        let w = u128::from(self.0) * u128::from(o.0);
        // 2^61 = 1 (mod P): fold the high bits onto the low ones.
        let lo = (w as u64) & P;
        let hi = (w >> 61) as u64;
        Fp(lo).add(Fp(hi % P))
    }

    /// `self^e` for `e >= 0`.
    pub fn pow(self, mut e: u64) -> Fp {
        let (mut b, mut r) = (self, Fp::ONE);
        while e > 0 {
            if e & 1 == 1 {
                r = r.mul(b);
            }
            b = b.mul(b);
            e >>= 1;
        }
        r
    }

    /// The inverse, `None` for zero (Fermat: `x^(P-2)`).
    pub fn inv(self) -> Option<Fp> {
        (!self.is_zero()).then(|| self.pow(P - 2))
    }

    /// `self / o`, `None` when `o` is zero.
    #[allow(clippy::should_implement_trait)]
    pub fn div(self, o: Fp) -> Option<Fp> {
        o.inv().map(|i| self.mul(i))
    }
}

/// `n` parameter values in general position: non-zero residues from a fixed seed (a
/// splitmix64 sequence), the same on every run.
pub fn generic_point(n: usize) -> Vec<Fp> {
    let mut s = crate::rng::SplitMix64::new(0x5eed_5eed_5eed_5eed);
    (0..n).map(|_| Fp(1 + s.next_u64() % (P - 1))).collect()
}

/// The value of a Laurent polynomial at a point, `None` when a power of a zero residue is
/// negative or a coefficient's denominator vanishes modulo `P` (neither happens at a
/// [`generic_point`] for coefficients of model files).
pub fn eval(e: &Expr, at: &[Fp]) -> Option<Fp> {
    let mut sum = Fp::ZERO;
    for (mono, c) in e.terms() {
        let mut t = Fp::rational(*c)?;
        for &(i, k) in mono {
            let v = *at.get(usize::from(i))?;
            let f = if k >= 0 {
                v.pow(u64::from(k.unsigned_abs()))
            } else {
                v.inv()?.pow(u64::from(k.unsigned_abs()))
            };
            t = t.mul(f);
        }
        sum = sum.add(t);
    }
    Some(sum)
}

/// A row-echelon basis of the rows' span over the prime field: each basis row has a
/// unit pivot, stored with its column.
pub fn echelon(rows: Vec<Vec<Fp>>) -> Vec<(usize, Vec<Fp>)> {
    let mut basis: Vec<(usize, Vec<Fp>)> = Vec::new();
    for mut r in rows {
        reduce(&basis, &mut r);
        let Some(p) = r.iter().position(|x| !x.is_zero()) else {
            continue;
        };
        let Some(inv) = r[p].inv() else { continue };
        r.iter_mut().for_each(|x| *x = x.mul(inv));
        // Keep earlier rows reduced against the new pivot, so that `reduce` in basis
        // order stays complete.
        for (_, b) in basis.iter_mut() {
            let f = b[p];
            if !f.is_zero() {
                for (x, y) in b.iter_mut().zip(&r) {
                    *x = x.sub(f.mul(*y));
                }
            }
        }
        basis.push((p, r));
    }
    basis
}

/// Subtracts from `r` its components along the basis rows; `true` when nothing remains
/// (the row is in the span).
pub fn reduce(basis: &[(usize, Vec<Fp>)], r: &mut [Fp]) -> bool {
    for (p, b) in basis {
        let f = r[*p];
        if !f.is_zero() {
            for (x, y) in r.iter_mut().zip(b) {
                *x = x.sub(f.mul(*y));
            }
        }
    }
    r.iter().all(|x| x.is_zero())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_arithmetic() {
        let a = Fp::int(-3);
        assert_eq!(a.add(Fp::int(3)), Fp::ZERO);
        assert_eq!(Fp::int(P as i128 - 1).mul(Fp::int(P as i128 - 1)), Fp::ONE);
        let x = Fp::int(123_456_789_012_345);
        assert_eq!(x.mul(x.inv().unwrap()), Fp::ONE);
        assert_eq!(
            Fp::rational(Rational::new(1, 3).unwrap())
                .unwrap()
                .mul(Fp::int(3)),
            Fp::ONE
        );
        assert!(Fp::ZERO.inv().is_none());
        // Against u128 arithmetic on large operands.
        for (a, b) in [
            (P - 1, P - 2),
            (1 << 60, (1 << 60) + 7),
            (987_654_321_987, 123_456_789_123),
        ] {
            let want = (u128::from(a) * u128::from(b) % u128::from(P)) as u64;
            assert_eq!(Fp(a).mul(Fp(b)), Fp(want));
        }
    }

    #[test]
    fn generic_points_are_non_zero_distinct_and_fixed() {
        let g = generic_point(50);
        assert!(g.iter().all(|x| !x.is_zero()));
        let set: std::collections::BTreeSet<u64> = g.iter().map(|x| x.0).collect();
        assert_eq!(set.len(), 50);
        assert_eq!(g, generic_point(50));
    }

    #[test]
    fn exact_zero_and_rank() {
        // b1 / (b1 + 0) - 1 is zero; a - b is not.
        let a = Expr::param(0).unwrap();
        let b = Expr::param(1).unwrap();
        let at = generic_point(2);
        let one = a.div(&a).unwrap().unwrap().sub(&Expr::one()).unwrap();
        assert!(eval(&one, &at).unwrap().is_zero());
        assert!(!eval(&a.sub(&b).unwrap(), &at).unwrap().is_zero());
        // Rows [a, b], [2a, 2b], [0, 1]: rank 2; [a, b] and [2a, 2b] alone: rank 1.
        let v = |e: &Expr| eval(e, &at).unwrap();
        let two = |e: &Expr| e.scale(Rational::int(2)).unwrap();
        let r1 = vec![v(&a), v(&b)];
        let r2 = vec![v(&two(&a)), v(&two(&b))];
        assert_eq!(echelon(vec![r1.clone(), r2.clone()]).len(), 1);
        let basis = echelon(vec![r1, r2, vec![Fp::ZERO, Fp::ONE]]);
        assert_eq!(basis.len(), 2);
        let mut unit = vec![Fp::ONE, Fp::ZERO];
        assert!(reduce(&basis, &mut unit));
    }
}
