//! # sprung-laws: the one definition of each nonlinear element's force law
//!
//! A tyre that lifts off, a bump or rebound stop, an asymmetric damper, a tabulated
//! damper: each law is a force along an element's compression `c` (positive when its ends
//! close) and its rate `c'`, as a deviation from static equilibrium. Each is defined here
//! once, as data generic over its coefficient ([`Coef`]): the language's parameter
//! expressions (`sprung_dsl::Law`), the derivation's exact Laurent polynomials
//! (`sprung_derivation::lagrange::NlLaw`), the emitter's symbolic constants, and `f64` for the
//! runtime evaluation (`sprung_derivation::numeric`) and the simulation (`sprung_ride::nonlinear`).
//!
//! A law is piecewise affine in `(c, c')`. Its data ([`Law`]'s methods, each one `match`
//! over the variants) are:
//!
//! - its **switching functions** `g_k = a + b c + d c'` ([`Law::switch`], [`Law::switch_count`]):
//!   affine, positive on the branch they name, changing sign where the force has a kink
//!   (`sprung_lti::ode` locates the changes; an FMU reports them as event indicators);
//! - its **base piece** ([`Law::base`]), the force where every switching function is
//!   negative, and the **change of slope** across each switching function ([`Law::jump`]),
//!   so that `F = base + sum_k jump_k max(0, g_k)` everywhere and, on a branch (the sides of
//!   the switching functions, `true` where positive), the affine piece
//!   `base + sum_{k on} jump_k g_k` ([`Law::piece`]);
//! - its **linearisation** at equilibrium ([`Law::linearisation`]), which the linear part
//!   of a model (`K`, `C`) holds.
//!
//! Everything else is derived from those by one generic walk: the force, the correction
//! (force minus linearisation), the frozen-branch forms, the impulse at a road edge, and
//! the branch-free hinge form that the emitter writes as tokens ([`Law::correction_form`],
//! [`Law::impulse_form`]). A new law is a variant here plus its syntax in `sprung_dsl`.
//!
//! This crate depends on nothing (the exact types implement [`Coef`] where they live),
//! so that the numeric crates read it without the front end.
//!
//! ```
//! use sprung_laws::Law;
//! // A damper 2.5 times stiffer in rebound than in compression.
//! let d = Law::Asymmetric { compression: 1000.0, rebound: 2500.0 };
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
//! slope at infinity in the direction the edge drives it, times `s` ([`Law::impulse`]:
//! the `c'` coefficient of the piece on the branch where each switching function's `c'`
//! term has the sign of `s`):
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
//! - [`Law::Asymmetric`]: the coefficient of the branch the edge drives: `compression s`
//!   for `s > 0`, `rebound s` for `s < 0`;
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

/// A coefficient of a law: what the generic walk over a law's pieces computes with. Each
/// operation may refuse (`None`: an exact overflow, a division the type cannot do); `f64`
/// never refuses. [`Coef::is_zero`] is an exact zero test for the exact types (a term
/// with a zero coefficient is left out of emitted code) and `== 0.0` for numbers.
pub trait Coef: Clone {
    /// Zero.
    fn zero() -> Self;
    /// One.
    fn one() -> Self;
    /// `self + o`.
    fn add(&self, o: &Self) -> Option<Self>;
    /// `-self`.
    fn neg(&self) -> Option<Self>;
    /// `self * o`.
    fn mul(&self, o: &Self) -> Option<Self>;
    /// `self / o`.
    fn div(&self, o: &Self) -> Option<Self>;
    /// Whether it is zero.
    fn is_zero(&self) -> bool;
    /// `self - o`.
    fn sub(&self, o: &Self) -> Option<Self> {
        self.add(&o.neg()?)
    }
    /// `self / 2`.
    fn half(&self) -> Option<Self> {
        self.div(&Self::one().add(&Self::one())?)
    }
}

impl Coef for f64 {
    fn zero() -> f64 {
        0.0
    }
    fn one() -> f64 {
        1.0
    }
    fn add(&self, o: &f64) -> Option<f64> {
        Some(self + o)
    }
    fn neg(&self) -> Option<f64> {
        Some(-self)
    }
    fn mul(&self, o: &f64) -> Option<f64> {
        Some(self * o)
    }
    fn div(&self, o: &f64) -> Option<f64> {
        Some(self / o)
    }
    fn is_zero(&self) -> bool {
        *self == 0.0
    }
    fn sub(&self, o: &f64) -> Option<f64> {
        Some(self - o)
    }
    fn half(&self) -> Option<f64> {
        Some(0.5 * self)
    }
}

