//! Every input driven by its own signal ([`sprung_analysis::inputs`]), against independent
//! references vendored in `tests/data` (no Python needed here):
//! - linear: `inputs_linear.py`, `scipy.signal.lsim` (ZOH: `interp=False`, FOH:
//!   `interp=True`; `control.forced_response` agrees with the FOH run to 8e-15 of the
//!   peak) on the half car of `data/hcm-active.sprung` written by hand: two road inputs
//!   of different profiles (a bump in distance, a profile in time), an actuator driven by
//!   a chirp, a nonzero initial state. Every output within 1e-9 of its peak, the final
//!   state within 1e-9 of its largest component.
//! - nonlinear: `inputs_nonlinear.py`, `solve_ivp` DOP853 at rtol 1e-11 with every branch
//!   frozen between located events, on the quarter car of `data/qcm-active-liftoff.sprung`
//!   (lift-off, a bump stop, an actuator): a road in time, an actuator chirp, a nonzero
//!   initial state. At rtol 1e-10 every output within 1e-9 of its peak, every lift-off,
//!   touchdown and stop time within 1e-9 s, the final state within 1e-9.
//!
//! And: a plain road through a [`Drive`] is the road simulation it always was, bit for
//! bit (linear and nonlinear); a run continued from its final state is the longer run.

