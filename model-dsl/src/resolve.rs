//! Resolution and validation: from the syntax tree to the typed [`Model`].
//!
//! Every check that spans several statements lives here: unknown and duplicate names,
//! units that do not fit, degrees of freedom without inertia, elements joining a thing to
//! itself, parameters defined in a cycle, coordinates with no spring path to the road.
//! The resolver never stops at the first problem; it records each and goes on with a
//! placeholder, so one run reports them all.

use std::collections::HashMap;

use crate::ast::{self, Attach, BinOp, BodyItem, DofKind, Path, Stmt};
use crate::diag::{Diagnostic, Loc};
use crate::model::*;
use crate::units::Dim;
use sprung_exact::fmt::num;
use sprung_exact::modp::{self, Fp};
use sprung_exact::Rational;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Sym {
    Param(usize),
    Coord(usize),
    Body(usize),
    Road(usize),
    Element(usize),
    Output(usize),
}

impl Sym {
    fn what(self) -> &'static str {
        match self {
            Sym::Param(_) => "a parameter",
            Sym::Coord(_) => "a coordinate",
            Sym::Body(_) => "a body",
            Sym::Road(_) => "a road input",
            Sym::Element(_) => "an element",
            Sym::Output(_) => "an output",
        }
    }
}

/// The result of resolving an expression in a linear context.
#[derive(Clone, Debug)]
struct LinR {
    terms: Vec<(Var, PExpr)>,
    konst: Option<PExpr>,
    /// Dimension, when known (`ground` and `0` fit any).
    dim: Option<Dim>,
}

impl LinR {
    fn konst(e: PExpr, dim: Dim) -> LinR {
        LinR {
            terms: Vec::new(),
            konst: Some(e),
            dim: Some(dim),
        }
    }
    fn is_const(&self) -> bool {
        self.terms.is_empty()
    }
}

struct Resolver<'a> {
    file: &'a str,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
    syms: HashMap<String, (Sym, Loc)>,
    m: Model,
    /// What needs `gravity = g;` (lift-off tyres, `load(..)` outputs): where, and why.
    needs_gravity: Vec<(Loc, String)>,
}

use crate::parse::{join_words, OUTPUT_FUNCTIONS, RESERVED};

/// Resolves parsed statements into a model, or returns every problem found.
pub fn resolve(
    items: Vec<ast::Item>,
    file: &str,
    source: &str,
) -> (Option<Model>, Vec<Diagnostic>) {
    let stem = std::path::Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".to_string());
    let mut r = Resolver {
        file,
        errors: Vec::new(),
        warnings: Vec::new(),
        // Every statement and body line declares at most one name.
        syms: HashMap::with_capacity(
            items.len()
                + items
                    .iter()
                    .map(|it| match &it.stmt {
                        Stmt::Body { lines, .. } => lines.len(),
                        _ => 0,
                    })
                    .sum::<usize>(),
        ),
        m: Model {
            name: stem,
            name_loc: None,
            doc: String::new(),
            file: file.to_string(),
            source: source.to_string(),
            params: Vec::new(),
            derived_order: Vec::new(),
            coords: Vec::new(),
            bodies: Vec::new(),
            masses: Vec::new(),
            roads: Vec::new(),
            elements: Vec::new(),
            outputs: Vec::new(),
            sample_time: 1e-3,
            gravity: None,
            warnings: Vec::new(),
        },
        needs_gravity: Vec::new(),
    };
    r.reserve(&items);
    r.run(items);
    let mut diags = r.errors;
    diags.extend(r.warnings.iter().cloned());
    if diags
        .iter()
        .any(|d| d.severity == crate::diag::Severity::Error)
    {
        (None, diags)
    } else {
        r.m.warnings = r.warnings;
        (Some(r.m), diags)
    }
}

