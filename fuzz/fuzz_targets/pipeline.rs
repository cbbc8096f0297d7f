//! Fuzz target: arbitrary bytes through the whole model pipeline.
//!
//! The bytes are decoded as a model file (binary and non-UTF-8 content must be refused
//! with a diagnostic), parsed and validated; a model that passes is derived exactly,
//! its parameter values are checked, and it is evaluated numerically, both at the file's
//! values and with every parameter scaled by a factor taken from the input (so that
//! `--set`-style overrides, including zero and negative ones, are exercised too).
//! Every stage may refuse the input, but none may panic, and a numeric result that is
//! returned must be finite. Rendering the diagnostics is part of the target, since that
//! is what a user sees.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    run(data);
    // The model keeps plain locations; free proc_macro2's per-thread source map so that
    // it does not grow with every input.
    proc_macro2::extra::invalidate_current_thread_spans();
});

fn run(data: &[u8]) {
    let text = match model_dsl::decode(data, "fuzz.sprung") {
        Ok(t) => t,
        Err(d) => {
            let _ = d.render();
            return;
        }
    };
    let model = match model_dsl::parse(&text, "fuzz.sprung") {
        Ok(m) => m,
        Err(d) => {
            assert!(d.has_errors(), "a failed parse must carry an error");
            let _ = d.render();
            return;
        }
    };
    let ir = match codegen::lower(&model) {
        Ok(d) => d,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    let derivation = &ir.derivation;
    let ss = derivation.symbolic_state_space().ok().flatten();
    // What `sprung derive` and `sprung codegen` print.
    let _ = codegen::print::text(derivation, &model, ss.as_ref(), None);
    let _ = codegen::print::latex(derivation, &model, ss.as_ref(), None);
    if let Err(e) = codegen::emit::module(&ir, &codegen::emit::Options::default()) {
        let _ = e.to_string();
    }
    let scale = match data.last() {
        Some(&b) => f64::from(b) / 64.0 - 1.0,
        None => 1.0,
    };
    let overrides: Vec<(String, f64)> = model
        .params
        .iter()
        .filter(|p| matches!(p.kind, model_dsl::ParamKind::Base { .. }))
        .map(|p| {
            let i = model.param_index(&p.name).unwrap_or(0);
            (p.name.clone(), model.defaults()[i] * scale)
        })
        .collect();
    for set in [&[][..], &overrides[..]] {
        let values = match model.values_with(set) {
            Ok(v) => v,
            Err(d) => {
                let _ = d.render();
                continue;
            }
        };
        let _ = model.value_warnings(&values);
        if let Ok(n) = codegen::Numeric::new(derivation, &values) {
            for m in [&n.m, &n.c, &n.k, &n.f, &n.a, &n.b] {
                assert!(m.iter().all(|x| x.is_finite()), "non-finite entry returned");
            }
            let _ = codegen::print::markdown(derivation, &model, None, Some(&n));
            let _ = codegen::print::json(derivation, &model, None, Some(&n));
        }
    }
}
