//! What moves: names for coordinates and mode shapes that an engineer recognises.
//!
//! A coordinate of a rigid body is named after the body and its kind (`body heave`,
//! `body pitch`); a point mass that stands on a tyre is a wheel, named after the mass
//! and the position of the road under its tyre (`wheel hop x1 (front left)`); any
//! other point mass is `NAME heave`. A mode is named after the coordinates that hold
//! most of its kinetic energy, so that the label does not depend on the units of the
//! coordinates (metres for heave, radians for rotations).

use crate::vehicle::{DofKind, ElementKind, Owner, Var, Vehicle};

/// The part of a label that names a coordinate, kept in pieces so that labels of
/// several coordinates can be joined without repeating the owner.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CoordLabel {
    /// What it belongs to: `body`, `wheel hop`, or the mass's name.
    pub group: String,
    /// What moves within the group: `heave`, `pitch`, `x1 (front left)`.
    pub what: String,
}

impl CoordLabel {
    /// The full label, `group what`.
    pub fn full(&self) -> String {
        format!("{} {}", self.group, self.what)
    }
}

/// Where a road contact lies, from its position relative to the centre of gravity:
/// `front left`, `rear`, `right`, or empty for a contact at the centre.
pub fn position_words(x: f64, y: f64) -> String {
    let mut w = Vec::new();
    if x > 0.0 {
        w.push("front");
    } else if x < 0.0 {
        w.push("rear");
    }
    if y > 0.0 {
        w.push("left");
    } else if y < 0.0 {
        w.push("right");
    }
    w.join(" ")
}

/// The road a point mass stands on: the first tyre whose stretch involves both the
/// mass's coordinate and a road input.
fn road_under(model: &Vehicle, coord: usize) -> Option<usize> {
    model
        .elements
        .iter()
        .filter(|e| e.kind == ElementKind::Tyre)
        .find_map(|e| {
            let on = e.stretch.iter().any(|(v, _)| *v == Var::Coord(coord));
            let road = e.stretch.iter().find_map(|(v, _)| match v {
                Var::Road(r) => Some(*r),
                Var::Coord(_) => None,
            });
            if on {
                road
            } else {
                None
            }
        })
}

/// Labels of every coordinate of a vehicle, in the order of `q` (the road positions
/// place the wheels: front or rear, left or right).
pub fn coord_labels(model: &Vehicle) -> Vec<CoordLabel> {
    model
        .coords
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let kind = match c.kind {
                DofKind::Heave => "heave",
                DofKind::Roll => "roll",
                DofKind::Pitch => "pitch",
            };
            match c.owner {
                Owner::Body(b) => CoordLabel {
                    group: model
                        .bodies
                        .get(b)
                        .map_or_else(|| c.name.clone(), |b| b.name.clone()),
                    what: kind.to_string(),
                },
                Owner::Mass(_) => match road_under(model, i) {
                    Some(r) => {
                        let road = &model.roads[r];
                        let pos = position_words(road.x, road.y);
                        CoordLabel {
                            group: "wheel hop".to_string(),
                            what: if pos.is_empty() {
                                c.name.clone()
                            } else {
                                format!("{} ({pos})", c.name)
                            },
                        }
                    }
                    None => CoordLabel {
                        group: c.name.clone(),
                        what: kind.to_string(),
                    },
                },
            }
        })
        .collect()
}

/// The label of a mode from the kinetic-energy share of each coordinate (shares sum to
/// one): the dominant coordinate first, then every other coordinate with at least a
/// third of the dominant share, in decreasing order, joined by ` + ` without repeating
/// the group (`body heave + pitch`, `wheel hop x3 (rear left) + x4 (rear right)`); a part
/// moving in opposite phase to the first is joined by ` - ` (`wheel hop x3 (rear left) +
/// x4 (rear right) - x1 (front left) - x2 (front right)`: the axles against each other).
/// When exactly two wheels move, `phase_deg` (the phase of each component) tells whether
/// they hop `in phase` or in `anti-phase` (axle hop or axle tramp).
pub fn mode_label(labels: &[CoordLabel], energy: &[f64], phase_deg: &[f64]) -> String {
    let mut order: Vec<usize> = (0..energy.len().min(labels.len())).collect();
    let top = energy.iter().fold(0.0f64, |s, &x| s.max(x));
    // Shares equal to 1e-3 of the largest count as equal, so ties (left and right
    // wheels of a symmetric car) are listed in coordinate order, not by rounding noise.
    let rank = |x: f64| {
        if top > 0.0 {
            (x / top * 1000.0).round() as i64
        } else {
            0
        }
    };
    order.sort_by(|&a, &b| rank(energy[b]).cmp(&rank(energy[a])).then(a.cmp(&b)));
    let Some(&first) = order.first() else {
        return String::new();
    };
    let mut out = labels[first].full();
    let mut last_group = labels[first].group.clone();
    let mut used = vec![first];
    let joined: Vec<usize> = order[1..]
        .iter()
        .copied()
        .take_while(|&i| !(energy[i] < top / 3.0 || energy[i].is_nan() || energy[i] <= 0.0))
        .collect();
    let two_wheels = joined.len() == 1
        && labels[first].group == "wheel hop"
        && labels[joined[0]].group == "wheel hop";
    for i in joined {
        used.push(i);
        // With more than two parts, a part moving against the first is subtracted
        // (`x3 + x4 - x1 - x2`: the rear axle against the front); two wheels say it after.
        let against = match (phase_deg.get(first), phase_deg.get(i)) {
            (Some(pf), Some(pi)) => (pf - pi).to_radians().cos() < 0.0,
            _ => false,
        };
        out.push_str(if against && !two_wheels { " - " } else { " + " });
        if labels[i].group == last_group {
            out.push_str(&labels[i].what);
        } else {
            out.push_str(&labels[i].full());
            last_group = labels[i].group.clone();
        }
    }
    if let [a, b] = used[..] {
        if labels[a].group == "wheel hop" && labels[b].group == "wheel hop" {
            if let (Some(pa), Some(pb)) = (phase_deg.get(a), phase_deg.get(b)) {
                let d = (pa - pb).to_radians().cos();
                out.push_str(if d >= 0.0 {
                    ", in phase"
                } else {
                    ", anti-phase"
                });
            }
        }
    }
    out
}
