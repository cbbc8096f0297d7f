//! Parsing `.sprung` models into the syntax tree of [`crate::ast`], with `syn` over
//! `proc_macro2` tokens.
//!
//! There is one parser, [`parse_tokens`], over a `TokenStream`: a file's text lexed by
//! [`lex`] (after a check of its nesting depth), or the input of `sprung::model!` as the
//! compiler gives it. Every place in a message is a token's span location.
//!
//! The tokens are cut into statements, each ending at a top-level `;` or after a
//! top-level `{ ... }` block, and each statement (and each line of a body block) is parsed
//! on its own, so that one bad statement does not hide the errors of the next: every
//! syntax error is reported in one run.
//!
//! Doc comments are read as the `#[doc = ".."]` and `#![doc = ".."]` attributes that
//! `///` and `//!` tokenise to, by hand (the token triple `doc`, `=`, a string literal),
//! and taken out of the statements while they are cut. A run of `///` lines on adjacent
//! lines documents the statement or body line that starts on the next line; a run that a
//! blank line separates from it, one inside a statement and one at the end documents
//! nothing and gets a warning at its first line. `//!` lines document the model.
//!
//! Expressions use a small precedence-climbing parser (syn's own expression grammar gives
//! `^` the precedence of Rust's xor, which is not what a formula means). Nesting depth and
//! expression length are bounded, so no input can exhaust the stack.
//!
//! The nesting bound ([`MAX_NESTING`]) is robust by construction: it is counted over the
//! token trees, the very groups the parser would descend into, by a walk with its own
//! stack, at the start of [`parse_tokens`], the one entry of every recursive reader
//! (syn's token buffer, this parser, the resolver). No literal or comment can hide a
//! level from it, since the tokens are the result of reading them; it covers a file's
//! tokens and a macro's alike. What comes before it does not recurse: outside a
//! procedural macro `proc_macro2`'s lexer keeps its stack of open groups on the heap and
//! its token trees drop without recursion, so lexing any depth is safe (tested on a
//! 256 KiB stack with every literal kind in front of 100 000 levels). A raw-text scan
//! mirrors the lexer's literals and comments only to choose the better message for a text
//! that does not tokenise at all (50 000 unclosed `{` are nested too deeply first).

use std::fmt::Write as _;

use proc_macro2::{Delimiter, Spacing, Span, TokenStream, TokenTree};
use syn::ext::IdentExt;
use syn::parse::discouraged::Speculative;
use syn::parse::{ParseStream, Parser};
use syn::{token, Attribute, Ident, LitInt, Token};

use crate::ast::*;
use crate::diag::{did_you_mean, Diagnostic, Loc};
use crate::units::{self, Dim};
use sprung_exact::Rational;

/// The statement keywords of the language.
pub const KEYWORDS: &[&str] = &[
    "model",
    "sample_time",
    "param",
    "mass",
    "body",
    "road",
    "spring",
    "damper",
    "tyre",
    "antiroll",
    "actuator",
    "output",
    "gravity",
    "stop",
];

/// The keywords inside a `body { ... }` block.
pub const BODY_KEYWORDS: &[&str] = &["mass", "heave", "roll", "pitch", "point", "cg"];

/// The words of the clauses inside a statement or body line: `road y at (x, y)`, `point
/// fl at (x, y)`, `heave z, inertia m`, `stop s: a -- b, compression GAP = k`, `damper
/// d: a -- b = compression C1, rebound C2` or `= table [(v, F), ...]`, `tyre t: x -- y =
/// k, damping c, liftoff`, `antiroll r: roll phi, a -- b, track w = k`. The parser reads
/// each through this list (a word missing from it is a bug that the parser's own
/// `debug_assert` catches in every test that reads it).
pub const CLAUSE_KEYWORDS: &[&str] = &[
    "at",
    "inertia",
    "compression",
    "extension",
    "rebound",
    "table",
    "damping",
    "liftoff",
    "roll",
    "track",
];

/// The functions of an `output NAME = f(..);` statement.
pub const OUTPUT_FUNCTIONS: &[&str] = &["disp", "vel", "accel", "deflection", "force", "load"];

/// The names a model may not declare: `ground` (the fixed reference) and the output
/// functions.
pub const RESERVED: &[&str] = &[
    "ground",
    "disp",
    "vel",
    "accel",
    "deflection",
    "force",
    "load",
];

/// Every keyword of the language, each once, in the order of the lists above
/// ([`KEYWORDS`], [`BODY_KEYWORDS`], [`CLAUSE_KEYWORDS`], [`OUTPUT_FUNCTIONS`],
/// [`RESERVED`]): what the language reference must document (a test reads it).
pub fn all_keywords() -> Vec<&'static str> {
    let mut all: Vec<&'static str> = Vec::new();
    for list in [
        KEYWORDS,
        BODY_KEYWORDS,
        CLAUSE_KEYWORDS,
        OUTPUT_FUNCTIONS,
        RESERVED,
    ] {
        for w in list {
            if !all.contains(w) {
                all.push(w);
            }
        }
    }
    all
}

/// `words` quoted and joined as a sentence lists them: `` `a`, `b` and `c` `` (with
/// `quote`), `a, b or c` (without, and `last` = "or").
pub fn join_words(words: &[&str], quote: bool, last: &str) -> String {
    let q = |w: &&str| {
        if quote {
            format!("`{w}`")
        } else {
            (*w).to_string()
        }
    };
    match words.split_last() {
        None => String::new(),
        Some((only, [])) => q(only),
        Some((end, rest)) => format!(
            "{} {last} {}",
            rest.iter().map(q).collect::<Vec<_>>().join(", "),
            q(end)
        ),
    }
}

/// Longest name accepted, in characters (names end up in tables, code and plots).
pub const MAX_NAME_CHARS: usize = 64;
/// Deepest parenthesis nesting accepted in an expression.
pub const MAX_DEPTH: u32 = 64;
/// Most operators accepted in one expression. Later stages walk expression trees
/// recursively, so this also bounds their stack use.
pub const MAX_OPERATORS: u32 = 256;
/// Deepest nesting of `(`, `[` and `{` accepted anywhere in a model, checked by
/// [`parse_tokens`] over the token trees before anything recursive reads them, so that no
/// input exhausts the stack (a body block plus an expression at [`MAX_DEPTH`] fit well
/// within it).
pub const MAX_NESTING: u32 = MAX_DEPTH + 8;

/// What [`parse_tokens`] read: the statements that parsed, the errors of the rest, and
/// the warnings (doc comments that document nothing).
#[derive(Debug, Default, PartialEq)]
pub struct Statements {
    /// The statements that parsed, in order, with their doc comments attached.
    pub items: Vec<Item>,
    /// Every syntax error.
    pub errors: Vec<Diagnostic>,
    /// Every `///` run that documents nothing, at its first line.
    pub warnings: Vec<Diagnostic>,
}

/// The warning for a doc comment that documents nothing.
const DOCUMENTS_NOTHING: &str = "this doc comment documents nothing: expected a statement on the next line (a blank line or the end of the file ends it); write `//` for a plain comment";

/// A file's text as tokens: the error, placed, when the text does not tokenise.
/// `proc_macro2` turns `///` and `//!` comments into `#[doc = ".."]` and `#![doc = ".."]`
/// attributes.
///
/// Nesting is not bounded here but in [`parse_tokens`], over the tokens themselves (see
/// [`MAX_NESTING`]): outside a procedural macro, `proc_macro2`'s lexer and its token
/// trees' `Drop` keep their own stacks on the heap, so lexing a text of any depth is safe.
/// When the text does not tokenise, a raw-text scan ([`too_deep_text`]) decides whether
/// "nested too deeply" is the better message (a file of 50 000 unclosed `{` is nested too
/// deeply before it is unclosed); that scan chooses a message only and guards nothing.
///
/// # Errors
/// One diagnostic, at the place where the text stops being readable.
pub fn lex(source: &str) -> Result<TokenStream, Diagnostic> {
    source.parse().map_err(|e: proc_macro2::LexError| {
        let loc = Loc::of(e.span());
        match too_deep_text(source) {
            Some(deep) if (deep.line, deep.col) <= (loc.line, loc.col) => too_deep_error(deep),
            _ => Diagnostic::error(loc, lex_message(source, loc)),
        }
    })
}

/// The one "nested too deeply" diagnostic, at the first delimiter past [`MAX_NESTING`].
fn too_deep_error(loc: Loc) -> Diagnostic {
    Diagnostic::error(
        loc,
        format!(
            "nested too deeply: more than {MAX_NESTING} levels of `(`, `[` or `{{`; expected a flatter expression"
        ),
    )
}

