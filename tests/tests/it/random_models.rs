//! Random valid models, written as DSL text, through the whole runtime path.
//!
//! Each case builds a model nobody has written: zero to two rigid bodies with a random
//! non-empty subset of heave, roll and pitch, random points and sometimes a centre of
//! gravity away from the reference point (a coupled mass matrix), point masses, road
//! inputs (some with a contact point), and springs, dampers, tyres (some damped),
//! anti-roll bars (simple and with ends) and actuators between random attachments, with
//! random outputs. The nonlinear generator ([`nonlinear_model_text`]) adds gravity and
//! every nonlinear law on random placements: lift-off tyres (damped or not), bump and
//! rebound stops, asymmetric and tabulated dampers, and `load` outputs. For each it
//! checks: no panic, the text parses and validates, the derivation and the numeric
//! evaluation succeed, `M` is symmetric positive definite, `K` and `C` are symmetric
//! positive semidefinite, the state space agrees with the second-order form (`M A_lower =
//! [-K, -C]`, `M B_lower = [F, G_v, E]`, upper block `[0, I]`), and the rigid-body
//! warning is given exactly when `K` is singular.
//!
//! The generated code of random models is compiled at test time: `emit_compile` compiles
//! some of these models, and `random_evaluators` compiles a fixed corpus of nonlinear ones
//! with a harness and compares every evaluator (the emitted code, `Numeric`, the runtime
//! plant, the FMU's core) at states in every regime.
//!
//! The generator draws from a stream of integers (proptest shrinks the stream, which
//! shrinks the model). Parameter values carry a unique trailing digit group, so that no
//! two parameters are equal by accident, and structural checks are not fooled by a
//! coincidence of values.

use nalgebra::DMatrix;
use proptest::prelude::*;

/// Draws choices from proptest's integers.
struct Draw<'a> {
    v: &'a [u32],
    i: usize,
    uniq: u32,
}

impl Draw<'_> {
    fn pick(&mut self, n: usize) -> usize {
        let x = self.v.get(self.i).copied().unwrap_or(0);
        self.i += 1;
        x as usize % n.max(1)
    }
    fn chance(&mut self, percent: usize) -> bool {
        self.pick(100) < percent
    }
    /// A decimal literal in `[lo, hi)`, unique in the model.
    fn value(&mut self, lo: f64, hi: f64) -> String {
        let f = self.pick(1000) as f64 / 1000.0;
        self.uniq += 1;
        format!("{:.3}{:04}", lo + f * (hi - lo), self.uniq)
    }
}

/// An attachment: its text and who owns it (so that two ends on one owner are avoided).
#[derive(Clone)]
struct End {
    text: String,
    owner: String,
}

/// A random valid linear model (the stream of draws of this generator's first version,
/// unchanged: `emit_compile` compiles some of them).
pub(crate) fn model_text(v: &[u32]) -> String {
    generate(v, false)
}

/// A random valid nonlinear model: the linear generator's bodies, masses, roads,
/// elements and outputs, with, among the elements, every nonlinear law on random
/// placements: lift-off tyres (damped or not) from any movable end to any road, bump and
/// rebound stops between any two ends (a road and the ground included), asymmetric
/// dampers and tabulated dampers ([`table_text`]), and `load` outputs of tyres. At least
/// one nonlinear element. Gravity in most models (always with a lift-off tyre or a `load`
/// output); with gravity the coordinates are held (a spring to the ground at every
/// movable end when the drawn springs leave a rigid-body mode), so that the static loads
/// exist. Bodies have at least three points, so that springs at their points hold them.
pub(crate) fn nonlinear_model_text(v: &[u32]) -> String {
    generate(v, true)
}

