//! Hand-derived reference matrices of the thesis models, corrected.
//!
//! Every entry below was derived by hand from the energies with the project's conventions
//! (docs/conventions.md, contract): a body point at `(x, y)` from the centre of gravity moves by
//! `z = heave + y*roll - x*pitch`; front-left `(a1, b1)`, front-right `(a1, -b2)`, rear-left
//! `(-a2, b1)`, rear-right `(-a2, -b2)`; the better anti-roll bar stores
//! `1/2 kR (phi - (z_left - z_right)/w)^2` with `w = b1 + b2`, the simple one `1/2 kR phi^2`.
//! Nothing here calls `codegen`: the point is to have a second, independent derivation.
//!
//! A spring of rate `k` whose stretch is `g . [q; u]` adds `k g g^T` to the Hessian of `V`;
//! the entries are written out in closed form rather than assembled, so that a reviewer
//! can compare them with a textbook line by line.
//!
//! Equations: `M q'' + C q' + K q = F u + G u'` with `u` the road displacements; the
//! state is `[q; q']`, `A = [[0, I], [-M^-1 K, -M^-1 C]]`, `B = [[0], [M^-1 F, M^-1 G_v]]`
//! where `G_v` keeps the columns of the roads a damper touches (only the quarter car with
//! tyre damping has one).

use nalgebra::DMatrix;

/// Equations of motion `M q'' + C q' + K q = F u + G u'`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mats {
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Damping matrix.
    pub c: DMatrix<f64>,
    /// Stiffness matrix.
    pub k: DMatrix<f64>,
    /// Road displacement input matrix.
    pub f: DMatrix<f64>,
    /// Road velocity input matrix (all roads).
    pub g: DMatrix<f64>,
}

/// State space `x' = A x + B u` over `x = [q; q']`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
}

/// A symmetric `n x n` matrix from its upper triangle, given as `(row, col, value)` with
/// 1-based indices (as the thesis numbers them).
fn sym(n: usize, upper: &[(usize, usize, f64)]) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(n, n);
    for &(i, j, v) in upper {
        a[(i - 1, j - 1)] = v;
        a[(j - 1, i - 1)] = v;
    }
    a
}

/// A general `r x c` matrix from `(row, col, value)`, 1-based.
fn mat(r: usize, c: usize, entries: &[(usize, usize, f64)]) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(r, c);
    for &(i, j, v) in entries {
        a[(i - 1, j - 1)] = v;
    }
    a
}

/// The state space of `M q'' + C q' + K q = F u + G u'` for a *diagonal* `M` (all the
/// thesis models), keeping the road-velocity columns `vel` of `G`.
pub fn state_space_diag(x: &Mats, vel: &[usize]) -> StateSpace {
    let n = x.m.nrows();
    let nr = x.f.ncols();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, nr + vel.len());
    for i in 0..n {
        let mi = x.m[(i, i)];
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -x.k[(i, j)] / mi;
            a[(n + i, n + j)] = -x.c[(i, j)] / mi;
        }
        for j in 0..nr {
            b[(n + i, j)] = x.f[(i, j)] / mi;
        }
        for (s, &j) in vel.iter().enumerate() {
            b[(n + i, nr + s)] = x.g[(i, j)] / mi;
        }
    }
    StateSpace { a, b }
}

fn pairs(v: &[(&str, f64)]) -> Vec<(String, f64)> {
    v.iter().map(|(n, x)| (n.to_string(), *x)).collect()
}

/// Quarter car (`models/qcm.sprung`, thesis eq. 3.9; with `cu > 0` and
/// `models/qcm-tyre-damping.sprung`, eq. 3.12). Coordinates `[xs, xu]`, input `[y]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Qcm {
    /// Sprung mass, kg.
    pub ms: f64,
    /// Unsprung mass, kg.
    pub mu: f64,
    /// Suspension stiffness, N/m.
    pub ks: f64,
    /// Suspension damping, N s/m.
    pub cs: f64,
    /// Tyre stiffness, N/m.
    pub kt: f64,
    /// Tyre damping, N s/m (0 in `qcm.sprung`, which has no tyre damper).
    pub cu: f64,
}

