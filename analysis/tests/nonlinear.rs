//! Proof of the nonlinear simulation on the bundled nonlinear models, end to end (the
//! language, the derivation, the road machinery, the integrator):
//! - the scipy `solve_ivp` reference of the nonlinear peers (`verify/data/reference_nl.json`,
//!   reduced by `verify/data/make_reference_nl.py`): every signal to 1e-6 of its peak by
//!   the default method, the contact and stop times from the located events;
//! - the linear limit: stops out of reach, symmetric damping, no lift-off: the exact ZOH
//!   response of the linearisation to 1e-9;
//! - the energy balance over runs with lift-off, stops and damper switches;
//! - the first lift-off time against a bisection on a fine RK4 reference;
//! - RK4 at 1 ms against the figures of the peer's RK4.

use serde_json::Value;
use sprung_analysis::lti::Lti;
use sprung_analysis::nonlinear::{self, Law, NlMethod, Plant};
use sprung_analysis::ode::{self, Observer, System};
use sprung_analysis::road::{self, Tracks};
use sprung_analysis::sim::{self, Grid, Method, Response, RoadRun};
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};

fn model_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../models/{name}.sprung"))
}

fn load(name: &str, set: &[(&str, f64)]) -> sprung_derivation::Evaluated {
    let set: Vec<(String, f64)> = set.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    sprung_derivation::evaluate_file(&model_path(name), &set).unwrap()
}

fn reference() -> Value {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../verify/data/reference_nl.json"
    );
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A reference case: model, road spec, speed.
fn case(name: &str) -> (&'static str, &'static str, f64) {
    match name {
        "qcm_step" => ("qcm-nonlinear", "step:h=0.1,x0=0.1", 10.0),
        "qcm_drop" => ("qcm-nonlinear", "step:h=-0.1,x0=0.1", 10.0),
        "fcm_bump_both" => ("fcm-nonlinear", "halfsine:h=0.08,l=0.5,x0=0.2", 20.0),
        "fcm_bump_left" => (
            "fcm-nonlinear",
            "halfsine:h=0.08,l=0.5,x0=0.2,track=left",
            20.0,
        ),
        _ => unreachable!(),
    }
}

const CASES: [&str; 4] = ["qcm_step", "qcm_drop", "fcm_bump_both", "fcm_bump_left"];

/// The model's name for a reference series.
fn our_name(r: &str) -> String {
    if let Some(w) = r.strip_prefix("tyre_force") {
        return format!("tyre_load{}", w.to_lowercase());
    }
    if let Some(w) = r.strip_prefix("travel_") {
        return format!("travel_{}", w.to_lowercase());
    }
    r.to_string()
}

struct Run {
    ev: sprung_derivation::Evaluated,
    plant: Plant,
    res: nonlinear::NlResponse,
}

fn run(case_name: &str, method: NlMethod, dt: f64) -> Run {
    let (model, spec, speed) = case(case_name);
    let ev = load(model, &[]);
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    assert!(plant.is_nonlinear());
    let outs = sim::output_indices(&lti, &[]).unwrap();
    let rr = RoadRun {
        grid: Grid {
            dt,
            duration: 3.0,
            method: Method::Zoh,
        },
        speed,
        seed: 1,
        tracks: Tracks::Identical,
    };
    let road = road::parse(spec).unwrap();
    let values = ev.numeric.values.clone();
    let res =
        nonlinear::simulate_road(&ev.model, &values, &plant, &road, &outs, &rr, method).unwrap();
    Run { ev, plant, res }
}

