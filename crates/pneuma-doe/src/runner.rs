//! The one way anything runs many simulations: [`run_indexed`] runs jobs
//! numbered by a range in parallel (rayon) and hands their results to a sink
//! in index order as soon as each is ready, so a store can write them while
//! later jobs are still computing. Sweeps, searches, sensitivity and
//! tolerance runs and fits all go through it; [`simulate_record`] is the
//! one way a job turns parameters into a [`SimRecord`].

use crate::order::{self, Schedule};
use crate::packing;
use crate::study::{RunSpec, Study};
use pneuma_core::config::ConfigError;
use pneuma_core::metric_table::{metric_values, METRICS};
use pneuma_core::ode::Isa;
use pneuma_core::simulate::{
    lanes_pay_off, lookup_hashes, simulate_many, simulate_reusing, AxisCache, DEFAULT_REUSE_BUDGET,
};
use pneuma_core::{simulate, Params, Run};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

pub use pneuma_core::Status;

/// One simulation: an inner run at one noise condition.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRecord {
    /// 1-based noise condition.
    pub condition: usize,
    /// Every metric, in [`pneuma_core::METRICS`] order; None where it has
    /// no value.
    pub metrics: Vec<Option<f64>>,
    /// steps, rejected, rhs_evals.
    pub counters: [u64; 3],
    /// What became of the simulation.
    pub status: Status,
}

impl SimRecord {
    /// The value of a metric by name (None: no value, or unknown name).
    pub fn metric(&self, name: &str) -> Option<f64> {
        let i = pneuma_core::metric_table::metric_index(name)?;
        self.metrics.get(i).copied().flatten()
    }

    /// The sum of the named metrics (a response such as
    /// `["air_kg_a", "air_kg_b"]`); None when any of them has no value.
    pub fn metric_sum(&self, names: &[String]) -> Option<f64> {
        names.iter().map(|n| self.metric(n)).sum()
    }

    /// A failed record: no metrics, the reason kept.
    pub fn failed(condition: usize, reason: String) -> SimRecord {
        Self::with_failure(condition, Status::failed(reason))
    }

    /// A failed record of `status` (a `Status::Failed`): no metrics.
    fn with_failure(condition: usize, status: Status) -> SimRecord {
        SimRecord {
            condition,
            metrics: vec![None; METRICS.len()],
            counters: [0; 3],
            status,
        }
    }

    fn finished(condition: usize, run: &Run) -> SimRecord {
        SimRecord {
            condition,
            metrics: metric_values(&run.metrics),
            counters: [
                run.stats.steps as u64,
                run.stats.rejected as u64,
                run.stats.rhs_evals as u64,
            ],
            status: Status::of(&run.metrics),
        }
    }
}

/// One inner run with all its noise conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// 1-based run number.
    pub run: usize,
    /// One record per noise condition, in condition order.
    pub sims: Vec<SimRecord>,
}

/// Simulates one set of parameters into a record. Invalid parameters and
/// solver failures give a failed record with their reason; so does a panic
/// inside the simulation (defence in depth: one bad run never takes a whole
/// sweep down, and its text is kept).
pub fn simulate_record(condition: usize, params: Result<Params, ConfigError>) -> SimRecord {
    simulate_record_with(condition, params, None)
}

/// [`simulate_record`], taking the axes of an uncoupled profile from
/// `cache` when an identical axis was integrated before (the same record,
/// bit for bit; see [`pneuma_core::simulate::AxisCache`]).
pub fn simulate_record_with(
    condition: usize,
    params: Result<Params, ConfigError>,
    cache: Option<&AxisCache>,
) -> SimRecord {
    let params = match params {
        Ok(p) => p,
        Err(e) => return SimRecord::failed(condition, e.to_string()),
    };
    let run = || match cache {
        Some(c) => simulate_reusing(&params, c),
        None => simulate(&params),
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(Ok(run)) => SimRecord::finished(condition, &run),
        // The failure's kind (a wall-clock stop) is carried from the error.
        Ok(Err(e)) => SimRecord::with_failure(condition, Status::of_error(&e)),
        Err(panic) => {
            SimRecord::failed(condition, format!("internal error: {}", panic_text(&panic)))
        }
    }
}

/// The message of a caught panic.
fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    let text = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into());
    format!("panic: {text}")
}

/// Simulates inner run `spec` at every noise condition.
pub fn run_one(study: &Study, spec: &RunSpec) -> RunRecord {
    run_one_with(study, spec, None)
}

