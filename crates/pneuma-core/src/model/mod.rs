//! The two-cylinder model of MODEL.md as an [`OdeSystem`].
//!
//! State (MODEL.md section 2): `[x_a, v_a, P_a1, P_a2, x_b, v_b, P_b1, P_b2]`,
//! then the air mass drawn from each supply (a quadrature, kg), then, in the
//! 12-state form only, the two spool openings (R3 lag).

mod axis;
mod axis_system;
mod chamber;
mod control;
mod friction;
mod valve;

pub use axis::{AxisModel, AxisRates, AxisState};
pub use axis_system::{axis_absolute_tolerances, axis_idx, AxisSystem, AXIS_LAG, AXIS_STATIC};
pub use chamber::{
    cap_side, rod_side, CapChamber, ChamberGas, PistonMotion, PortFlow, PressureRate, RodChamber,
};
pub use control::{proportional_voltage, split_reference};
pub use friction::{friction, FrictionForce, FrictionLaw};
pub use valve::{
    chamber_flows, flow_function, signed_flow, spool_opening, ChamberFlows, Flow, FlowLaw, ValveLaw,
};

use crate::config::ConfigError;
use crate::ode::OdeSystem;
use crate::params::Params;
use nalgebra::{SMatrix, SVector};

/// Index of each state in the vector.
pub mod idx {
    /// Position of piston A (m).
    pub const X_A: usize = 0;
    /// Velocity of piston A (m/s).
    pub const V_A: usize = 1;
    /// Cap-side pressure of A (Pa absolute).
    pub const P_A1: usize = 2;
    /// Rod-side pressure of A (Pa absolute).
    pub const P_A2: usize = 3;
    /// Position of piston B relative to its barrel (m).
    pub const X_B: usize = 4;
    /// Velocity of piston B relative to its barrel (m/s).
    pub const V_B: usize = 5;
    /// Cap-side pressure of B (Pa absolute).
    pub const P_B1: usize = 6;
    /// Rod-side pressure of B (Pa absolute).
    pub const P_B2: usize = 7;
    /// Air mass drawn from A's supply (kg).
    pub const AIR_A: usize = 8;
    /// Air mass drawn from B's supply (kg).
    pub const AIR_B: usize = 9;
    /// Spool opening of A's valve (-, 12-state form only).
    pub const XR_A: usize = 10;
    /// Spool opening of B's valve (-, 12-state form only).
    pub const XR_B: usize = 11;

    /// The name of each state, at its index above (messages, CSV columns).
    pub const NAMES: [&str; 12] = {
        let mut n = [""; 12];
        n[X_A] = "x_a";
        n[V_A] = "v_a";
        n[P_A1] = "p_a1";
        n[P_A2] = "p_a2";
        n[X_B] = "x_b";
        n[V_B] = "v_b";
        n[P_B1] = "p_b1";
        n[P_B2] = "p_b2";
        n[AIR_A] = "air_a";
        n[AIR_B] = "air_b";
        n[XR_A] = "xr_a";
        n[XR_B] = "xr_b";
        n
    };
}

/// States without spool lag: 8 mechanical/pneumatic + 2 air quadratures.
pub const N_STATIC: usize = 10;
/// States with spool lag: two spool openings more.
pub const N_LAG: usize = 12;

/// The assembled model. `N` is 10 (static spool) or 12 (spool lag).
#[derive(Debug, Clone)]
pub struct PneumaticModel<const N: usize> {
    /// Axis A (coarse, fed from the main supply).
    pub a: AxisModel,
    /// Axis B (fine, carried by A's rod).
    pub b: AxisModel,
    /// 1 / the paper eqs. 5-6 inertia of axis A, M_L + m_a + M_b + m_b (1/kg).
    inv_mass_paper_a: f64,
    /// 1 / (M_L + m_b), paper eq. 6 and coupled (1/kg).
    inv_mass_b: f64,
    /// 1 / (m_a + M_b), coupled (1/kg).
    inv_mass_a_coupled: f64,
    coupled: bool,
}

impl<const N: usize> PneumaticModel<N> {
    /// Builds the model of `p`. A spool lag (`valve.time_constant` > 0) needs
    /// the spool states: with `N` = 10 it is refused with an error naming
    /// the key, never dropped.
    ///
    /// # Panics
    /// If `N` is neither 10 nor 12 (a programming error, not an input).
    pub fn new(p: &Params) -> Result<Self, ConfigError> {
        assert!(
            N == N_STATIC || N == N_LAG,
            "PneumaticModel has 10 or 12 states"
        );
        if N == N_STATIC {
            for (key, cyl) in [("cylinder_a", &p.cylinder_a), ("cylinder_b", &p.cylinder_b)] {
                let tau = cyl.valve.time_constant;
                if tau > 0.0 {
                    return Err(ConfigError::invalid(
                        format!("{key}.valve.time_constant"),
                        format!("{tau:?}"),
                        "a spool lag needs the 12-state model (PneumaticModel::<12>); \
                         the 10-state one has no spool states",
                    ));
                }
            }
        }
        let opts = p.resolved_options();
        let [a, b] = axis_models(p);
        let (ma, mb) = (p.cylinder_a.piston_mass, p.cylinder_b.piston_mass);
        Ok(PneumaticModel {
            a,
            b,
            inv_mass_paper_a: 1.0 / (p.load_mass + ma + p.barrel_mass_b + mb),
            inv_mass_b: 1.0 / (p.load_mass + mb),
            inv_mass_a_coupled: 1.0 / (ma + p.barrel_mass_b),
            coupled: opts.coupled,
        })
    }

