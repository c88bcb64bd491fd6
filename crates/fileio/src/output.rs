//! Output files: whole or not at all, and written to what the path names.
//!
//! A regular file, or a path where nothing is yet, is written to a temporary file beside it and
//! renamed into place, so a reader never sees half a file. The temporary file has a random name,
//! `.NAME.XXXXXX.tmp`, and is created exclusively, so a link planted under a guessed name cannot
//! redirect the write. A symlink is followed and its target replaced, so the link stays a link. A
//! character device (`/dev/null`), a FIFO or an open descriptor (`/dev/stdout`) is written
//! through, never replaced, and `-` is standard output. The temporary file is removed on every error, and on SIGINT, SIGTERM and
//! SIGHUP once [`remove_temp_files_on_signals`] runs; only SIGKILL, which no process can catch,
//! leaves one behind. A [`Scratch`] folder is removed the same way.

use std::fs::{self, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// The output path that means standard output.
pub const STDOUT: &str = "-";

/// Where [`write_atomic`] writes a path, by what the path names.
enum Target {
    /// `-`.
    Stdout,
    /// A character device, a FIFO or one of the process's open descriptors, written through.
    Stream,
    /// A regular file (its permissions kept) or a new one, replaced by a renamed temporary file.
    File { target: PathBuf, permissions: Option<fs::Permissions> },
}

fn target_of(path: &Path) -> io::Result<Target> {
    if path.as_os_str() == STDOUT {
        return Ok(Target::Stdout);
    }
    match fs::metadata(path) {
        Ok(m) if is_stream(&m.file_type()) || (m.is_file() && names_a_descriptor(path)) => Ok(Target::Stream),
        Ok(m) if m.is_file() => {
            Ok(Target::File { target: fs::canonicalize(path)?, permissions: Some(m.permissions()) })
        }
        Ok(m) if m.is_dir() => Err(refused("is a folder")),
        Ok(_) => Err(refused("is neither a regular file, a character device nor a FIFO")),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            Ok(Target::File { target: link_target(path)?, permissions: None })
        }
        Err(e) => Err(e),
    }
}

/// Writes `path` as the module describes: atomically for a regular file or a new one, through
/// a character device, a FIFO or a descriptor, to standard output for `-`. A folder or another kind of file
/// is refused with [`io::ErrorKind::InvalidInput`].
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    let (target, permissions) = match target_of(path)? {
        Target::Stdout => {
            let mut out = BufWriter::new(io::stdout().lock());
            write(&mut out)?;
            return out.flush();
        }
        Target::Stream => {
            // Appending, so that `-o /dev/stdout >> log` adds to the log rather than overwriting it.
            let mut out = BufWriter::new(OpenOptions::new().append(true).open(path)?);
            write(&mut out)?;
            return out.flush();
        }
        Target::File { target, permissions } => (target, permissions),
    };
    let (tmp, _listed) = temp_file_beside(&target)?;
    if let Some(permissions) = permissions {
        tmp.as_file().set_permissions(permissions)?;
    }
    let mut out = BufWriter::new(tmp.as_file());
    write(&mut out)?;
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    let _handler = hold_off_handler();
    tmp.persist(&target).map(drop).map_err(|e| e.error)
}

/// Whether [`write_atomic`] could write `path`, asked before a long run so that the run does not
/// fail at its end: a regular or new file when a temporary file can be made beside it (made,
/// listed for the signal handler and removed at once); standard output, a device, a FIFO or a
/// descriptor always; a folder or another kind of file never.
pub fn check_writable(path: &Path) -> io::Result<()> {
    match target_of(path)? {
        Target::Stdout | Target::Stream => Ok(()),
        Target::File { target, .. } => temp_file_beside(&target).map(drop),
    }
}

/// A new temporary file beside `target`, listed for the signal handler. A missing folder is
/// named as such, not by the temporary file's name.
fn temp_file_beside(target: &Path) -> io::Result<(tempfile::NamedTempFile, Listed)> {
    let (dir, prefix) = beside(target)?;
    listed(|| temp_builder(&prefix, 0o666).tempfile_in(dir)).map_err(|e| not_created(e, dir, "file"))
}

/// Why a temporary `what` (file, folder) could not be made in `dir`: a missing `dir` named as
/// such, else the error without the temporary name tempfile appends.
fn not_created(e: io::Error, dir: &Path, what: &str) -> io::Error {
    if e.kind() == io::ErrorKind::NotFound && !dir.exists() {
        io::Error::new(e.kind(), format!("its folder {} does not exist", dir.display()))
    } else {
        io::Error::new(e.kind(), format!("cannot create a {what} in {}: {}", dir.display(), inner_message(&e)))
    }
}

/// An I/O error's message without the path tempfile appends to it.
fn inner_message(e: &io::Error) -> String {
    let text = e.to_string();
    match text.find(" at path ") {
        Some(at) => text[..at].to_string(),
        None => text,
    }
}

