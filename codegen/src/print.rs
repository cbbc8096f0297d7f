//! Printers for `sprung derive`: aligned text for people, JSON (the contract of
//! docs/json.md), LaTeX and Markdown.

use serde_json::{json, Map, Value};
use sprung_dsl::{Model, ParamKind, Rational};

use crate::expr::Expr;
use crate::lagrange::{Derivation, NlLaw, SymMatrix, SymStateSpace};
use crate::numeric::Numeric;

/// A named matrix ready to print: row names, column names, cells.
pub struct Table {
    /// Its name (`M`, `K`, ...).
    pub name: &'static str,
    /// What it is.
    pub title: &'static str,
    /// Row labels.
    pub rows: Vec<String>,
    /// Column labels.
    pub cols: Vec<String>,
    /// Cells, row-major.
    pub cells: Vec<Vec<Cell>>,
}

/// One matrix entry, symbolic or numeric.
#[derive(Clone, Debug)]
pub enum Cell {
    /// Exact expression text (plain) and LaTeX.
    Sym(String, String),
    /// A number.
    Num(f64),
}

impl Cell {
    fn text(&self) -> String {
        match self {
            Cell::Sym(s, _) => s.clone(),
            Cell::Num(x) => fmt_num(*x),
        }
    }
    fn latex(&self) -> String {
        match self {
            Cell::Sym(_, l) => l.clone(),
            Cell::Num(x) => fmt_num(*x),
        }
    }
    fn json(&self) -> Value {
        match self {
            Cell::Sym(s, _) => Value::String(s.clone()),
            Cell::Num(x) => json!(x),
        }
    }
}

/// A number for people: integers as integers, others with up to 6 significant digits.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let a = x.abs();
    if x.fract() == 0.0 && a < 1e12 {
        return format!("{x:.0}");
    }
    if (1e-3..1e7).contains(&a) {
        let digits = (5 - a.log10().floor() as i32).clamp(0, 9) as usize;
        let s = format!("{x:.digits$}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return s.to_string();
    }
    format!("{x:.5e}")
}

fn sym_table(
    name: &'static str,
    title: &'static str,
    m: &SymMatrix,
    rows: &[String],
    cols: &[String],
    names: &[&str],
) -> Table {
    Table {
        name,
        title,
        rows: rows.to_vec(),
        cols: cols.to_vec(),
        cells: (0..m.rows)
            .map(|i| {
                (0..m.cols)
                    .map(|j| {
                        let e = m.get(i, j);
                        Cell::Sym(e.display(names).to_string(), e.latex(names).to_string())
                    })
                    .collect()
            })
            .collect(),
    }
}

fn num_table(
    name: &'static str,
    title: &'static str,
    m: &nalgebra::DMatrix<f64>,
    rows: &[String],
    cols: &[String],
) -> Table {
    Table {
        name,
        title,
        rows: rows.to_vec(),
        cols: cols.to_vec(),
        cells: (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| Cell::Num(m[(i, j)] + 0.0)).collect())
            .collect(),
    }
}

/// A numeric table whose entries are exact expressions: each evaluated exactly at the
/// parameter values and rounded once (`-5`, not `-4.999999999999999`; never `-0`), the
/// floating-point value kept where the exact arithmetic would overflow.
fn exact_table(
    name: &'static str,
    title: &'static str,
    sym: &SymMatrix,
    m: &nalgebra::DMatrix<f64>,
    values: &[Option<Rational>],
    rows: &[String],
    cols: &[String],
) -> Table {
    let mut t = num_table(name, title, m, rows, cols);
    for (i, row) in t.cells.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            if let Some(x) = exact_value(sym.get(i, j), values) {
                *cell = Cell::Num(x + 0.0);
            }
        }
    }
    t
}

/// Parameter values as exact rationals: each `f64`'s shortest round-trip decimal, which is
/// the literal of the file or of `--set` (`None` where that decimal has no small rational).
fn exact_values(values: &[f64]) -> Vec<Option<Rational>> {
    values
        .iter()
        .map(|v| {
            if !v.is_finite() {
                return None;
            }
            let text = format!("{:?}", v.abs());
            let r = Rational::parse_decimal(&text)?;
            if *v < 0.0 {
                r.checked_neg()
            } else {
                Some(r)
            }
        })
        .collect()
}

