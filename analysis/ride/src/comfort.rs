//! Ride comfort per ISO 2631-1, suspension working space and dynamic tyre load on a
//! random road.
//!
//! # Frequency weightings
//! `W = Hh Hl Ht Hs` with `s = j 2 pi f` (ISO 2631-1 / ISO 8041, constants in
//! REFERENCES.md section 3): a high-pass `Hh` (`f1` = 0.4 Hz) and a low-pass `Hl` (`f2` =
//! 100 Hz), both second-order Butterworth (`Q = 1/sqrt 2`), the acceleration-velocity
//! transition `Ht = (1 + s/w3)/(1 + s/(Q4 w4) + s^2/w4^2)` and, for `Wk`, the upward step
//! `Hs = (s^2 + w5 s/Q5 + w5^2)/(s^2 + w6 s/Q6 + w6^2)`. [`Weighting::Wk`] is the vertical
//! (z, seat) weighting, [`Weighting::Wd`] the horizontal one, [`Weighting::We`] the
//! rotational one (`f3 = f4 = 1` Hz, `Q4 = 0.63`, no upward step), for roll and pitch.
//!
//! # Rotational vibration and the total value
//! When the weighted output belongs to one rigid body (its heave or a point on it) and that
//! body rolls or pitches, its roll and pitch accelerations (rows of `A`, `B`: no output
//! needs declaring) are weighted with `We` too, and the point vibration total value at the
//! seat is `a_v = sqrt(a_w^2 + (0.63 a_w,roll)^2 + (0.4 a_w,pitch)^2)` (ISO 2631-1 comfort
//! multiplying factors for rotation at the seat surface, m/rad, [`K_ROLL`], [`K_PITCH`]).
//! The comfort bands are listed for `a_v` as well as for `a_w`; with a time simulation the
//! rotations are filtered with `We` in the time domain too and `a_v` is given for it.
//!
//! In the frequency domain the weighted r.m.s. is `a_w = sqrt(int |W|^2 S_a df)` with the
//! acceleration PSD `S_a` of [`crate::spectral`]. In the time domain each of the four
//! sections is a two-state system, written in time scaled by its own corner frequency
//! (so the coefficients stay near one); the sections are joined in series into one
//! continuous state space (8 states for `Wk`), discretised exactly for an input linear
//! between samples ([`crate::lti::Lti::foh`]), which filters the simulated acceleration
//! ([`crate::sim::simulate_road`]), and from the weighted signal come
//! - `a_w` (r.m.s.), the crest factor `max |a_w(t)| / a_w`,
//! - VDV `= (int a_w^4 dt)^(1/4)` (m/s^1.75) and
//! - MTVV, the largest running r.m.s. with integration time `tau = 1 s` (linear
//!   integration: `sqrt(1/tau int_{t-tau}^t a_w^2)`).
//!
//! The first [`WARM_UP`] seconds of a simulation (start from rest, road fade-in) are left
//! out of every time-domain figure.
//!
//! # Comfort band
//! ISO 2631-1 Annex C gives overlapping bands; every band that contains `a_w` is listed:
//! < 0.315 m/s^2 not uncomfortable; 0.315-0.63 a little uncomfortable; 0.5-1 fairly
//! uncomfortable; 0.8-1.6 uncomfortable; 1.25-2.5 very uncomfortable; > 2 extremely
//! uncomfortable.
//!
//! # Suspension and tyres
//! Suspension working space is the stretch of every `spring` element (r.m.s. from the
//! spectrum, peak from the simulation). The dynamic tyre load is the force of every
//! `tyre` element about static equilibrium; the static load is computed from the gravity
//! loads of the derivation (`Derivation::gravity`, per unit `g` = [`G`]), by
//! `K q0 = g * gravity` and the tyre's force at `q0` (so it holds for any model, and for
//! a quarter car equals `(ms + mu) g`). When `K` is singular (a rigid-body mode) the
//! static load is undefined and reported as such.

use std::f64::consts::PI;
use std::fmt;

use crate::vehicle::{ElementKind, OutputKind, Owner, Var, Vehicle};
use nalgebra::{DMatrix, DVector};

use crate::frf::{element_probe, probe, FreqError, Probe, C64};
use crate::lti::Lti;
use crate::road::{RoadSpec, Tracks};
use crate::sim::{simulate_road, Grid, Method, RoadRun};
use crate::spectral::{grid, output_spectra, RandomRoad, POINTS_PER_DECADE};

