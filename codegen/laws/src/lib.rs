//! # sprung-laws: the force laws of nonlinear elements, at numbers
//!
//! A tyre that lifts off, a bump or rebound stop, an asymmetric damper, a tabulated
//! damper: each law is a force along an element's compression `c` (positive when its ends
//! close) and its rate `c'`, as a deviation from static equilibrium. The language states
//! the laws exactly (`model_dsl`), the derivation keeps them symbolic
//! (`codegen::lagrange::NlLaw`); here they are at parameter values, in floating point.
//!
//! This crate depends on nothing, so that the two numeric paths share one definition: the
//! runtime evaluation of a derivation (`codegen::numeric`) and the simulation of a
//! numeric vehicle (`sprung_ride::nonlinear`), which knows no `codegen`.
//!
//! ```
//! use sprung_laws::Law;
//! // A damper 2.5 times stiffer in rebound than in compression.
//! let d = Law::Bilinear { comp: 1000.0, reb: 2500.0 };
//! assert_eq!(d.force(0.0, 0.2), 200.0);
//! assert_eq!(d.force(0.0, -0.2), -500.0);
//! // Its linearisation is the mean slope; the correction is what the law adds to it.
//! assert_eq!(d.linear(), (0.0, 1750.0));
//! assert!((d.correction(0.0, -0.2) - (-500.0 + 350.0)).abs() < 1e-12);
//! // A tyre carrying 5000 N lifts off when its compression falls 0.025 m below static.
//! let t = Law::LiftOff { ft0: 5000.0, k: 2e5, d: 0.0 };
//! assert_eq!(t.force(-0.03, 0.0), -5000.0);
//! ```
//!
//! # Road edges: the impulse of a step
//! A road that steps by `dh` at an instant (a kerb, a pothole's or a cleat's edge) is
//! the limit of ever steeper ramps: a ramp of duration `tau` moves the road at `dh / tau`.
//! Over it an element whose stretch runs to that road has the rate `c' = s / tau +
//! O(1)`, with `s = (dc/dy) dh` the change of its compression through the road (the
//! masses' velocities stay bounded and their positions move by `O(tau)`), while `c`
//! stays bounded. The impulse of its force is `P = lim_{tau -> 0} integral_0^tau F(c(t),
//! c'(t)) dt`. A term of `F` bounded in `c'` gives `O(tau)`, so only the growth of the
//! law at an infinite rate survives: `P = lim_{r -> +-inf} tau F(c, s / tau)`, the law's
//! slope at infinity in the direction the edge drives it, times `s`
//! ([`Law::impulse`]):
//!
//! - a linear damper (or the damping of a tyre without `liftoff`): `d s`;
//! - [`Law::LiftOff`], `max(0, ft0 + k c + d c') - ft0`: `tau max(0, ft0 + k c + d (s /
//!   tau + O(1))) -> max(0, d s)`. A push (`s > 0`, a step up) gives `d s`, a pull (`s <
//!   0`, a step down) gives nothing: the argument goes to minus infinity, the tyre
//!   carries 0 N over the whole edge, and the linear `d s` would be a pull that a tyre
//!   off the road cannot give. The contact of this law is the sign of the whole argument
//!   (spring plus damper), not a geometric gap: over a steep enough ramp `d s / tau`
//!   outweighs any bounded `ft0 + k c`, so the sign over the whole edge is that of `d s`,
//!   and contact neither opens nor closes inside the edge in the limit. A step up under
//!   a wheel in the air therefore pushes it with the full `d s` (a law with a geometric
//!   contact would give `d max(0, s - gap)`; this one is not that law). After the edge
//!   the contact is read afresh at the new compression and velocity: a step up too small
//!   to close a gap pushes, then leaves the wheel in the air again;
//! - [`Law::Stop`]: its force does not depend on `c'`: `0`;
//! - [`Law::Bilinear`]: the coefficient of the branch the edge drives: `comp s` for `s >
//!   0`, `reb s` for `s < 0`;
//! - [`Law::Table`], extended linearly past its ends: beyond the last knot `F = f_n +
//!   m_+ (c' - v_n)`, so `tau F(s / tau) -> m_+ s` for `s > 0` (the last segment's
//!   slope) and `m_- s` for `s < 0` (the first segment's); a table whose end is flat
//!   gives no impulse.
//!
//! The language has no element in series with another (each joins two points), and its
//! stops are undamped, so these are all the cases. The linear part of a model (`C` and
//! the road-velocity columns `B_v` of its state space) already holds `d_lin s`, the
//! impulse of the linearisation; what a nonlinear element adds at an edge is
//! [`Law::correction_impulse`], `P - d_lin s`, along the same weights as its
//! correction. The masses' velocities jump by `M^-1 J^T P`; positions do not jump.
//! A slope jump of the road (a kink: `y'` jumps, `y` does not) has `s = 0` and moves
//! nothing.
//!
//! ```
//! use sprung_laws::Law;
//! // A damped tyre that lifts off: a 0.05 m step up pushes with 300 * 0.05 N s,
//! // a step down pulls nothing (the linearisation would pull with -15 N s).
//! let t = Law::LiftOff { ft0: 5000.0, k: 2e5, d: 300.0 };
//! assert_eq!(t.impulse(0.05), 15.0);
//! assert_eq!(t.impulse(-0.05), 0.0);
//! assert_eq!(t.correction_impulse(-0.05), 15.0);
//! ```

