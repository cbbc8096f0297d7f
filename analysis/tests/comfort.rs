//! Tests of `sprung_ride::comfort` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use sprung_analysis::comfort::*;
use sprung_analysis::present::*;
use sprung_analysis::road::parse;
use sprung_analysis::road::Tracks;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};
use std::f64::consts::PI;

fn eval(name: &str) -> Vehicle {
    let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    Vehicle::from_evaluated(
        &sprung_derivation::evaluate_file(std::path::Path::new(&path), &[])
            .expect("model evaluates"),
    )
}

#[test]
fn weightings_match_the_tabulated_factors() {
    for (f, want) in [
        (1.0, 0.482),
        (2.0, 0.531),
        (5.0, 1.039),
        (6.3, 1.054),
        (10.0, 0.988),
        (80.0, 0.132),
    ] {
        let g = Weighting::Wk.magnitude(f);
        assert!((g - want).abs() < 0.0015, "Wk({f}) = {g}, expected {want}");
    }
    for (f, want) in [(1.0, 1.011), (2.0, 0.890), (4.0, 0.512)] {
        let g = Weighting::Wd.magnitude(f);
        assert!((g - want).abs() < 0.0015, "Wd({f}) = {g}, expected {want}");
    }
}

/// `We` in closed form at 1 Hz: `|Ht| = |1 + j| / |j / Q4| = sqrt(2) Q4`, the
/// high-pass `1 / sqrt(1 + 0.4^4)`, the low-pass 1 (to 1e-8); and the a-v transition of
/// `We` at `f` is that of `Wd` at `2 f` (corner 1 Hz instead of 2 Hz).
#[test]
fn rotational_weighting_we_in_closed_form() {
    let want = 2f64.sqrt() * 0.63 / (1.0 + 0.4f64.powi(4)).sqrt();
    let got = Weighting::We.magnitude(1.0);
    assert!((got - want).abs() < 1e-7, "We(1) = {got}, expected {want}");
    let band = |f: f64| {
        let h = f * f / (f.powi(4) + 0.4f64.powi(4)).sqrt();
        let l = 1e4 / (f.powi(4) + 1e8).sqrt();
        h * l
    };
    for f in [0.5, 1.0, 2.0, 4.0, 8.0] {
        let ratio = Weighting::We.magnitude(f) / band(f);
        let wd = Weighting::Wd.magnitude(2.0 * f) / band(2.0 * f);
        assert!((ratio - wd).abs() < 1e-9, "We({f}) vs Wd({})", 2.0 * f);
    }
    assert_eq!(Weighting::We.name(), "We");
}

/// Roll and pitch of the body are weighted with `We` and enter the total value with
/// 0.63 and 0.4 m/rad; their unweighted r.m.s. equals that of the model's own
/// `roll_acc` / `pitch_acc` outputs (the probes are rows of `A`, `B`).
#[test]
fn total_value_adds_the_body_rotations() {
    let spec = parse("iso8608:C,nmax=2").unwrap();
    let opt = |tracks| ComfortOptions {
        speed: 20.0,
        output: None,
        weighting: Weighting::Wk,
        tracks,
        time: None,
    };
    let ev = eval("fcm");
    let c = comfort(&ev, &spec, &opt(Tracks::Independent)).unwrap();
    let axes: Vec<(&str, &str, f64)> = c
        .rotational
        .iter()
        .map(|r| (r.coordinate.as_str(), r.axis, r.k))
        .collect();
    assert_eq!(axes, vec![("phi", "roll", 0.63), ("theta", "pitch", 0.4)]);
    let table = |name: &str| c.outputs.iter().find(|o| o.0 == name).unwrap().2;
    assert!((c.rotational[0].a_rms / table("roll_acc") - 1.0).abs() < 1e-9);
    assert!((c.rotational[1].a_rms / table("pitch_acc") - 1.0).abs() < 1e-9);
    let want = (c.a_w.powi(2)
        + (0.63 * c.rotational[0].a_w).powi(2)
        + (0.4 * c.rotational[1].a_w).powi(2))
    .sqrt();
    assert!((c.a_v - want).abs() < 1e-12 * want);
    assert!(c.a_v > c.a_w * 1.001, "rotations add to the total value");
    // The same road under both tracks: no roll, so only pitch adds.
    let same = comfort(&ev, &spec, &opt(Tracks::Identical)).unwrap();
    assert!(same.rotational[0].a_w < 1e-6 * same.rotational[1].a_w);
    let j = same.to_json();
    assert_eq!(j["rotational"][1]["axis"], "pitch");
    assert!(j["a_v"].is_f64() && j["comfort_a_v"].is_array());
    assert!(same.to_text().contains("(spectral; z, roll, pitch)"));
    // A half car rolls only, a bicycle car pitches only, a quarter car does neither.
    let hcm = comfort(&eval("hcm"), &spec, &opt(Tracks::Independent)).unwrap();
    assert_eq!(hcm.rotational.len(), 1);
    assert_eq!(hcm.rotational[0].axis, "roll");
    let bcm = comfort(&eval("bcm"), &spec, &opt(Tracks::Identical)).unwrap();
    assert_eq!(bcm.rotational.len(), 1);
    assert_eq!(bcm.rotational[0].axis, "pitch");
    let qcm = comfort(&eval("qcm"), &spec, &opt(Tracks::Identical)).unwrap();
    assert!(qcm.rotational.is_empty());
    assert_eq!(qcm.a_v, qcm.a_w);
    assert!(qcm.a_v_time.is_none());
    assert!(!qcm.to_text().contains("total value"));
}

