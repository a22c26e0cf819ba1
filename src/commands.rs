//! The commands of the binary: each reads its inputs through the library, runs, and writes or
//! prints. Errors are `anyhow` here; the library's `InputError`s inside them give exit code 2.

use crate::progress::Progress;
use crate::{KernelArg, RareArgs, SampleArgs};
use anyhow::Context;
use railimpact::analysis::{convergence, evaluate_table, mc, options, paper, sensitivity};
use railimpact::io::case_file::read_cases;
use railimpact::io::trace::TraceRecorder;
use railimpact::io::{write_table, OutputDir};
use railimpact::kernel::{simulate_with, BatchOptions, Isa, Kernel, NoObserver};
use railimpact::study::{curves::KMH, gear_fit, load_study, setup, CaseTable};
use std::path::Path;
use std::time::Instant;

/// Writes one line to standard output; a reader that has gone away (`| head`) ends the program
/// quietly with success instead of a panic.
macro_rules! out {
    ($($t:tt)*) => { emit(&format!($($t)*), true) };
}

/// Like [`out!`] without the newline.
macro_rules! out_raw {
    ($($t:tt)*) => { emit(&format!($($t)*), false) };
}

fn emit(text: &str, newline: bool) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    let written = o.write_all(text.as_bytes()).and_then(|_| if newline { o.write_all(b"\n") } else { Ok(()) });
    if let Err(e) = written.and_then(|_| o.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
    }
}

fn input_error(arg: &str, reason: &str) -> anyhow::Error {
    railimpact::InputError::BadArgument { arg: arg.to_string(), reason: reason.to_string() }.into()
}

/// The shard K/M a scheduler gives this task through its environment (`--shard env`):
/// - a Slurm job array: K = `SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN + 1` of
///   M = `SLURM_ARRAY_TASK_COUNT`, whether the array starts at 0 or 1; the ids must be contiguous
///   (`SLURM_ARRAY_TASK_MAX − MIN + 1 = COUNT`, step 1), since shards are contiguous blocks;
/// - a Kubernetes Indexed Job: K = `JOB_COMPLETION_INDEX + 1` of M = `RAILIMPACT_SHARD_COUNT`
///   (Kubernetes exposes no count of its own: set it to the Job's `completions`).
fn shard_from_env(get: &dyn Fn(&str) -> Option<String>) -> Result<(usize, usize), String> {
    let num = |name: &str| -> Result<Option<u64>, String> {
        match get(name) {
            None => Ok(None),
            Some(v) => v.trim().parse::<u64>().map(Some).map_err(|_| format!("{name}={v} is not a whole number")),
        }
    };
    if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
        let min = num("SLURM_ARRAY_TASK_MIN")?.ok_or("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_MIN is not")?;
        let count =
            num("SLURM_ARRAY_TASK_COUNT")?.ok_or("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")?;
        if let Some(max) = num("SLURM_ARRAY_TASK_MAX")? {
            if max < min || max - min + 1 != count {
                return Err(format!("the array's task ids {min}..={max} are not {count} contiguous ids: give it as --array=A-B without steps or lists"));
            }
        }
        if num("SLURM_ARRAY_TASK_STEP")?.is_some_and(|s| s != 1) {
            return Err("the array has a step: shards need contiguous task ids (--array=A-B)".into());
        }
        if count == 0 || id < min || id - min >= count {
            return Err(format!("SLURM_ARRAY_TASK_ID={id} lies outside the array ({count} tasks from {min})"));
        }
        return Ok(((id - min + 1) as usize, count as usize));
    }
    if let Some(index) = num("JOB_COMPLETION_INDEX")? {
        let count = num("RAILIMPACT_SHARD_COUNT")?
            .ok_or("JOB_COMPLETION_INDEX is set but RAILIMPACT_SHARD_COUNT (the Job's completions) is not")?;
        if index >= count {
            return Err(format!("JOB_COMPLETION_INDEX={index} is not below RAILIMPACT_SHARD_COUNT={count}"));
        }
        return Ok(((index + 1) as usize, count as usize));
    }
    Err("no scheduler variables: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set".into())
}

