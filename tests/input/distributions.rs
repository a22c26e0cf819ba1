//! Bad random inputs to `railimpact run`: bad distribution tables, distributions that can produce
//! non-physical values, bad `[sampling]` and `[thresholds]` entries and bad run options. Every one
//! must end with exit code 2 and a single `error:` line on stderr that names the offending key,
//! without a panic, and without writing anything (no output folder, no new file).

use crate::common;

use common::edit;

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::{Command, Output};

const STUDY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/gondola_double_stack_mc.toml");
const CURVES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/data/mt2_draft_gear.csv");

/// The distributions of the reference study, as written in it.
const SPEED: &str = r#"speed_kmh = { dist = "truncnormal", mean = 6.0, sd = 1.2, min = 3.0, max = 10.0 }"#;
const LOWER_MASS: &str = r#"mass_t = { dist = "uniform", min = 26.0, max = 32.0 }"#;
const LOWER_MU: &str = r#"mu = { dist = "lognormal", mean = 0.4, cov = 0.2 }"#;
const SAMPLING: &str = "[sampling]\nmethod = \"random\"\n";

/// The text of the reference study.
fn study() -> String {
    std::fs::read_to_string(STUDY).expect("read studies/gondola_double_stack_mc.toml")
}

/// The reference study with `striking_car.speed_kmh` given as `dist` (an inline table).
fn speed(dist: &str) -> String {
    edit(&study(), SPEED, &format!("speed_kmh = {dist}"))
}

/// The reference study with `lading.lower.mass_t` given as `dist`.
fn lower_mass(dist: &str) -> String {
    edit(&study(), LOWER_MASS, &format!("mass_t = {dist}"))
}

/// The reference study with `lading.lower.mu` given as `dist`.
fn lower_mu(dist: &str) -> String {
    edit(&study(), LOWER_MU, &format!("mu = {dist}"))
}

/// The reference study with `extra` appended to its `[sampling]` section.
fn sampling(extra: &str) -> String {
    edit(&study(), SAMPLING, &format!("{SAMPLING}{extra}\n"))
}

/// A temporary folder holding `study.toml` and `data/mt2_draft_gear.csv`.
struct Dir {
    tmp: tempfile::TempDir,
}

impl Dir {
    fn new(study_text: &str) -> Dir {
        Dir { tmp: common::study_dir(study_text, &std::fs::read_to_string(CURVES).expect("read curves")) }
    }

    fn out(&self) -> PathBuf {
        self.tmp.path().join("out")
    }

    /// Every path under the folder.
    fn listing(&self) -> BTreeSet<PathBuf> {
        common::listing(self.tmp.path())
    }

    /// `railimpact run <dir>/study.toml --samples SAMPLES --seed 1 --out <dir>/out ARGS`, run in
    /// the folder.
    fn run(&self, samples: &str, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_railimpact"))
            .current_dir(self.tmp.path())
            .arg("run")
            .arg(self.tmp.path().join("study.toml"))
            .args(["--samples", samples, "--seed", "1", "--out"])
            .arg(self.out())
            .args(args)
            .output()
            .expect("run railimpact")
    }
}

/// Runs the study text `study_text` with `--samples SAMPLES` and extra `args`, and checks it
/// fails as bad input: exit code 2, one `error:` line containing every one of `needles` and none
/// of `absent`, no panic, nothing on stdout, no output folder, no new file. `case` names the case
/// in failures.
fn bad_full(case: &str, study_text: &str, samples: &str, args: &[&str], needles: &[&str], absent: &[&str]) {
    let dir = Dir::new(study_text);
    let before = dir.listing();
    let out = dir.run(samples, args);
    let context = common::assert_refused(case, &out, needles, absent);
    assert!(!dir.out().exists(), "the output folder was created; {context}");
    assert_eq!(dir.listing(), before, "files were written; {context}");
}

/// A bad study file, run with `--samples 4` and no extra arguments.
fn bad_study(case: &str, study_text: &str, needles: &[&str]) {
    bad_full(case, study_text, "4", &[], needles, &[]);
}

