//! The adaptive driver: the per-step [`Solver`] and the [`integrate`] loop
//! on top of it.

use std::ops::ControlFlow;

use nalgebra::{Const, DimMin, SVector};

use super::control::{error_norm, initial_step, StepController};
use super::dense::DenseStep;
use super::dopri5::Dopri5;
use super::error::SolverError;
use super::method::{StepMethod, StepStart, Trial};
use super::options::{Method, SolverOptions, Stats};
use super::problem::OdeSystem;
use super::rosenbrock::{Rodas4, Rodas4p2, Rodas5p, Rosenbrock};

/// Which kind of failure made the last reduction of h.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Failure {
    ErrorTest,
    NonFinite,
    OutOfDomain,
    Singular,
}

/// Maximum consecutive singular iteration matrices before giving up.
pub(crate) const MAX_SINGULAR: usize = 5;

/// What an integration starts from besides (t0, y0): f(t0, y0), the first
/// step size and the work done to find them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Start<const N: usize> {
    pub(crate) f: SVector<f64, N>,
    pub(crate) h: f64,
    pub(crate) stats: Stats,
}

/// Checks the problem and finds f(t0, y0) and h0 (unless
/// `options.h0`), for [`Solver::new`] and the lanes alike.
pub(crate) fn start<const N: usize, S: OdeSystem<N>>(
    method: Method,
    system: &S,
    t0: f64,
    y0: &SVector<f64, N>,
    t_end: f64,
    options: &SolverOptions<N>,
) -> Result<Start<N>, SolverError> {
    options.validate()?;
    if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
        return Err(SolverError::InvalidInput {
            reason: format!("interval [{t0}, {t_end}] must be finite with t_end ≥ t0"),
        });
    }
    let state = || y0.iter().copied().collect::<Vec<_>>();
    if !y0.iter().all(|v| v.is_finite()) {
        return Err(SolverError::NonFiniteState { t: t0, y: state() });
    }
    if !system.in_domain(y0) {
        return Err(SolverError::OutOfDomain { t: t0, y: state() });
    }
    let mut stats = Stats::default();
    let f = system.rhs(t0, y0);
    stats.rhs_evals += 1;
    if !f.iter().all(|v| v.is_finite()) {
        return Err(SolverError::NonFiniteState { t: t0, y: state() });
    }
    let h = match options.h0 {
        Some(h0) => h0,
        None if t_end == t0 => 0.0,
        None => {
            let (h, evals) = initial_step(
                system,
                t0,
                y0,
                &f,
                method.order(),
                options.rtol,
                &options.atol,
                options.h_max,
            );
            stats.rhs_evals += evals;
            h
        }
    };
    Ok(Start {
        f,
        h: h.min(options.h_max),
        stats,
    })
}

/// Adaptive integration state with the step method `M` (see
/// [`StepMethod`]), advanced one accepted step at a time by
/// [`Solver::step`]; [`integrate`] is a loop on top of it. When the method
/// is only known at run time, use [`AnySolver`].
#[derive(Clone, Debug)]
pub struct Solver<'a, const N: usize, S: OdeSystem<N>, M: StepMethod<N>> {
    method: M,
    system: &'a S,
    options: SolverOptions<N>,
    t: f64,
    t_end: f64,
    y: SVector<f64, N>,
    /// f(t, y), valid if `f_valid`.
    f: SVector<f64, N>,
    f_valid: bool,
    /// Step size to try next.
    h: f64,
    controller: StepController,
    stats: Stats,
    last: DenseStep<N>,
    finished: bool,
}

impl<'a, const N: usize, S: OdeSystem<N>, M: StepMethod<N>> Solver<'a, N, S, M> {
    /// Prepare to integrate `system` from (t0, y0) to `t_end` ≥ t0 with the
    /// method `M`. Evaluates f(t0, y0) and, if `options.h0` is `None`,
    /// chooses h0.
    pub fn new(
        system: &'a S,
        t0: f64,
        y0: SVector<f64, N>,
        t_end: f64,
        options: &SolverOptions<N>,
    ) -> Result<Self, SolverError> {
        let start = start(M::METHOD, system, t0, &y0, t_end, options)?;
        Ok(Self {
            method: M::for_system(system),
            system,
            options: *options,
            t: t0,
            t_end,
            y: y0,
            f: start.f,
            f_valid: true,
            h: start.h,
            controller: M::METHOD.controller(),
            stats: start.stats,
            last: DenseStep::constant(t0, y0),
            finished: t_end == t0,
        })
    }

    /// Current time (end of the last accepted step).
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &SVector<f64, N> {
        &self.y
    }

