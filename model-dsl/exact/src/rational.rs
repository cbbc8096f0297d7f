//! Exact rational numbers on `i128`, with checked arithmetic.
//!
//! Written by hand rather than taken from `num-rational`: that crate panics on overflow,
//! and a model file must never make the program panic. Every operation here returns
//! `None` on overflow instead, and the callers turn that into a diagnostic. The
//! coefficients of vehicle models are small (products of a few lever arms and integers),
//! so `i128` leaves a margin of some thirty orders of magnitude.
//!
//! Speed matters here: the derivation of a full-car model does thousands of these
//! operations. So the greatest common divisor is a hand-written binary (Stein) gcd on
//! `u64` whenever the operands fit (`%` on `i128` is a slow library call), integers and
//! zeros take short paths without any gcd, products and sums of coprime denominators
//! are built already reduced instead of being reduced again, and products of operands
//! that fit in `i64` skip the 128-bit overflow check (they cannot overflow). Every path
//! is checked against the plain textbook algorithm in the unit tests.

use std::cmp::Ordering;
use std::fmt;

/// An exact rational number `n / d` in lowest terms with `d > 0`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Rational {
    n: i128,
    d: i128,
}

/// The binary (Stein) gcd of two unsigned integers of one type: one body for `u64` and
/// `u128`.
macro_rules! stein {
    ($a:expr, $b:expr) => {{
        let (a, b) = ($a, $b);
        if a == 0 {
            return b;
        }
        if b == 0 {
            return a;
        }
        let shift = (a | b).trailing_zeros();
        let (mut a, mut b) = (a >> a.trailing_zeros(), b);
        loop {
            b >>= b.trailing_zeros();
            if a > b {
                std::mem::swap(&mut a, &mut b);
            }
            b -= a;
            if b == 0 {
                return a << shift;
            }
        }
    }};
}

/// Greatest common divisor of `|a|` and `|b|` (`gcd(0, 0) == 0`), by the binary (Stein)
/// algorithm: shifts and subtractions instead of `%`, which on `i128` is a library call
/// costing tens of instructions per step. On `u64` when both fit (the common case: model
/// coefficients are small), on `u128` otherwise.
pub(crate) fn gcd_u128(a: u128, b: u128) -> u128 {
    if let (Ok(a), Ok(b)) = (u64::try_from(a), u64::try_from(b)) {
        return u128::from(gcd_u64(a, b));
    }
    stein!(a, b)
}

/// [`gcd_u128`] on `u64`.
fn gcd_u64(a: u64, b: u64) -> u64 {
    stein!(a, b)
}

/// `a * b`, `None` on overflow; a plain 64-bit multiplication when both fit in `i64`.
fn mul(a: i128, b: i128) -> Option<i128> {
    match (i64::try_from(a), i64::try_from(b)) {
        (Ok(x), Ok(y)) => Some(i128::from(x) * i128::from(y)),
        _ => a.checked_mul(b),
    }
}

/// `a / g` for a divisor `g > 0` of `a`; a 64-bit division when both fit in `i64`.
fn div(a: i128, g: i128) -> i128 {
    if g == 1 {
        return a;
    }
    match (i64::try_from(a), i64::try_from(g)) {
        (Ok(x), Ok(y)) => i128::from(x / y),
        _ => a / g,
    }
}

/// `gcd(|a|, |b|)` for a numerator `a` and a denominator `b > 0`: positive, and at most
/// `b`, so it fits in `i128`.
fn gcd_nd(a: i128, b: i128) -> i128 {
    if b == 1 || a == 1 || a == -1 {
        return 1;
    }
    // `b > 0`, so the gcd divides it and is at most `b <= i128::MAX`.
    i128::try_from(gcd_u128(a.unsigned_abs(), b.unsigned_abs())).unwrap_or(1)
}

impl Rational {
    /// Zero.
    pub const ZERO: Rational = Rational { n: 0, d: 1 };
    /// One.
    pub const ONE: Rational = Rational { n: 1, d: 1 };

