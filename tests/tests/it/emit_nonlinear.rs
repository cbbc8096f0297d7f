//! The emitted code of the nonlinear models (`generated::qcm_nonlinear`,
//! `generated::fcm_nonlinear` and the fixture with every law through a coupled mass matrix)
//! against the runtime path's reference semantics (`sprung_derivation::Numeric::rhs`,
//! `outputs_at`, `NlElement::correction_at`), at random valid parameters and at random
//! states wide enough to put every element in every regime (stops open and engaged, wheels
//! on the road and in the air, dampers in compression and rebound, tables on every
//! segment): the corrections, the derivative, the outputs and one RK4 step to 1e-12
//! relative, a 300-step RK4 trajectory through a kerb drop to 1e-10, the static loads
//! against the contract's closed forms, the `load` outputs never negative, and the typed
//! refusals of `Model::new`.

use crate::common::{model_path, root};
use crate::generated::{close_terms, random_overrides, rk4_numeric, term_scales, Rng};

/// Largest difference relative to the reference's largest entry (absolute below 1).
fn rel(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    got.iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

macro_rules! check_nonlinear {
    ($test:ident, $module:ident, $path:expr, $states:expr) => {
        #[test]
        fn $test() {
            use generated::$module as g;
            let path = $path;
            let model = sprung_dsl::load(&path).unwrap();
            let d = sprung_derivation::derive(&model).unwrap();
            assert_eq!(g::NONLINEAR_ELEMENT_COUNT, d.nl.len());
            let nl_names: Vec<&str> = d.nl.iter().map(|e| e.name.as_str()).collect();
            assert_eq!(g::NONLINEAR_ELEMENTS, nl_names.as_slice());
            let loads: Vec<usize> = d
                .out_rows
                .iter()
                .enumerate()
                .filter(|(_, r)| r.static_load.is_some())
                .map(|(o, _)| o)
                .collect();
            // Every regime of every element is met: (zero, non-zero) corrections for
            // stops and tyres, (negative, positive) rates for dampers.
            let mut seen = vec![[false; 2]; d.nl.len()];
            let (mut worst, mut worst_rk4) = (0.0f64, 0.0f64);
            let mut rng = Rng::new(0x4E4C ^ g::STATES as u64);
            for trial in 0..40 {
                let set = if trial == 0 {
                    Vec::new()
                } else {
                    random_overrides(&model, &mut rng)
                };
                let values = model.values_with(&set).unwrap();
                let num = sprung_derivation::Numeric::new(&d, &values).unwrap();
                let p = if trial == 0 {
                    g::Params::DEFAULT
                } else {
                    let arr: Vec<f64> = set.iter().map(|(_, v)| *v).collect();
                    g::Params::from_array(arr.as_slice().try_into().unwrap())
                };
                let gm = g::Model::new(&p).unwrap();
                let p32 = g::f32::Params::from_array(p.to_array().map(|v| v as f32));
                let m32 = g::f32::Model::new(&p32).unwrap();
                // At rest, the `load` outputs are the static loads.
                let rest = gm.outputs(&[0.0; g::STATES], &[0.0; g::INPUTS]);
                for &o in &loads {
                    assert!(
                        (rest[o] - num.y0[o]).abs() <= 1e-12 * num.y0[o].abs(),
                        "static load {o}: {} vs {}",
                        rest[o],
                        num.y0[o]
                    );
                }
                for _ in 0..$states {
                    let mut x = [0.0; g::STATES];
                    let mut u = [0.0; g::INPUTS];
                    for (i, v) in x.iter_mut().enumerate() {
                        *v = if i < g::DOF {
                            rng.range(-0.12, 0.12)
                        } else {
                            rng.range(-2.5, 2.5)
                        };
                    }
                    for (j, v) in u.iter_mut().enumerate() {
                        *v = if j < g::ROADS {
                            rng.range(-0.12, 0.12)
                        } else {
                            rng.range(-2.5, 2.5)
                        };
                    }
                    let f = gm.corrections(&x, &u);
                    for (k, e) in num.nl.iter().enumerate() {
                        let want = e.correction_at(&x, &u);
                        let err = (f[k] - want).abs() / want.abs().max(1.0);
                        worst = worst.max(err);
                        assert!(err <= 1e-12, "{}: correction {} vs {want}", e.name, f[k]);
                        let (_, cd) = e.compression_at(&x, &u);
                        let regime = match e.law {
                            sprung_derivation::numeric::Law::Asymmetric { .. }
                            | sprung_derivation::numeric::Law::Table { .. } => cd > 0.0,
                            _ => want != 0.0,
                        };
                        seen[k][usize::from(regime)] = true;
                    }
                    let (sdx, sy) = term_scales(&num, &x, &u);
                    let mut dx = vec![0.0; g::STATES];
                    num.rhs(&x, &u, &mut dx);
                    let e = close_terms("derivative", &gm.derivative(&x, &u), &dx, &sdx, 1e-12);
                    worst = worst.max(e);
                    let mut y = vec![0.0; g::OUTPUTS];
                    num.outputs_at(&x, &u, &mut y);
                    let yg = gm.outputs(&x, &u);
                    let e = close_terms("outputs", &yg, &y, &sy, 1e-12);
                    worst = worst.max(e);
                    for &o in &loads {
                        assert!(yg[o] >= 0.0 || !g::OUTPUT_NAMES[o].contains("load"));
                    }
                    let dt = rng.range(1e-4, 2e-3);
                    let want = rk4_numeric(&num, &x, &u, dt);
                    let e = rel(&gm.rk4_step(&x, &u, dt), &want);
                    worst_rk4 = worst_rk4.max(e);
                    assert!(e <= 1e-12, "rk4: {e:e}");
                    // Single precision follows to f32 rounding (the kinks are continuous).
                    let d32: Vec<f64> = m32
                        .derivative(&x.map(|v| v as f32), &u.map(|v| v as f32))
                        .iter()
                        .map(|&v| f64::from(v))
                        .collect();
                    close_terms("f32 derivative", &d32, &dx, &sdx, 1e-5);
                }
            }
            for (k, s) in seen.iter().enumerate() {
                assert!(
                    s[0] && s[1],
                    "{}: a regime never met: {s:?}",
                    d.nl[k].name
                );
            }
            eprintln!(
                "{}: worst relative difference {worst:e} (corrections, derivative, outputs), {worst_rk4:e} (rk4)",
                g::NAME
            );

            // A trajectory: 300 RK4 steps of 1 ms through a 0.1 m kerb drop under every
            // wheel from static equilibrium, emitted against RK4 over `Numeric::rhs`.
            let num = sprung_derivation::Numeric::new(&d, &model.defaults()).unwrap();
            let gm = g::Model::new(&g::Params::DEFAULT).unwrap();
            let mut u = [0.0; g::INPUTS];
            for v in u.iter_mut().take(g::ROADS) {
                *v = -0.1;
            }
            let mut x = [0.0; g::STATES];
            let mut xr = x.to_vec();
            let mut airborne = 0;
            for _ in 0..300 {
                x = gm.rk4_step(&x, &u, 1e-3);
                xr = rk4_numeric(&num, &xr, &u, 1e-3);
                let e = rel(&x, &xr);
                assert!(e <= 1e-10, "trajectory: {e:e}");
                let y = gm.outputs(&x, &u);
                airborne += loads.iter().filter(|&&o| y[o] == 0.0).count();
            }
            assert!(airborne > 0, "no wheel left the road on a 0.1 m drop");
        }
    };
}

check_nonlinear!(
    emitted_qcm_nonlinear_matches_the_runtime_semantics,
    qcm_nonlinear,
    model_path("qcm-nonlinear.sprung"),
    60
);
check_nonlinear!(
    emitted_fcm_nonlinear_matches_the_runtime_semantics,
    fcm_nonlinear,
    model_path("fcm-nonlinear.sprung"),
    60
);
check_nonlinear!(
    emitted_bicycle_nonlinear_matches_the_runtime_semantics,
    fixture_nonlinear_bicycle,
    root().join("generated/fixtures/nonlinear-bicycle.sprung"),
    60
);
check_nonlinear!(
    emitted_coupled_nonlinear_matches_the_runtime_semantics,
    fixture_nonlinear_coupled,
    root().join("generated/fixtures/nonlinear-coupled.sprung"),
    60
);

/// `Model::switches` (the FMU's event indicators) against `sprung_laws::Law::switches` of
/// the runtime path's laws (`Numeric`, the laws the runtime plant integrates): their count
/// `SWITCHES`, their values to 1e-12 of each function's terms and their signs, at random
/// states in every regime and along an RK4 run through a kerb drop (wheels in the air and
/// landing, stops engaging), in f64 and, to f32 rounding, in f32.
macro_rules! check_switches {
    ($test:ident, $module:ident, $path:expr) => {
        #[test]
        fn $test() {
            use generated::$module as g;
            let model = sprung_dsl::load(&$path).unwrap();
            let d = sprung_derivation::derive(&model).unwrap();
            let num = sprung_derivation::Numeric::new(&d, &model.defaults()).unwrap();
            let count: usize = num.nl.iter().map(|e| e.law.switch_count()).sum();
            assert_eq!(g::SWITCHES, count);
            let gm = g::Model::new(&g::Params::DEFAULT).unwrap();
            let m32 = g::f32::Model::new(&g::f32::Params::from_array(
                g::Params::DEFAULT.to_array().map(|v| v as f32),
            ))
            .unwrap();
            // The laws' switching functions and the scale of their terms.
            let want = |x: &[f64], u: &[f64]| -> (Vec<f64>, Vec<f64>) {
                let (mut v, mut s) = (Vec::new(), Vec::new());
                for e in &num.nl {
                    let (c, cd) = e.compression_at(x, u);
                    let mut gk = vec![0.0; e.law.switch_count()];
                    e.law.switches(c, cd, &mut gk);
                    for (k, gv) in gk.into_iter().enumerate() {
                        let (a, b, dd) = e.law.switch_affine(k);
                        v.push(gv);
                        s.push(a.abs() + (b * c).abs() + (dd * cd).abs());
                    }
                }
                (v, s)
            };
            let mut states: Vec<([f64; g::STATES], [f64; g::INPUTS])> = Vec::new();
            let mut rng = Rng::new(0x5357 ^ g::STATES as u64);
            for _ in 0..200 {
                let mut x = [0.0; g::STATES];
                let mut u = [0.0; g::INPUTS];
                for (i, v) in x.iter_mut().enumerate() {
                    *v = rng.range(-0.12, 0.12) * if i < g::DOF { 1.0 } else { 20.0 };
                }
                for (j, v) in u.iter_mut().enumerate() {
                    *v = rng.range(-0.12, 0.12) * if j < g::ROADS { 1.0 } else { 20.0 };
                }
                states.push((x, u));
            }
            let mut u = [0.0; g::INPUTS];
            for v in u.iter_mut().take(g::ROADS) {
                *v = -0.1;
            }
            let mut x = [0.0; g::STATES];
            for _ in 0..300 {
                x = gm.rk4_step(&x, &u, 1e-3);
                states.push((x, u));
            }
            let mut signs = vec![[false; 2]; g::SWITCHES];
            for (x, u) in &states {
                let got = gm.switches(x, u);
                let (w, s) = want(x, u);
                let g32 = m32.switches(&x.map(|v| v as f32), &u.map(|v| v as f32));
                for k in 0..g::SWITCHES {
                    let tol = 1e-12 * s[k].max(1.0);
                    assert!(
                        (got[k] - w[k]).abs() <= tol,
                        "switch {k}: {} vs {}",
                        got[k],
                        w[k]
                    );
                    if w[k].abs() > tol {
                        assert_eq!(got[k] > 0.0, w[k] > 0.0, "switch {k}: sign");
                        signs[k][usize::from(w[k] > 0.0)] = true;
                    }
                    assert!(
                        (f64::from(g32[k]) - w[k]).abs() <= 1e-4 * s[k].max(1.0),
                        "f32 switch {k}: {} vs {}",
                        g32[k],
                        w[k]
                    );
                }
            }
            // Every switching function is met on both sides.
            for (k, s) in signs.iter().enumerate() {
                assert!(s[0] && s[1], "switch {k} never changes sign: {s:?}");
            }
        }
    };
}

check_switches!(
    emitted_switches_of_qcm_nonlinear_are_the_laws,
    qcm_nonlinear,
    model_path("qcm-nonlinear.sprung")
);
check_switches!(
    emitted_switches_of_fcm_nonlinear_are_the_laws,
    fcm_nonlinear,
    model_path("fcm-nonlinear.sprung")
);
check_switches!(
    emitted_switches_of_the_bicycle_fixture_are_the_laws,
    fixture_nonlinear_bicycle,
    root().join("generated/fixtures/nonlinear-bicycle.sprung")
);
check_switches!(
    emitted_switches_of_the_coupled_fixture_are_the_laws,
    fixture_nonlinear_coupled,
    root().join("generated/fixtures/nonlinear-coupled.sprung")
);

/// The static loads of the emitted models are the contract's closed forms
/// (`../shared/peers/nonlinear/models_nl.py`): the quarter car's `(ms + mu) g`, the full
/// car's `m g a2 / (a1 + a2) / 2 + mf g` in front and `m g a1 / (a1 + a2) / 2 + mr g` at
/// the rear.
#[test]
fn emitted_static_loads_are_the_contracts() {
    use generated::{fcm_nonlinear as f, qcm_nonlinear as q};
    let m = q::Model::new(&q::Params::DEFAULT).unwrap();
    let y = m.outputs(&[0.0; q::STATES], &[0.0; q::INPUTS]);
    let o = q::OUTPUT_NAMES
        .iter()
        .position(|n| *n == "tyre_load")
        .unwrap();
    assert!((y[o] - 5395.5).abs() < 1e-9, "{}", y[o]);
    let m = f::Model::new(&f::Params::DEFAULT).unwrap();
    let y = m.outputs(&[0.0; f::STATES], &[0.0; f::INPUTS]);
    let p = f::Params::DEFAULT;
    let front = p.m * p.g * p.a2 / (p.a1 + p.a2) / 2.0 + p.mf * p.g;
    let rear = p.m * p.g * p.a1 / (p.a1 + p.a2) / 2.0 + p.mr * p.g;
    for (name, want) in [
        ("tyre_load_fl", front),
        ("tyre_load_fr", front),
        ("tyre_load_rl", rear),
        ("tyre_load_rr", rear),
    ] {
        let o = f::OUTPUT_NAMES.iter().position(|n| *n == name).unwrap();
        assert!(
            (y[o] - want).abs() < 1e-9 * want,
            "{name}: {} vs {want}",
            y[o]
        );
    }
    // Every correction is zero at rest: the static equilibrium is an equilibrium.
    assert_eq!(
        m.corrections(&[0.0; f::STATES], &[0.0; f::INPUTS]),
        [0.0; f::NONLINEAR_ELEMENT_COUNT]
    );
    assert!(m
        .derivative(&[0.0; f::STATES], &[0.0; f::INPUTS])
        .iter()
        .all(|v| *v == 0.0));
}

/// `Model::new` refuses parameters that give no static equilibrium or invalid laws with
/// typed errors, never a panic.
#[test]
fn emitted_nonlinear_refusals_are_typed() {
    use generated::qcm_nonlinear as q;
    let p = |f: &dyn Fn(&mut q::Params)| {
        let mut p = q::Params::DEFAULT;
        f(&mut p);
        q::Model::new(&p)
    };
    // No tyre stiffness: the car floats, `K` is singular, the static load undefined.
    assert_eq!(p(&|p| p.kt = 0.0), Err(q::ParamError::NoEquilibrium));
    assert_eq!(
        p(&|p| {
            p.kt = 0.0;
            p.ks = 0.0
        }),
        Err(q::ParamError::NoEquilibrium)
    );
    assert_eq!(
        p(&|p| p.gap_bump = -0.01),
        Err(q::ParamError::InvalidLaw { element: "bump" })
    );
    assert_eq!(
        p(&|p| p.k_rebstop = -1.0),
        Err(q::ParamError::InvalidLaw { element: "rebound" })
    );
    assert_eq!(p(&|p| p.g = 0.0), Err(q::ParamError::InvalidGravity));
    assert_eq!(
        p(&|p| p.g = f64::INFINITY),
        Err(q::ParamError::NonFinite { name: "g" })
    );
    for e in [
        q::ParamError::NoEquilibrium,
        q::ParamError::InvalidLaw { element: "bump" },
        q::ParamError::InvalidGravity,
    ] {
        let text = format!("{e}");
        assert!(!text.is_empty() && !text.ends_with('.'), "{text}");
    }
    let m32 = q::f32::Model::new(&q::f32::Params {
        kt: 0.0,
        ..q::f32::Params::DEFAULT
    });
    assert_eq!(m32, Err(q::ParamError::NoEquilibrium));
}

/// `sprung fmu` exports a nonlinear model (its event indicators are the laws' switching
/// functions; `fmu/tests/check_fmpy.py` runs it); `sprung codegen` emits it.
#[test]
fn fmu_exports_nonlinear_models_and_codegen_emits_them() {
    let dir = std::env::temp_dir().join(format!("sprung-nl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("qcm-nonlinear.fmu");
    let out_s = out.display().to_string();
    let r = crate::common::sprung(&["fmu", "models/qcm-nonlinear.sprung", "--out", &out_s]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(std::fs::metadata(&out).unwrap().len() > 0);
    std::fs::remove_dir_all(&dir).unwrap();
    let text = crate::common::sprung_ok(&["codegen", "models/fcm-nonlinear.sprung"]);
    let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(
        "pub fn corrections( &self, x: &State, u: &Input, ) -> [Real; NONLINEAR_ELEMENT_COUNT]"
    ));
    assert!(text.contains("fn solve_pivoted<const N: usize>"));
}

/// A road edge in the emitted code is the runtime's: on a pothole under the damped,
/// lift-off front tyres of the coupled fixture, the firmware's loop (`road_edge` at each
/// edge, then `rk4_step` with the right-continuous heights and zero road rates, as
/// `Model::road_edge` documents) gives the states of `sprung simulate --method rk4`'s
/// library path to rounding. Its down edge moves nothing (the tyres' damping cannot
/// pull), its far edge pushes with `ct dh`; a loop that skips `road_edge` misses that
/// push and is far off.
#[test]
fn emitted_road_edge_and_rk4_step_match_sprung_simulate_rk4_on_a_pothole() {
    use generated::fixture_nonlinear_coupled as g;
    use sprung_analysis::nonlinear::{self as nl, NlMethod, Plant};
    use sprung_analysis::{FromEvaluated, PlantFromEvaluated};
    let path = root().join("generated/fixtures/nonlinear-coupled.sprung");
    let ev = sprung_derivation::evaluate_file(&path, &[]).unwrap();
    let lti = sprung_analysis::lti::Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    let (dt, duration, speed, x0, depth, len) = (1e-3, 0.2, 10.0, 0.1, 0.04, 0.5);
    let outs: Vec<usize> = (0..g::DOF).collect();
    assert!(lti.outputs[..g::DOF]
        .iter()
        .zip(g::STATE_NAMES)
        .all(|(a, b)| a == b));
    let rr = sprung_analysis::sim::RoadRun {
        grid: sprung_analysis::sim::Grid {
            dt,
            duration,
            method: sprung_analysis::sim::Method::Rk4,
        },
        speed,
        seed: 1,
        tracks: sprung_analysis::road::Tracks::Identical,
    };
    let spec = sprung_analysis::road::parse(&format!("pothole:d={depth},l={len},x0={x0}")).unwrap();
    let values = ev.numeric.values.clone();
    let run =
        nl::simulate_road(&ev.model, &values, &plant, &spec, &outs, &rr, NlMethod::Rk4).unwrap();
    // The firmware's loop. Each road's delay behind the front axle (the rear wheels
    // reach the pothole after 0.29 s, beyond the run).
    let xs: Vec<f64> = ev.model.roads.iter().map(|r| r.x.eval(&values)).collect();
    let front = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let heights = |t: f64| -> [f64; g::ROADS] {
        core::array::from_fn(|r| {
            let s = speed * t - (front - xs[r]);
            if (x0..x0 + len).contains(&s) {
                -depth
            } else {
                0.0
            }
        })
    };
    let gm = g::Model::new(&g::Params::DEFAULT).unwrap();
    let steps = (duration / dt).round() as usize;
    let mut worst = [0.0f64; 2];
    for (variant, with_edges) in [(0, true), (1, false)] {
        let mut x = [0.0; g::STATES];
        let mut y_prev = heights(0.0);
        for k in 0..=steps {
            let t = k as f64 * dt;
            let y = heights(t);
            let dh: [f64; g::ROADS] = core::array::from_fn(|r| y[r] - y_prev[r]);
            if with_edges && dh.iter().any(|v| *v != 0.0) {
                x = gm.road_edge(&x, &dh);
            }
            y_prev = y;
            for (i, col) in run.response.y.iter().enumerate() {
                let scale = col.iter().fold(1e-3f64, |m, v| m.max(v.abs()));
                worst[variant] = worst[variant].max((x[i] - col[k]).abs() / scale);
            }
            if k == steps {
                break;
            }
            let mut u = [0.0; g::INPUTS];
            u[..g::ROADS].copy_from_slice(&y);
            x = gm.rk4_step(&x, &u, dt);
        }
    }
    eprintln!(
        "emitted loop vs sprung rk4: {:e} with road_edge, {:e} without",
        worst[0], worst[1]
    );
    assert!(worst[0] < 1e-10, "{worst:?}");
    assert!(worst[1] > 1e-3, "{worst:?}");
    // The jump itself: down by `depth` moves nothing, up by `depth` pushes each front
    // wheel (its velocity rises).
    let down: [f64; g::ROADS] = core::array::from_fn(|r| if xs[r] == front { -depth } else { 0.0 });
    let still = gm.road_edge(&[0.0; g::STATES], &down);
    assert!(still.iter().all(|v| v.abs() < 1e-12), "{still:?}");
    let up = down.map(|v| -v);
    let pushed = gm.road_edge(&[0.0; g::STATES], &up);
    assert!(pushed[..g::DOF].iter().all(|v| *v == 0.0));
    assert!(
        pushed[g::DOF..].iter().any(|v| v.abs() > 1e-3),
        "{pushed:?}"
    );
}
