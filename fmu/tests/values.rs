//! The FMU's parameter values and numerical extremes, through the glue itself: the glue
//! source of `sprung_fmu::parts` with a driver `main` appended is compiled by `rustc` into a
//! program (the glue's `Core` and its FMI functions called in-process, as an importer calls
//! them, with no `unsafe` in this crate) and run; its report is checked here.
//!
//! - Every base parameter of the quarter car, set to values across the range, is refused by
//!   the FMU exactly when `--set` refuses it (`Model::values_with`, the CLI's check), with a
//!   message naming the parameter and the rule; the previous value stays. (The FMU may
//!   refuse more: a value whose matrices overflow, which `Model::new` finds.)
//! - FMI 3.0 and 2.0: `ks = -5` returns the error status, logs (3.0) the message, keeps
//!   21000; `cs = -100` is accepted, as by the CLI (a warning there: an active damper).
//! - A parameter that passes the checks but overflows (`ks = 1e308`, `ms = 1` with the body
//!   2 m up) makes Model Exchange's derivatives and outputs an error status, never NaN or an
//!   infinity with OK; a Co-Simulation step whose state would overflow is refused and not
//!   taken.
//! - A freed instance (and an address that never was one): `getFloat64`/`getReal`,
//!   `doStep` and a second `freeInstance` return the error status (free: nothing) without
//!   touching its memory.

use std::path::{Path, PathBuf};
use std::process::Command;

use sprung_fmu::{Fmi, Options};

fn qcm() -> sprung_dsl::Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/qcm.sprung");
    sprung_dsl::load(&p).unwrap()
}

