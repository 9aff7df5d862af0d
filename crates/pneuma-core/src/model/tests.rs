//! The analytic Jacobian against central finite differences at random
//! states, for every option combination and both state sizes.

use super::*;
use crate::params::{Params, Profile};

/// A small deterministic generator (SplitMix64) so the tests need no
/// crate (also the lane tests').
pub(super) struct SplitMix(pub(super) u64);
impl SplitMix {
    pub(super) fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(super) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    pub(super) fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[((self.uniform() * xs.len() as f64) as usize).min(xs.len() - 1)]
    }
}

fn random_state<const N: usize>(rng: &mut SplitMix, p: &Params) -> SVector<f64, N> {
    let mut y = SVector::<f64, N>::zeros();
    for (c, base) in [(&p.cylinder_a, 0), (&p.cylinder_b, 4)] {
        // Include the end-stop regions slightly outside [0, l].
        y[base] = rng.range(-0.005, c.stroke + 0.005);
        // Velocities both near zero (tanh region) and large.
        y[base + 1] = if rng.uniform() < 0.5 {
            rng.range(-5e-4, 5e-4)
        } else {
            rng.range(-0.5, 0.5)
        };
        y[base + 2] = rng.range(0.5e5, 8e5);
        y[base + 3] = rng.range(0.5e5, 8e5);
    }
    if N == N_LAG {
        y[idx::XR_A] = rng.range(-1.0, 1.0);
        y[idx::XR_B] = rng.range(-1.0, 1.0);
    }
    y
}

fn check_jacobian<const N: usize>(p: &Params, seed: u64) {
    let m = PneumaticModel::<N>::new(p).expect("N matches the spool lag");
    let mut rng = SplitMix(seed);
    let mut checked = 0;
    for _ in 0..200 {
        let y = random_state::<N>(&mut rng, p);
        let j = m.jacobian(0.0, &y);
        for col in 0..N {
            // Step relative to the variable's scale.
            let h = 1e-7
                * y[col].abs().max(if col % 4 == 2 || col % 4 == 3 {
                    1e3
                } else {
                    1e-3
                });
            let (mut yp, mut ym) = (y, y);
            yp[col] += h;
            ym[col] -= h;
            let (fp, f0, fm) = (m.rhs(0.0, &yp), m.rhs(0.0, &y), m.rhs(0.0, &ym));
            let fd = (fp - fm) / (2.0 * h);
            for row in 0..N {
                let a = j[(row, col)];
                let scale = a.abs().max(fd[row].abs());
                // Kinks (end-stop contact, voltage clamp, spool sign, flow
                // reversal) make FD meaningless when straddled: skip those.
                let roundoff = 1e2 * f64::EPSILON * f0[row].abs().max(fp[row].abs()) / h;
                let straddles = (fp[row] - 2.0 * f0[row] + fm[row]).abs()
                    > 1e-3 * (fd[row] * h).abs() + roundoff * h;
                if straddles {
                    continue;
                }
                // Count only entries that are not structural zeros, so
                // the guard below cannot be met by zeros alone.
                if scale > 0.0 {
                    checked += 1;
                }
                // Central differences at h ~ 1e-7 relative: truncation stays
                // below 1e-5 relative; round-off is bounded by `roundoff`.
                assert!(
                    (a - fd[row]).abs() <= 1e-5 * scale + roundoff,
                    "d f[{row}] / d y[{col}]: analytic {a:e}, finite difference {:e}, y = {y:?}",
                    fd[row]
                );
            }
        }
    }
    // Measured: 4,783 non-zero entries on the paper profile (200 states):
    // at least two per column and state on average.
    assert!(checked > 200 * N * 2, "too few entries checked: {checked}");
}

#[test]
fn jacobian_matches_finite_differences_paper() {
    check_jacobian::<N_STATIC>(&Params::default(), 1);
}

#[test]
fn jacobian_matches_finite_differences_physical() {
    let p = Params {
        profile: Profile::Physical,
        ..Params::default()
    };
    check_jacobian::<N_STATIC>(&p, 2);
}

#[test]
fn jacobian_matches_finite_differences_with_spool_lag_and_dead_band() {
    let mut p = Params {
        profile: Profile::Physical,
        ..Params::default()
    };
    p.cylinder_a.valve.time_constant = 5e-3;
    p.cylinder_b.valve.time_constant = 2e-3;
    p.cylinder_a.valve.dead_band = 0.5;
    p.cylinder_a.friction.stribeck_exponent = 2.0;
    p.end_stops.push_only = true;
    check_jacobian::<N_LAG>(&p, 3);
}

#[test]
fn rest_state_is_an_equilibrium_without_command() {
    // Only with the rod annulus at atmosphere: in the paper profile the
    // net (A1 - A2) P_atm pushes out and friction has to hold it.
    let mut p = Params::default();
    p.setpoint.target = 0.0;
    p.options.rod_atmosphere = Some(true);
    let m = PneumaticModel::<N_STATIC>::new(&p).unwrap();
    let d = m.rhs(0.0, &m.initial_state());
    assert!(d.norm() < 1e-9, "{d:?}");
}

