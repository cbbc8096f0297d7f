//! The nonlinear simulation on the peer's contract models built by hand here (from the
//! formulas of `models_nl.py`, independent of the derivation), against the vendored
//! scipy reference (`verify/data/reference_nl.json`).

use analysis::lti::Lti;
use analysis::nonlinear::{simulate, ElementData, Law, NlMethod, Plant};
use nalgebra::DMatrix;
use serde_json::Value;

fn reference() -> Value {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../verify/data/reference_nl.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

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
    fn build(
        &self,
        outputs: &[(&str, Vec<f64>, Vec<f64>, Vec<(usize, f64)>, f64)],
    ) -> (Plant, Vec<String>) {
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
            assert!(*dd == 0.0 || r.iter().all(|v| *v == 0.0), "no road damping here");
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
    let g = |k| p(r, "qcm_nl", k);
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
                Law::Bilinear {
                    comp: g("c_comp"),
                    reb: g("c_reb"),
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
    let ms = g("ms");
    let (kt, ks) = (g("kt"), g("ks"));
    let cl = 0.5 * (g("c_comp") + g("c_reb"));
    // body_acc = (ks d + cl v)/ms + corrections (damper, stops) / ms.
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
        (
            "body_acc",
            vec![-ks / ms, ks / ms, -cl / ms, cl / ms],
            vec![0.0],
            vec![(0, 1.0 / ms), (2, 1.0 / ms), (3, 1.0 / ms)],
            0.0,
        ),
    ];
    mech.build(&outputs)
}

fn step_case(h: f64, t0: f64) -> impl Fn(f64, &mut [f64], &mut [f64]) {
    move |t: f64, v: &mut [f64], r: &mut [f64]| {
        v[0] = if t >= t0 { h } else { 0.0 };
        r[0] = 0.0;
    }
}

fn compare(r: &Value, case: &str, plant: &Plant, names: &[String], res: &analysis::sim::Response, tol: f64) -> f64 {
    let series = &r["cases"][case]["series"];
    let tref: Vec<f64> = series["t"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let _ = plant;
    let mut worst: f64 = 0.0;
    for (o, name) in names.iter().enumerate() {
        let Some(col) = series[name.as_str()].as_array() else { continue };
        let col: Vec<f64> = col.iter().map(|v| v.as_f64().unwrap()).collect();
        let peak = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut e: f64 = 0.0;
        for (k, tk) in tref.iter().enumerate() {
            let i = (tk / 1e-3).round() as usize;
            assert!((res.t[i] - tk).abs() < 1e-12);
            e = e.max((res.y[o][i] - col[k]).abs());
        }
        let rel = e / peak.max(1e-300);
        eprintln!("{case} {name}: {e:e} of peak {peak:e} ({rel:e})");
        worst = worst.max(rel);
        assert!(rel <= tol, "{case} {name}: {e} > {tol} x {peak}");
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
        eprintln!("{:?}", res.summary);
    }
}
