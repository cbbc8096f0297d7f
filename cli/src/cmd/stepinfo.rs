//! `sprung stepinfo`: step-response metrics as MATLAB's `stepinfo` defines them.

use clap::ValueEnum;
use sprung_analysis::{lti::Lti, FromEvaluated, PlantFromEvaluated};

use crate::common::{evaluate, Ctx, Failure, ModelArgs};

/// Output formats of `stepinfo`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// One metric per line with units.
    Text,
    /// JSON, keys in docs/json.md (contract; `rise_time`, `settling_time`, `overshoot`, `peak`, `peak_time`,
    /// `steady_state`, and extras; `null` with a reason under `notes` when undefined).
    Json,
}

/// Arguments of `stepinfo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The input stepped at t = 0 (a road or an actuator; default the first input).
    #[arg(long)]
    pub input: Option<String>,
    /// The output measured: a coordinate (its displacement) or a named output
    /// (default the first coordinate).
    #[arg(long)]
    pub output: Option<String>,
    /// Step height in the input's unit (m for roads, N for actuators). Default 1 for a
    /// linear model (its metrics scale with the height); required for a nonlinear one,
    /// whose response depends on it.
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Settling band as a fraction of |yfinal - yinit|.
    #[arg(long, default_value_t = 0.02)]
    pub settling_threshold: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Runs `stepinfo`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    let ev = evaluate(&a.model.model, &a.model.set, ctx)?;
    let file = ev.model.file.clone();
    let fail = |e: String| Failure::input(crate::common::in_file(&file, &e));
    let in_force = ctx.in_force();
    let refused = |e: String| crate::common::refused(&file, &e, &in_force);
    let lti = Lti::from_evaluated(&ev);
    let input = match &a.input {
        Some(n) => lti
            .input_index(n)
            .map_err(|e| fail(format!("--input: {e}")))?,
        None => 0,
    };
    let output = match &a.output {
        Some(n) => lti
            .output_index(n)
            .map_err(|e| fail(format!("--output: {e}")))?,
        None => 0,
    };
    if lti.inputs.is_empty() || lti.outputs.is_empty() {
        return Err(fail("the model has no input or no output".into()));
    }
    let amplitude = crate::common::step_amplitude(&ev.model, a.amplitude, "stepinfo")?;
    let o = sprung_analysis::stepinfo::StepOptions {
        amplitude,
        settling_threshold: a.settling_threshold,
        ..Default::default()
    };
    // A nonlinear model's metrics come from its simulation; a linear one's are exact.
    let s = if ev.model.is_nonlinear() {
        let plant = sprung_analysis::nonlinear::Plant::from_evaluated(&ev, &lti)
            .map_err(|e| fail(e.to_string()))?;
        sprung_analysis::nlstep::step_metrics(&plant, &lti, input, output, &o)
            .map_err(|e| refused(e.to_string()))?
    } else {
        sprung_analysis::stepinfo::stepinfo(&lti, input, output, &o)
            .map_err(|e| refused(e.to_string()))?
    };
    Ok(match a.format {
        Format::Text => sprung_analysis::present::stepinfo_text(
            &s,
            &lti.inputs[input],
            &lti.input_units[input],
            &lti.outputs[output],
            &lti.output_units[output],
            amplitude,
        ),
        Format::Json => {
            let mut v = s.to_json();
            if let Some(m) = v.as_object_mut() {
                m.insert("input".into(), lti.inputs[input].clone().into());
                m.insert("output".into(), lti.outputs[output].clone().into());
                m.insert("unit".into(), lti.output_units[output].clone().into());
                m.insert("amplitude".into(), amplitude.into());
            }
            let mut t = serde_json::to_string_pretty(&v).map_err(|e| fail(e.to_string()))?;
            t.push('\n');
            t
        }
    })
}