    /// `n / d` in lowest terms; `None` when `d == 0` or on overflow.
    pub fn new(n: i128, d: i128) -> Option<Rational> {
        if d == 1 {
            return Some(Rational { n, d });
        }
        if d == 0 {
            return None;
        }
        if n == 0 {
            return Some(Rational::ZERO);
        }
        // Reduce the magnitudes as unsigned numbers, so that `i128::MIN` is no special case,
        // then put the sign back on the numerator.
        let (un, ud) = (n.unsigned_abs(), d.unsigned_abs());
        let g = gcd_u128(un, ud);
        let (un, ud) = (un / g, ud / g);
        let n = if (n < 0) != (d < 0) {
            0i128.checked_sub_unsigned(un)?
        } else {
            i128::try_from(un).ok()?
        };
        Some(Rational {
            n,
            d: i128::try_from(ud).ok()?,
        })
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
        if self.d == 1 && o.d == 1 {
            return Some(Rational::int(self.n.checked_add(o.n)?));
        }
        if self.n == 0 {
            return Some(o);
        }
        if o.n == 0 {
            return Some(self);
        }
        if self.d == o.d {
            return Rational::new(self.n.checked_add(o.n)?, self.d);
        }
        let g = gcd_nd(self.d, o.d);
        if g == 1 {
            // Coprime denominators: `(a d + c b) / (b d)` is already in lowest terms.
            let n = mul(self.n, o.d)?.checked_add(mul(o.n, self.d)?)?;
            return Some(Rational {
                n,
                d: mul(self.d, o.d)?,
            });
        }
        let l = mul(self.d / g, o.d)?;
        let a = mul(self.n, l / self.d)?;
        let b = mul(o.n, l / o.d)?;
        Rational::new(a.checked_add(b)?, l)
    }

    /// `self - o`, `None` on overflow.
    pub fn checked_sub(self, o: Rational) -> Option<Rational> {
        self.checked_add(o.checked_neg()?)
    }

    /// `self * o`, `None` on overflow.
    pub fn checked_mul(self, o: Rational) -> Option<Rational> {
        if self.d == 1 && o.d == 1 {
            return Some(Rational::int(mul(self.n, o.n)?));
        }
        if self.n == 0 || o.n == 0 {
            return Some(Rational::ZERO);
        }
        // Cancel crosswise first; with both operands in lowest terms the product
        // `(a/g1 * c/g2) / (b/g2 * d/g1)` is then in lowest terms too.
        let g1 = gcd_nd(self.n, o.d);
        let g2 = gcd_nd(o.n, self.d);
        let n = mul(div(self.n, g1), div(o.n, g2))?;
        let d = mul(div(self.d, g2), div(o.d, g1))?;
        Some(Rational { n, d })
    }

