//! Road profiles: deterministic obstacles, ISO 8608 random roads, measured profiles, and
//! how a moving vehicle sees them.
//!
//! A bump and an ISO 8608 class C road, realised and sampled:
//!
//! ```
//! use sprung_road::{parse, Realise};
//! let bump = parse("bump:h=0.1,l=3.7,x0=1").unwrap().realise(&Realise::default()).unwrap();
//! let (crest, _slope) = bump.left.eval(1.0 + 3.7 / 2.0);
//! assert!((crest - 0.1).abs() < 1e-12);
//! assert_eq!(bump.left.eval(0.5).0, 0.0);
//!
//! // The same seed gives the same road, bit for bit; its r.m.s. is a few millimetres.
//! let spec = parse("iso8608:C").unwrap();
//! let a = spec.realise(&Realise { seed: 7, ..Realise::default() }).unwrap();
//! let b = spec.realise(&Realise { seed: 7, ..Realise::default() }).unwrap();
//! let z = a.left.sample(0.0, 0.05, 4000);
//! assert_eq!(z, b.left.sample(0.0, 0.05, 4000));
//! let rms = (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
//! assert!(rms > 1e-3 && rms < 2e-2, "{rms}");
//! ```
//!
//! # Specs (`sprung road SPEC`, `sprung simulate --road SPEC`)
//! A spec is `KIND` or `KIND:ARGS`, with `ARGS` a comma list of `key=value` (a bare first
//! value is the height). Lengths in m. Every obstacle starts at `x0` (default 0) and is
//! zero before it. `track=left|right|both` (default both) puts it on one wheel track only.
//!
//! | spec | profile |
//! |---|---|
//! | `step:H` or `step:h=H,x0=X` | `H` for `x >= x0` |
//! | `cleat:h=H,l=L` (also `pulse:`, `rect:`) | rectangular cleat, `H` on `x0 <= x < x0 + L` (thesis eq. 4.1) |
//! | `halfsine:h=H,l=L` | `H sin(pi s/L)` on `0 <= s <= L`, `s = x - x0` |
//! | `harmonic:h=H,l=L` (also `cosine:`) | `(H/2)(1 - cos(2 pi s/L))` |
//! | `bump:h=H,l=L[,shape=circular\|harmonic\|halfsine\|cycloidal]` | a bump, circular by default: the arc of radius `R = (L^2/4 + H^2)/(2H)` through the ends and the crest |
//! | `cycloidal:h=H,l=L` | `H (2s/L - sin(4 pi s/L)/(2 pi))` rising to the crest at `L/2`, mirrored after |
//! | `irc` | the IRC:99-1988 speed breaker, `bump:h=0.1,l=3.7` (circular, R ≈ 17 m) |
//! | `pothole:d=D,l=L[,shape=cleat\|harmonic]` | a negative cleat (default) or harmonic dip of depth `D` |
//! | `sine:a=A,wl=W` | `A sin(2 pi s/W)` for `x >= x0` |
//! | `bumps:n=N,spacing=S,h=H,l=L[,shape=...]` | `N` equal bumps, their starts `S` apart |
//! | `iso8608:C[,nmin=0.011,nmax=2.83,length=L,nc=0.1]` | ISO 8608 random road, class A-H (see below) |
//! | `file:PATH.csv` | measured profile, columns `x,z` (header optional), linear between points, end values held |
//!
//! # ISO 8608 random roads
//! Harmonic superposition (Agostinacchio et al. 2014, eq. 8) at the class *mean*
//! one-sided displacement PSD `Gd(n) = Gd(n0) (n/n0)^-2`, `n0 = 0.1` cycle/m,
//! `Gd(n0) = 16, 64, 256, ... 262144 e-6 m^3` for A..H:
//! `z(x) = sum_i sqrt(2 Gd(n_i) dn) cos(2 pi n_i x + phi_i)`, `n_i = i dn`, `dn = 1/length`,
//! for `nmin <= n_i <= nmax` (default band 0.011-2.83 cycle/m, length 250 m, or longer
//! when the run needs it: the profile repeats after `length`). Phases are uniform, drawn
//! from the workspace's seeded SplitMix64 generator (`exact::rng`, written by hand
//! because a random crate's streams are not promised stable across versions and profiles
//! must be reproducible from `--seed` forever). Harmonics at or above the Nyquist wavenumber `1/(2 dx)` of
//! the sampling are dropped, so there is no aliasing. The first `TAPER` metres are faded
//! in by a half-cosine so that a vehicle at rest does not start on a step.
//!
//! Sampling a run evaluates the sum at every step: by rotating phasors for short runs, and
//! for long ones (a thousand harmonics times tens of thousands of samples) by the chirp-z
//! transform, one convolution done with `rustfft` (the FFT crate; an FFT is not worth
//! writing by hand), which agrees with the direct sum to about 1e-10 of the amplitude.
//!
//! # Tracks
//! Left (road `y > 0`), right (`y < 0`) and centre (`y = 0`, read as the left track).
//! [`Tracks::Identical`]: both tracks the same profile (no roll input).
//! [`Tracks::Independent`]: for random roads, independent phases on the right track
//! (deterministic obstacles are the same on both unless `track=` says otherwise).
//! [`Tracks::Coherent`]: each right-track harmonic is `sqrt(g) * (left harmonic) +
//! sqrt(1 - g) * (independent harmonic)` with squared coherence
//! `g(n) = nc^2/(nc^2 + n^2)` (`nc` = 0.1 cycle/m by default, key `nc=`): the tracks agree
//! at long wavelengths and decorrelate at short ones, while each keeps the class PSD. (A
//! public implementation weights the shared part by `1 - g` instead, which makes short
//! waves the coherent ones; that is the opposite of measured roads, so it is not used.)
//!
//! # Moving vehicle
//! At speed `v` the road under the front-most input is `z(v t)`; an input at
//! longitudinal position `x_i` sees it delayed by `(x_front - x_i)/v`, i.e. `z(v t - d_i)`
//! with `d_i = x_front - x_i` (the wheelbase for the rear axle of a car).

use std::path::{Path, PathBuf};

/// Mean `Gd(n0)` of the ISO 8608 classes A..H, m^3 (`n0 = 0.1` cycle/m).
pub const ISO_MEAN_GD: [f64; 8] = [
    16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6,
];

/// ISO 8608 reference spatial frequency, cycle/m.
pub const N0: f64 = 0.1;

/// Length over which a random road is faded in, m.
pub const TAPER: f64 = 5.0;

/// A bad road spec, profile file or sampling request.
#[derive(Debug, thiserror::Error)]
pub enum RoadError {
    /// A bump shape that does not exist.
    #[error("bump shape `{0}`: expected circular, harmonic, halfsine, cycloidal or cleat")]
    Shape(String),
    /// A `--tracks` word that does not exist.
    #[error("--tracks {0}: expected identical, independent or coherent")]
    Tracks(String),
    /// A road spec that does not say a road.
    #[error("road `{spec}`: {problem}")]
    Spec {
        /// The spec as written.
        spec: String,
        /// What is wrong with it.
        problem: SpecProblem,
    },
    /// A profile file that cannot be read.
    #[error("{}: cannot read the road profile ({source}): expected a readable CSV file with `x,z` columns", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A profile whose `x` does not increase.
    #[error("{}:{line}:1: x = {x} does not increase; expected strictly increasing x", path.display())]
    NotIncreasing {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The value.
        x: f64,
    },
    /// A profile line that is not two numbers.
    #[error("{}:{line}:1: expected two numbers `x,z` (m), found `{text}`", path.display())]
    BadLine {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The line as written.
        text: String,
    },
    /// A profile with fewer than two points.
    #[error("{}: expected at least two points `x,z`", .0.display())]
    TooFewPoints(PathBuf),
    /// A random road sampled too coarsely for its band.
    #[error("road `{spec}`: sampling step {dx} m has Nyquist {nyquist} cycle/m, below the band start {nmin} cycle/m; expected a finer step")]
    Coarse {
        /// The spec.
        spec: String,
        /// The sampling step, m.
        dx: f64,
        /// Its Nyquist wavenumber, cycle/m.
        nyquist: f64,
        /// The band's start, cycle/m.
        nmin: f64,
    },
    /// A bad `--dx`.
    #[error("--dx {0}: expected a positive step (m)")]
    Dx(f64),
    /// A bad `--length`.
    #[error("--length {0}: expected a positive length (m)")]
    Length(f64),
    /// Too many profile points.
    #[error("--length {length} --dx {dx}: {count} points; expected at most 2e7")]
    TooManyPoints {
        /// Length, m.
        length: f64,
        /// Step, m.
        dx: f64,
        /// Points asked for.
        count: usize,
    },
}