impl Resolver<'_> {
    fn err(&mut self, loc: Loc, msg: impl Into<String>) {
        self.errors.push(Diagnostic::error(loc, msg));
    }

    fn declare(&mut self, name: &ast::Name, sym: Sym) -> bool {
        if RESERVED.contains(&name.text.as_str()) {
            self.err(
                name.loc,
                format!(
                    "`{}` is reserved: expected another name ({} have a meaning of their own)",
                    name.text,
                    join_words(RESERVED, true, "and")
                ),
            );
            return false;
        }
        match self.syms.entry(name.text.clone()) {
            std::collections::hash_map::Entry::Occupied(e) => {
                let (prev, at) = *e.get();
                let d = Diagnostic::error(
                    name.loc,
                    format!(
                        "duplicate name `{}`: already declared as {}; expected a name not used before",
                        name.text,
                        prev.what()
                    ),
                )
                .note(format!(
                    "first declared at {}:{}:{}",
                    self.file, at.line, at.col
                ));
                self.errors.push(d);
                false
            }
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert((sym, name.loc));
                true
            }
        }
    }

    fn names_of(&self, pred: impl Fn(Sym) -> bool) -> Vec<String> {
        let mut v: Vec<String> = self
            .syms
            .iter()
            .filter(|(_, (s, _))| pred(*s))
            .map(|(n, _)| n.clone())
            .collect();
        v.sort();
        v
    }

    fn unknown(&mut self, name: &ast::Name, what: &str, pred: impl Fn(Sym) -> bool) {
        let cands = self.names_of(pred);
        let d = Diagnostic::error(
            name.loc,
            format!("unknown name `{}`: expected {what}", name.text),
        )
        .suggest(&name.text, cands.iter().map(String::as_str));
        self.errors.push(d);
    }

    /// Room for what the statements declare, so that the model's lists do not grow (and
    /// move their large entries) one push at a time.
    fn reserve(&mut self, items: &[ast::Item]) {
        let (mut params, mut coords, mut roads, mut elements, mut outputs, mut bodies) =
            (0, 0, 0, 0, 0, 0);
        for it in items {
            match &it.stmt {
                Stmt::Param { .. } => params += 1,
                Stmt::Mass { .. } => coords += 1,
                Stmt::Body { .. } => {
                    bodies += 1;
                    coords += 3;
                }
                Stmt::Road { .. } => roads += 1,
                Stmt::Output { .. } => outputs += 1,
                Stmt::Model(_) | Stmt::SampleTime(_) | Stmt::Gravity(_) => {}
                _ => elements += 1,
            }
        }
        let m = &mut self.m;
        m.params.reserve(params);
        m.coords.reserve(coords);
        m.masses.reserve(coords);
        m.roads.reserve(roads);
        m.elements.reserve(elements);
        m.outputs.reserve(outputs);
        m.bodies.reserve(bodies);
    }

    fn run(&mut self, items: Vec<ast::Item>) {
        let mut seen_model = false;
        // Pass 1: declare every name, so that order in the file does not matter for
        // parameters, and collect the statements by kind.
        let mut params = Vec::with_capacity(items.len());
        let mut rest = Vec::with_capacity(items.len());
        for it in items {
            if !it.inner_doc.is_empty() {
                if !self.m.doc.is_empty() {
                    self.m.doc.push('\n');
                }
                self.m.doc.push_str(&it.inner_doc);
            }
            match it.stmt {
                Stmt::Model(ref n) if n.text.is_empty() => {}
                Stmt::Model(ref n) => {
                    if seen_model {
                        self.err(
                            n.loc,
                            "a second `model` statement: expected one model per file",
                        );
                    }
                    seen_model = true;
                    self.m.name = n.text.clone();
                    self.m.name_loc = Some(n.loc);
                    if self.m.doc.is_empty() {
                        self.m.doc = it.doc.clone();
                    }
                }
                Stmt::Param { .. } => params.push(it),
                _ => rest.push(it),
            }
        }
        self.params(params);
        for it in rest {
            self.statement(it);
        }
        if self.m.coords.is_empty() && self.errors.is_empty() {
            self.errors.push(Diagnostic::global(
                "the model has no degree of freedom: expected a `mass NAME = m;` or a `body NAME { heave x; ... }`",
            ));
        }
        if self.m.gravity.is_none() {
            for (at, what) in std::mem::take(&mut self.needs_gravity) {
                self.err(
                    at,
                    format!("{what} needs the static loads under gravity: expected `gravity = g;` in the model (with `param g: m/s^2 = 9.81;`)"),
                );
            }
        }
        self.check_outputs_and_paths();
    }

    fn params(&mut self, mut items: Vec<ast::Item>) {
        let mut defs = Vec::new();
        for it in &mut items {
            if let Stmt::Param { name, unit, .. } = &it.stmt {
                let idx = self.m.params.len();
                if self.declare(name, Sym::Param(idx)) {
                    self.m.params.push(Param {
                        name: name.text.clone(),
                        // The doc is not read again: take it.
                        doc: std::mem::take(&mut it.doc),
                        unit: unit.text.clone(),
                        dim: unit.dim,
                        kind: ParamKind::Base { default: 0.0 },
                        loc: name.loc,
                    });
                    defs.push(Some(idx));
                } else {
                    defs.push(None);
                }
            }
        }
        let mut deps: Vec<Vec<usize>> = vec![Vec::new(); self.m.params.len()];
        for (it, idx) in items.iter().zip(defs) {
            let (Some(idx), Stmt::Param { value, unit, name }) = (idx, &it.stmt) else {
                continue;
            };
            let Some((e, dim)) = self.pexpr(value, false) else {
                continue;
            };
            let mut used = Vec::new();
            e.params(&mut used);
            if used.is_empty() {
                let x = e.eval(&[]);
                if !x.is_finite() {
                    self.err(
                        value.loc(),
                        format!(
                            "the value of `{}` is not a finite number: expected a finite value",
                            name.text
                        ),
                    );
                }
                self.m.params[idx].kind = ParamKind::Base { default: x };
            } else {
                if dim != unit.dim {
                    self.err(
                        value.loc(),
                        format!(
                            "the definition of `{}` has unit {}, but `{}` is declared in {}: expected a definition in {}",
                            name.text,
                            dim.spell(),
                            name.text,
                            unit.text,
                            unit.text
                        ),
                    );
                }
                deps[idx] = used;
                self.m.params[idx].kind = ParamKind::Derived { expr: e };
            }
        }
        // Order derived parameters after the ones they use; report cycles.
        let n = self.m.params.len();
        let mut state = vec![0u8; n];
        let mut order = Vec::new();
        for start in 0..n {
            if state[start] != 0 {
                continue;
            }
            // Iterative depth-first search.
            let mut stack = vec![(start, 0usize)];
            state[start] = 1;
            while let Some(&mut (v, ref mut k)) = stack.last_mut() {
                if *k < deps[v].len() {
                    let w = deps[v][*k];
                    *k += 1;
                    match state[w] {
                        0 => {
                            state[w] = 1;
                            stack.push((w, 0));
                        }
                        1 => {
                            let p = &self.m.params[w];
                            let msg = format!(
                                "parameter `{}` is defined in a cycle (through `{}`): expected a definition from other parameters or a number",
                                p.name, self.m.params[v].name
                            );
                            let loc = p.loc;
                            self.err(loc, msg);
                            state[w] = 2;
                        }
                        _ => {}
                    }
                } else {
                    state[v] = 2;
                    if matches!(self.m.params[v].kind, ParamKind::Derived { .. }) {
                        order.push(v);
                    }
                    stack.pop();
                }
            }
        }
        self.m.derived_order = order;
    }

    fn statement(&mut self, it: ast::Item) {
        let doc = it.doc;
        match it.stmt {
            Stmt::Model(_) | Stmt::Param { .. } => {}
            Stmt::SampleTime(e) => {
                if let Some((p, _)) = self.pexpr(&e, true) {
                    let mut used = Vec::new();
                    p.params(&mut used);
                    let v = p.eval(&self.m.defaults());
                    if !(v > 0.0 && v.is_finite()) {
                        self.err(
                            e.loc(),
                            format!("sample time {}: expected a positive time in s", num(v)),
                        );
                    } else {
                        self.m.sample_time = v;
                    }
                }
            }
            Stmt::Mass { name, value } => {
                let ci = self.m.coords.len();
                let mi = self.m.masses.len();
                if !self.declare(&name, Sym::Coord(ci)) {
                    return;
                }
                let inertia = self
                    .typed(&value, Dim::MASS, "a mass", "kg")
                    .unwrap_or(PExpr::one());
                self.m.coords.push(Coord {
                    name: name.text.clone(),
                    doc,
                    kind: DofKind::Heave,
                    owner: Owner::Mass(mi),
                    inertia,
                    loc: name.loc,
                });
                self.m.masses.push(PointMass {
                    name: name.text,
                    coord: ci,
                    loc: name.loc,
                });
            }
            Stmt::Body { name, lines } => self.body(name, doc, lines),
            Stmt::Road { name, at } => {
                let ri = self.m.roads.len();
                if !self.declare(&name, Sym::Road(ri)) {
                    return;
                }
                let placed = at.is_some();
                let (x, y) = match at {
                    Some((x, y)) => (
                        self.typed(&x, Dim::LENGTH, "a position", "m")
                            .unwrap_or(PExpr::Num(Rational::ZERO)),
                        self.typed(&y, Dim::LENGTH, "a position", "m")
                            .unwrap_or(PExpr::Num(Rational::ZERO)),
                    ),
                    None => (PExpr::Num(Rational::ZERO), PExpr::Num(Rational::ZERO)),
                };
                self.m.roads.push(Road {
                    name: name.text,
                    doc,
                    x,
                    y,
                    placed,
                    loc: name.loc,
                });
            }
            Stmt::Gravity(e) => {
                if let Some((_, at)) = &self.m.gravity {
                    let at = *at;
                    self.err(
                        e.loc(),
                        format!("`gravity` is given twice (first at {}:{}): expected one `gravity = g;`", at.line, at.col),
                    );
                    return;
                }
                let accel = Dim::LENGTH.div(Dim::TIME.powi(2));
                if let Some(g) = self.laurent_typed(&e, accel, "an acceleration", "m/s^2") {
                    let v = g.eval(&self.m.defaults());
                    if !(v > 0.0 && v.is_finite()) {
                        self.err(
                            e.loc(),
                            format!("gravity {}: expected a positive acceleration in m/s^2 (9.81 on Earth)", num(v)),
                        );
                    }
                    self.m.gravity = Some((g, e.loc()));
                }
            }
            Stmt::Stop {
                name,
                attach,
                compression,
                gap,
                k,
            } => {
                let Some((stretch, sdim)) = self.attach(&attach, &name) else {
                    self.declare(&name, Sym::Element(usize::MAX));
                    return;
                };
                let what = if sdim == Dim::ONE {
                    "an angle"
                } else {
                    "a length"
                };
                let unit = if sdim == Dim::ONE { "rad" } else { "m" };
                let g = self.laurent_typed(&gap, sdim, &format!("a gap ({what})"), unit);
                if let Some(g) = &g {
                    let v = g.eval(&self.m.defaults());
                    if !(v >= 0.0 && v.is_finite()) {
                        self.err(
                            gap.loc(),
                            format!("stop `{}`: gap {}: expected a gap of zero or more ({unit}) from static equilibrium", name.text, num(v)),
                        );
                    }
                }
                let ks = self.coefficient(&k, sdim.stiffness_for(), "stiffness", sdim);
                let (Some(g), Some(ks)) = (g, ks) else {
                    self.declare(&name, Sym::Element(usize::MAX));
                    return;
                };
                let law = Law::Stop {
                    compression,
                    gap: g,
                    k: ks,
                };
                self.element(
                    name,
                    doc,
                    ElementKind::Stop,
                    stretch,
                    sdim,
                    None,
                    None,
                    None,
                    Some(law),
                );
            }
            Stmt::SpringOrDamper {
                damper,
                name,
                attach,
                value,
                law,
            } => {
                let kind = if damper {
                    ElementKind::Damper
                } else {
                    ElementKind::Spring
                };
                let Some((stretch, sdim)) = self.attach(&attach, &name) else {
                    self.declare(&name, Sym::Element(usize::MAX));
                    return;
                };
                let (k, law) = match law {
                    None if damper => (
                        self.coefficient(&value, sdim.damping_for(), "damping", sdim),
                        None,
                    ),
                    None => (
                        self.coefficient(&value, sdim.stiffness_for(), "stiffness", sdim),
                        None,
                    ),
                    Some(ast::DamperLaw::Asymmetric { rebound, .. }) => {
                        let c1 = self.coefficient(&value, sdim.damping_for(), "damping", sdim);
                        let c2 = self.coefficient(&rebound, sdim.damping_for(), "damping", sdim);
                        let (Some(c1), Some(c2)) = (c1, c2) else {
                            self.declare(&name, Sym::Element(usize::MAX));
                            return;
                        };
                        let law = Law::Asymmetric {
                            compression: c1,
                            rebound: c2,
                        };
                        (law.linearisation().map(|l| l.1), Some(law))
                    }
                    Some(ast::DamperLaw::Table { loc, points }) => {
                        let Some(pts) = self.table(&name, loc, &points) else {
                            self.declare(&name, Sym::Element(usize::MAX));
                            return;
                        };
                        let slope = table_slope(&pts).unwrap_or(Rational::ZERO);
                        let law = Law::Table {
                            points: pts
                                .iter()
                                .map(|(v, f)| (PExpr::Num(*v), PExpr::Num(*f)))
                                .collect(),
                            slope: PExpr::Num(slope),
                        };
                        (law.linearisation().map(|l| l.1), Some(law))
                    }
                };
                let (stiffness, damping) = if damper { (None, k) } else { (k, None) };
                self.element(
                    name, doc, kind, stretch, sdim, stiffness, damping, None, law,
                );
            }
            Stmt::Tyre {
                name,
                upper,
                road,
                k,
                c,
                liftoff,
            } => {
                let attach = Attach::Between(upper.clone(), road.clone());
                match self.lookup_path(&road) {
                    Some(Sym::Road(_)) | None => {}
                    Some(other) => self.err(
                        road.loc(),
                        format!(
                            "the second end of tyre `{}` is {}: expected a road input (declared with `road NAME;`)",
                            name.text,
                            other.what()
                        ),
                    ),
                }
                if let Some(Sym::Road(_)) = self.lookup_path(&upper) {
                    self.err(upper.loc(), format!("the first end of tyre `{}` is a road input: expected the wheel it carries (a mass or a body point)", name.text));
                }
                let Some((stretch, sdim)) = self.attach(&attach, &name) else {
                    self.declare(&name, Sym::Element(usize::MAX));
                    return;
                };
                let ks = self.coefficient(&k, sdim.stiffness_for(), "stiffness", sdim);
                let cs = c
                    .as_ref()
                    .and_then(|c| self.coefficient(c, sdim.damping_for(), "damping", sdim));
                if let Some(at) = liftoff {
                    self.needs_gravity
                        .push((at, format!("tyre `{}` with `liftoff`", name.text)));
                }
                let zero = || PExpr::Num(Rational::ZERO);
                let law = liftoff.map(|_| Law::LiftOff {
                    ft0: (),
                    k: ks.clone().unwrap_or_else(zero),
                    d: cs.clone().unwrap_or_else(zero),
                });
                self.element(
                    name,
                    doc,
                    ElementKind::Tyre,
                    stretch,
                    sdim,
                    ks,
                    cs,
                    None,
                    law,
                );
            }
            Stmt::AntiRoll {
                name,
                roll,
                ends,
                k,
            } => self.antiroll(name, doc, roll, ends, k),
            Stmt::Actuator { name, attach } => {
                let Some((stretch, sdim)) = self.attach(&attach, &name) else {
                    self.declare(&name, Sym::Element(usize::MAX));
                    return;
                };
                self.element(
                    name,
                    doc,
                    ElementKind::Actuator,
                    stretch,
                    sdim,
                    None,
                    None,
                    None,
                    None,
                );
            }
            Stmt::Output { name, func, arg } => self.output(name, doc, func, arg),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn element(
        &mut self,
        name: ast::Name,
        doc: String,
        kind: ElementKind,
        stretch: Lin,
        stretch_dim: Dim,
        stiffness: Option<PExpr>,
        damping: Option<PExpr>,
        track: Option<PExpr>,
        law: Option<Law>,
    ) {
        let idx = self.m.elements.len();
        if !self.declare(&name, Sym::Element(idx)) {
            return;
        }
        if !stretch
            .terms
            .iter()
            .any(|(v, _)| matches!(v, Var::Coord(_)))
        {
            self.err(
                name.loc,
                format!(
                    "{} `{}` acts on no degree of freedom: expected at least one end on a mass or a body",
                    kind.keyword(),
                    name.text
                ),
            );
        } else if self.identically_zero(&stretch) {
            self.err(
                name.loc,
                format!(
                    "{} `{}` joins a thing to itself: its stretch is identically zero; expected two different ends",
                    kind.keyword(),
                    name.text
                ),
            );
        }
        self.m.elements.push(Element {
            name: name.text,
            doc,
            kind,
            stretch,
            stretch_dim,
            stiffness,
            damping,
            track,
            law,
            loc: name.loc,
        });
    }

    /// The points of a damper table, exact, checked: at least two, velocities strictly
    /// increasing, forces non-decreasing (a damper never pushes against its motion
    /// harder at a lower speed), and through the origin.
    fn table(
        &mut self,
        name: &ast::Name,
        loc: Loc,
        points: &[(ast::Expr, ast::Expr)],
    ) -> Option<Vec<(Rational, Rational)>> {
        let mut out = Vec::with_capacity(points.len());
        let mut ok = true;
        for (v, f) in points {
            let mut num = |e: &ast::Expr, what: &str| -> Option<Rational> {
                let r = self
                    .pexpr(e, true)
                    .and_then(|(p, _)| p.to_expr().ok().flatten())
                    .and_then(|x| x.as_constant());
                if r.is_none() {
                    self.err(
                        e.loc(),
                        format!(
                            "damper `{}`: a table entry must be a number: expected {what}",
                            name.text
                        ),
                    );
                }
                r
            };
            let (Some(v), Some(f)) = (num(v, "a velocity in m/s"), num(f, "a force in N")) else {
                ok = false;
                continue;
            };
            out.push((v, f));
        }
        if !ok {
            return None;
        }
        if out.len() < 2 {
            self.err(
                loc,
                format!(
                    "damper `{}`: the table has {} point{}: expected at least two `(v, F)` points",
                    name.text,
                    out.len(),
                    if out.len() == 1 { "" } else { "s" }
                ),
            );
            return None;
        }
        for (i, w) in out.windows(2).enumerate() {
            let at = points[i + 1].0.loc().to(points[i + 1].1.loc());
            if w[1].0 <= w[0].0 {
                self.err(
                    at,
                    format!("damper `{}`: velocity {} after {}: expected strictly increasing velocities", name.text, num(w[1].0.to_f64()), num(w[0].0.to_f64())),
                );
                return None;
            }
            if w[1].1 < w[0].1 {
                self.err(
                    at,
                    format!("damper `{}`: the force falls from {} N to {} N: expected a monotone (non-decreasing) table", name.text, num(w[0].1.to_f64()), num(w[1].1.to_f64())),
                );
                return None;
            }
        }
        let zero = Rational::ZERO;
        let (first, last) = (out[0].0, out[out.len() - 1].0);
        let at_zero = if first > zero || last < zero {
            None
        } else {
            let i = out.iter().rposition(|(v, _)| *v <= zero).unwrap_or(0);
            if out[i].0 == zero {
                Some(out[i].1)
            } else {
                let (v0, f0) = out[i];
                let (v1, f1) = out[i + 1];
                // f0 + (0 - v0) (f1 - f0) / (v1 - v0), exactly.
                f1.checked_sub(f0)
                    .and_then(|d| d.checked_mul(v0.checked_neg()?))
                    .and_then(|d| d.checked_div(v1.checked_sub(v0)?))
                    .and_then(|d| d.checked_add(f0))
            }
        };
        if at_zero != Some(zero) {
            let msg = match at_zero {
                None => "its velocities do not reach v = 0".to_string(),
                Some(f) => format!("it gives {} N at v = 0", num(f.to_f64())),
            };
            self.err(
                loc,
                format!(
                    "damper `{}`: {msg}: expected a table through the origin (0, 0), no force at rest",
                    name.text
                ),
            );
            return None;
        }
        Some(out)
    }

    /// Whether every coefficient of the stretch sums to zero for all parameter values
    /// (each variable's coefficients summed, then [`pexpr_is_zero`]).
    fn identically_zero(&self, lin: &Lin) -> bool {
        let mut sums: Vec<(Var, PExpr)> = Vec::new();
        for (v, c) in &lin.terms {
            match sums.iter_mut().find(|(w, _)| w == v) {
                Some((_, s)) => *s = PExpr::Add(Box::new(s.clone()), Box::new(c.clone())),
                None => sums.push((*v, c.clone())),
            }
        }
        sums.iter()
            .all(|(_, s)| pexpr_is_zero(s, self.m.params.len()))
    }

    fn body(&mut self, name: ast::Name, doc: String, lines: Vec<ast::BodyLine>) {
        let bi = self.m.bodies.len();
        if !self.declare(&name, Sym::Body(bi)) {
            return;
        }
        let mut mass: Option<(PExpr, Loc)> = None;
        let mut body = Body {
            name: name.text.clone(),
            doc,
            heave: None,
            roll: None,
            pitch: None,
            points: Vec::new(),
            cg: None,
            loc: name.loc,
        };
        let mut dofs = Vec::new();
        for line in lines {
            match line.item {
                BodyItem::Mass(e, loc) => {
                    if mass.is_some() {
                        self.err(
                            loc,
                            format!("body `{}` has a second `mass` line: expected one `mass` line per body", name.text),
                        );
                        continue;
                    }
                    if let Some(p) = self.typed(&e, Dim::MASS, "a mass", "kg") {
                        mass = Some((p, loc));
                    }
                }
                BodyItem::Dof {
                    kind,
                    name: cn,
                    inertia,
                    kw,
                } => {
                    let slot = match kind {
                        DofKind::Heave => &mut body.heave,
                        DofKind::Roll => &mut body.roll,
                        DofKind::Pitch => &mut body.pitch,
                    };
                    if slot.is_some() {
                        let what = match kind {
                            DofKind::Heave => "heave",
                            DofKind::Roll => "roll",
                            DofKind::Pitch => "pitch",
                        };
                        self.errors.push(Diagnostic::error(
                            kw,
                            format!("body `{}` has a second `{what}` line: expected at most one per body", name.text),
                        ));
                        continue;
                    }
                    let ci = self.m.coords.len();
                    if !self.declare(&cn, Sym::Coord(ci)) {
                        continue;
                    }
                    *slot = Some(ci);
                    let inertia = match (kind, inertia) {
                        (DofKind::Heave, Some(e)) => {
                            self.err(e.loc(), "heave takes the body's `mass` line, not an inertia: expected `heave x;` without `, inertia ...`");
                            None
                        }
                        (DofKind::Heave, None) => None,
                        (_, Some(e)) => {
                            self.typed(&e, Dim::INERTIA, "a moment of inertia", "kg m^2")
                        }
                        (_, None) => {
                            let what = if kind == DofKind::Roll {
                                "roll"
                            } else {
                                "pitch"
                            };
                            let ix = if kind == DofKind::Roll { "Ix" } else { "Iy" };
                            self.err(
                                cn.loc,
                                format!(
                                    "degree of freedom `{}` has no inertia: expected `{what} {}, inertia {ix};` with a moment of inertia in kg m^2",
                                    cn.text, cn.text
                                ),
                            );
                            None
                        }
                    };
                    self.m.coords.push(Coord {
                        name: cn.text.clone(),
                        doc: line.doc.clone(),
                        kind,
                        owner: Owner::Body(bi),
                        inertia: inertia.unwrap_or(PExpr::one()),
                        loc: cn.loc,
                    });
                    dofs.push((ci, kind, cn));
                }
                BodyItem::Cg { x, y, kw } => {
                    if body.cg.is_some() {
                        self.err(
                            kw,
                            format!(
                                "body `{}` has a second `cg` line: expected at most one per body",
                                name.text
                            ),
                        );
                        continue;
                    }
                    let x = self.laurent_typed(&x, Dim::LENGTH, "a position", "m");
                    let y = self.laurent_typed(&y, Dim::LENGTH, "a position", "m");
                    if let (Some(x), Some(y)) = (x, y) {
                        body.cg = Some((x, y));
                    }
                }
                BodyItem::Point { name: pn, x, y } => {
                    if body.points.iter().any(|p| p.name == pn.text) {
                        self.err(
                            pn.loc,
                            format!(
                                "duplicate point `{}` in body `{}`: expected a new point name",
                                pn.text, name.text
                            ),
                        );
                        continue;
                    }
                    let x = self.laurent_typed(&x, Dim::LENGTH, "a position", "m");
                    let y = self.laurent_typed(&y, Dim::LENGTH, "a position", "m");
                    body.points.push(Point {
                        name: pn.text,
                        doc: line.doc,
                        x: x.unwrap_or(PExpr::Num(Rational::ZERO)),
                        y: y.unwrap_or(PExpr::Num(Rational::ZERO)),
                        loc: pn.loc,
                    });
                }
            }
        }
        if body.cg.is_some() && body.heave.is_none() {
            self.err(
                name.loc,
                format!(
                    "body `{}` has a `cg` offset but no `heave` line: expected `heave NAME;`",
                    name.text
                ),
            );
        }
        for (ci, kind, cn) in dofs {
            if kind == DofKind::Heave {
                match &mass {
                    Some((m, _)) => self.m.coords[ci].inertia = m.clone(),
                    None => self.err(
                        cn.loc,
                        format!(
                            "degree of freedom `{}` has no inertia: expected a `mass m;` line in body `{}` for its heave",
                            cn.text, name.text
                        ),
                    ),
                }
            }
        }
        if body.heave.is_none() && body.roll.is_none() && body.pitch.is_none() {
            self.err(
                name.loc,
                format!(
                    "body `{}` has no degree of freedom: expected `heave`, `roll` or `pitch` lines",
                    name.text
                ),
            );
        }
        self.m.bodies.push(body);
    }

    fn antiroll(
        &mut self,
        name: ast::Name,
        doc: String,
        roll: Path,
        ends: Option<(Path, Path, ast::Expr)>,
        k: ast::Expr,
    ) {
        let roll_coord = match self.lookup_path(&roll) {
            Some(Sym::Coord(c)) if self.m.coords[c].kind == DofKind::Roll => Some(c),
            Some(other) => {
                let what = match other {
                    Sym::Coord(_) => "a coordinate that is not a roll".to_string(),
                    s => s.what().to_string(),
                };
                self.err(
                    roll.loc(),
                    format!(
                        "anti-roll bar `{}`: `{}` is {what}; expected a body's roll coordinate",
                        name.text,
                        roll.text()
                    ),
                );
                None
            }
            None => {
                if let Some(n) = roll.parts.first() {
                    let n = n.clone();
                    self.unknown(&n, "a roll coordinate", |s| matches!(s, Sym::Coord(_)));
                }
                None
            }
        };
        let mut stretch = Lin::default();
        let mut ok = roll_coord.is_some();
        if let Some(c) = roll_coord {
            stretch.terms.push((Var::Coord(c), PExpr::one()));
        }
        let mut track = None;
        let kind = if let Some((l, r, w)) = ends {
            let mut lw = self.laurent_typed(&w, Dim::LENGTH, "a track width", "m");
            // The stretch divides by the track width: a sum of parameters cannot be divided
            // by exactly (the derivation would fail later with no place).
            if let Some(t) = lw.as_ref().filter(|t| !t.is_monomial()) {
                let shown = t.show(&self.m.param_names());
                self.err(
                    w.loc(),
                    format!(
                        "anti-roll bar `{}`: the track width `{shown}` is a sum, and the bar divides by it, which is not exact in this algebra: expected a parameter or a product; declare the sum as a derived parameter (`param w: m = {shown};`) and write `track w`",
                        name.text,
                    ),
                );
                lw = None;
            }
            let ends = self.attach(&Attach::Between(l, r), &name);
            match (lw, ends) {
                (Some(w), Some((lin, d))) => {
                    if d != Dim::LENGTH {
                        self.err(
                            name.loc,
                            format!(
                                "anti-roll bar `{}`: its ends are not displacements: expected two wheels or body points (m)",
                                name.text
                            ),
                        );
                    }
                    for (v, c) in lin.terms {
                        let c = PExpr::Neg(Box::new(PExpr::Div(Box::new(c), Box::new(w.clone()))));
                        stretch.terms.push((v, c));
                    }
                    track = Some(w);
                }
                _ => ok = false,
            }
            ElementKind::AntiRoll
        } else {
            ElementKind::AntiRollSimple
        };
        let ks = self.coefficient(
            &k,
            Dim::ONE.stiffness_for(),
            "torsional stiffness",
            Dim::ONE,
        );
        if !ok {
            self.declare(&name, Sym::Element(usize::MAX));
            return;
        }
        self.element(name, doc, kind, stretch, Dim::ONE, ks, None, track, None);
    }

    fn output(&mut self, name: ast::Name, doc: String, func: ast::Name, arg: ast::Expr) {
        let oi = self.m.outputs.len();
        let kind_dim = match func.text.as_str() {
            "disp" | "vel" | "accel" => {
                let Some(l) = self.lin(&arg) else {
                    self.declare(&name, Sym::Output(usize::MAX));
                    return;
                };
                if l.terms.is_empty() {
                    self.err(
                        arg.loc(),
                        format!(
                            "output `{}`: expected coordinates, points or road inputs",
                            name.text
                        ),
                    );
                    return;
                }
                if l.konst.is_some() {
                    self.err(
                        arg.loc(),
                        format!(
                            "output `{}`: a constant offset is not allowed in a linear output",
                            name.text
                        ),
                    );
                    return;
                }
                let dim = l.dim.unwrap_or(Dim::LENGTH);
                let lin = Lin { terms: l.terms };
                match func.text.as_str() {
                    "disp" => (OutputKind::Disp(lin), dim),
                    "vel" => (OutputKind::Vel(lin), dim.div(Dim::TIME)),
                    _ => {
                        if lin.terms.iter().any(|(v, _)| matches!(v, Var::Road(_))) {
                            self.err(
                                arg.loc(),
                                format!("output `{}`: the acceleration of a road input is not known to the model; expected coordinates or points", name.text),
                            );
                            return;
                        }
                        (OutputKind::Accel(lin), dim.div(Dim::TIME.powi(2)))
                    }
                }
            }
            "deflection" | "force" | "load" => {
                let ast::Expr::Path(p) = &arg else {
                    self.err(
                        arg.loc(),
                        format!("`{}(..)` takes the name of an element: expected a spring, damper, tyre or anti-roll bar name", func.text),
                    );
                    return;
                };
                let Some(n) = p.parts.first().cloned() else {
                    return;
                };
                match self.syms.get(&n.text).map(|s| s.0) {
                    Some(Sym::Element(e)) if e != usize::MAX && p.parts.len() == 1 => {
                        let el = &self.m.elements[e];
                        if el.kind == ElementKind::Actuator {
                            self.err(n.loc, format!("`{}(..)` of actuator `{}`: its force is an input; expected a spring, damper, tyre or anti-roll bar", func.text, n.text));
                            return;
                        }
                        if func.text == "load" {
                            if el.kind != ElementKind::Tyre {
                                self.err(n.loc, format!("`load(..)` of {} `{}`: expected a tyre (its static load plus its force, the contact force)", el.kind.keyword(), n.text));
                                return;
                            }
                            self.needs_gravity.push((
                                func.loc,
                                format!("output `{}` (`load` of a tyre)", name.text),
                            ));
                            (OutputKind::Load(e), el.stretch_dim.force_for())
                        } else if func.text == "deflection" {
                            (OutputKind::Deflection(e), el.stretch_dim)
                        } else {
                            (OutputKind::Force(e), el.stretch_dim.force_for())
                        }
                    }
                    Some(Sym::Element(_)) => return,
                    Some(s) => {
                        self.err(n.loc, format!("`{}` is {}; `{}(..)` expected an element (spring, damper, tyre, anti-roll bar)", n.text, s.what(), func.text));
                        return;
                    }
                    None => {
                        self.unknown(&n, "an element", |s| matches!(s, Sym::Element(_)));
                        return;
                    }
                }
            }
            other => {
                let d = Diagnostic::error(
                    func.loc,
                    format!(
                        "unknown output function `{other}`: expected {}",
                        join_words(OUTPUT_FUNCTIONS, false, "or")
                    ),
                )
                .suggest(other, OUTPUT_FUNCTIONS.iter().copied());
                self.errors.push(d);
                return;
            }
        };
        if !self.declare(&name, Sym::Output(oi)) {
            return;
        }
        let (kind, dim) = kind_dim;
        let unit = match (&kind, dim) {
            (OutputKind::Force(_), d) if d == Dim::ENERGY => "N m".to_string(),
            (_, d) if d == Dim::ONE => "rad".to_string(),
            (_, d) if d == Dim::TIME.powi(-1) => "rad/s".to_string(),
            (_, d) if d == Dim::TIME.powi(-2) => "rad/s^2".to_string(),
            (_, d) => d.spell(),
        };
        self.m.outputs.push(Output {
            name: name.text,
            doc,
            kind,
            unit,
            loc: name.loc,
        });
    }

    fn lookup_path(&self, p: &Path) -> Option<Sym> {
        self.syms.get(&p.parts.first()?.text).map(|s| s.0)
    }

    /// Resolves an attachment pair or a linear expression into a stretch.
    fn attach(&mut self, a: &Attach, owner: &ast::Name) -> Option<(Lin, Dim)> {
        let l = match a {
            Attach::Between(x, y) => {
                // Same text as `x.text() == y.text()` (names have no `.`), without building it.
                let same = x.parts.len() == y.parts.len()
                    && x.parts.iter().zip(&y.parts).all(|(a, b)| a.text == b.text);
                if same {
                    self.err(
                        x.loc().to(y.loc()),
                        format!(
                            "`{}` joins `{}` to itself: expected two different ends",
                            owner.text,
                            x.text()
                        ),
                    );
                    return None;
                }
                let lx = self.end(x);
                let ly = self.end(y);
                let (lx, ly) = (lx?, ly?);
                if let (Some(dx), Some(dy)) = (lx.dim, ly.dim) {
                    if dx != dy {
                        self.err(
                            x.loc().to(y.loc()),
                            format!("`{}` joins a {} to a {}: expected both ends of one kind (two displacements or two rotations)", owner.text, dim_word(dx), dim_word(dy)),
                        );
                        return None;
                    }
                }
                let dim = lx.dim.or(ly.dim);
                let mut terms = lx.terms;
                for (v, c) in ly.terms {
                    terms.push((v, PExpr::Neg(Box::new(c))));
                }
                LinR {
                    terms,
                    konst: None,
                    dim,
                }
            }
            Attach::Lin(e) => {
                let l = self.lin(e)?;
                if let Some(k) = &l.konst {
                    if l.terms.is_empty() {
                        self.err(e.loc(), format!("`{}` acts on a constant: expected coordinates, points or road inputs", owner.text));
                    } else if !pexpr_is_zero(k, self.m.params.len()) {
                        self.err(
                            e.loc(),
                            format!("`{}` has a constant offset in its stretch: elements act on deviations from static equilibrium; expected only coordinates, points and road inputs", owner.text),
                        );
                    }
                    if l.terms.is_empty() {
                        return None;
                    }
                }
                l
            }
        };
        let at = match a {
            Attach::Between(x, y) => x.loc().to(y.loc()),
            Attach::Lin(e) => e.loc(),
        };
        for (_, c) in &l.terms {
            self.small_enough(c, at)?;
        }
        Some((Lin { terms: l.terms }, l.dim.unwrap_or(Dim::LENGTH)))
    }

    /// One end of `a -- b`: a coordinate, a point, a road input or `ground`.
    fn end(&mut self, p: &Path) -> Option<LinR> {
        let first = p.parts.first()?;
        if first.text == "ground" && p.parts.len() == 1 {
            return Some(LinR {
                terms: Vec::new(),
                konst: None,
                dim: None,
            });
        }
        match self.lookup_path(p) {
            Some(Sym::Param(_)) => {
                self.err(
                    p.loc(),
                    format!("`{}` is a parameter; expected a mass, a point `body.point`, a road input or `ground`", first.text),
                );
                None
            }
            Some(Sym::Body(_)) if p.parts.len() == 1 => {
                self.err(
                    p.loc(),
                    format!("`{}` is a body; expected one of its points, as in `{}.fl`, or one of its coordinates", first.text, first.text),
                );
                None
            }
            Some(Sym::Element(_)) | Some(Sym::Output(_)) => {
                self.err(p.loc(), format!("`{}` is not a place an element can attach to; expected a mass, a point, a road input or `ground`", first.text));
                None
            }
            _ => self.lin_path(p),
        }
    }

    /// A linear expression of coordinates, points and road inputs with parameter coefficients.
    fn lin(&mut self, e: &ast::Expr) -> Option<LinR> {
        match e {
            ast::Expr::Num(r, _) => Some(LinR {
                terms: Vec::new(),
                konst: Some(PExpr::Num(*r)),
                dim: if r.is_zero() { None } else { Some(Dim::ONE) },
            }),
            ast::Expr::Path(p) => self.lin_path(p),
            ast::Expr::Neg(a, _) => {
                let mut l = self.lin(a)?;
                for t in &mut l.terms {
                    let c = std::mem::replace(&mut t.1, PExpr::Num(Rational::ZERO));
                    t.1 = PExpr::Neg(Box::new(c));
                }
                l.konst = l.konst.map(|k| PExpr::Neg(Box::new(k)));
                Some(l)
            }
            ast::Expr::Bin(op @ (BinOp::Add | BinOp::Sub), a, b) => {
                let la = self.lin(a);
                let lb = self.lin(b);
                let (mut la, lb) = (la?, lb?);
                let nonzero = |l: &LinR| {
                    l.is_const() && !matches!(&l.konst, Some(PExpr::Num(r)) if r.is_zero())
                };
                for (side, other, at) in [(&la, &lb, a), (&lb, &la, b)] {
                    if nonzero(side) && !other.is_const() {
                        self.err(
                            at.loc(),
                            "a constant term in a linear expression: elements and outputs act on deviations from static equilibrium; expected only coordinates, points and road inputs (with parameter factors)",
                        );
                        return None;
                    }
                }
                if let (Some(da), Some(db)) = (la.dim, lb.dim) {
                    if da != db {
                        self.err(
                            e.loc(),
                            format!(
                                "cannot add {} and {}: expected every term in the same unit",
                                da.spell(),
                                db.spell()
                            ),
                        );
                        return None;
                    }
                }
                let neg = *op == BinOp::Sub;
                for (v, c) in lb.terms {
                    la.terms
                        .push((v, if neg { PExpr::Neg(Box::new(c)) } else { c }));
                }
                la.konst = match (la.konst, lb.konst) {
                    (None, None) => None,
                    (Some(x), None) => Some(x),
                    (None, Some(y)) => Some(if neg { PExpr::Neg(Box::new(y)) } else { y }),
                    (Some(x), Some(y)) => Some(if neg {
                        PExpr::Sub(Box::new(x), Box::new(y))
                    } else {
                        PExpr::Add(Box::new(x), Box::new(y))
                    }),
                };
                la.dim = la.dim.or(lb.dim);
                Some(la)
            }
            ast::Expr::Bin(op @ (BinOp::Mul | BinOp::Div), a, b) => {
                let la = self.lin(a);
                let lb = self.lin(b);
                let (la, lb) = (la?, lb?);
                let div = *op == BinOp::Div;
                let (scale, other, scale_on_left) = if lb.is_const() {
                    (lb, la, false)
                } else if la.is_const() && !div {
                    (la, lb, true)
                } else {
                    let msg = if div {
                        "dividing by a coordinate is not linear: expected a parameter expression after `/`"
                    } else {
                        "a product of two coordinates is not linear: expected one factor to be a parameter expression"
                    };
                    self.err(e.loc(), msg);
                    return None;
                };
                let _ = scale_on_left;
                let s = scale.konst.unwrap_or(PExpr::Num(Rational::ZERO));
                if div && !s.is_monomial() {
                    self.err(
                        b.loc(),
                        "dividing by a sum is not exact in this algebra: expected a parameter or a product; declare the sum as a derived parameter (e.g. `param w: m = b1 + b2;`) and divide by that",
                    );
                    return None;
                }
                let sd = scale.dim.unwrap_or(Dim::ONE);
                let apply = |c: PExpr| -> PExpr {
                    if div {
                        PExpr::Div(Box::new(c), Box::new(s.clone()))
                    } else {
                        PExpr::Mul(Box::new(s.clone()), Box::new(c))
                    }
                };
                let terms = other
                    .terms
                    .into_iter()
                    .map(|(v, c)| (v, apply(c)))
                    .collect();
                let konst = other.konst.map(apply);
                let dim = other.dim.map(|d| if div { d.div(sd) } else { d.mul(sd) });
                Some(LinR { terms, konst, dim })
            }
            ast::Expr::Pow(a, n, _) => {
                let la = self.lin(a)?;
                if !la.is_const() {
                    self.err(e.loc(), "a power of a coordinate is not linear: expected a coordinate to the first power");
                    return None;
                }
                let k = la.konst.unwrap_or(PExpr::Num(Rational::ZERO));
                if *n < 0 && !k.is_monomial() {
                    self.err(e.loc(), "a negative power of a sum is not exact in this algebra: expected a monomial; declare the sum as a derived parameter");
                    return None;
                }
                Some(LinR::konst(
                    PExpr::Pow(Box::new(k), *n),
                    la.dim.unwrap_or(Dim::ONE).powi(*n),
                ))
            }
        }
    }

    fn lin_path(&mut self, p: &Path) -> Option<LinR> {
        let first = p.parts.first()?;
        if first.text == "ground" && p.parts.len() == 1 {
            return Some(LinR {
                terms: Vec::new(),
                konst: None,
                dim: None,
            });
        }
        let sym = self.syms.get(&first.text).map(|s| s.0);
        if p.parts.len() == 2 {
            let pn = &p.parts[1];
            return match sym {
                Some(Sym::Body(b)) if b != usize::MAX => {
                    let body = self.m.bodies.get(b)?;
                    match body.points.iter().find(|pt| pt.name == pn.text) {
                        Some(pt) => Some(LinR {
                            terms: point_terms(body, pt),
                            konst: None,
                            dim: Some(Dim::LENGTH),
                        }),
                        None => {
                            let names: Vec<&str> =
                                body.points.iter().map(|p| p.name.as_str()).collect();
                            let d = Diagnostic::error(
                                pn.loc,
                                format!(
                                    "body `{}` has no point `{}`: expected one of {}",
                                    body.name,
                                    pn.text,
                                    if names.is_empty() {
                                        "(none declared)".to_string()
                                    } else {
                                        names.join(", ")
                                    }
                                ),
                            )
                            .suggest(&pn.text, names.iter().copied());
                            self.errors.push(d);
                            None
                        }
                    }
                }
                Some(Sym::Body(_)) => None,
                Some(s) => {
                    self.err(
                        first.loc,
                        format!(
                            "`{}` is {}, not a body: `a.b` names a point `b` of body `a`; expected a body name before `.`",
                            first.text,
                            s.what()
                        ),
                    );
                    None
                }
                None => {
                    self.unknown(first, "a body", |s| matches!(s, Sym::Body(_)));
                    None
                }
            };
        }
        match sym {
            Some(Sym::Param(i)) => Some(LinR::konst(PExpr::Param(i), self.m.params[i].dim)),
            Some(Sym::Coord(c)) if c != usize::MAX => Some(LinR {
                terms: vec![(Var::Coord(c), PExpr::one())],
                konst: None,
                dim: Some(self.m.coords[c].dim()),
            }),
            Some(Sym::Road(r)) if r != usize::MAX => Some(LinR {
                terms: vec![(Var::Road(r), PExpr::one())],
                konst: None,
                dim: Some(Dim::LENGTH),
            }),
            Some(Sym::Coord(_)) | Some(Sym::Road(_)) => None,
            Some(Sym::Body(_)) => {
                self.err(
                    first.loc,
                    format!(
                        "`{}` is a body; expected one of its points (`{}.name`) or coordinates",
                        first.text, first.text
                    ),
                );
                None
            }
            Some(s) => {
                self.err(
                    first.loc,
                    format!(
                        "`{}` is {}; expected a coordinate, a point, a road input or a parameter",
                        first.text,
                        s.what()
                    ),
                );
                None
            }
            None => {
                self.unknown(
                    first,
                    "a coordinate, a point, a road input or a parameter",
                    |s| {
                        matches!(
                            s,
                            Sym::Coord(_) | Sym::Road(_) | Sym::Param(_) | Sym::Body(_)
                        )
                    },
                );
                None
            }
        }
    }

    /// A parameter expression and its dimension. With `laurent`, division by sums is refused.
    fn pexpr(&mut self, e: &ast::Expr, laurent: bool) -> Option<(PExpr, Dim)> {
        match e {
            ast::Expr::Num(r, _) => Some((PExpr::Num(*r), Dim::ONE)),
            ast::Expr::Path(p) => {
                let first = p.parts.first()?;
                match self.syms.get(&first.text).map(|s| s.0) {
                    Some(Sym::Param(i)) if p.parts.len() == 1 => {
                        Some((PExpr::Param(i), self.m.params[i].dim))
                    }
                    Some(s) => {
                        self.err(
                            p.loc(),
                            format!(
                                "`{}` is {}; expected a parameter or a number here",
                                p.text(),
                                s.what()
                            ),
                        );
                        None
                    }
                    None => {
                        self.unknown(first, "a parameter", |s| matches!(s, Sym::Param(_)));
                        None
                    }
                }
            }
            ast::Expr::Neg(a, _) => {
                let (x, d) = self.pexpr(a, laurent)?;
                Some((PExpr::Neg(Box::new(x)), d))
            }
            ast::Expr::Bin(op, a, b) => {
                let ra = self.pexpr(a, laurent);
                let rb = self.pexpr(b, laurent);
                let ((x, da), (y, db)) = (ra?, rb?);
                let (x, y) = (Box::new(x), Box::new(y));
                match op {
                    BinOp::Add | BinOp::Sub => {
                        let numeric_zero = |p: &PExpr| matches!(p, PExpr::Num(r) if r.is_zero());
                        if da != db && !numeric_zero(&x) && !numeric_zero(&y) {
                            self.err(
                                e.loc(),
                                format!(
                                    "cannot add {} and {}: expected both sides in the same unit",
                                    da.spell(),
                                    db.spell()
                                ),
                            );
                            return None;
                        }
                        Some((
                            if *op == BinOp::Add {
                                PExpr::Add(x, y)
                            } else {
                                PExpr::Sub(x, y)
                            },
                            da,
                        ))
                    }
                    BinOp::Mul => Some((PExpr::Mul(x, y), da.mul(db))),
                    BinOp::Div => {
                        if matches!(*y, PExpr::Num(r) if r.is_zero()) {
                            self.err(b.loc(), "division by zero: expected a non-zero divisor");
                            return None;
                        }
                        if laurent && !y.is_monomial() {
                            self.err(
                                b.loc(),
                                "dividing by a sum is not exact in this algebra: expected a parameter or a product; declare the sum as a derived parameter (e.g. `param w: m = b1 + b2;`) and divide by that",
                            );
                            return None;
                        }
                        Some((PExpr::Div(x, y), da.div(db)))
                    }
                }
            }
            ast::Expr::Pow(a, n, _) => {
                let (x, d) = self.pexpr(a, laurent)?;
                if laurent && *n < 0 && !x.is_monomial() {
                    self.err(e.loc(), "a negative power of a sum is not exact in this algebra: expected a monomial; declare the sum as a derived parameter");
                    return None;
                }
                Some((PExpr::Pow(Box::new(x), *n), d.powi(*n)))
            }
        }
    }

    /// Refuses an exact coefficient whose expansion would be too large: the derivation
    /// multiplies out every coefficient (a stiffness times two stretch coefficients), so
    /// a power of a sum such as `((a + b + c + d + e)/a)^64` (814385 terms) would hang it.
    fn small_enough(&mut self, p: &PExpr, at: Loc) -> Option<()> {
        let n = expanded_terms(p);
        if n > MAX_EXPANDED_TERMS {
            self.err(
                at,
                format!(
                    "this coefficient expands to {} terms: expected at most {MAX_EXPANDED_TERMS}; declare a derived parameter (`param p: N/m = ...;`) for the complicated part",
                    if n == u64::MAX { "too many".to_string() } else { n.to_string() }
                ),
            );
            return None;
        }
        Some(())
    }

    /// A Laurent parameter expression of a required dimension.
    fn laurent_typed(&mut self, e: &ast::Expr, dim: Dim, what: &str, unit: &str) -> Option<PExpr> {
        let (p, d) = self.pexpr(e, true)?;
        self.small_enough(&p, e.loc())?;
        if d != dim && !is_plain_number(&p) {
            self.err(
                e.loc(),
                format!(
                    "expected {what} in {unit}, found an expression in {}",
                    d.spell()
                ),
            );
            return None;
        }
        Some(p)
    }

    /// Like [`Self::laurent_typed`]; used for masses and inertias.
    fn typed(&mut self, e: &ast::Expr, dim: Dim, what: &str, unit: &str) -> Option<PExpr> {
        self.laurent_typed(e, dim, what, unit)
    }

    fn coefficient(&mut self, e: &ast::Expr, dim: Dim, what: &str, stretch: Dim) -> Option<PExpr> {
        let (p, d) = self.pexpr(e, true)?;
        self.small_enough(&p, e.loc())?;
        if d != dim && !is_plain_number(&p) {
            let want = unit_word(dim, stretch);
            let on = if stretch == Dim::ONE {
                "an angle"
            } else {
                "a length"
            };
            self.err(
                e.loc(),
                format!(
                    "expected a {what} in {want} (the element acts on {on}), found `{}` in {}",
                    e_text(e),
                    unit_word(d, stretch)
                ),
            );
            return None;
        }
        Some(p)
    }

    /// Warns about rigid-body modes: motions of the coordinates that no spring resists.
    ///
    /// The stiffness matrix is `K = sum k_e s_e s_e^T` over the springs, tyres and bars,
    /// with `s_e` the coordinate part of each stretch, so (for positive stiffnesses) its
    /// null space is the null space of the matrix whose rows are the `s_e`. A coordinate
    /// takes part in a rigid-body mode exactly when its unit vector is not in the row
    /// space. A graph of "who is connected to whom" is not enough: one spring under a
    /// body with heave and pitch connects both coordinates to the ground, yet holds only
    /// one combination of them. The rows are evaluated exactly in the prime field of
    /// `sprung_exact::modp` at a point in general position, so the check is structural, does not
    /// depend on the file's numbers, and has no rounding or tolerance.
    fn check_outputs_and_paths(&mut self) {
        if !self.errors.is_empty() {
            return;
        }
        let n = self.m.coords.len();
        let at = modp::generic_point(self.m.params.len());
        let mut rows: Vec<Vec<Fp>> = Vec::new();
        for e in &self.m.elements {
            if e.stiffness.is_none() {
                continue;
            }
            let mut row = vec![Fp::ZERO; n];
            for (v, c) in &e.stretch.terms {
                if let Var::Coord(i) = v {
                    if let (Some(slot), Some(x)) = (row.get_mut(*i), c.eval_fp(&at)) {
                        *slot = slot.add(x);
                    }
                }
            }
            rows.push(row);
        }
        let basis = modp::echelon(rows);
        let free: Vec<usize> = (0..n)
            .filter(|&i| {
                let mut unit = vec![Fp::ZERO; n];
                unit[i] = Fp::ONE;
                !modp::reduce(&basis, &mut unit)
            })
            .collect();
        let Some(&first) = free.first() else {
            return;
        };
        let modes = n - basis.len();
        let names: Vec<String> = free
            .iter()
            .map(|&i| format!("`{}`", self.m.coords[i].name))
            .collect();
        let co = &self.m.coords[first];
        let what = if modes == 1 {
            "a rigid-body mode".to_string()
        } else {
            format!("{modes} rigid-body modes")
        };
        let d = Diagnostic::warning(
            co.loc,
            format!(
                "{} {} no spring path to the road or the ground: the model has {what} (zero natural frequency)",
                names.join(", "),
                if names.len() == 1 { "has" } else { "have" },
            ),
        )
        .note("rigid-body modes are allowed; add a spring or a tyre to hold them if they are not intended");
        self.warnings.push(d);
    }
}

/// Most terms an exact coefficient may have once multiplied out.
const MAX_EXPANDED_TERMS: u64 = 64;

/// An upper bound on the number of terms of `p` multiplied out (saturating).
fn expanded_terms(p: &PExpr) -> u64 {
    match p {
        PExpr::Num(_) | PExpr::Param(_) => 1,
        PExpr::Neg(a) => expanded_terms(a),
        PExpr::Add(a, b) | PExpr::Sub(a, b) => expanded_terms(a).saturating_add(expanded_terms(b)),
        PExpr::Mul(a, b) => expanded_terms(a).saturating_mul(expanded_terms(b)),
        PExpr::Div(a, b) => expanded_terms(a).saturating_mul(expanded_terms(b)),
        PExpr::Pow(a, n) => expanded_terms(a).saturating_pow(n.unsigned_abs()),
    }
}

/// Whether a parameter expression is zero for every parameter value: exactly as a Laurent
/// polynomial, or (when it divides by a sum) exactly in the prime field at a point in
/// general position.
fn pexpr_is_zero(p: &PExpr, n_params: usize) -> bool {
    match p.to_expr() {
        Ok(Some(e)) => e.is_zero(),
        _ => p
            .eval_fp(&modp::generic_point(n_params))
            .is_some_and(Fp::is_zero),
    }
}

fn point_terms(body: &Body, pt: &Point) -> Vec<(Var, PExpr)> {
    let mut t = Vec::new();
    if let Some(h) = body.heave {
        t.push((Var::Coord(h), PExpr::one()));
    }
    if let Some(r) = body.roll {
        t.push((Var::Coord(r), pt.y.clone()));
    }
    if let Some(p) = body.pitch {
        t.push((Var::Coord(p), PExpr::Neg(Box::new(pt.x.clone()))));
    }
    t
}

fn is_plain_number(p: &PExpr) -> bool {
    let mut v = Vec::new();
    p.params(&mut v);
    v.is_empty()
}

fn dim_word(d: Dim) -> &'static str {
    if d == Dim::LENGTH {
        "displacement (m)"
    } else if d == Dim::ONE {
        "rotation (rad)"
    } else {
        "quantity"
    }
}

