//! Where outputs land, and how they get there safely.
//!
//! A single file ([`write_atomic`]) is written to a temporary sibling and renamed into place; a
//! symbolic link is written through (the file it points to is replaced, in that file's folder, and
//! the link stays), and a device, FIFO or socket is never replaced. A run's folder
//! ([`OutputDir`]) is written as a unit: every file goes into `.<name>.tmp-<pid>` beside it, and
//! [`OutputDir::commit`] swaps the finished folder into place (`.<name>.new-<pid>`, the old folder
//! renamed to `.<name>.old-<pid>`, the new one renamed in, the old one removed), so a reader sees
//! all of one run or none of it. A lock file `.<name>.lock` beside the folder keeps a second
//! writer out; the temporaries a killed writer left are cleaned up by the next one, a finished but
//! not yet swapped folder rolled forward. A folder holding files this run does not write is not
//! replaced. [`check_writable_file`] and [`check_writable_dir`] tell before any computing whether
//! an output path will do, leaving nothing behind. Path mistakes are [`Error::OutputPath`]
//! (exit code 2).

use crate::error::{Error, OutputProblem, Result};
use crate::limits::special_kind;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Environment variable of the test hook: after that many output steps (a file written, or a step
/// of a folder swap) the process aborts, as a killed writer would stop.
pub const ABORT_AFTER_ENV: &str = "RAILIMPACT_TEST_ABORT_AFTER_FILES";

static STEPS_DONE: AtomicUsize = AtomicUsize::new(0);

/// Counts one output step and aborts the process when the test hook says so.
fn step_done() {
    static LIMIT: std::sync::OnceLock<Option<usize>> = std::sync::OnceLock::new();
    let limit = *LIMIT.get_or_init(|| std::env::var(ABORT_AFTER_ENV).ok().and_then(|v| v.parse().ok()));
    if let Some(k) = limit {
        if STEPS_DONE.fetch_add(1, Ordering::SeqCst) + 1 >= k {
            std::process::abort();
        }
    }
}

fn problem(path: &Path, problem: OutputProblem) -> Error {
    Error::OutputPath { path: path.to_path_buf(), problem }
}

/// The nearest ancestor of `path` (itself excluded) that exists and is not a folder.
fn file_ancestor(path: &Path) -> Option<PathBuf> {
    path.ancestors().skip(1).find(|a| std::fs::metadata(a).is_ok_and(|m| !m.is_dir())).map(Path::to_path_buf)
}

/// An I/O error on output path `path`, as a path problem when the user can fix it.
pub fn output_error(path: &Path, e: std::io::Error) -> Error {
    use std::io::ErrorKind::*;
    let found = match e.kind() {
        NotADirectory | AlreadyExists | NotFound => {
            file_ancestor(path).map(|file| OutputProblem::ParentIsFile { file })
        }
        IsADirectory => Some(OutputProblem::IsDirectory),
        kind @ (PermissionDenied | ReadOnlyFilesystem) => Some(OutputProblem::NotWritable { kind }),
        _ => None,
    };
    match found {
        Some(p) => problem(path, p),
        None => Error::Io { path: path.to_path_buf(), source: e },
    }
}

/// Follows a chain of symbolic links at `path` (dangling ones too) to the path a write lands on.
fn follow_links(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p).map_err(|e| output_error(path, e))?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::Io { path: path.to_path_buf(), source: std::io::Error::other("too many levels of symbolic links") })
}

/// The regular file a write to `path` replaces (links resolved), refusing folders and special files.
pub fn resolve_output_file(path: &Path) -> Result<PathBuf> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(problem(path, OutputProblem::IsDirectory)),
        Ok(m) => match special_kind(&m.file_type()) {
            Some(kind) => Err(problem(path, OutputProblem::Special { kind })),
            None => follow_links(path),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => follow_links(path),
        Err(e) => Err(output_error(path, e)),
    }
}

/// The folder a path's file goes in (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into())
}

