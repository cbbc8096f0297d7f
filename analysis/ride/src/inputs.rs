//! Every input driven by its own signal, and an initial state: what `sprung simulate`
//! builds from its `--road`, `--actuator` and `--x0` arguments, for a linear model
//! ([`simulate_linear`]) and a model with nonlinear elements ([`simulate_nonlinear`]).
//!
//! # Roads
//! A [`Drive`] holds at most one road for every road input not named (`--road SPEC`,
//! [`Drive::road`]): each such input reads its track of that profile delayed by its
//! distance behind the front-most input, as [`crate::sim::simulate_road`] does (and
//! gives the same numbers). A road input with its own profile (`--road NAME=SPEC`,
//! [`Drive::roads`]) reads it at `x = v t`, with no delay (shift it with `x0=`) and
//! no track (`track=` is refused there; a random road is its left track at `--seed`).
//! A named input takes its own profile whether or not a plain road is given, and the
//! plain road drives the others.
//!
//! A profile file is in distance, or in time when its header's first name is `t` or
//! `time` ([`crate::road::is_time_name`]); a profile in time is read at the speed,
//! `x = v t` ([`crate::road::RoadSpec::at_speed`]), so it is the height under the
//! input at time `t` (under the front-most input for a plain road: the others see it
//! delayed by their wheelbase).
//!
//! # Actuators
//! Each actuator input takes a force signal in time ([`Signal`]): a constant, a step, a
//! sine, a linear chirp, or a CSV time series `t,F` (linear between points, end values
//! held). [`Signal::parse`] reads the specs of [`SIGNAL_HELP`].
//!
//! # Undriven inputs
//! An input no signal drives is zero; [`Drive::undriven`] names them (the command says
//! so on stderr).
//!
//! # Initial state
//! [`Drive::x0`] is the state `[q; q']` at `t = 0-` in the order of the model's states
//! (empty: rest), for a nonlinear model the deviation from static equilibrium (the
//! conventions' coordinates); the inputs' values at `t = 0` act on it as on rest (a road
//! that starts raised under a damper is an edge at `t = 0`). [`Drive::set_state`] reads
//! `NAME=V` (a coordinate `xs` or its rate `xs'`), [`Drive::state_from_json`] the
//! `final_state` of an earlier run's JSON.

use std::path::{Path, PathBuf};

use crate::lti::{suggestion, Lti};
use crate::nonlinear::{self, NlError, NlMethod, NlResponse, Plant};
use crate::road::{Placement, Profile, Realise, RoadError, RoadSpec};
use crate::sim::{self, Response, RoadRun, SimError, MAX_VALUES};
use sprung_exact::fmt::num;

/// The signal specs of [`Signal::parse`], for messages and `simulate --help`.
pub const SIGNAL_HELP: &str = "V (a constant), step:V[,t0=T], sine:a=A,f=F[,t0=T], chirp:a=A,f0=F0,f1=F1[,t0=T][,t1=T1] (linear in frequency from f0 at t0 to f1 at t1, default the run's end; zero outside), file:PATH.csv (columns t,F; linear between points, end values held)";

/// A signal in time (an actuator's force, N, or any input's value).
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// The same value from `t = 0`.
    Constant(f64),
    /// Zero before `t0`, `value` from it.
    Step {
        /// The value after the step.
        value: f64,
        /// The step time, s.
        t0: f64,
    },
    /// `a sin(2 pi f (t - t0))` from `t0`, zero before.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency, Hz.
        frequency: f64,
        /// Start, s.
        t0: f64,
    },
    /// `a sin(2 pi (f0 s + (f1 - f0) s^2 / (2 T)))`, `s = t - t0`, on `0 <= s <= T`
    /// (`T = t1 - t0`), zero outside: the frequency rises linearly from `f0` to `f1`.
    Chirp {
        /// Amplitude.
        amplitude: f64,
        /// Start frequency, Hz.
        f0: f64,
        /// End frequency, Hz.
        f1: f64,
        /// Start, s.
        t0: f64,
        /// End, s (`None`: the run's end).
        t1: Option<f64>,
    },
    /// A time series, linear between points, end values held.
    Series {
        /// The file it was read from.
        path: PathBuf,
        /// Times, strictly increasing, s.
        t: Vec<f64>,
        /// Values.
        v: Vec<f64>,
    },
}

