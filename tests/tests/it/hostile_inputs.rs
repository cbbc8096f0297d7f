//! Hostile inputs through the CLI (issue 27): literals in front of deep nesting, sizes
//! that would not fit in memory, road paths that are not files, road CSVs that read
//! wrong. Each case is refused with a message and an exit code, before anything large is
//! allocated or anything blocking is opened; none may hang, abort or print a wrong road.

use std::path::Path;

use crate::common::{scratch, sprung};

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Runs `sprung` and expects exit `code` with `want` in its standard error.
fn refused(args: &[&str], code: u8, want: &str) -> String {
    let out = sprung(args);
    assert_eq!(out.code, code, "sprung {args:?}: {}", out.stderr);
    assert!(
        out.stdout.is_empty(),
        "sprung {args:?} printed {}",
        out.stdout
    );
    assert!(
        out.stderr.contains(want),
        "sprung {args:?}: expected `{want}` in\n{}",
        out.stderr
    );
    out.stderr
}

#[test]
fn literals_before_deep_nesting_are_refused_not_overflowed() {
    let d = scratch("hostile", "deep");
    let levels = 100_000;
    // The probe's input, and its kin: a literal in front of the parentheses hid them from
    // the old raw-text scan, and the parser overflowed the stack (exit 134).
    for lit in ["'\"'", "b'\"'", "r\"\\\"", "br#\"\"\"#", "'a"] {
        let text = format!(
            "output z = {lit} {}1{} {lit};\n",
            "(".repeat(levels),
            ")".repeat(levels)
        );
        let p = d.join("deep.sprung");
        std::fs::write(&p, &text).expect("model");
        let path = s(&p);
        let col = "output z = ".len() + lit.len() + 1 + 73;
        // On a small stack, so that a recursion over the levels would overflow here.
        let err = std::thread::Builder::new()
            .stack_size(512 * 1024)
            .spawn(move || refused(&["derive", &path], 1, "nested too deeply"))
            .expect("spawns")
            .join()
            .expect("no overflow");
        assert!(
            err.contains(&format!("deep.sprung:1:{col}: error:")),
            "{lit}: {err}"
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn sizes_are_refused_before_they_are_allocated() {
    // `as usize` saturated and `+ 1` wrapped: a header alone, exit 0.
    refused(
        &["road", "step:0.1", "--length", "1e19"],
        1,
        "error: --length 1e19 --dx 0.05: 200000000000000000001 points; expected at most 2e7",
    );
    // The random road was realised over the whole run (5.6e10 harmonics) before the
    // step limit was checked.
    for cmd in ["comfort", "simulate"] {
        refused(
            &[
                cmd,
                "models/qcm.sprung",
                "--road",
                "iso8608:C",
                "--duration",
                "1e9",
                "--dt",
                "0.002",
            ],
            1,
            "--duration 1e9 --dt 0.002: 5e11 steps; expected at least one and at most 50000000 steps",
        );
    }
    // The frequency grid was allocated before its bound was checked.
    refused(
        &[
            "frf",
            "models/qcm.sprung",
            "--input",
            "y",
            "--output",
            "xs",
            "--points",
            "1000000000000000000",
        ],
        2,
        "--points 1000000000000000000: expected at most 100000",
    );
}

#[test]
fn road_paths_that_are_not_regular_files_are_refused_unopened() {
    let d = scratch("hostile", "paths");
    // A FIFO: opening it would block this test forever; it is refused on its metadata.
    let fifo = d.join("road.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|st| st.success()), "mkfifo");
    refused(
        &["road", &format!("file:{}", s(&fifo))],
        1,
        &format!(
            "error: {}: is a FIFO (named pipe), not a file; expected a CSV file with `x,z` columns",
            s(&fifo)
        ),
    );
    refused(
        &[
            "simulate",
            "models/qcm.sprung",
            "--road",
            &format!("file:{}", s(&fifo)),
        ],
        1,
        "is a FIFO (named pipe), not a file",
    );
    refused(
        &["road", &format!("file:{}", s(&d))],
        1,
        &format!("{}: is a folder, not a file", s(&d)),
    );
    // Larger than 256 MiB, made sparse: no disk is used, nothing is read.
    let big = d.join("big.csv");
    let f = std::fs::File::create(&big).expect("big");
    f.set_len((256 << 20) + 1).expect("sparse");
    refused(
        &["road", &format!("file:{}", s(&big))],
        1,
        "big.csv: 268435457 bytes; expected a road profile of at most 268435456 bytes (256 MiB)",
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn road_csvs_read_right_or_refuse_at_the_line() {
    let d = scratch("hostile", "csv");
    let p = d.join("road.csv");
    let spec = format!("file:{}", s(&p));
    let road = |text: &[u8], extra: &[&str]| {
        std::fs::write(&p, text).expect("csv");
        let mut args = vec!["road", spec.as_str(), "--length", "2", "--dx", "1"];
        args.extend_from_slice(extra);
        sprung(&args)
    };
    // A byte-order mark: the header is a header, and the road is the file's.
    let out = road("\u{feff}x,z\n0,0.5\n2,0.25\n".as_bytes(), &[]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.stdout, "x,z\n0,0.5\n1,0.375\n2,0.25\n");
    // Without a header, the first row is a point.
    let out = road(b"0,0.5\n2,0.25\n", &[]);
    assert_eq!(out.stdout, "x,z\n0,0.5\n1,0.375\n2,0.25\n");
    for (text, want) in [
        (&b"x;z\n0,5;0,01\n1,5;0,02\n"[..], "road.csv:2:1: `0,5` has a decimal comma; write `0.5`; expected two numbers `x,z` (m), found `0,5;0,01`"),
        (b"0,5,0,01\n1,5,0,02\n", "road.csv:1:1: four whole numbers, as if written with decimal commas; write `0.5,0.01`"),
        (b"0.O,0.5\n1,0.1\n2,0\n", "road.csv:1:1: `0.O` is not a number"),
        (b"x,z\n0,0\n1,0.1,7\n", "road.csv:3:7: a third field `7`"),
    ] {
        std::fs::write(&p, text).expect("csv");
        refused(&["road", &spec], 1, want);
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn file_specs_take_the_keys_the_help_lists() {
    let d = scratch("hostile", "keys");
    // A path holding a comma, then the keys.
    let p = d.join("a,b.csv");
    std::fs::write(&p, "x,z\n0,0\n1,0.1\n").expect("csv");
    let out = sprung(&[
        "road",
        &format!("file:{},x0=2", s(&p)),
        "--length",
        "3",
        "--dx",
        "1",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(out.stdout, "x,z\n0,0\n1,0\n2,0\n3,0.1\n");
    // One track: `road` prints the track the spec is on.
    let out = sprung(&[
        "road",
        &format!("file:{},track=left", s(&p)),
        "--length",
        "1",
        "--dx",
        "1",
    ]);
    assert_eq!(out.stdout, "x,z\n0,0\n1,0.1\n", "{}", out.stderr);
    let out = sprung(&[
        "simulate",
        "models/qcm.sprung",
        "--road",
        &format!("file:{},x0=1,track=right", s(&p)),
        "--duration",
        "0.1",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn road_help_lists_every_kind_and_its_keys() {
    let out = sprung(&["road", "--help"]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let help = out.stdout;
    for k in sprung_analysis::road::KINDS {
        for n in k.names {
            assert!(
                help.contains(&format!("{n}:")) || help.contains(&format!("  {n}\n")),
                "{n}: {help}"
            );
        }
        // clap may wrap the long help; compare word by word.
        let words = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(
            words(&help).contains(&words(k.keys)),
            "{}: {help}",
            k.names[0]
        );
    }
    assert!(help.contains("track=left|right|both"), "{help}");
    assert!(help.contains("decimal comma"), "{help}");
}

/// The body of the fuzz target (`fuzz/src/pipeline.rs`), the one definition the target
/// and this test run.
mod fuzz_pipeline {
    include!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fuzz/src/pipeline.rs"
    ));
}

/// The entries of a libFuzzer dictionary: `"..."` lines with `\\`, `\"` and `\xNN`.
fn dictionary(text: &str) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for line in text.lines().map(str::trim) {
        let Some(body) = line.strip_prefix('"').and_then(|l| l.strip_suffix('"')) else {
            assert!(line.is_empty() || line.starts_with('#'), "bad line {line}");
            continue;
        };
        let (mut bytes, mut it) = (Vec::new(), body.bytes());
        while let Some(b) = it.next() {
            if b != b'\\' {
                bytes.push(b);
                continue;
            }
            match it.next() {
                Some(b'x') => {
                    let hex: Vec<u8> = it.by_ref().take(2).collect();
                    let hex = std::str::from_utf8(&hex).expect("hex");
                    bytes.push(u8::from_str_radix(hex, 16).expect("hex escape"));
                }
                Some(c) => bytes.push(c),
                None => panic!("trailing backslash in {line}"),
            }
        }
        out.push(bytes);
    }
    out
}

#[test]
fn fuzz_seeds_and_dictionary_run_through_the_fuzz_targets_body() {
    let root = crate::common::root().join("fuzz");
    let dict = dictionary(&std::fs::read_to_string(root.join("pipeline.dict")).expect("dict"));
    assert!(dict.len() > 100, "{}", dict.len());
    let mut inputs: Vec<Vec<u8>> = Vec::new();
    let mut seeds: Vec<_> = std::fs::read_dir(root.join("seeds"))
        .expect("seeds")
        .map(|e| e.expect("entry").path())
        .collect();
    seeds.sort();
    for p in &seeds {
        inputs.push(std::fs::read(p).expect("seed"));
    }
    // Every token as a parameter's value, and in front of nesting past the limit.
    let qcm = std::fs::read_to_string(crate::common::model_path("qcm.sprung")).expect("qcm");
    for tok in &dict {
        let tok = String::from_utf8_lossy(tok);
        inputs.push(qcm.replace("= 21000;", &format!("= {tok};")).into_bytes());
        inputs.push(
            format!(
                "output z = {tok} {}1{};\n",
                "(".repeat(200),
                ")".repeat(200)
            )
            .into_bytes(),
        );
    }
    // The extreme numbers: refused at their place, or accepted with finite numbers (the
    // body asserts that every matrix it gets is finite).
    for (v, refused) in [
        ("1e999", true),
        ("1e-999", true),
        (&"9".repeat(450)[..], true),
        ("4.9e-324", false),
        ("-0", false),
    ] {
        let text = qcm.replace("= 21000;", &format!("= {v};"));
        let r = sprung_dsl::parse(&text, "qcm.sprung");
        if refused {
            let d = r.expect_err(v);
            let e = d.errors().next().expect("an error");
            assert_eq!(e.loc.map(|l| l.line), Some(10), "{v}: {}", d.render());
        }
    }
    let n = inputs.len();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            for input in &inputs {
                fuzz_pipeline::run(input);
            }
            // Every extreme value on every parameter of every reference model, as the
            // body sets one from an input's bytes.
            for name in ["qcm.sprung", "hcm.sprung", "fcm-nonlinear.sprung"] {
                let text = std::fs::read_to_string(crate::common::model_path(name)).expect("model");
                let model = sprung_dsl::parse(&text, name).expect("parses");
                let ir = sprung_codegen::lower(&model).expect("derives");
                for p in &model.params {
                    for &x in fuzz_pipeline::EXTREMES {
                        fuzz_pipeline::values(&model, &ir.derivation, &[(p.name.clone(), x)]);
                    }
                }
            }
        })
        .expect("spawns")
        .join()
        .expect("no input panics the pipeline");
    assert!(n > 2 * dict.len());
}