/// Checks that the nearest existing ancestor of `dir` (itself included) is a writable folder, by
/// creating and removing a probe file in it.
fn check_creatable(dir: &Path, reported: &Path) -> Result<()> {
    let existing = dir.ancestors().find(|a| a.as_os_str().is_empty() || std::fs::metadata(a).is_ok());
    let existing = match existing {
        Some(a) if a.as_os_str().is_empty() => Path::new("."),
        Some(a) => a,
        None => return Ok(()),
    };
    if !existing.is_dir() {
        return Err(problem(reported, OutputProblem::ParentIsFile { file: existing.to_path_buf() }));
    }
    let probe = existing.join(format!(".railimpact-probe-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(|e| output_error(reported, e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Checks, before any computing, that a file can be written at `path`; writes nothing.
pub fn check_writable_file(path: &Path) -> Result<()> {
    let target = resolve_output_file(path)?;
    check_creatable(parent_of(&target), path)
}

/// Checks, before any computing, that a run's folder can be written at `path` (an existing
/// folder or a new one, in a writable place, not held by another run); writes nothing.
pub fn check_writable_dir(path: &Path) -> Result<()> {
    let target = dir_target(path)?;
    let parent = parent_of(&target);
    check_creatable(parent, path)?;
    let lock = lock_path(&target);
    if let Ok(f) = std::fs::File::open(&lock) {
        if let Err(std::fs::TryLockError::WouldBlock) = f.try_lock() {
            return Err(problem(path, OutputProblem::Locked { lock }));
        }
    }
    Ok(())
}

/// Where a run's folder at `path` lands: links followed, an existing folder by its canonical
/// path (so that `.` has a name and a parent); refuses a file and the root.
fn dir_target(path: &Path) -> Result<PathBuf> {
    let target = follow_links(path)?;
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

fn lock_path(target: &Path) -> PathBuf {
    parent_of(target).join(format!(".{}.lock", file_name(target)))
}

/// Is process `pid` alive? (Linux: `/proc/<pid>` exists; elsewhere assumed dead.)
fn alive(pid: u32) -> bool {
    Path::new("/proc/self").exists() && Path::new("/proc").join(pid.to_string()).exists()
}

/// Entries of `dir` named `<prefix><pid>` of a process other than this one that is not alive.
fn stale(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name();
            let pid = name.to_str().and_then(|n| n.strip_prefix(prefix)).and_then(|p| p.parse::<u32>().ok());
            pid.is_some_and(|pid| pid != std::process::id() && !alive(pid))
        })
        .map(|e| e.path())
        .collect()
}

/// Writes `bytes` to `path` through a temporary file and a rename, in the folder of the file a
/// symbolic link at `path` points to; refuses to replace a folder or a special file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_uncounted(path, bytes)?;
    step_done();
    Ok(())
}

/// [`write_atomic`] without counting a step of the output test hook: for files that are not
/// part of a run's outputs (its checkpoint).
pub fn write_atomic_uncounted(path: &Path, bytes: &[u8]) -> Result<()> {
    let (target, tmp) = temporary_for(path)?;
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, &target)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| output_error(path, e))?;
    Ok(())
}

/// Where a file for `path` lands (links followed) and the temporary sibling it is written to
/// first; the temporaries of killed writers are removed.
fn temporary_for(path: &Path) -> Result<(PathBuf, PathBuf)> {
    let target = resolve_output_file(path)?;
    let dir = parent_of(&target);
    std::fs::create_dir_all(dir).map_err(|e| output_error(path, e))?;
    let name = file_name(&target);
    for old in stale(dir, &format!(".{name}.tmp-")) {
        let _ = std::fs::remove_file(old);
    }
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    Ok((target, tmp))
}

/// A file written in pieces, atomically: the bytes go to a temporary sibling (as in
/// [`write_atomic`]) and [`AtomicFile::finish`] renames it into place; dropped unfinished, the
/// temporary is removed. It keeps the digest of what it wrote ([`crate::digest::Fnv`]), so a file
/// streamed out need not be read back to be recognised.
#[derive(Debug)]
pub struct AtomicFile {
    given: PathBuf,
    target: PathBuf,
    tmp: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
    digest: crate::digest::Fnv,
}

