//! The bridge from the symbolic front end to the numeric analyses: a derived and
//! evaluated model ([`sprung_derivation::Evaluated`]) becomes the numeric [`Vehicle`] and [`Lti`]
//! that `sprung-ride` and `sprung-lti` read. This is the only place where the analyses
//! meet the language's types.

use nalgebra::{DMatrix, DVector};
use sprung_derivation::{Derivation, Evaluated, Numeric};
use sprung_dsl::Model;

use crate::lti::Lti;
use crate::nonlinear::{ElementData, NlError, Plant};
use crate::road::Placement;
use crate::vehicle::{
    Body, Coord, DofKind, Element, ElementKind, OutputKind, Owner, RoadInput, Var, Vehicle,
};

/// Built from a derived model evaluated at its parameter values.
pub trait FromEvaluated {
    /// From an evaluated model.
    fn from_evaluated(ev: &Evaluated) -> Self;
}

impl FromEvaluated for Lti {
    /// The state space: coordinates as outputs, then the named outputs
    /// (`sprung_lti::lti`'s module docs).
    fn from_evaluated(ev: &Evaluated) -> Lti {
        lti_from_parts(&ev.model, &ev.derivation, &ev.numeric)
    }
}

impl FromEvaluated for Vehicle {
    fn from_evaluated(ev: &Evaluated) -> Vehicle {
        vehicle_from_parts(&ev.model, &ev.derivation, &ev.numeric)
    }
}

/// The nonlinear plant of an evaluated model (`sprung_ride::nonlinear`, which knows no
/// `codegen`).
pub trait PlantFromEvaluated: Sized {
    /// The plant of an evaluated model, with the outputs of `lti` (coordinates, then the
    /// named outputs: [`FromEvaluated`]); the element and offset weights of each named
    /// output are found by name.
    ///
    /// # Errors
    /// Element vectors that do not fit the state space.
    fn from_evaluated(ev: &Evaluated, lti: &Lti) -> Result<Self, NlError>;
}

impl PlantFromEvaluated for Plant {
    fn from_evaluated(ev: &Evaluated, lti: &Lti) -> Result<Plant, NlError> {
        plant_from_parts(&ev.model, &ev.numeric, lti)
    }
}

/// The nonlinear plant of a model from its parts (for sweeps that derive once and
/// evaluate many times), with the outputs of `lti`.
///
/// # Errors
/// Element vectors that do not fit the state space.
pub fn plant_from_parts(model: &Model, num: &Numeric, lti: &Lti) -> Result<Plant, NlError> {
    {
        // Lti output k -> row of the model's outputs (cy, dy, y0), when it is one.
        let rows: Vec<Option<usize>> = lti
            .outputs
            .iter()
            .map(|name| model.outputs.iter().position(|o| &o.name == name))
            .collect();
        let pick = |v: &nalgebra::DVector<f64>| -> Vec<f64> {
            rows.iter()
                .map(|r| r.and_then(|r| v.get(r).copied()).unwrap_or(0.0))
                .collect()
        };
        let elements = num
            .nl
            .iter()
            .map(|e| ElementData {
                name: e.name.clone(),
                law: e.law.clone(),
                cx: e.cx.iter().copied().collect(),
                cu: e.cu.iter().copied().collect(),
                cdx: e.cdx.iter().copied().collect(),
                cdu: e.cdu.iter().copied().collect(),
                w: e.w.iter().copied().collect(),
                dy: pick(&e.dy),
            })
            .collect();
        let y0 = if num.y0.is_empty() {
            Vec::new()
        } else {
            pick(&num.y0)
        };
        Plant::new(lti, elements, y0)
    }
}

/// The state space of a model from its parts (for sweeps that derive once and evaluate
/// many times): coordinates as outputs, then the named outputs.
pub fn lti_from_parts(model: &Model, d: &Derivation, num: &Numeric) -> Lti {
    let n = d.dof();
    let ni = num.b.ncols();
    let mut outputs: Vec<String> = Vec::new();
    let mut output_units: Vec<String> = Vec::new();
    let mut rows: Vec<(DVector<f64>, DVector<f64>)> = Vec::new();
    for (i, c) in model.coords.iter().enumerate() {
        if model.outputs.iter().any(|o| o.name == c.name) {
            continue;
        }
        let mut cr = DVector::zeros(2 * n);
        cr[i] = 1.0;
        rows.push((cr, DVector::zeros(ni)));
        outputs.push(c.name.clone());
        output_units.push(c.unit().to_string());
    }
    for (o, out) in model.outputs.iter().enumerate() {
        rows.push((
            num.cy.row(o).transpose().into_owned(),
            num.dy.row(o).transpose().into_owned(),
        ));
        outputs.push(out.name.clone());
        output_units.push(out.unit.clone());
    }
    let p = rows.len();
    let mut c = DMatrix::zeros(p, 2 * n);
    let mut dd = DMatrix::zeros(p, ni);
    for (k, (cr, dr)) in rows.iter().enumerate() {
        c.set_row(k, &cr.transpose());
        dd.set_row(k, &dr.transpose());
    }
    let nr = d.roads.len();
    let nv = d.vel_inputs.len();
    let mut velocity_of = vec![None; ni];
    let mut input_units = Vec::with_capacity(ni);
    for (j, slot) in velocity_of.iter_mut().enumerate() {
        if j < nr {
            input_units.push("m".to_string());
        } else if j < nr + nv {
            *slot = Some(d.vel_inputs[j - nr]);
            input_units.push("m/s".to_string());
        } else {
            input_units.push("N".to_string());
        }
    }
    Lti {
        a: num.a.clone(),
        b: num.b.clone(),
        c,
        d: dd,
        states: d.states(),
        inputs: d.inputs(),
        input_units,
        outputs,
        output_units,
        velocity_of,
    }
}