pub fn run(a: &SampleArgs, shard: Option<&str>, target_cov: Option<f64>) -> anyhow::Result<()> {
    let study = load_study(&a.study, &a.set)?;
    let shard = match shard {
        None => None,
        Some("env") => Some(
            shard_from_env(&|name| std::env::var(name).ok()).map_err(|reason| input_error("--shard env", &reason))?,
        ),
        Some(text) => Some(options::parse_shard(text)?),
    };
    let mut opts = mc::McOptions {
        samples: a.samples,
        seed: a.seed,
        shard,
        target_cov,
        level: a.level,
        extra_thresholds: options::parse_thresholds(&a.threshold)?,
        batch: options::batch_with_threads(a.threads)?,
        checkpoint: None,
    };
    opts.check(&study)?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.study, "mc"));
    let tx = OutputDir::begin(&out)?;
    let checkpoint = railimpact::analysis::mc::checkpoint::folder_for(&out)?;
    opts.checkpoint = Some(checkpoint.clone());
    let bar = Progress::new(a.samples, a.quiet);
    let result = mc::run(&study, &opts, &|k| bar.inc(k))?;
    bar.finish();
    mc::write_run(tx, &result)?;
    railimpact::analysis::mc::checkpoint::remove(&checkpoint)?;
    if !a.quiet {
        let f = &result.facts;
        let fl = &result.extent.flags;
        if fl.loop_speed_extrapolated + fl.gear_solid > 0 {
            eprintln!(
                "note: {} cases lie outside the tested loops (nearest loop used), {} closed a gear solid: see summary.md",
                fl.loop_speed_extrapolated, fl.gear_solid
            );
        }
        eprintln!(
            "{} cases in {:.2} s: {:.1} cases/s, {:.3e} case-steps/s; wrote {}/{{cases,exceedance,fragility}}.parquet, run.json, summary.md",
            result.rows(),
            f.wall_time_s,
            result.rows() as f64 / f.wall_time_s,
            f.case_steps as f64 / f.wall_time_s,
            out.display()
        );
    }
    Ok(())
}

fn default_out(study: &Path, folder: &str) -> std::path::PathBuf {
    let stem = study.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into());
    std::path::PathBuf::from("results").join(folder).join(stem)
}

pub fn sensitivity(a: &SampleArgs, bootstrap: usize) -> anyhow::Result<()> {
    let study = load_study(&a.study, &a.set)?;
    let opts = sensitivity::SensOptions {
        samples: a.samples,
        seed: a.seed,
        bootstrap,
        level: a.level,
        extra_thresholds: options::parse_thresholds(&a.threshold)?,
        batch: options::batch_with_threads(a.threads)?,
    };
    opts.check(&study)?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.study, "sensitivity"));
    let tx = OutputDir::begin(&out)?;
    let bar = Progress::new(a.samples * (study.random.len() + 2), a.quiet);
    let result = sensitivity::run(&study, &opts, &|k| bar.inc(k))?;
    bar.finish();
    sensitivity::write_report(tx, &result)?;
    if !a.quiet {
        eprintln!(
            "{} runs in {:.2} s ({:.3e} case-steps/s); wrote {}/sobol.parquet, regression.parquet, report.md, sobol.svg",
            result.runs,
            result.wall_time_s,
            result.case_steps as f64 / result.wall_time_s,
            out.display()
        );
    }
    Ok(())
}

