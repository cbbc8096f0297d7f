//! Stack use of the emitted functions, measured, and held to the budgets the docs state:
//! every discretisation of the largest models within 32 KiB (`f64`) and 16 KiB (`f32`),
//! the nonlinear full car's `Model::new` and RK4 steps within 8 KiB (`f64`) and 6 KiB (`f32`).
//!
//! A thread's requested stack size is no limit worth testing against (glibc rounds it up to
//! whole pages and at least 16 KiB plus a guard page), so the use is measured instead. On a
//! thread of [`THREAD`] bytes, [`eat`] recurses `depth` frames (each keeps a 64-byte array
//! alive, so none is folded away) and then makes the call; the guard page below the thread
//! ends the process when the call's deepest store or probe reaches it. The deepest
//! `depth` under which the call still returns, found by bisection, against the deepest
//! under which an empty call returns, gives the call's stack use in frames of [`eat`], whose
//! size is measured from the addresses of two nested frames' arrays (an address as an
//! integer: safe Rust, no read of the stack's old contents). Each trial runs in a child
//! process (this test binary again, its test `trial_in_a_child_process`, told the trial by
//! the environment), since an overflow aborts the process.
//!
//! Accuracy: one frame of `eat` either way (printed by each test: 112 bytes on x86_64) plus
//! the 128 bytes
//! below the stack pointer that an x86_64 leaf function may touch without moving it. The
//! thread's size and the rounding glibc applies cancel, being the same in the empty call's
//! trials. What is measured is what decides an overflow: the deepest byte the call
//! touches, its result and the closure around it included (the call's inputs, a model or
//! a workspace, are boxed outside). `generated`, this test included, is compiled with
//! `opt-level = 3` even in test builds (`[profile.dev.package.generated]`), so these are
//! the frames of an optimised build, as firmware has them. `measurer_sees_a_large_frame`
//! shows that the measurer finds a known frame to within its accuracy and that a
//! function over its budget fails the check.
//!
//! The per-function figures of the crate docs come from `examples/stack_use.rs`.

use std::hint::black_box;
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// The trials' thread stack: far above any budget, so the bisection has room.
const THREAD: usize = 256 * 1024;
/// The environment variable that makes `trial_in_a_child_process` run a trial:
/// `"NAME DEPTH"`.
const TRIAL: &str = "SPRUNG_STACK_TRIAL";
/// What a child prints when its trial returned.
const RETURNED: &str = "sprung-stack-trial-returned";
const KIB: usize = 1024;

type Call = Box<dyn FnOnce() + Send>;

/// Eats `depth` frames, then makes the call; returns the address of the deepest frame's
/// array.
#[inline(never)]
fn eat(depth: usize, call: &mut Option<Call>) -> usize {
    let buf = [depth as u8; 64];
    black_box(&buf);
    let here = black_box(buf.as_ptr()) as usize;
    if depth == 0 {
        if let Some(f) = call.take() {
            f();
        }
        return here;
    }
    let deepest = eat(depth - 1, call);
    // Used after the recursive call, so the recursion is no tail call.
    black_box(&buf);
    deepest
}

/// The bytes one level of [`eat`] takes.
fn frame() -> usize {
    let top = eat(0, &mut None);
    let below = eat(1, &mut None);
    top - below
}

/// A function of a known frame: `N` bytes of local array, every byte stored.
#[inline(never)]
fn big<const N: usize>() {
    let a = [7u8; N];
    black_box(&a);
}

