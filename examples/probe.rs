use railimpact::fit::GearFit;
use railimpact::kernel::{evaluate, BatchOptions, Kernel};
use railimpact::sampling::CaseTable;
use railimpact::study::load_study;
use std::path::Path;
fn main() {
    let kernel = if std::env::args().nth(1).as_deref() == Some("scalar") {
        Kernel::Scalar
    } else {
        Kernel::Lanes
    };
    let s = load_study(Path::new("studies/paper_case1.toml"), &[]).unwrap();
    let fit = GearFit::fit(&s.draft_gear.loops, "x").unwrap();
    let n = 256;
    let v: Vec<f64> = (0..n).map(|i| 4.0 + 5.0 * i as f64 / n as f64).collect();
    let t = CaseTable::new(&s, vec!["striking_car.speed_kmh".into()], vec![v], "p").unwrap();
    let t0 = std::time::Instant::now();
    let out = evaluate(
        n,
        |i| t.setup(&s, &fit, i),
        |i| t.columns[0][i],
        &BatchOptions {
            kernel,
            threads: Some(1),
            ..Default::default()
        },
        |_| {},
    );
    let steps: u64 = out.iter().map(|o| o.steps).sum();
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "{:?}: {} case-steps in {dt:.3} s = {:.3e}/s",
        kernel,
        steps,
        steps as f64 / dt
    );
}
