//! The typed model: every name resolved to an index, every unit checked.
//!
//! This is what the rest of the workspace consumes. It is still exact and symbolic:
//! coefficients are [`PExpr`] trees over parameter indices and exact rationals; nothing
//! here is evaluated in floating point except parameter values themselves.

use crate::ast::DofKind;
use crate::diag::{Diagnostic, Diagnostics, Loc};
use crate::units::Dim;
use sprung_exact::fmt::num;
use sprung_exact::Rational;

/// An expression of parameters with exact rational numbers.
#[derive(Clone, Debug, PartialEq)]
pub enum PExpr {
    /// An exact number.
    Num(Rational),
    /// A parameter, by index into [`Model::params`].
    Param(usize),
    /// `-a`
    Neg(Box<PExpr>),
    /// `a + b`
    Add(Box<PExpr>, Box<PExpr>),
    /// `a - b`
    Sub(Box<PExpr>, Box<PExpr>),
    /// `a * b`
    Mul(Box<PExpr>, Box<PExpr>),
    /// `a / b`
    Div(Box<PExpr>, Box<PExpr>),
    /// `a ^ n`
    Pow(Box<PExpr>, i32),
}

impl PExpr {
    /// The number one.
    pub fn one() -> PExpr {
        PExpr::Num(Rational::ONE)
    }

    /// Evaluates at parameter values (indexed like [`Model::params`]).
    pub fn eval(&self, v: &[f64]) -> f64 {
        match self {
            PExpr::Num(r) => r.to_f64(),
            PExpr::Param(i) => v.get(*i).copied().unwrap_or(f64::NAN),
            PExpr::Neg(a) => -a.eval(v),
            PExpr::Add(a, b) => a.eval(v) + b.eval(v),
            PExpr::Sub(a, b) => a.eval(v) - b.eval(v),
            PExpr::Mul(a, b) => a.eval(v) * b.eval(v),
            PExpr::Div(a, b) => a.eval(v) / b.eval(v),
            PExpr::Pow(a, n) => a.eval(v).powi(*n),
        }
    }

    /// The exact Laurent polynomial of this expression (derived parameters stay atoms).
    /// `Ok(None)` when it divides by a sum, which no Laurent polynomial holds.
    ///
    /// # Errors
    /// Overflow of the exact arithmetic.
    pub fn to_expr(&self) -> Result<Option<sprung_exact::Expr>, sprung_exact::Overflow> {
        use sprung_exact::Expr;
        Ok(Some(match self {
            PExpr::Num(r) => Expr::constant(*r),
            PExpr::Param(i) => Expr::param(*i)?,
            PExpr::Neg(a) => match a.to_expr()? {
                Some(a) => a.neg()?,
                None => return Ok(None),
            },
            PExpr::Add(a, b) | PExpr::Sub(a, b) | PExpr::Mul(a, b) | PExpr::Div(a, b) => {
                let (Some(x), Some(y)) = (a.to_expr()?, b.to_expr()?) else {
                    return Ok(None);
                };
                match self {
                    PExpr::Add(..) => x.add(&y)?,
                    PExpr::Sub(..) => x.sub(&y)?,
                    PExpr::Mul(..) => x.mul(&y)?,
                    _ => match x.div(&y)? {
                        Some(q) => q,
                        None => return Ok(None),
                    },
                }
            }
            PExpr::Pow(a, n) => match a.to_expr()? {
                Some(a) => match a.pow(*n)? {
                    Some(x) => x,
                    None => return Ok(None),
                },
                None => return Ok(None),
            },
        }))
    }

    /// The exact value in the prime field of `sprung_exact::modp` at a point (`None` when it
    /// divides by zero there, which a point in general position avoids).
    pub fn eval_fp(&self, at: &[sprung_exact::modp::Fp]) -> Option<sprung_exact::modp::Fp> {
        use sprung_exact::modp::Fp;
        Some(match self {
            PExpr::Num(r) => Fp::rational(*r)?,
            PExpr::Param(i) => *at.get(*i)?,
            PExpr::Neg(a) => Fp::ZERO.sub(a.eval_fp(at)?),
            PExpr::Add(a, b) => a.eval_fp(at)?.add(b.eval_fp(at)?),
            PExpr::Sub(a, b) => a.eval_fp(at)?.sub(b.eval_fp(at)?),
            PExpr::Mul(a, b) => a.eval_fp(at)?.mul(b.eval_fp(at)?),
            PExpr::Div(a, b) => a.eval_fp(at)?.div(b.eval_fp(at)?)?,
            PExpr::Pow(a, n) => {
                let x = a.eval_fp(at)?;
                let x = if *n < 0 { x.inv()? } else { x };
                x.pow(u64::from(n.unsigned_abs()))
            }
        })
    }

