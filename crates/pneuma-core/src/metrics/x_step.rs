//! One step of x = x_a + x_b as the settling, rise and range tests read
//! it: its end values and turn test, computed once, and its polynomial,
//! formed only when a test must look inside the step.
//!
//! A step of the two axes' common refinement (their records merged) is
//! the sum of both axes' polynomials re-expanded on the interval
//! ([`merged_step`]). Most of those steps are never looked inside: their
//! end values and turn test are computed here from the axes' own steps,
//! the same bits as on the re-expanded polynomial, without forming it.

use super::signal::{clear_quotient, slope_numerators, Signal, FAST_MIN_H};
use crate::ode::DenseStep;
use nalgebra::SVector;

/// x = x_a + x_b on a step of (x_a, x_b).
pub(super) const X_KEPT: Signal = Signal::Sum(0, 1);

/// The (x_a, x_b) step on [s0, s1] of the common refinement of both axes'
/// steps, from the steps `sa`, `sb` that cover it (each polynomial
/// re-expanded on the sub-interval).
pub fn merged_step(s0: f64, s1: f64, sa: &DenseStep<1>, sb: &DenseStep<1>) -> DenseStep<2> {
    let (ra, rb) = (sa.restricted(s0, s1), sb.restricted(s0, s1));
    let pair = |va: &SVector<f64, 1>, vb: &SVector<f64, 1>| SVector::from([va[0], vb[0]]);
    let (ca, cb) = (ra.coefficients(), rb.coefficients());
    let coeffs = std::array::from_fn(|k| pair(&ca[k], &cb[k]));
    DenseStep::new(s0, s1, coeffs, pair(ra.y1(), rb.y1()))
}

/// Where the step's polynomial comes from.
enum Source<'a> {
    /// A whole (x_a, x_b) step.
    Step(&'a DenseStep<2>),
    /// The interval [t0, t1] of both axes' steps, merged into the slot on
    /// first use (the caller's: an `XStep` stays small to move).
    Axes(
        &'a DenseStep<1>,
        &'a DenseStep<1>,
        &'a mut Option<DenseStep<2>>,
    ),
}

/// A step of x: start and end value, whether x may turn inside
/// ([`Signal::may_turn`] of [`X_KEPT`]), and the step itself on demand.
pub(super) struct XStep<'a> {
    pub(super) t0: f64,
    pub(super) t1: f64,
    pub(super) start: f64,
    pub(super) end: f64,
    pub(super) turns: bool,
    source: Source<'a>,
}

/// One axis's part of a merged interval [s0, s1]: its restricted step's
/// start and end value, read off its own step (`DenseStep::restricted`'s
/// y0 and y1, bit for bit), and whether the restriction is the step itself.
struct Part {
    start: f64,
    end: f64,
    whole: bool,
}

/// The last end value of one axis's part computed inside a step, by
/// Horner's rule at a nonzero θ: the next interval of the same step starts
/// there, and its start value (Horner's rule at the same θ) is the same
/// bits, so it is not computed twice.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct LastEnd {
    /// The step's (t0, t1), which tell the steps of one axis apart, and
    /// the time of the value.
    at: Option<(f64, f64, f64)>,
    value: f64,
}

impl Part {
    #[inline]
    fn of(s: &DenseStep<1>, s0: f64, s1: f64, last: &mut LastEnd) -> Part {
        let start = match last.at {
            Some(at) if at == (s.t0(), s.t1(), s0) => last.value,
            _ => s.restricted_start(0, s0),
        };
        let end = if s1 == s.t1() {
            s.y1()[0]
        } else {
            let theta = s.theta(s1);
            let end = s.horner(0, theta);
            last.at = (theta != 0.0).then_some((s.t0(), s.t1(), s1));
            last.value = end;
            end
        };
        Part {
            start,
            end,
            whole: s0 == s.t0() && s1 == s.t1(),
        }
    }
}

/// A bound on both end slopes' numerators of `s` restricted to an interval
/// of length h', each divided by h' (what the turn test adds): at most
/// (|a_1| + 4 |a_2| + 12 |a_3| + 32 |a_4|) / h, whatever the interval.
///
/// The restriction's coefficients are b'_k = β^k Σ_j C(j, k) α^(j-k) a_j
/// with α, β = h'/h in [0, 1]; its slopes are Σ k b'_k / h' at most, and
/// Σ_k k C(j, k) α^(j-k) <= j 2^(j-1). Returned times h: the caller
/// compares without dividing.
#[inline]
fn slope_bound_times_h(s: &DenseStep<1>) -> f64 {
    let c = s.coefficients();
    c[1][0].abs() + 4.0 * c[2][0].abs() + 12.0 * c[3][0].abs() + 32.0 * c[4][0].abs()
}

/// The turn test of a merged interval of length `h` whose part `whole` is
/// an axis's whole step and whose other part is `part` restricted, when
/// the whole step's slopes are more than twice the bound on the other's
/// ([`slope_bound_times_h`]) at both ends: each summed slope then has the
/// sign of the whole step's and at least half its size, so with
/// [`clear_quotient`] the product is <= 0 exactly when those signs differ.
/// None when that is not certain (the step is then merged and tested).
#[inline]
fn turn_when_one_dominates(h: f64, whole: &DenseStep<1>, part: &DenseStep<1>) -> Option<bool> {
    if h.is_nan() || h < FAST_MIN_H {
        return None;
    }
    let (n0, n1) = slope_numerators(whole.coefficients(), 0);
    // |n| / h >= 2.01 D / h_part, without the divisions (2.01: room for
    // the products' rounding and the bound's own 1e-14).
    let bound = 2.01 * slope_bound_times_h(part) * h;
    let dominates = |n: f64| clear_quotient(n, h) && n.abs() * part.h() >= bound;
    (dominates(n0) && dominates(n1)).then_some((n0 > 0.0) != (n1 > 0.0))
}

