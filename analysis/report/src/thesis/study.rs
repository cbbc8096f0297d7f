//! The report's parameter studies as data: a grid over two parameters ([`GridStudy`])
//! and parameters varied one at a time ([`OneAtATime`]), each declared by its
//! parameters (with the factors of the model's own value they take), the figures to
//! compute ([`Measure`]) and the tables and overlays to draw; the runners here compute
//! every figure before a table, a chart or a claim reads it, and the results are read
//! back by name (a parameter and a [`Measure`]), never by position.

#[allow(clippy::wildcard_imports)]
use super::*;

/// A figure of a model at one set of parameter values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Measure {
    /// Frequency (Hz) of the mode in which a coordinate holds the largest share of the
    /// kinetic energy ([`Study::mode_of`]).
    ModeFreq(&'static str),
    /// The damping ratio of that mode.
    ModeDamping(&'static str),
    /// A step metric of an output after a [`STEP`] step of the study's road inputs
    /// (`NaN` when undefined).
    Step(&'static str, Metric),
    /// Largest `|y|` of an output over a road run.
    Peak(&'static RoadCase, &'static str),
    /// r.m.s. of an output over a road run.
    Rms(&'static RoadCase, &'static str),
}

/// The figures `measures` of a model at the overrides `set`, in the order declared: the
/// modes computed once per coordinate, the step metrics once per output, each road
/// case run once for all the outputs its measures read (in the order first read).
fn measure_at(
    st: &Study,
    set: &[(&str, f64)],
    inputs: &[&str],
    measures: &[Measure],
    o: &ReportOptions,
) -> R<Vec<f64>> {
    if measures.is_empty() {
        return Ok(Vec::new());
    }
    let (values, l) = st.at(set)?;
    let mut modes: Vec<(&str, (f64, f64))> = Vec::new();
    let mut steps: Vec<(&str, StepInfo)> = Vec::new();
    let mut roads: Vec<(&RoadCase, Vec<&str>)> = Vec::new();
    for m in measures {
        match *m {
            Measure::ModeFreq(c) | Measure::ModeDamping(c) => {
                if !modes.iter().any(|(n, _)| *n == c) {
                    modes.push((c, st.mode_of(set, c)?));
                }
            }
            Measure::Step(out, _) => {
                if !steps.iter().any(|(n, _)| *n == out) {
                    steps.push((out, info(&l, inputs, STEP, out)?));
                }
            }
            Measure::Peak(case, out) | Measure::Rms(case, out) => {
                match roads.iter_mut().find(|(c, _)| *c == case) {
                    Some((_, outs)) if !outs.contains(&out) => outs.push(out),
                    Some(_) => {}
                    None => roads.push((case, vec![out])),
                }
            }
        }
    }
    let runs: Vec<(&RoadCase, Response)> = roads
        .iter()
        .map(|(c, outs)| {
            road_resp(
                st, &values, &l, c.spec, c.speed, c.duration, c.tracks, outs, o,
            )
            .map(|r| (*c, r))
        })
        .collect::<R<_>>()?;
    let mode = |c: &str| modes.iter().find(|(n, _)| *n == c).map(|e| e.1);
    let run = |case: &RoadCase| runs.iter().find(|(c, _)| *c == case).map(|e| &e.1);
    Ok(measures
        .iter()
        .map(|m| match *m {
            Measure::ModeFreq(c) => mode(c).map_or(f64::NAN, |e| e.0),
            Measure::ModeDamping(c) => mode(c).map_or(f64::NAN, |e| e.1),
            Measure::Step(out, metric) => steps
                .iter()
                .find(|(n, _)| *n == out)
                .and_then(|(_, s)| s.get(metric))
                .unwrap_or(f64::NAN),
            Measure::Peak(case, out) => run(case).map_or(f64::NAN, |r| peak(r, out)),
            Measure::Rms(case, out) => run(case).map_or(f64::NAN, |r| rms(r, out)),
        })
        .collect())
}

/// Parameters varied one at a time around the model's values, each over its own factors
/// of the model's value, the others at the model's values.
pub(super) struct OneAtATime {
    /// Each parameter and the factors `(num, den)` of the model's value it takes
    /// ([`Study::around`]).
    pub params: Vec<(&'static str, &'static [(f64, f64)])>,
    /// The road inputs stepped together by [`STEP`] for the step metrics.
    pub inputs: &'static [&'static str],
    /// The figures computed at each value, with their column headings: a parameter's
    /// table has its values, then these columns.
    pub cols: Vec<(&'static str, Measure)>,
}

/// One parameter of a [`OneAtATime`] study, computed.
pub(super) struct Varied {
    /// The parameter.
    pub name: &'static str,
    /// Its unit, as the model writes it.
    pub unit: String,
    /// The values it took.
    pub values: Vec<f64>,
    /// The index of the model's own value among them (the factor 1), if any.
    base: Option<usize>,
    /// At each value, the figures of the study's columns, in their order.
    figures: Vec<Vec<f64>>,
}

/// A [`OneAtATime`] study, computed.
pub(super) struct OneAtATimeRun {
    /// The parameters, in the order declared.
    pub params: Vec<Varied>,
    /// The study's columns.
    cols: Vec<(&'static str, Measure)>,
}

impl OneAtATime {
    /// Computes every figure of the study on `st`.
    pub(super) fn run(&self, st: &Study, o: &ReportOptions) -> R<OneAtATimeRun> {
        let measures: Vec<Measure> = self.cols.iter().map(|(_, m)| *m).collect();
        let params = self
            .params
            .iter()
            .map(|&(name, factors)| {
                let values = st.around(name, factors)?;
                let figures = values
                    .iter()
                    .map(|v| measure_at(st, &[(name, *v)], self.inputs, &measures, o))
                    .collect::<R<_>>()?;
                Ok(Varied {
                    name,
                    unit: st.unit(name),
                    values,
                    base: factors.iter().position(|(n, d)| n == d),
                    figures,
                })
            })
            .collect::<R<_>>()?;
        Ok(OneAtATimeRun {
            params,
            cols: self.cols.clone(),
        })
    }
}

impl OneAtATimeRun {
    fn param(&self, name: &str) -> Option<&Varied> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The values parameter `name` took (empty when the study does not vary it).
    pub(super) fn values(&self, name: &str) -> Vec<f64> {
        self.param(name)
            .map(|p| p.values.clone())
            .unwrap_or_default()
    }

    /// Figure `m` along the values of parameter `name` (empty when the study does not
    /// vary it or does not compute `m`).
    pub(super) fn of(&self, name: &str, m: Measure) -> Vec<f64> {
        let (Some(p), Some(j)) = (self.param(name), self.cols.iter().position(|c| c.1 == m)) else {
            return Vec::new();
        };
        p.figures.iter().map(|f| f[j]).collect()
    }

    /// Figure `m` at the model's own value of parameter `name` (`NaN` when the study
    /// does not take that value or does not compute `m`).
    pub(super) fn at_model(&self, name: &str, m: Measure) -> f64 {
        self.param(name)
            .and_then(|p| p.base)
            .and_then(|i| self.of(name, m).get(i).copied())
            .unwrap_or(f64::NAN)
    }

    /// The table of parameter `name`: its values as the model file writes them (headed
    /// `name (unit)`), then the study's columns to 4 significant digits (`—` undefined);
    /// `None` when the study does not vary it.
    pub(super) fn table(&self, name: &str) -> Option<String> {
        let p = self.param(name)?;
        let first = format!("{} ({})", p.name, p.unit);
        let mut head: Vec<&str> = vec![&first];
        head.extend(self.cols.iter().map(|(h, _)| *h));
        let rows: Vec<Vec<String>> = p
            .values
            .iter()
            .zip(&p.figures)
            .map(|(v, f)| {
                let mut row = vec![num(*v)];
                row.extend(f.iter().map(|x| sig(*x)));
                row
            })
            .collect();
        Some(md_table(&head, &rows))
    }
}

/// A grid over two parameters, each over its own factors of the model's value.
pub(super) struct GridStudy {
    /// The parameter of the rows and its factors `(num, den)` of the model's value.
    pub rows: (&'static str, &'static [(f64, f64)]),
    /// The parameter of the columns and its factors.
    pub cols: (&'static str, &'static [(f64, f64)]),
    /// The road input of the step sweeps (stepped by [`STEP`]).
    pub input: &'static str,
    /// The step sweeps over the grid: each output and the metrics computed at every
    /// combination ([`Measure::Step`] reads them).
    pub sweeps: Vec<(&'static str, Vec<Metric>)>,
    /// The road figures computed at every combination ([`Measure::Peak`],
    /// [`Measure::Rms`]).
    pub roads: Vec<Measure>,
}

/// One axis of a computed grid.
pub(super) struct Axis {
    /// The parameter.
    pub name: &'static str,
    /// Its unit, as the model writes it.
    pub unit: String,
    /// The values it takes.
    pub values: Vec<f64>,
    /// The index of the model's own value among them (the factor 1), if any.
    base: Option<usize>,
}

impl Axis {
    fn new(st: &Study, (name, factors): (&'static str, &[(f64, f64)])) -> R<Axis> {
        Ok(Axis {
            name,
            unit: st.unit(name),
            values: st.around(name, factors)?,
            base: factors.iter().position(|(n, d)| n == d),
        })
    }

    /// `first..last`, as the model file writes them.
    pub(super) fn range(&self) -> String {
        format!(
            "{}..{}",
            num(self.values.first().copied().unwrap_or(f64::NAN)),
            num(self.values.last().copied().unwrap_or(f64::NAN))
        )
    }
}

/// A [`GridStudy`], computed.
pub(super) struct GridRun {
    /// The rows' parameter and values.
    pub rows: Axis,
    /// The columns' parameter and values.
    pub cols: Axis,
    /// The step sweeps, in the order declared.
    sweeps: Vec<sweep::SweepResult>,
    /// Each road figure at every combination, row-major.
    roads: Vec<(Measure, Vec<f64>)>,
}

impl GridStudy {
    /// Computes every figure of the grid on `st`.
    pub(super) fn run(&self, st: &Study, o: &ReportOptions) -> R<GridRun> {
        let (rows, cols) = (Axis::new(st, self.rows)?, Axis::new(st, self.cols)?);
        let sweeps = self
            .sweeps
            .iter()
            .map(|(out, metrics)| {
                let spec = SweepSpec {
                    linearised: false,
                    vary: [&rows, &cols]
                        .map(|a| Vary {
                            name: a.name.into(),
                            values: a.values.clone(),
                        })
                        .to_vec(),
                    base: vec![],
                    metrics: metrics.clone(),
                    input: self.input.into(),
                    output: (*out).into(),
                    options: StepOptions {
                        amplitude: STEP,
                        ..StepOptions::default()
                    },
                };
                sweep::sweep(&st.model, &spec, None).map_err(ReportError::from)
            })
            .collect::<R<_>>()?;
        let mut cells: Vec<Vec<f64>> = Vec::new();
        for r in &rows.values {
            for c in &cols.values {
                cells.push(measure_at(
                    st,
                    &[(rows.name, *r), (cols.name, *c)],
                    &[self.input],
                    &self.roads,
                    o,
                )?);
            }
        }
        let roads = self
            .roads
            .iter()
            .enumerate()
            .map(|(j, m)| (*m, cells.iter().map(|f| f[j]).collect()))
            .collect();
        Ok(GridRun {
            rows,
            cols,
            sweeps,
            roads,
        })
    }
}

impl GridRun {
    /// The step sweep of an output (the first declared for it).
    pub(super) fn sweep(&self, output: &str) -> Option<&sweep::SweepResult> {
        self.sweeps.iter().find(|s| s.output == output)
    }

    /// Figure `m` at every combination, row-major (`None` where undefined or not
    /// computed).
    fn cells(&self, m: Measure) -> Vec<Option<f64>> {
        let n = self.rows.values.len() * self.cols.values.len();
        let found = match m {
            Measure::Step(out, metric) => self
                .sweeps
                .iter()
                .filter(|s| s.output == out)
                .find_map(|s| s.column(metric)),
            _ => self
                .roads
                .iter()
                .find(|(x, _)| *x == m)
                .map(|(_, v)| v.iter().map(|x| Some(*x)).collect()),
        };
        found.unwrap_or_else(|| vec![None; n])
    }

    /// The grid of figure `m`: the rows' values down, the columns' across, the
    /// parameters and their units in the corner (`ms \ mu (kg)`).
    pub(super) fn table(&self, m: Measure) -> String {
        let cells = self.cells(m);
        let nc = self.cols.values.len();
        let (r, c) = (&self.rows, &self.cols);
        let corner = if r.unit == c.unit {
            format!("{} \\ {} ({})", r.name, c.name, r.unit)
        } else {
            format!("{} ({}) \\ {} ({})", r.name, r.unit, c.name, c.unit)
        };
        let mut head: Vec<String> = vec![corner];
        head.extend(self.cols.values.iter().map(|v| num(*v)));
        let rows: Vec<Vec<String>> = self
            .rows
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let mut r = vec![num(*v)];
                r.extend((0..nc).map(|j| opt(cells.get(i * nc + j).copied().flatten())));
                r
            })
            .collect();
        let h: Vec<&str> = head.iter().map(String::as_str).collect();
        md_table(&h, &rows)
    }

    /// Figure `m` along the values of parameter `name`, the other at the model's value
    /// (`NaN` where undefined; empty when `name` is neither axis).
    pub(super) fn along(&self, name: &str, m: Measure) -> Vec<f64> {
        let cells = self.cells(m);
        let nc = self.cols.values.len();
        let at = |i: usize, j: Option<usize>| {
            j.and_then(|j| cells.get(i * nc + j).copied().flatten())
                .unwrap_or(f64::NAN)
        };
        if name == self.rows.name {
            (0..self.rows.values.len())
                .map(|i| at(i, self.cols.base))
                .collect()
        } else if name == self.cols.name {
            (0..nc)
                .map(|j| self.rows.base.map_or(f64::NAN, |i| at(i, Some(j))))
                .collect()
        } else {
            Vec::new()
        }
    }
}

/// Step responses of one output for several values of a parameter (the others at the
/// model's values), in one chart.
pub(super) struct Overlay {
    /// The chart's title.
    pub title: String,
    /// The parameter.
    pub param: &'static str,
    /// Its values, one line each.
    pub values: Vec<f64>,
    /// The road inputs stepped together by [`STEP`].
    pub inputs: &'static [&'static str],
    /// The output drawn.
    pub output: &'static str,
    /// The run, s.
    pub duration: f64,
}

impl Overlay {
    /// The chart: a line `param = value unit` per value, the output (with its unit) over
    /// time.
    pub(super) fn chart(&self, st: &Study, o: &ReportOptions) -> R<Chart> {
        let unit = st.unit(self.param);
        let (_, l) = st.at(&[])?;
        let out_unit = &l.output_units[l.output_index(self.output)?];
        let mut c = Chart::new(
            &self.title,
            "t (s)",
            &format!("{} ({out_unit})", self.output),
        );
        for v in &self.values {
            let (_, lv) = st.at(&[(self.param, *v)])?;
            let r = step_resp(&lv, self.inputs, STEP, &[self.output], self.duration, o.dt)?;
            c = c.line(
                &format!("{} = {} {unit}", self.param, num(*v)),
                &r.t,
                col(&r, self.output),
            );
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn qcm() -> Study {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models"));
        Study::load(dir, "qcm.sprung").unwrap()
    }

    #[test]
    fn one_at_a_time_is_read_by_parameter_and_measure() {
        let st = qcm();
        let o = ReportOptions::new(".", ".");
        let run = OneAtATime {
            params: vec![("ks", &[(1.0, 2.0), (1.0, 1.0), (2.0, 1.0)])],
            inputs: &["y"],
            cols: vec![
                ("body f (Hz)", Measure::ModeFreq("xs")),
                ("peak xs (m)", Measure::Step("xs", Metric::Peak)),
            ],
        }
        .run(&st, &o)
        .unwrap();
        let ks = st.param("ks").unwrap();
        assert_eq!(run.values("ks"), vec![ks / 2.0, ks, 2.0 * ks]);
        let f = run.of("ks", Measure::ModeFreq("xs"));
        assert!(f.len() == 3 && f[0] < f[1] && f[1] < f[2], "{f:?}");
        assert_eq!(
            run.at_model("ks", Measure::ModeFreq("xs")),
            st.mode_of(&[], "xs").unwrap().0
        );
        // Not varied, not computed: nothing, never another column.
        assert!(run.values("cs").is_empty() && run.of("cs", Measure::ModeFreq("xs")).is_empty());
        assert!(run.of("ks", Measure::ModeFreq("xu")).is_empty());
        assert!(run.at_model("ks", Measure::ModeFreq("xu")).is_nan());
        let t = run.table("ks").unwrap();
        assert!(
            t.starts_with("| ks (N/m) | body f (Hz) | peak xs (m) |"),
            "{t}"
        );
        assert!(run.table("cs").is_none());
    }

    #[test]
    fn grid_is_read_along_either_axis_at_the_other_model_value() {
        let st = qcm();
        let o = ReportOptions::new(".", ".");
        let grid = GridStudy {
            rows: ("ms", &[(1.0, 1.0), (2.0, 1.0)]),
            cols: ("mu", &[(2.0, 1.0), (1.0, 1.0), (3.0, 1.0)]),
            input: "y",
            sweeps: vec![("xs", vec![Metric::Peak])],
            roads: vec![],
        }
        .run(&st, &o)
        .unwrap();
        let peak_xs = Measure::Step("xs", Metric::Peak);
        let cells = grid.cells(peak_xs);
        assert_eq!(cells.len(), 6);
        // Over ms at the model's mu (the second column), over mu at the model's ms.
        let over_ms = grid.along("ms", peak_xs);
        assert_eq!(over_ms, vec![cells[1].unwrap(), cells[4].unwrap()]);
        let over_mu = grid.along("mu", peak_xs);
        assert_eq!(
            over_mu,
            cells[..3].iter().map(|c| c.unwrap()).collect::<Vec<_>>()
        );
        assert!(grid.along("ks", peak_xs).is_empty());
        // A figure the grid does not compute: undefined cells, not another figure.
        assert!(grid
            .along("ms", Measure::Step("xu", Metric::Peak))
            .iter()
            .all(|v| v.is_nan()));
        let t = grid.table(peak_xs);
        assert!(t.starts_with("| ms \\ mu (kg) | 100 | 50 | 150 |"), "{t}");
    }
}
