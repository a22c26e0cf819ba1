//! Output folders (issue 27): a folder is the tool's when it carries the marker
//! `.railimpact-output.json`; the tool replaces only such a folder, whole, and never deletes or
//! overwrites a file it did not write; an unmarked non-empty folder is refused before any work;
//! every command's folder is written as a unit (stopped after any file, the old run or the new
//! one is there, never a mix); a second writer is refused up front; nothing is left beside the
//! folder but the folder.

use crate::common::{assert_refused, listing};
use crate::output_paths::{mc_dir, ok, run_in, STUDIES};
use std::path::{Path, PathBuf};
use std::process::Output;

const MARKER: &str = ".railimpact-output.json";

/// The command line a folder's marker records (less the binary), if the folder is complete and
/// consistent: its marker says complete and lists exactly the files there, each unchanged (its
/// size and digest as recorded).
fn written_by(dir: &Path) -> Option<Vec<String>> {
    let marker: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join(MARKER)).ok()?).ok()?;
    if marker["complete"] != serde_json::Value::Bool(true) {
        return None;
    }
    let files = marker["files"].as_object()?;
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .ok()?
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != MARKER)
        .collect();
    names.sort();
    let listed: Vec<String> = files.keys().cloned().collect();
    if names != listed {
        return None;
    }
    for (name, mark) in files {
        let bytes = std::fs::read(dir.join(name)).ok()?;
        if bytes.len() as u64 != mark["bytes"].as_u64()?
            || railimpact::digest::digest(&bytes) != mark["digest"].as_str()?
        {
            return None;
        }
    }
    let command: Vec<String> = marker["command"].as_array()?.iter().map(|v| v.as_str().unwrap().to_string()).collect();
    Some(command[1..].to_vec())
}

/// Entries beside folder `out` (in its parent) that belong to its writer: temporaries and locks.
fn beside(out: &Path) -> Vec<String> {
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!(".{name}.")))
        .collect()
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// Runs `old` into `out`, then `new` stopped after each of its output steps in turn (a file
/// written, a step of the swap): each time the folder holds the old run complete or the new one
/// complete, never a mix and never nothing, the new one once it has appeared; the next writer
/// cleans up and leaves nothing beside the folder. `old` and `new` end with `--out out`.
fn stopped_after_each_file(dir: &Path, what: &str, old: &[&str], new: &[&str]) {
    let out = dir.join("out");
    let (old_args, new_args) = (strings(old), strings(new));
    let mut seen_new = false;
    for k in 1.. {
        if out.exists() {
            std::fs::remove_dir_all(&out).unwrap();
        }
        ok(&run_in(dir, old, &[]));
        assert_eq!(written_by(&out).as_ref(), Some(&old_args), "{what}: the old run");
        let stopped = run_in(dir, new, &[("RAILIMPACT_TEST_ABORT_AFTER_FILES", k.to_string())]);
        if stopped.status.success() {
            assert!(k > 3 && seen_new, "{what}: the hook never stopped the writer after the swap (k = {k})");
            assert_eq!(written_by(&out).as_ref(), Some(&new_args), "{what}: k = {k}");
            break;
        }
        match written_by(&out) {
            Some(c) if c == old_args => assert!(!seen_new, "{what}: k = {k}: the old run after the new one"),
            Some(c) if c == new_args => seen_new = true,
            other => panic!("{what}: k = {k}: neither run complete: {other:?}, {:?}", listing(&out)),
        }
        ok(&run_in(dir, new, &[]));
        assert_eq!(written_by(&out).as_ref(), Some(&new_args), "{what}: k = {k}: after the next writer");
        assert_eq!(beside(&out), Vec::<String>::new(), "{what}: k = {k}: left beside the folder");
    }
}

