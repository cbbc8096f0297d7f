//! Hostile file systems against the commands' one write path (`sprung-write`): links,
//! FIFOs and existing files at every output, a linked report subfolder, a held report
//! lock, a target on another file system, a user's folder named like a temporary one.

use std::os::unix::fs::{symlink, FileTypeExt};
use std::path::{Path, PathBuf};

use crate::common::{report, root, scratch, sprung};

fn fifo(p: &Path) {
    rustix::fs::mkfifoat(rustix::fs::CWD, p, rustix::fs::Mode::from_raw_mode(0o600)).unwrap();
}

fn is_fifo(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_fifo())
}

fn is_link(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink())
}

fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Every command that writes a file, with `PATH` where the file goes.
fn writers() -> Vec<Vec<&'static str>> {
    vec![
        vec![
            "simulate",
            "models/qcm.sprung",
            "--road",
            "step:0.1",
            "--duration",
            "1",
            "--out",
            "PATH",
        ],
        vec![
            "simulate",
            "models/qcm.sprung",
            "--road",
            "step:0.1",
            "--duration",
            "1",
            "--plot",
            "PATH.svg",
        ],
        vec!["road", "step:0.1", "--length", "5", "--plot", "PATH.png"],
        vec![
            "frf",
            "models/qcm.sprung",
            "--input",
            "y",
            "--output",
            "xs",
            "--points",
            "8",
            "--plot",
            "PATH.svg",
        ],
        vec![
            "comfort",
            "models/qcm.sprung",
            "--road",
            "iso8608:C",
            "--no-time",
            "--plot",
            "PATH.svg",
        ],
    ]
}

/// The arguments with `PATH` replaced by `path`'s stem, the target, and `--force`.
fn args_at(cmd: &[&str], path: &Path, force: bool) -> (Vec<String>, PathBuf) {
    let mut target = path.to_path_buf();
    let mut v: Vec<String> = cmd
        .iter()
        .map(|a| {
            if let Some(ext) = a.strip_prefix("PATH") {
                let s = format!("{}{ext}", path.display());
                target = PathBuf::from(&s);
                s
            } else {
                a.to_string()
            }
        })
        .collect();
    if force {
        v.push("--force".into());
    }
    (v, target)
}

fn run(args: &[String]) -> sprung_cli::Outcome {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    sprung(&a)
}

#[test]
fn an_existing_file_is_kept_without_force_and_replaced_with_it() {
    let d = scratch("writes", "existing");
    for (i, cmd) in writers().iter().enumerate() {
        let (args, target) = args_at(cmd, &d.join(format!("out{i}")), false);
        std::fs::write(&target, "my data").unwrap();
        let o = run(&args);
        assert_eq!(o.code, 1, "{args:?}: {}", o.stderr);
        assert!(o.stderr.contains("pass --force"), "{args:?}: {}", o.stderr);
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "my data");
        let (args, _) = args_at(cmd, &d.join(format!("out{i}")), true);
        let o = run(&args);
        assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
        let new = std::fs::read(&target).unwrap();
        assert!(new != b"my data" && new.len() > 20, "{args:?}");
    }
    // Nothing but the targets: no temporary file left.
    assert_eq!(names(&d).len(), writers().len());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_link_or_a_fifo_at_the_target_is_refused_even_with_force() {
    let d = scratch("writes", "hostile");
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    for (i, cmd) in writers().iter().enumerate() {
        for force in [false, true] {
            // A link to a file of someone else's.
            let (args, target) = args_at(cmd, &d.join(format!("link{i}{force}")), force);
            symlink(&victim, &target).unwrap();
            let o = run(&args);
            assert_eq!(o.code, 1, "{args:?}: {}", o.stderr);
            assert!(o.stderr.contains("symbolic link"), "{args:?}: {}", o.stderr);
            assert!(is_link(&target));
            // A FIFO: never opened (the run would hang), never replaced.
            let (args, target) = args_at(cmd, &d.join(format!("fifo{i}{force}")), force);
            fifo(&target);
            let o = run(&args);
            assert_eq!(o.code, 1, "{args:?}: {}", o.stderr);
            assert!(o.stderr.contains("is a FIFO"), "{args:?}: {}", o.stderr);
            assert!(is_fifo(&target));
        }
    }
    // `fmu --out`, refused before the build.
    let link = d.join("q.fmu");
    symlink(&victim, &link).unwrap();
    let pipe = d.join("p.fmu");
    fifo(&pipe);
    for t in [&link, &pipe] {
        let o = sprung(&[
            "fmu",
            "models/qcm.sprung",
            "--out",
            t.to_str().unwrap(),
            "--force",
        ]);
        assert_eq!(o.code, 1, "{}", o.stderr);
        assert!(
            o.stderr.contains("symbolic link") || o.stderr.contains("is a FIFO"),
            "{}",
            o.stderr
        );
    }
    assert!(is_link(&link) && is_fifo(&pipe));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    // Only what the test made: links, FIFOs and the victim.
    assert_eq!(names(&d).len(), 1 + 2 * 2 * writers().len() + 2);
    std::fs::remove_dir_all(&d).ok();
}