/// An affine function of an element's compression and its rate, `a + b c + d c'`: a
/// piece of a law's force, or a switching function.
#[derive(Clone, Debug, PartialEq)]
pub struct Affine<C> {
    /// The constant.
    pub a: C,
    /// The coefficient of the compression `c`.
    pub b: C,
    /// The coefficient of its rate `c'`.
    pub d: C,
}

impl<C: Coef> Affine<C> {
    /// `a + b c + d c'` from its coefficients.
    pub fn new(a: C, b: C, d: C) -> Affine<C> {
        Affine { a, b, d }
    }

    /// Zero.
    pub fn zero() -> Affine<C> {
        Affine::new(C::zero(), C::zero(), C::zero())
    }

    /// `self + o`.
    pub fn add(&self, o: &Affine<C>) -> Option<Affine<C>> {
        Some(Affine::new(
            self.a.add(&o.a)?,
            self.b.add(&o.b)?,
            self.d.add(&o.d)?,
        ))
    }

    /// `self - o`.
    pub fn sub(&self, o: &Affine<C>) -> Option<Affine<C>> {
        Some(Affine::new(
            self.a.sub(&o.a)?,
            self.b.sub(&o.b)?,
            self.d.sub(&o.d)?,
        ))
    }

    /// `s * self`.
    pub fn scale(&self, s: &C) -> Option<Affine<C>> {
        Some(Affine::new(
            s.mul(&self.a)?,
            s.mul(&self.b)?,
            s.mul(&self.d)?,
        ))
    }

    /// Whether every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        self.a.is_zero() && self.b.is_zero() && self.d.is_zero()
    }

    /// Whether it reads the compression, and its rate (a non-zero coefficient).
    pub fn reads(&self) -> (bool, bool) {
        (!self.b.is_zero(), !self.d.is_zero())
    }
}

impl<C> Affine<C> {
    /// The coefficients mapped by `f`, in the order `a`, `b`, `d`.
    pub fn try_map<D>(&self, mut f: impl FnMut(&C) -> Option<D>) -> Option<Affine<D>> {
        Some(Affine {
            a: f(&self.a)?,
            b: f(&self.b)?,
            d: f(&self.d)?,
        })
    }
}

impl Affine<f64> {
    /// Its value at `(c, c')`.
    #[inline]
    #[must_use]
    pub fn at(&self, c: f64, cd: f64) -> f64 {
        self.a + self.b * c + self.d * cd
    }
}

/// A continuous piecewise-affine function in hinge form, `affine + sum_i scale_i max(0,
/// g_i)`, or `scale |g|` ([`Form::Abs`]) where that is the same function: what the emitter
/// writes branch-free (each `max(0, .)` a select). Terms with an exactly zero scale or
/// switching function are left out, and ramps of one switching function are summed.
#[derive(Clone, Debug, PartialEq)]
pub enum Form<C> {
    /// `affine + sum_i scale_i max(0, g_i)`.
    Hinge {
        /// The affine part.
        affine: Affine<C>,
        /// `(scale_i, g_i)`.
        ramps: Vec<(C, Affine<C>)>,
    },
    /// `scale |g|`: one ramp whose affine part is `-scale_1 g / 2`.
    Abs {
        /// `scale_1 / 2`.
        scale: C,
        /// The switching function.
        g: Affine<C>,
    },
}

impl<C> Form<C> {
    /// The coefficients mapped by `f`, in a fixed order (the affine part, then each ramp's
    /// scale and switching function; an absolute value's scale, then its function).
    pub fn try_map<D>(&self, mut f: impl FnMut(&C) -> Option<D>) -> Option<Form<D>> {
        Some(match self {
            Form::Hinge { affine, ramps } => Form::Hinge {
                affine: affine.try_map(&mut f)?,
                ramps: ramps
                    .iter()
                    .map(|(s, g)| Some((f(s)?, g.try_map(&mut f)?)))
                    .collect::<Option<_>>()?,
            },
            Form::Abs { scale, g } => Form::Abs {
                scale: f(scale)?,
                g: g.try_map(&mut f)?,
            },
        })
    }
}

