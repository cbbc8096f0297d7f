//! Tests of `sprung_lti::stepinfo` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use sprung_analysis::lti::tf;
use sprung_analysis::lti::Lti;
use sprung_analysis::stepinfo::*;
use sprung_analysis::FromEvaluated;

/// Rounds to 4 significant digits.
fn sig4(v: f64) -> String {
    format!("{v:.3e}")
}

/// Brute force: the response on a fine ZOH grid, crossings by linear interpolation
/// (independent of the root finding above).
fn brute(l: &Lti, dt: f64, horizon: f64) -> (f64, f64, f64, f64) {
    use sprung_analysis::sim::{step_response, Grid, Method};
    let g = Grid {
        dt,
        duration: horizon,
        method: Method::Zoh,
    };
    let r = step_response(l, 0, 1.0, &[0], &g).unwrap();
    let (t, y) = (&r.t, &r.y[0]);
    let yf = l.dc_gain().unwrap()[(0, 0)];
    let cross = |lvl: f64| {
        let k = y.iter().position(|v| *v >= lvl).unwrap();
        t[k - 1] + (lvl - y[k - 1]) / (y[k] - y[k - 1]) * dt
    };
    let rise = cross(0.9 * yf) - cross(0.1 * yf);
    let k = y.iter().rposition(|v| (v - yf).abs() > 0.02 * yf).unwrap();
    let (e0, e1) = (
        (y[k] - yf).abs() - 0.02 * yf,
        (y[k + 1] - yf).abs() - 0.02 * yf,
    );
    let settle = t[k] + e0 / (e0 - e1) * dt;
    let (kp, peak) = y
        .iter()
        .enumerate()
        .fold((0, 0.0), |a, (i, v)| if *v > a.1 { (i, *v) } else { a });
    (rise, settle, peak, t[kp])
}

#[test]
fn matlab_reference_one() {
    let l = tf(&[1.0, 5.0, 5.0], &[1.0, 1.65, 5.0, 6.5, 2.0]).unwrap();
    let s = stepinfo(&l, 0, 0, &StepOptions::default()).unwrap();
    // MATLAB's figures (REFERENCES.md §2) come from its own sample grid; the exact
    // ones agree with them to 0.1 % (peak time 0.5 %: the peak is flat).
    for (got, exp, tol) in [
        (s.rise_time.unwrap(), 3.8456, 1e-3),
        (s.settling_time.unwrap(), 27.9762, 1e-3),
        (s.settling_min.unwrap(), 2.0689, 1e-3),
        (s.settling_max.unwrap(), 2.6873, 1e-3),
        (s.overshoot.unwrap(), 7.4915, 5e-3),
        (s.peak, 2.6873, 1e-3),
        (s.peak_time, 8.0530, 5e-3),
    ] {
        assert!((got - exp).abs() <= tol * exp, "{got} vs MATLAB {exp}");
    }
    // Four significant digits of the exact response: python-control at dt = 1e-4
    // (3.8434, 27.980) and the brute-force grid here.
    assert_eq!(sig4(s.rise_time.unwrap()), "3.843e0");
    assert_eq!(sig4(s.settling_time.unwrap()), "2.798e1");
    let (r, st, p, pt) = brute(&l, 1e-3, 40.0);
    assert_eq!(sig4(s.rise_time.unwrap()), sig4(r));
    assert_eq!(sig4(s.settling_time.unwrap()), sig4(st));
    assert_eq!(sig4(s.peak), sig4(p));
    assert!((s.peak_time - pt).abs() < 2e-3);
    assert_eq!(s.undershoot, Some(0.0));
    assert!((s.steady_state - 2.5).abs() < 1e-12);
}

