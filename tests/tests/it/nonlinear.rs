//! `sprung simulate` on models with nonlinear elements, end to end.

use serde_json::Value;

use crate::common::{sprung, sprung_ok};

/// The bundled nonlinear quarter car.
fn qcm_nl() -> &'static str {
    "models/qcm-nonlinear.sprung"
}

fn columns(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); head.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(v.parse::<f64>().unwrap());
        }
    }
    (head, cols)
}

#[test]
fn a_kerb_drop_lifts_the_wheel_by_default_and_rk4_agrees() {
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "simulate",
            qcm_nl(),
            "--road",
            "step:h=-0.1,x0=0.1",
            "--duration",
            "0.5",
        ];
        a.extend_from_slice(extra);
        a
    };
    let (head, d) = columns(&sprung_ok(&args(&["--dt", "0.001"])));
    assert_eq!(&head[..3], ["t", "xs", "xu"]);
    let load = &d[head.iter().position(|h| h == "tyre_load").unwrap()];
    // Static load before the drop, airborne (zero up to rounding) from 0.01 s to 0.0586 s.
    assert!((load[0] - 5395.5).abs() < 1e-9);
    let airborne = load.iter().filter(|v| v.abs() < 1e-6).count();
    assert!(
        (48..=50).contains(&airborne),
        "{airborne} samples in the air"
    );
    assert!(load.iter().all(|v| *v > -1e-6));
    // RK4 at 0.1 ms on the same grid of outputs agrees closely.
    let (_, r) = columns(&sprung_ok(&args(&["--method", "rk4", "--dt", "0.0001"])));
    let xs = &d[1];
    let peak = xs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (k, v) in xs.iter().enumerate() {
        assert!((r[1][10 * k] - v).abs() < 1e-6 * peak, "sample {k}");
    }
}

#[test]
fn json_gives_the_summary_with_the_time_in_the_air() {
    let out = sprung_ok(&[
        "simulate",
        qcm_nl(),
        "--road",
        "step:h=-0.1,x0=0.1",
        "--duration",
        "1",
        "--format",
        "json",
    ]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["method"], "dopri");
    let els = v["summary"]["elements"].as_array().unwrap();
    let tyre = els.iter().find(|e| e["kind"] == "tyre").unwrap();
    // The peer's reference: in the air 0.01000-0.05857 s.
    let iv = tyre["intervals_s"].as_array().unwrap();
    assert_eq!(iv.len(), 1);
    assert!((iv[0][0].as_f64().unwrap() - 0.01).abs() < 1e-12);
    assert!((iv[0][1].as_f64().unwrap() - 0.058574519817).abs() < 1e-9);
    assert_eq!(tyre["min_contact_force"], 0.0);
    let reb = els.iter().find(|e| e["kind"] == "rebound_stop").unwrap();
    assert!((reb["active_s"].as_f64().unwrap() - 0.02446).abs() < 1e-4);
    assert!(v["summary"]["peak_body_acc"]["value"].as_f64().unwrap() < -10.0);
    assert_eq!(
        v["outputs"]["xs"].as_array().unwrap().len(),
        v["t"].as_array().unwrap().len()
    );
}

#[test]
fn exact_linear_methods_and_stray_tolerances_are_refused() {
    let o = sprung(&[
        "simulate",
        qcm_nl(),
        "--road",
        "step:0.1",
        "--method",
        "zoh",
    ]);
    assert_ne!(o.code, 0);
    assert!(
        o.stderr.contains("exact only for linear models") && o.stderr.contains("dopri"),
        "{}",
        o.stderr
    );
    let o = sprung(&[
        "simulate",
        "models/qcm.sprung",
        "--road",
        "step:0.1",
        "--rtol",
        "1e-6",
    ]);
    assert_ne!(o.code, 0);
    assert!(o.stderr.contains("--method dopri"), "{}", o.stderr);
    let o = sprung(&["simulate", qcm_nl(), "--road", "step:0.1", "--rtol", "-1"]);
    assert_ne!(o.code, 0);
    assert!(o.stderr.contains("--rtol -1"), "{}", o.stderr);
}

#[test]
fn linear_models_keep_their_exact_path() {
    let a = [
        "simulate",
        "models/qcm.sprung",
        "--road",
        "irc",
        "--duration",
        "1",
    ];
    let default = sprung_ok(&a);
    let mut z = a.to_vec();
    z.extend(["--method", "zoh"]);
    assert_eq!(default, sprung_ok(&z));
    // dopri on a linear model is the same response to the integration tolerance.
    let mut d = a.to_vec();
    d.extend(["--method", "dopri", "--rtol", "1e-10"]);
    let (_, x) = columns(&default);
    let (_, y) = columns(&sprung_ok(&d));
    // The IRC bump is read held over each step by ZOH and continuously by dopri: they
    // agree to the ZOH lag, not to rounding.
    let peak = x[1].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let e = x[1]
        .iter()
        .zip(&y[1])
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(e < 2e-2 * peak, "{e} vs {peak}");
}
