//! The nonlinear models against the contract of the nonlinear peers, written out here
//! by hand from its formulas (quarter car and 7-DOF full car: asymmetric dampers, bump
//! and rebound stops, tyre lift-off), independently of the derivation:
//!
//! - the right-hand side and the outputs of the derived models equal the contract's at
//!   random states that put every element in every regime (stops open and engaged,
//!   wheels on the road and in the air, dampers in compression and rebound);
//! - the static loads come from the linear model's equilibrium under gravity and equal
//!   the contract's closed forms;
//! - with the stops and the lift-off out of play and a symmetric damper, the nonlinear
//!   right-hand side is the linear model's `A x + B u` exactly (the linearisation);
//! - a table damper with a kink at the origin is linearised at the mean slope, and its
//!   force is the table's interpolation.

use std::path::PathBuf;

use sprung_derivation::numeric::Law;
use sprung_derivation::Evaluated;
use verify::Rng;

fn model(name: &str, set: &[(&str, f64)]) -> Evaluated {
    let path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models")).join(name);
    let set: Vec<(String, f64)> = set.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    sprung_derivation::evaluate_file(&path, &set).unwrap()
}

fn damper(v: f64, comp: f64, reb: f64) -> f64 {
    if v > 0.0 {
        comp * v
    } else {
        reb * v
    }
}

/// Suspension force on the body (up positive) at compression `d` and rate `v`.
fn susp(d: f64, v: f64, k: f64, comp: f64, reb: f64, stops: (f64, f64, f64, f64)) -> f64 {
    let (gap_bump, k_bump, gap_reb, k_reb) = stops;
    k * d + damper(v, comp, reb) + k_bump * (d - gap_bump).max(0.0)
        - k_reb * (-d - gap_reb).max(0.0)
}

struct Qcm {
    ms: f64,
    mu: f64,
    ks: f64,
    c_comp: f64,
    c_reb: f64,
    kt: f64,
    stops: (f64, f64, f64, f64),
    g: f64,
}

impl Qcm {
    const CONTRACT: Qcm = Qcm {
        ms: 500.0,
        mu: 50.0,
        ks: 21000.0,
        c_comp: 1000.0,
        c_reb: 2500.0,
        kt: 150000.0,
        stops: (0.06, 200000.0, 0.08, 100000.0),
        g: 9.81,
    };

    /// `x = [xs, xu, xs', xu']`, `y` the road; returns `(x', [xs'', travel, Ft])`.
    fn rhs(&self, x: &[f64], y: f64) -> ([f64; 4], [f64; 3]) {
        let d = x[1] - x[0];
        let v = x[3] - x[2];
        let fs = susp(d, v, self.ks, self.c_comp, self.c_reb, self.stops);
        let ft0 = (self.ms + self.mu) * self.g;
        let ft = (ft0 + self.kt * (y - x[1])).max(0.0);
        let a_s = fs / self.ms;
        let a_u = (-fs + ft - ft0) / self.mu;
        ([x[2], x[3], a_s, a_u], [a_s, x[0] - x[1], ft])
    }
}

