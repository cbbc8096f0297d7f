//! The one formatter of numbers in messages: [`num`].
//!
//! Every error, warning and note that shows a user a computed or given number (a real
//! part, a stiffness, a norm, a frequency) prints it through [`num`], so that a message
//! never holds a 450-digit integer part (`{:.4}` of `1e300`) or a `0.000000` that hides a
//! real part of `3e-17`. Tables and CSV keep their own fixed layouts; exact round-trip
//! values (emitted literals, JSON) are not messages and do not use it.
//!
//! The rule, **4 significant digits**, trailing zeros dropped:
//! - magnitudes in `[1e-3, 1e6)` in plain decimal: `1.175`, `-0.02`, `21000`, `150000`;
//! - anything else in scientific notation, mantissa in `[1, 10)`, exponent without `+` or
//!   leading zeros: `1e85`, `2.2e82`, `9.09e-13`, `-3.2e-17`, `1.5e6`;
//! - `0`, `inf`, `-inf` and `NaN` as such.
//!
//! It lives in `sprung-exact`, the crate below everything, because every crate that writes
//! messages depends on it already or may: `model-dsl` and `codegen` do, and the numeric
//! crates (`sprung-lti`, `sprung-ride`) may, since it is not the front end (the tree check
//! of `.ci/run` forbids `syn`, `quote`, `prettyplease`, `proc-macro2`, `model-dsl` and
//! `codegen` in their trees, and `sprung-exact` depends on none of them).
//!
//! ```
//! use exact::fmt::num;
//! assert_eq!(num(-1.1750001).to_string(), "-1.175");
//! assert_eq!(num(4.5448e282).to_string(), "4.545e282");
//! assert_eq!(num(9.0909e-13).to_string(), "9.091e-13");
//! assert_eq!(format!("real part {} > 0", num(3.2e-17)), "real part 3.2e-17 > 0");
//! ```

use std::fmt;

/// A number as a message prints it (see the module docs); make one with [`num`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

/// `x` as a message prints it: 4 significant digits, plain in `[1e-3, 1e6)`, else
/// scientific (see the module docs).
pub fn num(x: f64) -> Num {
    Num(x)
}

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_nan() {
            return f.write_str("NaN");
        }
        if x.is_infinite() {
            return f.write_str(if x > 0.0 { "inf" } else { "-inf" });
        }
        if x == 0.0 {
            return f.write_str("0");
        }
        // `{:.3e}` rounds once to 4 significant digits: "d.ddde<exp>".
        let s = format!("{:.3e}", x.abs());
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        let mut digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
        while digits.len() > 1 && digits.ends_with('0') {
            digits.pop();
        }
        let sign = if x < 0.0 { "-" } else { "" };
        let out = if (-3..6).contains(&exp) {
            if exp >= 0 {
                let int_len = exp as usize + 1;
                if digits.len() <= int_len {
                    format!("{digits}{}", "0".repeat(int_len - digits.len()))
                } else {
                    format!("{}.{}", &digits[..int_len], &digits[int_len..])
                }
            } else {
                format!("0.{}{digits}", "0".repeat((-exp - 1) as usize))
            }
        } else if digits.len() > 1 {
            format!("{}.{}e{exp}", &digits[..1], &digits[1..])
        } else {
            format!("{digits}e{exp}")
        };
        write!(f, "{sign}{out}")
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn four_significant_digits_plain_or_scientific() {
        for (x, s) in [
            (0.0, "0"),
            (-0.0, "0"),
            (1.0, "1"),
            (-1.175, "-1.175"),
            (1.17549, "1.175"),
            (0.02, "0.02"),
            (0.001, "0.001"),
            (0.000999, "9.99e-4"),
            (21000.0, "21000"),
            (150000.0, "150000"),
            (999_999.0, "1e6"),
            (1.5e6, "1.5e6"),
            (1e85, "1e85"),
            (2.2e82, "2.2e82"),
            (9.0909e-13, "9.091e-13"),
            (3.2e-17, "3.2e-17"),
            (f64::MAX, "1.798e308"),
            (f64::MIN_POSITIVE, "2.225e-308"),
            (5e-324, "4.941e-324"),
            (12.345_67, "12.35"),
            (99.996, "100"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(num(x).to_string(), s, "{x:e}");
        }
    }

    #[test]
    fn never_long() {
        let mut x = 1e-320;
        while x < 1e308 {
            for y in [x, -x, 1.2345678 * x] {
                let s = num(y).to_string();
                assert!(s.len() <= 11, "{y:e}: {s}");
                let back: f64 = s.parse().unwrap();
                assert!(((back - y) / y).abs() < 1e-3, "{y:e}: {s}");
            }
            x *= 7.3;
        }
    }
}
