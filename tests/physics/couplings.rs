//! The coupling kinds behind one interface (issue 29): an end-of-car cushioning unit, side
//! buffers with a screw coupling, against their closed forms; momentum and the energy balance in
//! a line of three cars for each kind; lanes against scalar for each kind (bad input:
//! `tests/input/cars.rs`; the AAR coupler's bits: every shipped study and `paper`).

use crate::common;

use common::cars::MT2;
use railimpact::kernel::{evaluate, simulate_with, BatchOptions, Kernel, NoObserver, Status};
use railimpact::model::coupling::cushioning::unit_force_n;
use railimpact::model::coupling::{Build, Coupler, CouplingKind};
use railimpact::study::{gear_fit, parse_study, setup, topology, CaseTable, Study};
use std::path::Path;

/// A study text with the MT-2 curves by absolute path.
fn study(body: &str) -> Study {
    let text = format!("{body}\n[draft_gear]\ncurves = \"{MT2}\"\nsolid_travel_mm = 83.0\n");
    parse_study(&text, "couplings.toml", Path::new("."), &[]).expect("valid study")
}

/// The SI values of a kind's parameters at their defaults, with `set` (key, SI value) applied.
fn si(kind: CouplingKind, set: &[(&str, f64)]) -> Vec<f64> {
    kind.params()
        .iter()
        .map(|p| set.iter().find(|(k, _)| *k == p.key).map_or(p.default.unwrap() * p.to_si, |(_, v)| *v))
        .collect()
}

/// A linear gear of `k` N/m per gear (the common test gear).
fn gear(k: f64) -> railimpact::model::gear::GearLaw<f64> {
    common::linear_gear(k)
}

#[test]
fn a_cushioning_unit_resists_with_its_force_law_at_its_stroke_rate() {
    let kind = CouplingKind::Cushioning;
    let v = si(kind, &[]);
    let g = gear(2e7);
    let c = kind.coupling(&v, &Build { gear: &g, slack_m: 0.0, latching: false, impact: true });
    // Algebraically: the stroke rate at which the unit carries a force is its law's inverse.
    for (u, f) in [(0.0, 6e5), (0.1, 8e5), (0.2, 1.5e6), (0.37, 3e6), (0.39, 5e6), (0.2, 1e5)] {
        let q = Coupler { buff_force_n: f, ..Coupler::zero() };
        let mut du = [0.0];
        kind.rates(&c, &q, &[u], &mut du);
        let back = unit_force_n(&v, u, du[0]);
        assert!((back - f).abs() <= 1e-9 * f, "u {u}, F {f}: rate {} gives {back}", du[0]);
    }
    // At its stop and below its preload it does not move.
    let mut du = [1.0];
    kind.rates(&c, &Coupler { buff_force_n: 3e5, ..Coupler::zero() }, &[0.0], &mut du);
    assert_eq!(du[0], 0.0);
    // Driven at a constant closing rate V, the stroke rate settles and the force is the law's
    // value at (u, V): integrate u' = rate(F_gear(V t − u)) by RK4 to its steady state (a stiff
    // gear, so the lag dies out within the stroke: rate constant k / (c_v + 2 c_q V) = 370 /s).
    let stiff = gear(2e8);
    let c = kind.coupling(&v, &Build { gear: &stiff, slack_m: 0.0, latching: false, impact: true });
    let speed = 2.0;
    let (mut t, mut u, h) = (0.0, 0.0, 1e-5);
    let rate = |t: f64, u: f64| {
        let s = speed * t;
        let q = kind.force(&c, s, speed, &[u]);
        let mut du = [0.0];
        kind.rates(&c, &q, &[u], &mut du);
        du[0]
    };
    while t < 0.1 {
        let k1 = rate(t, u);
        let k2 = rate(t + h / 2.0, u + h / 2.0 * k1);
        let k3 = rate(t + h / 2.0, u + h / 2.0 * k2);
        let k4 = rate(t + h, u + h * k3);
        u += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
    }
    // In the steady state the gear still closes, as fast as the return spring's rise asks:
    // k_g ġ = k_r u̇ with ġ + u̇ = V, so u̇ = V k_g / (k_g + k_r).
    let q = kind.force(&c, speed * t, speed, &[u]);
    let steady = speed * 2e8 / (2e8 + v[2]);
    let law = unit_force_n(&v, u, steady);
    assert!((rate(t, u) - steady).abs() < 1e-9, "steady stroke rate {} vs {steady}", rate(t, u));
    assert!((q.force_n - law).abs() <= 1e-6 * law, "force {} vs the law's {law} at u = {u}", q.force_n);
    assert!(u > 0.1 && u < 0.381, "stroking inside its travel: {u}");
}