/// Standard gravity used for static loads, m/s^2.
pub const G: f64 = 9.81;

/// Seconds at the start of a simulation left out of the time-domain figures.
pub const WARM_UP: f64 = 2.0;

/// MTVV integration time, s.
pub const MTVV_TAU: f64 = 1.0;

/// ISO 2631-1 comfort multiplying factor for roll (rotation about x) at the seat, m/rad.
pub const K_ROLL: f64 = 0.63;

/// ISO 2631-1 comfort multiplying factor for pitch (rotation about y) at the seat, m/rad.
pub const K_PITCH: f64 = 0.4;

/// The weighted rotational acceleration of the body that carries the weighted output.
#[derive(Clone, Debug, PartialEq)]
pub struct Rotational {
    /// The rotational coordinate.
    pub coordinate: String,
    /// `roll` or `pitch`.
    pub axis: &'static str,
    /// The multiplying factor for the total value, m/rad.
    pub k: f64,
    /// Unweighted r.m.s. angular acceleration (spectral), rad/s^2.
    pub a_rms: f64,
    /// `We`-weighted r.m.s. angular acceleration (spectral), rad/s^2.
    pub a_w: f64,
    /// `We`-weighted r.m.s. of the time simulation, rad/s^2 (`None` without one).
    pub a_w_time: Option<f64>,
}

/// An ISO 2631-1 frequency weighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weighting {
    /// Vertical acceleration (z axis, seated, standing, lying vertical).
    Wk,
    /// Horizontal acceleration (x, y axes).
    Wd,
    /// Rotational acceleration (roll, pitch, yaw at the seat), rad/s^2.
    We,
}

/// One section `num(s')/den(s')` in the scaled variable `s' = s/w0`, coefficients from
/// the highest power.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Section {
    w0: f64,
    num: [f64; 3],
    den: [f64; 3],
}

impl Section {
    fn at(&self, f: f64) -> C64 {
        let s = C64::new(0.0, 2.0 * PI * f / self.w0);
        let p = |c: &[f64; 3]| s * s * c[0] + s * c[1] + c[2];
        p(&self.num) / p(&self.den)
    }
}

const Q_BUTTERWORTH: f64 = std::f64::consts::FRAC_1_SQRT_2;

impl Weighting {
    /// Parses `wk|wd` (either case).
    ///
    /// # Errors
    /// Any other word.
    pub fn parse(s: &str) -> Result<Weighting, FreqError> {
        match s.to_ascii_lowercase().as_str() {
            "wk" => Ok(Weighting::Wk),
            "wd" => Ok(Weighting::Wd),
            _ => Err(FreqError::new(format!(
                "--weighting {s}: expected wk (vertical) or wd (horizontal)"
            ))),
        }
    }