impl<'a> XStep<'a> {
    /// A whole (x_a, x_b) step.
    #[inline]
    pub(super) fn of_step(s: &'a DenseStep<2>) -> XStep<'a> {
        XStep {
            t0: s.t0(),
            t1: s.t1(),
            start: X_KEPT.start(s),
            end: X_KEPT.end(s),
            turns: X_KEPT.may_turn(s),
            source: Source::Step(s),
        }
    }

    /// The interval [s0, s1] of the axes' steps `sa`, `sb` that cover it:
    /// the values [`merged_step`]'s step would give, forming it (into
    /// `slot`, which must be empty) only when a test needs its
    /// coefficients. `last` carries each axis's [`LastEnd`] from the
    /// interval before.
    #[inline]
    pub(super) fn of_axes(
        s0: f64,
        s1: f64,
        sa: &'a DenseStep<1>,
        sb: &'a DenseStep<1>,
        slot: &'a mut Option<DenseStep<2>>,
        last: &mut [LastEnd; 2],
    ) -> XStep<'a> {
        let pa = Part::of(sa, s0, s1, &mut last[0]);
        let pb = Part::of(sb, s0, s1, &mut last[1]);
        let h = s1 - s0;
        let fast = match (pa.whole, pb.whole) {
            (true, false) => turn_when_one_dominates(h, sa, sb),
            (false, true) => turn_when_one_dominates(h, sb, sa),
            _ => None,
        };
        let mut x = XStep {
            t0: s0,
            t1: s1,
            start: pa.start + pb.start,
            end: pa.end + pb.end,
            turns: fast.unwrap_or(false),
            source: Source::Axes(sa, sb, slot),
        };
        if fast.is_none() {
            x.turns = X_KEPT.may_turn(x.step());
        }
        x
    }

    /// The step's polynomial (merged on first use).
    #[inline]
    pub(super) fn step(&mut self) -> &DenseStep<2> {
        let (t0, t1) = (self.t0, self.t1);
        match &mut self.source {
            Source::Step(s) => s,
            Source::Axes(sa, sb, slot) => slot.get_or_insert_with(|| merged_step(t0, t1, sa, sb)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::signal::tests::uniforms;
    use crate::ode::for_each_common_interval;

    /// Random steps covering [0, 1] in `n` pieces, each continuous with the
    /// next, of every shape: at rest, creeping, turning, tiny and large.
    fn steps(n: usize, seed: u64) -> Vec<DenseStep<1>> {
        let mut u = uniforms(seed);
        let mut ends: Vec<f64> = (1..n).map(|_| u()).collect();
        ends.sort_by(f64::total_cmp);
        ends.insert(0, 0.0);
        ends.push(1.0);
        let mut y0 = u() - 0.5;
        ends.windows(2)
            .enumerate()
            .map(|(k, w)| {
                let scale = [1e-3, 1e-9, 0.0, 1.0, 1e-14][k % 5];
                let mut c: [SVector<f64, 1>; 5] =
                    std::array::from_fn(|_| SVector::<f64, 1>::new(scale * (u() - 0.5)));
                c[0][0] = y0;
                if k % 3 == 0 {
                    // A turn near the end: a_1 + 2 a_2 + 3 a_3 + 4 a_4 ~ 0.
                    c[1][0] = -(2.0 * c[2][0] + 3.0 * c[3][0] + 4.0 * c[4][0]);
                }
                let y1 = SVector::<f64, 1>::new(c.iter().map(|v| v[0]).sum());
                y0 = y1[0];
                DenseStep::new(w[0], w[1], c, y1)
            })
            .collect()
    }

    /// Every field of an interval's `XStep` is what the merged step gives.
    #[test]
    fn intervals_read_as_their_merged_steps() {
        let (mut fast, mut all) = (0, 0);
        for seed in 0..200u64 {
            let a = steps(1 + (seed as usize * 7) % 40, seed);
            let b = steps(1 + (seed as usize * 3) % 11, seed ^ 0xABCD);
            let mut last = [LastEnd::default(); 2];
            for_each_common_interval(&a, &b, |s0, s1, sa, sb| {
                let m = merged_step(s0, s1, sa, sb);
                let mut slot = None;
                let mut x = XStep::of_axes(s0, s1, sa, sb, &mut slot, &mut last);
                fast += usize::from(matches!(x.source, Source::Axes(_, _, None)));
                all += 1;
                let want = XStep::of_step(&m);
                let got = (x.t0, x.t1, x.start.to_bits(), x.end.to_bits(), x.turns);
                let exp = (
                    want.t0,
                    want.t1,
                    want.start.to_bits(),
                    want.end.to_bits(),
                    want.turns,
                );
                assert_eq!(got, exp, "seed {seed}, [{s0}, {s1}]");
                assert_eq!(x.step(), &m);
            });
        }
        // Both routes are exercised: the division-free turn test, and the
        // merged step's own.
        assert!(
            fast > 500 && all - fast > 500,
            "fast turn tests: {fast} of {all}"
        );
    }
}
