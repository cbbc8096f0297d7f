//! The install protocol of a report folder (see the crate docs): the marker, the lock,
//! the journal, the staging folder; [`install`] writes a report built by any study
//! through it.

use std::fmt::Write as _;
use std::path::Path;

use crate::{io, ReportError, Writer, R};

/// The file that marks a folder as a report and lists, one a line, the files the report
/// wrote there (relative paths; lines starting with `#` are comments). A rerun deletes
/// the files of that list and no other.
pub const MARKER: &str = ".sprung-report";

/// The title of `index.md`.
pub(crate) const TITLE: &str =
    "Vibration of vehicle suspension models: the thesis study on corrected models";

/// The lock file inside the report folder ([`sprung_write::FolderLock`]): held by the run
/// that writes the folder, deleted when it ends.
pub const LOCK: &str = ".sprung-report.lock";

/// The journal of an install under way (see the module docs): the staging folder, the
/// files to move in (`write NAME`) and the previous report's files to delete
/// (`delete NAME`), one a line.
pub const JOURNAL: &str = ".sprung-report.journal";

/// The start of a staging folder's name; 16 random letters and digits follow.
const STAGE_PREFIX: &str = ".sprung-report-stage-";

/// The report's subfolders.
const SUBFOLDERS: [&str; 2] = ["figures", "tables"];

/// What a previous report in the folder wrote.
#[derive(Default)]
struct Previous {
    /// The files its marker lists.
    files: Vec<String>,
    /// A report written before reports had a marker (only `index.md` with the report's
    /// title, `tables/`, `figures/`), whose report files this report may overwrite.
    legacy: bool,
}

/// Whether an entry of the report folder is one of this code's own: the lock, the
/// journal, a staging folder or a temporary file.
fn own_entry(name: &std::ffi::OsStr) -> bool {
    name == LOCK
        || name == JOURNAL
        || sprung_write::is_temp_name(name, STAGE_PREFIX)
        || sprung_write::is_temp_name(name, sprung_write::TEMP_PREFIX)
}

/// Whether a folder without a marker is a report of an earlier version: nothing but
/// `index.md` (starting with the report's title), `tables/` and `figures/` (and this
/// code's own entries).
fn legacy_report(out: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(out) else {
        return false;
    };
    let mut has_index = false;
    for e in entries {
        let Ok(e) = e else { return false };
        if own_entry(&e.file_name()) {
            continue;
        }
        match e.file_name().to_str() {
            Some("index.md") => has_index = true,
            Some("tables" | "figures") if e.path().is_dir() => {}
            _ => return false,
        }
    }
    has_index
        && std::fs::read_to_string(out.join("index.md"))
            .is_ok_and(|t| t.starts_with(&format!("# {TITLE}\n")))
}

/// Whether a path read from a marker is one a report writes (`index.md`,
/// `tables/NAME.md`, `figures/NAME.svg`): anything else in a marker is ignored, never
/// deleted.
fn report_path(p: &str) -> bool {
    let plain = |name: &str| {
        !name.is_empty()
            && !name.starts_with('.')
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    };
    if p == "index.md" {
        return true;
    }
    match p.split_once('/') {
        Some(("tables", n)) => plain(n) && n.ends_with(".md"),
        Some(("figures", n)) => plain(n) && n.ends_with(".svg"),
        _ => false,
    }
}

fn marker_text(files: &[String]) -> String {
    let mut s = String::from(
        "# sprung report: the files below were written by `sprung report`; a rerun deletes\n\
         # these and no other file of this folder.\n",
    );
    for f in files {
        s.push_str(f);
        s.push('\n');
    }
    s
}

/// Refuses a subfolder `figures/` or `tables/` that is a link or not a folder.
fn check_subfolders(out: &Path) -> R<()> {
    for sub in SUBFOLDERS {
        let path = out.join(sub);
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(ReportError::Subfolder {
                    path,
                    what: "a symbolic link",
                })
            }
            Ok(m) if !m.is_dir() => {
                return Err(ReportError::Subfolder {
                    path,
                    what: "not a folder",
                })
            }
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&path, "read")(e)),
        }
    }
    Ok(())
}