/// A damper table through the origin, as the language's text `[(v, F), ...]`: 2 to 6
/// knots, velocities strictly increasing by 0.05 to 1.55 m/s, slopes 100 to 4100 N s/m
/// (or flat, 0, one segment in seven), non-decreasing forces; the origin is a knot, or
/// lies inside the segment that straddles it (its two knots on one line through the
/// origin). Exact decimals (thousandths of m/s and of newtons), so the language's exact
/// rationals and the evaluators' doubles are the same numbers.
fn table_text(d: &mut Draw) -> String {
    let slope = |d: &mut Draw| -> i64 {
        if d.chance(14) {
            0
        } else {
            100 + d.pick(4000) as i64
        }
    };
    let step = |d: &mut Draw| 50 + d.pick(1500) as i64;
    // Knots in thousandths of m/s and of newtons (slope [N s/m] x mm/s = mN).
    let (mut neg, mut pos) = (d.pick(3), d.pick(3));
    let mut knots: Vec<(i64, i64)> = Vec::new();
    if d.chance(65) || neg == 0 || pos == 0 {
        if neg + pos == 0 {
            pos = 1;
        }
        knots.push((0, 0));
    } else {
        let s = 100 + d.pick(4000) as i64;
        let (a, b) = (step(d), step(d));
        knots.push((-a, -s * a));
        knots.push((b, s * b));
        neg -= 1;
        pos -= 1;
    }
    for _ in 0..neg {
        let (v0, f0) = knots[0];
        let dv = step(d);
        knots.insert(0, (v0 - dv, f0 - slope(d) * dv));
    }
    for _ in 0..pos {
        let (v1, f1) = knots[knots.len() - 1];
        let dv = step(d);
        knots.push((v1 + dv, f1 + slope(d) * dv));
    }
    let milli = |x: i64| {
        let sign = if x < 0 { "-" } else { "" };
        format!("{sign}{}.{:03}", x.abs() / 1000, x.abs() % 1000)
    };
    let pts: Vec<String> = knots
        .iter()
        .map(|&(v, f)| format!("({}, {})", milli(v), milli(f)))
        .collect();
    format!("table [{}]", pts.join(", "))
}

