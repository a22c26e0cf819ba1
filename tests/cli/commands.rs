//! The command line end to end: `simulate --json` and `--trace`, `params` on every study,
//! `eval` (bit-identical to the scalar path, and every bad table refused with exit code 2).

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_railimpact"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run railimpact")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn study(name: &str) -> String {
    format!("studies/{name}")
}

fn studies() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("studies/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn simulate_json_has_every_documented_column() {
    let o = run(&["simulate", &study("paper_case1.toml"), "--json", "--set", "striking_car.speed_kmh=6"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for key in [
        "slip_lading_1_m",
        "slip_lading_2_m",
        "slip_on_support_1_m",
        "slip_on_support_2_m",
        "final_slip_lading_1_m",
        "final_slip_lading_2_m",
        "max_gear_travel_m",
        "peak_coupler_force_n",
        "peak_accel_striking_car_m_s2",
        "peak_accel_struck_car_m_s2",
        "peak_accel_lading_1_m_s2",
        "peak_accel_lading_2_m_s2",
        "energy_residual_j",
    ] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key}: {}", v[key]);
    }
    assert_eq!(v["status"], "ok");
    // 6 km/h case 1: the paper command's row (results/paper/paper_cases.csv) to the last bit.
    let csv =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper/paper_cases.csv")).unwrap();
    let row = csv.lines().find(|l| l.starts_with("case1,6,")).expect("case1 at 6 km/h");
    let slip1: f64 = row.split(',').nth(2).unwrap().parse().unwrap();
    assert_eq!(v["slip_lading_1_m"].as_f64().unwrap(), slip1);
}

#[test]
fn trace_is_written_as_parquet_and_csv_with_the_documented_columns() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["csv", "parquet"] {
        let file = dir.path().join(format!("trace.{ext}"));
        let o = run(&["simulate", &study("paper_case3.toml"), "--trace", file.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(file.is_file());
        if ext == "csv" {
            let text = std::fs::read_to_string(&file).unwrap();
            let header = text.lines().next().unwrap();
            for col in [
                "t_s",
                "x_striking_car_m",
                "v_lading_2_m_s",
                "a_struck_car_m_s2",
                "gear_travel_m",
                "gear_force_n",
                "contact_force_lading_1_n",
            ] {
                assert!(header.split(',').any(|c| c == col), "{col} missing from {header}");
            }
            // Sampled every output_interval_s = 1 ms from t = 0 to the end (about 0.6 s).
            let rows = text.lines().count() - 1;
            assert!((400..2000).contains(&rows), "{rows} rows");
        } else {
            let f = std::fs::File::open(&file).unwrap();
            let r = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
            assert!(r.schema().field_with_name("gear_force_n").is_ok());
        }
    }
    // No temporary file is left beside the outputs.
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 2, "{left:?}");
}