/// Why a drive cannot be built or run.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A signal spec that does not say a signal.
    #[error("--actuator `{spec}`: {problem}; expected {SIGNAL_HELP}")]
    Signal {
        /// The spec as written.
        spec: String,
        /// What is wrong.
        problem: String,
    },
    /// An argument that is not `NAME=...`.
    #[error("{flag} `{arg}`: expected NAME={what}")]
    Form {
        /// The flag.
        flag: &'static str,
        /// The argument.
        arg: String,
        /// What follows `=`.
        what: &'static str,
    },
    /// A name that is not an input (or state) of the model.
    #[error("{flag} {name}=...: the model has no {what} `{name}`; expected one of its {what}s: {list}{hint}")]
    Unknown {
        /// The flag.
        flag: &'static str,
        /// The name.
        name: String,
        /// What it should be (`road input`, `actuator`, `state`).
        what: &'static str,
        /// `; did you mean ...` or empty.
        hint: String,
        /// The names there are.
        list: String,
    },
    /// A name given to the wrong flag.
    #[error("{flag} {name}=...: `{name}` is {is}, expected {expected}; {instead}")]
    Misplaced {
        /// The flag.
        flag: &'static str,
        /// The name.
        name: String,
        /// What it is.
        is: &'static str,
        /// What the flag takes.
        expected: &'static str,
        /// What to write instead.
        instead: String,
    },
    /// A second plain `--road SPEC`, or one input given two signals (usage).
    #[error("{0}")]
    Twice(String),
    /// `track=` on the profile of one named road input.
    #[error("--road {name}={spec}: `track=` places a plain road on the model's tracks; expected a profile without `track=` (a named road input reads its own profile)")]
    NamedTrack {
        /// The input.
        name: String,
        /// The spec.
        spec: String,
    },
    /// A value of `--x0` that is not a finite number.
    #[error("--x0 {name}={value}: expected a finite number")]
    StateValue {
        /// The state.
        name: String,
        /// The text.
        value: String,
    },
    /// A run's JSON that cannot give an initial state.
    #[error("{}: {problem}; expected the JSON of `sprung simulate --format json` of this model (its `final_state` names every state)", path.display())]
    StateFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A run's JSON that is not JSON, at its place.
    #[error("{}:{line}:{col}: not JSON ({problem}); expected the JSON of `sprung simulate --format json`", path.display())]
    StateJson {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// The parser's message.
        problem: String,
    },
    /// From the road.
    #[error(transparent)]
    Road(#[from] RoadError),
    /// From the linear simulation.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// From the nonlinear simulation.
    #[error(transparent)]
    Nl(#[from] NlError),
}

impl InputError {
    /// Whether the error is one of usage (exit 2), not of the input's content.
    pub fn is_usage(&self) -> bool {
        matches!(self, InputError::Twice(_) | InputError::Form { .. })
    }
}

/// A finite number, or the problem.
fn number(key: &str, s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{key}`{}` is not a finite number", s.trim())),
    }
}

impl Signal {
    /// Parses a signal spec ([`SIGNAL_HELP`]).
    ///
    /// # Errors
    /// An unknown kind or key, a missing key, a bad number, an unreadable file.
    pub fn parse(spec: &str) -> Result<Signal, InputError> {
        let bad = |problem: String| InputError::Signal {
            spec: spec.to_string(),
            problem,
        };
        let s = spec.trim();
        if let Ok(v) = s.parse::<f64>() {
            return if v.is_finite() {
                Ok(Signal::Constant(v))
            } else {
                Err(bad(format!("`{s}` is not a finite number")))
            };
        }
        let (kind, rest) = s.split_once(':').unwrap_or((s, ""));
        let kind = kind.trim();
        if kind == "file" {
            let path = PathBuf::from(rest.trim());
            if rest.trim().is_empty() {
                return Err(bad("no path after `file:`".into()));
            }
            let t = crate::road::read_table(&path)?;
            if !t.in_time && has_header(&path) {
                return Err(bad(format!(
                    "{}: the header's first name is not `t` or `time`; a force is a signal in time",
                    path.display()
                )));
            }
            return Ok(Signal::Series {
                path,
                t: t.x,
                v: t.z,
            });
        }
        let keys: &[&str] = match kind {
            "const" | "constant" => &["", "v"],
            "step" => &["", "v", "t0"],
            "sine" => &["", "a", "f", "t0"],
            "chirp" => &["", "a", "f0", "f1", "t0", "t1"],
            _ => return Err(bad(format!("unknown kind `{kind}`"))),
        };
        let mut got: Vec<(&str, f64)> = Vec::new();
        for (i, item) in rest.split(',').enumerate() {
            let item = item.trim();
            if item.is_empty() && rest.trim().is_empty() {
                continue;
            }
            let (k, v) = match item.split_once('=') {
                Some((k, v)) => (k.trim(), v),
                None if i == 0 => ("", item),
                None => return Err(bad(format!("`{item}` is not key=value"))),
            };
            let k = if k == "v" || k == "value" { "" } else { k };
            if !keys.contains(&k) {
                return Err(bad(format!("`{kind}` takes no key `{k}`")));
            }
            if got.iter().any(|(g, _)| *g == k) {
                return Err(bad(format!("key `{k}` given twice")));
            }
            got.push((k, number("", v).map_err(&bad)?));
        }
        let get = |k: &str| got.iter().find(|(g, _)| *g == k).map(|g| g.1);
        let need = |k: &str| {
            get(k).ok_or_else(|| {
                bad(format!(
                    "missing {}",
                    if k.is_empty() {
                        "the value".to_string()
                    } else {
                        format!("`{k}=`")
                    }
                ))
            })
        };
        let t0 = get("t0").unwrap_or(0.0);
        if t0 < 0.0 {
            return Err(bad(format!("t0={} is before the run's start", num(t0))));
        }
        Ok(match kind {
            "const" | "constant" => Signal::Constant(need("")?),
            "step" => Signal::Step {
                value: need("")?,
                t0,
            },
            "sine" => {
                let amplitude = get("a")
                    .or(get(""))
                    .ok_or_else(|| bad("missing `a=`".into()))?;
                let frequency = need("f")?;
                if frequency < 0.0 {
                    return Err(bad("f= is negative".into()));
                }
                Signal::Sine {
                    amplitude,
                    frequency,
                    t0,
                }
            }
            _ => {
                let amplitude = get("a")
                    .or(get(""))
                    .ok_or_else(|| bad("missing `a=`".into()))?;
                let (f0, f1) = (need("f0")?, need("f1")?);
                if f0 < 0.0 || f1 < 0.0 {
                    return Err(bad("a frequency is negative".into()));
                }
                let t1 = get("t1");
                if let Some(t1) = t1 {
                    if t1 <= t0 {
                        return Err(bad(format!("t1={} is not after t0={}", num(t1), num(t0))));
                    }
                }
                Signal::Chirp {
                    amplitude,
                    f0,
                    f1,
                    t0,
                    t1,
                }
            }
        })
    }

