//! A bare `#![no_std]` consumer of the generated full car, built as a `staticlib` for the
//! host. It constructs the model from `Params::default()`, discretises it, and takes
//! zero-order-hold and RK4 steps, in both precisions; and the same for the nonlinear full
//! car (`fcm_nonlinear`: lift-off tyres, stops, asymmetric dampers, whose `Model::new`
//! solves the static equilibrium) with parameters given at run time. The panic handler is never referenced
//! when the generated code has no panic path: `check.sh` verifies that the release
//! artifact's own objects contain no `panic` symbol.
//!
//! The crate has no `unsafe` block; it cannot `forbid(unsafe_code)` only because exporting
//! the entry points with `#[no_mangle]` counts as unsafe to that lint. The generated crate
//! itself is `#![forbid(unsafe_code)]`.
#![no_std]

use generated::{fcm, fcm_nonlinear as fnl};

/// Never reached: the generated code has no panic path (checked by `check.sh`).
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// One ZOH step of the full car with the build-time `PHI`, `GAMMA`.
#[no_mangle]
pub extern "C" fn fcm_zoh_step(
    x: &[f64; fcm::STATES],
    u: &[f64; fcm::INPUTS],
    out: &mut [f64; fcm::STATES],
) {
    *out = fcm::DISCRETE.step(x, u);
}

/// One RK4 step of the full car with run-time parameters.
#[no_mangle]
pub extern "C" fn fcm_rk4_step(
    m: &fcm::Model,
    x: &[f64; fcm::STATES],
    u: &[f64; fcm::INPUTS],
    dt: f64,
    out: &mut [f64; fcm::STATES],
) {
    *out = m.rk4_step(x, u, dt);
}

/// One run-time ZOH step (a `Discrete` built by `Model::discretize`).
#[no_mangle]
pub extern "C" fn fcm_discrete_step(
    d: &fcm::Discrete,
    x: &[f64; fcm::STATES],
    u: &[f64; fcm::INPUTS],
    out: &mut [f64; fcm::STATES],
) {
    *out = d.step(x, u);
}

/// Builds the model from the default parameters, discretises it at run time, and runs
/// `steps` ZOH and RK4 steps of a front-left road step; writes the body heave of both
/// (the ZOH one plus the precomputed RK4 one, and the RK4 one plus the front-left travel),
/// NaN if refused.
#[no_mangle]
pub extern "C" fn fcm_simulate(steps: u32, out: &mut [f64; 2]) {
    let Ok(model) = fcm::Model::new(&fcm::Params::default()) else {
        *out = [f64::NAN; 2];
        return;
    };
    let Ok(disc) = model.discretize(fcm::SAMPLE_TIME) else {
        *out = [f64::NAN; 2];
        return;
    };
    let Ok(rk4) = model.rk4_discretize(fcm::SAMPLE_TIME) else {
        *out = [f64::NAN; 2];
        return;
    };
    let u = [0.01, 0.0, 0.0, 0.0];
    let mut z = [0.0; fcm::STATES];
    let mut x = [0.0; fcm::STATES];
    let mut r = [0.0; fcm::STATES];
    for _ in 0..steps {
        z = disc.step(&z, &u);
        x = model.rk4_step(&x, &u, fcm::SAMPLE_TIME);
        r = rk4.step(&r, &u);
    }
    let y = model.outputs(&x, &u);
    let heave = fcm::state::X;
    *out = [z[heave] + r[heave], x[heave] + y[fcm::output::TRAVEL_FL]];
}

/// The same in single precision.
#[no_mangle]
pub extern "C" fn fcm_simulate_f32(steps: u32, out: &mut [f32; 2]) {
    let Ok(model) = fcm::f32::Model::new(&fcm::f32::Params::default()) else {
        *out = [f32::NAN; 2];
        return;
    };
    let Ok(disc) = model.discretize(fcm::f32::SAMPLE_TIME) else {
        *out = [f32::NAN; 2];
        return;
    };
    let u = [0.01, 0.0, 0.0, 0.0];
    let mut z = [0.0; fcm::STATES];
    let mut x = [0.0; fcm::STATES];
    for _ in 0..steps {
        z = disc.step(&z, &u);
        x = model.rk4_step(&x, &u, fcm::f32::SAMPLE_TIME);
    }
    *out = [z[fcm::state::X], x[fcm::state::X]];
}

/// One RK4 step of the nonlinear full car with run-time parameters.
#[no_mangle]
pub extern "C" fn fcm_nonlinear_rk4_step(
    m: &fnl::Model,
    x: &[f64; fnl::STATES],
    u: &[f64; fnl::INPUTS],
    dt: f64,
    out: &mut [f64; fnl::STATES],
) {
    *out = m.rk4_step(x, u, dt);
}

/// Builds the nonlinear full car from parameters given at run time (`NaN` if refused),
/// drives it over a 0.1 m kerb drop under the front wheels for `steps` RK4 steps, and
/// writes the body heave and the front-left tyre load; then the same in single precision.
#[no_mangle]
pub extern "C" fn fcm_nonlinear_simulate(
    params: &[f64; fnl::PARAMETERS],
    steps: u32,
    out: &mut [f64; 3],
) {
    let Ok(model) = fnl::Model::new(&fnl::Params::from_array(*params)) else {
        *out = [f64::NAN; 3];
        return;
    };
    let u = [-0.1, -0.1, 0.0, 0.0];
    let mut x = [0.0; fnl::STATES];
    for _ in 0..steps {
        x = model.rk4_step(&x, &u, fnl::SAMPLE_TIME);
    }
    let y = model.outputs(&x, &u);
    let p32 = fnl::f32::Params::from_array(params.map(|v| v as f32));
    let Ok(m32) = fnl::f32::Model::new(&p32) else {
        *out = [f64::NAN; 3];
        return;
    };
    let u32_ = [-0.1, -0.1, 0.0, 0.0];
    let mut x32 = [0.0f32; fnl::STATES];
    for _ in 0..steps {
        x32 = m32.rk4_step(&x32, &u32_, fnl::f32::SAMPLE_TIME);
    }
    let heave = fnl::state::X;
    *out = [
        x[heave],
        y[fnl::output::TYRE_LOAD_FL],
        f64::from(x32[heave]),
    ];
}
