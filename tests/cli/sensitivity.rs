//! `railimpact sensitivity` end to end: the files and their schema, the note for an output that
//! does not vary, reproducibility with the seed, the refusal of correlated inputs, and readings
//! only where the usable blocks support them (issue 27: a design with no usable block refused,
//! "no estimate" for too few, a lead the bootstrap does not resolve not called one).

use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_railimpact")).current_dir(env!("CARGO_MANIFEST_DIR")).args(args).output().unwrap()
}

const SPEED: &str = "striking_car.speed_kmh={ dist = \"uniform\", min = 5.0, max = 8.0 }";
const MU: &str = "lading.lower.mu={ dist = \"uniform\", min = 0.35, max = 0.45 }";
const MASS: &str = "lading.upper.mass_t={ dist = \"uniform\", min = 25.0, max = 30.0 }";

fn sens(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "sensitivity",
        "studies/paper_case1.toml",
        "--samples",
        "25",
        "--seed",
        "3",
        "--bootstrap",
        "100",
        "--quiet",
    ];
    args.extend(["--out", out.to_str().unwrap(), "--set", SPEED, "--set", MU, "--set", MASS]);
    args.extend(extra);
    run(&args)
}

#[test]
fn report_files_schema_constant_outputs_and_seed_reproducibility() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    // A threshold no case reaches: its exceedance indicator is constant.
    for d in [&a, &b] {
        let o = sens(d, &["--threshold", "slip_lading_1_m=50", "--threshold", "slip_lading_2_m=0.2"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in ["sobol.parquet", "regression.parquet"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between runs with one seed"
        );
    }
    let sobol = railimpact::io::table::read_parquet(&a.join("sobol.parquet")).unwrap();
    assert_eq!(sobol.names, ["quantity", "parameter", "s1", "s1_low", "s1_high", "st", "st_low", "st_high"]);
    let reg = railimpact::io::table::read_parquet(&a.join("regression.parquet")).unwrap();
    assert_eq!(reg.names, ["quantity", "parameter", "src", "srrc", "r2", "r2_rank"]);
    let q = match sobol.column("quantity") {
        Some(railimpact::io::Column::Str(q)) => q.clone(),
        _ => panic!("quantity column"),
    };
    assert!(q.iter().any(|x| x == "slip_lading_2_m") && q.iter().any(|x| x == "1{slip_lading_2_m > 0.2}"));
    assert!(!q.iter().any(|x| x == "1{slip_lading_1_m > 50}"), "a constant output must have no indices");
    for col in ["s1", "st"] {
        let v = sobol.f64_column(col).unwrap();
        assert!(v.iter().all(|x| x.is_finite()), "{col}: {v:?}");
    }
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("### `1{slip_lading_1_m > 50}`") && report.contains("does not vary"), "{report}");
    assert!(report.contains("Leading driver") && a.join("sobol.svg").is_file());
}

#[test]
fn correlated_inputs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let o = sens(
        &out,
        &[
            "--set",
            "sampling.correlation=[{ between = [\"striking_car.speed_kmh\", \"lading.lower.mu\"], spearman = 0.3 }]",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("independent") && err.lines().count() == 1, "{err}");
    assert!(!out.exists());
}

#[test]
fn an_input_without_effect_gets_a_note_and_no_indices() {
    // The trace sampling interval changes no output: its AB runs equal their A runs exactly.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = sens(&out, &["--set", "solver.output_interval_s={ dist = \"uniform\", min = 0.001, max = 0.002 }"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("No effect: `solver.output_interval_s`"), "{report}");
    let text = |f: &str| {
        let t = railimpact::io::table::read_parquet(&out.join(f)).unwrap();
        match t.column("parameter") {
            Some(railimpact::io::Column::Str(p)) => p.clone(),
            _ => panic!("no parameter column in {f}"),
        }
    };
    for f in ["sobol.parquet", "regression.parquet"] {
        let params = text(f);
        assert!(!params.iter().any(|p| p == "solver.output_interval_s"), "{f} has rows for the input without effect");
        assert!(params.iter().any(|p| p == "striking_car.speed_kmh"), "{f} keeps the inputs with an effect");
    }
}

/// Refused up front like `run`, with the reason, exit code 2 and nothing written: a base sample
/// whose design cannot be held (no allocation abort), and one too small for five inputs; `rare`
/// with a level that cannot be held.
#[test]
fn sizes_that_cannot_be_held_or_are_too_small_for_the_inputs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = out.to_str().unwrap();
    let gondola = "studies/gondola_double_stack_mc.toml";
    let huge = run(&["sensitivity", gondola, "--samples", "1000000000000", "--seed", "1", "--out", o]);
    let stderr = String::from_utf8_lossy(&huge.stderr);
    assert_eq!(huge.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--samples 1000000000000") && stderr.contains("GiB"), "{stderr}");
    let small = run(&["sensitivity", gondola, "--samples", "2", "--seed", "1", "--out", o]);
    let stderr = String::from_utf8_lossy(&small.stderr);
    assert_eq!(small.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--samples 2") && stderr.contains("5 random inputs") && stderr.contains("N large enough"),
        "{stderr}"
    );
    let rare = run(&[
        "rare",
        gondola,
        "--quantity",
        "slip_lading_1_m",
        "--threshold",
        "1",
        "--seed",
        "1",
        "--per-level",
        "1000000000000",
        "--out",
        o,
    ]);
    let stderr = String::from_utf8_lossy(&rare.stderr);
    assert_eq!(rare.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--per-level 1000000000000") && stderr.contains("GiB"), "{stderr}");
    assert!(!out.exists(), "nothing written");
}

/// The gondola's design with `solver.t_end_s` too short for its cases to settle (issue 27).
fn short_gondola(out: &Path, t_end_s: &str) -> std::process::Output {
    let t_end = format!("solver.t_end_s={t_end_s}");
    let o = out.to_str().unwrap();
    run(&[
        "sensitivity",
        "studies/gondola_double_stack_mc.toml",
        "--samples",
        "30",
        "--seed",
        "1",
        "--set",
        &t_end,
        "--quiet",
        "--out",
        o,
    ])
}

/// Issue 27: with no block of `d + 2` runs all ok there is nothing to estimate. The run is
/// refused (exit code 2, one line with the runs not ok and what to do, nothing written), never
/// reported as an output that no input changes.
#[test]
fn the_no_block_sensitivity_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = short_gondola(&out, "0.05");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("none of the 30 blocks") && err.contains("210 of 210 runs not ok"), "{err}");
    assert!(err.contains("raise solver.t_end_s") && err.contains("nothing was written"), "{err}");
    assert!(!out.exists(), "nothing written");
}

