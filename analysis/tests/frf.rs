//! Tests of `sprung_ride::frf` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use approx::assert_relative_eq;
use sprung_analysis::figures::{bode_svg, Curve};
use sprung_analysis::frf::*;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};
use std::f64::consts::PI;
use std::path::Path;

fn eval(name: &str) -> Vehicle {
    let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    Vehicle::from_evaluated(
        &sprung_derivation::evaluate_file(Path::new(&path), &[]).expect("model evaluates"),
    )
}

/// A mass `m = 100` on a spring `k = 40000` and a damper `c = 800` to the road.
fn one_dof() -> Vehicle {
    let src = "model one; param m: kg = 100; param k: N/m = 40000; param c: N*s/m = 800;\n\
               mass x = m; road y; tyre t: x -- y = k, damping c;\n";
    Vehicle::from_evaluated(
        &sprung_derivation::evaluate_source(src, "one.sprung", &[]).expect("evaluates"),
    )
}

#[test]
fn one_dof_base_excitation_matches_the_closed_form() {
    // A mass on a spring and damper to the road: |X/Y| = sqrt((k^2 + (c w)^2) /
    // ((k - m w^2)^2 + (c w)^2)); the damper makes the road velocity an input.
    let ev = one_dof();
    assert_eq!(input_names(&ev), ["y", "y'"]);
    let grid = log_grid(0.1, 100.0, 61).unwrap();
    let r = frf(&ev, "y", "x", &grid).unwrap();
    let (m, k, c) = (100.0, 40000.0, 800.0);
    for (f, h) in grid.iter().zip(&r.h) {
        let w = 2.0 * PI * f;
        let want = C64::new(k, c * w) / C64::new(k - m * w * w, c * w);
        assert_relative_eq!(h.re, want.re, epsilon = 1e-9 * want.norm());
        assert_relative_eq!(h.im, want.im, epsilon = 1e-9 * want.norm());
    }
    let fn_hz = (k / m).sqrt() / (2.0 * PI);
    let (fp, _) = r.peaks()[0];
    assert!((fp - fn_hz).abs() < 0.15 * fn_hz, "peak {fp} vs {fn_hz}");
}

/// The peak is the response's, not the grid's: the transmissibility of a mass on a
/// spring and a damper to the road peaks at `w^2 = wn^2 (sqrt(1 + 8 z^2) - 1) / (4 z^2)`
/// with the height `|H|` there. A grid of 8 points over three decades (the largest
/// sample is at 1.93 Hz, far from the 3.03 Hz resonance) reports it to 1e-9.
#[test]
fn the_peak_is_located_between_the_grid_points() {
    let ev = one_dof();
    let (m, k, c) = (100.0f64, 40000.0f64, 800.0f64);
    let wn = (k / m).sqrt();
    let z = c / (2.0 * (k * m).sqrt());
    let wp = wn * (((1.0 + 8.0 * z * z).sqrt() - 1.0) / (4.0 * z * z)).sqrt();
    let height = |w: f64| (C64::new(k, c * w) / C64::new(k - m * w * w, c * w)).norm();
    for points in [8, 61, 400] {
        let r = frf(&ev, "y", "x", &log_grid(0.1, 100.0, points).unwrap()).unwrap();
        let peaks = r.peaks();
        assert_eq!(peaks.len(), 1, "{points}: {peaks:?}");
        let (fp, hp) = peaks[0];
        assert_relative_eq!(fp, wp / (2.0 * PI), max_relative = 1e-9);
        assert_relative_eq!(hp, height(wp), max_relative = 1e-12);
        // Never below the largest sample.
        let top = r.magnitude.iter().copied().fold(0.0, f64::max);
        assert!(hp >= top, "{points}: {hp} < {top}");
    }
    // A response still rising at the end of the range has no peak inside it.
    let r = frf(&ev, "y", "x", &log_grid(0.1, 1.0, 20).unwrap()).unwrap();
    assert!(r.peaks().is_empty(), "{:?}", r.peaks());
}