/// Looks at the output path, read-only: refuses a file, a non-empty folder that is not a
/// previous report unless `force`, and a linked subfolder. Nothing there: no previous
/// report.
fn inspect(out: &Path, force: bool) -> R<Previous> {
    match std::fs::symlink_metadata(out) {
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Previous::default()),
        Err(e) => return Err(io(out, "read")(e)),
    }
    // A link to a folder is that folder (the user named it); a dangling link is in the
    // way like a file.
    let meta = std::fs::metadata(out).map_err(io(out, "read"))?;
    if !meta.is_dir() {
        return Err(ReportError::NotAFolder(out.to_path_buf()));
    }
    let marker = out.join(MARKER);
    if marker.is_file() {
        check_subfolders(out)?;
        let text = std::fs::read_to_string(&marker).map_err(io(&marker, "read"))?;
        let files = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(str::to_string)
            .collect();
        return Ok(Previous {
            files,
            legacy: false,
        });
    }
    if legacy_report(out) {
        check_subfolders(out)?;
        return Ok(Previous {
            files: Vec::new(),
            legacy: true,
        });
    }
    let mut entries = std::fs::read_dir(out).map_err(io(out, "read"))?;
    let other = entries.any(|e| e.map_or(true, |e| !own_entry(&e.file_name())));
    if other && !force {
        return Err(ReportError::NotAReport(out.to_path_buf()));
    }
    check_subfolders(out)?;
    Ok(Previous::default())
}

/// An install: the staging folder (its name in the report folder), the files to move
/// from it into the folder, and the previous report's files to delete.
#[derive(Debug, PartialEq)]
struct Journal {
    stage: String,
    write: Vec<String>,
    delete: Vec<String>,
}

impl Journal {
    fn text(&self) -> String {
        let mut s = format!(
            "# sprung report: an install under way; the next run into this folder finishes it\n\
             stage {}\n",
            self.stage
        );
        for f in &self.write {
            let _ = writeln!(s, "write {f}");
        }
        for f in &self.delete {
            let _ = writeln!(s, "delete {f}");
        }
        s
    }

    /// Reads a journal, accepting only what this code writes: a staging folder's name and
    /// report paths.
    fn read(path: &Path) -> R<Journal> {
        let bad = |why: String| ReportError::Journal {
            path: path.to_path_buf(),
            why,
        };
        let m = std::fs::symlink_metadata(path).map_err(io(path, "read"))?;
        if !m.is_file() {
            return Err(bad("not a regular file".into()));
        }
        let text = std::fs::read_to_string(path).map_err(io(path, "read"))?;
        let mut j = Journal {
            stage: String::new(),
            write: Vec::new(),
            delete: Vec::new(),
        };
        for line in text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.is_empty())
        {
            match line.split_once(' ') {
                Some(("stage", n))
                    if j.stage.is_empty()
                        && sprung_write::is_temp_name(n.as_ref(), STAGE_PREFIX) =>
                {
                    j.stage = n.to_string();
                }
                Some(("write", f)) if report_path(f) => j.write.push(f.to_string()),
                Some(("delete", f)) if report_path(f) => j.delete.push(f.to_string()),
                _ => return Err(bad(format!("line `{line}`"))),
            }
        }
        if j.stage.is_empty() {
            return Err(bad("no staging folder".into()));
        }
        Ok(j)
    }

    /// Carries out the install (step 6 of the module docs); every step may be done again,
    /// so a run killed in the middle is finished by the next.
    fn apply(&self, out: &Path) -> R<()> {
        check_subfolders(out)?;
        let stage = out.join(&self.stage);
        for sub in SUBFOLDERS {
            match std::fs::create_dir(out.join(sub)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(io(&out.join(sub), "create")(e)),
            }
        }
        check_subfolders(out)?;
        for f in &self.write {
            let from = stage.join(f);
            if std::fs::symlink_metadata(&from).is_ok_and(|m| m.is_file()) {
                sprung_write::place(&from, &out.join(f), true)?;
            }
        }
        for f in &self.delete {
            let p = out.join(f);
            if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
                std::fs::remove_file(&p).map_err(io(&p, "delete"))?;
            }
        }
        sprung_write::write(&out.join(MARKER), marker_text(&self.write).as_bytes(), true)?;
        if std::fs::symlink_metadata(&stage).is_ok_and(|m| m.is_dir()) {
            std::fs::remove_dir_all(&stage).map_err(io(&stage, "delete"))?;
        }
        let journal = out.join(JOURNAL);
        std::fs::remove_file(&journal).map_err(io(&journal, "delete"))?;
        sprung_write::sync_folder(out);
        Ok(())
    }
}

/// Under the lock, before anything else: finishes the install of a killed run (its
/// journal), then deletes the leftovers of killed runs (this code's staging folders and
/// temporary files, by their names' pattern, in the folder itself).
fn recover(out: &Path) -> R<()> {
    let journal = out.join(JOURNAL);
    if std::fs::symlink_metadata(&journal).is_ok() {
        Journal::read(&journal)?.apply(out)?;
    }
    for e in std::fs::read_dir(out).map_err(io(out, "read"))? {
        let e = e.map_err(io(out, "read"))?;
        let (name, path) = (e.file_name(), e.path());
        let Ok(t) = e.file_type() else { continue };
        if t.is_dir() && sprung_write::is_temp_name(&name, STAGE_PREFIX) {
            std::fs::remove_dir_all(&path).map_err(io(&path, "delete"))?;
        } else if t.is_file() && sprung_write::is_temp_name(&name, sprung_write::TEMP_PREFIX) {
            std::fs::remove_file(&path).map_err(io(&path, "delete"))?;
        }
    }
    Ok(())
}

