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
//! use sprung_exact::fmt::num;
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

/// The span of named positive values for a message, when the largest is more than 1e3
/// times the smallest: `` masses and inertias from `xu` = 50 to `xs` = 1e300 (a ratio of
/// 2e298) ``. `None` for fewer than two positive values or a narrower span. The one form
/// of "from ... to ..." in messages (the modes' ill-conditioned message, the mass matrix's).
pub fn span(what: &str, values: &[(&str, f64)]) -> Option<String> {
    let pos = values.iter().filter(|v| v.1 > 0.0 && v.1.is_finite());
    let lo = pos.clone().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let hi = pos.max_by(|a, b| a.1.total_cmp(&b.1))?;
    let ratio = hi.1 / lo.1;
    (ratio > 1e3).then(|| {
        let ratio = if ratio.is_finite() {
            format!("a ratio of {}", num(ratio))
        } else {
            format!("a ratio above {}, beyond double precision", num(f64::MAX))
        };
        format!(
            "{what} from `{}` = {} to `{}` = {} ({ratio})",
            lo.0,
            num(lo.1),
            hi.0,
            num(hi.1),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::{num, span};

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
    fn spans_name_the_extremes() {
        assert_eq!(
            span("masses", &[("xu", 50.0), ("xs", 1e300), ("z", 0.0)]).as_deref(),
            Some("masses from `xu` = 50 to `xs` = 1e300 (a ratio of 2e298)")
        );
        // A ratio beyond f64 prints as such, not as a 325-digit number.
        assert_eq!(
            span("masses", &[("xs", 5e-324), ("xu", 50.0)]).as_deref(),
            Some("masses from `xs` = 4.941e-324 to `xu` = 50 (a ratio above 1.798e308, beyond double precision)")
        );
        assert_eq!(span("masses", &[("a", 1.0), ("b", 999.0)]), None);
        assert_eq!(span("masses", &[("a", 1.0)]), None);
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
