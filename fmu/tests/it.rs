//! The model descriptions of every bundled model (well-formed, every base parameter a
//! tunable parameter with its unit and doc, a consistent ModelStructure), and a build of the
//! binary whose exports are every function of the FMI headers.

use std::collections::BTreeSet;
use std::path::PathBuf;

use sprung_dsl::ParamKind;
use sprung_fmu::{Fmi, Options};

/// Every bundled model, linear and nonlinear.
fn models() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sprung"))
        .collect();
    v.sort();
    assert!(v.len() >= 10, "{} models", v.len());
    v
}

fn load(name: &str) -> sprung_dsl::Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name);
    sprung_dsl::load(&p).unwrap()
}

fn parts(m: &sprung_dsl::Model, fmi: Fmi) -> sprung_fmu::Parts {
    sprung_fmu::parts(
        m,
        &Options {
            fmi,
            ..Options::default()
        },
    )
    .unwrap()
}

/// The attribute of a node, or a panic naming it.
fn attr<'a>(n: roxmltree::Node<'a, '_>, a: &str) -> &'a str {
    n.attribute(a)
        .unwrap_or_else(|| panic!("<{}> has no {a}", n.tag_name().name()))
}

fn children<'a, 'i>(
    n: roxmltree::Node<'a, 'i>,
    tag: &'a str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> + 'a {
    n.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

/// A nonlinear model exports: its switching functions are event indicators (FMI 3.0
/// `EventIndicator` variables, FMI 2.0 `numberOfEventIndicators`), one per law (a table's
/// inner knots), no directional derivatives are claimed, every row depends on every state
/// and input, and the FMU state can be got and set; the constants call the emitted
/// `Model::switches`.
#[test]
fn nonlinear_models_have_event_indicators_and_no_jacobians() {
    for (name, switches) in [("qcm-nonlinear.sprung", 4), ("fcm-nonlinear.sprung", 16)] {
        let m = load(name);
        let p3 = parts(&m, Fmi::V3);
        let doc = roxmltree::Document::parse(&p3.model_description).unwrap();
        let root = doc.root_element();
        let me = children(root, "ModelExchange").next().unwrap();
        assert_eq!(attr(me, "providesDirectionalDerivatives"), "false");
        assert_eq!(attr(me, "canGetAndSetFMUState"), "true");
        let structure = children(root, "ModelStructure").next().unwrap();
        let indicators: Vec<_> = children(structure, "EventIndicator").collect();
        assert_eq!(indicators.len(), switches, "{name}");
        let vars: Vec<_> =
            children(children(root, "ModelVariables").next().unwrap(), "Float64").collect();
        for e in &indicators {
            let vr = attr(*e, "valueReference");
            let v = vars
                .iter()
                .find(|v| attr(**v, "valueReference") == vr)
                .unwrap();
            assert_eq!(attr(*v, "causality"), "local", "{name}");
        }
        let inputs_and_states = vars
            .iter()
            .filter(|v| {
                v.attribute("causality") == Some("input")
                    || v.attribute("derivative").is_none()
                        && v.attribute("initial") == Some("exact")
            })
            .count();
        for o in children(structure, "Output") {
            assert_eq!(
                attr(o, "dependencies").split(' ').count(),
                inputs_and_states,
                "{name}"
            );
        }
        assert!(p3
            .constants
            .contains(&format!("pub const SWITCHES: usize = {switches};")));
        assert!(p3.constants.contains("m.switches(x, u)"));
        assert!(p3.constants.contains("pub const NONLINEAR: bool = true;"));
        let p2 = parts(&m, Fmi::V2);
        assert!(p2
            .model_description
            .contains(&format!("numberOfEventIndicators=\"{switches}\"")));
        assert!(p2
            .model_description
            .contains("providesDirectionalDerivative=\"false\" canGetAndSetFMUstate=\"true\""));
    }
    // A linear model: none, and its Jacobians.
    let p = parts(&load("qcm.sprung"), Fmi::V2);
    assert!(p
        .model_description
        .contains("numberOfEventIndicators=\"0\""));
    assert!(p
        .model_description
        .contains("providesDirectionalDerivative=\"true\" canGetAndSetFMUstate=\"true\""));
    assert!(p.constants.contains("pub const NONLINEAR: bool = false;"));
}

#[test]
fn fmi3_descriptions_of_every_model() {
    for path in models() {
        let m = sprung_dsl::load(&path).unwrap();
        let p = parts(&m, Fmi::V3);
        let doc = roxmltree::Document::parse(&p.model_description)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let root = doc.root_element();
        assert_eq!(attr(root, "fmiVersion"), "3.0");
        assert_eq!(attr(root, "modelName"), m.name);
        assert_eq!(root.attribute("description").unwrap_or(""), m.doc.trim());
        let vars: Vec<_> =
            children(children(root, "ModelVariables").next().unwrap(), "Float64").collect();
        // Value references are 0, 1, 2, ... and names are unique.
        let mut names = BTreeSet::new();
        for (i, v) in vars.iter().enumerate() {
            assert_eq!(attr(*v, "valueReference"), i.to_string());
            assert!(names.insert(attr(*v, "name")), "{}", attr(*v, "name"));
        }
        // Every base parameter: tunable, its default, unit and doc.
        for param in &m.params {
            let v = vars.iter().find(|v| attr(**v, "name") == param.name);
            match param.kind {
                ParamKind::Base { default } => {
                    let v = v.unwrap_or_else(|| panic!("{}: no `{}`", m.name, param.name));
                    assert_eq!(attr(*v, "causality"), "parameter");
                    assert_eq!(attr(*v, "variability"), "tunable");
                    assert_eq!(attr(*v, "start").parse::<f64>().unwrap(), default);
                    assert_eq!(attr(*v, "unit"), param.unit);
                    assert_eq!(v.attribute("description").unwrap_or(""), param.doc.trim());
                }
                ParamKind::Derived { .. } => assert!(v.is_none()),
            }
        }
        let count = |c: &str| {
            vars.iter()
                .filter(|v| v.attribute("causality") == Some(c))
                .count()
        };
        // Roads, their velocities (one per road a damper touches), actuators.
        let rates = sprung_derivation::derive(&m).unwrap().vel_inputs.len();
        assert_eq!(
            count("input"),
            m.roads.len() + rates + m.actuators().len(),
            "{}",
            m.name
        );
        assert_eq!(count("output"), m.outputs.len());
        assert_eq!(count("independent"), 1);
        let states = 2 * m.coords.len();
        let ders: Vec<_> = vars
            .iter()
            .filter(|v| v.attribute("derivative").is_some())
            .collect();
        assert_eq!(ders.len(), states);
        // The road velocity inputs are the roads a damper touches, named `NAME'`.
        let rate_inputs = vars
            .iter()
            .filter(|v| {
                v.attribute("causality") == Some("input") && attr(**v, "name").ends_with('\'')
            })
            .count();
        assert_eq!(rate_inputs, rates, "{}", m.name);
        // Every unit used is defined.
        let units: BTreeSet<&str> =
            children(children(root, "UnitDefinitions").next().unwrap(), "Unit")
                .map(|u| attr(u, "name"))
                .collect();
        for v in &vars {
            if let Some(u) = v.attribute("unit") {
                assert!(units.contains(u), "{}: unit `{u}` not defined", m.name);
            }
        }
        // ModelStructure: one Output per output, one derivative per state, the initial
        // unknowns are the outputs and derivatives; dependencies name existing variables.
        let ms = children(root, "ModelStructure").next().unwrap();
        let vr_of = |tag: &str| -> Vec<usize> {
            children(ms, tag)
                .map(|n| attr(n, "valueReference").parse().unwrap())
                .collect()
        };
        let outputs = vr_of("Output");
        let derivs = vr_of("ContinuousStateDerivative");
        let initial = vr_of("InitialUnknown");
        assert_eq!(outputs.len(), m.outputs.len());
        assert_eq!(derivs.len(), states);
        let mut expected: Vec<usize> = outputs.iter().chain(&derivs).copied().collect();
        expected.sort_unstable();
        assert_eq!(initial, expected);
        for n in ms.children().filter(|n| n.is_element()) {
            for d in attr(n, "dependencies").split_whitespace() {
                let d: usize = d.parse().unwrap();
                let c = attr(vars[d], "causality");
                assert!(
                    c == "input"
                        || c == "parameter"
                        || vars[d].attribute("initial") == Some("exact"),
                    "{}: dependency on {}",
                    m.name,
                    attr(vars[d], "name")
                );
            }
        }
        // The derivative of a displacement is its velocity state alone, or with the roads
        // for a held velocity.
        let d0 = children(ms, "ContinuousStateDerivative").next().unwrap();
        let first: Vec<&str> = attr(d0, "dependencies").split_whitespace().collect();
        assert!(!first.is_empty());
    }
}

#[test]
fn fmi2_descriptions_of_every_model() {
    for path in models() {
        let m = sprung_dsl::load(&path).unwrap();
        let p = parts(&m, Fmi::V2);
        let doc = roxmltree::Document::parse(&p.model_description)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let root = doc.root_element();
        assert_eq!(attr(root, "fmiVersion"), "2.0");
        assert!(attr(root, "guid").starts_with('{'));
        let vars: Vec<_> = children(
            children(root, "ModelVariables").next().unwrap(),
            "ScalarVariable",
        )
        .collect();
        for param in &m.params {
            if let ParamKind::Base { default } = param.kind {
                let v = vars
                    .iter()
                    .find(|v| attr(**v, "name") == param.name)
                    .unwrap();
                assert_eq!(attr(*v, "variability"), "tunable");
                let real = children(*v, "Real").next().unwrap();
                assert_eq!(attr(real, "start").parse::<f64>().unwrap(), default);
                assert_eq!(attr(real, "unit"), param.unit);
            }
        }
        // Derivatives point at states by 1-based index, and the states have start values.
        for v in &vars {
            let real = children(*v, "Real").next().unwrap();
            if let Some(s) = real.attribute("derivative") {
                let state = vars[s.parse::<usize>().unwrap() - 1];
                assert_eq!(attr(state, "initial"), "exact");
            }
        }
        let ms = children(root, "ModelStructure").next().unwrap();
        let n = |tag: &str| {
            children(ms, tag)
                .next()
                .map_or(0, |x| children(x, "Unknown").count())
        };
        assert_eq!(n("Outputs"), m.outputs.len());
        assert_eq!(n("Derivatives"), 2 * m.coords.len());
        assert_eq!(n("InitialUnknowns"), m.outputs.len() + 2 * m.coords.len());
    }
}

#[test]
fn held_velocities_are_named_and_road_velocities_are_inputs_of_their_own() {
    let p = parts(&load("qcm-tyre-damping.sprung"), Fmi::V3);
    let names: Vec<&str> = p.layout.variables.iter().map(|v| v.name.as_str()).collect();
    assert!(
        names.contains(&"xu'~") && names.contains(&"der(xu'~)"),
        "{names:?}"
    );
    assert!(names.contains(&"xs'"), "{names:?}");
    // The road velocity is an input after the derivatives (the other references unmoved),
    // and the tyre force output depends on it.
    let (vr, rate) = p
        .layout
        .of_role(|r| matches!(r, sprung_fmu::layout::Role::RoadRate(_)))
        .next()
        .unwrap();
    assert_eq!(rate.name, "y'");
    assert_eq!(rate.role, sprung_fmu::layout::Role::RoadRate(1 + 6));
    assert_eq!(
        vr as usize,
        names.iter().position(|n| *n == "der(xu'~)").unwrap() + 1
    );
    let force = p
        .layout
        .variables
        .iter()
        .find(|v| v.name == "tyre_force")
        .unwrap();
    assert!(matches!(&force.role, sprung_fmu::layout::Role::Output(d) if d.contains(&vr)));
    assert_eq!(p.layout.rate_columns, vec![Some(1)]);
    let plain = parts(&load("qcm.sprung"), Fmi::V3);
    assert!(plain.layout.variables.iter().all(|v| !v.name.contains('~')));
    assert_eq!(plain.layout.rate_columns, vec![None]);
}

#[test]
fn dependencies_follow_the_matrices() {
    // qcm: travel = xs - xu depends on the two displacements only; body_acc on the four
    // states and not on the road; the tyre deflection on the road.
    let p = parts(&load("qcm.sprung"), Fmi::V3);
    let vr = |n: &str| p.layout.variables.iter().position(|v| v.name == n).unwrap() as u32;
    let deps = |n: &str| match &p.layout.variables[vr(n) as usize].role {
        sprung_fmu::layout::Role::Output(d) => d.clone(),
        r => panic!("{n}: {r:?}"),
    };
    assert_eq!(deps("travel"), vec![vr("xs"), vr("xu")]);
    assert_eq!(
        deps("body_acc"),
        vec![vr("xs"), vr("xu"), vr("xs'"), vr("xu'")]
    );
    assert!(deps("tyre_force").contains(&vr("y")));
    // The initial body acceleration depends on ms, ks, cs but not on the tyre.
    let init = &p
        .layout
        .initial
        .iter()
        .find(|(v, _)| *v == vr("body_acc"))
        .unwrap()
        .1;
    assert!(init.contains(&vr("ms")) && init.contains(&vr("ks")) && !init.contains(&vr("kt")));
}

#[test]
fn sample_time_sets_the_default_experiment_and_the_module() {
    let m = load("qcm.sprung");
    let p = sprung_fmu::parts(
        &m,
        &Options {
            sample_time: Some(0.002),
            ..Options::default()
        },
    )
    .unwrap();
    assert!(p.model_description.contains("stepSize=\"0.002\""));
    assert!(p.source.contains("pub const SAMPLE_TIME: Real = 0.002;"));
    let default = parts(&m, Fmi::V3);
    assert!(default.model_description.contains("stepSize=\"0.001\""));
    // Two exports of one model are the same text (and the same instantiation token).
    assert_eq!(
        parts(&m, Fmi::V3).model_description,
        default.model_description
    );
    assert_ne!(parts(&m, Fmi::V2).source, default.source);
}

#[test]
fn base_units() {
    use sprung_fmu::xml::base_unit;
    assert_eq!(base_unit("N s/m"), Some([1, 0, -1, 0]));
    assert_eq!(base_unit("N*m/rad"), Some([1, 2, -2, -1]));
    assert_eq!(base_unit("kg m^2"), Some([1, 2, 0, 0]));
    assert_eq!(base_unit("rad/s^2"), Some([0, 0, -2, 1]));
    assert_eq!(base_unit("furlong"), None);
    assert_eq!(
        sprung_fmu::xml::escape("a<\"b'&>\nc"),
        "a&lt;&quot;b&apos;&amp;&gt;&#10;c"
    );
}

/// Every function of the FMI 3.0 and 2.0 headers (`fmi3Functions.h`, `fmi2Functions.h`).
const FMI3_FUNCTIONS: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

const FMI2_FUNCTIONS: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The names in the dynamic symbol table of an ELF shared library, read by hand (the
/// section headers' `.dynsym` and its string table).
fn dynamic_symbols(elf: &[u8]) -> BTreeSet<String> {
    let u16_at = |o: usize| u16::from_le_bytes(elf[o..o + 2].try_into().unwrap()) as usize;
    let u32_at = |o: usize| u32::from_le_bytes(elf[o..o + 4].try_into().unwrap()) as usize;
    let u64_at = |o: usize| u64::from_le_bytes(elf[o..o + 8].try_into().unwrap()) as usize;
    assert_eq!(&elf[..4], b"\x7fELF");
    assert_eq!(elf[4], 2, "64-bit ELF");
    let (shoff, shentsize, shnum) = (u64_at(0x28), u16_at(0x3a), u16_at(0x3c));
    let section = |i: usize| {
        let h = shoff + i * shentsize;
        (
            u32_at(h + 4),
            u64_at(h + 0x18),
            u64_at(h + 0x20),
            u32_at(h + 0x28),
            u64_at(h + 0x38),
        )
    };
    let mut out = BTreeSet::new();
    for i in 0..shnum {
        let (kind, off, size, link, entsize) = section(i);
        if kind != 11 {
            continue; // SHT_DYNSYM
        }
        let (_, str_off, _, _, _) = section(link);
        for k in 0..size / entsize {
            let sym = off + k * entsize;
            let name = str_off + u32_at(sym);
            let shndx = u16_at(sym + 6);
            let end = elf[name..].iter().position(|&b| b == 0).unwrap();
            if shndx != 0 {
                out.insert(String::from_utf8_lossy(&elf[name..name + end]).into_owned());
            }
        }
    }
    out
}

/// No panic path in the glue of models with road velocities, actuators, rigid bodies: clippy
/// with the glue's own denials (indexing, unwrap, expect, panic, unreachable, integer
/// overflow) and -D warnings, in both FMI versions.
#[test]
fn glue_has_no_panic_path() {
    let dir = std::env::temp_dir().join(format!("sprung-fmu-clippy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in [
        "qcm-tyre-damping.sprung",
        "qcm-active.sprung",
        "fcm.sprung",
        "qcm-nonlinear.sprung",
        "fcm-nonlinear.sprung",
    ] {
        for fmi in [Fmi::V3, Fmi::V2] {
            let src = dir.join("lib.rs");
            std::fs::write(&src, parts(&load(name), fmi).source).unwrap();
            let clippy = std::process::Command::new("clippy-driver")
                .args([
                    "--edition=2021",
                    "--crate-type=cdylib",
                    "-Dwarnings",
                    "--emit=metadata",
                    "-o",
                ])
                .arg(dir.join("glue.rmeta"))
                .arg(&src)
                .output()
                .expect("clippy-driver (rustup component clippy) runs");
            assert!(
                clippy.status.success(),
                "{name} {fmi:?}: {}",
                String::from_utf8_lossy(&clippy.stderr)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
fn binaries_export_every_fmi_function() {
    let cache = std::env::temp_dir().join(format!("sprung-fmu-test-{}", std::process::id()));
    for (fmi, names, other, platform) in [
        (Fmi::V3, FMI3_FUNCTIONS, "fmi2", "x86_64-linux"),
        (Fmi::V2, FMI2_FUNCTIONS, "fmi3", "linux64"),
    ] {
        let m = load("qcm-tyre-damping.sprung");
        let opts = Options {
            fmi,
            sample_time: None,
            cache: Some(cache.clone()),
        };
        let fmu = sprung_fmu::export(&m, &opts).unwrap();
        assert_eq!(
            fmu.binary_path,
            format!("binaries/{platform}/qcm_tyre_damping.so")
        );
        assert!(fmu.bytes.starts_with(b"PK\x03\x04"));
        let dir = std::fs::read_dir(&cache)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| {
                p.join("lib.rs").exists()
                    && std::fs::read_to_string(p.join("lib.rs"))
                        .unwrap()
                        .contains(&format!("fn {}", names[1]))
            })
            .unwrap();
        // The glue is warning-free.
        let check = std::process::Command::new("rustc")
            .args([
                "--edition=2021",
                "--crate-type=cdylib",
                "-Dwarnings",
                "--emit=metadata",
                "-o",
            ])
            .arg(cache.join("check.rmeta"))
            .arg(dir.join("lib.rs"))
            .output()
            .unwrap();
        assert!(
            check.status.success(),
            "{}",
            String::from_utf8_lossy(&check.stderr)
        );
        let lib = std::fs::read(dir.join("qcm_tyre_damping.so")).unwrap();
        let symbols = dynamic_symbols(&lib);
        for n in names {
            assert!(symbols.contains(*n), "{n} is not exported");
        }
        assert!(!symbols.iter().any(|s| s.starts_with(other)));
        // A second export reuses the build.
        assert!(sprung_fmu::export(&m, &opts).unwrap().cached);
    }
    let _ = std::fs::remove_dir_all(&cache);
}

/// The lints every exported source declares (`glue::LINTS`) are the glue crate's own
/// (`fmu/glue/Cargo.toml`), which clippy checks in the workspace: one list in two forms.
#[test]
fn exported_lints_are_the_glue_crates() {
    let toml =
        std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("glue/Cargo.toml"))
            .unwrap();
    let mut section = String::new();
    let mut crate_lints = BTreeSet::new();
    for line in toml.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line.to_string();
        } else if let Some((name, level)) = line.split_once(" = ") {
            let prefix = match section.as_str() {
                "[lints.rust]" => "",
                "[lints.clippy]" => "clippy::",
                _ => continue,
            };
            crate_lints.insert((
                level.trim_matches('"').to_string(),
                format!("{prefix}{name}"),
            ));
        }
    }
    let exported: BTreeSet<(String, String)> = sprung_fmu::glue::LINTS
        .iter()
        .map(|(l, n)| (l.to_string(), n.to_string()))
        .collect();
    assert_eq!(exported, crate_lints);
    assert!(crate_lints.contains(&("deny".into(), "clippy::indexing_slicing".into())));
    let source = parts(&load("qcm.sprung"), Fmi::V3).source;
    for (level, lint) in sprung_fmu::glue::LINTS {
        assert!(source.contains(&format!("#![{level}({lint})]")), "{lint}");
    }
    // The glue's files, unchanged, as the bodies of their modules.
    assert!(source.contains(&format!("mod common {{\n{}\n}}", sprung_fmu::glue::COMMON)));
    assert!(source.contains(&format!("mod fmi3 {{\n{}\n}}", sprung_fmu::glue::FMI3)));
}