    /// Whether this is a monomial: a product or quotient of numbers and parameters
    /// raised to integer powers (so that dividing by it stays exact).
    pub fn is_monomial(&self) -> bool {
        match self {
            PExpr::Num(r) => !r.is_zero(),
            PExpr::Param(_) => true,
            PExpr::Neg(a) | PExpr::Pow(a, _) => a.is_monomial(),
            PExpr::Mul(a, b) | PExpr::Div(a, b) => a.is_monomial() && b.is_monomial(),
            PExpr::Add(..) | PExpr::Sub(..) => false,
        }
    }

    /// The first sub-expression that makes this not a Laurent polynomial (a division by
    /// a sum, or a sum raised to a negative power), if any.
    pub fn non_laurent(&self) -> Option<&PExpr> {
        match self {
            PExpr::Num(_) | PExpr::Param(_) => None,
            PExpr::Neg(a) => a.non_laurent(),
            PExpr::Add(a, b) | PExpr::Sub(a, b) | PExpr::Mul(a, b) => {
                a.non_laurent().or_else(|| b.non_laurent())
            }
            PExpr::Div(a, b) => a
                .non_laurent()
                .or(if b.is_monomial() { None } else { Some(b) }),
            PExpr::Pow(a, n) => {
                if *n < 0 && !a.is_monomial() {
                    Some(a)
                } else {
                    a.non_laurent()
                }
            }
        }
    }

    /// The parameters this expression uses, in order of first use.
    pub fn params(&self, out: &mut Vec<usize>) {
        match self {
            PExpr::Num(_) => {}
            PExpr::Param(i) => {
                if !out.contains(i) {
                    out.push(*i)
                }
            }
            PExpr::Neg(a) | PExpr::Pow(a, _) => a.params(out),
            PExpr::Add(a, b) | PExpr::Sub(a, b) | PExpr::Mul(a, b) | PExpr::Div(a, b) => {
                a.params(out);
                b.params(out)
            }
        }
    }

    /// Writes the expression with parameter names, fully parenthesised where needed.
    pub fn show(&self, names: &[&str]) -> String {
        fn prec(e: &PExpr) -> u8 {
            match e {
                PExpr::Add(..) | PExpr::Sub(..) => 1,
                PExpr::Mul(..) | PExpr::Div(..) => 2,
                PExpr::Neg(_) => 3,
                PExpr::Pow(..) => 4,
                PExpr::Num(r) if !r.is_integer() => 2,
                _ => 5,
            }
        }
        fn wrap(e: &PExpr, min: u8, names: &[&str]) -> String {
            let s = e.show(names);
            if prec(e) < min {
                format!("({s})")
            } else {
                s
            }
        }
        match self {
            PExpr::Num(r) => r.to_string(),
            PExpr::Param(i) => names.get(*i).copied().unwrap_or("?").to_string(),
            PExpr::Neg(a) => format!("-{}", wrap(a, 3, names)),
            PExpr::Add(a, b) => format!("{} + {}", wrap(a, 1, names), wrap(b, 2, names)),
            PExpr::Sub(a, b) => format!("{} - {}", wrap(a, 1, names), wrap(b, 2, names)),
            PExpr::Mul(a, b) => format!("{}*{}", wrap(a, 2, names), wrap(b, 3, names)),
            PExpr::Div(a, b) => format!("{}/{}", wrap(a, 2, names), wrap(b, 3, names)),
            PExpr::Pow(a, n) => format!("{}^{}", wrap(a, 5, names), n),
        }
    }
}

/// Whether a parameter has a value of its own or is defined by others.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamKind {
    /// A value given in the file, overridable with `--set`.
    Base {
        /// The file's value.
        default: f64,
    },
    /// Computed from other parameters (`param w: m = b1 + b2;`), never set directly.
    Derived {
        /// Its definition.
        expr: PExpr,
    },
}

/// A parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Its unit as written (normalised spelling).
    pub unit: String,
    /// Its dimension.
    pub dim: Dim,
    /// Base or derived.
    pub kind: ParamKind,
    /// Where it is declared.
    pub loc: Loc,
}

/// Who a coordinate belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// A rigid body, by index.
    Body(usize),
    /// A point mass, by index.
    Mass(usize),
}

/// A generalised coordinate (a degree of freedom).
#[derive(Clone, Debug, PartialEq)]
pub struct Coord {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Heave (m), roll or pitch (rad).
    pub kind: DofKind,
    /// Its body or mass.
    pub owner: Owner,
    /// Its inertia: the mass for heave, the moment of inertia for roll and pitch.
    pub inertia: PExpr,
    /// Where it is declared.
    pub loc: Loc,
}

