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
//! Bode plots are drawn with `plotters` into an SVG kept in memory and written only when
//! complete ([`write_atomically`]).

use std::f64::consts::PI;
use std::fmt;
use std::path::Path;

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
    })
}

impl Frf {
    /// Interior local maxima of the magnitude, `(frequency Hz, magnitude)`, largest first.
    pub fn peaks(&self) -> Vec<(f64, f64)> {
        let m = &self.magnitude;
        let mut p: Vec<(f64, f64)> = (1..m.len().saturating_sub(1))
            .filter(|&i| m[i] > m[i - 1] && m[i] >= m[i + 1])
            .map(|i| (self.freq_hz[i], m[i]))
            .collect();
        p.sort_by(|a, b| b.1.total_cmp(&a.1));
        p
    }

    /// JSON: input, output, unit, the grid and the response, and the peaks (its
    /// `Serialize`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }

    /// CSV with a header line: `freq_hz,magnitude,db,phase_deg` (empty `db` where the
    /// gain is zero).
    pub fn to_csv(&self) -> String {
        let mut s = String::from("freq_hz,magnitude,db,phase_deg\n");
        for i in 0..self.freq_hz.len() {
            let db = self.db[i].map_or(String::new(), |d| format!("{d}"));
            s.push_str(&format!(
                "{},{},{},{}\n",
                self.freq_hz[i], self.magnitude[i], db, self.phase_deg[i]
            ));
        }
        s
    }

    /// A readable table: the peaks, then every grid point (`(zero)` in the dB column
    /// where the gain is exactly zero, never an infinity).
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "frequency response {} -> {} ({})\n",
            self.input, self.output, self.unit
        );
        let peaks = self.peaks();
        if peaks.is_empty() {
            s.push_str("no resonance peak inside the range\n");
        }
        for (f, m) in &peaks {
            s.push_str(&format!("peak {m:.6} at {f:.4} Hz\n"));
        }
        s.push_str(&format!(
            "{:>12}  {:>14}  {:>10}  {:>11}\n",
            "freq (Hz)", "magnitude", "dB", "phase (deg)"
        ));
        for i in 0..self.freq_hz.len() {
            let db = self.db[i].map_or("(zero)".to_string(), |d| format!("{d:.3}"));
            s.push_str(&format!(
                "{:>12.5}  {:>14.6e}  {:>10}  {:>11.3}\n",
                self.freq_hz[i], self.magnitude[i], db, self.phase_deg[i]
            ));
        }
        s
    }
}

/// Writes `contents` to `path` through a temporary file in the same folder and a rename,
/// so that an error never leaves a half-written file.
///
/// # Errors
/// The file cannot be written.
pub fn write_atomically(path: &Path, contents: &str) -> Result<(), FreqError> {
    let tmp = path.with_extension("partial.svg");
    std::fs::write(&tmp, contents)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            FreqError::new(format!("cannot write `{}`: {e}", path.display()))
        })
}

/// One curve of a Bode plot: a legend label and its response.
pub struct Curve<'a> {
    /// Legend text.
    pub label: String,
    /// The response.
    pub frf: &'a Frf,
}

