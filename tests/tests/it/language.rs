//! The language reference, `docs/language.md`: every ```` ```sprung ```` block in it is a
//! whole model that parses and resolves without errors, every statement has an example
//! under its own heading, and every keyword of the parser (statements, body lines,
//! clauses, output functions, reserved words) and every unit symbol is on the page, so
//! that a keyword added to the parser without documentation fails here.

use crate::common::root;

fn reference() -> String {
    std::fs::read_to_string(root().join("docs/language.md")).unwrap()
}

/// `(heading above it, text)` of every ```` ```sprung ```` block.
fn examples(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut heading = String::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.starts_with('#') {
            heading = l.trim_start_matches('#').trim().to_string();
        } else if l.trim() == "```sprung" {
            let mut body = String::new();
            for l in lines.by_ref() {
                if l.trim() == "```" {
                    break;
                }
                body.push_str(l);
                body.push('\n');
            }
            out.push((heading.clone(), body));
        }
    }
    out
}

#[test]
fn language_examples_are_valid_models() {
    let text = reference();
    let blocks = examples(&text);
    assert!(
        blocks.len() >= sprung_dsl::KEYWORDS.len(),
        "{}",
        blocks.len()
    );
    for (i, (heading, body)) in blocks.iter().enumerate() {
        let file = format!("language.md#{}", i + 1);
        if let Err(d) = sprung_dsl::parse(body, &file) {
            panic!("the example under `{heading}` is not a valid model:\n{d}\n{body}");
        }
    }
    // Every statement has an example under its own heading that uses it.
    for kw in sprung_dsl::KEYWORDS {
        let title = format!("`{kw}`");
        let used = blocks.iter().any(|(h, body)| {
            *h == title
                && body.lines().any(|l| {
                    l.trim_start()
                        .strip_prefix(kw)
                        .is_some_and(|r| r.starts_with([' ', '=', ';']))
                })
        });
        assert!(used, "no example of `{kw}` under a heading `### {title}`");
    }
}

#[test]
fn language_reference_documents_every_keyword() {
    let text = reference();
    let all = sprung_dsl::all_keywords();
    // The lists the parser reads, together.
    for list in [
        sprung_dsl::KEYWORDS,
        sprung_dsl::BODY_KEYWORDS,
        sprung_dsl::CLAUSE_KEYWORDS,
        sprung_dsl::OUTPUT_FUNCTIONS,
        sprung_dsl::RESERVED,
    ] {
        assert!(list.iter().all(|w| all.contains(w)), "{list:?}");
    }
    let missing: Vec<&str> = all
        .iter()
        .copied()
        .filter(|w| !text.contains(&format!("`{w}`")))
        .collect();
    assert!(missing.is_empty(), "undocumented keywords: {missing:?}");
    for f in sprung_dsl::OUTPUT_FUNCTIONS {
        assert!(
            text.contains(&format!("| `{f}(..)` |")),
            "`{f}` has no row in the output table"
        );
    }
    let units: Vec<&str> = sprung_dsl::units::UNIT_SYMBOLS
        .iter()
        .map(|(s, _)| *s)
        .filter(|s| !text.contains(&format!("| `{s}` |")))
        .collect();
    assert!(units.is_empty(), "undocumented unit symbols: {units:?}");
}

/// Each reserved word is refused as a name, with the one list in the message.
#[test]
fn every_reserved_word_is_refused_with_the_whole_list() {
    for w in sprung_dsl::RESERVED {
        let src = format!("model r;\nparam {w}: m = 1;\nmass x = 1;\nspring s: x -- ground = 1;\n");
        let e = sprung_dsl::parse(&src, "r.sprung").unwrap_err();
        let d = e.errors().next().unwrap();
        assert_eq!(d.loc.map(|l| (l.line, l.col)), Some((2, 7)), "{w}: {e}");
        assert!(
            d.message.starts_with(&format!("`{w}` is reserved")),
            "{w}: {}",
            d.message
        );
        for r in sprung_dsl::RESERVED {
            assert!(
                d.message.contains(&format!("`{r}`")),
                "{r} missing: {}",
                d.message
            );
        }
    }
}

/// The parser's and the resolver's messages about output functions list the one list.
#[test]
fn output_function_messages_list_every_function() {
    for (src, at) in [
        ("model o;\nmass x = 1;\noutput a accel(x);\n", (3, 10)),
        // At the `=`: the statement ends too early after it.
        ("model o;\nmass x = 1;\noutput a = ;\n", (3, 10)),
        ("model o;\nmass x = 1;\noutput a = speed(x);\n", (3, 12)),
    ] {
        let e = sprung_dsl::parse(src, "o.sprung").unwrap_err();
        let d = e.errors().next().unwrap();
        assert_eq!(d.loc.map(|l| (l.line, l.col)), Some(at), "{e}");
        for f in sprung_dsl::OUTPUT_FUNCTIONS {
            assert!(d.message.contains(f), "`{f}` missing: {}", d.message);
        }
    }
}
