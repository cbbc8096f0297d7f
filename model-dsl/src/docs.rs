//! Doc comments, read before tokenising.
//!
//! `proc_macro2` turns every `/// text` into a `#[doc = "text"]` attribute: an escaped
//! string literal, a bracket group and three tokens, which syn then parses back with its
//! full attribute and expression grammar and unescapes again. In a model file, where
//! nearly every line has a doc comment, that round trip was two thirds of the parsing
//! time. So doc comments are taken out here, line by line, and replaced by spaces of the
//! same length (every other token keeps its line and column), then attached to the
//! statement that starts on the next line. Explicit `#[doc = ".."]` attributes still go
//! through syn.

use std::collections::BTreeMap;

/// Doc comment text by line.
#[derive(Debug, Default)]
pub(crate) struct DocLines {
    /// `///` comments: line number -> text.
    outer: BTreeMap<u32, String>,
    /// `//!` comments, in order.
    pub(crate) inner: Vec<String>,
}

impl DocLines {
    /// The doc comment lines directly above `line` (contiguous), joined.
    pub(crate) fn before(&self, line: u32) -> String {
        let mut parts = Vec::new();
        let mut l = line;
        while l > 1 {
            l -= 1;
            match self.outer.get(&l) {
                Some(t) => parts.push(t.as_str()),
                None => break,
            }
        }
        parts.reverse();
        parts.join("\n").trim().to_string()
    }
}

/// Returns the source with `///` and `//!` comments blanked out, and their text.
pub(crate) fn strip(source: &str) -> (String, DocLines) {
    let mut out = String::with_capacity(source.len());
    let mut docs = DocLines::default();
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
                    docs.inner.push(text);
                } else {
                    docs.outer.insert(lineno, text);
                }
                out.push_str(code);
                for c in comment.chars() {
                    out.push(if c == '\n' || c == '\r' { c } else { ' ' });
                }
            }
            None => out.push_str(line),
        }
    }
    (out, docs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_doc_comments_and_keeps_columns() {
        let src = "//! Model doc.\n/// First.\n/// Second.\nparam a: m = 1; // plain\n//// not a doc\nmass x = a; /// late\n\"///\" /* /// */\n";
        let (s, d) = strip(src);
        assert_eq!(s.lines().count(), src.lines().count());
        for (a, b) in s.lines().zip(src.lines()) {
            assert_eq!(a.chars().count(), b.chars().count());
        }
        assert_eq!(d.inner, vec!["Model doc."]);
        assert_eq!(d.before(4), "First.\nSecond.");
        assert!(s.contains("param a: m = 1; // plain"));
        assert!(s.contains("//// not a doc"));
        assert_eq!(d.before(7), "late");
        assert!(s.contains("\"///\" /* /// */"));
    }
}
