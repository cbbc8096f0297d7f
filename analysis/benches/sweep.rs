//! Sweep throughput: step metrics per second through `sprung_analysis::sweep::sweep`, on one
//! rayon thread and on two (the machine's cores), for the quarter car (the model of the
//! peers' python-control `step_info` timing) and the full car.
//!
//! Each combination evaluates the numeric state space from the parameters and computes all
//! ten step metrics of one output exactly (`sprung_analysis::stepinfo`). Criterion's throughput
//! is in combinations ("elements") per second; the ids are `sweep/<model>_<n>x<n>/threads<k>`.
//!
//! Run with `cargo bench -p sprung-analysis --bench sweep` (see BENCHMARKS.md).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sprung_analysis::stepinfo::{Metric, StepOptions};
use sprung_analysis::sweep::{sweep, SweepSpec, Vary};

fn load(name: &str) -> sprung_dsl::Model {
    let p = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    sprung_dsl::load(std::path::Path::new(&p)).expect("model")
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

fn spec(vary: [(&str, f64, f64); 2], n: usize, input: &str, output: &str) -> SweepSpec {
    SweepSpec {
        linearised: false,
        vary: vary
            .iter()
            .map(|&(name, a, b)| Vary {
                name: name.into(),
                values: linspace(a, b, n),
            })
            .collect(),
        base: Vec::new(),
        metrics: Metric::ALL.to_vec(),
        input: input.into(),
        output: output.into(),
        options: StepOptions::default(),
    }
}

fn bench(c: &mut Criterion) {
    let n = 12;
    let cases = [
        (
            "qcm",
            spec([("ks", 15e3, 30e3), ("cs", 800.0, 2500.0)], n, "y", "xs"),
        ),
        (
            "fcm",
            spec([("kf", 15e3, 30e3), ("cf", 800.0, 2500.0)], n, "y1", "x"),
        ),
    ];
    let mut g = c.benchmark_group("sweep");
    g.sample_size(20);
    for (name, s) in &cases {
        let model = load(name);
        let rows = n * n;
        let check = sweep(&model, s, None).expect("sweep");
        assert_eq!(check.rows.len(), rows);
        assert!(
            check.rows.iter().all(|r| r.error.is_none()
                && r.metrics.iter().filter(|m| m.is_some()).count() >= 8),
            "{name}: a combination failed"
        );
        g.throughput(Throughput::Elements(rows as u64));
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            g.bench_function(
                BenchmarkId::new(format!("{name}_{n}x{n}"), format!("threads{threads}")),
                |b| b.iter(|| pool.install(|| sweep(black_box(&model), s, None).expect("sweep"))),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
