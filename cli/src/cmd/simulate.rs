//! `sprung simulate`: the time response to a road at constant speed and to any input
//! signals, as CSV (or JSON).
//!
//! Every input takes its own signal ([`sprung_analysis::inputs`], the library's [`Drive`] that
//! this command builds and nothing more): `--road SPEC` drives every road input with its
//! wheelbase delay and track, `--road NAME=SPEC` one road input with its own profile,
//! `--actuator NAME=SIGNAL` an actuator's force, `--x0 NAME=V` or `--x0 RUN.json` the
//! initial state; an input no signal drives is zero, and a note on stderr names it.
//!
//! A linear model runs on the exact ZOH map by default (or FOH, RK4). A model with
//! nonlinear elements (tyre lift-off, stops, asymmetric or tabulated dampers) runs on
//! adaptive Dormand–Prince with event location (`--method dopri`, the default for it,
//! `--rtol`, `--atol`) or RK4 at `--dt`; ZOH and FOH are exact only for the linearisation
//! and are refused ([`sprung_analysis::nonlinear`]). `--format json` adds, for a nonlinear model,
//! the summary of each element: time in the air or engaged from the located events,
//! extreme forces, peak body acceleration (keys in docs/json.md).

use sprung_analysis::present::*;
use std::path::PathBuf;

use clap::ValueEnum;

use crate::common::{evaluate, Ctx, Failure, ModelArgs};
use sprung_analysis::inputs::{Drive, InputError, InputNames};
use sprung_analysis::sim::{Grid, Method, RoadRun};
use sprung_analysis::PlantFromEvaluated;

/// Integration methods.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum MethodArg {
    /// Exact zero-order hold (inputs held over each step).
    Zoh,
    /// Exact first-order hold (inputs linear over each step).
    Foh,
    /// Classical Runge-Kutta, 4th order.
    Rk4,
    /// Adaptive Dormand-Prince 5(4) with event location (the default for nonlinear models).
    Dopri,
}

/// Output formats.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq, Default)]
pub enum FormatArg {
    /// One line per sample.
    #[default]
    Csv,
    /// One object: samples, units and (nonlinear models) the summary.
    Json,
}

/// Left/right track relation.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum TracksArg {
    /// The same profile on both tracks.
    Identical,
    /// Independent random phases on the right track.
    Independent,
    /// Partially coherent tracks (coherent at long wavelengths).
    Coherent,
}

/// `--tracks` as given, else the default for the model: `coherent` when its road inputs
/// sit on both a left and a right track ([`sprung_analysis::road::default_tracks`]).
pub fn tracks_or_default(
    t: Option<TracksArg>,
    model: &sprung_dsl::Model,
    values: &[f64],
) -> sprung_analysis::road::Tracks {
    t.map_or_else(
        || sprung_analysis::road::default_tracks(&sprung_analysis::placement(model, values)),
        sprung_analysis::road::Tracks::from,
    )
}

impl From<TracksArg> for sprung_analysis::road::Tracks {
    fn from(t: TracksArg) -> Self {
        match t {
            TracksArg::Identical => sprung_analysis::road::Tracks::Identical,
            TracksArg::Independent => sprung_analysis::road::Tracks::Independent,
            TracksArg::Coherent => sprung_analysis::road::Tracks::Coherent,
        }
    }
}

