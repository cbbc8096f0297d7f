//! Measures the stack each public function of a generated module needs. On a thread of
//! 512 KiB, a recursion of frames of known size eats the stack before the call; the
//! deepest recursion under which the call still succeeds, against that of an empty call,
//! gives the call's stack use to one frame (about 300 bytes). Each trial runs in a child
//! process, since an overflow aborts. Run with
//! `cargo run --release -p generated --example stack_use`.

use std::hint::black_box;
use std::process::Command;

fn call(name: &str) {
    use generated::fcm;
    let p = fcm::Params::DEFAULT;
    let p32 = fcm::f32::Params::DEFAULT;
    let m = fcm::Model::new(&p).unwrap();
    let m32 = fcm::f32::Model::new(&p32).unwrap();
    let x = [0.0; fcm::STATES];
    let u = [0.01; fcm::INPUTS];
    let (x32, u32_) = ([0.0f32; fcm::STATES], [0.01f32; fcm::INPUTS]);
    let f: Box<dyn FnOnce() + Send> = match name {
        "empty" => Box::new(|| {}),
        "new" => Box::new(move || {
            let _ = black_box(fcm::Model::new(black_box(&p)));
        }),
        "derivative" => Box::new(move || {
            let _ = black_box(m.derivative(&x, &u));
        }),
        "outputs" => Box::new(move || {
            let _ = black_box(m.outputs(&x, &u));
        }),
        "rk4_step" => Box::new(move || {
            let _ = black_box(m.rk4_step(&x, &u, 1e-3));
        }),
        "discretize" => Box::new(move || {
            let _ = black_box(m.discretize(black_box(1e-3)));
        }),
        "rk4_discretize" => Box::new(move || {
            let _ = black_box(m.rk4_discretize(black_box(1e-3)));
        }),
        "step" => Box::new(move || {
            let _ = black_box(fcm::DISCRETE.step(&x, &u));
        }),
        "validate" => Box::new(move || {
            let _ = black_box(p.validate());
        }),
        "state_matrix" => Box::new(move || {
            let _ = black_box(m.state_matrix());
        }),
        "f32 new" => Box::new(move || {
            let _ = black_box(fcm::f32::Model::new(black_box(&p32)));
        }),
        "f32 rk4_step" => Box::new(move || {
            let _ = black_box(m32.rk4_step(&x32, &u32_, 1e-3));
        }),
        "f32 discretize" => Box::new(move || {
            let _ = black_box(m32.discretize(black_box(1e-3)));
        }),
        "f32 rk4_discretize" => Box::new(move || {
            let _ = black_box(m32.rk4_discretize(black_box(1e-3)));
        }),
        "f32 step" => Box::new(move || {
            let _ = black_box(fcm::f32::DISCRETE.step(&x32, &u32_));
        }),
        other => panic!("unknown function {other}"),
    };
    f();
}

const NAMES: &[&str] = &[
    "empty",
    "new",
    "validate",
    "derivative",
    "outputs",
    "rk4_step",
    "step",
    "state_matrix",
    "discretize",
    "rk4_discretize",
    "f32 new",
    "f32 rk4_step",
    "f32 step",
    "f32 discretize",
    "f32 rk4_discretize",
];

const STACK: usize = 512 * 1024;

/// Eats `depth` frames of stack, then calls `f`; returns the frame size in bytes.
#[inline(never)]
fn eat(depth: usize, f: &mut Option<Box<dyn FnOnce() + Send>>) -> usize {
    let buf = [0u8; 256];
    black_box(&buf);
    let here = &buf as *const u8 as usize;
    if depth == 0 {
        if let Some(f) = f.take() {
            f();
        }
        return 0;
    }
    let below = eat_addr(depth - 1, f);
    black_box(here.abs_diff(below))
}

#[inline(never)]
fn eat_addr(depth: usize, f: &mut Option<Box<dyn FnOnce() + Send>>) -> usize {
    let buf = [0u8; 256];
    black_box(&buf);
    let here = &buf as *const u8 as usize;
    eat(depth, f);
    here
}

fn fits(name: &str, depth: usize) -> bool {
    let exe = std::env::current_exe().unwrap();
    Command::new(exe)
        .args(["child", name, &depth.to_string()])
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 4 && args[1] == "child" {
        let name = args[2].clone();
        let depth: usize = args[3].parse().unwrap();
        let t = std::thread::Builder::new()
            .stack_size(STACK)
            .spawn(move || {
                let mut f: Option<Box<dyn FnOnce() + Send>> = Some(Box::new(move || call(&name)));
                eat(depth, &mut f);
            })
            .unwrap();
        std::process::exit(if t.join().is_ok() { 0 } else { 1 });
    }
    // The deepest recursion under which the call fits.
    let deepest = |name: &str| {
        let (mut lo, mut hi) = (0usize, STACK / 256);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if fits(name, mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let frame = {
        let mut f: Option<Box<dyn FnOnce() + Send>> = None;
        // Per step of depth: one frame of `eat` and one of `eat_addr`, alike.
        2 * eat(2, &mut f)
    };
    let base = deepest("empty");
    println!(
        "fcm on {}: stack use beyond an empty call, to one frame ({frame} bytes)",
        std::env::consts::ARCH
    );
    for name in &NAMES[1..] {
        let d = deepest(name);
        println!("{name:20} {:>6} bytes", base.saturating_sub(d) * frame);
    }
}
