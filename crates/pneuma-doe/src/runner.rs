//! Runs a study's simulations in parallel (rayon) and hands the results to a
//! sink in run order as soon as each is ready, so a store can write them
//! while later runs are still computing.

use crate::study::{RunSpec, Study};
use pneuma_core::{simulate, Metrics, Run};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// What became of one simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Settled (the response exists).
    Ok,
    /// Finished, but did not settle or did not move (MODEL.md R8).
    NotSettled,
    /// The simulation failed; the reason is kept.
    Failed(String),
}

impl Status {
    /// The word written in runs.csv.
    pub fn label(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NotSettled => "not-settled",
            Status::Failed(_) => "failed",
        }
    }
}

/// One simulation: an inner run at one noise condition.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRecord {
    /// 1-based noise condition.
    pub condition: usize,
    /// Every metric, in [`metric_columns`] order; None where it has no value.
    pub metrics: Vec<Option<f64>>,
    /// steps, rejected, rhs_evals.
    pub counters: [u64; 3],
    pub status: Status,
}

/// One inner run with all its noise conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// 1-based run number.
    pub run: usize,
    pub sims: Vec<SimRecord>,
}

/// The metric columns of runs.csv, in a fixed (alphabetical) order.
pub fn metric_columns() -> &'static [String] {
    crate::study::metric_names()
}

/// The values of `columns` as [`crate::study::metric_value`] gives them,
/// from one serialisation of the metrics (not one per column).
fn metric_values(m: &Metrics, columns: &[String]) -> Vec<Option<f64>> {
    let v = serde_json::to_value(m).ok();
    columns
        .iter()
        .map(|c| match v.as_ref().and_then(|v| v.get(c))? {
            serde_json::Value::Number(n) => n.as_f64(),
            serde_json::Value::Bool(b) => Some(f64::from(u8::from(*b))),
            _ => None,
        })
        .collect()
}

/// Simulates one metric record from a finished run.
fn record(condition: usize, outcome: Result<Run, String>, columns: &[String]) -> SimRecord {
    match outcome {
        Ok(run) => {
            let status = if run.metrics.settled {
                Status::Ok
            } else {
                Status::NotSettled
            };
            SimRecord {
                condition,
                metrics: metric_values(&run.metrics, columns),
                counters: [
                    run.stats.steps as u64,
                    run.stats.rejected as u64,
                    run.stats.rhs_evals as u64,
                ],
                status,
            }
        }
        Err(reason) => SimRecord {
            condition,
            metrics: vec![None; columns.len()],
            counters: [0; 3],
            status: Status::Failed(reason),
        },
    }
}

/// Simulates inner run `spec` at every noise condition.
pub fn run_one(study: &Study, spec: &RunSpec, columns: &[String]) -> RunRecord {
    let sims = (0..study.noise_conditions.len())
        .map(|c| {
            let outcome = study
                .params(spec, c)
                .map_err(|e| e.to_string())
                .and_then(|p| simulate(&p).map_err(|e| e.to_string()));
            record(c + 1, outcome, columns)
        })
        .collect();
    RunRecord {
        run: spec.run,
        sims,
    }
}

/// Runs the 1-based runs `todo` (a range of run numbers) in parallel and
/// calls `sink` with each record in run order, as soon as all earlier ones have been
/// passed on. `spec_of` makes a run's settings from its number (the study's
/// own runs: `|r| study.run_spec(r)`), so no list of settings is held; a
/// number it does not know gives a failed record. A sink error stops the
/// sweep: no new run starts, and the error is returned.
///
/// The simulations run on the rayon pool of the calling thread: the global
/// pool, or the pool of a `ThreadPool::install` around the call. Each
/// worker takes the next run from a shared counter, so runs finish roughly
/// in order and only about one record per thread waits for an earlier one:
/// memory does not grow with the number of runs. The calling thread
/// delivers to the sink; when it is itself one of the pool's workers it
/// also simulates, between deliveries.
pub fn run_ordered<E>(
    study: &Study,
    todo: std::ops::Range<usize>,
    spec_of: impl Fn(usize) -> Option<RunSpec> + Sync,
    mut sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    let columns = metric_columns();
    let next_job = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Takes the next run, if any is left and the sweep goes on.
    let take = || {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        let i = next_job.fetch_add(1, Ordering::Relaxed);
        let run = todo.start.checked_add(i).filter(|r| todo.contains(r))?;
        let rec = match spec_of(run) {
            Some(spec) => run_one(study, &spec, columns),
            None => unknown_run(study, run),
        };
        Some((i, rec))
    };
    let take = &take;
    let caller_works = rayon::current_thread_index().is_some();
    let helpers = rayon::current_num_threads() - usize::from(caller_works);
    let (tx, rx) = mpsc::channel::<(usize, RunRecord)>();
    rayon::in_place_scope(|scope| {
        for _ in 0..helpers {
            let tx = tx.clone();
            scope.spawn(move |_| {
                while let Some(done) = take() {
                    // The receiver only disappears after a sink error.
                    if tx.send(done).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut pending = BTreeMap::new();
        let mut next = 0;
        while next < todo.len() {
            let arrived = match rx.try_recv() {
                Ok(m) => Some(m),
                // All helpers are gone: what is left is the caller's.
                Err(mpsc::TryRecvError::Disconnected) if !caller_works => break,
                Err(_) if caller_works => take(),
                Err(_) => rx.recv().ok(),
            };
            match arrived {
                Some((i, rec)) => {
                    pending.insert(i, rec);
                }
                // Nothing left to take: wait for the helpers' last runs.
                None if caller_works => match rx.recv() {
                    Ok((i, rec)) => {
                        pending.insert(i, rec);
                    }
                    Err(_) => break,
                },
                None => break,
            }
            while let Some(rec) = pending.remove(&next) {
                if let Err(e) = sink(rec) {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
                next += 1;
            }
        }
        Ok(())
    })
}

/// The record of a run number that names no run: failed at every condition.
fn unknown_run(study: &Study, run: usize) -> RunRecord {
    let columns = metric_columns();
    RunRecord {
        run,
        sims: (1..=study.noise_conditions.len())
            .map(|c| {
                let reason = format!(
                    "run {run} is outside the design (1..={})",
                    study.run_count()
                );
                record(c, Err(reason), columns)
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::metric_value;

    #[test]
    fn metric_values_equal_metric_value_per_column() {
        let p = pneuma_core::Params::default();
        let run = simulate(&p).unwrap();
        let mut columns = metric_columns().to_vec();
        columns.push("no_such_metric".into());
        let got = metric_values(&run.metrics, &columns);
        for (c, g) in columns.iter().zip(&got) {
            assert_eq!(*g, metric_value(&run.metrics, c), "{c}");
        }
        let unsettled = Metrics::default();
        let got = metric_values(&unsettled, &columns);
        for (c, g) in columns.iter().zip(&got) {
            assert_eq!(*g, metric_value(&unsettled, c), "{c}");
        }
    }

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
            Status::Failed(why) => assert!(why.contains("outside the design"), "{why}"),
            other => panic!("run 10 of 9 gave {other:?}"),
        }
    }
}