/// A nonlinear force law at parameter values, along an element's compression `c`
/// (positive when its ends close; `cd` is `c'`). Every force is the deviation from
/// static equilibrium, positive pushing the ends apart.
#[derive(Clone, Debug, PartialEq)]
pub enum Law {
    /// Unilateral tyre: `max(0, ft0 + k c + d c') - ft0`; airborne while
    /// `ft0 + k c + d c' < 0`.
    LiftOff {
        /// Static load, N.
        ft0: f64,
        /// Stiffness.
        k: f64,
        /// Damping.
        d: f64,
    },
    /// Stop: `k max(0, c - gap)` in compression, `-k max(0, -c - gap)` in extension.
    Stop {
        /// Whether it acts in compression.
        compression: bool,
        /// Gap.
        gap: f64,
        /// Stiffness.
        k: f64,
    },
    /// `comp c'` for `c' > 0`, `reb c'` otherwise.
    Bilinear {
        /// Compression coefficient.
        comp: f64,
        /// Rebound coefficient.
        reb: f64,
    },
    /// Piecewise-linear `F(c')` through `(v[i], f[i])`, `v` strictly increasing,
    /// extended linearly beyond the ends.
    Table {
        /// Velocities.
        v: Vec<f64>,
        /// Forces.
        f: Vec<f64>,
        /// The linearised slope.
        slope: f64,
    },
}

impl Law {
    /// The deviation force at compression `c` and rate `cd`.
    #[inline]
    #[must_use]
    pub fn force(&self, c: f64, cd: f64) -> f64 {
        match self {
            Law::LiftOff { ft0, k, d } => (ft0 + k * c + d * cd).max(0.0) - ft0,
            Law::Stop {
                compression: true,
                gap,
                k,
            } => k * (c - gap).max(0.0),
            Law::Stop {
                compression: false,
                gap,
                k,
            } => -k * (-c - gap).max(0.0),
            Law::Bilinear { comp, reb } => {
                if cd > 0.0 {
                    comp * cd
                } else {
                    reb * cd
                }
            }
            Law::Table { v, f, .. } => table(v, f, cd),
        }
    }

    /// `(stiffness, damping)` of the linearisation at equilibrium, which `K` and `C`
    /// hold: a tyre in contact, a stop open, a damper at its mean or origin slope.
    pub fn linear(&self) -> (f64, f64) {
        match self {
            Law::LiftOff { k, d, .. } => (*k, *d),
            Law::Stop { .. } => (0.0, 0.0),
            Law::Bilinear { comp, reb } => (0.0, 0.5 * (comp + reb)),
            Law::Table { slope, .. } => (0.0, *slope),
        }
    }

