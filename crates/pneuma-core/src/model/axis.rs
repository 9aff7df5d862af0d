//! One cylinder axis: P loop, valve, two chambers, friction and end stops,
//! evaluated together with the partial derivatives the Jacobian needs.

use super::chamber::{
    cap_side, rod_side, CapChamber, ChamberGas, PistonMotion, PortFlow, PressureRate, RodChamber,
};
use super::control::proportional_voltage;
use super::friction::FrictionLaw;
use super::valve::{ChamberFlows, ValveLaw};
use crate::ode::{branch, gather, gather_mask, Lanes, Mask, Real, Simd};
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

/// The constants of an axis's rates, derived once from its parameters:
/// f64, or one axis per lane ([`AxisModel::lane_constants`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived<T: Real = f64> {
    friction: FrictionLaw<T>,
    valve: ValveLaw<T>,
    /// (A1 - A2) P_atm (N), the atmospheric force on the rod annulus.
    atmosphere_force: T,
    /// 1 / tau of the spool lag (1/s), 0 without lag.
    inv_time_constant: T,
    area_cap: T,
    area_rod: T,
    stroke: T,
    dead_length: T,
    supply_pressure: T,
    gain: T,
    max_voltage: T,
    reference: T,
    p_atm: T,
    kappa: T,
    r_t0: T,
    stop_stiffness: T,
    stop_damping: T,
    stop_push_only: T::Mask,
    rod_atmosphere: T::Mask,
    /// The same in every lane (it sets the number of states).
    lag: bool,
}

/// Local state of one axis: position, velocity, the two pressures and
/// (with spool lag) the spool opening.
#[derive(Debug, Clone, Copy)]
pub struct AxisState<T = f64> {
    /// Piston position (m).
    pub x: T,
    /// Piston velocity (m/s).
    pub v: T,
    /// Cap-side pressure (Pa absolute).
    pub p1: T,
    /// Rod-side pressure (Pa absolute).
    pub p2: T,
    /// Spool opening (-, -1..1), 0 without lag.
    pub xr: T,
}

/// Rates of one axis and their partials with respect to the local state
/// in the order [x, v, p1, p2, xr].
#[derive(Debug, Clone, Copy, Default)]
pub struct AxisRates<T = f64> {
    /// Net force on the piston except inertia (N).
    pub force: T,
    /// dP1/dt (Pa/s).
    pub dp1: T,
    /// dP2/dt (Pa/s).
    pub dp2: T,
    /// Air drawn from the supply (kg/s).
    pub air: T,
    /// Spool rate (1/s), zero without lag.
    pub dxr: T,
    /// Coil voltage (V), reported in trajectories.
    pub voltage: T,
    /// Partials of `force` (N per unit of each state).
    pub j_force: [T; 5],
    /// Partials of `dp1` (Pa/s per unit of each state).
    pub j_dp1: [T; 5],
    /// Partials of `dp2` (Pa/s per unit of each state).
    pub j_dp2: [T; 5],
    /// Partials of `air` (kg/s per unit of each state).
    pub j_air: [T; 5],
    /// Partials of `dxr` (1/s per unit of each state).
    pub j_dxr: [T; 5],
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