    /// Default initial condition: both pistons retracted and at rest, all
    /// chambers at atmospheric pressure, no air drawn, spools closed.
    pub fn initial_state(&self) -> SVector<f64, N> {
        let mut y = SVector::zeros();
        for i in [idx::P_A1, idx::P_A2, idx::P_B1, idx::P_B2] {
            y[i] = self.a.p_atm();
        }
        y
    }

    fn axis_states(y: &SVector<f64, N>) -> (AxisState, AxisState) {
        let xr = |i: usize| if N > i { y[i] } else { 0.0 };
        (
            AxisState {
                x: y[idx::X_A],
                v: y[idx::V_A],
                p1: y[idx::P_A1],
                p2: y[idx::P_A2],
                xr: xr(idx::XR_A),
            },
            AxisState {
                x: y[idx::X_B],
                v: y[idx::V_B],
                p1: y[idx::P_B1],
                p2: y[idx::P_B2],
                xr: xr(idx::XR_B),
            },
        )
    }

    /// The rates of both axes at `y` (for reports: forces, voltages).
    pub fn axis_rates(&self, y: &SVector<f64, N>) -> (AxisRates, AxisRates) {
        let (sa, sb) = Self::axis_states(y);
        (self.a.rates(&sa), self.b.rates(&sb))
    }

    /// Accelerations (a_a, a_b) from the axis forces (MODEL.md section 7).
    #[inline]
    fn accelerations(&self, fa: f64, fb: f64) -> (f64, f64) {
        if self.coupled {
            let aa = (fa - fb) * self.inv_mass_a_coupled;
            (aa, fb * self.inv_mass_b - aa)
        } else {
            (fa * self.inv_mass_paper_a, fb * self.inv_mass_b)
        }
    }
}

/// The two axes' models of `p` (each with spool lag if its valve has one).
fn axis_models(p: &Params) -> [AxisModel; 2] {
    let opts = p.resolved_options();
    let (ra, rb) = split_reference(p.setpoint.target, p.setpoint.split);
    let mk = |cyl, r| {
        AxisModel::new(
            cyl,
            r,
            &p.gas,
            &p.end_stops,
            opts.rod_atmosphere,
            opts.seal_opposes_motion,
        )
    };
    [mk(&p.cylinder_a, ra), mk(&p.cylinder_b, rb)]
}

/// Without `coupled`, the model of `p` as two independent axes with the
/// masses of paper eqs. 5-6: axis A accelerates M_L + m_a + M_b + m_b, axis
/// B accelerates M_L + m_b (kg). None when the profile is coupled.
pub fn uncoupled_axes(p: &Params) -> Option<[(AxisModel, f64); 2]> {
    if p.resolved_options().coupled {
        return None;
    }
    let [a, b] = axis_models(p);
    let (ma, mb) = (p.cylinder_a.piston_mass, p.cylinder_b.piston_mass);
    Some([
        (a, p.load_mass + ma + p.barrel_mass_b + mb),
        (b, p.load_mass + mb),
    ])
}

/// Column of each local axis variable [x, v, p1, p2, xr] in the full state.
const COLS_A: [usize; 5] = [idx::X_A, idx::V_A, idx::P_A1, idx::P_A2, idx::XR_A];
const COLS_B: [usize; 5] = [idx::X_B, idx::V_B, idx::P_B1, idx::P_B2, idx::XR_B];

impl<const N: usize> PneumaticModel<N> {
    /// The state derivative from the axes' rates at `y`.
    #[inline]
    fn rhs_from(&self, y: &SVector<f64, N>, ra: &AxisRates, rb: &AxisRates) -> SVector<f64, N> {
        let (aa, ab) = self.accelerations(ra.force, rb.force);
        let mut d = SVector::zeros();
        d[idx::X_A] = y[idx::V_A];
        d[idx::V_A] = aa;
        d[idx::P_A1] = ra.dp1;
        d[idx::P_A2] = ra.dp2;
        d[idx::X_B] = y[idx::V_B];
        d[idx::V_B] = ab;
        d[idx::P_B1] = rb.dp1;
        d[idx::P_B2] = rb.dp2;
        d[idx::AIR_A] = ra.air;
        d[idx::AIR_B] = rb.air;
        if N == N_LAG {
            d[idx::XR_A] = ra.dxr;
            d[idx::XR_B] = rb.dxr;
        }
        d
    }

