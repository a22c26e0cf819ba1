//! The adaptive method (`solver.method = "adaptive"`) against RK4 at h = 1e-6 s on the twelve
//! paper cases and the locked-gear case (paper case 1 at 5 km/h with μ1 = 0.6); its error falling
//! with the tolerance; its stability where RK4 at 2e-4 s fails; the maxima inside steps; and the
//! lockstep path, thread counts and groupings giving the scalar path's bits.
//!
//! The reference values are a fixture, `tests/fixtures/adaptive_reference.csv`, written by
//! `cargo test --release --test physics -- --ignored adaptive::write_reference_fixture` (RK4 at 1e-6 s,
//! about 10 s), so that the quick tests do not rerun it.

use crate::common;

use common::*;
use railimpact::fit::GearFit;
use railimpact::kernel::batch::run_group;
use railimpact::kernel::{
    evaluate, simulate, simulate_with, BatchOptions, CaseOutputs, Isa, Kernel, Method, Observer, Setup,
};
use railimpact::model::system::Coupler;
use railimpact::study::{load_study, setup, topology, CaseTable, Study};
use std::path::Path;

const FIXTURE: &str = "tests/fixtures/adaptive_reference.csv";

/// The accuracy cases: name, study file, `--set` overrides.
fn cases() -> Vec<(String, String, Vec<String>)> {
    let mut v = Vec::new();
    for case in 1..=3 {
        for speed in 5..=8 {
            v.push((
                format!("case{case}_{speed}kmh"),
                format!("studies/paper_case{case}.toml"),
                vec![format!("striking_car.speed_kmh={speed}")],
            ));
        }
    }
    let locked = vec!["striking_car.speed_kmh=5".to_string(), "lading.lower.mu=0.6".to_string()];
    v.push(("locked_gear".into(), "studies/paper_case1.toml".into(), locked));
    v
}

fn load(study: &str, set: &[String], extra: &[&str]) -> (Study, GearFit) {
    let mut all: Vec<String> = set.to_vec();
    all.extend(extra.iter().map(|s| s.to_string()));
    let s = load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join(study), &all).expect("study");
    let fit = GearFit::fit(&s.draft_gear.loops, "mt2").expect("fit");
    (s, fit)
}

fn run(study: &str, set: &[String], extra: &[&str]) -> CaseOutputs {
    let (s, fit) = load(study, set, extra);
    simulate(&setup(&s, &fit))
}

/// The compared quantities: every slip, then the peak coupler force.
fn quantities(o: &CaseOutputs) -> Vec<f64> {
    let mut q: Vec<f64> = o.slip_lading_m.iter().chain(&o.slip_on_support_m).copied().collect();
    q.push(o.peak_coupler_force_n);
    q
}

fn reference() -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE))
        .expect("fixture: cargo test --release --test physics -- --ignored adaptive::write_reference_fixture");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("name"))
        .map(|l| {
            let mut f = l.split(',');
            let name = f.next().expect("name").to_string();
            (name, f.map(|x| x.parse().expect("number")).collect())
        })
        .collect()
}

#[test]
#[ignore = "writes the fixture (RK4 at 1e-6 s): run when the model changes"]
fn write_reference_fixture() {
    let mut out = String::from(
        "# RK4 at h = 1e-6 s, from `cargo test --release --test physics -- --ignored adaptive::write_reference_fixture`\n\
         name,slip_lading_1_m,slip_lading_2_m,slip_on_support_1_m,slip_on_support_2_m,peak_coupler_force_n\n",
    );
    for (name, study, set) in cases() {
        let o = run(&study, &set, &["solver.method=\"rk4\"", "solver.step_s=1e-6"]);
        assert_eq!(o.status.as_str(), "ok", "{name}");
        let q: Vec<String> = quantities(&o).iter().map(|x| format!("{x:e}")).collect();
        out.push_str(&format!("{name},{}\n", q.join(",")));
    }
    std::fs::write(Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE), out).expect("write fixture");
}