/// What is wrong with a road spec (see [`RoadError::Spec`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecProblem {
    /// `a,,b`.
    #[error("empty item in the argument list")]
    EmptyItem,
    /// An item without `=` after the first.
    #[error("`{0}`: expected key=value (e.g. h=0.1)")]
    NotKeyValue(String),
    /// A value that is not a finite number.
    #[error("`{key}={value}`: expected a finite number")]
    NotFinite {
        /// The key.
        key: String,
        /// The value as written.
        value: String,
    },
    /// A required argument left out.
    #[error("missing `{key}=`: expected `{kind}` to give it, as in `{example}`")]
    Missing {
        /// The key.
        key: String,
        /// The road kind.
        kind: String,
        /// A spec that gives it.
        example: String,
    },
    /// A value that must be positive.
    #[error("`{key}={value}`: expected a positive number")]
    NotPositive {
        /// The key.
        key: String,
        /// The value.
        value: f64,
    },
    /// An argument the kind does not take.
    #[error("`{item}` is not an argument of {kind}; {SPEC_HELP}")]
    Unused {
        /// The item as written.
        item: String,
        /// The road kind.
        kind: String,
    },
    /// `file:` without a path.
    #[error("expected file:PATH.csv")]
    NoPath,
    /// A `track=` word that does not exist.
    #[error("track={0}: expected left, right or both")]
    Track(String),
    /// A bad number of bumps.
    #[error("n={0}: expected a whole number of bumps up to 10000")]
    Count(f64),
    /// Bumps that overlap.
    #[error("spacing={spacing} is shorter than the bump length l={l}; expected spacing >= l")]
    Spacing {
        /// Spacing, m.
        spacing: f64,
        /// Bump length, m.
        l: f64,
    },
    /// An ISO 8608 class that does not exist.
    #[error("class `{0}`: expected one letter A to H (e.g. iso8608:C)")]
    Class(String),
    /// An empty wavenumber band.
    #[error("nmin={nmin} >= nmax={nmax}: expected nmin < nmax (cycle/m)")]
    Band {
        /// Band start, cycle/m.
        nmin: f64,
        /// Band end, cycle/m.
        nmax: f64,
    },
    /// Too many harmonics.
    #[error("{0} harmonics; expected at most 2e6 (shorten length or the band)")]
    Harmonics(f64),
    /// A kind that does not exist.
    #[error("unknown kind `{0}`; {SPEC_HELP}")]
    UnknownKind(String),
}

fn spec_err<T>(spec: &str, problem: SpecProblem) -> Result<T, RoadError> {
    Err(RoadError::Spec {
        spec: spec.to_string(),
        problem,
    })
}

/// The shape of a single bump.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BumpShape {
    /// Circular arc through the ends and the crest.
    Circular,
    /// `(h/2)(1 - cos 2 pi s/L)`.
    Harmonic,
    /// `h sin(pi s/L)`.
    HalfSine,
    /// Cycloidal cam profile, zero slope at the ends and the crest.
    Cycloidal,
    /// Rectangular cleat.
    Cleat,
}

impl BumpShape {
    fn parse(s: &str) -> Result<BumpShape, RoadError> {
        Ok(match s {
            "circular" | "circle" | "arc" => BumpShape::Circular,
            "harmonic" | "cosine" => BumpShape::Harmonic,
            "halfsine" | "sine" => BumpShape::HalfSine,
            "cycloidal" => BumpShape::Cycloidal,
            "cleat" | "rect" | "pulse" => BumpShape::Cleat,
            _ => return Err(RoadError::Shape(s.to_string())),
        })
    }

    /// Height and slope at `s` in `[0, l]` for height `h`.
    fn eval(self, h: f64, l: f64, s: f64) -> (f64, f64) {
        use std::f64::consts::PI;
        if !(0.0..=l).contains(&s) {
            return (0.0, 0.0);
        }
        match self {
            BumpShape::Cleat => {
                if s < l {
                    (h, 0.0)
                } else {
                    (0.0, 0.0)
                }
            }
            BumpShape::HalfSine => (h * (PI * s / l).sin(), h * PI / l * (PI * s / l).cos()),
            BumpShape::Harmonic => (
                0.5 * h * (1.0 - (2.0 * PI * s / l).cos()),
                0.5 * h * 2.0 * PI / l * (2.0 * PI * s / l).sin(),
            ),
            BumpShape::Circular => {
                let hh = h.abs();
                let r = (l * l / 4.0 + hh * hh) / (2.0 * hh);
                let u = s - l / 2.0;
                let root = (r * r - u * u).max(0.0).sqrt();
                let z = root - (r - hh);
                let dz = if root > 0.0 { -u / root } else { 0.0 };
                (h.signum() * z.max(0.0), h.signum() * dz)
            }
            BumpShape::Cycloidal => {
                let half = l / 2.0;
                let (ss, sign) = if s <= half { (s, 1.0) } else { (l - s, -1.0) };
                let z = h * (ss / half - (2.0 * PI * ss / half).sin() / (2.0 * PI));
                let dz = h * (1.0 / half - (2.0 * PI * ss / half).cos() / half);
                (z, sign * dz)
            }
        }
    }
}

/// Which wheel tracks an obstacle is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Side {
    /// Both tracks.
    #[default]
    Both,
    /// Left track only (`y > 0` and centre inputs).
    Left,
    /// Right track only (`y < 0`).
    Right,
}

/// How the left and right tracks of a random road relate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Tracks {
    /// The same profile on both.
    #[default]
    Identical,
    /// Independent random phases.
    Independent,
    /// Partially coherent (module docs).
    Coherent,
}

impl Tracks {
    /// Parses `identical|independent|coherent`.
    ///
    /// # Errors
    /// Any other word.
    pub fn parse(s: &str) -> Result<Tracks, RoadError> {
        match s {
            "identical" | "same" => Ok(Tracks::Identical),
            "independent" => Ok(Tracks::Independent),
            "coherent" => Ok(Tracks::Coherent),
            _ => Err(RoadError::Tracks(s.to_string())),
        }
    }
}

/// ISO 8608 random road parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct IsoSpec {
    /// Class index 0..8 (A..H).
    pub class: usize,
    /// Lowest spatial frequency, cycle/m.
    pub nmin: f64,
    /// Highest spatial frequency, cycle/m.
    pub nmax: f64,
    /// Length after which the profile repeats (at least), m.
    pub length: f64,
    /// Coherence corner for [`Tracks::Coherent`], cycle/m.
    pub nc: f64,
}

impl IsoSpec {
    /// The class mean `Gd(n0)`, m^3.
    pub fn gd0(&self) -> f64 {
        ISO_MEAN_GD[self.class]
    }

    /// The target one-sided PSD `Gd(n)`, m^3.
    pub fn gd(&self, n: f64) -> f64 {
        self.gd0() * (n / N0).powi(-2)
    }

    /// The class letter.
    pub fn letter(&self) -> char {
        (b'A' + self.class as u8) as char
    }
}

/// What a spec describes, before randomness and sampling are fixed.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A step of height `h` at `x0`.
    Step {
        /// Height, m.
        h: f64,
        /// Start, m.
        x0: f64,
    },
    /// `count` bumps of one shape, starts `spacing` apart.
    Bumps {
        /// Shape.
        shape: BumpShape,
        /// Height (negative: a pothole), m.
        h: f64,
        /// Length, m.
        l: f64,
        /// Start of the first, m.
        x0: f64,
        /// Number of bumps.
        count: usize,
        /// Distance between starts, m.
        spacing: f64,
    },
    /// A sine wave from `x0` on.
    Sine {
        /// Amplitude, m.
        a: f64,
        /// Wavelength, m.
        wl: f64,
        /// Start, m.
        x0: f64,
    },
    /// ISO 8608 random road.
    Iso(IsoSpec),
    /// Measured profile.
    Table {
        /// Where it came from.
        path: PathBuf,
        /// Distances, increasing, m.
        x: Vec<f64>,
        /// Heights, m.
        z: Vec<f64>,
    },
}

/// A parsed road spec.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadSpec {
    /// The text it was parsed from.
    pub text: String,
    /// The profile.
    pub shape: Shape,
    /// Which tracks it is on.
    pub side: Side,
}

/// The syntax reminder used in error messages.
pub const SPEC_HELP: &str = "expected one of: step:H, cleat:h=H,l=L, pulse:h=H,l=L, halfsine:h=H,l=L, harmonic:h=H,l=L, bump:h=H,l=L[,shape=circular|harmonic|halfsine|cycloidal], cycloidal:h=H,l=L, irc, pothole:d=D,l=L, sine:a=A,wl=W, bumps:n=N,spacing=S,h=H,l=L, iso8608:A..H, file:PATH.csv (optional x0=X, track=left|right|both)";

