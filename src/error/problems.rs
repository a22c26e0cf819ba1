//! What can be wrong with a path itself, before any of its content is read or written: an input
//! file that is a folder, a device or too large ([`FileProblem`]), an output location that is a
//! file where a folder is needed, read-only, or held by another run ([`OutputProblem`]). Both
//! render as the tail of one line, after the path.

use std::path::PathBuf;

/// Why an input file (a study, a curve file, a case table) is refused before it is parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FileProblem {
    #[error("no such file")]
    NotFound,
    #[error("is a directory, not a file")]
    IsDirectory,
    #[error("is not a regular file (a {kind})")]
    NotRegular { kind: &'static str },
    #[error("is larger than {} MiB, the limit for this kind of file", .limit_bytes >> 20)]
    TooLarge { limit_bytes: u64 },
    #[error("has more than {limit_cells} cells, the limit for a case table")]
    TooManyCells { limit_cells: u64 },
    #[error("is not UTF-8 text")]
    NotUtf8,
    #[error("cannot read: {kind}")]
    Unreadable { kind: std::io::ErrorKind },
}

/// Why an output path (a file or a run's folder) cannot be written; the user's to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutputProblem {
    #[error("cannot be created: {} is a file, not a folder", .file.display())]
    ParentIsFile { file: PathBuf },
    #[error("is a folder, a file is needed here")]
    IsDirectory,
    #[error("is a file, a folder is needed here")]
    IsFile,
    #[error("is not a regular file (a {kind}): refusing to replace it")]
    Special { kind: &'static str },
    #[error("cannot be written: {kind}")]
    NotWritable { kind: std::io::ErrorKind },
    #[error("another run is writing to it (it holds the lock {})", .lock.display())]
    Locked { lock: PathBuf },
    #[error("holds `{entry}`, which railimpact did not write: not replacing the folder (move it away or choose another output folder)")]
    Foreign { entry: String },
    #[error("holds `{entry}`, changed since railimpact wrote it: not replacing the folder (move it away or choose another output folder)")]
    Changed { entry: String },
    #[error("is not a railimpact output folder (no .railimpact-output.json marker; it holds `{entry}`): not writing into it (choose a new or empty folder)")]
    NotOurs { entry: String },
    #[error("{} is in the way: railimpact did not write it, so it does not remove it (move it away)", .path.display())]
    InTheWay { path: PathBuf },
    #[error("exists and is not a file railimpact wrote (railimpact replaces only its own Parquet and Markdown files; a CSV carries no mark): not replacing it (move it away or choose another name)")]
    NotOurFile,
    #[error("has no name to write a folder beside: give a named folder")]
    NoName,
}
