//! The uncoupled model (no `coupled` option: paper eqs. 5-6) integrated as
//! two independent axes, each with its own step sizes and error norm, and
//! the metrics of x = x_a + x_b from both dense outputs.
//!
//! One error norm over both axes lets the fast axis's scale hide the slow
//! axis's error; apart, each axis meets the tolerance on its own, and the
//! axis that comes to rest early takes long steps while the other moves.

use super::{Run, SimulationError, Trajectory};
use crate::metrics::{
    axis_position_of, metrics_of_axes, AxisRecord, AxisTracker, Finished, MetricSpec, Replay,
};
use crate::model::{
    axis_absolute_tolerances, axis_idx, AxisModel, AxisSystem, AXIS_LAG, AXIS_STATIC,
};
use crate::ode::{integrate, AnySolver, DenseStep, Method, SolverError, SolverOptions, Stats};
use crate::params::Params;
use nalgebra::{Const, DimMin, SVector};
use serde::Serialize;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Which axis (for messages): 'A' or 'B'.
pub type AxisName = char;

/// The state at an axis's solver failure, with that axis's state names.
pub(super) fn axis_state_text(axis: AxisName, e: &SolverError) -> String {
    let c = axis.to_ascii_lowercase();
    let names = [
        format!("x_{c}"),
        format!("v_{c}"),
        format!("p_{c}1"),
        format!("p_{c}2"),
        format!("xr_{c}"),
        format!("air_{c}"),
    ];
    // Without spool lag the air mass is the fifth state.
    let names = |k: usize, n: usize| {
        if k == 4 && n == 5 {
            &names[5]
        } else {
            &names[k]
        }
    };
    match e.state() {
        Some(y) if !y.is_empty() => {
            let parts: Vec<String> = y
                .iter()
                .enumerate()
                .map(|(k, v)| format!("{} = {v:.6e}", names(k, y.len())))
                .collect();
            format!("; state there: {}", parts.join(", "))
        }
        _ => String::new(),
    }
}

/// Everything the integration of one uncoupled axis reads: the built axis
/// system (its [`AxisModel`] and moving mass, as
/// [`uncoupled_axes`](crate::model::uncoupled_axes) makes them) and the
/// solver settings. An axis is integrated from its job alone (no other
/// parameter is in reach of [`run_axis`]), so two runs whose jobs are equal
/// to the bit take the same steps: what sweep-level reuse keys on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisJob {
    /// The axis's model: cylinder, valve, friction, controller, reference.
    pub axis: AxisModel,
    /// Moving mass (kg).
    pub mass: f64,
    /// The integration method.
    pub method: Method,
    /// Relative tolerance (-), from which the axis's other tolerances are
    /// scaled.
    pub rtol: f64,
    /// Absolute tolerance on the position (m).
    pub atol_position: f64,
    /// Step budget of the integration.
    pub max_steps: usize,
    /// Horizon (s).
    pub t_end: f64,
}

impl AxisJob {
    /// The job of one axis of `p` (from `uncoupled_axes`).
    pub fn new(p: &Params, axis: AxisModel, mass: f64) -> AxisJob {
        let sim = &p.simulation;
        AxisJob {
            axis,
            mass,
            method: sim.method,
            rtol: sim.rtol,
            atol_position: sim.atol_position,
            max_steps: sim.max_steps,
            t_end: sim.t_end,
        }
    }

    pub(super) fn options<const M: usize>(&self) -> SolverOptions<M> {
        SolverOptions::new(self.rtol, axis_absolute_tolerances::<M>(self.atol_position))
            .with_max_steps(self.max_steps)
    }
}

/// One axis's metric record and counters: all a sweep keeps of it.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisOutcome {
    pub(super) record: AxisRecord,
    pub(super) stats: Stats,
}

/// The wall-clock budget shared by both axes of a run.
#[derive(Clone, Copy)]
pub(super) struct Clock {
    started: Instant,
    budget: Option<Duration>,
    limit: f64,
}

