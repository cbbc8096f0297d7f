//! `sprung modes`: natural frequencies, damping ratios and mode shapes.

use clap::ValueEnum;
use sprung_analysis::present::*;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};

use crate::common::{evaluate, Ctx, Failure, ModelArgs};

/// Output formats of `modes`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// A table, one row per mode.
    Text,
    /// JSON, keys in docs/json.md (contract): `{"modes": [{"frequency_hz", "damping_ratio", "shape"}, ...]}`.
    Json,
}

/// Arguments of `modes`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Leave the damping out: undamped natural frequencies from `K v = w^2 M v`.
    #[arg(long)]
    pub undamped: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Runs `modes`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    let ev = evaluate(&a.model.model, &a.model.set, ctx)?;
    crate::common::note_linearised(&ev.model, "modes", ctx);
    let md = sprung_analysis::modes::modes(&Vehicle::from_evaluated(&ev), a.undamped)
        .map_err(|e| crate::common::refused(&ev.model.file, &e.to_string(), &ctx.in_force()))?;
    Ok(match a.format {
        Format::Text => md.to_text(),
        Format::Json => {
            let mut s = serde_json::to_string_pretty(&md.to_json())
                .map_err(|e| Failure::input(e.to_string()))?;
            s.push('\n');
            s
        }
    })
}