struct Args<'a> {
    kind: &'a str,
    pairs: Vec<(String, String)>,
    used: Vec<bool>,
    spec: &'a str,
}

impl<'a> Args<'a> {
    fn new(spec: &'a str, kind: &'a str, rest: &str) -> Result<Args<'a>, RoadError> {
        let mut pairs = Vec::new();
        for (i, item) in rest.split(',').map(str::trim).enumerate() {
            if item.is_empty() {
                if rest.trim().is_empty() {
                    break;
                }
                return spec_err(spec, SpecProblem::EmptyItem);
            }
            match item.split_once('=') {
                Some((k, v)) => pairs.push((k.trim().to_string(), v.trim().to_string())),
                None if i == 0 => pairs.push((String::new(), item.to_string())),
                None => return spec_err(spec, SpecProblem::NotKeyValue(item.to_string())),
            }
        }
        let used = vec![false; pairs.len()];
        Ok(Args {
            kind,
            pairs,
            used,
            spec,
        })
    }

    fn raw(&mut self, keys: &[&str]) -> Option<String> {
        for (i, (k, v)) in self.pairs.iter().enumerate() {
            if keys.contains(&k.as_str()) {
                self.used[i] = true;
                return Some(v.clone());
            }
        }
        None
    }

    fn num(&mut self, keys: &[&str], default: Option<f64>) -> Result<f64, RoadError> {
        match self.raw(keys) {
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => spec_err(
                    self.spec,
                    SpecProblem::NotFinite {
                        key: keys[0].to_string(),
                        value: v,
                    },
                ),
            },
            None => default.ok_or_else(|| RoadError::Spec {
                spec: self.spec.to_string(),
                problem: SpecProblem::Missing {
                    key: keys[0].to_string(),
                    kind: self.kind.to_string(),
                    example: example(self.kind).to_string(),
                },
            }),
        }
    }

    fn positive(&mut self, keys: &[&str], default: Option<f64>) -> Result<f64, RoadError> {
        let x = self.num(keys, default)?;
        if x > 0.0 {
            Ok(x)
        } else {
            spec_err(
                self.spec,
                SpecProblem::NotPositive {
                    key: keys[0].to_string(),
                    value: x,
                },
            )
        }
    }

    fn finish(self) -> Result<(), RoadError> {
        for (i, (k, v)) in self.pairs.iter().enumerate() {
            if !self.used[i] {
                let item = if k.is_empty() {
                    v.clone()
                } else {
                    format!("{k}={v}")
                };
                return spec_err(
                    self.spec,
                    SpecProblem::Unused {
                        item,
                        kind: self.kind.to_string(),
                    },
                );
            }
        }
        Ok(())
    }
}

/// Parses a road spec.
///
/// # Errors
/// What was expected, with the spec quoted.
pub fn parse(spec: &str) -> Result<RoadSpec, RoadError> {
    let spec_t = spec.trim();
    let (kind, rest) = spec_t.split_once(':').unwrap_or((spec_t, ""));
    let kind = kind.trim();
    if kind == "file" {
        let path = PathBuf::from(rest.trim());
        if rest.trim().is_empty() {
            return spec_err(spec, SpecProblem::NoPath);
        }
        let (x, z) = read_csv(&path)?;
        return Ok(RoadSpec {
            text: spec.to_string(),
            shape: Shape::Table { path, x, z },
            side: Side::Both,
        });
    }
    let mut a = Args::new(spec_t, kind, rest)?;
    let side = match a.raw(&["track", "side"]).as_deref() {
        None | Some("both") => Side::Both,
        Some("left") => Side::Left,
        Some("right") => Side::Right,
        Some(o) => return spec_err(spec, SpecProblem::Track(o.to_string())),
    };
    let bump = |a: &mut Args, shape: BumpShape, sign: f64| -> Result<Shape, RoadError> {
        let h = if sign < 0.0 {
            a.positive(&["d", "depth", "h", ""], None)?
        } else {
            a.num(&["h", "height", ""], None)?
        };
        let l = a.positive(&["l", "length"], None)?;
        let x0 = a.num(&["x0", "start"], Some(0.0))?;
        Ok(Shape::Bumps {
            shape,
            h: sign * h,
            l,
            x0,
            count: 1,
            spacing: 0.0,
        })
    };
    let shape = match kind {
        "step" => Shape::Step {
            h: a.num(&["h", "height", ""], None)?,
            x0: a.num(&["x0", "start"], Some(0.0))?,
        },
        "cleat" | "pulse" | "rect" => bump(&mut a, BumpShape::Cleat, 1.0)?,
        "halfsine" => bump(&mut a, BumpShape::HalfSine, 1.0)?,
        "harmonic" | "cosine" => bump(&mut a, BumpShape::Harmonic, 1.0)?,
        "cycloidal" => bump(&mut a, BumpShape::Cycloidal, 1.0)?,
        "bump" => {
            let s = match a.raw(&["shape"]) {
                Some(s) => BumpShape::parse(&s)?,
                None => BumpShape::Circular,
            };
            bump(&mut a, s, 1.0)?
        }
        "irc" => Shape::Bumps {
            shape: BumpShape::Circular,
            h: 0.1,
            l: 3.7,
            x0: a.num(&["x0", "start"], Some(0.0))?,
            count: 1,
            spacing: 0.0,
        },
        "pothole" => {
            let s = match a.raw(&["shape"]) {
                Some(s) => BumpShape::parse(&s)?,
                None => BumpShape::Cleat,
            };
            bump(&mut a, s, -1.0)?
        }
        "bumps" => {
            let s = match a.raw(&["shape"]) {
                Some(s) => BumpShape::parse(&s)?,
                None => BumpShape::Harmonic,
            };
            let n = a.positive(&["n", "count"], None)?;
            if n.fract() != 0.0 || n > 10000.0 {
                return spec_err(spec, SpecProblem::Count(n));
            }
            let spacing = a.positive(&["spacing", "s"], None)?;
            let Shape::Bumps {
                shape, h, l, x0, ..
            } = bump(&mut a, s, 1.0)?
            else {
                unreachable!("bump() builds bumps")
            };
            if spacing < l {
                return spec_err(spec, SpecProblem::Spacing { spacing, l });
            }
            Shape::Bumps {
                shape,
                h,
                l,
                x0,
                count: n as usize,
                spacing,
            }
        }
        "sine" => Shape::Sine {
            a: a.num(&["a", "amplitude", ""], None)?,
            wl: a.positive(&["wl", "wavelength", "l"], None)?,
            x0: a.num(&["x0", "start"], Some(0.0))?,
        },
        "iso8608" | "iso" => {
            let c = a.raw(&["", "class"]).unwrap_or_default();
            let class = match c.to_ascii_uppercase().as_str() {
                s if s.len() == 1 && ("A"..="H").contains(&s) => (s.as_bytes()[0] - b'A') as usize,
                _ => return spec_err(spec, SpecProblem::Class(c)),
            };
            let nmin = a.positive(&["nmin"], Some(0.011))?;
            let nmax = a.positive(&["nmax"], Some(2.83))?;
            if nmin >= nmax {
                return spec_err(spec, SpecProblem::Band { nmin, nmax });
            }
            let length = a.positive(&["length", "l"], Some(250.0))?;
            if length * (nmax - nmin) > 2.0e6 {
                return spec_err(spec, SpecProblem::Harmonics(length * (nmax - nmin)));
            }
            let nc = a.positive(&["nc"], Some(0.1))?;
            Shape::Iso(IsoSpec {
                class,
                nmin,
                nmax,
                length,
                nc,
            })
        }
        _ => return spec_err(spec, SpecProblem::UnknownKind(kind.to_string())),
    };
    a.finish()?;
    Ok(RoadSpec {
        text: spec.to_string(),
        shape,
        side,
    })
}

/// Reads a measured profile: CSV with columns `x,z` (m), an optional header line, `#`
/// comments; `x` strictly increasing.
///
/// # Errors
/// A missing file, a bad number (with `file:line`), too few points, `x` not increasing.
pub fn read_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>), RoadError> {
    let text = std::fs::read_to_string(path).map_err(|source| RoadError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let (mut xs, mut zs) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split([',', ';', '\t']).map(str::trim);
        let (a, b) = (it.next().unwrap_or(""), it.next().unwrap_or(""));
        match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(x), Ok(z)) if x.is_finite() && z.is_finite() => {
                if xs.last().is_some_and(|&p| x <= p) {
                    return Err(RoadError::NotIncreasing {
                        path: path.to_path_buf(),
                        line: i + 1,
                        x,
                    });
                }
                xs.push(x);
                zs.push(z);
            }
            _ if xs.is_empty() && i == first_data_line(&text) => {} // header
            _ => {
                return Err(RoadError::BadLine {
                    path: path.to_path_buf(),
                    line: i + 1,
                    text: line.to_string(),
                })
            }
        }
    }
    if xs.len() < 2 {
        return Err(RoadError::TooFewPoints(path.to_path_buf()));
    }
    Ok((xs, zs))
}

