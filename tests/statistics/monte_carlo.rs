//! Monte Carlo runs against answers known in advance: an exceedance probability fixed by the
//! deterministic model, the coverage of the Clopper–Pearson interval, the stratification of the
//! Latin hypercube, the rank correlation of the copula; and reproducibility across threads, batch
//! sizes and shards, with the documented Parquet schema; cases not settled at `t_end_s` counted
//! for what their running maxima show, against a run long enough for them to settle.

use railimpact::analysis::mc::{self, McOptions, McRun};
use railimpact::io::table::{read_parquet, to_parquet};
use railimpact::io::Column;
use railimpact::kernel::{simulate, BatchOptions};
use railimpact::stats::clopper_pearson;
use railimpact::study::{curves::KMH, gear_fit, load_study, setup, Study};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};

fn paper_case1(set: &[&str]) -> Study {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_case1.toml");
    load_study(&path, &set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).expect("study")
}

fn options(samples: usize, seed: u64) -> McOptions {
    McOptions {
        samples,
        seed,
        shard: None,
        target_cov: None,
        level: 0.95,
        extra_thresholds: vec![],
        batch: BatchOptions::default(),
        checkpoint: None,
    }
}

fn run(study: &Study, opts: &McOptions) -> McRun {
    mc::run(study, opts, &|_| {}).expect("run")
}

#[test]
fn exceedance_estimate_covers_the_probability_known_from_the_deterministic_model() {
    // Only the impact speed is random, uniform on [5, 8] km/h; slip grows with speed, so
    // P(slip > s) = P(v > v*) = (8 − v*)/3 with v* the speed whose slip is s (bisection).
    let study = paper_case1(&["striking_car.speed_kmh={ dist = \"uniform\", min = 5.0, max = 8.0 }"]);
    let fit = gear_fit(&study).unwrap();
    let slip_at = |v: f64| {
        let mut s = study.clone();
        s.set_impact_speed_m_s(v * KMH);
        simulate(&setup(&s, &fit)).slip_lading_m[1]
    };
    let s_limit = 0.2;
    let (mut lo, mut hi) = (5.0, 8.0);
    assert!(slip_at(lo) < s_limit && slip_at(hi) > s_limit);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if slip_at(mid) > s_limit {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let exact = (8.0 - 0.5 * (lo + hi)) / 3.0;
    let mut opts = options(1200, 42);
    opts.extra_thresholds = vec![("slip_lading_2_m".into(), s_limit)];
    let r = run(&study, &opts);
    let row = r.stats.exceedance.iter().find(|e| e.quantity == "slip_lading_2_m" && e.threshold == s_limit).unwrap();
    assert_eq!(row.n, 1200);
    assert_eq!(row.n_failed, 0);
    assert!(
        row.ci_low <= exact && exact <= row.ci_high,
        "exact {exact} outside [{}, {}] (p̂ = {})",
        row.ci_low,
        row.ci_high,
        row.probability
    );
    let sd = (exact * (1.0 - exact) / 1200.0).sqrt();
    assert!((row.probability - exact).abs() < 4.0 * sd, "p̂ {} vs {exact}", row.probability);
}

#[test]
fn clopper_pearson_covers_a_known_bernoulli_probability_at_about_the_stated_level() {
    let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(7);
    for (p, n) in [(0.1, 50u64), (0.01, 400), (0.5, 20)] {
        let reps = 4000;
        let mut covered = 0;
        for _ in 0..reps {
            let k = (0..n).filter(|_| ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) < p).count() as u64;
            let (lo, hi) = clopper_pearson(k, n, 0.95);
            if lo <= p && p <= hi {
                covered += 1;
            }
        }
        let coverage = covered as f64 / reps as f64;
        // Exact intervals are conservative: coverage at least the level (less Monte Carlo error
        // of ±0.007 at 2 sd), and not absurdly wide.
        assert!((0.943..=0.995).contains(&coverage), "p = {p}, n = {n}: coverage {coverage}");
    }
}

