//! Road edges under a damped tyre that lifts off, against an independent SciPy reference
//! (`analysis/tests/data/road_edges.py`: the quarter car of
//! `data/qcm-damped-liftoff.sprung` written by hand, `solve_ivp` DOP853 at rtol 1e-10
//! with every branch frozen between located events, vendored as `road_edges.json`; no
//! Python needed here). Cases: a step down, a step up, a short pothole (the wheel still
//! in the air at its far edge), a long one (landed before it), a cleat, and a step up
//! under a wheel in the air, each as the exact step (the rule derived in `sprung_laws`:
//! the wheel's velocity jumps by `max(0, ct dh) / mu`) and as ramps of 1e-3, 1e-4 and
//! 1e-5 m at 10 m/s.
//!
//! `sprung simulate`'s library path (the model file, the road specs or a ramped table
//! road, the default method) must give the reference's positions and contact force to
//! 1e-6 of their peaks and its lift-off and touchdown times to 1e-6 s, on the steps and
//! on the ramps; and sprung's ramps must converge to its step.

use serde_json::Value;
use sprung_analysis::lti::Lti;
use sprung_analysis::nonlinear::{self, NlMethod, NlResponse, Plant};
use sprung_analysis::road::{self, RoadSpec, Shape, Side, Tracks};
use sprung_analysis::sim::{self, Grid, Method, RoadRun};
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};