use serde_json::Value;
use sprung_analysis::inputs::{self, Drive, InputNames};
use sprung_analysis::lti::Lti;
use sprung_analysis::nonlinear::{NlMethod, Plant};
use sprung_analysis::sim::{self, Grid, Method, RoadRun};
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn json(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(data(name)).unwrap()).unwrap()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A road argument with its `file:` made absolute (the tests run in the crate's folder).
fn abs(arg: &str) -> String {
    match arg.split_once("file:") {
        Some((head, path)) => format!("{head}file:{}", data(path).display()),
        None => arg.to_string(),
    }
}

fn run_of(r: &Value, method: Method) -> RoadRun {
    RoadRun {
        grid: Grid {
            dt: r["dt"].as_f64().unwrap(),
            duration: r["duration"].as_f64().unwrap(),
            method,
        },
        speed: r["speed"].as_f64().unwrap_or(10.0),
        ..RoadRun::default()
    }
}

/// The largest difference of sampled columns relative to each column's peak.
fn worst(got: &sim::Response, want: &Value, peak: &Value, every: usize) -> f64 {
    let mut w = 0.0f64;
    for (name, col) in want.as_object().unwrap() {
        let g = got.column(name).unwrap();
        let want = f64s(col);
        assert_eq!(g.len().div_ceil(every), want.len(), "{name}");
        let p = peak[name].as_f64().unwrap();
        for (k, v) in want.iter().enumerate() {
            w = w.max((g[k * every] - v).abs() / p);
        }
    }
    w
}

#[test]
fn linear_signals_match_lsim_with_two_road_profiles_a_chirp_and_an_initial_state() {
    let r = json("inputs_linear.json");
    let ev = sprung_derivation::evaluate_file(&data("hcm-active.sprung"), &[]).unwrap();
    for (k, v) in r["params"].as_object().unwrap() {
        let i = ev.model.params.iter().position(|p| &p.name == k).unwrap();
        assert_eq!(ev.numeric.values[i], v.as_f64().unwrap(), "{k}");
    }
    let lti = Lti::from_evaluated(&ev);
    let place = sprung_analysis::placement(&ev.model, &ev.numeric.values);
    let names = InputNames::of(&lti, ev.model.roads.len());
    assert_eq!(names.roads, ["y1", "y2"]);
    assert_eq!(names.actuators, ["u"]);
    let mut drive = Drive::default();
    for road in r["roads"].as_array().unwrap() {
        drive
            .add_road(&abs(road.as_str().unwrap()), &names)
            .unwrap();
    }
    drive
        .add_force(r["actuator"].as_str().unwrap(), &names)
        .unwrap();
    for (k, v) in r["x0"].as_object().unwrap() {
        drive
            .add_state(&format!("{k}={}", v.as_f64().unwrap()), &names)
            .unwrap();
    }
    assert!(drive.roads[1].1.in_time, "road_t.csv is a profile in time");
    assert!(drive.undriven(&names).is_empty());
    let outs = sim::output_indices(&lti, &[]).unwrap();
    let every = r["store_every"].as_u64().unwrap() as usize;
    for (key, method) in [("zoh", Method::Zoh), ("foh", Method::Foh)] {
        let run =
            inputs::simulate_linear(&lti, &place, &drive, &outs, &run_of(&r, method)).unwrap();
        let w = worst(&run.response, &r[key], &r["peak"], every);
        assert!(w < 1e-9, "{key}: {w:e} of the peak");
        let want = f64s(&r[&format!("{key}_final_state")]);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = run
            .final_state
            .iter()
            .zip(&want)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(d < 1e-9 * scale, "{key}: final state off by {d:e}");
        eprintln!("{key}: outputs within {w:e} of their peaks, final state within {d:e}");
    }
    // Each signal matters: without the chirp, or from rest, the run differs.
    let mut no_force = drive.clone();
    no_force.forces.clear();
    let mut at_rest = drive.clone();
    at_rest.x0.clear();
    for d in [no_force, at_rest] {
        let run =
            inputs::simulate_linear(&lti, &place, &d, &outs, &run_of(&r, Method::Zoh)).unwrap();
        assert!(worst(&run.response, &r["zoh"], &r["peak"], every) > 1e-3);
    }
}

#[test]
fn nonlinear_signals_match_solve_ivp_with_a_road_in_time_a_chirp_and_an_initial_state() {
    let r = json("inputs_nonlinear.json");
    let ev = sprung_derivation::evaluate_file(&data("qcm-active-liftoff.sprung"), &[]).unwrap();
    for (k, v) in r["params"].as_object().unwrap() {
        let i = ev.model.params.iter().position(|p| &p.name == k).unwrap();
        assert_eq!(ev.numeric.values[i], v.as_f64().unwrap(), "{k}");
    }
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    let place = sprung_analysis::placement(&ev.model, &ev.numeric.values);
    let names = InputNames::of(&lti, ev.model.roads.len());
    let mut drive = Drive::default();
    drive
        .add_road(&abs(r["road"].as_str().unwrap()), &names)
        .unwrap();
    drive
        .add_force(r["actuator"].as_str().unwrap(), &names)
        .unwrap();
    for (k, v) in r["x0"].as_object().unwrap() {
        drive
            .add_state(&format!("{k}={}", v.as_f64().unwrap()), &names)
            .unwrap();
    }
    let outs = sim::output_indices(&lti, &[]).unwrap();
    let method = NlMethod::Dopri {
        rtol: 1e-10,
        atol: 1e-13,
    };
    let nr = inputs::simulate_nonlinear(
        &plant,
        &place,
        &drive,
        &outs,
        &run_of(&r, Method::Rk4),
        method,
        true,
    )
    .unwrap();
    let every = r["store_every"].as_u64().unwrap() as usize;
    let w = worst(&nr.response, &r["samples"], &r["peak"], every);
    assert!(w < 1e-9, "outputs {w:e} of the peak");
    let mut worst_event = 0.0f64;
    for (name, times) in r["events"].as_object().unwrap() {
        let el = nr
            .summary
            .elements
            .iter()
            .find(|e| &e.name == name)
            .unwrap();
        let got: Vec<f64> = el.intervals.iter().flat_map(|(a, b)| [*a, *b]).collect();
        let want = f64s(times);
        assert_eq!(got.len(), want.len(), "{name}: {got:?} vs {want:?}");
        for (a, b) in got.iter().zip(&want) {
            worst_event = worst_event.max((a - b).abs());
        }
    }
    assert!(worst_event < 1e-9, "events {worst_event:e} s");
    let want = f64s(&r["final_state"]);
    let d = nr
        .final_state
        .iter()
        .zip(&want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(d < 1e-9, "final state {d:e}");
    eprintln!("nonlinear: outputs within {w:e} of their peaks, events within {worst_event:e} s, final state within {d:e}");
}

#[test]
fn a_plain_road_through_a_drive_is_the_road_simulation_bit_for_bit() {
    for (model, road, method) in [
        ("hcm.sprung", "iso8608:D", Method::Zoh),
        ("qcm-tyre-damping.sprung", "bump:h=0.05,l=2", Method::Foh),
        ("fcm.sprung", "step:h=0.05,track=left", Method::Rk4),
    ] {
        let ev = sprung_derivation::evaluate_file(&data(&format!("../../../models/{model}")), &[])
            .unwrap();
        let lti = Lti::from_evaluated(&ev);
        let place = sprung_analysis::placement(&ev.model, &ev.numeric.values);
        let names = InputNames::of(&lti, ev.model.roads.len());
        let mut drive = Drive::default();
        drive.add_road(road, &names).unwrap();
        let outs = sim::output_indices(&lti, &[]).unwrap();
        let run = RoadRun {
            grid: Grid {
                dt: 2e-3,
                duration: 1.5,
                method,
            },
            tracks: sprung_analysis::road::Tracks::Coherent,
            ..RoadRun::default()
        };
        let spec = sprung_analysis::road::parse(road).unwrap();
        let want = sim::simulate_road(&place, &lti, &spec, &outs, &run).unwrap();
        let got = inputs::simulate_linear(&lti, &place, &drive, &outs, &run).unwrap();
        assert_eq!(got.response, want, "{model} on {road}");
    }
    let ev = sprung_derivation::evaluate_file(&data("../../../models/fcm-nonlinear.sprung"), &[])
        .unwrap();
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    let place = sprung_analysis::placement(&ev.model, &ev.numeric.values);
    let names = InputNames::of(&lti, ev.model.roads.len());
    let road = "bump:h=0.1,l=1,track=left";
    let mut drive = Drive::default();
    drive.add_road(road, &names).unwrap();
    let outs = sim::output_indices(&lti, &[]).unwrap();
    let run = RoadRun {
        grid: Grid {
            dt: 1e-3,
            duration: 1.0,
            method: Method::Rk4,
        },
        ..RoadRun::default()
    };
    let spec = sprung_analysis::road::parse(road).unwrap();
    let want = sprung_analysis::nonlinear::simulate_road(
        &ev.model,
        &ev.numeric.values,
        &plant,
        &spec,
        &outs,
        &run,
        NlMethod::default(),
    )
    .unwrap();
    let got = inputs::simulate_nonlinear(
        &plant,
        &place,
        &drive,
        &outs,
        &run,
        NlMethod::default(),
        true,
    )
    .unwrap();
    assert_eq!(got, want);
}

#[test]
fn a_run_continued_from_its_final_state_is_the_longer_run() {
    // Time-invariant inputs (a constant force, a flat road), so the second second of a
    // two-second run is a one-second run from the first second's final state.
    let ev =
        sprung_derivation::evaluate_file(&data("../../../models/qcm-active.sprung"), &[]).unwrap();
    let lti = Lti::from_evaluated(&ev);
    let place = sprung_analysis::placement(&ev.model, &ev.numeric.values);
    let names = InputNames::of(&lti, ev.model.roads.len());
    let mut drive = Drive::default();
    drive.add_force("u=800", &names).unwrap();
    assert_eq!(drive.undriven(&names), ["y"]);
    let outs = sim::output_indices(&lti, &[]).unwrap();
    let grid = |duration| RoadRun {
        grid: Grid {
            dt: 1e-3,
            duration,
            method: Method::Zoh,
        },
        ..RoadRun::default()
    };
    let long = inputs::simulate_linear(&lti, &place, &drive, &outs, &grid(2.0)).unwrap();
    let first = inputs::simulate_linear(&lti, &place, &drive, &outs, &grid(1.0)).unwrap();
    // The final state through the JSON a run writes (`final_state` by state name).
    let dir = std::env::temp_dir().join(format!("sprung-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.json");
    let fs: serde_json::Map<String, Value> = names
        .states
        .iter()
        .zip(&first.final_state)
        .map(|(n, v)| (n.clone(), Value::from(*v)))
        .collect();
    std::fs::write(&file, serde_json::json!({ "final_state": fs }).to_string()).unwrap();
    let mut next = drive.clone();
    next.add_state(file.to_str().unwrap(), &names).unwrap();
    assert_eq!(next.x0, first.final_state);
    let second = inputs::simulate_linear(&lti, &place, &next, &outs, &grid(1.0)).unwrap();
    for (c, name) in second.response.names.iter().enumerate() {
        let peak = long.response.peak(name).unwrap();
        for k in 0..=1000 {
            let (a, b) = (second.response.y[c][k], long.response.y[c][1000 + k]);
            assert!((a - b).abs() <= 1e-9 * peak, "{name} at {k}: {a} vs {b}");
        }
    }
    // A JSON of another model is refused by name.
    std::fs::write(&file, r#"{"final_state": {"zs": 1.0}}"#).unwrap();
    let e = next.add_state(file.to_str().unwrap(), &names).unwrap_err();
    assert!(e.to_string().contains("`zs`"), "{e}");
    assert_eq!(next.x0, first.final_state, "a refused file changes nothing");
    std::fs::remove_dir_all(&dir).unwrap();
}
