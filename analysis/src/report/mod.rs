//! The thesis study, reproduced on the corrected models: `sprung report`.
//!
//! [`run`] loads `qcm`, `qcm-tyre-damping`, `bcm`, `hcm` and `fcm` from a models folder,
//! derives each once, and writes into a folder:
//! - `index.md`: the study, section by section (quarter car, bicycle, roll half car,
//!   full car), with every table inline and every figure linked, and a last section
//!   that states the qualitative claims tested and what the numbers say about each;
//! - `tables/*.md`: the tables (and the long sweep tables only linked from `index.md`);
//! - `figures/*.svg`: step responses, road responses, overlays of sweeps;
//! - `.sprung-report` ([`MARKER`]): the list of the files above, which marks the folder
//!   as a report.
//!
//! Every number in the text is computed in the run from the models read (parameter
//! values by name from each model's defaults, outputs by name): the verdicts on the
//! claims are decided by comparing computed figures, not written in advance. The report
//! is built in a temporary sibling folder first, so an error leaves the previous report
//! (or nothing) and no partial output. A rerun deletes only the files the previous
//! report listed in its marker; a non-empty folder that is not a report is refused
//! unless [`ReportOptions::force`], and even then no file of its own is overwritten.
//!
//! Conventions of the study: road steps of 0.1 m; a vehicle speed of 10 m/s unless a
//! speed is given; the IRC speed breaker at its design speed of 25 km/h (6.94 m/s);
//! ISO 8608 roads at their class mean PSD with seed 1; time step 1 ms (exact ZOH).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::lti::Lti;
use crate::plot::{self, Chart};
use crate::road::{self, Tracks};
use crate::sim::{self, Grid, Method, Response, RoadRun};
use crate::stepinfo::{self, Metric, StepInfo, StepOptions};
use crate::sweep::{self, SweepSpec, Vary};

mod claims;
use claims::{Check, ClaimSpec};

/// Options of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Folder with the model files.
    pub models: PathBuf,
    /// Folder to write: created, or an empty folder, or a previous report (whose listed
    /// files are replaced), or with `force` any folder (its own files kept).
    pub out: PathBuf,
    /// Time step of the simulations, s.
    pub dt: f64,
    /// Seed of the random roads.
    pub seed: u64,
    /// Write into a non-empty folder that is not a previous report (its files are kept;
    /// a file in the way of the report is still refused).
    pub force: bool,
}

impl ReportOptions {
    /// Defaults: 1 ms, seed 1, no `force`.
    pub fn new(models: impl Into<PathBuf>, out: impl Into<PathBuf>) -> ReportOptions {
        ReportOptions {
            models: models.into(),
            out: out.into(),
            dt: 1e-3,
            seed: 1,
            force: false,
        }
    }
}

