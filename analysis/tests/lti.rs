//! Tests of `sprung_lti::lti` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector};
use sprung_analysis::lti::*;
use sprung_analysis::FromEvaluated;

fn qcm() -> sprung_derivation::Evaluated {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/qcm.sprung");
    sprung_derivation::evaluate_file(std::path::Path::new(p), &[]).unwrap()
}

#[test]
fn outputs_are_coordinates_then_named() {
    let l = Lti::from_evaluated(&qcm());
    assert_eq!(
        l.outputs,
        ["xs", "xu", "body_acc", "travel", "tyre_defl", "tyre_force"]
    );
    assert_eq!(l.output_units[0], "m");
    assert_eq!(l.inputs, ["y"]);
    // DC gain of a road step: body and wheel follow the road, no static travel.
    let g = l.dc_gain().unwrap();
    assert_relative_eq!(g[(0, 0)], 1.0, epsilon = 1e-12);
    assert_relative_eq!(g[(1, 0)], 1.0, epsilon = 1e-12);
    assert_relative_eq!(g[(3, 0)], 0.0, epsilon = 1e-12);
}

#[test]
fn rk4_stability_limits() {
    let one = |a: DMatrix<f64>| {
        let n = a.nrows();
        Lti::new(
            a,
            DMatrix::zeros(n, 1),
            DMatrix::zeros(1, n),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    };
    // x' = -2 x: the real-axis limit of RK4 is z = -2.785293563..., so dt = 1.3926.
    let l = one(DMatrix::from_element(1, 1, -2.0));
    let dt = l.rk4_max_dt().unwrap();
    assert_relative_eq!(dt, 2.785_293_563_405_282 / 2.0, epsilon = 1e-9);
    assert!(l.rk4_stable(dt) && !l.rk4_stable(1.001 * dt) && l.rk4_stable(0.5 * dt));
    // An undamped oscillator at 3 rad/s: the imaginary-axis limit is 2 sqrt(2).
    let l = one(DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -9.0, 0.0]));
    assert_relative_eq!(l.rk4_max_dt().unwrap(), 8f64.sqrt() / 3.0, epsilon = 1e-6);
    // Nothing limits a pure integrator; an unstable model has no stable step.
    assert_eq!(one(DMatrix::zeros(1, 1)).rk4_max_dt(), None);
    assert!(one(DMatrix::zeros(1, 1)).rk4_stable(1e6));
    assert_eq!(one(DMatrix::from_element(1, 1, 0.5)).rk4_max_dt(), None);
    // The quarter car: RK4 free response decays just below the limit, grows above.
    let l = Lti::from_evaluated(&qcm());
    let dt = l.rk4_max_dt().unwrap();
    assert!(l.rk4_stable(dt) && !l.rk4_stable(1.01 * dt));
    let run = |dt: f64| {
        let z = DVector::zeros(1);
        let mut x = DVector::from_element(4, 0.01);
        for _ in 0..100_000 {
            x = l.rk4_step(&x, &z, &z, &z, dt);
            if x.norm() > 1e6 {
                break;
            }
        }
        x.norm() / 0.02
    };
    assert!(run(0.98 * dt) < 1e-6, "{}", run(0.98 * dt));
    assert!(run(1.02 * dt) > 1e6, "{}", run(1.02 * dt));
}

