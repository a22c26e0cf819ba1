//! Output paths (issue 9): symbolic links are written through, special files never replaced,
//! path mistakes refused before any computing with exit code 2 and one line. Output folders
//! (ownership, one writer, written as a unit) are `ownership.rs`'s.

use crate::common;

use common::{assert_refused, edit, listing, study_dir};
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Command, Output};

pub(crate) const STUDIES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies");

pub(crate) fn text(name: &str) -> String {
    std::fs::read_to_string(Path::new(STUDIES).join(name)).expect("read a shipped file")
}

/// A folder with the gondola Monte Carlo study cut to 0.02 s per case (fast in a debug build).
pub(crate) fn mc_dir() -> tempfile::TempDir {
    let s = edit(&text("gondola_double_stack_mc.toml"), "t_end_s = 2.0", "t_end_s = 0.02");
    study_dir(&s, &text("data/mt2_draft_gear.csv"))
}

pub(crate) fn run_in(dir: &Path, args: &[&str], env: &[(&str, String)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    c.current_dir(dir).args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run railimpact")
}

pub(crate) fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
}

// ---- single files ------------------------------------------------------------------------------

#[test]
fn trace_through_a_symbolic_link_writes_its_target() {
    let dir = study_dir(&text("paper_case1.toml"), &text("data/mt2_draft_gear.csv"));
    let p = dir.path();
    std::fs::create_dir(p.join("real")).unwrap();
    let short = ["--set", "solver.t_end_s=0.01"];
    // A Parquet trace railimpact wrote, then replaced through a link to it.
    ok(&run_in(p, &[&["simulate", "study.toml", "--trace", "real/trace.parquet"][..], &short].concat(), &[]));
    std::os::unix::fs::symlink("real/trace.parquet", p.join("link.parquet")).unwrap();
    std::os::unix::fs::symlink("real/new.csv", p.join("dangling.csv")).unwrap();
    for link in ["link.parquet", "dangling.csv"] {
        let mut args = vec!["simulate", "study.toml", "--trace", link];
        args.extend(short);
        ok(&run_in(p, &args, &[]));
        assert!(std::fs::symlink_metadata(p.join(link)).unwrap().file_type().is_symlink(), "{link} was replaced");
    }
    assert!(railimpact::io::output::is_own_file(&p.join("real/trace.parquet")));
    let written = std::fs::read_to_string(p.join("real/new.csv")).unwrap();
    assert!(written.starts_with("t_s,"), "{written}");
}

#[test]
fn special_files_are_never_replaced() {
    let dir = study_dir(&text("paper_case1.toml"), &text("data/mt2_draft_gear.csv"));
    let p = dir.path();
    assert!(Command::new("mkfifo").arg(p.join("fifo")).status().unwrap().success());
    std::os::unix::fs::symlink("fifo", p.join("to_fifo.csv")).unwrap();
    for trace in ["fifo", "to_fifo.csv"] {
        let before = listing(p);
        let out = run_in(p, &["simulate", "study.toml", "--trace", trace], &[]);
        let context = assert_refused(trace, &out, &[trace, "not a regular file (a FIFO)"], &[]);
        assert_eq!(listing(p), before, "{context}");
        assert!(std::fs::symlink_metadata(p.join("fifo")).unwrap().file_type().is_fifo(), "{context}");
    }
}

#[test]
fn output_path_mistakes_are_refused_before_computing() {
    let dir = mc_dir();
    let p = dir.path();
    std::fs::write(p.join("a_file"), "keep").unwrap();
    std::fs::create_dir(p.join("a_folder")).unwrap();
    std::fs::write(p.join("cases.csv"), "striking_car.speed_kmh\n5\n").unwrap();
    let mc = ["run", "study.toml", "--samples", "4", "--seed", "1"];
    let cases: Vec<(&str, Vec<&str>, Vec<&str>)> = vec![
        ("run --out a_file", [&mc[..], &["--out", "a_file"]].concat(), vec!["a_file", "is a file, a folder is needed"]),
        (
            "run --out a_file/sub",
            [&mc[..], &["--out", "a_file/sub"]].concat(),
            vec!["a_file/sub", "a_file is a file, not a folder"],
        ),
        (
            "sensitivity --out a_file",
            vec!["sensitivity", "study.toml", "--samples", "30", "--seed", "1", "--out", "a_file"],
            vec!["a_file", "a folder is needed"],
        ),
        (
            "paper --out a_file",
            vec!["paper", "--studies", STUDIES, "--out", "a_file"],
            vec!["a_file", "a folder is needed"],
        ),
        (
            "eval --out a_folder",
            vec!["eval", "study.toml", "--cases", "cases.csv", "--out", "a_folder"],
            vec!["a_folder", "is a folder, a file is needed"],
        ),
        (
            "eval --out a_file/x.csv",
            vec!["eval", "study.toml", "--cases", "cases.csv", "--out", "a_file/x.csv"],
            vec!["a_file is a file, not a folder"],
        ),
        (
            "eval --out /sys/x.csv",
            vec!["eval", "study.toml", "--cases", "cases.csv", "--out", "/sys/x.csv"],
            vec!["/sys/x.csv", "cannot be written"],
        ),
        (
            "simulate --trace a_folder",
            vec!["simulate", "study.toml", "--trace", "a_folder"],
            vec!["a_folder", "is a folder"],
        ),
        (
            "convergence --out a_file/c.csv",
            vec!["convergence", "study.toml", "--out", "a_file/c.csv"],
            vec!["a_file is a file, not a folder"],
        ),
        ("merge --out a_file", vec!["merge", "a_folder", "--out", "a_file"], vec!["a_file", "a folder is needed"]),
    ];
    for (case, args, needles) in cases {
        let before = listing(p);
        let started = std::time::Instant::now();
        let out = run_in(p, &args, &[]);
        // Each message is printed once: no OS error text repeated after a colon.
        let context = assert_refused(case, &out, &needles, &["os error"]);
        assert!(started.elapsed().as_secs_f64() < 2.0, "computed before refusing; {context}");
        assert_eq!(listing(p), before, "{context}");
        assert_eq!(std::fs::read_to_string(p.join("a_file")).unwrap(), "keep");
    }
}