#[test]
fn every_command_stopped_after_any_file_leaves_the_old_run_or_the_new_one() {
    let dir = mc_dir();
    let p = dir.path();
    let mc = |seed: &'static str| ["run", "study.toml", "--samples", "6", "--seed", seed, "--quiet", "--out", "out"];
    stopped_after_each_file(p, "run", &mc("1"), &mc("2"));
    let gondola = format!("{STUDIES}/gondola_double_stack_mc.toml");
    let rare = |seed: &'static str| {
        vec![
            "rare",
            &gondola,
            "--quantity",
            "slip_lading_1_m",
            "--threshold",
            "0.3",
            "--per-level",
            "100",
            "--seed",
            seed,
            "--quiet",
            "--out",
            "out",
        ]
    };
    stopped_after_each_file(p, "rare", &rare("1"), &rare("2"));
    let sens = |seed: &'static str| {
        vec![
            "sensitivity",
            &gondola,
            "--samples",
            "30",
            "--bootstrap",
            "100",
            "--seed",
            seed,
            "--quiet",
            "--out",
            "out",
        ]
    };
    stopped_after_each_file(p, "sensitivity", &sens("1"), &sens("2"));
    let paper = |threads: &'static str| ["paper", "--studies", STUDIES, "--threads", threads, "--out", "out"];
    stopped_after_each_file(p, "paper", &paper("1"), &paper("2"));
    let case1 = format!("{STUDIES}/paper_case1.toml");
    let gears = |v: &'static str| vec!["gears", &case1, "--set", v, "--out", "out"];
    stopped_after_each_file(p, "gears", &gears("striking_car.mass_t=92.5"), &gears("striking_car.mass_t=80"));
    for (seed, k) in [("1", "1/2"), ("1", "2/2"), ("2", "1/2"), ("2", "2/2")] {
        let name = format!("shard{seed}_{}", &k[..1]);
        ok(&run_in(
            p,
            &["run", "study.toml", "--samples", "6", "--seed", seed, "--shard", k, "--quiet", "--out", &name],
            &[],
        ));
    }
    let merge = |a: &'static str, b: &'static str| ["merge", a, b, "--out", "out"];
    stopped_after_each_file(p, "merge", &merge("shard1_1", "shard1_2"), &merge("shard2_1", "shard2_2"));
    for seed in ["1", "2"] {
        let name = format!("whole{seed}");
        ok(&run_in(p, &["run", "study.toml", "--samples", "6", "--seed", seed, "--quiet", "--out", &name], &[]));
    }
    let compare = |q: &'static str| ["compare", "whole1", "whole2", "--unpaired", "--quantity", q, "--out", "out"];
    stopped_after_each_file(p, "compare", &compare("slip_lading_1_m"), &compare("slip_lading_2_m"));
}

/// A folder of the user's, as the hostile user left it.
fn users_folder(p: &Path, name: &str, files: &[(&str, &str)]) -> PathBuf {
    let d = p.join(name);
    for (f, text) in files {
        let path = d.join(f);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    d
}

/// Every file of `files` still there with its text.
fn survive(d: &Path, files: &[(&str, &str)], context: &str) {
    for (f, text) in files {
        assert_eq!(std::fs::read_to_string(d.join(f)).unwrap(), *text, "{f}; {context}");
    }
}

#[test]
fn a_users_files_are_never_deleted_or_overwritten() {
    let dir = mc_dir();
    let p = dir.path();
    let mc =
        |out: &str| run_in(p, &["run", "study.toml", "--samples", "4", "--seed", "1", "--quiet", "--out", out], &[]);
    // The user's hidden files inside an older run folder: the run is refused, they stay.
    ok(&mc("old_run"));
    let hidden = [(".tmp/keep.txt", "mine"), (".notes.tmp", "notes")];
    let d = users_folder(p, "old_run", &hidden);
    let before = listing(p);
    let context = assert_refused("hidden files", &mc("old_run"), &["old_run", "railimpact did not write"], &[]);
    survive(&d, &hidden, &context);
    assert_eq!(listing(p), before, "{context}");
    // A file of the run changed by the user is not overwritten either.
    let d = p.join("old_run");
    std::fs::remove_dir_all(d.join(".tmp")).unwrap();
    std::fs::remove_file(d.join(".notes.tmp")).unwrap();
    std::fs::write(d.join("summary.md"), "my edits").unwrap();
    assert_refused("changed file", &mc("old_run"), &["summary.md", "changed since railimpact wrote it"], &[]);
    survive(&d, &[("summary.md", "my edits")], "changed file");
    // rare into a folder holding the user's report.md; compare into one holding comparison.md;
    // and every other folder command into an unmarked folder.
    let gondola = format!("{STUDIES}/gondola_double_stack_mc.toml");
    ok(&mc("run_a"));
    ok(&mc("run_b"));
    let report = [("report.md", "my report")];
    type Case<'a> = (&'a str, Vec<&'a str>, [(&'a str, &'a str); 1]);
    let cases: Vec<Case> = vec![
        (
            "rare",
            vec![
                "rare",
                &gondola,
                "--quantity",
                "slip_lading_1_m",
                "--threshold",
                "0.3",
                "--per-level",
                "100",
                "--seed",
                "1",
                "--out",
            ],
            report,
        ),
        ("compare", vec!["compare", "run_a", "run_b", "--unpaired", "--out"], [("comparison.md", "mine")]),
        ("run", vec!["run", "study.toml", "--samples", "4", "--seed", "1", "--out"], report),
        ("sensitivity", vec!["sensitivity", &gondola, "--samples", "30", "--seed", "1", "--out"], report),
        ("paper", vec!["paper", "--studies", STUDIES, "--out"], report),
        ("gears", vec!["gears", "study.toml", "--out"], report),
        ("merge", vec!["merge", "run_a", "--out"], report),
    ];
    for (i, (case, mut args, files)) in cases.into_iter().enumerate() {
        let name = format!("users_{i}");
        let d = users_folder(p, &name, &files);
        args.push(&name);
        let before = listing(p);
        let started = std::time::Instant::now();
        let out = run_in(p, &args, &[]);
        let context = assert_refused(case, &out, &[&name, "not a railimpact output folder", files[0].0], &[]);
        assert!(started.elapsed().as_secs_f64() < 2.0, "refused after the work; {context}");
        survive(&d, &files, &context);
        assert_eq!(listing(p), before, "nothing written, nothing left beside it; {context}");
    }
}

#[test]
fn a_single_output_file_replaces_only_a_file_the_tool_wrote() {
    let dir = mc_dir();
    let p = dir.path();
    std::fs::write(p.join("cases.csv"), "striking_car.speed_kmh\n5\n6\n").unwrap();
    let eval = |out: &str| run_in(p, &["eval", "study.toml", "--cases", "cases.csv", "--out", out, "--quiet"], &[]);
    // A Parquet file railimpact wrote is replaced; a CSV (no mark) or a user's Parquet is not.
    ok(&eval("out.parquet"));
    ok(&eval("out.parquet"));
    ok(&eval("out.csv"));
    assert_refused("csv again", &eval("out.csv"), &["out.csv", "not a file railimpact wrote"], &[]);
    std::fs::write(p.join("mine.parquet"), "PAR1 the user's PAR1").unwrap();
    assert_refused("user's parquet", &eval("mine.parquet"), &["mine.parquet", "not a file railimpact wrote"], &[]);
    assert_eq!(std::fs::read_to_string(p.join("mine.parquet")).unwrap(), "PAR1 the user's PAR1");
    // rail-test's Markdown carries the mark and is replaced; the user's notes are not.
    let case1 = format!("{STUDIES}/paper_case1.toml");
    let rail = |out: &str| run_in(p, &["rail-test", &case1, "--out", out], &[]);
    ok(&rail("rail.md"));
    ok(&rail("rail.md"));
    std::fs::write(p.join("notes.md"), "# my notes\n").unwrap();
    let out = rail("notes.md");
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(p.join("notes.md")).unwrap(), "# my notes\n");
    // Nothing of the writers is left beside the files.
    let left: Vec<String> = std::fs::read_dir(p)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("railimpact-"))
        .collect();
    assert_eq!(left, Vec::<String>::new());
}

