//! Runtime speed of the nonlinear simulation on the nonlinear full car
//! (`fcm-nonlinear.sprung`, the peer's contract parameters) over the peer's bump case
//! (`fcm_bump_both`: a half-sine bump 0.08 m x 0.5 m at 20 m/s under both front wheels at
//! 0.01 s, the rear 0.14 s later).
//!
//! Groups:
//! - `nl_sim_10s/*`: `sprung_analysis::nonlinear::simulate_road` end to end over 10 s, output every
//!   1 ms (as scipy's `t_eval` in the peer's timing): adaptive Dormand–Prince at rtol 1e-6,
//!   atol 1e-9 (the peer's loose `solve_ivp`, 0.378 s) with the 7 coordinates
//!   (`dopri_1e-6_coordinates`) and with every output and the summary's extremes
//!   (`dopri_1e-6_all_outputs`); the same integration sampled every 100 ms
//!   (`dopri_1e-6_coordinates_every_100ms`: the integration alone); at the same accuracy
//!   as that `solve_ivp` (`dopri_matched_coordinates`: rtol 1e-4, whose error against the
//!   reference is below the peer's); the default tolerance
//!   (`dopri_default_coordinates`); RK4 at 1 ms (`rk4_1ms_coordinates`).
//! - `nl_step/*`: one RK4 step of the right-hand side with the road held (what the peer's
//!   CasADi C step does, 203 ns), and one right-hand side evaluation, both on the public
//!   element-by-element `Plant::rhs` (the reference form; the integrator runs the folded
//!   kernel of the frozen branches).
//!
//! Before timing, the 1e-6 run is checked against the bundled reference
//! (`verify/data/reference_nl.json`) and its error printed.
//!
//! Run with `cargo bench -p sprung-analysis --bench nonlinear`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sprung_analysis::lti::Lti;
use sprung_analysis::nonlinear::{self, NlMethod, Plant};
use sprung_analysis::road::{self, Tracks};
use sprung_analysis::sim::{Grid, Method, RoadRun};
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};

fn model() -> sprung_derivation::Evaluated {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/fcm-nonlinear.sprung");
    sprung_derivation::evaluate_file(&p, &[]).expect("fcm-nonlinear")
}

const LOOSE: NlMethod = NlMethod::Dopri {
    rtol: 1e-6,
    atol: 1e-9,
};

/// The loosest tolerance of the scan whose error over the reference's 3 s (8.9e-8 m) is
/// below `solve_ivp`'s at rtol 1e-6 (LSODA, atol 1e-9, the peers' loose timing): the
/// comparison at the same accuracy.
const MATCHED: NlMethod = NlMethod::Dopri {
    rtol: 1e-4,
    atol: 1e-7,
};

/// The largest position error of the peers' loose `solve_ivp` (rtol 1e-6, atol 1e-9, no
/// events, restarted at the road's edges) against the reference over the first 3 s of
/// `fcm_bump_both`, m (measured on the peers' scripts, session 6: 1.09e-7; BENCHMARKS.md).
const SOLVE_IVP_ERROR: f64 = 1.09e-7;

fn run_for(duration: f64) -> RoadRun {
    RoadRun {
        grid: Grid {
            dt: 1e-3,
            duration,
            method: Method::Rk4,
        },
        speed: 20.0,
        seed: 1,
        tracks: Tracks::Identical,
    }
}

fn check_accuracy(ev: &sprung_derivation::Evaluated, lti: &Lti, plant: &Plant) {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../verify/data/reference_nl.json"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p).expect("reference")).expect("json");
    let s = &r["cases"]["fcm_bump_both"]["series"];
    let road = road::parse("halfsine:h=0.08,l=0.5,x0=0.2").expect("road");
    let coords: Vec<usize> = (0..7).collect();
    // The tolerances scanned: the error each gives, against the one of `solve_ivp` at
    // rtol 1e-6 (`SOLVE_IVP_ERROR`).
    let scan = [1e-4, 3e-4, 1e-3].map(|r| NlMethod::Dopri {
        rtol: r,
        atol: r * 1e-3,
    });
    let runs = [
        ("rtol 1e-6", LOOSE, 1e-6),
        ("default", NlMethod::default(), 1e-6),
    ]
    .into_iter()
    .chain([("matched, rtol 1e-4", MATCHED, SOLVE_IVP_ERROR)])
    .chain(scan.iter().map(|m| ("scan", *m, f64::INFINITY)));
    for (name, m, bound) in runs {
        let res = nonlinear::simulate_road(
            &ev.model,
            &ev.numeric.values,
            plant,
            &road,
            &coords,
            &run_for(3.0),
            m,
        )
        .expect("sim");
        let t = s["t"].as_array().expect("t");
        let mut e: f64 = 0.0;
        for (o, q) in lti.outputs.iter().take(7).enumerate() {
            let col = s[q.as_str()].as_array().expect(q);
            for (k, tk) in t.iter().enumerate() {
                let i = (tk.as_f64().expect("t") / 1e-3).round() as usize;
                e = e.max((res.response.y[o][i] - col[k].as_f64().expect("x")).abs());
            }
        }
        eprintln!(
            "fcm_bump_both, {name} ({m:?}): max position error {e:.2e} m over 3 s, {} steps, {} evaluations",
            res.summary.accepted_steps + res.summary.rejected_steps,
            res.summary.evaluations
        );
        assert!(e < bound, "{name}: {e}");
    }
}

