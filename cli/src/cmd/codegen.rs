//! `sprung codegen`: the `no_std` Rust module that `generated/build.rs` emits for a model.
//!
//! Without `--set` the output is byte for byte the file the `generated` crate compiles. With
//! `--set name=value` the overridden values become the module's defaults (`Params::DEFAULT`,
//! and the build-time `PHI`, `GAMMA`), after the same validation as every other command.

use crate::common::{load_model, Ctx, Failure, ModelArgs};

/// Arguments of `codegen`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Runs `codegen`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    // Validates the overrides (unknown or derived names, non-physical values).
    let model = load_model(&a.model.model, ctx)?.with_defaults(&a.model.set)?;
    // The numbers at these defaults first, by the one evaluation of every command: a
    // refusal (a mass matrix that cannot be factored) is located at its declaration.
    sprung_derivation::evaluate(model.clone(), &[])?;
    let d = sprung_codegen::lower(&model)?;
    sprung_codegen::emit::module(&d, &sprung_codegen::emit::Options::default())
        .map_err(|e| Failure::from(e.diagnostics(&model.file)))
}