    /// Its name, `Wk` or `Wd`.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wk => "Wk",
            Weighting::Wd => "Wd",
            Weighting::We => "We",
        }
    }

    fn sections(self) -> Vec<Section> {
        let w = |f: f64| 2.0 * PI * f;
        let (f1, f2) = (0.4, 100.0);
        let (f3, f4, q4) = match self {
            Weighting::Wk => (12.5, 12.5, 0.63),
            Weighting::Wd => (2.0, 2.0, 0.63),
            Weighting::We => (1.0, 1.0, 0.63),
        };
        let mut v = vec![
            // Hh = s^2 / (s^2 + w1 s/Q1 + w1^2).
            Section {
                w0: w(f1),
                num: [1.0, 0.0, 0.0],
                den: [1.0, 1.0 / Q_BUTTERWORTH, 1.0],
            },
            // Hl = w2^2 / (s^2 + w2 s/Q2 + w2^2).
            Section {
                w0: w(f2),
                num: [0.0, 0.0, 1.0],
                den: [1.0, 1.0 / Q_BUTTERWORTH, 1.0],
            },
            // Ht = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2), scaled by w4.
            Section {
                w0: w(f4),
                num: [0.0, f4 / f3, 1.0],
                den: [1.0, 1.0 / q4, 1.0],
            },
        ];
        if self == Weighting::Wk {
            let (f5, q5, f6, q6) = (2.37, 0.91, 3.35, 0.91);
            // Hs = (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2), scaled by w6.
            let r = f5 / f6;
            v.push(Section {
                w0: w(f6),
                num: [1.0, r / q5, r * r],
                den: [1.0, 1.0 / q6, 1.0],
            });
        }
        v
    }

    /// `W(j 2 pi f)`.
    pub fn response(self, f: f64) -> C64 {
        self.sections()
            .iter()
            .fold(C64::new(1.0, 0.0), |acc, s| acc * s.at(f))
    }

    /// `|W(j 2 pi f)|`.
    pub fn magnitude(self, f: f64) -> f64 {
        self.response(f).norm()
    }

    /// The weighting as one continuous state space: the four sections in series, each
    /// realised in time scaled by its corner frequency.
    ///
    /// # Errors
    /// Never for the built-in weightings (kept for the shape checks of [`Lti::new`]).
    pub fn state_space(self) -> Result<Lti, FreqError> {
        let e = |e: crate::lti::LtiError| FreqError::new(format!("weighting filter: {e}"));
        let mut acc: Option<Lti> = None;
        for s in self.sections() {
            let mut sec = crate::lti::tf(&s.num, &s.den).map_err(e)?;
            sec.a *= s.w0;
            sec.b *= s.w0;
            acc = Some(match acc {
                None => sec,
                Some(p) => {
                    // Series connection: p first, then sec.
                    let (n1, n2) = (p.a.nrows(), sec.a.nrows());
                    let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
                    a.view_mut((0, 0), (n1, n1)).copy_from(&p.a);
                    a.view_mut((n1, n1), (n2, n2)).copy_from(&sec.a);
                    a.view_mut((n1, 0), (n2, n1)).copy_from(&(&sec.b * &p.c));
                    let mut b = DMatrix::zeros(n1 + n2, 1);
                    b.view_mut((0, 0), (n1, 1)).copy_from(&p.b);
                    b.view_mut((n1, 0), (n2, 1)).copy_from(&(&sec.b * &p.d));
                    let mut c = DMatrix::zeros(1, n1 + n2);
                    c.view_mut((0, 0), (1, n1)).copy_from(&(&sec.d * &p.c));
                    c.view_mut((0, n1), (1, n2)).copy_from(&sec.c);
                    let d = &sec.d * &p.d;
                    Lti::new(a, b, c, d).map_err(e)?
                }
            });
        }
        acc.ok_or_else(|| FreqError::new("weighting filter: no sections"))
    }

    /// Filters a signal sampled every `dt` seconds (from rest): the continuous cascade
    /// ([`Weighting::state_space`]) discretised exactly for an input linear between
    /// samples ([`Lti::foh`]).
    ///
    /// # Errors
    /// A bad time step.
    pub fn filter(self, x: &[f64], dt: f64) -> Result<Vec<f64>, FreqError> {
        let lti = self.state_space()?;
        let d = lti
            .foh(dt)
            .map_err(|e| FreqError::new(format!("weighting filter: {e}")))?;
        let n = lti.a.nrows();
        let mut st = DVector::<f64>::zeros(n);
        let mut next = DVector::<f64>::zeros(n);
        let (g0, g1) = (d.gamma0.column(0), d.gamma1.column(0));
        let d0 = lti.d[(0, 0)];
        let mut out = Vec::with_capacity(x.len());
        for k in 0..x.len() {
            let u0 = x[k];
            out.push((&lti.c * &st)[0] + d0 * u0);
            let u1 = x.get(k + 1).copied().unwrap_or(u0);
            next.gemv(1.0, &d.phi, &st, 0.0);
            next.axpy(u0, &g0, 1.0);
            next.axpy(u1, &g1, 1.0);
            std::mem::swap(&mut st, &mut next);
        }
        Ok(out)
    }
}

/// The ISO 2631-1 Annex C bands that contain `a_w` (m/s^2), in increasing order.
pub fn comfort_labels(a_w: f64) -> Vec<&'static str> {
    const BANDS: [(f64, f64, &str); 6] = [
        (0.0, 0.315, "not uncomfortable"),
        (0.315, 0.63, "a little uncomfortable"),
        (0.5, 1.0, "fairly uncomfortable"),
        (0.8, 1.6, "uncomfortable"),
        (1.25, 2.5, "very uncomfortable"),
        (2.0, f64::INFINITY, "extremely uncomfortable"),
    ];
    BANDS
        .iter()
        .filter(|(lo, hi, _)| a_w >= *lo && a_w < *hi)
        .map(|b| b.2)
        .collect()
}

