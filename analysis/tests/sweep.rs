//! Tests of `sprung_ride::sweep` on the bundled models (they read model files, which the numeric
//! crates cannot: `sprung-lti` and `sprung-ride` do not depend on the language).

use sprung_analysis::lti::Lti;
use sprung_analysis::present::*;
use sprung_analysis::sim::{simulate_road, RoadRun};
use sprung_analysis::stepinfo::{stepinfo, Metric, StepOptions};
use sprung_analysis::sweep::*;
use sprung_analysis::FromEvaluated;

fn model(name: &str) -> sprung_dsl::Model {
    let p = format!("{}/../models/{name}.sprung", env!("CARGO_MANIFEST_DIR"));
    sprung_dsl::load(std::path::Path::new(&p)).unwrap()
}

#[test]
fn vary_lists_and_ranges() {
    let v = parse_vary("ms=500:1000:6").unwrap();
    assert_eq!(v.values, [500.0, 600.0, 700.0, 800.0, 900.0, 1000.0]);
    let v = parse_vary("ks=1,2:3:3").unwrap();
    assert_eq!(v.values, [1.0, 2.0, 2.5, 3.0]);
    assert!(parse_vary("ms").unwrap_err().contains("expected NAME="));
    assert!(parse_vary("ms=1:2").unwrap_err().contains("FROM:TO:COUNT"));
    assert!(parse_vary("ms=a").unwrap_err().contains("finite number"));
    assert!(parse_vary("ms=1:2:1").unwrap_err().contains("COUNT from 2"));
}

#[test]
fn cartesian_order_first_slowest() {
    let c = combinations(&[
        Vary {
            name: "a".into(),
            values: vec![1.0, 2.0],
        },
        Vary {
            name: "b".into(),
            values: vec![10.0, 20.0, 30.0],
        },
    ]);
    assert_eq!(c.len(), 6);
    assert_eq!(c[0], [1.0, 10.0]);
    assert_eq!(c[2], [1.0, 30.0]);
    assert_eq!(c[3], [2.0, 10.0]);
}

fn spec(vary: Vec<Vary>) -> SweepSpec {
    SweepSpec {
        linearised: false,
        vary,
        base: vec![],
        metrics: vec![Metric::Overshoot, Metric::PeakTime, Metric::SettlingTime],
        input: "y".into(),
        output: "xs".into(),
        options: StepOptions::default(),
    }
}

#[test]
fn rows_match_single_runs_in_order_and_are_deterministic() {
    let m = model("qcm");
    let s = spec(vec![
        parse_vary("ms=500,1000").unwrap(),
        parse_vary("cs=1000,3000").unwrap(),
    ]);
    let r = sweep(&m, &s, None).unwrap();
    assert_eq!(r.rows.len(), 4);
    for row in &r.rows {
        let ev = sprung_derivation::evaluate(
            m.clone(),
            &[("ms".into(), row.values[0]), ("cs".into(), row.values[1])],
        )
        .unwrap();
        let l = Lti::from_evaluated(&ev);
        let si = stepinfo(&l, 0, 0, &StepOptions::default()).unwrap();
        assert_eq!(row.metrics[0], si.overshoot);
        assert_eq!(row.metrics[1], Some(si.peak_time));
    }
    // More damping, less overshoot; heavier body, later peak.
    let os = r.column(Metric::Overshoot).unwrap();
    assert!(os[1].unwrap() < os[0].unwrap());
    let pt = r.column(Metric::PeakTime).unwrap();
    assert!(pt[2].unwrap() > pt[0].unwrap());
    let again = sweep(&m, &s, None).unwrap();
    assert_eq!(r, again);
    // Single-threaded gives the same rows.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let single = pool.install(|| sweep(&m, &s, None).unwrap());
    assert_eq!(r, single);
}

#[test]
fn unstable_rows_and_bad_values() {
    let m = model("qcm");
    let r = sweep(&m, &spec(vec![parse_vary("cs=-3000,1500").unwrap()]), None).unwrap();
    assert!(r.rows[0].error.as_deref().unwrap().starts_with("unstable"));
    assert!(r.rows[1].error.is_none());
    assert!(r.to_text().contains("unstable"));
    assert!(r.to_csv().lines().nth(1).unwrap().contains(",,"));
    let e = sweep(&m, &spec(vec![parse_vary("ms=500,-1").unwrap()]), None).unwrap_err();
    // A typed cause: the model's located diagnostics.
    assert!(
        matches!(&e, SweepError::Model(b) if matches!(b.downcast_ref::<sprung_analysis::sweep::MemberError>(), Some(sprung_analysis::sweep::MemberError::Model(sprung_derivation::Error::Model(_))))),
        "{e:?}"
    );
    assert!(e.to_string().contains("expected a positive value"), "{e}");
    let e = sweep(&m, &spec(vec![parse_vary("mss=1").unwrap()]), None).unwrap_err();
    assert!(e.to_string().contains("unknown parameter"), "{e}");
}

#[test]
fn road_metrics_match_single_simulations() {
    use sprung_analysis::sim::{output_indices, Grid, Method};
    let m = model("qcm");
    let mut s = spec(vec![parse_vary("cs=1000,2000").unwrap()]);
    s.metrics = vec![Metric::Overshoot];
    s.output = "body_acc".into();
    let run = RoadRun {
        grid: Grid {
            dt: 1e-3,
            duration: 2.0,
            method: Method::Zoh,
        },
        ..RoadRun::default()
    };
    let road = RoadSweep {
        road: sprung_analysis::road::parse("irc").unwrap(),
        run,
        metrics: vec![RoadMetric::Peak, RoadMetric::Rms],
    };
    let r = sweep_with_road(&m, &s, Some(&road), None).unwrap();
    assert!(r
        .to_csv()
        .starts_with("cs,overshoot,road_peak,road_rms,error\n"));
    for row in &r.rows {
        let ev = sprung_derivation::evaluate(m.clone(), &[("cs".into(), row.values[0])]).unwrap();
        let l = Lti::from_evaluated(&ev);
        let o = output_indices(&l, &["body_acc".into()]).unwrap();
        let resp = simulate_road(
            &sprung_analysis::placement(&ev.model, &ev.numeric.values),
            &l,
            &road.road,
            &o,
            &run,
        )
        .unwrap();
        assert_eq!(row.metrics[1], resp.peak("body_acc"));
        assert_eq!(row.metrics[2], resp.rms("body_acc"));
    }
    // Road metrics alone need no input.
    s.metrics.clear();
    s.input.clear();
    let r = sweep_with_road(&m, &s, Some(&road), None).unwrap();
    assert_eq!(r.rows[0].metrics.len(), 2);
    assert!(r.to_text().contains("road_rms (m/s^2)"));
}

#[test]
fn formats() {
    let m = model("qcm");
    let r = sweep(&m, &spec(vec![parse_vary("ms=500,600").unwrap()]), None).unwrap();
    let csv = r.to_csv();
    assert_eq!(
        csv.lines().next().unwrap(),
        "ms,overshoot,peak_time,settling_time,error"
    );
    assert_eq!(csv.lines().count(), 3);
    let md = r.to_markdown();
    assert!(md.starts_with("| ms (kg) | overshoot (%) |"));
    let j = r.to_json();
    assert_eq!(j["rows"][1]["ms"], 600.0);
    assert!(j["rows"][0]["overshoot"].as_f64().unwrap() > 0.0);
}
