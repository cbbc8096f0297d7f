//! # sprung-macros: the inline form of the `.sprung` language
//!
//! [`model!`] takes a model written in the `.sprung` language, as tokens, and expands to
//! `pub mod <model name> { ... }` holding exactly the module that `sprung_codegen::emit::module`
//! writes for a model file (the `generated` crate's modules): the same parser
//! (`sprung_dsl::parse_tokens`, which also reads model files once they are lexed), the same
//! exact derivation, the same emitter. Use it through the facade, `sprung::model! { ... }`.
//!
//! # Tokens in, tokens out
//! The macro's tokens go to the parser as they are: no text in between. Doc comments
//! arrive as the `#[doc = ".."]` and `#![doc = ".."]` attributes the compiler makes of
//! them, which is what the parser reads in a file too; the places of all messages and the
//! attachment of doc comments (to the statement on the next line) come from the tokens'
//! spans (`proc_macro2`'s `span-locations`: the line and column in the invoking file).
//! The model must name itself (`model NAME;`), since there is no file to take the name
//! from.
//!
//! The emitter writes text; the macro parses it into tokens and gives them back the
//! places they came from: `pub mod NAME` is spanned at the model's name, and every
//! identifier of the module that is a name the model declares (a parameter, coordinate,
//! road, element, body or output) at that declaration, so that the compiler's messages
//! and an editor's "go to definition" land in the model. Other tokens have the call site.
//!
//! # Errors
//! Every error of the model is reported at once: each stage (the parser, the derivation,
//! the emitter) hands back its diagnostics as values (`sprung_dsl::Diagnostics`), and each
//! error becomes a `syn::Error` at the span of the input token where it was found, all
//! combined into one (`syn::Error::combine`) and emitted as `compile_error!`s, which the
//! compiler shows at those tokens with their file, line and column. The message is the
//! stage's, with its notes; a name that clashes with the emitted API is spanned at its
//! declaration, and errors without a place (default parameters that give no usable model)
//! at the whole invocation. The macro
//! never panics. Warnings of the model (unused parameters, say) are dropped: a procedural
//! macro cannot emit warnings on stable Rust; run `sprung derive` on the same text in a
//! file to see them.

use std::collections::HashMap;

use proc_macro2::{Group, Span, TokenStream, TokenTree};
use quote::quote;

/// The file name of the model in messages that are not the compiler's.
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
    let places = Places::of(&input);
    let model = match sprung_dsl::parse_tokens(input, FILE) {
        Ok(m) => m,
        Err(d) => return located(&d, &places),
    };
    match emit(&model) {
        Ok((name, text)) => module(&model, &name, &text, &places),
        Err(d) => located(&d, &places),
    }
}

/// The errors of `d`, each at the span of its place among the input tokens, with its
/// notes: the rendering of diagnostics at this edge.
fn located(d: &sprung_dsl::Diagnostics, places: &Places) -> TokenStream {
    let errors = d.errors().map(|e| {
        let span = e.loc.and_then(|l| places.at(l));
        let mut msg = e.message.clone();
        for n in &e.notes {
            msg.push_str(&format!("\nnote: {n}"));
        }
        (span, msg)
    });
    compile_errors(errors.collect())
}