/// A failed report: a model the study cannot use, an analysis that failed on it, or the
/// output folder.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// `--dt` out of range.
    #[error("time step {0}: expected 0 < dt <= 0.01 s")]
    Dt(f64),
    /// A model file or its parameter values are bad (rendered with their places).
    #[error("{}", .0.render())]
    Model(model_dsl::Diagnostics),
    /// A model's derivation failed.
    #[error(transparent)]
    Derive(#[from] codegen::Error),
    /// A model's numbers are unusable.
    #[error("{file}: {source}")]
    Numeric {
        /// The model file.
        file: String,
        /// The cause.
        #[source]
        source: codegen::NumericError,
    },
    /// The study needs a parameter the model does not have.
    #[error("{file}: error: the study needs a parameter `{name}`; expected one of: {known}")]
    NoParam {
        /// The model file.
        file: String,
        /// The parameter.
        name: String,
        /// The model's parameters, comma-separated.
        known: String,
    },
    /// The study needs a coordinate the model does not have.
    #[error("{file}: error: the study needs a coordinate `{name}`")]
    NoCoord {
        /// The model file.
        file: String,
        /// The coordinate.
        name: String,
    },
    /// The modes of a model could not be computed.
    #[error("{file}: {source}")]
    Modes {
        /// The model file.
        file: String,
        /// The cause.
        #[source]
        source: crate::modes::ModesError,
    },
    /// No mode moves the coordinate the study asks about.
    #[error("{file}: no mode moves `{coord}` (every mode is a rigid-body one)")]
    NoMode {
        /// The model file.
        file: String,
        /// The coordinate.
        coord: String,
    },
    /// An analysis of the study failed.
    #[error(transparent)]
    Lti(#[from] crate::lti::LtiError),
    /// Step metrics failed.
    #[error(transparent)]
    Step(#[from] crate::stepinfo::StepError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// A sweep failed.
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// A road spec failed.
    #[error(transparent)]
    Road(#[from] crate::road::RoadError),
    /// A nonlinear simulation failed.
    #[error(transparent)]
    Nonlinear(#[from] crate::nonlinear::NlError),
    /// A figure or a file could not be written.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// A file or folder could not be read, created, written or deleted.
    #[error("{}: cannot {what}: {source}", path.display())]
    Io {
        /// Where.
        path: PathBuf,
        /// `read`, `create`, `write` or `delete`.
        what: &'static str,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The output path is a file.
    #[error("{}: exists and is not a folder; expected a folder for the report", .0.display())]
    NotAFolder(PathBuf),
    /// The output folder has other files and is not a report.
    #[error("{}: the folder is not empty and is not a sprung report (it has no {MARKER}); expected a new or empty folder, or a previous report's; --force writes the report into it and keeps its files", .0.display())]
    NotAReport(PathBuf),
    /// Files in the way that no report wrote.
    #[error("{}: {names} {} not written by a sprung report; expected {} out of the way (the report never overwrites a file it did not write, even with --force)", out.display(), if *one { "exists and was" } else { "exist and were" }, if *one { "it" } else { "them" })]
    Taken {
        /// The output folder.
        out: PathBuf,
        /// The files, quoted and comma-separated (at most five, then a count).
        names: String,
        /// Whether there is one.
        one: bool,
    },
}

fn io(path: &Path, what: &'static str) -> impl FnOnce(std::io::Error) -> ReportError {
    let path = path.to_path_buf();
    move |source| ReportError::Io { path, what, source }
}

type R<T> = Result<T, ReportError>;

/// What the numbers say about a claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The corrected models agree.
    Confirmed,
    /// The corrected models disagree.
    Contradicted,
    /// Partly true: depends on the measure or the range.
    Qualified,
}

impl Verdict {
    fn word(self) -> &'static str {
        match self {
            Verdict::Confirmed => "**confirmed**",
            Verdict::Contradicted => "**contradicted**",
            Verdict::Qualified => "**qualified**",
        }
    }
}

/// One qualitative claim and the evidence.
#[derive(Clone, Debug, PartialEq)]
pub struct Claim {
    /// The claim as tested.
    pub claim: String,
    /// Where it comes from.
    pub source: String,
    /// The figures that decide it.
    pub evidence: String,
    /// The verdict.
    pub verdict: Verdict,
}

/// What a run wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportSummary {
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
    /// The claims and verdicts.
    pub claims: Vec<Claim>,
}

/// 4 significant digits, plain.
pub fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    // Round first, then choose the notation from the rounded exponent.
    let e: i32 = format!("{v:.3e}")
        .split('e')
        .nth(1)
        .and_then(|x| x.parse().ok())
        .unwrap_or(0);
    if (-3..6).contains(&e) {
        let digits = (3 - e).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A parameter value as a model file writes it (`500`, `0.75`, `21000`): up to 6
/// significant digits, no trailing zeros.
fn num(v: f64) -> String {
    crate::stepinfo::fmt_g(v)
}

fn opt(v: Option<f64>) -> String {
    v.map_or("—".into(), sig)
}

fn md_table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!("| {} |\n|", head.join(" | "));
    for (i, _) in head.iter().enumerate() {
        s.push_str(if i == 0 { ":---|" } else { "---:|" });
    }
    s.push('\n');
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

struct Writer {
    dir: PathBuf,
    md: String,
    files: Vec<String>,
}

impl Writer {
    fn p(&mut self, s: &str) {
        self.md.push_str(s.trim_end());
        self.md.push_str("\n\n");
    }

    fn h(&mut self, level: usize, s: &str) {
        let _ = writeln!(self.md, "{} {s}\n", "#".repeat(level));
    }

    fn figure(&mut self, name: &str, caption: &str, charts: &[Chart]) -> R<()> {
        let rel = format!("figures/{name}.svg");
        plot::save(charts, &self.dir.join(&rel))?;
        let _ = writeln!(self.md, "![{caption}]({rel})\n\n*{caption}*\n");
        self.files.push(rel);
        Ok(())
    }

    fn table(&mut self, name: &str, caption: &str, table: &str, inline: bool) -> R<()> {
        let rel = format!("tables/{name}.md");
        let text = format!("{caption}\n\n{table}");
        plot::write_atomic(&self.dir.join(&rel), text.as_bytes())?;
        if inline {
            let _ = writeln!(self.md, "*{caption}* ([{rel}]({rel}))\n\n{table}");
        } else {
            let _ = writeln!(self.md, "*{caption}*: [{rel}]({rel})\n");
        }
        self.files.push(rel);
        Ok(())
    }
}

/// A model derived once, evaluated at any overrides.
struct Study {
    model: model_dsl::Model,
    d: codegen::Derivation,
}

impl Study {
    fn load(dir: &Path, file: &str) -> R<Study> {
        let path = dir.join(file);
        let model = model_dsl::load(&path).map_err(ReportError::Model)?;
        let d = codegen::derive(&model)?;
        Ok(Study { model, d })
    }

    fn numeric(&self, set: &[(&str, f64)]) -> R<codegen::Numeric> {
        let ov: Vec<(String, f64)> = set.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        let values = self.model.values_with(&ov).map_err(ReportError::Model)?;
        codegen::Numeric::new(&self.d, &values).map_err(|source| ReportError::Numeric {
            file: self.model.file.clone(),
            source,
        })
    }

    fn at(&self, set: &[(&str, f64)]) -> R<(Vec<f64>, Lti)> {
        let num = self.numeric(set)?;
        Ok((
            num.values.clone(),
            Lti::from_parts(&self.model, &self.d, &num),
        ))
    }

    /// The model's value of a parameter (its default; a derived one computed), by name.
    fn param(&self, name: &str) -> R<f64> {
        let i = self
            .model
            .param_index(name)
            .ok_or_else(|| ReportError::NoParam {
                file: self.model.file.clone(),
                name: name.to_string(),
                known: self.model.param_names().join(", "),
            })?;
        Ok(self.model.defaults()[i])
    }

    /// The parameter's value times each `num / den`, in that order (exact for the
    /// model's round values: `1500 * 2 / 3` is 1000, not 1500 * 0.666...).
    fn around(&self, name: &str, factors: &[(f64, f64)]) -> R<Vec<f64>> {
        let base = self.param(name)?;
        Ok(factors.iter().map(|(n, d)| base * n / d).collect())
    }

    /// `name = value unit`, the value as the model file writes it (`ms = 500 kg`).
    fn quote(&self, name: &str) -> R<String> {
        let v = self.param(name)?;
        let unit = self
            .model
            .param_index(name)
            .map(|i| self.model.params[i].unit.clone())
            .unwrap_or_default();
        Ok(format!("{name} = {} {unit}", num(v)).trim_end().to_string())
    }

    /// The distance from the front-most to the rear-most road input at the model's
    /// values (the wheelbase the road delays use), m.
    fn wheelbase(&self) -> f64 {
        road::Placement::of(&self.model, &self.model.defaults())
            .delay
            .iter()
            .copied()
            .fold(0.0, f64::max)
    }

    /// The index of a coordinate, by name.
    fn coord(&self, name: &str) -> R<usize> {
        self.model
            .coord_index(name)
            .ok_or_else(|| ReportError::NoCoord {
                file: self.model.file.clone(),
                name: name.to_string(),
            })
    }

    /// The damped modes at the overrides `set`, rigid-body ones left out.
    fn modes(&self, set: &[(&str, f64)]) -> R<Vec<crate::modes::Mode>> {
        let num = self.numeric(set)?;
        let labels = crate::labels::coord_labels(&self.model, &num.values);
        let modes =
            crate::modes::modes_of(&num.m, &num.k, &num.a, &labels, false).map_err(|source| {
                ReportError::Modes {
                    file: self.model.file.clone(),
                    source,
                }
            })?;
        Ok(modes.into_iter().filter(|m| !m.rigid).collect())
    }

    /// Frequency (Hz) and damping ratio of the mode in which coordinate `coord` holds the
    /// largest share of the kinetic energy (the body mode of `xs`, the wheel hop of `xu`,
    /// the roll mode of `phi`), at the overrides `set`: the one a study means by "the
    /// body frequency", whatever the order of the frequencies (without an anti-roll bar
    /// the half car rolls below its heave frequency). An overdamped mode counts, with
    /// damping ratio 1.
    fn mode_of(&self, set: &[(&str, f64)], coord: &str) -> R<(f64, f64)> {
        let c = self.coord(coord)?;
        self.modes(set)?
            .iter()
            .max_by(|a, b| {
                let e = |m: &crate::modes::Mode| m.energy.get(c).copied().unwrap_or(0.0);
                e(a).total_cmp(&e(b))
            })
            .map(|m| (m.frequency_hz, m.damping_ratio.unwrap_or(f64::NAN)))
            .ok_or_else(|| ReportError::NoMode {
                file: self.model.file.clone(),
                coord: coord.to_string(),
            })
    }

    /// The modes table at the model's values: each mode named by what moves
    /// ([`crate::labels::mode_name`]), its frequency and damping ratio (MATLAB `damp`),
    /// and the coordinates holding most of its kinetic energy.
    fn modes_table(&self) -> R<String> {
        let values = self.model.defaults();
        let rows: Vec<Vec<String>> = self
            .modes(&[])?
            .iter()
            .map(|m| {
                let name = crate::labels::mode_name(
                    &self.model,
                    &values,
                    &m.energy,
                    &m.shape,
                    &m.phase_deg,
                );
                vec![
                    if m.real_pole {
                        format!("{name} (real pole, no oscillation)")
                    } else {
                        name
                    },
                    sig(m.frequency_hz),
                    opt(m.damping_ratio),
                    m.label.clone(),
                ]
            })
            .collect();
        Ok(md_table(
            &[
                "mode",
                "frequency (Hz)",
                "damping ratio",
                "coordinates moving most (kinetic energy)",
            ],
            &rows,
        )
        .replacen("|:---|---:|---:|---:|", "|:---|---:|---:|:---|", 1))
    }

    fn defaults_table(&self) -> String {
        let rows: Vec<Vec<String>> = self
            .model
            .params
            .iter()
            .zip(self.model.defaults())
            .map(|(p, v)| {
                vec![
                    format!("`{}`", p.name),
                    num(v),
                    p.unit.clone(),
                    p.doc.clone(),
                ]
            })
            .collect();
        md_table(&["parameter", "value", "unit", "meaning"], &rows).replacen(
            "|:---|---:|---:|---:|",
            "|:---|---:|:---|:---|",
            1,
        )
    }
}

/// Damped natural frequencies (Hz) and damping ratios of the oscillatory modes,
/// ascending (`|lambda|/2 pi`, `-Re/|lambda|`, as MATLAB `damp`).
pub fn frequencies(lti: &Lti) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = lti
        .eigenvalues()
        .into_iter()
        .filter(|e| e.1 > 1e-9)
        .map(|(re, im)| {
            let w = re.hypot(im);
            (w / std::f64::consts::TAU, -re / w)
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

fn idx(lti: &Lti, names: &[&str]) -> R<Vec<usize>> {
    names
        .iter()
        .map(|n| lti.output_index(n).map_err(ReportError::from))
        .collect()
}

fn combined(lti: &Lti, inputs: &[&str]) -> R<Lti> {
    let ins: Vec<(usize, f64)> = inputs
        .iter()
        .map(|n| lti.input_index(n).map(|i| (i, 1.0)))
        .collect::<Result<_, _>>()?;
    lti.combine_inputs(&ins, &inputs.join("+"))
        .map_err(ReportError::from)
}

/// The step-metrics table of a model: one row per (step case, output), each case a set of
/// road inputs stepped together by [`STEP`].
fn step_table(l: &Lti, cases: &[(&str, &[&str])], outputs: &[&str]) -> R<String> {
    let mut runs = Vec::new();
    for (what, ins) in cases {
        for n in outputs {
            let unit = l.output_units[l.output_index(n)?].clone();
            runs.push((
                what.to_string(),
                n.to_string(),
                unit,
                info(l, ins, STEP, n)?,
            ));
        }
    }
    let largest = largest_finals(runs.iter().map(|(_, _, u, s)| (u.as_str(), s)));
    let rows = runs
        .iter()
        .map(|(what, n, unit, s)| {
            vec![
                what.clone(),
                format!("`{n}` ({unit})"),
                opt(s.rise_time),
                opt(s.settling_time),
                overshoot(s, unit, &largest),
                sig(s.peak),
                sig(s.peak_time),
                sig(s.steady_state),
            ]
        })
        .collect::<Vec<_>>();
    Ok(md_table(
        &[
            "step under",
            "output",
            "rise (s)",
            "settling (s)",
            "overshoot (%)",
            "peak",
            "peak time (s)",
            "final",
        ],
        &rows,
    ))
}

/// The note on a step table's dashes.
fn dashes() -> String {
    format!(
        "—: undefined (a final value of 0), or an overshoot left out because the final value is near zero (below {} % of the largest final value of its unit in the table)",
        num(100.0 * NEAR_ZERO_FINAL)
    )
}

/// Below this fraction of the largest final value of the same unit in a table, a final
/// value counts as near zero and its overshoot is not shown: a percentage of a
/// near-zero final value (a wheel that ends 3 mm up after a 0.1 m step under another
/// wheel) is large and means nothing.
const NEAR_ZERO_FINAL: f64 = 0.05;

/// The largest `|final|` of each unit among step metrics.
fn largest_finals<'a>(runs: impl Iterator<Item = (&'a str, &'a StepInfo)>) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> = Vec::new();
    for (u, s) in runs {
        let f = s.steady_state.abs();
        match v.iter_mut().find(|(x, _)| x == u) {
            Some(e) => e.1 = e.1.max(f),
            None => v.push((u.to_string(), f)),
        }
    }
    v
}

/// The overshoot cell: `—` when undefined or when the final value is near zero
/// ([`NEAR_ZERO_FINAL`]).
fn overshoot(s: &StepInfo, unit: &str, largest: &[(String, f64)]) -> String {
    let top = largest.iter().find(|(u, _)| u == unit).map_or(0.0, |e| e.1);
    if s.steady_state.abs() < NEAR_ZERO_FINAL * top {
        "—".into()
    } else {
        opt(s.overshoot)
    }
}

fn info(lti: &Lti, inputs: &[&str], amp: f64, out: &str) -> R<StepInfo> {
    let c = combined(lti, inputs)?;
    let o = c.output_index(out)?;
    stepinfo::stepinfo(
        &c,
        0,
        o,
        &StepOptions {
            amplitude: amp,
            ..StepOptions::default()
        },
    )
    .map_err(ReportError::from)
}

fn step_resp(
    lti: &Lti,
    inputs: &[&str],
    amp: f64,
    outs: &[&str],
    duration: f64,
    dt: f64,
) -> R<Response> {
    let c = combined(lti, inputs)?;
    let o = idx(&c, outs)?;
    sim::step_response(
        &c,
        0,
        amp,
        &o,
        &Grid {
            dt,
            duration,
            method: Method::Zoh,
        },
    )
    .map_err(ReportError::from)
}

#[allow(clippy::too_many_arguments)]
fn road_resp(
    st: &Study,
    values: &[f64],
    lti: &Lti,
    spec: &str,
    speed: f64,
    duration: f64,
    tracks: Tracks,
    outs: &[&str],
    o: &ReportOptions,
) -> R<(Response, Response)> {
    let r = road::parse(spec)?;
    let run = RoadRun {
        grid: Grid {
            dt: o.dt,
            duration,
            method: Method::Zoh,
        },
        speed,
        seed: o.seed,
        tracks,
    };
    let oi = idx(lti, outs)?;
    let resp = sim::simulate_road(&st.model, values, lti, &r, &oi, &run)?;
    let h = sim::road_heights(&st.model, values, &r, &run)?;
    Ok((resp, h))
}

/// Below this, a peak or r.m.s. value (m, rad, m/s^2, N) is the rounding of an exact
/// zero (e.g. roll on a symmetric road) and is reported as 0.
const ROUNDING: f64 = 1e-10;

fn snap(v: f64) -> f64 {
    if v.abs() < ROUNDING {
        0.0
    } else {
        v
    }
}

fn peak(r: &Response, n: &str) -> f64 {
    snap(r.peak(n).unwrap_or(f64::NAN))
}

fn rms(r: &Response, n: &str) -> f64 {
    snap(r.rms(n).unwrap_or(f64::NAN))
}

/// A response's column by output name (empty when the run has no such output).
fn col<'a>(r: &'a Response, n: &str) -> &'a [f64] {
    r.column(n).unwrap_or(&[])
}

/// A metric's column head in the report's words (`settling (s)`, `peak (rad)`).
fn metric_head(m: Metric, output_unit: &str) -> String {
    let word = match m {
        Metric::RiseTime => "rise",
        Metric::SettlingTime => "settling",
        Metric::SettlingTimePeakError => "settling, 2 % of peak error",
        Metric::Overshoot => "overshoot",
        Metric::Undershoot => "undershoot",
        Metric::Peak => "peak",
        Metric::PeakTime => "peak time",
        Metric::SteadyState => "final",
        Metric::SettlingMin => "settling min",
        Metric::SettlingMax => "settling max",
    };
    let unit = m.unit(output_unit);
    if unit.is_empty() {
        word.to_string()
    } else {
        format!("{word} ({unit})")
    }
}

/// A sweep as a table in the report's number format: the swept values as a model file
/// writes them, the metrics to 4 significant digits, the reason of a combination
/// without metrics in a last column.
fn sweep_table(res: &sweep::SweepResult) -> String {
    let mut head: Vec<String> = res
        .params
        .iter()
        .zip(&res.param_units)
        .map(|(p, u)| {
            if u.is_empty() {
                p.clone()
            } else {
                format!("{p} ({u})")
            }
        })
        .collect();
    head.extend(
        res.metrics
            .iter()
            .map(|m| metric_head(*m, &res.output_unit)),
    );
    let errs = res.rows.iter().any(|r| r.error.is_some());
    if errs {
        head.push("note".into());
    }
    let rows: Vec<Vec<String>> = res
        .rows
        .iter()
        .map(|r| {
            let mut c: Vec<String> = r.values.iter().map(|v| num(*v)).collect();
            c.extend(r.metrics.iter().map(|m| opt(*m)));
            if errs {
                c.push(r.error.clone().unwrap_or_default().replace('|', "/"));
            }
            c
        })
        .collect();
    let h: Vec<&str> = head.iter().map(String::as_str).collect();
    md_table(&h, &rows)
}

/// A sweep's metric at the combination with the given parameter values (`NaN` when the
/// sweep has no such combination or the metric is undefined there).
fn cell(res: &sweep::SweepResult, at: &[(&str, f64)], m: Metric) -> f64 {
    let Some(j) = res.metrics.iter().position(|x| *x == m) else {
        return f64::NAN;
    };
    res.rows
        .iter()
        .find(|r| {
            at.iter().all(|(name, v)| {
                res.params
                    .iter()
                    .position(|p| p == name)
                    .is_some_and(|i| r.values[i] == *v)
            })
        })
        .and_then(|r| r.metrics[j])
        .unwrap_or(f64::NAN)
}

fn chart_of(title: &str, ylabel: &str, r: &Response, names: &[&str]) -> Chart {
    let mut c = Chart::new(title, "t (s)", ylabel);
    for n in names {
        if let Some(y) = r.column(n) {
            c = c.line(n, &r.t, y);
        }
    }
    c
}

fn road_chart(title: &str, h: &Response) -> Chart {
    let mut c = Chart::new(title, "t (s)", "road height (m)");
    for (n, y) in h.names.iter().zip(&h.y) {
        c = c.line(n, &h.t, y);
    }
    c
}

/// A run from rest at t = 0 to `dur`, the window of its r.m.s. values: `0-20`.
fn window(dur: f64) -> String {
    format!("0-{}", num(dur))
}

/// Parameter values as the model file writes them, comma-separated.
fn params(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
}

fn list(v: &[f64]) -> String {
    v.iter().map(|x| sig(*x)).collect::<Vec<_>>().join(", ")
}

/// The file that marks a folder as a report and lists, one a line, the files the report
/// wrote there (relative paths; lines starting with `#` are comments). A rerun deletes
/// the files of that list and no other.
pub const MARKER: &str = ".sprung-report";

/// The title of `index.md`.
const TITLE: &str = "Vibration of vehicle suspension models: the thesis study on corrected models";

/// What is at the output path before a run.
enum Target {
    /// Nothing: the folder is created.
    New,
    /// A folder: empty, a previous report (its listed files), or anything else (only
    /// with [`ReportOptions::force`]). `legacy`: a report written before reports had a
    /// marker (only `index.md` with the report's title, `tables/`, `figures/`), whose
    /// files this report may overwrite.
    Folder { previous: Vec<String>, legacy: bool },
}

/// Whether a folder without a marker is a report of an earlier version: nothing but
/// `index.md` (starting with the report's title), `tables/` and `figures/`.
fn legacy_report(out: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(out) else {
        return false;
    };
    let mut has_index = false;
    for e in entries {
        let Ok(e) = e else { return false };
        match e.file_name().to_str() {
            Some("index.md") => has_index = true,
            Some("tables" | "figures") if e.path().is_dir() => {}
            _ => return false,
        }
    }
    has_index
        && std::fs::read_to_string(out.join("index.md"))
            .is_ok_and(|t| t.starts_with(&format!("# {TITLE}\n")))
}

/// Whether a path read from a marker is one a report writes (`index.md`,
/// `tables/NAME.md`, `figures/NAME.svg`): anything else in a marker is ignored, never
/// deleted.
fn report_path(p: &str) -> bool {
    let plain = |name: &str| {
        !name.is_empty()
            && !name.starts_with('.')
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    };
    if p == "index.md" {
        return true;
    }
    match p.split_once('/') {
        Some(("tables", n)) => plain(n) && n.ends_with(".md"),
        Some(("figures", n)) => plain(n) && n.ends_with(".svg"),
        _ => false,
    }
}

fn marker_text(files: &[String]) -> String {
    let mut s = String::from(
        "# sprung report: the files below were written by `sprung report`; a rerun deletes\n\
         # these and no other file of this folder.\n",
    );
    for f in files {
        s.push_str(f);
        s.push('\n');
    }
    s
}

/// Looks at the output path: refuses a file, and a non-empty folder that is not a
/// previous report unless `force`.
fn inspect(out: &Path, force: bool) -> R<Target> {
    let cannot = io(out, "read");
    match std::fs::symlink_metadata(out) {
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Target::New),
        Err(e) => return Err(io(out, "read")(e)),
    }
    // A link to a folder is that folder; a dangling link is in the way like a file.
    let meta = std::fs::metadata(out).map_err(cannot)?;
    if !meta.is_dir() {
        return Err(ReportError::NotAFolder(out.to_path_buf()));
    }
    let marker = out.join(MARKER);
    if marker.is_file() {
        let text = std::fs::read_to_string(&marker).map_err(io(&marker, "read"))?;
        let previous = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(str::to_string)
            .collect();
        return Ok(Target::Folder {
            previous,
            legacy: false,
        });
    }
    if legacy_report(out) {
        return Ok(Target::Folder {
            previous: Vec::new(),
            legacy: true,
        });
    }
    let mut entries = std::fs::read_dir(out).map_err(io(out, "read"))?;
    if entries.next().is_some() && !force {
        return Err(ReportError::NotAReport(out.to_path_buf()));
    }
    Ok(Target::Folder {
        previous: Vec::new(),
        legacy: false,
    })
}

/// Moves the files of a finished report from `tmp` into the existing folder `out`:
/// refuses to overwrite a file that the previous report (`previous`, or any report file
/// of a `legacy` report) did not write, deletes the previous report's files that this
/// one does not write again, and lists the new ones in [`MARKER`].
fn install(tmp: &Path, out: &Path, files: &[String], previous: &[String], legacy: bool) -> R<()> {
    let ours = |f: &String| (legacy || previous.contains(f)) && report_path(f);
    let taken: Vec<&String> = files
        .iter()
        .filter(|f| !ours(f) && std::fs::symlink_metadata(out.join(f)).is_ok())
        .collect();
    if !taken.is_empty() {
        let mut names: Vec<String> = taken.iter().take(5).map(|f| format!("`{f}`")).collect();
        if taken.len() > 5 {
            names.push(format!("and {} more", taken.len() - 5));
        }
        return Err(ReportError::Taken {
            out: out.to_path_buf(),
            names: names.join(", "),
            one: taken.len() == 1,
        });
    }
    let werr = |p: &Path, e: std::io::Error| io(p, "write")(e);
    // First list everything that may be ours once this run is done, so that an
    // interrupted run leaves a marker that covers it.
    let mut union: Vec<String> = previous
        .iter()
        .filter(|f| report_path(f))
        .cloned()
        .collect();
    for f in files {
        if !union.contains(f) {
            union.push(f.clone());
        }
    }
    let marker = out.join(MARKER);
    plot::write_atomic(&marker, marker_text(&union).as_bytes())?;
    for f in previous
        .iter()
        .filter(|f| report_path(f) && !files.contains(f))
    {
        let p = out.join(f);
        if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
            std::fs::remove_file(&p).map_err(io(&p, "delete"))?;
        }
    }
    for f in files {
        let to = out.join(f);
        if let Some(dir) = to.parent() {
            std::fs::create_dir_all(dir).map_err(|e| werr(dir, e))?;
        }
        let from = tmp.join(f);
        // Across file systems (the folder is a link elsewhere) a rename cannot work.
        std::fs::rename(&from, &to)
            .or_else(|_| std::fs::copy(&from, &to).map(|_| ()))
            .map_err(|e| werr(&to, e))?;
    }
    plot::write_atomic(&marker, marker_text(files).as_bytes()).map_err(ReportError::from)
}

