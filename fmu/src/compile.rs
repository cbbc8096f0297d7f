//! Compiling the glue crate into the FMU's shared library with the local `rustc`: no cargo,
//! no registry, no network. Builds are cached, per user, by a SHA-256 of the source, the
//! compiler's version and the flags.
//!
//! The cache is private and verified, since a library from it goes into an FMU that
//! others load:
//! - its folder ([`default_cache`]) must belong to the current user and be writable by no
//!   one else ([`sprung_write::private_folder`]; created with mode 0700); otherwise the
//!   export is refused with that reason. Without `SPRUNG_FMU_CACHE`, `XDG_CACHE_HOME` and
//!   `HOME`, it is a folder of the temporary folder whose name holds the user id
//!   (`sprung-fmu-cache-UID`), which may not be a link (anyone can plant one there);
//! - an entry (`NAME-KEY/`: `lib.rs`, the library, and `LIBRARY.sha256`) records the
//!   SHA-256 of the library when it is built; a cached library is packaged only if it
//!   matches that record. A mismatch or a missing record is rebuilt, with a note
//!   ([`Built::note`], which the CLI prints to stderr);
//! - every file of an entry goes through the one write path ([`sprung_write::write`]), and
//!   a build runs in a new folder of a random name, deleted afterwards (kept, and named,
//!   when rustc fails). Paths are remapped (`--remap-path-prefix`), so a rebuild gives
//!   the same bytes.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::Error;

/// The flags of every build: an optimised `cdylib` that aborts on panic (the glue has no
/// panic path; this is the belt to those braces).
const FLAGS: &[&str] = &[
    "--edition=2021",
    "--crate-type=cdylib",
    "-Copt-level=2",
    "-Cpanic=abort",
    "-Cdebuginfo=0",
    "-Cstrip=symbols",
];

/// The compiler: `$SPRUNG_RUSTC`, else `$RUSTC`, else `rustc` on the path.
fn rustc() -> PathBuf {
    std::env::var_os("SPRUNG_RUSTC")
        .or_else(|| std::env::var_os("RUSTC"))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("rustc"))
}

/// The cache folder: `$SPRUNG_FMU_CACHE`, else `$XDG_CACHE_HOME/sprung/fmu`, else
/// `~/.cache/sprung/fmu`, else `sprung-fmu-cache-UID` in the temporary folder (UID the
/// current user's id).
pub fn default_cache() -> PathBuf {
    cache_from(
        std::env::var_os("SPRUNG_FMU_CACHE"),
        std::env::var_os("XDG_CACHE_HOME"),
        std::env::var_os("HOME"),
        &std::env::temp_dir(),
    )
}

/// [`default_cache`] from the values of its variables and the temporary folder.
fn cache_from(
    sprung: Option<OsString>,
    xdg: Option<OsString>,
    home: Option<OsString>,
    tmp: &Path,
) -> PathBuf {
    let set = |v: Option<OsString>| v.filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(p) = set(sprung) {
        return p;
    }
    if let Some(p) = set(xdg) {
        return p.join("sprung").join("fmu");
    }
    if let Some(p) = set(home) {
        return p.join(".cache").join("sprung").join("fmu");
    }
    tmp.join(fallback_name())
}

/// The name of the cache folder in the temporary folder.
fn fallback_name() -> String {
    format!("sprung-fmu-cache-{}", sprung_write::current_uid())
}

