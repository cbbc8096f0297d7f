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
//! [`KINDS`] is the one list of the kinds and their keys: the parser, its messages
//! ([`spec_help`]) and `sprung road --help` ([`help`]) read it.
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
//! | `file:PATH.csv[,x0=X][,track=T]` | measured profile, columns `x,z` (header optional), linear between points, end values held, shifted by `x0`; a header `t,z` makes it a profile in time ([`RoadSpec::in_time`], read at a speed by [`RoadSpec::at_speed`]); the file's format in [`CSV_HELP`]; a path holding commas is read as written up to a trailing `,x0=`/`,track=` item |
//!
//! # ISO 8608 random roads
//! Harmonic superposition (Agostinacchio et al. 2014, eq. 8) at the class *mean*
//! one-sided displacement PSD `Gd(n) = Gd(n0) (n/n0)^-2`, `n0 = 0.1` cycle/m,
//! `Gd(n0) = 16, 64, 256, ... 262144 e-6 m^3` for A..H:
//! `z(x) = sum_i sqrt(2 Gd(n_i) dn) cos(2 pi n_i x + phi_i)`, `n_i = i dn`, `dn = 1/length`,
//! for `nmin <= n_i <= nmax` (default band 0.011-2.83 cycle/m, length 250 m, or longer
//! when the run needs it: the profile repeats after `length`). Phases are uniform, drawn
//! from the workspace's seeded SplitMix64 generator (`sprung_exact::rng`, written by hand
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

use sprung_exact::fmt::num;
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
    #[error("{}:{line}:1: x = {x_n} does not increase; expected strictly increasing x", path.display(), x_n = num(*.x))]
    NotIncreasing {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The value.
        x: f64,
    },
    /// A profile line that is not two numbers.
    #[error("{}:{line}:{col}: {problem}; expected two numbers `x,z` (m), found `{text}`", path.display())]
    BadLine {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (in characters) of the field at fault, or 1 for the whole line.
        col: usize,
        /// What is wrong with it.
        problem: String,
        /// The line as written.
        text: String,
    },
    /// A profile path that names something other than a regular file (a folder, a FIFO, a
    /// device), refused before it is opened.
    #[error("{}: is {what}, not a file; expected a CSV file with `x,z` columns", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it names ("a folder", "a FIFO (named pipe)", ...).
        what: &'static str,
    },
    /// A profile file larger than [`MAX_PROFILE_BYTES`].
    #[error("{}: {bytes} bytes; expected a road profile of at most {max} bytes (256 MiB)", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size, or what was read of it when it grew while read, bytes.
        bytes: u64,
        /// The limit, bytes.
        max: u64,
    },
    /// A profile file that is not UTF-8 text.
    #[error("{}:{line}:{col}: not UTF-8 text; expected a CSV text file with `x,z` columns", path.display())]
    NotText {
        /// The file.
        path: PathBuf,
        /// 1-based line of the first invalid byte.
        line: usize,
        /// 1-based column (in characters) of the first invalid byte.
        col: usize,
    },
    /// A profile with fewer than two points.
    #[error("{}: expected at least two points `x,z`", .0.display())]
    TooFewPoints(PathBuf),
    /// A random road sampled too coarsely for its band.
    #[error("road `{spec}`: sampling step {dx_n} m has Nyquist {nyquist_n} cycle/m, below the band start {nmin_n} cycle/m; expected a finer step", dx_n = num(*.dx), nyquist_n = num(*.nyquist), nmin_n = num(*.nmin))]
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
    #[error("--dx {v0}: expected a positive step (m)", v0 = num(*.0))]
    Dx(f64),
    /// A profile in time (its header names the first column `t`) where no speed turns it
    /// into distance.
    #[error("road `{0}`: the profile is in time (its header names the first column `t`); only `sprung simulate` reads a profile in time (at its --speed); expected a profile in distance (header `x,z`, or none)")]
    InTime(String),
    /// A speed that is not positive and finite, for a profile in time.
    #[error("--speed {v0}: expected a positive speed (m/s) to read a road profile in time", v0 = num(*.0))]
    Speed(f64),
    /// A bad `--length`.
    #[error("--length {v0}: expected a positive length (m)", v0 = num(*.0))]
    Length(f64),
    /// Too many profile points, refused before any is computed.
    #[error("--length {length_n} --dx {dx_n}: {} points; expected at most 2e7", count_text(*count), length_n = num(*.length), dx_n = num(*.dx))]
    TooManyPoints {
        /// Length, m.
        length: f64,
        /// Step, m.
        dx: f64,
        /// Points asked for (`u128::MAX`: beyond counting).
        count: u128,
    },
    /// A random road realised over so long a run that its harmonics would not fit in
    /// memory, refused before any is drawn.
    #[error("road `{spec}`: {count_n} harmonics over {length_n} m; expected at most {max} (a shorter run, or a narrower band)", count_n = num(*.count), length_n = num(*.length))]
    TooManyHarmonics {
        /// The spec.
        spec: String,
        /// The harmonics the band and the length make.
        count: f64,
        /// The length the profile must cover without repeating, m.
        length: f64,
        /// The most harmonics.
        max: f64,
    },
}

/// The number of points of [`RoadError::TooManyPoints`] as written in its message.
fn count_text(count: u128) -> String {
    if count == u128::MAX {
        "more than 1e36".to_string()
    } else {
        count.to_string()
    }
}

