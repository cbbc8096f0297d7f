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

include!("../src/pipeline.rs");
