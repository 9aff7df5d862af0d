//! What the caller chooses: the method, tolerances and limits; and what it
//! gets back besides the solution: work counters.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::control::{ControllerKind, StepController};
use super::error::SolverError;
use super::tableau::{DOPRI5, RODAS4, RODAS4P2, RODAS5P};
use std::fmt;

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Rodas4 (stiff, L-stable Rosenbrock, order 4(3)); needs the Jacobian.
    Rodas4,
    /// Rodas4P2 (Steinebach 2020; stiff, L-stable Rosenbrock, order 4(3),
    /// 6 stages like Rodas4, less order reduction on stiff problems); needs
    /// the Jacobian.
    Rodas4p2,
    /// Rodas5P (Steinebach 2023; stiff, L-stable Rosenbrock, order 5(4),
    /// 8 stages); needs the Jacobian.
    Rodas5p,
    /// Dormand-Prince 5(4) (explicit, non-stiff problems only).
    Dopri5,
}

impl Method {
    /// Classical order of the propagated solution.
    pub fn order(self) -> u32 {
        match self {
            Method::Rodas4 => RODAS4.order,
            Method::Rodas4p2 => RODAS4P2.order,
            Method::Rodas5p => RODAS5P.order,
            Method::Dopri5 => DOPRI5.order,
        }
    }

    /// Lower-case name, as in serialised options ("rodas4", "rodas4p2",
    /// "rodas5p", "dopri5").
    pub fn name(self) -> &'static str {
        match self {
            Method::Rodas4 => "rodas4",
            Method::Rodas4p2 => "rodas4p2",
            Method::Rodas5p => "rodas5p",
            Method::Dopri5 => "dopri5",
        }
    }

    /// Whether the method is a Rosenbrock method (uses the Jacobian).
    pub fn is_rosenbrock(self) -> bool {
        matches!(self, Method::Rodas4 | Method::Rodas4p2 | Method::Rodas5p)
    }

    fn embedded_order(self) -> u32 {
        match self {
            Method::Rodas4 => RODAS4.embedded_order,
            Method::Rodas4p2 => RODAS4P2.embedded_order,
            Method::Rodas5p => RODAS5P.embedded_order,
            Method::Dopri5 => DOPRI5.embedded_order,
        }
    }

    pub(crate) fn controller(self) -> StepController {
        match self {
            Method::Rodas4 | Method::Rodas4p2 | Method::Rodas5p => {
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

    pub(crate) fn validate(&self) -> Result<(), SolverError> {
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
        assert_eq!(
            serde_json::from_str::<Method>("\"rodas5p\"").unwrap(),
            Method::Rodas5p
        );
        assert_eq!(Method::Rodas5p.to_string(), "rodas5p");
        assert_eq!(Method::Rodas4p2.to_string(), "rodas4p2");
    }
}
