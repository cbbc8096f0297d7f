//! The thesis's chapter 3 *exactly as printed*, misprints included.
//!
//! Each function implements what the thesis prints, entry by entry, with a comment per
//! entry (or per term) quoting the printed form. Nothing is corrected here: the tests in
//! `verify/tests/errata.rs` compare these with [`crate::reference`] and assert that they
//! differ exactly at the entries listed in `verify/ERRATA.md`, and agree everywhere else.
//!
//! Reading rules, applied uniformly:
//! - Notation is mapped to the project's parameters where the meaning is unambiguous
//!   (`k_u` = `k_t` = tyre stiffness of the quarter car, `l_y` = `I_y`, `C_s` = `c_s`,
//!   `\omega` = track width `w = b1 + b2`, `b_{12}` = `b1^2` where a superscript was lost
//!   in typesetting); this is recorded in ERRATA.md as notation, not counted as a
//!   numeric misprint.
//! - Anything else is read literally: a `\theta` where `\dot\theta` belongs is a
//!   displacement, `b_{1\varphi}` (printed inside the damping brackets of 3.32-3.36) is
//!   `b1 * phi` (a displacement), `c` in a stiffness matrix is a damping coefficient.
//! - A symbol the thesis uses but never defines (`c_11` in 3.44) is `NaN`, which every
//!   comparison counts as a difference.
//! - Equations of motion are encoded as rows of coefficients (`M`, `C`, `K` rows, road
//!   terms moved to the right-hand side as `F`, `G` rows), in the project's coordinate
//!   order; energies by their Hessians (`T` gives `M`, `V` gives `K` and `-F`, `D` gives
//!   `C` and `-G`).

use nalgebra::DMatrix;

use crate::reference::{Bcm, Fcm, Hcm, Mats, Qcm, StateSpace};

/// A variable of an equation or energy: coordinate `Q(i)`, its rate `Qd(i)`, road
/// displacement `U(j)` or road velocity `Ud(j)` (0-based, project order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum V {
    /// Coordinate displacement.
    Q(usize),
    /// Coordinate rate.
    Qd(usize),
    /// Road displacement.
    U(usize),
    /// Road velocity.
    Ud(usize),
}

use V::{Qd, Ud, Q, U};

/// Equations of motion being read term by term, `LHS = RHS`.
#[derive(Clone, Debug)]
pub struct Eom {
    x: Mats,
}

impl Eom {
    /// `n` coordinates, `r` roads, everything zero.
    pub fn new(n: usize, r: usize) -> Eom {
        Eom {
            x: Mats {
                m: DMatrix::zeros(n, n),
                c: DMatrix::zeros(n, n),
                k: DMatrix::zeros(n, n),
                f: DMatrix::zeros(n, r),
                g: DMatrix::zeros(n, r),
            },
        }
    }

    /// Inertia term `coef * q_j''` on the left of equation `row`.
    pub fn acc(&mut self, row: usize, j: usize, coef: f64) -> &mut Self {
        self.x.m[(row, j)] += coef;
        self
    }

    /// Term `coef * (sum a_v v)` on the left of equation `row`.
    pub fn lhs(&mut self, row: usize, coef: f64, lin: &[(V, f64)]) -> &mut Self {
        for &(v, a) in lin {
            let t = coef * a;
            match v {
                Q(j) => self.x.k[(row, j)] += t,
                Qd(j) => self.x.c[(row, j)] += t,
                U(j) => self.x.f[(row, j)] -= t,
                Ud(j) => self.x.g[(row, j)] -= t,
            }
        }
        self
    }

    /// Term `coef * (sum a_v v)` on the right of equation `row`.
    pub fn rhs(&mut self, row: usize, coef: f64, lin: &[(V, f64)]) -> &mut Self {
        self.lhs(row, -coef, lin)
    }

    /// The matrices the rows spell.
    pub fn done(&self) -> Mats {
        self.x.clone()
    }
}

/// Energies `T`, `V`, `D` being read term by term as sums of `1/2 coef (lin)^2`.
#[derive(Clone, Debug)]
pub struct Energies {
    n: usize,
    t: DMatrix<f64>,
    v: DMatrix<f64>,
    d: DMatrix<f64>,
}

/// Which energy a square term belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// Kinetic energy.
    T,
    /// Potential energy.
    V,
    /// Rayleigh dissipation.
    D,
}

impl Energies {
    /// `n` coordinates, `r` roads.
    pub fn new(n: usize, r: usize) -> Energies {
        Energies {
            n,
            t: DMatrix::zeros(n + r, n + r),
            v: DMatrix::zeros(n + r, n + r),
            d: DMatrix::zeros(n + r, n + r),
        }
    }

    /// Adds `1/2 coef (lin)^2` to energy `e`; coordinates and their rates map to the
    /// same slot, roads and their velocities too (the energy says which it means).
    pub fn sq(&mut self, e: Which, coef: f64, lin: &[(V, f64)]) -> &mut Self {
        let n = self.n;
        let idx = |v: V| match v {
            Q(i) | Qd(i) => i,
            U(j) | Ud(j) => n + j,
        };
        let h = match e {
            Which::T => &mut self.t,
            Which::V => &mut self.v,
            Which::D => &mut self.d,
        };
        for &(p, a) in lin {
            for &(q, b) in lin {
                h[(idx(p), idx(q))] += coef * a * b;
            }
        }
        self
    }

    /// The matrices of the Lagrange equations of these energies.
    pub fn done(&self) -> Mats {
        let n = self.n;
        let r = self.t.nrows() - n;
        Mats {
            m: self.t.view((0, 0), (n, n)).into_owned(),
            c: self.d.view((0, 0), (n, n)).into_owned(),
            k: self.v.view((0, 0), (n, n)).into_owned(),
            f: -self.v.view((0, n), (n, r)).into_owned(),
            g: -self.d.view((0, n), (n, r)).into_owned(),
        }
    }
}

fn rows(r: &[&[f64]]) -> DMatrix<f64> {
    DMatrix::from_fn(r.len(), r[0].len(), |i, j| r[i][j])
}

// ----------------------------------------------------------------------------------------
// 3.1 Quarter car
// ----------------------------------------------------------------------------------------

/// Eq. 3.9 as printed (order `[xs, xu]`; `k_u` is the tyre stiffness `kt`).
pub fn qcm_3_9(p: &Qcm) -> Mats {
    let Qcm {
        ms, mu, ks, cs, kt, ..
    } = *p;
    Mats {
        // [m_s 0; 0 m_u]
        m: rows(&[&[ms, 0.0], &[0.0, mu]]),
        // [c_s -c_s; -c_s c_s]
        c: rows(&[&[cs, -cs], &[-cs, cs]]),
        // [k_s -k_s; -k_s k_s + k_u]
        k: rows(&[&[ks, -ks], &[-ks, ks + kt]]),
        // [0; k_u y]
        f: rows(&[&[0.0], &[kt]]),
        g: DMatrix::zeros(2, 1),
    }
}

