//! Stack use of the discretisations: each runs on a thread with exactly 32 KiB (`f64`) or
//! 16 KiB (`f32`) of stack. The workspace compiles `generated` with `opt-level = 3` even in
//! test builds (`[profile.dev.package.generated]`), so these are the frames of an optimised
//! build, as firmware has them (debug frames are larger). An overflow aborts the test binary.
//!
//! The measured figures per function are in the crate docs (`examples/stack_use.rs`).

use std::hint::black_box;

fn on_stack<F: FnOnce() + Send + 'static>(bytes: usize, f: F) {
    std::thread::Builder::new()
        .stack_size(bytes)
        .spawn(f)
        .expect("spawn")
        .join()
        .expect("the thread ended normally");
}

/// Runs each discretisation of a model on its own thread of `bytes` of stack, the model
/// built outside; the result is checked against the build-time one.
macro_rules! each_fits {
    ($($g:ident)::+, $bytes:expr, $tol:expr) => {{
        use $($g)::+ as g;
        let model = g::Model::new(&g::Params::DEFAULT).expect("model");
        on_stack($bytes, move || {
            let d = model.discretize(black_box(1e-3)).expect("zoh");
            assert!((d.phi[0][0] - g::PHI[0][0]).abs() < $tol);
        });
        on_stack($bytes, move || {
            let d = model.rk4_discretize(black_box(1e-3)).expect("rk4 map");
            assert!((d.phi[0][0] - g::PHI[0][0]).abs() < 1e-3);
        });
        let mut ws = Box::new(g::Workspace::new());
        on_stack($bytes, move || {
            let d = model.discretize_with(black_box(1e-3), &mut ws).expect("zoh in a workspace");
            assert!((d.phi[0][0] - g::PHI[0][0]).abs() < $tol);
        });
    }};
}

#[test]
fn full_car_discretisations_fit_in_32_kib_in_f64() {
    each_fits!(generated::fcm, 32 * 1024, 1e-12);
    each_fits!(generated::fcm_two_bars, 32 * 1024, 1e-12);
    each_fits!(generated::bcm_front_reference, 32 * 1024, 1e-12);
    each_fits!(generated::fcm_nonlinear, 32 * 1024, 1e-12);
}

#[test]
fn full_car_discretisations_fit_in_16_kib_in_f32() {
    each_fits!(generated::fcm::f32, 16 * 1024, 1e-5);
    each_fits!(generated::fcm_two_bars::f32, 16 * 1024, 1e-5);
    each_fits!(generated::bcm_front_reference::f32, 16 * 1024, 1e-5);
    each_fits!(generated::fcm_nonlinear::f32, 16 * 1024, 1e-5);
}

/// The nonlinear full car's `Model::new` (with the static equilibrium's elimination) and its
/// RK4 steps on 8 KiB (`f64`) and 4 KiB (`f32`) threads.
#[test]
fn nonlinear_model_and_steps_fit_in_small_stacks() {
    on_stack(8 * 1024, || {
        use generated::fcm_nonlinear as g;
        let model = g::Model::new(black_box(&g::Params::DEFAULT)).expect("model");
        let mut x = [0.0; g::STATES];
        for _ in 0..100 {
            x = model.rk4_step(&x, black_box(&[-0.1, -0.1, 0.0, 0.0]), 1e-3);
        }
        assert!(model.outputs(&x, &[-0.1, -0.1, 0.0, 0.0])[7] >= 0.0);
    });
    on_stack(4 * 1024, || {
        use generated::fcm_nonlinear::f32 as g;
        let model = g::Model::new(black_box(&g::Params::DEFAULT)).expect("model");
        let mut x = [0.0; generated::fcm_nonlinear::STATES];
        for _ in 0..100 {
            x = model.rk4_step(&x, black_box(&[-0.1, -0.1, 0.0, 0.0]), 1e-3);
        }
        assert!(model.outputs(&x, &[-0.1, -0.1, 0.0, 0.0])[7] >= 0.0);
    });
}

#[test]
fn held_discretisation_fits_too() {
    on_stack(16 * 1024, || {
        use generated::qcm_tyre_damping::f32 as g;
        let model = g::Model::new(&g::Params::DEFAULT).expect("model");
        black_box(model.discretize_held(1e-3).expect("held"));
    });
    on_stack(32 * 1024, || {
        use generated::qcm_tyre_damping as g;
        let model = g::Model::new(&g::Params::DEFAULT).expect("model");
        black_box(model.discretize_held(1e-3).expect("held"));
    });
}
