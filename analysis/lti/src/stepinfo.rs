//! Step-response metrics as MATLAB's `stepinfo` defines them (current documentation).
//!
//! For a step of `amplitude` on one input at `t = 0` from rest (`yinit = 0`):
//! - **steady state** `yfinal`: the DC gain `-C A^-1 B + D` times the amplitude;
//! - **rise time**: from the last 10 % crossing before the first 90 % crossing of
//!   `yfinal - yinit` to that 90 % crossing;
//! - **settling time**: the time after which `|y - yfinal|` stays within 2 % of
//!   `|yfinal - yinit|` (the `settling_time_peak_error` key gives the older wording's
//!   variant: within 2 % of the largest `|y - yfinal|`, defined even when `yfinal = 0`);
//! - **overshoot** / **undershoot**: in percent of `|yfinal - yinit|`, the largest excursion
//!   beyond `yfinal` / below `yinit` (opposite sign), never negative;
//! - **peak**: the largest `|y|`; **peak time**: when it occurs;
//! - **settling min / max**: the extremes of `y` after the 90 % crossing.
//!
//! # Exactness
//! No time grid limits the figures. The response of a stable LTI system to a step is
//! sampled exactly (zero-order hold is exact for a constant input) on a grid of about 20
//! points per period of the fastest mode, over a horizon of several time constants of
//! the slowest pole (extended until the response has settled well before its end). Every
//! crossing and extremum is then located by root finding on the *exact* response between
//! samples (`x(t_k + s) = e^(A s) x_k + int_0^s e^(A r) dr b`, evaluated as its Taylor
//! series in `s`, summed to rounding, with the matrix exponential as the fallback), so all
//! figures are right to about 12 digits.
//!
//! # Speed
//! A sweep computes these metrics thousands of times, on small systems. The sampled run and
//! the series therefore work on plain slices whose length is a compile-time constant for up
//! to 16 states (one kernel, instantiated per size by `by_size!`), without allocation per
//! sample or per evaluation; nalgebra is used for the one-off work (eigenvalues, DC gain,
//! the exponential of the sample step).
//!
//! # Road velocity inputs (tyre damping)
//! The derivative of a road step is a Dirac impulse. It is applied exactly: the road
//! velocity input is eliminated ([`Lti::eliminate_velocity_inputs`]), which makes the
//! state jump to `x(0+) = B_v * amplitude`. An output that reads the road velocity
//! directly (the force of a damped tyre) also has a Dirac impulse at `t = 0`; the metrics
//! describe the regular part (`t > 0`) and a note says so.
//!
//! # Undefined figures
//! When `yfinal = yinit` (e.g. suspension travel or body acceleration after a road step),
//! rise time, settling time, overshoot and undershoot are undefined: they are `None`
//! with a reason, never NaN. An unstable model is an error.

use std::fmt;

use nalgebra::{DMatrix, DVector};

use sprung_exact::fmt::num;

use crate::expm::expm;
use crate::lti::{Lti, LtiError};

/// Options of [`stepinfo`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOptions {
    /// Step height, in the input's unit.
    pub amplitude: f64,
    /// Settling band, fraction of `|yfinal - yinit|` (MATLAB `SettlingTimeThreshold`).
    pub settling_threshold: f64,
    /// Rise-time limits, fractions (MATLAB `RiseTimeLimits`).
    pub rise_limits: (f64, f64),
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions {
            amplitude: 1.0,
            settling_threshold: 0.02,
            rise_limits: (0.1, 0.9),
        }
    }
}

/// The metrics, by name (also the `--metric` names of `sprung sweep`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Rise time, s.
    RiseTime,
    /// Settling time, s.
    SettlingTime,
    /// Settling time against the peak error, s.
    SettlingTimePeakError,
    /// Overshoot, %.
    Overshoot,
    /// Undershoot, %.
    Undershoot,
    /// Largest `|y|`.
    Peak,
    /// Time of the peak, s.
    PeakTime,
    /// `yfinal`.
    SteadyState,
    /// Smallest `y` after rising.
    SettlingMin,
    /// Largest `y` after rising.
    SettlingMax,
}

impl Metric {
    /// Every metric, in the order of the JSON keys.
    pub const ALL: [Metric; 10] = [
        Metric::RiseTime,
        Metric::SettlingTime,
        Metric::SettlingTimePeakError,
        Metric::Overshoot,
        Metric::Undershoot,
        Metric::Peak,
        Metric::PeakTime,
        Metric::SteadyState,
        Metric::SettlingMin,
        Metric::SettlingMax,
    ];

