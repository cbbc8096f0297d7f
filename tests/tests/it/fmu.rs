//! `sprung fmu`: what it writes and what it refuses.

use crate::common::{root, scratch, sprung};

#[test]
fn writes_an_fmu_and_keeps_it_without_force() {
    let d = scratch("fmu", "write");
    let out = d.join("qcm.fmu");
    let o = out.to_str().unwrap();
    let first = sprung(&["fmu", "models/qcm.sprung", "--out", o, "--fmi", "2"]);
    assert_eq!(first.code, 0, "{}", first.stderr);
    assert!(first.stdout.is_empty());
    assert!(
        first.stderr.contains("binaries/linux64/qcm"),
        "{}",
        first.stderr
    );
    let bytes = std::fs::read(&out).unwrap();
    assert!(bytes.starts_with(b"PK\x03\x04"));
    // An existing file stays as it is without --force.
    std::fs::write(&out, b"mine").unwrap();
    let again = sprung(&["fmu", "models/qcm.sprung", "--out", o]);
    assert_eq!(again.code, 1);
    assert!(
        again.stderr.contains("exists; pass --force"),
        "{}",
        again.stderr
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"mine");
    let forced = sprung(&["fmu", "models/qcm.sprung", "--out", o, "--force"]);
    assert_eq!(forced.code, 0, "{}", forced.stderr);
    assert!(std::fs::read(&out).unwrap().starts_with(b"PK"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn refusals() {
    let d = scratch("fmu", "refuse");
    let out = d.join("x.fmu");
    let o = out.to_str().unwrap();
    let dir = d.to_str().unwrap();
    let zip = d.join("x.zip").to_str().unwrap().to_string();
    let bad_model = root().join("tests/bad/add_different_units.sprung");
    let bad_model = bad_model.to_str().unwrap().to_string();
    let cases: &[(&[&str], u8, &str)] = &[
        (&["fmu", "models/qcm.sprung"], 2, "--out"),
        // FMI's extension: an importer looks for `.fmu` (a usage error, before the build).
        (
            &["fmu", "models/qcm.sprung", "--out", &zip],
            2,
            "ending in .fmu",
        ),
        (
            &["fmu", "models/qcm.sprung", "--out", o, "--fmi", "4"],
            2,
            "--fmi",
        ),
        (
            &[
                "fmu",
                "models/qcm.sprung",
                "--out",
                o,
                "--sample-time",
                "-1",
            ],
            2,
            "--sample-time -1",
        ),
        (
            &[
                "fmu",
                "models/qcm.sprung",
                "--out",
                o,
                "--sample-time",
                "nan",
            ],
            2,
            "--sample-time NaN",
        ),
        (
            &["fmu", "models/qcm.sprung", "--out", o, "--set", "kz=3"],
            1,
            "qcm.sprung",
        ),
        (
            &["fmu", "models/qcm.sprung", "--out", o, "--set", "ms=-5"],
            1,
            "qcm.sprung",
        ),
        (
            &["fmu", "models/qcm.sprung", "--out", o, "--set", "ks"],
            2,
            "NAME=VALUE",
        ),
        (
            &["fmu", "models/nothing.sprung", "--out", o],
            1,
            "nothing.sprung",
        ),
        (
            &["fmu", &bad_model, "--out", o],
            1,
            "add_different_units.sprung:",
        ),
        (
            &["fmu", "models/qcm.sprung", "--out", dir, "--force"],
            1,
            "is a folder",
        ),
    ];
    for (args, code, needle) in cases {
        let r = sprung(args);
        assert_eq!(r.code, *code, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
        assert!(r.stdout.is_empty());
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    let _ = std::fs::remove_dir_all(&d);
}