/// The calls measured, by name: each builds its inputs (on the heap) and returns the call.
fn calls(name: &str) -> Option<Call> {
    macro_rules! discretisations {
        ($prefix:literal, $($g:ident)::+, $tol:expr) => {{
            use $($g)::+ as g;
            let model = || Box::new(g::Model::new(&g::Params::DEFAULT).expect("model"));
            match name.strip_prefix(concat!($prefix, " ")) {
                Some("discretize") => {
                    let m = model();
                    return Some(Box::new(move || {
                        let d = m.discretize(black_box(1e-3)).expect("zoh");
                        assert!((d.phi[0][0] - g::PHI[0][0]).abs() < $tol);
                        black_box(&d);
                    }));
                }
                Some("rk4_discretize") => {
                    let m = model();
                    return Some(Box::new(move || {
                        let d = m.rk4_discretize(black_box(1e-3)).expect("rk4 map");
                        assert!((d.phi[0][0] - g::PHI[0][0]).abs() < 1e-3);
                        black_box(&d);
                    }));
                }
                Some("discretize_with") => {
                    let (m, mut ws) = (model(), Box::new(g::Workspace::new()));
                    return Some(Box::new(move || {
                        let d = m.discretize_with(black_box(1e-3), &mut ws).expect("zoh");
                        assert!((d.phi[0][0] - g::PHI[0][0]).abs() < $tol);
                        black_box(&d);
                    }));
                }
                _ => {}
            }
        }};
    }
    match name {
        "empty" => return Some(Box::new(|| {})),
        "big 8 KiB" => return Some(Box::new(big::<{ 8 * KIB }>)),
        "big 40 KiB" => return Some(Box::new(big::<{ 40 * KIB }>)),
        "fcm_nonlinear new and steps" => {
            return Some(Box::new(|| {
                use generated::fcm_nonlinear as g;
                let model = g::Model::new(black_box(&g::Params::DEFAULT)).expect("model");
                let mut x = [0.0; g::STATES];
                for _ in 0..100 {
                    x = model.rk4_step(&x, black_box(&[-0.1, -0.1, 0.0, 0.0]), 1e-3);
                }
                assert!(model.outputs(&x, &[-0.1, -0.1, 0.0, 0.0])[7] >= 0.0);
            }))
        }
        "fcm_nonlinear::f32 new and steps" => {
            return Some(Box::new(|| {
                use generated::fcm_nonlinear::f32 as g;
                let model = g::Model::new(black_box(&g::Params::DEFAULT)).expect("model");
                let mut x = [0.0; generated::fcm_nonlinear::STATES];
                for _ in 0..100 {
                    x = model.rk4_step(&x, black_box(&[-0.1, -0.1, 0.0, 0.0]), 1e-3);
                }
                assert!(model.outputs(&x, &[-0.1, -0.1, 0.0, 0.0])[7] >= 0.0);
            }))
        }
        "qcm_tyre_damping discretize_held" => {
            use generated::qcm_tyre_damping as g;
            let m = Box::new(g::Model::new(&g::Params::DEFAULT).expect("model"));
            return Some(Box::new(move || {
                black_box(m.discretize_held(black_box(1e-3)).expect("held"));
            }));
        }
        "qcm_tyre_damping::f32 discretize_held" => {
            use generated::qcm_tyre_damping::f32 as g;
            let m = Box::new(g::Model::new(&g::Params::DEFAULT).expect("model"));
            return Some(Box::new(move || {
                black_box(m.discretize_held(black_box(1e-3)).expect("held"));
            }));
        }
        _ => {}
    }
    discretisations!("fcm", generated::fcm, 1e-12);
    discretisations!("fcm_two_bars", generated::fcm_two_bars, 1e-12);
    discretisations!("bcm_front_reference", generated::bcm_front_reference, 1e-12);
    discretisations!("fcm_nonlinear", generated::fcm_nonlinear, 1e-12);
    discretisations!("fcm::f32", generated::fcm::f32, 1e-5);
    discretisations!("fcm_two_bars::f32", generated::fcm_two_bars::f32, 1e-5);
    discretisations!(
        "bcm_front_reference::f32",
        generated::bcm_front_reference::f32,
        1e-5
    );
    discretisations!("fcm_nonlinear::f32", generated::fcm_nonlinear::f32, 1e-5);
    None
}

/// The child's side: runs the trial named in [`TRIAL`] under its depth and exits, 0 (with
/// [`RETURNED`] printed) when the call returned, 3 when it failed otherwise; an overflow
/// aborts. In a normal run (no [`TRIAL`]) it checks the frame of `eat` is a frame.
#[test]
fn trial_in_a_child_process() {
    let Ok(spec) = std::env::var(TRIAL) else {
        let f = frame();
        assert!((64..1024).contains(&f), "a frame of eat is {f} bytes");
        return;
    };
    let (name, depth) = spec.rsplit_once(' ').expect("NAME DEPTH");
    let depth: usize = depth.parse().expect("a depth");
    let call = calls(name).unwrap_or_else(|| panic!("no call named `{name}`"));
    let ran = std::thread::Builder::new()
        .stack_size(THREAD)
        .spawn(move || {
            eat(depth, &mut Some(call));
        })
        .expect("spawn")
        .join();
    if ran.is_ok() {
        println!("{RETURNED}");
        std::process::exit(0);
    }
    std::process::exit(3);
}