#[test]
fn latin_hypercube_puts_one_case_in_each_stratum_and_the_copula_gives_the_rank_correlation() {
    let study = paper_case1(&[
        "striking_car.speed_kmh={ dist = \"uniform\", min = 5.0, max = 8.0 }",
        "lading.lower.mu={ dist = \"uniform\", min = 0.3, max = 0.5 }",
        "sampling.method=\"latin_hypercube\"",
    ]);
    let n = 500;
    let d = study.design(3, n).unwrap();
    let cols = d.columns(&(0..n as u64).collect::<Vec<_>>());
    for (k, (lo, hi)) in [(5.0, 8.0), (0.3, 0.5)].iter().enumerate() {
        let mut strata: Vec<usize> = cols[k].iter().map(|x| ((x - lo) / (hi - lo) * n as f64) as usize).collect();
        strata.sort();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "input {k}");
    }
    // Gaussian copula with Spearman 0.6 between the two mu.
    let mut s = paper_case1(&[
        "lading.lower.mu={ dist = \"lognormal\", mean = 0.4, cov = 0.2 }",
        "lading.upper.mu={ dist = \"uniform\", min = 0.2, max = 0.4 }",
    ]);
    s.sampling.correlations = vec![(0, 1, 0.6)];
    let n = 4000;
    let d = s.design(11, n).unwrap();
    let cols = d.columns(&(0..n as u64).collect::<Vec<_>>());
    let rank = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        for (pos, &i) in idx.iter().enumerate() {
            r[i] = pos as f64;
        }
        r
    };
    let (ra, rb) = (rank(&cols[0]), rank(&cols[1]));
    let m = (n as f64 - 1.0) / 2.0;
    let cov: f64 = ra.iter().zip(&rb).map(|(a, b)| (a - m) * (b - m)).sum();
    let var: f64 = ra.iter().map(|a| (a - m) * (a - m)).sum();
    let spearman = cov / var;
    assert!((spearman - 0.6).abs() < 0.03, "spearman {spearman}");
    // The marginals are untouched: the uniform stays within its bounds with its mean.
    let mean_b = cols[1].iter().sum::<f64>() / n as f64;
    assert!(cols[1].iter().all(|x| (0.2..=0.4).contains(x)) && (mean_b - 0.3).abs() < 0.005);
}

fn small_study() -> Study {
    paper_case1(&[
        "striking_car.speed_kmh={ dist = \"truncnormal\", mean = 6.0, sd = 1.0, min = 4.0, max = 8.5 }",
        "lading.lower.mu={ dist = \"lognormal\", mean = 0.4, cov = 0.2 }",
        "lading.upper.mass_t={ dist = \"triangular\", min = 20.0, mode = 28.0, max = 32.0 }",
        "thresholds.slip_lading_2_m=[0.1, 0.2]",
    ])
}

fn parquet_bytes(r: &McRun) -> [Vec<u8>; 3] {
    [
        to_parquet(&r.cases.to_table().unwrap()).unwrap(),
        to_parquet(&mc::exceedance_table(&r.stats.exceedance)).unwrap(),
        to_parquet(&mc::fragility_table(&r.stats.fragility)).unwrap(),
    ]
}

