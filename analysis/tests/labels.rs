//! Tests of `sprung_ride::labels` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

#![allow(unused_imports)]

use analysis::labels::*;
use analysis::{vehicle::Vehicle, FromEvaluated};

fn load(name: &str) -> Vehicle {
    let path = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    let ev = codegen::evaluate_file(std::path::Path::new(&path), &[]).expect("model evaluates");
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
