//! One axis's position steps x_c as its record keeps them, chained: an
//! accepted step starts where the one before ended (its t0 is that step's
//! t1, its x(t0) that step's end value, both the same bits), so a step is
//! kept as its end time, its four higher monomial coefficients and its end
//! value, 48 bytes instead of a [`DenseStep<1>`]'s 72, and read back as
//! the same bits (h is t1 - t0 in both). A sweep's axis cache holds these
//! records, and the axes' steps dominate its bytes.

use crate::ode::{DenseStep, DENSE_TERMS};
use nalgebra::SVector;

/// What a step adds to the chain: its end time, the coefficients a_1..a_4
/// of its polynomial in θ, and its end value.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Link {
    t1: f64,
    higher: [f64; DENSE_TERMS - 1],
    x1: f64,
}

/// A sequence of chained one-component steps: the first step's start
/// and each step's [`Link`].
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSteps {
    t0: f64,
    x0: f64,
    links: Vec<Link>,
}

impl AxisSteps {
    /// No step yet.
    pub(super) fn new() -> Self {
        AxisSteps {
            t0: 0.0,
            x0: 0.0,
            links: Vec::new(),
        }
    }

    /// Appends `s` (reserving `first_capacity` steps at the first one);
    /// false, and nothing appended, when `s` does not start where the
    /// steps end or its h is not t1 - t0, bit for bit (then it could not
    /// be read back as it is; an integrator's accepted steps always can).
    #[inline]
    pub(super) fn push(&mut self, s: &DenseStep<1>, first_capacity: usize) -> bool {
        let c = s.coefficients();
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits();
        let starts_at_end = match self.links.last() {
            Some(l) => same(l.t1, s.t0()) && same(l.x1, c[0][0]),
            None => {
                self.t0 = s.t0();
                self.x0 = c[0][0];
                self.links.reserve(first_capacity);
                true
            }
        };
        if !(starts_at_end && same(s.h(), s.t1() - s.t0())) {
            return false;
        }
        self.links.push(Link {
            t1: s.t1(),
            higher: std::array::from_fn(|k| c[k + 1][0]),
            x1: s.y1()[0],
        });
        true
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.links.len()
    }

    /// Whether there is no step.
    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }

    /// The steps, in order, each the same bits as the step pushed.
    pub fn iter(&self) -> impl Iterator<Item = DenseStep<1>> + '_ {
        let (mut t0, mut x0) = (self.t0, self.x0);
        self.links.iter().map(move |l| {
            let [a1, a2, a3, a4] = l.higher;
            let coeffs = [x0, a1, a2, a3, a4].map(|a| SVector::from([a]));
            let s = DenseStep::new(t0, l.t1, coeffs, SVector::from([l.x1]));
            (t0, x0) = (l.t1, l.x1);
            s
        })
    }

    /// The same steps in an allocation of their exact size, for steps a
    /// sweep's axis cache may keep: the doubling growth leaves up to half
    /// of the buffer unused. A copy, not an in-place shrink, which splits
    /// the buffer and left the freed tails between live ones (the 6,561
    /// grid without reuse peaked 1.5 MB higher); the whole buffer freed
    /// serves the next tracker's growth.
    pub(super) fn exact(self) -> Self {
        if self.links.capacity() == self.links.len() {
            return self;
        }
        AxisSteps {
            links: self.links.as_slice().to_vec(),
            ..self
        }
    }

    /// The bytes the steps' allocation holds.
    pub fn bytes(&self) -> usize {
        self.links.capacity() * std::mem::size_of::<Link>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Chained steps of every shape read back as the same bits; a step that
    /// does not continue the chain is refused.
    #[test]
    fn chained_steps_read_back_bit_for_bit() {
        let mut x = 0.1_f64;
        let mut t = 0.0_f64;
        let mut want = Vec::new();
        let mut kept = AxisSteps::new();
        for k in 0..300 {
            let h = [1e-3, 0.37, 1e-12, 2.5e-4][k % 4] * (1.0 + k as f64 / 7.0);
            let t1 = if k == 299 { 5.0 } else { t + h };
            let a: [f64; 5] = std::array::from_fn(|j| {
                if j == 0 {
                    x
                } else {
                    ((k * 31 + j * 17) % 13) as f64 * 1e-7 - 6e-7
                }
            });
            let x1 = a.iter().sum::<f64>() + 1e-17;
            let s = DenseStep::new(t, t1, a.map(|v| SVector::from([v])), SVector::from([x1]));
            assert!(kept.push(&s, 8));
            want.push(s);
            (t, x) = (t1, x1);
        }
        assert_eq!(kept.len(), want.len());
        let got: Vec<DenseStep<1>> = kept.iter().collect();
        assert_eq!(got, want);
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.h().to_bits(), w.h().to_bits());
        }
        let exact = kept.clone().exact();
        assert_eq!(exact.bytes(), 300 * 48);
        assert!(exact.iter().eq(kept.iter()));
        // A gap in time, a jump in value, and -0.0 for 0.0 are refused.
        let last = *want.last().unwrap();
        let next = |t0: f64, x0: f64| {
            let mut c = [SVector::from([0.0]); 5];
            c[0] = SVector::from([x0]);
            DenseStep::new(t0, t0 + 1.0, c, SVector::from([x0]))
        };
        let (t1, x1) = (last.t1(), last.y1()[0]);
        assert!(!kept.push(&next(f64::from_bits(t1.to_bits() + 1), x1), 8));
        assert!(!kept.push(&next(t1, f64::from_bits(x1.to_bits() + 1)), 8));
        let mut zero = AxisSteps::new();
        assert!(zero.push(&next(0.0, 0.0), 8));
        assert!(!zero.push(&next(1.0, -0.0), 8));
        assert!(zero.push(&next(1.0, 0.0), 8));
        assert_eq!(kept.len(), 300);
    }
}
