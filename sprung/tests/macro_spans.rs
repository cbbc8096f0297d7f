//! `sprung::model!` inside a real compiler: a small crate using it is compiled by `rustc`
//! against this crate's build, and the compiler's messages must point into the model: each
//! error of the model at its own token, all of them at once, and a misuse of the emitted
//! module at the model's declaration (the emitted tokens carry the declarations' spans).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The newest `libsprung-*.rlib` next to this test's executable, and that folder.
fn sprung_rlib() -> Option<(PathBuf, PathBuf)> {
    let exe = std::env::current_exe().ok()?;
    let deps = exe.parent()?.to_path_buf();
    let newest = std::fs::read_dir(&deps)
        .ok()?
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with("libsprung-") && n.ends_with(".rlib")
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())?;
    Some((newest.path(), deps))
}

/// Compiles `source` as a library crate with `rustc`: its stderr, whether it built, and
/// the path the source had.
fn compile(name: &str, source: &str) -> (String, bool, PathBuf) {
    let (rlib, deps) = sprung_rlib().expect("this crate's rlib next to the test");
    let dir =
        std::env::temp_dir().join(format!("sprung-macro-spans-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let file = dir.join(format!("{name}.rs"));
    std::fs::write(&file, source).expect("test source written");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc)
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "lib",
            "--emit=metadata",
        ])
        .arg("--crate-name")
        .arg(name)
        .arg("-o")
        .arg(dir.join(format!("lib{name}.rmeta")))
        .arg("--extern")
        .arg(format!("sprung={}", rlib.display()))
        .arg("-L")
        .arg(format!("dependency={}", deps.display()))
        .arg(&file)
        .output()
        .expect("rustc runs");
    let _ = std::fs::remove_dir_all(&dir);
    (
        String::from_utf8_lossy(&out.stderr).into_owned(),
        out.status.success(),
        file,
    )
}

/// The `--> file:line:col` lines of the compiler's messages, with the file's name only.
fn places(stderr: &str, file: &Path) -> Vec<String> {
    let name = file.display().to_string();
    stderr
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("--> "))
        .filter_map(|p| p.split_once(&*name).map(|(_, rest)| rest.to_string()))
        .collect()
}

#[test]
fn every_model_error_is_at_its_token() {
    let src = "sprung::model! {
    model bad;
    param m: kg = 1;
    mass x = m;
    spring s: x -- ground = kk;
    damper d: x -- groun = m;
}
";
    let (stderr, ok, file) = compile("bad_model", src);
    assert!(!ok, "{stderr}");
    assert!(stderr.contains("unknown name `kk`"), "{stderr}");
    assert!(stderr.contains("unknown name `groun`"), "{stderr}");
    assert_eq!(places(&stderr, &file), [":5:29", ":6:20"], "{stderr}");
}

#[test]
fn a_misused_name_of_the_module_points_to_the_model() {
    // `k2` is a derived parameter: a method of `Params`, defined at its declaration.
    let src = "sprung::model! {
    model good;
    param m: kg = 1;
    param k: N/m = 100;
    param k2: N/m = 2 * k;
    mass x = m;
    spring s: x -- ground = k2;
}

pub fn f() -> f64 {
    good::Params::default().k2(1.0)
}
";
    let (stderr, ok, file) = compile("misused", src);
    assert!(!ok, "{stderr}");
    // The call, then the method's definition: `k2` in `param k2` (line 5, column 11).
    assert_eq!(places(&stderr, &file), [":11:29", ":5:11"], "{stderr}");
}
