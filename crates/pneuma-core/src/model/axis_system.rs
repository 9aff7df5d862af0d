//! One axis of an uncoupled model as an ODE of its own.
//!
//! Without `coupled` (paper eqs. 5-6) nothing of axis B's state enters
//! axis A's rates and vice versa: B's piston and barrel masses enter A's
//! moving mass M_L + m_a + M_b + m_b, but as constants. The 10- or 12-state
//! model is then two independent systems, and each can be integrated with
//! its own step size and error norm. This is that system for one axis, the
//! same equations as [`PneumaticModel`](super::PneumaticModel) restricted to
//! the axis's components.
//!
//! State: `[x, v, P1, P2, air]` (M = 5), or `[x, v, P1, P2, xr, air]` with
//! the spool opening of the spool lag (M = 6): the air mass, a quadrature,
//! comes last, so the Jacobian's one dense block is the leading one.

use super::axis::{AxisModel, AxisRates, AxisState, Derived};
use crate::ode::{gather, LaneCache, Lanes, OdeSystem, Simd, Structure};
use nalgebra::{SMatrix, SVector};

/// Index of each state of one axis.
pub mod axis_idx {
    /// Piston position (m).
    pub const X: usize = 0;
    /// Piston velocity (m/s).
    pub const V: usize = 1;
    /// Cap-side pressure (Pa absolute).
    pub const P1: usize = 2;
    /// Rod-side pressure (Pa absolute).
    pub const P2: usize = 3;
    /// Spool opening (spool lag only).
    pub const XR: usize = 4;

    /// Air mass drawn (kg): the last of the `m` states.
    pub const fn air(m: usize) -> usize {
        m - 1
    }
}

/// States of one axis without spool lag.
pub const AXIS_STATIC: usize = 5;
/// States of one axis with spool lag.
pub const AXIS_LAG: usize = 6;

/// Column of each local axis variable [x, v, p1, p2, xr] in the axis state.
const LOCAL: [usize; 5] = [
    axis_idx::X,
    axis_idx::V,
    axis_idx::P1,
    axis_idx::P2,
    axis_idx::XR,
];

/// One uncoupled axis: its [`AxisModel`] and the constant mass its force
/// accelerates (kg). `M` is 6 exactly when the axis has spool lag. The
/// fields are private, as the reciprocal of the mass is derived from them.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSystem<const M: usize> {
    /// The axis's cylinder, valve, loop and friction.
    axis: AxisModel,
    /// Moving mass (kg): M_L + m_a + M_b + m_b for A, M_L + m_b for B.
    mass: f64,
    /// 1 / mass (1/kg).
    inv_mass: f64,
}

impl<const M: usize> AxisSystem<M> {
    /// The axis system; `M` must be 6 if and only if `axis.lag`.
    pub fn new(axis: AxisModel, mass: f64) -> Self {
        assert_eq!(
            M,
            if axis.lag() { AXIS_LAG } else { AXIS_STATIC },
            "an axis has 5 states, 6 with spool lag"
        );
        AxisSystem {
            axis,
            mass,
            inv_mass: 1.0 / mass,
        }
    }

    /// At rest at x = 0, both chambers at atmospheric pressure, no air
    /// drawn, spool closed.
    pub fn initial_state(&self) -> SVector<f64, M> {
        let mut y = SVector::zeros();
        y[axis_idx::P1] = self.axis.p_atm();
        y[axis_idx::P2] = self.axis.p_atm();
        y
    }

    #[inline]
    fn state(y: &SVector<f64, M>) -> AxisState {
        AxisState {
            x: y[axis_idx::X],
            v: y[axis_idx::V],
            p1: y[axis_idx::P1],
            p2: y[axis_idx::P2],
            xr: if M == AXIS_LAG { y[axis_idx::XR] } else { 0.0 },
        }
    }