/// [`run_one`] with axis reuse from `cache` (see [`simulate_record_with`]).
pub fn run_one_with(study: &Study, spec: &RunSpec, cache: Option<&AxisCache>) -> RunRecord {
    let sims = (0..study.noise_conditions.len())
        .map(|c| simulate_record_with(c + 1, study.params(spec, c), cache))
        .collect();
    RunRecord {
        run: spec.run,
        sims,
    }
}

/// An axis cache of `budget` bytes for the runs `todo` (settings from
/// `spec_of`, as for [`run_ordered_with`]), told the order in which they
/// will look their axes up ([`AxisCache::planned`]): run order, so that it
/// keeps what is used again soonest and drops what is not used again.
pub fn planned_cache(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    budget: u64,
) -> AxisCache {
    let hashes = axis_hashes(study, todo, &spec_of);
    AxisCache::planned(budget, hashes.into_iter().flatten().flatten())
}

/// The look-up hashes of the two axis keys of every simulation of `todo`,
/// run after run, noise conditions in order ([`lookup_hashes`]; None where
/// no axis is looked up), in one allocation. Each simulation's parameters
/// are made once beforehand (in parallel) for them: 24 bytes a simulation.
fn axis_hashes(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: &(impl Fn(usize) -> Option<RunSpec> + Sync),
) -> Vec<Option<[u64; 2]>> {
    let conditions = study.noise_conditions.len().max(1);
    (0..todo.len() * conditions)
        .into_par_iter()
        .map(|i| {
            let spec = spec_of(todo.start + i / conditions)?;
            let p = study.params(&spec, i % conditions).ok()?;
            lookup_hashes(&p)
        })
        .collect()
}

/// The [`Schedule`] of `todo` ([`order::schedule`]: run order, or the runs
/// of one axis together within the stretches it closes), and an axis cache
/// of `budget` bytes planned for the order it gives: what a sweep with
/// reuse runs by ([`run_scheduled`]).
pub fn scheduled_cache(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: &(impl Fn(usize) -> Option<RunSpec> + Sync),
    budget: u64,
) -> (AxisCache, Schedule) {
    schedule_by(study, axis_hashes(study, todo, spec_of), budget)
}

/// [`scheduled_cache`] from the runs' look-up `hashes` ([`axis_hashes`]).
fn schedule_by(study: &Study, hashes: Vec<Option<[u64; 2]>>, budget: u64) -> (AxisCache, Schedule) {
    let per_run = study.noise_conditions.len().max(1);
    let sims = |k: u32| &hashes[k as usize * per_run..(k as usize + 1) * per_run];
    let keys: Vec<_> = hashes.chunks(per_run).map(order::run_keys).collect();
    let schedule = order::schedule(&keys);
    drop(keys);
    let looked_up = schedule
        .order
        .iter()
        .flat_map(|&k| sims(k).iter().flatten().flatten().copied());
    (AxisCache::planned(budget, looked_up), schedule)
}

/// How a sweep runs its simulations: sharing identical axis runs, and on
/// the SIMD lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepWay {
    /// Identical axis runs are shared through a cache planned for the
    /// runs (`pneuma sweep --no-reuse` turns it off).
    pub reuse: bool,
    /// Runs go on the lanes of [`Isa::preferred`] where that is faster
    /// ([`lanes_pay_off`] for the first run's design and `reuse`: coupled
    /// runs on AVX2, uncoupled ones without reuse); `--no-lanes` turns it
    /// off.
    pub lanes: bool,
}

/// Runs `todo` and calls `sink` with each record in run order, the way
/// every sweep does (the CLI's, Python's, a dask chunk's, the full-grid
/// check): with `way.lanes`, where the lanes pay off, by
/// [`run_ordered_lanes`] (with `way.reuse` through a [`planned_cache`]);
/// else with `way.reuse` by [`run_scheduled`], in the order of a
/// [`scheduled_cache`] (each of its caches of [`DEFAULT_REUSE_BUDGET`],
/// living as long as the call), and without by [`run_ordered_with`].
/// The records are the same bits either way.
pub fn run_ordered_as_sweep<E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    way: SweepWay,
    sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    run_ordered_as_sweep_mapped(study, todo, spec_of, way, |rec| rec, sink)
}

/// [`run_ordered_as_sweep`], each record first turned by `map` on the
/// thread that made it, and `sink` given what `map` made, in run order.
/// What a sink does to every record (format its runs.csv rows) belongs in
/// `map`: the sink is one thread, the maps run on all of them.
pub fn run_ordered_as_sweep_mapped<T: Send, E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    way: SweepWay,
    map: impl Fn(RunRecord) -> T + Sync,
    sink: impl FnMut(T) -> Result<(), E>,
) -> Result<(), E> {
    as_sweep_mapped(study, todo, spec_of, None, way, map, sink)
}

