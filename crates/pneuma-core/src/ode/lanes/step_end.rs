//! The end of a trial step across the lanes: the error norms, the step
//! controller's proposals and the interpolants' coefficients, each with
//! the operations of the scalar code in its order (`control::error_norm`,
//! `StepController::accept`, `rosenbrock::dense_output_into`), one SIMD
//! instruction per operation for all lanes at once. They are computed for
//! every lane and used where they apply (a rejected lane ignores its
//! proposal and interpolant); what only some lanes do (a rejection, a
//! failure, an accepted step's record) stays lane by lane.

use super::simd::Simd;
use crate::ode::control::{PredictiveState, MAX_FACTOR, MIN_FACTOR, SAFETY};
use crate::ode::dense::DENSE_TERMS;
use crate::ode::tableau::RosenbrockTableau;

/// `control::error_norm` of each lane: the RMS of err_i over
/// atol_i + rtol max(|y0_i|, |y1_i|). Where a lane's y0 is finite
/// (an accepted state always is) the bits are the scalar norm's.
// Index loops: component by component, as the scalar norm.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(super) fn error_norms<const N: usize, const L: usize>(
    s: Simd<L>,
    err: &[[f64; L]; N],
    y0: &[[f64; L]; N],
    y1: &[[f64; L]; N],
    rtol: [f64; L],
    atol: &[[f64; L]; N],
) -> [f64; L] {
    let mut sum = [0.0; L];
    for i in 0..N {
        let sc = s.add(atol[i], s.mul(rtol, s.max(s.abs(y0[i]), s.abs(y1[i]))));
        let r = s.div(err[i], sc);
        sum = s.add(sum, s.mul(r, r));
    }
    s.sqrt(s.div(sum, [N as f64; L]))
}

/// The predictive controllers' states of the lanes
/// ([`PredictiveState`]), the flags as 1.0 (set) and 0.0.
#[derive(Clone, Copy)]
pub(super) struct PredictiveLanes<const L: usize> {
    exponent: f64,
    h_prev: [f64; L],
    err_prev: [f64; L],
    accepted: [f64; L],
    last_rejected: [f64; L],
}

impl<const L: usize> PredictiveLanes<L> {
    /// The states of controllers with error exponent `exponent` (the
    /// lanes' method's), to be set lane by lane.
    pub(super) fn new(exponent: f64) -> Self {
        PredictiveLanes {
            exponent,
            h_prev: [0.0; L],
            err_prev: [1.0; L],
            accepted: [0.0; L],
            last_rejected: [0.0; L],
        }
    }

    /// Lane `l`'s state.
    #[inline(always)]
    pub(super) fn set(&mut self, l: usize, st: &PredictiveState) {
        debug_assert_eq!(st.exponent, self.exponent, "one method on the lanes");
        self.h_prev[l] = st.h_prev;
        self.err_prev[l] = st.err_prev;
        self.accepted[l] = if st.accepted { 1.0 } else { 0.0 };
        self.last_rejected[l] = if st.last_rejected { 1.0 } else { 0.0 };
    }

    /// `StepController::accept`'s proposal in each lane after a step of
    /// size `h` with error norm `err` ≤ 1 (elsewhere, any value).
    #[inline(always)]
    pub(super) fn proposals(&self, s: Simd<L>, h: [f64; L], err: [f64; L]) -> [f64; L] {
        let clamp = |v| s.clamp(v, 1.0 / MAX_FACTOR, 1.0 / MIN_FACTOR);
        let safety = [SAFETY; L];
        let mut fac = clamp(s.div(self.pow(s, err), safety));
        let gus = s.div(
            s.mul(
                s.div(self.h_prev, h),
                self.pow(s, s.div(s.mul(err, err), self.err_prev)),
            ),
            safety,
        );
        let zero = [0.0; L];
        fac = s.select_gt(self.accepted, zero, s.max(fac, clamp(gus)), fac);
        let h_new = s.div(h, fac);
        s.select_gt(self.last_rejected, zero, s.min(h_new, h), h_new)
    }

    /// `control::pow_exponent` in each lane.
    #[inline(always)]
    fn pow(&self, s: Simd<L>, x: [f64; L]) -> [f64; L] {
        let e = self.exponent;
        if e == 0.25 {
            s.sqrt(s.sqrt(x))
        } else if e == 0.5 {
            s.sqrt(x)
        } else {
            x.map(|v| v.powf(e))
        }
    }
}

