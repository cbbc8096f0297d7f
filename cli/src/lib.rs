//! # sprung-cli: the `sprung` command as a library
//!
//! [`run`] takes the command line and returns what the process prints and its exit
//! code, so that the integration tests drive every command in-process. The binary
//! (`src/main.rs`) only writes the result out.
//!
//! Every command takes a model file, `--set name=value` (repeatable) and `--format`.
//! Errors go to stderr with `file:line:col`; the exit code is 1 for bad input and 2 for
//! bad usage. Nothing is printed on stdout when a command fails.

use clap::{Parser, Subcommand};

pub mod cmd;
pub mod common;

pub use common::{Ctx, Failure};

/// Lumped-parameter vehicle vibration models: exact derivation, code generation, analyses.
#[derive(Parser, Debug)]
#[command(name = "sprung", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Exact equations of motion M, C, K, F, G and the state space A, B.
    Derive(cmd::derive::Args),
    /// The thesis study (every model, road inputs, step metrics, sweeps, plots), or with
    /// MODEL files the study of those models, into a folder.
    Report(cmd::report::Args),
    /// A road profile as CSV `x,z`: ISO 8608 random roads, bumps, steps, potholes, files.
    Road(cmd::road::Args),
    /// Time response to a road at constant speed and to each input's own signal, from rest
    /// or an initial state, as CSV or JSON (and a plot).
    Simulate(cmd::simulate::Args),
    /// Step-response metrics (rise, settling, overshoot, peak) as MATLAB's stepinfo.
    Stepinfo(cmd::stepinfo::Args),
    /// Step metrics over the Cartesian product of parameter lists.
    Sweep(cmd::sweep::Args),
    /// The no_std Rust module that the `generated` crate compiles for a model.
    Codegen(cmd::codegen::Args),
    /// The model as an FMU (FMI 3.0 or 2.0, Model Exchange and Co-Simulation).
    Fmu(cmd::fmu::Args),
    /// Natural frequencies, damping ratios and mode shapes.
    Modes(cmd::modes::Args),
    /// Frequency response (Bode) from an input to an output.
    Frf(cmd::frf::Args),
    /// ISO 2631-1 ride comfort, suspension travel and tyre load on a random road.
    Comfort(cmd::comfort::Args),
}

/// What a run of `sprung` prints, and its exit code.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// Exit code: 0 success, 1 bad input, 2 bad usage.
    pub code: u8,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs `sprung` with a command line (the first item is the program name).
pub fn run<I, T>(args: I) -> Outcome
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let text = e.render().to_string();
            return if code == 0 {
                Outcome {
                    code,
                    stdout: text,
                    stderr: String::new(),
                }
            } else {
                Outcome {
                    code,
                    stdout: String::new(),
                    stderr: text,
                }
            };
        }
    };
    let mut ctx = Ctx {
        command: match &cli.command {
            Command::Derive(_) => "derive",
            Command::Report(_) => "report",
            Command::Road(_) => "road",
            Command::Simulate(_) => "simulate",
            Command::Stepinfo(_) => "stepinfo",
            Command::Sweep(_) => "sweep",
            Command::Codegen(_) => "codegen",
            Command::Fmu(_) => "fmu",
            Command::Modes(_) => "modes",
            Command::Frf(_) => "frf",
            Command::Comfort(_) => "comfort",
        },
        ..Ctx::default()
    };
    let result = match cli.command {
        Command::Derive(a) => cmd::derive::run(a, &mut ctx),
        Command::Report(a) => cmd::report::run(a, &mut ctx),
        Command::Road(a) => cmd::road::run(a, &mut ctx),
        Command::Simulate(a) => cmd::simulate::run(a, &mut ctx),
        Command::Stepinfo(a) => cmd::stepinfo::run(a, &mut ctx),
        Command::Sweep(a) => cmd::sweep::run(a, &mut ctx),
        Command::Codegen(a) => cmd::codegen::run(a, &mut ctx),
        Command::Fmu(a) => cmd::fmu::run(a, &mut ctx),
        Command::Modes(a) => cmd::modes::run(a, &mut ctx),
        Command::Frf(a) => cmd::frf::run(a, &mut ctx),
        Command::Comfort(a) => cmd::comfort::run(a, &mut ctx),
    };
    match result {
        Ok(stdout) => Outcome {
            code: 0,
            stdout,
            stderr: ctx.stderr,
        },
        Err(f) => {
            let mut stderr = ctx.stderr;
            stderr.push_str(f.message.trim_end());
            stderr.push('\n');
            Outcome {
                code: f.code,
                stdout: String::new(),
                stderr,
            }
        }
    }
}
