//! The exact expression type: sums of monomials in the parameters with rational
//! coefficients, negative powers allowed (a Laurent polynomial), so that `kR/w^2` is exact.
//!
//! Written by hand rather than taken from a computer-algebra crate: the derivation needs
//! only addition, multiplication and division by monomials of such sums, and a general
//! CAS (symplex, say) costs three orders of magnitude more time and compile time for
//! them. The representation is canonical, so equality is structural, and printing is
//! deterministic:
//! - a monomial is a list of `(parameter index, non-zero exponent)` sorted by index;
//! - an expression is a list of `(monomial, non-zero coefficient)` sorted by monomial.
//!
//! Parameters are ordered as declared in the model file, so `kf + ktf + kR/w^2` prints
//! in the order a reader of the file expects. All arithmetic is checked: on overflow of
//! the `i128` coefficients an [`Overflow`] error comes back, never a panic.
//!
//! The derivation is dominated by small products (a stiffness times two lever arms) and
//! by products with a monomial (`1/m_i` times a row of `K`), so those have short paths:
//! a product with a single term is taken term by term and re-sorted (never merged: a
//! monomial factor cannot make two monomials equal), and [`Expr::add_product`] adds
//! `r * a * b` into a sum in place, without building the product first. The unit tests
//! check both against the plain product. An expression of one term (most matrix entries)
//! keeps it inline, with no allocation.

use std::fmt;

use crate::Rational;
use smallvec::{smallvec, SmallVec};

/// A monomial: `(parameter index, exponent)` sorted by index, exponents non-zero.
pub type Mono = SmallVec<[(u16, i16); 4]>;

/// The terms of an expression: one term is kept inline (most entries of the matrices
/// are a single monomial), more on the heap.
type Terms = SmallVec<[(Mono, Rational); 1]>;

/// An exact sum of monomials with rational coefficients. See the module docs.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Expr {
    terms: Terms,
}

/// Exact arithmetic overflowed (a coefficient or an exponent out of range).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("exact arithmetic overflowed (a coefficient beyond 1e38 or an exponent beyond 32767)")]
pub struct Overflow;

type R<T> = Result<T, Overflow>;

fn mono_mul(a: &Mono, b: &Mono) -> R<Mono> {
    let mut out = Mono::new();
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        if j >= b.len() || (i < a.len() && a[i].0 < b[j].0) {
            out.push(a[i]);
            i += 1;
        } else if i >= a.len() || b[j].0 < a[i].0 {
            out.push(b[j]);
            j += 1;
        } else {
            let e = a[i].1.checked_add(b[j].1).ok_or(Overflow)?;
            if e != 0 {
                out.push((a[i].0, e));
            }
            i += 1;
            j += 1;
        }
    }
    Ok(out)
}

impl Expr {
    /// Zero.
    pub fn zero() -> Expr {
        Expr {
            terms: Terms::new(),
        }
    }

    /// A rational constant.
    pub fn constant(r: Rational) -> Expr {
        if r.is_zero() {
            return Expr::zero();
        }
        Expr {
            terms: smallvec![(Mono::new(), r)],
        }
    }

    /// One.
    pub fn one() -> Expr {
        Expr::constant(Rational::ONE)
    }

    /// The parameter with index `i`.
    pub fn param(i: usize) -> R<Expr> {
        let i = u16::try_from(i).map_err(|_| Overflow)?;
        let mut m = Mono::new();
        m.push((i, 1));
        Ok(Expr {
            terms: smallvec![(m, Rational::ONE)],
        })
    }

    /// Whether this is zero.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The terms, in canonical order.
    pub fn terms(&self) -> &[(Mono, Rational)] {
        &self.terms
    }

    /// The value when this is a constant.
    pub fn as_constant(&self) -> Option<Rational> {
        match self.terms.as_slice() {
            [] => Some(Rational::ZERO),
            [(m, c)] if m.is_empty() => Some(*c),
            _ => None,
        }
    }

    /// The single term when this is a non-zero monomial.
    pub fn as_monomial(&self) -> Option<(&Mono, Rational)> {
        match self.terms.as_slice() {
            [(m, c)] => Some((m, *c)),
            _ => None,
        }
    }

    /// `self + o`.
    pub fn add(&self, o: &Expr) -> R<Expr> {
        let mut out = Terms::with_capacity(self.terms.len() + o.terms.len());
        let (mut i, mut j) = (0, 0);
        let (a, b) = (&self.terms, &o.terms);
        while i < a.len() || j < b.len() {
            if j >= b.len() || (i < a.len() && a[i].0 < b[j].0) {
                out.push(a[i].clone());
                i += 1;
            } else if i >= a.len() || b[j].0 < a[i].0 {
                out.push(b[j].clone());
                j += 1;
            } else {
                let c = a[i].1.checked_add(b[j].1).ok_or(Overflow)?;
                if !c.is_zero() {
                    out.push((a[i].0.clone(), c));
                }
                i += 1;
                j += 1;
            }
        }
        Ok(Expr { terms: out })
    }

