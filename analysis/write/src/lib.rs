//! The one write path of every file a `sprung` command writes: the CLI's `simulate --out`,
//! every `--plot`, `fmu --out`, the report's files and the FMU cache's entries.
//!
//! [`write()`] creates a new file exclusively (`OpenOptions::create_new`: `O_CREAT | O_EXCL`,
//! which never follows a link and never opens an existing file) under an unpredictable name
//! ([`TEMP_PREFIX`] and 16 letters and digits from the operating system's random source) in
//! the target's own folder, writes it, syncs it, and renames it onto the target
//! ([`place`]), then syncs the folder. So:
//! - nothing is written through a symbolic link or into a special file (a FIFO, a device, a
//!   socket): the target itself is never opened;
//! - a target on another file system works (the temporary file is beside it, so the last
//!   step is a rename, never a copy);
//! - a failure or a kill at any instant leaves the target as it was or whole: the old file,
//!   or the new one (a killed run may leave its temporary file, under a name of the pattern
//!   [`is_temp_name`] recognises).
//!
//! What may stand at the target: nothing (the rename then refuses to replace anything that
//! appears meanwhile: `renameat2(RENAME_NOREPLACE)`, or a hard link where a file system
//! lacks it); a regular file only when `replace` is given (a command's `--force`, or a file
//! the program wrote itself: a report's listed file, a cache entry). A symbolic link, a
//! folder or a special file is refused whatever `replace` says ([`WriteError::Link`],
//! [`WriteError::Special`], [`WriteError::Folder`]). [`check`] makes the same test before a
//! command does its work, so that a refused target costs nothing.
//!
//! Beside it: [`TempDir`], a folder of the same kind of name (mode 0700) deleted on drop
//! unless kept, so that a run deletes only what it created; [`FolderLock`], an exclusive
//! lock on a folder (std's `File::try_lock` on an empty lock file inside it, released by
//! the kernel when the process dies); [`private_folder`], a folder only the current user
//! can write (created with mode 0700), for caches.
//!
//! Written by hand, on std, `getrandom` and `rustix` (safe system calls: `renameat2`, the
//! effective user id): `tempfile` creates files the same way, but draws their names from
//! `fastrand` (predictable, as its documentation says) and knows nothing of what may stand
//! at the target, which is the point of this crate.

