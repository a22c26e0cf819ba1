//! A command's output folder: whose it is, who writes it, and how it is replaced.
//!
//! - **Ownership.** A folder is the tool's when it holds the tool's marker file [`MARKER`]
//!   (`.railimpact-output.json`: the command and build that wrote it, and each file it wrote with
//!   its size and digest). The tool replaces only a folder that is missing, empty, or marked and
//!   holding nothing but the files its marker lists, unchanged. Any other folder (unmarked, or
//!   holding a file the tool did not write, or a file changed since) is refused, naming the entry,
//!   exit code 2, before any computing: [`OutputDir::begin`] is called before the work.
//! - **One writer.** The lock `.<name>.railimpact-lock` beside the folder is taken by
//!   [`OutputDir::begin`] and held until the folder is in place; a second command writing the
//!   same folder meanwhile is refused. The lock file is removed when its holder ends.
//! - **As a unit.** The files are written into `.<name>.railimpact-tmp` beside the folder (marked
//!   from its creation), and [`OutputDir::commit`] swaps it in: where the kernel can exchange two
//!   names atomically (Linux `renameat2(RENAME_EXCHANGE)`), with one exchange, else by moving the
//!   old folder to `.<name>.railimpact-old` and the new one in. A reader sees the old run or the
//!   new one, never a mix; a writer killed at any point leaves names the next writer recognises
//!   by their marker: an unfinished folder is removed, an old folder moved aside is put back (or
//!   removed once the new one is in place).
//!
//! These names are exact, not patterns: nothing else beside the folder is ever touched, and a
//! temporary name that does not carry the marker is refused as in the way, never removed.

use super::output::{output_error, parent_of, step_done};
use crate::error::{Error, OutputProblem, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The marker file of a folder the tool wrote.
pub const MARKER: &str = ".railimpact-output.json";

/// What the marker says the tool wrote a folder with.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Marker {
    /// Always `"railimpact"`.
    written_by: String,
    version: String,
    build_id: String,
    /// The command line of the process that wrote the folder.
    command: Vec<String>,
    /// False while the folder is being written.
    complete: bool,
    /// Each file the tool wrote: its size and digest ([`crate::digest`]).
    files: BTreeMap<String, FileMark>,
}

/// One written file as the marker records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct FileMark {
    bytes: u64,
    digest: String,
    /// Modification time in nanoseconds since the epoch: a file whose size and time are those
    /// recorded is taken as unchanged without reading it.
    modified_ns: u128,
}

impl Marker {
    fn new(complete: bool, files: BTreeMap<String, FileMark>) -> Marker {
        Marker {
            written_by: "railimpact".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            build_id: crate::build_id::build_id(),
            command: std::env::args().collect(),
            complete,
            files,
        }
    }

    /// The marker of folder `dir`, if it holds one of the tool's.
    fn read(dir: &Path) -> Option<Marker> {
        let text = crate::limits::read_text(&dir.join(MARKER), crate::limits::TEXT_FILE_MAX_BYTES).ok()?;
        serde_json::from_str::<Marker>(&text).ok().filter(|m| m.written_by == "railimpact")
    }

    fn write(&self, dir: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).expect("a marker serialises");
        let tmp = dir.join(format!("{MARKER}.railimpact-tmp"));
        std::fs::write(&tmp, json)?;
        std::fs::rename(tmp, dir.join(MARKER))
    }
}

fn modified_ns(m: &std::fs::Metadata) -> u128 {
    m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map_or(0, |d| d.as_nanos())
}

fn mark_of(path: &Path) -> std::io::Result<FileMark> {
    let m = std::fs::metadata(path)?;
    Ok(FileMark { bytes: m.len(), digest: crate::digest::digest_file(path)?, modified_ns: modified_ns(&m) })
}

/// Is the file at `path` the one `mark` records (size and time, or else size and digest)?
fn unchanged(path: &Path, mark: &FileMark) -> bool {
    let Ok(m) = std::fs::symlink_metadata(path) else { return false };
    if !m.is_file() || m.len() != mark.bytes {
        return false;
    }
    modified_ns(&m) == mark.modified_ns || crate::digest::digest_file(path).is_ok_and(|d| d == mark.digest)
}

fn problem(path: &Path, problem: OutputProblem) -> Error {
    Error::OutputPath { path: path.to_path_buf(), problem }
}

