//! Writes the fixture the glue is checked against: the emitted `f64` module and the FMU
//! constants of `models/qcm-tyre-damping.sprung` (road velocities, so the held form), as
//! `sprung_fmu::parts` makes them for an export, into `OUT_DIR/model.rs` and
//! `OUT_DIR/constants.rs`.

use std::path::PathBuf;

fn main() {
    if let Err(e) = run() {
        eprintln!("{e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let var = |n: &str| {
        std::env::var_os(n)
            .map(PathBuf::from)
            .ok_or_else(|| format!("error: {n} is not set: expected to run as a build script"))
    };
    let manifest = var("CARGO_MANIFEST_DIR")?;
    let out = var("OUT_DIR")?;
    let file = manifest.join("../../models/qcm-tyre-damping.sprung");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", file.display());
    let model = sprung_dsl::load(&file).map_err(|e| e.to_string())?;
    let p = sprung_fmu::parts(&model, &sprung_fmu::Options::default())
        .map_err(|e| format!("{}: {e}", file.display()))?;
    for (name, text) in [("model.rs", &p.module), ("constants.rs", &p.constants)] {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
