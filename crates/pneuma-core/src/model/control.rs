//! Setpoint splitting and the proportional position loops (paper sec. IV).

use crate::ode::{branch, Real};

/// References (r_a, r_b) for the two axes: r_a = sigma r, r_b = (1 - sigma) r.
#[inline(always)]
pub fn split_reference(r: f64, sigma: f64) -> (f64, f64) {
    (sigma * r, (1.0 - sigma) * r)
}

/// Coil voltage u = K (r - x) clamped to +-u_max (V), and du/dx (V/m).
#[inline(always)]
pub fn proportional_voltage<T: Real>(gain: T, reference: T, x: T, u_max: T) -> (T, T) {
    let u = gain * (reference - x);
    let zero = x.splat(0.0);
    branch!(
        T,
        u.gt(u_max),
        (u_max, zero),
        branch!(T, u.lt(-u_max), (-u_max, zero), (u, -gain)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_adds_up_and_clamp_holds() {
        let (a, b) = split_reference(0.1, 0.9);
        assert!((a + b - 0.1).abs() < 1e-16);
        let (u, du) = proportional_voltage(10.0, 0.09, 0.0, 10.0);
        assert!((u - 0.9).abs() < 1e-15 && du == -10.0);
        assert_eq!(proportional_voltage(1e3, 0.09, 0.0, 10.0), (10.0, 0.0));
    }
}
