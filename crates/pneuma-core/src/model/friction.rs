//! Friction of one piston (paper eqs. 15-16 with reading R5).

use crate::ode::{branch, gather, gather_mask, rare, Lanes, Mask, Real, Simd};
use crate::params::Friction;

/// A friction force (N) and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionForce<T = f64> {
    /// The friction force F_f (N), opposing v.
    pub force: T,
    /// dF/dv (N s/m): about (F_k + F_pr)/v_eps ~ 3e6 at rest, the stiffness.
    pub d_v: T,
    /// dF/dP1 (N/Pa), from the seal term.
    pub d_p1: T,
    /// dF/dP2 (N/Pa), from the seal term.
    pub d_p2: T,
}

/// How (|v|/v_s)^delta is formed: exactly by products and square roots for
/// the common exponents, by `powf` otherwise (R5a allows any delta >= 1).
#[derive(Debug, Clone, Copy, PartialEq)]
enum StribeckPower {
    /// delta = 1 (the paper's): the ratio itself.
    One,
    /// delta = 1.5: r sqrt(r).
    ThreeHalves,
    /// delta = 2: r r.
    Two,
    /// Any other delta.
    Other(f64),
}

impl StribeckPower {
    fn of(delta: f64) -> Self {
        if delta == 1.0 {
            StribeckPower::One
        } else if delta == 1.5 {
            StribeckPower::ThreeHalves
        } else if delta == 2.0 {
            StribeckPower::Two
        } else {
            StribeckPower::Other(delta)
        }
    }

    /// r^delta (r >= 0).
    #[cfg(test)]
    fn apply(self, r: f64) -> f64 {
        PowerOf::<f64>::of(self).apply(r)
    }
}

/// [`StribeckPower`] as masks per lane, so that lanes of different
/// exponents each take their own form.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PowerOf<T: Real> {
    one: T::Mask,
    three_halves: T::Mask,
    two: T::Mask,
    /// delta (-), for `powf` in the other lanes.
    delta: T,
}

impl PowerOf<f64> {
    fn of(p: StribeckPower) -> Self {
        PowerOf {
            one: p == StribeckPower::One,
            three_halves: p == StribeckPower::ThreeHalves,
            two: p == StribeckPower::Two,
            delta: match p {
                StribeckPower::One => 1.0,
                StribeckPower::ThreeHalves => 1.5,
                StribeckPower::Two => 2.0,
                StribeckPower::Other(d) => d,
            },
        }
    }
}

impl<T: Real> PowerOf<T> {
    /// r^delta (r >= 0).
    #[inline(always)]
    fn apply(self, r: T) -> T {
        let other = self.one.or(self.three_halves).or(self.two).not();
        branch!(
            T,
            self.one,
            r,
            branch!(
                T,
                self.three_halves,
                r * r.sqrt(),
                rare!(T, other, r.powf(self.delta), r * r),
            ),
        )
    }
}

/// The friction law of one piston with what it needs precomputed once per
/// run: the reciprocal velocities (so that no division is left in the
/// force) and how the Stribeck power is formed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionLaw<T: Real = f64> {
    viscous: T,
    coulomb: T,
    stribeck: T,
    exponent: T,
    power: PowerOf<T>,
    seal: T,
    seal_opposes_motion: T::Mask,
    /// 1 / v_s (s/m).
    inv_stribeck_velocity: T,
    /// 1 / v_eps (s/m).
    inv_sign_velocity: T,
}

/// R5b: s = tanh(z) with ds/dz = 1 - s^2, from one `exp`.
///
/// tanh(z) = sign(z) (1 - e) / (1 + e) with e = exp(-2|z|) in (0, 1]: the
/// same function as `f64::tanh`, without its `expm1`. Its error is a few
/// ulps of 1 in absolute terms (relative error ~eps/|z| as z -> 0, where
/// 1 - e cancels); s only multiplies forces of ~1e2 N, so that is ~1e-14 N,
/// below the round-off of the pressure forces themselves, and no reading
/// depends on the relative accuracy of s at tiny |z|. 1 - s^2 = 4 e / (1 + e)^2
/// avoids the cancellation of 1 - s^2 as |z| grows. Beyond |z| = 350,
/// e < 1e-304 is about to leave the normal range: s is +-1 and the slope
/// 0 (a slope below 1e-303 changes no sum it enters), without `exp`
/// going through its underflow path.
///
/// exp is libm's ([`Real::exp`]) on the scalar path and on every lane.
#[cfg(test)]
fn tanh_and_slope(z: f64) -> (f64, f64) {
    let big = z.abs() > 350.0;
    let e = if big { 0.0 } else { (-2.0 * z.abs()).exp() };
    tanh_from(z, big, e)
}