#[test]
fn a_second_writer_is_refused_up_front_while_the_first_holds_the_folder() {
    let dir = mc_dir();
    let p = dir.path();
    let tx = railimpact::io::OutputDir::begin(&p.join("out")).expect("first writer");
    let before = listing(p);
    let gondola = format!("{STUDIES}/gondola_double_stack_mc.toml");
    let commands: Vec<Vec<&str>> = vec![
        vec!["run", "study.toml", "--samples", "4", "--seed", "1", "--out", "out"],
        vec!["rare", &gondola, "--quantity", "slip_lading_1_m", "--threshold", "0.3", "--seed", "1", "--out", "out"],
        vec!["paper", "--studies", STUDIES, "--out", "out"],
    ];
    for args in commands {
        let out = run_in(p, &args, &[]);
        let context =
            assert_refused(args[0], &out, &["out", "another run is writing to it", ".out.railimpact-lock"], &[]);
        assert_eq!(listing(p), before, "{context}");
    }
    drop(tx);
    assert_eq!(beside(&p.join("out")), Vec::<String>::new(), "the lock is removed with its holder");
    ok(&run_in(p, &["run", "study.toml", "--samples", "4", "--seed", "1", "--out", "out", "--quiet"], &[]));
}

#[test]
fn a_temporary_name_the_tool_did_not_make_is_in_the_way_not_removed() {
    let dir = mc_dir();
    let p = dir.path();
    let theirs = users_folder(p, ".out.railimpact-tmp", &[("x.txt", "mine")]);
    let out = run_in(p, &["run", "study.toml", "--samples", "4", "--seed", "1", "--out", "out"], &[]);
    assert_refused("foreign temporary", &out, &[".out.railimpact-tmp", "in the way"], &[]);
    survive(&theirs, &[("x.txt", "mine")], "foreign temporary");
    assert!(!p.join("out").exists());
}

#[test]
fn out_dot_names_the_current_folder() {
    let dir = mc_dir();
    let p: PathBuf = dir.path().join("empty");
    std::fs::create_dir(&p).unwrap();
    std::fs::copy(dir.path().join("study.toml"), dir.path().join("s.toml")).unwrap();
    let study = dir.path().join("s.toml");
    let out: Output =
        run_in(&p, &["run", study.to_str().unwrap(), "--samples", "4", "--seed", "1", "--out", ".", "--quiet"], &[]);
    ok(&out);
    assert!(p.join("summary.md").exists());
}
