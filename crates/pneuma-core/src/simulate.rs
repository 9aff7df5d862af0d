//! One call from parameters to a step response: validate, integrate, measure.

use crate::config::ConfigError;
use crate::metrics::{positions_of, Finished, MetricSpec, Metrics, MetricsTracker, POSITION_CAP};
use crate::model::{self, idx, split_reference, PneumaticModel, N_LAG, N_STATIC};
use crate::ode::{integrate, DenseStep, SolverError, SolverOptions, Stats};
use crate::params::Params;
use nalgebra::{Const, DimMin, SVector};
use serde::Serialize;
use std::ops::ControlFlow;

mod lanes;
mod reuse;
mod split;

pub use lanes::{joint_on_lanes, lanes_pay_off, simulate_many};
pub use reuse::{lookup_hashes, AxisCache, DEFAULT_REUSE_BUDGET};
pub use split::{AxisJob, AxisOutcome};

/// Why a run produced no metrics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// The parameters cannot be used (the key and the reason).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The solver failed on the joint system.
    #[error("solver failed: {err}{}", state_text(err))]
    Solver {
        /// What the solver reported.
        err: SolverError,
    },
    /// The solver failed on one axis integrated on its own (uncoupled
    /// profile: the axes are independent systems).
    #[error("solver failed on axis {axis}: {err}{}", split::axis_state_text(*axis, err))]
    AxisSolver {
        /// `'a'` or `'b'`.
        axis: char,
        /// What the solver reported.
        err: SolverError,
    },
    /// The run's wall-clock budget (`simulation.max_wall_time`) ran out.
    #[error("wall-clock budget of {limit} s exceeded at t = {t:.6} s")]
    WallClockBudget {
        /// Simulated time reached (s).
        t: f64,
        /// The budget (s).
        limit: f64,
    },
}

impl From<SolverError> for SimulationError {
    fn from(err: SolverError) -> Self {
        SimulationError::Solver { err }
    }
}

/// The state at a solver failure, with the state names (SI, Pa absolute).
fn state_text(e: &SolverError) -> String {
    match e.state() {
        Some(y) if !y.is_empty() => {
            let parts: Vec<String> = crate::model::idx::NAMES
                .iter()
                .zip(y)
                .map(|(n, v)| format!("{n} = {v:.6e}"))
                .collect();
            format!("; state there: {}", parts.join(", "))
        }
        _ => String::new(),
    }
}

/// Result of one run: the metrics and what the integrator did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// The step-response metrics.
    pub metrics: Metrics,
    /// Work counters of the integration(s).
    pub stats: Stats,
}

/// A trajectory sampled on a uniform grid from the dense output.
/// SI units; pressures absolute; voltages in V.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Trajectory {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Load position x = x_a + x_b (m).
    pub x: Vec<f64>,
    /// Position of piston A (m).
    pub x_a: Vec<f64>,
    /// Position of piston B relative to its barrel (m).
    pub x_b: Vec<f64>,
    /// Velocity of piston A (m/s).
    pub v_a: Vec<f64>,
    /// Velocity of piston B (m/s).
    pub v_b: Vec<f64>,
    /// Cap-side pressure of A (Pa absolute).
    pub p_a1: Vec<f64>,
    /// Rod-side pressure of A (Pa absolute).
    pub p_a2: Vec<f64>,
    /// Cap-side pressure of B (Pa absolute).
    pub p_b1: Vec<f64>,
    /// Rod-side pressure of B (Pa absolute).
    pub p_b2: Vec<f64>,
    /// Coil voltage of A's valve (V).
    pub u_a: Vec<f64>,
    /// Coil voltage of B's valve (V).
    pub u_b: Vec<f64>,
}

impl Trajectory {
    /// Column names in CSV order.
    pub const COLUMNS: [&'static str; 12] = [
        "t", "x", "x_a", "x_b", "v_a", "v_b", "p_a1", "p_a2", "p_b1", "p_b2", "u_a", "u_b",
    ];

