//! Every evaluator of a nonlinear model agrees with every other, as a property of random
//! models (issue 22, item 2).
//!
//! The models are [`nonlinear_model_text`]'s: random bodies, masses and roads with every
//! nonlinear law (lift-off tyres with and without damping, bump and rebound stops,
//! asymmetric and tabulated dampers) on random placements, gravity, `load`, `force` and
//! `deflection` outputs, at parameter values in physical ranges. The states ([`states`])
//! put each element on each of its branches: a tyre in contact and in the air, a stop
//! open and engaged, an asymmetric damper compressing and rebounding, a table on each of
//! its segments and past both of its ends (each state is a random state moved along the
//! element's own row until its compression and rate reach a target well inside the
//! branch), states beside every kink on both sides (its switching function at 1e-9 of
//! its largest term), the rest state and random states.
//!
//! The evaluators, each against the reference `sprung_derivation::Numeric` (`rhs`, `outputs_at`,
//! `NlElement::correction_at`, and the laws' `switches` at `compression_at`):
//! - the runtime plant of `sprung-ride` (`Plant` built by `sprung_analysis::PlantFromEvaluated`),
//!   in two forms: `rhs_actual`, `output`, its elements' corrections at its own
//!   `stretch`, `switches`; and `rhs` on the branches its own switching functions give,
//!   with `switch_one`;
//! - the emitted module (`Model::derivative`, `outputs`, `corrections`), `f64` and `f32`,
//!   compiled once for the whole corpus into one program that prints its evaluations at
//!   the chosen states as JSON lines ([`HARNESS`]);
//! - the FMU's core on the linear models (see [`fmu_models`], [`FMU_HARNESS`]): its
//!   derivatives and outputs at the FMU's held state, at zero road velocities (the FMU's
//!   inputs have none).
//!
//! The norm: each entry's difference relative to the largest term of its row in the
//! reference (`|A_ij x_j|`, `|B_ij u_j|`, `|w_ie| s_e`, a static load's `|k J_j q0_j|`, at
//! least 1, with `s_e` the largest term of element `e`'s correction, such as `|ft0|`,
//! `k |J_j q0_j|`, `k |cx_j x_j|`, `d |cdx_j x_j|` for a lift-off tyre): at most 1e-12 for
//! double precision (measured on this corpus: 1.5e-15; on three corpora of 220 models:
//! up to 3.5e-13), and for single precision 1e-5 times the condition number of `K` in a
//! model with static loads ([`Case::tol_f32`]: the parameters, the states and
//! `Model::new`'s eliminations are all rounded to `f32`, and the static loads carry the
//! conditioning of `K`; measured: at most a tenth of that). A switching function's sign
//! must be the reference's wherever the reference is farther from zero than 1e-12 of its
//! largest term: everywhere but at the rest state, where an asymmetric damper's or a
//! table's switch at `c' = 0` is exactly zero (the test asserts that no other state
//! comes that near in double precision; in single precision the states placed 1e-9 either
//! side of a kink are within rounding, and no sign is asked there). The emitted switching
//! functions (`"sw"` in [`HARNESS`]) are compared in value too.
//!
//! The FMU's core is compared on every model, nonlinear ones included ([`fmu_models`]).

use proptest::prelude::*;
use sprung_analysis::nonlinear::Plant;
use sprung_analysis::{FromEvaluated, PlantFromEvaluated};
use sprung_derivation::numeric::Law;

use crate::generated::Rng;
use crate::random_models::nonlinear_model_text;

/// Tolerance of a double-precision evaluator, relative to the largest term of each row.
const TOL: f64 = 1e-12;
/// Tolerance of a single-precision evaluator (the emitted `f32` module), times the
/// condition number of `K` in a model with static loads ([`Case::tol_f32`]).
const TOL_F32: f64 = 1e-5;

/// The regimes of a law: a tyre in contact (0) or in the air (1), a stop open (0) or
/// engaged (1), an asymmetric damper rebounding (0) or compressing (1), a table of `n`
/// knots below its first knot (0), on segment `i` (`i + 1`) or above its last knot (`n`).
fn regime_count(law: &Law) -> usize {
    match law {
        Law::Table { points, .. } => points.len() + 1,
        _ => 2,
    }
}

/// The regime of a law at `(c, c')`.
fn regime(law: &Law, c: f64, cd: f64) -> usize {
    match law {
        Law::LiftOff { ft0, k, d } => usize::from(ft0 + k * c + d * cd < 0.0),
        Law::Stop {
            compression, gap, ..
        } => usize::from(if *compression { c > *gap } else { -c > *gap }),
        Law::Asymmetric { .. } => usize::from(cd > 0.0),
        Law::Table { points, .. } => points.partition_point(|&(vi, _)| vi <= cd),
    }
}

