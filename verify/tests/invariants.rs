//! Closed forms and invariants, on every model in `models/` (a glob over the folder, so a
//! model nobody has written yet is checked the day it is added).
//!
//! - quarter car: natural frequencies from the closed form of the undamped 2-DOF
//!   characteristic equation against the eigenvalues of the runtime `A`, and the static
//!   deflection under gravity (`K^-1 * gravity * g`) against its closed form;
//! - a uniform rise of every road input lifts every heave coordinate by the same amount
//!   and rotates nothing (`K^-1 F 1` is the heave indicator);
//! - a left-right symmetric vehicle decouples roll from heave and pitch;
//! - `M`, `K` symmetric (exactly, symbolically) and positive definite, `C` symmetric
//!   positive semidefinite;
//! - without damping, `T + V` is conserved by the exact discrete solution
//!   (`exp(A h)` over 10^4 steps) and every eigenvalue of `A` is imaginary; with damping,
//!   energy decays and the eigenvalues move into the left half-plane (the counter-check
//!   that shows the energy test can fail).

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use sprung_derivation::{Derivation, Numeric};
use sprung_dsl::{DofKind, Model};
use verify::reference::generic;
use verify::{rel_dist, Rng};

const G: f64 = 9.80665;

fn models_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"))
}

/// Every `*.sprung` file of `models/`, sorted, parsed and derived.
fn all_models() -> Vec<(String, Model, Derivation)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(models_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sprung"))
        .collect();
    files.sort();
    assert!(files.len() >= 9, "expected the thesis models in models/");
    files
        .iter()
        .map(|p| {
            let model = sprung_dsl::load(p).unwrap_or_else(|d| panic!("{}", d.render()));
            let d = Derivation::new(&model).unwrap();
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, model, d)
        })
        .collect()
}

/// Base (non-derived) parameter names and defaults.
fn base_params(model: &Model) -> Vec<(String, f64)> {
    model
        .params
        .iter()
        .zip(model.defaults())
        .filter(|(p, _)| matches!(p.kind, sprung_dsl::model::ParamKind::Base { .. }))
        .map(|(p, v)| (p.name.clone(), v))
        .collect()
}

/// Every base parameter scaled by a random factor in [0.7, 1.3]: a generic, physical
/// variation of any model (signs kept, so lever arms stay lever arms).
fn scaled(model: &Model, r: &mut Rng) -> Vec<(String, f64)> {
    base_params(model)
        .into_iter()
        .map(|(n, v)| (n, v * r.range(0.7, 1.3)))
        .collect()
}

/// The parameters used by damper coefficients (dampers and tyre damping).
fn damping_params(model: &Model) -> Vec<String> {
    let mut idx = Vec::new();
    for e in &model.elements {
        if let Some(c) = &e.damping {
            c.params(&mut idx);
        }
    }
    idx.iter().map(|&i| model.params[i].name.clone()).collect()
}

fn numeric(model: &Model, d: &Derivation, ov: &[(String, f64)]) -> Numeric {
    let v = model
        .values_with(ov)
        .unwrap_or_else(|e| panic!("{}", e.render()));
    Numeric::new(d, &v).unwrap()
}

fn sym_eigs(a: &DMatrix<f64>) -> Vec<f64> {
    let mut e: Vec<f64> = a
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    e.sort_by(f64::total_cmp);
    e
}

#[test]
fn mass_stiffness_damping_are_symmetric_and_definite() {
    let mut r = Rng::new(7);
    for (name, model, d) in all_models() {
        assert!(d.m.is_symmetric(), "{name}: M not symmetric");
        assert!(d.c.is_symmetric(), "{name}: C not symmetric");
        assert!(d.k.is_symmetric(), "{name}: K not symmetric");
        for _ in 0..20 {
            let n = numeric(&model, &d, &scaled(&model, &mut r));
            for (w, x) in [("M", &n.m), ("K", &n.k), ("C", &n.c)] {
                assert_eq!(x, &x.transpose(), "{name}: {w} not symmetric");
            }
            let em = sym_eigs(&n.m);
            let ek = sym_eigs(&n.k);
            let ec = sym_eigs(&n.c);
            assert!(em[0] > 0.0, "{name}: M not positive definite: {em:?}");
            // Every body of these models is held to the road by a spring path.
            assert!(ek[0] > 0.0, "{name}: K not positive definite: {ek:?}");
            assert!(
                n.k.clone().cholesky().is_some(),
                "{name}: K has no Cholesky factor"
            );
            let cmax = ec.last().copied().unwrap_or(0.0);
            assert!(
                ec[0] >= -1e-12 * cmax,
                "{name}: C not positive semidefinite: {ec:?}"
            );
            assert!(cmax > 0.0, "{name}: no damping at all");
        }
    }
}

