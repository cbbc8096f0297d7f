//! The comfort of a nonlinear model from its simulation ([`sprung_analysis::nlcomfort`]), on the
//! quarter car of `data/qcm-active-liftoff.sprung` (a tyre that lifts off, a bump stop,
//! a linear damper): on a smooth road where the tyre stays down and the stop open it is
//! the linear model's time-domain comfort on the same realisation (the same weighting
//! filter, the linear run exact for inputs linear between samples); on a rough one the
//! tyre leaves the road and the stop engages, located, and the figures part from the
//! linearisation's.

use sprung_analysis::comfort::{self, ComfortOptions, TimeOptions, Weighting};
use sprung_analysis::nonlinear::{NlMethod, Plant};
use sprung_analysis::road::{self, Tracks};
use sprung_analysis::vehicle::Vehicle;
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};

fn setup() -> (Vehicle, Plant) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/qcm-active-liftoff.sprung");
    let ev = sprung_derivation::evaluate_file(&path, &[]).unwrap();
    let car = Vehicle::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &car.lti).unwrap();
    (car, plant)
}

fn options(speed: f64) -> ComfortOptions {
    ComfortOptions {
        speed,
        output: None,
        weighting: Weighting::Wk,
        tracks: Tracks::Identical,
        time: Some(TimeOptions {
            duration: 8.0,
            dt: 1e-3,
            seed: 3,
        }),
    }
}

#[test]
fn with_nothing_engaged_it_is_the_linear_time_domain_comfort() {
    let (car, plant) = setup();
    let spec = road::parse("iso8608:A").unwrap();
    let opt = options(10.0);
    let nl = sprung_analysis::nlcomfort::comfort_nonlinear(
        &car,
        &plant,
        &spec,
        &opt,
        NlMethod::default(),
    )
    .unwrap();
    assert_eq!(nl.output, "body_acc");
    assert_eq!(nl.tyres.len(), 1);
    assert_eq!(nl.tyres[0].lift_offs, 0, "{:?}", nl.tyres);
    assert_eq!(nl.stops[0].engagements, 0, "{:?}", nl.stops);
    let lin = comfort::comfort(&car, &spec, &opt).unwrap();
    let t = lin.time.as_ref().unwrap();
    for (what, a, b) in [
        ("a_w", nl.time.a_w, t.a_w),
        ("vdv", nl.time.vdv, t.vdv),
        ("mtvv", nl.time.mtvv, t.mtvv),
        ("a_rms", nl.a_rms, lin.a_rms_time.unwrap()),
    ] {
        eprintln!(
            "{what}: nonlinear {a}, linear {b}, relative {:e}",
            (a - b).abs() / b
        );
        assert!((a - b).abs() < 1e-3 * b, "{what}: {a} vs {b}");
    }
    // The static load and the contact force: F0 = (ms + mu) g.
    let f0 = (400.0 + 45.0) * 9.81;
    assert!(nl.tyres[0].min_load_n < f0 && nl.tyres[0].peak_load_n > f0);
}

#[test]
fn on_a_rough_road_the_tyre_leaves_it_and_the_stop_engages() {
    let (car, plant) = setup();
    let spec = road::parse("iso8608:F").unwrap();
    let opt = options(25.0);
    let nl = sprung_analysis::nlcomfort::comfort_nonlinear(
        &car,
        &plant,
        &spec,
        &opt,
        NlMethod::default(),
    )
    .unwrap();
    let tyre = &nl.tyres[0];
    assert!(tyre.lift_offs > 0 && tyre.airborne_s > 0.0, "{tyre:?}");
    assert_eq!(tyre.min_load_n, 0.0);
    let stop = &nl.stops[0];
    assert!(stop.engagements > 0 && stop.peak_force_n > 0.0, "{stop:?}");
    let lin = comfort::comfort(&car, &spec, &opt).unwrap();
    let t = lin.time.as_ref().unwrap();
    assert!(
        (nl.time.vdv - t.vdv).abs() > 0.01 * t.vdv,
        "{} vs {}",
        nl.time.vdv,
        t.vdv
    );
    // No duration: refused, saying what it needs.
    let e = sprung_analysis::nlcomfort::comfort_nonlinear(
        &car,
        &plant,
        &spec,
        &ComfortOptions {
            time: None,
            ..opt.clone()
        },
        NlMethod::default(),
    )
    .unwrap_err();
    assert!(e.message.contains("expected a duration"), "{}", e.message);
}
