//! sprung-build as a build script uses it: located errors, overrides, precisions, duplicate
//! names, rewriting only what changed, the `cargo:` lines; and the README's example crate,
//! which must be the files of `examples/firmware/` exactly.

use std::path::{Path, PathBuf};

use sprung_build::{Config, Error, Precision};

/// A fresh folder under Cargo's temporary folder for integration tests.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sprung-build-{name}"));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn qcm() -> PathBuf {
    root().join("models/qcm.sprung")
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_bad_model_gives_a_located_message_with_the_caret() {
    let dir = scratch("bad");
    let bad = write(
        &dir,
        "bad.sprung",
        "model bad;\nparam m: kg = 10;\nparam k: N/m = 1000;\nmass x = mass_of_x;\nspring s: x -- ground = k;\n",
    );
    let out = dir.join("out");
    let e = Config::new().out_dir(&out).write(&[&bad]).unwrap_err();
    assert!(matches!(e, Error::Model(_)), "{e}");
    let text = e.to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with(&format!("{}:4:10: error: ", bad.display())),
        "{text}"
    );
    assert!(lines[0].contains("mass_of_x"), "{text}");
    assert_eq!(lines[1], "  |");
    assert_eq!(lines[2], "4 | mass x = mass_of_x;");
    assert_eq!(lines[3], "  |          ^^^^^^^^^");
    // The problems as values: the place is read from them, never from the text.
    let Error::Model(m) = &e else { unreachable!() };
    assert_eq!(m.file(), bad.display().to_string());
    let problems = m.problems();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].error);
    assert_eq!((problems[0].line, problems[0].column), (Some(4), Some(10)));
    assert!(lines[0].ends_with(&problems[0].message), "{text}");
    // `Debug` is the structure, not the message; `source` is the model's problems.
    let debug = format!("{e:?}");
    assert_ne!(debug, text);
    assert!(debug.starts_with("Model(ModelError { file: "), "{debug}");
    assert!(debug.contains("line: Some(4), column: Some(10)"), "{debug}");
    let source = std::error::Error::source(&e).expect("a source");
    assert_eq!(source.to_string(), text);
    // Nothing was written.
    assert!(!out.exists());
    // A missing file names the file.
    let missing = dir.join("missing.sprung");
    let e = Config::new().emit(&missing).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}: error: ", missing.display())),
        "{e}"
    );
}

#[test]
fn overrides_change_the_emitted_defaults() {
    let plain = Config::new().emit(qcm()).unwrap();
    assert!(plain.text.contains("ks: 21000.0,"), "{}", plain.text);
    let set = Config::new()
        .set("ks", 25000.0)
        .set("ms", 550.0)
        .emit(qcm())
        .unwrap();
    assert!(set.text.contains("ks: 25000.0,"));
    assert!(set.text.contains("ms: 550.0,"));
    assert!(!set.text.contains("ks: 21000.0,"));
    // The same text as `sprung codegen --set`, which emits through the same pipeline.
    let model = sprung_dsl::load(&qcm())
        .unwrap()
        .with_defaults(&[("ks".into(), 25000.0), ("ms".into(), 550.0)])
        .unwrap();
    let d = sprung_codegen::lower(&model).unwrap();
    let want = sprung_codegen::emit::module(&d, &sprung_codegen::emit::Options::default()).unwrap();
    assert_eq!(set.text, want);
    // A later `set` of the same name wins.
    let twice = Config::new()
        .set("ks", 1.0)
        .set("ks", 25000.0)
        .set("ms", 550.0)
        .emit(qcm())
        .unwrap();
    assert_eq!(twice.text, want);
}

#[test]
fn bad_overrides_are_refused() {
    let file = qcm().display().to_string();
    let e = Config::new().set("ms", -5.0).emit(qcm()).unwrap_err();
    assert!(matches!(e, Error::Model(_)));
    let text = e.to_string();
    assert!(text.starts_with(&format!("{file}:")), "{text}");
    assert!(text.contains("ms"), "{text}");
    // A build script has no `--set` flag: the message names the override as what it is.
    let e = Config::new().set("nope", 1.0).emit(qcm()).unwrap_err();
    assert!(
        e.to_string().starts_with(&format!(
            "{file}: error: the parameter override nope=1: unknown parameter `nope`"
        )),
        "{e}"
    );
    let e = Config::new().set("ks", f64::NAN).emit(qcm()).unwrap_err();
    assert!(
        e.to_string()
            .contains("the parameter override ks=NaN: expected a finite number"),
        "{e}"
    );
    // A derived parameter is computed, not set.
    let fcm = root().join("models/fcm.sprung");
    let e = Config::new().set("w", 2.0).emit(&fcm).unwrap_err();
    assert!(
        e.to_string()
            .contains("the parameter override w=2: `w` is derived"),
        "{e}"
    );
    assert!(!e.to_string().contains("--set"), "{e}");
    // Through `write`, nothing is written.
    let out = scratch("bad-override");
    let e = Config::new()
        .set("ms", 0.0)
        .out_dir(&out)
        .write(&[qcm()])
        .unwrap_err();
    assert!(matches!(e, Error::Model(_)), "{e}");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
}

