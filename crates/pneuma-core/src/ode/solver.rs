//! The adaptive driver: method choice, options, statistics, errors, the
//! per-step [`Solver`] and the [`integrate`] loop on top of it.

use std::fmt;
use std::ops::ControlFlow;

use nalgebra::{Const, DimMin, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::control::{error_norm, initial_step, ControllerKind, StepController};
use super::dense::DenseStep;
use super::dopri5::dopri5_step;
use super::problem::OdeSystem;
use super::rosenbrock::rodas4_step;
use super::tableau::{DOPRI5, RODAS4};

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Rodas4 (stiff, L-stable Rosenbrock, order 4(3)); needs the Jacobian.
    Rodas4,
    /// Dormand-Prince 5(4) (explicit, non-stiff problems only).
    Dopri5,
}

impl Method {
    /// Classical order of the propagated solution.
    pub fn order(self) -> u32 {
        match self {
            Method::Rodas4 => RODAS4.order,
            Method::Dopri5 => DOPRI5.order,
        }
    }

    /// Lower-case name, as in serialised options ("rodas4", "dopri5").
    pub fn name(self) -> &'static str {
        match self {
            Method::Rodas4 => "rodas4",
            Method::Dopri5 => "dopri5",
        }
    }

    fn embedded_order(self) -> u32 {
        match self {
            Method::Rodas4 => RODAS4.embedded_order,
            Method::Dopri5 => DOPRI5.embedded_order,
        }
    }

    fn controller(self) -> StepController {
        match self {
            Method::Rodas4 => {
                StepController::new(ControllerKind::Predictive, self.embedded_order())
            }
            Method::Dopri5 => {
                StepController::new(ControllerKind::Pi { beta: 0.04 }, self.embedded_order())
            }
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Tolerances and limits of an adaptive integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions<const N: usize> {
    /// Relative tolerance (dimensionless), shared by all components.
    pub rtol: f64,
    /// Absolute tolerance of each component, in that component's unit; must
    /// be > 0 (it is the error scale of a component passing through zero).
    pub atol: SVector<f64, N>,
    /// Initial step size (units of t); `None` selects it automatically
    /// (Hairer's algorithm).
    pub h0: Option<f64>,
    /// Largest step size allowed (units of t); `f64::INFINITY` for none.
    pub h_max: f64,
    /// Budget of trial steps (accepted + rejected).
    pub max_steps: usize,
}

impl<const N: usize> SolverOptions<N> {
    /// Options with the given tolerances, automatic h0, no h_max and a
    /// budget of 100 000 trial steps.
    pub fn new(rtol: f64, atol: SVector<f64, N>) -> Self {
        Self {
            rtol,
            atol,
            h0: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
        }
    }

    /// [`SolverOptions::new`] with the same absolute tolerance everywhere.
    pub fn uniform(rtol: f64, atol: f64) -> Self {
        Self::new(rtol, SVector::repeat(atol))
    }

    /// Set the initial step size.
    pub fn with_h0(mut self, h0: f64) -> Self {
        self.h0 = Some(h0);
        self
    }

    /// Set the largest step size.
    pub fn with_h_max(mut self, h_max: f64) -> Self {
        self.h_max = h_max;
        self
    }

    /// Set the trial-step budget.
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }

    fn validate(&self) -> Result<(), SolverError> {
        let bad = |reason: String| Err(SolverError::InvalidInput { reason });
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return bad(format!("rtol = {} must be finite and ≥ 0", self.rtol));
        }
        if let Some(i) = (0..N).find(|&i| !(self.atol[i].is_finite() && self.atol[i] > 0.0)) {
            return bad(format!(
                "atol[{i}] = {} must be finite and > 0",
                self.atol[i]
            ));
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad(format!("h_max = {} must be > 0", self.h_max));
        }
        if let Some(h0) = self.h0 {
            if !(h0.is_finite() && h0 > 0.0) {
                return bad(format!("h0 = {h0} must be finite and > 0"));
            }
        }
        Ok(())
    }
}