/// The printed order of eq. 3.12: printed coordinate `i` is project coordinate
/// `QCM_3_12_ORDER[i]` (`[x_u, x_s]`, the wheel first).
pub const QCM_3_12_ORDER: [usize; 2] = [1, 0];

/// Eq. 3.12 as printed, in *its own* order `[xu, xs]`.
pub fn qcm_3_12(p: &Qcm) -> Mats {
    let Qcm {
        ms,
        mu,
        ks,
        cs,
        kt,
        cu,
    } = *p;
    Mats {
        // [m_u 0; 0 m_s]
        m: rows(&[&[mu, 0.0], &[0.0, ms]]),
        // [c_u + c_s  -c_s; -c_s  c_s]
        c: rows(&[&[cu + cs, -cs], &[-cs, cs]]),
        // [k_u + k_s  -k_s; -k_s  k_s]
        k: rows(&[&[kt + ks, -ks], &[-ks, ks]]),
        // [k_u y + c_u y'; 0]
        f: rows(&[&[kt], &[0.0]]),
        g: rows(&[&[cu], &[0.0]]),
    }
}

/// Eqs. 3.1-3.2 as printed, rows in the order `[xs, xu]`.
pub fn qcm_3_1_3_2(p: &Qcm) -> Mats {
    let Qcm {
        ms, mu, ks, cs, kt, ..
    } = *p;
    let (xs, xu) = (0, 1);
    let mut e = Eom::new(2, 1);
    // 3.1: m_s x_s'' + c_s(x_s' - x_u') + k_s(x_s - x_u) = 0
    e.acc(0, xs, ms)
        .lhs(0, cs, &[(Qd(xs), 1.0), (Qd(xu), -1.0)])
        .lhs(0, ks, &[(Q(xs), 1.0), (Q(xu), -1.0)]);
    // 3.2: m_u x_u'' + c_s(x_u' - x_s') + (k_u + k_s) x_u - k_s x_s = k_u y
    e.acc(1, xu, mu)
        .lhs(1, cs, &[(Qd(xu), 1.0), (Qd(xs), -1.0)])
        .lhs(1, kt + ks, &[(Q(xu), 1.0)])
        .lhs(1, -ks, &[(Q(xs), 1.0)])
        .rhs(1, kt, &[(U(0), 1.0)]);
    e.done()
}

/// Eqs. 3.10-3.11 as printed (3.10 is the wheel equation, 3.11 the body's), rows in the
/// order `[xs, xu]`.
pub fn qcm_3_10_3_11(p: &Qcm) -> Mats {
    let Qcm {
        ms,
        mu,
        ks,
        cs,
        kt,
        cu,
    } = *p;
    let (xs, xu) = (0, 1);
    let mut e = Eom::new(2, 1);
    // 3.11: m_s x_s'' - c_s(x_u' - x_s') - k_s(x_u - x_s) = 0
    e.acc(0, xs, ms)
        .lhs(0, -cs, &[(Qd(xu), 1.0), (Qd(xs), -1.0)])
        .lhs(0, -ks, &[(Q(xu), 1.0), (Q(xs), -1.0)]);
    // 3.10: m_u x_u'' + c_u x_u' + c_s(x_u' - x_s') + k_u x_u + k_s(x_u - x_s) = k_u y + c_u y'
    e.acc(1, xu, mu)
        .lhs(1, cu, &[(Qd(xu), 1.0)])
        .lhs(1, cs, &[(Qd(xu), 1.0), (Qd(xs), -1.0)])
        .lhs(1, kt, &[(Q(xu), 1.0)])
        .lhs(1, ks, &[(Q(xu), 1.0), (Q(xs), -1.0)])
        .rhs(1, kt, &[(U(0), 1.0)])
        .rhs(1, cu, &[(Ud(0), 1.0)]);
    e.done()
}

/// Eqs. 3.3-3.5 as printed (with the tyre damper of 3.10 added to `D` when `cu > 0`
/// would be the reader's extension; the thesis's `D` has `c_s` only).
pub fn qcm_3_3_3_5(p: &Qcm) -> Mats {
    let Qcm {
        ms, mu, ks, cs, kt, ..
    } = *p;
    let (xs, xu) = (0, 1);
    let mut e = Energies::new(2, 1);
    // 3.3: K = 1/2 m_s x_s'^2 + 1/2 m_u x_u'^2
    e.sq(Which::T, ms, &[(Qd(xs), 1.0)])
        .sq(Which::T, mu, &[(Qd(xu), 1.0)]);
    // 3.4: V = 1/2 k_s (x_s - x_u)^2 + 1/2 k_u (x_u - y)^2
    e.sq(Which::V, ks, &[(Q(xs), 1.0), (Q(xu), -1.0)]).sq(
        Which::V,
        kt,
        &[(Q(xu), 1.0), (U(0), -1.0)],
    );
    // 3.5: D = 1/2 c_s (x_s' - x_u')^2
    e.sq(Which::D, cs, &[(Qd(xs), 1.0), (Qd(xu), -1.0)]);
    e.done()
}

/// The quarter-car state space as printed after eq. 3.12 (state `[xs, xu, xs', xu']`,
/// no tyre damping; `C_s` = `c_s`, `k_t` = tyre stiffness).
pub fn qcm_state_space(p: &Qcm) -> StateSpace {
    let Qcm {
        ms, mu, ks, cs, kt, ..
    } = *p;
    StateSpace {
        a: rows(&[
            &[0.0, 0.0, 1.0, 0.0],
            &[0.0, 0.0, 0.0, 1.0],
            // -k_s/m_s, k_s/m_s, -C_s/m_s, C_s/m_s
            &[-ks / ms, ks / ms, -cs / ms, cs / ms],
            // -k_s/m_s, -(k_s/m_u + k_t/m_u), C_s/m_u, -C_s/m_s
            &[-ks / ms, -(ks / mu + kt / mu), cs / mu, -cs / ms],
        ]),
        // [0; 0; 0; k_t/m_s]
        b: rows(&[&[0.0], &[0.0], &[0.0], &[kt / ms]]),
    }
}

// ----------------------------------------------------------------------------------------
// 3.2.1 Bicycle car
// ----------------------------------------------------------------------------------------

