//! `sprung report`: a snapshot of each section's tables on the bundled models, and the
//! same bytes on two runs.

use std::path::Path;

use sprung_report::{run, ReportOptions};

use crate::common::{root, scratch};

/// The tables of each section of a report (`## N ...`), in the order of `index.md`:
/// each table's caption and its Markdown, the tables only linked from `index.md` read
/// from their files.
fn tables_by_section(out: &Path) -> Vec<(String, String)> {
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    let mut sections: Vec<(String, String)> = Vec::new();
    for line in index.lines() {
        if let Some(title) = line.strip_prefix("## ") {
            sections.push((title.to_string(), String::new()));
            continue;
        }
        let Some((_, text)) = sections.last_mut() else {
            continue;
        };
        if line.starts_with("### ") {
            if !text.is_empty() && !text.ends_with("\n\n") {
                text.push('\n');
            }
            text.push_str(line);
            text.push_str("\n\n");
        } else if line.starts_with('|') {
            text.push_str(line);
            text.push('\n');
        } else if line.starts_with('*') && line.contains("](tables/") {
            if !text.is_empty() && !text.ends_with("\n\n") {
                text.push('\n');
            }
            text.push_str(line);
            text.push_str("\n\n");
            // A table only linked: its file.
            if line.contains("*: [tables/") {
                let rel = &line[line.find("](").unwrap() + 2..line.rfind(')').unwrap()];
                let file = std::fs::read_to_string(out.join(rel)).unwrap();
                let table: String = file
                    .lines()
                    .filter(|l| l.starts_with('|'))
                    .map(|l| format!("{l}\n"))
                    .collect();
                text.push_str(&table);
                text.push('\n');
            }
        }
    }
    sections
}

#[test]
fn report_tables_of_each_section() {
    let d = scratch("report", "report-tables");
    let out = d.join("report");
    run(&ReportOptions::new(root().join("models"), &out)).expect("report");
    let sections = tables_by_section(&out);
    let titles: Vec<&str> = sections.iter().map(|(t, _)| t.as_str()).collect();
    assert_eq!(
        titles,
        [
            "1 Quarter car",
            "2 Bicycle model",
            "3 Roll half car",
            "4 Full car",
            "5 The thesis's claims against the numbers",
            "6 Beyond the linear model",
        ]
    );
    for (title, tables) in &sections {
        let n: String = title.chars().take_while(|c| c.is_ascii_digit()).collect();
        insta::assert_snapshot!(format!("report_section_{n}_tables"), tables, title);
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn report_is_deterministic() {
    let d = scratch("report", "report-twice");
    let models = root().join("models");
    let mut runs = Vec::new();
    for name in ["a", "b"] {
        let mut o = ReportOptions::new(&models, d.join(name));
        o.dt = 0.01;
        let s = run(&o).expect("report");
        let files: Vec<(String, Vec<u8>)> = s
            .files
            .iter()
            .map(|f| (f.clone(), std::fs::read(d.join(name).join(f)).unwrap()))
            .collect();
        runs.push(files);
    }
    assert_eq!(runs[0].len(), runs[1].len());
    for ((fa, a), (fb, b)) in runs[0].iter().zip(&runs[1]) {
        assert_eq!(fa, fb);
        assert!(a == b, "{fa} differs between two runs");
    }
    std::fs::remove_dir_all(&d).ok();
}
