//! Messages (issue 27, deliverable 7): numbers in engineering notation through
//! `sprung_exact::fmt::num`, `--set` text that is not the number written refused as such, and the
//! numeric path's refusals located at the declaration responsible, with the command and
//! the `--set` values in force.

use crate::common::{model_path, scratch, sprung};

fn qcm() -> String {
    model_path("qcm.sprung").display().to_string()
}

/// No word of a message is a run of more than 20 digits (a `{}` of 1e300 has 301).
fn no_long_numbers(s: &str) {
    let longest = s
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest <= 20, "a {longest}-digit number in:\n{s}");
}

#[test]
fn values_print_in_engineering_notation() {
    let q = qcm();
    for (set, want) in [
        ("ms=-1e300", "`ms` = -1e300: expected a positive value"),
        ("kt=-1e300", "stiffness `kt` = -1e300"),
        ("cs=-1e-320", "damping `cs` = -1e-320 is negative"),
    ] {
        let o = sprung(&["modes", &q, "--set", set]);
        no_long_numbers(&o.stderr);
        assert!(o.stderr.contains(want), "{set}:\n{}", o.stderr);
    }
    let o = sprung(&[
        "simulate",
        &q,
        "--road",
        "step:0.1",
        "--duration",
        "1e9",
        "--dt",
        "1e-6",
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(
        o.stderr.contains("--duration 1e9 --dt 1e-6: 1e15 steps"),
        "{}",
        o.stderr
    );
}

#[test]
fn set_values_beyond_double_precision_are_refused_as_written() {
    let q = qcm();
    let o = sprung(&["modes", &q, "--set", "ks=1e999"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("`1e999` overflows double precision"),
        "{}",
        o.stderr
    );
    assert!(!o.stderr.contains("=inf"), "{}", o.stderr);
    let o = sprung(&["modes", &q, "--set", "ks=-1e-999"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("`-1e-999` underflows to zero"),
        "{}",
        o.stderr
    );
    // Spelled infinities stay bad values of the model (exit 1, at the parameter).
    let o = sprung(&["modes", &q, "--set", "ks=inf"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("qcm.sprung:10:7"), "{}", o.stderr);
}

#[test]
fn a_tiny_positive_mass_is_located_and_not_called_negative() {
    let q = qcm();
    let o = sprung(&["modes", &q, "--set", "ms=4.9e-324"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    let e = &o.stderr;
    assert!(
        e.contains("qcm.sprung:17:6: error: the mass of `xs`"),
        "{e}"
    );
    assert!(e.contains("below the smallest normal"), "{e}");
    assert!(!e.contains("expected positive masses"), "{e}");
    assert!(
        e.contains("masses and inertias from `xs` = 4.941e-324 to `xu` = 50"),
        "{e}"
    );
    assert!(
        e.contains("= note: in `sprung modes` with --set ms=4.941e-324"),
        "{e}"
    );
}

#[test]
fn a_coupled_pivot_is_located_at_its_coordinate() {
    // A roll inertia swamped by m yc^2 (generated/fixtures/coupled.sprung: the body's
    // centre of gravity off its reference point): positive, yet M is singular to rounding.
    let f = crate::common::root()
        .join("generated/fixtures/coupled.sprung")
        .display()
        .to_string();
    let o = sprung(&["modes", &f, "--set", "Ix=1e-20"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    let e = &o.stderr;
    assert!(
        e.contains("cannot be factored at double precision at `"),
        "{e}"
    );
    assert!(e.contains("roll moment of inertia `Ix` = 1e-20"), "{e}");
    assert!(e.contains("coupled.sprung:"), "{e}");
    assert!(!e.contains("expected positive masses"), "{e}");
    assert!(
        e.contains("= note: in `sprung modes` with --set Ix=1e-20"),
        "{e}"
    );
}

#[test]
fn unstable_and_step_limits_name_the_command_and_the_values() {
    let q = qcm();
    for cmd in ["simulate", "stepinfo"] {
        let mut args = vec![cmd, q.as_str(), "--set", "cs=-3000"];
        if cmd == "simulate" {
            args.extend(["--road", "step:0.1"]);
        }
        let o = sprung(&args);
        assert_eq!(o.code, 1, "{}", o.stderr);
        assert!(o.stderr.contains("unstable"), "{}", o.stderr);
        assert!(
            o.stderr.contains(&format!(
                "= note: in `sprung {cmd}` with --set cs=-3000 (the other parameters as in the file)"
            )),
            "{}",
            o.stderr
        );
    }
}

#[test]
fn codegen_and_fmu_locate_a_mass_matrix_refusal_like_every_command() {
    let dir = scratch("messages", "codegen-fmu-mass");
    let out = dir.join("q.fmu").display().to_string();
    for args in [
        vec!["codegen", "models/qcm.sprung", "--set", "ms=1e-320"],
        vec![
            "fmu",
            "models/qcm.sprung",
            "--set",
            "ms=1e-320",
            "--out",
            &out,
        ],
    ] {
        let o = sprung(&args);
        assert_eq!(o.code, 1, "{args:?}: {}", o.stderr);
        assert!(o.stdout.is_empty());
        assert!(
            o.stderr
                .contains("qcm.sprung:17:6: error: the mass of `xs`"),
            "{args:?}: {}",
            o.stderr
        );
    }
    assert!(!dir.join("q.fmu").exists());
    std::fs::remove_dir_all(&dir).ok();
}