/// The install of the files built in `stage`: refuses a file in the way that the
/// previous report did not write (or any report file of a `legacy` report), and a link
/// or special file where a file goes; lists the previous report's files that this one
/// does not write again for deletion.
fn plan(out: &Path, stage: &Path, files: &[String], previous: &Previous) -> R<Journal> {
    let ours = |f: &String| (previous.legacy || previous.files.contains(f)) && report_path(f);
    let taken: Vec<&String> = files
        .iter()
        .filter(|f| !ours(f) && std::fs::symlink_metadata(out.join(f)).is_ok())
        .collect();
    if !taken.is_empty() {
        let mut names: Vec<String> = taken.iter().take(5).map(|f| format!("`{f}`")).collect();
        if taken.len() > 5 {
            names.push(format!("and {} more", taken.len() - 5));
        }
        return Err(ReportError::Taken {
            out: out.to_path_buf(),
            names: names.join(", "),
            one: taken.len() == 1,
        });
    }
    for f in files {
        sprung_write::check(&out.join(f), true)?;
    }
    let stage = stage
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default()
        .to_string();
    Ok(Journal {
        stage,
        write: files.to_vec(),
        delete: previous
            .files
            .iter()
            .filter(|f| report_path(f) && !files.contains(f))
            .cloned()
            .collect(),
    })
}

/// Builds a report with `build` and writes the folder `out`, by the install protocol of
/// the crate docs: the report is built in a staging folder inside the output folder,
/// under the folder's lock, and moved into place through a journal, so that a failing
/// run (a bad model, an I/O error) leaves the folder as it was and a killed one leaves
/// the previous report whole or an install the next run finishes. Only files listed in
/// the previous [`MARKER`] are ever deleted or overwritten. `build` writes the figures and
/// tables through the [`Writer`] and the text into it; `index.md` is written from it.
/// Returns the files written (relative, `index.md` first) and what `build` returned.
///
/// # Errors
/// What `build` returns, an I/O error, an output path that is a file, a non-empty folder
/// that is not a report (without `force`), a file in the way that the report did not
/// write, a linked `figures/` or `tables/`, another run holding the folder
/// ([`sprung_write::WriteError::Locked`]); the output folder is then left as it was.
pub(crate) fn install<T>(
    out: &Path,
    force: bool,
    build: impl FnOnce(&mut Writer) -> R<T>,
) -> R<(Vec<String>, T)> {
    inspect(out, force)?;
    let created = match std::fs::symlink_metadata(out) {
        Ok(_) => false,
        Err(_) => {
            let parent = sprung_write::folder_of(out);
            std::fs::create_dir_all(parent).map_err(io(parent, "create"))?;
            match std::fs::create_dir(out) {
                Ok(()) => true,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => false,
                Err(e) => return Err(io(out, "create")(e)),
            }
        }
    };
    let res = sprung_write::FolderLock::acquire(out, LOCK)
        .map_err(ReportError::from)
        .and_then(|lock| {
            let res = locked(out, force, build);
            lock.release();
            res
        });
    if res.is_err() && created {
        // Empty again (the staging folder and the lock are gone): the folder this run
        // made, and nothing else, is removed.
        let _ = std::fs::remove_dir(out);
    }
    res
}

/// [`install`] once the folder is locked.
fn locked<T>(
    out: &Path,
    force: bool,
    build: impl FnOnce(&mut Writer) -> R<T>,
) -> R<(Vec<String>, T)> {
    recover(out)?;
    let previous = inspect(out, force)?;
    let stage = sprung_write::TempDir::new_in(out, STAGE_PREFIX)?;
    for sub in SUBFOLDERS {
        let p = stage.path().join(sub);
        std::fs::create_dir(&p).map_err(io(&p, "create"))?;
    }
    let mut w = Writer {
        dir: stage.path().to_path_buf(),
        md: String::new(),
        files: Vec::new(),
    };
    let built = build(&mut w)?;
    sprung_write::write(&stage.path().join("index.md"), w.md.as_bytes(), false)?;
    w.files.insert(0, "index.md".into());
    let journal = plan(out, stage.path(), &w.files, &previous)?;
    // The commit point: from here the staging folder is the journal's, and the next run
    // finishes the install if this one is killed.
    sprung_write::write(&out.join(JOURNAL), journal.text().as_bytes(), false)?;
    let _ = stage.keep();
    journal.apply(out)?;
    Ok((w.files, built))
}
