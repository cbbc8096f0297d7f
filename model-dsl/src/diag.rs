//! Diagnostics: every problem in a model file, with the place it was found.
//!
//! Errors are collected, never thrown one at a time: the parser recovers at statement
//! boundaries and the validator keeps going after a failed check, so a user sees every
//! mistake of a file in one run. Each diagnostic renders like a compiler message: the
//! `file:line:col`, what was expected, a "did you mean" where a name is close, and the
//! source line with a caret under the offending span.
//!
//! [`Diagnostics`] is the one diagnostic type of the workspace: the file, and for each
//! problem its severity, place ([`Loc`], when it has one), message and notes. Every stage
//! hands it on as a value (the parser and the resolver here, the derivation and the
//! numbers in `sprung_derivation::Error::diagnostics`, the emitter in `sprung_codegen::emit::Error`), and
//! only the edges render it: [`Diagnostics::render`] for the command line and the build
//! script, and the procedural macro, which places each item at its token. No caller
//! reads a place out of a rendered text.

use std::fmt;

/// A place in a source file: 1-based line and column (columns count characters), and the
/// length of the span in characters on its first line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Loc {
    /// 1-based line.
    pub line: u32,
    /// 1-based column, in characters.
    pub col: u32,
    /// Length of the span on its first line, in characters (at least 1 when rendered).
    pub len: u32,
}

impl Loc {
    /// The location of a `proc_macro2` span (1-based line and column).
    pub fn of(span: proc_macro2::Span) -> Loc {
        let s = span.start();
        let e = span.end();
        let len = if e.line == s.line {
            e.column.saturating_sub(s.column)
        } else {
            1
        };
        Loc {
            line: u32::try_from(s.line).unwrap_or(u32::MAX),
            col: u32::try_from(s.column + 1).unwrap_or(u32::MAX),
            len: u32::try_from(len).unwrap_or(1),
        }
    }

    /// The location of an identifier's span, `chars` characters long: the same as
    /// [`Loc::of`] (an identifier is on one line), with one span lookup instead of two.
    pub fn of_ident(span: proc_macro2::Span, chars: usize) -> Loc {
        let s = span.start();
        Loc {
            line: u32::try_from(s.line).unwrap_or(u32::MAX),
            col: u32::try_from(s.column + 1).unwrap_or(u32::MAX),
            len: u32::try_from(chars).unwrap_or(1),
        }
    }

    /// The location spanning from `self` to the end of `other` when both are on one line.
    pub fn to(self, other: Loc) -> Loc {
        if other.line == self.line && other.col >= self.col {
            Loc {
                len: other.col + other.len - self.col,
                ..self
            }
        } else {
            self
        }
    }
}

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Severity {
    /// The model cannot be used.
    Error,
    /// The model can be used, but something deserves attention (a rigid-body mode, say).
    Warning,
}

/// One problem found in a model, or in the parameters given for it.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Where, when the problem has a place in the file.
    pub loc: Option<Loc>,
    /// What is wrong and what was expected.
    pub message: String,
    /// Further notes ("did you mean", "first defined here at 3:7", ...).
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// An error at a place.
    pub fn error(loc: Loc, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            loc: Some(loc),
            message: message.into(),
            notes: Vec::new(),
        }
    }

    /// An error with no place in the file.
    pub fn global(message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            loc: None,
            message: message.into(),
            notes: Vec::new(),
        }
    }

    /// A warning at a place.
    pub fn warning(loc: Loc, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            loc: Some(loc),
            message: message.into(),
            notes: Vec::new(),
        }
    }

    /// Adds a note.
    pub fn note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }

    /// Adds "did you mean `x`?" when one of `candidates` is close to `name`.
    pub fn suggest<'a>(self, name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Self {
        match did_you_mean(name, candidates) {
            Some(best) => self.note(format!("did you mean `{best}`?")),
            None => self,
        }
    }
}

/// The candidate closest to `name`, when it is close enough to be a likely typo (it
/// lives below the language, in `sprung_exact::names`, so that the numeric crates' messages
/// suggest names the same way).
pub use sprung_exact::names::did_you_mean;

/// All the problems of one model file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// The file name, as given by the user.
    pub file: String,
    /// The source text, for snippets (empty when the file could not be read).
    pub source: String,
    /// The problems, in the order of the file.
    pub items: Vec<Diagnostic>,
}

impl Diagnostics {
    /// An empty list for `file`.
    pub fn new(file: &str, source: &str) -> Diagnostics {
        Diagnostics {
            file: file.to_string(),
            source: source.to_string(),
            items: Vec::new(),
        }
    }

    /// A single error with no place, for `file`.
    pub fn single(file: &str, message: impl Into<String>) -> Diagnostics {
        Diagnostics {
            file: file.to_string(),
            source: String::new(),
            items: vec![Diagnostic::global(message)],
        }
    }

