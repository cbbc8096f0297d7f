//! Frequency responses: `H(jw) = Cy (jw I - A)^-1 B + Dy` from any input to any output.
//!
//! At each frequency the state response is found by one complex LU solve of
//! `(jw I - A) X = B U` (nalgebra over `Complex<f64>`), never by inverting the matrix.
//! An input is a road displacement, an actuator force, or (listed separately in the state
//! space) a road velocity `y'`. When a damper touches the road (tyre damping), the road
//! velocity is a state-space input of its own; the response to the road *displacement*
//! `y` then includes it, `U = e_y + jw e_y'`, so the transmissibility is that of the
//! physical road and not of half of its inputs.
//!
//! Outputs ([`Probe`]) are the model's named outputs (rows of `Cy`, `Dy`), every
//! coordinate under its own name (its displacement), and, for the comfort indices, the
//! stretch and force of any element.
//!
//! Bode plots of these responses are drawn at the presentation edge (`sprung_analysis::figures`),
//! their text and CSV in `sprung_analysis::present`.

use std::f64::consts::PI;

use crate::vehicle::{Var, Vehicle};
use nalgebra::{Complex, DMatrix, DVector};

/// A complex scalar.
pub type C64 = Complex<f64>;

/// Something about a frequency-domain request is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct FreqError {
    /// What is wrong and what was expected.
    pub message: String,
}

impl FreqError {
    /// A new error.
    pub fn new(message: impl Into<String>) -> FreqError {
        FreqError {
            message: message.into(),
        }
    }
}

/// An output as a row over the state `[q; q']` and the state-space inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// Its name.
    pub name: String,
    /// Its SI unit.
    pub unit: String,
    /// Coefficients of the state.
    pub c: DVector<f64>,
    /// Coefficients of the state-space inputs.
    pub d: DVector<f64>,
}

/// An input: a state-space input, with the road velocity that goes with a road
/// displacement when the model has it as an input of its own.
#[derive(Clone, Debug, PartialEq)]
pub struct Excitation {
    /// Its name.
    pub name: String,
    /// Its SI unit (`m` for roads, `N` for actuators, `m/s` for road velocities).
    pub unit: String,
    /// Index of the state-space input.
    pub index: usize,
    /// Index of the matching road-velocity input `y'`, if any.
    pub velocity: Option<usize>,
}

impl Excitation {
    /// The input vector `U(jw)` for a unit amplitude of this input.
    pub fn vector(&self, ni: usize, w: f64) -> DVector<C64> {
        let mut u = DVector::from_element(ni, C64::new(0.0, 0.0));
        u[self.index] = C64::new(1.0, 0.0);
        if let Some(v) = self.velocity {
            u[v] = C64::new(0.0, w);
        }
        u
    }
}

/// The names every output can be asked for: the model's outputs, then the coordinates
/// not shadowed by an output of the same name.
pub fn output_names(ev: &Vehicle) -> Vec<String> {
    let mut v: Vec<String> = ev.outputs.iter().map(|o| o.name.clone()).collect();
    for c in &ev.coords {
        if !v.contains(&c.name) {
            v.push(c.name.clone());
        }
    }
    v
}

/// The input names: road displacements, road velocities `y'` (when the model has them),
/// actuator forces.
pub fn input_names(ev: &Vehicle) -> Vec<String> {
    ev.inputs().to_vec()
}

/// An output by name: a model output, or a coordinate (its displacement).
///
/// # Errors
/// An unknown name; the message lists the known ones.
pub fn probe(ev: &Vehicle, name: &str) -> Result<Probe, FreqError> {
    let num = ev;
    let n = ev.coords.len();
    if let Some(o) = ev.outputs.iter().position(|o| o.name == name) {
        return Ok(Probe {
            name: name.to_string(),
            unit: ev.outputs[o].unit.clone(),
            c: num.cy.row(o).transpose(),
            d: num.dy.row(o).transpose(),
        });
    }
    if let Some(i) = ev.coord_index(name) {
        let mut c = DVector::zeros(2 * n);
        c[i] = 1.0;
        return Ok(Probe {
            name: name.to_string(),
            unit: ev.coords[i].unit().to_string(),
            c,
            d: DVector::zeros(num.b.ncols()),
        });
    }
    let names = output_names(ev);
    Err(FreqError::new(format!(
        "unknown output `{name}`; expected one of: {}{}",
        names.join(", "),
        crate::lti::suggestion(name, &names)
    )))
}

