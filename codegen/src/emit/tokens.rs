//! Token building blocks shared by the item emitters: the scalar precision and its
//! literals, products and quotients of factors, exact expressions and parameter
//! expressions as Rust expressions, doc attributes.
//!
//! Every operator is written by `quote!` where the operands are interpolated (products
//! are joined with `*` by the repetition's separator, indices are unsuffixed literals), so
//! no pass rewrites tokens afterwards.

use std::collections::BTreeMap;

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};
use sprung_dsl::PExpr;

use crate::expr::{Expr, Mono};

/// The scalar precision of one copy of the numeric code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Prec {
    F64,
    F32,
}

impl Prec {
    /// The module and type name, `f64` or `f32`.
    pub(super) fn name(self) -> Ident {
        match self {
            Prec::F64 => format_ident!("f64"),
            Prec::F32 => format_ident!("f32"),
        }
    }

    /// A float literal that round-trips exactly in this precision.
    pub(super) fn lit(self, x: f64) -> TokenStream {
        let neg = x < 0.0;
        let a = x.abs();
        let (text, finite) = match self {
            Prec::F64 => (format!("{a:?}"), a.is_finite()),
            Prec::F32 => (format!("{:?}", a as f32), (a as f32).is_finite()),
        };
        // A value beyond the precision's range (a default of 1e39 in `f32`, say) becomes
        // infinity, which `validate` then refuses at run time: never a panic here.
        let body = if !finite {
            if a.is_nan() {
                quote!(Real::NAN)
            } else {
                quote!(Real::INFINITY)
            }
        } else if a == 0.0 {
            let l = Literal::f64_unsuffixed(0.0);
            quote!(#l)
        } else {
            match text.parse::<Literal>() {
                Ok(l) => quote!(#l),
                Err(_) => quote!(Real::NAN),
            }
        };
        if neg {
            quote!(-#body)
        } else {
            body
        }
    }

    /// The relative threshold below which a mass ratio or a Cholesky pivot counts as
    /// singular: `1e-14` in `f64` (the runtime path's test, about 45 ulp), `1e-6` in `f32`
    /// (about 8 ulp; `1e-14` would sit far below the `f32` epsilon of `1.2e-7`).
    pub(super) fn singular_ratio(self) -> f64 {
        match self {
            Prec::F64 => 1e-14,
            Prec::F32 => 1e-6,
        }
    }
}

/// An index or size as an unsuffixed integer literal (`3`, not `3usize`).
pub(super) fn int(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// `a * b * c`, or `one` for no factor.
pub(super) fn product(factors: &[TokenStream], one: &TokenStream) -> TokenStream {
    match factors.split_first() {
        None => one.clone(),
        Some((first, rest)) => quote!(#first #(* #rest)*),
    }
}

/// `num / den` with the denominator in parentheses when it has more than one factor.
pub(super) fn quotient(num: &[TokenStream], den: &[TokenStream], one: &TokenStream) -> TokenStream {
    let head = product(num, one);
    match den {
        [] => head,
        [d] => quote!(#head / #d),
        _ => {
            let d = product(den, one);
            quote!(#head / (#d))
        }
    }
}

/// Numerator and denominator factors of a monomial over the parameter identifiers.
pub(super) fn mono_factors(m: &Mono, pid: &[Ident]) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let mut num = Vec::new();
    let mut den = Vec::new();
    for &(i, e) in m {
        let id = &pid[i as usize];
        for _ in 0..e.unsigned_abs() {
            if e > 0 {
                num.push(quote!(#id));
            } else {
                den.push(quote!(#id));
            }
        }
    }
    (num, den)
}

/// Whether a monomial is worth a shared local: a degree above one or a negative power.
pub(super) fn is_shared(m: &Mono) -> bool {
    let deg: usize = m.iter().map(|&(_, e)| e.unsigned_abs() as usize).sum();
    deg > 1 || m.iter().any(|&(_, e)| e < 0)
}

/// An exact expression as a Rust expression over the parameter identifiers; monomials in
/// `shared` are read from their locals.
pub(super) fn expr(
    e: &Expr,
    p: Prec,
    pid: &[Ident],
    shared: &BTreeMap<Mono, Ident>,
) -> TokenStream {
    if e.is_zero() {
        return p.lit(0.0);
    }
    let one = p.lit(1.0);
    let mut out = TokenStream::new();
    for (k, (m, c)) in e.terms().iter().enumerate() {
        let neg = c.numer() < 0;
        let c = c.abs();
        let body = if m.is_empty() {
            p.lit(c.to_f64())
        } else {
            let (mut num, den) = match shared.get(m) {
                Some(id) => (vec![quote!(#id)], Vec::new()),
                None => mono_factors(m, pid),
            };
            if !c.is_one() {
                num.insert(0, p.lit(c.to_f64()));
            }
            quotient(&num, &den, &one)
        };
        out.extend(match (k, neg) {
            (0, false) => body,
            (0, true) => quote!(-#body),
            (_, false) => quote!(+ #body),
            (_, true) => quote!(- #body),
        });
    }
    out
}

/// Parenthesises an exact expression with more than one term.
pub(super) fn paren_if_sum(e: &Expr, t: TokenStream) -> TokenStream {
    if e.terms().len() > 1 {
        quote!((#t))
    } else {
        t
    }
}

/// Precedence of a single token or a parenthesised group.
const ATOM: u8 = 4;

/// A parameter expression as a complete Rust expression, parenthesised only where the
/// precedence needs it (the evaluation order is the file's).
pub(super) fn pexpr(e: &PExpr, p: Prec, pid: &[Ident]) -> TokenStream {
    pexpr_prec(e, p, pid).0
}

/// A parameter expression usable as a method receiver: one token, or in parentheses.
pub(super) fn pexpr_atom(e: &PExpr, p: Prec, pid: &[Ident]) -> TokenStream {
    let (t, prec) = pexpr_prec(e, p, pid);
    if prec >= ATOM && t.clone().into_iter().count() == 1 {
        t
    } else {
        quote!((#t))
    }
}

/// Tokens and precedence: 1 sum, 2 product, 3 negation, 4 atom.
fn pexpr_prec(e: &PExpr, p: Prec, pid: &[Ident]) -> (TokenStream, u8) {
    let wrap = |e: &PExpr, min: u8| {
        let (t, prec) = pexpr_prec(e, p, pid);
        if prec < min {
            quote!((#t))
        } else {
            t
        }
    };
    match e {
        PExpr::Num(r) => {
            let v = r.to_f64();
            (p.lit(v), if v < 0.0 { 3 } else { ATOM })
        }
        PExpr::Param(i) => {
            let id = &pid[*i];
            (quote!(#id), ATOM)
        }
        PExpr::Neg(a) => {
            let a = wrap(a, 3);
            (quote!(-#a), 3)
        }
        PExpr::Add(a, b) => {
            let (a, b) = (wrap(a, 1), wrap(b, 2));
            (quote!(#a + #b), 1)
        }
        PExpr::Sub(a, b) => {
            let (a, b) = (wrap(a, 1), wrap(b, 2));
            (quote!(#a - #b), 1)
        }
        PExpr::Mul(a, b) => {
            let (a, b) = (wrap(a, 2), wrap(b, 3));
            (quote!(#a * #b), 2)
        }
        PExpr::Div(a, b) => {
            let (a, b) = (wrap(a, 2), wrap(b, 3));
            (quote!(#a / #b), 2)
        }
        PExpr::Pow(a, k) => {
            let one = p.lit(1.0);
            match k.unsigned_abs() {
                0 => (one, ATOM),
                1 if *k > 0 => pexpr_prec(a, p, pid),
                n => {
                    let f = wrap(a, 3);
                    let fs: Vec<TokenStream> = (0..n).map(|_| f.clone()).collect();
                    let prod = product(&fs, &one);
                    if *k > 0 {
                        (prod, 2)
                    } else if n == 1 {
                        (quote!(#one / #f), 2)
                    } else {
                        (quote!(#one / (#prod)), 2)
                    }
                }
            }
        }
    }
}

/// Model-file prose in a doc comment: brackets are not intra-doc links.
pub(super) fn escape_doc(s: &str) -> String {
    s.replace('[', "\\[").replace(']', "\\]")
}

/// One `#[doc]` line.
pub(super) fn doc(s: &str) -> TokenStream {
    let s = format!(" {}", s.trim());
    quote!(#[doc = #s])
}

/// A multi-line doc, one `#[doc]` per line.
pub(super) fn docs(s: &str) -> TokenStream {
    let mut out = TokenStream::new();
    for line in s.trim().lines() {
        let l = if line.trim().is_empty() {
            String::new()
        } else {
            format!(" {}", line.trim_end())
        };
        out.extend(quote!(#[doc = #l]));
    }
    out
}

/// `&["a", "b"]`.
pub(super) fn str_list(v: &[String]) -> TokenStream {
    quote!(&[#(#v),*])
}

#[cfg(test)]
mod tests {
    use super::*;
    use sprung_dsl::Rational;

    fn ids(names: &[&str]) -> Vec<Ident> {
        names.iter().map(|n| format_ident!("{}", n)).collect()
    }

    #[test]
    fn products_and_quotients_are_joined_at_the_interpolation() {
        let one = quote!(1.0);
        let f = [quote!(a), quote!(b), quote!(c)];
        assert_eq!(product(&f, &one).to_string(), "a * b * c");
        assert_eq!(product(&[], &one).to_string(), "1.0");
        assert_eq!(quotient(&f[..1], &f[1..], &one).to_string(), "a / (b * c)");
        assert_eq!(quotient(&[], &f[2..], &one).to_string(), "1.0 / c");
        assert_eq!(int(3).to_string(), "3");
    }

    #[test]
    fn literals_round_trip_in_their_precision() {
        assert_eq!(Prec::F64.lit(0.1).to_string(), "0.1");
        assert_eq!(Prec::F32.lit(0.1).to_string(), "0.1");
        assert_eq!(Prec::F64.lit(1.0 / 3.0).to_string(), "0.3333333333333333");
        assert_eq!(Prec::F32.lit(1.0 / 3.0).to_string(), "0.33333334");
        assert_eq!(Prec::F64.lit(-2.5).to_string(), "- 2.5");
        assert_eq!(Prec::F32.lit(1e39).to_string(), "Real :: INFINITY");
        assert_eq!(Prec::F64.lit(0.0).to_string(), "0.0");
    }

    #[test]
    fn exact_expressions_read_shared_monomials() {
        // 2 a b / c - a, with a b / c shared.
        let pid = ids(&["a", "b", "c"]);
        let a = Expr::param(0).unwrap();
        let b = Expr::param(1).unwrap();
        let c = Expr::param(2).unwrap();
        let abc = a.mul(&b).unwrap().div(&c).unwrap().unwrap();
        let e = abc.scale(Rational::int(2)).unwrap().sub(&a).unwrap();
        let plain = expr(&e, Prec::F64, &pid, &BTreeMap::new()).to_string();
        assert!(plain.contains("2.0 * a * b / c"), "{plain}");
        assert!(plain.contains("- a"), "{plain}");
        let mut shared = BTreeMap::new();
        let mono = abc.terms()[0].0.clone();
        assert!(is_shared(&mono));
        shared.insert(mono, format_ident!("a_b_per_c"));
        let s = expr(&e, Prec::F64, &pid, &shared).to_string();
        assert!(s.contains("2.0 * a_b_per_c"), "{s}");
        assert!(!is_shared(&a.terms()[0].0));
    }

    #[test]
    fn parameter_expressions_keep_the_files_order_and_precedence() {
        let pid = ids(&["a", "h", "h0"]);
        // a * (h / h0)^2 / 2
        let e = PExpr::Div(
            Box::new(PExpr::Mul(
                Box::new(PExpr::Param(0)),
                Box::new(PExpr::Pow(
                    Box::new(PExpr::Div(
                        Box::new(PExpr::Param(1)),
                        Box::new(PExpr::Param(2)),
                    )),
                    2,
                )),
            )),
            Box::new(PExpr::Num(Rational::int(2))),
        );
        assert_eq!(
            pexpr(&e, Prec::F64, &pid).to_string(),
            "a * ((h / h0) * (h / h0)) / 2.0"
        );
        let inv = PExpr::Pow(Box::new(PExpr::Param(1)), -2);
        assert_eq!(pexpr(&inv, Prec::F32, &pid).to_string(), "1.0 / (h * h)");
        assert_eq!(
            pexpr_atom(&PExpr::Param(0), Prec::F64, &pid).to_string(),
            "a"
        );
        let sum = PExpr::Add(Box::new(PExpr::Param(1)), Box::new(PExpr::Param(2)));
        assert_eq!(pexpr_atom(&sum, Prec::F64, &pid).to_string(), "(h + h0)");
    }

    #[test]
    fn docs_escape_links_and_keep_blank_lines() {
        assert_eq!(escape_doc("a [b]"), "a \\[b\\]");
        let d = docs("one\n\ntwo").to_string();
        assert_eq!(d.matches("doc").count(), 3, "{d}");
    }
}

/// One signed term of a sum and the depth (in dependent floating-point operations) at
/// which its value is ready: `0` for a state or an input, `1` for a product of one.
#[derive(Clone, Debug)]
pub(super) struct Term {
    pub(super) neg: bool,
    pub(super) depth: u32,
    pub(super) tokens: TokenStream,
    /// Whether `tokens` is a sum (then it is parenthesised as an operand).
    compound: bool,
}

impl Term {
    /// A term that is not a sum: a variable, a literal, a product, a call.
    pub(super) fn leaf(neg: bool, depth: u32, tokens: TokenStream) -> Term {
        Term {
            neg,
            depth,
            tokens,
            compound: false,
        }
    }

    fn operand(&self) -> TokenStream {
        let t = &self.tokens;
        if self.compound {
            quote!((#t))
        } else {
            t.clone()
        }
    }
}

/// A signed sum written as the tree of additions whose result is ready earliest: the two
/// terms ready first are added first, again and again (Huffman's rule on depths; ties in
/// the order given, so the output is deterministic). The derivative's stages are bound
/// by the latency of their chains, not by the count of operations: `(x3 - x0) + (j0 x1 +
/// j1 x2)` is ready two additions before `-x0 + j0 x1 + j1 x2 + x3`. `None` for no terms.
pub(super) fn sum_tree(terms: Vec<Term>) -> Option<TokenStream> {
    let mut live: Vec<(usize, Term)> = terms.into_iter().enumerate().collect();
    let mut next = live.len();
    while live.len() > 1 {
        // The two earliest-ready terms, the first given first among equals.
        live.sort_by_key(|(i, t)| (t.depth, *i));
        let (_, a) = live.remove(0);
        let (_, b) = live.remove(0);
        // A negative term goes to the right of a positive one: `b - a`, not `-a + b`.
        let (a, b) = if a.neg && !b.neg { (b, a) } else { (a, b) };
        let (x, y) = (a.operand(), b.operand());
        let tokens = match (a.neg, b.neg) {
            (false, false) | (true, true) => quote!(#x + #y),
            _ => quote!(#x - #y),
        };
        live.push((
            next,
            Term {
                neg: a.neg,
                depth: a.depth.max(b.depth) + 1,
                tokens,
                compound: true,
            },
        ));
        next += 1;
    }
    live.pop().map(|(_, t)| {
        if t.neg {
            let o = t.operand();
            quote!(-#o)
        } else {
            t.tokens
        }
    })
}
