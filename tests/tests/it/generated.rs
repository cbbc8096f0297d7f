//! The generated path (`generated::<model>`, compiled in) against the runtime path
//! (`sprung_derivation::Numeric`, evaluated at run time), for every model and many random parameter
//! sets; determinism of the emission; snapshots of every emitted module.
//!
//! Tolerances: matrices, derivative, outputs and RK4 agree to 1e-12 relative to the largest
//! entry of the reference (the two paths round differently: the runtime path solves by
//! Cholesky, the generated one multiplies by `1/m`). The zero-order hold agrees to 1e-10:
//! the emitted Padé (6, 6) with scaling to norm 1/2 and nalgebra's `exp` square a different
//! number of times, and each squaring doubles the rounding error.

use nalgebra::{DMatrix, DVector};
use sprung_analysis::FromEvaluated;

use crate::common::{model_path, sprung_ok};

/// The workspace's seeded generator: the same parameter sets on every run.
pub(crate) use sprung_exact::rng::SplitMix64 as Rng;

/// Largest absolute difference relative to the reference's largest entry.
fn rel_err(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    assert_eq!(got.shape(), want.shape(), "{what}: shape");
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = got
        .iter()
        .zip(want.iter())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    if scale == 0.0 {
        diff
    } else {
        diff / scale
    }
}

fn close(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    let e = rel_err(what, got, want);
    assert!(
        e <= tol,
        "{what}: relative error {e:e} > {tol:e}\ngot {got}\nwant {want}"
    );
}

/// A column-major nested array as a matrix.
fn cm<const R: usize, const C: usize>(m: &[[f64; R]; C]) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[j][i])
}

/// `Phi = e^(A dt)` and `Gamma = int_0^dt e^(A s) ds B` from the Taylor series of the
/// augmented matrix `[[A, B], [0, 0]] dt`, scaled by `2^-s` to a norm below 1/2, summed
/// until the terms vanish, then squared `s` times: independent of nalgebra's `exp`.
fn zoh_by_series(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let norm = aug.row_iter().map(|r| r.abs().sum()).fold(0.0, f64::max);
    let mut s = 0;
    while norm / f64::from(1u32 << s) > 0.5 {
        s += 1;
    }
    let x = aug / f64::from(1u32 << s);
    let mut sum = DMatrix::<f64>::identity(n + m, n + m);
    let mut term = sum.clone();
    for k in 1..60 {
        term = &term * &x / f64::from(k);
        sum += &term;
        if term.amax() < 1e-20 {
            break;
        }
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    (
        sum.view((0, 0), (n, n)).into_owned(),
        sum.view((0, n), (n, m)).into_owned(),
    )
}

#[test]
fn the_series_exponential_is_the_exponential() {
    // A harmonic oscillator x'' = -w^2 x + u: Phi and Gamma in closed form.
    let (w, dt) = (30.0f64, 0.01);
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let (phi, gamma) = zoh_by_series(&a, &b, dt);
    let (c, sn) = ((w * dt).cos(), (w * dt).sin());
    let want = DMatrix::from_row_slice(2, 2, &[c, sn / w, -w * sn, c]);
    assert!((&phi - &want).amax() < 1e-13 * want.amax(), "{phi} {want}");
    let want_g = DMatrix::from_row_slice(2, 1, &[(1.0 - c) / (w * w), sn / w]);
    assert!(
        (&gamma - &want_g).amax() < 1e-13 * want_g.amax(),
        "{gamma} {want_g}"
    );
}

fn vec_of(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v)
}

fn dm(v: &DVector<f64>) -> DMatrix<f64> {
    vec_of(v.as_slice())
}