#[test]
fn a_buffer_pairs_cycle_dissipates_its_loop_area() {
    let kind = CouplingKind::Buffers;
    // 105 mm, 30 kJ, preload 20 kN, cubic, half the work dissipated (the defaults).
    let v = si(kind, &[]);
    let (stroke, w, a) = (0.105, 3.0e4, 0.5);
    let g = gear(1e7);
    let c = kind.coupling(&v, &Build { gear: &g, slack_m: 0.0, latching: false, impact: true });
    // Quasi-statically (|ṡ| far above v_g, so each branch exactly), closing to the full stroke of
    // every buffer (s = 2L) and back: trapezoid over a fine grid.
    let n = 200_000;
    let ds = 2.0 * stroke / n as f64;
    let work = |rate: f64| -> f64 {
        (0..n)
            .map(|i| {
                let (s0, s1) = (i as f64 * ds, (i + 1) as f64 * ds);
                let f = |s: f64| kind.force(&c, s, rate, &[]).force_n;
                0.5 * (f(s0) + f(s1)) * ds
            })
            .sum()
    };
    let (loading, unloading) = (work(1.0), work(-1.0));
    // Four buffers, each taking W over its stroke; a cycle dissipates a W each.
    assert!((loading - 4.0 * w).abs() <= 1e-6 * 4.0 * w, "loading work {loading}");
    assert!((loading - unloading - 4.0 * a * w).abs() <= 1e-6 * 4.0 * w, "loop area {}", loading - unloading);
}

/// Three cars: `a` runs at 8 km/h into `b` coupled to `c`, no brakes; `extra` sets the couplers.
fn three_cars(extra: &str) -> String {
    format!(
        "[car.a]\nmass_t = 40.0\nspeed_kmh = 8.0\n[car.b]\nmass_t = 60.0\n[car.c]\nmass_t = 50.0\n\
         [consist]\norder = [\"a\", \"b\", \"c\"]\nimpact_after = \"a\"\n\
         [lading.box]\nmass_t = 10.0\non = \"b\"\nmu = 0.3\n{extra}"
    )
}

const BUFFERS: &str =
    "[coupler]\nkind = \"buffers\"\nslack_mm = 0.0\nscrew_pretension_kn = 50.0\n[solver]\nt_end_s = 5.0\n";
const CUSHIONED: &str =
    "[coupler]\nslack_mm = 25.0\n[coupling.cushioned]\nbetween = [\"a\", \"b\"]\nkind = \"cushioning\"\n\
                         [solver]\nmethod = \"rk4\"\nstep_s = 2e-5\nt_end_s = 5.0\n";

#[test]
fn a_tightened_screw_coupling_carries_draft_from_the_start_and_no_buff() {
    let st = study(&three_cars(BUFFERS));
    let s = setup(&st, &gear_fit(&st).unwrap());
    let topo = &s.topology;
    assert_eq!(topo.couplings, vec![CouplingKind::Buffers; 2]);
    // The coupled pair (b, c) starts where its buffers' unloading force balances the 50 kN.
    let (k, closing) = (1, s.y0[topo.x(1)] - s.y0[topo.x(2)]);
    assert!(closing > 0.0, "the buffers are pressed together: {closing}");
    let c = &s.params.couplings[k];
    let q = topo.couplings[k].force(c, closing, 0.0, &[]);
    assert!((q.draft_force_n - 5e4).abs() < 1e-6 * 5e4, "screw tension {}", q.draft_force_n);
    assert!((q.buff_force_n - 5e4).abs() < 1e-6 * 5e4, "buffers {}", q.buff_force_n);
    assert!(q.force_n.abs() < 1e-6 * 5e4, "balanced: {}", q.force_n);
    // Pushed in far enough the screw goes slack: no buff through it, only the buffers'.
    let q = topo.couplings[k].force(c, closing + 0.05, 0.0, &[]);
    assert_eq!(q.draft_force_n, 0.0);
    assert_eq!(q.force_n, q.buff_force_n);
    // The impact coupling's screw coupling is not connected: no draft however far it opens.
    let q = topo.couplings[0].force(&s.params.couplings[0], -0.2, -1.0, &[]);
    assert_eq!((q.force_n, q.draft_force_n), (0.0, 0.0));
    // Without pretension and with slack, the coupled pair starts bunched and carries no draft.
    let loose = study(&three_cars(&BUFFERS.replace("slack_mm = 0.0\nscrew_pretension_kn = 50.0", "slack_mm = 20.0")));
    let s = setup(&loose, &gear_fit(&loose).unwrap());
    assert_eq!(s.y0[s.topology.x(1)] - s.y0[s.topology.x(2)], 0.0);
    let q = s.topology.couplings[1].force(&s.params.couplings[1], -0.01, 0.0, &[]);
    assert_eq!(q.force_n, 0.0, "inside the slack");
}

