//! `sprung road`, `simulate`, `stepinfo`, `sweep` and `report` end to end.

use crate::common::{report, root, scratch, sprung, sprung_ok};
use sprung_analysis::FromEvaluated;

fn csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| {
                    let x: f64 = v.parse().unwrap_or_else(|_| panic!("bad number `{v}`"));
                    assert!(x.is_finite());
                    x
                })
                .collect()
        })
        .collect();
    (head, rows)
}

#[test]
fn road_profiles_as_csv() {
    let (head, rows) = csv(&sprung_ok(&[
        "road", "irc", "--length", "5", "--dx", "0.05",
    ]));
    assert_eq!(head, ["x", "z"]);
    assert_eq!(rows.len(), 101);
    // The crest of the IRC breaker: 0.1 m at 1.85 m; zero past 3.7 m.
    assert!((rows[37][0] - 1.85).abs() < 1e-12);
    assert!((rows[37][1] - 0.1).abs() < 1e-9);
    assert_eq!(rows[80][1], 0.0);
    let (_, s) = csv(&sprung_ok(&[
        "road",
        "step:h=0.05,x0=1",
        "--length",
        "2",
        "--dx",
        "0.5",
    ]));
    let z: Vec<f64> = s.iter().map(|r| r[1]).collect();
    assert_eq!(z, [0.0, 0.0, 0.05, 0.05, 0.05]);
    // Random roads: seeded.
    let a = sprung_ok(&["road", "iso8608:C", "--length", "50", "--seed", "3"]);
    let b = sprung_ok(&["road", "iso8608:C", "--length", "50", "--seed", "3"]);
    let c = sprung_ok(&["road", "iso8608:C", "--length", "50", "--seed", "4"]);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn bad_road_specs_are_input_errors() {
    for (spec, want) in [
        ("stp:1", "unknown kind `stp`"),
        ("iso8608:Q", "expected one letter A to H"),
        ("cleat:h=0.1", "missing `l=`"),
        ("file:/no/such/file.csv", "cannot read the road profile"),
    ] {
        let o = sprung(&["road", spec]);
        assert_eq!(o.code, 1, "{spec}");
        assert!(o.stdout.is_empty());
        assert!(o.stderr.contains(want), "{spec}: {}", o.stderr);
    }
}

#[test]
fn simulate_prints_time_and_every_output() {
    let out = sprung_ok(&[
        "simulate",
        "models/qcm.sprung",
        "--road",
        "irc",
        "--speed",
        "6.94",
        "--duration",
        "1",
        "--dt",
        "0.01",
    ]);
    let (head, rows) = csv(&out);
    assert_eq!(
        head,
        [
            "t",
            "xs",
            "xu",
            "body_acc",
            "travel",
            "tyre_defl",
            "tyre_force"
        ]
    );
    assert_eq!(rows.len(), 101);
    assert!(rows.iter().all(|r| r.len() == 7));
    assert!((rows[100][0] - 1.0).abs() < 1e-12);
    // The body rises over the bump.
    assert!(rows.iter().map(|r| r[1]).fold(0.0, f64::max) > 0.05);
    let sel = sprung_ok(&[
        "simulate",
        "models/bcm.sprung",
        "--road",
        "step:0.1",
        "--duration",
        "0.5",
        "--output",
        "theta",
        "--output",
        "tyre_force_r",
    ]);
    let (head, rows) = csv(&sel);
    assert_eq!(head, ["t", "theta", "tyre_force_r"]);
    // The rear tyre meets the step 2.8 m / 10 m/s = 0.28 s after the front (before it,
    // only the body's small coupled motion loads it).
    let first_move = rows.iter().find(|r| r[2].abs() > 5000.0).unwrap()[0];
    assert!((0.279..0.29).contains(&first_move), "{first_move}");
}

#[test]
fn simulate_methods_agree_and_files_are_written() {
    let run = |m: &str| {
        csv(&sprung_ok(&[
            "simulate",
            "models/fcm.sprung",
            "--road",
            "harmonic:h=0.05,l=2,track=left",
            "--duration",
            "1",
            "--dt",
            "0.0005",
            "--method",
            m,
        ]))
        .1
    };
    let (f, r) = (run("foh"), run("rk4"));
    let scale = f
        .iter()
        .flat_map(|row| row[1..].iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = f
        .iter()
        .zip(&r)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0f64, f64::max);
    assert!(diff < 1e-4 * scale, "{diff} vs {scale}");
    let d = scratch("analysis", "sim");
    let csv_path = d.join("r.csv");
    let svg_path = d.join("r.svg");
    let o = sprung(&[
        "simulate",
        "models/qcm.sprung",
        "--road",
        "pothole:d=0.05,l=0.4",
        "--duration",
        "0.5",
        "--out",
        csv_path.to_str().unwrap(),
        "--plot",
        svg_path.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.is_empty());
    assert!(std::fs::read_to_string(&csv_path)
        .unwrap()
        .starts_with("t,xs,xu,"));
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.contains("</svg>") && svg.contains("t (s)"));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn unstable_models_are_refused_without_numbers() {
    for args in [
        vec![
            "simulate",
            "models/qcm.sprung",
            "--road",
            "irc",
            "--set",
            "cs=-3000",
        ],
        vec!["stepinfo", "models/qcm.sprung", "--set", "cs=-3000"],
        vec![
            "sweep",
            "models/qcm.sprung",
            "--vary",
            "cs=-3000",
            "--format",
            "json",
        ],
    ] {
        let o = sprung(&args);
        if args[0] == "sweep" {
            // A sweep reports the unstable combination in its row, never a number.
            assert_eq!(o.code, 0);
            let j: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
            assert!(j["rows"][0]["error"]
                .as_str()
                .unwrap()
                .starts_with("unstable"));
            assert!(j["rows"][0]["overshoot"].is_null());
            continue;
        }
        assert_eq!(o.code, 1, "{args:?}");
        assert!(o.stdout.is_empty());
        assert!(
            o.stderr.contains("unstable: eigenvalue with real part"),
            "{}",
            o.stderr
        );
        // No number that is not one (the command `stepinfo` contains the letters `inf`).
        let words: Vec<&str> = o
            .stderr
            .split(|c: char| !(c.is_alphanumeric() || c == '.'))
            .collect();
        assert!(
            !words
                .iter()
                .any(|w| ["NaN", "inf", "Inf", "infinity"].contains(w)),
            "{}",
            o.stderr
        );
    }
}

#[test]
fn stepinfo_json_contract() {
    let out = sprung_ok(&[
        "stepinfo",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--amplitude",
        "0.1",
        "--format",
        "json",
    ]);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "rise_time",
        "settling_time",
        "overshoot",
        "peak",
        "peak_time",
        "steady_state",
    ] {
        assert!(j[k].is_f64(), "{k}: {}", j[k]);
    }
    assert!((j["steady_state"].as_f64().unwrap() - 0.1).abs() < 1e-12);
    // Overshoot is the peak over the final value.
    let os = j["overshoot"].as_f64().unwrap();
    let pk = j["peak"].as_f64().unwrap();
    assert!((os - 100.0 * (pk - 0.1) / 0.1).abs() < 1e-9);
    // A final value of zero: null, with the reason, never NaN.
    let out = sprung_ok(&[
        "stepinfo",
        "models/qcm.sprung",
        "--output",
        "travel",
        "--format",
        "json",
    ]);
    assert!(!out.contains("NaN"));
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(j["rise_time"].is_null() && j["overshoot"].is_null());
    assert!(j["notes"]["rise_time"]
        .as_str()
        .unwrap()
        .contains("final value is 0"));
    assert!(j["peak"].as_f64().unwrap() > 0.0);
    // Names are checked.
    let o = sprung(&["stepinfo", "models/qcm.sprung", "--output", "body"]);
    assert_eq!(o.code, 1);
    assert!(o
        .stderr
        .contains("unknown output `body`; expected one of: xs, xu, body_acc"));
    let o = sprung(&[
        "stepinfo",
        "models/qcm-tyre-damping.sprung",
        "--input",
        "y'",
    ]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("is a road velocity"), "{}", o.stderr);
}

#[test]
fn stepinfo_text_and_tyre_damping() {
    let t = sprung_ok(&[
        "stepinfo",
        "models/qcm-tyre-damping.sprung",
        "--output",
        "tyre_force",
        "--amplitude",
        "0.1",
    ]);
    assert!(t.contains("rise_time") && t.contains("peak"));
    // The tyre force reads the road velocity: the Dirac part is named, not printed.
    assert!(t.contains("Dirac impulse of weight 30"), "{t}");
}

#[test]
fn stepinfo_of_a_nonlinear_model_comes_from_its_simulation() {
    // The kerb drop of the nonlinear quarter car: the wheel leaves the road and the
    // rebound stop catches it; the largest extension is the reference's 84.88 mm.
    let out = sprung_ok(&[
        "stepinfo",
        "models/qcm-nonlinear.sprung",
        "--output",
        "travel",
        "--amplitude=-0.1",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let peak = v["peak"].as_f64().unwrap();
    assert!((peak - 0.08488).abs() < 5e-5, "{peak}");
    assert!(v["notes"]["method"]
        .as_str()
        .unwrap()
        .contains("from the nonlinear simulation"));
    // The linear model's metrics stay exact (no such note).
    let lin = sprung_ok(&["stepinfo", "models/qcm.sprung", "--format", "json"]);
    assert!(!lin.contains("nonlinear simulation"));
}

#[test]
fn sweep_is_cartesian_ordered_and_deterministic() {
    let args = [
        "sweep",
        "models/bcm.sprung",
        "--vary",
        "m=400,500,600",
        "--vary",
        "k1=15000:25000:3",
        "--vary",
        "c1=1000,1500,2000",
        "--metric",
        "overshoot",
        "--metric",
        "peak_time",
        "--input",
        "y1",
        "--output",
        "x",
        "--amplitude",
        "0.1",
        "--format",
        "csv",
    ];
    let a = sprung_ok(&args);
    let b = sprung_ok(&args);
    assert_eq!(a, b);
    let mut lines = a.lines();
    assert_eq!(lines.next().unwrap(), "m,k1,c1,overshoot,peak_time,error");
    let rows: Vec<Vec<&str>> = a.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 27);
    assert_eq!(rows[0][..3], ["400", "15000", "1000"]);
    assert_eq!(rows[1][..3], ["400", "15000", "1500"]);
    assert_eq!(rows[3][..3], ["400", "20000", "1000"]);
    assert_eq!(rows[26][..3], ["600", "25000", "2000"]);
    // Each row equals a single stepinfo run with those values.
    let one = sprung_ok(&[
        "stepinfo",
        "models/bcm.sprung",
        "--set",
        "m=500",
        "--set",
        "k1=20000",
        "--set",
        "c1=1500",
        "--input",
        "y1",
        "--output",
        "x",
        "--amplitude",
        "0.1",
        "--format",
        "json",
    ]);
    let j: serde_json::Value = serde_json::from_str(&one).unwrap();
    let row = &rows[13];
    assert_eq!(row[..3], ["500", "20000", "1500"]);
    assert_eq!(
        row[3].parse::<f64>().unwrap(),
        j["overshoot"].as_f64().unwrap()
    );
    // Markdown and text.
    let md = sprung_ok(&[
        "sweep",
        "models/qcm.sprung",
        "--vary",
        "ms=500:1000:3",
        "--format",
        "markdown",
    ]);
    assert!(md.starts_with("| ms (kg) | rise_time (s) |"));
    assert_eq!(md.lines().count(), 5);
    let bad = sprung(&["sweep", "models/qcm.sprung", "--vary", "ms=-1,500"]);
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("expected a positive value"),
        "{}",
        bad.stderr
    );
    let bad = sprung(&["sweep", "models/qcm.sprung", "--vary", "ms=1:2"]);
    assert_eq!(bad.code, 2);
}

#[test]
fn report_writes_the_study() {
    let d = scratch("analysis", "report");
    let out = d.join("report");
    let models = root().join("models");
    let args = [
        "report",
        "--out",
        out.to_str().unwrap(),
        "--models",
        models.to_str().unwrap(),
        "--dt",
        "0.005",
    ];
    let o = sprung(&args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    for section in [
        "## 1 Quarter car",
        "### 1.1 Step response",
        "### 1.2 Step metrics over sprung and unsprung mass",
        "### 1.3 Suspension stiffness, damping and tyre stiffness, one at a time",
        "### 1.4 Road inputs",
        "## 2 Bicycle model",
        "### 2.3 A bump at several speeds",
        "## 3 Roll half car",
        "## 4 Full car",
        "### 4.3 A single bump at several speeds",
        "## 5 The thesis's claims against the numbers",
    ] {
        assert!(index.contains(section), "missing {section}");
    }
    assert!(index.contains("confirmed") && index.contains("In all:"));
    assert!(!index.contains("NaN") && !index.contains("inf "));
    // Every linked figure and table exists.
    for link in index.split("](").skip(1) {
        let target = &link[..link.find(')').unwrap()];
        if !target.starts_with('#') {
            assert!(out.join(target).exists(), "missing {target}");
        }
    }
    assert!(out.join("figures/qcm_step.svg").exists());
    assert!(out.join("tables/qcm_sweep_ms_mu_xs.md").exists());
    // A failing run (no models there) leaves the previous report untouched.
    let bad = sprung(&[
        "report",
        "--out",
        out.to_str().unwrap(),
        "--models",
        d.join("nowhere").to_str().unwrap(),
    ]);
    assert_eq!(bad.code, 1);
    assert_eq!(
        std::fs::read_to_string(out.join("index.md")).unwrap(),
        index
    );
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers, [std::ffi::OsString::from("report")]);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn sweep_road_metrics() {
    let out = sprung_ok(&[
        "sweep",
        "models/qcm.sprung",
        "--vary",
        "ms=500,1000",
        "--road",
        "iso8608:C",
        "--speed",
        "20",
        "--duration",
        "4",
        "--metric",
        "road_rms",
        "--output",
        "body_acc",
        "--format",
        "csv",
    ]);
    let rows: Vec<Vec<&str>> = out.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows[0], ["ms", "road_rms", "error"]);
    let (a, b): (f64, f64) = (rows[1][1].parse().unwrap(), rows[2][1].parse().unwrap());
    // A heavier body is accelerated less by the same road.
    assert!(b < a && b > 0.0, "{a} {b}");
    // The same number as one simulation.
    let sim = sprung_ok(&[
        "simulate",
        "models/qcm.sprung",
        "--road",
        "iso8608:C",
        "--speed",
        "20",
        "--duration",
        "4",
        "--output",
        "body_acc",
    ]);
    let v: Vec<f64> = sim
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    assert!((rms - a).abs() < 1e-9 * a, "{rms} vs {a}");
    let o = sprung(&[
        "sweep",
        "models/qcm.sprung",
        "--vary",
        "ms=500",
        "--metric",
        "road_rms",
    ]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("need --road"));
}

#[test]
fn undamped_step_is_refused_at_once_as_marginally_stable() {
    let o = sprung(&[
        "stepinfo",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--set",
        "cs=0",
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stdout.is_empty());
    assert!(o.stderr.contains("marginally stable"), "{}", o.stderr);
    assert!(
        o.stderr.contains("expected damping on every mode"),
        "{}",
        o.stderr
    );
}

#[test]
fn report_out_never_deletes_a_file_it_did_not_write() {
    let d = scratch("analysis", "report-safety");
    let models = root().join("models");
    let out = d.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "my notes").unwrap();
    // A non-empty folder that is not a report: refused, named, untouched.
    let o = report(&out, &models, &[]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stdout.is_empty());
    assert!(o.stderr.contains(out.to_str().unwrap()), "{}", o.stderr);
    assert!(
        o.stderr.contains("not a sprung report") && o.stderr.contains("--force"),
        "{}",
        o.stderr
    );
    let names = |p: &std::path::Path| {
        let mut v: Vec<String> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&out), ["notes.txt"]);
    assert_eq!(names(&d), ["mine"]);
    // With --force the report goes in beside the user's file, and marks its own files.
    let o = report(&out, &models, &["--force"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "my notes"
    );
    let marker = std::fs::read_to_string(out.join(".sprung-report")).unwrap();
    let listed: Vec<&str> = marker.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(listed.contains(&"index.md") && listed.contains(&"tables/qcm_step.md"));
    assert!(!listed.contains(&"notes.txt"));
    for f in &listed {
        assert!(out.join(f).is_file(), "{f}");
    }
    // A rerun over the report needs no --force: it replaces its own files, deletes the
    // ones it listed and no longer writes, and keeps every other file, even one that
    // sits among its tables or that a tampered marker names.
    std::fs::write(out.join("tables/mine.md"), "my table").unwrap();
    std::fs::write(out.join("figures/stale.svg"), "<svg/>").unwrap();
    std::fs::write(d.join("outside.txt"), "outside").unwrap();
    std::fs::write(
        out.join(".sprung-report"),
        format!("{marker}figures/stale.svg\nnotes.txt\n../outside.txt\n/etc/hostname\n"),
    )
    .unwrap();
    std::fs::write(out.join("index.md"), "an old report").unwrap();
    let o = report(&out, &models, &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(std::fs::read_to_string(out.join("index.md"))
        .unwrap()
        .starts_with("# Vibration"));
    assert!(!out.join("figures/stale.svg").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "my notes"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("tables/mine.md")).unwrap(),
        "my table"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("outside.txt")).unwrap(),
        "outside"
    );
    let again = std::fs::read_to_string(out.join(".sprung-report")).unwrap();
    assert_eq!(again, marker);
    // A user's file where the report writes one is refused even with --force, before
    // anything is written or deleted.
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("index.md"), "my index").unwrap();
    let o = report(&other, &models, &["--force"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("`index.md`"), "{}", o.stderr);
    assert_eq!(names(&other), ["index.md"]);
    assert_eq!(
        std::fs::read_to_string(other.join("index.md")).unwrap(),
        "my index"
    );
    // A report of an earlier version (no marker; nothing but its index, tables and
    // figures) is a previous report; with any other file in it, it is not.
    let legacy = d.join("legacy");
    std::fs::create_dir_all(legacy.join("tables")).unwrap();
    std::fs::create_dir_all(legacy.join("figures")).unwrap();
    let title = "# Vibration of vehicle suspension models: the thesis study on corrected models\n";
    std::fs::write(legacy.join("index.md"), format!("{title}\nold")).unwrap();
    std::fs::write(legacy.join("tables/qcm_step.md"), "old").unwrap();
    std::fs::write(legacy.join("notes.txt"), "my notes").unwrap();
    let o = report(&legacy, &models, &[]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("not a sprung report"), "{}", o.stderr);
    std::fs::remove_file(legacy.join("notes.txt")).unwrap();
    let o = report(&legacy, &models, &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_ne!(
        std::fs::read_to_string(legacy.join("tables/qcm_step.md")).unwrap(),
        "old"
    );
    assert!(legacy.join(".sprung-report").is_file());
    // A file at the output path is refused.
    let o = report(&d.join("outside.txt"), &models, &["--force"]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("is not a folder"), "{}", o.stderr);
    assert_eq!(names(&d), ["legacy", "mine", "other", "outside.txt"]);
    std::fs::remove_dir_all(&d).ok();
}

/// The sections of a report's `index.md` on the other models (`## 2` to `## 4`).
fn after_quarter(index: &str) -> &str {
    &index[index.find("## 2 Bicycle model").unwrap()..index.find("## 5 The thesis").unwrap()]
}

#[test]
fn report_reads_its_models() {
    let d = scratch("analysis", "report-models");
    let models = d.join("models");
    std::fs::create_dir_all(&models).unwrap();
    for e in std::fs::read_dir(root().join("models")).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, models.join(p.file_name().unwrap())).unwrap();
        }
    }
    let qcm = models.join("qcm.sprung");
    let text = std::fs::read_to_string(&qcm).unwrap();
    assert!(text.contains("param ms: kg = 500;"));
    std::fs::write(
        &qcm,
        text.replace("param ms: kg = 500;", "param ms: kg = 550;"),
    )
    .unwrap();
    let nl = models.join("qcm-nonlinear.sprung");
    let nl_text = std::fs::read_to_string(&nl).unwrap();
    assert!(nl_text.contains("param ms: kg = 500;"));
    std::fs::write(
        &nl,
        nl_text.replace("param ms: kg = 500;", "param ms: kg = 550;"),
    )
    .unwrap();
    let o = report(&d.join("bundled"), &root().join("models"), &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = report(&d.join("mine"), &models, &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let bundled = std::fs::read_to_string(d.join("bundled/index.md")).unwrap();
    let mine = std::fs::read_to_string(d.join("mine/index.md")).unwrap();
    // The static wheel load is (ms + mu) g: (500 + 50) 9.81 = 5396 N bundled, (550 + 50)
    // 9.81 = 5886 N with the copy; the prose quotes the copy's values.
    for (index, load, ms, top) in [
        (&bundled, "5396", "500", "1000"),
        (&mine, "5886", "550", "1100"),
    ] {
        assert!(
            index.contains(&format!("times the static wheel load ({load} N)")),
            "{load}"
        );
        assert!(index.contains(&format!("(static load {load} N at ms = {ms}, mu = 50)")));
        assert!(index.contains(&format!(
            "Around ms = {ms} kg, mu = 50 kg, ks = 21000 N/m, cs = 1500 N s/m, kt = 150000 N/m;"
        )));
        assert!(index.contains(&format!("over ms = {ms}..{top} kg x mu = 50..350 kg")));
        // The quarter car's mass against a quarter of the full car's body, from the
        // values read.
        assert!(index.contains(&format!(
            "`ms = {ms} kg` is described as a quarter of the body, but a quarter of the full car's body (`fcm`, m = 1500 kg) is 375 kg"
        )));
    }
    for stale in ["5396", "ms = 500 kg", "ms = 500,"] {
        assert!(!mine.contains(stale), "{stale}");
    }
    // Section 6 reads the nonlinear quarter car, whose copy is heavier too: its static
    // tyre load comes from the copy's equilibrium under gravity.
    assert!(bundled.contains("(5396 N on the quarter car)"));
    assert!(mine.contains("(5886 N on the quarter car)"));
    let svg = std::fs::read_to_string(d.join("mine/figures/qcm_sweep_masses.svg")).unwrap();
    assert!(svg.contains("ms = 550 kg") && !svg.contains("ms = 500 kg"));
    // Only the quarter car reads `ms`: the other models' sections are the bundled ones.
    assert_eq!(after_quarter(&mine), after_quarter(&bundled));
    assert_ne!(mine, bundled);
    // A model without a parameter the study needs: an error naming it, no report.
    std::fs::write(&qcm, text.replace("ms", "mb")).unwrap();
    let o = report(&d.join("broken"), &models, &[]);
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("parameter `ms`"), "{}", o.stderr);
    assert!(!d.join("broken").exists());
    // An overdamped quarter car (no oscillatory mode) is a study like any other: its
    // modes are found by what moves, not by their place among the oscillatory ones.
    assert!(text.contains("param cs: N*s/m = 1500;"));
    std::fs::write(
        &qcm,
        text.replace("param cs: N*s/m = 1500;", "param cs: N*s/m = 30000;"),
    )
    .unwrap();
    let o = report(&d.join("overdamped"), &models, &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let index = std::fs::read_to_string(d.join("overdamped/index.md")).unwrap();
    assert!(
        index.contains("| heave (real pole, no oscillation) | 0.1127 | 1.000 | xs heave |"),
        "{index}"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn rk4_warns_outside_its_stability_region() {
    let run = |dt: Option<&str>| {
        let mut args = vec![
            "simulate",
            "models/fcm.sprung",
            "--road",
            "step:0.05",
            "--method",
            "rk4",
            "--duration",
            "1",
        ];
        if let Some(dt) = dt {
            args.extend(["--dt", dt]);
        }
        sprung(&args)
    };
    let o = run(Some("0.1"));
    assert!(
        o.stderr.contains("warning:") && o.stderr.contains("outside the stability region of RK4"),
        "{}",
        o.stderr
    );
    let tail = o
        .stderr
        .split("the largest stable step is ")
        .nth(1)
        .unwrap();
    let named: f64 = tail.split(' ').next().unwrap().parse().unwrap();
    // The step named is stable and 1 % more is not, by the stability polynomial.
    let ev = sprung_derivation::evaluate_file(&root().join("models/fcm.sprung"), &[]).unwrap();
    let lti = sprung_analysis::lti::Lti::from_evaluated(&ev);
    assert!(lti.rk4_stable(named), "{named}");
    assert!(!lti.rk4_stable(1.01 * named), "{named}");
    // The default step and the named one: no warning, a bounded response.
    for dt in [None, Some(named.to_string())] {
        let o = run(dt.as_deref());
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(!o.stderr.contains("warning"), "{dt:?}: {}", o.stderr);
        let (_, rows) = csv(&o.stdout);
        assert!(rows.iter().flatten().all(|v| v.abs() < 1e6), "{dt:?}");
    }
    let o = run(Some(&(1.01 * named).to_string()));
    assert!(
        o.stderr.contains("outside the stability region"),
        "{}",
        o.stderr
    );
    // zoh is exact at any step: no warning.
    let o = sprung(&[
        "simulate",
        "models/fcm.sprung",
        "--road",
        "step:0.05",
        "--dt",
        "0.1",
    ]);
    assert_eq!(o.code, 0);
    assert!(o.stderr.is_empty(), "{}", o.stderr);
}

#[test]
fn random_roads_default_to_coherent_tracks_on_two_track_models() {
    let sim = |model: &str, tracks: Option<&str>| {
        let mut args = vec![
            "simulate",
            model,
            "--road",
            "iso8608:C",
            "--speed",
            "20",
            "--duration",
            "2",
            "--dt",
            "0.005",
            "--output",
            "phi",
        ];
        if let Some(t) = tracks {
            args.extend(["--tracks", t]);
        }
        sprung_ok(&args)
    };
    let default = sim("models/fcm.sprung", None);
    assert_eq!(default, sim("models/fcm.sprung", Some("coherent")));
    let (_, identical) = csv(&sim("models/fcm.sprung", Some("identical")));
    assert!(identical.iter().all(|r| r[1].abs() < 1e-12));
    let (_, rolls) = csv(&default);
    assert!(rolls.iter().any(|r| r[1].abs() > 1e-4));
    assert_eq!(
        sim("models/hcm.sprung", None),
        sim("models/hcm.sprung", Some("coherent"))
    );
    // comfort says which tracks it used: coherent for the full car, identical for the
    // single-track quarter car.
    let comfort = |model: &str| sprung_ok(&["comfort", model, "--road", "iso8608:C", "--no-time"]);
    assert!(comfort("models/fcm.sprung").contains("(coherent tracks)"));
    assert!(comfort("models/qcm.sprung").contains("(identical tracks)"));
    // sweep's road runs too.
    let sw = |tracks: Option<&str>| {
        let mut args = vec![
            "sweep",
            "models/fcm.sprung",
            "--vary",
            "kR=5000,10000",
            "--road",
            "iso8608:C",
            "--output",
            "roll_acc",
            "--duration",
            "2",
            "--format",
            "csv",
        ];
        if let Some(t) = tracks {
            args.extend(["--tracks", t]);
        }
        sprung_ok(&args)
    };
    assert_eq!(sw(None), sw(Some("coherent")));
    assert_ne!(sw(None), sw(Some("identical")));
}

#[test]
fn step_amplitude_in_text_headers() {
    let s = sprung_ok(&["stepinfo", "models/qcm.sprung", "--amplitude", "0.1"]);
    assert!(s.starts_with("step of 0.1 m on `y` -> `xs` (m)\n"), "{s}");
    let s = sprung_ok(&[
        "stepinfo",
        "models/qcm-active.sprung",
        "--input",
        "u",
        "--amplitude",
        "100",
    ]);
    assert!(s.starts_with("step of 100 N on `u` -> "), "{s}");
    let s = sprung_ok(&[
        "sweep",
        "models/qcm.sprung",
        "--vary",
        "ms=500,600",
        "--amplitude",
        "0.05",
    ]);
    assert!(
        s.starts_with("sweep of qcm: step of 0.05 m on `y` -> `xs`\n"),
        "{s}"
    );
}

/// A pitching model whose roads have no positions gets no wheelbase delay: `simulate` and
/// `comfort` say so at the first such road; the bundled bicycle car, whose roads have
/// positions, gets no such warning.
#[test]
fn roads_without_positions_are_warned_about_when_driven() {
    let dir = std::env::temp_dir().join(format!("sprung-roads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(crate::common::model_path("bcm.sprung")).unwrap();
    let unplaced = text
        .replace("road y1 at (a1, 0);", "road y1;")
        .replace("road y2 at (-a2, 0);", "road y2;");
    assert_ne!(text, unplaced, "bcm.sprung places its roads");
    let file = dir.join("bcm.sprung");
    std::fs::write(&file, &unplaced).unwrap();
    let line = unplaced.lines().position(|l| l == "road y1;").unwrap() + 1;
    let f = file.display().to_string();
    for args in [
        vec![
            "simulate",
            f.as_str(),
            "--road",
            "bump:h=0.05,l=2",
            "--speed",
            "10",
            "--duration",
            "0.5",
        ],
        vec![
            "comfort",
            f.as_str(),
            "--road",
            "iso8608:C",
            "--speed",
            "20",
            "--duration",
            "4",
        ],
    ] {
        let out = crate::common::sprung(&args);
        assert_eq!(out.code, 0, "{args:?}: {}", out.stderr);
        let want = format!("{f}:{line}:6: warning: road `y1`, `y2` have no position");
        assert!(out.stderr.contains(&want), "{args:?}: {}", out.stderr);
    }
    let bundled = crate::common::sprung(&[
        "simulate",
        "models/bcm.sprung",
        "--road",
        "bump:h=0.05,l=2",
        "--speed",
        "10",
        "--duration",
        "0.5",
    ]);
    assert_eq!(bundled.code, 0);
    assert!(
        !bundled.stderr.contains("no position"),
        "{}",
        bundled.stderr
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep of a nonlinear model simulates it at every combination: the bump stop's gap,
/// which the linearisation does not see, moves the travel's peak, and each row equals
/// `sprung stepinfo` (from the simulation) at its values; `--linearised` sweeps the
/// linearisation (every row the same) and says so. A road sweep runs the nonlinear
/// simulation too: the tyre that lifts off on a drop clamps its load at zero.
#[test]
fn a_nonlinear_sweep_simulates_the_nonlinear_model() {
    let sweep = |extra: &[&str]| {
        let mut a = vec![
            "sweep",
            "models/qcm-nonlinear.sprung",
            "--vary",
            "gap_bump=0.03,0.05,0.08",
            "--output",
            "travel",
            "--metric",
            "peak",
            "--amplitude",
            "0.1",
            "--format",
            "json",
        ];
        a.extend_from_slice(extra);
        let out = sprung(&a);
        assert_eq!(out.code, 0, "{}", out.stderr);
        let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
        (v, out.stderr)
    };
    let (nl, note) = sweep(&[]);
    assert_eq!(nl["nonlinear"], true);
    assert!(note.contains("simulates the nonlinear model"), "{note}");
    let peaks: Vec<f64> = nl["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["peak"].as_f64().unwrap())
        .collect();
    // A wider gap lets the suspension compress further before the stop takes over.
    assert!(peaks[0] < peaks[1] && peaks[1] < peaks[2], "{peaks:?}");
    let one = sprung_ok(&[
        "stepinfo",
        "models/qcm-nonlinear.sprung",
        "--set",
        "gap_bump=0.05",
        "--output",
        "travel",
        "--amplitude",
        "0.1",
        "--format",
        "json",
    ]);
    let j: serde_json::Value = serde_json::from_str(&one).unwrap();
    assert_eq!(peaks[1], j["peak"].as_f64().unwrap());
    let (lin, note) = sweep(&["--linearised"]);
    assert_eq!(lin["nonlinear"], false);
    assert!(note.contains("linearisation"), "{note}");
    let lp: Vec<f64> = lin["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["peak"].as_f64().unwrap())
        .collect();
    assert!(lp.iter().all(|p| *p == lp[0]), "{lp:?}");
    // The linearisation (soft-compression damper at its mean slope, stops open) is none
    // of the simulated rows.
    assert!(
        peaks.iter().all(|p| (p - lp[0]).abs() > 1e-3),
        "{peaks:?} {lp:?}"
    );
    // A road sweep runs the nonlinear simulation: on a 0.1 m drop its peak tyre load is
    // the one `sprung simulate` prints at the same values (the wheel lifts off and lands).
    let out = sprung_ok(&[
        "sweep",
        "models/qcm-nonlinear.sprung",
        "--vary",
        "ms=450,550",
        "--output",
        "tyre_load",
        "--metric",
        "road_peak",
        "--road",
        "step:-0.1,x0=1",
        "--duration",
        "2",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let peak = v["rows"][0]["road_peak"].as_f64().unwrap();
    let csv = sprung_ok(&[
        "simulate",
        "models/qcm-nonlinear.sprung",
        "--set",
        "ms=450",
        "--road",
        "step:-0.1,x0=1",
        "--duration",
        "2",
        "--format",
        "csv",
    ]);
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| h.starts_with("tyre_load"))
        .unwrap();
    let sim = lines
        .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap().abs())
        .fold(0.0f64, f64::max);
    assert!((peak - sim).abs() <= 1e-9 * sim, "{peak} against {sim}");
    assert!(v["rows"][1]["road_peak"].as_f64().unwrap() > peak);
}

/// A nonlinear model's step response depends on the step's height (a 1 m step, the
/// linear default, lifts its wheel off the road and closes its stops): `stepinfo` and a
/// step-metric `sweep` ask for `--amplitude` (a usage error, exit 2); a linear model and
/// `--linearised` keep the unit step, whose metrics scale.
#[test]
fn a_nonlinear_step_needs_its_height() {
    let nl = "models/qcm-nonlinear.sprung";
    for args in [
        vec!["stepinfo", nl],
        vec![
            "sweep",
            nl,
            "--vary",
            "gap_bump=0.03,0.05",
            "--metric",
            "peak",
        ],
    ] {
        let r = sprung(&args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains("expected --amplitude"), "{}", r.stderr);
        assert!(r.stdout.is_empty());
    }
    let lin = sprung_ok(&["stepinfo", "models/qcm.sprung", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&lin).unwrap();
    assert_eq!(v["amplitude"], 1.0);
    let r = sprung(&[
        "sweep",
        nl,
        "--vary",
        "gap_bump=0.03,0.05",
        "--metric",
        "peak",
        "--linearised",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let given = sprung_ok(&["stepinfo", nl, "--amplitude", "0.05", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&given).unwrap();
    assert_eq!(v["amplitude"], 0.05);
}

/// `frf --vary` reads the grammar of `sweep --vary`: a range `from:to:count` gives the
/// curves of the list it stands for.
#[test]
fn frf_vary_takes_the_sweep_grammar() {
    let run = |vary: &str| -> serde_json::Value {
        let out = sprung_ok(&[
            "frf",
            "models/qcm.sprung",
            "--input",
            "y",
            "--output",
            "xs",
            "--points",
            "20",
            "--vary",
            vary,
            "--format",
            "json",
        ]);
        serde_json::from_str(&out).unwrap()
    };
    let range = run("ks=15000:30000:3");
    let list = run("ks=15000,22500,30000");
    assert_eq!(range["curves"].as_array().unwrap().len(), 3);
    assert_eq!(range, list);
    let bad = sprung(&[
        "frf",
        "models/qcm.sprung",
        "--input",
        "y",
        "--output",
        "xs",
        "--vary",
        "ks=1:2",
    ]);
    assert_eq!(bad.code, 2, "{}", bad.stderr);
    assert!(bad.stderr.contains("FROM:TO:COUNT"), "{}", bad.stderr);
}