/// The generator: `nl` adds gravity, the nonlinear laws and `load` outputs (see
/// [`nonlinear_model_text`]); without it the draws are those of [`model_text`].
fn generate(v: &[u32], nl: bool) -> String {
    let mut d = Draw { v, i: 0, uniq: 0 };
    let mut params = String::new();
    let mut body = String::new();
    let mut n_params = 0;
    let mut param = |d: &mut Draw, unit: &str, lo: f64, hi: f64| {
        n_params += 1;
        let name = format!("p{n_params}");
        params.push_str(&format!("param {name}: {unit} = {};\n", d.value(lo, hi)));
        name
    };
    let gravity = nl && d.chance(85);
    if gravity {
        body.push_str("gravity = g;\n");
    }
    let mut movable: Vec<End> = Vec::new();
    let mut rolls: Vec<String> = Vec::new();
    let nb = d.pick(3);
    for b in 0..nb {
        let dofs = 1 + d.pick(7);
        let name = format!("b{b}");
        body.push_str(&format!("body {name} {{\n"));
        if dofs & 1 != 0 {
            let m = param(&mut d, "kg", 100.0, 2000.0);
            body.push_str(&format!("    mass {m};\n    heave h{b};\n"));
            movable.push(End {
                text: format!("h{b}"),
                owner: name.clone(),
            });
        }
        if dofs & 1 != 0 && d.chance(30) {
            // The centre of gravity away from the reference point: a coupled mass matrix.
            let x = d.value(-1.0, 1.0);
            let y = d.value(-0.5, 0.5);
            body.push_str(&format!("    cg at ({x}, {y});\n"));
        }
        if dofs & 2 != 0 {
            let i = param(&mut d, "kg*m^2", 50.0, 3000.0);
            body.push_str(&format!("    roll r{b}, inertia {i};\n"));
            rolls.push(format!("r{b}"));
        }
        if dofs & 4 != 0 {
            let i = param(&mut d, "kg*m^2", 50.0, 3000.0);
            body.push_str(&format!("    pitch t{b}, inertia {i};\n"));
        }
        let points = if nl { 3 + d.pick(2) } else { 1 + d.pick(4) };
        for p in 0..points {
            let mut coord = |d: &mut Draw| {
                let sign = if d.chance(50) { "-" } else { "" };
                if d.chance(50) {
                    format!("{sign}{}", param(d, "m", 0.1, 2.0))
                } else {
                    format!("{sign}{}", d.value(0.1, 2.0))
                }
            };
            let x = coord(&mut d);
            let y = coord(&mut d);
            body.push_str(&format!("    point q{p} at ({x}, {y});\n"));
            movable.push(End {
                text: format!("{name}.q{p}"),
                owner: name.clone(),
            });
        }
        body.push_str("}\n");
    }
    let nm = d.pick(3) + usize::from(nb == 0);
    for i in 0..nm {
        let m = param(&mut d, "kg", 10.0, 500.0);
        body.push_str(&format!("mass x{i} = {m};\n"));
        movable.push(End {
            text: format!("x{i}"),
            owner: format!("x{i}"),
        });
    }
    let mut roads = Vec::new();
    for r in 0..1 + d.pick(3) {
        if d.chance(50) {
            let x = d.value(-2.0, 2.0);
            let y = d.value(-1.0, 1.0);
            body.push_str(&format!("road y{r} at ({x}, {y});\n"));
        } else {
            body.push_str(&format!("road y{r};\n"));
        }
        roads.push(format!("y{r}"));
    }
    let mut fixed: Vec<End> = roads
        .iter()
        .map(|r| End {
            text: r.clone(),
            owner: r.clone(),
        })
        .collect();
    fixed.push(End {
        text: "ground".into(),
        owner: "ground".into(),
    });
    // A second end: another movable end on a different owner, a road, or the ground.
    let other = |d: &mut Draw, a: &End, movable: &[End], fixed: &[End]| -> End {
        let cands: Vec<&End> = movable
            .iter()
            .filter(|e| e.owner != a.owner)
            .chain(fixed.iter())
            .collect();
        cands[d.pick(cands.len())].clone()
    };
    // (name, passive, a tyre)
    let mut elements: Vec<(String, bool, bool)> = Vec::new();
    let mut n_nonlinear = 0;
    let count = 1 + d.pick(8);
    for e in 0..count + 1 {
        let name = format!("e{e}");
        let last = e == count;
        if last && (!nl || n_nonlinear > 0) {
            break;
        }
        let a = movable[d.pick(movable.len())].clone();
        // The kind: the linear ones (0 to 4), then the nonlinear ones (5 to 8); the
        // extra element of a nonlinear model that drew none is a nonlinear one.
        let kind = if last {
            if gravity {
                5 + d.pick(4)
            } else {
                6 + d.pick(3)
            }
        } else if nl {
            d.pick(9)
        } else {
            d.pick(5)
        };
        match kind {
            0 | 1 => {
                let damper = d.chance(40);
                let b = other(&mut d, &a, &movable, &fixed);
                let (kw, k) = if damper {
                    ("damper", param(&mut d, "N*s/m", 0.0, 3000.0))
                } else {
                    ("spring", param(&mut d, "N/m", 1000.0, 50000.0))
                };
                body.push_str(&format!("{kw} {name}: {} -- {} = {k};\n", a.text, b.text));
                elements.push((name, true, false));
            }
            2 | 5 => {
                let liftoff = kind == 5 && gravity;
                let r = &roads[d.pick(roads.len())];
                let k = param(&mut d, "N/m", 50000.0, 300000.0);
                let damping = if d.chance(if liftoff { 50 } else { 30 }) {
                    format!(", damping {}", param(&mut d, "N*s/m", 0.0, 500.0))
                } else {
                    String::new()
                };
                let lift = if liftoff { ", liftoff" } else { "" };
                body.push_str(&format!(
                    "tyre {name}: {} -- {r} = {k}{damping}{lift};\n",
                    a.text
                ));
                n_nonlinear += usize::from(liftoff);
                elements.push((name, true, true));
            }
            3 if !rolls.is_empty() => {
                let roll = rolls[d.pick(rolls.len())].clone();
                let k = param(&mut d, "N*m/rad", 1000.0, 20000.0);
                let lefts: Vec<&End> = movable.iter().collect();
                let l = lefts[d.pick(lefts.len())].clone();
                let rights: Vec<&End> = movable.iter().filter(|e| e.owner != l.owner).collect();
                if d.chance(50) && !rights.is_empty() {
                    let r = rights[d.pick(rights.len())].clone();
                    let w = param(&mut d, "m", 1.0, 2.0);
                    body.push_str(&format!(
                        "antiroll {name}: roll {roll}, {} -- {}, track {w} = {k};\n",
                        l.text, r.text
                    ));
                } else {
                    body.push_str(&format!("antiroll {name}: roll {roll} = {k};\n"));
                }
                elements.push((name, true, false));
            }
            6 => {
                let b = other(&mut d, &a, &movable, &fixed);
                let side = if d.chance(50) {
                    "compression"
                } else {
                    "extension"
                };
                let gap = param(&mut d, "m", 0.0, 0.05);
                let k = param(&mut d, "N/m", 50000.0, 300000.0);
                body.push_str(&format!(
                    "stop {name}: {} -- {}, {side} {gap} = {k};\n",
                    a.text, b.text
                ));
                n_nonlinear += 1;
                elements.push((name, true, false));
            }
            7 => {
                let b = other(&mut d, &a, &movable, &fixed);
                let c = param(&mut d, "N*s/m", 200.0, 2000.0);
                let r = param(&mut d, "N*s/m", 1000.0, 4000.0);
                body.push_str(&format!(
                    "damper {name}: {} -- {} = compression {c}, rebound {r};\n",
                    a.text, b.text
                ));
                n_nonlinear += 1;
                elements.push((name, true, false));
            }
            8 => {
                let b = other(&mut d, &a, &movable, &fixed);
                let t = table_text(&mut d);
                body.push_str(&format!("damper {name}: {} -- {} = {t};\n", a.text, b.text));
                n_nonlinear += 1;
                elements.push((name, true, false));
            }
            _ => {
                let b = other(&mut d, &a, &movable, &fixed);
                body.push_str(&format!("actuator {name}: {} -- {};\n", a.text, b.text));
                elements.push((name, false, false));
            }
        }
    }
    let n_out = if nl { 1 + d.pick(6) } else { d.pick(5) };
    for o in 0..n_out {
        let e = &movable[d.pick(movable.len())].text;
        let line = match d.pick(if gravity { 5 } else { 4 }) {
            0 => format!("disp({e})"),
            1 => format!("vel({e})"),
            2 => format!("accel({e})"),
            3 => {
                let passive: Vec<_> = elements.iter().filter(|x| x.1).collect();
                if passive.is_empty() {
                    format!("disp({e})")
                } else {
                    let (n, _, _) = passive[d.pick(passive.len())];
                    if d.chance(50) {
                        format!("force({n})")
                    } else {
                        format!("deflection({n})")
                    }
                }
            }
            _ => {
                let tyres: Vec<_> = elements.iter().filter(|x| x.2).collect();
                if tyres.is_empty() {
                    format!("accel({e})")
                } else {
                    format!("load({})", tyres[d.pick(tyres.len())].0)
                }
            }
        };
        body.push_str(&format!("output o{o} = {line};\n"));
    }
    if gravity {
        // Static loads need a unique equilibrium: hold every movable end when the drawn
        // springs leave a rigid-body mode (the language warns exactly then).
        let text = format!("param g: m/s^2 = 9.81;\n{params}{body}");
        let rigid =
            sprung_dsl::parse(&text, "random.sprung").map_or(true, |m| !m.warnings.is_empty());
        let mut holds = String::new();
        if rigid {
            for (i, end) in movable.iter().enumerate() {
                let k = d.value(1000.0, 50000.0);
                holds.push_str(&format!(
                    "param k_hold{i}: N/m = {k};\nspring hold{i}: {} -- ground = k_hold{i};\n",
                    end.text
                ));
            }
        }
        format!("{text}{holds}")
    } else {
        format!("{params}{body}")
    }
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

fn assert_symmetric(what: &str, m: &DMatrix<f64>, src: &str) {
    let tol = 1e-12 * max_abs(m).max(1.0);
    assert!(
        max_abs(&(m - m.transpose())) <= tol,
        "{what} not symmetric:\n{m}\n{src}"
    );
}

/// Smallest and largest eigenvalues of a symmetric matrix.
fn eig_range(m: &DMatrix<f64>) -> (f64, f64) {
    let e = m.clone().symmetric_eigen().eigenvalues;
    let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

fn check_model(src: &str) {
    let model = match sprung_dsl::parse(src, "random.sprung") {
        Ok(m) => m,
        Err(d) => panic!("a valid random model was refused:\n{}\n{src}", d.render()),
    };
    let values = model.values_with(&[]).expect("default values are valid");
    let d = sprung_derivation::derive(&model).unwrap_or_else(|e| panic!("{e}\n{src}"));
    let n = sprung_derivation::Numeric::new(&d, &values).unwrap_or_else(|e| panic!("{e}\n{src}"));
    let nq = model.coords.len();
    assert_eq!(n.m.shape(), (nq, nq));
    assert_symmetric("M", &n.m, src);
    assert_symmetric("K", &n.k, src);
    assert_symmetric("C", &n.c, src);
    assert!(
        n.m.clone().cholesky().is_some(),
        "M not positive definite:\n{}\n{src}",
        n.m
    );
    let (klo, khi) = eig_range(&n.k);
    let (clo, chi) = eig_range(&n.c);
    assert!(
        klo >= -1e-9 * khi.abs().max(1.0),
        "K not semidefinite ({klo}):\n{src}"
    );
    assert!(
        clo >= -1e-9 * chi.abs().max(1.0),
        "C not semidefinite ({clo}):\n{src}"
    );
    // Rigid-body warning exactly when K is singular (positive stiffnesses, so K is
    // singular exactly when a combination of coordinates stretches no spring).
    let singular = klo <= 1e-9 * khi.abs().max(1.0);
    assert_eq!(
        !model.warnings.is_empty(),
        singular,
        "rigid-body warning {:?} but K eigenvalues in [{klo}, {khi}]:\n{src}",
        model
            .warnings
            .iter()
            .map(|w| &w.message)
            .collect::<Vec<_>>()
    );
    // The state space against the second-order form.
    assert_eq!(n.a.shape(), (2 * nq, 2 * nq));
    for i in 0..nq {
        for j in 0..2 * nq {
            let want = if j == nq + i { 1.0 } else { 0.0 };
            assert_eq!(n.a[(i, j)], want, "A upper block at ({i}, {j})\n{src}");
        }
    }
    let lower = n.a.rows(nq, nq).into_owned();
    let mut kc = DMatrix::<f64>::zeros(nq, 2 * nq);
    kc.view_mut((0, 0), (nq, nq)).copy_from(&(-&n.k));
    kc.view_mut((0, nq), (nq, nq)).copy_from(&(-&n.c));
    let tol = 1e-8 * max_abs(&kc).max(1.0);
    assert!(
        max_abs(&(&n.m * &lower - &kc)) <= tol,
        "M A_lower != [-K, -C]\n{src}"
    );
    let nr = model.roads.len();
    let nv = d.vel_inputs.len();
    let na = model.actuators().len();
    assert_eq!(n.b.shape(), (2 * nq, nr + nv + na), "{src}");
    assert!(
        max_abs(&n.b.rows(0, nq).into_owned()) == 0.0,
        "B upper block\n{src}"
    );
    let mut rhs = DMatrix::<f64>::zeros(nq, nr + nv + na);
    rhs.view_mut((0, 0), (nq, nr)).copy_from(&n.f);
    for (x, &j) in d.vel_inputs.iter().enumerate() {
        rhs.view_mut((0, nr + x), (nq, 1)).copy_from(&n.g.column(j));
    }
    rhs.view_mut((0, nr + nv), (nq, na)).copy_from(&n.e);
    let bl = n.b.rows(nq, nq).into_owned();
    let tol = 1e-8 * max_abs(&rhs).max(1.0);
    assert!(
        max_abs(&(&n.m * &bl - &rhs)) <= tol,
        "M B_lower != [F, G_v, E]\n{src}"
    );
    for x in
        n.a.iter()
            .chain(n.b.iter())
            .chain(n.cy.iter())
            .chain(n.dy.iter())
    {
        assert!(x.is_finite(), "non-finite state-space entry\n{src}");
    }
    assert_eq!(n.cy.nrows(), model.outputs.len(), "{src}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_models_derive_consistently(v in prop::collection::vec(any::<u32>(), 48..200)) {
        let src = model_text(&v);
        check_model(&src);
    }

    /// The nonlinear generator's models hold the same invariants (`K` and `C` hold the
    /// laws' linearisations, so they stay symmetric semidefinite, and the rigid-body
    /// warning still means a singular `K`).
    #[test]
    fn random_nonlinear_models_derive_consistently(v in prop::collection::vec(any::<u32>(), 48..200)) {
        let src = nonlinear_model_text(&v);
        check_model(&src);
    }
}

/// The generator's choices cover every kind of statement (so the property above is
/// not vacuously about quarter cars).
#[test]
fn generator_covers_every_statement() {
    let mut seen = std::collections::BTreeSet::new();
    let mut state = 0x9e37_79b9_u32;
    for _ in 0..400 {
        let v: Vec<u32> = (0..200)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state
            })
            .collect();
        let src = model_text(&v);
        for kw in [
            "body", "heave", "roll", "pitch", "point", "mass", "road", "spring", "damper", "tyre",
            "antiroll", "actuator", "output", "track", "damping", " at (", "cg at",
        ] {
            if src.contains(kw) {
                seen.insert(kw);
            }
        }
    }
    assert_eq!(seen.len(), 17, "{seen:?}");
}