/// Removes the output `path` as [`write_atomic`] would replace it: a regular file, or a symlink's
/// target (the link stays); a device, a FIFO or a descriptor is left alone, and so is nothing.
pub fn remove_output(path: &Path) -> io::Result<()> {
    match fs::metadata(path) {
        Ok(m) if m.is_file() && !names_a_descriptor(path) => fs::remove_file(fs::canonicalize(path)?),
        Ok(m) if m.is_dir() => Err(refused("is a folder")),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// Writes the folder `dir` as a whole: `write` fills a new temporary folder beside it, which
/// then takes its place. An existing `dir` must hold nothing but files named in `names` (an
/// earlier run's output) and is replaced whole; a folder holding anything else is refused with
/// [`io::ErrorKind::InvalidInput`], as are `-` and a path to something other than a folder.
pub fn write_folder_atomic(dir: &Path, names: &[&str], write: impl FnOnce(&Path) -> io::Result<()>) -> io::Result<()> {
    let (target, permissions) = folder_target(dir, names)?;
    let (parent, prefix) = beside(&target)?;
    let (fresh, _fresh_listed) = temp_folder_in(parent, &prefix, 0o777)?;
    if let Some(permissions) = &permissions {
        fs::set_permissions(fresh.path(), permissions.clone())?;
    }
    write(fresh.path())?;
    if permissions.is_none() {
        let _handler = hold_off_handler();
        fs::rename(fresh.path(), &target)?;
        let _ = fresh.keep();
        return Ok(());
    }
    // The old folder moves into a slot of its own so that the new one can take its name; the
    // slot is removed afterwards, or by the signal handler, never while the swap is under way.
    let (old, old_listed) = listed(|| temp_builder(&prefix, 0o700).tempdir_in(parent))?;
    let mut handler = hold_off_handler();
    fs::rename(&target, old.path())?;
    if let Err(e) = fs::rename(fresh.path(), &target) {
        if fs::rename(old.path(), &target).is_err() {
            old_listed.unlist(&mut handler);
            let kept = old.keep();
            return Err(io::Error::new(e.kind(), format!("{e} (the folder it held is now {})", kept.display())));
        }
        return Err(e);
    }
    let _ = fresh.keep();
    drop(handler);
    // Still listed while it goes, so that a signal now finishes the removal.
    drop(old);
    Ok(())
}

/// Whether [`write_folder_atomic`] could write `dir` with `names`, asked before a long run so
/// that the run does not fail at its end: its refusals, and a temporary folder made where it
/// would make one (listed for the signal handler and removed at once).
pub fn check_folder_writable(dir: &Path, names: &[&str]) -> io::Result<()> {
    let (target, _) = folder_target(dir, names)?;
    let (parent, prefix) = beside(&target)?;
    temp_folder_in(parent, &prefix, 0o700).map(drop)
}

/// A new temporary folder in `parent`, listed for the signal handler. A missing `parent` is
/// named as such, not by the temporary folder's name.
fn temp_folder_in(parent: &Path, prefix: &str, mode: u32) -> io::Result<(tempfile::TempDir, Listed)> {
    listed(|| temp_builder(prefix, mode).tempdir_in(parent)).map_err(|e| not_created(e, parent, "folder"))
}

/// The folder [`write_folder_atomic`] replaces or makes for `dir` (a link followed), with the
/// permissions of the one it replaces; its refusals.
fn folder_target(dir: &Path, names: &[&str]) -> io::Result<(PathBuf, Option<fs::Permissions>)> {
    if dir.as_os_str() == STDOUT {
        return Err(refused("a folder cannot be standard output"));
    }
    match fs::metadata(dir) {
        Ok(m) if m.is_dir() => {
            let canonical = fs::canonicalize(dir)?;
            // Replaced, the folder a shell stands in would be left deleted under it.
            if std::env::current_dir().is_ok_and(|here| here.starts_with(&canonical)) {
                return Err(refused("is the current folder, or holds it: give a folder beside or below it"));
            }
            for entry in fs::read_dir(dir)? {
                let entry = entry?;
                let name = entry.file_name();
                if !(entry.file_type()?.is_file() && names.iter().any(|n| name == *n)) {
                    return Err(refused(&format!(
                        "holds {name:?}, which is not one of the files written here ({}): give a new or empty folder",
                        names.join(", ")
                    )));
                }
            }
            Ok((canonical, Some(m.permissions())))
        }
        Ok(_) => Err(refused("is not a folder")),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok((link_target(dir)?, None)),
        Err(e) if e.kind() == io::ErrorKind::NotADirectory => Err(refused("lies under a file, not a folder")),
        Err(e) => Err(e),
    }
}

/// A temporary folder for a run's own work (a helper's script and what it answers), never
/// output: removed when dropped, and by the signal handler of [`remove_temp_files_on_signals`].
pub struct Scratch {
    dir: tempfile::TempDir,
    _listed: Listed,
}

impl Scratch {
    /// Creates an empty folder in the system's temporary folder, named `pointlight-XXXXXX`.
    pub fn new() -> io::Result<Scratch> {
        let (dir, listed) = listed(|| tempfile::Builder::new().prefix("pointlight-").tempdir())?;
        Ok(Scratch { dir, _listed: listed })
    }

    /// Where the folder is.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }
}

/// Installs handlers of SIGINT, SIGTERM and SIGHUP that remove the temporary files and folders
/// being written, then end the process as the signal would have. A binary calls it first.
#[cfg(unix)]
pub fn remove_temp_files_on_signals() -> io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            // Held until the process ends, so that no rename into place starts meanwhile.
            let live = live();
            for path in live.iter() {
                let _ = fs::remove_file(path).or_else(|_| fs::remove_dir_all(path));
            }
            if let Some(note) = SIGNAL_NOTE.get() {
                note();
            }
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            signal_hook::low_level::exit(128 + signal);
        }
    });
    Ok(())
}

