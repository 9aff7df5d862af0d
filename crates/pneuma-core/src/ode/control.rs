//! Step-size control: the weighted error norm, the controllers that turn an
//! error estimate into the next step size, and the initial step size.

use nalgebra::SVector;

use super::problem::OdeSystem;

/// Safety factor applied to every proposed step size: aiming at an error
/// estimate of ~0.9^(q+1) instead of exactly 1 avoids a rejection on every
/// second step.
pub const SAFETY: f64 = 0.9;
/// Smallest ratio h_new/h after an error-control decision (Hairer's
/// `rodas.f` and `dopri5.f` use 0.2): one bad estimate must not collapse h.
pub const MIN_FACTOR: f64 = 0.2;
/// Largest ratio h_new/h after an accepted step (6 in `rodas.f`): limits
/// how far the controller trusts an asymptotic error model.
pub const MAX_FACTOR: f64 = 6.0;
/// Ratio h_new/h after a trial step that produced a non-finite or
/// out-of-domain state, or a singular iteration matrix; no error estimate
/// is available then, so the step is simply cut.
pub const FAILURE_FACTOR: f64 = 0.25;
/// Lower bound on the previous error in the Gustafsson and PI formulas,
/// (`rodas.f` and `dopri5.f` use 1e-2 and 1e-4 respectively): a step that
/// happened to be exact must not make the next ratio explode.
const ERR_FLOOR_PREDICTIVE: f64 = 1e-2;
const ERR_FLOOR_PI: f64 = 1e-4;

/// `x^e` for x ≥ 0, with the roots of the common exponents (1/4 for
/// order-3 error estimates, 1/2) taken as square roots: several times
/// cheaper than `powf`, and within an ulp or two of it.
#[inline]
fn pow_exponent(x: f64, e: f64) -> f64 {
    if e == 0.25 {
        x.sqrt().sqrt()
    } else if e == 0.5 {
        x.sqrt()
    } else {
        x.powf(e)
    }
}

/// RMS norm of the error estimate `err` weighted component-wise by
/// `atol_i + rtol * max(|y0_i|, |y1_i|)`. A value ≤ 1 means "accept".
#[inline]
pub fn error_norm<const N: usize>(
    err: &SVector<f64, N>,
    y0: &SVector<f64, N>,
    y1: &SVector<f64, N>,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        let sc = atol[i] + rtol * y0[i].abs().max(y1[i].abs());
        let r = err[i] / sc;
        s += r * r;
    }
    (s / N as f64).sqrt()
}

/// RMS norm of `v` weighted by `atol_i + rtol * |y_i|` (for the initial
/// step-size heuristic).
#[inline]
fn scaled_norm<const N: usize>(
    v: &SVector<f64, N>,
    y: &SVector<f64, N>,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> f64 {
    error_norm(v, y, y, rtol, atol)
}

/// Initial step size by the algorithm of Hairer, Nørsett & Wanner,
/// *Solving ODEs I*, sec. II.4 (subroutine `HINIT` of `dopri5.f`): a step
/// h0 ≈ 1% of the solution's scale over its slope, then refined with an
/// estimate of the second derivative from one explicit Euler step so that
/// the local error of an `order` method is ≈ 0.01.
///
/// Returns the step size and the number of right-hand-side evaluations used
/// (one).
#[allow(clippy::too_many_arguments)]
pub fn initial_step<const N: usize, S: OdeSystem<N>>(
    system: &S,
    t0: f64,
    y0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    order: u32,
    rtol: f64,
    atol: &SVector<f64, N>,
    h_max: f64,
) -> (f64, usize) {
    let d0 = scaled_norm(y0, y0, rtol, atol);
    let d1 = scaled_norm(f0, y0, rtol, atol);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(h_max);
    let y1 = y0 + f0 * h0;
    let f1 = system.rhs(t0 + h0, &y1);
    let d2 = scaled_norm(&(f1 - f0), y0, rtol, atol) / h0;
    let dmax = d1.max(d2);
    let h1 = if !dmax.is_finite() {
        // The Euler probe left the domain of f: stay with the cautious h0.
        h0 * 1e-3
    } else if dmax <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dmax).powf(1.0 / order as f64)
    };
    ((100.0 * h0).min(h1).min(h_max), 1)
}

/// How the controller uses the history of accepted steps.
#[derive(Clone, Copy, Debug)]
pub enum ControllerKind {
    /// Gustafsson's predictive controller (K. Gustafsson, *Control-theoretic
    /// techniques for stepsize selection in implicit Runge-Kutta methods*,
    /// ACM TOMS 20 (1994)), as in `rodas.f`; suited to stiff problems where
    /// the error does not behave asymptotically.
    Predictive,
    /// PI ("Lund-stabilised") controller with integral gain `beta` on the
    /// previous error, as in `dopri5.f` (beta = 0.04).
    Pi {
        /// Exponent of the previous error.
        beta: f64,
    },
}

/// The state the predictive controller's proposal after an accepted step
/// depends on: [`StepController::accept`] is, for each lane, h / fac with
///
/// ```text
/// fac = clamp(err^exponent / SAFETY)
/// fac = max(fac, clamp((h_prev / h) (err² / err_prev)^exponent / SAFETY))  if accepted
/// h_new = min(h / fac, h)                                                    if last_rejected
/// ```
///
/// (clamp to [1/MAX_FACTOR, 1/MIN_FACTOR], the powers of 1/4 and 1/2 as
/// square roots), which the lanes compute for all lanes at once.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PredictiveState {
    pub(crate) exponent: f64,
    pub(crate) h_prev: f64,
    pub(crate) err_prev: f64,
    /// A step was accepted before.
    pub(crate) accepted: bool,
    pub(crate) last_rejected: bool,
}