#[test]
fn precision_and_sample_time_options() {
    let only32 = Config::new().precision(Precision::F32).emit(qcm()).unwrap();
    assert!(!only32.text.contains("pub mod f64"));
    assert!(only32.text.contains("pub mod f32"));
    assert!(only32.text.contains("pub use self::f32::"));
    let only64 = Config::new().precision(Precision::F64).emit(qcm()).unwrap();
    assert!(only64.text.contains("pub mod f64"));
    assert!(!only64.text.contains("pub mod f32"));
    let both = Config::new().emit(qcm()).unwrap();
    assert!(both.text.contains("pub mod f64") && both.text.contains("pub mod f32"));

    let slow = Config::new().sample_time(0.002).emit(qcm()).unwrap();
    assert!(
        slow.text.contains("pub const SAMPLE_TIME: Real = 0.002;"),
        "{}",
        slow.text
    );
    assert!(both.text.contains("pub const SAMPLE_TIME: Real = 0.001;"));
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let e = Config::new().sample_time(dt).emit(qcm()).unwrap_err();
        assert!(matches!(e, Error::SampleTime(_)), "{e}");
        assert!(e.to_string().starts_with("error: sample time"), "{e}");
    }
}

#[test]
fn two_files_with_one_model_name_are_refused() {
    let dir = scratch("duplicate");
    let text = std::fs::read_to_string(qcm()).unwrap();
    let a = write(&dir, "a.sprung", &text);
    let b = write(&dir, "b.sprung", &text);
    let out = dir.join("out");
    let e = Config::new().out_dir(&out).write(&[&a, &b]).unwrap_err();
    assert!(matches!(e, Error::DuplicateModel { .. }));
    assert_eq!(
        e.to_string(),
        format!(
            "{}: error: model `qcm` is already declared by {}: expected one model name per file, each compiled to `qcm.rs`",
            b.display(),
            a.display()
        )
    );
    assert!(!out.exists(), "nothing is written");
}

#[test]
fn files_are_rewritten_only_when_changed_and_only_owned_files_are_touched() {
    let out = scratch("rewrite");
    let other = write(&out, "other.rs", "// not ours\n");
    let hcm = root().join("models/hcm.sprung");
    let first = Config::new()
        .out_dir(&out)
        .write(&[qcm(), hcm.clone()])
        .unwrap();
    assert_eq!(first.files.len(), 2);
    assert!(first.files.iter().all(|f| f.changed));
    assert_eq!(first.files[0].path, out.join("qcm.rs"));
    assert_eq!(first.files[1].path, out.join("hcm.rs"));
    for f in &first.files {
        assert_eq!(std::fs::read_to_string(&f.path).unwrap(), f.emitted.text);
    }
    let again = Config::new()
        .out_dir(&out)
        .write(&[qcm(), hcm.clone()])
        .unwrap();
    assert!(again.files.iter().all(|f| !f.changed));
    // A file edited behind our back is written again; an unchanged one is left alone.
    std::fs::write(out.join("qcm.rs"), "// edited\n").unwrap();
    let third = Config::new().out_dir(&out).write(&[qcm(), hcm]).unwrap();
    assert!(third.files[0].changed);
    assert!(!third.files[1].changed);
    assert_eq!(
        std::fs::read_to_string(out.join("qcm.rs")).unwrap(),
        third.files[0].emitted.text
    );
    // New options give a new text, written.
    let f32 = Config::new()
        .precision(Precision::F32)
        .out_dir(&out)
        .write(&[qcm()])
        .unwrap();
    assert!(f32.files[0].changed);
    // Only `<name>.rs` files: the stranger is untouched, nothing else appeared.
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "// not ours\n");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["hcm.rs", "other.rs", "qcm.rs"]);
    // A missing output folder is created.
    let nested = out.join("a/b");
    Config::new().out_dir(&nested).write(&[qcm()]).unwrap();
    assert!(nested.join("qcm.rs").is_file());
}

