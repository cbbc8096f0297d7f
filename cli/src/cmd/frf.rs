//! `sprung frf`: frequency response (Bode) from one input to one output.

use sprung_analysis::present::*;
use sprung_analysis::{vehicle::Vehicle, FromEvaluated};
use std::path::PathBuf;

use clap::ValueEnum;
use sprung_analysis::figures::{self, Curve};
use sprung_analysis::frf::{self, Frf};

use crate::common::{evaluate, Ctx, Failure, ModelArgs};

/// Output formats of `frf`.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// Peaks, then a table of every frequency.
    Text,
    /// JSON: the grid, magnitude, dB, unwrapped phase, real and imaginary parts, peaks (keys in docs/json.md).
    Json,
    /// CSV with a header line.
    Csv,
}

/// Arguments of `frf`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Input: a road (`y1`), a road velocity (`y1'`) or an actuator.
    #[arg(long)]
    pub input: String,
    /// Output: a model output (`body_acc`) or a coordinate (`xs`, its displacement).
    #[arg(long)]
    pub output: String,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 0.1)]
    pub fmin: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub fmax: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    /// One curve per value of a parameter, `name=v1,v2,...` or `name=from:to:count` (SI
    /// units; the grammar of `sweep --vary`).
    #[arg(long, value_name = "NAME=VALUES", value_parser = sprung_analysis::sweep::parse_vary)]
    pub vary: Option<sprung_analysis::sweep::Vary>,
    /// Draw a Bode plot into this file (`.svg` or `.png`; an existing file only with
    /// --force).
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    pub plot: Option<PathBuf>,
    /// Overwrite an existing `--plot` file (a link, a folder or a special file such as a
    /// FIFO there is refused even so).
    #[arg(long)]
    pub force: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Runs `frf`.
pub fn run(a: Args, ctx: &mut Ctx) -> Result<String, Failure> {
    super::check_plot(a.plot.as_deref(), a.force)?;
    // Checked before the grid is allocated.
    if a.points > 100_000 {
        return Err(Failure::usage(format!(
            "--points {}: expected at most 100000",
            a.points
        )));
    }
    let grid = frf::log_grid(a.fmin, a.fmax, a.points).map_err(|e| Failure::usage(e.message))?;
    let runs: Vec<(String, Vec<(String, f64)>)> = match &a.vary {
        None => vec![(String::new(), a.model.set.clone())],
        Some(v) => {
            let name = &v.name;
            v.values
                .iter()
                .map(|v| {
                    let mut set = a.model.set.clone();
                    set.retain(|(n, _)| n != name);
                    set.push((name.clone(), *v));
                    (format!("{name}={v}"), set)
                })
                .collect()
        }
    };
    let mut curves: Vec<(String, Frf)> = Vec::new();
    let mut title = String::new();
    for (label, set) in runs {
        let ev = evaluate(&a.model.model, &set, ctx)?;
        if curves.is_empty() {
            crate::common::note_linearised(&ev.model, "the frequency response", ctx);
        }
        let car = Vehicle::from_evaluated(&ev);
        if let Err(e) = car.lti.check_stable() {
            ctx.warn(&format!(
                "{}: warning: {e}; the frequency response then describes no steady state",
                ev.model.file
            ));
        }
        let r = frf::frf(&car, &a.input, &a.output, &grid)
            .map_err(|e| crate::common::refused(&ev.model.file, &e.to_string(), &ctx.in_force()))?;
        title = format!("{}: {} -> {}", ev.model.name, r.input, r.output);
        curves.push((label, r));
    }
    if let Some(path) = &a.plot {
        let cs: Vec<Curve<'_>> = curves
            .iter()
            .map(|(l, f)| Curve {
                label: if l.is_empty() {
                    f.output.clone()
                } else {
                    l.clone()
                },
                frf: f,
            })
            .collect();
        figures::bode_plot(path, &title, &cs, a.force).map_err(|e| Failure::input(e.message))?;
    }
    let single = a.vary.is_none();
    Ok(match a.format {
        Format::Text => curves
            .iter()
            .map(|(l, f)| {
                if l.is_empty() {
                    f.to_text()
                } else {
                    format!("[{l}]\n{}", f.to_text())
                }
            })
            .collect::<Vec<_>>()
            .join("\n"),
        Format::Json => {
            let v = if single {
                curves[0].1.to_json()
            } else {
                let list: Vec<serde_json::Value> = curves
                    .iter()
                    .map(|(l, f)| {
                        let mut j = f.to_json();
                        j["label"] = serde_json::json!(l);
                        j
                    })
                    .collect();
                serde_json::json!({ "curves": list })
            };
            let mut s =
                serde_json::to_string_pretty(&v).map_err(|e| Failure::input(e.to_string()))?;
            s.push('\n');
            s
        }
        Format::Csv => {
            if single {
                curves[0].1.to_csv()
            } else {
                let mut s = String::from("freq_hz");
                for (l, _) in &curves {
                    s.push_str(&format!(",magnitude[{l}],phase_deg[{l}]"));
                }
                s.push('\n');
                for (i, f) in grid.iter().enumerate() {
                    s.push_str(&f.to_string());
                    for (_, c) in &curves {
                        s.push_str(&format!(",{},{}", c.magnitude[i], c.phase_deg[i]));
                    }
                    s.push('\n');
                }
                s
            }
        }
    })
}
