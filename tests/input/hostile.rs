//! Hostile inputs (issue 9): special files, huge files, steps and counts that would run for ever
//! or exhaust memory, names that break tables, numbers that print as 309 digits. Every one must
//! be refused quickly with exit code 2 and one `error:` line naming the file, key or flag, without
//! a panic and without writing anything; the accepted variants (a byte-order mark, any integer
//! Parquet column) must run.

use crate::common;

use common::{assert_refused, edit, listing, study_dir};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const STUDIES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies");

fn text(name: &str) -> String {
    std::fs::read_to_string(Path::new(STUDIES).join(name)).expect("read a shipped file")
}

fn curves() -> String {
    text("data/mt2_draft_gear.csv")
}

/// A study that finishes in a few milliseconds in a debug build (cases end at t_end = 0.02 s).
fn short(study: &str) -> String {
    edit(study, "t_end_s = 2.0", "t_end_s = 0.02\nsettle_time_s = 0.001")
}

/// A study ten times faster than the shipped one (h = 1e-4 s), whose cases still come to rest.
fn coarse(study: &str) -> String {
    edit(study, "step_s = 1e-5", "step_s = 1e-4")
}

/// Runs the binary in `dir` with `args`, killing it after 20 s (a hang fails the test).
fn run_in(dir: &Path, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_railimpact"))
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start railimpact");
    let started = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if started.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("railimpact {args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().expect("output")
}

/// Runs `args` in a study folder and checks the refusal: exit 2, one line with `needles`, no new
/// file, and (when `fast`) within a second: the fastest of three tries, so that a busy machine's
/// slow process start does not count.
fn refused(case: &str, dir: &Path, args: &[&str], needles: &[&str], fast: bool) {
    let before = listing(dir);
    let mut seconds = f64::INFINITY;
    for _ in 0..if fast { 3 } else { 1 } {
        let started = Instant::now();
        let out = run_in(dir, args);
        seconds = seconds.min(started.elapsed().as_secs_f64());
        let context = assert_refused(case, &out, needles, &[]);
        assert_eq!(listing(dir), before, "files were written; {context}");
        if seconds < 1.0 {
            break;
        }
    }
    assert!(!fast || seconds < 1.0, "case `{case}` took {seconds} s");
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().expect("mkfifo").success();
    assert!(ok, "mkfifo {}", path.display());
}

/// A sparse file of 2 GiB.
fn sparse(path: &Path) {
    std::fs::File::create(path).expect("create").set_len(2 << 30).expect("set_len");
}

// ---- input files: folders, devices, FIFOs, huge files ------------------------------------------

#[test]
fn study_path_that_is_not_a_regular_file() {
    let dir = study_dir(&text("paper_case1.toml"), &curves());
    let p = dir.path();
    refused("/dev/zero", p, &["simulate", "/dev/zero"], &["/dev/zero", "not a regular file", "character device"], true);
    std::fs::create_dir(p.join("folder.toml")).unwrap();
    refused("a folder", p, &["simulate", "folder.toml"], &["folder.toml", "is a directory"], true);
    mkfifo(&p.join("fifo.toml"));
    refused("a FIFO", p, &["simulate", "fifo.toml"], &["fifo.toml", "not a regular file", "FIFO"], true);
    sparse(&p.join("huge.toml"));
    refused("2 GiB study", p, &["params", "huge.toml"], &["huge.toml", "larger than 64 MiB"], true);
}

#[test]
fn curve_path_that_is_not_a_regular_file() {
    let dir = study_dir(&text("paper_case1.toml"), &curves());
    let p = dir.path();
    std::fs::create_dir(p.join("folder.csv")).unwrap();
    mkfifo(&p.join("fifo.csv"));
    sparse(&p.join("huge.csv"));
    for (curves, needles) in [
        ("/dev/zero", vec!["draft_gear.curves", "/dev/zero", "not a regular file"]),
        ("folder.csv", vec!["draft_gear.curves", "folder.csv", "is a directory"]),
        ("fifo.csv", vec!["draft_gear.curves", "fifo.csv", "FIFO"]),
        ("huge.csv", vec!["draft_gear.curves", "huge.csv", "larger than 64 MiB"]),
    ] {
        let s = edit(&text("paper_case1.toml"), "data/mt2_draft_gear.csv", curves);
        std::fs::write(p.join("study.toml"), s).unwrap();
        refused(curves, p, &["simulate", "study.toml"], &needles, true);
    }
}

#[test]
fn case_table_that_is_not_a_regular_file() {
    let dir = study_dir(&text("paper_case1.toml"), &curves());
    let p = dir.path();
    std::fs::create_dir(p.join("cases")).unwrap();
    sparse(&p.join("huge.csv"));
    sparse(&p.join("huge.parquet"));
    mkfifo(&p.join("fifo.csv"));
    for (cases, needles) in [
        ("/dev/zero", vec!["/dev/zero", "not a regular file"]),
        ("cases", vec!["cases", "is a directory"]),
        ("fifo.csv", vec!["fifo.csv", "FIFO"]),
        ("huge.csv", vec!["huge.csv", "larger than 1024 MiB"]),
        ("huge.parquet", vec!["huge.parquet", "larger than 1024 MiB"]),
    ] {
        refused(cases, p, &["eval", "study.toml", "--cases", cases, "--out", "out.csv"], &needles, true);
    }
}

// ---- curve files -------------------------------------------------------------------------------

#[test]
fn unloading_branch_above_loading_branch() {
    // Load 0 / 1.0 / 1.5 kN at 0 / 0.1 / 2.909 mm: the unloading branch's 1.86 kN at 2.909 mm lies above.
    let c = edit(&curves(), "5.0,load,0.1,80.0", "5.0,load,0.1,1.0");
    let c = edit(&c, "5.0,load,2.909,82.17", "5.0,load,2.909,1.5");
    let dir = study_dir(&text("paper_case1.toml"), &c);
    refused(
        "unload above load",
        dir.path(),
        &["simulate", "study.toml"],
        &["mt2_draft_gear.csv", "loop at 5", "unloading branch lies above", "2.909 mm", "1.86 kN > 1.5 kN"],
        false,
    );
}

#[test]
fn curve_values_too_large_for_the_fit() {
    let c = edit(&curves(), "5.0,load,32.0,1250.0", "5.0,load,32.0,1e300");
    let dir = study_dir(&text("paper_case1.toml"), &c);
    refused("force 1e300 kN", dir.path(), &["simulate", "study.toml"], &["force_kn", "1e300", "<= 1e7"], false);
}

#[test]
fn byte_order_mark_is_accepted() {
    let dir = study_dir(&short(&text("paper_case1.toml")), &format!("\u{feff}{}", curves()));
    let p = dir.path();
    let out = run_in(p, &["simulate", "study.toml"]);
    assert_eq!(out.status.code(), Some(0), "curves with a BOM: {}", String::from_utf8_lossy(&out.stderr));
    std::fs::write(p.join("cases.csv"), "\u{feff}striking_car.speed_kmh\n5\n6\n").unwrap();
    let out = run_in(p, &["eval", "study.toml", "--cases", "cases.csv", "--out", "out.csv", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "cases with a BOM: {}", String::from_utf8_lossy(&out.stderr));
    let study_with_bom = format!("\u{feff}{}", short(&text("paper_case1.toml")));
    std::fs::write(p.join("study.toml"), study_with_bom).unwrap();
    let out = run_in(p, &["simulate", "study.toml"]);
    assert_eq!(out.status.code(), Some(0), "study with a BOM: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn every_integer_parquet_column_type_is_a_number() {
    use arrow_array::*;
    use arrow_schema::{Field, Schema};
    use std::sync::Arc;
    let columns: Vec<(&str, ArrayRef)> = vec![
        ("striking_car.speed_kmh", Arc::new(Int8Array::from(vec![5i8, 7]))),
        ("striking_car.mass_t", Arc::new(Int16Array::from(vec![90i16, 92]))),
        ("struck_car.mass_t", Arc::new(UInt8Array::from(vec![22u8, 23]))),
        ("lading.lower.mass_t", Arc::new(UInt16Array::from(vec![30u16, 29]))),
        ("lading.upper.mass_t", Arc::new(Int32Array::from(vec![30i32, 28]))),
        ("lading.lower.k_n_per_m", Arc::new(Int64Array::from(vec![0i64, 1000]))),
        ("lading.upper.k_n_per_m", Arc::new(UInt32Array::from(vec![0u32, 1000]))),
        ("lading.upper.c_n_s_per_m", Arc::new(UInt64Array::from(vec![0u64, 10]))),
        ("lading.lower.mu", Arc::new(Float32Array::from(vec![0.4f32, 0.35]))),
        ("lading.upper.mu", Arc::new(Float64Array::from(vec![0.3, 0.25]))),
    ];
    let fields: Vec<Field> = columns.iter().map(|(n, a)| Field::new(*n, a.data_type().clone(), false)).collect();
    let schema = Arc::new(Schema::new(fields));
    let batch =
        arrow_array::RecordBatch::try_new(schema.clone(), columns.into_iter().map(|c| c.1).collect()).expect("batch");
    let dir = study_dir(&short(&text("paper_case1.toml")), &curves());
    let p = dir.path();
    let file = std::fs::File::create(p.join("cases.parquet")).unwrap();
    let mut w = parquet::arrow::ArrowWriter::try_new(file, schema, None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let out = run_in(p, &["eval", "study.toml", "--cases", "cases.parquet", "--out", "out.csv", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let written = std::fs::read_to_string(p.join("out.csv")).unwrap();
    assert!(written.lines().nth(1).unwrap().starts_with("5,90,22,30,30,0,0,0,0.4"), "{written}");
}

// ---- steps, counts, threads ----------------------------------------------------------------------

#[test]
fn step_count_above_a_billion_is_refused() {
    let s = edit(&text("paper_case1.toml"), "step_s = 1e-5", "step_s = 1e-300");
    let dir = study_dir(&s, &curves());
    let p = dir.path();
    refused("step_s = 1e-300", p, &["simulate", "study.toml"], &["solver.step_s", "1e-300", "steps", "1e9"], true);
    std::fs::write(p.join("study.toml"), text("paper_case1.toml")).unwrap();
    refused(
        "--set solver.step_s=1e-300",
        p,
        &["simulate", "study.toml", "--set", "solver.step_s=1e-300"],
        &["--set", "solver.step_s", "1e-300", "steps"],
        true,
    );
    refused(
        "--set solver.t_end_s=1e300",
        p,
        &["simulate", "study.toml", "--set", "solver.t_end_s=1e300"],
        &["--set", "solver.t_end_s", "steps", "1e300"],
        true,
    );
    std::fs::write(p.join("cases.csv"), "solver.step_s\n1e-5\n1e-300\n").unwrap();
    refused(
        "eval column solver.step_s",
        p,
        &["eval", "study.toml", "--cases", "cases.csv", "--out", "out.csv"],
        &["cases.csv", "row 2", "solver.step_s", "1e-300", "steps"],
        true,
    );
    // A random step of a Monte Carlo run goes through the same case-table check.
    let mc = edit(
        &text("gondola_double_stack_mc.toml"),
        "step_s = 1e-5",
        "step_s = { dist = \"uniform\", min = 1e-300, max = 1e-299 }",
    );
    std::fs::write(p.join("mc.toml"), mc).unwrap();
    refused(
        "random step_s",
        p,
        &["run", "mc.toml", "--samples", "4", "--seed", "1", "--out", "mc_out"],
        &["solver.step_s", "steps"],
        true,
    );
}

#[test]
fn convergence_arguments_are_checked() {
    let dir = study_dir(&text("paper_case1.toml"), &curves());
    let p = dir.path();
    for v in ["0", "1e-300", "-1", "nan", "inf", "5", "0.002"] {
        let flag = format!("--reference-step-s={v}");
        refused(&flag, p, &["convergence", "study.toml", &flag], &["--reference-step-s"], true);
    }
    for v in ["0", "nan", "-1", "inf"] {
        let flag = format!("--tolerance-mm={v}");
        refused(&flag, p, &["convergence", "study.toml", &flag], &["--tolerance-mm"], true);
    }
}

#[test]
fn bootstrap_count_is_bounded() {
    let dir = study_dir(&text("gondola_double_stack_mc.toml"), &curves());
    let p = dir.path();
    for v in ["0", "1", "99", "100001", "100000000"] {
        let args = ["sensitivity", "study.toml", "--samples", "8", "--seed", "1", "--bootstrap", v, "--out", "s"];
        refused(&format!("--bootstrap {v}"), p, &args, &["--bootstrap", v, "between 100 and 100000"], true);
    }
}

#[test]
fn thread_count_is_bounded() {
    let dir = study_dir(&text("gondola_double_stack_mc.toml"), &curves());
    let p = dir.path();
    let args = ["run", "study.toml", "--samples", "8", "--seed", "1", "--threads", "100000", "--out", "o"];
    refused("run --threads 100000", p, &args, &["--threads 100000", "<= 1024"], true);
    let args = ["sensitivity", "study.toml", "--samples", "8", "--seed", "1", "--threads", "100000", "--out", "o"];
    refused("sensitivity --threads 100000", p, &args, &["--threads 100000"], true);
    std::fs::write(p.join("cases.csv"), "striking_car.speed_kmh\n5\n").unwrap();
    let args = ["eval", "study.toml", "--cases", "cases.csv", "--out", "o.csv", "--threads", "100000"];
    refused("eval --threads 100000", p, &args, &["--threads 100000"], true);
}

// ---- names and numbers in messages and reports ---------------------------------------------------

#[test]
fn huge_numbers_print_compactly() {
    let dir = study_dir(&text("paper_case1.toml"), &curves());
    let p = dir.path();
    let args = ["simulate", "study.toml", "--set", "striking_car.mass_t=-1e308"];
    let before = listing(p);
    let out = run_in(p, &args);
    let context = assert_refused("mass -1e308", &out, &["striking_car.mass_t", "= -1e308:"], &["00000000"]);
    assert_eq!(listing(p), before, "{context}");
    std::fs::write(p.join("cases.csv"), "striking_car.mass_t\n-1e300\n").unwrap();
    let args = ["eval", "study.toml", "--cases", "cases.csv", "--out", "o.csv"];
    let out = run_in(p, &args);
    assert_refused("eval mass -1e300", &out, &["striking_car.mass_t", "-1e300"], &["00000000"]);
}

#[test]
fn lading_names_are_checked() {
    for (name, needle) in [
        ("\"a.b\"", "must not contain `.`"),
        ("\"\"", "must not be empty"),
        ("striking_car", "reserved"),
        ("struck_car", "reserved"),
        ("\"x|y\"", "letters, digits"),
    ] {
        let s = edit(&text("paper_case1.toml"), "[lading.upper]", &format!("[lading.{name}]"));
        let dir = study_dir(&s, &curves());
        refused(name, dir.path(), &["simulate", "study.toml"], &["lading.", needle], true);
    }
}

#[test]
fn set_sampling_blames_set() {
    let dir = study_dir(&text("gondola_double_stack_mc.toml"), &curves());
    let p = dir.path();
    let base = ["run", "study.toml", "--samples", "4", "--seed", "1", "--out", "o"];
    for (set, needle) in [
        ("sampling.method=\"sobol\"", "sampling.method"),
        ("sampling.colour=1", "sampling.colour"),
        ("thresholds.slip_lading_1_m=\"high\"", "thresholds.slip_lading_1_m"),
    ] {
        let mut args = base.to_vec();
        args.extend(["--set", set]);
        refused(set, p, &args, &["study.toml (--set)", needle], true);
    }
    // The same mistakes in the file name the file alone.
    let s = edit(&text("gondola_double_stack_mc.toml"), "method = \"random\"", "method = \"sobol\"");
    std::fs::write(p.join("study.toml"), s).unwrap();
    let out = run_in(p, &base);
    assert_refused("method in the file", &out, &["study.toml", "sampling.method"], &["--set"]);
}

#[test]
fn titles_cannot_break_the_markdown_reports() {
    let title = "title = \"a | b\\n# not a heading\"";
    let s = edit(&coarse(&text("gondola_double_stack_mc.toml")), "title = ", &format!("{title}\nx_title = "));
    let s = s.replace("x_title = ", "# ");
    let dir = study_dir(&s, &curves());
    let p = dir.path();
    let out = run_in(p, &["run", "study.toml", "--samples", "4", "--seed", "1", "--out", "mc", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(p.join("mc/summary.md")).unwrap();
    assert!(md.starts_with("# Monte Carlo run: a \\| b # not a heading\n"), "{md}");
    assert!(!md.lines().any(|l| l.starts_with("# not a heading")), "{md}");
    let args =
        ["sensitivity", "study.toml", "--samples", "30", "--seed", "1", "--bootstrap", "100", "--out", "s", "--quiet"];
    let out = run_in(p, &args);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(p.join("s/report.md")).unwrap();
    assert!(md.starts_with("# Sensitivity report: a \\| b # not a heading\n"), "{md}");
}

#[test]
fn a_case_row_with_too_many_or_too_few_fields_is_refused_naming_it() {
    use railimpact::io::case_file::parse_csv;
    let err = |text: &str| parse_csv(text, "cases.csv").err().map(|e| e.to_string()).unwrap_or_default();
    let ok = parse_csv("a, b\n1, 2\n\n3,4\n", "cases.csv").expect("a valid table");
    assert_eq!(ok, (vec!["a".to_string(), "b".to_string()], vec![vec![1.0, 3.0], vec![2.0, 4.0]]));
    let long = err("a,b\n1,2\n3,4,5,6\n");
    assert!(long.contains("cases.csv") && long.contains("row 2: 4 fields, the header has 2"), "{long}");
    let short = err("a,b\n1,2\n3\n");
    assert!(short.contains("cases.csv") && short.contains("row 2") && short.contains("missing value"), "{short}");
    let bad = err("a,b\n1,x\n");
    assert!(bad.contains("row 1") && bad.contains("not a number") && bad.contains('x'), "{bad}");
}

// ---- curve files: loops that create energy (issue 27) ---------------------------------------------

/// One loop whose loading branch ends at 10 mm (100 kN) and whose unloading branch runs on to
/// 60 mm (3000 kN): no two rows cross where both branches are tabulated, but beyond 10 mm the
/// unloading branch lies far above the loading branch's continuation (at 20 km/h the gear gave
/// back 7.7e5 J more than it took, with exit code 0).
const ENERGY_FROM_BEYOND_THE_ROWS: &str = "impact_speed_kmh,branch,travel_mm,force_kn
5,load,0,0
5,load,0.1,80
5,load,5,90
5,load,10,100
5,unload,0,0
5,unload,10,50
5,unload,30,500
5,unload,60,3000
";

/// One loop whose branches both end at 30 mm, the unloading one steeper there (14 kN/mm against
/// 2 kN/mm): a sound loop up to its last rows, but its continuations cross at about 31 mm.
const CROSSING_PAST_THE_LAST_ROWS: &str = "impact_speed_kmh,branch,travel_mm,force_kn
5,load,0,0
5,load,0.1,80
5,load,10,100
5,load,20,120
5,load,30,140
5,unload,0,0
5,unload,10,20
5,unload,20,40
5,unload,25,60
5,unload,30,130
";

#[test]
fn a_gear_loop_creating_energy_beyond_its_rows_is_refused() {
    let dir = study_dir(&text("paper_case1.toml"), ENERGY_FROM_BEYOND_THE_ROWS);
    let p = dir.path();
    let needles = [
        "data/mt2_draft_gear.csv",
        "lines 5 (load, its last row), 7-8 (unload)",
        "loop at 5 km/h, beyond the loading branch's last row (10 mm)",
        "creates energy",
        "unloading branch lies above the loading branch",
        "the largest tabulated one, 60 mm",
    ];
    refused(
        "energy beyond the rows",
        p,
        &["simulate", "study.toml", "--set", "striking_car.speed_kmh=20"],
        &needles,
        true,
    );
    std::fs::write(p.join("cases.csv"), "striking_car.speed_kmh\n20\n").unwrap();
    let args = ["eval", "study.toml", "--cases", "cases.csv", "--out", "out.csv"];
    refused("eval, energy beyond the rows", p, &args, &needles, true);
}

#[test]
fn a_gear_loop_crossing_past_its_last_rows_is_refused_up_to_the_solid_travel() {
    // Solid at its last rows (30 mm), the loop is sound and runs.
    let dir = study_dir(&short(&text("paper_case1.toml")), CROSSING_PAST_THE_LAST_ROWS);
    let p = dir.path();
    let out = run_in(p, &["simulate", "study.toml", "--set", "draft_gear.solid_travel_mm=30"]);
    assert_eq!(out.status.code(), Some(0), "solid at 30 mm: {}", String::from_utf8_lossy(&out.stderr));
    // Left to its default (the largest tabulated travel, 30 mm), too.
    let s = edit(&short(&text("paper_case1.toml")), "solid_travel_mm = 83.0", "");
    std::fs::write(p.join("default.toml"), s).unwrap();
    let out = run_in(p, &["simulate", "default.toml"]);
    assert_eq!(out.status.code(), Some(0), "default solid travel: {}", String::from_utf8_lossy(&out.stderr));
    // Solid at the study's 83 mm, its branches' continuations cross before the gear is solid.
    let needles = [
        "data/mt2_draft_gear.csv",
        "lines 6 (load, its last row), 11 (unload, its last row)",
        "loop at 5 km/h",
        "creates energy",
        "draft_gear.solid_travel_mm = 83 mm",
    ];
    refused("crossing before 83 mm", p, &["simulate", "study.toml"], &needles, true);
    // A case table's solid travels: the first case whose gear would create energy is named.
    std::fs::write(p.join("cases.csv"), "draft_gear.solid_travel_mm\n30\n29\n50\n40\n").unwrap();
    let args =
        ["eval", "study.toml", "--set", "draft_gear.solid_travel_mm=30", "--cases", "cases.csv", "--out", "o.csv"];
    let needles =
        ["cases.csv: row 3, column `draft_gear.solid_travel_mm` = 50", "data/mt2_draft_gear.csv", "creates energy"];
    refused("case table, solid at 50 mm", p, &args, &needles, true);
}

// ---- case tables at and beyond their limits (issue 27) ---------------------------------------------

/// A header of more columns than the limit (10^4) is refused before any row is read: one line
/// naming the file and the count, quickly (one row of 10^8 cells, inside the byte and cell limits,
/// aborted the process: its names and columns took 136 bytes a cell).
#[test]
fn a_case_table_wider_than_the_column_limit_is_refused_up_front() {
    let limit = railimpact::limits::CASE_TABLE_MAX_COLUMNS as usize;
    let dir = study_dir(&short(&text("paper_case1.toml")), &curves());
    let p = dir.path();
    let mut names = vec!["striking_car.speed_kmh".to_string()];
    names.extend((1..=limit).map(|i| format!("c{i}")));
    let row = vec!["5"; names.len()].join(",");
    std::fs::write(p.join("wide.csv"), format!("{}\n{row}\n", names.join(","))).unwrap();
    let args = ["eval", "study.toml", "--cases", "wide.csv", "--out", "out.csv"];
    let needles = ["wide.csv", &format!("{} columns", limit + 1), &format!("limit of {limit}")];
    refused("CSV of 10001 columns", p, &args, &needles, true);
    // The same in Parquet.
    use arrow_array::{ArrayRef, Float64Array, RecordBatch};
    use arrow_schema::{DataType, Field, Schema};
    use std::sync::Arc;
    let fields: Vec<Field> = names.iter().map(|n| Field::new(n, DataType::Float64, false)).collect();
    let schema = Arc::new(Schema::new(fields));
    let column: ArrayRef = Arc::new(Float64Array::from(vec![5.0]));
    let batch = RecordBatch::try_new(schema.clone(), vec![column; names.len()]).unwrap();
    let mut w =
        parquet::arrow::ArrowWriter::try_new(std::fs::File::create(p.join("wide.parquet")).unwrap(), schema, None)
            .unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let args = ["eval", "study.toml", "--cases", "wide.parquet", "--out", "out.csv"];
    refused("Parquet of 10001 columns", p, &args, &["wide.parquet", &format!("{} columns", limit + 1)], true);
    // At the limit a header is read (and its unknown names refused as such).
    let at_limit = format!("{}\n{}\n", names[..limit].join(","), vec!["5"; limit].join(","));
    std::fs::write(p.join("at_limit.csv"), at_limit).unwrap();
    let args = ["eval", "study.toml", "--cases", "at_limit.csv", "--out", "out.csv"];
    refused("CSV of 10000 columns", p, &args, &["at_limit.csv", "unknown column `c1`"], true);
}

/// More rows than the limit (10^6: `eval` holds about 2 kB of outputs a case) are refused before
/// any is read, not evaluated for hours into memory that may not be there.
#[test]
fn a_case_table_longer_than_the_row_limit_is_refused_up_front() {
    let limit = railimpact::limits::CASE_TABLE_MAX_ROWS as usize;
    let dir = study_dir(&short(&text("paper_case1.toml")), &curves());
    let p = dir.path();
    let mut csv = String::from("striking_car.speed_kmh\n");
    csv.push_str(&"5\n".repeat(limit + 1));
    std::fs::write(p.join("long.csv"), csv).unwrap();
    let args = ["eval", "study.toml", "--cases", "long.csv", "--out", "out.csv"];
    refused("CSV of 1000001 rows", p, &args, &["long.csv", &format!("{} rows", limit + 1), "limit of 1000000"], true);
}
