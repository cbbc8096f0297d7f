//! Section 1: the quarter car.

#[allow(clippy::wildcard_imports)]
use super::*;
use study::{GridStudy, Measure, OneAtATime, Overlay};

/// The outputs of the step response (1.1).
const STEP_OUTPUTS: [&str; 6] = ["xs", "xu", "travel", "tyre_defl", "body_acc", "tyre_force"];
/// The columns of the step table (1.1): the report's step metrics, with the settling
/// time against the peak error.
const STEP_COLUMNS: [Metric; 7] = [
    Metric::RiseTime,
    Metric::SettlingTime,
    Metric::SettlingTimePeakError,
    Metric::Overshoot,
    Metric::Peak,
    Metric::PeakTime,
    Metric::SteadyState,
];
/// The model's ms to twice it in steps of a fifth (1.2).
const MS_FACTORS: [(f64, f64); 6] = [
    (5.0, 5.0),
    (6.0, 5.0),
    (7.0, 5.0),
    (8.0, 5.0),
    (9.0, 5.0),
    (10.0, 5.0),
];
/// The model's mu to seven times it (1.2).
const MU_FACTORS: [(f64, f64); 7] = [
    (1.0, 1.0),
    (2.0, 1.0),
    (3.0, 1.0),
    (4.0, 1.0),
    (5.0, 1.0),
    (6.0, 1.0),
    (7.0, 1.0),
];
/// Half to twice the model's value (1.3: ks, kt).
const HALVES: [(f64, f64); 5] = [(1.0, 2.0), (3.0, 4.0), (1.0, 1.0), (3.0, 2.0), (2.0, 1.0)];
/// A third to 7/3 of the model's value (1.3: cs).
const THIRDS: [(f64, f64); 5] = [(1.0, 3.0), (2.0, 3.0), (1.0, 1.0), (5.0, 3.0), (7.0, 3.0)];
/// The random road of the quarter car's studies.
const CLASS_C: RoadCase = RoadCase {
    label: "ISO 8608 class C",
    spec: "iso8608:C",
    speed: V_RANDOM,
    duration: T_RANDOM,
    tracks: Tracks::Identical,
};
/// The IRC speed breaker at its design speed (1.2: the tyre force over mu).
const IRC_BREAKER: RoadCase = RoadCase {
    label: "IRC speed breaker",
    spec: "irc:x0=1",
    speed: V_IRC,
    duration: 4.0,
    tracks: Tracks::Identical,
};
/// The body frequency, Hz.
const BODY_F: Measure = Measure::ModeFreq("xs");
/// The wheel-hop frequency, Hz.
const WHEEL_F: Measure = Measure::ModeFreq("xu");
/// The overshoot of `xs` after the step, %.
const OVERSHOOT: Measure = Measure::Step("xs", Metric::Overshoot);
/// The peak body acceleration after the step, m/s^2.
const PEAK_ACC: Measure = Measure::Step("body_acc", Metric::Peak);
/// The r.m.s. body acceleration on class C, m/s^2.
const RMS_ACC: Measure = Measure::Rms(&CLASS_C, "body_acc");
/// The r.m.s. dynamic tyre force on class C, N.
const RMS_TYRE_FORCE: Measure = Measure::Rms(&CLASS_C, "tyre_force");

/// Section 1: the model and its modes, then one function per subsection.
pub(super) fn quarter(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    qtd: &Study,
    fcm: &Study,
    claims: &mut Vec<Claim>,
) -> R<()> {
    model(w, st, fcm)?;
    let static_load = step(w, o, st)?;
    masses(w, o, st, static_load, claims)?;
    one_at_a_time(w, o, st, claims)?;
    roads(w, o, st, qtd, static_load, claims)
}

/// The model, its parameters, how its body compares with the full car's, its modes.
fn model(w: &mut Writer, st: &Study, fcm: &Study) -> R<()> {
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
    let t = st.modes_table()?;
    w.table(
        "qcm_modes",
        "Quarter car: modes (frequencies and damping ratios as MATLAB `damp` defines them)",
        &t,
        true,
    )?;

    Ok(())
}