/// Runs the study and writes the folder.
///
/// The report is built in a temporary sibling folder first, so that a failing run (a bad
/// model, an I/O error) leaves the output folder as it was. A new folder is then renamed
/// into place; into an existing one (empty, a previous report, or with
/// [`ReportOptions::force`] any folder) the files are moved one by one, after the files
/// of the previous report that this one does not write again are deleted. Only files
/// listed in the previous [`MARKER`] are ever deleted or overwritten.
///
/// # Errors
/// A missing or invalid model, an I/O error, an output path that is a file, a non-empty
/// folder that is not a report (without `force`), a file in the way that the report did
/// not write; the output folder is then left as it was.
pub fn run(o: &ReportOptions) -> Result<ReportSummary, ReportError> {
    if !(o.dt > 0.0 && o.dt <= 0.01) {
        return Err(ReportError::Dt(o.dt));
    }
    let out = &o.out;
    let target = inspect(out, o.force)?;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    std::fs::create_dir_all(&parent).map_err(io(&parent, "create"))?;
    let name = out
        .file_name()
        .and_then(|f| f.to_str())
        .unwrap_or("report")
        .to_string();
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    for sub in ["figures", "tables"] {
        std::fs::create_dir_all(tmp.join(sub)).map_err(io(&tmp, "create"))?;
    }
    let mut w = Writer {
        dir: tmp.clone(),
        md: String::new(),
        files: Vec::new(),
    };
    let res = build(&mut w, o).and_then(|claims| {
        plot::write_atomic(&tmp.join("index.md"), w.md.as_bytes())?;
        w.files.insert(0, "index.md".into());
        Ok(claims)
    });
    let claims = match res {
        Ok(c) => c,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    let installed = match target {
        Target::New => plot::write_atomic(&tmp.join(MARKER), marker_text(&w.files).as_bytes())
            .map_err(ReportError::from)
            .and_then(|()| std::fs::rename(&tmp, out).map_err(io(out, "write"))),
        Target::Folder { previous, legacy } => install(&tmp, out, &w.files, &previous, legacy),
    };
    let _ = std::fs::remove_dir_all(&tmp);
    installed?;
    Ok(ReportSummary {
        files: w.files,
        claims,
    })
}

const STEP: f64 = 0.1;
/// Speed (m/s) and duration (s) of the runs on random roads; their r.m.s. values are
/// taken over the whole run, from rest at t = 0 to its end.
const V_RANDOM: f64 = 20.0;
const T_RANDOM: f64 = 20.0;
const G: f64 = 9.81;
/// Design speed of the IRC:99 speed breaker, km/h, and in m/s.
const IRC_KMH: f64 = 25.0;
const V_IRC: f64 = IRC_KMH / 3.6;
/// The speeds of the studies of a bump at several speeds, km/h.
const BUMP_KMH: [f64; 4] = [10.0, 25.0, 40.0, 60.0];
/// Length of the IRC:99 speed breaker (`irc`), m.
const IRC_LENGTH: f64 = 3.7;

fn build(w: &mut Writer, o: &ReportOptions) -> R<Vec<Claim>> {
    let qcm = Study::load(&o.models, "qcm.sprung")?;
    let qtd = Study::load(&o.models, "qcm-tyre-damping.sprung")?;
    let bcm = Study::load(&o.models, "bcm.sprung")?;
    let hcm = Study::load(&o.models, "hcm.sprung")?;
    let fcm = Study::load(&o.models, "fcm.sprung")?;
    let qnl = Study::load(&o.models, "qcm-nonlinear.sprung")?;
    let fnl = Study::load(&o.models, "fcm-nonlinear.sprung")?;
    let mut claims = Vec::new();
    w.h(1, TITLE);
    w.p(&format!(
        "Generated by `sprung report` from the model files in `{}`: every number and figure \
         below is computed in this run from the exact Lagrange derivation of each model \
         (never from the thesis's printed matrices, which have misprints). Conventions: \
         ISO 8855 axes (z up), displacements from static equilibrium, road steps of {STEP} m \
         at t = 0 from rest, metrics as MATLAB `stepinfo` defines them (rise 10-90 %, \
         settling within 2 % of the final value, overshoot in % of the final value, peak = \
         max |y|), simulations by the exact zero-order-hold discretisation at dt = {} s, \
         vehicle speed 10 m/s unless stated, the IRC:99 speed breaker (circular, {IRC_LENGTH} m long, \
         0.1 m high) at its design speed {IRC_KMH} km/h, ISO 8608 roads at the class mean PSD with \
         seed {}. Rear wheels see the road of the front wheels delayed by wheelbase / speed. \
         Every r.m.s. value is taken over the whole run, from rest at t = 0 to its end (the \
         run is stated with each table: {T_RANDOM} s on the random roads, so their r.m.s. \
         values include the start from rest). \
         Peaks and r.m.s. values below {ROUNDING:e} (the rounding of exact zeros, e.g. roll on a \
         symmetric road) are shown as 0. Numbers: parameter values (and the values swept) \
         as a model file writes them, every computed figure to 4 significant digits, \
         headers in words with the unit in parentheses.",
        o.models.display(),
        o.dt,
        o.seed
    ));
    w.p(
        "Every tyre is a point contact, in sections 1-4 as in the thesis and in section 6: \
         the road is felt at one point under the wheel, not averaged over the contact \
         patch, so obstacles not much longer than a contact patch (the cleats, the \
         pothole) excite the wheel more sharply than they would excite a real tyre; the \
         responses to them are upper bounds.",
    );
    w.p(
        "Sections: [1 Quarter car](#1-quarter-car) · [2 Bicycle model](#2-bicycle-model) · \
         [3 Roll half car](#3-roll-half-car) · [4 Full car](#4-full-car) · \
         [5 The thesis's claims against the numbers](#5-the-thesiss-claims-against-the-numbers) · \
         [6 Beyond the linear model](#6-beyond-the-linear-model)",
    );
    quarter(w, o, &qcm, &qtd, &fcm, &mut claims)?;
    bicycle(w, o, &bcm, &mut claims)?;
    half(w, o, &hcm, &mut claims)?;
    full(w, o, &fcm, &mut claims)?;
    inputs_across(w, &fcm, &[&bcm, &hcm])?;
    w.h(2, "5 The thesis's claims against the numbers");
    w.p(
        "The thesis's chapter 5 (results) is not available; the claims tested are its \
         general statements in chapters 1-4 and the common qualitative rules of ride \
         analysis that its study sets out to show. Each verdict is decided in this run by \
         comparing the figures quoted.",
    );
    let rows: Vec<Vec<String>> = claims
        .iter()
        .enumerate()
        .map(|(i, c)| {
            vec![
                format!("C{}", i + 1),
                c.claim.clone(),
                c.source.clone(),
                c.evidence.clone(),
                c.verdict.word().to_string(),
            ]
        })
        .collect();
    let t = md_table(
        &["#", "claim", "source", "evidence (this run)", "verdict"],
        &rows,
    )
    .replacen(
        "|:---|---:|---:|---:|---:|",
        "|:---|:---|:---|:---|:---|",
        1,
    );
    w.table("claims", "Claims and verdicts", &t, true)?;
    let n = |v: Verdict| claims.iter().filter(|c| c.verdict == v).count();
    w.p(&format!(
        "In all: {} confirmed, {} qualified, {} contradicted.",
        n(Verdict::Confirmed),
        n(Verdict::Qualified),
        n(Verdict::Contradicted)
    ));
    beyond(w, o, &qnl, &fnl)?;
    Ok(claims)
}

/// Which nonlinear elements a run keeps: the linearisation keeps none, each step adds
/// one kind, the last keeps all.
#[derive(Clone, Copy)]
enum Keep {
    Linear,
    Dampers,
    Stops,
    All,
}

impl Keep {
    const LADDER: [Keep; 4] = [Keep::Linear, Keep::Dampers, Keep::Stops, Keep::All];

    fn keeps(self, law: &codegen::numeric::Law) -> bool {
        use codegen::numeric::Law;
        let damper = matches!(law, Law::Bilinear { .. } | Law::Table { .. });
        let stop = matches!(law, Law::Stop { .. });
        match self {
            Keep::Linear => false,
            Keep::Dampers => damper,
            Keep::Stops => damper || stop,
            Keep::All => true,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Keep::Linear => "linearised (tyre glued, stops open, mean damping)",
            Keep::Dampers => "+ asymmetric dampers",
            Keep::Stops => "+ bump and rebound stops",
            Keep::All => "+ tyre lift-off (the nonlinear model)",
        }
    }
}

/// The model with the nonlinear elements that `keep` keeps (the others at their
/// linearisation, which the linear part holds already).
fn plant(st: &Study, keep: Keep) -> R<(Vec<f64>, Lti, crate::nonlinear::Plant)> {
    let mut num = st.numeric(&[])?;
    num.nl.retain(|e| keep.keeps(&e.law));
    let lti = Lti::from_parts(&st.model, &st.d, &num);
    let ev = codegen::Evaluated {
        model: st.model.clone(),
        derivation: st.d.clone(),
        numeric: num,
    };
    let p = crate::nonlinear::Plant::from_evaluated(&ev, &lti)?;
    Ok((ev.numeric.values, lti, p))
}

/// The figures of one nonlinear run.
struct NlRun {
    r: Response,
    s: crate::nonlinear::Summary,
}

impl NlRun {
    /// Total time element `name` is active (tyre: in the air; stop: engaged), s.
    fn active(&self, name: &str) -> f64 {
        self.s
            .elements
            .iter()
            .find(|e| e.name == name)
            .map_or(0.0, |e| e.active_s)
    }

    /// Largest `|force|` of element `name`, N (0 when the run does not have it).
    fn peak_force(&self, name: &str) -> f64 {
        self.s
            .elements
            .iter()
            .find(|e| e.name == name)
            .map_or(0.0, |e| snap(e.peak_force))
    }

    /// The smallest sample of a column; a force that rounds to zero in the air (static
    /// load plus deviation, cancelling to the last bits) is 0.
    fn min(&self, col: &str) -> f64 {
        let m = self.r.column(col).map_or(f64::NAN, |c| {
            c.iter().copied().fold(f64::INFINITY, f64::min)
        });
        if m.abs() < 1e-6 {
            0.0
        } else {
            m
        }
    }

    fn max(&self, col: &str) -> f64 {
        self.r.column(col).map_or(f64::NAN, |c| {
            c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        })
    }

    /// Time a sampled column spends below zero, s (the linear model's "lift-off", which
    /// it cannot act on).
    fn below_zero(&self, col: &str) -> f64 {
        let dt = self.r.t.get(1).copied().unwrap_or(0.0) - self.r.t.first().copied().unwrap_or(0.0);
        self.r
            .column(col)
            .map_or(0.0, |c| c.iter().filter(|&&v| v < 0.0).count() as f64 * dt)
    }
}

fn nl_road(
    st: &Study,
    keep: Keep,
    spec: &str,
    speed: f64,
    duration: f64,
    outs: &[&str],
    o: &ReportOptions,
) -> R<NlRun> {
    let (values, lti, p) = plant(st, keep)?;
    let r = road::parse(spec)?;
    let run = RoadRun {
        grid: Grid {
            dt: o.dt,
            duration,
            method: Method::Zoh,
        },
        speed,
        seed: o.seed,
        tracks: Tracks::Identical,
    };
    let oi = idx(&lti, outs)?;
    let res = crate::nonlinear::simulate_road(
        &st.model,
        &values,
        &p,
        &r,
        &oi,
        &run,
        crate::nonlinear::NlMethod::default(),
    )?;
    Ok(NlRun {
        r: res.response,
        s: res.summary,
    })
}

/// A glued (linear) tyre's "time in the air": how long its contact force is negative.
fn glued(below: f64) -> String {
    if below == 0.0 {
        "glued".into()
    } else {
        format!("glued, F < 0 for {}", ms(below))
    }
}

fn ms(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        sig(1e3 * v)
    }
}