/// s and ds/dz of [`tanh_and_slope`] from e = exp(-2|z|), not used where
/// `big` (|z| > 350).
#[inline(always)]
fn tanh_from<T: Real>(z: T, big: T::Mask, e: T) -> (T, T) {
    let one = z.splat(1.0);
    branch!(T, big, (one.copysign(z), z.splat(0.0)), {
        let q = one / (one + e);
        let s = ((one - e) * q).copysign(z);
        (s, z.splat(4.0) * e * q * q)
    })
}

impl FrictionLaw {
    /// The law of friction parameters `f`; `seal_opposes_motion` selects
    /// the strict seal term (R5c).
    pub fn new(f: &Friction, seal_opposes_motion: bool) -> Self {
        FrictionLaw {
            viscous: f.viscous,
            coulomb: f.coulomb,
            stribeck: f.stribeck,
            exponent: f.stribeck_exponent,
            power: PowerOf::of(StribeckPower::of(f.stribeck_exponent)),
            seal: f.seal_coefficient,
            seal_opposes_motion,
            inv_stribeck_velocity: 1.0 / f.stribeck_velocity,
            inv_sign_velocity: 1.0 / f.sign_velocity,
        }
    }

    /// The laws of `parts`, one per lane.
    #[inline(always)]
    pub(crate) fn lanes<const L: usize>(s: Simd<L>, parts: &[&Self; L]) -> FrictionLaw<Lanes<L>> {
        FrictionLaw {
            viscous: gather(s, parts, |p| p.viscous),
            coulomb: gather(s, parts, |p| p.coulomb),
            stribeck: gather(s, parts, |p| p.stribeck),
            exponent: gather(s, parts, |p| p.exponent),
            power: PowerOf {
                one: gather_mask(s, parts, |p| p.power.one),
                three_halves: gather_mask(s, parts, |p| p.power.three_halves),
                two: gather_mask(s, parts, |p| p.power.two),
                delta: gather(s, parts, |p| p.power.delta),
            },
            seal: gather(s, parts, |p| p.seal),
            seal_opposes_motion: gather_mask(s, parts, |p| p.seal_opposes_motion),
            inv_stribeck_velocity: gather(s, parts, |p| p.inv_stribeck_velocity),
            inv_sign_velocity: gather(s, parts, |p| p.inv_sign_velocity),
        }
    }
}

impl<T: Real> FrictionLaw<T> {
    /// F_f = f_l v + (F_k + F_pr exp(-(|v|/v_s)^delta)) s(v) + seal term,
    /// with its partials.
    ///
    /// R5a: the exponent is taken on |v|. R5b: s(v) = tanh(v / v_eps).
    /// R5c: seal term k_p (P1 - P2) as printed, or k_p |P1 - P2| s(v) when
    /// `seal_opposes_motion`.
    #[inline(always)]
    pub fn force(&self, v: T, p1: T, p2: T) -> FrictionForce<T> {
        let z = v * self.inv_sign_velocity;
        let big = z.abs().gt(z.splat(350.0));
        let ratio = v.abs() * self.inv_stribeck_velocity;
        let pow = self.power.apply(ratio);
        // exp(-2|z|) of tanh_and_slope and the Stribeck decay. f64 skips the
        // first beyond |z| = 350; the lanes take exp(0) there instead (the
        // value is dropped) rather than exp's slow underflow path, and call
        // exp for both in one run, so that what is live is spilled once.
        let (e, decay) = match T::one_side(big) {
            Some(big) => {
                let e = if big {
                    z.splat(0.0)
                } else {
                    (z.splat(-2.0) * z.abs()).exp()
                };
                (e, (-pow).exp())
            }
            None => T::exp_pair(T::select(big, z.splat(0.0), z.splat(-2.0) * z.abs()), -pow),
        };
        let (s, ds_dz) = tanh_from(z, big, e);
        let ds = ds_dz * self.inv_sign_velocity;
        // d/dv of exp(-(|v|/v_s)^delta) = -delta (|v|/v_s)^(delta-1) sign(v)/v_s * decay.
        // At v = 0 the one-sided slopes differ in sign, but s(0) = 0 multiplies
        // the term, so the product's derivative is zero.
        let d_decay = branch!(
            T,
            v.eq(v.splat(0.0)),
            v.splat(0.0),
            -self.exponent * pow / ratio * v.signum() * self.inv_stribeck_velocity * decay,
        );
        let level = self.coulomb + self.stribeck * decay;
        let force = self.viscous * v + level * s;
        let d_v = self.viscous + level * ds + self.stribeck * d_decay * s;
        let dp = p1 - p2;
        let (force, d_v, d_p1, d_p2) = branch!(
            T,
            self.seal_opposes_motion,
            {
                let g = self.seal * dp.signum() * s;
                (
                    force + self.seal * dp.abs() * s,
                    d_v + self.seal * dp.abs() * ds,
                    g,
                    -g,
                )
            },
            (force + self.seal * dp, d_v, self.seal, -self.seal),
        );
        FrictionForce {
            force,
            d_v,
            d_p1,
            d_p2,
        }
    }
}

