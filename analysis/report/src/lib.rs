//! # sprung-report: the reports of `sprung report`, written into a folder
//!
//! Two studies, one install protocol (module `install`, below):
//! - [`run`], the thesis study on the corrected models (`sprung report`): it loads
//!   `qcm`, `qcm-tyre-damping`, `bcm`, `hcm`, `fcm` and the two nonlinear models from a
//!   models folder, derives each once, and writes the study (module `thesis`);
//! - [`run_models`], the study of any model (`sprung report MODEL...`): one section per
//!   model file with its named modes, frequency responses from every input to every
//!   output, step responses and their metrics, ISO 8608 classes B-D and ISO 2631
//!   comfort at a stated speed, the nonlinear road cases of a model with nonlinear
//!   elements and a sensitivity table (module `any`), every name read from the model.
//!
//! The crate sits above `analysis` (which keeps the analyses) and draws nothing of its
//! own: the figures are `sprung_analysis::plot` charts and `sprung_analysis::figures` Bode and PSD
//! plots. A report folder holds:
//! - `index.md`: the study, section by section, with every table inline (or linked when
//!   long) and every figure linked;
//! - `tables/*.md`: the tables;
//! - `figures/*.svg`: the figures;
//! - `.sprung-report` ([`MARKER`]): the list of the files above, which marks the folder
//!   as a report.
//!
//! A new section of the thesis study is a function in `thesis/` called from
//! `thesis::build`, itself one function per subsection; a new subsection of the study of
//! any model is a function in `any.rs` called from its `section`. Shared here: the
//! `Writer` of tables and figures, `Study` (a model derived once, evaluated at any
//! overrides), the step and road-run helpers and the number formats ([`sig`]).
//!
//! The thesis study: every number in the text is computed in the run from the models read (parameter
//! values by name from each model's defaults, outputs by name). One file per section
//! (`quarter`, `bicycle`, `half`, `full`, `beyond`), one function per subsection; the road-input tables declare their
//! cases (`RoadCase`) and the figures their columns show (`Fig`), run them all, then
//! render the table and figures from the runs; the parameter studies (a grid over two
//! parameters, parameters one at a time, step-response overlays) are declared the same
//! way (`study`: each parameter with its factors of the model's value, the figures to
//! compute, read back by parameter and figure). The claims are data
//! (`claims::ClaimSpec`): predicates over computed figures (`claims::Check`), and one
//! rule turns the predicates that hold into the verdict, never written in advance. Modes
//! are named by what moves ([`sprung_analysis::labels::mode_name`]).
//!
//! Writing the folder (the install protocol). Every file goes through the one write
//! path, [`sprung_write`]; the folder is written by one run at a time:
//! 1. The output path is looked at first, read-only: a file, a non-empty folder that is
//!    not a report (without [`ReportOptions::force`]), or a `figures/` or `tables/` that is
//!    a link or not a folder, is refused before anything is written.
//! 2. The folder is created if absent (and removed again if the run then fails), and
//!    locked: std's `File::try_lock` on [`LOCK`] inside it, which the kernel releases when
//!    the process dies. A second run while the first holds it is refused at once (exit 1).
//!    The lock file is deleted when the run ends.
//! 3. Under the lock, before anything else: a [`JOURNAL`] left by a killed run is carried
//!    out to its end (step 6); then the leftovers of killed runs are deleted: only entries
//!    of the folder itself named as this code names them (a staging folder
//!    `.sprung-report-stage-` or a temporary file `.sprung-tmp-`, each with 16 random
//!    letters and digits). The folder is then looked at again (step 1).
//! 4. The report is built in a new staging folder of a random name inside the folder
//!    (so on the same file system: every later step is a rename, never a copy). A failure
//!    deletes the staging folder and leaves the folder as it was.
//! 5. A file where the report writes one that the previous report did not write (not
//!    listed in its [`MARKER`]) is refused, as is a link or special file there, before
//!    anything is moved. Then the journal is written (atomically): the staging folder, the
//!    files to move in, the previous report's files it no longer writes. Writing it is the
//!    commit point: before it the folder holds the previous report whole; after it, the
//!    new one is installed, by this run or the next.
//! 6. Carrying out the journal (each step can be done again): every file still in the
//!    staging folder is renamed onto its place (replacing the previous report's file),
//!    the listed files of the previous report are deleted, the marker is written listing
//!    the new files, the staging folder and then the journal are deleted.
//!
//! So a kill at any instant leaves the previous report whole, or a journal that the next
//! run completes before it does anything else; only files listed in the previous report's
//! marker are ever deleted or overwritten, a non-empty folder that is not a report needs
//! [`ReportOptions::force`], and even then no file of its own is overwritten. A link
//! where a subfolder `figures/` or `tables/` goes is refused, never followed.
//!
//! Conventions of the study: road steps of 0.1 m; a vehicle speed of 10 m/s unless a
//! speed is given; the IRC speed breaker at its design speed of 25 km/h (6.94 m/s);
//! ISO 8608 roads at their class mean PSD with seed 1; time step 1 ms (exact ZOH).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use sprung_analysis::lti::Lti;
use sprung_analysis::plot::{self, Chart};
use sprung_analysis::road::{self, Tracks};
use sprung_analysis::sim::{self, Grid, Method, Response, RoadRun};
use sprung_analysis::stepinfo::{self, Metric, StepInfo, StepOptions};
use sprung_analysis::sweep::{self, SweepSpec, Vary};

