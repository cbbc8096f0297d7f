//! An insta snapshot of the exact symbolic `M, C, K, F, G` (and the gravity load) of every
//! model in `models/`, one snapshot per file named after it, as aligned text tables, so
//! that any change in a derivation shows up in review as a readable diff.

use std::path::PathBuf;

use sprung_derivation::{Derivation, SymMatrix};

/// A matrix as an aligned table with row and column labels.
fn table(title: &str, m: &SymMatrix, rows: &[String], cols: &[String], names: &[&str]) -> String {
    let mut cells: Vec<Vec<String>> = Vec::with_capacity(m.rows + 1);
    let mut head = vec![String::new()];
    head.extend(cols.iter().cloned());
    cells.push(head);
    for (i, r) in rows.iter().enumerate().take(m.rows) {
        let mut line = vec![r.clone()];
        for j in 0..m.cols {
            line.push(m.get(i, j).display(names).to_string());
        }
        cells.push(line);
    }
    let ncol = cells[0].len();
    let width: Vec<usize> = (0..ncol)
        .map(|j| {
            cells
                .iter()
                .map(|l| l[j].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = format!("{title} =\n");
    for l in &cells {
        let mut s = String::new();
        for (j, c) in l.iter().enumerate() {
            if j == 0 {
                s.push_str(&format!("  {c:<w$}", w = width[0]));
            } else {
                s.push_str(&format!("  {c:>w$}", w = width[j]));
            }
        }
        out.push_str(s.trim_end());
        out.push('\n');
    }
    out
}

fn render(d: &Derivation) -> String {
    let names = d.names();
    let q = &d.coords;
    let u = &d.roads;
    let mut out = format!(
        "model {}\ncoordinates q = [{}]\nroads u = [{}]\nactuators f = [{}]\nM q'' + C q' + K q = F u + G u' + E f\n\n",
        d.name,
        q.join(", "),
        u.join(", "),
        d.actuators.join(", ")
    );
    out += &table("M", &d.m, q, q, &names);
    out += "\n";
    out += &table("C", &d.c, q, q, &names);
    out += "\n";
    out += &table("K", &d.k, q, q, &names);
    out += "\n";
    out += &table("F", &d.f, q, u, &names);
    out += "\n";
    out += &table("G", &d.g, q, u, &names);
    if !d.actuators.is_empty() {
        out += "\n";
        out += &table("E", &d.e, q, &d.actuators, &names);
    }
    out += "\ngravity load per unit g =\n";
    for (c, e) in q.iter().zip(&d.gravity) {
        out += &format!("  {c}: {}\n", e.display(&names));
    }
    out
}

#[test]
fn symbolic_matrices_of_every_model() {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../models"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sprung"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for p in files {
        let model = sprung_dsl::load(&p).unwrap_or_else(|d| panic!("{}", d.render()));
        let d = Derivation::new(&model).unwrap();
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        insta::with_settings!({
            description => format!("models/{stem}.sprung, exact symbolic matrices"),
            omit_expression => true,
        }, {
            insta::assert_snapshot!(stem, render(&d));
        });
    }
}