#[test]
fn quarter_car_right_hand_side_and_outputs_equal_the_contract_in_every_regime() {
    let ev = model("qcm-nonlinear.sprung", &[]);
    let n = &ev.numeric;
    let c = Qcm::CONTRACT;
    assert_eq!(n.nl.len(), 4, "shock, bump, rebound, tyre");
    let out = |name: &str| {
        ev.derivation
            .outputs
            .iter()
            .position(|o| o == name)
            .unwrap()
    };
    let (acc, travel, load) = (out("body_acc"), out("travel"), out("tyre_load"));
    let mut rng = Rng::new(7);
    let mut regimes = [0usize; 5]; // bump, rebound, airborne, compression, rebound rate
    for _ in 0..4000 {
        let x = [
            rng.range(-0.15, 0.15),
            rng.range(-0.15, 0.15),
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
        ];
        let y = rng.range(-0.12, 0.12);
        let d = x[1] - x[0];
        regimes[0] += usize::from(d > 0.06);
        regimes[1] += usize::from(-d > 0.08);
        regimes[2] += usize::from((c.ms + c.mu) * c.g + c.kt * (y - x[1]) < 0.0);
        regimes[3] += usize::from(x[3] > x[2]);
        regimes[4] += usize::from(x[3] < x[2]);
        let (want, want_y) = c.rhs(&x, y);
        let mut got = [0.0; 4];
        n.rhs(&x, &[y], &mut got);
        for i in 0..4 {
            let scale = want[i].abs().max(1.0);
            assert!(
                (got[i] - want[i]).abs() <= 1e-12 * scale,
                "x' [{i}] at {x:?}, y {y}: {} vs {}",
                got[i],
                want[i]
            );
        }
        let mut y_out = vec![0.0; n.cy.nrows()];
        n.outputs_at(&x, &[y], &mut y_out);
        for (o, w) in [(acc, want_y[0]), (travel, want_y[1]), (load, want_y[2])] {
            assert!(
                (y_out[o] - w).abs() <= 1e-9 * w.abs().max(1.0),
                "output {o} at {x:?}: {} vs {w}",
                y_out[o]
            );
        }
        // Never negative: in the air the static load and the deviation cancel to
        // rounding, and the load of a lift-off tyre is clamped at zero.
        assert!(y_out[load] >= 0.0, "a contact force is never negative");
    }
    assert!(
        regimes.iter().all(|&r| r > 200),
        "every regime is visited: {regimes:?}"
    );
}

struct Fcm {
    m: f64,
    ix: f64,
    iy: f64,
    a1: f64,
    a2: f64,
    b1: f64,
    b2: f64,
    mf: f64,
    mr: f64,
    kf: f64,
    kr: f64,
    comp: f64,
    reb: f64,
    kt: f64,
    kr_bar: f64,
    stops: (f64, f64, f64, f64),
    g: f64,
}

impl Fcm {
    const CONTRACT: Fcm = Fcm {
        m: 1500.0,
        ix: 460.0,
        iy: 2160.0,
        a1: 1.2,
        a2: 1.6,
        b1: 0.75,
        b2: 0.75,
        mf: 50.0,
        mr: 50.0,
        kf: 20000.0,
        kr: 22000.0,
        comp: 1000.0,
        reb: 2500.0,
        kt: 200000.0,
        kr_bar: 10000.0,
        stops: (0.06, 200000.0, 0.08, 100000.0),
        g: 9.81,
    };

    fn static_loads(&self) -> (f64, f64) {
        let l = self.a1 + self.a2;
        let fs_f = self.m * self.g * self.a2 / l / 2.0;
        let fs_r = self.m * self.g * self.a1 / l / 2.0;
        (fs_f + self.mf * self.g, fs_r + self.mr * self.g)
    }

    /// `x = [q; q']` with `q = [x, phi, theta, x1..x4]`, `y` the four roads; returns
    /// `x'` and the tyre forces.
    fn rhs(&self, s: &[f64], y: &[f64]) -> ([f64; 14], [f64; 4]) {
        let (q, qd) = (&s[..7], &s[7..]);
        let px = [self.a1, self.a1, -self.a2, -self.a2];
        let py = [self.b1, -self.b2, self.b1, -self.b2];
        let (ft0_f, ft0_r) = self.static_loads();
        let mut f = [0.0; 4];
        let mut ft = [0.0; 4];
        for i in 0..4 {
            let z = q[0] + py[i] * q[1] - px[i] * q[2];
            let zd = qd[0] + py[i] * qd[1] - px[i] * qd[2];
            let (k, ft0) = if i < 2 {
                (self.kf, ft0_f)
            } else {
                (self.kr, ft0_r)
            };
            f[i] = susp(
                q[3 + i] - z,
                qd[3 + i] - zd,
                k,
                self.comp,
                self.reb,
                self.stops,
            );
            ft[i] = (ft0 + self.kt * (y[i] - q[3 + i])).max(0.0) - ft0;
        }
        let w = self.b1 + self.b2;
        let e = q[1] - (q[3] - q[4]) / w;
        let mut out = [0.0; 14];
        out[..7].copy_from_slice(qd);
        out[7] = f.iter().sum::<f64>() / self.m;
        out[8] = ((0..4).map(|i| py[i] * f[i]).sum::<f64>() - self.kr_bar * e) / self.ix;
        out[9] = -(0..4).map(|i| px[i] * f[i]).sum::<f64>() / self.iy;
        out[10] = (-f[0] + ft[0] + self.kr_bar * e / w) / self.mf;
        out[11] = (-f[1] + ft[1] - self.kr_bar * e / w) / self.mf;
        out[12] = (-f[2] + ft[2]) / self.mr;
        out[13] = (-f[3] + ft[3]) / self.mr;
        let loads = [ft[0] + ft0_f, ft[1] + ft0_f, ft[2] + ft0_r, ft[3] + ft0_r];
        (out, loads)
    }
}

