//! Emitted modules are compiled, not only parsed: an adversarial corpus of names and
//! sizes and random models from the proptest generator, each either refused with a
//! located error at its declaration, or emitted and compiled by `rustc` in a
//! `#![no_std]`, `#![deny(warnings)]` crate that includes it in a *private* module (the
//! strictest place for dead-code and unused-import warnings).
//!
//! The corpus: every emitted item and method name ([`sprung_codegen::emit::api::ALL`]), every
//! Rust keyword and prelude name, a raw identifier, one-letter and 200-character names,
//! each used as the model name, a base parameter, a derived parameter and an output; a
//! 1-DOF model and a 32-DOF chain; 24 random models. Nonlinear models too: every name as
//! a parameter of a stop's gap on a quarter car with a lift-off tyre, and 24 random
//! nonlinear models ([`nonlinear_text`]: bodies with points and a centre of gravity that
//! may be offset, wheels, gravity, lift-off tyres with and without damping, bump and
//! rebound stops, asymmetric and tabulated dampers, `load`, `force` and acceleration
//! outputs).

use std::path::Path;

use sprung_codegen::emit::{api, Options, Precision};

/// One case: the text, and the line of the name under test (where a refusal must point).
struct Case {
    text: String,
    line: Option<usize>,
}

/// A nonlinear quarter-wheel: gravity, a lift-off tyre and its load.
const NL_BASE: &str = "param m: kg = 2;\nparam k: N/m = 800;\nparam g: m/s^2 = 9.81;\ngravity = g;\nmass x = m;\nroad y;\ntyre t: x -- y = k, liftoff;\noutput acc = accel(x);\noutput ld = load(t);\n";