impl Coord {
    /// The dimension of the coordinate: m for heave, 1 (rad) for rotations.
    pub fn dim(&self) -> Dim {
        match self.kind {
            DofKind::Heave => Dim::LENGTH,
            DofKind::Roll | DofKind::Pitch => Dim::ONE,
        }
    }

    /// Its SI unit, `m` or `rad`.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            DofKind::Heave => "m",
            DofKind::Roll | DofKind::Pitch => "rad",
        }
    }
}

/// A named point of a rigid body.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Longitudinal position from the centre of gravity, forward positive, m.
    pub x: PExpr,
    /// Lateral position, left positive, m.
    pub y: PExpr,
    /// Where it is declared.
    pub loc: Loc,
}

/// A rigid body.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Heave coordinate.
    pub heave: Option<usize>,
    /// Roll coordinate.
    pub roll: Option<usize>,
    /// Pitch coordinate.
    pub pitch: Option<usize>,
    /// Its points.
    pub points: Vec<Point>,
    /// Where the centre of gravity is, from the reference point (the origin of the
    /// points, which the coordinates describe); `None` when they coincide. Inertias are
    /// about the centre of gravity, so an offset couples heave with roll and pitch in `M`.
    pub cg: Option<(PExpr, PExpr)>,
    /// Where it is declared.
    pub loc: Loc,
}

/// A point mass with one heave coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct PointMass {
    /// Its name, which is also its coordinate's name.
    pub name: String,
    /// Its coordinate.
    pub coord: usize,
    /// Where it is declared.
    pub loc: Loc,
}

/// A road displacement input.
#[derive(Clone, Debug, PartialEq)]
pub struct Road {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Longitudinal position of the contact patch from the centre of gravity, m
    /// (forward positive; used for the wheelbase delay).
    pub x: PExpr,
    /// Lateral position, left positive, m (used to choose the track).
    pub y: PExpr,
    /// Whether the file gives the position (`road y1 at (x, y);`); else `x` and `y` are 0.
    pub placed: bool,
    /// Where it is declared.
    pub loc: Loc,
}

/// A variable an element can act on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// A coordinate, by index.
    Coord(usize),
    /// A road input, by index.
    Road(usize),
}

/// A linear combination of coordinates and road inputs. Terms may repeat a variable;
/// consumers sum them exactly.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Lin {
    /// `(variable, coefficient)` pairs.
    pub terms: Vec<(Var, PExpr)>,
}

/// What kind of element, as written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// `spring`
    Spring,
    /// `damper`
    Damper,
    /// `tyre` (spring and optional damper to a road input)
    Tyre,
    /// `antiroll` with `roll` only: potential `1/2 kR phi^2`.
    AntiRollSimple,
    /// `antiroll` with ends: potential `1/2 kR (phi - (zl - zr)/w)^2`.
    AntiRoll,
    /// `actuator`: a force input along its stretch.
    Actuator,
    /// `stop`: a spring beyond a gap (nonlinear; not in the linear `K`).
    Stop,
}

impl ElementKind {
    /// The keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            ElementKind::Spring => "spring",
            ElementKind::Damper => "damper",
            ElementKind::Tyre => "tyre",
            ElementKind::AntiRollSimple | ElementKind::AntiRoll => "antiroll",
            ElementKind::Actuator => "actuator",
            ElementKind::Stop => "stop",
        }
    }
}

/// A force element. Every element acts along its *stretch* `s`, a linear expression of
/// coordinates and road inputs (for `a -- b`, `s = z_a - z_b`): potential
/// `1/2 k s^2`, dissipation `1/2 c s'^2`, or, for an actuator, virtual work `f ds`.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// As written.
    pub kind: ElementKind,
    /// What it acts on.
    pub stretch: Lin,
    /// The dimension of the stretch (m, or 1 for angles).
    pub stretch_dim: Dim,
    /// Stiffness.
    pub stiffness: Option<PExpr>,
    /// Damping coefficient.
    pub damping: Option<PExpr>,
    /// Track width of an anti-roll bar, to be checked non-zero.
    pub track: Option<PExpr>,
    /// The nonlinear law of the element, if it has one. Its linearisation at static
    /// equilibrium is what `stiffness` and `damping` hold (see [`Law`]).
    pub law: Option<Law>,
    /// Where it is declared.
    pub loc: Loc,
}