/// 1.1 Step response; returns the static tyre load, N.
fn step(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<f64> {
    let (_, l) = st.at(&[])?;
    w.h(3, "1.1 Step response");
    let r = step_resp(&l, &["y"], STEP, &STEP_OUTPUTS, 3.0, o.dt)?;
    w.figure(
        "qcm_step",
        &format!("Quarter car, {STEP} m road step: sprung and unsprung mass, suspension travel and tyre deflection, body acceleration"),
        &[
            chart_of(&format!("qcm: {STEP} m road step"), "displacement (m)", &r, &["xs", "xu"]),
            chart_of("qcm: deflections", "deflection (m)", &r, &["travel", "tyre_defl"]),
            chart_of("qcm: body acceleration", "body acceleration (m/s^2)", &r, &["body_acc"]),
        ],
    )?;
    w.table(
        "qcm_step",
        &format!(
            "Quarter car: step metrics for a {STEP} m road step ({})",
            dashes()
        ),
        &step_table(&l, &[("", &["y"])], &STEP_OUTPUTS, &STEP_COLUMNS)?,
        true,
    )?;
    // The tyre's load at the static equilibrium under gravity.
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

    Ok(static_load)
}

/// 1.2 Step metrics over sprung and unsprung mass, and the claims on masses.
fn masses(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    static_load: f64,
    claims: &mut Vec<Claim>,
) -> R<()> {
    let (ms0, mu0) = (st.param("ms")?, st.param("mu")?);
    w.h(3, "1.2 Step metrics over sprung and unsprung mass");
    let xs_metrics = vec![
        Metric::RiseTime,
        Metric::SettlingTime,
        Metric::Overshoot,
        Metric::Peak,
        Metric::PeakTime,
    ];
    let masses = GridStudy {
        rows: ("ms", &MS_FACTORS),
        cols: ("mu", &MU_FACTORS),
        input: "y",
        sweeps: vec![("xs", xs_metrics), ("body_acc", vec![Metric::Peak])],
        roads: vec![RMS_ACC, RMS_TYRE_FORCE],
    };
    let grid = masses.run(st, o)?;
    // The body frequency over ms; the wheel-hop frequency and the tyre force over the
    // IRC breaker over mu (the other mass at the model's value).
    let over_ms = OneAtATime {
        params: vec![("ms", &MS_FACTORS)],
        inputs: &["y"],
        cols: vec![("body f (Hz)", BODY_F)],
    }
    .run(st, o)?;
    let over_mu = OneAtATime {
        params: vec![("mu", &MU_FACTORS)],
        inputs: &["y"],
        cols: vec![
            ("wheel f (Hz)", WHEEL_F),
            (
                "peak tyre force, IRC breaker (N)",
                Measure::Peak(&IRC_BREAKER, "tyre_force"),
            ),
        ],
    }
    .run(st, o)?;
    let (rows, cols) = (&grid.rows, &grid.cols);
    if let Some(sx) = grid.sweep("xs") {
        w.table(
            "qcm_sweep_ms_mu_xs",
            &format!(
                "Quarter car: step metrics of `xs` over {} = {} {} x {} = {} {} ({} combinations)",
                rows.name,
                rows.range(),
                rows.unit,
                cols.name,
                cols.range(),
                cols.unit,
                rows.values.len() * cols.values.len()
            ),
            &sweep_table(sx),
            false,
        )?;
    }
    let grid_tables = [
        (
            "qcm_grid_overshoot",
            format!(
                "Overshoot of `xs` (%) over {} (rows) and {} (columns)",
                rows.name, cols.name
            ),
            Measure::Step("xs", Metric::Overshoot),
        ),
        (
            "qcm_grid_settling",
            "Settling time of `xs` (s)".to_string(),
            Measure::Step("xs", Metric::SettlingTime),
        ),
        (
            "qcm_grid_peak_time",
            "Peak time of `xs` (s)".to_string(),
            Measure::Step("xs", Metric::PeakTime),
        ),
        (
            "qcm_grid_body_acc",
            format!("Peak body acceleration (m/s^2) after the {STEP} m step"),
            PEAK_ACC,
        ),
        (
            "qcm_grid_rms_body_acc",
            format!("r.m.s. body acceleration (m/s^2) on an {} road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run", CLASS_C.label),
            RMS_ACC,
        ),
        (
            "qcm_grid_rms_tyre_force",
            format!(
                "r.m.s. dynamic tyre force (N) on an {} road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run (static load {} N at ms = {}, mu = {})",
                CLASS_C.label,
                sig(static_load),
                num(ms0),
                num(mu0)
            ),
            RMS_TYRE_FORCE,
        ),
    ];
    for (name, caption, m) in &grid_tables {
        w.table(name, caption, &grid.table(*m), true)?;
    }
    let overlays = [
        Overlay {
            title: format!("qcm: xs after a {STEP} m step, {}", st.quote("mu")?),
            param: "ms",
            values: rows.values.clone(),
            inputs: &["y"],
            output: "xs",
            duration: 4.0,
        },
        Overlay {
            title: format!("qcm: xu after a {STEP} m step, {}", st.quote("ms")?),
            param: "mu",
            values: cols.values.iter().copied().step_by(2).collect(),
            inputs: &["y"],
            output: "xu",
            duration: 1.0,
        },
    ];
    w.figure(
        "qcm_sweep_masses",
        "Quarter car: step responses for several sprung and unsprung masses",
        &overlays
            .iter()
            .map(|ov| ov.chart(st, o))
            .collect::<R<Vec<_>>>()?,
    )?;

    // Claims on masses: over ms at the model's mu, over mu at the model's ms.
    let fb = over_ms.of("ms", BODY_F);
    let acc_ms = grid.along("ms", PEAK_ACC);
    let acc_rand = grid.along("ms", RMS_ACC);
    claims.push(
        ClaimSpec {
            claim: "A heavier sprung mass lowers the body natural frequency".into(),
            source: "common rule; thesis §1.6/§3.1".into(),
            evidence: format!(
                "body frequency (Hz) for ms = {}: {}",
                params(&over_ms.values("ms")),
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
    let fw = over_mu.of("mu", WHEEL_F);
    let tf_mu = over_mu.of("mu", Measure::Peak(&IRC_BREAKER, "tyre_force"));
    let dyn_mu = grid.along("mu", RMS_TYRE_FORCE);
    claims.push(
        ClaimSpec {
        claim: "A heavier unsprung mass lowers the wheel-hop frequency and raises the dynamic tyre load (worse road holding)".into(),
        source: "common rule; thesis §1.4 (wheel contact)".into(),
        evidence: format!(
            "wheel-hop frequency (Hz) for mu = {}: {}; peak tyre force over the IRC breaker at {IRC_KMH} km/h (N): {}; r.m.s. tyre force on class C at {V_RANDOM} m/s over {T_RANDOM} s (N): {}",
            params(&over_mu.values("mu")),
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

    Ok(())
}

/// 1.3 Suspension stiffness, damping and tyre stiffness one at a time, and their claims.
fn one_at_a_time(w: &mut Writer, o: &ReportOptions, st: &Study, claims: &mut Vec<Claim>) -> R<()> {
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
         on an {} road at {V_RANDOM} m/s, over the whole {T_RANDOM} s run.",
        CLASS_C.label
    ));
    let vary = OneAtATime {
        params: vec![("ks", &HALVES), ("cs", &THIRDS), ("kt", &HALVES)],
        inputs: &["y"],
        cols: vec![
            ("body f (Hz)", BODY_F),
            ("body ζ", Measure::ModeDamping("xs")),
            ("wheel f (Hz)", WHEEL_F),
            ("xs overshoot (%)", OVERSHOOT),
            ("xs settling (s)", Measure::Step("xs", Metric::SettlingTime)),
            ("peak body acc. (m/s^2)", PEAK_ACC),
            ("peak travel (m)", Measure::Step("travel", Metric::Peak)),
            ("r.m.s. body acc., class C (m/s^2)", RMS_ACC),
            ("r.m.s. tyre force, class C (N)", RMS_TYRE_FORCE),
        ],
    }
    .run(st, o)?;
    let mut charts = Vec::new();
    for p in &vary.params {
        if let Some(t) = vary.table(p.name) {
            w.table(
                &format!("qcm_vary_{}", p.name),
                &format!("Quarter car: varying {}", p.name),
                &t,
                true,
            )?;
        }
        charts.push(
            Overlay {
                title: format!("qcm: xs after a {STEP} m step, several {}", p.name),
                param: p.name,
                values: p.values.clone(),
                inputs: &["y"],
                output: "xs",
                duration: 3.0,
            }
            .chart(st, o)?,
        );
    }
    w.figure(
        "qcm_vary",
        "Quarter car: step responses of the body for several ks, cs, kt",
        &charts,
    )?;
    claims.push(
        ClaimSpec {
            claim: "More suspension damping gives less overshoot".into(),
            source: "common rule; thesis §1.5 (dampers)".into(),
            evidence: format!(
                "xs overshoot (%) for cs = {}: {}",
                params(&vary.values("cs")),
                list(&vary.of("cs", OVERSHOOT))
            ),
            required: vec![],
            supporting: vec![Check::falls(&vary.of("cs", OVERSHOOT))],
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
                list(&vary.of("cs", PEAK_ACC)),
                list(&vary.of("cs", RMS_ACC))
            ),
            required: vec![],
            supporting: vec![
                Check::rises(&vary.of("cs", PEAK_ACC)),
                Check::rises(&vary.of("cs", RMS_ACC)),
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
                params(&vary.values("kt")),
                list(&vary.of("kt", WHEEL_F))
            ),
            required: vec![],
            supporting: vec![Check::rises(&vary.of("kt", WHEEL_F))],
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
            params(&vary.values("ks")),
            list(&vary.of("ks", BODY_F)),
            list(&vary.of("ks", RMS_ACC))
        ),
        required: vec![],
        supporting: vec![Check::rises(&vary.of("ks", BODY_F)), Check::rises(&vary.of("ks", RMS_ACC))],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );

    Ok(())
}

/// 1.4 Road inputs, and the claims on classes, bump lengths and tyre damping.
fn roads(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    qtd: &Study,
    static_load: f64,
    claims: &mut Vec<Claim>,
) -> R<()> {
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
            V_ROAD,
            3.0,
        ),
        c(
            "sine 0.02 m, 10 m wavelength (1 Hz)",
            "sine:a=0.02,wl=10",
            V_ROAD,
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
            V_ROAD,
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
    let class = |label, spec| RoadCase {
        label,
        spec,
        speed: V_RANDOM,
        duration: T_RANDOM,
        tracks: Tracks::Identical,
    };
    let classes = [
        class("B", "iso8608:B"),
        class("C", "iso8608:C"),
        class("D", "iso8608:D"),
    ];
    let class_runs = run_cases(st, &classes, &[("", Fig::Rms("body_acc"))], &[], o)?;
    let cls: Vec<f64> = class_runs.iter().map(|(r, _)| rms(r, "body_acc")).collect();
    // Each class against the one before.
    let ratios: Vec<f64> = cls.windows(2).map(|w| w[1] / w[0]).collect();
    claims.push(
        ClaimSpec {
        claim: "Rougher ISO 8608 classes give proportionally larger responses (each class has 4x the PSD, so 2x the r.m.s. response of a linear model)".into(),
        source: "thesis §4.3.2 (classes A-H)".into(),
        evidence: format!(
            "r.m.s. body acc. on classes {} at {V_RANDOM} m/s over {T_RANDOM} s (m/s^2): {}; ratios {}",
            classes.iter().map(|c| c.label).collect::<Vec<_>>().join(", "),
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
    let (bump_h, short_l, long_l, bump_v) = (0.05, 0.1, 10.0, V_ROAD);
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
        CLASS_C.spec,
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
        CLASS_C.spec,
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