/// Time-domain comfort figures of a weighted acceleration signal.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeFigures {
    /// Evaluation duration (after the warm-up), s.
    pub duration: f64,
    /// Weighted r.m.s., m/s^2.
    pub a_w: f64,
    /// Vibration dose value, m/s^1.75.
    pub vdv: f64,
    /// Maximum transient vibration value (running r.m.s., 1 s), m/s^2.
    pub mtvv: f64,
    /// Largest `|a_w(t)|`, m/s^2.
    pub peak: f64,
    /// `peak / a_w` (`None` when `a_w = 0`).
    pub crest_factor: Option<f64>,
}

/// `a_w`, VDV, MTVV, peak and crest factor of a weighted signal sampled every `dt`.
pub fn time_figures(aw: &[f64], dt: f64) -> TimeFigures {
    let n = aw.len();
    let duration = n as f64 * dt;
    let ms = aw.iter().map(|v| v * v).sum::<f64>() / n.max(1) as f64;
    let a_w = ms.sqrt();
    let vdv = (aw.iter().map(|v| v.powi(4)).sum::<f64>() * dt).powf(0.25);
    let win = ((MTVV_TAU / dt).round() as usize).clamp(1, n.max(1));
    let mut acc = 0.0;
    let mut mtvv: f64 = 0.0;
    for k in 0..n {
        acc += aw[k] * aw[k];
        if k >= win {
            acc -= aw[k - win] * aw[k - win];
        }
        if k + 1 >= win {
            mtvv = mtvv.max((acc.max(0.0) / win as f64).sqrt());
        }
    }
    let peak = aw.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    TimeFigures {
        duration,
        a_w,
        vdv,
        mtvv,
        peak,
        crest_factor: (a_w > 0.0).then(|| peak / a_w),
    }
}

/// Options of a comfort evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct ComfortOptions {
    /// Vehicle speed, m/s.
    pub speed: f64,
    /// The acceleration output to weight (default: see [`default_output`]).
    pub output: Option<String>,
    /// The weighting.
    pub weighting: Weighting,
    /// Left/right track relation.
    pub tracks: Tracks,
    /// Time simulation for VDV, MTVV, crest factor and peaks (`None`: none).
    pub time: Option<TimeOptions>,
}

/// The time simulation of a comfort evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeOptions {
    /// Simulated duration, s (the first [`WARM_UP`] s are left out).
    pub duration: f64,
    /// Time step, s.
    pub dt: f64,
    /// Seed of the random road.
    pub seed: u64,
}

/// Suspension working space of one spring.
#[derive(Clone, Debug, PartialEq)]
pub struct Travel {
    /// The spring element.
    pub element: String,
    /// R.m.s. stretch (spectral), m.
    pub rms: f64,
    /// R.m.s. stretch of the simulation, m.
    pub rms_time: Option<f64>,
    /// Largest `|stretch|` of the simulation, m.
    pub peak: Option<f64>,
}

/// Dynamic load of one tyre.
#[derive(Clone, Debug, PartialEq)]
pub struct TyreLoad {
    /// The tyre element.
    pub element: String,
    /// Static load (compression positive), N; `Err` says why it is undefined.
    pub static_load: Result<f64, String>,
    /// R.m.s. dynamic load (spectral), N.
    pub rms: f64,
    /// R.m.s. dynamic load of the simulation, N.
    pub rms_time: Option<f64>,
    /// Largest `|dynamic load|` of the simulation, N.
    pub peak: Option<f64>,
}

impl TyreLoad {
    /// `rms / static load`.
    pub fn relative(&self) -> Option<f64> {
        match self.static_load {
            Ok(s) if s > 0.0 => Some(self.rms / s),
            _ => None,
        }
    }
}

