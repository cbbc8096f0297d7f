//! The study of any model: `sprung report MODEL... --out DIR`.
//!
//! [`run_models`] loads the model files a user gives, derives each once and writes one
//! section per model into the folder, through the same install protocol as the thesis
//! study (module `install`): named modes, the frequency responses from every input to
//! every output, step responses with their metrics, ISO 8608 classes B-D at a stated
//! speed with ISO 2631 comfort, the nonlinear road cases when the model has nonlinear
//! elements, and a sensitivity table (each base parameter at -10 % and +10 %). Every
//! name and number is read from the model: its inputs, outputs, coordinates, elements
//! and parameters; nothing assumes a wheel or a body of a given name.
//!
//! Each subsection is one function here (`about`, `modes`, `frequency_responses`,
//! `steps`, `random_roads`, `nonlinear_roads`, `sensitivity`), called in that order by
//! `section`; a new subsection is a function of the same shape called from there.

use std::fmt::Write as _;
use std::path::PathBuf;

use sprung_analysis::comfort::{self, ComfortOptions, TimeOptions, Weighting};
use sprung_analysis::frf;
use sprung_analysis::lti::Lti;
use sprung_analysis::modes;
use sprung_analysis::road;
use sprung_analysis::sim::{self, Response};
use sprung_analysis::stepinfo::Metric;
use sprung_analysis::vehicle::{OutputKind, Vehicle};

use crate::{
    chart_of, combined, idx, info, largest_finals, md_table, metric_head, num, opt, overshoot,
    road_run, sig, snap, ReportError, ReportOptions, ReportSummary, Study, Writer, R, STEP,
    STEP_METRICS,
};

/// The vehicle speed of the random-road and nonlinear-road runs unless one is given, m/s
/// (72 km/h; `sprung comfort`'s default too).
pub const DEFAULT_SPEED: f64 = 20.0;

/// The step of an actuator input in the step responses, in the input's unit (N).
pub const ACTUATOR_STEP: f64 = 1.0;

/// The relative change of each parameter in the sensitivity table.
pub const SENSITIVITY: f64 = 0.1;

/// The ISO 8608 classes of the random-road subsection.
const CLASSES: [&str; 3] = ["B", "C", "D"];

/// The class of the sensitivity table's comfort figures.
const SENSITIVITY_CLASS: &str = "C";

/// The frequency grid of the frequency responses: `sprung frf`'s default (0.1 to 100 Hz,
/// 200 log-spaced points), so that a peak here is the peak `sprung frf` reports.
const FRF_GRID: (f64, f64, usize) = (0.1, 100.0, 200);

/// Duration and time step of the ISO 2631 time simulation (VDV, MTVV), `sprung
/// comfort`'s defaults, s.
const COMFORT_TIME: (f64, f64) = (30.0, 0.002);

/// Options of the study of a user's models.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelsOptions {
    /// The model files, one section each, in this order.
    pub models: Vec<PathBuf>,
    /// Folder to write (as [`ReportOptions::out`]).
    pub out: PathBuf,
    /// Vehicle speed of the road runs, m/s.
    pub speed: f64,
    /// Time step of the simulations, s.
    pub dt: f64,
    /// Seed of the random roads.
    pub seed: u64,
    /// Write into a non-empty folder that is not a previous report (as
    /// [`ReportOptions::force`]).
    pub force: bool,
}

impl ModelsOptions {
    /// Defaults: [`DEFAULT_SPEED`], 1 ms, seed 1, no `force`.
    pub fn new(models: Vec<PathBuf>, out: impl Into<PathBuf>) -> ModelsOptions {
        ModelsOptions {
            models,
            out: out.into(),
            speed: DEFAULT_SPEED,
            dt: 1e-3,
            seed: 1,
            force: false,
        }
    }

    /// The shared helpers' options (time step, seed).
    fn run(&self) -> ReportOptions {
        let mut o = ReportOptions::new(PathBuf::new(), &self.out);
        o.dt = self.dt;
        o.seed = self.seed;
        o
    }
}

/// The study of the models `o.models`, written into `o.out` by the install protocol of
/// the crate docs (the same lock, journal and marker as the thesis study).
///
/// # Errors
/// No model, a time step or speed out of range, a model that fails to load (its
/// diagnostics, located), an analysis that fails on a model, and the output folder's
/// refusals of [`crate::run`]; the output folder is then left as it was.
pub fn run_models(o: &ModelsOptions) -> Result<ReportSummary, ReportError> {
    if !(o.dt > 0.0 && o.dt <= 0.01) {
        return Err(ReportError::Dt(o.dt));
    }
    if !(o.speed > 0.0 && o.speed.is_finite()) {
        return Err(ReportError::Speed(o.speed));
    }
    if o.models.is_empty() {
        return Err(ReportError::NoModels);
    }
    // Every model loads before the folder is touched.
    let studies = o
        .models
        .iter()
        .map(|p| Study::load_path(p))
        .collect::<R<Vec<_>>>()?;
    let (files, ()) = crate::install::install(&o.out, o.force, |w| build(w, o, &studies))?;
    Ok(ReportSummary {
        files,
        claims: Vec::new(),
    })
}

