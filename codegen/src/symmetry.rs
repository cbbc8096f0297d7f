//! Mirror symmetries of a derived model, found exactly.
//!
//! A vehicle that is the same on its left and right has equations of motion that do not
//! change when left and right are exchanged: the left and right wheel heave swap, roll
//! changes sign, heave and pitch stay. Formally, a *mirror* is a signed permutation `P`
//! of the coordinates with `P^2 = I`, a signed permutation `Q` of the state-space inputs
//! (roads, road velocities, actuators) with `Q^2 = I`, and an exchange `pi` of base
//! parameters (the left and right half-tracks `b1`, `b2`, say) such that, as exact
//! expressions,
//!
//! ```text
//! P X P^T = pi(X)   for X in M, C, K        P Y Q^T = pi(Y)   for Y in F, G, E
//! ```
//!
//! Whenever the parameter values are unchanged by `pi` (`b1 == b2`), the state matrix then
//! commutes with `diag(P, P)` and so does every function of it: `Phi = e^(A dt)`, `Gamma`
//! and the RK4 step map split into a *symmetric* half (bounce and pitch: the components
//! `x_i + x_j` of mirrored pairs and the coordinates the mirror keeps) and an
//! *antisymmetric* half (roll and warp: `x_i - x_j` and the coordinates it flips), two
//! smaller independent systems. For the full car that halves the work of a discrete step
//! (an 8 x 8 and a 6 x 6 block instead of 14 x 14). [`crate::emit`] emits that split step.
//!
//! The search is exact: candidate maps are pruned by a signature of each entry that no
//! renaming of parameters changes (its coefficients and exponent patterns), the parameter
//! exchange is then inferred from entries that differ in one parameter, and the result is
//! accepted only if every entry of every matrix maps exactly. It is written by hand
//! because it is a small search over this crate's own expression type; no crate offers
//! it. Derived parameters must be left fixed by the exchange (they are only compared as
//! symbols), so a mirror that needs two derived parameters exchanged is not found. Only
//! mirrors of the model as written are kept: the exchanged parameters must have equal
//! values in the file.

use std::collections::BTreeSet;

use model_dsl::{Model, ParamKind, Rational};

use crate::expr::Expr;
use crate::lagrange::{Derivation, SymMatrix};

/// The image of one item under a signed involution: `(index, sign)`, `sign` is `1` or `-1`.
pub type Image = (usize, i8);

/// A mirror symmetry of a model (see the module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mirror {
    /// The image of each coordinate.
    pub coords: Vec<Image>,
    /// The image of each state-space input (roads, road velocities, actuators).
    pub inputs: Vec<Image>,
    /// The base parameters exchanged, `(i, j)` with `i < j`; the mirror holds for values
    /// with `p_i == p_j` for each pair.
    pub params: Vec<(usize, usize)>,
}

/// One component of a split: `x[i] + w x[j]` (just `x[i]` when `i == j`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Orbit {
    /// The first item.
    pub i: usize,
    /// The second item (equal to `i` for an item the mirror keeps or flips).
    pub j: usize,
    /// The weight of the second item, `1` or `-1`.
    pub w: i8,
}

/// The symmetric and antisymmetric components of a signed involution.
pub fn orbits(map: &[Image]) -> (Vec<Orbit>, Vec<Orbit>) {
    let (mut sym, mut anti) = (Vec::new(), Vec::new());
    for (i, &(j, s)) in map.iter().enumerate() {
        if j == i {
            let o = Orbit { i, j: i, w: 1 };
            if s > 0 {
                sym.push(o);
            } else {
                anti.push(o);
            }
        } else if i < j {
            sym.push(Orbit { i, j, w: s });
            anti.push(Orbit { i, j, w: -s });
        }
    }
    (sym, anti)
}

impl Mirror {
    /// The best mirror of a derived model (the one with the smallest halves), or `None`
    /// when it has none besides the identity.
    pub fn find(model: &Model, d: &Derivation) -> Option<Mirror> {
        Search::new(model, d).run()
    }

    /// The symmetric and antisymmetric components of the state `[q; q']`.
    pub fn state_orbits(&self) -> (Vec<Orbit>, Vec<Orbit>) {
        let n = self.coords.len();
        let map: Vec<Image> = (0..2 * n)
            .map(|s| {
                let (j, sg) = self.coords[s % n];
                (j + n * (s / n), sg)
            })
            .collect();
        orbits(&map)
    }