#[test]
fn cargo_directives_name_every_file_and_carry_warnings() {
    let dir = scratch("directives");
    // A mass held by a damper only: a rigid-body mode, which the language warns about.
    let loose = write(
        &dir,
        "loose.sprung",
        "model loose;\nparam m: kg = 10;\nparam c: N*s/m = 100;\nmass x = m;\ndamper d: x -- ground = c;\nactuator f: x -- ground;\n",
    );
    let w = Config::new()
        .out_dir(dir.join("out"))
        .write(&[qcm(), loose.clone()])
        .unwrap();
    assert_eq!(
        w.directives[..2],
        [
            format!("cargo:rerun-if-changed={}", qcm().display()),
            format!("cargo:rerun-if-changed={}", loose.display()),
        ]
    );
    assert!(w.files[0].emitted.warnings.is_empty());
    let warnings = &w.files[1].emitted.warnings;
    assert!(
        warnings.starts_with(&format!(
            "{}:4:6: warning: `x` has no spring path",
            loose.display()
        )),
        "{warnings}"
    );
    let rest: Vec<String> = warnings
        .lines()
        .map(|l| format!("cargo:warning={l}"))
        .collect();
    assert!(rest.len() > 1);
    assert_eq!(w.directives[2..], rest[..]);
}

#[test]
fn without_an_output_folder_it_is_an_error() {
    // Cargo sets OUT_DIR for build scripts, not for this test.
    assert!(std::env::var_os("OUT_DIR").is_none());
    let e = Config::new().write(&[qcm()]).unwrap_err();
    assert!(matches!(e, Error::NoOutDir));
    assert!(e.to_string().contains("OUT_DIR is not set"), "{e}");
    assert!(sprung_build::compile(&[qcm()]).is_err());
    // An empty list needs no folder either way.
    assert!(matches!(
        Config::new().write(&[] as &[&str]),
        Err(Error::NoOutDir)
    ));
}

#[test]
fn emit_errors_without_a_place_name_the_file() {
    let dir = scratch("emit-error");
    // Positive, so accepted by the value checks, but singular to working precision.
    let path = write(
        &dir,
        "thin.sprung",
        "model thin;\nparam m: kg = 100;\nparam I: kg*m^2 = 1e-30;\nparam k: N/m = 1000;\nparam yc: m = 0.5;\nbody b {\n    mass m;\n    cg at (0, yc);\n    heave z;\n    roll r, inertia I;\n    point p at (0, 1);\n    point q at (0, -1);\n}\nspring s1: b.p -- ground = k;\nspring s2: b.q -- ground = k;\n",
    );
    let e = Config::new().emit(&path).unwrap_err();
    let Error::Model(m) = &e else { panic!("{e}") };
    assert_eq!(m.problems()[0].line, None, "{e}");
    assert!(
        e.to_string().starts_with(&format!(
            "{}: error: at the default parameter values",
            path.display()
        )),
        "{e}"
    );
    assert!(std::error::Error::source(&e).is_some());
}

/// The README's section "Your own model in your crate" shows the example crate's
/// `Cargo.toml`, `build.rs` and `src/lib.rs` in full, exactly as they are in the repository.
#[test]
fn readme_shows_the_example_crate_exactly() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme
        .find("\n## Your own model in your crate\n")
        .expect("the README section");
    let section = &readme[start + 1..];
    let section = match section[3..].find("\n## ") {
        Some(end) => &section[..end + 4],
        None => section,
    };
    let mut blocks = Vec::new();
    let mut rest = section;
    while let Some(open) = rest.find("\n```") {
        let after = &rest[open + 4..];
        let Some(eol) = after.find('\n') else { break };
        let lang = after[..eol].trim().to_string();
        let body = &after[eol + 1..];
        let close = body.find("\n```").expect("a closed block");
        blocks.push((lang, body[..close + 1].to_string()));
        rest = &body[close + 4..];
    }
    let example = root().join("examples/firmware");
    let files = [
        ("toml", "Cargo.toml"),
        ("rust", "build.rs"),
        ("rust", "src/lib.rs"),
    ];
    let shown: Vec<&(String, String)> = blocks
        .iter()
        .filter(|(lang, _)| lang == "toml" || lang == "rust")
        .collect();
    assert_eq!(shown.len(), files.len(), "{blocks:?}");
    for ((lang, body), (want_lang, file)) in shown.into_iter().zip(files) {
        assert_eq!(lang, want_lang, "{file}");
        let text = std::fs::read_to_string(example.join(file)).unwrap();
        assert_eq!(
            body, &text,
            "README's {file} differs from examples/firmware/{file}"
        );
    }
}

/// The example's model derives and emits in both precisions.
#[test]
fn the_example_model_emits() {
    let truck = root().join("examples/firmware/models/truck.sprung");
    let e = Config::new().emit(&truck).unwrap();
    assert_eq!(e.name, "truck");
    assert!(e.warnings.is_empty(), "{}", e.warnings);
    assert!(!e.doc.is_empty());
}
