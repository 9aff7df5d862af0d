//! Chamber pressure dynamics (paper eqs. 7-10 with reading R4), in the
//! arithmetic of [`Real`]: f64, or one chamber per SIMD lane.

use crate::ode::Real;

/// Time derivative of a chamber pressure and its partials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureRate<T = f64> {
    /// dP/dt (Pa/s).
    pub rate: T,
    /// d(dP/dt)/dx (Pa/(s m)).
    pub d_x: T,
    /// d(dP/dt)/dv (Pa/m).
    pub d_v: T,
    /// d(dP/dt)/dP (1/s).
    pub d_p: T,
    /// Partial with respect to the mass flow term (Pa/kg).
    pub d_mdot: T,
}

/// The gas of a chamber's energy balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberGas<T = f64> {
    /// Polytropic exponent kappa (-).
    pub kappa: T,
    /// R T0: gas constant times supply temperature (J/kg = m²/s²).
    pub r_t0: T,
}

/// Where the piston is: position x (m) and velocity v (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PistonMotion<T = f64> {
    /// Position x from the retracted end (m).
    pub x: T,
    /// Velocity v (m/s).
    pub v: T,
}

/// A chamber's pressure and the mass flow through its port.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortFlow<T = f64> {
    /// Chamber pressure P (Pa absolute).
    pub p: T,
    /// Mass flow (kg/s): into the cap chamber, out of the rod chamber.
    pub mdot: T,
    /// d mdot / dP of that flow with respect to this chamber's pressure
    /// (kg/(s Pa)).
    pub d_mdot_d_p: T,
}

/// Geometry of the cap-side chamber: V1 = A1 (l0 + x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapChamber<T = f64> {
    /// Piston area A1 (m²).
    pub area: T,
    /// Dead length l0 (m).
    pub dead_length: T,
}

/// Geometry of the rod-side chamber: V2 = A2 (l + l0 - x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodChamber<T = f64> {
    /// Annulus area A2 (m²).
    pub area: T,
    /// Stroke l (m).
    pub stroke: T,
    /// Dead length l0 (m).
    pub dead_length: T,
}

/// Cap side: V1 = A1 (l0 + x), dP1/dt = kappa/V1 (R T0 mdot_in - P1 A1 v),
/// `port.mdot` being the inflow.
///
/// R4: the printed `R mdot` lacks the temperature; `gas.r_t0` = R T0
/// restores it.
#[inline(always)]
pub fn cap_side<T: Real>(
    gas: ChamberGas<T>,
    chamber: CapChamber<T>,
    piston: PistonMotion<T>,
    port: PortFlow<T>,
) -> PressureRate<T> {
    let ChamberGas { kappa, r_t0 } = gas;
    let CapChamber { area, dead_length } = chamber;
    let PistonMotion { x, v } = piston;
    let PortFlow {
        p,
        mdot: mdot_in,
        d_mdot_d_p,
    } = port;
    let vol = area * (dead_length + x);
    let k = kappa / vol;
    let bracket = r_t0 * mdot_in - p * area * v;
    PressureRate {
        rate: k * bracket,
        d_x: -k * bracket * area / vol,
        d_v: -k * p * area,
        d_p: k * (r_t0 * d_mdot_d_p - area * v),
        d_mdot: k * r_t0,
    }
}

/// Rod side: V2 = A2 (l + l0 - x), dP2/dt = kappa/V2 (-R T0 mdot_out + P2 A2 v),
/// `port.mdot` being the outflow.
#[inline(always)]
pub fn rod_side<T: Real>(
    gas: ChamberGas<T>,
    chamber: RodChamber<T>,
    piston: PistonMotion<T>,
    port: PortFlow<T>,
) -> PressureRate<T> {
    let ChamberGas { kappa, r_t0 } = gas;
    let RodChamber {
        area,
        stroke,
        dead_length,
    } = chamber;
    let PistonMotion { x, v } = piston;
    let PortFlow {
        p,
        mdot: mdot_out,
        d_mdot_d_p,
    } = port;
    let vol = area * (stroke + dead_length - x);
    let k = kappa / vol;
    let bracket = -r_t0 * mdot_out + p * area * v;
    PressureRate {
        rate: k * bracket,
        d_x: k * bracket * area / vol,
        d_v: k * p * area,
        d_p: k * (-r_t0 * d_mdot_d_p + area * v),
        d_mdot: -k * r_t0,
    }
}
