//! Scalar signals of a step's state (one component, or the sum of two),
//! the test of whether a signal may turn inside a step, and the sampling
//! and root finding the per-step scans share.

use crate::ode::DenseStep;
use nalgebra::SVector;

/// Sub-intervals per step scanned for band crossings and extrema. The
/// interpolant is a polynomial of degree <= 4 in each step, so it has at
/// most 4 crossings of a level; 16 samples separate them in practice, and
/// every bracketed crossing is then located by bisection to round-off.
pub(super) const SAMPLES_PER_STEP: usize = 16;

/// A scalar signal of the state: one component, or the sum of two
/// (x = x_a + x_b). A sum adds the first component's value to the
/// second's, in that order (the bits of `iter().sum()` over both, which
/// starts from -0.0: -0.0 + a is a, bit for bit).
#[derive(Debug, Clone, Copy)]
pub(super) enum Signal {
    One(usize),
    Sum(usize, usize),
}

/// The numerators of a component's slope at θ = 0 and θ = 1, whose
/// quotients by h are `DenseStep::derivative_component`'s there (the same
/// bits for finite coefficients, without its divisions for θ):
/// a_1 and (((4 a_4 + 3 a_3) + 2 a_2) + a_1) (Horner's rule at θ = 1; at
/// θ = 0 it gives a_1 up to the sign of a zero, which the turn test does
/// not see).
#[inline]
pub(super) fn slope_numerators<const N: usize>(c: &[SVector<f64, N>; 5], i: usize) -> (f64, f64) {
    let end = ((4.0 * c[4][i] + 3.0 * c[3][i]) + 2.0 * c[2][i]) + c[1][i];
    (c[1][i], end)
}

/// Smallest step (s) on which the division-free turn tests decide: below
/// it their thresholds could leave the normal range.
pub(super) const FAST_MIN_H: f64 = 1e-30;

/// Whether `n / h` is, for every step h >= [`FAST_MIN_H`], nonzero, finite
/// and so large that a product of two such quotients (or of halves of
/// them) neither underflows nor is a NaN: |n| within (1e-140 h, 1e300 h).
#[inline]
pub(super) fn clear_quotient(n: f64, h: f64) -> bool {
    let a = n.abs();
    a > 1e-140 * h && a < 1e300 * h
}

impl Signal {
    #[inline]
    fn of(self, value: impl Fn(usize) -> f64) -> f64 {
        match self {
            Signal::One(i) => value(i),
            Signal::Sum(i, j) => value(i) + value(j),
        }
    }

    /// The signal at time `t` of step `s`.
    #[inline]
    pub(super) fn at<const N: usize>(self, s: &DenseStep<N>, t: f64) -> f64 {
        self.of(|i| s.eval_component(i, t))
    }

    /// The signal at the start of `s`.
    #[inline]
    pub(super) fn start<const N: usize>(self, s: &DenseStep<N>) -> f64 {
        self.of(|i| s.y0()[i])
    }

    /// The signal at the end of `s`.
    #[inline]
    pub(super) fn end<const N: usize>(self, s: &DenseStep<N>) -> f64 {
        self.of(|i| s.y1()[i])
    }

    /// Whether the signal may have an interior extremum in the step: its
    /// slope changes sign (or vanishes) between the ends, i.e. the product
    /// of the end slopes (each the sum of its components' quotients
    /// [`slope_numerators`] / h) is <= 0. Only such steps, and steps whose
    /// ends straddle a level, are scanned inside.
    ///
    /// The product's sign is read from the numerators' signs, without the
    /// divisions, whenever that gives the same answer for certain
    /// ([`Signal::turn_by_signs`]); else it is computed.
    #[inline]
    pub(super) fn may_turn<const N: usize>(self, s: &DenseStep<N>) -> bool {
        let h = s.h();
        if h == 0.0 {
            return true; // both slopes are zero
        }
        let c = s.coefficients();
        self.turn_by_signs(c, h)
            .unwrap_or_else(|| self.turn_by_quotients(c, h))
    }

    /// The turn test as the product of the summed quotients, computed.
    #[inline]
    fn turn_by_quotients<const N: usize>(self, c: &[SVector<f64, N>; 5], h: f64) -> bool {
        let start = self.of(|i| slope_numerators(c, i).0 / h);
        let end = self.of(|i| slope_numerators(c, i).1 / h);
        start * end <= 0.0
    }

