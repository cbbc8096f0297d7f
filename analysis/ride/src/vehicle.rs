//! The numeric vehicle every ride analysis reads: its state space and what an engineer
//! names in it (coordinates, bodies, road inputs and where they sit, elements along their
//! stretch, outputs), all as numbers at one set of parameter values.
//!
//! It is the boundary between the symbolic front end and the analyses: `analysis`
//! builds it from a derived model (`sprung_analysis::FromEvaluated`), a user's crate can build
//! it from any source, and nothing below it knows the language, the derivation or the
//! emitter (`cargo tree -p sprung-ride` has no `syn`, `quote` or `prettyplease`).

use nalgebra::DMatrix;

use crate::lti::Lti;
use crate::road::Placement;

/// What a coordinate measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DofKind {
    /// Vertical translation, m.
    Heave,
    /// Rotation about the longitudinal axis, rad.
    Roll,
    /// Rotation about the lateral axis, rad.
    Pitch,
}

/// Who a coordinate belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// A rigid body, by index into [`Vehicle::bodies`].
    Body(usize),
    /// A point mass (a wheel, a seat), by its own index.
    Mass(usize),
}

/// A generalised coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct Coord {
    /// Its name (`xs`, `phi`, `x1`).
    pub name: String,
    /// What it measures.
    pub kind: DofKind,
    /// Who it belongs to.
    pub owner: Owner,
}

impl Coord {
    /// Its unit: `m` for heave, `rad` for roll and pitch.
    pub fn unit(&self) -> &'static str {
        match self.kind {
            DofKind::Heave => "m",
            DofKind::Roll | DofKind::Pitch => "rad",
        }
    }
}

/// A rigid body and the indices of its coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Its name.
    pub name: String,
    /// Its heave coordinate.
    pub heave: Option<usize>,
    /// Its roll coordinate.
    pub roll: Option<usize>,
    /// Its pitch coordinate.
    pub pitch: Option<usize>,
}

/// A road input and where its contact sits relative to the centre of gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadInput {
    /// Its name.
    pub name: String,
    /// Longitudinal position, m (forward positive).
    pub x: f64,
    /// Lateral position, m (left positive).
    pub y: f64,
    /// Whether the model gave the position (`at (x, y)`); an unplaced road has no
    /// wheelbase delay.
    pub placed: bool,
}

/// A variable an element or an output acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// A coordinate, by index.
    Coord(usize),
    /// A road input, by index.
    Road(usize),
}

/// What kind of element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// A spring (possibly with a parallel damper).
    Spring,
    /// A damper.
    Damper,
    /// A tyre: spring and optional damper to a road input.
    Tyre,
    /// An anti-roll bar.
    AntiRoll,
    /// An actuator (a force input along its stretch).
    Actuator,
    /// A bump or rebound stop (nonlinear; not in the linear `K`).
    Stop,
}

/// A force element along its stretch `s = sum a_i v_i` (extension positive).
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: ElementKind,
    /// The stretch's terms; a variable may repeat (sum them).
    pub stretch: Vec<(Var, f64)>,
    /// Whether the stretch is an angle (rad) rather than a length (m).
    pub angular: bool,
    /// Stiffness (of the linearisation for a nonlinear element), N/m or N m/rad.
    pub stiffness: Option<f64>,
    /// Damping (of the linearisation), N s/m or N m s/rad.
    pub damping: Option<f64>,
}

/// What an output measures, as far as the analyses need to know.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputKind {
    /// An acceleration of coordinates and points (its terms).
    Accel(Vec<(Var, f64)>),
    /// Anything else: a displacement, velocity, deflection, force or load.
    Other,
}

/// A named output: row of [`Vehicle::cy`] and [`Vehicle::dy`].
#[derive(Clone, Debug, PartialEq)]
pub struct Output {
    /// Its name.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// What it measures.
    pub kind: OutputKind,
}

/// A vehicle as numbers: `M q'' + C q' + K q = F u + G u' + E f`, its state space
/// `x' = A x + B u`, `y = Cy x + Dy u` over `x = [q; q']`, and the names of its parts.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// Model name.
    pub name: String,
    /// The parameters' names and values used (derived ones included).
    pub params: Vec<(String, f64)>,
    /// Coordinates, in the order of `q`.
    pub coords: Vec<Coord>,
    /// Rigid bodies.
    pub bodies: Vec<Body>,
    /// Road inputs.
    pub roads: Vec<RoadInput>,
    /// Force elements.
    pub elements: Vec<Element>,
    /// Named outputs, in the order of the rows of `cy`.
    pub outputs: Vec<Output>,
    /// The roads whose velocity is an input (indices into `roads`), in input order.
    pub vel_inputs: Vec<usize>,
    /// Mass matrix.
    pub m: DMatrix<f64>,
    /// Damping matrix.
    pub c: DMatrix<f64>,
    /// Stiffness matrix.
    pub k: DMatrix<f64>,
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix (roads, road velocities, actuators).
    pub b: DMatrix<f64>,
    /// Output matrix of the named outputs.
    pub cy: DMatrix<f64>,
    /// Feed-through of the named outputs.
    pub dy: DMatrix<f64>,
    /// The generalised gravity load on each coordinate per unit `g` (the static
    /// deflection under gravity solves `K q0 = g * gravity`).
    pub gravity: Vec<f64>,
    /// The state space: coordinates as outputs, then the named outputs.
    pub lti: Lti,
}

impl Vehicle {
    /// Number of coordinates.
    pub fn dof(&self) -> usize {
        self.coords.len()
    }

    /// The static deflection under gravity `g` (m/s^2): `q0` with `K q0 = g * gravity`,
    /// `None` when `K` has no unique solution (a rigid-body mode: no static equilibrium).
    pub fn static_deflection(&self, g: f64) -> Option<nalgebra::DVector<f64>> {
        let load = nalgebra::DVector::from_iterator(self.dof(), self.gravity.iter().map(|x| g * x));
        self.k.clone().lu().solve(&load).filter(|q| {
            let r = &self.k * q - &load;
            q.iter().all(|x| x.is_finite()) && r.norm() <= 1e-8 * load.norm().max(1.0)
        })
    }

    /// Index of a coordinate by name.
    pub fn coord_index(&self, name: &str) -> Option<usize> {
        self.coords.iter().position(|c| c.name == name)
    }

    /// The value of a parameter by name.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// The input names: road displacements, road velocities, actuator forces.
    pub fn inputs(&self) -> &[String] {
        &self.lti.inputs
    }

    /// Where each road input sits: delays behind the front-most input and tracks.
    pub fn placement(&self) -> Placement {
        let pos: Vec<(f64, f64)> = self.roads.iter().map(|r| (r.x, r.y)).collect();
        Placement::from_positions(&pos)
    }
}
