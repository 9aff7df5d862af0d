//! Integrators for y' = f(t, y) over fixed-size nalgebra vectors.
//! Nothing in here names a pneumatic quantity.
//!
//! - [`Method::Rodas4`]: stiff, L-stable Rosenbrock method of order 4(3)
//!   with third-order dense output (one LU per step, analytic Jacobian).
//! - [`Method::Rodas4p2`]: Steinebach's Rodas4P2, order 4(3) like Rodas4
//!   with less order reduction on stiff problems.
//! - [`Method::Rodas5p`]: Steinebach's Rodas5P, stiff, L-stable Rosenbrock
//!   of order 5(4), 8 stages, fourth-order dense output.
//! - [`Method::Dopri5`]: explicit Dormand-Prince 5(4) with fourth-order
//!   dense output, for non-stiff problems.
//!
//! [`integrate`] runs an adaptive integration and hands every accepted
//! step's interpolant ([`DenseStep`]) to an observer; [`Solver`] exposes
//! the same thing one step at a time, generic over the [`StepMethod`]
//! ([`Rosenbrock`] or [`Dopri5`]); [`AnySolver`] is the same with the
//! method chosen at run time. The step loop allocates nothing.
//!
//! [`problems`] holds the test problems (Hairer-Wanner / Bari test set)
//! that the crate's tests and the benches share.

pub mod control;
mod dense;
mod dopri5;
mod error;
mod lanes;
mod linear;
mod method;
mod options;
mod problem;
pub mod problems;
mod rosenbrock;
mod solver;
pub mod tableau;

#[cfg(test)]
mod failure_tests;
#[cfg(test)]
mod stiff_tests;
#[cfg(test)]
mod tests;

pub use dense::{for_each_common_interval, DenseStep, DENSE_TERMS};
pub use dopri5::Dopri5;
pub use error::SolverError;
pub(crate) use lanes::{blend_fields, branch, rare};
pub use lanes::{
    gather, gather_mask, integrate_lanes, Blend, Isa, LaneMask, LaneProblem, Lanes, Mask, Real,
    Simd,
};
pub use linear::{Structure, StructuredLu};
pub use method::{StepMethod, StepStart, Trial};
pub use options::{Method, MethodProperties, SolverOptions, Stats, DEFAULT_MAX_STEPS};
pub use problem::{LaneCache, OdeSystem};
pub use rosenbrock::{Rodas4, Rodas4p2, Rodas5p, Rosenbrock, RosenbrockScheme};
pub use solver::{integrate, integrate_with, AnySolver, Solver};
