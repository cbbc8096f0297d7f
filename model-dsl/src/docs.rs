//! Doc comments, read before tokenising.
//!
//! `proc_macro2` turns every `/// text` into a `#[doc = "text"]` attribute: an escaped
//! string literal, a bracket group and three tokens, which syn then parses back with its
//! full attribute and expression grammar and unescapes again. In a model file, where
//! nearly every line has a doc comment, that round trip was two thirds of the parsing
//! time. So doc comments are read here, in one pass over the text, and removed: a doc
//! comment runs to the end of its line, so every token keeps its line and column (the
//! tokeniser, and every message, counts columns from the start of the line). On the
//! last line, with no line break after it, the comment becomes a plain one instead
//! (`/// text` becomes `//  text`), so that the end of the text, where some errors are
//! placed, does not move. The text is attached to the statement that starts on the
//! next line. Explicit `#[doc = ".."]` attributes still go through syn.

/// Doc comment text by line, borrowed from the source.
#[derive(Debug, Default)]
pub(crate) struct DocLines<'a> {
    /// `///` comments: `(line number, text)`, sorted by line.
    outer: Vec<(u32, &'a str)>,
    /// `//!` comments, in order.
    pub(crate) inner: Vec<&'a str>,
}

impl DocLines<'_> {
    /// The first line of every run of `///` lines that is not directly above one of
    /// `starts` (the first lines of the statements and body lines): doc comments that
    /// document nothing.
    pub(crate) fn unattached(&self, starts: &std::collections::BTreeSet<u32>) -> Vec<u32> {
        let mut out = Vec::new();
        let mut k = 0;
        while k < self.outer.len() {
            let first = self.outer[k].0;
            let mut last = first;
            while k + 1 < self.outer.len() && self.outer[k + 1].0 == last + 1 {
                k += 1;
                last += 1;
            }
            if !starts.contains(&(last + 1)) {
                out.push(first);
            }
            k += 1;
        }
        out
    }

    /// The doc comment lines directly above `line` (contiguous), joined.
    pub(crate) fn before(&self, line: u32) -> String {
        let end = self.outer.partition_point(|(l, _)| *l < line);
        let mut start = end;
        // Lines `line - 1`, `line - 2`, ... for as long as they have a doc comment.
        while start > 0 && self.outer[start - 1].0 as usize + (end - start + 1) == line as usize {
            start -= 1;
        }
        match &self.outer[start..end] {
            [] => String::new(),
            [(_, one)] => one.trim().to_string(),
            many => {
                let mut joined = String::new();
                for (k, (_, t)) in many.iter().enumerate() {
                    if k > 0 {
                        joined.push('\n');
                    }
                    joined.push_str(t);
                }
                let trimmed = joined.trim();
                if trimmed.len() == joined.len() {
                    joined
                } else {
                    trimmed.to_string()
                }
            }
        }
    }
}