    /// The columns in `COLUMNS` order.
    pub fn columns(&self) -> [&[f64]; 12] {
        [
            &self.t, &self.x, &self.x_a, &self.x_b, &self.v_a, &self.v_b, &self.p_a1, &self.p_a2,
            &self.p_b1, &self.p_b2, &self.u_a, &self.u_b,
        ]
    }

    /// The columns in `COLUMNS` order, moved out.
    pub fn into_columns(self) -> [Vec<f64>; 12] {
        [
            self.t, self.x, self.x_a, self.x_b, self.v_a, self.v_b, self.p_a1, self.p_a2,
            self.p_b1, self.p_b2, self.u_a, self.u_b,
        ]
    }
}

/// How a run is carried out, beyond its parameters: an axis cache to reuse
/// identical axis runs from (uncoupled profiles only), and the most steps
/// whose positions are kept before the settling and rise times are found in
/// a second pass. Neither changes a single bit of the results.
#[derive(Clone, Copy)]
struct How<'a> {
    cache: Option<&'a AxisCache>,
    position_cap: usize,
}

const PLAIN: How<'static> = How {
    cache: None,
    position_cap: POSITION_CAP,
};

/// Simulates one design and returns its metrics.
pub fn simulate(params: &Params) -> Result<Run, SimulationError> {
    run_times(params, None, &PLAIN).map(|(r, _)| r)
}

/// [`simulate`], taking each axis of an uncoupled profile from `cache` when
/// an identical axis ([`AxisJob`]) was integrated before, and storing it
/// there otherwise: the same result, bit for bit.
pub fn simulate_reusing(params: &Params, cache: &AxisCache) -> Result<Run, SimulationError> {
    let how = How {
        cache: Some(cache),
        ..PLAIN
    };
    run_times(params, None, &how).map(|(r, _)| r)
}

/// [`simulate`] keeping the positions of at most `cap` steps before the
/// settling and rise times are found in a second pass (the default is
/// [`POSITION_CAP`]); for tests that both routes give the same bits.
#[doc(hidden)]
pub fn simulate_with_position_cap(params: &Params, cap: usize) -> Result<Run, SimulationError> {
    let how = How {
        position_cap: cap,
        ..PLAIN
    };
    run_times(params, None, &how).map(|(r, _)| r)
}

/// Simulates one design as one joint system of both axes, whatever the
/// profile: the path a coupled profile takes, and the one every profile
/// took before uncoupled axes were integrated apart. For comparisons
/// (benchmarks, tests); [`simulate`] is the one to use.
pub fn simulate_joint(params: &Params) -> Result<Run, SimulationError> {
    params.validate()?;
    joint(params, None, POSITION_CAP).map(|(r, _)| r)
}

/// The most samples a trajectory may have (12 columns of 8 bytes: about
/// 1 GB), so that a tiny `dt` or a long horizon is refused up front.
pub const MAX_SAMPLES: usize = 10_000_000;

/// Simulates one design and also samples the trajectory every `dt` seconds
/// from t = 0 to t_end inclusive.
pub fn simulate_sampled(params: &Params, dt: f64) -> Result<(Run, Trajectory), SimulationError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ConfigError::invalid(
            "dt",
            format!("{dt:?}"),
            "must be a positive number of seconds",
        )
        .into());
    }
    params.validate()?;
    let samples = (params.simulation.t_end / dt).floor() + 1.0;
    if samples.is_nan() || samples > MAX_SAMPLES as f64 {
        return Err(ConfigError::invalid(
            "dt",
            format!("{dt:?}"),
            format!(
                "t_end / dt gives {samples:.3e} samples; at most {MAX_SAMPLES} (raise dt or lower simulation.t_end)"
            ),
        )
        .into());
    }
    let times = Some(grid_times(dt, params.simulation.t_end));
    run_times(params, times, &PLAIN).map(|(r, t)| (r, t.unwrap_or_default()))
}

