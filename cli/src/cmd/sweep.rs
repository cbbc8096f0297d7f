//! `sprung sweep`: step metrics over the Cartesian product of parameter lists.

use clap::ValueEnum;
use sprung_analysis::present::*;

use crate::common::{load_model, Ctx, Failure, ModelArgs};
use sprung_analysis::stepinfo::Metric;
use sprung_analysis::sweep::{parse_vary, RoadMetric, Vary};

/// A step metric or a road metric.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnyMetric {
    /// A `stepinfo` figure.
    Step(Metric),
    /// A road-response figure (needs `--road`).
    Road(RoadMetric),
}

fn parse_metric(s: &str) -> Result<AnyMetric, String> {
    match RoadMetric::parse(s) {
        Ok(r) => Ok(AnyMetric::Road(r)),
        Err(_) => Metric::parse(s)
            .map(AnyMetric::Step)
            .map_err(|e| format!("{e}, road_peak, road_rms")),
    }
}

/// Output formats of `sweep`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// Aligned table with units.
    Text,
    /// CSV with a header line.
    Csv,
    /// JSON rows (keys in docs/json.md).
    Json,
    /// Markdown table.
    Markdown,
}

/// Arguments of `sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// A parameter and its values: `name=v1,v2,...` or `name=from:to:count` (repeatable;
    /// the Cartesian product is swept, the first `--vary` slowest).
    #[arg(long = "vary", value_name = "NAME=VALUES", value_parser = parse_vary, required = true)]
    pub vary: Vec<Vary>,
    /// A metric: rise_time, settling_time, overshoot, undershoot, peak, peak_time,
    /// steady_state, settling_min, settling_max, settling_time_peak_error of the step
    /// response, or road_peak, road_rms of the response to `--road` (repeatable;
    /// default rise_time, settling_time, overshoot, peak, peak_time).
    #[arg(long = "metric", value_name = "METRIC", value_parser = parse_metric)]
    pub metrics: Vec<AnyMetric>,
    /// Road for the road_peak / road_rms metrics (see `sprung road`).
    #[arg(long)]
    pub road: Option<String>,
    /// Vehicle speed over the road, m/s.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Duration of the road run, s.
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Time step of the road run, s (default: the model's sample time).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Seed of random roads.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Left/right track relation of random roads (default `coherent` for a model with
    /// left and right tracks, `identical` for a single-track model).
    #[arg(long, value_enum)]
    pub tracks: Option<crate::cmd::simulate::TracksArg>,
    /// The input stepped (default the first input).
    #[arg(long)]
    pub input: Option<String>,
    /// The output measured (default the first coordinate).
    #[arg(long)]
    pub output: Option<String>,
    /// Step height in the input's unit. Default 1 for a linear model or `--linearised`
    /// (the metrics scale with the height); required for step metrics of a nonlinear
    /// model, whose response depends on it.
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Sweep a nonlinear model's linearisation at static equilibrium (exact, fast)
    /// instead of simulating the nonlinear model at every combination (the default).
    #[arg(long)]
    pub linearised: bool,
}

/// Runs `sweep`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    let model = load_model(&a.model.model, ctx)?;
    if a.linearised {
        crate::common::note_linearised(&model, "sweep --linearised", ctx);
    } else if model.is_nonlinear() {
        ctx.warn(&format!(
            "note: {}: sweep simulates the nonlinear model at every combination (step metrics from its simulation, adaptive Dormand-Prince with every contact, stop and damper-branch change located); --linearised sweeps its linearisation instead\n",
            model.file
        ));
    }
    let file = model.file.clone();
    let fail = |e: String| Failure::input(crate::common::in_file(&file, &e));
    let input = match a.input {
        Some(i) => i,
        None => model
            .roads
            .first()
            .map(|r| r.name.clone())
            .unwrap_or_default(),
    };
    let output = match a.output {
        Some(o) => o,
        None => model
            .coords
            .first()
            .map(|c| c.name.clone())
            .unwrap_or_default(),
    };
    let road_metrics: Vec<RoadMetric> = a
        .metrics
        .iter()
        .filter_map(|m| match m {
            AnyMetric::Road(r) => Some(*r),
            AnyMetric::Step(_) => None,
        })
        .collect();
    let step_metrics: Vec<Metric> = a
        .metrics
        .iter()
        .filter_map(|m| match m {
            AnyMetric::Step(s) => Some(*s),
            AnyMetric::Road(_) => None,
        })
        .collect();
    if !road_metrics.is_empty() && a.road.is_none() {
        return Err(Failure::usage(
            "road_peak and road_rms need --road SPEC (e.g. --road iso8608:C)",
        ));
    }
    let road = match &a.road {
        None => None,
        Some(spec) => Some(sprung_analysis::sweep::RoadSweep {
            road: sprung_analysis::road::parse(spec).map_err(|e| fail(e.to_string()))?,
            run: sprung_analysis::sim::RoadRun {
                grid: sprung_analysis::sim::Grid {
                    dt: a.dt.unwrap_or(model.sample_time),
                    duration: a.duration,
                    method: sprung_analysis::sim::Method::Zoh,
                },
                speed: a.speed,
                seed: a.seed,
                tracks: crate::cmd::simulate::tracks_or_default(
                    a.tracks,
                    &model,
                    &model
                        .values_with(&a.model.set)
                        .unwrap_or_else(|_| model.defaults()),
                ),
            },
            metrics: if road_metrics.is_empty() {
                vec![RoadMetric::Peak, RoadMetric::Rms]
            } else {
                road_metrics
            },
        }),
    };
    let metrics = if step_metrics.is_empty() && road.is_some() {
        Vec::new()
    } else if step_metrics.is_empty() {
        vec![
            Metric::RiseTime,
            Metric::SettlingTime,
            Metric::Overshoot,
            Metric::Peak,
            Metric::PeakTime,
        ]
    } else {
        step_metrics
    };
    let amplitude = if metrics.is_empty() || a.linearised {
        a.amplitude.unwrap_or(1.0)
    } else {
        crate::common::step_amplitude(&model, a.amplitude, "sweep")?
    };
    let spec = sprung_analysis::sweep::SweepSpec {
        linearised: a.linearised,
        vary: a.vary,
        base: a.model.set.clone(),
        metrics,
        input,
        output,
        options: sprung_analysis::stepinfo::StepOptions {
            amplitude,
            ..Default::default()
        },
    };
    let total: usize = spec.vary.iter().map(|v| v.values.len()).product();
    let pb = terminal_progress(total, 200);
    let tick = pb.clone().map(|p| move || p.inc(1));
    let r = sprung_analysis::sweep::sweep_with_road(
        &model,
        &spec,
        road.as_ref(),
        tick.as_ref().map(|t| t as &(dyn Fn() + Sync)),
    )
    .map_err(|e| crate::common::sweep_failure(&file, &e))?;
    if let Some(p) = pb {
        p.finish_and_clear();
    }
    Ok(match a.format {
        Format::Text => r.to_text(),
        Format::Csv => r.to_csv(),
        Format::Markdown => r.to_markdown(),
        Format::Json => {
            let mut s =
                serde_json::to_string_pretty(&r.to_json()).map_err(|e| fail(e.to_string()))?;
            s.push('\n');
            s
        }
    })
}

/// A progress bar on stderr for `total` combinations, only when stderr is a terminal
/// and the sweep has at least `min` combinations (the library reports progress through
/// a callback; drawing it is the command's job).
fn terminal_progress(total: usize, min: usize) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if total < min || !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::with_draw_target(
        Some(total as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} combinations, {eta} left")
    {
        pb.set_style(style);
    }
    Some(pb)
}
