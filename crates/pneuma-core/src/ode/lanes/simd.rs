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
/// 8, AVX2 for 4); the operations are its methods. The lanes hand it to
/// [`OdeSystem::rhs_lanes`](crate::ode::OdeSystem::rhs_lanes), whose
/// systems compute on [`Lanes`] made with it.
#[derive(Clone, Copy, Debug)]
pub struct Simd<const L: usize>(());

impl<const L: usize> Simd<L> {
    /// # Safety
    /// The CPU has AVX-512F if `L` is 8, AVX2 if `L` is 4.
    #[inline(always)]
    pub unsafe fn new() -> Self {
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
        pub(crate) fn $name(self, $($v: [f64; L]),+) -> [f64; L] {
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

/// All bits set where `b`: the form of a lane's condition (a mask).
#[inline(always)]
fn bits(b: bool) -> f64 {
    f64::from_bits(if b { u64::MAX } else { 0 })
}

/// A bitwise operation on the f64s' bits.
#[inline(always)]
fn bitwise(a: f64, b: f64, f: impl Fn(u64, u64) -> u64) -> f64 {
    f64::from_bits(f(a.to_bits(), b.to_bits()))
}

/// The AVX-512 mask of the lanes whose bits are not all zero.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn mask8(m: __m512d) -> __mmask8 {
    let m = _mm512_castpd_si512(m);
    _mm512_test_epi64_mask(m, m)
}

/// Set bits in the lanes of AVX-512 mask `k`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn bits8(k: __mmask8) -> __m512d {
    _mm512_castsi512_pd(_mm512_maskz_set1_epi64(k, -1))
}

/// A comparison as a mask per lane (all bits set where it holds, false
/// with a NaN as f64's operators).
macro_rules! cmp {
    ($name:ident, $op:tt, $pred:ident, $sse:ident) => {
        op!(
            $name,
            |a, b| bits(a $op b),
            bits8(_mm512_cmp_pd_mask::<$pred>(a, b)),
            _mm256_cmp_pd::<$pred>(a, b),
            $sse(a, b)
        );
    };
}

impl<const L: usize> Simd<L> {
    // IEEE square root, correctly rounded as f64::sqrt.
    op!(
        sqrt,
        |a| a.sqrt(),
        _mm512_sqrt_pd(a),
        _mm256_sqrt_pd(a),
        _mm_sqrt_pd(a)
    );
    // |a| with the sign bit of `b`, as f64::copysign.
    op!(
        copysign,
        |a, b| a.copysign(b),
        _mm512_castsi512_pd(_mm512_or_si512(
            _mm512_andnot_si512(_mm512_set1_epi64(i64::MIN), _mm512_castpd_si512(a)),
            _mm512_and_si512(_mm512_set1_epi64(i64::MIN), _mm512_castpd_si512(b))
        )),
        _mm256_or_pd(
            _mm256_andnot_pd(_mm256_set1_pd(-0.0), a),
            _mm256_and_pd(_mm256_set1_pd(-0.0), b)
        ),
        _mm_or_pd(
            _mm_andnot_pd(_mm_set1_pd(-0.0), a),
            _mm_and_pd(_mm_set1_pd(-0.0), b)
        )
    );
    // The bits of both masks, of either, and of `b` without `a`.
    op!(
        and,
        |a, b| bitwise(a, b, |x, y| x & y),
        _mm512_castsi512_pd(_mm512_and_si512(
            _mm512_castpd_si512(a),
            _mm512_castpd_si512(b)
        )),
        _mm256_and_pd(a, b),
        _mm_and_pd(a, b)
    );
    op!(
        or,
        |a, b| bitwise(a, b, |x, y| x | y),
        _mm512_castsi512_pd(_mm512_or_si512(
            _mm512_castpd_si512(a),
            _mm512_castpd_si512(b)
        )),
        _mm256_or_pd(a, b),
        _mm_or_pd(a, b)
    );
    op!(
        andnot,
        |a, b| bitwise(a, b, |x, y| !x & y),
        _mm512_castsi512_pd(_mm512_andnot_si512(
            _mm512_castpd_si512(a),
            _mm512_castpd_si512(b)
        )),
        _mm256_andnot_pd(a, b),
        _mm_andnot_pd(a, b)
    );
    cmp!(cmp_lt, <, _CMP_LT_OQ, _mm_cmplt_pd);
    cmp!(cmp_le, <=, _CMP_LE_OQ, _mm_cmple_pd);
    cmp!(cmp_gt, >, _CMP_GT_OQ, _mm_cmpgt_pd);
    cmp!(cmp_ge, >=, _CMP_GE_OQ, _mm_cmpge_pd);
    cmp!(cmp_eq, ==, _CMP_EQ_OQ, _mm_cmpeq_pd);
    // `x` in the lanes of mask `m`, else `y`.
    op!(
        blend,
        |m, x, y| if m.to_bits() != 0 { x } else { y },
        _mm512_mask_blend_pd(mask8(m), y, x),
        _mm256_blendv_pd(y, x, m),
        _mm_or_pd(_mm_and_pd(m, x), _mm_andnot_pd(m, y))
    );

