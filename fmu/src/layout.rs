//! The FMU's variables and their structure, shared by both FMI versions and by the glue.
//!
//! Value references: `0` time, then the base parameters (`PARAMETER_NAMES` order), the inputs
//! (road displacements, then actuator forces), the outputs, the continuous states, the state
//! derivatives, then the road velocities `NAME'` (inputs, one per road a damper touches) and
//! the switching functions of the nonlinear elements (locals, FMI 3.0's event indicators).
//! The FMI 2.0 index of a variable is its value reference plus one.
//!
//! For a model with road velocities the FMU integrates the held state `x~ = x - B_v y` of
//! the emitted `HeldDiscrete`, whose linear equations `x~' = A x~ + (B_y + A B_v) y + B_f f`
//! need no `y'`; the physical state is `x~ + B_v y`. The velocity components that differ
//! (structurally non-zero rows of `B_v`) are named `NAME'~`. The road velocity inputs
//! `NAME'` (start 0) enter what reads `y'` itself: the outputs (a damped tyre's force
//! `ct y'`) and, in a nonlinear model, the laws (a damped tyre's contact force decides its
//! lift-off). An importer connects them to the road's rate; left at 0, the states of a
//! linear model stay exact and only those output terms are missing.
//!
//! Dependencies (the non-zeros of the held `A`, `B`, `C`, `D`, and which parameters each
//! row depends on) are read from exact evaluations in the prime field of `sprung_exact::modp`
//! (`sprung_derivation::structure`): at a point in general position, with each base parameter moved
//! on its own, and with all of them moved. There is no rounding: an entry that is
//! identically zero is exactly zero, and one that is not is non-zero at such a point unless
//! it lies on the entry's zero set (probability about `degree / 2^61`); zeros that the
//! defaults make by symmetry (a left and right track equal) do not hide a dependency.

use nalgebra::DMatrix;
use sprung_derivation::structure::{state_space_fp, StateSpaceFp};
use sprung_derivation::Derivation;
use sprung_dsl::exact::modp::{self, Fp};
use sprung_dsl::{DofKind, Model, ParamKind};

use crate::Error;

/// One FMU variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// Its unit (`""` for none).
    pub unit: String,
    /// What it is.
    pub role: Role,
}

/// What a variable is.
#[derive(Clone, Debug, PartialEq)]
pub enum Role {
    /// The independent variable.
    Time,
    /// A tunable base parameter with its default.
    Parameter(f64),
    /// An input, start 0.
    Input,
    /// An output, with the value references it depends on.
    Output(Vec<u32>),
    /// A continuous state, start 0.
    State,
    /// The derivative of the state at value reference `.0`, with its dependencies.
    Derivative(u32, Vec<u32>),
    /// The velocity of the road at value reference `.0` (an input, start 0).
    RoadRate(u32),
    /// A switching function of a nonlinear element, positive on the branch it names (an
    /// event indicator).
    Switch,
}

/// All variables, indexed by value reference, and what the initial unknowns depend on.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The model's name (the FMU's model identifier).
    pub name: String,
    /// The model's doc.
    pub doc: String,
    /// Variables; the value reference of `variables[i]` is `i`.
    pub variables: Vec<Variable>,
    /// Per value reference of an initial unknown (outputs and derivatives): the parameters,
    /// states and inputs it depends on.
    pub initial: Vec<(u32, Vec<u32>)>,
    /// Per road, the column of `B` on its velocity (`None` when no damper touches it).
    pub rate_columns: Vec<Option<usize>>,
    /// Number of inputs (roads, then actuators).
    pub inputs: usize,
    /// Number of road velocity inputs.
    pub rates: usize,
    /// Number of switching functions (event indicators).
    pub switches: usize,
    /// Whether the model has nonlinear elements.
    pub nonlinear: bool,
}

/// The held-form matrices at one parameter point: `A`, `B_h` (over roads then actuators),
/// `C`, `D_h`, and `B_v` (one column per road).
struct Held {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    bv: DMatrix<f64>,
    /// `D_v`: the outputs over the road velocities.
    dv: DMatrix<f64>,
}

