//! Tests of `sprung_ride::modes` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use nalgebra::{Complex, DMatrix, DVector};
use sprung_analysis::modes::*;
use std::f64::consts::PI;
type CVec = nalgebra::DVector<Complex<f64>>;
use approx::assert_relative_eq;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};

fn eval(name: &str, set: &[(&str, f64)]) -> Vehicle {
    let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    let set: Vec<(String, f64)> = set.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    Vehicle::from_evaluated(
        &sprung_derivation::evaluate_file(std::path::Path::new(&path), &set)
            .expect("model evaluates"),
    )
}

/// Roots of a real polynomial (coefficients highest power first) by the companion
/// matrix, an independent route from the state matrix.
fn poly_roots(c: &[f64]) -> Vec<Complex<f64>> {
    let n = c.len() - 1;
    let mut comp = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        comp[(0, j)] = -c[j + 1] / c[0];
    }
    for i in 1..n {
        comp[(i, i - 1)] = 1.0;
    }
    comp.complex_eigenvalues().iter().copied().collect()
}

#[test]
fn quarter_car_poles_are_the_roots_of_its_characteristic_equation() {
    let ev = eval("qcm", &[]);
    let (ms, mu, ks, cs, kt) = (500.0, 50.0, 21000.0, 1500.0, 150000.0);
    // det([ms s^2 + cs s + ks, -(cs s + ks)]; [-(cs s + ks), mu s^2 + cs s + ks + kt]).
    let c = [
        ms * mu,
        cs * (ms + mu),
        ks * (ms + mu) + ms * kt,
        cs * kt,
        ks * kt,
    ];
    let roots = poly_roots(&c);
    let md = modes(&ev, false).unwrap();
    assert_eq!(md.modes.len(), 2);
    for m in &md.modes {
        let best = roots
            .iter()
            .map(|r| (r - m.eigenvalue).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-8 * m.eigenvalue.norm(), "{m:?} vs {roots:?}");
        let l = m.eigenvalue;
        assert_relative_eq!(m.damping_ratio.unwrap(), -l.re / l.norm(), epsilon = 1e-12);
    }
    assert_eq!(md.modes[0].label, "xs heave");
    assert_eq!(md.modes[1].label, "wheel hop xu");
    // The body mode moves the body most, in phase with the wheel.
    assert_eq!(md.modes[0].shape[0], 1.0);
    assert!(md.modes[0].shape[1] > 0.0 && md.modes[0].shape[1] < 0.5);
}

#[test]
fn eigenvectors_satisfy_the_quadratic_eigenproblem() {
    let ev = eval("fcm", &[]);
    let num = &ev;
    let md = modes(&ev, false).unwrap();
    assert_eq!(md.modes.len(), 7);
    let c = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
    for m in &md.modes {
        let l = m.eigenvalue;
        let v = CVec::from_fn(7, |i, _| Complex::from_polar(m.shape[i].abs(), 0.0))
            .zip_map(&DVector::from_vec(m.phase_deg.clone()), |a, p| {
                Complex::from_polar(a.re, p.to_radians())
            });
        let r = (c(&num.m) * (l * l) + c(&num.c) * l + c(&num.k)) * &v;
        let scale = (c(&num.k) * &v).norm();
        assert!(
            r.norm() < 1e-6 * scale,
            "{}: residual {}",
            m.label,
            r.norm()
        );
    }
}

#[test]
fn quarter_car_benchmarks_of_references_section_5() {
    // TU Delft: 410/45 kg, ks 25.5 kN/m, kt 230 kN/m: about 1.19 and 12.0 Hz.
    let ev = eval(
        "qcm",
        &[
            ("ms", 410.0),
            ("mu", 45.0),
            ("ks", 25500.0),
            ("kt", 230000.0),
        ],
    );
    let md = modes(&ev, true).unwrap();
    assert!((md.modes[0].frequency_hz - 1.19).abs() < 0.01);
    assert!((md.modes[1].frequency_hz - 12.0).abs() < 0.2);
    // MATLAB active suspension example: 300/60 kg, 16 and 190 kN/m: 1.12 / 9.33 Hz
    // by the approximate formulas; the exact undamped ones lie close.
    let ev = eval(
        "qcm",
        &[
            ("ms", 300.0),
            ("mu", 60.0),
            ("ks", 16000.0),
            ("kt", 190000.0),
        ],
    );
    let md = modes(&ev, true).unwrap();
    assert!((md.modes[0].frequency_hz - 1.12).abs() < 0.02);
    assert!((md.modes[1].frequency_hz - 9.33).abs() < 0.15);
    // Exact: the two roots of det(K - w^2 M) = 0.
    let (ms, mu, ks, kt) = (300.0f64, 60.0, 16000.0, 190000.0);
    let b = ks * (ms + mu) + ms * kt;
    let disc = (b * b - 4.0 * ms * mu * ks * kt).sqrt();
    let w_lo = ((b - disc) / (2.0 * ms * mu)).sqrt() / (2.0 * PI);
    let w_hi = ((b + disc) / (2.0 * ms * mu)).sqrt() / (2.0 * PI);
    assert_relative_eq!(md.modes[0].frequency_hz, w_lo, max_relative = 1e-10);
    assert_relative_eq!(md.modes[1].frequency_hz, w_hi, max_relative = 1e-10);
}