impl<C: Coef> Form<C> {
    /// The hinge form `affine + sum scale_i max(0, g_i)`, simplified: zero terms left
    /// out, ramps of one switching function summed, `scale |g|` recognised.
    pub fn new(affine: Affine<C>, ramps: Vec<(C, Affine<C>)>) -> Option<Form<C>> {
        let mut kept: Vec<(C, Affine<C>)> = Vec::new();
        for (s, g) in ramps {
            if s.is_zero() || g.is_zero() {
                continue;
            }
            let mut merged = false;
            for (ks, kg) in kept.iter_mut() {
                if kg.sub(&g)?.is_zero() {
                    *ks = ks.add(&s)?;
                    merged = true;
                    break;
                }
            }
            if !merged {
                kept.push((s, g));
            }
        }
        kept.retain(|(s, _)| !s.is_zero());
        if let [(s, g)] = kept.as_slice() {
            let half = s.half()?;
            if affine.add(&g.scale(&half)?)?.is_zero() {
                return Some(Form::Abs {
                    scale: half,
                    g: g.clone(),
                });
            }
        }
        Some(Form::Hinge {
            affine,
            ramps: kept,
        })
    }

    /// Whether it reads the compression, and its rate.
    pub fn reads(&self) -> (bool, bool) {
        let mut r = (false, false);
        let mut or = |a: &Affine<C>| {
            let (c, cd) = a.reads();
            r = (r.0 || c, r.1 || cd);
        };
        match self {
            Form::Hinge { affine, ramps } => {
                or(affine);
                ramps.iter().for_each(|(_, g)| or(g));
            }
            Form::Abs { g, .. } => or(g),
        }
        r
    }

    /// Whether it is identically zero.
    pub fn is_zero(&self) -> bool {
        matches!(self, Form::Hinge { affine, ramps } if affine.is_zero() && ramps.is_empty())
    }
}

/// A nonlinear force law along an element's compression `c` (positive when its ends
/// close; `cd` is `c'`), with coefficients of type `C` (`f64` by default) and a tyre's
/// static load of type `L` (`C` by default; `()` where the static load is not yet known:
/// in the language and the exact derivation, before the static equilibrium is solved).
/// Every force is the deviation from static equilibrium, positive pushing the ends apart.
#[derive(Clone, Debug, PartialEq)]
pub enum Law<C = f64, L = C> {
    /// Unilateral tyre: `max(0, ft0 + k c + d c') - ft0`; airborne while
    /// `ft0 + k c + d c' < 0`. Linearised: in contact (`k`, `d`).
    LiftOff {
        /// Static load, N (from the linear model's equilibrium under gravity).
        ft0: L,
        /// Stiffness.
        k: C,
        /// Damping (zero when none is given).
        d: C,
    },
    /// Stop: `k max(0, c - gap)` in compression (a bump stop), `-k max(0, -c - gap)` in
    /// extension (a rebound stop). Linearised: open.
    Stop {
        /// Whether it acts in compression (else in extension).
        compression: bool,
        /// The gap from static equilibrium, m (or rad).
        gap: C,
        /// Its stiffness once engaged.
        k: C,
    },
    /// A damper: `compression c'` for `c' > 0`, `rebound c'` otherwise. Linearised: the
    /// mean of the two, the equivalent linear damper of a harmonic motion.
    Asymmetric {
        /// Coefficient in compression.
        compression: C,
        /// Coefficient in rebound.
        rebound: C,
    },
    /// A piecewise-linear force against `c'` through `points` (`(v, F)`, `v` strictly
    /// increasing), extended linearly beyond its ends. Linearised: `slope` (the mean of
    /// the two segments' slopes that meet at `v = 0`, or the slope of the one that crosses
    /// it).
    Table {
        /// `(v, F)`.
        points: Vec<(C, C)>,
        /// The linearised slope.
        slope: C,
    },
}

impl<C, L> Law<C, L> {
    /// How many switching functions the law has ([`Law::switch`]): one for a tyre, a stop
    /// or an asymmetric damper; a table's inner knots (its end knots are no kinks, the
    /// table being extended linearly past them).
    #[must_use]
    pub fn switch_count(&self) -> usize {
        match self {
            Law::Table { points, .. } => points.len().saturating_sub(2),
            _ => 1,
        }
    }

    /// Whether the law carries a static load (a tyre's `ft0`, filled in by
    /// [`Law::with_load`] once the static equilibrium is solved): its total force, static
    /// load plus deviation, is a contact force that never pulls, so a `load` output of it
    /// is clamped at zero.
    #[must_use]
    pub fn has_load(&self) -> bool {
        matches!(self, Law::LiftOff { .. })
    }