/// A folder of its own on another file system than the temporary folder (/dev/shm), or
/// `None` (with a note) where there is none.
fn other_fs(name: &str) -> Option<PathBuf> {
    use std::os::unix::fs::MetadataExt;
    let shm = Path::new("/dev/shm");
    let tmp = std::fs::metadata(std::env::temp_dir()).ok()?.dev();
    match std::fs::metadata(shm) {
        Ok(m) if m.is_dir() && m.dev() != tmp => {
            let d = shm.join(format!("sprung-it-writes-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&d);
            std::fs::create_dir(&d).ok()?;
            Some(d)
        }
        _ => {
            println!("note: no /dev/shm on another file system than the temporary folder; skipped");
            None
        }
    }
}

#[test]
fn a_target_on_another_file_system_is_written_and_a_link_there_refused() {
    let Some(far) = other_fs("cross") else {
        return;
    };
    let near = scratch("writes", "cross");
    let victim = near.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    for (i, cmd) in writers().iter().enumerate() {
        let (args, target) = args_at(cmd, &far.join(format!("out{i}")), false);
        let o = run(&args);
        assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
        assert!(std::fs::metadata(&target).unwrap().len() > 20);
        // A link there to a file here: refused, even with --force.
        let (args, target) = args_at(cmd, &far.join(format!("link{i}")), true);
        symlink(&victim, &target).unwrap();
        let o = run(&args);
        assert_eq!(o.code, 1, "{args:?}: {}", o.stderr);
        assert!(is_link(&target));
    }
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert_eq!(names(&far).len(), 2 * writers().len());
    std::fs::remove_dir_all(&far).ok();
    std::fs::remove_dir_all(&near).ok();
}

#[test]
fn a_linked_report_subfolder_is_refused_and_never_followed() {
    let d = scratch("writes", "linked-sub");
    let models = root().join("models");
    // A previous report (a marker listing a figure) whose `figures/` is a link to a folder
    // of the user's holding a file of that name.
    for sub in ["figures", "tables"] {
        let out = d.join(format!("report-{sub}"));
        let theirs = d.join(format!("theirs-{sub}"));
        std::fs::create_dir_all(&out).unwrap();
        std::fs::create_dir_all(&theirs).unwrap();
        let file = if sub == "figures" {
            "qcm_step.svg"
        } else {
            "qcm_step.md"
        };
        std::fs::write(theirs.join(file), "theirs").unwrap();
        std::fs::write(theirs.join("other.txt"), "theirs").unwrap();
        std::fs::write(
            out.join(".sprung-report"),
            format!("index.md\n{sub}/{file}\n"),
        )
        .unwrap();
        std::fs::write(out.join("index.md"), "old").unwrap();
        symlink(&theirs, out.join(sub)).unwrap();
        for extra in [&[][..], &["--force"][..]] {
            let o = report(&out, &models, extra);
            assert_eq!(o.code, 1, "{}", o.stderr);
            let named = out.join(sub);
            assert!(
                o.stderr
                    .contains(&format!("{}: is a symbolic link", named.display())),
                "{}",
                o.stderr
            );
        }
        assert_eq!(names(&theirs), ["other.txt", file]);
        assert_eq!(
            std::fs::read_to_string(theirs.join(file)).unwrap(),
            "theirs"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("index.md")).unwrap(),
            "old"
        );
        let mut want = vec![".sprung-report", "index.md", sub];
        want.sort();
        assert_eq!(names(&out), want);
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_second_run_while_the_folder_is_locked_is_refused() {
    let d = scratch("writes", "locked");
    let out = d.join("report");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".sprung-report"), "index.md\n").unwrap();
    std::fs::write(out.join("index.md"), "old").unwrap();
    // The lock a running report holds (an flock: in this process too, a second open file
    // cannot take it).
    let lock = std::fs::File::create(out.join(".sprung-report.lock")).unwrap();
    lock.try_lock().unwrap();
    let o = report(&out, &root().join("models"), &[]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stderr.contains("another sprung run"), "{}", o.stderr);
    assert!(o.stdout.is_empty());
    assert_eq!(
        std::fs::read_to_string(out.join("index.md")).unwrap(),
        "old"
    );
    assert_eq!(
        names(&out),
        [".sprung-report", ".sprung-report.lock", "index.md"]
    );
    drop(lock);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_users_folder_named_like_a_temporary_one_is_never_deleted() {
    let d = scratch("writes", "lookalike");
    let pid = std::process::id();
    // The names the report's temporary folders had (beside and inside the folder), and
    // a name close to the pattern of today's staging folders: all the user's.
    let beside = d.join(format!(".report.tmp-{pid}"));
    std::fs::create_dir_all(&beside).unwrap();
    std::fs::write(beside.join("mine.txt"), "mine").unwrap();
    let out = d.join("report");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join(".sprung-report"), "index.md\n").unwrap();
    std::fs::write(out.join("index.md"), "old").unwrap();
    let inside = out.join(".sprung-report-stage-mine");
    std::fs::create_dir_all(&inside).unwrap();
    std::fs::write(inside.join("mine.txt"), "mine").unwrap();
    // A failing run (no models there) and a run that needs no models (its output path is
    // a file): nothing of the user's goes.
    let o = report(&out, &d.join("no-models"), &[]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    std::fs::write(d.join("file"), "x").unwrap();
    let o = report(&d.join("file"), &d.join("no-models"), &["--force"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert_eq!(
        std::fs::read_to_string(beside.join("mine.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(inside.join("mine.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        names(&out),
        [".sprung-report", ".sprung-report-stage-mine", "index.md"]
    );
    assert_eq!(
        names(&d),
        [format!(".report.tmp-{pid}"), "file".into(), "report".into()]
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_report_on_another_file_system_is_installed_and_a_link_at_its_files_refused() {
    let Some(far) = other_fs("report") else {
        return;
    };
    let near = scratch("writes", "report-cross");
    let models = root().join("models");
    // `--out` a link here to a folder there.
    let there = far.join("report");
    std::fs::create_dir_all(&there).unwrap();
    let out = near.join("report");
    symlink(&there, &out).unwrap();
    let o = report(&out, &models, &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let marker = std::fs::read_to_string(there.join(".sprung-report")).unwrap();
    let listed: Vec<&str> = marker.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(listed.contains(&"figures/qcm_step.svg"));
    for f in &listed {
        assert!(there.join(f).is_file(), "{f}");
    }
    // Only the report: no staging folder, no temporary file, no lock.
    assert_eq!(
        names(&there),
        [".sprung-report", "figures", "index.md", "tables"]
    );
    // A link where a listed file goes, to a file here: refused (naming it) before
    // anything moves; the link's target and the report stay as they were.
    let victim = near.join("victim.svg");
    std::fs::write(&victim, "precious").unwrap();
    let fig = there.join("figures/qcm_step.svg");
    std::fs::remove_file(&fig).unwrap();
    symlink(&victim, &fig).unwrap();
    let index = std::fs::read(there.join("index.md")).unwrap();
    let o = report(&out, &models, &["--force"]);
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(
        o.stderr.contains("qcm_step.svg: is a symbolic link"),
        "{}",
        o.stderr
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(is_link(&fig));
    assert_eq!(std::fs::read(there.join("index.md")).unwrap(), index);
    assert_eq!(
        names(&there),
        [".sprung-report", "figures", "index.md", "tables"]
    );
    std::fs::remove_dir_all(&far).ok();
    std::fs::remove_dir_all(&near).ok();
}