/// Eq. 3.13 as printed: `[m]`, `[C]`, `[K]`, `F` (order `[x, theta, x1, x2]`).
pub fn bcm_3_13(p: &Bcm) -> Mats {
    let Bcm {
        m,
        iy,
        m1,
        m2,
        k1,
        k2,
        c1,
        c2,
        kt1,
        kt2,
        a1,
        a2,
    } = *p;
    Mats {
        m: rows(&[
            &[m, 0.0, 0.0, 0.0],
            &[0.0, iy, 0.0, 0.0],
            &[0.0, 0.0, m1, 0.0],
            &[0.0, 0.0, 0.0, m2],
        ]),
        c: rows(&[
            // c_1 + c_2, a_2 c_1 - a_1 c_2, -c_1, -c_2
            &[c1 + c2, a2 * c1 - a1 * c2, -c1, -c2],
            // a_2 c_2 - a_1 c_1, a_1^2 c_1 + a_2^2 c_2, a_1 c_1, -a_2 c_2
            &[
                a2 * c2 - a1 * c1,
                a1 * a1 * c1 + a2 * a2 * c2,
                a1 * c1,
                -a2 * c2,
            ],
            // -c_1, a_1 c_1, c_1, 0
            &[-c1, a1 * c1, c1, 0.0],
            // -c_2, -a_2 c_1, c_2, 0
            &[-c2, -a2 * c1, c2, 0.0],
        ]),
        k: rows(&[
            // k_1 + k_2, a_2 k_2 - a_1 k_1, -k_1, -k_2
            &[k1 + k2, a2 * k2 - a1 * k1, -k1, -k2],
            // a_2 k_2 - a_1 k_1, k_1 a_1^2 + k_2 a_2^2, a_1 k_1, -a_2 k_2
            &[
                a2 * k2 - a1 * k1,
                k1 * a1 * a1 + k2 * a2 * a2,
                a1 * k1,
                -a2 * k2,
            ],
            // -k_1, a_1 k_1, k_1, 0
            &[-k1, a1 * k1, k1, 0.0],
            // -k_2, -a_2 k_2, 0, k_2 + k_{t2}
            &[-k2, -a2 * k2, 0.0, k2 + kt2],
        ]),
        // F = [0; 0; y_1 k_{t1}; y_2 k_{t2}]
        f: rows(&[&[0.0, 0.0], &[0.0, 0.0], &[kt1, 0.0], &[0.0, kt2]]),
        g: DMatrix::zeros(4, 2),
    }
}

/// Eqs. 3.18-3.20 as printed, rows `[x, theta, x1, x2]`.
pub fn bcm_3_18_3_20(p: &Bcm) -> Mats {
    let Bcm {
        m,
        iy,
        m1,
        m2,
        k1,
        k2,
        c1,
        c2,
        kt1,
        kt2,
        a1,
        a2,
    } = *p;
    let (x, th, x1, x2) = (0, 1, 2, 3);
    let mut e = Eom::new(4, 2);
    // 3.18: m x'' + c_1(x' - x_1' - a_1 theta') + c_2(x' - x_2' + a_2 theta')
    //       + k_1(x - x_1 - a_1 theta) + k_2(x - x_2 + a_2 theta) = 0
    e.acc(0, x, m)
        .lhs(0, c1, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(th), -a1)])
        .lhs(0, c2, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(th), a2)])
        .lhs(0, k1, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(th), -a1)])
        .lhs(0, k2, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(th), a2)]);
    // 3.19: I_y theta'' - a_1 c_1(x' - x_1' - a_1 theta) + a_2 c_2(x' - x_2' + a_2 theta)
    //       - a_1 k_1(x - x_1 - a_1 theta) + a_2 k_2(x - x_2 + a_2 theta) = 0
    e.acc(1, th, iy)
        .lhs(1, -a1 * c1, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Q(th), -a1)])
        .lhs(1, a2 * c2, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Q(th), a2)])
        .lhs(1, -a1 * k1, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(th), -a1)])
        .lhs(1, a2 * k2, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(th), a2)]);
    // 3.20 (first line): m_1 x_1'' - c_1(x' - x_1' + a_1 theta) + k_{t1}(x_1 - y_1)
    //       - k_1(x - x_1 + a_1 theta) = 0
    e.acc(2, x1, m1)
        .lhs(2, -c1, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Q(th), a1)])
        .lhs(2, kt1, &[(Q(x1), 1.0), (U(0), -1.0)])
        .lhs(2, -k1, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(th), a1)]);
    // 3.20: m_2 x_2'' - c_2(x' - x_2' + a_2 theta) + k_{t2}(x_2 - y_2)
    //       - k_2(x - x_2 + a_2 theta) = 0
    e.acc(3, x2, m2)
        .lhs(3, -c2, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Q(th), a2)])
        .lhs(3, kt2, &[(Q(x2), 1.0), (U(1), -1.0)])
        .lhs(3, -k2, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(th), a2)]);
    e.done()
}

/// Eqs. 3.14-3.16 as printed.
pub fn bcm_3_14_3_16(p: &Bcm) -> Mats {
    let Bcm {
        m,
        iy,
        m1,
        m2,
        k1,
        k2,
        c1,
        c2,
        kt1,
        kt2,
        a1,
        a2,
    } = *p;
    let (x, th, x1, x2) = (0, 1, 2, 3);
    let mut e = Energies::new(4, 2);
    // 3.14: K = 1/2 m x'^2 + 1/2 m_1 x_1'^2 + 1/2 m_2 x_2'^2 + 1/2 I_y theta'^2
    e.sq(Which::T, m, &[(Qd(x), 1.0)])
        .sq(Which::T, m1, &[(Qd(x1), 1.0)])
        .sq(Which::T, m2, &[(Qd(x2), 1.0)])
        .sq(Which::T, iy, &[(Qd(th), 1.0)]);
    // 3.15: V = 1/2 k_{t1}(x_1 - y_1)^2 + 1/2 k_{t2}(x_2 - y_2)^2
    //         + 1/2 k_1(x - x_1 - a_1 theta)^2 + 1/2 k_2(x - x_2 + a_2 theta)^2
    e.sq(Which::V, kt1, &[(Q(x1), 1.0), (U(0), -1.0)])
        .sq(Which::V, kt2, &[(Q(x2), 1.0), (U(1), -1.0)])
        .sq(Which::V, k1, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(th), -a1)])
        .sq(Which::V, k2, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(th), a2)]);
    // 3.16: D = 1/2 c_1(x' - x_1' - a_1 theta')^2 + 1/2 c_2(x' - x_2' + a_2 theta')^2
    e.sq(Which::D, c1, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(th), -a1)])
        .sq(Which::D, c2, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(th), a2)]);
    e.done()
}