/// A nonlinear force law along an element's *compression* `c = -s` (positive when the
/// ends close), as a deviation from static equilibrium: `sprung_laws::Law`, the one
/// definition of each law, with the language's parameter expressions as coefficients and
/// a tyre's static load not yet known (`()`: the static equilibrium is solved from the
/// numbers). The linear part of the model (`stiffness`, `damping`, hence `K`, `C`, `A`)
/// holds the law's linearisation at equilibrium (`Law::linearisation`); the difference is
/// applied through the element's stretch row. A table's points are exact numbers
/// (`PExpr::Num`), `v` strictly increasing, `F` non-decreasing, through the origin.
pub type Law = sprung_laws::Law<PExpr, ()>;

/// Parameter expressions as coefficients of a law: each operation builds the expression
/// (`a / 2` as written, `Div(a, 2)`), so a law's linearisation reads as the model would
/// write it.
impl sprung_laws::Coef for PExpr {
    fn zero() -> PExpr {
        PExpr::Num(Rational::ZERO)
    }
    fn one() -> PExpr {
        PExpr::one()
    }
    fn add(&self, o: &PExpr) -> Option<PExpr> {
        Some(PExpr::Add(Box::new(self.clone()), Box::new(o.clone())))
    }
    fn neg(&self) -> Option<PExpr> {
        Some(PExpr::Neg(Box::new(self.clone())))
    }
    fn mul(&self, o: &PExpr) -> Option<PExpr> {
        Some(PExpr::Mul(Box::new(self.clone()), Box::new(o.clone())))
    }
    fn div(&self, o: &PExpr) -> Option<PExpr> {
        Some(PExpr::Div(Box::new(self.clone()), Box::new(o.clone())))
    }
    fn is_zero(&self) -> bool {
        matches!(self, PExpr::Num(r) if r.is_zero())
    }
    fn sub(&self, o: &PExpr) -> Option<PExpr> {
        Some(PExpr::Sub(Box::new(self.clone()), Box::new(o.clone())))
    }
    fn half(&self) -> Option<PExpr> {
        self.div(&PExpr::Num(Rational::int(2)))
    }
}

/// What a value check asks of its value. Every rule implies a finite value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueRule {
    /// A finite number.
    Finite,
    /// A finite number greater than zero.
    Positive,
    /// A finite number of zero or more.
    NonNegative,
    /// A finite number other than zero.
    NonZero,
}

impl ValueRule {
    /// Whether `x` satisfies the rule.
    pub fn holds(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                ValueRule::Finite => true,
                ValueRule::Positive => x > 0.0,
                ValueRule::NonNegative => x >= 0.0,
                ValueRule::NonZero => x != 0.0,
            }
    }
}

/// Which value of the model a check is about (indices into [`Model::params`],
/// [`Model::coords`], [`Model::elements`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueOf {
    /// A parameter, base or derived.
    Param(usize),
    /// A coordinate's mass or moment of inertia.
    Inertia(usize),
    /// An anti-roll bar's track width.
    TrackWidth(usize),
    /// An element's stiffness.
    Stiffness(usize),
    /// An element's damping.
    Damping(usize),
    /// A stop's gap.
    StopGap(usize),
    /// A stop's stiffness once engaged.
    StopStiffness(usize),
    /// An asymmetric damper's coefficient in compression.
    CompressionDamping(usize),
    /// An asymmetric damper's coefficient in rebound.
    ReboundDamping(usize),
    /// The gravitational acceleration.
    Gravity,
}

/// One value check: a value of the model, in parameters, and the rule it must satisfy
/// (see [`Model::value_checks`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ValueCheck {
    /// What the value is.
    pub of: ValueOf,
    /// The value over the parameters.
    pub value: PExpr,
    /// What it must satisfy.
    pub rule: ValueRule,
}

/// The slope of a table of exact points at the origin, its linearisation (see [`Law`]):
/// the mean of the slopes of the two segments that meet at `v = 0`, or the slope of the
/// one that crosses it.
pub fn table_slope(points: &[(Rational, Rational)]) -> Option<Rational> {
    let slope = |i: usize| -> Option<Rational> {
        let (v0, f0) = points.get(i)?;
        let (v1, f1) = points.get(i + 1)?;
        f1.checked_sub(*f0)?.checked_div(v1.checked_sub(*v0)?)
    };
    let n = points.len();
    if n < 2 {
        return None;
    }
    // Index of the last segment start at or left of 0.
    let zero = Rational::ZERO;
    let i = points.iter().rposition(|(v, _)| *v <= zero);
    match i {
        None => slope(0),
        Some(i) if i + 1 >= n => slope(n - 2),
        Some(i) if points[i].0 == zero && i > 0 => {
            let s = slope(i - 1)?.checked_add(slope(i)?)?;
            s.checked_div(Rational::int(2))
        }
        Some(i) => slope(i),
    }
}

