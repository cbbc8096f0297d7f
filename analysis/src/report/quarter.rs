//! Section 1: the quarter car.

#[allow(clippy::wildcard_imports)]
use super::*;

#[allow(clippy::too_many_lines)]
pub(super) fn quarter(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    qtd: &Study,
    fcm: &Study,
    claims: &mut Vec<Claim>,
) -> R<()> {
    w.h(2, "1 Quarter car");
    w.p(
        "Model `qcm` (thesis section 3.1): sprung mass `ms` on the suspension spring `ks` and \
         damper `cs`, unsprung mass `mu` on the tyre `kt`. Coordinates `xs` (body) and `xu` \
         (wheel), input `y` (road). Parameters at the study's base values:",
    );
    w.p(&st.defaults_table());
    // The quarter car stands for a corner of the full car.
    let (quarter_of, ms0) = (fcm.param("m")? / 4.0, st.param("ms")?);
    if (ms0 - quarter_of).abs() > 1e-9 * ms0.abs() {
        w.p(&format!(
            "`{}` is described as a quarter of the body, but a quarter of the full car's \
             body (`{}`, {}) is {} kg: the quarter car is a {} corner than the full \
             car's (section 4.4 compares the other models' inputs).",
            st.quote("ms")?,
            fcm.model.name,
            fcm.quote("m")?,
            num(quarter_of),
            if ms0 > quarter_of {
                "heavier"
            } else {
                "lighter"
            }
        ));
    }
    let (_, l) = st.at(&[])?;
    let t = st.modes_table()?;
    w.table(
        "qcm_modes",
        "Quarter car: modes (frequencies and damping ratios as MATLAB `damp` defines them)",
        &t,
        true,
    )?;

    // 1.1 Step response.
    w.h(3, "1.1 Step response");
    let outs = ["xs", "xu", "travel", "tyre_defl", "body_acc", "tyre_force"];
    let r = step_resp(&l, &["y"], STEP, &outs, 3.0, o.dt)?;
    w.figure(
        "qcm_step",
        &format!("Quarter car, {STEP} m road step: sprung and unsprung mass, suspension travel and tyre deflection, body acceleration"),
        &[
            chart_of(&format!("qcm: {STEP} m road step"), "displacement (m)", &r, &["xs", "xu"]),
            chart_of("qcm: deflections", "deflection (m)", &r, &["travel", "tyre_defl"]),
            chart_of("qcm: body acceleration", "body acceleration (m/s^2)", &r, &["body_acc"]),
        ],
    )?;
    let mut runs = Vec::new();
    for n in outs {
        let unit = l.output_units[l.output_index(n)?].clone();
        runs.push((n, unit, info(&l, &["y"], STEP, n)?));
    }
    let largest = largest_finals(runs.iter().map(|(_, u, s)| (u.as_str(), s)));
    let mut rows = Vec::new();
    for (n, unit, s) in &runs {
        rows.push(vec![
            format!("`{n}` ({unit})"),
            opt(s.rise_time),
            opt(s.settling_time),
            opt(s.settling_time_peak_error),
            overshoot(s, unit, &largest),
            sig(s.peak),
            sig(s.peak_time),
            sig(s.steady_state),
        ]);
    }
    let t = md_table(
        &[
            "output",
            "rise (s)",
            "settling (s)",
            "settling, 2 % of peak error (s)",
            "overshoot (%)",
            "peak",
            "peak time (s)",
            "final",
        ],
        &rows,
    );
    w.table(
        "qcm_step",
        &format!(
            "Quarter car: step metrics for a {STEP} m road step ({})",
            dashes()
        ),
        &t,
        true,
    )?;
    // The tyre's load at the static equilibrium under gravity.
    let (ms0, mu0) = (st.param("ms")?, st.param("mu")?);
    let static_load = st.static_tyre_load()?;
    let tf_peak = info(&l, &["y"], STEP, "tyre_force")?.peak;
    // Lift-off depends on the minimum of the contact force, not on its peak: on a step
    // up the dynamic force dips below zero only after its peak; on a drop (the same
    // response, negated) its peak becomes the dip.
    let tf_min = r
        .column("tyre_force")
        .map(|c| c.iter().copied().fold(f64::INFINITY, f64::min))
        .unwrap_or(f64::NAN);
    let (up_min, down_min) = (static_load + tf_min, static_load - tf_peak);
    let verdict = |min: f64, what: &str| {
        if min < 0.0 {
            format!(
                "on a {STEP} m {what} the contact force would fall to {} N: a real tyre leaves the road, which this linear model (like the thesis's) cannot show",
                sig(min)
            )
        } else {
            format!(
                "on a {STEP} m {what} the contact force stays above {} N: the wheel stays on the road",
                sig(min)
            )
        }
    };
    w.p(&format!(
        "The dynamic tyre force of the {STEP} m step up runs from {} N to {} N, {} times the static wheel load ({} N) at its peak. Lift-off depends on the minimum of the contact force (static load plus dynamic force), not on its peak: {}; {}. Section 6 runs both on the nonlinear quarter car.",
        sig(tf_min),
        sig(tf_peak),
        sig(tf_peak / static_load),
        sig(static_load),
        verdict(up_min, "step up"),
        verdict(down_min, "drop (the same response, negated)"),
    ));

    // 1.2 ms x mu sweep.
    w.h(3, "1.2 Step metrics over sprung and unsprung mass");
    // The model's ms to twice it in steps of a fifth, its mu to seven times it.
    let ms_v = st.around("ms", &[5.0, 6.0, 7.0, 8.0, 9.0, 10.0].map(|k| (k, 5.0)))?;
    let mu_v = st.around("mu", &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0].map(|k| (k, 1.0)))?;
    let range = |v: &[f64]| {
        format!(
            "{}..{}",
            num(v.first().copied().unwrap_or(f64::NAN)),
            num(v.last().copied().unwrap_or(f64::NAN))
        )
    };
    let mk = |out: &str, metrics: Vec<Metric>| SweepSpec {
        vary: vec![
            Vary {
                name: "ms".into(),
                values: ms_v.clone(),
            },
            Vary {
                name: "mu".into(),
                values: mu_v.clone(),
            },
        ],
        base: vec![],
        metrics,
        input: "y".into(),
        output: out.into(),
        options: StepOptions {
            amplitude: STEP,
            ..StepOptions::default()
        },
    };
    let sx = sweep::sweep(
        &st.model,
        &mk(
            "xs",
            vec![
                Metric::RiseTime,
                Metric::SettlingTime,
                Metric::Overshoot,
                Metric::Peak,
                Metric::PeakTime,
            ],
        ),
        None,
    )?;
    w.table(
        "qcm_sweep_ms_mu_xs",
        &format!(
            "Quarter car: step metrics of `xs` over ms = {} kg x mu = {} kg ({} combinations)",
            range(&ms_v),
            range(&mu_v),
            ms_v.len() * mu_v.len()
        ),
        &sweep_table(&sx),
        false,
    )?;
    let sa = sweep::sweep(&st.model, &mk("body_acc", vec![Metric::Peak]), None)?;
    let rough = "iso8608:C";
    // r.m.s. body acceleration and tyre force on class C at 20 m/s, per (ms, mu).
    let mut rand_acc = Vec::new();
    let mut rand_tf = Vec::new();
    for ms in &ms_v {
        for mu in &mu_v {
            let (v, l) = st.at(&[("ms", *ms), ("mu", *mu)])?;
            let r = road_resp(
                st,
                &v,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc", "tyre_force"],
                o,
            )?;
            rand_acc.push(Some(rms(&r, "body_acc")));
            rand_tf.push(Some(rms(&r, "tyre_force")));
        }
    }
    let grid_of = |col: &[Option<f64>]| -> String {
        let mut head: Vec<String> = vec!["ms \\ mu (kg)".into()];
        head.extend(mu_v.iter().map(|v| num(*v)));
        let rows: Vec<Vec<String>> = ms_v
            .iter()
            .enumerate()
            .map(|(i, ms)| {
                let mut r = vec![num(*ms)];
                r.extend((0..mu_v.len()).map(|j| opt(col[i * mu_v.len() + j])));
                r
            })
            .collect();
        let h: Vec<&str> = head.iter().map(String::as_str).collect();
        md_table(&h, &rows)
    };
    let grid = |res: &sweep::SweepResult, m: Metric| grid_of(&res.column(m).unwrap_or_default());
    w.table(
        "qcm_grid_overshoot",
        "Overshoot of `xs` (%) over ms (rows) and mu (columns)",
        &grid(&sx, Metric::Overshoot),
        true,
    )?;
    w.table(
        "qcm_grid_settling",
        "Settling time of `xs` (s)",
        &grid(&sx, Metric::SettlingTime),
        true,
    )?;
    w.table(
        "qcm_grid_peak_time",
        "Peak time of `xs` (s)",
        &grid(&sx, Metric::PeakTime),
        true,
    )?;
    w.table(
        "qcm_grid_body_acc",
        &format!("Peak body acceleration (m/s^2) after the {STEP} m step"),
        &grid(&sa, Metric::Peak),
        true,
    )?;
    w.table(
        "qcm_grid_rms_body_acc",
        &format!("r.m.s. body acceleration (m/s^2) on an ISO 8608 class C road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run"),
        &grid_of(&rand_acc),
        true,
    )?;
    w.table(
        "qcm_grid_rms_tyre_force",
        &format!(
            "r.m.s. dynamic tyre force (N) on an ISO 8608 class C road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run (static load {} N at ms = {}, mu = {})",
            sig(static_load),
            num(ms0),
            num(mu0)
        ),
        &grid_of(&rand_tf),
        true,
    )?;
    let mut ovl = Chart::new(
        &format!("qcm: xs after a {STEP} m step, {}", st.quote("mu")?),
        "t (s)",
        "xs (m)",
    );
    let mut ovl_u = Chart::new(
        &format!("qcm: xu after a {STEP} m step, {}", st.quote("ms")?),
        "t (s)",
        "xu (m)",
    );
    for ms in &ms_v {
        let (_, lm) = st.at(&[("ms", *ms)])?;
        let r = step_resp(&lm, &["y"], STEP, &["xs"], 4.0, o.dt)?;
        ovl = ovl.line(&format!("ms = {} kg", num(*ms)), &r.t, col(&r, "xs"));
    }
    for mu in mu_v.iter().step_by(2) {
        let (_, lm) = st.at(&[("mu", *mu)])?;
        let r = step_resp(&lm, &["y"], STEP, &["xu"], 1.0, o.dt)?;
        ovl_u = ovl_u.line(&format!("mu = {} kg", num(*mu)), &r.t, col(&r, "xu"));
    }
    w.figure(
        "qcm_sweep_masses",
        "Quarter car: step responses for several sprung and unsprung masses",
        &[ovl, ovl_u],
    )?;

    // Claims on masses: over ms at the model's mu, over mu at the model's ms.
    let fb: Vec<f64> = ms_v
        .iter()
        .map(|ms| st.mode_of(&[("ms", *ms)], "xs").map(|m| m.0))
        .collect::<R<_>>()?;
    let acc_ms: Vec<f64> = ms_v
        .iter()
        .map(|ms| cell(&sa, &[("ms", *ms), ("mu", mu0)], Metric::Peak))
        .collect();
    let acc_rand: Vec<f64> = ms_v
        .iter()
        .map(|ms| {
            let (v, l) = st.at(&[("ms", *ms)])?;
            let r = road_resp(
                st,
                &v,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc"],
                o,
            )?;
            Ok(rms(&r, "body_acc"))
        })
        .collect::<R<_>>()?;
    claims.push(
        ClaimSpec {
            claim: "A heavier sprung mass lowers the body natural frequency".into(),
            source: "common rule; thesis §1.6/§3.1".into(),
            evidence: format!(
                "body frequency (Hz) for ms = {}: {}",
                params(&ms_v),
                list(&fb)
            ),
            required: vec![],
            supporting: vec![Check::falls(&fb)],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
        claim: "A heavier sprung mass gives less body acceleration (better comfort)".into(),
        source: "common rule".into(),
        evidence: format!(
            "peak body acc. after the {STEP} m step (m/s^2): {}; r.m.s. on ISO class C at {V_RANDOM} m/s over {T_RANDOM} s: {}",
            list(&acc_ms),
            list(&acc_rand)
        ),
        required: vec![],
        supporting: vec![Check::falls(&acc_ms), Check::falls(&acc_rand)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    let fw: Vec<f64> = mu_v
        .iter()
        .map(|mu| st.mode_of(&[("mu", *mu)], "xu").map(|m| m.0))
        .collect::<R<_>>()?;
    let tf_mu: Vec<f64> = mu_v
        .iter()
        .map(|mu| {
            let (v, l) = st.at(&[("mu", *mu)])?;
            let r = road_resp(
                st,
                &v,
                &l,
                "irc:x0=1",
                V_IRC,
                4.0,
                Tracks::Identical,
                &["tyre_force"],
                o,
            )?;
            Ok(peak(&r, "tyre_force"))
        })
        .collect::<R<_>>()?;
    let dyn_mu: Vec<f64> = mu_v
        .iter()
        .map(|mu| {
            let (v, l) = st.at(&[("mu", *mu)])?;
            let r = road_resp(
                st,
                &v,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["tyre_force"],
                o,
            )?;
            Ok(rms(&r, "tyre_force"))
        })
        .collect::<R<_>>()?;
    claims.push(
        ClaimSpec {
        claim: "A heavier unsprung mass lowers the wheel-hop frequency and raises the dynamic tyre load (worse road holding)".into(),
        source: "common rule; thesis §1.4 (wheel contact)".into(),
        evidence: format!(
            "wheel-hop frequency (Hz) for mu = {}: {}; peak tyre force over the IRC breaker at {IRC_KMH} km/h (N): {}; r.m.s. tyre force on class C at {V_RANDOM} m/s over {T_RANDOM} s (N): {}",
            params(&mu_v),
            list(&fw),
            list(&tf_mu),
            list(&dyn_mu)
        ),
        required: vec![Check::falls(&fw)],
        supporting: vec![Check::rises(&dyn_mu), Check::rises(&tf_mu)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );

    // 1.3 One at a time.
    w.h(
        3,
        "1.3 Suspension stiffness, damping and tyre stiffness, one at a time",
    );
    let around = ["ms", "mu", "ks", "cs", "kt"]
        .iter()
        .map(|n| st.quote(n))
        .collect::<R<Vec<_>>>()?
        .join(", ");
    w.p(&format!(
        "Around {around}; {STEP} m road step; the random-road columns are r.m.s. values \
         on an ISO 8608 class C road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run.",
    ));
    // Each parameter from half (cs: a third) to twice (cs: 7/3) the model's value.
    let unit_of = |p: &str| {
        st.model
            .param_index(p)
            .map(|i| st.model.params[i].unit.clone())
            .unwrap_or_default()
    };
    let halves = [(1.0, 2.0), (3.0, 4.0), (1.0, 1.0), (3.0, 2.0), (2.0, 1.0)];
    let thirds = [(1.0, 3.0), (2.0, 3.0), (1.0, 1.0), (5.0, 3.0), (7.0, 3.0)];
    let cases: [(&str, String, Vec<f64>); 3] = [
        ("ks", unit_of("ks"), st.around("ks", &halves)?),
        ("cs", unit_of("cs"), st.around("cs", &thirds)?),
        ("kt", unit_of("kt"), st.around("kt", &halves)?),
    ];
    /// The figures of one value of a parameter varied one at a time.
    struct Vary1 {
        body_f: f64,
        wheel_f: f64,
        overshoot: f64,
        peak_acc: f64,
        rms_acc: f64,
    }
    let mut collected: Vec<(String, Vec<Vary1>)> = Vec::new();
    let mut charts = Vec::new();
    for (p, unit, vals) in &cases {
        let mut rows = Vec::new();
        let mut nums = Vec::new();
        let mut c = Chart::new(
            &format!("qcm: xs after a {STEP} m step, several {p}"),
            "t (s)",
            "xs (m)",
        );
        for v in vals {
            let (values, l) = st.at(&[(p, *v)])?;
            let (fb, zb) = st.mode_of(&[(p, *v)], "xs")?;
            let fwh = st.mode_of(&[(p, *v)], "xu")?.0;
            let sx = info(&l, &["y"], STEP, "xs")?;
            let sa = info(&l, &["y"], STEP, "body_acc")?;
            let str_ = info(&l, &["y"], STEP, "travel")?;
            let rr = road_resp(
                st,
                &values,
                &l,
                rough,
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc", "tyre_force"],
                o,
            )?;
            let ra = rms(&rr, "body_acc");
            let rtf = rms(&rr, "tyre_force");
            let ov = sx.overshoot.unwrap_or(f64::NAN);
            nums.push(Vary1 {
                body_f: fb,
                wheel_f: fwh,
                overshoot: ov,
                peak_acc: sa.peak,
                rms_acc: ra,
            });
            rows.push(vec![
                num(*v),
                sig(fb),
                sig(zb),
                sig(fwh),
                opt(sx.overshoot),
                opt(sx.settling_time),
                sig(sa.peak),
                sig(str_.peak),
                sig(ra),
                sig(rtf),
            ]);
            let r = step_resp(&l, &["y"], STEP, &["xs"], 3.0, o.dt)?;
            c = c.line(&format!("{p} = {} {unit}", num(*v)), &r.t, col(&r, "xs"));
        }
        let head = [
            &format!("{p} ({unit})") as &str,
            "body f (Hz)",
            "body ζ",
            "wheel f (Hz)",
            "xs overshoot (%)",
            "xs settling (s)",
            "peak body acc. (m/s^2)",
            "peak travel (m)",
            "r.m.s. body acc., class C (m/s^2)",
            "r.m.s. tyre force, class C (N)",
        ];
        w.table(
            &format!("qcm_vary_{p}"),
            &format!("Quarter car: varying {p}"),
            &md_table(&head, &rows),
            true,
        )?;
        charts.push(c);
        collected.push((p.to_string(), nums));
    }
    w.figure(
        "qcm_vary",
        "Quarter car: step responses of the body for several ks, cs, kt",
        &charts,
    )?;
    let of = |p: &str, k: fn(&Vary1) -> f64| -> Vec<f64> {
        collected
            .iter()
            .find(|(n, _)| n == p)
            .map(|(_, v)| v.iter().map(k).collect())
            .unwrap_or_default()
    };
    let values_of = |p: &str| -> Vec<f64> {
        cases
            .iter()
            .find(|(n, _, _)| *n == p)
            .map(|c| c.2.clone())
            .unwrap_or_default()
    };
    claims.push(
        ClaimSpec {
            claim: "More suspension damping gives less overshoot".into(),
            source: "common rule; thesis §1.5 (dampers)".into(),
            evidence: format!(
                "xs overshoot (%) for cs = {}: {}",
                params(&values_of("cs")),
                list(&of("cs", |r| r.overshoot))
            ),
            required: vec![],
            supporting: vec![Check::falls(&of("cs", |r| r.overshoot))],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
            claim: "More damping makes the ride harsher (more body acceleration)".into(),
            source: "common rule".into(),
            evidence: format!(
                "peak body acc. after the step (m/s^2): {}; r.m.s. on class C: {}",
                list(&of("cs", |r| r.peak_acc)),
                list(&of("cs", |r| r.rms_acc))
            ),
            required: vec![],
            supporting: vec![
                Check::rises(&of("cs", |r| r.peak_acc)),
                Check::rises(&of("cs", |r| r.rms_acc)),
            ],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
            claim: "A stiffer tyre raises the wheel-hop frequency".into(),
            source: "common rule".into(),
            evidence: format!(
                "wheel-hop frequency (Hz) for kt = {}: {}",
                params(&values_of("kt")),
                list(&of("kt", |r| r.wheel_f))
            ),
            required: vec![],
            supporting: vec![Check::rises(&of("kt", |r| r.wheel_f))],
            if_none: Verdict::Contradicted,
        }
        .decided(),
    );
    claims.push(
        ClaimSpec {
        claim: "A stiffer suspension spring raises the body frequency and the body acceleration (harsher ride)".into(),
        source: "common rule".into(),
        evidence: format!(
            "body frequency (Hz) for ks = {}: {}; r.m.s. body acc. on class C: {}",
            params(&values_of("ks")),
            list(&of("ks", |r| r.body_f)),
            list(&of("ks", |r| r.rms_acc))
        ),
        required: vec![],
        supporting: vec![Check::rises(&of("ks", |r| r.body_f)), Check::rises(&of("ks", |r| r.rms_acc))],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );

    // 1.4 Road inputs.
    w.h(
        3,
        "1.4 Road inputs: pulse, sine, random road, single and double bump",
    );
    let c = |label, spec, speed, duration| RoadCase {
        label,
        spec,
        speed,
        duration,
        tracks: Tracks::Identical,
    };
    let inputs = [
        c(
            "pulse (cleat 0.05 m x 0.5 m)",
            "cleat:h=0.05,l=0.5,x0=1",
            10.0,
            3.0,
        ),
        c(
            "sine 0.02 m, 10 m wavelength (1 Hz)",
            "sine:a=0.02,wl=10",
            10.0,
            8.0,
        ),
        c("ISO 8608 class C", "iso8608:C", V_RANDOM, T_RANDOM),
        c("IRC speed breaker", "irc:x0=1", V_IRC, 3.0),
        c(
            "two harmonic bumps 0.1 m x 3.7 m, 10 m apart",
            "bumps:n=2,spacing=10,h=0.1,l=3.7,x0=1",
            V_IRC,
            5.0,
        ),
        c(
            "pothole 0.05 m x 0.4 m",
            "pothole:d=0.05,l=0.4,x0=1",
            10.0,
            3.0,
        ),
    ];
    let cols = [
        ("peak xs (m)", Fig::Peak("xs")),
        ("peak xu (m)", Fig::Peak("xu")),
        ("peak body acc. (m/s^2)", Fig::Peak("body_acc")),
        ("r.m.s. body acc. (m/s^2)", Fig::Rms("body_acc")),
        ("peak travel (m)", Fig::Peak("travel")),
        (
            "peak tyre force / static load",
            Fig::PeakPer("tyre_force", static_load),
        ),
    ];
    let runs = run_cases(st, &inputs, &cols, &[], o)?;
    let t = cases_table(&inputs, &runs, &cols, true);
    let charts: Vec<Chart> = inputs
        .iter()
        .zip(&runs)
        .map(|(c, (r, h))| {
            chart_of(
                &format!("qcm: {} at {} m/s", c.label, sig(c.speed)),
                "displacement (m)",
                r,
                &["xs", "xu"],
            )
            .line("road y", &h.t, col(h, "y"))
        })
        .collect();
    let (values, l) = st.at(&[])?;
    w.table(
        "qcm_roads",
        "Quarter car: response to road inputs",
        &t,
        true,
    )?;
    w.figure(
        "qcm_roads",
        "Quarter car: body and wheel over each road input",
        &charts,
    )?;

    // Claims: classes scale, small bumps absorbed by the wheel, tyre damping negligible.
    let classes = ["B", "C", "D"];
    let cls: Vec<f64> = classes
        .iter()
        .map(|c| {
            let r = road_resp(
                st,
                &values,
                &l,
                &format!("iso8608:{c}"),
                V_RANDOM,
                T_RANDOM,
                Tracks::Identical,
                &["body_acc"],
                o,
            )?;
            Ok(rms(&r, "body_acc"))
        })
        .collect::<R<_>>()?;
    // Each class against the one before.
    let ratios: Vec<f64> = cls.windows(2).map(|w| w[1] / w[0]).collect();
    claims.push(
        ClaimSpec {
        claim: "Rougher ISO 8608 classes give proportionally larger responses (each class has 4x the PSD, so 2x the r.m.s. response of a linear model)".into(),
        source: "thesis §4.3.2 (classes A-H)".into(),
        evidence: format!(
            "r.m.s. body acc. on classes {} at {V_RANDOM} m/s over {T_RANDOM} s (m/s^2): {}; ratios {}",
            classes.join(", "),
            list(&cls),
            list(&ratios)
        ),
        required: vec![],
        supporting: vec![Check::AllNear { figures: ratios.to_vec(), target: 2.0, tol: 0.02 }],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    // A short cleat and a long harmonic bump of the same height, at the same speed.
    let (bump_h, short_l, long_l, bump_v) = (0.05, 0.1, 10.0, 10.0);
    let short = road_resp(
        st,
        &values,
        &l,
        &format!("cleat:h={},l={},x0=1", num(bump_h), num(short_l)),
        bump_v,
        3.0,
        Tracks::Identical,
        &["xs", "xu"],
        o,
    )?;
    let long = road_resp(
        st,
        &values,
        &l,
        &format!("harmonic:h={},l={},x0=1", num(bump_h), num(long_l)),
        bump_v,
        4.0,
        Tracks::Identical,
        &["xs", "xu"],
        o,
    )?;
    let (rs, rl) = (
        peak(&short, "xs") / peak(&short, "xu"),
        peak(&long, "xs") / peak(&long, "xu"),
    );
    claims.push(
        ClaimSpec {
        claim: "Small (short) bumps are absorbed by the wheel; large (long) ones pass through the suspension to the body".into(),
        source: "thesis §1.4".into(),
        evidence: format!(
            "peak xs / peak xu: {} m long cleat {}, {} m long harmonic bump {} (both {} m high, {} m/s)",
            num(short_l),
            sig(rs),
            num(long_l),
            sig(rl),
            num(bump_h),
            num(bump_v)
        ),
        required: vec![],
        supporting: vec![Check::less(rs, 0.5 * rl)],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    let (_, ltd) = qtd.at(&[])?;
    let change = |n: &str| -> R<f64> {
        let a = info(&l, &["y"], STEP, n)?;
        let b = info(&ltd, &["y"], STEP, n)?;
        Ok(100.0 * (b.peak - a.peak) / a.peak)
    };
    let (d_xs, d_acc) = (change("xs")?, change("body_acc")?);
    let (vtd, _) = qtd.at(&[])?;
    let rq = road_resp(
        st,
        &values,
        &l,
        rough,
        V_RANDOM,
        T_RANDOM,
        Tracks::Identical,
        &["body_acc", "tyre_force"],
        o,
    )?;
    let rt = road_resp(
        qtd,
        &vtd,
        &ltd,
        rough,
        V_RANDOM,
        T_RANDOM,
        Tracks::Identical,
        &["body_acc", "tyre_force"],
        o,
    )?;
    let dr = 100.0 * (rms(&rt, "body_acc") - rms(&rq, "body_acc")) / rms(&rq, "body_acc");
    let df = 100.0 * (rms(&rt, "tyre_force") - rms(&rq, "tyre_force")) / rms(&rq, "tyre_force");
    w.p(&format!(
        "Tyre damping (`qcm-tyre-damping`, {}, the road velocity fed exactly): peak \
         `xs` after the step changes by {} %, peak body acceleration by {} %; on class C at \
         {V_RANDOM} m/s (r.m.s. over {T_RANDOM} s) the r.m.s. body acceleration changes by {} % and the r.m.s. tyre force by {} %.",
        qtd.quote("cu")?,
        sig(d_xs),
        sig(d_acc),
        sig(dr),
        sig(df)
    ));
    claims.push(
        ClaimSpec {
        claim: "Tyre damping is small compared with the shock absorber and can be ignored".into(),
        source: "thesis §3.1 (eq. 3.10), §3.2".into(),
        evidence: format!(
            "{} changes peak xs by {} %, peak body acc. by {} %, r.m.s. body acc. on class C by {} %, r.m.s. tyre force by {} %",
            qtd.quote("cu")?,
            sig(d_xs),
            sig(d_acc),
            sig(dr),
            sig(df)
        ),
        required: vec![Check::less(d_xs.abs(), 5.0), Check::less(dr.abs(), 5.0)],
        supporting: vec![Check::less(d_acc.abs(), 5.0), Check::less(df.abs(), 5.0)],
        if_none: Verdict::Qualified,
    }
    .decided(),
    );
    Ok(())
}