    /// The value and its rate at `t` of a run ending at `t_end` (the default end of a
    /// chirp).
    pub fn eval(&self, t: f64, t_end: f64) -> (f64, f64) {
        use std::f64::consts::TAU;
        match self {
            Signal::Constant(c) => (*c, 0.0),
            Signal::Step { value, t0 } => (if t >= *t0 { *value } else { 0.0 }, 0.0),
            Signal::Sine {
                amplitude,
                frequency,
                t0,
            } => {
                let s = t - t0;
                if s < 0.0 {
                    return (0.0, 0.0);
                }
                let w = TAU * frequency;
                (amplitude * (w * s).sin(), amplitude * w * (w * s).cos())
            }
            Signal::Chirp {
                amplitude,
                f0,
                f1,
                t0,
                t1,
            } => {
                let len = t1.unwrap_or(t_end) - t0;
                let s = t - t0;
                if s < 0.0 || s > len || len <= 0.0 {
                    return (0.0, 0.0);
                }
                let k = (f1 - f0) / len;
                let phase = TAU * (f0 * s + 0.5 * k * s * s);
                let freq = f0 + k * s;
                (
                    amplitude * phase.sin(),
                    amplitude * TAU * freq * phase.cos(),
                )
            }
            Signal::Series { t: ts, v, .. } => {
                let n = ts.len();
                if t <= ts[0] {
                    return (v[0], 0.0);
                }
                if t >= ts[n - 1] {
                    return (v[n - 1], 0.0);
                }
                let i = ts.partition_point(|&p| p <= t).saturating_sub(1).min(n - 2);
                let slope = (v[i + 1] - v[i]) / (ts[i + 1] - ts[i]);
                (v[i] + slope * (t - ts[i]), slope)
            }
        }
    }

    /// The times in `(0, t_end)` where the signal is not smooth.
    pub fn breakpoints(&self, t_end: f64) -> Vec<f64> {
        let v = match self {
            Signal::Constant(_) => vec![],
            Signal::Step { t0, .. } | Signal::Sine { t0, .. } => vec![*t0],
            Signal::Chirp { t0, t1, .. } => vec![*t0, t1.unwrap_or(t_end)],
            Signal::Series { t, .. } => t.clone(),
        };
        v.into_iter().filter(|&t| t > 0.0 && t < t_end).collect()
    }
}

/// Whether a profile file's first data line is a header (read again for the message of
/// a force file whose header does not say time).
fn has_header(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|s| {
            s.trim_start_matches('\u{feff}')
                .lines()
                .map(str::trim)
                .find(|l| !l.is_empty() && !l.starts_with('#'))
                .map(|l| {
                    l.split([',', ';', '\t'])
                        .next()
                        .is_some_and(|f| f.trim().parse::<f64>().is_err())
                })
        })
        .unwrap_or(false)
}