/// The module: the emitter's text as tokens, re-spanned at the model's declarations.
fn module(model: &sprung_dsl::Model, name: &str, text: &str, places: &Places) -> TokenStream {
    let tokens = match text.parse::<TokenStream>() {
        Ok(t) => t,
        Err(e) => {
            return compile_errors(vec![(
                None,
                format!("internal error: the emitted module does not tokenise: {e}"),
            )])
        }
    };
    // The name was checked to be an identifier; parsing rather than `Ident::new` keeps
    // even a surprise from panicking.
    let mut ident = match syn::parse_str::<syn::Ident>(name) {
        Ok(id) => id,
        Err(e) => return compile_errors(vec![(None, format!("internal error: {e}"))]),
    };
    if let Some(span) = model.name_loc.and_then(|l| places.ident(l, name)) {
        ident.set_span(span);
    }
    let declared = declarations(model, places);
    let body = respan(tokens, &declared);
    let doc = if model.doc.trim().is_empty() {
        format!(" The `{name}` model, from `sprung::model!`.")
    } else {
        // Model prose: brackets are not intra-doc links.
        model.doc.replace('[', "\\[").replace(']', "\\]")
    };
    // Most emitted tokens have the call-site span, which covers the whole invocation,
    // over many lines; clippy's formatting lint then takes each `a - b` array element for
    // a missing comma. The code is the emitter's (clean in the `generated` crate), so that
    // lint is off here.
    quote! {
        #[doc = #doc]
        #[allow(clippy::possible_missing_comma)]
        pub mod #ident {
            #body
        }
    }
}

/// Derives and emits: `(module name, module text)`, or the diagnostics.
fn emit(model: &sprung_dsl::Model) -> Result<(String, String), sprung_dsl::Diagnostics> {
    if model.name == FILE {
        return Err(sprung_dsl::Diagnostics::single(
            FILE,
            "an inline model has no file to take its name from: expected `model NAME;`",
        ));
    }
    let d = sprung_codegen::lower(model).map_err(sprung_derivation::Error::into_diagnostics)?;
    let emit_error = |e: sprung_codegen::emit::Error| e.diagnostics(FILE);
    let name = sprung_codegen::emit::module_name(&d).map_err(emit_error)?;
    let text = sprung_codegen::emit::module(&d, &sprung_codegen::emit::Options::default())
        .map_err(emit_error)?;
    Ok((name, text))
}

/// Every error at its span (the call site when there is none), combined into one, as
/// `compile_error!`s.
fn compile_errors(list: Vec<(Option<Span>, String)>) -> TokenStream {
    let mut all: Option<syn::Error> = None;
    for (span, msg) in list {
        let e = syn::Error::new(span.unwrap_or_else(Span::call_site), msg.trim_end());
        match &mut all {
            Some(a) => a.combine(e),
            None => all = Some(e),
        }
    }
    all.unwrap_or_else(|| syn::Error::new(Span::call_site(), "the model could not be read"))
        .to_compile_error()
}

/// The names the model declares, each with the span of its declaration's identifier.
fn declarations(model: &sprung_dsl::Model, places: &Places) -> HashMap<String, Span> {
    let mut names: Vec<(&str, sprung_dsl::Loc)> = Vec::new();
    names.extend(model.params.iter().map(|p| (p.name.as_str(), p.loc)));
    names.extend(model.coords.iter().map(|c| (c.name.as_str(), c.loc)));
    names.extend(model.bodies.iter().map(|b| (b.name.as_str(), b.loc)));
    names.extend(model.masses.iter().map(|m| (m.name.as_str(), m.loc)));
    names.extend(model.roads.iter().map(|r| (r.name.as_str(), r.loc)));
    names.extend(model.elements.iter().map(|e| (e.name.as_str(), e.loc)));
    names.extend(model.outputs.iter().map(|o| (o.name.as_str(), o.loc)));
    let mut out = HashMap::with_capacity(names.len());
    for (name, loc) in names {
        if let Some(span) = places.ident(loc, name) {
            out.entry(name.to_string()).or_insert(span);
        }
    }
    out
}