use std::ffi::OsStr;
use std::fs::{self, DirBuilder, File, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::{DirBuilderExt, FileTypeExt, MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// The start of the name of every temporary file and folder this crate creates; 16 random
/// letters and digits follow ([`is_temp_name`]).
pub const TEMP_PREFIX: &str = ".sprung-tmp-";

/// Random characters in a temporary name.
const RANDOM_LEN: usize = 16;

/// The characters of the random part.
const ALPHABET: &[u8] = b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";

/// Names tried before giving up, and rounds of a target that keeps changing.
const ATTEMPTS: usize = 16;

/// A file or folder that could not be written, or a target that is refused.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// A regular file is at the target and replacing it was not asked for.
    #[error("{}: the file exists; pass --force to overwrite it", .0.display())]
    Exists(PathBuf),
    /// A symbolic link is at the target.
    #[error("{}: is a symbolic link; expected a regular file or a new name (a link is never written through or replaced, even with --force)", .0.display())]
    Link(PathBuf),
    /// A special file (FIFO, device, socket) is at the target.
    #[error("{}: is a {kind}, not a regular file; expected a regular file or a new name (a special file is never written into or replaced, even with --force)", path.display())]
    Special {
        /// The target.
        path: PathBuf,
        /// `FIFO`, `character device`, `block device`, `socket`.
        kind: &'static str,
    },
    /// A folder is at the target.
    #[error("{}: is a folder: expected a file name", .0.display())]
    Folder(PathBuf),
    /// The temporary file could not be created beside the target (no such folder, no
    /// permission).
    #[error("{}: cannot write ({source}): expected a path in an existing, writable folder", path.display())]
    Create {
        /// The target.
        path: PathBuf,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// Another I/O failure.
    #[error("{}: cannot {what}: {source}", path.display())]
    Io {
        /// Where.
        path: PathBuf,
        /// `read`, `write`, `lock`, `create`, `delete`.
        what: &'static str,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// Another run holds the lock.
    #[error("{}: another sprung run is writing this folder (it holds `{}`); expected one run at a time: wait for it to finish, or write elsewhere", dir.display(), lock.display())]
    Locked {
        /// The locked folder.
        dir: PathBuf,
        /// Its lock file.
        lock: PathBuf,
    },
    /// A file at the lock's name that is not an empty regular file.
    #[error("{}: exists and is not a sprung lock file (an empty file); expected it out of the way", .0.display())]
    NotALock(PathBuf),
    /// A folder that must be private is not.
    #[error("{}: {why}; expected a folder of your own that only you can write (e.g. `chmod go-w`)", path.display())]
    NotPrivate {
        /// The folder.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
}

fn ioe(path: &Path, what: &'static str) -> impl FnOnce(io::Error) -> WriteError {
    let path = path.to_path_buf();
    move |source| WriteError::Io { path, what, source }
}

/// The name of a special file's kind.
fn special_kind(t: fs::FileType) -> &'static str {
    if t.is_fifo() {
        "FIFO"
    } else if t.is_char_device() {
        "character device"
    } else if t.is_block_device() {
        "block device"
    } else if t.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

/// What stands at `path`: `Ok(false)` nothing, `Ok(true)` a regular file that `replace`
/// allows; anything else refused.
fn standing(path: &Path, replace: bool) -> Result<bool, WriteError> {
    let m = match fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::NotFound | io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(false)
        }
        Err(e) => return Err(ioe(path, "read")(e)),
    };
    let t = m.file_type();
    if t.is_symlink() {
        Err(WriteError::Link(path.to_path_buf()))
    } else if t.is_dir() {
        Err(WriteError::Folder(path.to_path_buf()))
    } else if !t.is_file() {
        Err(WriteError::Special {
            path: path.to_path_buf(),
            kind: special_kind(t),
        })
    } else if !replace {
        Err(WriteError::Exists(path.to_path_buf()))
    } else {
        Ok(true)
    }
}

/// Whether [`write()`] or [`place`] would accept the target `path` now: nothing there, or a
/// regular file when `replace`. A command calls it before its work; the write checks
/// again.
///
/// # Errors
/// The refusals of [`write()`].
pub fn check(path: &Path, replace: bool) -> Result<(), WriteError> {
    standing(path, replace).map(drop)
}

/// The folder a file goes in (`.` for a bare name).
pub fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// A fresh name: `prefix` and [`RANDOM_LEN`] random letters and digits.
fn random_name(prefix: &str) -> io::Result<String> {
    let mut b = [0u8; RANDOM_LEN];
    getrandom::fill(&mut b).map_err(|e| io::Error::other(e.to_string()))?;
    let mut s = String::with_capacity(prefix.len() + RANDOM_LEN);
    s.push_str(prefix);
    s.extend(
        b.iter()
            .map(|x| char::from(ALPHABET[usize::from(*x) % ALPHABET.len()])),
    );
    Ok(s)
}

/// Whether `name` is one this crate makes with `prefix` (e.g. [`TEMP_PREFIX`]): the prefix
/// and exactly 16 letters and digits. A cleaner of leftovers deletes only such names.
pub fn is_temp_name(name: &OsStr, prefix: &str) -> bool {
    name.to_str()
        .and_then(|n| n.strip_prefix(prefix))
        .is_some_and(|r| r.len() == RANDOM_LEN && r.bytes().all(|c| c.is_ascii_alphanumeric()))
}

/// A temporary file that is deleted on drop unless it was placed.
struct Temp {
    path: PathBuf,
    placed: bool,
}

impl Drop for Temp {
    fn drop(&mut self) {
        if !self.placed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Creates a new file in `dir` exclusively, under the first free name of `names`.
fn create_temp(
    dir: &Path,
    names: impl Iterator<Item = io::Result<String>>,
) -> io::Result<(File, Temp)> {
    let mut last = None;
    for name in names.take(ATTEMPTS) {
        let path = dir.join(name?);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(f) => {
                return Ok((
                    f,
                    Temp {
                        path,
                        placed: false,
                    },
                ))
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| io::Error::other("no free temporary name")))
}

/// Writes `bytes` to `path` through a new temporary file beside it, synced and renamed
/// into place (see the crate's docs). `replace`: an existing regular file at `path` may be
/// replaced (`--force`, or a file this program wrote).
///
/// # Errors
/// A refused target ([`WriteError::Exists`] without `replace`; [`WriteError::Link`],
/// [`WriteError::Special`], [`WriteError::Folder`] always), a folder that does not exist
/// or cannot be written ([`WriteError::Create`]), another I/O error. The target is then as
/// it was, and the temporary file is gone.
pub fn write(path: &Path, bytes: &[u8], replace: bool) -> Result<(), WriteError> {
    write_named(
        path,
        bytes,
        replace,
        std::iter::repeat_with(|| random_name(TEMP_PREFIX)),
    )
}

fn write_named(
    path: &Path,
    bytes: &[u8],
    replace: bool,
    names: impl Iterator<Item = io::Result<String>>,
) -> Result<(), WriteError> {
    check(path, replace)?;
    let (mut f, mut temp) =
        create_temp(folder_of(path), names).map_err(|source| WriteError::Create {
            path: path.to_path_buf(),
            source,
        })?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(ioe(path, "write"))?;
    drop(f);
    place(&temp.path, path, replace)?;
    temp.placed = true;
    Ok(())
}

/// Renames `from` to `to` without replacing anything at `to`.
fn rename_noreplace(from: &Path, to: &Path) -> io::Result<()> {
    #[cfg(any(target_os = "linux", target_os = "android"))]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        use rustix::io::Errno;
        match renameat_with(CWD, from, CWD, to, RenameFlags::NOREPLACE) {
            Ok(()) => return Ok(()),
            // A file system without RENAME_NOREPLACE: a hard link is just as exclusive.
            Err(e) if e == Errno::INVAL || e == Errno::NOSYS || e == Errno::NOTSUP => {}
            Err(e) => return Err(e.into()),
        }
    }
    fs::hard_link(from, to)?;
    let _ = fs::remove_file(from);
    Ok(())
}

/// Syncs a folder, so that a rename in it survives a crash (ignored where a file system
/// cannot).
pub fn sync_folder(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Moves the finished file `from` onto `to` (in the same file system: `from` is a
/// temporary file beside `to`, or in a folder of the same file system) with the checks of
/// [`write()`], then syncs `to`'s folder. A target that appears or changes meanwhile is
/// looked at again.
///
/// # Errors
/// The refusals of [`write()`], or the rename's failure.
pub fn place(from: &Path, to: &Path, replace: bool) -> Result<(), WriteError> {
    for _ in 0..ATTEMPTS {
        let res = if standing(to, replace)? {
            fs::rename(from, to)
        } else {
            rename_noreplace(from, to)
        };
        match res {
            Ok(()) => {
                sync_folder(folder_of(to));
                return Ok(());
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(ioe(to, "write")(e)),
        }
    }
    Err(ioe(to, "write")(io::Error::other(
        "the target keeps changing",
    )))
}

/// A folder of a random name ([`TEMP_PREFIX`]-style, with a prefix of the caller's),
/// created with mode 0700 and deleted with its contents on drop unless [`TempDir::keep`]
/// is called: a run deletes only the folders it created.
#[derive(Debug)]
pub struct TempDir {
    path: PathBuf,
    keep: bool,
}

impl TempDir {
    /// Creates a new folder `prefix` + 16 random letters and digits inside `dir`.
    ///
    /// # Errors
    /// `dir` cannot be written.
    pub fn new_in(dir: &Path, prefix: &str) -> Result<TempDir, WriteError> {
        let mut last = None;
        for _ in 0..ATTEMPTS {
            let path = dir.join(random_name(prefix).map_err(ioe(dir, "create"))?);
            match DirBuilder::new().mode(0o700).create(&path) {
                Ok(()) => return Ok(TempDir { path, keep: false }),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(ioe(dir, "create a folder in")(e)),
            }
        }
        Err(ioe(dir, "create a folder in")(last.unwrap_or_else(|| {
            io::Error::other("no free temporary name")
        })))
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Keeps the folder (for a look at a failed build): it is not deleted on drop.
    pub fn keep(mut self) -> PathBuf {
        self.keep = true;
        self.path.clone()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !self.keep {
            // `remove_dir_all` follows no link: a link planted inside is removed, not its
            // target's contents.
            let _ = fs::remove_dir_all(&self.path);
        }
    }
}

/// The open flags that make an `open` of an existing lock file refuse a link and never
/// block on a FIFO.
fn nofollow_flags() -> i32 {
    let f = rustix::fs::OFlags::NOFOLLOW | rustix::fs::OFlags::NONBLOCK;
    i32::try_from(f.bits()).unwrap_or(0)
}

/// An exclusive lock on a folder: std's `File::try_lock` (an `flock`) on an empty lock
/// file inside it, which the kernel releases when the process ends, however it ends. A
/// second run is refused at once ([`WriteError::Locked`]), never made to wait.
/// [`FolderLock::release`] deletes the lock file (if it is still the one locked) and then
/// unlocks; a run that locked a file removed meanwhile sees that and locks again.
#[derive(Debug)]
pub struct FolderLock {
    file: File,
    path: PathBuf,
    dir: PathBuf,
}

impl FolderLock {
    /// Locks `dir` through its lock file `name`, created if absent.
    ///
    /// # Errors
    /// [`WriteError::Locked`] when another process holds it; a link, a special file or a
    /// non-empty file at `name`; an I/O error.
    pub fn acquire(dir: &Path, name: &str) -> Result<FolderLock, WriteError> {
        let path = dir.join(name);
        for _ in 0..ATTEMPTS {
            let file = open_lock(&path)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    return Err(WriteError::Locked {
                        dir: dir.to_path_buf(),
                        lock: path,
                    })
                }
                Err(fs::TryLockError::Error(e)) => return Err(ioe(&path, "lock")(e)),
            }
            // Locked: but the file may have been removed (by the run that held it) between
            // the open and the lock; then this lock guards nothing, and the next round
            // opens the file that is there now.
            let held = file.metadata().map_err(ioe(&path, "read"))?;
            if let Ok(now) = fs::symlink_metadata(&path) {
                if now.dev() == held.dev() && now.ino() == held.ino() {
                    return Ok(FolderLock {
                        file,
                        path,
                        dir: dir.to_path_buf(),
                    });
                }
            }
        }
        Err(ioe(&path, "lock")(io::Error::other(
            "the lock file keeps changing",
        )))
    }

    /// The locked folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Deletes the lock file while it is still held, then unlocks.
    pub fn release(self) {
        drop(self);
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        if let (Ok(held), Ok(now)) = (self.file.metadata(), fs::symlink_metadata(&self.path)) {
            if now.dev() == held.dev() && now.ino() == held.ino() && now.len() == 0 {
                let _ = fs::remove_file(&self.path);
            }
        }
        // Closing the file (after this) releases the lock.
    }
}

/// Opens the lock file: a new one, or an existing empty regular file (never through a
/// link, never a special file).
fn open_lock(path: &Path) -> Result<File, WriteError> {
    match OpenOptions::new()
        .read(true)
        .write(true)
        .create_new(true)
        .open(path)
    {
        Ok(f) => return Ok(f),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
        Err(source) => {
            return Err(WriteError::Create {
                path: path.to_path_buf(),
                source,
            })
        }
    }
    standing(path, true)?;
    let f = OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(nofollow_flags())
        .open(path)
        .map_err(|e| {
            if e.raw_os_error() == Some(rustix::io::Errno::LOOP.raw_os_error()) {
                WriteError::Link(path.to_path_buf())
            } else {
                ioe(path, "open")(e)
            }
        })?;
    let m = f.metadata().map_err(ioe(path, "read"))?;
    if !m.is_file() {
        return Err(WriteError::Special {
            path: path.to_path_buf(),
            kind: special_kind(m.file_type()),
        });
    }
    if m.len() != 0 {
        return Err(WriteError::NotALock(path.to_path_buf()));
    }
    Ok(f)
}

/// The effective user id of this process.
pub fn current_uid() -> u32 {
    rustix::process::geteuid().as_raw()
}

/// Makes sure `dir` is a folder of the current user's that nobody else can write: when
/// absent it is created, with its missing parents, with mode 0700; it is refused when it
/// is owned by another user or writable by its group or by others. `link_ok`: whether
/// `dir` may be a symbolic link to such a folder (a folder the user named may; one at a
/// fixed name in a shared temporary folder may not, since anyone can plant that link).
///
/// # Errors
/// [`WriteError::NotPrivate`], or the folder cannot be created or read.
pub fn private_folder(dir: &Path, link_ok: bool) -> Result<(), WriteError> {
    match DirBuilder::new().recursive(true).mode(0o700).create(dir) {
        Ok(()) => {}
        Err(e) => return Err(ioe(dir, "create")(e)),
    }
    let not = |why: String| WriteError::NotPrivate {
        path: dir.to_path_buf(),
        why,
    };
    let l = fs::symlink_metadata(dir).map_err(ioe(dir, "read"))?;
    if l.file_type().is_symlink() && !link_ok {
        return Err(not("is a symbolic link".into()));
    }
    let m = fs::metadata(dir).map_err(ioe(dir, "read"))?;
    if !m.is_dir() {
        return Err(not("is not a folder".into()));
    }
    let me = current_uid();
    if m.uid() != me {
        return Err(not(format!(
            "is owned by user id {}, not by you (user id {me})",
            m.uid()
        )));
    }
    if m.mode() & 0o022 != 0 {
        return Err(not(format!(
            "is writable by its group or by others (mode {:o})",
            m.mode() & 0o7777
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::{symlink, PermissionsExt};

    /// A fresh folder of this test's own.
    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "sprung-write-{}-{name}-{}",
            std::process::id(),
            random_name("").unwrap()
        ));
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn fifo(p: &Path) {
        rustix::fs::mkfifoat(rustix::fs::CWD, p, rustix::fs::Mode::from_raw_mode(0o600)).unwrap();
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_new_file_is_written_whole_and_leaves_no_temporary() {
        let d = temp("new");
        let p = d.join("a.csv");
        write(&p, b"x,y\n", false).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"x,y\n");
        assert_eq!(names(&d), ["a.csv"]);
        // A bare name goes in the current folder's; a missing folder is named.
        let e = write(&d.join("no/such/b.csv"), b"", false).unwrap_err();
        assert!(matches!(e, WriteError::Create { .. }), "{e:?}");
        assert!(e
            .to_string()
            .ends_with("expected a path in an existing, writable folder"));
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_existing_file_needs_replace() {
        let d = temp("existing");
        let p = d.join("mine.csv");
        fs::write(&p, "my data").unwrap();
        let e = write(&p, b"new", false).unwrap_err();
        assert!(matches!(&e, WriteError::Exists(q) if *q == p), "{e:?}");
        assert!(e.to_string().contains("pass --force"));
        assert_eq!(fs::read_to_string(&p).unwrap(), "my data");
        assert!(check(&p, false).is_err() && check(&p, true).is_ok());
        write(&p, b"new", true).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(names(&d), ["mine.csv"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_link_at_the_target_is_refused_even_with_replace() {
        let d = temp("link");
        let victim = d.join("victim.txt");
        fs::write(&victim, "precious").unwrap();
        let link = d.join("out.csv");
        symlink(&victim, &link).unwrap();
        let dangling = d.join("dangling.csv");
        symlink(d.join("nowhere"), &dangling).unwrap();
        for replace in [false, true] {
            for p in [&link, &dangling] {
                let e = write(p, b"evil", replace).unwrap_err();
                assert!(matches!(&e, WriteError::Link(q) if q == p), "{e:?}");
                assert!(e.to_string().contains("symbolic link"));
            }
        }
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(!d.join("nowhere").exists());
        assert_eq!(names(&d), ["dangling.csv", "out.csv", "victim.txt"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_fifo_or_a_folder_at_the_target_is_refused() {
        let d = temp("fifo");
        let p = d.join("pipe.csv");
        fifo(&p);
        for replace in [false, true] {
            let e = write(&p, b"x", replace).unwrap_err();
            assert!(
                matches!(&e, WriteError::Special { kind: "FIFO", .. }),
                "{e:?}"
            );
        }
        assert!(fs::symlink_metadata(&p).unwrap().file_type().is_fifo());
        let sub = d.join("sub");
        fs::create_dir(&sub).unwrap();
        assert!(matches!(
            write(&sub, b"x", true),
            Err(WriteError::Folder(_))
        ));
        assert_eq!(names(&d), ["pipe.csv", "sub"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn temporaries_are_created_exclusively_never_through_a_planted_link() {
        let d = temp("planted");
        let victim = d.join("victim.txt");
        fs::write(&victim, "precious").unwrap();
        // Links planted at the first names tried: each is skipped, never written through.
        let planted: Vec<String> = (0..3).map(|i| format!(".planted-{i}")).collect();
        for n in &planted {
            symlink(&victim, d.join(n)).unwrap();
        }
        let tries = planted.iter().cloned().chain(["free".to_string()]).map(Ok);
        let p = d.join("out.csv");
        write_named(&p, b"data", false, tries).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "data");
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        for n in &planted {
            assert!(fs::symlink_metadata(d.join(n))
                .unwrap()
                .file_type()
                .is_symlink());
        }
        assert!(!d.join("free").exists());
        // Only taken names: refused, nothing written.
        let tries = planted.iter().cloned().map(Ok);
        let e = write_named(&d.join("b.csv"), b"data", false, tries).unwrap_err();
        assert!(matches!(e, WriteError::Create { .. }), "{e:?}");
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        assert!(!d.join("b.csv").exists());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn temporary_names_are_random_and_recognised() {
        let a = random_name(TEMP_PREFIX).unwrap();
        let b = random_name(TEMP_PREFIX).unwrap();
        assert_ne!(a, b);
        assert!(is_temp_name(OsStr::new(&a), TEMP_PREFIX));
        assert!(!is_temp_name(OsStr::new(".sprung-tmp-short"), TEMP_PREFIX));
        assert!(!is_temp_name(
            OsStr::new(".sprung-tmp-abcdefghijklmno!"),
            TEMP_PREFIX
        ));
        assert!(!is_temp_name(OsStr::new("report"), TEMP_PREFIX));
    }

    /// A folder of its own on another file system than the temporary folder (/dev/shm),
    /// or `None` (with a note) where there is none.
    pub(crate) fn other_fs(name: &str) -> Option<PathBuf> {
        let shm = Path::new("/dev/shm");
        let tmp_dev = fs::metadata(std::env::temp_dir()).ok()?.dev();
        match fs::metadata(shm) {
            Ok(m) if m.is_dir() && m.dev() != tmp_dev => {
                let d = shm.join(format!(
                    "sprung-write-{}-{name}-{}",
                    std::process::id(),
                    random_name("").ok()?
                ));
                fs::create_dir(&d).ok()?;
                Some(d)
            }
            _ => {
                println!(
                    "note: no /dev/shm on another file system than the temporary folder; skipped"
                );
                None
            }
        }
    }

    #[test]
    fn a_target_on_another_file_system_is_renamed_into_place() {
        let Some(far) = other_fs("cross") else {
            return;
        };
        let near = temp("cross");
        let victim = near.join("victim.txt");
        fs::write(&victim, "precious").unwrap();
        // A link there to a file here: refused, its target untouched.
        symlink(&victim, far.join("linked.csv")).unwrap();
        let e = write(&far.join("linked.csv"), b"evil", true).unwrap_err();
        assert!(matches!(e, WriteError::Link(_)), "{e:?}");
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        // A new file and a replaced one: whole, no temporary left.
        let p = far.join("out.csv");
        write(&p, b"one", false).unwrap();
        write(&p, b"two", true).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(names(&far), ["linked.csv", "out.csv"]);
        fs::remove_dir_all(&far).unwrap();
        fs::remove_dir_all(&near).unwrap();
    }

    #[test]
    fn place_never_replaces_what_appears_without_replace() {
        let d = temp("place");
        let from = d.join("from");
        fs::write(&from, "new").unwrap();
        let to = d.join("to");
        fs::write(&to, "old").unwrap();
        assert!(matches!(
            place(&from, &to, false),
            Err(WriteError::Exists(_))
        ));
        assert_eq!(fs::read_to_string(&to).unwrap(), "old");
        place(&from, &to, true).unwrap();
        assert_eq!(fs::read_to_string(&to).unwrap(), "new");
        assert!(!from.exists());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn temp_dirs_are_deleted_unless_kept() {
        let d = temp("tempdir");
        let t = TempDir::new_in(&d, ".x-").unwrap();
        fs::write(t.path().join("f"), "x").unwrap();
        let p = t.path().to_path_buf();
        assert!(is_temp_name(p.file_name().unwrap(), ".x-"));
        assert_eq!(
            fs::metadata(&p).unwrap().permissions().mode() & 0o777,
            0o700
        );
        drop(t);
        assert!(!p.exists());
        let kept = TempDir::new_in(&d, ".x-").unwrap().keep();
        assert!(kept.is_dir());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_held_lock_refuses_a_second_and_is_gone_after() {
        let d = temp("lock");
        let a = FolderLock::acquire(&d, ".lock").unwrap();
        let e = FolderLock::acquire(&d, ".lock").unwrap_err();
        assert!(matches!(e, WriteError::Locked { .. }), "{e:?}");
        assert!(e.to_string().contains("another sprung run"));
        a.release();
        assert_eq!(names(&d), Vec::<String>::new());
        // A leftover (empty) lock file of a killed run is taken over.
        fs::write(d.join(".lock"), "").unwrap();
        FolderLock::acquire(&d, ".lock").unwrap().release();
        // A link, a FIFO or a file with content at the lock's name: refused, untouched.
        let victim = d.join("victim");
        fs::write(&victim, "").unwrap();
        symlink(&victim, d.join(".l1")).unwrap();
        assert!(matches!(
            FolderLock::acquire(&d, ".l1"),
            Err(WriteError::Link(_))
        ));
        fifo(&d.join(".l2"));
        assert!(matches!(
            FolderLock::acquire(&d, ".l2"),
            Err(WriteError::Special { .. })
        ));
        fs::write(d.join(".l3"), "mine").unwrap();
        assert!(matches!(
            FolderLock::acquire(&d, ".l3"),
            Err(WriteError::NotALock(_))
        ));
        assert_eq!(fs::read_to_string(d.join(".l3")).unwrap(), "mine");
        assert_eq!(names(&d), [".l1", ".l2", ".l3", "victim"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn private_folders_are_created_0700_and_checked() {
        let d = temp("private");
        let p = d.join("a/b");
        private_folder(&p, false).unwrap();
        assert_eq!(
            fs::metadata(&p).unwrap().permissions().mode() & 0o777,
            0o700
        );
        fs::set_permissions(&p, fs::Permissions::from_mode(0o775)).unwrap();
        let e = private_folder(&p, false).unwrap_err();
        assert!(matches!(e, WriteError::NotPrivate { .. }), "{e:?}");
        assert!(e.to_string().contains("writable by its group"), "{e}");
        fs::set_permissions(&p, fs::Permissions::from_mode(0o755)).unwrap();
        private_folder(&p, false).unwrap();
        let link = d.join("link");
        symlink(&p, &link).unwrap();
        assert!(private_folder(&link, true).is_ok());
        let e = private_folder(&link, false).unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        fs::remove_dir_all(&d).unwrap();
    }
}