    /// End of the integration interval.
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// Step size the next trial step will use (before clipping to t_end).
    pub fn next_step_size(&self) -> f64 {
        self.h
    }

    /// Work counters so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The method in use.
    pub fn method(&self) -> Method {
        M::METHOD
    }

    /// Whether t_end has been reached.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The interpolant of the last accepted step (a zero-length step at t0
    /// before the first one).
    pub fn last_step(&self) -> &DenseStep<N> {
        &self.last
    }

    fn error(&self, failure: Failure, h: f64) -> SolverError {
        failure_error(failure, self.t, &self.y, h)
    }

    /// Advance by one accepted step (retrying rejected trial steps
    /// internally) and return its interpolant; `Ok(None)` once t_end has
    /// been reached. The last step ends exactly at t_end.
    pub fn step(&mut self) -> Result<Option<&DenseStep<N>>, SolverError> {
        if self.finished {
            return Ok(None);
        }
        if !self.f_valid {
            self.refresh_rhs()?;
        }
        let mut h = self.h;
        let mut failure = Failure::ErrorTest;
        let mut singular = 0;
        loop {
            self.check_budget()?;
            let last = self.clip_to_end(&mut h);
            if too_small(h, self.t) {
                return Err(self.error(failure, h));
            }
            let at = StepStart {
                system: self.system,
                t: self.t,
                y: &self.y,
                f: &self.f,
            };
            let Some(trial) = self.method.trial(at, h, &mut self.stats) else {
                singular += 1;
                self.stats.rejected += 1;
                if singular > MAX_SINGULAR {
                    return Err(self.error(Failure::Singular, h));
                }
                failure = Failure::Singular;
                h = self.controller.fail(h);
                continue;
            };
            if let Some(kind) = self.unusable(&trial) {
                self.stats.rejected += 1;
                failure = kind;
                h = self.controller.fail(h);
                continue;
            }
            let e = error_norm(
                &trial.err,
                &self.y,
                &trial.y1,
                self.options.rtol,
                &self.options.atol,
            );
            if e <= 1.0 {
                self.accept(trial, h, e, last);
                return Ok(Some(&self.last));
            }
            self.stats.rejected += 1;
            failure = Failure::ErrorTest;
            h = self.controller.reject(h, e);
        }
    }

    /// Evaluates f at the current point (after a step without FSAL).
    fn refresh_rhs(&mut self) -> Result<(), SolverError> {
        self.f = self
            .method
            .rhs_at_start(self.system, self.t, &self.y, &mut self.stats);
        self.stats.rhs_evals += 1;
        self.f_valid = true;
        if !self.f.iter().all(|v| v.is_finite()) {
            return Err(self.error(Failure::NonFinite, self.h));
        }
        Ok(())
    }

    /// Fails once the budget of trial steps is spent.
    fn check_budget(&self) -> Result<(), SolverError> {
        check_budget(&self.stats, self.options.max_steps, self.t, &self.y)
    }

    /// Limits `h` to h_max and, when it (nearly) reaches t_end, stretches it
    /// onto t_end; returns whether this is the last step.
    fn clip_to_end(&self, h: &mut f64) -> bool {
        clip_to_end(h, self.t, self.t_end, self.options.h_max)
    }

    /// Why a trial step cannot be used at all (before the error test).
    fn unusable(&self, trial: &Trial<N>) -> Option<Failure> {
        unusable(self.system, trial)
    }

    /// Moves to the end of the accepted trial step of size `h` with error
    /// norm `e`.
    fn accept(&mut self, trial: Trial<N>, h: f64, e: f64, last: bool) {
        self.stats.steps += 1;
        self.h = self.controller.accept(h, e);
        let t1 = if last { self.t_end } else { self.t + h };
        let at = StepStart {
            system: self.system,
            t: self.t,
            y: &self.y,
            f: &self.f,
        };
        // Built in place: the interpolant is a few hundred bytes.
        self.method.accept_into(at, h, &trial.y1, &mut self.last);
        if last {
            self.last.set_end_time(t1);
        }
        self.t = t1;
        self.y = trial.y1;
        match trial.f1 {
            Some(f1) => self.f = f1,
            None => self.f_valid = false,
        }
        self.finished = last;
    }
}

/// The error of a failure at (t, y) after a reduction to step size `h`.
pub(crate) fn failure_error<const N: usize>(
    failure: Failure,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
) -> SolverError {
    let y = y.iter().copied().collect();
    match failure {
        Failure::ErrorTest => SolverError::StepSizeTooSmall { t, h, y },
        Failure::NonFinite => SolverError::NonFiniteState { t, y },
        Failure::OutOfDomain => SolverError::OutOfDomain { t, y },
        Failure::Singular => SolverError::SingularMatrix { t, y },
    }
}

