//! ISO 2631-1 comfort of a model with nonlinear elements, from its simulation: the
//! nonlinear plant driven over one realisation of the random road ([`nonlinear`],
//! adaptive Dormand–Prince with every lift-off and stop engagement located), the chosen
//! acceleration output weighted in the time domain ([`Weighting::filter`], the filter of
//! the linear path's time figures), and from the weighted signal after the first
//! [`WARM_UP`] s `a_w`, VDV, MTVV, peak and crest factor ([`time_figures`]). Beside them,
//! from the located events over the whole run: each tyre's time in the air, its lift-offs
//! and its peak and least contact force; each stop's engagements, time engaged and peak
//! force.
//!
//! The spectral figures (`a_w` from the PSD, the comfort of roll and pitch) are those of
//! the linearisation ([`crate::comfort::comfort`], `sprung comfort --linearised`), which
//! holds while the tyres stay on the road and the stops open; here nothing is linearised.

use crate::comfort::{
    comfort_labels, default_output, time_figures, ComfortOptions, TimeFigures, Weighting, MTVV_TAU,
    WARM_UP,
};
use crate::frf::FreqError;
use crate::nonlinear::{self, NlMethod, Plant};
use crate::road::{RoadSpec, Tracks};
use crate::sim::{output_indices, Grid, Method, RoadRun};
use crate::vehicle::Vehicle;
use sprung_exact::fmt::num;

/// One tyre that can lift off, over the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TyreRun {
    /// The tyre element.
    pub element: String,
    /// Time in the air, s.
    pub airborne_s: f64,
    /// How many times it left the road.
    pub lift_offs: usize,
    /// Largest contact force (static load included), N.
    pub peak_load_n: f64,
    /// Smallest contact force, N (0 when it left the road).
    pub min_load_n: f64,
}

/// One stop, over the run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StopRun {
    /// The stop element.
    pub element: String,
    /// `bump_stop` or `rebound_stop`.
    pub kind: &'static str,
    /// How many times it engaged.
    pub engagements: usize,
    /// Time engaged, s.
    pub engaged_s: f64,
    /// Largest force, N.
    pub peak_force_n: f64,
}

/// The comfort of a nonlinear model from its simulation (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct NlComfort {
    /// Model name.
    pub model: String,
    /// Road spec.
    pub road: String,
    /// Speed, m/s.
    pub speed: f64,
    /// The weighted output.
    pub output: String,
    /// The weighting.
    pub weighting: Weighting,
    /// Track relation.
    pub tracks: Tracks,
    /// Unweighted r.m.s. of the output after the warm-up, m/s^2.
    pub a_rms: f64,
    /// The weighted figures after the warm-up.
    pub time: TimeFigures,
    /// The tyres that can lift off.
    pub tyres: Vec<TyreRun>,
    /// The stops.
    pub stops: Vec<StopRun>,
    /// Accepted steps and located events of the integrator.
    pub steps: (usize, usize),
}