/// The classical RK4 step on the numeric A, B with the input held.
fn rk4_reference(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    x: &DVector<f64>,
    u: &DVector<f64>,
    h: f64,
) -> DVector<f64> {
    let f = |x: &DVector<f64>| a * x + b * u;
    let k1 = f(x);
    let k2 = f(&(x + &k1 * (h / 2.0)));
    let k3 = f(&(x + &k2 * (h / 2.0)));
    let k4 = f(&(x + &k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// The classical RK4 step over the runtime path's full right-hand side
/// (`Numeric::rhs`: the linear part plus, in a nonlinear model, the corrections), the
/// input held.
pub(crate) fn rk4_numeric(
    num: &sprung_derivation::Numeric,
    x: &[f64],
    u: &[f64],
    h: f64,
) -> Vec<f64> {
    let f = |x: &[f64]| {
        let mut dx = vec![0.0; x.len()];
        num.rhs(x, u, &mut dx);
        dx
    };
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    let k1 = f(x);
    let k2 = f(&add(x, &k1, h / 2.0));
    let k3 = f(&add(x, &k2, h / 2.0));
    let k4 = f(&add(x, &k3, h));
    (0..x.len())
        .map(|i| x[i] + (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) * (h / 6.0))
        .collect()
}

/// The magnitude of the terms each entry of the right-hand side and of the outputs sums
/// (`|A_ij x_j|`, `|B_ij u_j|`, `|w_e delta_e|`, the static load, ...), at least 1: the
/// scale of the rounding of that entry. A nonlinear output can cancel exactly (the load
/// of a wheel in the air is `F0 + k c + delta = 0` from terms of thousands of newtons), so
/// its rounding is relative to its terms, not to its value.
pub(crate) fn term_scales(
    num: &sprung_derivation::Numeric,
    x: &[f64],
    u: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let deltas: Vec<f64> = num.nl.iter().map(|e| e.correction_at(x, u)).collect();
    let row = |m: &DMatrix<f64>, n: &DMatrix<f64>, i: usize| -> f64 {
        let a: f64 = x
            .iter()
            .enumerate()
            .map(|(j, v)| (m[(i, j)] * v).abs())
            .sum();
        let b: f64 = u
            .iter()
            .enumerate()
            .map(|(j, v)| (n[(i, j)] * v).abs())
            .sum();
        a + b
    };
    let dx = (0..num.a.nrows())
        .map(|i| {
            let nl: f64 = num
                .nl
                .iter()
                .zip(&deltas)
                .map(|(e, d)| (e.w[i] * d).abs())
                .sum();
            (row(&num.a, &num.b, i) + nl).max(1.0)
        })
        .collect();
    let y = (0..num.cy.nrows())
        .map(|o| {
            let nl: f64 = num
                .nl
                .iter()
                .zip(&deltas)
                .map(|(e, d)| (e.dy[o] * d).abs())
                .sum();
            (row(&num.cy, &num.dy, o) + nl + num.y0[o].abs()).max(1.0)
        })
        .collect();
    (dx, y)
}

/// Each entry within `tol` of its term scale.
pub(crate) fn close_terms(what: &str, got: &[f64], want: &[f64], scale: &[f64], tol: f64) -> f64 {
    let mut worst = 0.0f64;
    for (i, ((a, b), s)) in got.iter().zip(want).zip(scale).enumerate() {
        let e = (a - b).abs() / s;
        worst = worst.max(e);
        assert!(
            e <= tol,
            "{what}[{i}]: {a} vs {b}, {e:e} of its terms ({s}) > {tol:e}"
        );
    }
    worst
}

/// Random physical values for the base parameters: each default scaled by 0.5 to 1.5
/// (a zero default, an optional damper, becomes 0 to 1000).
pub(crate) fn random_overrides(model: &sprung_dsl::Model, rng: &mut Rng) -> Vec<(String, f64)> {
    model
        .params
        .iter()
        .filter_map(|p| match p.kind {
            sprung_dsl::ParamKind::Base { default } => {
                let v = if default == 0.0 {
                    rng.range(0.0, 1000.0)
                } else {
                    default * rng.range(0.5, 1.5)
                };
                Some((p.name.clone(), v))
            }
            sprung_dsl::ParamKind::Derived { .. } => None,
        })
        .collect()
}

macro_rules! check_model {
    ($test:ident, $module:ident, $file:literal) => {
        check_model!($test, $module, model_path($file), $file);
    };
    ($test:ident, $module:ident, $path:expr, $file:literal) => {
        #[test]
        fn $test() {
            use generated::$module as g;
            let model = sprung_dsl::load(&$path).unwrap();
            let d = sprung_derivation::derive(&model).unwrap();
            assert_eq!(g::NAME, model.name);
            assert_eq!(g::DOF, d.dof());
            assert_eq!(g::STATES, 2 * d.dof());
            assert_eq!(g::INPUTS, d.inputs().len());
            assert_eq!(g::OUTPUTS, d.outputs.len());
            assert_eq!(g::COORDINATES, d.coords.as_slice());
            assert_eq!(g::INPUT_NAMES, d.inputs().as_slice());
            assert_eq!(g::OUTPUT_NAMES, d.outputs.as_slice());

            // The defaults and the build-time discretisation, bit for bit (literals round-trip).
            let defaults = model.defaults();
            let num = sprung_derivation::Numeric::new(&d, &defaults).unwrap();
            let base: Vec<f64> = model
                .params
                .iter()
                .zip(&defaults)
                .filter(|(p, _)| matches!(p.kind, sprung_dsl::ParamKind::Base { .. }))
                .map(|(_, v)| *v)
                .collect();
            assert_eq!(g::Params::DEFAULT.to_array().as_slice(), base.as_slice());
            assert_eq!(g::SAMPLE_TIME, model.sample_time);
            let (phi, gamma) =
                sprung_codegen::emit::zoh(&num.a, &num.b, model.sample_time).unwrap();
            assert_eq!(cm(&g::PHI), phi, "PHI is not the build-time value");
            assert_eq!(cm(&g::GAMMA), gamma, "GAMMA is not the build-time value");
            // And both are the exponential: a Taylor series with scaling and squaring,
            // computed here, not nalgebra's Pade approximant that produced them.
            let (phi_t, gamma_t) = zoh_by_series(&num.a, &num.b, model.sample_time);
            let series = |x: &DMatrix<f64>, y: &DMatrix<f64>, what: &str| {
                let scale = y.amax().max(1.0);
                let e = (x - y).amax();
                assert!(
                    e <= 1e-12 * scale,
                    "{what} differs from the series by {e:e}"
                );
            };
            series(&cm(&g::PHI), &phi_t, "PHI");
            series(&cm(&g::GAMMA), &gamma_t, "GAMMA");
            assert_eq!(g::DISCRETE.dt, model.sample_time);

            let mut rng = Rng::new(0x5EED ^ (g::DOF as u64) << 8 ^ g::OUTPUTS as u64);
            for trial in 0..60 {
                let set = if trial == 0 {
                    Vec::new()
                } else {
                    random_overrides(&model, &mut rng)
                };
                let values = model.values_with(&set).unwrap();
                let num = sprung_derivation::Numeric::new(&d, &values).unwrap();
                let arr: Vec<f64> = set.iter().map(|(_, v)| *v).collect();
                let p = if trial == 0 {
                    g::Params::DEFAULT
                } else {
                    g::Params::from_array(arr.as_slice().try_into().unwrap())
                };
                p.validate().unwrap();
                // Setting by name gives the same parameters as the array.
                let mut q = g::Params::DEFAULT;
                for (name, v) in &set {
                    q.set(name, *v).unwrap();
                    assert_eq!(q.get(name), Some(*v));
                }
                assert_eq!(q, p);
                assert_eq!(
                    q.set("no_such_parameter", 1.0),
                    Err(g::ParamError::UnknownParameter)
                );
                assert_eq!(q.get("no_such_parameter"), None);
                let what = |m: &str| format!("{} trial {trial} {m}", $file);
                close(&what("M"), &cm(&p.mass_matrix()), &num.m, 1e-12);
                close(&what("C"), &cm(&p.damping_matrix()), &num.c, 1e-12);
                close(&what("K"), &cm(&p.stiffness_matrix()), &num.k, 1e-12);
                close(&what("F"), &cm(&p.road_matrix()), &num.f, 1e-12);
                close(&what("G"), &cm(&p.road_rate_matrix()), &num.g, 1e-12);
                close(&what("E"), &cm(&p.actuator_matrix()), &num.e, 1e-12);
                let gm = g::Model::new(&p).unwrap();
                assert_eq!(gm.params(), &p);
                close(&what("A"), &cm(&gm.state_matrix()), &num.a, 1e-12);
                close(&what("B"), &cm(&gm.input_matrix()), &num.b, 1e-12);
                close(&what("Cy"), &cm(&gm.output_matrix()), &num.cy, 1e-12);
                close(&what("Dy"), &cm(&gm.feedthrough_matrix()), &num.dy, 1e-12);

                let mut x = [0.0; g::STATES];
                let mut u = [0.0; g::INPUTS];
                for v in x.iter_mut() {
                    *v = rng.range(-0.05, 0.05);
                }
                for v in u.iter_mut() {
                    *v = rng.range(-0.05, 0.05);
                }
                let (xv, uv) = (
                    DVector::from_column_slice(&x),
                    DVector::from_column_slice(&u),
                );
                // The runtime path's right-hand side and outputs: `A x + B u` and
                // `C x + D u` for a linear model, with the corrections (and static loads)
                // of a nonlinear one.
                let linear = !num.is_nonlinear();
                let mut dxn = vec![0.0; g::STATES];
                num.rhs(&x, &u, &mut dxn);
                let dx = DVector::from_vec(dxn);
                close(
                    &what("derivative"),
                    &vec_of(&gm.derivative(&x, &u)),
                    &dm(&dx),
                    1e-12,
                );
                let (sdx, sy) = term_scales(&num, &x, &u);
                close_terms(
                    &what("derivative"),
                    &gm.derivative(&x, &u),
                    dx.as_slice(),
                    &sdx,
                    1e-12,
                );
                let mut yn = vec![0.0; g::OUTPUTS];
                num.outputs_at(&x, &u, &mut yn);
                let y = DVector::from_vec(yn);
                if linear {
                    close(
                        &what("outputs"),
                        &vec_of(&gm.outputs(&x, &u)),
                        &dm(&y),
                        1e-12,
                    );
                }
                close_terms(
                    &what("outputs"),
                    &gm.outputs(&x, &u),
                    y.as_slice(),
                    &sy,
                    1e-12,
                );
                let dt = rng.range(1e-4, 2e-3);
                let want = if linear {
                    rk4_reference(&num.a, &num.b, &xv, &uv, dt)
                } else {
                    DVector::from_vec(rk4_numeric(&num, &x, &u, dt))
                };
                close(
                    &what("rk4"),
                    &vec_of(&gm.rk4_step(&x, &u, dt)),
                    &dm(&want),
                    1e-12,
                );

                let disc = gm.discretize(dt).unwrap();
                let (phi, gamma) = sprung_codegen::emit::zoh(&num.a, &num.b, dt).unwrap();
                close(&what("Phi"), &cm(&disc.phi), &phi, 1e-10);
                close(&what("Gamma"), &cm(&disc.gamma), &gamma, 1e-10);
                let step = &phi * &xv + &gamma * &uv;
                // (`Phi`, `Gamma`: the linearisation's in a nonlinear model.)
                close(
                    &what("zoh step"),
                    &vec_of(&disc.step(&x, &u)),
                    &dm(&step),
                    1e-10,
                );

                // Single precision follows the same path to f32 rounding.
                let p32 = g::f32::Params::from_array(p.to_array().map(|v| v as f32));
                let m32 = g::f32::Model::new(&p32).unwrap();
                let x32 = x.map(|v| v as f32);
                let u32_ = u.map(|v| v as f32);
                let d32: Vec<f64> = m32
                    .derivative(&x32, &u32_)
                    .iter()
                    .map(|&v| f64::from(v))
                    .collect();
                close(&what("f32 derivative"), &vec_of(&d32), &dm(&dx), 1e-5);
                let z32 = m32.discretize(dt as f32).unwrap();
                let phi32 = DMatrix::from_fn(g::STATES, g::STATES, |i, j| f64::from(z32.phi[j][i]));
                close(&what("f32 Phi"), &phi32, &phi, 1e-4);
            }

            // Invalid values are refused before any number is produced.
            let mut bad = g::Params::DEFAULT.to_array();
            bad[0] = f64::NAN;
            assert_eq!(
                g::Model::new(&g::Params::from_array(bad)),
                Err(g::ParamError::NonFinite {
                    name: g::PARAMETER_NAMES[0]
                })
            );
            let first_mass = model
                .params
                .iter()
                .filter(|p| matches!(p.kind, sprung_dsl::ParamKind::Base { .. }))
                .position(|p| p.unit == "kg")
                .unwrap();
            let mut bad = g::Params::DEFAULT.to_array();
            bad[first_mass] = -1.0;
            assert!(matches!(
                g::Model::new(&g::Params::from_array(bad)),
                Err(g::ParamError::NonPositiveInertia { .. })
            ));
            let gm = g::Model::new(&g::Params::DEFAULT).unwrap();
            for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
                assert_eq!(
                    gm.discretize(dt),
                    Err(g::DiscretizationError::InvalidSampleTime)
                );
            }
            assert_eq!(gm.discretize(g::SAMPLE_TIME).unwrap().dt, g::SAMPLE_TIME);
        }
    };
}

check_model!(generated_bcm, bcm, "bcm.sprung");
check_model!(generated_fcm, fcm, "fcm.sprung");
check_model!(generated_fcm_no_bar, fcm_no_bar, "fcm-no-bar.sprung");
check_model!(generated_fcm_two_bars, fcm_two_bars, "fcm-two-bars.sprung");
check_model!(generated_hcm, hcm, "hcm.sprung");
check_model!(
    generated_hcm_simple_bar,
    hcm_simple_bar,
    "hcm-simple-bar.sprung"
);
check_model!(generated_qcm, qcm, "qcm.sprung");
check_model!(
    generated_qcm_nonlinear,
    qcm_nonlinear,
    "qcm-nonlinear.sprung"
);
check_model!(
    generated_fcm_nonlinear,
    fcm_nonlinear,
    "fcm-nonlinear.sprung"
);
check_model!(generated_qcm_active, qcm_active, "qcm-active.sprung");
check_model!(
    generated_qcm_tyre_damping,
    qcm_tyre_damping,
    "qcm-tyre-damping.sprung"
);
// Parameter names that clash with the emitter's locals (`a`, `c`, `d`, `out`, `params`, ...).
check_model!(
    generated_fixture_clash,
    fixture_clash,
    crate::common::root().join("generated/fixtures/clash.sprung"),
    "clash.sprung"
);
// A mass matrix that couples heave and pitch (the body's centre of gravity is offset from
// its reference point): the emitted Cholesky on a model of models/.
check_model!(
    generated_bcm_front_reference,
    bcm_front_reference,
    "bcm-front-reference.sprung"
);
// The full car with its centre of gravity away from the body's reference point (`cg at`):
// heave, roll and pitch coupled in the mass matrix, the emitted Cholesky on a 7-DOF model.
check_model!(
    generated_fixture_coupled_fcm,
    fixture_coupled_fcm,
    crate::common::root().join("generated/fixtures/coupled.sprung"),
    "coupled.sprung"
);
// A nonlinear bicycle written corner by corner: its corners are lanes, its tyres are not.
check_model!(
    generated_fixture_nonlinear_bicycle,
    fixture_nonlinear_bicycle,
    crate::common::root().join("generated/fixtures/nonlinear-bicycle.sprung"),
    "nonlinear-bicycle.sprung"
);
// Every nonlinear law through the emitted Cholesky solve and road velocities.
check_model!(
    generated_fixture_nonlinear_coupled,
    fixture_nonlinear_coupled,
    crate::common::root().join("generated/fixtures/nonlinear-coupled.sprung"),
    "nonlinear-coupled.sprung"
);
// The smallest shapes: one mass, an actuator, no road, no outputs.
check_model!(
    generated_fixture_free,
    fixture_free,
    crate::common::root().join("generated/fixtures/free.sprung"),
    "free.sprung"
);

/// Every model file has a generated module and a check above (a new file must be added).
#[test]
fn generated_covers_every_model() {
    let mut files: Vec<String> = std::fs::read_dir(crate::common::root().join("models"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".sprung"))
        .collect();
    files.sort();
    let checked = [
        "bcm-front-reference.sprung",
        "bcm.sprung",
        "fcm-no-bar.sprung",
        "fcm-nonlinear.sprung",
        "fcm-two-bars.sprung",
        "fcm.sprung",
        "hcm-simple-bar.sprung",
        "hcm.sprung",
        "qcm-active.sprung",
        "qcm-nonlinear.sprung",
        "qcm-tyre-damping.sprung",
        "qcm.sprung",
    ];
    // A new model file says exactly what to add.
    for f in &files {
        if !checked.contains(&f.as_str()) {
            let stem = f.trim_end_matches(".sprung");
            let module = stem.replace('-', "_");
            panic!(
                "models/{f} has no check: add\n    check_model!(generated_{module}, {module}, \"{f}\");\nto tests/tests/it/generated.rs, \"{f}\" to `checked` in `generated_covers_every_model`, and accept its new snapshot with `cargo insta review` (the model name `{stem}` must match its module `{module}`)"
            );
        }
    }
    assert_eq!(files, checked);
    assert_eq!(generated::SOURCES.len(), files.len());
}

/// Emission is deterministic, the compiled module is exactly what `emit::module` and
/// `sprung codegen` produce, and every module is snapshotted for review.
#[test]
fn generated_emission_is_deterministic_and_snapshotted() {
    for (name, compiled) in generated::SOURCES {
        let file = format!("{}.sprung", name.replace('_', "-"));
        let model = sprung_dsl::load(&model_path(&file)).unwrap();
        let d = sprung_codegen::lower(&model).unwrap();
        let opts = sprung_codegen::emit::Options::default();
        let first = sprung_codegen::emit::module(&d, &opts).unwrap();
        let again = sprung_codegen::emit::module(
            &sprung_codegen::lower(&sprung_dsl::load(&model_path(&file)).unwrap()).unwrap(),
            &opts,
        )
        .unwrap();
        assert_eq!(first, again, "{file}: two emissions differ");
        assert_eq!(
            &first, compiled,
            "{file}: OUT_DIR differs from emit::module"
        );
        let cli = sprung_ok(&["codegen", &format!("models/{file}")]);
        assert_eq!(
            &cli, compiled,
            "{file}: `sprung codegen` differs from OUT_DIR"
        );
        assert!(first.starts_with(&format!(
            "// @generated by sprung codegen from {file}: do not edit."
        )));
        for banned in [
            "std::", "alloc::", "unsafe", "unwrap", "expect(", "panic!", "Vec<",
        ] {
            assert!(
                !first.contains(banned),
                "{file}: emitted code contains `{banned}`"
            );
        }
        insta::assert_snapshot!(format!("generated_{name}"), first);
    }
}

/// `--set` changes the emitted defaults and is validated like everywhere else.
#[test]
fn generated_codegen_set_overrides_defaults() {
    let out = sprung_ok(&["codegen", "models/qcm.sprung", "--set", "ks=25000"]);
    assert!(out.contains("ks: 25000.0,"), "{out}");
    let bad = crate::common::sprung(&["codegen", "models/qcm.sprung", "--set", "ms=-5"]);
    assert_eq!(bad.code, 1);
    assert!(bad.stdout.is_empty());
    assert!(bad.stderr.contains("qcm.sprung"), "{}", bad.stderr);
    let missing = crate::common::sprung(&["codegen", "models/no-such-model.sprung"]);
    assert_eq!(missing.code, 1);
    assert!(missing.stdout.is_empty());
    assert!(
        missing.stderr.contains("no-such-model.sprung"),
        "{}",
        missing.stderr
    );
}

/// A mass matrix that is not diagonal through the language (`generated/fixtures/coupled.sprung`:
/// the full car with the body's centre of gravity away from its reference point, `cg at (xc,
/// yc)`, which couples heave, roll and pitch) goes through the emitted fixed-size Cholesky
/// solve in `Model::new`; it agrees with the runtime path's nalgebra Cholesky, and a mass
/// matrix that is singular to working precision is refused.
#[test]
fn generated_coupled_mass_matrix_uses_cholesky() {
    use generated::fixture_coupled_fcm as g;
    let model =
        sprung_dsl::load(&crate::common::root().join("generated/fixtures/coupled.sprung")).unwrap();
    let d = sprung_derivation::derive(&model).unwrap();
    // The derivation is not diagonal, so the Cholesky path was emitted: heave-roll,
    // heave-pitch and roll-pitch are all coupled.
    assert!(!d.m.is_diagonal());
    let num = sprung_derivation::Numeric::new(&d, &model.defaults()).unwrap();
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        assert!(num.m[(i, j)] != 0.0, "M[{i}][{j}] is zero");
        assert_eq!(g::Params::DEFAULT.mass_matrix()[j][i], num.m[(i, j)]);
    }
    let mut rng = Rng::new(0xC0FFEE);
    for trial in 0..30 {
        let set = random_overrides(&model, &mut rng);
        let values = model.values_with(&set).unwrap();
        let num = sprung_derivation::Numeric::new(&d, &values).unwrap();
        let arr: Vec<f64> = set.iter().map(|(_, v)| *v).collect();
        let p = g::Params::from_array(arr.as_slice().try_into().unwrap());
        close(
            &format!("coupled {trial} M"),
            &cm(&p.mass_matrix()),
            &num.m,
            1e-12,
        );
        let gm = g::Model::new(&p).unwrap();
        close(
            &format!("coupled {trial} A"),
            &cm(&gm.state_matrix()),
            &num.a,
            1e-12,
        );
        close(
            &format!("coupled {trial} B"),
            &cm(&gm.input_matrix()),
            &num.b,
            1e-12,
        );
        close(
            &format!("coupled {trial} C"),
            &cm(&gm.output_matrix()),
            &num.cy,
            1e-12,
        );
        close(
            &format!("coupled {trial} D"),
            &cm(&gm.feedthrough_matrix()),
            &num.dy,
            1e-12,
        );
    }
    // A roll inertia so small that M is singular to working precision: M[1][1] = Ix + m yc^2
    // rounds to m yc^2, and the roll pivot of the Cholesky factor, M[1][1] - (m yc)^2 / m,
    // vanishes. The value is positive, so it passes `validate`; the solve refuses it.
    let bad = g::Params {
        Ix: 1e-20,
        ..g::Params::DEFAULT
    };
    assert_eq!(bad.validate(), Ok(()));
    assert_eq!(g::Model::new(&bad), Err(g::ParamError::SingularMass));
    // The runtime path refuses it too.
    let values = model.values_with(&[("Ix".into(), 1e-20)]).unwrap();
    assert!(matches!(
        sprung_derivation::Numeric::new(&d, &values),
        Err(sprung_derivation::NumericError::SingularMass)
    ));
}

/// The precomputed RK4 step map equals the RK4 step, for models with diagonal and coupled
/// mass matrices, road velocities and actuators.
#[test]
fn generated_rk4_step_map_equals_rk4_step() {
    macro_rules! check {
        ($m:ident) => {{
            use generated::$m as g;
            let model = g::Model::new(&g::Params::default()).unwrap();
            for dt in [1e-4, 1e-3, 5e-3] {
                let d = model.rk4_discretize(dt).unwrap();
                let mut x = [0.0; g::STATES];
                let mut u = [0.0; g::INPUTS];
                for (i, v) in x.iter_mut().enumerate() {
                    *v = 0.01 * ((i as f64) * 0.7).sin();
                }
                for (i, v) in u.iter_mut().enumerate() {
                    *v = 0.02 * ((i as f64) * 1.3 + 0.5).cos();
                }
                for _ in 0..50 {
                    let a = model.rk4_step(&x, &u, dt);
                    let b = d.step(&x, &u);
                    let scale = a.iter().fold(1e-12_f64, |m, v| m.max(v.abs()));
                    for (p, q) in a.iter().zip(&b) {
                        assert!(
                            (p - q).abs() <= 1e-12 * scale,
                            "{} dt={dt}: {p} vs {q}",
                            stringify!($m)
                        );
                    }
                    x = a;
                }
            }
            assert!(model.rk4_discretize(0.0).is_err());
            assert!(model.rk4_discretize(f64::NAN).is_err());
        }};
    }
    check!(qcm);
    check!(qcm_tyre_damping);
    check!(qcm_active);
    check!(fcm);
    check!(bcm_front_reference);
}

/// The held discretisation of a model with tyre damping is the exact elimination that
/// `analysis` simulates with (`x~ = x - B_v y`): the same `Phi` and `Gamma~`, and a road
/// step moves the physical state at once by `B_v h` (the impulse of `y'`), without `y'`
/// ever being fed.
#[test]
fn generated_held_discretisation_is_the_exact_elimination() {
    use generated::qcm_tyre_damping as g;
    let model = sprung_dsl::load(&model_path("qcm-tyre-damping.sprung")).unwrap();
    let ev = sprung_derivation::evaluate(model, &[]).unwrap();
    let lti = sprung_analysis::lti::Lti::from_evaluated(&ev);
    let (red, _dv) = lti.eliminate_velocity_inputs();
    let dt = 1e-3;
    let want = red.zoh(dt).unwrap();
    let m = g::Model::new(&g::Params::DEFAULT).unwrap();
    let held = m.discretize_held(dt).unwrap();
    close("held Phi", &cm(&held.phi), &want.phi, 1e-12);
    close("held Gamma", &cm(&held.gamma), &want.gamma0, 1e-12);
    // A 0.1 m step: the wheel's velocity jumps to B_v h = ct/mu * h at once.
    let h = 0.1;
    let w = [h];
    let xt = held.held_state(&[0.0; g::STATES], &[0.0]);
    let x0 = held.physical_state(&xt, &w);
    let bv = m.input_matrix()[1];
    for i in 0..g::STATES {
        assert!((x0[i] - bv[i] * h).abs() < 1e-15, "{i}: {x0:?}");
    }
    assert!(x0[3] > 0.0, "the wheel moves up at once");
    // Stepping the held form matches the eliminated runtime simulation sample by sample.
    let mut xt = held.held_state(&[0.0; g::STATES], &w);
    let mut xr = DVector::from_column_slice(&xt);
    let u = DVector::from_column_slice(&w);
    for k in 0..500 {
        xt = held.step(&xt, &w);
        xr = &want.phi * &xr + &want.gamma0 * &u;
        for i in 0..g::STATES {
            assert!((xt[i] - xr[i]).abs() < 1e-12, "step {k} state {i}");
        }
    }
    // It settles with the body 0.1 m up, physical state at rest.
    let mut x = xt;
    for _ in 0..20_000 {
        x = held.step(&x, &w);
    }
    let phys = held.physical_state(&x, &w);
    assert!(
        (phys[0] - h).abs() < 1e-6 && phys[2].abs() < 1e-6,
        "{phys:?}"
    );
    let y = m.outputs(&phys, &g::HeldDiscrete::full_input(&w));
    assert_eq!(y.len(), g::OUTPUTS);
}
