//! The generated path (`generated::<model>`, no_std code emitted at build time by
//! `codegen`) against the hand-derived references, at random physically plausible
//! parameter sets, to 1e-12 relative to the matrix norm: `M, C, K, F, G` from `Params`,
//! and `A, B` from `Model::new` (which precomputes `M^-1 K` and the like once).
//!
//! Generated matrices are column-major (`m[j][i]` is row `i`, column `j`).

use nalgebra::DMatrix;
use proptest::prelude::*;
use verify::reference::{generic, Bar, FcmVariant, Mats, StateSpace};
use verify::{rel_dist, Rng};

const TOL: f64 = 1e-12;

fn col_major<const R: usize, const C: usize>(m: &[[f64; R]; C]) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[j][i])
}

/// Values in the order of a generated module's `PARAMETER_NAMES`, from overrides.
fn values<const P: usize>(names: &[&str], ov: &[(String, f64)]) -> [f64; P] {
    assert_eq!(names.len(), P);
    core::array::from_fn(|i| {
        ov.iter()
            .find(|(n, _)| n == names[i])
            .unwrap_or_else(|| panic!("no value for `{}`", names[i]))
            .1
    })
}

fn assert_close(what: &str, got: &[(&str, DMatrix<f64>)], r: &Mats, ss: &StateSpace) {
    let want = [&r.m, &r.c, &r.k, &r.f, &r.g, &ss.a, &ss.b];
    for ((name, a), b) in got.iter().zip(want) {
        let e = rel_dist(a, b);
        assert!(
            e <= TOL,
            "{what}: generated {name} differs by {e:e}\n{a}\n{b}"
        );
    }
}

macro_rules! check_generated {
    ($module:ident, $what:expr, $ov:expr, $mats:expr, $ss:expr) => {{
        use generated::$module as g;
        let params = g::Params::from_array(values::<{ g::PARAMETERS }>(g::PARAMETER_NAMES, &$ov));
        let model = g::Model::new(&params).unwrap();
        let got = [
            ("M", col_major(&params.mass_matrix())),
            ("C", col_major(&params.damping_matrix())),
            ("K", col_major(&params.stiffness_matrix())),
            ("F", col_major(&params.road_matrix())),
            ("G", col_major(&params.road_rate_matrix())),
            ("A", col_major(&model.state_matrix())),
            ("B", col_major(&model.input_matrix())),
        ];
        assert_close($what, &got, &$mats, &$ss);
    }};
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn generated_matches_reference(seed in any::<u64>()) {
        let mut r = Rng::new(seed);
        let q = generic::qcm(&mut r, false);
        check_generated!(qcm, "qcm", q.overrides(false), q.matrices(), q.state_space(false));
        let q = generic::qcm(&mut r, true);
        check_generated!(
            qcm_tyre_damping,
            "qcm_tyre_damping",
            q.overrides(true),
            q.matrices(),
            q.state_space(true)
        );
        let b = generic::bcm(&mut r);
        check_generated!(bcm, "bcm", b.overrides(), b.matrices(), b.state_space());
        let h = generic::hcm(&mut r, Bar::Better);
        check_generated!(hcm, "hcm", h.overrides(), h.matrices(), h.state_space());
        let h = generic::hcm(&mut r, Bar::Simple);
        check_generated!(
            hcm_simple_bar,
            "hcm_simple_bar",
            h.overrides(),
            h.matrices(),
            h.state_space()
        );
        let f = generic::fcm(&mut r, FcmVariant::FrontBar);
        check_generated!(fcm, "fcm", f.overrides(), f.matrices(), f.state_space());
        let f = generic::fcm(&mut r, FcmVariant::TwoBars);
        check_generated!(fcm_two_bars, "fcm_two_bars", f.overrides(), f.matrices(), f.state_space());
        let f = generic::fcm(&mut r, FcmVariant::NoBar);
        check_generated!(fcm_no_bar, "fcm_no_bar", f.overrides(), f.matrices(), f.state_space());
    }
}

/// The generated defaults are the DESIGN.md defaults of the reference structs.
#[test]
fn generated_defaults_match_reference_defaults() {
    let q = verify::Qcm::default();
    check_generated!(
        qcm,
        "qcm",
        q.overrides(false),
        q.matrices(),
        q.state_space(false)
    );
    let g = generated::qcm::Params::DEFAULT;
    assert_eq!(
        (g.ms, g.mu, g.ks, g.cs, g.kt),
        (q.ms, q.mu, q.ks, q.cs, q.kt)
    );
    let f = verify::Fcm::default();
    let d = generated::fcm::Params::DEFAULT;
    assert_eq!(
        values::<{ generated::fcm::PARAMETERS }>(generated::fcm::PARAMETER_NAMES, &f.overrides()),
        d.to_array()
    );
}
