//! `sprung road`, `simulate`, `stepinfo`, `sweep` and `report` end to end.

use crate::common::{root, sprung, sprung_ok};

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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
    let d = temp("sim");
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
        assert!(!o.stderr.contains("NaN") && !o.stderr.contains("inf"));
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
    let d = temp("report");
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
