//! Parameter sweeps: step metrics over the Cartesian product of parameter lists.
//!
//! The model is a [`Family`]: a vehicle at any parameter values. `analysis` makes one
//! from a model that it derives once; each combination then only evaluates the numbers
//! and computes the metrics. All
//! combinations are checked for physical validity before any is computed (a bad value
//! is an error for the whole sweep); an unstable combination is a result (its row says
//! so), not an error. Combinations run in parallel (rayon) and come back in the
//! Cartesian order of the `--vary` lists (the first list varies slowest), whatever the
//! number of threads.

use rayon::prelude::*;

use crate::lti::Lti;
use crate::nonlinear::Plant;
use crate::road::{Placement, RoadSpec};
use crate::sim::{simulate_road, RoadRun};
use crate::stepinfo::{stepinfo, Metric, StepOptions};

/// A metric of the response to a road (with [`RoadSweep`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RoadMetric {
    /// Largest `|y|` over the run.
    Peak,
    /// Root mean square over the run.
    Rms,
}

impl RoadMetric {
    /// Its key (`road_peak`, `road_rms`).
    pub fn key(self) -> &'static str {
        match self {
            RoadMetric::Peak => "road_peak",
            RoadMetric::Rms => "road_rms",
        }
    }

    /// Parses `road_peak` / `road_rms` (also `rms`).
    ///
    /// # Errors
    /// Any other word.
    pub fn parse(s: &str) -> Result<RoadMetric, String> {
        match s.to_ascii_lowercase().as_str() {
            "road_peak" => Ok(RoadMetric::Peak),
            "road_rms" | "rms" => Ok(RoadMetric::Rms),
            _ => Err(format!("metric `{s}`: expected road_peak or road_rms")),
        }
    }
}

/// Road-response metrics for every combination: the output's peak and r.m.s. value
/// while driving over `road` (see [`crate::sim::simulate_road`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RoadSweep {
    /// The road.
    pub road: RoadSpec,
    /// Speed, grid, seed, tracks.
    pub run: RoadRun,
    /// Which metrics.
    pub metrics: Vec<RoadMetric>,
}

/// One swept parameter and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// Parameter name.
    pub name: String,
    /// Values, SI.
    pub values: Vec<f64>,
}

/// Most combinations one sweep may have.
pub const MAX_COMBINATIONS: usize = 1_000_000;

/// Parses `name=v1,v2,...`, where an item may be a range `from:to:count` (linspace,
/// both ends included).
///
/// # Errors
/// What was expected.
pub fn parse_vary(s: &str) -> Result<Vary, String> {
    let Some((name, list)) = s.split_once('=') else {
        return Err(format!(
            "--vary {s}: expected NAME=V1,V2,... or NAME=FROM:TO:COUNT (e.g. ms=500:1000:6)"
        ));
    };
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("--vary {s}: expected a parameter name before `=`"));
    }
    let mut values = Vec::new();
    for item in list.split(',').map(str::trim) {
        let num = |x: &str| -> Result<f64, String> {
            match x.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!("--vary {s}: `{x}`: expected a finite number")),
            }
        };
        let parts: Vec<&str> = item.split(':').collect();
        match parts.len() {
            1 => values.push(num(parts[0])?),
            3 => {
                let (a, b) = (num(parts[0])?, num(parts[1])?);
                let n = parts[2].trim().parse::<usize>().map_err(|_| {
                    format!("--vary {s}: `{item}`: expected FROM:TO:COUNT with a whole COUNT >= 2")
                })?;
                if !(2..=MAX_COMBINATIONS).contains(&n) {
                    return Err(format!(
                        "--vary {s}: `{item}`: expected a COUNT from 2 to {MAX_COMBINATIONS}"
                    ));
                }
                for k in 0..n {
                    values.push(a + (b - a) * k as f64 / (n - 1) as f64);
                }
            }
            _ => {
                return Err(format!(
                    "--vary {s}: `{item}`: expected a number or FROM:TO:COUNT"
                ))
            }
        }
    }
    Ok(Vary {
        name: name.to_string(),
        values,
    })
}