/// Largest slip error (m) and largest relative peak-force error over the accuracy cases.
fn worst_errors(extra: &[&str]) -> (f64, f64) {
    let refs = reference();
    let (mut slip, mut force) = (0.0f64, 0.0f64);
    for ((name, study, set), (ref_name, r)) in cases().iter().zip(&refs) {
        assert_eq!(name, ref_name, "fixture out of date");
        let o = run(study, set, extra);
        assert_eq!(o.status.as_str(), "ok", "{name} with {extra:?}");
        let q = quantities(&o);
        let n = q.len() - 1;
        for i in 0..n {
            slip = slip.max((q[i] - r[i]).abs());
        }
        force = force.max((q[n] / r[n] - 1.0).abs());
    }
    (slip, force)
}

#[test]
fn adaptive_meets_the_accuracy_target_on_the_paper_cases_and_the_locked_gear() {
    let (slip, force) = worst_errors(&["solver.method=\"adaptive\""]);
    // docs/adaptive.md's "paper" column (`-- --nocapture`).
    println!("default tolerance: largest slip error {:.4} mm, peak force {:.4} %", slip * 1e3, force * 100.0);
    assert!(slip <= 1e-4, "largest slip error {:.4} mm", slip * 1e3);
    assert!(force <= 5e-3, "largest peak-force error {:.4} %", force * 100.0);
}

#[test]
fn adaptive_error_falls_with_the_tolerance() {
    let tolerances = ["1e-4", "1e-5", "1e-6"];
    let errors: Vec<(f64, f64)> = tolerances
        .iter()
        .map(|t| worst_errors(&["solver.method=\"adaptive\"", &format!("solver.tolerance_m={t}")]))
        .collect();
    for (t, (slip, force)) in tolerances.iter().zip(&errors) {
        println!("tolerance {t} m: largest slip error {:.4} mm, peak force {:.4} %", slip * 1e3, force * 100.0);
    }
    for w in errors.windows(2) {
        assert!(w[1].0 < w[0].0 && w[1].1 < w[0].1, "errors (slip m, force) by tolerance: {errors:?}");
    }
}

#[test]
fn adaptive_is_stable_where_rk4_at_2e_4_is_not() {
    let locked = ["striking_car.speed_kmh=5".to_string(), "lading.lower.mu=0.6".to_string()];
    let rk4 = run("studies/paper_case1.toml", &locked, &["solver.method=\"rk4\"", "solver.step_s=2e-4"]);
    assert_eq!(rk4.status.as_str(), "unstable");
    let adaptive = run("studies/paper_case1.toml", &locked, &["solver.method=\"adaptive\""]);
    assert_eq!(adaptive.status.as_str(), "ok");
    // Far fewer steps than RK4 at 1e-5 s needs (about 42 000), energy balance closed.
    assert!(adaptive.steps < 1000, "{} steps", adaptive.steps);
    assert!(adaptive.energy_residual_j.abs() < 1e-3 * adaptive.initial_energy_j);
}

/// Largest gear travel and coupler force seen at the steps' starts.
#[derive(Default)]
struct StepStarts {
    travel_m: f64,
    force_n: f64,
}

impl Observer<f64> for StepStarts {
    fn on_step(&mut self, _: usize, _: &[f64], _: &[f64], c: &Coupler<f64>, _: &[f64]) {
        self.travel_m = self.travel_m.max(c.travel_m);
        self.force_n = self.force_n.max(c.force_n);
    }
}

