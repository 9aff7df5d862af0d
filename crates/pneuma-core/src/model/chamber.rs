//! Chamber pressure dynamics (paper eqs. 7-10 with reading R4).

/// Time derivative of a chamber pressure and its partials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureRate {
    /// dP/dt (Pa/s).
    pub rate: f64,
    pub d_x: f64,
    pub d_v: f64,
    pub d_p: f64,
    /// Partial with respect to the mass flow term (Pa/kg).
    pub d_mdot: f64,
}

/// Cap side: V1 = A1 (l0 + x), dP1/dt = kappa/V1 (R T0 mdot_in - P1 A1 v).
///
/// R4: the printed `R mdot` lacks the temperature; `r_t0` = R T0 restores it.
/// `d_mdot_d_p` is the derivative of the inflow w.r.t. this pressure.
// A pressure rate depends on exactly these quantities; a struct for them
// would only rename the arguments.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn cap_side(
    kappa: f64,
    r_t0: f64,
    area: f64,
    dead_length: f64,
    x: f64,
    v: f64,
    p: f64,
    mdot_in: f64,
    d_mdot_d_p: f64,
) -> PressureRate {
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

/// Rod side: V2 = A2 (l + l0 - x), dP2/dt = kappa/V2 (-R T0 mdot_out + P2 A2 v).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rod_side(
    kappa: f64,
    r_t0: f64,
    area: f64,
    stroke: f64,
    dead_length: f64,
    x: f64,
    v: f64,
    p: f64,
    mdot_out: f64,
    d_mdot_d_p: f64,
) -> PressureRate {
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