/// The Cartesian product of the lists, the first varying slowest.
pub fn combinations(vary: &[Vary]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = vec![Vec::new()];
    for v in vary {
        let mut next = Vec::with_capacity(out.len() * v.values.len());
        for prefix in &out {
            for &x in &v.values {
                let mut p = prefix.clone();
                p.push(x);
                next.push(p);
            }
        }
        out = next;
    }
    out
}

/// What to sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// The swept parameters.
    pub vary: Vec<Vary>,
    /// Fixed overrides applied first (`--set`).
    pub base: Vec<(String, f64)>,
    /// Metrics to report.
    pub metrics: Vec<Metric>,
    /// Input stepped.
    pub input: String,
    /// Output measured.
    pub output: String,
    /// Step options (amplitude, thresholds).
    pub options: StepOptions,
    /// Sweep a nonlinear model's linearisation at static equilibrium (tyres in contact,
    /// stops open, dampers at their linearised slope) instead of simulating it. A linear
    /// model is swept exactly either way.
    pub linearised: bool,
}

/// One combination's results.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The swept values, in the order of [`SweepSpec::vary`].
    pub values: Vec<f64>,
    /// Each metric (`None`: undefined or failed).
    pub metrics: Vec<Option<f64>>,
    /// Why the combination has no metrics (e.g. unstable).
    pub error: Option<String>,
}

/// A finished sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    /// Model name.
    pub model: String,
    /// Swept parameter names.
    pub params: Vec<String>,
    /// Units of the swept parameters.
    pub param_units: Vec<String>,
    /// Metrics reported.
    pub metrics: Vec<Metric>,
    /// Input and output names.
    pub input: String,
    /// Output name.
    pub output: String,
    /// Unit of the output.
    pub output_unit: String,
    /// Step amplitude, in the unit of the input.
    pub amplitude: f64,
    /// Unit of the input stepped (empty without step metrics).
    pub input_unit: String,
    /// One row per combination, in Cartesian order.
    pub rows: Vec<Row>,
    /// Road metrics, after the step metrics in each row.
    pub road_metrics: Vec<RoadMetric>,
    /// The road spec of the road metrics.
    pub road: Option<String>,
    /// Whether the nonlinear model was simulated at every combination (step metrics from
    /// its simulation, road runs by the accurate method); `false` for a linear model or a
    /// linearised sweep.
    pub nonlinear: bool,
}

/// A row of the JSON: each parameter and metric under its name, then the error.
struct RowView<'a> {
    params: &'a [String],
    keys: &'a [String],
    row: &'a Row,
}

impl serde::Serialize for RowView<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        for (p, v) in self.params.iter().zip(&self.row.values) {
            m.serialize_entry(p, v)?;
        }
        for (k, v) in self.keys.iter().zip(&self.row.metrics) {
            m.serialize_entry(k, v)?;
        }
        m.serialize_entry("error", &self.row.error)?;
        m.end()
    }
}

/// The whole JSON object.
#[derive(serde::Serialize)]
struct SweepView<'a> {
    model: &'a str,
    input: &'a str,
    output: &'a str,
    output_unit: &'a str,
    amplitude: f64,
    parameters: &'a [String],
    metrics: &'a [String],
    road: &'a Option<String>,
    nonlinear: bool,
    rows: Vec<RowView<'a>>,
}

/// The JSON of `docs/json.md`: the sweep's header, then one object per combination.
impl serde::Serialize for SweepResult {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let keys: Vec<String> = self
            .metric_keys()
            .into_iter()
            .map(|k| k.to_string())
            .collect();
        SweepView {
            model: &self.model,
            input: &self.input,
            output: &self.output,
            output_unit: &self.output_unit,
            amplitude: self.amplitude,
            parameters: &self.params,
            metrics: &keys,
            road: &self.road,
            nonlinear: self.nonlinear,
            rows: self
                .rows
                .iter()
                .map(|row| RowView {
                    params: &self.params,
                    keys: &keys,
                    row,
                })
                .collect(),
        }
        .serialize(s)
    }
}