    /// Whether some lane of mask `m` is set.
    #[inline(always)]
    pub(crate) fn any(self, m: [f64; L]) -> bool {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `op!`.
        unsafe {
            if L == 8 {
                return mask8(_mm512_loadu_pd(m.as_ptr())) != 0;
            }
            if L == 4 {
                return _mm256_movemask_pd(_mm256_loadu_pd(m.as_ptr())) != 0;
            }
            if L == 2 {
                return _mm_movemask_pd(_mm_loadu_pd(m.as_ptr())) != 0;
            }
        }
        m.iter().any(|v| v.to_bits() != 0)
    }
}

/// The sum of `$check(s)` over every width this CPU runs, for the tests:
/// `$check` is a function generic over the lane count that returns how
/// many lane results it checked; it runs on 2 lanes (SSE2), 3 (the
/// portable loop), and 4 and 8 where the CPU has AVX2 and AVX-512.
#[cfg(test)]
macro_rules! checked_on_every_width {
    ($check:ident) => {{
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f")]
        unsafe fn check8() -> usize {
            $check($crate::ode::Simd::<8>::new())
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn check4() -> usize {
            $check($crate::ode::Simd::<4>::new())
        }

        // SAFETY: SSE2 (2 lanes) and the loop width need nothing.
        #[allow(unused_mut)]
        let mut n = $check(unsafe { $crate::ode::Simd::<2>::new() })
            + $check(unsafe { $crate::ode::Simd::<3>::new() });
        #[cfg(target_arch = "x86_64")]
        {
            if $crate::ode::Isa::Avx512.available() {
                // SAFETY: checked just above.
                n += unsafe { check8() };
            }
            if $crate::ode::Isa::Avx2.available() {
                // SAFETY: checked just above.
                n += unsafe { check4() };
            }
        }
        n
    }};
}
#[cfg(test)]
pub(super) use checked_on_every_width;

#[cfg(test)]
mod tests {
    use super::*;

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
                s.sqrt(a),
                s.copysign(x, a),
                s.cmp_lt(a, b),
                s.cmp_le(a, b),
                s.cmp_gt(a, b),
                s.cmp_ge(a, b),
                s.cmp_eq(a, b),
                s.blend(s.cmp_lt(a, b), x, y),
                s.and(s.cmp_le(a, b), s.cmp_ge(a, b)),
                s.or(s.cmp_lt(a, b), s.cmp_gt(a, b)),
                s.andnot(s.cmp_lt(a, b), s.cmp_le(a, b)),
            ];
            let lt = s.cmp_lt(a, b);
            assert_eq!(s.any(lt), (0..L).any(|l| a[l] < b[l]), "L={L} any, k {k}");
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
                    a[l].sqrt(),
                    x[l].copysign(a[l]),
                    bits(a[l] < b[l]),
                    bits(a[l] <= b[l]),
                    bits(a[l] > b[l]),
                    bits(a[l] >= b[l]),
                    bits(a[l] == b[l]),
                    if a[l] < b[l] { x[l] } else { y[l] },
                    bits(a[l] == b[l]),
                    bits((a[l] < b[l]) | (a[l] > b[l])), // not `!=`: false with a NaN
                    bits(a[l] == b[l]),
                ];
                for (op, (g, w)) in got.iter().zip(want).enumerate() {
                    assert_eq!(g[l].to_bits(), w.to_bits(), "L={L} op {op} lane {l} k {k}");
                    checked += 1;
                }
            }
        }
        checked
    }

    #[test]
    fn every_width_gives_each_lane_the_f64_operation() {
        let n = checked_on_every_width!(check);
        assert!(n >= 20 * 36 * 5, "{n} lane results checked");
    }
}