#[test]
fn ten_state_model_refuses_a_spool_lag() {
    // A configured lag on either valve would be dropped silently by a
    // model without spool states: it is an error naming the key instead.
    for (axis, lagged) in [("cylinder_a", true), ("cylinder_b", false)] {
        let mut p = Params::default();
        if lagged {
            p.cylinder_a.valve.time_constant = 5e-3;
        } else {
            p.cylinder_b.valve.time_constant = 2e-3;
        }
        let e = PneumaticModel::<N_STATIC>::new(&p).unwrap_err();
        assert_eq!(
            e.key(),
            Some(format!("{axis}.valve.time_constant").as_str()),
            "{e}"
        );
        assert!(e.to_string().contains("12-state"), "{e}");
        // The 12-state model takes it.
        assert!(PneumaticModel::<N_LAG>::new(&p).unwrap().a.lag() == lagged);
    }
}

#[test]
fn push_only_end_stop_never_pulls() {
    let mut p = Params::default();
    // Below the lower stop, leaving it fast: R7 as written pulls back.
    let mut y = PneumaticModel::<N_STATIC>::new(&p).unwrap().initial_state();
    y[idx::X_A] = -1e-5;
    y[idx::V_A] = 1.0;
    let (as_written, _) = PneumaticModel::<N_STATIC>::new(&p).unwrap().axis_rates(&y);
    p.end_stops.push_only = true;
    let (push_only, _) = PneumaticModel::<N_STATIC>::new(&p).unwrap().axis_rates(&y);
    // k_e pen - c_e v = 1e7 * 1e-5 - 2e3 * 1 = -1900 N: a pull, then cut.
    assert!(
        (as_written.force - push_only.force + 1900.0).abs() < 1e-6,
        "{} {}",
        as_written.force,
        push_only.force
    );
}

/// Each uncoupled axis system is the joint model restricted to its
/// components: the same rates and Jacobian entries, bit for bit, and no
/// Jacobian entry of the joint model between the two axes.
fn check_axes_are_the_joint_model<const N: usize>(p: &Params, seed: u64) {
    let joint = PneumaticModel::<N>::new(p).expect("N matches the spool lag");
    let [(a, ma), (b, mb)] = uncoupled_axes(p).expect("uncoupled profile");
    let mut rng = SplitMix(seed);
    // Joint index of each axis component [x, v, p1, p2, xr, air], or
    // [x, v, p1, p2, air] without spool lag.
    let layout = |lag: bool, c: [usize; 6]| {
        if lag {
            c
        } else {
            [c[0], c[1], c[2], c[3], c[5], c[4]]
        }
    };
    let cols = [
        layout(
            a.lag(),
            [
                idx::X_A,
                idx::V_A,
                idx::P_A1,
                idx::P_A2,
                idx::XR_A,
                idx::AIR_A,
            ],
        ),
        layout(
            b.lag(),
            [
                idx::X_B,
                idx::V_B,
                idx::P_B1,
                idx::P_B2,
                idx::XR_B,
                idx::AIR_B,
            ],
        ),
    ];
    for _ in 0..200 {
        let y = random_state::<N>(&mut rng, p);
        let (f, j) = joint.rhs_and_jacobian(0.0, &y);
        for (axis, mass, cols, other) in [(&a, ma, cols[0], cols[1]), (&b, mb, cols[1], cols[0])] {
            let m = if axis.lag() { AXIS_LAG } else { AXIS_STATIC };
            let pick = |ys: &mut [f64]| {
                for k in 0..m {
                    ys[k] = y[cols[k]];
                }
            };
            let check = |fa: &[f64], ja: &dyn Fn(usize, usize) -> f64| {
                for r in 0..m {
                    assert_eq!(fa[r], f[cols[r]], "rate {r}");
                    for c in 0..m {
                        assert_eq!(ja(r, c), j[(cols[r], cols[c])], "J[{r}][{c}]");
                    }
                    for &o in &other[..m] {
                        assert_eq!(j[(cols[r], o)], 0.0, "joint J couples the axes");
                    }
                }
            };
            if axis.lag() {
                let s = AxisSystem::<AXIS_LAG>::new(axis.clone(), mass);
                let mut ys = SVector::<f64, AXIS_LAG>::zeros();
                pick(ys.as_mut_slice());
                let (fa, ja) = s.rhs_and_jacobian(0.0, &ys);
                assert_eq!(fa, s.rhs(0.0, &ys));
                check(fa.as_slice(), &|r, c| ja[(r, c)]);
            } else {
                let s = AxisSystem::<AXIS_STATIC>::new(axis.clone(), mass);
                let mut ys = SVector::<f64, AXIS_STATIC>::zeros();
                pick(ys.as_mut_slice());
                let (fa, ja) = s.rhs_and_jacobian(0.0, &ys);
                assert_eq!(fa, s.rhs(0.0, &ys));
                check(fa.as_slice(), &|r, c| ja[(r, c)]);
            }
        }
    }
}

#[test]
fn uncoupled_axes_are_the_joint_model_restricted() {
    let p = Params::default();
    check_axes_are_the_joint_model::<N_STATIC>(&p, 4);
    let mut lag = p.clone();
    lag.cylinder_a.valve.time_constant = 5e-3;
    lag.options.rod_atmosphere = Some(true);
    check_axes_are_the_joint_model::<N_LAG>(&lag, 5);
    lag.cylinder_b.valve.time_constant = 2e-3;
    check_axes_are_the_joint_model::<N_LAG>(&lag, 6);
    let coupled = Params {
        profile: Profile::Physical,
        ..Params::default()
    };
    assert!(uncoupled_axes(&coupled).is_none());
}

#[test]
fn every_state_has_one_distinct_name() {
    let names = crate::model::idx::NAMES;
    assert!(names.iter().all(|n| !n.is_empty()), "{names:?}");
    let mut sorted = names.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len(), "{names:?}");
    assert_eq!(names[crate::model::idx::P_B1], "p_b1");
}