/// Simulates `plant` (the nonlinear plant of `car`) over one realisation of `spec` and
/// evaluates its comfort (module docs); `opt.time` gives the duration, the step of the
/// samples and the seed, and is required.
///
/// # Errors
/// No `opt.time`, a duration within the warm-up and one MTVV window, an unknown output,
/// and the simulation's errors.
pub fn comfort_nonlinear(
    car: &Vehicle,
    plant: &Plant,
    spec: &RoadSpec,
    opt: &ComfortOptions,
    method: NlMethod,
) -> Result<NlComfort, FreqError> {
    let Some(t) = &opt.time else {
        return Err(FreqError::new(
            "the comfort of a nonlinear model comes from its simulation; expected a duration (or the spectral figures of its linearisation)",
        ));
    };
    if !(t.duration > WARM_UP + MTVV_TAU && t.duration.is_finite()) {
        return Err(FreqError::new(format!(
            "--duration {}: expected more than {} s ({} s warm-up and one MTVV window)",
            num(t.duration),
            num(WARM_UP + MTVV_TAU),
            num(WARM_UP)
        )));
    }
    let output = match &opt.output {
        Some(o) => o.clone(),
        None => default_output(car)?,
    };
    let idx = output_indices(&car.lti, std::slice::from_ref(&output))
        .map_err(|e| FreqError::new(e.to_string()))?;
    let run = RoadRun {
        grid: Grid {
            dt: t.dt,
            duration: t.duration,
            method: Method::Rk4,
        },
        speed: opt.speed,
        seed: t.seed,
        tracks: opt.tracks,
    };
    let nr = nonlinear::simulate_road(&car.placement(), plant, spec, &idx, &run, method)
        .map_err(|e| FreqError::new(e.to_string()))?;
    let y = &nr.response.y[0];
    let k0 = ((WARM_UP / t.dt).round() as usize).min(y.len());
    let tail = &y[k0..];
    let a_rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len().max(1) as f64).sqrt();
    let weighted = opt.weighting.filter(y, t.dt)?;
    let time = time_figures(&weighted[k0..], t.dt);
    let mut tyres = Vec::new();
    let mut stops = Vec::new();
    for e in &nr.summary.elements {
        match e.kind {
            "tyre" => {
                let (lo, hi) = e.contact_force.unwrap_or((f64::NAN, f64::NAN));
                tyres.push(TyreRun {
                    element: e.name.clone(),
                    airborne_s: e.active_s,
                    lift_offs: e.intervals.len(),
                    peak_load_n: hi,
                    min_load_n: lo,
                });
            }
            "bump_stop" | "rebound_stop" => stops.push(StopRun {
                element: e.name.clone(),
                kind: e.kind,
                engagements: e.intervals.len(),
                engaged_s: e.active_s,
                peak_force_n: e.peak_force,
            }),
            _ => {}
        }
    }
    Ok(NlComfort {
        model: car.name.clone(),
        road: spec.text.clone(),
        speed: opt.speed,
        output,
        weighting: opt.weighting,
        tracks: opt.tracks,
        a_rms,
        time,
        tyres,
        stops,
        steps: (nr.summary.accepted_steps, nr.summary.events),
    })
}

/// The JSON of a comfort run's figures.
#[derive(serde::Serialize)]
struct TimeView<'a> {
    a_w: f64,
    vdv: f64,
    mtvv: f64,
    peak: f64,
    crest_factor: Option<f64>,
    warm_up_s: f64,
    evaluated_s: f64,
    comfort: Vec<&'a str>,
}

impl NlComfort {
    /// The JSON (keys in docs/json.md, `comfort` of a nonlinear model).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "model": self.model,
            "method": "nonlinear simulation",
            "road": self.road,
            "speed_mps": self.speed,
            "tracks": crate::comfort::tracks_name(self.tracks),
            "output": self.output,
            "weighting": self.weighting.name(),
            "a_rms": self.a_rms,
            "time": TimeView {
                a_w: self.time.a_w,
                vdv: self.time.vdv,
                mtvv: self.time.mtvv,
                peak: self.time.peak,
                crest_factor: self.time.crest_factor,
                warm_up_s: WARM_UP,
                evaluated_s: self.time.duration,
                comfort: comfort_labels(self.time.a_w),
            },
            "tyres": self.tyres,
            "stops": self.stops,
            "steps": { "accepted": self.steps.0, "events": self.steps.1 },
        })
    }

    /// A readable summary.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "{} on {} at {} m/s, simulated (nonlinear), {} weighting of {}\n",
            self.model,
            self.road,
            num(self.speed),
            self.weighting.name(),
            self.output
        );
        let t = &self.time;
        s.push_str(&format!(
            "  a_w {} m/s^2 ({}), VDV {} m/s^1.75, MTVV {} m/s^2, peak {} m/s^2, a_rms {} m/s^2 over {} s after {} s warm-up\n",
            num(t.a_w),
            comfort_labels(t.a_w).join(", "),
            num(t.vdv),
            num(t.mtvv),
            num(t.peak),
            num(self.a_rms),
            num(t.duration),
            num(WARM_UP)
        ));
        for ty in &self.tyres {
            s.push_str(&format!(
                "  tyre {}: {} s in the air ({} lift-offs), contact force {} to {} N\n",
                ty.element,
                num(ty.airborne_s),
                ty.lift_offs,
                num(ty.min_load_n),
                num(ty.peak_load_n)
            ));
        }
        for st in &self.stops {
            s.push_str(&format!(
                "  {} {}: engaged {} times, {} s, peak force {} N\n",
                st.kind.replace('_', " "),
                st.element,
                st.engagements,
                num(st.engaged_s),
                num(st.peak_force_n)
            ));
        }
        s
    }
}
