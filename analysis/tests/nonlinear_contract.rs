//! The nonlinear simulation on the peer's contract models built by hand here (from the
//! formulas of `models_nl.py`, independent of the derivation), against the vendored
//! scipy reference (`verify/data/reference_nl.json`).

use nalgebra::DMatrix;
use serde_json::Value;
use sprung_analysis::lti::Lti;
use sprung_analysis::nonlinear::{simulate, ElementData, Law, NlMethod, Plant};

fn reference() -> Value {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../verify/data/reference_nl.json"
    );
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// An output: name, row over the state, row over the roads, (element, weight) of the
/// corrections, constant.
type OutSpec<'a> = (&'a str, Vec<f64>, Vec<f64>, Vec<(usize, f64)>, f64);

/// A hand-built mechanical model: masses, linear springs / dampers along rows of q and
/// the roads, nonlinear elements along rows.
struct Mech {
    m: Vec<f64>,
    nr: usize,
    /// (row over q, row over roads, stiffness, damping)
    lin: Vec<(Vec<f64>, Vec<f64>, f64, f64)>,
    /// (name, row over q, row over roads, law)
    nl: Vec<(String, Vec<f64>, Vec<f64>, Law)>,
}

impl Mech {
    /// The state space (outputs: every state, then `extra` rows over (x, u)) and the
    /// elements (their rows added to `dy` of the outputs in `dy_of`).
    fn build(&self, outputs: &[OutSpec<'_>], accs: &[(&str, usize)]) -> (Plant, Vec<String>) {
        let nq = self.m.len();
        let n = 2 * nq;
        let mut k = DMatrix::<f64>::zeros(nq, nq);
        let mut c = DMatrix::<f64>::zeros(nq, nq);
        let mut f = DMatrix::<f64>::zeros(nq, self.nr);
        let mut all = self.lin.clone();
        for (_, j, r, law) in &self.nl {
            let (kl, dl) = law.linear();
            all.push((j.clone(), r.clone(), kl, dl));
        }
        for (j, r, kk, dd) in &all {
            for a in 0..nq {
                for b in 0..nq {
                    k[(a, b)] += kk * j[a] * j[b];
                    c[(a, b)] += dd * j[a] * j[b];
                }
                for b in 0..self.nr {
                    // Generalised force -J^T k (J q + r y): the road part.
                    f[(a, b)] -= kk * j[a] * r[b];
                }
            }
            assert!(
                *dd == 0.0 || r.iter().all(|v| *v == 0.0),
                "no road damping here"
            );
        }
        let mut a = DMatrix::zeros(n, n);
        let mut bm = DMatrix::zeros(n, self.nr);
        for i in 0..nq {
            a[(i, nq + i)] = 1.0;
            for jx in 0..nq {
                a[(nq + i, jx)] = -k[(i, jx)] / self.m[i];
                a[(nq + i, nq + jx)] = -c[(i, jx)] / self.m[i];
            }
            for b in 0..self.nr {
                bm[(nq + i, b)] = f[(i, b)] / self.m[i];
            }
        }
        // Accelerations: rows of A and B, and the elements' w.
        let mut outputs = outputs.to_vec();
        for &(name, i) in accs {
            let cr = (0..n).map(|j| a[(nq + i, j)]).collect();
            let dr = (0..self.nr).map(|j| bm[(nq + i, j)]).collect();
            let els = self
                .nl
                .iter()
                .enumerate()
                .map(|(e, (_, j, _, _))| (e, -j[i] / self.m[i]))
                .collect();
            outputs.push((name, cr, dr, els, 0.0));
        }
        let p = outputs.len();
        let mut cy = DMatrix::zeros(p, n);
        let mut dy = DMatrix::zeros(p, self.nr);
        for (o, (_, cr, dr, _, _)) in outputs.iter().enumerate() {
            for i in 0..n {
                cy[(o, i)] = cr[i];
            }
            for i in 0..self.nr {
                dy[(o, i)] = dr[i];
            }
        }
        let mut lti = Lti::new(a, bm, cy, dy).unwrap();
        lti.outputs = outputs.iter().map(|o| o.0.to_string()).collect();
        let els = self
            .nl
            .iter()
            .enumerate()
            .map(|(e, (name, j, r, law))| {
                let mut cx = vec![0.0; n];
                let mut cdx = vec![0.0; n];
                let mut w = vec![0.0; n];
                for i in 0..nq {
                    cx[i] = j[i];
                    cdx[nq + i] = j[i];
                    w[nq + i] = -j[i] / self.m[i];
                }
                let mut d = vec![0.0; p];
                for (o, out) in outputs.iter().enumerate() {
                    for &(ee, wgt) in &out.3 {
                        if ee == e {
                            d[o] += wgt;
                        }
                    }
                }
                ElementData {
                    name: name.clone(),
                    law: law.clone(),
                    cx,
                    cu: r.clone(),
                    cdx,
                    cdu: vec![0.0; self.nr],
                    w,
                    dy: d,
                }
            })
            .collect();
        let y0 = outputs.iter().map(|o| o.4).collect();
        let names = lti.outputs.clone();
        (Plant::new(&lti, els, y0).unwrap(), names)
    }
}

fn p(r: &Value, m: &str, k: &str) -> f64 {
    r["params"][m][k].as_f64().unwrap()
}

/// The quarter car of the contract; outputs the reference's series names.
fn qcm(r: &Value) -> (Plant, Vec<String>) {
    let g = |k: &str| p(r, "qcm_nl", k);
    let ft0 = (g("ms") + g("mu")) * g("g");
    let d = vec![-1.0, 1.0];
    let mech = Mech {
        m: vec![g("ms"), g("mu")],
        nr: 1,
        lin: vec![(d.clone(), vec![0.0], g("ks"), 0.0)],
        nl: vec![
            (
                "damper".into(),
                d.clone(),
                vec![0.0],
                Law::Asymmetric {
                    compression: g("c_comp"),
                    rebound: g("c_reb"),
                },
            ),
            (
                "tyre".into(),
                vec![0.0, -1.0],
                vec![1.0],
                Law::LiftOff {
                    ft0,
                    k: g("kt"),
                    d: g("ct"),
                },
            ),
            (
                "bump".into(),
                d.clone(),
                vec![0.0],
                Law::Stop {
                    compression: true,
                    gap: g("gap_bump"),
                    k: g("k_bump"),
                },
            ),
            (
                "rebound".into(),
                d.clone(),
                vec![0.0],
                Law::Stop {
                    compression: false,
                    gap: g("gap_reb"),
                    k: g("k_rebstop"),
                },
            ),
        ],
    };
    let kt = g("kt");
    let outputs = vec![
        ("xs", vec![1.0, 0.0, 0.0, 0.0], vec![0.0], vec![], 0.0),
        ("xu", vec![0.0, 1.0, 0.0, 0.0], vec![0.0], vec![], 0.0),
        ("vs", vec![0.0, 0.0, 1.0, 0.0], vec![0.0], vec![], 0.0),
        ("vu", vec![0.0, 0.0, 0.0, 1.0], vec![0.0], vec![], 0.0),
        ("travel", vec![1.0, -1.0, 0.0, 0.0], vec![0.0], vec![], 0.0),
        (
            "tyre_force",
            vec![0.0, -kt, 0.0, 0.0],
            vec![kt],
            vec![(1, 1.0)],
            ft0,
        ),
    ];
    mech.build(&outputs, &[("body_acc", 0)])
}

/// The full car of the contract; outputs the reference's series names.
fn fcm(r: &Value) -> (Plant, Vec<String>) {
    let g = |k: &str| p(r, "fcm_nl", k);
    let (a1, a2, b1, b2) = (g("a1"), g("a2"), g("b1"), g("b2"));
    let l = a1 + a2;
    let fs_f = g("m") * g("g") * a2 / l / 2.0;
    let fs_r = g("m") * g("g") * a1 / l / 2.0;
    let ft0 = [
        fs_f + g("mf") * g("g"),
        fs_f + g("mf") * g("g"),
        fs_r + g("mr") * g("g"),
        fs_r + g("mr") * g("g"),
    ];
    let px = [a1, a1, -a2, -a2];
    let py = [b1, -b2, b1, -b2];
    let wheels = ["FL", "FR", "RL", "RR"];
    let mut lin = Vec::new();
    let mut nl = Vec::new();
    let w = b1 + b2;
    lin.push((
        vec![0.0, 1.0, 0.0, -1.0 / w, 1.0 / w, 0.0, 0.0],
        vec![0.0; 4],
        g("kR"),
        0.0,
    ));
    for i in 0..4 {
        let front = i < 2;
        let pick = |f: &str, r: &str| if front { g(f) } else { g(r) };
        let mut d = vec![-1.0, -py[i], px[i], 0.0, 0.0, 0.0, 0.0];
        d[3 + i] = 1.0;
        lin.push((d.clone(), vec![0.0; 4], pick("kf", "kr"), 0.0));
        nl.push((
            format!("damper_{}", wheels[i]),
            d.clone(),
            vec![0.0; 4],
            Law::Asymmetric {
                compression: pick("cf_comp", "cr_comp"),
                rebound: pick("cf_reb", "cr_reb"),
            },
        ));
        let mut tj = vec![0.0; 7];
        tj[3 + i] = -1.0;
        let mut tr = vec![0.0; 4];
        tr[i] = 1.0;
        nl.push((
            format!("tyre_{}", wheels[i]),
            tj,
            tr,
            Law::LiftOff {
                ft0: ft0[i],
                k: pick("ktf", "ktr"),
                d: pick("ctf", "ctr"),
            },
        ));
        nl.push((
            format!("bump_{}", wheels[i]),
            d.clone(),
            vec![0.0; 4],
            Law::Stop {
                compression: true,
                gap: g("gap_bump"),
                k: g("k_bump"),
            },
        ));
        nl.push((
            format!("rebound_{}", wheels[i]),
            d.clone(),
            vec![0.0; 4],
            Law::Stop {
                compression: false,
                gap: g("gap_reb"),
                k: g("k_rebstop"),
            },
        ));
    }
    let mech = Mech {
        m: vec![g("m"), g("Ix"), g("Iy"), g("mf"), g("mf"), g("mr"), g("mr")],
        nr: 4,
        lin,
        nl,
    };
    let states = [
        "x", "phi", "theta", "x1", "x2", "x3", "x4", "vx", "vphi", "vtheta", "v1", "v2", "v3", "v4",
    ];
    let mut outputs = Vec::new();
    for (i, s) in states.iter().enumerate() {
        let mut c = vec![0.0; 14];
        c[i] = 1.0;
        outputs.push((*s, c, vec![0.0; 4], vec![], 0.0));
    }
    let names: Vec<String> = wheels.iter().map(|w| format!("travel_{w}")).collect();
    let tnames: Vec<String> = wheels.iter().map(|w| format!("tyre_force_{w}")).collect();
    for i in 0..4 {
        let mut c = vec![0.0; 14];
        c[0] = 1.0;
        c[1] = py[i];
        c[2] = -px[i];
        c[3 + i] = -1.0;
        outputs.push((names[i].as_str(), c, vec![0.0; 4], vec![], 0.0));
    }
    for i in 0..4 {
        let kt = if i < 2 { g("ktf") } else { g("ktr") };
        let mut c = vec![0.0; 14];
        c[3 + i] = -kt;
        let mut d = vec![0.0; 4];
        d[i] = kt;
        // The tyre is element 4 i + 1.
        outputs.push((tnames[i].as_str(), c, d, vec![(4 * i + 1, 1.0)], ft0[i]));
    }
    mech.build(
        &outputs,
        &[("body_acc", 0), ("roll_acc", 1), ("pitch_acc", 2)],
    )
}

/// The half-sine bump of the contract under the wheels that have a start time.
fn bump_case(starts: [Option<f64>; 4]) -> impl Fn(f64, &mut [f64], &mut [f64]) {
    let (h, len) = (0.08, 0.025);
    move |t: f64, v: &mut [f64], r: &mut [f64]| {
        for i in 0..4 {
            v[i] = 0.0;
            r[i] = 0.0;
            if let Some(t0) = starts[i] {
                let s = t - t0;
                if (0.0..len).contains(&s) {
                    let w = std::f64::consts::PI / len;
                    v[i] = h * (w * s).sin();
                    r[i] = h * w * (w * s).cos();
                }
            }
        }
    }
}

/// The contact and stop intervals of the summary against the reference's event times;
/// returns the largest difference, s.
fn compare_intervals(
    r: &Value,
    case: &str,
    summary: &sprung_analysis::nonlinear::Summary,
    tol: f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for el in &summary.elements {
        let (kind, wheel) = match el.name.split_once('_') {
            Some((k, w)) => (k, format!("wheel_{w}")),
            None => (el.name.as_str(), "wheel".to_string()),
        };
        let key = match kind {
            "tyre" => "liftoff",
            "bump" => "bump_stop",
            "rebound" => "rebound_stop",
            _ => continue,
        };
        let want = &r["cases"][case]["summary"][wheel.as_str()][key]["intervals_s"];
        let want: Vec<(f64, f64)> = want
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect();
        assert_eq!(
            want.len(),
            el.intervals.len(),
            "{case} {}: {want:?} vs {:?}",
            el.name,
            el.intervals
        );
        for (a, b) in want.iter().zip(&el.intervals) {
            let d = (a.0 - b.0).abs().max((a.1 - b.1).abs());
            worst = worst.max(d);
            n += 1;
        }
    }
    eprintln!("{case}: {n} intervals, largest time difference {worst:e} s");
    assert!(worst <= tol, "{case}: interval times off by {worst} s");
    worst
}

fn step_case(h: f64, t0: f64) -> impl Fn(f64, &mut [f64], &mut [f64]) {
    move |t: f64, v: &mut [f64], r: &mut [f64]| {
        v[0] = if t >= t0 { h } else { 0.0 };
        r[0] = 0.0;
    }
}

fn compare(
    r: &Value,
    case: &str,
    plant: &Plant,
    names: &[String],
    res: &sprung_analysis::sim::Response,
    tol: f64,
) -> f64 {
    let series = &r["cases"][case]["series"];
    let tref: Vec<f64> = series["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let _ = plant;
    let mut worst: f64 = 0.0;
    for (o, name) in names.iter().enumerate() {
        let Some(col) = series[name.as_str()].as_array() else {
            continue;
        };
        let col: Vec<f64> = col.iter().map(|v| v.as_f64().unwrap()).collect();
        let peak = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut e: f64 = 0.0;
        for (k, tk) in tref.iter().enumerate() {
            let i = (tk / 1e-3).round() as usize;
            assert!((res.t[i] - tk).abs() < 1e-12);
            e = e.max((res.y[o][i] - col[k]).abs());
        }
        // Roll of the symmetric case is zero up to rounding (peak 5e-19): an absolute
        // floor of 1e-12 for such signals.
        let rel = e / peak.max(1e-300);
        eprintln!("{case} {name}: {e:e} of peak {peak:e} ({rel:e})");
        if peak > 1e-9 {
            worst = worst.max(rel);
        }
        assert!(
            e <= tol * peak + 1e-12,
            "{case} {name}: {e} > {tol} x {peak}"
        );
    }
    worst
}

#[test]
fn hand_built_quarter_car_matches_the_reference() {
    let r = reference();
    let (plant, names) = qcm(&r);
    let outs: Vec<usize> = (0..names.len()).collect();
    for (case, h) in [("qcm_step", 0.1), ("qcm_drop", -0.1)] {
        let u = step_case(h, 0.01);
        let res = simulate(&plant, &u, &[0.01], &outs, 1e-3, 3.0, NlMethod::default()).unwrap();
        compare(&r, case, &plant, &names, &res.response, 1e-6);
        compare_intervals(&r, case, &res.summary, 1e-9);
    }
}

#[test]
fn hand_built_full_car_matches_the_reference() {
    let r = reference();
    let (plant, names) = fcm(&r);
    let outs: Vec<usize> = (0..names.len()).collect();
    for (case, starts) in [
        (
            "fcm_bump_both",
            [Some(0.01), Some(0.01), Some(0.15), Some(0.15)],
        ),
        ("fcm_bump_left", [Some(0.01), None, Some(0.15), None]),
    ] {
        let u = bump_case(starts);
        let breaks = [0.01, 0.035, 0.15, 0.175];
        let res = simulate(&plant, &u, &breaks, &outs, 1e-3, 3.0, NlMethod::default()).unwrap();
        compare(&r, case, &plant, &names, &res.response, 1e-6);
        compare_intervals(&r, case, &res.summary, 1e-9);
    }
}
