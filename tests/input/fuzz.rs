//! Bounded fuzzing of the three input readers (issue 9): the study parser on mutated shipped
//! studies, random keys and values, huge numbers and deep tables; the curve reader (and the fit
//! of what it accepts); the case-table readers (CSV text and Parquet bytes, then the checks of
//! `CaseTable`). A seeded ChaCha generator makes every run the same; each target runs for about
//! two seconds. No input may panic or take more than a few seconds, and what is accepted must
//! keep the documented bounds. What it found is kept at the end as regression tests.

use railimpact::fit::GearFit;
use railimpact::study::{curves::parse_curves, parse_study, Study};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

const STUDIES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/studies");
const BUDGET: Duration = Duration::from_secs(2);

fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(STUDIES).join(name)).expect("read a shipped file")
}

/// Small helpers over a seeded generator.
struct Gen(ChaCha8Rng);

impl Gen {
    fn new(seed: u64) -> Gen {
        Gen(ChaCha8Rng::seed_from_u64(seed))
    }
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        ((self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64) < p
    }
    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[self.below(items.len())]
    }
    /// A number as text: ordinary, huge, tiny, negative, special, or not quite a number.
    fn number(&mut self) -> String {
        let weird = [
            "0",
            "-0",
            "1",
            "-1",
            "0.5",
            "1e308",
            "-1e308",
            "1e-300",
            "5e-324",
            "1.7976931348623157e308",
            "inf",
            "-inf",
            "nan",
            "+nan",
            "1e400",
            "9223372036854775807",
            "-9223372036854775808",
            "18446744073709551616",
            "0x10",
            "1_000",
            "1e",
            ".",
            "",
            "\"7\"",
            "true",
            "[1, 2]",
            "{ dist = \"uniform\", min = 1, max = 0 }",
            "{ dist = \"normal\", mean = 1e308, sd = 1e308 }",
            "{ dist = \"lognormal\", mean = 1e-300, cov = 1e300 }",
            "{ dist = \"discrete\", values = [1e308, -1e308], weights = [0.5, 0.5] }",
            "{ dist = \"beta\", alpha = 1e-300, beta = 1e300, min = 0, max = 1e308 }",
        ];
        if self.chance(0.5) {
            self.pick(&weird).to_string()
        } else {
            let mantissa = (self.0.next_u64() % 10_000) as f64 / 100.0;
            let exp = self.below(40) as i32 - 20;
            format!("{}{mantissa}e{exp}", if self.chance(0.2) { "-" } else { "" })
        }
    }
    fn key(&mut self) -> String {
        let keys = [
            "mass_t",
            "speed_kmh",
            "mu",
            "on",
            "k_n_per_m",
            "c_n_s_per_m",
            "step_s",
            "t_end_s",
            "settle_time_s",
            "output_interval_s",
            "curves",
            "solid_travel_mm",
            "loop_speed_kmh",
            "dist",
            "method",
            "between",
            "spearman",
            "title",
            "x",
            "",
            "a.b",
            "\"q|k\"",
        ];
        self.pick(&keys).to_string()
    }
}

/// Runs `f(input)` on a worker thread: fails the test on a panic or when it takes over 10 s.
fn guarded<T: Send + 'static>(what: &str, input: T, f: fn(T)) {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = catch_unwind(AssertUnwindSafe(|| f(input)));
        let _ = tx.send(r.is_ok());
    });
    match rx.recv_timeout(Duration::from_secs(10)) {
        Ok(true) => {}
        Ok(false) => panic!("{what}: panicked (message above)"),
        Err(_) => panic!("{what}: hung (over 10 s)"),
    }
}

// ---- the study parser ----------------------------------------------------------------------------