    /// The rates of the axis at `y` (for reports: force, voltage).
    pub fn axis_rates(&self, y: &SVector<f64, M>) -> AxisRates {
        self.axis.rates(&Self::state(y))
    }

    #[inline]
    fn rhs_from(&self, y: &SVector<f64, M>, r: &AxisRates) -> SVector<f64, M> {
        let mut d = SVector::zeros();
        d[axis_idx::X] = y[axis_idx::V];
        d[axis_idx::V] = r.force * self.inv_mass;
        d[axis_idx::P1] = r.dp1;
        d[axis_idx::P2] = r.dp2;
        d[axis_idx::air(M)] = r.air;
        if M == AXIS_LAG {
            d[axis_idx::XR] = r.dxr;
        }
        d
    }

    #[inline]
    fn jacobian_from(&self, r: &AxisRates) -> SMatrix<f64, M, M> {
        let mut j = SMatrix::<f64, M, M>::zeros();
        let n_local = if M == AXIS_LAG { 5 } else { 4 };
        let inv_mass = self.inv_mass;
        j[(axis_idx::X, axis_idx::V)] = 1.0;
        for (k, &col) in LOCAL.iter().enumerate().take(n_local) {
            j[(axis_idx::V, col)] = inv_mass * r.j_force[k];
            j[(axis_idx::P1, col)] = r.j_dp1[k];
            j[(axis_idx::P2, col)] = r.j_dp2[k];
            j[(axis_idx::air(M), col)] = r.j_air[k];
            if M == AXIS_LAG {
                j[(axis_idx::XR, col)] = r.j_dxr[k];
            }
        }
        j
    }
}

/// The rates of `systems` at the lanes' states `y` (`[component][lane]`),
/// one axis per lane, each lane the bits of [`AxisModel::rates`], with the
/// lanes' 1 / mass; the constants gathered across the lanes come from
/// `cache` while the same axes occupy the lanes.
#[inline(always)]
fn lane_rates<const M: usize, const L: usize>(
    simd: Simd<L>,
    systems: &[&AxisSystem<M>; L],
    cache: &mut LaneCache,
    y: &[[f64; L]; M],
) -> (AxisRates<Lanes<L>>, Lanes<L>) {
    let (d, inv_mass): &(Derived<Lanes<L>>, Lanes<L>) = cache.get(systems, || {
        (
            AxisModel::lane_constants(simd, &systems.map(|s| &s.axis)),
            gather(simd, systems, |s| s.inv_mass),
        )
    });
    let lane = |c: usize| Lanes::new(simd, y[c]);
    let s = AxisState {
        x: lane(axis_idx::X),
        v: lane(axis_idx::V),
        p1: lane(axis_idx::P1),
        p2: lane(axis_idx::P2),
        xr: if M == AXIS_LAG {
            lane(axis_idx::XR)
        } else {
            Lanes::new(simd, [0.0; L])
        },
    };
    (d.eval(&s), *inv_mass)
}

/// [`AxisSystem::rhs_from`] across the lanes.
#[inline(always)]
fn lane_rhs<const M: usize, const L: usize>(
    y: &[[f64; L]; M],
    r: &AxisRates<Lanes<L>>,
    inv_mass: Lanes<L>,
) -> [[f64; L]; M] {
    let mut d = [[0.0; L]; M];
    d[axis_idx::X] = y[axis_idx::V];
    d[axis_idx::V] = (r.force * inv_mass).get();
    d[axis_idx::P1] = r.dp1.get();
    d[axis_idx::P2] = r.dp2.get();
    d[axis_idx::air(M)] = r.air.get();
    if M == AXIS_LAG {
        d[axis_idx::XR] = r.dxr.get();
    }
    d
}

impl<const M: usize> OdeSystem<M> for AxisSystem<M> {
    const LANE_RATES: bool = true;