/// The bicycle-car state space as printed after eq. 3.20 (`l_y` = `I_y`). The printed
/// `B` is a single column with entries in rows 7 and 8; it is read here as the `8 x 2`
/// matrix it must be (row 7 in the `y1` column, row 8 in the `y2` column), see ERRATA.md.
pub fn bcm_state_space(p: &Bcm) -> StateSpace {
    let Bcm {
        m,
        iy,
        m1,
        m2,
        k1,
        k2,
        c1,
        c2,
        kt1,
        kt2,
        a1,
        a2,
    } = *p;
    let mut a = DMatrix::zeros(8, 8);
    for i in 0..4 {
        a[(i, 4 + i)] = 1.0;
    }
    let r5: [f64; 8] = [
        -(k1 + k2) / m,          // -(k_1+k_2)/m
        (a1 * k1 - a2 * k2) / m, // (a_1 k_1 - a_2 k_2)/m
        k1 / m,                  // k_1/m
        k2 / m,                  // k_2/m
        (-c1 + c2) / m,          // (-c_1+c_2)/m
        (a1 * c1 - a2 * c2) / m, // (a_1 c_1 - a_2 c_2)/m
        c1 / m,                  // c_1/m
        c2 / m,                  // c_2/m
    ];
    let r6: [f64; 8] = [
        -(a1 * k1 - a2 * k2) / iy,           // -(a_1 k_1 - a_2 k_2)/l_y
        (-k1 * a1 * a1 - k2 * a2 * a2) / iy, // (-k_1 a_1^2 - k_2 a_2^2)/l_y
        -a1 * k1 / iy,                       // -a_1 k_1/l_y
        a2 * k2 / iy,                        // a_2 k_2/l_y
        (a1 * c1 + a2 * c2) / iy,            // (a_1 c_1 + a_2 c_2)/l_y
        (-a1 * a1 * c1 + a2 * a2 * c2) / iy, // (-a_1^2 c_1 + a_2^2 c_2)/l_y
        -a1 * c1 / iy,                       // -a_1 c_1/l_y
        a2 * c2 / iy,                        // a_2 c_2/l_y
    ];
    let r7: [f64; 8] = [
        k1 / m1,          // k_1/m_1
        -a1 * k1 / m1,    // -a_1 k_1/m_1
        (-k1 + kt1) / m1, // (-k_1 + k_{t1})/m_1
        0.0,              // 0
        c1 / m1,          // c_1/m_1
        -a1 * c1 / m1,    // -a_1 c_1/m_1
        -c1 / m1,         // -c_1/m_1
        0.0,              // 0
    ];
    let r8: [f64; 8] = [
        k2 / m2,          // k_2/m_2
        a2 * k2 / m2,     // a_2 k_2/m_2
        0.0,              // 0
        (-k2 + kt2) / m2, // (-k_2 + k_{t2})/m_2
        c2 / m2,          // c_2/m_2
        a2 * c2 / m2,     // a_2 c_2/m_2
        0.0,              // 0
        c2 / m2,          // c_2/m_2
    ];
    for (i, r) in [r5, r6, r7, r8].iter().enumerate() {
        for j in 0..8 {
            a[(4 + i, j)] = r[j];
        }
    }
    let mut b = DMatrix::zeros(8, 2);
    b[(6, 0)] = k1 / m1; // k_1/m_1
    b[(7, 1)] = k2 / m2; // k_2/m_2
    StateSpace { a, b }
}

// ----------------------------------------------------------------------------------------
// 3.2.2 Half car
// ----------------------------------------------------------------------------------------

/// Eq. 3.31 as printed (`l_x` = `I_x`, `K`, `K_t` = `k`, `k_t`, `kt_1 = kt_2 = kt`).
pub fn hcm_3_31(p: &Hcm) -> Mats {
    let Hcm {
        m,
        ix,
        m1,
        m2,
        k,
        c,
        kt,
        kr,
        b1,
        b2,
        ..
    } = *p;
    Mats {
        m: rows(&[
            &[m, 0.0, 0.0, 0.0],
            &[0.0, ix, 0.0, 0.0],
            &[0.0, 0.0, m1, 0.0],
            &[0.0, 0.0, 0.0, m2],
        ]),
        c: rows(&[
            // 2c, cb_1 - cb_2, -c, -c
            &[2.0 * c, c * b1 - c * b2, -c, -c],
            // cb_1 - cb_2, cb_1^2 + cb_2^2, -cb_1, cb_2
            &[c * b1 - c * b2, c * b1 * b1 + c * b2 * b2, -c * b1, c * b2],
            // -c, -cb_1, c, 0
            &[-c, -c * b1, c, 0.0],
            // -c, cb_2, 0, c
            &[-c, c * b2, 0.0, c],
        ]),
        k: rows(&[
            // 2k, kb_1 - kb_2, -k, -k
            &[2.0 * k, k * b1 - k * b2, -k, -k],
            // cb_1 - cb_2, kb_1^2 + kb_2^2 + k_R, -kb_1, kb_2
            &[
                c * b1 - c * b2,
                k * b1 * b1 + k * b2 * b2 + kr,
                -k * b1,
                k * b2,
            ],
            // -K, -Kb_1, K + K_t, 0
            &[-k, -k * b1, k + kt, 0.0],
            // -K, Kb_2, 0, K + K_t
            &[-k, k * b2, 0.0, k + kt],
        ]),
        // F = [0; 0; y_1 kt_1; y_2 kt_2]
        f: rows(&[&[0.0, 0.0], &[0.0, 0.0], &[kt, 0.0], &[0.0, kt]]),
        g: DMatrix::zeros(4, 2),
    }
}

