//! Wall time of each phase of a sweep: load and validate the study, the
//! simulations (run_ordered on a pool of `threads`), and `finish` (analysis,
//! confirmation run, report data).
//! `cargo run --release -p pneuma-bench --example sweep_phases -- studies/grid-6561.toml 2`
use pneuma_doe::runner::run_ordered;
use pneuma_doe::study::Study;
use pneuma_doe::sweep::finish;
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("study file");
    let threads: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let t0 = Instant::now();
    let study = Study::from_file(std::path::Path::new(&path)).unwrap();
    let load = t0.elapsed().as_secs_f64();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let todo: Vec<_> = study.runs.iter().collect();
    let t0 = Instant::now();
    let mut records = Vec::with_capacity(todo.len());
    pool.install(|| {
        run_ordered(&study, &todo, |r| -> Result<(), ()> {
            records.push(r);
            Ok(())
        })
        .unwrap()
    });
    let sims = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let result = pool.install(|| finish(&study, records, 0, false).unwrap());
    let fin = t0.elapsed().as_secs_f64();
    println!(
        "{}: {} runs, {threads} threads: load {load:.3} s, simulations {sims:.3} s ({:.1} us/run), finish {fin:.3} s",
        study.name(),
        result.runs,
        1e6 * sims / result.runs as f64
    );
}