/// With a time simulation, the half car's roll is weighted in the time domain too: one
/// realisation of 28 s agrees with the spectral figures statistically.
#[test]
fn total_value_in_the_time_domain() {
    let spec = parse("iso8608:C,nmax=2").unwrap();
    let c = comfort(
        &eval("hcm"),
        &spec,
        &ComfortOptions {
            speed: 20.0,
            output: None,
            weighting: Weighting::Wk,
            tracks: Tracks::Independent,
            time: Some(TimeOptions {
                duration: 30.0,
                dt: 0.004,
                seed: 5,
            }),
        },
    )
    .unwrap();
    let roll = &c.rotational[0];
    let rt = roll.a_w_time.unwrap();
    assert!((rt / roll.a_w - 1.0).abs() < 0.15, "{rt} vs {}", roll.a_w);
    let t = c.time.as_ref().unwrap();
    let want = (t.a_w.powi(2) + (K_ROLL * rt).powi(2)).sqrt();
    let got = c.a_v_time.unwrap();
    assert!((got - want).abs() < 1e-12 * want);
    assert!((got / c.a_v - 1.0).abs() < 0.15, "{got} vs {}", c.a_v);
    assert!(c.to_json()["time"]["a_v"].is_f64());
}

#[test]
fn time_domain_filter_has_the_weighting_gain() {
    let dt = 1e-3;
    for f in [0.8, 2.0, 6.3, 16.0, 50.0] {
        for w in [Weighting::Wk, Weighting::Wd, Weighting::We] {
            let n = (12.0 / dt) as usize;
            let x: Vec<f64> = (0..n)
                .map(|k| (2.0 * PI * f * k as f64 * dt).sin())
                .collect();
            let y = w.filter(&x, dt).unwrap();
            // Steady state: the last whole periods covering about 4 s.
            let periods = (4.0 * f).ceil();
            let tail = &y[n - (periods / f / dt).round() as usize..];
            let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt();
            let gain = rms * 2f64.sqrt();
            let want = w.magnitude(f);
            assert!(
                (gain / want - 1.0).abs() < 0.01,
                "{w} at {f} Hz: {gain} vs {want}"
            );
        }
    }
}

#[test]
fn figures_of_known_signals() {
    // A sine of amplitude 1: r.m.s. 1/sqrt 2, crest factor sqrt 2, MTVV = a_w,
    // VDV^4 = 3/8 T.
    let dt = 1e-3;
    let t = 10.0;
    let x: Vec<f64> = (0..(t / dt) as usize)
        .map(|k| (2.0 * PI * 5.0 * k as f64 * dt).sin())
        .collect();
    let fig = time_figures(&x, dt);
    assert!((fig.a_w - 0.5f64.sqrt()).abs() < 1e-6);
    assert!((fig.crest_factor.unwrap() - 2f64.sqrt()).abs() < 1e-3);
    assert!((fig.mtvv - fig.a_w).abs() < 1e-3);
    assert!((fig.vdv - (0.375 * t).powf(0.25)).abs() < 1e-4);
    // A single 1 s burst in 10 s of silence: MTVV sees it whole, a_w a tenth of it.
    let y: Vec<f64> = (0..10_000)
        .map(|k| if k < 1000 { 1.0 } else { 0.0 })
        .collect();
    let fig = time_figures(&y, dt);
    assert!((fig.mtvv - 1.0).abs() < 1e-9);
    assert!((fig.a_w - 0.1f64.sqrt()).abs() < 1e-9);
    let z = time_figures(&[0.0; 100], dt);
    assert_eq!(z.crest_factor, None);
}