fn var(v: &sprung_dsl::Var) -> Var {
    match *v {
        sprung_dsl::Var::Coord(i) => Var::Coord(i),
        sprung_dsl::Var::Road(r) => Var::Road(r),
    }
}

fn lin(l: &sprung_dsl::Lin, values: &[f64]) -> Vec<(Var, f64)> {
    l.terms
        .iter()
        .map(|(v, c)| (var(v), c.eval(values)))
        .collect()
}

/// The numeric vehicle of a model from its parts (see [`lti_from_parts`]).
pub fn vehicle_from_parts(model: &Model, d: &Derivation, num: &Numeric) -> Vehicle {
    let v = &num.values;
    let coords = model
        .coords
        .iter()
        .map(|c| Coord {
            name: c.name.clone(),
            kind: match c.kind {
                sprung_dsl::DofKind::Heave => DofKind::Heave,
                sprung_dsl::DofKind::Roll => DofKind::Roll,
                sprung_dsl::DofKind::Pitch => DofKind::Pitch,
            },
            owner: match c.owner {
                sprung_dsl::Owner::Body(b) => Owner::Body(b),
                sprung_dsl::Owner::Mass(m) => Owner::Mass(m),
            },
        })
        .collect();
    let bodies = model
        .bodies
        .iter()
        .map(|b| Body {
            name: b.name.clone(),
            heave: b.heave,
            roll: b.roll,
            pitch: b.pitch,
        })
        .collect();
    let roads = model
        .roads
        .iter()
        .map(|r| RoadInput {
            name: r.name.clone(),
            x: r.x.eval(v),
            y: r.y.eval(v),
            placed: r.placed,
        })
        .collect();
    let elements = model
        .elements
        .iter()
        .map(|e| Element {
            name: e.name.clone(),
            kind: match e.kind {
                sprung_dsl::ElementKind::Spring => ElementKind::Spring,
                sprung_dsl::ElementKind::Damper => ElementKind::Damper,
                sprung_dsl::ElementKind::Tyre => ElementKind::Tyre,
                sprung_dsl::ElementKind::AntiRollSimple | sprung_dsl::ElementKind::AntiRoll => {
                    ElementKind::AntiRoll
                }
                sprung_dsl::ElementKind::Actuator => ElementKind::Actuator,
                sprung_dsl::ElementKind::Stop => ElementKind::Stop,
            },
            stretch: lin(&e.stretch, v),
            angular: e.stretch_dim == sprung_dsl::units::Dim::ONE,
            stiffness: e.stiffness.as_ref().map(|k| k.eval(v)),
            damping: e.damping.as_ref().map(|c| c.eval(v)),
        })
        .collect();
    let outputs = model
        .outputs
        .iter()
        .map(|o| crate::vehicle::Output {
            name: o.name.clone(),
            unit: o.unit.clone(),
            kind: match &o.kind {
                sprung_dsl::OutputKind::Accel(l) => OutputKind::Accel(lin(l, v)),
                _ => OutputKind::Other,
            },
        })
        .collect();
    Vehicle {
        name: model.name.clone(),
        params: model
            .params
            .iter()
            .zip(v)
            .map(|(p, x)| (p.name.clone(), *x))
            .collect(),
        coords,
        bodies,
        roads,
        elements,
        outputs,
        vel_inputs: d.vel_inputs.clone(),
        m: num.m.clone(),
        c: num.c.clone(),
        k: num.k.clone(),
        a: num.a.clone(),
        b: num.b.clone(),
        cy: num.cy.clone(),
        dy: num.dy.clone(),
        gravity: d.gravity.iter().map(|g| g.eval(v)).collect(),
        lti: lti_from_parts(model, d, num),
    }
}

/// Where a model's road inputs sit at parameter values `values`.
pub fn placement(model: &Model, values: &[f64]) -> Placement {
    let pos: Vec<(f64, f64)> = model
        .roads
        .iter()
        .map(|r| (r.x.eval(values), r.y.eval(values)))
        .collect();
    Placement::from_positions(&pos)
}

/// The names of a model's road inputs.
pub fn road_names(model: &Model) -> Vec<String> {
    model.roads.iter().map(|r| r.name.clone()).collect()
}
