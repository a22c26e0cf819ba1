//! Bounds on what an input can make the tool read or compute, checked before the work starts:
//! input files are read only when they are regular files below a size limit (a study or a curve
//! file 64 MiB, a case table 1 GiB, 10^4 columns, 10^6 rows and 10^8 cells, limits whose memory
//! is measured in `docs/input.md`), a case may take at most 10^9 RK4 steps, and
//! the command line's thread and bootstrap counts are capped. Used by `study` and `io` alike, so
//! it imports nothing of the crate but the error types.

use crate::error::FileProblem;
use std::io::Read;
use std::path::Path;

/// Largest study or curve file read (bytes).
pub const TEXT_FILE_MAX_BYTES: u64 = 64 << 20;
/// Largest case table (CSV or Parquet) read (bytes).
pub const CASE_TABLE_MAX_BYTES: u64 = 1 << 30;
/// Most cells (rows × columns) of a case table: 800 MB as `f64`.
pub const CASE_TABLE_MAX_CELLS: u64 = 100_000_000;
/// Most columns of a case table (a study has a few dozen parameters, a long line of cars a few
/// hundred): a header's names cost memory per column before any row is read.
pub const CASE_TABLE_MAX_COLUMNS: u64 = 10_000;
/// Most rows (cases) of a case table: `eval` holds every case's outputs until it writes them,
/// about 2 kB a case (measured, `docs/input.md`), so 10^6 cases take about 2 GB.
pub const CASE_TABLE_MAX_ROWS: u64 = 1_000_000;
/// Largest metadata (footer) of a Parquet case table, decoded before any row is read.
pub const PARQUET_FOOTER_MAX_BYTES: u64 = 64 << 20;
/// Most RK4 steps one case may take, `t_end_s / step_s`.
pub const MAX_STEPS: f64 = 1e9;
/// Most worker threads (`--threads`).
pub const MAX_THREADS: usize = 1024;
/// Fewest and most bootstrap resamples (`--bootstrap`).
pub const BOOTSTRAP_MIN: usize = 100;
pub const BOOTSTRAP_MAX: usize = 100_000;

/// What a path is when it is neither a regular file nor a folder: "character device", "FIFO", ...
pub fn special_kind(ft: &std::fs::FileType) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_file() || ft.is_dir() {
        None
    } else if ft.is_char_device() {
        Some("character device")
    } else if ft.is_block_device() {
        Some("block device")
    } else if ft.is_fifo() {
        Some("FIFO")
    } else if ft.is_socket() {
        Some("socket")
    } else {
        Some("special file")
    }
}

fn problem_of(e: &std::io::Error) -> FileProblem {
    match e.kind() {
        std::io::ErrorKind::NotFound => FileProblem::NotFound,
        std::io::ErrorKind::IsADirectory => FileProblem::IsDirectory,
        std::io::ErrorKind::InvalidData => FileProblem::NotUtf8,
        kind => FileProblem::Unreadable { kind },
    }
}

/// Checks that `path` (symbolic links followed) is a regular file of at most `max_bytes`.
pub fn check_input_file(path: &Path, max_bytes: u64) -> Result<(), FileProblem> {
    let meta = std::fs::metadata(path).map_err(|e| problem_of(&e))?;
    check_metadata(&meta, max_bytes)
}

fn check_metadata(meta: &std::fs::Metadata, max_bytes: u64) -> Result<(), FileProblem> {
    if meta.is_dir() {
        return Err(FileProblem::IsDirectory);
    }
    if let Some(kind) = special_kind(&meta.file_type()) {
        return Err(FileProblem::NotRegular { kind });
    }
    if meta.len() > max_bytes {
        return Err(FileProblem::TooLarge { limit_bytes: max_bytes });
    }
    Ok(())
}

/// Opens a regular file of at most `max_bytes` (checked before opening, so that a FIFO is never
/// opened, and again on the open file).
pub fn open_file(path: &Path, max_bytes: u64) -> Result<std::fs::File, FileProblem> {
    check_input_file(path, max_bytes)?;
    let f = std::fs::File::open(path).map_err(|e| problem_of(&e))?;
    check_metadata(&f.metadata().map_err(|e| problem_of(&e))?, max_bytes)?;
    Ok(f)
}

/// Reads a regular file of at most `max_bytes`. Memory stays bounded by `max_bytes` even if the
/// file grows while it is read.
pub fn read_bytes(path: &Path, max_bytes: u64) -> Result<Vec<u8>, FileProblem> {
    let f = open_file(path, max_bytes)?;
    let mut bytes = Vec::new();
    f.take(max_bytes + 1).read_to_end(&mut bytes).map_err(|e| problem_of(&e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(FileProblem::TooLarge { limit_bytes: max_bytes });
    }
    Ok(bytes)
}

/// Reads a regular file of at most `max_bytes` as UTF-8 text, without a leading byte-order mark.
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String, FileProblem> {
    let bytes = read_bytes(path, max_bytes)?;
    let text = String::from_utf8(bytes).map_err(|_| FileProblem::NotUtf8)?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// `text` without a leading UTF-8 byte-order mark.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The reason a step `step_s` over `t_end_s` is refused: more than [`MAX_STEPS`] steps.
pub fn check_step_count(step_s: f64, t_end_s: f64) -> Option<String> {
    let steps = t_end_s / step_s;
    (steps.is_nan() || steps > MAX_STEPS).then(|| {
        // Three significant digits are enough to show how far over the limit it is.
        let shown: f64 = format!("{steps:.2e}").parse().unwrap_or(steps);
        format!(
            "gives {} RK4 steps (t_end_s = {} s / step_s = {} s), more than the limit of {}",
            crate::text::compact(shown),
            crate::text::compact(t_end_s),
            crate::text::compact(step_s),
            crate::text::compact(MAX_STEPS)
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count() {
        assert!(check_step_count(1e-5, 2.0).is_none());
        assert!(check_step_count(2e-9, 2.0).is_none());
        assert!(check_step_count(1e-300, 2.0).unwrap().contains("2e300"));
        assert!(check_step_count(1e-9, 2.0).is_some());
    }

    #[test]
    fn bom() {
        assert_eq!(strip_bom("\u{feff}a,b"), "a,b");
        assert_eq!(strip_bom("a,b"), "a,b");
    }

    #[test]
    fn special_files() {
        assert_eq!(
            check_input_file(Path::new("/dev/zero"), 10),
            Err(FileProblem::NotRegular { kind: "character device" })
        );
        assert_eq!(check_input_file(Path::new("/"), 10), Err(FileProblem::IsDirectory));
        assert_eq!(check_input_file(Path::new("/no/such/file"), 10), Err(FileProblem::NotFound));
    }
}