/// Eqs. 3.21-3.24 as printed (`C`, `K` = `c`, `k`), rows `[x, phi, x1, x2]`.
pub fn hcm_3_21_3_24(p: &Hcm) -> Mats {
    let Hcm {
        m,
        ix,
        m1,
        m2,
        k,
        c,
        kt,
        kr,
        b1,
        b2,
        ..
    } = *p;
    let (x, ph, x1, x2) = (0, 1, 2, 3);
    let mut e = Eom::new(4, 2);
    // 3.21: m x'' + C(x' - x_1' + b_1 phi') + C(x' - x_2' - b_2 phi')
    //       + K(x - x_1 + b_1 phi) + K(x - x_2 - b_2 phi) = 0
    e.acc(0, x, m)
        .lhs(0, c, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(ph), b1)])
        .lhs(0, c, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(ph), -b2)])
        .lhs(0, k, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(ph), b1)])
        .lhs(0, k, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(ph), -b2)]);
    // 3.22: I_x phi'' + b_1 c(x' - x_1' + b_1 phi') - b_2 c(x' - x_2' - b_2 phi')
    //       + b_1 k(x - x_1 + b_1 phi) - b_2 k(x - x_2 - b_2 phi) + k_R phi = 0
    e.acc(1, ph, ix)
        .lhs(1, b1 * c, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(ph), b1)])
        .lhs(1, -b2 * c, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(ph), -b2)])
        .lhs(1, b1 * k, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(ph), b1)])
        .lhs(1, -b2 * k, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(ph), -b2)])
        .lhs(1, kr, &[(Q(ph), 1.0)]);
    // 3.23: m_1 x_1'' - c(x' - x_1' + b_1 phi') + k_t(x_1 - y_1) - k(x - x_1 + b_1 phi) = 0
    e.acc(2, x1, m1)
        .lhs(2, -c, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(ph), b1)])
        .lhs(2, kt, &[(Q(x1), 1.0), (U(0), -1.0)])
        .lhs(2, -k, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(ph), b1)]);
    // 3.24: m_2 x_2'' - c(x' - x_2' - b_2 phi') + k_t(x_2 - y_2) - k(x - x_2 + b_2 phi) = 0
    e.acc(3, x2, m2)
        .lhs(3, -c, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(ph), -b2)])
        .lhs(3, kt, &[(Q(x2), 1.0), (U(1), -1.0)])
        .lhs(3, -k, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(ph), b2)]);
    e.done()
}

/// Eqs. 3.27-3.29 as printed (`l_x` = `I_x`; the tyre rate is printed `k_r`, read as the
/// tyre stiffness `kt`).
pub fn hcm_3_27_3_29(p: &Hcm) -> Mats {
    let Hcm {
        m,
        ix,
        m1,
        m2,
        k,
        c,
        kt,
        kr,
        b1,
        b2,
        ..
    } = *p;
    let (x, ph, x1, x2) = (0, 1, 2, 3);
    let mut e = Energies::new(4, 2);
    // 3.27: k = 1/2 m x'^2 + 1/2 m_1 x_1'^2 + 1/2 m_2 x_2'^2 + 1/2 l_x phi'^2
    e.sq(Which::T, m, &[(Qd(x), 1.0)])
        .sq(Which::T, m1, &[(Qd(x1), 1.0)])
        .sq(Which::T, m2, &[(Qd(x2), 1.0)])
        .sq(Which::T, ix, &[(Qd(ph), 1.0)]);
    // 3.28: V = 1/2 k_r(x_1 - y_1)^2 + 1/2 k_r(x_2 - y_2)^2 + 1/2 k_R phi^2
    //         + 1/2 k(x - x_1 - b_1 phi)^2 + 1/2 k(x - x_2 + b_2 phi)^2
    e.sq(Which::V, kt, &[(Q(x1), 1.0), (U(0), -1.0)])
        .sq(Which::V, kt, &[(Q(x2), 1.0), (U(1), -1.0)])
        .sq(Which::V, kr, &[(Q(ph), 1.0)])
        .sq(Which::V, k, &[(Q(x), 1.0), (Q(x1), -1.0), (Q(ph), -b1)])
        .sq(Which::V, k, &[(Q(x), 1.0), (Q(x2), -1.0), (Q(ph), b2)]);
    // 3.29: D = 1/2 c(x' - x_1' - b_1 phi')^2 + 1/2 c(x' - x_2' + b_2 phi')^2
    e.sq(Which::D, c, &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(ph), -b1)])
        .sq(Which::D, c, &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(ph), b2)]);
    e.done()
}

// ----------------------------------------------------------------------------------------
// 3.3 Full car
// ----------------------------------------------------------------------------------------

/// The printed `c_ij` of eq. 3.44 (`b_{12}` read as `b1^2`, `b_{22}` as `b2^2`).
/// `c_11` is used in the matrix but never defined: `NaN`.
pub struct FcmCij {
    /// Undefined in the thesis.
    pub c11: f64,
    /// `c_21 = c_12 = b_1c_f - b_2c_f - b_1c_r + b_2c_r`
    pub c12: f64,
    /// `c_31 = c_13 = 2a_2c_r - 2a_1c_f`
    pub c13: f64,
    /// `c_22 = b_{12}c_f + b_{22}c_f + b_{12}c_r + b_{22}c_r`
    pub c22: f64,
    /// `c_32 = c_23 = a_1b_2c_f - a_1b_1c_f - a_2b_1c_r + a_2b_2c_r`
    pub c23: f64,
    /// `c_33 = 2c_fa_1^2 + 2c_ra_2^2`
    pub c33: f64,
}

/// The printed `c_ij`.
pub fn fcm_3_44_cij(p: &Fcm) -> FcmCij {
    let Fcm {
        a1,
        a2,
        b1,
        b2,
        cf,
        cr,
        ..
    } = *p;
    FcmCij {
        c11: f64::NAN,
        c12: b1 * cf - b2 * cf - b1 * cr + b2 * cr,
        c13: 2.0 * a2 * cr - 2.0 * a1 * cf,
        c22: b1 * b1 * cf + b2 * b2 * cf + b1 * b1 * cr + b2 * b2 * cr,
        c23: a1 * b2 * cf - a1 * b1 * cf - a2 * b1 * cr + a2 * b2 * cr,
        c33: 2.0 * cf * a1 * a1 + 2.0 * cr * a2 * a2,
    }
}

/// The printed `k_ij` of eq. 3.44 (`\omega` = `w`, `b_{12}` = `b1^2`).
pub struct FcmKij {
    /// `k_11 = 2k_f + 2k_r`
    pub k11: f64,
    /// `k_21 = k_12 = b_1k_f - b_2k_f - b_1k_r + b_2k_r`
    pub k12: f64,
    /// `k_31 = k_13 = 2a_2k_r - 2a_1k_f`
    pub k13: f64,
    /// `k_22 = k_r + b_{12}k_f + b_{22}k_f + b_{12}k_r + b_{22}k_r`
    pub k22: f64,
    /// `k_32 = k_23 = a_1b_2k_f - a_1b_1k_f - a_2b_1k_r + a_2b_2k_r`
    pub k23: f64,
    /// `k_42 = k_24 = -b_1k_f - k_R/\omega`
    pub k24: f64,
    /// `k_52 = k_25 = b_2k_f + k_R/\omega`
    pub k25: f64,
    /// `k_33 = 2k_fa_1^2 + 2k_ra_2^2`
    pub k33: f64,
    /// `k_44 = k_f + k_{tf} + k_R/\omega^2`
    pub k44: f64,
    /// `k_55 = k_f + k_{tf} + k_R/\omega^2`
    pub k55: f64,
}

