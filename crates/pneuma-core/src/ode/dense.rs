//! The continuous solution over one accepted step.

use nalgebra::SVector;

/// Number of monomial coefficients: both methods have interpolants of
/// degree ≤ 4 in θ.
pub const DENSE_TERMS: usize = 5;

/// The interpolant of one accepted step from `t0` to `t1 = t0 + h`, in a
/// representation shared by all methods: monomials in the normalised time
/// θ = (t − t0)/h ∈ [0, 1],
///
/// ```text
/// y(θ) = a_0 + a_1 θ + a_2 θ² + a_3 θ³ + a_4 θ⁴,
/// ```
///
/// so that evaluating one component costs four multiply-adds (cheap inside
/// a root finder). `y(t0)` and `y(t1)` are the step's exact end points.
/// Evaluating outside [t0, t1] extrapolates the polynomial (allowed, but of
/// no guaranteed accuracy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseStep<const N: usize> {
    t0: f64,
    t1: f64,
    h: f64,
    coeffs: [SVector<f64, N>; DENSE_TERMS],
    y1: SVector<f64, N>,
}

impl<const N: usize> DenseStep<N> {
    /// A step from `t0` to `t1` with monomial coefficients `coeffs`
    /// (`coeffs[0]` is y(t0)) and end value `y1` (≈ Σ coeffs, but stored
    /// exactly so that `eval(t1)` returns the propagated solution bit for bit).
    pub fn new(
        t0: f64,
        t1: f64,
        coeffs: [SVector<f64, N>; DENSE_TERMS],
        y1: SVector<f64, N>,
    ) -> Self {
        Self {
            t0,
            t1,
            h: t1 - t0,
            coeffs,
            y1,
        }
    }

    /// A placeholder of zero length at `t` with constant value `y`.
    pub fn constant(t: f64, y: SVector<f64, N>) -> Self {
        let mut coeffs = [SVector::zeros(); DENSE_TERMS];
        coeffs[0] = y;
        Self {
            t0: t,
            t1: t,
            h: 0.0,
            coeffs,
            y1: y,
        }
    }

    /// The same step with its end time replaced by `t1` (used to make the
    /// last step end exactly at t_end despite rounding in t0 + h).
    pub fn with_end_time(mut self, t1: f64) -> Self {
        self.t1 = t1;
        self.h = t1 - self.t0;
        self
    }

    /// Start of the step.
    #[inline]
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// End of the step.
    #[inline]
    pub fn t1(&self) -> f64 {
        self.t1
    }

    /// Step size t1 − t0.
    #[inline]
    pub fn h(&self) -> f64 {
        self.h
    }

    /// State at the start of the step.
    #[inline]
    pub fn y0(&self) -> &SVector<f64, N> {
        &self.coeffs[0]
    }

    /// State at the end of the step (the propagated solution).
    #[inline]
    pub fn y1(&self) -> &SVector<f64, N> {
        &self.y1
    }

    /// The same step restricted to the listed components (in that order):
    /// evaluates bit for bit as those components of `self`, in a fraction
    /// of the memory.
    pub fn project<const M: usize>(&self, components: [usize; M]) -> DenseStep<M> {
        let pick = |v: &SVector<f64, N>| SVector::<f64, M>::from_fn(|k, _| v[components[k]]);
        DenseStep {
            t0: self.t0,
            t1: self.t1,
            h: self.h,
            coeffs: std::array::from_fn(|k| pick(&self.coeffs[k])),
            y1: pick(&self.y1),
        }
    }

    /// Monomial coefficients a_k in θ.
    #[inline]
    pub fn coefficients(&self) -> &[SVector<f64, N>; DENSE_TERMS] {
        &self.coeffs
    }

    #[inline]
    fn theta(&self, t: f64) -> f64 {
        if self.h == 0.0 {
            0.0
        } else {
            (t - self.t0) / self.h
        }
    }

    /// The interpolated state at time `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> SVector<f64, N> {
        if t == self.t1 {
            return self.y1;
        }
        let s = self.theta(t);
        let c = &self.coeffs;
        let mut y = c[4];
        for k in (0..4).rev() {
            y = y * s + c[k];
        }
        y
    }

    /// Component `i` of the interpolated state at time `t`.
    #[inline]
    pub fn eval_component(&self, i: usize, t: f64) -> f64 {
        if t == self.t1 {
            return self.y1[i];
        }
        let s = self.theta(t);
        let c = &self.coeffs;
        (((c[4][i] * s + c[3][i]) * s + c[2][i]) * s + c[1][i]) * s + c[0][i]
    }

    /// Time derivative dy/dt of the interpolant at `t` (units of y per unit
    /// of t); zero for a zero-length step.
    #[inline]
    pub fn derivative(&self, t: f64) -> SVector<f64, N> {
        if self.h == 0.0 {
            return SVector::zeros();
        }
        let s = self.theta(t);
        let c = &self.coeffs;
        let d = ((c[4] * (4.0 * s) + c[3] * 3.0) * s + c[2] * 2.0) * s + c[1];
        d / self.h
    }

    /// Component `i` of [`DenseStep::derivative`].
    #[inline]
    pub fn derivative_component(&self, i: usize, t: f64) -> f64 {
        if self.h == 0.0 {
            return 0.0;
        }
        let s = self.theta(t);
        let c = &self.coeffs;
        let d = ((4.0 * c[4][i] * s + 3.0 * c[3][i]) * s + 2.0 * c[2][i]) * s + c[1][i];
        d / self.h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monomials_evaluate_and_differentiate() {
        type V = SVector<f64, 2>;
        // y0(θ) = 1 + 2θ + 3θ² + 4θ³ + 5θ⁴ and y1 = −y0, on t ∈ [2, 4].
        let coeffs: [V; 5] = std::array::from_fn(|k| V::new(k as f64 + 1.0, -(k as f64) - 1.0));
        let step = DenseStep::new(2.0, 4.0, coeffs, V::new(15.0, -15.0));
        let t = 3.0; // θ = 0.5
        let p = 1.0 + 1.0 + 0.75 + 0.5 + 5.0 / 16.0;
        let dp = (2.0 + 6.0 * 0.5 + 12.0 * 0.25 + 20.0 * 0.125) / 2.0;
        assert!((step.eval_component(0, t) - p).abs() < 1e-14);
        assert!((step.eval(t)[1] + p).abs() < 1e-14);
        assert!((step.derivative_component(0, t) - dp).abs() < 1e-14);
        assert!((step.derivative(t)[1] + dp).abs() < 1e-14);
        assert_eq!(step.eval(4.0), V::new(15.0, -15.0));
        assert_eq!(step.eval(2.0), V::new(1.0, -1.0));
    }
}
