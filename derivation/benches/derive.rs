//! Derivation speed: from model text to the state space, for the thesis models and a
//! chain of N masses (generated DSL), phase by phase.
//!
//! Groups (ids are `derive/<phase>/<model or N>`):
//! - `parse`: `sprung_dsl::parse` of the text (syn tokenising, resolving, units);
//! - `lagrange_mckfg`: `sprung_derivation::Derivation::new` on a parsed model (exact M, C, K, F, G);
//! - `state_space`: `symbolic_state_space` (exact A, B) and `Numeric::new` (float A, B) on
//!   a finished derivation;
//! - `text_to_symbolic_and_numeric_ab`, `chain_text_to_ab`: everything from text to both the
//!   exact and the numeric A, B (the figure compared with SymPy's and symplex's totals).
//!
//! Run with `cargo bench -p sprung-derivation --bench derive` (see BENCHMARKS.md).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};

fn model(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/../models/{name}.sprung",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("model file")
}

/// A chain of `n` masses: mass 1 on a spring and damper to the road, mass i on mass i-1
/// (the peers' CHAIN(N), with the ground damper on the road so that G is non-zero).
pub fn chain(n: usize) -> String {
    let mut s = String::from("model chain;\n");
    for i in 1..=n {
        s.push_str(&format!(
            "param m{i}: kg = 50;\nparam k{i}: N/m = 20000;\nparam c{i}: N*s/m = 1500;\nmass x{i} = m{i};\n"
        ));
    }
    s.push_str("road y;\n");
    for i in 1..=n {
        let prev = if i == 1 {
            "y".to_string()
        } else {
            format!("x{}", i - 1)
        };
        s.push_str(&format!(
            "spring s{i}: x{i} -- {prev} = k{i};\ndamper d{i}: x{i} -- {prev} = c{i};\n"
        ));
    }
    s
}

fn parse(src: &str) -> sprung_dsl::Model {
    sprung_dsl::parse(src, "bench.sprung").expect("model")
}

fn state_space(
    m: &sprung_dsl::Model,
    d: &sprung_derivation::Derivation,
) -> (sprung_derivation::SymStateSpace, sprung_derivation::Numeric) {
    let ss = d
        .symbolic_state_space()
        .expect("exact")
        .expect("diagonal M");
    let n = sprung_derivation::Numeric::new(d, &m.defaults()).expect("numeric");
    (ss, n)
}

fn text_to_ab(src: &str) -> (sprung_derivation::SymStateSpace, sprung_derivation::Numeric) {
    let m = parse(src);
    let d = sprung_derivation::Derivation::new(&m).expect("derivation");
    state_space(&m, &d)
}

/// The phases of one model text, under `derive/<phase>/<id>`.
fn phases(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: &str,
    src: &str,
) {
    g.bench_function(BenchmarkId::new("parse", id), |b| {
        b.iter(|| parse(black_box(src)))
    });
    let m = parse(src);
    g.bench_function(BenchmarkId::new("lagrange_mckfg", id), |b| {
        b.iter(|| sprung_derivation::Derivation::new(black_box(&m)).expect("derivation"))
    });
    let d = sprung_derivation::Derivation::new(&m).expect("derivation");
    g.bench_function(BenchmarkId::new("state_space", id), |b| {
        b.iter(|| state_space(black_box(&m), black_box(&d)))
    });
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("derive");
    for name in ["qcm", "fcm"] {
        let src = model(name);
        phases(&mut g, name, &src);
        g.bench_function(
            BenchmarkId::new("text_to_symbolic_and_numeric_ab", name),
            |b| b.iter(|| text_to_ab(black_box(&src))),
        );
    }
    for n in [2usize, 4, 8, 16, 32, 64] {
        let src = chain(n);
        phases(&mut g, &format!("chain{n}"), &src);
        g.bench_function(BenchmarkId::new("chain_text_to_ab", n), |b| {
            b.iter(|| text_to_ab(black_box(&src)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