/// Arguments of `simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// A road: `SPEC` drives every road input (each with its wheelbase delay and its
    /// track), `NAME=SPEC` one road input `NAME` with its own profile at x = v t (no
    /// delay, no track=); repeatable, a plain SPEC at most once (it drives the inputs not
    /// named). SPEC as `sprung road --help` lists (`irc`, `step:0.1`, `iso8608:C`,
    /// `file:PATH.csv`: in distance, or in time when the file's header names its first
    /// column `t` or `time`, read at --speed).
    #[arg(long, value_name = "ROAD", required_unless_present_any = ["forces", "x0"])]
    pub road: Vec<String>,
    /// An actuator's force: `NAME=SIGNAL`, NAME an `actuator` of the model (`--force`
    /// stays the overwrite flag of every command that writes), SIGNAL one of:
    /// `V` (a constant, N), `step:V[,t0=T]`, `sine:a=A,f=F[,t0=T]`,
    /// `chirp:a=A,f0=F0,f1=F1[,t0=T][,t1=T1]` (linear in frequency, zero outside
    /// `t0..t1`, t1 default the run's end), `file:PATH.csv` (columns t,F; linear between
    /// points, end values held). Repeatable, once per actuator.
    #[arg(long = "actuator", id = "forces", value_name = "NAME=SIGNAL")]
    pub forces: Vec<String>,
    /// The initial state at t = 0-: `NAME=V` for a coordinate (`xs`) or its rate (`xs'`),
    /// the state names of `--format json`'s `final_state` (the others zero), or the path
    /// of an earlier run's JSON (`--format json`: its `final_state`); repeatable, later
    /// ones override. For a model with nonlinear elements the state is the deviation from
    /// static equilibrium, as every coordinate (docs/conventions.md).
    #[arg(long, value_name = "NAME=V|RUN.json", allow_hyphen_values = true)]
    pub x0: Vec<String>,
    /// Vehicle speed, m/s.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Duration, s.
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Time step, s (default: the model's sample time).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Integration method (default: zoh for a linear model, dopri for a model with
    /// nonlinear elements).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Relative tolerance of `--method dopri`.
    #[arg(long, allow_negative_numbers = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of `--method dopri` (m, rad, m/s, rad/s; default rtol/1000).
    #[arg(long, allow_negative_numbers = true)]
    pub atol: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = FormatArg::Csv)]
    pub format: FormatArg,
    /// An output to print (repeatable; default all: coordinates, then named outputs).
    #[arg(long = "output", value_name = "NAME")]
    pub outputs: Vec<String>,
    /// Seed of random roads.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Left/right track relation of random roads (default `coherent` for a model with
    /// left and right tracks, whose roll `identical` would leave unexcited; `identical`
    /// for a single-track model).
    #[arg(long, value_enum)]
    pub tracks: Option<TracksArg>,
    /// Write the CSV to this file instead of stdout (an existing file only with --force).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Plot the response (and the road under each input) to this file (.svg or .png; an
    /// existing file only with --force).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Overwrite an existing `--out` or `--plot` file (a link, a folder or a special file
    /// such as a FIFO there is refused even so).
    #[arg(long)]
    pub force: bool,
}

