//! `sprung fmu`: the model as an FMI 3.0 (or 2.0) unit with Model Exchange and
//! Co-Simulation, its binary compiled by the local `rustc` (see the `sprung-fmu` crate).
//!
//! `--set name=value` makes the overridden values the parameters' start values (they stay
//! tunable in the FMU). An existing file is kept unless `--force` is given; a link, a
//! folder or a special file at `--out` is refused even with it ([`sprung_write`]).

use std::path::PathBuf;

use crate::common::{in_file, load_model, Ctx, Failure, ModelArgs};

/// FMI versions.
#[derive(Clone, Copy, Debug, clap::ValueEnum, PartialEq, Eq)]
pub enum FmiArg {
    /// FMI 3.0 (`binaries/x86_64-linux`).
    #[value(name = "3")]
    V3,
    /// FMI 2.0 (`binaries/linux64`).
    #[value(name = "2")]
    V2,
}

/// Arguments of `fmu`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The FMU file to write (`NAME.fmu`).
    #[arg(long)]
    pub out: PathBuf,
    /// FMI version.
    #[arg(long, value_enum, default_value_t = FmiArg::V3)]
    pub fmi: FmiArg,
    /// Step size of the default experiment, s (default: the model's sample time). The
    /// Co-Simulation step follows the importer's communication step whatever this is.
    #[arg(long, allow_negative_numbers = true)]
    pub sample_time: Option<f64>,
    /// Overwrite `--out` if it exists (a link, a folder or a special file such as a FIFO
    /// there is refused even so).
    #[arg(long)]
    pub force: bool,
}

/// Runs `fmu`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    if let Some(dt) = a.sample_time {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Failure::usage(format!(
                "--sample-time {dt}: expected a finite positive number of seconds"
            )));
        }
    }
    let out = &a.out;
    // Refused before the build: an existing file without --force; a folder, a link or a
    // special file (a FIFO, a device) even with it.
    super::check_output(Some(out), a.force)?;
    if !out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
    {
        return Err(Failure::usage(format!(
            "--out {}: expected a file name ending in .fmu (FMI's extension; importers look for it)",
            out.display()
        )));
    }
    let model = load_model(&a.model.model, ctx)?.with_defaults(&a.model.set)?;
    // A refusal of the numbers (a mass matrix that cannot be factored) located at its
    // declaration, as every other command gives it.
    sprung_derivation::evaluate(model.clone(), &[])?;
    let opts = sprung_fmu::Options {
        fmi: match a.fmi {
            FmiArg::V3 => sprung_fmu::Fmi::V3,
            FmiArg::V2 => sprung_fmu::Fmi::V2,
        },
        sample_time: a.sample_time,
        cache: None,
    };
    let fmu = sprung_fmu::export(&model, &opts).map_err(|e| match e {
        sprung_fmu::Error::Derive(e) => Failure::from(e),
        sprung_fmu::Error::Emit(e) => Failure::from(e.diagnostics(&model.file)),
        e => Failure::input(in_file(&model.file, &e.to_string())),
    })?;
    for note in &fmu.notes {
        ctx.warn(note);
    }
    // The one write path: a new file beside the target, synced and renamed into place.
    sprung_write::write(out, &fmu.bytes, a.force).map_err(|e| Failure::input(e.to_string()))?;
    ctx.warn(&format!(
        "wrote {} (FMI {}, {}{})",
        out.display(),
        match a.fmi {
            FmiArg::V3 => "3.0",
            FmiArg::V2 => "2.0",
        },
        fmu.binary_path,
        if fmu.cached {
            ", binary from the cache"
        } else {
            ""
        }
    ));
    Ok(String::new())
}