#[test]
fn quarter_car_transmissibility() {
    let ev = eval("qcm");
    let grid = log_grid(1e-3, 200.0, 400).unwrap();
    let r = frf(&ev, "y", "xs", &grid).unwrap();
    // Static: the body follows the road.
    assert_relative_eq!(r.magnitude[0], 1.0, epsilon = 1e-5);
    assert!(r.phase_deg[0].abs() < 0.1);
    // Peaks near the damped natural frequencies of the modes.
    let md = sprung_analysis::modes::modes(&ev, false).unwrap();
    let body = md.modes[0].frequency_hz;
    let peaks = r.peaks();
    assert!(
        peaks.iter().any(|(f, _)| (f / body - 1.0).abs() < 0.15),
        "{peaks:?} vs {body}"
    );
    // Roll-off: above the wheel hop the transmissibility falls as 1/f^3 or faster
    // without tyre damping (body behind two spring-mass stages, damper in between).
    let a = r.magnitude[r.magnitude.len() - 40];
    let b = *r.magnitude.last().unwrap();
    let ratio = grid[grid.len() - 1] / grid[grid.len() - 40];
    let slope = (b / a).ln() / ratio.ln();
    assert!(slope < -2.8 && slope > -4.2, "slope {slope}");
    // The wheel sees its own hop: wheel transmissibility peaks near the wheel mode.
    let rw = frf(&ev, "y", "xu", &grid).unwrap();
    let wheel = md.modes[1].frequency_hz;
    assert!(rw
        .peaks()
        .iter()
        .any(|(f, _)| (f / wheel - 1.0).abs() < 0.15));
}

#[test]
fn outputs_with_feedthrough_and_actuators() {
    let ev = eval("qcm");
    // The tyre force at 0 Hz is zero (the body follows the road); the travel too.
    let grid = [1e-4, 1.0];
    let r = frf(&ev, "y", "tyre_force", &grid).unwrap();
    assert!(r.magnitude[0] < 1e-3, "{}", r.magnitude[0]);
    // Body acceleration = -w^2 times body displacement at every frequency.
    let grid = log_grid(0.5, 50.0, 20).unwrap();
    let a = frf(&ev, "y", "body_acc", &grid).unwrap();
    let x = frf(&ev, "y", "xs", &grid).unwrap();
    for (i, f) in grid.iter().enumerate() {
        let w = 2.0 * PI * f;
        let want = -x.h[i] * (w * w);
        assert_relative_eq!(a.h[i].re, want.re, epsilon = 1e-8 * want.norm());
        assert_relative_eq!(a.h[i].im, want.im, epsilon = 1e-8 * want.norm());
    }
    let act = eval("qcm-active");
    let r = frf(&act, "u", "xs", &[1e-4]).unwrap();
    // A static actuator force f acts between body and wheel, so the tyre carries no
    // net change: the wheel stays and the body rises by f/ks.
    assert_relative_eq!(r.magnitude[0], 1.0 / 21000.0, max_relative = 1e-4);
    let w = frf(&act, "u", "xu", &[1e-4]).unwrap();
    assert!(w.magnitude[0] < 1e-9, "{}", w.magnitude[0]);
    assert!(frf(&ev, "nope", "xs", &grid).is_err());
    let e = frf(&ev, "y", "nope", &grid).unwrap_err();
    assert!(e.message.contains("body_acc"), "{}", e.message);
}

#[test]
fn element_probes_match_model_outputs() {
    let ev = eval("fcm");
    let ti = ev
        .elements
        .iter()
        .position(|e| e.name == "tyre_rl")
        .unwrap();
    let p = element_probe(&ev, ti, true, "f").unwrap();
    let q = probe(&ev, "tyre_force_rl").unwrap();
    assert!((&p.c - &q.c).norm() < 1e-9 * q.c.norm());
    assert!((&p.d - &q.d).norm() < 1e-9 * q.d.norm().max(1.0));
    let si = ev
        .elements
        .iter()
        .position(|e| e.name == "susp_fl")
        .unwrap();
    let p = element_probe(&ev, si, false, "s").unwrap();
    let q = probe(&ev, "travel_fl").unwrap();
    assert!((&p.c - &q.c).norm() < 1e-12);
}

#[test]
fn unwrap_and_grid() {
    assert_eq!(unwrap_deg(&[170.0, -170.0, -10.0]), [170.0, 190.0, 350.0]);
    let g = log_grid(0.1, 100.0, 4).unwrap();
    assert_relative_eq!(g[1], 1.0, epsilon = 1e-12);
    assert_eq!(g[3], 100.0);
    assert!(log_grid(0.0, 1.0, 10).is_err());
    assert!(log_grid(1.0, 1.0, 10).is_err());
    assert!(log_grid(1.0, 2.0, 1).is_err());
}

#[test]
fn bode_plot_is_an_svg_with_every_curve() {
    let ev = eval("qcm");
    let grid = log_grid(0.1, 100.0, 50).unwrap();
    let r = frf(&ev, "y", "xs", &grid).unwrap();
    let r2 = frf(&ev, "y", "xu", &grid).unwrap();
    let svg = bode_svg(
        "qcm",
        &[
            Curve {
                label: "body".into(),
                frf: &r,
            },
            Curve {
                label: "wheel".into(),
                frf: &r2,
            },
        ],
    )
    .unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("body") && svg.contains("wheel"));
    assert!(svg.matches("<polyline").count() >= 4);
}
