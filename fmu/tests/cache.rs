//! The FMU cache is private and verified: a poisoned library (changed after its build) or
//! one without its SHA-256 record is rebuilt, never packaged; a cache folder that others
//! can write is refused.

#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use sprung_fmu::{Fmi, Options};

fn load(name: &str) -> sprung_dsl::Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(name);
    sprung_dsl::load(&p).unwrap()
}

/// A fresh folder for one test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "sprung-fmu-cache-test-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The one entry's library in the cache (the file beside `lib.rs` that is not its record).
fn library(cache: &Path) -> PathBuf {
    let entries: Vec<PathBuf> = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("lib.rs").is_file())
        .collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
    entries[0].join("qcm.so")
}

#[test]
fn a_poisoned_or_unrecorded_library_is_rebuilt_never_packaged() {
    let d = scratch("poison");
    let cache = d.join("cache");
    let m = load("qcm.sprung");
    let opts = Options {
        fmi: Fmi::V3,
        sample_time: None,
        cache: Some(cache.clone()),
    };
    let fresh = sprung_fmu::export(&m, &opts).unwrap();
    assert!(!fresh.cached && fresh.notes.is_empty());
    assert_eq!(
        std::fs::metadata(&cache).unwrap().permissions().mode() & 0o777,
        0o700
    );
    let lib = library(&cache);
    let record = lib.with_extension("so.sha256");
    assert_eq!(std::fs::read_to_string(&record).unwrap().trim().len(), 64);
    // From the cache: the same FMU.
    let again = sprung_fmu::export(&m, &opts).unwrap();
    assert!(again.cached && again.notes.is_empty());
    assert_eq!(again.bytes, fresh.bytes);
    // Poisoned: another library of the same size in its place.
    let mut evil = std::fs::read(&lib).unwrap();
    let n = evil.len();
    evil[n / 2] ^= 0x55;
    std::fs::write(&lib, &evil).unwrap();
    let rebuilt = sprung_fmu::export(&m, &opts).unwrap();
    assert!(!rebuilt.cached);
    assert_eq!(rebuilt.notes.len(), 1);
    assert!(
        rebuilt.notes[0].contains("differs from the one recorded"),
        "{:?}",
        rebuilt.notes
    );
    assert_eq!(
        rebuilt.bytes, fresh.bytes,
        "the rebuilt FMU is the fresh one"
    );
    assert_ne!(std::fs::read(&lib).unwrap(), evil);
    // No record: rebuilt too.
    std::fs::remove_file(&record).unwrap();
    let rebuilt = sprung_fmu::export(&m, &opts).unwrap();
    assert!(!rebuilt.cached);
    assert!(
        rebuilt.notes[0].contains("no record of its SHA-256"),
        "{:?}",
        rebuilt.notes
    );
    assert_eq!(rebuilt.bytes, fresh.bytes);
    assert!(record.is_file());
    // And from the cache again once repaired.
    assert!(sprung_fmu::export(&m, &opts).unwrap().cached);
    // No build folder is left behind.
    let names: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_cache_folder_that_others_can_write_is_refused() {
    let d = scratch("shared");
    let m = load("qcm.sprung");
    for mode in [0o770, 0o757, 0o777] {
        let cache = d.join(format!("cache-{mode:o}"));
        std::fs::create_dir_all(&cache).unwrap();
        std::fs::set_permissions(&cache, std::fs::Permissions::from_mode(mode)).unwrap();
        let opts = Options {
            fmi: Fmi::V2,
            sample_time: None,
            cache: Some(cache.clone()),
        };
        let e = sprung_fmu::export(&m, &opts).unwrap_err().to_string();
        assert!(
            e.contains("writable by its group or by others") && e.contains("the FMU cache"),
            "{e}"
        );
        assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 0);
    }
    std::fs::remove_dir_all(&d).ok();
}