/// [`run_ordered_as_sweep_mapped`] of the study's own runs
/// ([`Study::run_spec`]): with reuse, planned by the axis look-up hashes
/// that reading the study made ([`Study::from_file`]) when it made them,
/// so that its runs' parameters are not made once more for the plan.
pub fn run_study_as_sweep_mapped<T: Send, E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    way: SweepWay,
    map: impl Fn(RunRecord) -> T + Sync,
    sink: impl FnMut(T) -> Result<(), E>,
) -> Result<(), E> {
    // Taken either way: a sweep without reuse holds them no longer.
    let hashes = study.take_axis_keys(todo.clone()).filter(|_| way.reuse);
    let spec_of = |r| study.run_spec(r);
    as_sweep_mapped(study, todo, spec_of, hashes, way, map, sink)
}

/// [`run_ordered_as_sweep_mapped`], planned by `hashes` (the runs'
/// [`axis_hashes`]) when given.
fn as_sweep_mapped<T: Send, E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    hashes: Option<Vec<Option<[u64; 2]>>>,
    way: SweepWay,
    map: impl Fn(RunRecord) -> T + Sync,
    sink: impl FnMut(T) -> Result<(), E>,
) -> Result<(), E> {
    let isa = Isa::preferred();
    let pays_off = || {
        let spec = spec_of(todo.start)?;
        let p = study.params(&spec, 0).ok()?;
        Some(lanes_pay_off(&p, isa, way.reuse))
    };
    if way.lanes && pays_off() == Some(true) {
        // Planned in run order: the hashes are not held through the sweep.
        drop(hashes);
        let cache = way
            .reuse
            .then(|| planned_cache(study, todo.clone(), &spec_of, DEFAULT_REUSE_BUDGET));
        return lanes_mapped(study, todo, spec_of, cache.as_ref(), isa, map, sink);
    }
    if !way.reuse {
        return one_by_one_mapped(study, todo, spec_of, None, map, sink);
    }
    let hashes = hashes.unwrap_or_else(|| axis_hashes(study, todo.clone(), &spec_of));
    let (cache, schedule) = schedule_by(study, hashes, DEFAULT_REUSE_BUDGET);
    scheduled_mapped(study, todo, &schedule, spec_of, &cache, map, sink)
}

/// Runs `todo` in the order of `schedule` through `cache` (both from
/// [`scheduled_cache`] for these runs) and calls `sink` with each record
/// in run order, as a sweep with reuse does: the same records, bit for
/// bit, as [`run_ordered`], whatever the thread count.
pub fn run_scheduled<E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    schedule: &Schedule,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    cache: &AxisCache,
    sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    scheduled_mapped(study, todo, schedule, spec_of, cache, |rec| rec, sink)
}

/// [`one_by_one_mapped`] through `cache`, one job of `schedule` at a time
/// per thread, its runs in its order; the records reach `sink` in run
/// order. When the schedule is not run order, the records are packed on
/// the threads that made them ([`packing`]: a third of a record's
/// bytes, whether it waits for its turn or for the sink's thread, which a
/// loaded machine can leave behind), and turned by `map` in their turn,
/// [`DELIVERY_BATCH`] at a time, on the sink's thread and any other that
/// is free to help; a schedule reorders within stretches of at most
/// [`order::MAX_SEGMENT`] runs, which bounds the records waiting.
fn scheduled_mapped<T: Send, E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    schedule: &Schedule,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    cache: &AxisCache,
    map: impl Fn(RunRecord) -> T + Sync,
    mut sink: impl FnMut(T) -> Result<(), E>,
) -> Result<(), E> {
    let window = WAITING_PER_THREAD.div_ceil(schedule.longest_job());
    let record = |k: u32| {
        let run = todo.start + k as usize;
        record_of(study, run, spec_of(run).as_ref(), Some(cache))
    };
    let jobs = 0..schedule.jobs();
    if !schedule.reordered {
        return run_indexed_within(
            jobs,
            window,
            |j| {
                let mut mapped: Vec<T> = in_turn(schedule, j).map(|k| map(record(k))).collect();
                if backwards(j) {
                    mapped.reverse();
                }
                mapped
            },
            |_, mapped| mapped.into_iter().try_for_each(&mut sink),
        );
    }
    // Records made before their turn, by position in `todo`.
    let mut waiting: BTreeMap<u32, Box<[u8]>> = BTreeMap::new();
    let mut next = 0;
    run_indexed_within(
        jobs,
        window,
        |j| {
            let job = in_turn(schedule, j);
            job.map(|k| (k, packed(&record(k)))).collect::<Vec<_>>()
        },
        |_, packed| {
            waiting.extend(packed);
            loop {
                let ready: Vec<Box<[u8]>> = std::iter::from_fn(|| {
                    let bytes = waiting.remove(&next)?;
                    next += 1;
                    Some(bytes)
                })
                .take(DELIVERY_BATCH)
                .collect();
                if ready.is_empty() {
                    return Ok(());
                }
                let mapped: Vec<T> = ready.par_iter().map(|b| map(unpacked(b))).collect();
                mapped.into_iter().try_for_each(&mut sink)?;
            }
        },
    )
}