/// The inputs a model's signals can drive: its road inputs, then its actuators (the
/// inputs of its state space that are not road velocities, in their order), and its
/// states.
#[derive(Clone, Debug, PartialEq)]
pub struct InputNames {
    /// Road inputs (road displacements), in input order.
    pub roads: Vec<String>,
    /// Actuator inputs (forces), in input order.
    pub actuators: Vec<String>,
    /// State names `[q; q']`.
    pub states: Vec<String>,
}

impl InputNames {
    /// The names of a state space whose first `roads` inputs are road displacements.
    pub fn of(lti: &Lti, roads: usize) -> InputNames {
        let src: Vec<String> = lti
            .inputs
            .iter()
            .zip(&lti.velocity_of)
            .filter(|(_, v)| v.is_none())
            .map(|(n, _)| n.clone())
            .collect();
        let roads = roads.min(src.len());
        InputNames {
            roads: src[..roads].to_vec(),
            actuators: src[roads..].to_vec(),
            states: lti.states.clone(),
        }
    }
}

/// Every input's signal and the initial state of a run (module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drive {
    /// The road under every road input not in `roads`, with the wheelbase delay and the
    /// tracks (`--road SPEC`).
    pub road: Option<RoadSpec>,
    /// Road inputs with their own profile: (index among the road inputs, profile), read
    /// at `x = v t` (`--road NAME=SPEC`).
    pub roads: Vec<(usize, RoadSpec)>,
    /// Actuator forces: (index among the actuators, signal) (`--actuator NAME=SIGNAL`).
    pub forces: Vec<(usize, Signal)>,
    /// The state at `t = 0-` (`[q; q']`; empty: rest).
    pub x0: Vec<f64>,
}

/// `NAME=REST` when the text before the first `=` is a name (letters, digits, `_`, a
/// trailing `'`), else `None`.
fn named(arg: &str) -> Option<(&str, &str)> {
    let (n, rest) = arg.split_once('=')?;
    let n = n.trim();
    let base = n.trim_end_matches('\'');
    (!base.is_empty()
        && base.chars().all(|c| c.is_alphanumeric() || c == '_')
        && base.chars().next().is_some_and(|c| !c.is_ascii_digit()))
    .then_some((n, rest))
}

/// The message's list of names.
fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The two kinds of named input a drive gives a signal: road inputs (`--road NAME=SPEC`)
/// and actuators (`--actuator NAME=SIGNAL`), each the other's misplaced name.
#[derive(Clone, Copy)]
enum Kind {
    Road,
    Actuator,
}

impl Kind {
    /// Its flag, what it names, what one signal of it is, its `NAME=` form.
    fn words(self) -> (&'static str, &'static str, &'static str, &'static str) {
        match self {
            Kind::Road => ("--road", "road input", "profiles", "SPEC"),
            Kind::Actuator => ("--actuator", "actuator", "signals", "SIGNAL"),
        }
    }

    /// Its names, and the other kind's.
    fn names(self, names: &InputNames) -> (&[String], &[String]) {
        match self {
            Kind::Road => (&names.roads, &names.actuators),
            Kind::Actuator => (&names.actuators, &names.roads),
        }
    }

    /// The index of `name` among this kind's inputs, not one of `given` already.
    ///
    /// # Errors
    /// The other kind's name ([`InputError::Misplaced`]), an unknown one with a
    /// suggestion, a name given twice.
    fn resolve(
        self,
        name: &str,
        names: &InputNames,
        mut given: impl Iterator<Item = usize>,
    ) -> Result<usize, InputError> {
        let (flag, what, signals, form) = self.words();
        let (own, other) = self.names(names);
        let Some(i) = own.iter().position(|n| n == name) else {
            if other.iter().any(|n| n == name) {
                let (is, expected, instead) = match self {
                    Kind::Road => (
                        "an actuator",
                        "a road input",
                        format!("drive it with --actuator {name}=SIGNAL"),
                    ),
                    Kind::Actuator => (
                        "a road input",
                        "an actuator",
                        format!("give it a profile with --road {name}=SPEC"),
                    ),
                };
                return Err(InputError::Misplaced {
                    flag,
                    name: name.into(),
                    is,
                    expected,
                    instead,
                });
            }
            return Err(InputError::Unknown {
                flag,
                name: name.into(),
                what,
                hint: suggestion(name, own),
                list: list(own),
            });
        };
        if given.any(|j| j == i) {
            return Err(InputError::Twice(format!(
                "{flag} {name}=...: {what} `{name}` is given two {signals}; expected one {flag} {name}={form}"
            )));
        }
        Ok(i)
    }
}