/// Work counters of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected trial steps (error test, non-finite or out-of-domain state,
    /// singular matrix).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Jacobian evaluations.
    pub jacobian_evals: usize,
    /// LU decompositions.
    pub lu_decompositions: usize,
}

/// Why an integration stopped before t_end. Every variant carries the time
/// `t` and the last accepted state `y` there.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    /// The error test kept failing down to a step size at the rounding
    /// level of t: the problem is too stiff for the method, has a
    /// singularity, or the tolerances are unattainable.
    #[error("step size {h:.3e} s too small at t = {} s", Sig(*t))]
    StepSizeTooSmall { t: f64, h: f64, y: Vec<f64> },
    /// The trial-step budget `max_steps` was used up.
    #[error("more than {steps} trial steps needed; stopped at t = {} s", Sig(*t))]
    TooManySteps { t: f64, steps: usize, y: Vec<f64> },
    /// The state or the right-hand side became NaN or infinite, even with
    /// the smallest step sizes.
    #[error("state became NaN or infinite after t = {} s (the solution blows up or the model is undefined there)", Sig(*t))]
    NonFiniteState { t: f64, y: Vec<f64> },
    /// The iteration matrix I/(γh) − J stayed singular while h was reduced.
    #[error("iteration matrix I/(γh) − J is singular at t = {} s (check the Jacobian)", Sig(*t))]
    SingularMatrix { t: f64, y: Vec<f64> },
    /// Every trial step left the system's domain (`OdeSystem::in_domain`).
    #[error("state leaves the model's domain after t = {} s even with the smallest step sizes", Sig(*t))]
    OutOfDomain { t: f64, y: Vec<f64> },
    /// Invalid options or interval.
    #[error("invalid solver input: {reason}")]
    InvalidInput { reason: String },
}

impl SolverError {
    /// Time at which the integration stopped, if it started at all.
    pub fn t(&self) -> Option<f64> {
        match self {
            SolverError::StepSizeTooSmall { t, .. }
            | SolverError::TooManySteps { t, .. }
            | SolverError::NonFiniteState { t, .. }
            | SolverError::SingularMatrix { t, .. }
            | SolverError::OutOfDomain { t, .. } => Some(*t),
            SolverError::InvalidInput { .. } => None,
        }
    }

    /// Last accepted state, if the integration started at all.
    pub fn state(&self) -> Option<&[f64]> {
        match self {
            SolverError::StepSizeTooSmall { y, .. }
            | SolverError::TooManySteps { y, .. }
            | SolverError::NonFiniteState { y, .. }
            | SolverError::SingularMatrix { y, .. }
            | SolverError::OutOfDomain { y, .. } => Some(y),
            SolverError::InvalidInput { .. } => None,
        }
    }
}

/// Formats a time with 6 significant digits, without exponent in the
/// usual range (e.g. "0.0123", "4.5", "1.00000e11").
struct Sig(f64);

impl fmt::Display for Sig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&a) {
            // Round to 6 significant digits, then print the shortest form.
            let digits = if v == 0.0 || !v.is_finite() {
                0
            } else {
                (5 - a.log10().floor() as i32).max(0)
            };
            let s = format!("{v:.*}", digits as usize);
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            f.write_str(s)
        } else {
            write!(f, "{v:.5e}")
        }
    }
}

/// Which kind of failure made the last reduction of h.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Failure {
    ErrorTest,
    NonFinite,
    OutOfDomain,
    Singular,
}

/// Maximum consecutive singular iteration matrices before giving up.
const MAX_SINGULAR: usize = 5;

