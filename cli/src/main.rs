//! `sprung`: the command line of the workspace.
//!
//! Every command takes a model file, `--set name=value` (repeatable) and `--format`.
//! Errors go to stderr with `file:line:col`; the exit code is 1 for bad input and 2 for
//! bad usage. Nothing is printed on stdout when a command fails.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod common;

/// Lumped-parameter vehicle vibration models: exact derivation, code generation, analyses.
#[derive(Parser, Debug)]
#[command(name = "sprung", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Exact equations of motion M, C, K, F, G and the state space A, B.
    Derive(cmd::derive::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Derive(a) => cmd::derive::run(a),
    };
    match result {
        Ok(out) => common::emit(out),
        Err(e) => e.report(),
    }
}