    /// The force minus its linearisation: what the nonlinear model adds to the linear one.
    #[inline]
    #[must_use]
    pub fn correction(&self, c: f64, cd: f64) -> f64 {
        match self {
            // max(0, P) - P = max(0, -P).
            Law::LiftOff { ft0, k, d } => (-(ft0 + k * c + d * cd)).max(0.0),
            Law::Bilinear { comp, reb } => 0.5 * (comp - reb) * cd.abs(),
            Law::Table { v, f, slope } => table(v, f, cd) - slope * cd,
            Law::Stop { .. } => self.force(c, cd),
        }
    }

    /// The impulse (N s, or N m s) of the force over a road edge that changes the
    /// compression by `s` through the element's rate, in the limit of a ramp of vanishing
    /// duration: `lim_{tau -> 0} tau F(c, s / tau)` (see the crate docs, "Road edges"):
    /// `max(0, d s)` for a lift-off tyre, `0` for a stop, `comp s` or `reb s` for an
    /// asymmetric damper, the end slope times `s` for a table.
    #[must_use]
    pub fn impulse(&self, s: f64) -> f64 {
        match self {
            Law::LiftOff { d, .. } => (d * s).max(0.0),
            Law::Stop { .. } => 0.0,
            Law::Bilinear { .. } => self.force(0.0, s),
            Law::Table { v, f, .. } => {
                let n = v.len().min(f.len());
                if n < 2 || s == 0.0 {
                    return 0.0;
                }
                let (a, b) = if s > 0.0 { (n - 2, n - 1) } else { (0, 1) };
                s * (f[b] - f[a]) / (v[b] - v[a])
            }
        }
    }

    /// [`Law::impulse`] minus the impulse `d_lin s` of the linearisation (which the
    /// linear part of a model applies): what the element adds to a road edge's jump.
    #[must_use]
    pub fn correction_impulse(&self, s: f64) -> f64 {
        self.impulse(s) - self.linear().1 * s
    }

    /// How many switching functions the law has ([`Law::switch_affine`]): one for a tyre,
    /// a stop or an asymmetric damper; a table's inner knots (its end knots are no kinks,
    /// the table being extended linearly past them).
    #[must_use]
    pub fn switch_count(&self) -> usize {
        match self {
            Law::Table { v, .. } => v.len().saturating_sub(2),
            _ => 1,
        }
    }

    /// Switching function `k` as an affine function of `(c, c')`: `(s0, sc, sd)` with
    /// `g = s0 + sc c + sd c'`, positive on the branch it names: a lift-off tyre airborne
    /// (its contact force `ft0 + k c + d c'` negative), a stop engaged, an asymmetric
    /// damper compressing, a table above its inner knot `k + 1`. Each changes sign where
    /// the force has a kink; `sprung_lti::ode` locates the changes.
    #[must_use]
    pub fn switch_affine(&self, k: usize) -> (f64, f64, f64) {
        match self {
            Law::LiftOff { ft0, k, d } => (-ft0, -k, -d),
            Law::Stop {
                compression: true,
                gap,
                ..
            } => (-gap, 1.0, 0.0),
            Law::Stop { gap, .. } => (-gap, -1.0, 0.0),
            Law::Bilinear { .. } => (0.0, 0.0, 1.0),
            Law::Table { v, .. } => (-v[k + 1], 0.0, 1.0),
        }
    }

    /// The switching functions at `(c, c')` ([`Law::switch_affine`] evaluated), into the
    /// first [`Law::switch_count`] entries of `g`.
    pub fn switches(&self, c: f64, cd: f64, g: &mut [f64]) {
        for (k, gk) in g.iter_mut().take(self.switch_count()).enumerate() {
            let (s0, sc, sd) = self.switch_affine(k);
            *gk = s0 + sc * c + sd * cd;
        }
    }