/// Largest error of each reference series (that the model outputs) relative to its peak;
/// asserts `tol`. Returns the worst relative error.
fn compare(r: &Value, case_name: &str, res: &Response, tol: f64, quiet: bool) -> f64 {
    let series = r["cases"][case_name]["series"].as_object().unwrap();
    let t: Vec<f64> = series["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let dt = res.t[1] - res.t[0];
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for (name, col) in series {
        let Some(ours) = res.column(&our_name(name)) else {
            continue;
        };
        let col: Vec<f64> = col
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let peak = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut e: f64 = 0.0;
        for (k, tk) in t.iter().enumerate() {
            let i = (tk / dt).round() as usize;
            assert!((res.t[i] - tk).abs() < 1e-12);
            e = e.max((ours[i] - col[k]).abs());
        }
        if !quiet {
            eprintln!("{case_name} {name}: {e:.3e} of peak {peak:.4e}");
        }
        count += 1;
        // A signal that is zero up to rounding (roll of the symmetric bump: 5e-19) gets
        // an absolute floor.
        assert!(
            e <= tol * peak + 1e-12,
            "{case_name} {name}: {e:e} > {tol:e} x {peak:e}"
        );
        if peak > 1e-9 {
            worst = worst.max(e / peak);
        }
    }
    assert!(count >= 5, "{case_name}: only {count} series compared");
    worst
}

/// The reference's intervals for a summary element, by name (`tyre_fl`, `bump`, ...).
fn ref_intervals(r: &Value, case_name: &str, element: &str) -> Option<Vec<(f64, f64)>> {
    let (kind, wheel) = match element.split_once('_') {
        Some((k, w)) => (k, format!("wheel_{}", w.to_uppercase())),
        None => (element, "wheel".to_string()),
    };
    let key = match kind {
        "tyre" => "liftoff",
        "bump" => "bump_stop",
        "rebound" => "rebound_stop",
        _ => return None,
    };
    let v = &r["cases"][case_name]["summary"][wheel.as_str()][key]["intervals_s"];
    Some(
        v.as_array()?
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect(),
    )
}

#[test]
fn every_reference_case_and_signal_matches_to_1e6_of_its_peak() {
    let r = reference();
    for c in CASES {
        let run = run(c, NlMethod::default(), 1e-3);
        let worst = compare(&r, c, &run.res.response, 1e-6, false);
        eprintln!("{c}: worst {worst:.2e} of peak");
        // The default is far inside the requirement.
        assert!(worst < 1e-7, "{c}: {worst}");
    }
}

#[test]
fn contact_and_stop_times_match_the_reference_events() {
    let r = reference();
    for c in CASES {
        let run = run(c, NlMethod::default(), 1e-3);
        let mut worst: f64 = 0.0;
        let mut n = 0;
        for el in &run.res.summary.elements {
            let Some(want) = ref_intervals(&r, c, &el.name) else {
                continue;
            };
            assert_eq!(
                want.len(),
                el.intervals.len(),
                "{c} {}: {want:?} vs {:?}",
                el.name,
                el.intervals
            );
            for (a, b) in want.iter().zip(&el.intervals) {
                worst = worst.max((a.0 - b.0).abs()).max((a.1 - b.1).abs());
                n += 1;
            }
            // Totals as the reference adds them.
            let total: f64 = want.iter().map(|(a, b)| b - a).sum();
            assert!((total - el.active_s).abs() < 1e-9, "{c} {}", el.name);
        }
        eprintln!("{c}: {n} intervals, times within {worst:.2e} s");
        assert!(n >= 1);
        assert!(worst < 1e-9, "{c}: {worst}");
    }
}

#[test]
fn summaries_match_the_reference_figures() {
    let r = reference();
    let run = run("qcm_drop", NlMethod::default(), 1e-3);
    let s = &r["cases"]["qcm_drop"]["summary"];
    let tyre = run
        .res
        .summary
        .elements
        .iter()
        .find(|e| e.kind == "tyre")
        .unwrap();
    let (lo, hi) = tyre.contact_force.unwrap();
    assert_eq!(lo, 0.0);
    let want = s["wheel"]["peak_tyre_force"]["value"].as_f64().unwrap();
    assert!((hi - want).abs() < 1e-6 * want, "{hi} vs {want}");
    let (acc, t) = run.res.summary.peak_body_acc.unwrap();
    let want = s["peak_abs_body_acc"]["value"].as_f64().unwrap();
    assert!((acc - want).abs() < 1e-6 * want.abs(), "{acc} vs {want}");
    assert!((t - s["peak_abs_body_acc"]["t_s"].as_f64().unwrap()).abs() < 1e-12);
    // The rebound stop's peak force is its stiffness times the peak penetration.
    let reb = run
        .res
        .summary
        .elements
        .iter()
        .find(|e| e.kind == "rebound_stop")
        .unwrap();
    let pen = s["wheel"]["rebound_stop"]["max_penetration_m"]
        .as_f64()
        .unwrap();
    let k = 100000.0;
    assert!(
        (reb.peak_force - k * pen).abs() < 1e-6 * k * pen,
        "{} vs {}",
        reb.peak_force,
        k * pen
    );
}

/// Linear ZOH of the linearisation and the nonlinear simulation on the same road.
fn linear_vs_nonlinear(model: &str, set: &[(&str, f64)], spec: &str, speed: f64) -> f64 {
    let ev = load(model, set);
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    let outs = sim::output_indices(&lti, &[]).unwrap();
    let rr = RoadRun {
        grid: Grid {
            dt: 1e-3,
            duration: 2.0,
            method: Method::Zoh,
        },
        speed,
        seed: 1,
        tracks: Tracks::Identical,
    };
    let road = road::parse(spec).unwrap();
    let values = ev.numeric.values.clone();
    let lin = sim::simulate_road(
        &sprung_analysis::placement(&ev.model, &values),
        &lti,
        &road,
        &outs,
        &rr,
    )
    .unwrap();
    let nl = nonlinear::simulate_road(
        &ev.model,
        &values,
        &plant,
        &road,
        &outs,
        &rr,
        NlMethod::Dopri {
            rtol: 1e-11,
            atol: 1e-14,
        },
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for (o, name) in lin.names.iter().enumerate() {
        let a = &lin.y[o];
        let b = &nl.response.y[o];
        // Static offsets (`load` outputs) are in the nonlinear response only.
        let off = b[0] - a[0];
        let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (ke, e) = a
            .iter()
            .zip(b)
            .map(|(p, q)| (q - off - p).abs())
            .enumerate()
            .fold((0, 0.0), |m, (k, v)| if v > m.1 { (k, v) } else { m });
        eprintln!(
            "{model} {name}: {e:.2e} of peak {peak:.3e} at sample {ke}: {} vs {}",
            a[ke], b[ke]
        );
        assert!(e <= 1e-9 * peak + 1e-15, "{model} {name}: {e} vs {peak}");
        if peak > 0.0 {
            worst = worst.max(e / peak);
        }
    }
    worst
}

#[test]
fn linear_limit_equals_the_exact_zoh_response() {
    // Stops out of reach, symmetric dampers, a step too small to lift a tyre: the
    // nonlinear model is its linearisation, and a road step held on the grid is exact
    // for ZOH.
    let sym = [
        ("c_comp", 1750.0),
        ("c_reb", 1750.0),
        ("gap_bump", 10.0),
        ("gap_reb", 10.0),
    ];
    linear_vs_nonlinear("qcm-nonlinear", &sym, "step:h=0.01,x0=0.1", 10.0);
    let sym = [
        ("cf_comp", 1750.0),
        ("cf_reb", 1750.0),
        ("cr_comp", 1750.0),
        ("cr_reb", 1750.0),
        ("gap_bump", 10.0),
        ("gap_reb", 10.0),
    ];
    linear_vs_nonlinear("fcm-nonlinear", &sym, "step:h=0.01,x0=0.1,track=left", 10.0);
    // Linear models through the nonlinear path (no elements): the same; with tyre
    // damping the road step's velocity impulse moves the state as ZOH's change of state.
    linear_vs_nonlinear("qcm", &[], "step:h=0.05,x0=0.1", 10.0);
    linear_vs_nonlinear("qcm-tyre-damping", &[], "step:h=0.05,x0=0.1", 10.0);
}

/// A road given piece by piece: `(t, middle of the piece, heights, rates)`.
type PieceRoad<'a> = dyn Fn(f64, f64, &mut [f64], &mut [f64]) + 'a;

/// The plant on a road given piece by piece (the road formula chosen by the piece's
/// middle, evaluated at the stage time), with two extra states: the input work and the
/// dissipated energy.
struct Energy<'a> {
    plant: &'a Plant,
    num: &'a sprung_derivation::Numeric,
    road: &'a PieceRoad<'a>,
    piece: (f64, f64),
    nq: usize,
}

impl Energy<'_> {
    fn inputs(&self, t: f64, u: &mut [f64], rate: &mut [f64]) {
        (self.road)(t, 0.5 * (self.piece.0 + self.piece.1), u, rate);
    }

    /// Stored energy: kinetic, linear springs (with the road), and the potential of the
    /// position-dependent corrections (stops, the unilateral tyre).
    fn stored(&self, x: &[f64], u: &[f64]) -> f64 {
        let nq = self.nq;
        let (q, v) = x.split_at(nq);
        let n = &self.num;
        let mut e = 0.0;
        for i in 0..nq {
            for j in 0..nq {
                e += 0.5 * v[i] * n.m[(i, j)] * v[j] + 0.5 * q[i] * n.k[(i, j)] * q[j];
            }
            for (j, uj) in u.iter().enumerate().take(n.f.ncols()) {
                e -= q[i] * n.f[(i, j)] * uj;
            }
        }
        for (k, el) in self.plant.elements.iter().enumerate() {
            let (c, _) = self.plant.stretch(k, x, u);
            e += match el.law {
                Law::Stop {
                    compression: true,
                    gap,
                    k,
                } => 0.5 * k * (c - gap).max(0.0).powi(2),
                Law::Stop { gap, k, .. } => 0.5 * k * (-c - gap).max(0.0).powi(2),
                Law::LiftOff { ft0, k, .. } => {
                    let p = ft0 + k * c;
                    if p < 0.0 {
                        -p * p / (2.0 * k)
                    } else {
                        0.0
                    }
                }
                _ => 0.0,
            };
        }
        e
    }
}