/// The tokens with every identifier that names a declaration given that declaration's
/// span. Iterative: the emitted module nests deeper than a recursion would like.
fn respan(tokens: TokenStream, declared: &HashMap<String, Span>) -> TokenStream {
    if declared.is_empty() {
        return tokens;
    }
    // One frame per open group: its tokens left to read, what is rebuilt so far, and the
    // group itself (`None` at the top).
    let mut stack: Vec<(
        proc_macro2::token_stream::IntoIter,
        Vec<TokenTree>,
        Option<Group>,
    )> = vec![(tokens.into_iter(), Vec::new(), None)];
    loop {
        let Some((iter, done, _)) = stack.last_mut() else {
            return TokenStream::new();
        };
        match iter.next() {
            Some(TokenTree::Ident(mut id)) => {
                if let Some(span) = declared.get(&id.to_string()) {
                    id.set_span(*span);
                }
                done.push(TokenTree::Ident(id));
            }
            Some(TokenTree::Group(g)) => {
                let inner = g.stream().into_iter();
                stack.push((inner, Vec::new(), Some(g)));
            }
            Some(other) => done.push(other),
            None => {
                let (_, done, group) = stack.pop().unwrap_or_else(|| unreachable!());
                let stream: TokenStream = done.into_iter().collect();
                match (group, stack.last_mut()) {
                    (Some(g), Some((_, parent, _))) => {
                        let mut new = Group::new(g.delimiter(), stream);
                        new.set_span(g.span());
                        parent.push(TokenTree::Group(new));
                    }
                    _ => return stream,
                }
            }
        }
    }
}

/// Where each input token is: its line and column (1-based column, as in messages), with
/// its span and, for identifiers, its text. Sorted by place.
struct Places {
    marks: Vec<(u32, u32, Span, Option<String>)>,
}

impl Places {
    /// Every token of the input, groups' delimiters included (walked without recursion).
    fn of(input: &TokenStream) -> Places {
        let mut marks = Vec::new();
        let mut todo = vec![input.clone()];
        while let Some(ts) = todo.pop() {
            for tt in ts {
                let (span, text) = match &tt {
                    TokenTree::Group(g) => {
                        todo.push(g.stream());
                        marks.push(Places::mark(g.span_close(), None));
                        (g.span_open(), None)
                    }
                    TokenTree::Ident(id) => (id.span(), Some(id.to_string())),
                    other => (other.span(), None),
                };
                marks.push(Places::mark(span, text));
            }
        }
        marks.sort_by_key(|m| (m.0, m.1));
        Places { marks }
    }

    fn mark(span: Span, text: Option<String>) -> (u32, u32, Span, Option<String>) {
        let at = span.start();
        let line = u32::try_from(at.line).unwrap_or(u32::MAX);
        let col = u32::try_from(at.column + 1).unwrap_or(u32::MAX);
        (line, col, span, text)
    }

    /// The span of the token at a place, or of the last one before it (`None` before the
    /// first token).
    fn at(&self, loc: sprung_dsl::Loc) -> Option<Span> {
        let key = (loc.line, loc.col);
        let i = self.marks.partition_point(|m| (m.0, m.1) <= key);
        self.marks.get(i.checked_sub(1)?).map(|m| m.2)
    }