/// Values tried for every parameter.
const VALUES: &[f64] = &[
    -1e308,
    -100.0,
    -5.0,
    -1e-300,
    0.0,
    1e-300,
    1.0,
    1e300,
    1e308,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// The part of the driver both FMI versions share: the parameter sweep through `Core`.
const SWEEP: &str = r#"
fn sweep() {
    for (i, name) in PARAMETER_NAMES.iter().enumerate() {
        for v in VALUES {
            let mut c = match Core::new() {
                Ok(c) => c,
                Err(e) => {
                    println!("fatal\t{e}");
                    return;
                }
            };
            let before = c.get(VR_PARAM + i as u32).unwrap_or(f64::NAN);
            let r = c.set_param(i, *v);
            let after = c.get(VR_PARAM + i as u32).unwrap_or(f64::NAN);
            let (ok, msg) = match r {
                Ok(()) => ("ok", String::new()),
                Err(e) => ("err", e),
            };
            println!("set\t{name}\t{v:e}\t{ok}\t{msg}\t{before:e}\t{after:e}");
        }
    }
}

fn vr_of(name: &str) -> u32 {
    let p = PARAMETER_NAMES.iter().position(|n| *n == name).unwrap_or(0);
    VR_PARAM + p as u32
}
"#;

/// The FMI 3.0 driver: a logger that prints every message, then the calls.
const FMI3_MAIN: &str = r#"
unsafe extern "C" fn logger(_env: *mut c_void, status: Status, _c: *const c_char, m: *const c_char) {
    let m = std::ffi::CStr::from_ptr(m).to_string_lossy();
    println!("log\t{status}\t{m}");
}

unsafe fn instance(cs: bool) -> *mut c_void {
    let name = c"values";
    let token = std::ffi::CString::new(INSTANTIATION_TOKEN).unwrap_or_default();
    if cs {
        fmi3InstantiateCoSimulation(name.as_ptr(), token.as_ptr(), std::ptr::null(), false, false,
            false, false, std::ptr::null(), 0, std::ptr::null_mut(), Some(logger), std::ptr::null())
    } else {
        fmi3InstantiateModelExchange(name.as_ptr(), token.as_ptr(), std::ptr::null(), false, false,
            std::ptr::null_mut(), Some(logger))
    }
}

unsafe fn set(i: *mut c_void, vr: u32, v: f64) -> Status {
    fmi3SetFloat64(i, &vr, 1, &v, 1)
}

unsafe fn get(i: *mut c_void, vr: u32) -> (Status, f64) {
    let mut v = f64::NAN;
    let s = fmi3GetFloat64(i, &vr, 1, &mut v, 1);
    (s, v)
}

pub fn main() {
    sweep();
    unsafe {
        let cs = instance(true);
        println!("status\tks=-5\t{}", set(cs, vr_of("ks"), -5.0));
        println!("value\tks\t{:e}", get(cs, vr_of("ks")).1);
        println!("status\tcs=-100\t{}", set(cs, vr_of("cs"), -100.0));
        println!("value\tcs\t{:e}", get(cs, vr_of("cs")).1);
        // A state that overflows in one step: far up, moving up fast.
        for (k, v) in [1.7976e308, 1.7976e308, 1e308, 1e308].iter().enumerate() {
            println!("status\tstate {k}\t{}", set(cs, VR_STATE + k as u32, *v));
        }
        fmi3EnterInitializationMode(cs, false, 0.0, 0.0, false, 0.0);
        fmi3ExitInitializationMode(cs);
        let mut t = f64::NAN;
        let s = fmi3DoStep(cs, 0.0, 1e-3, false, std::ptr::null_mut(), std::ptr::null_mut(),
            std::ptr::null_mut(), &mut t);
        println!("status\tdoStep\t{s}");
        println!("value\ttime\t{:e}", get(cs, VR_TIME).1);
        println!("value\txs\t{:e}", get(cs, VR_STATE).1);
        fmi3FreeInstance(cs);

        let me = instance(false);
        println!("status\tks=1e308\t{}", set(me, vr_of("ks"), 1e308));
        println!("status\tms=1\t{}", set(me, vr_of("ms"), 1.0));
        println!("status\txs=2\t{}", set(me, VR_STATE, 2.0));
        fmi3EnterInitializationMode(me, false, 0.0, 0.0, false, 0.0);
        fmi3ExitInitializationMode(me);
        fmi3EnterContinuousTimeMode(me);
        let mut d = [f64::NAN; STATES];
        let s = fmi3GetContinuousStateDerivatives(me, d.as_mut_ptr(), STATES);
        println!("status\tderivatives\t{s}");
        let mut x = [f64::NAN; STATES];
        let s = fmi3GetContinuousStates(me, x.as_mut_ptr(), STATES);
        println!("status\tstates\t{s}\t{:?}", x);
        let (s, v) = get(me, VR_OUTPUT);
        println!("status\toutput 0\t{s}\t{v:e}");
        let (s, v) = get(me, VR_DER + 2);
        println!("status\tderivative 2\t{s}\t{v:e}");
        // Back to a value that does not overflow (tunable in event mode): OK and finite again.
        fmi3EnterEventMode(me);
        println!("status\tks=21000\t{}", set(me, vr_of("ks"), 21000.0));
        let s = fmi3GetContinuousStateDerivatives(me, d.as_mut_ptr(), STATES);
        println!("status\tderivatives again\t{s}\t{:?}", d);
        fmi3FreeInstance(me);
        // Freed instances: every call an error status, nothing read from their memory, and
        // a second free a no-op.
        println!("status\tfreed get\t{}", get(me, VR_TIME).0);
        let s = fmi3DoStep(cs, 0.0, 1e-3, false, std::ptr::null_mut(), std::ptr::null_mut(),
            std::ptr::null_mut(), std::ptr::null_mut());
        println!("status\tfreed doStep\t{s}");
        fmi3FreeInstance(me);
        fmi3FreeInstance(cs);
        let other = 8usize as *mut c_void;
        println!("status\tunknown get\t{}", get(other, VR_TIME).0);
        fmi3FreeInstance(other);
        println!("status\tafter frees\t0");
    }
}
"#;

/// The FMI 2.0 driver (its logger is variadic, which stable Rust cannot define: statuses
/// only here; FMPy checks the messages).
const FMI2_MAIN: &str = r#"
unsafe fn instance(kind: c_int) -> *mut c_void {
    let name = c"values";
    let token = std::ffi::CString::new(INSTANTIATION_TOKEN).unwrap_or_default();
    let f = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    // The callbacks must outlive the instance: leaked, the driver is short-lived.
    let f = Box::leak(Box::new(f));
    fmi2Instantiate(name.as_ptr(), kind, token.as_ptr(), std::ptr::null(), f, 0, 0)
}

unsafe fn set(i: *mut c_void, vr: u32, v: f64) -> Status {
    fmi2SetReal(i, &vr, 1, &v)
}

unsafe fn get(i: *mut c_void, vr: u32) -> (Status, f64) {
    let mut v = f64::NAN;
    let s = fmi2GetReal(i, &vr, 1, &mut v);
    (s, v)
}

pub fn main() {
    unsafe {
        let cs = instance(1);
        println!("status\tks=-5\t{}", set(cs, vr_of("ks"), -5.0));
        println!("value\tks\t{:e}", get(cs, vr_of("ks")).1);
        println!("status\tcs=-100\t{}", set(cs, vr_of("cs"), -100.0));
        println!("value\tcs\t{:e}", get(cs, vr_of("cs")).1);
        for (k, v) in [1.7976e308, 1.7976e308, 1e308, 1e308].iter().enumerate() {
            println!("status\tstate {k}\t{}", set(cs, VR_STATE + k as u32, *v));
        }
        fmi2SetupExperiment(cs, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(cs);
        fmi2ExitInitializationMode(cs);
        println!("status\tdoStep\t{}", fmi2DoStep(cs, 0.0, 1e-3, 1));
        println!("value\ttime\t{:e}", get(cs, VR_TIME).1);
        println!("value\txs\t{:e}", get(cs, VR_STATE).1);
        fmi2FreeInstance(cs);

        let me = instance(0);
        println!("status\tks=1e308\t{}", set(me, vr_of("ks"), 1e308));
        println!("status\tms=1\t{}", set(me, vr_of("ms"), 1.0));
        println!("status\txs=2\t{}", set(me, VR_STATE, 2.0));
        fmi2SetupExperiment(me, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(me);
        fmi2ExitInitializationMode(me);
        let mut d = [f64::NAN; STATES];
        let s = fmi2GetDerivatives(me, d.as_mut_ptr(), STATES);
        println!("status\tderivatives\t{s}");
        let mut x = [f64::NAN; STATES];
        let s = fmi2GetContinuousStates(me, x.as_mut_ptr(), STATES);
        println!("status\tstates\t{s}\t{:?}", x);
        let (s, v) = get(me, VR_OUTPUT);
        println!("status\toutput 0\t{s}\t{v:e}");
        let (s, v) = get(me, VR_DER + 2);
        println!("status\tderivative 2\t{s}\t{v:e}");
        println!("status\tks=21000\t{}", set(me, vr_of("ks"), 21000.0));
        let s = fmi2GetDerivatives(me, d.as_mut_ptr(), STATES);
        println!("status\tderivatives again\t{s}\t{:?}", d);
        fmi2FreeInstance(me);
        println!("status\tfreed get\t{}", get(me, VR_TIME).0);
        println!("status\tfreed doStep\t{}", fmi2DoStep(cs, 0.0, 1e-3, 1));
        fmi2FreeInstance(me);
        fmi2FreeInstance(cs);
        let other = 8usize as *mut c_void;
        println!("status\tunknown get\t{}", get(other, VR_TIME).0);
        fmi2FreeInstance(other);
        println!("status\tafter frees\t0");
    }
}
"#;

/// A fresh temporary folder of this test process.
fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-fmu-values-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Compiles the glue of `m` with `main` appended and runs it: its standard output.
fn drive(m: &sprung_dsl::Model, fmi: Fmi, main: &str, dir: &Path) -> String {
    let glue = sprung_fmu::parts(
        m,
        &Options {
            fmi,
            ..Options::default()
        },
    )
    .unwrap()
    .source;
    let values: Vec<String> = VALUES
        .iter()
        .map(|v| {
            if v.is_nan() {
                "f64::NAN".to_string()
            } else if v.is_infinite() {
                format!("{}f64::INFINITY", if *v < 0.0 { "-" } else { "" })
            } else {
                format!("{v:?}")
            }
        })
        .collect();
    let src = format!(
        "{glue}\n// ---- the test's driver ----\n\nfn main() {{\n    driver::main()\n}}\n\nmod driver {{\n#![allow(unused_imports, unused_unsafe, unsafe_op_in_unsafe_fn)]\nuse super::common::*;\nuse super::{shim}::*;\nuse super::constants::INSTANTIATION_TOKEN;\nuse super::model::{{PARAMETER_NAMES, STATES}};\nuse std::ffi::{{c_char, c_int, c_void}};\n\nconst VALUES: &[f64] = &[{}];\n{SWEEP}\n{main}\n}}\n",
        values.join(", "),
        shim = match fmi {
            Fmi::V3 => "fmi3",
            Fmi::V2 => "fmi2",
        },
    );
    let file = dir.join("driver.rs");
    std::fs::write(&file, src).unwrap();
    let exe = dir.join("driver");
    let out = Command::new("rustc")
        .args(["--edition=2021", "--crate-type=bin", "-Cpanic=abort", "-o"])
        .arg(&exe)
        .arg(&file)
        .output()
        .expect("rustc runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Under valgrind when it is installed: a read of freed memory (a call on a freed
    // instance) or any other invalid access fails the run, not just a crash.
    let valgrind = Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    let run = if valgrind {
        Command::new("valgrind")
            .args(["--error-exitcode=1", "--quiet", "--leak-check=no"])
            .arg(&exe)
            .output()
            .unwrap()
    } else {
        Command::new(&exe).output().unwrap()
    };
    assert!(
        run.status.success(),
        "{run:?}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    String::from_utf8(run.stdout).unwrap()
}

/// The lines of a report whose first field is `kind`, split at tabs.
fn lines<'a>(report: &'a str, kind: &str) -> Vec<Vec<&'a str>> {
    report
        .lines()
        .map(|l| l.split('\t').collect::<Vec<_>>())
        .filter(|f| f.first() == Some(&kind))
        .collect()
}

/// The status line named `what`: its status and the rest.
fn status<'a>(report: &'a str, what: &str) -> (i32, Vec<&'a str>) {
    let l = lines(report, "status")
        .into_iter()
        .find(|f| f.get(1) == Some(&what))
        .unwrap_or_else(|| panic!("no status {what} in\n{report}"));
    (l[2].parse().unwrap(), l[3..].to_vec())
}

fn value(report: &str, what: &str) -> f64 {
    let l = lines(report, "value")
        .into_iter()
        .find(|f| f.get(1) == Some(&what))
        .unwrap_or_else(|| panic!("no value {what} in\n{report}"));
    l[2].parse().unwrap()
}

/// The statuses and values both FMI versions must give.
fn check_fmi_calls(report: &str, fmi: Fmi) {
    // ks = -5: refused, as by --set, and 21000 kept; cs = -100 accepted, as by --set.
    assert_eq!(status(report, "ks=-5").0, 3, "{fmi:?}\n{report}");
    assert_eq!(value(report, "ks"), 21000.0, "{fmi:?}\n{report}");
    assert_eq!(status(report, "cs=-100").0, 0, "{fmi:?}\n{report}");
    assert_eq!(value(report, "cs"), -100.0, "{fmi:?}\n{report}");
    // A step whose state overflows: refused, the time and the state unchanged.
    for k in 0..4 {
        assert_eq!(status(report, &format!("state {k}")).0, 0, "{report}");
    }
    assert_eq!(status(report, "doStep").0, 3, "{fmi:?}\n{report}");
    assert_eq!(value(report, "time"), 0.0, "{fmi:?}\n{report}");
    assert_eq!(value(report, "xs"), 1.7976e308, "{fmi:?}\n{report}");
    // ks = 1e308 with ms = 1 passes the checks; 2 m up, the derivatives overflow.
    for s in ["ks=1e308", "ms=1", "xs=2"] {
        assert_eq!(status(report, s).0, 0, "{fmi:?} {s}\n{report}");
    }
    for s in ["derivatives", "output 0", "derivative 2"] {
        assert_eq!(status(report, s).0, 3, "{fmi:?} {s}\n{report}");
    }
    // The states themselves are finite, and a usable stiffness gives finite derivatives.
    assert_eq!(status(report, "states").0, 0, "{fmi:?}\n{report}");
    assert_eq!(status(report, "ks=21000").0, 0, "{fmi:?}\n{report}");
    let (s, rest) = status(report, "derivatives again");
    assert_eq!(s, 0, "{fmi:?}\n{report}");
    assert!(
        !rest[0].contains("NaN") && !rest[0].contains("inf"),
        "{report}"
    );
    // A freed instance and a pointer that was never an instance: the error status, no
    // crash (the driver ran to its end), a second free a no-op.
    for s in ["freed get", "freed doStep", "unknown get"] {
        assert_eq!(status(report, s).0, 3, "{fmi:?} {s}\n{report}");
    }
    assert_eq!(status(report, "after frees").0, 0, "{fmi:?}\n{report}");
}

#[test]
fn fmi3_refuses_what_set_refuses_and_never_returns_non_finite_numbers() {
    let m = qcm();
    // The premises: --set refuses ks = -5 and accepts cs = -100 (with a warning) and
    // ks = 1e308 with ms = 1.
    assert!(m.values_with(&[("ks".into(), -5.0)]).is_err());
    assert!(m.values_with(&[("cs".into(), -100.0)]).is_ok());
    assert!(m
        .values_with(&[("ks".into(), 1e308), ("ms".into(), 1.0)])
        .is_ok());
    let dir = temp("fmi3");
    let report = drive(&m, Fmi::V3, FMI3_MAIN, &dir);
    let _ = std::fs::remove_dir_all(&dir);

    // The sweep: the FMU refuses what --set refuses, keeps the previous value, names the
    // parameter and the rule.
    let sets = lines(&report, "set");
    assert_eq!(
        sets.len(),
        m.params
            .iter()
            .filter(|p| matches!(p.kind, sprung_dsl::ParamKind::Base { .. }))
            .count()
            * VALUES.len(),
        "{report}"
    );
    for f in &sets {
        let (name, v, ok, msg, before, after) = (f[1], f[2], f[3], f[4], f[5], f[6]);
        let x: f64 = v.parse().unwrap();
        let cli = m.values_with(&[(name.to_string(), x)]);
        let what = format!("{name} = {v}: FMU {ok} `{msg}`, --set {:?}", cli.is_ok());
        if cli.is_err() {
            assert_eq!(ok, "err", "{what}");
            assert!(msg.contains(&format!("parameter `{name}`")), "{what}");
            assert!(
                [
                    "finite number",
                    "negative stiffness",
                    "mass or moment of inertia",
                ]
                .iter()
                .any(|r| msg.contains(r)),
                "{what}"
            );
            assert_eq!(after, before, "{what}: the previous value stays");
        } else if ok == "err" {
            // Only the numbers may refuse more than the checks.
            assert!(
                msg.contains("matrix entry is not finite") || msg.contains("singular"),
                "{what}"
            );
        } else {
            assert_eq!(after.parse::<f64>().unwrap(), x, "{what}");
        }
    }
    // Negative stiffness and negative mass are among the refusals the emitted validate
    // did not make before it followed the model file's checks.
    assert!(
        sets.iter()
            .any(|f| f[1] == "ks" && f[2] == "-5e0" && f[4].contains("negative stiffness")),
        "{report}"
    );

    check_fmi_calls(&report, Fmi::V3);
    // Each refusal was logged at the error status, naming the parameter and the rule, or
    // the variable that is not finite.
    let logs: Vec<String> = lines(&report, "log")
        .iter()
        .map(|f| f[1..].join(" "))
        .collect();
    let logged = |what: &[&str]| {
        logs.iter()
            .any(|l| l.starts_with("3 ") && what.iter().all(|w| l.contains(w)))
    };
    assert!(
        logged(&[
            "fmi3SetFloat64",
            "parameter `ks` = -5",
            "negative stiffness"
        ]),
        "{logs:#?}"
    );
    assert!(logged(&["fmi3DoStep", "the state `xs", "inf"]), "{logs:#?}");
    assert!(
        logged(&[
            "fmi3GetContinuousStateDerivatives",
            "derivative of state `xs'`",
            "inf"
        ]),
        "{logs:#?}"
    );
    assert!(
        logged(&["fmi3GetFloat64", "the output `body_acc`"]),
        "{logs:#?}"
    );
    assert!(!logs.iter().any(|l| l.contains("cs")), "{logs:#?}");
}

#[test]
fn fmi2_refuses_what_set_refuses_and_never_returns_non_finite_numbers() {
    let m = qcm();
    let dir = temp("fmi2");
    let report = drive(&m, Fmi::V2, FMI2_MAIN, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    check_fmi_calls(&report, Fmi::V2);
}

/// A character XML 1.0 forbids in the model's doc, a parameter's doc or an output's doc:
/// `parts` (hence `sprung fmu`) refuses the model with an error at the character's
/// `file:line:col`; the same model without it exports a description roxmltree parses; and
/// `escape` alone, for text that did not come through the check, writes U+FFFD.
#[test]
fn characters_xml_forbids_in_docs_are_refused_at_their_place() {
    let src = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/qcm.sprung"),
    )
    .unwrap();
    // (what, the doc line to put the character in, the text before which it goes: inside
    // the text, since a doc is trimmed and U+0085 is white space)
    let places = [
        ("model `qcm`", "//! Quarter car", "car ("),
        (
            "parameter `ks`",
            "/// Suspension spring stiffness.",
            "stiffness.",
        ),
        ("output `travel`", "/// Suspension travel", "travel"),
    ];
    for c in ['\u{ffff}', '\u{1}', '\u{fffe}', '\u{85}'] {
        for (what, line, before) in places {
            let (li, text) = src
                .lines()
                .enumerate()
                .find(|(_, l)| l.starts_with(line))
                .unwrap();
            let col = text.find(before).unwrap();
            let bad_line = format!("{}{c}{}", &text[..col], &text[col..]);
            let bad = src.replacen(text, &bad_line, 1);
            let m = sprung_dsl::parse(&bad, "bad.sprung")
                .unwrap_or_else(|e| panic!("{c:?} in {what}: the file does not parse: {e}"));
            for fmi in [Fmi::V3, Fmi::V2] {
                let e = sprung_fmu::parts(
                    &m,
                    &Options {
                        fmi,
                        ..Options::default()
                    },
                )
                .unwrap_err()
                .to_string();
                let at = format!(
                    "bad.sprung:{}:{}: error: the doc comment of {what} holds the character U+{:04X}",
                    li + 1,
                    text[..col].chars().count() + 1,
                    c as u32
                );
                assert!(e.contains(&at), "{c:?} {what}: {e}\nexpected {at}");
                assert_eq!(e.matches("error:").count(), 1, "{e}");
            }
            let xml = format!("<a b=\"{}\"/>", sprung_fmu::xml::escape(&bad_line));
            let doc = roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("{e}: {xml}"));
            let b = doc.root_element().attribute("b").unwrap();
            assert!(b.contains('\u{fffd}') && !b.contains(c), "{b:?}");
        }
    }
    // Allowed: tabs, and characters beyond the BMP and private use.
    let fine = src.replacen(
        "Suspension spring stiffness.",
        "Suspension\tspring \u{1F697} \u{E000} stiffness.",
        1,
    );
    let m = sprung_dsl::parse(&fine, "fine.sprung").unwrap();
    for fmi in [Fmi::V3, Fmi::V2] {
        let p = sprung_fmu::parts(
            &m,
            &Options {
                fmi,
                ..Options::default()
            },
        )
        .unwrap();
        let doc = roxmltree::Document::parse(&p.model_description).unwrap();
        assert!(doc.descendants().any(|n| n.attribute("description")
            == Some("Suspension spring \u{1F697} \u{E000} stiffness.")));
    }
}

/// The FMI 3.0 driver of the nonlinear quarter car: event indicators and FMU states.
const NL3_MAIN: &str = r#"
unsafe extern "C" fn logger(_env: *mut c_void, status: Status, _c: *const c_char, m: *const c_char) {
    let m = std::ffi::CStr::from_ptr(m).to_string_lossy();
    println!("log\t{status}\t{m}");
}

unsafe fn step(i: *mut c_void, k: u32) -> Status {
    let mut t = f64::NAN;
    fmi3DoStep(i, f64::from(k) * 1e-3, 1e-3, false, std::ptr::null_mut(), std::ptr::null_mut(),
        std::ptr::null_mut(), &mut t)
}

pub fn main() {
    unsafe {
        let name = c"nl";
        let token = std::ffi::CString::new(INSTANTIATION_TOKEN).unwrap_or_default();
        let me = fmi3InstantiateModelExchange(name.as_ptr(), token.as_ptr(), std::ptr::null(),
            false, false, std::ptr::null_mut(), Some(logger));
        // The road 0.1 m down: the tyre is airborne at once.
        let (vr, y) = (VR_INPUT, -0.1);
        println!("status\tset y\t{}", fmi3SetFloat64(me, &vr, 1, &y, 1));
        fmi3EnterInitializationMode(me, false, 0.0, 0.0, false, 0.0);
        let mut n = 0usize;
        let s = fmi3GetNumberOfEventIndicators(me, &mut n);
        println!("status\tcount\t{s}\t{n}");
        let mut g = [f64::NAN; 4];
        let s = fmi3GetEventIndicators(me, g.as_mut_ptr(), 4);
        println!("status\tindicators\t{s}\t{:?}", g);
        let s = fmi3GetEventIndicators(me, g.as_mut_ptr(), 3);
        println!("status\tthree indicators\t{s}");
        let mut st: *mut c_void = std::ptr::null_mut();
        println!("status\tget state\t{}", fmi3GetFMUState(me, &mut st));
        let flat = 0.0;
        fmi3SetFloat64(me, &vr, 1, &flat, 1);
        let s = fmi3GetEventIndicators(me, g.as_mut_ptr(), 4);
        println!("status\ton the road\t{s}\t{:?}", g);
        println!("status\tset state\t{}", fmi3SetFMUState(me, st));
        let mut back = f64::NAN;
        fmi3GetFloat64(me, &vr, 1, &mut back, 1);
        println!("value\ty back\t{back:e}");
        let mut size = 0usize;
        println!("status\tsize\t{}", fmi3SerializedFMUStateSize(me, st, &mut size));
        let mut buf = vec![0u8; size];
        println!("status\tserialize\t{}", fmi3SerializeFMUState(me, st, buf.as_mut_ptr(), size));
        let mut st2: *mut c_void = std::ptr::null_mut();
        println!("status\tdeserialize\t{}", fmi3DeserializeFMUState(me, buf.as_ptr(), size, &mut st2));
        println!("status\tset deserialized\t{}", fmi3SetFMUState(me, st2));
        let mut st3: *mut c_void = std::ptr::null_mut();
        println!("status\tshort\t{}", fmi3DeserializeFMUState(me, buf.as_ptr(), 3, &mut st3));
        buf[0] ^= 1;
        println!("status\tforeign\t{}", fmi3DeserializeFMUState(me, buf.as_ptr(), size, &mut st3));
        println!("value\tstill null\t{}", if st3.is_null() { 1.0 } else { 0.0 });
        let copy = st;
        println!("status\tfree state\t{}", fmi3FreeFMUState(me, &mut st));
        println!("value\tnulled\t{}", if st.is_null() { 1.0 } else { 0.0 });
        println!("status\tset freed\t{}", fmi3SetFMUState(me, copy));
        let mut again = copy;
        println!("status\tfree freed\t{}", fmi3FreeFMUState(me, &mut again));
        let mut d = [0.0f64; 2];
        let (u, k) = (VR_DER, VR_STATE);
        let seed = 1.0;
        let s = fmi3GetDirectionalDerivative(me, &u, 1, &k, 1, &seed, 1, d.as_mut_ptr(), 1);
        println!("status\tdirectional\t{s}");
        fmi3ExitInitializationMode(me);
        fmi3Terminate(me);
        fmi3FreeInstance(me);

        // Co-Simulation: 20 steps, the state taken, 20 steps, set back, the same 20 steps.
        let cs = fmi3InstantiateCoSimulation(name.as_ptr(), token.as_ptr(), std::ptr::null(),
            false, false, false, false, std::ptr::null(), 0, std::ptr::null_mut(), Some(logger),
            std::ptr::null());
        fmi3SetFloat64(cs, &vr, 1, &y, 1);
        fmi3EnterInitializationMode(cs, false, 0.0, 0.0, false, 0.0);
        fmi3ExitInitializationMode(cs);
        for k in 0..20 {
            step(cs, k);
        }
        let mut st: *mut c_void = std::ptr::null_mut();
        fmi3GetFMUState(cs, &mut st);
        let xu = VR_STATE + 1;
        let mut run = [f64::NAN; 2];
        for r in run.iter_mut() {
            for k in 20..40 {
                step(cs, k);
            }
            fmi3GetFloat64(cs, &xu, 1, r, 1);
            println!("status\trollback\t{}", fmi3SetFMUState(cs, st));
        }
        let (tv, mut now) = (VR_TIME, f64::NAN);
        fmi3GetFloat64(cs, &tv, 1, &mut now, 1);
        let mut t = f64::NAN;
        let s = fmi3DoStep(cs, now, 1e4, false, std::ptr::null_mut(), std::ptr::null_mut(),
            std::ptr::null_mut(), &mut t);
        println!("status\tlong step\t{s}");
        println!("value\trun 1\t{:e}", run[0]);
        println!("value\trun 2\t{:e}", run[1]);
        // Left for the instance to free.
        fmi3FreeInstance(cs);
    }
}
"#;

/// The nonlinear quarter car through the FMI 3.0 glue, under valgrind when installed: its
/// four event indicators are the switching functions (on a 0.1 m step down: the damper at
/// rest on its kink, both stops open by their gaps, the tyre airborne by its static load
/// minus `kt 0.1`); a wrong count is refused. An FMU state set back restores the inputs
/// (and serialised, de-serialised and set; bytes too short or of another FMU are refused),
/// and a Co-Simulation run rolled back by it runs again to the same number; a freed state
/// is refused (set, and freed again) and the importer's pointer nulled; no directional
/// derivatives; a Co-Simulation step longer than 1000 s is refused.
#[test]
fn nonlinear_event_indicators_and_fmu_states_through_the_glue() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/qcm-nonlinear.sprung");
    let m = sprung_dsl::load(&p).unwrap();
    let dir = temp("nl3");
    let report = drive(&m, Fmi::V3, NL3_MAIN, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let (s, rest) = status(&report, "count");
    assert_eq!((s, rest[0]), (0, "4"), "{report}");
    let floats = |t: &str| -> Vec<f64> {
        t.trim_matches(['[', ']'])
            .split(", ")
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let (s, rest) = status(&report, "indicators");
    assert_eq!(s, 0, "{report}");
    // static load (ms + mu) g = 550 * 9.81 N; airborne by kt 0.1 minus it.
    let airborne = 150000.0 * 0.1 - 550.0 * 9.81;
    let got = floats(rest[0]);
    assert_eq!(got.len(), 4, "{report}");
    assert_eq!(&got[..3], &[0.0, -0.06, -0.08], "{report}");
    assert!((got[3] - airborne).abs() < 1e-9 * airborne, "{report}");
    let (s, rest) = status(&report, "on the road");
    let flat = floats(rest[0]);
    assert!(s == 0 && (flat[3] + 550.0 * 9.81).abs() < 1e-9, "{report}");
    for s in [
        "three indicators",
        "set freed",
        "free freed",
        "directional",
        "short",
        "foreign",
        "long step",
    ] {
        assert_eq!(status(&report, s).0, 3, "{s}\n{report}");
    }
    for s in [
        "set y",
        "get state",
        "set state",
        "free state",
        "rollback",
        "size",
        "serialize",
        "deserialize",
        "set deserialized",
    ] {
        assert_eq!(status(&report, s).0, 0, "{s}\n{report}");
    }
    assert_eq!(value(&report, "y back"), -0.1, "{report}");
    assert_eq!(value(&report, "nulled"), 1.0, "{report}");
    assert_eq!(value(&report, "still null"), 1.0, "{report}");
    let (a, b) = (value(&report, "run 1"), value(&report, "run 2"));
    assert!(a == b && a < -0.01, "{a} {b}\n{report}");
    assert!(
        report.contains("providesDirectionalDerivatives is false")
            && report.contains("expected at most 1000 s"),
        "{report}"
    );
}