/// Fails once `stats` shows `max_steps` trial steps (at (t, y)).
#[inline]
pub(crate) fn check_budget<const N: usize>(
    stats: &Stats,
    max_steps: usize,
    t: f64,
    y: &SVector<f64, N>,
) -> Result<(), SolverError> {
    let attempts = stats.steps + stats.rejected;
    if attempts >= max_steps {
        return Err(SolverError::TooManySteps {
            t,
            steps: attempts,
            y: y.iter().copied().collect(),
        });
    }
    Ok(())
}

/// Limits `h` to `h_max` and, when it (nearly) reaches `t_end` from `t`,
/// stretches it onto t_end rather than leave a sliver (as dopri5.f);
/// returns whether this is the last step.
#[inline]
pub(crate) fn clip_to_end(h: &mut f64, t: f64, t_end: f64, h_max: f64) -> bool {
    *h = h.min(h_max);
    let remaining = t_end - t;
    let last = 1.01 * *h >= remaining;
    if last {
        *h = remaining;
    }
    last
}

/// Whether a trial step that may hold the smallest step size is too small
/// to take at `t` (below round-off of t, or underflowing).
#[inline]
pub(crate) fn too_small(h: f64, t: f64) -> bool {
    !(h > 10.0 * f64::EPSILON * t.abs() && h > 1e-300)
}

/// Why a trial step cannot be used at all (before the error test).
#[inline]
pub(crate) fn unusable<const N: usize, S: OdeSystem<N>>(
    system: &S,
    trial: &Trial<N>,
) -> Option<Failure> {
    let finite = trial.y1.iter().all(|v| v.is_finite())
        && trial.err.iter().all(|v| v.is_finite())
        && trial.f1.is_none_or(|f| f.iter().all(|v| v.is_finite()));
    if !finite {
        Some(Failure::NonFinite)
    } else if !system.in_domain(&trial.y1) {
        Some(Failure::OutOfDomain)
    } else {
        None
    }
}

/// Integrate `system` from (t0, y0) to t_end with `method`, calling
/// `observer` once per accepted step with that step's interpolant (the last
/// one ends exactly at t_end). If the observer returns
/// `ControlFlow::Break(())` the integration stops there and the statistics
/// so far are returned as `Ok`. The method is chosen here, once; the step
/// loop is specialised to it.
///
/// # Example
///
/// Exponential decay y' = −k y, y(0) = 1 (k in 1/s), against its solution
/// exp(−k t), at every step end and at the middle of every step (the
/// interpolant):
///
/// ```
/// use std::ops::ControlFlow;
/// use nalgebra::{SMatrix, SVector};
/// use pneuma_core::ode::{integrate, Method, OdeSystem, SolverOptions};
///
/// struct Decay {
///     k: f64, // 1/s
/// }
/// impl OdeSystem<1> for Decay {
///     fn rhs(&self, _t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
///         -self.k * y
///     }
///     fn jacobian(&self, _t: f64, _y: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
///         SMatrix::<f64, 1, 1>::new(-self.k)
///     }
/// }
///
/// let decay = Decay { k: 2.0 };
/// let rtol = 1e-8;
/// let options = SolverOptions::uniform(rtol, 1e-12);
/// let exact = |t: f64| (-decay.k * t).exp();
/// let mut worst = 0.0f64;
/// let stats = integrate(Method::Rodas4, &decay, 0.0, SVector::from([1.0]), 3.0, &options, |step| {
///     let mid = 0.5 * (step.t0() + step.t1());
///     worst = worst
///         .max((step.y1()[0] - exact(step.t1())).abs())
///         .max((step.eval(mid)[0] - exact(mid)).abs());
///     ControlFlow::Continue(())
/// })
/// .unwrap();
/// // The controller keeps each step's local error below rtol |y| + atol and
/// // the decay damps earlier errors, so the global error stays below rtol:
/// // measured 4.6e-10 (175 steps). The bound 2e-9 is 4 times that; an order
/// // loss of the method or of its 3rd-order interpolant would show as 1e-7
/// // and more.
/// assert!(worst < 2e-9, "max error {worst:e}");
/// assert!(stats.steps > 10 && stats.rejected < stats.steps);
/// ```
pub fn integrate<const N: usize, S, F>(
    method: Method,
    system: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    options: &SolverOptions<N>,
    observer: F,
) -> Result<Stats, SolverError>
where
    S: OdeSystem<N>,
    F: FnMut(&DenseStep<N>) -> ControlFlow<()>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    match method {
        Method::Rodas4 => integrate_with::<N, S, F, Rosenbrock<N, 6, Rodas4>>(
            system, t0, y0, t_end, options, observer,
        ),
        Method::Rodas4p2 => integrate_with::<N, S, F, Rosenbrock<N, 6, Rodas4p2>>(
            system, t0, y0, t_end, options, observer,
        ),
        Method::Rodas5p => integrate_with::<N, S, F, Rosenbrock<N, 8, Rodas5p>>(
            system, t0, y0, t_end, options, observer,
        ),
        Method::Dopri5 => {
            integrate_with::<N, S, F, Dopri5<N>>(system, t0, y0, t_end, options, observer)
        }
    }
}