/// Runs `simulate`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    super::check_output(a.out.as_deref(), a.force)?;
    super::check_plot(a.plot.as_deref(), a.force)?;
    let ev = evaluate(&a.model.model, &a.model.set, ctx)?;
    let file = ev.model.file.clone();
    let fail = |e: String| Failure::input(crate::common::in_file(&file, &e));
    let in_force = ctx.in_force();
    let refused = |e: String| crate::common::refused(&file, &e, &in_force);
    let lti = <sprung_analysis::lti::Lti as sprung_analysis::FromEvaluated>::from_evaluated(&ev);
    let values = &ev.numeric.values;
    let place = sprung_analysis::placement(&ev.model, values);
    let names = InputNames::of(&lti, ev.model.roads.len());
    let input = |e: InputError| {
        if e.is_usage() {
            Failure::usage(e.to_string())
        } else {
            fail(e.to_string())
        }
    };
    let mut drive = Drive::default();
    for r in &a.road {
        drive.add_road(r, &names).map_err(input)?;
    }
    for f in &a.forces {
        drive.add_force(f, &names).map_err(input)?;
    }
    for x in &a.x0 {
        drive.add_state(x, &names).map_err(input)?;
    }
    if drive.road.is_some() {
        crate::common::warn_road_placement(&ev.model, ctx);
    }
    let undriven = drive.undriven(&names);
    if !undriven.is_empty() {
        ctx.warn(&format!(
            "note: {file}: no signal drives {}, held at zero (give it one with {})",
            undriven
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
            match (
                undriven.iter().any(|n| names.roads.contains(n)),
                undriven.iter().any(|n| names.actuators.contains(n)),
            ) {
                (true, true) => "--road NAME=SPEC or --actuator NAME=SIGNAL",
                (true, false) => "--road SPEC or --road NAME=SPEC",
                _ => "--actuator NAME=SIGNAL",
            }
        ));
    }
    let outs =
        sprung_analysis::sim::output_indices(&lti, &a.outputs).map_err(|e| fail(e.to_string()))?;
    let dt = a.dt.unwrap_or(ev.model.sample_time);
    let nonlinear = ev.numeric.is_nonlinear();
    let method = a.method.unwrap_or(if nonlinear {
        MethodArg::Dopri
    } else {
        MethodArg::Zoh
    });
    if method != MethodArg::Dopri && (a.rtol.is_some() || a.atol.is_some()) {
        return Err(fail(
            "--rtol and --atol are tolerances of --method dopri".to_string(),
        ));
    }
    if method == MethodArg::Rk4 {
        if let Some(w) = sprung_analysis::sim::rk4_warning(&lti, dt) {
            ctx.warn(&format!("{file}: warning: {w}"));
        }
    }
    let run = RoadRun {
        grid: Grid {
            dt,
            duration: a.duration,
            method: match method {
                MethodArg::Zoh => Method::Zoh,
                MethodArg::Foh => Method::Foh,
                MethodArg::Rk4 | MethodArg::Dopri => Method::Rk4,
            },
        },
        speed: a.speed,
        seed: a.seed,
        tracks: tracks_or_default(a.tracks, &ev.model, values),
    };
    let mut summary = None;
    let (r, final_state) = if nonlinear || method == MethodArg::Dopri {
        let plant = sprung_analysis::nonlinear::Plant::from_evaluated(&ev, &lti)
            .map_err(|e| fail(e.to_string()))?;
        let m = match method {
            MethodArg::Dopri => {
                let rtol = a.rtol.unwrap_or(sprung_analysis::nonlinear::DEFAULT_RTOL);
                sprung_analysis::nonlinear::NlMethod::Dopri {
                    rtol,
                    atol: a
                        .atol
                        .unwrap_or(rtol * sprung_analysis::nonlinear::ATOL_SCALE),
                }
            }
            _ => sprung_analysis::nonlinear::method_of(run.grid.method, &plant)
                .map_err(|e| fail(e.to_string()))?,
        };
        let nr = sprung_analysis::inputs::simulate_nonlinear(
            &plant, &place, &drive, &outs, &run, m, true,
        )
        .map_err(|e| refused(e.to_string()))?;
        if nonlinear {
            summary = Some(nr.summary);
        }
        (nr.response, nr.final_state)
    } else {
        let lr = sprung_analysis::inputs::simulate_linear(&lti, &place, &drive, &outs, &run)
            .map_err(|e| refused(e.to_string()))?;
        (lr.response, lr.final_state)
    };
    if let Some(p) = &a.plot {
        let signals = sprung_analysis::inputs::input_signals(&place, &drive, &names, &run)
            .map_err(|e| fail(e.to_string()))?;
        let mut driven: Vec<String> = a.road.clone();
        driven.extend(a.forces.iter().cloned());
        let title = format!(
            "{} on {} at {} m/s",
            ev.model.name,
            if driven.is_empty() {
                "a flat road".to_string()
            } else {
                driven.join(", ")
            },
            a.speed
        );
        // The roads (m) above the response, the actuator forces (N) in a panel of their own.
        let pick = |unit: &str| {
            let keep: Vec<usize> = (0..signals.names.len())
                .filter(|&i| signals.units[i] == unit)
                .collect();
            sprung_analysis::sim::Response {
                t: signals.t.clone(),
                names: keep.iter().map(|&i| signals.names[i].clone()).collect(),
                units: keep.iter().map(|&i| signals.units[i].clone()).collect(),
                y: keep.iter().map(|&i| signals.y[i].clone()).collect(),
            }
        };
        let (roads, forces) = (pick("m"), pick("N"));
        let mut charts = response_charts(&title, &r, Some(&roads).filter(|s| !s.names.is_empty()));
        if !forces.names.is_empty() {
            let mut c = sprung_analysis::plot::Chart::new(
                &format!("{title}: actuators"),
                "t (s)",
                "actuator force (N)",
            );
            for (n, y) in forces.names.iter().zip(&forces.y) {
                c = c.line(n, &forces.t, y);
            }
            charts.insert(usize::from(!roads.names.is_empty()), c);
        }
        sprung_analysis::plot::save(&charts, p, a.force).map_err(|e| fail(e.to_string()))?;
        ctx.warn(&format!("wrote {}", p.display()));
    }
    let text = match a.format {
        FormatArg::Csv => r.to_csv(),
        FormatArg::Json => {
            let name = match method {
                MethodArg::Zoh => "zoh",
                MethodArg::Foh => "foh",
                MethodArg::Rk4 => "rk4",
                MethodArg::Dopri => "dopri",
            };
            let mut s = serde_json::to_string_pretty(&to_json(
                &ev.model.name,
                name,
                &r,
                summary.as_ref(),
                (&lti.states, &final_state),
            ))
            .map_err(|e| fail(e.to_string()))?;
            s.push('\n');
            s
        }
    };
    match &a.out {
        Some(p) => {
            sprung_write::write(p, text.as_bytes(), a.force).map_err(|e| fail(e.to_string()))?;
            ctx.warn(&format!("wrote {}", p.display()));
            Ok(String::new())
        }
        None => Ok(text),
    }
}

