//! `modelDescription.xml` for FMI 3.0 and 2.0.
//!
//! # Characters XML cannot carry
//! XML 1.0 forbids U+0000 to U+0008, U+000B, U+000C, U+000E to U+001F, U+FFFE and U+FFFF
//! anywhere in a document, even written as character references (lone surrogates cannot
//! occur in a Rust string), and discourages the C1 controls U+007F to U+009F. A doc comment
//! that holds one (a stray control character, mojibake) is **refused** at export by
//! [`check_text`], with a located error at the character in the model file
//! (`file:line:col`), rather than replaced by U+FFFD with a warning: the description is the
//! user's text, a silent change would ship an FMU whose documentation differs from the file,
//! and the fix is one character in the file. The C1 range is refused too: some importers
//! reject it, and in a doc comment it is never meant. [`escape`] still writes U+FFFD for
//! such a character (never an invalid document), for text that did not come through
//! `check_text`.

use std::fmt::Write;

use crate::layout::{Layout, Role};
use crate::Fmi;

/// Whether XML 1.0 forbids `c` in a document (`Char` excludes it) or this export refuses
/// it as a C1 control (U+007F to U+009F). Tab, line feed and carriage return are allowed.
pub fn forbidden(c: char) -> bool {
    matches!(
        c,
        '\u{0}'..='\u{8}' | '\u{b}' | '\u{c}' | '\u{e}'..='\u{1f}' | '\u{7f}'..='\u{9f}' | '\u{fffe}' | '\u{ffff}'
    )
}

/// Text escaped for an XML attribute value; a [`forbidden`] character becomes U+FFFD.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' | '\t' => out.push(' '),
            c if forbidden(c) => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

/// Refuses a model whose exported text (its doc, and the docs of its base parameters,
/// roads, actuators, outputs and coordinates: the descriptions of `modelDescription.xml`)
/// holds a [`forbidden`] character: every such doc, one error each, at the character in the
/// model file.
///
/// # Errors
/// The located diagnostics, rendered.
pub fn check_text(model: &sprung_dsl::Model) -> Result<(), String> {
    use sprung_dsl::{Diagnostic, Diagnostics, Loc, ParamKind};
    let mut docs: Vec<(String, &str, Option<Loc>)> =
        vec![(format!("model `{}`", model.name), model.doc.as_str(), None)];
    for p in &model.params {
        if matches!(p.kind, ParamKind::Base { .. }) {
            docs.push((format!("parameter `{}`", p.name), &p.doc, Some(p.loc)));
        }
    }
    for r in &model.roads {
        docs.push((format!("road `{}`", r.name), &r.doc, Some(r.loc)));
    }
    for &e in &model.actuators() {
        let el = &model.elements[e];
        docs.push((format!("actuator `{}`", el.name), &el.doc, Some(el.loc)));
    }
    for o in &model.outputs {
        docs.push((format!("output `{}`", o.name), &o.doc, Some(o.loc)));
    }
    for c in &model.coords {
        docs.push((format!("coordinate `{}`", c.name), &c.doc, Some(c.loc)));
    }
    let mut diags = Diagnostics::new(&model.file, &model.source);
    for (what, doc, at) in docs {
        let Some(c) = doc.chars().find(|&c| forbidden(c)) else {
            continue;
        };
        let loc = locate(&model.source, c, at).or(at);
        let message = format!(
            "the doc comment of {what} holds the character U+{:04X}, which XML 1.0 does not allow in modelDescription.xml; expected printable text (remove the character)",
            c as u32
        );
        diags.push(match loc {
            Some(l) => Diagnostic::error(l, message),
            None => Diagnostic::global(message),
        });
    }
    if diags.has_errors() {
        Err(diags.to_string())
    } else {
        Ok(())
    }
}

/// Where character `c` of a doc comment is in `source`: on the last line before the
/// declaration at `at` that holds it (doc comments precede what they document), or on the
/// first line that holds it for the model's own doc (`at` is `None`).
fn locate(source: &str, c: char, at: Option<sprung_dsl::Loc>) -> Option<sprung_dsl::Loc> {
    let found = |(i, line): (usize, &str)| {
        let col = line.chars().position(|x| x == c)?;
        Some(sprung_dsl::Loc {
            line: u32::try_from(i + 1).ok()?,
            col: u32::try_from(col + 1).ok()?,
            len: 1,
        })
    };
    let lines = source.lines().enumerate();
    match at {
        None => lines.filter_map(found).next(),
        Some(at) => {
            let before: Vec<(usize, &str)> = lines
                .take(usize::try_from(at.line).ok()?.saturating_sub(1))
                .collect();
            before.into_iter().rev().find_map(found)
        }
    }
}