#[test]
fn full_car_right_hand_side_and_tyre_loads_equal_the_contract() {
    let ev = model("fcm-nonlinear.sprung", &[]);
    let n = &ev.numeric;
    let c = Fcm::CONTRACT;
    let loads: Vec<usize> = ["fl", "fr", "rl", "rr"]
        .iter()
        .map(|w| {
            let name = format!("tyre_load_{w}");
            ev.derivation
                .outputs
                .iter()
                .position(|o| *o == name)
                .unwrap()
        })
        .collect();
    let mut rng = Rng::new(11);
    let mut airborne = 0;
    let mut engaged = 0;
    for _ in 0..3000 {
        let s: Vec<f64> = (0..14)
            .map(|i| {
                if i < 7 {
                    rng.range(-0.1, 0.1)
                } else {
                    rng.range(-1.5, 1.5)
                }
            })
            .collect();
        let y: Vec<f64> = (0..4).map(|_| rng.range(-0.05, 0.05)).collect();
        let (want, want_loads) = c.rhs(&s, &y);
        airborne += want_loads.iter().filter(|&&l| l == 0.0).count();
        let mut got = [0.0; 14];
        n.rhs(&s, &y, &mut got);
        for i in 0..14 {
            let scale = want[i].abs().max(1.0);
            assert!(
                (got[i] - want[i]).abs() <= 1e-11 * scale,
                "x'[{i}]: {} vs {}",
                got[i],
                want[i]
            );
        }
        let mut yo = vec![0.0; n.cy.nrows()];
        n.outputs_at(&s, &y, &mut yo);
        for (k, &o) in loads.iter().enumerate() {
            assert!((yo[o] - want_loads[k]).abs() <= 1e-8 * want_loads[k].max(1.0));
        }
        let stops = ev
            .numeric
            .nl
            .iter()
            .filter(|e| matches!(e.law, Law::Stop { .. }));
        engaged += stops.filter(|e| e.correction_at(&s, &y) != 0.0).count();
    }
    assert!(airborne > 500 && engaged > 500, "{airborne} {engaged}");
}

#[test]
fn static_loads_come_from_the_linear_equilibrium_under_gravity() {
    let (f, r) = Fcm::CONTRACT.static_loads();
    let ev = model("fcm-nonlinear.sprung", &[]);
    let ft0: Vec<f64> = ev
        .numeric
        .nl
        .iter()
        .filter_map(|e| match e.law {
            Law::LiftOff { ft0, .. } => Some(ft0),
            _ => None,
        })
        .collect();
    assert_eq!(ft0.len(), 4);
    for (got, want) in ft0.iter().zip([f, f, r, r]) {
        assert!((got - want).abs() <= 1e-9 * want, "{got} vs {want}");
    }
    // 4694.79 N front and 3643.71 N rear, as the contract states.
    assert!((f - 4694.79).abs() < 0.01 && (r - 3643.71).abs() < 0.01);
    // A heavier body loads every tyre more, by exactly its weight split over the axles.
    let heavy = model("fcm-nonlinear.sprung", &[("m", 1800.0)]);
    let Law::LiftOff { ft0: front, .. } = heavy.numeric.nl[12].law else {
        panic!("the first tyre is the 13th nonlinear element");
    };
    assert!((front - (f + 300.0 * 9.81 * 1.6 / 2.8 / 2.0)).abs() < 1e-8);
    let q = Qcm::CONTRACT;
    let qcm = model("qcm-nonlinear.sprung", &[]);
    let Some(Law::LiftOff { ft0, .. }) = qcm.numeric.nl.last().map(|e| &e.law) else {
        panic!("the tyre is the last nonlinear element");
    };
    assert!((ft0 - (q.ms + q.mu) * q.g).abs() < 1e-9);
}