    /// `self += o`, in place (no new allocation when `o` is a single term, the common
    /// case when energies are accumulated element by element).
    pub fn add_assign(&mut self, o: &Expr) -> R<()> {
        if let [(m, c)] = o.terms.as_slice() {
            match self.terms.binary_search_by(|(x, _)| x.cmp(m)) {
                Ok(i) => {
                    let sum = self.terms[i].1.checked_add(*c).ok_or(Overflow)?;
                    if sum.is_zero() {
                        self.terms.remove(i);
                    } else {
                        self.terms[i].1 = sum;
                    }
                }
                Err(i) => self.terms.insert(i, (m.clone(), *c)),
            }
            return Ok(());
        }
        if self.terms.is_empty() {
            self.terms.clone_from(&o.terms);
        } else if !o.terms.is_empty() {
            *self = self.add(o)?;
        }
        Ok(())
    }

    /// Adds the single term `c * m` in place (the sum stays canonical).
    fn add_term(&mut self, m: Mono, c: Rational) -> R<()> {
        match self.terms.binary_search_by(|(x, _)| x.cmp(&m)) {
            Ok(i) => {
                let sum = self.terms[i].1.checked_add(c).ok_or(Overflow)?;
                if sum.is_zero() {
                    self.terms.remove(i);
                } else {
                    self.terms[i].1 = sum;
                }
            }
            Err(i) => self.terms.insert(i, (m, c)),
        }
        Ok(())
    }

    /// `self += r * a * b`, in place: the products go straight into the sum, with no
    /// temporary expression, when they are few (the common case: an element's stiffness
    /// times two lever arms); larger products take the general [`Expr::mul`].
    pub fn add_product(&mut self, a: &Expr, b: &Expr, r: Rational) -> R<()> {
        if a.is_zero() || b.is_zero() || r.is_zero() {
            return Ok(());
        }
        if a.terms.len().saturating_mul(b.terms.len()) > 8 {
            let p = a.mul(b)?.scale(r)?;
            return self.add_assign(&p);
        }
        for (ma, ca) in &a.terms {
            let car = if r.is_one() {
                *ca
            } else {
                ca.checked_mul(r).ok_or(Overflow)?
            };
            for (mb, cb) in &b.terms {
                let c = car.checked_mul(*cb).ok_or(Overflow)?;
                self.add_term(mono_mul(ma, mb)?, c)?;
            }
        }
        Ok(())
    }

    /// `self = -self`, in place.
    pub fn neg_in_place(&mut self) -> R<()> {
        for (_, c) in &mut self.terms {
            *c = c.checked_neg().ok_or(Overflow)?;
        }
        Ok(())
    }

    /// `-self`.
    pub fn neg(&self) -> R<Expr> {
        let terms = self
            .terms
            .iter()
            .map(|(m, c)| Ok((m.clone(), c.checked_neg().ok_or(Overflow)?)))
            .collect::<R<Terms>>()?;
        Ok(Expr { terms })
    }

    /// `self - o`.
    pub fn sub(&self, o: &Expr) -> R<Expr> {
        self.add(&o.neg()?)
    }

    /// `r * self`.
    pub fn scale(&self, r: Rational) -> R<Expr> {
        if r.is_zero() {
            return Ok(Expr::zero());
        }
        if r.is_one() {
            return Ok(self.clone());
        }
        let terms = self
            .terms
            .iter()
            .map(|(m, c)| Ok((m.clone(), c.checked_mul(r).ok_or(Overflow)?)))
            .collect::<R<Terms>>()?;
        Ok(Expr { terms })
    }