#[test]
fn params_lists_every_parameter_of_every_study() {
    for path in studies() {
        let o = run(&["params", path.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let list = v.as_array().expect("array");
        let names: Vec<&str> = list.iter().map(|p| p["name"].as_str().unwrap()).collect();
        let s = railimpact::study::load_study(&path, &[]).unwrap();
        let cars: Vec<String> = if !s.car_by_car {
            ["striking_car.mass_t", "striking_car.speed_kmh", "struck_car.mass_t", "struck_car.speed_kmh"]
                .map(String::from)
                .to_vec()
        } else {
            // A line given car by car (docs/model-cars.md).
            let mut v: Vec<String> = s
                .cars
                .iter()
                .flat_map(|c| ["mass_t", "brake_force_kn"].map(|k| format!("car.{}.{k}", c.name)))
                .collect();
            v.push(format!("car.{}.speed_kmh", s.cars[s.impact].name));
            v
        };
        let mut expected: Vec<&str> = cars.iter().map(String::as_str).collect();
        let lading: Vec<String> = s
            .ladings
            .iter()
            .flat_map(|l| ["mass_t", "mu", "k_n_per_m", "c_n_s_per_m"].map(|k| format!("lading.{}.{k}", l.name)))
            .collect();
        expected.extend(lading.iter().map(String::as_str));
        for n in expected {
            assert!(names.contains(&n), "{}: {n} not listed", path.display());
        }
        for p in list {
            assert!(p["value"].as_f64().is_some() && p["unit"].as_str().is_some(), "{p}");
        }
        // Every listed name is accepted back as a case-table column and as --set.
        for p in list {
            let arg = format!("{}={}", p["name"].as_str().unwrap(), p["value"]);
            let o = run(&["params", path.to_str().unwrap(), "--set", &arg]);
            assert!(o.status.success(), "--set {arg}: {}", stderr(&o));
        }
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn eval_lanes_and_scalar_agree_bit_for_bit_and_keep_the_input_columns() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("striking_car.speed_kmh,lading.upper.mu,lading.lower.mass_t\n");
    for i in 0..19 {
        csv.push_str(&format!("{},{},{}\n", 4.0 + 0.27 * i as f64, 0.25 + 0.01 * i as f64, 25.0 + (i % 5) as f64));
    }
    let cases = write(dir.path(), "cases.csv", &csv);
    let mut outs = Vec::new();
    for (kernel, threads) in [("lanes", "2"), ("scalar", "1"), ("lanes", "1")] {
        let out = dir.path().join(format!("out_{kernel}_{threads}.csv"));
        let o = run(&[
            "eval",
            &study("paper_case1.toml"),
            "--cases",
            &cases,
            "--out",
            out.to_str().unwrap(),
            "--kernel",
            kernel,
            "--threads",
            threads,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains("case-steps/s"), "{}", stderr(&o));
        outs.push(std::fs::read_to_string(out).unwrap());
    }
    assert_eq!(outs[0], outs[1], "lanes vs scalar");
    assert_eq!(outs[0], outs[2], "2 threads vs 1");
    let header = outs[0].lines().next().unwrap();
    assert!(
        header.starts_with("striking_car.speed_kmh,lading.upper.mu,lading.lower.mass_t,slip_lading_1_m"),
        "{header}"
    );
    assert!(header.ends_with(",status"));
    assert_eq!(outs[0].lines().count(), 20);
    // Parquet output, read back.
    let pq = dir.path().join("out.parquet");
    let o = run(&["eval", &study("paper_case1.toml"), "--cases", &cases, "--out", pq.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
    let r = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&pq).unwrap())
        .unwrap();
    assert_eq!(r.metadata().file_metadata().num_rows(), 19);
}

#[test]
fn eval_refuses_bad_tables_naming_column_and_row() {
    let dir = tempfile::tempdir().unwrap();
    let bad = [
        ("unknown.csv", "striking_car.speed_kmh,striking_car.colour\n6,1\n", &["striking_car.colour"][..]),
        (
            "missing.csv",
            "striking_car.speed_kmh,lading.upper.mu\n6,0.3\n7,\n",
            &["row 2", "lading.upper.mu", "missing"][..],
        ),
        ("short.csv", "striking_car.speed_kmh,lading.upper.mu\n6,0.3\n7\n", &["row 2", "lading.upper.mu"][..]),
        ("nan.csv", "striking_car.speed_kmh\n6\nnan\n", &["row 2", "striking_car.speed_kmh"][..]),
        ("inf.csv", "striking_car.speed_kmh\ninf\n", &["row 1", "striking_car.speed_kmh"][..]),
        ("text.csv", "striking_car.speed_kmh\nfast\n", &["row 1", "striking_car.speed_kmh", "not a number"][..]),
        ("empty.csv", "", &["empty"][..]),
        ("header_only.csv", "striking_car.speed_kmh\n", &["empty"][..]),
        ("negative_mass.csv", "lading.upper.mass_t\n20\n-5\n", &["row 2", "lading.upper.mass_t", "(0, 10000]"][..]),
        ("twice.csv", "lading.upper.mu,lading.upper.mu\n0.3,0.3\n", &["twice"][..]),
    ];
    for (name, text, needles) in bad {
        let cases = write(dir.path(), name, text);
        let out = dir.path().join(format!("{name}.parquet"));
        let o = run(&["eval", &study("paper_case1.toml"), "--cases", &cases, "--out", out.to_str().unwrap()]);
        let context = common::assert_refused(name, &o, needles, &[]);
        assert!(!out.exists(), "output written; {context}");
    }
    // A Parquet table with a null.
    use arrow_array::Float64Array;
    use arrow_schema::{DataType, Field, Schema};
    use std::sync::Arc;
    let schema = Arc::new(Schema::new(vec![Field::new("striking_car.speed_kmh", DataType::Float64, true)]));
    let col = Arc::new(Float64Array::from(vec![Some(6.0), None]));
    let batch = arrow_array::RecordBatch::try_new(schema.clone(), vec![col]).unwrap();
    let path = dir.path().join("null.parquet");
    let mut w = parquet::arrow::ArrowWriter::try_new(std::fs::File::create(&path).unwrap(), schema, None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let out = dir.path().join("null_out.parquet");
    let o =
        run(&["eval", &study("paper_case1.toml"), "--cases", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let context = common::assert_refused("null.parquet", &o, &["row 2", "striking_car.speed_kmh"], &[]);
    assert!(!out.exists(), "output written; {context}");
}

/// Every command on a one-loop curve file (FastSim's standard gear from the library): a
/// speed-independent gear, so no case is flagged as extrapolated in speed, whatever its speed.
#[test]
fn a_one_loop_file_runs_every_command_and_flags_no_case_as_extrapolated() {
    let curves = "--set=draft_gear.curves=\"data/fastsim_standard_draft_gear.csv\"";
    let o = run(&["params", &study("paper_case1.toml"), curves]);
    assert!(o.status.success(), "params: {}", stderr(&o));
    for kmh in ["1", "6", "12.9"] {
        let speed = format!("--set=striking_car.speed_kmh={kmh}");
        let o = run(&["simulate", &study("paper_case1.toml"), curves, &speed, "--json"]);
        assert!(o.status.success(), "simulate at {kmh} km/h: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
        assert_eq!(v["loop_speed_extrapolated"].as_f64(), Some(0.0), "{kmh} km/h: {v}");
        assert_eq!(v["status"], "ok");
    }
    let dir = tempfile::tempdir().unwrap();
    let cases = write(dir.path(), "cases.csv", "striking_car.speed_kmh\n2.0\n7.0\n12.9\n");
    let out = dir.path().join("out.csv");
    let o = run(&[
        "eval",
        &study("paper_case1.toml"),
        curves,
        "--cases",
        &cases,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "eval: {}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "loop_speed_extrapolated").expect("flag column");
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').nth(col), Some("0"), "{line}");
    }
    let mc = dir.path().join("mc");
    let o = run(&[
        "run",
        &study("gondola_double_stack_mc.toml"),
        curves,
        "--samples",
        "64",
        "--seed",
        "1",
        "--out",
        mc.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "run: {}", stderr(&o));
    let summary = std::fs::read_to_string(mc.join("summary.md")).unwrap();
    assert!(summary.contains("| cases resting on extrapolation in speed | 0 of 64 (0.00 %)"), "{summary}");
    assert!(summary.contains("| cases resting on a solid gear |"), "{summary}");
}

/// A study sampling the draft gear's uncertainty (a factor on the loops' forces, the energy law's
/// travel exponent) runs, samples them as inputs, and its summary says what share of its cases
/// rests on extrapolation in speed and on a solid gear.
#[test]
fn a_study_sampling_the_gear_runs_and_reports_its_extrapolated_share() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gear_sampled");
    let o = run(&[
        "run",
        &study("securement_friction.toml"),
        "--set",
        "draft_gear.speed_law=\"energy\"",
        "--set",
        "draft_gear.force_scale={ dist = \"lognormal\", mean = 1.0, cov = 0.1 }",
        "--set",
        "draft_gear.travel_exponent={ dist = \"truncnormal\", mean = 1.7955, sd = 0.0947, min = 1.5, max = 2.0 }",
        "--samples",
        "200",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "run: {}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("draft_gear.force_scale") && summary.contains("draft_gear.travel_exponent"), "{summary}");
    let line =
        summary.lines().find(|l| l.starts_with("| cases resting on extrapolation in speed |")).expect("share line");
    // Impact speeds truncnormal(6, 1.2) on [3, 10]: about a quarter outside 5-8 km/h.
    let k: u64 = line.split('|').nth(2).unwrap().split_whitespace().next().unwrap().parse().unwrap();
    assert!((20..=90).contains(&k), "{line}");
    assert!(line.contains("of 200"), "{line}");
}

#[test]
fn paper_writes_the_files_of_results_paper_whatever_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper");
    let mut names: Vec<_> = std::fs::read_dir(&committed).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("threads_{threads}"));
        let o = run(&["paper", "--threads", threads, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "paper --threads {threads}: {}", stderr(&o));
        let mut written: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name()).collect();
        written.sort();
        assert_eq!(written, names, "paper --threads {threads} writes the files of results/paper");
        // The marker records the command line and build that wrote the folder: not compared.
        for n in names.iter().filter(|n| n.to_str() != Some(railimpact::io::output_dir::MARKER)) {
            let same = std::fs::read(out.join(n)).unwrap() == std::fs::read(committed.join(n)).unwrap();
            assert!(same, "paper --threads {threads}: {n:?} differs from results/paper");
        }
    }
}

/// `railimpact gears` (the command of `results/gears/README.md`): the speed law's report, the
/// leave-one-out table reproducing the nearest-loop baseline at 8 km/h, the test speeds.
#[test]
fn gears_reports_the_speed_law_and_the_nearest_loop_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gears");
    let o = run(&[
        "gears",
        &study("paper_case1.toml"),
        "--library",
        "studies/data/rrs_sa3_draft_gear.csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "gears: {}", stderr(&o));
    let report = std::fs::read_to_string(out.join("gears.md")).unwrap();
    assert!(report.contains("| travel exponent a (fitted, ln x_m = c + a ln V) | 1.7955 | 0.0947 |"), "{report}");
    // The baseline: 8 km/h left out, the 7 km/h loop: travel 76.2 -> 60.6 mm (-20 %).
    assert!(report.contains("| 8 | outside | nearest | 60.6 (ref 76.2) | -20.4 % |"), "{report}");
    let speeds = std::fs::read_to_string(out.join("test_speeds.csv")).unwrap();
    assert_eq!(speeds.lines().count(), 1 + 2 * 2 * 2, "{speeds}");
}

/// clap's refusals (a bad number, an unknown flag, a missing argument or command) are one
/// `error:` line with exit code 2, like every other refusal (issue 27); `--help` and `--version`
/// still print as clap prints them, with exit code 0.
#[test]
fn clap_refusals_are_one_line() {
    let mc = study("gondola_double_stack_mc.toml");
    for (args, needles) in [
        (vec!["sensitivity", &mc, "--samples", "1e12", "--seed", "1"], vec!["--samples", "1e12"]),
        (vec!["run", &mc, "--samples", "8", "--seed", "1", "--no-such-flag"], vec!["--no-such-flag"]),
        (vec!["run", &mc, "--samples", "8", "--sed", "1"], vec!["--sed", "--seed"]),
        (vec!["run", &mc, "--samples", "8"], vec!["--seed"]),
        (vec!["simulate"], vec!["<STUDY>"]),
        (vec!["eval", &mc, "--cases", "c.csv", "--out", "o.csv", "--kernel", "fast"], vec!["--kernel", "fast"]),
        (vec!["no-such-command"], vec!["no-such-command"]),
        (vec![], vec!["simulate", "--help"]),
    ] {
        common::assert_refused(&format!("{args:?}"), &run(&args), &needles, &["Usage", "For more information"]);
    }
    for args in [vec!["--help"], vec!["--version"], vec!["run", "--help"], vec!["help", "eval"]] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(!o.stdout.is_empty() && o.stderr.is_empty(), "{args:?}: {}", stderr(&o));
    }
    assert!(String::from_utf8_lossy(&run(&["run", "--help"]).stdout).contains("Usage: railimpact run"));
}
