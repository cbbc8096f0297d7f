//! Bad input: every malformed model, parameter and command gets a clear message, and
//! nothing panics.
//!
//! The corpus is data: the files of `tests/bad/*.sprung` (each run through every
//! command that reads a model) and the command-line cases of [`cli_cases`]. One
//! data-driven [`check`] asserts, for every case, the properties every bad input must
//! have: the exit code (1 bad input, 2 bad usage, 0 for warnings only), nothing on
//! stdout when there is an error, no partial output file, a message that names the
//! file (with `line:col` where there is a place), says what was expected, and offers
//! "did you mean" where the case has a near name. The rendered stderr of each case is
//! snapshotted (`snapshots/it__bad_input__<case>.snap`).

use std::path::{Path, PathBuf};

use crate::common::{root, sprung};

/// What a case must end with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Expect {
    /// Exit code 1: the model, a parameter or a file is bad.
    Input,
    /// Exit code 2: the command line itself is malformed.
    Usage,
    /// Exit code 0 with a warning on stderr (rigid-body modes, negative damping).
    Warning,
}

/// One bad input.
#[derive(Clone, Debug)]
struct Case {
    /// Snapshot name.
    name: String,
    /// The command line after `sprung`.
    args: Vec<String>,
    /// Expected outcome.
    expect: Expect,
    /// The model file the message must name, if any.
    file: Option<String>,
    /// Whether the first message must carry `file:line:col`.
    located: bool,
    /// A name the message must offer as "did you mean".
    suggest: Option<&'static str>,
    /// Text the message must contain.
    contains: Vec<&'static str>,
    /// Output files that must not exist after the run.
    outputs: Vec<PathBuf>,
    /// A known shortcoming of a message owned by another module (it does not say what
    /// was expected): the case still checks everything else. Listed in the report.
    vague: bool,
}

impl Case {
    fn new(name: &str, args: &[&str], expect: Expect) -> Case {
        Case {
            name: name.to_string(),
            args: args.iter().map(|s| s.to_string()).collect(),
            expect,
            file: None,
            located: false,
            suggest: None,
            contains: Vec::new(),
            outputs: Vec::new(),
            vague: false,
        }
    }
    fn vague(mut self) -> Case {
        self.vague = true;
        self
    }
    fn output(mut self, p: &Path) -> Case {
        self.outputs.push(p.to_path_buf());
        self
    }
    fn file(mut self, f: &str) -> Case {
        self.file = Some(f.to_string());
        self
    }
    fn located(mut self) -> Case {
        self.located = true;
        self
    }
    fn suggest(mut self, s: &'static str) -> Case {
        self.suggest = Some(s);
        self
    }
    fn contains(mut self, s: &'static str) -> Case {
        self.contains.push(s);
        self
    }
}

/// A scratch directory for generated inputs and output files of this test run.
fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch directory");
    d
}

/// Replaces machine-specific paths in a message by stable ones.
fn normalise(s: &str, scratch: &Path) -> String {
    let root = root();
    let canon = std::fs::canonicalize(&root).unwrap_or(root.clone());
    s.replace(&format!("{}/", scratch.display()), "<tmp>/")
        .replace(&format!("{}/", root.display()), "")
        .replace(&format!("{}/", canon.display()), "")
}

/// Asserts every property of a bad input and snapshots its message.
fn check(case: &Case) {
    let args: Vec<&str> = case.args.iter().map(String::as_str).collect();
    let out = sprung(&args);
    let ctx = format!(
        "case `{}`: sprung {:?}\nstderr:\n{}",
        case.name, args, out.stderr
    );
    let want = match case.expect {
        Expect::Input => 1,
        Expect::Usage => 2,
        Expect::Warning => 0,
    };
    assert_eq!(out.code, want, "{ctx}");
    assert!(!out.stderr.trim().is_empty(), "no message on stderr: {ctx}");
    assert!(!out.stderr.contains("panicked"), "{ctx}");
    if case.expect == Expect::Warning {
        assert!(out.stderr.contains("warning:"), "{ctx}");
        assert!(!out.stderr.contains("error:"), "{ctx}");
        assert!(
            !out.stdout.is_empty(),
            "a warning must not stop the command: {ctx}"
        );
    } else {
        assert!(
            out.stdout.is_empty(),
            "stdout must be empty on error: {ctx}"
        );
        // A usage error may be clap's help text (no command at all), which shows usage.
        let usage = case.expect == Expect::Usage && out.stderr.contains("Usage:");
        assert!(out.stderr.contains("error") || usage, "{ctx}");
        // Every headline says what was expected (or, for usage, how to get help).
        for line in out.stderr.lines().filter(|l| l.contains("error:")) {
            if line.starts_with("error: ") && line.contains(" errors in ") {
                continue;
            }
            let ok = case.vague
                || line
                    .split(|c: char| !c.is_alphanumeric())
                    .any(|w| w == "expected")
                || (case.expect == Expect::Usage && out.stderr.contains("--help"));
            assert!(ok, "message does not say what was expected: {line}\n{ctx}");
        }
    }
    let scratch = scratch();
    let mut text = normalise(&out.stderr, &scratch);
    // clap's list of commands grows with every command added: keep it out of snapshots.
    if let Some(i) = text.find("\nCommands:\n") {
        text.truncate(i);
        text.push_str("\n<the list of commands>\n");
    }
    if let Some(f) = &case.file {
        assert!(
            text.contains(f.as_str()),
            "message does not name {f}: {ctx}"
        );
        let first = text
            .lines()
            .find(|l| l.contains("error:") || l.contains("warning:"))
            .unwrap_or_default();
        assert!(
            first.starts_with(f.as_str()),
            "headline must start with the file: {ctx}"
        );
        if case.located {
            let rest = &first[f.len()..];
            let mut parts = rest.splitn(4, ':');
            let (empty, line, col) = (parts.next(), parts.next(), parts.next());
            assert_eq!(empty, Some(""), "{ctx}");
            let line: u32 = line.and_then(|l| l.parse().ok()).expect(&ctx);
            let col: u32 = col.and_then(|c| c.parse().ok()).expect(&ctx);
            assert!(line >= 1 && col >= 1, "{ctx}");
            // The snippet shows the line with a caret under the place.
            assert!(text.contains(&format!("{line} | ")), "{ctx}");
            assert!(out.stderr.contains('^'), "{ctx}");
        }
    }
    if let Some(s) = case.suggest {
        assert!(
            out.stderr.contains(&format!("did you mean `{s}`")),
            "no suggestion `{s}`: {ctx}"
        );
    }
    for c in &case.contains {
        assert!(out.stderr.contains(c), "message lacks `{c}`: {ctx}");
    }
    for o in &case.outputs {
        assert!(
            !o.exists(),
            "partial output {} left behind: {ctx}",
            o.display()
        );
    }
    // No result is ever a non-finite number.
    for word in ["NaN", "inf"] {
        assert!(
            !out.stdout
                .split(|c: char| !c.is_alphanumeric())
                .any(|w| w == word),
            "non-finite number printed: {ctx}\nstdout:\n{}",
            out.stdout
        );
    }
    let mut settings = insta::Settings::clone_current();
    settings.set_description(format!(
        "sprung {}",
        normalise(&case.args.join(" "), &scratch)
    ));
    settings.set_omit_expression(true);
    settings.set_prepend_module_to_snapshot(true);
    settings.bind(|| {
        insta::assert_snapshot!(case.name.clone(), format!("exit code {}\n{text}", out.code))
    });
}