/// The exact value of an expression at exact parameter values, rounded once.
pub(crate) fn exact_value(e: &Expr, values: &[Option<Rational>]) -> Option<f64> {
    let mut sum = Rational::ZERO;
    for (mono, c) in e.terms() {
        let mut term = *c;
        for &(i, k) in mono {
            let v = (*values.get(i as usize)?)?;
            term = term.checked_mul(v.checked_pow(i32::from(k))?)?;
        }
        sum = sum.checked_add(term)?;
    }
    Some(sum.to_f64())
}

/// The matrices of `derive`, symbolic or numeric. A and B (and the output matrices) are
/// symbolic only when `ss` is given (a diagonal mass matrix); numeric always.
pub fn tables(d: &Derivation, ss: Option<&SymStateSpace>, num: Option<&Numeric>) -> Vec<Table> {
    let names = d.names();
    let q = &d.coords;
    let u = &d.roads;
    let states = d.states();
    let inputs = d.inputs();
    let mut t = Vec::new();
    let has_g = !d.g.data.iter().all(|e| e.is_zero());
    match num {
        Some(n) => {
            let v = exact_values(&n.values);
            t.push(exact_table("M", "mass matrix", &d.m, &n.m, &v, q, q));
            t.push(exact_table("C", "damping matrix", &d.c, &n.c, &v, q, q));
            t.push(exact_table("K", "stiffness matrix", &d.k, &n.k, &v, q, q));
            t.push(exact_table(
                "F",
                "road displacement input matrix",
                &d.f,
                &n.f,
                &v,
                q,
                u,
            ));
            t.push(exact_table(
                "G",
                "road velocity input matrix",
                &d.g,
                &n.g,
                &v,
                q,
                u,
            ));
            if !d.actuators.is_empty() {
                t.push(exact_table(
                    "E",
                    "actuator force input matrix",
                    &d.e,
                    &n.e,
                    &v,
                    q,
                    &d.actuators,
                ));
            }
            // A, B and the output rows are exact where the mass matrix is diagonal.
            let exact_ss = d.symbolic_state_space().ok().flatten();
            let pick =
                |name, title, sym: Option<&SymMatrix>, m, rows: &[String], cols: &[String]| {
                    match sym {
                        Some(sym) => exact_table(name, title, sym, m, &v, rows, cols),
                        None => num_table(name, title, m, rows, cols),
                    }
                };
            let e = exact_ss.as_ref();
            t.push(pick(
                "A",
                "state matrix",
                e.map(|s| &s.a),
                &n.a,
                &states,
                &states,
            ));
            t.push(pick(
                "B",
                "input matrix",
                e.map(|s| &s.b),
                &n.b,
                &states,
                &inputs,
            ));
            if !d.outputs.is_empty() {
                t.push(pick(
                    "Cy",
                    "output matrix",
                    e.map(|s| &s.cy),
                    &n.cy,
                    &d.outputs,
                    &states,
                ));
                t.push(pick(
                    "Dy",
                    "feed-through matrix",
                    e.map(|s| &s.dy),
                    &n.dy,
                    &d.outputs,
                    &inputs,
                ));
            }
        }
        None => {
            t.push(sym_table("M", "mass matrix", &d.m, q, q, &names));
            t.push(sym_table("C", "damping matrix", &d.c, q, q, &names));
            t.push(sym_table("K", "stiffness matrix", &d.k, q, q, &names));
            t.push(sym_table(
                "F",
                "road displacement input matrix",
                &d.f,
                q,
                u,
                &names,
            ));
            t.push(sym_table(
                "G",
                "road velocity input matrix",
                &d.g,
                q,
                u,
                &names,
            ));
            if !d.actuators.is_empty() {
                t.push(sym_table(
                    "E",
                    "actuator force input matrix",
                    &d.e,
                    q,
                    &d.actuators,
                    &names,
                ));
            }
            if let Some(ss) = ss {
                t.push(sym_table(
                    "A",
                    "state matrix",
                    &ss.a,
                    &states,
                    &states,
                    &names,
                ));
                t.push(sym_table(
                    "B",
                    "input matrix",
                    &ss.b,
                    &states,
                    &inputs,
                    &names,
                ));
                if !d.outputs.is_empty() {
                    t.push(sym_table(
                        "Cy",
                        "output matrix",
                        &ss.cy,
                        &d.outputs,
                        &states,
                        &names,
                    ));
                    t.push(sym_table(
                        "Dy",
                        "feed-through matrix",
                        &ss.dy,
                        &d.outputs,
                        &inputs,
                        &names,
                    ));
                }
            }
        }
    }
    if !has_g {
        // Keep G in JSON (contract) but it is all zeros; text formats skip it.
        if let Some(g) = t.iter_mut().find(|x| x.name == "G") {
            g.title = "road velocity input matrix (all zero: no damper touches a road)";
        }
    }
    t
}

