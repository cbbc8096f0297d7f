//! Section 6: the nonlinear quarter and full car against their linearisations.

#[allow(clippy::wildcard_imports)]
use super::*;
use sprung_analysis::PlantFromEvaluated;

/// Which nonlinear elements a run keeps: the linearisation keeps none, each step adds
/// one kind, the last keeps all.
#[derive(Clone, Copy)]
enum Keep {
    Linear,
    Dampers,
    Stops,
    All,
}

impl Keep {
    const LADDER: [Keep; 4] = [Keep::Linear, Keep::Dampers, Keep::Stops, Keep::All];

    fn keeps(self, law: &sprung_derivation::numeric::Law) -> bool {
        use sprung_derivation::numeric::Law;
        let damper = matches!(law, Law::Asymmetric { .. } | Law::Table { .. });
        let stop = matches!(law, Law::Stop { .. });
        match self {
            Keep::Linear => false,
            Keep::Dampers => damper,
            Keep::Stops => damper || stop,
            Keep::All => true,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Keep::Linear => "linearised (tyre glued, stops open, mean damping)",
            Keep::Dampers => "+ asymmetric dampers",
            Keep::Stops => "+ bump and rebound stops",
            Keep::All => "+ tyre lift-off (the nonlinear model)",
        }
    }
}

/// The model with the nonlinear elements that `keep` keeps (the others at their
/// linearisation, which the linear part holds already).
fn plant(st: &Study, keep: Keep) -> R<(Vec<f64>, Lti, sprung_analysis::nonlinear::Plant)> {
    let mut num = st.numeric(&[])?;
    num.nl.retain(|e| keep.keeps(&e.law));
    let lti = sprung_analysis::lti_from_parts(&st.model, &st.d, &num);
    let ev = sprung_derivation::Evaluated {
        model: st.model.clone(),
        derivation: st.d.clone(),
        numeric: num,
    };
    let p = sprung_analysis::nonlinear::Plant::from_evaluated(&ev, &lti)?;
    Ok((ev.numeric.values, lti, p))
}

/// The figures of one nonlinear run.
struct NlRun {
    r: Response,
    s: sprung_analysis::nonlinear::Summary,
}

impl NlRun {
    /// Total time element `name` is active (tyre: in the air; stop: engaged), s.
    fn active(&self, name: &str) -> f64 {
        self.s
            .elements
            .iter()
            .find(|e| e.name == name)
            .map_or(0.0, |e| e.active_s)
    }

    /// Largest `|force|` of element `name`, N (0 when the run does not have it).
    fn peak_force(&self, name: &str) -> f64 {
        self.s
            .elements
            .iter()
            .find(|e| e.name == name)
            .map_or(0.0, |e| snap(e.peak_force))
    }

    /// The smallest sample of a column; a force that rounds to zero in the air (static
    /// load plus deviation, cancelling to the last bits) is 0.
    fn min(&self, col: &str) -> f64 {
        let m = self.r.column(col).map_or(f64::NAN, |c| {
            c.iter().copied().fold(f64::INFINITY, f64::min)
        });
        if m.abs() < 1e-6 {
            0.0
        } else {
            m
        }
    }

    fn max(&self, col: &str) -> f64 {
        self.r.column(col).map_or(f64::NAN, |c| {
            c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        })
    }

    /// Time a sampled column spends below zero, s (the linear model's "lift-off", which
    /// it cannot act on).
    fn below_zero(&self, col: &str) -> f64 {
        let dt = self.r.t.get(1).copied().unwrap_or(0.0) - self.r.t.first().copied().unwrap_or(0.0);
        self.r
            .column(col)
            .map_or(0.0, |c| c.iter().filter(|&&v| v < 0.0).count() as f64 * dt)
    }
}

fn nl_road(
    st: &Study,
    keep: Keep,
    spec: &str,
    speed: f64,
    duration: f64,
    outs: &[&str],
    o: &ReportOptions,
) -> R<NlRun> {
    let (values, lti, p) = plant(st, keep)?;
    let r = road::parse(spec)?;
    let run = road_run(o, speed, duration, Tracks::Identical);
    let oi = idx(&lti, outs)?;
    let res = sprung_analysis::nonlinear::simulate_road(
        &st.model,
        &values,
        &p,
        &r,
        &oi,
        &run,
        sprung_analysis::nonlinear::NlMethod::default(),
    )?;
    Ok(NlRun {
        r: res.response,
        s: res.summary,
    })
}

/// A glued (linear) tyre's "time in the air": how long its contact force is negative.
fn glued(below: f64) -> String {
    if below == 0.0 {
        "glued".into()
    } else {
        format!("glued, F < 0 for {}", ms(below))
    }
}

fn ms(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        sig(1e3 * v)
    }
}