/// The title of the study of a user's models.
const TITLE: &str = "Vibration study of the models";

fn build(w: &mut Writer, o: &ModelsOptions, studies: &[Study]) -> R<()> {
    w.h(1, TITLE);
    let names: Vec<String> = studies
        .iter()
        .map(|s| format!("`{}` ({})", s.model.name, s.model.file))
        .collect();
    w.p(&format!(
        "Generated by `sprung report` from {}: every number and figure below is computed \
         in this run from the exact Lagrange derivation of each model at its parameter \
         values; names of coordinates, inputs, outputs and elements are the model's. \
         Conventions: displacements from static equilibrium; modes as MATLAB `damp` \
         (frequency |lambda|/2 pi, damping ratio -Re/|lambda|), named by what moves; \
         frequency responses on {} log-spaced frequencies from {} to {} Hz (as `sprung \
         frf`); steps at t = 0 from rest of {STEP} m for a road and {} in its unit for an \
         actuator, one input at a time (a road's velocity input stays 0, as in `sprung \
         stepinfo`), metrics as MATLAB `stepinfo`; random roads ISO 8608 at the class \
         mean PSD, vehicle speed {} m/s, the tracks of `sprung comfort`, r.m.s. values by \
         the spectral method, ISO 2631-1 weighting Wk and VDV from a {} s simulation at dt \
         = {} s with seed {}; simulations by the exact zero-order hold at dt = {} s (the \
         nonlinear ones adaptive, sampled every {} s).",
        names.join(", "),
        FRF_GRID.2,
        num(FRF_GRID.0),
        num(FRF_GRID.1),
        num(ACTUATOR_STEP),
        num(o.speed),
        num(COMFORT_TIME.0),
        num(COMFORT_TIME.1),
        o.seed,
        o.dt,
        o.dt,
    ));
    for (i, st) in studies.iter().enumerate() {
        section(w, o, st, i + 1)?;
    }
    Ok(())
}

/// A file-name stem for model `n` (`m1_qcar`): the number keeps two models of one name
/// apart, the name is the model's with anything but letters, digits, `_` and `-` as `_`.
fn stem(st: &Study, n: usize) -> String {
    let name: String = st
        .model
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("m{n}_{name}")
}

/// The section of one model: one function per subsection.
fn section(w: &mut Writer, o: &ModelsOptions, st: &Study, n: usize) -> R<()> {
    let numeric = st.numeric(&[])?;
    let car = sprung_analysis::vehicle_from_parts(&st.model, &st.d, &numeric);
    about(w, st, &car, n)?;
    let base = modes(w, st, &car, n)?;
    frequency_responses(w, st, &car, n)?;
    steps(w, o, st, &car, &base, n)?;
    random_roads(w, o, st, &car, n)?;
    let mut sub = 5;
    if numeric.is_nonlinear() {
        nonlinear_roads(w, o, st, &car, n)?;
        sub += 1;
    }
    sensitivity(w, o, st, &base, n, sub)
}

/// The model: what it is, its parameters, coordinates, inputs and outputs.
fn about(w: &mut Writer, st: &Study, car: &Vehicle, n: usize) -> R<()> {
    w.h(2, &format!("{n} {}", st.model.name));
    let mut s = format!("Model `{}` from `{}`", st.model.name, st.model.file);
    let doc = st
        .model
        .doc
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    if !doc.is_empty() {
        let _ = write!(s, ": {}", doc.trim_end_matches('.'));
    }
    s.push('.');
    w.p(&s);
    w.table(
        &format!("{}_parameters", stem(st, n)),
        &format!("`{}`: parameters", st.model.name),
        &st.defaults_table(),
        true,
    )?;
    let coords: Vec<String> = car
        .coords
        .iter()
        .map(|c| format!("`{}` ({})", c.name, c.unit()))
        .collect();
    let lti = &car.lti;
    let inputs: Vec<String> = lti
        .inputs
        .iter()
        .zip(&lti.input_units)
        .map(|(i, u)| format!("`{i}` ({u}, {})", input_kind(car, i).word()))
        .collect();
    let outputs: Vec<String> = car
        .outputs
        .iter()
        .map(|o| format!("`{}` ({})", o.name, o.unit))
        .collect();
    w.p(&format!(
        "Coordinates: {}. Inputs: {}. Outputs: {}.{}",
        coords.join(", "),
        if inputs.is_empty() {
            "none".to_string()
        } else {
            inputs.join(", ")
        },
        if outputs.is_empty() {
            "none besides the coordinates".to_string()
        } else {
            outputs.join(", ")
        },
        if st.model.is_nonlinear() {
            " The model has nonlinear elements: the modes, frequency responses, steps, \
             random roads and sensitivities are those of its linearisation at the static \
             equilibrium; the nonlinear road cases simulate the model itself."
        } else {
            ""
        }
    ));
    Ok(())
}