/// The first sentence of a doc comment's first paragraph, its lines joined: up to a `.`
/// followed by a space and a capital letter (so `eq. 3.32` does not end it), or the whole
/// paragraph.
fn first_sentence(doc: &str) -> String {
    let para: Vec<&str> = doc
        .trim()
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let text = para.join(" ");
    let b = text.as_bytes();
    for i in 0..b.len() {
        if b[i] == b'.'
            && b.get(i + 1) == Some(&b' ')
            && b.get(i + 2).is_some_and(u8::is_ascii_uppercase)
        {
            return text[..=i].to_string();
        }
    }
    text
}

fn header(d: &Derivation, model: &Model, num: Option<&Numeric>) -> Vec<String> {
    let mut lines = vec![format!("model {} ({})", d.name, model.file)];
    let summary = first_sentence(&model.doc);
    if !summary.is_empty() {
        lines.push(summary);
    }
    let coords: Vec<String> = model
        .coords
        .iter()
        .map(|c| format!("{} [{}]", c.name, c.unit()))
        .collect();
    lines.push(format!("coordinates q = [{}]", coords.join(", ")));
    lines.push(format!("road inputs u = [{}]", d.roads.join(", ")));
    if !d.actuators.is_empty() {
        lines.push(format!("actuator forces f = [{}]", d.actuators.join(", ")));
    }
    lines.push(format!("state-space inputs = [{}]", d.inputs().join(", ")));
    lines.push("equations of motion: M q'' + C q' + K q = F u + G u' + E f".to_string());
    if let Some(n) = num {
        let ps: Vec<String> = model
            .params
            .iter()
            .zip(&n.values)
            .map(|(p, v)| {
                let derived = if matches!(p.kind, ParamKind::Derived { .. }) {
                    " (derived)"
                } else {
                    ""
                };
                format!("{} = {} {}{derived}", p.name, fmt_num(*v), p.unit)
            })
            .collect();
        lines.push(format!("parameters: {}", ps.join(", ")));
    }
    lines
}

/// One nonlinear element, described for people: its compression (and rate) over the
/// coordinates and roads, its law, and the linearisation that `K` and `C` hold.
#[derive(Clone, Debug, PartialEq)]
pub struct NlText {
    /// Its name.
    pub name: String,
    /// `lift-off tyre`, `bump stop`, `rebound stop`, `asymmetric damper`, `table damper`.
    pub kind: String,
    /// `c = ...` or `c' = ...`.
    pub compression: String,
    /// The force law, `F = ...`.
    pub force: String,
    /// What the linear part holds.
    pub linearised: String,
    /// The static load `F0`, N, at these values (lift-off tyres with `--numeric`).
    pub static_load: Option<f64>,
}