/// The monomial coefficients of each lane's interpolant of a step from
/// `y` to `y1` with stages `u`, as `rosenbrock::dense_output_into` forms
/// them: `out[k][component][lane]`.
// Index loops: component by component, as the scalar axpy.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(super) fn dense_coefficients<const N: usize, const K: usize, const L: usize>(
    s: Simd<L>,
    tab: &RosenbrockTableau<K>,
    y: &[[f64; L]; N],
    y1: &[[f64; L]; N],
    u: &[[[f64; L]; N]; K],
    out: &mut [[[f64; L]; N]; DENSE_TERMS],
) {
    let mut q = [[[0.0; L]; N]; 3];
    for (qk, dk) in q.iter_mut().zip(&tab.dense) {
        for (ui, &d) in u.iter().zip(dk) {
            if d != 0.0 {
                // nalgebra's axpy(d, u, 1.0): d u 1.0 + 1.0 q, the same bits.
                for c in 0..N {
                    qk[c] = s.add(s.mul([d; L], ui[c]), qk[c]);
                }
            }
        }
    }
    let [q1, q2, q3] = q;
    for c in 0..N {
        out[0][c] = y[c];
        out[1][c] = s.add(s.sub(y1[c], y[c]), q1[c]);
        out[2][c] = s.sub(q2[c], q1[c]);
        out[3][c] = s.sub(q3[c], q2[c]);
        out[4][c] = s.neg(q3[c]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::control::{error_norm, ControllerKind, StepController};
    use crate::ode::lanes::simd::checked_on_every_width;
    use crate::ode::rosenbrock::dense_output_into;
    use crate::ode::tableau::{RODAS4, RODAS5P};
    use crate::ode::DenseStep;
    use nalgebra::SVector;

    /// A reproducible stream of numbers in [0, 1).
    struct Numbers(u64);

    impl Numbers {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }

        /// A signed value over many magnitudes, sometimes zero.
        fn signed(&mut self) -> f64 {
            let m = self.next();
            if m < 0.05 {
                return 0.0;
            }
            let v = 10f64.powf(12.0 * self.next() - 9.0);
            if m < 0.5 {
                -v
            } else {
                v
            }
        }
    }

    fn lanes_of<const N: usize, const L: usize>(v: &[SVector<f64, N>; L]) -> [[f64; L]; N] {
        std::array::from_fn(|c| std::array::from_fn(|l| v[l][c]))
    }

    fn norms<const L: usize>(s: Simd<L>, n: &mut Numbers) -> usize {
        let mut checked = 0;
        for _ in 0..200 {
            let v = |n: &mut Numbers| {
                std::array::from_fn(|_| SVector::<f64, 5>::from_fn(|_, _| n.signed()))
            };
            let (err, y0, y1, atol): ([SVector<f64, 5>; L], _, _, _) = (v(n), v(n), v(n), v(n));
            let atol = atol.map(|a| a.abs());
            let rtol: [f64; L] = std::array::from_fn(|_| 10f64.powf(-3.0 - 7.0 * n.next()));
            let at: [[f64; L]; 5] = lanes_of(&atol);
            let got = error_norms(
                s,
                &lanes_of(&err),
                &lanes_of(&y0),
                &lanes_of(&y1),
                rtol,
                &at,
            );
            for l in 0..L {
                let want = error_norm(&err[l], &y0[l], &y1[l], rtol[l], &atol[l]);
                assert_eq!(got[l].to_bits(), want.to_bits(), "L={L} lane {l}");
                checked += 1;
            }
        }
        checked
    }

    /// Controllers through random accepts, rejections and failures: each
    /// accept's step size against the lanes' proposal from the state.
    fn proposals<const L: usize>(s: Simd<L>, n: &mut Numbers, embedded_order: u32) -> usize {
        let mut c = [StepController::new(ControllerKind::Predictive, embedded_order); L];
        let exponent = c[0].predictive_state().expect("predictive").exponent;
        let mut checked = 0;
        for _ in 0..300 {
            let mut state = PredictiveLanes::<L>::new(exponent);
            let h: [f64; L] = std::array::from_fn(|_| 10f64.powf(-6.0 * n.next()));
            let err: [f64; L] = std::array::from_fn(|_| match n.next() {
                x if x < 0.05 => 0.0,
                x if x < 0.1 => 1.0,
                _ => n.next().powi(3),
            });
            for (l, cl) in c.iter().enumerate() {
                state.set(l, &cl.predictive_state().expect("predictive"));
            }
            let got = state.proposals(s, h, err);
            for l in 0..L {
                match n.next() {
                    x if x < 0.7 => {
                        let want = c[l].accept(h[l], err[l]);
                        assert_eq!(got[l].to_bits(), want.to_bits(), "L={L} lane {l}");
                        checked += 1;
                    }
                    x if x < 0.9 => {
                        c[l].reject(h[l], 1.0 + 10.0 * n.next());
                    }
                    _ => {
                        c[l].fail(h[l]);
                    }
                }
            }
        }
        checked
    }

    fn dense<const K: usize, const L: usize>(
        s: Simd<L>,
        n: &mut Numbers,
        tab: &RosenbrockTableau<K>,
    ) -> usize {
        let mut checked = 0;
        for _ in 0..50 {
            let v = |n: &mut Numbers| -> [SVector<f64, 5>; L] {
                std::array::from_fn(|_| SVector::from_fn(|_, _| n.signed()))
            };
            let (y, y1) = (v(n), v(n));
            let u: [[SVector<f64, 5>; L]; K] = std::array::from_fn(|_| v(n));
            let mut out = [[[0.0; L]; 5]; DENSE_TERMS];
            let ul: [[[f64; L]; 5]; K] = std::array::from_fn(|i| lanes_of(&u[i]));
            dense_coefficients(s, tab, &lanes_of(&y), &lanes_of(&y1), &ul, &mut out);
            for l in 0..L {
                let stages: [SVector<f64, 5>; K] = std::array::from_fn(|i| u[i][l]);
                let mut want = DenseStep::constant(0.0, y[l]);
                dense_output_into(tab, 0.0, 0.5, &y[l], &y1[l], &stages, &mut want);
                for (k, wk) in want.coefficients().iter().enumerate() {
                    for c in 0..5 {
                        assert_eq!(out[k][c][l].to_bits(), wk[c].to_bits(), "L={L} {k} {c}");
                        checked += 1;
                    }
                }
            }
        }
        checked
    }

    fn check<const L: usize>(s: Simd<L>) -> usize {
        let mut n = Numbers(L as u64);
        norms(s, &mut n)
            + proposals(s, &mut n, 3)
            + proposals(s, &mut n, 1)
            + proposals(s, &mut n, 4)
            + dense(s, &mut n, &RODAS4)
            + dense(s, &mut n, &RODAS5P)
    }

    #[test]
    fn every_width_ends_each_lane_as_the_scalar_step() {
        let n = checked_on_every_width!(check);
        assert!(n > 5 * 2000, "{n} lane results checked");
    }
}