impl Drive {
    /// Adds one `--road` argument: `SPEC` (the road of every input not named; at most
    /// once) or `NAME=SPEC` (road input `NAME`'s own profile; once per input).
    ///
    /// # Errors
    /// A bad spec, an unknown or misplaced name, a second plain road or a name twice
    /// ([`InputError::is_usage`]), `track=` on a named profile.
    pub fn add_road(&mut self, arg: &str, names: &InputNames) -> Result<(), InputError> {
        let Some((name, spec)) = named(arg) else {
            if let Some(r) = &self.road {
                return Err(InputError::Twice(format!(
                    "--road {arg}: a second road for every input (the first is `{}`); expected at most one plain --road SPEC, and --road NAME=SPEC for each road input with its own profile",
                    r.text
                )));
            }
            self.road = Some(crate::road::parse(arg)?);
            return Ok(());
        };
        let i = Kind::Road.resolve(name, names, self.roads.iter().map(|(j, _)| *j))?;
        let r = crate::road::parse(spec)?;
        if r.side != crate::road::Side::Both {
            return Err(InputError::NamedTrack {
                name: name.into(),
                spec: spec.into(),
            });
        }
        self.roads.push((i, r));
        Ok(())
    }

    /// Adds one `--actuator NAME=SIGNAL` ([`Signal::parse`]).
    ///
    /// # Errors
    /// Not `NAME=SIGNAL` (usage), an unknown or misplaced name, a name twice (usage), a
    /// bad signal.
    pub fn add_force(&mut self, arg: &str, names: &InputNames) -> Result<(), InputError> {
        let Some((name, spec)) = named(arg) else {
            return Err(InputError::Form {
                flag: "--actuator",
                arg: arg.into(),
                what: "SIGNAL, NAME an actuator of the model",
            });
        };
        let i = Kind::Actuator.resolve(name, names, self.forces.iter().map(|(j, _)| *j))?;
        let s = Signal::parse(spec).map_err(|e| match e {
            InputError::Signal { problem, .. } => InputError::Signal {
                spec: arg.into(),
                problem,
            },
            e => e,
        })?;
        self.forces.push((i, s));
        Ok(())
    }

    /// Adds one `--x0` argument: `NAME=V` ([`Drive::set_state`]) or the path of a run's
    /// JSON ([`Drive::state_from_json`]); later arguments override earlier ones.
    ///
    /// # Errors
    /// As those two.
    pub fn add_state(&mut self, arg: &str, names: &InputNames) -> Result<(), InputError> {
        if named(arg).is_some() {
            self.set_state(arg, names)
        } else {
            let keep = std::mem::take(&mut self.x0);
            let r = self.state_from_json(Path::new(arg), names);
            if r.is_err() {
                self.x0 = keep;
            }
            r
        }
    }