impl Default for Qcm {
    /// The contract defaults (docs/conventions.md) of `qcm.sprung`.
    fn default() -> Self {
        Qcm {
            ms: 500.0,
            mu: 50.0,
            ks: 21000.0,
            cs: 1500.0,
            kt: 150000.0,
            cu: 0.0,
        }
    }
}

impl Qcm {
    /// Defaults of `qcm-tyre-damping.sprung` (`cu = 300`).
    pub fn tyre_damping_default() -> Qcm {
        Qcm {
            cu: 300.0,
            ..Qcm::default()
        }
    }

    /// `M, C, K, F, G`.
    pub fn matrices(&self) -> Mats {
        let Qcm {
            ms,
            mu,
            ks,
            cs,
            kt,
            cu,
        } = *self;
        Mats {
            m: sym(2, &[(1, 1, ms), (2, 2, mu)]),
            c: sym(2, &[(1, 1, cs), (1, 2, -cs), (2, 2, cs + cu)]),
            k: sym(2, &[(1, 1, ks), (1, 2, -ks), (2, 2, ks + kt)]),
            f: mat(2, 1, &[(2, 1, kt)]),
            g: mat(2, 1, &[(2, 1, cu)]),
        }
    }

    /// The state space written out by hand; `tyre_damper` says whether the model has a
    /// tyre damper, which makes the road velocity `y'` a second input.
    pub fn state_space(&self, tyre_damper: bool) -> StateSpace {
        let Qcm {
            ms,
            mu,
            ks,
            cs,
            kt,
            cu,
        } = *self;
        let a = mat(
            4,
            4,
            &[
                (1, 3, 1.0),
                (2, 4, 1.0),
                (3, 1, -ks / ms),
                (3, 2, ks / ms),
                (3, 3, -cs / ms),
                (3, 4, cs / ms),
                (4, 1, ks / mu),
                (4, 2, -(ks + kt) / mu),
                (4, 3, cs / mu),
                (4, 4, -(cs + cu) / mu),
            ],
        );
        let b = if tyre_damper {
            mat(4, 2, &[(4, 1, kt / mu), (4, 2, cu / mu)])
        } else {
            mat(4, 1, &[(4, 1, kt / mu)])
        };
        StateSpace { a, b }
    }

    /// `--set` overrides for the model file (`tyre_damper`: `qcm-tyre-damping.sprung`).
    pub fn overrides(&self, tyre_damper: bool) -> Vec<(String, f64)> {
        let mut v = pairs(&[
            ("ms", self.ms),
            ("mu", self.mu),
            ("ks", self.ks),
            ("cs", self.cs),
            ("kt", self.kt),
        ]);
        if tyre_damper {
            v.push(("cu".into(), self.cu));
        }
        v
    }

    /// Static deflection under gravity `g` (m/s^2), closed form:
    /// `xs = -(ms + mu) g / kt - ms g / ks`, `xu = -(ms + mu) g / kt`.
    pub fn static_deflection(&self, g: f64) -> [f64; 2] {
        let xu = -(self.ms + self.mu) * g / self.kt;
        [xu - self.ms * g / self.ks, xu]
    }

    /// Undamped natural angular frequencies (rad/s), ascending, from the closed form of
    /// the characteristic equation `ms mu w^4 - (ms (ks + kt) + mu ks) w^2 + ks kt = 0`.
    pub fn natural_frequencies(&self) -> [f64; 2] {
        let a = self.ms * self.mu;
        let b = self.ms * (self.ks + self.kt) + self.mu * self.ks;
        let c = self.ks * self.kt;
        let disc = (b * b - 4.0 * a * c).sqrt();
        // The smaller root without cancellation: w1^2 = 2c / (b + disc).
        let w1 = (2.0 * c / (b + disc)).sqrt();
        let w2 = ((b + disc) / (2.0 * a)).sqrt();
        [w1, w2]
    }
}

