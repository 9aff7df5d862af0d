//! What a sweep's planned axis cache costs and saves per byte budget: the
//! axis runs integrated (misses), the most bytes it held and in how many
//! entries, and the sweep's wall time, on one thread in run order (the
//! records are the same at every budget; only the work changes):
//!
//!     cargo build --release -p pneuma-doe --example reuse_budget
//!     target/release/examples/reuse_budget studies/grid-6561.toml 2097152 1048576
use pneuma_doe::runner::{planned_cache, run_ordered_with};
use pneuma_doe::Study;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a study file, then byte budgets");
    let study = Study::from_file(std::path::Path::new(&path)).expect("a valid study");
    let runs = 1..study.run_count() + 1;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    for budget in args.map(|a| a.parse::<u64>().expect("a byte budget")) {
        pool.install(|| {
            let started = Instant::now();
            let cache = planned_cache(&study, runs.clone(), |r| study.run_spec(r), budget);
            let (mut most, mut entries) = (0, 0);
            let sink = |_| {
                let (n, bytes) = cache.held();
                if bytes > most {
                    (most, entries) = (bytes, n);
                }
                Ok::<(), ()>(())
            };
            run_ordered_with(
                &study,
                runs.clone(),
                |r| study.run_spec(r),
                Some(&cache),
                sink,
            )
            .expect("no sink error");
            let (hits, misses) = cache.counts();
            println!(
                "budget {budget:>9} B: {misses:>5} integrated, {hits:>5} reused, \
                 at most {most:>8} B in {entries:>3} entries, {:.3} s",
                started.elapsed().as_secs_f64()
            );
        });
    }
}