/// Name-keyed columns of a response (`outputs`, `units`), in the response's order.
struct Keyed<'a, T>(&'a [String], &'a [T]);

impl<T: serde::Serialize> serde::Serialize for Keyed<'_, T> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().zip(self.1))
    }
}

/// An element of the nonlinear summary.
#[derive(serde::Serialize)]
struct ElementView<'a> {
    name: &'a str,
    kind: &'a str,
    active_s: f64,
    intervals_s: Vec<[f64; 2]>,
    min_force: f64,
    max_force: f64,
    peak_force: f64,
    min_contact_force: Option<f64>,
    max_contact_force: Option<f64>,
}

/// A value and the time it occurs.
#[derive(serde::Serialize)]
struct AtTime {
    value: f64,
    t_s: f64,
}

/// The integrator's work.
#[derive(serde::Serialize)]
struct Steps {
    accepted: usize,
    rejected: usize,
    evaluations: usize,
    events: usize,
}

/// The nonlinear summary.
#[derive(serde::Serialize)]
struct SummaryView<'a> {
    elements: Vec<ElementView<'a>>,
    peak_body_acc: Option<AtTime>,
    steps: Steps,
}

/// The whole JSON object of `sprung simulate --format json`.
#[derive(serde::Serialize)]
struct ResponseView<'a> {
    model: &'a str,
    method: &'a str,
    t: &'a [f64],
    outputs: Keyed<'a, Vec<f64>>,
    units: Keyed<'a, String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    summary: Option<SummaryView<'a>>,
    final_state: Keyed<'a, f64>,
}

/// The JSON of a response (keys in docs/json.md).
pub fn to_json(
    model: &str,
    method: &str,
    r: &sprung_analysis::sim::Response,
    summary: Option<&sprung_analysis::nonlinear::Summary>,
    final_state: (&[String], &[f64]),
) -> serde_json::Value {
    let summary = summary.map(|s| SummaryView {
        elements: s
            .elements
            .iter()
            .map(|e| ElementView {
                name: &e.name,
                kind: e.kind,
                active_s: e.active_s,
                intervals_s: e.intervals.iter().map(|(a, b)| [*a, *b]).collect(),
                min_force: e.min_force,
                max_force: e.max_force,
                peak_force: e.peak_force,
                min_contact_force: e.contact_force.map(|c| c.0),
                max_contact_force: e.contact_force.map(|c| c.1),
            })
            .collect(),
        peak_body_acc: s.peak_body_acc.map(|(value, t_s)| AtTime { value, t_s }),
        steps: Steps {
            accepted: s.accepted_steps,
            rejected: s.rejected_steps,
            evaluations: s.evaluations,
            events: s.events,
        },
    });
    serde_json::to_value(ResponseView {
        model,
        method,
        t: &r.t,
        outputs: Keyed(&r.names, &r.y),
        units: Keyed(&r.names, &r.units),
        summary,
        final_state: Keyed(final_state.0, final_state.1),
    })
    .unwrap_or_default()
}

/// One panel per unit (outputs of the same unit overlaid), the road first when given.
pub fn response_charts(
    title: &str,
    r: &sprung_analysis::sim::Response,
    road: Option<&sprung_analysis::sim::Response>,
) -> Vec<sprung_analysis::plot::Chart> {
    use sprung_analysis::plot::Chart;
    let mut charts = Vec::new();
    if let Some(h) = road {
        let mut c = Chart::new(&format!("{title}: road"), "t (s)", "road height (m)");
        for (n, y) in h.names.iter().zip(&h.y) {
            c = c.line(n, &h.t, y);
        }
        charts.push(c);
    }
    let mut units: Vec<&str> = Vec::new();
    for u in &r.units {
        if !units.contains(&u.as_str()) {
            units.push(u);
        }
    }
    for u in units {
        let mut c = Chart::new(title, "t (s)", &format!("({u})"));
        let mut names = Vec::new();
        for ((n, unit), y) in r.names.iter().zip(&r.units).zip(&r.y) {
            if unit == u {
                c = c.line(n, &r.t, y);
                names.push(n.as_str());
            }
        }
        c.y_label = format!("{} ({u})", names.join(", "));
        charts.push(c);
    }
    charts
}