    /// The force on the branch `side` (the sides of its switching functions, `true` where
    /// positive) as an affine function of `(c, c')`: `(f0, fc, fd)` with force
    /// `f0 + fc c + fd c'`, the branch extended linearly past its kinks. On the side
    /// where `(c, c')` lies it is [`Law::force`].
    #[inline]
    #[must_use]
    pub fn affine_on(&self, side: &[bool]) -> (f64, f64, f64) {
        match self {
            Law::LiftOff { ft0, k, d } => {
                if side[0] {
                    (-ft0, 0.0, 0.0)
                } else {
                    (0.0, *k, *d)
                }
            }
            Law::Stop {
                compression,
                gap,
                k,
            } => {
                if !side[0] {
                    (0.0, 0.0, 0.0)
                } else if *compression {
                    (-k * gap, *k, 0.0)
                } else {
                    (k * gap, *k, 0.0)
                }
            }
            Law::Bilinear { comp, reb } => (0.0, 0.0, if side[0] { *comp } else { *reb }),
            Law::Table { v, f, .. } => {
                let s = side.iter().filter(|b| **b).count();
                let slope = (f[s + 1] - f[s]) / (v[s + 1] - v[s]);
                (f[s] - slope * v[s], 0.0, slope)
            }
        }
    }

    /// [`Law::affine_on`] at `(c, c')`, written as each piece rounds best (a stop's
    /// `k (c - gap)`, a table's segment from its knot): the sparse reference of the
    /// frozen-branch field.
    #[inline]
    #[must_use]
    pub fn force_on(&self, c: f64, cd: f64, side: &[bool]) -> f64 {
        match self {
            Law::LiftOff { ft0, k, d } => {
                if side[0] {
                    -ft0
                } else {
                    k * c + d * cd
                }
            }
            Law::Stop {
                compression,
                gap,
                k,
            } => {
                if !side[0] {
                    0.0
                } else if *compression {
                    k * (c - gap)
                } else {
                    k * (c + gap)
                }
            }
            Law::Bilinear { comp, reb } => {
                if side[0] {
                    comp * cd
                } else {
                    reb * cd
                }
            }
            Law::Table { v, f, .. } => {
                let s = side.iter().filter(|b| **b).count();
                let slope = (f[s + 1] - f[s]) / (v[s + 1] - v[s]);
                f[s] + slope * (cd - v[s])
            }
        }
    }
}

/// Linear interpolation in a table, extended linearly beyond its ends.
fn table(v: &[f64], f: &[f64], x: f64) -> f64 {
    let n = v.len().min(f.len());
    if n < 2 {
        return 0.0;
    }
    // The segment: the last start at or left of x, clamped to the end segments.
    let i = v[1..n - 1].partition_point(|&vi| vi <= x);
    let (v0, v1, f0, f1) = (v[i], v[i + 1], f[i], f[i + 1]);
    f0 + (x - v0) * (f1 - f0) / (v1 - v0)
}

#[cfg(test)]
mod tests {
    use super::Law;

    fn laws() -> Vec<Law> {
        vec![
            Law::LiftOff {
                ft0: 5000.0,
                k: 2e5,
                d: 300.0,
            },
            Law::LiftOff {
                ft0: 5000.0,
                k: 2e5,
                d: 0.0,
            },
            Law::Stop {
                compression: true,
                gap: 0.06,
                k: 2e5,
            },
            Law::Stop {
                compression: false,
                gap: 0.08,
                k: 1e5,
            },
            Law::Bilinear {
                comp: 1000.0,
                reb: 2500.0,
            },
            Law::Table {
                v: vec![-1.0, -0.2, 0.0, 0.3, 1.5],
                f: vec![-3000.0, -1000.0, 0.0, 600.0, 1200.0],
                slope: 3500.0,
            },
            // A flat end: no impulse past it.
            Law::Table {
                v: vec![-0.5, 0.0, 0.5],
                f: vec![-800.0, 0.0, 800.0],
                slope: 1600.0,
            },
        ]
    }