#[test]
fn uniform_road_rise_lifts_every_heave_coordinate_and_rotates_nothing() {
    let mut r = Rng::new(11);
    for (name, model, d) in all_models() {
        let heave = DVector::from_iterator(
            model.coords.len(),
            model
                .coords
                .iter()
                .map(|c| if c.kind == DofKind::Heave { 1.0 } else { 0.0 }),
        );
        for _ in 0..20 {
            let n = numeric(&model, &d, &scaled(&model, &mut r));
            let ones = DVector::from_element(n.f.ncols(), 1.0);
            let q = n.k.clone().lu().solve(&(&n.f * ones)).unwrap();
            let e = (&q - &heave).amax();
            assert!(e < 1e-10, "{name}: K^-1 F 1 = {q} is not the heave vector");
        }
    }
}

/// Models with a roll coordinate and half-tracks `b1`, `b2`: with `b2 = b1` (and equal
/// left/right wheel masses where they are separate parameters) the body's roll row is
/// decoupled from heave and pitch in `K` and `C`; with `b1 != b2` it is not.
#[test]
fn left_right_symmetric_vehicle_decouples_roll() {
    let mut r = Rng::new(13);
    let mut checked = 0;
    for (name, model, d) in all_models() {
        let Some(roll) = model.coords.iter().position(|c| c.kind == DofKind::Roll) else {
            continue;
        };
        let has = |p: &str| model.param_index(p).is_some();
        if !(has("b1") && has("b2")) {
            continue;
        }
        // Body heave and pitch: the coordinates of the body that owns the roll.
        let body = model.bodies.iter().find(|b| b.roll == Some(roll)).unwrap();
        let body_dofs: Vec<usize> = [body.heave, body.pitch].into_iter().flatten().collect();
        assert!(
            !body_dofs.is_empty(),
            "{name}: a roll without heave or pitch"
        );
        for _ in 0..20 {
            let mut ov = scaled(&model, &mut r);
            let b1 = ov.iter().find(|(n, _)| n == "b1").unwrap().1;
            let m1 = ov.iter().find(|(n, _)| n == "m1").map(|x| x.1);
            for (n, v) in ov.iter_mut() {
                if n == "b2" {
                    *v = b1;
                }
                if let (true, Some(m1)) = (n == "m2", m1) {
                    *v = m1;
                }
            }
            let n = numeric(&model, &d, &ov);
            for &j in &body_dofs {
                for (w, x) in [("K", &n.k), ("C", &n.c)] {
                    let scale = x.amax();
                    assert!(
                        x[(roll, j)].abs() <= 1e-12 * scale,
                        "{name}: symmetric vehicle, {w}[roll, {j}] = {}",
                        x[(roll, j)]
                    );
                }
            }
            // The counter-check: an asymmetric vehicle couples roll and heave.
            for (nm, v) in ov.iter_mut() {
                if nm == "b2" {
                    *v = b1 * 1.2;
                }
            }
            let n = numeric(&model, &d, &ov);
            let j = body.heave.unwrap();
            assert!(
                n.k[(roll, j)].abs() > 1e-6 * n.k.amax(),
                "{name}: no coupling"
            );
        }
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} models with roll were checked");
}

fn energy(n: &Numeric, x: &DVector<f64>) -> f64 {
    let k = n.m.nrows();
    let q = x.rows(0, k);
    let qd = x.rows(k, k);
    0.5 * (qd.transpose() * &n.m * qd)[(0, 0)] + 0.5 * (q.transpose() * &n.k * q)[(0, 0)]
}

