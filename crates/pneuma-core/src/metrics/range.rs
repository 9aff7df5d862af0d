//! The smallest and largest value of a signal over a run, tracked step by
//! step on the dense output.

use super::signal::{sample_time, Signal, SAMPLES_PER_STEP};
use super::x_step::XStep;
use crate::ode::DenseStep;

/// An extreme of a signal found so far: its value, and the signal's step
/// and time of an interior sample (to be refined at the end), if it is one.
#[derive(Debug, Clone, Copy)]
struct Extreme {
    value: f64,
    interior: Option<(DenseStep<2>, f64)>,
}

impl Extreme {
    const fn unseen(value: f64) -> Self {
        Extreme {
            value,
            interior: None,
        }
    }
}

/// Smallest and largest value of a signal over the run, tracked step by
/// step: step ends, a scan of the steps where it may turn, and, at the end,
/// golden-section refinement of the best interior sample. A tracker of the
/// largest value only ([`RangeTracker::highest`]) leaves the smallest
/// unseen (+inf).
#[derive(Debug, Clone, Copy)]
pub(super) struct RangeTracker<const N: usize> {
    sig: Signal,
    lo: Extreme,
    hi: Extreme,
    low: bool,
}

impl<const N: usize> RangeTracker<N> {
    /// The range of `sig`.
    pub(super) fn new(sig: Signal) -> Self {
        RangeTracker {
            sig,
            lo: Extreme::unseen(f64::INFINITY),
            hi: Extreme::unseen(f64::NEG_INFINITY),
            low: true,
        }
    }

    /// The largest value of `sig` (a peak pressure), with no work spent on
    /// its smallest.
    pub(super) fn highest(sig: Signal) -> Self {
        RangeTracker {
            low: false,
            ..Self::new(sig)
        }
    }

    /// Takes the next step.
    #[inline]
    pub(super) fn observe(&mut self, s: &DenseStep<N>) {
        let sig = self.sig;
        self.see_ends(sig.start(s), sig.end(s));
        if sig.may_turn(s) {
            self.scan(s);
        }
    }

    /// A value at a step's end: an extreme with no interior sample.
    #[inline]
    fn see_ends(&mut self, start: f64, end: f64) {
        for v in [start, end] {
            if self.low && v < self.lo.value {
                self.lo = Extreme::unseen(v);
            }
            if v > self.hi.value {
                self.hi = Extreme::unseen(v);
            }
        }
    }

    /// The interior samples of a step where the signal may turn; the last
    /// new extreme among them keeps the signal's step for refinement.
    fn scan(&mut self, s: &DenseStep<N>) {
        let sig = self.sig;
        let (mut lo, mut hi) = (None, None);
        let (mut lo_v, mut hi_v) = (self.lo.value, self.hi.value);
        for k in 1..SAMPLES_PER_STEP {
            let t = sample_time(s, k);
            let v = sig.at(s, t);
            if self.low && v < lo_v {
                lo_v = v;
                lo = Some((v, t));
            }
            if v > hi_v {
                hi_v = v;
                hi = Some((v, t));
            }
        }
        for (found, best) in [(lo, &mut self.lo), (hi, &mut self.hi)] {
            if let Some((value, t)) = found {
                *best = Extreme {
                    value,
                    interior: Some((sig.project(s), t)),
                };
            }
        }
    }

    /// (smallest, largest) over every step seen.
    pub(super) fn range(&self) -> (f64, f64) {
        let sig = self.sig.kept();
        let refine = |e: &Extreme, sign: f64| -> f64 {
            let Some((s, t)) = &e.interior else {
                return e.value;
            };
            let dt = s.h() / SAMPLES_PER_STEP as f64;
            let f = |t: f64| sign * sig.at(s, t);
            let (mut a, mut b) = ((t - dt).max(s.t0()), (t + dt).min(s.t1()));
            let phi = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..60 {
                let (c, d) = (b - phi * (b - a), a + phi * (b - a));
                if f(c) > f(d) {
                    b = d;
                } else {
                    a = c;
                }
            }
            sign * (sign * e.value).max(f(0.5 * (a + b)))
        };
        (refine(&self.lo, -1.0), refine(&self.hi, 1.0))
    }
}

impl RangeTracker<2> {
    /// Takes the next step of x = x_a + x_b, formed only if it is scanned.
    #[inline]
    pub(super) fn observe_x(&mut self, x: &mut XStep) {
        self.see_ends(x.start, x.end);
        if x.turns {
            self.scan(x.step());
        }
    }
}