/// Section 6: the nonlinear quarter and full car against their linearisations.
/// Section 6: the nonlinear quarter and full car against their linearisations, one function per subsection.
pub(super) fn beyond(w: &mut Writer, o: &ReportOptions, q: &Study, f: &Study) -> R<()> {
    w.h(2, "6 Beyond the linear model");
    let nq = q.numeric(&[])?;
    let f0 = nq
        .nl
        .iter()
        .find_map(|e| match e.law {
            sprung_derivation::numeric::Law::LiftOff { ft0, .. } => Some(ft0),
            _ => None,
        })
        .unwrap_or(f64::NAN);
    w.p(&format!(
        "Models `{}` and `{}`: the quarter and full car with what a real corner has: \
         asymmetric dampers ({}, {}; the linearisation takes the mean), a bump stop after \
         {} of compression ({}) and a rebound stop after {} of extension ({}), and tyres \
         that leave the road when the contact force would become negative. The static \
         tyre load comes from the linear model's equilibrium under gravity ({} N on the \
         quarter car). Each case runs four times: the linearisation (what sections 1-4 \
         compute: tyre glued to the road, stops open, mean damping), then with the \
         asymmetric dampers, then with the stops, then with lift-off too. Simulations: \
         adaptive Dormand-Prince 5(4) with every contact, stop and damper-branch change \
         located (rtol {:e}), the road evaluated at every stage, samples every {} s.",
        q.model.name,
        f.model.name,
        q.quote("c_comp")?,
        q.quote("c_reb")?,
        q.quote("gap_bump")?,
        q.quote("k_bump")?,
        q.quote("gap_reb")?,
        q.quote("k_rebstop")?,
        sig(f0),
        sprung_analysis::nonlinear::DEFAULT_RTOL,
        o.dt
    ));
    quarter_steps(w, o, q)?;
    full_roads(w, o, f)?;
    Ok(())
}

/// 6.1 Quarter car: a step up and a drop.
fn quarter_steps(w: &mut Writer, o: &ReportOptions, q: &Study) -> R<()> {
    // 6.1 The quarter car on a step up and a drop.
    w.h(3, "6.1 Quarter car: a step up and a drop");
    let outs = [
        "body_acc",
        "travel",
        "tyre_load",
        "bump_force",
        "rebound_force",
    ];
    let mut rows = Vec::new();
    let mut drop_runs = Vec::new();
    let mut figures = Vec::new();
    for (case, h) in [("step up", STEP), ("drop", -STEP)] {
        let spec = format!("step:{h}");
        for keep in Keep::LADDER {
            let r = nl_road(q, keep, &spec, V_ROAD, 1.5, &outs, o)?;
            let air = match keep {
                Keep::All => ms(r.active("tyre")),
                _ => glued(r.below_zero("tyre_load")),
            };
            rows.push(vec![
                format!("{STEP} m {case}"),
                keep.label().to_string(),
                sig(peak(&r.r, "body_acc")),
                format!(
                    "{} / {}",
                    sig(1e3 * r.min("travel")),
                    sig(1e3 * r.max("travel"))
                ),
                sig(r.min("tyre_load")),
                air,
                sig(r.peak_force("bump")),
                sig(r.peak_force("rebound")),
            ]);
            if h < 0.0 && matches!(keep, Keep::Linear | Keep::All) {
                drop_runs.push(r);
            }
        }
    }
    w.table(
        "nl_qcm_steps",
        "Nonlinear quarter car: the linear answer and what each nonlinearity changes (travel: extension positive; time in the air from the located lift-off and landing; a glued tyre cannot leave the road, and its contact force may go negative)",
        &md_table(
            &[
                "case",
                "model",
                "peak body acc. (m/s^2)",
                "travel min / max (mm)",
                "min contact force (N)",
                "time in the air (ms)",
                "peak bump-stop force (N)",
                "peak rebound-stop force (N)",
            ],
            &rows,
        ),
        true,
    )?;
    if let [lin, nl] = drop_runs.as_slice() {
        let mut both = lin.r.clone();
        both.names = lin
            .r
            .names
            .iter()
            .map(|n| format!("{n} (linear)"))
            .collect();
        for (n, y) in nl.r.names.iter().zip(&nl.r.y) {
            both.names.push(format!("{n} (nonlinear)"));
            both.y.push(y.clone());
            both.units.push(String::new());
        }
        figures.push(chart_of(
            &format!("{}: {STEP} m drop, contact force", q.model.name),
            "contact force (N)",
            &both,
            &["tyre_load (linear)", "tyre_load (nonlinear)"],
        ));
        figures.push(chart_of(
            &format!("{}: {STEP} m drop, body acceleration", q.model.name),
            "body acceleration (m/s^2)",
            &both,
            &["body_acc (linear)", "body_acc (nonlinear)"],
        ));
        let peak_lin = peak(&lin.r, "body_acc");
        let peak_nl = peak(&nl.r, "body_acc");
        w.figure(
            "nl_qcm_drop",
            &format!("Nonlinear quarter car, {STEP} m drop: contact force and body acceleration, linearised and nonlinear"),
            &figures,
        )?;
        w.p(&format!(
            "On the drop the linearised tyre pulls the wheel down with a contact force as low as {} N, which no tyre can: the nonlinear wheel leaves the road for {} ms, its rebound stop takes up to {} N, and the peak body acceleration is {} m/s^2 against the linear {} m/s^2 ({:+.0} %). The linear answer is wrong wherever the contact force it computes is negative, and by the stops' force wherever the travel it computes passes a gap.",
            sig(lin.min("tyre_load")),
            ms(nl.active("tyre")),
            sig(nl.peak_force("rebound")),
            sig(peak_nl),
            sig(peak_lin),
            100.0 * (peak_nl - peak_lin) / peak_lin
        ));
    }
    Ok(())
}