    /// The law with its coefficients mapped by `f` and its static load by `load`.
    pub fn try_map<D, M>(
        &self,
        mut f: impl FnMut(&C) -> Option<D>,
        load: impl FnOnce(&L) -> Option<M>,
    ) -> Option<Law<D, M>> {
        Some(match self {
            Law::LiftOff { ft0, k, d } => Law::LiftOff {
                ft0: load(ft0)?,
                k: f(k)?,
                d: f(d)?,
            },
            Law::Stop {
                compression,
                gap,
                k,
            } => Law::Stop {
                compression: *compression,
                gap: f(gap)?,
                k: f(k)?,
            },
            Law::Asymmetric {
                compression,
                rebound,
            } => Law::Asymmetric {
                compression: f(compression)?,
                rebound: f(rebound)?,
            },
            Law::Table { points, slope } => Law::Table {
                points: points
                    .iter()
                    .map(|(v, x)| Some((f(v)?, f(x)?)))
                    .collect::<Option<_>>()?,
                slope: f(slope)?,
            },
        })
    }

    /// Every coefficient (not the static load), in declaration order.
    pub fn coefficients(&self) -> Vec<&C> {
        match self {
            Law::LiftOff { k, d, .. } => vec![k, d],
            Law::Stop { gap, k, .. } => vec![gap, k],
            Law::Asymmetric {
                compression,
                rebound,
            } => vec![compression, rebound],
            Law::Table { points, slope } => points
                .iter()
                .flat_map(|(v, f)| [v, f])
                .chain([slope])
                .collect(),
        }
    }
}

impl<C: Clone> Law<C, ()> {
    /// The law with its static load (a tyre's `ft0`; unused by the other laws).
    pub fn with_load(&self, ft0: C) -> Law<C> {
        match self {
            Law::LiftOff { k, d, .. } => Law::LiftOff {
                ft0,
                k: k.clone(),
                d: d.clone(),
            },
            Law::Stop {
                compression,
                gap,
                k,
            } => Law::Stop {
                compression: *compression,
                gap: gap.clone(),
                k: k.clone(),
            },
            Law::Asymmetric {
                compression,
                rebound,
            } => Law::Asymmetric {
                compression: compression.clone(),
                rebound: rebound.clone(),
            },
            Law::Table { points, slope } => Law::Table {
                points: points.clone(),
                slope: slope.clone(),
            },
        }
    }
}

impl<C: Coef, L> Law<C, L> {
    /// The linearisation at equilibrium, `(stiffness, damping)`, which `K` and `C` hold: a
    /// tyre in contact, a stop open, a damper at its mean or origin slope.
    pub fn linearisation(&self) -> Option<(C, C)> {
        Some(match self {
            Law::LiftOff { k, d, .. } => (k.clone(), d.clone()),
            Law::Stop { .. } => (C::zero(), C::zero()),
            Law::Asymmetric {
                compression,
                rebound,
            } => (C::zero(), compression.add(rebound)?.half()?),
            Law::Table { slope, .. } => (C::zero(), slope.clone()),
        })
    }

    /// The slope of a table's segment `i` (from point `i` to `i + 1`).
    fn segment(points: &[(C, C)], i: usize) -> Option<C> {
        let ((v0, f0), (v1, f1)) = (points.get(i)?, points.get(i + 1)?);
        f1.sub(f0)?.div(&v1.sub(v0)?)
    }
}

impl<C: Coef> Law<C> {
    /// Switching function `k` (`k < switch_count()`): positive on the branch it names: a
    /// lift-off tyre airborne (its contact force `ft0 + k c + d c'` negative), a stop
    /// engaged, an asymmetric damper compressing, a table above its inner knot `k + 1`.
    pub fn switch(&self, k: usize) -> Option<Affine<C>> {
        let (z, one) = (C::zero(), C::one());
        Some(match self {
            Law::LiftOff { ft0, k, d } => Affine::new(ft0.neg()?, k.neg()?, d.neg()?),
            Law::Stop {
                compression, gap, ..
            } => Affine::new(gap.neg()?, if *compression { one } else { one.neg()? }, z),
            Law::Asymmetric { .. } => Affine::new(z.clone(), z, one),
            Law::Table { points, .. } => Affine::new(points.get(k + 1)?.0.neg()?, z, one),
        })
    }

