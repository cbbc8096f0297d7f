//! `sprung derive`: the exact equations of motion, or their numbers.

use clap::ValueEnum;

use crate::common::{evaluate, load_model, Ctx, Failure, ModelArgs};

/// Output formats of `derive`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// Aligned matrices with row and column names.
    Text,
    /// JSON, keys in docs/json.md (contract).
    Json,
    /// LaTeX: the energies and the nonlinear laws as equations, the matrices as
    /// `bmatrix` blocks (also `tex`).
    #[value(alias = "tex")]
    Latex,
    /// Markdown tables.
    Markdown,
}

/// Arguments of `derive`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Evaluate at the parameter values instead of printing exact expressions.
    #[arg(long)]
    pub numeric: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Runs `derive`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    let (model, d, num) = if a.numeric {
        let ev = evaluate(&a.model.model, &a.model.set, ctx)?;
        (ev.model, ev.derivation, Some(ev.numeric))
    } else {
        let model = load_model(&a.model.model, ctx)?;
        // Values are checked even for symbolic output, so `--set` typos are caught.
        let values = model.values_with(&a.model.set)?;
        crate::common::warn_values(&model, &values, ctx);
        let d = sprung_derivation::derive(&model)?;
        (model, d, None)
    };
    let ss = if num.is_none() {
        d.symbolic_state_space()
            .map_err(|e| Failure::input(crate::common::in_file(&model.file, &e.to_string())))?
    } else {
        None
    };
    let n = num.as_ref();
    Ok(match a.format {
        Format::Text => sprung_codegen::print::text(&d, &model, ss.as_ref(), n),
        Format::Json => {
            let v = sprung_codegen::print::json(&d, &model, ss.as_ref(), n);
            let mut s =
                serde_json::to_string_pretty(&v).map_err(|e| Failure::input(e.to_string()))?;
            s.push('\n');
            s
        }
        Format::Latex => sprung_codegen::print::latex(&d, &model, ss.as_ref(), n),
        Format::Markdown => sprung_codegen::print::markdown(&d, &model, ss.as_ref(), n),
    })
}
