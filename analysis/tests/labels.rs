//! Tests of `sprung_ride::labels` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use sprung_analysis::labels::*;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};

fn load(name: &str) -> Vehicle {
    let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    let ev = sprung_derivation::evaluate_file(std::path::Path::new(&path), &[])
        .expect("model evaluates");
    Vehicle::from_evaluated(&ev)
}

#[test]
fn fcm_coordinates_are_named_by_what_moves() {
    let m = load("fcm");
    let l: Vec<String> = coord_labels(&m).iter().map(CoordLabel::full).collect();
    assert_eq!(
        l,
        [
            "body heave",
            "body roll",
            "body pitch",
            "wheel hop x1 (front left)",
            "wheel hop x2 (front right)",
            "wheel hop x3 (rear left)",
            "wheel hop x4 (rear right)"
        ]
    );
}

#[test]
fn qcm_and_bcm_labels() {
    let m = load("qcm");
    let l: Vec<String> = coord_labels(&m).iter().map(CoordLabel::full).collect();
    assert_eq!(l, ["xs heave", "wheel hop xu"]);
    let m = load("bcm");
    let l: Vec<String> = coord_labels(&m).iter().map(CoordLabel::full).collect();
    assert_eq!(l[2], "wheel hop x1 (front)");
    assert_eq!(l[3], "wheel hop x2 (rear)");
}

#[test]
fn mode_labels_join_without_repeating_the_group() {
    let m = load("fcm");
    let l = coord_labels(&m);
    assert_eq!(
        mode_label(&l, &[0.6, 0.0, 0.3, 0.05, 0.05, 0.0, 0.0], &[0.0; 7]),
        "body heave + pitch"
    );
    assert_eq!(
        mode_label(&l, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.5], &[0.0; 7]),
        "wheel hop x3 (rear left) + x4 (rear right), in phase"
    );
    assert_eq!(
        mode_label(&l, &[0.1, 0.8, 0.1, 0.0, 0.0, 0.0, 0.0], &[0.0; 7]),
        "body roll"
    );
    // The full car's pitch-hop: rear against front.
    let pitch_hop = [0.0, 0.0, 0.0, 180.0, 180.0, 0.0, 0.0];
    assert_eq!(
        mode_label(&l, &[0.0, 0.0, 0.0, 0.2, 0.2, 0.3, 0.3], &pitch_hop),
        "wheel hop x3 (rear left) + x4 (rear right) - x1 (front left) - x2 (front right)"
    );
    assert_eq!(
        mode_label(&l, &[0.0, 0.0, 0.0, 0.2, 0.2, 0.3, 0.3], &[0.0; 7]),
        "wheel hop x3 (rear left) + x4 (rear right) + x1 (front left) + x2 (front right)"
    );
    let anti = [0.0, 0.0, 0.0, 0.0, 0.0, 180.0, 0.0];
    assert_eq!(
        mode_label(&l, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.5], &anti),
        "wheel hop x3 (rear left) + x4 (rear right), anti-phase"
    );
}

/// The names of a model's damped modes at its defaults, by frequency.
fn names(model: &str) -> Vec<String> {
    let m = load(model);
    let labels = coord_labels(&m);
    sprung_analysis::modes::modes_of(&m.m, &m.k, &m.a, &labels, false)
        .expect("modes")
        .iter()
        .map(|x| mode_name(&m, &x.energy, &x.shape, &x.phase_deg))
        .collect()
}

#[test]
fn full_car_modes_are_named_as_an_engineer_names_them() {
    assert_eq!(
        names("fcm"),
        [
            "heave",
            "pitch",
            "roll",
            "wheel hop, front and rear in opposite phase",
            "rear wheel hop, left and right in opposite phase",
            "wheel hop, all four in phase",
            "front wheel hop, left and right in opposite phase",
        ]
    );
    assert_eq!(names("qcm"), ["heave", "wheel hop"]);
    let hcm = names("hcm");
    assert!(hcm.contains(&"roll".to_string()), "{hcm:?}");
    assert!(
        hcm.contains(&"wheel hop, left and right in phase".to_string()),
        "{hcm:?}"
    );
    assert!(
        hcm.contains(&"wheel hop, left and right in opposite phase".to_string()),
        "{hcm:?}"
    );
}

#[test]
fn four_wheel_patterns() {
    let m = load("fcm");
    let e = [0.0, 0.0, 0.0, 0.25, 0.25, 0.25, 0.25];
    let shape = |s: [f64; 4]| [0.0, 0.0, 0.0, s[0], s[1], s[2], s[3]];
    let name = |s| mode_name(&m, &e, &shape(s), &[0.0; 7]);
    assert_eq!(
        name([1.0, -1.0, -1.0, 1.0]),
        "wheel warp (the diagonals in opposite phase)"
    );
    assert_eq!(name([1.0, 1.0, 1.0, 1.0]), "wheel hop, all four in phase");
    assert_eq!(
        name([1.0, -1.0, 1.0, -1.0]),
        "wheel hop, left and right in opposite phase"
    );
    assert_eq!(
        name([1.0, 1.0, -1.0, -1.0]),
        "wheel hop, front and rear in opposite phase"
    );
    // A body mode: heave and pitch together.
    let e = [0.6, 0.0, 0.35, 0.0125, 0.0125, 0.0125, 0.0125];
    assert_eq!(mode_name(&m, &e, &[1.0; 7], &[0.0; 7]), "heave + pitch");
}
