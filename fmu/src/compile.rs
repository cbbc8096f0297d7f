//! Compiling the glue crate into the FMU's shared library with the local `rustc`: no cargo,
//! no registry, no network. Builds are cached by a hash of the source, the compiler's
//! version and the flags.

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
/// `~/.cache/sprung/fmu`, else one in the temporary folder.
pub fn default_cache() -> PathBuf {
    if let Some(p) = std::env::var_os("SPRUNG_FMU_CACHE") {
        return PathBuf::from(p);
    }
    if let Some(p) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(p).join("sprung").join("fmu");
    }
    if let Some(p) = std::env::var_os("HOME") {
        return PathBuf::from(p).join(".cache").join("sprung").join("fmu");
    }
    std::env::temp_dir().join("sprung-fmu-cache")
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

/// The shared library's file name suffix of the host.
pub fn dll_suffix() -> &'static str {
    std::env::consts::DLL_SUFFIX
}

/// The built library of `source` (crate `name`), from the cache when it is there. Returns
/// its bytes and whether it came from the cache.
///
/// # Errors
/// No compiler, a failed build (with the compiler's message), or an unwritable cache.
pub fn build(source: &str, name: &str, cache: &Path) -> Result<(Vec<u8>, bool), Error> {
    let rustc = rustc();
    let version = Command::new(&rustc)
        .arg("-vV")
        .output()
        .map_err(|e| Error::Build(format!("cannot run `{}`: {e}", rustc.display())))?;
    if !version.status.success() {
        return Err(Error::Build(format!("`{} -vV` failed", rustc.display())));
    }
    let key = fnv(&[
        source.as_bytes(),
        &version.stdout,
        FLAGS.join(" ").as_bytes(),
        name.as_bytes(),
    ]);
    let dir = cache.join(format!("{name}-{key:016x}"));
    let lib = dir.join(format!("{name}{}", dll_suffix()));
    if let Ok(bytes) = std::fs::read(&lib) {
        return Ok((bytes, true));
    }
    let io = |e: std::io::Error, what: &Path| Error::Build(format!("{}: {e}", what.display()));
    std::fs::create_dir_all(cache).map_err(|e| io(e, cache))?;
    // Build in a private folder, then move it into place: concurrent exports never see a
    // half-written library.
    let tmp = cache.join(format!(".{name}-{key:016x}-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| io(e, &tmp))?;
    let src = tmp.join("lib.rs");
    std::fs::write(&src, source).map_err(|e| io(e, &src))?;
    let out = tmp.join(format!("{name}{}", dll_suffix()));
    let run = Command::new(&rustc)
        .args(FLAGS)
        .arg(format!("--crate-name={name}"))
        .arg("-o")
        .arg(&out)
        .arg(&src)
        .output()
        .map_err(|e| Error::Build(format!("cannot run `{}`: {e}", rustc.display())))?;
    if !run.status.success() {
        let msg = String::from_utf8_lossy(&run.stderr);
        return Err(Error::Build(format!(
            "rustc failed on the FMU glue (kept in {}):\n{msg}",
            tmp.display()
        )));
    }
    let bytes = std::fs::read(&out).map_err(|e| io(e, &out))?;
    match std::fs::rename(&tmp, &dir) {
        Ok(()) => {}
        // Another export won the race: its library is the same.
        Err(_) if lib.exists() => {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        Err(e) => return Err(io(e, &dir)),
    }
    Ok((bytes, false))
}
