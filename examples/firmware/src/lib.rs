//! Seat-controller firmware for a two-axle truck: the model of `models/truck.sprung`,
//! compiled by `sprung-build` when this crate builds (see `build.rs`), predicts the driver's
//! seat acceleration from the road heights under the axles, in `f32` (for a microcontroller
//! with a single-precision FPU) and in `f64`, behind a C ABI. No heap, no `std`, and no
//! panic path: `check.sh` builds the release staticlib, checks that its object has no panic
//! symbol, and runs the C program `tests/host.c` against it.
#![no_std]
#![deny(warnings)]
#![deny(missing_docs)]

mod truck {
    include!(concat!(env!("OUT_DIR"), "/truck.rs"));
}

pub use truck::{INPUTS, OUTPUTS, PARAMETERS, STATES};

/// Road samples per block of [`truck_seat_block_f32`] and [`truck_seat_block_f64`]: 1 s at
/// the build's 2 ms sample time.
pub const BLOCK: usize = 500;

/// The sample time the model was compiled for, s (set in `build.rs`).
pub const SAMPLE_TIME: f64 = truck::f64::SAMPLE_TIME;

/// The seat acceleration's place among the model's outputs: the emitted index constant of
/// the output `seat_acc` (a model without that output fails to compile here).
const SEAT_ACC: usize = truck::output::SEAT_ACC;

/// Returned when the parameters are refused (not finite, a mass or inertia not positive, a
/// stiffness negative, a singular mass matrix).
pub const BAD_PARAMS: i32 = 1;

/// Returned when the sample time is refused (not finite, not positive, or so long that the
/// discrete model overflows).
pub const BAD_SAMPLE_TIME: i32 = 2;

/// Simulates one block of road samples in single precision and writes the seat's vertical
/// acceleration after each sample (m/s², up positive).
///
/// `params` are the base parameters in SI units, in the order of `models/truck.sprung`, or
/// null for the model file's values; `dt` is the sample time in s. The model is built and
/// discretised (zero-order hold) once per block, so the parameters may change from one block
/// to the next. `state` is the truck's state `[q; q']` at the start of the block (zeros: at
/// rest), advanced to its end. `road` holds the heights under the front and the rear axle
/// (m), each held over its sample. Returns 0, or [`BAD_PARAMS`] or [`BAD_SAMPLE_TIME`] with
/// `state` and `seat_acc` untouched.
#[no_mangle]
pub extern "C" fn truck_seat_block_f32(
    params: Option<&[f32; PARAMETERS]>,
    dt: f32,
    state: &mut [f32; STATES],
    road: &[[f32; INPUTS]; BLOCK],
    seat_acc: &mut [f32; BLOCK],
) -> i32 {
    let params = match params {
        Some(values) => truck::f32::Params::from_array(*values),
        None => truck::f32::Params::DEFAULT,
    };
    let Ok(model) = truck::f32::Model::new(&params) else {
        return BAD_PARAMS;
    };
    let Ok(discrete) = model.discretize(dt) else {
        return BAD_SAMPLE_TIME;
    };
    let mut x = *state;
    for (u, a) in road.iter().zip(seat_acc.iter_mut()) {
        x = discrete.step(&x, u);
        *a = model.outputs(&x, u)[SEAT_ACC];
    }
    *state = x;
    0
}

/// [`truck_seat_block_f32`] in double precision.
#[no_mangle]
pub extern "C" fn truck_seat_block_f64(
    params: Option<&[f64; PARAMETERS]>,
    dt: f64,
    state: &mut [f64; STATES],
    road: &[[f64; INPUTS]; BLOCK],
    seat_acc: &mut [f64; BLOCK],
) -> i32 {
    let params = match params {
        Some(values) => truck::f64::Params::from_array(*values),
        None => truck::f64::Params::DEFAULT,
    };
    let Ok(model) = truck::f64::Model::new(&params) else {
        return BAD_PARAMS;
    };
    let Ok(discrete) = model.discretize(dt) else {
        return BAD_SAMPLE_TIME;
    };
    let mut x = *state;
    for (u, a) in road.iter().zip(seat_acc.iter_mut()) {
        x = discrete.step(&x, u);
        *a = model.outputs(&x, u)[SEAT_ACC];
    }
    *state = x;
    0
}

/// Never reached: nothing in this crate panics (`check.sh` checks that the release object
/// references no panic symbol).
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
