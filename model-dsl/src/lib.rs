//! # model-dsl: the `.sprung` model language
//!
//! A `.sprung` file describes a lumped-parameter vehicle model: parameters with units,
//! rigid bodies with heave, roll and pitch, point masses, road inputs, springs, dampers,
//! tyres, anti-roll bars, actuators and named outputs. This crate parses it (with `syn`
//! over `proc_macro2` tokens, so that every error names `file:line:col`), resolves every
//! name, checks every unit, and returns a typed [`Model`]. It does no algebra: that is the
//! `sprung-derivation` crate's job.
//!
//! ```
//! let src = "
//!     param ms: kg = 500;   param mu: kg = 50;
//!     param ks: N/m = 21000; param cs: N*s/m = 1500; param kt: N/m = 150000;
//!     mass xs = ms;  mass xu = mu;  road y;
//!     spring susp: xs -- xu = ks;
//!     damper shock: xs -- xu = cs;
//!     tyre tyre: xu -- y = kt;
//!     output travel = disp(xs - xu);
//! ";
//! let model = sprung_dsl::parse(src, "qcm.sprung").unwrap();
//! assert_eq!(model.coords.len(), 2);
//! assert_eq!(model.elements.len(), 3);
//! ```
//!
//! # Errors
//! [`parse`] and [`load`] return [`Diagnostics`]: every syntax, name, unit and
//! structure error of the file at once, each with its place. They never panic.

pub mod ast;
pub mod diag;
pub mod model;
mod parse;
mod resolve;
pub mod units;

pub use ast::DofKind;
pub use diag::{Diagnostic, Diagnostics, Loc, Severity};
pub use model::*;
pub use parse::{
    all_keywords, BODY_KEYWORDS, CLAUSE_KEYWORDS, KEYWORDS, OUTPUT_FUNCTIONS, RESERVED,
};
pub use sprung_exact as exact;
pub use sprung_exact::Rational;

/// Largest model file accepted, in bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Parses and validates a model from text. `file` is used in messages only.
///
/// # Errors
/// Every problem found, in file order. Warnings alone do not fail; they are kept in
/// [`Model::warnings`].
pub fn parse(source: &str, file: &str) -> Result<Model, Diagnostics> {
    let r = parse_keep_spans(source, file);
    // The model keeps plain locations, never spans: free the thread's source map, which
    // `proc_macro2` otherwise grows by a copy of the text on every parse (a leak, and a
    // slowdown of every later span lookup, in sweeps, benchmarks and fuzzing).
    proc_macro2::extra::invalidate_current_thread_spans();
    r
}

/// Like [`parse`], but leaves `proc_macro2`'s thread-local source map alone: use this
/// inside a procedural macro, where invalidating spans is not allowed.
///
/// The text is checked for nesting, lexed into tokens (`///` and `//!` comments become
/// `#[doc]` attributes) and read by [`parse_tokens`], the one parser.
///
/// # Errors
/// See [`parse`].
pub fn parse_keep_spans(source: &str, file: &str) -> Result<Model, Diagnostics> {
    match parse::lex(source) {
        Ok(tokens) => model_of(parse::parse_tokens(tokens), file, source),
        Err(e) => {
            let mut d = Diagnostics::new(file, source);
            d.push(e);
            Err(d)
        }
    }
}

/// Parses and validates a model from tokens: the input of `sprung::model!`, or a file's
/// lexed text. The places in messages are the tokens' span locations (with
/// `proc_macro2`'s `span-locations`, the line and column in the file the tokens came
/// from). `file` is used in messages only; the diagnostics have no source text to show.
///
/// # Errors
/// See [`parse`].
pub fn parse_tokens(tokens: proc_macro2::TokenStream, file: &str) -> Result<Model, Diagnostics> {
    model_of(parse::parse_tokens(tokens), file, "")
}

/// Resolves what the parser read, or gathers its errors.
fn model_of(parsed: parse::Statements, file: &str, source: &str) -> Result<Model, Diagnostics> {
    let parse::Statements {
        items,
        mut errors,
        warnings,
    } = parsed;
    let (model, more) = if errors.is_empty() {
        resolve::resolve(items, file, source)
    } else {
        (None, Vec::new())
    };
    errors.extend(more);
    match model {
        Some(mut m) => {
            m.warnings.extend(warnings);
            m.warnings.sort_by_key(|d| d.loc.map(|l| (l.line, l.col)));
            Ok(m)
        }
        None => {
            let mut d = Diagnostics::new(file, source);
            d.items = errors;
            d.sort();
            if !d.has_errors() {
                d.push(Diagnostic::global("the model could not be read"));
            }
            Err(d)
        }
    }
}

/// Reads and parses a model file.
///
/// # Errors
/// A missing file, a directory, a file over [`MAX_FILE_BYTES`], binary or non-UTF-8
/// content, and everything [`parse`] reports.
pub fn load(path: &std::path::Path) -> Result<Model, Diagnostics> {
    let file = path.display().to_string();
    let source = read_source(path)?;
    parse(&source, &file)
}

/// Reads a model file's text with the checks of [`load`].
///
/// # Errors
/// See [`load`].
pub fn read_source(path: &std::path::Path) -> Result<String, Diagnostics> {
    let file = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => {
                "no such file; expected the path of a `.sprung` model file".to_string()
            }
            std::io::ErrorKind::PermissionDenied => {
                "permission denied; expected a readable file".to_string()
            }
            _ => format!("{e}; expected a readable `.sprung` model file"),
        };
        Diagnostics::single(&file, format!("cannot read the model file: {why}"))
    })?;
    if meta.is_dir() {
        return Err(Diagnostics::single(
            &file,
            "this is a directory: expected a `.sprung` model file",
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(Diagnostics::single(
            &file,
            format!(
                "file too large ({} bytes): expected a model file of at most {MAX_FILE_BYTES} bytes",
                meta.len()
            ),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostics::single(
            &file,
            format!("cannot read the model file: {e}; expected a readable text file"),
        )
    })?;
    decode(&bytes, &file)
}

/// Checks that bytes are text and decodes them.
///
/// # Errors
/// Binary (NUL bytes) or non-UTF-8 content, with the place of the first bad byte.
pub fn decode(bytes: &[u8], file: &str) -> Result<String, Diagnostics> {
    let place = |offset: usize| {
        let before = &bytes[..offset];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        let col = String::from_utf8_lossy(&before[start..]).chars().count() + 1;
        Loc {
            line: u32::try_from(line).unwrap_or(u32::MAX),
            col: u32::try_from(col).unwrap_or(u32::MAX),
            len: 1,
        }
    };
    if let Some(i) = bytes.iter().position(|&b| b == 0) {
        let mut d = Diagnostics::new(file, "");
        d.push(Diagnostic::error(
            place(i),
            "binary data (a NUL byte): expected a UTF-8 text model file",
        ));
        return Err(d);
    }
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_string()),
        Err(e) => {
            let mut d = Diagnostics::new(file, "");
            d.push(Diagnostic::error(
                place(e.valid_up_to()),
                "invalid UTF-8: expected a UTF-8 text model file",
            ));
            Err(d)
        }
    }
}