/// The printed `k_ij` (front bar `k_R` = `krf`).
pub fn fcm_3_44_kij(p: &Fcm) -> FcmKij {
    let Fcm {
        a1,
        a2,
        b1,
        b2,
        kf,
        kr,
        ktf,
        krf,
        ..
    } = *p;
    let w = b1 + b2;
    FcmKij {
        k11: 2.0 * kf + 2.0 * kr,
        k12: b1 * kf - b2 * kf - b1 * kr + b2 * kr,
        k13: 2.0 * a2 * kr - 2.0 * a1 * kf,
        k22: kr + b1 * b1 * kf + b2 * b2 * kf + b1 * b1 * kr + b2 * b2 * kr,
        k23: a1 * b2 * kf - a1 * b1 * kf - a2 * b1 * kr + a2 * b2 * kr,
        k24: -b1 * kf - krf / w,
        k25: b2 * kf + krf / w,
        k33: 2.0 * kf * a1 * a1 + 2.0 * kr * a2 * a2,
        k44: kf + ktf + krf / (w * w),
        k55: kf + ktf + krf / (w * w),
    }
}

/// Eq. 3.44 as printed: `[m]`, `[c]`, `[k]`, `F` (front bar `k_R` = `krf`).
pub fn fcm_3_44(p: &Fcm) -> Mats {
    let Fcm {
        m,
        ix,
        iy,
        a1,
        a2,
        b1,
        b2,
        mf,
        mr,
        kf,
        kr,
        cf,
        cr,
        ktf,
        ktr,
        ..
    } = *p;
    let w = b1 + b2;
    let c = fcm_3_44_cij(p);
    let k = fcm_3_44_kij(p);
    let mut mm = DMatrix::zeros(7, 7);
    for (i, v) in [m, ix, iy, mf, mf, mr, mr].iter().enumerate() {
        mm[(i, i)] = *v;
    }
    Mats {
        m: mm,
        c: rows(&[
            // c_11, c_12, c_13, -c_f, -c_f, -c_r, -c_r
            &[c.c11, c.c12, c.c13, -cf, -cf, -cr, -cr],
            // c_13, c_13, c_13, -b_1c_f, -b_1c_f, -b_1c_f, -b_1c_f
            &[c.c13, c.c13, c.c13, -b1 * cf, -b1 * cf, -b1 * cf, -b1 * cf],
            // c_13, c_13, c_13, a_1c_f, a_1c_f, a_1c_f, a_1c_f
            &[c.c13, c.c13, c.c13, a1 * cf, a1 * cf, a1 * cf, a1 * cf],
            // -c_f, -b_1c_f, a_1c_f, c_f, 0, 0, 0
            &[-cf, -b1 * cf, a1 * cf, cf, 0.0, 0.0, 0.0],
            // -c_f, -b_1c_f, a_1c_f, 0, c_f, 0, 0
            &[-cf, -b1 * cf, a1 * cf, 0.0, cf, 0.0, 0.0],
            // -c_r, -b_1c_f, -a_1c_f, 0, 0, c_r, 0
            &[-cr, -b1 * cf, -a1 * cf, 0.0, 0.0, cr, 0.0],
            // -c_r, -b_1c_f, -a_1c_f, 0, 0, 0, c_r
            &[-cr, -b1 * cf, -a1 * cf, 0.0, 0.0, 0.0, cr],
        ]),
        k: rows(&[
            // k_11, k_12, k_13, -k_f, -k_f, -k_r, -k_r
            &[k.k11, k.k12, k.k13, -kf, -kf, -kr, -kr],
            // k_21, k_22, k_23, k_24, k_25, b_1 k_r, -b_2 k_r
            &[k.k12, k.k22, k.k23, k.k24, k.k25, b1 * kr, -b2 * kr],
            // k_31, k_32, k_33, a_1 c_f, a_1 k_f, a_1 k_f, -a_1 k_r
            &[k.k13, k.k23, k.k33, a1 * cf, a1 * kf, a1 * kf, -a1 * kr],
            // -k_f, k_42, a_1 k_f, k_44, -k_r/omega^2, 0, 0
            &[-kf, k.k24, a1 * kf, k.k44, -kr / (w * w), 0.0, 0.0],
            // -k_f, k_52, a_1 k_f, -k_r/omega^2, k_55, 0, 0
            &[-kf, k.k25, a1 * kf, -kr / (w * w), k.k55, 0.0, 0.0],
            // -k_r, -b_1 k_r, -a_2 k_r, 0, 0, k_r + k_tr, 0
            &[-kr, -b1 * kr, -a2 * kr, 0.0, 0.0, kr + ktr, 0.0],
            // -k_r, -b_2 k_r, -a_2 k_r, 0, 0, 0, k_r + k_tr
            &[-kr, -b2 * kr, -a2 * kr, 0.0, 0.0, 0.0, kr + ktr],
        ]),
        // F = [0; 0; 0; y_1 k_tf; y_2 k_tf; y_3 k_tr; y_4 k_tr]
        f: {
            let mut f = DMatrix::zeros(7, 4);
            f[(3, 0)] = ktf;
            f[(4, 1)] = ktf;
            f[(5, 2)] = ktr;
            f[(6, 3)] = ktr;
            f
        },
        g: DMatrix::zeros(7, 4),
    }
}

/// One misprint class of eqs. 3.32-3.38, to be corrected by [`fcm_3_32_3_38_with`]
/// (used by the tests to attribute each differing entry to its misprint).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FcmEomFix {
    /// D1 (ERRATA.md): `b_{1phi}`, `b_{2phi}` in the damping brackets of 3.32-3.36 become
    /// `b1 phi'`, `b2 phi'`.
    PhiDot,
    /// D2: 3.32's last term `k_f(x - x_4 ...)` becomes `k_r(...)`.
    Kr332,
    /// D3: the rear roll signs (x3 at `+b1`, x4 at `-b2`) in 3.32-3.38.
    RearRoll,
    /// D4: 3.33's `b_1c_r(x - x_1 ...)` becomes `b_1k_f(...)`.
    Kf333,
    /// D5: 3.33's `-b_1k_f(x - x_3 ...)` becomes `-b_1k_r(...)` (with D3: `+b_1k_r`).
    Kr333,
    /// D6: 3.33's bar term `k_r(phi - ...)` becomes `k_R(phi - ...)`.
    Bar333,
    /// D7: 3.34's `-a_1(x' - x_1' ...)` becomes `-a_1c_f(...)`.
    Cf334,
    /// D8: 3.34's `-a_1(x - x_1 ...)` becomes `-a_1k_f(...)`.
    Kf334,
    /// D9: 3.34's `+a_2(x - x_3 ...)` becomes `+a_2k_r(...)`.
    Kr334,
}