fn momentum(s: &railimpact::kernel::Setup, y: &[f64]) -> f64 {
    (0..s.topology.n_bodies()).map(|b| s.params.mass_kg[b] * y[s.topology.v(b)]).sum()
}

#[test]
fn every_kind_keeps_momentum_and_closes_its_energy_balance_in_a_line_of_three() {
    for (name, extra) in [("aar", "[solver]\nt_end_s = 5.0\n"), ("buffers", BUFFERS), ("cushioning", CUSHIONED)] {
        let st = study(&three_cars(extra));
        let s = setup(&st, &gear_fit(&st).unwrap());
        let p0 = momentum(&s, &s.y0);
        let (out, y) = simulate_with(&s, &mut NoObserver);
        let p1 = momentum(&s, &y);
        assert!((p1 - p0).abs() <= 1e-9 * p0.abs(), "{name}: momentum {p0} -> {p1}");
        assert!(out.status != Status::Unstable, "{name}: {:?}", out.status);
        assert!(
            out.energy_residual_j.abs() <= 1e-3 * out.initial_energy_j,
            "{name}: residual {}",
            out.energy_residual_j
        );
        assert!(out.coupling_peak_buff_force_n.iter().all(|&f| f > 0.0), "{name}: every coupling loads in buff");
        if name == "cushioning" {
            assert_eq!(out.coupling_max_state.len(), 1);
            assert!(out.coupling_max_state[0] > 0.0, "the unit stroked");
        }
    }
}

#[test]
fn the_cushioning_unit_lowers_the_coupler_force() {
    let plain =
        study(&three_cars("[coupler]\nslack_mm = 25.0\n[solver]\nmethod = \"rk4\"\nstep_s = 2e-5\nt_end_s = 5.0\n"));
    let cushioned = study(&three_cars(CUSHIONED));
    let peak =
        |st: &Study| simulate_with(&setup(st, &gear_fit(st).unwrap()), &mut NoObserver).0.coupling_peak_buff_force_n[0];
    let (a, b) = (peak(&plain), peak(&cushioned));
    assert!(b < 0.8 * a, "cushioned {b} vs standard {a}");
}

#[test]
fn every_kind_gives_the_same_bits_on_lanes_as_on_the_scalar_path() {
    for (name, extra) in [("aar", "[solver]\nt_end_s = 5.0\n"), ("buffers", BUFFERS), ("cushioning", CUSHIONED)] {
        let st = study(&three_cars(extra));
        let fit = gear_fit(&st).unwrap();
        let names = vec!["car.a.speed_kmh".to_string(), "car.b.mass_t".to_string()];
        let cols = vec![(0..5).map(|i| 5.0 + i as f64).collect(), (0..5).map(|i| 50.0 + 4.0 * i as f64).collect()];
        let t = CaseTable::new(&st, names, cols, "test").unwrap();
        let run = |opts: &BatchOptions| {
            evaluate(t.len(), |i| t.setup(&st, &fit, i), |i| t.columns[0][i], opts, |_| {}).expect("not cancelled")
        };
        let scalar = run(&BatchOptions { kernel: Kernel::Scalar, ..Default::default() });
        let lanes = run(&BatchOptions { kernel: Kernel::Lanes, ..Default::default() });
        let topo = topology(&st);
        for (i, (a, b)) in scalar.iter().zip(&lanes).enumerate() {
            for ((n, u), (_, v)) in a.numeric_columns(&topo).iter().zip(b.numeric_columns(&topo)) {
                assert_eq!(u.to_bits(), v.to_bits(), "{name} case {i} {n}: {u} vs {v}");
            }
        }
    }
}

/// Every study shipped before the coupling kinds gives, through the interface, the outputs the
/// binary of commit 766e96f gave it, bit for bit (`simulate --json` of each study at that commit,
/// in `tests/fixtures/shipped_studies_before_kinds.json`).
#[test]
fn every_shipped_study_keeps_its_bits_through_the_coupling_interface() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/fixtures/shipped_studies_before_kinds.json")).unwrap();
    let stored: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text).unwrap();
    assert!(stored.len() >= 13, "every study of before: {}", stored.len());
    for (file, want) in &stored {
        let st = railimpact::study::load_study(&root.join("studies").join(file), &[]).expect("a shipped study");
        let s = setup(&st, &gear_fit(&st).unwrap());
        let (out, _) = simulate_with(&s, &mut NoObserver);
        let want = want.as_object().unwrap();
        let got = out.numeric_columns(&s.topology);
        assert_eq!(got.len() + 1, want.len(), "{file}: the same columns and status");
        for (name, v) in &got {
            let w = want[name].as_f64().unwrap_or_else(|| panic!("{file}: column {name} was not there"));
            assert_eq!(v.to_bits(), w.to_bits(), "{file} {name}: {v} vs {w}");
        }
        assert_eq!(want["status"].as_str(), Some(out.status.as_str()), "{file}");
    }
}