/// What an input of the state space is.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum InputKind {
    /// A road displacement.
    Road,
    /// A road velocity (`y'`).
    RoadVelocity,
    /// An actuator force.
    Actuator,
}

impl InputKind {
    fn word(self) -> &'static str {
        match self {
            InputKind::Road => "road",
            InputKind::RoadVelocity => "road velocity",
            InputKind::Actuator => "actuator",
        }
    }
}

fn input_kind(car: &Vehicle, name: &str) -> InputKind {
    if car.roads.iter().any(|r| r.name == name) {
        InputKind::Road
    } else if name
        .strip_suffix('\'')
        .is_some_and(|b| car.roads.iter().any(|r| r.name == b))
    {
        InputKind::RoadVelocity
    } else {
        InputKind::Actuator
    }
}

/// Modes: the table of `sprung modes` (damped, rigid-body modes listed as such), each
/// named by what moves. Returns the modes.
fn modes(w: &mut Writer, st: &Study, car: &Vehicle, n: usize) -> R<Vec<modes::Mode>> {
    w.h(3, &format!("{n}.1 Modes"));
    let md = modes::modes(car, false).map_err(|source| ReportError::Modes {
        file: st.model.file.clone(),
        source,
    })?;
    let rows: Vec<Vec<String>> = md
        .modes
        .iter()
        .map(|m| {
            let name = if m.rigid {
                "rigid-body mode".to_string()
            } else {
                let name =
                    sprung_analysis::labels::mode_name(car, &m.energy, &m.shape, &m.phase_deg);
                if m.real_pole {
                    format!("{name} (real pole, no oscillation)")
                } else {
                    name
                }
            };
            vec![
                name,
                sig(m.frequency_hz),
                opt(m.damping_ratio),
                m.label.clone(),
            ]
        })
        .collect();
    let t = md_table(
        &[
            "mode",
            "frequency (Hz)",
            "damping ratio",
            "coordinates moving most (kinetic energy)",
        ],
        &rows,
    )
    .replacen("|:---|---:|---:|---:|", "|:---|---:|---:|:---|", 1);
    w.table(
        &format!("{}_modes", stem(st, n)),
        &format!("`{}`: modes", st.model.name),
        &t,
        true,
    )?;
    Ok(md.modes.into_iter().filter(|m| !m.rigid).collect())
}

/// Frequency responses from every input to every output (coordinates and named
/// outputs): the largest peak of each, and Bode plots, one per input and output unit.
fn frequency_responses(w: &mut Writer, st: &Study, car: &Vehicle, n: usize) -> R<()> {
    w.h(3, &format!("{n}.2 Frequency responses"));
    let inputs = frf::input_names(car);
    if inputs.is_empty() {
        w.p("The model has no input: no frequency response.");
        return Ok(());
    }
    let grid = frf::log_grid(FRF_GRID.0, FRF_GRID.1, FRF_GRID.2).map_err(freq(st))?;
    let outputs = frf::output_names(car);
    let mut rows = Vec::new();
    for input in &inputs {
        let mut curves: Vec<frf::Frf> = Vec::new();
        for output in &outputs {
            let r = frf::frf(car, input, output, &grid).map_err(freq(st))?;
            let peak = r.peaks().first().copied();
            rows.push(vec![
                format!("`{input}`"),
                format!("`{output}`"),
                r.unit.clone(),
                peak.map_or("— (none inside the grid)".into(), |p| sig(p.0)),
                peak.map_or("—".into(), |p| sig(p.1)),
                sig(r.magnitude[0]),
                sig(r.magnitude[r.magnitude.len() - 1]),
            ]);
            curves.push(r);
        }
        // One plot per unit of the outputs: magnitudes of one unit side by side.
        let mut units: Vec<&str> = Vec::new();
        for c in &curves {
            if !units.contains(&c.unit.as_str()) {
                units.push(&c.unit);
            }
        }
        for (k, unit) in units.iter().enumerate() {
            let cs: Vec<sprung_analysis::figures::Curve<'_>> = curves
                .iter()
                .filter(|c| c.unit == *unit)
                .map(|c| sprung_analysis::figures::Curve {
                    label: c.output.clone(),
                    frf: c,
                })
                .collect();
            let title = format!("{}: {input} -> outputs in {unit}", st.model.name);
            let svg = sprung_analysis::figures::bode_svg(&title, &cs).map_err(freq(st))?;
            w.svg(
                &format!("{}_frf_{}_{}", stem(st, n), file_part(input), k + 1),
                &format!(
                    "`{}`: frequency response from `{input}` to the outputs in {unit}",
                    st.model.name
                ),
                &svg,
            )?;
        }
    }
    let t = md_table(
        &[
            "input",
            "output",
            "unit",
            "peak frequency (Hz)",
            "peak magnitude",
            &format!("magnitude at {} Hz", num(FRF_GRID.0)),
            &format!("magnitude at {} Hz", num(FRF_GRID.1)),
        ],
        &rows,
    );
    let t = left(t, &[1, 2]);
    w.table(
        &format!("{}_frf", stem(st, n)),
        &format!(
            "`{}`: frequency responses, the largest peak of each (a local maximum of the grid)",
            st.model.name
        ),
        &t,
        rows.len() <= 40,
    )
}

