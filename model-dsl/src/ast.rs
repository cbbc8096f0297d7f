//! The syntax tree of a `.sprung` file, as written, with the place of every name.
//!
//! Nothing is resolved here: names are text, expressions are trees. The resolver
//! (`resolve.rs`) turns this into the typed [`crate::Model`].

use crate::diag::Loc;
use crate::units::Dim;
use sprung_exact::Rational;

/// A name as written, with its place.
#[derive(Clone, Debug, PartialEq)]
pub struct Name {
    /// The text.
    pub text: String,
    /// Where it is.
    pub loc: Loc,
}

/// `a` or `body.point`.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// One or two names.
    pub parts: Vec<Name>,
}

impl Path {
    /// The place of the whole path.
    pub fn loc(&self) -> Loc {
        match (self.parts.first(), self.parts.last()) {
            (Some(a), Some(b)) => a.loc.to(b.loc),
            _ => Loc::default(),
        }
    }

    /// The path as written, `a` or `a.b`.
    pub fn text(&self) -> String {
        self.parts
            .iter()
            .map(|p| p.text.as_str())
            .collect::<Vec<_>>()
            .join(".")
    }
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// An arithmetic expression over numbers and names.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// An exact number from a literal.
    Num(Rational, Loc),
    /// A name: a parameter, coordinate, road input or `body.point`.
    Path(Path),
    /// `-e`
    Neg(Box<Expr>, Loc),
    /// `a op b`
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// `e ^ n` with an integer literal `n`.
    Pow(Box<Expr>, i32, Loc),
}

impl Expr {
    /// The place of the expression (from its first to its last token when on one line).
    pub fn loc(&self) -> Loc {
        match self {
            Expr::Num(_, l) => *l,
            Expr::Path(p) => p.loc(),
            Expr::Neg(e, l) => l.to(e.loc()),
            Expr::Bin(_, a, b) => a.loc().to(b.loc()),
            Expr::Pow(e, _, l) => e.loc().to(*l),
        }
    }
}

/// A unit as written, with its dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct Unit {
    /// Normalised spelling, e.g. `N s/m`.
    pub text: String,
    /// Its dimension.
    pub dim: Dim,
    /// Where it is.
    pub loc: Loc,
}

/// What an element acts on.
#[derive(Clone, Debug, PartialEq)]
pub enum Attach {
    /// `a -- b`: stretch `z_a - z_b`.
    Between(Path, Path),
    /// `(expr)`: stretch is a linear expression of coordinates, points and road inputs.
    Lin(Expr),
}

/// A kind of degree of freedom of a rigid body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DofKind {
    /// Vertical translation, m.
    Heave,
    /// Rotation about the x axis, rad (positive lifts the left side).
    Roll,
    /// Rotation about the y axis, rad (positive lifts the rear).
    Pitch,
}

/// One line inside `body NAME { ... }`.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyItem {
    /// `mass m;`
    Mass(Expr, Loc),
    /// `heave x;`, `roll phi, inertia Ix;`
    Dof {
        /// Which motion.
        kind: DofKind,
        /// The coordinate's name.
        name: Name,
        /// Its moment of inertia, for roll and pitch.
        inertia: Option<Expr>,
        /// Place of the keyword.
        kw: Loc,
    },
    /// `cg at (xc, yc);`: the centre of gravity, from the body's reference point.
    Cg {
        /// Longitudinal position, forward positive, m.
        x: Expr,
        /// Lateral position, left positive, m.
        y: Expr,
        /// Place of the keyword.
        kw: Loc,
    },
    /// `point fl at (a1, b1);`
    Point {
        /// Its name.
        name: Name,
        /// Longitudinal position from the centre of gravity (forward positive), m.
        x: Expr,
        /// Lateral position (left positive), m.
        y: Expr,
    },
}

/// A statement with its doc comment.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// The `///` text.
    pub doc: String,
    /// The `//!` text (only meaningful at the top of a file).
    pub inner_doc: String,
    /// Place of the leading keyword.
    pub kw: Loc,
    /// What it says.
    pub stmt: Stmt,
}

/// A body line with its doc comment.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyLine {
    /// The `///` text.
    pub doc: String,
    /// What it says.
    pub item: BodyItem,
}