    /// The span of the identifier `name` at a place, or of the first one after it on the
    /// next few tokens (a declaration's place may be its keyword's).
    fn ident(&self, loc: sprung_dsl::Loc, name: &str) -> Option<Span> {
        let key = (loc.line, loc.col);
        let i = self.marks.partition_point(|m| (m.0, m.1) < key);
        self.marks
            .iter()
            .skip(i)
            .take(4)
            .find(|m| m.3.as_deref() == Some(name))
            .map(|m| m.2)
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
    fn tokens_parse_with_docs_and_units() {
        let m = sprung_dsl::parse_tokens(tokens(QCM), FILE).expect("the model parses");
        assert_eq!(m.name, "q");
        assert_eq!(m.doc, "A quarter car.");
        let p = |n: &str| m.params.iter().find(|p| p.name == n).expect("param");
        assert_eq!(p("ms").doc, "Sprung mass.");
        assert_eq!(p("cs").doc, "Damping.");
        assert_eq!(p("mu").doc, "");
        assert_eq!(m.coords.len(), 2);
        assert_eq!(m.elements.len(), 3);
        // Places are the tokens' lines and columns.
        assert_eq!(p("ms").loc.line, 5);
    }

    #[test]
    fn docs_without_places_attach_to_the_next_statement() {
        // Tokens built by `quote!` have no place: a doc attribute goes with what follows.
        let m = sprung_dsl::parse_tokens(
            quote! {
                model t;
                param k: N/m = 1; param m: kg = 1; mass a = m; mass b = m;
                #[doc = " A spring."]
                spring s: a -- b = k;
                #[doc = "two\nlines"]
                param c: N*s/m = 1;
            },
            FILE,
        )
        .map_err(|d| d.render())
        .expect("parses");
        assert_eq!(m.elements[0].doc, "A spring.");
        let c = m.params.iter().find(|p| p.name == "c").expect("c");
        assert_eq!(c.doc, "two\nlines");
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
    fn bad_model_gives_every_error_at_its_token() {
        // Lines 4 and 5: unknown units.
        let src = "model bad;\nparam m: kg = 1;\nmass x = m;\nparam k: furlong = 3;\nparam c: N*s/ft = 1;\n";
        let out = expand(tokens(src));
        let text = out.to_string();
        assert!(text.contains("compile_error"), "{text}");
        assert!(text.contains("unknown unit `furlong`"), "{text}");
        assert!(text.contains("unknown unit `ft`"), "{text}");
        assert!(!text.contains("pub mod"), "{text}");
        // Each error is spanned at the offending token: `furlong` (line 4, column 10, 0-based
        // 9) and `ft` (line 5, column 14).
        let spans: Vec<(usize, usize)> = out
            .into_iter()
            .filter_map(|t| match t {
                TokenTree::Ident(i) if i == "compile_error" => {
                    Some((i.span().start().line, i.span().start().column))
                }
                _ => None,
            })
            .collect();
        assert_eq!(spans, [(4, 9), (5, 13)], "{text}");
    }

    #[test]
    fn module_is_spanned_at_the_model_and_its_declarations() {
        let out = expand(tokens(QCM));
        let body = out
            .into_iter()
            .find_map(|t| match t {
                TokenTree::Group(g) if g.delimiter() == proc_macro2::Delimiter::Brace => {
                    Some(g.stream())
                }
                _ => None,
            })
            .expect("the module's body");
        // Every `ms` of the module is at the declaration `param ms` (line 5, column 14).
        let mut found = 0;
        let mut todo = vec![body];
        while let Some(ts) = todo.pop() {
            for t in ts {
                match t {
                    TokenTree::Group(g) => todo.push(g.stream()),
                    TokenTree::Ident(i) if i == "ms" => {
                        let at = i.span().start();
                        assert_eq!((at.line, at.column), (5, 14));
                        found += 1;
                    }
                    _ => {}
                }
            }
        }
        assert!(found > 2, "{found}");
    }

    #[test]
    fn an_emitter_refusal_is_spanned_at_its_declaration() {
        // `get` clashes with the emitted API: the emitter's diagnostic has the place of the
        // declaration (line 4, column 7, 0-based 6), and the message is the emitter's
        // alone, without a rendered `file: error:` in front.
        let src = "model t;\nparam m: kg = 1;\nparam k: N/m = 1;\nparam get: N/m = 2 * k;\nmass x = m;\nroad y;\ntyre t: x -- y = get;\n";
        let out = expand(tokens(src));
        let text = out.to_string();
        assert!(text.contains("parameter `get`"), "{text}");
        assert!(!text.contains("error:"), "{text}");
        let spans: Vec<(usize, usize)> = out
            .into_iter()
            .filter_map(|t| match t {
                TokenTree::Ident(i) if i == "compile_error" => {
                    Some((i.span().start().line, i.span().start().column))
                }
                _ => None,
            })
            .collect();
        assert_eq!(spans, [(4, 6)], "{text}");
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
    }

    #[test]
    fn empty_input_is_a_compile_error() {
        let out = expand(TokenStream::new()).to_string();
        assert!(out.contains("compile_error"), "{out}");
    }
}
