//! `sprung report MODEL...`: the study of models that are not bundled (written here into
//! the test's temporary folder), checked against the commands that compute each figure
//! on its own (`modes`, `frf`, `comfort`), and the signs a physicist predicts.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{scratch, sprung, sprung_ok};

/// A 2-DOF seat on a cab: the seat `zs` on its cushion over the cab `zc`, the cab on its
/// mounts over the ground `g`.
const SEAT: &str = "\
//! A seat on a cab.
model seat2;
/// Seat and driver.
param m_seat: kg = 90;
/// Cab.
param m_cab: kg = 900;
/// Cushion stiffness.
param k_cush: N/m = 12000;
/// Cushion damping.
param c_cush: N*s/m = 600;
/// Cab mount stiffness.
param k_mount: N/m = 350000;
/// Cab mount damping.
param c_mount: N*s/m = 6000;
/// Seat.
mass zs = m_seat;
/// Cab.
mass zc = m_cab;
/// The ground under the cab.
road g;
/// Cushion.
spring cushion: zs -- zc = k_cush;
/// Cushion damper.
damper cushion_d: zs -- zc = c_cush;
/// Mounts, to the ground.
tyre mount: zc -- g = k_mount;
/// Mount damping.
damper mount_d: zc -- g = c_mount;
/// Seat acceleration.
output seat_acc = accel(zs);
/// Cab acceleration.
output cab_acc = accel(zc);
/// Cushion travel.
output cushion_travel = disp(zs - zc);
";

/// A quarter car with an actuator across its suspension, named its own way.
const ACTIVE: &str = "\
//! An active corner.
model corner;
/// Body.
param m_body: kg = 400;
/// Wheel.
param m_wheel: kg = 40;
/// Spring.
param k_spring: N/m = 18000;
/// Damper.
param c_damp: N*s/m = 1200;
/// Tyre.
param k_tyre: N/m = 200000;
/// Body.
mass body = m_body;
/// Wheel.
mass hub = m_wheel;
/// The lane under the tyre.
road lane;
/// Spring.
spring spring: body -- hub = k_spring;
/// Damper.
damper damp: body -- hub = c_damp;
/// Tyre.
tyre tyre: hub -- lane = k_tyre;
/// Actuator force, extension positive.
actuator push: body -- hub;
/// Body acceleration.
output body_accel = accel(body);
/// Tyre force.
output grip = force(tyre);
";

/// A quarter car with a bump stop and a tyre that leaves the road.
const NONLINEAR: &str = "\
//! A corner with a bump stop and lift-off.
model stops;
/// Body.
param mb: kg = 350;
/// Wheel.
param mw: kg = 45;
/// Spring.
param k: N/m = 25000;
/// Damper.
param c: N*s/m = 1800;
/// Tyre.
param kt: N/m = 180000;
/// Gap before the bump stop.
param gap: m = 0.03;
/// Bump stop stiffness.
param kstop: N/m = 250000;
/// Gravity.
param grav: m/s^2 = 9.81;
gravity = grav;
/// Body.
mass zb = mb;
/// Wheel.
mass zw = mw;
/// Road.
road r;
/// Spring.
spring s: zb -- zw = k;
/// Damper.
damper d: zb -- zw = c;
/// Bump stop.
stop bump: zb -- zw, compression gap = kstop;
/// Tyre, leaves the road.
tyre t: zw -- r = kt, liftoff;
/// Body acceleration.
output acc = accel(zb);
/// Tyre load.
output load_t = load(t);
";

fn write_models(d: &Path) -> Vec<PathBuf> {
    [
        ("seat2.sprung", SEAT),
        ("corner.sprung", ACTIVE),
        ("stops.sprung", NONLINEAR),
    ]
    .iter()
    .map(|(name, text)| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    })
    .collect()
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&sprung_ok(args)).unwrap()
}

/// The cells of a Markdown table file's rows (header first, the rule left out).
fn rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| l.starts_with('|') && !l.starts_with("|:"))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// A sensitivity cell `-a / +b` as its two changes, %.
fn changes(cell: &str) -> (f64, f64) {
    let (lo, hi) = cell.split_once(" / ").unwrap();
    (lo.parse().unwrap(), hi.parse().unwrap())
}

/// The column of a table by its heading.
fn column(t: &[Vec<String>], head: &str) -> usize {
    t[0].iter()
        .position(|h| h == head)
        .unwrap_or_else(|| panic!("no column `{head}` in {:?}", t[0]))
}

/// The row whose first cell is `first`.
fn row<'a>(t: &'a [Vec<String>], first: &str) -> &'a [String] {
    t.iter()
        .find(|r| r[0] == first)
        .unwrap_or_else(|| panic!("no row `{first}`"))
}