/// The law of a nonlinear damper.
#[derive(Clone, Debug, PartialEq)]
pub enum DamperLaw {
    /// `compression C1, rebound C2` (`C1` is the statement's value).
    Asymmetric {
        /// Where `compression` is written.
        loc: Loc,
        /// The rebound coefficient.
        rebound: Expr,
    },
    /// `table [(v, F), ...]`: compression velocity (m/s) against force (N).
    Table {
        /// Where `table` is written.
        loc: Loc,
        /// The points as written.
        points: Vec<(Expr, Expr)>,
    },
}

/// A top-level statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Stmt {
    /// `model NAME;`
    Model(Name),
    /// `sample_time = 0.001;`
    SampleTime(Expr),
    /// `param NAME: UNIT = EXPR;`
    Param {
        /// Its name.
        name: Name,
        /// Its unit.
        unit: Unit,
        /// Its default value (a number) or definition (an expression of parameters).
        value: Expr,
    },
    /// `mass NAME = EXPR;`: a point mass with a heave coordinate of that name.
    Mass {
        /// The coordinate's name.
        name: Name,
        /// The mass.
        value: Expr,
    },
    /// `body NAME { ... }`
    Body {
        /// Its name.
        name: Name,
        /// Its lines.
        lines: Vec<BodyLine>,
    },
    /// `road NAME [at (x, y)];`
    Road {
        /// Its name.
        name: Name,
        /// Where the contact point is, relative to the centre of gravity.
        at: Option<(Expr, Expr)>,
    },
    /// `spring`, `damper`: `KIND NAME: ATTACH = EXPR;`, or for a nonlinear damper
    /// `damper NAME: ATTACH = compression C1, rebound C2;` or
    /// `damper NAME: ATTACH = table [(v, F), ...];`
    SpringOrDamper {
        /// Whether this is a damper.
        damper: bool,
        /// Its name.
        name: Name,
        /// What it acts on.
        attach: Attach,
        /// Its stiffness or damping coefficient (the compression coefficient of an
        /// asymmetric damper; unused by a table).
        value: Expr,
        /// A nonlinear damper law, when given.
        law: Option<DamperLaw>,
    },
    /// `gravity = EXPR;`: the gravitational acceleration (m/s^2), which gives the
    /// static loads that lift-off tyres need.
    Gravity(Expr),
    /// `stop NAME: ATTACH, compression|extension GAP = K;`: a spring that acts only
    /// beyond a gap of compression (a bump stop) or of extension (a rebound stop).
    Stop {
        /// Its name.
        name: Name,
        /// What it acts on.
        attach: Attach,
        /// Whether it acts in compression (else in extension).
        compression: bool,
        /// The gap from static equilibrium.
        gap: Expr,
        /// Its stiffness once engaged.
        k: Expr,
    },
    /// `tyre NAME: A -- ROAD = K [, damping C];`
    Tyre {
        /// Its name.
        name: Name,
        /// Wheel end.
        upper: Path,
        /// Road end.
        road: Path,
        /// Stiffness.
        k: Expr,
        /// Optional damping.
        c: Option<Expr>,
        /// `, liftoff`: the contact is unilateral (the tyre can leave the road).
        liftoff: Option<Loc>,
    },
    /// `antiroll NAME: roll PHI [, L -- R, track W] = K;`
    AntiRoll {
        /// Its name.
        name: Name,
        /// The roll coordinate.
        roll: Path,
        /// Left end, right end, track width (the better model of thesis eq. 3.26).
        ends: Option<(Path, Path, Expr)>,
        /// Torsional stiffness.
        k: Expr,
    },
    /// `actuator NAME: ATTACH;`
    Actuator {
        /// Its name, which is also the name of its force input.
        name: Name,
        /// Where it pushes.
        attach: Attach,
    },
    /// `output NAME = FUNC(ARG);`
    Output {
        /// Its name.
        name: Name,
        /// One of [`crate::OUTPUT_FUNCTIONS`]: `disp`, `vel`, `accel`, `deflection`, `force` or
        /// `load`.
        func: Name,
        /// The argument.
        arg: Expr,
    },
}
