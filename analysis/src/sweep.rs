//! Parameter sweeps of a model written in the language: the core is
//! `sprung_ride::sweep` (re-exported here); this module makes a model a
//! [`Family`] by deriving it once, exactly, and evaluating only the numbers for each
//! combination.

use sprung_dsl::Model;

use crate::lti::Lti;
use crate::nonlinear::{NlError, Plant};
use crate::road::Placement;
pub use sprung_ride::sweep::*;

/// A model derived once: a [`Family`] whose members are its evaluations.
pub struct Derived<'a> {
    model: &'a Model,
    derivation: sprung_derivation::Derivation,
}

impl Derived<'_> {
    /// The numbers and the state space at `values`.
    fn evaluate(&self, values: &[f64]) -> Result<(sprung_derivation::Numeric, Lti), MemberError> {
        let num = sprung_derivation::Numeric::new(&self.derivation, values)
            .map_err(|e| sprung_derivation::Error::Numeric(self.model.file.clone(), e))?;
        let lti = crate::lti_from_parts(self.model, &self.derivation, &num);
        Ok((num, lti))
    }
}

impl<'a> Derived<'a> {
    /// Derives `model` (exact, once).
    ///
    /// # Errors
    /// The model does not derive.
    pub fn new(model: &'a Model) -> Result<Derived<'a>, sprung_derivation::Error> {
        Ok(Derived {
            model,
            derivation: sprung_derivation::derive(model)?,
        })
    }
}

/// Why a member of a [`Derived`] family cannot be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum MemberError {
    /// The numbers do not evaluate (a singular mass matrix, a bad value).
    #[error(transparent)]
    Model(#[from] sprung_derivation::Error),
    /// The nonlinear plant does not fit its state space.
    #[error("{0}: {1}")]
    Plant(String, #[source] NlError),
}

impl Family for Derived<'_> {
    type Error = MemberError;

    fn name(&self) -> String {
        self.model.name.clone()
    }

    fn unit(&self, param: &str) -> String {
        self.model
            .param_index(param)
            .map(|i| self.model.params[i].unit.clone())
            .unwrap_or_default()
    }

    fn values(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, MemberError> {
        self.model
            .values_with(overrides)
            .map_err(|e| sprung_derivation::Error::Model(e).into())
    }

    fn at(&self, values: &[f64]) -> Result<(Lti, Placement), MemberError> {
        let (_, lti) = self.evaluate(values)?;
        Ok((lti, crate::bridge::placement(self.model, values)))
    }

    fn is_nonlinear(&self) -> bool {
        self.model.is_nonlinear()
    }

    fn plant(&self, values: &[f64]) -> Result<(Lti, Placement, Option<Plant>), MemberError> {
        let (num, lti) = self.evaluate(values)?;
        let plant = crate::bridge::plant_from_parts(self.model, &num, &lti)
            .map_err(|e| MemberError::Plant(self.model.file.clone(), e))?;
        Ok((
            lti,
            crate::bridge::placement(self.model, values),
            Some(plant),
        ))
    }
}

/// Runs a sweep of a model's parameters (see [`sweep_with_road`]).
///
/// # Errors
/// As `sprung_ride::sweep::sweep`; the model does not derive.
pub fn sweep(
    model: &Model,
    spec: &SweepSpec,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepResult, SweepError> {
    sweep_with_road(model, spec, None, progress)
}

/// As [`sweep`], with road-response metrics too.
///
/// # Errors
/// As `sprung_ride::sweep::sweep_with_road`; the model does not derive.
pub fn sweep_with_road(
    model: &Model,
    spec: &SweepSpec,
    road: Option<&RoadSweep>,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepResult, SweepError> {
    let family = Derived::new(model).map_err(|e| SweepError::Model(Box::new(e)))?;
    sprung_ride::sweep::sweep_with_road(&family, spec, road, progress)
}
