//! The rates on SIMD lanes against the scalar rates: the same bits in
//! every lane, on every instruction set, at random states that reach every
//! branch of the model.

use super::axis::{AxisModel, AxisState};
use super::axis_system::{AxisSystem, AXIS_LAG, AXIS_STATIC};
use super::tests::SplitMix;
use crate::ode::{Isa, LaneCache, Lanes, OdeSystem, Simd};
use crate::params::{Cylinder, EndStops, Gas};
use nalgebra::SVector;

/// Four axes that differ in every option the rates branch on: Stribeck
/// exponents 1, 1.5, 2 and 2.7 (powf), a dead band, a saturating gain, a
/// Stribeck velocity small enough for exp to underflow, the strict seal
/// term, push-only stops and the atmospheric force on or off per lane.
fn axes(lag: bool) -> [AxisModel; 4] {
    let gas = Gas::default();
    std::array::from_fn(|l| {
        let mut c = Cylinder::default();
        c.friction.stribeck_exponent = [1.0, 1.5, 2.0, 2.7][l];
        c.valve.dead_band = [0.0, 0.5, 0.0, 2.0][l];
        c.gain = [10.0, 1e3, 200.0, 10.0][l];
        c.friction.stribeck_velocity = [0.1, 1e-4, 0.03, 0.1][l];
        c.valve.time_constant = if lag {
            [5e-3, 2e-3, 1e-2, 4e-3][l]
        } else {
            0.0
        };
        let stops = EndStops {
            push_only: l % 2 == 0,
            ..EndStops::default()
        };
        AxisModel::new(&c, 0.05 + 0.03 * l as f64, &gas, &stops, l < 2, l % 3 == 0)
    })
}

/// A state that reaches the branches: inside and beyond both end stops,
/// v exactly 0, in the tanh region, beyond |z| = 350; chamber pressures
/// above and below the supply, near atmospheric (laminar), low (choked);
/// spool openings of both signs and exactly closed.
fn state(rng: &mut SplitMix, m: &AxisModel) -> AxisState {
    let (l, p_atm, ps) = (m.cyl().stroke, m.p_atm(), m.cyl().supply_pressure);
    let mut p = || match rng.pick(&[0, 1, 2, 3]) {
        0 => rng.range(0.3e5, 9e5),
        1 => p_atm * (1.0 + rng.range(-5e-4, 5e-4)),
        2 => ps * (1.0 + rng.range(-5e-4, 5e-4)),
        _ => rng.range(0.3e5, 1.2e5),
    };
    let (p1, p2) = (p(), p());
    let open = rng.range(-1.0, 1.0);
    AxisState {
        x: match rng.pick(&[0, 1, 2, 3]) {
            0 => rng.range(-0.004, 0.0),
            1 => rng.range(l, l + 0.004),
            2 => m.reference() + rng.range(-1e-3, 1e-3),
            _ => rng.range(0.0, l),
        },
        v: match rng.pick(&[0, 1, 2]) {
            0 => 0.0,
            1 => rng.range(-5e-4, 5e-4),
            _ => rng.range(-0.6, 0.6),
        },
        p1,
        p2,
        xr: rng.pick(&[0.0, -1.0, 1.0, open]),
    }
}

/// The rates' values and partials as bits, in a fixed order.
fn bits(r: &super::AxisRates) -> Vec<u64> {
    let mut v = vec![r.force, r.dp1, r.dp2, r.air, r.dxr, r.voltage];
    for row in [r.j_force, r.j_dp1, r.j_dp2, r.j_air, r.j_dxr] {
        v.extend(row);
    }
    v.into_iter().map(f64::to_bits).collect()
}

/// Lane l of `L` lanes holds axis `l % 4` of `axes`, shifted by `shift`.
fn lane_axes<const L: usize>(axes: &[AxisModel; 4], shift: usize) -> [&AxisModel; L] {
    std::array::from_fn(|l| &axes[(l + shift) % 4])
}

/// The rates of each lane against [`AxisModel::rates`] of its axis, bit for
/// bit; returns how often each branch was reached in some lane.
fn check_rates<const L: usize>(simd: Simd<L>, lag: bool, seen: &mut [usize; 8]) {
    let axes = axes(lag);
    let mut rng = SplitMix(if lag { 7 } else { 3 });
    for round in 0..1000 {
        let on = lane_axes::<L>(&axes, round % 4);
        let lanes = AxisModel::lane_constants(simd, &on);
        let s: [AxisState; L] = std::array::from_fn(|l| state(&mut rng, on[l]));
        let lane = |f: fn(&AxisState) -> f64| Lanes::new(simd, std::array::from_fn(|l| f(&s[l])));
        let ls = AxisState {
            x: lane(|s| s.x),
            v: lane(|s| s.v),
            p1: lane(|s| s.p1),
            p2: lane(|s| s.p2),
            xr: lane(|s| s.xr),
        };
        let r = lanes.eval(&ls);
        for (l, (m, s)) in on.iter().zip(&s).enumerate() {
            let want = m.rates(s);
            let pick = |v: Lanes<L>| v.get()[l];
            let got = super::AxisRates {
                force: pick(r.force),
                dp1: pick(r.dp1),
                dp2: pick(r.dp2),
                air: pick(r.air),
                dxr: pick(r.dxr),
                voltage: pick(r.voltage),
                j_force: r.j_force.map(pick),
                j_dp1: r.j_dp1.map(pick),
                j_dp2: r.j_dp2.map(pick),
                j_air: r.j_air.map(pick),
                j_dxr: r.j_dxr.map(pick),
            };
            assert_eq!(bits(&got), bits(&want), "L={L} lag {lag}, lane {l}, {s:?}");
            let xr = if lag { s.xr } else { m.commanded_spool(s.x).0 };
            let z = s.v / m.cyl().friction.sign_velocity;
            let flags = [
                xr > 0.0,
                xr < 0.0,
                xr == 0.0,
                s.x < 0.0,
                s.x > m.cyl().stroke,
                s.v == 0.0,
                z.abs() > 350.0,
                s.p1 > m.cyl().supply_pressure,
            ];
            for (n, f) in seen.iter_mut().zip(flags) {
                *n += f as usize;
            }
        }
    }
}