#[test]
fn matlab_reference_two() {
    let l = tf(&[8.0, 18.0, 32.0], &[1.0, 6.0, 14.0, 24.0]).unwrap();
    let s = stepinfo(&l, 0, 0, &StepOptions::default()).unwrap();
    for (got, exp) in [
        (s.rise_time.unwrap(), 0.2087),
        (s.settling_time.unwrap(), 3.4972),
        (s.settling_min.unwrap(), 1.1956),
        (s.overshoot.unwrap(), 26.5302),
        (s.peak, 1.6871),
    ] {
        assert!((got - exp).abs() <= 1e-3 * exp, "{got} vs MATLAB {exp}");
    }
    assert_eq!(sig4(s.rise_time.unwrap()), "2.087e-1");
    assert_eq!(sig4(s.settling_time.unwrap()), "3.497e0");
    assert_eq!(sig4(s.settling_min.unwrap()), "1.196e0");
    // MATLAB's 1.6871 @ 0.5987 s is its grid's sample; the exact peak is a hair
    // higher and later (python-control at dt = 1e-4: 1.6872 @ 0.608 s).
    assert_eq!(sig4(s.peak), "1.687e0");
    assert!((s.peak_time - 0.608).abs() < 1e-3, "{}", s.peak_time);
    let (r, st, p, pt) = brute(&l, 1e-4, 6.0);
    assert_eq!(sig4(s.rise_time.unwrap()), sig4(r));
    assert_eq!(sig4(s.settling_time.unwrap()), sig4(st));
    assert_eq!(sig4(s.peak), sig4(p));
    assert!((s.peak_time - pt).abs() < 2e-4);
    assert_eq!(s.settling_max, Some(s.peak));
    let o = StepOptions {
        settling_threshold: 0.005,
        ..StepOptions::default()
    };
    let s = stepinfo(&l, 0, 0, &o).unwrap();
    assert_eq!(sig4(s.settling_time.unwrap()), "4.890e0");
}