    /// The turn test's answer from the numerators' signs, when it is
    /// certain: for h >= [`FAST_MIN_H`], each end's summed quotient has the
    /// sign of its numerators' sum when that sum is far from cancelling
    /// (|n_i + n_j| >= 1e-12 (|n_i| + |n_j|): the quotients' rounding,
    /// 2^-53 of each, cannot flip it), and it is then at least half of
    /// (n_i + n_j) / h; with [`clear_quotient`] the product is neither 0,
    /// by underflow, nor a NaN, so it is <= 0 exactly when the signs
    /// differ. None when that is not certain.
    #[inline]
    pub(super) fn turn_by_signs<const N: usize>(
        self,
        c: &[SVector<f64, N>; 5],
        h: f64,
    ) -> Option<bool> {
        if h.is_nan() || h < FAST_MIN_H {
            return None;
        }
        let (start, end) = match self {
            Signal::One(i) => slope_numerators(c, i),
            Signal::Sum(i, j) => {
                let ((a0, a1), (b0, b1)) = (slope_numerators(c, i), slope_numerators(c, j));
                let far = |a: f64, b: f64| (a + b).abs() >= 1e-12 * (a.abs() + b.abs());
                if !(far(a0, b0) && far(a1, b1)) {
                    return None;
                }
                // |a| + |b| within 1e300 h keeps each quotient finite.
                if !(a0.abs() + b0.abs() < 1e300 * h && a1.abs() + b1.abs() < 1e300 * h) {
                    return None;
                }
                (a0 + b0, a1 + b1)
            }
        };
        (clear_quotient(start, h) && clear_quotient(end, h)).then_some((start > 0.0) != (end > 0.0))
    }

    /// The step of this signal's components only (at most two), which
    /// [`Signal::kept`] evaluates bit for bit as `self` evaluates `s` (the
    /// same coefficients, the same order of the sum): a copy of a fifth of
    /// a whole axis step, for an interior extreme to refine later.
    #[inline]
    pub(super) fn project<const N: usize>(self, s: &DenseStep<N>) -> DenseStep<2> {
        match self {
            Signal::One(i) => s.project([i, i]),
            Signal::Sum(i, j) => s.project([i, j]),
        }
    }

    /// The signal on its [`Signal::project`]ion.
    pub(super) fn kept(self) -> Signal {
        match self {
            Signal::One(_) => Signal::One(0),
            Signal::Sum(..) => Signal::Sum(0, 1),
        }
    }
}

/// Sample k of 0..=SAMPLES_PER_STEP in one step, both ends exact.
#[inline]
pub(super) fn sample_time<const N: usize>(s: &DenseStep<N>, k: usize) -> f64 {
    if k == SAMPLES_PER_STEP {
        s.t1()
    } else {
        s.t0() + s.h() * k as f64 / SAMPLES_PER_STEP as f64
    }
}

/// Bisection for a root of g on [a, b] with g(a), g(b) of opposite signs
/// (or zero): to the last representable time.
pub(super) fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut ga = g(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let gm = g(m);
        if (gm <= 0.0) == (ga <= 0.0) {
            a = m;
            ga = gm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// SplitMix64 uniforms in [0, 1).
    pub(in crate::metrics) fn uniforms(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// `Signal::may_turn` decides as the product of the interpolant's
    /// slopes at both ends from `derivative_component` would, and its
    /// division-free answers equal the computed product's, on steps of
    /// every size and shape: near-turning ones, sums that cancel, tiny and
    /// huge coefficients, zeros.
    #[test]
    fn may_turn_is_the_sign_test_of_the_end_slopes() {
        let mut uniform = uniforms(0x9E37_79B9_7F4A_7C15);
        let (mut turns, mut by_signs) = (0, 0);
        for k in 0..60_000 {
            let t0 = 5.0 * uniform();
            let h = 10f64.powf(-9.0 * uniform());
            let scale = match k % 7 {
                0 => 1e-160,
                1 => 1e-300,
                2 => 1e290,
                _ => 1.0,
            };
            let mut a: [SVector<f64, 2>; 5] =
                std::array::from_fn(|_| SVector::from_fn(|_, _| scale * (uniform() - 0.5)));
            match k % 5 {
                // a_1 + 2 a_2 + 3 a_3 + 4 a_4 close to zero: a turn near the end.
                0 => a[1][0] = -(2.0 * a[2][0] + 3.0 * a[3][0] + 4.0 * a[4][0]) * (1.0 + 1e-15),
                // The components' slopes cancel at the start.
                1 => a[1][1] = -a[1][0] * (1.0 + 1e-13 * (uniform() - 0.5)),
                2 => a[1][0] = 0.0,
                _ => {}
            }
            let y1 = a.iter().sum();
            let s = DenseStep::new(t0, t0 + h, a, y1);
            for sig in [Signal::Sum(0, 1), Signal::One(1), Signal::One(0)] {
                let slope = |t: f64| -> f64 { sig.of(|i| s.derivative_component(i, t)) };
                let want = slope(s.t0()) * slope(s.t1()) <= 0.0;
                assert_eq!(sig.may_turn(&s), want, "step {k}");
                let c = s.coefficients();
                assert_eq!(sig.turn_by_quotients(c, s.h()), want, "step {k}");
                if let Some(fast) = sig.turn_by_signs(c, s.h()) {
                    assert_eq!(fast, want, "step {k}");
                    by_signs += 1;
                }
                turns += usize::from(want);
            }
        }
        assert!(turns > 5000, "the test steps turn too rarely: {turns}");
        assert!(by_signs > 90_000, "signs decide too rarely: {by_signs}");
    }
}
