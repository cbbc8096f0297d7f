//! Emitted modules are compiled, not only parsed: an adversarial corpus of names and
//! sizes and random models from the proptest generator, each either refused with a
//! located error at its declaration, or emitted and compiled by `rustc` in a
//! `#![no_std]`, `#![deny(warnings)]` crate that includes it in a *private* module (the
//! strictest place for dead-code and unused-import warnings).
//!
//! The corpus: every emitted item and method name ([`codegen::emit::api::ALL`]), every
//! Rust keyword and prelude name, a raw identifier, one-letter and 200-character names,
//! each used as the model name, a base parameter, a derived parameter and an output; a
//! 1-DOF model and a 32-DOF chain; 24 random models.

use std::path::Path;

use codegen::emit::{api, Options, Precision};

/// One case: the text, and the line of the name under test (where a refusal must point).
struct Case {
    text: String,
    line: Option<usize>,
}

const BASE: &str = "param m: kg = 2;\nparam k: N/m = 800;\nmass x = m;\nroad y;\ntyre t: x -- y = k;\noutput acc = accel(x);\n";

fn corpus() -> Vec<Case> {
    let mut names: Vec<String> = api::ALL.iter().map(|(n, _)| n.to_string()).collect();
    names.extend(api::KEYWORDS.iter().map(|s| s.to_string()));
    names.extend(api::PRELUDE.iter().map(|s| s.to_string()));
    names.extend(["r#type", "q", "Q", "_x"].map(String::from));
    names.push(format!("p{}", "a".repeat(199)));
    let mut v = Vec::new();
    for name in &names {
        v.push(Case {
            text: format!("model {name};\n{BASE}"),
            line: Some(1),
        });
        v.push(Case {
            text: format!("model t;\n{BASE}param {name}: N/m = 5;\nspring s: x -- y = {name};\n"),
            line: Some(8),
        });
        v.push(Case {
            text: format!(
                "model t;\n{BASE}param {name}: N/m = 2 * k;\nspring s: x -- y = {name};\n"
            ),
            line: Some(8),
        });
        v.push(Case {
            text: format!("model t;\n{BASE}output {name} = disp(x);\n"),
            line: Some(8),
        });
    }
    // One degree of freedom, no road, no output.
    v.push(Case {
        text: "model one;\nparam m: kg = 1;\nparam k: N/m = 1;\nmass x = m;\nspring s: x -- ground = k;\n".into(),
        line: None,
    });
    // A chain of 32 masses on a road, every mass with an output.
    let mut chain = String::from("model chain;\nroad y;\n");
    for i in 0..32 {
        chain.push_str(&format!("param m{i}: kg = {};\nparam k{i}: N/m = {};\nparam c{i}: N*s/m = {};\nmass x{i} = m{i};\noutput a{i} = accel(x{i});\n", 10 + i, 1000 + 37 * i, 20 + i));
        let below = if i == 0 {
            "y".to_string()
        } else {
            format!("x{}", i - 1)
        };
        let kind = if i == 0 { "tyre" } else { "spring" };
        chain.push_str(&format!(
            "{kind} s{i}: x{i} -- {below} = k{i};\ndamper d{i}: x{i} -- {below} = c{i};\n"
        ));
    }
    v.push(Case {
        text: chain,
        line: None,
    });
    for seed in 0..24u32 {
        let draws: Vec<u32> = (0..400u32)
            .map(|i| {
                seed.wrapping_mul(2_654_435_761)
                    .wrapping_add(i.wrapping_mul(40_503))
                    ^ (i << 7)
            })
            .collect();
        v.push(Case {
            text: crate::random_models::model_text(&draws),
            line: None,
        });
    }
    v
}

#[test]
fn emitted_modules_compile_or_are_refused_at_the_declaration() {
    let dir = std::env::temp_dir().join(format!("sprung-emit-compile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut lib = String::from("#![no_std]\n#![deny(warnings)]\n#![forbid(unsafe_code)]\n");
    let (mut emitted, mut refused) = (0, 0);
    for (k, case) in corpus().into_iter().enumerate() {
        let file = format!("case{k}.sprung");
        let refusal = |msg: String| {
            let line = case
                .line
                .unwrap_or_else(|| panic!("case {k} refused:\n{msg}\n{}", case.text));
            let at = format!("{file}:{line}:");
            assert!(
                msg.contains(&at),
                "case {k}: refusal not at line {line}:\n{msg}\n{}",
                case.text
            );
            assert!(msg.contains("^"), "case {k}: no caret:\n{msg}");
        };
        let model = match model_dsl::parse(&case.text, &file) {
            Ok(m) => m,
            Err(d) => {
                refusal(d.render());
                refused += 1;
                continue;
            }
        };
        let d = codegen::lower(&model).unwrap_or_else(|e| panic!("case {k}: {e}\n{}", case.text));
        let precision = [Precision::Both, Precision::F32, Precision::F64][k % 3];
        match codegen::emit::module(
            &d,
            &Options {
                precision,
                sample_time: None,
            },
        ) {
            Ok(text) => {
                let path = dir.join(format!("m{k}.rs"));
                std::fs::write(&path, text).unwrap();
                lib.push_str(&format!(
                    "mod m{k} {{\n    include!({:?});\n}}\n",
                    path.display().to_string()
                ));
                emitted += 1;
            }
            Err(e) => {
                assert!(e.is_located(), "case {k}: not located: {e}");
                refusal(e.to_string());
                refused += 1;
            }
        }
    }
    // The corpus really has both kinds (a refusal of everything would prove nothing).
    assert!(
        emitted > 200 && refused > 150,
        "{emitted} emitted, {refused} refused"
    );
    let lib_path = dir.join("lib.rs");
    std::fs::write(&lib_path, &lib).unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = std::process::Command::new(rustc)
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "lib",
            "--emit=metadata",
            "--crate-name",
            "emitted",
        ])
        .arg("-o")
        .arg(dir.join("libemitted.rmeta"))
        .arg(&lib_path)
        .output()
        .expect("rustc runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{emitted} emitted modules do not compile:\n{}",
        &stderr[..stderr.len().min(6000)]
    );
    assert!(stderr.trim().is_empty(), "warnings:\n{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = Path::new(&lib_path);
}