    /// Sets one state of `--x0 NAME=V` (a coordinate or its rate `NAME'`); the others
    /// stay as they are (zero from rest).
    ///
    /// # Errors
    /// Not `NAME=V` (usage), an unknown state, a value that is not a finite number.
    pub fn set_state(&mut self, arg: &str, names: &InputNames) -> Result<(), InputError> {
        let Some((name, value)) = named(arg) else {
            return Err(InputError::Form {
                flag: "--x0",
                arg: arg.into(),
                what:
                    "V (NAME a state: a coordinate or its rate NAME'), or the path of a run's JSON",
            });
        };
        let Some(i) = names.states.iter().position(|n| n == name) else {
            return Err(InputError::Unknown {
                flag: "--x0",
                name: name.into(),
                what: "state",
                hint: suggestion(name, &names.states),
                list: list(&names.states),
            });
        };
        let v = value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| InputError::StateValue {
                name: name.into(),
                value: value.into(),
            })?;
        if self.x0.is_empty() {
            self.x0 = vec![0.0; names.states.len()];
        }
        self.x0[i] = v;
        Ok(())
    }

    /// Sets the whole state from the `final_state` of a run's JSON (`sprung simulate
    /// --format json`, docs/json.md): every state of the model by name.
    ///
    /// # Errors
    /// A file that cannot be read or is not that JSON, a state missing or unknown.
    pub fn state_from_json(&mut self, path: &Path, names: &InputNames) -> Result<(), InputError> {
        let fail = |problem: String| InputError::StateFile {
            path: path.to_path_buf(),
            problem,
        };
        let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read it ({e})")))?;
        if !meta.is_file() {
            return Err(fail("is not a regular file".into()));
        }
        if meta.len() > crate::road::MAX_PROFILE_BYTES {
            return Err(fail(format!("{} bytes, more than 256 MiB", meta.len())));
        }
        let text =
            std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read it ({e})")))?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| InputError::StateJson {
                path: path.to_path_buf(),
                line: e.line(),
                col: e.column().max(1),
                problem: e.to_string(),
            })?;
        let Some(fs) = v.get("final_state").and_then(|f| f.as_object()) else {
            return Err(fail("no `final_state` object".into()));
        };
        let mut x = vec![0.0; names.states.len()];
        for (k, val) in fs {
            let Some(i) = names.states.iter().position(|n| n == k) else {
                return Err(fail(format!(
                    "`final_state` has `{k}`, not a state of this model{}",
                    suggestion(k, &names.states)
                )));
            };
            x[i] = val
                .as_f64()
                .filter(|v| v.is_finite())
                .ok_or_else(|| fail(format!("`final_state.{k}` is not a finite number")))?;
        }
        if let Some(m) = names.states.iter().find(|n| !fs.contains_key(n.as_str())) {
            return Err(fail(format!("`final_state` has no `{m}`")));
        }
        self.x0 = x;
        Ok(())
    }

    /// The inputs no signal drives (zero in the run): road inputs when there is no plain
    /// road and no profile of their own, then actuators without a force.
    pub fn undriven(&self, names: &InputNames) -> Vec<String> {
        let mut out = Vec::new();
        if self.road.is_none() {
            for (i, n) in names.roads.iter().enumerate() {
                if !self.roads.iter().any(|(j, _)| *j == i) {
                    out.push(n.clone());
                }
            }
        }
        for (i, n) in names.actuators.iter().enumerate() {
            if !self.forces.iter().any(|(j, _)| *j == i) {
                out.push(n.clone());
            }
        }
        out
    }

    /// Whether any road input reads a profile (then the speed must be valid).
    fn has_road(&self) -> bool {
        self.road.is_some() || !self.roads.is_empty()
    }

    /// Each source's signal over the run (sources: the road inputs of `place`, then the
    /// actuators).
    fn sources(&self, place: &Placement, m: usize, run: &RoadRun) -> Result<Vec<Src>, InputError> {
        let v = run.speed;
        let nr = place.delay.len();
        if self.has_road() && !(v > 0.0 && v.is_finite()) {
            return Err(SimError::Speed(v).into());
        }
        let dt = run.grid.dt;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimError::Step(dt).into());
        }
        let steps = (run.grid.duration / dt).round();
        if !(steps >= 1.0 && steps * (m.max(1) as f64) < MAX_VALUES as f64) {
            return Err(SimError::Steps {
                duration: run.grid.duration,
                dt,
                steps,
                max: MAX_VALUES,
            }
            .into());
        }
        let wheelbase = place.delay.iter().copied().fold(0.0, f64::max);
        let realise = |length: f64| Realise {
            seed: run.seed,
            tracks: run.tracks,
            dx: v * dt,
            length,
        };
        let plain = match &self.road {
            Some(r) => Some(
                r.at_speed(v)?
                    .realise(&realise(v * run.grid.duration + wheelbase))?,
            ),
            None => None,
        };
        let mut out = Vec::with_capacity(m);
        for i in 0..m {
            if i < nr {
                if let Some((_, spec)) = self.roads.iter().find(|(j, _)| *j == i) {
                    let tp = spec.at_speed(v)?.realise(&realise(v * run.grid.duration))?;
                    out.push(Src::Road {
                        profile: tp.left,
                        delay: 0.0,
                    });
                } else if let Some(tp) = &plain {
                    out.push(Src::Road {
                        profile: place.profile(tp, i).clone(),
                        delay: place.delay[i],
                    });
                } else {
                    out.push(Src::Zero);
                }
            } else {
                match self.forces.iter().find(|(j, _)| *j == i - nr) {
                    Some((_, s)) => out.push(Src::Time(s.clone())),
                    None => out.push(Src::Zero),
                }
            }
        }
        Ok(out)
    }
}

/// The value of every input a signal drives, sampled on the run's grid (columns named
/// as the inputs, road heights in m then forces in N), for plots and checks; the
/// undriven inputs are left out.
///
/// # Errors
/// As [`simulate_linear`]'s realisation of the roads.
pub fn input_signals(
    place: &Placement,
    drive: &Drive,
    names: &InputNames,
    run: &RoadRun,
) -> Result<Response, InputError> {
    let m = names.roads.len() + names.actuators.len();
    let src = drive.sources(place, m, run)?;
    let (v, dt) = (run.speed, run.grid.dt);
    let steps = (run.grid.duration / dt).round() as usize;
    let t_end = steps as f64 * dt;
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let mut out = Response {
        t: t.clone(),
        names: vec![],
        units: vec![],
        y: vec![],
    };
    for (i, s) in src.iter().enumerate() {
        let (name, unit) = if i < names.roads.len() {
            (&names.roads[i], "m")
        } else {
            (&names.actuators[i - names.roads.len()], "N")
        };
        let y = match s {
            Src::Zero => continue,
            Src::Road { profile, delay } => profile.sample(-delay, v * dt, steps + 1),
            Src::Time(sig) => t.iter().map(|&tk| sig.eval(tk, t_end).0).collect(),
        };
        out.names.push(name.clone());
        out.units.push(unit.into());
        out.y.push(y);
    }
    Ok(out)
}

