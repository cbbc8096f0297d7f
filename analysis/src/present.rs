//! The presentation edge: text, CSV and Markdown renderings of the analyses' results.
//! The numeric crates compute (`sprung-lti`, `sprung-ride`); this module renders, and the
//! CLI and the report call it. JSON is each result's `Serialize` (`docs/json.md`), plots
//! are in [`crate::figures`].
//!
//! Bring the traits into scope to call them as methods: `use sprung_analysis::present::*;`.

#![allow(clippy::format_push_string)]

use crate::comfort::{comfort_labels, WARM_UP};
use crate::road::Tracks;
use crate::sim::fmt_csv;
use crate::stepinfo::{fmt_g, with_unit, Metric, StepInfo};
use crate::sweep::SweepResult;

fn push_num(s: &mut String, v: f64) {
    s.push_str(&fmt_csv(v));
}

fn tracks_name(t: Tracks) -> &'static str {
    match t {
        Tracks::Identical => "identical",
        Tracks::Independent => "independent",
        Tracks::Coherent => "coherent",
    }
}

/// The swept parameters' column heads, `name (unit)` (the name alone without a unit).
pub fn param_heads(res: &SweepResult) -> Vec<String> {
    res.params
        .iter()
        .zip(&res.param_units)
        .map(|(p, u)| {
            if u.is_empty() {
                p.clone()
            } else {
                format!("{p} ({u})")
            }
        })
        .collect()
}

/// The columns of a sweep's tables.
trait Columns {
    fn header(&self) -> Vec<String>;
    fn header_units(&self) -> Vec<String>;
    fn cells(&self, r: &crate::sweep::Row, empty: &str) -> Vec<String>;
    fn has_errors(&self) -> bool;
}

impl Columns for SweepResult {
    fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = self.params.clone();
        h.extend(self.metrics.iter().map(|m| m.key().to_string()));
        h.extend(self.road_metrics.iter().map(|m| m.key().to_string()));
        h
    }

    fn header_units(&self) -> Vec<String> {
        let mut h = param_heads(self);
        h.extend(
            self.metrics
                .iter()
                .map(|m| format!("{} ({})", m.key(), m.unit(&self.output_unit))),
        );
        h.extend(
            self.road_metrics
                .iter()
                .map(|m| format!("{} ({})", m.key(), self.output_unit)),
        );
        h
    }

    fn cells(&self, r: &crate::sweep::Row, empty: &str) -> Vec<String> {
        let mut v: Vec<String> = r.values.iter().map(|x| fmt_g(*x)).collect();
        v.extend(r.metrics.iter().map(|m| match m {
            Some(x) => fmt_g(*x),
            None => empty.to_string(),
        }));
        v
    }

    fn has_errors(&self) -> bool {
        self.rows.iter().any(|r| r.error.is_some())
    }
}

/// An engineer's plain-text rendering.
pub trait Text {
    /// An engineer's plain-text rendering.
    fn to_text(&self) -> String;
}

/// CSV with a header line.
pub trait Csv {
    /// CSV with a header line.
    fn to_csv(&self) -> String;
}

/// A Markdown table.
pub trait Markdown {
    /// A Markdown table.
    fn to_markdown(&self) -> String;
}

impl Text for crate::modes::Modes {
    /// A table: frequency, damping ratio, label, and the shape over the coordinates.
    fn to_text(&self) -> String {
        let mut s = String::new();
        s.push_str(if self.undamped {
            "undamped natural frequencies (K v = w^2 M v)\n"
        } else {
            "modes (eigenvalues of A; damping ratio as MATLAB damp)\n"
        });
        let lw = self
            .modes
            .iter()
            .map(|m| m.label.len())
            .max()
            .unwrap_or(0)
            .max(10);
        s.push_str(&format!(
            "{:>3}  {:>10}  {:>8}  {:<lw$}",
            "#", "freq (Hz)", "damping", "what moves"
        ));
        for c in &self.coordinates {
            s.push_str(&format!("  {c:>8}"));
        }
        s.push('\n');
        for (i, m) in self.modes.iter().enumerate() {
            let z = match m.damping_ratio {
                None => "rigid".to_string(),
                Some(_) if m.real_pole => format!("{:.4}*", m.damping_ratio.unwrap_or(1.0)),
                Some(z) => format!("{z:.4}"),
            };
            // Four decimals up to 1 MHz (the table's layout); beyond, the message
            // notation (`2.387e8`), never a frequency of hundreds of digits.
            let f = if m.frequency_hz.abs() < 1e6 || !m.frequency_hz.is_finite() {
                format!("{:.4}", m.frequency_hz)
            } else {
                sprung_exact::fmt::num(m.frequency_hz).to_string()
            };
            s.push_str(&format!(
                "{:>3}  {:>10}  {:>8}  {:<lw$}",
                i + 1,
                f,
                z,
                m.label
            ));
            for x in &m.shape {
                s.push_str(&format!("  {x:>8.4}"));
            }
            s.push('\n');
        }
        if self.modes.iter().any(|m| m.real_pole) {
            s.push_str("* real pole (overdamped, no oscillation)\n");
        }
        if self.modes.iter().any(|m| m.rigid) {
            s.push_str("rigid: rigid-body mode (no stiffness holds it; frequency 0)\n");
        }
        s
    }
}