fn freq(st: &Study) -> impl Fn(frf::FreqError) -> ReportError + '_ {
    move |e| ReportError::Analysis {
        file: st.model.file.clone(),
        message: e.message,
    }
}

fn unit_of_input(car: &Vehicle, input: &str) -> String {
    let l = &car.lti;
    l.inputs
        .iter()
        .position(|i| i == input)
        .map(|i| l.input_units[i].clone())
        .unwrap_or_default()
}

/// A name as part of a file name: `y1'` as `y1_rate`, anything else odd as `_`.
fn file_part(name: &str) -> String {
    name.replace('\'', "_rate")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Step responses: each road and actuator input alone, the metrics of every output, and
/// a figure of the coordinates and of each named output.
fn steps(
    w: &mut Writer,
    o: &ModelsOptions,
    st: &Study,
    car: &Vehicle,
    base: &[modes::Mode],
    n: usize,
) -> R<()> {
    w.h(3, &format!("{n}.3 Step responses"));
    let lti = &car.lti;
    let stepped: Vec<(&str, f64)> = lti
        .inputs
        .iter()
        .filter_map(|i| match input_kind(car, i) {
            InputKind::Road => Some((i.as_str(), STEP)),
            InputKind::Actuator => Some((i.as_str(), ACTUATOR_STEP)),
            InputKind::RoadVelocity => None,
        })
        .collect();
    if stepped.is_empty() {
        w.p("The model has no road or actuator input: no step response.");
        return Ok(());
    }
    // Long enough for the slowest mode to ring down: five of its periods, 1 to 20 s.
    let slowest = base
        .iter()
        .map(|m| m.frequency_hz)
        .filter(|f| *f > 0.0)
        .fold(f64::INFINITY, f64::min);
    let duration = if slowest.is_finite() {
        (5.0 / slowest).clamp(1.0, 20.0)
    } else {
        5.0
    };
    let outputs: Vec<&str> = lti.outputs.iter().map(String::as_str).collect();
    for (input, amp) in &stepped {
        let what = format!("{} {}", num(*amp), unit_of_input(car, input));
        w.table(
            &format!("{}_step_{}", stem(st, n), file_part(input)),
            &format!(
                "`{}`: step metrics for a {what} step of `{input}` (—: undefined, or an overshoot of a final value near zero)",
                st.model.name
            ),
            &step_metrics(lti, input, *amp, &outputs)?,
            true,
        )?;
        let r = step_response(lti, input, *amp, &outputs, duration, o.dt)?;
        let coords: Vec<&str> = car.coords.iter().map(|c| c.name.as_str()).collect();
        let mut charts = vec![chart_of(
            &format!("{}: {what} step of {input}, coordinates", st.model.name),
            "displacement (m, rad)",
            &r,
            &coords,
        )];
        for out in &car.outputs {
            charts.push(chart_of(
                &format!("{}: {what} step of {input}, {}", st.model.name, out.name),
                &format!("{} ({})", out.name, out.unit),
                &r,
                &[out.name.as_str()],
            ));
        }
        w.figure(
            &format!("{}_step_{}", stem(st, n), file_part(input)),
            &format!(
                "`{}`: response to a {what} step of `{input}`",
                st.model.name
            ),
            &charts,
        )?;
    }
    Ok(())
}

/// The step metrics of every output after a step of `amp` of one input (the table of
/// the thesis study's step tables, at this amplitude).
fn step_metrics(l: &Lti, input: &str, amp: f64, outputs: &[&str]) -> R<String> {
    let mut runs = Vec::new();
    for out in outputs {
        let unit = l.output_units[l.output_index(out)?].clone();
        runs.push((out.to_string(), unit, info(l, &[input], amp, out)?));
    }
    let largest = largest_finals(runs.iter().map(|(_, u, s)| (u.as_str(), s)));
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|(out, unit, s)| {
            let mut row = vec![format!("`{out}` ({unit})")];
            row.extend(STEP_METRICS.iter().map(|m| match m {
                Metric::Overshoot => overshoot(s, unit, &largest),
                _ => opt(s.get(*m)),
            }));
            row
        })
        .collect();
    let mut head = vec!["output".to_string()];
    head.extend(STEP_METRICS.iter().map(|m| metric_head(*m, "")));
    let h: Vec<&str> = head.iter().map(String::as_str).collect();
    Ok(md_table(&h, &rows))
}

