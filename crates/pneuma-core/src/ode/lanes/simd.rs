//! One f64 per lane, `[f64; L]`, operated on as one SIMD register: AVX-512
//! for 8 lanes, AVX for 4, SSE2 for 2 (elsewhere, and for other widths, a
//! loop over the lanes).
//!
//! Why not loops over `[f64; L]` left to the compiler: inside the lanes'
//! large inlined step, LLVM's SLP vectoriser regrouped those loops across
//! rows and columns instead of lanes, and the 8-lane elimination ran as
//! 128-bit pieces glued with `vinsertf128` / `vunpcklpd` / `vpermt2pd`
//! (about 170 shuffles for 64 arithmetic instructions in `invert_lanes`;
//! perf: the vector arithmetic of an 8-lane step cost twice the scalar
//! step's). An intrinsic per operation leaves it no such choice.
//!
//! Every operation is the IEEE operation of each lane (no fused
//! multiply-add), so each lane gets the scalar bits.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Proof that the CPU has the instruction set of `L` lanes (AVX-512F for
/// 8, AVX2 for 4); the operations are its methods.
#[derive(Clone, Copy)]
pub(super) struct Simd<const L: usize>(());

impl<const L: usize> Simd<L> {
    /// # Safety
    /// The CPU has AVX-512F if `L` is 8, AVX2 if `L` is 4.
    #[inline(always)]
    pub(super) unsafe fn new() -> Self {
        Simd(())
    }
}

/// An operation on `[f64; L]` arguments `$v`: `$w8` on AVX-512 registers
/// when L is 8, `$w4` on AVX ones when 4, `$w2` on SSE2 ones when 2 (one
/// of them survives monomorphisation), else `$scalar` lane by lane.
macro_rules! op {
    ($name:ident, |$($v:ident),+| $scalar:expr,
     $w8:expr, $w4:expr, $w2:expr) => {
        #[inline(always)]
        pub(super) fn $name(self, $($v: [f64; L]),+) -> [f64; L] {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `self` proves the CPU has the instruction set of L
            // lanes (SSE2 is every x86-64's); the loads and stores are of
            // [f64; L] arrays of exactly the register's width.
            unsafe {
                if L == 8 {
                    $(let $v = _mm512_loadu_pd($v.as_ptr());)+
                    let mut o = [0.0; L];
                    _mm512_storeu_pd(o.as_mut_ptr(), $w8);
                    return o;
                }
                if L == 4 {
                    $(let $v = _mm256_loadu_pd($v.as_ptr());)+
                    let mut o = [0.0; L];
                    _mm256_storeu_pd(o.as_mut_ptr(), $w4);
                    return o;
                }
                if L == 2 {
                    $(let $v = _mm_loadu_pd($v.as_ptr());)+
                    let mut o = [0.0; L];
                    _mm_storeu_pd(o.as_mut_ptr(), $w2);
                    return o;
                }
            }
            std::array::from_fn(|l| {
                $(let $v = $v[l];)+
                $scalar
            })
        }
    };
}