pub fn rare(a: &RareArgs) -> anyhow::Result<()> {
    use railimpact::analysis::rare;
    let study = load_study(&a.study, &a.set)?;
    let opts = rare::RareOptions {
        quantity: a.quantity.clone(),
        threshold: a.threshold,
        seed: a.seed,
        per_level: a.per_level,
        p0: a.p0,
        level: a.level,
        max_levels: a.max_levels,
        max_undecided_share: a.max_undecided_share,
        batch: options::batch_with_threads(a.threads)?,
        rail_test: a.rail_test.then(railimpact::analysis::rail_test::TestOptions::default),
    };
    opts.check(&study)?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.study, "rare"));
    let tx = OutputDir::begin(&out)?;
    let bar = Progress::open_ended(a.quiet);
    let result = rare::run(&study, &opts, &|k| bar.inc(k))?;
    bar.finish();
    let mut command =
        format!(
        "railimpact rare {} --quantity {} --threshold {} --seed {} --per-level {} --p0 {} --level {} --max-levels {}",
        a.study.display(), a.quantity, a.threshold, a.seed, a.per_level, a.p0, a.level, a.max_levels
    );
    if a.max_undecided_share != rare::MAX_UNDECIDED_SHARE {
        command.push_str(&format!(" --max-undecided-share {}", a.max_undecided_share));
    }
    for s in &a.set {
        command.push_str(&format!(" --set '{s}'"));
    }
    command.push_str(&format!(" --out {}", out.display()));
    rare::write_rare(tx, &result, &command)?;
    if !a.quiet {
        let f = &result.facts;
        eprintln!(
            "P({} > {}) = {:.4e} (CoV {:.3}, {:.0} % interval [{:.4e}, {:.4e}]) from {} model runs in {:.1} s; wrote {}/{{rare.json,levels.parquet,tail.parquet,report.md,tail.svg}}",
            f.quantity, f.final_threshold, f.probability, f.cov, 100.0 * f.level, f.ci_low, f.ci_high, f.model_runs, f.wall_time_s, out.display()
        );
    }
    Ok(())
}

pub fn merge(dirs: &[std::path::PathBuf], out: &Path) -> anyhow::Result<()> {
    let tx = OutputDir::begin(out)?;
    let refs: Vec<&Path> = dirs.iter().map(|d| d.as_path()).collect();
    if dirs[0].join("rail_test.json").is_file() {
        use railimpact::analysis::rail_test::{merge, sampled_output};
        let run = merge::merge(&refs)?;
        let shown: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        let command = format!("railimpact merge {} --out {}", shown.join(" "), out.display());
        let sum = sampled_output::write(tx, &run, &command)?;
        eprintln!(
            "merged {} rail-test shards, {} samples (P(pass) = {:.4}), into {}",
            dirs.len(),
            sum.n,
            sum.pass.p,
            out.display()
        );
        return Ok(());
    }
    let merged = mc::merge(&refs)?;
    mc::write_run(tx, &merged)?;
    eprintln!("merged {} shards, {} cases, into {}", dirs.len(), merged.rows(), out.display());
    Ok(())
}

pub fn compare(dirs: &[std::path::PathBuf], quantity: &str, out: &Path, unpaired: bool) -> anyhow::Result<()> {
    use railimpact::analysis::compare::{read_method, write_comparison};
    use railimpact::analysis::pairing::check_pairing;
    let tx = OutputDir::begin(out)?;
    let methods = dirs.iter().map(|d| read_method(d, quantity)).collect::<Result<Vec<_>, _>>()?;
    let pairing = check_pairing(&methods, unpaired)?;
    let shown: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    let flag = if unpaired { " --unpaired" } else { "" };
    let command = format!("railimpact compare {} --quantity {quantity} --out {}{flag}", shown.join(" "), out.display());
    write_comparison(tx, &methods, quantity, &command, &pairing)?;
    eprintln!(
        "compared {} runs; wrote {}/comparison.md, comparison.svg, comparison.parquet, curves.parquet",
        methods.len(),
        out.display()
    );
    Ok(())
}

