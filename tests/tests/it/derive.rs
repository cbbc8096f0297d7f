//! `sprung derive`: the numeric matrices of the CLI's JSON against an independent
//! derivation.
//!
//! The reference here does not use the DSL or the exact algebra: the energies T, V, D of
//! each thesis model are written out by hand as plain functions of numbers (as one would
//! on paper), and their Hessians are taken by exact polarisation of the quadratic forms,
//! `H_ij = Q(e_i + e_j) - Q(e_i) - Q(e_j)`. M, C, K, F, G follow from the Hessians, A and B
//! from an LU solve. Agreement to 1e-9 (relative to each matrix's largest entry) at the
//! defaults and at random parameter sets.

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use serde_json::Value;

use crate::common::sprung_ok;

type P = BTreeMap<String, f64>;
/// `(T(qd), V(q, u), D(qd, ud))` of a model.
struct Energies {
    n: usize,
    r: usize,
    t: fn(&[f64], &P) -> f64,
    v: fn(&[f64], &[f64], &P) -> f64,
    d: fn(&[f64], &[f64], &P) -> f64,
}

fn qcm() -> Energies {
    Energies {
        n: 2,
        r: 1,
        t: |qd, p| 0.5 * p["ms"] * qd[0].powi(2) + 0.5 * p["mu"] * qd[1].powi(2),
        v: |q, u, p| 0.5 * p["ks"] * (q[0] - q[1]).powi(2) + 0.5 * p["kt"] * (q[1] - u[0]).powi(2),
        d: |qd, _ud, p| 0.5 * p["cs"] * (qd[0] - qd[1]).powi(2),
    }
}

fn bcm() -> Energies {
    Energies {
        n: 4,
        r: 2,
        t: |qd, p| {
            0.5 * (p["m"] * qd[0].powi(2) + p["Iy"] * qd[1].powi(2))
                + 0.5 * (p["m1"] * qd[2].powi(2) + p["m2"] * qd[3].powi(2))
        },
        v: |q, u, p| {
            // Front mount moves by x - a1*theta, rear by x + a2*theta (pitch lifts the rear).
            let zf = q[0] - p["a1"] * q[1];
            let zr = q[0] + p["a2"] * q[1];
            0.5 * p["k1"] * (zf - q[2]).powi(2)
                + 0.5 * p["k2"] * (zr - q[3]).powi(2)
                + 0.5 * p["kt1"] * (q[2] - u[0]).powi(2)
                + 0.5 * p["kt2"] * (q[3] - u[1]).powi(2)
        },
        d: |qd, _ud, p| {
            let zf = qd[0] - p["a1"] * qd[1];
            let zr = qd[0] + p["a2"] * qd[1];
            0.5 * p["c1"] * (zf - qd[2]).powi(2) + 0.5 * p["c2"] * (zr - qd[3]).powi(2)
        },
    }
}

fn hcm() -> Energies {
    Energies {
        n: 4,
        r: 2,
        t: |qd, p| {
            0.5 * (p["m"] * qd[0].powi(2) + p["Ix"] * qd[1].powi(2))
                + 0.5 * (p["m1"] * qd[2].powi(2) + p["m2"] * qd[3].powi(2))
        },
        v: |q, u, p| {
            // Left mount at +b1 rises with roll, right mount at -b2 falls.
            let zl = q[0] + p["b1"] * q[1];
            let zr = q[0] - p["b2"] * q[1];
            let w = p["b1"] + p["b2"];
            0.5 * p["k"] * ((zl - q[2]).powi(2) + (zr - q[3]).powi(2))
                + 0.5 * p["kt"] * ((q[2] - u[0]).powi(2) + (q[3] - u[1]).powi(2))
                + 0.5 * p["kR"] * (q[1] - (q[2] - q[3]) / w).powi(2)
        },
        d: |qd, _ud, p| {
            let zl = qd[0] + p["b1"] * qd[1];
            let zr = qd[0] - p["b2"] * qd[1];
            0.5 * p["c"] * ((zl - qd[2]).powi(2) + (zr - qd[3]).powi(2))
        },
    }
}