/// Without Unix signals there is nothing to install: Ctrl-C ends the process, and a temporary
/// file can be left behind as after SIGKILL.
#[cfg(not(unix))]
pub fn remove_temp_files_on_signals() -> io::Result<()> {
    Ok(())
}

/// What the signal handler prints before the process ends ([`before_signal_exit`]).
static SIGNAL_NOTE: std::sync::OnceLock<Box<dyn Fn() + Send + Sync>> = std::sync::OnceLock::new();

/// Has the signal handler of [`remove_temp_files_on_signals`] call `note` (say, print what an
/// interactive command saved) after removing the temporary files and before the process ends.
/// Only the first call counts.
pub fn before_signal_exit(note: impl Fn() + Send + Sync + 'static) {
    let _ = SIGNAL_NOTE.set(Box::new(note));
}

/// Temporary paths being written, for the signal handler to remove.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Keeps the signal handler waiting while a temporary file or folder moves into place, so that
/// it never removes what is already in place nor stops a move half done.
fn hold_off_handler() -> MutexGuard<'static, Vec<PathBuf>> {
    live()
}

/// A temporary file or folder's place in [`LIVE`], from its creation until this is dropped.
struct Listed(PathBuf);

/// Creates a temporary file or folder and lists it in one step, so that no signal falls between.
fn listed<T: AsRef<Path>>(create: impl FnOnce() -> io::Result<T>) -> io::Result<(T, Listed)> {
    let mut live = live();
    let item = create()?;
    let path = item.as_ref().to_owned();
    live.push(path.clone());
    Ok((item, Listed(path)))
}

impl Listed {
    /// Takes the path off the list while the caller holds it (see [`hold_off_handler`]).
    fn unlist(self, live: &mut Vec<PathBuf>) {
        live.retain(|p| *p != self.0);
        std::mem::forget(self);
    }
}

impl Drop for Listed {
    fn drop(&mut self) {
        live().retain(|p| *p != self.0);
    }
}

/// The folder of `path` and the prefix of a temporary file beside it, `.NAME.`.
fn beside(path: &Path) -> io::Result<(&Path, String)> {
    let name = path.file_name().ok_or_else(|| refused("has no file name"))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Ok((dir, format!(".{}.", name.to_string_lossy())))
}

/// `PREFIX` + 6 random characters + `.tmp`, created with `mode` less the umask, as the file or
/// folder it becomes would be created.
#[cfg_attr(not(unix), allow(unused_variables))]
fn temp_builder(prefix: &str, mode: u32) -> tempfile::Builder<'_, 'static> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(prefix).suffix(".tmp");
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(mode));
    builder
}

#[cfg(unix)]
fn is_stream(file_type: &fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    file_type.is_char_device() || file_type.is_fifo()
}

#[cfg(not(unix))]
fn is_stream(_: &fs::FileType) -> bool {
    false
}

/// Whether `path` is one of the process's open files (`/dev/stdout`, `/dev/fd/N`,
/// `/proc/self/fd/N`): one the shell opened, perhaps to append, so it is written through, never
/// replaced, even when it is a regular file.
fn names_a_descriptor(path: &Path) -> bool {
    let Some(dir) = path.parent() else { return false };
    let proc_fd =
        dir.file_name() == Some("fd".as_ref()) && dir.parent().and_then(Path::parent) == Some("/proc".as_ref());
    proc_fd || dir == Path::new("/dev/fd") || path == Path::new("/dev/stdout") || path == Path::new("/dev/stderr")
}

/// Where a path that does not exist leads: itself, or the end of its chain of symlinks.
fn link_target(path: &Path) -> io::Result<PathBuf> {
    let mut at = path.to_path_buf();
    // As many links as Linux follows before it gives up (ELOOP).
    for _ in 0..40 {
        match fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&at)?;
                at = match at.parent() {
                    Some(dir) => dir.join(link),
                    None => link,
                };
            }
            _ => return Ok(at),
        }
    }
    Err(refused("is a loop of symlinks"))
}

fn refused(why: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, why.to_string())
}