    /// The change of the force's slope across switching function `k`: the force on its
    /// positive side minus the force on its negative side is `jump_k g_k`.
    pub fn jump(&self, k: usize) -> Option<C> {
        match self {
            Law::LiftOff { .. } => Some(C::one()),
            Law::Stop {
                compression, k: s, ..
            } => {
                if *compression {
                    Some(s.clone())
                } else {
                    s.neg()
                }
            }
            Law::Asymmetric {
                compression,
                rebound,
            } => compression.sub(rebound),
            Law::Table { points, .. } => {
                Self::segment(points, k + 1)?.sub(&Self::segment(points, k)?)
            }
        }
    }

    /// The force where every switching function is negative: a tyre in contact, a stop
    /// open, a damper in rebound, a table's first segment (extended).
    pub fn base(&self) -> Option<Affine<C>> {
        let z = C::zero;
        Some(match self {
            Law::LiftOff { k, d, .. } => Affine::new(z(), k.clone(), d.clone()),
            Law::Stop { .. } => Affine::zero(),
            Law::Asymmetric { rebound, .. } => Affine::new(z(), z(), rebound.clone()),
            Law::Table { points, .. } => {
                let s0 = Self::segment(points, 0)?;
                let (v0, f0) = points.first()?;
                Affine::new(f0.sub(&s0.mul(v0)?)?, z(), s0)
            }
        })
    }

    /// The affine piece of the force on the branch whose sides `on(k, g_k)` gives
    /// (`true` where switching function `k` is positive): `base + sum_{k on} jump_k g_k`.
    pub fn piece_where(&self, mut on: impl FnMut(usize, &Affine<C>) -> bool) -> Option<Affine<C>> {
        let mut f = self.base()?;
        for k in 0..self.switch_count() {
            let g = self.switch(k)?;
            if on(k, &g) {
                f = f.add(&g.scale(&self.jump(k)?)?)?;
            }
        }
        Some(f)
    }

    /// The affine piece on the branch `side` (`side[k]` the side of switching function
    /// `k`, `true` where positive), extended linearly past its kinks.
    pub fn piece(&self, side: &[bool]) -> Option<Affine<C>> {
        self.piece_where(|k, _| side.get(k).copied().unwrap_or(false))
    }

    /// The correction (force minus linearisation) in hinge form: `base - linearisation +
    /// sum_k jump_k max(0, g_k)`, simplified ([`Form::new`]): what the emitter writes.
    pub fn correction_form(&self) -> Option<Form<C>> {
        let (kl, dl) = self.linearisation()?;
        let base = self.base()?;
        let affine = Affine::new(base.a, base.b.sub(&kl)?, base.d.sub(&dl)?);
        let ramps = (0..self.switch_count())
            .map(|k| Some((self.jump(k)?, self.switch(k)?)))
            .collect::<Option<Vec<_>>>()?;
        Form::new(affine, ramps)
    }

    /// The correction's impulse at a road edge that changes the compression by `s`
    /// through the rate (see "Road edges"), in hinge form over `s` (each affine function's
    /// `d` is the coefficient of `s`; `a` and `b` are zero): the limit of `tau delta(c, s /
    /// tau)`, the correction form with each affine function reduced to its `c'` term.
    pub fn impulse_form(&self) -> Option<Form<C>> {
        let rate = |a: &Affine<C>| Affine::new(C::zero(), C::zero(), a.d.clone());
        match self.correction_form()? {
            Form::Hinge { affine, ramps } => Form::new(
                rate(&affine),
                ramps.iter().map(|(s, g)| (s.clone(), rate(g))).collect(),
            ),
            Form::Abs { scale, g } => Form::new(
                Affine::new(C::zero(), C::zero(), scale.neg()?.mul(&g.d)?),
                vec![(scale.add(&scale)?, rate(&g))],
            ),
        }
    }
}

/// An unreachable refusal of `f64` arithmetic (which never refuses): NaN.
const NAN3: (f64, f64, f64) = (f64::NAN, f64::NAN, f64::NAN);

