//! The private helpers every precision module carries: checks, vector and matrix
//! operations on fixed-size arrays, the matrix exponential, and (for a coupled mass matrix)
//! a Cholesky solve with a square root (`core` has no `sqrt` without `std`).
//!
//! The matrix helpers write into caller-provided matrices instead of returning new ones,
//! so that the discretisations run in a fixed workspace of four matrices (see `discrete`).

use proc_macro2::TokenStream;
use quote::quote;

use super::tokens::Prec;

/// The helpers of one precision; `cholesky` when the mass matrix is not diagonal.
pub(super) fn items(p: Prec, cholesky: bool) -> TokenStream {
    let mut out = common();
    out.extend(expm(p));
    if cholesky {
        out.extend(cholesky_solve(p));
    }
    out
}

fn common() -> TokenStream {
    quote! {
        /// Whether `x` is finite and positive.
        fn positive(x: Real) -> bool {
            x.is_finite() && x > 0.0
        }

        fn all_finite(v: &[Real]) -> bool {
            v.iter().all(|x| x.is_finite())
        }

        fn abs(x: Real) -> Real {
            if x < 0.0 { -x } else { x }
        }

        /// `x + h k`.
        #[inline]
        fn add_scaled(x: &State, h: Real, k: &State) -> State {
            let mut out = *x;
            for (o, k) in out.iter_mut().zip(k) {
                *o += h * k;
            }
            out
        }

        /// `out = a b` for column-major square matrices.
        fn mat_mul<const N: usize>(a: &[[Real; N]; N], b: &[[Real; N]; N], out: &mut [[Real; N]; N]) {
            for (cc, bc) in out.iter_mut().zip(b) {
                *cc = [0.0; N];
                for (ac, bkj) in a.iter().zip(bc) {
                    for (cij, aik) in cc.iter_mut().zip(ac) {
                        *cij += aik * bkj;
                    }
                }
            }
        }

        /// `x = s x + w y`, element-wise.
        fn mat_add_scaled<const N: usize>(x: &mut [[Real; N]; N], s: Real, w: Real, y: &[[Real; N]; N]) {
            for (xc, yc) in x.iter_mut().zip(y) {
                for (a, b) in xc.iter_mut().zip(yc) {
                    *a = s * *a + w * b;
                }
            }
        }

        /// Adds `w` to the diagonal.
        fn add_identity<const N: usize>(x: &mut [[Real; N]; N], w: Real) {
            for (j, col) in x.iter_mut().enumerate() {
                if let ::core::option::Option::Some(v) = col.get_mut(j) {
                    *v += w;
                }
            }
        }

        /// Solves `q r = p` in place (`p` becomes `r`) by Gaussian elimination without
        /// pivoting. Called only with `q` = the Padé denominator of a matrix of 1-norm at
        /// most 1/2, for which `|| q - I ||_1 < 0.29`: `q` is strictly column diagonally
        /// dominant, so elimination without pivoting is stable and every pivot is non-zero.
        #[allow(clippy::needless_range_loop)]
        fn solve_in_place<const N: usize>(q: &mut [[Real; N]; N], p: &mut [[Real; N]; N]) {
            for k in 0..N {
                let inv = 1.0 / q[k][k];
                for i in (k + 1)..N {
                    let f = q[k][i] * inv;
                    for j in k..N {
                        q[j][i] -= f * q[j][k];
                    }
                    for j in 0..N {
                        p[j][i] -= f * p[j][k];
                    }
                }
            }
            for k in (0..N).rev() {
                let inv = 1.0 / q[k][k];
                for j in 0..N {
                    p[j][k] *= inv;
                }
                for i in 0..k {
                    let f = q[k][i];
                    for j in 0..N {
                        p[j][i] -= f * p[j][k];
                    }
                }
            }
        }

        /// `x` scaled by a power of two to 1-norm at most `theta`, and the number of
        /// squarings that undo the scaling. `None` when an entry is not finite.
        fn scale_down<const N: usize>(x: &mut [[Real; N]; N], theta: Real) -> ::core::option::Option<u32> {
            let mut norm: Real = 0.0;
            for col in x.iter() {
                let mut s: Real = 0.0;
                for &v in col {
                    if !v.is_finite() {
                        return ::core::option::Option::None;
                    }
                    s += abs(v);
                }
                if s > norm {
                    norm = s;
                }
            }
            if !norm.is_finite() {
                return ::core::option::Option::None;
            }
            let mut squarings = 0u32;
            let mut scale: Real = 1.0;
            while norm * scale > theta {
                scale *= 0.5;
                squarings += 1;
            }
            for col in x.iter_mut() {
                for v in col.iter_mut() {
                    *v *= scale;
                }
            }
            ::core::option::Option::Some(squarings)
        }
    }
}