/// 6.2 Full car: a bump and a pothole at speed.
fn full_roads(w: &mut Writer, o: &ReportOptions, f: &Study) -> R<()> {
    // 6.2 The full car over a bump and a pothole.
    w.h(3, "6.2 Full car: a bump and a pothole at speed");
    let corners = ["fl", "fr", "rl", "rr"];
    let mut outs: Vec<String> = vec!["body_acc".into(), "roll_acc".into(), "pitch_acc".into()];
    outs.extend(corners.iter().map(|c| format!("tyre_load_{c}")));
    let outs_ref: Vec<&str> = outs.iter().map(String::as_str).collect();
    // A half-sine bump and a pothole of the same height (depth) and length, at speed.
    let (h, len, speed) = (0.08, 0.5, 20.0);
    let (h_s, l_s) = (num(h), num(len));
    let cases = [
        (
            format!("half-sine bump {h_s} m x {l_s} m, both tracks"),
            format!("halfsine:h={h_s},l={l_s}"),
        ),
        (
            "the same bump, left track only".to_string(),
            format!("halfsine:h={h_s},l={l_s},track=left"),
        ),
        (
            format!("pothole {h_s} m deep x {l_s} m, both tracks"),
            format!("pothole:d={h_s},l={l_s}"),
        ),
    ];
    let mut rows = Vec::new();
    let mut pothole = Vec::new();
    for (case, spec) in &cases {
        for keep in [Keep::Linear, Keep::All] {
            let r = nl_road(f, keep, spec, speed, 1.5, &outs_ref, o)?;
            let air: Vec<String> = corners
                .iter()
                .map(|c| match keep {
                    Keep::All => ms(r.active(&format!("tyre_{c}"))),
                    _ => format!("({})", ms(r.below_zero(&format!("tyre_load_{c}")))),
                })
                .collect();
            let stop = corners
                .iter()
                .map(|c| r.peak_force(&format!("bump_{c}")))
                .fold(0.0, f64::max);
            rows.push(vec![
                case.to_string(),
                keep.label().to_string(),
                sig(peak(&r.r, "body_acc")),
                sig(peak(&r.r, "roll_acc")),
                sig(peak(&r.r, "pitch_acc")),
                air.join(" / "),
                sig(stop),
            ]);
            if spec.starts_with("pothole") {
                pothole.push(r);
            }
        }
    }
    w.table(
        "nl_fcm_roads",
        &format!("Nonlinear full car at {} m/s: linearised against nonlinear (time in the air per wheel FL / FR / RL / RR; for the glued linear tyres, in parentheses, how long their contact force is negative)", num(speed)),
        &md_table(
            &[
                "road",
                "model",
                "peak body acc. (m/s^2)",
                "peak roll acc. (rad/s^2)",
                "peak pitch acc. (rad/s^2)",
                "time in the air (ms)",
                "peak bump-stop force (N)",
            ],
            &rows,
        ),
        true,
    )?;
    if let [.., lin, nl] = pothole.as_slice() {
        w.p(&format!(
            "In the pothole the linear wheels follow the road down and their contact force stays negative for up to {} ms; the real wheels leave the road at its edge and are in the air for {} ms, while the pothole passes under them in {} ms: they jump it, and the body feels {} m/s^2 instead of {} m/s^2.",
            ms(corners.iter().map(|c| lin.below_zero(&format!("tyre_load_{c}"))).fold(0.0, f64::max)),
            ms(corners.iter().map(|c| nl.active(&format!("tyre_{c}"))).fold(0.0, f64::max)),
            ms(len / speed),
            sig(peak(&nl.r, "body_acc")),
            sig(peak(&lin.r, "body_acc")),
        ));
    }
    w.p(
        "A tyre is a point contact here, as in sections 1-4: the bump is felt at one point \
         of the tread, not filtered over the contact patch, so short obstacles are sharper \
         than a real tyre feels them.",
    );
    Ok(())
}