impl System for Energy<'_> {
    fn dim(&self) -> usize {
        self.plant.n() + 2
    }
    fn switch_count(&self) -> usize {
        self.plant.switch_count()
    }
    fn rhs(&self, t: f64, x: &[f64], side: &[bool], dx: &mut [f64]) {
        let n = self.plant.n();
        let nq = self.nq;
        let mut u = [0.0; 8];
        let mut r = [0.0; 8];
        self.inputs(t, &mut u, &mut r);
        let nu = self.num.b.ncols();
        self.plant.rhs(&x[..n], &u[..nu], side, &mut dx[..n]);
        let (q, v) = x[..n].split_at(nq);
        let num = &self.num;
        // Input power in this energy's gauge: -q^T F y' (the road moving the springs'
        // anchors), plus the road rate's work on the potential corrections.
        let mut p_in = 0.0;
        let mut p_d = 0.0;
        for i in 0..nq {
            for (j, rj) in r.iter().enumerate().take(num.f.ncols()) {
                p_in -= q[i] * num.f[(i, j)] * rj;
            }
            for j in 0..nq {
                p_d += v[i] * num.c[(i, j)] * v[j];
            }
        }
        for (k, e) in num.nl.iter().enumerate() {
            let (c, cd) = self.plant.stretch(k, &x[..n], &u[..nu]);
            let corr = e.law.correction(c, cd);
            match e.law {
                Law::Asymmetric { .. } | Law::Table { .. } => p_d += corr * cd,
                _ => {
                    let road_rate: f64 = (0..num.f.ncols()).map(|j| e.cu[j] * r[j]).sum();
                    p_in += corr * road_rate;
                }
            }
        }
        dx[n] = p_in;
        dx[n + 1] = p_d;
    }
    fn switches(&self, t: f64, x: &[f64], g: &mut [f64]) {
        let n = self.plant.n();
        let mut u = [0.0; 8];
        let mut r = [0.0; 8];
        self.inputs(t, &mut u, &mut r);
        self.plant.switches(&x[..n], &u[..self.num.b.ncols()], g);
    }
    fn begin_piece(&mut self, ta: f64, tb: f64) {
        self.piece = (ta, tb);
    }
}