impl Clock {
    pub(super) fn start(sim: &crate::params::Simulation) -> Clock {
        Clock {
            started: Instant::now(),
            budget: (sim.max_wall_time > 0.0).then(|| Duration::from_secs_f64(sim.max_wall_time)),
            limit: sim.max_wall_time,
        }
    }

    /// Whether the run has a wall-clock budget (its outcome then depends on
    /// the machine's speed: never reused).
    pub(super) fn is_limited(&self) -> bool {
        self.budget.is_some()
    }

    /// The budget's error if it ran out by step end `t` (s).
    pub(super) fn check(&self, t: f64) -> Result<(), SimulationError> {
        match self.budget {
            Some(b) if self.started.elapsed() > b => Err(SimulationError::WallClockBudget {
                t,
                limit: self.limit,
            }),
            _ => Ok(()),
        }
    }
}

/// Simulates `p` whose axes are `axes` (from
/// [`uncoupled_axes`](crate::model::uncoupled_axes)); samples at `times`
/// (s) when given. With a `cache`, an axis whose job was integrated before
/// takes that outcome (never when sampling or under a wall-clock budget).
pub(super) fn run_split(
    p: &Params,
    axes: [(AxisModel, f64); 2],
    times: Option<Vec<f64>>,
    how: &super::How,
) -> Result<(Run, Option<Trajectory>), SimulationError> {
    let sim = &p.simulation;
    let clock = Clock::start(sim);
    let jobs = axes.map(|(axis, mass)| AxisJob::new(p, axis, mass));
    let cache = how.cache.filter(|_| times.is_none() && !clock.is_limited());
    let cap = how.position_cap;
    let run = |job: &AxisJob, name| -> Result<(Arc<AxisOutcome>, Option<AxisSamples>), _> {
        match cache {
            Some(c) => c
                .get_or_run(job, || {
                    run_axis(job, name, None, clock, cap, Keep::Cached).map(|r| r.0)
                })
                .map(|o| (o, None)),
            None => run_axis(job, name, times.as_deref(), clock, cap, Keep::Once)
                .map(|(o, s)| (Arc::new(o), s)),
        }
    };
    let (a, samples_a) = run(&jobs[0], 'A')?;
    let (b, samples_b) = run(&jobs[1], 'B')?;
    let run = run_of_axes(p, &jobs, &a, &b, clock)?;
    let trajectory = match (times, samples_a, samples_b) {
        (Some(t), Some(sa), Some(sb)) => Some(trajectory(t, sa, sb)),
        _ => None,
    };
    Ok((run, trajectory))
}

/// The run of `p` from its axes' outcomes: the metrics of x = x_a + x_b
/// (integrating `jobs` again when too many steps were taken to keep) and
/// both axes' counters.
pub(super) fn run_of_axes(
    p: &Params,
    jobs: &[AxisJob; 2],
    a: &AxisOutcome,
    b: &AxisOutcome,
    clock: Clock,
) -> Result<Run, SimulationError> {
    let sim = &p.simulation;
    let (target_a, target_b) = crate::model::split_reference(p.setpoint.target, p.setpoint.split);
    let spec = MetricSpec {
        target: p.setpoint.target,
        target_a,
        target_b,
        band: sim.settling_band,
        band_centre: sim.band_centre,
        t_end: sim.t_end,
    };
    let metrics = match metrics_of_axes(&a.record, &b.record, &spec) {
        Finished::Metrics(m) => m,
        Finished::Replay(mut replay) => {
            replay_axes(jobs, &mut replay, clock)?;
            replay.finish()
        }
    };
    let stats = add_stats(&a.stats, &b.stats);
    Ok(Run { metrics, stats })
}

/// Both axes' work together.
fn add_stats(a: &Stats, b: &Stats) -> Stats {
    Stats {
        steps: a.steps + b.steps,
        rejected: a.rejected + b.rejected,
        rhs_evals: a.rhs_evals + b.rhs_evals,
        jacobian_evals: a.jacobian_evals + b.jacobian_evals,
        lu_decompositions: a.lu_decompositions + b.lu_decompositions,
    }
}