/// Whether the call returns under `depth` frames of [`eat`] (in a child process).
fn returns(name: &str, depth: usize) -> bool {
    let out = Command::new(std::env::current_exe().expect("the test binary"))
        .args([
            "trial_in_a_child_process",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(TRIAL, format!("{name} {depth}"))
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .expect("run the test binary");
    let said = String::from_utf8_lossy(&out.stdout).contains(RETURNED);
    match out.status.code() {
        Some(0) if said => true,
        Some(0) => panic!("the child did not run the trial `{name}`"),
        Some(c) => panic!("`{name}` failed in its child (exit {c}), not by overflow"),
        // Killed by a signal: the overflow's abort.
        None => false,
    }
}

/// The deepest recursion under which the call returns.
fn deepest(name: &str) -> usize {
    let (mut lo, mut hi) = (0, THREAD / frame() + 1);
    assert!(returns(name, lo), "`{name}` overflows {THREAD} bytes");
    assert!(
        !returns(name, hi),
        "`{name}` returns under more than its whole thread"
    );
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if returns(name, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The call's measured stack use in bytes (to one frame of [`eat`]).
fn stack_use(name: &str) -> usize {
    static EMPTY: OnceLock<usize> = OnceLock::new();
    let empty = *EMPTY.get_or_init(|| deepest("empty"));
    empty.saturating_sub(deepest(name)) * frame()
}

/// The calls of `names` whose measured use exceeds `budget`, with their uses; each use is
/// printed (`--nocapture` shows them).
fn over_budget(names: &[&str], budget: usize) -> Vec<(String, usize)> {
    let mut over = Vec::new();
    for name in names {
        let used = stack_use(name);
        eprintln!(
            "{name:45} {used:>6} bytes (budget {budget}, frame {})",
            frame()
        );
        if used > budget {
            over.push((name.to_string(), used));
        }
    }
    over
}

fn discretisations(model: &str) -> [String; 3] {
    ["discretize", "rk4_discretize", "discretize_with"].map(|f| format!("{model} {f}"))
}

fn assert_within(models: &[&str], budget: usize) {
    let names: Vec<String> = models.iter().flat_map(|m| discretisations(m)).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let over = over_budget(&names, budget);
    assert!(over.is_empty(), "over {budget} bytes of stack: {over:?}");
}

/// The measurer finds a frame of a known size to within its accuracy, and a call over its
/// budget is reported: the checks below can fail.
#[test]
fn measurer_sees_a_large_frame() {
    let f = frame();
    for (name, n) in [("big 8 KiB", 8 * KIB), ("big 40 KiB", 40 * KIB)] {
        let used = stack_use(name);
        // One frame of bisection either way, and the call's own few words.
        assert!(
            (n - f..=n + f + 256).contains(&used),
            "{name}: measured {used} bytes"
        );
    }
    let over = over_budget(&["big 8 KiB", "big 40 KiB"], 32 * KIB);
    assert_eq!(over.len(), 1, "{over:?}");
    assert_eq!(over[0].0, "big 40 KiB");
}

#[test]
fn full_car_discretisations_fit_in_32_kib_in_f64() {
    assert_within(
        &[
            "fcm",
            "fcm_two_bars",
            "bcm_front_reference",
            "fcm_nonlinear",
        ],
        32 * KIB,
    );
}

#[test]
fn full_car_discretisations_fit_in_16_kib_in_f32() {
    assert_within(
        &[
            "fcm::f32",
            "fcm_two_bars::f32",
            "bcm_front_reference::f32",
            "fcm_nonlinear::f32",
        ],
        16 * KIB,
    );
}

/// The nonlinear full car's `Model::new` (with the static equilibrium's elimination) and
/// 100 RK4 steps, the model on the stack, within 8 KiB in `f64` (measured 6,944 B, and
/// 7,504 B in another build of this file: the closure's code is part of what is measured).
#[test]
fn nonlinear_model_and_steps_fit_in_8_kib_in_f64() {
    let over = over_budget(&["fcm_nonlinear new and steps"], 8 * KIB);
    assert!(over.is_empty(), "over 8 KiB: {over:?}");
}

/// The same in `f32` within 6 KiB (measured 5,712 B, and 4,592 B in another build;
/// `Model::new` alone 4,256 B, one `rk4_step` 2,128 B). The budget was 4 KiB until the
/// stack was measured (issue 23): that claim never held, the old test's 4 KiB thread was
/// rounded up by glibc.
#[test]
fn nonlinear_model_and_steps_fit_in_6_kib_in_f32() {
    let over = over_budget(&["fcm_nonlinear::f32 new and steps"], 6 * KIB);
    assert!(over.is_empty(), "over 6 KiB: {over:?}");
}

#[test]
fn held_discretisation_fits_too() {
    let over = over_budget(&["qcm_tyre_damping::f32 discretize_held"], 16 * KIB);
    assert!(over.is_empty(), "over 16 KiB: {over:?}");
    let over = over_budget(&["qcm_tyre_damping discretize_held"], 32 * KIB);
    assert!(over.is_empty(), "over 32 KiB: {over:?}");
}