/// [`integrate`] with the method `M` known at compile time.
pub fn integrate_with<const N: usize, S, F, M>(
    system: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    options: &SolverOptions<N>,
    mut observer: F,
) -> Result<Stats, SolverError>
where
    S: OdeSystem<N>,
    F: FnMut(&DenseStep<N>) -> ControlFlow<()>,
    M: StepMethod<N>,
{
    let mut solver = Solver::<N, S, M>::new(system, t0, y0, t_end, options)?;
    while let Some(step) = solver.step()? {
        if observer(step).is_break() {
            break;
        }
    }
    Ok(*solver.stats())
}

/// A [`Solver`] whose method is chosen at run time from a [`Method`]: the
/// same stepping API, dispatched once per call to the specialised solver.
#[derive(Clone, Debug)]
pub enum AnySolver<'a, const N: usize, S: OdeSystem<N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// Rodas4.
    Rodas4(Solver<'a, N, S, Rosenbrock<N, 6, Rodas4>>),
    /// Rodas4P2.
    Rodas4p2(Solver<'a, N, S, Rosenbrock<N, 6, Rodas4p2>>),
    /// Rodas5P.
    Rodas5p(Solver<'a, N, S, Rosenbrock<N, 8, Rodas5p>>),
    /// DOPRI5.
    Dopri5(Solver<'a, N, S, Dopri5<N>>),
}

/// `$body` with `$s` bound to the specialised solver inside `$any`.
macro_rules! each_solver {
    ($any:expr, $s:ident => $body:expr) => {
        match $any {
            AnySolver::Rodas4($s) => $body,
            AnySolver::Rodas4p2($s) => $body,
            AnySolver::Rodas5p($s) => $body,
            AnySolver::Dopri5($s) => $body,
        }
    };
}

impl<'a, const N: usize, S: OdeSystem<N>> AnySolver<'a, N, S>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// [`Solver::new`] with `method`.
    pub fn new(
        method: Method,
        system: &'a S,
        t0: f64,
        y0: SVector<f64, N>,
        t_end: f64,
        options: &SolverOptions<N>,
    ) -> Result<Self, SolverError> {
        Ok(match method {
            Method::Rodas4 => Self::Rodas4(Solver::new(system, t0, y0, t_end, options)?),
            Method::Rodas4p2 => Self::Rodas4p2(Solver::new(system, t0, y0, t_end, options)?),
            Method::Rodas5p => Self::Rodas5p(Solver::new(system, t0, y0, t_end, options)?),
            Method::Dopri5 => Self::Dopri5(Solver::new(system, t0, y0, t_end, options)?),
        })
    }

    /// [`Solver::step`].
    pub fn step(&mut self) -> Result<Option<&DenseStep<N>>, SolverError> {
        each_solver!(self, s => s.step())
    }

    /// [`Solver::t`].
    pub fn t(&self) -> f64 {
        each_solver!(self, s => s.t())
    }

    /// [`Solver::y`].
    pub fn y(&self) -> &SVector<f64, N> {
        each_solver!(self, s => s.y())
    }

    /// [`Solver::t_end`].
    pub fn t_end(&self) -> f64 {
        each_solver!(self, s => s.t_end())
    }

    /// [`Solver::next_step_size`].
    pub fn next_step_size(&self) -> f64 {
        each_solver!(self, s => s.next_step_size())
    }

    /// [`Solver::stats`].
    pub fn stats(&self) -> &Stats {
        each_solver!(self, s => s.stats())
    }

    /// [`Solver::method`].
    pub fn method(&self) -> Method {
        each_solver!(self, s => s.method())
    }

    /// [`Solver::is_finished`].
    pub fn is_finished(&self) -> bool {
        each_solver!(self, s => s.is_finished())
    }

    /// [`Solver::last_step`].
    pub fn last_step(&self) -> &DenseStep<N> {
        each_solver!(self, s => s.last_step())
    }
}