/// The stretch of element `e` (`s = z_a - z_b`, extension positive) or, with `force`,
/// its compressive force `-(k s + c s')`, as a probe named `name`.
///
/// # Errors
/// A road-velocity term the state space does not carry as an input.
pub fn element_probe(ev: &Vehicle, e: usize, force: bool, name: &str) -> Result<Probe, FreqError> {
    let el = &ev.elements[e];
    let n = ev.coords.len();
    let ni = ev.b.ncols();
    let mut c = DVector::zeros(2 * n);
    let mut d = DVector::zeros(ni);
    let k = if force {
        -el.stiffness.unwrap_or(0.0)
    } else {
        1.0
    };
    let damp = if force {
        -el.damping.unwrap_or(0.0)
    } else {
        0.0
    };
    for &(var, a) in &el.stretch {
        match var {
            Var::Coord(i) => {
                c[i] += k * a;
                c[n + i] += damp * a;
            }
            Var::Road(r) => {
                d[r] += k * a;
                if damp != 0.0 {
                    let Some(x) = ev.vel_inputs.iter().position(|&j| j == r) else {
                        return Err(FreqError::new(format!(
                            "element `{}`: the velocity of road `{}` is not a state-space input",
                            el.name, ev.roads[r].name
                        )));
                    };
                    d[ev.roads.len() + x] += damp * a;
                }
            }
        }
    }
    Ok(Probe {
        name: name.to_string(),
        unit: if force {
            "N".to_string()
        } else if el.angular {
            "rad".to_string()
        } else {
            "m".to_string()
        },
        c,
        d,
    })
}

/// An input by name: a road (with its velocity when the model has it), a road velocity
/// `y'`, or an actuator.
///
/// # Errors
/// An unknown name; the message lists the known ones.
pub fn excitation(ev: &Vehicle, name: &str) -> Result<Excitation, FreqError> {
    let names = input_names(ev);
    let Some(index) = names.iter().position(|x| x == name) else {
        return Err(FreqError::new(format!(
            "unknown input `{name}`; expected one of: {}{}",
            names.join(", "),
            crate::lti::suggestion(name, &names)
        )));
    };
    let nr = ev.roads.len();
    let nv = ev.vel_inputs.len();
    let (unit, velocity) = if index < nr {
        let v = ev
            .vel_inputs
            .iter()
            .position(|&j| j == index)
            .map(|x| nr + x);
        ("m", v)
    } else if index < nr + nv {
        ("m/s", None)
    } else {
        ("N", None)
    };
    Ok(Excitation {
        name: name.to_string(),
        unit: unit.to_string(),
        index,
        velocity,
    })
}

