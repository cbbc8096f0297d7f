//! The `sprung` binary: runs [`sprung_cli::run`] and writes its outcome.

use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let out = sprung_cli::run(std::env::args_os());
    let _ = std::io::stderr().lock().write_all(out.stderr.as_bytes());
    let mut so = std::io::stdout().lock();
    // A closed pipe (`| head`) is not an error of the model.
    let _ = so.write_all(out.stdout.as_bytes()).and_then(|_| so.flush());
    ExitCode::from(out.code)
}