    /// Its key (`rise_time`, ...).
    pub fn key(self) -> &'static str {
        match self {
            Metric::RiseTime => "rise_time",
            Metric::SettlingTime => "settling_time",
            Metric::SettlingTimePeakError => "settling_time_peak_error",
            Metric::Overshoot => "overshoot",
            Metric::Undershoot => "undershoot",
            Metric::Peak => "peak",
            Metric::PeakTime => "peak_time",
            Metric::SteadyState => "steady_state",
            Metric::SettlingMin => "settling_min",
            Metric::SettlingMax => "settling_max",
        }
    }

    /// Its unit, given the output's unit.
    pub fn unit(self, output_unit: &str) -> String {
        match self {
            Metric::RiseTime
            | Metric::SettlingTime
            | Metric::SettlingTimePeakError
            | Metric::PeakTime => "s".into(),
            Metric::Overshoot | Metric::Undershoot => "%".into(),
            _ => output_unit.to_string(),
        }
    }

    /// Parses a key (also MATLAB's names, `RiseTime`, and short forms).
    ///
    /// # Errors
    /// The list of keys.
    pub fn parse(s: &str) -> Result<Metric, String> {
        let k = s.to_ascii_lowercase().replace(['-', ' '], "_");
        let m = match k.as_str() {
            "rise_time" | "risetime" | "rise" => Metric::RiseTime,
            "settling_time" | "settlingtime" | "settling" => Metric::SettlingTime,
            "settling_time_peak_error" => Metric::SettlingTimePeakError,
            "overshoot" | "os" => Metric::Overshoot,
            "undershoot" => Metric::Undershoot,
            "peak" => Metric::Peak,
            "peak_time" | "peaktime" => Metric::PeakTime,
            "steady_state" | "steadystate" | "final" | "dc_gain" => Metric::SteadyState,
            "settling_min" | "settlingmin" => Metric::SettlingMin,
            "settling_max" | "settlingmax" => Metric::SettlingMax,
            _ => {
                return Err(format!(
                    "metric `{s}`: expected one of {}",
                    Metric::ALL.map(Metric::key).join(", ")
                ))
            }
        };
        Ok(m)
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}

/// Step-response metrics of one output.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepInfo {
    /// Rise time, s.
    pub rise_time: Option<f64>,
    /// Settling time (2 % of `|yfinal - yinit|`), s.
    pub settling_time: Option<f64>,
    /// Settling time (2 % of the largest `|y - yfinal|`), s.
    pub settling_time_peak_error: Option<f64>,
    /// Overshoot, %.
    pub overshoot: Option<f64>,
    /// Undershoot, %.
    pub undershoot: Option<f64>,
    /// Largest `|y|`.
    pub peak: f64,
    /// Time of the peak, s.
    pub peak_time: f64,
    /// Final value.
    pub steady_state: f64,
    /// Smallest `y` after the rise.
    pub settling_min: Option<f64>,
    /// Largest `y` after the rise.
    pub settling_max: Option<f64>,
    /// Horizon over which the response was examined, s.
    pub horizon: f64,
    /// Why a figure is missing, by key; notes about the response.
    #[serde(serialize_with = "pairs_as_map")]
    pub notes: Vec<(String, String)>,
}

impl StepInfo {
    /// The peak, the final value and the notes, every relative metric still to be filled.
    fn bare(
        peak: f64,
        peak_time: f64,
        steady_state: f64,
        notes: Vec<(String, String)>,
        horizon: f64,
    ) -> StepInfo {
        StepInfo {
            rise_time: None,
            settling_time: None,
            settling_time_peak_error: None,
            overshoot: None,
            undershoot: None,
            peak,
            peak_time,
            steady_state,
            settling_min: None,
            settling_max: None,
            notes,
            horizon,
        }
    }

    /// A final value equal to the initial one (zero to working precision): the metrics
    /// relative to `|yfinal - yinit|` are undefined, each with the reason.
    fn final_value_zero(&mut self) {
        self.steady_state = 0.0;
        let why =
            "the final value is 0 (= the initial value): undefined relative to |yfinal - yinit|";
        for m in [
            Metric::RiseTime,
            Metric::SettlingTime,
            Metric::Overshoot,
            Metric::Undershoot,
            Metric::SettlingMin,
            Metric::SettlingMax,
        ] {
            self.notes.push((m.key().into(), why.to_string()));
        }
    }

    /// Overshoot and undershoot, % of `|yfinal - yinit|`, from the extremes of `y`.
    fn shoots(&mut self, yinit: f64, yfinal: f64, y_max: f64, y_min: f64) {
        let span = yfinal - yinit;
        let sg = span.signum();
        let (ymax_s, ymin_s) = if sg > 0.0 {
            (y_max, y_min)
        } else {
            (-y_min, -y_max)
        };
        self.overshoot = Some((100.0 * (ymax_s - sg * yfinal) / span.abs()).max(0.0));
        self.undershoot = Some((100.0 * (sg * yinit - ymin_s) / span.abs()).max(0.0));
    }

    /// A metric's value (`None` when undefined).
    pub fn get(&self, m: Metric) -> Option<f64> {
        match m {
            Metric::RiseTime => self.rise_time,
            Metric::SettlingTime => self.settling_time,
            Metric::SettlingTimePeakError => self.settling_time_peak_error,
            Metric::Overshoot => self.overshoot,
            Metric::Undershoot => self.undershoot,
            Metric::Peak => Some(self.peak),
            Metric::PeakTime => Some(self.peak_time),
            Metric::SteadyState => Some(self.steady_state),
            Metric::SettlingMin => self.settling_min,
            Metric::SettlingMax => self.settling_max,
        }
    }

