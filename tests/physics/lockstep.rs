//! The lockstep path against the scalar path: bit-for-bit on random cases (partial groups
//! and lanes refilled from a queue included), invariance to thread count, chunk size and case
//! order, and an unstable lane that does not disturb the other lanes of its group.

use railimpact::fit::GearFit;
use railimpact::kernel::batch::run_group;
use railimpact::kernel::{evaluate, simulate, BatchOptions, CaseOutputs, Isa, Kernel, Method, Setup};
use railimpact::model::system::Topology;
use railimpact::study::{load_study, setup, topology, CaseTable, Study};
use std::path::Path;

fn study() -> (Study, GearFit) {
    let s = load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_case1.toml"), &[]).expect("study");
    let fit = GearFit::fit(&s.draft_gear.loops, "mt2").expect("fit");
    (s, fit)
}

/// A small deterministic generator (SplitMix64), so the test needs no RNG crate.
fn uniform(state: &mut u64, lo: f64, hi: f64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
}

fn random_cases(study: &Study, n: usize, seed: u64) -> CaseTable {
    let mut s = seed;
    let names =
        ["striking_car.speed_kmh", "lading.lower.mu", "lading.upper.mu", "lading.upper.mass_t", "struck_car.mass_t"];
    let ranges = [(3.5, 9.5), (0.25, 0.5), (0.2, 0.45), (15.0, 35.0), (20.0, 25.0)];
    let columns = ranges.iter().map(|&(lo, hi)| (0..n).map(|_| uniform(&mut s, lo, hi)).collect()).collect();
    CaseTable::new(study, names.iter().map(|n| n.to_string()).collect(), columns, "random").expect("valid")
}

fn run(study: &Study, fit: &GearFit, t: &CaseTable, opts: &BatchOptions) -> Vec<CaseOutputs> {
    evaluate(t.len(), |i| t.setup(study, fit, i), |i| t.columns[0][i], opts, |_| {}).expect("no cancel flag")
}

fn assert_bit_identical(topo: &Topology, a: &[CaseOutputs], b: &[CaseOutputs], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let (cx, cy) = (x.numeric_columns(topo), y.numeric_columns(topo));
        for ((name, u), (_, v)) in cx.iter().zip(&cy) {
            assert_eq!(u.to_bits(), v.to_bits(), "{what}: case {i} column {name}: {u} vs {v}");
        }
        assert_eq!(x.status, y.status, "{what}: case {i} status");
    }
}

#[test]
fn lockstep_matches_scalar_bit_for_bit_with_a_partial_group() {
    let (s, fit) = study();
    let t = random_cases(&s, 21, 7); // a full group of 16 and a partial one of 5
    let scalar = run(&s, &fit, &t, &BatchOptions { kernel: Kernel::Scalar, ..Default::default() });
    let lanes = run(&s, &fit, &t, &BatchOptions { kernel: Kernel::Lanes, ..Default::default() });
    assert_bit_identical(&topology(&s), &scalar, &lanes, "scalar vs lanes");
    assert!(scalar.iter().all(|o| o.status.as_str() == "ok"));
    // Every ISA this machine has gives the same bits too.
    let setups: Vec<Setup> = (0..5).map(|i| t.setup(&s, &fit, i)).collect();
    let reference: Vec<CaseOutputs> = setups.iter().map(simulate).collect();
    for isa in [Isa::Portable, Isa::Avx2, Isa::Avx512] {
        assert_bit_identical(&topology(&s), &reference, &run_group(&setups, isa), isa.as_str());
    }
}

#[test]
fn outputs_do_not_depend_on_threads_chunking_or_grouping() {
    let (s, fit) = study();
    let t = random_cases(&s, 37, 11);
    let base = run(&s, &fit, &t, &BatchOptions::with_threads(Some(1)).unwrap());
    for opts in [
        BatchOptions::with_threads(Some(2)).unwrap(),
        BatchOptions { chunk_cases: 8, ..BatchOptions::with_threads(Some(2)).unwrap() },
        BatchOptions { chunk_cases: 13, sort_by_key: false, ..BatchOptions::with_threads(Some(1)).unwrap() },
        BatchOptions { chunk_cases: 1, ..BatchOptions::with_threads(Some(3)).unwrap() },
    ] {
        let other = run(&s, &fit, &t, &opts);
        assert_bit_identical(&topology(&s), &base, &other, &format!("{opts:?}"));
    }
}