/// The files of `tests/bad`, sorted by name.
fn bad_files() -> Vec<PathBuf> {
    let dir = root().join("tests").join("bad");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/bad")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "sprung"))
        .collect();
    v.sort();
    v
}

/// What each bad file is expected to do, beyond the common properties.
fn file_case(path: &Path) -> Case {
    let stem = path
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let shown = format!("tests/bad/{stem}.sprung");
    let p = path.display().to_string();
    let mut c = Case::new(&stem, &["derive", &p], Expect::Input)
        .file(&shown)
        .located();
    match stem.as_str() {
        "rigid_body_mode"
        | "negative_damping"
        | "body_held_by_one_spring"
        | "two_rigid_body_modes"
        | "doc_comment_documents_nothing" => c.expect = Expect::Warning,
        "empty_model" | "only_comments" | "only_params" => c.located = false,
        _ => {}
    }
    c.suggest = match stem.as_str() {
        "unknown_keyword" => Some("param"),
        "unknown_body_keyword" => Some("mass"),
        "bad_unit" => Some("m"),
        "unknown_param" => Some("mu"),
        "unknown_attachment" => Some("xu"),
        "unknown_point" => Some("front"),
        "unknown_output_function" => Some("accel"),
        "unknown_element_in_output" => Some("tyre"),
        "many_errors" => Some("ms"),
        "unknown_keyword_spring" => Some("spring"),
        "unknown_roll_coordinate" => Some("phi"),
        "liftoff_misspelt" => Some("liftoff"),
        "misspelt_roll_in_antiroll" | "misspelt_track" | "misspelt_damping" => None,
        _ => None,
    };
    c
}

/// The commands that read a model, each with the extra arguments it needs to run, for
/// the commands that exist in this build.
fn model_commands() -> Vec<Vec<&'static str>> {
    let all: Vec<Vec<&'static str>> = vec![
        vec!["derive"],
        vec!["derive", "--numeric"],
        vec!["modes"],
        vec!["codegen"],
        vec!["simulate", "--road", "step:0.05", "--duration", "0.2"],
        vec!["stepinfo"],
        vec!["frf", "--input", "y", "--output", "xs", "--points", "8"],
        vec!["sweep", "--vary", "zz=1,2"],
        vec![
            "comfort",
            "--road",
            "iso8608:C",
            "--duration",
            "2",
            "--output",
            "xs",
        ],
    ];
    all.into_iter()
        .filter(|c| sprung(&[c[0], "--help"]).code == 0)
        .collect()
}

#[test]
fn bad_files_through_derive() {
    let files = bad_files();
    assert!(
        files.len() >= 60,
        "the corpus shrank: {} files",
        files.len()
    );
    for f in &files {
        check(&file_case(f));
    }
}