fn step_response(
    l: &Lti,
    input: &str,
    amp: f64,
    outs: &[&str],
    duration: f64,
    dt: f64,
) -> R<Response> {
    let c = combined(l, &[input])?;
    let o = idx(&c, outs)?;
    Ok(sim::step_response(
        &c,
        0,
        amp,
        &o,
        &sim::Grid {
            dt,
            duration,
            method: sim::Method::Zoh,
        },
    )?)
}

/// The acceleration outputs of a model, the ones ISO 2631 weights.
fn accel_outputs(car: &Vehicle) -> Vec<String> {
    car.outputs
        .iter()
        .filter(|o| matches!(o.kind, OutputKind::Accel(_)))
        .map(|o| o.name.clone())
        .collect()
}

/// `sprung comfort` on an ISO 8608 class at the study's speed, for one acceleration
/// output; `time`: with the time simulation (VDV, MTVV).
fn comfort_of(
    st: &Study,
    car: &Vehicle,
    class: &str,
    output: &str,
    speed: f64,
    time: Option<TimeOptions>,
) -> R<comfort::Comfort> {
    let spec = road::parse(&format!("iso8608:{class}"))?;
    let opt = ComfortOptions {
        speed,
        output: Some(output.to_string()),
        weighting: Weighting::Wk,
        tracks: road::default_tracks(&car.placement()),
        time,
    };
    comfort::comfort(car, &spec, &opt).map_err(freq(st))
}

/// Random roads: ISO 8608 classes B-D at the study's speed, the r.m.s. of every output
/// (spectral), and ISO 2631-1 comfort of every acceleration output with its VDV.
fn random_roads(w: &mut Writer, o: &ModelsOptions, st: &Study, car: &Vehicle, n: usize) -> R<()> {
    w.h(
        3,
        &format!(
            "{n}.4 Random roads and ISO 2631 comfort at {} m/s",
            num(o.speed)
        ),
    );
    let accels = accel_outputs(car);
    if car.roads.is_empty() {
        w.p("The model has no road input: no random road.");
        return Ok(());
    }
    if accels.is_empty() {
        w.p("The model has no acceleration output (`output NAME = accel(...)`): ISO 2631 comfort and the random-road r.m.s. values are not evaluated.");
        return Ok(());
    }
    let tracks = road::default_tracks(&car.placement());
    let time = TimeOptions {
        duration: COMFORT_TIME.0,
        dt: COMFORT_TIME.1,
        seed: o.seed,
    };
    let mut comforts = Vec::new();
    for class in CLASSES {
        for (k, out) in accels.iter().enumerate() {
            let c = comfort_of(st, car, class, out, o.speed, Some(time))?;
            comforts.push((class, k == 0, c));
        }
    }
    // The r.m.s. of every output (the same for every weighted output: one per class).
    let firsts: Vec<&comfort::Comfort> = comforts.iter().filter(|e| e.1).map(|e| &e.2).collect();
    let mut head = vec!["output".to_string()];
    head.extend(CLASSES.iter().map(|c| format!("class {c}")));
    let rows: Vec<Vec<String>> = firsts[0]
        .outputs
        .iter()
        .enumerate()
        .map(|(i, (name, unit, _))| {
            let mut row = vec![format!("`{name}` ({unit})")];
            row.extend(firsts.iter().map(|c| sig(snap(c.outputs[i].2))));
            row
        })
        .collect();
    let h: Vec<&str> = head.iter().map(String::as_str).collect();
    w.table(
        &format!("{}_random_rms", stem(st, n)),
        &format!(
            "`{}`: r.m.s. of every output on ISO 8608 classes B-D at {} m/s ({} tracks, spectral)",
            st.model.name,
            num(o.speed),
            format!("{tracks:?}").to_lowercase()
        ),
        &md_table(&h, &rows),
        true,
    )?;
    let rows: Vec<Vec<String>> = comforts
        .iter()
        .map(|(class, _, c)| {
            vec![
                class.to_string(),
                format!("`{}`", c.output),
                sig(c.a_rms),
                sig(c.a_w),
                sig(c.a_v),
                c.time.as_ref().map_or("—".into(), |t| sig(t.vdv)),
                c.time.as_ref().map_or("—".into(), |t| sig(t.mtvv)),
                comfort::comfort_labels(c.a_w).join(" to "),
            ]
        })
        .collect();
    w.table(
        &format!("{}_comfort", stem(st, n)),
        &format!(
            "`{}`: ISO 2631-1 comfort at {} m/s (Wk; a_v with the body's roll and pitch where it has them; VDV and MTVV of a {} s simulation)",
            st.model.name,
            num(o.speed),
            num(COMFORT_TIME.0)
        ),
        &left(md_table(
            &[
                "class",
                "output",
                "a r.m.s. (m/s^2)",
                "a_w (m/s^2)",
                "a_v (m/s^2)",
                "VDV (m/s^1.75)",
                "MTVV (m/s^2)",
                "ISO 2631-1 comfort",
            ],
            &rows,
        ), &[1, 7]),
        true,
    )?;
    if let Some((_, _, c)) = comforts.iter().find(|e| e.0 == SENSITIVITY_CLASS && e.1) {
        let svg = sprung_analysis::figures::psd_svg(c).map_err(freq(st))?;
        w.svg(
            &format!("{}_psd", stem(st, n)),
            &format!(
                "`{}`: PSD of `{}` on class {SENSITIVITY_CLASS} at {} m/s, with the Wk weighting",
                st.model.name,
                c.output,
                num(o.speed)
            ),
            &svg,
        )?;
    }
    Ok(())
}

