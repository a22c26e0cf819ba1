//! Step-size study: how the slips of a case change with the RK4 step `h`, measured against a fine
//! reference run, and the largest `h` that keeps every slip within a tolerance of it; and the same
//! for the adaptive method's `solver.tolerance_m`, with run times.
//!
//! In: a study, the reference step and the slip tolerance, batch options. Out: a [`Convergence`]
//! and its [`table`] (what `convergence --out` writes). Every run goes through the one evaluation
//! pipeline ([`evaluate_studies`]) as a case of its own, timed alone on the scalar path on the
//! pool of the options given (`--threads`), so its run time is that of one case on one core.

use super::pipeline::evaluate_studies;
use crate::error::{InputError, Result};
use crate::fit::GearFit;
use crate::io::{Column, Table};
use crate::kernel::{BatchOptions, CaseOutputs, Kernel, Method, Status};
use crate::study::{gear_fit, Study};
use std::time::Instant;

/// One step size's result.
#[derive(Debug, Clone)]
pub struct StepResult {
    pub step_s: f64,
    pub outputs: CaseOutputs,
    /// Largest |slip − reference slip| over every `slip_lading_*` and `slip_on_support_*` (m).
    pub max_slip_error_m: f64,
    /// |peak coupler force / reference − 1|.
    pub peak_force_relative_error: f64,
    /// Wall time of the run (s), one core.
    pub run_time_s: f64,
}

/// Default step sizes tried, coarse to fine (s).
pub const DEFAULT_STEPS_S: [f64; 10] = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 3e-6, 2e-6];

/// Checks the command's reference step (s) and slip tolerance (mm) against `study`: a reference
/// step that is positive, below the coarsest step tried and at most `solver.t_end_s`, with at most
/// [`crate::limits::MAX_STEPS`] steps; a positive finite tolerance.
pub fn check_args(study: &Study, reference_step_s: f64, tolerance_mm: f64) -> Result<(), InputError> {
    use crate::text::compact;
    let bad =
        |flag: &str, v: f64, reason: String| InputError::BadArgument { arg: format!("{flag} {}", compact(v)), reason };
    let t_end_s = study.solver.t_end_s;
    let coarsest = DEFAULT_STEPS_S[0];
    if !(reference_step_s > 0.0 && reference_step_s.is_finite()) {
        return Err(bad("--reference-step-s", reference_step_s, "must be a number > 0".into()));
    }
    if reference_step_s > t_end_s {
        return Err(bad(
            "--reference-step-s",
            reference_step_s,
            format!("must not exceed solver.t_end_s = {} s", compact(t_end_s)),
        ));
    }
    if reference_step_s >= coarsest {
        return Err(bad(
            "--reference-step-s",
            reference_step_s,
            format!("must be finer than the coarsest step tried, {} s", compact(coarsest)),
        ));
    }
    if let Some(reason) = crate::limits::check_step_count(reference_step_s, t_end_s) {
        return Err(bad("--reference-step-s", reference_step_s, reason));
    }
    if !(tolerance_mm > 0.0 && tolerance_mm.is_finite()) {
        return Err(bad("--tolerance-mm", tolerance_mm, "must be a finite number > 0".into()));
    }
    Ok(())
}

/// A finished step-size study.
#[derive(Debug, Clone)]
pub struct Convergence {
    pub reference_step_s: f64,
    /// The RK4 run at the reference step.
    pub reference: CaseOutputs,
    /// RK4 at each default step coarser than the reference, coarse to fine.
    pub steps: Vec<StepResult>,
    /// The slip tolerance (m) and the largest step that keeps within it ([`largest_good_step`]).
    pub tolerance_m: f64,
    pub largest_good_step_s: Option<f64>,
    /// The adaptive method at each default tolerance.
    pub adaptive: Vec<ToleranceResult>,
}

/// Runs the step-size study of `study` against a reference run at `reference_step_s`, with a
/// slip tolerance of `tolerance_mm` ([`check_args`] first).
pub fn run(study: &Study, reference_step_s: f64, tolerance_mm: f64, batch: &BatchOptions) -> Result<Convergence> {
    check_args(study, reference_step_s, tolerance_mm)?;
    let fit = gear_fit(study)?;
    let steps: Vec<f64> = DEFAULT_STEPS_S.iter().copied().filter(|&h| h > reference_step_s).collect();
    let (reference, steps) = study_steps(study, &fit, reference_step_s, &steps, batch)?;
    let tolerance_m = tolerance_mm * 1e-3;
    let largest_good_step_s = largest_good_step(&steps, tolerance_m);
    let adaptive = study_tolerances(study, &fit, &reference, &DEFAULT_TOLERANCES_M, batch)?;
    Ok(Convergence { reference_step_s, reference, steps, tolerance_m, largest_good_step_s, adaptive })
}

/// Runs `variant` as one case through the pipeline, on the scalar path on `batch`'s pool: its
/// outputs and wall time (s).
fn timed(variant: &Study, fit: &GearFit, batch: &BatchOptions) -> Result<(CaseOutputs, f64)> {
    let batch = BatchOptions { kernel: Kernel::Scalar, chunk_cases: 1, ..batch.clone() };
    let started = Instant::now();
    let mut ev = evaluate_studies(variant, fit, 1, |_, _| {}, &batch, &|_| {})?;
    let run_time_s = started.elapsed().as_secs_f64();
    Ok((ev.outputs.pop().expect("one case evaluated"), run_time_s))
}