/// Largest road profile file read, bytes (256 MiB): checked on the file's metadata before
/// it is opened, and again on what is read, so a file that grows while read stops there.
pub const MAX_PROFILE_BYTES: u64 = 256 << 20;

/// Most harmonics of a realised random road ([`RoadSpec::realise`]; the spec's own
/// `length=` is held to the same bound when it is parsed).
pub const MAX_HARMONICS: f64 = 2.0e6;

/// Most points [`profile_points`] samples.
pub const MAX_POINTS: u128 = 20_000_000;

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
    #[error("`{key}={value_n}`: expected a positive number", value_n = num(*.value))]
    NotPositive {
        /// The key.
        key: String,
        /// The value.
        value: f64,
    },
    /// An argument the kind does not take.
    #[error("`{item}` is not an argument of {kind}; {}", spec_help())]
    Unused {
        /// The item as written.
        item: String,
        /// The road kind.
        kind: String,
    },
    /// `file:` without a path.
    #[error("expected file:PATH.csv[,x0=X][,track=left|right|both]")]
    NoPath,
    /// A `track=` word that does not exist.
    #[error("track={0}: expected left, right or both")]
    Track(String),
    /// A bad number of bumps.
    #[error("n={0}: expected a whole number of bumps up to 10000")]
    Count(f64),
    /// Bumps that overlap.
    #[error("spacing={spacing_n} is shorter than the bump length l={l_n}; expected spacing >= l", spacing_n = num(*.spacing), l_n = num(*.l))]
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
    #[error("nmin={nmin_n} >= nmax={nmax_n}: expected nmin < nmax (cycle/m)", nmin_n = num(*.nmin), nmax_n = num(*.nmax))]
    Band {
        /// Band start, cycle/m.
        nmin: f64,
        /// Band end, cycle/m.
        nmax: f64,
    },
    /// Too many harmonics (more than [`MAX_HARMONICS`]).
    #[error("{0} harmonics; expected at most 2e6 (shorten length or the band)")]
    Harmonics(f64),
    /// A kind that does not exist.
    #[error("unknown kind `{0}`; {help}", help = spec_help())]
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
    /// Whether the profile is in time: a [`Shape::Table`] read from a file whose header
    /// names its first column `t` or `time` (seconds, not metres). It is read at a speed
    /// ([`RoadSpec::at_speed`]: `x = v t`); [`RoadSpec::realise`] refuses it before.
    pub in_time: bool,
}

/// One road kind of a spec: its names, its arguments and what it draws. [`KINDS`] is the
/// one list, read by the parser (which names exist), its messages (the list of
/// [`spec_help`], each kind's example) and `sprung road --help` ([`help`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kind {
    /// Every name the kind is written with, the main one first.
    pub names: &'static [&'static str],
    /// How many of `names` the one-line list of [`spec_help`] shows.
    pub shown: usize,
    /// Its arguments in short, as the one-line list shows them (`h=H,l=L`; empty: none).
    pub args: &'static str,
    /// Every key it takes besides `track=`, with their other names and defaults.
    pub keys: &'static str,
    /// The profile it draws.
    pub profile: &'static str,
    /// A complete spec of it.
    pub example: &'static str,
}