impl Law<f64> {
    /// The hinge-style value at `(c, c')` of `base + sum_{k on} jump_k g_k` less
    /// `lin`, where `on` is each switching function's side (positive where `side` is
    /// `None`): each `g_k` evaluated once and scaled, so a stop's engaged force is
    /// `k (c - gap)` and a contact force `k c + d c'`.
    #[inline]
    fn value(&self, c: f64, cd: f64, side: Option<&[bool]>, lin: (f64, f64)) -> f64 {
        let Some(b) = self.base() else {
            return f64::NAN;
        };
        let mut f = b.a + (b.b - lin.0) * c + (b.d - lin.1) * cd;
        for k in 0..self.switch_count() {
            let (Some(g), Some(j)) = (self.switch(k), self.jump(k)) else {
                return f64::NAN;
            };
            let gv = g.at(c, cd);
            let on = match side {
                Some(s) => s.get(k).copied().unwrap_or(false),
                None => gv > 0.0,
            };
            if on {
                f += j * gv;
            }
        }
        f
    }

    /// The deviation force at compression `c` and rate `cd`: the piece of the branch
    /// where `(c, c')` lies.
    #[inline]
    #[must_use]
    pub fn force(&self, c: f64, cd: f64) -> f64 {
        self.value(c, cd, None, (0.0, 0.0))
    }

    /// `(stiffness, damping)` of the linearisation at equilibrium ([`Law::linearisation`]).
    pub fn linear(&self) -> (f64, f64) {
        self.linearisation().unwrap_or((f64::NAN, f64::NAN))
    }

    /// The force minus its linearisation: what the nonlinear model adds to the linear one.
    #[inline]
    #[must_use]
    pub fn correction(&self, c: f64, cd: f64) -> f64 {
        self.value(c, cd, None, self.linear())
    }

    /// The impulse (N s, or N m s) of the force over a road edge that changes the
    /// compression by `s` through the element's rate, in the limit of a ramp of vanishing
    /// duration: `lim_{tau -> 0} tau F(c, s / tau)` (see the crate docs, "Road edges"):
    /// the `c'` coefficient of the piece where each switching function's `c'` term has
    /// the sign of `s`, times `s`: `max(0, d s)` for a lift-off tyre, `0` for a stop,
    /// `compression s` or `rebound s` for an asymmetric damper, the end slope times `s`
    /// for a table.
    #[must_use]
    pub fn impulse(&self, s: f64) -> f64 {
        if s == 0.0 {
            return 0.0;
        }
        match self.piece_where(|_, g| g.d * s > 0.0) {
            Some(p) => p.d * s,
            None => f64::NAN,
        }
    }

    /// [`Law::impulse`] minus the impulse `d_lin s` of the linearisation (which the
    /// linear part of a model applies): what the element adds to a road edge's jump.
    #[must_use]
    pub fn correction_impulse(&self, s: f64) -> f64 {
        self.impulse(s) - self.linear().1 * s
    }

    /// Switching function `k` as `(a, b, d)` with `g = a + b c + d c'` ([`Law::switch`]).
    #[must_use]
    pub fn switch_affine(&self, k: usize) -> (f64, f64, f64) {
        self.switch(k).map_or(NAN3, |g| (g.a, g.b, g.d))
    }

    /// The switching functions at `(c, c')` ([`Law::switch`] evaluated), into the
    /// first [`Law::switch_count`] entries of `g`.
    pub fn switches(&self, c: f64, cd: f64, g: &mut [f64]) {
        for (k, gk) in g.iter_mut().take(self.switch_count()).enumerate() {
            *gk = self.switch(k).map_or(f64::NAN, |s| s.at(c, cd));
        }
    }

    /// The force on the branch `side` (the sides of its switching functions, `true` where
    /// positive) as `(a, b, d)`, force `a + b c + d c'` ([`Law::piece`]). On the side
    /// where `(c, c')` lies it is [`Law::force`].
    #[inline]
    #[must_use]
    pub fn affine_on(&self, side: &[bool]) -> (f64, f64, f64) {
        self.piece(side).map_or(NAN3, |p| (p.a, p.b, p.d))
    }