#[test]
fn linear_limit_is_the_linear_state_space() {
    // Symmetric dampers, stops out of reach: inside the contact region the nonlinear
    // right-hand side is exactly A x + B u of the linearisation, and that A equals the
    // linear full car's with the same coefficients.
    let set = [
        ("cf_comp", 1500.0),
        ("cf_reb", 1500.0),
        ("cr_comp", 1500.0),
        ("cr_reb", 1500.0),
        ("gap_bump", 10.0),
        ("gap_reb", 10.0),
    ];
    let ev = model("fcm-nonlinear.sprung", &set);
    let lin = model("fcm.sprung", &[]);
    let n = &ev.numeric;
    assert!(verify::rel_dist(&n.a, &lin.numeric.a) < 1e-15);
    assert!(verify::rel_dist(&n.b, &lin.numeric.b) < 1e-15);
    let mut rng = Rng::new(3);
    for _ in 0..500 {
        // Small enough that no tyre leaves the road (200 kN/m * 0.016 m < 3644 N).
        let s: Vec<f64> = (0..14).map(|_| rng.range(-0.008, 0.008)).collect();
        let y: Vec<f64> = (0..4).map(|_| rng.range(-0.008, 0.008)).collect();
        let mut got = [0.0; 14];
        n.rhs(&s, &y, &mut got);
        let x = nalgebra::DVector::from_column_slice(&s);
        let u = nalgebra::DVector::from_column_slice(&y);
        let want = &lin.numeric.a * x + &lin.numeric.b * u;
        for i in 0..14 {
            assert!(
                (got[i] - want[i]).abs() <= 1e-12 * want[i].abs().max(1.0),
                "x'[{i}]: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
}

#[test]
fn table_damper_interpolates_and_is_linearised_at_the_mean_slope_at_the_origin() {
    let src = "param m: kg = 100; param k: N/m = 1000; mass x = m; road y;\n\
               spring s: x -- y = k;\n\
               damper d: x -- y = table [(-1, -3000), (-0.1, -600), (0, 0), (0.2, 200), (1, 600)];\n\
               output f = force(d);";
    let ev = sprung_derivation::evaluate_source(src, "table.sprung", &[]).unwrap();
    let n = &ev.numeric;
    // Slopes 6000 (rebound side) and 1000 (compression side) meet at 0: mean 3500.
    assert!((n.c[(0, 0)] - 3500.0).abs() < 1e-12);
    let e = &n.nl[0];
    for (v, want) in [
        (0.1, 100.0),
        (0.6, 400.0),
        (2.0, 1100.0),
        (-0.05, -300.0),
        (-0.55, -1800.0),
        (-2.0, -3000.0 - 2400.0 / 0.9),
    ] {
        assert!((e.law.force(0.0, v) - want).abs() < 1e-9, "F({v})");
        // The state is x' = -v (compression rate of `x -- y` is -x' + y').
        let x = [0.0, -v];
        let mut yo = [0.0];
        n.outputs_at(&x, &[0.0], &mut yo);
        assert!((yo[0] - want).abs() < 1e-9, "output at {v}: {}", yo[0]);
    }
}

#[test]
fn physically_invalid_nonlinear_values_are_refused_before_any_number() {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"));
    let path = if dir.join("qcm-nonlinear.sprung").exists() {
        dir.join("qcm-nonlinear.sprung")
    } else {
        dir.join("next/qcm-nonlinear.sprung")
    };
    for (name, value, says) in [
        (
            "gap_bump",
            -0.01,
            "gap `gap_bump` = -0.01: expected a finite value of zero or more",
        ),
        (
            "k_rebstop",
            -5.0,
            "stiffness `k_rebstop` = -5: expected a finite value of zero or more",
        ),
        (
            "g",
            0.0,
            "gravity `g` = 0: expected a positive acceleration",
        ),
    ] {
        let err = sprung_derivation::evaluate_file(&path, &[(name.to_string(), value)])
            .err()
            .unwrap_or_else(|| panic!("{name} = {value} accepted"));
        let text = err.to_string();
        assert!(text.contains(says), "{name}: {text}");
    }
}