    /// The reason a metric is missing.
    pub fn reason(&self, m: Metric) -> Option<&str> {
        self.notes
            .iter()
            .find(|(k, _)| k == m.key())
            .map(|(_, v)| v.as_str())
    }

    /// The JSON object of `docs/json.md` (its `Serialize`): the metrics, `null` for
    /// undefined figures with the reasons under `"notes"`, and the horizon.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// `(key, value)` pairs as a JSON object, in their order.
pub fn pairs_as_map<S: serde::Serializer>(
    pairs: &[(String, String)],
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_map(pairs.iter().map(|(k, v)| (k, v)))
}

/// Why metrics cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepError {
    /// From the state space (unstable, singular, unknown name).
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// A step height that is zero or not finite.
    #[error("--amplitude {v0}: expected a finite non-zero step height", v0 = num(*.0))]
    Amplitude(f64),
    /// Rise limits or settling threshold out of range.
    #[error("expected rise limits 0 <= lo < hi <= 1 and a settling threshold in (0, 1)")]
    Limits,
    /// An input or output index past the model's.
    #[error("input or output index out of range")]
    Index,
    /// A step on a road velocity.
    #[error("input `{input}` is a road velocity; step the road displacement `{road}` instead (its velocity impulse is included exactly)")]
    VelocityInput {
        /// The velocity input.
        input: String,
        /// Its road displacement.
        road: String,
    },
    /// An undamped mode (or one so lightly damped that it rings for more than a billion
    /// of the fastest oscillation's periods): the response does not settle.
    #[error("marginally stable: {} at {} Hz (eigenvalue {} 1/s{}), so the step response of `{output}` does not settle; expected damping on every mode", if *.undamped { "an undamped mode" } else { "a mode damped too lightly to settle" }, num(*.hz), crate::lti::eigen_text(*.re, *.im), if *.undamped { ": a real part within the rounding of the eigenvalues, it never decays".to_string() } else { format!(", damping ratio {}: it rings for about {} s", num(-*.re / re.hypot(*.im)), num(4.0 / -*.re)) })]
    Marginal {
        /// Its frequency, Hz.
        hz: f64,
        /// Real part of its eigenvalue.
        re: f64,
        /// Imaginary part (non-negative).
        im: f64,
        /// Whether the real part is zero to rounding (else it is only very small).
        undamped: bool,
        /// The output.
        output: String,
    },
    /// The response has not settled within the longest horizon tried.
    #[error("the step response of `{output}` does not settle within {} s", num(*.horizon))]
    NoSettling {
        /// The output.
        output: String,
        /// The horizon, s.
        horizon: f64,
    },
}

