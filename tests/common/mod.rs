//! Test problems with known answers, shared by the integration tests.

#![allow(dead_code)]

use railimpact::kernel::{run, CaseOutputs, Control, NoObserver, Track, Workspace};
use railimpact::model::gear::{GearLaw, GEAR_COEFFS};
use railimpact::model::system::{Params, Topology};

/// A "gear" that is a linear spring of stiffness `k_gear` per gear in both directions (so the
/// cars see `k_gear / 2`: two gears in series, travel = half the closing), no solid stop.
pub fn linear_gear(k_gear_n_per_m: f64) -> GearLaw<f64> {
    let x_ref = 1.0;
    let mut c = [0.0; GEAR_COEFFS];
    c[1] = k_gear_n_per_m * x_ref;
    GearLaw {
        inv_travel_ref_per_m: 1.0 / x_ref,
        load_n: c,
        unload_n: c,
        load_end_slope_n: k_gear_n_per_m * x_ref,
        unload_end_slope_n: k_gear_n_per_m * x_ref,
        solid_travel_m: 1e9,
        solid_stiffness_n_per_m: 0.0,
        inv_switching_speed_s_per_m: 1e3,
    }
}

/// A gear pushing with a constant force whenever the gap is closed.
pub fn constant_gear(force_n: f64) -> GearLaw<f64> {
    let mut c = [0.0; GEAR_COEFFS];
    c[0] = force_n;
    GearLaw {
        inv_travel_ref_per_m: 1.0,
        load_n: c,
        unload_n: c,
        load_end_slope_n: 0.0,
        unload_end_slope_n: 0.0,
        solid_travel_m: 1e9,
        solid_stiffness_n_per_m: 0.0,
        inv_switching_speed_s_per_m: 1e3,
    }
}

/// Parameters for bodies of masses `mass_kg` (striking car, struck car, ladings…).
pub fn params(mass_kg: &[f64], gear: GearLaw<f64>) -> Params<f64> {
    let n = mass_kg.len() - 2;
    Params {
        mass_kg: mass_kg.to_vec(),
        inv_mass_per_kg: mass_kg.iter().map(|m| 1.0 / m).collect(),
        friction_capacity_n: vec![0.0; n],
        contact_k_n_per_m: vec![0.0; n],
        contact_c_n_s_per_m: vec![0.0; n],
        link_k_n_per_m: vec![],
        link_c_n_s_per_m: vec![],
        inv_v0_s_per_m: 1e3,
        gear,
    }
}

pub fn control(step_s: f64, t_end_s: f64) -> Control<f64> {
    Control {
        step_s,
        max_steps: (t_end_s / step_s - 1e-9).ceil(),
        rest_speed_m_s: 1e-3,
        settle_steps: 1000.0,
        energy_tolerance: 1e-3,
    }
}

/// Runs the scalar kernel from `y0`; returns outputs and final state.
pub fn run_case(topo: &Topology, p: &Params<f64>, ctl: &Control<f64>, y0: &[f64]) -> (CaseOutputs, Vec<f64>) {
    let mut y = y0.to_vec();
    let mut ws = Workspace::new(topo);
    let mut track = Track::new(topo, p, &y);
    run(topo, p, ctl, &mut y, &mut ws, &mut track, &mut NoObserver);
    (CaseOutputs::from_track(topo, &track, &y, ctl.step_s), y)
}

/// A temporary folder holding `study.toml` and `data/mt2_draft_gear.csv`, where the study's
/// `curves = "data/mt2_draft_gear.csv"` finds it.
pub fn study_dir(study_text: &str, curves_text: &str) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().expect("temporary folder");
    std::fs::write(tmp.path().join("study.toml"), study_text).expect("write study");
    std::fs::create_dir(tmp.path().join("data")).expect("create data folder");
    std::fs::write(tmp.path().join("data/mt2_draft_gear.csv"), curves_text).expect("write curves");
    tmp
}

/// Every path under `dir`, to check that a refused input wrote nothing.
pub fn listing(dir: &std::path::Path) -> std::collections::BTreeSet<std::path::PathBuf> {
    fn walk(p: &std::path::Path, out: &mut std::collections::BTreeSet<std::path::PathBuf>) {
        for e in std::fs::read_dir(p).expect("list folder") {
            let path = e.expect("folder entry").path();
            if path.is_dir() {
                walk(&path, out);
            }
            out.insert(path);
        }
    }
    let mut out = std::collections::BTreeSet::new();
    walk(dir, &mut out);
    out
}

/// `text` with the single occurrence of `from` replaced by `to`.
pub fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "test setup: `{from}` must occur exactly once");
    text.replacen(from, to, 1)
}

/// Checks that a command refused its input as bad input: exit code 2, one `error:` line on stderr
/// containing every one of `needles` and none of `absent`, no panic, nothing on stdout. Returns
/// the failure context for further checks. `case` names the case in failures.
pub fn assert_refused(case: &str, out: &std::process::Output, needles: &[&str], absent: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let context = format!("case `{case}`: status {:?}, stderr:\n{stderr}", out.status);
    assert_eq!(out.status.code(), Some(2), "{context}");
    assert!(!stderr.contains("panicked"), "{context}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "stderr must be one line; {context}");
    assert!(lines[0].starts_with("error:"), "{context}");
    for needle in needles {
        assert!(lines[0].contains(needle), "stderr must name `{needle}`; {context}");
    }
    for word in absent {
        assert!(!lines[0].contains(word), "stderr must not contain `{word}`; {context}");
    }
    assert!(stdout.is_empty(), "stdout must be empty; {context}stdout:\n{stdout}");
    context
}
