//! Cases per second of the adaptive method against fixed-step RK4, in one run on the same cases:
//! 1000 cases drawn from the gondola study (`studies/gondola_double_stack_mc.toml`, seed 2026),
//! two threads, lockstep kernel. Baselines: RK4 at the default h = 1e-5 s, at 2e-5 s and at
//! 5e-5 s (the largest fixed steps that keep every slip within 0.1 mm of RK4 at 1e-6 s on the
//! whole accuracy set and on the gondola study alone; README, results/bench/adaptive.md).
//!
//! Throughput is in cases: criterion's "elem/s" is cases per second. Each variant first prints
//! its lane utilisation (lane passes that advanced a case over all lane passes run).
//! Run: `cargo bench --bench adaptive`; figures go to results/bench/ by hand with commit and CPU.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use railimpact::fit::GearFit;
use railimpact::kernel::batch::BatchStats;
use railimpact::kernel::{evaluate, BatchOptions, CaseOutputs, Isa};
use railimpact::study::{load_study, CaseTable, Study};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

const CASES: usize = 1000;

fn gondola(set: &[&str]) -> (Study, GearFit, CaseTable) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/gondola_double_stack_mc.toml");
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let s = load_study(&path, &set).expect("study");
    let fit = GearFit::fit(&s.draft_gear.loops, "mt2").expect("fit");
    let design = s.design(2026, CASES).expect("design");
    let ids: Vec<u64> = (0..CASES as u64).collect();
    let t = CaseTable::new(&s, design.names.clone(), design.columns(&ids), "gondola").expect("cases");
    (s, fit, t)
}

fn eval(s: &Study, fit: &GearFit, t: &CaseTable, opts: &BatchOptions) -> Vec<CaseOutputs> {
    let speed = t.columns[t.names.iter().position(|n| n == "striking_car.speed_kmh").expect("speed")].clone();
    evaluate(t.len(), |i| t.setup(s, fit, i), |i| speed[i], opts, |_| {}).expect("no cancel flag")
}

/// Lane utilisation of one evaluation: lane passes that advanced a case over lane passes run,
/// as the kernel counts them (`BatchOptions::stats`).
fn utilisation(s: &Study, fit: &GearFit, t: &CaseTable, opts: &BatchOptions) -> (Vec<CaseOutputs>, f64) {
    let stats = Arc::new(BatchStats::default());
    let out = eval(s, fit, t, &BatchOptions { stats: Some(stats.clone()), ..opts.clone() });
    (out, stats.utilisation())
}

fn bench(c: &mut Criterion) {
    let opts = BatchOptions::with_threads(Some(2)).unwrap();
    let variants: [(&str, &[&str]); 4] = [
        ("adaptive_default_tolerance", &["solver.method=\"adaptive\""]),
        ("rk4_h_1e-5", &["solver.method=\"rk4\"", "solver.step_s=1e-5"]),
        ("rk4_h_2e-5", &["solver.method=\"rk4\"", "solver.step_s=2e-5"]),
        ("rk4_h_5e-5", &["solver.method=\"rk4\"", "solver.step_s=5e-5"]),
    ];
    let mut g = c.benchmark_group("gondola_1000_cases_2_threads");
    g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(5));
    g.throughput(Throughput::Elements(CASES as u64));
    for (name, set) in variants {
        let (s, fit, t) = gondola(set);
        let (out, used) = utilisation(&s, &fit, &t, &opts);
        let steps: u64 = out.iter().map(|o| o.steps).sum();
        let not_ok = out.iter().filter(|o| o.status.as_str() != "ok").count();
        println!(
            "{name}: {:.0} steps per case, {not_ok} not ok; lane utilisation {:.1} % (ISA {})",
            steps as f64 / CASES as f64,
            100.0 * used,
            Isa::detect().as_str()
        );
        g.bench_function(name, |b| b.iter(|| black_box(eval(&s, &fit, &t, &opts))));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
