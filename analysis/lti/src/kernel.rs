//! Small dense kernels of fixed row count for the runtime simulations: `y = h + M x + N u`
//! with `M`, `N` stored column by column (`rows` values per column), the row count a const
//! generic for the sizes the vehicle models have (1..=32 rows) and a loop of run-time
//! length otherwise. One column at a time is added to all rows (`y += M[:, j] x_j`, `j`
//! in order), so every row sums its terms in column order: the same sum, term for term,
//! as a row-by-row dot product in column order (no reassociation, no FMA).

/// `y = h + M x + N u`, `M`, `N` column-major with `y.len()` rows and `x.len()`,
/// `u.len()` columns; the terms in the order `h`, the columns of `M`, those of `N`. With
/// `h` empty the first term starts the sum (as nalgebra's `gemv` with `beta = 0`, then
/// `beta = 1`: the same sum to the sign of a zero).
pub type Affine = fn(&[f64], &[f64], &[f64], &[f64], &[f64], &mut [f64]);

#[inline(always)]
fn fixed<const R: usize>(m: &[f64], x: &[f64], nm: &[f64], u: &[f64], h: &[f64], y: &mut [f64]) {
    let mut acc = [0.0f64; R];
    let mut cols = m.chunks_exact(R).zip(x).chain(nm.chunks_exact(R).zip(u));
    if h.is_empty() {
        if let Some((col, &v)) = cols.next() {
            for r in 0..R {
                acc[r] = col[r] * v;
            }
        }
    } else {
        acc.copy_from_slice(&h[..R]);
    }
    for (col, &xj) in cols {
        let col: &[f64; R] = col.try_into().expect("chunk of R");
        for r in 0..R {
            acc[r] += col[r] * xj;
        }
    }
    y[..R].copy_from_slice(&acc);
}

/// As [`fixed`] with the columns split between two sums (even and odd columns of `M`,
/// then of `N`; a last odd column of `M` to the second, of `N` to the first), added at
/// the end: half the latency of one chain of additions, a different rounding (and with
/// `h` empty a sum from zero).
#[inline(always)]
fn fixed2<const R: usize>(m: &[f64], x: &[f64], nm: &[f64], u: &[f64], h: &[f64], y: &mut [f64]) {
    let mut a = [0.0f64; R];
    let mut b = [0.0f64; R];
    if !h.is_empty() {
        a.copy_from_slice(&h[..R]);
    }
    #[inline(always)]
    fn pairs<const R: usize>(m: &[f64], x: &[f64], a: &mut [f64; R], b: &mut [f64; R]) {
        for (c, v) in m.chunks_exact(2 * R).zip(x.chunks_exact(2)) {
            let (c0, c1) = c.split_at(R);
            let c0: &[f64; R] = c0.try_into().expect("chunk of R");
            let c1: &[f64; R] = c1.try_into().expect("chunk of R");
            for r in 0..R {
                a[r] += c0[r] * v[0];
                b[r] += c1[r] * v[1];
            }
        }
    }
    #[inline(always)]
    fn last<const R: usize>(m: &[f64], x: &[f64], acc: &mut [f64; R]) {
        if x.len() % 2 == 1 {
            let j = x.len() - 1;
            if let (Some(col), Some(&v)) = (m.get(j * R..(j + 1) * R), x.get(j)) {
                for r in 0..R {
                    acc[r] += col[r] * v;
                }
            }
        }
    }
    pairs(m, x, &mut a, &mut b);
    last(m, x, &mut b);
    pairs(nm, u, &mut a, &mut b);
    last(nm, u, &mut a);
    for r in 0..R {
        a[r] += b[r];
    }
    y[..R].copy_from_slice(&a);
}

