//! Chained axis steps packed exactly in fewer bytes, for the records a
//! sweep's axis cache keeps for long (issue 15, flat peak memory).
//!
//! Each of a step's six numbers (t1, a_1..a_4, x1) is kept as the XOR of
//! its bits with a prediction made from the steps before, without its
//! leading zero bytes; a byte count per number (a nibble) says how many
//! are kept. The predictions, computed the same way when packing and
//! reading back, are only guesses: any guess reads back the same bits.
//! - t1: the step before's end plus its length;
//! - a_1..a_4: the step before's polynomial continued over this step (its
//!   Taylor shift to θ = 1, scaled by the ratio of the step lengths);
//! - x1: this step's polynomial at θ = 1 (its coefficients summed).
//!
//! On the 3^8 grid's axes this keeps ~28 bytes a step instead of 48 (a_4
//! is -0.0 there, a cubic dense output, and x1 is nearly the sum).

use super::Link;
use crate::ode::DENSE_TERMS;

/// The higher coefficients of a step: a_1..a_4.
const HIGHER: usize = DENSE_TERMS - 1;

/// Numbers kept per step: t1, the higher coefficients, x1.
const NUMBERS: usize = HIGHER + 2;

/// Bytes of a step's header: a nibble per number.
const HEADER: usize = NUMBERS.div_ceil(2);

/// C(j, k) for j, k < DENSE_TERMS.
const BINOMIAL: [[f64; DENSE_TERMS]; DENSE_TERMS] = {
    let mut c = [[0.0; DENSE_TERMS]; DENSE_TERMS];
    let mut j = 0;
    while j < DENSE_TERMS {
        c[j][0] = 1.0;
        let mut k = 1;
        while k <= j {
            c[j][k] = c[j - 1][k - 1] + c[j - 1][k];
            k += 1;
        }
        j += 1;
    }
    c
};

/// What the steps read so far predict of the next.
struct Predictor {
    /// End of the last step (the next one's t0).
    t: f64,
    /// Length of the last step (0 before the first).
    h: f64,
    /// x at `t`.
    x: f64,
    /// The last step's a_1..a_4.
    higher: [f64; HIGHER],
}

impl Predictor {
    fn new(t0: f64, x0: f64) -> Self {
        Predictor {
            t: t0,
            h: 0.0,
            x: x0,
            higher: [0.0; HIGHER],
        }
    }

    fn t1(&self) -> f64 {
        self.t + self.h
    }

    /// a_1..a_4 of a step of length `h`: the last step's polynomial
    /// p(θ) = Σ a_j θ^j continued, p(1 + rφ) in powers of φ, r = h / h_last.
    fn higher(&self, h: f64) -> [f64; HIGHER] {
        let r = h / self.h;
        if !r.is_finite() {
            return [0.0; HIGHER];
        }
        let mut scale = 1.0;
        std::array::from_fn(|i| {
            let k = i + 1;
            scale *= r;
            // From a_k itself (C(k, k) = 1), which keeps its sign when the
            // rest are zeros: a_4 is -0.0 on every step of a cubic output.
            let rest = k + 1..DENSE_TERMS;
            let shifted = rest.fold(self.higher[k - 1], |c, j| {
                c + BINOMIAL[j][k] * self.higher[j - 1]
            });
            shifted * scale
        })
    }

    /// x1 of a step with coefficients `higher`: its polynomial at θ = 1.
    fn x1(&self, higher: &[f64; HIGHER]) -> f64 {
        higher.iter().fold(self.x, |x, a| x + a)
    }

    fn advance(&mut self, l: &Link) {
        self.h = l.t1 - self.t;
        self.t = l.t1;
        self.x = l.x1;
        self.higher = l.higher;
    }
}

/// The bytes `residual` keeps: all but its leading zero bytes.
fn kept_bytes(residual: u64) -> usize {
    (64 - residual.leading_zeros() as usize).div_ceil(8)
}

/// `links`, the steps after (t0, x0), packed.
pub(super) fn pack(t0: f64, x0: f64, links: &[Link]) -> Box<[u8]> {
    let mut out = Vec::with_capacity(links.len() * (HEADER + NUMBERS * 8));
    let mut p = Predictor::new(t0, x0);
    for l in links {
        let guess = p.higher(l.t1 - p.t);
        let mut residuals = [0u64; NUMBERS];
        residuals[0] = l.t1.to_bits() ^ p.t1().to_bits();
        for k in 0..HIGHER {
            residuals[k + 1] = l.higher[k].to_bits() ^ guess[k].to_bits();
        }
        residuals[NUMBERS - 1] = l.x1.to_bits() ^ p.x1(&l.higher).to_bits();
        let mut header = [0u8; HEADER];
        for (i, r) in residuals.iter().enumerate() {
            header[i / 2] |= (kept_bytes(*r) as u8) << (4 * (i % 2));
        }
        out.extend_from_slice(&header);
        for r in residuals {
            out.extend_from_slice(&r.to_le_bytes()[..kept_bytes(r)]);
        }
        p.advance(l);
    }
    // An allocation of the exact size (see `AxisSteps::exact`).
    out.as_slice().into()
}

/// Reads back the steps [`pack`] packed, each the same bits as before.
pub(super) struct Unpack<'a> {
    bytes: &'a [u8],
    left: usize,
    p: Predictor,
}

impl<'a> Unpack<'a> {
    /// The `len` steps after (t0, x0) packed in `bytes`.
    pub(super) fn new(t0: f64, x0: f64, len: usize, bytes: &'a [u8]) -> Self {
        Unpack {
            bytes,
            left: len,
            p: Predictor::new(t0, x0),
        }
    }

    /// The next `n` (<= 8) bytes as the low bytes of a u64.
    #[inline]
    fn take(&mut self, n: usize) -> u64 {
        let v = match self.bytes.first_chunk::<8>() {
            // Eight bytes at hand: one load, masked.
            Some(eight) => {
                u64::from_le_bytes(*eight) & u64::MAX.checked_shr(64 - 8 * n as u32).unwrap_or(0)
            }
            None => {
                let mut eight = [0u8; 8];
                eight[..n].copy_from_slice(&self.bytes[..n]);
                u64::from_le_bytes(eight)
            }
        };
        self.bytes = &self.bytes[n..];
        v
    }
}

impl Iterator for Unpack<'_> {
    type Item = Link;

    #[inline]
    fn next(&mut self) -> Option<Link> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let (header, rest) = self.bytes.split_first_chunk::<HEADER>()?;
        let header = *header;
        self.bytes = rest;
        let len = |i: usize| usize::from((header[i / 2] >> (4 * (i % 2))) & 0xf);
        let t1 = f64::from_bits(self.take(len(0)) ^ self.p.t1().to_bits());
        let guess = self.p.higher(t1 - self.p.t);
        let mut higher = [0.0; HIGHER];
        for k in 0..HIGHER {
            higher[k] = f64::from_bits(self.take(len(k + 1)) ^ guess[k].to_bits());
        }
        let x1 = f64::from_bits(self.take(len(NUMBERS - 1)) ^ self.p.x1(&higher).to_bits());
        let l = Link { t1, higher, x1 };
        self.p.advance(&l);
        Some(l)
    }
}