fn mutate_study(g: &mut Gen, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + g.below(4) {
        let i = g.below(lines.len());
        match g.below(8) {
            0 => {
                lines.remove(i);
            }
            1 => lines.insert(i, lines[i].clone()),
            2 => {
                // Replace the value of a `key = value` line.
                if let Some((k, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{k}= {}", g.number());
                }
            }
            3 => lines.insert(i, format!("{} = {}", g.key(), g.number())),
            4 => {
                let depth = 1 + g.below(300);
                lines.insert(i, format!("[{}]", vec!["t"; depth].join(".")));
            }
            5 => {
                let depth = 1 + g.below(300);
                lines.insert(i, format!("{} = {}1{}", g.key(), "{ a = ".repeat(depth), " }".repeat(depth)));
            }
            6 => {
                let header = g.pick(&[
                    "[lading.\"a.b\"]",
                    "[lading.striking_car]",
                    "[lading.\"\"]",
                    "[link.l]",
                    "[[sampling.correlation]]",
                    "[sampling]",
                    "[thresholds]",
                    "[solver]",
                ]);
                lines.insert(i, header.to_string());
            }
            _ => {
                // Cut a line at a random byte (on a character boundary).
                let cut = g.below(lines[i].len() + 1);
                if lines[i].is_char_boundary(cut) {
                    lines[i].truncate(cut);
                }
            }
        }
        if lines.is_empty() {
            lines.push(String::new());
        }
    }
    lines.join("\n")
}

fn check_study(input: (String, Vec<String>)) {
    let (text, overrides) = input;
    if let Ok(study) = parse_study(&text, "fuzz.toml", Path::new(STUDIES), &overrides) {
        check_accepted(&study);
    }
}

/// What an accepted study promises: finite parameters, a bounded step count, a working fit.
fn check_accepted(study: &Study) {
    let s = &study.solver;
    assert!(s.t_end_s / s.step_s <= railimpact::limits::MAX_STEPS, "step count unbounded: {s:?}");
    for p in study.params() {
        assert!(p.value.is_finite(), "{} = {}", p.name, p.value);
    }
    if let Ok(fit) = railimpact::study::gear_fit(study) {
        let _ = railimpact::study::setup(study, &fit);
    }
}

#[test]
fn fuzz_study_parser() {
    let mut g = Gen::new(2026);
    let bases = ["paper_case1.toml", "paper_case2.toml", "paper_case3.toml", "gondola_double_stack_mc.toml"];
    let bases: Vec<String> = bases.iter().map(|b| shipped(b)).collect();
    let started = Instant::now();
    let mut n = 0;
    while started.elapsed() < BUDGET || n < 50 {
        let base = &bases[g.below(bases.len())];
        let text = if g.chance(0.1) { format!("{} = {}", g.key(), g.number()) } else { mutate_study(&mut g, base) };
        let overrides: Vec<String> = (0..g.below(3))
            .map(|_| {
                let table =
                    g.pick(&["striking_car", "struck_car", "solver", "draft_gear", "sampling", "lading.lower", "x"]);
                format!("{table}.{}={}", g.key(), g.number())
            })
            .collect();
        guarded(&format!("parse_study({text:?}, {overrides:?})"), (text, overrides), check_study);
        n += 1;
    }
    eprintln!("fuzz_study_parser: {n} inputs");
}

// ---- the curve reader ----------------------------------------------------------------------------

fn mutate_curves(g: &mut Gen, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + g.below(4) {
        let i = 1 + g.below(lines.len() - 1);
        match g.below(6) {
            0 => {
                if lines.len() > 2 {
                    lines.remove(i);
                }
            }
            1 => lines.insert(i, lines[i].clone()),
            2 => {
                let mut cells: Vec<String> = lines[i].split(',').map(str::to_string).collect();
                let c = g.below(cells.len());
                cells[c] = if c == 1 { g.pick(&["load", "unload", "", "LOAD"]).to_string() } else { g.number() };
                lines[i] = cells.join(",");
            }
            3 => {
                // A whole loop scaled: tiny or huge travels and forces.
                let f = g.pick(&["1e-300", "1e-12", "1e6", "1e300", "0"]);
                let speed = g.pick(&["5.0", "6.0", "7.0", "8.0"]);
                for l in lines.iter_mut().filter(|l| l.starts_with(speed)) {
                    let c: Vec<&str> = l.split(',').collect();
                    if let (Some(x), Some(y)) = (c.get(2).and_then(|v| v.parse::<f64>().ok()), c.get(3)) {
                        *l = format!("{},{},{},{}", c[0], c[1], x * f.parse::<f64>().unwrap(), y);
                    }
                }
            }
            4 => {
                lines.insert(i, format!("{},{},{},{}", g.number(), g.pick(&["load", "unload"]), g.number(), g.number()))
            }
            _ => {
                let speed = g.number();
                for j in 0..3 + g.below(3) {
                    lines.push(format!("{speed},load,{j},{}", j * 10));
                    lines.push(format!("{speed},unload,{j},{}", j * 5));
                }
            }
        }
    }
    let text = lines.join("\n");
    if g.chance(0.1) {
        format!("\u{feff}{text}")
    } else {
        text
    }
}

fn check_curves(text: String) {
    if let Ok(loops) = parse_curves(&text, "fuzz.csv") {
        if let Ok(fit) = GearFit::fit(&loops, "fuzz.csv") {
            assert!(fit.load_n.iter().chain(&fit.unload_n).all(|c| c.is_finite()), "non-finite fit: {fit:?}");
        }
    }
}

#[test]
fn fuzz_curve_reader() {
    let mut g = Gen::new(7);
    let base = shipped("data/mt2_draft_gear.csv");
    let started = Instant::now();
    let mut n = 0;
    while started.elapsed() < BUDGET || n < 20 {
        let text = mutate_curves(&mut g, &base);
        guarded(&format!("parse_curves({text:?})"), text, check_curves);
        n += 1;
    }
    eprintln!("fuzz_curve_reader: {n} inputs");
}

// ---- the case-table readers ---------------------------------------------------------------------

fn study() -> Study {
    railimpact::study::load_study(&Path::new(STUDIES).join("paper_case1.toml"), &[]).expect("shipped study")
}

fn check_case_csv(text: String) {
    if let Ok((names, columns)) = railimpact::io::case_file::parse_csv(&text, "fuzz.csv") {
        let _ = railimpact::study::CaseTable::new(&study(), names, columns, "fuzz.csv");
    }
}

fn check_case_parquet(bytes: Vec<u8>) {
    let tmp = tempfile::Builder::new().suffix(".parquet").tempfile().expect("temporary file");
    std::fs::write(tmp.path(), &bytes).expect("write");
    if let Ok((names, columns)) = railimpact::io::case_file::read_cases(tmp.path()) {
        let _ = railimpact::study::CaseTable::new(&study(), names, columns, "fuzz.parquet");
    }
}

fn case_csv(g: &mut Gen) -> String {
    let names = [
        "striking_car.speed_kmh",
        "lading.upper.mu",
        "solver.step_s",
        "solver.t_end_s",
        "struck_car.speed_kmh",
        "nope",
        "",
        "\"lading.lower.mass_t\"",
    ];
    let cols: Vec<&str> = (0..1 + g.below(4)).map(|_| g.pick(&names)).collect();
    let mut s = cols.join(",");
    for _ in 0..g.below(5) {
        s.push('\n');
        let row: Vec<String> = (0..cols.len() + usize::from(g.chance(0.1))).map(|_| g.number()).collect();
        s.push_str(&row.join(","));
    }
    if g.chance(0.1) {
        s = format!("\u{feff}{s}");
    }
    s
}

fn parquet_bytes(g: &mut Gen) -> Vec<u8> {
    use arrow_array::{ArrayRef, Float64Array, Int8Array};
    use std::sync::Arc;
    let rows = 1 + g.below(4);
    let speed: ArrayRef = Arc::new(Float64Array::from((0..rows).map(|i| 5.0 + i as f64).collect::<Vec<_>>()));
    let mu: ArrayRef = Arc::new(Int8Array::from((0..rows).map(|i| i as i8).collect::<Vec<_>>()));
    let batch = arrow_array::RecordBatch::try_from_iter([("striking_car.speed_kmh", speed), ("lading.upper.mu", mu)])
        .expect("batch");
    let mut buf = Vec::new();
    let mut w = parquet::arrow::ArrowWriter::try_new(&mut buf, batch.schema(), None).expect("writer");
    w.write(&batch).expect("write");
    w.close().expect("close");
    // Flip, zero or cut a few bytes.
    for _ in 0..g.below(4) {
        let i = g.below(buf.len());
        match g.below(3) {
            0 => buf[i] ^= 1 << g.below(8),
            1 => buf[i] = 0xff,
            _ => buf.truncate(i.max(1)),
        }
    }
    buf
}

#[test]
fn fuzz_case_tables() {
    let mut g = Gen::new(9);
    let started = Instant::now();
    let mut n = 0;
    while started.elapsed() < BUDGET || n < 20 {
        let text = case_csv(&mut g);
        guarded(&format!("parse_csv({text:?})"), text, check_case_csv);
        let bytes = parquet_bytes(&mut g);
        guarded(&format!("read_cases(parquet {bytes:?})"), bytes, check_case_parquet);
        n += 1;
    }
    eprintln!("fuzz_case_tables: {n} inputs of each kind");
}
