//! [`Simd`] operations the step end needs besides those of `simd.rs`
//! (its square root is `simd.rs`'s).

use super::simd::Simd;

impl<const L: usize> Simd<L> {
    /// `a.max(b)` in each lane where `a` is not NaN (where `b` is, `a`);
    /// of +0 and −0, `a`, where `f64::max` may give either.
    #[inline(always)]
    pub(super) fn max(self, a: [f64; L], b: [f64; L]) -> [f64; L] {
        self.select_gt(b, a, b, a)
    }

    /// `a.min(b)` in each lane where `a` is not NaN (where `b` is, `a`);
    /// of +0 and −0, `a`, where `f64::min` may give either.
    #[inline(always)]
    pub(super) fn min(self, a: [f64; L], b: [f64; L]) -> [f64; L] {
        self.select_gt(a, b, b, a)
    }

    /// `a.clamp(lo, hi)` in each lane (NaN stays NaN), as `f64::clamp`
    /// does it: lo where a < lo, then hi where a > hi.
    #[inline(always)]
    pub(super) fn clamp(self, a: [f64; L], lo: f64, hi: f64) -> [f64; L] {
        let a = self.select_gt([lo; L], a, [lo; L], a);
        self.select_gt(a, [hi; L], [hi; L], a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::lanes::simd::checked_on_every_width;

    const V: [f64; 11] = [
        0.0,
        2.0,
        1.0,
        0.25,
        f64::INFINITY,
        f64::NAN,
        5e-324,
        1e300,
        3.0,
        1.0 / 3.0,
        7.25,
    ];

    fn check<const L: usize>(s: Simd<L>) -> usize {
        let mut n = 0;
        for k in 0..V.len() * 2 {
            let a: [f64; L] = std::array::from_fn(|l| V[(k * 3 + l * 5) % V.len()]);
            let b: [f64; L] = std::array::from_fn(|l| V[(k * 7 + l * 2 + 1) % V.len()]);
            let (r, mx, mn, cl) = (s.sqrt(a), s.max(a, b), s.min(a, b), s.clamp(a, 0.5, 3.0));
            for l in 0..L {
                assert_eq!(r[l].to_bits(), a[l].sqrt().to_bits(), "sqrt L={L} {}", a[l]);
                assert_eq!(
                    cl[l].to_bits(),
                    a[l].clamp(0.5, 3.0).to_bits(),
                    "clamp {}",
                    a[l]
                );
                if !a[l].is_nan() {
                    assert_eq!(mx[l].to_bits(), a[l].max(b[l]).to_bits(), "max L={L}");
                    assert_eq!(mn[l].to_bits(), a[l].min(b[l]).to_bits(), "min L={L}");
                }
                n += 1;
            }
        }
        n
    }

    #[test]
    fn every_width_gives_each_lane_the_f64_operation() {
        let n = checked_on_every_width!(check);
        assert!(n >= 22 * 5, "{n} lane results checked");
    }
}