/// The nonlinear elements of a derivation, described (empty for a linear model).
pub fn nonlinear(d: &Derivation, num: Option<&Numeric>) -> Vec<NlText> {
    let names = d.names();
    let mut out = Vec::new();
    for (x, e) in d.nl.iter().enumerate() {
        // c = -(J q + J_u u), printed as one linear form.
        let mut terms = Vec::new();
        let vars = d.coords.iter().zip(&e.q).chain(d.roads.iter().zip(&e.u));
        for (v, c) in vars {
            if c.is_zero() {
                continue;
            }
            let neg = match c.neg() {
                Ok(n) => n,
                Err(_) => continue,
            };
            let text = neg.display(&names).to_string();
            terms.push(match neg.as_constant() {
                Some(r) if r == Rational::ONE => format!("+ {v}"),
                Some(r) if r == Rational::int(-1) => format!("- {v}"),
                _ if !text.contains(' ') => match text.strip_prefix('-') {
                    Some(t) => format!("- {t}*{v}"),
                    None => format!("+ {text}*{v}"),
                },
                _ => format!("+ ({text})*{v}"),
            });
        }
        let mut lin = terms.join(" ");
        if let Some(rest) = lin.strip_prefix("+ ") {
            lin = rest.to_string();
        } else if let Some(rest) = lin.strip_prefix("- ") {
            lin = format!("-{rest}");
        }
        // A factor: bare when it is one word, else in parentheses.
        let show = |x: &Expr| {
            let t = x.display(&names).to_string();
            if t.contains(' ') {
                format!("({t})")
            } else {
                t
            }
        };
        let (kind, rate, force, linearised) = match &e.law {
            NlLaw::LiftOff { k, d: damp, .. } => {
                let p = if damp.is_zero() {
                    format!("F0 + {}*c", show(k))
                } else {
                    format!("F0 + {}*c + {}*c'", show(k), show(damp))
                };
                (
                    "lift-off tyre",
                    false,
                    format!("max(0, {p}) - F0, F0 = static load from K q0 = g * gravity"),
                    "in contact: the tyre's stiffness and damping".to_string(),
                )
            }
            NlLaw::Stop {
                compression,
                gap,
                k,
            } => (
                if *compression {
                    "bump stop"
                } else {
                    "rebound stop"
                },
                false,
                if *compression {
                    format!("{}*max(0, c - {})", show(k), show(gap))
                } else {
                    format!("-{}*max(0, -c - {})", show(k), show(gap))
                },
                "open (no force)".to_string(),
            ),
            NlLaw::Asymmetric {
                compression: comp,
                rebound: reb,
            } => (
                "asymmetric damper",
                true,
                format!("{}*c' for c' > 0, {}*c' for c' <= 0", show(comp), show(reb)),
                format!("the mean coefficient ({} + {})/2", show(comp), show(reb)),
            ),
            NlLaw::Table { points, slope } => {
                // The points are exact numbers, shown as rationals.
                let r = |e: &Expr| {
                    e.as_constant()
                        .map_or_else(|| e.display(&names).to_string(), |r| r.to_string())
                };
                let slope = r(slope);
                let pts: Vec<String> = points
                    .iter()
                    .map(|(v, f)| format!("({}, {})", r(v), r(f)))
                    .collect();
                (
                    "table damper",
                    true,
                    format!(
                        "through (c' m/s, F N) = {}, extended linearly",
                        pts.join(", ")
                    ),
                    format!("the slope at the origin, {slope} N s/m"),
                )
            }
        };
        let compression = if rate {
            format!("c' = d/dt ({lin})")
        } else {
            format!("c = {lin}")
        };
        let static_load = num.and_then(|n| match n.nl.get(x).map(|e| &e.law) {
            Some(crate::numeric::Law::LiftOff { ft0, .. }) => Some(*ft0),
            _ => None,
        });
        out.push(NlText {
            name: e.name.clone(),
            kind: kind.to_string(),
            compression,
            force: format!("F = {force}"),
            linearised,
            static_load,
        });
    }
    out
}

