//! Numerical extremes (issue 27): stiffnesses, masses and dampings far out of scale give a
//! prompt, clear error or a correct number, never a hang, a NaN or a silently wrong class.

use std::sync::mpsc;
use std::time::Duration;

use crate::common::{model_path, sprung};

/// Runs `sprung` on a thread and waits at most 60 s, so that a regression to a hang fails
/// the test instead of hanging the suite (the thread is left behind in that case).
fn sprung_within_a_minute(args: &[&str]) -> sprung_cli::Outcome {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let (tx, rx) = mpsc::channel();
    let shown = args.join(" ");
    std::thread::spawn(move || {
        let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let _ = tx.send(sprung(&refs));
    });
    rx.recv_timeout(Duration::from_secs(60))
        .unwrap_or_else(|_| panic!("`sprung {shown}` did not return within 60 s"))
}

/// A fresh temporary folder of this test run.
fn temp_folder(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "sprung-extremes-{tag}-{}-{:?}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn codegen_and_fmu_refuse_a_stiffness_of_1e85_and_1e100_promptly() {
    let qcm = model_path("qcm.sprung").display().to_string();
    let dir = temp_folder("fmu");
    for ks in ["ks=1e85", "ks=1e100"] {
        let o = sprung_within_a_minute(&["codegen", &qcm, "--set", ks]);
        assert_eq!(o.code, 1, "{ks}: {}", o.stderr);
        assert!(o.stdout.is_empty());
        for want in [
            "qcm.sprung: error:",
            "build-time discretisation",
            "dt = 0.001 s",
            "1-norm",
            "smaller step",
        ] {
            assert!(o.stderr.contains(want), "{ks}: {want}: {}", o.stderr);
        }
        let out = dir.join("q.fmu").display().to_string();
        let o = sprung_within_a_minute(&["fmu", &qcm, "--set", ks, "--out", &out]);
        assert_eq!(o.code, 1, "{ks}: {}", o.stderr);
        assert!(
            o.stderr.contains("build-time discretisation"),
            "{ks}: {}",
            o.stderr
        );
        assert!(!dir.join("q.fmu").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stiff_dopri_run_is_refused_at_once_naming_the_fast_mode_and_what_to_use() {
    // A wheel of 1 mg: its real pole at -1.5e9 1/s would need ~4.5e8 Dormand-Prince steps
    // (it used to grind for a minute, then stop at the step limit with a bare message).
    let o = sprung_within_a_minute(&[
        "simulate",
        "models/qcm.sprung",
        "--road",
        "step:0.1",
        "--method",
        "dopri",
        "--duration",
        "1",
        "--set",
        "mu=1e-6",
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    for want in [
        "stiff:",
        "real pole at -1.5e9 1/s",
        "mostly `xu`",
        "--method zoh",
        "--method rk4 with --dt at most 1.857e-9 s",
        "not started",
    ] {
        assert!(o.stderr.contains(want), "{want}: {}", o.stderr);
    }
    // A nonlinear model (zoh is not offered): a tyre of 1e16 N/m rings at 2.25 MHz.
    let o = sprung_within_a_minute(&[
        "simulate",
        "models/qcm-nonlinear.sprung",
        "--road",
        "step:0.1",
        "--duration",
        "1",
        "--set",
        "kt=1e16",
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    for want in [
        "stiff:",
        "2.251e6 Hz",
        "mostly `xu`",
        "--method rk4 with --dt at most",
    ] {
        assert!(o.stderr.contains(want), "{want}: {}", o.stderr);
    }
    assert!(!o.stderr.contains("--method zoh"), "{}", o.stderr);
}
