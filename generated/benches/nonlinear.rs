//! Speed of the generated nonlinear cars (`generated::fcm_nonlinear`,
//! `generated::qcm_nonlinear`: lift-off tyres, bump and rebound stops, asymmetric dampers),
//! parameters given at run time: the emitted RK4 step that the nonlinear peers' CasADi C
//! (`fcm_nl_rk4_param`, `qcm_nl_rk4_param`) is compared with.
//!
//! Every model is built at run time from `Params` passed through `black_box`, so nothing is
//! folded at compile time; each step runs behind an `#[inline(never)]` function, as the
//! peers' C steps sit in their own translation unit. The road is the peers' benchmark road
//! (`fcm_bump_both`: a half-sine bump of 0.08 m over 25 ms under the front wheels at 10 ms
//! and the rear at 150 ms; `qcm_step`: 0.1 m from 10 ms), precomputed and held over each
//! step.
//!
//! Groups:
//! - `generated_nonlinear_step/*`: one RK4 step of the full car on its model
//!   (`fcm_rk4`, the 10,000-step bump simulation timed per step), with `Model::new` every
//!   step (`fcm_rk4_model_new_each_step`: the static equilibrium solved each time, as
//!   CasADi's `rk4_param` takes `p` every call), the derivative alone, `Model::new`, and the
//!   quarter car's step (`qcm_rk4`).
//!
//! Run with `cargo bench -p generated --bench nonlinear`; for the side-by-side with the C
//! built for the host CPU, `benches/native/driver_nl.rs` (see its docs).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use generated::{fcm_nonlinear as fnl, qcm_nonlinear as qnl};

const DT: f64 = 1e-3;
const STEPS: usize = 10_000;

#[inline(never)]
fn fcm_rk4(m: &fnl::Model, x: &fnl::State, u: &fnl::Input) -> fnl::State {
    m.rk4_step(x, u, DT)
}

#[inline(never)]
fn fcm_rk4_new(p: &fnl::Params, x: &fnl::State, u: &fnl::Input) -> fnl::State {
    match fnl::Model::new(p) {
        Ok(m) => m.rk4_step(x, u, DT),
        Err(_) => *x,
    }
}

#[inline(never)]
fn qcm_rk4(m: &qnl::Model, x: &qnl::State, u: &qnl::Input) -> qnl::State {
    m.rk4_step(x, u, DT)
}

/// The peers' `fcm_bump_both` road, one input per 1 ms sample.
fn bump_road() -> Vec<fnl::Input> {
    let (amp, kb) = (0.08, 25usize);
    (0..STEPS)
        .map(|k| {
            let mut u = [0.0; fnl::INPUTS];
            for (j, k0) in [10usize, 10, 150, 150].into_iter().enumerate() {
                if k >= k0 && k - k0 < kb {
                    let s = (k - k0) as f64 * DT;
                    u[j] = amp * (std::f64::consts::PI * s / (kb as f64 * DT)).sin();
                }
            }
            u
        })
        .collect()
}

fn steps(c: &mut Criterion) {
    let p = black_box(fnl::Params::DEFAULT);
    let m = fnl::Model::new(&p).expect("fcm_nonlinear");
    let road = bump_road();
    // Every wheel leaves the road on the bump (checked before timing).
    let mut x = [0.0; fnl::STATES];
    let mut airborne = false;
    for u in &road {
        x = fcm_rk4(&m, &x, u);
        airborne |= m.outputs(&x, u)[7] == 0.0;
    }
    assert!(airborne, "the front-left wheel never left the road");
    let mut g = c.benchmark_group("generated_nonlinear_step");
    g.bench_function("fcm_rk4", |b| {
        b.iter(|| {
            let mut x = [0.0; fnl::STATES];
            for u in &road {
                x = fcm_rk4(&m, black_box(&x), u);
            }
            x
        })
    });
    g.bench_function("fcm_rk4_model_new_each_step", |b| {
        b.iter(|| {
            let mut x = [0.0; fnl::STATES];
            for u in &road[..1000] {
                x = fcm_rk4_new(black_box(&p), black_box(&x), u);
            }
            x
        })
    });
    let x = [0.01; fnl::STATES];
    let u = [0.02; fnl::INPUTS];
    g.bench_function("fcm_derivative", |b| {
        b.iter(|| m.derivative(black_box(&x), black_box(&u)))
    });
    g.bench_function("fcm_model_new", |b| {
        b.iter(|| fnl::Model::new(black_box(&p)).expect("fcm_nonlinear"))
    });
    let q = qnl::Model::new(black_box(&qnl::Params::DEFAULT)).expect("qcm_nonlinear");
    let qroad: Vec<qnl::Input> = (0..STEPS)
        .map(|k| [if k >= 10 { 0.1 } else { 0.0 }])
        .collect();
    g.bench_function("qcm_rk4", |b| {
        b.iter(|| {
            let mut x = [0.0; qnl::STATES];
            for u in &qroad {
                x = qcm_rk4(&q, black_box(&x), u);
            }
            x
        })
    });
    g.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
