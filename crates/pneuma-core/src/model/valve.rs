//! Valve mass flow: ISO 6358 paths (paper eqs. 11-14) with readings R1-R3.

use crate::params::Valve;

/// A value and its partial derivatives with respect to two pressures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flow {
    /// Mass flow (kg/s).
    pub q: f64,
    /// d q / d P_first (kg/(s Pa)).
    pub d_first: f64,
    /// d q / d P_second (kg/(s Pa)).
    pub d_second: f64,
}

/// The ISO 6358 flow function of one valve's paths with its constants
/// derived once per run: critical ratio b, 1/(1 - b), the laminar joint
/// r_lam and the slope of the laminar secant (R1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowLaw {
    b: f64,
    inv_one_minus_b: f64,
    r_lam: f64,
    /// phi(r_lam) / (1 - r_lam).
    laminar_slope: f64,
}

impl FlowLaw {
    /// The law of critical ratio `b` and laminar joint `r_lam`.
    pub fn new(b: f64, r_lam: f64) -> Self {
        let z = (r_lam - b) / (1.0 - b);
        FlowLaw {
            b,
            inv_one_minus_b: 1.0 / (1.0 - b),
            r_lam,
            laminar_slope: (1.0 - z * z).sqrt() / (1.0 - r_lam),
        }
    }

    /// phi(r) and d phi / d r.
    ///
    /// R1: above `r_lam` the sqrt law is replaced by its secant to zero, so
    /// the slope stays bounded as the pressure drop vanishes.
    #[inline(always)]
    pub fn phi(&self, r: f64) -> (f64, f64) {
        if r <= self.b {
            (1.0, 0.0)
        } else if r <= self.r_lam {
            let z = (r - self.b) / (1.0 - self.b);
            let phi = (1.0 - z * z).sqrt();
            (phi, -z * self.inv_one_minus_b / phi)
        } else {
            (self.laminar_slope * (1.0 - r), -self.laminar_slope)
        }
    }

    /// Flow from upstream `pu` to downstream `pd` (pu >= pd), kg/s:
    /// q = C rho0 Pu phi(Pd / Pu), with derivatives w.r.t. (pu, pd).
    #[inline(always)]
    fn forward(&self, c_rho: f64, pu: f64, pd: f64) -> Flow {
        let r = pd / pu;
        let (phi, dphi) = self.phi(r);
        Flow {
            q: c_rho * pu * phi,
            d_first: c_rho * (phi - r * dphi),
            d_second: c_rho * dphi,
        }
    }

    /// Signed flow Q(Pi, Pj) from i to j: reverses with the pressures and
    /// never takes the root of a negative. `c_rho` = C * rho0 (kg/(s Pa)).
    #[inline(always)]
    pub fn signed(&self, c_rho: f64, pi: f64, pj: f64) -> Flow {
        if pi >= pj {
            self.forward(c_rho, pi, pj)
        } else {
            let f = self.forward(c_rho, pj, pi);
            Flow {
                q: -f.q,
                d_first: -f.d_second,
                d_second: -f.d_first,
            }
        }
    }
}

/// The ISO 6358 flow function phi(r) and its derivative d phi / d r (see
/// [`FlowLaw::phi`]; builds the law each call).
pub fn flow_function(r: f64, b: f64, r_lam: f64) -> (f64, f64) {
    FlowLaw::new(b, r_lam).phi(r)
}

/// Signed flow Q(Pi, Pj) from i to j (see [`FlowLaw::signed`]; builds the
/// law each call). `c_rho` = C * rho0 (kg/(s Pa)).
pub fn signed_flow(c_rho: f64, pi: f64, pj: f64, b: f64, r_lam: f64) -> Flow {
    FlowLaw::new(b, r_lam).signed(c_rho, pi, pj)
}

/// R3: commanded spool opening x_r in [-1, 1] from the coil voltage u (V),
/// with its derivative d x_r / d u (1/V) (see [`ValveLaw::spool_opening`]).
pub fn spool_opening(u: f64, valve: &Valve) -> (f64, f64) {
    ValveLaw::new(valve, 1.0).spool_opening(u)
}