    /// The symmetric and antisymmetric components of the input vector.
    pub fn input_orbits(&self) -> (Vec<Orbit>, Vec<Orbit>) {
        orbits(&self.inputs)
    }

    /// A one-line description for people, e.g.
    /// `x1 <-> x2, x3 <-> x4, phi -> -phi; y1 <-> y2, y3 <-> y4; when b1 = b2`.
    pub fn describe(&self, d: &Derivation) -> String {
        let part = |map: &[Image], names: &[String]| {
            let mut v = Vec::new();
            for (i, &(j, s)) in map.iter().enumerate() {
                let sign = if s < 0 { "-" } else { "" };
                if i == j && s < 0 {
                    v.push(format!("{} -> -{}", names[i], names[i]));
                } else if i < j {
                    v.push(format!("{} <-> {sign}{}", names[i], names[j]));
                }
            }
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        let mut s = format!(
            "{}; inputs {}",
            part(&self.coords, &d.coords),
            part(&self.inputs, &d.inputs())
        );
        if !self.params.is_empty() {
            let eqs: Vec<String> = self
                .params
                .iter()
                .map(|&(i, j)| format!("{} = {}", d.params[i], d.params[j]))
                .collect();
            s.push_str(&format!("; when {}", eqs.join(", ")));
        }
        s
    }
}

/// A signature of an expression that no renaming of parameters changes: its sorted
/// `(coefficient, sorted exponents)` pairs.
type Sig = Vec<(Rational, Vec<i16>)>;

fn sig(e: &Expr, sign: i8) -> Sig {
    let mut v: Sig = e
        .terms()
        .iter()
        .map(|(m, c)| {
            let mut ex: Vec<i16> = m.iter().map(|&(_, x)| x).collect();
            ex.sort_unstable();
            let c = if sign < 0 {
                c.checked_neg().unwrap_or(*c)
            } else {
                *c
            };
            (c, ex)
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
    v
}

/// The signatures of a matrix's entries, with both signs.
struct Sigs {
    cols: usize,
    plus: Vec<Sig>,
    minus: Vec<Sig>,
}

impl Sigs {
    fn new(m: &SymMatrix) -> Sigs {
        Sigs {
            cols: m.cols,
            plus: m.data.iter().map(|e| sig(e, 1)).collect(),
            minus: m.data.iter().map(|e| sig(e, -1)).collect(),
        }
    }

    /// Whether entry `(i, k)` times `s` can map to entry `(pi, pk)`.
    fn fits(&self, i: usize, k: usize, s: i8, pi: usize, pk: usize) -> bool {
        let a = if s < 0 { &self.minus } else { &self.plus };
        a[i * self.cols + k] == self.plus[pi * self.cols + pk]
    }
}

/// Search budget: nodes of the backtracking over coordinates and inputs together.
const BUDGET: usize = 200_000;

struct Search<'a> {
    model: &'a Model,
    d: &'a Derivation,
    n: usize,
    square: [Sigs; 3],
    roads: [Sigs; 2],
    act: Sigs,
    nodes: usize,
    best: Option<(usize, Mirror)>,
}

impl<'a> Search<'a> {
    fn new(model: &'a Model, d: &'a Derivation) -> Search<'a> {
        Search {
            model,
            d,
            n: d.coords.len(),
            square: [Sigs::new(&d.m), Sigs::new(&d.c), Sigs::new(&d.k)],
            roads: [Sigs::new(&d.f), Sigs::new(&d.g)],
            act: Sigs::new(&d.e),
            nodes: 0,
            best: None,
        }
    }

    fn run(mut self) -> Option<Mirror> {
        let mut map = vec![None; self.n];
        self.coords(&mut map, 0);
        self.best.map(|(_, m)| m)
    }

    /// Whether coordinate `i`'s image fits every assigned coordinate's.
    fn coord_fits(&self, map: &[Option<Image>], i: usize) -> bool {
        let Some((pi, si)) = map[i] else { return true };
        map.iter().enumerate().all(|(k, mk)| match mk {
            None => true,
            Some((pk, sk)) => self
                .square
                .iter()
                .all(|s| s.fits(i, k, si * sk, pi, *pk) && s.fits(k, i, si * sk, *pk, pi)),
        })
    }

    fn coords(&mut self, map: &mut Vec<Option<Image>>, i: usize) {
        if self.nodes >= BUDGET {
            return;
        }
        self.nodes += 1;
        if i == self.n {
            let cmap: Vec<Image> = map.iter().map(|m| m.unwrap_or((0, 1))).collect();
            self.with_coords(&cmap);
            return;
        }
        if map[i].is_some() {
            self.coords(map, i + 1);
            return;
        }
        let mut cands: Vec<Image> = vec![(i, 1), (i, -1)];
        for j in i + 1..self.n {
            if map[j].is_none() {
                cands.push((j, 1));
                cands.push((j, -1));
            }
        }
        for (j, s) in cands {
            map[i] = Some((j, s));
            map[j] = Some((i, s));
            if self.coord_fits(map, i) && self.coord_fits(map, j) {
                self.coords(map, i + 1);
            }
            map[i] = None;
            map[j] = None;
        }
    }

    /// Given the coordinates' images, the roads' and actuators', then the parameters'.
    fn with_coords(&mut self, cmap: &[Image]) {
        let nr = self.d.roads.len();
        let na = self.d.actuators.len();
        let mut rmap = vec![None; nr];
        let mut roads = Vec::new();
        self.columns(cmap, &mut rmap, 0, true, &mut roads);
        for r in roads {
            let mut amap = vec![None; na];
            let mut acts = Vec::new();
            self.columns(cmap, &mut amap, 0, false, &mut acts);
            for a in acts {
                self.finish(cmap, &r, &a);
            }
        }
    }

    /// Every signed involution of the road (`roads`) or actuator columns that fits the
    /// coordinates' images; at most a few, since columns rarely repeat.
    fn columns(
        &mut self,
        cmap: &[Image],
        map: &mut Vec<Option<Image>>,
        j: usize,
        roads: bool,
        out: &mut Vec<Vec<Image>>,
    ) {
        if self.nodes >= BUDGET || out.len() >= 4 {
            return;
        }
        self.nodes += 1;
        if j == map.len() {
            out.push(map.iter().map(|m| m.unwrap_or((0, 1))).collect());
            return;
        }
        if map[j].is_some() {
            self.columns(cmap, map, j + 1, roads, out);
            return;
        }
        let mut cands: Vec<Image> = vec![(j, 1), (j, -1)];
        for k in j + 1..map.len() {
            if map[k].is_none() {
                cands.push((k, 1));
                cands.push((k, -1));
            }
        }
        for (k, t) in cands {
            let fits = |col: usize, img: usize| {
                (0..self.n).all(|i| {
                    let (pi, si) = cmap[i];
                    if roads {
                        self.roads.iter().all(|s| s.fits(i, col, si * t, pi, img))
                    } else {
                        self.act.fits(i, col, si * t, pi, img)
                    }
                })
            };
            if fits(j, k) && fits(k, j) {
                map[j] = Some((k, t));
                map[k] = Some((j, t));
                self.columns(cmap, map, j + 1, roads, out);
                map[j] = None;
                map[k] = None;
            }
        }
    }

    /// Infers the parameter exchange, verifies everything exactly, and keeps the mirror
    /// if it is the best so far.
    fn finish(&mut self, cmap: &[Image], rmap: &[Image], amap: &[Image]) {
        let n = self.n;
        let (sym, anti) = orbits(cmap);
        if sym.is_empty() || anti.is_empty() {
            return; // the identity, or minus it: no split.
        }
        // The state-space inputs: roads, then the road velocities of `vel_inputs`, then
        // the actuators; a velocity input must map to a velocity input.
        let vel = &self.d.vel_inputs;
        let mut inputs: Vec<Image> = rmap.to_vec();
        for &r in vel {
            let (img, t) = rmap[r];
            let Some(x) = vel.iter().position(|&v| v == img) else {
                return;
            };
            inputs.push((rmap.len() + x, t));
        }
        let base = rmap.len() + vel.len();
        inputs.extend(amap.iter().map(|&(k, t)| (base + k, t)));
        // Pairs of entries that must map onto each other: (entry, sign, image).
        let mut pairs: Vec<(&Expr, i8, &Expr)> = Vec::new();
        for (i, &(pi, si)) in cmap.iter().enumerate() {
            for (k, &(pk, sk)) in cmap.iter().enumerate() {
                for m in [&self.d.m, &self.d.c, &self.d.k] {
                    pairs.push((m.get(i, k), si * sk, m.get(pi, pk)));
                }
            }
            for (j, &(pj, t)) in rmap.iter().enumerate() {
                for m in [&self.d.f, &self.d.g] {
                    pairs.push((m.get(i, j), si * t, m.get(pi, pj)));
                }
            }
            for (j, &(pj, t)) in amap.iter().enumerate() {
                pairs.push((self.d.e.get(i, j), si * t, self.d.e.get(pi, pj)));
            }
        }
        let Some(params) = self.exchange(&pairs) else {
            return;
        };
        // Only mirrors of the model as written: the exchanged parameters have equal
        // values in the file (a front-rear exchange of a car with a1 != a2 is no use).
        let v = self.model.defaults();
        if params.iter().any(|&(i, j)| v.get(i) != v.get(j)) {
            return;
        }
        let (ss, sa) = (2 * sym.len(), 2 * anti.len());
        let (is, ia) = orbits(&inputs);
        let cost = ss * (ss + is.len()) + sa * (sa + ia.len());
        let _ = n;
        if self.best.as_ref().is_none_or(|(c, _)| cost < *c) {
            self.best = Some((
                cost,
                Mirror {
                    coords: cmap.to_vec(),
                    inputs,
                    params,
                },
            ));
        }
    }

    /// The exchange of base parameters under which every pair maps exactly, inferred
    /// from pairs that differ in one parameter on each side.
    fn exchange(&self, pairs: &[(&Expr, i8, &Expr)]) -> Option<Vec<(usize, usize)>> {
        let np = self.model.params.len();
        let mut perm: Vec<usize> = (0..np).collect();
        let is_base = |p: usize| matches!(self.model.params[p].kind, ParamKind::Base { .. });
        loop {
            let mut changed = false;
            for &(a, s, b) in pairs {
                let ra = rename(a, &perm, s)?;
                if ra == *b {
                    continue;
                }
                let pa: BTreeSet<usize> = ra.params().into_iter().collect();
                let pb: BTreeSet<usize> = b.params().into_iter().collect();
                let da: Vec<usize> = pa.difference(&pb).copied().collect();
                let db: Vec<usize> = pb.difference(&pa).copied().collect();
                let ([x], [y]) = (da.as_slice(), db.as_slice()) else {
                    continue; // decided by other pairs, or never: verified below.
                };
                let (x, y) = (*x, *y);
                // `x` stands in the renamed entry: it is the image of `perm^-1(x)`.
                let src = perm.iter().position(|&p| p == x)?;
                if src != x || perm[y] != y || !is_base(x) || !is_base(y) {
                    return None; // already mapped, or a derived parameter.
                }
                perm[x] = y;
                perm[y] = x;
                changed = true;
            }
            if !changed {
                break;
            }
        }
        for &(a, s, b) in pairs {
            if rename(a, &perm, s)? != *b {
                return None;
            }
        }
        Some(
            (0..np)
                .filter(|&i| perm[i] > i)
                .map(|i| (i, perm[i]))
                .collect(),
        )
    }
}

/// `s * e` with every parameter `p` renamed to `perm[p]`.
fn rename(e: &Expr, perm: &[usize], s: i8) -> Option<Expr> {
    let mut out = Expr::zero();
    for (m, c) in e.terms() {
        let c = if s < 0 { c.checked_neg()? } else { *c };
        let mut t = Expr::constant(c);
        for &(p, x) in m.iter() {
            let q = *perm.get(usize::from(p))?;
            let f = Expr::param(q).ok()?.pow(i32::from(x)).ok()??;
            t = t.mul(&f).ok()?;
        }
        out = out.add(&t).ok()?;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn derive(src: &str) -> (Model, Derivation) {
        let m = model_dsl::parse(src, "t.sprung").expect("model");
        let d = Derivation::new(&m).expect("derivation");
        (m, d)
    }

    fn file(name: &str) -> String {
        std::fs::read_to_string(format!(
            "{}/../models/{name}.sprung",
            env!("CARGO_MANIFEST_DIR")
        ))
        .expect("model file")
    }

    #[test]
    fn full_car_mirror_exchanges_left_and_right() {
        let (m, d) = derive(&file("fcm"));
        let mirror = Mirror::find(&m, &d).expect("a mirror");
        assert_eq!(
            mirror.describe(&d),
            "phi -> -phi, x1 <-> x2, x3 <-> x4; inputs y1 <-> y2, y3 <-> y4; when b1 = b2"
        );
        let (s, a) = mirror.state_orbits();
        assert_eq!((s.len(), a.len()), (8, 6));
        let (us, ua) = mirror.input_orbits();
        assert_eq!((us.len(), ua.len()), (2, 2));
    }

    #[test]
    fn every_symmetric_thesis_variant_has_a_mirror_and_the_rest_none() {
        for (name, has) in [
            ("qcm", false),
            ("qcm-active", false),
            ("qcm-tyre-damping", false),
            ("bcm", false),
            ("bcm-front-reference", false),
            ("hcm", true),
            ("hcm-simple-bar", true),
            ("fcm", true),
            ("fcm-two-bars", true),
            ("fcm-no-bar", true),
        ] {
            let (m, d) = derive(&file(name));
            assert_eq!(Mirror::find(&m, &d).is_some(), has, "{name}");
        }
    }

    /// The mirror's defining identities hold numerically at values with `b1 == b2`, and
    /// fail at values without: the search found a true symmetry, not a near one.
    #[test]
    fn the_mirror_maps_every_matrix_at_symmetric_values() {
        let (m, d) = derive(&file("fcm-two-bars"));
        let mirror = Mirror::find(&m, &d).expect("a mirror");
        // Every base parameter moved off its default, then the exchanged ones made equal.
        let defaults = m.defaults();
        let mut set: Vec<(String, f64)> = m
            .params
            .iter()
            .enumerate()
            .filter(|(_, p)| matches!(p.kind, ParamKind::Base { .. }))
            .map(|(k, p)| (p.name.clone(), defaults[k] * (1.0 + 0.01 * k as f64)))
            .collect();
        for &(i, j) in &mirror.params {
            let vi = set
                .iter()
                .find(|(n, _)| *n == m.params[i].name)
                .expect("base")
                .1;
            for s in set.iter_mut().filter(|(n, _)| *n == m.params[j].name) {
                s.1 = vi;
            }
        }
        let v = m.values_with(&set).expect("values");
        let n = d.coords.len();
        let p = nalgebra::DMatrix::from_fn(n, n, |i, k| {
            let (pi, s) = mirror.coords[i];
            if pi == k {
                f64::from(s)
            } else {
                0.0
            }
        });
        for x in [&d.m, &d.c, &d.k] {
            let x = x.eval(&v);
            let y = &p * &x * p.transpose();
            assert!((y - &x).amax() <= 1e-9 * x.amax(), "P X P^T = X");
        }
        // And it fails once b1 != b2: the exchange is needed.
        let v2 = m
            .values_with(&[(m.params[mirror.params[0].1].name.clone(), 0.5)])
            .expect("values");
        let k = d.k.eval(&v2);
        assert!((&p * &k * p.transpose() - &k).amax() > 1e-3 * k.amax());
    }
    #[test]
    fn an_asymmetric_spring_breaks_the_mirror() {
        let sym = "model t;
            param m: kg = 500; param I: kg*m^2 = 100; param b: m = 0.7;
            param k: N/m = 20000; param k2: N/m = 25000;
            body s { mass m; heave z; roll phi, inertia I; point l at (0, b); point r at (0, -b); }
            road yl at (0, b); road yr at (0, -b);
            spring sl: s.l -- yl = k;
            spring sr: s.r -- yr = K;";
        let (m, d) = derive(&sym.replace("= K;", "= k;"));
        let mirror = Mirror::find(&m, &d).expect("a mirror");
        assert_eq!(mirror.describe(&d), "phi -> -phi; inputs yl <-> yr");
        // A second stiffness symbol: the mirror holds when the two are equal, so it is
        // kept when the file's values are, and refused when they are not.
        let (m, d) = derive(&sym.replace("= K;", "= k2;").replace("25000", "20000"));
        let mirror = Mirror::find(&m, &d).expect("a mirror");
        assert_eq!(
            mirror.describe(&d),
            "phi -> -phi; inputs yl <-> yr; when k = k2"
        );
        let (m, d) = derive(&sym.replace("= K;", "= k2;"));
        assert_eq!(Mirror::find(&m, &d), None);
        // Twice the stiffness on one side: no exchange of parameters can mend it.
        let (m, d) = derive(&sym.replace("= K;", "= 2*k;"));
        assert_eq!(Mirror::find(&m, &d), None);
    }

    #[test]
    fn orbits_of_a_signed_involution() {
        let (s, a) = orbits(&[(0, 1), (1, -1), (3, 1), (2, 1), (4, 1)]);
        assert_eq!(
            s,
            vec![
                Orbit { i: 0, j: 0, w: 1 },
                Orbit { i: 2, j: 3, w: 1 },
                Orbit { i: 4, j: 4, w: 1 }
            ]
        );
        assert_eq!(
            a,
            vec![Orbit { i: 1, j: 1, w: 1 }, Orbit { i: 2, j: 3, w: -1 }]
        );
    }
}
