//! `sprung simulate` with every input its own signal, end to end: the CLI against the
//! vendored `scipy.signal.lsim` reference (`analysis/tests/data/inputs_linear.py`), a run
//! continued from its JSON's final state, the note that names undriven inputs, a file road
//! on one track, and a road in time against the same road in distance.

use serde_json::Value;

use crate::common::{model_path, root, scratch, sprung, sprung_ok};

fn data(name: &str) -> String {
    root()
        .join("analysis/tests/data")
        .join(name)
        .display()
        .to_string()
}

fn column(v: &Value, name: &str) -> Vec<f64> {
    v["outputs"][name]
        .as_array()
        .unwrap_or_else(|| panic!("no output {name}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn simulate_drives_each_input_with_its_own_signal_as_lsim_does() {
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(data("inputs_linear.json")).unwrap())
            .unwrap();
    let model = data("hcm-active.sprung");
    let road_t = format!("y2=file:{}", data("road_t.csv"));
    let mut args = vec![
        "simulate",
        &model,
        "--road",
        "y1=harmonic:h=0.05,l=2,x0=3",
        "--road",
        &road_t,
        "--actuator",
        "u=chirp:a=300,f0=0.5,f1=12,t0=0.2,t1=2.5",
        "--duration",
        "3",
        "--dt",
        "0.001",
        "--format",
        "json",
    ];
    let x0: Vec<String> = r["x0"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| format!("{k}={}", v.as_f64().unwrap()))
        .collect();
    for x in &x0 {
        args.extend(["--x0", x.as_str()]);
    }
    let out = sprung(&args);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(
        !out.stderr.contains("note:"),
        "every input is driven: {}",
        out.stderr
    );
    let v: Value = serde_json::from_str(&out.stdout).unwrap();
    let every = r["store_every"].as_u64().unwrap() as usize;
    for name in r["outputs"].as_array().unwrap() {
        let name = name.as_str().unwrap();
        let got = column(&v, name);
        let peak = r["peak"][name].as_f64().unwrap();
        for (k, want) in r["zoh"][name].as_array().unwrap().iter().enumerate() {
            let d = (got[k * every] - want.as_f64().unwrap()).abs();
            assert!(d < 1e-9 * peak, "{name} at sample {}: {d:e}", k * every);
        }
    }
    let states = r["states"].as_array().unwrap();
    for (s, want) in states.iter().zip(r["zoh_final_state"].as_array().unwrap()) {
        let got = v["final_state"][s.as_str().unwrap()].as_f64().unwrap();
        assert!((got - want.as_f64().unwrap()).abs() < 1e-9, "{s}");
    }
}

#[test]
fn simulate_continues_a_run_from_its_json_final_state() {
    let dir = scratch("inputs", "continue");
    let run = dir.join("run.json");
    let run_s = run.display().to_string();
    let model = model_path("qcm-nonlinear.sprung").display().to_string();
    // A step of the road at t = 0.2 s; the first run stops at 0.5 s, the second goes on
    // from its final state over the road's raised level (a profile in time: level from 0).
    let first = sprung(&[
        "simulate",
        &model,
        "--road",
        "step:h=-0.05,x0=2",
        "--duration",
        "0.5",
        "--dt",
        "0.001",
        "--format",
        "json",
        "--out",
        &run_s,
    ]);
    assert_eq!(first.code, 0, "{}", first.stderr);
    let long: Value = serde_json::from_str(&sprung_ok(&[
        "simulate",
        &model,
        "--road",
        "step:h=-0.05,x0=2",
        "--duration",
        "1",
        "--dt",
        "0.001",
        "--format",
        "json",
    ]))
    .unwrap();
    // The second half from the first's final state: the road already down 5 cm.
    let tail = dir.join("down.csv");
    std::fs::write(&tail, "t,z\n0,-0.05\n10,-0.05\n").unwrap();
    let road = format!("file:{}", tail.display());
    let next = sprung(&[
        "simulate",
        &model,
        "--road",
        &road,
        "--x0",
        &run_s,
        "--duration",
        "0.5",
        "--dt",
        "0.001",
        "--format",
        "json",
    ]);
    assert_eq!(next.code, 0, "{}", next.stderr);
    let next: Value = serde_json::from_str(&next.stdout).unwrap();
    for name in ["xs", "xu", "tyre_load"] {
        let (a, b) = (column(&next, name), column(&long, name));
        let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..a.len() {
            let d = (a[k] - b[500 + k]).abs();
            assert!(d < 1e-6 * peak, "{name} at {k}: {} vs {}", a[k], b[500 + k]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_names_the_inputs_no_signal_drives_once() {
    let m = model_path("qcm-active.sprung").display().to_string();
    let out = sprung(&["simulate", &m, "--road", "step:0.1", "--duration", "0.01"]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let notes: Vec<&str> = out.stderr.lines().filter(|l| l.contains("note:")).collect();
    assert_eq!(notes.len(), 1, "{}", out.stderr);
    assert!(
        notes[0].contains("`u`") && notes[0].contains("zero"),
        "{}",
        notes[0]
    );
    let out = sprung(&[
        "simulate",
        &m,
        "--road",
        "step:0.1",
        "--actuator",
        "u=step:200,t0=0.005",
        "--duration",
        "0.01",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(!out.stderr.contains("note:"), "{}", out.stderr);
    // Only a force: the road is named as undriven, and the run is the force's alone.
    let out = sprung(&[
        "simulate",
        &m,
        "--actuator",
        "u=1000",
        "--duration",
        "10",
        "--dt",
        "0.01",
        "--format",
        "json",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert!(out.stderr.contains("`y`"), "{}", out.stderr);
    let v: Value = serde_json::from_str(&out.stdout).unwrap();
    // The static deflection of the suspension under 1000 N: 1000 / ks (ks 21000 N/m).
    let travel = *column(&v, "travel").last().unwrap();
    assert!((travel - 1000.0 / 21000.0).abs() < 1e-4, "{travel}");
}

#[test]
fn simulate_reads_a_file_road_on_one_track_and_a_road_in_time() {
    let dir = scratch("inputs", "tracks");
    let x = dir.join("x.csv");
    let t = dir.join("t.csv");
    // The same profile in distance and in time at 10 m/s.
    std::fs::write(&x, "x,z\n0,0\n1,0\n1.5,0.04\n3,0.04\n4,0\n").unwrap();
    std::fs::write(&t, "t,z\n0,0\n0.1,0\n0.15,0.04\n0.3,0.04\n0.4,0\n").unwrap();
    let hcm = model_path("hcm.sprung").display().to_string();
    let xs = format!("file:{},track=left", x.display());
    let ts = format!("file:{},track=left", t.display());
    let run = |road: &str| -> Value {
        serde_json::from_str(&sprung_ok(&[
            "simulate",
            &hcm,
            "--road",
            road,
            "--duration",
            "1",
            "--format",
            "json",
        ]))
        .unwrap()
    };
    let (a, b) = (run(&xs), run(&ts));
    let left = column(&a, "tyre_force_l");
    assert!(
        left.iter().any(|v| v.abs() > 100.0),
        "the left tyre is driven"
    );
    // The right wheel moves through the body only: its tyre force is far smaller.
    let peak = |c: &[f64]| c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak(&column(&a, "x2")) < 0.2 * peak(&column(&a, "x1")));
    for name in ["x1", "x2", "phi"] {
        let (p, q) = (column(&a, name), column(&b, name));
        let pk = peak(&p);
        for (u, v) in p.iter().zip(&q) {
            assert!((u - v).abs() <= 1e-9 * pk, "{name}: {u} vs {v}");
        }
    }
    // Other commands refuse a profile in time.
    let out = sprung(&["road", &format!("file:{}", t.display())]);
    assert_eq!(out.code, 1, "{}", out.stderr);
    assert!(out.stderr.contains("in time"), "{}", out.stderr);
    std::fs::remove_dir_all(&dir).unwrap();
}
