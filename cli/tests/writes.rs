//! The built `sprung` binary against kills and concurrency: `report --out` killed
//! (SIGKILL) at many instants, before and during its install, leaves the previous report
//! whole or a journal that the next run completes; concurrent runs into one folder are
//! refused but one; the FMU cache without HOME is a private per-user folder.

use std::collections::BTreeMap;
use std::os::unix::fs::{symlink, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_sprung");
const MARKER: &str = ".sprung-report";
const LOCK: &str = ".sprung-report.lock";
const JOURNAL: &str = ".sprung-report.journal";

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models")
}

/// A fresh folder for one test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sprung-cli-writes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `sprung report` into `out` at a coarse step, started.
fn spawn_report(out: &Path, models: &Path, seed: u32) -> Child {
    Command::new(BIN)
        .args([
            "report",
            "--dt",
            "0.01",
            "--seed",
            &seed.to_string(),
            "--out",
        ])
        .arg(out)
        .arg("--models")
        .arg(models)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(c: Child) -> Output {
    c.wait_with_output().unwrap()
}

/// A folder's state: its regular files (relative paths) with their bytes, without the
/// lock, the journal and this code's temporaries, which are listed apart.
#[derive(Debug, PartialEq)]
struct State {
    files: BTreeMap<String, Vec<u8>>,
    journal: bool,
    lock: bool,
    leftovers: Vec<String>,
}

fn temp_like(name: &str) -> bool {
    name.starts_with(".sprung-report-stage-") || name.starts_with(".sprung-tmp-")
}

fn state(dir: &Path) -> State {
    let mut s = State {
        files: BTreeMap::new(),
        journal: false,
        lock: false,
        leftovers: Vec::new(),
    };
    fn walk(dir: &Path, rel: &str, s: &mut State) {
        for e in std::fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let r = if rel.is_empty() {
                name.clone()
            } else {
                format!("{rel}/{name}")
            };
            let t = e.file_type().unwrap();
            if temp_like(&name) {
                s.leftovers.push(r);
            } else if r == LOCK {
                s.lock = true;
            } else if r == JOURNAL {
                s.journal = true;
            } else if t.is_dir() {
                walk(&e.path(), &r, s);
            } else {
                s.files.insert(r, std::fs::read(e.path()).unwrap());
            }
        }
    }
    walk(dir, "", &mut s);
    s
}

/// Lays `files` out under `dir`.
fn lay(dir: &Path, files: &BTreeMap<String, Vec<u8>>) {
    for (f, b) in files {
        let p = dir.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, b).unwrap();
    }
}

/// Copies a folder as it is (files, folders; the test makes no links).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}

/// The next run that does nothing but recover: its models folder is empty, so after the
/// lock, the journal and the cleaning it fails (exit 1).
fn recover(out: &Path, empty_models: &Path) -> Output {
    finish(spawn_report(out, empty_models, 1))
}

/// After a run killed at any instant the folder holds the old report whole, the new one
/// whole, or a journal; the next run then restores a whole report (the new one if there
/// was a journal), leaves no temporaries and no lock. Returns whether there was a journal,
/// and whether the folder was then half old, half new.
fn check_after_kill(
    out: &Path,
    old: &BTreeMap<String, Vec<u8>>,
    new: &BTreeMap<String, Vec<u8>>,
    empty: &Path,
    what: &str,
) -> (bool, bool) {
    let s = state(out);
    let whole_old = s.files == *old;
    let whole_new = s.files == *new;
    assert!(
        s.journal || whole_old || whole_new,
        "{what}: killed without a journal, the folder is neither the old report nor the new one: {:?}",
        s.files.keys().collect::<Vec<_>>()
    );
    let o = recover(out, empty);
    assert_eq!(o.status.code(), Some(1), "{what}");
    let after = state(out);
    let want = if s.journal || whole_new { new } else { old };
    assert!(
        after.files == *want,
        "{what}: the next run left {:?}",
        after.files.keys().collect::<Vec<_>>()
    );
    assert!(
        !after.journal && !after.lock && after.leftovers.is_empty(),
        "{what}: {after:?}"
    );
    (s.journal, s.journal && !whole_old && !whole_new)
}