/// One source's signal over a run.
#[derive(Clone, Debug)]
enum Src {
    Zero,
    /// A profile read at `x = v t - delay`.
    Road {
        profile: Profile,
        delay: f64,
    },
    Time(Signal),
}

/// A linear run: the samples and the final state.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearRun {
    /// The sampled outputs.
    pub response: Response,
    /// The physical state at the last sample (`[q; q']`).
    pub final_state: Vec<f64>,
}

/// Simulates a state space under a [`Drive`] (its road inputs, the first inputs, placed
/// by `place`) on `run.grid` (ZOH, FOH or RK4, [`crate::sim::simulate`]): each road input
/// sampled as [`crate::sim::simulate_road`] samples it (the same numbers for a plain
/// road from rest), each force signal read at the times the method reads its inputs.
///
/// # Errors
/// As [`crate::sim::simulate_from`], plus a bad speed for a road and road realisation
/// errors.
pub fn simulate_linear(
    lti: &Lti,
    place: &Placement,
    drive: &Drive,
    outputs: &[usize],
    run: &RoadRun,
) -> Result<LinearRun, InputError> {
    let m = lti.velocity_of.iter().filter(|v| v.is_none()).count();
    let src = drive.sources(place, m, run)?;
    let v = run.speed;
    let dt = run.grid.dt;
    let steps = (run.grid.duration / dt).round() as usize;
    let t_end = steps as f64 * dt;
    // Heights on a half-step grid (what ZOH, FOH and RK4 read); rates only where an
    // output reads a road velocity.
    let half = 0.5 * dt;
    let count = 2 * steps + 1;
    let rates = lti.has_velocity_inputs();
    let tables: Vec<Option<(Vec<f64>, Vec<f64>)>> = src
        .iter()
        .map(|s| match s {
            Src::Road { profile, delay } => Some(if rates {
                let (_, d) = profile.sample_with_slope(-delay, v * half, count);
                let h2 = profile.sample(-delay, v * half, count);
                (h2, d.into_iter().map(|x| v * x).collect())
            } else {
                (profile.sample(-delay, v * half, count), Vec::new())
            }),
            _ => None,
        })
        .collect();
    let u = |t: f64, val: &mut [f64], rate: &mut [f64]| {
        let k = ((t / half).round().max(0.0) as usize).min(count - 1);
        for (i, s) in src.iter().enumerate() {
            let (a, b) = match (s, &tables[i]) {
                (_, Some((h, r))) => (h[k], r.get(k).copied().unwrap_or(0.0)),
                (Src::Time(sig), _) => sig.eval(t, t_end),
                _ => (0.0, 0.0),
            };
            val[i] = a;
            rate[i] = b;
        }
    };
    let (response, final_state) = sim::simulate_from(lti, &drive.x0, &u, outputs, &run.grid)?;
    Ok(LinearRun {
        response,
        final_state,
    })
}