/// A sweep that cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// No parameter to vary.
    #[error("expected at least one --vary NAME=V1,V2,...")]
    NoVary,
    /// No metric asked for.
    #[error("expected at least one --metric")]
    NoMetric,
    /// A parameter varied twice.
    #[error("--vary {0}: the parameter is varied twice; expected each once")]
    VariedTwice(String),
    /// Too many combinations.
    #[error("{total} combinations; expected at most {max}")]
    TooMany {
        /// The combinations asked for.
        total: usize,
        /// The most allowed.
        max: usize,
    },
    /// The model does not derive, or a combination's values are not physical (the
    /// family's error).
    #[error(transparent)]
    Model(Box<dyn std::error::Error + Send + Sync>),
    /// The step's input or output is unknown.
    #[error("--{which}: {source}")]
    Name {
        /// `input` or `output`.
        which: &'static str,
        /// The state space's message.
        #[source]
        source: crate::lti::LtiError,
    },
}

/// What a sweep varies: a vehicle at any values of its parameters.
pub trait Family: Sync {
    /// Its error: a value that is not physical, a model that does not evaluate.
    type Error: std::error::Error + Send + Sync + 'static;
    /// The model's name.
    fn name(&self) -> String;
    /// The unit of a parameter (empty when unknown).
    fn unit(&self, param: &str) -> String;
    /// All parameter values (derived ones included) with `overrides` applied: checked
    /// for every combination before any runs.
    ///
    /// # Errors
    /// Unknown or derived names, physically invalid values.
    fn values(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, Self::Error>;
    /// The state space and the road contacts at `values`.
    ///
    /// # Errors
    /// The numbers cannot be evaluated (a singular mass matrix).
    fn at(&self, values: &[f64]) -> Result<(Lti, Placement), Self::Error>;
    /// Whether the family's models have nonlinear elements (then [`Family::plant`] gives
    /// their plant). `false` by default.
    fn is_nonlinear(&self) -> bool {
        false
    }
    /// As [`Family::at`], with the nonlinear plant when the family is nonlinear (its
    /// state space the linearisation's). The default has no plant.
    ///
    /// # Errors
    /// As [`Family::at`]; the plant does not fit its state space.
    fn plant(&self, values: &[f64]) -> Result<(Lti, Placement, Option<Plant>), Self::Error> {
        self.at(values).map(|(l, p)| (l, p, None))
    }
}

/// Runs a sweep. `progress` is called once per finished combination, from any thread
/// (pass `None` for silence; the CLI draws a bar with it).
///
/// # Errors
/// No `--vary`, unknown or derived parameter names, physically invalid values, an
/// unknown input or output, too many combinations.
pub fn sweep<F: Family>(
    model: &F,
    spec: &SweepSpec,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepResult, SweepError> {
    sweep_with_road(model, spec, None, progress)
}

/// As [`sweep`], with road-response metrics too (`spec.metrics` may then be empty, and
/// `spec.input` is only needed for step metrics).
///
/// # Errors
/// As [`sweep`].
pub fn sweep_with_road<F: Family>(
    model: &F,
    spec: &SweepSpec,
    road: Option<&RoadSweep>,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepResult, SweepError> {
    if spec.vary.is_empty() {
        return Err(SweepError::NoVary);
    }
    if spec.metrics.is_empty() && !matches!(road, Some(r) if !r.metrics.is_empty()) {
        return Err(SweepError::NoMetric);
    }
    let mut total: usize = 1;
    for v in &spec.vary {
        total = total.saturating_mul(v.values.len());
        if spec.vary.iter().filter(|w| w.name == v.name).count() > 1 {
            return Err(SweepError::VariedTwice(v.name.clone()));
        }
    }
    if total > MAX_COMBINATIONS {
        return Err(SweepError::TooMany {
            total,
            max: MAX_COMBINATIONS,
        });
    }
    let err = |e: F::Error| SweepError::Model(Box::new(e));
    let combos = combinations(&spec.vary);
    // Validate every combination first (names, physical values).
    let mut all_values = Vec::with_capacity(combos.len());
    for c in &combos {
        let mut ov = spec.base.clone();
        ov.extend(spec.vary.iter().zip(c).map(|(v, x)| (v.name.clone(), *x)));
        let vals = model.values(&ov).map_err(err)?;
        all_values.push(vals);
    }
    let (lti0, _) = model.at(&all_values[0]).map_err(err)?;
    let nonlinear = model.is_nonlinear() && !spec.linearised;
    let input = if spec.metrics.is_empty() {
        0
    } else {
        lti0.input_index(&spec.input)
            .map_err(|source| SweepError::Name {
                which: "input",
                source,
            })?
    };
    let output = lti0
        .output_index(&spec.output)
        .map_err(|source| SweepError::Name {
            which: "output",
            source,
        })?;
    let rows: Vec<Row> = combos
        .par_iter()
        .zip(all_values.par_iter())
        .map(|(c, vals)| {
            let row = one(model, vals, input, output, spec, road, c, nonlinear);
            if let Some(p) = progress {
                p();
            }
            row
        })
        .collect();
    Ok(SweepResult {
        model: model.name(),
        params: spec.vary.iter().map(|v| v.name.clone()).collect(),
        param_units: spec.vary.iter().map(|v| model.unit(&v.name)).collect(),
        metrics: spec.metrics.clone(),
        input: spec.input.clone(),
        output: spec.output.clone(),
        output_unit: lti0.output_units[output].clone(),
        amplitude: spec.options.amplitude,
        input_unit: if spec.metrics.is_empty() {
            String::new()
        } else {
            lti0.input_units[input].clone()
        },
        rows,
        road_metrics: road.map(|r| r.metrics.clone()).unwrap_or_default(),
        road: road.map(|r| r.road.text.clone()),
        nonlinear,
    })
}

#[allow(clippy::too_many_arguments)]
fn one<F: Family>(
    model: &F,
    vals: &[f64],
    input: usize,
    output: usize,
    spec: &SweepSpec,
    road: Option<&RoadSweep>,
    c: &[f64],
    nonlinear: bool,
) -> Row {
    let nroad = road.map_or(0, |r| r.metrics.len());
    let fail = |e: String| Row {
        values: c.to_vec(),
        metrics: vec![None; spec.metrics.len() + nroad],
        error: Some(e),
    };
    let at = if nonlinear {
        model.plant(vals)
    } else {
        model.at(vals).map(|(l, p)| (l, p, None))
    };
    let (lti, place, plant) = match at {
        Ok(n) => n,
        Err(e) => return fail(e.to_string()),
    };
    let mut metrics = Vec::with_capacity(spec.metrics.len() + nroad);
    if !spec.metrics.is_empty() {
        // A nonlinear model's metrics from its simulation; a linear one's exact.
        let s = match &plant {
            Some(p) => crate::nlstep::step_metrics(p, &lti, input, output, &spec.options)
                .map_err(|e| e.to_string()),
            None => stepinfo(&lti, input, output, &spec.options).map_err(|e| e.to_string()),
        };
        match s {
            Ok(s) => metrics.extend(spec.metrics.iter().map(|m| s.get(*m))),
            Err(e) => return fail(e),
        }
    }
    if let Some(r) = road {
        let resp = match &plant {
            Some(p) => crate::nonlinear::simulate_road(
                &place,
                p,
                &r.road,
                &[output],
                &r.run,
                crate::nonlinear::NlMethod::default(),
            )
            .map(|n| n.response)
            .map_err(|e| e.to_string()),
            None => {
                simulate_road(&place, &lti, &r.road, &[output], &r.run).map_err(|e| e.to_string())
            }
        };
        match resp {
            Ok(resp) => {
                let name = &resp.names[0];
                metrics.extend(r.metrics.iter().map(|m| match m {
                    RoadMetric::Peak => resp.peak(name),
                    RoadMetric::Rms => resp.rms(name),
                }));
            }
            Err(e) => return fail(e),
        }
    }
    Row {
        values: c.to_vec(),
        metrics,
        error: None,
    }
}

impl SweepResult {
    fn metric_keys(&self) -> Vec<&'static str> {
        self.metrics
            .iter()
            .map(|m| m.key())
            .chain(self.road_metrics.iter().map(|m| m.key()))
            .collect()
    }

    /// JSON: model, input, output, amplitude, parameters, metrics and rows of objects
    /// (`null` for undefined figures, `"error"` for failed combinations).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }

    /// The column of one metric.
    pub fn column(&self, m: Metric) -> Option<Vec<Option<f64>>> {
        let j = self.metrics.iter().position(|x| *x == m)?;
        Some(self.rows.iter().map(|r| r.metrics[j]).collect())
    }
}
