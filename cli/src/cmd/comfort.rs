//! `sprung comfort`: ISO 2631-1 ride comfort, suspension working space and dynamic tyre
//! load on a random road.
//!
//! A model with nonlinear elements is simulated on one realisation of the road and its
//! acceleration weighted in the time domain ([`sprung_analysis::nlcomfort`]: a_w, VDV, MTVV,
//! each tyre's time in the air and peak load, each stop's engagements); `--linearised`
//! keeps the spectral method of its linearisation, and says so.

use sprung_analysis::present::*;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};
use std::path::PathBuf;

use clap::ValueEnum;
use sprung_analysis::comfort::{self, ComfortOptions, TimeOptions, Weighting};
use sprung_analysis::road::{self, Tracks};

use crate::common::{evaluate, Ctx, Failure, ModelArgs};

/// Output formats of `comfort`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// A readable summary.
    Text,
    /// JSON; undefined figures are `null` with a note (keys in docs/json.md).
    Json,
}

/// Arguments of `comfort`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Random road, `iso8608:A..H[,nmin=..,nmax=..,nc=..]` (its keys: `sprung road --help`).
    #[arg(long)]
    pub road: String,
    /// Vehicle speed, m/s.
    #[arg(long, default_value_t = 20.0)]
    pub speed: f64,
    /// Acceleration output to weight (default `body_acc`, else the first `accel` output);
    /// the roll and pitch of its body are weighted with We for the total value a_v.
    #[arg(long)]
    pub output: Option<String>,
    /// ISO 2631-1 weighting: `wk` (vertical) or `wd` (horizontal).
    #[arg(long, default_value = "wk")]
    pub weighting: String,
    /// Left/right tracks: identical, independent or coherent (default `coherent` for a
    /// model with left and right tracks, whose roll `identical` would leave unexcited and
    /// a_v understated; `identical` for a single-track model).
    #[arg(long)]
    pub tracks: Option<String>,
    /// Simulated duration for VDV, MTVV, crest factor and peaks, s.
    #[arg(long, default_value_t = 30.0)]
    pub duration: f64,
    /// Time step of the simulation, s.
    #[arg(long, default_value_t = 0.002)]
    pub dt: f64,
    /// Seed of the random road of the simulation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Spectral figures only: no time simulation (no VDV, MTVV, crest factor, peaks).
    #[arg(long)]
    pub no_time: bool,
    /// Draw the acceleration PSD with the weighting into this file (`.svg` or `.png`; an
    /// existing file only with --force).
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    pub plot: Option<PathBuf>,
    /// Overwrite an existing `--plot` file (a link, a folder or a special file such as a
    /// FIFO there is refused even so).
    #[arg(long)]
    pub force: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// For a model with nonlinear elements: the spectral method on its linearisation at
    /// static equilibrium (tyres in contact, stops open) instead of the simulation of the
    /// nonlinear model (the default for it: a_w, VDV, MTVV from the simulated acceleration,
    /// time in the air, peak tyre load, stop engagements).
    #[arg(long)]
    pub linearised: bool,
}

/// Runs `comfort`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    super::check_plot(a.plot.as_deref(), a.force)?;
    let spec = road::parse(&a.road).map_err(|e| Failure::input(e.to_string()))?;
    let weighting = Weighting::parse(&a.weighting).map_err(|e| Failure::usage(e.message))?;
    let tracks = match &a.tracks {
        Some(t) => Some(Tracks::parse(t).map_err(|e| Failure::usage(e.to_string()))?),
        None => None,
    };
    if !(a.speed > 0.0 && a.speed.is_finite()) {
        return Err(Failure::usage(format!(
            "--speed {}: expected a positive speed (m/s)",
            a.speed
        )));
    }
    let ev = evaluate(&a.model.model, &a.model.set, ctx)?;
    crate::common::warn_road_placement(&ev.model, ctx);
    let nonlinear = ev.numeric.is_nonlinear() && !a.linearised;
    if nonlinear && a.no_time {
        return Err(Failure::usage(
            "--no-time: the comfort of a nonlinear model comes from its simulation; expected --linearised with it (the spectral figures of the linearisation)",
        ));
    }
    if nonlinear && a.plot.is_some() {
        return Err(Failure::usage(
            "--plot draws the acceleration PSD of the spectral method; expected --linearised with it for a model with nonlinear elements",
        ));
    }
    if nonlinear {
        ctx.warn(&format!(
            "note: {}: comfort simulates the nonlinear model on one realisation of the road (seed {}) and weights its acceleration in the time domain; --linearised gives the spectral figures of its linearisation\n",
            ev.model.file, a.seed
        ));
    } else {
        crate::common::note_linearised(
            &ev.model,
            "comfort (a spectral analysis, --linearised)",
            ctx,
        );
    }
    let car = Vehicle::from_evaluated(&ev);
    let tracks = tracks.unwrap_or_else(|| road::default_tracks(&car.placement()));
    let opt = ComfortOptions {
        speed: a.speed,
        output: a.output.clone(),
        weighting,
        tracks,
        time: (!a.no_time).then_some(TimeOptions {
            duration: a.duration,
            dt: a.dt,
            seed: a.seed,
        }),
    };
    if nonlinear {
        let plant = <sprung_analysis::nonlinear::Plant as sprung_analysis::PlantFromEvaluated>::from_evaluated(
            &ev, &car.lti,
        )
        .map_err(|e| Failure::input(crate::common::in_file(&ev.model.file, &e.to_string())))?;
        let c = sprung_analysis::nlcomfort::comfort_nonlinear(
            &car,
            &plant,
            &spec,
            &opt,
            sprung_analysis::nonlinear::NlMethod::default(),
        )
        .map_err(|e| crate::common::refused(&ev.model.file, &e.to_string(), &ctx.in_force()))?;
        return Ok(match a.format {
            Format::Text => c.to_text(),
            Format::Json => {
                let mut s = serde_json::to_string_pretty(&c.to_json())
                    .map_err(|e| Failure::input(e.to_string()))?;
                s.push('\n');
                s
            }
        });
    }
    let c = comfort::comfort(&car, &spec, &opt)
        .map_err(|e| crate::common::refused(&ev.model.file, &e.to_string(), &ctx.in_force()))?;
    if let Some(path) = &a.plot {
        sprung_analysis::figures::psd_plot(&c, path, a.force)
            .map_err(|e| Failure::input(e.message))?;
    }
    Ok(match a.format {
        Format::Text => c.to_text(),
        Format::Json => {
            let mut s = serde_json::to_string_pretty(&c.to_json())
                .map_err(|e| Failure::input(e.to_string()))?;
            s.push('\n');
            s
        }
    })
}
