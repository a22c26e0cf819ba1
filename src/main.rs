//! The `railimpact` command line: parse, call the library, print, set the exit code
//! (0 success, 2 bad input, 1 any other failure).

use anyhow::Context;
use clap::{Parser, Subcommand};
use railimpact::fit::GearFit;
use railimpact::io::trace::TraceRecorder;
use railimpact::io::write_table;
use railimpact::kernel::{setup, simulate_with, NoObserver};
use railimpact::study::{curves::KMH, load_study};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "railimpact",
    version,
    about = "Freight car-to-car end impact: lading slip under hysteretic draft gears"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one case at the study's nominal values and print its per-case outputs.
    Simulate {
        /// The study file (TOML).
        study: PathBuf,
        /// Override a parameter by its dotted name, e.g. --set striking_car.speed_kmh=7.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Write the time history to FILE (.parquet, or CSV otherwise).
        #[arg(long, value_name = "FILE")]
        trace: Option<PathBuf>,
        /// Print the outputs as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Reproduce the seed paper's Table 1 cases at 5-8 km/h (Figures 6-9).
    Paper {
        /// Output folder.
        #[arg(long, default_value = "results/paper")]
        out: PathBuf,
        /// Folder holding paper_case1.toml, paper_case2.toml, paper_case3.toml.
        #[arg(long, default_value = "studies")]
        studies: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let input = e
                .downcast_ref::<railimpact::Error>()
                .is_some_and(railimpact::Error::is_input)
                || e.downcast_ref::<railimpact::InputError>().is_some();
            eprintln!("error: {}", e.to_string().replace('\n', " "));
            if input {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate {
            study,
            set,
            trace,
            json,
        } => simulate_cmd(&study, &set, trace.as_deref(), json),
        Command::Paper { out, studies } => paper_cmd(&out, &studies),
    }
}

fn simulate_cmd(
    path: &std::path::Path,
    set: &[String],
    trace: Option<&std::path::Path>,
    json: bool,
) -> anyhow::Result<()> {
    let study = load_study(path, set)?;
    let gear = &study.draft_gear;
    let fit = GearFit::fit(&gear.loops, &gear.curves_path.display().to_string())?;
    let s = setup(&study, &fit);
    let (outputs, _) = match trace {
        Some(_) => {
            let mut rec = TraceRecorder::new(
                &s.topology,
                study.solver.step_s,
                study.solver.output_interval_s,
                study.solver.t_end_s,
            );
            let r = simulate_with(&s, &mut rec);
            let file = trace.expect("matched Some");
            write_table(file, &rec.into_table())
                .with_context(|| "writing the trace".to_string())?;
            r
        }
        None => simulate_with(&s, &mut NoObserver),
    };
    let cols = outputs.numeric_columns();
    if json {
        let mut m = serde_json::Map::new();
        for (k, v) in &cols {
            m.insert(
                k.clone(),
                serde_json::Number::from_f64(*v)
                    .map_or(serde_json::Value::Null, serde_json::Value::Number),
            );
        }
        m.insert("status".into(), outputs.status.as_str().into());
        println!("{}", serde_json::Value::Object(m));
    } else {
        println!(
            "study: {}{}",
            study.file,
            if study.title.is_empty() {
                String::new()
            } else {
                format!(" ({})", study.title)
            }
        );
        println!(
            "impact speed: {:.3} km/h; draft-gear loop at {:.3} km/h (tested {:.1}-{:.1} km/h); fit residual <= {:.2} % of loop peak",
            (study.striking_car.speed_m_s - study.struck_car.speed_m_s) / KMH,
            s.loop_speed_m_s / KMH,
            fit.speed_min_m_s / KMH,
            fit.speed_max_m_s / KMH,
            100.0 * fit.worst_relative_residual()
        );
        let width = cols.iter().map(|(k, _)| k.len()).max().unwrap_or(6).max(6);
        for (k, v) in &cols {
            println!("{k:<width$}  {v:.6e}");
        }
        println!("{:<width$}  {}", "status", outputs.status.as_str());
    }
    Ok(())
}

fn paper_cmd(out: &std::path::Path, studies: &std::path::Path) -> anyhow::Result<()> {
    let cases = railimpact::paper::load_cases(studies)?;
    let rows = railimpact::paper::run(&cases)?;
    railimpact::paper::write_outputs(out, &cases, &rows)?;
    print!("{}", railimpact::paper::markdown(&rows));
    println!("wrote {}/paper_cases.csv, paper_cases.parquet, paper_cases.md, gear_fit_residuals.csv, figure6-9 SVGs", out.display());
    Ok(())
}
