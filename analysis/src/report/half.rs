//! Section 3: the roll half car.

#[allow(clippy::wildcard_imports)]
use super::*;

#[allow(clippy::too_many_lines)]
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
    let (values, l) = st.at(&[])?;
    w.table(
        "hcm_modes",
        "Roll half car: modes",
        &st.modes_table()?,
        true,
    )?;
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
    w.h(3, "3.2 Anti-roll bar");
    let mut rows = Vec::new();
    let mut roll = Vec::new();
    let mut roll_rand = Vec::new();
    let mut finals = Vec::new();
    // No bar, then half to four times the model's bar.
    let krs = st.around(
        "kR",
        &[(0.0, 1.0), (1.0, 2.0), (1.0, 1.0), (2.0, 1.0), (4.0, 1.0)],
    )?;
    for &kr in &krs {
        let (vk, lk) = st.at(&[("kR", kr)])?;
        let s = info(&lk, &["y1"], STEP, "phi")?;
        let roll_f = st.mode_of(&[("kR", kr)], "phi")?.0;
        let r = road_resp(
            st,
            &vk,
            &lk,
            "iso8608:C",
            V_RANDOM,
            T_RANDOM,
            Tracks::Independent,
            &["phi", "roll_acc"],
            o,
        )?;
        roll.push(s.peak);
        finals.push(s.steady_state);
        roll_rand.push(rms(&r, "phi"));
        rows.push(vec![
            num(kr),
            sig(roll_f),
            sig(s.peak),
            sig(s.steady_state),
            opt(s.overshoot),
            opt(s.settling_time),
            sig(rms(&r, "phi")),
            sig(rms(&r, "roll_acc")),
        ]);
    }
    let t = md_table(
        &[
            "kR (N m/rad)",
            "roll frequency (Hz)",
            "peak phi (rad)",
            "final phi (rad)",
            "overshoot (%)",
            "settling (s)",
            "r.m.s. phi, class C independent tracks (rad)",
            "r.m.s. roll acc., same (rad/s^2)",
        ],
        &rows,
    );
    w.table(
        "hcm_bar",
        &format!("Roll half car: roll after a {STEP} m step under the left wheel, several anti-roll bars (random road: ISO 8608 class C at {V_RANDOM} m/s, r.m.s. over the whole {T_RANDOM} s run)"),
        &t,
        true,
    )?;
    w.h(
        3,
        "3.3 Random road: identical, independent and coherent tracks",
    );
    let mut rows = Vec::new();
    let mut rr = Vec::new();
    for (n, t) in [
        ("identical", Tracks::Identical),
        ("coherent", Tracks::Coherent),
        ("independent", Tracks::Independent),
    ] {
        let r = road_resp(
            st,
            &values,
            &l,
            "iso8608:C",
            V_RANDOM,
            T_RANDOM,
            t,
            &["x", "phi", "body_acc", "roll_acc"],
            o,
        )?;
        rr.push((n, rms(&r, "roll_acc")));
        rows.push(vec![
            n.to_string(),
            sig(rms(&r, "x")),
            sig(rms(&r, "phi")),
            sig(rms(&r, "body_acc")),
            sig(rms(&r, "roll_acc")),
        ]);
    }
    let t = md_table(
        &[
            "tracks",
            "r.m.s. x (m)",
            "r.m.s. phi (rad)",
            "r.m.s. body acc. (m/s^2)",
            "r.m.s. roll acc. (rad/s^2)",
        ],
        &rows,
    );
    w.table(
        "hcm_tracks",
        &format!("Roll half car on ISO 8608 class C at {V_RANDOM} m/s (r.m.s. over the whole {T_RANDOM} s run)"),
        &t,
        true,
    )?;
    let roll_on = |tracks: &str| {
        rr.iter()
            .find(|(n, _)| *n == tracks)
            .map_or(f64::NAN, |e| e.1)
    };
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
            params(&krs),
            list(&roll),
            list(&roll_rand),
            sig(finals[0])
        ),
        required: vec![],
        supporting: vec![Check::falls(&roll), Check::falls(&roll_rand)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    Ok(())
}