/// [`FrictionLaw::force`] of parameters `f` (builds the law each call: for
/// one-off evaluations and tests).
pub fn friction(
    v: f64,
    p1: f64,
    p2: f64,
    f: &Friction,
    seal_opposes_motion: bool,
) -> FrictionForce {
    FrictionLaw::new(f, seal_opposes_motion).force(v, p1, p2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let f = Friction {
            stribeck_exponent: 2.0,
            ..Friction::default()
        };
        for &seal in &[false, true] {
            for &v in &[-0.3, -2e-4, 3e-5, 0.05, 0.2] {
                let (p1, p2) = (4e5, 2.5e5);
                let a = friction(v, p1, p2, &f, seal);
                let h = 1e-9;
                let fd = (friction(v + h, p1, p2, &f, seal).force
                    - friction(v - h, p1, p2, &f, seal).force)
                    / (2.0 * h);
                assert!(
                    (a.d_v - fd).abs() <= 1e-5 * fd.abs(),
                    "v={v} {} {fd}",
                    a.d_v
                );
                let hp = 1.0;
                let fp = (friction(v, p1 + hp, p2, &f, seal).force
                    - friction(v, p1 - hp, p2, &f, seal).force)
                    / (2.0 * hp);
                assert!((a.d_p1 - fp).abs() <= 1e-9);
            }
        }
    }

    #[test]
    fn sign_function_is_tanh_to_a_few_ulps_of_one() {
        // Against the library's tanh (expm1-based) and 1 - tanh^2, over
        // z from 1e-12 to 40 and both signs, with the exact zero.
        let mut worst = 0.0f64;
        for k in 0..=5200 {
            let mag = 10f64.powf(-12.0 + k as f64 * 0.0025);
            for z in [mag, -mag] {
                let (s, ds) = tanh_and_slope(z);
                let t = z.tanh();
                worst = worst.max((s - t).abs());
                assert!((s - t).abs() <= 4.0 * f64::EPSILON, "z={z}: {s} vs {t}");
                assert_eq!(s.signum(), t.signum());
                let want = 1.0 - t * t;
                // 1 - t^2 itself loses ~eps/want relative as |z| grows.
                assert!(
                    (ds - want).abs() <= 4.0 * f64::EPSILON,
                    "z={z}: {ds} vs {want}"
                );
            }
        }
        assert!(worst <= 4.0 * f64::EPSILON);
        assert_eq!(tanh_and_slope(0.0), (0.0, 1.0));
        assert_eq!(tanh_and_slope(50.0).0, 1.0);
        assert_eq!(tanh_and_slope(-50.0).0, -1.0);
    }

    #[test]
    fn stribeck_powers_match_powf() {
        for delta in [1.0, 1.5, 2.0, 2.7] {
            let p = StribeckPower::of(delta);
            for r in [0.0, 1e-9, 3e-4, 0.37, 1.0, 2.5, 40.0] {
                let want = f64::powf(r, delta);
                let got = p.apply(r);
                assert!(
                    (got - want).abs() <= 2.0 * f64::EPSILON * want,
                    "{delta} {r}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn holds_break_away_force_at_rest() {
        // |F| approaches F_k + F_pr once |v| >> v_eps and v << v_s.
        let f = Friction::default();
        let a = friction(1e-3, 1e5, 1e5, &f, false);
        assert!(
            (a.force - (250.0 * 1e-3 + (100.0 + 200.0 * (-0.01f64).exp()) * (10.0f64).tanh()))
                .abs()
                < 1e-9
        );
    }
}
