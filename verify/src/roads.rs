//! The deterministic road formulas of the thesis's chapter 4, as printed and corrected.
//!
//! Eq. 4.1 (rectangular cleat) is right as printed. Eq. 4.2 (cosine bump) is printed as
//! `z = 1 - a cos(8 pi t)` on `0 < x < L`: it is written in time `t` while its support is
//! in distance `x`, its frequency `8 pi` ignores the length `L`, it has no height `H`
//! (the `H` defined below it is never used), `a` is never defined, and unless `a = 1` it
//! jumps at both ends. The corrected bump (REFERENCES.md section 6, the harmonic form) is
//! `z = (H/2) (1 - cos(2 pi x / L))` on `0 <= x <= L`, zero elsewhere, with `x = v t`.

use std::f64::consts::PI;

/// Eq. 4.1 as printed: `H` if `0 < x < L`, else `0` (correct).
pub fn rectangular_cleat(x: f64, h: f64, l: f64) -> f64 {
    if 0.0 < x && x < l {
        h
    } else {
        0.0
    }
}

/// Eq. 4.2 as printed: `(1 - a cos(8 pi t))` if `0 < x < L`, else `0`.
pub fn cosine_bump_printed(x: f64, t: f64, a: f64, l: f64) -> f64 {
    if 0.0 < x && x < l {
        1.0 - a * (8.0 * PI * t).cos()
    } else {
        0.0
    }
}

/// The corrected cosine bump: `(H/2)(1 - cos(2 pi x / L))` on `[0, L]`, zero elsewhere.
pub fn cosine_bump(x: f64, h: f64, l: f64) -> f64 {
    if (0.0..=l).contains(&x) {
        0.5 * h * (1.0 - (2.0 * PI * x / l).cos())
    } else {
        0.0
    }
}