/// A comfort evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct Comfort {
    /// Model name.
    pub model: String,
    /// Road spec.
    pub road: String,
    /// Speed, m/s.
    pub speed: f64,
    /// The weighted output.
    pub output: String,
    /// The weighting.
    pub weighting: Weighting,
    /// Track relation.
    pub tracks: Tracks,
    /// Frequency band of the road, Hz.
    pub band_hz: (f64, f64),
    /// Unweighted r.m.s. acceleration (spectral), m/s^2.
    pub a_rms: f64,
    /// Weighted r.m.s. acceleration (spectral), m/s^2.
    pub a_w: f64,
    /// Time-domain figures (`None` when not simulated).
    pub time: Option<TimeFigures>,
    /// Unweighted r.m.s. of the simulation, m/s^2.
    pub a_rms_time: Option<f64>,
    /// Suspension working space per spring.
    pub travel: Vec<Travel>,
    /// Dynamic tyre load per tyre.
    pub tyres: Vec<TyreLoad>,
    /// The body's weighted roll and pitch accelerations (empty when it has neither).
    pub rotational: Vec<Rotational>,
    /// Point vibration total value `sqrt(a_w^2 + sum (k a_w,rot)^2)`, m/s^2 (spectral).
    pub a_v: f64,
    /// The total value of the time simulation (`None` without one or without rotations).
    pub a_v_time: Option<f64>,
    /// R.m.s. of every output and coordinate (spectral): `(name, unit, rms)`.
    pub outputs: Vec<(String, String, f64)>,
    /// The acceleration PSD (for plots): frequencies, Hz.
    pub psd_freq_hz: Vec<f64>,
    /// The unweighted acceleration PSD, (m/s^2)^2/Hz.
    pub psd: Vec<f64>,
}

/// The default output to weight: `body_acc` if the model has it, else its first
/// acceleration output.
///
/// # Errors
/// A model without acceleration outputs.
pub fn default_output(ev: &Vehicle) -> Result<String, FreqError> {
    let outs = &ev.outputs;
    if let Some(o) = outs.iter().find(|o| o.name == "body_acc") {
        return Ok(o.name.clone());
    }
    outs.iter()
        .find(|o| matches!(o.kind, OutputKind::Accel(_)))
        .map(|o| o.name.clone())
        .ok_or_else(|| {
            FreqError::new(format!(
                "model `{}` has no acceleration output; expected `--output NAME` or an `output NAME = accel(...)` in the model",
                ev.name
            ))
        })
}

/// Static loads of the tyres: `K q0 = g * gravity`, then each tyre's compressive force.
fn static_loads(ev: &Vehicle, probes: &[Probe]) -> Vec<Result<f64, String>> {
    let n = ev.dof();
    let q0 = ev.static_deflection(G);
    probes
        .iter()
        .map(|p| match &q0 {
            None => Err(
                "static load undefined: K is singular (a rigid-body mode), no static equilibrium"
                    .to_string(),
            ),
            Some(q) => {
                let mut x = DVector::zeros(2 * n);
                x.rows_mut(0, n).copy_from(q);
                let f = p.c.dot(&x);
                if f > 0.0 {
                    Ok(f)
                } else {
                    Err(format!(
                        "static load {f} N is not a compression: the tyre would lift off"
                    ))
                }
            }
        })
        .collect()
}

/// The roll and pitch accelerations of the one body that carries output `out` (its heave
/// or points on it), as `(coordinate, axis, k, probe)`: rows `n + i` of `A` and `B`.
fn rotational_probes(ev: &Vehicle, out: &str) -> Vec<(String, &'static str, f64, Probe)> {
    let m = ev;
    let Some(OutputKind::Accel(lin)) = m.outputs.iter().find(|o| o.name == out).map(|o| &o.kind)
    else {
        return Vec::new();
    };
    let mut bodies: Vec<usize> = lin
        .iter()
        .filter_map(|(v, _)| match v {
            Var::Coord(i) => match m.coords[*i].owner {
                Owner::Body(b) => Some(b),
                Owner::Mass(_) => None,
            },
            Var::Road(_) => None,
        })
        .collect();
    bodies.sort_unstable();
    bodies.dedup();
    let [b] = bodies.as_slice() else {
        return Vec::new();
    };
    let n = m.coords.len();
    let num = ev;
    let body = &m.bodies[*b];
    [(body.roll, "roll", K_ROLL), (body.pitch, "pitch", K_PITCH)]
        .into_iter()
        .filter_map(|(c, axis, k)| {
            let i = c?;
            let name = m.coords[i].name.clone();
            let probe = Probe {
                name: format!("{name}''"),
                unit: "rad/s^2".to_string(),
                c: num.a.row(n + i).transpose(),
                d: num.b.row(n + i).transpose(),
            };
            Some((name, axis, k, probe))
        })
        .collect()
}