/// Adaptive integration state, advanced one accepted step at a time by
/// [`Solver::step`]; [`integrate`] is a loop on top of it.
#[derive(Clone, Debug)]
pub struct Solver<'a, const N: usize, S: OdeSystem<N>> {
    method: Method,
    system: &'a S,
    options: SolverOptions<N>,
    t: f64,
    t_end: f64,
    y: SVector<f64, N>,
    /// f(t, y), valid if `f_valid`.
    f: SVector<f64, N>,
    f_valid: bool,
    /// ∂f/∂y and ∂f/∂t at (t, y), valid if `jac_valid` (Rodas4 only).
    jac: SMatrix<f64, N, N>,
    ft: SVector<f64, N>,
    jac_valid: bool,
    /// Step size to try next.
    h: f64,
    controller: StepController,
    stats: Stats,
    last: DenseStep<N>,
    finished: bool,
}

impl<'a, const N: usize, S: OdeSystem<N>> Solver<'a, N, S>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// Prepare to integrate `system` from (t0, y0) to `t_end` ≥ t0.
    /// Evaluates f(t0, y0) and, if `options.h0` is `None`, chooses h0.
    pub fn new(
        method: Method,
        system: &'a S,
        t0: f64,
        y0: SVector<f64, N>,
        t_end: f64,
        options: &SolverOptions<N>,
    ) -> Result<Self, SolverError> {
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
        if !system.in_domain(&y0) {
            return Err(SolverError::OutOfDomain { t: t0, y: state() });
        }
        let mut stats = Stats::default();
        let f = system.rhs(t0, &y0);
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
                    &y0,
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
        Ok(Self {
            method,
            system,
            options: *options,
            t: t0,
            t_end,
            y: y0,
            f,
            f_valid: true,
            jac: SMatrix::zeros(),
            ft: SVector::zeros(),
            jac_valid: false,
            h: h.min(options.h_max),
            controller: method.controller(),
            stats,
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
        self.method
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
        let (t, y) = (self.t, self.y.iter().copied().collect());
        match failure {
            Failure::ErrorTest => SolverError::StepSizeTooSmall { t, h, y },
            Failure::NonFinite => SolverError::NonFiniteState { t, y },
            Failure::OutOfDomain => SolverError::OutOfDomain { t, y },
            Failure::Singular => SolverError::SingularMatrix { t, y },
        }
    }

    /// Advance by one accepted step (retrying rejected trial steps
    /// internally) and return its interpolant; `Ok(None)` once t_end has
    /// been reached. The last step ends exactly at t_end.
    pub fn step(&mut self) -> Result<Option<&DenseStep<N>>, SolverError> {
        if self.finished {
            return Ok(None);
        }
        if !self.f_valid {
            self.f = self.system.rhs(self.t, &self.y);
            self.stats.rhs_evals += 1;
            self.f_valid = true;
            if !self.f.iter().all(|v| v.is_finite()) {
                return Err(self.error(Failure::NonFinite, self.h));
            }
        }
        let mut h = self.h;
        let mut failure = Failure::ErrorTest;
        let mut singular = 0;
        loop {
            let attempts = self.stats.steps + self.stats.rejected;
            if attempts >= self.options.max_steps {
                return Err(SolverError::TooManySteps {
                    t: self.t,
                    steps: attempts,
                    y: self.y.iter().copied().collect(),
                });
            }
            h = h.min(self.options.h_max);
            let remaining = self.t_end - self.t;
            // Stretch onto t_end rather than leave a sliver (as dopri5.f).
            let last = 1.01 * h >= remaining;
            if last {
                h = remaining;
            }
            if !(h > 10.0 * f64::EPSILON * self.t.abs() && h > 1e-300) {
                return Err(self.error(failure, h));
            }
            let (y1, err, dense, f1) = match self.method {
                Method::Dopri5 => {
                    let s = dopri5_step(self.system, self.t, &self.y, &self.f, h);
                    self.stats.rhs_evals += s.rhs_evals;
                    (s.y1, s.err, s.dense, Some(s.f1))
                }
                Method::Rodas4 => {
                    if !self.jac_valid {
                        self.jac = self.system.jacobian(self.t, &self.y);
                        self.ft = self.system.time_derivative(self.t, &self.y);
                        self.stats.jacobian_evals += 1;
                        self.jac_valid = true;
                    }
                    self.stats.lu_decompositions += 1;
                    match rodas4_step(
                        self.system,
                        self.t,
                        &self.y,
                        &self.f,
                        &self.jac,
                        &self.ft,
                        h,
                    ) {
                        Some(s) => {
                            self.stats.rhs_evals += s.rhs_evals;
                            (s.y1, s.err, s.dense, None)
                        }
                        None => {
                            singular += 1;
                            self.stats.rejected += 1;
                            if singular > MAX_SINGULAR {
                                return Err(self.error(Failure::Singular, h));
                            }
                            failure = Failure::Singular;
                            h = self.controller.fail(h);
                            continue;
                        }
                    }
                }
            };
            let finite = y1.iter().all(|v| v.is_finite())
                && err.iter().all(|v| v.is_finite())
                && f1.is_none_or(|f| f.iter().all(|v| v.is_finite()));
            let kind = if !finite {
                Some(Failure::NonFinite)
            } else if !self.system.in_domain(&y1) {
                Some(Failure::OutOfDomain)
            } else {
                None
            };
            if let Some(kind) = kind {
                self.stats.rejected += 1;
                failure = kind;
                h = self.controller.fail(h);
                continue;
            }
            let e = error_norm(&err, &self.y, &y1, self.options.rtol, &self.options.atol);
            if e <= 1.0 {
                self.stats.steps += 1;
                self.h = self.controller.accept(h, e);
                let t1 = if last { self.t_end } else { self.t + h };
                self.last = if last { dense.with_end_time(t1) } else { dense };
                self.t = t1;
                self.y = y1;
                match f1 {
                    Some(f1) => self.f = f1,
                    None => self.f_valid = false,
                }
                self.jac_valid = false;
                self.finished = last;
                return Ok(Some(&self.last));
            }
            self.stats.rejected += 1;
            failure = Failure::ErrorTest;
            h = self.controller.reject(h, e);
        }
    }
}

/// Integrate `system` from (t0, y0) to t_end with `method`, calling
/// `observer` once per accepted step with that step's interpolant (the last
/// one ends exactly at t_end). If the observer returns
/// `ControlFlow::Break(())` the integration stops there and the statistics
/// so far are returned as `Ok`.
pub fn integrate<const N: usize, S, F>(
    method: Method,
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
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut solver = Solver::new(method, system, t0, y0, t_end, options)?;
    while let Some(step) = solver.step()? {
        if observer(step).is_break() {
            break;
        }
    }
    Ok(*solver.stats())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_serialises_lowercase() {
        assert_eq!(
            serde_json::to_string(&Method::Rodas4).unwrap(),
            "\"rodas4\""
        );
        assert_eq!(
            serde_json::from_str::<Method>("\"dopri5\"").unwrap(),
            Method::Dopri5
        );
        assert_eq!(Method::Rodas4.to_string(), "rodas4");
    }

    #[test]
    fn error_messages_are_readable() {
        let e = SolverError::StepSizeTooSmall {
            t: 0.0123,
            h: 1.2e-15,
            y: vec![],
        };
        assert_eq!(
            e.to_string(),
            "step size 1.200e-15 s too small at t = 0.0123 s"
        );
        let e = SolverError::TooManySteps {
            t: 1e11,
            steps: 5,
            y: vec![],
        };
        assert!(e.to_string().contains("t = 1.00000e11 s"), "{e}");
        assert_eq!(Sig(4.5).to_string(), "4.5");
        assert_eq!(Sig(2.0).to_string(), "2");
        assert_eq!(Sig(0.0).to_string(), "0");
    }
}