/// Records of a reordered sweep turned by `map` together when they come
/// in turn: a thread that has no job to take (the window is full, or none
/// is left) takes part of them. At the end of a sweep, or when the sink's
/// thread was in a long job of its own, a whole window of records can be
/// waiting for it (270 runs on the 729-run grid, some 5 µs each to unpack
/// and format: 1.2-3.5 ms after the last job, under load), which it then
/// no longer turns alone. 32 of them are about 32 kB, formatted.
const DELIVERY_BATCH: usize = 32;

/// Whether job `j` runs from its last run back: the odd ones.
fn backwards(j: usize) -> bool {
    j % 2 == 1
}

/// The runs of job `j` of `schedule` in the order its thread runs them:
/// an odd job from its last run back. Jobs start in turn, so the two that
/// two threads run at once are mostly neighbours: when both need axes not
/// integrated yet, in the same order (on the 729-run grid every job needs
/// the same 27 B axes, the first two jobs integrate them), one thread
/// takes them from each end and the two meet once, where in the same
/// direction each would integrate most of them (13-17 extra axis runs of
/// 54 on 2 threads). The records do not depend on the order.
fn in_turn(schedule: &Schedule, j: usize) -> impl Iterator<Item = u32> + '_ {
    let runs = schedule.job(j).iter().copied();
    let (forth, back) = if backwards(j) {
        (None, Some(runs.rev()))
    } else {
        (Some(runs), None)
    };
    forth
        .into_iter()
        .flatten()
        .chain(back.into_iter().flatten())
}

/// `rec` packed to wait for its turn.
fn packed(rec: &RunRecord) -> Box<[u8]> {
    let mut bytes = Vec::new();
    // Into memory, with no size limit and every length known: cannot fail.
    packing::pack_into(rec, &mut bytes).expect("a record packs into memory");
    bytes.into_boxed_slice()
}

/// The record [`packed`] made.
fn unpacked(bytes: &[u8]) -> RunRecord {
    packing::unpack_from(&mut &bytes[..]).expect("a record packed by this process reads back")
}

/// The record of run `run` simulated on its own ([`run_one_with`]), or a
/// failed one when `spec_of` did not know the run (`spec` None).
fn record_of(
    study: &Study,
    run: usize,
    spec: Option<&RunSpec>,
    cache: Option<&AxisCache>,
) -> RunRecord {
    match spec {
        Some(spec) => run_one_with(study, spec, cache),
        None => unknown_run(study, run),
    }
}

/// Runs the 1-based runs `todo` of a study in parallel and calls `sink`
/// with each record in run order (see [`run_indexed`]). `spec_of` makes a
/// run's settings from its number (the study's own runs:
/// `|r| study.run_spec(r)`); a number it does not know gives a failed record.
pub fn run_ordered<E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    run_ordered_with(study, todo, spec_of, None, sink)
}

/// [`run_ordered`] with axis reuse from `cache`, shared by the workers:
/// the same records, bit for bit, whatever the thread count.
pub fn run_ordered_with<E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    cache: Option<&AxisCache>,
    sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    one_by_one_mapped(study, todo, spec_of, cache, |rec| rec, sink)
}

/// [`run_ordered_with`], each record turned by `map` on its thread.
fn one_by_one_mapped<T: Send, E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    cache: Option<&AxisCache>,
    map: impl Fn(RunRecord) -> T + Sync,
    mut sink: impl FnMut(T) -> Result<(), E>,
) -> Result<(), E> {
    run_indexed(
        todo,
        |run| map(record_of(study, run, spec_of(run).as_ref(), cache)),
        |_, t| sink(t),
    )
}

/// Results of [`run_indexed`] that may be done and not yet delivered, per
/// thread: enough to keep the threads busy through a pause of the sink (an
/// fsync of runs.csv, or a time slice lost to another process: a few ms,
/// some 100 reused runs) or a slow job that later ones wait for; about
/// 100 kB per thread for sweep records.
pub const WAITING_PER_THREAD: usize = 128;

