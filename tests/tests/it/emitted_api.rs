//! The emitted API as a firmware engineer reads it: the index constants (`state::XS_DOT`,
//! `output::SEAT_ACC`) against the name lists, name collisions told apart in a compiled
//! module, `Params::validate` against the model file's checks (`Model::check_values`, what
//! `sprung --set` refuses), the two error types, the held discretisation's road-velocity
//! impulse, and the page `docs/emitted-api.md`, whose examples are compiled and run.

use crate::common::{model_path, root, scratch};

/// `(constant, value, doc)` of the index module `module` in an emitted text, in order.
fn index_module(text: &str, module: &str) -> Vec<(String, usize, String)> {
    let open = format!("\npub mod {module} {{\n");
    let Some(start) = text.find(&open) else {
        return Vec::new();
    };
    let body = &text[start + open.len()..];
    let body = &body[..body.find("\n}\n").unwrap_or(body.len())];
    let mut out = Vec::new();
    let mut doc = String::new();
    for line in body.lines().map(str::trim) {
        if let Some(d) = line.strip_prefix("///") {
            doc.push_str(d.trim());
        } else if let Some(rest) = line.strip_prefix("pub const ") {
            let (name, value) = rest.split_once(": usize = ").unwrap();
            let value = value.trim_end_matches(';').parse().unwrap();
            out.push((name.to_string(), value, std::mem::take(&mut doc)));
        }
    }
    out
}

