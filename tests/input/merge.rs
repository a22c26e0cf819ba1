//! `merge` refuses shards that do not belong together, naming the shard and what differs; an
//! empty shard is valid; shards of another build are refused; sample counts that cannot be held
//! are refused at once.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};
use std::time::Instant;

const STUDY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/gondola_double_stack_mc.toml");

fn railimpact(args: &[&str]) -> Output {
    railimpact_with(args, &[])
}

/// The binary with environment variables set (the build-identity test hook).
fn railimpact_with(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    c.args(args).env_remove("RAILIMPACT_TEST_BUILD_ID");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run railimpact")
}

/// Shard `k` of `m` of a 40-case run at a coarse step, with extra `--set`s.
fn shard(dir: &Path, k: usize, m: usize, samples: &str, set: &[&str]) -> String {
    let out = dir.join(format!("s{k}"));
    let shard = format!("{k}/{m}");
    let mut args = vec!["run", STUDY, "--samples", samples, "--seed", "4", "--shard", &shard, "--quiet"];
    let o = out.to_str().unwrap().to_string();
    args.extend(["--out", &o, "--set", "solver.step_s=1e-4"]);
    for s in set {
        args.extend(["--set", s]);
    }
    let r = railimpact(&args);
    assert!(r.status.success(), "shard {k}/{m}: {}", String::from_utf8_lossy(&r.stderr));
    o
}

fn merge(dirs: &[&str], out: &Path) -> Output {
    let mut args = vec!["merge"];
    args.extend(dirs);
    let o = out.to_str().unwrap().to_string();
    args.extend(["--out", &o]);
    railimpact(&args)
}

#[test]
fn shards_of_different_models_are_refused_naming_the_shard_and_what_differs() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (a, b) = (shard(d, 1, 2, "40", &[]), shard(d, 2, 2, "40", &[]));
    let out = d.join("merged");
    assert!(merge(&[&a, &b], &out).status.success());
    for (case, set) in [("struck car mass", "struck_car.mass_t=40"), ("t_end", "solver.t_end_s=3")] {
        let other = tmp.path().join(case.replace(' ', "_"));
        std::fs::create_dir_all(&other).unwrap();
        let b2 = shard(&other, 2, 2, "40", &[set]);
        let r = merge(&[&a, &b2], &d.join("m2"));
        common::assert_refused(case, &r, &[&b2, "model digest"], &["panicked"]);
        assert!(!d.join("m2").exists(), "{case}: nothing written");
    }
    // Another seed: its run.json says so.
    let other = d.join("seed");
    let r = railimpact(&[
        "run",
        STUDY,
        "--samples",
        "40",
        "--seed",
        "5",
        "--shard",
        "2/2",
        "--quiet",
        "--out",
        other.to_str().unwrap(),
        "--set",
        "solver.step_s=1e-4",
    ]);
    assert!(r.status.success());
    common::assert_refused("seed", &merge(&[&a, other.to_str().unwrap()], &d.join("m3")), &["seed"], &[]);
}

#[test]
fn a_shard_holding_another_shards_cases_or_missing_one_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (a, b, c) = (shard(d, 1, 3, "30", &[]), shard(d, 2, 3, "30", &[]), shard(d, 3, 3, "30", &[]));
    common::assert_refused("missing", &merge(&[&a, &c], &d.join("m")), &["missing", "2"], &[]);
    std::fs::copy(Path::new(&a).join("cases.parquet"), Path::new(&b).join("cases.parquet")).unwrap();
    common::assert_refused("copied cases", &merge(&[&a, &b, &c], &d.join("m")), &[&b, "cases.parquet"], &[]);
    assert!(!d.join("m").exists());
}

