//! Modes: natural frequencies, damping ratios and mode shapes.
//!
//! **Damped modes** are the eigenvalues `lambda` of the state matrix `A` (nalgebra's real
//! Schur form, [`nalgebra::linalg::Schur::try_new`]), one entry per complex-conjugate
//! pair or real pole, with `frequency_hz = |lambda| / 2 pi` and
//! `damping_ratio = -Re(lambda) / |lambda|` as MATLAB `damp` defines them.
//!
//! nalgebra has no eigenvector routine for general (non-symmetric) matrices, so each
//! eigenvector is found by **inverse iteration** on the complex matrix `A - sigma I`, with
//! the shift `sigma` a relative `1e-10` away from `lambda` (a complex LU factorisation
//! per mode, three iterations from a fixed start vector, so the result is
//! deterministic). The shift keeps the factorisation regular; the iteration converges in
//! one or two steps because the shift is that close. The displacement part (the first
//! `n` components of the state eigenvector) is the mode shape, normalised so that its
//! largest component is `1` (real and positive).
//!
//! **Undamped modes** solve `K v = omega^2 M v` by the Cholesky factor of `M`,
//! `M = L L^T`, and the symmetric eigenproblem of `L^-1 K L^-T` (nalgebra
//! `SymmetricEigen`), then `v = L^-T u`.
//!
//! **Rigid-body modes** (a coordinate set that no spring holds) have zero stiffness: the
//! eigenvalues of `S = L^-1 K L^-T` within its rounding bound `64 n eps ||S||` (relative
//! to the model's own scales, never to a fixed ratio: a wheel of 1 mg beside a body of
//! 500 kg is no rigid-body mode). For a [`Vehicle`] the structure says how many there
//! can be: `n` minus the rank of the stretches of its elements that have a stiffness
//! (geometry only, whatever the stiffness values, [`structural_rigid`]). When more
//! eigenvalues than that are within the rounding bound, the stiffness-held modes cannot
//! be told from rigid-body ones at double precision and [`ModesError::IllConditioned`]
//! says so, with the span of stiffnesses and masses that causes it, rather than print a
//! NaN or a wrong class. They
//! are reported once each, with frequency `0`, no damping ratio and their undamped
//! shape; of the poles of `A` exactly `r + r0` are left out of the damped list, the
//! smallest ones, with `r0` the rigid modes that no damper holds either (a double pole
//! at zero): so the list accounts for every one of the `2 n` poles, and a 2-DOF model
//! never shows a third oscillating mode. The eigenvalues of `A` are those of its balanced
//! form ([`sprung_lti::lti::balance`]), accurate to the model's own scales.
//!
//! Each mode is labelled by what moves ([`crate::labels`]), from the kinetic-energy share
//! of each coordinate, `Re(conj(v_i) (M v)_i) / v^H M v`.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector};
use sprung_exact::fmt::num;

use crate::labels::{coord_labels, mode_label, CoordLabel};
use crate::vehicle::Vehicle;