/// `expm(x, t1, t2, t3)`: `x` becomes `e^x` by scaling and squaring with a Padé
/// approximant; `t1`..`t3` are scratch. `f64`: degree (6, 6) at 1-norm 1/2 (truncation
/// below 1e-17 relative). `f32`: degree (3, 3) at 1-norm 0.425, Higham's theta_3 for single
/// precision (backward error below 2^-24), two matrix products fewer.
fn expm(p: Prec) -> TokenStream {
    let pade = match p {
        Prec::F64 => quote! {
            let theta: Real = 0.5;
            let squarings = match scale_down(x, theta) {
                ::core::option::Option::Some(s) => s,
                ::core::option::Option::None => return false,
            };
            // Padé (6, 6) coefficients: (12 - k)! 6! / (12! k! (6 - k)!).
            let c = [
                1.0,
                0.5,
                5.0 / 44.0,
                1.0 / 66.0,
                1.0 / 792.0,
                1.0 / 15840.0,
                1.0 / 665280.0,
            ];
            mat_mul(x, x, t1); // X^2
            mat_mul(t1, t1, t2); // X^4
            mat_mul(t2, t1, t3); // X^6
            // V = c0 I + c2 X^2 + c4 X^4 + c6 X^6 in t3.
            mat_add_scaled(t3, c[6], c[4], t2);
            mat_add_scaled(t3, 1.0, c[2], t1);
            add_identity(t3, c[0]);
            // The odd part's factor c1 I + c3 X^2 + c5 X^4 in t1, then U = X (..) in t2.
            mat_add_scaled(t1, c[3], c[5], t2);
            add_identity(t1, c[1]);
            mat_mul(x, t1, t2);
        },
        Prec::F32 => quote! {
            let theta: Real = 0.425;
            let squarings = match scale_down(x, theta) {
                ::core::option::Option::Some(s) => s,
                ::core::option::Option::None => return false,
            };
            // Padé (3, 3) coefficients: (6 - k)! 3! / (6! k! (3 - k)!).
            let c = [1.0, 0.5, 0.1, 1.0 / 120.0];
            mat_mul(x, x, t1); // X^2
            // U = X (c1 I + c3 X^2) in t2, V = c0 I + c2 X^2 in t3.
            *t3 = *t1;
            mat_add_scaled(t3, c[3], 0.0, t1);
            add_identity(t3, c[1]);
            mat_mul(x, t3, t2);
            *t3 = *t1;
            mat_add_scaled(t3, c[2], 0.0, t1);
            add_identity(t3, c[0]);
        },
    };
    quote! {
        /// The matrix exponential of `x` in place, `t1`..`t3` scratch, by scaling and
        /// squaring with a Padé approximant; `false` when an entry is not finite.
        fn expm<const N: usize>(
            x: &mut [[Real; N]; N],
            t1: &mut [[Real; N]; N],
            t2: &mut [[Real; N]; N],
            t3: &mut [[Real; N]; N],
        ) -> bool {
            #pade
            // r = (V - U)^-1 (V + U): numerator in x, denominator in t1.
            *x = *t3;
            mat_add_scaled(x, 1.0, 1.0, t2);
            *t1 = *t3;
            mat_add_scaled(t1, 1.0, -1.0, t2);
            solve_in_place(t1, x);
            for _ in 0..squarings {
                mat_mul(x, x, t2);
                *x = *t2;
            }
            x.iter().all(|col| all_finite(col))
        }
    }
}

fn cholesky_solve(p: Prec) -> TokenStream {
    let tiny = p.lit(p.singular_ratio());
    quote! {
        /// Solves `m x = rhs` in place by a Cholesky factorisation `m = L L^T` (`m` is
        /// overwritten by `L` in its lower triangle). `false` when `m` is not positive
        /// definite to working precision (the same relative test as the runtime path).
        #[allow(clippy::needless_range_loop)]
        fn cholesky_solve<const N: usize, const K: usize>(
            m: &mut [[Real; N]; N],
            rhs: &mut [[Real; N]; K],
        ) -> bool {
            let mut diag_max: Real = 0.0;
            for j in 0..N {
                if abs(m[j][j]) > diag_max {
                    diag_max = abs(m[j][j]);
                }
            }
            for j in 0..N {
                let mut s = m[j][j];
                for k in 0..j {
                    s -= m[k][j] * m[k][j];
                }
                if !(positive(s) && s > diag_max * #tiny) {
                    return false;
                }
                let l = sqrt(s);
                m[j][j] = l;
                for i in (j + 1)..N {
                    let mut t = m[j][i];
                    for k in 0..j {
                        t -= m[k][i] * m[k][j];
                    }
                    m[j][i] = t / l;
                }
            }
            for c in 0..K {
                for i in 0..N {
                    let mut t = rhs[c][i];
                    for k in 0..i {
                        t -= m[k][i] * rhs[c][k];
                    }
                    rhs[c][i] = t / m[i][i];
                }
                for i in (0..N).rev() {
                    let mut t = rhs[c][i];
                    for k in (i + 1)..N {
                        t -= m[i][k] * rhs[c][k];
                    }
                    rhs[c][i] = t / m[i][i];
                }
            }
            true
        }

        /// The square root of a positive finite number by Newton's iteration (`core` has
        /// no `sqrt` without `std`); exact to the last bit or one below.
        fn sqrt(s: Real) -> Real {
            let mut x = if s > 1.0 { s } else { 1.0 };
            for _ in 0..2048 {
                let next = 0.5 * (x + s / x);
                if next >= x {
                    break;
                }
                x = next;
            }
            x
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precision_picks_its_pade_degree_and_thresholds() {
        let f64 = items(Prec::F64, true).to_string();
        let f32 = items(Prec::F32, true).to_string();
        assert!(f64.contains("665280.0"), "(6, 6) in f64");
        assert!(
            !f32.contains("665280.0") && f32.contains("120.0"),
            "(3, 3) in f32"
        );
        assert!(f64.contains("1e-14") && f32.contains("1e-6"));
        assert!(!items(Prec::F64, false)
            .to_string()
            .contains("cholesky_solve"));
    }
}