#[test]
fn maxima_between_accepted_steps_are_not_missed() {
    // The closed-form spring coupling (tests/common/problems.rs): peak force v sqrt(k m_red),
    // peak travel v sqrt(m_red / k) / 2. Adaptive steps are long (about 2 ms against a half period of
    // about 13 ms), so the step starts miss the peak; the dense output finds it.
    let pb = SpringCoupling::STANDARD;
    let sys = pb.system();
    let y0 = pb.y0(&sys);
    let ctl = railimpact::kernel::Control { method: Method::Adaptive, ..control(1e-5, 1.0) };
    let mut starts = StepStarts::default();
    let (out, _) = sys.run_with(&ctl, &y0, &mut starts);
    let (force, travel) = (pb.peak_force_n(), pb.peak_travel_m());
    let rel = |got: f64, want: f64| (got - want).abs() / want;
    assert!(rel(out.max_gear_travel_m, travel) < 1e-4, "travel {} vs {travel}", out.max_gear_travel_m);
    assert!(rel(out.peak_coupler_force_n, force) < 1e-3, "force {} vs {force}", out.peak_coupler_force_n);
    assert!(rel(starts.travel_m, travel) > 10.0 * rel(out.max_gear_travel_m, travel), "step starts hit the peak");
    assert!(out.steps < 200, "{} steps", out.steps);
}

fn assert_bit_identical(s: &Study, a: &[CaseOutputs], b: &[CaseOutputs], what: &str) {
    let topo = topology(s);
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        for ((name, u), (_, v)) in x.numeric_columns(&topo).iter().zip(&y.numeric_columns(&topo)) {
            assert_eq!(u.to_bits(), v.to_bits(), "{what}: case {i} column {name}: {u} vs {v}");
        }
        assert_eq!(x.status, y.status, "{what}: case {i}");
    }
}

/// Cases spread over speeds, frictions and masses (a fixed deterministic design).
fn spread(s: &Study, n: usize) -> CaseTable {
    let f = |i: usize, k: usize| ((i * (2 * k + 7) + 3 * k) % n) as f64 / n as f64;
    let names = ["striking_car.speed_kmh", "lading.lower.mu", "lading.upper.mu", "lading.upper.mass_t"];
    let cols = vec![
        (0..n).map(|i| 3.5 + 6.0 * f(i, 0)).collect(),
        (0..n).map(|i| 0.25 + 0.4 * f(i, 1)).collect(),
        (0..n).map(|i| 0.2 + 0.25 * f(i, 2)).collect(),
        (0..n).map(|i| 15.0 + 20.0 * f(i, 3)).collect(),
    ];
    CaseTable::new(s, names.iter().map(|x| x.to_string()).collect(), cols, "spread").expect("valid")
}

#[test]
fn adaptive_lanes_threads_and_groupings_give_the_scalar_bits() {
    let (s, fit) = load("studies/paper_case1.toml", &[], &["solver.method=\"adaptive\""]);
    let t = spread(&s, 37); // two full groups of 16 and a partial one of 5
    let eval = |opts: &BatchOptions| {
        evaluate(t.len(), |i| t.setup(&s, &fit, i), |i| t.columns[0][i], opts, |_| {}).expect("no cancel flag")
    };
    let scalar = eval(&BatchOptions { kernel: Kernel::Scalar, ..Default::default() });
    assert!(scalar.iter().all(|o| o.status.as_str() == "ok"));
    let lanes = eval(&BatchOptions::default());
    assert_bit_identical(&s, &scalar, &lanes, "scalar vs lanes");
    let one = eval(&BatchOptions::with_threads(Some(1)).unwrap());
    assert_bit_identical(&s, &scalar, &one, "1 thread");
    let unsorted =
        eval(&BatchOptions { sort_by_key: false, chunk_cases: 48, ..BatchOptions::with_threads(Some(2)).unwrap() });
    assert_bit_identical(&s, &scalar, &unsorted, "case order, chunks of 48, 2 threads");
    // A single case on its own is the same as inside a group.
    let o = simulate_with(&t.setup(&s, &fit, 5), &mut railimpact::kernel::NoObserver).0;
    assert_bit_identical(&s, &scalar[5..6], &[o], "alone");
    // Every ISA this machine has gives the same bits (a partial group of 9).
    let setups: Vec<Setup> = (0..9).map(|i| t.setup(&s, &fit, i)).collect();
    for isa in [Isa::Portable, Isa::Avx2, Isa::Avx512] {
        assert_bit_identical(&s, &scalar[..9], &run_group(&setups, isa), isa.as_str());
    }
}