/// A compression and rate inside regime `r` of the law, from the current `(c, c')`,
/// well away from its kinks.
fn target(law: &Law, r: usize, c: f64, cd: f64, rng: &mut Rng) -> (f64, f64) {
    match law {
        Law::LiftOff { ft0, k, d } => {
            let p = (ft0.abs() + k * 0.01) * rng.range(0.05, 1.5);
            let p = if r == 1 { -p } else { p };
            ((p - ft0 - d * cd) / k, cd)
        }
        Law::Stop {
            compression, gap, ..
        } => {
            let into = if r == 1 {
                rng.range(0.002, 0.05)
            } else {
                -rng.range(0.002, 0.1)
            };
            let at = gap + into;
            (if *compression { at } else { -at }, cd)
        }
        Law::Asymmetric { .. } => {
            let s = rng.range(0.02, 2.5);
            (c, if r == 1 { s } else { -s })
        }
        Law::Table { points, .. } => {
            let v: Vec<f64> = points.iter().map(|p| p.0).collect();
            let n = v.len();
            let cd = if r == 0 {
                v[0] - rng.range(0.02, 1.5)
            } else if r == n {
                v[n - 1] + rng.range(0.02, 1.5)
            } else {
                v[r - 1] + rng.range(0.1, 0.9) * (v[r] - v[r - 1])
            };
            (c, cd)
        }
    }
}

/// One model of the corpus with everything the comparisons need.
struct Case {
    text: String,
    /// Whether the model has nonlinear elements (the corpus has a few linear ones, for
    /// the FMU).
    nonlinear: bool,
    ev: sprung_derivation::Evaluated,
    plant: Plant,
    /// Per named output, its index among the plant's outputs.
    plant_out: Vec<usize>,
    /// The states and inputs: `(x, u)`.
    states: Vec<(Vec<f64>, Vec<f64>)>,
    /// Per state, a jump of the road heights (m, one per road) for `road_edge`.
    edges: Vec<Vec<f64>>,
    /// The tolerance of single precision: [`TOL_F32`], times the condition number of `K`
    /// when the model has static loads (`Model::new` solves `K q0 = g * gravity` in
    /// `f32`, and a lift-off tyre's or a `load` output's static load carries its error).
    tol_f32: f64,
}

impl Case {
    fn new(text: String) -> Case {
        let ev = sprung_derivation::evaluate_source(&text, "random.sprung", &[])
            .unwrap_or_else(|e| panic!("a valid random model was refused: {e}\n{text}"));
        let nonlinear = !ev.numeric.nl.is_empty();
        let kappa = if ev.numeric.q_static.is_some() {
            let e = ev.numeric.k.clone().symmetric_eigen().eigenvalues;
            let (lo, hi) = e.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                (lo.min(v.abs()), hi.max(v.abs()))
            });
            (hi / lo).max(1.0)
        } else {
            1.0
        };
        let lti = sprung_analysis::lti::Lti::from_evaluated(&ev);
        let plant = Plant::from_evaluated(&ev, &lti).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let plant_out = ev
            .model
            .outputs
            .iter()
            .map(|o| plant.outputs.iter().position(|p| *p == o.name).unwrap())
            .collect();
        Case {
            text,
            nonlinear,
            ev,
            plant,
            plant_out,
            states: Vec::new(),
            edges: Vec::new(),
            tol_f32: TOL_F32 * kappa,
        }
    }

    fn num(&self) -> &sprung_derivation::Numeric {
        &self.ev.numeric
    }

    /// Draws the states ([`states`]) and a road edge for each: every road steps up or
    /// down by 5 mm to 8 cm, or not at all.
    fn draw(&mut self, rng: &mut Rng) {
        self.states = states(self, rng);
        let nr = self.ev.derivation.roads.len();
        self.edges = (0..self.states.len())
            .map(|_| {
                (0..nr)
                    .map(|_| match rng.next_u64() % 3 {
                        0 => 0.0,
                        1 => rng.range(0.005, 0.08),
                        _ => -rng.range(0.005, 0.08),
                    })
                    .collect()
            })
            .collect();
    }

    /// Whether the emitted module has `road_edge` (a nonlinear model with road velocities).
    fn has_edge(&self) -> bool {
        self.nonlinear && !self.ev.derivation.vel_inputs.is_empty()
    }
}