#[test]
fn a_report_killed_at_any_instant_is_whole_or_finished_by_the_next_run() {
    let d = scratch("kill");
    let empty = d.join("no-models");
    std::fs::create_dir_all(&empty).unwrap();
    // The new report, and its duration.
    let reference = d.join("reference");
    let t0 = Instant::now();
    let o = finish(spawn_report(&reference, &models(), 1));
    let full = t0.elapsed();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let made = state(&reference);
    assert!(made.leftovers.is_empty() && !made.lock && !made.journal);
    // The previous report: every file different, one more figure that the new one no
    // longer writes, and a file of the user's.
    let mut old: BTreeMap<String, Vec<u8>> = made
        .files
        .iter()
        .map(|(f, b)| {
            let mut b = b.clone();
            b.extend_from_slice(b"\nthe previous run\n");
            (f.clone(), b)
        })
        .collect();
    let mut marker = made.files[MARKER].clone();
    marker.extend_from_slice(b"figures/stale.svg\n");
    old.insert(MARKER.into(), marker);
    old.insert("figures/stale.svg".into(), b"<svg/>".to_vec());
    old.insert("notes.txt".into(), b"my notes".to_vec());
    let mut new = made.files.clone();
    new.insert("notes.txt".into(), b"my notes".to_vec());

    let (mut journals, mut mixed) = (0, 0);
    let mut count = |(j, m): (bool, bool)| {
        journals += usize::from(j);
        mixed += usize::from(m);
    };
    // Full runs killed: during the build, and at the journal (the commit point) and after.
    let mut pending = None;
    for (i, wait) in [None, Some(0), Some(2), Some(20)].into_iter().enumerate() {
        let out = d.join(format!("full-{i}"));
        lay(&out, &old);
        let mut c = spawn_report(&out, &models(), 1);
        match wait {
            None => std::thread::sleep(full / 3),
            Some(ms) => {
                let start = Instant::now();
                while std::fs::symlink_metadata(out.join(JOURNAL)).is_err()
                    && c.try_wait().unwrap().is_none()
                    && start.elapsed() < 4 * full
                {
                    std::thread::sleep(Duration::from_micros(100));
                }
                std::thread::sleep(Duration::from_millis(ms));
            }
        }
        let _ = c.kill();
        let _ = c.wait();
        if pending.is_none() && state(&out).journal {
            let p = d.join("pending");
            copy_tree(&out, &p);
            pending = Some(p);
        }
        count(check_after_kill(
            &out,
            &old,
            &new,
            &empty,
            &format!("full run {i}"),
        ));
    }
    // A run killed at its commit point left a journal: its state, killed again at many
    // instants of the next run's install.
    let pending = pending.expect("a run killed just after its journal was written leaves it");
    let probe = d.join("probe");
    copy_tree(&pending, &probe);
    let t0 = Instant::now();
    let o = recover(&probe, &empty);
    let recovery = t0.elapsed();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(state(&probe).files, new);
    let kills = 12;
    for i in 0..kills {
        let out = d.join(format!("recover-{i}"));
        copy_tree(&pending, &out);
        let mut c = spawn_report(&out, &empty, 1);
        std::thread::sleep(recovery * i / kills);
        let _ = c.kill();
        let _ = c.wait();
        count(check_after_kill(
            &out,
            &old,
            &new,
            &empty,
            &format!("install {i}"),
        ));
    }
    println!(
        "a full run takes {full:?}, a recovery {recovery:?}; of {} kills, {journals} left a journal, {mixed} of them with the files half old, half new",
        4 + kills
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn concurrent_reports_into_one_folder_leave_one_whole_report() {
    let d = scratch("concurrent");
    let out = d.join("report");
    let runs: Vec<(u32, Child)> = (1..=4)
        .map(|s| (s, spawn_report(&out, &models(), s)))
        .collect();
    let mut won = Vec::new();
    for (seed, c) in runs {
        let o = finish(c);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        match o.status.code() {
            Some(0) => won.push(seed),
            Some(1) => assert!(err.contains("another sprung run"), "{err}"),
            c => panic!("seed {seed}: exit {c:?}: {err}"),
        }
    }
    assert!(!won.is_empty());
    let s = state(&out);
    assert!(s.leftovers.is_empty() && !s.lock && !s.journal, "{s:?}");
    // The folder is one run's whole report: the one its index names, as a run alone
    // writes it.
    let index = String::from_utf8_lossy(&s.files["index.md"]).into_owned();
    let seed: u32 = index
        .split("with seed ")
        .nth(1)
        .and_then(|r| r.split('.').next())
        .and_then(|n| n.trim().parse().ok())
        .expect("the index names its seed");
    assert!(won.contains(&seed), "{seed} {won:?}");
    let alone = d.join("alone");
    assert!(finish(spawn_report(&alone, &models(), seed))
        .status
        .success());
    assert!(state(&alone).files == s.files, "the folder mixes runs");
    std::fs::remove_dir_all(&d).ok();
}

/// The real compiler (not a rustup proxy, which needs HOME).
fn real_rustc() -> PathBuf {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let o = Command::new(rustc)
        .args(["--print", "sysroot"])
        .output()
        .unwrap();
    PathBuf::from(String::from_utf8(o.stdout).unwrap().trim())
        .join("bin")
        .join("rustc")
}

fn fmu_without_home(tmp: &Path, out: &Path) -> Output {
    Command::new(BIN)
        .args(["fmu", "--force", "--out"])
        .arg(out)
        .arg(models().join("qcm.sprung"))
        .env_remove("HOME")
        .env_remove("XDG_CACHE_HOME")
        .env_remove("SPRUNG_FMU_CACHE")
        .env("TMPDIR", tmp)
        .env("SPRUNG_RUSTC", real_rustc())
        .output()
        .unwrap()
}

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
#[test]
fn without_home_the_fmu_cache_is_a_private_per_user_folder() {
    let d = scratch("cache");
    let tmp = d.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let out = d.join("q.fmu");
    let o = fmu_without_home(&tmp, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let uid = std::fs::metadata(&d).unwrap().uid();
    let cache = tmp.join(format!("sprung-fmu-cache-{uid}"));
    let m = std::fs::symlink_metadata(&cache).unwrap();
    assert!(m.is_dir());
    assert_eq!(m.permissions().mode() & 0o777, 0o700);
    assert!(std::fs::read(&out).unwrap().starts_with(b"PK"));
    // Writable by others: refused, before any build.
    std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(0o777)).unwrap();
    let o = fmu_without_home(&tmp, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("writable by its group or by others"), "{err}");
    // A link planted at its name (to a private folder): refused, never followed.
    std::fs::remove_dir_all(&cache).unwrap();
    let elsewhere = d.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::set_permissions(&elsewhere, std::fs::Permissions::from_mode(0o700)).unwrap();
    symlink(&elsewhere, &cache).unwrap();
    let o = fmu_without_home(&tmp, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("is a symbolic link"), "{err}");
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    std::fs::remove_dir_all(&d).ok();
}
