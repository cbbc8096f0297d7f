//! Physical dimensions of parameters and of the quantities elements act on.
//!
//! A dimension is a vector of integer exponents of kilogram, metre and second. Radians
//! are dimensionless (an angle times a lever arm is a length, as in `z = x + y*phi`),
//! so `N m/rad` and `N m` are the same dimension, while `N/m` (a translational
//! stiffness) and `N m/rad` (a rotational one) differ, which is the check that matters.

use std::fmt;

/// Exponents of kg, m, s.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    /// Exponent of the kilogram.
    pub kg: i8,
    /// Exponent of the metre.
    pub m: i8,
    /// Exponent of the second.
    pub s: i8,
}

impl Dim {
    /// Dimensionless (also radians).
    pub const ONE: Dim = Dim { kg: 0, m: 0, s: 0 };
    /// Mass, kg.
    pub const MASS: Dim = Dim { kg: 1, m: 0, s: 0 };
    /// Length, m.
    pub const LENGTH: Dim = Dim { kg: 0, m: 1, s: 0 };
    /// Time, s.
    pub const TIME: Dim = Dim { kg: 0, m: 0, s: 1 };
    /// Moment of inertia, kg m^2.
    pub const INERTIA: Dim = Dim { kg: 1, m: 2, s: 0 };
    /// Force, N.
    pub const FORCE: Dim = Dim { kg: 1, m: 1, s: -2 };
    /// Energy, J = N m.
    pub const ENERGY: Dim = Dim { kg: 1, m: 2, s: -2 };

    /// `self * o`. (A named method rather than `std::ops::Mul`, kept for the callers
    /// that use it; the lint that asks for the trait is allowed here.)
    #[allow(clippy::should_implement_trait)]
    pub fn mul(self, o: Dim) -> Dim {
        Dim {
            kg: self.kg.saturating_add(o.kg),
            m: self.m.saturating_add(o.m),
            s: self.s.saturating_add(o.s),
        }
    }

    /// `self / o`.
    #[allow(clippy::should_implement_trait)]
    pub fn div(self, o: Dim) -> Dim {
        self.mul(o.powi(-1))
    }

    /// `self ^ e`.
    pub fn powi(self, e: i32) -> Dim {
        let e = e.clamp(-100, 100) as i8;
        Dim {
            kg: self.kg.saturating_mul(e),
            m: self.m.saturating_mul(e),
            s: self.s.saturating_mul(e),
        }
    }

    /// The stiffness dimension of a spring whose stretch has dimension `self`:
    /// energy per stretch squared (N/m for a length, N m/rad for an angle).
    pub fn stiffness_for(self) -> Dim {
        Dim::ENERGY.div(self.powi(2))
    }

    /// The damping dimension of a damper whose stretch has dimension `self`:
    /// power per stretch-rate squared (N s/m for a length, N m s/rad for an angle).
    pub fn damping_for(self) -> Dim {
        self.stiffness_for().mul(Dim::TIME)
    }

    /// The force dimension acting along a stretch of dimension `self`
    /// (N for a length, N m for an angle).
    pub fn force_for(self) -> Dim {
        Dim::ENERGY.div(self)
    }

    /// A readable SI spelling: `N/m`, `N s/m`, `N m/rad` (for angles when `angle` is set),
    /// `kg m^2`, ...
    pub fn spell(self) -> String {
        let named = [
            (Dim::ONE, "1"),
            (Dim::MASS, "kg"),
            (Dim::LENGTH, "m"),
            (Dim::TIME, "s"),
            (Dim::INERTIA, "kg m^2"),
            (Dim::FORCE, "N"),
            (Dim::ENERGY, "N m"),
            (Dim { kg: 1, m: 0, s: -2 }, "N/m"),
            (Dim { kg: 1, m: 0, s: -1 }, "N s/m"),
            (Dim { kg: 1, m: 2, s: -1 }, "N m s/rad"),
            (Dim { kg: 0, m: 1, s: -1 }, "m/s"),
            (Dim { kg: 0, m: 1, s: -2 }, "m/s^2"),
            (Dim { kg: 0, m: 0, s: -1 }, "1/s"),
            (Dim { kg: 0, m: 0, s: -2 }, "1/s^2"),
        ];
        if let Some((_, n)) = named.iter().find(|(d, _)| *d == self) {
            return (*n).to_string();
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (e, u) in [(self.kg, "kg"), (self.m, "m"), (self.s, "s")] {
            let part = |e: i8| {
                if e == 1 {
                    u.to_string()
                } else {
                    format!("{u}^{e}")
                }
            };
            match e.cmp(&0) {
                std::cmp::Ordering::Greater => num.push(part(e)),
                std::cmp::Ordering::Less => den.push(part(-e)),
                std::cmp::Ordering::Equal => {}
            }
        }
        let num = if num.is_empty() {
            "1".to_string()
        } else {
            num.join(" ")
        };
        if den.is_empty() {
            num
        } else {
            format!("{num}/{}", den.join(" "))
        }
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.spell())
    }
}

/// The unit symbols a model file may use, all SI and unscaled.
pub const UNIT_SYMBOLS: &[(&str, Dim)] = &[
    ("kg", Dim::MASS),
    ("m", Dim::LENGTH),
    ("s", Dim::TIME),
    ("N", Dim::FORCE),
    ("J", Dim::ENERGY),
    ("W", Dim { kg: 1, m: 2, s: -3 }),
    ("Hz", Dim { kg: 0, m: 0, s: -1 }),
    ("rad", Dim::ONE),
    ("1", Dim::ONE),
];

/// The dimension of a unit symbol.
pub fn symbol(name: &str) -> Option<Dim> {
    UNIT_SYMBOLS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, d)| *d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stiffness_and_damping_dimensions() {
        assert_eq!(Dim::LENGTH.stiffness_for().spell(), "N/m");
        assert_eq!(Dim::ONE.stiffness_for().spell(), "N m");
        assert_eq!(Dim::LENGTH.damping_for().spell(), "N s/m");
        assert_eq!(Dim::LENGTH.force_for(), Dim::FORCE);
        assert_eq!(Dim { kg: 0, m: 1, s: -3 }.spell(), "m/s^3");
    }
}