/// Bicycle car (`models/bcm.sprung`, thesis eq. 3.13). Coordinates `[x, theta, x1, x2]`
/// (x1 front, x2 rear), inputs `[y1, y2]`. Pitch positive lifts the rear: the front
/// mount moves by `x - a1 theta`, the rear one by `x + a2 theta`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bcm {
    /// Half body mass, kg.
    pub m: f64,
    /// Half body pitch inertia, kg m^2.
    pub iy: f64,
    /// Front wheel mass, kg.
    pub m1: f64,
    /// Rear wheel mass, kg.
    pub m2: f64,
    /// Front suspension stiffness, N/m.
    pub k1: f64,
    /// Rear suspension stiffness, N/m.
    pub k2: f64,
    /// Front damping, N s/m.
    pub c1: f64,
    /// Rear damping, N s/m.
    pub c2: f64,
    /// Front tyre stiffness, N/m.
    pub kt1: f64,
    /// Rear tyre stiffness, N/m.
    pub kt2: f64,
    /// CG to front axle, m.
    pub a1: f64,
    /// CG to rear axle, m.
    pub a2: f64,
}

impl Default for Bcm {
    /// The contract defaults (docs/conventions.md) of `bcm.sprung`.
    fn default() -> Self {
        Bcm {
            m: 500.0,
            iy: 1080.0,
            m1: 50.0,
            m2: 50.0,
            k1: 20000.0,
            k2: 22000.0,
            c1: 1500.0,
            c2: 1500.0,
            kt1: 200000.0,
            kt2: 200000.0,
            a1: 1.2,
            a2: 1.6,
        }
    }
}

impl Bcm {
    /// `M, C, K, F, G`.
    pub fn matrices(&self) -> Mats {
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
        } = *self;
        Mats {
            m: sym(4, &[(1, 1, m), (2, 2, iy), (3, 3, m1), (4, 4, m2)]),
            c: sym(
                4,
                &[
                    (1, 1, c1 + c2),
                    (1, 2, a2 * c2 - a1 * c1),
                    (1, 3, -c1),
                    (1, 4, -c2),
                    (2, 2, a1 * a1 * c1 + a2 * a2 * c2),
                    (2, 3, a1 * c1),
                    (2, 4, -a2 * c2),
                    (3, 3, c1),
                    (4, 4, c2),
                ],
            ),
            k: sym(
                4,
                &[
                    (1, 1, k1 + k2),
                    (1, 2, a2 * k2 - a1 * k1),
                    (1, 3, -k1),
                    (1, 4, -k2),
                    (2, 2, a1 * a1 * k1 + a2 * a2 * k2),
                    (2, 3, a1 * k1),
                    (2, 4, -a2 * k2),
                    (3, 3, k1 + kt1),
                    (4, 4, k2 + kt2),
                ],
            ),
            f: mat(4, 2, &[(3, 1, kt1), (4, 2, kt2)]),
            g: DMatrix::zeros(4, 2),
        }
    }

    /// The state space, written out entry by entry (the thesis prints this one).
    pub fn state_space(&self) -> StateSpace {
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
        } = *self;
        let a = mat(
            8,
            8,
            &[
                (1, 5, 1.0),
                (2, 6, 1.0),
                (3, 7, 1.0),
                (4, 8, 1.0),
                // Heave acceleration row.
                (5, 1, -(k1 + k2) / m),
                (5, 2, (a1 * k1 - a2 * k2) / m),
                (5, 3, k1 / m),
                (5, 4, k2 / m),
                (5, 5, -(c1 + c2) / m),
                (5, 6, (a1 * c1 - a2 * c2) / m),
                (5, 7, c1 / m),
                (5, 8, c2 / m),
                // Pitch acceleration row.
                (6, 1, (a1 * k1 - a2 * k2) / iy),
                (6, 2, -(a1 * a1 * k1 + a2 * a2 * k2) / iy),
                (6, 3, -a1 * k1 / iy),
                (6, 4, a2 * k2 / iy),
                (6, 5, (a1 * c1 - a2 * c2) / iy),
                (6, 6, -(a1 * a1 * c1 + a2 * a2 * c2) / iy),
                (6, 7, -a1 * c1 / iy),
                (6, 8, a2 * c2 / iy),
                // Front wheel row.
                (7, 1, k1 / m1),
                (7, 2, -a1 * k1 / m1),
                (7, 3, -(k1 + kt1) / m1),
                (7, 5, c1 / m1),
                (7, 6, -a1 * c1 / m1),
                (7, 7, -c1 / m1),
                // Rear wheel row.
                (8, 1, k2 / m2),
                (8, 2, a2 * k2 / m2),
                (8, 4, -(k2 + kt2) / m2),
                (8, 5, c2 / m2),
                (8, 6, a2 * c2 / m2),
                (8, 8, -c2 / m2),
            ],
        );
        let b = mat(8, 2, &[(7, 1, kt1 / m1), (8, 2, kt2 / m2)]);
        StateSpace { a, b }
    }

    /// `--set` overrides for `bcm.sprung`.
    pub fn overrides(&self) -> Vec<(String, f64)> {
        pairs(&[
            ("m", self.m),
            ("Iy", self.iy),
            ("m1", self.m1),
            ("m2", self.m2),
            ("k1", self.k1),
            ("k2", self.k2),
            ("c1", self.c1),
            ("c2", self.c2),
            ("kt1", self.kt1),
            ("kt2", self.kt2),
            ("a1", self.a1),
            ("a2", self.a2),
        ])
    }
}