fn dynamic(m: &[f64], x: &[f64], nm: &[f64], u: &[f64], h: &[f64], y: &mut [f64]) {
    let r = y.len();
    if r == 0 {
        return;
    }
    let mut cols = m.chunks_exact(r).zip(x).chain(nm.chunks_exact(r).zip(u));
    if h.is_empty() {
        y.iter_mut().for_each(|v| *v = 0.0);
        if let Some((col, &v)) = cols.next() {
            for (yi, mi) in y.iter_mut().zip(col) {
                *yi = mi * v;
            }
        }
    } else {
        y.copy_from_slice(&h[..r]);
    }
    for (col, &xj) in cols {
        for (yi, mi) in y.iter_mut().zip(col) {
            *yi += mi * xj;
        }
    }
}

macro_rules! fixed_fns {
    ($($r:literal)*) => {
        /// The kernel for `rows` rows.
        pub fn affine(rows: usize) -> Affine {
            match rows {
                $($r => |m, x, n, u, h, y| fixed::<$r>(m, x, n, u, h, y),)*
                _ => dynamic,
            }
        }

        /// The kernel for `rows` rows with two chains of sums (even and odd columns; rounding
        /// differs from [`affine`]'s).
        pub fn affine2(rows: usize) -> Affine {
            match rows {
                $($r if $r <= 8 => |m, x, n, u, h, y| fixed2::<$r>(m, x, n, u, h, y),)*
                _ => affine(rows),
            }
        }
    };
}

fixed_fns!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_and_dynamic_kernels_agree_bit_for_bit() {
        let mut rng = crate::road::SplitMix64::new(3);
        for rows in [0, 1, 2, 5, 7, 14, 16, 17, 18, 23, 33] {
            let (cols, ins) = (9, 3);
            let m: Vec<f64> = (0..rows * cols).map(|_| rng.next_f64() - 0.5).collect();
            let mut x: Vec<f64> = (0..cols).map(|_| rng.next_f64() - 0.5).collect();
            x[0] = 0.0;
            x[3] = -0.0;
            let nm: Vec<f64> = (0..rows * ins).map(|_| rng.next_f64() - 0.5).collect();
            let u: Vec<f64> = (0..ins).map(|_| rng.next_f64() - 0.5).collect();
            let h: Vec<f64> = (0..rows).map(|_| rng.next_f64() - 0.5).collect();
            for h in [&h[..], &[]] {
                let (mut a, mut b) = (vec![0.0; rows], vec![0.0; rows]);
                affine(rows)(&m, &x, &nm, &u, h, &mut a);
                dynamic(&m, &x, &nm, &u, h, &mut b);
                // Row by row in column order.
                for r in 0..rows {
                    let mut terms = (0..cols)
                        .map(|j| m[j * rows + r] * x[j])
                        .chain((0..ins).map(|j| nm[j * rows + r] * u[j]));
                    let mut s = match h.get(r) {
                        Some(v) => *v,
                        None => terms.next().unwrap_or(0.0),
                    };
                    for p in terms {
                        s += p;
                    }
                    assert_eq!(a[r].to_bits(), s.to_bits(), "rows {rows}");
                    assert_eq!(b[r].to_bits(), s.to_bits(), "rows {rows}");
                }
                if h.is_empty() && rows > 0 {
                    // nalgebra's two gemv, bit for bit.
                    let mm = nalgebra::DMatrix::from_column_slice(rows, cols, &m);
                    let nn = nalgebra::DMatrix::from_column_slice(rows, ins, &nm);
                    let mut g = nalgebra::DVector::zeros(rows);
                    g.gemv(1.0, &mm, &nalgebra::DVector::from_column_slice(&x), 0.0);
                    g.gemv(1.0, &nn, &nalgebra::DVector::from_column_slice(&u), 1.0);
                    for r in 0..rows {
                        assert_eq!(a[r].to_bits(), g[r].to_bits(), "rows {rows}");
                    }
                }
                let mut c = vec![0.0; rows];
                affine2(rows)(&m, &x, &nm, &u, h, &mut c);
                for r in 0..rows {
                    assert!((c[r] - a[r]).abs() < 1e-14, "rows {rows}");
                }
            }
        }
    }
}
