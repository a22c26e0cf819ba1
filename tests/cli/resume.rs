//! A `run` killed part-way and started again with the same arguments picks up from its last
//! complete chunk and writes files byte-identical to those of a run never interrupted; a restart
//! with other arguments is refused and leaves the partial run alone; a chunk altered, truncated or
//! computed by another build is refused, naming the file, with nothing written.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

const STUDY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/gondola_double_stack_mc.toml");
const FILES: [&str; 3] = ["cases.parquet", "exceedance.parquet", "fragility.parquet"];

/// 9 000 cases: three checkpoint chunks of 4 096 (the last one short).
fn command(out: &Path, seed: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    c.args(["run", STUDY, "--samples", "9000", "--seed", seed, "--quiet", "--set", "solver.step_s=1e-4"])
        .arg("--out")
        .arg(out)
        .env_remove("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS")
        .env_remove("RAILIMPACT_TEST_BUILD_ID");
    c
}

fn run(out: &Path) -> Output {
    command(out, "9").output().expect("run railimpact")
}

fn same_files(a: &Path, b: &Path, what: &str) {
    for f in FILES {
        assert!(std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(), "{what}: {f} differs");
    }
}

#[test]
fn a_run_killed_at_three_moments_resumes_to_byte_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    assert!(run(&reference).status.success());
    let partial =
        |out: &Path| out.with_file_name(format!(".{}.railimpact-partial", out.file_name().unwrap().to_string_lossy()));
    assert!(!partial(&reference).exists(), "the checkpoint is removed after a complete run");
    // Killed right after its first, second and last chunk (before any output is written).
    for k in 1..=3 {
        let out = tmp.path().join(format!("killed_after_{k}"));
        let killed = command(&out, "9").env("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS", k.to_string()).output().unwrap();
        assert!(!killed.status.success(), "the hook aborts the run");
        assert!(!out.exists(), "nothing under --out after a kill");
        let chunks = std::fs::read_dir(partial(&out)).unwrap().filter(|e| {
            let name = e.as_ref().unwrap().file_name().to_string_lossy().into_owned();
            name.starts_with("chunk-") && name.ends_with(".parquet")
        });
        assert_eq!(chunks.count(), k, "{k} chunks kept");
        let resumed = run(&out);
        assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
        same_files(&reference, &out, &format!("killed after chunk {k}"));
        assert!(!partial(&out).exists());
    }
    // A real SIGKILL at some moment of the computation.
    let out = tmp.path().join("sigkill");
    let mut child = command(&out, "9").spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    let _ = child.kill();
    let _ = child.wait();
    let resumed = run(&out);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    same_files(&reference, &out, "SIGKILL");
}

#[test]
fn a_restart_with_other_arguments_is_refused_and_keeps_the_partial_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let killed = command(&out, "9").env("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS", "1").output().unwrap();
    assert!(!killed.status.success());
    let other = command(&out, "10").output().unwrap();
    common::assert_refused("other seed", &other, &["partial", "--seed"], &["panicked"]);
    let partial = tmp.path().join(".o.railimpact-partial");
    assert!(partial.join("args.json").is_file() && !out.exists());
    let resumed = run(&out);
    assert!(resumed.status.success(), "the same arguments still resume");
}

