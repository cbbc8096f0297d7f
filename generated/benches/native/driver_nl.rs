//! A stand-alone twin of the nonlinear peers' C driver (`nonlinear/c/driver_nl.c` in the
//! peer baselines) for the generated nonlinear quarter and full cars, compiled like the C
//! (`-C opt-level=3 -C target-cpu=native`), without cargo. Not a cargo target (cargo
//! discovers only `benches/*.rs`).
//!
//! Build (see BENCHMARKS.md):
//! ```text
//! cargo run -q -p sprung-cli -- codegen models/fcm-nonlinear.sprung > /tmp/fcm_nl.rs
//! cargo run -q -p sprung-cli -- codegen models/qcm-nonlinear.sprung > /tmp/qcm_nl.rs
//! FCM_NL_RS=/tmp/fcm_nl.rs QCM_NL_RS=/tmp/qcm_nl.rs rustc --edition 2021 -C opt-level=3 \
//!     -C target-cpu=native generated/benches/native/driver_nl.rs -o /tmp/nl-driver
//! ```
//! Usage: `nl-driver VARIANT [NSIM [NSTEPS [CASE]]]`, VARIANT one of `fcm_rk4` (the model
//! built once from parameters read at run time, then `rk4_step`), `fcm_rk4_new`
//! (`Model::new` from the parameters every step, as CasADi's `fcm_nl_rk4_param` takes `p`
//! every call and recomputes the static loads), `qcm_rk4`, `qcm_rk4_new`. CASE 0 is the
//! model's benchmark road (`fcm_bump_both`: a half-sine bump of 0.08 m over 25 samples
//! under the front wheels at sample 10, the rear at sample 150; `qcm_step`: 0.1 m from
//! sample 10), 1 the other (`fcm_bump_left`, `qcm_drop`). Like the C driver: the road is
//! computed before timing and held over each step, NSIM simulations (default 11) of NSTEPS
//! steps (default 10,000) of 1 ms from rest after 2 untimed warm-up simulations, each step
//! an out-of-line call; one JSON line with the ns per step of each simulation and the final
//! state (to compare with the C's).

#[allow(dead_code, unused_imports)]
mod fcm_nl {
    include!(env!("FCM_NL_RS"));
}
#[allow(dead_code, unused_imports)]
mod qcm_nl {
    include!(env!("QCM_NL_RS"));
}

use std::hint::black_box;
use std::time::Instant;

const DT: f64 = 1e-3;

#[inline(never)]
fn fcm_rk4(m: &fcm_nl::Model, x: &fcm_nl::State, u: &fcm_nl::Input) -> fcm_nl::State {
    m.rk4_step(x, u, DT)
}

#[inline(never)]
fn fcm_rk4_new(p: &fcm_nl::Params, x: &fcm_nl::State, u: &fcm_nl::Input) -> fcm_nl::State {
    match fcm_nl::Model::new(p) {
        Ok(m) => m.rk4_step(x, u, DT),
        Err(_) => *x,
    }
}

#[inline(never)]
fn qcm_rk4(m: &qcm_nl::Model, x: &qcm_nl::State, u: &qcm_nl::Input) -> qcm_nl::State {
    m.rk4_step(x, u, DT)
}

#[inline(never)]
fn qcm_rk4_new(p: &qcm_nl::Params, x: &qcm_nl::State, u: &qcm_nl::Input) -> qcm_nl::State {
    match qcm_nl::Model::new(p) {
        Ok(m) => m.rk4_step(x, u, DT),
        Err(_) => *x,
    }
}

/// The full car's road: `[y1, y2, y3, y4]` per sample (no road rates: the tyres are
/// undamped, so the model has none; the C's rates multiply a zero tyre damping).
fn fcm_road(case: usize, nsteps: usize) -> Vec<fcm_nl::Input> {
    let k0: [i64; 4] = if case == 0 {
        [10, 10, 150, 150]
    } else {
        [10, -1, 150, -1]
    };
    let (amp, kb) = (0.08, 25i64);
    let t = kb as f64 * DT;
    (0..nsteps as i64)
        .map(|k| {
            let mut u = [0.0; 4];
            for (j, &k0j) in k0.iter().enumerate() {
                let kk = k - k0j;
                if k0j >= 0 && kk >= 0 && kk < kb {
                    u[j] = amp * (std::f64::consts::PI * (kk as f64 * DT) / t).sin();
                }
            }
            u
        })
        .collect()
}

fn qcm_road(case: usize, nsteps: usize) -> Vec<qcm_nl::Input> {
    let amp = if case == 0 { 0.1 } else { -0.1 };
    (0..nsteps)
        .map(|k| [if k >= 10 { amp } else { 0.0 }])
        .collect()
}

/// Times `nsim` simulations (after 2 warm-ups) of `nsteps` calls of `step`.
fn run<const N: usize, U>(
    nsim: usize,
    road: &[U],
    step: impl Fn(&[f64; N], &U) -> [f64; N],
) -> (Vec<f64>, [f64; N]) {
    let mut ns = Vec::with_capacity(nsim);
    let mut last = [0.0; N];
    for r in 0..nsim + 2 {
        let mut x = [0.0; N];
        let t0 = Instant::now();
        for u in road {
            x = step(black_box(&x), u);
        }
        let dt = t0.elapsed().as_nanos() as f64;
        if r >= 2 {
            ns.push(dt / road.len() as f64);
        }
        last = x;
    }
    (ns, last)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let variant = args.get(1).map(String::as_str).unwrap_or("fcm_rk4");
    let nsim: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(11);
    let nsteps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let case: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0);
    // Parameters read at run time: nothing is folded at compile time.
    let fp = black_box(fcm_nl::Params::DEFAULT);
    let qp = black_box(qcm_nl::Params::DEFAULT);
    let (ns, x): (Vec<f64>, Vec<f64>) = match variant {
        "fcm_rk4" => {
            let m = fcm_nl::Model::new(&fp).expect("fcm_nonlinear");
            let road = fcm_road(case, nsteps);
            let (ns, x) = run(nsim, &road, |x, u| fcm_rk4(&m, x, u));
            (ns, x.to_vec())
        }
        "fcm_rk4_new" => {
            let road = fcm_road(case, nsteps);
            let (ns, x) = run(nsim, &road, |x, u| fcm_rk4_new(&fp, x, u));
            (ns, x.to_vec())
        }
        "qcm_rk4" => {
            let m = qcm_nl::Model::new(&qp).expect("qcm_nonlinear");
            let road = qcm_road(case, nsteps);
            let (ns, x) = run(nsim, &road, |x, u| qcm_rk4(&m, x, u));
            (ns, x.to_vec())
        }
        "qcm_rk4_new" => {
            let road = qcm_road(case, nsteps);
            let (ns, x) = run(nsim, &road, |x, u| qcm_rk4_new(&qp, x, u));
            (ns, x.to_vec())
        }
        v => {
            eprintln!("unknown variant `{v}`: expected fcm_rk4, fcm_rk4_new, qcm_rk4 or qcm_rk4_new");
            std::process::exit(2);
        }
    };
    let ns: Vec<String> = ns.iter().map(|v| format!("{v:.3}")).collect();
    let x: Vec<String> = x.iter().map(|v| format!("{v:e}")).collect();
    println!(
        "{{\"variant\": \"{variant}\", \"case\": {case}, \"ns_per_step\": [{}], \"x_final\": [{}]}}",
        ns.join(", "),
        x.join(", ")
    );
}
