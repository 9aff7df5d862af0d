//! Integrators for y' = f(t, y) over fixed-size nalgebra vectors.
//! Nothing in here names a pneumatic quantity.

mod problem;

pub use problem::OdeSystem;