    /// `self * o`.
    pub fn mul(&self, o: &Expr) -> R<Expr> {
        if self.is_zero() || o.is_zero() {
            return Ok(Expr::zero());
        }
        if let Some(c) = o.as_constant() {
            return self.scale(c);
        }
        if let Some(c) = self.as_constant() {
            return o.scale(c);
        }
        if let [(m, c)] = o.terms.as_slice() {
            return self.mul_monomial(m, *c);
        }
        if let [(m, c)] = self.terms.as_slice() {
            return o.mul_monomial(m, *c);
        }
        let mut terms = Terms::with_capacity(self.terms.len().saturating_mul(o.terms.len()));
        for (ma, ca) in &self.terms {
            for (mb, cb) in &o.terms {
                terms.push((mono_mul(ma, mb)?, ca.checked_mul(*cb).ok_or(Overflow)?));
            }
        }
        terms.sort_by(|x, y| x.0.cmp(&y.0));
        // Merge equal monomials in place, dropping the ones that cancel.
        let mut w = 0;
        for k in 0..terms.len() {
            if w > 0 && terms[w - 1].0 == terms[k].0 {
                let c = terms[w - 1].1.checked_add(terms[k].1).ok_or(Overflow)?;
                terms[w - 1].1 = c;
            } else {
                if w > 0 && terms[w - 1].1.is_zero() {
                    w -= 1;
                }
                terms.swap(w, k);
                w += 1;
            }
        }
        if w > 0 && terms[w - 1].1.is_zero() {
            w -= 1;
        }
        terms.truncate(w);
        Ok(Expr { terms })
    }

    /// `self * c m` for one term: term by term, then re-sorted (multiplying by a
    /// monomial can change the order of two monomials, never make two equal).
    fn mul_monomial(&self, m: &Mono, c: Rational) -> R<Expr> {
        let mut terms = Terms::with_capacity(self.terms.len());
        for (ma, ca) in &self.terms {
            terms.push((mono_mul(ma, m)?, ca.checked_mul(c).ok_or(Overflow)?));
        }
        if terms.len() > 1 {
            terms.sort_unstable_by(|x, y| x.0.cmp(&y.0));
        }
        Ok(Expr { terms })
    }

    /// `self / o` when `o` is a non-zero monomial; `None` when it is not.
    pub fn div(&self, o: &Expr) -> R<Option<Expr>> {
        let Some((m, c)) = o.as_monomial() else {
            return Ok(None);
        };
        let inv: Mono = m
            .iter()
            .map(|&(i, e)| Ok((i, e.checked_neg().ok_or(Overflow)?)))
            .collect::<R<_>>()?;
        let inv = Expr {
            terms: smallvec![(inv, c.checked_recip().ok_or(Overflow)?)],
        };
        self.mul(&inv).map(Some)
    }

    /// `self ^ n`; a negative `n` needs a monomial (else `None`).
    pub fn pow(&self, n: i32) -> R<Option<Expr>> {
        let base = if n < 0 {
            match Expr::one().div(self)? {
                Some(b) => b,
                None => return Ok(None),
            }
        } else {
            self.clone()
        };
        let mut acc = Expr::one();
        for _ in 0..n.unsigned_abs() {
            acc = acc.mul(&base)?;
        }
        Ok(Some(acc))
    }

    /// Evaluates at parameter values.
    pub fn eval(&self, v: &[f64]) -> f64 {
        let mut s = 0.0;
        for (m, c) in &self.terms {
            let mut t = c.to_f64();
            for &(i, e) in m {
                t *= v
                    .get(i as usize)
                    .copied()
                    .unwrap_or(f64::NAN)
                    .powi(i32::from(e));
            }
            s += t;
        }
        s
    }

    /// The parameters this expression uses, sorted.
    pub fn params(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .terms
            .iter()
            .flat_map(|(m, _)| m.iter().map(|&(i, _)| i as usize))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Plain-text form with parameter names: `kf + ktf + kR/w^2`.
    pub fn display<'a>(&'a self, names: &'a [&'a str]) -> Display<'a> {
        Display {
            e: self,
            names,
            latex: false,
        }
    }

    /// LaTeX form: `k_{f} + k_{tf} + \frac{k_{R}}{w^{2}}`.
    pub fn latex<'a>(&'a self, names: &'a [&'a str]) -> Display<'a> {
        Display {
            e: self,
            names,
            latex: true,
        }
    }
}

/// A printable view of an [`Expr`] with names.
pub struct Display<'a> {
    e: &'a Expr,
    names: &'a [&'a str],
    latex: bool,
}