/// Simulates one design and samples the dense output at the given `times`
/// (s; non-decreasing, within 0..=t_end; no resampling between them).
pub fn simulate_at(params: &Params, times: &[f64]) -> Result<(Run, Trajectory), SimulationError> {
    params.validate()?;
    let t_end = params.simulation.t_end;
    let ordered = times.windows(2).all(|w| w[0] <= w[1]);
    let inside = times.iter().all(|&t| (0.0..=t_end).contains(&t));
    if !(ordered && inside && times.len() <= MAX_SAMPLES) {
        return Err(ConfigError::invalid(
            "times",
            format!("{} times", times.len()),
            format!("must be non-decreasing, within 0..={t_end} s and at most {MAX_SAMPLES}"),
        )
        .into());
    }
    let times = Some(times.to_vec());
    run_times(params, times, &PLAIN).map(|(r, t)| (r, t.unwrap_or_default()))
}

/// Validates, then integrates the axes apart (uncoupled profiles) or as one
/// system, sampling at `times` when given: the one validation of
/// [`simulate`], [`simulate_reusing`] and the lanes' scalar fallback (it
/// costs about 0.8 µs, so the callers do not repeat it).
fn run_times(
    params: &Params,
    times: Option<Vec<f64>>,
    how: &How,
) -> Result<(Run, Option<Trajectory>), SimulationError> {
    params.validate()?;
    if let Some(axes) = model::uncoupled_axes(params) {
        return split::run_split(params, axes, times, how);
    }
    joint(params, times, how.position_cap)
}

/// The whole model as one system of 10 or 12 states.
fn joint(
    params: &Params,
    times: Option<Vec<f64>>,
    cap: usize,
) -> Result<(Run, Option<Trajectory>), SimulationError> {
    if params.has_spool_lag() {
        run_n::<N_LAG>(params, times, cap)
    } else {
        run_n::<N_STATIC>(params, times, cap)
    }
}

fn run_n<const N: usize>(
    p: &Params,
    times: Option<Vec<f64>>,
    cap: usize,
) -> Result<(Run, Option<Trajectory>), SimulationError>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let sim = &p.simulation;
    let system = PneumaticModel::<N>::new(p)?;
    let options = joint_options::<N>(sim);
    let clock = split::Clock::start(sim);
    // Metrics and the sampled trajectory on the fly: at most `cap` steps'
    // positions are kept.
    let mut tracker = MetricsTracker::<N>::with_position_cap(cap);
    let mut sampler = times.map(Sampler::new);
    let stats = integrate_checked(&system, &options, sim, clock, |s| {
        tracker.observe(s);
        if let Some(sampler) = &mut sampler {
            sampler.observe(&system, s);
        }
    })?;
    let metrics = joint_metrics(p, &system, &options, clock, tracker)?;
    let trajectory = sampler.map(|s| s.finish(&system));
    Ok((Run { metrics, stats }, trajectory))
}

/// The solver options of the joint model of `sim`'s run (tolerances scaled
/// from rtol and the position's atol, the step budget), as `simulate` and
/// the lanes integrate it.
pub fn joint_options<const N: usize>(sim: &crate::params::Simulation) -> SolverOptions<N> {
    SolverOptions::new(sim.rtol, model::absolute_tolerances::<N>(sim.atol_position))
        .with_max_steps(sim.max_steps)
}

/// The joint model `system` of `sim`'s run as a problem for the lanes:
/// from its initial state at t = 0 to t_end, with [`joint_options`].
pub fn joint_problem<'a, const N: usize>(
    system: &'a PneumaticModel<N>,
    sim: &crate::params::Simulation,
) -> crate::ode::LaneProblem<'a, N, PneumaticModel<N>> {
    crate::ode::LaneProblem {
        system,
        t0: 0.0,
        y0: system.initial_state(),
        t_end: sim.t_end,
        options: joint_options::<N>(sim),
    }
}

