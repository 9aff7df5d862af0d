//! Times the phases of a sweep outside the simulations: loading and
//! validating a study, building every run's parameters, and the per-run
//! metric records. `cargo run --release -p pneuma-bench --example study_load -- studies/grid-6561.toml`
use pneuma_doe::study::Study;
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("study file");
    let t0 = Instant::now();
    let study = Study::from_file(std::path::Path::new(&path)).unwrap();
    let load = t0.elapsed();
    let t0 = Instant::now();
    for r in &study.runs {
        std::hint::black_box(study.params(r, 0).unwrap());
    }
    let params = t0.elapsed();
    let p = study.params(&study.runs[0], 0).unwrap();
    let run = pneuma_core::simulate(&p).unwrap();
    let cols = pneuma_doe::runner::metric_columns();
    let t0 = Instant::now();
    for _ in 0..1000 {
        for c in &cols {
            std::hint::black_box(pneuma_doe::study::metric_value(&run.metrics, c));
        }
    }
    let metrics = t0.elapsed() / 1000;
    println!(
        "{} runs: from_file {:.3} s; params() for all runs {:.3} s ({:.1} us/run); metric_value for {} columns {:.1} us/run",
        study.runs.len(),
        load.as_secs_f64(),
        params.as_secs_f64(),
        1e6 * params.as_secs_f64() / study.runs.len() as f64,
        cols.len(),
        1e6 * metrics.as_secs_f64()
    );
}