pub fn simulate(path: &Path, set: &[String], trace: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let study = load_study(path, set)?;
    if let Some(file) = trace {
        railimpact::io::check_writable_file(file)?;
    }
    let fit = gear_fit(&study)?;
    let s = setup(&study, &fit);
    let outputs = match trace {
        Some(file) => {
            let sv = &study.solver;
            let mut rec = TraceRecorder::new(&s.topology, sv.step_s, sv.output_interval_s, sv.t_end_s);
            let (outputs, _) = simulate_with(&s, &mut rec);
            write_table(file, &rec.into_table()).context("writing the trace")?;
            outputs
        }
        None => simulate_with(&s, &mut NoObserver).0,
    };
    let cols = outputs.numeric_columns(&s.topology);
    if json {
        let mut m = serde_json::Map::new();
        for (k, v) in &cols {
            let n = serde_json::Number::from_f64(*v).map_or(serde_json::Value::Null, serde_json::Value::Number);
            m.insert(k.clone(), n);
        }
        m.insert("status".into(), outputs.status.as_str().into());
        out!("{}", serde_json::Value::Object(m));
        return Ok(());
    }
    let title = if study.title.is_empty() { String::new() } else { format!(" ({})", study.title) };
    out!("study: {}{title}", study.file);
    out!(
        "impact speed {:.3} km/h; draft-gear loop at {:.3} km/h (tested {:.1}-{:.1} km/h); \
         fit residual <= {:.4} % of loop peak force",
        study.closing_speed_m_s() / KMH,
        s.loop_speed_m_s / KMH,
        fit.speed_min_m_s / KMH,
        fit.speed_max_m_s / KMH,
        100.0 * fit.worst_relative_residual()
    );
    if outputs.loop_speed_extrapolated {
        out!("note: the impact speed lies outside the tested loops; the nearest tested loop was used (extrapolated)");
    }
    if outputs.step_collapsed {
        out!("note: the adaptive step fell below its floor of 1e-10 s: the error test could not be met (status unstable)");
    }
    if outputs.gear_solid {
        out!("note: a draft gear closed past its solid travel; the solid stiffness carried the rest (gear_solid)");
    }
    let width = cols.iter().map(|(k, _)| k.len()).max().unwrap_or(6);
    for (k, v) in &cols {
        out!("{k:<width$}  {v:.6e}");
    }
    out!("{:<width$}  {}", "status", outputs.status.as_str());
    Ok(())
}

pub fn paper(out: &Path, studies: &Path, threads: Option<usize>) -> anyhow::Result<()> {
    options::check_threads(threads)?;
    let cases = paper::load_cases(studies)?;
    let tx = OutputDir::begin(out)?;
    let rows = paper::run(&cases, &options::batch_with_threads(threads)?)?;
    paper::write_outputs(tx, &cases, &rows)?;
    out_raw!("{}", paper::markdown(&rows));
    out!(
        "wrote {}: paper_cases.csv, paper_cases.parquet, paper_cases.md, gear_fit_residuals.csv, figure6-9 SVGs",
        out.display()
    );
    Ok(())
}

pub fn rail_test(a: &crate::RailTestArgs) -> anyhow::Result<()> {
    use railimpact::analysis::rail_test::{self as rt, Mode, Speeds, TestOptions};
    let study = load_study(a.study, a.set)?;
    let mode = if a.independent { Mode::Independent } else { Mode::Sequence };
    let speeds = match a.speeds {
        crate::SpeedsArg::Nominal => vec![Speeds::Nominal],
        crate::SpeedsArg::Upper => vec![Speeds::Upper],
        crate::SpeedsArg::Both => vec![Speeds::Nominal, Speeds::Upper],
    };
    if a.samples.is_some() || a.seed.is_some() || a.shard.is_some() {
        return rail_test_sampled(a, &study, mode, &speeds);
    }
    let out = a.out;
    if let Some(file) = out {
        railimpact::io::check_writable_file(file)?;
    }
    let fit = gear_fit(&study)?;
    let mut md = String::new();
    for s in speeds {
        let opts = TestOptions { speeds: s, mode };
        let impacts = rt::run(&study, &fit, &opts);
        md.push_str(&rt::report(&study, &impacts, &opts));
        md.push('\n');
    }
    out_raw!("{md}");
    if let Some(file) = out {
        let marked = format!("{md}\n{}\n", railimpact::io::output::MARKDOWN_MARK);
        railimpact::io::write_atomic(file, marked.as_bytes())?;
        out!("wrote {}", file.display());
    }
    Ok(())
}