/// Runs per batch handed to the SIMD lanes: 32 axes without reuse, enough
/// to keep 4 or 8 lanes busy as they finish at different times. Every axis
/// record of a batch is held until the batch ends (about 40 kB for a
/// moving axis A), so larger batches cost memory and gained nothing: on
/// the 6,561 grid with `--no-reuse`, 16 against 64 took the same wall time
/// (farm-bench ratio 0.99) at 9.5 against 15.7 MB peak RSS.
pub const LANE_BATCH: usize = 16;

/// [`run_ordered_with`] with the simulations of each batch of
/// [`LANE_BATCH`] consecutive runs integrated together on the SIMD lanes
/// of `isa` ([`simulate_many`]): the same records, bit for bit, in the
/// same order, whatever the thread count.
pub fn run_ordered_lanes<E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    cache: Option<&AxisCache>,
    isa: Isa,
    sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    lanes_mapped(study, todo, spec_of, cache, isa, |rec| rec, sink)
}

/// [`run_ordered_lanes`], each record turned by `map` on its thread.
fn lanes_mapped<T: Send, E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    cache: Option<&AxisCache>,
    isa: Isa,
    map: impl Fn(RunRecord) -> T + Sync,
    mut sink: impl FnMut(T) -> Result<(), E>,
) -> Result<(), E> {
    let (start, end) = (todo.start, todo.end);
    let batches = todo.len().div_ceil(LANE_BATCH);
    // The window counts runs, not batches: 16 times more records waiting
    // would be 4,096 runs on 2 threads (about 1.3 MB of records on the
    // 6,561 grid with reuse, where hit-only batches race ahead of one that
    // integrates).
    run_indexed_within(
        0..batches,
        WAITING_PER_THREAD.div_ceil(LANE_BATCH),
        |b| {
            let first = start + b * LANE_BATCH;
            let runs = first..(first + LANE_BATCH).min(end);
            let records = run_batch(study, runs, &spec_of, cache, isa);
            records.into_iter().map(&map).collect::<Vec<T>>()
        },
        |_, mapped| mapped.into_iter().try_for_each(&mut sink),
    )
}

/// The records of `runs`, their simulations on the lanes. A panic inside
/// the batch sends its runs the one-by-one way, which records it.
fn run_batch(
    study: &Study,
    runs: std::ops::Range<usize>,
    spec_of: &(impl Fn(usize) -> Option<RunSpec> + Sync),
    cache: Option<&AxisCache>,
    isa: Isa,
) -> Vec<RunRecord> {
    let specs: Vec<(usize, Option<RunSpec>)> = runs.map(|r| (r, spec_of(r))).collect();
    let conditions = study.noise_conditions.len();
    let mut params = Vec::new();
    // Per simulation: its index in `params`, or why it has no parameters.
    let mut slots = Vec::new();
    for spec in specs.iter().filter_map(|(_, s)| s.as_ref()) {
        for c in 0..conditions {
            slots.push(match study.params(spec, c) {
                Ok(p) => {
                    params.push(p);
                    Ok(params.len() - 1)
                }
                Err(e) => Err(e.to_string()),
            });
        }
    }
    let batch = std::panic::AssertUnwindSafe(|| simulate_many(&params, cache, Some(isa)));
    let Ok(results) = std::panic::catch_unwind(batch) else {
        return specs
            .iter()
            .map(|(run, spec)| record_of(study, *run, spec.as_ref(), cache))
            .collect();
    };
    let mut slots = slots.into_iter();
    specs
        .iter()
        .map(|(run, spec)| match spec {
            None => unknown_run(study, *run),
            Some(spec) => RunRecord {
                run: spec.run,
                sims: (1..=conditions)
                    .map(|c| match slots.next().expect("a slot per simulation") {
                        Ok(i) => match &results[i] {
                            Ok(r) => SimRecord::finished(c, r),
                            Err(e) => SimRecord::with_failure(c, Status::of_error(e)),
                        },
                        Err(reason) => SimRecord::failed(c, reason),
                    })
                    .collect(),
            },
        })
        .collect()
}

