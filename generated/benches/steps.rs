//! Speed of the generated full car (`generated::fcm`), parameters given at run time.
//!
//! Every model and discretisation is built at run time from `Params` passed through
//! `black_box`, so nothing is folded at compile time (the build-time `fcm::DISCRETE` is
//! timed separately as `zoh_build_time_constants`). Each step runs behind an
//! `#[inline(never)]` function, as the peers' C steps sit in their own translation unit.
//!
//! Groups:
//! - `generated_step/*`: one ZOH step `Phi x + Gamma u` (`zoh`); one RK4 step on the
//!   model's coefficients (`rk4`); one RK4 step with the parameters re-read every step,
//!   i.e. `Model::new` + RK4 (`rk4_model_new_each_step`, the closest match of CasADi's
//!   `fcm_rk4_param(x, u, p)`); the derivative alone; `Model::new`; `discretize`; and the
//!   `f32` copies of the ZOH and RK4 steps.
//! - `generated_sim_10s/*`: the peers' simulation, 10 s at 1 kHz (10,000 steps, 0.1 m on all
//!   four wheels, from rest): the bare ZOH and RK4 loops (what the C driver times), and
//!   end to end (`Model::new`, `discretize`, and all 11 outputs of every sample stored).
//!
//! Run with `cargo bench -p generated --bench steps` (see BENCHMARKS.md).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use generated::fcm;

const DT: f64 = 1e-3;
const STEPS: usize = 10_000;
const AMP: f64 = 0.1;

#[inline(never)]
fn zoh(d: &fcm::Discrete, x: &fcm::State, u: &fcm::Input) -> fcm::State {
    d.step(x, u)
}

#[inline(never)]
fn rk4(m: &fcm::Model, x: &fcm::State, u: &fcm::Input) -> fcm::State {
    m.rk4_step(x, u, DT)
}

#[inline(never)]
fn rk4_new(p: &fcm::Params, x: &fcm::State, u: &fcm::Input) -> fcm::State {
    match fcm::Model::new(p) {
        Ok(m) => m.rk4_step(x, u, DT),
        Err(_) => *x,
    }
}

#[inline(never)]
fn zoh32(d: &fcm::f32::Discrete, x: &fcm::f32::State, u: &fcm::f32::Input) -> fcm::f32::State {
    d.step(x, u)
}

#[inline(never)]
fn rk4_32(m: &fcm::f32::Model, x: &fcm::f32::State, u: &fcm::f32::Input) -> fcm::f32::State {
    m.rk4_step(x, u, 1e-3)
}

fn model() -> fcm::Model {
    fcm::Model::new(black_box(&fcm::Params::DEFAULT)).expect("fcm")
}

fn settled(x: &fcm::State, what: &str) {
    assert!((x[0] - AMP).abs() < 1e-6, "{what} did not settle: {}", x[0]);
}