#[test]
fn outputs_are_bit_identical_across_threads_batch_sizes_and_shards() {
    let study = small_study();
    let n = 45;
    let base_opts = options(n, 2026);
    let one = run(&study, &McOptions { batch: BatchOptions::with_threads(Some(1)).unwrap(), ..base_opts.clone() });
    let reference = parquet_bytes(&one);
    for batch in [
        BatchOptions::with_threads(Some(2)).unwrap(),
        BatchOptions { chunk_cases: 5, ..BatchOptions::with_threads(Some(2)).unwrap() },
        BatchOptions { chunk_cases: 64, sort_by_key: false, ..BatchOptions::with_threads(Some(1)).unwrap() },
    ] {
        let other = run(&study, &McOptions { batch: batch.clone(), ..base_opts.clone() });
        assert!(parquet_bytes(&other) == reference, "{batch:?}");
    }
    // Three shards, written and merged, give the unsharded files.
    let dir = tempfile::tempdir().unwrap();
    let shard_dirs: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let r = run(&study, &McOptions { shard: Some((k, 3)), ..base_opts.clone() });
            let d = dir.path().join(format!("shard{k}"));
            mc::write_run(railimpact::io::OutputDir::begin(&d).unwrap(), &r).unwrap();
            d
        })
        .collect();
    // Merge in a scrambled order: the shard numbers, not the argument order, decide.
    let order = [&shard_dirs[2], &shard_dirs[0], &shard_dirs[1]];
    let merged = mc::merge(&order.iter().map(|p| p.as_path()).collect::<Vec<_>>()).unwrap();
    assert!(parquet_bytes(&merged) == reference, "merged shards differ from one run");
    let out = dir.path().join("merged");
    mc::write_run(railimpact::io::OutputDir::begin(&out).unwrap(), &merged).unwrap();
    let single = dir.path().join("single");
    mc::write_run(railimpact::io::OutputDir::begin(&single).unwrap(), &one).unwrap();
    for f in ["cases.parquet", "exceedance.parquet", "fragility.parquet", "fragility_fit.parquet"] {
        assert_eq!(std::fs::read(out.join(f)).unwrap(), std::fs::read(single.join(f)).unwrap(), "{f}");
    }
    // A missing shard is refused.
    let two: Vec<&Path> = shard_dirs[..2].iter().map(|p| p.as_path()).collect();
    assert!(mc::merge(&two).is_err());
}

#[test]
fn outputs_read_back_with_the_documented_schema() {
    let study = small_study();
    let dir = tempfile::tempdir().unwrap();
    let r = run(&study, &options(20, 5));
    mc::write_run(railimpact::io::OutputDir::begin(dir.path()).unwrap(), &r).unwrap();
    let cases = read_parquet(&dir.path().join("cases.parquet")).unwrap();
    assert_eq!(cases.rows(), 20);
    assert!(matches!(cases.column("case_id"), Some(Column::U64(v)) if v == &(0..20).collect::<Vec<u64>>()));
    for name in [
        "striking_car.speed_kmh",
        "lading.lower.mu",
        "lading.upper.mass_t",
        "impact_speed_kmh",
        "slip_lading_1_m",
        "slip_lading_2_m",
        "slip_on_support_2_m",
        "peak_coupler_force_n",
        "energy_residual_j",
    ] {
        assert!(matches!(cases.column(name), Some(Column::F64(_))), "cases.parquet: {name}");
    }
    assert!(matches!(cases.column("status"), Some(Column::Str(_))));
    let exc = read_parquet(&dir.path().join("exceedance.parquet")).unwrap();
    let expected = [
        "quantity",
        "threshold",
        "n",
        "n_failed",
        "undecided",
        "exceed_count",
        "probability",
        "ci_low",
        "ci_high",
        "probability_conservative",
        "ci_high_conservative",
    ];
    assert_eq!(exc.names, expected);
    assert!(matches!(exc.column("n"), Some(Column::U64(_))) && matches!(exc.column("quantity"), Some(Column::Str(_))));
    let q = match exc.column("quantity") {
        Some(Column::Str(q)) => q.clone(),
        _ => unreachable!(),
    };
    // Defaults: each lading's slip to the car, the stacked lading's slip, the coupler force.
    for name in ["slip_lading_1_m", "slip_lading_2_m", "slip_on_support_2_m", "peak_coupler_force_n"] {
        assert!(q.iter().any(|x| x == name), "{name} missing from exceedance");
    }
    let frag = read_parquet(&dir.path().join("fragility.parquet")).unwrap();
    assert_eq!(
        frag.names,
        [
            "quantity",
            "threshold",
            "speed_low_kmh",
            "speed_high_kmh",
            "n",
            "n_failed",
            "undecided",
            "exceed_count",
            "probability",
            "ci_low",
            "ci_high",
            "probability_conservative",
            "ci_high_conservative"
        ]
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run.json")).unwrap()).unwrap();
    assert_eq!(json["seed"], 5);
    assert!(std::fs::read_to_string(dir.path().join("summary.md")).unwrap().contains("Exceedance probabilities"));
    for svg in ["exceedance.svg", "fragility.svg", "inputs.svg"] {
        assert!(dir.path().join(svg).is_file(), "{svg}");
    }
}

#[test]
fn target_cov_stops_early_once_the_smallest_probability_is_precise_enough() {
    let study = small_study();
    let mut opts = options(100_000, 9);
    opts.target_cov = Some(0.2);
    let r = run(&study, &opts);
    let n = r.rows() as usize;
    assert!(n < 100_000 && n.is_multiple_of(1024), "{n} cases");
    // The smallest requested probability (a slip_lading_2_m threshold) meets the target.
    let p = r
        .stats
        .exceedance
        .iter()
        .filter(|e| e.quantity == "slip_lading_2_m")
        .map(|e| e.probability)
        .fold(1.0, f64::min);
    assert!(((1.0 - p) / (n as f64 * p)).sqrt() <= 0.2, "p = {p}, n = {n}");
}

/// The gondola study, 300 cases, seed 3, run to `t_end_s`, with slip thresholds 0.2 and 0.35 m.
fn gondola(t_end_s: f64) -> (McRun, railimpact::io::Table) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/gondola_double_stack_mc.toml");
    let study = load_study(&path, &[format!("solver.t_end_s={t_end_s}")]).unwrap();
    let extra = vec![("slip_lading_1_m".to_string(), 0.2), ("slip_lading_1_m".to_string(), 0.35)];
    let r = run(&study, &McOptions { extra_thresholds: extra, ..options(300, 3) });
    let cases = r.cases.to_table().unwrap();
    (r, cases)
}