#[test]
fn an_empty_shard_is_valid_and_merges_to_the_unsharded_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let shards: Vec<String> = (1..=5).map(|k| shard(d, k, 5, "3", &[])).collect();
    let refs: Vec<&str> = shards.iter().map(String::as_str).collect();
    let merged = d.join("merged");
    let r = merge(&refs, &merged);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let whole = d.join("whole");
    let r = railimpact(&[
        "run",
        STUDY,
        "--samples",
        "3",
        "--seed",
        "4",
        "--quiet",
        "--out",
        whole.to_str().unwrap(),
        "--set",
        "solver.step_s=1e-4",
    ]);
    assert!(r.status.success());
    for f in ["cases.parquet", "exceedance.parquet", "fragility.parquet"] {
        assert!(std::fs::read(merged.join(f)).unwrap() == std::fs::read(whole.join(f)).unwrap(), "{f} differs");
    }
}

#[test]
fn sample_counts_that_cannot_be_held_are_refused_at_once() {
    for n in ["18446744073709551615", "1000000000000"] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("o");
        // The fastest of three tries: a busy machine slows process start-up, not the refusal.
        let fastest = (0..3)
            .map(|_| {
                let started = Instant::now();
                let r = railimpact(&["run", STUDY, "--samples", n, "--seed", "1", "--out", out.to_str().unwrap()]);
                common::assert_refused(n, &r, &["--samples", "--shard"], &["panicked"]);
                started.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(fastest < 1.0, "refused in {fastest} s");
        assert!(!out.exists());
    }
}

#[test]
fn a_shard_from_another_build_is_refused_with_nothing_written() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let a = shard(d, 1, 2, "40", &[]);
    let other = d.join("other_build");
    let o = other.to_str().unwrap();
    let args = ["run", STUDY, "--samples", "40", "--seed", "4", "--shard", "2/2", "--quiet", "--out", o];
    let r = railimpact_with(
        &[&args[..], &["--set", "solver.step_s=1e-4"]].concat(),
        &[("RAILIMPACT_TEST_BUILD_ID", "feedfacefeedface")],
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let out = d.join("merged");
    common::assert_refused(
        "shard of another build",
        &merge(&[&a, o], &out),
        &[o, "engine build", "rerun the shard"],
        &["panicked"],
    );
    assert!(!out.exists(), "nothing written");
    // Shards that all come from another build than the merging one: refused too.
    let a2 = d.join("a2");
    let a2s = a2.to_str().unwrap();
    let args1 = ["run", STUDY, "--samples", "40", "--seed", "4", "--shard", "1/2", "--quiet", "--out", a2s];
    let r = railimpact_with(
        &[&args1[..], &["--set", "solver.step_s=1e-4"]].concat(),
        &[("RAILIMPACT_TEST_BUILD_ID", "feedfacefeedface")],
    );
    assert!(r.status.success());
    common::assert_refused(
        "every shard of another build",
        &merge(&[a2s, o], &out),
        &["feedfacefeedface", "this merge is build"],
        &[],
    );
    assert!(!out.exists(), "nothing written");
}

/// A shard of another seed whose `run.json` claims the right one (issue 27): merge draws a few
/// of its cases' inputs again from the claimed seed and refuses it, naming the shard and the
/// case, with nothing written.
#[test]
fn a_shard_of_another_seed_claiming_the_right_one_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let a = shard(d, 1, 2, "40", &[]);
    let other = d.join("seed5");
    std::fs::create_dir_all(&other).unwrap();
    let out = other.join("s2");
    let o = out.to_str().unwrap();
    let r = railimpact(&[
        "run",
        STUDY,
        "--samples",
        "40",
        "--seed",
        "5",
        "--shard",
        "2/2",
        "--quiet",
        "--out",
        o,
        "--set",
        "solver.step_s=1e-4",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let run_json = out.join("run.json");
    let text = std::fs::read_to_string(&run_json).unwrap();
    std::fs::write(&run_json, text.replace("\"seed\": 5", "\"seed\": 4")).unwrap();
    let merged = d.join("merged");
    let r = merge(&[&a, o], &merged);
    common::assert_refused("a seed-5 shard claiming seed 4", &r, &["seed5/s2", "seed 4 draws", "not this seed's"], &[]);
    assert!(!merged.exists());
}
