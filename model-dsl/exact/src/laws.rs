//! The exact types as coefficients of the nonlinear laws (`sprung_laws::Coef`): the
//! derivation keeps a law's pieces and switching functions as Laurent polynomials, the
//! table's knots as rationals. Every operation is checked: an overflow is a refusal.

use sprung_laws::Coef;

use crate::{Expr, Rational};

impl Coef for Rational {
    fn zero() -> Rational {
        Rational::ZERO
    }
    fn one() -> Rational {
        Rational::ONE
    }
    fn add(&self, o: &Rational) -> Option<Rational> {
        self.checked_add(*o)
    }
    fn neg(&self) -> Option<Rational> {
        self.checked_neg()
    }
    fn mul(&self, o: &Rational) -> Option<Rational> {
        self.checked_mul(*o)
    }
    fn div(&self, o: &Rational) -> Option<Rational> {
        self.checked_div(*o)
    }
    fn is_zero(&self) -> bool {
        Rational::is_zero(*self)
    }
}

impl Coef for Expr {
    fn zero() -> Expr {
        Expr::zero()
    }
    fn one() -> Expr {
        Expr::one()
    }
    fn add(&self, o: &Expr) -> Option<Expr> {
        Expr::add(self, o).ok()
    }
    fn neg(&self) -> Option<Expr> {
        Expr::neg(self).ok()
    }
    fn mul(&self, o: &Expr) -> Option<Expr> {
        Expr::mul(self, o).ok()
    }
    fn div(&self, o: &Expr) -> Option<Expr> {
        Expr::div(self, o).ok().flatten()
    }
    fn is_zero(&self) -> bool {
        Expr::is_zero(self)
    }
    fn sub(&self, o: &Expr) -> Option<Expr> {
        Expr::sub(self, o).ok()
    }
    fn half(&self) -> Option<Expr> {
        self.scale(Rational::new(1, 2)?).ok()
    }
}

#[cfg(test)]
mod tests {
    use sprung_laws::{Affine, Form, Law};

    use crate::{Expr, Rational};

    /// An asymmetric damper over two parameters: its correction is exactly
    /// `(c - r)/2 |c'|` (the emitter's one product and one `abs`), its linearisation the
    /// mean, exactly.
    #[test]
    fn an_asymmetric_damper_in_exact_coefficients_is_an_abs() {
        let (c, r) = (Expr::param(0).unwrap(), Expr::param(1).unwrap());
        let law: Law<Expr> = Law::Asymmetric {
            compression: c.clone(),
            rebound: r.clone(),
        };
        let half = c
            .sub(&r)
            .unwrap()
            .scale(Rational::new(1, 2).unwrap())
            .unwrap();
        let mean = c
            .add(&r)
            .unwrap()
            .scale(Rational::new(1, 2).unwrap())
            .unwrap();
        assert_eq!(law.linearisation().unwrap().1, mean);
        let one = Expr::one();
        match law.correction_form().unwrap() {
            Form::Abs { scale, g } => {
                assert_eq!(scale, half);
                assert_eq!(g, Affine::new(Expr::zero(), Expr::zero(), one));
            }
            f => panic!("{f:?}"),
        }
    }
}
