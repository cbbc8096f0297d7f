//! The model file of this crate, compiled by the packaged `sprung-build` into `$OUT_DIR`.

fn main() {
    if let Err(e) = sprung_build::compile(&["models/bounce.sprung"]) {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
