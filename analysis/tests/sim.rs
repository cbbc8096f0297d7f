//! Tests of `sprung_lti::sim` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use nalgebra::DMatrix;
use sprung_analysis::lti::{Lti, LtiError};
use sprung_analysis::present::*;
use sprung_analysis::road;
use sprung_analysis::sim::*;
use sprung_analysis::FromEvaluated;

fn load(name: &str, set: &[(String, f64)]) -> sprung_derivation::Evaluated {
    let p = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    sprung_derivation::evaluate_file(std::path::Path::new(&p), set).unwrap()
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
        &sprung_analysis::placement(&ev.model, &values),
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

/// The loop `simulate` had on nalgebra (`gemv`, `Lti::rk4_step`), for the bit-for-bit
/// check of the fixed-size kernels.
fn reference(lti: &Lti, u: Signals<'_>, outputs: &[usize], grid: &Grid) -> Vec<Vec<f64>> {
    use nalgebra::DVector;
    let (dt, steps, method) = (
        grid.dt,
        (grid.duration / grid.dt).round() as usize,
        grid.method,
    );
    let (red, dv) = lti.eliminate_velocity_inputs();
    let (m, n) = (red.b.ncols(), red.n());
    let pick = |mat: &DMatrix<f64>| {
        let mut r = DMatrix::zeros(outputs.len(), mat.ncols());
        for (k, &o) in outputs.iter().enumerate() {
            r.set_row(k, &mat.row(o));
        }
        r
    };
    let (c, d, dv) = (pick(&red.c), pick(&red.d), pick(&dv));
    let disc = match method {
        Method::Zoh => Some(red.zoh(dt).unwrap()),
        Method::Foh => Some(red.foh(dt).unwrap()),
        Method::Rk4 => None,
    };
    let (mut x, mut xn) = (DVector::zeros(n), DVector::zeros(n));
    let (mut u0, mut r0) = (DVector::zeros(m), DVector::zeros(m));
    let (mut u1, mut r1) = (DVector::zeros(m), DVector::zeros(m));
    let (mut um, mut rm) = (DVector::zeros(m), DVector::zeros(m));
    let mut y = vec![Vec::new(); outputs.len()];
    let mut yk = DVector::zeros(outputs.len());
    u(0.0, u0.as_mut_slice(), r0.as_mut_slice());
    for k in 0..=steps {
        yk.gemv(1.0, &c, &x, 0.0);
        yk.gemv(1.0, &d, &u0, 1.0);
        yk.gemv(1.0, &dv, &r0, 1.0);
        for (col, v) in y.iter_mut().zip(yk.iter()) {
            col.push(*v);
        }
        if k == steps {
            break;
        }
        let tk = k as f64 * dt;
        u((k + 1) as f64 * dt, u1.as_mut_slice(), r1.as_mut_slice());
        match &disc {
            Some(z) => {
                xn.gemv(1.0, &z.phi, &x, 0.0);
                xn.gemv(1.0, &z.gamma0, &u0, 1.0);
                if method == Method::Foh {
                    xn.gemv(1.0, &z.gamma1, &u1, 1.0);
                }
                std::mem::swap(&mut x, &mut xn);
            }
            None => {
                u(tk + 0.5 * dt, um.as_mut_slice(), rm.as_mut_slice());
                x = red.rk4_step(&x, &u0, &um, &u1, dt);
            }
        }
        std::mem::swap(&mut u0, &mut u1);
        std::mem::swap(&mut r0, &mut r1);
    }
    y
}

#[test]
fn the_fixed_size_loop_is_the_nalgebra_loop_bit_for_bit() {
    let u = |t: f64, v: &mut [f64], r: &mut [f64]| {
        for (i, (vi, ri)) in v.iter_mut().zip(r.iter_mut()).enumerate() {
            let w = 3.0 + i as f64;
            *vi = 0.05 * (w * t).sin() + if t >= 0.1 { 0.02 } else { 0.0 };
            *ri = 0.05 * w * (w * t).cos();
        }
    };
    let mut checked = 0;
    for name in ["qcm", "fcm", "qcm-tyre-damping"] {
        let p = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
        if !std::path::Path::new(&p).exists() {
            continue;
        }
        let lti = Lti::from_evaluated(&load(name, &[]));
        let all = output_indices(&lti, &[]).unwrap();
        for method in [Method::Zoh, Method::Foh, Method::Rk4] {
            let grid = Grid {
                dt: 2e-3,
                duration: 1.0,
                method,
            };
            let got = simulate(&lti, &u, &all, &grid).unwrap();
            let want = reference(&lti, &u, &all, &grid);
            for (a, b) in got.y.iter().zip(&want) {
                assert_eq!(a.len(), b.len());
                for (p, q) in a.iter().zip(b) {
                    assert!(p == q, "{name} {method:?}: {p} vs {q}");
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 6, "{checked}");
}
