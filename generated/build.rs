//! Runs codegen over every `models/*.sprung` file (sorted by file name) and writes one
//! module per model to `OUT_DIR`, plus `models.rs`, the index `src/lib.rs` includes. Files
//! are rewritten only when their content changed, so that a rebuild does not recompile
//! consumers needlessly.

use std::path::{Path, PathBuf};

fn write_if_changed(path: &Path, text: &str) {
    if std::fs::read_to_string(path).ok().as_deref() == Some(text) {
        return;
    }
    if let Err(e) = std::fs::write(path, text) {
        panic!("cannot write {}: {e}", path.display());
    }
}

fn main() {
    let manifest =
        PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR"));
    let models = manifest.join("../models");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", models.display());
    let mut files: Vec<PathBuf> = std::fs::read_dir(&models)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", models.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "sprung"))
        .collect();
    files.sort();
    let mut index = Vec::new();
    for path in &files {
        println!("cargo:rerun-if-changed={}", path.display());
        // Errors name the file, line and column, like the CLI's.
        let model = model_dsl::load(path).unwrap_or_else(|d| panic!("\n{}", d.render()));
        let d = codegen::derive(&model).unwrap_or_else(|e| panic!("\n{e}"));
        let text = codegen::emit::module(&d, &codegen::emit::Options::default())
            .unwrap_or_else(|e| panic!("\n{}: error: {e}", path.display()));
        let name = codegen::emit::module_name(&d).unwrap_or_else(|e| panic!("\n{e}"));
        let file = format!("{name}.rs");
        write_if_changed(&out.join(&file), &text);
        index.push((name, model.doc.clone(), file));
    }
    index.sort();
    if let Some(w) = index.windows(2).find(|w| w[0].0 == w[1].0) {
        panic!(
            "two model files declare the model name `{}`: expected unique names",
            w[0].0
        );
    }
    let text = codegen::emit::index(&index).unwrap_or_else(|e| panic!("\n{e}"));
    write_if_changed(&out.join("models.rs"), &text);
    if std::env::var_os("CARGO_FEATURE_FIXTURES").is_some() {
        write_if_changed(
            &out.join("fixture_coupled_fcm.rs"),
            &coupled_fixture(&models),
        );
        for name in ["clash", "free"] {
            let path = manifest.join(format!("fixtures/{name}.sprung"));
            println!("cargo:rerun-if-changed={}", path.display());
            let model = model_dsl::load(&path).unwrap_or_else(|d| panic!("\n{}", d.render()));
            let d = codegen::derive(&model).unwrap_or_else(|e| panic!("\n{e}"));
            let text = codegen::emit::module(&d, &codegen::emit::Options::default())
                .unwrap_or_else(|e| panic!("\n{e}"));
            write_if_changed(&out.join(format!("fixture_{name}.rs")), &text);
        }
    }
}

/// The full car with a mass matrix that is not diagonal (`M[0][3] = M[3][0] = mf/10`), so
/// that the tests exercise the emitted fixed-size Cholesky solve, which no model file needs
/// yet (the DSL's bodies are described at their centres of gravity).
fn coupled_fixture(models: &Path) -> String {
    let model =
        model_dsl::load(&models.join("fcm.sprung")).unwrap_or_else(|d| panic!("\n{}", d.render()));
    let mut d = codegen::derive(&model).unwrap_or_else(|e| panic!("\n{e}"));
    let mf = model.param_index("mf").expect("fcm has mf");
    let tenth = model_dsl::Rational::new(1, 10).expect("1/10");
    let e = codegen::Expr::param(mf)
        .and_then(|x| x.scale(tenth))
        .expect("mf/10");
    *d.m.at(0, 3) = e.clone();
    *d.m.at(3, 0) = e;
    codegen::emit::module(&d, &codegen::emit::Options::default())
        .unwrap_or_else(|e| panic!("\nfixture: {e}"))
}
