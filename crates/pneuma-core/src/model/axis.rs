//! One cylinder axis: P loop, valve, two chambers, friction and end stops,
//! evaluated together with the partial derivatives the Jacobian needs.

use super::chamber::{
    cap_side, rod_side, CapChamber, ChamberGas, PistonMotion, PortFlow, PressureRate, RodChamber,
};
use super::control::proportional_voltage;
use super::friction::FrictionLaw;
use super::valve::{ChamberFlows, ValveLaw};
use crate::params::{Cylinder, EndStops, Gas};

/// Everything about one axis that does not change during a run.
///
/// Built by [`AxisModel::new`], which also derives the constants the rates
/// use (reciprocals, C rho0 products). The fields are private so that
/// nothing can change a parameter after that and leave the derived
/// constants stale; the accessors read them. The derived constants are not serialised, so the
/// serialisation (the sweep's reuse key) is the parameters alone; they are
/// a function of them, so equal parameters mean equal rates.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AxisModel {
    /// The cylinder, valve, friction and gain of the axis (SI).
    cyl: Cylinder,
    /// Position reference of the P loop (m).
    reference: f64,
    /// Atmospheric pressure (Pa absolute).
    p_atm: f64,
    /// Polytropic exponent kappa (-).
    kappa: f64,
    /// R T0: gas constant times temperature (J/kg).
    r_t0: f64,
    /// Reference density of the valve flow law (kg/m³).
    rho0: f64,
    /// End-stop contact stiffness (N/m).
    stop_stiffness: f64,
    /// End-stop contact damping (N s/m).
    stop_damping: f64,
    /// End stops push only (a contact force that would pull is cut).
    stop_push_only: bool,
    /// Atmospheric force -(A1 - A2) P_atm on the rod annulus.
    rod_atmosphere: bool,
    /// Seal friction opposes motion (R5c strict).
    seal_opposes_motion: bool,
    /// Spool state present (R3 first-order lag).
    lag: bool,
    /// What the rates need, derived from the fields above.
    #[serde(skip)]
    derived: Derived,
}

/// The constants of an axis's rates, derived once from its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Derived {
    friction: FrictionLaw,
    valve: ValveLaw,
    /// (A1 - A2) P_atm (N), the atmospheric force on the rod annulus.
    atmosphere_force: f64,
    /// 1 / tau of the spool lag (1/s), 0 without lag.
    inv_time_constant: f64,
}

/// Local state of one axis: position, velocity, the two pressures and
/// (with spool lag) the spool opening.
#[derive(Debug, Clone, Copy)]
pub struct AxisState {
    /// Piston position (m).
    pub x: f64,
    /// Piston velocity (m/s).
    pub v: f64,
    /// Cap-side pressure (Pa absolute).
    pub p1: f64,
    /// Rod-side pressure (Pa absolute).
    pub p2: f64,
    /// Spool opening (-, -1..1), 0 without lag.
    pub xr: f64,
}

/// Rates of one axis and their partials with respect to the local state
/// in the order [x, v, p1, p2, xr].
#[derive(Debug, Clone, Copy, Default)]
pub struct AxisRates {
    /// Net force on the piston except inertia (N).
    pub force: f64,
    /// dP1/dt (Pa/s).
    pub dp1: f64,
    /// dP2/dt (Pa/s).
    pub dp2: f64,
    /// Air drawn from the supply (kg/s).
    pub air: f64,
    /// Spool rate (1/s), zero without lag.
    pub dxr: f64,
    /// Coil voltage (V), reported in trajectories.
    pub voltage: f64,
    /// Partials of `force` (N per unit of each state).
    pub j_force: [f64; 5],
    /// Partials of `dp1` (Pa/s per unit of each state).
    pub j_dp1: [f64; 5],
    /// Partials of `dp2` (Pa/s per unit of each state).
    pub j_dp2: [f64; 5],
    /// Partials of `air` (kg/s per unit of each state).
    pub j_air: [f64; 5],
    /// Partials of `dxr` (1/s per unit of each state).
    pub j_dxr: [f64; 5],
}