    /// Adds one.
    pub fn push(&mut self, d: Diagnostic) {
        self.items.push(d);
    }

    /// The list with `note` added to its last error (to its last item when it has no
    /// error): for a caller that knows more about the circumstances of a refusal than the
    /// layer that found it (the command line's command and `--set` values in force). An
    /// empty list has nothing to note and stays empty.
    pub fn noted(mut self, note: impl Into<String>) -> Diagnostics {
        let last = self
            .items
            .iter()
            .rposition(|d| d.severity == Severity::Error)
            .or(self.items.len().checked_sub(1));
        if let Some(i) = last {
            self.items[i].notes.push(note.into());
        }
        self
    }

    /// Whether any item is an error.
    pub fn has_errors(&self) -> bool {
        self.items.iter().any(|d| d.severity == Severity::Error)
    }

    /// The errors only.
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.items.iter().filter(|d| d.severity == Severity::Error)
    }

    /// Sorts by place (stable, so that equal places keep the order they were found in).
    pub fn sort(&mut self) {
        self.items
            .sort_by_key(|d| d.loc.map(|l| (l.line, l.col)).unwrap_or((0, 0)));
    }

    /// Renders every item like a compiler message, with source snippets.
    pub fn render(&self) -> String {
        let mut out = String::new();
        for d in &self.items {
            render_one(&mut out, &self.file, &self.source, d);
        }
        let errors = self.errors().count();
        if errors > 1 {
            out.push_str(&format!("error: {errors} errors in {}\n", self.file));
        }
        out
    }
}

fn render_one(out: &mut String, file: &str, source: &str, d: &Diagnostic) {
    let kind = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    match d.loc {
        Some(l) => {
            out.push_str(&format!(
                "{file}:{}:{}: {kind}: {}\n",
                l.line, l.col, d.message
            ));
            if let Some(text) = source.lines().nth(l.line.saturating_sub(1) as usize) {
                // Long lines are cut to a window around the column, marked with `...`.
                let col = l.col.saturating_sub(1) as usize;
                let skip = col.saturating_sub(60);
                let mut text: String = text.chars().skip(skip).take(120).collect();
                let mut col = col - skip;
                if skip > 0 {
                    text.insert_str(0, "...");
                    col += 3;
                }
                let num = l.line.to_string();
                let pad = " ".repeat(num.len());
                let lead: String = text
                    .chars()
                    .take(col)
                    .map(|c| if c == '\t' { '\t' } else { ' ' })
                    .collect();
                let carets = "^".repeat(l.len.clamp(1, 80) as usize);
                out.push_str(&format!(
                    "{pad} |\n{num} | {text}\n{pad} | {lead}{carets}\n"
                ));
            }
        }
        None => out.push_str(&format!("{file}: {kind}: {}\n", d.message)),
    }
    for n in &d.notes {
        out.push_str(&note_line(n));
    }
}

/// A note as a rendered diagnostic ends with it, `  = note: ...` and a newline: for a
/// caller that adds a note to a message a lower layer has already rendered (the CLI's
/// command and `--set` values in force).
pub fn note_line(note: &str) -> String {
    format!("  = note: {note}\n")
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

impl std::error::Error for Diagnostics {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_note_goes_to_the_last_error() {
        let at = Loc {
            line: 2,
            col: 1,
            len: 1,
        };
        let mut d = Diagnostics::new("f.sprung", "a\nb\n");
        d.push(Diagnostic::error(at, "first"));
        d.push(Diagnostic::error(at, "second"));
        d.push(Diagnostic::warning(at, "a warning"));
        let d = d.noted("in force");
        let notes: Vec<usize> = d.items.iter().map(|i| i.notes.len()).collect();
        assert_eq!(notes, [0, 1, 0]);
        assert_eq!(d.items[1].notes, ["in force"]);
        // Without errors, the last item; an empty list stays empty.
        let mut w = Diagnostics::new("f.sprung", "");
        w.push(Diagnostic::warning(at, "only"));
        assert_eq!(w.noted("n").items[0].notes, ["n"]);
        assert!(Diagnostics::new("f.sprung", "").noted("n").items.is_empty());
    }

    #[test]
    fn identifier_locations_match_span_locations() {
        let src = "param  kf: N/m = 1;\n\tmass x\u{e9}t\u{e9} = r#type + caf\u{e9}_2;\n /* \u{1f697} */ a";
        let tokens: proc_macro2::TokenStream = src.parse().unwrap();
        let mut n = 0;
        for t in tokens {
            if let proc_macro2::TokenTree::Ident(id) = t {
                let chars = id.to_string().chars().count();
                assert_eq!(Loc::of_ident(id.span(), chars), Loc::of(id.span()), "{id}");
                n += 1;
            }
        }
        assert_eq!(n, 9);
    }
}