#[test]
fn report_of_models_agrees_with_modes_frf_and_comfort() {
    let d = scratch("report-models", "agree");
    let files = write_models(&d);
    let out = d.join("study");
    let f: Vec<&str> = files.iter().map(|p| p.to_str().unwrap()).collect();
    let mut args = vec!["report"];
    args.extend(&f);
    args.extend([
        "--out",
        out.to_str().unwrap(),
        "--dt",
        "0.01",
        "--speed",
        "15",
    ]);
    let o = sprung(&args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    for h in [
        "## 1 seat2",
        "## 2 corner",
        "## 3 stops",
        "### 3.5 Nonlinear road cases at 15 m/s",
    ] {
        assert!(index.contains(h), "no `{h}` in index.md");
    }
    // Nonlinear road cases only for the model with nonlinear elements.
    assert!(!index.contains("### 1.5 Nonlinear") && !index.contains("### 2.5 Nonlinear"));
    assert!(index.contains("vehicle speed 15 m/s"));
    let tables = out.join("tables");

    // Modes: the frequencies and damping ratios of `sprung modes`, to 4 digits.
    for (file, stem) in [(f[0], "m1_seat2"), (f[1], "m2_corner"), (f[2], "m3_stops")] {
        let m = json(&["modes", file, "--format", "json"]);
        let want: Vec<f64> = m["modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["frequency_hz"].as_f64().unwrap())
            .collect();
        let t = rows(&tables.join(format!("{stem}_modes.md")));
        let got: Vec<&str> = t[1..].iter().map(|r| r[1].as_str()).collect();
        let want: Vec<String> = want.iter().map(|v| sprung_report::sig(*v)).collect();
        assert_eq!(got, want, "{stem}: modes");
        assert_eq!(got.len(), 2, "{stem}: two modes");
    }

    // A frequency-response peak: `sprung frf` on the same model, input and output.
    let frf = json(&[
        "frf", f[0], "--input", "g", "--output", "seat_acc", "--format", "json",
    ]);
    let peak = &frf["peaks"][0];
    let t = rows(&tables.join("m1_seat2_frf.md"));
    let r = t
        .iter()
        .find(|r| r[0] == "`g`" && r[1] == "`seat_acc`")
        .expect("g -> seat_acc");
    assert_eq!(r[3], sprung_report::sig(peak["freq_hz"].as_f64().unwrap()));
    assert_eq!(
        r[4],
        sprung_report::sig(peak["magnitude"].as_f64().unwrap())
    );
    // Every input to every output: the ground and its velocity (the mount damper touches
    // it) x (3 outputs + 2 coordinates); the active corner's actuator too.
    assert_eq!(t.len() - 1, 2 * 5);
    assert!(t.iter().any(|r| r[0] == "`g'`" && r[1] == "`zs`"));
    let t = rows(&tables.join("m2_corner_frf.md"));
    assert!(t.iter().any(|r| r[0] == "`push`" && r[1] == "`grip`"));
    assert_eq!(t.len() - 1, 2 * 4);

    // ISO 2631 comfort of the seat on class C at the stated speed: `sprung comfort`.
    let c = json(&[
        "comfort",
        f[0],
        "--road",
        "iso8608:C",
        "--speed",
        "15",
        "--output",
        "seat_acc",
        "--format",
        "json",
    ]);
    let t = rows(&tables.join("m1_seat2_comfort.md"));
    let r = t
        .iter()
        .find(|r| r[0] == "C" && r[1] == "`seat_acc`")
        .expect("class C, seat_acc");
    assert_eq!(
        r[column(&t, "a_w (m/s^2)")],
        sprung_report::sig(c["a_w"].as_f64().unwrap())
    );
    // Class D has twice the r.m.s. of class C (four times the PSD, a linear model).
    let t = rows(&tables.join("m1_seat2_random_rms.md"));
    let s = row(&t, "`seat_acc` (m/s^2)");
    let (rc, rd): (f64, f64) = (s[2].parse().unwrap(), s[3].parse().unwrap());
    assert!((rd / rc - 2.0).abs() < 1e-3, "{rc} {rd}");

    // Steps: a 0.1 m ground step lifts the seat by 0.1 m at the end; the actuator's step
    // (1 N across the suspension) leaves the body above the wheel by 1 N / k_spring.
    let t = rows(&tables.join("m1_seat2_step_g.md"));
    assert_eq!(row(&t, "`zs` (m)")[column(&t, "final")], "0.1000");
    let t = rows(&tables.join("m2_corner_step_push.md"));
    let travel: f64 = row(&t, "`body` (m)")[column(&t, "final")].parse().unwrap();
    let hub: f64 = row(&t, "`hub` (m)")[column(&t, "final")].parse().unwrap();
    assert!(
        ((travel - hub) - 1.0 / 18000.0).abs() < 1e-3 / 18000.0,
        "{travel} {hub}"
    );

    // Sensitivity: a stiffer tyre raises the wheel-hop frequency (and it is what the tyre
    // moves most); a heavier body lowers the body frequency; a stiffer cushion raises the
    // seat's.
    let t = rows(&tables.join("m2_corner_sensitivity.md"));
    let hop = t[0]
        .iter()
        .position(|h| h.starts_with("wheel hop"))
        .expect("a wheel-hop column");
    let heave = t[0]
        .iter()
        .position(|h| h.starts_with("heave"))
        .expect("a heave column");
    let (lo, hi) = changes(&row(&t, "`k_tyre`")[hop]);
    assert!(lo < 0.0 && hi > 0.0, "k_tyre: {lo} {hi}");
    let (lo, hi) = changes(&row(&t, "`m_body`")[heave]);
    assert!(lo > 0.0 && hi < 0.0, "m_body: {lo} {hi}");
    let most = rows(&tables.join("m2_corner_sensitivity_most.md"));
    assert!(
        row(&most, "`k_tyre`")[3].starts_with("wheel hop"),
        "{most:?}"
    );
    let t = rows(&tables.join("m1_seat2_sensitivity.md"));
    // The seat's mode: the lower one (the cushion is soft), whatever its name.
    let seat_mode = 2;
    let (lo, hi) = changes(&row(&t, "`k_cush`")[seat_mode]);
    assert!(lo < 0.0 && hi > 0.0, "k_cush: {lo} {hi} in {:?}", t[0]);
    let (lo, hi) = changes(&row(&t, "`m_seat`")[seat_mode]);
    assert!(lo > 0.0 && hi < 0.0, "m_seat: {lo} {hi}");

    // The nonlinear cases: the bump stop engages on the step up and the model differs
    // from its linearisation there.
    let t = rows(&tables.join("m3_stops_nonlinear_elements.md"));
    let bump = t
        .iter()
        .find(|r| r[0] == "step up" && r[1] == "`bump`")
        .expect("the bump stop on the step up");
    assert!(bump[3].parse::<f64>().unwrap() > 0.0, "{bump:?}");
    let t = rows(&tables.join("m3_stops_nonlinear.md"));
    let acc = t
        .iter()
        .find(|r| r[0] == "step up" && r[1] == "`acc`")
        .expect("acc on the step up");
    assert_ne!(acc[2], acc[3], "{acc:?}");

    // The report's marker lists every file written, figures included; a rerun replaces
    // them in place.
    let marker = std::fs::read_to_string(out.join(".sprung-report")).unwrap();
    assert!(marker
        .lines()
        .any(|l| l == "figures/m3_stops_nonlinear.svg"));
    assert!(marker.lines().any(|l| l == "figures/m1_seat2_frf_g_1.svg"));
    let svg = std::fs::read_to_string(out.join("figures/m2_corner_step_push.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("push"));
    let o = sprung(&args);
    assert_eq!(o.code, 0, "{}", o.stderr);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn report_of_models_refuses_bad_input_with_its_place() {
    let d = scratch("report-models", "bad");
    let bad = d.join("bad.sprung");
    std::fs::write(&bad, "model bad;\nparam m: kg = 1;\nmass x = nope;\n").unwrap();
    let out = d.join("out");
    let o = sprung(&[
        "report",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("bad.sprung:3:"), "{}", o.stderr);
    assert!(!out.exists(), "nothing written for a bad model");
    // An output path that is a file: refused, the file kept.
    let good = d.join("seat2.sprung");
    std::fs::write(&good, SEAT).unwrap();
    let file = d.join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let o = sprung(&[
        "report",
        good.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(
        o.stderr.contains("exists and is not a folder"),
        "{}",
        o.stderr
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    // A missing model file: located at its path.
    let o = sprung(&[
        "report",
        d.join("none.sprung").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("none.sprung"), "{}", o.stderr);
    // Usage: a speed that is not positive, --speed without a model, --models with one.
    let o = sprung(&[
        "report",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--speed",
        "0",
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    let o = sprung(&["report", "--out", out.to_str().unwrap(), "--speed", "10"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    let o = sprung(&[
        "report",
        good.to_str().unwrap(),
        "--models",
        "models",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).ok();
}
