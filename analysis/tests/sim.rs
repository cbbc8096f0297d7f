//! Tests of `sprung_lti::sim` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

#![allow(unused_imports)]

use analysis::lti::{Lti, LtiError};
use analysis::present::*;
use analysis::road;
use analysis::road::{Placement, Realise, RoadError, RoadSpec, Tracks};
use analysis::sim::*;
use analysis::{vehicle::Vehicle, FromEvaluated};
use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, Mutex};

fn load(name: &str, set: &[(String, f64)]) -> codegen::Evaluated {
    let p = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    codegen::evaluate_file(std::path::Path::new(&p), set).unwrap()
}

fn run_road(name: &str, spec: &str, method: Method, dt: f64) -> Response {
    let ev = load(name, &[]);
    let lti = Lti::from_evaluated(&ev);
    let values = ev.model.values_with(&[]).unwrap();
    let road = road::parse(spec).unwrap();
    let outs = output_indices(&lti, &[]).unwrap();
    let run = RoadRun {
        grid: Grid {
            dt,
            duration: 2.0,
            method,
        },
        ..RoadRun::default()
    };
    simulate_road(
        &analysis::placement(&ev.model, &values),
        &lti,
        &road,
        &outs,
        &run,
    )
    .unwrap()
}

#[test]
fn zoh_foh_and_rk4_agree_on_a_smooth_bump() {
    let z = run_road("bcm", "harmonic:h=0.05,l=2", Method::Zoh, 2e-4);
    let f = run_road("bcm", "harmonic:h=0.05,l=2", Method::Foh, 2e-4);
    let r = run_road("bcm", "harmonic:h=0.05,l=2", Method::Rk4, 2e-4);
    for name in ["x", "theta", "x1", "x2", "body_acc"] {
        let (a, b, c) = (
            z.column(name).unwrap(),
            f.column(name).unwrap(),
            r.column(name).unwrap(),
        );
        let scale = z.peak(name).unwrap();
        let dzr = a
            .iter()
            .zip(c)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        let dfr = b
            .iter()
            .zip(c)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        // FOH and RK4 both treat the road as continuous: very close; ZOH lags the
        // input by half a step.
        assert!(dfr < 1e-4 * scale, "{name}: foh-rk4 {dfr} vs {scale}");
        assert!(dzr < 2e-2 * scale, "{name}: zoh-rk4 {dzr} vs {scale}");
    }
}

#[test]
fn step_response_settles_at_the_dc_gain() {
    let ev = load("qcm", &[]);
    let lti = Lti::from_evaluated(&ev);
    let g = lti.dc_gain().unwrap();
    let outs = output_indices(&lti, &[]).unwrap();
    let grid = Grid {
        dt: 1e-3,
        duration: 10.0,
        method: Method::Zoh,
    };
    let r = step_response(&lti, 0, 0.1, &outs, &grid).unwrap();
    for (i, name) in lti.outputs.iter().enumerate() {
        let last = *r.column(name).unwrap().last().unwrap();
        let peak = r.peak(name).unwrap();
        assert!(
            (last - 0.1 * g[(i, 0)]).abs() < 1e-4 * peak,
            "{name}: {last}"
        );
    }
}

#[test]
fn unstable_models_are_errors() {
    let ev = load("qcm", &[("cs".into(), -3000.0)]);
    let lti = Lti::from_evaluated(&ev);
    let grid = Grid {
        dt: 1e-3,
        duration: 1.0,
        method: Method::Zoh,
    };
    let err = step_response(&lti, 0, 0.1, &[0], &grid).unwrap_err();
    // A typed cause, with the state space's message and its source chain.
    assert!(
        matches!(err, SimError::Lti(LtiError::Unstable { .. })),
        "{err:?}"
    );
    let e = err.to_string();
    assert!(e.starts_with("unstable: eigenvalue with real part"), "{e}");
}

#[test]
fn tyre_damping_step_jumps_the_wheel_velocity() {
    let ev = load("qcm-tyre-damping", &[]);
    let lti = Lti::from_evaluated(&ev);
    let grid = Grid {
        dt: 1e-5,
        duration: 1e-3,
        method: Method::Zoh,
    };
    // Wheel displacement: x(t) ~ (B_v h) t at first: 0.1 * 300/50 = 0.6 m/s.
    let xu = lti.output_index("xu").unwrap();
    let r = step_response(&lti, 0, 0.1, &[xu], &grid).unwrap();
    let v0 = (r.y[0][1] - r.y[0][0]) / 1e-5;
    assert!((v0 - 0.6).abs() < 0.01, "{v0}");
    // RK4 and ZOH agree on a bump for the tyre-damped model, tyre force included.
    let z = run_road("qcm-tyre-damping", "harmonic:h=0.05,l=2", Method::Zoh, 1e-4);
    let k = run_road("qcm-tyre-damping", "harmonic:h=0.05,l=2", Method::Rk4, 1e-4);
    let scale = z.peak("tyre_force").unwrap();
    let d = z
        .column("tyre_force")
        .unwrap()
        .iter()
        .zip(k.column("tyre_force").unwrap())
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(d < 0.02 * scale, "{d} vs {scale}");
}

#[test]
fn csv_has_header_and_one_line_per_sample() {
    let r = run_road("qcm", "irc", Method::Zoh, 1e-2);
    let csv = r.to_csv();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,xs,xu,body_acc,travel,tyre_defl,tyre_force"
    );
    assert_eq!(csv.lines().count(), 202);
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == 7));
}