/// The metrics of a joint run of `p` from the `tracker` that saw all its
/// steps; when they were too many to keep, the same steps again (the
/// integration repeated) for the settling and rise times. Shared by the
/// scalar path and the lanes ([`simulate_many`]).
fn joint_metrics<const N: usize>(
    p: &Params,
    system: &PneumaticModel<N>,
    options: &SolverOptions<N>,
    clock: split::Clock,
    tracker: MetricsTracker<N>,
) -> Result<Metrics, SimulationError>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let sim = &p.simulation;
    let (target_a, target_b) = split_reference(p.setpoint.target, p.setpoint.split);
    let spec = MetricSpec {
        target: p.setpoint.target,
        target_a,
        target_b,
        band: sim.settling_band,
        band_centre: sim.band_centre,
        t_end: sim.t_end,
    };
    let finished = tracker.finish(&spec).ok_or(SolverError::InvalidInput {
        reason: "the integration produced no step".into(),
    })?;
    Ok(match finished {
        Finished::Metrics(m) => m,
        // Too many steps to keep: the same steps again, y_final now known.
        Finished::Replay(mut replay) => {
            integrate_checked(system, options, sim, clock, |s| {
                replay.observe(&positions_of(s))
            })?;
            replay.finish()
        }
    })
}

/// Integrates the joint model from its initial state to t_end, giving each
/// accepted step to `observe`, within the run's wall-clock budget.
fn integrate_checked<const N: usize>(
    system: &PneumaticModel<N>,
    options: &SolverOptions<N>,
    sim: &crate::params::Simulation,
    clock: split::Clock,
    mut observe: impl FnMut(&DenseStep<N>),
) -> Result<Stats, SimulationError>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut out_of_time = Ok(());
    let stats = integrate(
        sim.method,
        system,
        0.0,
        system.initial_state(),
        sim.t_end,
        options,
        |s| {
            observe(s);
            out_of_time = clock.check(s.t1());
            if out_of_time.is_err() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )?;
    out_of_time.map(|()| stats)
}

/// The sample times k dt, k = 0, 1, ..., and t_end (s).
fn grid_times(dt: f64, t_end: f64) -> Vec<f64> {
    let n = (t_end / dt * (1.0 + 1e-12)).floor() as usize;
    let mut times: Vec<f64> = (0..=n).map(|k| (k as f64 * dt).min(t_end)).collect();
    if times.last().is_some_and(|&t| t_end - t > 1e-9 * dt) {
        times.push(t_end);
    }
    times
}

/// Samples the dense output at given times as the steps arrive: a sample
/// time is evaluated on the first step that reaches it (at a step's end,
/// on its exact end state).
struct Sampler<const N: usize> {
    times: Vec<f64>,
    next: usize,
    last_end: Option<SVector<f64, N>>,
    trajectory: Trajectory,
}

impl<const N: usize> Sampler<N> {
    fn new(times: Vec<f64>) -> Self {
        Sampler {
            times,
            next: 0,
            last_end: None,
            trajectory: Trajectory::default(),
        }
    }

    fn observe(&mut self, system: &PneumaticModel<N>, s: &DenseStep<N>) {
        while let Some(&t) = self.times.get(self.next).filter(|&&t| t <= s.t1()) {
            let y = if t >= s.t1() { *s.y1() } else { s.eval(t) };
            self.record(system, t, &y);
            self.next += 1;
        }
        self.last_end = Some(*s.y1());
    }

    /// The trajectory; times past the last step take its end state.
    fn finish(mut self, system: &PneumaticModel<N>) -> Trajectory {
        if let Some(y) = self.last_end {
            while let Some(&t) = self.times.get(self.next) {
                self.record(system, t, &y);
                self.next += 1;
            }
        }
        self.trajectory
    }

    fn record(&mut self, system: &PneumaticModel<N>, t: f64, y: &SVector<f64, N>) {
        let (ra, rb) = system.axis_rates(y);
        let tr = &mut self.trajectory;
        tr.t.push(t);
        tr.x.push(y[idx::X_A] + y[idx::X_B]);
        tr.x_a.push(y[idx::X_A]);
        tr.x_b.push(y[idx::X_B]);
        tr.v_a.push(y[idx::V_A]);
        tr.v_b.push(y[idx::V_B]);
        tr.p_a1.push(y[idx::P_A1]);
        tr.p_a2.push(y[idx::P_A2]);
        tr.p_b1.push(y[idx::P_B1]);
        tr.p_b2.push(y[idx::P_B2]);
        tr.u_a.push(ra.voltage);
        tr.u_b.push(rb.voltage);
    }
}