/// `rail-test --samples N --seed S`: P(pass) over the study's random inputs, into a folder.
fn rail_test_sampled(
    a: &crate::RailTestArgs,
    study: &railimpact::study::Study,
    mode: railimpact::analysis::rail_test::Mode,
    speeds: &[railimpact::analysis::rail_test::Speeds],
) -> anyhow::Result<()> {
    use railimpact::analysis::rail_test::{sampled, sampled_output, TestOptions};
    let (Some(samples), Some(seed)) = (a.samples, a.seed) else {
        return Err(input_error("--samples/--seed", "rail-test samples with both --samples N and --seed S"));
    };
    let shard = a.shard.map(options::parse_shard).transpose()?;
    let out = a.out.map(Path::to_path_buf).unwrap_or_else(|| default_out(a.study, "rail_test"));
    let batch = options::batch_with_threads(a.threads)?;
    let each_speed: Vec<sampled::SampledOptions> = speeds
        .iter()
        .map(|&s| sampled::SampledOptions {
            samples,
            seed,
            shard,
            level: a.level,
            batch: batch.clone(),
            test: TestOptions { speeds: s, mode },
        })
        .collect();
    for opts in &each_speed {
        opts.check(study)?;
    }
    for opts in each_speed {
        let s = opts.test.speeds;
        let dir = if speeds.len() > 1 { out.join(s.as_str()) } else { out.clone() };
        let tx = OutputDir::begin(&dir)?;
        let bar = Progress::new(samples, a.quiet);
        let run = sampled::run(study, &opts, &|k| bar.inc(k))?;
        bar.finish();
        let command = std::env::args().collect::<Vec<_>>().join(" ");
        let sum = sampled_output::write(tx, &run, &command)?;
        out!(
            "{} ({}): P(pass) = {:.4} [{:.4}, {:.4}] over {} samples; wrote {}",
            study.title,
            s.as_str(),
            sum.pass.p,
            sum.pass.ci.0,
            sum.pass.ci.1,
            sum.n,
            dir.display()
        );
    }
    Ok(())
}

pub fn gears(path: &Path, set: &[String], library: &[std::path::PathBuf], out: &Path) -> anyhow::Result<()> {
    use railimpact::analysis::gears;
    let study = load_study(path, set)?;
    let tx = OutputDir::begin(out)?;
    let fit = gear_fit(&study)?;
    let mut entries = vec![(study.draft_gear.curves_path.display().to_string(), study.draft_gear.loops.clone())];
    for file in library {
        entries.push((file.display().to_string(), railimpact::study::curves::read_curves(file)?));
    }
    let loo = gears::leave_one_out(&study)?;
    let impacts = gears::test_speed_impacts(&study, &entries)?;
    let report = gears::markdown(&study, &fit, &loo, &impacts);
    gears::write_outputs(tx, &report, &loo, &impacts)?;
    out_raw!("{report}");
    out!("wrote {}: gears.md, leave_one_out.csv, test_speeds.csv", out.display());
    Ok(())
}

pub fn params(path: &Path, set: &[String], json: bool) -> anyhow::Result<()> {
    let study = load_study(path, set)?;
    let params = study.params();
    if json {
        let v: Vec<serde_json::Value> =
            params.iter().map(|p| serde_json::json!({ "name": p.name, "value": p.value, "unit": p.unit })).collect();
        out!("{}", serde_json::Value::Array(v));
    } else {
        let width = params.iter().map(|p| p.name.len()).max().unwrap_or(4);
        for p in &params {
            out!("{:<width$}  {:<14}  {}", p.name, format!("{}", p.value), p.unit);
        }
    }
    Ok(())
}

