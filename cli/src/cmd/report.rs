//! `sprung report`: the thesis study on the corrected models, or with model files the
//! study of those models, into a folder.

use std::path::PathBuf;

use crate::common::{Ctx, Failure};

/// Arguments of `report`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model files to study (named modes, frequency responses from every input to every
    /// output, steps, ISO 8608 B-D with ISO 2631 comfort, nonlinear road cases,
    /// sensitivity); without any, the thesis study on the bundled models.
    #[arg(value_name = "MODEL", conflicts_with = "models")]
    pub files: Vec<PathBuf>,
    /// Folder to write (`index.md`, `tables/`, `figures/`, and `.sprung-report`, the list of
    /// the files written). A rerun replaces the files a previous report listed there and
    /// deletes no other; a non-empty folder that is not a report is refused without --force.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Write into a non-empty folder that is not a previous report, keeping its files (a
    /// file of its own where the report writes one is still refused).
    #[arg(long)]
    pub force: bool,
    /// Folder with `qcm.sprung`, `qcm-tyre-damping.sprung`, `bcm.sprung`, `hcm.sprung`,
    /// `fcm.sprung` (default `models/`, else the workspace's).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Vehicle speed of the random and nonlinear road runs of a study of MODELs, m/s
    /// (default 20, as `comfort`; the thesis study states its own speeds).
    #[arg(long, requires = "files", value_name = "M/S")]
    pub speed: Option<f64>,
    /// Time step of the simulations, s.
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
    /// Seed of the random roads.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs `report`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    if !a.files.is_empty() {
        return run_models(a, ctx);
    }
    let models = match a.models {
        Some(m) => m,
        None => {
            let here = PathBuf::from("models");
            if here.join("qcm.sprung").exists() {
                here
            } else {
                PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"))
            }
        }
    };
    let mut o = sprung_report::ReportOptions::new(models, a.out.clone());
    o.dt = a.dt;
    o.seed = a.seed;
    o.force = a.force;
    let t0 = std::time::Instant::now();
    let s = sprung_report::run(&o).map_err(crate::common::report_failure)?;
    ctx.warn(&format!(
        "wrote {} files to {} in {:.2} s",
        s.files.len(),
        a.out.display(),
        t0.elapsed().as_secs_f64()
    ));
    let mut out = format!("{}/index.md\n", a.out.display());
    for (i, c) in s.claims.iter().enumerate() {
        out.push_str(&format!("C{}: {:?}: {}\n", i + 1, c.verdict, c.claim));
    }
    Ok(out)
}

/// `sprung report MODEL...`: the study of the user's models.
fn run_models(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    let mut o = sprung_report::ModelsOptions::new(a.files.clone(), a.out.clone());
    if let Some(v) = a.speed {
        if !(v > 0.0 && v.is_finite()) {
            return Err(Failure::usage(format!(
                "--speed {v}: expected a positive speed (m/s)"
            )));
        }
        o.speed = v;
    }
    o.dt = a.dt;
    o.seed = a.seed;
    o.force = a.force;
    let t0 = std::time::Instant::now();
    let s = sprung_report::run_models(&o).map_err(crate::common::report_failure)?;
    ctx.warn(&format!(
        "wrote {} files to {} in {:.2} s",
        s.files.len(),
        a.out.display(),
        t0.elapsed().as_secs_f64()
    ));
    Ok(format!("{}/index.md\n", a.out.display()))
}
