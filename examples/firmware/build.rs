//! Compiles `models/truck.sprung` into `$OUT_DIR/truck.rs` at a 2 ms sample time (a 500 Hz
//! control loop). A model error fails the build with its `file:line:col` message.

fn main() {
    let result = sprung_build::Config::new()
        .sample_time(0.002)
        .compile(&["models/truck.sprung"]);
    if let Err(e) = result {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