/// Parses a model's tokens, a file's (see [`lex`]) or a macro's input: every statement on
/// its own, so that one bad statement does not hide the errors of the next.
///
/// Tokens nested deeper than [`MAX_NESTING`] are refused first, with one error at the
/// first group past the limit, before anything recursive (syn's token buffer, this
/// parser, the resolver) sees them.
pub fn parse_tokens(tokens: TokenStream) -> Statements {
    let mut out = Statements::default();
    if let Some(span) = too_deep_tokens(&tokens) {
        out.errors.push(too_deep_error(Loc::of(span)));
        return out;
    }
    let mut docs = Docs::default();
    for stmt in split_statements(tokens, &mut docs) {
        if let Some(item) = parse_statement(stmt, &mut out.errors, &mut docs) {
            out.items.push(item);
        }
    }
    if !docs.inner.is_empty() {
        if let Some(first) = out.items.first_mut() {
            let inner = docs.inner.join("\n").trim().to_string();
            first.inner_doc = if first.inner_doc.is_empty() {
                inner
            } else {
                format!("{inner}\n{}", first.inner_doc)
            };
        }
    }
    out.warnings = docs
        .stray
        .into_iter()
        .map(|loc| Diagnostic::warning(loc, DOCUMENTS_NOTHING))
        .collect();
    out
}

/// The opening span of the first group nested deeper than [`MAX_NESTING`], found by a
/// walk over the token trees with its own stack (the walk cannot overflow, and the
/// tokens are what the parser would read, so no literal or comment can hide a level).
/// Invisible groups (`Delimiter::None`, from macro expansion) count as levels too.
fn too_deep_tokens(tokens: &TokenStream) -> Option<Span> {
    let limit = usize::try_from(MAX_NESTING).unwrap_or(usize::MAX);
    let mut stack = vec![tokens.clone().into_iter()];
    while let Some(top) = stack.last_mut() {
        match top.next() {
            Some(TokenTree::Group(g)) => {
                // `g` is at depth `stack.len()`.
                if stack.len() > limit {
                    return Some(g.span_open());
                }
                stack.push(g.stream().into_iter());
            }
            Some(_) => {}
            None => {
                stack.pop();
            }
        }
    }
    None
}

/// The place where delimiter nesting first exceeds [`MAX_NESTING`] in a text that does
/// not tokenise, read the way `proc_macro2`'s lexer reads it: line comments, block
/// comments (nested), strings, byte and C strings with their escapes, raw strings
/// (`r".."`, `r#".."#`, `br".."`, `cr".."`), character and byte literals (`'"'`,
/// `b'('`, `'\''`, `'\u{28}'`), and a `'` that starts no character literal (a lifetime
/// or label such as `'a`) are skipped, so that no delimiter inside them counts. It only
/// chooses the message of [`lex`]; the bound that protects the parser is
/// [`too_deep_tokens`].
fn too_deep_text(source: &str) -> Option<Loc> {
    let b = source.as_bytes();
    let (mut i, mut depth) = (0usize, 0u32);
    let ident_start = |c: u8| c == b'_' || c.is_ascii_alphabetic() || c >= 0x80;
    let ident_continue = |c: u8| c == b'_' || c.is_ascii_alphanumeric() || c >= 0x80;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                i = source[i..].find('\n').map_or(b.len(), |n| i + n);
            }
            b'/' if b.get(i + 1) == Some(&b'*') => i = block_comment_end(b, i),
            b'"' => i = cooked_end(b, i + 1),
            b'\'' => i = char_end(b, i).unwrap_or(i + 1),
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(loc_of_offset(source, i));
                }
                i += 1;
            }
            b')' | b']' | b'}' => {
                depth = depth.saturating_sub(1);
                i += 1;
            }
            c if ident_start(c) || c.is_ascii_digit() => {
                // A literal's prefix counts only where a token starts.
                let rest = &b[i..];
                let prefix = match rest {
                    [b'b' | b'c', b'r', ..] => 2,
                    [b'r', ..] => 1,
                    _ => 0,
                };
                if prefix > 0 && matches!(rest.get(prefix), Some(b'"' | b'#')) {
                    if let Some(end) = raw_end(b, i + prefix) {
                        i = end;
                        continue;
                    }
                }
                match rest {
                    [b'b' | b'c', b'"', ..] => i = cooked_end(b, i + 2),
                    [b'b', b'\'', ..] => i = char_end(b, i + 1).unwrap_or(i + 2),
                    _ => {
                        i += 1;
                        while i < b.len() && ident_continue(b[i]) {
                            i += 1;
                        }
                    }
                }
            }
            _ => i += 1,
        }
    }
    None
}