/// Whether an axis's outcome goes to a sweep's cache (its steps then in an
/// allocation of their exact size) or serves one run.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Keep {
    Cached,
    Once,
}

/// Integrates one axis from its job alone, with the state size its spool
/// needs, keeping x_c of at most `cap` steps.
pub(super) fn run_axis(
    job: &AxisJob,
    name: AxisName,
    times: Option<&[f64]>,
    clock: Clock,
    cap: usize,
    keep: Keep,
) -> Result<(AxisOutcome, Option<AxisSamples>), SimulationError> {
    if job.axis.lag() {
        let system = AxisSystem::<AXIS_LAG>::new(job.axis.clone(), job.mass);
        integrate_axis(job, &system, name, times, clock, cap, keep)
    } else {
        let system = AxisSystem::<AXIS_STATIC>::new(job.axis.clone(), job.mass);
        integrate_axis(job, &system, name, times, clock, cap, keep)
    }
}

fn integrate_axis<const M: usize>(
    job: &AxisJob,
    system: &AxisSystem<M>,
    name: AxisName,
    times: Option<&[f64]>,
    clock: Clock,
    cap: usize,
    keep: Keep,
) -> Result<(AxisOutcome, Option<AxisSamples>), SimulationError>
where
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    let mut tracker = AxisTracker::<M>::with_position_cap(cap);
    let mut sampler = times.map(AxisSampler::new);
    let mut out_of_time = Ok(());
    let stats = integrate(
        job.method,
        system,
        0.0,
        system.initial_state(),
        job.t_end,
        &job.options::<M>(),
        |s| {
            tracker.observe(s);
            if let Some(sampler) = &mut sampler {
                sampler.observe(system, s);
            }
            out_of_time = clock.check(s.t1());
            if out_of_time.is_err() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )
    .map_err(|err| SimulationError::AxisSolver { axis: name, err })?;
    out_of_time?;
    let record = match keep {
        Keep::Cached => tracker.finish(),
        Keep::Once => tracker.finish_transient(),
    };
    let record = record.ok_or(SolverError::InvalidInput {
        reason: "the integration produced no step".into(),
    })?;
    let samples = sampler.map(|s| s.finish(system));
    Ok((AxisOutcome { record, stats }, samples))
}

/// One axis's x_c steps, one at a time, from its solver.
trait XSteps {
    fn next_x(&mut self) -> Result<Option<DenseStep<1>>, SolverError>;
}

impl<const M: usize> XSteps for AnySolver<'_, M, AxisSystem<M>>
where
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    fn next_x(&mut self) -> Result<Option<DenseStep<1>>, SolverError> {
        Ok(self.step()?.map(axis_position_of))
    }
}

/// Calls `f` with a fresh solver of `job` giving its x_c steps.
fn with_x_steps<R>(
    job: &AxisJob,
    name: AxisName,
    f: impl FnOnce(&mut dyn XSteps) -> Result<R, SimulationError>,
) -> Result<R, SimulationError> {
    let err = |err| SimulationError::AxisSolver { axis: name, err };
    fn solver<'s, const M: usize>(
        job: &AxisJob,
        system: &'s AxisSystem<M>,
    ) -> Result<AnySolver<'s, M, AxisSystem<M>>, SolverError>
    where
        Const<M>: DimMin<Const<M>, Output = Const<M>>,
    {
        let y0 = system.initial_state();
        AnySolver::new(job.method, system, 0.0, y0, job.t_end, &job.options::<M>())
    }
    if job.axis.lag() {
        let system = AxisSystem::<AXIS_LAG>::new(job.axis.clone(), job.mass);
        f(&mut solver(job, &system).map_err(err)?)
    } else {
        let system = AxisSystem::<AXIS_STATIC>::new(job.axis.clone(), job.mass);
        f(&mut solver(job, &system).map_err(err)?)
    }
}