/// Every road kind, in the order the messages and the help list them.
pub const KINDS: &[Kind] = &[
    Kind {
        names: &["step"],
        shown: 1,
        args: "H",
        keys: "h=H (or height=, or a bare first value), x0=X (or start=, default 0)",
        profile: "H for x >= x0",
        example: "step:0.1",
    },
    Kind {
        names: &["cleat", "pulse", "rect"],
        shown: 2,
        args: "h=H,l=L",
        keys: "h=H (or height=, or bare), l=L (or length=), x0=X (default 0)",
        profile: "a rectangular cleat, H on x0 <= x < x0 + L (thesis eq. 4.1)",
        example: "cleat:h=0.05,l=0.5",
    },
    Kind {
        names: &["halfsine"],
        shown: 1,
        args: "h=H,l=L",
        keys: "h=H (or height=, or bare), l=L (or length=), x0=X (default 0)",
        profile: "H sin(pi s/L) on 0 <= s <= L, s = x - x0",
        example: "halfsine:h=0.05,l=2",
    },
    Kind {
        names: &["harmonic", "cosine"],
        shown: 1,
        args: "h=H,l=L",
        keys: "h=H (or height=, or bare), l=L (or length=), x0=X (default 0)",
        profile: "(H/2)(1 - cos(2 pi s/L)) on 0 <= s <= L",
        example: "harmonic:h=0.05,l=2",
    },
    Kind {
        names: &["bump"],
        shown: 1,
        args: "h=H,l=L[,shape=circular|harmonic|halfsine|cycloidal]",
        keys: "h=H (or height=, or bare), l=L (or length=), x0=X (default 0), shape=circular|harmonic|halfsine|cycloidal|cleat (default circular)",
        profile: "a bump; circular: the arc of radius R = (L^2/4 + H^2)/(2H) through the ends and the crest",
        example: "bump:h=0.1,l=3.7",
    },
    Kind {
        names: &["cycloidal"],
        shown: 1,
        args: "h=H,l=L",
        keys: "h=H (or height=, or bare), l=L (or length=), x0=X (default 0)",
        profile: "H (2s/L - sin(4 pi s/L)/(2 pi)) rising to the crest at L/2, mirrored after",
        example: "cycloidal:h=0.1,l=3.7",
    },
    Kind {
        names: &["irc"],
        shown: 1,
        args: "",
        keys: "x0=X (default 0)",
        profile: "the IRC:99-1988 speed breaker, bump:h=0.1,l=3.7 (circular, R about 17 m)",
        example: "irc",
    },
    Kind {
        names: &["pothole"],
        shown: 1,
        args: "d=D,l=L",
        keys: "d=D (or depth=, h=, or bare; positive), l=L (or length=), x0=X (default 0), shape=cleat|harmonic|halfsine|cycloidal|circular (default cleat)",
        profile: "a dip of depth D, a negative cleat by default",
        example: "pothole:d=0.05,l=0.5",
    },
    Kind {
        names: &["sine"],
        shown: 1,
        args: "a=A,wl=W",
        keys: "a=A (or amplitude=, or bare), wl=W (or wavelength=, l=), x0=X (default 0)",
        profile: "A sin(2 pi s/W) for x >= x0",
        example: "sine:a=0.01,wl=5",
    },
    Kind {
        names: &["bumps"],
        shown: 1,
        args: "n=N,spacing=S,h=H,l=L",
        keys: "n=N (or count=; whole, up to 10000), spacing=S (or s=; S >= L), h=H (or height=, or bare), l=L (or length=), x0=X (default 0), shape=... (as bump:, default harmonic)",
        profile: "N equal bumps, their starts S apart",
        example: "bumps:n=3,spacing=10,h=0.05,l=1",
    },
    Kind {
        names: &["iso8608", "iso"],
        shown: 1,
        args: "A..H",
        keys: "the class A..H (bare, or class=), nmin= (default 0.011 cycle/m), nmax= (default 2.83 cycle/m), length= (or l=; the profile repeats after it, default 250 m or the run), nc= (coherence corner of --tracks coherent, default 0.1 cycle/m)",
        profile: "an ISO 8608 random road of the class's mean PSD Gd(n0) (n/n0)^-2, faded in over its first 5 m",
        example: "iso8608:C",
    },
    Kind {
        names: &["file"],
        shown: 1,
        args: "PATH.csv",
        keys: "the path, then x0=X (or start=; the profile's x is shifted by X, default 0); a path holding commas is read as written up to a trailing `,x0=`, `,start=`, `,track=` or `,side=` item",
        profile: "a measured profile, linear between points, end values held; in distance, or in time when the header's first name is `t` or `time`",
        example: "file:profile.csv",
    },
];

/// The key every kind takes.
pub const TRACK_KEY: &str = "track=left|right|both (or side=; default both)";

/// The one-line list of the kinds used in error messages: `expected one of: step:H, ...`.
pub fn spec_help() -> String {
    let items: Vec<String> = KINDS
        .iter()
        .flat_map(|k| {
            k.names[..k.shown].iter().map(move |n| {
                if k.args.is_empty() {
                    (*n).to_string()
                } else {
                    format!("{n}:{}", k.args)
                }
            })
        })
        .collect();
    format!(
        "expected one of: {} (optional x0=X, track=left|right|both)",
        items.join(", ")
    )
}

/// The format of a measured profile file, for the help.
pub const CSV_HELP: &str = "A profile file is UTF-8 text (a byte-order mark is dropped) of at most 256 MiB, a regular file (not a folder, FIFO or device): one point `x,z` (m) a line, the two numbers separated by `,`, `;` or a tab, x strictly increasing, at least two points; blank lines and lines starting with `#` are skipped. The first line may be a header of two names (`x,z`, `distance;height`); a first line that is neither two names nor two numbers is an error. A header whose first name is `t` or `time` (`t,z`, `time (s);height`) makes the profile one in time, `t` in s (and its `x0=` too), which `sprung simulate` reads at its --speed (every other command refuses it); without a header or with any other first name the profile is in distance. Numbers take a decimal point: `0,5;0,01` (a decimal comma) is an error at its place, never read as other numbers, and so is a third column.";

/// Every road kind with its keys, for `sprung road --help` and the `--road` arguments.
pub fn help() -> String {
    let mut s = String::from(
        "A road spec is KIND or KIND:ARGS, ARGS a comma list of key=value (a bare first value is the height, or the class of iso8608). Lengths in m. Every obstacle starts at x0 (default 0) and is zero before it. Every kind takes ",
    );
    s.push_str(TRACK_KEY);
    s.push_str(", to put it on one wheel track only.\n");
    for k in KINDS {
        s.push_str("\n  ");
        s.push_str(k.names[0]);
        if !k.args.is_empty() {
            s.push(':');
            s.push_str(k.args);
        }
        if k.names.len() > 1 {
            s.push_str(" (also ");
            s.push_str(&k.names[1..].join(":, "));
            s.push_str(":)");
        }
        s.push_str(&format!(
            "\n      {}\n      keys: {}\n      e.g. {}\n",
            k.profile, k.keys, k.example
        ));
    }
    s.push('\n');
    s.push_str(CSV_HELP);
    s
}