#[test]
fn jazar_full_car_undamped_frequencies() {
    // REFERENCES.md section 4: 0.99, 1.12, 1.46, 8.43, 8.43, 10.0, 10.2 Hz.
    let ev = eval(
        "fcm",
        &[
            ("m", 840.0),
            ("Ix", 820.0),
            ("Iy", 1100.0),
            ("a1", 1.4),
            ("a2", 1.47),
            ("b1", 0.7),
            ("b2", 0.75),
            ("mf", 53.0),
            ("mr", 76.0),
            ("kf", 10000.0),
            ("kr", 13000.0),
            ("ktf", 200000.0),
            ("ktr", 200000.0),
            ("kR", 10000.0),
        ],
    );
    let md = modes(&ev, true).unwrap();
    let f: Vec<f64> = md.modes.iter().map(|m| m.frequency_hz).collect();
    let want = [0.99, 1.12, 1.46, 8.43, 8.43, 10.0, 10.2];
    for (g, w) in f.iter().zip(want) {
        assert!((g - w).abs() < 0.006 * w.max(1.0), "{f:?}");
    }
    for m in &md.modes[..3] {
        assert!(m.label.starts_with("body "), "{}", m.label);
    }
    for m in &md.modes[3..] {
        assert!(m.label.starts_with("wheel hop "), "{}", m.label);
    }
}

#[test]
fn undamped_agrees_with_the_characteristic_polynomial_of_bcm() {
    // det(K - w^2 M) for bcm: compare every undamped frequency with the roots of the
    // polynomial in w^2, by evaluating the determinant there.
    let ev = eval("bcm", &[]);
    let num = &ev;
    let md = modes(&ev, true).unwrap();
    for m in &md.modes {
        let w2 = (2.0 * PI * m.frequency_hz).powi(2);
        let d = (&num.k - &num.m * w2).determinant();
        let d0 = num.k.determinant();
        assert!(d.abs() < 1e-9 * d0.abs(), "{}: det {d}", m.frequency_hz);
    }
    assert_eq!(md.modes.len(), 4);
    assert!(md.modes.iter().any(|m| m.label.starts_with("body pitch")));
    assert!(md.modes.iter().any(|m| m.label == "wheel hop x1 (front)"));
}

#[test]
fn without_damping_the_poles_of_a_are_the_undamped_frequencies() {
    // Two independent routes: the Schur form of the state matrix and the symmetric
    // generalised eigenproblem K v = w^2 M v.
    let ev = eval("fcm", &[("cf", 0.0), ("cr", 0.0)]);
    let damped = modes(&ev, false).unwrap();
    let undamped = modes(&ev, true).unwrap();
    assert_eq!(damped.modes.len(), 7);
    for (d, u) in damped.modes.iter().zip(&undamped.modes) {
        assert_relative_eq!(d.frequency_hz, u.frequency_hz, max_relative = 1e-9);
        assert!(d.damping_ratio.unwrap().abs() < 1e-9);
        assert_eq!(d.label, u.label);
    }
}

#[test]
fn half_car_wheel_modes_are_in_phase_then_anti_phase() {
    // The anti-roll bar stiffens only the anti-phase (tramp) wheel motion.
    let ev = eval("hcm", &[]);
    let md = modes(&ev, false).unwrap();
    let l: Vec<&str> = md.modes.iter().map(|m| m.label.as_str()).collect();
    assert_eq!(
        l,
        [
            "body heave",
            "body roll",
            "wheel hop x1 (left) + x2 (right), in phase",
            "wheel hop x1 (left) + x2 (right), anti-phase"
        ]
    );
}

#[test]
fn rigid_body_modes_are_reported_once_with_zero_frequency() {
    let src = "model free; param m: kg = 10; param k: N/m = 1000; param c: N*s/m = 5;\n\
               mass a = m; mass b = m; spring s: a -- b = k; damper d: a -- b = c;\n";
    let ev = Vehicle::from_evaluated(
        &sprung_derivation::evaluate_source(src, "free.sprung", &[]).expect("evaluates"),
    );
    let md = modes(&ev, false).unwrap();
    assert_eq!(md.modes.len(), 2, "{:?}", md.modes);
    assert!(md.modes[0].rigid);
    assert_eq!(md.modes[0].frequency_hz, 0.0);
    assert_eq!(md.modes[0].damping_ratio, None);
    assert_relative_eq!(md.modes[0].shape[1], 1.0, epsilon = 1e-9);
    let w = (2.0f64 * 1000.0 / 10.0).sqrt();
    assert_relative_eq!(
        md.modes[1].frequency_hz,
        w / (2.0 * PI),
        max_relative = 1e-9
    );
    assert_relative_eq!(
        md.modes[1].damping_ratio.unwrap(),
        5.0 / (2.0 * (1000.0f64 * 10.0 / 2.0).sqrt()),
        max_relative = 1e-6
    );
    let j = md.to_json();
    assert!(j["modes"][0]["damping_ratio"].is_null());
}