    /// `1 / self`, `None` for zero.
    pub fn checked_recip(self) -> Option<Rational> {
        match self.n.cmp(&0) {
            Ordering::Greater => Some(Rational {
                n: self.d,
                d: self.n,
            }),
            Ordering::Less => Some(Rational {
                n: self.d.checked_neg()?,
                d: self.n.checked_neg()?,
            }),
            Ordering::Equal => None,
        }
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

    /// Euclid's gcd with `%`, the textbook reference for [`gcd_u128`].
    fn ref_gcd(mut a: u128, mut b: u128) -> u128 {
        while b != 0 {
            let t = a % b;
            a = b;
            b = t;
        }
        a
    }

    /// The textbook `n / d`: divide both by the gcd, then make the denominator positive.
    fn ref_new(n: i128, d: i128) -> Option<Rational> {
        if d == 0 {
            return None;
        }
        if n == 0 {
            return Some(Rational::ZERO);
        }
        let g = ref_gcd(n.unsigned_abs(), d.unsigned_abs());
        let Ok(g) = i128::try_from(g) else {
            // Only gcd(i128::MIN, i128::MIN) = 2^127: the quotient is one.
            return Some(Rational::ONE);
        };
        let (mut n, mut d) = (n / g, d / g);
        if d < 0 {
            n = n.checked_neg()?;
            d = d.checked_neg()?;
        }
        Some(Rational { n, d })
    }

    /// The textbook sum: common denominator, then reduce.
    fn ref_add(a: Rational, b: Rational) -> Option<Rational> {
        let g = i128::try_from(ref_gcd(a.d.unsigned_abs(), b.d.unsigned_abs())).ok()?;
        let l = (a.d / g).checked_mul(b.d)?;
        let x = a.n.checked_mul(l / a.d)?;
        let y = b.n.checked_mul(l / b.d)?;
        ref_new(x.checked_add(y)?, l)
    }

    /// The textbook product: cancel crosswise, multiply, reduce again.
    fn ref_mul(a: Rational, b: Rational) -> Option<Rational> {
        let g1 = i128::try_from(ref_gcd(a.n.unsigned_abs(), b.d.unsigned_abs()))
            .ok()?
            .max(1);
        let g2 = i128::try_from(ref_gcd(b.n.unsigned_abs(), a.d.unsigned_abs()))
            .ok()?
            .max(1);
        let n = (a.n / g1).checked_mul(b.n / g2)?;
        let d = (a.d / g2).checked_mul(b.d / g1)?;
        ref_new(n, d)
    }

    /// Numbers at the edges: zero, one, the `i64` and `i128` boundaries, big powers.
    fn edge_ints() -> Vec<i128> {
        let mut v = vec![
            0,
            1,
            2,
            3,
            6,
            10,
            12,
            1000,
            1 << 62,
            i128::from(i64::MAX) - 1,
            i128::from(i64::MAX),
            i128::from(i64::MAX) + 1,
            1 << 64,
            3i128.pow(40),
            10i128.pow(30),
            1 << 100,
            (1 << 100) * 3,
            i128::MAX - 1,
            i128::MAX,
        ];
        let neg: Vec<i128> = v.iter().map(|x| -x).collect();
        v.extend(neg);
        v.extend([i128::from(i64::MIN), i128::from(i64::MIN) - 1, i128::MIN]);
        v
    }

    fn edge_rationals() -> Vec<Rational> {
        let ints = edge_ints();
        let mut out = Vec::new();
        for &n in &ints {
            for &d in &ints {
                if let Some(r) = ref_new(n, d) {
                    out.push(r);
                }
            }
        }
        out.sort_by_key(|r| (r.n, r.d));
        out.dedup();
        out
    }

    #[test]
    fn binary_gcd_matches_euclid() {
        let mut vals: Vec<u128> = edge_ints().iter().map(|x| x.unsigned_abs()).collect();
        vals.extend([u128::MAX, u128::MAX - 1, u128::from(u64::MAX), 1u128 << 127]);
        // A few pseudo-random values with shared factors, from a fixed LCG.
        let mut x: u128 = 0x1234_5678_9abc_def0;
        for _ in 0..200 {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            vals.push(x >> (x % 120) as u32);
            vals.push((x >> 64) * 360);
        }
        for &a in &vals {
            for &b in &vals {
                assert_eq!(gcd_u128(a, b), ref_gcd(a, b), "gcd({a}, {b})");
            }
        }
    }

    #[test]
    fn fast_paths_match_the_textbook_algorithms() {
        let ints = edge_ints();
        for &n in &ints {
            for &d in &ints {
                assert_eq!(Rational::new(n, d), ref_new(n, d), "new({n}, {d})");
            }
        }
        let rs = edge_rationals();
        for &a in &rs {
            assert_eq!(a.checked_recip(), ref_new(a.d, a.n), "recip({a})");
            for &b in &rs {
                assert_eq!(a.checked_add(b), ref_add(a, b), "{a} + {b}");
                assert_eq!(a.checked_mul(b), ref_mul(a, b), "{a} * {b}");
                let ord = match (a.n.checked_mul(b.d), b.n.checked_mul(a.d)) {
                    (Some(x), Some(y)) => x.cmp(&y),
                    _ => a.to_f64().total_cmp(&b.to_f64()),
                };
                assert_eq!(a.cmp(&b), ord, "cmp({a}, {b})");
            }
        }
        // Overflow is None, never a panic or a wrong value.
        let max = Rational::int(i128::MAX);
        let min = Rational::int(i128::MIN);
        assert_eq!(max.checked_mul(Rational::int(2)), None);
        assert_eq!(min.checked_mul(Rational::int(-1)), None);
        assert_eq!(min.checked_neg(), None);
        assert_eq!(min.checked_add(Rational::int(-1)), None);
        assert_eq!(min.checked_recip(), Rational::new(-1, i128::MIN));
        assert_eq!(Rational::new(1, i128::MIN), None);
        assert_eq!(Rational::new(i128::MIN, i128::MIN), Some(Rational::ONE));
        assert_eq!(
            Rational::new(i128::MIN, 2),
            Some(Rational::int(i128::MIN / 2))
        );
        let big = Rational::int(i128::from(i64::MAX));
        assert_eq!(
            big.checked_mul(big),
            Some(Rational::int(i128::from(i64::MAX) * i128::from(i64::MAX)))
        );
        let tiny = Rational::new(1, i128::MAX).unwrap();
        assert_eq!(tiny.checked_mul(tiny), None);
        assert_eq!(tiny.checked_add(Rational::new(1, 2).unwrap()), None);
        assert_eq!(tiny.checked_mul(max), Some(Rational::ONE));
    }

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
