//! The IR the emitter reads: [`Ir`], the exact [`Derivation`] and [`ModelInfo`], what the
//! emitter needs of the model besides the equations (names, documentation, units, the
//! parameters' definitions, the value checks and where each name was declared).
//!
//! [`Ir::new`] (or [`crate::lower`]) builds both once; the emitter ([`crate::emit`]) reads
//! the IR alone and never sees the [`Model`]. Overriding defaults is a model-level operation
//! ([`Model::with_defaults`]) done before, so no caller edits an IR. The analyses need only
//! the [`Derivation`], which does not pay for the metadata.

use std::ops::Deref;

use sprung_dsl::{Diagnostics, Loc, Model, PExpr, Param, ParamKind, ValueCheck};

use crate::lagrange::{Derivation, DeriveError};

/// The emitter's input: the derivation and the model's metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct Ir {
    /// The exact equations of motion.
    pub derivation: Derivation,
    /// The model's names, docs, units, parameter definitions and declarations.
    pub info: ModelInfo,
}

impl Ir {
    /// Derives a model and takes its metadata.
    ///
    /// # Errors
    /// As [`Derivation::new`].
    pub fn new(model: &Model) -> Result<Ir, DeriveError> {
        Ok(Ir {
            derivation: Derivation::new(model)?,
            info: ModelInfo::of(model),
        })
    }
}

/// The derivation's fields and methods read through the IR.
impl Deref for Ir {
    type Target = Derivation;
    fn deref(&self) -> &Derivation {
        &self.derivation
    }
}

/// The model's metadata, as emission needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    /// The model's name (`model NAME;` or the file's stem).
    pub name: String,
    /// Where `model NAME;` names it.
    pub name_loc: Option<Loc>,
    /// The model's `//!` doc.
    pub doc: String,
    /// The file it came from, as given.
    pub file: String,
    /// The file's text, for located messages.
    pub source: String,
    /// Sample time of the emitted discrete model, s.
    pub sample_time: f64,
    /// Parameters in declaration order (base defaults, derived definitions, units, docs).
    pub params: Vec<Param>,
    /// Derived parameters in an order where each follows those it uses.
    pub derived_order: Vec<usize>,
    /// Coordinates, in the order of `q`.
    pub coords: Vec<CoordInfo>,
    /// Force elements, in declaration order.
    pub elements: Vec<ElementInfo>,
    /// Named outputs, in order.
    pub outputs: Vec<OutputInfo>,
    /// Roads, in the order of the road inputs: names and docs (the emitted index
    /// constants' docs).
    pub roads: Vec<InputInfo>,
    /// Actuators, in the order of the force inputs: names, docs and units.
    pub actuators: Vec<InputInfo>,
    /// The value checks ([`Model::value_checks`]): what the emitted `Params::validate`
    /// checks, the same rules as [`Model::check_values`].
    pub checks: Vec<ValueCheck>,
}

/// A coordinate: its name and its mass or moment of inertia.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordInfo {
    /// The coordinate's name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Its SI unit, `m` or `rad`.
    pub unit: &'static str,
    /// Its mass (heave) or moment of inertia (roll, pitch) in parameters.
    pub inertia: PExpr,
}

/// A force element, as far as value checks need it.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementInfo {
    /// The element's name.
    pub name: String,
    /// The statement keyword (`spring`, `tyre`, ...).
    pub keyword: &'static str,
    /// Stiffness in parameters, if any.
    pub stiffness: Option<PExpr>,
    /// Damping in parameters, if any.
    pub damping: Option<PExpr>,
    /// Track width of an anti-roll bar with ends.
    pub track: Option<PExpr>,
    /// The exact stretch row over the coordinates then the roads (`(index, coefficient)`,
    /// roads at `DOF + r`), and the exact stiffness and damping: what the emitter's
    /// element form of a nonlinear model's derivative reads. Empty when the exact
    /// arithmetic overflowed (the emitter then keeps the matrix form).
    pub row: Vec<(usize, crate::expr::Expr)>,
    /// See `row`.
    pub k: Option<crate::expr::Expr>,
    /// See `row`.
    pub c: Option<crate::expr::Expr>,
}

