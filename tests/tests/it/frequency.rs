//! `sprung modes`, `sprung frf`, `sprung comfort` end to end.

use std::f64::consts::PI;

use serde_json::Value;

use crate::common::{sprung, sprung_ok};

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&sprung_ok(args)).expect("valid JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, found {v}"))
}

/// Roots of the quarter car's characteristic polynomial by Durand-Kerner, an
/// independent route from the state matrix.
fn quarter_car_poles(ms: f64, mu: f64, ks: f64, cs: f64, kt: f64) -> Vec<(f64, f64)> {
    let c = [
        cs * (ms + mu) / (ms * mu),
        (ks * (ms + mu) + ms * kt) / (ms * mu),
        cs * kt / (ms * mu),
        ks * kt / (ms * mu),
    ];
    let p = |z: (f64, f64)| {
        // z^4 + c0 z^3 + c1 z^2 + c2 z + c3 by Horner in complex arithmetic.
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let mut acc = (1.0, 0.0);
        for &k in &c {
            acc = mul(acc, z);
            acc.0 += k;
        }
        acc
    };
    let mut r: Vec<(f64, f64)> = (0..4)
        .map(|k| {
            let a = 0.4 + 0.9 * k as f64;
            (10.0 * a.cos(), 10.0 * a.sin())
        })
        .collect();
    for _ in 0..500 {
        for i in 0..4 {
            let mut den = (1.0, 0.0);
            for j in 0..4 {
                if i != j {
                    let d = (r[i].0 - r[j].0, r[i].1 - r[j].1);
                    den = (den.0 * d.0 - den.1 * d.1, den.0 * d.1 + den.1 * d.0);
                }
            }
            let num = p(r[i]);
            let n2 = den.0 * den.0 + den.1 * den.1;
            let q = (
                (num.0 * den.0 + num.1 * den.1) / n2,
                (num.1 * den.0 - num.0 * den.1) / n2,
            );
            r[i] = (r[i].0 - q.0, r[i].1 - q.1);
        }
    }
    r
}

#[test]
fn quarter_car_modes_match_the_characteristic_polynomial() {
    let j = json(&["modes", "models/qcm.sprung", "--format", "json"]);
    let modes = j["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    let poles = quarter_car_poles(500.0, 50.0, 21000.0, 1500.0, 150000.0);
    for m in modes {
        let fr = f(&m["frequency_hz"]);
        let z = f(&m["damping_ratio"]);
        // The pole with this |lambda| and damping ratio is a root of the polynomial.
        let w = 2.0 * PI * fr;
        let (re, im) = (-z * w, w * (1.0 - z * z).sqrt());
        let best = poles
            .iter()
            .map(|p| ((p.0 - re).powi(2) + (p.1 - im).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-6 * w, "{m} vs {poles:?}");
        assert_eq!(m["shape"].as_array().unwrap().len(), 2);
    }
    assert!(f(&modes[0]["frequency_hz"]) < f(&modes[1]["frequency_hz"]));
    assert_eq!(modes[0]["label"], "xs heave");
    assert_eq!(modes[1]["label"], "wheel hop xu");
    assert_eq!(j["coordinates"], serde_json::json!(["xs", "xu"]));
}

#[test]
fn jazar_undamped_frequencies_through_set() {
    let set = [
        "m=840",
        "Ix=820",
        "Iy=1100",
        "a1=1.4",
        "a2=1.47",
        "b1=0.7",
        "b2=0.75",
        "mf=53",
        "mr=76",
        "kf=10000",
        "kr=13000",
        "ktf=200000",
        "ktr=200000",
        "kR=10000",
    ];
    let mut args = vec![
        "modes",
        "models/fcm.sprung",
        "--undamped",
        "--format",
        "json",
    ];
    for s in &set {
        args.push("--set");
        args.push(s);
    }
    let j = json(&args);
    let got: Vec<f64> = j["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| f(&m["frequency_hz"]))
        .collect();
    let want = [0.99, 1.12, 1.46, 8.43, 8.43, 10.0, 10.2];
    assert_eq!(got.len(), 7);
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 0.006 * w.max(1.0), "{got:?}");
    }
    assert!(j["modes"]
        .as_array()
        .unwrap()
        .iter()
        .all(|m| m["damping_ratio"] == 0.0));
}

#[test]
fn every_model_has_finite_labelled_modes() {
    for m in [
        "qcm",
        "qcm-tyre-damping",
        "qcm-active",
        "bcm",
        "hcm",
        "hcm-simple-bar",
        "fcm",
        "fcm-no-bar",
        "fcm-two-bars",
    ] {
        let path = format!("models/{m}.sprung");
        let out = sprung_ok(&["modes", &path, "--format", "json"]);
        assert!(!out.contains("NaN") && !out.contains("inf"), "{m}");
        let j: Value = serde_json::from_str(&out).unwrap();
        let modes = j["modes"].as_array().unwrap();
        let n = j["coordinates"].as_array().unwrap().len();
        // Underdamped pairs count once, so at least one entry per coordinate.
        assert!(
            modes.len() >= n,
            "{m}: {} modes for {n} coordinates",
            modes.len()
        );
        let fr: Vec<f64> = modes.iter().map(|x| f(&x["frequency_hz"])).collect();
        assert!(
            fr.windows(2).all(|w| w[0] <= w[1]),
            "{m}: not sorted {fr:?}"
        );
        for x in modes {
            assert!(!x["label"].as_str().unwrap().is_empty());
            let big = x["shape"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| f(v).abs())
                .fold(0.0, f64::max);
            assert!((big - 1.0).abs() < 1e-12, "{m}: shape not normalised");
        }
        let text = sprung_ok(&["modes", &path]);
        assert!(text.contains("what moves"));
    }
}

#[test]
fn full_car_modes_name_what_moves() {
    let text = sprung_ok(&["modes", "models/fcm.sprung"]);
    for l in [
        "body heave",
        "body pitch",
        "body roll",
        "wheel hop x1 (front left)",
    ] {
        assert!(text.contains(l), "{l} missing in\n{text}");
    }
}

#[test]
fn quarter_car_transmissibility_from_the_cli() {
    let j = json(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--fmin",
        "0.01",
        "--fmax",
        "100",
        "--points",
        "300",
        "--format",
        "json",
    ]);
    let mag: Vec<f64> = j["magnitude"].as_array().unwrap().iter().map(f).collect();
    assert_eq!(mag.len(), 300);
    assert!((mag[0] - 1.0).abs() < 1e-3);
    assert!(mag[299] < 1e-3);
    let peak = f(&j["peaks"][0]["freq_hz"]);
    let md = json(&["modes", "models/qcm.sprung", "--format", "json"]);
    let body = f(&md["modes"][0]["frequency_hz"]);
    assert!((peak / body - 1.0).abs() < 0.2, "{peak} vs {body}");
    assert_eq!(j["unit"], "m/m (transmissibility)");
}