/// 64-bit FNV-1a: a stable hash for cache keys and instantiation tokens.
pub fn fnv(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The SHA-256 of `parts` (each followed by a 0xff byte, so that the parts' boundaries
/// count), as lower-case hex.
pub fn sha256_hex(parts: &[&[u8]]) -> String {
    use sha2::Digest as _;
    let mut h = sha2::Sha256::new();
    for p in parts {
        h.update(p);
        h.update([0xff]);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 of a library, as its record holds it: lower-case hex of the bytes alone.
fn digest(lib: &[u8]) -> String {
    use sha2::Digest as _;
    sha2::Sha256::digest(lib)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The shared library's file name suffix of the host.
pub fn dll_suffix() -> &'static str {
    std::env::consts::DLL_SUFFIX
}

/// A built library.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Built {
    /// Its bytes, checked against the cache entry's record when they come from it.
    pub bytes: Vec<u8>,
    /// Whether it came from the cache.
    pub cached: bool,
    /// Why a cache entry was not used and the library was rebuilt (a mismatch with its
    /// recorded SHA-256, or no record), for stderr.
    pub note: Option<String>,
}

/// The library of an entry if its record vouches for it: `Ok(None)` no entry, `Err`
/// why it is not used.
fn from_cache(lib: &Path, record: &Path) -> Result<Option<Vec<u8>>, String> {
    let bytes = match std::fs::read(lib) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read it ({e})")),
    };
    let want = match std::fs::read_to_string(record) {
        Ok(t) => t.trim().to_string(),
        Err(_) => {
            return Err(format!(
                "it has no record of its SHA-256 (`{}`)",
                record.display()
            ))
        }
    };
    let got = digest(&bytes);
    if got != want {
        return Err(format!(
            "its SHA-256 {got} differs from the one recorded when it was built, {want}"
        ));
    }
    Ok(Some(bytes))
}

/// The built library of `source` (crate `name`), from the cache `cache` when an entry
/// there matches its record, else built and recorded. `cache` must be a private folder
/// (see the module docs): it is created with mode 0700 when absent.
///
/// # Errors
/// A cache folder that another user owns or others can write, no compiler, a failed
/// build (with the compiler's message), or an unwritable cache.
pub fn build(source: &str, name: &str, cache: &Path) -> Result<Built, Error> {
    // The fallback in the shared temporary folder may not be a link; a folder the user
    // named may.
    let link_ok = cache != std::env::temp_dir().join(fallback_name());
    sprung_write::private_folder(cache, link_ok)
        .map_err(|e| Error::Build(format!("the FMU cache: {e}")))?;
    let rustc = rustc();
    let version = Command::new(&rustc)
        .arg("-vV")
        .output()
        .map_err(|e| Error::Build(format!("cannot run `{}`: {e}", rustc.display())))?;
    if !version.status.success() {
        return Err(Error::Build(format!("`{} -vV` failed", rustc.display())));
    }
    let key = sha256_hex(&[
        source.as_bytes(),
        &version.stdout,
        FLAGS.join(" ").as_bytes(),
        name.as_bytes(),
    ]);
    let entry = cache.join(format!("{name}-{}", &key[..32]));
    let file = format!("{name}{}", dll_suffix());
    let lib = entry.join(&file);
    let record = entry.join(format!("{file}.sha256"));
    let note = match from_cache(&lib, &record) {
        Ok(Some(bytes)) => {
            return Ok(Built {
                bytes,
                cached: true,
                note: None,
            })
        }
        Ok(None) => None,
        Err(why) => Some(format!(
            "note: the cached FMU library {} is not used: {why}; rebuilt",
            lib.display()
        )),
    };
    let werr = |e: sprung_write::WriteError| Error::Build(format!("the FMU cache: {e}"));
    // Build in a new private folder, then write the entry's files by the one write path:
    // a concurrent export never sees a half-written library.
    let tmp = sprung_write::TempDir::new_in(cache, &format!(".{name}-build-")).map_err(werr)?;
    let src = tmp.path().join("lib.rs");
    sprung_write::write(&src, source.as_bytes(), false).map_err(werr)?;
    let out = tmp.path().join(&file);
    let mut remap = std::ffi::OsString::from("--remap-path-prefix=");
    remap.push(tmp.path());
    remap.push("=.");
    let run = Command::new(&rustc)
        .args(FLAGS)
        .arg(format!("--crate-name={name}"))
        .arg(remap)
        .arg("-o")
        .arg(&out)
        .arg(&src)
        .output()
        .map_err(|e| Error::Build(format!("cannot run `{}`: {e}", rustc.display())))?;
    if !run.status.success() {
        let msg = String::from_utf8_lossy(&run.stderr);
        return Err(Error::Build(format!(
            "rustc failed on the FMU glue (kept in {}):\n{msg}",
            tmp.keep().display()
        )));
    }
    let bytes = std::fs::read(&out).map_err(|e| Error::Build(format!("{}: {e}", out.display())))?;
    match std::fs::create_dir(&entry) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(Error::Build(format!("{}: {e}", entry.display()))),
    }
    if !std::fs::symlink_metadata(&entry).is_ok_and(|m| m.is_dir()) {
        return Err(Error::Build(format!(
            "{}: the FMU cache entry is not a folder; expected it out of the way",
            entry.display()
        )));
    }
    // The library before its record: a reader in between sees a mismatch and rebuilds.
    sprung_write::write(&entry.join("lib.rs"), source.as_bytes(), true).map_err(werr)?;
    sprung_write::write(&lib, &bytes, true).map_err(werr)?;
    sprung_write::write(&record, format!("{}\n", digest(&bytes)).as_bytes(), true).map_err(werr)?;
    Ok(Built {
        bytes,
        cached: false,
        note,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_folder_falls_back_to_a_per_user_folder() {
        let tmp = Path::new("/some/tmp");
        let s = |v: &str| Some(OsString::from(v));
        assert_eq!(
            cache_from(s("/c"), s("/x"), s("/h"), tmp),
            PathBuf::from("/c")
        );
        assert_eq!(
            cache_from(None, s("/x"), s("/h"), tmp),
            PathBuf::from("/x/sprung/fmu")
        );
        assert_eq!(
            cache_from(s(""), None, s("/h"), tmp),
            PathBuf::from("/h/.cache/sprung/fmu")
        );
        let uid = sprung_write::current_uid();
        assert_eq!(
            cache_from(None, None, None, tmp),
            tmp.join(format!("sprung-fmu-cache-{uid}"))
        );
    }
}
