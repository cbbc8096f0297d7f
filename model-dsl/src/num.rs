//! Exact rational numbers on `i128`, with checked arithmetic.
//!
//! Written by hand rather than taken from `num-rational`: that crate panics on overflow,
//! and a model file must never make the program panic. Every operation here returns
//! `None` on overflow instead, and the callers turn that into a diagnostic. The
//! coefficients of vehicle models are small (products of a few lever arms and integers),
//! so `i128` leaves a margin of some thirty orders of magnitude.

use std::cmp::Ordering;
use std::fmt;

/// An exact rational number `n / d` in lowest terms with `d > 0`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Rational {
    n: i128,
    d: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

impl Rational {
    /// Zero.
    pub const ZERO: Rational = Rational { n: 0, d: 1 };
    /// One.
    pub const ONE: Rational = Rational { n: 1, d: 1 };

    /// `n / d` in lowest terms; `None` when `d == 0` or on overflow.
    pub fn new(n: i128, d: i128) -> Option<Rational> {
        if d == 0 {
            return None;
        }
        let g = gcd(n, d);
        let (mut n, mut d) = if g == 0 { (0, 1) } else { (n / g, d / g) };
        if d < 0 {
            n = n.checked_neg()?;
            d = d.checked_neg()?;
        }
        Some(Rational { n, d })
    }

    /// The integer `n`.
    pub const fn int(n: i128) -> Rational {
        Rational { n, d: 1 }
    }

    /// Numerator (carries the sign).
    pub fn numer(self) -> i128 {
        self.n
    }

    /// Denominator (always positive).
    pub fn denom(self) -> i128 {
        self.d
    }

    /// Whether this is zero.
    pub fn is_zero(self) -> bool {
        self.n == 0
    }

    /// Whether this is one.
    pub fn is_one(self) -> bool {
        self.n == 1 && self.d == 1
    }

    /// Whether this is an integer.
    pub fn is_integer(self) -> bool {
        self.d == 1
    }

    /// `self + o`, `None` on overflow.
    pub fn checked_add(self, o: Rational) -> Option<Rational> {
        if self.d == o.d {
            return Rational::new(self.n.checked_add(o.n)?, self.d);
        }
        let g = gcd(self.d, o.d);
        let l = (self.d / g).checked_mul(o.d)?;
        let a = self.n.checked_mul(l / self.d)?;
        let b = o.n.checked_mul(l / o.d)?;
        Rational::new(a.checked_add(b)?, l)
    }

    /// `self - o`, `None` on overflow.
    pub fn checked_sub(self, o: Rational) -> Option<Rational> {
        self.checked_add(o.checked_neg()?)
    }

    /// `self * o`, `None` on overflow.
    pub fn checked_mul(self, o: Rational) -> Option<Rational> {
        let g1 = gcd(self.n, o.d).max(1);
        let g2 = gcd(o.n, self.d).max(1);
        let n = (self.n / g1).checked_mul(o.n / g2)?;
        let d = (self.d / g2).checked_mul(o.d / g1)?;
        Rational::new(n, d)
    }

    /// `1 / self`, `None` for zero.
    pub fn checked_recip(self) -> Option<Rational> {
        Rational::new(self.d, self.n)
    }

    /// `self / o`, `None` for division by zero or overflow.
    pub fn checked_div(self, o: Rational) -> Option<Rational> {
        self.checked_mul(o.checked_recip()?)
    }

    /// `-self`, `None` on overflow.
    pub fn checked_neg(self) -> Option<Rational> {
        Some(Rational {
            n: self.n.checked_neg()?,
            d: self.d,
        })
    }

    /// `self ^ e` for any integer `e`; `None` on overflow or `0 ^ negative`.
    pub fn checked_pow(self, e: i32) -> Option<Rational> {
        let base = if e < 0 { self.checked_recip()? } else { self };
        let mut acc = Rational::ONE;
        for _ in 0..e.unsigned_abs() {
            acc = acc.checked_mul(base)?;
        }
        Some(acc)
    }

    /// Absolute value.
    pub fn abs(self) -> Rational {
        Rational {
            n: self.n.saturating_abs(),
            d: self.d,
        }
    }

    /// Nearest `f64`.
    pub fn to_f64(self) -> f64 {
        if self.d == 1 {
            return self.n as f64;
        }
        self.n as f64 / self.d as f64
    }

    /// Parses the decimal digits of a literal such as `20000`, `0.75`, `1e-3` or `2.5E5`
    /// exactly; `None` when it does not fit.
    pub fn parse_decimal(text: &str) -> Option<Rational> {
        let text = text.replace('_', "");
        let (mantissa, exp) = match text.find(['e', 'E']) {
            Some(i) => (&text[..i], text[i + 1..].parse::<i32>().ok()?),
            None => (text.as_str(), 0),
        };
        let (int, frac) = match mantissa.find('.') {
            Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
            None => (mantissa, ""),
        };
        if int.is_empty() && frac.is_empty() {
            return None;
        }
        if !int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()) {
            return None;
        }
        let mut n: i128 = 0;
        for b in int.bytes().chain(frac.bytes()) {
            n = n.checked_mul(10)?.checked_add(i128::from(b - b'0'))?;
        }
        let scale = exp.checked_sub(i32::try_from(frac.len()).ok()?)?;
        let ten = Rational::int(10).checked_pow(scale)?;
        Rational::int(n).checked_mul(ten)
    }
}

impl Default for Rational {
    fn default() -> Self {
        Rational::ZERO
    }
}

impl Ord for Rational {
    fn cmp(&self, o: &Self) -> Ordering {
        // Cross-multiplication can overflow for huge values; fall back to floats then.
        match (self.n.checked_mul(o.d), o.n.checked_mul(self.d)) {
            (Some(a), Some(b)) => a.cmp(&b),
            _ => self.to_f64().total_cmp(&o.to_f64()),
        }
    }
}

impl PartialOrd for Rational {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.d == 1 {
            write!(f, "{}", self.n)
        } else {
            write!(f, "{}/{}", self.n, self.d)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(Rational::parse_decimal("0.75"), Rational::new(3, 4));
        assert_eq!(Rational::parse_decimal("1e-3"), Rational::new(1, 1000));
        assert_eq!(
            Rational::parse_decimal("2.5E5"),
            Some(Rational::int(250_000))
        );
        assert_eq!(Rational::parse_decimal("1.2"), Rational::new(6, 5));
        assert_eq!(
            Rational::parse_decimal("20_000"),
            Some(Rational::int(20_000))
        );
        assert_eq!(Rational::parse_decimal("1e99"), None);
        assert_eq!(Rational::parse_decimal("."), None);
    }

    #[test]
    fn arithmetic_reduces_and_checks_overflow() {
        let a = Rational::new(1, 6).unwrap();
        let b = Rational::new(1, 3).unwrap();
        assert_eq!(a.checked_add(b), Rational::new(1, 2));
        assert_eq!(a.checked_mul(b), Rational::new(1, 18));
        assert_eq!(b.checked_div(a), Some(Rational::int(2)));
        assert_eq!(Rational::int(i128::MAX).checked_add(Rational::ONE), None);
        assert_eq!(Rational::ZERO.checked_recip(), None);
        assert_eq!(Rational::new(2, -4), Rational::new(-1, 2));
        assert!(Rational::new(-1, 2).unwrap() < Rational::new(1, 3).unwrap());
        assert_eq!(
            Rational::new(3, 2).unwrap().checked_pow(-2),
            Rational::new(4, 9)
        );
    }
}
