//! # sprung-macros: the inline form of the `.sprung` language
//!
//! [`model!`] takes a model written in the `.sprung` language, as tokens, and expands to
//! `pub mod <model name> { ... }` holding exactly the module that `codegen::emit::module`
//! writes for a model file (the `generated` crate's modules): the same parser
//! (`model_dsl::parse_keep_spans`), the same exact derivation, the same emitter. Use it
//! through the facade, `sprung::model! { ... }`.
//!
//! # From tokens back to text
//! The model language is parsed from text, so the macro writes its input back as text. It
//! does not use `TokenStream::to_string()`, which puts everything on one line: each token
//! is written at the line and column its span has in the invoking file (spaces and newlines
//! fill the gaps; tokens without a usable position are separated by one space, and a joint
//! punctuation such as the first `-` of `--` is glued to the next). Doc comments arrive as
//! `#[doc = ".."]` and `#![doc = ".."]` attributes and are written back as the `///` and
//! `//!` lines they came from (a doc text with a line break stays an attribute, which the
//! language also accepts). So the text is the source, line for line, and the
//! `file:line:col` of every message is the line and column in the invoking source file,
//! with the file named `model!`. Tokens passed on by a `macro_rules!` macro keep their
//! places too.
//!
//! # Errors
//! Every error of the model becomes one `compile_error!` carrying the compiler-style
//! message (`model!:LINE:COL: error: ...`, with the snippet and notes), spanned at the input
//! token that starts at or before that place, so that the compiler underlines it. Errors
//! without a place (from the derivation or the emitter: default parameters that give no
//! usable model, a name that is a Rust keyword) are spanned at the whole invocation. The
//! macro never panics. Warnings of the model (unused parameters, say) are dropped: a
//! procedural macro cannot emit warnings on stable Rust; run `sprung derive` on the same
//! text in a file to see them.
//!
//! # Spans
//! The model is parsed with `proc_macro2`'s fallback implementation forced on for the
//! duration (and switched back afterwards, also on unwinding), because inside a procedural
//! macro the compiler's `proc_macro` would give every token parsed from a string the
//! location of the call site, and every message the same line and column.
//!
//! The emitted module is parsed back into tokens with call-site spans; the model must name
//! itself (`model NAME;`), since there is no file to take the name from.
//!
//! Written by hand because no crate turns a token stream back into text with its layout
//! and maps a text position back to a token's span; both are small.

use proc_macro2::{Delimiter, Spacing, Span, TokenStream, TokenTree};
use quote::{quote, quote_spanned};

/// The file name in the macro's messages.
const FILE: &str = "model!";

/// A vehicle model in the `.sprung` language, inline: expands to `pub mod <name> { ... }`,
/// the same `#![no_std]`-compatible module the `generated` crate holds for a model file.
///
/// ```text
/// sprung::model! {
///     //! Two masses on mounts.
///     model pair;
///     /// Mass.
///     param m: kg = 10;
///     // ...
/// }
/// let model = pair::Model::new(&pair::Params::default()).unwrap();
/// ```
///
/// Errors in the model become `compile_error!`s at the offending tokens; see the crate
/// docs.
#[proc_macro]
pub fn model(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    expand(input.into()).into()
}

/// The macro's implementation over `proc_macro2` tokens (testable outside a macro).
fn expand(input: TokenStream) -> TokenStream {
    let layout = Layout::of(input);
    let emitted = {
        let _fallback = ForceFallback::new();
        emit(&layout.text)
    };
    match emitted {
        // The name was checked to be an identifier; parsing rather than `Ident::new`
        // keeps even a surprise from panicking.
        Ok((name, doc, text)) => match format!("pub mod {name} {{\n{text}\n}}")
            .parse::<TokenStream>()
        {
            Ok(module) => {
                let doc = if doc.trim().is_empty() {
                    format!(" The `{name}` model, from `sprung::model!`.")
                } else {
                    // Model prose: brackets are not intra-doc links.
                    doc.replace('[', "\\[").replace(']', "\\]")
                };
                // Every emitted token has the call-site span, which covers the whole
                // invocation, over many lines; clippy's formatting lint then takes each
                // `a - b` array element for a missing comma. The code is the emitter's
                // (clean in the `generated` crate), so that lint is off here.
                quote! {
                    #[doc = #doc]
                    #[allow(clippy::possible_missing_comma)]
                    #module
                }
            }
            Err(e) => errors(&[(
                None,
                format!("{FILE}: error: internal error: the emitted module does not tokenise: {e}"),
            )]),
        },
        Err(list) => errors(
            &list
                .into_iter()
                .map(|(loc, msg)| (loc.and_then(|l| layout.span_at(l)), msg))
                .collect::<Vec<_>>(),
        ),
    }
}