/// Calls `$f::<N>(args)` with `N` the number of states when it is at most 16 (so that
/// the kernel, inlined into each instance, runs with a constant size the compiler unrolls
/// and vectorises), else `$f::<0>(args)` (size taken at run time).
macro_rules! by_size {
    ($n:expr, $f:ident($($arg:expr),*)) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            10 => $f::<10>($($arg),*),
            11 => $f::<11>($($arg),*),
            12 => $f::<12>($($arg),*),
            13 => $f::<13>($($arg),*),
            14 => $f::<14>($($arg),*),
            15 => $f::<15>($($arg),*),
            16 => $f::<16>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

/// Two scratch vectors of `n` values, on the stack for up to 16 states.
struct Scratch {
    stack: [f64; 32],
    heap: Vec<f64>,
}

impl Scratch {
    fn new() -> Scratch {
        Scratch {
            stack: [0.0; 32],
            heap: Vec::new(),
        }
    }

    fn pair(&mut self, n: usize) -> (&mut [f64], &mut [f64]) {
        let buf: &mut [f64] = if n <= 16 {
            &mut self.stack[..2 * n]
        } else {
            self.heap.clear();
            self.heap.resize(2 * n, 0.0);
            &mut self.heap
        };
        buf.split_at_mut(n)
    }
}

/// `out = A v (+ add)` for column-major `A` of `n` columns.
#[inline(always)]
fn mat_vec(a: &[f64], n: usize, v: &[f64], add: Option<&[f64]>, out: &mut [f64]) {
    match add {
        Some(b) => out.copy_from_slice(b),
        None => out.fill(0.0),
    }
    for (col, &vj) in a.chunks_exact(n).zip(v) {
        for (o, aij) in out.iter_mut().zip(col) {
            *o += aij * vj;
        }
    }
}

#[inline(always)]
fn dot(u: &[f64], v: &[f64]) -> f64 {
    u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>()
}

#[inline(always)]
fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The sampled step response: `x_(k+1) = Phi x_k + gamma` from `x_0 = 0` for `steps`
/// steps, every state appended to `xs` (`n` values per column, column-major, `x_0`
/// included) and `y_k = c . x_k + d0` to `ys` for `k >= 1`; returns the largest `|x|`.
/// A sweep runs this some thousands of steps per metric set on small systems, where the
/// overhead of a general product would cost more than the arithmetic (see `by_size!`).
fn sample_run<const N: usize>(
    phi: &[f64],
    gam: &[f64],
    c: &[f64],
    d0: f64,
    steps: usize,
    xs: &mut Vec<f64>,
    ys: &mut Vec<f64>,
) -> f64 {
    let n = if N == 0 { gam.len() } else { N };
    let (phi, gam, c) = (
        phi.get(..n * n).unwrap_or(phi),
        gam.get(..n).unwrap_or(gam),
        c.get(..n).unwrap_or(c),
    );
    let mut scratch = Scratch::new();
    let (x, next) = scratch.pair(n);
    xs.extend_from_slice(x);
    let mut x_max = 0.0f64;
    for _ in 0..steps {
        mat_vec(phi, n, x, Some(gam), next);
        x.copy_from_slice(next);
        xs.extend_from_slice(x);
        ys.push(dot(c, x) + d0);
        x_max = x.iter().fold(x_max, |m, v| m.max(v.abs()));
    }
    x_max
}

/// The Taylor series of the exact response `s` after sample `x0` (see `Exact::dots`),
/// summed into `(c . x, w . x)`; `None` when it does not settle in 40 terms.
fn taylor_dots<const N: usize>(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    w: &[f64],
    x0: &[f64],
    s: f64,
) -> Option<(f64, f64)> {
    let n = if N == 0 { x0.len() } else { N };
    let (a, b, c, w, x0) = (
        a.get(..n * n).unwrap_or(a),
        b.get(..n).unwrap_or(b),
        c.get(..n).unwrap_or(c),
        w.get(..n).unwrap_or(w),
        x0.get(..n).unwrap_or(x0),
    );
    let mut scratch = Scratch::new();
    let (mut term, mut next) = scratch.pair(n);
    mat_vec(a, n, x0, Some(b), term);
    let (mut cy, mut wy) = (dot(c, x0), dot(w, x0));
    let scale = amax(x0).max(amax(term) * s).max(f64::MIN_POSITIVE);
    let mut coef = 1.0;
    let mut small = 0;
    for j in 1..=40 {
        coef *= s / j as f64;
        cy += coef * dot(c, term);
        wy += coef * dot(w, term);
        // Two terms in a row at rounding level: the rest of the series is below it.
        small = if coef * amax(term) <= 1e-17 * scale {
            small + 1
        } else {
            0
        };
        if small == 2 {
            return Some((cy, wy));
        }
        mat_vec(a, n, term, None, next);
        std::mem::swap(&mut term, &mut next);
    }
    None
}

/// The exact step response of one output, evaluable anywhere.
struct Exact {
    /// `[[A, b], [0, 0]]`.
    aug: DMatrix<f64>,
    c: DVector<f64>,
    a: DMatrix<f64>,
    b: DVector<f64>,
    /// `A^T c` and `c . b`: the output's rate is `y' = w . x + cb`, one dot product.
    w: DVector<f64>,
    cb: f64,
    d0: f64,
    dt: f64,
    /// States at the samples, one column each (one allocation for the whole run).
    xs: DMatrix<f64>,
}

impl Exact {
    /// `(c . x(t), w . x(t))`: the output without feed-through and its rate without `c . b`.
    ///
    /// Between samples, x' = A x + b from x_k: the Taylor series of the exact solution,
    /// x(s) = x_k + sum_j s^j/j! A^(j-1) (A x_k + b), summed directly into the two dot
    /// products that are wanted (`taylor_dots`; no state vector is built). The sample
    /// step keeps s |lambda| below about 0.3, so a few terms reach rounding; this is the
    /// same exact response as the matrix exponential at a small fraction of its cost. If
    /// the series does not settle (a step chosen coarse for a stiff model), the
    /// exponential of the augmented matrix is used instead.
    fn dots(&self, t: f64) -> (f64, f64) {
        let k = ((t / self.dt).floor() as usize).min(self.xs.ncols() - 1);
        let s = t - k as f64 * self.dt;
        let x0 = self.xs.column(k);
        let (c, w) = (self.c.as_slice(), self.w.as_slice());
        let x0s = x0.as_slice();
        if s <= 0.0 {
            return (dot(c, x0s), dot(w, x0s));
        }
        let (a, b) = (self.a.as_slice(), self.b.as_slice());
        if let Some(d) = by_size!(x0s.len(), taylor_dots(a, b, c, w, x0s, s)) {
            return d;
        }
        let n = x0s.len();
        // `s` is below the sample step, whose exponential was computed (by the same guard),
        // so this one is too; a refusal anyway gives NaN, which the metrics' finiteness
        // check reports.
        let e = expm(&(&self.aug * s))
            .unwrap_or_else(|_| DMatrix::from_element(n + 1, n + 1, f64::NAN));
        let phi = e.view((0, 0), (n, n));
        let g = e.view((0, n), (n, 1));
        let x = phi * x0 + g.column(0);
        (self.c.dot(&x), self.w.dot(&x))
    }

    fn y(&self, t: f64) -> f64 {
        self.dots(t).0 + self.d0
    }

    fn yd(&self, t: f64) -> f64 {
        self.dots(t).1 + self.cb
    }

    fn yd_sample(&self, k: usize) -> f64 {
        self.w.dot(&self.xs.column(k)) + self.cb
    }
}

/// A root of `f` in `[a, b]` with `f(a)`, `f(b)` of opposite signs (Illinois method with
/// bisection safeguard).
fn root(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64) -> f64 {
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let tol = 1e-14 * b.abs().max(1e-9);
    let mut side = 0i8;
    for it in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        if it % 8 == 7 || !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}

/// Step-response metrics of output `output` for a step on input `input` (indices into
/// `lti.outputs` / `lti.inputs`).
///
/// # Errors
/// An unstable model, a singular `A` (no steady state), a road-velocity input, a bad
/// amplitude or threshold.
pub fn stepinfo(
    lti: &Lti,
    input: usize,
    output: usize,
    o: &StepOptions,
) -> Result<StepInfo, StepError> {
    if !(o.amplitude.is_finite() && o.amplitude != 0.0) {
        return Err(StepError::Amplitude(o.amplitude));
    }
    let (lo, hi) = o.rise_limits;
    let ok = (0.0..1.0).contains(&lo)
        && lo < hi
        && hi <= 1.0
        && o.settling_threshold > 0.0
        && o.settling_threshold < 1.0;
    if !ok {
        return Err(StepError::Limits);
    }
    if input >= lti.inputs.len() || output >= lti.outputs.len() {
        return Err(StepError::Index);
    }
    if lti.velocity_of[input].is_some() {
        return Err(StepError::VelocityInput {
            input: lti.inputs[input].clone(),
            road: lti.inputs[lti.velocity_of[input].unwrap_or(0)].clone(),
        });
    }
    lti.check_stable()?;
    let (red, dv) = lti.eliminate_velocity_inputs();
    let k = (0..input).filter(|&j| lti.velocity_of[j].is_none()).count();
    let amp = o.amplitude;
    let n = red.n();
    let b: DVector<f64> = red.b.column(k) * amp;
    let c: DVector<f64> = red.c.row(output).transpose();
    let d0 = red.d[(output, k)] * amp;
    let yfinal = red.dc_gain()?[(output, k)] * amp;
    let yinit = 0.0;
    let mut notes: Vec<(String, String)> = Vec::new();
    if dv[(output, k)] != 0.0 {
        notes.push((
            "impulse".into(),
            format!(
                "`{}` reads the road velocity directly: it has a Dirac impulse of weight {} at t = 0 (the derivative of the step), not included in the figures",
                lti.outputs[output],
                fmt_g(dv[(output, k)] * amp)
            ),
        ));
    }
    // Time scales from the poles.
    let ev = red.eigenvalues();
    let slow = ev
        .iter()
        .map(|e| -e.0)
        .fold(f64::INFINITY, f64::min)
        .max(1e-12);
    let fast = ev
        .iter()
        .map(|e| e.0.hypot(e.1))
        .fold(0.0, f64::max)
        .max(slow);
    // A pole on the imaginary axis (an undamped mode) never decays: say so at once
    // rather than searching ever longer horizons for a settling that cannot come. On the
    // axis means a real part within the rounding of the eigenvalues (relative to the
    // model's own scales); a real part beyond it that is still below 1e-9 of the fastest
    // oscillation is a mode that decays, but over more than a billion of its periods:
    // said as such, with its damping ratio.
    let tol = red.eigen_tolerance();
    let ring = ev
        .iter()
        .filter(|e| e.1 != 0.0)
        .map(|e| e.0.hypot(e.1))
        .fold(0.0, f64::max);
    if let Some(e) = ev
        .iter()
        .find(|e| e.1 != 0.0 && (-e.0 <= tol || -e.0 <= 1e-9 * ring))
    {
        return Err(StepError::Marginal {
            hz: e.1.abs() / (2.0 * std::f64::consts::PI),
            re: e.0,
            im: e.1.abs(),
            undamped: -e.0 <= tol,
            output: lti.outputs[output].clone(),
        });
    }
    let mut horizon = 12.0 / slow;
    let span0 = yfinal - 0.0;
    for attempt in 0..8 {
        let dt = (0.3 / fast).min(horizon / 400.0).max(horizon / 400_000.0);
        let steps = (horizon / dt).ceil() as usize;
        let mut aug = DMatrix::zeros(n + 1, n + 1);
        aug.view_mut((0, 0), (n, n)).copy_from(&red.a);
        aug.view_mut((0, n), (n, 1)).copy_from(&b);
        let e = expm(&(&aug * dt)).map_err(|cause| LtiError::Exponential {
            what: format!(
                "the exact step response of `{}` (its sampling e^(A dt))",
                lti.outputs[output]
            ),
            dt,
            cause,
        })?;
        let phi = e.view((0, 0), (n, n)).into_owned();
        let gam: DVector<f64> = e.view((0, n), (n, 1)).column(0).into_owned();
        // The samples x_(k+1) = Phi x_k + gamma from rest, written straight into the
        // columns of `xs`, with y_k alongside (see `sample_run`).
        let mut data = Vec::with_capacity(n * (steps + 1));
        let mut ys: Vec<f64> = Vec::with_capacity(steps + 1);
        ys.push(d0);
        let x_max = by_size!(
            n,
            sample_run(
                phi.as_slice(),
                gam.as_slice(),
                c.as_slice(),
                d0,
                steps,
                &mut data,
                &mut ys
            )
        );
        let xs = DMatrix::from_vec(n, steps + 1, data);
        if !xs.as_slice().iter().all(|v| v.is_finite()) {
            return Err(StepError::Lti(LtiError::NonFinite(
                "the step response".into(),
            )));
        }
        let w = red.a.tr_mul(&c);
        let cb = c.dot(&b);
        let ex = Exact {
            aug,
            c: c.clone(),
            a: red.a.clone(),
            b: b.clone(),
            w,
            cb,
            d0,
            dt,
            xs,
        };
        let t_of = |k: usize| k as f64 * dt;
        // An output this input does not reach (e.g. roll after a symmetric step) is
        // rounding noise: report it as zero, not as a response that never settles.
        let c1: f64 = c.iter().map(|v| v.abs()).sum();
        let state_scale = (c1 * x_max).max(d0.abs());
        let y_scale = ys.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        if y_scale <= 1e-10 * state_scale || state_scale == 0.0 {
            let why = "the output does not respond to this input (zero to rounding)".to_string();
            let mut notes = notes;
            for m in [
                Metric::RiseTime,
                Metric::SettlingTime,
                Metric::SettlingTimePeakError,
                Metric::Overshoot,
                Metric::Undershoot,
                Metric::SettlingMin,
                Metric::SettlingMax,
            ] {
                notes.push((m.key().into(), why.clone()));
            }
            return Ok(StepInfo {
                rise_time: None,
                settling_time: None,
                settling_time_peak_error: None,
                overshoot: None,
                undershoot: None,
                peak: 0.0,
                peak_time: 0.0,
                steady_state: 0.0,
                settling_min: None,
                settling_max: None,
                notes,
                horizon,
            });
        }
        // Has it settled well before the end? Largest error in the last 30 %.
        let peak_err = ys
            .iter()
            .map(|y| (y - yfinal).abs())
            .fold((yinit - yfinal).abs(), f64::max);
        let tail = ys[steps * 7 / 10..]
            .iter()
            .map(|y| (y - yfinal).abs())
            .fold(0.0, f64::max);
        let ref_span = if span0.abs() > 1e-9 * peak_err {
            span0.abs()
        } else {
            peak_err
        };
        let need = 0.25 * o.settling_threshold * ref_span;
        if tail > need && attempt < 7 {
            horizon *= 2.0;
            continue;
        }
        if tail > need {
            return Err(StepError::NoSettling {
                output: lti.outputs[output].clone(),
                horizon,
            });
        }
        let yfun = |t: f64| ex.y(t);
        let ydfun = |t: f64| ex.yd(t);
        // Refined extremum of sign `s` (+1 max, -1 min) around sample k.
        let extremum = |k: usize, s: f64| -> (f64, f64) {
            if k == 0 {
                return (0.0, ys[0]);
            }
            if k == steps {
                return (t_of(k), ys[k]);
            }
            let (d_l, d_m, d_r) = (ex.yd_sample(k - 1), ex.yd_sample(k), ex.yd_sample(k + 1));
            let (a, fa, bb, fb) = if s * d_m >= 0.0 {
                (t_of(k), d_m, t_of(k + 1), d_r)
            } else {
                (t_of(k - 1), d_l, t_of(k), d_m)
            };
            if fa * fb > 0.0 {
                return (t_of(k), ys[k]);
            }
            let t = root(&ydfun, a, bb, fa, fb);
            let y = yfun(t);
            if s * y >= s * ys[k] {
                (t, y)
            } else {
                (t_of(k), ys[k])
            }
        };
        // The last largest and the last smallest sample from `from` on (ties resolved like
        // `Iterator::max_by`), in one pass of plain comparisons (the samples are finite).
        let arg_extremes = |from: usize| {
            let (mut kmax, mut kmin) = (from, from);
            let tail = ys.get(from..).unwrap_or(&[]);
            let (mut ymax, mut ymin) = (f64::NEG_INFINITY, f64::INFINITY);
            for (k, &y) in (from..).zip(tail) {
                if y >= ymax {
                    ymax = y;
                    kmax = k;
                }
                if y <= ymin {
                    ymin = y;
                    kmin = k;
                }
            }
            (kmax, kmin)
        };
        let (kmax, kmin) = arg_extremes(0);
        let (t_max, y_max) = extremum(kmax, 1.0);
        let (t_min, y_min) = extremum(kmin, -1.0);
        let (peak, peak_time) = if y_max.abs() >= y_min.abs() {
            (y_max.abs(), t_max)
        } else {
            (y_min.abs(), t_min)
        };
        let span = yfinal - yinit;
        let mut info = StepInfo::bare(peak, peak_time, yfinal, notes, horizon);
        // Settling against the peak error (defined unless the response is constant).
        let pe = ys
            .iter()
            .map(|y| (y - yfinal).abs())
            .fold((yinit - yfinal).abs(), f64::max)
            .max((y_max - yfinal).abs())
            .max((y_min - yfinal).abs());
        let settle = |band: f64| -> f64 {
            match (0..=steps).rev().find(|&k| (ys[k] - yfinal).abs() > band) {
                None => 0.0,
                Some(k) if k == steps => horizon,
                Some(k) => {
                    let f = |t: f64| (yfun(t) - yfinal).abs() - band;
                    root(
                        &f,
                        t_of(k),
                        t_of(k + 1),
                        (ys[k] - yfinal).abs() - band,
                        (ys[k + 1] - yfinal).abs() - band,
                    )
                }
            }
        };
        if pe > 0.0 {
            info.settling_time_peak_error = Some(settle(o.settling_threshold * pe));
        }
        let tiny = 1e-9 * peak.max(f64::MIN_POSITIVE);
        if span.abs() <= tiny {
            // Rounding of the DC gain: the final value is zero to working precision.
            info.final_value_zero();
            return Ok(info);
        }
        info.settling_time = Some(settle(o.settling_threshold * span.abs()));
        info.shoots(yinit, yfinal, y_max, y_min);
        // Rise: normalised response r(t) = (y - yinit)/span.
        let r = |y: f64| (y - yinit) / span;
        let hi_k = (0..=steps).find(|&k| r(ys[k]) >= hi);
        match hi_k {
            None => info.notes.push((
                "rise_time".into(),
                format!(
                    "the response never reaches {} % of its final value",
                    hi * 100.0
                ),
            )),
            Some(kh) => {
                let fh = |t: f64| r(yfun(t)) - hi;
                let t_hi = if kh == 0 {
                    0.0
                } else {
                    root(
                        &fh,
                        t_of(kh - 1),
                        t_of(kh),
                        r(ys[kh - 1]) - hi,
                        r(ys[kh]) - hi,
                    )
                };
                let t_lo = match (0..kh).rev().find(|&k| r(ys[k]) < lo) {
                    None => 0.0,
                    Some(kl) => {
                        let fl = |t: f64| r(yfun(t)) - lo;
                        root(
                            &fl,
                            t_of(kl),
                            t_of(kl + 1),
                            r(ys[kl]) - lo,
                            r(ys[kl + 1]) - lo,
                        )
                    }
                };
                info.rise_time = Some(t_hi - t_lo);
                // Extremes after the rise.
                let from = kh;
                let (kmax, kmin) = arg_extremes(from);
                let (_, smax) = extremum(kmax, 1.0);
                let (_, smin) = extremum(kmin, -1.0);
                let y_hi = yinit + hi * span;
                info.settling_max = Some(smax.max(y_hi));
                info.settling_min = Some(smin.min(y_hi));
            }
        }
        for v in [
            info.rise_time,
            info.settling_time,
            info.overshoot,
            info.undershoot,
            info.settling_min,
            info.settling_max,
            Some(info.peak),
            Some(info.peak_time),
        ]
        .into_iter()
        .flatten()
        {
            if !v.is_finite() {
                return Err(StepError::Lti(LtiError::NonFinite("a step metric".into())));
            }
        }
        return Ok(info);
    }
    Err(StepError::NoSettling {
        output: lti.outputs[output].clone(),
        horizon,
    })
}

/// Shortest readable form of a number (6 significant digits).
pub fn fmt_g(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-4..1e6).contains(&a) {
        let digits = 5 - a.log10().floor() as i32;
        let s = format!("{:.*}", digits.max(0) as usize, v);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.5e}")
    }
}

