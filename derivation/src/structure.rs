//! The exact structure of a model's state space: `A`, `B`, `Cy`, `Dy` evaluated exactly in
//! the prime field of `sprung_exact::modp` at parameter values in general position.
//!
//! An entry that is not identically zero as a function of the parameters is non-zero there
//! unless the point lies on its zero set (probability below `degree / 2^61` at a random
//! point, Schwartz-Zippel), and an entry that is identically zero is exactly zero: no
//! rounding, no threshold. Used where the *pattern* matters (the dependencies an FMU
//! declares); the numbers themselves come from [`crate::Numeric`].

use sprung_exact::modp::{self, Fp};

use crate::lagrange::Derivation;

/// `A`, `B`, `Cy`, `Dy` at a point, row-major (`a[i][j]` is row `i`, column `j`).
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpaceFp {
    /// State matrix.
    pub a: Vec<Vec<Fp>>,
    /// Input matrix over the state-space inputs (roads, road velocities, actuators).
    pub b: Vec<Vec<Fp>>,
    /// Output matrix over the state.
    pub cy: Vec<Vec<Fp>>,
    /// Feed-through matrix.
    pub dy: Vec<Vec<Fp>>,
}

/// The state space at parameter values `v` (all parameters, derived ones included, as
/// [`sprung_dsl::Model::values_fp`] gives them). `None` when the mass matrix is singular at
/// that point or an entry divides by zero there.
pub fn state_space_fp(d: &Derivation, v: &[Fp]) -> Option<StateSpaceFp> {
    let n = d.dof();
    let nr = d.roads.len();
    let nv = d.vel_inputs.len();
    let na = d.actuators.len();
    let ni = nr + nv + na;
    let ev = |e: &crate::Expr| modp::eval(e, v);
    // [M | -K -C F G_v E], eliminated to [I | X].
    let w = n + 2 * n + ni;
    let mut rows: Vec<Vec<Fp>> = Vec::with_capacity(n);
    for i in 0..n {
        let mut r = Vec::with_capacity(w);
        for j in 0..n {
            r.push(ev(d.m.get(i, j))?);
        }
        for j in 0..n {
            r.push(Fp::ZERO.sub(ev(d.k.get(i, j))?));
        }
        for j in 0..n {
            r.push(Fp::ZERO.sub(ev(d.c.get(i, j))?));
        }
        for j in 0..nr {
            r.push(ev(d.f.get(i, j))?);
        }
        for &j in &d.vel_inputs {
            r.push(ev(d.g.get(i, j))?);
        }
        for j in 0..na {
            r.push(ev(d.e.get(i, j))?);
        }
        rows.push(r);
    }
    // Gauss-Jordan on the left block.
    for col in 0..n {
        let p = (col..n).find(|&r| !rows[r][col].is_zero())?;
        rows.swap(col, p);
        let inv = rows[col][col].inv()?;
        for x in rows[col].iter_mut() {
            *x = x.mul(inv);
        }
        let pivot = rows[col].clone();
        for (r, row) in rows.iter_mut().enumerate() {
            if r != col && !row[col].is_zero() {
                let f = row[col];
                for (x, y) in row.iter_mut().zip(&pivot) {
                    *x = x.sub(f.mul(*y));
                }
            }
        }
    }
    let ns = 2 * n;
    let mut a = vec![vec![Fp::ZERO; ns]; ns];
    let mut b = vec![vec![Fp::ZERO; ni]; ns];
    for i in 0..n {
        a[i][n + i] = Fp::ONE;
        for j in 0..ns {
            a[n + i][j] = rows[i][n + j];
        }
        for j in 0..ni {
            b[n + i][j] = rows[i][n + ns + j];
        }
    }
    let no = d.out_rows.len();
    let mut cy = vec![vec![Fp::ZERO; ns]; no];
    let mut dy = vec![vec![Fp::ZERO; ni]; no];
    for (o, row) in d.out_rows.iter().enumerate() {
        let qdd: Vec<Fp> = row.qdd.iter().map(ev).collect::<Option<_>>()?;
        for j in 0..ns {
            let mut acc = if j < n {
                ev(&row.q[j])?
            } else {
                ev(&row.qd[j - n])?
            };
            for (i, wgt) in qdd.iter().enumerate() {
                acc = acc.add(wgt.mul(a[n + i][j]));
            }
            cy[o][j] = acc;
        }
        for j in 0..ni {
            let mut acc = if j < nr {
                ev(&row.u[j])?
            } else if j < nr + nv {
                ev(&row.ud[d.vel_inputs[j - nr]])?
            } else {
                Fp::ZERO
            };
            for (i, wgt) in qdd.iter().enumerate() {
                acc = acc.add(wgt.mul(b[n + i][j]));
            }
            dy[o][j] = acc;
        }
    }
    Some(StateSpaceFp { a, b, cy, dy })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bundled model, its derivation, its state space in the prime field at a point in
    /// general position, and its numbers at the defaults.
    fn both(file: &str) -> (sprung_dsl::Model, Derivation, StateSpaceFp, crate::Numeric) {
        let path = format!("{}/../models/{file}", env!("CARGO_MANIFEST_DIR"));
        let m = sprung_dsl::load(std::path::Path::new(&path)).unwrap();
        let d = Derivation::new(&m).unwrap();
        let at = m.values_fp(&modp::generic_point(m.params.len())).unwrap();
        let s = state_space_fp(&d, &at).unwrap();
        let num = crate::Numeric::new(&d, &m.defaults()).unwrap();
        (m, d, s, num)
    }

    /// The pattern in the prime field is the pattern of the exact matrices: every non-zero of
    /// the numeric `A` and `B` is non-zero here, every zero here is zero there, and the
    /// entries that the full car's symmetric defaults (`b1 = b2`) cancel numerically, such
    /// as the roll's pull on the heave acceleration, `A (7, 1) = kf (b2 - b1) / m ...`,
    /// are non-zero here, as they are for other parameter values.
    #[test]
    fn full_car_pattern_matches_the_numbers() {
        let (m, d, s, num) = both("fcm.sprung");
        for i in 0..num.a.nrows() {
            for j in 0..num.a.ncols() {
                if s.a[i][j].is_zero() {
                    assert_eq!(num.a[(i, j)], 0.0, "A ({i}, {j})");
                }
            }
            for j in 0..num.b.ncols() {
                if s.b[i][j].is_zero() {
                    assert_eq!(num.b[(i, j)], 0.0, "B ({i}, {j})");
                }
            }
        }
        assert_eq!(num.a[(7, 1)], 0.0);
        assert!(!s.a[7][1].is_zero());
        // And it is structural: b1 != b2 makes it non-zero in the numbers too.
        let skew = m.values_with(&[("b2".into(), 0.7)]).unwrap();
        assert_ne!(crate::Numeric::new(&d, &skew).unwrap().a[(7, 1)], 0.0);
        // The identity block and the zero block are exact.
        assert!(s.a[0][7] == Fp::ONE && s.a[0][0].is_zero());
        // The coupled mass matrix of the front-referenced bicycle car needs the solve.
        let (_, _, s, num) = both("bcm-front-reference.sprung");
        for i in 0..num.a.nrows() {
            for j in 0..num.a.ncols() {
                if s.a[i][j].is_zero() {
                    assert_eq!(num.a[(i, j)], 0.0, "bcm-fr A ({i}, {j})");
                }
                if num.a[(i, j)] != 0.0 {
                    assert!(!s.a[i][j].is_zero(), "bcm-fr A ({i}, {j})");
                }
            }
        }
    }
}