    /// The lanes' rates in SIMD ([`AxisModel::lane_constants`]).
    #[inline(always)]
    fn rhs_lanes<const L: usize>(
        simd: Simd<L>,
        systems: &[&Self; L],
        cache: &mut LaneCache,
        _t: &[f64; L],
        y: &[[f64; L]; M],
    ) -> [[f64; L]; M] {
        let (r, inv_mass) = lane_rates(simd, systems, cache, y);
        lane_rhs(y, &r, inv_mass)
    }

    /// The lanes' rates and partials in SIMD, placed as
    /// [`AxisSystem::jacobian_from`] places them.
    #[inline(always)]
    fn rhs_and_jacobian_lanes<const L: usize>(
        simd: Simd<L>,
        systems: &[&Self; L],
        cache: &mut LaneCache,
        _t: &[f64; L],
        y: &[[f64; L]; M],
    ) -> ([[f64; L]; M], [[[f64; L]; M]; M]) {
        let (r, inv_mass) = lane_rates(simd, systems, cache, y);
        let mut j = [[[0.0; L]; M]; M];
        let n_local = if M == AXIS_LAG { 5 } else { 4 };
        j[axis_idx::X][axis_idx::V] = [1.0; L];
        for (k, &col) in LOCAL.iter().enumerate().take(n_local) {
            j[axis_idx::V][col] = (inv_mass * r.j_force[k]).get();
            j[axis_idx::P1][col] = r.j_dp1[k].get();
            j[axis_idx::P2][col] = r.j_dp2[k].get();
            j[axis_idx::air(M)][col] = r.j_air[k].get();
            if M == AXIS_LAG {
                j[axis_idx::XR][col] = r.j_dxr[k].get();
            }
        }
        (lane_rhs(y, &r, inv_mass), j)
    }

    /// Always inlined into the stages: called, it handed f back through
    /// memory, stored a component at a time and loaded two at a time, and
    /// a wide load of narrow stores waits for them to retire (about a
    /// tenth of a step).
    #[inline(always)]
    fn rhs(&self, _t: f64, y: &SVector<f64, M>) -> SVector<f64, M> {
        self.rhs_from(y, &self.axis.values(&Self::state(y)))
    }

    fn jacobian(&self, _t: f64, y: &SVector<f64, M>) -> SMatrix<f64, M, M> {
        self.jacobian_from(&self.axis_rates(y))
    }

    /// Always inlined too (once per step): the Jacobian came back through
    /// memory the same way.
    #[inline(always)]
    fn rhs_and_jacobian(
        &self,
        _t: f64,
        y: &SVector<f64, M>,
    ) -> (SVector<f64, M>, SMatrix<f64, M, M>) {
        let r = self.axis_rates(y);
        (self.rhs_from(y, &r), self.jacobian_from(&r))
    }

    /// Volumes and pressures must stay positive.
    fn in_domain(&self, y: &SVector<f64, M>) -> bool {
        let c = self.axis.cyl();
        let x = y[axis_idx::X];
        x > -c.dead_length
            && x < c.stroke + c.dead_length
            && y[axis_idx::P1] > 0.0
            && y[axis_idx::P2] > 0.0
    }

    /// One dense block of the mechanical, pneumatic (and spool) states and
    /// the air mass as a quadrature, whatever the state: no rate depends on
    /// the air drawn.
    fn fixed_structure(&self) -> Option<Structure<M>> {
        let mut cols = [u64::MAX; M];
        cols[axis_idx::air(M)] = 0;
        Some(Structure::from_columns(&cols))
    }
}

/// Per-component absolute tolerances of one axis, as
/// [`absolute_tolerances`](super::absolute_tolerances) gives them for the
/// same components of the whole model.
pub fn axis_absolute_tolerances<const M: usize>(atol_position: f64) -> SVector<f64, M> {
    let mut a = SVector::<f64, M>::repeat(atol_position);
    a[axis_idx::P1] = atol_position * 1e5;
    a[axis_idx::P2] = atol_position * 1e5;
    a[axis_idx::air(M)] = atol_position * 1e-3;
    a
}