fn nonlinear_lines(d: &Derivation, num: Option<&Numeric>) -> Vec<String> {
    let nl = nonlinear(d, num);
    if nl.is_empty() {
        return Vec::new();
    }
    let mut lines = vec![
        "nonlinear elements: a force F along the compression c (positive closing the ends), applied as J^T (F - F_lin); M, C, K, A and B are the linearisation at static equilibrium:".to_string(),
    ];
    for e in nl {
        lines.push(format!(
            "  {} ({}): {}; {}",
            e.name, e.kind, e.compression, e.force
        ));
        lines.push(format!("      linearised: {}", e.linearised));
        if let Some(f0) = e.static_load {
            lines.push(format!("      F0 = {} N", fmt_num(f0)));
        }
    }
    lines
}

/// Aligned text for people.
pub fn text(
    d: &Derivation,
    model: &Model,
    ss: Option<&SymStateSpace>,
    num: Option<&Numeric>,
) -> String {
    let mut out = header(d, model, num).join("\n");
    out.push('\n');
    let nl = nonlinear_lines(d, num);
    if !nl.is_empty() {
        out.push('\n');
        out.push_str(&nl.join("\n"));
        out.push('\n');
    }
    if num.is_none() {
        let names = d.names();
        out.push_str(&format!("\nT = {}\n", d.t.display(&names)));
        out.push_str(&format!("V = {}\n", d.v.display(&names)));
        out.push_str(&format!("D = {}\n", d.d.display(&names)));
        if ss.is_none() {
            out.push_str(
                "\nA, B: the mass matrix is not diagonal; use --numeric for the state space.\n",
            );
        }
    }
    for t in tables(d, ss, num) {
        if t.name == "G" && t.title.contains("all zero") {
            out.push_str("\nG = 0 (road velocity input matrix: no damper touches a road)\n");
            continue;
        }
        out.push_str(&format!("\n{} ({}) =\n", t.name, t.title));
        out.push_str(&grid(&t));
    }
    out
}

fn grid(t: &Table) -> String {
    let cells: Vec<Vec<String>> = t
        .cells
        .iter()
        .map(|r| r.iter().map(Cell::text).collect())
        .collect();
    let rw = t.rows.iter().map(|r| r.chars().count()).max().unwrap_or(0);
    let widths: Vec<usize> = (0..t.cols.len())
        .map(|j| {
            cells
                .iter()
                .map(|r| r[j].chars().count())
                .chain(std::iter::once(t.cols[j].chars().count()))
                .max()
                .unwrap_or(1)
        })
        .collect();
    // Padding by hand: `format!("{:>w$}")` panics for widths above u16::MAX, which a
    // long expression (thousands of terms) reaches.
    let pad = |text: &str, w: usize, right: bool| {
        let fill = " ".repeat(w.saturating_sub(text.chars().count()));
        if right {
            format!("{fill}{text}")
        } else {
            format!("{text}{fill}")
        }
    };
    let mut s = format!("  {}  ", pad("", rw, false));
    for (j, c) in t.cols.iter().enumerate() {
        s.push_str(&format!("  {}", pad(c, widths[j], true)));
    }
    s = s.trim_end().to_string();
    s.push('\n');
    for (i, r) in cells.iter().enumerate() {
        let mut line = format!("  {}  ", pad(&t.rows[i], rw, false));
        for (j, c) in r.iter().enumerate() {
            line.push_str(&format!("  {}", pad(c, widths[j], true)));
        }
        s.push_str(line.trim_end());
        s.push('\n');
    }
    s
}