fn fcm() -> Energies {
    fn corners(q: &[f64], p: &P) -> [f64; 4] {
        let (x, phi, th) = (q[0], q[1], q[2]);
        [
            x + p["b1"] * phi - p["a1"] * th,
            x - p["b2"] * phi - p["a1"] * th,
            x + p["b1"] * phi + p["a2"] * th,
            x - p["b2"] * phi + p["a2"] * th,
        ]
    }
    Energies {
        n: 7,
        r: 4,
        t: |qd, p| {
            0.5 * (p["m"] * qd[0].powi(2) + p["Ix"] * qd[1].powi(2) + p["Iy"] * qd[2].powi(2))
                + 0.5 * p["mf"] * (qd[3].powi(2) + qd[4].powi(2))
                + 0.5 * p["mr"] * (qd[5].powi(2) + qd[6].powi(2))
        },
        v: |q, u, p| {
            let z = corners(q, p);
            let w = p["b1"] + p["b2"];
            let ks = [p["kf"], p["kf"], p["kr"], p["kr"]];
            let kt = [p["ktf"], p["ktf"], p["ktr"], p["ktr"]];
            let mut v = 0.5 * p["kR"] * (q[1] - (q[3] - q[4]) / w).powi(2);
            for i in 0..4 {
                v += 0.5 * ks[i] * (z[i] - q[3 + i]).powi(2)
                    + 0.5 * kt[i] * (q[3 + i] - u[i]).powi(2);
            }
            v
        },
        d: |qd, _ud, p| {
            let z = corners(qd, p);
            let cs = [p["cf"], p["cf"], p["cr"], p["cr"]];
            (0..4)
                .map(|i| 0.5 * cs[i] * (z[i] - qd[3 + i]).powi(2))
                .sum()
        },
    }
}

/// Hessian of a quadratic form in `n` variables by polarisation.
fn hessian(n: usize, q: impl Fn(&[f64]) -> f64) -> DMatrix<f64> {
    let e = |i: usize, j: Option<usize>| {
        let mut z = vec![0.0; n];
        z[i] += 1.0;
        if let Some(j) = j {
            z[j] += 1.0;
        }
        q(&z)
    };
    DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            2.0 * e(i, None)
        } else {
            e(i, Some(j)) - e(i, None) - e(j, None)
        }
    })
}

struct Reference {
    m: DMatrix<f64>,
    c: DMatrix<f64>,
    k: DMatrix<f64>,
    f: DMatrix<f64>,
    g: DMatrix<f64>,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
}

fn reference(en: &Energies, p: &P) -> Reference {
    let (n, r) = (en.n, en.r);
    let zeros_u = vec![0.0; r];
    let ht = hessian(n, |qd| (en.t)(qd, p));
    let hv = hessian(n + r, |z| (en.v)(&z[..n], &z[n..], p));
    let hd = hessian(n + r, |z| (en.d)(&z[..n], &z[n..], p));
    let _ = &zeros_u;
    let k = hv.view((0, 0), (n, n)).into_owned();
    let f = -hv.view((0, n), (n, r)).into_owned();
    let c = hd.view((0, 0), (n, n)).into_owned();
    let g = -hd.view((0, n), (n, r)).into_owned();
    let lu = ht.clone().lu();
    let mk = lu.solve(&k).expect("M invertible");
    let mc = lu.solve(&c).expect("M invertible");
    let mf = lu.solve(&f).expect("M invertible");
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, r);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -mk[(i, j)];
            a[(n + i, n + j)] = -mc[(i, j)];
        }
        for j in 0..r {
            b[(n + i, j)] = mf[(i, j)];
        }
    }
    Reference {
        m: ht,
        c,
        k,
        f,
        g,
        a,
        b,
    }
}

fn json_matrix(v: &Value, key: &str) -> DMatrix<f64> {
    let rows = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("JSON has matrix {key}"));
    let data: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        })
        .collect();
    let ncols = data.first().map_or(0, Vec::len);
    DMatrix::from_fn(data.len(), ncols, |i, j| data[i][j])
}

fn assert_close(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    assert_eq!(got.shape(), want.shape(), "{what}: shape");
    let scale = want.amax().max(1e-300);
    let err = (got - want).amax() / scale;
    assert!(
        err <= tol,
        "{what}: relative error {err:e} > {tol:e}\n got {got}\n want {want}"
    );
}

fn defaults(v: &Value) -> P {
    v["parameters"]
        .as_object()
        .expect("parameters")
        .iter()
        .map(|(k, x)| (k.clone(), x.as_f64().expect("number")))
        .collect()
}