/// The systems' lane entry points against `rhs` and `rhs_and_jacobian`,
/// through one cache while the axes on the lanes change every few rounds,
/// and with an idle lane (another lane's system at a state of garbage,
/// NaN included) whose result is ignored.
fn check_system<const M: usize, const L: usize>(simd: Simd<L>, lag: bool) {
    let axes = axes(lag);
    let systems: [AxisSystem<M>; 4] =
        std::array::from_fn(|k| AxisSystem::new(axes[k].clone(), 1.0 + k as f64));
    let mut cache = LaneCache::default();
    let mut rng = SplitMix(11);
    for round in 0..400 {
        let idle = round % L;
        let shift = round / 7;
        let on: [&AxisSystem<M>; L] = std::array::from_fn(|l| {
            let k = if l == idle { shift + 1 } else { l + shift };
            &systems[k % 4]
        });
        let ys: [SVector<f64, M>; L] = std::array::from_fn(|l| {
            let s = state(&mut rng, &axes[(l + shift) % 4]);
            let mut y = SVector::<f64, M>::zeros();
            y[0] = s.x;
            y[1] = s.v;
            y[2] = s.p1;
            y[3] = s.p2;
            if M == AXIS_LAG {
                y[4] = s.xr;
            }
            y[M - 1] = rng.range(0.0, 1e-3);
            if l == idle {
                y[round % M] = [f64::NAN, 0.0, -1e300][round % 3];
            }
            y
        });
        let y: [[f64; L]; M] = std::array::from_fn(|c| std::array::from_fn(|l| ys[l][c]));
        let t = [0.0; L];
        let f = AxisSystem::rhs_lanes(simd, &on, &mut cache, &t, &y);
        let (f2, j) = AxisSystem::rhs_and_jacobian_lanes(simd, &on, &mut cache, &t, &y);
        for l in (0..L).filter(|&l| l != idle) {
            let want_f = on[l].rhs(0.0, &ys[l]);
            let (want_f2, want_j) = on[l].rhs_and_jacobian(0.0, &ys[l]);
            for r in 0..M {
                assert_eq!(
                    f[r][l].to_bits(),
                    want_f[r].to_bits(),
                    "L={L} rhs {r} lane {l}"
                );
                assert_eq!(
                    f2[r][l].to_bits(),
                    want_f2[r].to_bits(),
                    "L={L} rhs {r} lane {l}"
                );
                for c in 0..M {
                    let (g, w) = (j[r][c][l], want_j[(r, c)]);
                    assert_eq!(g.to_bits(), w.to_bits(), "L={L} J {r},{c} lane {l}");
                }
            }
        }
    }
}

/// Every check on `L` lanes of `simd`; the branches reached.
#[inline(always)]
fn check_all<const L: usize>(simd: Simd<L>) -> [usize; 8] {
    let mut seen = [0; 8];
    check_rates(simd, false, &mut seen);
    check_rates(simd, true, &mut seen);
    check_system::<AXIS_STATIC, L>(simd, false);
    check_system::<AXIS_LAG, L>(simd, true);
    seen
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn check8() -> [usize; 8] {
    // SAFETY: the caller checked AVX-512F.
    check_all(unsafe { Simd::<8>::new() })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn check4() -> [usize; 8] {
    // SAFETY: the caller checked AVX2.
    check_all(unsafe { Simd::<4>::new() })
}

#[test]
fn lane_rates_are_the_scalar_rates_on_every_isa() {
    // SAFETY: SSE2 (2 lanes) and the loop widths (3) need nothing.
    let mut runs = vec![
        check_all(unsafe { Simd::<2>::new() }),
        check_all(unsafe { Simd::<3>::new() }),
    ];
    #[cfg(target_arch = "x86_64")]
    {
        if Isa::Avx512.available() {
            // SAFETY: checked just above.
            runs.push(unsafe { check8() });
        }
        if Isa::Avx2.available() {
            // SAFETY: checked just above.
            runs.push(unsafe { check4() });
        }
    }
    for seen in runs {
        assert!(seen.iter().all(|&n| n > 50), "branches reached: {seen:?}");
    }
}
