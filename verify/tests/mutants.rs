//! The suite catches wrong derivations: each thesis model's DSL text is mutated (a lever
//! arm's sign flipped, a spring moved to the wrong corner, an element dropped, two wheel
//! masses swapped, a1 for a2, b1 for b2, a bar's ends swapped, ...), the mutant is parsed
//! and evaluated by `codegen`, and the test asserts that it is *accepted* by the DSL (so
//! that it is the reference comparison, not the parser, that catches it) and that it
//! differs from the hand-derived reference far beyond the comparison's tolerance
//! (1e-12), while the unmutated text agrees with it. Every mutant is evaluated at generic
//! parameters (distinct left/right and front/rear values), since at the files' defaults
//! some mutants (swapping equal wheel masses) would be invisible.

use std::path::PathBuf;

use verify::reference::{generic, Bar, FcmVariant, Mats};
use verify::{rel_dist, Rng};

/// `(file, description, [(from, to)])`: every `from` must occur exactly once.
type Mutant = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
);

const MUTANTS: &[Mutant] = &[
    // Quarter car.
    (
        "qcm.sprung",
        "tyre on the body instead of the wheel",
        &[("tyre tyre: xu -- y = kt;", "tyre tyre: xs -- y = kt;")],
    ),
    (
        "qcm.sprung",
        "shock absorber dropped",
        &[("damper shock: xs -- xu = cs;", "")],
    ),
    (
        "qcm.sprung",
        "sprung and unsprung masses swapped",
        &[
            ("mass xs = ms;", "mass xs = mu;"),
            ("mass xu = mu;", "mass xu = ms;"),
        ],
    ),
    (
        "qcm-tyre-damping.sprung",
        "tyre damping dropped",
        &[("= kt, damping cu;", "= kt;")],
    ),
    (
        "qcm-tyre-damping.sprung",
        "tyre damping is the suspension damping",
        &[("= kt, damping cu;", "= kt, damping cs;")],
    ),
    // Bicycle car.
    (
        "bcm.sprung",
        "front lever arm sign flipped",
        &[("point front at (a1, 0);", "point front at (-a1, 0);")],
    ),
    (
        "bcm.sprung",
        "front spring moved to the rear mount",
        &[("body.front -- x1 = k1;", "body.rear -- x1 = k1;")],
    ),
    (
        "bcm.sprung",
        "rear damper dropped",
        &[("damper damp_r: body.rear -- x2 = c2;", "")],
    ),
    (
        "bcm.sprung",
        "front and rear wheel masses swapped",
        &[
            ("mass x1 = m1;", "mass x1 = m2;"),
            ("mass x2 = m2;", "mass x2 = m1;"),
        ],
    ),
    (
        "bcm.sprung",
        "a1 for a2 at the rear mount",
        &[("point rear at (-a2, 0);", "point rear at (-a1, 0);")],
    ),
    (
        "bcm.sprung",
        "front tyre missing its stiffness (kt1 -> k1, the 3.13 K33 misprint)",
        &[(
            "tyre tyre_f: x1 -- y1 = kt1;",
            "tyre tyre_f: x1 -- y1 = k1;",
        )],
    ),
    // Half car, better bar.
    (
        "hcm.sprung",
        "left half-track sign flipped",
        &[("point left at (0, b1);", "point left at (0, -b1);")],
    ),
    (
        "hcm.sprung",
        "b1 for b2 at the right mount",
        &[("point right at (0, -b2);", "point right at (0, -b1);")],
    ),
    (
        "hcm.sprung",
        "anti-roll bar ends swapped",
        &[("roll phi, x1 -- x2, track w", "roll phi, x2 -- x1, track w")],
    ),
    (
        "hcm.sprung",
        "better bar replaced by the simple one",
        &[("roll phi, x1 -- x2, track w = kR;", "roll phi = kR;")],
    ),
    (
        "hcm.sprung",
        "left and right wheel masses swapped",
        &[
            ("mass x1 = m1;", "mass x1 = m2;"),
            ("mass x2 = m2;", "mass x2 = m1;"),
        ],
    ),
    // Half car, simple bar.
    (
        "hcm-simple-bar.sprung",
        "anti-roll bar dropped",
        &[("antiroll bar: roll phi = kR;", "")],
    ),
    (
        "hcm-simple-bar.sprung",
        "left damper moved to the right mount",
        &[("body.left -- x1 = c;", "body.right -- x1 = c;")],
    ),
    // Full car.
    (
        "fcm.sprung",
        "rear-left pitch lever sign flipped",
        &[("point rl at (-a2, b1);", "point rl at (a2, b1);")],
    ),
    (
        "fcm.sprung",
        "rear-left spring moved to the rear-right corner",
        &[("body.rl -- x3 = kr;", "body.rr -- x3 = kr;")],
    ),
    (
        "fcm.sprung",
        "front-right damper dropped",
        &[("damper damp_fr: body.fr -- x2 = cf;", "")],
    ),
    (
        "fcm.sprung",
        "front-left and rear-left wheel masses swapped",
        &[
            ("mass x1 = mf;", "mass x1 = mr;"),
            ("mass x3 = mr;", "mass x3 = mf;"),
        ],
    ),
    (
        "fcm.sprung",
        "front bar mounted on the rear wheels",
        &[(
            "roll phi, x1 -- x2, track w = kR;",
            "roll phi, x3 -- x4, track w = kR;",
        )],
    ),
    (
        "fcm.sprung",
        "rear-left tyre with the front tyre rate",
        &[(
            "tyre tyre_rl: x3 -- y3 = ktr;",
            "tyre tyre_rl: x3 -- y3 = ktf;",
        )],
    ),
    (
        "fcm.sprung",
        "rear wheels' lateral positions swapped (the thesis's 3.37-3.38 signs)",
        &[
            ("point rl at (-a2, b1);", "point rl at (-a2, -b1);"),
            ("point rr at (-a2, -b2);", "point rr at (-a2, b2);"),
        ],
    ),
    (
        "fcm-two-bars.sprung",
        "rear bar as printed in eq. 3.40, (x4 - x3)",
        &[(
            "roll phi, x3 -- x4, track w = kRr;",
            "roll phi, x4 -- x3, track w = kRr;",
        )],
    ),
    (
        "fcm-no-bar.sprung",
        "front-right half-track sign flipped",
        &[("point fr at (a1, -b2);", "point fr at (a1, b2);")],
    ),
];