/// A road or an actuator: one input of the state space (an actuator's force, a road's
/// displacement and, when a damper touches it, its velocity).
#[derive(Clone, Debug, PartialEq)]
pub struct InputInfo {
    /// Its name.
    pub name: String,
    /// Its doc comment.
    pub doc: String,
    /// Its SI unit: `m` for a road (its velocity is in `m/s`), `N` or `N*m` for an
    /// actuator.
    pub unit: &'static str,
}

/// A named output.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputInfo {
    /// Its name.
    pub name: String,
    /// Its SI unit.
    pub unit: String,
    /// Its doc comment.
    pub doc: String,
    /// Where it is declared.
    pub loc: Loc,
}

impl ModelInfo {
    /// The metadata of a model.
    pub fn of(model: &Model) -> ModelInfo {
        ModelInfo {
            name: model.name.clone(),
            name_loc: model.name_loc,
            doc: model.doc.clone(),
            file: model.file.clone(),
            source: model.source.clone(),
            sample_time: model.sample_time,
            params: model.params.clone(),
            derived_order: model.derived_order.clone(),
            coords: model
                .coords
                .iter()
                .map(|c| CoordInfo {
                    name: c.name.clone(),
                    doc: c.doc.clone(),
                    unit: c.unit(),
                    inertia: c.inertia.clone(),
                })
                .collect(),
            elements: model
                .elements
                .iter()
                .map(|e| {
                    let what = || e.name.clone();
                    let row = crate::lagrange::stretch_coeffs(model, &e.stretch, what)
                        .unwrap_or_default();
                    let exact = |p: &Option<PExpr>| {
                        p.as_ref()
                            .and_then(|p| crate::lagrange::coefficient(p, what).ok())
                    };
                    ElementInfo {
                        name: e.name.clone(),
                        keyword: e.kind.keyword(),
                        stiffness: e.stiffness.clone(),
                        damping: e.damping.clone(),
                        track: e.track.clone(),
                        row,
                        k: exact(&e.stiffness),
                        c: exact(&e.damping),
                    }
                })
                .collect(),
            outputs: model
                .outputs
                .iter()
                .map(|o| OutputInfo {
                    name: o.name.clone(),
                    unit: o.unit.clone(),
                    doc: o.doc.clone(),
                    loc: o.loc,
                })
                .collect(),
            roads: model
                .roads
                .iter()
                .map(|r| InputInfo {
                    name: r.name.clone(),
                    doc: r.doc.clone(),
                    unit: "m",
                })
                .collect(),
            actuators: model
                .actuators()
                .into_iter()
                .filter_map(|i| model.elements.get(i))
                .map(|e| InputInfo {
                    name: e.name.clone(),
                    doc: e.doc.clone(),
                    unit: if e.stretch_dim == sprung_dsl::units::Dim::ONE {
                        "N*m"
                    } else {
                        "N"
                    },
                })
                .collect(),
            checks: model.value_checks(),
        }
    }

    /// Parameter names, indexed like [`ModelInfo::params`].
    pub fn param_names(&self) -> Vec<&str> {
        self.params.iter().map(|p| p.name.as_str()).collect()
    }

    /// The base parameters, in declaration order (the fields of the emitted `Params`).
    pub fn base_params(&self) -> impl Iterator<Item = (usize, &Param)> {
        self.params
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p.kind, ParamKind::Base { .. }))
    }

    /// The default values, derived ones computed in their order.
    pub fn defaults(&self) -> Vec<f64> {
        sprung_dsl::default_values(&self.params, &self.derived_order)
    }

    /// An empty set of diagnostics for this model's file.
    pub fn diagnostics(&self) -> Diagnostics {
        Diagnostics::new(&self.file, &self.source)
    }
}
