//! One arithmetic for a system's scalar path and its SIMD lanes.
//!
//! A system's rates written once, generic over [`Real`], run on `f64` in
//! the scalar step and on [`Lanes`] (one f64 per lane, one problem per
//! lane, the [`Simd`] operations) in [`integrate_lanes`](super::integrate_lanes).
//! Every operation of the trait is IEEE-exact per lane (+, −, ×, ÷, sqrt,
//! sign and bit operations, selections), so each lane computes the very
//! bits the scalar path computes from the same inputs; there is no fused
//! multiply-add. The transcendental functions (exp, powf) are libm's on
//! both paths, called lane by lane on the lanes: the same bits without a
//! second implementation of them to keep equal to libm's (a vector exp of
//! fdlibm's method was tried in an earlier round: within 1 ulp of libm, but
//! slower on the latency-bound scalar step, and it moved every result).
//!
//! Branches of the scalar code become [`branch!`]: `f64` takes one side,
//! the lanes take both and select per lane.

use super::simd::Simd;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A condition per lane: `bool` for `f64`, [`LaneMask`] for [`Lanes`].
pub trait Mask: Copy {
    /// Both conditions.
    fn and(self, other: Self) -> Self;
    /// Either condition.
    fn or(self, other: Self) -> Self;
    /// The opposite condition.
    fn not(self) -> Self;
    /// True in some lane.
    fn any(self) -> bool;
}

/// A value per lane chosen by a mask: numbers and the small structs
/// (tuples, [`blend_fields!`]) that rates pass around.
pub trait Blend<M>: Sized {
    /// `a` where `m` holds, else `b`.
    fn blend(m: M, a: Self, b: Self) -> Self;
}

/// The arithmetic of a system's rates (see the module doc): IEEE-exact per
/// lane, the same on `f64` and on [`Lanes`].
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Blend<Self::Mask>
{
    /// The type of a condition per lane.
    type Mask: Mask + Blend<Self::Mask>;
    /// Square root (IEEE: correctly rounded).
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// `f64::signum` per lane.
    fn signum(self) -> Self;
    /// |self| with the sign of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// `f64::powf` per lane (libm; lane by lane on the lanes).
    fn powf(self, e: Self) -> Self;
    /// `f64::exp` per lane (libm; lane by lane on the lanes).
    fn exp(self) -> Self;
    /// The exps of `a` and `b`: on the lanes, the calls of both in one run.
    #[inline(always)]
    fn exp_pair(a: Self, b: Self) -> (Self, Self) {
        (a.exp(), b.exp())
    }
    /// self < o.
    fn lt(self, o: Self) -> Self::Mask;
    /// self <= o.
    fn le(self, o: Self) -> Self::Mask;
    /// self > o.
    fn gt(self, o: Self) -> Self::Mask;
    /// self >= o.
    fn ge(self, o: Self) -> Self::Mask;
    /// self == o.
    fn eq(self, o: Self) -> Self::Mask;
    /// `v` in every lane, in the arithmetic of `self` (a constant of the
    /// rates: the lanes need their [`Simd`] to make one).
    fn splat(self, v: f64) -> Self;

    /// `Some(m)` for `f64`, whose condition takes one side of a
    /// [`branch!`]; None for the lanes, which take both and select.
    fn one_side(m: Self::Mask) -> Option<bool>;

    /// `a` where `m` holds, else `b`.
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Self::blend(m, a, b)
    }
}