fn first_data_line(text: &str) -> usize {
    text.lines()
        .position(|l| !l.trim().is_empty() && !l.trim().starts_with('#'))
        .unwrap_or(0)
}

/// The workspace's one seeded generator, which draws the random phases.
pub use exact::rng::SplitMix64;

/// A sum of cosines `sum a_i cos(2 pi n_i x + phi_i)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Harmonics {
    /// Spatial frequencies, cycle/m.
    pub n: Vec<f64>,
    /// Amplitudes, m.
    pub a: Vec<f64>,
    /// Phases, rad.
    pub phi: Vec<f64>,
    /// A spacing of which every `n_i` is a whole multiple (`1/length` for a realised ISO
    /// road), cycle/m; 0 when there is none. It lets long runs be sampled by FFT.
    pub dn: f64,
}

/// Below this many harmonic-samples the phasors are cheaper than the FFTs.
const CHIRP_MIN_WORK: usize = 1 << 18;

impl Harmonics {
    fn eval(&self, x: f64) -> (f64, f64) {
        use std::f64::consts::TAU;
        let (mut z, mut dz) = (0.0, 0.0);
        for i in 0..self.n.len() {
            let w = TAU * self.n[i];
            let (s, c) = (w * x + self.phi[i]).sin_cos();
            z += self.a[i] * c;
            dz -= self.a[i] * w * s;
        }
        (z, dz)
    }

    /// Samples on `x0 + k dx`, `k < count`, by rotating phasors, [`PHASORS`] harmonics at
    /// a time (independent recurrences the processor overlaps), re-synchronised every 256
    /// samples so rounding does not drift. Slopes too when `slope` is given.
    /// Long runs go to [`Harmonics::sample_chirp`] instead when the frequencies lie on a grid.
    fn sample(&self, x0: f64, dx: f64, count: usize, out: &mut [f64], slope: Option<&mut [f64]>) {
        if self.n.len().saturating_mul(count) >= CHIRP_MIN_WORK {
            if let Some((z, d)) = self.sample_chirp(x0, dx, count, slope.is_some()) {
                for (o, v) in out.iter_mut().zip(z) {
                    *o = v;
                }
                if let (Some(sl), Some(d)) = (slope, d) {
                    for (o, v) in sl.iter_mut().zip(d) {
                        *o = v;
                    }
                }
                return;
            }
        }
        self.sample_phasors(x0, dx, count, out, slope);
    }

    /// The sum on `x0 + k dx` for all `k < count` at once, by the chirp-z transform: with
    /// `n_i = m_i dn` and `c = dn dx`, the sample `k` is `Re sum_m C_m e^(j 2 pi c m k)`
    /// (`C_m` the harmonics of index `m` with their phase at `x0`), and Bluestein's
    /// identity `m k = (m^2 + k^2 - (k - m)^2) / 2` turns that into one convolution, done
    /// by FFT in `O((M + K) log(M + K))` instead of `O(M K)`. The chirp phases are reduced
    /// to whole turns from exact integer squares, so the result agrees with the direct sum
    /// to about 1e-10 of the road's amplitude (tested). `None` when the frequencies are not
    /// on the grid of `dn`. Slopes too when `slope`.
    #[allow(clippy::type_complexity)]
    fn sample_chirp(
        &self,
        x0: f64,
        dx: f64,
        count: usize,
        slope: bool,
    ) -> Option<(Vec<f64>, Option<Vec<f64>>)> {
        use rustfft::num_complex::Complex;
        use std::f64::consts::TAU;
        if !(self.dn > 0.0 && dx.is_finite() && x0.is_finite()) || self.n.is_empty() {
            return None;
        }
        let m: Vec<i64> = self
            .n
            .iter()
            .map(|&n| {
                let q = n / self.dn;
                let r = q.round();
                ((q - r).abs() <= 1e-6 && r.abs() < 1e9).then_some(r as i64)
            })
            .collect::<Option<_>>()?;
        let m0 = *m.iter().min()?;
        let m1 = *m.iter().max()?;
        let p = usize::try_from(m1 - m0).ok()? + 1;
        let len = (p + count).checked_next_power_of_two()?;
        // Coefficients at x0, summed per grid index.
        let mut cz = vec![Complex::new(0.0, 0.0); len];
        let mut cd = if slope {
            vec![Complex::new(0.0, 0.0); len]
        } else {
            Vec::new()
        };
        for (i, &mi) in m.iter().enumerate() {
            let k = usize::try_from(mi - m0).ok()?;
            let w = TAU * self.n[i];
            let e = Complex::from_polar(self.a[i], w * x0 + self.phi[i]);
            cz[k] += e;
            if slope {
                cd[k] += e * Complex::new(0.0, w);
            }
        }
        let c = self.dn * dx;
        // e^(j pi c q^2) for a whole q, its phase reduced to turns first (q^2 exact in f64
        // below 2^53, which `len` keeps).
        let chirp = |q: f64, sign: f64| {
            let turns = 0.5 * c * (q * q);
            Complex::from_polar(1.0, sign * TAU * (turns - turns.floor()))
        };
        let mut planner = rustfft::FftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(len);
        let inv = planner.plan_fft_inverse(len);
        // The kernel e^(-j pi c q^2) for q in -(p-1)..count, wrapped.
        let mut kern = vec![Complex::new(0.0, 0.0); len];
        for (q, v) in kern.iter_mut().enumerate().take(count) {
            *v = chirp(q as f64, -1.0);
        }
        for q in 1..p {
            kern[len - q] = chirp(q as f64, -1.0);
        }
        fwd.process(&mut kern);
        let scale = 1.0 / len as f64;
        let run = |mut u: Vec<Complex<f64>>| -> Vec<f64> {
            for (q, v) in u.iter_mut().enumerate().take(p) {
                *v *= chirp(q as f64, 1.0);
            }
            fwd.process(&mut u);
            for (v, k) in u.iter_mut().zip(&kern) {
                *v *= k * scale;
            }
            inv.process(&mut u);
            // Sample k: Re(e^(j pi c (k^2 + 2 m0 k)) y_k).
            u.iter()
                .take(count)
                .enumerate()
                .map(|(k, y)| {
                    let kf = k as f64;
                    let turns = 0.5 * c * (kf * kf) + c * (m0 as f64) * kf;
                    (Complex::from_polar(1.0, TAU * (turns - turns.floor())) * y).re
                })
                .collect()
        };
        let z = run(cz);
        let d = slope.then(|| run(cd));
        Some((z, d))
    }

    /// [`Harmonics::sample`] by rotating phasors.
    fn sample_phasors(
        &self,
        x0: f64,
        dx: f64,
        count: usize,
        out: &mut [f64],
        slope: Option<&mut [f64]>,
    ) {
        out.iter_mut().for_each(|v| *v = 0.0);
        match slope {
            Some(sl) => {
                sl.iter_mut().for_each(|v| *v = 0.0);
                self.sample_into::<true>(x0, dx, count, out, sl);
            }
            None => self.sample_into::<false>(x0, dx, count, out, &mut []),
        }
    }

    /// [`Harmonics::sample`], compiled once with and once without the slopes, so that the
    /// inner loop of the common case (no damper on the road) carries no slope work and no
    /// branch. `out` and `slope` (when `SLOPE`) hold `count` zeros on entry.
    fn sample_into<const SLOPE: bool>(
        &self,
        x0: f64,
        dx: f64,
        count: usize,
        out: &mut [f64],
        slope: &mut [f64],
    ) {
        use std::f64::consts::TAU;
        const L: usize = PHASORS;
        let count = count.min(out.len());
        let out = &mut out[..count];
        for h0 in (0..self.n.len()).step_by(L) {
            let mut a = [0.0; L];
            let mut w = [0.0; L];
            let mut ph = [0.0; L];
            for j in 0..L {
                if let (Some(&aj), Some(&nj), Some(&pj)) =
                    (self.a.get(h0 + j), self.n.get(h0 + j), self.phi.get(h0 + j))
                {
                    a[j] = aj;
                    w[j] = TAU * nj;
                    ph[j] = pj;
                }
            }
            let mut rc = [1.0; L];
            let mut rs = [0.0; L];
            for j in 0..L {
                let (sn, cs) = (w[j] * dx).sin_cos();
                rs[j] = sn;
                rc[j] = cs;
            }
            let aw: [f64; L] = std::array::from_fn(|j| -a[j] * w[j]);
            for (block, (zs, ds)) in out
                .chunks_mut(256)
                .zip(
                    slope
                        .chunks_mut(256)
                        .map(Some)
                        .chain(std::iter::repeat_with(|| None)),
                )
                .enumerate()
            {
                let k = block * 256;
                let mut c = [0.0; L];
                let mut sn = [0.0; L];
                for j in 0..L {
                    let (x, y) = (w[j] * (x0 + k as f64 * dx) + ph[j]).sin_cos();
                    sn[j] = x;
                    c[j] = y;
                }
                let mut ds = ds.unwrap_or(&mut []).iter_mut();
                for zo in zs.iter_mut() {
                    let mut z = 0.0;
                    let mut d = 0.0;
                    for j in 0..L {
                        z += a[j] * c[j];
                        if SLOPE {
                            d += aw[j] * sn[j];
                        }
                        let c2 = c[j] * rc[j] - sn[j] * rs[j];
                        sn[j] = sn[j] * rc[j] + c[j] * rs[j];
                        c[j] = c2;
                    }
                    *zo += z;
                    if SLOPE {
                        if let Some(dout) = ds.next() {
                            *dout += d;
                        }
                    }
                }
            }
        }
    }
}

