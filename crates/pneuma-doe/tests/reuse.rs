//! Sweep-level reuse of identical axis runs gives the same bytes as
//! simulating every design in full, whatever the thread count; and an axis
//! that depends on a parameter (as the model says, not its name) is not
//! shared across different values of it.

use pneuma_core::ode::Isa;
use pneuma_core::simulate::{AxisCache, AxisJob};
use pneuma_core::{model::uncoupled_axes, Params};
use pneuma_doe::runner::{
    planned_cache, run_ordered_lanes, run_ordered_with, run_scheduled, scheduled_cache, RunRecord,
};
use pneuma_doe::study::Study;
use std::path::Path;

mod common;
use common::{runs_csv, STUDIES};

#[test]
fn runs_csv_is_the_same_with_reuse_on_and_off_at_1_and_2_threads() {
    let path = Path::new(STUDIES).join("grid-729.toml");
    let study = Study::from_file(&path).expect("grid-729");
    let full = runs_csv(&study, 1, false, false);
    assert_eq!(full.iter().filter(|&&b| b == b'\n').count(), 730);
    for threads in [1, 2] {
        assert!(
            runs_csv(&study, threads, true, false) == full,
            "reuse, {threads} threads"
        );
    }
    assert!(
        runs_csv(&study, 2, false, false) == full,
        "no reuse, 2 threads"
    );
}

/// Every record of the study, through a cache of `budget` bytes (None: no
/// cache), and the cache's (hits, misses).
fn records(study: &Study, budget: Option<u64>, threads: usize) -> (Vec<RunRecord>, (u64, u64)) {
    records_on(study, budget, threads, None)
}

/// [`records`] with the runs batched on the SIMD lanes of `lanes`.
fn records_on(
    study: &Study,
    budget: Option<u64>,
    threads: usize,
    lanes: Option<Isa>,
) -> (Vec<RunRecord>, (u64, u64)) {
    let cache = budget.map(AxisCache::new);
    let out = records_with(study, cache.as_ref(), threads, lanes);
    (out, cache.map_or((0, 0), |c| c.counts()))
}

/// Every record of the study through `cache`, on the lanes of `lanes`.
fn records_with(
    study: &Study,
    cache: Option<&AxisCache>,
    threads: usize,
    lanes: Option<Isa>,
) -> Vec<RunRecord> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut out = Vec::new();
    let runs = 1..study.run_count() + 1;
    let sink = |rec| {
        out.push(rec);
        Ok::<(), ()>(())
    };
    pool.install(|| match lanes {
        None => run_ordered_with(study, runs, |r| study.run_spec(r), cache, sink),
        Some(isa) => run_ordered_lanes(study, runs, |r| study.run_spec(r), cache, isa, sink),
    })
    .unwrap();
    out
}

#[test]
fn a_small_cache_evicts_and_still_gives_the_same_records() {
    let path = Path::new(STUDIES).join("grid-729.toml");
    let study = Study::from_file(&path).expect("grid-729");
    let (full, _) = records(&study, None, 1);
    // 729 designs: 27 distinct axes A (P1, P2, PsA) and 27 B (P3, P4, PsB).
    // On one thread every distinct axis is integrated exactly once.
    let (one, (hits, misses)) = records(&study, Some(64 << 20), 1);
    assert!(one == full);
    assert_eq!(misses, 54, "{misses} misses");
    assert_eq!(hits + misses, 2 * 729);
    // On two, both workers may meet a new axis at once and both integrate
    // it: at most twice per axis, and the same records.
    let (all, (hits, misses)) = records(&study, Some(64 << 20), 2);
    assert!(all == full);
    assert!((54..=108).contains(&misses), "{misses} misses");
    assert_eq!(hits + misses, 2 * 729);
    // On the lanes too, a batch looks every axis up once and stores each
    // new one once.
    let (lanes, (hits, misses)) = records_on(&study, Some(64 << 20), 1, Some(Isa::preferred()));
    assert!(lanes == full);
    assert_eq!(misses, 54, "{misses} misses on the lanes");
    assert!(hits <= 2 * 729 - 54, "{hits} hits on the lanes");
    // 50 kB holds a few axis runs (packed, as every entry of a cache
    // without a plan): many are integrated again.
    let (small, (_, misses)) = records(&study, Some(50_000), 2);
    assert!(small == full);
    assert!(misses > 200, "{misses} misses");
}

/// The job of axis `k` (0 = A) of `p`.
fn job(p: &Params, k: usize) -> AxisJob {
    let (axis, mass) = uncoupled_axes(p).expect("uncoupled")[k].clone();
    AxisJob::new(p, axis, mass)
}