/// What an output measures.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputKind {
    /// A displacement (linear expression).
    Disp(Lin),
    /// A velocity.
    Vel(Lin),
    /// An acceleration (coordinates and points only).
    Accel(Lin),
    /// The compression of an element (minus its stretch), by element index.
    Deflection(usize),
    /// The compressive force of an element, `-(k s + c s')`, by element index; for a
    /// nonlinear element its law's force.
    Force(usize),
    /// The total load of a tyre: its static load under `gravity` plus its force
    /// (the contact force, never negative on a `liftoff` tyre), by element index.
    Load(usize),
}

/// A named output.
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// What it measures.
    pub kind: OutputKind,
    /// Its SI unit.
    pub unit: String,
    /// Where it is declared.
    pub loc: Loc,
}

/// The default values of `params`: the base defaults, and the derived parameters
/// computed in `derived_order` (each after the parameters it uses).
pub fn default_values(params: &[Param], derived_order: &[usize]) -> Vec<f64> {
    let mut v: Vec<f64> = params
        .iter()
        .map(|p| match p.kind {
            ParamKind::Base { default } => default,
            ParamKind::Derived { .. } => f64::NAN,
        })
        .collect();
    recompute_derived(params, derived_order, &mut v);
    v
}

/// Recomputes the derived parameters of `v` in place, in `derived_order`.
pub fn recompute_derived(params: &[Param], derived_order: &[usize], v: &mut [f64]) {
    for &i in derived_order {
        if let ParamKind::Derived { expr } = &params[i].kind {
            let x = expr.eval(v);
            if let Some(slot) = v.get_mut(i) {
                *slot = x;
            }
        }
    }
}

/// A validated model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Its name (`model NAME;`, or the file's stem).
    pub name: String,
    /// Where `model NAME;` names it (`None` when the name is the file's stem).
    pub name_loc: Option<Loc>,
    /// Its `//!` doc.
    pub doc: String,
    /// The file it came from, as given.
    pub file: String,
    /// The file's text (for messages about parameter values).
    pub source: String,
    /// Parameters, in declaration order.
    pub params: Vec<Param>,
    /// Derived parameters in an order where each comes after those it uses.
    pub derived_order: Vec<usize>,
    /// Coordinates, in declaration order: the order of `q`.
    pub coords: Vec<Coord>,
    /// Rigid bodies.
    pub bodies: Vec<Body>,
    /// Point masses.
    pub masses: Vec<PointMass>,
    /// Road inputs, in declaration order.
    pub roads: Vec<Road>,
    /// Force elements.
    pub elements: Vec<Element>,
    /// Named outputs.
    pub outputs: Vec<Output>,
    /// Sample time of the emitted discrete model, s (1 ms unless the file says).
    pub sample_time: f64,
    /// `gravity = g;`: the gravitational acceleration, m/s^2, and where it is given.
    pub gravity: Option<(PExpr, Loc)>,
    /// Warnings found while validating (rigid-body modes, ...).
    pub warnings: Vec<Diagnostic>,
}

/// Where a parameter override comes from, which decides how a message names it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OverrideFrom {
    /// The command line's `--set name=value`.
    #[default]
    CommandLine,
    /// A build script's override (`sprung_build::Config::set`), which has no flag.
    BuildScript,
}

impl OverrideFrom {
    /// The override as a message names it: `--set ms=550`, or `the parameter override
    /// ms=550`.
    pub fn show(self, name: &str, value: f64) -> String {
        match self {
            OverrideFrom::CommandLine => format!("--set {name}={}", num(value)),
            OverrideFrom::BuildScript => format!("the parameter override {name}={}", num(value)),
        }
    }
}

impl Model {
    /// Parameter names, indexed like [`Model::params`].
    pub fn param_names(&self) -> Vec<&str> {
        self.params.iter().map(|p| p.name.as_str()).collect()
    }

    /// Index of a parameter by name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Index of a coordinate by name.
    pub fn coord_index(&self, name: &str) -> Option<usize> {
        self.coords.iter().position(|c| c.name == name)
    }

    /// Index of a road input by name.
    pub fn road_index(&self, name: &str) -> Option<usize> {
        self.roads.iter().position(|r| r.name == name)
    }

    /// The actuators, in declaration order, by element index.
    pub fn actuators(&self) -> Vec<usize> {
        (0..self.elements.len())
            .filter(|&i| self.elements[i].kind == ElementKind::Actuator)
            .collect()
    }

    /// The file's parameter values, derived ones computed.
    pub fn defaults(&self) -> Vec<f64> {
        default_values(&self.params, &self.derived_order)
    }

    /// Recomputes the derived parameters in place.
    pub fn recompute_derived(&self, v: &mut [f64]) {
        recompute_derived(&self.params, &self.derived_order, v);
    }