#[test]
fn frf_csv_plot_and_vary() {
    let dir = std::env::temp_dir().join(format!("sprung-frf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("t.svg");
    let svg_s = svg.display().to_string();
    let csv = sprung_ok(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "body_acc",
        "--vary",
        "ks=15000,21000,30000",
        "--points",
        "40",
        "--plot",
        &svg_s,
        "--format",
        "csv",
    ]);
    let head = csv.lines().next().unwrap();
    assert_eq!(
        head,
        "freq_hz,magnitude[ks=15000],phase_deg[ks=15000],magnitude[ks=21000],phase_deg[ks=21000],magnitude[ks=30000],phase_deg[ks=30000]"
    );
    assert_eq!(csv.lines().count(), 41);
    let body = std::fs::read_to_string(&svg).unwrap();
    assert!(body.contains("ks=15000") && body.contains("ks=30000"));
    // Above the body mode (4.1 Hz, row 21) a stiffer spring passes more of the road.
    let row: Vec<f64> = csv
        .lines()
        .nth(22)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((row[0] - 4.1).abs() < 0.1, "{row:?}");
    assert!(row[1] < row[3] && row[3] < row[5], "{row:?}");
    // Single curve CSV.
    let one = sprung_ok(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "travel",
        "--points",
        "5",
        "--format",
        "csv",
    ]);
    assert!(one.starts_with("freq_hz,magnitude,db,phase_deg\n"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn frf_errors() {
    let out = sprung(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "nope",
    ]);
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("unknown output `nope`") && out.stderr.contains("body_acc"));
    let out = sprung(&["frf", "models/qcm.sprung", "--input", "q", "--output", "xs"]);
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("expected one of: y"), "{}", out.stderr);
    let out = sprung(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--fmin",
        "10",
        "--fmax",
        "1",
    ]);
    assert_eq!(out.code, 2);
    let out = sprung(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--vary",
        "ks=1,x",
    ]);
    assert_eq!(out.code, 2);
    // A plot into a folder that does not exist: an error, and no file left behind.
    let bad = std::env::temp_dir()
        .join("sprung-no-such-dir-xyz")
        .join("p.svg");
    let out = sprung(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--points",
        "5",
        "--plot",
        &bad.display().to_string(),
    ]);
    assert_eq!(out.code, 1);
    assert!(out.stdout.is_empty());
    assert!(!bad.exists());
    let out = sprung(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--points",
        "5",
        "--plot",
        "p.txt",
    ]);
    // A usage error, as `--fmin 0` is: found before any number is computed.
    assert_eq!(out.code, 2, "{}", out.stderr);
    assert!(out
        .stderr
        .contains("expected a plot file ending in .svg or .png"));
}