/// The LaTeX spelling of a parameter or coordinate name: the first letter (or the part
/// before `_`) is the symbol, the rest its subscript. A Greek name is its letter; a
/// subscript or symbol of several letters is a label, set upright (`\mathrm`), as ISO
/// 80000-2 sets descriptive indices; one letter or digits stay as they are: `kR` ->
/// `k_{R}`, `ktf` -> `k_{\mathrm{tf}}`, `m_seat` -> `m_{\mathrm{seat}}`, `gap_bump` ->
/// `\mathrm{gap}_{\mathrm{bump}}`, `x12` -> `x_{12}`, `phi` -> `\phi`, `theta_f` ->
/// `\theta_{f}`.
pub fn latex_name(name: &str) -> String {
    const GREEK: &[&str] = &[
        "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
        "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
        "omega",
    ];
    let part = |p: &str| -> String {
        if GREEK.contains(&p) {
            format!("\\{p}")
        } else if p.chars().count() <= 1 || p.chars().all(|c| c.is_ascii_digit()) {
            p.to_string()
        } else {
            format!("\\mathrm{{{}}}", p.replace('_', "\\_"))
        }
    };
    if GREEK.contains(&name) {
        return format!("\\{name}");
    }
    let (head, tail) = match name.split_once('_') {
        Some((h, t)) => (h.to_string(), t.to_string()),
        None => {
            let mut cs = name.chars();
            let first: String = cs.next().map(String::from).unwrap_or_default();
            (first, cs.collect())
        }
    };
    if tail.is_empty() {
        part(&head)
    } else {
        format!("{}_{{{}}}", part(&head), part(&tail))
    }
}

/// The LaTeX of `coef` times the factor `v` (a variable or a product of them, already in
/// LaTeX): `v` for 1, `-v` for -1, a sum in `\left( \right)`, else `coef v`: the one
/// spelling of a term that the energies and the nonlinear laws share.
pub fn latex_term(coef: &Expr, names: &[&str], v: &str) -> String {
    let t = coef.latex(names).to_string();
    match t.as_str() {
        "1" => v.to_string(),
        "-1" => format!("-{v}"),
        _ if t
            .get(1..)
            .is_some_and(|r| r.contains(" + ") || r.contains(" - ")) =>
        {
            format!("\\left({t}\\right) {v}")
        }
        _ => format!("{t} {v}"),
    }
}