#[test]
fn second_order_closed_forms() {
    for &(zeta, wn) in &[(0.1, 2.0), (0.3, 5.0), (0.5, 1.0), (0.7, 10.0)] {
        let l = tf(&[wn * wn], &[1.0, 2.0 * zeta * wn, wn * wn]).unwrap();
        for amp in [1.0, -0.1] {
            let o = StepOptions {
                amplitude: amp,
                ..StepOptions::default()
            };
            let s = stepinfo(&l, 0, 0, &o).unwrap();
            let wd = wn * (1.0f64 - zeta * zeta).sqrt();
            let os = 100.0 * (-zeta * std::f64::consts::PI / (1.0f64 - zeta * zeta).sqrt()).exp();
            assert!((s.overshoot.unwrap() - os).abs() < 1e-8 * os, "{zeta}");
            assert!(
                (s.peak_time - std::f64::consts::PI / wd).abs() < 1e-9,
                "{zeta}"
            );
            assert!((s.peak - amp.abs() * (1.0 + os / 100.0)).abs() < 1e-9);
            assert!((s.steady_state - amp).abs() < 1e-12);
            // Settling: the envelope bound exp(-zeta wn t)/sqrt(1-zeta^2) = 0.02 is
            // an upper bound, and the true time is within one half period of it.
            let env = -(0.02 * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
            let ts = s.settling_time.unwrap();
            assert!(
                ts <= env + 1e-9 && ts > env - std::f64::consts::PI / wd,
                "{ts} {env}"
            );
        }
    }
}

#[test]
fn first_order_rise_time_is_ln9_tau() {
    let tau: f64 = 0.25;
    let l = tf(&[1.0], &[tau, 1.0]).unwrap();
    let s = stepinfo(&l, 0, 0, &StepOptions::default()).unwrap();
    assert!((s.rise_time.unwrap() - tau * 9f64.ln()).abs() < 1e-10);
    assert!((s.settling_time.unwrap() - tau * 50f64.ln()).abs() < 1e-10);
    assert_eq!(s.overshoot, Some(0.0));
}

fn qcm(set: &[(String, f64)], file: &str) -> Lti {
    let p = format!("{}/../models/{file}.sprung", env!("CARGO_MANIFEST_DIR"));
    Lti::from_evaluated(&sprung_derivation::evaluate_file(std::path::Path::new(&p), set).unwrap())
}

#[test]
fn zero_final_value_is_reported_not_nan() {
    let l = qcm(&[], "qcm");
    let o = l.output_index("travel").unwrap();
    let s = stepinfo(
        &l,
        0,
        o,
        &StepOptions {
            amplitude: 0.1,
            ..StepOptions::default()
        },
    )
    .unwrap();
    assert_eq!(s.rise_time, None);
    assert!(s.reason(Metric::RiseTime).unwrap().contains("final value"));
    assert!(s.peak > 0.0 && s.settling_time_peak_error.unwrap() > 0.0);
    let j = serde_json::to_string(&s.to_json()).unwrap();
    assert!(j.contains("\"rise_time\":null") && !j.contains("NaN"));
}

#[test]
fn an_output_the_input_does_not_reach_is_zero() {
    let p = format!("{}/../models/hcm.sprung", env!("CARGO_MANIFEST_DIR"));
    let l = Lti::from_evaluated(
        &sprung_derivation::evaluate_file(std::path::Path::new(&p), &[]).unwrap(),
    );
    let both = l.combine_inputs(&[(0, 1.0), (1, 1.0)], "y").unwrap();
    let phi = l.output_index("phi").unwrap();
    let s = stepinfo(&both, 0, phi, &StepOptions::default()).unwrap();
    assert_eq!((s.peak, s.steady_state, s.rise_time), (0.0, 0.0, None));
    assert!(s
        .reason(Metric::SettlingTime)
        .unwrap()
        .contains("does not respond"));
}

#[test]
fn unstable_model_is_an_error() {
    let l = qcm(&[("cs".into(), -3000.0)], "qcm");
    let e = stepinfo(&l, 0, 0, &StepOptions::default()).unwrap_err();
    assert!(e
        .to_string()
        .starts_with("unstable: eigenvalue with real part"));
}

#[test]
fn tyre_damping_impulse_is_exact() {
    // With cu -> 0 the tyre-damped model tends to the plain one.
    let a = stepinfo(
        &qcm(&[("cu".into(), 1e-9)], "qcm-tyre-damping"),
        0,
        0,
        &StepOptions::default(),
    )
    .unwrap();
    let b = stepinfo(&qcm(&[], "qcm"), 0, 0, &StepOptions::default()).unwrap();
    assert!(
        (a.peak - b.peak).abs() < 1e-9
            && (a.rise_time.unwrap() - b.rise_time.unwrap()).abs() < 1e-9
    );
    // With damping, the impulse of the road velocity acts at t = 0: compare with the
    // full (not eliminated) system driven by a short ramp (velocity A/eps over eps),
    // integrated by RK4, which tends to the step as eps -> 0.
    let l = qcm(&[], "qcm-tyre-damping");
    let xu = l.output_index("xu").unwrap();
    let c = stepinfo(&l, 0, xu, &StepOptions::default()).unwrap();
    let (eps, dt) = (1e-5, 1e-6);
    let mut x = nalgebra::DVector::zeros(4);
    let u = |t: f64| {
        let (v, r) = if t < eps {
            (t / eps, 1.0 / eps)
        } else {
            (1.0, 0.0)
        };
        nalgebra::DVector::from_vec(vec![v, r])
    };
    let mut t = 0.0;
    let mut best = (0.0f64, 0.0f64);
    while t < 0.06 {
        x = l.rk4_step(&x, &u(t), &u(t + dt / 2.0), &u(t + dt), dt);
        t += dt;
        if x[1].abs() > best.0 {
            best = (x[1].abs(), t);
        }
    }
    // The wheel's first overshoot peak (the global peak of xu is the wheel hop).
    assert!(
        (c.peak - best.0).abs() < 1e-4 * c.peak,
        "{} vs {}",
        c.peak,
        best.0
    );
    assert!(
        (c.peak_time - best.1).abs() < 1e-4,
        "{} vs {}",
        c.peak_time,
        best.1
    );
    let f = l.output_index("tyre_force").unwrap();
    let s = stepinfo(&l, 0, f, &StepOptions::default()).unwrap();
    assert!(s.notes.iter().any(|(k, _)| k == "impulse"));
    // A velocity input alone cannot be stepped.
    assert!(stepinfo(&l, 1, 0, &StepOptions::default()).is_err());
}