/// Runs `job(i)` for every `i` in `todo` in parallel and calls
/// `sink(i, result)` in increasing `i`, each as soon as it and all earlier
/// ones are done. A sink error stops the work: no new job starts, and the
/// error is returned. The order of results, and so everything a sink
/// writes, does not depend on the number of threads.
///
/// The jobs run on the rayon pool of the calling thread (the global pool,
/// or the pool of a `ThreadPool::install` around the call), `N` threads
/// in all: the calling thread delivers to the sink and works between
/// deliveries, and `N - 1` of the pool's workers help. So one thread is
/// one busy thread, the sink's share included, and the sink is never a
/// thread that competes with `N` workers for the cores. Each thread takes
/// the next index from a shared counter, so jobs finish roughly in order,
/// and no job starts more than [`WAITING_PER_THREAD`] x `N` indices ahead
/// of the last one delivered (a helper waits, running other work of the
/// pool meanwhile): memory does not grow with the number of jobs, even
/// when the sink is slower than the jobs.
pub fn run_indexed<R: Send, E>(
    todo: std::ops::Range<usize>,
    job: impl Fn(usize) -> R + Sync,
    sink: impl FnMut(usize, R) -> Result<(), E>,
) -> Result<(), E> {
    run_indexed_within(todo, WAITING_PER_THREAD, job, sink)
}

