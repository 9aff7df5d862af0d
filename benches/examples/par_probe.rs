//! Throughput of `simulate` over a study's parameter sets on 1 and 2
//! threads, without the runner: isolates the simulations' own scaling.
use pneuma_doe::study::Study;
use rayon::prelude::*;
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("study file");
    let study = Study::from_file(std::path::Path::new(&path)).unwrap();
    let params: Vec<_> = study
        .runs
        .iter()
        .map(|r| study.params(r, 0).unwrap())
        .collect();
    for threads in [1, 2, 1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let t0 = Instant::now();
        let n: usize = pool.install(|| {
            params
                .par_iter()
                .map(|p| pneuma_core::simulate(p).map(|r| r.stats.steps).unwrap_or(0))
                .sum()
        });
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "{threads} threads: {} runs in {dt:.3} s ({:.1} us/run), {n} steps",
            params.len(),
            1e6 * dt / params.len() as f64
        );
        let cols = pneuma_doe::runner::metric_columns();
        let t0 = Instant::now();
        let n: usize = pool.install(|| {
            study
                .runs
                .par_iter()
                .map(|r| pneuma_doe::runner::run_one(&study, r, &cols).sims.len())
                .sum()
        });
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "  run_one: {threads} threads: {n} runs in {dt:.3} s ({:.1} us/run)",
            1e6 * dt / n as f64
        );
    }
}
