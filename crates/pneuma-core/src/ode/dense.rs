//! The continuous solution over one accepted step.

use nalgebra::SVector;
use std::borrow::Borrow;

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

    /// Makes `self` the step from `t0` to `t1` ending at `y1` and returns
    /// its coefficients to be filled in: [`DenseStep::new`] in place.
    #[inline]
    pub(crate) fn reset(
        &mut self,
        t0: f64,
        t1: f64,
        y1: &SVector<f64, N>,
    ) -> &mut [SVector<f64, N>; DENSE_TERMS] {
        self.t0 = t0;
        self.t1 = t1;
        self.h = t1 - t0;
        self.y1 = *y1;
        &mut self.coeffs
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
        self.set_end_time(t1);
        self
    }

    /// [`DenseStep::with_end_time`] in place.
    #[inline]
    pub fn set_end_time(&mut self, t1: f64) {
        self.t1 = t1;
        self.h = t1 - self.t0;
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

    /// The same polynomial over the sub-interval [s0, s1] of the step, in
    /// the normalised time of that sub-interval (a Taylor shift to θ(s0) and
    /// a scaling by (s1 − s0)/h). Its ends are exact where they coincide
    /// with the step's (y0 at s0 = t0, y1 at s1 = t1); inside it evaluates
    /// as `self` to round-off.
    pub fn restricted(&self, s0: f64, s1: f64) -> DenseStep<N> {
        if s0 == self.t0 && s1 == self.t1 {
            return *self;
        }
        let mut b = self.coeffs;
        let alpha = self.theta(s0);
        if alpha != 0.0 {
            // Repeated synthetic division: b_k = p^(k)(α) / k!.
            for i in 0..DENSE_TERMS - 1 {
                for k in (i..DENSE_TERMS - 1).rev() {
                    let next = b[k + 1];
                    b[k].axpy(alpha, &next, 1.0);
                }
            }
        }
        let beta = if self.h == 0.0 {
            0.0
        } else {
            (s1 - s0) / self.h
        };
        let mut scale = 1.0;
        for bk in b.iter_mut().skip(1) {
            scale *= beta;
            *bk *= scale;
        }
        let y1 = if s1 == self.t1 {
            self.y1
        } else {
            self.eval(s1)
        };
        DenseStep::new(s0, s1, b, y1)
    }

    /// Component `i` of `self.restricted(s0, s1).y0()` for any s1, without
    /// the re-expansion: the value at s0 by Horner's rule, which is the
    /// Taylor shift's first coefficient bit for bit (a_0 where the shift is
    /// skipped, at θ(s0) = 0).
    #[inline]
    pub fn restricted_start(&self, i: usize, s0: f64) -> f64 {
        // θ(t0) is 0 unless h is a NaN: no division needed there.
        if s0 == self.t0 && !self.h.is_nan() {
            return self.coeffs[0][i];
        }
        let alpha = self.theta(s0);
        if alpha == 0.0 {
            self.coeffs[0][i]
        } else {
            self.horner(i, alpha)
        }
    }

    /// Monomial coefficients a_k in θ.
    #[inline]
    pub fn coefficients(&self) -> &[SVector<f64, N>; DENSE_TERMS] {
        &self.coeffs
    }

    /// The normalised time θ = (t − t0)/h of `t` (0 on a zero-length step).
    #[inline]
    pub fn theta(&self, t: f64) -> f64 {
        if self.h == 0.0 {
            0.0
        } else {
            (t - self.t0) / self.h
        }
    }

    /// Component `i` of the polynomial at normalised time `theta`, by
    /// Horner's rule (what [`DenseStep::eval_component`] computes inside
    /// the step).
    #[inline]
    pub fn horner(&self, i: usize, theta: f64) -> f64 {
        let c = &self.coeffs;
        (((c[4][i] * theta + c[3][i]) * theta + c[2][i]) * theta + c[1][i]) * theta + c[0][i]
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
        self.horner(i, self.theta(t))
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

/// Calls `f(s0, s1, a_step, b_step)` for each interval [s0, s1] between
/// consecutive step ends of either of two step sequences covering the same
/// span (both starting at the same t0 and ending at the same t_end), in
/// order: the common refinement of two integrations' step grids. The
/// sequences are slices, or steps made as they are read (a record's
/// compact form, [`crate::metrics::AxisSteps`]).
pub fn for_each_common_interval<const A: usize, const B: usize, SA, SB>(
    a: impl IntoIterator<Item = SA>,
    b: impl IntoIterator<Item = SB>,
    mut f: impl FnMut(f64, f64, &DenseStep<A>, &DenseStep<B>),
) where
    SA: Borrow<DenseStep<A>>,
    SB: Borrow<DenseStep<B>>,
{
    let (mut a, mut b) = (a.into_iter(), b.into_iter());
    let (Some(mut sa), Some(mut sb)) = (a.next(), b.next()) else {
        return;
    };
    let mut t = sa.borrow().t0();
    loop {
        let (ta, tb) = (sa.borrow().t1(), sb.borrow().t1());
        let end = ta.min(tb);
        if end > t {
            f(t, end, sa.borrow(), sb.borrow());
            t = end;
        }
        if ta <= end {
            match a.next() {
                Some(s) => sa = s,
                None => return,
            }
        }
        if tb <= end {
            match b.next() {
                Some(s) => sb = s,
                None => return,
            }
        }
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

    #[test]
    fn restriction_evaluates_as_the_step() {
        type V = SVector<f64, 1>;
        let coeffs: [V; 5] = [1.0, -2.0, 0.5, 3.0, -1.5].map(V::new);
        let step = DenseStep::new(1.0, 3.0, coeffs, V::new(1.0));
        let sub = step.restricted(1.5, 2.25);
        assert_eq!((sub.t0(), sub.t1()), (1.5, 2.25));
        for k in 0..=20 {
            let t = 1.5 + 0.75 * k as f64 / 20.0;
            let (p, q) = (step.eval_component(0, t), sub.eval_component(0, t));
            assert!((p - q).abs() < 1e-14, "{t}: {p} {q}");
            let (dp, dq) = (
                step.derivative_component(0, t),
                sub.derivative_component(0, t),
            );
            assert!((dp - dq).abs() < 1e-13, "{t}: {dp} {dq}");
        }
        // The step's own end is kept exactly.
        assert_eq!(step.restricted(2.0, 3.0).y1(), step.y1());
    }

    #[test]
    fn common_intervals_refine_both_grids() {
        type V = SVector<f64, 1>;
        let steps = |ends: &[f64]| -> Vec<DenseStep<1>> {
            ends.windows(2)
                .map(|w| DenseStep::constant(w[0], V::zeros()).with_end_time(w[1]))
                .collect()
        };
        let a = steps(&[0.0, 0.5, 1.0, 2.0]);
        let b = steps(&[0.0, 0.25, 1.0, 1.5, 2.0]);
        let mut seen = Vec::new();
        for_each_common_interval(&a, &b, |s0, s1, sa, sb| {
            assert!(sa.t0() <= s0 && s1 <= sa.t1() && sb.t0() <= s0 && s1 <= sb.t1());
            seen.push((s0, s1));
        });
        assert_eq!(
            seen,
            [(0.0, 0.25), (0.25, 0.5), (0.5, 1.0), (1.0, 1.5), (1.5, 2.0)]
        );
    }
}
