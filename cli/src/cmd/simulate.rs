//! `sprung simulate`: the time response to a road at constant speed, as CSV (or JSON).
//!
//! A linear model runs on the exact ZOH map by default (or FOH, RK4). A model with
//! nonlinear elements (tyre lift-off, stops, asymmetric or tabulated dampers) runs on
//! adaptive Dormand–Prince with event location (`--method dopri`, the default for it,
//! `--rtol`, `--atol`) or RK4 at `--dt`; ZOH and FOH are exact only for the linearisation
//! and are refused ([`analysis::nonlinear`]). `--format json` adds, for a nonlinear model,
//! the summary of each element: time in the air or engaged from the located events,
//! extreme forces, peak body acceleration (keys in docs/json.md).

use analysis::present::*;
use std::path::PathBuf;

use clap::ValueEnum;

use crate::common::{evaluate, Ctx, Failure, ModelArgs};
use analysis::sim::{Grid, Method, RoadRun};
use analysis::PlantFromEvaluated;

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
/// sit on both a left and a right track ([`analysis::road::default_tracks`]).
pub fn tracks_or_default(
    t: Option<TracksArg>,
    model: &model_dsl::Model,
    values: &[f64],
) -> analysis::road::Tracks {
    t.map_or_else(
        || analysis::road::default_tracks(&analysis::placement(model, values)),
        analysis::road::Tracks::from,
    )
}

impl From<TracksArg> for analysis::road::Tracks {
    fn from(t: TracksArg) -> Self {
        match t {
            TracksArg::Identical => analysis::road::Tracks::Identical,
            TracksArg::Independent => analysis::road::Tracks::Independent,
            TracksArg::Coherent => analysis::road::Tracks::Coherent,
        }
    }
}

/// Arguments of `simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Road spec, e.g. `irc`, `step:0.1`, `iso8608:C` (every kind and its keys: `sprung road --help`).
    #[arg(long)]
    pub road: String,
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
    let road = analysis::road::parse(&a.road).map_err(|e| fail(e.to_string()))?;
    crate::common::warn_road_placement(&ev.model, ctx);
    let lti = <analysis::lti::Lti as analysis::FromEvaluated>::from_evaluated(&ev);
    let outs = analysis::sim::output_indices(&lti, &a.outputs).map_err(|e| fail(e.to_string()))?;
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
        if let Some(w) = analysis::sim::rk4_warning(&lti, dt) {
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
        tracks: tracks_or_default(a.tracks, &ev.model, &ev.numeric.values),
    };
    let values = &ev.numeric.values;
    let mut summary = None;
    let r = if nonlinear || method == MethodArg::Dopri {
        let plant = analysis::nonlinear::Plant::from_evaluated(&ev, &lti)
            .map_err(|e| fail(e.to_string()))?;
        let m = match method {
            MethodArg::Dopri => {
                let rtol = a.rtol.unwrap_or(analysis::nonlinear::DEFAULT_RTOL);
                analysis::nonlinear::NlMethod::Dopri {
                    rtol,
                    atol: a.atol.unwrap_or(rtol * analysis::nonlinear::ATOL_SCALE),
                }
            }
            _ => analysis::nonlinear::method_of(run.grid.method, &plant)
                .map_err(|e| fail(e.to_string()))?,
        };
        let nr =
            analysis::nonlinear::simulate_road(&ev.model, values, &plant, &road, &outs, &run, m)
                .map_err(|e| refused(e.to_string()))?;
        if nonlinear {
            summary = Some(nr.summary);
        }
        nr.response
    } else {
        analysis::sim::simulate_road(
            &analysis::placement(&ev.model, values),
            &lti,
            &road,
            &outs,
            &run,
        )
        .map_err(|e| refused(e.to_string()))?
    };
    if let Some(p) = &a.plot {
        let heights = analysis::sim::road_heights(
            &analysis::placement(&ev.model, values),
            &analysis::road_names(&ev.model),
            &road,
            &run,
        )
        .map_err(|e| fail(e.to_string()))?;
        let charts = response_charts(
            &format!("{} on {} at {} m/s", ev.model.name, a.road, a.speed),
            &r,
            Some(&heights),
        );
        analysis::plot::save(&charts, p, a.force).map_err(|e| fail(e.to_string()))?;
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
            let mut s =
                serde_json::to_string_pretty(&to_json(&ev.model.name, name, &r, summary.as_ref()))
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
}

/// The JSON of a response (keys in docs/json.md).
pub fn to_json(
    model: &str,
    method: &str,
    r: &analysis::sim::Response,
    summary: Option<&analysis::nonlinear::Summary>,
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
    })
    .unwrap_or_default()
}

/// One panel per unit (outputs of the same unit overlaid), the road first when given.
pub fn response_charts(
    title: &str,
    r: &analysis::sim::Response,
    road: Option<&analysis::sim::Response>,
) -> Vec<analysis::plot::Chart> {
    use analysis::plot::Chart;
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
