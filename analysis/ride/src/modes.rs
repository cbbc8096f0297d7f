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
//! **Rigid-body modes** (a coordinate set that no spring holds) have zero stiffness:
//! they are the eigenvalues of `L^-1 K L^-T` below `1e-9` of the largest. They are
//! reported once each, with frequency `0`, no damping ratio and their undamped shape;
//! the corresponding zero poles of `A` are left out of the damped list.
//!
//! Each mode is labelled by what moves ([`crate::labels`]), from the kinetic-energy share
//! of each coordinate, `Re(conj(v_i) (M v)_i) / v^H M v`.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector};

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
}

type CMat = DMatrix<Complex<f64>>;
type CVec = DVector<Complex<f64>>;

/// Relative size below which an undamped eigenvalue `omega^2` counts as zero.
const RIGID_TOL: f64 = 1e-9;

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
    let n = m.nrows();
    let (w2, shapes) = undamped_eigen(m, k)?;
    let w2max = w2.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    let is_rigid = |x: f64| x.abs() <= RIGID_TOL * w2max || w2max == 0.0;
    let mut out = Vec::new();
    let mut rigid = 0usize;
    for (i, &x) in w2.iter().enumerate() {
        let r = is_rigid(x);
        if r {
            rigid += 1;
        }
        if r || undamped {
            out.push(real_mode(m, labels, x, shapes.column(i).into_owned(), r));
        }
    }
    if !undamped {
        finite("A", a)?;
        let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 100_000)
            .ok_or(ModesError::NoConvergence)?;
        let mut ev: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
        let scale = ev.iter().fold(0.0f64, |s, x| s.max(x.norm()));
        // The rigid-body modes account for the poles closest to zero: drop as many of
        // them as there are rigid coordinates sets with zero frequency, two per mode
        // when no damper holds it either (a double pole at zero), else one.
        ev.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
        let zero_tol = 1e-6 * scale;
        let mut skip = 0;
        while skip < ev.len() && skip < 2 * rigid && ev[skip].norm() <= zero_tol {
            skip += 1;
        }
        let ac: CMat = a.map(|x| Complex::new(x, 0.0));
        let mc = m;
        for &lambda in &ev[skip..] {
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
            let x = eigenvector(&ac, lambda, scale);
            let disp = CVec::from_fn(n, |i, _| x[i]);
            let (w, shape, phase) = normalise(&disp);
            let energy = energy_shares(mc, &w);
            let label = mode_label(labels, &energy, &phase);
            out.push(Mode {
                frequency_hz: mag / (2.0 * PI),
                damping_ratio: Some(if mag > 0.0 { -lambda.re / mag } else { 1.0 }),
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
    let modes = modes_of(&num.m, &num.k, &num.a, &labels, undamped)?;
    Ok(Modes {
        coordinates: ev.coords.iter().map(|c| c.name.clone()).collect(),
        modes,
        undamped,
    })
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
