//! The thesis report end to end: `sprung_report::run` on `models/` (load and derive
//! five models, step metrics, sweeps, road responses, plots, the claims), written into a
//! folder under the system temporary directory (removed at the end). Rayon uses its
//! default pool (all cores), as `sprung report` does.
//!
//! Run with `cargo bench -p sprung-report --bench report` (see BENCHMARKS.md).

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use sprung_report::{run, ReportOptions};

fn bench(c: &mut Criterion) {
    let models = format!("{}/../../models", env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("sprung-bench-report-{}", std::process::id()));
    let o = ReportOptions::new(&models, &out);
    let first = run(&o).expect("report");
    assert!(first.files.iter().any(|f| f == "index.md"), "no index.md");
    assert!(!first.claims.is_empty(), "no claims");
    let mut g = c.benchmark_group("report");
    // One run takes seconds: ten runs, one each (criterion's linear sampling would do 55).
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.bench_function("thesis_study", |b| b.iter(|| run(&o).expect("report")));
    g.finish();
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, bench);
criterion_main!(benches);
