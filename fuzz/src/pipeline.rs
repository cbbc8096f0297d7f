// The body of the `pipeline` fuzz target: arbitrary bytes through the whole model
// pipeline. Included (`include!`) by the target (`fuzz_targets/pipeline.rs`) and by an
// ordinary test of the main workspace (`tests/tests/it/hostile_inputs.rs`), which runs
// the seed corpus and the dictionary's tokens through it, so the one body is what both
// exercise. It names only `sprung_dsl` and `codegen`.

/// Runs one input through decoding, parsing, the derivation, printing, emission and the
/// numeric evaluation; panics (the fuzzer's finding) when a stage panics, a failed parse
/// carries no error, or a returned matrix is not finite.
pub fn run(data: &[u8]) {
    let text = match sprung_dsl::decode(data, "fuzz.sprung") {
        Ok(t) => t,
        Err(d) => {
            let _ = d.render();
            return;
        }
    };
    let model = match sprung_dsl::parse(&text, "fuzz.sprung") {
        Ok(m) => m,
        Err(d) => {
            assert!(d.has_errors(), "a failed parse must carry an error");
            let _ = d.render();
            return;
        }
    };
    let ir = match sprung_codegen::lower(&model) {
        Ok(d) => d,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    let derivation = &ir.derivation;
    let ss = derivation.symbolic_state_space().ok().flatten();
    // What `sprung derive` and `sprung codegen` print.
    let _ = sprung_codegen::print::text(derivation, &model, ss.as_ref(), None);
    let _ = sprung_codegen::print::latex(derivation, &model, ss.as_ref(), None);
    if let Err(e) = sprung_codegen::emit::module(&ir, &sprung_codegen::emit::Options::default()) {
        let _ = e.to_string();
    }
    let scale = match data.last() {
        Some(&b) => f64::from(b) / 64.0 - 1.0,
        None => 1.0,
    };
    let base: Vec<&str> = model
        .params
        .iter()
        .filter(|p| matches!(p.kind, sprung_dsl::ParamKind::Base { .. }))
        .map(|p| p.name.as_str())
        .collect();
    let overrides: Vec<(String, f64)> = base
        .iter()
        .map(|name| {
            let i = model.param_index(name).unwrap_or(0);
            ((*name).to_string(), model.defaults()[i] * scale)
        })
        .collect();
    // One base parameter set to an extreme value, both chosen by the input's bytes.
    let extreme: Vec<(String, f64)> = match (base.len(), data) {
        (0, _) | (_, []) => Vec::new(),
        (n, [first, .., last]) => vec![(
            base[usize::from(*first) % n].to_string(),
            EXTREMES[usize::from(*last) % EXTREMES.len()],
        )],
        (_, [only]) => vec![(base[0].to_string(), EXTREMES[usize::from(*only) % EXTREMES.len()])],
    };
    for set in [&[][..], &overrides[..], &extreme[..]] {
        values(&model, derivation, set);
    }
}

/// Extreme parameter values: tiny, huge, the largest finite, subnormal, signed zeros,
/// the non-finite ones (which must be refused with a diagnostic).
pub const EXTREMES: &[f64] = &[
    1e-300,
    1e300,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN_POSITIVE,
    4.9e-324,
    -4.9e-324,
    0.0,
    -0.0,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
];

/// The model's values with `set` over its defaults, their warnings and the numeric
/// evaluation, printed as `sprung derive --format markdown|json` prints it; asserts that
/// a returned matrix is finite.
pub fn values(model: &sprung_dsl::Model, derivation: &sprung_derivation::Derivation, set: &[(String, f64)]) {
    let values = match model.values_with(set) {
        Ok(v) => v,
        Err(d) => {
            let _ = d.render();
            return;
        }
    };
    let _ = model.value_warnings(&values);
    if let Ok(n) = sprung_derivation::Numeric::new(derivation, &values) {
        for m in [&n.m, &n.c, &n.k, &n.f, &n.a, &n.b] {
            assert!(m.iter().all(|x| x.is_finite()), "non-finite entry returned at {set:?}");
        }
        let _ = sprung_codegen::print::markdown(derivation, model, None, Some(&n));
        let _ = sprung_codegen::print::json(derivation, model, None, Some(&n));
    }
}