/// `n` frequencies from `fmin` to `fmax`, evenly spaced on a log scale, Hz.
///
/// # Errors
/// Bounds that are not finite and positive with `fmin < fmax`, or fewer than 2 points.
pub fn log_grid(fmin: f64, fmax: f64, n: usize) -> Result<Vec<f64>, FreqError> {
    if !(fmin.is_finite() && fmax.is_finite() && fmin > 0.0 && fmax > fmin) {
        return Err(FreqError::new(format!(
            "frequency range {fmin}..{fmax} Hz: expected 0 < fmin < fmax, both finite"
        )));
    }
    if n < 2 {
        return Err(FreqError::new(format!(
            "{n} frequency points: expected at least 2"
        )));
    }
    let (a, b) = (fmin.ln(), fmax.ln());
    Ok((0..n)
        .map(|i| {
            if i == n - 1 {
                fmax
            } else {
                (a + (b - a) * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect())
}

/// The state response `X = (jw I - A)^-1 B U` for several input vectors (columns of `u`).
///
/// # Errors
/// `jw` is an eigenvalue of `A` (an undamped resonance or a rigid-body mode at `w = 0`).
pub fn state_response(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    u: &DMatrix<C64>,
    w: f64,
) -> Result<DMatrix<C64>, FreqError> {
    let ns = a.nrows();
    let m = DMatrix::from_fn(ns, ns, |i, j| {
        let d = if i == j {
            C64::new(0.0, w)
        } else {
            C64::new(0.0, 0.0)
        };
        d - C64::new(a[(i, j)], 0.0)
    });
    let bc = b.map(|x| C64::new(x, 0.0)) * u;
    let x = m.lu().solve(&bc).ok_or_else(|| {
        FreqError::new(format!(
            "jw I - A is singular at {} Hz: an undamped mode sits exactly there",
            w / (2.0 * PI)
        ))
    })?;
    if x.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(FreqError::new(format!(
            "the response is not finite at {} Hz (an undamped resonance)",
            w / (2.0 * PI)
        )));
    }
    Ok(x)
}

/// Frequency responses of several probes to several input vectors at one frequency:
/// `H[p, k] = c_p X_k + d_p U_k`.
///
/// # Errors
/// See [`state_response`].
pub fn responses(
    ev: &Vehicle,
    probes: &[&Probe],
    u: &DMatrix<C64>,
    w: f64,
) -> Result<DMatrix<C64>, FreqError> {
    let num = ev;
    let x = state_response(&num.a, &num.b, u, w)?;
    let mut h = DMatrix::from_element(probes.len(), u.ncols(), C64::new(0.0, 0.0));
    for (p, pr) in probes.iter().enumerate() {
        for k in 0..u.ncols() {
            let mut acc = C64::new(0.0, 0.0);
            for i in 0..x.nrows() {
                acc += x[(i, k)] * pr.c[i];
            }
            for j in 0..u.nrows() {
                acc += u[(j, k)] * pr.d[j];
            }
            h[(p, k)] = acc;
        }
    }
    Ok(h)
}

/// A frequency response on a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Frf {
    /// Input name.
    pub input: String,
    /// Output name.
    pub output: String,
    /// Unit of the gain, `output unit / input unit`.
    pub unit: String,
    /// Frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// Complex response.
    pub h: Vec<C64>,
    /// `|H|`.
    pub magnitude: Vec<f64>,
    /// `20 log10 |H|` (`None` where `|H| = 0`).
    pub db: Vec<Option<f64>>,
    /// Phase, degrees, unwrapped along the grid.
    pub phase_deg: Vec<f64>,
    /// The local maxima of `|H|` strictly inside the grid's range, `(frequency Hz,
    /// magnitude)`, largest first: located on the continuous response, not on the grid
    /// (see [`Frf::peaks`]).
    pub peaks: Vec<(f64, f64)>,
}

/// Points per decade of the scan that finds the peaks of a response between the points
/// of its grid: a resonance of damping ratio `z` is `2 z` wide (relative, at half
/// power), so this resolves every resonance down to `z` of about 0.002.
const PEAK_SCAN_PER_DECADE: f64 = 400.0;

/// The local maxima of `mag(f)` strictly inside `[grid[0], grid[last]]`, largest first.
/// A dense logarithmic scan (at least [`PEAK_SCAN_PER_DECADE`], and every grid point)
/// brackets each maximum between two neighbours; a golden-section search on `ln f`
/// inside the bracket locates it to a relative `1e-10` in frequency. A grid of a few
/// points then reports the response's true peak, not its largest sample. A grid that is
/// not increasing keeps the interior maxima of its samples.
fn refined_peaks(
    grid: &[f64],
    sampled: &[f64],
    mag: impl Fn(f64) -> Result<f64, FreqError>,
) -> Result<Vec<(f64, f64)>, FreqError> {
    let grid_maxima = || -> Vec<(f64, f64)> {
        (1..sampled.len().saturating_sub(1))
            .filter(|&i| sampled[i] > sampled[i - 1] && sampled[i] >= sampled[i + 1])
            .map(|i| (grid[i], sampled[i]))
            .collect()
    };
    let increasing = grid.windows(2).all(|w| w[0] < w[1]) && grid.first().is_some_and(|&f| f > 0.0);
    let mut peaks = if grid.len() < 3 || !increasing {
        grid_maxima()
    } else {
        let (lo, hi) = (grid[0].ln(), grid[grid.len() - 1].ln());
        let n = (((hi - lo) / std::f64::consts::LN_10 * PEAK_SCAN_PER_DECADE).ceil() as usize)
            .clamp(2, 100_000);
        let mut scan: Vec<(f64, f64)> = (0..=n)
            .map(|k| (lo + (hi - lo) * k as f64 / n as f64).exp())
            .map(|f| mag(f).map(|m| (f, m)))
            .collect::<Result<_, _>>()?;
        scan.extend(grid.iter().copied().zip(sampled.iter().copied()));
        scan.sort_by(|a, b| a.0.total_cmp(&b.0));
        // A grid point within rounding of a scan point is that point (its magnitude may
        // differ in the last bits, which would make a false maximum).
        scan.dedup_by(|a, b| (a.0 - b.0).abs() <= 1e-9 * b.0);
        let mut out = Vec::new();
        for i in 1..scan.len() - 1 {
            if !(scan[i].1 > scan[i - 1].1 && scan[i].1 >= scan[i + 1].1) {
                continue;
            }
            // Golden section on ln f over the bracket, keeping the best point seen.
            let g = (5f64.sqrt() - 1.0) / 2.0;
            let (mut a, mut b) = (scan[i - 1].0.ln(), scan[i + 1].0.ln());
            let mut best = scan[i];
            let mut c = b - g * (b - a);
            let mut d = a + g * (b - a);
            let (mut fc, mut fd) = (mag(c.exp())?, mag(d.exp())?);
            while b - a > 1e-10 {
                if fc >= fd {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - g * (b - a);
                    fc = mag(c.exp())?;
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + g * (b - a);
                    fd = mag(d.exp())?;
                }
                for (x, m) in [(c, fc), (d, fd)] {
                    if m > best.1 {
                        best = (x.exp(), m);
                    }
                }
            }
            out.push(best);
        }
        out
    };
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    Ok(peaks)
}

/// A peak of a frequency response.
#[derive(serde::Serialize)]
struct Peak {
    freq_hz: f64,
    magnitude: f64,
}

/// The JSON of `docs/json.md`: the stored fields with the complex response as `re` and
/// `im`, and the peaks.
impl serde::Serialize for Frf {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut o = s.serialize_struct("Frf", 10)?;
        o.serialize_field("input", &self.input)?;
        o.serialize_field("output", &self.output)?;
        o.serialize_field("unit", &self.unit)?;
        o.serialize_field("freq_hz", &self.freq_hz)?;
        o.serialize_field("magnitude", &self.magnitude)?;
        o.serialize_field("db", &self.db)?;
        o.serialize_field("phase_deg", &self.phase_deg)?;
        let re: Vec<f64> = self.h.iter().map(|z| z.re).collect();
        let im: Vec<f64> = self.h.iter().map(|z| z.im).collect();
        o.serialize_field("re", &re)?;
        o.serialize_field("im", &im)?;
        let peaks: Vec<Peak> = self
            .peaks()
            .into_iter()
            .map(|(freq_hz, magnitude)| Peak { freq_hz, magnitude })
            .collect();
        o.serialize_field("peaks", &peaks)?;
        o.end()
    }
}

/// Unwraps a sequence of phases in degrees so that successive values differ by at most
/// 180 degrees.
pub fn unwrap_deg(p: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(p.len());
    let mut offset = 0.0;
    for (i, &x) in p.iter().enumerate() {
        if i > 0 {
            let prev = p[i - 1] + offset;
            let mut y = x + offset;
            while y - prev > 180.0 {
                y -= 360.0;
                offset -= 360.0;
            }
            while y - prev < -180.0 {
                y += 360.0;
                offset += 360.0;
            }
        }
        out.push(x + offset);
    }
    out
}

/// The frequency response from `input` to `output` over `freq_hz`.
///
/// # Errors
/// An unknown input or output name, or a singular `jw I - A` on the grid.
pub fn frf(ev: &Vehicle, input: &str, output: &str, freq_hz: &[f64]) -> Result<Frf, FreqError> {
    let ex = excitation(ev, input)?;
    let pr = probe(ev, output)?;
    let ni = ev.b.ncols();
    let mut h = Vec::with_capacity(freq_hz.len());
    for &f in freq_hz {
        let w = 2.0 * PI * f;
        let u = DMatrix::from_column_slice(ni, 1, ex.vector(ni, w).as_slice());
        h.push(responses(ev, &[&pr], &u, w)?[(0, 0)]);
    }
    let magnitude: Vec<f64> = h.iter().map(|z| z.norm()).collect();
    let db = magnitude
        .iter()
        .map(|&m| (m > 0.0).then(|| 20.0 * m.log10()))
        .collect();
    let raw: Vec<f64> = h.iter().map(|z| z.arg().to_degrees()).collect();
    let peaks = refined_peaks(freq_hz, &magnitude, |f| {
        let w = 2.0 * PI * f;
        let u = DMatrix::from_column_slice(ni, 1, ex.vector(ni, w).as_slice());
        Ok(responses(ev, &[&pr], &u, w)?[(0, 0)].norm())
    })?;
    Ok(Frf {
        input: ex.name.clone(),
        output: pr.name.clone(),
        unit: if ex.unit == pr.unit {
            format!("{}/{} (transmissibility)", pr.unit, ex.unit)
        } else {
            format!("{}/{}", pr.unit, ex.unit)
        },
        freq_hz: freq_hz.to_vec(),
        h,
        magnitude,
        db,
        phase_deg: unwrap_deg(&raw),
        peaks,
    })
}

impl Frf {
    /// The local maxima of the continuous magnitude strictly inside the grid's range,
    /// `(frequency Hz, magnitude)`, largest first: a dense scan brackets each one and a
    /// golden-section search locates it to `1e-10` relative in frequency, so that a coarse
    /// grid reports the response's true peak rather than its largest sample. A peak at
    /// an end of the range (a response still rising there) is not one.
    pub fn peaks(&self) -> Vec<(f64, f64)> {
        self.peaks.clone()
    }

    /// JSON: input, output, unit, the grid and the response, and the peaks (its
    /// `Serialize`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}
