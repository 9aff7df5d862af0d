//! Many designs at once: the axes of a batch of uncoupled runs, and the
//! joint systems of its coupled runs ([`joint`]), integrated side by side
//! on SIMD lanes ([`crate::ode::integrate_lanes`]), each axis or run fed to
//! its own tracker exactly as the scalar path feeds it, so every run's
//! result is the same bits as [`simulate`](super::simulate)'s.
//!
//! Runs that the lanes do not take (DOPRI5, a wall-clock budget, invalid
//! parameters, coupled runs on an instruction set where the joint system
//! is no faster: [`joint_on_lanes`]) go the scalar way, one by one. With an [`AxisCache`], axes
//! integrated before are taken from it and each distinct new axis is
//! integrated once.

mod joint;

use super::reuse::Lookup;
use super::split::{run_of_axes, AxisJob, AxisName, AxisOutcome, Clock};
use super::{run_times, AxisCache, How, Run, SimulationError};
use crate::metrics::{AxisTracker, POSITION_CAP};
use crate::model::{uncoupled_axes, AxisSystem, AXIS_LAG, AXIS_STATIC};
use crate::ode::{integrate_lanes, Isa, LaneProblem, Method, SolverError};
use crate::params::Params;
pub use joint::joint_on_lanes;
use joint::{JointRuns, JointSlot};
use nalgebra::{Const, DimMin};
use std::collections::HashMap;
use std::sync::Arc;

/// Simulates every design of `params`, in order, with the uncoupled runs'
/// axes and the coupled runs' joint systems on the lanes of `isa` (None:
/// every run the scalar way; whether the lanes are the faster way is the
/// caller's choice, [`lanes_pay_off`] for sweeps), taking and
/// storing axes in `cache` when given. Element i is what
/// [`simulate_reusing`](super::simulate_reusing) (or
/// [`simulate`](super::simulate) without a cache) gives for `params[i]`,
/// bit for bit.
pub fn simulate_many(
    params: &[Params],
    cache: Option<&AxisCache>,
    isa: Option<Isa>,
) -> Vec<Result<Run, SimulationError>> {
    let how = How {
        cache,
        position_cap: POSITION_CAP,
    };
    let scalar = |p: &Params| run_times(p, None, &how).map(|(r, _)| r);
    let Some(isa) = isa else {
        return params.iter().map(scalar).collect();
    };
    let mut axes = AxisTable::default();
    let mut joints = JointRuns::new();
    let plans: Vec<Plan> = params
        .iter()
        .map(|p| {
            if !on_lanes(p) {
                return Plan::Done(scalar(p));
            }
            if let Some(axes_of_p) = uncoupled_axes(p) {
                let jobs = axes_of_p.map(|(axis, mass)| AxisJob::new(p, axis, mass));
                let slots = jobs.clone().map(|job| axes.slot(job, cache));
                return Plan::Axes(Box::new(jobs), slots);
            }
            match joints.take(p) {
                Some(slot) => Plan::Joint(slot),
                None => Plan::Done(scalar(p)),
            }
        })
        .collect();
    let fresh = axes.integrate(isa, cache);
    let mut joint_results = joints.integrate(isa);
    plans
        .into_iter()
        .zip(params)
        .map(|(plan, p)| match plan {
            Plan::Done(r) => r,
            Plan::Axes(jobs, slots) => finish_run(p, &jobs, &fresh, &slots),
            Plan::Joint(slot) => joint_results.take(slot),
        })
        .collect()
}

/// Whether a sweep of designs like `p` is faster on the lanes of `isa`
/// than run by run, `reuse` telling whether it shares identical axis runs
/// (an [`AxisCache`]):
///
/// - coupled runs where [`joint_on_lanes`] says so;
/// - uncoupled runs on AVX2 and AVX-512 when the sweep does not reuse
///   axes. With the step end across the lanes too (`ode::lanes`), CPU
///   time per moving design of the 6,561 grid, reuse off (`lanes_cpu 4`,
///   helper, loaded VM, interleaved): scalar 284 µs, AVX2 227 (1.25x),
///   AVX-512 237 (1.20x), SSE2 277 (1.03x, left off); the CLI's
///   `--no-reuse` sweep 0.86-0.88x the CPU of the scalar way (11 pairs,
///   threads 1 and 2). With reuse (the default) the sweep integrates a
///   few hundred distinct axes and the lanes measured 0.97-1.00x the CPU
///   (11 pairs; 1.02-1.04x before the step end was vectorised): no gain
///   worth leaving the scalar way's run order, whose cache the memory
///   target was measured with.
///
/// Results are the same bits either way.
pub fn lanes_pay_off(p: &Params, isa: Isa, reuse: bool) -> bool {
    match uncoupled_axes(p) {
        Some(_) => !reuse && matches!(isa, Isa::Avx2 | Isa::Avx512),
        None => joint_on_lanes(isa),
    }
}

/// Whether the run of `p` can go on the lanes: valid, a Rosenbrock method,
/// no wall-clock budget.
fn on_lanes(p: &Params) -> bool {
    let sim = &p.simulation;
    p.validate().is_ok() && sim.method.properties().uses_jacobian && !Clock::start(sim).is_limited()
}

/// What becomes of one design.
enum Plan {
    /// Simulated the scalar way already.
    Done(Result<Run, SimulationError>),
    /// Its axes A and B, and where their outcomes come from.
    Axes(Box<[AxisJob; 2]>, [Slot; 2]),
    /// A coupled run: one joint system on the lanes.
    Joint(JointSlot),
}

/// Where an axis's outcome comes from.
#[derive(Clone)]
enum Slot {
    /// The cache had it.
    Cached(Arc<AxisOutcome>),
    /// The i-th job to integrate.
    Fresh(usize),
}

