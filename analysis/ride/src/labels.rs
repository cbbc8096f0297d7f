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

/// Where the road under each coordinate lies relative to the centre of gravity:
/// `Some((x, y))` (x forward, y left, m) for a wheel (a point
/// mass on a tyre), `None` for any other coordinate.
pub fn wheel_positions(model: &Vehicle) -> Vec<Option<(f64, f64)>> {
    model
        .coords
        .iter()
        .enumerate()
        .map(|(i, c)| match c.owner {
            Owner::Mass(_) => road_under(model, i).map(|r| {
                let road = &model.roads[r];
                (road.x, road.y)
            }),
            Owner::Body(_) => None,
        })
        .collect()
}

/// The name an engineer gives a mode, from the kinetic-energy share of each coordinate
/// (`energy`, summing to one), its signed shape (`shape`: the sign tells the phase) and
/// the position of each wheel ([`wheel_positions`]):
/// - when the body (every coordinate that is not a wheel) holds at least half of the
///   energy, the body motions holding at least a third of the largest share, largest
///   first: `heave`, `pitch`, `roll`, `heave + pitch`;
/// - else a wheel hop, named after the wheels holding at least a third of the largest
///   wheel share: one wheel, `wheel hop` (`wheel hop (front)` where a second axle or
///   side exists); one axle's two wheels, `front wheel hop, left and right in phase` or
///   `in opposite phase`; one side's front and rear wheels, `wheel hop, front and rear in
///   phase` or `in opposite phase`; four wheels, `wheel hop, all four in phase`, `wheel
///   hop, front and rear in opposite phase`, `wheel hop, left and right in opposite
///   phase`, or `wheel warp` (the diagonals in opposite phase).
///
/// Any other pattern falls back to [`mode_label`]'s list of coordinates.
pub fn mode_name(model: &Vehicle, energy: &[f64], shape: &[f64], phase_deg: &[f64]) -> String {
    let pos = wheel_positions(model);
    let n = energy.len().min(pos.len()).min(shape.len());
    let wheel_energy: f64 = (0..n)
        .filter(|&i| pos[i].is_some())
        .map(|i| energy[i])
        .sum();
    let body_energy: f64 = (0..n)
        .filter(|&i| pos[i].is_none())
        .map(|i| energy[i])
        .sum();
    let fallback = || mode_label(&coord_labels(model), energy, phase_deg);
    let kind = |i: usize| match model.coords[i].kind {
        DofKind::Heave => "heave",
        DofKind::Roll => "roll",
        DofKind::Pitch => "pitch",
    };
    // The coordinates of a set holding at least a third of its largest share, largest
    // first (ties in coordinate order).
    let leading = |wheels: bool| -> Vec<usize> {
        let set: Vec<usize> = (0..n).filter(|&i| pos[i].is_some() == wheels).collect();
        let top = set.iter().map(|&i| energy[i]).fold(0.0f64, f64::max);
        let mut v: Vec<usize> = set
            .into_iter()
            .filter(|&i| top > 0.0 && energy[i] >= top / 3.0)
            .collect();
        let rank = |i: usize| (energy[i] / top * 1000.0).round() as i64;
        v.sort_by(|&a, &b| rank(b).cmp(&rank(a)).then(a.cmp(&b)));
        v
    };
    if body_energy >= wheel_energy {
        let parts = leading(false);
        let mut kinds: Vec<&str> = Vec::new();
        for &i in &parts {
            if kinds.contains(&kind(i)) {
                return fallback();
            }
            kinds.push(kind(i));
        }
        return if kinds.is_empty() {
            fallback()
        } else {
            kinds.join(" + ")
        };
    }
    let wheels = leading(true);
    let at = |i: usize| pos[i].unwrap_or((0.0, 0.0));
    let sign = |i: usize| shape[i] >= 0.0;
    // Whether the model has wheels on more than one axle (x) or side (y).
    let all: Vec<(f64, f64)> = pos.iter().flatten().copied().collect();
    let spread = |f: fn(&(f64, f64)) -> f64| {
        all.iter().any(|p| f(p) > 0.0) && all.iter().any(|p| f(p) < 0.0)
    };
    let phase = |same: bool| {
        if same {
            "in phase"
        } else {
            "in opposite phase"
        }
    };
    match wheels[..] {
        [a] => {
            let (x, y) = at(a);
            let mut w = Vec::new();
            if spread(|p| p.0) {
                w.push(if x > 0.0 { "front" } else { "rear" });
            }
            if spread(|p| p.1) {
                w.push(if y > 0.0 { "left" } else { "right" });
            }
            if w.is_empty() {
                "wheel hop".into()
            } else {
                format!("wheel hop ({})", w.join(" "))
            }
        }
        [a, b] => {
            let ((xa, ya), (xb, yb)) = (at(a), at(b));
            let same = sign(a) == sign(b);
            if xa == xb && (ya > 0.0) != (yb > 0.0) {
                let axle = if !spread(|p| p.0) {
                    ""
                } else if xa > 0.0 {
                    "front "
                } else {
                    "rear "
                };
                format!("{axle}wheel hop, left and right {}", phase(same))
            } else if ya == yb && (xa > 0.0) != (xb > 0.0) {
                let side = if !spread(|p| p.1) {
                    ""
                } else if ya > 0.0 {
                    "left "
                } else {
                    "right "
                };
                format!("{side}wheel hop, front and rear {}", phase(same))
            } else {
                fallback()
            }
        }
        [_, _, _, _] => {
            let s = |front: bool, left: bool| {
                wheels
                    .iter()
                    .find(|&&i| (at(i).0 > 0.0) == front && (at(i).1 > 0.0) == left)
                    .map(|&i| sign(i))
            };
            let (Some(fl), Some(fr), Some(rl), Some(rr)) = (
                s(true, true),
                s(true, false),
                s(false, true),
                s(false, false),
            ) else {
                return fallback();
            };
            match (fl == fr, rl == rr, fl == rl) {
                (true, true, true) => "wheel hop, all four in phase".into(),
                (true, true, false) => "wheel hop, front and rear in opposite phase".into(),
                (false, false, true) => "wheel hop, left and right in opposite phase".into(),
                (false, false, false) => "wheel warp (the diagonals in opposite phase)".into(),
                _ => fallback(),
            }
        }
        _ => fallback(),
    }
}