#[test]
fn zoh_matches_closed_form_first_order() {
    // x' = -2 x + 3 u: Phi = e^-2dt, Gamma = 1.5 (1 - e^-2dt).
    let l = Lti::new(
        DMatrix::from_element(1, 1, -2.0),
        DMatrix::from_element(1, 1, 3.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let dt = 0.1;
    let z = l.zoh(dt).unwrap();
    assert_relative_eq!(z.phi[(0, 0)], (-0.2f64).exp(), epsilon = 1e-14);
    assert_relative_eq!(
        z.gamma0[(0, 0)],
        1.5 * (1.0 - (-0.2f64).exp()),
        epsilon = 1e-14
    );
    // FOH with a ramp input u = t is exact: x(t) = 1.5 t - 0.75 (1 - e^-2t).
    let f = l.foh(dt).unwrap();
    let mut x = 0.0;
    for k in 0..10 {
        let (u0, u1) = (k as f64 * dt, (k + 1) as f64 * dt);
        x = f.phi[(0, 0)] * x + f.gamma0[(0, 0)] * u0 + f.gamma1[(0, 0)] * u1;
    }
    let t: f64 = 1.0;
    assert_relative_eq!(
        x,
        1.5 * t - 0.75 * (1.0 - (-2.0 * t).exp()),
        epsilon = 1e-12
    );
}

#[test]
fn negative_damping_is_unstable() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/qcm.sprung");
    let ev = sprung_derivation::evaluate_file(std::path::Path::new(p), &[("cs".into(), -3000.0)])
        .unwrap();
    let l = Lti::from_evaluated(&ev);
    match l.check_stable() {
        Err(LtiError::Unstable { real_part, .. }) => assert!(real_part > 0.0),
        other => panic!("expected unstable, got {other:?}"),
    }
    assert!(Lti::from_evaluated(&qcm()).check_stable().is_ok());
}

#[test]
fn tf_canonical_form_has_the_right_dc_gain() {
    let l = tf(&[1.0, 5.0, 5.0], &[1.0, 1.65, 5.0, 6.5, 2.0]).unwrap();
    assert_relative_eq!(l.dc_gain().unwrap()[(0, 0)], 2.5, epsilon = 1e-12);
    let l = tf(&[8.0, 18.0, 32.0], &[1.0, 6.0, 14.0, 24.0]).unwrap();
    assert_relative_eq!(l.dc_gain().unwrap()[(0, 0)], 32.0 / 24.0, epsilon = 1e-12);
}

#[test]
fn combined_inputs_add_up() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/bcm.sprung");
    let ev = sprung_derivation::evaluate_file(std::path::Path::new(p), &[]).unwrap();
    let l = Lti::from_evaluated(&ev);
    let both = l.combine_inputs(&[(0, 1.0), (1, 1.0)], "y").unwrap();
    let g = l.dc_gain().unwrap();
    let gb = both.dc_gain().unwrap();
    for r in 0..g.nrows() {
        assert_relative_eq!(gb[(r, 0)], g[(r, 0)] + g[(r, 1)], epsilon = 1e-9);
    }
    // Both roads up by 1: the body heaves by 1 without pitch.
    assert_relative_eq!(gb[(0, 0)], 1.0, epsilon = 1e-9);
    assert_relative_eq!(gb[(1, 0)], 0.0, epsilon = 1e-9);
    assert!(l.combine_inputs(&[(5, 1.0)], "y").is_err());
}

#[test]
fn velocity_inputs_are_eliminated_exactly() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/qcm-tyre-damping.sprung"
    );
    let ev = sprung_derivation::evaluate_file(std::path::Path::new(p), &[]).unwrap();
    let l = Lti::from_evaluated(&ev);
    assert_eq!(l.inputs, ["y", "y'"]);
    let (r, dv) = l.eliminate_velocity_inputs();
    assert_eq!(r.inputs, ["y"]);
    // Same DC gain (a constant road has no velocity).
    let g = l.dc_gain().unwrap();
    let gr = r.dc_gain().unwrap();
    for i in 0..g.nrows() {
        assert_relative_eq!(g[(i, 0)], gr[(i, 0)], epsilon = 1e-9, max_relative = 1e-9);
    }
    // The tyre force reads the road velocity directly: cu = 300.
    let tf = l.output_index("tyre_force").unwrap();
    assert_relative_eq!(dv[(tf, 0)], 300.0, epsilon = 1e-9);
    // x(0+) = B_v h for a step of height h.
    let x = l.restore_state(&DVector::zeros(4), &DVector::from_element(1, 0.1));
    assert_relative_eq!(x[3], 0.1 * 300.0 / 50.0, epsilon = 1e-12);
}
