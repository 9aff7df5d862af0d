//! One axis's position steps x_c as its record keeps them, chained: an
//! accepted step starts where the one before ended (its t0 is that step's
//! t1, its x(t0) that step's end value, both the same bits), so a step is
//! kept as its end time, its four higher monomial coefficients and its end
//! value, 48 bytes instead of a [`DenseStep<1>`]'s 72, and read back as
//! the same bits (h is t1 - t0 in both). A sweep's axis cache holds these
//! records, and the axes' steps dominate its bytes: what it keeps for long
//! it keeps [`packed`](AxisSteps::packed), about 28 bytes a step.

mod packed;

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

/// How the steps are held.
#[derive(Debug, Clone)]
enum Links {
    /// One [`Link`] a step, as pushed.
    Plain(Vec<Link>),
    /// `len` steps in [`packed`]'s bytes (no more pushes).
    Packed { len: usize, bytes: Box<[u8]> },
}

/// A sequence of chained one-component steps: the first step's start
/// and each step's [`Link`].
#[derive(Debug, Clone)]
pub struct AxisSteps {
    t0: f64,
    x0: f64,
    links: Links,
}

/// Equal when the steps are (as [`DenseStep`]s compare), however held.
impl PartialEq for AxisSteps {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

/// The steps of [`AxisSteps::by_form`], by the form they are held in.
pub enum ByForm<P, Q> {
    /// Plain steps.
    Plain(P),
    /// [`Packed`](AxisSteps::packed) steps.
    Packed(Q),
}

/// The steps after (t0, x0) whose links are `links`.
#[inline]
fn chained(
    mut t0: f64,
    mut x0: f64,
    links: impl Iterator<Item = Link>,
) -> impl Iterator<Item = DenseStep<1>> {
    links.map(move |l| {
        let [a1, a2, a3, a4] = l.higher;
        let coeffs = [x0, a1, a2, a3, a4].map(|a| SVector::from([a]));
        let s = DenseStep::new(t0, l.t1, coeffs, SVector::from([l.x1]));
        (t0, x0) = (l.t1, l.x1);
        s
    })
}

/// The links of [`AxisSteps::iter`], from either form.
enum LinkIter<'a> {
    Plain(std::slice::Iter<'a, Link>),
    Packed(packed::Unpack<'a>),
}

impl Iterator for LinkIter<'_> {
    type Item = Link;

    #[inline]
    fn next(&mut self) -> Option<Link> {
        match self {
            LinkIter::Plain(links) => links.next().copied(),
            LinkIter::Packed(links) => links.next(),
        }
    }
}

impl AxisSteps {
    /// No step yet.
    pub(super) fn new() -> Self {
        AxisSteps {
            t0: 0.0,
            x0: 0.0,
            links: Links::Plain(Vec::new()),
        }
    }

    /// Appends `s` (reserving `first_capacity` steps at the first one);
    /// false, and nothing appended, when `s` does not start where the
    /// steps end or its h is not t1 - t0, bit for bit (then it could not
    /// be read back as it is; an integrator's accepted steps always can).
    /// Steps [`packed`](Self::packed) take no more.
    #[inline]
    pub(super) fn push(&mut self, s: &DenseStep<1>, first_capacity: usize) -> bool {
        let Links::Plain(links) = &mut self.links else {
            return false;
        };
        let c = s.coefficients();
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits();
        let starts_at_end = match links.last() {
            Some(l) => same(l.t1, s.t0()) && same(l.x1, c[0][0]),
            None => {
                self.t0 = s.t0();
                self.x0 = c[0][0];
                links.reserve(first_capacity);
                true
            }
        };
        if !(starts_at_end && same(s.h(), s.t1() - s.t0())) {
            return false;
        }
        links.push(Link {
            t1: s.t1(),
            higher: std::array::from_fn(|k| c[k + 1][0]),
            x1: s.y1()[0],
        });
        true
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        match &self.links {
            Links::Plain(links) => links.len(),
            Links::Packed { len, .. } => *len,
        }
    }

    /// Whether there is no step.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The steps, in order, each the same bits as the step pushed.
    pub fn iter(&self) -> impl Iterator<Item = DenseStep<1>> + '_ {
        let links = match &self.links {
            Links::Plain(links) => LinkIter::Plain(links.iter()),
            Links::Packed { len, bytes } => {
                LinkIter::Packed(packed::Unpack::new(self.t0, self.x0, *len, bytes))
            }
        };
        chained(self.t0, self.x0, links)
    }

    /// [`iter`](Self::iter) as an iterator of the form the steps are held
    /// in: a loop over the steps of two axes, matched on both forms, is
    /// compiled for each pair, and over plain steps it is the loop over a
    /// slice (through [`iter`](Self::iter), the choice of form on every
    /// step kept the merge of two axes from being inlined: 15 % more time
    /// on the 6,561 grid).
    pub fn by_form(
        &self,
    ) -> ByForm<impl Iterator<Item = DenseStep<1>> + '_, impl Iterator<Item = DenseStep<1>> + '_>
    {
        match &self.links {
            Links::Plain(links) => ByForm::Plain(chained(self.t0, self.x0, links.iter().copied())),
            Links::Packed { len, bytes } => ByForm::Packed(chained(
                self.t0,
                self.x0,
                packed::Unpack::new(self.t0, self.x0, *len, bytes),
            )),
        }
    }