fn unit_word(d: Dim, stretch: Dim) -> String {
    if stretch == Dim::ONE {
        if d == Dim::ENERGY {
            return "N m/rad".to_string();
        }
        if d == Dim::ENERGY.mul(Dim::TIME) {
            return "N m s/rad".to_string();
        }
    }
    d.spell()
}

fn e_text(e: &ast::Expr) -> String {
    match e {
        ast::Expr::Path(p) => p.text(),
        ast::Expr::Num(r, _) => r.to_string(),
        _ => "expression".to_string(),
    }
}

#[cfg(test)]
mod tests {
    /// The structural checks are exact: a stretch that is tiny but not zero (which a
    /// floating-point test with a tolerance took for zero) is accepted, one that is zero
    /// only symbolically (`x - x b1 h / (h b1)`) is refused, and a rank deficiency that holds
    /// for every parameter value is found whatever the magnitudes.
    #[test]
    fn zero_tests_and_ranks_are_exact() {
        let base = "param m: kg = 1;\nparam k: N/m = 1;\nparam b1: m = 1e-7;\nparam h: m = 3;\nmass x = m;\n";
        let tiny = format!("{base}spring s: (0.0000000000001 * x) = k;\n");
        crate::parse(&tiny, "t.sprung").expect("a tiny stretch is not zero");
        let zero = format!("{base}spring t: (x - x * b1 * h / (h * b1)) = k;\n");
        let e = crate::parse(&zero, "t.sprung").unwrap_err().render();
        assert!(e.contains("t.sprung:6:8"), "{e}");
        assert!(e.contains("identically zero"), "{e}");
        // A body with heave and pitch on one spring at a point with a lever arm of 1e-7:
        // one combination held, one rigid-body mode, however small the arm.
        let body = "param m: kg = 1;\nparam i: kg*m^2 = 1;\nparam k: N/m = 1;\nparam a: m = 1e-7;\nbody b {\n    mass m;\n    heave z;\n    pitch p, inertia i;\n    point f at (a, 0);\n    point r at (-a, 0);\n}\n";
        let one = format!("{body}spring s: b.f -- ground = k;\n");
        let m = crate::parse(&one, "t.sprung").unwrap();
        assert!(
            m.warnings
                .iter()
                .any(|w| w.message.contains("rigid-body mode")),
            "{:?}",
            m.warnings
        );
        let two = format!("{body}spring s: b.f -- ground = k;\nspring t: b.r -- ground = k;\n");
        let m = crate::parse(&two, "t.sprung").unwrap();
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }
}
