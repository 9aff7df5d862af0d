//! Friction of one piston (paper eqs. 15-16 with reading R5).

use crate::params::Friction;

/// A friction force (N) and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionForce {
    /// The friction force F_f (N), opposing v.
    pub force: f64,
    /// dF/dv (N s/m): about (F_k + F_pr)/v_eps ~ 3e6 at rest, the stiffness.
    pub d_v: f64,
    /// dF/dP1 (N/Pa), from the seal term.
    pub d_p1: f64,
    /// dF/dP2 (N/Pa), from the seal term.
    pub d_p2: f64,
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
    #[inline(always)]
    fn apply(self, r: f64) -> f64 {
        match self {
            StribeckPower::One => r,
            StribeckPower::ThreeHalves => r * r.sqrt(),
            StribeckPower::Two => r * r,
            StribeckPower::Other(delta) => r.powf(delta),
        }
    }
}

/// The friction law of one piston with what it needs precomputed once per
/// run: the reciprocal velocities (so that no division is left in the
/// force) and how the Stribeck power is formed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionLaw {
    viscous: f64,
    coulomb: f64,
    stribeck: f64,
    exponent: f64,
    power: StribeckPower,
    seal: f64,
    seal_opposes_motion: bool,
    /// 1 / v_s (s/m).
    inv_stribeck_velocity: f64,
    /// 1 / v_eps (s/m).
    inv_sign_velocity: f64,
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
#[inline(always)]
fn tanh_and_slope(z: f64) -> (f64, f64) {
    if z.abs() > 350.0 {
        return (1.0f64.copysign(z), 0.0);
    }
    let e = (-2.0 * z.abs()).exp();
    let q = 1.0 / (1.0 + e);
    let s = ((1.0 - e) * q).copysign(z);
    (s, 4.0 * e * q * q)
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
            power: StribeckPower::of(f.stribeck_exponent),
            seal: f.seal_coefficient,
            seal_opposes_motion,
            inv_stribeck_velocity: 1.0 / f.stribeck_velocity,
            inv_sign_velocity: 1.0 / f.sign_velocity,
        }
    }

    /// F_f = f_l v + (F_k + F_pr exp(-(|v|/v_s)^delta)) s(v) + seal term,
    /// with its partials.
    ///
    /// R5a: the exponent is taken on |v|. R5b: s(v) = tanh(v / v_eps).
    /// R5c: seal term k_p (P1 - P2) as printed, or k_p |P1 - P2| s(v) when
    /// `seal_opposes_motion`.
    #[inline(always)]
    pub fn force(&self, v: f64, p1: f64, p2: f64) -> FrictionForce {
        let (s, ds_dz) = tanh_and_slope(v * self.inv_sign_velocity);
        let ds = ds_dz * self.inv_sign_velocity;
        let ratio = v.abs() * self.inv_stribeck_velocity;
        let pow = self.power.apply(ratio);
        let decay = (-pow).exp();
        // d/dv of exp(-(|v|/v_s)^delta) = -delta (|v|/v_s)^(delta-1) sign(v)/v_s * decay.
        // At v = 0 the one-sided slopes differ in sign, but s(0) = 0 multiplies
        // the term, so the product's derivative is zero.
        let d_decay = if v == 0.0 {
            0.0
        } else {
            -self.exponent * pow / ratio * v.signum() * self.inv_stribeck_velocity * decay
        };
        let level = self.coulomb + self.stribeck * decay;
        let mut out = FrictionForce {
            force: self.viscous * v + level * s,
            d_v: self.viscous + level * ds + self.stribeck * d_decay * s,
            d_p1: 0.0,
            d_p2: 0.0,
        };
        let dp = p1 - p2;
        if self.seal_opposes_motion {
            out.force += self.seal * dp.abs() * s;
            out.d_v += self.seal * dp.abs() * ds;
            let g = self.seal * dp.signum() * s;
            out.d_p1 = g;
            out.d_p2 = -g;
        } else {
            out.force += self.seal * dp;
            out.d_p1 = self.seal;
            out.d_p2 = -self.seal;
        }
        out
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
