//! The runtime path (`codegen`: DSL text -> exact Lagrange derivation -> numbers) against
//! the hand-derived references of `verify::reference`, at thousands of random physically
//! plausible parameter sets, to 1e-12 relative to the matrix norm.
//!
//! Each case draws a seed with proptest and expands it into a full generic parameter set
//! with `verify::reference::generic` (ranges there: masses, inertias, rates, dampings,
//! lever arms and half-tracks over realistic spans, left/right and front/rear distinct).
//! The model file is parsed and derived once per model; each case then runs exactly
//! what `sprung_derivation::evaluate` runs after parsing (`Model::values_with` with the overrides,
//! then `Numeric::new`), 2000 cases per model. `evaluate_file` itself (read, parse,
//! derive, evaluate) runs at 500 more random sets for every model in
//! `evaluate_file_matches_reference`.

use std::path::PathBuf;
use std::sync::OnceLock;

use proptest::prelude::*;
use sprung_derivation::{Derivation, Numeric};
use sprung_dsl::Model;
use verify::reference::{generic, Bar, FcmVariant, Mats, StateSpace};
use verify::{rel_dist, Rng};

const TOL: f64 = 1e-12;

/// A model file, its overrides, and its reference matrices.
type Case = (&'static str, Vec<(String, f64)>, Mats, StateSpace);

fn path(file: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")).join(file)
}

struct Loaded {
    model: Model,
    d: Derivation,
}

fn loaded(file: &'static str) -> &'static Loaded {
    static CELLS: OnceLock<std::sync::Mutex<Vec<(&'static str, &'static Loaded)>>> =
        OnceLock::new();
    let cells = CELLS.get_or_init(Default::default);
    let mut v = cells.lock().unwrap();
    if let Some((_, l)) = v.iter().find(|(f, _)| *f == file) {
        return l;
    }
    let model = sprung_dsl::load(&path(file)).unwrap_or_else(|d| panic!("{}", d.render()));
    let d = Derivation::new(&model).unwrap();
    let l: &'static Loaded = Box::leak(Box::new(Loaded { model, d }));
    v.push((file, l));
    l
}

fn runtime(file: &'static str, overrides: &[(String, f64)]) -> Numeric {
    let l = loaded(file);
    let values = l
        .model
        .values_with(overrides)
        .unwrap_or_else(|d| panic!("{}", d.render()));
    Numeric::new(&l.d, &values).unwrap()
}

/// Every matrix of the runtime path within `TOL` of the reference; the exact symbolic
/// state space too, evaluated at the same values.
fn assert_close(file: &'static str, n: &Numeric, r: &Mats, ss: &StateSpace) {
    for (name, a, b) in [
        ("M", &n.m, &r.m),
        ("C", &n.c, &r.c),
        ("K", &n.k, &r.k),
        ("F", &n.f, &r.f),
        ("G", &n.g, &r.g),
        ("A", &n.a, &ss.a),
        ("B", &n.b, &ss.b),
    ] {
        let e = rel_dist(a, b);
        assert!(
            e <= TOL,
            "{file}: {name} differs by {e:e}\nruntime {a}\nreference {b}"
        );
    }
    let sym = loaded(file).d.symbolic_state_space().unwrap().unwrap();
    for (name, a, b) in [("A", &sym.a, &ss.a), ("B", &sym.b, &ss.b)] {
        let e = rel_dist(&a.eval(&n.values), b);
        assert!(e <= TOL, "{file}: symbolic {name} differs by {e:e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn qcm_matches_reference(seed in any::<u64>()) {
        let p = generic::qcm(&mut Rng::new(seed), false);
        let n = runtime("qcm.sprung", &p.overrides(false));
        assert_close("qcm.sprung", &n, &p.matrices(), &p.state_space(false));
    }

    #[test]
    fn qcm_tyre_damping_matches_reference(seed in any::<u64>()) {
        let p = generic::qcm(&mut Rng::new(seed), true);
        let n = runtime("qcm-tyre-damping.sprung", &p.overrides(true));
        assert_close("qcm-tyre-damping.sprung", &n, &p.matrices(), &p.state_space(true));
    }

    #[test]
    fn bcm_matches_reference(seed in any::<u64>()) {
        let p = generic::bcm(&mut Rng::new(seed));
        let n = runtime("bcm.sprung", &p.overrides());
        assert_close("bcm.sprung", &n, &p.matrices(), &p.state_space());
    }

    #[test]
    fn hcm_matches_reference(seed in any::<u64>()) {
        let p = generic::hcm(&mut Rng::new(seed), Bar::Better);
        let n = runtime("hcm.sprung", &p.overrides());
        assert_close("hcm.sprung", &n, &p.matrices(), &p.state_space());
    }

    #[test]
    fn hcm_simple_bar_matches_reference(seed in any::<u64>()) {
        let p = generic::hcm(&mut Rng::new(seed), Bar::Simple);
        let n = runtime("hcm-simple-bar.sprung", &p.overrides());
        assert_close("hcm-simple-bar.sprung", &n, &p.matrices(), &p.state_space());
    }

    #[test]
    fn fcm_matches_reference(seed in any::<u64>()) {
        let p = generic::fcm(&mut Rng::new(seed), FcmVariant::FrontBar);
        let n = runtime("fcm.sprung", &p.overrides());
        assert_close("fcm.sprung", &n, &p.matrices(), &p.state_space());
    }

    #[test]
    fn fcm_two_bars_matches_reference(seed in any::<u64>()) {
        let p = generic::fcm(&mut Rng::new(seed), FcmVariant::TwoBars);
        let n = runtime("fcm-two-bars.sprung", &p.overrides());
        assert_close("fcm-two-bars.sprung", &n, &p.matrices(), &p.state_space());
    }

    #[test]
    fn fcm_no_bar_matches_reference(seed in any::<u64>()) {
        let p = generic::fcm(&mut Rng::new(seed), FcmVariant::NoBar);
        let n = runtime("fcm-no-bar.sprung", &p.overrides());
        assert_close("fcm-no-bar.sprung", &n, &p.matrices(), &p.state_space());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The public entry point, file to numbers, at random parameters for every model.
    #[test]
    fn evaluate_file_matches_reference(seed in any::<u64>()) {
        let mut r = Rng::new(seed);
        let q = generic::qcm(&mut r, true);
        let b = generic::bcm(&mut r);
        let h = generic::hcm(&mut r, Bar::Better);
        let hs = Hcm { bar: Bar::Simple, ..h };
        let f = generic::fcm(&mut r, FcmVariant::FrontBar);
        let f2 = generic::fcm(&mut r, FcmVariant::TwoBars);
        let f0 = generic::fcm(&mut r, FcmVariant::NoBar);
        let qd = verify::Qcm { cu: 0.0, ..q };
        let cases: [Case; 8] = [
            ("qcm.sprung", qd.overrides(false), qd.matrices(), qd.state_space(false)),
            ("qcm-tyre-damping.sprung", q.overrides(true), q.matrices(), q.state_space(true)),
            ("bcm.sprung", b.overrides(), b.matrices(), b.state_space()),
            ("hcm.sprung", h.overrides(), h.matrices(), h.state_space()),
            ("hcm-simple-bar.sprung", hs.overrides(), hs.matrices(), hs.state_space()),
            ("fcm.sprung", f.overrides(), f.matrices(), f.state_space()),
            ("fcm-two-bars.sprung", f2.overrides(), f2.matrices(), f2.state_space()),
            ("fcm-no-bar.sprung", f0.overrides(), f0.matrices(), f0.state_space()),
        ];
        for (file, ov, m, ss) in &cases {
            let ev = sprung_derivation::evaluate_file(&path(file), ov).unwrap();
            assert_close(file, &ev.numeric, m, ss);
        }
    }
}

use verify::Hcm;

/// The DESIGN.md defaults of the reference structs are the model files' defaults.
#[test]
fn defaults_match_the_model_files() {
    use verify::{Bcm, Fcm, Qcm};
    let cases: [(&'static str, Mats, StateSpace); 8] = [
        (
            "qcm.sprung",
            Qcm::default().matrices(),
            Qcm::default().state_space(false),
        ),
        (
            "qcm-tyre-damping.sprung",
            Qcm::tyre_damping_default().matrices(),
            Qcm::tyre_damping_default().state_space(true),
        ),
        (
            "bcm.sprung",
            Bcm::default().matrices(),
            Bcm::default().state_space(),
        ),
        (
            "hcm.sprung",
            Hcm::default().matrices(),
            Hcm::default().state_space(),
        ),
        (
            "hcm-simple-bar.sprung",
            Hcm {
                bar: Bar::Simple,
                ..Hcm::default()
            }
            .matrices(),
            Hcm {
                bar: Bar::Simple,
                ..Hcm::default()
            }
            .state_space(),
        ),
        (
            "fcm.sprung",
            Fcm::default().matrices(),
            Fcm::default().state_space(),
        ),
        (
            "fcm-two-bars.sprung",
            Fcm::two_bars_default().matrices(),
            Fcm::two_bars_default().state_space(),
        ),
        (
            "fcm-no-bar.sprung",
            Fcm::no_bar_default().matrices(),
            Fcm::no_bar_default().state_space(),
        ),
    ];
    for (file, m, ss) in &cases {
        let ev = sprung_derivation::evaluate_file(&path(file), &[]).unwrap();
        assert_close(file, &ev.numeric, m, ss);
    }
}