/// The road cases of a nonlinear model: each simulated on the model and on its
/// linearisation at the study's speed.
fn nonlinear_roads(
    w: &mut Writer,
    o: &ModelsOptions,
    st: &Study,
    car: &Vehicle,
    n: usize,
) -> R<()> {
    w.h(
        3,
        &format!("{n}.5 Nonlinear road cases at {} m/s", num(o.speed)),
    );
    if car.roads.is_empty() {
        w.p("The model has no road input: no road case.");
        return Ok(());
    }
    let cases = [
        ("step up", format!("step:{STEP}")),
        ("drop", format!("step:-{STEP}")),
        ("IRC speed breaker", "irc:x0=1".to_string()),
        (
            "pothole 0.05 m x 0.4 m",
            "pothole:d=0.05,l=0.4,x0=1".to_string(),
        ),
        ("ISO 8608 class C", format!("iso8608:{SENSITIVITY_CLASS}")),
    ];
    let ro = o.run();
    let numeric = st.numeric(&[])?;
    let lti = sprung_analysis::lti_from_parts(&st.model, &st.d, &numeric);
    let ev = sprung_derivation::Evaluated {
        model: st.model.clone(),
        derivation: st.d.clone(),
        numeric,
    };
    let plant =
        <sprung_analysis::nonlinear::Plant as sprung_analysis::PlantFromEvaluated>::from_evaluated(
            &ev, &lti,
        )?;
    let values = &ev.numeric.values;
    let outs: Vec<&str> = lti.outputs.iter().map(String::as_str).collect();
    let oi = idx(&lti, &outs)?;
    let tracks = road::default_tracks(&car.placement());
    let mut rows = Vec::new();
    let mut elements = Vec::new();
    let mut charts = Vec::new();
    let first_accel = accel_outputs(car).into_iter().next();
    for (label, spec) in &cases {
        let duration = if spec.starts_with("iso8608") {
            10.0
        } else {
            3.0
        };
        let r = road::parse(spec)?;
        let run = road_run(&ro, o.speed, duration, tracks);
        let nl = sprung_analysis::nonlinear::simulate_road(
            &st.model,
            values,
            &plant,
            &r,
            &oi,
            &run,
            sprung_analysis::nonlinear::NlMethod::default(),
        )?;
        let lin = sim::simulate_road(
            &sprung_analysis::placement(&st.model, values),
            &lti,
            &r,
            &oi,
            &run,
        )?;
        for out in &outs {
            let (pn, pl) = (deviation(&nl.response, out), deviation(&lin, out));
            rows.push(vec![
                label.to_string(),
                format!("`{out}`"),
                sig(pn),
                sig(pl),
                if pl != 0.0 && pl.is_finite() {
                    sig(100.0 * (pn - pl) / pl)
                } else {
                    "—".into()
                },
            ]);
        }
        for e in &nl.summary.elements {
            elements.push(vec![
                label.to_string(),
                format!("`{}`", e.name),
                e.kind.to_string(),
                sig(e.active_s),
                sig(snap(e.peak_force)),
            ]);
        }
        if let Some(a) = &first_accel {
            charts.push(
                chart_of(
                    &format!("{}: {label}, {a}", st.model.name),
                    &format!("{a} (m/s^2)"),
                    &nl.response,
                    &[a.as_str()],
                )
                .line("linearised", &lin.t, lin.column(a).unwrap_or(&[])),
            );
        }
    }
    w.table(
        &format!("{}_nonlinear", stem(st, n)),
        &format!(
            "`{}`: the largest deviation of every output from its static value on each road at {} m/s, the model against its linearisation (a load output of the nonlinear model includes the static load, its linearisation does not: both are read as deviations)",
            st.model.name,
            num(o.speed)
        ),
        &left(
            md_table(
                &["road", "output", "nonlinear", "linearised", "change (%)"],
                &rows,
            ),
            &[1],
        ),
        rows.len() <= 40,
    )?;
    w.table(
        &format!("{}_nonlinear_elements", stem(st, n)),
        &format!(
            "`{}`: the nonlinear elements on each road (time active: a tyre in the air, a stop engaged, a damper on its rebound branch)",
            st.model.name
        ),
        &left(
            md_table(
                &["road", "element", "kind", "time active (s)", "peak force (N)"],
                &elements,
            ),
            &[1, 2],
        ),
        true,
    )?;
    if !charts.is_empty() {
        w.figure(
            &format!("{}_nonlinear", stem(st, n)),
            &format!(
                "`{}`: the nonlinear model against its linearisation on each road",
                st.model.name
            ),
            &charts,
        )?;
    }
    Ok(())
}