/// Simulates a nonlinear plant under a [`Drive`] ([`nonlinear::simulate_from`]): each
/// road read directly at every stage time, every edge of every input's profile and
/// signal a breakpoint; `run.grid.method` is ignored in favour of `method`.
///
/// # Errors
/// As [`nonlinear::simulate_from`], plus a bad speed for a road and road realisation
/// errors.
pub fn simulate_nonlinear(
    plant: &Plant,
    place: &Placement,
    drive: &Drive,
    outputs: &[usize],
    run: &RoadRun,
    method: NlMethod,
    extremes: bool,
) -> Result<NlResponse, InputError> {
    let m = plant.source_count();
    let src = drive.sources(place, m, run)?;
    let v = run.speed;
    let dt = run.grid.dt;
    let steps = (run.grid.duration / dt).round();
    let t_end = steps * dt;
    let mut breaks = Vec::new();
    for s in &src {
        match s {
            Src::Road { profile, delay } => {
                for x in profile.breakpoints(-delay, v * t_end - delay) {
                    breaks.push((x + delay) / v);
                }
            }
            Src::Time(sig) => breaks.extend(sig.breakpoints(t_end)),
            Src::Zero => {}
        }
    }
    breaks.retain(|&t| t > 0.0 && t < t_end);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let u = |t: f64, val: &mut [f64], rate: &mut [f64]| {
        for (i, s) in src.iter().enumerate() {
            let (a, b) = match s {
                Src::Road { profile, delay } => {
                    let (h, sl) = profile.eval(v * t - delay);
                    (h, sl * v)
                }
                Src::Time(sig) => sig.eval(t, t_end),
                Src::Zero => (0.0, 0.0),
            };
            val[i] = a;
            rate[i] = b;
        }
    };
    Ok(nonlinear::simulate_from(
        plant,
        &drive.x0,
        &u,
        &breaks,
        outputs,
        dt,
        run.grid.duration,
        method,
        extremes,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_parse_and_evaluate() {
        assert_eq!(Signal::parse("250").unwrap(), Signal::Constant(250.0));
        let s = Signal::parse("step:100,t0=0.5").unwrap();
        assert_eq!(s.eval(0.4, 1.0), (0.0, 0.0));
        assert_eq!(s.eval(0.5, 1.0), (100.0, 0.0));
        assert_eq!(s.breakpoints(1.0), vec![0.5]);
        let s = Signal::parse("sine:a=2,f=0.25").unwrap();
        let (y, r) = s.eval(1.0, 10.0);
        assert!((y - 2.0).abs() < 1e-15 && r.abs() < 1e-12, "{y} {r}");
        // A chirp from 1 Hz to 3 Hz over 2 s: its phase 2 pi (s + s^2/2).
        let s = Signal::parse("chirp:a=1,f0=1,f1=3,t1=2").unwrap();
        let t = 0.7f64;
        let ph = std::f64::consts::TAU * (t + 0.5 * t * t);
        let (y, r) = s.eval(t, 5.0);
        assert!((y - ph.sin()).abs() < 1e-15);
        assert!((r - std::f64::consts::TAU * (1.0 + t) * ph.cos()).abs() < 1e-12);
        assert_eq!(s.eval(2.5, 5.0), (0.0, 0.0));
        // The rate is the derivative of the value.
        let h = 1e-6;
        let fd = (s.eval(t + h, 5.0).0 - s.eval(t - h, 5.0).0) / (2.0 * h);
        assert!((fd - r).abs() < 1e-6 * r.abs().max(1.0));
        for (bad, says) in [
            ("wobble:1", "unknown kind `wobble`"),
            ("sine:a=1", "missing `f=`"),
            ("step:t0=1", "missing the value"),
            ("step:1,t0=-1", "before the run's start"),
            ("chirp:a=1,f0=1,f1=2,t0=2,t1=1", "is not after"),
            ("sine:a=1,f=2,q=3", "takes no key `q`"),
            ("step:x", "`x` is not a finite number"),
            ("nan", "not a finite number"),
        ] {
            let e = Signal::parse(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn names_are_resolved_with_suggestions_and_usage_errors() {
        let names = InputNames {
            roads: vec!["y1".into(), "y2".into()],
            actuators: vec!["u".into()],
            states: vec!["x".into(), "x'".into()],
        };
        let mut d = Drive::default();
        d.add_road("y2=step:0.1", &names).unwrap();
        d.add_road("irc", &names).unwrap();
        assert_eq!(d.roads[0].0, 1);
        assert!(d.add_road("step:0.2", &names).unwrap_err().is_usage());
        assert!(d.add_road("y2=irc", &names).unwrap_err().is_usage());
        let e = d.add_road("Y1=irc", &names).unwrap_err();
        assert!(!e.is_usage());
        assert!(e.to_string().contains("did you mean `y1`"), "{e}");
        let e = d.add_road("u=irc", &names).unwrap_err().to_string();
        assert!(e.contains("--actuator u=SIGNAL"), "{e}");
        let e = d.add_road("y1=step:0.1,track=left", &names).unwrap_err();
        assert!(matches!(e, InputError::NamedTrack { .. }), "{e}");
        assert!(d.add_force("100", &names).unwrap_err().is_usage());
        let e = d.add_force("y1=100", &names).unwrap_err().to_string();
        assert!(e.contains("--road y1=SPEC"), "{e}");
        d.add_force("u=step:50", &names).unwrap();
        assert_eq!(d.undriven(&names), Vec::<String>::new());
        let d2 = Drive {
            roads: d.roads.clone(),
            ..Drive::default()
        };
        assert_eq!(d2.undriven(&names), vec!["y1".to_string(), "u".to_string()]);
        d.set_state("x'=0.5", &names).unwrap();
        assert_eq!(d.x0, vec![0.0, 0.5]);
        let e = d.set_state("xx=1", &names).unwrap_err().to_string();
        assert!(e.contains("did you mean `x`"), "{e}");
        let e = d.set_state("x=abc", &names).unwrap_err().to_string();
        assert!(e.contains("expected a finite number"), "{e}");
    }
}