#[test]
fn an_axis_job_holds_what_the_model_makes_the_axis_depend_on() {
    let base = Params::default();
    let changed = |f: &dyn Fn(&mut Params)| {
        let mut p = base.clone();
        f(&mut p);
        [job(&p, 0) != job(&base, 0), job(&p, 1) != job(&base, 1)]
    };
    // B's own valve and gain leave axis A alone, and vice versa.
    assert_eq!(changed(&|p| p.cylinder_b.gain = 7.0), [false, true]);
    assert_eq!(
        changed(&|p| p.cylinder_a.supply_pressure = 8e5),
        [true, false]
    );
    // B's piston and barrel masses enter A's moving mass (paper eq. 5),
    // though their names say "b".
    assert_eq!(changed(&|p| p.cylinder_b.piston_mass *= 2.0), [true, true]);
    assert_eq!(changed(&|p| p.barrel_mass_b *= 2.0), [true, false]);
    // Shared settings reach both.
    assert_eq!(changed(&|p| p.load_mass = 9.0), [true, true]);
    assert_eq!(changed(&|p| p.simulation.rtol = 1e-7), [true, true]);
    assert_eq!(changed(&|p| p.simulation.t_end = 2.0), [true, true]);
    assert_eq!(changed(&|p| p.gas.temperature = 300.0), [true, true]);
}

#[test]
fn a_planned_cache_keeps_what_comes_back_soonest_and_ends_empty() {
    let path = Path::new(STUDIES).join("grid-729.toml");
    let study = Study::from_file(&path).expect("grid-729");
    let (full, _) = records(&study, None, 1);
    let runs = 1..study.run_count() + 1;
    let (_, (_, lru_misses)) = records(&study, Some(100_000), 1);
    for lanes in [None, Some(Isa::preferred())] {
        let cache = planned_cache(&study, runs.clone(), |r| study.run_spec(r), 100_000);
        let planned = records_with(&study, Some(&cache), 1, lanes);
        assert!(planned == full, "lanes {lanes:?}");
        let (hits, misses) = cache.counts();
        // The same 100 kB, told the order: fewer integrations than by
        // recency (164 planned on one thread with 48-byte steps), and at
        // least one per distinct axis.
        assert!(
            misses >= 54 && 4 * misses < 3 * lru_misses,
            "{misses} misses planned, {lru_misses} lru, lanes {lanes:?}"
        );
        if lanes.is_none() {
            assert_eq!(hits + misses, 2 * 729);
        }
        // Each entry went at its last use.
        assert_eq!(cache.held(), (0, 0), "lanes {lanes:?}");
    }
}

/// The most bytes `cache` held when a record was delivered, and the
/// records, of `run` on `threads` threads.
fn held_while(
    cache: &AxisCache,
    threads: usize,
    run: impl FnOnce(&mut dyn FnMut(RunRecord) -> Result<(), ()>) -> Result<(), ()> + Send,
) -> (usize, Vec<RunRecord>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut most = 0;
    let mut out = Vec::new();
    pool.install(|| {
        run(&mut |rec| {
            most = most.max(cache.held().1);
            out.push(rec);
            Ok(())
        })
    })
    .unwrap();
    (most, out)
}

#[test]
fn the_sweep_order_holds_fewer_axis_runs_for_the_same_records() {
    let path = Path::new(STUDIES).join("grid-729.toml");
    let study = Study::from_file(&path).expect("grid-729");
    let (full, _) = records(&study, None, 1);
    let runs = 1..study.run_count() + 1;
    let spec_of = |r| study.run_spec(r);
    let budget = 2 << 20;
    let cache = planned_cache(&study, runs.clone(), spec_of, budget);
    let (run_order, _) = held_while(&cache, 1, |sink| {
        run_ordered_with(&study, runs.clone(), spec_of, Some(&cache), sink)
    });
    for threads in [1, 2] {
        let (cache, schedule) = scheduled_cache(&study, runs.clone(), &spec_of, budget);
        let (most, out) = held_while(&cache, threads, |sink| {
            run_scheduled(&study, runs.clone(), &schedule, spec_of, &cache, sink)
        });
        assert!(out == full, "{threads} threads");
        // Run order holds the 27 B axes and the 3 A axes of a P1 x P2
        // block; the sweep order one A axis at a time per thread (75 kB
        // on one thread, 98 on two, against 184 kB).
        assert!(
            3 * most < 2 * run_order,
            "{most} B held on {threads} threads, {run_order} in run order"
        );
        let (hits, misses) = cache.counts();
        assert_eq!(hits + misses, 2 * 729);
        if threads == 1 {
            assert_eq!(misses, 54, "every distinct axis integrated once");
        }
        assert_eq!(cache.held(), (0, 0));
    }
}