impl<const L: usize> Simd<L> {
    op!(
        add,
        |a, b| a + b,
        _mm512_add_pd(a, b),
        _mm256_add_pd(a, b),
        _mm_add_pd(a, b)
    );
    op!(
        sub,
        |a, b| a - b,
        _mm512_sub_pd(a, b),
        _mm256_sub_pd(a, b),
        _mm_sub_pd(a, b)
    );
    op!(
        mul,
        |a, b| a * b,
        _mm512_mul_pd(a, b),
        _mm256_mul_pd(a, b),
        _mm_mul_pd(a, b)
    );
    op!(
        div,
        |a, b| a / b,
        _mm512_div_pd(a, b),
        _mm256_div_pd(a, b),
        _mm_div_pd(a, b)
    );
    // -a flips the sign bit (so -0.0 from 0.0), as f64's negation does.
    op!(
        neg,
        |a| -a,
        _mm512_castsi512_pd(_mm512_xor_si512(
            _mm512_castpd_si512(a),
            _mm512_set1_epi64(i64::MIN)
        )),
        _mm256_xor_pd(a, _mm256_set1_pd(-0.0)),
        _mm_xor_pd(a, _mm_set1_pd(-0.0))
    );
    op!(
        abs,
        |a| a.abs(),
        _mm512_abs_pd(a),
        _mm256_andnot_pd(_mm256_set1_pd(-0.0), a),
        _mm_andnot_pd(_mm_set1_pd(-0.0), a)
    );
    // `if p > q { x } else { y }` in each lane (false with a NaN).
    op!(
        select_gt,
        |p, q, x, y| if p > q { x } else { y },
        _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(p, q), y, x),
        _mm256_blendv_pd(y, x, _mm256_cmp_pd::<_CMP_GT_OQ>(p, q)),
        {
            let m = _mm_cmpgt_pd(p, q);
            _mm_or_pd(_mm_and_pd(m, x), _mm_andnot_pd(m, y))
        }
    );
    // `if p == q { x } else { y }` in each lane.
    op!(
        select_eq,
        |p, q, x, y| if p == q { x } else { y },
        _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(p, q), y, x),
        _mm256_blendv_pd(y, x, _mm256_cmp_pd::<_CMP_EQ_OQ>(p, q)),
        {
            let m = _mm_cmpeq_pd(p, q);
            _mm_or_pd(_mm_and_pd(m, x), _mm_andnot_pd(m, y))
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::Isa;

    /// Values that tell the operations apart: signed zeros, infinities,
    /// NaN, subnormals, ordinary numbers.
    const V: [f64; 12] = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        5e-324,
        -1e300,
        3.0,
        1.0 / 3.0,
        7.25,
    ];

    fn lanes<const L: usize>(k: usize) -> [f64; L] {
        std::array::from_fn(|l| V[(k * 5 + l * 7) % V.len()])
    }

    /// Each lane of each operation against the f64 operation, bit for bit.
    fn check<const L: usize>(s: Simd<L>) -> usize {
        let mut checked = 0;
        for k in 0..V.len() * 3 {
            let (a, b, x, y) = (
                lanes::<L>(k),
                lanes::<L>(k + 1),
                lanes::<L>(k + 2),
                [9.0; L],
            );
            let got = [
                s.add(a, b),
                s.sub(a, b),
                s.mul(a, b),
                s.div(a, b),
                s.neg(a),
                s.abs(a),
                s.select_gt(a, b, x, y),
                s.select_eq(a, b, x, y),
                s.select_eq(a, a, x, y),
            ];
            for l in 0..L {
                let want = [
                    a[l] + b[l],
                    a[l] - b[l],
                    a[l] * b[l],
                    a[l] / b[l],
                    -a[l],
                    a[l].abs(),
                    if a[l] > b[l] { x[l] } else { y[l] },
                    if a[l] == b[l] { x[l] } else { y[l] },
                    if a[l].is_nan() { y[l] } else { x[l] },
                ];
                for (op, (g, w)) in got.iter().zip(want).enumerate() {
                    assert_eq!(g[l].to_bits(), w.to_bits(), "L={L} op {op} lane {l} k {k}");
                    checked += 1;
                }
            }
        }
        checked
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn check8() -> usize {
        check(Simd::<8>::new())
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn check4() -> usize {
        check(Simd::<4>::new())
    }

    #[test]
    fn every_width_gives_each_lane_the_f64_operation() {
        // SAFETY: SSE2 (2 lanes) and the loop widths need nothing.
        let mut n = check(unsafe { Simd::<2>::new() }) + check(unsafe { Simd::<3>::new() });
        #[cfg(target_arch = "x86_64")]
        {
            if Isa::Avx512.available() {
                // SAFETY: checked just above.
                n += unsafe { check8() };
            }
            if Isa::Avx2.available() {
                // SAFETY: checked just above.
                n += unsafe { check4() };
            }
        }
        assert!(n >= 9 * 36 * 5, "{n} lane results checked");
    }
}