/// Section 6: the nonlinear quarter and full car against their linearisations.
fn beyond(w: &mut Writer, o: &ReportOptions, q: &Study, f: &Study) -> R<()> {
    w.h(2, "6 Beyond the linear model");
    let nq = q.numeric(&[])?;
    let f0 = nq
        .nl
        .iter()
        .find_map(|e| match e.law {
            codegen::numeric::Law::LiftOff { ft0, .. } => Some(ft0),
            _ => None,
        })
        .unwrap_or(f64::NAN);
    w.p(&format!(
        "Models `{}` and `{}`: the quarter and full car with what a real corner has: \
         asymmetric dampers ({}, {}; the linearisation takes the mean), a bump stop after \
         {} of compression ({}) and a rebound stop after {} of extension ({}), and tyres \
         that leave the road when the contact force would become negative. The static \
         tyre load comes from the linear model's equilibrium under gravity ({} N on the \
         quarter car). Each case runs four times: the linearisation (what sections 1-4 \
         compute: tyre glued to the road, stops open, mean damping), then with the \
         asymmetric dampers, then with the stops, then with lift-off too. Simulations: \
         adaptive Dormand-Prince 5(4) with every contact, stop and damper-branch change \
         located (rtol {:e}), the road evaluated at every stage, samples every {} s.",
        q.model.name,
        f.model.name,
        q.quote("c_comp")?,
        q.quote("c_reb")?,
        q.quote("gap_bump")?,
        q.quote("k_bump")?,
        q.quote("gap_reb")?,
        q.quote("k_rebstop")?,
        sig(f0),
        crate::nonlinear::DEFAULT_RTOL,
        o.dt
    ));

    // 6.1 The quarter car on a step up and a drop.
    w.h(3, "6.1 Quarter car: a step up and a drop");
    let outs = [
        "body_acc",
        "travel",
        "tyre_load",
        "bump_force",
        "rebound_force",
    ];
    let mut rows = Vec::new();
    let mut drop_runs = Vec::new();
    let mut figures = Vec::new();
    for (case, h) in [("step up", STEP), ("drop", -STEP)] {
        let spec = format!("step:{h}");
        for keep in Keep::LADDER {
            let r = nl_road(q, keep, &spec, 10.0, 1.5, &outs, o)?;
            let air = match keep {
                Keep::All => ms(r.active("tyre")),
                _ => glued(r.below_zero("tyre_load")),
            };
            rows.push(vec![
                format!("{STEP} m {case}"),
                keep.label().to_string(),
                sig(peak(&r.r, "body_acc")),
                format!(
                    "{} / {}",
                    sig(1e3 * r.min("travel")),
                    sig(1e3 * r.max("travel"))
                ),
                sig(r.min("tyre_load")),
                air,
                sig(r.peak_force("bump")),
                sig(r.peak_force("rebound")),
            ]);
            if h < 0.0 && matches!(keep, Keep::Linear | Keep::All) {
                drop_runs.push(r);
            }
        }
    }
    w.table(
        "nl_qcm_steps",
        "Nonlinear quarter car: the linear answer and what each nonlinearity changes (travel: extension positive; time in the air from the located lift-off and landing; a glued tyre cannot leave the road, and its contact force may go negative)",
        &md_table(
            &[
                "case",
                "model",
                "peak body acc. (m/s^2)",
                "travel min / max (mm)",
                "min contact force (N)",
                "time in the air (ms)",
                "peak bump-stop force (N)",
                "peak rebound-stop force (N)",
            ],
            &rows,
        ),
        true,
    )?;
    if let [lin, nl] = drop_runs.as_slice() {
        let mut both = lin.r.clone();
        both.names = vec![
            "body_acc (linear)".into(),
            "travel (linear)".into(),
            "tyre_load (linear)".into(),
            "bump_force (linear)".into(),
            "rebound_force (linear)".into(),
        ];
        for (n, y) in nl.r.names.iter().zip(&nl.r.y) {
            both.names.push(format!("{n} (nonlinear)"));
            both.y.push(y.clone());
            both.units.push(String::new());
        }
        figures.push(chart_of(
            &format!("{}: {STEP} m drop, contact force", q.model.name),
            "contact force (N)",
            &both,
            &["tyre_load (linear)", "tyre_load (nonlinear)"],
        ));
        figures.push(chart_of(
            &format!("{}: {STEP} m drop, body acceleration", q.model.name),
            "body acceleration (m/s^2)",
            &both,
            &["body_acc (linear)", "body_acc (nonlinear)"],
        ));
        let peak_lin = peak(&lin.r, "body_acc");
        let peak_nl = peak(&nl.r, "body_acc");
        w.figure(
            "nl_qcm_drop",
            &format!("Nonlinear quarter car, {STEP} m drop: contact force and body acceleration, linearised and nonlinear"),
            &figures,
        )?;
        w.p(&format!(
            "On the drop the linearised tyre pulls the wheel down with a contact force as low as {} N, which no tyre can: the nonlinear wheel leaves the road for {} ms, its rebound stop takes up to {} N, and the peak body acceleration is {} m/s^2 against the linear {} m/s^2 ({:+.0} %). The linear answer is wrong wherever the contact force it computes is negative, and by the stops' force wherever the travel it computes passes a gap.",
            sig(lin.min("tyre_load")),
            ms(nl.active("tyre")),
            sig(nl.peak_force("rebound")),
            sig(peak_nl),
            sig(peak_lin),
            100.0 * (peak_nl - peak_lin) / peak_lin
        ));
    }

    // 6.2 The full car over a bump and a pothole.
    w.h(3, "6.2 Full car: a bump and a pothole at speed");
    let corners = ["fl", "fr", "rl", "rr"];
    let mut outs: Vec<String> = vec!["body_acc".into(), "roll_acc".into(), "pitch_acc".into()];
    outs.extend(corners.iter().map(|c| format!("tyre_load_{c}")));
    let outs_ref: Vec<&str> = outs.iter().map(String::as_str).collect();
    // A half-sine bump and a pothole of the same height (depth) and length, at speed.
    let (h, len, speed) = (0.08, 0.5, 20.0);
    let (h_s, l_s) = (num(h), num(len));
    let cases = [
        (
            format!("half-sine bump {h_s} m x {l_s} m, both tracks"),
            format!("halfsine:h={h_s},l={l_s}"),
        ),
        (
            "the same bump, left track only".to_string(),
            format!("halfsine:h={h_s},l={l_s},track=left"),
        ),
        (
            format!("pothole {h_s} m deep x {l_s} m, both tracks"),
            format!("pothole:d={h_s},l={l_s}"),
        ),
    ];
    let mut rows = Vec::new();
    let mut pothole = Vec::new();
    for (case, spec) in &cases {
        for keep in [Keep::Linear, Keep::All] {
            let r = nl_road(f, keep, spec, speed, 1.5, &outs_ref, o)?;
            let air: Vec<String> = corners
                .iter()
                .map(|c| match keep {
                    Keep::All => ms(r.active(&format!("tyre_{c}"))),
                    _ => format!("({})", ms(r.below_zero(&format!("tyre_load_{c}")))),
                })
                .collect();
            let stop = corners
                .iter()
                .map(|c| r.peak_force(&format!("bump_{c}")))
                .fold(0.0, f64::max);
            rows.push(vec![
                case.to_string(),
                keep.label().to_string(),
                sig(peak(&r.r, "body_acc")),
                sig(peak(&r.r, "roll_acc")),
                sig(peak(&r.r, "pitch_acc")),
                air.join(" / "),
                sig(stop),
            ]);
            if spec.starts_with("pothole") {
                pothole.push(r);
            }
        }
    }
    w.table(
        "nl_fcm_roads",
        &format!("Nonlinear full car at {} m/s: linearised against nonlinear (time in the air per wheel FL / FR / RL / RR; for the glued linear tyres, in parentheses, how long their contact force is negative)", num(speed)),
        &md_table(
            &[
                "road",
                "model",
                "peak body acc. (m/s^2)",
                "peak roll acc. (rad/s^2)",
                "peak pitch acc. (rad/s^2)",
                "time in the air (ms)",
                "peak bump-stop force (N)",
            ],
            &rows,
        ),
        true,
    )?;
    if let [.., lin, nl] = pothole.as_slice() {
        w.p(&format!(
            "In the pothole the linear wheels follow the road down and their contact force stays negative for up to {} ms; the real wheels leave the road at its edge and are in the air for {} ms, while the pothole passes under them in {} ms: they jump it, and the body feels {} m/s^2 instead of {} m/s^2.",
            ms(corners.iter().map(|c| lin.below_zero(&format!("tyre_load_{c}"))).fold(0.0, f64::max)),
            ms(corners.iter().map(|c| nl.active(&format!("tyre_{c}"))).fold(0.0, f64::max)),
            ms(len / speed),
            sig(peak(&nl.r, "body_acc")),
            sig(peak(&lin.r, "body_acc")),
        ));
    }
    w.p(
        "A tyre is a point contact here, as in sections 1-4: the bump is felt at one point \
         of the tread, not filtered over the contact patch, so short obstacles are sharper \
         than a real tyre feels them.",
    );
    Ok(())
}