/// The largest deviation of an output from its value at t = 0 (the static equilibrium
/// the runs start from), its rounding of zero as 0.
fn deviation(r: &Response, out: &str) -> f64 {
    r.column(out).map_or(f64::NAN, |c| {
        let y0 = c.first().copied().unwrap_or(0.0);
        snap(c.iter().fold(0.0f64, |m, y| m.max((y - y0).abs())))
    })
}

/// Left-aligns the columns `cols` (0-based) of a Markdown table of [`md_table`] (whose
/// first column is left-aligned and the others right-aligned).
fn left(table: String, cols: &[usize]) -> String {
    let mut lines: Vec<String> = table.lines().map(str::to_string).collect();
    if let Some(rule) = lines.get_mut(1) {
        let cells: Vec<String> = rule
            .trim_matches('|')
            .split('|')
            .enumerate()
            .map(|(i, c)| {
                if cols.contains(&i) {
                    ":---".to_string()
                } else {
                    c.to_string()
                }
            })
            .collect();
        *rule = format!("|{}|", cells.join("|"));
    }
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

/// One figure of the sensitivity table: its heading and how it is read from the model
/// at a set of parameter values.
enum Figure {
    /// The frequency of the mode (Hz) whose kinetic-energy distribution is closest to
    /// this one (the base model's mode, matched at the changed values).
    Mode(Vec<f64>),
    /// The weighted r.m.s. a_w of an acceleration output on the sensitivity class (m/s^2).
    Comfort(String),
}

/// The sensitivity table (subsection `sub` of section `n`): each base parameter
/// (nonzero) at -10 % and +10 %, the relative change of each mode frequency and of a_w on
/// class C of each acceleration output; the figure that moves most.
fn sensitivity(
    w: &mut Writer,
    o: &ModelsOptions,
    st: &Study,
    base: &[modes::Mode],
    n: usize,
    sub: usize,
) -> R<()> {
    w.h(
        3,
        &format!("{n}.{sub} Sensitivity: each parameter at -10 % and +10 %"),
    );
    let numeric = st.numeric(&[])?;
    let car = sprung_analysis::vehicle_from_parts(&st.model, &st.d, &numeric);
    let mut figures: Vec<(String, Figure)> = base
        .iter()
        .map(|m| {
            (
                format!(
                    "{} f",
                    sprung_analysis::labels::mode_name(&car, &m.energy, &m.shape, &m.phase_deg)
                ),
                Figure::Mode(m.energy.clone()),
            )
        })
        .collect();
    if !car.roads.is_empty() {
        for a in accel_outputs(&car) {
            figures.push((format!("{a} a_w"), Figure::Comfort(a)));
        }
    }
    // Two modes of one name (two wheel hops) are told apart by their number.
    let names: Vec<String> = figures.iter().map(|(h, _)| h.clone()).collect();
    for (i, f) in figures.iter_mut().enumerate() {
        if names.iter().filter(|h| **h == names[i]).count() > 1 {
            f.0 = format!("{} ({})", f.0, i + 1);
        }
    }
    let at = |set: &[(&str, f64)]| -> R<Vec<f64>> {
        let changed = st.numeric(set)?;
        let car = sprung_analysis::vehicle_from_parts(&st.model, &st.d, &changed);
        let ms: Vec<modes::Mode> = modes::modes(&car, false)
            .map_err(|source| ReportError::Modes {
                file: st.model.file.clone(),
                source,
            })?
            .modes
            .into_iter()
            .filter(|m| !m.rigid)
            .collect();
        figures
            .iter()
            .map(|(_, f)| match f {
                Figure::Mode(e) => Ok(closest(&ms, e).map_or(f64::NAN, |m| m.frequency_hz)),
                Figure::Comfort(a) => {
                    Ok(comfort_of(st, &car, SENSITIVITY_CLASS, a, o.speed, None)?.a_w)
                }
            })
            .collect()
    };
    let base_figs = at(&[])?;
    let mut rows = Vec::new();
    let mut most = Vec::new();
    let mut skipped = Vec::new();
    for (p, v) in st.model.params.iter().zip(st.model.defaults()) {
        if !matches!(p.kind, sprung_dsl::ParamKind::Base { .. }) {
            continue;
        }
        if v == 0.0 || !v.is_finite() {
            skipped.push(format!("`{}` (0)", p.name));
            continue;
        }
        let (lo, hi) = (
            at(&[(p.name.as_str(), v * (1.0 - SENSITIVITY))]),
            at(&[(p.name.as_str(), v * (1.0 + SENSITIVITY))]),
        );
        let (lo, hi) = match (lo, hi) {
            (Ok(lo), Ok(hi)) => (lo, hi),
            (Err(e), _) | (_, Err(e)) => {
                skipped.push(format!("`{}` ({})", p.name, first_line(&e.to_string())));
                continue;
            }
        };
        let change = |x: f64, b: f64| 100.0 * (x - b) / b;
        let mut row = vec![format!("`{}`", p.name), num(v)];
        let mut top: Option<(usize, f64)> = None;
        for (i, b) in base_figs.iter().enumerate() {
            let (dl, dh) = (change(lo[i], *b), change(hi[i], *b));
            row.push(format!("{} / {}", sig_change(dl), sig_change(dh)));
            let m = dl.abs().max(dh.abs());
            if m.is_finite() && top.is_none_or(|t| m > t.1) {
                top = Some((i, m));
            }
        }
        let (top_name, top_change) = match top {
            Some((i, _)) if (change(hi[i], base_figs[i])).abs() > 1e-9 => (
                figures[i].0.clone(),
                format!(
                    "{} / {}",
                    sig_change(change(lo[i], base_figs[i])),
                    sig_change(change(hi[i], base_figs[i]))
                ),
            ),
            _ => ("none (no figure moves)".to_string(), "0 / 0".to_string()),
        };
        most.push(vec![
            format!("`{}`", p.name),
            num(v),
            st.unit(&p.name),
            top_name,
            top_change,
        ]);
        rows.push(row);
    }
    w.p(&format!(
        "Each base parameter alone at {} % and {} % of the model's value, the others at \
         theirs: the relative change of each figure, at -10 % / +10 % (%). Mode \
         frequencies follow each mode by its share of kinetic energy per coordinate; \
         a_w is the ISO 2631-1 weighted r.m.s. on ISO 8608 class {SENSITIVITY_CLASS} at {} m/s \
         (spectral).{}",
        num(100.0 * (1.0 - SENSITIVITY)),
        num(100.0 * (1.0 + SENSITIVITY)),
        num(o.speed),
        if skipped.is_empty() {
            String::new()
        } else {
            format!(" Left out: {}.", skipped.join(", "))
        }
    ));
    w.table(
        &format!("{}_sensitivity_most", stem(st, n)),
        &format!("`{}`: the figure each parameter moves most", st.model.name),
        &left(
            md_table(
                &[
                    "parameter",
                    "value",
                    "unit",
                    "moves most",
                    "its change at -10 % / +10 % (%)",
                ],
                &most,
            ),
            &[2, 3],
        ),
        true,
    )?;
    let mut head = vec!["parameter".to_string(), "value".to_string()];
    head.extend(figures.iter().map(|(h, _)| h.clone()));
    let h: Vec<&str> = head.iter().map(String::as_str).collect();
    w.table(
        &format!("{}_sensitivity", stem(st, n)),
        &format!(
            "`{}`: sensitivity, the change of each figure at -10 % / +10 % of each parameter (%)",
            st.model.name
        ),
        &md_table(&h, &rows),
        rows.len() <= 20 && figures.len() <= 8,
    )
}

/// The mode of `ms` whose kinetic-energy distribution is closest to `energy` (largest
/// overlap).
fn closest<'a>(ms: &'a [modes::Mode], energy: &[f64]) -> Option<&'a modes::Mode> {
    ms.iter().max_by(|a, b| {
        let dot =
            |m: &modes::Mode| -> f64 { m.energy.iter().zip(energy).map(|(x, y)| x * y).sum() };
        dot(a).total_cmp(&dot(b))
    })
}

/// A relative change, %: 4 significant digits with its sign, an exact no-change `0`.
fn sig_change(v: f64) -> String {
    let v = if v.abs() < 1e-9 { 0.0 } else { v };
    if v > 0.0 {
        format!("+{}", sig(v))
    } else {
        sig(v)
    }
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or_default().to_string()
}