#[test]
fn frf_png_plot() {
    let dir = std::env::temp_dir().join(format!("sprung-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("b.png");
    sprung_ok(&[
        "frf",
        "models/bcm.sprung",
        "--input",
        "y2",
        "--output",
        "pitch_acc",
        "--points",
        "30",
        "--plot",
        &png.display().to_string(),
    ]);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 1,
        "a temporary file was left"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn tyre_damping_road_velocity_is_folded_into_the_road_input() {
    // With tyre damping the road velocity y' is a state-space input of its own; the
    // response to the road y includes it, so the static transmissibility is still 1.
    let j = json(&[
        "frf",
        "models/qcm-tyre-damping.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--fmin",
        "0.001",
        "--fmax",
        "1",
        "--points",
        "3",
        "--format",
        "json",
        "--set",
        "cu=300",
    ]);
    assert!((f(&j["magnitude"][0]) - 1.0).abs() < 1e-4);
}

#[test]
fn full_car_comfort_spectral() {
    let j = json(&[
        "comfort",
        "models/fcm.sprung",
        "--road",
        "iso8608:C",
        "--speed",
        "20",
        "--no-time",
        "--format",
        "json",
    ]);
    let aw = f(&j["a_w"]);
    assert!(aw > 0.1 && aw < 3.0, "{aw}");
    assert!(aw < f(&j["a_rms"]));
    assert!(j["time"].is_null() && j["time_note"].is_string());
    assert_eq!(j["weighting"], "Wk");
    assert_eq!(j["output"], "body_acc");
    assert!(!j["comfort"].as_array().unwrap().is_empty());
    let tyres = j["tyre_load"].as_array().unwrap();
    assert_eq!(tyres.len(), 4);
    let total: f64 = tyres.iter().map(|t| f(&t["static_load_n"])).sum();
    assert!((total - 1700.0 * 9.81).abs() < 1e-6 * total);
    assert_eq!(j["suspension_travel"].as_array().unwrap().len(), 4);
    // One class rougher doubles every r.m.s.
    let d = json(&[
        "comfort",
        "models/fcm.sprung",
        "--road",
        "iso8608:D",
        "--no-time",
        "--format",
        "json",
    ]);
    assert!((f(&d["a_w"]) / aw - 2.0).abs() < 1e-9);
}

#[test]
fn quarter_car_comfort_with_time_figures_and_plot() {
    let dir = std::env::temp_dir().join(format!("sprung-comfort-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("psd.svg");
    let j = json(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:B,nmax=2",
        "--speed",
        "15",
        "--duration",
        "12",
        "--dt",
        "0.005",
        "--format",
        "json",
        "--plot",
        &svg.display().to_string(),
    ]);
    let t = &j["time"];
    for k in ["a_w", "vdv", "mtvv", "peak", "crest_factor"] {
        assert!(f(&t[k]) > 0.0, "{k}: {t}");
    }
    assert!(f(&t["mtvv"]) >= f(&t["a_w"]));
    assert!((f(&t["a_w"]) / f(&j["a_w"]) - 1.0).abs() < 0.25);
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("Wk") && plot.contains("weighted"));
    let text = sprung_ok(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:B",
        "--no-time",
    ]);
    assert!(text.contains("weighted r.m.s. a_w (Wk)") && text.contains("tyre"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn comfort_errors() {
    let out = sprung(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "step:0.1",
        "--no-time",
    ]);
    assert_eq!(out.code, 1);
    assert!(
        out.stderr.contains("expected a random road"),
        "{}",
        out.stderr
    );
    // A bad road spec is bad input (exit 1), as for `simulate`.
    let out = sprung(&["comfort", "models/qcm.sprung", "--road", "iso8608:Z"]);
    assert_eq!(out.code, 1);
    let out = sprung(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:C",
        "--speed",
        "-3",
    ]);
    assert_eq!(out.code, 2);
    let out = sprung(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:C",
        "--weighting",
        "wz",
    ]);
    assert_eq!(out.code, 2);
    let out = sprung(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:C",
        "--output",
        "xs",
        "--no-time",
    ]);
    // Only translational accelerations can be weighted.
    assert_eq!(out.code, 1);
    assert!(
        out.stderr.contains("expected a translational acceleration"),
        "{}",
        out.stderr
    );
    let out = sprung(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:C",
        "--duration",
        "2",
    ]);
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("--duration"));
    let out = sprung(&[
        "comfort",
        "models/qcm.sprung",
        "--road",
        "iso8608:C",
        "--set",
        "cs=-3000",
    ]);
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("unstable"), "{}", out.stderr);
}
