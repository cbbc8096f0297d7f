//! `sprung sweep`: step metrics over the Cartesian product of parameter lists.

use clap::ValueEnum;

use crate::common::{load_model, Ctx, Failure, ModelArgs};
use analysis::stepinfo::Metric;
use analysis::sweep::{parse_vary, Vary};

/// Output formats of `sweep`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// Aligned table with units.
    Text,
    /// CSV with a header line.
    Csv,
    /// JSON rows.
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
    /// steady_state, settling_min, settling_max, settling_time_peak_error (repeatable;
    /// default rise_time, settling_time, overshoot, peak, peak_time).
    #[arg(long = "metric", value_name = "METRIC", value_parser = Metric::parse)]
    pub metrics: Vec<Metric>,
    /// The input stepped (default the first input).
    #[arg(long)]
    pub input: Option<String>,
    /// The output measured (default the first coordinate).
    #[arg(long)]
    pub output: Option<String>,
    /// Step height in the input's unit.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub amplitude: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Runs `sweep`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    let model = load_model(&a.model.model, ctx)?;
    let file = model.file.clone();
    let fail = |e: String| Failure::input(format!("{file}: error: {e}"));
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
    let metrics = if a.metrics.is_empty() {
        vec![
            Metric::RiseTime,
            Metric::SettlingTime,
            Metric::Overshoot,
            Metric::Peak,
            Metric::PeakTime,
        ]
    } else {
        a.metrics
    };
    let spec = analysis::sweep::SweepSpec {
        vary: a.vary,
        base: a.model.set.clone(),
        metrics,
        input,
        output,
        options: analysis::stepinfo::StepOptions {
            amplitude: a.amplitude,
            ..Default::default()
        },
    };
    let total: usize = spec.vary.iter().map(|v| v.values.len()).product();
    let pb = analysis::sweep::terminal_progress(total, 200);
    let r = analysis::sweep::sweep(&model, &spec, pb.as_ref()).map_err(|e| fail(e.0))?;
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