#[test]
fn comfort_bands_overlap_as_in_annex_c() {
    assert_eq!(comfort_labels(0.2), ["not uncomfortable"]);
    assert_eq!(
        comfort_labels(0.55),
        ["a little uncomfortable", "fairly uncomfortable"]
    );
    assert_eq!(
        comfort_labels(0.9),
        ["fairly uncomfortable", "uncomfortable"]
    );
    assert_eq!(comfort_labels(3.0), ["extremely uncomfortable"]);
}

#[test]
fn quarter_car_comfort_spectral_and_time_agree() {
    let ev = eval("qcm");
    let spec = parse("iso8608:C,nmax=2").unwrap();
    let c = comfort(
        &ev,
        &spec,
        &ComfortOptions {
            speed: 20.0,
            output: None,
            weighting: Weighting::Wk,
            tracks: Tracks::Identical,
            time: Some(TimeOptions {
                duration: 30.0,
                dt: 0.004,
                seed: 3,
            }),
        },
    )
    .unwrap();
    assert_eq!(c.output, "body_acc");
    // The weighting takes power away below 4 Hz, where the body mode lives.
    assert!(c.a_w < c.a_rms);
    let t = c.time.as_ref().unwrap();
    // One realisation over 28 s: statistical agreement.
    assert!((t.a_w / c.a_w - 1.0).abs() < 0.1, "{} vs {}", t.a_w, c.a_w);
    assert!(t.mtvv >= t.a_w && t.crest_factor.unwrap() > 2.0);
    // VDV of a Gaussian-like signal: about (3 a_w^4 T)^(1/4).
    let vdv_gauss = (3.0 * t.a_w.powi(4) * t.duration).powf(0.25);
    assert!(
        (t.vdv / vdv_gauss - 1.0).abs() < 0.15,
        "{} vs {vdv_gauss}",
        t.vdv
    );
    // Static tyre load (ms + mu) g.
    let st = *c.tyres[0].static_load.as_ref().unwrap();
    assert!((st - 550.0 * G).abs() < 1e-6 * st, "{st}");
    assert!(c.tyres[0].relative().unwrap() > 0.0);
    assert_eq!(c.travel[0].element, "susp");
    let tr = c.travel[0].rms_time.unwrap();
    assert!((tr / c.travel[0].rms - 1.0).abs() < 0.15);
    let j = c.to_json();
    assert!(j["a_w"].is_f64() && j["time"]["vdv"].is_f64());
    assert!(!j.to_string().contains("NaN"));
    assert!(sprung_analysis::figures::psd_svg(&c)
        .unwrap()
        .starts_with("<svg"));
}

#[test]
fn static_loads_of_the_full_car_carry_its_weight() {
    let ev = eval("fcm");
    let spec = parse("iso8608:C").unwrap();
    let c = comfort(
        &ev,
        &spec,
        &ComfortOptions {
            speed: 20.0,
            output: None,
            weighting: Weighting::Wk,
            tracks: Tracks::Coherent,
            time: None,
        },
    )
    .unwrap();
    let loads: Vec<f64> = c
        .tyres
        .iter()
        .map(|t| *t.static_load.as_ref().unwrap())
        .collect();
    let total: f64 = loads.iter().sum();
    assert!((total - (1500.0 + 200.0) * G).abs() < 1e-6 * total);
    // The centre of gravity is nearer the front axle (a1 = 1.2 < a2 = 1.6): the front
    // tyres carry more, by the lever rule for the body.
    let front = 1500.0 * G * 1.6 / 2.8 / 2.0 + 50.0 * G;
    assert!((loads[0] - front).abs() < 1e-6 * front, "{loads:?}");
    assert!(c.time.is_none());
    assert!(c.to_json()["time"].is_null());
    // The model's travel output is the stretch of its spring, the same r.m.s.
    let t = c.outputs.iter().find(|o| o.0 == "travel_fl").unwrap();
    assert!((t.2 / c.travel[0].rms - 1.0).abs() < 1e-12);
    assert_eq!(c.outputs.len(), 11 + 7);
}