impl Blend<bool> for f64 {
    #[inline(always)]
    fn blend(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

impl Blend<bool> for bool {
    #[inline(always)]
    fn blend(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

impl Mask for bool {
    #[inline(always)]
    fn and(self, other: Self) -> Self {
        self && other
    }
    #[inline(always)]
    fn or(self, other: Self) -> Self {
        self || other
    }
    #[inline(always)]
    fn not(self) -> Self {
        !self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn signum(self) -> Self {
        f64::signum(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        f64::powf(self, e)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn splat(self, v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn one_side(m: bool) -> Option<bool> {
        Some(m)
    }
}

/// One f64 per lane, operated on with the [`Simd`] it was made with.
#[derive(Clone, Copy, Debug)]
pub struct Lanes<const L: usize> {
    v: [f64; L],
    s: Simd<L>,
}

/// One condition per lane: all bits set where it holds.
#[derive(Clone, Copy, Debug)]
pub struct LaneMask<const L: usize> {
    m: [f64; L],
    s: Simd<L>,
}

impl<const L: usize> Lanes<L> {
    /// The lanes of `v`.
    #[inline(always)]
    pub fn new(s: Simd<L>, v: [f64; L]) -> Self {
        Lanes { v, s }
    }

    /// The f64 of each lane.
    #[inline(always)]
    pub fn get(self) -> [f64; L] {
        self.v
    }

    #[inline(always)]
    fn with(self, v: [f64; L]) -> Self {
        Lanes { v, s: self.s }
    }

    #[inline(always)]
    fn mask(self, m: [f64; L]) -> LaneMask<L> {
        LaneMask { m, s: self.s }
    }
}

impl<const L: usize> LaneMask<L> {
    /// The condition of each lane.
    #[inline(always)]
    pub fn new(s: Simd<L>, m: [bool; L]) -> Self {
        LaneMask {
            m: m.map(|b| f64::from_bits(if b { u64::MAX } else { 0 })),
            s,
        }
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                self.with(self.s.$f(self.v, b.v))
            }
        }
    };
}
lane_op!(Add, add);
lane_op!(Sub, sub);
lane_op!(Mul, mul);
lane_op!(Div, div);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.with(self.s.neg(self.v))
    }
}

impl<const L: usize> Blend<LaneMask<L>> for Lanes<L> {
    #[inline(always)]
    fn blend(m: LaneMask<L>, a: Self, b: Self) -> Self {
        a.with(a.s.blend(m.m, a.v, b.v))
    }
}

impl<const L: usize> Blend<LaneMask<L>> for LaneMask<L> {
    #[inline(always)]
    fn blend(m: LaneMask<L>, a: Self, b: Self) -> Self {
        LaneMask {
            m: a.s.blend(m.m, a.m, b.m),
            s: a.s,
        }
    }
}

impl<const L: usize> Mask for LaneMask<L> {
    #[inline(always)]
    fn and(self, other: Self) -> Self {
        LaneMask {
            m: self.s.and(self.m, other.m),
            s: self.s,
        }
    }
    #[inline(always)]
    fn or(self, other: Self) -> Self {
        LaneMask {
            m: self.s.or(self.m, other.m),
            s: self.s,
        }
    }
    #[inline(always)]
    fn not(self) -> Self {
        LaneMask {
            m: self.s.andnot(self.m, [f64::from_bits(u64::MAX); L]),
            s: self.s,
        }
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.s.any(self.m)
    }
}

impl<const L: usize> Real for Lanes<L> {
    type Mask = LaneMask<L>;
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.with(self.s.sqrt(self.v))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.with(self.s.abs(self.v))
    }
    /// 1 with the sign of each lane, NaN (f64's) in a NaN lane.
    #[inline(always)]
    fn signum(self) -> Self {
        let s = self.s;
        let one = s.copysign([1.0; L], self.v);
        self.with(s.blend(s.cmp_eq(self.v, self.v), one, [f64::NAN; L]))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        self.with(self.s.copysign(self.v, sign.v))
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        self.with(std::array::from_fn(|l| self.v[l].powf(e.v[l])))
    }
    /// libm's exp lane by lane: the arguments stored first, then the calls
    /// one after the other (nothing else is live across them).
    #[inline(always)]
    fn exp(self) -> Self {
        self.with(self.v.map(f64::exp))
    }
    #[inline(always)]
    fn exp_pair(a: Self, b: Self) -> (Self, Self) {
        let [ea, eb] = [a.v, b.v].map(|v| v.map(f64::exp));
        (a.with(ea), b.with(eb))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<L> {
        self.mask(self.s.cmp_lt(self.v, o.v))
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<L> {
        self.mask(self.s.cmp_le(self.v, o.v))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<L> {
        self.mask(self.s.cmp_gt(self.v, o.v))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> LaneMask<L> {
        self.mask(self.s.cmp_ge(self.v, o.v))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> LaneMask<L> {
        self.mask(self.s.cmp_eq(self.v, o.v))
    }
    #[inline(always)]
    fn splat(self, v: f64) -> Self {
        self.with([v; L])
    }
    #[inline(always)]
    fn one_side(_: LaneMask<L>) -> Option<bool> {
        None
    }
}

/// Field `f` of each lane's part: the lanes of a constant.
#[inline(always)]
pub fn gather<const L: usize, S>(s: Simd<L>, parts: &[&S; L], f: impl Fn(&S) -> f64) -> Lanes<L> {
    Lanes::new(s, std::array::from_fn(|l| f(parts[l])))
}

/// Flag `f` of each lane's part.
#[inline(always)]
pub fn gather_mask<const L: usize, S>(
    s: Simd<L>,
    parts: &[&S; L],
    f: impl Fn(&S) -> bool,
) -> LaneMask<L> {
    LaneMask::new(s, std::array::from_fn(|l| f(parts[l])))
}

impl<M: Copy, A: Blend<M>, B: Blend<M>> Blend<M> for (A, B) {
    #[inline(always)]
    fn blend(m: M, a: Self, b: Self) -> Self {
        (A::blend(m, a.0, b.0), B::blend(m, a.1, b.1))
    }
}

impl<M: Copy, A: Blend<M>, B: Blend<M>, C: Blend<M>> Blend<M> for (A, B, C) {
    #[inline(always)]
    fn blend(m: M, a: Self, b: Self) -> Self {
        (
            A::blend(m, a.0, b.0),
            B::blend(m, a.1, b.1),
            C::blend(m, a.2, b.2),
        )
    }
}

impl<M: Copy, A: Blend<M>, B: Blend<M>, C: Blend<M>, D: Blend<M>> Blend<M> for (A, B, C, D) {
    #[inline(always)]
    fn blend(m: M, a: Self, b: Self) -> Self {
        (
            A::blend(m, a.0, b.0),
            B::blend(m, a.1, b.1),
            C::blend(m, a.2, b.2),
            D::blend(m, a.3, b.3),
        )
    }
}

/// `Blend` for a struct of `Real` fields, field by field.
macro_rules! blend_fields {
    ($ty:ident { $($f:ident),* $(,)? }) => {
        impl<T: $crate::ode::Real> $crate::ode::Blend<T::Mask> for $ty<T> {
            #[inline(always)]
            fn blend(m: T::Mask, a: Self, b: Self) -> Self {
                $ty { $($f: T::select(m, a.$f, b.$f)),* }
            }
        }
    };
}
pub(crate) use blend_fields;

/// `$then` where the mask `$m` holds, else `$els`, in the arithmetic of
/// the [`Real`] type `$t`: `f64` evaluates one side (an `if`), the lanes
/// evaluate both for every lane and select per lane (a side evaluated for
/// lanes that do not take it may give inf or NaN there, which the
/// selection drops). A macro, not a function of two closures: closures
/// stayed out of line in an earlier round (calls in the hot loop); the
/// sides are expanded in place, and the match on [`Real::one_side`], a
/// constant of the type, keeps the one form that applies.
macro_rules! branch {
    ($t:ty, $m:expr, $then:expr, $els:expr $(,)?) => {{
        let m = $m;
        match <$t as $crate::ode::Real>::one_side(m) {
            Some(true) => $then,
            Some(false) => $els,
            None => $crate::ode::Blend::blend(m, $then, $els),
        }
    }};
}
pub(crate) use branch;

/// As [`branch!`], for a costly side that lanes rarely take (libm's
/// `powf`): the lanes evaluate `$then` only when some lane takes it, and
/// `$base` always.
macro_rules! rare {
    ($t:ty, $m:expr, $then:expr, $base:expr $(,)?) => {{
        let m = $m;
        match <$t as $crate::ode::Real>::one_side(m) {
            Some(true) => $then,
            Some(false) => $base,
            None => {
                let base = $base;
                if $crate::ode::Mask::any(m) {
                    $crate::ode::Blend::blend(m, $then, base)
                } else {
                    base
                }
            }
        }
    }};
}
pub(crate) use rare;
