//! The JSON layouts documented in `docs/json.md` are the ones the commands print: every
//! `sh` block there is run (in-process), and every key of the table after it must be in the
//! JSON (`a[].b` is key `b` of the first element of list `a`, `a.b` is key `b` of object
//! `a`).

use serde_json::Value;

use crate::common::{root, sprung};

/// `(command line, keys)` of every documented block.
fn documented() -> Vec<(Vec<String>, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("docs/json.md")).unwrap();
    let mut out: Vec<(Vec<String>, Vec<String>)> = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.trim() == "```sh" {
            let cmd = lines.next().unwrap().trim().to_string();
            let args: Vec<String> = cmd.split_whitespace().skip(1).map(String::from).collect();
            out.push((args, Vec::new()));
        } else if let Some(rest) = l.strip_prefix("| `") {
            let key = rest.split('`').next().unwrap().to_string();
            if let Some(last) = out.last_mut() {
                last.1.push(key);
            }
        }
    }
    out
}

fn lookup<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    let mut cur = v;
    for part in key.split('.') {
        let (name, first) = match part.strip_suffix("[]") {
            Some(n) => (n, true),
            None => (part, false),
        };
        cur = cur.get(name)?;
        if first {
            cur = cur.as_array()?.first()?;
        }
    }
    Some(cur)
}

#[test]
fn every_documented_json_key_is_printed() {
    let blocks = documented();
    assert!(blocks.len() >= 7, "{} blocks", blocks.len());
    for (args, keys) in blocks {
        assert!(!keys.is_empty(), "{args:?} documents no key");
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = sprung(&a);
        assert_eq!(out.code, 0, "{args:?}: {}", out.stderr);
        let v: Value =
            serde_json::from_str(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        for k in &keys {
            assert!(
                lookup(&v, k).is_some(),
                "`{k}` is documented for {args:?} but not printed"
            );
        }
        // And the other way round for the top level: nothing printed goes undocumented.
        if let Value::Object(m) = &v {
            let top: Vec<&str> = keys
                .iter()
                .map(|k| k.split(['.', '[']).next().unwrap())
                .collect();
            for printed in m.keys() {
                let derive_symbolic_only = args.first().is_some_and(|c| c == "derive");
                assert!(
                    top.contains(&printed.as_str()) || derive_symbolic_only,
                    "{args:?} prints `{printed}`, which docs/json.md does not list"
                );
            }
        }
    }
}