/// The states of a model: the rest state, four random states, and for every element and
/// every regime of its law a random state moved along the element's rows (the least
/// change of `x` that sets its compression and rate) into that regime.
fn states(case: &Case, rng: &mut Rng) -> Vec<(Vec<f64>, Vec<f64>)> {
    // The FMU's inputs have no road velocities (its state is held: see `fmu_state`).
    let rates = !fmu_models(case);
    let num = case.num();
    let n = num.a.nrows();
    let nq = n / 2;
    let nr = case.ev.derivation.roads.len();
    let nv = case.ev.derivation.vel_inputs.len();
    let ni = num.b.ncols();
    let random = |rng: &mut Rng| {
        let x: Vec<f64> = (0..n)
            .map(|i| {
                if i < nq {
                    rng.range(-0.05, 0.05)
                } else {
                    rng.range(-1.0, 1.0)
                }
            })
            .collect();
        let u: Vec<f64> = (0..ni)
            .map(|j| {
                if j < nr {
                    rng.range(-0.05, 0.05)
                } else if j < nr + nv {
                    if rates {
                        rng.range(-1.0, 1.0)
                    } else {
                        0.0
                    }
                } else {
                    rng.range(-2000.0, 2000.0)
                }
            })
            .collect();
        (x, u)
    };
    let mut out = vec![(vec![0.0; n], vec![0.0; ni])];
    for _ in 0..4 {
        out.push(random(rng));
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
    // x += a cx + b cdx, the least change that moves (c, c') to (tc, tcd):
    // [cx.cx, cx.cdx; cdx.cx, cdx.cdx] [a; b] = [tc - c; tcd - cd].
    let moved =
        |e: &sprung_derivation::numeric::NlElement, x: &mut [f64], u: &[f64], tc: f64, tcd: f64| {
            let (c, cd) = e.compression_at(x, u);
            let (cx, cdx) = (e.cx.as_slice(), e.cdx.as_slice());
            let (p, q, s) = (dot(cx, cx), dot(cx, cdx), dot(cdx, cdx));
            let det = p * s - q * q;
            let (dc, dcd) = (tc - c, tcd - cd);
            let a = (s * dc - q * dcd) / det;
            let b = (p * dcd - q * dc) / det;
            for (xi, (ci, di)) in x.iter_mut().zip(cx.iter().zip(cdx)) {
                *xi += a * ci + b * di;
            }
        };
    let big = |a: &[f64], v: &[f64]| {
        a.iter()
            .zip(v)
            .fold(0.0f64, |m, (a, b)| m.max((a * b).abs()))
    };
    for e in &num.nl {
        for r in 0..regime_count(&e.law) {
            let (mut x, u) = random(rng);
            let (c, cd) = e.compression_at(&x, &u);
            let (tc, tcd) = target(&e.law, r, c, cd, rng);
            moved(e, &mut x, &u, tc, tcd);
            out.push((x, u));
        }
        // Beside each kink, on both sides: the switching function at 1e-9 of its
        // largest term, a thousand times the sign comparison's threshold, so that the
        // evaluators must place every kink at the same compression or rate to 1e-9.
        for k in 0..e.law.switch_count() {
            for side in [-1.0, 1.0] {
                let (mut x, u) = random(rng);
                let (c, cd) = e.compression_at(&x, &u);
                let (s0, sc, sd) = e.law.switch_affine(k);
                let terms = s0
                    .abs()
                    .max(sc.abs() * big(e.cx.as_slice(), &x).max(big(e.cu.as_slice(), &u)))
                    .max(sd.abs() * big(e.cdx.as_slice(), &x).max(big(e.cdu.as_slice(), &u)));
                let g = side * 1e-9 * terms.max(1.0);
                let (tc, tcd) = if sc != 0.0 {
                    ((g - s0 - sd * cd) / sc, cd)
                } else {
                    (c, (g - s0) / sd)
                };
                moved(e, &mut x, &u, tc, tcd);
                out.push((x, u));
            }
        }
    }
    out
}

/// The reference's evaluations at one state, and the scale of each entry's terms.
struct Reference {
    dx: Vec<f64>,
    y: Vec<f64>,
    corr: Vec<f64>,
    sw: Vec<f64>,
    dx_scale: Vec<f64>,
    y_scale: Vec<f64>,
    corr_scale: Vec<f64>,
    sw_scale: Vec<f64>,
    /// The state just after the road edge `dh` (the plant's `edge_jump`: `Numeric` has
    /// none), and its scale: `|x_i|`, `|B_v dh|`, `|w_ie|` times the largest slope of the
    /// law times the edge's largest term of `s = cdu . dh`, at least 1.
    edge: Vec<f64>,
    edge_scale: Vec<f64>,
    /// Per element, its regime.
    regimes: Vec<usize>,
}

fn reference(case: &Case, x: &[f64], u: &[f64], dh: &[f64]) -> Reference {
    let num = case.num();
    let n = num.a.nrows();
    let nq = n / 2;
    // The static equilibrium's terms: a static load (of a lift-off tyre's law, of a `load`
    // output) sums `k J_i q0_i`, which cancel where a tyre carries nothing at rest.
    let q0: Vec<f64> = num
        .q_static
        .as_ref()
        .map_or(vec![0.0; nq], |q| q.iter().copied().collect());
    let no = num.cy.nrows();
    let mut dx = vec![0.0; n];
    num.rhs(x, u, &mut dx);
    let mut y = vec![0.0; no];
    num.outputs_at(x, u, &mut y);
    let mut corr = Vec::new();
    let mut corr_scale = Vec::new();
    let mut sw = Vec::new();
    let mut sw_scale = Vec::new();
    let mut regimes = Vec::new();
    let big = |a: &nalgebra::DVector<f64>, v: &[f64]| {
        a.iter()
            .zip(v)
            .fold(0.0f64, |m, (a, b)| m.max((a * b).abs()))
    };
    for e in &num.nl {
        let (c, cd) = e.compression_at(x, u);
        corr.push(e.correction_at(x, u));
        regimes.push(regime(&e.law, c, cd));
        // The largest term of the compression and of its rate.
        let sc = big(&e.cx, x).max(big(&e.cu, u));
        let sd = big(&e.cdx, x).max(big(&e.cdu, u));
        corr_scale.push(match &e.law {
            Law::LiftOff { ft0, k, d } => {
                ft0.abs().max(k * big(&e.cx, &q0)).max(k * sc).max(d * sd)
            }
            Law::Stop { gap, k, .. } => k * sc.max(*gap),
            Law::Asymmetric {
                compression,
                rebound,
            } => compression.max(*rebound) * sd,
            Law::Table { points, slope } => {
                let v: Vec<f64> = points.iter().map(|p| p.0).collect();
                let f: Vec<f64> = points.iter().map(|p| p.1).collect();
                let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let vmax = v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let smax = v
                    .windows(2)
                    .zip(f.windows(2))
                    .fold(slope.abs(), |m, (v, f)| {
                        m.max((f[1] - f[0]) / (v[1] - v[0]))
                    });
                fmax.max(smax * (sd + vmax))
            }
        });
        let ns = e.law.switch_count();
        let mut g = vec![0.0; ns];
        e.law.switches(c, cd, &mut g);
        for k in 0..ns {
            let (s0, a, b) = e.law.switch_affine(k);
            sw_scale.push(s0.abs().max(a.abs() * sc).max(b.abs() * sd));
        }
        sw.extend(g);
    }
    let row = |m: &nalgebra::DMatrix<f64>, d: &nalgebra::DMatrix<f64>, i: usize| {
        let a = (0..m.ncols()).fold(0.0f64, |s, j| s.max((m[(i, j)] * x[j]).abs()));
        (0..d.ncols()).fold(a, |s, j| s.max((d[(i, j)] * u[j]).abs()))
    };
    let dx_scale = (0..n)
        .map(|i| {
            num.nl
                .iter()
                .zip(&corr_scale)
                .fold(row(&num.a, &num.b, i), |s, (e, c)| s.max(e.w[i].abs() * c))
                .max(1.0)
        })
        .collect();
    let d = &case.ev.derivation;
    let static_terms = |o: usize| -> f64 {
        let r = &d.out_rows[o];
        if r.static_load.is_none() {
            return 0.0;
        }
        (0..nq).fold(0.0f64, |m, i| {
            m.max((r.q[i].eval(&num.values) * q0[i]).abs())
        })
    };
    let y_scale = (0..no)
        .map(|o| {
            num.nl
                .iter()
                .zip(&corr_scale)
                .fold(row(&num.cy, &num.dy, o), |s, (e, c)| {
                    s.max(e.dy[o].abs() * c)
                })
                .max(num.y0[o].abs())
                .max(static_terms(o))
                .max(1.0)
        })
        .collect();
    // The road edge: the sources are the roads, then the actuators (no jump).
    let nr = d.roads.len();
    let mut src = dh.to_vec();
    src.resize(num.b.ncols() - d.vel_inputs.len(), 0.0);
    let mut edge = x.to_vec();
    case.plant.edge_jump(&src, &mut edge);
    let rate_terms: Vec<(usize, f64)> = d
        .vel_inputs
        .iter()
        .enumerate()
        .map(|(v, &r)| (nr + v, dh[r]))
        .collect();
    let edge_scale = (0..n)
        .map(|i| {
            let lin = rate_terms
                .iter()
                .fold(x[i].abs(), |m, &(j, h)| m.max((num.b[(i, j)] * h).abs()));
            num.nl
                .iter()
                .fold(lin, |m, e| {
                    let s = rate_terms
                        .iter()
                        .fold(0.0f64, |m, &(j, h)| m.max((e.cdu[j] * h).abs()));
                    let slope = match &e.law {
                        Law::LiftOff { d, .. } => d.abs(),
                        Law::Stop { .. } => 0.0,
                        Law::Asymmetric {
                            compression,
                            rebound,
                        } => compression.abs().max(rebound.abs()),
                        Law::Table { points, slope } => {
                            points.windows(2).fold(slope.abs(), |m, p| {
                                m.max((p[1].1 - p[0].1) / (p[1].0 - p[0].0))
                            })
                        }
                    };
                    m.max(e.w[i].abs() * slope * s)
                })
                .max(1.0)
        })
        .collect();
    let corr_scale = corr_scale.iter().map(|s| s.max(1.0)).collect();
    Reference {
        edge,
        edge_scale,
        dx,
        y,
        corr,
        sw,
        dx_scale,
        y_scale,
        corr_scale,
        sw_scale,
        regimes,
    }
}

/// What one evaluator gives at one state (a quantity it does not evaluate is `None`).
#[derive(Default)]
struct Eval {
    who: String,
    tol: f64,
    dx: Option<Vec<f64>>,
    y: Option<Vec<f64>>,
    corr: Option<Vec<f64>>,
    sw: Option<Vec<f64>>,
    edge: Option<Vec<f64>>,
}

/// The in-process evaluators: the runtime plant, in its two forms.
fn in_process(case: &Case, x: &[f64], u: &[f64]) -> Vec<Eval> {
    let p = &case.plant;
    let n = p.n();
    let mut sw = vec![0.0; p.switch_count()];
    p.switches(x, u, &mut sw);
    let mut dx = vec![0.0; n];
    p.rhs_actual(x, u, &mut dx);
    let y: Vec<f64> = case.plant_out.iter().map(|&o| p.output(o, x, u)).collect();
    let corr: Vec<f64> = (0..p.elements.len())
        .map(|e| {
            let (c, cd) = p.stretch(e, x, u);
            p.elements[e].law.correction(c, cd)
        })
        .collect();
    let actual = Eval {
        who: "plant (rhs_actual, output, switches)".into(),
        tol: TOL,
        dx: Some(dx),
        y: Some(y),
        corr: Some(corr),
        sw: Some(sw.clone()),
        // The plant's `edge_jump` is the reference's road edge.
        edge: None,
    };
    let side: Vec<bool> = sw.iter().map(|g| *g > 0.0).collect();
    let mut dx = vec![0.0; n];
    p.rhs(x, u, &side, &mut dx);
    let one: Vec<f64> = (0..sw.len()).map(|i| p.switch_one(x, u, i)).collect();
    let branches = Eval {
        who: "plant (rhs on its branches, switch_one)".into(),
        tol: TOL,
        dx: Some(dx),
        sw: Some(one),
        ..Eval::default()
    };
    vec![actual, branches]
}

/// Tallies of a comparison run.
#[derive(Default, Debug)]
struct Tally {
    /// Worst relative difference per tolerance class (double, single).
    worst: [f64; 2],
    /// Where each worst difference is: quantity, evaluator, model's first line of
    /// elements, state.
    worst_at: [String; 2],
    /// Switching functions compared, and those at rest too near zero to have a sign.
    signs: usize,
    near: usize,
    /// Road edges compared (states of models with `road_edge`, times evaluators).
    edges: usize,
    /// Per law kind and regime (`LiftOff` 0..2, `Stop` 2..4, `Bilinear` 4..6, tables:
    /// below, inside, above 6..9), whether met.
    seen: [bool; 9],
}

/// Compares one evaluator with the reference; panics with the model and state on a
/// disagreement.
fn compare(case: &Case, s: usize, r: &Reference, e: &Eval, t: &mut Tally) {
    let (x, u) = &case.states[s];
    let class = usize::from(e.tol > TOL);
    let ctx = || {
        format!(
            "{} at state {s}\nx = {x:?}\nu = {u:?}\nmodel:\n{}",
            e.who, case.text
        )
    };
    let mut check = |what: &str, got: &Option<Vec<f64>>, want: &[f64], scale: &[f64]| {
        let Some(got) = got else { return };
        assert_eq!(got.len(), want.len(), "{what}: length\n{}", ctx());
        for (i, ((a, b), sc)) in got.iter().zip(want).zip(scale).enumerate() {
            let d = (a - b).abs() / sc;
            assert!(
                d <= e.tol,
                "{what}[{i}]: {a} vs the reference's {b}: {d:e} of its largest term {sc} > {:e} (single precision: {:e})\n{}",
                e.tol,
                case.tol_f32,
                ctx()
            );
            if d / e.tol > t.worst[class] {
                t.worst[class] = d / e.tol;
                t.worst_at[class] = format!("{what}[{i}] of {} at state {s}", e.who);
            }
        }
    };
    check("derivative", &e.dx, &r.dx, &r.dx_scale);
    check("outputs", &e.y, &r.y, &r.y_scale);
    check("corrections", &e.corr, &r.corr, &r.corr_scale);
    check("road_edge", &e.edge, &r.edge, &r.edge_scale);
    // Their values too, against their largest term floored at 1 as every row is.
    let sw_scale: Vec<f64> = r.sw_scale.iter().map(|v| v.max(1.0)).collect();
    check("switches", &e.sw, &r.sw, &sw_scale);
    t.edges += usize::from(e.edge.is_some());
    if let Some(sw) = &e.sw {
        assert_eq!(sw.len(), r.sw.len(), "switches: length\n{}", ctx());
        for (k, (a, b)) in sw.iter().zip(&r.sw).enumerate() {
            if b.abs() <= e.tol * r.sw_scale[k] {
                // In double precision only the rest state (a damper's switch at c' = 0)
                // comes this near; the states placed 1e-9 either side of a kink are
                // within single precision's rounding, where no sign is asked.
                assert!(
                    s == 0 || class == 1,
                    "switch {k}: the reference's {b} is within rounding of zero away from rest\n{}",
                    ctx()
                );
                t.near += 1;
                continue;
            }
            t.signs += 1;
            assert_eq!(
                *a > 0.0,
                *b > 0.0,
                "switch {k}: {a} vs the reference's {b}\n{}",
                ctx()
            );
        }
    }
}

/// Marks the regimes met at a state in `seen`.
fn mark(num: &sprung_derivation::Numeric, r: &Reference, seen: &mut [bool; 9]) {
    for (e, &g) in num.nl.iter().zip(&r.regimes) {
        let k = match &e.law {
            Law::LiftOff { .. } => g,
            Law::Stop { .. } => 2 + g,
            Law::Asymmetric { .. } => 4 + g,
            Law::Table { points, .. } => {
                6 + if g == 0 {
                    0
                } else if g == points.len() {
                    2
                } else {
                    1
                }
            }
        };
        seen[k] = true;
    }
}

/// The corpus: `nonlinear` nonlinear models and `linear` linear ones
/// ([`crate::random_models::model_text`]) of a fixed seed, with their states.
fn corpus(nonlinear: usize, linear: usize, seed: u64) -> Vec<Case> {
    let mut rng = Rng::new(seed);
    (0..nonlinear + linear)
        .map(|k| {
            let draws: Vec<u32> = (0..200).map(|_| rng.next_u64() as u32).collect();
            let mut case = Case::new(if k < nonlinear {
                nonlinear_model_text(&draws)
            } else {
                crate::random_models::model_text(&draws)
            });
            case.draw(&mut rng);
            case
        })
        .collect()
}

/// Checks the in-process evaluators of one case, and that every element met every
/// regime of its law.
fn check_in_process(case: &Case, t: &mut Tally) -> Vec<Reference> {
    let num = case.num();
    let mut met: Vec<Vec<bool>> = num
        .nl
        .iter()
        .map(|e| vec![false; regime_count(&e.law)])
        .collect();
    let mut refs = Vec::new();
    for (s, (x, u)) in case.states.iter().enumerate() {
        let r = reference(case, x, u, &case.edges[s]);
        for (m, &g) in met.iter_mut().zip(&r.regimes) {
            m[g] = true;
        }
        mark(num, &r, &mut t.seen);
        for e in in_process(case, x, u) {
            compare(case, s, &r, &e, t);
        }
        refs.push(r);
    }
    for (e, m) in num.nl.iter().zip(&met) {
        assert!(
            m.iter().all(|b| *b),
            "{}: a regime never met: {m:?}\n{}",
            e.name,
            case.text
        );
    }
    refs
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The runtime plant against `Numeric` on random nonlinear models (in-process, so many
    /// of them; the emitted code on a fixed corpus below).
    #[test]
    fn random_nonlinear_models_plant_agrees_with_numeric(
        v in prop::collection::vec(any::<u32>(), 48..200),
        seed in any::<u64>(),
    ) {
        let mut case = Case::new(nonlinear_model_text(&v));
        case.draw(&mut Rng::new(seed));
        check_in_process(&case, &mut Tally::default());
    }
}

/// The emitted module's part of the harness (per model, `{k}` its index): its
/// evaluations at the states `XS`, `US`, one JSON line per evaluator and state, each
/// quantity a key. A quantity is compared wherever its key is present; lines marked
/// `{NL}` are only for nonlinear models, `{EDGE}` only for those with `road_edge` (road
/// velocities). The emitted switching functions
/// (`Model::switches`, not on this branch yet) are one more line of each precision:
/// `{NL}line += &format!(",\"sw\":{}", j(&m.switches(x, u)));`.
const HARNESS: &str = r#"
fn run_{k}() {
    use m{k} as g;
    let m = match g::Model::new(&g::Params::DEFAULT) {
        Ok(m) => m,
        Err(e) => return println!("{{\"model\":{k},\"error\":{:?}}}", e.to_string()),
    };
    let m32 = match g::f32::Model::new(&g::f32::Params::DEFAULT) {
        Ok(m) => m,
        Err(e) => return println!("{{\"model\":{k},\"error\":{:?}}}", e.to_string()),
    };
    for (s, (x, u)) in XS_{k}.iter().zip(US_{k}.iter()).enumerate() {
        let mut line = format!("{{\"model\":{k},\"state\":{s},\"who\":\"emitted f64\"");
        line += &format!(",\"dx\":{}", j(&m.derivative(x, u)));
        line += &format!(",\"y\":{}", j(&m.outputs(x, u)));
        {NL}line += &format!(",\"corr\":{}", j(&m.corrections(x, u)));
        {NL}line += &format!(",\"sw\":{}", j(&m.switches(x, u)));
        {EDGE}line += &format!(",\"edge\":{}", j(&m.road_edge(x, &DH_{k}[s])));
        println!("{line}}}");
        let (x, u) = (&x.map(|v| v as f32), &u.map(|v| v as f32));
        let mut line = format!("{{\"model\":{k},\"state\":{s},\"who\":\"emitted f32\"");
        line += &format!(",\"dx\":{}", j32(&m32.derivative(x, u)));
        line += &format!(",\"y\":{}", j32(&m32.outputs(x, u)));
        {NL}line += &format!(",\"corr\":{}", j32(&m32.corrections(x, u)));
        {NL}line += &format!(",\"sw\":{}", j32(&m32.switches(x, u)));
        {EDGE}line += &format!(",\"edge\":{}", j32(&m32.road_edge(x, &DH_{k}[s].map(|v| v as f32))));
        println!("{line}}}");
    }
}
"#;

/// The FMU's part of the harness: the FMU's own core (`sprung-fmi`'s `common.rs`, the
/// FMI-independent part every FMI 3.0 and 2.0 call goes to, with the FMU's emitted
/// module and constants, the texts `sprung_fmu::parts` puts in its binary) driven at the
/// held states `FX` and the inputs `FW`: `Core::set_states`, `set_input`, `derivatives`,
/// `outputs`. The thin C shims are left out (their `#[no_mangle]` symbols would clash
/// between the models of one program; `fmu/tests` drive them).
const FMU_HARNESS: &str = r#"
fn fmu_run_{k}() {
    use fmu_{k}::common::Core;
    let mut c = match Core::new() {
        Ok(c) => c,
        Err(e) => return println!("{{\"model\":{k},\"error\":{:?}}}", e),
    };
    for (s, (x, w)) in FX_{k}.iter().zip(FW_{k}.iter()).enumerate() {
        let set = c.set_states(x).and_then(|_| (0..w.len()).try_for_each(|i| c.set_input(i, w[i])));
        match (set, c.derivatives(), c.outputs()) {
            (Ok(()), Ok(d), Ok(y)) => println!(
                "{{\"model\":{k},\"state\":{s},\"who\":\"fmu core\",\"dx\":{},\"y\":{}}}",
                j(&d),
                j(&y)
            ),
            (a, b, c) => println!("{{\"model\":{k},\"error\":{:?}}}", format!("{a:?} {b:?} {c:?}")),
        }
    }
}
"#;

/// The harness's shared part: numbers as JSON (a non-finite one as a string, which the
/// comparison refuses).
const HARNESS_MAIN: &str = r#"
fn j(v: &[f64]) -> String {
    let items: Vec<String> = v
        .iter()
        .map(|x| if x.is_finite() { format!("{x:?}") } else { format!("\"{x}\"") })
        .collect();
    format!("[{}]", items.join(","))
}

fn j32(v: &[f32]) -> String {
    let w: Vec<f64> = v.iter().map(|x| f64::from(*x)).collect();
    j(&w)
}
"#;

/// The models the FMU is compared on: every one, linear and nonlinear (`sprung fmu`
/// exports both; a nonlinear FMU's state is the held `x - B_v y` too, [`fmu_state`]).
fn fmu_models(_case: &Case) -> bool {
    true
}

/// The FMU's state of a physical state `x` at road heights `u`: the held `x~ = x - B_v y`
/// (`sprung-fmi`'s `common.rs`; its derivative is `x'` at zero road velocities), and its
/// inputs, the road heights and then the actuator forces.
fn fmu_state(case: &Case, x: &[f64], u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let d = &case.ev.derivation;
    let (nr, nv) = (d.roads.len(), d.vel_inputs.len());
    let b = &case.num().b;
    let mut held = x.to_vec();
    for (v, &road) in d.vel_inputs.iter().enumerate() {
        for (i, h) in held.iter_mut().enumerate() {
            *h -= b[(i, nr + v)] * u[road];
        }
    }
    let w = u[..nr].iter().chain(&u[nr + nv..]).copied().collect();
    (held, w)
}

/// A `[[f64; N]; S]` literal of the rows.
fn rows(v: &[Vec<f64>], n: usize) -> String {
    let r: Vec<String> = v
        .iter()
        .map(|r| {
            let e: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
            format!("[{}]", e.join(", "))
        })
        .collect();
    format!("[[f64; {n}]; {}] = [{}]", v.len(), r.join(",\n    "))
}

/// Emits every model of the corpus, compiles them with the harness into one program,
/// runs it and parses its lines: per model, per state, the evaluations.
fn emitted(cases: &[Case], dir: &std::path::Path) -> Vec<Vec<Vec<Eval>>> {
    use sprung_codegen::emit::{Options, Precision};
    let mut main = String::from(HARNESS_MAIN);
    let mut calls = String::new();
    for (k, case) in cases.iter().enumerate() {
        let ir = sprung_codegen::lower(&case.ev.model).unwrap();
        let text = sprung_codegen::emit::module(
            &ir,
            &Options {
                precision: Precision::Both,
                sample_time: None,
            },
        )
        .unwrap_or_else(|e| panic!("model {k}: {e}\n{}", case.text));
        let path = dir.join(format!("m{k}.rs"));
        std::fs::write(&path, text).unwrap();
        let n = case.num().a.nrows();
        let ni = case.num().b.ncols();
        let xs: Vec<Vec<f64>> = case.states.iter().map(|s| s.0.clone()).collect();
        let us: Vec<Vec<f64>> = case.states.iter().map(|s| s.1.clone()).collect();
        main.push_str(&format!(
            "mod m{k} {{\n    include!({:?});\n}}\nstatic XS_{k}: {};\nstatic US_{k}: {};\nstatic DH_{k}: {};\n",
            path.display().to_string(),
            rows(&xs, n),
            rows(&us, ni),
            rows(&case.edges, case.ev.derivation.roads.len())
        ));
        let harness = HARNESS.replace("{k}", &k.to_string());
        let keep = |l: &&str| {
            (case.nonlinear || !l.contains("{NL}")) && (case.has_edge() || !l.contains("{EDGE}"))
        };
        let harness: String = harness
            .lines()
            .filter(keep)
            .map(|l| format!("{}\n", l.replace("{NL}", "").replace("{EDGE}", "")))
            .collect();
        main.push_str(&harness);
        calls.push_str(&format!("    run_{k}();\n"));
        if fmu_models(case) {
            let parts = sprung_fmu::parts(&case.ev.model, &sprung_fmu::Options::default())
                .unwrap_or_else(|e| panic!("model {k}: the FMU: {e}\n{}", case.text));
            let (fx, fw): (Vec<Vec<f64>>, Vec<Vec<f64>>) = case
                .states
                .iter()
                .map(|(x, u)| fmu_state(case, x, u))
                .unzip();
            let nw = fw.first().map_or(0, Vec::len);
            let inner = |t: &str| {
                t.replace("crate::model", "super::model")
                    .replace("crate::constants", "super::constants")
            };
            main.push_str(&format!(
                "mod fmu_{k} {{\npub mod model {{\n{}\n}}\npub mod constants {{\n{}\n}}\npub mod common {{\n{}\n}}\n}}\nstatic FX_{k}: {};\nstatic FW_{k}: {};\n",
                parts.module,
                inner(&parts.constants),
                inner(sprung_fmu::glue::COMMON),
                rows(&fx, n),
                rows(&fw, nw)
            ));
            main.push_str(&FMU_HARNESS.replace("{k}", &k.to_string()));
            calls.push_str(&format!("    fmu_run_{k}();\n"));
        }
    }
    main.push_str(&format!("\nfn main() {{\n{calls}}}\n"));
    let src = dir.join("main.rs");
    std::fs::write(&src, &main).unwrap();
    let exe = dir.join("harness");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = std::process::Command::new(rustc)
        .args(["--edition", "2021", "--crate-type", "bin", "-A", "warnings"])
        .args(["-C", "opt-level=0", "-C", "debuginfo=0", "-o"])
        .arg(&exe)
        .arg(&src)
        .output()
        .expect("rustc runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the emitted modules and the harness do not compile:\n{}",
        &stderr[..stderr.len().min(6000)]
    );
    let run = std::process::Command::new(&exe)
        .output()
        .expect("the harness runs");
    assert!(run.status.success(), "{run:?}");
    let mut fmu_lines = 0;
    let mut evals: Vec<Vec<Vec<Eval>>> = cases
        .iter()
        .map(|c| (0..c.states.len()).map(|_| Vec::new()).collect())
        .collect();
    let vec_of = |v: &serde_json::Value, key: &str| -> Option<Vec<f64>> {
        v.get(key).map(|a| {
            a.as_array()
                .unwrap_or_else(|| panic!("{key}: not an array: {v}"))
                .iter()
                .map(|x| {
                    x.as_f64()
                        .unwrap_or_else(|| panic!("{key}: not a number: {v}"))
                })
                .collect()
        })
    };
    for line in String::from_utf8(run.stdout).unwrap().lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let k = v["model"].as_u64().unwrap() as usize;
        if let Some(e) = v.get("error") {
            panic!("model {k}: Model::new refused: {e}\n{}", cases[k].text);
        }
        let s = v["state"].as_u64().unwrap() as usize;
        let who = v["who"].as_str().unwrap().to_string();
        let tol = if who.contains("f32") {
            cases[k].tol_f32
        } else {
            TOL
        };
        if who.contains("fmu") {
            fmu_lines += 1;
        }
        evals[k][s].push(Eval {
            who,
            tol,
            dx: vec_of(&v, "dx"),
            y: vec_of(&v, "y"),
            corr: vec_of(&v, "corr"),
            sw: vec_of(&v, "sw"),
            edge: vec_of(&v, "edge"),
        });
    }
    let fmu_states: usize = cases
        .iter()
        .filter(|c| fmu_models(c))
        .map(|c| c.states.len())
        .sum();
    assert_eq!(fmu_lines, fmu_states, "FMU evaluations");
    evals
}

/// The fixed corpus: 24 random nonlinear models, each at its states in every regime, and
/// 6 linear ones (for the FMU), through every evaluator.
#[test]
fn random_nonlinear_models_agree_in_every_evaluator() {
    let cases = corpus(24, 6, 0x5EED_0022);
    let dir = crate::common::scratch("random-evaluators", "emitted");
    let emitted = emitted(&cases, &dir);
    let mut t = Tally::default();
    let mut states = 0;
    for (k, case) in cases.iter().enumerate() {
        let refs = check_in_process(case, &mut t);
        for (s, r) in refs.iter().enumerate() {
            let evals = &emitted[k][s];
            assert_eq!(
                evals.len(),
                2 + usize::from(fmu_models(case)),
                "model {k} state {s}: {} emitted evaluations\n{}",
                evals.len(),
                case.text
            );
            for e in evals {
                compare(case, s, r, e, &mut t);
            }
            states += 1;
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "{} models, {states} states: worst {:e} (f64), {:e} (f32) of the tolerance; {} switch signs, {} exactly zero at rest; {} road edges",
        cases.len(),
        t.worst[0],
        t.worst[1],
        t.signs,
        t.near,
        t.edges
    );
    eprintln!("worst at: {:?}", t.worst_at);
    assert!(t.edges > 0, "no road edge compared");
    // Every law in every regime somewhere in the corpus.
    assert!(t.seen.iter().all(|b| *b), "{:?}", t.seen);
}
