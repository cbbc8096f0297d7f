//! Section 3: the roll half car.

#[allow(clippy::wildcard_imports)]
use super::*;
use study::{Measure, OneAtATime};

/// No bar, then half to four times the model's bar (3.2).
const BAR_FACTORS: [(f64, f64); 5] = [(0.0, 1.0), (1.0, 2.0), (1.0, 1.0), (2.0, 1.0), (4.0, 1.0)];
/// The random road of the anti-roll-bar study: class C, the tracks independent.
const CLASS_C_INDEPENDENT: RoadCase = RoadCase {
    label: "ISO 8608 class C, independent tracks",
    spec: "iso8608:C",
    speed: V_RANDOM,
    duration: T_RANDOM,
    tracks: Tracks::Independent,
};
/// The peak roll after the step under the left wheel, rad.
const PEAK_ROLL: Measure = Measure::Step("phi", Metric::Peak);
/// The final roll after that step, rad.
const FINAL_ROLL: Measure = Measure::Step("phi", Metric::SteadyState);
/// The r.m.s. roll on class C with independent tracks, rad.
const RMS_ROLL: Measure = Measure::Rms(&CLASS_C_INDEPENDENT, "phi");

/// Section 3: the model and its modes, then one function per subsection.
pub(super) fn half(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    claims: &mut Vec<Claim>,
) -> R<()> {
    w.h(2, "3 Roll half car");
    w.p(
        "Model `hcm` (thesis section 3.2.2, with the better anti-roll-bar model of eq. 3.26): \
         body heave `x` and roll `phi` (positive lifts the left side), left wheel `x1` on \
         `y1`, right wheel `x2` on `y2`. Parameters:",
    );
    w.p(&st.defaults_table());
    w.table(
        "hcm_modes",
        "Roll half car: modes",
        &st.modes_table()?,
        true,
    )?;
    steps(w, o, st)?;
    let bar = anti_roll_bar(w, o, st)?;
    tracks(w, o, st, &bar, claims)
}