fn data(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn reference() -> Value {
    serde_json::from_str(&std::fs::read_to_string(data("road_edges.json")).unwrap()).unwrap()
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The edges `(x, dh)` of a case.
fn edges(case: &Value) -> Vec<(f64, f64)> {
    case["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_f64().unwrap(), e[1].as_f64().unwrap()))
        .collect()
}

/// The road of a case: the spec a user writes for the exact edges (a step, a pothole, a
/// cleat; none for two steps), or a measured-profile table whose ramps are `eps` long.
fn road_of(edges: &[(f64, f64)], eps: f64) -> Option<RoadSpec> {
    if eps == 0.0 {
        let (x0, h) = edges[0];
        let spec = match edges {
            [_] => format!("step:h={h},x0={x0}"),
            [_, (x1, h1)] if *h1 == -h && h < 0.0 => {
                format!("pothole:d={},l={},x0={x0}", -h, x1 - x0)
            }
            [_, (x1, h1)] if *h1 == -h => format!("cleat:h={h},l={},x0={x0}", x1 - x0),
            _ => return None,
        };
        return Some(road::parse(&spec).unwrap());
    }
    let (mut x, mut z) = (vec![0.0], vec![0.0]);
    let mut level = 0.0;
    for &(xe, dh) in edges {
        x.extend([xe, xe + eps]);
        z.extend([level, level + dh]);
        level += dh;
    }
    x.push(100.0);
    z.push(level);
    Some(RoadSpec {
        text: format!("ramps of {eps} m"),
        shape: Shape::Table {
            path: "ramps".into(),
            x,
            z,
        },
        side: Side::Both,
        in_time: false,
    })
}

struct Setup {
    ev: sprung_derivation::Evaluated,
    lti: Lti,
    plant: Plant,
}

fn setup(r: &Value) -> Setup {
    let ev = sprung_derivation::evaluate_file(&data("qcm-damped-liftoff.sprung"), &[]).unwrap();
    // The reference's parameters are the model's.
    for (k, v) in r["params"].as_object().unwrap() {
        let i = ev.model.params.iter().position(|p| &p.name == k).unwrap();
        assert_eq!(ev.numeric.values[i], v.as_f64().unwrap(), "{k}");
    }
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    Setup { ev, lti, plant }
}

/// sprung's run of a case (`eps = 0`: the exact edges) by the default method.
fn run(s: &Setup, r: &Value, edges: &[(f64, f64)], eps: f64, method: NlMethod) -> NlResponse {
    let (dt, duration, speed) = (
        r["dt"].as_f64().unwrap(),
        r["duration"].as_f64().unwrap(),
        r["speed"].as_f64().unwrap(),
    );
    let outs = sim::output_indices(&s.lti, &[]).unwrap();
    match road_of(edges, eps) {
        Some(spec) => {
            let rr = RoadRun {
                grid: Grid {
                    dt,
                    duration,
                    method: Method::Zoh,
                },
                speed,
                seed: 1,
                tracks: Tracks::Identical,
            };
            let values = s.ev.numeric.values.clone();
            nonlinear::simulate_road(&s.ev.model, &values, &s.plant, &spec, &outs, &rr, method)
                .unwrap()
        }
        None => {
            // Steps that no spec writes: the road as a signal with its edges as breaks.
            let e = edges.to_vec();
            let road = move |t: f64, v: &mut [f64], rate: &mut [f64]| {
                v[0] = e
                    .iter()
                    .filter(|(x, _)| speed * t >= *x)
                    .map(|(_, h)| h)
                    .sum();
                rate[0] = 0.0;
            };
            let breaks: Vec<f64> = edges.iter().map(|(x, _)| x / speed).collect();
            nonlinear::simulate(&s.plant, &road, &breaks, &outs, dt, duration, method).unwrap()
        }
    }
}

/// Worst difference of the stored samples and of the peaks, relative to each signal's
/// peak, and of the airborne intervals' ends, s.
fn compare(res: &NlResponse, v: &Value) -> (f64, f64, f64) {
    let dt = res.response.t[1] - res.response.t[0];
    let samples = &v["samples"];
    let t = f64s(&samples["t"]);
    let (mut worst, mut worst_peak) = (0.0f64, 0.0f64);
    for name in ["xs", "xu", "tyre_load"] {
        let ours = res.response.column(name).unwrap();
        let want = f64s(&samples[name]);
        let (peak, peak_t) = (
            v["peaks"][name][0].as_f64().unwrap(),
            v["peaks"][name][1].as_f64().unwrap(),
        );
        for (k, tk) in t.iter().enumerate() {
            let i = (tk / dt).round() as usize;
            worst = worst.max((ours[i] - want[k]).abs() / peak.abs());
        }
        // Our value at the reference's peak sample, and our own peak.
        let i = (peak_t / dt).round() as usize;
        let our_peak = ours
            .iter()
            .fold(0.0f64, |m, x| if x.abs() > m.abs() { *x } else { m });
        worst_peak = worst_peak
            .max((ours[i] - peak).abs() / peak.abs())
            .max((our_peak - peak).abs() / peak.abs());
    }
    let air = &res
        .summary
        .elements
        .iter()
        .find(|e| e.name == "tyre")
        .unwrap()
        .intervals;
    let want: Vec<Vec<f64>> = v["airborne"].as_array().unwrap().iter().map(f64s).collect();
    assert_eq!(air.len(), want.len(), "airborne {air:?} vs {want:?}");
    let mut worst_t = 0.0f64;
    for (a, w) in air.iter().zip(&want) {
        worst_t = worst_t.max((a.0 - w[0]).abs()).max((a.1 - w[1]).abs());
    }
    (worst, worst_peak, worst_t)
}

/// Tolerances: the reference's own error (its `self_error`, DOP853 at rtol 1e-10 against
/// 1e-12) is below 4e-10 of the peaks and 7e-12 s; sprung at its default rtol 1e-8 is
/// (measured on every case and variant) within 1.3e-9 of the peaks and 2e-11 s of the
/// events. 1e-6 of the peak and 1e-6 s leave room for other machines' rounding, while
/// the linear jump `B_v dh` that sprung applied before (a pull `ct dh / mu` through a
/// tyre off the road) is 0.10 to 0.36 of the peaks and 3.5 to 4.5 ms off the touchdowns
/// on every case with a step down (measured), and fails by far.
const TOL_REL: f64 = 1e-6;
const TOL_T: f64 = 1e-6;

#[test]
fn road_edges_through_a_damped_lift_off_tyre_match_the_scipy_reference() {
    let r = reference();
    let s = setup(&r);
    let mut report = Vec::new();
    for (name, case) in r["cases"].as_object().unwrap() {
        let e = edges(case);
        for (key, v) in case["variants"].as_object().unwrap() {
            let self_err = v["self_error"]["relative_to_peak"].as_f64().unwrap();
            assert!(
                self_err < 1e-8,
                "{name} {key}: the reference's own error {self_err:e}"
            );
            let eps = v["eps"].as_f64().unwrap();
            let res = run(&s, &r, &e, eps, NlMethod::default());
            let (w, wp, wt) = compare(&res, v);
            report.push(format!(
                "{name} {key}: samples {w:.2e}, peaks {wp:.2e}, events {wt:.2e} s"
            ));
            assert!(w < TOL_REL && wp < TOL_REL, "{name} {key}: {w:e} {wp:e}");
            assert!(wt < TOL_T, "{name} {key}: events {wt:e} s");
        }
    }
    eprintln!("{}", report.join("\n"));
}

/// sprung's ramps converge to sprung's step: the largest difference of the wheel's
/// position (relative to its peak) shrinks with the ramp (by about ten per decade where
/// the edge pushes: a ramp acts about half its duration late; where the edge only pulls
/// the tyre is off the road over the whole ramp and the ramps equal the step), and it
/// is the reference's ramp-to-step difference.
#[test]
fn ramps_converge_to_the_step_as_the_reference_does() {
    let r = reference();
    let s = setup(&r);
    for (name, case) in r["cases"].as_object().unwrap() {
        let e = edges(case);
        let step = run(&s, &r, &e, 0.0, NlMethod::default());
        let xs = step.response.column("xu").unwrap();
        let peak = xs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut last = f64::INFINITY;
        for eps in [1e-3, 1e-4, 1e-5] {
            let ramp = run(&s, &r, &e, eps, NlMethod::default());
            let d = ramp
                .response
                .column("xu")
                .unwrap()
                .iter()
                .zip(xs)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / peak;
            // The reference's key of this ramp (Python's `%g`: `ramp_1e-05`).
            let (key, _) = case["variants"]
                .as_object()
                .unwrap()
                .iter()
                .find(|(_, v)| v["eps"].as_f64() == Some(eps))
                .unwrap();
            let want = case["ramp_vs_step_xu"][key].as_f64().unwrap();
            eprintln!("{name} ramp {eps}: {d:.3e} (reference {want:.3e})");
            assert!((d - want).abs() < 1e-6, "{name} {eps}: {d:e} vs {want:e}");
            assert!(d <= last.max(1e-8), "{name} {eps}: {d:e} after {last:e}");
            last = d;
        }
        assert!(
            last < 2e-3,
            "{name}: the shortest ramp is {last:e} from the step"
        );
    }
}
