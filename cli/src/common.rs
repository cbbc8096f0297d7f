//! What every command shares: reading models, `--set`, formats, errors and output.

use std::path::{Path, PathBuf};

/// What a command may print besides its result: warnings, progress notes (stderr).
#[derive(Debug, Default)]
pub struct Ctx {
    /// Text for stderr.
    pub stderr: String,
}

impl Ctx {
    /// Adds a warning or note for stderr.
    pub fn warn(&mut self, s: &str) {
        self.stderr.push_str(s);
        if !s.ends_with('\n') {
            self.stderr.push('\n');
        }
    }
}

/// A command's failure: the message for stderr and the exit code.
#[derive(Debug)]
pub struct Failure {
    /// Rendered message.
    pub message: String,
    /// 1 for bad input, 2 for bad usage.
    pub code: u8,
}

impl Failure {
    /// Bad input (exit code 1).
    pub fn input(message: impl Into<String>) -> Failure {
        Failure {
            message: headline(message.into()),
            code: 1,
        }
    }

    /// Bad usage (exit code 2).
    pub fn usage(message: impl Into<String>) -> Failure {
        Failure {
            message: headline(message.into()),
            code: 2,
        }
    }
}

/// `file: error: message`, unless the message already has its own `error:` headline (a
/// rendered diagnostic, or an error of a lower layer that names the file).
pub fn in_file(file: &str, message: &str) -> String {
    if has_headline(message) {
        message.to_string()
    } else {
        format!("{file}: error: {message}")
    }
}

/// Whether a message's first line already reads like a compiler message.
fn has_headline(message: &str) -> bool {
    let first = message.lines().next().unwrap_or_default();
    first.contains("error:") || first.contains("warning:")
}

/// Every failure reads like a compiler message: a message that does not already carry an
/// `error:` headline (rendered diagnostics do, with their `file:line:col`) gets one.
fn headline(message: String) -> String {
    if has_headline(&message) {
        message
    } else {
        format!("error: {message}")
    }
}

impl From<codegen::Error> for Failure {
    fn from(e: codegen::Error) -> Self {
        Failure::input(e.to_string())
    }
}

impl From<model_dsl::Diagnostics> for Failure {
    fn from(d: model_dsl::Diagnostics) -> Self {
        Failure::input(d.render())
    }
}

/// Parses one `--set name=value`.
pub fn parse_set(s: &str) -> Result<(String, f64), String> {
    let Some((name, value)) = s.split_once('=') else {
        return Err(format!(
            "expected NAME=VALUE (for example `ks=25000`), found `{s}`"
        ));
    };
    let name = name.trim();
    if name.is_empty() || !name.chars().all(|c| c.is_alphanumeric() || c == '_') {
        return Err(format!(
            "expected a parameter name before `=`, found `{name}`"
        ));
    }
    // NaN and infinities are numbers, so they pass here; they are bad values, not bad
    // usage, and the model rejects them (exit 1) with the parameter's place and unit.
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{name}={value}`: expected a number after `=`, found `{value}`"))?;
    Ok((name.to_string(), v))
}

/// Reads a model file; its warnings go to stderr.
pub fn load_model(path: &Path, ctx: &mut Ctx) -> Result<model_dsl::Model, Failure> {
    let m = model_dsl::load(path)?;
    if !m.warnings.is_empty() {
        let mut d = model_dsl::Diagnostics::new(&m.file, &m.source);
        d.items = m.warnings.clone();
        ctx.warn(&d.render());
    }
    Ok(m)
}

/// Loads, derives and evaluates a model with overrides.
pub fn evaluate(
    path: &Path,
    set: &[(String, f64)],
    ctx: &mut Ctx,
) -> Result<codegen::Evaluated, Failure> {
    let m = load_model(path, ctx)?;
    let ev = codegen::evaluate(m, set)?;
    warn_values(&ev.model, &ev.numeric.values, ctx);
    Ok(ev)
}

/// Writes the warning about roads without positions (no wheelbase delay) to stderr, for the
/// commands that drive a model over a road at a speed.
pub fn warn_road_placement(m: &model_dsl::Model, ctx: &mut Ctx) {
    if let Some(w) = m.road_placement_warning() {
        let mut d = model_dsl::Diagnostics::new(&m.file, &m.source);
        d.items = vec![w];
        ctx.warn(&d.render());
    }
}

/// Says on stderr that a linear analysis of a nonlinear model uses its linearisation at
/// static equilibrium (tyres in contact, stops open, dampers at their mean slope).
pub fn note_linearised(m: &model_dsl::Model, what: &str, ctx: &mut Ctx) {
    if m.is_nonlinear() {
        let names: Vec<&str> = m
            .elements
            .iter()
            .filter(|e| e.law.is_some())
            .map(|e| e.name.as_str())
            .collect();
        ctx.warn(&format!(
            "note: {}: {what} uses the linearisation at static equilibrium (tyres in contact, stops open, dampers at their mean slope) of the nonlinear elements {}; `sprung simulate` runs the nonlinear model\n",
            m.file,
            names.join(", ")
        ));
    }
}

/// Writes the warnings about parameter values (negative damping, ...) to stderr.
pub fn warn_values(m: &model_dsl::Model, values: &[f64], ctx: &mut Ctx) {
    let w = m.value_warnings(values);
    if !w.is_empty() {
        let mut d = model_dsl::Diagnostics::new(&m.file, &m.source);
        d.items = w;
        ctx.warn(&d.render());
    }
}

/// The model-file argument of every command.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    /// The `.sprung` model file.
    pub model: PathBuf,
    /// Override a parameter, `name=value` (SI units); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
}
