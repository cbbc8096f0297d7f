//! Section 4: the full car, and its inputs against the bicycle's and the half car's.

#[allow(clippy::wildcard_imports)]
use super::*;

/// The full car's wheel coordinates, front left, front right, rear left, rear right.
const WHEELS: [&str; 4] = ["x1", "x2", "x3", "x4"];

/// The inputs of the bicycle and half car that stand for a part of the full car: each
/// `(model, parameter, the full car's parameter, the share of it)` (the bicycle and the
/// half car describe their masses and inertias as halves of the body's; their wheels,
/// springs and dampers as the full car's front ones, the bicycle's rear ones as the
/// rear's). The half car is taken as the front half, which has the anti-roll bar.
const COUNTERPARTS: [(&str, &str, &str, f64); 21] = [
    ("bcm", "m", "m", 0.5),
    ("bcm", "Iy", "Iy", 0.5),
    ("bcm", "m1", "mf", 1.0),
    ("bcm", "m2", "mr", 1.0),
    ("bcm", "k1", "kf", 1.0),
    ("bcm", "k2", "kr", 1.0),
    ("bcm", "c1", "cf", 1.0),
    ("bcm", "c2", "cr", 1.0),
    ("bcm", "kt1", "ktf", 1.0),
    ("bcm", "kt2", "ktr", 1.0),
    ("bcm", "a1", "a1", 1.0),
    ("bcm", "a2", "a2", 1.0),
    ("hcm", "m", "m", 0.5),
    ("hcm", "Ix", "Ix", 0.5),
    ("hcm", "m1", "mf", 1.0),
    ("hcm", "k", "kf", 1.0),
    ("hcm", "c", "cf", 1.0),
    ("hcm", "kt", "ktf", 1.0),
    ("hcm", "kR", "kR", 1.0),
    ("hcm", "b1", "b1", 1.0),
    ("hcm", "w", "w", 1.0),
];

/// Section 4.4: the bicycle's and the half car's inputs against the full car's.
pub(super) fn inputs_across(w: &mut Writer, fcm: &Study, parts: &[&Study]) -> R<()> {
    w.h(3, "4.4 The models' inputs against the full car's");
    let mut rows = Vec::new();
    let mut off = Vec::new();
    for (model, name, of, share) in COUNTERPARTS {
        let Some(st) = parts.iter().find(|s| s.model.name == model) else {
            continue;
        };
        let v = st.param(name)?;
        let full = fcm.param(of)?;
        let expected = share * full;
        let agrees = (v - expected).abs() <= 1e-9 * expected.abs().max(v.abs());
        let unit = st.unit(name);
        let from = if share == 1.0 {
            format!("{of} = {}", num(full))
        } else {
            format!("{} × {of} = {}", num(share), num(expected))
        };
        rows.push(vec![
            format!("`{model}`"),
            format!("`{name}`"),
            format!("{} {unit}", num(v)).trim_end().to_string(),
            from,
            if agrees { "yes" } else { "**no**" }.to_string(),
        ]);
        if !agrees {
            let doc = st
                .model
                .param_index(name)
                .map(|i| st.model.params[i].doc.trim_end_matches('.').to_lowercase())
                .unwrap_or_default();
            let should = if share == 1.0 {
                format!("the full car's {}", fcm.quote(of)?)
            } else {
                format!(
                    "{} × the full car's {} is {} {unit}",
                    num(share),
                    fcm.quote(of)?,
                    num(expected)
                )
            };
            off.push(format!(
                "`{model}`'s {} ({doc}), but {should}",
                st.quote(name)?
            ));
        }
    }
    w.p(&format!(
        "The bicycle and the roll half car stand for parts of the full car (the half car \
         for its front half, which has the anti-roll bar); their parameters are read from \
         their own files. Against the full car `{}`:",
        fcm.model.name
    ));
    w.table(
        "inputs_across",
        "Inputs of the bicycle and half car against the full car's",
        &md_table(
            &["model", "parameter", "value", "from the full car", "agrees"],
            &rows,
        )
        .replacen(
            "|:---|---:|---:|---:|---:|",
            "|:---|:---|---:|---:|:---|",
            1,
        ),
        true,
    )?;
    if off.is_empty() {
        w.p("The inputs agree: the smaller models are parts of the full car.");
    } else {
        w.p(&format!(
            "The models disagree on {} input{}: {}. Their sections compute what their own \
             files say; comparisons of their numbers with the full car's carry these \
             differences.",
            off.len(),
            if off.len() == 1 { "" } else { "s" },
            off.join("; ")
        ));
    }
    Ok(())
}

