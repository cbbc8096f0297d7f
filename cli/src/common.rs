//! What every command shares: reading models, `--set`, formats, errors and output.

use std::path::{Path, PathBuf};

/// What a command may print besides its result: warnings, progress notes (stderr).
#[derive(Debug, Default)]
pub struct Ctx {
    /// Text for stderr.
    pub stderr: String,
    /// The command running (`modes`, `simulate`, ...), for the notes of its refusals.
    pub command: &'static str,
    /// The `--set` values in force, once the model is evaluated with them.
    pub set: Vec<(String, f64)>,
}

impl Ctx {
    /// The note a refusal of the numeric path carries: the command and the `--set` values
    /// in force, `` in `sprung modes` with --set ms=1e300 (the other parameters as in the
    /// file) ``.
    pub fn in_force(&self) -> String {
        let values = if self.set.is_empty() {
            "the parameters as in the file".to_string()
        } else {
            let set: Vec<String> = self
                .set
                .iter()
                .map(|(n, v)| format!("--set {n}={}", sprung_dsl::exact::fmt::num(*v)))
                .collect();
            format!("{} (the other parameters as in the file)", set.join(" "))
        };
        format!("in `sprung {}` with {values}", self.command)
    }

    /// Adds a warning or note for stderr.
    pub fn warn(&mut self, s: &str) {
        self.stderr.push_str(s);
        if !s.ends_with('\n') {
            self.stderr.push('\n');
        }
    }
}

/// A command's failure: the message for stderr and the exit code.
///
/// The message is rendered here, at the edge, from typed values: a model's
/// [`sprung_dsl::Diagnostics`] (its `file:line:col` and carets), a `sprung_derivation::Error` through
/// its diagnostics, a message in a file ([`in_file`]), or a plain message, which gets the
/// `error:` headline of a compiler message. Which is which is decided by the value's type,
/// never by reading the text.
#[derive(Debug)]
pub struct Failure {
    /// Rendered message.
    pub message: String,
    /// 1 for bad input, 2 for bad usage.
    pub code: u8,
}

/// The text of a [`Failure`]: a plain message (a `String` or `&str`, rendered
/// `error: message`), or one already rendered from diagnostics ([`in_file`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Text {
    /// A message without a file or place.
    Plain(String),
    /// Diagnostics, rendered by [`sprung_dsl::Diagnostics::render`].
    Rendered(String),
}

impl Text {
    fn render(self) -> String {
        match self {
            Text::Plain(m) => format!("error: {m}"),
            Text::Rendered(m) => m,
        }
    }
}

impl From<String> for Text {
    fn from(m: String) -> Self {
        Text::Plain(m)
    }
}

impl From<&str> for Text {
    fn from(m: &str) -> Self {
        Text::Plain(m.to_string())
    }
}

impl From<&sprung_dsl::Diagnostics> for Text {
    fn from(d: &sprung_dsl::Diagnostics) -> Self {
        Text::Rendered(d.render())
    }
}

impl Failure {
    /// Bad input (exit code 1).
    pub fn input(message: impl Into<Text>) -> Failure {
        Failure {
            message: message.into().render(),
            code: 1,
        }
    }

    /// Bad usage (exit code 2).
    pub fn usage(message: impl Into<Text>) -> Failure {
        Failure {
            message: message.into().render(),
            code: 2,
        }
    }
}

/// `message` as an error of the model file `file`, `file: error: message`: one diagnostic
/// without a place, rendered.
pub fn in_file(file: &str, message: &str) -> Text {
    Text::from(&sprung_dsl::Diagnostics::single(file, message))
}

/// A refusal of the numeric path (a mass matrix that cannot be factored, an unstable or
/// ill-conditioned model, a step limit) in the file `file`, with the note `in_force` (see
/// [`Ctx::in_force`]).
pub fn refused(file: &str, message: &str, in_force: &str) -> Failure {
    refusal(sprung_dsl::Diagnostics::single(file, message), in_force)
}

/// Diagnostics of a refusal of the numbers, with the note `in_force` on their error.
fn refusal(d: sprung_dsl::Diagnostics, in_force: &str) -> Failure {
    Failure::input(&d.noted(in_force))
}

impl From<sprung_derivation::Error> for Failure {
    fn from(e: sprung_derivation::Error) -> Self {
        Failure::from(e.into_diagnostics())
    }
}

impl From<sprung_dsl::Diagnostics> for Failure {
    fn from(d: sprung_dsl::Diagnostics) -> Self {
        Failure::input(&d)
    }
}

/// A failed sweep of the model file `file`: the model's own error (its derivation, a
/// combination's values) as its diagnostics, any other as a message in the file.
pub fn sweep_failure(file: &str, e: &sprung_analysis::sweep::SweepError) -> Failure {
    match model_error(e) {
        Some(m) => Failure::from(m.diagnostics()),
        None => Failure::input(in_file(file, &e.to_string())),
    }
}