/// A random nonlinear model from a stream of draws. Every coordinate is held by springs
/// or tyres, so that the static equilibrium under gravity is unique.
fn nonlinear_text(v: &[u32]) -> String {
    let mut i = 0;
    let mut pick = |n: usize| {
        let x = v.get(i).copied().unwrap_or(0);
        i += 1;
        x as usize % n.max(1)
    };
    let mut uniq = 0;
    let mut val = |f: usize, lo: f64, hi: f64| {
        uniq += 1;
        format!(
            "{:.3}{:04}",
            lo + (f % 1000) as f64 / 1000.0 * (hi - lo),
            uniq
        )
    };
    let mut text = String::from("model nl;\nparam g: m/s^2 = 9.81;\ngravity = g;\n");
    let mut np = 0;
    let mut param = |text: &mut String, unit: &str, value: String| {
        np += 1;
        text.push_str(&format!("param p{np}: {unit} = {value};\n"));
        format!("p{np}")
    };
    let mut ends: Vec<String> = Vec::new();
    let mut held: Vec<String> = Vec::new();
    if pick(3) > 0 {
        let dofs = 1 + pick(7);
        let m = param(&mut text, "kg", val(pick(1000), 200.0, 1500.0));
        let mut b = format!("body b {{\n    mass {m};\n    heave h;\n");
        if pick(3) == 0 {
            b.push_str(&format!(
                "    cg at ({}, {});\n",
                val(pick(1000), -0.2, 0.2),
                val(pick(1000), -0.1, 0.1)
            ));
        }
        if dofs & 2 != 0 {
            let ix = param(&mut text, "kg*m^2", val(pick(1000), 100.0, 800.0));
            b.push_str(&format!("    roll r, inertia {ix};\n"));
        }
        if dofs & 4 != 0 {
            let iy = param(&mut text, "kg*m^2", val(pick(1000), 500.0, 3000.0));
            b.push_str(&format!("    pitch t, inertia {iy};\n"));
        }
        for (k, (sx, sy)) in [("", ""), ("-", ""), ("", "-"), ("-", "-")]
            .iter()
            .enumerate()
        {
            let x = val(pick(1000), 0.5, 1.8);
            let y = val(pick(1000), 0.4, 0.9);
            b.push_str(&format!("    point c{k} at ({sx}{x}, {sy}{y});\n"));
            held.push(format!("b.c{k}"));
        }
        b.push_str("}\n");
        text.push_str(&b);
    }
    let nm = 1 + pick(3);
    let nr = 1 + pick(2);
    for r in 0..nr {
        text.push_str(&format!("road y{r};\n"));
    }
    let mut tyres = Vec::new();
    let mut elems: Vec<String> = Vec::new();
    for w in 0..nm {
        let m = param(&mut text, "kg", val(pick(1000), 20.0, 80.0));
        text.push_str(&format!("mass x{w} = {m};\n"));
        let kt = param(&mut text, "N/m", val(pick(1000), 1e5, 3e5));
        let damp = if pick(3) == 0 {
            let c = param(&mut text, "N*s/m", val(pick(1000), 50.0, 500.0));
            format!(", damping {c}")
        } else {
            String::new()
        };
        let lift = if pick(4) > 0 { ", liftoff" } else { "" };
        text.push_str(&format!(
            "tyre w{w}: x{w} -- y{} = {kt}{damp}{lift};\n",
            w % nr
        ));
        tyres.push((format!("w{w}"), !lift.is_empty()));
        ends.push(format!("x{w}"));
    }
    // Every body point on a spring to a wheel or the ground.
    for (k, pt) in held.iter().enumerate() {
        let ks = param(&mut text, "N/m", val(pick(1000), 1e4, 4e4));
        let to = if pick(2) == 0 {
            ends[k % nm].clone()
        } else {
            "ground".to_string()
        };
        text.push_str(&format!("spring s{k}: {pt} -- {to} = {ks};\n"));
    }
    ends.extend(held.iter().cloned());
    for e in 0..1 + pick(6) {
        let a = ends[pick(ends.len())].clone();
        let others: Vec<&String> = ends
            .iter()
            .filter(|b| **b != a && !(a.starts_with("b.") && b.starts_with("b.")))
            .collect();
        let b = if others.is_empty() || pick(4) == 0 {
            "ground".to_string()
        } else {
            others[pick(others.len())].clone()
        };
        match pick(4) {
            0 | 1 => {
                let kind = if pick(2) == 0 {
                    "compression"
                } else {
                    "extension"
                };
                let gap = param(&mut text, "m", val(pick(1000), 0.0, 0.08));
                let k = param(&mut text, "N/m", val(pick(1000), 5e4, 3e5));
                text.push_str(&format!("stop n{e}: {a} -- {b}, {kind} {gap} = {k};\n"));
            }
            2 => {
                let c = param(&mut text, "N*s/m", val(pick(1000), 500.0, 1500.0));
                let r = param(&mut text, "N*s/m", val(pick(1000), 1500.0, 3500.0));
                text.push_str(&format!(
                    "damper n{e}: {a} -- {b} = compression {c}, rebound {r};\n"
                ));
            }
            _ => {
                let (v1, f1) = (1 + pick(9), 100 + pick(900));
                let (v2, f2) = (1 + pick(9), 100 + pick(900));
                text.push_str(&format!(
                    "damper n{e}: {a} -- {b} = table [(-{v1}, -{f1}), (0, 0), (0.{v2}, {f2}), ({v2}, {})];\n",
                    f2 + 50 + pick(500)
                ));
            }
        }
        elems.push(format!("n{e}"));
    }
    text.push_str("output a0 = accel(x0);\n");
    for (t, lift) in &tyres {
        if *lift || pick(2) == 0 {
            text.push_str(&format!("output l_{t} = load({t});\n"));
        }
    }
    for n in &elems {
        if pick(2) == 0 {
            text.push_str(&format!("output f_{n} = force({n});\n"));
        }
    }
    text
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
        v.push(Case {
            text: format!(
                "model t;\n{NL_BASE}param {name}: m = 0.05;\nstop st: x -- y, compression {name} = k;\n"
            ),
            line: Some(11),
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
        v.push(Case {
            text: nonlinear_text(&draws),
            line: None,
        });
    }
    v
}

/// `rustc` (`RUSTC` when set), for the tests that compile emitted code: this one and the
/// examples of `docs/emitted-api.md` (`emitted_api.rs`).
pub(crate) fn rustc() -> std::process::Command {
    std::process::Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
}

#[test]
fn emitted_modules_compile_or_are_refused_at_the_declaration() {
    let dir = std::env::temp_dir().join(format!("sprung-emit-compile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut lib = String::from("#![no_std]\n#![deny(warnings)]\n#![forbid(unsafe_code)]\n");
    let (mut emitted, mut refused, mut nonlinear) = (0, 0, 0);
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
        let model = match sprung_dsl::parse(&case.text, &file) {
            Ok(m) => m,
            Err(d) => {
                refusal(d.render());
                refused += 1;
                continue;
            }
        };
        let d = sprung_codegen::lower(&model)
            .unwrap_or_else(|e| panic!("case {k}: {e}\n{}", case.text));
        let precision = [Precision::Both, Precision::F32, Precision::F64][k % 3];
        match sprung_codegen::emit::module(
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
                nonlinear += usize::from(!d.nl.is_empty());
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
        emitted > 250 && refused > 200 && nonlinear > 60,
        "{emitted} emitted ({nonlinear} nonlinear), {refused} refused"
    );
    let lib_path = dir.join("lib.rs");
    std::fs::write(&lib_path, &lib).unwrap();
    let out = rustc()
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