/// The point vibration total value `sqrt(a_w^2 + sum (k a_w,rot)^2)` from `(k, a_w,rot)`
/// pairs; `None` when one of them is missing.
fn total_value(a_w: f64, rot: impl Iterator<Item = Option<(f64, f64)>>) -> Option<f64> {
    let mut sum = a_w * a_w;
    for r in rot {
        let (k, w) = r?;
        sum += (k * w).powi(2);
    }
    Some(sum.sqrt())
}

/// The comfort evaluation of a model on a random road (module docs).
///
/// # Errors
/// A road that is not random, an unknown output, a bad speed or time grid, an unstable
/// model.
pub fn comfort(ev: &Vehicle, spec: &RoadSpec, opt: &ComfortOptions) -> Result<Comfort, FreqError> {
    let road = RandomRoad::from_spec(spec, opt.speed, opt.tracks)?;
    // A random-road r.m.s. exists only for a stable model.
    ev.lti
        .check_stable()
        .map_err(|e| FreqError::new(e.to_string()))?;
    let out = match &opt.output {
        Some(o) => o.clone(),
        None => default_output(ev)?,
    };
    let acc = probe(ev, &out)?;
    if acc.unit != "m/s^2" {
        return Err(FreqError::new(format!(
            "output `{out}` is in {}; expected a translational acceleration (m/s^2) for the ISO 2631-1 weighting",
            acc.unit
        )));
    }
    let springs: Vec<usize> = (0..ev.elements.len())
        .filter(|&e| ev.elements[e].kind == ElementKind::Spring)
        .collect();
    let tyres: Vec<usize> = (0..ev.elements.len())
        .filter(|&e| ev.elements[e].kind == ElementKind::Tyre)
        .collect();
    let mut probes = vec![acc];
    for &e in springs.iter().chain(&tyres) {
        let el = &ev.elements[e];
        let force = el.kind == ElementKind::Tyre;
        probes.push(element_probe(ev, e, force, &format!("{}#", el.name))?);
    }
    // Every output of the model too, for the r.m.s. table (spectral only).
    let extra: Vec<Probe> = crate::frf::output_names(ev)
        .iter()
        .map(|n| probe(ev, n))
        .collect::<Result<_, _>>()?;
    let rot = rotational_probes(ev, &out);
    let rot_probes: Vec<Probe> = rot.iter().map(|r| r.3.clone()).collect();
    let refs: Vec<&Probe> = probes.iter().chain(&extra).chain(&rot_probes).collect();
    let g = grid(&road, POINTS_PER_DECADE)?;
    let sp = output_spectra(ev, &refs, &road, &g)?;
    let w = opt.weighting;
    let wf = move |f: f64| w.magnitude(f);
    let a_rms = sp.rms(0, None);
    let a_w = sp.rms(0, Some(&wf));
    let we = |f: f64| Weighting::We.magnitude(f);
    let base = probes.len() + extra.len();
    let mut rotational: Vec<Rotational> = rot
        .iter()
        .enumerate()
        .map(|(i, (coordinate, axis, k, _))| Rotational {
            coordinate: coordinate.clone(),
            axis,
            k: *k,
            a_rms: sp.rms(base + i, None),
            a_w: sp.rms(base + i, Some(&we)),
            a_w_time: None,
        })
        .collect();
    let statics = static_loads(ev, &probes[1 + springs.len()..]);

    let mut time = None;
    let mut a_rms_time = None;
    let mut series: Vec<Option<(f64, f64)>> = vec![None; probes.len()];
    if let Some(t) = &opt.time {
        if !(t.duration > WARM_UP + MTVV_TAU && t.duration.is_finite()) {
            return Err(FreqError::new(format!(
                "--duration {}: expected more than {} s ({} s warm-up and one MTVV window)",
                t.duration,
                WARM_UP + MTVV_TAU,
                WARM_UP
            )));
        }
        let mut lti = ev.lti.clone();
        let base = lti.outputs.len();
        let ns = lti.c.ncols();
        let ni = lti.d.ncols();
        let all = probes.len() + rot_probes.len();
        let mut c = DMatrix::zeros(base + all, ns);
        let mut d = DMatrix::zeros(base + all, ni);
        c.rows_mut(0, base).copy_from(&lti.c);
        d.rows_mut(0, base).copy_from(&lti.d);
        for (k, p) in probes.iter().chain(&rot_probes).enumerate() {
            c.set_row(base + k, &p.c.transpose());
            d.set_row(base + k, &p.d.transpose());
            lti.outputs.push(format!("#{k}"));
            lti.output_units.push(p.unit.clone());
        }
        lti.c = c;
        lti.d = d;
        let idx: Vec<usize> = (base..base + all).collect();
        let run = RoadRun {
            grid: Grid {
                dt: t.dt,
                duration: t.duration,
                method: Method::Foh,
            },
            speed: opt.speed,
            seed: t.seed,
            tracks: opt.tracks,
        };
        let r = simulate_road(&ev.placement(), &lti, spec, &idx, &run)
            .map_err(|e| FreqError::new(e.to_string()))?;
        let k0 = ((WARM_UP / t.dt).round() as usize).min(r.t.len());
        let rms_peak = |c: &[f64]| {
            let c = &c[k0..];
            let ms = c.iter().map(|v| v * v).sum::<f64>() / c.len().max(1) as f64;
            (ms.sqrt(), c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        };
        for (k, s) in series.iter_mut().enumerate() {
            *s = Some(rms_peak(&r.y[k]));
        }
        a_rms_time = series[0].map(|x| x.0);
        let weighted = w.filter(&r.y[0], t.dt)?;
        time = Some(time_figures(&weighted[k0..], t.dt));
        for (i, rot) in rotational.iter_mut().enumerate() {
            let we = Weighting::We.filter(&r.y[probes.len() + i], t.dt)?;
            rot.a_w_time = Some(rms_peak(&we).0);
        }
    }
    let a_v = total_value(a_w, rotational.iter().map(|r| Some((r.k, r.a_w)))).unwrap_or(a_w);
    let a_v_time = match &time {
        Some(t) if !rotational.is_empty() => total_value(
            t.a_w,
            rotational.iter().map(|r| r.a_w_time.map(|w| (r.k, w))),
        ),
        _ => None,
    };
    let travel = springs
        .iter()
        .enumerate()
        .map(|(i, &e)| Travel {
            element: ev.elements[e].name.clone(),
            rms: sp.rms(1 + i, None),
            rms_time: series[1 + i].map(|x| x.0),
            peak: series[1 + i].map(|x| x.1),
        })
        .collect();
    let tyres = tyres
        .iter()
        .enumerate()
        .map(|(i, &e)| {
            let k = 1 + springs.len() + i;
            TyreLoad {
                element: ev.elements[e].name.clone(),
                static_load: statics[i].clone(),
                rms: sp.rms(k, None),
                rms_time: series[k].map(|x| x.0),
                peak: series[k].map(|x| x.1),
            }
        })
        .collect();
    let outputs = extra
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                p.name.clone(),
                p.unit.clone(),
                sp.rms(probes.len() + i, None),
            )
        })
        .collect();
    Ok(Comfort {
        outputs,
        model: ev.name.clone(),
        road: spec.text.clone(),
        speed: opt.speed,
        output: out,
        weighting: w,
        tracks: opt.tracks,
        band_hz: road.band_hz(),
        a_rms,
        a_w,
        time,
        a_rms_time,
        travel,
        tyres,
        rotational,
        a_v,
        a_v_time,
        psd_freq_hz: sp.freq_hz.clone(),
        psd: sp.psd[0].clone(),
    })
}