impl AtomicFile {
    /// Opens the temporary file for `path`.
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let (target, tmp) = temporary_for(path)?;
        let file = std::fs::File::create(&tmp).map_err(|e| output_error(path, e))?;
        Ok(AtomicFile {
            given: path.to_path_buf(),
            target,
            tmp,
            file: Some(std::io::BufWriter::with_capacity(1 << 20, file)),
            digest: crate::digest::Fnv::new(),
        })
    }

    /// Flushes, syncs and renames the file into place (one output step of the test hook);
    /// returns the digest of its bytes.
    pub fn finish(mut self) -> Result<String> {
        let file = self.file.take().expect("open until finished");
        let result = (|| {
            let f = file.into_inner().map_err(|e| e.into_error())?;
            f.sync_all()?;
            std::fs::rename(&self.tmp, &self.target)
        })();
        result.map_err(|e| output_error(&self.given, e))?;
        step_done();
        Ok(self.digest.hex())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let k = self.file.as_mut().expect("open until finished").write(buf)?;
        self.digest.update(&buf[..k]);
        Ok(k)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("open until finished").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// A run's output folder being written: files go into [`OutputDir::path`], and
/// [`OutputDir::commit`] puts them all in place at once. Dropped without a commit, it removes
/// what it wrote.
#[derive(Debug)]
pub struct OutputDir {
    /// The folder as given.
    given: PathBuf,
    /// Where it lands (symbolic links followed).
    target: PathBuf,
    tmp: PathBuf,
    /// Held until the commit ends; the lock is released when it closes.
    _lock: std::fs::File,
    committed: bool,
}

impl OutputDir {
    /// Takes the lock on `path`, cleans up after writers that were killed, and opens the
    /// temporary folder.
    pub fn begin(path: &Path) -> Result<OutputDir> {
        let target = dir_target(path)?;
        let parent = parent_of(&target).to_path_buf();
        std::fs::create_dir_all(&parent).map_err(|e| output_error(path, e))?;
        let lock = lock_path(&target);
        let file = std::fs::File::create(&lock).map_err(|e| output_error(path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => return Err(problem(path, OutputProblem::Locked { lock })),
            Err(std::fs::TryLockError::Error(e)) => return Err(output_error(path, e)),
        }
        let name = file_name(&target);
        // A finished folder whose swap was cut short is rolled forward; unfinished ones removed.
        for new in stale(&parent, &format!(".{name}.new-")) {
            if !target.exists() && std::fs::rename(&new, &target).is_ok() {
                continue;
            }
            let _ = std::fs::remove_dir_all(new);
        }
        for prefix in ["tmp", "old"] {
            for old in stale(&parent, &format!(".{name}.{prefix}-")) {
                let _ = std::fs::remove_dir_all(old);
            }
        }
        let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| output_error(path, e))?;
        }
        std::fs::create_dir(&tmp).map_err(|e| output_error(path, e))?;
        Ok(OutputDir { given: path.to_path_buf(), target, tmp, _lock: file, committed: false })
    }

    /// The folder to write this run's files into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Puts the written folder in place of the old one. Refuses (and leaves the old folder as it
    /// was) when the old folder holds a file this run did not write.
    pub fn commit(mut self) -> Result<()> {
        let given = self.given.clone();
        let err = |e| output_error(&given, e);
        let names = |dir: &Path| -> std::io::Result<Vec<String>> {
            let mut v = Vec::new();
            for e in std::fs::read_dir(dir)? {
                v.push(e?.file_name().to_string_lossy().into_owned());
            }
            Ok(v)
        };
        let new_names = names(&self.tmp).map_err(err)?;
        let exists = self.target.exists();
        if exists {
            let ours = |n: &String| new_names.contains(n) || (n.starts_with('.') && n.contains(".tmp"));
            if let Some(foreign) = names(&self.target).map_err(err)?.into_iter().find(|n| !ours(n)) {
                return Err(problem(&self.given, OutputProblem::Foreign { entry: foreign }));
            }
        }
        sync_dir(&self.tmp);
        let parent = parent_of(&self.target).to_path_buf();
        let name = file_name(&self.target);
        let pid = std::process::id();
        let new = parent.join(format!(".{name}.new-{pid}"));
        std::fs::rename(&self.tmp, &new).map_err(err)?;
        self.tmp = new.clone();
        step_done();
        let old = parent.join(format!(".{name}.old-{pid}"));
        if exists {
            std::fs::rename(&self.target, &old).map_err(err)?;
            step_done();
        }
        if let Err(e) = std::fs::rename(&new, &self.target) {
            if exists {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(err(e));
        }
        self.committed = true;
        step_done();
        if exists {
            let _ = std::fs::remove_dir_all(&old);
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

/// Flushes a folder's entries to disk (best effort).
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_io_error_prints_its_cause_once() {
        let e = Error::Io { path: "out/x.csv".into(), source: std::io::Error::from_raw_os_error(17) };
        let line = format!("{:#}", anyhow::Error::from(e));
        assert_eq!(line.matches("os error 17").count(), 1, "{line}");
        assert!(line.starts_with("out/x.csv: "), "{line}");
    }

    #[test]
    fn checks_leave_nothing_behind() {
        let tmp = tempfile::tempdir().unwrap();
        let before: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        check_writable_file(&tmp.path().join("a/b/c.csv")).unwrap();
        check_writable_dir(&tmp.path().join("run")).unwrap();
        check_writable_dir(tmp.path()).unwrap();
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), before.len());
    }
}