struct Nothing;
impl Observer for Nothing {}

fn energy_balance(model: &str, road: &PieceRoad<'_>, breaks: &[f64]) {
    let ev = load(model, &[]);
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    let nq = ev.numeric.m.nrows();
    let mut sys = Energy {
        plant: &plant,
        num: &ev.numeric,
        road,
        piece: (0.0, 1.0),
        nq,
    };
    let n = plant.n();
    let mut x = vec![0.0; n + 2];
    let opts = ode::Options {
        rtol: 1e-11,
        atol: vec![1e-13],
        ..ode::Options::default()
    };
    let (mut u0, mut r0) = ([0.0; 8], [0.0; 8]);
    sys.piece = (0.0, breaks[0]);
    sys.inputs(0.0, &mut u0, &mut r0);
    let e0 = sys.stored(&x[..n], &u0);
    let t1 = 1.5;
    let st = ode::dopri(
        &mut sys,
        &mut x,
        0.0,
        t1,
        breaks,
        &opts,
        &mut ode::Workspace::default(),
        &mut Nothing,
    )
    .unwrap();
    let (mut u1, mut r1) = ([0.0; 8], [0.0; 8]);
    sys.piece = (*breaks.last().unwrap(), t1);
    sys.inputs(t1, &mut u1, &mut r1);
    let e1 = sys.stored(&x[..n], &u1);
    let (work, diss) = (x[n], x[n + 1]);
    let scale = diss.abs().max(work.abs());
    let residual = work - (e1 - e0) - diss;
    eprintln!(
        "{model}: E0 {e0:.6} E1 {e1:.6} work {work:.6} dissipated {diss:.6} residual {residual:.2e} ({} events)",
        st.events
    );
    assert!(st.events >= 3, "{model}: the run should switch branches");
    assert!(diss > 0.0);
    assert!(
        residual.abs() < 1e-8 * scale,
        "{model}: residual {residual} of {scale}"
    );
}

