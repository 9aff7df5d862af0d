//! The interface between the adaptive driver ([`Solver`](super::Solver))
//! and one integration method: [`StepMethod`], implemented by the
//! Rosenbrock family ([`Rosenbrock`](super::Rosenbrock)) and by
//! [`Dopri5`](super::Dopri5).
//!
//! The driver owns the step-size control, the budget and the failure
//! handling; a method owns its work space (stages, Jacobian, LU) and knows
//! how to make one trial step and its interpolant. The method is a type
//! parameter of the driver, so it is chosen once, when the solver is built.

use nalgebra::SVector;

use super::dense::DenseStep;
use super::options::{Method, Stats};
use super::problem::OdeSystem;

/// The point a trial step starts from: the system, t (units of t), y and
/// f(t, y) (units of y per unit of t).
#[derive(Debug)]
pub struct StepStart<'p, const N: usize, S> {
    /// The system being integrated.
    pub system: &'p S,
    /// Time at the start of the step.
    pub t: f64,
    /// State at `t`.
    pub y: &'p SVector<f64, N>,
    /// f(t, y).
    pub f: &'p SVector<f64, N>,
}

impl<const N: usize, S> Clone for StepStart<'_, N, S> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<const N: usize, S> Copy for StepStart<'_, N, S> {}

/// What a trial step of size h produced, before the error test.
#[derive(Clone, Copy, Debug)]
pub struct Trial<const N: usize> {
    /// Propagated solution at t + h.
    pub y1: SVector<f64, N>,
    /// Local error estimate (solution minus embedded solution), units of y.
    pub err: SVector<f64, N>,
    /// f(t + h, y1) when the method has it for free (first same as last),
    /// `None` otherwise (the driver then evaluates it at the next step).
    pub f1: Option<SVector<f64, N>>,
}

/// One adaptive one-step method with its work space (as diffsol's
/// `OdeSolverMethod` is for its solvers): Rodas4, Rodas4P2, Rodas5P
/// ([`Rosenbrock`](super::Rosenbrock)) or DOPRI5
/// ([`Dopri5`](super::Dopri5)). The step loop calls [`StepMethod::trial`]
/// until the error test passes, then [`StepMethod::accept`] once.
pub trait StepMethod<const N: usize>: Clone {
    /// Which [`Method`] this is (its order, controller and name come from
    /// [`Method::properties`]).
    const METHOD: Method;

    /// Fresh work space for integrating `system`.
    fn for_system<S: OdeSystem<N>>(system: &S) -> Self;

    /// f(t, y) at the start of a step whose f is not known yet (after an
    /// accepted step without first-same-as-last). A method that needs the
    /// Jacobian at the same point may evaluate both at once and count the
    /// Jacobian in `stats`; the driver counts the rhs evaluation.
    fn rhs_at_start<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        t: f64,
        y: &SVector<f64, N>,
        stats: &mut Stats,
    ) -> SVector<f64, N>;

    /// One trial step of size `h` from `at`, its work counted in `stats`;
    /// `None` if the step's iteration matrix is singular.
    fn trial<S: OdeSystem<N>>(
        &mut self,
        at: StepStart<'_, N, S>,
        h: f64,
        stats: &mut Stats,
    ) -> Option<Trial<N>>;

    /// The interpolant of the last trial step (from `at`, of size `h`, to
    /// `y1`), which the driver has accepted; anything evaluated at the old
    /// point (the Jacobian) is forgotten.
    fn accept<S>(&mut self, at: StepStart<'_, N, S>, h: f64, y1: &SVector<f64, N>) -> DenseStep<N>;

    /// [`StepMethod::accept`] written into `out` (the driver's last step):
    /// a method that builds the interpolant there saves a copy of it (a few
    /// hundred bytes) per step.
    #[inline]
    fn accept_into<S>(
        &mut self,
        at: StepStart<'_, N, S>,
        h: f64,
        y1: &SVector<f64, N>,
        out: &mut DenseStep<N>,
    ) {
        *out = self.accept(at, h, y1);
    }
}