/// Eqs. 3.32-3.38 as printed, rows `[x, phi, theta, x1, x2, x3, x4]` (front bar
/// `k_R` = `krf`, `\omega` = `w`; `b_{1\varphi}` read as `b1 phi`).
pub fn fcm_3_32_3_38(p: &Fcm) -> Mats {
    fcm_3_32_3_38_with(p, &[])
}

/// Eqs. 3.32-3.38 as printed, with the misprint classes in `fixes` corrected.
pub fn fcm_3_32_3_38_with(p: &Fcm, fixes: &[FcmEomFix]) -> Mats {
    use FcmEomFix as F;
    let Fcm {
        m,
        ix,
        iy,
        a1,
        a2,
        b1,
        b2,
        mf,
        mr,
        kf,
        kr,
        cf,
        cr,
        ktf,
        ktr,
        krf,
        ..
    } = *p;
    let fixed = |f: F| fixes.contains(&f);
    // Printed roll variable in damping brackets: a displacement unless corrected.
    let rd = |i: usize| if fixed(F::PhiDot) { Qd(i) } else { Q(i) };
    // Printed rear roll sign: -1 (x3 at -b1, x4 at +b2) unless corrected.
    let rs = if fixed(F::RearRoll) { -1.0 } else { 1.0 };
    let w = b1 + b2;
    let (x, ph, th, x1, x2, x3, x4) = (0, 1, 2, 3, 4, 5, 6);
    // The brackets as printed in 3.32-3.34 (damping ones with `b_{1\varphi}`: no dot).
    // (x' - x_1' + b_{1phi} - a_1 theta')
    let d1 = [(Qd(x), 1.0), (Qd(x1), -1.0), (rd(ph), b1), (Qd(th), -a1)];
    // (x' - x_2' - b_{2phi} - a_1 theta')
    let d2 = [(Qd(x), 1.0), (Qd(x2), -1.0), (rd(ph), -b2), (Qd(th), -a1)];
    // (x' - x_3' - b_{1phi} + a_2 theta')
    let d3 = [
        (Qd(x), 1.0),
        (Qd(x3), -1.0),
        (rd(ph), -b1 * rs),
        (Qd(th), a2),
    ];
    // (x' - x_4' + b_{2phi} + a_2 theta')
    let d4 = [
        (Qd(x), 1.0),
        (Qd(x4), -1.0),
        (rd(ph), b2 * rs),
        (Qd(th), a2),
    ];
    // (x - x_1 + b_{1phi} - a_1 theta)
    let s1 = [(Q(x), 1.0), (Q(x1), -1.0), (Q(ph), b1), (Q(th), -a1)];
    // (x - x_2 - b_{2phi} - a_1 theta)
    let s2 = [(Q(x), 1.0), (Q(x2), -1.0), (Q(ph), -b2), (Q(th), -a1)];
    // (x - x_3 - b_{1phi} + a_2 theta)
    let s3 = [(Q(x), 1.0), (Q(x3), -1.0), (Q(ph), -b1 * rs), (Q(th), a2)];
    // (x - x_4 + b_{2phi} + a_2 theta)
    let s4 = [(Q(x), 1.0), (Q(x4), -1.0), (Q(ph), b2 * rs), (Q(th), a2)];
    // (phi - (x_1 - x_2)/omega)
    let bar = [(Q(ph), 1.0), (Q(x1), -1.0 / w), (Q(x2), 1.0 / w)];
    let mut e = Eom::new(7, 4);
    // 3.32: m x'' + c_f d1 + c_f d2 + c_r d3 + c_r d4 + k_f s1 + k_f s2 + k_r s3 + k_f s4 = 0
    e.acc(0, x, m)
        .lhs(0, cf, &d1)
        .lhs(0, cf, &d2)
        .lhs(0, cr, &d3)
        .lhs(0, cr, &d4)
        .lhs(0, kf, &s1)
        .lhs(0, kf, &s2)
        .lhs(0, kr, &s3)
        .lhs(0, if fixed(F::Kr332) { kr } else { kf }, &s4);
    // 3.33: I_x phi'' + b_1c_f d1 - b_2c_f d2 - b_1c_r d3 + b_2c_r d4
    //       + b_1c_r s1 - b_2k_f s2 - b_1k_f s3 + b_2k_r s4 + k_r(phi - (x_1 - x_2)/omega) = 0
    e.acc(1, ph, ix)
        .lhs(1, b1 * cf, &d1)
        .lhs(1, -b2 * cf, &d2)
        .lhs(1, -b1 * cr * rs, &d3)
        .lhs(1, b2 * cr * rs, &d4)
        .lhs(1, b1 * if fixed(F::Kf333) { kf } else { cr }, &s1)
        .lhs(1, -b2 * kf, &s2)
        .lhs(1, -b1 * rs * if fixed(F::Kr333) { kr } else { kf }, &s3)
        .lhs(1, b2 * kr * rs, &s4)
        .lhs(1, if fixed(F::Bar333) { krf } else { kr }, &bar);
    // 3.34: I_y theta'' - a_1 d1 - a_1c_f d2 + a_2c_r d3 + a_2c_r d4
    //       - a_1 s1 - a_1k_f s2 + a_2 s3 + a_2k_r s4 = 0
    e.acc(2, th, iy)
        .lhs(2, -a1 * if fixed(F::Cf334) { cf } else { 1.0 }, &d1)
        .lhs(2, -a1 * cf, &d2)
        .lhs(2, a2 * cr, &d3)
        .lhs(2, a2 * cr, &d4)
        .lhs(2, -a1 * if fixed(F::Kf334) { kf } else { 1.0 }, &s1)
        .lhs(2, -a1 * kf, &s2)
        .lhs(2, a2 * if fixed(F::Kr334) { kr } else { 1.0 }, &s3)
        .lhs(2, a2 * kr, &s4);
    // 3.35: m_f x_1'' - c_f d1 - k_f s1 - k_R (1/omega)(phi - (x_1 - x_2)/omega)
    //       + k_tf(x_1 - y_1) = 0
    e.acc(3, x1, mf)
        .lhs(3, -cf, &d1)
        .lhs(3, -kf, &s1)
        .lhs(3, -krf / w, &bar)
        .lhs(3, ktf, &[(Q(x1), 1.0), (U(0), -1.0)]);
    // 3.36: m_f x_2'' - c_f d2 - k_f s2 + k_R (1/omega)(phi - (x_1 - x_2)/omega)
    //       + k_tf(x_2 - y_2) = 0
    e.acc(4, x2, mf)
        .lhs(4, -cf, &d2)
        .lhs(4, -kf, &s2)
        .lhs(4, krf / w, &bar)
        .lhs(4, ktf, &[(Q(x2), 1.0), (U(1), -1.0)]);
    // 3.37: m_r x_3'' - c_r(x' - x_3' - b_1 phi' + a_2 theta') - k_r(x - x_3 - b_1 phi + a_2 theta)
    //       + k_tr(x_3 - y_3) = 0
    e.acc(5, x3, mr)
        .lhs(
            5,
            -cr,
            &[
                (Qd(x), 1.0),
                (Qd(x3), -1.0),
                (Qd(ph), -b1 * rs),
                (Qd(th), a2),
            ],
        )
        .lhs(5, -kr, &s3)
        .lhs(5, ktr, &[(Q(x3), 1.0), (U(2), -1.0)]);
    // 3.38: m_r x_4'' - c_r(x' - x_4' + b_2 phi' + a_2 theta') - k_r(x - x_4 + b_2 phi + a_2 theta)
    //       + k_tr(x_4 - y_4) = 0
    e.acc(6, x4, mr)
        .lhs(
            6,
            -cr,
            &[
                (Qd(x), 1.0),
                (Qd(x4), -1.0),
                (Qd(ph), b2 * rs),
                (Qd(th), a2),
            ],
        )
        .lhs(6, -kr, &s4)
        .lhs(6, ktr, &[(Q(x4), 1.0), (U(3), -1.0)]);
    e.done()
}