#[test]
fn energy_balance_over_lift_off_stops_and_damper_switches() {
    // Kerb drop: the road steps down at 0.01 s (its work is the jump of the potential at
    // the edge, included by evaluating E0 on the first piece and E1 after the edge).
    let drop = |t: f64, mid: f64, u: &mut [f64], r: &mut [f64]| {
        let _ = t;
        u[0] = if mid > 0.01 { -0.1 } else { 0.0 };
        r[0] = 0.0;
    };
    // Stored energy jumps at the edge with no work done (the road moves instantly), so
    // start after it: integrate from 0 with the road already down.
    energy_balance("qcm-nonlinear", &|t, _mid, u, r| drop(t, 1.0, u, r), &[0.5]);
    // The half-sine bump under all four wheels: the road does work.
    let bump = |t: f64, mid: f64, u: &mut [f64], r: &mut [f64]| {
        let (h, len) = (0.08, 0.025);
        let w = std::f64::consts::PI / len;
        for i in 0..4 {
            let t0 = if i < 2 { 0.01 } else { 0.15 };
            let on = mid > t0 && mid < t0 + len;
            u[i] = if on { h * (w * (t - t0)).sin() } else { 0.0 };
            r[i] = if on {
                h * w * (w * (t - t0)).cos()
            } else {
                0.0
            };
        }
    };
    energy_balance("fcm-nonlinear", &bump, &[0.01, 0.035, 0.15, 0.175]);
}

/// Records the states of a fixed-step run.
#[derive(Default)]
struct Points(Vec<(f64, Vec<f64>)>);
impl Observer for Points {
    fn point(&mut self, t: f64, x: &[f64]) {
        self.0.push((t, x.to_vec()));
    }
}

