//! Step metrics of a nonlinear model, from its simulation.
//!
//! A nonlinear response has no closed form to refine, so the metrics of
//! [`crate::stepinfo`] (MATLAB's definitions) are read off a simulation by the accurate
//! method of [`crate::nonlinear`] (adaptive Dormand-Prince with every contact, stop and
//! damper-branch change located), sampled finely enough that crossings interpolated
//! between samples are accurate to a small fraction of a millisecond
//! ([`crate::stepinfo::from_samples`]). The horizon starts from the linearisation's
//! settling time and doubles until the response has settled, as the exact method does.

use crate::lti::Lti;
use crate::nonlinear::{self, NlError, NlMethod, Plant};
use crate::stepinfo::{self, StepError, StepInfo, StepOptions};

/// Samples over the horizon.
pub const SAMPLES: usize = 20_000;

/// Why the metrics cannot be computed.
#[derive(Debug, thiserror::Error)]
pub enum NlStepError {
    /// From the options, the state space or the linearisation.
    #[error(transparent)]
    Step(#[from] StepError),
    /// From the simulation.
    #[error(transparent)]
    Sim(#[from] NlError),
}

/// Step metrics of output `output` of `plant` for a step of `o.amplitude` on input
/// `input` at `t = 0` from rest (indices into `lti.outputs` / `lti.inputs`, the state
/// space the plant was built on).
///
/// # Errors
/// What [`stepinfo::stepinfo`] refuses (bad options, a road-velocity input, an unstable
/// or undamped linearisation), a failed simulation, a response that does not settle.
pub fn step_metrics(
    plant: &Plant,
    lti: &Lti,
    input: usize,
    output: usize,
    o: &StepOptions,
) -> Result<StepInfo, NlStepError> {
    // The linearisation's metrics check the options and give the first horizon.
    let lin = stepinfo::stepinfo(lti, input, output, o)?;
    let first = lin
        .settling_time
        .or(lin.settling_time_peak_error)
        .unwrap_or(lin.horizon)
        .max(0.2);
    // The step's place among the inputs a signal function writes.
    let source = (0..input).filter(|&j| lti.velocity_of[j].is_none()).count();
    let amp = o.amplitude;
    let u = move |t: f64, val: &mut [f64], rate: &mut [f64]| {
        val.iter_mut().for_each(|v| *v = 0.0);
        rate.iter_mut().for_each(|v| *v = 0.0);
        if t >= 0.0 {
            if let Some(v) = val.get_mut(source) {
                *v = amp;
            }
        }
    };
    let mut horizon = 3.0 * first;
    for attempt in 0..5 {
        let dt = horizon / SAMPLES as f64;
        let run = nonlinear::simulate_with(
            plant,
            &u,
            &[],
            &[output],
            dt,
            horizon,
            NlMethod::default(),
            false,
        )?;
        let r = &run.response;
        let y = r.y.first().map(Vec::as_slice).unwrap_or(&[]);
        if !stepinfo::tail_settled(y, 0.1, o.settling_threshold) && attempt < 4 {
            horizon *= 2.0;
            continue;
        }
        if !stepinfo::tail_settled(y, 0.1, o.settling_threshold) {
            return Err(StepError::NoSettling {
                output: lti.outputs[output].clone(),
                horizon,
            }
            .into());
        }
        // The final value: the linearisation's when the response settles to it (the
        // final state is then in the linear regime: stops open, tyres on the road),
        // else the last sample.
        let last = y.last().copied().unwrap_or(0.0);
        let span = lin.steady_state.abs().max(1e-9 * lin.peak);
        let yfinal = if (last - lin.steady_state).abs() <= 0.25 * o.settling_threshold * span {
            lin.steady_state
        } else {
            last
        };
        let mut info = stepinfo::from_samples(&r.t, y, yfinal, o)?;
        info.notes.push((
            "method".into(),
            format!(
                "from the nonlinear simulation (adaptive Dormand-Prince, events located), sampled every {dt:.3e} s over {horizon:.3} s; the linearisation's peak is {} at {} s",
                stepinfo::fmt_g(lin.peak),
                stepinfo::fmt_g(lin.peak_time)
            ),
        ));
        return Ok(info);
    }
    unreachable!("the last attempt returns")
}