/// Anti-roll-bar model of the half car.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bar {
    /// Eq. 3.26 (`hcm.sprung`): `1/2 kR (phi - (x1 - x2)/w)^2`.
    Better,
    /// Eq. 3.25 (`hcm-simple-bar.sprung`): `1/2 kR phi^2`.
    Simple,
}

/// Roll-plane half car (`models/hcm.sprung`, `models/hcm-simple-bar.sprung`, thesis eq.
/// 3.31). Coordinates `[x, phi, x1, x2]` (x1 left at `+b1`, x2 right at `-b2`), inputs
/// `[y1, y2]`. Roll positive lifts the left side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hcm {
    /// Half body mass, kg.
    pub m: f64,
    /// Half body roll inertia, kg m^2.
    pub ix: f64,
    /// Left wheel mass, kg.
    pub m1: f64,
    /// Right wheel mass, kg.
    pub m2: f64,
    /// Suspension stiffness (both sides), N/m.
    pub k: f64,
    /// Damping (both sides), N s/m.
    pub c: f64,
    /// Tyre stiffness, N/m.
    pub kt: f64,
    /// Bar torsional stiffness, N m/rad.
    pub kr: f64,
    /// CG to left track, m.
    pub b1: f64,
    /// CG to right track, m.
    pub b2: f64,
    /// Bar model.
    pub bar: Bar,
}

impl Default for Hcm {
    /// The contract defaults (docs/conventions.md) of `hcm.sprung`.
    fn default() -> Self {
        Hcm {
            m: 750.0,
            ix: 460.0,
            m1: 50.0,
            m2: 50.0,
            k: 20000.0,
            c: 1500.0,
            kt: 200000.0,
            kr: 10000.0,
            b1: 0.75,
            b2: 0.75,
            bar: Bar::Better,
        }
    }
}

impl Hcm {
    /// `M, C, K, F, G`.
    pub fn matrices(&self) -> Mats {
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
            bar,
        } = *self;
        let w = b1 + b2;
        // The better bar adds kR h h^T with h = [0, 1, -1/w, 1/w].
        let e = if bar == Bar::Better { 1.0 } else { 0.0 };
        Mats {
            m: sym(4, &[(1, 1, m), (2, 2, ix), (3, 3, m1), (4, 4, m2)]),
            c: sym(
                4,
                &[
                    (1, 1, 2.0 * c),
                    (1, 2, b1 * c - b2 * c),
                    (1, 3, -c),
                    (1, 4, -c),
                    (2, 2, b1 * b1 * c + b2 * b2 * c),
                    (2, 3, -b1 * c),
                    (2, 4, b2 * c),
                    (3, 3, c),
                    (4, 4, c),
                ],
            ),
            k: sym(
                4,
                &[
                    (1, 1, 2.0 * k),
                    (1, 2, b1 * k - b2 * k),
                    (1, 3, -k),
                    (1, 4, -k),
                    (2, 2, b1 * b1 * k + b2 * b2 * k + kr),
                    (2, 3, -b1 * k - e * kr / w),
                    (2, 4, b2 * k + e * kr / w),
                    (3, 3, k + kt + e * kr / (w * w)),
                    (3, 4, -e * kr / (w * w)),
                    (4, 4, k + kt + e * kr / (w * w)),
                ],
            ),
            f: mat(4, 2, &[(3, 1, kt), (4, 2, kt)]),
            g: DMatrix::zeros(4, 2),
        }
    }

    /// The state space.
    pub fn state_space(&self) -> StateSpace {
        state_space_diag(&self.matrices(), &[])
    }

    /// `--set` overrides for the model file.
    pub fn overrides(&self) -> Vec<(String, f64)> {
        pairs(&[
            ("m", self.m),
            ("Ix", self.ix),
            ("m1", self.m1),
            ("m2", self.m2),
            ("k", self.k),
            ("c", self.c),
            ("kt", self.kt),
            ("kR", self.kr),
            ("b1", self.b1),
            ("b2", self.b2),
        ])
    }
}