/// Queues longer than the lanes: each lane takes the next case when its case ends, so a case
/// runs in whichever lane frees first, started at any pass. With random inputs (cases of very
/// different lengths), unsorted and sorted, on one and two threads, for both methods, every
/// case gives the scalar path's bits.
#[test]
fn refilled_lanes_give_the_scalar_bits() {
    let (s, fit) = study();
    let t = random_cases(&s, 37, 5);
    for method in [Method::Rk4, Method::Adaptive] {
        let mut s = s.clone();
        s.solver.method = method;
        let scalar = run(&s, &fit, &t, &BatchOptions { kernel: Kernel::Scalar, ..Default::default() });
        for (chunk_cases, threads, sort_by_key) in [(37, 1, false), (37, 1, true), (20, 2, false), (0, 2, true)] {
            let opts = BatchOptions { chunk_cases, sort_by_key, ..BatchOptions::with_threads(Some(threads)).unwrap() };
            let lanes = run(&s, &fit, &t, &opts);
            assert_bit_identical(&topology(&s), &scalar, &lanes, &format!("{method:?}, {opts:?}"));
        }
    }
}

#[test]
fn an_unstable_lane_is_flagged_and_leaves_its_neighbours_alone() {
    let (s, fit) = study();
    let t = random_cases(&s, 8, 3);
    let mut setups: Vec<Setup> = (0..8).map(|i| t.setup(&s, &fit, i)).collect();
    let good: Vec<CaseOutputs> = setups.iter().map(simulate).collect();
    // Lane 3 gets a step far too large for its friction band: RK4 on the stiff stick regime
    // diverges.
    let mut bad_study = t.study(&s, 3);
    bad_study.solver.step_s = 2e-3;
    setups[3] = setup(&bad_study, &fit);
    let out = run_group(&setups, Isa::detect());
    assert_eq!(out[3].status.as_str(), "unstable", "lane 3: {:?}", out[3]);
    let others: Vec<CaseOutputs> = out.iter().enumerate().filter(|(i, _)| *i != 3).map(|(_, o)| o.clone()).collect();
    let expected: Vec<CaseOutputs> = good.iter().enumerate().filter(|(i, _)| *i != 3).map(|(_, o)| o.clone()).collect();
    assert_bit_identical(&topology(&s), &expected, &others, "neighbours of an unstable lane");
    assert_eq!(simulate(&setups[3]).status.as_str(), "unstable", "the scalar path agrees");
}

/// A batch whose cancel flag is set while it runs (here by the first chunk's progress report)
/// starts no further chunk and returns `Cancelled`, never a partial set of outputs; a flag
/// never set changes no bit.
#[test]
fn a_cancelled_batch_stops_starting_chunks_and_returns_no_outputs() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::Arc;
    let (s, fit) = study();
    let t = random_cases(&s, 64, 11);
    let one_thread = BatchOptions::with_threads(Some(1)).expect("pool");
    let plain = run(&s, &fit, &t, &BatchOptions { chunk_cases: 16, ..one_thread.clone() });
    let flag = Arc::new(AtomicBool::new(false));
    let opts = BatchOptions { chunk_cases: 16, cancel: Some(flag.clone()), ..one_thread };
    let unset = run(&s, &fit, &t, &opts);
    assert_bit_identical(&topology(&s), &plain, &unset, "with an unset cancel flag");
    let ran = AtomicUsize::new(0);
    let cancelled = evaluate(
        t.len(),
        |i| t.setup(&s, &fit, i),
        |i| t.columns[0][i],
        &opts,
        |k| {
            ran.fetch_add(k, Ordering::Relaxed);
            flag.store(true, Ordering::Relaxed);
        },
    );
    assert_eq!(cancelled.err(), Some(railimpact::kernel::Cancelled));
    assert_eq!(ran.load(Ordering::Relaxed), 16, "one chunk of 16 ran, then none started");
}

/// Within a chunk, a queue whose cancel flag is set (here while its cases are built, before it
/// runs) loads no case past those in its lanes and the batch returns `Cancelled`: a Ctrl-C
/// waits for at most the cases in the lanes, not for a chunk of slow cases. The scalar path
/// starts no further case either.
#[test]
fn a_cancelled_queue_takes_no_further_case() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::sync::Arc;
    let (s, fit) = study();
    let t = random_cases(&s, 64, 12);
    for kernel in [Kernel::Lanes, Kernel::Scalar] {
        let flag = Arc::new(AtomicBool::new(false));
        let opts = BatchOptions {
            kernel,
            chunk_cases: 64,
            cancel: Some(flag.clone()),
            ..BatchOptions::with_threads(Some(1)).expect("pool")
        };
        let (built, reported) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let cancelled = evaluate(
            t.len(),
            |i| {
                if built.fetch_add(1, Ordering::Relaxed) == 20 {
                    flag.store(true, Ordering::Relaxed);
                }
                t.setup(&s, &fit, i)
            },
            |i| t.columns[0][i],
            &opts,
            |k| {
                reported.fetch_add(k, Ordering::Relaxed);
            },
        );
        assert_eq!(cancelled.err(), Some(railimpact::kernel::Cancelled), "{kernel:?}");
        assert_eq!(built.load(Ordering::Relaxed), 64, "{kernel:?}: the chunk's cases were built");
        assert_eq!(reported.load(Ordering::Relaxed), 0, "{kernel:?}: the chunk did not finish");
    }
}