/// The `time` block of the JSON.
#[derive(serde::Serialize)]
struct TimeView {
    evaluated_s: f64,
    warm_up_s: f64,
    a_w: f64,
    a_rms: Option<f64>,
    vdv: f64,
    mtvv: f64,
    peak: f64,
    crest_factor: Option<f64>,
    mtvv_over_a_w: Option<f64>,
    a_v: Option<f64>,
}

/// A `suspension_travel` entry.
#[derive(serde::Serialize)]
struct TravelView<'a> {
    element: &'a str,
    rms_m: f64,
    rms_time_m: Option<f64>,
    peak_m: Option<f64>,
}

/// A `tyre_load` entry.
#[derive(serde::Serialize)]
struct TyreView<'a> {
    element: &'a str,
    static_load_n: Option<f64>,
    dynamic_rms_n: f64,
    dynamic_rms_time_n: Option<f64>,
    dynamic_peak_n: Option<f64>,
    relative_rms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    static_load_note: Option<&'a str>,
}

/// A `rotational` entry.
#[derive(serde::Serialize)]
struct RotationalView<'a> {
    coordinate: &'a str,
    axis: &'a str,
    k_m_per_rad: f64,
    a_rms_rad_s2: f64,
    a_w_rad_s2: f64,
    a_w_time_rad_s2: Option<f64>,
}