/// Issue 27: with some blocks ok but fewer than the estimates need (the floor of N, 5 (d + 1)),
/// every quantity is "no estimate": NaN rows in the tables, no reading, and never "no input
/// changes it", "No effect" or a zero-width interval.
#[test]
fn too_few_usable_blocks_give_no_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = short_gondola(&out, "0.6");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for false_reading in ["no input changes it", "No effect", "Leading driver", "Negligible", "does not vary"] {
        assert!(!report.contains(false_reading), "`{false_reading}` in\n{report}");
    }
    assert!(report.contains("fewer than the 30"), "{report}");
    let sections = report.matches("\n### ").count();
    assert!(sections > 0 && report.matches("\nNo estimate: ").count() == sections, "{report}");
    for (f, cols) in [
        ("sobol.parquet", &["s1", "s1_low", "s1_high", "st", "st_low", "st_high"][..]),
        ("regression.parquet", &["src", "srrc", "r2", "r2_rank"][..]),
    ] {
        let t = railimpact::io::table::read_parquet(&out.join(f)).unwrap();
        for c in cols {
            let v = t.f64_column(c).unwrap();
            assert!(!v.is_empty() && v.iter().all(|x| x.is_nan()), "{f} {c}: {v:?}");
        }
    }
}

/// Issue 27: an exceedance indicator crossed in fewer than five of the usable blocks gets no
/// estimate (its indices would rest on those few blocks, and a bootstrap that misses them),
/// whereas one that no run crosses still reads as not varying.
#[test]
fn an_event_crossed_in_a_handful_of_blocks_gets_no_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    // In the 25 blocks of this design 1{slip_lading_1_m > 0.24} is crossed in one block's A or B
    // run, 1{slip_lading_1_m > 50} in none.
    let o = sens(&out, &["--threshold", "slip_lading_1_m=0.24", "--threshold", "slip_lading_1_m=50"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let section = |q: &str| {
        let start = report.find(&format!("### `{q}`")).unwrap_or_else(|| panic!("no section {q}"));
        let rest = &report[start + 4..];
        rest[..rest.find("\n### ").or_else(|| rest.find("![")).unwrap()].to_string()
    };
    let rare = section("1{slip_lading_1_m > 0.24}");
    assert!(rare.contains("No estimate") && rare.contains("in only 1 of the 25 usable blocks"), "{rare}");
    assert!(!rare.contains("Leading driver") && !rare.contains("no input changes it"), "{rare}");
    let never = section("1{slip_lading_1_m > 50}");
    assert!(never.contains("does not vary") && never.contains("no input changes it"), "{never}");
    let sobol = railimpact::io::table::read_parquet(&out.join("sobol.parquet")).unwrap();
    let (Some(railimpact::io::Column::Str(q)), Some(s1)) = (sobol.column("quantity"), sobol.f64_column("s1")) else {
        panic!("sobol.parquet columns")
    };
    let rows: Vec<f64> =
        q.iter().zip(&s1).filter(|(q, _)| *q == "1{slip_lading_1_m > 0.24}").map(|(_, v)| *v).collect();
    assert!(rows.len() == 3 && rows.iter().all(|v| v.is_nan()), "{rows:?}");
}

/// Issue 27's audit: "Leading driver" only where the bootstrap tells the first input's total index
/// ahead of the second's at the run's level. In the committed gondola design the two frictions'
/// ST for a slip of the upper lading past 0.15 m (0.64 and 0.61, overlapping intervals) are not
/// told apart; the impact speed's lead for the lower lading's slip is.
#[test]
fn a_lead_the_bootstrap_does_not_resolve_is_not_called_the_leading_driver() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let o = out.to_str().unwrap();
    let r = run(&[
        "sensitivity",
        "studies/gondola_double_stack_mc.toml",
        "--samples",
        "4096",
        "--seed",
        "2026",
        "--quiet",
        "--out",
        o,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let reading = |q: &str| {
        let start = report.find(&format!("### `{q}`")).unwrap_or_else(|| panic!("no section {q}"));
        let rest = &report[start + 4..];
        rest[..rest.find("\n### ").or_else(|| rest.find("![")).unwrap()].to_string()
    };
    let tied = reading("1{slip_on_support_2_m > 0.15}");
    assert!(!tied.contains("Leading driver"), "{tied}");
    assert!(
        tied.contains("Largest total index: `lading.lower.mu`")
            && tied.contains("not told apart from `lading.upper.mu`"),
        "{tied}"
    );
    let clear = reading("slip_lading_1_m");
    assert!(
        clear.contains("Leading driver: `striking_car.speed_kmh`") && clear.contains("Next: `lading.lower.mu`"),
        "{clear}"
    );
}