fn check(file: &str, en: &Energies, seeds: &[u64]) {
    let base = format!("models/{file}");
    let v0: Value = serde_json::from_str(&sprung_ok(&[
        "derive",
        &base,
        "--numeric",
        "--format",
        "json",
    ]))
    .expect("json");
    let mut cases: Vec<Vec<(String, f64)>> = vec![Vec::new()];
    for &seed in seeds {
        // A small deterministic generator: every base parameter scaled by [0.5, 2).
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut set = Vec::new();
        for (k, x) in defaults(&v0) {
            if k == "w" {
                continue; // derived: b1 + b2
            }
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            set.push((k, x * (0.5 + 1.5 * u)));
        }
        cases.push(set);
    }
    for set in cases {
        let mut args = vec![
            "derive".to_string(),
            base.clone(),
            "--numeric".into(),
            "--format".into(),
            "json".into(),
        ];
        for (k, x) in &set {
            args.push("--set".into());
            args.push(format!("{k}={x:?}"));
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let v: Value = serde_json::from_str(&sprung_ok(&args)).expect("json");
        let p = defaults(&v);
        for (k, x) in &set {
            assert_eq!(p[k], *x, "--set {k} reached the parameters");
        }
        if let Some(w) = p.get("w") {
            assert!(
                (w - (p["b1"] + p["b2"])).abs() < 1e-15,
                "derived w recomputed"
            );
        }
        let r = reference(en, &p);
        let what = |m: &str| format!("{file} {m} at {set:?}");
        assert_close(&what("M"), &json_matrix(&v, "M"), &r.m, 1e-9);
        assert_close(&what("C"), &json_matrix(&v, "C"), &r.c, 1e-9);
        assert_close(&what("K"), &json_matrix(&v, "K"), &r.k, 1e-9);
        assert_close(&what("F"), &json_matrix(&v, "F"), &r.f, 1e-9);
        assert_close(&what("G"), &json_matrix(&v, "G"), &r.g, 1e-9);
        assert_close(&what("A"), &json_matrix(&v, "A"), &r.a, 1e-9);
        assert_close(&what("B"), &json_matrix(&v, "B"), &r.b, 1e-9);
    }
}

#[test]
fn quarter_car_matches_independent_derivation() {
    check("qcm.sprung", &qcm(), &[1, 2, 3, 4, 5]);
}

#[test]
fn bicycle_car_matches_independent_derivation() {
    check("bcm.sprung", &bcm(), &[6, 7, 8, 9, 10]);
}

#[test]
fn half_car_matches_independent_derivation() {
    check("hcm.sprung", &hcm(), &[11, 12, 13, 14, 15]);
}

#[test]
fn full_car_matches_independent_derivation() {
    check("fcm.sprung", &fcm(), &[16, 17, 18, 19, 20]);
}

#[test]
fn json_has_the_contract_keys_and_exact_symbols() {
    let v: Value = serde_json::from_str(&sprung_ok(&[
        "derive",
        "models/fcm.sprung",
        "--format",
        "json",
    ]))
    .expect("json");
    assert_eq!(v["model"], "fcm");
    let coords: Vec<&str> = v["coordinates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(coords, ["x", "phi", "theta", "x1", "x2", "x3", "x4"]);
    let inputs: Vec<&str> = v["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(inputs, ["y1", "y2", "y3", "y4"]);
    for key in ["parameters", "M", "C", "K", "F", "G", "A", "B"] {
        assert!(v.get(key).is_some(), "key {key}");
    }
    // Exact entries, never floats.
    assert_eq!(v["K"][3][3], "kf + ktf + kR/w^2");
    assert_eq!(v["K"][3][4], "-kR/w^2");
    assert_eq!(v["K"][1][3], "-b1*kf - kR/w");
    assert_eq!(v["K"][0][2], "-2*a1*kf + 2*a2*kr");
    assert_eq!(v["A"][10][3], "-kf/mf - ktf/mf - kR/(mf*w^2)");
    assert_eq!(v["B"][10][0], "ktf/mf");
    assert_eq!(v["M"][1][1], "Ix");
    for row in v["K"].as_array().unwrap() {
        for e in row.as_array().unwrap() {
            let s = e.as_str().unwrap();
            assert!(!s.contains('.'), "no float in an exact entry: {s}");
        }
    }
}

#[test]
fn tyre_damping_gives_a_velocity_input() {
    let v: Value = serde_json::from_str(&sprung_ok(&[
        "derive",
        "models/qcm-tyre-damping.sprung",
        "--numeric",
        "--format",
        "json",
    ]))
    .expect("json");
    let si: Vec<&str> = v["state_inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(si, ["y", "y'"]);
    assert_eq!(json_matrix(&v, "G")[(1, 0)], 300.0);
    assert_eq!(json_matrix(&v, "B")[(3, 1)], 300.0 / 50.0);
    // The tyre force output feeds through both the road displacement and velocity.
    let dy = json_matrix(&v, "Dy");
    assert_eq!(dy[(3, 0)], 150000.0);
    assert_eq!(dy[(3, 1)], 300.0);
}

#[test]
fn actuator_enters_b_and_acceleration_feeds_through() {
    let v: Value = serde_json::from_str(&sprung_ok(&[
        "derive",
        "models/qcm-active.sprung",
        "--numeric",
        "--format",
        "json",
    ]))
    .expect("json");
    let b = json_matrix(&v, "B");
    // A force pushing body and wheel apart: +1/ms on the body, -1/mu on the wheel.
    assert_eq!(b[(2, 1)], 1.0 / 500.0);
    assert_eq!(b[(3, 1)], -1.0 / 50.0);
    let dy = json_matrix(&v, "Dy");
    assert_eq!(
        dy[(0, 1)],
        1.0 / 500.0,
        "body acceleration feeds through the actuator force"
    );
}

#[test]
fn text_latex_and_markdown_are_readable() {
    let t = sprung_ok(&["derive", "models/qcm.sprung"]);
    assert!(t.contains("K (stiffness matrix) ="), "{t}");
    assert!(t.contains("ks + kt"), "{t}");
    assert!(t.contains("V = "), "{t}");
    let l = sprung_ok(&["derive", "models/fcm.sprung", "--format", "latex"]);
    assert!(l.contains("\\frac{k_{R}}{w^{2}}"), "{l}");
    assert!(l.contains("\\begin{bmatrix}"));
    // The energies come first, as equations: the quarter car's, term by term.
    let q = sprung_ok(&["derive", "models/qcm.sprung", "--format", "tex"]);
    assert!(
        q.contains(
            "  T &= \\frac{m_{s}}{2} \\dot{x}_{s}^{2} + \\frac{\\mu}{2} \\dot{x}_{u}^{2} \\\\\n"
        ),
        "{q}"
    );
    assert!(q.contains("  D &= \\frac{c_{s}}{2} \\dot{x}_{s}^{2} - c_{s} \\dot{x}_{s} \\dot{x}_{u} + \\frac{c_{s}}{2} \\dot{x}_{u}^{2}\n"), "{q}");
    // A subscript of several letters is a label, set upright; one letter stays italic.
    let n = sprung_ok(&["derive", "models/qcm-nonlinear.sprung", "--format", "latex"]);
    assert!(
        n.contains("c_{\\mathrm{comp}}") && n.contains("k_{s}"),
        "{n}"
    );
    assert!(!n.contains("c_{comp}"), "{n}");
    // The nonlinear laws as equations, written from the laws' own data (base piece,
    // switching functions, slope jumps): the tyre's hinge form with its static load F_0.
    assert!(
        n.contains("  c_{\\mathrm{tyre}} &= -x_{u} + y \\\\\n  F_{\\mathrm{tyre}} &= k_{t} c_{\\mathrm{tyre}} + \\max\\left(0,\\ -F_{0} - k_{t} c_{\\mathrm{tyre}}\\right)\n"),
        "{n}"
    );
    assert!(
        n.contains("F_{\\mathrm{shock}} &= c_{\\mathrm{reb}} \\dot{c}_{\\mathrm{shock}} + \\left(c_{\\mathrm{comp}} - c_{\\mathrm{reb}}\\right) \\max\\left(0,\\ \\dot{c}_{\\mathrm{shock}}\\right)"),
        "{n}"
    );
    let m = sprung_ok(&[
        "derive",
        "models/bcm.sprung",
        "--format",
        "markdown",
        "--numeric",
    ]);
    assert!(m.contains("## K: stiffness matrix"), "{m}");
    assert!(m.contains("| `theta` |"), "{m}");
}

#[test]
fn derivation_is_deterministic() {
    let a = sprung_ok(&["derive", "models/fcm.sprung", "--format", "json"]);
    let b = sprung_ok(&["derive", "models/fcm.sprung", "--format", "json"]);
    assert_eq!(a, b);
}

#[test]
fn set_rejects_derived_and_unknown_parameters() {
    let out = crate::common::sprung(&["derive", "models/fcm.sprung", "--numeric", "--set", "w=2"]);
    assert_eq!(out.code, 1);
    assert!(out.stdout.is_empty());
    assert!(out.stderr.contains("`w` is derived"), "{}", out.stderr);
    let out =
        crate::common::sprung(&["derive", "models/fcm.sprung", "--numeric", "--set", "kff=2"]);
    assert_eq!(out.code, 1);
    assert!(out.stderr.contains("did you mean `kf`?"), "{}", out.stderr);
}

fn sorted_eigenvalues(a: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let mut ev: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .map(|z| (z.re, z.im))
        .collect();
    ev.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    ev
}

#[test]
fn an_offset_centre_of_gravity_couples_the_mass_matrix_and_keeps_the_physics() {
    let front = "models/bcm-front-reference.sprung";
    let v: Value =
        serde_json::from_str(&sprung_ok(&["derive", front, "--format", "json"])).expect("json");
    assert_eq!(
        v["M"][0][1], "m*a1",
        "heave-pitch coupling from the CG offset"
    );
    assert_eq!(v["M"][1][1], "m*a1^2 + Iy", "parallel-axis theorem");
    assert!(v.get("A").is_none(), "no exact A when M is not diagonal");
    let text = sprung_ok(&["derive", front]);
    assert!(text.contains("the mass matrix is not diagonal"), "{text}");
    for set in [
        vec![],
        vec!["--set", "a1=0.9", "--set", "Iy=1300", "--set", "k2=30000"],
    ] {
        let mut a = vec!["derive", front, "--numeric", "--format", "json"];
        a.extend(&set);
        let vf: Value = serde_json::from_str(&sprung_ok(&a)).expect("json");
        let mut b = vec![
            "derive",
            "models/bcm.sprung",
            "--numeric",
            "--format",
            "json",
        ];
        b.extend(&set);
        let vc: Value = serde_json::from_str(&sprung_ok(&b)).expect("json");
        // The numeric A comes from a solve with the full M: M A_lower = [-K, -C].
        let (m, k, c, af) = (
            json_matrix(&vf, "M"),
            json_matrix(&vf, "K"),
            json_matrix(&vf, "C"),
            json_matrix(&vf, "A"),
        );
        let n = m.nrows();
        let lower = af.view((n, 0), (n, 2 * n)).into_owned();
        let mut want = DMatrix::zeros(n, 2 * n);
        want.view_mut((0, 0), (n, n)).copy_from(&(-&k));
        want.view_mut((0, n), (n, n)).copy_from(&(-&c));
        assert_close("M A_lower", &(&m * lower), &want, 1e-12);
        // Same vehicle, other coordinates: the same poles.
        let ef = sorted_eigenvalues(&af);
        let ec = sorted_eigenvalues(&json_matrix(&vc, "A"));
        for (x, y) in ef.iter().zip(&ec) {
            let scale = (y.0 * y.0 + y.1 * y.1).sqrt();
            assert!(
                ((x.0 - y.0).powi(2) + (x.1 - y.1).powi(2)).sqrt() <= 1e-9 * scale,
                "{ef:?} vs {ec:?}"
            );
        }
    }
}

/// Numeric JSON prints the exact values where the exact derivation has them (a diagonal
/// mass matrix), never `-0`: the full car's front-left wheel acceleration on the pitch,
/// `kf a1 / mf = 20000 * 1.2 / 50 = 480`, is `-480`, not `-479.99999999999994`.
#[test]
fn numeric_json_prints_exact_values() {
    let out = sprung_ok(&[
        "derive",
        "models/fcm.sprung",
        "--numeric",
        "--format",
        "json",
    ]);
    assert!(!out.contains("-0.0"), "a negative zero is printed");
    let v: Value = serde_json::from_str(&out).unwrap();
    let states: Vec<&str> = v["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    let row = states.iter().position(|s| *s == "x1'").unwrap();
    let col = states.iter().position(|s| *s == "theta").unwrap();
    assert_eq!(v["A"][row][col].as_f64(), Some(-480.0));
    assert_eq!(
        v["K"][3][3].as_f64(),
        Some(20000.0 + 200000.0 + 10000.0 / 2.25)
    );
}

/// The text header prints the model doc's whole first sentence, not its first line.
#[test]
fn derive_header_prints_the_first_sentence() {
    let out = sprung_ok(&["derive", "models/fcm.sprung"]);
    let second = out.lines().nth(1).unwrap();
    assert!(
        second.starts_with("Full car, 7 DOF (thesis section 3.3, eq. 3.32-3.44)"),
        "{second}"
    );
    assert!(second.ends_with("(better model, eq. 3.41)."), "{second}");
}