/// The end of the block comment opening at `i` (nested comments count), or of the text.
fn block_comment_end(b: &[u8], mut i: usize) -> usize {
    let mut nest = 0u32;
    while i + 1 < b.len() {
        if b[i] == b'/' && b[i + 1] == b'*' {
            nest += 1;
            i += 2;
        } else if b[i] == b'*' && b[i + 1] == b'/' {
            nest -= 1;
            i += 2;
            if nest == 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    b.len()
}

/// The end of a cooked string whose text starts at `i` (after its `"`): a `\` escapes
/// the next character.
fn cooked_end(b: &[u8], mut i: usize) -> usize {
    while i < b.len() {
        match b[i] {
            b'"' => return i + 1,
            b'\\' => i += 2,
            _ => i += 1,
        }
    }
    b.len()
}

/// The end of a raw string whose hashes (or `"`) start at `i`, if one starts there.
fn raw_end(b: &[u8], i: usize) -> Option<usize> {
    let hashes = b[i..].iter().take_while(|&&c| c == b'#').count();
    if b.get(i + hashes) != Some(&b'"') {
        return None;
    }
    let mut j = i + hashes + 1;
    while j < b.len() {
        if b[j] == b'"'
            && b[j + 1..]
                .iter()
                .take(hashes)
                .filter(|&&c| c == b'#')
                .count()
                == hashes
        {
            return Some(j + 1 + hashes);
        }
        j += 1;
    }
    Some(b.len())
}

/// The end of the character literal whose `'` is at `i`: one character or one escape
/// (`\n`, `\x41`, `\u{..}`), then `'`. `None` when no literal starts there (a lifetime,
/// a label or a stray quote: only the `'` is skipped).
fn char_end(b: &[u8], i: usize) -> Option<usize> {
    let body = i + 1;
    let after = match *b.get(body)? {
        b'\\' => match *b.get(body + 1)? {
            b'x' => body + 4,
            b'u' => {
                body + 2
                    + b.get(body + 2..)?
                        .iter()
                        .take(12)
                        .position(|&c| c == b'}')?
                    + 1
            }
            _ => body + 2,
        },
        c => body + utf8_len(c),
    };
    (b.get(after) == Some(&b'\'')).then_some(after + 1)
}

/// The length of the UTF-8 sequence that `lead` starts.
fn utf8_len(lead: u8) -> usize {
    match lead {
        0xf0.. => 4,
        0xe0.. => 3,
        0xc0.. => 2,
        _ => 1,
    }
}

/// The line and column (in characters, from 1) of byte `i` of `source`.
fn loc_of_offset(source: &str, i: usize) -> Loc {
    let before = &source[..i];
    let line_start = before.rfind('\n').map_or(0, |n| n + 1);
    Loc {
        line: u32::try_from(before.matches('\n').count() + 1).unwrap_or(u32::MAX),
        col: u32::try_from(source[line_start..i].chars().count() + 1).unwrap_or(u32::MAX),
        len: 1,
    }
}

fn lex_message(source: &str, loc: Loc) -> String {
    let ch = source
        .lines()
        .nth(loc.line.saturating_sub(1) as usize)
        .and_then(|l| l.chars().nth(loc.col.saturating_sub(1) as usize));
    match ch {
        Some('"') => "unterminated string: expected a closing `\"`".to_string(),
        Some('\'') => "unexpected `'`: quotes are not part of the language; expected a name or a number".to_string(),
        Some(c @ ('(' | '[' | '{')) => format!("unclosed `{c}`: expected a matching closing delimiter before the end of the file"),
        Some(c @ (')' | ']' | '}')) => format!("unexpected `{c}`: no matching opening delimiter; expected balanced `(`, `[` and `{{`"),
        Some('/') => "unterminated block comment: expected `*/`".to_string(),
        Some(c) => format!("cannot read the text here (at `{c}`): expected a statement such as `param k: N/m = 20000;`"),
        None => "cannot read the text here: unbalanced delimiters or an unterminated comment or string".to_string(),
    }
}

/// A statement's tokens, and whether it was closed by `;` or by a block.
struct RawStmt {
    tokens: TokenStream,
    closed: bool,
    last: Option<Span>,
    /// The doc attributes before its first token, in order.
    docs: Vec<Doc>,
}

/// One `///` line (or `#[doc = ".."]` attribute), taken out of the tokens.
struct Doc {
    /// Its text: one leading space and the trailing white space dropped.
    text: String,
    /// Its first and last lines (0 for tokens without a place).
    first: u32,
    last: u32,
    /// Its place, for the warning: the start of the `///`.
    loc: Loc,
}

/// The doc comments met while splitting: the `//!` texts, and the places of the `///`
/// runs that document nothing.
#[derive(Default)]
struct Docs {
    inner: Vec<String>,
    stray: Vec<Loc>,
}

impl Docs {
    /// The text of the run of `docs` that ends on the line before `line` (or on it), the
    /// `///` lines directly above a statement starting on `line`; every other run (one
    /// that a blank line separates from it, or all of them when `line` is `None`)
    /// documents nothing and is recorded. A run is a sequence of adjacent lines.
    fn attach(&mut self, docs: Vec<Doc>, line: Option<u32>) -> String {
        let Some(last) = docs.last() else {
            return String::new();
        };
        let touches = |end: u32, next: u32| end == 0 || next == 0 || next <= end.saturating_add(1);
        // The start of the last run.
        let mut start = docs.len() - 1;
        while start > 0 && touches(docs[start - 1].last, docs[start].first) {
            start -= 1;
        }
        let attached = line.is_some_and(|l| touches(last.last, l));
        let end = if attached { start } else { docs.len() };
        for (k, d) in docs[..end].iter().enumerate() {
            if k == 0 || !touches(docs[k - 1].last, d.first) {
                self.stray.push(d.loc);
            }
        }
        if !attached {
            return String::new();
        }
        if docs.len() - start == 1 {
            return docs[start].text.trim().to_string();
        }
        let texts: Vec<&str> = docs[start..].iter().map(|d| d.text.as_str()).collect();
        texts.join("\n").trim().to_string()
    }
}

/// The doc attribute at the head of `tts`, `#[doc = ".."]` or `#![doc = ".."]` with a
/// string literal (what `///` and `//!` tokenise to): the number of tokens it takes,
/// whether it is inner, and its text and place. `None` for anything else, which stays in
/// the statement (and [`parse_item`] reports it).
fn doc_attr(tts: &[TokenTree]) -> Option<(usize, bool, Doc)> {
    let TokenTree::Punct(hash) = tts.first()? else {
        return None;
    };
    if hash.as_char() != '#' {
        return None;
    }
    let inner = matches!(tts.get(1)?, TokenTree::Punct(p) if p.as_char() == '!');
    let at = usize::from(inner) + 1;
    let TokenTree::Group(g) = tts.get(at)? else {
        return None;
    };
    if g.delimiter() != Delimiter::Bracket {
        return None;
    }
    let mut it = g.stream().into_iter();
    let (
        Some(TokenTree::Ident(d)),
        Some(TokenTree::Punct(eq)),
        Some(TokenTree::Literal(lit)),
        None,
    ) = (it.next(), it.next(), it.next(), it.next())
    else {
        return None;
    };
    if d != "doc" || eq.as_char() != '=' {
        return None;
    }
    let value = string_value(&lit)?;
    let body = value.strip_prefix(' ').unwrap_or(&value).trim_end();
    let (start, end) = (hash.span().start(), g.span().end());
    let doc = Doc {
        text: body.to_string(),
        first: u32::try_from(start.line).unwrap_or(u32::MAX),
        last: u32::try_from(end.line).unwrap_or(u32::MAX),
        loc: Loc {
            line: u32::try_from(start.line).unwrap_or(u32::MAX),
            col: u32::try_from(start.column + 1).unwrap_or(u32::MAX),
            len: 3,
        },
    };
    Some((at + 1, inner, doc))
}

/// The value of a string literal: read by hand in the plain cases (a `"..."` without
/// escapes, as `proc_macro2` writes a doc comment, or a raw `r"..."`, as the compiler
/// does), by syn otherwise; `None` when it is not a string.
fn string_value(lit: &proc_macro2::Literal) -> Option<String> {
    let s = lit.to_string();
    if let Some(body) = s.strip_prefix('"').and_then(|b| b.strip_suffix('"')) {
        if !body.contains('\\') {
            return Some(body.to_string());
        }
    } else if let Some(raw) = s.strip_prefix('r') {
        let hashes = raw.len() - raw.trim_start_matches('#').len();
        let fence = &raw[..hashes];
        if let Some(body) = raw[hashes..]
            .strip_prefix('"')
            .and_then(|b| b.strip_suffix(fence))
            .and_then(|b| b.strip_suffix('"'))
        {
            return Some(body.to_string());
        }
    }
    syn::parse2::<syn::LitStr>(TokenTree::Literal(lit.clone()).into())
        .ok()
        .map(|l| l.value())
}

/// Cuts tokens into statements, each ending at a top-level `;` (dropped) or after a brace
/// group (kept), and takes the doc attributes out: those before a statement's first token
/// go with it, `//!` ones into `docs`, and any other (inside a statement, or after the
/// last) documents nothing.
fn split_statements(tokens: TokenStream, docs: &mut Docs) -> Vec<RawStmt> {
    let all: Vec<TokenTree> = tokens.into_iter().collect();
    let mut rest = all.into_iter();
    let mut out = Vec::new();
    // One buffer for every statement's tokens, emptied into each statement's stream.
    let mut toks: Vec<TokenTree> = Vec::with_capacity(32);
    loop {
        let mut leading = Vec::new();
        let mut inside = Vec::new();
        let (mut closed, mut last) = (false, None);
        loop {
            if let Some((n, inner, doc)) = doc_attr(rest.as_slice()) {
                rest.nth(n - 1);
                if inner {
                    docs.inner.push(doc.text);
                } else if toks.is_empty() {
                    leading.push(doc);
                } else {
                    inside.push(doc);
                }
                continue;
            }
            let Some(tt) = rest.next() else { break };
            match &tt {
                TokenTree::Punct(p) if p.as_char() == ';' => {
                    closed = true;
                    break;
                }
                TokenTree::Group(g) if g.delimiter() == Delimiter::Brace => {
                    last = Some(g.span_close());
                    toks.push(tt);
                    closed = true;
                    break;
                }
                _ => {
                    last = Some(tt.span());
                    toks.push(tt);
                }
            }
        }
        docs.attach(inside, None);
        if toks.is_empty() && !closed {
            docs.attach(leading, None);
            break;
        }
        out.push(RawStmt {
            tokens: toks.drain(..).collect(),
            closed,
            last,
            docs: leading,
        });
    }
    out
}

/// The top-level tokens from `c` to the end of the statement. Only an error needs them:
/// syn's own late error (a nested group not read to its end) falls inside a group, where
/// [`missing_semicolon`] finds no top-level token anyway.
fn tokens_from(mut c: syn::buffer::Cursor) -> Vec<TokenTree> {
    let mut v = Vec::new();
    while let Some((tt, next)) = c.token_tree() {
        v.push(tt);
        c = next;
    }
    v
}

/// When a parse error falls on a statement keyword that begins a new line, the likely
/// mistake is a missing `;` at the end of the line before: say so, at that place.
fn missing_semicolon(toks: &[TokenTree], at: Span, keywords: &[&str]) -> Option<Diagnostic> {
    let i = toks.iter().position(|t| t.span().start() == at.start())?;
    let prev = toks.get(i.checked_sub(1)?)?;
    let TokenTree::Ident(id) = &toks[i] else {
        return None;
    };
    let kw = id.to_string();
    if !keywords.contains(&kw.as_str()) || at.start().line <= prev.span().end().line {
        return None;
    }
    Some(Diagnostic::error(
        Loc::of(prev.span()),
        format!("expected `;` after this: the next line starts a new `{kw}` statement"),
    ))
}

/// Records syn's errors. An error at the end of a statement's tokens has no span of its
/// own (syn gives the call site, 1:1); it is put on the statement's last token instead,
/// and syn's "unexpected end of input" prefix becomes part of a plainer sentence.
fn push_syn(errors: &mut Vec<Diagnostic>, e: syn::Error, last: Option<Span>) {
    for e in e {
        let msg = e.to_string();
        match (msg.strip_prefix("unexpected end of input, "), last) {
            (Some(rest), Some(last)) => {
                let rest = rest.replace(", found the end of the statement", "");
                errors.push(Diagnostic::error(
                    Loc::of(last),
                    format!("the statement ends too early after this: {rest}"),
                ));
            }
            _ => errors.push(Diagnostic::error(Loc::of(e.span()), msg)),
        }
    }
}

enum Parsed {
    Item(Item),
    /// A body block, its lines parsed, with the errors of its lines.
    Body(Item, Vec<Diagnostic>),
    Empty,
}

fn parse_statement(raw: RawStmt, errors: &mut Vec<Diagnostic>, docs: &mut Docs) -> Option<Item> {
    let closed = raw.closed;
    let last = raw.last;
    // The statement's tokens, for the missing-`;` check of an error: copied out only
    // when there is an error.
    let mut toks: Vec<TokenTree> = Vec::new();
    let parsed = (|input: ParseStream| {
        let begin = input.cursor();
        let r = parse_item(input, docs).and_then(|p| {
            if input.is_empty() {
                Ok(p)
            } else {
                Err(input.error("unexpected token: expected `;` to end the statement"))
            }
        });
        if r.is_err() {
            toks = tokens_from(begin);
        }
        r
    })
    .parse2(raw.tokens);
    let mut item = match parsed {
        Err(e) => {
            match missing_semicolon(&toks, e.span(), KEYWORDS) {
                Some(d) => errors.push(d),
                None => push_syn(errors, e, last),
            }
            None
        }
        Ok(Parsed::Empty) => None,
        Ok(Parsed::Item(item)) => {
            if !closed {
                let loc = last.map(Loc::of).unwrap_or(item.kw);
                errors.push(Diagnostic::error(loc, "expected `;` after this statement"));
            }
            Some(item)
        }
        Ok(Parsed::Body(item, line_errors)) => {
            errors.extend(line_errors);
            Some(item)
        }
    };
    let doc = docs.attach(raw.docs, item.as_ref().map(|it| it.kw.line));
    if let Some(it) = &mut item {
        if it.doc.is_empty() {
            it.doc = doc;
        }
    }
    item
}

/// Parses one body line on its own tokens (the way of [`parse_statement`]).
fn body_line(raw: RawStmt, errors: &mut Vec<Diagnostic>, docs: &mut Docs) -> Option<BodyLine> {
    let closed = raw.closed;
    let last = raw.last;
    let mut toks: Vec<TokenTree> = Vec::new();
    let r = (|input: ParseStream| {
        let begin = input.cursor();
        let r = parse_body_line(input).and_then(|l| {
            if input.is_empty() {
                Ok(l)
            } else {
                Err(input.error("unexpected token: expected `;` to end the line"))
            }
        });
        if r.is_err() {
            toks = tokens_from(begin);
        }
        r
    })
    .parse2(raw.tokens);
    let mut line = match r {
        Ok(Some(line)) => {
            if !closed {
                let loc = last.map(Loc::of).unwrap_or_default();
                errors.push(Diagnostic::error(loc, "expected `;` after this line"));
            }
            Some(line)
        }
        Ok(None) => None,
        Err(e) => {
            match missing_semicolon(&toks, e.span(), BODY_KEYWORDS) {
                Some(d) => errors.push(d),
                None => push_syn(errors, e, last),
            }
            None
        }
    };
    let doc = docs.attach(raw.docs, line.as_ref().map(|l| first_line(&l.item)));
    if let Some(l) = &mut line {
        if l.doc.is_empty() {
            l.doc = doc;
        }
    }
    line
}

/// The line a body line's doc comment must end above: its keyword's (a point's name's).
fn first_line(item: &BodyItem) -> u32 {
    match item {
        BodyItem::Mass(_, loc) => loc.line,
        BodyItem::Dof { kw, .. } | BodyItem::Cg { kw, .. } => kw.line,
        BodyItem::Point { name, .. } => name.loc.line,
    }
}

fn attr_docs(attrs: &[Attribute]) -> syn::Result<String> {
    let mut out = Vec::new();
    for a in attrs {
        if !a.path().is_ident("doc") {
            return Err(syn::Error::new(
                attr_span(a),
                "unexpected attribute: expected a statement, or a doc comment (`///` or `//!`) before one",
            ));
        }
        if let syn::Meta::NameValue(nv) = &a.meta {
            if let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
            {
                out.push(s.value().trim().to_string());
                continue;
            }
        }
        return Err(syn::Error::new(attr_span(a), "expected a doc comment"));
    }
    Ok(out.join("\n").trim().to_string())
}

/// An attribute's span from `#` to `]`, the span `syn::Error::new_spanned` gives it (which
/// needs syn's `printing` feature, and with it quote, that the parser does without).
fn attr_span(a: &Attribute) -> Span {
    a.pound_token
        .span
        .join(a.bracket_token.span.close())
        .unwrap_or(a.pound_token.span)
}

/// The next token when it is an identifier (raw or not, keywords included), taken;
/// `None` (nothing taken) otherwise. One copy of the identifier, where `peek` then
/// `parse` would make two.
fn try_ident(input: ParseStream) -> syn::Result<Option<Ident>> {
    input.step(|c| match c.ident() {
        Some((id, rest)) => Ok((Some(id), rest)),
        None => Ok((None, *c)),
    })
}

/// A name from an identifier: its text, checked for length, and its place (an
/// identifier is one line, so its end is its start plus its length).
fn name_of(id: &Ident) -> syn::Result<Name> {
    let text = id.to_string();
    let len = text.chars().count();
    if len > MAX_NAME_CHARS {
        return Err(syn::Error::new(
            id.span(),
            format!("name too long ({len} characters): expected at most {MAX_NAME_CHARS}"),
        ));
    }
    Ok(Name {
        text,
        loc: Loc::of_ident(id.span(), len),
    })
}

fn name(input: ParseStream, what: &str) -> syn::Result<Name> {
    match try_ident(input)? {
        Some(id) => name_of(&id),
        None => Err(input.error(format!("expected {what}"))),
    }
}

/// A keyword as written, with its place: borrowed from the list when it is one of
/// `words` (no copy of the identifier's text).
struct Keyword {
    text: std::borrow::Cow<'static, str>,
    loc: Loc,
}

/// A statement or body-line keyword; like [`name`], but a known keyword is not copied.
fn keyword_name(input: ParseStream, words: &[&'static str], what: &str) -> syn::Result<Keyword> {
    let Some(id) = try_ident(input)? else {
        return Err(input.error(format!("expected {what}")));
    };
    if let Some(w) = words.iter().find(|w| id == **w) {
        return Ok(Keyword {
            text: std::borrow::Cow::Borrowed(w),
            loc: Loc::of_ident(id.span(), w.chars().count()),
        });
    }
    let n = name_of(&id)?;
    Ok(Keyword {
        text: std::borrow::Cow::Owned(n.text),
        loc: n.loc,
    })
}

/// One of a few option words, reported at the word itself when it is another one.
fn one_of(input: ParseStream, words: &[&'static str], what: &str) -> syn::Result<Keyword> {
    debug_assert!(
        words.iter().all(|w| CLAUSE_KEYWORDS.contains(w)),
        "{words:?}: a clause keyword missing from CLAUSE_KEYWORDS"
    );
    let Some(id) = try_ident(input)? else {
        return Err(input.error(format!("expected {what}")));
    };
    match words.iter().find(|w| id == **w) {
        Some(w) => Ok(Keyword {
            text: std::borrow::Cow::Borrowed(w),
            loc: Loc::of_ident(id.span(), w.chars().count()),
        }),
        None => {
            let n = name_of(&id)?;
            let mut msg = format!("expected {what}, found `{}`", n.text);
            if let Some(s) = did_you_mean(&n.text, words.iter().copied()) {
                msg.push_str(&format!("; did you mean `{s}`?"));
            }
            Err(syn::Error::new(id.span(), msg))
        }
    }
}

fn keyword(input: ParseStream, kw: &str) -> syn::Result<Loc> {
    debug_assert!(
        CLAUSE_KEYWORDS.contains(&kw),
        "`{kw}`: a clause keyword missing from CLAUSE_KEYWORDS"
    );
    let Some(id) = try_ident(input)? else {
        return Err(input.error(format!("expected `{kw}`")));
    };
    if id == kw {
        return Ok(Loc::of_ident(id.span(), kw.chars().count()));
    }
    let n = name_of(&id)?;
    // At the word itself, not at the token after it (which may be the end of the
    // statement, with no place of its own).
    Err(syn::Error::new(
        id.span(),
        format!("expected `{kw}`, found `{}`", n.text),
    ))
}

fn path(input: ParseStream, what: &str) -> syn::Result<Path> {
    let first = name(input, what)?;
    path_from(input, first)
}

/// The rest of a path after its first name.
fn path_from(input: ParseStream, first: Name) -> syn::Result<Path> {
    // Room for `body.point` from the start.
    let mut parts = Vec::with_capacity(2);
    parts.push(first);
    if input.peek(Token![.]) && !input.peek(Token![..]) {
        input.parse::<Token![.]>()?;
        parts.push(name(input, "a point name after `.`")?);
    }
    Ok(Path { parts })
}

fn parse_item(input: ParseStream, docs: &mut Docs) -> syn::Result<Parsed> {
    // Attributes start with `#`; without one there are none to read.
    let (inner_doc, doc) = if input.peek(Token![#]) {
        let inner = input.call(Attribute::parse_inner)?;
        let outer = input.call(Attribute::parse_outer)?;
        (attr_docs(&inner)?, attr_docs(&outer)?)
    } else {
        (String::new(), String::new())
    };
    if input.is_empty() {
        if !inner_doc.is_empty() || !doc.is_empty() {
            // A doc comment at the end of the file documents nothing; keep the model doc.
            return Ok(Parsed::Item(Item {
                doc,
                inner_doc,
                kw: Loc::default(),
                stmt: Stmt::Model(Name {
                    text: String::new(),
                    loc: Loc::default(),
                }),
            }));
        }
        return Ok(Parsed::Empty);
    }
    let kw_span = input.span();
    let kw = keyword_name(
        input,
        KEYWORDS,
        "a statement keyword (`param`, `body`, `mass`, `spring`, ...)",
    )?;
    let item = |stmt| Item {
        doc: doc.clone(),
        inner_doc: inner_doc.clone(),
        kw: kw.loc,
        stmt,
    };
    let stmt = match &*kw.text {
        "model" => Stmt::Model(name(input, "the model's name")?),
        "sample_time" => {
            if input.peek(Token![=]) {
                input.parse::<Token![=]>()?;
            }
            Stmt::SampleTime(expr(input)?)
        }
        "param" => {
            let n = name(input, "the parameter's name")?;
            if !input.peek(Token![:]) {
                return Err(input.error(format!(
                    "expected `:` and a unit after `{}`, as in `param {}: N/m = 20000;`",
                    n.text, n.text
                )));
            }
            input.parse::<Token![:]>()?;
            let unit = unit(input)?;
            expect_eq(input, "the default value or the definition")?;
            Stmt::Param {
                name: n,
                unit,
                value: expr(input)?,
            }
        }
        "mass" => {
            let n = name(input, "the name of the mass's heave coordinate")?;
            expect_eq(input, "the mass (kg)")?;
            Stmt::Mass {
                name: n,
                value: expr(input)?,
            }
        }
        "body" => {
            let n = name(input, "the body's name")?;
            if !input.peek(token::Brace) {
                return Err(
                    input.error("expected `{` and the body's lines (`mass m; heave x; ...`)")
                );
            }
            let content;
            syn::braced!(content in input);
            // Each line on its own, as the statements of the file.
            let mut line_errors = Vec::new();
            let mut lines = Vec::new();
            let tokens: TokenStream = content.parse()?;
            for raw in split_statements(tokens, docs) {
                if let Some(line) = body_line(raw, &mut line_errors, docs) {
                    lines.push(line);
                }
            }
            return Ok(Parsed::Body(
                item(Stmt::Body { name: n, lines }),
                line_errors,
            ));
        }
        "road" => {
            let n = name(input, "the road input's name")?;
            let at = if input.peek(Ident::peek_any) {
                keyword(input, "at")?;
                Some(pair(input)?)
            } else {
                None
            };
            Stmt::Road { name: n, at }
        }
        "spring" | "damper" => {
            let n = name(input, "the element's name")?;
            colon(input, &n)?;
            let attach = attach(input)?;
            let damper = kw.text == "damper";
            expect_eq(
                input,
                if damper {
                    "the damping coefficient (or `compression C1, rebound C2`, or `table [(v, F), ...]`)"
                } else {
                    "the stiffness"
                },
            )?;
            let (value, law) = if damper {
                damper_value(input)?
            } else {
                (expr(input)?, None)
            };
            Stmt::SpringOrDamper {
                damper,
                name: n,
                attach,
                value,
                law,
            }
        }
        "gravity" => {
            expect_eq(input, "the gravitational acceleration (m/s^2)")?;
            Stmt::Gravity(expr(input)?)
        }
        "stop" => {
            let n = name(input, "the stop's name")?;
            colon(input, &n)?;
            let attach = attach(input)?;
            if !input.peek(Token![,]) {
                return Err(input.error(
                    "expected `, compression GAP` or `, extension GAP` after the stop's ends",
                ));
            }
            input.parse::<Token![,]>()?;
            let side = one_of(
                input,
                &["compression", "extension"],
                "`compression` or `extension`",
            )?;
            let gap = expr(input)?;
            expect_eq(input, "the stop's stiffness")?;
            Stmt::Stop {
                name: n,
                attach,
                compression: side.text == "compression",
                gap,
                k: expr(input)?,
            }
        }
        "tyre" => {
            let n = name(input, "the tyre's name")?;
            colon(input, &n)?;
            let upper = path(input, "the wheel the tyre carries")?;
            dashdash(input)?;
            let road = path(input, "the road input under the tyre")?;
            expect_eq(input, "the tyre stiffness")?;
            let k = expr(input)?;
            let mut c = None;
            let mut liftoff = None;
            while input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                let at = input.span();
                let word = one_of(input, &["damping", "liftoff"], "`damping C` or `liftoff`")?;
                match &*word.text {
                    "damping" if c.is_none() => c = Some(expr(input)?),
                    "liftoff" if liftoff.is_none() => liftoff = Some(word.loc),
                    _ => {
                        return Err(syn::Error::new(
                            at,
                            format!("`{}` is given twice", word.text),
                        ))
                    }
                }
            }
            Stmt::Tyre {
                name: n,
                upper,
                road,
                k,
                c,
                liftoff,
            }
        }
        "antiroll" => {
            let n = name(input, "the anti-roll bar's name")?;
            colon(input, &n)?;
            keyword(input, "roll")?;
            let roll = path(input, "the roll coordinate")?;
            let ends = if input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                let l = path(input, "the left end of the bar")?;
                dashdash(input)?;
                let r = path(input, "the right end of the bar")?;
                if !input.peek(Token![,]) {
                    return Err(input.error("expected `, track W` after the bar's ends"));
                }
                input.parse::<Token![,]>()?;
                keyword(input, "track")?;
                Some((l, r, expr(input)?))
            } else {
                None
            };
            expect_eq(input, "the torsional stiffness (N m/rad)")?;
            Stmt::AntiRoll {
                name: n,
                roll,
                ends,
                k: expr(input)?,
            }
        }
        "actuator" => {
            let n = name(input, "the actuator's name")?;
            colon(input, &n)?;
            Stmt::Actuator {
                name: n,
                attach: attach(input)?,
            }
        }
        "output" => {
            let n = name(input, "the output's name")?;
            // The messages list the functions from the one list, built only when needed.
            if !input.peek(Token![=]) || input.peek(Token![==]) {
                let calls: Vec<String> = OUTPUT_FUNCTIONS
                    .iter()
                    .map(|f| format!("{f}(..)"))
                    .collect();
                let calls: Vec<&str> = calls.iter().map(String::as_str).collect();
                return Err(input.error(format!(
                    "expected `=` and {}",
                    join_words(&calls, true, "or")
                )));
            }
            input.parse::<Token![=]>()?;
            if !input.peek(Ident::peek_any) {
                return Err(input.error(format!(
                    "expected {}",
                    join_words(OUTPUT_FUNCTIONS, true, "or")
                )));
            }
            let func = name(input, "an output function")?;
            if !input.peek(token::Paren) {
                return Err(input.error(format!("expected `(` after `{}`", func.text)));
            }
            let content;
            syn::parenthesized!(content in input);
            let arg = expr(&content)?;
            if !content.is_empty() {
                return Err(content.error("expected `)`"));
            }
            Stmt::Output { name: n, func, arg }
        }
        other => {
            let mut msg = format!(
                "unknown statement `{other}`: expected one of {}",
                KEYWORDS.join(", ")
            );
            if let Some(s) = did_you_mean(other, KEYWORDS.iter().copied()) {
                msg.push_str(&format!("; did you mean `{s}`?"));
            }
            return Err(syn::Error::new(kw_span, msg));
        }
    };
    Ok(Parsed::Item(item(stmt)))
}

/// The value of a damper: a coefficient, `compression C1, rebound C2`, or a table.
fn damper_value(input: ParseStream) -> syn::Result<(Expr, Option<DamperLaw>)> {
    if input.peek(Ident) && !input.peek2(Token![.]) {
        let fork = input.fork();
        let id: Ident = fork.parse()?;
        if id == "compression" {
            let loc = Loc::of_ident(id.span(), "compression".len());
            input.advance_to(&fork);
            let c1 = expr(input)?;
            if !input.peek(Token![,]) {
                return Err(
                    input.error("expected `, rebound C2` after the compression coefficient")
                );
            }
            input.parse::<Token![,]>()?;
            keyword(input, "rebound")?;
            let rebound = expr(input)?;
            return Ok((c1, Some(DamperLaw::Asymmetric { loc, rebound })));
        }
        if id == "table" {
            let loc = Loc::of_ident(id.span(), "table".len());
            input.advance_to(&fork);
            if !input.peek(token::Bracket) {
                return Err(input.error("expected `[` and the table's points `(v, F), ...`"));
            }
            let content;
            syn::bracketed!(content in input);
            let mut points = Vec::new();
            while !content.is_empty() {
                if !content.peek(token::Paren) {
                    return Err(content.error(
                        "expected a point `(v, F)`: compression velocity in m/s, force in N",
                    ));
                }
                points.push(pair(&content)?);
                if content.is_empty() {
                    break;
                }
                content.parse::<Token![,]>()?;
            }
            let zero = Expr::Num(Rational::ZERO, loc);
            return Ok((zero, Some(DamperLaw::Table { loc, points })));
        }
    }
    Ok((expr(input)?, None))
}

fn parse_body_line(input: ParseStream) -> syn::Result<Option<BodyLine>> {
    let doc = if input.peek(Token![#]) {
        attr_docs(&input.call(Attribute::parse_outer)?)?
    } else {
        String::new()
    };
    if input.is_empty() {
        return Ok(None);
    }
    let kw_span = input.span();
    let kw = keyword_name(
        input,
        BODY_KEYWORDS,
        "a body line (`mass`, `heave`, `roll`, `pitch` or `point`)",
    )?;
    let item = match &*kw.text {
        "mass" => {
            if input.peek(Token![=]) {
                input.parse::<Token![=]>()?;
            }
            BodyItem::Mass(expr(input)?, kw.loc)
        }
        "heave" | "roll" | "pitch" => {
            let kind = match &*kw.text {
                "heave" => DofKind::Heave,
                "roll" => DofKind::Roll,
                _ => DofKind::Pitch,
            };
            let n = name(input, "the coordinate's name")?;
            let inertia = if input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                keyword(input, "inertia")?;
                Some(expr(input)?)
            } else {
                None
            };
            BodyItem::Dof {
                kind,
                name: n,
                inertia,
                kw: kw.loc,
            }
        }
        "point" => {
            let n = name(input, "the point's name")?;
            if input.peek(Token![=]) {
                input.parse::<Token![=]>()?;
            } else {
                keyword(input, "at")?;
            }
            let (x, y) = pair(input)?;
            BodyItem::Point { name: n, x, y }
        }
        "cg" => {
            if input.peek(Token![=]) {
                input.parse::<Token![=]>()?;
            } else {
                keyword(input, "at")?;
            }
            let (x, y) = pair(input)?;
            BodyItem::Cg { x, y, kw: kw.loc }
        }
        other => {
            let mut msg = format!(
                "unknown body line `{other}`: expected one of {}",
                BODY_KEYWORDS.join(", ")
            );
            if let Some(s) = did_you_mean(other, BODY_KEYWORDS.iter().copied()) {
                msg.push_str(&format!("; did you mean `{s}`?"));
            }
            return Err(syn::Error::new(kw_span, msg));
        }
    };
    Ok(Some(BodyLine { doc, item }))
}

fn colon(input: ParseStream, n: &Name) -> syn::Result<()> {
    if !input.peek(Token![:]) {
        return Err(input.error(format!("expected `:` after `{}`", n.text)));
    }
    input.parse::<Token![:]>()?;
    Ok(())
}

fn expect_eq(input: ParseStream, what: &str) -> syn::Result<()> {
    if !input.peek(Token![=]) || input.peek(Token![==]) {
        return Err(input.error(format!("expected `=` and {what}")));
    }
    input.parse::<Token![=]>()?;
    Ok(())
}

fn dashdash(input: ParseStream) -> syn::Result<()> {
    if input.peek(Token![-]) && input.peek2(Token![-]) {
        input.parse::<Token![-]>()?;
        input.parse::<Token![-]>()?;
        Ok(())
    } else {
        Err(input.error("expected `--` between the two ends, as in `xs -- xu`"))
    }
}

fn attach(input: ParseStream) -> syn::Result<Attach> {
    if input.peek(token::Paren) {
        let content;
        syn::parenthesized!(content in input);
        let e = expr(&content)?;
        if !content.is_empty() {
            return Err(content.error("expected `)`"));
        }
        return Ok(Attach::Lin(e));
    }
    let a = path(
        input,
        "an attachment: a mass, `body.point`, a road input, `ground`, or `(expression)`",
    )?;
    dashdash(input)?;
    let b = path(input, "the second attachment")?;
    Ok(Attach::Between(a, b))
}

fn pair(input: ParseStream) -> syn::Result<(Expr, Expr)> {
    if !input.peek(token::Paren) {
        return Err(input.error("expected `(x, y)`"));
    }
    let content;
    syn::parenthesized!(content in input);
    let x = expr(&content)?;
    if !content.peek(Token![,]) {
        return Err(content.error("expected `,` and the lateral position y"));
    }
    content.parse::<Token![,]>()?;
    let y = expr(&content)?;
    if !content.is_empty() {
        return Err(content.error("expected `)` after `(x, y)`"));
    }
    Ok((x, y))
}

fn unit(input: ParseStream) -> syn::Result<Unit> {
    let start = input.span();
    let mut text = String::new();
    let (dim, any) = unit_seq(input, &mut text, 0)?;
    if !any {
        return Err(syn::Error::new(
            start,
            "expected a unit after `:` (for example `N/m`, `N s/m`, `kg m^2`, `m`, or `1`)",
        ));
    }
    Ok(Unit {
        text: text.trim().to_string(),
        dim,
        loc: Loc::of(start),
    })
}

fn unit_seq(input: ParseStream, text: &mut String, depth: u32) -> syn::Result<(Dim, bool)> {
    if depth > 8 {
        return Err(input.error("unit nested too deeply: expected a plain unit such as `N s/m`"));
    }
    let mut dim = Dim::ONE;
    let mut invert = false;
    let mut any = false;
    loop {
        if input.is_empty() || input.peek(Token![=]) {
            break;
        }
        if input.peek(Token![*]) || input.peek(Token![.]) {
            if input.peek(Token![*]) {
                input.parse::<Token![*]>()?;
            } else {
                input.parse::<Token![.]>()?;
            }
            continue;
        }
        if input.peek(Token![/]) {
            input.parse::<Token![/]>()?;
            invert = true;
            text.push('/');
            continue;
        }
        let mut d = if input.peek(token::Paren) {
            let content;
            syn::parenthesized!(content in input);
            text.push('(');
            let (d, _) = unit_seq(&content, text, depth + 1)?;
            text.push(')');
            d
        } else if let Some(id) = try_ident(input)? {
            // Names before numbers: an identifier is never a literal, and this check is
            // cheap, unlike `peek(LitInt)`, which parses a literal on a fork to answer.
            let s = id.to_string();
            match units::symbol(&s) {
                Some(d) => {
                    sep(text);
                    text.push_str(&s);
                    d
                }
                None => {
                    let mut msg = format!(
                        "unknown unit `{s}`: expected unscaled SI symbols (kg, m, s, N, J, W, Hz, rad), as in `N/m`, `N s/m`, `kg m^2`"
                    );
                    let names = units::UNIT_SYMBOLS.iter().map(|(n, _)| *n);
                    if let Some(best) = did_you_mean(&s, names) {
                        msg.push_str(&format!("; did you mean `{best}`?"));
                    }
                    return Err(syn::Error::new(id.span(), msg));
                }
            }
        } else if input.peek(LitInt) {
            let l: LitInt = input.parse()?;
            if l.base10_digits() != "1" {
                let msg = if any {
                    format!(
                        "expected `=` before the value, as in `param k: {} = {};`",
                        text.trim(),
                        l
                    )
                } else {
                    "expected a unit symbol; the only number allowed in a unit is `1`".to_string()
                };
                return Err(syn::Error::new(l.span(), msg));
            }
            sep(text);
            text.push('1');
            Dim::ONE
        } else {
            return Err(input.error("expected a unit symbol, `*`, `/`, `^` or `=`"));
        };
        if input.peek(Token![^]) {
            input.parse::<Token![^]>()?;
            let e = int_exponent(input)?;
            // Writing to a `String` cannot fail.
            let _ = write!(text, "^{e}");
            d = d.powi(e);
        }
        if invert {
            d = d.powi(-1);
            invert = false;
        }
        dim = dim.mul(d);
        any = true;
    }
    Ok((dim, any))
}

fn sep(text: &mut String) {
    if !text.is_empty() && !text.ends_with('/') && !text.ends_with('(') {
        text.push(' ');
    }
}

fn int_exponent(input: ParseStream) -> syn::Result<i32> {
    let neg = if input.peek(Token![-]) {
        input.parse::<Token![-]>()?;
        true
    } else {
        false
    };
    if input.peek(token::Paren) && !neg {
        let content;
        syn::parenthesized!(content in input);
        let e = int_exponent(&content)?;
        if !content.is_empty() {
            return Err(content.error("expected `)`"));
        }
        return Ok(e);
    }
    if !input.peek(LitInt) {
        return Err(input.error("expected an integer exponent after `^`"));
    }
    let l: LitInt = input.parse()?;
    if !l.suffix().is_empty() {
        return Err(syn::Error::new(
            l.span(),
            "unexpected suffix on the exponent: expected a plain integer",
        ));
    }
    let v: i32 = l
        .base10_digits()
        .parse()
        .ok()
        .filter(|v: &i32| *v <= 64)
        .ok_or_else(|| {
            syn::Error::new(
                l.span(),
                "exponent too large: expected an integer of at most 64",
            )
        })?;
    Ok(if neg { -v } else { v })
}

/// Parses an expression.
pub fn expr(input: ParseStream) -> syn::Result<Expr> {
    let mut ops = 0;
    binary(input, 0, 0, &mut ops)
}

/// The binary operator next in the stream, with its precedence, from one look at the
/// next token: as the `peek`s of `Token![+]`, `Token![-]` (but not `Token![->]`),
/// `Token![*]` and `Token![/]` would see it, at a quarter of the cost.
fn binop(input: ParseStream) -> Option<(BinOp, u8)> {
    let (p, rest) = input.cursor().punct()?;
    match p.as_char() {
        '+' => Some((BinOp::Add, 1)),
        '-' if !(p.spacing() == Spacing::Joint
            && rest.punct().is_some_and(|(q, _)| q.as_char() == '>')) =>
        {
            Some((BinOp::Sub, 1))
        }
        '*' => Some((BinOp::Mul, 2)),
        '/' => Some((BinOp::Div, 2)),
        _ => None,
    }
}

fn binary(input: ParseStream, min_prec: u8, depth: u32, ops: &mut u32) -> syn::Result<Expr> {
    let mut lhs = unary(input, depth, ops)?;
    while let Some((op, prec)) = binop(input) {
        if prec < min_prec {
            break;
        }
        *ops += 1;
        if *ops > MAX_OPERATORS {
            return Err(input.error(format!(
                "expression too long: more than {MAX_OPERATORS} operators; expected a shorter formula (split it with derived parameters, `param p: N/m = ...;`)"
            )));
        }
        match op {
            BinOp::Add => drop(input.parse::<Token![+]>()?),
            BinOp::Sub => drop(input.parse::<Token![-]>()?),
            BinOp::Mul => drop(input.parse::<Token![*]>()?),
            BinOp::Div => drop(input.parse::<Token![/]>()?),
        }
        let rhs = binary(input, prec + 1, depth + 1, ops)?;
        lhs = Expr::Bin(op, Box::new(lhs), Box::new(rhs));
    }
    Ok(lhs)
}

fn unary(input: ParseStream, depth: u32, ops: &mut u32) -> syn::Result<Expr> {
    if depth > MAX_DEPTH {
        return Err(input.error(format!(
            "expression nested too deeply: more than {MAX_DEPTH} levels; expected a flatter expression (use derived parameters)"
        )));
    }
    if input.peek(Token![-]) {
        let m: Token![-] = input.parse()?;
        *ops += 1;
        let e = unary(input, depth + 1, ops)?;
        return Ok(Expr::Neg(Box::new(e), Loc::of(m.span)));
    }
    let base = primary(input, depth, ops)?;
    if input.peek(Token![^]) {
        let caret: Token![^] = input.parse()?;
        let e = int_exponent(input)?;
        return Ok(Expr::Pow(Box::new(base), e, Loc::of(caret.span)));
    }
    Ok(base)
}

fn primary(input: ParseStream, depth: u32, ops: &mut u32) -> syn::Result<Expr> {
    // Names first: they are the most common primary, and the cursor checks below are
    // cheap, unlike `peek(LitInt)`, which parses a literal on a fork to answer.
    if let Some(id) = try_ident(input)? {
        return Ok(Expr::Path(path_from(input, name_of(&id)?)?));
    }
    if input.peek(token::Paren) {
        let content;
        syn::parenthesized!(content in input);
        let e = binary(&content, 0, depth + 1, ops)?;
        if !content.is_empty() {
            return Err(content.error("expected an operator or `)`"));
        }
        return Ok(e);
    }
    if input.cursor().literal().is_some() {
        let lit = input.parse::<syn::Lit>()?;
        let (digits, suffix, span) = match &lit {
            syn::Lit::Int(l) => (l.base10_digits(), l.suffix(), l.span()),
            syn::Lit::Float(l) => (l.base10_digits(), l.suffix(), l.span()),
            other => {
                return Err(syn::Error::new(
                    other.span(),
                    "expected a number: strings and characters are not part of the language",
                ))
            }
        };
        let touching = input.span().start() == span.end();
        if touching && (input.peek(Token![.]) || input.cursor().literal().is_some()) {
            return Err(syn::Error::new(
                input.span(),
                "malformed number: expected a decimal with one `.`, as in `0.75`, `20000` or `2.5e5`",
            ));
        }
        return number(digits, suffix, span);
    }
    if input.peek(Ident::peek_any) {
        return Ok(Expr::Path(path(input, "a name")?));
    }
    if input.is_empty() {
        return Err(input.error(
            "expected an expression (a number, a name or `(`), found the end of the statement",
        ));
    }
    Err(input.error("expected an expression: a number, a name or `(`"))
}

fn number(digits: &str, suffix: &str, span: Span) -> syn::Result<Expr> {
    if suffix.starts_with(['e', 'E']) {
        return Err(syn::Error::new(
            span,
            format!("malformed number `{digits}{suffix}`: expected digits after the exponent, as in `1e-3` or `2.5e5`"),
        ));
    }
    if !suffix.is_empty() {
        return Err(syn::Error::new(
            span,
            format!("unexpected suffix `{suffix}` on a number: expected a plain number (units go in the parameter's declaration, `param m: kg = 500;`)"),
        ));
    }
    match Rational::parse_decimal(digits) {
        Some(r) => Ok(Expr::Num(r, Loc::of(span))),
        None => Err(syn::Error::new(
            span,
            "number out of range: expected a decimal with at most about 30 significant digits and a small exponent",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binop_matches_the_token_peeks() {
        let src = "a + b - c * d / e -> f - > g -- h += i ^ j - -k ->> l -= m * / n +- o";
        let tokens: TokenStream = src.parse().unwrap();
        let checked = (|input: ParseStream| {
            let mut n = 0;
            while !input.is_empty() {
                let want = if input.peek(Token![+]) {
                    Some((BinOp::Add, 1))
                } else if input.peek(Token![-]) && !input.peek(Token![->]) {
                    Some((BinOp::Sub, 1))
                } else if input.peek(Token![*]) {
                    Some((BinOp::Mul, 2))
                } else if input.peek(Token![/]) {
                    Some((BinOp::Div, 2))
                } else {
                    None
                };
                assert_eq!(binop(input), want, "at token {n}");
                input.step(|c| Ok(((), c.token_tree().map_or(*c, |(_, r)| r))))?;
                n += 1;
            }
            Ok(n)
        })
        .parse2(tokens)
        .unwrap();
        assert!(checked > 30);
    }

    fn read(src: &str) -> Statements {
        let r = parse_tokens(lex(src).expect("lexes"));
        proc_macro2::extra::invalidate_current_thread_spans();
        r
    }

    fn stray_lines(r: &Statements) -> Vec<(u32, u32)> {
        let mut v: Vec<(u32, u32)> = r
            .warnings
            .iter()
            .map(|w| w.loc.map_or((0, 0), |l| (l.line, l.col)))
            .collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn doc_comments_document_the_statement_on_the_next_line() {
        let src = "//! Model doc.\n//!   indented\n/// First.\n///   Second.  \nparam a: m = 1; // plain\n//// not a doc\nmass x = a; /// late\nroad y;\n";
        let r = read(src);
        assert!(r.errors.is_empty(), "{:?}", r.errors);
        assert_eq!(r.items[0].inner_doc, "Model doc.\n  indented");
        assert_eq!(r.items[0].doc, "First.\n  Second.");
        assert_eq!(r.items[1].doc, "");
        // A doc comment after a statement documents the one on the next line.
        assert_eq!(r.items[2].doc, "late");
        assert!(r.warnings.is_empty());
    }

    #[test]
    fn doc_comments_that_document_nothing_are_warned_at_their_first_line() {
        // A blank line ends a run; so do the end of a block and the end of the file; a
        // doc comment inside a statement documents nothing either.
        let src = "/// a\n/// a2\n\n/// b\nparam p: m = 1;\nbody c {\n    /// h\n    heave z;\n    /// end of block\n}\nspring s: z -- ground\n  /// inside\n  = p;\n  /// end";
        let r = read(src);
        assert!(r.errors.is_empty(), "{:?}", r.errors);
        assert_eq!(r.items[0].doc, "b");
        let Stmt::Body { lines, .. } = &r.items[1].stmt else {
            panic!("{:?}", r.items[1]);
        };
        assert_eq!(lines[0].doc, "h");
        assert_eq!(stray_lines(&r), [(1, 1), (9, 5), (12, 3), (14, 3)]);
        assert_eq!(r.warnings[0].loc.map(|l| l.len), Some(3));
    }

    #[test]
    fn doc_attributes_are_read_like_doc_comments() {
        let src = "#![doc = \"Model.\"] #[doc = \" Same line.\"] param a: m = 1;\n#[doc = r\"raw \\ text\"]\nparam b: m = 1;\n#[doc = \"esc\\u{e9}\\\"\"]\nparam c: m = 1;\n/** block */\nparam d: m = 1;\n#[doc(hidden)]\nparam e: m = 1;\n";
        let r = read(src);
        let docs: Vec<&str> = r.items.iter().map(|i| i.doc.as_str()).collect();
        assert_eq!(docs, ["Same line.", "raw \\ text", "esc\u{e9}\"", "block"]);
        assert_eq!(r.items[0].inner_doc, "Model.");
        // Any other attribute is an error, at the attribute.
        assert_eq!(r.errors.len(), 1, "{:?}", r.errors);
        assert_eq!(r.errors[0].loc.map(|l| l.line), Some(8));
    }

    /// Runs `f` on a thread with a 256 KiB stack: a recursion over 100 000 levels
    /// overflows there, so a regression aborts the test instead of passing.
    fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(f)
            .expect("spawns")
            .join()
            .expect("no overflow, no panic")
    }

    /// Every literal and comment kind the lexer knows, each one that the old raw-text
    /// scan misread (it took a `"` inside a character literal for the start of a string).
    const LITERALS: &[&str] = &[
        "'\"'",
        "b'\"'",
        "'\\''",
        "'\\\"'",
        "'\\u{22}'",
        "'\\x22'",
        "b'\\x22'",
        "'('",
        "'a",
        "'label: 'b",
        "\"\\\"\"",
        "b\"\\\"\"",
        "c\"\\\"\"",
        "r\"\\\"",
        "r#\"\"\"#",
        "r##\"\"#\"##",
        "br\"\\\"",
        "br#\"\"\"#",
        "cr#\"\"\"#",
        "x\"\"",
        "// \"\n",
        "/* \" */",
        "/* /* \" */ \" */",
        "/// \"\n",
        "/** \" */",
    ];

    #[test]
    fn every_literal_kind_before_deep_nesting_is_refused_at_its_place() {
        on_small_stack(|| {
            let levels = 100_000;
            for lit in LITERALS {
                for (open, close) in [('(', ')'), ('[', ']'), ('{', '}')] {
                    // Balanced (the tokens are deep), and unclosed (the text does not
                    // tokenise): both are nested too deeply at the 73rd opener.
                    for closed in [true, false] {
                        let tail = if closed {
                            close.to_string().repeat(levels)
                        } else {
                            String::new()
                        };
                        let head = format!("output z = {lit} ");
                        let src =
                            format!("{head}{}1{tail} {lit};\n", open.to_string().repeat(levels));
                        let d = crate::parse(&src, "deep.sprung").expect_err("refused");
                        let e = d.errors().next().expect("one error");
                        assert!(
                            e.message.starts_with("nested too deeply"),
                            "{lit:?} {open} closed={closed}: {}",
                            e.message
                        );
                        let lines = head.matches('\n').count();
                        let col = head.rsplit('\n').next().unwrap_or("").chars().count();
                        let want = (
                            u32::try_from(lines + 1).unwrap(),
                            u32::try_from(col + 1).unwrap() + MAX_NESTING,
                        );
                        let got = e.loc.map(|l| (l.line, l.col));
                        assert_eq!(got, Some(want), "{lit:?} {open} closed={closed}");
                    }
                }
            }
        });
    }

    #[test]
    fn the_token_walk_bounds_nesting_whatever_the_text_scan_thinks() {
        // Tokens made without any text: the bound is over the trees themselves.
        on_small_stack(|| {
            let mut t =
                TokenStream::from(TokenTree::Literal(proc_macro2::Literal::u8_unsuffixed(1)));
            for i in 0..100_000 {
                let d = [
                    Delimiter::Parenthesis,
                    Delimiter::Bracket,
                    Delimiter::Brace,
                    Delimiter::None,
                ][i % 4];
                t = TokenStream::from(TokenTree::Group(proc_macro2::Group::new(d, t)));
            }
            let r = parse_tokens(t);
            assert!(r.items.is_empty());
            assert_eq!(r.errors.len(), 1, "{:?}", r.errors);
            assert!(r.errors[0].message.starts_with("nested too deeply"));
            // At the limit itself, the walk lets the tokens through to the parser.
            let mut t: TokenStream = "1".parse().unwrap();
            for _ in 0..MAX_NESTING {
                t = TokenStream::from(TokenTree::Group(proc_macro2::Group::new(
                    Delimiter::Parenthesis,
                    t,
                )));
            }
            let r = parse_tokens(t);
            assert!(
                !r.errors
                    .iter()
                    .any(|e| e.message.starts_with("nested too deeply")),
                "{:?}",
                r.errors
            );
        });
    }

    #[test]
    fn files_with_literals_and_comments_still_parse() {
        // Quotes, apostrophes and unbalanced delimiters inside comments and doc strings
        // count for nothing.
        let src = "//! The car's model (front \"axle\"\n/* a ( /* nested ' ) */ [ */\n#[doc = r#\"raw \"( text\"#]\nparam m: kg = 500; // don't (\n/// the body's mass {\nmass x = m;\n#[doc = \"esc \\\" ( [\"]\nspring s: x -- ground = ((((20000))));\n";
        let m = on_small_stack(move || crate::parse(src, "ok.sprung").map_err(|d| d.render()));
        let m = m.expect("parses");
        assert_eq!(m.params.len(), 1);
        // A file nested exactly to the limit in an expression is refused by the
        // expression's own bound, not by the nesting guard.
        let src = format!("param a: m = {}1{};\n", "(".repeat(70), ")".repeat(70));
        let d = crate::parse(&src, "d.sprung").expect_err("too deep for an expression");
        assert!(
            d.errors()
                .all(|e| !e.message.starts_with("nested too deeply")),
            "{}",
            d.render()
        );
    }
}