impl AxisModel {
    /// The cylinder, valve, friction and gain of the axis (SI).
    pub fn cyl(&self) -> &Cylinder {
        &self.cyl
    }

    /// Atmospheric pressure (Pa absolute).
    pub fn p_atm(&self) -> f64 {
        self.p_atm
    }

    /// Whether the axis has the spool state (R3 first-order lag).
    pub fn lag(&self) -> bool {
        self.lag
    }

    /// The axis of cylinder `cyl` following position `reference` (m), with
    /// the gas, end stops and the two force options of the profile.
    pub fn new(
        cyl: &Cylinder,
        reference: f64,
        gas: &Gas,
        stops: &EndStops,
        rod_atmosphere: bool,
        seal_opposes_motion: bool,
    ) -> Self {
        let lag = cyl.valve.time_constant > 0.0;
        let p_atm = gas.atmospheric_pressure;
        let rho0 = gas.reference_density;
        let derived = Derived {
            friction: FrictionLaw::new(&cyl.friction, seal_opposes_motion),
            valve: ValveLaw::new(&cyl.valve, rho0),
            atmosphere_force: (cyl.area_cap - cyl.area_rod) * p_atm,
            inv_time_constant: if lag {
                1.0 / cyl.valve.time_constant
            } else {
                0.0
            },
        };
        AxisModel {
            cyl: cyl.clone(),
            reference,
            p_atm,
            kappa: gas.kappa,
            r_t0: gas.gas_constant * gas.temperature,
            rho0,
            stop_stiffness: stops.stiffness,
            stop_damping: stops.damping,
            stop_push_only: stops.push_only,
            rod_atmosphere,
            seal_opposes_motion,
            lag,
            derived,
        }
    }

    /// R7: one-sided contact force at x = 0 and x = l, and dF/dx, dF/dv.
    #[inline(always)]
    fn end_stop(&self, x: f64, v: f64) -> (f64, f64, f64) {
        let (k, c) = (self.stop_stiffness, self.stop_damping);
        let (f, dx, dv) = if x < 0.0 {
            (-k * x - c * v, -k, -c)
        } else if x > self.cyl.stroke {
            (-k * (x - self.cyl.stroke) - c * v, -k, -c)
        } else {
            return (0.0, 0.0, 0.0);
        };
        // Push-only contact: the lower stop pushes out (f >= 0), the upper
        // one pushes in (f <= 0); the wrong sign is a pull and is cut.
        let pulls = if x < 0.0 { f < 0.0 } else { f > 0.0 };
        if self.stop_push_only && pulls {
            (0.0, 0.0, 0.0)
        } else {
            (f, dx, dv)
        }
    }

    /// The commanded spool opening and d x_r / d x, with the voltage.
    #[inline(always)]
    pub fn commanded_spool(&self, x: f64) -> (f64, f64, f64) {
        let valve = &self.cyl.valve;
        let (u, du_dx) = proportional_voltage(self.cyl.gain, self.reference, x, valve.max_voltage);
        let (xr, dxr_du) = self.derived.valve.spool_opening(u);
        (xr, dxr_du * du_dx, u)
    }

    /// All rates of the axis at state `s`, with partial derivatives.
    #[inline]
    pub fn rates(&self, s: &AxisState) -> AxisRates {
        self.eval(s)
    }

    /// The rates of the axis at `s` without partial derivatives (the rhs).
    ///
    /// The same code as [`AxisModel::rates`], inlined so that the compiler
    /// drops every partial: the values are the same bits.
    #[inline]
    pub fn values(&self, s: &AxisState) -> AxisRates {
        let r = self.eval(s);
        AxisRates {
            force: r.force,
            dp1: r.dp1,
            dp2: r.dp2,
            air: r.air,
            dxr: r.dxr,
            voltage: r.voltage,
            ..AxisRates::default()
        }
    }