fn entries(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir)? {
        names.push(e?.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    Ok(names)
}

/// Can the folder at `target` (reported as `given`) be replaced: missing, empty, or marked and
/// holding only its marker's files, unchanged?
fn check_replaceable(target: &Path, given: &Path) -> Result<()> {
    let names = match entries(target) {
        Ok(n) => n,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(output_error(given, e)),
    };
    let Some(first) = names.first() else { return Ok(()) };
    let Some(marker) = Marker::read(target) else {
        return Err(problem(given, OutputProblem::NotOurs { entry: first.clone() }));
    };
    for name in names.iter().filter(|n| *n != MARKER) {
        match marker.files.get(name) {
            None => return Err(problem(given, OutputProblem::Foreign { entry: name.clone() })),
            Some(mark) if !unchanged(&target.join(name), mark) => {
                return Err(problem(given, OutputProblem::Changed { entry: name.clone() }))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Where a folder at `path` lands: links followed, an existing folder by its canonical path (so
/// that `.` has a name and a parent); refuses a file and the root.
fn dir_target(path: &Path) -> Result<PathBuf> {
    let target = super::output::follow_links(path)?;
    let target = match std::fs::metadata(&target) {
        Ok(m) if !m.is_dir() => return Err(problem(path, OutputProblem::IsFile)),
        Ok(_) => std::fs::canonicalize(&target).map_err(|e| output_error(path, e))?,
        Err(_) => target,
    };
    if target.file_name().is_none() {
        return Err(problem(path, OutputProblem::NoName));
    }
    Ok(target)
}

/// The exact name `.<folder>.railimpact-<what>` beside folder `target`.
pub fn beside(target: &Path, what: &str) -> PathBuf {
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    parent_of(target).join(format!(".{name}.railimpact-{what}"))
}

/// The name `.<folder>.railimpact-<what>` beside the folder `path` names (links followed, `.`
/// resolved), for files that belong with an output folder (a run's checkpoint).
pub fn beside_output(path: &Path, what: &str) -> Result<PathBuf> {
    Ok(beside(&dir_target(path)?, what))
}

/// Removes folder `dir` if it carries the tool's marker, or holds nothing but a marker being
/// written (a writer killed as it made the folder); refuses it as in the way otherwise. Nothing
/// there: nothing to do.
pub fn remove_marked(dir: &Path, given: &Path) -> Result<()> {
    let marker_tmp = format!("{MARKER}.railimpact-tmp");
    let unmarked_but_ours = || entries(dir).is_ok_and(|names| names.iter().all(|n| *n == marker_tmp));
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(output_error(given, e)),
        Ok(m) if m.is_dir() && (Marker::read(dir).is_some() || unmarked_but_ours()) => {}
        Ok(_) => return Err(problem(given, OutputProblem::InTheWay { path: dir.to_path_buf() })),
    }
    std::fs::remove_dir_all(dir).map_err(|e| output_error(given, e))
}

/// Marks a new folder `dir` as the tool's (for folders that are not outputs, such as a checkpoint).
pub fn mark_new(dir: &Path) -> std::io::Result<()> {
    Marker::new(false, BTreeMap::new()).write(dir)
}

/// The lock of one output folder: `.<name>.railimpact-lock`, held while its [`OutputDir`] lives,
/// removed when it ends.
#[derive(Debug)]
struct Lock {
    path: PathBuf,
    file: std::fs::File,
}

impl Lock {
    /// Takes the lock at `path`, or refuses when another process holds it (or a file of that
    /// name is not the tool's).
    fn take(path: &Path, given: &Path) -> Result<Lock> {
        use std::io::{Read, Seek, Write};
        let mut file = super::output::lock_exact(path, given)?;
        let mut text = String::new();
        let _ = file.read_to_string(&mut text);
        if !(text.is_empty() || text.starts_with(LOCK_TEXT)) {
            return Err(problem(given, OutputProblem::InTheWay { path: path.to_path_buf() }));
        }
        file.set_len(0).and_then(|_| file.rewind()).map_err(|e| output_error(given, e))?;
        let _ = writeln!(file, "{LOCK_TEXT} {}", std::process::id());
        Ok(Lock { path: path.to_path_buf(), file })
    }
}

/// What a lock file of the tool's begins with.
const LOCK_TEXT: &str = "railimpact output lock, held by process";

impl Drop for Lock {
    fn drop(&mut self) {
        // Removed while still held: a process that opened it meanwhile finds it gone and retries.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

/// A command's output folder being written: taken (checked and locked) before the work,
/// files written into [`OutputDir::path`], and [`OutputDir::commit`] puts them all in place at
/// once. Dropped without a commit, it removes what it wrote and leaves the folder as it was.
#[derive(Debug)]
pub struct OutputDir {
    /// The folder as given.
    given: PathBuf,
    /// Where it lands (symbolic links followed).
    target: PathBuf,
    tmp: PathBuf,
    committed: bool,
    /// Held until the commit ends (declared last: dropped after the temporary is removed).
    _lock: Lock,
}

impl OutputDir {
    /// Checks that `path` may be written (see the module's text), takes its lock, sets right what
    /// a killed writer left, and opens the temporary folder. Call it before the work: every
    /// refusal comes here, with nothing written.
    pub fn begin(path: &Path) -> Result<OutputDir> {
        let target = dir_target(path)?;
        let parent = parent_of(&target).to_path_buf();
        // Read-only checks first: a refusal leaves nothing behind (not even a parent folder).
        check_replaceable(&target, path)?;
        super::output::check_creatable(&parent, path)?;
        let lock_path = beside(&target, "lock");
        if let Ok(f) = std::fs::File::open(&lock_path) {
            if let Err(std::fs::TryLockError::WouldBlock) = f.try_lock() {
                return Err(problem(path, OutputProblem::Locked { lock: lock_path }));
            }
        }
        std::fs::create_dir_all(&parent).map_err(|e| output_error(path, e))?;
        let lock = Lock::take(&lock_path, path)?;
        let (tmp, old) = (beside(&target, "tmp"), beside(&target, "old"));
        // A writer killed between moving the old folder aside and moving the new one in: the old
        // one goes back.
        if !target.exists() && Marker::read(&old).is_some() {
            std::fs::rename(&old, &target).map_err(|e| output_error(path, e))?;
        }
        remove_marked(&old, path)?;
        remove_marked(&tmp, path)?;
        // Checked again under the lock: the folder may have changed since the first look.
        check_replaceable(&target, path)?;
        std::fs::create_dir(&tmp).map_err(|e| output_error(path, e))?;
        let dir = OutputDir { given: path.to_path_buf(), target, tmp, committed: false, _lock: lock };
        Marker::new(false, BTreeMap::new()).write(&dir.tmp).map_err(|e| output_error(path, e))?;
        Ok(dir)
    }

    /// The folder to write this run's files into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The folder as the user gave it (for messages).
    pub fn given(&self) -> &Path {
        &self.given
    }

    /// Marks the written folder complete and puts it in place of the old one.
    pub fn commit(mut self) -> Result<()> {
        let given = self.given.clone();
        let err = |e| output_error(&given, e);
        let mut files = BTreeMap::new();
        for name in entries(&self.tmp).map_err(err)? {
            if name != MARKER {
                files.insert(name.clone(), mark_of(&self.tmp.join(&name)).map_err(err)?);
            }
        }
        Marker::new(true, files).write(&self.tmp).map_err(err)?;
        sync_dir(&self.tmp);
        step_done();
        check_replaceable(&self.target, &self.given)?;
        let parent = parent_of(&self.target).to_path_buf();
        if self.target.exists() {
            if exchange(&self.tmp, &self.target).is_ok() {
                // The old run now sits at the temporary name.
                self.committed = true;
                step_done();
                let _ = std::fs::remove_dir_all(&self.tmp);
            } else {
                let old = beside(&self.target, "old");
                std::fs::rename(&self.target, &old).map_err(err)?;
                step_done();
                if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
                    let _ = std::fs::rename(&old, &self.target);
                    return Err(err(e));
                }
                self.committed = true;
                step_done();
                let _ = std::fs::remove_dir_all(&old);
            }
        } else {
            std::fs::rename(&self.tmp, &self.target).map_err(err)?;
            self.committed = true;
            step_done();
        }
        sync_dir(&parent);
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Exchanges two existing paths atomically (Linux `renameat2` with `RENAME_EXCHANGE`); an error
/// where the system or the file system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| std::ffi::CString::new(p.as_os_str().as_bytes()).map_err(std::io::Error::other);
    let (ca, cb) = (c(a)?, c(b)?);
    // SAFETY: both pointers are to NUL-terminated strings that live across the call; the call
    // reads them and nothing else of this process's memory.
    let r = unsafe { libc::renameat2(libc::AT_FDCWD, ca.as_ptr(), libc::AT_FDCWD, cb.as_ptr(), libc::RENAME_EXCHANGE) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

/// Flushes a folder's entries to disk (best effort).
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}
