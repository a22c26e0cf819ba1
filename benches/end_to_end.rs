//! What a user sees: `railimpact eval` and `railimpact run` as processes (start, reading the
//! study and the case table, set-up, kernel, statistics, writing the Parquet tables), on the
//! gondola study (`studies/gondola_double_stack_mc.toml`, all four inputs random) and on a
//! securement study (`studies/securement_direct.toml`: a line of latching cars, 15 s of
//! simulated time), at 1e3, 1e4 and 1e5 cases, 1 and 2 threads. Criterion's "elem/s" is cases
//! per second, end to end.
//!
//! Beside each end-to-end figure, printed before it, the same cases in process and the split
//! of the workers' time: building the cases' setups, the kernel (packing and unpacking
//! included), and making and encoding the output table; the lanes' utilisation (lane passes
//! that advanced a case over all run); the ISA the kernel ran with. First, once, the same split
//! for 1e4 gondola cases on RK4 (the study's 1e-5 s step), for RK4's lane utilisation.
//!
//! The eval cases are the study's own design (seed 2026) written to a CSV once. The securement
//! study at 1e5 cases (about a minute per sample) runs only with `RAILIMPACT_BENCH_FULL=1`.
//! `RAILIMPACT_BASELINE_BIN=/path/to/railimpact` adds that binary's `eval` of the gondola cases
//! at 1e5, 1 and 2 threads, as the baseline of the same run (build it from the commit to compare).
//! Run: `cargo bench --bench end_to_end`; figures go to results/bench/end_to_end.md by hand with
//! the commit and CPU.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use railimpact::analysis::evaluate_table;
use railimpact::fit::GearFit;
use railimpact::io::table::to_parquet;
use railimpact::kernel::batch::BatchStats;
use railimpact::kernel::{BatchOptions, Isa};
use railimpact::study::{load_study, CaseTable, Study};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

const GONDOLA: &str = "studies/gondola_double_stack_mc.toml";
const SECUREMENT: &str = "studies/securement_direct.toml";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The study, its fit and its first `n` design cases (seed 2026).
fn cases(study: &str, n: usize) -> (Study, GearFit, CaseTable) {
    let s = load_study(&root().join(study), &[]).expect("study");
    let fit = GearFit::fit(&s.draft_gear.loops, "curves").expect("fit");
    let design = s.design(2026, n).expect("design");
    let ids: Vec<u64> = (0..n as u64).collect();
    let t = CaseTable::new(&s, design.names.clone(), design.columns(&ids), "design").expect("cases");
    (s, fit, t)
}

/// `t` as a CSV file (every value printed exactly).
fn write_csv(t: &CaseTable, path: &Path) {
    let mut text = t.names.join(",");
    text.push('\n');
    for i in 0..t.len() {
        let row: Vec<String> = t.columns.iter().map(|c| format!("{:?}", c[i])).collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    std::fs::write(path, text).expect("write the case table");
}

/// The in-process split of one evaluation, printed: setup and kernel (µs per case of the workers'
/// summed time), the output table and its Parquet encoding (wall time), utilisation and ISA.
fn split(label: &str, s: &Study, fit: &GearFit, t: &CaseTable, threads: usize) {
    let stats = Arc::new(BatchStats::default());
    let opts = BatchOptions { stats: Some(stats.clone()), ..BatchOptions::with_threads(Some(threads)).unwrap() };
    let began = Instant::now();
    let ev = evaluate_table(s, fit, t, &opts, &|_| {}).expect("no cancel flag");
    let evaluated = Instant::now();
    // In the batch's pool, as `eval` makes and encodes them.
    let table = opts.install(|| ev.table(vec![], t));
    let tabled = Instant::now();
    let bytes = opts.install(|| to_parquet(&table)).expect("encode").len();
    let (table_s, encode_s) = ((tabled - evaluated).as_secs_f64(), tabled.elapsed().as_secs_f64());
    let (setup_s, kernel_s) = stats.setup_and_kernel_s();
    let per = |x: f64| 1e6 * x / t.len() as f64;
    println!(
        "{label}: in process {:.1} us/case wall; setup {:.2}, kernel {:.1} us/case (workers' time); \
         output table {:.2}, Parquet encoding {:.2} us/case ({bytes} bytes); utilisation {:.1} %; {} not ok; ISA {}",
        per((evaluated - began).as_secs_f64()),
        per(setup_s),
        per(kernel_s),
        per(table_s),
        per(encode_s),
        100.0 * stats.utilisation(),
        ev.not_ok(),
        Isa::detect().as_str(),
    );
}

/// Runs `bin` with `args` to success.
fn run(bin: &Path, args: &[String]) {
    let out = Command::new(bin).args(args).output().expect("start railimpact");
    assert!(out.status.success(), "{bin:?} {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

fn bench(c: &mut Criterion) {
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_railimpact"));
    let baseline = std::env::var_os("RAILIMPACT_BASELINE_BIN").map(PathBuf::from);
    let full = std::env::var_os("RAILIMPACT_BENCH_FULL").is_some();
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = |name: &str| dir.path().join(name).display().to_string();
    // RK4's lane utilisation with every input random, at a size where the queues are long
    // (in process only: about 5 ms of worker time per case at the study's 1e-5 s step).
    let (mut s, fit, t) = cases(GONDOLA, 10_000);
    s.solver.method = railimpact::kernel::Method::Rk4;
    split("gondola 10000 cases, RK4, 2 threads", &s, &fit, &t, 2);
    for (study, label) in [(GONDOLA, "gondola"), (SECUREMENT, "securement")] {
        for n in [1_000, 10_000, 100_000] {
            if study == SECUREMENT && n == 100_000 && !full {
                continue;
            }
            let (s, fit, t) = cases(study, n);
            let path = root().join(study).display().to_string();
            let csv = dir.path().join(format!("{label}_{n}.csv"));
            write_csv(&t, &csv);
            let mut g = c.benchmark_group(format!("{label}_{n}_cases"));
            g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
            g.throughput(Throughput::Elements(n as u64));
            for threads in [1, 2] {
                split(&format!("{label} {n} cases, {threads} threads"), &s, &fit, &t, threads);
                let th = threads.to_string();
                let eval = |bin: &Path| {
                    let args = ["eval", &path, "--cases", &csv.display().to_string(), "--out", &out("eval.parquet")];
                    let mut args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
                    args.extend(["--threads".into(), th.clone(), "--quiet".into()]);
                    run(bin, &args);
                };
                g.bench_function(format!("eval_{threads}_threads"), |b| b.iter(|| eval(&bin)));
                if let (Some(base), true) = (&baseline, study == GONDOLA && n == 100_000) {
                    g.bench_function(format!("baseline_eval_{threads}_threads"), |b| b.iter(|| eval(base)));
                }
                let args: Vec<String> = ["run", &path, "--samples", &n.to_string(), "--seed", "2026", "--threads", &th]
                    .iter()
                    .map(|a| a.to_string())
                    .chain(["--out".into(), out("run"), "--quiet".into()])
                    .collect();
                // A fresh folder each time: `run` resumes from a folder's checkpoint.
                let fresh = || {
                    let _ = std::fs::remove_dir_all(dir.path().join("run"));
                };
                g.bench_function(format!("run_{threads}_threads"), |b| {
                    b.iter_batched(fresh, |_| run(&bin, &args), BatchSize::PerIteration)
                });
            }
            g.finish();
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