/// The `sprung_derivation::Error` inside a sweep's error, when it is the model's.
fn model_error(e: &sprung_analysis::sweep::SweepError) -> Option<&sprung_derivation::Error> {
    let sprung_analysis::sweep::SweepError::Model(b) = e else {
        return None;
    };
    match b.downcast_ref::<sprung_analysis::sweep::MemberError>() {
        Some(sprung_analysis::sweep::MemberError::Model(m)) => Some(m),
        Some(_) => None,
        None => b.downcast_ref::<sprung_derivation::Error>(),
    }
}

/// A failed report: the model's errors as their diagnostics, the study's own refusals of
/// a model (which name their file) as they render, anything else as a plain message.
pub fn report_failure(e: sprung_report::ReportError) -> Failure {
    use sprung_report::ReportError as R;
    match e {
        R::Model(d) => Failure::from(d),
        R::Derive(e) => Failure::from(e),
        R::NoParam { .. } | R::NoCoord { .. } => Failure::input(Text::Rendered(e.to_string())),
        R::Sweep(s) => match model_error(&s) {
            Some(m) => Failure::from(m.diagnostics()),
            None => Failure::input(s.to_string()),
        },
        e => Failure::input(e.to_string()),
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
    // NaN and infinities spelled as such are numbers, so they pass here; they are bad
    // values, not bad usage, and the model rejects them (exit 1) with the parameter's place
    // and unit. A decimal that rounds to an infinity (`1e999`) or to zero (`1e-999`) is
    // not the number written: refused here, naming the text, never echoed as `inf` or `0`.
    let text = value.trim();
    let v: f64 = text
        .parse()
        .map_err(|_| format!("`{name}={value}`: expected a number after `=`, found `{value}`"))?;
    let spelled_infinite = {
        let t = text.trim_start_matches(['+', '-']).to_ascii_lowercase();
        t == "inf" || t == "infinity"
    };
    if v.is_infinite() && !spelled_infinite {
        return Err(format!(
            "`{name}={value}`: `{text}` overflows double precision (magnitudes up to {}); expected a finite number",
            sprung_dsl::exact::fmt::num(f64::MAX)
        ));
    }
    let mantissa = text.split(['e', 'E']).next().unwrap_or_default();
    if v == 0.0 && mantissa.chars().any(|c| matches!(c, '1'..='9')) {
        return Err(format!(
            "`{name}={value}`: `{text}` underflows to zero at double precision (magnitudes from {}); expected a number within that range, or 0",
            sprung_dsl::exact::fmt::num(f64::from_bits(1))
        ));
    }
    Ok((name.to_string(), v))
}

/// Reads a model file; its warnings go to stderr.
pub fn load_model(path: &Path, ctx: &mut Ctx) -> Result<sprung_dsl::Model, Failure> {
    let m = sprung_dsl::load(path)?;
    if !m.warnings.is_empty() {
        let mut d = sprung_dsl::Diagnostics::new(&m.file, &m.source);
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
) -> Result<sprung_derivation::Evaluated, Failure> {
    let m = load_model(path, ctx)?;
    ctx.set = set.to_vec();
    let ev = sprung_derivation::evaluate(m, set).map_err(|e| {
        if e.is_refusal() {
            // The values pass every rule, but the numbers refuse them: say where and how.
            refusal(e.into_diagnostics(), &ctx.in_force())
        } else {
            Failure::from(e)
        }
    })?;
    warn_values(&ev.model, &ev.numeric.values, ctx);
    Ok(ev)
}

/// Writes the warning about roads without positions (no wheelbase delay) to stderr, for the
/// commands that drive a model over a road at a speed.
pub fn warn_road_placement(m: &sprung_dsl::Model, ctx: &mut Ctx) {
    if let Some(w) = m.road_placement_warning() {
        let mut d = sprung_dsl::Diagnostics::new(&m.file, &m.source);
        d.items = vec![w];
        ctx.warn(&d.render());
    }
}

/// Says on stderr that a linear analysis of a nonlinear model uses its linearisation at
/// static equilibrium (tyres in contact, stops open, dampers at their mean slope).
pub fn note_linearised(m: &sprung_dsl::Model, what: &str, ctx: &mut Ctx) {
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
pub fn warn_values(m: &sprung_dsl::Model, values: &[f64], ctx: &mut Ctx) {
    let w = m.value_warnings(values);
    if !w.is_empty() {
        let mut d = sprung_dsl::Diagnostics::new(&m.file, &m.source);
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

/// The step height of `stepinfo` and `sweep`: as given, else 1 in the input's unit for a
/// linear model (the unit step, whose metrics scale with the height). A nonlinear
/// model's response depends on the height (a 1 m step lifts its wheels off the road and
/// closes its stops), so it has no default there: a usage error names the flag and a
/// typical value.
pub fn step_amplitude(
    m: &sprung_dsl::Model,
    given: Option<f64>,
    command: &str,
) -> Result<f64, Failure> {
    match given {
        Some(a) => Ok(a),
        None if !m.is_nonlinear() => Ok(1.0),
        None => Err(Failure::usage(format!(
            "`sprung {command}` on `{}`: expected --amplitude: the step response of a model with nonlinear elements depends on the step's height (a unit step of 1 m lifts wheels off the road and closes stops); give it in the input's unit, for example --amplitude 0.05 for a 5 cm kerb",
            m.file
        ))),
    }
}