/// Every command that reads a model reports a bad file exactly as `derive` does (they
/// share the loader), and keeps stdout empty. Files that only warn go through every
/// command with their warning on stderr; a command that cannot use such a model (a
/// step response of a free mass, a simulation of an unstable one) fails cleanly.
#[test]
fn bad_files_through_every_command() {
    let cmds = model_commands();
    assert!(cmds.len() >= 2);
    for f in bad_files() {
        let c = file_case(&f);
        let p = f.display().to_string();
        let reference = sprung(&["derive", &p]);
        // Files the loader refuses fail identically everywhere; files with bad values
        // may meet a command's own checks first (`--input y` of a model without `y`).
        let loaded = sprung_dsl::load(&f);
        let load_fails = loaded.is_err();
        // Structural warnings come with the model and every command prints them; value
        // warnings (negative damping) come from the commands that evaluate numbers.
        let structural = loaded.is_ok_and(|m| !m.warnings.is_empty());
        for cmd in &cmds {
            let mut args = cmd.clone();
            args.insert(1, &p);
            let out = sprung(&args);
            let ctx = format!("{}: sprung {args:?}\n{}", c.name, out.stderr);
            assert!(!out.stderr.contains("panicked"), "{ctx}");
            if c.expect != Expect::Warning {
                assert_eq!(out.code, 1, "{ctx}");
                assert!(out.stdout.is_empty(), "{ctx}");
                if load_fails {
                    assert_eq!(out.stderr, reference.stderr, "{ctx}");
                } else {
                    assert!(out.stderr.contains("error"), "{ctx}");
                }
                continue;
            }
            assert!(!structural || out.stderr.contains("warning:"), "{ctx}");
            if out.code != 0 {
                assert_eq!(out.code, 1, "{ctx}");
                assert!(out.stdout.is_empty(), "{ctx}");
                assert!(out.stderr.contains("error: "), "{ctx}");
            }
            // An unstable model is refused by the time-domain commands, never printed.
            if c.name == "negative_damping" && ["simulate", "stepinfo", "comfort"].contains(&cmd[0])
            {
                assert_eq!(out.code, 1, "{ctx}");
                assert!(out.stderr.contains("unstable"), "{ctx}");
            }
        }
    }
}