impl Text for crate::frf::Frf {
    /// A readable table: the peaks, then every grid point (`(zero)` in the dB column
    /// where the gain is exactly zero, never an infinity).
    fn to_text(&self) -> String {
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

impl Csv for crate::frf::Frf {
    /// CSV with a header line: `freq_hz,magnitude,db,phase_deg` (empty `db` where the
    /// gain is zero).
    fn to_csv(&self) -> String {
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
}

impl Text for crate::comfort::Comfort {
    /// A readable summary.
    fn to_text(&self) -> String {
        let mut s = format!(
            "ride comfort (ISO 2631-1), model {} on {} at {} m/s ({} tracks), output {}\n",
            self.model,
            self.road,
            self.speed,
            tracks_name(self.tracks),
            self.output
        );
        s.push_str(&format!(
            "road band {:.3}-{:.3} Hz\n",
            self.band_hz.0, self.band_hz.1
        ));
        s.push_str(&format!(
            "r.m.s. acceleration            {:.4} m/s^2 (spectral)\n",
            self.a_rms
        ));
        s.push_str(&format!(
            "weighted r.m.s. a_w ({})       {:.4} m/s^2 (spectral): {}\n",
            self.weighting,
            self.a_w,
            self.labels().join(" / ")
        ));
        for r in &self.rotational {
            s.push_str(&format!(
                "{:<31}{:.4} rad/s^2 (spectral; unweighted {:.4}), k {} m/rad\n",
                format!("weighted {} ({}, We)", r.axis, r.coordinate),
                r.a_w,
                r.a_rms,
                r.k
            ));
        }
        if !self.rotational.is_empty() {
            let axes: Vec<&str> = self.rotational.iter().map(|r| r.axis).collect();
            s.push_str(&format!(
                "{:<31}{:.4} m/s^2 (spectral; z, {}): {}\n",
                "total value a_v",
                self.a_v,
                axes.join(", "),
                comfort_labels(self.a_v).join(" / ")
            ));
        }
        match &self.time {
            None => s.push_str("time domain: not simulated (VDV, MTVV, crest factor need it)\n"),
            Some(t) => {
                s.push_str(&format!(
                    "time domain ({:.1} s after {WARM_UP} s warm-up):\n",
                    t.duration
                ));
                s.push_str(&format!("  a_w              {:.4} m/s^2\n", t.a_w));
                if let Some(av) = self.a_v_time {
                    s.push_str(&format!("  a_v              {av:.4} m/s^2\n"));
                }
                s.push_str(&format!("  VDV              {:.4} m/s^1.75\n", t.vdv));
                s.push_str(&format!("  MTVV (1 s)       {:.4} m/s^2\n", t.mtvv));
                s.push_str(&format!("  peak |a_w|       {:.4} m/s^2\n", t.peak));
                match t.crest_factor {
                    Some(c) => s.push_str(&format!("  crest factor     {c:.3}\n")),
                    None => s.push_str("  crest factor     undefined (a_w = 0)\n"),
                }
            }
        }
        s.push_str("suspension working space (spring stretch):\n");
        for t in &self.travel {
            s.push_str(&format!("  {:<12} rms {:.5} m", t.element, t.rms));
            if let Some(p) = t.peak {
                s.push_str(&format!(", peak {p:.5} m"));
            }
            s.push('\n');
        }
        s.push_str("dynamic tyre load:\n");
        for t in &self.tyres {
            s.push_str(&format!("  {:<12} rms {:.1} N", t.element, t.rms));
            if let Some(p) = t.peak {
                s.push_str(&format!(", peak {p:.1} N"));
            }
            match (&t.static_load, t.relative()) {
                (Ok(st), Some(r)) => s.push_str(&format!(", static {st:.1} N, rms/static {r:.4}")),
                (Err(e), _) => s.push_str(&format!(", {e}")),
                _ => {}
            }
            s.push('\n');
        }
        s.push_str("r.m.s. of every output (spectral):\n");
        for (n, u, r) in &self.outputs {
            s.push_str(&format!("  {n:<16} {r:.6e} {u}\n"));
        }
        s
    }
}

impl Text for crate::sweep::SweepResult {
    /// An aligned text table.
    fn to_text(&self) -> String {
        let mut head = self.header_units();
        if self.has_errors() {
            head.push("note".into());
        }
        let mut rows: Vec<Vec<String>> = Vec::new();
        for r in &self.rows {
            let mut c = self.cells(r, "-");
            if self.has_errors() {
                c.push(r.error.clone().unwrap_or_default());
            }
            rows.push(c);
        }
        let w: Vec<usize> = (0..head.len())
            .map(|j| {
                rows.iter()
                    .map(|r| r[j].chars().count())
                    .chain([head[j].chars().count()])
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let mut s = format!(
            "sweep of {}{}: {}`{}`{}\n",
            self.model,
            if self.nonlinear {
                " (the nonlinear model, simulated)"
            } else {
                ""
            },
            if self.metrics.is_empty() {
                String::new()
            } else {
                format!(
                    "step of {} on `{}` -> ",
                    with_unit(self.amplitude, &self.input_unit),
                    self.input
                )
            },
            self.output,
            self.road
                .as_ref()
                .map(|r| format!(" (road metrics over `{r}`)"))
                .unwrap_or_default()
        );
        let line = |cells: &[String]| {
            let mut l = String::new();
            for (j, c) in cells.iter().enumerate() {
                if j > 0 {
                    l.push_str("  ");
                }
                l.push_str(&format!("{c:>width$}", width = w[j]));
            }
            l.trim_end().to_string() + "\n"
        };
        s.push_str(&line(&head));
        for r in &rows {
            s.push_str(&line(r));
        }
        s
    }
}

impl Csv for crate::sweep::SweepResult {
    /// CSV with a header line; empty fields for undefined figures, an `error` column.
    fn to_csv(&self) -> String {
        let mut s = self.header().join(",");
        s.push_str(",error\n");
        for r in &self.rows {
            let mut c: Vec<String> = r.values.iter().map(|x| x.to_string()).collect();
            c.extend(
                r.metrics
                    .iter()
                    .map(|m| m.map(|x| x.to_string()).unwrap_or_default()),
            );
            c.push(
                r.error
                    .as_deref()
                    .map(|e| format!("\"{}\"", e.replace('"', "'")))
                    .unwrap_or_default(),
            );
            s.push_str(&c.join(","));
            s.push('\n');
        }
        s
    }
}

impl Markdown for crate::sweep::SweepResult {
    /// A Markdown table.
    fn to_markdown(&self) -> String {
        let mut head = self.header_units();
        let errs = self.has_errors();
        if errs {
            head.push("note".into());
        }
        let mut s = format!("| {} |\n|", head.join(" | "));
        for _ in &head {
            s.push_str("---:|");
        }
        s.push('\n');
        for r in &self.rows {
            let mut c = self.cells(r, "—");
            if errs {
                c.push(r.error.clone().unwrap_or_default().replace('|', "/"));
            }
            s.push_str(&format!("| {} |\n", c.join(" | ")));
        }
        s
    }
}

impl Csv for crate::sim::Response {
    /// CSV text: header `t,name,...`, then one line per sample (shortest round-trip
    /// formatting of each number).
    fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.t.len() * (self.y.len() + 1) * 12);
        s.push('t');
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for k in 0..self.t.len() {
            push_num(&mut s, self.t[k]);
            for c in &self.y {
                s.push(',');
                push_num(&mut s, c[k]);
            }
            s.push('\n');
        }
        s
    }
}

/// Text rendering of metrics for one output, under a header that states the step: its
/// amplitude in the input's unit (`input_unit`), the input and the output (`unit`).
pub fn stepinfo_text(
    info: &StepInfo,
    input: &str,
    input_unit: &str,
    output: &str,
    unit: &str,
    amplitude: f64,
) -> String {
    let mut s = format!(
        "step of {} on `{input}` -> `{output}` ({unit})\n",
        with_unit(amplitude, input_unit)
    );
    for m in Metric::ALL {
        let v = match info.get(m) {
            Some(v) => format!("{} {}", fmt_g(v), m.unit(unit)),
            None => format!("undefined ({})", info.reason(m).unwrap_or("not computed")),
        };
        s.push_str(&format!("  {:<26}{}\n", m.key(), v));
    }
    for (k, v) in &info.notes {
        if k == "impulse" || k == "method" {
            s.push_str(&format!("  note: {v}\n"));
        }
    }
    s
}