/// `v` and its unit (`0.1 m`), or `v` alone when the unit is empty.
pub fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        fmt_g(v)
    } else {
        format!("{} {unit}", fmt_g(v))
    }
}

/// Step metrics of a sampled response `y` at times `t` (from rest, `t[0] = 0`, the step
/// at `t = 0`), with the same definitions as [`stepinfo`]; crossings are interpolated
/// linearly between samples and extremes are the extreme samples, so the figures are as
/// fine as the sampling. For responses that have no exact solution to refine (a
/// nonlinear model's simulation). `yfinal` is the final value (the response must have
/// settled to it: the caller checks the tail, see [`tail_settled`]).
///
/// # Errors
/// Fewer than two samples, lengths that differ, bad options.
pub fn from_samples(
    t: &[f64],
    y: &[f64],
    yfinal: f64,
    o: &StepOptions,
) -> Result<StepInfo, StepError> {
    let (lo, hi) = o.rise_limits;
    if !((0.0..1.0).contains(&lo)
        && lo < hi
        && hi <= 1.0
        && o.settling_threshold > 0.0
        && o.settling_threshold < 1.0)
    {
        return Err(StepError::Limits);
    }
    if t.len() != y.len() || y.len() < 2 || y.iter().any(|v| !v.is_finite()) {
        return Err(StepError::Index);
    }
    let n = y.len();
    let yinit = 0.0;
    let horizon = t[n - 1];
    // Where the segment k..k+1 crosses level `v`, linearly.
    let cross = |k: usize, v: f64| -> f64 {
        let (y0, y1) = (y[k], y[k + 1]);
        if y1 == y0 {
            t[k]
        } else {
            t[k] + (v - y0) / (y1 - y0) * (t[k + 1] - t[k])
        }
    };
    let (mut kmax, mut kmin) = (0, 0);
    for k in 0..n {
        if y[k] >= y[kmax] {
            kmax = k;
        }
        if y[k] <= y[kmin] {
            kmin = k;
        }
    }
    // An interior extreme sample refined by the parabola through it and its neighbours
    // (uniform samples), which the true extreme is within O(dt^3) of.
    let vertex = |k: usize| -> (f64, f64) {
        if k == 0 || k + 1 >= n {
            return (t[k], y[k]);
        }
        let (a, b, c) = (y[k - 1], y[k], y[k + 1]);
        let den = a - 2.0 * b + c;
        if den == 0.0 {
            return (t[k], b);
        }
        let d = (0.5 * (a - c) / den).clamp(-0.5, 0.5);
        let h = t[k + 1] - t[k];
        (t[k] + d * h, b - 0.25 * (a - c) * d)
    };
    let (t_max, y_max) = vertex(kmax);
    let (t_min, y_min) = vertex(kmin);
    let (peak, peak_time) = if y_max.abs() >= y_min.abs() {
        (y_max.abs(), t_max)
    } else {
        (y_min.abs(), t_min)
    };
    let mut info = StepInfo::bare(peak, peak_time, yfinal, Vec::new(), horizon);
    // The last time |y - yfinal| leaves a band, interpolated on the edge it crosses.
    let settle = |band: f64| -> f64 {
        match (0..n).rev().find(|&k| (y[k] - yfinal).abs() > band) {
            None => 0.0,
            Some(k) if k + 1 == n => horizon,
            Some(k) => {
                let edge = if y[k] > yfinal {
                    yfinal + band
                } else {
                    yfinal - band
                };
                cross(k, edge)
            }
        }
    };
    let pe = y.iter().map(|v| (v - yfinal).abs()).fold(0.0, f64::max);
    if pe > 0.0 {
        info.settling_time_peak_error = Some(settle(o.settling_threshold * pe));
    }
    let span = yfinal - yinit;
    if span.abs() <= 1e-9 * peak.max(f64::MIN_POSITIVE) {
        info.final_value_zero();
        return Ok(info);
    }
    info.settling_time = Some(settle(o.settling_threshold * span.abs()));
    info.shoots(yinit, yfinal, y_max, y_min);
    let r = |v: f64| (v - yinit) / span;
    match (0..n).find(|&k| r(y[k]) >= hi) {
        None => info.notes.push((
            "rise_time".into(),
            format!(
                "the response never reaches {} % of its final value",
                hi * 100.0
            ),
        )),
        Some(kh) => {
            let t_hi = if kh == 0 {
                0.0
            } else {
                cross(kh - 1, yinit + hi * span)
            };
            let t_lo = match (0..kh).rev().find(|&k| r(y[k]) < lo) {
                None => 0.0,
                Some(kl) => cross(kl, yinit + lo * span),
            };
            info.rise_time = Some(t_hi - t_lo);
            let tail = &y[kh..];
            let smax = tail.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let smin = tail.iter().copied().fold(f64::INFINITY, f64::min);
            let y_hi = yinit + hi * span;
            info.settling_max = Some(smax.max(y_hi));
            info.settling_min = Some(smin.min(y_hi));
        }
    }
    Ok(info)
}

/// Whether the last `fraction` of a sampled response stays within a quarter of the
/// settling band around its last sample (the test [`stepinfo`] applies to its horizon).
pub fn tail_settled(y: &[f64], fraction: f64, threshold: f64) -> bool {
    let Some(&last) = y.last() else {
        return false;
    };
    let n = y.len();
    let from = n - ((n as f64 * fraction).ceil() as usize).clamp(1, n);
    let peak = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let reference = if last.abs() > 1e-9 * peak {
        last.abs()
    } else {
        peak
    };
    let tail = y[from..]
        .iter()
        .map(|v| (v - last).abs())
        .fold(0.0, f64::max);
    tail <= 0.25 * threshold * reference
}