/// The reference study run with `--samples 4` and bad extra arguments.
fn bad_args(case: &str, args: &[&str], needles: &[&str]) {
    bad_full(case, &study(), "4", args, needles, &[]);
}

/// Runs `study_text` with `--samples 4 ARGS` and checks it succeeds and writes `cases.parquet`.
fn good(case: &str, study_text: &str, args: &[&str]) {
    let dir = Dir::new(study_text);
    let out = dir.run("4", args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "case `{case}`: stderr:\n{stderr}");
    assert!(!stderr.contains("panicked"), "case `{case}`: stderr:\n{stderr}");
    let cases = std::fs::metadata(dir.out().join("cases.parquet")).expect("cases.parquet written");
    assert!(cases.len() > 0, "case `{case}`: empty cases.parquet");
}

// ---- positive controls ---------------------------------------------------------------------

#[test]
fn unmodified_study_runs() {
    good("unmodified gondola study", &study(), &[]);
}

/// The boundaries of the support check: a mass truncated at 0.5 t (> 0) and a speed from a
/// uniform starting at 0 (a speed may be 0) are accepted.
#[test]
fn distributions_inside_the_range_run() {
    good(
        "truncnormal mass, min = 0.5",
        &lower_mass(r#"{ dist = "truncnormal", mean = 28.0, sd = 2.0, min = 0.5, max = 40.0 }"#),
        &[],
    );
    good("uniform speed, min = 0", &speed(r#"{ dist = "uniform", min = 0.0, max = 8.0 }"#), &["--quiet"]);
}

// ---- bad distribution parameters -----------------------------------------------------------

#[test]
fn normal_sd_not_positive() {
    for sd in ["0.0", "0", "-1.2"] {
        let s = speed(&format!(r#"{{ dist = "normal", mean = 6.0, sd = {sd} }}"#));
        bad_study(&format!("normal sd = {sd}"), &s, &["striking_car.speed_kmh.sd", "must be > 0"]);
    }
}

#[test]
fn truncnormal_min_not_below_max() {
    for (min, max) in [("10.0", "3.0"), ("5.0", "5.0")] {
        let s = speed(&format!(r#"{{ dist = "truncnormal", mean = 6.0, sd = 1.2, min = {min}, max = {max} }}"#));
        bad_study(&format!("truncnormal min = {min}, max = {max}"), &s, &["striking_car.speed_kmh.min", "max"]);
    }
}

#[test]
fn lognormal_cov_not_positive() {
    for cov in ["0.0", "-0.2"] {
        let s = lower_mu(&format!(r#"{{ dist = "lognormal", mean = 0.4, cov = {cov} }}"#));
        bad_study(&format!("lognormal cov = {cov}"), &s, &["lading.lower.mu.cov", "must be > 0"]);
    }
}

#[test]
fn lognormal_mean_not_positive() {
    for mean in ["0.0", "-0.4"] {
        let s = lower_mu(&format!(r#"{{ dist = "lognormal", mean = {mean}, cov = 0.2 }}"#));
        bad_study(&format!("lognormal mean = {mean}"), &s, &["lading.lower.mu.mean", "must be > 0"]);
    }
}

#[test]
fn uniform_min_not_below_max() {
    for (min, max) in [("32.0", "26.0"), ("28.0", "28.0")] {
        let s = lower_mass(&format!(r#"{{ dist = "uniform", min = {min}, max = {max} }}"#));
        bad_study(&format!("uniform min = {min}, max = {max}"), &s, &["lading.lower.mass_t.min", "max"]);
    }
}

#[test]
fn triangular_mode_outside_min_max() {
    for mode in ["9.0", "3.0"] {
        let s = speed(&format!(r#"{{ dist = "triangular", min = 4.0, mode = {mode}, max = 8.0 }}"#));
        bad_study(&format!("triangular mode = {mode}"), &s, &["striking_car.speed_kmh.mode", "[min, max]"]);
    }
}

#[test]
fn beta_shape_not_positive() {
    for alpha in ["0.0", "-1.0"] {
        let s = lower_mu(&format!(r#"{{ dist = "beta", alpha = {alpha}, beta = 2.0, min = 0.2, max = 0.6 }}"#));
        bad_study(&format!("beta alpha = {alpha}"), &s, &["lading.lower.mu.alpha", "must be > 0"]);
    }
    let s = lower_mu(r#"{ dist = "beta", alpha = 2.0, beta = 0.0, min = 0.2, max = 0.6 }"#);
    bad_study("beta beta = 0", &s, &["lading.lower.mu.beta", "must be > 0"]);
}

#[test]
fn weibull_shape_not_positive() {
    for shape in ["0.0", "-2.0"] {
        let s = lower_mass(&format!(r#"{{ dist = "weibull", shape = {shape}, scale = 28.0 }}"#));
        bad_study(&format!("weibull shape = {shape}"), &s, &["lading.lower.mass_t.shape", "must be > 0"]);
    }
    let s = lower_mass(r#"{ dist = "weibull", shape = 10.0, scale = 0.0 }"#);
    bad_study("weibull scale = 0", &s, &["lading.lower.mass_t.scale", "must be > 0"]);
}

#[test]
fn discrete_negative_weight() {
    let s = speed(r#"{ dist = "discrete", values = [5.0, 6.0, 7.0], weights = [-0.2, 0.6, 0.6] }"#);
    bad_study("discrete weight -0.2", &s, &["striking_car.speed_kmh.weights", "-0.2"]);
}

#[test]
fn discrete_weights_not_summing_to_one() {
    for weights in ["[0.3, 0.3, 0.3]", "[0.5, 0.5, 0.5]"] {
        let s = speed(&format!(r#"{{ dist = "discrete", values = [5.0, 6.0, 7.0], weights = {weights} }}"#));
        bad_study(&format!("discrete weights {weights}"), &s, &["striking_car.speed_kmh.weights", "sum"]);
    }
}

#[test]
fn discrete_lengths_differ() {
    let s = speed(r#"{ dist = "discrete", values = [5.0, 6.0, 7.0], weights = [0.5, 0.5] }"#);
    bad_study("discrete 3 values, 2 weights", &s, &["striking_car.speed_kmh.weights", "entries"]);
}

#[test]
fn discrete_empty_values() {
    let s = speed(r#"{ dist = "discrete", values = [], weights = [] }"#);
    bad_study("discrete values = []", &s, &["striking_car.speed_kmh.values", "non-empty"]);
}

/// A truncnormal whose interval lies far in the upper tail of its normal: both CDF values round
/// to 1 and the mean used to come out NaN, reported as `= nan: must be a finite number`.
#[test]
fn truncnormal_interval_far_in_the_tail() {
    for min in ["8.0", "9.0", "50.0"] {
        let s = speed(&format!(r#"{{ dist = "truncnormal", mean = 0.0, sd = 1.0, min = {min}, max = 60.0 }}"#));
        bad_full(
            &format!("truncnormal N(0, 1) on [{min}, 60]"),
            &s,
            "4",
            &[],
            &["striking_car.speed_kmh.mean", "tail"],
            &["nan", "NaN"],
        );
    }
}

/// A Weibull shape so small that the mean overflows used to be reported as `= inf`.
#[test]
fn weibull_mean_overflows() {
    let s = lower_mass(r#"{ dist = "weibull", shape = 0.001, scale = 1.0 }"#);
    bad_full("weibull shape = 0.001", &s, "4", &[], &["lading.lower.mass_t.shape"], &["inf"]);
}

// ---- bad distribution tables ---------------------------------------------------------------

#[test]
fn unknown_dist_name() {
    let s = speed(r#"{ dist = "gaussian", mean = 6.0, sd = 1.0 }"#);
    bad_study("dist = gaussian", &s, &["striking_car.speed_kmh.dist", "gaussian", "unknown"]);
}

#[test]
fn dist_not_a_string() {
    let s = speed("{ dist = 3, mean = 6.0, sd = 1.0 }");
    bad_study("dist = 3", &s, &["striking_car.speed_kmh.dist", "must be a string"]);
}

#[test]
fn unknown_key_in_distribution() {
    let s = speed(r#"{ dist = "normal", mean = 6.0, sigma = 1.0 }"#);
    bad_study("normal with sigma", &s, &["striking_car.speed_kmh.sigma", "unknown key"]);
}

#[test]
fn missing_key_in_distribution() {
    let s = speed(r#"{ dist = "normal", mean = 6.0 }"#);
    bad_study("normal without sd", &s, &["striking_car.speed_kmh.sd", "missing"]);
}

#[test]
fn parameter_not_a_number() {
    let s = speed(r#"{ dist = "normal", mean = "six", sd = 1.0 }"#);
    bad_study("normal mean = \"six\"", &s, &["striking_car.speed_kmh.mean", "finite number"]);
}

// ---- distributions that can produce non-physical values --------------------------------------

#[test]
fn untruncated_normal_mass() {
    let s = lower_mass(r#"{ dist = "normal", mean = 28.0, sd = 2.0 }"#);
    bad_study("normal lading mass", &s, &["`lading.lower.mass_t`", "outside the parameter's range", "(0, 10000]"]);
}

#[test]
fn speeds_and_masses_are_bounded_above() {
    // A speed range up to 1e308 km/h would explode the fragility bins; a Weibull of shape 0.01
    // has an astronomically large top quantile. A lognormal speed whose largest drawable value
    // stays below 60 km/h is fine.
    bad_study(
        "uniform speed to 1e308",
        &speed(r#"{ dist = "uniform", min = 5.0, max = 1e308 }"#),
        &["`striking_car.speed_kmh`", "[0, 60]"],
    );
    bad_study(
        "weibull shape 0.01",
        &speed(r#"{ dist = "weibull", shape = 0.01, scale = 6.0 }"#),
        &["`striking_car.speed_kmh`", "[0, 60]"],
    );
    let curves = std::fs::read_to_string(CURVES).expect("read curves");
    let ok = common::study_dir(&speed(r#"{ dist = "lognormal", mean = 6.0, cov = 0.2 }"#), &curves);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .arg("params")
        .arg(ok.path().join("study.toml"))
        .output()
        .unwrap();
    assert!(out.status.success(), "lognormal speed: {}", String::from_utf8_lossy(&out.stderr));
    bad_study(
        "mass 1e308 t",
        &edit(&study(), "mass_t = 22.5", "mass_t = 1e308"),
        &["`struck_car.mass_t`", "(0, 10000]"],
    );
}

#[test]
fn untruncated_normal_mu() {
    let s = lower_mu(r#"{ dist = "normal", mean = 0.4, sd = 0.05 }"#);
    bad_study("normal mu", &s, &["`lading.lower.mu`", "outside the parameter's range", ">= 0"]);
}

#[test]
fn uniform_mass_from_minus_one() {
    let s = lower_mass(r#"{ dist = "uniform", min = -1.0, max = 32.0 }"#);
    bad_study("uniform mass [-1, 32]", &s, &["`lading.lower.mass_t`", "outside the parameter's range", "(0, 10000]"]);
}

/// A mass must be > 0, so a truncation at exactly 0 (which the quantile can reach) is rejected.
#[test]
fn truncnormal_mass_from_zero() {
    let s = lower_mass(r#"{ dist = "truncnormal", mean = 28.0, sd = 2.0, min = 0.0, max = 40.0 }"#);
    bad_study(
        "truncnormal mass [0, 40]",
        &s,
        &["`lading.lower.mass_t`", "outside the parameter's range", "(0, 10000]"],
    );
    let s = lower_mass(r#"{ dist = "uniform", min = 0.0, max = 32.0 }"#);
    bad_study("uniform mass [0, 32]", &s, &["`lading.lower.mass_t`", "outside the parameter's range", "(0, 10000]"]);
}

#[test]
fn discrete_speed_with_negative_value() {
    let s = speed(r#"{ dist = "discrete", values = [-1.0, 6.0], weights = [0.5, 0.5] }"#);
    bad_study("discrete speed -1", &s, &["`striking_car.speed_kmh`", "outside the parameter's range", "[0, 60]"]);
}

#[test]
fn distribution_on_a_key_that_is_not_a_parameter() {
    let s = edit(&study(), SPEED, &format!("{SPEED}\ncolour = {{ dist = \"uniform\", min = 1, max = 2 }}"));
    bad_study("striking_car.colour", &s, &["striking_car.colour", "unknown key"]);
}

#[test]
fn distribution_on_a_text_key() {
    let s = edit(&study(), "on = \"struck_car\"", "on = { dist = \"uniform\", min = 1, max = 2 }");
    bad_study("lading.lower.on", &s, &["lading.lower.on", "text key", "only numeric parameters"]);
}

// ---- through --set ---------------------------------------------------------------------------

#[test]
fn bad_distribution_through_set() {
    bad_args(
        "--set uniform min > max",
        &["--set", r#"striking_car.speed_kmh={ dist = "uniform", min = 8.0, max = 5.0 }"#],
        &["(--set)", "striking_car.speed_kmh.min"],
    );
}

#[test]
fn non_physical_distribution_through_set() {
    bad_args(
        "--set normal mass",
        &["--set", r#"lading.upper.mass_t={ dist = "normal", mean = 26.0, sd = 3.0 }"#],
        &["(--set)", "`lading.upper.mass_t`", "outside the parameter's range"],
    );
}

#[test]
fn distribution_on_unknown_key_through_set() {
    bad_args(
        "--set striking_car.colour",
        &["--set", r#"striking_car.colour={ dist = "uniform", min = 1, max = 2 }"#],
        &["(--set)", "striking_car.colour"],
    );
}

// ---- [sampling] ------------------------------------------------------------------------------

#[test]
fn unknown_sampling_method() {
    let s = edit(&study(), "method = \"random\"", "method = \"sobol\"");
    bad_study("method = sobol", &s, &["sampling.method", "sobol"]);
}

#[test]
fn unknown_sampling_key() {
    let s = sampling("methods = \"random\"");
    bad_study("sampling.methods", &s, &["sampling.methods", "unknown key"]);
}

#[test]
fn correlation_with_a_non_random_parameter() {
    let s =
        sampling("[[sampling.correlation]]\nbetween = [\"lading.lower.mu\", \"struck_car.mass_t\"]\nspearman = 0.5");
    bad_study("correlation with struck_car.mass_t", &s, &["sampling.correlation[0].between", "random inputs"]);
}

#[test]
fn correlation_with_itself() {
    let s = sampling("[[sampling.correlation]]\nbetween = [\"lading.lower.mu\", \"lading.lower.mu\"]\nspearman = 0.5");
    bad_study("correlation of mu with itself", &s, &["sampling.correlation[0].between"]);
}

#[test]
fn correlation_of_one() {
    for rho in ["1.0", "-1.0", "1", "1.5"] {
        let s = sampling(&format!(
            "[[sampling.correlation]]\nbetween = [\"lading.lower.mu\", \"lading.upper.mu\"]\nspearman = {rho}"
        ));
        bad_study(&format!("spearman = {rho}"), &s, &["sampling.correlation[0].spearman", "(-1, 1)"]);
    }
}

#[test]
fn correlation_with_unknown_key() {
    let s = sampling("[[sampling.correlation]]\nbetween = [\"lading.lower.mu\", \"lading.upper.mu\"]\npearson = 0.5");
    bad_study("correlation pearson", &s, &["sampling.correlation[0].pearson", "unknown key"]);
}

#[test]
fn correlations_not_positive_definite() {
    let pair = |a: &str, b: &str, rho: f64| {
        format!("[[sampling.correlation]]\nbetween = [\"{a}\", \"{b}\"]\nspearman = {rho:?}\n")
    };
    let s = sampling(&format!(
        "{}{}{}",
        pair("lading.lower.mu", "lading.upper.mu", 0.9),
        pair("lading.lower.mu", "striking_car.speed_kmh", 0.9),
        pair("lading.upper.mu", "striking_car.speed_kmh", -0.9),
    ));
    bad_study("correlations +0.9, +0.9, -0.9", &s, &["sampling.correlation", "positive definite"]);
}

#[test]
fn correlation_with_latin_hypercube() {
    let s = edit(&study(), "method = \"random\"", "method = \"latin_hypercube\"");
    let s = edit(
        &s,
        "method = \"latin_hypercube\"\n",
        "method = \"latin_hypercube\"\n[[sampling.correlation]]\nbetween = [\"lading.lower.mu\", \"lading.upper.mu\"]\nspearman = 0.5\n",
    );
    bad_study("correlation with latin_hypercube", &s, &["sampling.correlation", "latin_hypercube"]);
}

// ---- thresholds ------------------------------------------------------------------------------

#[test]
fn unknown_threshold_in_file() {
    let s = edit(&study(), "[thresholds]\n", "[thresholds]\nnosuch_m = 0.1\n");
    bad_study("thresholds.nosuch_m", &s, &["thresholds.nosuch_m", "unknown key"]);
}

#[test]
fn bad_threshold_value_in_file() {
    let s = edit(&study(), "[thresholds]\n", "[thresholds]\npeak_coupler_force_n = \"far\"\n");
    bad_study("thresholds.peak_coupler_force_n = far", &s, &["thresholds.peak_coupler_force_n", "finite numbers"]);
}

#[test]
fn unknown_threshold_on_command_line() {
    bad_args("--threshold nosuch_m=0.1", &["--threshold", "nosuch_m=0.1"], &["--threshold", "nosuch_m"]);
}

#[test]
fn bad_threshold_value_on_command_line() {
    bad_args("--threshold slip_lading_1_m=far", &["--threshold", "slip_lading_1_m=far"], &["--threshold"]);
}

// ---- run options -----------------------------------------------------------------------------

#[test]
fn zero_samples() {
    bad_full("--samples 0", &study(), "0", &[], &["--samples 0", ">= 1"], &[]);
}

#[test]
fn shard_beyond_count() {
    bad_args("--shard 3/2", &["--shard", "3/2"], &["--shard 3/2", "K/M"]);
}

#[test]
fn shard_not_k_of_m() {
    for shard in ["x", "0/2", "1/0", "1"] {
        bad_args(&format!("--shard {shard}"), &["--shard", shard], &[&format!("--shard {shard}"), "K/M"]);
    }
}

#[test]
fn target_cov_not_positive() {
    for cov in ["0", "-0.1"] {
        let arg = format!("--target-cov={cov}");
        bad_args(&arg, &[&arg], &[&format!("--target-cov {cov}"), "> 0"]);
    }
}

#[test]
fn target_cov_with_shard() {
    bad_args("--target-cov with --shard", &["--target-cov", "0.1", "--shard", "1/2"], &["--target-cov", "--shard"]);
}

#[test]
fn level_outside_zero_one() {
    bad_args("--level 1", &["--level", "1"], &["--level 1", "(0, 1)"]);
}

/// One bound, one place: the command line's refusal of `--level`, `--shard`, `--target-cov` and
/// `--samples` is the line of the library's own check (`McOptions::check`, which the Python
/// package calls too), word for word; and the sensitivity's `--bootstrap` likewise.
#[test]
fn run_options_refused_alike_by_the_command_line_and_the_library() {
    use railimpact::analysis::mc::McOptions;
    use railimpact::analysis::sensitivity::SensOptions;
    let dir = Dir::new(&study());
    let lib_study = railimpact::study::load_study(&dir.tmp.path().join("study.toml"), &[]).expect("the study loads");
    let base = McOptions {
        samples: 4,
        seed: 1,
        shard: None,
        target_cov: None,
        level: 0.95,
        extra_thresholds: Vec::new(),
        batch: Default::default(),
        checkpoint: None,
    };
    assert!(base.check(&lib_study).is_ok());
    let cases: Vec<(&str, Vec<&str>, McOptions)> = vec![
        ("--level 1", vec!["--level", "1"], McOptions { level: 1.0, ..base.clone() }),
        ("--level -0.5", vec!["--level=-0.5"], McOptions { level: -0.5, ..base.clone() }),
        ("--shard 3/2", vec!["--shard", "3/2"], McOptions { shard: Some((3, 2)), ..base.clone() }),
        ("--target-cov 0", vec!["--target-cov", "0"], McOptions { target_cov: Some(0.0), ..base.clone() }),
        (
            "--threshold inf",
            vec!["--threshold", "slip_lading_1_m=inf"],
            McOptions { extra_thresholds: vec![("slip_lading_1_m".into(), f64::INFINITY)], ..base.clone() },
        ),
    ];
    for (case, args, opts) in cases {
        let out = dir.run("4", &args);
        common::assert_refused(case, &out, &[], &[]);
        let cli = String::from_utf8_lossy(&out.stderr).trim_end().to_string();
        let lib = opts.check(&lib_study).expect_err(case).to_string();
        assert_eq!(cli, format!("error: {lib}"), "case `{case}`: the command line and the library differ");
    }
    let zero = McOptions { samples: 0, ..base.clone() }.check(&lib_study).unwrap_err().to_string();
    let out = dir.run("0", &[]);
    common::assert_refused("--samples 0", &out, &[], &[]);
    assert_eq!(String::from_utf8_lossy(&out.stderr).trim_end(), format!("error: {zero}"));

    let sens = SensOptions {
        samples: 64,
        seed: 1,
        bootstrap: 99,
        level: 0.95,
        extra_thresholds: Vec::new(),
        batch: Default::default(),
    };
    let lib = sens.check(&lib_study).unwrap_err().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .current_dir(dir.tmp.path())
        .args(["sensitivity", "study.toml", "--samples", "64", "--seed", "1", "--bootstrap", "99", "--out", "s"])
        .output()
        .expect("run railimpact");
    common::assert_refused("--bootstrap 99", &out, &["--bootstrap 99", "between 100 and 100000"], &[]);
    assert_eq!(String::from_utf8_lossy(&out.stderr).trim_end(), format!("error: {lib}"));
}

#[test]
fn no_random_parameter() {
    let s = edit(&study(), SPEED, "speed_kmh = 6.0");
    let s = edit(&s, LOWER_MASS, "mass_t = 29.0");
    let s = edit(&s, LOWER_MU, "mu = 0.4");
    let s = edit(&s, r#"mass_t = { dist = "uniform", min = 20.0, max = 32.0 }"#, "mass_t = 26.0");
    let s = edit(&s, r#"mu = { dist = "lognormal", mean = 0.3, cov = 0.15 }"#, "mu = 0.3");
    bad_study("no distribution", &s, &["no parameter is random"]);
}

#[test]
fn target_cov_needs_explicit_thresholds() {
    let s = edit(
        &study(),
        "slip_lading_1_m = [0.1, 0.2, 0.3]\nslip_lading_2_m = [0.1, 0.2, 0.3]\nslip_on_support_2_m = [0.05, 0.1, 0.15]",
        "",
    );
    let dir = common::study_dir(&s, &std::fs::read_to_string(CURVES).unwrap());
    let out = Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .args(["run", "study.toml", "--samples", "10", "--seed", "1", "--target-cov", "0.1", "--out", "o"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    common::assert_refused("target-cov without thresholds", &out, &["--target-cov", "thresholds"], &[]);
}