/// JSON per docs/json.md (contract): `model`, `coordinates`, `inputs`, `parameters`, then the matrices
/// as arrays of rows (strings of exact expressions without `--numeric`).
pub fn json(
    d: &Derivation,
    model: &Model,
    ss: Option<&SymStateSpace>,
    num: Option<&Numeric>,
) -> Value {
    let mut o = Map::new();
    o.insert("model".into(), json!(d.name));
    o.insert("coordinates".into(), json!(d.coords));
    o.insert("inputs".into(), json!(d.roads));
    o.insert("state_inputs".into(), json!(d.inputs()));
    o.insert("states".into(), json!(d.states()));
    o.insert("outputs".into(), json!(d.outputs));
    let values = match num {
        Some(n) => n.values.clone(),
        None => model.defaults(),
    };
    let mut p = Map::new();
    for (par, v) in model.params.iter().zip(&values) {
        p.insert(par.name.clone(), json!(v));
    }
    o.insert("parameters".into(), Value::Object(p));
    let units: Map<String, Value> = model
        .params
        .iter()
        .map(|p| (p.name.clone(), json!(p.unit)))
        .collect();
    o.insert("units".into(), Value::Object(units));
    if num.is_none() {
        let names = d.names();
        o.insert("T".into(), json!(d.t.display(&names)));
        o.insert("V".into(), json!(d.v.display(&names)));
        o.insert("D".into(), json!(d.d.display(&names)));
    }
    let nl = nonlinear(d, num);
    if !nl.is_empty() {
        let items: Vec<Value> = nl
            .iter()
            .map(|e| {
                let mut m = Map::new();
                m.insert("name".into(), json!(e.name));
                m.insert("kind".into(), json!(e.kind));
                m.insert("compression".into(), json!(e.compression));
                m.insert("force".into(), json!(e.force));
                m.insert("linearised".into(), json!(e.linearised));
                if let Some(f0) = e.static_load {
                    m.insert("static_load".into(), json!(f0));
                }
                Value::Object(m)
            })
            .collect();
        o.insert("nonlinear".into(), Value::Array(items));
    }
    for t in tables(d, ss, num) {
        let rows: Vec<Value> = t
            .cells
            .iter()
            .map(|r| Value::Array(r.iter().map(Cell::json).collect()))
            .collect();
        o.insert(t.name.to_string(), Value::Array(rows));
    }
    Value::Object(o)
}

/// LaTeX: one `bmatrix` per matrix.
pub fn latex(
    d: &Derivation,
    model: &Model,
    ss: Option<&SymStateSpace>,
    num: Option<&Numeric>,
) -> String {
    let mut out = format!("% sprung derive {} ({})\n", d.name, model.file);
    let q: Vec<String> = d
        .coords
        .iter()
        .map(|c| crate::expr::latex_name(c))
        .collect();
    out.push_str(&format!("% q = [{}]\n", q.join(", ")));
    if num.is_none() {
        // The energies whose Lagrange equations are the matrices below.
        let names = d.names();
        out.push_str(&format!(
            "\\[\n\\begin{{aligned}}\n  T &= {} \\\\\n  V &= {} \\\\\n  D &= {}\n\\end{{aligned}}\n\\]\n",
            d.t.latex(&names),
            d.v.latex(&names),
            d.d.latex(&names)
        ));
    }
    for l in nonlinear_lines(d, num) {
        out.push_str(&format!("% {l}\n"));
    }
    if num.is_none() {
        for row in &d.nl {
            if let Some(eq) = law_latex(d, row) {
                out.push_str(&eq);
            }
        }
    }
    for t in tables(d, ss, num) {
        let name = match t.name {
            "Cy" => "C_y".to_string(),
            "Dy" => "D_y".to_string(),
            n => n.to_string(),
        };
        out.push_str(&format!("\\[\n\\mathbf{{{name}}} = \\begin{{bmatrix}}\n"));
        let rows: Vec<String> = t
            .cells
            .iter()
            .map(|r| {
                format!(
                    "  {}",
                    r.iter().map(Cell::latex).collect::<Vec<_>>().join(" & ")
                )
            })
            .collect();
        out.push_str(&rows.join(" \\\\\n"));
        out.push_str("\n\\end{bmatrix}\n\\]\n");
    }
    out
}