    /// The Jacobian from the axes' rates and partials.
    #[inline]
    fn jacobian_from(&self, ra: &AxisRates, rb: &AxisRates) -> SMatrix<f64, N, N> {
        let mut j = SMatrix::<f64, N, N>::zeros();
        let n_local = if N == N_LAG { 5 } else { 4 };
        j[(idx::X_A, idx::V_A)] = 1.0;
        j[(idx::X_B, idx::V_B)] = 1.0;
        for (r, cols, rows) in [
            (ra, COLS_A, [idx::P_A1, idx::P_A2, idx::AIR_A, idx::XR_A]),
            (rb, COLS_B, [idx::P_B1, idx::P_B2, idx::AIR_B, idx::XR_B]),
        ] {
            for k in 0..n_local {
                j[(rows[0], cols[k])] = r.j_dp1[k];
                j[(rows[1], cols[k])] = r.j_dp2[k];
                j[(rows[2], cols[k])] = r.j_air[k];
                if N == N_LAG {
                    j[(rows[3], cols[k])] = r.j_dxr[k];
                }
            }
        }
        // Accelerations are linear in the two forces.
        let (daa_dfa, daa_dfb, dab_dfa, dab_dfb) = if self.coupled {
            let ia = self.inv_mass_a_coupled;
            (ia, -ia, -ia, self.inv_mass_b + ia)
        } else {
            (self.inv_mass_paper_a, 0.0, 0.0, self.inv_mass_b)
        };
        for k in 0..n_local {
            j[(idx::V_A, COLS_A[k])] += daa_dfa * ra.j_force[k];
            j[(idx::V_A, COLS_B[k])] += daa_dfb * rb.j_force[k];
            j[(idx::V_B, COLS_A[k])] += dab_dfa * ra.j_force[k];
            j[(idx::V_B, COLS_B[k])] += dab_dfb * rb.j_force[k];
        }
        j
    }
}

impl<const N: usize> OdeSystem<N> for PneumaticModel<N> {
    fn rhs(&self, _t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        let (sa, sb) = Self::axis_states(y);
        let (ra, rb) = (self.a.values(&sa), self.b.values(&sb));
        self.rhs_from(y, &ra, &rb)
    }

    fn jacobian(&self, _t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let (ra, rb) = self.axis_rates(y);
        self.jacobian_from(&ra, &rb)
    }

    fn rhs_and_jacobian(
        &self,
        _t: f64,
        y: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
        let (ra, rb) = self.axis_rates(y);
        (self.rhs_from(y, &ra, &rb), self.jacobian_from(&ra, &rb))
    }

    /// Volumes and pressures must stay positive (a run leaving this domain
    /// stops with a reason rather than producing NaN).
    fn in_domain(&self, y: &SVector<f64, N>) -> bool {
        let ok = |ax: &AxisModel, x: f64, p1: f64, p2: f64| {
            let c = ax.cyl();
            x > -c.dead_length && x < c.stroke + c.dead_length && p1 > 0.0 && p2 > 0.0
        };
        ok(&self.a, y[idx::X_A], y[idx::P_A1], y[idx::P_A2])
            && ok(&self.b, y[idx::X_B], y[idx::P_B1], y[idx::P_B2])
    }
}

/// Per-component absolute tolerances scaled from the position tolerance:
/// velocities in m/s alike, pressures 1e5 times (Pa), air masses 1e-3 times
/// (kg), spool openings alike (-).
pub fn absolute_tolerances<const N: usize>(atol_position: f64) -> SVector<f64, N> {
    let mut a = SVector::<f64, N>::repeat(atol_position);
    for i in [idx::P_A1, idx::P_A2, idx::P_B1, idx::P_B2] {
        a[i] = atol_position * 1e5;
    }
    a[idx::AIR_A] = atol_position * 1e-3;
    a[idx::AIR_B] = atol_position * 1e-3;
    a
}

#[cfg(test)]
mod lane_tests;
#[cfg(test)]
mod tests;

/// The largest static force each cylinder's pressures can exert outwards,
/// and the break-away friction that holds it at rest, (drive, hold) in N
/// for cylinders A and B: cap side at supply, rod side at atmosphere, less
/// the rod-annulus atmosphere term when that option is on and the seal
/// friction at that pressure difference. A cylinder whose drive is below
/// its hold cannot leave rest (MODEL.md section 10).
pub fn static_force_limits(p: &Params) -> [(f64, f64); 2] {
    let opts = p.resolved_options();
    let p_atm = p.gas.atmospheric_pressure;
    [&p.cylinder_a, &p.cylinder_b].map(|c| {
        let dp = c.supply_pressure - p_atm;
        let mut drive =
            c.area_cap * c.supply_pressure - c.area_rod * p_atm - c.friction.seal_coefficient * dp;
        if opts.rod_atmosphere {
            drive -= (c.area_cap - c.area_rod) * p_atm;
        }
        (drive, c.friction.coulomb + c.friction.stribeck)
    })
}