/// Which anti-roll bars a full car has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FcmVariant {
    /// `fcm.sprung`: a front bar `kR` (eq. 3.41); `krr` must be 0.
    FrontBar,
    /// `fcm-two-bars.sprung`: bars `kRf` and `kRr` (eq. 3.40, rear bar corrected).
    TwoBars,
    /// `fcm-no-bar.sprung`: no bar; `krf`, `krr` must be 0.
    NoBar,
}

/// Full car (`models/fcm.sprung` and variants, thesis eq. 3.44). Coordinates
/// `[x, phi, theta, x1, x2, x3, x4]` (FL, FR, RL, RR), inputs `[y1, y2, y3, y4]`.
/// Corner displacements: FL `x + b1 phi - a1 theta`, FR `x - b2 phi - a1 theta`,
/// RL `x + b1 phi + a2 theta`, RR `x - b2 phi + a2 theta`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fcm {
    /// Body mass, kg.
    pub m: f64,
    /// Roll inertia, kg m^2.
    pub ix: f64,
    /// Pitch inertia, kg m^2.
    pub iy: f64,
    /// CG to front axle, m.
    pub a1: f64,
    /// CG to rear axle, m.
    pub a2: f64,
    /// CG to left track, m.
    pub b1: f64,
    /// CG to right track, m.
    pub b2: f64,
    /// Front wheel mass, kg.
    pub mf: f64,
    /// Rear wheel mass, kg.
    pub mr: f64,
    /// Front suspension stiffness, N/m.
    pub kf: f64,
    /// Rear suspension stiffness, N/m.
    pub kr: f64,
    /// Front damping, N s/m.
    pub cf: f64,
    /// Rear damping, N s/m.
    pub cr: f64,
    /// Front tyre stiffness, N/m.
    pub ktf: f64,
    /// Rear tyre stiffness, N/m.
    pub ktr: f64,
    /// Front bar, N m/rad (`kR` in `fcm.sprung`, `kRf` in `fcm-two-bars.sprung`).
    pub krf: f64,
    /// Rear bar, N m/rad (`kRr` in `fcm-two-bars.sprung`).
    pub krr: f64,
    /// Which model file.
    pub variant: FcmVariant,
}

impl Default for Fcm {
    /// The contract defaults (docs/conventions.md) of `fcm.sprung`.
    fn default() -> Self {
        Fcm {
            m: 1500.0,
            ix: 460.0,
            iy: 2160.0,
            a1: 1.2,
            a2: 1.6,
            b1: 0.75,
            b2: 0.75,
            mf: 50.0,
            mr: 50.0,
            kf: 20000.0,
            kr: 22000.0,
            cf: 1500.0,
            cr: 1500.0,
            ktf: 200000.0,
            ktr: 200000.0,
            krf: 10000.0,
            krr: 0.0,
            variant: FcmVariant::FrontBar,
        }
    }
}

impl Fcm {
    /// Defaults of `fcm-two-bars.sprung` (`kRf = 10000`, `kRr = 5000`).
    pub fn two_bars_default() -> Fcm {
        Fcm {
            krr: 5000.0,
            variant: FcmVariant::TwoBars,
            ..Fcm::default()
        }
    }