mod any;
mod install;
mod thesis;
pub use any::{run_models, ModelsOptions, ACTUATOR_STEP, DEFAULT_SPEED, SENSITIVITY};
use install::TITLE;
pub use install::{JOURNAL, LOCK, MARKER};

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
    #[error("time step {v0}: expected 0 < dt <= 0.01 s", v0 = sprung_exact::fmt::num(*.0))]
    Dt(f64),
    /// A model file or its parameter values are bad (rendered with their places).
    #[error("{}", .0.render())]
    Model(sprung_dsl::Diagnostics),
    /// A vehicle speed that is not positive.
    #[error("speed {v0}: expected a positive speed (m/s)", v0 = sprung_exact::fmt::num(*.0))]
    Speed(f64),
    /// A study of models with no model.
    #[error("no model given; expected one or more model files")]
    NoModels,
    /// An analysis of a model refused it (a frequency response, comfort).
    #[error("{file}: error: {message}")]
    Analysis {
        /// The model file.
        file: String,
        /// The cause.
        message: String,
    },
    /// A model's derivation failed.
    #[error(transparent)]
    Derive(#[from] sprung_derivation::Error),
    /// A model's numbers are unusable.
    #[error("{file}: {source}")]
    Numeric {
        /// The model file.
        file: String,
        /// The cause.
        #[source]
        source: sprung_derivation::NumericError,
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
        source: sprung_analysis::modes::ModesError,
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
    Lti(#[from] sprung_analysis::lti::LtiError),
    /// Step metrics failed.
    #[error(transparent)]
    Step(#[from] sprung_analysis::stepinfo::StepError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] sprung_analysis::sim::SimError),
    /// A sweep failed.
    #[error(transparent)]
    Sweep(#[from] sprung_analysis::sweep::SweepError),
    /// A road spec failed.
    #[error(transparent)]
    Road(#[from] sprung_analysis::road::RoadError),
    /// A nonlinear simulation failed.
    #[error(transparent)]
    Nonlinear(#[from] sprung_analysis::nonlinear::NlError),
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
    /// A file could not be written, or its target is refused (a link, a special file), or
    /// another run holds the folder's lock.
    #[error(transparent)]
    File(#[from] sprung_write::WriteError),
    /// The output path is a file.
    #[error("{}: exists and is not a folder; expected a folder for the report", .0.display())]
    NotAFolder(PathBuf),
    /// A subfolder of the report (`figures/`, `tables/`) that is a link or not a folder.
    #[error("{}: is {what}; expected a folder of the report's own (a link is never followed)", path.display())]
    Subfolder {
        /// The subfolder.
        path: PathBuf,
        /// `a symbolic link`, `not a folder`.
        what: &'static str,
    },
    /// A journal that is not one this code writes.
    #[error("{}: cannot be read as the journal of a sprung report ({why}); expected it out of the way", path.display())]
    Journal {
        /// The journal.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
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

/// Runs the thesis study and writes the folder `o.out`, by the install protocol of the
/// crate docs: the report is built in a staging folder inside the output folder, under
/// the folder's lock, and moved into place through a journal, so that a failing run (a
/// bad model, an I/O error) leaves the folder as it was and a killed one leaves the
/// previous report whole or an install the next run finishes. Only files listed in the
/// previous [`MARKER`] are ever deleted or overwritten.
///
/// # Errors
/// A time step out of range, a missing or invalid model, an I/O error, an output path
/// that is a file, a non-empty folder that is not a report (without `force`), a file in
/// the way that the report did not write, a linked `figures/` or `tables/`, another run
/// holding the folder ([`sprung_write::WriteError::Locked`]); the output folder is then
/// left as it was.
pub fn run(o: &ReportOptions) -> Result<ReportSummary, ReportError> {
    if !(o.dt > 0.0 && o.dt <= 0.01) {
        return Err(ReportError::Dt(o.dt));
    }
    let (files, claims) = install::install(&o.out, o.force, |w| thesis::build(w, o))?;
    Ok(ReportSummary { files, claims })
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
    sprung_analysis::stepinfo::fmt_g(v)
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
        plot::save(charts, &self.dir.join(&rel), false)?;
        let _ = writeln!(self.md, "![{caption}]({rel})\n\n*{caption}*\n");
        self.files.push(rel);
        Ok(())
    }

    /// A figure drawn elsewhere as SVG text (a Bode plot, a PSD), written and linked.
    fn svg(&mut self, name: &str, caption: &str, svg: &str) -> R<()> {
        let rel = format!("figures/{name}.svg");
        sprung_write::write(&self.dir.join(&rel), svg.as_bytes(), false)?;
        let _ = writeln!(self.md, "![{caption}]({rel})\n\n*{caption}*\n");
        self.files.push(rel);
        Ok(())
    }

    fn table(&mut self, name: &str, caption: &str, table: &str, inline: bool) -> R<()> {
        let rel = format!("tables/{name}.md");
        let text = format!("{caption}\n\n{table}");
        sprung_write::write(&self.dir.join(&rel), text.as_bytes(), false)?;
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
    model: sprung_dsl::Model,
    d: sprung_derivation::Derivation,
}

impl Study {
    fn load(dir: &Path, file: &str) -> R<Study> {
        Study::load_path(&dir.join(file))
    }

    /// A model file, loaded and derived.
    fn load_path(path: &Path) -> R<Study> {
        let model = sprung_dsl::load(path).map_err(ReportError::Model)?;
        let d = sprung_derivation::derive(&model)?;
        Ok(Study { model, d })
    }

    fn numeric(&self, set: &[(&str, f64)]) -> R<sprung_derivation::Numeric> {
        let ov: Vec<(String, f64)> = set.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        let values = self.model.values_with(&ov).map_err(ReportError::Model)?;
        sprung_derivation::Numeric::new(&self.d, &values).map_err(|source| ReportError::Numeric {
            file: self.model.file.clone(),
            source,
        })
    }

    fn at(&self, set: &[(&str, f64)]) -> R<(Vec<f64>, Lti)> {
        let num = self.numeric(set)?;
        Ok((
            num.values.clone(),
            sprung_analysis::lti_from_parts(&self.model, &self.d, &num),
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

    /// The unit of a parameter as the model writes it (empty when it has none or no
    /// such parameter).
    fn unit(&self, name: &str) -> String {
        self.model
            .param_index(name)
            .map(|i| self.model.params[i].unit.clone())
            .unwrap_or_default()
    }

    /// `name = value unit`, the value as the model file writes it (`ms = 500 kg`).
    fn quote(&self, name: &str) -> R<String> {
        let v = self.param(name)?;
        Ok(format!("{name} = {} {}", num(v), self.unit(name))
            .trim_end()
            .to_string())
    }

    /// The static tyre load at the model's values, N: the static deflection under gravity
    /// solves `K q0 = g * gravity` (the model's own gravitational acceleration when it
    /// declares `gravity = ...`, else standard gravity [`sprung_analysis::comfort::G`]), and each
    /// tyre carries its stiffness times its static compression; the loads of all the
    /// model's tyres summed (the wheel load of a quarter car, which has one tyre).
    fn static_tyre_load(&self) -> R<f64> {
        use sprung_analysis::vehicle::{ElementKind, Var};
        let num = self.numeric(&[])?;
        let g = self
            .d
            .g_accel
            .as_ref()
            .map_or(sprung_analysis::comfort::G, |g| g.eval(&num.values));
        let car = sprung_analysis::vehicle_from_parts(&self.model, &self.d, &num);
        let q0 = car
            .static_deflection(g)
            .ok_or_else(|| ReportError::Numeric {
                file: self.model.file.clone(),
                source: sprung_derivation::NumericError::NoEquilibrium,
            })?;
        Ok(car
            .elements
            .iter()
            .filter(|e| e.kind == ElementKind::Tyre)
            .map(|e| {
                // Extension positive, the road at rest: the compression is minus the
                // stretch at the static deflection.
                let stretch: f64 = e
                    .stretch
                    .iter()
                    .map(|(v, a)| match v {
                        Var::Coord(i) => a * q0[*i],
                        Var::Road(_) => 0.0,
                    })
                    .sum();
                e.stiffness.unwrap_or(0.0) * -stretch
            })
            .sum())
    }

    /// The distance from the front-most to the rear-most road input at the model's
    /// values (the wheelbase the road delays use), m.
    fn wheelbase(&self) -> f64 {
        sprung_analysis::placement(&self.model, &self.model.defaults())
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
    fn modes(&self, set: &[(&str, f64)]) -> R<Vec<sprung_analysis::modes::Mode>> {
        let num = self.numeric(set)?;
        let labels = sprung_analysis::labels::coord_labels(&sprung_analysis::vehicle_from_parts(
            &self.model,
            &self.d,
            &num,
        ));
        let modes = sprung_analysis::modes::modes_of(&num.m, &num.k, &num.a, &labels, false)
            .map_err(|source| ReportError::Modes {
                file: self.model.file.clone(),
                source,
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
                let e = |m: &sprung_analysis::modes::Mode| m.energy.get(c).copied().unwrap_or(0.0);
                e(a).total_cmp(&e(b))
            })
            .map(|m| (m.frequency_hz, m.damping_ratio.unwrap_or(f64::NAN)))
            .ok_or_else(|| ReportError::NoMode {
                file: self.model.file.clone(),
                coord: coord.to_string(),
            })
    }

    /// The modes table at the model's values: each mode named by what moves
    /// ([`sprung_analysis::labels::mode_name`]), its frequency and damping ratio (MATLAB `damp`),
    /// and the coordinates holding most of its kinetic energy.
    fn modes_table(&self) -> R<String> {
        let car = sprung_analysis::vehicle_from_parts(&self.model, &self.d, &self.numeric(&[])?);
        let rows: Vec<Vec<String>> = self
            .modes(&[])?
            .iter()
            .map(|m| {
                let name =
                    sprung_analysis::labels::mode_name(&car, &m.energy, &m.shape, &m.phase_deg);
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

/// The step metrics of the report's step tables.
const STEP_METRICS: [Metric; 6] = [
    Metric::RiseTime,
    Metric::SettlingTime,
    Metric::Overshoot,
    Metric::Peak,
    Metric::PeakTime,
    Metric::SteadyState,
];

/// The step-metrics table of a model: one row per (step case, output), each case a set of
/// road inputs stepped together by [`STEP`], a column per metric (headed by
/// [`metric_head`]; the overshoot left out where the final value is near zero,
/// [`overshoot`]). With several cases the first column names the case.
fn step_table(
    l: &Lti,
    cases: &[(&str, &[&str])],
    outputs: &[&str],
    metrics: &[Metric],
) -> R<String> {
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
    let named = cases.len() > 1;
    let largest = largest_finals(runs.iter().map(|(_, _, u, s)| (u.as_str(), s)));
    let rows = runs
        .iter()
        .map(|(what, n, unit, s)| {
            let mut row = Vec::new();
            if named {
                row.push(what.clone());
            }
            row.push(format!("`{n}` ({unit})"));
            row.extend(metrics.iter().map(|m| match m {
                Metric::Overshoot => overshoot(s, unit, &largest),
                _ => opt(s.get(*m)),
            }));
            row
        })
        .collect::<Vec<_>>();
    let mut head: Vec<String> = Vec::new();
    if named {
        head.push("step under".into());
    }
    head.push("output".into());
    // Mixed outputs in one column: the unit is in each row's output.
    head.extend(metrics.iter().map(|m| metric_head(*m, "")));
    let h: Vec<&str> = head.iter().map(String::as_str).collect();
    Ok(md_table(&h, &rows))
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

/// The report's run over a road: its time step and seed, the exact ZOH.
fn road_run(o: &ReportOptions, speed: f64, duration: f64, tracks: Tracks) -> RoadRun {
    RoadRun {
        grid: Grid {
            dt: o.dt,
            duration,
            method: Method::Zoh,
        },
        speed,
        seed: o.seed,
        tracks,
    }
}

/// The response of outputs `outs` to the road `spec` at `speed`.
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
) -> R<Response> {
    let r = road::parse(spec)?;
    let run = road_run(o, speed, duration, tracks);
    let oi = idx(lti, outs)?;
    Ok(sim::simulate_road(
        &sprung_analysis::placement(&st.model, values),
        lti,
        &r,
        &oi,
        &run,
    )?)
}

/// As [`road_resp`], with the road heights under each input (for the figures).
#[allow(clippy::too_many_arguments)]
fn road_resp_heights(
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
    let run = road_run(o, speed, duration, tracks);
    let oi = idx(lti, outs)?;
    let place = sprung_analysis::placement(&st.model, values);
    let resp = sim::simulate_road(&place, lti, &r, &oi, &run)?;
    let h = sim::road_heights(&place, &sprung_analysis::road_names(&st.model), &r, &run)?;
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

/// A road run that a section declares: what its table calls it, the road spec, the
/// speed (m/s), the duration (s: the run from rest, the window of its r.m.s. values)
/// and the tracks.
#[derive(Debug, PartialEq)]
struct RoadCase {
    label: &'static str,
    spec: &'static str,
    speed: f64,
    duration: f64,
    tracks: Tracks,
}

/// A figure of a run that a table column shows.
#[derive(Clone, Copy)]
enum Fig {
    /// Largest `|y|` of an output.
    Peak(&'static str),
    /// r.m.s. of an output over the run.
    Rms(&'static str),
    /// The peaks of several outputs, ` / `-separated.
    Peaks(&'static [&'static str]),
    /// Largest `|y|` of an output divided by a reference (a static load).
    PeakPer(&'static str, f64),
}

impl Fig {
    /// The outputs the figure reads.
    fn outputs(self) -> Vec<&'static str> {
        match self {
            Fig::Peak(n) | Fig::Rms(n) | Fig::PeakPer(n, _) => vec![n],
            Fig::Peaks(ns) => ns.to_vec(),
        }
    }

    /// The figure of a run, as the table shows it.
    fn cell(self, r: &Response) -> String {
        match self {
            Fig::Peak(n) => sig(peak(r, n)),
            Fig::Rms(n) => sig(rms(r, n)),
            Fig::PeakPer(n, by) => sig(peak(r, n) / by),
            Fig::Peaks(ns) => ns
                .iter()
                .map(|n| sig(peak(r, n)))
                .collect::<Vec<_>>()
                .join(" / "),
        }
    }
}

/// The runs of declared road cases on one model at its values, computed before any
/// table or figure is rendered from them: each case with its response (of every
/// output the columns and `extra` read) and the road heights.
fn run_cases(
    st: &Study,
    cases: &[RoadCase],
    cols: &[(&str, Fig)],
    extra: &[&str],
    o: &ReportOptions,
) -> R<Vec<(Response, Response)>> {
    let (values, l) = st.at(&[])?;
    let mut outs: Vec<&str> = Vec::new();
    for n in cols
        .iter()
        .flat_map(|(_, f)| f.outputs())
        .chain(extra.iter().copied())
    {
        if !outs.contains(&n) {
            outs.push(n);
        }
    }
    cases
        .iter()
        .map(|c| {
            road_resp_heights(
                st, &values, &l, c.spec, c.speed, c.duration, c.tracks, &outs, o,
            )
        })
        .collect()
}

/// The table of road runs: the case's label (and with `spec` its road spec), speed and
/// run, then the declared columns.
fn cases_table(
    cases: &[RoadCase],
    runs: &[(Response, Response)],
    cols: &[(&str, Fig)],
    spec: bool,
) -> String {
    let mut head = vec!["input"];
    if spec {
        head.push("spec");
    }
    head.extend(["speed (m/s)", "run, the r.m.s. window (s)"]);
    head.extend(cols.iter().map(|(h, _)| *h));
    let rows: Vec<Vec<String>> = cases
        .iter()
        .zip(runs)
        .map(|(c, (r, _))| {
            let mut row = vec![c.label.to_string()];
            if spec {
                row.push(format!("`{}`", c.spec));
            }
            row.extend([sig(c.speed), window(c.duration)]);
            row.extend(cols.iter().map(|(_, f)| f.cell(r)));
            row
        })
        .collect();
    md_table(&head, &rows)
}

/// The table of road runs told apart by one thing (the tracks of one road, the speed
/// over one bump): each run's label under the heading `first`, then the declared
/// columns.
fn labelled_table(
    first: &str,
    labels: &[String],
    runs: &[(Response, Response)],
    cols: &[(&str, Fig)],
) -> String {
    let mut head = vec![first];
    head.extend(cols.iter().map(|(h, _)| *h));
    let rows: Vec<Vec<String>> = labels
        .iter()
        .zip(runs)
        .map(|(label, (r, _))| {
            let mut row = vec![label.clone()];
            row.extend(cols.iter().map(|(_, f)| f.cell(r)));
            row
        })
        .collect();
    md_table(&head, &rows)
}

/// The IRC speed breaker at each of [`BUMP_KMH`], from 0.5 m ahead of the front wheel
/// until 2 s after the rear wheel (`wheelbase`, m) has left it.
fn bump_speeds(wheelbase: f64) -> R<Vec<RoadCase>> {
    let (_, irc_l) = irc_size()?;
    Ok(BUMP_KMH
        .iter()
        .map(|k| {
            let v = k / 3.6;
            RoadCase {
                label: "IRC speed breaker",
                spec: "irc:x0=0.5",
                speed: v,
                duration: (irc_l + wheelbase + 1.0) / v + 2.0,
                tracks: Tracks::Identical,
            }
        })
        .collect())
}

/// The response of the declared road case labelled `label` among `runs`.
fn run_of<'a>(
    cases: &[RoadCase],
    runs: &'a [(Response, Response)],
    label: &str,
) -> Option<&'a Response> {
    cases
        .iter()
        .zip(runs)
        .find(|(c, _)| c.label == label)
        .map(|(_, (r, _))| r)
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
    let mut head = sprung_analysis::present::param_heads(res);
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

const STEP: f64 = 0.1;
/// The vehicle speed of the road runs unless a speed is given, m/s.
const V_ROAD: f64 = 10.0;
/// Speed (m/s) and duration (s) of the runs on random roads; their r.m.s. values are
/// taken over the whole run, from rest at t = 0 to its end.
const V_RANDOM: f64 = 20.0;
const T_RANDOM: f64 = 20.0;
/// Design speed of the IRC:99 speed breaker, km/h, and in m/s.
const IRC_KMH: f64 = 25.0;
const V_IRC: f64 = IRC_KMH / 3.6;
/// The speeds of the studies of a bump at several speeds, km/h.
const BUMP_KMH: [f64; 4] = [10.0, 25.0, 40.0, 60.0];

/// Height and length of the IRC:99 speed breaker, m, as the road spec `irc` defines it.
fn irc_size() -> R<(f64, f64)> {
    Ok(match road::parse("irc")?.shape {
        road::Shape::Bumps { h, l, .. } => (h, l),
        _ => (f64::NAN, f64::NAN),
    })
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
    fn static_tyre_load_is_the_models_equilibrium() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models"));
        // No gravity declared: standard gravity carries both masses.
        let q = Study::load(dir, "qcm.sprung").unwrap();
        let (ms, mu) = (q.param("ms").unwrap(), q.param("mu").unwrap());
        let load = q.static_tyre_load().unwrap();
        assert!(
            (load - (ms + mu) * sprung_analysis::comfort::G).abs() < 1e-9 * load,
            "{load}"
        );
        // Its own `g`: the same load as the lift-off tyre's threshold.
        let nl = Study::load(dir, "qcm-nonlinear.sprung").unwrap();
        let ft0 = nl
            .numeric(&[])
            .unwrap()
            .nl
            .iter()
            .find_map(|e| match e.law {
                sprung_derivation::numeric::Law::LiftOff { ft0, .. } => Some(ft0),
                _ => None,
            })
            .unwrap();
        let load = nl.static_tyre_load().unwrap();
        assert!((load - ft0).abs() < 1e-9 * ft0, "{load} {ft0}");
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