/// Exponents of kg, m, s and rad of a unit as sprung spells it (`N s/m`, `kg m^2`,
/// `rad/s^2`, `N*m/rad`), `None` for a symbol it does not know.
pub fn base_unit(unit: &str) -> Option<[i32; 4]> {
    let mut e = [0i32; 4];
    let (num, den) = match unit.split_once('/') {
        Some((n, d)) => (n, d),
        None => (unit, ""),
    };
    for (part, sign) in [(num, 1), (den, -1)] {
        for tok in part.split([' ', '*']).filter(|t| !t.is_empty()) {
            let (sym, pow) = match tok.split_once('^') {
                Some((s, p)) => (s, p.parse::<i32>().ok()?),
                None => (tok, 1),
            };
            if sym == "1" {
                continue;
            }
            if sym == "rad" {
                e[3] += sign * pow;
                continue;
            }
            let d = sprung_dsl::units::symbol(sym)?;
            e[0] += sign * pow * i32::from(d.kg);
            e[1] += sign * pow * i32::from(d.m);
            e[2] += sign * pow * i32::from(d.s);
        }
    }
    Some(e)
}

/// `<UnitDefinitions>` of every unit the variables use.
fn units(l: &Layout, out: &mut String) {
    let mut names: Vec<&str> = l
        .variables
        .iter()
        .map(|v| v.unit.as_str())
        .filter(|u| !u.is_empty())
        .collect();
    names.sort_unstable();
    names.dedup();
    if names.is_empty() {
        return;
    }
    out.push_str("  <UnitDefinitions>\n");
    for u in names {
        let _ = write!(out, "    <Unit name=\"{}\">", escape(u));
        if let Some(e) = base_unit(u) {
            out.push_str("<BaseUnit");
            for (k, name) in e.iter().zip(["kg", "m", "s", "rad"]) {
                if *k != 0 {
                    let _ = write!(out, " {name}=\"{k}\"");
                }
            }
            out.push_str("/>");
        }
        out.push_str("</Unit>\n");
    }
    out.push_str("  </UnitDefinitions>\n");
}

/// The one category the glue logs in: every refused call.
const LOG_CATEGORIES: &str = "  <LogCategories>\n    <Category name=\"logStatusError\" description=\"Refused calls: the function, the value, and what was expected\"/>\n  </LogCategories>\n";

/// Space-separated numbers.
fn list(v: &[u32], offset: u32) -> String {
    v.iter()
        .map(|x| (x + offset).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A float literal that parses back to the same value.
fn real(x: f64) -> String {
    format!("{x:?}")
}

fn description_attr(d: &str) -> String {
    let d = d.trim();
    if d.is_empty() {
        String::new()
    } else {
        format!(" description=\"{}\"", escape(d))
    }
}

/// The model description of `l` for `fmi`, with its instantiation token (GUID).
pub fn model_description(l: &Layout, fmi: Fmi, token: &str, sample_time: f64) -> String {
    match fmi {
        Fmi::V3 => fmi3(l, token, sample_time),
        Fmi::V2 => fmi2(l, token, sample_time),
    }
}

fn header(l: &Layout, version: &str, token_attr: &str, token: &str, extra: &str) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"{version}\" modelName=\"{}\" {token_attr}=\"{}\"{} generationTool=\"sprung {}\" variableNamingConvention=\"flat\"{extra}>",
        escape(&l.name),
        escape(token),
        description_attr(&l.doc),
        env!("CARGO_PKG_VERSION"),
    );
    s
}