/// The held matrices at a point of the prime field, computed there exactly, then each
/// residue as a number (zero stays zero, a non-zero residue is at least 1), for the
/// pattern and row comparisons below.
fn held(d: &Derivation, s: &StateSpaceFp) -> Held {
    let roads = d.roads.len();
    let rates = d.vel_inputs.len();
    let acts = d.actuators.len();
    let ns = s.a.len();
    let ny = s.cy.len();
    let mut bv = vec![vec![Fp::ZERO; roads]; ns];
    for (k, &r) in d.vel_inputs.iter().enumerate() {
        for (i, row) in bv.iter_mut().enumerate() {
            row[r] = s.b[i][roads + k];
        }
    }
    // B_h = [B_y + A B_v, B_f], D_h = [D_y + C B_v, D_f].
    let times_bv = |m: &[Vec<Fp>], i: usize, r: usize| {
        (0..ns).fold(Fp::ZERO, |acc, j| acc.add(m[i][j].mul(bv[j][r])))
    };
    let mut b = vec![vec![Fp::ZERO; roads + acts]; ns];
    for (i, row) in b.iter_mut().enumerate() {
        for (r, x) in row.iter_mut().enumerate().take(roads) {
            *x = s.b[i][r].add(times_bv(&s.a, i, r));
        }
        for k in 0..acts {
            row[roads + k] = s.b[i][roads + rates + k];
        }
    }
    let mut dd = vec![vec![Fp::ZERO; roads + acts]; ny];
    for (i, row) in dd.iter_mut().enumerate() {
        for (r, x) in row.iter_mut().enumerate().take(roads) {
            *x = s.dy[i][r].add(times_bv(&s.cy, i, r));
        }
        for k in 0..acts {
            row[roads + k] = s.dy[i][roads + rates + k];
        }
    }
    let dm =
        |m: &[Vec<Fp>], cols: usize| DMatrix::from_fn(m.len(), cols, |i, j| m[i][j].value() as f64);
    Held {
        a: dm(&s.a, ns),
        b: dm(&b, roads + acts),
        c: dm(&s.cy, ns),
        d: dm(&dd, roads + acts),
        bv: dm(&bv, roads),
        dv: DMatrix::from_fn(ny, rates, |i, k| s.dy[i][roads + k].value() as f64),
    }
}

/// `s` with its first letter in lower case.
fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().chain(c).collect(),
        None => String::new(),
    }
}

/// A pair of the held matrices: the rows over the states and over the inputs.
type Rows = fn(&Held) -> (&DMatrix<f64>, &DMatrix<f64>);

/// `C` and `D` of the held form: the output rows.
fn out_m(h: &Held) -> (&DMatrix<f64>, &DMatrix<f64>) {
    (&h.c, &h.d)
}

/// `A` and `B` of the held form: the derivative rows.
fn der_m(h: &Held) -> (&DMatrix<f64>, &DMatrix<f64>) {
    (&h.a, &h.b)
}

/// `|x| > 0` anywhere in the evaluations.
fn nonzero(ms: &[&DMatrix<f64>], i: usize, j: usize) -> bool {
    ms.iter().any(|m| m[(i, j)] != 0.0)
}