/// A `&[&str]` constant of an emitted text.
fn name_list(text: &str, konst: &str) -> Vec<String> {
    let open = format!("pub const {konst}: &[&str] = &[");
    let start = text.find(&open).unwrap() + open.len();
    let body = &text[start..start + text[start..].find("];").unwrap()];
    body.split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// Every bundled model: each index constant is the position of its name in the name list
/// of its vector, in order, its doc starts with that name and a unit, and no two
/// constants of one module share a name.
#[test]
fn index_constants_are_the_positions_in_the_name_lists() {
    assert_eq!(generated::SOURCES.len(), 12);
    for (model, text) in generated::SOURCES {
        let inputs = name_list(text, "INPUT_NAMES");
        let held: Vec<String> = inputs
            .iter()
            .filter(|n| !n.ends_with('\''))
            .cloned()
            .collect();
        let has_held = inputs.len() != held.len();
        for (module, list) in [
            ("state", name_list(text, "STATE_NAMES")),
            ("input", inputs.clone()),
            ("held_input", if has_held { held } else { Vec::new() }),
            ("output", name_list(text, "OUTPUT_NAMES")),
            ("param", name_list(text, "PARAMETER_NAMES")),
        ] {
            let consts = index_module(text, module);
            assert_eq!(consts.len(), list.len(), "{model}::{module}");
            let mut seen = std::collections::BTreeSet::new();
            for (i, ((konst, value, doc), name)) in consts.iter().zip(&list).enumerate() {
                assert_eq!(*value, i, "{model}::{module}::{konst}");
                assert!(
                    seen.insert(konst.clone()),
                    "{model}::{module}::{konst} twice"
                );
                assert!(
                    doc.starts_with(&format!("`{name}`, ")),
                    "{model}::{module}::{konst}: {doc}"
                );
                let plain = sprung_codegen::emit::api::screaming(name.trim_end_matches('\''));
                let want = if name.ends_with('\'') {
                    format!("{plain}_DOT")
                } else {
                    plain
                };
                assert_eq!(*konst, want, "{model}::{module}");
            }
        }
    }
    // And as a firmware crate uses them.
    use generated::{fcm_nonlinear, qcm, qcm_tyre_damping as qtd};
    assert_eq!(qcm::state::XU_DOT, 3);
    assert_eq!(qcm::OUTPUT_NAMES[qcm::output::BODY_ACC], "body_acc");
    assert_eq!(qtd::INPUT_NAMES[qtd::input::Y_DOT], "y'");
    assert_eq!(qtd::held_input::Y, 0);
    assert_eq!(qcm::PARAMETER_NAMES[qcm::param::KT], "kt");
    // `kr` and `kR` (the rear spring and the rear anti-roll bar): `KR` and `K_R`.
    assert_eq!(
        generated::fcm::PARAMETER_NAMES[generated::fcm::param::K_R],
        "kR"
    );
    assert_eq!(
        generated::fcm::PARAMETER_NAMES[generated::fcm::param::KR],
        "kr"
    );
    let mut p = qcm::Params::DEFAULT.to_array();
    p[qcm::param::KS] = 30000.0;
    assert_eq!(qcm::Params::from_array(p).ks, 30000.0);
    assert_eq!(
        fcm_nonlinear::NONLINEAR_ELEMENT_COUNT,
        fcm_nonlinear::NONLINEAR_ELEMENTS.len()
    );
}

/// Runs `rustc` on `main` (a program) with `OUT_DIR` set to `out_dir`, warnings denied,
/// then the program: `Err` with the compiler's or the program's output on failure.
fn compile_and_run(dir: &std::path::Path, name: &str, main: &str) -> Result<(), String> {
    let src = dir.join(format!("{name}.rs"));
    std::fs::write(&src, main).unwrap();
    let exe = dir.join(format!("{name}.bin"));
    let out = crate::emit_compile::rustc()
        .args(["--edition", "2021", "--crate-type", "bin", "-D", "warnings"])
        .args(["--crate-name", name])
        .arg("-o")
        .arg(&exe)
        .arg(&src)
        .env("OUT_DIR", dir)
        .output()
        .expect("rustc runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() || !stderr.trim().is_empty() {
        return Err(format!("does not compile cleanly:\n{stderr}"));
    }
    let run = std::process::Command::new(&exe).output().expect("runs");
    if !run.status.success() {
        return Err(format!(
            "fails:\n{}{}",
            String::from_utf8_lossy(&run.stdout),
            String::from_utf8_lossy(&run.stderr)
        ));
    }
    Ok(())
}

/// Names that meet in upper case are told apart by `_2`, `_3`, ... in order, and the
/// module compiles with every constant where the rule puts it.
#[test]
fn colliding_names_get_distinct_constants_in_order() {
    let dir = scratch("emitted-api", "collide");
    let src = "model collide;\nparam m: kg = 1;\nparam M: kg = 2;\nparam k: N/m = 100;\nmass x = m;\nmass X = M;\nmass x_dot = m;\nroad y;\ntyre t1: x -- y = k;\ntyre t2: X -- y = k;\ntyre t3: x_dot -- y = k;\noutput acc = accel(x);\noutput ACC = accel(X);\n";
    let model = sprung_dsl::parse(src, "collide.sprung").unwrap();
    let ir = sprung_codegen::lower(&model).unwrap();
    let text =
        sprung_codegen::emit::module(&ir, &sprung_codegen::emit::Options::default()).unwrap();
    std::fs::write(dir.join("collide.rs"), &text).unwrap();
    let main = r#"mod collide {
    include!(concat!(env!("OUT_DIR"), "/collide.rs"));
}
use collide::{output, param, state};
fn main() {
    // Coordinates x, X, x_dot, then their rates x', X', x_dot'.
    assert_eq!(
        [state::X, state::X_2, state::X_DOT, state::X_DOT_2, state::X_DOT_3, state::X_DOT_DOT],
        [0, 1, 2, 3, 4, 5]
    );
    assert_eq!(collide::STATE_NAMES[state::X_DOT_2], "x'");
    assert_eq!([param::M, param::M_2, param::K], [0, 1, 2]);
    assert_eq!([output::ACC, output::ACC_2], [0, 1]);
}
"#;
    compile_and_run(&dir, "collide_main", main).unwrap();
    // The doc of a renamed constant says why.
    let consts = index_module(&text, "state");
    assert!(consts[1].2.contains("an earlier name is `X`"), "{consts:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

macro_rules! validate_matches_check_values {
    ($test:ident, $module:ident, $file:literal) => {
        /// For every base parameter and a value that breaks some rule (not finite,
        /// negative, zero), `Params::validate` refuses exactly when the model file's checks
        /// (`Model::check_values`, what `sprung --set` refuses) do, in both precisions.
        #[test]
        fn $test() {
            use generated::$module as g;
            let model = sprung_dsl::load(&model_path($file)).unwrap();
            assert!(g::Params::DEFAULT.validate().is_ok());
            let mut refused = 0;
            for (i, name) in g::PARAMETER_NAMES.iter().enumerate() {
                for bad in [f64::NAN, f64::INFINITY, -1.0, 0.0, -1e-3] {
                    let mut params = model.params.clone();
                    let k = model.param_index(name).unwrap();
                    params[k].kind = sprung_dsl::ParamKind::Base { default: bad };
                    let values = sprung_dsl::default_values(&params, &model.derived_order);
                    let want = model.check_values(&values).is_ok();
                    let mut p = g::Params::DEFAULT.to_array();
                    p[i] = bad;
                    let got = g::Params::from_array(p).validate();
                    assert_eq!(got.is_ok(), want, "{name} = {bad}: {got:?}");
                    let mut p32 = g::f32::Params::DEFAULT.to_array();
                    p32[i] = bad as f32;
                    let got32 = g::f32::Params::from_array(p32).validate();
                    assert_eq!(got32.is_ok(), want, "f32 {name} = {bad}: {got32:?}");
                    if let Err(e) = got {
                        refused += 1;
                        // A parameter error is a `core::error::Error` with a message.
                        let e: &dyn core::error::Error = &e;
                        assert!(!e.to_string().is_empty());
                    }
                }
            }
            assert!(refused >= g::PARAMETERS, "{refused} refusals");
        }
    };
}

validate_matches_check_values!(validate_bcm, bcm, "bcm.sprung");
validate_matches_check_values!(
    validate_bcm_front_reference,
    bcm_front_reference,
    "bcm-front-reference.sprung"
);
validate_matches_check_values!(validate_fcm, fcm, "fcm.sprung");
validate_matches_check_values!(validate_fcm_no_bar, fcm_no_bar, "fcm-no-bar.sprung");
validate_matches_check_values!(validate_fcm_two_bars, fcm_two_bars, "fcm-two-bars.sprung");
validate_matches_check_values!(
    validate_fcm_nonlinear,
    fcm_nonlinear,
    "fcm-nonlinear.sprung"
);
validate_matches_check_values!(validate_hcm, hcm, "hcm.sprung");
validate_matches_check_values!(
    validate_hcm_simple_bar,
    hcm_simple_bar,
    "hcm-simple-bar.sprung"
);
validate_matches_check_values!(validate_qcm, qcm, "qcm.sprung");
validate_matches_check_values!(validate_qcm_active, qcm_active, "qcm-active.sprung");
validate_matches_check_values!(
    validate_qcm_nonlinear,
    qcm_nonlinear,
    "qcm-nonlinear.sprung"
);
validate_matches_check_values!(
    validate_qcm_tyre_damping,
    qcm_tyre_damping,
    "qcm-tyre-damping.sprung"
);

/// The discretisations refuse a sample time with `DiscretizationError`, apart from the
/// parameter errors, and both are `core::error::Error`.
#[test]
fn discretization_errors_are_their_own_type() {
    use generated::qcm_tyre_damping as g;
    let m = g::Model::new(&g::Params::DEFAULT).unwrap();
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(
            m.discretize(dt).unwrap_err(),
            g::DiscretizationError::InvalidSampleTime
        );
        assert_eq!(
            m.rk4_discretize(dt).unwrap_err(),
            g::DiscretizationError::InvalidSampleTime
        );
        assert_eq!(
            m.discretize_held(dt).unwrap_err(),
            g::DiscretizationError::InvalidSampleTime
        );
    }
    // A stable model's zero-order hold stays finite at any sample time; with a negative
    // damping (allowed, as `sprung` allows it) the model is unstable and a long sample time
    // overflows.
    assert!(m.discretize(1e300).is_ok());
    let unstable = g::Model::new(&g::Params {
        cs: -1500.0,
        ..g::Params::DEFAULT
    })
    .unwrap();
    assert_eq!(
        unstable.discretize(1e6).unwrap_err(),
        g::DiscretizationError::NonFinite
    );
    assert_eq!(
        unstable.discretize_held(1e6).unwrap_err(),
        g::DiscretizationError::NonFinite
    );
    let e: Box<dyn std::error::Error> = Box::new(g::DiscretizationError::NonFinite);
    assert!(e.to_string().contains("sample time"), "{e}");
    let p: Box<dyn std::error::Error> = Box::new(g::ParamError::SingularMass);
    assert!(p.to_string().contains("mass matrix"), "{p}");
}

/// The peak body acceleration of `qcm-tyre-damping` after a 5 cm road step at `dt`, stepped
/// by `discretize` with `y' = 0` and by `discretize_held`.
fn step_peaks(dt: f64) -> (f64, f64) {
    use generated::qcm_tyre_damping as g;
    let m = g::Model::new(&g::Params::DEFAULT).unwrap();
    let (zoh, held) = (m.discretize(dt).unwrap(), m.discretize_held(dt).unwrap());
    let u = [0.05, 0.0];
    let w = [0.05];
    let (mut x, mut xt) = ([0.0; g::STATES], [0.0; g::STATES]);
    let (mut peak_zero, mut peak_held) = (0.0f64, 0.0f64);
    for _ in 0..(1.0 / dt).round() as usize {
        x = zoh.step(&x, &u);
        xt = held.step(&xt, &w);
        let y = m.outputs(&x, &u)[g::output::BODY_ACC];
        let xh = held.physical_state(&xt, &w);
        let yh = m.outputs(&xh, &g::HeldDiscrete::full_input(&w))[g::output::BODY_ACC];
        peak_zero = peak_zero.max(y.abs());
        peak_held = peak_held.max(yh.abs());
    }
    (peak_zero, peak_held)
}

/// The README's and the page's figure: stepping `discretize` with `y' = 0` loses the road
/// velocity's impulse, at every sample time (it is an impulse, not a discretisation error);
/// the held form converges as the sample time shrinks.
#[test]
fn the_held_form_keeps_the_road_velocity_impulse() {
    let (zero, held) = step_peaks(1e-3);
    let (zero_fine, held_fine) = step_peaks(1e-4);
    // Measured: 6.075 m/s² with `y' = 0` at 1 ms and at 0.1 ms, 6.108 m/s² held.
    assert_eq!(
        (format!("{zero:.3}"), format!("{held:.3}")),
        ("6.075".to_string(), "6.108".to_string())
    );
    // The held form converges; `y' = 0` converges too, to the wrong number.
    assert!(
        (held - held_fine).abs() < 1e-4 * held_fine,
        "{held} {held_fine}"
    );
    assert!(
        (zero - zero_fine).abs() < 1e-4 * zero_fine,
        "{zero} {zero_fine}"
    );
    assert!(
        held_fine - zero_fine > 0.004 * held_fine,
        "{zero_fine} {held_fine}"
    );
}

/// `docs/emitted-api.md`: every ` ```rust ` block is a complete program that includes
/// bundled models from `OUT_DIR` as a firmware crate does; each is compiled with warnings
/// denied and run (its assertions are the page's claims). A ` ```rust,ignore ` block is a
/// build script or a manifest fragment shown from `examples/firmware/`, and must be there
/// verbatim.
#[test]
fn the_emitted_api_page_compiles_and_runs() {
    let page = std::fs::read_to_string(root().join("docs/emitted-api.md")).unwrap();
    let dir = scratch("emitted-api", "page");
    for (name, text) in generated::SOURCES {
        std::fs::write(dir.join(format!("{name}.rs")), text).unwrap();
    }
    let firmware = [
        std::fs::read_to_string(root().join("examples/firmware/build.rs")).unwrap(),
        std::fs::read_to_string(root().join("examples/firmware/src/lib.rs")).unwrap(),
    ];
    let (mut run, mut shown) = (0, 0);
    let mut lines = page.lines();
    while let Some(l) = lines.next() {
        let Some(lang) = l.strip_prefix("```") else {
            continue;
        };
        let body: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
        let body = body.join("\n") + "\n";
        match lang.trim() {
            "rust" => {
                assert!(body.contains("fn main()"), "a block is no program:\n{body}");
                compile_and_run(&dir, &format!("example{run}"), &body)
                    .unwrap_or_else(|e| panic!("docs/emitted-api.md, example {run}: {e}\n{body}"));
                run += 1;
            }
            "rust,ignore" => {
                assert!(
                    firmware.iter().any(|f| f.contains(&body)),
                    "docs/emitted-api.md shows code that is not in examples/firmware:\n{body}"
                );
                shown += 1;
            }
            _ => {}
        }
    }
    assert!(run >= 4 && shown >= 1, "{run} examples run, {shown} shown");
    let _ = std::fs::remove_dir_all(&dir);
}
