//! Time responses of models with nonlinear elements: [`sprung_ride::nonlinear`], which
//! takes a numeric plant and a road placement, and here the same runs of a model read
//! from its file (the placement of its road inputs from the model, [`crate::placement`]).

pub use sprung_ride::nonlinear::*;

use crate::road::RoadSpec;
use crate::sim::RoadRun;

/// Simulates a nonlinear model driving over a road at constant speed
/// ([`sprung_ride::nonlinear::simulate_road`] at the model's road placement).
///
/// # Errors
/// As [`sprung_ride::nonlinear::simulate_road`].
pub fn simulate_road(
    model: &sprung_dsl::Model,
    values: &[f64],
    plant: &Plant,
    road: &RoadSpec,
    outputs: &[usize],
    run: &RoadRun,
    method: NlMethod,
) -> Result<NlResponse, NlError> {
    simulate_road_with(model, values, plant, road, outputs, run, method, true)
}

/// As [`simulate_road`], with or without the sampled extremes
/// ([`sprung_ride::nonlinear::simulate_with`]).
///
/// # Errors
/// As [`simulate_road`].
#[allow(clippy::too_many_arguments)]
pub fn simulate_road_with(
    model: &sprung_dsl::Model,
    values: &[f64],
    plant: &Plant,
    road: &RoadSpec,
    outputs: &[usize],
    run: &RoadRun,
    method: NlMethod,
    extremes: bool,
) -> Result<NlResponse, NlError> {
    let place = crate::placement(model, values);
    sprung_ride::nonlinear::simulate_road_with(&place, plant, road, outputs, run, method, extremes)
}