#[test]
fn cases_not_settled_exceed_what_their_maxima_passed_and_the_rest_is_undecided() {
    // At 0.8 s some couplings are still moving: their peak slip so far is a lower bound.
    let (short, short_cases) = gondola(0.8);
    let (long, long_cases) = gondola(2.0);
    let status = |t: &railimpact::io::Table| match t.column("status") {
        Some(Column::Str(s)) => s.clone(),
        _ => panic!("status"),
    };
    let (s_status, l_status) = (status(&short_cases), status(&long_cases));
    let s_slip = short_cases.f64_column("slip_lading_1_m").unwrap();
    let l_slip = long_cases.f64_column("slip_lading_1_m").unwrap();
    assert!(l_status.iter().all(|s| s == "ok"), "2 s is long enough for every case");
    for th in [0.2, 0.35] {
        let row = short.stats.exceedance.iter().find(|r| r.quantity == "slip_lading_1_m" && r.threshold == th).unwrap();
        let count = |st: &str, above: bool| {
            s_status.iter().zip(&s_slip).filter(|(s, v)| *s == st && (**v > th) == above).count() as u64
        };
        let (ok_above, unsettled_above) = (count("ok", true), count("not_settled", true));
        let unsettled_below = count("not_settled", false);
        let unstable = s_status.iter().filter(|s| *s == "unstable").count() as u64;
        assert!(unsettled_below > 0, "some cases at {th} are undecided");
        assert_eq!(row.exceed_count, ok_above + unsettled_above, "at {th}: exceedances of ok and not settled cases");
        assert_eq!(row.undecided, unsettled_below + unstable, "at {th}");
        assert_eq!(row.n_failed, row.n - s_status.iter().filter(|s| *s == "ok").count() as u64);
        if th == 0.2 {
            assert!(unsettled_above > 0, "a not-settled case already past 0.2 m counts as exceeding");
        }
        // Case by case: what the short run counts as exceeding exceeds in the long run, an ok case
        // has the same slip, a not-settled one's slip is a lower bound of the long run's. Up to
        // the integration error: the runs share every step but the short run's last, which its
        // `t_end_s` shortens, and the two dense outputs over it differ by their interpolation
        // error (3.7e-12 m seen; 1e-6 m is a fifth of the local tolerance).
        for i in 0..s_slip.len() {
            match s_status[i].as_str() {
                "ok" => assert_eq!(s_slip[i], l_slip[i], "case {i}"),
                "not_settled" => assert!(s_slip[i] <= l_slip[i] + 1e-6, "case {i}: {} > {}", s_slip[i], l_slip[i]),
                _ => {}
            }
        }
        // The long run's probability lies in the short run's interval and between its bounds.
        let truth =
            long.stats.exceedance.iter().find(|r| r.quantity == "slip_lading_1_m" && r.threshold == th).unwrap();
        assert_eq!(truth.undecided, 0);
        let p = truth.probability;
        eprintln!(
            "at {th}: short {:.4} [{:.4}, {:.4}] (undecided {}), long {p:.4}",
            row.probability, row.ci_low, row.ci_high, row.undecided
        );
        assert!(row.ci_low <= p && p <= row.ci_high, "at {th}: {p} outside the short run's interval {row:?}");
        assert!(row.exceed_count as f64 / row.n as f64 <= p && p <= row.probability_conservative, "at {th}: bounds");
    }
}