/// A mode of vibration (its `Serialize` is the JSON of `docs/json.md`, non-finite
/// figures as `null`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Natural frequency `|lambda| / 2 pi`, Hz (`0` for a rigid-body mode).
    pub frequency_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|`; `None` for a rigid-body mode.
    pub damping_ratio: Option<f64>,
    /// Mode shape over the coordinates, largest component `1`: the signed amplitude
    /// `|v_i| sign(cos(arg v_i))`.
    pub shape: Vec<f64>,
    /// What moves, e.g. `body pitch`, `wheel hop x1 (front left)`.
    pub label: String,
    /// Damped natural frequency `Im(lambda) / 2 pi`, Hz (`0` for real poles).
    pub damped_frequency_hz: f64,
    /// The eigenvalue (for a pair, the one with positive imaginary part), 1/s.
    #[serde(serialize_with = "complex")]
    pub eigenvalue: Complex<f64>,
    /// Phase of each component relative to the largest, degrees (all `0` or `180` for
    /// classically damped and undamped modes).
    pub phase_deg: Vec<f64>,
    /// Share of the kinetic energy of each coordinate (sums to one).
    pub energy: Vec<f64>,
    /// Whether this is a rigid-body mode (zero stiffness).
    pub rigid: bool,
    /// Whether this is a real pole (no oscillation).
    pub real_pole: bool,
    /// Why a figure is missing (a rigid-body mode's damping ratio).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<&'static str>,
}

/// What a rigid-body mode's note says.
const RIGID_NOTE: &str =
    "rigid-body mode: no stiffness holds it, so frequency 0 and no damping ratio";

/// A complex number as `{"re", "im"}`.
fn complex<S: serde::Serializer>(z: &Complex<f64>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct;
    let mut o = s.serialize_struct("Complex", 2)?;
    o.serialize_field("re", &z.re)?;
    o.serialize_field("im", &z.im)?;
    o.end()
}

/// The modes of a model at one set of parameter values.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Modes {
    /// Coordinate names (the order of every shape).
    pub coordinates: Vec<String>,
    /// Whether damping was left out (`K v = omega^2 M v`).
    pub undamped: bool,
    /// Modes sorted by frequency (rigid-body modes first).
    pub modes: Vec<Mode>,
}

/// The eigenproblem could not be solved.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModesError {
    /// A matrix has a non-finite entry.
    #[error("the {0} matrix has a non-finite entry")]
    NonFinite(&'static str),
    /// `M` is not positive definite.
    #[error("the mass matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// The Schur iteration did not converge.
    #[error("the eigenvalue iteration did not converge for this state matrix")]
    NoConvergence,
    /// Some stiffness-held modes are within the rounding of the largest: no number for
    /// them can be trusted.
    #[error("ill-conditioned: springs hold {held} mode(s), but {lost} of them have omega^2 within the rounding bound {} 1/s^2 of the largest omega^2, {} 1/s^2 (a condition beyond 1/eps = 4.5e15): at double precision they cannot be told from rigid-body modes, so no frequency is printed; check the parameters{}", num(*.bound), num(*.largest), .extremes.as_deref().map(|e| format!(": {e}")).unwrap_or_else(|| ": a stiffness or mass far out of scale with the others".into()))]
    IllConditioned {
        /// Modes that the structure says springs hold.
        held: usize,
        /// How many of them are lost in rounding.
        lost: usize,
        /// The rounding bound on `omega^2`, 1/s^2.
        bound: f64,
        /// The largest `omega^2`, 1/s^2.
        largest: f64,
        /// The extreme values that cause it, when known (e.g. the stiffnesses' span).
        extremes: Option<String>,
    },
}

type CMat = DMatrix<Complex<f64>>;
type CVec = DVector<Complex<f64>>;

/// The rounding bound of the eigenvalues of `S = L^-1 K L^-T`, as a multiple of
/// `n eps ||S||`.
const RIGID_BOUND: f64 = 64.0;

/// The number of rigid-body modes from the structure of a vehicle: `n` minus the rank of
/// the coordinate parts of the stretches of its elements with a stiffness (stops, dampers
/// and actuators add none to `K`). Each stretch is scaled to unit length (only geometry
/// decides), and the rank counts singular values above `1e-9` of the largest.
pub fn structural_rigid(ev: &Vehicle) -> usize {
    let n = ev.dof();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for e in &ev.elements {
        if e.kind == crate::vehicle::ElementKind::Stop || !e.stiffness.is_some_and(|k| k != 0.0) {
            continue;
        }
        let mut r = vec![0.0; n];
        for (v, a) in &e.stretch {
            if let crate::vehicle::Var::Coord(i) = v {
                if *i < n {
                    r[*i] += a;
                }
            }
        }
        let len = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        if len > 0.0 && len.is_finite() {
            rows.push(r.iter().map(|x| x / len).collect());
        }
    }
    if rows.is_empty() || n == 0 {
        return n;
    }
    let j = DMatrix::from_fn(rows.len(), n, |i, c| rows[i][c]);
    let sv = j.singular_values();
    let top = sv.iter().fold(0.0f64, |a, &b| a.max(b));
    let rank = sv.iter().filter(|&&x| x > 1e-9 * top).count();
    n - rank.min(n)
}

fn finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), ModesError> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ModesError::NonFinite(name))
    }
}

/// Kinetic-energy shares `Re(conj(v_i) (M v)_i) / v^H M v`, clamped at zero.
fn energy_shares(m: &DMatrix<f64>, v: &CVec) -> Vec<f64> {
    let n = v.len();
    let mv: CVec = m.map(|x| Complex::new(x, 0.0)) * v;
    let e: Vec<f64> = (0..n).map(|i| (v[i].conj() * mv[i]).re.max(0.0)).collect();
    let s: f64 = e.iter().sum();
    if s > 0.0 {
        e.iter().map(|x| x / s).collect()
    } else {
        vec![0.0; n]
    }
}

/// Scales a shape so that its largest component is `1`, and returns the signed
/// amplitudes and phases.
fn normalise(v: &CVec) -> (CVec, Vec<f64>, Vec<f64>) {
    let k = (0..v.len())
        .max_by(|&a, &b| v[a].norm().total_cmp(&v[b].norm()).then(b.cmp(&a)))
        .unwrap_or(0);
    let pivot = if v.is_empty() || v[k].norm() == 0.0 {
        Complex::new(1.0, 0.0)
    } else {
        v[k]
    };
    let w = v.map(|x| x / pivot);
    let mut shape = Vec::with_capacity(w.len());
    let mut phase = Vec::with_capacity(w.len());
    for x in w.iter() {
        let a = x.norm();
        // Components below 1e-12 of the largest are rounding noise; call them zero.
        if a < 1e-12 {
            shape.push(0.0);
            phase.push(0.0);
        } else {
            let p = x.arg();
            shape.push(if p.cos() >= 0.0 { a } else { -a });
            phase.push(p.to_degrees());
        }
    }
    (w, shape, phase)
}

/// The undamped modes and the Cholesky factor of `M`: `(omega^2, shapes as columns)`.
fn undamped_eigen(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), ModesError> {
    finite("M", m)?;
    finite("K", k)?;
    let n = m.nrows();
    let chol = m
        .clone()
        .cholesky()
        .ok_or(ModesError::MassNotPositiveDefinite)?;
    let l = chol.l();
    // S = L^-1 K L^-T, symmetrised against rounding.
    let y = l
        .solve_lower_triangular(k)
        .ok_or(ModesError::MassNotPositiveDefinite)?;
    let s = l
        .solve_lower_triangular(&y.transpose())
        .ok_or(ModesError::MassNotPositiveDefinite)?;
    let s = (&s + s.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::try_new(s, f64::EPSILON, 10_000)
        .ok_or(ModesError::NoConvergence)?;
    let lt = l.transpose();
    let v = lt
        .solve_upper_triangular(&eig.eigenvectors)
        .ok_or(ModesError::MassNotPositiveDefinite)?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let w2: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let mut shapes = DMatrix::zeros(n, n);
    for (c, &i) in order.iter().enumerate() {
        shapes.set_column(c, &v.column(i));
    }
    Ok((w2, shapes))
}

fn real_mode(
    m: &DMatrix<f64>,
    labels: &[CoordLabel],
    w2: f64,
    shape: DVector<f64>,
    rigid: bool,
) -> Mode {
    let v: CVec = shape.map(|x| Complex::new(x, 0.0));
    let (w, shape, phase) = normalise(&v);
    let energy = energy_shares(m, &w);
    let label = mode_label(labels, &energy, &phase);
    let omega = if rigid { 0.0 } else { w2.max(0.0).sqrt() };
    Mode {
        frequency_hz: omega / (2.0 * PI),
        damping_ratio: if rigid { None } else { Some(0.0) },
        eigenvalue: Complex::new(0.0, omega),
        damped_frequency_hz: omega / (2.0 * PI),
        rigid,
        real_pole: false,
        shape,
        phase_deg: phase,
        label,
        energy,
        note: rigid.then_some(RIGID_NOTE),
    }
}

/// Inverse iteration for the eigenvector of `a` at eigenvalue `lambda`.
pub(crate) fn eigenvector(a: &CMat, lambda: Complex<f64>, scale: f64) -> CVec {
    let n = a.nrows();
    let eps = 1e-10 * lambda.norm().max(scale * 1e-3).max(1e-300);
    let sigma = lambda + Complex::new(eps, eps);
    let shifted = a - CMat::identity(n, n) * sigma;
    let lu = shifted.lu();
    let mut x = CVec::from_fn(n, |i, _| Complex::new(1.0, 0.01 * (i as f64 + 1.0)));
    for _ in 0..3 {
        match lu.solve(&x) {
            Some(y) => {
                let nrm = y.norm();
                if !(nrm.is_finite() && nrm > 0.0) {
                    break;
                }
                x = y / Complex::new(nrm, 0.0);
            }
            None => break,
        }
    }
    x
}

/// The modes of `(M, C, K)` with state matrix `A` (over `[q; q']`).
///
/// `labels` name the coordinates (see [`crate::labels::coord_labels`]). With `undamped`
/// the damping is left out and the modes solve `K v = omega^2 M v`.
///
/// # Errors
/// Non-finite matrices, a mass matrix that is not positive definite, or an eigenvalue
/// iteration that does not converge.
pub fn modes_of(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    a: &DMatrix<f64>,
    labels: &[CoordLabel],
    undamped: bool,
) -> Result<Vec<Mode>, ModesError> {
    modes_with(m, k, None, a, labels, undamped, None)
}

/// [`modes_of`] with the damping matrix `c` (which tells a rigid-body mode that a damper
/// holds, a single pole at zero, from a free one, a double pole) and the number of
/// rigid-body modes from the structure, when known ([`structural_rigid`]).
///
/// # Errors
/// As [`modes_of`], and [`ModesError::IllConditioned`] when more eigenvalues of `S` are
/// within its rounding than the structure has rigid-body modes.
pub fn modes_with(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    c: Option<&DMatrix<f64>>,
    a: &DMatrix<f64>,
    labels: &[CoordLabel],
    undamped: bool,
    structural: Option<usize>,
) -> Result<Vec<Mode>, ModesError> {
    let n = m.nrows();
    let (w2, shapes) = undamped_eigen(m, k)?;
    let w2max = w2.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let bound = RIGID_BOUND * n as f64 * f64::EPSILON * w2max;
    // `w2` is sorted: the numerically zero ones come first.
    let zero = w2.iter().filter(|x| x.abs() <= bound).count();
    let rigid = match structural {
        Some(r) if zero > r => {
            return Err(ModesError::IllConditioned {
                held: n - r,
                lost: zero - r,
                bound,
                largest: w2max,
                extremes: None,
            })
        }
        // Fewer than the structure says (a vehicle whose element list leaves out some
        // of the springs of its `K`): the numbers decide.
        _ => zero,
    };
    let mut out = Vec::new();
    for (i, &x) in w2.iter().enumerate() {
        let r = i < rigid;
        if r || undamped {
            out.push(real_mode(m, labels, x, shapes.column(i).into_owned(), r));
        }
    }
    // Rigid-body modes that no damper holds either: the rank deficit of `V^T C V` over
    // the rigid shapes `V` (a double pole at zero each); without `C`, as before, every
    // rigid mode whose poles are both near zero.
    let free = c.map(|c| {
        if rigid == 0 {
            return 0;
        }
        let v = shapes.columns(0, rigid).into_owned();
        let cr = v.transpose() * c * &v;
        let cr = (&cr + cr.transpose()) * 0.5;
        let scale = c.amax() * v.amax().powi(2) * n as f64;
        let e = nalgebra::SymmetricEigen::new(cr);
        e.eigenvalues
            .iter()
            .filter(|x| x.abs() <= 1e-9 * scale || scale == 0.0)
            .count()
    });
    if !undamped {
        finite("A", a)?;
        let (ab, d) = sprung_lti::lti::balance(a);
        let schur = nalgebra::linalg::Schur::try_new(ab.clone(), f64::EPSILON, 100_000)
            .ok_or(ModesError::NoConvergence)?;
        let mut ev: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
        if ev.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(ModesError::NonFinite("eigenvalue of A"));
        }
        let scale = ev.iter().fold(0.0f64, |s, x| s.max(x.norm()));
        // The rigid-body modes account for the poles closest to zero: one per rigid mode,
        // two when no damper holds it either (a double pole at zero).
        ev.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
        let skip = match free {
            Some(f) => (rigid + f).min(ev.len()),
            None => {
                let zero_tol = 1e-6 * scale;
                let mut skip = 0;
                while skip < ev.len() && skip < 2 * rigid && ev[skip].norm() <= zero_tol {
                    skip += 1;
                }
                skip
            }
        };
        // Eigenvectors of the balanced matrix, mapped back: v = D v_b.
        let ac: CMat = ab.map(|x| Complex::new(x, 0.0));
        let mc = m;
        let re_tol = sprung_lti::lti::eigen_tolerance(a);
        for &lambda in &ev[skip..] {
            // A real part within the rounding of the eigenvalues is zero (an undamped
            // mode), not a damping ratio of -0.0000.
            let lambda = if lambda.re.abs() <= re_tol && lambda.im != 0.0 {
                Complex::new(0.0, lambda.im)
            } else {
                lambda
            };
            let mag = lambda.norm();
            let is_real = lambda.im.abs() <= 1e-9 * mag.max(scale * 1e-12);
            if !is_real && lambda.im < 0.0 {
                continue; // the conjugate of a pair already listed
            }
            let lambda = if is_real {
                Complex::new(lambda.re, 0.0)
            } else {
                lambda
            };
            let xb = eigenvector(&ac, lambda, scale);
            let disp = CVec::from_fn(n, |i, _| xb[i] * d[i]);
            let (w, shape, phase) = normalise(&disp);
            let energy = energy_shares(mc, &w);
            let label = mode_label(labels, &energy, &phase);
            out.push(Mode {
                frequency_hz: mag / (2.0 * PI),
                // `+ 0.0`: a zero real part gives a damping ratio of 0, not -0.
                damping_ratio: Some(if mag > 0.0 {
                    -lambda.re / mag + 0.0
                } else {
                    1.0
                }),
                eigenvalue: lambda,
                damped_frequency_hz: lambda.im.abs() / (2.0 * PI),
                rigid: false,
                real_pole: is_real,
                shape,
                phase_deg: phase,
                label,
                energy,
                note: None,
            });
        }
    }
    out.sort_by(|x, y| {
        y.rigid
            .cmp(&x.rigid)
            .then(x.frequency_hz.total_cmp(&y.frequency_hz))
    });
    Ok(out)
}