/// Mutants the DSL itself refuses before any number is produced (units are checked:
/// a stiffness must be N/m or N m/rad, a damping N s/m): the thesis's c-for-k and
/// k-for-c mix-ups cannot even be written.
const REJECTED: &[Mutant] = &[
    (
        "qcm.sprung",
        "c vs k: the spring takes the damper's rate (3.31 K21, 3.44 k34)",
        &[("spring susp: xs -- xu = ks;", "spring susp: xs -- xu = cs;")],
    ),
    (
        "fcm.sprung",
        "k vs c: a damper with a spring rate",
        &[(
            "damper damp_fl: body.fl -- x1 = cf;",
            "damper damp_fl: body.fl -- x1 = kf;",
        )],
    ),
    (
        "fcm.sprung",
        "bar rate kr for kR (3.44 k45, k22, 3.33): N/m where N m/rad is expected",
        &[("track w = kR;", "track w = kr;")],
    ),
];

fn source(file: &str) -> String {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")).join(file);
    std::fs::read_to_string(p).unwrap()
}

/// The reference and its overrides at generic parameters for a model file.
fn reference(file: &str, r: &mut Rng) -> (Mats, Vec<(String, f64)>) {
    match file {
        "qcm.sprung" => {
            let p = generic::qcm(r, false);
            (p.matrices(), p.overrides(false))
        }
        "qcm-tyre-damping.sprung" => {
            let p = generic::qcm(r, true);
            (p.matrices(), p.overrides(true))
        }
        "bcm.sprung" => {
            let p = generic::bcm(r);
            (p.matrices(), p.overrides())
        }
        "hcm.sprung" => {
            let p = generic::hcm(r, Bar::Better);
            (p.matrices(), p.overrides())
        }
        "hcm-simple-bar.sprung" => {
            let p = generic::hcm(r, Bar::Simple);
            (p.matrices(), p.overrides())
        }
        "fcm.sprung" => {
            let p = generic::fcm(r, FcmVariant::FrontBar);
            (p.matrices(), p.overrides())
        }
        "fcm-two-bars.sprung" => {
            let p = generic::fcm(r, FcmVariant::TwoBars);
            (p.matrices(), p.overrides())
        }
        "fcm-no-bar.sprung" => {
            let p = generic::fcm(r, FcmVariant::NoBar);
            (p.matrices(), p.overrides())
        }
        other => panic!("no reference for {other}"),
    }
}

