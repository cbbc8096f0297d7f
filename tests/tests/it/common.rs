//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::PathBuf;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A file of `models/`.
pub fn model_path(name: &str) -> PathBuf {
    root().join("models").join(name)
}

/// Runs `sprung` in-process with arguments (without the program name).
pub fn sprung(args: &[&str]) -> sprung_cli::Outcome {
    let root = root();
    let abs: Vec<String> = args
        .iter()
        .map(|a| {
            if a.starts_with("models/") || a.starts_with("tests/bad-codegen/") {
                root.join(a).display().to_string()
            } else {
                a.to_string()
            }
        })
        .collect();
    sprung_cli::run(std::iter::once("sprung".to_string()).chain(abs))
}

/// Runs `sprung`, expects success, returns stdout.
pub fn sprung_ok(args: &[&str]) -> String {
    let out = sprung(args);
    assert_eq!(out.code, 0, "sprung {args:?} failed: {}", out.stderr);
    out.stdout
}

/// A fresh, empty temporary folder of this test run: `sprung-it-AREA-NAME-PID` in the
/// system's temporary folder, emptied first (a test's name makes it its own).
pub fn scratch(area: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-it-{area}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temporary folder");
    d
}

/// Runs `sprung report` into `out` from `models` at a coarse step (quick), with extra
/// arguments.
pub fn report(
    out: &std::path::Path,
    models: &std::path::Path,
    extra: &[&str],
) -> sprung_cli::Outcome {
    let mut args = vec![
        "report",
        "--out",
        out.to_str().unwrap(),
        "--models",
        models.to_str().unwrap(),
        "--dt",
        "0.01",
    ];
    args.extend_from_slice(extra);
    sprung(&args)
}