/// Harmonics summed per pass of [`Harmonics::sample`]: enough independent phasor
/// recurrences to keep the floating-point units busy.
const PHASORS: usize = 8;

/// One realised track profile: height and slope at any distance.
#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    /// Flat.
    Zero,
    /// A deterministic shape ([`Shape`] without randomness).
    Shape(Shape),
    /// Harmonics with a fade-in over [`TAPER`] m from `x = 0`; zero before.
    Random(Harmonics),
}

/// Which bump of a row of `count`, `spacing` apart, `s` (>= 0) from the first one's
/// start falls on: the last one beyond the row.
fn bump_index(s: f64, count: usize, spacing: f64) -> usize {
    if count > 1 {
        ((s / spacing).floor() as usize).min(count - 1)
    } else {
        0
    }
}

impl Profile {
    /// Height `z(x)`, m.
    pub fn z(&self, x: f64) -> f64 {
        self.eval(x).0
    }

    /// Height and slope `(z, dz/dx)` at `x`.
    pub fn eval(&self, x: f64) -> (f64, f64) {
        match self {
            Profile::Zero => (0.0, 0.0),
            Profile::Random(h) => {
                if x <= 0.0 {
                    return (0.0, 0.0);
                }
                let (z, dz) = h.eval(x);
                taper(x, z, dz)
            }
            Profile::Shape(s) => match s {
                Shape::Step { h, x0 } => (if x >= *x0 { *h } else { 0.0 }, 0.0),
                Shape::Bumps {
                    shape,
                    h,
                    l,
                    x0,
                    count,
                    spacing,
                } => {
                    let s = x - x0;
                    if s < 0.0 {
                        return (0.0, 0.0);
                    }
                    let k = bump_index(s, *count, *spacing);
                    shape.eval(*h, *l, s - k as f64 * spacing)
                }
                Shape::Sine { a, wl, x0 } => {
                    let s = x - x0;
                    if s < 0.0 {
                        (0.0, 0.0)
                    } else {
                        let w = std::f64::consts::TAU / wl;
                        (a * (w * s).sin(), a * w * (w * s).cos())
                    }
                }
                Shape::Table { x: xs, z: zs, .. } => {
                    let n = xs.len();
                    if x <= xs[0] {
                        return (zs[0], 0.0);
                    }
                    if x >= xs[n - 1] {
                        return (zs[n - 1], 0.0);
                    }
                    let i = xs.partition_point(|&p| p <= x).saturating_sub(1).min(n - 2);
                    let slope = (zs[i + 1] - zs[i]) / (xs[i + 1] - xs[i]);
                    (zs[i] + slope * (x - xs[i]), slope)
                }
                Shape::Iso(_) => (0.0, 0.0),
            },
        }
    }

    /// Whether [`Profile::eval`] is the same height with a zero slope at every `x` in
    /// `[xa, xb]` (false when not sure): where a time integration may hold the road.
    pub fn is_flat_on(&self, xa: f64, xb: f64) -> bool {
        if xa.is_nan() || xb.is_nan() || xa > xb {
            return false;
        }
        match self {
            Profile::Zero => true,
            Profile::Random(_) => xb <= 0.0,
            Profile::Shape(s) => match s {
                Shape::Step { x0, .. } => xb < *x0 || xa >= *x0,
                Shape::Sine { x0, .. } => xb - x0 < 0.0,
                Shape::Iso(_) => true,
                Shape::Table { x, .. } => !x.is_empty() && (xb <= x[0] || xa >= x[x.len() - 1]),
                Shape::Bumps {
                    shape,
                    l,
                    x0,
                    count,
                    spacing,
                    ..
                } => {
                    let (sa, sb) = (xa - x0, xb - x0);
                    if sb < 0.0 {
                        return true;
                    }
                    if sa < 0.0 {
                        return false;
                    }
                    let (ka, kb) = (
                        bump_index(sa, *count, *spacing),
                        bump_index(sb, *count, *spacing),
                    );
                    if ka != kb {
                        return false;
                    }
                    let (ra, rb) = (sa - ka as f64 * spacing, sb - kb as f64 * spacing);
                    // A bump is (0, 0) outside [0, l]; a cleat is h on [0, l).
                    ra > *l || (*shape == BumpShape::Cleat && ra >= 0.0 && rb < *l)
                }
            },
        }
    }

    /// The distances in `[x_from, x_to]` where the profile or its slope is not smooth
    /// (a step, the ends of each bump, the knots of a measured table, the start and the end
    /// of a random road's fade-in), in increasing order: where a time integration of a
    /// vehicle on this road must stop and restart.
    pub fn breakpoints(&self, x_from: f64, x_to: f64) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        match self {
            Profile::Zero => {}
            Profile::Random(_) => out.extend([0.0, TAPER]),
            Profile::Shape(s) => match s {
                Shape::Step { x0, .. } | Shape::Sine { x0, .. } => out.push(*x0),
                Shape::Bumps {
                    shape,
                    l,
                    x0,
                    count,
                    spacing,
                    ..
                } => {
                    for k in 0..*count {
                        let a = x0 + k as f64 * spacing;
                        if a > x_to {
                            break;
                        }
                        out.extend([a, a + l]);
                        if *shape == BumpShape::Cycloidal {
                            out.push(a + 0.5 * l);
                        }
                    }
                }
                Shape::Table { x, .. } => out.extend(x.iter().copied()),
                Shape::Iso(_) => {}
            },
        }
        out.retain(|x| x.is_finite() && *x >= x_from && *x <= x_to);
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    /// Heights on `x0 + k dx`, `k < count` (fast for random roads).
    pub fn sample(&self, x0: f64, dx: f64, count: usize) -> Vec<f64> {
        match self {
            Profile::Random(h) => {
                let mut out = vec![0.0; count];
                h.sample(x0, dx, count, &mut out, None);
                for (k, o) in out.iter_mut().enumerate() {
                    let x = x0 + k as f64 * dx;
                    *o = if x <= 0.0 { 0.0 } else { taper(x, *o, 0.0).0 };
                }
                out
            }
            _ => (0..count).map(|k| self.z(x0 + k as f64 * dx)).collect(),
        }
    }

    /// Heights and slopes `dz/dx` on `x0 + k dx`, `k < count`.
    pub fn sample_with_slope(&self, x0: f64, dx: f64, count: usize) -> (Vec<f64>, Vec<f64>) {
        match self {
            Profile::Random(h) => {
                let mut z = vec![0.0; count];
                let mut d = vec![0.0; count];
                h.sample(x0, dx, count, &mut z, Some(&mut d));
                for k in 0..count {
                    let x = x0 + k as f64 * dx;
                    (z[k], d[k]) = if x <= 0.0 {
                        (0.0, 0.0)
                    } else {
                        taper(x, z[k], d[k])
                    };
                }
                (z, d)
            }
            _ => (0..count).map(|k| self.eval(x0 + k as f64 * dx)).unzip(),
        }
    }
}

fn taper(x: f64, z: f64, dz: f64) -> (f64, f64) {
    if x >= TAPER {
        return (z, dz);
    }
    use std::f64::consts::PI;
    let w = 0.5 * (1.0 - (PI * x / TAPER).cos());
    let dw = 0.5 * PI / TAPER * (PI * x / TAPER).sin();
    (w * z, w * dz + dw * z)
}

/// Realisation options: randomness and sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Realise {
    /// Seed of the random phases.
    pub seed: u64,
    /// How the two tracks relate.
    pub tracks: Tracks,
    /// Spatial sampling step the profile will be read at, m (for the Nyquist limit).
    pub dx: f64,
    /// Distance the profile must cover without repeating, m.
    pub length: f64,
}

impl Default for Realise {
    fn default() -> Self {
        Realise {
            seed: 1,
            tracks: Tracks::Identical,
            dx: 0.01,
            length: 0.0,
        }
    }
}