/// A Bode plot (magnitude on log-log axes above, unwrapped phase below) of one or more
/// responses, as SVG text.
///
/// # Errors
/// Drawing fails (no usable font, or a degenerate range).
pub fn bode_svg(title: &str, curves: &[Curve<'_>]) -> Result<String, FreqError> {
    let mut svg = String::new();
    {
        let root = plotters::prelude::SVGBackend::with_string(&mut svg, PLOT_SIZE);
        draw_bode(root, title, curves)?;
    }
    Ok(svg)
}

/// Writes a Bode plot to `path`, SVG or PNG by its extension, never half-written.
///
/// # Errors
/// An extension other than `.svg` or `.png`, drawing or writing fails.
pub fn bode_plot(path: &Path, title: &str, curves: &[Curve<'_>]) -> Result<(), FreqError> {
    save_plot(
        path,
        |svg| {
            draw_bode(
                plotters::prelude::SVGBackend::with_string(svg, PLOT_SIZE),
                title,
                curves,
            )
        },
        |png| {
            draw_bode(
                plotters::prelude::BitMapBackend::new(png, PLOT_SIZE),
                title,
                curves,
            )
        },
    )
}

/// A tick label for a log axis: plain for 1e-3..1e4, else in exponent form.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e4).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// Size of every plot, pixels.
pub const PLOT_SIZE: (u32, u32) = (900, 720);

/// Saves a plot drawn by `svg` (into a string) or `png` (into a file), chosen by the
/// extension of `path`, through a temporary file and a rename.
///
/// # Errors
/// An extension other than `.svg` or `.png`, drawing or writing fails.
pub fn save_plot(
    path: &Path,
    svg: impl FnOnce(&mut String) -> Result<(), FreqError>,
    png: impl FnOnce(&Path) -> Result<(), FreqError>,
) -> Result<(), FreqError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") => {
            let mut s = String::new();
            svg(&mut s)?;
            write_atomically(path, &s)
        }
        Some("png") => {
            let tmp = path.with_extension("partial.png");
            let r = png(&tmp).and_then(|_| {
                std::fs::rename(&tmp, path)
                    .map_err(|e| FreqError::new(format!("cannot write `{}`: {e}", path.display())))
            });
            if r.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            r
        }
        _ => Err(FreqError::new(format!(
            "plot file `{}`: expected a name ending in .svg or .png",
            path.display()
        ))),
    }
}

fn draw_bode<DB: plotters::prelude::DrawingBackend>(
    backend: DB,
    title: &str,
    curves: &[Curve<'_>],
) -> Result<(), FreqError> {
    use plotters::prelude::*;
    let err = |e: &dyn fmt::Display| FreqError::new(format!("plot: {e}"));
    let Some(first) = curves.first() else {
        return Err(FreqError::new("plot: nothing to draw"));
    };
    let f0 = first.frf.freq_hz.first().copied().unwrap_or(0.1);
    let f1 = first.frf.freq_hz.last().copied().unwrap_or(100.0);
    let mags = curves
        .iter()
        .flat_map(|c| c.frf.magnitude.iter().copied())
        .filter(|m| *m > 0.0 && m.is_finite());
    let (mut lo, mut hi) = mags.fold((f64::INFINITY, 0.0f64), |(l, h), m| (l.min(m), h.max(m)));
    if !(lo.is_finite() && hi > 0.0) {
        lo = 1e-3;
        hi = 1.0;
    }
    // Keep at most ten decades below the largest gain visible.
    lo = lo.max(hi * 1e-10) / 1.5;
    hi *= 1.5;
    let ph = curves.iter().flat_map(|c| c.frf.phase_deg.iter().copied());
    let (mut plo, mut phi) = ph.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
        (l.min(p), h.max(p))
    });
    if !(plo.is_finite() && phi.is_finite()) || phi - plo < 1.0 {
        plo -= 10.0;
        phi += 10.0;
    }
    {
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(title, ("sans-serif", 20))
            .map_err(|e| err(&e))?;
        let (top, bottom) = root.split_vertically(420);
        let mut mag = ChartBuilder::on(&top)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d((f0..f1).log_scale(), (lo..hi).log_scale())
            .map_err(|e| err(&e))?;
        mag.configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc(format!("|H| ({})", first.frf.unit))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, c) in curves.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            mag.draw_series(LineSeries::new(
                c.frf
                    .freq_hz
                    .iter()
                    .zip(&c.frf.magnitude)
                    .filter(|(_, m)| **m > 0.0)
                    .map(|(f, m)| (*f, *m)),
                color.stroke_width(2),
            ))
            .map_err(|e| err(&e))?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        mag.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        let mut phase = ChartBuilder::on(&bottom)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d((f0..f1).log_scale(), plo..phi)
            .map_err(|e| err(&e))?;
        phase
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("phase (deg)")
            .x_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, c) in curves.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            phase
                .draw_series(LineSeries::new(
                    c.frf
                        .freq_hz
                        .iter()
                        .zip(&c.frf.phase_deg)
                        .map(|(f, p)| (*f, *p)),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(())
}
