//! Section 2: the bicycle (pitch) model.

#[allow(clippy::wildcard_imports)]
use super::*;

/// Section 2: the model and its modes, then one function per subsection.
pub(super) fn bicycle(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    claims: &mut Vec<Claim>,
) -> R<()> {
    w.h(2, "2 Bicycle model");
    let wb = st.wheelbase();
    w.p(&format!(
        "Model `bcm` (thesis section 3.2.1): half the body as a rigid bar with heave `x` and \
         pitch `theta` (positive lifts the rear), front wheel `x1` on road `y1`, rear wheel \
         `x2` on road `y2`, {} m wheelbase. Parameters:",
        num(wb)
    ));
    w.p(&st.defaults_table());
    w.table(
        "bcm_modes",
        "Bicycle model: modes",
        &st.modes_table()?,
        true,
    )?;
    steps(w, o, st, claims)?;
    roads(w, o, st)?;
    speeds(w, o, st, claims)?;
    sweeps(w, o, st)?;
    Ok(())
}

/// 2.1 Symmetric and delayed steps, and the claim on the wheelbase delay.
fn steps(w: &mut Writer, o: &ReportOptions, st: &Study, claims: &mut Vec<Claim>) -> R<()> {
    let wb = st.wheelbase();
    let (values, l) = st.at(&[])?;
    w.h(3, "2.1 Symmetric and delayed steps");
    let outs = ["x", "theta", "x1", "x2", "body_acc", "pitch_acc"];
    let sym = step_resp(&l, &["y1", "y2"], STEP, &outs, 3.0, o.dt)?;
    let v_step = V_ROAD;
    let (del, dh) = road_resp_heights(
        st,
        &values,
        &l,
        &format!("step:{STEP}"),
        v_step,
        3.0,
        Tracks::Identical,
        &outs,
        o,
    )?;
    w.figure(
        "bcm_steps",
        &format!(
            "Bicycle model: {STEP} m step under both wheels at once (symmetric), and a road step met at {} m/s (rear delayed by {} s)",
            num(v_step),
            num(wb / v_step)
        ),
        &[
            chart_of("bcm: symmetric step, heave and wheels", "x, x1, x2 (m)", &sym, &["x", "x1", "x2"]),
            chart_of("bcm: symmetric step, pitch", "theta (rad)", &sym, &["theta"]),
            road_chart(&format!("bcm: step met at {} m/s, road", num(v_step)), &dh),
            chart_of(&format!("bcm: step met at {} m/s, heave and wheels", num(v_step)), "x, x1, x2 (m)", &del, &["x", "x1", "x2"]),
            chart_of(&format!("bcm: step met at {} m/s, pitch", num(v_step)), "theta (rad)", &del, &["theta"]),
        ],
    )?;
    let t = step_table(
        &l,
        &[
            ("both wheels", &["y1", "y2"]),
            ("front only", &["y1"]),
            ("rear only", &["y2"]),
        ],
        &["x", "theta"],
        &STEP_METRICS,
    )?;
    w.table(
        "bcm_step",
        &format!("Bicycle model: step metrics ({STEP} m; {})", dashes()),
        &t,
        true,
    )?;
    w.p(&format!(
        "Met at {} m/s, the same step gives peak pitch {} rad and peak pitch acceleration {} \
         rad/s^2, against {} rad and {} rad/s^2 when both wheels rise together.",
        num(v_step),
        sig(peak(&del, "theta")),
        sig(peak(&del, "pitch_acc")),
        sig(peak(&sym, "theta")),
        sig(peak(&sym, "pitch_acc"))
    ));
    claims.push(
        ClaimSpec {
            claim: "The wheelbase delay between front and rear inputs excites pitch".into(),
            source: "thesis §3.2.1, §4.1".into(),
            evidence: format!(
                "peak pitch: symmetric step {} rad, step met at {} m/s {} rad",
                sig(peak(&sym, "theta")),
                num(v_step),
                sig(peak(&del, "theta"))
            ),
            required: vec![],
            supporting: vec![Check::less(2.0 * peak(&sym, "theta"), peak(&del, "theta"))],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    Ok(())
}

/// 2.2 Pulses, sines and random roads.
fn roads(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<()> {
    w.h(3, "2.2 Pulses, sines and random roads");
    let cases = [
        RoadCase {
            label: "pulse (cleat 0.05 m x 0.5 m)",
            spec: "cleat:h=0.05,l=0.5,x0=1",
            speed: V_ROAD,
            duration: 4.0,
            tracks: Tracks::Identical,
        },
        RoadCase {
            label: "sine 0.02 m, 10 m wavelength",
            spec: "sine:a=0.02,wl=10",
            speed: V_ROAD,
            duration: 8.0,
            tracks: Tracks::Identical,
        },
        RoadCase {
            label: "ISO 8608 class C",
            spec: "iso8608:C",
            speed: V_RANDOM,
            duration: T_RANDOM,
            tracks: Tracks::Identical,
        },
        RoadCase {
            label: "ISO 8608 class D",
            spec: "iso8608:D",
            speed: V_RANDOM,
            duration: T_RANDOM,
            tracks: Tracks::Identical,
        },
    ];
    let cols = [
        ("peak x (m)", Fig::Peak("x")),
        ("peak theta (rad)", Fig::Peak("theta")),
        ("r.m.s. body acc. (m/s^2)", Fig::Rms("body_acc")),
        ("r.m.s. pitch acc. (rad/s^2)", Fig::Rms("pitch_acc")),
        ("peak travel front (m)", Fig::Peak("travel_f")),
        ("peak travel rear (m)", Fig::Peak("travel_r")),
        ("peak tyre force front (N)", Fig::Peak("tyre_force_f")),
        ("peak tyre force rear (N)", Fig::Peak("tyre_force_r")),
    ];
    let runs = run_cases(st, &cases, &cols, &[], o)?;
    let t = cases_table(&cases, &runs, &cols, false);
    let charts: Vec<Chart> = cases
        .iter()
        .zip(&runs)
        .map(|(c, (r, _))| {
            chart_of(
                &format!("bcm: {} at {} m/s", c.label, sig(c.speed)),
                "x (m), theta (rad)",
                r,
                &["x", "theta"],
            )
        })
        .collect();
    w.table("bcm_roads", "Bicycle model: road inputs", &t, true)?;
    w.figure(
        "bcm_roads",
        "Bicycle model: heave and pitch over the road inputs",
        &charts,
    )?;
    Ok(())
}

/// 2.3 A bump at several speeds, and the claim on speed.
fn speeds(w: &mut Writer, o: &ReportOptions, st: &Study, claims: &mut Vec<Claim>) -> R<()> {
    let wb = st.wheelbase();
    w.h(3, "2.3 A bump at several speeds");
    let cases = bump_speeds(wb)?;
    let cols = [
        ("peak x (m)", Fig::Peak("x")),
        ("peak theta (rad)", Fig::Peak("theta")),
        ("peak body acc. (m/s^2)", Fig::Peak("body_acc")),
        ("peak pitch acc. (rad/s^2)", Fig::Peak("pitch_acc")),
        ("peak tyre force front (N)", Fig::Peak("tyre_force_f")),
        ("peak tyre force rear (N)", Fig::Peak("tyre_force_r")),
    ];
    let runs = run_cases(st, &cases, &cols, &[], o)?;
    let kmh: Vec<String> = BUMP_KMH.iter().map(|k| num(*k)).collect();
    let mut ca = Chart::new(
        "bcm: body acceleration over the IRC breaker",
        "t (s)",
        "body acceleration (m/s^2)",
    );
    let mut cp = Chart::new("bcm: pitch over the IRC breaker", "t (s)", "theta (rad)");
    for (k, (r, _)) in kmh.iter().zip(&runs) {
        let lab = format!("{k} km/h");
        ca = ca.line(&lab, &r.t, col(r, "body_acc"));
        cp = cp.line(&lab, &r.t, col(r, "theta"));
    }
    let acc: Vec<f64> = runs.iter().map(|(r, _)| peak(r, "body_acc")).collect();
    w.table(
        "bcm_speeds",
        "Bicycle model: the IRC speed breaker at several speeds",
        &labelled_table("speed (km/h)", &kmh, &runs, &cols),
        true,
    )?;
    w.figure(
        "bcm_speeds",
        &format!(
            "Bicycle model: the IRC speed breaker at {} km/h",
            params(&BUMP_KMH)
        ),
        &[ca, cp],
    )?;
    claims.push(
        ClaimSpec {
            claim: "Crossing a speed breaker faster gives larger body accelerations".into(),
            source: format!("thesis §4.2.2 (IRC design speed {IRC_KMH} km/h), common rule"),
            evidence: format!(
                "peak body acc. (m/s^2) at {} km/h: {}",
                params(&BUMP_KMH),
                list(&acc)
            ),
            required: vec![],
            supporting: vec![Check::rises(&acc)],
            if_none: Verdict::Qualified,
        }
        .decided(),
    );
    Ok(())
}

/// 2.4 Step metrics over masses and front/rear suspension.
fn sweeps(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<()> {
    w.h(3, "2.4 Step metrics over masses and front/rear suspension");
    let step_spec = |vary: Vec<Vary>, out: &str| SweepSpec {
        linearised: false,
        vary,
        base: vec![],
        metrics: vec![
            Metric::RiseTime,
            Metric::SettlingTime,
            Metric::Overshoot,
            Metric::Peak,
            Metric::PeakTime,
        ],
        input: "y1".into(),
        output: out.into(),
        options: StepOptions {
            amplitude: STEP,
            ..StepOptions::default()
        },
    };
    let v = |n: &str, vals: &[f64]| Vary {
        name: n.into(),
        values: vals.to_vec(),
    };
    // Around the model's values: masses by fifths, stiffnesses by a quarter of the
    // front stiffness (the same step on both axles), dampings by thirds.
    let fifths = |ks: &[f64]| ks.iter().map(|k| (*k, 5.0)).collect::<Vec<_>>();
    let thirds = |ks: &[f64]| ks.iter().map(|k| (*k, 3.0)).collect::<Vec<_>>();
    let masses = st.around("m", &fifths(&[4.0, 5.0, 6.0, 7.0]))?;
    let wheels_m = |n: &str| st.around(n, &fifths(&[3.0, 5.0, 7.0]));
    let (k1, k2) = (st.param("k1")?, st.param("k2")?);
    let k1_v = [k1 - k1 / 4.0, k1, k1 + k1 / 4.0];
    let k2_v = [k2 - k1 / 4.0, k2, k2 + k1 / 4.0];
    let c1_v = st.around("c1", &thirds(&[2.0, 3.0, 4.0]))?;
    let damp = |n: &str| st.around(n, &thirds(&[2.0, 3.0, 4.0, 6.0]));
    let stiff = vec![v("k1", &k1_v), v("k2", &k2_v), v("c1", &c1_v)];
    let count = |vary: &[Vary]| vary.iter().map(|x| x.values.len()).product::<usize>();
    let sets: [(&str, String, Vec<Vary>, &str); 4] = [
        ("bcm_sweep_masses_x", format!("Bicycle model: heave `x` after a {STEP} m step under the front wheel, over body mass m and wheel masses m1 = front, m2 = rear"), vec![v("m", &masses), v("m1", &wheels_m("m1")?), v("m2", &wheels_m("m2")?)], "x"),
        ("bcm_sweep_front_rear_x", format!("Bicycle model: heave `x` after a {STEP} m front step, over front/rear stiffness and front damping ({} combinations)", count(&stiff)), stiff.clone(), "x"),
        ("bcm_sweep_front_rear_theta", format!("Bicycle model: pitch `theta` after a {STEP} m front step, over front/rear stiffness and front damping"), stiff, "theta"),
        ("bcm_sweep_damping_theta", format!("Bicycle model: pitch `theta` after a {STEP} m front step, over front and rear damping"), vec![v("c1", &damp("c1")?), v("c2", &damp("c2")?)], "theta"),
    ];
    for (name, caption, vary, out) in sets {
        let r = sweep::sweep(&st.model, &step_spec(vary, out), None)?;
        w.table(name, &caption, &sweep_table(&r), r.rows.len() <= 16)?;
    }
    let ch = study::Overlay {
        title: format!("bcm: heave after a front {STEP} m step, several body masses"),
        param: "m",
        values: masses,
        inputs: &["y1"],
        output: "x",
        duration: 4.0,
    }
    .chart(st, o)?;
    w.figure(
        "bcm_sweep_mass",
        "Bicycle model: heave after a front step for several body masses",
        &[ch],
    )?;
    Ok(())
}