/// Eqs. 3.42-3.43 as printed (`T`, `V`, and `D`, which is also numbered 3.43).
pub fn fcm_3_42_3_43(p: &Fcm) -> Mats {
    let Fcm {
        m,
        ix,
        iy,
        a1,
        a2,
        b1,
        b2,
        mf,
        mr,
        kf,
        kr,
        cf,
        cr,
        ktf,
        ktr,
        krf,
        ..
    } = *p;
    let w = b1 + b2;
    let (x, ph, th, x1, x2, x3, x4) = (0, 1, 2, 3, 4, 5, 6);
    let mut e = Energies::new(7, 4);
    // 3.42: K = 1/2 m x'^2 + 1/2 I_x phi'^2 + 1/2 I_y theta'^2 + 1/2 m_f(x_1'^2 + x_2'^2)
    //         + 1/2 m_r(x_3'^2 + x_4'^2)
    e.sq(Which::T, m, &[(Qd(x), 1.0)])
        .sq(Which::T, ix, &[(Qd(ph), 1.0)])
        .sq(Which::T, iy, &[(Qd(th), 1.0)])
        .sq(Which::T, mf, &[(Qd(x1), 1.0)])
        .sq(Which::T, mf, &[(Qd(x2), 1.0)])
        .sq(Which::T, mr, &[(Qd(x3), 1.0)])
        .sq(Which::T, mr, &[(Qd(x4), 1.0)]);
    // 3.43 V:
    // 1/2 k_f(x - x_1 + b_1 phi - a_1 theta)^2
    e.sq(
        Which::V,
        kf,
        &[(Q(x), 1.0), (Q(x1), -1.0), (Q(ph), b1), (Q(th), -a1)],
    );
    // + 1/2 k_f(x - x_2 - b_2 phi - a_1 theta)^2
    e.sq(
        Which::V,
        kf,
        &[(Q(x), 1.0), (Q(x2), -1.0), (Q(ph), -b2), (Q(th), -a1)],
    );
    // + 1/2 k_r(x - x_3 - b_1 phi - a_2 theta)^2
    e.sq(
        Which::V,
        kr,
        &[(Q(x), 1.0), (Q(x3), -1.0), (Q(ph), -b1), (Q(th), -a2)],
    );
    // + 1/2 k_r(x - x_4 + b_2 phi + a_2 theta)^2
    e.sq(
        Which::V,
        kr,
        &[(Q(x), 1.0), (Q(x4), -1.0), (Q(ph), b2), (Q(th), a2)],
    );
    // + 1/2 k_R(phi - (x_1 - x_2)/omega)^2
    e.sq(
        Which::V,
        krf,
        &[(Q(ph), 1.0), (Q(x1), -1.0 / w), (Q(x2), 1.0 / w)],
    );
    // + 1/2 k_tf(x_1 - y_1)^2 + 1/2 k_tf(x_2 - y_2)^2 + 1/2 k_tr(x_3 - y_3)^2
    // + 1/2 k_tr(x_4 - y_4)^2
    e.sq(Which::V, ktf, &[(Q(x1), 1.0), (U(0), -1.0)])
        .sq(Which::V, ktf, &[(Q(x2), 1.0), (U(1), -1.0)])
        .sq(Which::V, ktr, &[(Q(x3), 1.0), (U(2), -1.0)])
        .sq(Which::V, ktr, &[(Q(x4), 1.0), (U(3), -1.0)]);
    // 3.43 D:
    // 1/2 c_f(x' - x_1' + b_1 phi' - a_1 theta')^2 + 1/2 c_f(x' - x_2' - b_2 phi' - a_1 theta')^2
    e.sq(
        Which::D,
        cf,
        &[(Qd(x), 1.0), (Qd(x1), -1.0), (Qd(ph), b1), (Qd(th), -a1)],
    )
    .sq(
        Which::D,
        cf,
        &[(Qd(x), 1.0), (Qd(x2), -1.0), (Qd(ph), -b2), (Qd(th), -a1)],
    );
    // + 1/2 c_r(x' - x_3' - b_1 phi' + a_2 theta')^2 + 1/2 c_r(x' - x_4' + b_2 phi' + a_2 theta')^2
    e.sq(
        Which::D,
        cr,
        &[(Qd(x), 1.0), (Qd(x3), -1.0), (Qd(ph), -b1), (Qd(th), a2)],
    )
    .sq(
        Which::D,
        cr,
        &[(Qd(x), 1.0), (Qd(x4), -1.0), (Qd(ph), b2), (Qd(th), a2)],
    );
    e.done()
}

/// The rear anti-roll-bar term of eq. 3.40 as printed, `phi - (x_4 - x_3)/omega_r`, as
/// its gradient over `[x, phi, theta, x1, x2, x3, x4]` (the bar's `h` vector); the
/// corrected one (project convention, `x3` rear-left) is `phi - (x_3 - x_4)/w`.
pub fn fcm_3_40_rear_bar(w: f64) -> [f64; 7] {
    // phi - (x_4 - x_3)/omega_r
    [0.0, 1.0, 0.0, 0.0, 0.0, 1.0 / w, -1.0 / w]
}