/// The kind a spec's name means.
fn kind_named(name: &str) -> Option<&'static Kind> {
    KINDS.iter().find(|k| k.names.contains(&name))
}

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

    fn finish_ref(&self) -> Result<(), RoadError> {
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
    let (name, rest) = spec_t.split_once(':').unwrap_or((spec_t, ""));
    let Some(k) = kind_named(name.trim()) else {
        return spec_err(spec, SpecProblem::UnknownKind(name.trim().to_string()));
    };
    let kind = k.names[0];
    let (path, rest) = if kind == "file" {
        let (path, keys) = split_file_args(rest);
        if path.is_empty() {
            return spec_err(spec, SpecProblem::NoPath);
        }
        (Some(PathBuf::from(path)), keys)
    } else {
        (None, rest)
    };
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
    let mut in_time = false;
    let shape = match kind {
        "file" => {
            let x0 = a.num(&["x0", "start"], Some(0.0))?;
            // Checked before the file is read.
            a.finish_ref()?;
            let path = path.unwrap_or_default();
            let t = read_table(&path)?;
            in_time = t.in_time;
            let (mut x, z) = (t.x, t.z);
            if x0 != 0.0 {
                x.iter_mut().for_each(|v| *v += x0);
            }
            Shape::Table { path, x, z }
        }
        "step" => Shape::Step {
            h: a.num(&["h", "height", ""], None)?,
            x0: a.num(&["x0", "start"], Some(0.0))?,
        },
        "cleat" => bump(&mut a, BumpShape::Cleat, 1.0)?,
        "halfsine" => bump(&mut a, BumpShape::HalfSine, 1.0)?,
        "harmonic" => bump(&mut a, BumpShape::Harmonic, 1.0)?,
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
        "iso8608" => {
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
            if length * (nmax - nmin) > MAX_HARMONICS {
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
    a.finish_ref()?;
    Ok(RoadSpec {
        text: spec.to_string(),
        shape,
        side,
        in_time,
    })
}

/// A profile file as read: its points and whether its first column is time.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The first column, strictly increasing (m, or s when `in_time`).
    pub x: Vec<f64>,
    /// The second column.
    pub z: Vec<f64>,
    /// Whether the header names the first column `t` or `time` ([`is_time_name`]); a file
    /// without a header is in distance.
    pub in_time: bool,
}

/// Whether a header's first name says time: `t` or `time`, alone or followed by a unit
/// (`t (s)`, `time[s]`, `t_s`), in any case.
pub fn is_time_name(name: &str) -> bool {
    let n = name.trim().to_ascii_lowercase();
    let word: String = n.chars().take_while(|c| c.is_ascii_alphabetic()).collect();
    word == "t" || word == "time"
}

/// Reads a measured profile: CSV with columns `x,z` (m), an optional header line, `#`
/// comments; `x` strictly increasing (the format in [`CSV_HELP`]).
///
/// The path must name a regular file of at most [`MAX_PROFILE_BYTES`], checked on its
/// metadata before it is opened (a FIFO would block the open, a device would never end),
/// and the file is read through a bounded reader, so one that grows while read stops at
/// the limit. A UTF-8 byte-order mark is dropped.
///
/// Every line is read or refused: the first line is a header only when it is two names
/// (each starting with a letter, none a number: `x,z`, `distance (m);height (m)`), so a
/// mistyped first point (`0.O,0.1`) is an error at its place, not a dropped header. A
/// decimal comma is an error with a hint rather than a guess: `0,5,0,01` could be four
/// numbers or two, and reading `0,5;0,01` but not the other would make the format
/// depend on the separator.
///
/// # Errors
/// A missing file, something other than a regular file, a file too large, text that is
/// not UTF-8, a bad field (with `file:line:col`), too few points, `x` not increasing.
pub fn read_csv(path: &Path) -> Result<(Vec<f64>, Vec<f64>), RoadError> {
    let t = read_table(path)?;
    Ok((t.x, t.z))
}

/// Reads a profile file as [`read_csv`] does, and whether its header names the first
/// column time ([`Table::in_time`]): the one reader of road profiles in distance or in
/// time and of the time series of `sprung simulate --force`.
///
/// # Errors
/// As [`read_csv`].
pub fn read_table(path: &Path) -> Result<Table, RoadError> {
    let text = read_profile_text(path)?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let (mut xs, mut zs) = (Vec::new(), Vec::new());
    let mut first = true;
    let mut in_time = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let was_first = std::mem::replace(&mut first, false);
        let fields = split_fields(raw);
        if was_first && is_header(&fields) {
            in_time = is_time_name(fields[0].1);
            continue;
        }
        let bad = |col: usize, problem: String| RoadError::BadLine {
            path: path.to_path_buf(),
            line: i + 1,
            col,
            problem,
            text: line.to_string(),
        };
        let (x, z) = point(&fields).map_err(|(col, problem)| bad(col, problem))?;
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
    if xs.len() < 2 {
        return Err(RoadError::TooFewPoints(path.to_path_buf()));
    }
    Ok(Table {
        x: xs,
        z: zs,
        in_time,
    })
}

/// The text of a profile file: a regular file of at most [`MAX_PROFILE_BYTES`], checked
/// before it is opened, read through `Read::take`.
fn read_profile_text(path: &Path) -> Result<String, RoadError> {
    use std::io::Read as _;
    let read_err = |source| RoadError::Read {
        path: path.to_path_buf(),
        source,
    };
    let not_a_file = |t: std::fs::FileType| RoadError::NotAFile {
        path: path.to_path_buf(),
        what: file_kind(t),
    };
    let too_large = |bytes| RoadError::TooLarge {
        path: path.to_path_buf(),
        bytes,
        max: MAX_PROFILE_BYTES,
    };
    let meta = std::fs::metadata(path).map_err(read_err)?;
    if !meta.is_file() {
        return Err(not_a_file(meta.file_type()));
    }
    if meta.len() > MAX_PROFILE_BYTES {
        return Err(too_large(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(read_err)?;
    // What was opened is what was checked (not a FIFO swapped in since).
    let meta = file.metadata().map_err(read_err)?;
    if !meta.is_file() {
        return Err(not_a_file(meta.file_type()));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.take(MAX_PROFILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    let read = u64::try_from(bytes.len()).unwrap_or(u64::MAX);
    if read > MAX_PROFILE_BYTES {
        return Err(too_large(read));
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        // Valid by construction: the prefix `from_utf8` accepted.
        let good = std::str::from_utf8(good).unwrap_or("");
        let line_start = good.rfind('\n').map_or(0, |n| n + 1);
        RoadError::NotText {
            path: path.to_path_buf(),
            line: good.matches('\n').count() + 1,
            col: good[line_start..].chars().count() + 1,
        }
    })
}

/// What a file type that is not a regular file is, for [`RoadError::NotAFile`].
fn file_kind(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// A line's fields, trimmed, with the 1-based column of each (in characters): split at
/// `;` when the line has one, else at tabs when it has one, else at `,`.
fn split_fields(line: &str) -> Vec<(usize, &str)> {
    let sep = if line.contains(';') {
        ';'
    } else if line.contains('\t') {
        '\t'
    } else {
        ','
    };
    let mut out = Vec::new();
    let mut start = 0;
    for piece in line.split(sep) {
        let lead = piece.len() - piece.trim_start().len();
        let col = line[..start + lead].chars().count() + 1;
        out.push((col, piece.trim()));
        start += piece.len() + sep.len_utf8();
    }
    out
}

/// Whether a first line is a header: two names, each starting with a letter and neither
/// a number nor holding a decimal fraction (`O.5` is a mistyped number, not a name).
fn is_header(fields: &[(usize, &str)]) -> bool {
    fields.len() == 2
        && fields.iter().all(|(_, f)| {
            f.chars().next().is_some_and(char::is_alphabetic)
                && f.parse::<f64>().is_err()
                && !f
                    .as_bytes()
                    .windows(2)
                    .any(|w| w[0] == b'.' && w[1].is_ascii_digit())
        })
}

/// The point `(x, z)` of a data line's fields, or the column and the problem.
fn point(fields: &[(usize, &str)]) -> Result<(f64, f64), (usize, String)> {
    let digits = |f: &str| {
        let f = f.strip_prefix(['-', '+']).unwrap_or(f);
        !f.is_empty() && f.bytes().all(|b| b.is_ascii_digit())
    };
    match fields {
        [_] => return Err((1, "one field".to_string())),
        [_, _] => {}
        [a, b, c, d] if [a, b, c, d].iter().all(|f| digits(f.1)) => {
            return Err((
                1,
                format!(
                    "four whole numbers, as if written with decimal commas; write `{}.{},{}.{}`",
                    a.1, b.1, c.1, d.1
                ),
            ))
        }
        [_, _, third, ..] => {
            return Err((third.0, format!("a third field `{}`", third.1)));
        }
        [] => return Err((1, "no field".to_string())),
    }
    let num = |&(col, f): &(usize, &str)| -> Result<f64, (usize, String)> {
        match f.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err((col, format!("`{f}` is not a finite number"))),
            Err(_) if f.is_empty() => Err((col, "an empty field".to_string())),
            Err(_) if f.replacen(',', ".", 1).parse::<f64>().is_ok() => Err((
                col,
                format!(
                    "`{f}` has a decimal comma; write `{}`",
                    f.replacen(',', ".", 1)
                ),
            )),
            Err(_) => Err((col, format!("`{f}` is not a number"))),
        }
    };
    Ok((num(&fields[0])?, num(&fields[1])?))
}

/// The workspace's one seeded generator, which draws the random phases.
pub use sprung_exact::rng::SplitMix64;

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
    /// The profile at a speed: a profile in time ([`RoadSpec::in_time`]) becomes the
    /// profile in distance `x = v t` it is at `v` m/s; any other is itself.
    ///
    /// # Errors
    /// A speed that is not positive and finite, for a profile in time.
    pub fn at_speed(&self, v: f64) -> Result<RoadSpec, RoadError> {
        if !self.in_time {
            return Ok(self.clone());
        }
        if !(v > 0.0 && v.is_finite()) {
            return Err(RoadError::Speed(v));
        }
        let mut out = self.clone();
        if let Shape::Table { x, .. } = &mut out.shape {
            x.iter_mut().for_each(|t| *t *= v);
        }
        out.in_time = false;
        Ok(out)
    }

    /// Fixes the random phases and the band of a random road.
    ///
    /// # Errors
    /// A sampling step too coarse for any harmonic of the band.
    pub fn realise(&self, o: &Realise) -> Result<TrackPair, RoadError> {
        if self.in_time {
            return Err(RoadError::InTime(self.text.clone()));
        }
        let (left, right) = match &self.shape {
            Shape::Iso(iso) => {
                let len = iso.length.max(o.length);
                let dn = 1.0 / len;
                let nyq = 0.5 / o.dx;
                let top = iso.nmax.min(nyq * (1.0 - 1e-9));
                // Counted in floating point before any harmonic is drawn: a long run
                // (`length` from a huge duration) must be refused, not allocated.
                // (An infinite length makes no number: refused too.)
                let harmonics = (top / dn).floor() - (iso.nmin / dn).ceil().max(1.0) + 1.0;
                if harmonics.is_nan() || harmonics > MAX_HARMONICS {
                    return Err(RoadError::TooManyHarmonics {
                        spec: self.text.clone(),
                        count: harmonics,
                        length: len,
                        max: MAX_HARMONICS,
                    });
                }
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
    profile_points_from(spec, 0, length, dx, seed)
}

/// [`profile_points`] with `lead` more points before `x = 0`, at `-lead dx, .., -dx`:
/// the level road ahead of an obstacle that starts at 0, so that a plot of a step or a
/// cleat at the origin shows its edge instead of starting on it.
///
/// # Errors
/// As [`profile_points`], and a `lead` that makes too many points.
pub fn profile_points_from(
    spec: &RoadSpec,
    lead: usize,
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
    // Counted in floating point and refused before anything is sampled: `as usize`
    // saturates, and a count of `usize::MAX + 1` wrapped to none (a header alone).
    let ratio = (length / dx).round();
    if ratio >= MAX_POINTS as f64 {
        let count = if ratio < 1e36 {
            ratio as u128 + 1
        } else {
            u128::MAX
        };
        return Err(RoadError::TooManyPoints { length, dx, count });
    }
    let count = ratio as usize + 1;
    if (lead as u128).saturating_add(count as u128) >= MAX_POINTS {
        return Err(RoadError::TooManyPoints {
            length,
            dx,
            count: (count + lead) as u128,
        });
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
    let start = -(lead as f64) * dx;
    // The samples at 0, dx, .. sampled from 0: the same numbers as without the lead.
    let mut z = if lead > 0 {
        p.sample(start, dx, lead)
    } else {
        Vec::new()
    };
    z.extend(p.sample(0.0, dx, count));
    let x = (0..lead + count)
        .map(|k| (k as f64 - lead as f64) * dx)
        .collect();
    Ok((x, z))
}

/// A complete example of a road kind, for messages.
fn example(kind: &str) -> &'static str {
    kind_named(kind).map_or("bump:h=0.1,l=3.7", |k| k.example)
}

/// The path of a `file:` spec and its trailing `key=value` items: the items are peeled
/// off the end while their key is one a file takes (`x0`, `start`, `track`, `side`), so
/// a path may hold commas (`file:a,b.csv,x0=2` reads `a,b.csv`).
fn split_file_args(rest: &str) -> (&str, &str) {
    let mut cut = rest.len();
    while let Some(i) = rest[..cut].rfind(',') {
        let item = &rest[i + 1..cut];
        let key = item.split_once('=').map(|(k, _)| k.trim());
        if !matches!(key, Some("x0" | "start" | "track" | "side")) {
            break;
        }
        cut = i;
    }
    let keys = rest.get(cut + 1..).unwrap_or("");
    (rest[..cut].trim(), keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lead before a step at the origin: level road, then the edge at 0, and the
    /// samples from 0 on exactly those without the lead.
    #[test]
    fn a_lead_shows_the_edge_at_the_origin() {
        let spec = parse("step:0.1").unwrap();
        let (x, z) = profile_points(&spec, 2.0, 0.5, 1).unwrap();
        let (lx, lz) = profile_points_from(&spec, 3, 2.0, 0.5, 1).unwrap();
        assert_eq!(lx[..3], [-1.5, -1.0, -0.5]);
        assert_eq!(lz[..3], [0.0; 3]);
        assert_eq!(lx[3..], x[..]);
        assert_eq!(lz[3..], z[..]);
        assert_eq!(z[0], 0.1);
        let iso = parse("iso8608:C").unwrap();
        let (_, a) = profile_points(&iso, 50.0, 0.1, 7).unwrap();
        let (_, b) = profile_points_from(&iso, 20, 50.0, 0.1, 7).unwrap();
        assert_eq!(b[20..], a[..]);
    }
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
        // one-sided limits inside each piece (sprung_analysis::nonlinear) rather than the edge.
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
        assert!(
            e.contains(":3:1: `zero` is not a number; expected two numbers"),
            "{e}"
        );
        std::fs::remove_file(&p).ok();
    }

    /// A fresh folder of this test's own under the system's temporary folder.
    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("sprung-road-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn read(dir: &Path, text: &[u8]) -> Result<(Vec<f64>, Vec<f64>), String> {
        let p = dir.join("road.csv");
        std::fs::write(&p, text).unwrap();
        read_csv(&p).map_err(|e| e.to_string())
    }

    #[test]
    fn csv_every_row_is_read_or_refused_at_its_place() {
        let d = temp_dir("rows");
        // A byte-order mark is dropped: the header is a header, the first point a point.
        let (x, z) = read(&d, "\u{feff}x,z\n0,0.5\n1,0.25\n".as_bytes()).unwrap();
        assert_eq!((x, z), (vec![0.0, 1.0], vec![0.5, 0.25]));
        let (x, _) = read(&d, "\u{feff}0,0.5\n1,0.25\n".as_bytes()).unwrap();
        assert_eq!(x, [0.0, 1.0]);
        // No header: the first row is a point; headers of names with units pass.
        for text in [
            "0;0.01\n1;0.02\n",
            "# measured\n\ndistance (m)\theight (m)\n0\t0.01\n1\t0.02\n",
            "x;z\n0;0.01\n1;0.02\n",
        ] {
            let (x, z) = read(&d, text.as_bytes()).unwrap();
            assert_eq!((x, z), (vec![0.0, 1.0], vec![0.01, 0.02]), "{text:?}");
        }
        for (text, want) in [
            // A decimal comma, with either separator.
            (
                "x;z\n0,5;0,01\n1,5;0,02\n",
                ":2:1: `0,5` has a decimal comma; write `0.5`",
            ),
            (
                "0;0\n1;0,02\n",
                ":2:3: `0,02` has a decimal comma; write `0.02`",
            ),
            (
                "0,5,0,01\n1,5,0,02\n",
                ":1:1: four whole numbers, as if written with decimal commas; write `0.5,0.01`",
            ),
            // A typo in the first row is not a header.
            ("0.O,0.1\n1,0.2\n2,0\n", ":1:1: `0.O` is not a number"),
            ("O.5,O.1\n1,0.2\n2,0\n", ":1:1: `O.5` is not a number"),
            ("x,0.1\n1,0.2\n2,0\n", ":1:1: `x` is not a number"),
            // Anywhere else, at the bad field's column.
            ("x,z\n0,0\n1, 2x\n", ":3:4: `2x` is not a number"),
            ("x,z\n0,0\n1,2,3\n", ":3:5: a third field `3`"),
            ("x,z\n0,0\n1\n", ":3:1: one field"),
            ("x,z\n0,0\n1,\n", ":3:3: an empty field"),
            ("x,z\n0,0\n1,inf\n", ":3:3: `inf` is not a finite number"),
            ("x,z\n0,0\n", "expected at least two points"),
        ] {
            let e = read(&d, text.as_bytes()).unwrap_err();
            assert!(e.contains(want), "{text:?}: {e}");
        }
        let e = read(&d, b"x,z\n0,0\n1,\xff\n").unwrap_err();
        assert!(e.contains(":3:3: not UTF-8 text"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn profile_paths_must_be_regular_files_of_bounded_size() {
        let d = temp_dir("kinds");
        // A FIFO: refused on its metadata, never opened (an open would block this test).
        let fifo = d.join("pipe.csv");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = read_csv(&fifo).unwrap_err().to_string();
            assert!(
                e.contains("pipe.csv: is a FIFO (named pipe), not a file"),
                "{e}"
            );
            let e = parse(&format!("file:{}", fifo.display()))
                .unwrap_err()
                .to_string();
            assert!(e.contains("FIFO"), "{e}");
        }
        let e = read_csv(&d).unwrap_err().to_string();
        assert!(e.contains(": is a folder, not a file"), "{e}");
        // Larger than the limit: sparse, so no disk is used.
        let big = d.join("big.csv");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_PROFILE_BYTES + 1).unwrap();
        let e = read_csv(&big).unwrap_err();
        assert!(
            matches!(e, RoadError::TooLarge { bytes, max, .. } if bytes == MAX_PROFILE_BYTES + 1 && max == MAX_PROFILE_BYTES),
            "{e:?}"
        );
        assert!(e
            .to_string()
            .contains("expected a road profile of at most 268435456 bytes"));
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_header_naming_time_makes_a_profile_in_time_read_at_a_speed() {
        let d = temp_dir("time");
        let (pt, px, pn) = (d.join("t.csv"), d.join("x.csv"), d.join("n.csv"));
        std::fs::write(&pt, "t (s),z\n0,0\n0.5,0.1\n1,0\n").unwrap();
        std::fs::write(&px, "x,z\n0,0\n0.5,0.1\n1,0\n").unwrap();
        std::fs::write(&pn, "0,0\n0.5,0.1\n1,0\n").unwrap();
        for name in ["t", "time", "T", "t_s", "Time [s]"] {
            assert!(is_time_name(name), "{name}");
        }
        for name in ["x", "distance", "tx", "times2", "height"] {
            assert!(!is_time_name(name), "{name}");
        }
        let t = parse(&format!("file:{},x0=0.25", pt.display())).unwrap();
        assert!(t.in_time);
        assert!(!parse(&format!("file:{}", px.display())).unwrap().in_time);
        assert!(!parse(&format!("file:{}", pn.display())).unwrap().in_time);
        // Refused where no speed makes it a distance.
        let e = t.realise(&Realise::default()).unwrap_err().to_string();
        assert!(e.contains("the profile is in time"), "{e}");
        // At 20 m/s the peak at t = 0.75 s (0.5 s shifted by x0 = 0.25 s) is at 15 m.
        let at = t.at_speed(20.0).unwrap();
        assert!(!at.in_time);
        let tp = at.realise(&Realise::default()).unwrap();
        assert_eq!(tp.left.z(15.0), 0.1);
        assert_relative_eq!(tp.left.z(10.0), 0.05, epsilon = 1e-15);
        assert!(t.at_speed(0.0).is_err());
        // A profile in distance is itself at any speed.
        let x = parse(&format!("file:{}", px.display())).unwrap();
        assert_eq!(x.at_speed(20.0).unwrap(), x);
    }

    #[test]
    fn file_specs_take_x0_and_track_and_paths_with_commas() {
        let d = temp_dir("keys");
        let p = d.join("a,b.csv");
        std::fs::write(&p, "x,z\n0,0\n1,0.1\n").unwrap();
        let path = p.display().to_string();
        let spec = parse(&format!("file:{path},x0=2,track=left")).unwrap();
        let Shape::Table { path: got, x, .. } = &spec.shape else {
            panic!("{spec:?}")
        };
        assert_eq!(got, &p);
        assert_eq!(x, &[2.0, 3.0]);
        assert_eq!(spec.side, Side::Left);
        let tp = spec.realise(&Realise::default()).unwrap();
        assert_relative_eq!(tp.left.z(2.5), 0.05, epsilon = 1e-15);
        assert_eq!(tp.right, Profile::Zero);
        // A path with a comma and no keys is read as written.
        let spec = parse(&format!("file:{path}")).unwrap();
        assert_eq!(spec.side, Side::Both);
        let spec = parse(&format!("file:{path}, start = -1 ,side=right")).unwrap();
        assert_eq!(spec.side, Side::Right);
        assert!(matches!(&spec.shape, Shape::Table { x, .. } if x == &[-1.0, 0.0]));
        for (s, want) in [
            (
                format!("file:{path},x0=abc"),
                "`x0=abc`: expected a finite number",
            ),
            (
                format!("file:{path},track=up"),
                "track=up: expected left, right or both",
            ),
            ("file:,x0=1".to_string(), "expected file:PATH.csv"),
        ] {
            let e = parse(&s).unwrap_err().to_string();
            assert!(e.contains(want), "{s}: {e}");
        }
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn one_list_of_kinds_for_the_parser_the_messages_and_the_help() {
        // The one-line list is what the messages have always said (the bad-input
        // snapshots quote it).
        assert_eq!(
            spec_help(),
            "expected one of: step:H, cleat:h=H,l=L, pulse:h=H,l=L, halfsine:h=H,l=L, harmonic:h=H,l=L, bump:h=H,l=L[,shape=circular|harmonic|halfsine|cycloidal], cycloidal:h=H,l=L, irc, pothole:d=D,l=L, sine:a=A,wl=W, bumps:n=N,spacing=S,h=H,l=L, iso8608:A..H, file:PATH.csv (optional x0=X, track=left|right|both)"
        );
        let help = help();
        let docs = include_str!("lib.rs");
        for k in KINDS {
            // Every name parses (the examples with the name swapped in), and the help
            // and the crate docs list it.
            for n in k.names {
                let ex = k.example.replacen(k.names[0], n, 1);
                if k.names[0] != "file" {
                    parse(&ex).unwrap_or_else(|e| panic!("{ex}: {e}"));
                    parse(&format!(
                        "{ex}{}track=right",
                        if ex.contains(':') { "," } else { ":" }
                    ))
                    .unwrap_or_else(|e| panic!("{ex} with a track: {e}"));
                }
                assert!(
                    help.contains(&format!("{n}:")) || help.contains(&format!("  {n}\n")),
                    "{n}"
                );
                assert!(docs.contains(&format!("`{n}")), "crate docs lack {n}");
            }
            assert!(
                help.contains(k.keys) && help.contains(k.profile),
                "{}",
                k.names[0]
            );
        }
        assert!(help.contains(TRACK_KEY) && help.contains(CSV_HELP));
        let e = parse("nosuch:1").unwrap_err().to_string();
        assert!(e.ends_with(&spec_help()), "{e}");
    }

    #[test]
    fn sizes_are_refused_before_anything_is_allocated() {
        let spec = parse("step:0.1").unwrap();
        for (length, dx, want) in [
            (
                1e19,
                0.05,
                "--length 1e19 --dx 0.05: 200000000000000000001 points; expected at most 2e7",
            ),
            (1e12, 1e-6, "1000000000000000001 points"),
            (1.0, 1e-300, "more than 1e36 points"),
            (2e7 * 0.05, 0.05, "20000001 points"),
        ] {
            let e = profile_points(&spec, length, dx, 1)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{length} {dx}: {e}");
        }
        // A random road over a run of 1e9 s at 20 m/s: counted, not drawn.
        let iso = parse("iso8608:C").unwrap();
        let e = iso
            .realise(&Realise {
                length: 2e10,
                dx: 0.04,
                ..Realise::default()
            })
            .unwrap_err();
        let inf = iso.realise(&Realise {
            length: f64::INFINITY,
            ..Realise::default()
        });
        assert!(
            matches!(inf, Err(RoadError::TooManyHarmonics { .. })),
            "{inf:?}"
        );
        assert!(
            matches!(e, RoadError::TooManyHarmonics { count, .. } if count > 1e10),
            "{e:?}"
        );
        assert!(e.to_string().contains("expected at most 2000000"), "{e}");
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