/// The second pass of a run whose axes took too many steps to keep: both
/// axes integrated again in lockstep (always advancing the one that is
/// behind), their common refinement fed to `replay` step by step, exactly
/// as [`metrics_of_axes`] forms it from kept steps. Memory stays O(1).
fn replay_axes(
    jobs: &[AxisJob; 2],
    replay: &mut Replay,
    clock: Clock,
) -> Result<(), SimulationError> {
    with_x_steps(&jobs[0], 'A', |a| {
        with_x_steps(&jobs[1], 'B', |b| lockstep(a, b, replay, clock))
    })
}

fn lockstep(
    a: &mut dyn XSteps,
    b: &mut dyn XSteps,
    replay: &mut Replay,
    clock: Clock,
) -> Result<(), SimulationError> {
    let next = |s: &mut dyn XSteps, axis: AxisName| {
        s.next_x()
            .map_err(|err| SimulationError::AxisSolver { axis, err })
    };
    let (Some(mut sa), Some(mut sb)) = (next(a, 'A')?, next(b, 'B')?) else {
        return Ok(());
    };
    let mut t = sa.t0();
    loop {
        let end = sa.t1().min(sb.t1());
        if end > t {
            replay.observe_axes(t, end, &sa, &sb);
            t = end;
            clock.check(end)?;
        }
        if sa.t1() <= end {
            match next(a, 'A')? {
                Some(s) => sa = s,
                None => return Ok(()),
            }
        }
        if sb.t1() <= end {
            match next(b, 'B')? {
                Some(s) => sb = s,
                None => return Ok(()),
            }
        }
    }
}

/// One axis's trajectory columns at the sample times.
#[derive(Default)]
pub(super) struct AxisSamples {
    x: Vec<f64>,
    v: Vec<f64>,
    p1: Vec<f64>,
    p2: Vec<f64>,
    u: Vec<f64>,
}

/// Samples one axis's dense output as the steps arrive, as the joint
/// model's sampler does: a sample time is evaluated on the first step that
/// reaches it (at a step's end, on its exact end state).
struct AxisSampler<'a, const M: usize> {
    times: &'a [f64],
    next: usize,
    last_end: Option<SVector<f64, M>>,
    samples: AxisSamples,
}

impl<'a, const M: usize> AxisSampler<'a, M> {
    fn new(times: &'a [f64]) -> Self {
        AxisSampler {
            times,
            next: 0,
            last_end: None,
            samples: AxisSamples::default(),
        }
    }

    fn observe(&mut self, system: &AxisSystem<M>, s: &DenseStep<M>) {
        while let Some(&t) = self.times.get(self.next).filter(|&&t| t <= s.t1()) {
            let y = if t >= s.t1() { *s.y1() } else { s.eval(t) };
            self.record(system, &y);
            self.next += 1;
        }
        self.last_end = Some(*s.y1());
    }

    /// The columns; times past the last step take its end state.
    fn finish(mut self, system: &AxisSystem<M>) -> AxisSamples {
        if let Some(y) = self.last_end {
            while self.next < self.times.len() {
                self.record(system, &y);
                self.next += 1;
            }
        }
        self.samples
    }

    fn record(&mut self, system: &AxisSystem<M>, y: &SVector<f64, M>) {
        let s = &mut self.samples;
        s.x.push(y[axis_idx::X]);
        s.v.push(y[axis_idx::V]);
        s.p1.push(y[axis_idx::P1]);
        s.p2.push(y[axis_idx::P2]);
        s.u.push(system.axis_rates(y).voltage);
    }
}

/// The trajectory from both axes' columns.
fn trajectory(t: Vec<f64>, a: AxisSamples, b: AxisSamples) -> Trajectory {
    Trajectory {
        x: a.x.iter().zip(&b.x).map(|(xa, xb)| xa + xb).collect(),
        t,
        x_a: a.x,
        x_b: b.x,
        v_a: a.v,
        v_b: b.v,
        p_a1: a.p1,
        p_a2: a.p2,
        p_b1: b.p1,
        p_b2: b.p2,
        u_a: a.u,
        u_b: b.u,
    }
}
