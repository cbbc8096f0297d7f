//! Runtime-path speed on the full car (`models/fcm.sprung`, default parameters): one step on
//! nalgebra dynamic matrices, and the 10 s simulation at 1 kHz that the peers time
//! (10,000 steps, a 0.1 m step on all four wheels from rest, as the C driver and
//! `scipy.signal.lsim` in BENCHMARKS.md).
//!
//! Groups:
//! - `runtime_step/*`: `x+ = Phi x + Gamma u` by two `DMatrix` `gemv`s (`zoh_dmatrix`), and by
//!   the fixed-size kernel `simulate` steps with (`zoh_fixed`, `sprung_analysis::kernel::affine`,
//!   the same sums); the
//!   library's `Lti::rk4_step` (`rk4_lti`, which allocates its stage vectors); and RK4 on
//!   `DMatrix` A, B with preallocated stages (`rk4_dmatrix_noalloc`).
//! - `sim_10s/*`: `sprung_analysis::sim::simulate` end to end (ZOH discretisation by the matrix
//!   exponential, the stepping, every output stored), with all 18 outputs, with the 7
//!   coordinates, and by RK4; and the bare `gemv` loop without outputs (`zoh_dmatrix_loop`,
//!   what the C driver times).
//!
//! Run with `cargo bench -p sprung-analysis --bench sim` (see BENCHMARKS.md).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use sprung_analysis::lti::Lti;
use sprung_analysis::sim::{output_indices, simulate, Grid, Method};
use sprung_analysis::FromEvaluated;

const DT: f64 = 1e-3;
const STEPS: usize = 10_000;
const AMP: f64 = 0.1;

fn fcm() -> Lti {
    let p = format!("{}/../models/fcm.sprung", env!("CARGO_MANIFEST_DIR"));
    let ev = sprung_derivation::evaluate_file(std::path::Path::new(&p), &[]).expect("fcm");
    Lti::from_evaluated(&ev)
}

/// One RK4 step on dense A, B with preallocated stage vectors.
struct Rk4 {
    k: [DVector<f64>; 4],
    t: DVector<f64>,
}

impl Rk4 {
    fn new(n: usize) -> Rk4 {
        Rk4 {
            k: std::array::from_fn(|_| DVector::zeros(n)),
            t: DVector::zeros(n),
        }
    }

    fn step(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>, x: &mut DVector<f64>, u: &DVector<f64>) {
        let [k1, k2, k3, k4] = &mut self.k;
        let t = &mut self.t;
        let f = |k: &mut DVector<f64>, s: &DVector<f64>| {
            k.gemv(1.0, a, s, 0.0);
            k.gemv(1.0, b, u, 1.0);
        };
        f(k1, x);
        t.copy_from(x);
        t.axpy(DT / 2.0, k1, 1.0);
        f(k2, t);
        t.copy_from(x);
        t.axpy(DT / 2.0, k2, 1.0);
        f(k3, t);
        t.copy_from(x);
        t.axpy(DT, k3, 1.0);
        f(k4, t);
        k1.axpy(2.0, k2, 1.0);
        k1.axpy(2.0, k3, 1.0);
        k1.axpy(1.0, k4, 1.0);
        x.axpy(DT / 6.0, k1, 1.0);
    }
}