fn fmi3(l: &Layout, token: &str, dt: f64) -> String {
    let id = escape(&l.name);
    let mut s = header(l, "3.0", "instantiationToken", token, "");
    let dd = !l.nonlinear;
    let _ = writeln!(
        s,
        "  <ModelExchange modelIdentifier=\"{id}\" needsCompletedIntegratorStep=\"false\" providesDirectionalDerivatives=\"{dd}\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\"/>"
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"true\" providesDirectionalDerivatives=\"{dd}\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\"/>"
    );
    units(l, &mut s);
    s.push_str(LOG_CATEGORIES);
    let _ = writeln!(
        s,
        "  <DefaultExperiment startTime=\"0\" stepSize=\"{}\"/>",
        real(dt)
    );
    s.push_str("  <ModelVariables>\n");
    for (vr, v) in l.variables.iter().enumerate() {
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" unit=\"{}\"", escape(&v.unit))
        };
        let what = match &v.role {
            Role::Time => "causality=\"independent\" variability=\"continuous\"".to_string(),
            Role::Parameter(x) => format!(
                "causality=\"parameter\" variability=\"tunable\" start=\"{}\"",
                real(*x)
            ),
            Role::Input => "causality=\"input\" start=\"0.0\"".to_string(),
            Role::Output(_) => "causality=\"output\"".to_string(),
            Role::State => "causality=\"local\" initial=\"exact\" start=\"0.0\"".to_string(),
            Role::Derivative(state, _) => format!("causality=\"local\" derivative=\"{state}\""),
            Role::RoadRate(_) => "causality=\"input\" start=\"0.0\"".to_string(),
            Role::Switch => "causality=\"local\" variability=\"continuous\"".to_string(),
        };
        let _ = writeln!(
            s,
            "    <Float64 name=\"{}\" valueReference=\"{vr}\"{} {what}{unit}/>",
            escape(&v.name),
            description_attr(&v.description)
        );
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    for (vr, v) in l.variables.iter().enumerate() {
        if let Role::Output(dep) = &v.role {
            let _ = writeln!(
                s,
                "    <Output valueReference=\"{vr}\" dependencies=\"{}\"/>",
                list(dep, 0)
            );
        }
    }
    for (vr, v) in l.variables.iter().enumerate() {
        if let Role::Derivative(_, dep) = &v.role {
            let _ = writeln!(
                s,
                "    <ContinuousStateDerivative valueReference=\"{vr}\" dependencies=\"{}\"/>",
                list(dep, 0)
            );
        }
    }
    for (vr, dep) in &l.initial {
        let _ = writeln!(
            s,
            "    <InitialUnknown valueReference=\"{vr}\" dependencies=\"{}\"/>",
            list(dep, 0)
        );
    }
    // A switching function reads its element's compression and rate: declared, like every
    // row of a nonlinear model, to depend on every state and input.
    let knowns: Vec<u32> = l
        .of_role(|r| matches!(r, Role::State | Role::Input | Role::RoadRate(_)))
        .map(|(vr, _)| vr)
        .collect();
    for (vr, _) in l.of_role(|r| matches!(r, Role::Switch)) {
        let _ = writeln!(
            s,
            "    <EventIndicator valueReference=\"{vr}\" dependencies=\"{}\"/>",
            list(&knowns, 0)
        );
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

fn fmi2(l: &Layout, token: &str, dt: f64) -> String {
    let id = escape(&l.name);
    let events = format!(" numberOfEventIndicators=\"{}\"", l.switches);
    let mut s = header(l, "2.0", "guid", token, &events);
    let dd = !l.nonlinear;
    let _ = writeln!(
        s,
        "  <ModelExchange modelIdentifier=\"{id}\" completedIntegratorStepNotNeeded=\"true\" providesDirectionalDerivative=\"{dd}\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"/>"
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"true\" providesDirectionalDerivative=\"{dd}\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"/>"
    );
    units(l, &mut s);
    s.push_str(LOG_CATEGORIES);
    let _ = writeln!(
        s,
        "  <DefaultExperiment startTime=\"0\" stepSize=\"{}\"/>",
        real(dt)
    );
    s.push_str("  <ModelVariables>\n");
    for (vr, v) in l.variables.iter().enumerate() {
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" unit=\"{}\"", escape(&v.unit))
        };
        let (what, real_attrs) = match &v.role {
            Role::Time => (
                "causality=\"independent\" variability=\"continuous\"".to_string(),
                String::new(),
            ),
            Role::Parameter(x) => (
                "causality=\"parameter\" variability=\"tunable\"".to_string(),
                format!(" start=\"{}\"", real(*x)),
            ),
            Role::Input => (
                "causality=\"input\" variability=\"continuous\"".to_string(),
                " start=\"0.0\"".to_string(),
            ),
            Role::Output(_) => (
                "causality=\"output\" variability=\"continuous\"".to_string(),
                String::new(),
            ),
            Role::State => (
                "causality=\"local\" variability=\"continuous\" initial=\"exact\"".to_string(),
                " start=\"0.0\"".to_string(),
            ),
            Role::Derivative(state, _) => (
                "causality=\"local\" variability=\"continuous\"".to_string(),
                format!(" derivative=\"{}\"", state + 1),
            ),
            Role::RoadRate(_) => (
                "causality=\"input\" variability=\"continuous\"".to_string(),
                " start=\"0.0\"".to_string(),
            ),
            Role::Switch => (
                "causality=\"local\" variability=\"continuous\"".to_string(),
                String::new(),
            ),
        };
        let _ = writeln!(
            s,
            "    <!-- Index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{vr}\"{} {what}>\n      <Real{real_attrs}{unit}/>\n    </ScalarVariable>",
            vr + 1,
            escape(&v.name),
            description_attr(&v.description)
        );
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<String> = l
        .variables
        .iter()
        .enumerate()
        .filter_map(|(vr, v)| match &v.role {
            Role::Output(dep) => Some(format!(
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>\n",
                vr + 1,
                list(dep, 1)
            )),
            _ => None,
        })
        .collect();
    if !outputs.is_empty() {
        let _ = write!(s, "    <Outputs>\n{}    </Outputs>\n", outputs.concat());
    }
    let ders: Vec<String> = l
        .variables
        .iter()
        .enumerate()
        .filter_map(|(vr, v)| match &v.role {
            Role::Derivative(_, dep) => Some(format!(
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>\n",
                vr + 1,
                list(dep, 1)
            )),
            _ => None,
        })
        .collect();
    if !ders.is_empty() {
        let _ = write!(
            s,
            "    <Derivatives>\n{}    </Derivatives>\n",
            ders.concat()
        );
    }
    if !l.initial.is_empty() {
        s.push_str("    <InitialUnknowns>\n");
        for (vr, dep) in &l.initial {
            let _ = writeln!(
                s,
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
                vr + 1,
                list(dep, 1)
            );
        }
        s.push_str("    </InitialUnknowns>\n");
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}