    /// The frozen-branch forms against the law itself, on a grid of `(c, c')` in every
    /// regime: the force on the side where `(c, c')` lies is [`Law::force`], in both of its
    /// forms; each switching function is positive exactly on the branch it names; a
    /// branch continued across its kink is the linear extension (no jump at a located
    /// root).
    #[test]
    fn frozen_branches_agree_with_the_law_on_their_own_side() {
        for law in laws() {
            let ns = law.switch_count();
            let mut g = vec![0.0; ns];
            let mut side = vec![false; ns];
            for i in 0..=40 {
                for j in 0..=40 {
                    // Off the grid of knots and gaps (an irrational-ish step).
                    let c = -0.15 + 0.3 * f64::from(i) / 40.0 + 1.1e-4;
                    let cd = -2.0 + 4.0 * f64::from(j) / 40.0 + 3.7e-3;
                    law.switches(c, cd, &mut g);
                    for k in 0..ns {
                        side[k] = g[k] > 0.0;
                    }
                    let want = law.force(c, cd);
                    let f = law.force_on(c, cd, &side);
                    assert!(
                        (f - want).abs() <= 1e-9 * want.abs().max(1.0),
                        "{law:?} at ({c}, {cd}): {f} vs {want}"
                    );
                    let (f0, fc, fd) = law.affine_on(&side);
                    let a = f0 + fc * c + fd * cd;
                    assert!(
                        (a - f).abs() <= 1e-9 * f.abs().max(1.0),
                        "{law:?}: {a} vs {f}"
                    );
                    // What each side means.
                    match &law {
                        Law::LiftOff { ft0, k, d } => {
                            assert_eq!(side[0], ft0 + k * c + d * cd < 0.0, "{law:?}")
                        }
                        Law::Stop { .. } => assert_eq!(side[0], want != 0.0, "{law:?}"),
                        Law::Bilinear { .. } => assert_eq!(side[0], cd > 0.0),
                        Law::Table { v, .. } => {
                            assert_eq!(ns, v.len() - 2);
                            for k in 0..ns {
                                assert_eq!(side[k], cd > v[k + 1], "{law:?} knot {k}");
                            }
                        }
                    }
                }
            }
            if let Law::Stop {
                gap, compression, ..
            } = law
            {
                let at = if compression { gap } else { -gap };
                let a = law.force_on(at, 0.0, &[true]);
                let b = law.force_on(at, 0.0, &[false]);
                assert!((a - b).abs() < 1e-9);
            }
        }
    }

    /// The impulse is the limit of `tau F(c, s / tau + r)` (a ramp of duration `tau`
    /// at any bounded compression `c` and rate `r`), computed from `force` alone, with
    /// an error that shrinks as `tau`.
    #[test]
    fn impulse_is_the_limit_of_steeper_ramps_of_the_force() {
        for law in laws() {
            for s in [-0.08, -0.03, -1e-4, 0.0, 1e-4, 0.02, 0.1] {
                let want = law.impulse(s);
                for (c, r) in [(0.0, 0.0), (-0.04, 0.7), (0.09, -1.3)] {
                    let mut last = f64::INFINITY;
                    for tau in [1e-4, 1e-6, 1e-8] {
                        let got = tau * law.force(c, s / tau + r);
                        let e = (got - want).abs();
                        // Bounded terms (a static load, a spring, a knot) times tau.
                        assert!(
                            e <= 2e4 * tau + 1e-12,
                            "{law:?} s {s} tau {tau}: {got} vs {want}"
                        );
                        assert!(e <= last + 1e-12, "{law:?}: not converging");
                        last = e;
                    }
                }
                assert!((law.correction_impulse(s) - (want - law.linear().1 * s)).abs() < 1e-12);
            }
        }
        // The cases by hand.
        let t = &laws()[0];
        assert_eq!(t.impulse(0.05), 15.0);
        assert_eq!(t.impulse(-0.05), 0.0);
        let b = &laws()[4];
        assert_eq!(b.impulse(0.01), 10.0);
        assert_eq!(b.impulse(-0.01), -25.0);
        let tb = &laws()[5];
        assert!((tb.impulse(0.1) - 50.0).abs() < 1e-12);
        assert!((tb.impulse(-0.1) + 250.0).abs() < 1e-12);
        assert_eq!(laws()[2].impulse(0.1), 0.0);
    }
}