#[test]
fn undamped_models_conserve_energy_and_have_imaginary_eigenvalues() {
    let mut r = Rng::new(17);
    for (name, model, d) in all_models() {
        let damp = damping_params(&model);
        assert!(!damp.is_empty(), "{name}: no damper to switch off");
        let mut ov = scaled(&model, &mut r);
        for (n, v) in ov.iter_mut() {
            if damp.contains(n) {
                *v = 0.0;
            }
        }
        let n = numeric(&model, &d, &ov);
        assert!(
            n.c.amax() == 0.0,
            "{name}: damping left after zeroing {damp:?}"
        );
        let eig = n.a.complex_eigenvalues();
        let lmax = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
        for z in eig.iter() {
            assert!(
                z.re.abs() <= 1e-8 * lmax,
                "{name}: undamped eigenvalue {z} is not imaginary"
            );
        }
        // The exact discrete solution over 10^4 steps of 1 ms (10 s).
        let h = 1e-3;
        let phi = (&n.a * h).exp();
        let dim = n.a.nrows();
        let mut x = DVector::from_fn(dim, |_, _| r.range(-0.05, 0.05));
        let e0 = energy(&n, &x);
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            x = &phi * &x;
            worst = worst.max((energy(&n, &x) - e0).abs() / e0);
        }
        assert!(worst < 1e-9, "{name}: undamped energy drifts by {worst:e}");

        // Counter-check with the file's damping: energy decays, eigenvalues stable.
        let n = numeric(&model, &d, &[]);
        let phi = (&n.a * h).exp();
        let mut x = DVector::from_fn(dim, |_, _| r.range(-0.05, 0.05));
        let e0 = energy(&n, &x);
        for _ in 0..10_000 {
            x = &phi * &x;
        }
        assert!(
            energy(&n, &x) < 0.5 * e0,
            "{name}: damped energy does not decay"
        );
        for z in n.a.complex_eigenvalues().iter() {
            assert!(z.re < 0.0, "{name}: damped eigenvalue {z} not stable");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// The undamped quarter car: `ms mu w^4 - (ms (ks + kt) + mu ks) w^2 + ks kt = 0`.
    #[test]
    fn qcm_natural_frequencies_match_the_closed_form(seed in any::<u64>()) {
        let p = verify::Qcm { cs: 0.0, ..generic::qcm(&mut Rng::new(seed), false) };
        for (file, td) in [
            ("qcm.sprung", false),
            ("qcm-tyre-damping.sprung", true),
            ("qcm-active.sprung", false),
        ] {
        let ev = sprung_derivation::evaluate_file(&models_dir().join(file), &p.overrides(td)).unwrap();
        let mut w: Vec<f64> = ev
            .numeric
            .a
            .complex_eigenvalues()
            .iter()
            .filter(|z| z.im > 0.0)
            .map(|z| z.im)
            .collect();
        w.sort_by(f64::total_cmp);
        let cf = p.natural_frequencies();
        prop_assert_eq!(w.len(), 2);
        for i in 0..2 {
            prop_assert!((w[i] - cf[i]).abs() <= 1e-9 * cf[i], "{:?} vs {:?}", w, cf);
        }
        }
    }

    /// Static deflection: `K q = gravity * g`, closed form
    /// `xs = -(ms + mu) g / kt - ms g / ks`, `xu = -(ms + mu) g / kt`.
    #[test]
    fn qcm_static_deflection_matches_the_closed_form(seed in any::<u64>()) {
        let p = generic::qcm(&mut Rng::new(seed), true);
        for (file, td) in [
            ("qcm.sprung", false),
            ("qcm-tyre-damping.sprung", true),
            ("qcm-active.sprung", false),
        ] {
            let ev = sprung_derivation::evaluate_file(&models_dir().join(file), &p.overrides(td)).unwrap();
            let v = &ev.numeric.values;
            let load = DVector::from_iterator(
                2,
                ev.derivation.gravity.iter().map(|e| e.eval(v) * G),
            );
            let q = ev.numeric.k.clone().lu().solve(&load).unwrap();
            let cf = p.static_deflection(G);
            let e = rel_dist(
                &DMatrix::from_column_slice(2, 1, q.as_slice()),
                &DMatrix::from_column_slice(2, 1, &cf),
            );
            prop_assert!(e < 1e-12, "{}: {} vs {:?}", file, q, cf);
        }
    }
}