/// The two realised tracks.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackPair {
    /// Left track (and centre-line inputs).
    pub left: Profile,
    /// Right track.
    pub right: Profile,
}

impl RoadSpec {
    /// Fixes the random phases and the band of a random road.
    ///
    /// # Errors
    /// A sampling step too coarse for any harmonic of the band.
    pub fn realise(&self, o: &Realise) -> Result<TrackPair, RoadError> {
        let (left, right) = match &self.shape {
            Shape::Iso(iso) => {
                let len = iso.length.max(o.length);
                let dn = 1.0 / len;
                let nyq = 0.5 / o.dx;
                let top = iso.nmax.min(nyq * (1.0 - 1e-9));
                let i0 = (iso.nmin / dn).ceil().max(1.0) as usize;
                let i1 = (top / dn).floor() as usize;
                if i1 < i0 {
                    return Err(RoadError::Coarse {
                        spec: self.text.clone(),
                        dx: o.dx,
                        nyquist: nyq,
                        nmin: iso.nmin,
                    });
                }
                let mut rng = SplitMix64::new(o.seed);
                let mut rng_r = SplitMix64::new(o.seed ^ 0xA5A5_5A5A_DEAD_BEEF);
                let mut l = Harmonics {
                    n: vec![],
                    a: vec![],
                    phi: vec![],
                    dn,
                };
                let mut r = l.clone();
                for i in i0..=i1 {
                    let n = i as f64 * dn;
                    let a = (2.0 * iso.gd(n) * dn).sqrt();
                    let phi = std::f64::consts::TAU * rng.next_f64();
                    let psi = std::f64::consts::TAU * rng_r.next_f64();
                    l.n.push(n);
                    l.a.push(a);
                    l.phi.push(phi);
                    match o.tracks {
                        Tracks::Identical => {
                            r.n.push(n);
                            r.a.push(a);
                            r.phi.push(phi);
                        }
                        Tracks::Independent => {
                            r.n.push(n);
                            r.a.push(a);
                            r.phi.push(psi);
                        }
                        Tracks::Coherent => {
                            let g = iso.nc * iso.nc / (iso.nc * iso.nc + n * n);
                            r.n.extend([n, n]);
                            r.a.extend([g.sqrt() * a, (1.0 - g).sqrt() * a]);
                            r.phi.extend([phi, psi]);
                        }
                    }
                }
                (Profile::Random(l), Profile::Random(r))
            }
            s => (Profile::Shape(s.clone()), Profile::Shape(s.clone())),
        };
        Ok(match self.side {
            Side::Both => TrackPair { left, right },
            Side::Left => TrackPair {
                left,
                right: Profile::Zero,
            },
            Side::Right => TrackPair {
                left: Profile::Zero,
                right,
            },
        })
    }
}

/// Where each road input of a model sits: its delay distance and its track.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// `x_front - x_i` for each road input, m (>= 0).
    pub delay: Vec<f64>,
    /// Whether each input is on the right track (`y < 0`).
    pub right: Vec<bool>,
}

impl Placement {
    /// From the `(x, y)` positions of the road inputs' contacts, m (forward and left
    /// positive).
    pub fn from_positions(pos: &[(f64, f64)]) -> Placement {
        let front = pos.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        Placement {
            delay: pos.iter().map(|p| front - p.0).collect(),
            right: pos.iter().map(|p| p.1 < 0.0).collect(),
        }
    }

    /// Whether the road inputs sit on both tracks: some on the left (or the centre
    /// line) and some on the right.
    pub fn two_tracks(&self) -> bool {
        self.right.iter().any(|r| *r) && self.right.iter().any(|r| !*r)
    }

    /// The profile that road input `i` runs on.
    pub fn profile<'a>(&self, tracks: &'a TrackPair, i: usize) -> &'a Profile {
        if self.right[i] {
            &tracks.right
        } else {
            &tracks.left
        }
    }

    /// Height and velocity of each road input at time `t` and speed `v`.
    pub fn at(&self, tracks: &TrackPair, v: f64, t: f64, z: &mut [f64], zd: &mut [f64]) {
        for i in 0..self.delay.len() {
            let p = if self.right[i] {
                &tracks.right
            } else {
                &tracks.left
            };
            let (h, s) = p.eval(v * t - self.delay[i]);
            z[i] = h;
            zd[i] = s * v;
        }
    }
}

/// The track relation the commands use when none is asked for: [`Tracks::Coherent`]
/// for a model with left and right tracks (a real road; [`Tracks::Identical`] would leave
/// its roll exactly unexcited), [`Tracks::Identical`] for a single-track model (where
/// the relation does not matter).
pub fn default_tracks(place: &Placement) -> Tracks {
    if place.two_tracks() {
        Tracks::Coherent
    } else {
        Tracks::Identical
    }
}

/// Samples a spec as `(x, z)` on `0, dx, ..` up to `length` (the `sprung road` command),
/// left track.
///
/// # Errors
/// A bad `length` or `dx`, or [`RoadSpec::realise`] errors.
pub fn profile_points(
    spec: &RoadSpec,
    length: f64,
    dx: f64,
    seed: u64,
) -> Result<(Vec<f64>, Vec<f64>), RoadError> {
    if !(dx > 0.0 && dx.is_finite()) {
        return Err(RoadError::Dx(dx));
    }
    if !(length > 0.0 && length.is_finite()) {
        return Err(RoadError::Length(length));
    }
    let count = (length / dx).round() as usize + 1;
    if count > 20_000_000 {
        return Err(RoadError::TooManyPoints { length, dx, count });
    }
    let tp = spec.realise(&Realise {
        seed,
        tracks: Tracks::Identical,
        dx,
        length,
    })?;
    let p = match spec.side {
        Side::Right => &tp.right,
        _ => &tp.left,
    };
    let z = p.sample(0.0, dx, count);
    let x = (0..count).map(|k| k as f64 * dx).collect();
    Ok((x, z))
}