/// Section 4 (4.1-4.3): the model and its modes, then one function per subsection.
pub(super) fn full(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    claims: &mut Vec<Claim>,
) -> R<()> {
    w.h(2, "4 Full car");
    w.p(
        "Model `fcm` (thesis section 3.3, front anti-roll bar with the better model): body \
         heave `x`, roll `phi`, pitch `theta`; wheels `x1` front-left, `x2` front-right, \
         `x3` rear-left, `x4` rear-right on roads `y1..y4`. Parameters:",
    );
    w.p(&st.defaults_table());
    w.table("fcm_modes", "Full car: modes", &st.modes_table()?, true)?;
    let left_roll = steps(w, o, st)?;
    roads(w, o, st)?;
    speeds(w, o, st, left_roll, claims)
}

/// 4.1 Symmetric and one-sided steps; returns the peak roll after the step under the
/// left side, rad.
fn steps(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<f64> {
    let (_, l) = st.at(&[])?;
    let body = ["x", "phi", "theta"];
    let wheels = WHEELS;
    let all: Vec<&str> = body.iter().chain(&wheels).copied().collect();
    w.h(3, "4.1 Symmetric and one-sided steps");
    let sym = step_resp(&l, &["y1", "y2", "y3", "y4"], STEP, &all, 3.0, o.dt)?;
    let left = step_resp(&l, &["y1", "y3"], STEP, &all, 3.0, o.dt)?;
    let fl = step_resp(&l, &["y1"], STEP, &all, 3.0, o.dt)?;
    w.figure(
        "fcm_steps",
        &format!("Full car: {STEP} m step under all four wheels, under the left side, and under the front-left wheel"),
        &[
            chart_of("fcm: all four wheels, heave and pitch", "x (m), theta (rad)", &sym, &["x", "theta"]),
            chart_of("fcm: left side, body", "x (m), phi, theta (rad)", &left, &body),
            chart_of("fcm: left side, wheels", "wheels (m)", &left, &wheels),
            chart_of("fcm: front-left wheel, body", "x (m), phi, theta (rad)", &fl, &body),
        ],
    )?;
    let t = step_table(
        &l,
        &[
            ("all four", &["y1", "y2", "y3", "y4"]),
            ("left side", &["y1", "y3"]),
            ("front-left", &["y1"]),
        ],
        &all,
        &STEP_METRICS,
    )?;
    w.table(
        "fcm_step",
        &format!(
            "Full car: step metrics ({STEP} m) of body heave, roll, pitch and every wheel ({})",
            dashes()
        ),
        &t,
        true,
    )?;
    Ok(peak(&left, "phi"))
}

/// 4.2 Pulses, bumps and random roads.
fn roads(w: &mut Writer, o: &ReportOptions, st: &Study) -> R<()> {
    let body = ["x", "phi", "theta"];
    w.h(3, "4.2 Pulses, bumps and random roads");
    let cases = [
        RoadCase {
            label: "pulse (cleat 0.05 m x 0.5 m), both sides",
            spec: "cleat:h=0.05,l=0.5,x0=1",
            speed: V_ROAD,
            duration: 4.0,
            tracks: Tracks::Identical,
        },
        RoadCase {
            label: "pulse under the left side only",
            spec: "cleat:h=0.05,l=0.5,x0=1,track=left",
            speed: V_ROAD,
            duration: 4.0,
            tracks: Tracks::Identical,
        },
        RoadCase {
            label: "IRC speed breaker",
            spec: "irc:x0=1",
            speed: V_IRC,
            duration: 4.0,
            tracks: Tracks::Identical,
        },
        RoadCase {
            label: "ISO 8608 class C, coherent tracks",
            spec: "iso8608:C",
            speed: V_RANDOM,
            duration: T_RANDOM,
            tracks: Tracks::Coherent,
        },
        RoadCase {
            label: "ISO 8608 class C, independent tracks",
            spec: "iso8608:C",
            speed: V_RANDOM,
            duration: T_RANDOM,
            tracks: Tracks::Independent,
        },
    ];
    let cols = [
        ("peak x (m)", Fig::Peak("x")),
        ("peak phi (rad)", Fig::Peak("phi")),
        ("peak theta (rad)", Fig::Peak("theta")),
        ("r.m.s. body acc. (m/s^2)", Fig::Rms("body_acc")),
        ("r.m.s. roll acc. (rad/s^2)", Fig::Rms("roll_acc")),
        ("r.m.s. pitch acc. (rad/s^2)", Fig::Rms("pitch_acc")),
        ("peak x1 / x2 / x3 / x4 (m)", Fig::Peaks(&WHEELS)),
    ];
    let runs = run_cases(st, &cases, &cols, &[], o)?;
    let t = cases_table(&cases, &runs, &cols, false);
    let charts: Vec<Chart> = cases
        .iter()
        .zip(&runs)
        .map(|(c, (r, _))| {
            chart_of(
                &format!("fcm: {}", c.label),
                "x (m), phi, theta (rad)",
                r,
                &body,
            )
        })
        .collect();
    w.table("fcm_roads", "Full car: road inputs", &t, true)?;
    w.figure(
        "fcm_roads",
        "Full car: heave, roll and pitch over the road inputs",
        &charts,
    )?;
    Ok(())
}

/// 4.3 A single bump at several speeds, and the claim that a symmetric input does not
/// roll (against the peak roll `left_roll` of the step under the left side).
fn speeds(
    w: &mut Writer,
    o: &ReportOptions,
    st: &Study,
    left_roll: f64,
    claims: &mut Vec<Claim>,
) -> R<()> {
    let wb = st.wheelbase();
    let (_, l) = st.at(&[])?;
    w.h(3, "4.3 A single bump at several speeds");
    let cases = bump_speeds(wb)?;
    let cols = [
        ("peak x (m)", Fig::Peak("x")),
        ("peak theta (rad)", Fig::Peak("theta")),
        ("peak body acc. (m/s^2)", Fig::Peak("body_acc")),
        ("peak pitch acc. (rad/s^2)", Fig::Peak("pitch_acc")),
        ("peak x1 / x2 / x3 / x4 (m)", Fig::Peaks(&WHEELS)),
    ];
    let runs = run_cases(st, &cases, &cols, &[], o)?;
    let kmh: Vec<String> = BUMP_KMH.iter().map(|k| num(*k)).collect();
    let mut ch = Chart::new("fcm: pitch over the IRC breaker", "t (s)", "theta (rad)");
    for (k, (r, _)) in kmh.iter().zip(&runs) {
        ch = ch.line(&format!("{k} km/h"), &r.t, col(r, "theta"));
    }
    w.table(
        "fcm_speeds",
        "Full car: the IRC breaker at several speeds",
        &labelled_table("speed (km/h)", &kmh, &runs, &cols),
        true,
    )?;
    w.figure(
        "fcm_speeds",
        &format!(
            "Full car: pitch over the IRC breaker at {} km/h",
            params(&BUMP_KMH)
        ),
        &[ch],
    )?;
    // Rigid-body and geometry check: a symmetric step must not roll.
    let s_roll = info(&l, &["y1", "y2", "y3", "y4"], STEP, "phi")?;
    let s_heave = info(&l, &["y1", "y2", "y3", "y4"], STEP, "x")?;
    claims.push(
        ClaimSpec {
        claim: "A symmetric road input excites heave and pitch but no roll; a one-sided one excites roll".into(),
        source: "thesis §3.3, §4.1".into(),
        evidence: format!(
            "step under all four wheels: peak heave {} m, peak roll {} rad; under the left side: peak roll {} rad",
            sig(s_heave.peak),
            sig(s_roll.peak),
            sig(left_roll)
        ),
        required: vec![Check::less(s_roll.peak, 1e-9), Check::less(1e-3, left_roll)],
        supporting: vec![],
        if_none: Verdict::Contradicted,
    }
    .decided(),
    );
    Ok(())
}