/// An `output_rms` entry.
#[derive(serde::Serialize)]
struct OutputRmsView<'a> {
    output: &'a str,
    unit: &'a str,
    rms: f64,
}

/// The whole JSON object.
#[derive(serde::Serialize)]
struct ComfortView<'a> {
    model: &'a str,
    road: &'a str,
    speed_mps: f64,
    tracks: &'a str,
    output: &'a str,
    weighting: &'a str,
    band_hz: [f64; 2],
    a_rms: f64,
    a_w: f64,
    comfort: Vec<&'static str>,
    rotational: Vec<RotationalView<'a>>,
    a_v: f64,
    comfort_a_v: Vec<&'static str>,
    time: Option<TimeView>,
    suspension_travel: Vec<TravelView<'a>>,
    tyre_load: Vec<TyreView<'a>>,
    output_rms: Vec<OutputRmsView<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_note: Option<&'a str>,
}

/// The JSON of `docs/json.md` (non-finite figures as `null`).
impl serde::Serialize for Comfort {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let time = self.time.as_ref().map(|t| TimeView {
            evaluated_s: t.duration,
            warm_up_s: WARM_UP,
            a_w: t.a_w,
            a_rms: self.a_rms_time,
            vdv: t.vdv,
            mtvv: t.mtvv,
            peak: t.peak,
            crest_factor: t.crest_factor,
            mtvv_over_a_w: (t.a_w > 0.0).then(|| t.mtvv / t.a_w),
            a_v: self.a_v_time,
        });
        ComfortView {
            model: &self.model,
            road: &self.road,
            speed_mps: self.speed,
            tracks: tracks_name(self.tracks),
            output: &self.output,
            weighting: self.weighting.name(),
            band_hz: [self.band_hz.0, self.band_hz.1],
            a_rms: self.a_rms,
            a_w: self.a_w,
            comfort: self.labels(),
            rotational: self
                .rotational
                .iter()
                .map(|r| RotationalView {
                    coordinate: &r.coordinate,
                    axis: r.axis,
                    k_m_per_rad: r.k,
                    a_rms_rad_s2: r.a_rms,
                    a_w_rad_s2: r.a_w,
                    a_w_time_rad_s2: r.a_w_time,
                })
                .collect(),
            a_v: self.a_v,
            comfort_a_v: comfort_labels(self.a_v),
            time,
            suspension_travel: self
                .travel
                .iter()
                .map(|t| TravelView {
                    element: &t.element,
                    rms_m: t.rms,
                    rms_time_m: t.rms_time,
                    peak_m: t.peak,
                })
                .collect(),
            tyre_load: self
                .tyres
                .iter()
                .map(|t| TyreView {
                    element: &t.element,
                    static_load_n: t.static_load.as_ref().ok().copied(),
                    dynamic_rms_n: t.rms,
                    dynamic_rms_time_n: t.rms_time,
                    dynamic_peak_n: t.peak,
                    relative_rms: t.relative(),
                    static_load_note: t.static_load.as_ref().err().map(String::as_str),
                })
                .collect(),
            output_rms: self
                .outputs
                .iter()
                .map(|(output, unit, rms)| OutputRmsView {
                    output,
                    unit,
                    rms: *rms,
                })
                .collect(),
            time_note: self.time.is_none().then_some(
                "no time simulation was run (VDV, MTVV, crest factor and peaks need one)",
            ),
        }
        .serialize(s)
    }
}

impl fmt::Display for Weighting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The word of a track relation in the JSON.
pub(crate) fn tracks_name(t: Tracks) -> &'static str {
    match t {
        Tracks::Identical => "identical",
        Tracks::Independent => "independent",
        Tracks::Coherent => "coherent",
    }
}

impl Comfort {
    /// The comfort labels of the (spectral) weighted r.m.s.
    pub fn labels(&self) -> Vec<&'static str> {
        comfort_labels(self.a_w)
    }

    /// JSON (its `Serialize`, `docs/json.md`); every undefined figure is `null`, with a
    /// `*_note` saying why.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}