/// One `compile_error!` per message, at its span (the call site when there is none).
fn errors(list: &[(Option<Span>, String)]) -> TokenStream {
    let mut out = TokenStream::new();
    for (span, msg) in list {
        let span = span.unwrap_or_else(Span::call_site);
        let msg = msg.trim_end();
        out.extend(quote_spanned! {span=> ::core::compile_error!(#msg); });
    }
    out
}

/// Parses, derives and emits: `(module name, model doc, module text)`, or the messages
/// with their places. Creates no `proc_macro2` value that outlives the call.
#[allow(clippy::type_complexity)]
fn emit(text: &str) -> Result<(String, String, String), Vec<(Option<model_dsl::Loc>, String)>> {
    let global = |msg: String| vec![(None, format!("{FILE}: error: {msg}"))];
    let model = model_dsl::parse_keep_spans(text, FILE).map_err(|d| {
        d.errors()
            .map(|e| {
                let one = model_dsl::Diagnostics {
                    file: d.file.clone(),
                    source: d.source.clone(),
                    items: vec![e.clone()],
                };
                (e.loc, one.render())
            })
            .collect::<Vec<_>>()
    })?;
    if model.name == FILE {
        return Err(global(
            "an inline model has no file to take its name from: expected `model NAME;`".into(),
        ));
    }
    let d = codegen::lower(&model).map_err(|e| vec![(None, e.to_string())])?;
    let name = codegen::emit::module_name(&d).map_err(|e| global(e.to_string()))?;
    let text = codegen::emit::module(&d, &codegen::emit::Options::default())
        .map_err(|e| global(e.to_string()))?;
    Ok((name, model.doc.clone(), text))
}

/// Forces `proc_macro2`'s fallback implementation while alive (see the crate docs).
struct ForceFallback;

impl ForceFallback {
    fn new() -> Self {
        proc_macro2::fallback::force();
        ForceFallback
    }
}

impl Drop for ForceFallback {
    fn drop(&mut self) {
        proc_macro2::fallback::unforce();
    }
}

/// A doc attribute at the start of `tts` (`#[doc = ".."]` or `#![doc = ".."]`, as the
/// compiler turns `///` and `//!` comments into) written back as that comment: the number of
/// tokens it takes, the comment and the span of its `#`. `None` for anything else, and for
/// a text that a line comment cannot hold (a line break, or a leading `/`, which would make
/// `////`, a plain comment); those stay attributes, which the language also accepts.
fn doc_comment(tts: &[TokenTree]) -> Option<(usize, String, Span)> {
    let hash = match tts.first()? {
        TokenTree::Punct(p) if p.as_char() == '#' => p.span(),
        _ => return None,
    };
    let inner = matches!(tts.get(1)?, TokenTree::Punct(p) if p.as_char() == '!');
    let at = if inner { 2 } else { 1 };
    let group = match tts.get(at)? {
        TokenTree::Group(g) if g.delimiter() == Delimiter::Bracket => g.stream(),
        _ => return None,
    };
    let parts: Vec<TokenTree> = group.into_iter().collect();
    let lit = match parts.as_slice() {
        [TokenTree::Ident(d), TokenTree::Punct(eq), TokenTree::Literal(l)]
            if d == "doc" && eq.as_char() == '=' =>
        {
            l.clone()
        }
        _ => return None,
    };
    let value = syn::parse2::<syn::LitStr>(TokenTree::Literal(lit).into())
        .ok()?
        .value();
    if value.contains(['\n', '\r']) || value.starts_with('/') {
        return None;
    }
    let mark = if inner { "//!" } else { "///" };
    Some((at + 1, format!("{mark}{value}"), hash))
}

/// The input written back as text, and where each token went.
struct Layout {
    text: String,
    /// 1-based line of the write position.
    line: usize,
    /// 0-based column (in characters) of the write position.
    col: usize,
    /// The previous token was a joint punctuation: write the next one right after it.
    glue: bool,
    /// `(line, 1-based column, span)` of every token, in text order.
    marks: Vec<(usize, usize, Span)>,
}

impl Layout {
    fn of(input: TokenStream) -> Layout {
        let mut l = Layout {
            text: String::new(),
            line: 1,
            col: 0,
            glue: false,
            marks: Vec::new(),
        };
        l.stream(input);
        l
    }

    fn stream(&mut self, input: TokenStream) {
        let tts: Vec<TokenTree> = input.into_iter().collect();
        let mut i = 0;
        while i < tts.len() {
            if let Some((n, comment, span)) = doc_comment(&tts[i..]) {
                self.token(&comment, span);
                // A line comment ends its line.
                self.text.push('\n');
                self.line += 1;
                self.col = 0;
                i += n;
                continue;
            }
            match &tts[i] {
                TokenTree::Group(g) => {
                    let (open, close) = match g.delimiter() {
                        Delimiter::Parenthesis => ("(", ")"),
                        Delimiter::Brace => ("{", "}"),
                        Delimiter::Bracket => ("[", "]"),
                        Delimiter::None => ("", ""),
                    };
                    if !open.is_empty() {
                        self.token(open, g.span_open());
                    }
                    self.stream(g.stream());
                    if !close.is_empty() {
                        self.token(close, g.span_close());
                    }
                }
                TokenTree::Ident(id) => self.token(&id.to_string(), id.span()),
                TokenTree::Literal(x) => self.token(&x.to_string(), x.span()),
                TokenTree::Punct(p) => {
                    self.token(&p.as_char().to_string(), p.span());
                    self.glue = p.spacing() == Spacing::Joint;
                }
            }
            i += 1;
        }
    }

    /// Writes one token at its span's place when that is ahead, else after a space.
    fn token(&mut self, s: &str, span: Span) {
        let at = span.start();
        let ahead = at.line > self.line || (at.line == self.line && at.column >= self.col);
        if at.line >= 1 && ahead {
            while self.line < at.line {
                self.text.push('\n');
                self.line += 1;
                self.col = 0;
            }
            while self.col < at.column {
                self.text.push(' ');
                self.col += 1;
            }
        } else if !self.glue && !self.text.is_empty() && !self.text.ends_with('\n') {
            self.text.push(' ');
            self.col += 1;
        }
        self.glue = false;
        self.marks.push((self.line, self.col + 1, span));
        for c in s.chars() {
            self.text.push(c);
            if c == '\n' {
                self.line += 1;
                self.col = 0;
            } else {
                self.col += 1;
            }
        }
    }

    /// The span of the token that starts at or last before a place of the text.
    fn span_at(&self, loc: model_dsl::Loc) -> Option<Span> {
        let key = (loc.line as usize, loc.col as usize);
        let i = self.marks.partition_point(|&(l, c, _)| (l, c) <= key);
        self.marks.get(i.checked_sub(1)?).map(|m| m.2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(s: &str) -> TokenStream {
        s.parse().expect("test input tokenises")
    }

    const QCM: &str = "
        //! A quarter car.
        model q;
        /// Sprung mass.
        param ms: kg = 500;
        param mu: kg = 50;
        param ks: N/m = 21000;
        /// Damping.
        param cs: N*s/m = 1500;
        param kt: N/m = 150000;
        param I: kg*m^2 = 1;
        mass xs = ms; mass xu = mu; road y;
        spring susp: xs -- xu = ks;
        damper shock: xs -- xu = cs;
        tyre tyre: xu -- y = kt;
        output travel = disp(xs - xu);
    ";

    #[test]
    fn layout_keeps_lines_columns_and_glued_punctuation() {
        let l = Layout::of(tokens(QCM));
        // Doc comments come back as attributes, at the comment's place.
        // Doc attributes become doc comments again: the text is the source, line for line.
        assert_eq!(l.text.trim_end(), QCM.trim_end());
        for s in [
            "spring susp: xs -- xu = ks;",
            "param cs: N*s/m = 1500;",
            "param I: kg*m^2 = 1;",
            "output travel = disp(xs - xu);",
        ] {
            assert!(l.text.contains(s), "`{s}` missing from:\n{}", l.text);
        }
        // Every token is at its original line and column.
        let src: Vec<&str> = QCM.lines().collect();
        let out: Vec<&str> = l.text.lines().collect();
        assert_eq!(out[13], src[13]);
        assert_eq!(out[4], src[4]);
    }

    #[test]
    fn layout_without_positions_separates_tokens_and_glues_joint_punctuation() {
        // Tokens built by `quote!` have no place: one space apart.
        let l = Layout::of(quote! {
            #[doc = " A spring."]
            spring s: a -- b = k;
            #[doc = "two\nlines"]
            param c: N*s/m = 1;
        });
        assert_eq!(
            l.text,
            "/// A spring.\nspring s : a - - b = k ; # [ doc = \"two\\nlines\" ] param c : N * s / m = 1 ;"
        );
        let m = model_dsl::parse_keep_spans(
            &format!(
                "model t; param k: N/m = 1; param m: kg = 1; mass a = m; mass b = m;\n{}",
                l.text
            ),
            FILE,
        )
        .map_err(|d| d.render())
        .expect("parses");
        assert_eq!(m.elements.len(), 1);
        assert_eq!(
            m.params
                .iter()
                .find(|p| p.name == "c")
                .map(|p| p.doc.as_str()),
            Some("two\nlines")
        );
        // A joint punctuation is glued to the next one.
        let joint: TokenStream = [
            TokenTree::Punct(proc_macro2::Punct::new('-', Spacing::Joint)),
            TokenTree::Punct(proc_macro2::Punct::new('-', Spacing::Alone)),
            TokenTree::Ident(proc_macro2::Ident::new("b", Span::call_site())),
        ]
        .into_iter()
        .collect();
        assert_eq!(Layout::of(joint).text, "-- b");
    }

    #[test]
    fn round_trip_parses_with_docs_and_units() {
        let l = Layout::of(tokens(QCM));
        let m = model_dsl::parse_keep_spans(&l.text, FILE).expect("the model parses");
        assert_eq!(m.name, "q");
        assert_eq!(m.doc, "A quarter car.");
        let p = |n: &str| m.params.iter().find(|p| p.name == n).expect("param");
        assert_eq!(p("ms").doc, "Sprung mass.");
        assert_eq!(p("cs").doc, "Damping.");
        assert_eq!(p("mu").doc, "");
        assert_eq!(m.coords.len(), 2);
        assert_eq!(m.elements.len(), 3);
    }

    #[test]
    fn good_model_expands_to_a_documented_module() {
        let out = expand(tokens(QCM)).to_string();
        let head: String = out.chars().take(120).collect();
        assert!(out.starts_with("# [doc = \"A quarter car.\"]"), "{head}");
        assert!(head.contains("pub mod q {"), "{head}");
        assert!(out.contains("pub struct Params"));
        assert!(out.contains("fn discretize"));
        assert!(!out.contains("compile_error"));
    }

    #[test]
    fn bad_model_gives_compile_error_with_file_line_col() {
        // Lines 4 and 5: unknown units.
        let src = "model bad;\nparam m: kg = 1;\nmass x = m;\nparam k: furlong = 3;\nparam c: N*s/ft = 1;\n";
        let input = tokens(src);
        let out = expand(input);
        let text = out.to_string();
        assert!(text.contains("compile_error"), "{text}");
        assert!(text.contains("model!:4:"), "{text}");
        assert!(text.contains("model!:5:"), "{text}");
        assert!(!text.contains("pub mod"), "{text}");
        // Each error is spanned at the offending token, here `furlong` (line 4, col 10).
        let spans: Vec<(usize, usize)> = out
            .into_iter()
            .filter_map(|t| match t {
                TokenTree::Ident(i) if i == "compile_error" => {
                    Some((i.span().start().line, i.span().start().column))
                }
                _ => None,
            })
            .collect();
        assert!(spans.len() >= 2, "{text}");
        assert_eq!(spans[0].0, 4, "{spans:?}");
        assert_eq!(spans[1].0, 5, "{spans:?}");
    }

    #[test]
    fn error_without_place_and_missing_name_are_compile_errors() {
        let out = expand(tokens("param m: kg = 1; mass x = m;")).to_string();
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains("expected `model NAME;`"), "{out}");
        // A model name that is a Rust keyword cannot name a module.
        let out = expand(tokens("model fn; param m: kg = 1; mass x = m;")).to_string();
        assert!(out.contains("compile_error"), "{out}");
        // Physically invalid defaults are caught before any number is produced.
        let out = expand(tokens("model z; param m: kg = -1; mass x = m;")).to_string();
        assert!(out.contains("compile_error"), "{out}");
        assert!(out.contains("model!"), "{out}");
    }

    #[test]
    fn empty_input_is_a_compile_error() {
        let out = expand(TokenStream::new()).to_string();
        assert!(out.contains("compile_error"), "{out}");
    }
}
