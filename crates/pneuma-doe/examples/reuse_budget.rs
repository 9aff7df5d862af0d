//! What a sweep's planned axis cache costs and saves per byte budget: the
//! axis runs integrated (misses), the most bytes it held and in how many
//! entries, and the sweep's wall time, on one thread, in run order and in
//! the order a sweep with reuse runs by (`runner::scheduled_cache`; the
//! records are the same at every budget and in both orders; only the work
//! and the bytes held change):
//!
//!     cargo build --release -p pneuma-doe --example reuse_budget
//!     target/release/examples/reuse_budget studies/grid-6561.toml 2097152 1048576
use pneuma_core::simulate::AxisCache;
use pneuma_doe::runner::{
    planned_cache, run_ordered_with, run_scheduled, scheduled_cache, RunRecord,
};
use pneuma_doe::Study;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a study file, then byte budgets");
    let study = Study::from_file(std::path::Path::new(&path)).expect("a valid study");
    let runs = 1..study.run_count() + 1;
    let spec_of = |r| study.run_spec(r);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    for budget in args.map(|a| a.parse::<u64>().expect("a byte budget")) {
        pool.install(|| {
            let started = Instant::now();
            let cache = planned_cache(&study, runs.clone(), spec_of, budget);
            let most = watch(&cache, |sink| {
                run_ordered_with(&study, runs.clone(), spec_of, Some(&cache), sink)
            });
            report("run order", budget, &cache, most, started);
            let started = Instant::now();
            let (cache, schedule) = scheduled_cache(&study, runs.clone(), &spec_of, budget);
            let most = watch(&cache, |sink| {
                run_scheduled(&study, runs.clone(), &schedule, spec_of, &cache, sink)
            });
            report("sweep order", budget, &cache, most, started);
        });
    }
}

/// The most bytes `cache` held after a record, and its entries then, as
/// `run` delivers the records.
fn watch(
    cache: &AxisCache,
    run: impl FnOnce(&mut dyn FnMut(RunRecord) -> Result<(), ()>) -> Result<(), ()>,
) -> (usize, usize) {
    let (mut most, mut entries) = (0, 0);
    run(&mut |_| {
        let (n, bytes) = cache.held();
        if bytes > most {
            (most, entries) = (bytes, n);
        }
        Ok(())
    })
    .expect("no sink error");
    (most, entries)
}

fn report(order: &str, budget: u64, cache: &AxisCache, most: (usize, usize), started: Instant) {
    let (hits, misses) = cache.counts();
    println!(
        "{order:>11}, budget {budget:>9} B: {misses:>5} integrated, {hits:>5} reused, \
         at most {:>8} B in {:>3} entries, {:.3} s",
        most.0,
        most.1,
        started.elapsed().as_secs_f64()
    );
}