/// Chamber mass flows for a spool opening (R2), with partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChamberFlows {
    /// Into chamber 1 (kg/s).
    pub into_1: f64,
    /// Out of chamber 2 (kg/s), as the paper's eq. 8.
    pub out_of_2: f64,
    /// Drawn from the supply (kg/s): the air-consumption integrand.
    pub from_supply: f64,
    /// d into_1 / dP1 (kg/(s Pa)).
    pub d_into_1_d_p1: f64,
    /// d out_of_2 / dP2 (kg/(s Pa)).
    pub d_out_of_2_d_p2: f64,
    /// d from_supply / dP1 (kg/(s Pa)).
    pub d_supply_d_p1: f64,
    /// d from_supply / dP2 (kg/(s Pa)).
    pub d_supply_d_p2: f64,
    /// d into_1 / dx_r (kg/s per unit opening).
    pub d_into_1_d_xr: f64,
    /// d out_of_2 / dx_r (kg/s per unit opening).
    pub d_out_of_2_d_xr: f64,
    /// d from_supply / dx_r (kg/s per unit opening).
    pub d_supply_d_xr: f64,
}

/// One proportional 5/3 valve with its constants derived once per run:
/// C rho0 of each path (kg/(s Pa)), the flow law, and the spool's dead
/// band and 1 / (u_max - u_db).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveLaw {
    c14_rho: f64,
    c45_rho: f64,
    c23_rho: f64,
    c12_rho: f64,
    flow: FlowLaw,
    dead_band: f64,
    span: f64,
    inv_span: f64,
}

impl ValveLaw {
    /// The law of `valve` with reference density `rho0` (kg/m³).
    pub fn new(valve: &Valve, rho0: f64) -> Self {
        let span = valve.max_voltage - valve.dead_band;
        ValveLaw {
            c14_rho: valve.c14 * rho0,
            c45_rho: valve.c45 * rho0,
            c23_rho: valve.c23 * rho0,
            c12_rho: valve.c12 * rho0,
            flow: FlowLaw::new(valve.critical_ratio, valve.laminar_ratio),
            dead_band: valve.dead_band,
            span,
            inv_span: 1.0 / span,
        }
    }

    /// R3: commanded spool opening x_r in [-1, 1] from the coil voltage u
    /// (V), with its derivative d x_r / d u (1/V). Zero inside the dead
    /// band, then linear to full opening at u_max.
    #[inline(always)]
    pub fn spool_opening(&self, u: f64) -> (f64, f64) {
        let mag = u.abs() - self.dead_band;
        if mag <= 0.0 {
            (0.0, 0.0)
        } else if mag >= self.span {
            (u.signum(), 0.0)
        } else {
            (u.signum() * mag * self.inv_span, self.inv_span)
        }
    }

    /// R2: the 5/3 valve connects chamber 1 to supply and chamber 2 to
    /// exhaust for x_r > 0, the reverse for x_r < 0; never both sides at
    /// once. Pressures in Pa absolute.
    #[inline(always)]
    pub fn chamber_flows(
        &self,
        xr: f64,
        p1: f64,
        p2: f64,
        p_supply: f64,
        p_atm: f64,
    ) -> ChamberFlows {
        let law = &self.flow;
        if xr > 0.0 {
            let q14 = law.signed(self.c14_rho, p_supply, p1);
            let q23 = law.signed(self.c23_rho, p2, p_atm);
            ChamberFlows {
                into_1: xr * q14.q,
                out_of_2: xr * q23.q,
                from_supply: xr * q14.q,
                d_into_1_d_p1: xr * q14.d_second,
                d_out_of_2_d_p2: xr * q23.d_first,
                d_supply_d_p1: xr * q14.d_second,
                d_supply_d_p2: 0.0,
                d_into_1_d_xr: q14.q,
                d_out_of_2_d_xr: q23.q,
                d_supply_d_xr: q14.q,
            }
        } else if xr < 0.0 {
            let xm = -xr;
            let q45 = law.signed(self.c45_rho, p1, p_atm);
            let q12 = law.signed(self.c12_rho, p_supply, p2);
            ChamberFlows {
                into_1: -xm * q45.q,
                out_of_2: -xm * q12.q,
                from_supply: xm * q12.q,
                d_into_1_d_p1: -xm * q45.d_first,
                d_out_of_2_d_p2: -xm * q12.d_second,
                d_supply_d_p1: 0.0,
                d_supply_d_p2: xm * q12.d_second,
                // d/dxr of (-xm q) with xm = -xr is +q.
                d_into_1_d_xr: q45.q,
                d_out_of_2_d_xr: q12.q,
                d_supply_d_xr: -q12.q,
            }
        } else {
            ChamberFlows::default()
        }
    }
}