/// The modes of a vehicle (damped, or undamped with `undamped`).
///
/// # Errors
/// See [`modes_of`].
pub fn modes(ev: &Vehicle, undamped: bool) -> Result<Modes, ModesError> {
    let num = ev;
    let labels = coord_labels(ev);
    let modes = modes_with(
        &num.m,
        &num.k,
        Some(&num.c),
        &num.a,
        &labels,
        undamped,
        Some(structural_rigid(ev)),
    )
    .map_err(|e| match e {
        ModesError::IllConditioned {
            held,
            lost,
            bound,
            largest,
            ..
        } => ModesError::IllConditioned {
            held,
            lost,
            bound,
            largest,
            extremes: extremes(ev),
        },
        e => e,
    })?;
    Ok(Modes {
        coordinates: ev.coords.iter().map(|c| c.name.clone()).collect(),
        modes,
        undamped,
    })
}

/// The span of a vehicle's stiffnesses and of its masses (the diagonal of `M`), for a
/// message: `stiffnesses from tyre = 1.5e5 to susp = 1e300 (a ratio of 6.667e294); ...`.
fn extremes(ev: &Vehicle) -> Option<String> {
    let span = |what: &str, v: Vec<(String, f64)>| {
        let v: Vec<(&str, f64)> = v.iter().map(|(n, x)| (n.as_str(), *x)).collect();
        sprung_exact::fmt::span(what, &v)
    };
    let k: Vec<(String, f64)> = ev
        .elements
        .iter()
        .filter(|e| e.kind != crate::vehicle::ElementKind::Stop)
        .filter_map(|e| {
            e.stiffness
                .filter(|k| *k > 0.0)
                .map(|k| (e.name.clone(), k))
        })
        .collect();
    let m: Vec<(String, f64)> = ev
        .coords
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.clone(), ev.m[(i, i)]))
        .collect();
    let parts: Vec<String> = [span("stiffnesses", k), span("masses and inertias", m)]
        .into_iter()
        .flatten()
        .collect();
    (!parts.is_empty()).then(|| parts.join("; "))
}

impl Modes {
    /// JSON per DESIGN.md: `{"modes": [{"frequency_hz", "damping_ratio", "shape"}, ...]}`
    /// with, in addition, the coordinates, each mode's label, phases, energy shares,
    /// eigenvalue and whether it is rigid or a real pole. A rigid-body mode has
    /// `"damping_ratio": null` and a `"note"` saying why.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}
