//! Fitted fragility functions of a Monte Carlo run: `fragility_fit.parquet` with its schema, a fit
//! whose median lies where the deterministic model says, the pairs that cannot be fitted left out
//! and named in the summary, and plots with forces in kN or MN on a log probability axis.

use railimpact::analysis::mc::{self, McOptions};
use railimpact::io::table::read_parquet;
use railimpact::io::Column;
use railimpact::kernel::BatchOptions;
use railimpact::study::load_study;
use std::path::Path;

fn options(samples: usize, extra: Vec<(String, f64)>) -> McOptions {
    McOptions {
        samples,
        seed: 11,
        shard: None,
        target_cov: None,
        level: 0.95,
        extra_thresholds: extra,
        batch: BatchOptions::default(),
        checkpoint: None,
    }
}

#[test]
fn run_writes_fitted_fragilities_and_names_what_it_left_out() {
    // Speed uniform on [4, 9] km/h and the cushion's friction random: the slip of the lower lading
    // is not a function of speed alone, so its exceedances overlap in speed and a fragility fits.
    let sets: Vec<String> = [
        "striking_car.speed_kmh={ dist = \"uniform\", min = 4.0, max = 9.0 }",
        "lading.lower.mu={ dist = \"lognormal\", mean = 0.4, cov = 0.2 }",
        "solver.step_s=1e-4",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let study = load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_case1.toml"), &sets).unwrap();
    let extra = vec![("slip_lading_1_m".to_string(), 0.15), ("slip_lading_1_m".to_string(), 5.0)];
    let run = mc::run(&study, &options(600, extra), &|_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    mc::write_run(railimpact::io::OutputDir::begin(dir.path()).unwrap(), &run).unwrap();
    let t = read_parquet(&dir.path().join("fragility_fit.parquet")).unwrap();
    assert_eq!(
        t.names,
        [
            "quantity",
            "threshold",
            "median_kmh",
            "beta",
            "median_low",
            "median_high",
            "beta_low",
            "beta_high",
            "n",
            "n_exceed"
        ]
    );
    let Some(Column::Str(q)) = t.column("quantity") else { panic!("quantity column") };
    let th = t.f64_column("threshold").unwrap();
    let row = q.iter().zip(&th).position(|(q, t)| q == "slip_lading_1_m" && *t == 0.15).expect("a fit at 0.15 m");
    let (median, lo, hi) = (
        t.f64_column("median_kmh").unwrap()[row],
        t.f64_column("median_low").unwrap()[row],
        t.f64_column("median_high").unwrap()[row],
    );
    // At μ = 0.4 (about the median friction) the slip reaches 0.15 m near 7 km/h (paper case 1).
    eprintln!("θ = {median:.3} km/h [{lo:.3}, {hi:.3}]");
    assert!(lo < median && median < hi && (6.5..7.8).contains(&median));
    assert!(!q.iter().zip(&th).any(|(q, t)| q == "slip_lading_1_m" && *t == 5.0), "no case slips 5 m");
    let summary = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(
        summary.contains("## Fitted fragility functions") && summary.contains("`slip_lading_1_m` > 5: no exceedances")
    );
    let ex = std::fs::read_to_string(dir.path().join("exceedance.svg")).unwrap();
    assert!(ex.contains("peak_coupler_force (MN)") || ex.contains("peak_coupler_force (kN)"));
    assert!(ex.contains("1e-2") && !ex.contains("peak_coupler_force_n"), "log axis and no raw newtons");
    assert!(dir.path().join("fragility.svg").is_file());
}

#[test]
fn a_fit_on_two_exceedances_is_left_out_with_the_rule_as_reason() {
    let sets: Vec<String> = [
        "striking_car.speed_kmh={ dist = \"uniform\", min = 4.0, max = 9.0 }",
        "lading.lower.mu={ dist = \"lognormal\", mean = 0.4, cov = 0.2 }",
        "solver.step_s=1e-4",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let study = load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_case1.toml"), &sets).unwrap();
    // A first run finds the slips; the threshold between the second and third largest leaves
    // exactly two exceedances in a second run of the same cases.
    let first = mc::run(&study, &options(300, vec![]), &|_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    mc::write_run(railimpact::io::OutputDir::begin(&dir.path().join("first")).unwrap(), &first).unwrap();
    let cases = read_parquet(&dir.path().join("first/cases.parquet")).unwrap();
    let Some(Column::Str(status)) = cases.column("status") else { panic!("status") };
    assert!(status.iter().all(|s| s == "ok"), "every case settles");
    let mut slips = cases.f64_column("slip_lading_1_m").unwrap();
    slips.sort_by(|a, b| b.total_cmp(a));
    let threshold = 0.5 * (slips[1] + slips[2]);
    let run = mc::run(&study, &options(300, vec![("slip_lading_1_m".to_string(), threshold)]), &|_| {}).unwrap();
    let row = run.stats.exceedance.iter().find(|r| r.threshold == threshold).unwrap();
    assert_eq!(row.exceed_count, 2);
    assert!(!run.stats.fragility_fit.iter().any(|f| f.threshold == threshold), "two exceedances identify no fit");
    let left = run.stats.fragility_unfitted.iter().find(|u| u.threshold == threshold).expect("listed");
    assert!(
        left.reason.contains("only 2 of 300 cases exceed") && left.reason.contains("at least 5"),
        "{}",
        left.reason
    );
    mc::write_run(railimpact::io::OutputDir::begin(&dir.path().join("second")).unwrap(), &run).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("second/summary.md")).unwrap();
    assert!(summary.contains("at least 5 exceedances") && summary.contains("only 2 of 300 cases exceed"), "{summary}");
    // Every fit reported has its θ interval inside the simulated speeds.
    for f in &run.stats.fragility_fit {
        assert!(f.fit.median_low_kmh >= 4.0 && f.fit.median_high_kmh <= 9.0, "{f:?}");
    }
}

/// Issue 27's audit: with `solver.t_end_s` too short for any case to settle, no case is decided at
/// a threshold the running maxima did not pass. The fragility of such a threshold is left out as
/// having no case to fit, never as "no exceedances in 0 cases: the fragility median lies above
/// every simulated speed", and its exceedance probability is no estimate, not NaN.
#[test]
fn a_threshold_no_case_decides_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            "studies/paper_case1.toml",
            "--samples",
            "50",
            "--seed",
            "1",
            "--set",
            "striking_car.speed_kmh={ dist = \"uniform\", min = 5.0, max = 8.0 }",
            "--set",
            "solver.t_end_s=0.05",
            "--threshold",
            "slip_lading_1_m=0.1",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(!summary.contains("in 0 cases") && !summary.contains("NaN"), "{summary}");
    assert!(summary.contains("`slip_lading_1_m` > 0.1: no case is decided at this threshold"), "{summary}");
    assert!(summary.contains("| `slip_lading_1_m` | 0.1000 | 0 / 0 | 50 | no estimate |"), "{summary}");
}