/// 3.1 Symmetric and one-sided steps.
fn steps(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<()> {
    let (_, l) = st.at(&[])?;
    w.h(3, "3.1 Symmetric and one-sided steps");
    let outs = ["x", "phi", "x1", "x2", "body_acc", "roll_acc"];
    let sym = step_resp(&l, &["y1", "y2"], STEP, &outs, 3.0, o.dt)?;
    let one = step_resp(&l, &["y1"], STEP, &outs, 3.0, o.dt)?;
    w.figure(
        "hcm_steps",
        &format!("Roll half car: {STEP} m step under both wheels, and under the left wheel only"),
        &[
            chart_of(
                "hcm: both wheels",
                "x, x1, x2 (m)",
                &sym,
                &["x", "x1", "x2"],
            ),
            chart_of(
                "hcm: left wheel only, heave and wheels",
                "x, x1, x2 (m)",
                &one,
                &["x", "x1", "x2"],
            ),
            chart_of("hcm: left wheel only, roll", "phi (rad)", &one, &["phi"]),
        ],
    )?;
    let t = step_table(
        &l,
        &[("both wheels", &["y1", "y2"]), ("left only", &["y1"])],
        &["x", "phi", "x1", "x2"],
        &STEP_METRICS,
    )?;
    w.table(
        "hcm_step",
        &format!("Roll half car: step metrics ({STEP} m; {})", dashes()),
        &t,
        true,
    )?;
    Ok(())
}

/// 3.2 Anti-roll bar; returns its study, which a claim of 3.3 reads.
fn anti_roll_bar(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<study::OneAtATimeRun> {
    w.h(3, "3.2 Anti-roll bar");
    let bar = OneAtATime {
        params: vec![("kR", &BAR_FACTORS)],
        inputs: &["y1"],
        cols: vec![
            ("roll frequency (Hz)", Measure::ModeFreq("phi")),
            ("peak phi (rad)", PEAK_ROLL),
            ("final phi (rad)", FINAL_ROLL),
            ("overshoot (%)", Measure::Step("phi", Metric::Overshoot)),
            ("settling (s)", Measure::Step("phi", Metric::SettlingTime)),
            ("r.m.s. phi, class C independent tracks (rad)", RMS_ROLL),
            (
                "r.m.s. roll acc., same (rad/s^2)",
                Measure::Rms(&CLASS_C_INDEPENDENT, "roll_acc"),
            ),
        ],
    }
    .run(st, o)?;
    if let Some(t) = bar.table("kR") {
        w.table(
            "hcm_bar",
            &format!("Roll half car: roll after a {STEP} m step under the left wheel, several anti-roll bars (random road: ISO 8608 class C at {V_RANDOM} m/s, r.m.s. over the whole {T_RANDOM} s run)"),
            &t,
            true,
        )?;
    }
    Ok(bar)
}

/// 3.3 Random road: identical, independent and coherent tracks, and the claims on tracks
/// and on the anti-roll bar (its study `bar`, from 3.2).
fn tracks(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    bar: &study::OneAtATimeRun,
    claims: &mut Vec<Claim>,
) -> R<()> {
    w.h(
        3,
        "3.3 Random road: identical, independent and coherent tracks",
    );
    let track = |label, tracks| RoadCase {
        label,
        spec: CLASS_C_INDEPENDENT.spec,
        speed: V_RANDOM,
        duration: T_RANDOM,
        tracks,
    };
    let cases = [
        track("identical", Tracks::Identical),
        track("coherent", Tracks::Coherent),
        track("independent", Tracks::Independent),
    ];
    let cols = [
        ("r.m.s. x (m)", Fig::Rms("x")),
        ("r.m.s. phi (rad)", Fig::Rms("phi")),
        ("r.m.s. body acc. (m/s^2)", Fig::Rms("body_acc")),
        ("r.m.s. roll acc. (rad/s^2)", Fig::Rms("roll_acc")),
    ];
    let runs = run_cases(st, &cases, &cols, &[], o)?;
    w.table(
        "hcm_tracks",
        &format!("Roll half car on ISO 8608 class C at {V_RANDOM} m/s (r.m.s. over the whole {T_RANDOM} s run)"),
        &labelled_table(
            "tracks",
            &cases.iter().map(|c| c.label.to_string()).collect::<Vec<_>>(),
            &runs,
            &cols,
        ),
        true,
    )?;
    let roll_on =
        |tracks: &str| run_of(&cases, &runs, tracks).map_or(f64::NAN, |r| rms(r, "roll_acc"));
    let (identical, coherent, independent) = (
        roll_on("identical"),
        roll_on("coherent"),
        roll_on("independent"),
    );
    claims.push(
        ClaimSpec {
        claim: "Taking the left and right tracks the same (single-track road) removes the roll excitation; real (partly coherent) roads excite roll".into(),
        source: "thesis §4.1 (parallel-track model)".into(),
        evidence: format!("r.m.s. roll acc. (rad/s^2): identical {}, coherent {}, independent {}", sig(identical), sig(coherent), sig(independent)),
        required: vec![Check::less(identical, 1e-6 * independent.max(1e-300)), Check::less(0.1 * independent, coherent)],
        supporting: vec![],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    claims.push(
        ClaimSpec {
        claim: "A stiffer anti-roll bar (better model, eq. 3.26) reduces the body roll caused by one-sided road inputs".into(),
        source: "thesis §3.2.2 (eq. 3.25-3.26)".into(),
        evidence: format!(
            "for kR = {} N m/rad: peak roll after a left {STEP} m step (rad) {}; r.m.s. roll on class C with independent tracks at {V_RANDOM} m/s over {T_RANDOM} s (rad) {}; the final roll is the road's own tilt {STEP}/w = {} rad whatever kR (the bar resists roll relative to the axle, eq. 3.26, not the road's tilt)",
            params(&bar.values("kR")),
            list(&bar.of("kR", PEAK_ROLL)),
            list(&bar.of("kR", RMS_ROLL)),
            sig(bar.at_model("kR", FINAL_ROLL))
        ),
        required: vec![],
        supporting: vec![
            Check::falls(&bar.of("kR", PEAK_ROLL)),
            Check::falls(&bar.of("kR", RMS_ROLL)),
        ],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    Ok(())
}
