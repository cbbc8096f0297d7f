//! A stand-alone twin of the peers' C driver (`c/driver.c` in the peer baselines), for the
//! generated full car compiled like the C (`-C opt-level=3 -C target-cpu=native`, or any
//! target CPU), without cargo. Not a cargo target (cargo discovers only `benches/*.rs`).
//!
//! Build (see BENCHMARKS.md):
//! ```text
//! cargo run -q -p sprung-cli -- codegen models/fcm.sprung > /tmp/fcm.rs
//! FCM_RS=/tmp/fcm.rs rustc --edition 2021 -C opt-level=3 -C target-cpu=native \
//!     generated/benches/native/driver.rs -o /tmp/fcm-driver
//! ```
//! Usage: `fcm-driver VARIANT [NSIM [NSTEPS]]`, VARIANT one of `zoh`, `zoh_const`, `rk4`,
//! `rk4_new` (`Model::new` from the parameters every step, as CasADi's `fcm_rk4_param`
//! takes `p` every call), `zoh32`, `rk4_32`. Like the C driver: NSIM simulations (default
//! 11) of NSTEPS steps (default 10,000) of 1 ms from rest with 0.1 m on all four wheels,
//! after 2 untimed warm-up simulations; each step is an out-of-line call; one JSON line
//! with the ns per step of each simulation and the final state. All parameter-only work
//! (`Model::new`, `discretize`) is done before timing, except in `rk4_new`.

#[allow(dead_code, unused_imports)]
mod fcm {
    include!(env!("FCM_RS"));
}

use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 1e-3;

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

/// Times `nsim` simulations (after 2 warm-ups) of `nsteps` calls of `step`.
fn run<S: Copy + Default, const N: usize>(
    nsim: usize,
    nsteps: usize,
    mut step: impl FnMut(&[S; N]) -> [S; N],
) -> (Vec<f64>, [S; N]) {
    let mut ns = Vec::with_capacity(nsim);
    let mut last = [S::default(); N];
    for r in 0..nsim + 2 {
        let mut x = [S::default(); N];
        let t0 = Instant::now();
        for _ in 0..nsteps {
            x = step(&x);
        }
        let el = t0.elapsed().as_nanos() as f64;
        if r >= 2 {
            ns.push(el / nsteps as f64);
        }
        last = black_box(x);
    }
    (ns, last)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let variant = args.get(1).map(String::as_str).unwrap_or("zoh");
    let nsim: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(11);
    let nsteps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let amp: f64 = black_box(0.1);
    let p = black_box(fcm::Params::DEFAULT);
    let m = fcm::Model::new(&p).expect("parameters");
    let d = m.discretize(black_box(DT)).expect("discretize");
    let u = black_box([amp; fcm::INPUTS]);
    let p32 = black_box(fcm::f32::Params::DEFAULT);
    let m32 = fcm::f32::Model::new(&p32).expect("parameters");
    let d32 = m32.discretize(black_box(1e-3)).expect("discretize");
    let u32 = black_box([amp as f32; fcm::INPUTS]);
    let (ns, x): (Vec<f64>, Vec<f64>) = match variant {
        "zoh" => {
            let (ns, x) = run(nsim, nsteps, |x| zoh(&d, x, &u));
            (ns, x.to_vec())
        }
        "zoh_const" => {
            let (ns, x) = run(nsim, nsteps, |x| zoh(&fcm::DISCRETE, x, &u));
            (ns, x.to_vec())
        }
        "rk4" => {
            let (ns, x) = run(nsim, nsteps, |x| rk4(&m, x, &u));
            (ns, x.to_vec())
        }
        "rk4_new" => {
            let (ns, x) = run(nsim, nsteps, |x| rk4_new(&p, x, &u));
            (ns, x.to_vec())
        }
        "zoh32" => {
            let (ns, x) = run(nsim, nsteps, |x| zoh32(&d32, x, &u32));
            (ns, x.iter().map(|&v| f64::from(v)).collect())
        }
        "rk4_32" => {
            let (ns, x) = run(nsim, nsteps, |x| rk4_32(&m32, x, &u32));
            (ns, x.iter().map(|&v| f64::from(v)).collect())
        }
        other => {
            eprintln!(
                "unknown variant `{other}`: expected zoh, zoh_const, rk4, rk4_new, zoh32, rk4_32"
            );
            std::process::exit(2);
        }
    };
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "{{\"variant\": \"{variant}\", \"ns_per_step\": [{}], \"x_final\": [{}]}}",
        list(&ns),
        list(&x)
    );
}