#[test]
fn first_lift_off_time_equals_a_bisection_on_a_fine_reference() {
    // fcm_bump_both: the front tyres leave the road at about 33 ms.
    let run = run("fcm_bump_both", NlMethod::default(), 1e-3);
    let tyre = run
        .res
        .summary
        .elements
        .iter()
        .position(|e| e.name == "tyre_fl")
        .unwrap();
    let te = run.res.summary.elements[tyre].intervals[0].0;
    // The fine reference: RK4 at 1 us with the road at the stage times (every branch read
    // at every stage), then bisection on the contact argument with one RK4 step of the
    // remaining length from the sample before.
    let (h, len) = (0.08, 0.025);
    let road = move |t: f64, mid: f64, u: &mut [f64], r: &mut [f64]| {
        let w = std::f64::consts::PI / len;
        for i in 0..4 {
            let t0 = if i < 2 { 0.01 } else { 0.15 };
            let on = mid > t0 && mid < t0 + len;
            u[i] = if on { h * (w * (t - t0)).sin() } else { 0.0 };
            r[i] = if on {
                h * w * (w * (t - t0)).cos()
            } else {
                0.0
            };
        }
    };
    let plant = &run.plant;
    let mut sys = Energy {
        plant,
        num: &run.ev.numeric,
        road: &road,
        piece: (0.0, 0.01),
        nq: 7,
    };
    let n = plant.n();
    let dt = 1e-6;
    let steps = 34_000;
    let breaks = [0.01, 0.035];
    let mut pts = Points::default();
    let mut x = vec![0.0; n + 2];
    ode::rk4(
        &mut sys,
        &mut x,
        0.0,
        dt,
        steps,
        &breaks,
        &mut ode::Workspace::default(),
        &mut pts,
    )
    .unwrap();
    let Law::LiftOff { ft0, k, d } = plant.elements[tyre].law else {
        panic!()
    };
    let arg = |sys: &Energy, t: f64, x: &[f64]| {
        let (mut u, mut r) = ([0.0; 8], [0.0; 8]);
        sys.inputs(t, &mut u, &mut r);
        let (c, cd) = plant.stretch(tyre, &x[..n], &u[..8]);
        ft0 + k * c + d * cd
    };
    sys.piece = (0.01, 0.035);
    let kb = pts
        .0
        .iter()
        .position(|(t, x)| *t > 0.02 && arg(&sys, *t, x) < 0.0)
        .unwrap();
    let (ta, xa) = pts.0[kb - 1].clone();
    let at = |sys: &mut Energy, s: f64| {
        if s == 0.0 {
            return arg(sys, ta, &xa);
        }
        let mut y = xa.clone();
        ode::rk4(
            sys,
            &mut y,
            ta,
            s,
            1,
            &breaks,
            &mut ode::Workspace::default(),
            &mut Nothing,
        )
        .unwrap();
        arg(sys, ta + s, &y)
    };
    let (mut lo, mut hi) = (0.0, dt);
    assert!(at(&mut sys, lo) > 0.0 && at(&mut sys, hi) < 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if at(&mut sys, mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let root = ta + 0.5 * (lo + hi);
    eprintln!(
        "first lift-off: located {te:.15} s, bisection {root:.15} s, {:.2e} s",
        te - root
    );
    assert!((te - root).abs() < 1e-9, "{te} vs {root}");
}

#[test]
fn rk4_matches_the_peer_rk4_figures() {
    // The peer's README: 1 ms RK4 against the reference, max over the first 3 s of the
    // positions (states) 6.0e-6 m on qcm_step, 1.3e-6 m on qcm_drop, and with the road at
    // the stage times 1.0e-5 m on fcm_bump_both (9.9e-6 m on fcm_bump_left). Our RK4 reads
    // the road at the stage times too; here compared on the 10 ms samples kept.
    let r = reference();
    for (c, figure, coords) in [
        ("qcm_step", 6.0e-6, &["xs", "xu"][..]),
        ("qcm_drop", 1.3e-6, &["xs", "xu"][..]),
        (
            "fcm_bump_both",
            1.0e-5,
            &["x", "phi", "theta", "x1", "x2", "x3", "x4"][..],
        ),
        (
            "fcm_bump_left",
            9.9e-6,
            &["x", "phi", "theta", "x1", "x2", "x3", "x4"][..],
        ),
    ] {
        let run = run(c, NlMethod::Rk4, 1e-3);
        let series = &r["cases"][c]["series"];
        let t: Vec<f64> = series["t"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let mut e: f64 = 0.0;
        for name in coords {
            let col = series[*name].as_array().unwrap();
            let ours = run.res.response.column(name).unwrap();
            for (k, tk) in t.iter().enumerate() {
                let i = (tk / 1e-3).round() as usize;
                e = e.max((ours[i] - col[k].as_f64().unwrap()).abs());
            }
        }
        eprintln!("{c}: RK4 1 ms position error {e:.2e} m (peer {figure:.1e} m)");
        // Same order as the peer's RK4 (the max over every 10th sample of theirs).
        assert!(
            e <= 1.1 * figure && e >= 0.2 * figure,
            "{c}: {e} vs {figure}"
        );
    }
}

#[test]
fn one_switching_function_equals_the_full_set() {
    let ev = load("fcm-nonlinear", &[]);
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    let mut rng = road::SplitMix64::new(3);
    let m = plant.switch_count();
    assert_eq!(m, 16);
    let mut g = vec![0.0; m];
    for _ in 0..200 {
        let x: Vec<f64> = (0..plant.n())
            .map(|_| 0.2 * (rng.next_f64() - 0.5))
            .collect();
        let u: Vec<f64> = (0..4).map(|_| 0.1 * (rng.next_f64() - 0.5)).collect();
        plant.switches(&x, &u, &mut g);
        for (i, gi) in g.iter().enumerate() {
            assert_eq!(plant.switch_one(&x, &u, i), *gi);
        }
    }
}

#[test]
fn zoh_and_foh_are_refused_for_nonlinear_models() {
    let ev = load("qcm-nonlinear", &[]);
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).unwrap();
    for m in [Method::Zoh, Method::Foh] {
        let e = nonlinear::method_of(m, &plant).unwrap_err();
        assert!(matches!(e, nonlinear::NlError::Method(..)), "{e:?}");
        assert!(e.to_string().contains("dopri"), "{e}");
    }
    assert_eq!(
        nonlinear::method_of(Method::Rk4, &plant).unwrap(),
        NlMethod::Rk4
    );
    // Bad tolerances are typed errors, not panics.
    let outs = [0usize];
    let u = |_t: f64, v: &mut [f64], r: &mut [f64]| {
        v[0] = 0.0;
        r[0] = 0.0;
    };
    for (rtol, atol) in [(0.0, 1e-9), (1e-6, -1.0), (f64::NAN, 1e-9)] {
        let e = nonlinear::simulate(
            &plant,
            &u,
            &[],
            &outs,
            1e-3,
            0.1,
            NlMethod::Dopri { rtol, atol },
        )
        .unwrap_err();
        assert!(matches!(e, nonlinear::NlError::Tolerance(..)), "{e:?}");
    }
    let e = nonlinear::simulate(&plant, &u, &[], &outs, -1.0, 0.1, NlMethod::Rk4).unwrap_err();
    assert!(matches!(e, nonlinear::NlError::Sim(_)), "{e:?}");
}

/// The load of a lift-off tyre in the air is the law's exact 0 (its terms, static load,
/// spring and damper, cancel only to rounding, a few 1e-13 N), and in contact never
/// below 0: on the kerb drop, every sample strictly inside a located interval in the air
/// is 0.0, and the load is positive just before lift-off and just after touchdown.
#[test]
fn an_airborne_tyre_carries_exactly_nothing() {
    let r = run(
        "qcm_drop",
        NlMethod::Dopri {
            rtol: 1e-9,
            atol: 1e-12,
        },
        1e-3,
    );
    let load = r
        .res
        .response
        .column("tyre_load")
        .expect("a tyre_load output");
    let tyre = r
        .res
        .summary
        .elements
        .iter()
        .find(|e| e.name == "tyre")
        .unwrap();
    assert!(!tyre.intervals.is_empty());
    let t = &r.res.response.t;
    let (mut inside, mut around) = (0, 0);
    for (k, &tk) in t.iter().enumerate() {
        let air = tyre
            .intervals
            .iter()
            .any(|&(a, b)| tk > a + 1e-9 && tk < b - 1e-9);
        assert!(load[k] >= 0.0, "t = {tk}: {}", load[k]);
        if air {
            assert_eq!(load[k], 0.0, "t = {tk}: in the air, {:e} N", load[k]);
            inside += 1;
        } else if tyre
            .intervals
            .iter()
            .any(|&(a, b)| (tk - a).abs() < 3e-3 || (tk - b).abs() < 3e-3)
        {
            around += usize::from(load[k] > 0.0);
        }
    }
    assert!(inside > 10, "{inside} samples in the air");
    assert!(around > 0);
}