/// A nonlinear element's law as LaTeX equations, from the law's own data
/// (`sprung_laws::Law`: its base piece, switching functions and slope jumps): its
/// compression `c = -(J q + J_u u)` and `F = base + sum_k jump_k max(0, g_k)`, the hinge
/// form every consumer reads, with the coefficients exact and a tyre's static load
/// written `F_0`. `None` when the exact arithmetic overflows (the `%` lines still say it).
fn law_latex(d: &Derivation, row: &crate::lagrange::NlRow) -> Option<String> {
    let mut names = d.names();
    names.push("F0");
    let f0 = Expr::param(names.len() - 1).ok()?;
    let law: sprung_laws::Law<Expr> = row.law.with_load(f0);
    let sub = crate::expr::latex_name(&row.name);
    let sub = match sub.split_once("_{") {
        Some(_) => format!("\\mathrm{{{}}}", row.name.replace('_', "\\_")),
        None if row.name.chars().count() > 1 => format!("\\mathrm{{{}}}", row.name),
        None => sub,
    };
    // `sum_i coef_i * var_i` with exact coefficients.
    let sum = |terms: Vec<(Expr, String)>| -> String {
        let mut parts: Vec<String> = Vec::new();
        for (c, v) in terms {
            if c.is_zero() {
                continue;
            }
            parts.push(if v.is_empty() {
                c.latex(&names).to_string()
            } else {
                crate::expr::latex_term(&c, &names, &v)
            });
        }
        if parts.is_empty() {
            "0".to_string()
        } else {
            parts.join(" + ").replace("+ -", "- ")
        }
    };
    let affine = |a: &sprung_laws::Affine<Expr>| {
        sum(vec![
            (a.a.clone(), String::new()),
            (a.b.clone(), format!("c_{{{sub}}}")),
            (a.d.clone(), format!("\\dot{{c}}_{{{sub}}}")),
        ])
    };
    let mut stretch = Vec::new();
    for (j, q) in row.q.iter().enumerate() {
        stretch.push((q.neg().ok()?, crate::expr::latex_name(&d.coords[j])));
    }
    for (j, u) in row.u.iter().enumerate() {
        stretch.push((u.neg().ok()?, crate::expr::latex_name(&d.roads[j])));
    }
    let mut f = affine(&law.base()?);
    for k in 0..law.switch_count() {
        let jump = law.jump(k)?;
        if jump.is_zero() {
            continue;
        }
        let g = affine(&law.switch(k)?);
        let hinge = format!("\\max\\left(0,\\ {g}\\right)");
        let term = crate::expr::latex_term(&jump, &names, &hinge);
        f = if f == "0" {
            term
        } else {
            format!("{f} + {term}").replace("+ -", "- ")
        };
    }
    Some(format!(
        "\\[\n\\begin{{aligned}}\n  c_{{{sub}}} &= {} \\\\\n  F_{{{sub}}} &= {f}\n\\end{{aligned}}\n\\]\n",
        sum(stretch)
    ))
}

/// Markdown: one table per matrix, entries in code spans.
pub fn markdown(
    d: &Derivation,
    model: &Model,
    ss: Option<&SymStateSpace>,
    num: Option<&Numeric>,
) -> String {
    let mut out = format!("# `{}`\n\n", d.name);
    for l in header(d, model, num) {
        out.push_str(&format!("- {l}\n"));
    }
    let nl = nonlinear(d, num);
    if !nl.is_empty() {
        out.push_str("\n## Nonlinear elements\n\nA force `F` along the compression `c`, applied as `J^T (F - F_lin)`; the matrices are the linearisation at static equilibrium.\n\n| element | kind | compression | force | linearised |\n|---|---|---|---|---|\n");
        for e in nl {
            out.push_str(&format!(
                "| `{}` | {} | `{}` | `{}` | {} |\n",
                e.name, e.kind, e.compression, e.force, e.linearised
            ));
        }
    }
    for t in tables(d, ss, num) {
        out.push_str(&format!("\n## {}: {}\n\n| |", t.name, t.title));
        for c in &t.cols {
            out.push_str(&format!(" `{c}` |"));
        }
        out.push_str("\n|---|");
        out.push_str(&"---|".repeat(t.cols.len()));
        out.push('\n');
        for (i, r) in t.cells.iter().enumerate() {
            out.push_str(&format!("| `{}` |", t.rows[i]));
            for c in r {
                let s = c.text();
                if s == "0" {
                    out.push_str(" 0 |");
                } else {
                    out.push_str(&format!(" `{s}` |"));
                }
            }
            out.push('\n');
        }
    }
    out
}