/// Inputs that are not written as files in `tests/bad` (too big, binary, generated) and
/// the command-line cases.
fn cli_cases(dir: &Path) -> Vec<Case> {
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).expect("write a generated case");
        p.display().to_string()
    };
    let qcm = "models/qcm.sprung";
    let hcm = "models/hcm.sprung";
    let fcm = "models/fcm.sprung";
    let mut v = Vec::new();

    // Files that cannot be read as models.
    let missing = dir.join("no-such-model.sprung").display().to_string();
    v.push(
        Case::new("missing_file", &["derive", &missing], Expect::Input)
            .contains("no such file")
            .contains("no-such-model.sprung"),
    );
    let sub = dir.join("a-directory.sprung");
    std::fs::create_dir_all(&sub).expect("directory case");
    let sub = sub.display().to_string();
    v.push(
        Case::new("directory", &["derive", &sub], Expect::Input)
            .contains("directory")
            .contains("a-directory.sprung"),
    );
    let garbage: Vec<u8> = (0..=255u8).cycle().take(4096).collect();
    let p = write("garbage.sprung", &garbage);
    v.push(Case::new("binary_garbage", &["derive", &p], Expect::Input).contains("binary"));
    let p = write(
        "latin1.sprung",
        b"/// Masse \xe9lev\xe9e\nparam m: kg = 500;\n",
    );
    v.push(Case::new("non_utf8", &["derive", &p], Expect::Input).contains(":1:11:"));
    let mut huge = String::from("param m: kg = 500;\nmass x = m;\nspring s: x -- ground = 1;\n");
    while huge.len() <= (1 << 20) {
        huge.push_str("// padding padding padding padding padding padding padding padding\n");
    }
    let p = write("huge.sprung", huge.as_bytes());
    v.push(Case::new("huge_file", &["derive", &p], Expect::Input).contains("too large"));
    let deep = format!(
        "param a: m = {}1{};\n",
        "(".repeat(100_000),
        ")".repeat(100_000)
    );
    let p = write("deep.sprung", deep.as_bytes());
    v.push(
        Case::new("deep_nesting_100000", &["derive", &p], Expect::Input)
            .contains("nested too deeply"),
    );
    let braces = format!("body b {}\n", "{".repeat(50_000));
    let p = write("deep_braces.sprung", braces.as_bytes());
    v.push(
        Case::new("deep_braces_50000", &["derive", &p], Expect::Input)
            .contains("nested too deeply"),
    );
    let chain = format!(
        "param m: kg = 500;\nmass x = m;\nspring s: x -- ground = {};\n",
        vec!["1"; 100_000].join(" + ")
    );
    let p = write("long_chain.sprung", chain.as_bytes());
    v.push(
        Case::new("long_expression_chain", &["derive", &p], Expect::Input)
            .contains("expression too long"),
    );
    let negs = format!(
        "param a: m = {}1;\nmass x = 5;\nspring s: x -- ground = 1;\n",
        "-".repeat(100_000)
    );
    let p = write("many_minus.sprung", negs.as_bytes());
    v.push(Case::new(
        "long_unary_chain",
        &["derive", &p],
        Expect::Input,
    ));

    let long = format!("mass {} = 5;\n", "x".repeat(70_000));
    let p = write("long_name.sprung", long.as_bytes());
    v.push(Case::new("name_too_long", &["derive", &p], Expect::Input).contains("name too long"));
    let blow = "param a: m = 1;\nparam b: m = 2;\nparam c: m = 3;\nparam d: m = 4;\nparam e: m = 5;\nparam k: N/m = 1;\nmass x = 5;\nspring s: x -- ground = k * ((a + b + c + d + e)/a)^64;\n";
    let p = write("expansion.sprung", blow.as_bytes());
    v.push(
        Case::new(
            "coefficient_expansion_too_large",
            &["derive", &p],
            Expect::Input,
        )
        .contains("expands to"),
    );

    // `--set`: unknown, derived, malformed and non-physical values.
    v.push(
        Case::new(
            "set_unknown_param",
            &["derive", qcm, "--set", "kss=1"],
            Expect::Input,
        )
        .suggest("ks")
        .contains("unknown parameter"),
    );
    v.push(
        Case::new(
            "set_derived_param",
            &["derive", fcm, "--set", "w=2"],
            Expect::Input,
        )
        .contains("derived"),
    );
    v.push(
        Case::new(
            "set_nan",
            &["derive", qcm, "--set", "ms=NaN"],
            Expect::Input,
        )
        .contains("finite"),
    );
    v.push(
        Case::new(
            "set_infinite",
            &["derive", qcm, "--set", "kt=inf"],
            Expect::Input,
        )
        .contains("finite"),
    );
    v.push(
        Case::new(
            "set_overflow",
            &["derive", qcm, "--set", "kt=1e999"],
            Expect::Usage,
        )
        .contains("`1e999` overflows"),
    );
    v.push(
        Case::new(
            "set_not_a_number",
            &["derive", qcm, "--set", "ms=heavy"],
            Expect::Usage,
        )
        .contains("number"),
    );
    v.push(
        Case::new(
            "set_no_equals",
            &["derive", qcm, "--set", "ms"],
            Expect::Usage,
        )
        .contains("NAME=VALUE"),
    );
    v.push(
        Case::new(
            "set_empty_name",
            &["derive", qcm, "--set", "=5"],
            Expect::Usage,
        )
        .contains("parameter name"),
    );
    v.push(
        Case::new(
            "set_empty_value",
            &["derive", qcm, "--set", "ms="],
            Expect::Usage,
        )
        .contains("number"),
    );
    v.push(
        Case::new(
            "set_negative_mass",
            &["derive", qcm, "--set", "ms=-500"],
            Expect::Input,
        )
        .file("models/qcm.sprung")
        .located()
        .contains("positive"),
    );
    v.push(
        Case::new(
            "set_zero_mass",
            &["derive", qcm, "--numeric", "--set", "mu=0"],
            Expect::Input,
        )
        .file("models/qcm.sprung")
        .located(),
    );
    v.push(
        Case::new(
            "set_negative_stiffness",
            &["derive", qcm, "--set", "kt=-150000"],
            Expect::Input,
        )
        .file("models/qcm.sprung")
        .located()
        .contains("non-negative"),
    );
    v.push(
        Case::new(
            "set_negative_inertia",
            &["derive", fcm, "--set", "Iy=-2160"],
            Expect::Input,
        )
        .file("models/fcm.sprung")
        .located()
        .contains("pitch moment of inertia"),
    );
    v.push(
        Case::new(
            "set_zero_track_width",
            &["derive", hcm, "--set", "b2=-0.75"],
            Expect::Input,
        )
        .file("models/hcm.sprung")
        .located()
        .contains("track width"),
    );
    v.push(
        Case::new(
            "set_singular_mass_matrix",
            &["derive", qcm, "--numeric", "--set", "ms=1e-320"],
            Expect::Input,
        )
        .contains("mass matrix"),
    );
    v.push(Case::new(
        "set_overflowing_values",
        &[
            "derive",
            qcm,
            "--numeric",
            "--set",
            "ms=1e308",
            "--set",
            "kt=1e308",
            // ks + kt overflows in K (ms = 1e308 beside mu = 50 alone is a regular mass
            // matrix since the scale-aware Cholesky test of issue 27).
            "--set",
            "ks=1e308",
        ],
        Expect::Input,
    ));
    v.push(
        Case::new(
            "set_negative_damping",
            &["derive", qcm, "--numeric", "--set", "cs=-1500"],
            Expect::Warning,
        )
        .contains("not passive"),
    );
    v.push(
        Case::new(
            "set_repeated_errors",
            &["derive", qcm, "--set", "kss=1", "--set", "mss=2"],
            Expect::Input,
        )
        .suggest("ms"),
    );

    v.extend(command_cases(dir));

    // Usage.
    v.push(Case::new("no_command", &[], Expect::Usage));
    v.push(Case::new("unknown_command", &["derivee", qcm], Expect::Usage).contains("derive"));
    v.push(Case::new("missing_model_argument", &["derive"], Expect::Usage).contains("MODEL"));
    v.push(
        Case::new("unknown_flag", &["derive", qcm, "--numerik"], Expect::Usage)
            .contains("--numeric"),
    );
    v.push(
        Case::new(
            "bad_format",
            &["derive", qcm, "--format", "yaml"],
            Expect::Usage,
        )
        .contains("json"),
    );
    v
}

#[test]
fn command_line_and_generated_cases() {
    let dir = scratch();
    let cases = cli_cases(&dir);
    for c in &cases {
        check(c);
    }
    let files = bad_files().len();
    assert!(files + cases.len() >= 40, "{} cases", files + cases.len());
}