/// The nonlinear generator's choices cover every law and every variant of it (so the
/// properties over its models are not vacuously about one law).
#[test]
fn nonlinear_generator_covers_every_law() {
    let mut seen = std::collections::BTreeSet::new();
    let mut state = 0x2545_f491_u32;
    let keys = [
        ", liftoff",
        "damping",
        "stop",
        ", compression",
        ", extension",
        "= compression",
        "rebound",
        "table [",
        "table [(0.000, 0.000)",
        "table [(-",
        "load(",
        "force(",
        "deflection(",
        "gravity",
        "hold",
        "cg at",
        "pitch",
        "roll",
        "actuator",
    ];
    for _ in 0..300 {
        let v: Vec<u32> = (0..200)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state
            })
            .collect();
        let src = nonlinear_model_text(&v);
        let model = sprung_dsl::parse(&src, "random.sprung")
            .unwrap_or_else(|d| panic!("{}\n{src}", d.render()));
        assert!(model.elements.iter().any(|e| e.law.is_some()), "{src}");
        for kw in keys {
            if src.contains(kw) {
                seen.insert(kw);
            }
        }
        // A table with a flat segment: two equal forces in a row.
        if let Some(t) = src.find("table [") {
            let line = &src[t..src[t..].find(';').map_or(src.len(), |e| t + e)];
            let forces: Vec<&str> = line
                .split("), (")
                .filter_map(|p| p.split(", ").nth(1))
                .map(|f| f.trim_end_matches(")]"))
                .collect();
            if forces.windows(2).any(|w| w[0] == w[1]) {
                seen.insert("a flat table segment");
            }
        }
    }
    assert_eq!(seen.len(), keys.len() + 1, "{seen:?}");
}