/// The largest relative distance over `M, C, K, F, G` (infinite on a shape change).
fn distance(src: &str, file: &str, ov: &[(String, f64)], r: &Mats) -> f64 {
    let ev = sprung_derivation::evaluate_source(src, file, ov)
        .unwrap_or_else(|e| panic!("{file}: the mutant must be a valid model: {e}"));
    let n = &ev.numeric;
    [
        rel_dist(&n.m, &r.m),
        rel_dist(&n.c, &r.c),
        rel_dist(&n.k, &r.k),
        rel_dist(&n.f, &r.f),
        rel_dist(&n.g, &r.g),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// The smallest distance from the reference over five generic parameter sets of the
/// mutant `edits` of `file` (seeded by `i`), the unmutated text checked to agree at each.
fn mutant_distance(i: usize, file: &str, edits: &[(&str, &str)]) -> f64 {
    let original = source(file);
    let mut src = original.clone();
    for (from, to) in edits.iter() {
        assert_eq!(
            src.matches(from).count(),
            1,
            "{file}: `{from}` must occur exactly once"
        );
        src = src.replacen(from, to, 1);
    }
    let mut least = f64::INFINITY;
    for seed in 0..5u64 {
        let mut r = Rng::new(1000 + 10 * i as u64 + seed);
        let (reference, ov) = reference(file, &mut r);
        let clean = distance(&original, file, &ov, &reference);
        assert!(clean <= 1e-12, "{file}: the original differs by {clean:e}");
        least = least.min(distance(&src, file, &ov, &reference));
    }
    least
}

/// Caught: the mutant differs from the reference far beyond the comparison's tolerance
/// at every parameter set.
fn caught(d: f64) -> bool {
    d > 1e-6
}

#[test]
fn every_mutant_is_caught_by_the_reference_comparison() {
    let survivors: Vec<String> = MUTANTS
        .iter()
        .enumerate()
        .filter_map(|(i, (file, what, edits))| {
            let d = mutant_distance(i, file, edits);
            (!caught(d)).then(|| format!("{file}: `{what}` (distance {d:e})"))
        })
        .collect();
    assert!(survivors.is_empty(), "mutants not caught: {survivors:#?}");
}

/// The check can fail: an edit that changes nothing the equations see (spacing,
/// parentheses) survives the comparison that catches every mutant above.
#[test]
fn a_mutant_that_changes_nothing_survives() {
    let harmless: &[(&str, &[(&str, &str)])] = &[
        ("qcm.sprung", &[("mass xs = ms;", "mass xs = ms ;")]),
        (
            "bcm.sprung",
            &[("point rear at (-a2, 0);", "point rear at (-(a2), 0);")],
        ),
    ];
    for (i, (file, edits)) in harmless.iter().enumerate() {
        let d = mutant_distance(i, file, edits);
        assert!(
            !caught(d),
            "{file}: {edits:?} changes nothing, yet distance {d:e}"
        );
    }
}

#[test]
fn unit_mix_ups_are_rejected_by_the_dsl() {
    for (file, what, edits) in REJECTED {
        let mut src = source(file);
        for (from, to) in edits.iter() {
            assert_eq!(src.matches(from).count(), 1, "{file}: `{from}`");
            src = src.replacen(from, to, 1);
        }
        let err = sprung_derivation::evaluate_source(&src, file, &[])
            .err()
            .unwrap_or_else(|| panic!("{file}: `{what}` was accepted"))
            .to_string();
        assert!(err.contains("expected a"), "{file}: `{what}`: {err}");
        assert!(err.contains(file), "{file}: message names no file: {err}");
    }
}