/// Why an axis integrated on the lanes has no outcome.
#[derive(Clone)]
enum AxisFailure {
    /// The solver failed (named by the axis when reported).
    Solver(SolverError),
    /// The integration took no step.
    NoStep,
}

type AxisResult = Result<Arc<AxisOutcome>, AxisFailure>;

/// The axis jobs to integrate, each distinct one once when a cache is in
/// use (without one, as the scalar path, every axis is integrated).
#[derive(Default)]
struct AxisTable {
    jobs: Vec<AxisJob>,
    /// Each job's cache key (None: no cache, or a job without a key).
    keys: Vec<Option<Vec<u8>>>,
    /// The job of each key, so that a batch integrates it once.
    index: HashMap<Vec<u8>, usize>,
}

impl AxisTable {
    fn slot(&mut self, job: AxisJob, cache: Option<&AxisCache>) -> Slot {
        let key = match cache.map(|c| c.find(&job)) {
            Some(Lookup::Found(outcome)) => return Slot::Cached(outcome),
            Some(Lookup::Missing(key)) => key,
            None | Some(Lookup::Unkeyed) => return self.push(job, None),
        };
        match self.index.get(&key) {
            Some(&i) => Slot::Fresh(i),
            None => {
                self.index.insert(key.clone(), self.jobs.len());
                self.push(job, Some(key))
            }
        }
    }

    fn push(&mut self, job: AxisJob, key: Option<Vec<u8>>) -> Slot {
        self.jobs.push(job);
        self.keys.push(key);
        Slot::Fresh(self.jobs.len() - 1)
    }

    /// Every job's outcome, in job order, on the lanes (grouped by state
    /// size and method); the successful ones are stored in `cache`.
    fn integrate(&self, isa: Isa, cache: Option<&AxisCache>) -> Vec<AxisResult> {
        let mut out: Vec<Option<AxisResult>> = vec![None; self.jobs.len()];
        let mut groups: Vec<((bool, Method), Vec<usize>)> = Vec::new();
        for (i, job) in self.jobs.iter().enumerate() {
            let key = (job.axis.lag(), job.method);
            match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, members)) => members.push(i),
                None => groups.push((key, vec![i])),
            }
        }
        for ((lag, _), members) in &groups {
            let jobs: Vec<&AxisJob> = members.iter().map(|&i| &self.jobs[i]).collect();
            let keep = cache.is_some();
            let results = if *lag {
                integrate_group::<AXIS_LAG>(&jobs, isa, keep)
            } else {
                integrate_group::<AXIS_STATIC>(&jobs, isa, keep)
            };
            for (&i, r) in members.iter().zip(results) {
                out[i] = Some(r);
            }
        }
        out.into_iter()
            .zip(&self.keys)
            .map(|(r, key)| {
                let r = r.expect("every job is in a group")?;
                if let (Some(c), Some(key)) = (cache, key) {
                    c.store(key.clone(), &r);
                }
                Ok(r)
            })
            .collect()
    }
}

/// Integrates `jobs` (all of one state size `M` and one method) on the
/// lanes, each into its own tracker; the records' steps in allocations of
/// their exact size if a cache may `keep` them, else left in the buffers
/// they grew in (as the scalar path's, `split::Keep`: the copy was 1.5 %
/// of a `--no-reuse` sweep's time on the lanes).
fn integrate_group<const M: usize>(jobs: &[&AxisJob], isa: Isa, keep: bool) -> Vec<AxisResult>
where
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    let systems: Vec<AxisSystem<M>> = jobs
        .iter()
        .map(|j| AxisSystem::new(j.axis.clone(), j.mass))
        .collect();
    let problems: Vec<LaneProblem<'_, M, AxisSystem<M>>> = systems
        .iter()
        .zip(jobs)
        .map(|(system, job)| LaneProblem {
            system,
            t0: 0.0,
            y0: system.initial_state(),
            t_end: job.t_end,
            options: job.options::<M>(),
        })
        .collect();
    let mut trackers: Vec<AxisTracker<M>> = jobs
        .iter()
        .map(|_| AxisTracker::with_position_cap(POSITION_CAP))
        .collect();
    let stats = integrate_lanes(jobs[0].method, isa, &problems, |i, s| {
        trackers[i].observe(s)
    })
    .expect("only Rosenbrock methods go on the lanes");
    stats
        .into_iter()
        .zip(trackers)
        .map(|(stats, tracker)| {
            let stats = stats.map_err(AxisFailure::Solver)?;
            let record = if keep {
                tracker.finish()
            } else {
                tracker.finish_transient()
            };
            let record = record.ok_or(AxisFailure::NoStep)?;
            Ok(Arc::new(AxisOutcome { record, stats }))
        })
        .collect()
}

/// The run of `p` from its axes' outcomes; axis A's failure first, as the
/// scalar path integrates A first.
fn finish_run(
    p: &Params,
    jobs: &[AxisJob; 2],
    fresh: &[AxisResult],
    slots: &[Slot; 2],
) -> Result<Run, SimulationError> {
    let outcome = |slot: &Slot, name: AxisName| -> Result<Arc<AxisOutcome>, SimulationError> {
        match slot {
            Slot::Cached(o) => Ok(Arc::clone(o)),
            Slot::Fresh(i) => fresh[*i].clone().map_err(|f| match f {
                AxisFailure::Solver(err) => SimulationError::AxisSolver { axis: name, err },
                AxisFailure::NoStep => SolverError::InvalidInput {
                    reason: "the integration produced no step".into(),
                }
                .into(),
            }),
        }
    };
    let a = outcome(&slots[0], 'A')?;
    let b = outcome(&slots[1], 'B')?;
    run_of_axes(p, jobs, &a, &b, Clock::start(&p.simulation))
}
