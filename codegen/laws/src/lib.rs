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

    /// Switching functions: each changes sign where the force has a kink (contact,
    /// a stop's gap, a damper's change of branch, a table's knots).
    pub fn switches(&self, c: f64, cd: f64, out: &mut Vec<f64>) {
        match self {
            Law::LiftOff { ft0, k, d } => out.push(ft0 + k * c + d * cd),
            Law::Stop {
                compression: true,
                gap,
                ..
            } => out.push(c - gap),
            Law::Stop { gap, .. } => out.push(-c - gap),
            Law::Bilinear { .. } => out.push(cd),
            Law::Table { v, .. } => out.extend(v.iter().map(|x| cd - x)),
        }
    }

    /// How many values [`Law::switches`] writes.
    pub fn switch_count(&self) -> usize {
        match self {
            Law::Table { v, .. } => v.len(),
            _ => 1,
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