/// Step-size controller state for one integration.
#[derive(Clone, Copy, Debug)]
pub struct StepController {
    kind: ControllerKind,
    /// 1/(q+1) with q the embedded order: err ~ C h^(q+1).
    exponent: f64,
    /// Step size and (floored) error of the previous accepted step.
    h_prev: f64,
    err_prev: f64,
    accepted: usize,
    last_rejected: bool,
}

impl StepController {
    /// A controller for an error estimate of order `embedded_order + 1`.
    pub fn new(kind: ControllerKind, embedded_order: u32) -> Self {
        let err_prev = match kind {
            ControllerKind::Predictive => ERR_FLOOR_PREDICTIVE,
            ControllerKind::Pi { .. } => ERR_FLOOR_PI,
        };
        Self {
            kind,
            exponent: 1.0 / (embedded_order as f64 + 1.0),
            h_prev: 0.0,
            err_prev,
            accepted: 0,
            last_rejected: false,
        }
    }

    /// Clamp a divisor `fac` = h/h_new to [1/MAX_FACTOR, 1/MIN_FACTOR].
    #[inline]
    fn clamp(fac: f64) -> f64 {
        fac.clamp(1.0 / MAX_FACTOR, 1.0 / MIN_FACTOR)
    }

    /// The step of size `h` with error norm `err` ≤ 1 was accepted: the
    /// proposed next step size.
    pub fn accept(&mut self, h: f64, err: f64) -> f64 {
        let h_new = self.proposal(h, err);
        self.note_accept(h, err);
        h_new
    }

    /// The next step size [`StepController::accept`] proposes, from the
    /// state before the step.
    #[inline]
    fn proposal(&self, h: f64, err: f64) -> f64 {
        let h_new = match self.kind {
            ControllerKind::Predictive => {
                let mut fac = Self::clamp(pow_exponent(err, self.exponent) / SAFETY);
                if self.accepted > 0 {
                    let gus = (self.h_prev / h)
                        * pow_exponent(err * err / self.err_prev, self.exponent)
                        / SAFETY;
                    fac = fac.max(Self::clamp(gus));
                }
                h / fac
            }
            ControllerKind::Pi { beta } => {
                let e1 = self.exponent - 0.75 * beta;
                let fac = err.powf(e1) / self.err_prev.powf(beta) / SAFETY;
                h / Self::clamp(fac)
            }
        };
        if self.last_rejected {
            // Right after a rejection, do not grow again immediately.
            h_new.min(h)
        } else {
            h_new
        }
    }

    /// The state change of [`StepController::accept`] (its proposal made
    /// elsewhere: the lanes make the predictive one for all lanes at once,
    /// from [`StepController::predictive_state`]).
    #[inline]
    pub(crate) fn note_accept(&mut self, h: f64, err: f64) {
        self.err_prev = err.max(match self.kind {
            ControllerKind::Predictive => ERR_FLOOR_PREDICTIVE,
            ControllerKind::Pi { .. } => ERR_FLOOR_PI,
        });
        self.h_prev = h;
        self.accepted += 1;
        self.last_rejected = false;
    }

    /// What the predictive controller's proposal reads of its state
    /// (None for a PI controller).
    #[inline]
    pub(crate) fn predictive_state(&self) -> Option<PredictiveState> {
        match self.kind {
            ControllerKind::Predictive => Some(PredictiveState {
                exponent: self.exponent,
                h_prev: self.h_prev,
                err_prev: self.err_prev,
                accepted: self.accepted > 0,
                last_rejected: self.last_rejected,
            }),
            ControllerKind::Pi { .. } => None,
        }
    }

    /// The step of size `h` with error norm `err` > 1 was rejected: the step
    /// size to retry with.
    pub fn reject(&mut self, h: f64, err: f64) -> f64 {
        self.last_rejected = true;
        if self.accepted == 0 && matches!(self.kind, ControllerKind::Predictive) {
            // The initial guess was far off (rodas.f): cut hard.
            return 0.1 * h;
        }
        let fac = (pow_exponent(err, self.exponent) / SAFETY).min(1.0 / MIN_FACTOR);
        h / fac.max(1.0)
    }

    /// A trial step failed without an error estimate (non-finite, out of
    /// domain, singular matrix).
    pub fn fail(&mut self, h: f64) -> f64 {
        self.last_rejected = true;
        h * FAILURE_FACTOR
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norm_is_rms_of_weighted_components() {
        let err = SVector::<f64, 2>::new(1e-6, 0.0);
        let y0 = SVector::<f64, 2>::new(1.0, 0.0);
        let y1 = SVector::<f64, 2>::new(-3.0, 0.0);
        let atol = SVector::<f64, 2>::new(1e-9, 1e-9);
        // Scale of component 0: 1e-9 + 1e-3*3.
        let n = error_norm(&err, &y0, &y1, 1e-3, &atol);
        let expect = (1e-6 / (1e-9 + 3e-3)) / 2f64.sqrt();
        assert!((n - expect).abs() < 1e-15);
    }

    #[test]
    fn controller_factors_stay_within_limits() {
        for kind in [
            ControllerKind::Predictive,
            ControllerKind::Pi { beta: 0.04 },
        ] {
            let mut c = StepController::new(kind, 3);
            let h = c.accept(1.0, 0.0);
            assert!((h - MAX_FACTOR).abs() < 1e-12, "{kind:?}: {h}");
            let h = c.accept(1.0, 1e-30);
            assert!(h <= MAX_FACTOR + 1e-12);
            let h = c.reject(1.0, 1e30);
            assert!((h - MIN_FACTOR).abs() < 1e-12, "{kind:?}: {h}");
            // After a rejection the next accepted step does not grow.
            let h = c.accept(1.0, 1e-3);
            assert!(h <= 1.0);
        }
    }
}