/// [`ValveLaw::chamber_flows`] of `valve` (builds the law each call).
pub fn chamber_flows(
    xr: f64,
    p1: f64,
    p2: f64,
    p_supply: f64,
    p_atm: f64,
    rho0: f64,
    valve: &Valve,
) -> ChamberFlows {
    ValveLaw::new(valve, rho0).chamber_flows(xr, p1, p2, p_supply, p_atm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flow_function_is_continuous_at_both_joints() {
        let (b, rl) = (0.28, 0.999);
        let (at_b, _) = flow_function(b, b, rl);
        let (above_b, _) = flow_function(b + 1e-12, b, rl);
        assert!((at_b - above_b).abs() < 1e-9);
        let (below, _) = flow_function(rl - 1e-13, b, rl);
        let (above, _) = flow_function(rl + 1e-13, b, rl);
        assert!((below - above).abs() < 1e-9);
        assert_eq!(flow_function(1.0, b, rl).0, 0.0);
    }

    #[test]
    fn signed_flow_derivatives_match_finite_differences() {
        let v = Valve::default();
        let c = v.c14 * 1.225;
        for &(pi, pj) in &[(7e5, 2e5), (7e5, 5e5), (3e5, 6.9e5), (1.0132e5, 1.01325e5)] {
            let f = signed_flow(c, pi, pj, v.critical_ratio, v.laminar_ratio);
            let h = 1e-3;
            let fi = (signed_flow(c, pi + h, pj, 0.28, 0.999).q
                - signed_flow(c, pi - h, pj, 0.28, 0.999).q)
                / (2.0 * h);
            let fj = (signed_flow(c, pi, pj + h, 0.28, 0.999).q
                - signed_flow(c, pi, pj - h, 0.28, 0.999).q)
                / (2.0 * h);
            // Central differences with h = 1e-3 Pa on ~1e5 Pa: round-off
            // ~eps q / h ~ 1e-15, far below 1e-6 of the slopes (~1e-8).
            assert!(
                (f.d_first - fi).abs() <= 1e-6 * fi.abs() + 1e-14,
                "{pi} {pj}: {} {fi}",
                f.d_first
            );
            assert!(
                (f.d_second - fj).abs() <= 1e-6 * fj.abs() + 1e-14,
                "{pi} {pj}: {} {fj}",
                f.d_second
            );
        }
    }

    #[test]
    fn choked_flow_is_c_rho_pu() {
        let f = signed_flow(1.462e-8 * 1.225, 7e5, 1e5, 0.28, 0.999);
        assert!((f.q - 1.462e-8 * 1.225 * 7e5).abs() < 1e-15);
        let r = signed_flow(1.462e-8 * 1.225, 1e5, 7e5, 0.28, 0.999);
        assert_eq!(r.q, -f.q);
    }

    #[test]
    fn dead_band_and_saturation() {
        let v = Valve {
            dead_band: 1.0,
            ..Valve::default()
        };
        assert_eq!(spool_opening(0.5, &v).0, 0.0);
        assert!((spool_opening(5.5, &v).0 - 0.5).abs() < 1e-15);
        assert_eq!(spool_opening(-20.0, &v).0, -1.0);
    }
}
