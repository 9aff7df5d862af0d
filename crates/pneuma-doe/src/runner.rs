//! Runs a study's simulations in parallel (rayon) and hands the results to a
//! sink in run order as soon as each is ready, so a store can write them
//! while later runs are still computing.

use crate::study::{RunSpec, Study};
use pneuma_core::{simulate, Metrics, Run};
use rayon::prelude::*;
use std::collections::BTreeMap;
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

/// Runs `todo` in parallel and calls `sink` with each record in the order
/// of `todo`, as soon as all earlier ones have been passed on. A sink error
/// stops the delivery (the error is returned; workers finish their runs).
///
/// The simulations run on the rayon pool of the calling thread: the global
/// pool, or the pool of a `ThreadPool::install` around the call. The
/// calling thread delivers to the sink; when it is itself one of the pool's
/// workers it also simulates while no record is waiting.
pub fn run_ordered<E>(
    study: &Study,
    todo: &[&RunSpec],
    mut sink: impl FnMut(RunRecord) -> Result<(), E>,
) -> Result<(), E> {
    let columns = metric_columns();
    let (tx, rx) = mpsc::channel::<(usize, RunRecord)>();
    let cols = &columns;
    rayon::in_place_scope(|scope| {
        scope.spawn(move |_| {
            todo.par_iter()
                .enumerate()
                .for_each_with(tx, |tx, (i, spec)| {
                    // The receiver only disappears after a sink error.
                    let _ = tx.send((i, run_one(study, spec, cols)));
                });
        });
        let mut pending = BTreeMap::new();
        let mut next = 0;
        loop {
            let (i, rec) = match rx.try_recv() {
                Ok(m) => m,
                Err(mpsc::TryRecvError::Disconnected) => break,
                Err(mpsc::TryRecvError::Empty) => match rayon::yield_now() {
                    // A worker of the pool: it just ran a job, or found none.
                    Some(rayon::Yield::Executed) => continue,
                    Some(rayon::Yield::Idle) => match rx.recv_timeout(IDLE_POLL) {
                        Ok(m) => m,
                        Err(mpsc::RecvTimeoutError::Timeout) => continue,
                        Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    },
                    // Not a worker: just wait.
                    None => match rx.recv() {
                        Ok(m) => m,
                        Err(_) => break,
                    },
                },
            };
            pending.insert(i, rec);
            while let Some(rec) = pending.remove(&next) {
                sink(rec)?;
                next += 1;
            }
        }
        Ok(())
    })
}

/// How long a pool worker delivering records waits for one before it looks
/// for simulation work again.
const IDLE_POLL: std::time::Duration = std::time::Duration::from_micros(200);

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
}