    /// Values with overrides applied (`--set name=value`), derived parameters recomputed,
    /// and every value checked (see [`Model::check_values`]).
    ///
    /// # Errors
    /// An unknown or derived parameter name, or values that are not physical.
    pub fn values_with(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, Diagnostics> {
        self.values_from(overrides, OverrideFrom::CommandLine)
    }

    /// [`Model::values_with`], its messages naming each override as `from` spells it.
    ///
    /// # Errors
    /// As [`Model::values_with`].
    pub fn values_from(
        &self,
        overrides: &[(String, f64)],
        from: OverrideFrom,
    ) -> Result<Vec<f64>, Diagnostics> {
        let mut v = self.defaults();
        let mut diags = Diagnostics::new(&self.file, &self.source);
        for (name, value) in overrides {
            let set = from.show(name, *value);
            match self.param_index(name) {
                None => diags.push(
                    Diagnostic::global(format!(
                        "{set}: unknown parameter `{name}`; expected one of: {}",
                        self.param_names().join(", ")
                    ))
                    .suggest(name, self.param_names()),
                ),
                Some(i) => match &self.params[i].kind {
                    ParamKind::Derived { expr } => diags.push(
                        Diagnostic::error(
                            self.params[i].loc,
                            format!(
                                "{set}: `{name}` is derived (`{name} = {}`): expected one of the parameters it is computed from ({})",
                                expr.show(&self.param_names()),
                                {
                                    let mut used = Vec::new();
                                    expr.params(&mut used);
                                    used.iter()
                                        .map(|&j| self.params[j].name.as_str())
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                }
                            ),
                        ),
                    ),
                    ParamKind::Base { .. } if !value.is_finite() => diags.push(Diagnostic::error(
                        self.params[i].loc,
                        format!(
                            "{set}: expected a finite number ({})",
                            self.params[i].unit
                        ),
                    )),
                    ParamKind::Base { .. } => v[i] = *value,
                },
            }
        }
        if diags.has_errors() {
            return Err(diags);
        }
        self.recompute_derived(&mut v);
        self.check_values(&v)?;
        Ok(v)
    }

    /// Parameter values in the prime field: the base ones from `base` (indexed like
    /// [`Model::params`]; the entries of derived parameters are ignored), the derived ones
    /// computed from them exactly. `None` when a derived one divides by zero there.
    pub fn values_fp(
        &self,
        base: &[sprung_exact::modp::Fp],
    ) -> Option<Vec<sprung_exact::modp::Fp>> {
        let mut v: Vec<sprung_exact::modp::Fp> = base.to_vec();
        v.resize(self.params.len(), sprung_exact::modp::Fp::ZERO);
        for &i in &self.derived_order {
            if let ParamKind::Derived { expr } = &self.params[i].kind {
                let x = expr.eval_fp(&v)?;
                if let Some(slot) = v.get_mut(i) {
                    *slot = x;
                }
            }
        }
        Some(v)
    }

    /// The model with new defaults for base parameters (`--set name=value`, or a build
    /// script's overrides), checked like [`Model::values_with`]: the emitted `Params::DEFAULT`
    /// and the build-time discretisation then use them. Derived parameters keep their
    /// definitions and follow.
    ///
    /// # Errors
    /// As [`Model::values_with`].
    pub fn with_defaults(&self, overrides: &[(String, f64)]) -> Result<Model, Diagnostics> {
        self.defaults_from(overrides, OverrideFrom::CommandLine)
    }

    /// [`Model::with_defaults`], its messages naming each override as `from` spells it.
    ///
    /// # Errors
    /// As [`Model::values_with`].
    pub fn defaults_from(
        &self,
        overrides: &[(String, f64)],
        from: OverrideFrom,
    ) -> Result<Model, Diagnostics> {
        self.values_from(overrides, from)?;
        let mut m = self.clone();
        for (name, value) in overrides {
            if let Some(i) = m.param_index(name) {
                if let ParamKind::Base { default } = &mut m.params[i].kind {
                    *default = *value;
                }
            }
        }
        Ok(m)
    }

    /// A warning for driving the model over a road at a speed: a model with a pitching body
    /// and several roads, some of which have no position, reads every such road at
    /// `x = 0`, so front and rear axles see the profile at the same time (no wheelbase
    /// delay). Located at the first road without a position.
    pub fn road_placement_warning(&self) -> Option<Diagnostic> {
        let pitching = self.coords.iter().any(|c| c.kind == DofKind::Pitch);
        if !pitching || self.roads.len() < 2 {
            return None;
        }
        let unplaced: Vec<&Road> = self.roads.iter().filter(|r| !r.placed).collect();
        let first = unplaced.first()?;
        let names: Vec<String> = unplaced.iter().map(|r| format!("`{}`", r.name)).collect();
        Some(Diagnostic::warning(
            first.loc,
            format!(
                "road {} {} no position: with a pitching body every road without one is read at x = 0, so the axles see the road at the same time (no wheelbase delay); expected `road {} at (x, y);` with the contact point in body axes",
                names.join(", "),
                if names.len() == 1 { "has" } else { "have" },
                first.name
            ),
        ))
    }

    /// Warnings about values that are allowed but deserve attention: a negative damping
    /// coefficient (an active element, say) makes the model non-passive and possibly
    /// unstable, which the time-domain commands report.
    pub fn value_warnings(&self, v: &[f64]) -> Vec<Diagnostic> {
        let names = self.param_names();
        let mut out = Vec::new();
        for e in &self.elements {
            if let Some(c) = &e.damping {
                let x = c.eval(v);
                if x < 0.0 {
                    out.push(Diagnostic::warning(
                        e.loc,
                        format!(
                            "{} `{}`: damping `{}` = {} is negative: the model is not passive and may be unstable",
                            e.kind.keyword(),
                            e.name,
                            c.show(&names),
                            num(x)
                        ),
                    ));
                }
            }
        }
        out
    }

    /// The value checks of the model, in the order they are reported: every parameter
    /// (base and derived) finite; then each coordinate's mass or moment of inertia
    /// positive; each element's anti-roll bar track width non-zero, stiffness non-negative
    /// and damping finite; each law's constants (a stop's gap and stiffness non-negative, an
    /// asymmetric damper's coefficients finite); gravity positive. The one definition of
    /// what a parameter value must satisfy: [`Model::check_values`] (the CLI's `--set`)
    /// reports from it, and the emitter writes the emitted `Params::validate` from it.
    /// Every rule implies a finite value.
    pub fn value_checks(&self) -> Vec<ValueCheck> {
        let mut out: Vec<ValueCheck> = (0..self.params.len())
            .map(|i| ValueCheck {
                of: ValueOf::Param(i),
                value: PExpr::Param(i),
                rule: ValueRule::Finite,
            })
            .collect();
        for (i, c) in self.coords.iter().enumerate() {
            out.push(ValueCheck {
                of: ValueOf::Inertia(i),
                value: c.inertia.clone(),
                rule: ValueRule::Positive,
            });
        }
        for (i, e) in self.elements.iter().enumerate() {
            if let Some(t) = &e.track {
                out.push(ValueCheck {
                    of: ValueOf::TrackWidth(i),
                    value: t.clone(),
                    rule: ValueRule::NonZero,
                });
            }
            if let Some(k) = &e.stiffness {
                out.push(ValueCheck {
                    of: ValueOf::Stiffness(i),
                    value: k.clone(),
                    rule: ValueRule::NonNegative,
                });
            }
            if let Some(c) = &e.damping {
                out.push(ValueCheck {
                    of: ValueOf::Damping(i),
                    value: c.clone(),
                    rule: ValueRule::Finite,
                });
            }
        }
        for (i, e) in self.elements.iter().enumerate() {
            match &e.law {
                Some(Law::Stop { gap, k, .. }) => {
                    out.push(ValueCheck {
                        of: ValueOf::StopGap(i),
                        value: gap.clone(),
                        rule: ValueRule::NonNegative,
                    });
                    out.push(ValueCheck {
                        of: ValueOf::StopStiffness(i),
                        value: k.clone(),
                        rule: ValueRule::NonNegative,
                    });
                }
                Some(Law::Asymmetric {
                    compression,
                    rebound,
                }) => {
                    out.push(ValueCheck {
                        of: ValueOf::CompressionDamping(i),
                        value: compression.clone(),
                        rule: ValueRule::Finite,
                    });
                    out.push(ValueCheck {
                        of: ValueOf::ReboundDamping(i),
                        value: rebound.clone(),
                        rule: ValueRule::Finite,
                    });
                }
                _ => {}
            }
        }
        if let Some((g, _)) = &self.gravity {
            out.push(ValueCheck {
                of: ValueOf::Gravity,
                value: g.clone(),
                rule: ValueRule::Positive,
            });
        }
        out
    }

    /// Checks parameter values before any number is produced: every check of
    /// [`Model::value_checks`] (every value finite, every mass and inertia positive, every
    /// stiffness non-negative, every anti-roll bar's track width non-zero, ...).
    ///
    /// # Errors
    /// All violations, each at the place in the file that needs the value (when a
    /// parameter is not finite, only those: the other checks would repeat them).
    pub fn check_values(&self, v: &[f64]) -> Result<(), Diagnostics> {
        let mut diags = Diagnostics::new(&self.file, &self.source);
        let names = self.param_names();
        let checks = self.value_checks();
        let (params, rest): (Vec<&ValueCheck>, Vec<&ValueCheck>) = checks
            .iter()
            .partition(|c| matches!(c.of, ValueOf::Param(_)));
        for c in params {
            if let ValueOf::Param(i) = c.of {
                let x = v.get(i).copied().unwrap_or(f64::NAN);
                if !c.rule.holds(x) {
                    if let Some(p) = self.params.get(i) {
                        diags.push(Diagnostic::error(
                            p.loc,
                            format!(
                                "parameter `{}` = {}: expected a finite number ({})",
                                p.name,
                                num(x),
                                p.unit
                            ),
                        ));
                    }
                }
            }
        }
        if diags.has_errors() {
            return Err(diags);
        }
        for c in rest {
            let x = c.value.eval(v);
            if c.rule.holds(x) {
                continue;
            }
            let shown = c.value.show(&names);
            let element = |i: usize| self.elements.get(i);
            match c.of {
                ValueOf::Param(_) => {}
                ValueOf::Inertia(i) => {
                    if let Some(co) = self.coords.get(i) {
                        let what = match co.kind {
                            DofKind::Heave => "mass",
                            DofKind::Roll => "roll moment of inertia",
                            DofKind::Pitch => "pitch moment of inertia",
                        };
                        diags.push(Diagnostic::error(
                            co.loc,
                            format!(
                                "the {what} of `{}` is `{shown}` = {}: expected a positive value",
                                co.name,
                                num(x)
                            ),
                        ));
                    }
                }
                ValueOf::TrackWidth(i) => {
                    if let Some(e) = element(i) {
                        diags.push(Diagnostic::error(
                            e.loc,
                            format!(
                                "anti-roll bar `{}`: track width `{shown}` = {}: expected a non-zero width (m)",
                                e.name,
                                num(x)
                            ),
                        ));
                    }
                }
                ValueOf::Stiffness(i) | ValueOf::Damping(i) => {
                    let Some(e) = element(i) else { continue };
                    let what = if matches!(c.of, ValueOf::Stiffness(_)) {
                        "stiffness"
                    } else {
                        "damping"
                    };
                    if what == "stiffness" && x < 0.0 {
                        let unit = if e.stretch_dim == crate::units::Dim::ONE {
                            "N m/rad".to_string()
                        } else {
                            e.stretch_dim.stiffness_for().spell()
                        };
                        diags.push(Diagnostic::error(
                            e.loc,
                            format!(
                                "{} `{}`: stiffness `{shown}` = {}: expected a non-negative value ({unit}); a negative stiffness makes the model statically unstable",
                                e.kind.keyword(),
                                e.name,
                                num(x),
                            ),
                        ));
                    }
                    if !x.is_finite() {
                        diags.push(Diagnostic::error(
                            e.loc,
                            format!(
                                "{} `{}`: {what} `{shown}` = {}: expected a finite value",
                                e.kind.keyword(),
                                e.name,
                                num(x),
                            ),
                        ));
                    }
                }
                ValueOf::StopGap(i)
                | ValueOf::StopStiffness(i)
                | ValueOf::CompressionDamping(i)
                | ValueOf::ReboundDamping(i) => {
                    let Some(e) = element(i) else { continue };
                    let what = match c.of {
                        ValueOf::StopGap(_) => "gap",
                        ValueOf::StopStiffness(_) => "stiffness",
                        ValueOf::CompressionDamping(_) => "compression damping",
                        _ => "rebound damping",
                    };
                    let want = if c.rule == ValueRule::NonNegative {
                        "a finite value of zero or more"
                    } else {
                        "a finite value"
                    };
                    diags.push(Diagnostic::error(
                        e.loc,
                        format!(
                            "{} `{}`: {what} `{shown}` = {}: expected {want}",
                            e.kind.keyword(),
                            e.name,
                            num(x),
                        ),
                    ));
                }
                ValueOf::Gravity => {
                    if let Some((_, at)) = &self.gravity {
                        diags.push(Diagnostic::error(
                            *at,
                            format!(
                                "gravity `{shown}` = {}: expected a positive acceleration (m/s^2)",
                                num(x)
                            ),
                        ));
                    }
                }
            }
        }
        if diags.has_errors() {
            Err(diags)
        } else {
            Ok(())
        }
    }

    /// Whether any element has a nonlinear law.
    pub fn is_nonlinear(&self) -> bool {
        self.elements.iter().any(|e| e.law.is_some())
    }
}