/// `cases.parquet` has a row group per 16 384 case ids; a run of 20 000 cases spans two. Resumed
/// after a kill, or merged from three shards whose boundaries fall inside the first row group,
/// it is the same bytes as a run never interrupted or sharded.
#[test]
fn runs_past_a_row_group_resume_and_merge_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_railimpact");
    let run_args = |out: &Path, shard: Option<&str>| {
        let mut c = Command::new(bin);
        c.args(["run", STUDY, "--samples", "20000", "--seed", "3", "--quiet"]).arg("--out").arg(out);
        if let Some(s) = shard {
            c.args(["--shard", s]);
        }
        c.env_remove("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS");
        c
    };
    let reference = tmp.path().join("reference");
    assert!(run_args(&reference, None).status().unwrap().success());
    let groups = railimpact::io::table::ParquetGroups::open(&reference.join("cases.parquet"), u64::MAX).unwrap();
    let mut rows = Vec::new();
    groups
        .for_each(|t| {
            rows.push(t.rows());
            Ok(())
        })
        .unwrap();
    assert_eq!(rows, [16384, 3616], "row groups at multiples of 16 384 case ids");
    // Killed after four chunks (16 384 cases: the first row group's worth), then resumed.
    let out = tmp.path().join("resumed");
    let killed = run_args(&out, None).env("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS", "4").output().unwrap();
    assert!(!killed.status.success());
    assert!(run_args(&out, None).status().unwrap().success());
    same_files(&reference, &out, "resumed past a row group");
    // Three shards: [0, 6666), [6666, 13333), [13333, 20000).
    let shards: Vec<_> = (1..=3).map(|k| tmp.path().join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        assert!(run_args(d, Some(&format!("{}/3", k + 1))).status().unwrap().success());
    }
    let merged = tmp.path().join("merged");
    let m = Command::new(bin).arg("merge").args(&shards).arg("--out").arg(&merged).output().unwrap();
    assert!(m.status.success(), "{}", String::from_utf8_lossy(&m.stderr));
    same_files(&reference, &merged, "merged from shards cut inside a row group");
}

/// The first chunk of a run of `out` killed after its second chunk (with `env` set).
fn killed_after_two(out: &Path, env: &[(&str, &str)]) -> std::path::PathBuf {
    killed_after_two_of_seed(out, "9", env)
}

/// [`killed_after_two`] of a run of seed `seed`.
fn killed_after_two_of_seed(out: &Path, seed: &str, env: &[(&str, &str)]) -> std::path::PathBuf {
    let mut c = command(out, seed);
    c.env("RAILIMPACT_TEST_ABORT_AFTER_CHUNKS", "2");
    for (k, v) in env {
        c.env(k, v);
    }
    assert!(!c.output().unwrap().status.success(), "the hook aborts the run");
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    out.with_file_name(format!(".{name}.railimpact-partial")).join(format!("chunk-{:020}.parquet", 0))
}

/// A resume of `out` is refused with exit code 2, naming `needles`, and writes nothing.
fn refused(case: &str, out: &Path, needles: &[&str]) {
    refused_with_seed(case, out, "9", needles)
}

/// [`refused`] for a resume with seed `seed`.
fn refused_with_seed(case: &str, out: &Path, seed: &str, needles: &[&str]) {
    let r = command(out, seed).output().expect("run railimpact");
    common::assert_refused(case, &r, needles, &["panicked"]);
    assert!(!out.exists(), "{case}: nothing under --out");
}

#[test]
fn a_chunk_altered_truncated_or_from_another_build_is_refused_with_nothing_written() {
    use railimpact::io::table::{read_parquet, to_parquet};
    use railimpact::io::Column;
    let tmp = tempfile::tempdir().unwrap();
    let chunk_name = format!("chunk-{:020}.parquet", 0);
    // One value of one chunk multiplied by 3, written back as valid Parquet.
    let out = tmp.path().join("tampered");
    let chunk = killed_after_two(&out, &[]);
    let mut t = read_parquet(&chunk).unwrap();
    let c = t.names.iter().position(|n| n == "slip_lading_1_m").unwrap();
    let Column::F64(v) = &mut t.columns[c] else { panic!("an f64 column") };
    v[17] *= 3.0;
    std::fs::write(&chunk, to_parquet(&t).unwrap()).unwrap();
    refused("one value changed", &out, &[&chunk_name, "bytes", "altered", "remove", ".tampered.railimpact-partial"]);
    // The same chunk cut short.
    let out = tmp.path().join("truncated");
    let chunk = killed_after_two(&out, &[]);
    let bytes = std::fs::read(&chunk).unwrap();
    std::fs::write(&chunk, &bytes[..bytes.len() / 2]).unwrap();
    refused("truncated chunk", &out, &[&chunk_name, "truncated", "start the run afresh"]);
    // A partial run left by another build (simulated by the test hook).
    let out = tmp.path().join("other_build");
    let chunk = killed_after_two(&out, &[("RAILIMPACT_TEST_BUILD_ID", "0123456789abcdef")]);
    refused(
        "another build's partial run",
        &out,
        &["other_build.railimpact-partial", "engine build", "remove the folder"],
    );
    // A chunk of another build put into this build's partial run: args.json says this build.
    let this_build = {
        let reference = tmp.path().join("reference");
        assert!(run(&reference).status.success());
        let facts: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(reference.join("run.json")).unwrap()).unwrap();
        facts["build_id"].as_str().unwrap().to_string()
    };
    assert_eq!(this_build.len(), 16);
    let args = chunk.with_file_name("args.json");
    let text = std::fs::read_to_string(&args).unwrap();
    std::fs::write(&args, text.replace("0123456789abcdef", &this_build)).unwrap();
    refused("another build's chunk", &out, &[&chunk_name, "engine build 0123456789abcdef", &this_build]);
    // Removing the folder starts afresh, as the message says.
    std::fs::remove_dir_all(chunk.parent().unwrap()).unwrap();
    assert!(run(&out).status.success());
    same_files(&tmp.path().join("reference"), &out, "started afresh");
}