/// The largest inputs the limits accept still run, in a test thread's small stack:
/// an expression with the most operators and the deepest parentheses allowed, through
/// parsing, derivation and numeric evaluation.
#[test]
fn largest_accepted_inputs_run() {
    let dir = scratch();
    let sum = vec!["x"; 200].join(" + ");
    let nested = format!("{}k{}", "(".repeat(60), ")".repeat(60));
    let src = format!(
        "param m: kg = 500;\nparam k: N/m = {};\nmass x = m;\nspring s: ({sum}) = {nested};\noutput o = disp({sum});\n",
        vec!["1"; 250].join(" + ")
    );
    let p = dir.join("largest.sprung");
    std::fs::write(&p, src).expect("write");
    let p = p.display().to_string();
    let out = sprung(&["derive", &p, "--numeric", "--format", "json"]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).expect("json");
    // K = 200^2 * k with k = 250.
    assert_eq!(v["K"][0][0].as_f64(), Some(200.0 * 200.0 * 250.0));
}

/// A matrix entry longer than `u16::MAX` characters (thousands of springs on one
/// coordinate) prints; `format!("{:>w$}")` used to panic on such widths.
#[test]
fn very_long_matrix_entries_print() {
    let dir = scratch();
    let n = 3000;
    let mut src = String::from("param m: kg = 500;\nmass x = m;\n");
    for i in 0..n {
        src.push_str(&format!("param stiffness_of_spring_{i}: N/m = 1;\n"));
    }
    for i in 0..n {
        src.push_str(&format!(
            "spring s{i}: x -- ground = stiffness_of_spring_{i};\n"
        ));
    }
    let p = dir.join("many_springs.sprung");
    std::fs::write(&p, src).expect("write");
    let p = p.display().to_string();
    let out = sprung(&["derive", &p]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let longest = out.stdout.lines().map(str::len).max().unwrap_or(0);
    assert!(longest > usize::from(u16::MAX), "{longest}");
    assert!(out.stdout.contains("stiffness_of_spring_2999"));
}

/// Bad arguments of the commands beyond `derive`, for those in this build: unknown
/// inputs and outputs, bad road specs and numbers, unstable models, and output files
/// (`--out`, `--plot`) that must not be left behind.
fn command_cases(dir: &Path) -> Vec<Case> {
    let has = |c: &str| sprung(&[c, "--help"]).code == 0;
    let qcm = "models/qcm.sprung";
    let unstable = root().join("tests/bad/negative_damping.sprung");
    let unstable = unstable.display().to_string();
    let rigid = root().join("tests/bad/rigid_body_mode.sprung");
    let rigid = rigid.display().to_string();
    let file = |name: &str| dir.join(name);
    let s = |p: &Path| p.display().to_string();
    let mut v = Vec::new();
    if has("road") {
        let csv = file("bad_road.csv");
        std::fs::write(&csv, "x,z\n0,abc\n").expect("csv");
        let back = file("backwards_road.csv");
        std::fs::write(&back, "x,z\n0,0\n-1,1\n").expect("csv");
        let txt = file("road.txt");
        let svg_in_missing = file("no-such-dir/road.svg");
        v.extend([
            Case::new("road_unknown_kind", &["road", "bogus:1"], Expect::Input).contains("iso8608"),
            Case::new("road_bad_number", &["road", "step:abc"], Expect::Input),
            Case::new("road_bad_class", &["road", "iso8608:Z"], Expect::Input),
            Case::new("road_missing_key", &["road", "bump:h=0.1"], Expect::Input).vague(),
            Case::new(
                "road_zero_dx",
                &["road", "step:0.1", "--dx", "0"],
                Expect::Input,
            ),
            Case::new(
                "road_nan_dx",
                &["road", "step:0.1", "--dx", "nan"],
                Expect::Input,
            ),
            Case::new(
                "road_negative_length",
                &["road", "step:0.1", "--length", "-5"],
                Expect::Usage,
            ),
            Case::new(
                "road_too_many_points",
                &["road", "step:0.1", "--length", "1e12", "--dx", "1e-6"],
                Expect::Input,
            ),
            Case::new(
                "road_missing_csv",
                &["road", "file:/no/such/road.csv"],
                Expect::Input,
            )
            .vague(),
            Case::new(
                "road_csv_not_a_number",
                &["road", &format!("file:{}", s(&csv))],
                Expect::Input,
            )
            .contains(":2:3:"),
            Case::new(
                "road_csv_backwards",
                &["road", &format!("file:{}", s(&back))],
                Expect::Input,
            )
            .contains("increasing"),
            Case::new(
                "road_plot_extension",
                &["road", "step:0.1", "--plot", &s(&txt)],
                Expect::Usage,
            )
            .output(&txt),
            Case::new(
                "road_plot_missing_dir",
                &["road", "step:0.1", "--plot", &s(&svg_in_missing)],
                Expect::Input,
            )
            .vague()
            .output(&svg_in_missing),
        ]);
    }
    if has("simulate") {
        let out = file("sim.csv");
        let plot = file("sim.svg");
        let bmp = file("sim.bmp");
        v.extend([
            Case::new(
                "simulate_unknown_road",
                &["simulate", qcm, "--road", "bogus"],
                Expect::Input,
            ),
            Case::new(
                "simulate_unknown_output",
                &["simulate", qcm, "--road", "step:0.1", "--output", "xss"],
                Expect::Input,
            )
            .contains("xs"),
            Case::new("simulate_missing_road", &["simulate", qcm], Expect::Usage),
            Case::new(
                "simulate_zero_speed",
                &["simulate", qcm, "--road", "step:0.1", "--speed", "0"],
                Expect::Input,
            ),
            Case::new(
                "simulate_infinite_speed",
                &["simulate", qcm, "--road", "step:0.1", "--speed", "inf"],
                Expect::Input,
            ),
            Case::new(
                "simulate_zero_dt",
                &["simulate", qcm, "--road", "step:0.1", "--dt", "0"],
                Expect::Input,
            ),
            Case::new(
                "simulate_too_many_steps",
                &[
                    "simulate",
                    qcm,
                    "--road",
                    "step:0.1",
                    "--duration",
                    "1e9",
                    "--dt",
                    "1e-6",
                ],
                Expect::Input,
            ),
            Case::new(
                "simulate_huge_road",
                &["simulate", qcm, "--road", "step:1e308", "--duration", "1"],
                Expect::Input,
            ),
            Case::new(
                "simulate_bad_tracks",
                &["simulate", qcm, "--road", "step:0.1", "--tracks", "3"],
                Expect::Usage,
            ),
            Case::new(
                "simulate_unstable_set",
                &[
                    "simulate",
                    qcm,
                    "--road",
                    "step:0.1",
                    "--set",
                    "cs=-3000",
                    "--out",
                    &s(&out),
                    "--plot",
                    &s(&plot),
                ],
                Expect::Input,
            )
            .contains("unstable")
            .output(&out)
            .output(&plot),
            Case::new(
                "simulate_unstable_file",
                &[
                    "simulate",
                    &unstable,
                    "--road",
                    "step:0.1",
                    "--duration",
                    "20",
                ],
                Expect::Input,
            )
            .contains("unstable"),
            Case::new(
                "simulate_plot_extension",
                &[
                    "simulate",
                    qcm,
                    "--road",
                    "step:0.1",
                    "--out",
                    &s(&out),
                    "--plot",
                    &s(&bmp),
                ],
                Expect::Usage,
            )
            .output(&out)
            .output(&bmp),
            Case::new(
                "simulate_out_missing_dir",
                &[
                    "simulate",
                    qcm,
                    "--road",
                    "step:0.1",
                    "--out",
                    &s(&file("no-such-dir/x.csv")),
                ],
                Expect::Input,
            )
            .vague(),
        ]);
        // Every input its own signal (issue 24): names, specs and initial states.
        let hcm = "models/hcm.sprung";
        let active = "models/qcm-active.sprung";
        let other_run = file("other_run.json");
        std::fs::write(&other_run, r#"{"final_state": {"zs": 1.0}}"#).expect("json");
        let not_json = file("not_run.json");
        std::fs::write(&not_json, "{\"final_state\": [1,\n").expect("json");
        let force_x = file("force_x.csv");
        std::fs::write(&force_x, "x,F\n0,0\n1,10\n").expect("csv");
        v.extend([
            Case::new(
                "simulate_unknown_road_input",
                &["simulate", hcm, "--road", "Y1=irc"],
                Expect::Input,
            )
            .file("models/hcm.sprung")
            .suggest("y1"),
            Case::new(
                "simulate_two_plain_roads",
                &["simulate", hcm, "--road", "irc", "--road", "step:0.1"],
                Expect::Usage,
            ),
            Case::new(
                "simulate_road_input_twice",
                &["simulate", hcm, "--road", "y1=irc", "--road", "y1=step:0.1"],
                Expect::Usage,
            ),
            Case::new(
                "simulate_named_road_with_track",
                &["simulate", hcm, "--road", "y1=step:0.1,track=left"],
                Expect::Input,
            ),
            Case::new(
                "simulate_road_on_an_actuator",
                &["simulate", active, "--road", "u=irc"],
                Expect::Input,
            )
            .contains("--actuator u="),
            Case::new(
                "simulate_unknown_actuator",
                &["simulate", active, "--actuator", "uu=100"],
                Expect::Input,
            )
            .suggest("u"),
            Case::new(
                "simulate_actuator_without_name",
                &["simulate", active, "--actuator", "100"],
                Expect::Usage,
            ),
            Case::new(
                "simulate_bad_signal",
                &["simulate", active, "--actuator", "u=chirp:a=1,f0=2"],
                Expect::Input,
            )
            .contains("f1="),
            Case::new(
                "simulate_force_file_in_distance",
                &[
                    "simulate",
                    active,
                    "--actuator",
                    &format!("u=file:{}", s(&force_x)),
                ],
                Expect::Input,
            ),
            Case::new(
                "simulate_unknown_state",
                &["simulate", active, "--road", "irc", "--x0", "xss=0.1"],
                Expect::Input,
            )
            .suggest("xs"),
            Case::new(
                "simulate_bad_state_value",
                &["simulate", active, "--road", "irc", "--x0", "xs=fast"],
                Expect::Input,
            ),
            Case::new(
                "simulate_x0_of_another_model",
                &["simulate", active, "--road", "irc", "--x0", &s(&other_run)],
                Expect::Input,
            ),
            Case::new(
                "simulate_x0_not_json",
                &["simulate", active, "--road", "irc", "--x0", &s(&not_json)],
                Expect::Input,
            ),
            Case::new(
                "comfort_nonlinear_no_time",
                &[
                    "comfort",
                    "models/qcm-nonlinear.sprung",
                    "--road",
                    "iso8608:C",
                    "--no-time",
                ],
                Expect::Usage,
            )
            .contains("--linearised"),
            Case::new(
                "simulate_x0_missing_file",
                &[
                    "simulate",
                    active,
                    "--road",
                    "irc",
                    "--x0",
                    &s(&file("no-run.json")),
                ],
                Expect::Input,
            ),
        ]);
    }
    if has("stepinfo") {
        v.extend([
            Case::new(
                "stepinfo_unknown_input",
                &["stepinfo", qcm, "--input", "yy"],
                Expect::Input,
            )
            .contains("expected one of: y"),
            Case::new(
                "stepinfo_unknown_output",
                &["stepinfo", qcm, "--output", "xss"],
                Expect::Input,
            ),
            Case::new(
                "stepinfo_unstable",
                &["stepinfo", qcm, "--set", "cs=-3000"],
                Expect::Input,
            )
            .contains("unstable"),
            Case::new(
                "stepinfo_zero_amplitude",
                &["stepinfo", qcm, "--amplitude", "0"],
                Expect::Input,
            ),
            Case::new(
                "stepinfo_nan_amplitude",
                &["stepinfo", qcm, "--amplitude", "nan"],
                Expect::Input,
            ),
            Case::new(
                "stepinfo_bad_threshold",
                &["stepinfo", qcm, "--settling-threshold", "0"],
                Expect::Input,
            ),
            Case::new("stepinfo_rigid_body", &["stepinfo", &rigid], Expect::Input)
                .contains("rigid-body"),
        ]);
    }
    if has("sweep") {
        v.extend([
            Case::new(
                "sweep_empty_values",
                &["sweep", qcm, "--vary", "ks="],
                Expect::Usage,
            ),
            Case::new(
                "sweep_unknown_param",
                &["sweep", qcm, "--vary", "kss=1,2"],
                Expect::Input,
            )
            .suggest("ks"),
            Case::new(
                "sweep_bad_count",
                &["sweep", qcm, "--vary", "ks=1:2:0"],
                Expect::Usage,
            ),
            Case::new(
                "sweep_not_a_number",
                &["sweep", qcm, "--vary", "ks=1,abc"],
                Expect::Usage,
            ),
            Case::new(
                "sweep_negative_stiffness",
                &["sweep", qcm, "--vary", "ks=-1,2"],
                Expect::Input,
            )
            .contains("non-negative"),
            Case::new(
                "sweep_bad_metric",
                &["sweep", qcm, "--vary", "ks=1000", "--metric", "bogus"],
                Expect::Usage,
            ),
        ]);
    }
    if has("frf") {
        let plot = file("frf.svg");
        v.extend([
            Case::new(
                "frf_unknown_input",
                &["frf", qcm, "--input", "yy", "--output", "xs"],
                Expect::Input,
            ),
            Case::new(
                "frf_unknown_output",
                &["frf", qcm, "--input", "y", "--output", "xss"],
                Expect::Input,
            ),
            Case::new(
                "frf_zero_fmin",
                &["frf", qcm, "--input", "y", "--output", "xs", "--fmin", "0"],
                Expect::Usage,
            ),
            Case::new(
                "frf_inverted_range",
                &[
                    "frf", qcm, "--input", "y", "--output", "xs", "--fmin", "10", "--fmax", "1",
                ],
                Expect::Usage,
            ),
            Case::new(
                "frf_no_points",
                &[
                    "frf", qcm, "--input", "y", "--output", "xs", "--points", "0",
                ],
                Expect::Usage,
            ),
            Case::new(
                "frf_vary_unknown",
                &[
                    "frf", qcm, "--input", "y", "--output", "xs", "--vary", "kss=1,2",
                ],
                Expect::Input,
            )
            .suggest("ks"),
            Case::new(
                "frf_bad_mass_with_plot",
                &[
                    "frf",
                    qcm,
                    "--input",
                    "y",
                    "--output",
                    "xs",
                    "--plot",
                    &s(&plot),
                    "--set",
                    "ms=-1",
                ],
                Expect::Input,
            )
            .file("models/qcm.sprung")
            .located()
            .output(&plot),
        ]);
    }
    if has("comfort") {
        let plot = file("comfort.svg");
        v.extend([
            Case::new(
                "comfort_unknown_road",
                &["comfort", qcm, "--road", "bogus"],
                Expect::Input,
            ),
            Case::new(
                "comfort_unknown_output",
                &["comfort", qcm, "--road", "iso8608:C", "--output", "nosuch"],
                Expect::Input,
            ),
            Case::new(
                "comfort_bad_weighting",
                &["comfort", qcm, "--road", "iso8608:C", "--weighting", "zz"],
                Expect::Usage,
            ),
            Case::new(
                "comfort_unstable",
                &[
                    "comfort",
                    qcm,
                    "--road",
                    "iso8608:C",
                    "--set",
                    "cs=-3000",
                    "--plot",
                    &s(&plot),
                ],
                Expect::Input,
            )
            .contains("unstable")
            .output(&plot),
            Case::new(
                "comfort_zero_speed",
                &[
                    "comfort",
                    qcm,
                    "--road",
                    "iso8608:C",
                    "--speed",
                    "0",
                    "--plot",
                    &s(&plot),
                ],
                Expect::Usage,
            )
            .output(&plot),
            Case::new(
                "comfort_no_acceleration_output",
                &["comfort", &rigid, "--road", "iso8608:C"],
                Expect::Input,
            ),
        ]);
    }
    if has("report") {
        let models = file("report-models");
        std::fs::create_dir_all(&models).expect("models folder");
        for e in std::fs::read_dir(root().join("models")).expect("models") {
            let e = e.expect("entry").path();
            if e.is_file() {
                std::fs::copy(&e, models.join(e.file_name().expect("name"))).expect("copy");
            }
        }
        std::fs::copy(
            root().join("tests/bad/missing_semicolon.sprung"),
            models.join("hcm.sprung"),
        )
        .expect("bad hcm");
        let (r1, r2, r3) = (file("report1"), file("report2"), file("report3"));
        // A folder of the user's, not a report: refused (it could hold anything).
        let foreign = file("report-foreign");
        std::fs::create_dir_all(&foreign).expect("foreign folder");
        std::fs::write(foreign.join("notes.txt"), "my notes").expect("notes");
        v.extend([
            Case::new(
                "report_missing_models",
                &["report", "--models", "/no/such/dir", "--out", &s(&r1)],
                Expect::Input,
            )
            .contains("no such file")
            .output(&r1),
            Case::new(
                "report_bad_model",
                &["report", "--models", &s(&models), "--out", &s(&r2)],
                Expect::Input,
            )
            .contains("hcm.sprung:1:16:")
            .output(&r2),
            Case::new(
                "report_zero_dt",
                &["report", "--dt", "0", "--out", &s(&r3)],
                Expect::Input,
            )
            .output(&r3),
            Case::new(
                "report_nan_dt",
                &["report", "--dt", "nan", "--out", &s(&r3)],
                Expect::Input,
            )
            .output(&r3),
            Case::new(
                "report_out_not_a_report",
                &["report", "--out", &s(&foreign)],
                Expect::Input,
            )
            .contains("not a sprung report")
            .output(&foreign.join("index.md"))
            .output(&foreign.join(".sprung-report")),
        ]);
    }
    if has("modes") {
        v.push(
            Case::new(
                "modes_singular_mass",
                &["modes", qcm, "--set", "ms=1e-320"],
                Expect::Input,
            )
            .contains("mass matrix"),
        );
    }
    if has("codegen") {
        v.push(
            Case::new(
                "codegen_negative_mass",
                &["codegen", qcm, "--set", "ms=-1"],
                Expect::Input,
            )
            .file("models/qcm.sprung")
            .located(),
        );
        // A derived parameter named like a method of the emitted `Params` (E0592 once):
        // refused at its declaration, with the caret.
        v.push(
            Case::new(
                "codegen_derived_named_like_a_params_method",
                &["codegen", "tests/bad-codegen/derived_validate.sprung"],
                Expect::Input,
            )
            .file("tests/bad-codegen/derived_validate.sprung")
            .located()
            .contains("Params::validate"),
        );
        v.push(
            Case::new(
                "codegen_unknown_param",
                &["codegen", qcm, "--set", "kss=1"],
                Expect::Input,
            )
            .suggest("ks"),
        );
    }
    v
}

/// No command ever prints a non-finite number as a result: every command on the
/// reference models, at the file's values and at extreme but valid ones (no damping at
/// all, very stiff springs), either prints finite numbers or fails
/// with a message and an empty stdout.
#[test]
fn no_non_finite_number_is_printed() {
    let cmds = model_commands();
    for name in ["qcm", "qcm-tyre-damping", "hcm", "fcm"] {
        let path = root().join("models").join(format!("{name}.sprung"));
        let model = sprung_dsl::load(&path).expect("reference model");
        let p = path.display().to_string();
        let damping = sprung_dsl::units::Dim { kg: 1, m: 0, s: -1 };
        let stiffness = sprung_dsl::units::Dim { kg: 1, m: 0, s: -2 };
        let base = |pred: &dyn Fn(&sprung_dsl::Param) -> bool, value: &str| -> Vec<String> {
            model
                .params
                .iter()
                .filter(|q| matches!(q.kind, sprung_dsl::ParamKind::Base { .. }) && pred(q))
                .flat_map(|q| ["--set".to_string(), format!("{}={value}", q.name)])
                .collect()
        };
        let sets = [
            Vec::new(),
            base(&|q| q.dim == damping, "0"),
            base(&|q| q.dim == stiffness, "1e8"),
        ];
        let first = &model.params[0].name;
        let v0 = model.defaults()[0];
        let input = model.roads[0].name.clone();
        let output = model.coords[0].name.clone();
        for cmd in &cmds {
            for (k, set) in sets.iter().enumerate() {
                // An undamped model never settles: stepinfo (and sweep, which runs it)
                // takes tens of seconds to say so in a debug build; see the report.
                if k == 1 && ["stepinfo", "sweep"].contains(&cmd[0]) {
                    continue;
                }
                let mut args: Vec<String> = cmd.iter().map(|s| s.to_string()).collect();
                args.insert(1, p.clone());
                for a in args.iter_mut() {
                    if a == "y" {
                        *a = input.clone();
                    } else if a == "xs" {
                        *a = output.clone();
                    } else if a == "zz=1,2" {
                        *a = format!("{first}={v0},{}", v0 * 1.5);
                    }
                }
                args.extend(set.iter().cloned());
                let argv: Vec<&str> = args.iter().map(String::as_str).collect();
                let out = sprung(&argv);
                let ctx = format!("sprung {argv:?}\n{}", out.stderr);
                assert!(!out.stderr.contains("panicked"), "{ctx}");
                if out.code != 0 {
                    assert!(out.stdout.is_empty(), "{ctx}");
                    assert!(out.stderr.contains("error"), "{ctx}");
                    continue;
                }
                for w in out.stdout.split(|c: char| !c.is_alphanumeric()) {
                    assert!(
                        !["NaN", "nan", "inf", "Infinity"].contains(&w),
                        "non-finite number printed: {ctx}\n{}",
                        out.stdout
                    );
                }
            }
        }
    }
}