    /// dx_r/dt and its partials [x, v, p1, p2, xr] (R3 lag), zero with a
    /// static spool.
    #[inline(always)]
    fn spool_rate(&self, s: &AxisState, xr_cmd: f64, dxr_cmd_dx: f64) -> (f64, [f64; 5]) {
        if self.lag {
            let k = self.derived.inv_time_constant;
            ((xr_cmd - s.xr) * k, [dxr_cmd_dx * k, 0.0, 0.0, 0.0, -k])
        } else {
            (0.0, [0.0; 5])
        }
    }

    /// The chamber pressure rates (cap, rod) with the valve flows at spool
    /// opening `xr`.
    #[inline(always)]
    fn chambers(&self, s: &AxisState, xr: f64) -> (ChamberFlows, PressureRate, PressureRate) {
        let c = &self.cyl;
        let fl = self
            .derived
            .valve
            .chamber_flows(xr, s.p1, s.p2, c.supply_pressure, self.p_atm);
        let gas = ChamberGas {
            kappa: self.kappa,
            r_t0: self.r_t0,
        };
        let piston = PistonMotion { x: s.x, v: s.v };
        let cap = cap_side(
            gas,
            CapChamber {
                area: c.area_cap,
                dead_length: c.dead_length,
            },
            piston,
            PortFlow {
                p: s.p1,
                mdot: fl.into_1,
                d_mdot_d_p: fl.d_into_1_d_p1,
            },
        );
        let rod = rod_side(
            gas,
            RodChamber {
                area: c.area_rod,
                stroke: c.stroke,
                dead_length: c.dead_length,
            },
            piston,
            PortFlow {
                p: s.p2,
                mdot: fl.out_of_2,
                d_mdot_d_p: fl.d_out_of_2_d_p2,
            },
        );
        (fl, cap, rod)
    }

    #[inline(always)]
    fn eval(&self, s: &AxisState) -> AxisRates {
        let c = &self.cyl;
        let (xr_cmd, dxr_cmd_dx, voltage) = self.commanded_spool(s.x);
        // Static spool: x_r follows the command and depends on x.
        let (xr, dxr_dx) = if self.lag {
            (s.xr, 0.0)
        } else {
            (xr_cmd, dxr_cmd_dx)
        };
        let (fl, cap, rod) = self.chambers(s, xr);
        let fr = self.derived.friction.force(s.v, s.p1, s.p2);
        let (f_end, dfe_dx, dfe_dv) = self.end_stop(s.x, s.v);

        let mut force = c.area_cap * s.p1 - c.area_rod * s.p2 - fr.force + f_end;
        if self.rod_atmosphere {
            force -= self.derived.atmosphere_force;
        }
        // Derivatives of the flows through x_r: via x (static) or the xr state (lag).
        let (via_x, via_xr) = if self.lag { (0.0, 1.0) } else { (dxr_dx, 0.0) };
        let (dxr, j_dxr) = self.spool_rate(s, xr_cmd, dxr_cmd_dx);
        AxisRates {
            force,
            dp1: cap.rate,
            dp2: rod.rate,
            air: fl.from_supply,
            dxr,
            voltage,
            j_force: [
                dfe_dx,
                -fr.d_v + dfe_dv,
                c.area_cap - fr.d_p1,
                -c.area_rod - fr.d_p2,
                0.0,
            ],
            j_dp1: [
                cap.d_x + cap.d_mdot * fl.d_into_1_d_xr * via_x,
                cap.d_v,
                cap.d_p,
                0.0,
                cap.d_mdot * fl.d_into_1_d_xr * via_xr,
            ],
            j_dp2: [
                rod.d_x + rod.d_mdot * fl.d_out_of_2_d_xr * via_x,
                rod.d_v,
                0.0,
                rod.d_p,
                rod.d_mdot * fl.d_out_of_2_d_xr * via_xr,
            ],
            j_air: [
                fl.d_supply_d_xr * via_x,
                0.0,
                fl.d_supply_d_p1,
                fl.d_supply_d_p2,
                fl.d_supply_d_xr * via_xr,
            ],
            j_dxr,
        }
    }
}