pub fn eval(
    path: &Path,
    cases: &Path,
    out: &Path,
    set: &[String],
    kernel: KernelArg,
    threads: Option<usize>,
    quiet: bool,
) -> anyhow::Result<()> {
    let study = load_study(path, set)?;
    let (names, columns) = read_cases(cases)?;
    let table = CaseTable::new(&study, names, columns, &cases.display().to_string())?;
    options::check_threads(threads)?;
    railimpact::io::check_writable_file(out)?;
    let fit = gear_fit(&study)?;
    let n = table.len();
    let bar = Progress::new(n, quiet);
    let opts = BatchOptions {
        kernel: match kernel {
            KernelArg::Lanes => Kernel::Lanes,
            KernelArg::Scalar => Kernel::Scalar,
        },
        ..BatchOptions::with_threads(threads)?
    };
    let started = Instant::now();
    let ev = evaluate_table(&study, &fit, &table, &opts, &|k| bar.inc(k))?;
    let seconds = started.elapsed().as_secs_f64();
    bar.finish();
    // The output columns and their Parquet encoding run on the batch's workers (`perf` of a short
    // 2-thread eval: the main thread's share of the samples fell from 37 % to 16 % with this and
    // the unfreed outputs below).
    opts.install(|| -> anyhow::Result<()> {
        write_table(out, &ev.table(Vec::new(), &table))?;
        Ok(())
    })?;
    let (steps, not_ok) = (ev.steps(), ev.not_ok());
    // The process ends after this command: its memory goes back at once, so the per-case outputs
    // (a dozen vectors each) are not freed one by one (`free` was about a tenth of the profile of
    // an eval of 1e5 cases with a short end time, most of it these).
    std::mem::forget(ev);
    if !quiet {
        eprintln!(
            "{n} cases ({not_ok} not ok) in {seconds:.3} s: {:.1} cases/s, {:.3e} case-steps/s ({} kernel, {}); wrote {}",
            n as f64 / seconds,
            steps as f64 / seconds,
            match kernel {
                KernelArg::Lanes => "lanes",
                KernelArg::Scalar => "scalar",
            },
            Isa::detect().as_str(),
            out.display()
        );
    }
    Ok(())
}

pub fn convergence(
    path: &Path,
    set: &[String],
    reference_step_s: f64,
    tolerance_mm: f64,
    out: Option<&Path>,
    threads: Option<usize>,
) -> anyhow::Result<()> {
    let study = load_study(path, set)?;
    convergence::check_args(&study, reference_step_s, tolerance_mm)?;
    options::check_threads(threads)?;
    if let Some(file) = out {
        railimpact::io::check_writable_file(file)?;
    }
    let c = convergence::run(&study, reference_step_s, tolerance_mm, &options::batch_with_threads(threads)?)?;
    out!(
        "reference h = {reference_step_s:e} s: status {}, slips {:?} m",
        c.reference.status.as_str(),
        c.reference.slip_lading_m
    );
    out!("RK4:");
    out!(
        "{:>10}  {:>16}  {:>14}  {:>12}  {:>10}  status",
        "step_s",
        "max_slip_err_mm",
        "peak_force_err_%",
        "steps",
        "run_s"
    );
    for r in &c.steps {
        out!(
            "{:>10.2e}  {:>16.6}  {:>14.4}  {:>12}  {:>10.4}  {}",
            r.step_s,
            1e3 * r.max_slip_error_m,
            100.0 * r.peak_force_relative_error,
            r.outputs.steps,
            r.run_time_s,
            r.outputs.status.as_str()
        );
    }
    match c.largest_good_step_s {
        Some(h) => {
            out!("largest h with every slip within {tolerance_mm} mm of the reference: {h:e} s")
        }
        None => {
            out!("no step tried keeps every slip within {tolerance_mm} mm of the reference")
        }
    }
    out!("adaptive (solver.method = \"adaptive\"):");
    out!(
        "{:>11}  {:>16}  {:>14}  {:>12}  {:>10}  status",
        "tolerance_m",
        "max_slip_err_mm",
        "peak_force_err_%",
        "steps",
        "run_s"
    );
    for r in &c.adaptive {
        out!(
            "{:>11.1e}  {:>16.6}  {:>14.4}  {:>12}  {:>10.4}  {}",
            r.tolerance_m,
            1e3 * r.max_slip_error_m,
            100.0 * r.peak_force_relative_error,
            r.outputs.steps,
            r.run_time_s,
            r.outputs.status.as_str()
        );
    }
    if let Some(file) = out {
        write_table(file, &convergence::table(&c))?;
    }
    Ok(())
}