fn steps(c: &mut Criterion) {
    let lti = fcm();
    let n = lti.n();
    let z = lti.zoh(DT).expect("zoh");
    let u = DVector::from_element(lti.b.ncols(), AMP);
    // Each step settles on the static deflection, heave x = 0.1 m (checked before timing, so
    // that a filtered run checks it too).
    {
        let (mut x, mut xn) = (DVector::zeros(n), DVector::zeros(n));
        let (mut y, mut w) = (DVector::zeros(n), DVector::zeros(n));
        let mut rk = Rk4::new(n);
        for _ in 0..STEPS {
            xn.gemv(1.0, &z.phi, &x, 0.0);
            xn.gemv(1.0, &z.gamma0, &u, 1.0);
            std::mem::swap(&mut x, &mut xn);
            y = lti.rk4_step(&y, &u, &u, &u, DT);
            rk.step(&lti.a, &lti.b, &mut w, &u);
        }
        for (what, v) in [("ZOH", &x), ("Lti::rk4_step", &y), ("RK4", &w)] {
            assert!((v[0] - AMP).abs() < 1e-6, "{what} did not settle: {}", v[0]);
        }
    }
    let mut g = c.benchmark_group("runtime_step");
    let (mut x, mut xn) = (DVector::zeros(n), DVector::zeros(n));
    g.bench_function("zoh_dmatrix", |b| {
        b.iter(|| {
            xn.gemv(1.0, &z.phi, black_box(&x), 0.0);
            xn.gemv(1.0, &z.gamma0, black_box(&u), 1.0);
            std::mem::swap(&mut x, &mut xn);
        })
    });
    let step = sprung_analysis::kernel::affine(n);
    let (phi, gam) = (z.phi.as_slice(), z.gamma0.as_slice());
    let (mut xs, mut xsn) = (vec![0.0; n], vec![0.0; n]);
    let us = vec![AMP; lti.b.ncols()];
    g.bench_function("zoh_fixed", |b| {
        b.iter(|| {
            step(phi, black_box(&xs), gam, black_box(&us), &[], &mut xsn);
            std::mem::swap(&mut xs, &mut xsn);
        })
    });
    let mut x = DVector::zeros(n);
    g.bench_function("rk4_lti", |b| {
        b.iter(|| x = lti.rk4_step(black_box(&x), &u, &u, &u, DT))
    });
    let mut x = DVector::zeros(n);
    let mut rk = Rk4::new(n);
    g.bench_function("rk4_dmatrix_noalloc", |b| {
        b.iter(|| rk.step(&lti.a, &lti.b, black_box(&mut x), black_box(&u)))
    });
    g.finish();
}

fn sim(c: &mut Criterion) {
    let lti = fcm();
    let n = lti.n();
    let all = output_indices(&lti, &[]).expect("outputs");
    let coords: Vec<usize> = (0..lti.n() / 2).collect();
    let grid = |method| Grid {
        dt: DT,
        duration: STEPS as f64 * DT,
        method,
    };
    let u = |_t: f64, v: &mut [f64], r: &mut [f64]| {
        v.iter_mut().for_each(|x| *x = AMP);
        r.iter_mut().for_each(|x| *x = 0.0);
    };
    let last_heave = |outs: &[usize], m| {
        let r = simulate(&lti, &u, outs, &grid(m)).expect("simulate");
        assert_eq!(r.t.len(), STEPS + 1);
        r.y[0][STEPS]
    };
    for m in [Method::Zoh, Method::Rk4] {
        let x = last_heave(&coords, m);
        assert!((x - AMP).abs() < 1e-6, "{m:?}: heave at 10 s {x}");
    }
    let mut g = c.benchmark_group("sim_10s");
    g.sample_size(30);
    g.bench_function("analysis_zoh_all_outputs", |b| {
        b.iter(|| simulate(&lti, &u, black_box(&all), &grid(Method::Zoh)).expect("sim"))
    });
    g.bench_function("analysis_zoh_coordinates", |b| {
        b.iter(|| simulate(&lti, &u, black_box(&coords), &grid(Method::Zoh)).expect("sim"))
    });
    g.bench_function("analysis_rk4_all_outputs", |b| {
        b.iter(|| simulate(&lti, &u, black_box(&all), &grid(Method::Rk4)).expect("sim"))
    });
    let z = lti.zoh(DT).expect("zoh");
    let uv = DVector::from_element(lti.b.ncols(), AMP);
    g.bench_function("zoh_dmatrix_loop", |b| {
        b.iter(|| {
            let (mut x, mut xn) = (DVector::zeros(n), DVector::zeros(n));
            for _ in 0..STEPS {
                xn.gemv(1.0, &z.phi, &x, 0.0);
                xn.gemv(1.0, &z.gamma0, black_box(&uv), 1.0);
                std::mem::swap(&mut x, &mut xn);
            }
            x
        })
    });
    g.finish();
}

criterion_group!(benches, steps, sim);
criterion_main!(benches);