/// Runs `study` with RK4 at `reference_step_s` and at each of `steps_s`.
pub fn study_steps(
    study: &Study,
    fit: &GearFit,
    reference_step_s: f64,
    steps_s: &[f64],
    batch: &BatchOptions,
) -> Result<(CaseOutputs, Vec<StepResult>)> {
    let at = |h: f64| {
        let mut s = study.clone();
        s.solver.method = Method::Rk4;
        s.solver.step_s = h;
        timed(&s, fit, batch)
    };
    let reference = at(reference_step_s)?.0;
    let results = steps_s
        .iter()
        .map(|&h| {
            let (outputs, run_time_s) = at(h)?;
            let max_slip_error_m = max_slip_error_m(&outputs, &reference);
            let peak_force_relative_error = (outputs.peak_coupler_force_n / reference.peak_coupler_force_n - 1.0).abs();
            Ok(StepResult { step_s: h, outputs, max_slip_error_m, peak_force_relative_error, run_time_s })
        })
        .collect::<Result<_>>()?;
    Ok((reference, results))
}

/// Largest |slip − reference slip| over every `slip_lading_*` and `slip_on_support_*` (m);
/// infinite when a slip is NaN.
fn max_slip_error_m(o: &CaseOutputs, reference: &CaseOutputs) -> f64 {
    let slips = |o: &CaseOutputs| -> Vec<f64> { o.slip_lading_m.iter().chain(&o.slip_on_support_m).copied().collect() };
    slips(o).iter().zip(&slips(reference)).map(|(a, b)| (a - b).abs()).fold(0.0, |m: f64, e| {
        if e.is_nan() {
            f64::INFINITY
        } else {
            m.max(e)
        }
    })
}

/// One tolerance's result with the adaptive method.
#[derive(Debug, Clone)]
pub struct ToleranceResult {
    pub tolerance_m: f64,
    pub outputs: CaseOutputs,
    pub max_slip_error_m: f64,
    /// |peak coupler force / reference − 1|.
    pub peak_force_relative_error: f64,
    /// Wall time of the run (s), one core.
    pub run_time_s: f64,
}

/// Default tolerances tried with the adaptive method, coarse to fine (m).
pub const DEFAULT_TOLERANCES_M: [f64; 6] = [1e-3, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7];

/// Runs `study` with the adaptive method at each of `tolerances_m`, against `reference`.
pub fn study_tolerances(
    study: &Study,
    fit: &GearFit,
    reference: &CaseOutputs,
    tolerances_m: &[f64],
    batch: &BatchOptions,
) -> Result<Vec<ToleranceResult>> {
    tolerances_m
        .iter()
        .map(|&tol| {
            let mut s = study.clone();
            s.solver.method = Method::Adaptive;
            s.solver.tolerance_m = tol;
            let (outputs, run_time_s) = timed(&s, fit, batch)?;
            Ok(ToleranceResult {
                tolerance_m: tol,
                max_slip_error_m: max_slip_error_m(&outputs, reference),
                peak_force_relative_error: (outputs.peak_coupler_force_n / reference.peak_coupler_force_n - 1.0).abs(),
                outputs,
                run_time_s,
            })
        })
        .collect()
}

/// The largest step whose slips are all within `tolerance_m` of the reference, with status ok,
/// such that every finer step tried is within it too.
pub fn largest_good_step(results: &[StepResult], tolerance_m: f64) -> Option<f64> {
    let mut sorted: Vec<&StepResult> = results.iter().collect();
    sorted.sort_by(|a, b| a.step_s.total_cmp(&b.step_s));
    let mut best = None;
    for r in sorted {
        if r.max_slip_error_m <= tolerance_m && r.outputs.status == Status::Ok {
            best = Some(r.step_s);
        } else {
            break;
        }
    }
    best
}

/// The table `convergence --out` writes: one row per run, RK4 steps first, then the adaptive
/// tolerances (`step_s` NaN on an adaptive row, `tolerance_m` NaN on an RK4 row).
pub fn table(c: &Convergence) -> Table {
    let (rk4, adaptive) = (&c.steps, &c.adaptive);
    let both = |r: fn(&StepResult) -> f64, a: fn(&ToleranceResult) -> f64| {
        Column::F64(rk4.iter().map(r).chain(adaptive.iter().map(a)).collect())
    };
    let mut t = Table::default();
    let methods = std::iter::repeat_n("rk4", rk4.len()).chain(std::iter::repeat_n("adaptive", adaptive.len()));
    t.push("method", Column::Str(methods.map(String::from).collect()));
    t.push("step_s", both(|r| r.step_s, |_| f64::NAN));
    t.push("tolerance_m", both(|_| f64::NAN, |a| a.tolerance_m));
    t.push("max_slip_error_m", both(|r| r.max_slip_error_m, |a| a.max_slip_error_m));
    t.push("peak_force_relative_error", both(|r| r.peak_force_relative_error, |a| a.peak_force_relative_error));
    let outputs: Vec<&CaseOutputs> =
        rk4.iter().map(|r| &r.outputs).chain(adaptive.iter().map(|a| &a.outputs)).collect();
    t.push("steps", Column::U64(outputs.iter().map(|o| o.steps).collect()));
    t.push("status", Column::Str(outputs.iter().map(|o| o.status.as_str().to_string()).collect()));
    t.push("run_time_s", both(|r| r.run_time_s, |a| a.run_time_s));
    t
}