#[test]
fn adaptive_lanes_give_the_scalar_bits_with_breaking_lashings() {
    // Direct lashings that break at some speeds and not at others: the break location (rejected
    // trial steps near the breaking load) is lane-masked like everything else.
    let (s, fit) = load("studies/securement_direct.toml", &[], &["solver.method=\"adaptive\"", "solver.t_end_s=3.0"]);
    let n = 21;
    let names = vec!["striking_car.speed_kmh".to_string(), "lading.coil.mu".to_string()];
    let cols = vec![
        (0..n).map(|i| 4.0 + 5.0 * ((i * 7) % n) as f64 / n as f64).collect(),
        (0..n).map(|i| 0.12 + 0.12 * ((i * 5) % n) as f64 / n as f64).collect(),
    ];
    let t = CaseTable::new(&s, names, cols, "direct").expect("valid");
    let eval = |opts: &BatchOptions| {
        evaluate(t.len(), |i| t.setup(&s, &fit, i), |i| t.columns[0][i], opts, |_| {}).expect("no cancel flag")
    };
    let scalar = eval(&BatchOptions { kernel: Kernel::Scalar, ..Default::default() });
    let broke = scalar.iter().filter(|o| o.element_broken.iter().any(|&b| b)).count();
    assert!(broke > 0 && broke < n, "{broke} of {n} cases broke a lashing");
    let lanes = eval(&BatchOptions::default());
    assert_bit_identical(&s, &scalar, &lanes, "scalar vs lanes, breaking lashings");
}

#[test]
fn a_collapsing_step_makes_the_case_unstable_and_says_so() {
    // A tolerance no step can meet: the step shrinks to its floor and the case is unstable.
    let o = run("studies/paper_case1.toml", &[], &["solver.method=\"adaptive\"", "solver.tolerance_m=1e-30"]);
    assert_eq!(o.status.as_str(), "unstable");
    assert!(o.step_collapsed);
    let ok = run("studies/paper_case1.toml", &[], &["solver.method=\"adaptive\""]);
    assert!(!ok.step_collapsed && ok.status.as_str() == "ok");
}

#[test]
fn adaptive_monte_carlo_is_bit_identical_across_threads_and_shards() {
    use railimpact::analysis::mc::{self, McOptions};
    use railimpact::io::table::to_parquet;
    // The gondola study, whose default method is the adaptive one.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/gondola_double_stack_mc.toml");
    let study = load_study(&path, &[]).expect("study");
    assert_eq!(study.solver.method, Method::Adaptive);
    let opts = |threads: usize, shard: Option<(usize, usize)>| McOptions {
        samples: 45,
        seed: 7,
        shard,
        target_cov: None,
        level: 0.95,
        extra_thresholds: vec![],
        batch: BatchOptions::with_threads(Some(threads)).unwrap(),
        checkpoint: None,
    };
    let cases =
        |o: &McOptions| to_parquet(&mc::run(&study, o, &|_| {}).expect("run").cases.to_table().unwrap()).unwrap();
    let one = cases(&opts(1, None));
    assert!(one == cases(&opts(2, None)), "1 vs 2 threads");
    let dir = tempfile::tempdir().unwrap();
    let shards: Vec<std::path::PathBuf> = (1..=3)
        .map(|k| {
            let d = dir.path().join(format!("shard{k}"));
            mc::write_run(
                railimpact::io::OutputDir::begin(&d).unwrap(),
                &mc::run(&study, &opts(2, Some((k, 3))), &|_| {}).expect("shard"),
            )
            .unwrap();
            d
        })
        .collect();
    let merged = mc::merge(&shards.iter().map(|p| p.as_path()).collect::<Vec<_>>()).unwrap();
    assert!(to_parquet(&merged.cases.to_table().unwrap()).unwrap() == one, "merged shards differ from one run");
}