/// Returns the source with `///` and `//!` comments removed (see the module docs), and
/// their text.
///
/// One pass over the bytes, with the tokeniser's view of strings, block comments (which
/// nest) and plain `//` comments (`////` is a plain comment): in each state the scan
/// jumps to the next byte that can change it, and lines are counted only where a doc
/// comment is found; the text between doc comments is copied in runs.
pub(crate) fn strip(source: &str) -> (String, DocLines<'_>) {
    let b = source.as_bytes();
    let mut out = String::with_capacity(source.len());
    let mut docs = DocLines::default();
    let mut copied = 0usize;
    let mut block_depth = 0usize;
    let mut in_string = false;
    let (mut line, mut counted) = (1u32, 0usize);
    let mut i = 0usize;
    // `i` can pass the end by one, after an escape or a `*/` on the last byte.
    while let Some(rest) = b.get(i..) {
        let found = if in_string {
            rest.iter().position(|&x| x == b'"' || x == b'\\')
        } else if block_depth > 0 {
            rest.iter().position(|&x| x == b'*' || x == b'/')
        } else {
            rest.iter().position(|&x| x == b'"' || x == b'/')
        };
        let Some(p) = found else { break };
        i += p;
        let c = b[i];
        let next = b.get(i + 1).copied();
        if in_string {
            match c {
                b'\\' => i += 1,
                _ => in_string = false,
            }
        } else if block_depth > 0 {
            if c == b'*' && next == Some(b'/') {
                block_depth -= 1;
                i += 1;
            } else if c == b'/' && next == Some(b'*') {
                block_depth += 1;
                i += 1;
            }
        } else if c == b'"' {
            in_string = true;
        } else if next == Some(b'*') {
            block_depth += 1;
            i += 1;
        } else if next == Some(b'/') {
            let third = b.get(i + 2).copied();
            let fourth = b.get(i + 3).copied();
            let kind = if third == Some(b'/') && fourth != Some(b'/') {
                Some(false)
            } else if third == Some(b'!') {
                Some(true)
            } else {
                None
            };
            // The comment runs to the end of the line.
            let end = b[i..]
                .iter()
                .position(|&x| x == b'\n')
                .map_or(b.len(), |p| i + p);
            if let Some(inner) = kind {
                let comment = &source[i..end];
                let body = comment[3..].trim_end_matches(['\n', '\r']);
                let text = body.strip_prefix(' ').unwrap_or(body).trim_end();
                if inner {
                    docs.inner.push(text);
                } else {
                    let newlines = b[counted..i].iter().filter(|&&x| x == b'\n').count();
                    line = line.saturating_add(u32::try_from(newlines).unwrap_or(u32::MAX));
                    counted = i;
                    docs.outer.push((line, text));
                }
                if end < b.len() {
                    // A line break follows: drop the comment, which nothing follows on
                    // its line, so that no later token changes line or column.
                    out.push_str(&source[copied..i]);
                    copied = end;
                } else {
                    // The last line: keep its length, which the place of an error at
                    // the end of the text depends on; `// ` is a plain comment.
                    out.push_str(&source[copied..i + 2]);
                    out.push(' ');
                    copied = i + 3;
                }
            }
            i = end;
            continue;
        }
        i += 1;
    }
    out.push_str(&source[copied..]);
    (out, docs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The line-by-line version this module had before the one-pass scanner, kept as the
    /// reference the scanner must agree with.
    fn reference_strip(source: &str) -> (String, Vec<(u32, String)>, Vec<String>) {
        let mut out = String::with_capacity(source.len());
        let mut outer = Vec::new();
        let mut inner_docs = Vec::new();
        let mut block_depth = 0usize;
        let mut in_string = false;
        for (i, line) in source.split_inclusive('\n').enumerate() {
            let lineno = u32::try_from(i + 1).unwrap_or(u32::MAX);
            let bytes = line.as_bytes();
            let mut cut = None;
            // Fast path: no string, no block comment: only the first `//` matters.
            if !in_string && block_depth == 0 && !bytes.contains(&b'"') && !line.contains("/*") {
                match line.find("//") {
                    None => {
                        out.push_str(line);
                        continue;
                    }
                    Some(at) => {
                        let third = bytes.get(at + 2).copied();
                        let fourth = bytes.get(at + 3).copied();
                        if third == Some(b'/') && fourth != Some(b'/') {
                            cut = Some((at, false));
                        } else if third == Some(b'!') {
                            cut = Some((at, true));
                        } else {
                            out.push_str(line);
                            continue;
                        }
                    }
                }
            }
            let mut j = if cut.is_some() { bytes.len() } else { 0 };
            while j < bytes.len() {
                let b = bytes[j];
                let next = bytes.get(j + 1).copied();
                if in_string {
                    match b {
                        b'\\' => j += 1,
                        b'"' => in_string = false,
                        _ => {}
                    }
                } else if block_depth > 0 {
                    if b == b'*' && next == Some(b'/') {
                        block_depth -= 1;
                        j += 1;
                    } else if b == b'/' && next == Some(b'*') {
                        block_depth += 1;
                        j += 1;
                    }
                } else if b == b'"' {
                    in_string = true;
                } else if b == b'/' && next == Some(b'*') {
                    block_depth += 1;
                    j += 1;
                } else if b == b'/' && next == Some(b'/') {
                    let third = bytes.get(j + 2).copied();
                    let fourth = bytes.get(j + 3).copied();
                    if third == Some(b'/') && fourth != Some(b'/') {
                        cut = Some((j, false));
                    } else if third == Some(b'!') {
                        cut = Some((j, true));
                    }
                    break;
                }
                j += 1;
            }
            match cut {
                Some((at, inner)) => {
                    let (code, comment) = line.split_at(at);
                    let body = comment[3..].trim_end_matches(['\n', '\r']);
                    let text = body
                        .strip_prefix(' ')
                        .unwrap_or(body)
                        .trim_end()
                        .to_string();
                    if inner {
                        inner_docs.push(text);
                    } else {
                        outer.push((lineno, text));
                    }
                    out.push_str(code);
                    for c in comment.chars() {
                        out.push(if c == '\n' || c == '\r' { c } else { ' ' });
                    }
                }
                None => out.push_str(line),
            }
        }
        (out, outer, inner_docs)
    }

    /// Both texts tokenise to the same tokens at the same places (or fail at the same
    /// place), and have the same number of lines and the same last line length.
    fn assert_same_tokens(a: &str, b: &str, src: &str) {
        assert_eq!(a.split('\n').count(), b.split('\n').count(), "{src:?}");
        let (la, lb) = (a.rsplit('\n').next(), b.rsplit('\n').next());
        let chars = |l: Option<&str>| l.map(|l| l.chars().count());
        assert_eq!(chars(la), chars(lb), "the last line {src:?}");
        fn flat(ts: proc_macro2::TokenStream, out: &mut Vec<String>) {
            for t in ts {
                let (s, e) = (t.span().start(), t.span().end());
                out.push(format!("{}:{}-{}:{}", s.line, s.column, e.line, e.column));
                match t {
                    proc_macro2::TokenTree::Group(g) => {
                        out.push(format!("{:?}", g.delimiter()));
                        flat(g.stream(), out);
                    }
                    other => out.push(other.to_string()),
                }
            }
        }
        let lex = |t: &str| match t.parse::<proc_macro2::TokenStream>() {
            Ok(ts) => {
                let mut v = Vec::new();
                flat(ts, &mut v);
                Ok(v)
            }
            Err(e) => {
                let s = e.span().start();
                Err((s.line, s.column))
            }
        };
        assert_eq!(lex(a), lex(b), "{src:?}");
    }

    #[test]
    fn one_pass_scanner_matches_the_line_by_line_reference() {
        let mut inputs: Vec<String> = vec![
            "/// a\r\n/// b\r\nparam a: m = 1;\r\n".into(),
            "/// caf\u{e9} \u{1f697}\nmass x = m; //! inner \u{e9}\n".into(),
            "\"a \\\" /// not\" /// yes\n\"multi\nline /// no\" /// after\n".into(),
            "\"esc at end \\\n/// still string\" /// doc\n".into(),
            "/* /* nested */ /// in block */ /// out\n/* open\n/// in\n*/ /// out2\n".into(),
            "//// four\n// plain /// not\n///\n///   spaced   \n//!\n".into(),
            "/// bare\rcr\nx /// end without newline".into(),
            "/// unterminated /* block\n\"unterminated string /// x\n".into(),
            String::new(),
            "/".into(),
            "//".into(),
            "///".into(),
            "\"a\\".into(),
            "\"\\".into(),
            "/* a *".into(),
            "/* a */".into(),
            "\"é\\".into(),
        ];
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
        for dir in ["models", "tests/bad"] {
            let Ok(rd) = std::fs::read_dir(format!("{root}/{dir}")) else {
                continue;
            };
            for e in rd.flatten() {
                if let Ok(t) = std::fs::read_to_string(e.path()) {
                    inputs.push(t);
                }
            }
        }
        assert!(inputs.len() > 20, "the model files were not found");
        for src in &inputs {
            let (s, d) = strip(src);
            let (rs, outer, inner) = reference_strip(src);
            assert_same_tokens(&s, &rs, src);
            let got: Vec<(u32, String)> =
                d.outer.iter().map(|(l, t)| (*l, t.to_string())).collect();
            assert_eq!(got, outer, "{src:?}");
            assert_eq!(d.inner, inner, "{src:?}");
            let lines = u32::try_from(src.lines().count()).unwrap() + 2;
            for line in 1..=lines {
                let mut parts = Vec::new();
                let mut l = line;
                while l > 1 {
                    l -= 1;
                    match outer.iter().find(|(x, _)| *x == l) {
                        Some((_, t)) => parts.push(t.as_str()),
                        None => break,
                    }
                }
                parts.reverse();
                assert_eq!(
                    d.before(line),
                    parts.join("\n").trim(),
                    "{src:?} line {line}"
                );
            }
        }
    }

    #[test]
    fn strips_doc_comments_and_keeps_columns() {
        let src = "//! Model doc.\n/// First.\n/// Second.\nparam a: m = 1; // plain\n//// not a doc\nmass x = a; /// late\n\"///\" /* /// */\n";
        let (s, d) = strip(src);
        assert_eq!(s.lines().count(), src.lines().count());
        assert_same_tokens(&s, &reference_strip(src).0, src);
        assert_eq!(d.inner, vec!["Model doc."]);
        assert_eq!(d.before(4), "First.\nSecond.");
        assert!(s.contains("param a: m = 1; // plain"));
        assert!(s.contains("//// not a doc"));
        assert_eq!(d.before(7), "late");
        assert!(s.contains("\"///\" /* /// */"));
        assert!(s.starts_with("\n\n\nparam a"));
        assert!(s.contains("mass x = a; \n"));
        assert_eq!(strip("x /// end").0, "x //  end");
    }
}