/// [`run_indexed`] with at most `waiting_per_thread` x `N` results done and
/// not yet delivered.
fn run_indexed_within<R: Send, E>(
    todo: std::ops::Range<usize>,
    waiting_per_thread: usize,
    job: impl Fn(usize) -> R + Sync,
    mut sink: impl FnMut(usize, R) -> Result<(), E>,
) -> Result<(), E> {
    let next_job = AtomicUsize::new(0);
    let delivered = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let start = todo.start;
    let len = todo.len();
    let threads = rayon::current_num_threads().max(1);
    let window = waiting_per_thread.max(1) * threads;
    // Takes the next job, if any is left, the work goes on and the
    // window of undelivered results has room.
    let take = || {
        let i = next_job.load(Ordering::Relaxed);
        if stop.load(Ordering::Relaxed) || i >= len {
            return Take::Done;
        }
        if i >= delivered.load(Ordering::Acquire) + window {
            return Take::Wait;
        }
        let i = next_job.fetch_add(1, Ordering::Relaxed);
        if i < len {
            Take::Job(i, job(start + i))
        } else {
            Take::Done
        }
    };
    let take = &take;
    let (tx, rx) = mpsc::channel::<(usize, R)>();
    rayon::in_place_scope(|scope| {
        for _ in 1..threads {
            let tx = tx.clone();
            scope.spawn(move |_| loop {
                match take() {
                    // The receiver only disappears after a sink error.
                    Take::Job(i, r) => {
                        if tx.send((i, r)).is_err() {
                            break;
                        }
                    }
                    Take::Wait => wait_for_room(),
                    Take::Done => break,
                }
            });
        }
        drop(tx);
        let mut pending = BTreeMap::new();
        let mut next = 0;
        while next < len {
            // A helper's result, else a job of the caller's own, else (none
            // to take now) a helper's next result.
            let arrived = match rx.try_recv() {
                Ok(m) => Some(m),
                Err(_) => match take() {
                    Take::Job(i, r) => Some((i, r)),
                    Take::Wait | Take::Done => rx.recv().ok(),
                },
            };
            let Some((i, r)) = arrived else { break };
            pending.insert(i, r);
            while let Some(r) = pending.remove(&next) {
                if let Err(e) = sink(start + next, r) {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
                next += 1;
                delivered.store(next, Ordering::Release);
            }
        }
        Ok(())
    })
}

/// What a thread of [`run_indexed`] gets when it asks for work.
enum Take<R> {
    /// Job `i` done, with its result.
    Job(usize, R),
    /// The window of undelivered results is full: wait for the sink.
    Wait,
    /// No job is left (or a sink error stopped the work).
    Done,
}

/// A helper's pause while the window is full: another task of the pool
/// if one is waiting (a job's own parallel work is never stuck behind the
/// window), else a short sleep.
fn wait_for_room() {
    if rayon::yield_now() != Some(rayon::Yield::Executed) {
        std::thread::sleep(std::time::Duration::from_micros(50));
    }
}

/// The record of a run number that names no run: failed at every condition.
fn unknown_run(study: &Study, run: usize) -> RunRecord {
    let reason = format!(
        "run {run} is outside the design (1..={})",
        study.run_count()
    );
    RunRecord {
        run,
        sims: (1..=study.noise_conditions.len())
            .map(|c| SimRecord::failed(c, reason.clone()))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STUDY: &str = r#"
[study]
name = "tiny"
design = "full-factorial"
t_end = 0.05
[[factor]]
name = "A"
parameters = "cylinder_a.stroke"
levels = [0.1, 0.2, 0.3]
[[factor]]
name = "B"
parameters = "load_mass"
levels = [1.0, 2.0, 3.0]
"#;

    fn study() -> Study {
        Study::from_toml(STUDY, std::path::Path::new(".")).unwrap()
    }

    /// 81 runs whose A axis (stroke and supply of A) takes 3 keys in
    /// each block of 27 runs, each key's runs spread over the block, and
    /// whose B axis comes back in every block.
    const INTERLEAVED: &str = r#"
[study]
name = "interleaved"
design = "full-factorial"
t_end = 0.05
[[factor]]
name = "SA"
parameters = "cylinder_a.stroke"
levels = [0.1, 0.2, 0.3]
[[factor]]
name = "SB"
parameters = "cylinder_b.stroke"
levels = [0.1, 0.2, 0.3]
[[factor]]
name = "PA"
parameters = "cylinder_a.supply_pressure"
levels = [601325.0, 701325.0, 801325.0]
[[factor]]
name = "PB"
parameters = "cylinder_b.supply_pressure"
levels = [151325.0, 201325.0, 251325.0]
"#;

    #[test]
    fn a_reordered_sweep_delivers_the_records_of_run_order_in_run_order() {
        let study = Study::from_toml(INTERLEAVED, std::path::Path::new(".")).unwrap();
        let all = 1..study.run_count() + 1;
        let spec_of = |r| study.run_spec(r);
        let (_, schedule) = scheduled_cache(&study, all.clone(), &spec_of, DEFAULT_REUSE_BUDGET);
        assert!(schedule.reordered, "{:?}", &schedule.order[..12]);
        assert_ne!(schedule.order, (0..81).collect::<Vec<u32>>());
        let mut plain = Vec::new();
        run_ordered(&study, all.clone(), spec_of, |rec| {
            plain.push(rec);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert!(plain.iter().all(|r| r.sims[0].status.label() != "failed"));
        let way = SweepWay {
            reuse: true,
            lanes: false,
        };
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut got = Vec::new();
            pool.install(|| {
                run_ordered_as_sweep(&study, all.clone(), spec_of, way, |rec| {
                    got.push(rec);
                    Ok::<(), ()>(())
                })
            })
            .unwrap();
            assert!(got == plain, "{threads} threads");
            // A sink error stops it there.
            let mut seen = 0;
            let stopped = pool.install(|| {
                run_ordered_as_sweep(&study, all.clone(), spec_of, way, |_| {
                    seen += 1;
                    if seen == 30 {
                        Err("disk full")
                    } else {
                        Ok(())
                    }
                })
            });
            assert_eq!((stopped, seen), (Err("disk full"), 30));
        }
    }

    #[test]
    fn each_distinct_axis_is_integrated_once_and_neighbour_jobs_meet_once() {
        let study = Study::from_toml(INTERLEAVED, std::path::Path::new(".")).unwrap();
        let all = 1..study.run_count() + 1;
        let spec_of = |r| study.run_spec(r);
        let keys: Vec<[u64; 2]> = all
            .clone()
            .map(|r| lookup_hashes(&study.params(&spec_of(r).unwrap(), 0).unwrap()).unwrap())
            .collect();
        let distinct: std::collections::HashSet<u64> = keys.iter().flatten().copied().collect();
        // One thread: each distinct axis once.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (cache, schedule) =
            scheduled_cache(&study, all.clone(), &spec_of, DEFAULT_REUSE_BUDGET);
        pool.install(|| {
            run_scheduled(
                &study,
                all,
                &schedule,
                spec_of,
                &cache,
                |_| Ok::<(), ()>(()),
            )
        })
        .unwrap();
        assert_eq!(cache.counts().1, distinct.len() as u64);
        // Two threads that start jobs 0 and 1 together and run one run
        // each in turn integrate an axis twice only where they meet; in
        // the same direction, every axis new to both.
        let twice = |turn: &dyn Fn(usize) -> Vec<u32>| {
            let (a, b) = (turn(0), turn(1));
            let mut done = std::collections::HashSet::new();
            let mut twice = 0;
            for t in 0..a.len().max(b.len()) {
                let new = |k: Option<&u32>| -> Vec<u64> {
                    k.map_or(vec![], |&k| keys[k as usize].to_vec())
                        .into_iter()
                        .filter(|h| !done.contains(h))
                        .collect()
                };
                let (na, nb) = (new(a.get(t)), new(b.get(t)));
                twice += na.iter().filter(|h| nb.contains(h)).count();
                done.extend(na.into_iter().chain(nb));
            }
            twice
        };
        let same_way = twice(&|j| schedule.job(j).to_vec());
        let in_turns = twice(&|j| in_turn(&schedule, j).collect());
        assert!(same_way >= 3, "{same_way} axes twice in the same direction");
        assert!(in_turns <= 1, "{in_turns} axes twice in turns");
    }

    #[test]
    fn a_packed_record_unpacks_to_the_same_bits() {
        let study = study();
        let mut recs = Vec::new();
        run_ordered(
            &study,
            8..11,
            |r| study.run_spec(r),
            |rec| {
                recs.push(rec);
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        let mut odd = recs[0].clone();
        odd.sims[0].metrics[1] = Some(-0.0);
        odd.sims[0].metrics[2] = None;
        odd.sims[0].metrics[3] = Some(f64::NAN);
        odd.sims.push(SimRecord::with_failure(
            7,
            Status::Failed {
                kind: pneuma_core::FailureKind::WallClock,
                reason: "out of time".into(),
            },
        ));
        odd.sims.push(SimRecord {
            status: Status::NotSettled,
            counters: [u64::MAX, 0, 3],
            ..odd.sims[0].clone()
        });
        recs.push(odd);
        let bits = |r: &RunRecord| {
            format!("{r:?}")
                + &format!(
                    "{:?}",
                    r.sims
                        .iter()
                        .map(|s| s
                            .metrics
                            .iter()
                            .map(|m| m.map(f64::to_bits))
                            .collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                )
        };
        for rec in &recs {
            assert_eq!(bits(&unpacked(&packed(rec))), bits(rec));
        }
        // The unknown run 10's failure keeps its reason.
        assert!(matches!(&recs[2].sims[0].status, Status::Failed { .. }));
    }

    #[test]
    fn delivers_in_run_order_on_any_pool_and_as_caller_or_worker() {
        let study = study();
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            // Inside the pool (the caller is a worker) and from outside.
            for inside in [true, false] {
                let mut seen = Vec::new();
                let mut sweep = || {
                    run_ordered(
                        &study,
                        2..10,
                        |r| study.run_spec(r),
                        |rec| {
                            seen.push(rec.run);
                            Ok::<(), ()>(())
                        },
                    )
                };
                if inside {
                    pool.install(sweep).unwrap();
                } else {
                    sweep().unwrap();
                }
                assert_eq!(seen, (2..10).collect::<Vec<_>>(), "{threads} {inside}");
            }
        }
    }

    #[test]
    fn results_waiting_for_a_slow_sink_stay_bounded_and_nesting_works() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let finished = AtomicUsize::new(0);
        let jobs = 3000;
        let mut delivered = 0;
        let mut worst = 0;
        // Jobs far faster than the sink: without a bound, most of them
        // would wait at once.
        pool.install(|| {
            run_indexed(
                0..jobs,
                |_| finished.fetch_add(1, Ordering::SeqCst),
                |_, _| {
                    delivered += 1;
                    worst = worst.max(finished.load(Ordering::SeqCst) - delivered);
                    std::thread::sleep(std::time::Duration::from_micros(20));
                    Ok::<(), ()>(())
                },
            )
        })
        .unwrap();
        assert_eq!(delivered, jobs);
        // The window, and one job in the hands of each thread.
        assert!(worst <= 3 * WAITING_PER_THREAD + 3, "{worst} waiting");
        // A job that runs its own ordered work on the same pool.
        let sums: Vec<usize> = pool.install(|| {
            let mut sums = Vec::new();
            run_indexed(
                0..40,
                |i| {
                    let mut inner = 0;
                    run_indexed(
                        0..50,
                        |k| k * i,
                        |_, v| {
                            inner += v;
                            Ok::<(), ()>(())
                        },
                    )
                    .unwrap();
                    inner
                },
                |_, v| {
                    sums.push(v);
                    Ok::<(), ()>(())
                },
            )
            .unwrap();
            sums
        });
        assert_eq!(sums, (0..40).map(|i| 1225 * i).collect::<Vec<_>>());
    }

    #[test]
    fn a_sink_error_stops_the_sweep_and_unknown_runs_fail() {
        let study = study();
        let mut seen = 0;
        let r = run_ordered(
            &study,
            1..10,
            |r| study.run_spec(r),
            |_| {
                seen += 1;
                if seen == 3 {
                    Err("disk full")
                } else {
                    Ok(())
                }
            },
        );
        assert_eq!((r, seen), (Err("disk full"), 3));
        let mut recs = Vec::new();
        run_ordered(
            &study,
            9..11,
            |r| study.run_spec(r),
            |rec| {
                recs.push(rec);
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        assert_ne!(recs[0].sims[0].status.label(), "failed");
        match &recs[1].sims[0].status {
            Status::Failed { reason: why, .. } => {
                assert!(why.contains("outside the design"), "{why}")
            }
            other => panic!("run 10 of 9 gave {other:?}"),
        }
    }
}