    /// The same steps in an allocation of their exact size, for steps a
    /// sweep's axis cache may keep: the doubling growth leaves up to half
    /// of the buffer unused. A copy, not an in-place shrink, which splits
    /// the buffer and left the freed tails between live ones (the 6,561
    /// grid without reuse peaked 1.5 MB higher); the whole buffer freed
    /// serves the next tracker's growth.
    pub(super) fn exact(self) -> Self {
        match &self.links {
            Links::Plain(links) if links.capacity() != links.len() => AxisSteps {
                links: Links::Plain(links.as_slice().to_vec()),
                ..self
            },
            _ => self,
        }
    }

    /// The same steps packed exactly in fewer bytes (about 28 a step on
    /// the 3^8 grid's axes instead of 48; see `axis_steps/packed.rs`), for steps kept
    /// for long: reading them back costs a few more operations a step.
    /// Packed steps take no more pushes.
    pub fn packed(&self) -> Self {
        let bytes = match &self.links {
            Links::Plain(links) => packed::pack(self.t0, self.x0, links),
            Links::Packed { .. } => return self.clone(),
        };
        AxisSteps {
            links: Links::Packed {
                len: self.len(),
                bytes,
            },
            ..*self
        }
    }

    /// Whether the steps are [`packed`](Self::packed).
    pub fn is_packed(&self) -> bool {
        matches!(self.links, Links::Packed { .. })
    }

    /// The bytes the steps' allocation holds.
    pub fn bytes(&self) -> usize {
        match &self.links {
            Links::Plain(links) => links.capacity() * std::mem::size_of::<Link>(),
            Links::Packed { bytes, .. } => bytes.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every number of `kept`'s steps is the same bits as `want`'s.
    fn assert_same_bits(kept: &AxisSteps, want: &[DenseStep<1>]) {
        let bits = |s: &DenseStep<1>| {
            let c = s.coefficients().map(|c| c[0].to_bits());
            (
                s.t0().to_bits(),
                s.t1().to_bits(),
                s.h().to_bits(),
                c,
                s.y1()[0].to_bits(),
            )
        };
        assert_eq!(kept.len(), want.len());
        for (k, (g, w)) in kept.iter().zip(want).enumerate() {
            assert_eq!(bits(&g), bits(w), "step {k}");
        }
    }

    /// A step from (t0, x0) to t1 with higher coefficients `higher` and
    /// end value x1.
    fn step(t0: f64, t1: f64, x0: f64, higher: [f64; 4], x1: f64) -> DenseStep<1> {
        let [a1, a2, a3, a4] = higher;
        let c = [x0, a1, a2, a3, a4].map(|v| SVector::from([v]));
        DenseStep::new(t0, t1, c, SVector::from([x1]))
    }

    /// Steps of a smooth decaying motion with growing step sizes, as an
    /// axis that settles gives (a_4 zero, x1 close to the sum), and steps
    /// of odd values (signed zeros, NaN, infinities, subnormals, huge
    /// jumps in h): packed, they read back the same bits, and the smooth
    /// ones in fewer bytes.
    #[test]
    fn packed_steps_read_back_bit_for_bit_in_fewer_bytes() {
        let x = |t: f64| 0.05 * (1.0 - (-3.0 * t).exp() * (7.0 * t).cos());
        let v = |t: f64| 0.05 * (-3.0 * t).exp() * (3.0 * (7.0 * t).cos() + 7.0 * (7.0 * t).sin());
        let mut smooth = Vec::new();
        let (mut t, mut h, mut x0) = (0.0_f64, 1e-5_f64, x(0.0));
        while t < 5.0 {
            let t1 = (t + h).min(5.0);
            let h1 = t1 - t;
            // A cubic in θ through x0 with the slope at t (a_4 = 0), and
            // the exact end value: close to, not equal to, the sum.
            let a1 = v(t) * h1;
            let a3 = 0.1 * a1 * h1;
            let a2 = x(t1) - x0 - a1 - a3;
            smooth.push(step(t, t1, x0, [a1, a2, a3, 0.0], x(t1)));
            (t, h, x0) = (t1, h * 1.37, x(t1));
        }
        let odd_values = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE / 4.0,
            -1e300,
            1.0,
        ];
        let mut odd = Vec::new();
        let (mut t, mut x0) = (0.0_f64, 0.1_f64);
        for k in 0..64 {
            let t1 = t + [1e-9, 3.0, 1e-300, 0.5][k % 4];
            let higher = std::array::from_fn(|j| odd_values[(k * 3 + j * 5) % odd_values.len()]);
            let x1 = odd_values[(k * 7) % odd_values.len()];
            odd.push(step(t, t1, x0, higher, x1));
            (t, x0) = (t1, x1);
        }
        for (name, want) in [("smooth", &smooth), ("odd", &odd)] {
            let mut kept = AxisSteps::new();
            for s in want.iter() {
                assert!(kept.push(s, 8), "{name}");
            }
            let packed = kept.packed();
            assert!(packed.is_packed() && !kept.is_packed());
            // Equal as steps compare (NaN is not equal to itself).
            assert_eq!(packed == kept, name == "smooth");
            assert_same_bits(&packed, want);
            assert_same_bits(&packed.packed(), want);
            // Packed steps take no more.
            let mut more = packed.clone();
            assert!(!more.push(want.last().unwrap(), 8));
            assert_eq!(more.len(), want.len());
            if name == "smooth" {
                let plain = kept.exact().bytes();
                assert!(
                    packed.bytes() * 10 < plain * 7,
                    "{} of {plain} bytes",
                    packed.bytes()
                );
            }
        }
        assert!(AxisSteps::new().packed().iter().next().is_none());
    }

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
        let packed = kept.packed();
        assert!(packed.is_packed() && !kept.is_packed());
        assert_eq!(packed.len(), 300);
        assert_eq!(packed, kept);
        assert_same_bits(&packed, &want);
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