/// `ParquetSink` encodes a group's columns in parallel; its bytes must be those of arrow-rs's
/// own `ArrowWriter` (one `write` and `flush` per group) on any number of threads.
#[test]
fn parquet_files_are_arrow_writers_bytes_on_any_thread_count() {
    use parquet::arrow::ArrowWriter;
    use railimpact::io::table::{arrow_batch, writer_properties, ParquetSink};
    use railimpact::io::Table;

    // Repeated values (dictionary pages), distinct ones (plain fallback), integers and text.
    let group = |rows: usize, seed: u64| {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut t = Table::default();
        t.push("x_m", Column::F64((0..rows).map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64).collect()));
        t.push("level_n", Column::F64((0..rows).map(|i| (i % 7) as f64).collect()));
        t.push("steps", Column::U64((0..rows).map(|i| i as u64 * 3).collect()));
        t.push("status", Column::Str((0..rows).map(|i| ["ok", "unstable"][i % 2].to_string()).collect()));
        t
    };
    let groups = [group(3000, 1), group(17, 2), group(2500, 3)];
    let reference = {
        let batch = |t: &Table| arrow_batch(t).unwrap();
        let mut w = ArrowWriter::try_new(Vec::new(), batch(&groups[0]).schema(), Some(writer_properties())).unwrap();
        for g in &groups {
            w.write(&batch(g)).unwrap();
            w.flush().unwrap();
        }
        w.into_inner().unwrap()
    };
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let bytes = pool.install(|| {
            let mut sink = ParquetSink::new(Vec::new(), &groups[0]).unwrap();
            for g in &groups {
                sink.write_group(g).unwrap();
            }
            sink.finish().unwrap()
        });
        assert!(bytes == reference, "{threads} threads: {} bytes, ArrowWriter {}", bytes.len(), reference.len());
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("one.parquet");
        std::fs::write(&file, pool.install(|| to_parquet(&groups[0]).unwrap())).unwrap();
        assert!(read_parquet(&file).unwrap() == groups[0], "{threads} threads: read back");
    }
}

/// Issue 27's audit: `compare` labels the intervals with the runs' own confidence level and the
/// limits with the quantity's unit (runs at `--level 0.9` compared on the coupler force: not
/// "95 % interval", not "m").
#[test]
fn compare_states_the_runs_level_and_the_quantitys_unit() {
    let dir = tempfile::tempdir().unwrap();
    let cli = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_railimpact"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    };
    let mut runs = Vec::new();
    for mu in ["0.4", "0.5"] {
        let d = dir.path().join(format!("mu{mu}"));
        let (m, t) = (format!("lading.lower.mu={mu}"), format!("title=mu {mu}"));
        cli(&[
            "run",
            "studies/paper_case1.toml",
            "--samples",
            "60",
            "--seed",
            "1",
            "--level",
            "0.9",
            "--set",
            "striking_car.speed_kmh={ dist = \"uniform\", min = 5.0, max = 8.0 }",
            "--set",
            &m,
            "--set",
            &t,
            "--threshold",
            "peak_coupler_force_n=1.5e6",
            "--quiet",
            "--out",
            d.to_str().unwrap(),
        ]);
        runs.push(d.to_str().unwrap().to_string());
    }
    let out = dir.path().join("c");
    cli(&["compare", &runs[0], &runs[1], "--quantity", "peak_coupler_force_n", "--out", out.to_str().unwrap()]);
    let md = std::fs::read_to_string(out.join("comparison.md")).unwrap();
    assert!(md.contains("P(> 1500000 N) [90 % interval]"), "{md}");
    assert!(!md.contains("95 %") && !md.contains("1500000 m"), "{md}");
}
