//! Numerical extremes (issue 27): stiffnesses, masses and dampings far out of scale give a
//! prompt, clear error or a correct number, never a hang, a NaN or a silently wrong class.

use std::sync::mpsc;
use std::time::Duration;

use crate::common::{model_path, scratch, sprung};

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

#[test]
fn codegen_and_fmu_refuse_a_stiffness_of_1e85_and_1e100_promptly() {
    let qcm = model_path("qcm.sprung").display().to_string();
    let dir = scratch("extremes", "fmu");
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

/// `sprung modes --format json` of qcm with overrides: the modes' array.
fn qcm_modes(set: &[&str]) -> Vec<serde_json::Value> {
    let mut args = vec!["modes", "models/qcm.sprung", "--format", "json"];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = sprung_within_a_minute(&args);
    assert_eq!(o.code, 0, "{set:?}: {}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    v["modes"].as_array().unwrap().clone()
}

#[test]
fn a_wheel_of_one_milligram_leaves_the_body_mode_at_0_976_hz_not_rigid() {
    // Direct computation: the root near -1 + 6i of the characteristic polynomial
    // det(M s^2 + C s + K) of the quarter car, by Newton's method in complex numbers.
    use nalgebra::Complex;
    let (ms, mu, ks, cs, kt) = (500.0, 1e-6, 21000.0, 1500.0, 150000.0);
    let c = |x: f64| Complex::new(x, 0.0);
    let p = |s: Complex<f64>| {
        (c(ms) * s * s + c(cs) * s + c(ks)) * (c(mu) * s * s + c(cs) * s + c(ks + kt))
            - (c(cs) * s + c(ks)) * (c(cs) * s + c(ks))
    };
    let mut s = Complex::new(-1.0, 6.0);
    for _ in 0..100 {
        let h = 1e-7 * s.norm();
        let dp = (p(s + c(h)) - p(s - c(h))) / c(2.0 * h);
        s -= p(s) / dp;
    }
    let hz = s.norm() / (2.0 * std::f64::consts::PI);
    let zeta = -s.re / s.norm();
    assert!(
        (hz - 0.976).abs() < 1e-3 && (zeta - 0.19).abs() < 0.005,
        "{hz} {zeta}"
    );
    let modes = qcm_modes(&["mu=1e-6"]);
    assert!(modes.iter().all(|m| m["rigid"] == false), "{modes:?}");
    let body = &modes[0];
    let f = body["frequency_hz"].as_f64().unwrap();
    let z = body["damping_ratio"].as_f64().unwrap();
    assert!((f - hz).abs() < 1e-6 * hz, "{f} vs {hz}");
    assert!((z - zeta).abs() < 1e-6, "{z} vs {zeta}");
}

#[test]
fn a_2_dof_model_has_2_modes_however_stiff_its_spring() {
    for ks in ["ks=1e14", "ks=1e17"] {
        let modes = qcm_modes(&[ks]);
        assert_eq!(modes.len(), 2, "{ks}: {modes:?}");
        assert!(modes.iter().all(|m| m["rigid"] == false), "{ks}");
        // The body on the tyre, the two masses locked: sqrt(kt / (ms + mu)).
        let f = modes[0]["frequency_hz"].as_f64().unwrap();
        let want = (150000.0f64 / 550.0).sqrt() / (2.0 * std::f64::consts::PI);
        assert!((f - want).abs() < 1e-3 * want, "{ks}: {f} vs {want}");
    }
}

#[test]
fn a_spring_of_1e300_is_ill_conditioned_not_nan() {
    let o = sprung_within_a_minute(&["modes", "models/qcm.sprung", "--set", "ks=1e300"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(!o.stdout.contains("NaN") && !o.stderr.contains("NaN"));
    for want in [
        "ill-conditioned:",
        "cannot be told from rigid-body modes",
        "`susp` = 1e300",
        "`tyre` = 150000",
    ] {
        assert!(o.stderr.contains(want), "{want}: {}", o.stderr);
    }
    // No table cell of hundreds of digits either, where the numbers are trusted.
    let o = sprung_within_a_minute(&["modes", "models/qcm.sprung", "--set", "mu=1e-6"]);
    assert!(o.stdout.contains("2.387e8"), "{}", o.stdout);
    assert!(o.stdout.lines().all(|l| l.len() < 100), "{}", o.stdout);
}

#[test]
fn a_passive_model_is_never_called_unstable_at_extreme_values() {
    // A tyre of 1e18 N/m: rounding in the unbalanced state matrix made a real part +2.19.
    for (model, set) in [
        ("models/qcm.sprung", "kt=1e18"),
        ("models/qcm.sprung", "kt=1e-12"),
        ("models/qcm.sprung", "mu=1e-6"),
    ] {
        let o =
            sprung_within_a_minute(&["frf", model, "--input", "y", "--output", "xs", "--set", set]);
        assert_eq!(o.code, 0, "{set}: {}", o.stderr);
        assert!(!o.stderr.contains("unstable"), "{set}: {}", o.stderr);
    }
}

#[test]
fn stepinfo_measures_a_mode_with_real_part_minus_1_175() {
    // The body mode of qcm with a wheel of 1 mg: -1.175 + 6.02i, beside a real pole at
    // -1.5e9 1/s; a fixed 1e-9 of the fastest pole called it "never decays".
    let o = sprung_within_a_minute(&["stepinfo", "models/qcm.sprung", "--set", "mu=1e-6"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("settling_time"), "{}", o.stdout);
    // A truly undamped model is still refused, at once, as it was.
    let o = sprung_within_a_minute(&["stepinfo", "models/qcm.sprung", "--set", "cs=0"]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("an undamped mode at 9.315 Hz"),
        "{}",
        o.stderr
    );
    assert!(o.stderr.contains("never decays"), "{}", o.stderr);
    // One that decays over billions of periods says so, with its damping ratio.
    let o = sprung_within_a_minute(&["stepinfo", "models/qcm.sprung", "--set", "ms=1e12"]);
    assert_eq!(o.code, 1);
    assert!(
        o.stderr.contains("damped too lightly to settle")
            && o.stderr.contains("damping ratio 4.25"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_body_of_1e17_kg_is_no_singular_mass_matrix() {
    // The Cholesky test compared every pivot with the largest mass; each against its own
    // diagonal entry is scale-aware.
    let o = sprung_within_a_minute(&["codegen", "models/qcm.sprung", "--set", "ms=1e17"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!o.stderr.contains("positive definite"), "{}", o.stderr);
}

#[test]
fn a_mass_that_factors_but_whose_state_matrix_overflows_is_refused() {
    // 2.2e-308 kg is a positive, normal mass and M factors; ks / ms overflows.
    let qcm = model_path("qcm.sprung").display().to_string();
    let set = "ms=2.2250738585072014e-308";
    for args in [
        vec!["modes", &qcm, "--set", set],
        vec![
            "stepinfo", &qcm, "--input", "y", "--output", "xs", "--set", set,
        ],
    ] {
        let cmd = args[0];
        let o = sprung_within_a_minute(&args);
        assert_eq!(o.code, 1, "{cmd}: {}", o.stderr);
        assert!(
            o.stderr.contains("the state matrix `A`") && o.stderr.contains("non-finite"),
            "{cmd}: {}",
            o.stderr
        );
        assert!(
            !o.stdout.contains("NaN") && !o.stdout.contains("inf"),
            "{}",
            o.stdout
        );
    }
}