fn steps(c: &mut Criterion) {
    let m = model();
    let d = m.discretize(black_box(DT)).expect("zoh");
    let p = fcm::Params::DEFAULT;
    let u = [AMP; fcm::INPUTS];
    // Every stepped variant settles on the static deflection, heave x = 0.1 m (checked here,
    // before timing, so that a filtered run checks them too).
    let run = |f: &dyn Fn(&fcm::State) -> fcm::State| {
        let mut x = [0.0; fcm::STATES];
        for _ in 0..STEPS {
            x = f(&x);
        }
        x
    };
    settled(&run(&|x| zoh(&d, x, &u)), "zoh");
    settled(
        &run(&|x| zoh(&fcm::DISCRETE, x, &u)),
        "zoh (build-time constants)",
    );
    settled(&run(&|x| rk4(&m, x, &u)), "rk4");
    settled(&run(&|x| rk4_new(&p, x, &u)), "rk4 with Model::new");
    let mut g = c.benchmark_group("generated_step");
    let mut x = [0.0; fcm::STATES];
    g.bench_function("zoh", |b| b.iter(|| x = zoh(&d, black_box(&x), &u)));
    let mut x = [0.0; fcm::STATES];
    g.bench_function("zoh_build_time_constants", |b| {
        b.iter(|| x = zoh(&fcm::DISCRETE, black_box(&x), &u))
    });
    let mut x = [0.0; fcm::STATES];
    g.bench_function("rk4", |b| b.iter(|| x = rk4(&m, black_box(&x), &u)));
    let mut x = [0.0; fcm::STATES];
    g.bench_function("rk4_model_new_each_step", |b| {
        b.iter(|| x = rk4_new(black_box(&p), black_box(&x), &u))
    });
    let x = [0.01; fcm::STATES];
    g.bench_function("derivative", |b| {
        b.iter(|| m.derivative(black_box(&x), black_box(&u)))
    });
    g.bench_function("model_new", |b| {
        b.iter(|| fcm::Model::new(black_box(&p)).expect("fcm"))
    });
    g.bench_function("discretize", |b| {
        b.iter(|| m.discretize(black_box(DT)).expect("zoh"))
    });
    let m32 = fcm::f32::Model::new(black_box(&fcm::f32::Params::DEFAULT)).expect("fcm f32");
    let d32 = m32.discretize(black_box(1e-3)).expect("zoh f32");
    let u32 = [0.1f32; fcm::INPUTS];
    let mut x = [0.0f32; fcm::STATES];
    g.bench_function("zoh_f32", |b| {
        b.iter(|| x = zoh32(&d32, black_box(&x), &u32))
    });
    let mut x = [0.0f32; fcm::STATES];
    g.bench_function("rk4_f32", |b| {
        b.iter(|| x = rk4_32(&m32, black_box(&x), &u32))
    });
    g.finish();
}

fn sim(c: &mut Criterion) {
    let m = model();
    let d = m.discretize(black_box(DT)).expect("zoh");
    let mut g = c.benchmark_group("generated_sim_10s");
    let zoh_loop = |d: &fcm::Discrete| {
        let u = black_box([AMP; fcm::INPUTS]);
        let mut x = [0.0; fcm::STATES];
        for _ in 0..STEPS {
            x = zoh(d, &x, &u);
        }
        x
    };
    let rk4_loop = |m: &fcm::Model| {
        let u = black_box([AMP; fcm::INPUTS]);
        let mut x = [0.0; fcm::STATES];
        for _ in 0..STEPS {
            x = rk4(m, &x, &u);
        }
        x
    };
    let end_to_end = |p: &fcm::Params| {
        let m = fcm::Model::new(p).expect("fcm");
        let d = m.discretize(DT).expect("zoh");
        let u = black_box([AMP; fcm::INPUTS]);
        let mut x = [0.0; fcm::STATES];
        let mut y = Vec::with_capacity(STEPS + 1);
        y.push(m.outputs(&x, &u));
        for _ in 0..STEPS {
            x = zoh(&d, &x, &u);
            y.push(m.outputs(&x, &u));
        }
        y
    };
    // RK4 with run-time parameters and the step map precomputed once (Model::rk4_discretize):
    // the same step as `rk4_step`, one dense product per step.
    let r = m.rk4_discretize(black_box(DT)).expect("rk4 map");
    settled(&zoh_loop(&d), "zoh loop");
    settled(&zoh_loop(&r), "rk4 step-map loop");
    settled(&rk4_loop(&m), "rk4 loop");
    assert_eq!(end_to_end(&fcm::Params::DEFAULT).len(), STEPS + 1);
    g.bench_function("zoh_loop", |b| b.iter(|| zoh_loop(black_box(&d))));
    g.bench_function("rk4_loop", |b| b.iter(|| rk4_loop(black_box(&m))));
    g.bench_function("rk4_step_map_loop", |b| b.iter(|| zoh_loop(black_box(&r))));
    g.bench_function("zoh_end_to_end_all_outputs", |b| {
        b.iter(|| end_to_end(black_box(&fcm::Params::DEFAULT)))
    });
    g.finish();
}

criterion_group!(benches, steps, sim);
criterion_main!(benches);