#[allow(clippy::too_many_lines)]
fn quarter(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    qtd: &Study,
    fcm: &Study,
    claims: &mut Vec<Claim>,
) -> R<()> {
    w.h(2, "1 Quarter car");
    w.p(
        "Model `qcm` (thesis section 3.1): sprung mass `ms` on the suspension spring `ks` and \
         damper `cs`, unsprung mass `mu` on the tyre `kt`. Coordinates `xs` (body) and `xu` \
         (wheel), input `y` (road). Parameters at the study's base values:",
    );
    w.p(&st.defaults_table());
    // The quarter car stands for a corner of the full car.
    let (quarter_of, ms0) = (fcm.param("m")? / 4.0, st.param("ms")?);
    if (ms0 - quarter_of).abs() > 1e-9 * ms0.abs() {
        w.p(&format!(
            "`{}` is described as a quarter of the body, but a quarter of the full car's \
             body (`{}`, {}) is {} kg: the quarter car is a {} corner than the full \
             car's (section 4.4 compares the other models' inputs).",
            st.quote("ms")?,
            fcm.model.name,
            fcm.quote("m")?,
            num(quarter_of),
            if ms0 > quarter_of {
                "heavier"
            } else {
                "lighter"
            }
        ));
    }
    let (_, l) = st.at(&[])?;
    let t = st.modes_table()?;
    w.table(
        "qcm_modes",
        "Quarter car: modes (frequencies and damping ratios as MATLAB `damp` defines them)",
        &t,
        true,
    )?;

    // 1.1 Step response.
    w.h(3, "1.1 Step response");
    let outs = ["xs", "xu", "travel", "tyre_defl", "body_acc", "tyre_force"];
    let r = step_resp(&l, &["y"], STEP, &outs, 3.0, o.dt)?;
    w.figure(
        "qcm_step",
        &format!("Quarter car, {STEP} m road step: sprung and unsprung mass, suspension travel and tyre deflection, body acceleration"),
        &[
            chart_of(&format!("qcm: {STEP} m road step"), "displacement (m)", &r, &["xs", "xu"]),
            chart_of("qcm: deflections", "deflection (m)", &r, &["travel", "tyre_defl"]),
            chart_of("qcm: body acceleration", "body_acc (m/s^2)", &r, &["body_acc"]),
        ],
    )?;
    let mut runs = Vec::new();
    for n in outs {
        let unit = l.output_units[l.output_index(n)?].clone();
        runs.push((n, unit, info(&l, &["y"], STEP, n)?));
    }
    let largest = largest_finals(runs.iter().map(|(_, u, s)| (u.as_str(), s)));
    let mut rows = Vec::new();
    for (n, unit, s) in &runs {
        rows.push(vec![
            format!("`{n}` ({unit})"),
            opt(s.rise_time),
            opt(s.settling_time),
            opt(s.settling_time_peak_error),
            overshoot(s, unit, &largest),
            sig(s.peak),
            sig(s.peak_time),
            sig(s.steady_state),
        ]);
    }
    let t = md_table(
        &[
            "output",
            "rise (s)",
            "settling (s)",
            "settling, 2 % of peak error (s)",
            "overshoot (%)",
            "peak",
            "peak time (s)",
            "final",
        ],
        &rows,
    );
    w.table(
        "qcm_step",
        &format!(
            "Quarter car: step metrics for a {STEP} m road step ({})",
            dashes()
        ),
        &t,
        true,
    )?;
    // The tyre carries the sprung and the unsprung mass.
    let (ms0, mu0) = (st.param("ms")?, st.param("mu")?);
    let static_load = (ms0 + mu0) * G;
    let tf_peak = info(&l, &["y"], STEP, "tyre_force")?.peak;
    // Lift-off depends on the minimum of the contact force, not on its peak: on a step
    // up the dynamic force dips below zero only after its peak; on a drop (the same
    // response, negated) its peak becomes the dip.
    let tf_min = r
        .column("tyre_force")
        .map(|c| c.iter().copied().fold(f64::INFINITY, f64::min))
        .unwrap_or(f64::NAN);
    let (up_min, down_min) = (static_load + tf_min, static_load - tf_peak);
    let verdict = |min: f64, what: &str| {
        if min < 0.0 {
            format!(
                "on a {STEP} m {what} the contact force would fall to {} N: a real tyre leaves the road, which this linear model (like the thesis's) cannot show",
                sig(min)
            )
        } else {
            format!(
                "on a {STEP} m {what} the contact force stays above {} N: the wheel stays on the road",
                sig(min)
            )
        }
    };
    w.p(&format!(
        "The dynamic tyre force of the {STEP} m step up runs from {} N to {} N, {} times the static wheel load ({} N) at its peak. Lift-off depends on the minimum of the contact force (static load plus dynamic force), not on its peak: {}; {}. Section 6 runs both on the nonlinear quarter car.",
        sig(tf_min),
        sig(tf_peak),
        sig(tf_peak / static_load),
        sig(static_load),
        verdict(up_min, "step up"),
        verdict(down_min, "drop (the same response, negated)"),
    ));

    // 1.2 ms x mu sweep.
    w.h(3, "1.2 Step metrics over sprung and unsprung mass");
    // The model's ms to twice it in steps of a fifth, its mu to seven times it.
    let ms_v = st.around("ms", &[5.0, 6.0, 7.0, 8.0, 9.0, 10.0].map(|k| (k, 5.0)))?;
    let mu_v = st.around("mu", &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0].map(|k| (k, 1.0)))?;
    let range = |v: &[f64]| {
        format!(
            "{}..{}",
            num(v.first().copied().unwrap_or(f64::NAN)),
            num(v.last().copied().unwrap_or(f64::NAN))
        )
    };
    let mk = |out: &str, metrics: Vec<Metric>| SweepSpec {
        vary: vec![
            Vary {
                name: "ms".into(),
                values: ms_v.clone(),
            },
            Vary {
                name: "mu".into(),
                values: mu_v.clone(),
            },
        ],
        base: vec![],
        metrics,
        input: "y".into(),
        output: out.into(),
        options: StepOptions {
            amplitude: STEP,
            ..StepOptions::default()
        },
    };
    let sx = sweep::sweep(
        &st.model,
        &mk(
            "xs",
            vec![
                Metric::RiseTime,
                Metric::SettlingTime,
                Metric::Overshoot,
                Metric::Peak,
                Metric::PeakTime,
            ],
        ),
        None,
    )?;
    w.table(
        "qcm_sweep_ms_mu_xs",
        &format!(
            "Quarter car: step metrics of `xs` over ms = {} kg x mu = {} kg ({} combinations)",
            range(&ms_v),
            range(&mu_v),
            ms_v.len() * mu_v.len()
        ),
        &sweep_table(&sx),
        false,
    )?;
    let sa = sweep::sweep(&st.model, &mk("body_acc", vec![Metric::Peak]), None)?;
    let rough = "iso8608:C";
    // r.m.s. body acceleration and tyre force on class C at 20 m/s, per (ms, mu).
    let mut rand_acc = Vec::new();
    let mut rand_tf = Vec::new();
    for ms in &ms_v {
        for mu in &mu_v {
            let (v, l) = st.at(&[("ms", *ms), ("mu", *mu)])?;
            let (r, _) = road_resp(
                st,
                &v,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc", "tyre_force"],
                o,
            )?;
            rand_acc.push(Some(rms(&r, "body_acc")));
            rand_tf.push(Some(rms(&r, "tyre_force")));
        }
    }
    let grid_of = |col: &[Option<f64>]| -> String {
        let mut head: Vec<String> = vec!["ms \\ mu (kg)".into()];
        head.extend(mu_v.iter().map(|v| num(*v)));
        let rows: Vec<Vec<String>> = ms_v
            .iter()
            .enumerate()
            .map(|(i, ms)| {
                let mut r = vec![num(*ms)];
                r.extend((0..mu_v.len()).map(|j| opt(col[i * mu_v.len() + j])));
                r
            })
            .collect();
        let h: Vec<&str> = head.iter().map(String::as_str).collect();
        md_table(&h, &rows)
    };
    let grid = |res: &sweep::SweepResult, m: Metric| grid_of(&res.column(m).unwrap_or_default());
    w.table(
        "qcm_grid_overshoot",
        "Overshoot of `xs` (%) over ms (rows) and mu (columns)",
        &grid(&sx, Metric::Overshoot),
        true,
    )?;
    w.table(
        "qcm_grid_settling",
        "Settling time of `xs` (s)",
        &grid(&sx, Metric::SettlingTime),
        true,
    )?;
    w.table(
        "qcm_grid_peak_time",
        "Peak time of `xs` (s)",
        &grid(&sx, Metric::PeakTime),
        true,
    )?;
    w.table(
        "qcm_grid_body_acc",
        &format!("Peak body acceleration (m/s^2) after the {STEP} m step"),
        &grid(&sa, Metric::Peak),
        true,
    )?;
    w.table(
        "qcm_grid_rms_body_acc",
        &format!("r.m.s. body acceleration (m/s^2) on an ISO 8608 class C road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run"),
        &grid_of(&rand_acc),
        true,
    )?;
    w.table(
        "qcm_grid_rms_tyre_force",
        &format!(
            "r.m.s. dynamic tyre force (N) on an ISO 8608 class C road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run (static load {} N at ms = {}, mu = {})",
            sig(static_load),
            num(ms0),
            num(mu0)
        ),
        &grid_of(&rand_tf),
        true,
    )?;
    let mut ovl = Chart::new(
        &format!("qcm: xs after a {STEP} m step, {}", st.quote("mu")?),
        "t (s)",
        "xs (m)",
    );
    let mut ovl_u = Chart::new(
        &format!("qcm: xu after a {STEP} m step, {}", st.quote("ms")?),
        "t (s)",
        "xu (m)",
    );
    for ms in &ms_v {
        let (_, lm) = st.at(&[("ms", *ms)])?;
        let r = step_resp(&lm, &["y"], STEP, &["xs"], 4.0, o.dt)?;
        ovl = ovl.line(&format!("ms = {} kg", num(*ms)), &r.t, col(&r, "xs"));
    }
    for mu in mu_v.iter().step_by(2) {
        let (_, lm) = st.at(&[("mu", *mu)])?;
        let r = step_resp(&lm, &["y"], STEP, &["xu"], 1.0, o.dt)?;
        ovl_u = ovl_u.line(&format!("mu = {} kg", num(*mu)), &r.t, col(&r, "xu"));
    }
    w.figure(
        "qcm_sweep_masses",
        "Quarter car: step responses for several sprung and unsprung masses",
        &[ovl, ovl_u],
    )?;

    // Claims on masses: over ms at the model's mu, over mu at the model's ms.
    let fb: Vec<f64> = ms_v
        .iter()
        .map(|ms| st.mode_of(&[("ms", *ms)], "xs").map(|m| m.0))
        .collect::<R<_>>()?;
    let acc_ms: Vec<f64> = ms_v
        .iter()
        .map(|ms| cell(&sa, &[("ms", *ms), ("mu", mu0)], Metric::Peak))
        .collect();
    let acc_rand: Vec<f64> = ms_v
        .iter()
        .map(|ms| {
            let (v, l) = st.at(&[("ms", *ms)])?;
            let (r, _) = road_resp(
                st,
                &v,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc"],
                o,
            )?;
            Ok(rms(&r, "body_acc"))
        })
        .collect::<R<_>>()?;
    claims.push(
        ClaimSpec {
            claim: "A heavier sprung mass lowers the body natural frequency".into(),
            source: "common rule; thesis §1.6/§3.1".into(),
            evidence: format!(
                "body frequency (Hz) for ms = {}: {}",
                params(&ms_v),
                list(&fb)
            ),
            required: vec![],
            supporting: vec![Check::falls(&fb)],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
        claim: "A heavier sprung mass gives less body acceleration (better comfort)".into(),
        source: "common rule".into(),
        evidence: format!(
            "peak body acc. after the {STEP} m step (m/s^2): {}; r.m.s. on ISO class C at {V_RANDOM} m/s over {T_RANDOM} s: {}",
            list(&acc_ms),
            list(&acc_rand)
        ),
        required: vec![],
        supporting: vec![Check::falls(&acc_ms), Check::falls(&acc_rand)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    let fw: Vec<f64> = mu_v
        .iter()
        .map(|mu| st.mode_of(&[("mu", *mu)], "xu").map(|m| m.0))
        .collect::<R<_>>()?;
    let tf_mu: Vec<f64> = mu_v
        .iter()
        .map(|mu| {
            let (v, l) = st.at(&[("mu", *mu)])?;
            let (r, _) = road_resp(
                st,
                &v,
                &l,
                "irc:x0=1",
                V_IRC,
                4.0,
                Tracks::Identical,
                &["tyre_force"],
                o,
            )?;
            Ok(peak(&r, "tyre_force"))
        })
        .collect::<R<_>>()?;
    let dyn_mu: Vec<f64> = mu_v
        .iter()
        .map(|mu| {
            let (v, l) = st.at(&[("mu", *mu)])?;
            let (r, _) = road_resp(
                st,
                &v,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["tyre_force"],
                o,
            )?;
            Ok(rms(&r, "tyre_force"))
        })
        .collect::<R<_>>()?;
    claims.push(
        ClaimSpec {
        claim: "A heavier unsprung mass lowers the wheel-hop frequency and raises the dynamic tyre load (worse road holding)".into(),
        source: "common rule; thesis §1.4 (wheel contact)".into(),
        evidence: format!(
            "wheel-hop frequency (Hz) for mu = {}: {}; peak tyre force over the IRC breaker at {IRC_KMH} km/h (N): {}; r.m.s. tyre force on class C at {V_RANDOM} m/s over {T_RANDOM} s (N): {}",
            params(&mu_v),
            list(&fw),
            list(&tf_mu),
            list(&dyn_mu)
        ),
        required: vec![Check::falls(&fw)],
        supporting: vec![Check::rises(&dyn_mu), Check::rises(&tf_mu)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );

    // 1.3 One at a time.
    w.h(
        3,
        "1.3 Suspension stiffness, damping and tyre stiffness, one at a time",
    );
    let around = ["ms", "mu", "ks", "cs", "kt"]
        .iter()
        .map(|n| st.quote(n))
        .collect::<R<Vec<_>>>()?
        .join(", ");
    w.p(&format!(
        "Around {around}; {STEP} m road step; the random-road columns are r.m.s. values \
         on an ISO 8608 class C road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run.",
    ));
    // Each parameter from half (cs: a third) to twice (cs: 7/3) the model's value.
    let unit_of = |p: &str| {
        st.model
            .param_index(p)
            .map(|i| st.model.params[i].unit.clone())
            .unwrap_or_default()
    };
    let halves = [(1.0, 2.0), (3.0, 4.0), (1.0, 1.0), (3.0, 2.0), (2.0, 1.0)];
    let thirds = [(1.0, 3.0), (2.0, 3.0), (1.0, 1.0), (5.0, 3.0), (7.0, 3.0)];
    let cases: [(&str, String, Vec<f64>); 3] = [
        ("ks", unit_of("ks"), st.around("ks", &halves)?),
        ("cs", unit_of("cs"), st.around("cs", &thirds)?),
        ("kt", unit_of("kt"), st.around("kt", &halves)?),
    ];
    /// The figures of one value of a parameter varied one at a time.
    struct Vary1 {
        body_f: f64,
        wheel_f: f64,
        overshoot: f64,
        peak_acc: f64,
        rms_acc: f64,
    }
    let mut collected: Vec<(String, Vec<Vary1>)> = Vec::new();
    let mut charts = Vec::new();
    for (p, unit, vals) in &cases {
        let mut rows = Vec::new();
        let mut nums = Vec::new();
        let mut c = Chart::new(
            &format!("qcm: xs after a {STEP} m step, several {p}"),
            "t (s)",
            "xs (m)",
        );
        for v in vals {
            let (values, l) = st.at(&[(p, *v)])?;
            let (fb, zb) = st.mode_of(&[(p, *v)], "xs")?;
            let fwh = st.mode_of(&[(p, *v)], "xu")?.0;
            let sx = info(&l, &["y"], STEP, "xs")?;
            let sa = info(&l, &["y"], STEP, "body_acc")?;
            let str_ = info(&l, &["y"], STEP, "travel")?;
            let (rr, _) = road_resp(
                st,
                &values,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc", "tyre_force"],
                o,
            )?;
            let ra = rms(&rr, "body_acc");
            let rtf = rms(&rr, "tyre_force");
            let ov = sx.overshoot.unwrap_or(f64::NAN);
            nums.push(Vary1 {
                body_f: fb,
                wheel_f: fwh,
                overshoot: ov,
                peak_acc: sa.peak,
                rms_acc: ra,
            });
            rows.push(vec![
                num(*v),
                sig(fb),
                sig(zb),
                sig(fwh),
                opt(sx.overshoot),
                opt(sx.settling_time),
                sig(sa.peak),
                sig(str_.peak),
                sig(ra),
                sig(rtf),
            ]);
            let r = step_resp(&l, &["y"], STEP, &["xs"], 3.0, o.dt)?;
            c = c.line(&format!("{p} = {} {unit}", num(*v)), &r.t, col(&r, "xs"));
        }
        let head = [
            &format!("{p} ({unit})") as &str,
            "body f (Hz)",
            "body ζ",
            "wheel f (Hz)",
            "xs overshoot (%)",
            "xs settling (s)",
            "peak body acc. (m/s^2)",
            "peak travel (m)",
            "r.m.s. body acc., class C (m/s^2)",
            "r.m.s. tyre force, class C (N)",
        ];
        w.table(
            &format!("qcm_vary_{p}"),
            &format!("Quarter car: varying {p}"),
            &md_table(&head, &rows),
            true,
        )?;
        charts.push(c);
        collected.push((p.to_string(), nums));
    }
    w.figure(
        "qcm_vary",
        "Quarter car: step responses of the body for several ks, cs, kt",
        &charts,
    )?;
    let of = |p: &str, k: fn(&Vary1) -> f64| -> Vec<f64> {
        collected
            .iter()
            .find(|(n, _)| n == p)
            .map(|(_, v)| v.iter().map(k).collect())
            .unwrap_or_default()
    };
    let values_of = |p: &str| -> Vec<f64> {
        cases
            .iter()
            .find(|(n, _, _)| *n == p)
            .map(|c| c.2.clone())
            .unwrap_or_default()
    };
    claims.push(
        ClaimSpec {
            claim: "More suspension damping gives less overshoot".into(),
            source: "common rule; thesis §1.5 (dampers)".into(),
            evidence: format!(
                "xs overshoot (%) for cs = {}: {}",
                params(&values_of("cs")),
                list(&of("cs", |r| r.overshoot))
            ),
            required: vec![],
            supporting: vec![Check::falls(&of("cs", |r| r.overshoot))],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
            claim: "More damping makes the ride harsher (more body acceleration)".into(),
            source: "common rule".into(),
            evidence: format!(
                "peak body acc. after the step (m/s^2): {}; r.m.s. on class C: {}",
                list(&of("cs", |r| r.peak_acc)),
                list(&of("cs", |r| r.rms_acc))
            ),
            required: vec![],
            supporting: vec![
                Check::rises(&of("cs", |r| r.peak_acc)),
                Check::rises(&of("cs", |r| r.rms_acc)),
            ],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
            claim: "A stiffer tyre raises the wheel-hop frequency".into(),
            source: "common rule".into(),
            evidence: format!(
                "wheel-hop frequency (Hz) for kt = {}: {}",
                params(&values_of("kt")),
                list(&of("kt", |r| r.wheel_f))
            ),
            required: vec![],
            supporting: vec![Check::rises(&of("kt", |r| r.wheel_f))],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
        claim: "A stiffer suspension spring raises the body frequency and the body acceleration (harsher ride)".into(),
        source: "common rule".into(),
        evidence: format!(
            "body frequency (Hz) for ks = {}: {}; r.m.s. body acc. on class C: {}",
            params(&values_of("ks")),
            list(&of("ks", |r| r.body_f)),
            list(&of("ks", |r| r.rms_acc))
        ),
        required: vec![],
        supporting: vec![Check::rises(&of("ks", |r| r.body_f)), Check::rises(&of("ks", |r| r.rms_acc))],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );

    // 1.4 Road inputs.
    w.h(
        3,
        "1.4 Road inputs: pulse, sine, random road, single and double bump",
    );
    let inputs: [(&str, &str, f64, f64); 6] = [
        (
            "pulse (cleat 0.05 m x 0.5 m)",
            "cleat:h=0.05,l=0.5,x0=1",
            10.0,
            3.0,
        ),
        (
            "sine 0.02 m, 10 m wavelength (1 Hz)",
            "sine:a=0.02,wl=10",
            10.0,
            8.0,
        ),
        ("ISO 8608 class C", "iso8608:C", V_RANDOM, T_RANDOM),
        ("IRC speed breaker", "irc:x0=1", V_IRC, 3.0),
        (
            "two harmonic bumps 0.1 m x 3.7 m, 10 m apart",
            "bumps:n=2,spacing=10,h=0.1,l=3.7,x0=1",
            V_IRC,
            5.0,
        ),
        (
            "pothole 0.05 m x 0.4 m",
            "pothole:d=0.05,l=0.4,x0=1",
            10.0,
            3.0,
        ),
    ];
    let (values, l) = st.at(&[])?;
    let mut rows = Vec::new();
    let mut charts = Vec::new();
    for (label, spec, v, dur) in inputs {
        let (r, h) = road_resp(
            st,
            &values,
            &l,
            spec,
            v,
            dur,
            Tracks::Identical,
            &["xs", "xu", "body_acc", "travel", "tyre_force"],
            o,
        )?;
        rows.push(vec![
            label.to_string(),
            format!("`{spec}`"),
            sig(v),
            window(dur),
            sig(peak(&r, "xs")),
            sig(peak(&r, "xu")),
            sig(peak(&r, "body_acc")),
            sig(rms(&r, "body_acc")),
            sig(peak(&r, "travel")),
            sig(peak(&r, "tyre_force") / static_load),
        ]);
        let mut c = chart_of(
            &format!("qcm: {label} at {} m/s", sig(v)),
            "displacement (m)",
            &r,
            &["xs", "xu"],
        );
        c = c.line("road y", &h.t, col(&h, "y"));
        charts.push(c);
    }
    let t = md_table(
        &[
            "input",
            "spec",
            "speed (m/s)",
            "run, the r.m.s. window (s)",
            "peak xs (m)",
            "peak xu (m)",
            "peak body acc. (m/s^2)",
            "r.m.s. body acc. (m/s^2)",
            "peak travel (m)",
            "peak tyre force / static load",
        ],
        &rows,
    );
    w.table(
        "qcm_roads",
        "Quarter car: response to road inputs",
        &t,
        true,
    )?;
    w.figure(
        "qcm_roads",
        "Quarter car: body and wheel over each road input",
        &charts,
    )?;

    // Claims: classes scale, small bumps absorbed by the wheel, tyre damping negligible.
    let classes = ["B", "C", "D"];
    let cls: Vec<f64> = classes
        .iter()
        .map(|c| {
            let (r, _) = road_resp(
                st,
                &values,
                &l,
                &format!("iso8608:{c}"),
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc"],
                o,
            )?;
            Ok(rms(&r, "body_acc"))
        })
        .collect::<R<_>>()?;
    // Each class against the one before.
    let ratios: Vec<f64> = cls.windows(2).map(|w| w[1] / w[0]).collect();
    claims.push(
        ClaimSpec {
        claim: "Rougher ISO 8608 classes give proportionally larger responses (each class has 4x the PSD, so 2x the r.m.s. response of a linear model)".into(),
        source: "thesis §4.3.2 (classes A-H)".into(),
        evidence: format!(
            "r.m.s. body acc. on classes {} at {V_RANDOM} m/s over {T_RANDOM} s (m/s^2): {}; ratios {}",
            classes.join(", "),
            list(&cls),
            list(&ratios)
        ),
        required: vec![],
        supporting: vec![Check::AllNear { figures: ratios.to_vec(), target: 2.0, tol: 0.02 }],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    // A short cleat and a long harmonic bump of the same height, at the same speed.
    let (bump_h, short_l, long_l, bump_v) = (0.05, 0.1, 10.0, 10.0);
    let short = road_resp(
        st,
        &values,
        &l,
        &format!("cleat:h={},l={},x0=1", num(bump_h), num(short_l)),
        bump_v,
        3.0,
        Tracks::Identical,
        &["xs", "xu"],
        o,
    )?
    .0;
    let long = road_resp(
        st,
        &values,
        &l,
        &format!("harmonic:h={},l={},x0=1", num(bump_h), num(long_l)),
        bump_v,
        4.0,
        Tracks::Identical,
        &["xs", "xu"],
        o,
    )?
    .0;
    let (rs, rl) = (
        peak(&short, "xs") / peak(&short, "xu"),
        peak(&long, "xs") / peak(&long, "xu"),
    );
    claims.push(
        ClaimSpec {
        claim: "Small (short) bumps are absorbed by the wheel; large (long) ones pass through the suspension to the body".into(),
        source: "thesis §1.4".into(),
        evidence: format!(
            "peak xs / peak xu: {} m long cleat {}, {} m long harmonic bump {} (both {} m high, {} m/s)",
            num(short_l),
            sig(rs),
            num(long_l),
            sig(rl),
            num(bump_h),
            num(bump_v)
        ),
        required: vec![],
        supporting: vec![Check::less(rs, 0.5 * rl)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    let (_, ltd) = qtd.at(&[])?;
    let change = |n: &str| -> R<f64> {
        let a = info(&l, &["y"], STEP, n)?;
        let b = info(&ltd, &["y"], STEP, n)?;
        Ok(100.0 * (b.peak - a.peak) / a.peak)
    };
    let (d_xs, d_acc) = (change("xs")?, change("body_acc")?);
    let (vtd, _) = qtd.at(&[])?;
    let (rq, _) = road_resp(
        st,
        &values,
        &l,
        rough,
        V_RANDOM,
        T_RANDOM,
        Tracks::Identical,
        &["body_acc", "tyre_force"],
        o,
    )?;
    let (rt, _) = road_resp(
        qtd,
        &vtd,
        &ltd,
        rough,
        V_RANDOM,
        T_RANDOM,
        Tracks::Identical,
        &["body_acc", "tyre_force"],
        o,
    )?;
    let dr = 100.0 * (rms(&rt, "body_acc") - rms(&rq, "body_acc")) / rms(&rq, "body_acc");
    let df = 100.0 * (rms(&rt, "tyre_force") - rms(&rq, "tyre_force")) / rms(&rq, "tyre_force");
    w.p(&format!(
        "Tyre damping (`qcm-tyre-damping`, {}, the road velocity fed exactly): peak \
         `xs` after the step changes by {} %, peak body acceleration by {} %; on class C at \
         {V_RANDOM} m/s (r.m.s. over {T_RANDOM} s) the r.m.s. body acceleration changes by {} % and the r.m.s. tyre force by {} %.",
        qtd.quote("cu")?,
        sig(d_xs),
        sig(d_acc),
        sig(dr),
        sig(df)
    ));
    claims.push(
        ClaimSpec {
        claim: "Tyre damping is small compared with the shock absorber and can be ignored".into(),
        source: "thesis §3.1 (eq. 3.10), §3.2".into(),
        evidence: format!(
            "{} changes peak xs by {} %, peak body acc. by {} %, r.m.s. body acc. on class C by {} %, r.m.s. tyre force by {} %",
            qtd.quote("cu")?,
            sig(d_xs),
            sig(d_acc),
            sig(dr),
            sig(df)
        ),
        required: vec![Check::less(d_xs.abs(), 5.0), Check::less(dr.abs(), 5.0)],
        supporting: vec![Check::less(d_acc.abs(), 5.0), Check::less(df.abs(), 5.0)],
        if_none: Verdict::Qualified,
    }
    .decided(),
    );
    Ok(())
}

#[allow(clippy::too_many_lines)]
fn bicycle(w: &mut Writer, o: &ReportOptions, st: &Study, claims: &mut Vec<Claim>) -> R<()> {
    w.h(2, "2 Bicycle model");
    let wb = st.wheelbase();
    w.p(&format!(
        "Model `bcm` (thesis section 3.2.1): half the body as a rigid bar with heave `x` and \
         pitch `theta` (positive lifts the rear), front wheel `x1` on road `y1`, rear wheel \
         `x2` on road `y2`, {} m wheelbase. Parameters:",
        num(wb)
    ));
    w.p(&st.defaults_table());
    let (values, l) = st.at(&[])?;
    w.table(
        "bcm_modes",
        "Bicycle model: modes",
        &st.modes_table()?,
        true,
    )?;

    w.h(3, "2.1 Symmetric and delayed steps");
    let outs = ["x", "theta", "x1", "x2", "body_acc", "pitch_acc"];
    let sym = step_resp(&l, &["y1", "y2"], STEP, &outs, 3.0, o.dt)?;
    let v_step = 10.0;
    let (del, dh) = road_resp(
        st,
        &values,
        &l,
        &format!("step:{STEP}"),
        v_step,
        3.0,
        Tracks::Identical,
        &outs,
        o,
    )?;
    w.figure(
        "bcm_steps",
        &format!(
            "Bicycle model: {STEP} m step under both wheels at once (symmetric), and a road step met at {} m/s (rear delayed by {} s)",
            num(v_step),
            num(wb / v_step)
        ),
        &[
            chart_of("bcm: symmetric step, heave and wheels", "x, x1, x2 (m)", &sym, &["x", "x1", "x2"]),
            chart_of("bcm: symmetric step, pitch", "theta (rad)", &sym, &["theta"]),
            road_chart(&format!("bcm: step met at {} m/s, road", num(v_step)), &dh),
            chart_of(&format!("bcm: step met at {} m/s, heave and wheels", num(v_step)), "x, x1, x2 (m)", &del, &["x", "x1", "x2"]),
            chart_of(&format!("bcm: step met at {} m/s, pitch", num(v_step)), "theta (rad)", &del, &["theta"]),
        ],
    )?;
    let t = step_table(
        &l,
        &[
            ("both wheels", &["y1", "y2"]),
            ("front only", &["y1"]),
            ("rear only", &["y2"]),
        ],
        &["x", "theta"],
    )?;
    w.table(
        "bcm_step",
        &format!("Bicycle model: step metrics ({STEP} m; {})", dashes()),
        &t,
        true,
    )?;
    w.p(&format!(
        "Met at {} m/s, the same step gives peak pitch {} rad and peak pitch acceleration {} \
         rad/s^2, against {} rad and {} rad/s^2 when both wheels rise together.",
        num(v_step),
        sig(peak(&del, "theta")),
        sig(peak(&del, "pitch_acc")),
        sig(peak(&sym, "theta")),
        sig(peak(&sym, "pitch_acc"))
    ));
    claims.push(
        ClaimSpec {
            claim: "The wheelbase delay between front and rear inputs excites pitch".into(),
            source: "thesis §3.2.1, §4.1".into(),
            evidence: format!(
                "peak pitch: symmetric step {} rad, step met at {} m/s {} rad",
                sig(peak(&sym, "theta")),
                num(v_step),
                sig(peak(&del, "theta"))
            ),
            required: vec![],
            supporting: vec![Check::less(2.0 * peak(&sym, "theta"), peak(&del, "theta"))],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );

    w.h(3, "2.2 Pulses, sines and random roads");
    let cases: [(&str, &str, f64, f64); 4] = [
        (
            "pulse (cleat 0.05 m x 0.5 m)",
            "cleat:h=0.05,l=0.5,x0=1",
            10.0,
            4.0,
        ),
        (
            "sine 0.02 m, 10 m wavelength",
            "sine:a=0.02,wl=10",
            10.0,
            8.0,
        ),
        ("ISO 8608 class C", "iso8608:C", V_RANDOM, T_RANDOM),
        ("ISO 8608 class D", "iso8608:D", V_RANDOM, T_RANDOM),
    ];
    let outs = [
        "x",
        "theta",
        "body_acc",
        "pitch_acc",
        "travel_f",
        "travel_r",
        "tyre_force_f",
        "tyre_force_r",
    ];
    let mut rows = Vec::new();
    let mut charts = Vec::new();
    for (label, spec, v, dur) in cases {
        let (r, _) = road_resp(st, &values, &l, spec, v, dur, Tracks::Identical, &outs, o)?;
        rows.push(vec![
            label.to_string(),
            sig(v),
            window(dur),
            sig(peak(&r, "x")),
            sig(peak(&r, "theta")),
            sig(rms(&r, "body_acc")),
            sig(rms(&r, "pitch_acc")),
            sig(peak(&r, "travel_f")),
            sig(peak(&r, "travel_r")),
            sig(peak(&r, "tyre_force_f")),
            sig(peak(&r, "tyre_force_r")),
        ]);
        charts.push(chart_of(
            &format!("bcm: {label} at {} m/s", sig(v)),
            "x (m), theta (rad)",
            &r,
            &["x", "theta"],
        ));
    }
    let t = md_table(
        &[
            "input",
            "speed (m/s)",
            "run, the r.m.s. window (s)",
            "peak x (m)",
            "peak theta (rad)",
            "r.m.s. body acc. (m/s^2)",
            "r.m.s. pitch acc. (rad/s^2)",
            "peak travel front (m)",
            "peak travel rear (m)",
            "peak tyre force front (N)",
            "peak tyre force rear (N)",
        ],
        &rows,
    );
    w.table("bcm_roads", "Bicycle model: road inputs", &t, true)?;
    w.figure(
        "bcm_roads",
        "Bicycle model: heave and pitch over the road inputs",
        &charts,
    )?;

    w.h(3, "2.3 A bump at several speeds");
    let speeds = BUMP_KMH.map(|k| k / 3.6);
    let mut rows = Vec::new();
    let mut ca = Chart::new(
        "bcm: body acceleration over the IRC breaker",
        "t (s)",
        "body_acc (m/s^2)",
    );
    let mut cp = Chart::new("bcm: pitch over the IRC breaker", "t (s)", "theta (rad)");
    let mut acc = Vec::new();
    for v in speeds {
        let dur = (IRC_LENGTH + wb + 1.0) / v + 2.0;
        let (r, _) = road_resp(
            st,
            &values,
            &l,
            "irc:x0=0.5",
            v,
            dur,
            Tracks::Identical,
            &[
                "x",
                "theta",
                "body_acc",
                "pitch_acc",
                "tyre_force_f",
                "tyre_force_r",
            ],
            o,
        )?;
        acc.push(peak(&r, "body_acc"));
        rows.push(vec![
            sig(v * 3.6),
            sig(peak(&r, "x")),
            sig(peak(&r, "theta")),
            sig(peak(&r, "body_acc")),
            sig(peak(&r, "pitch_acc")),
            sig(peak(&r, "tyre_force_f")),
            sig(peak(&r, "tyre_force_r")),
        ]);
        let lab = format!("{} km/h", sig(v * 3.6));
        ca = ca.line(&lab, &r.t, r.column("body_acc").unwrap_or(&[]));
        cp = cp.line(&lab, &r.t, r.column("theta").unwrap_or(&[]));
    }
    let t = md_table(
        &[
            "speed (km/h)",
            "peak x (m)",
            "peak theta (rad)",
            "peak body acc. (m/s^2)",
            "peak pitch acc. (rad/s^2)",
            "peak tyre force front (N)",
            "peak tyre force rear (N)",
        ],
        &rows,
    );
    w.table(
        "bcm_speeds",
        "Bicycle model: the IRC speed breaker at several speeds",
        &t,
        true,
    )?;
    w.figure(
        "bcm_speeds",
        &format!(
            "Bicycle model: the IRC speed breaker at {} km/h",
            params(&BUMP_KMH)
        ),
        &[ca, cp],
    )?;
    claims.push(
        ClaimSpec {
            claim: "Crossing a speed breaker faster gives larger body accelerations".into(),
            source: format!("thesis §4.2.2 (IRC design speed {IRC_KMH} km/h), common rule"),
            evidence: format!(
                "peak body acc. (m/s^2) at {} km/h: {}",
                params(&BUMP_KMH),
                list(&acc)
            ),
            required: vec![],
            supporting: vec![Check::rises(&acc)],
            if_none: Verdict::Qualified,
        }
        .decided(),
    );

    w.h(3, "2.4 Step metrics over masses and front/rear suspension");
    let step_spec = |vary: Vec<Vary>, out: &str| SweepSpec {
        vary,
        base: vec![],
        metrics: vec![
            Metric::RiseTime,
            Metric::SettlingTime,
            Metric::Overshoot,
            Metric::Peak,
            Metric::PeakTime,
        ],
        input: "y1".into(),
        output: out.into(),
        options: StepOptions {
            amplitude: STEP,
            ..StepOptions::default()
        },
    };
    let v = |n: &str, vals: &[f64]| Vary {
        name: n.into(),
        values: vals.to_vec(),
    };
    // Around the model's values: masses by fifths, stiffnesses by a quarter of the
    // front stiffness (the same step on both axles), dampings by thirds.
    let fifths = |ks: &[f64]| ks.iter().map(|k| (*k, 5.0)).collect::<Vec<_>>();
    let thirds = |ks: &[f64]| ks.iter().map(|k| (*k, 3.0)).collect::<Vec<_>>();
    let masses = st.around("m", &fifths(&[4.0, 5.0, 6.0, 7.0]))?;
    let wheels_m = |n: &str| st.around(n, &fifths(&[3.0, 5.0, 7.0]));
    let (k1, k2) = (st.param("k1")?, st.param("k2")?);
    let k1_v = [k1 - k1 / 4.0, k1, k1 + k1 / 4.0];
    let k2_v = [k2 - k1 / 4.0, k2, k2 + k1 / 4.0];
    let c1_v = st.around("c1", &thirds(&[2.0, 3.0, 4.0]))?;
    let damp = |n: &str| st.around(n, &thirds(&[2.0, 3.0, 4.0, 6.0]));
    let stiff = vec![v("k1", &k1_v), v("k2", &k2_v), v("c1", &c1_v)];
    let count = |vary: &[Vary]| vary.iter().map(|x| x.values.len()).product::<usize>();
    let sets: [(&str, String, Vec<Vary>, &str); 4] = [
        ("bcm_sweep_masses_x", format!("Bicycle model: heave `x` after a {STEP} m step under the front wheel, over body mass m and wheel masses m1 = front, m2 = rear"), vec![v("m", &masses), v("m1", &wheels_m("m1")?), v("m2", &wheels_m("m2")?)], "x"),
        ("bcm_sweep_front_rear_x", format!("Bicycle model: heave `x` after a {STEP} m front step, over front/rear stiffness and front damping ({} combinations)", count(&stiff)), stiff.clone(), "x"),
        ("bcm_sweep_front_rear_theta", format!("Bicycle model: pitch `theta` after a {STEP} m front step, over front/rear stiffness and front damping"), stiff, "theta"),
        ("bcm_sweep_damping_theta", format!("Bicycle model: pitch `theta` after a {STEP} m front step, over front and rear damping"), vec![v("c1", &damp("c1")?), v("c2", &damp("c2")?)], "theta"),
    ];
    for (name, caption, vary, out) in sets {
        let r = sweep::sweep(&st.model, &step_spec(vary, out), None)?;
        w.table(name, &caption, &sweep_table(&r), r.rows.len() <= 16)?;
    }
    let mut ch = Chart::new(
        &format!("bcm: heave after a front {STEP} m step, several body masses"),
        "t (s)",
        "x (m)",
    );
    for &m in &masses {
        let (_, lm) = st.at(&[("m", m)])?;
        let r = step_resp(&lm, &["y1"], STEP, &["x"], 4.0, o.dt)?;
        ch = ch.line(&format!("m = {} kg", num(m)), &r.t, col(&r, "x"));
    }
    w.figure(
        "bcm_sweep_mass",
        "Bicycle model: heave after a front step for several body masses",
        &[ch],
    )?;
    Ok(())
}

#[allow(clippy::too_many_lines)]
fn half(w: &mut Writer, o: &ReportOptions, st: &Study, claims: &mut Vec<Claim>) -> R<()> {
    w.h(2, "3 Roll half car");
    w.p(
        "Model `hcm` (thesis section 3.2.2, with the better anti-roll-bar model of eq. 3.26): \
         body heave `x` and roll `phi` (positive lifts the left side), left wheel `x1` on \
         `y1`, right wheel `x2` on `y2`. Parameters:",
    );
    w.p(&st.defaults_table());
    let (values, l) = st.at(&[])?;
    w.table(
        "hcm_modes",
        "Roll half car: modes",
        &st.modes_table()?,
        true,
    )?;
    w.h(3, "3.1 Symmetric and one-sided steps");
    let outs = ["x", "phi", "x1", "x2", "body_acc", "roll_acc"];
    let sym = step_resp(&l, &["y1", "y2"], STEP, &outs, 3.0, o.dt)?;
    let one = step_resp(&l, &["y1"], STEP, &outs, 3.0, o.dt)?;
    w.figure(
        "hcm_steps",
        &format!("Roll half car: {STEP} m step under both wheels, and under the left wheel only"),
        &[
            chart_of(
                "hcm: both wheels",
                "x, x1, x2 (m)",
                &sym,
                &["x", "x1", "x2"],
            ),
            chart_of(
                "hcm: left wheel only, heave and wheels",
                "x, x1, x2 (m)",
                &one,
                &["x", "x1", "x2"],
            ),
            chart_of("hcm: left wheel only, roll", "phi (rad)", &one, &["phi"]),
        ],
    )?;
    let t = step_table(
        &l,
        &[("both wheels", &["y1", "y2"]), ("left only", &["y1"])],
        &["x", "phi", "x1", "x2"],
    )?;
    w.table(
        "hcm_step",
        &format!("Roll half car: step metrics ({STEP} m; {})", dashes()),
        &t,
        true,
    )?;
    w.h(3, "3.2 Anti-roll bar");
    let mut rows = Vec::new();
    let mut roll = Vec::new();
    let mut roll_rand = Vec::new();
    let mut finals = Vec::new();
    // No bar, then half to four times the model's bar.
    let krs = st.around(
        "kR",
        &[(0.0, 1.0), (1.0, 2.0), (1.0, 1.0), (2.0, 1.0), (4.0, 1.0)],
    )?;
    for &kr in &krs {
        let (vk, lk) = st.at(&[("kR", kr)])?;
        let s = info(&lk, &["y1"], STEP, "phi")?;
        let roll_f = st.mode_of(&[("kR", kr)], "phi")?.0;
        let (r, _) = road_resp(
            st,
            &vk,
            &lk,
            "iso8608:C",
            V_RANDOM,
            T_RANDOM,
            Tracks::Independent,
            &["phi", "roll_acc"],
            o,
        )?;
        roll.push(s.peak);
        finals.push(s.steady_state);
        roll_rand.push(rms(&r, "phi"));
        rows.push(vec![
            num(kr),
            sig(roll_f),
            sig(s.peak),
            sig(s.steady_state),
            opt(s.overshoot),
            opt(s.settling_time),
            sig(rms(&r, "phi")),
            sig(rms(&r, "roll_acc")),
        ]);
    }
    let t = md_table(
        &[
            "kR (N m/rad)",
            "roll frequency (Hz)",
            "peak phi (rad)",
            "final phi (rad)",
            "overshoot (%)",
            "settling (s)",
            "r.m.s. phi, class C independent tracks (rad)",
            "r.m.s. roll acc., same (rad/s^2)",
        ],
        &rows,
    );
    w.table(
        "hcm_bar",
        &format!("Roll half car: roll after a {STEP} m step under the left wheel, several anti-roll bars (random road: ISO 8608 class C at {V_RANDOM} m/s, r.m.s. over the whole {T_RANDOM} s run)"),
        &t,
        true,
    )?;
    w.h(
        3,
        "3.3 Random road: identical, independent and coherent tracks",
    );
    let mut rows = Vec::new();
    let mut rr = Vec::new();
    for (n, t) in [
        ("identical", Tracks::Identical),
        ("coherent", Tracks::Coherent),
        ("independent", Tracks::Independent),
    ] {
        let (r, _) = road_resp(
            st,
            &values,
            &l,
            "iso8608:C",
            V_RANDOM,
            T_RANDOM,
            t,
            &["x", "phi", "body_acc", "roll_acc"],
            o,
        )?;
        rr.push((n, rms(&r, "roll_acc")));
        rows.push(vec![
            n.to_string(),
            sig(rms(&r, "x")),
            sig(rms(&r, "phi")),
            sig(rms(&r, "body_acc")),
            sig(rms(&r, "roll_acc")),
        ]);
    }
    let t = md_table(
        &[
            "tracks",
            "r.m.s. x (m)",
            "r.m.s. phi (rad)",
            "r.m.s. body acc. (m/s^2)",
            "r.m.s. roll acc. (rad/s^2)",
        ],
        &rows,
    );
    w.table(
        "hcm_tracks",
        &format!("Roll half car on ISO 8608 class C at {V_RANDOM} m/s (r.m.s. over the whole {T_RANDOM} s run)"),
        &t,
        true,
    )?;
    let roll_on = |tracks: &str| {
        rr.iter()
            .find(|(n, _)| *n == tracks)
            .map_or(f64::NAN, |e| e.1)
    };
    let (identical, coherent, independent) = (
        roll_on("identical"),
        roll_on("coherent"),
        roll_on("independent"),
    );
    claims.push(
        ClaimSpec {
        claim: "Taking the left and right tracks the same (single-track road) removes the roll excitation; real (partly coherent) roads excite roll".into(),
        source: "thesis §4.1 (parallel-track model)".into(),
        evidence: format!("r.m.s. roll acc. (rad/s^2): identical {}, coherent {}, independent {}", sig(identical), sig(coherent), sig(independent)),
        required: vec![Check::less(identical, 1e-6 * independent.max(1e-300)), Check::less(0.1 * independent, coherent)],
        supporting: vec![],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    claims.push(
        ClaimSpec {
        claim: "A stiffer anti-roll bar (better model, eq. 3.26) reduces the body roll caused by one-sided road inputs".into(),
        source: "thesis §3.2.2 (eq. 3.25-3.26)".into(),
        evidence: format!(
            "for kR = {} N m/rad: peak roll after a left {STEP} m step (rad) {}; r.m.s. roll on class C with independent tracks at {V_RANDOM} m/s over {T_RANDOM} s (rad) {}; the final roll is the road's own tilt {STEP}/w = {} rad whatever kR (the bar resists roll relative to the axle, eq. 3.26, not the road's tilt)",
            params(&krs),
            list(&roll),
            list(&roll_rand),
            sig(finals[0])
        ),
        required: vec![],
        supporting: vec![Check::falls(&roll), Check::falls(&roll_rand)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    Ok(())
}

/// The inputs of the bicycle and half car that stand for a part of the full car: each
/// `(model, parameter, the full car's parameter, the share of it)` (the bicycle and the
/// half car describe their masses and inertias as halves of the body's; their wheels,
/// springs and dampers as the full car's front ones, the bicycle's rear ones as the
/// rear's). The half car is taken as the front half, which has the anti-roll bar.
const COUNTERPARTS: [(&str, &str, &str, f64); 21] = [
    ("bcm", "m", "m", 0.5),
    ("bcm", "Iy", "Iy", 0.5),
    ("bcm", "m1", "mf", 1.0),
    ("bcm", "m2", "mr", 1.0),
    ("bcm", "k1", "kf", 1.0),
    ("bcm", "k2", "kr", 1.0),
    ("bcm", "c1", "cf", 1.0),
    ("bcm", "c2", "cr", 1.0),
    ("bcm", "kt1", "ktf", 1.0),
    ("bcm", "kt2", "ktr", 1.0),
    ("bcm", "a1", "a1", 1.0),
    ("bcm", "a2", "a2", 1.0),
    ("hcm", "m", "m", 0.5),
    ("hcm", "Ix", "Ix", 0.5),
    ("hcm", "m1", "mf", 1.0),
    ("hcm", "k", "kf", 1.0),
    ("hcm", "c", "cf", 1.0),
    ("hcm", "kt", "ktf", 1.0),
    ("hcm", "kR", "kR", 1.0),
    ("hcm", "b1", "b1", 1.0),
    ("hcm", "w", "w", 1.0),
];

/// Section 4.4: the bicycle's and the half car's inputs against the full car's.
fn inputs_across(w: &mut Writer, fcm: &Study, parts: &[&Study]) -> R<()> {
    w.h(3, "4.4 The models' inputs against the full car's");
    let mut rows = Vec::new();
    let mut off = Vec::new();
    for (model, name, of, share) in COUNTERPARTS {
        let Some(st) = parts.iter().find(|s| s.model.name == model) else {
            continue;
        };
        let v = st.param(name)?;
        let full = fcm.param(of)?;
        let expected = share * full;
        let agrees = (v - expected).abs() <= 1e-9 * expected.abs().max(v.abs());
        let unit = st
            .model
            .param_index(name)
            .map(|i| st.model.params[i].unit.clone())
            .unwrap_or_default();
        let from = if share == 1.0 {
            format!("{of} = {}", num(full))
        } else {
            format!("{} × {of} = {}", num(share), num(expected))
        };
        rows.push(vec![
            format!("`{model}`"),
            format!("`{name}`"),
            format!("{} {unit}", num(v)).trim_end().to_string(),
            from,
            if agrees { "yes" } else { "**no**" }.to_string(),
        ]);
        if !agrees {
            let doc = st
                .model
                .param_index(name)
                .map(|i| st.model.params[i].doc.trim_end_matches('.').to_lowercase())
                .unwrap_or_default();
            let should = if share == 1.0 {
                format!("the full car's {}", fcm.quote(of)?)
            } else {
                format!(
                    "{} × the full car's {} is {} {unit}",
                    num(share),
                    fcm.quote(of)?,
                    num(expected)
                )
            };
            off.push(format!(
                "`{model}`'s {} ({doc}), but {should}",
                st.quote(name)?
            ));
        }
    }
    w.p(&format!(
        "The bicycle and the roll half car stand for parts of the full car (the half car \
         for its front half, which has the anti-roll bar); their parameters are read from \
         their own files. Against the full car `{}`:",
        fcm.model.name
    ));
    w.table(
        "inputs_across",
        "Inputs of the bicycle and half car against the full car's",
        &md_table(
            &["model", "parameter", "value", "from the full car", "agrees"],
            &rows,
        )
        .replacen(
            "|:---|---:|---:|---:|---:|",
            "|:---|:---|---:|---:|:---|",
            1,
        ),
        true,
    )?;
    if off.is_empty() {
        w.p("The inputs agree: the smaller models are parts of the full car.");
    } else {
        w.p(&format!(
            "The models disagree on {} input{}: {}. Their sections compute what their own \
             files say; comparisons of their numbers with the full car's carry these \
             differences.",
            off.len(),
            if off.len() == 1 { "" } else { "s" },
            off.join("; ")
        ));
    }
    Ok(())
}

#[allow(clippy::too_many_lines)]
fn full(w: &mut Writer, o: &ReportOptions, st: &Study, claims: &mut Vec<Claim>) -> R<()> {
    w.h(2, "4 Full car");
    let wb = st.wheelbase();
    w.p(
        "Model `fcm` (thesis section 3.3, front anti-roll bar with the better model): body \
         heave `x`, roll `phi`, pitch `theta`; wheels `x1` front-left, `x2` front-right, \
         `x3` rear-left, `x4` rear-right on roads `y1..y4`. Parameters:",
    );
    w.p(&st.defaults_table());
    let (values, l) = st.at(&[])?;
    w.table("fcm_modes", "Full car: modes", &st.modes_table()?, true)?;
    let body = ["x", "phi", "theta"];
    let wheels = ["x1", "x2", "x3", "x4"];
    let all: Vec<&str> = body.iter().chain(&wheels).copied().collect();

    w.h(3, "4.1 Symmetric and one-sided steps");
    let sym = step_resp(&l, &["y1", "y2", "y3", "y4"], STEP, &all, 3.0, o.dt)?;
    let left = step_resp(&l, &["y1", "y3"], STEP, &all, 3.0, o.dt)?;
    let fl = step_resp(&l, &["y1"], STEP, &all, 3.0, o.dt)?;
    w.figure(
        "fcm_steps",
        &format!("Full car: {STEP} m step under all four wheels, under the left side, and under the front-left wheel"),
        &[
            chart_of("fcm: all four wheels, heave and pitch", "x (m), theta (rad)", &sym, &["x", "theta"]),
            chart_of("fcm: left side, body", "x (m), phi, theta (rad)", &left, &body),
            chart_of("fcm: left side, wheels", "wheels (m)", &left, &wheels),
            chart_of("fcm: front-left wheel, body", "x (m), phi, theta (rad)", &fl, &body),
        ],
    )?;
    let t = step_table(
        &l,
        &[
            ("all four", &["y1", "y2", "y3", "y4"]),
            ("left side", &["y1", "y3"]),
            ("front-left", &["y1"]),
        ],
        &all,
    )?;
    w.table(
        "fcm_step",
        &format!(
            "Full car: step metrics ({STEP} m) of body heave, roll, pitch and every wheel ({})",
            dashes()
        ),
        &t,
        true,
    )?;

    w.h(3, "4.2 Pulses, bumps and random roads");
    let cases: [(&str, &str, f64, f64, Tracks); 5] = [
        (
            "pulse (cleat 0.05 m x 0.5 m), both sides",
            "cleat:h=0.05,l=0.5,x0=1",
            10.0,
            4.0,
            Tracks::Identical,
        ),
        (
            "pulse under the left side only",
            "cleat:h=0.05,l=0.5,x0=1,track=left",
            10.0,
            4.0,
            Tracks::Identical,
        ),
        (
            "IRC speed breaker",
            "irc:x0=1",
            V_IRC,
            4.0,
            Tracks::Identical,
        ),
        (
            "ISO 8608 class C, coherent tracks",
            "iso8608:C",
            V_RANDOM,
            T_RANDOM,
            Tracks::Coherent,
        ),
        (
            "ISO 8608 class C, independent tracks",
            "iso8608:C",
            V_RANDOM,
            T_RANDOM,
            Tracks::Independent,
        ),
    ];
    let outs = [
        "x",
        "phi",
        "theta",
        "x1",
        "x2",
        "x3",
        "x4",
        "body_acc",
        "roll_acc",
        "pitch_acc",
    ];
    let mut rows = Vec::new();
    let mut charts = Vec::new();
    for (label, spec, v, dur, tr) in cases {
        let (r, _) = road_resp(st, &values, &l, spec, v, dur, tr, &outs, o)?;
        let mut row = vec![label.to_string(), sig(v), window(dur)];
        for n in ["x", "phi", "theta"] {
            row.push(sig(peak(&r, n)));
        }
        for n in ["body_acc", "roll_acc", "pitch_acc"] {
            row.push(sig(rms(&r, n)));
        }
        row.push(
            wheels
                .iter()
                .map(|n| sig(peak(&r, n)))
                .collect::<Vec<_>>()
                .join(" / "),
        );
        rows.push(row);
        charts.push(chart_of(
            &format!("fcm: {label}"),
            "x (m), phi, theta (rad)",
            &r,
            &body,
        ));
    }
    let t = md_table(
        &[
            "input",
            "speed (m/s)",
            "run, the r.m.s. window (s)",
            "peak x (m)",
            "peak phi (rad)",
            "peak theta (rad)",
            "r.m.s. body acc. (m/s^2)",
            "r.m.s. roll acc. (rad/s^2)",
            "r.m.s. pitch acc. (rad/s^2)",
            "peak x1 / x2 / x3 / x4 (m)",
        ],
        &rows,
    );
    w.table("fcm_roads", "Full car: road inputs", &t, true)?;
    w.figure(
        "fcm_roads",
        "Full car: heave, roll and pitch over the road inputs",
        &charts,
    )?;

    w.h(3, "4.3 A single bump at several speeds");
    let speeds = BUMP_KMH.map(|k| k / 3.6);
    let mut rows = Vec::new();
    let mut ch = Chart::new("fcm: pitch over the IRC breaker", "t (s)", "theta (rad)");
    let mut pitch = Vec::new();
    for v in speeds {
        let dur = (IRC_LENGTH + wb + 1.0) / v + 2.0;
        let (r, _) = road_resp(
            st,
            &values,
            &l,
            "irc:x0=0.5",
            v,
            dur,
            Tracks::Identical,
            &outs,
            o,
        )?;
        pitch.push(peak(&r, "theta"));
        let mut row = vec![sig(v * 3.6)];
        for n in ["x", "theta", "body_acc", "pitch_acc"] {
            row.push(sig(peak(&r, n)));
        }
        row.push(
            wheels
                .iter()
                .map(|n| sig(peak(&r, n)))
                .collect::<Vec<_>>()
                .join(" / "),
        );
        rows.push(row);
        ch = ch.line(
            &format!("{} km/h", sig(v * 3.6)),
            &r.t,
            r.column("theta").unwrap_or(&[]),
        );
    }
    let t = md_table(
        &[
            "speed (km/h)",
            "peak x (m)",
            "peak theta (rad)",
            "peak body acc. (m/s^2)",
            "peak pitch acc. (rad/s^2)",
            "peak x1 / x2 / x3 / x4 (m)",
        ],
        &rows,
    );
    w.table(
        "fcm_speeds",
        "Full car: the IRC breaker at several speeds",
        &t,
        true,
    )?;
    w.figure(
        "fcm_speeds",
        &format!(
            "Full car: pitch over the IRC breaker at {} km/h",
            params(&BUMP_KMH)
        ),
        &[ch],
    )?;
    // Rigid-body and geometry check: a symmetric step must not roll.
    let s_roll = info(&l, &["y1", "y2", "y3", "y4"], STEP, "phi")?;
    let s_heave = info(&l, &["y1", "y2", "y3", "y4"], STEP, "x")?;
    claims.push(
        ClaimSpec {
        claim: "A symmetric road input excites heave and pitch but no roll; a one-sided one excites roll".into(),
        source: "thesis §3.3, §4.1".into(),
        evidence: format!(
            "step under all four wheels: peak heave {} m, peak roll {} rad; under the left side: peak roll {} rad",
            sig(s_heave.peak),
            sig(s_roll.peak),
            sig(peak(&left, "phi"))
        ),
        required: vec![Check::less(s_roll.peak, 1e-9), Check::less(1e-3, peak(&left, "phi"))],
        supporting: vec![],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(3.84342), "3.843");
        assert_eq!(sig(27.98), "27.98");
        assert_eq!(sig(0.000123456), "1.235e-4");
        assert_eq!(sig(150000.0), "150000");
        assert_eq!(sig(0.0), "0");
    }

    #[test]
    fn errors_are_typed_with_their_causes() {
        use std::error::Error as _;
        let dir = std::env::temp_dir().join(format!("sprung-report-err-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut o = ReportOptions::new(&dir, dir.join("out"));
        o.dt = 0.0;
        assert!(matches!(run(&o), Err(ReportError::Dt(x)) if x == 0.0));
        // An output path that is a file.
        let file = dir.join("a-file");
        std::fs::write(&file, "x").unwrap();
        let o = ReportOptions::new(&dir, &file);
        let e = run(&o).unwrap_err();
        assert!(
            matches!(&e, ReportError::NotAFolder(p) if *p == file),
            "{e:?}"
        );
        assert!(e.to_string().contains("exists and is not a folder"));
        // A folder without the models: the model error, rendered, with no source of its own.
        let o = ReportOptions::new(dir.join("no-models"), dir.join("out2"));
        let e = run(&o).unwrap_err();
        assert!(matches!(e, ReportError::Model(_)), "{e:?}");
        // An I/O cause stays reachable through `source()`.
        let e = io(&file, "read")(std::io::Error::other("boom"));
        assert_eq!(e.source().map(|s| s.to_string()), Some("boom".into()));
        assert!(e.to_string().ends_with("cannot read: boom"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
