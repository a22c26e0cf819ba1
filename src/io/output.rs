//! Where single output files land, and how they get there safely.
//!
//! A file ([`write_atomic`]) is written to the temporary sibling `.<name>.railimpact-tmp`
//! (locked while written: a second writer of the same file is refused) and renamed into place;
//! a symbolic link is written through (the file it points to is replaced, in that file's folder,
//! and the link stays), and a device, FIFO or socket is never replaced. An existing file is
//! replaced only when the tool wrote it ([`is_own_file`]: Parquet whose metadata names the tool,
//! Markdown ending with its mark); a CSV file, which carries no mark, or any file of the user's
//! is refused. [`check_writable_file`] tells before any computing whether an output path will
//! do, leaving nothing behind. A command's folder is [`super::output_dir`]'s. Path mistakes are
//! [`Error::OutputPath`] (exit code 2).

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
pub(crate) fn step_done() {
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
pub(crate) fn follow_links(path: &Path) -> Result<PathBuf> {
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
pub(crate) fn parent_of(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

fn file_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "output".into())
}

/// Checks that the nearest existing ancestor of `dir` (itself included) is a writable folder, by
/// creating and removing a probe file in it.
pub(crate) fn check_creatable(dir: &Path, reported: &Path) -> Result<()> {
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

/// The last line of a Markdown file the tool writes at a path the user gave (`rail-test --out`):
/// how the tool knows the file as its own when it is asked to write it again.
pub const MARKDOWN_MARK: &str = "<!-- written by railimpact -->";

/// The key of the Parquet key-value metadata entry every Parquet file of the tool's carries
/// (value `railimpact`).
pub const PARQUET_MARK_KEY: &str = "written_by";

/// Is the regular file at `path` one the tool wrote: Parquet whose metadata names the tool, or
/// Markdown ending with [`MARKDOWN_MARK`]? (A CSV file carries no mark.)
pub fn is_own_file(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let Ok(mut f) = std::fs::File::open(path) else { return false };
    let len = f.metadata().map_or(0, |m| m.len());
    let mut tail = vec![0u8; len.min(256) as usize];
    if f.seek(SeekFrom::End(-(tail.len() as i64))).is_err() || f.read_exact(&mut tail).is_err() {
        return false;
    }
    if tail.ends_with(b"PAR1") {
        use parquet::file::reader::FileReader;
        let Ok(reader) = parquet::file::reader::SerializedFileReader::new(f) else { return false };
        let kv = reader.metadata().file_metadata().key_value_metadata().cloned().unwrap_or_default();
        return kv.iter().any(|e| e.key == PARQUET_MARK_KEY && e.value.as_deref() == Some("railimpact"));
    }
    String::from_utf8_lossy(&tail).trim_end().ends_with(MARKDOWN_MARK)
}

/// Refuses to replace an existing file at `target` (reported as `given`) that the tool did not
/// write.
fn check_replaceable_file(target: &Path, given: &Path) -> Result<()> {
    match std::fs::symlink_metadata(target) {
        Ok(m) if m.is_file() && !is_own_file(target) => Err(problem(given, OutputProblem::NotOurFile)),
        _ => Ok(()),
    }
}

/// Checks, before any computing, that a file can be written at `path` (nothing there, or a file
/// the tool wrote, in a place that can be written); writes nothing.
pub fn check_writable_file(path: &Path) -> Result<()> {
    let target = resolve_output_file(path)?;
    check_replaceable_file(&target, path)?;
    check_creatable(parent_of(&target), path)
}

/// Writes `bytes` to `path` through a temporary file and a rename, in the folder of the file a
/// symbolic link at `path` points to; refuses to replace a folder, a special file or a file the
/// tool did not write.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_through_temporary(path, bytes, true)?;
    step_done();
    Ok(())
}

/// [`write_atomic`] for the tool's own working files (a checkpoint's chunks and records, in a
/// folder of its own): replaces what is there, and is not counted by the output test hook.
pub fn write_atomic_uncounted(path: &Path, bytes: &[u8]) -> Result<()> {
    write_through_temporary(path, bytes, false)
}

fn write_through_temporary(path: &Path, bytes: &[u8], check_owner: bool) -> Result<()> {
    let (target, tmp, mut f) = temporary_for(path, check_owner)?;
    let result = (|| {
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

/// Where a file for `path` lands (links followed), and its temporary sibling
/// `.<name>.railimpact-tmp`, opened empty and locked ([`lock_exact`]): a temporary a killed writer
/// left is taken over, one a live writer holds is refused.
fn temporary_for(path: &Path, check_owner: bool) -> Result<(PathBuf, PathBuf, std::fs::File)> {
    let target = resolve_output_file(path)?;
    if check_owner {
        check_replaceable_file(&target, path)?;
    }
    let dir = parent_of(&target);
    std::fs::create_dir_all(dir).map_err(|e| output_error(path, e))?;
    let tmp = dir.join(format!(".{}.railimpact-tmp", file_name(&target)));
    let f = lock_exact(&tmp, path)?;
    f.set_len(0).map_err(|e| output_error(path, e))?;
    Ok((target, tmp, f))
}

/// Opens (creating it if need be) the file at exactly `path` and takes its lock without
/// waiting; refuses (as [`OutputProblem::Locked`], reported as `given`) when another process
/// holds it. A holder may remove or rename the file as it ends: a lock taken on a file no longer
/// at `path` is taken again on the one now there, so two processes never both hold `path`.
pub(crate) fn lock_exact(path: &Path, given: &Path) -> Result<std::fs::File> {
    use std::os::unix::fs::MetadataExt;
    for _ in 0..100 {
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| output_error(given, e))?;
        match f.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(problem(given, OutputProblem::Locked { lock: path.to_path_buf() }));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(output_error(given, e)),
        }
        let held = f.metadata().map_err(|e| output_error(given, e))?;
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.ino() == held.ino() && m.dev() == held.dev()) {
            return Ok(f);
        }
    }
    Err(problem(given, OutputProblem::Locked { lock: path.to_path_buf() }))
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
        let (target, tmp, file) = temporary_for(path, true)?;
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
        let dir = crate::io::OutputDir::begin(&tmp.path().join("run")).unwrap();
        drop(dir);
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), before.len());
    }
}