impl fmt::Display for Display<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.e.terms.is_empty() {
            return f.write_str("0");
        }
        for (k, (m, c)) in self.e.terms.iter().enumerate() {
            let neg = c.numer() < 0;
            match (k, neg) {
                (0, true) => f.write_str("-")?,
                (0, false) => {}
                (_, true) => f.write_str(" - ")?,
                (_, false) => f.write_str(" + ")?,
            }
            let c = c.abs();
            let name = |i: u16| {
                let n = self.names.get(i as usize).copied().unwrap_or("?");
                if self.latex {
                    latex_name(n)
                } else {
                    n.to_string()
                }
            };
            let pow = |i: u16, e: i16| {
                if e == 1 {
                    name(i)
                } else if self.latex {
                    format!("{}^{{{e}}}", name(i))
                } else {
                    format!("{}^{e}", name(i))
                }
            };
            let mut num: Vec<String> = Vec::new();
            let mut den: Vec<String> = Vec::new();
            if c.numer() != 1 || m.iter().all(|&(_, e)| e < 0) {
                num.push(c.numer().to_string());
            }
            if c.denom() != 1 {
                den.push(c.denom().to_string());
            }
            for &(i, e) in m {
                if e > 0 {
                    num.push(pow(i, e));
                } else {
                    den.push(pow(i, -e));
                }
            }
            if self.latex {
                let n = num.join(" ");
                if den.is_empty() {
                    f.write_str(&n)?;
                } else {
                    write!(f, "\\frac{{{n}}}{{{}}}", den.join(" "))?;
                }
            } else {
                f.write_str(&num.join("*"))?;
                match den.len() {
                    0 => {}
                    1 => write!(f, "/{}", den[0])?,
                    _ => write!(f, "/({})", den.join("*"))?,
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(i: usize) -> Expr {
        Expr::param(i).unwrap()
    }

    /// The textbook product: every pair of terms, sorted, equal monomials merged, zeros
    /// dropped; the reference for the fast paths of [`Expr::mul`].
    fn ref_mul(a: &Expr, b: &Expr) -> Expr {
        let mut prods = Vec::new();
        for (ma, ca) in &a.terms {
            for (mb, cb) in &b.terms {
                prods.push((mono_mul(ma, mb).unwrap(), ca.checked_mul(*cb).unwrap()));
            }
        }
        prods.sort_by(|x, y| x.0.cmp(&y.0));
        let mut terms = Terms::new();
        for (m, c) in prods {
            match terms.last_mut() {
                Some((lm, lc)) if *lm == m => *lc = lc.checked_add(c).unwrap(),
                _ => terms.push((m, c)),
            }
        }
        terms.retain(|(_, c)| !c.is_zero());
        Expr { terms }
    }

    /// A handful of expressions: zero, constants, monomials with negative powers, sums
    /// whose products cancel or reorder.
    fn samples() -> Vec<Expr> {
        let r = |n, d| Expr::constant(Rational::new(n, d).unwrap());
        let a = p(0);
        let b = p(1);
        let c = p(2);
        let inv_a = Expr::one().div(&a).unwrap().unwrap();
        let ac = a.mul(&c).unwrap();
        let a2 = a.mul(&a).unwrap();
        vec![
            Expr::zero(),
            Expr::one(),
            r(-3, 7),
            a.clone(),
            inv_a.clone(),
            b.sub(&a).unwrap(),
            a.add(&b).unwrap(),
            ac.add(&a2).unwrap(),
            ac.sub(&r(1, 2)).unwrap().add(&inv_a).unwrap(),
            a.add(&b).unwrap().add(&c).unwrap().add(&r(5, 3)).unwrap(),
            b.mul(&inv_a).unwrap().scale(Rational::int(-2)).unwrap(),
        ]
    }

    #[test]
    fn fast_products_match_the_textbook_product() {
        let xs = samples();
        for x in &xs {
            for y in &xs {
                let want = ref_mul(x, y);
                assert_eq!(x.mul(y).unwrap(), want, "{x:?} * {y:?}");
                for r in [
                    Rational::ONE,
                    Rational::int(-1),
                    Rational::new(1, 2).unwrap(),
                ] {
                    for z in &xs {
                        let mut acc = z.clone();
                        acc.add_product(x, y, r).unwrap();
                        assert_eq!(acc, z.add(&want.scale(r).unwrap()).unwrap());
                    }
                }
            }
        }
        // Multiplying by a monomial can reorder terms: (a c + a^2) / a = c + a, sorted.
        let names = ["a", "b", "c"];
        let e = p(0)
            .mul(&p(2))
            .unwrap()
            .add(&p(0).mul(&p(0)).unwrap())
            .unwrap();
        let q = e.div(&p(0)).unwrap().unwrap();
        assert_eq!(q.display(&names).to_string(), "a + c");
        // In-place sums cancel to the canonical zero.
        let mut z = p(0).neg().unwrap();
        z.add_product(&p(0), &Expr::one(), Rational::ONE).unwrap();
        assert!(z.is_zero());
        let mut n = p(0).sub(&p(1)).unwrap();
        n.neg_in_place().unwrap();
        assert_eq!(n.display(&names).to_string(), "-a + b");
        // Overflow in place is an error, not a panic.
        let big = Expr::constant(Rational::int(i128::MAX));
        let mut acc = big.clone();
        assert_eq!(
            acc.add_product(&big, &Expr::one(), Rational::ONE),
            Err(Overflow)
        );
        assert_eq!(big.mul(&big), Err(Overflow));
    }

    #[test]
    fn canonical_and_exact() {
        let names = ["kf", "ktf", "kR", "w"];
        let w2 = p(3).pow(2).unwrap().unwrap();
        let e = p(2)
            .div(&w2)
            .unwrap()
            .unwrap()
            .add(&p(1))
            .unwrap()
            .add(&p(0))
            .unwrap();
        assert_eq!(e.display(&names).to_string(), "kf + ktf + kR/w^2");
        assert_eq!(
            e.latex(&names).to_string(),
            "k_{f} + k_{\\mathrm{tf}} + \\frac{k_{R}}{w^{2}}"
        );
        // (kf - ktf) * (kf + ktf) = kf^2 - ktf^2, the cross terms cancel exactly.
        let d = p(0)
            .sub(&p(1))
            .unwrap()
            .mul(&p(0).add(&p(1)).unwrap())
            .unwrap();
        assert_eq!(d.display(&names).to_string(), "kf^2 - ktf^2");
        // Division by a sum is refused, by a monomial is exact.
        assert!(p(0).div(&d).unwrap().is_none());
        let half = Expr::constant(Rational::new(1, 2).unwrap());
        let x = p(0).mul(&half).unwrap().div(&p(3)).unwrap().unwrap();
        assert_eq!(x.display(&names).to_string(), "kf/(2*w)");
        assert!(x.sub(&x).unwrap().is_zero());
        assert_eq!(x.eval(&[4.0, 0.0, 0.0, 2.0]), 1.0);
    }

    #[test]
    fn negative_and_constant_terms_print() {
        let names = ["a1", "kf"];
        let e = p(0)
            .mul(&p(1))
            .unwrap()
            .neg()
            .unwrap()
            .add(&Expr::constant(Rational::int(3)))
            .unwrap();
        assert_eq!(e.display(&names).to_string(), "3 - a1*kf");
        let inv = Expr::one().div(&p(1)).unwrap().unwrap().neg().unwrap();
        assert_eq!(inv.display(&names).to_string(), "-1/kf");
    }
}
