//! `sprung road`: a road profile as CSV `x,z`, with an optional plot.

use std::path::PathBuf;

use crate::common::{Ctx, Failure};

/// Arguments of `road`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Road spec, e.g. `iso8608:C`, `step:0.1`, `bump:h=0.1,l=3.7`, `irc`,
    /// `pothole:d=0.05,l=0.5`, `file:PATH.csv` (every kind and its keys: `--help`).
    #[arg(long_help = spec_long_help())]
    pub spec: String,
    /// Length of road to sample, m (at most 2e7 points: `length/dx + 1`).
    #[arg(long, default_value_t = 100.0)]
    pub length: f64,
    /// Sampling step, m (random roads keep only wavenumbers below 1/(2 dx)).
    #[arg(long, default_value_t = 0.05)]
    pub dx: f64,
    /// Seed of the random phases.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also plot the profile to this file (.svg or .png; an existing file only with
    /// --force).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Overwrite an existing `--plot` file (a link, a folder or a special file such as a
    /// FIFO there is refused even so).
    #[arg(long)]
    pub force: bool,
}

/// The long help of the spec: every kind and its keys, from the one list of the road
/// crate ([`sprung_analysis::road::KINDS`]).
fn spec_long_help() -> String {
    format!(
        "Road spec, e.g. `iso8608:C`, `step:0.1`, `bump:h=0.1,l=3.7`, `file:PATH.csv,x0=2`.\n\n{}",
        sprung_analysis::road::help()
    )
}

/// Runs `road`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    super::check_plot(a.plot.as_deref(), a.force)?;
    let spec = sprung_analysis::road::parse(&a.spec).map_err(|e| Failure::input(e.to_string()))?;
    let (x, z) = sprung_analysis::road::profile_points(&spec, a.length, a.dx, a.seed)
        .map_err(|e| Failure::input(e.to_string()))?;
    if let Some(p) = &a.plot {
        // The plot (not the CSV) starts 5 % of the length before 0, so that an obstacle
        // at the origin (a step at x0 = 0) shows its edge rather than a flat line.
        let lead = ((0.05 * a.length / a.dx).round() as usize).max(1);
        let (px, pz) =
            sprung_analysis::road::profile_points_from(&spec, lead, a.length, a.dx, a.seed)
                .map_err(|e| Failure::input(e.to_string()))?;
        let c = sprung_analysis::plot::Chart::new(&format!("road {}", a.spec), "x (m)", "z (m)")
            .line(&a.spec, &px, &pz);
        sprung_analysis::plot::save(&[c], p, a.force).map_err(|e| Failure::input(e.to_string()))?;
        ctx.warn(&format!("wrote {}", p.display()));
    }
    let mut s = String::with_capacity(x.len() * 24);
    s.push_str("x,z\n");
    for (xi, zi) in x.iter().zip(&z) {
        s.push_str(&format!(
            "{},{}\n",
            sprung_analysis::sim::fmt_csv(*xi),
            sprung_analysis::sim::fmt_csv(*zi)
        ));
    }
    Ok(s)
}