    /// Position reference of the P loop (m).
    pub fn reference(&self) -> f64 {
        self.reference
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
            area_cap: cyl.area_cap,
            area_rod: cyl.area_rod,
            stroke: cyl.stroke,
            dead_length: cyl.dead_length,
            supply_pressure: cyl.supply_pressure,
            gain: cyl.gain,
            max_voltage: cyl.valve.max_voltage,
            reference,
            p_atm,
            kappa: gas.kappa,
            r_t0: gas.gas_constant * gas.temperature,
            stop_stiffness: stops.stiffness,
            stop_damping: stops.damping,
            stop_push_only: stops.push_only,
            rod_atmosphere,
            lag,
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

    /// The commanded spool opening and d x_r / d x, with the voltage.
    #[inline(always)]
    pub fn commanded_spool(&self, x: f64) -> (f64, f64, f64) {
        self.derived.commanded_spool(x)
    }

    /// All rates of the axis at state `s`, with partial derivatives.
    #[inline]
    pub fn rates(&self, s: &AxisState) -> AxisRates {
        self.derived.eval(s)
    }

    /// The rates of the axis at `s` without partial derivatives (the rhs).
    ///
    /// The same code as [`AxisModel::rates`], inlined so that the compiler
    /// drops every partial: the values are the same bits.
    #[inline]
    pub fn values(&self, s: &AxisState) -> AxisRates {
        let r = self.derived.eval(s);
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

    /// The rate constants of `axes`, one axis per lane, for
    /// [`Derived::eval`] on [`Lanes`]. All must have spool lag, or none.
    #[inline(always)]
    pub fn lane_constants<const L: usize>(s: Simd<L>, axes: &[&AxisModel; L]) -> Derived<Lanes<L>> {
        let d = axes.map(|a| &a.derived);
        debug_assert!(d.iter().all(|x| x.lag == d[0].lag));
        Derived {
            friction: FrictionLaw::lanes(s, &d.map(|x| &x.friction)),
            valve: ValveLaw::lanes(s, &d.map(|x| &x.valve)),
            atmosphere_force: gather(s, &d, |x| x.atmosphere_force),
            inv_time_constant: gather(s, &d, |x| x.inv_time_constant),
            area_cap: gather(s, &d, |x| x.area_cap),
            area_rod: gather(s, &d, |x| x.area_rod),
            stroke: gather(s, &d, |x| x.stroke),
            dead_length: gather(s, &d, |x| x.dead_length),
            supply_pressure: gather(s, &d, |x| x.supply_pressure),
            gain: gather(s, &d, |x| x.gain),
            max_voltage: gather(s, &d, |x| x.max_voltage),
            reference: gather(s, &d, |x| x.reference),
            p_atm: gather(s, &d, |x| x.p_atm),
            kappa: gather(s, &d, |x| x.kappa),
            r_t0: gather(s, &d, |x| x.r_t0),
            stop_stiffness: gather(s, &d, |x| x.stop_stiffness),
            stop_damping: gather(s, &d, |x| x.stop_damping),
            stop_push_only: gather_mask(s, &d, |x| x.stop_push_only),
            rod_atmosphere: gather_mask(s, &d, |x| x.rod_atmosphere),
            lag: d[0].lag,
        }
    }
}

impl<T: Real> Derived<T> {
    /// R7: one-sided contact force at x = 0 and x = l, and dF/dx, dF/dv.
    #[inline(always)]
    fn end_stop(&self, x: T, v: T) -> (T, T, T) {
        let (k, c, zero) = (self.stop_stiffness, self.stop_damping, x.splat(0.0));
        let (below, above) = (x.lt(zero), x.gt(self.stroke));
        // The scalar path returns at once off the stops, as most states are.
        if T::one_side(below.or(above)) == Some(false) {
            return (zero, zero, zero);
        }
        let f = T::select(below, -k * x - c * v, -k * (x - self.stroke) - c * v);
        // Push-only contact: the lower stop pushes out (f >= 0), the upper
        // one pushes in (f <= 0); the wrong sign is a pull and is cut.
        let pulls = below.and(f.lt(zero)).or(below.not().and(f.gt(zero)));
        let on = below.or(above).and(self.stop_push_only.and(pulls).not());
        (
            T::select(on, f, zero),
            T::select(on, -k, zero),
            T::select(on, -c, zero),
        )
    }

    /// The commanded spool opening and d x_r / d x, with the voltage.
    #[inline(always)]
    fn commanded_spool(&self, x: T) -> (T, T, T) {
        let (u, du_dx) = proportional_voltage(self.gain, self.reference, x, self.max_voltage);
        let (xr, dxr_du) = self.valve.spool_opening(u);
        (xr, dxr_du * du_dx, u)
    }

    /// dx_r/dt and its partials [x, v, p1, p2, xr] (R3 lag), zero with a
    /// static spool.
    #[inline(always)]
    fn spool_rate(&self, s: &AxisState<T>, xr_cmd: T, dxr_cmd_dx: T) -> (T, [T; 5]) {
        let zero = s.x.splat(0.0);
        if self.lag {
            let k = self.inv_time_constant;
            ((xr_cmd - s.xr) * k, [dxr_cmd_dx * k, zero, zero, zero, -k])
        } else {
            (zero, [zero; 5])
        }
    }

    /// The chamber pressure rates (cap, rod) with the valve flows at spool
    /// opening `xr`.
    #[inline(always)]
    fn chambers(
        &self,
        s: &AxisState<T>,
        xr: T,
    ) -> (ChamberFlows<T>, PressureRate<T>, PressureRate<T>) {
        let fl = self
            .valve
            .chamber_flows(xr, s.p1, s.p2, self.supply_pressure, self.p_atm);
        let gas = ChamberGas {
            kappa: self.kappa,
            r_t0: self.r_t0,
        };
        let piston = PistonMotion { x: s.x, v: s.v };
        let cap = cap_side(
            gas,
            CapChamber {
                area: self.area_cap,
                dead_length: self.dead_length,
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
                area: self.area_rod,
                stroke: self.stroke,
                dead_length: self.dead_length,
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

    /// All rates of the axis at `s` with their partials: the one
    /// evaluation of the scalar path and of the lanes.
    #[inline(always)]
    pub fn eval(&self, s: &AxisState<T>) -> AxisRates<T> {
        let (zero, one) = (s.x.splat(0.0), s.x.splat(1.0));
        // Friction first: its exp calls (lane by lane on the lanes) then
        // find little else live in registers.
        let fr = self.friction.force(s.v, s.p1, s.p2);
        let (xr_cmd, dxr_cmd_dx, voltage) = self.commanded_spool(s.x);
        // Static spool: x_r follows the command and depends on x.
        let (xr, dxr_dx) = if self.lag {
            (s.xr, zero)
        } else {
            (xr_cmd, dxr_cmd_dx)
        };
        let (fl, cap, rod) = self.chambers(s, xr);
        let (f_end, dfe_dx, dfe_dv) = self.end_stop(s.x, s.v);

        let force = self.area_cap * s.p1 - self.area_rod * s.p2 - fr.force + f_end;
        let force = branch!(T, self.rod_atmosphere, force - self.atmosphere_force, force);
        // Derivatives of the flows through x_r: via x (static) or the xr state (lag).
        let (via_x, via_xr) = if self.lag {
            (zero, one)
        } else {
            (dxr_dx, zero)
        };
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
                self.area_cap - fr.d_p1,
                -self.area_rod - fr.d_p2,
                zero,
            ],
            j_dp1: [
                cap.d_x + cap.d_mdot * fl.d_into_1_d_xr * via_x,
                cap.d_v,
                cap.d_p,
                zero,
                cap.d_mdot * fl.d_into_1_d_xr * via_xr,
            ],
            j_dp2: [
                rod.d_x + rod.d_mdot * fl.d_out_of_2_d_xr * via_x,
                rod.d_v,
                zero,
                rod.d_p,
                rod.d_mdot * fl.d_out_of_2_d_xr * via_xr,
            ],
            j_air: [
                fl.d_supply_d_xr * via_x,
                zero,
                fl.d_supply_d_p1,
                fl.d_supply_d_p2,
                fl.d_supply_d_xr * via_xr,
            ],
            j_dxr,
        }
    }
}