/// A complete example of a road kind, for messages.
fn example(kind: &str) -> &'static str {
    match kind {
        "step" => "step:0.1",
        "cleat" | "pulse" => "cleat:h=0.05,l=0.5",
        "halfsine" => "halfsine:h=0.05,l=2",
        "harmonic" => "harmonic:h=0.05,l=2",
        "bump" => "bump:h=0.1,l=3.7",
        "cycloidal" => "cycloidal:h=0.1,l=3.7",
        "pothole" => "pothole:d=0.05,l=0.5",
        "sine" => "sine:a=0.01,wl=5",
        "bumps" => "bumps:n=3,spacing=10,h=0.05,l=1",
        "iso8608" => "iso8608:C",
        "file" => "file:profile.csv",
        _ => "bump:h=0.1,l=3.7",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn flat_pieces_are_flat() {
        let mut rng = SplitMix64::new(11);
        let specs = [
            "step:0.1",
            "step:-0.05,x0=3",
            "halfsine:h=0.08,l=0.5,x0=0.2",
            "bumps:n=3,spacing=2,h=0.05,l=0.5",
            "cleat:h=0.02,l=0.1",
            "cleat:h=0.02,l=0.3,x0=1",
            "pothole:d=0.05,l=0.4",
            "cycloidal:h=0.05,l=0.6",
            "sine:a=0.01,wl=2",
            "iso8608:C",
        ];
        let mut flat = 0;
        for spec in specs {
            let r = parse(spec).expect(spec);
            let tracks = r
                .realise(&Realise {
                    seed: 1,
                    tracks: Tracks::Identical,
                    dx: 0.01,
                    length: 12.0,
                })
                .expect(spec);
            for p in [&tracks.left, &Profile::Zero] {
                for _ in 0..400 {
                    let xa = 8.0 * rng.next_f64() - 1.0;
                    let xb = xa + 0.6 * rng.next_f64() * rng.next_f64();
                    if !p.is_flat_on(xa, xb) {
                        continue;
                    }
                    flat += 1;
                    let (z0, _) = p.eval(xa);
                    for k in 0..=50 {
                        let x = xa + (xb - xa) * k as f64 / 50.0;
                        let (z, dz) = p.eval(x.min(xb));
                        assert!(z == z0 && dz == 0.0, "{spec} on [{xa}, {xb}] at {x}");
                    }
                }
            }
        }
        assert!(flat > 1000, "{flat}");
    }

    #[test]
    fn breakpoints_are_the_edges_of_each_shape() {
        let bp = |spec: &str, a: f64, b: f64| {
            let t = parse(spec).unwrap().realise(&Realise::default()).unwrap();
            t.left.breakpoints(a, b)
        };
        assert_eq!(bp("step:h=0.1,x0=2", -1.0, 10.0), [2.0]);
        assert_eq!(bp("step:h=0.1,x0=2", 3.0, 10.0), Vec::<f64>::new());
        assert_eq!(bp("halfsine:h=0.08,l=0.5,x0=0.2", -3.0, 10.0), [0.2, 0.7]);
        assert_eq!(
            bp("bumps:n=3,spacing=2,h=0.1,l=0.5", -1.0, 3.0),
            [0.0, 0.5, 2.0, 2.5]
        );
        assert_eq!(bp("cycloidal:h=0.1,l=1", -1.0, 3.0), [0.0, 0.5, 1.0]);
        assert_eq!(bp("sine:a=0.01,wl=2,x0=1", 0.0, 9.0), [1.0]);
        assert_eq!(bp("iso8608:C", -1.0, 100.0), [0.0, TAPER]);
        // Off one track: no edges there.
        let t = parse("step:h=0.1,track=left")
            .unwrap()
            .realise(&Realise::default())
            .unwrap();
        assert!(t.right.breakpoints(-1.0, 1.0).is_empty());
        // Exactly at a bump's end the profile still reads the bump's formula (its slope is
        // the left limit); just after, the flat road: which is why a time integration reads
        // one-sided limits inside each piece (analysis::nonlinear) rather than the edge.
        let t = parse("halfsine:h=0.08,l=0.5")
            .unwrap()
            .realise(&Realise::default())
            .unwrap();
        let (z, dz) = t.left.eval(0.5);
        assert!(z.abs() < 1e-15 && dz < 0.0);
        assert_eq!(t.left.eval(0.5 + 1e-12), (0.0, 0.0));
    }

    fn z(spec: &str, x: f64) -> f64 {
        parse(spec)
            .unwrap()
            .realise(&Realise::default())
            .unwrap()
            .left
            .z(x)
    }

    #[test]
    fn shapes_at_known_points() {
        assert_eq!(z("step:0.1", -0.01), 0.0);
        assert_eq!(z("step:0.1", 0.0), 0.1);
        assert_eq!(z("step:h=0.05,x0=2", 1.99), 0.0);
        assert_eq!(z("step:h=0.05,x0=2", 2.0), 0.05);
        assert_eq!(z("cleat:h=0.05,l=0.5", 0.25), 0.05);
        assert_eq!(z("cleat:h=0.05,l=0.5", 0.5), 0.0);
        assert_relative_eq!(z("halfsine:h=0.1,l=2", 1.0), 0.1, epsilon = 1e-15);
        assert_relative_eq!(
            z("halfsine:h=0.1,l=2", 0.5),
            0.1 * 0.5f64.sqrt(),
            epsilon = 1e-15
        );
        assert_relative_eq!(z("harmonic:h=0.1,l=2", 1.0), 0.1, epsilon = 1e-15);
        assert_relative_eq!(z("harmonic:h=0.1,l=2", 0.5), 0.05, epsilon = 1e-15);
        assert_relative_eq!(z("irc", 1.85), 0.1, epsilon = 1e-12);
        assert_relative_eq!(z("irc", 0.0), 0.0, epsilon = 1e-12);
        // Circular: R = (3.7^2/4 + 0.01)/0.2 = 17.1625 m; at 1 m from the crest.
        let r = 17.1625;
        assert_relative_eq!(
            z("irc", 2.85),
            (r * r - 1.0f64).sqrt() - (r - 0.1),
            epsilon = 1e-12
        );
        assert_relative_eq!(z("cycloidal:h=0.1,l=4", 2.0), 0.1, epsilon = 1e-15);
        assert_relative_eq!(z("cycloidal:h=0.1,l=4", 1.0), 0.05, epsilon = 1e-15);
        assert_eq!(z("pothole:d=0.05,l=0.4", 0.2), -0.05);
        assert_relative_eq!(
            z("pothole:d=0.05,l=0.4,shape=harmonic", 0.2),
            -0.05,
            epsilon = 1e-15
        );
        assert_relative_eq!(z("sine:a=0.02,wl=4", 1.0), 0.02, epsilon = 1e-15);
        let b = "bumps:n=2,spacing=10,h=0.1,l=2";
        assert_relative_eq!(z(b, 1.0), 0.1, epsilon = 1e-15);
        assert_relative_eq!(z(b, 11.0), 0.1, epsilon = 1e-15);
        assert_eq!(z(b, 5.0), 0.0);
        assert_eq!(z(b, 25.0), 0.0);
    }

    #[test]
    fn slopes_match_finite_differences() {
        for s in [
            "halfsine:h=0.1,l=2",
            "harmonic:h=0.1,l=2",
            "irc",
            "cycloidal:h=0.1,l=4",
            "sine:a=0.02,wl=4",
            "iso8608:C",
        ] {
            let p = parse(s).unwrap().realise(&Realise::default()).unwrap().left;
            for x in [0.3, 0.7, 1.3, 1.7, 2.9, 7.3] {
                let h = 1e-6;
                let fd = (p.z(x + h) - p.z(x - h)) / (2.0 * h);
                let (_, d) = p.eval(x);
                assert!(
                    (fd - d).abs() < 1e-5 * (1.0 + d.abs()),
                    "{s} at {x}: {fd} vs {d}"
                );
            }
        }
    }

    #[test]
    fn bad_specs_say_what_was_expected() {
        for (s, want) in [
            ("stp:0.1", "unknown kind"),
            ("step", "missing `h=`"),
            ("step:abc", "expected a finite number"),
            ("cleat:h=0.1", "missing `l=`"),
            ("cleat:h=0.1,l=-1", "expected a positive number"),
            ("iso8608:Z", "expected one letter A to H"),
            ("bump:h=0.1,l=3,shape=square", "expected circular"),
            ("step:0.1,foo=2", "is not an argument"),
            ("file:/nonexistent.csv", "cannot read"),
            ("bumps:n=2,spacing=1,h=0.1,l=2", "spacing"),
        ] {
            let e = parse(s).unwrap_err().to_string();
            assert!(e.contains(want), "{s}: {e}");
        }
    }

    #[test]
    fn csv_profiles_interpolate() {
        let p = std::env::temp_dir().join(format!("sprung-road-{}.csv", std::process::id()));
        std::fs::write(&p, "x,z\n0,0\n1,0.1\n3,-0.1\n").unwrap();
        let spec = parse(&format!("file:{}", p.display())).unwrap();
        let tp = spec.realise(&Realise::default()).unwrap();
        assert_relative_eq!(tp.left.z(0.5), 0.05, epsilon = 1e-15);
        assert_relative_eq!(tp.left.z(2.0), 0.0, epsilon = 1e-15);
        assert_relative_eq!(tp.left.z(10.0), -0.1, epsilon = 1e-15);
        std::fs::write(&p, "x,z\n0,0\nzero,0.1\n").unwrap();
        let e = parse(&format!("file:{}", p.display())).unwrap_err();
        assert!(
            matches!(&e, RoadError::BadLine { line: 3, text, .. } if text == "zero,0.1"),
            "{e:?}"
        );
        let e = e.to_string();
        assert!(e.contains(":3:1: expected two numbers"), "{e}");
        std::fs::remove_file(&p).ok();
    }

    /// Welch estimate of the one-sided PSD of `z` (step `dx`) at `n`, Hann windows of
    /// `seg` samples with half overlap, by direct DFT at that frequency.
    fn welch(z: &[f64], dx: f64, seg: usize, n: f64) -> f64 {
        use std::f64::consts::{PI, TAU};
        let w: Vec<f64> = (0..seg)
            .map(|k| 0.5 * (1.0 - (TAU * k as f64 / seg as f64).cos()))
            .collect();
        let u: f64 = w.iter().map(|v| v * v).sum();
        let mut acc = 0.0;
        let mut count = 0;
        let mut s = 0;
        while s + seg <= z.len() {
            let (mut re, mut im) = (0.0, 0.0);
            for k in 0..seg {
                let ph = 2.0 * PI * n * k as f64 * dx;
                re += w[k] * z[s + k] * ph.cos();
                im -= w[k] * z[s + k] * ph.sin();
            }
            acc += (re * re + im * im) * 2.0 * dx / u;
            count += 1;
            s += seg / 2;
        }
        acc / count as f64
    }

    #[test]
    fn iso_classes_have_their_psd() {
        let dx = 0.1;
        for (class, seed) in [("A", 3), ("C", 7), ("E", 11)] {
            let spec = parse(&format!("iso8608:{class},length=1000")).unwrap();
            let (_, z) = profile_points(&spec, 1000.0, dx, seed).unwrap();
            let z = &z[(TAPER / dx) as usize + 1..];
            let Shape::Iso(iso) = &spec.shape else {
                unreachable!()
            };
            // Band-averaged Welch estimates at log-spaced frequencies.
            for &n in &[0.05, 0.1, 0.2, 0.5, 1.0, 2.0] {
                let seg = 512;
                let est: f64 = (0..5)
                    .map(|j| welch(z, dx, seg, n * (1.0 + 0.04 * (j as f64 - 2.0))))
                    .sum::<f64>()
                    / 5.0;
                let target = iso.gd(n);
                let ratio = est / target;
                assert!(
                    (0.7..1.3).contains(&ratio),
                    "class {class} n={n}: estimate {est:e} vs target {target:e}"
                );
            }
            // Variance: integral of Gd over the band.
            let var = z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64;
            let target = iso.gd0() * N0 * N0 * (1.0 / iso.nmin - 1.0 / iso.nmax);
            assert!(
                (var / target - 1.0).abs() < 0.3,
                "{class}: var {var} vs {target}"
            );
        }
    }

    #[test]
    fn iso_is_seeded_and_band_limited() {
        let spec = parse("iso8608:C").unwrap();
        let a = profile_points(&spec, 100.0, 0.05, 5).unwrap().1;
        let b = profile_points(&spec, 100.0, 0.05, 5).unwrap().1;
        let c = profile_points(&spec, 100.0, 0.05, 6).unwrap().1;
        assert_eq!(a, b);
        assert_ne!(a, c);
        // A coarse step drops harmonics above its Nyquist.
        let tp = spec
            .realise(&Realise {
                dx: 0.5,
                ..Realise::default()
            })
            .unwrap();
        let Profile::Random(h) = tp.left else {
            unreachable!()
        };
        assert!(h.n.iter().all(|&n| n < 1.0));
        assert!(h.n.iter().any(|&n| n > 0.99));
        // Fast sampling agrees with direct evaluation, slopes included.
        let tp = spec.realise(&Realise::default()).unwrap();
        let s = tp.left.sample(3.0, 0.01, 2000);
        assert_relative_eq!(s[1500], tp.left.z(18.0), epsilon = 1e-9);
        let (z, d) = tp.left.sample_with_slope(-1.0, 0.01, 2000);
        for k in [0, 150, 777, 1999] {
            let (ze, de) = tp.left.eval(-1.0 + k as f64 * 0.01);
            assert_relative_eq!(z[k], ze, epsilon = 1e-9);
            assert_relative_eq!(d[k], de, epsilon = 1e-8);
        }
    }

    /// The FFT (chirp-z) sampling of a long run against the direct sum and against the
    /// phasors, heights and slopes, on a coherent right track (two harmonics per index) with
    /// a delay (a negative start, as for a rear axle).
    #[test]
    fn chirp_sampling_equals_the_direct_sum() {
        let spec = parse("iso8608:D,nc=0.2").unwrap();
        let tp = spec
            .realise(&Realise {
                tracks: Tracks::Coherent,
                length: 600.0,
                dx: 0.01,
                ..Realise::default()
            })
            .unwrap();
        let Profile::Random(h) = &tp.right else {
            unreachable!()
        };
        assert!(h.dn > 0.0 && h.n.len() > 1000);
        let (x0, dx, count) = (-2.7, 0.013, 40_000);
        assert!(h.n.len() * count >= CHIRP_MIN_WORK);
        let (z, d) = h.sample_chirp(x0, dx, count, true).expect("on the grid");
        let d = d.expect("slopes");
        let mut zp = vec![0.0; count];
        let mut dp = vec![0.0; count];
        h.sample_phasors(x0, dx, count, &mut zp, Some(&mut dp));
        let amp = zp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let damp = dp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in (0..count).step_by(997).chain([count - 1]) {
            let (ze, de) = h.eval(x0 + k as f64 * dx);
            assert!((z[k] - ze).abs() <= 1e-10 * amp, "z[{k}]: {} vs {ze}", z[k]);
            assert!(
                (d[k] - de).abs() <= 1e-9 * damp,
                "dz[{k}]: {} vs {de}",
                d[k]
            );
        }
        let worst = z
            .iter()
            .zip(&zp)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst <= 1e-10 * amp, "chirp vs phasors: {worst} of {amp}");
        // Many other runs: lengths, steps, starts and sizes drawn from a seeded generator,
        // every track kind, each against the direct sum.
        let mut rng = SplitMix64::new(0x00C4_12B0);
        for case in 0..12 {
            let tracks = [Tracks::Identical, Tracks::Independent, Tracks::Coherent][case % 3];
            let length = 250.0 + 900.0 * rng.next_f64();
            let dx = 0.004 + 0.06 * rng.next_f64();
            let tp = parse("iso8608:C")
                .unwrap()
                .realise(&Realise {
                    tracks,
                    length,
                    dx,
                    seed: case as u64,
                })
                .unwrap();
            let Profile::Random(h) = &tp.right else {
                unreachable!()
            };
            let x0 = -6.0 + 12.0 * rng.next_f64();
            let count = 2000 + (60_000.0 * rng.next_f64()) as usize;
            let (z, d) = h.sample_chirp(x0, dx, count, true).expect("on the grid");
            let d = d.expect("slopes");
            let amp: f64 = h.a.iter().sum();
            let damp: f64 =
                h.a.iter()
                    .zip(&h.n)
                    .map(|(a, n)| a * n * std::f64::consts::TAU)
                    .sum();
            for k in [0, 1, count / 3, count / 2 + 7, count - 1] {
                let (ze, de) = h.eval(x0 + k as f64 * dx);
                assert!((z[k] - ze).abs() <= 1e-10 * amp, "case {case} z[{k}]");
                assert!((d[k] - de).abs() <= 1e-9 * damp, "case {case} dz[{k}]");
            }
        }
        // Frequencies off the grid: no FFT, the phasors take over.
        let mut off = h.clone();
        off.n[0] += 0.25 * off.dn;
        assert!(off.sample_chirp(x0, dx, count, false).is_none());
    }

    #[test]
    fn tracks_identical_independent_coherent() {
        let spec = parse("iso8608:D").unwrap();
        let corr = |t: Tracks| {
            let tp = spec
                .realise(&Realise {
                    tracks: t,
                    length: 400.0,
                    ..Realise::default()
                })
                .unwrap();
            let l = tp.left.sample(0.0, 0.05, 8000);
            let r = tp.right.sample(0.0, 0.05, 8000);
            let lr: f64 = l.iter().zip(&r).map(|(a, b)| a * b).sum();
            let ll: f64 = l.iter().map(|a| a * a).sum();
            let rr: f64 = r.iter().map(|a| a * a).sum();
            (lr / (ll * rr).sqrt(), rr / ll)
        };
        assert_relative_eq!(corr(Tracks::Identical).0, 1.0, epsilon = 1e-12);
        let (ci, _) = corr(Tracks::Independent);
        let (cc, power) = corr(Tracks::Coherent);
        // Long waves dominate the variance and are coherent: clearly correlated, and
        // more than independent tracks; the right track keeps the class power.
        assert!(ci.abs() < 0.5, "independent {ci}");
        assert!(cc > 0.6 && cc < 0.999, "coherent {cc}");
        assert!((power - 1.0).abs() < 0.35, "power ratio {power}");
    }

    #[test]
    fn coherent_tracks_by_default_only_with_left_and_right_roads() {
        // The contacts of the quarter, bicycle, half and full cars (the bundled models'
        // positions; analysis's tests read them from the files).
        let qcm = [(0.0, 0.0)];
        let bcm = [(1.2, 0.0), (-1.6, 0.0)];
        let hcm = [(0.0, 0.75), (0.0, -0.75)];
        let fcm = [(1.2, 0.75), (1.2, -0.75), (-1.6, 0.75), (-1.6, -0.75)];
        let want = [
            Tracks::Identical,
            Tracks::Identical,
            Tracks::Coherent,
            Tracks::Coherent,
        ];
        for (pos, want) in [&qcm[..], &bcm, &hcm, &fcm].into_iter().zip(want) {
            assert_eq!(
                default_tracks(&Placement::from_positions(pos)),
                want,
                "{pos:?}"
            );
        }
    }

    #[test]
    fn rear_input_is_delayed_by_the_wheelbase() {
        let pl = Placement::from_positions(&[(1.2, 0.0), (-1.6, 0.0)]);
        assert_relative_eq!(pl.delay[0], 0.0);
        assert_relative_eq!(pl.delay[1], 2.8, epsilon = 1e-12);
        let tp = parse("step:0.1")
            .unwrap()
            .realise(&Realise::default())
            .unwrap();
        let (mut z, mut zd) = ([0.0; 2], [0.0; 2]);
        let v = 10.0;
        pl.at(&tp, v, 0.279, &mut z, &mut zd);
        assert_eq!(z, [0.1, 0.0]);
        pl.at(&tp, v, 0.2801, &mut z, &mut zd);
        assert_eq!(z, [0.1, 0.1]);
    }
}