fn sims(c: &mut Criterion) {
    let ev = model();
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).expect("plant");
    check_accuracy(&ev, &lti, &plant);
    let road = road::parse("halfsine:h=0.08,l=0.5,x0=0.2").expect("road");
    let coords: Vec<usize> = (0..7).collect();
    let all: Vec<usize> = (0..lti.outputs.len()).collect();
    let run = run_for(10.0);
    let sim = |outs: &[usize], m: NlMethod| {
        // The summary's sampled extremes with every output, not with the coordinates.
        let extremes = outs.len() > 7;
        nonlinear::simulate_road_with(
            &ev.model,
            &ev.numeric.values,
            &plant,
            &road,
            outs,
            &run,
            m,
            extremes,
        )
        .expect("sim")
    };
    let r = sim(&coords, LOOSE);
    eprintln!(
        "10 s at rtol 1e-6: {} accepted, {} rejected steps, {} evaluations, {} events",
        r.summary.accepted_steps, r.summary.rejected_steps, r.summary.evaluations, r.summary.events
    );
    let mut g = c.benchmark_group("nl_sim_10s");
    g.sample_size(30);
    g.bench_function("dopri_1e-6_coordinates", |b| {
        b.iter(|| sim(black_box(&coords), LOOSE))
    });
    g.bench_function("dopri_matched_coordinates", |b| {
        b.iter(|| sim(black_box(&coords), MATCHED))
    });
    g.bench_function("dopri_1e-6_all_outputs", |b| {
        b.iter(|| sim(black_box(&all), LOOSE))
    });
    // The integration alone: the same run sampled every 100 ms.
    let sparse_run = RoadRun {
        grid: Grid {
            dt: 0.1,
            ..run.grid
        },
        ..run
    };
    g.bench_function("dopri_1e-6_coordinates_every_100ms", |b| {
        b.iter(|| {
            nonlinear::simulate_road_with(
                &ev.model,
                &ev.numeric.values,
                &plant,
                &road,
                black_box(&coords),
                &sparse_run,
                LOOSE,
                false,
            )
            .expect("sim")
        })
    });
    g.bench_function("dopri_default_coordinates", |b| {
        b.iter(|| sim(black_box(&coords), NlMethod::default()))
    });
    g.bench_function("rk4_1ms_coordinates", |b| {
        b.iter(|| sim(black_box(&coords), NlMethod::Rk4))
    });
    g.finish();
}

fn steps(c: &mut Criterion) {
    let ev = model();
    let lti = Lti::from_evaluated(&ev);
    let plant = Plant::from_evaluated(&ev, &lti).expect("plant");
    let n = plant.n();
    let nu = lti.b.ncols();
    // A state in the middle of the bump: front tyres compressed, stops touching.
    let mut x = vec![0.0; n];
    x[3] = 0.05;
    x[4] = 0.05;
    x[10] = 2.0;
    x[11] = 2.0;
    let u = vec![0.07, 0.07, 0.0, 0.0];
    assert_eq!(u.len(), nu);
    let mut k = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut tmp = vec![0.0; n];
    let m = plant.switch_count();
    let mut sw = vec![0.0; m];
    let mut side = vec![false; m];
    let dt = 1e-3;
    // As the runtime RK4: every branch read at the stage (switching functions, then the
    // right-hand side on those branches).
    let mut f = |x: &[f64], out: &mut [f64]| {
        plant.switches(x, &u, &mut sw);
        for (s, g) in side.iter_mut().zip(&sw) {
            *s = *g > 0.0;
        }
        plant.rhs(x, &u, &side, out);
    };
    {
        // The fast kernel equals the plain reference.
        let mut a = vec![0.0; n];
        let mut b = vec![0.0; n];
        f(&x, &mut a);
        plant.rhs_actual(&x, &u, &mut b);
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() <= 1e-9 * q.abs().max(1.0), "{p} vs {q}");
        }
    }
    let mut g = c.benchmark_group("nl_step");
    g.bench_function("rhs", |b| b.iter(|| f(black_box(&x), &mut k[0])));
    g.bench_function("rk4_step_road_held", |b| {
        b.iter(|| {
            let [k1, k2, k3, k4] = &mut k;
            f(&x, k1);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * dt * k1[i];
            }
            f(&tmp, k2);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * dt * k2[i];
            }
            f(&tmp, k3);
            for i in 0..n {
                tmp[i] = x[i] + dt * k3[i];
            }
            f(&tmp, k4);
            for i in 0..n {
                tmp[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            black_box(&tmp);
        })
    });
    g.finish();
}

criterion_group!(benches, steps, sims);
criterion_main!(benches);