/// A checkpoint knows its seed (issue 27): chunks of a seed-6 run copied into a stopped seed-5
/// run, a seed-6 partial run whose `args.json` is edited to seed 5, and a seed-6 chunk whose
/// record is edited to seed 5 with its digest made again are all refused, naming the field, with
/// nothing written; the seed-5 run then resumes to the bytes of an uninterrupted one.
#[test]
fn a_chunk_of_another_seed_is_refused_however_its_records_read() {
    let tmp = tempfile::tempdir().unwrap();
    let chunk_name = format!("chunk-{:020}.parquet", 0);
    let six = killed_after_two_of_seed(&tmp.path().join("six"), "6", &[]);
    let copy_chunks = |to: &Path| {
        for ext in ["parquet", "json"] {
            let name = format!("chunk-{:020}.{ext}", 0);
            std::fs::copy(six.with_file_name(&name), to.with_file_name(&name)).unwrap();
        }
    };
    // Seed-6 chunks copied over a stopped seed-5 run's.
    let out = tmp.path().join("five");
    let five = killed_after_two_of_seed(&out, "5", &[]);
    copy_chunks(&five);
    refused_with_seed("a seed-6 chunk in a seed-5 run", &out, "5", &[&chunk_name, "seed is 6", "this run's is 5"]);
    // A seed-6 partial run whose args.json says seed 5.
    let out = tmp.path().join("edited_args");
    let chunk = killed_after_two_of_seed(&out, "6", &[]);
    let args = chunk.with_file_name("args.json");
    let text = std::fs::read_to_string(&args).unwrap();
    std::fs::write(&args, text.replace("\"seed\": 6", "\"seed\": 5")).unwrap();
    refused_with_seed("args.json edited to seed 5", &out, "5", &[&chunk_name, "seed is 6"]);
    // ... and its chunk records edited to seed 5, their digests made again: the inputs give it away.
    for entry in std::fs::read_dir(chunk.parent().unwrap()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.starts_with("chunk-") && name.ends_with(".json")) {
            continue;
        }
        let mut record: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        record["seed"] = 5.into();
        record["record_digest"] = "".into();
        let body = serde_json::to_string(&record).unwrap();
        record["record_digest"] = railimpact::digest::digest(body.as_bytes()).into();
        std::fs::write(&path, serde_json::to_string_pretty(&record).unwrap()).unwrap();
    }
    refused_with_seed("records edited to seed 5", &out, "5", &[&chunk_name, "seed 5 draws", "not this seed's"]);
    // A record edited without its digest is named as altered.
    let record = chunk.with_file_name(format!("chunk-{:020}.json", 0));
    let text = std::fs::read_to_string(&record).unwrap();
    std::fs::write(&record, text.replace("\"rows\": 4096", "\"rows\": 4095")).unwrap();
    refused_with_seed("record edited", &out, "5", &[&chunk_name, "record_digest", "altered"]);
    // The seed-5 run, its own chunks back, resumes to the bytes of an uninterrupted run.
    let out = tmp.path().join("five_again");
    let _ = killed_after_two_of_seed(&out, "5", &[]);
    assert!(command(&out, "5").output().unwrap().status.success());
    let reference = tmp.path().join("five_reference");
    assert!(command(&reference, "5").output().unwrap().status.success());
    same_files(&reference, &out, "seed 5 resumed");
}