    /// Defaults of `fcm-no-bar.sprung`.
    pub fn no_bar_default() -> Fcm {
        Fcm {
            krf: 0.0,
            variant: FcmVariant::NoBar,
            ..Fcm::default()
        }
    }

    /// `M, C, K, F, G`.
    pub fn matrices(&self) -> Mats {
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
            krr,
            ..
        } = *self;
        let w = b1 + b2;
        let w2 = w * w;
        Mats {
            m: sym(
                7,
                &[
                    (1, 1, m),
                    (2, 2, ix),
                    (3, 3, iy),
                    (4, 4, mf),
                    (5, 5, mf),
                    (6, 6, mr),
                    (7, 7, mr),
                ],
            ),
            c: sym(
                7,
                &[
                    (1, 1, 2.0 * cf + 2.0 * cr),
                    (1, 2, b1 * cf - b2 * cf + b1 * cr - b2 * cr),
                    (1, 3, -2.0 * a1 * cf + 2.0 * a2 * cr),
                    (1, 4, -cf),
                    (1, 5, -cf),
                    (1, 6, -cr),
                    (1, 7, -cr),
                    (2, 2, (b1 * b1 + b2 * b2) * (cf + cr)),
                    (
                        2,
                        3,
                        -a1 * b1 * cf + a1 * b2 * cf + a2 * b1 * cr - a2 * b2 * cr,
                    ),
                    (2, 4, -b1 * cf),
                    (2, 5, b2 * cf),
                    (2, 6, -b1 * cr),
                    (2, 7, b2 * cr),
                    (3, 3, 2.0 * a1 * a1 * cf + 2.0 * a2 * a2 * cr),
                    (3, 4, a1 * cf),
                    (3, 5, a1 * cf),
                    (3, 6, -a2 * cr),
                    (3, 7, -a2 * cr),
                    (4, 4, cf),
                    (5, 5, cf),
                    (6, 6, cr),
                    (7, 7, cr),
                ],
            ),
            k: sym(
                7,
                &[
                    (1, 1, 2.0 * kf + 2.0 * kr),
                    (1, 2, b1 * kf - b2 * kf + b1 * kr - b2 * kr),
                    (1, 3, -2.0 * a1 * kf + 2.0 * a2 * kr),
                    (1, 4, -kf),
                    (1, 5, -kf),
                    (1, 6, -kr),
                    (1, 7, -kr),
                    (2, 2, (b1 * b1 + b2 * b2) * (kf + kr) + krf + krr),
                    (
                        2,
                        3,
                        -a1 * b1 * kf + a1 * b2 * kf + a2 * b1 * kr - a2 * b2 * kr,
                    ),
                    (2, 4, -b1 * kf - krf / w),
                    (2, 5, b2 * kf + krf / w),
                    (2, 6, -b1 * kr - krr / w),
                    (2, 7, b2 * kr + krr / w),
                    (3, 3, 2.0 * a1 * a1 * kf + 2.0 * a2 * a2 * kr),
                    (3, 4, a1 * kf),
                    (3, 5, a1 * kf),
                    (3, 6, -a2 * kr),
                    (3, 7, -a2 * kr),
                    (4, 4, kf + ktf + krf / w2),
                    (4, 5, -krf / w2),
                    (5, 5, kf + ktf + krf / w2),
                    (6, 6, kr + ktr + krr / w2),
                    (6, 7, -krr / w2),
                    (7, 7, kr + ktr + krr / w2),
                ],
            ),
            f: mat(7, 4, &[(4, 1, ktf), (5, 2, ktf), (6, 3, ktr), (7, 4, ktr)]),
            g: DMatrix::zeros(7, 4),
        }
    }

    /// The state space.
    pub fn state_space(&self) -> StateSpace {
        state_space_diag(&self.matrices(), &[])
    }

    /// `--set` overrides for the variant's model file.
    pub fn overrides(&self) -> Vec<(String, f64)> {
        let mut v = pairs(&[
            ("m", self.m),
            ("Ix", self.ix),
            ("Iy", self.iy),
            ("a1", self.a1),
            ("a2", self.a2),
            ("b1", self.b1),
            ("b2", self.b2),
            ("mf", self.mf),
            ("mr", self.mr),
            ("kf", self.kf),
            ("kr", self.kr),
            ("cf", self.cf),
            ("cr", self.cr),
            ("ktf", self.ktf),
            ("ktr", self.ktr),
        ]);
        match self.variant {
            FcmVariant::FrontBar => v.push(("kR".into(), self.krf)),
            FcmVariant::TwoBars => {
                v.push(("kRf".into(), self.krf));
                v.push(("kRr".into(), self.krr));
            }
            FcmVariant::NoBar => {}
        }
        v
    }
}