    /// [`Law::affine_on`] at `(c, c')`, each switching function evaluated and scaled (a
    /// stop's `k (c - gap)`): the sparse reference of the frozen-branch field.
    #[inline]
    #[must_use]
    pub fn force_on(&self, c: f64, cd: f64, side: &[bool]) -> f64 {
        self.value(c, cd, Some(side), (0.0, 0.0))
    }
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
            Law::Asymmetric {
                compression: 1000.0,
                rebound: 2500.0,
            },
            Law::Table {
                points: vec![
                    (-1.0, -3000.0),
                    (-0.2, -1000.0),
                    (0.0, 0.0),
                    (0.3, 600.0),
                    (1.5, 1200.0),
                ],
                slope: 3500.0,
            },
            // A flat end: no impulse past it.
            Law::Table {
                points: vec![(-0.5, -800.0), (0.0, 0.0), (0.5, 800.0)],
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
                        Law::Asymmetric { .. } => assert_eq!(side[0], cd > 0.0),
                        Law::Table { points, .. } => {
                            assert_eq!(ns, points.len() - 2);
                            for k in 0..ns {
                                assert_eq!(side[k], cd > points[k + 1].0, "{law:?} knot {k}");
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

    /// The law as written in its docs (an independent form of each force), against the
    /// generic walk over its pieces.
    fn as_written(law: &Law, c: f64, cd: f64) -> f64 {
        match law {
            Law::LiftOff { ft0, k, d } => (ft0 + k * c + d * cd).max(0.0) - ft0,
            Law::Stop {
                compression: true,
                gap,
                k,
            } => k * (c - gap).max(0.0),
            Law::Stop { gap, k, .. } => -k * (-c - gap).max(0.0),
            Law::Asymmetric {
                compression,
                rebound,
            } => {
                if cd > 0.0 {
                    compression * cd
                } else {
                    rebound * cd
                }
            }
            Law::Table { points, .. } => {
                let n = points.len();
                let i = (1..n - 1).filter(|&i| points[i].0 <= cd).count();
                let ((v0, f0), (v1, f1)) = (points[i], points[i + 1]);
                f0 + (cd - v0) * (f1 - f0) / (v1 - v0)
            }
        }
    }

    /// A hinge form at numbers.
    fn form_at(f: &super::Form<f64>, c: f64, cd: f64) -> f64 {
        match f {
            super::Form::Hinge { affine, ramps } => {
                affine.at(c, cd)
                    + ramps
                        .iter()
                        .map(|(s, g)| s * g.at(c, cd).max(0.0))
                        .sum::<f64>()
            }
            super::Form::Abs { scale, g } => scale * g.at(c, cd).abs(),
        }
    }

    /// The force, its correction and the emitter's hinge forms of the correction and of
    /// the impulse agree with the laws as written, in every regime.
    #[test]
    fn every_derived_form_is_the_law_as_written() {
        for law in laws() {
            let (kl, dl) = law.linear();
            let form = law.correction_form().unwrap();
            let imp = law.impulse_form().unwrap();
            for i in 0..=40 {
                for j in 0..=40 {
                    let c = -0.15 + 0.3 * f64::from(i) / 40.0 + 1.1e-4;
                    let cd = -2.0 + 4.0 * f64::from(j) / 40.0 + 3.7e-3;
                    let want = as_written(&law, c, cd);
                    let tol = 1e-9 * want.abs().max(1.0);
                    assert!((law.force(c, cd) - want).abs() <= tol, "{law:?}");
                    let corr = want - kl * c - dl * cd;
                    assert!((law.correction(c, cd) - corr).abs() <= tol, "{law:?}");
                    assert!(
                        (form_at(&form, c, cd) - corr).abs() <= tol,
                        "{law:?} {form:?}"
                    );
                }
            }
            for s in [-0.08, -1e-4, 0.0, 0.02, 0.1] {
                let want = law.correction_impulse(s);
                assert!(
                    (form_at(&imp, 0.0, s) - want).abs() < 1e-9,
                    "{law:?} {imp:?}"
                );
            }
        }
        // The forms the emitter writes: a lift-off tyre's one ramp, an asymmetric damper's
        // `|c'|`, a stop's ramp of its gap, a table's hinges (none for its zero knee).
        let l = laws();
        assert!(
            matches!(&l[0].correction_form(), Some(super::Form::Hinge { affine, ramps }) if affine.is_zero() && ramps.len() == 1)
        );
        assert!(
            matches!(&l[4].correction_form(), Some(super::Form::Abs { scale, .. }) if *scale == -750.0)
        );
        assert!(
            matches!(&l[4].impulse_form(), Some(super::Form::Abs { scale, .. }) if *scale == -750.0)
        );
        assert!(l[2].impulse_form().unwrap().is_zero());
        assert!(
            matches!(&l[5].correction_form(), Some(super::Form::Hinge { ramps, .. }) if ramps.len() == 3)
        );
        assert!(
            matches!(&l[5].impulse_form(), Some(super::Form::Hinge { ramps, .. }) if ramps.len() == 1)
        );
    }
}