impl Layout {
    /// The layout of a model at its defaults.
    ///
    /// # Errors
    /// A model whose derivation or numbers fail at the defaults, or whose FMU variable names
    /// would clash.
    pub fn of(model: &Model, d: &Derivation) -> Result<Layout, Error> {
        let base: Vec<(usize, &sprung_dsl::Param)> = model
            .params
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p.kind, ParamKind::Base { .. }))
            .collect();
        // Exact evaluations in the prime field: a point in general position (`g`), each base
        // parameter moved to another such value on its own, and all of them moved (`h`).
        let np_all = model.params.len();
        let far = modp::generic_point(2 * np_all);
        let (g, h) = far.split_at(np_all);
        let at = |base: &[Fp]| -> Result<Held, Error> {
            let v = model.values_fp(base).ok_or_else(|| {
                Error::Model("a derived parameter divides by zero at a generic point".into())
            })?;
            let s = state_space_fp(d, &v).ok_or_else(|| {
                Error::Model("the mass matrix is singular for every parameter value".into())
            })?;
            Ok(held(d, &s))
        };
        let at_default = at(g)?;
        // One evaluation per base parameter moved alone (None when that point is degenerate:
        // then that parameter's dependencies are taken as all).
        let singles: Vec<Option<Held>> = base
            .iter()
            .map(|&(i, _)| {
                let mut p = g.to_vec();
                p[i] = h[i];
                at(&p).ok()
            })
            .collect();
        let mut points: Vec<&Held> = vec![&at_default];
        points.extend(singles.iter().flatten());
        let all_point = at(h).ok();
        points.extend(all_point.iter());

        let ns = at_default.a.nrows();
        let ny = at_default.c.nrows();
        let roads = d.roads.len();
        let acts = d.actuators.len();
        let nw = roads + acts;
        let np = base.len();
        let vr_param = 1u32;
        let vr_input = vr_param + np as u32;
        let vr_output = vr_input + nw as u32;
        let vr_state = vr_output + ny as u32;
        let vr_der = vr_state + ns as u32;

        let mut variables = vec![Variable {
            name: "time".into(),
            description: "Simulation time".into(),
            unit: "s".into(),
            role: Role::Time,
        }];
        for (_, p) in &base {
            let ParamKind::Base { default } = p.kind else {
                continue;
            };
            variables.push(Variable {
                name: p.name.clone(),
                description: p.doc.clone(),
                unit: p.unit.clone(),
                role: Role::Parameter(default),
            });
        }
        for r in &model.roads {
            variables.push(Variable {
                name: r.name.clone(),
                description: if r.doc.is_empty() {
                    "Road displacement".into()
                } else {
                    r.doc.clone()
                },
                unit: "m".into(),
                role: Role::Input,
            });
        }
        for &e in &model.actuators() {
            let el = &model.elements[e];
            variables.push(Variable {
                name: el.name.clone(),
                description: if el.doc.is_empty() {
                    "Actuator force, extension positive".into()
                } else {
                    el.doc.clone()
                },
                unit: el.stretch_dim.force_for().spell(),
                role: Role::Input,
            });
        }
        let rates = d.vel_inputs.len();
        let nonlinear = !d.nl.is_empty();
        let vr_rate = vr_der + ns as u32;
        // Every state and input: what a row of a nonlinear model depends on (a law reads its
        // element's compression and rate, and its correction reaches every acceleration).
        let all: Vec<u32> = (0..ns as u32)
            .map(|j| vr_state + j)
            .chain((0..nw as u32).map(|j| vr_input + j))
            .chain((0..rates as u32).map(|k| vr_rate + k))
            .collect();
        // Dependencies of a row of [M | N] (states, inputs) over the points.
        let deps = |m: Rows, i: usize| -> Vec<u32> {
            if nonlinear {
                return all.clone();
            }
            let ms: Vec<&DMatrix<f64>> = points.iter().map(|h| m(h).0).collect();
            let ns_: Vec<&DMatrix<f64>> = points.iter().map(|h| m(h).1).collect();
            let mut v: Vec<u32> = (0..ns)
                .filter(|&j| nonzero(&ms, i, j))
                .map(|j| vr_state + j as u32)
                .collect();
            v.extend(
                (0..nw)
                    .filter(|&j| nonzero(&ns_, i, j))
                    .map(|j| vr_input + j as u32),
            );
            v.sort_unstable();
            v
        };
        // Parameters a row depends on: those whose single change moves an entry of the row.
        let param_deps = |m: Rows, i: usize| -> Vec<u32> {
            let (m0, n0) = m(&at_default);
            (0..np)
                .filter(|&k| match &singles[k] {
                    _ if nonlinear => true,
                    None => true,
                    Some(h) => {
                        let (m1, n1) = m(h);
                        m0.row(i) != m1.row(i) || n0.row(i) != n1.row(i)
                    }
                })
                .map(|k| vr_param + k as u32)
                .collect()
        };
        let mut initial = Vec::new();
        let dvs: Vec<&DMatrix<f64>> = points.iter().map(|h| &h.dv).collect();
        for (i, o) in model.outputs.iter().enumerate() {
            let mut dep = deps(out_m, i);
            if !nonlinear {
                // The road velocities an output reads (`D_v`).
                dep.extend(
                    (0..rates)
                        .filter(|&k| nonzero(&dvs, i, k))
                        .map(|k| vr_rate + k as u32),
                );
            }
            let mut init = param_deps(out_m, i);
            init.extend(&dep);
            init.sort_unstable();
            initial.push((vr_output + i as u32, init));
            variables.push(Variable {
                name: o.name.clone(),
                description: o.doc.clone(),
                unit: o.unit.clone(),
                role: Role::Output(dep),
            });
        }
        let n = model.coords.len();
        let bvs: Vec<&DMatrix<f64>> = points.iter().map(|h| &h.bv).collect();
        let mut state_units = Vec::new();
        for i in 0..ns {
            let c = &model.coords[i % n];
            let held_row = (0..roads).any(|r| nonzero(&bvs, i, r));
            let unit = match (c.kind, i < n) {
                (DofKind::Heave, true) => "m",
                (DofKind::Heave, false) => "m/s",
                (_, true) => "rad",
                (_, false) => "rad/s",
            };
            let (name, what) = if i < n {
                (c.name.clone(), "displacement")
            } else if held_row {
                (format!("{}'~", c.name), "held velocity")
            } else {
                (format!("{}'", c.name), "velocity")
            };
            let doc = c.doc.trim().trim_end_matches('.');
            let mut description = match (i < n, doc.is_empty()) {
                (true, true) => format!("`{}` {what}", c.name),
                (true, false) => doc.to_string(),
                (false, true) => format!("Rate of `{}` ({what})", c.name),
                (false, false) => format!("Rate of `{}`, {} ({what})", c.name, lower_first(doc)),
            };
            if held_row {
                description.push_str(&format!(
                    ": {}' minus B_v y, the road velocity's term eliminated so that no y' is an input (the physical {}' adds B_v times the road displacements)",
                    c.name, c.name
                ));
            }
            state_units.push(unit);
            variables.push(Variable {
                name,
                description,
                unit: unit.into(),
                role: Role::State,
            });
        }
        for i in 0..ns {
            let state = &variables[(vr_state as usize) + i];
            let der_unit = match state_units[i] {
                "m" => "m/s",
                "m/s" => "m/s^2",
                "rad" => "rad/s",
                _ => "rad/s^2",
            }
            .to_string();
            let dep = deps(der_m, i);
            let mut init = param_deps(der_m, i);
            init.extend(&dep);
            init.sort_unstable();
            initial.push((vr_der + i as u32, init));
            let name = format!("der({})", state.name);
            variables.push(Variable {
                name,
                description: format!("Derivative of {}", state.name),
                unit: der_unit,
                role: Role::Derivative(vr_state + i as u32, dep),
            });
        }
        for &r in &d.vel_inputs {
            let road = &model.roads[r];
            variables.push(Variable {
                name: format!("{}'", road.name),
                description: format!(
                    "Velocity of the road `{}` (its time derivative; 0 for a road held still): what a damper to it reads",
                    road.name
                ),
                unit: "m/s".into(),
                role: Role::RoadRate(vr_input + r as u32),
            });
        }
        let mut switches = 0;
        for e in &d.nl {
            let branches: Vec<(String, String)> = match &e.law {
                sprung_derivation::lagrange::NlLaw::LiftOff { .. } => vec![(
                    format!("{}.airborne", e.name),
                    "airborne (its contact force would be negative)".into(),
                )],
                sprung_derivation::lagrange::NlLaw::Stop { .. } => {
                    vec![(
                        format!("{}.engaged", e.name),
                        "engaged (its gap closed)".into(),
                    )]
                }
                sprung_derivation::lagrange::NlLaw::Asymmetric { .. } => vec![(
                    format!("{}.compressing", e.name),
                    "compressing (the compression coefficient acts)".into(),
                )],
                sprung_derivation::lagrange::NlLaw::Table { points, .. } => {
                    (1..points.len().saturating_sub(1))
                        .map(|k| {
                            (
                                format!("{}.above{k}", e.name),
                                format!("above the velocity of its point {k} (counted from 0)"),
                            )
                        })
                        .collect()
                }
            };
            for (name, what) in branches {
                switches += 1;
                variables.push(Variable {
                    name,
                    description: format!(
                        "Switching function of `{}`: positive while it is {what}; its sign changes are the kinks of the force (an event indicator)",
                        e.name
                    ),
                    unit: String::new(),
                    role: Role::Switch,
                });
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for v in &variables {
            if !seen.insert(v.name.as_str()) {
                return Err(Error::Model(format!(
                    "two FMU variables would be named `{}`: rename the output or parameter",
                    v.name
                )));
            }
        }
        let mut rate_columns = vec![None; roads];
        for (k, &r) in d.vel_inputs.iter().enumerate() {
            rate_columns[r] = Some(roads + k);
        }
        Ok(Layout {
            name: model.name.clone(),
            doc: model.doc.clone(),
            variables,
            initial,
            rate_columns,
            inputs: nw,
            rates,
            switches,
            nonlinear,
        })
    }

    /// The variables of one role, with their value references.
    pub fn of_role(&self, f: impl Fn(&Role) -> bool) -> impl Iterator<Item = (u32, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(move |(_, v)| f(&v.role))
            .map(|(i, v)| (i as u32, v))
    }
}