/// Generic, physically plausible random parameters (distinct left/right, front/rear
/// values, so that no coincidence can hide a difference), for the deterministic tests.
pub mod generic {
    use super::{Bar, Bcm, Fcm, FcmVariant, Hcm, Qcm};
    use crate::compare::Rng;

    /// A quarter car (`cu > 0` when `tyre_damper`).
    pub fn qcm(r: &mut Rng, tyre_damper: bool) -> Qcm {
        Qcm {
            ms: r.range(200.0, 800.0),
            mu: r.range(20.0, 80.0),
            ks: r.range(1.0e4, 6.0e4),
            cs: r.range(500.0, 5000.0),
            kt: r.range(1.0e5, 3.0e5),
            cu: if tyre_damper {
                r.range(10.0, 1000.0)
            } else {
                0.0
            },
        }
    }

    /// A bicycle car.
    pub fn bcm(r: &mut Rng) -> Bcm {
        Bcm {
            m: r.range(300.0, 900.0),
            iy: r.range(500.0, 2500.0),
            m1: r.range(20.0, 80.0),
            m2: r.range(20.0, 80.0),
            k1: r.range(1.0e4, 6.0e4),
            k2: r.range(1.0e4, 6.0e4),
            c1: r.range(500.0, 5000.0),
            c2: r.range(500.0, 5000.0),
            kt1: r.range(1.0e5, 3.0e5),
            kt2: r.range(1.0e5, 3.0e5),
            a1: r.range(0.8, 1.8),
            a2: r.range(0.8, 1.8),
        }
    }

    /// A half car.
    pub fn hcm(r: &mut Rng, bar: Bar) -> Hcm {
        Hcm {
            m: r.range(400.0, 1000.0),
            ix: r.range(200.0, 800.0),
            m1: r.range(20.0, 80.0),
            m2: r.range(20.0, 80.0),
            k: r.range(1.0e4, 6.0e4),
            c: r.range(500.0, 5000.0),
            kt: r.range(1.0e5, 3.0e5),
            kr: r.range(1.0e3, 3.0e4),
            b1: r.range(0.5, 1.0),
            b2: r.range(0.5, 1.0),
            bar,
        }
    }

    /// A full car of the given variant (bars zero where the variant has none).
    pub fn fcm(r: &mut Rng, variant: FcmVariant) -> Fcm {
        let krf = r.range(1.0e3, 3.0e4);
        let krr = r.range(1.0e3, 3.0e4);
        Fcm {
            m: r.range(800.0, 2500.0),
            ix: r.range(300.0, 900.0),
            iy: r.range(1000.0, 4000.0),
            a1: r.range(0.8, 1.8),
            a2: r.range(0.8, 1.8),
            b1: r.range(0.5, 1.0),
            b2: r.range(0.5, 1.0),
            mf: r.range(20.0, 80.0),
            mr: r.range(20.0, 80.0),
            kf: r.range(1.0e4, 6.0e4),
            kr: r.range(1.0e4, 6.0e4),
            cf: r.range(500.0, 5000.0),
            cr: r.range(500.0, 5000.0),
            ktf: r.range(1.0e5, 3.0e5),
            ktr: r.range(1.0e5, 3.0e5),
            krf: if variant == FcmVariant::NoBar {
                0.0
            } else {
                krf
            },
            krr: if variant == FcmVariant::TwoBars {
                krr
            } else {
                0.0
            },
            variant,
        }
    }
}
