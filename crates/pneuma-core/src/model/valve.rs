//! Valve mass flow: ISO 6358 paths (paper eqs. 11-14) with readings R1-R3.

use crate::ode::{blend_fields, branch, gather, Lanes, Mask, Real, Simd};
use crate::params::Valve;

/// A value and its partial derivatives with respect to two pressures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flow<T = f64> {
    /// Mass flow (kg/s).
    pub q: T,
    /// d q / d P_first (kg/(s Pa)).
    pub d_first: T,
    /// d q / d P_second (kg/(s Pa)).
    pub d_second: T,
}

/// The ISO 6358 flow function of one valve's paths with its constants
/// derived once per run: critical ratio b, 1/(1 - b), the laminar joint
/// r_lam and the slope of the laminar secant (R1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowLaw<T = f64> {
    b: T,
    inv_one_minus_b: T,
    r_lam: T,
    /// phi(r_lam) / (1 - r_lam).
    laminar_slope: T,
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

    /// The laws of `parts`, one per lane.
    #[inline(always)]
    pub(crate) fn lanes<const L: usize>(s: Simd<L>, parts: &[&Self; L]) -> FlowLaw<Lanes<L>> {
        FlowLaw {
            b: gather(s, parts, |p| p.b),
            inv_one_minus_b: gather(s, parts, |p| p.inv_one_minus_b),
            r_lam: gather(s, parts, |p| p.r_lam),
            laminar_slope: gather(s, parts, |p| p.laminar_slope),
        }
    }
}

impl<T: Real> FlowLaw<T> {
    /// phi(r) and d phi / d r.
    ///
    /// R1: above `r_lam` the sqrt law is replaced by its secant to zero, so
    /// the slope stays bounded as the pressure drop vanishes.
    #[inline(always)]
    pub fn phi(&self, r: T) -> (T, T) {
        let one = r.splat(1.0);
        branch!(
            T,
            r.le(self.b),
            (one, r.splat(0.0)),
            branch!(
                T,
                r.le(self.r_lam),
                {
                    let z = (r - self.b) / (one - self.b);
                    let phi = (one - z * z).sqrt();
                    (phi, -z * self.inv_one_minus_b / phi)
                },
                (self.laminar_slope * (one - r), -self.laminar_slope),
            ),
        )
    }

    /// Flow from upstream `pu` to downstream `pd` (pu >= pd), kg/s:
    /// q = C rho0 Pu phi(Pd / Pu), with derivatives w.r.t. (pu, pd).
    #[inline(always)]
    fn forward(&self, c_rho: T, pu: T, pd: T) -> Flow<T> {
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
    ///
    /// The scalar path branches on the direction; the lanes select
    /// upstream and downstream, then form one forward flow: each lane the
    /// flow of its own direction, the same operations.
    pub fn signed(&self, c_rho: T, pi: T, pj: T) -> Flow<T> {
        let fwd = pi.ge(pj);
        let reversed = |f: Flow<T>| Flow {
            q: -f.q,
            d_first: -f.d_second,
            d_second: -f.d_first,
        };
        match T::one_side(fwd) {
            Some(true) => self.forward(c_rho, pi, pj),
            Some(false) => reversed(self.forward(c_rho, pj, pi)),
            None => {
                let f = self.forward(c_rho, T::select(fwd, pi, pj), T::select(fwd, pj, pi));
                let r = reversed(f);
                Flow {
                    q: T::select(fwd, f.q, r.q),
                    d_first: T::select(fwd, f.d_first, r.d_first),
                    d_second: T::select(fwd, f.d_second, r.d_second),
                }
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
pub struct ChamberFlows<T = f64> {
    /// Into chamber 1 (kg/s).
    pub into_1: T,
    /// Out of chamber 2 (kg/s), as the paper's eq. 8.
    pub out_of_2: T,
    /// Drawn from the supply (kg/s): the air-consumption integrand.
    pub from_supply: T,
    /// d into_1 / dP1 (kg/(s Pa)).
    pub d_into_1_d_p1: T,
    /// d out_of_2 / dP2 (kg/(s Pa)).
    pub d_out_of_2_d_p2: T,
    /// d from_supply / dP1 (kg/(s Pa)).
    pub d_supply_d_p1: T,
    /// d from_supply / dP2 (kg/(s Pa)).
    pub d_supply_d_p2: T,
    /// d into_1 / dx_r (kg/s per unit opening).
    pub d_into_1_d_xr: T,
    /// d out_of_2 / dx_r (kg/s per unit opening).
    pub d_out_of_2_d_xr: T,
    /// d from_supply / dx_r (kg/s per unit opening).
    pub d_supply_d_xr: T,
}

blend_fields!(ChamberFlows {
    into_1,
    out_of_2,
    from_supply,
    d_into_1_d_p1,
    d_out_of_2_d_p2,
    d_supply_d_p1,
    d_supply_d_p2,
    d_into_1_d_xr,
    d_out_of_2_d_xr,
    d_supply_d_xr,
});

/// One proportional 5/3 valve with its constants derived once per run:
/// C rho0 of each path (kg/(s Pa)), the flow law, and the spool's dead
/// band and 1 / (u_max - u_db).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveLaw<T = f64> {
    c14_rho: T,
    c45_rho: T,
    c23_rho: T,
    c12_rho: T,
    flow: FlowLaw<T>,
    dead_band: T,
    span: T,
    inv_span: T,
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

    /// The laws of `parts`, one per lane.
    #[inline(always)]
    pub(crate) fn lanes<const L: usize>(s: Simd<L>, parts: &[&Self; L]) -> ValveLaw<Lanes<L>> {
        ValveLaw {
            c14_rho: gather(s, parts, |p| p.c14_rho),
            c45_rho: gather(s, parts, |p| p.c45_rho),
            c23_rho: gather(s, parts, |p| p.c23_rho),
            c12_rho: gather(s, parts, |p| p.c12_rho),
            flow: FlowLaw::lanes(s, &parts.map(|p| &p.flow)),
            dead_band: gather(s, parts, |p| p.dead_band),
            span: gather(s, parts, |p| p.span),
            inv_span: gather(s, parts, |p| p.inv_span),
        }
    }
}

impl<T: Real> ValveLaw<T> {
    /// R3: commanded spool opening x_r in [-1, 1] from the coil voltage u
    /// (V), with its derivative d x_r / d u (1/V). Zero inside the dead
    /// band, then linear to full opening at u_max.
    #[inline(always)]
    pub fn spool_opening(&self, u: T) -> (T, T) {
        let (mag, zero) = (u.abs() - self.dead_band, u.splat(0.0));
        branch!(
            T,
            mag.le(zero),
            (zero, zero),
            branch!(
                T,
                mag.ge(self.span),
                (u.signum(), zero),
                (u.signum() * mag * self.inv_span, self.inv_span),
            ),
        )
    }

    /// R2: the 5/3 valve connects chamber 1 to supply and chamber 2 to
    /// exhaust for x_r > 0, the reverse for x_r < 0; never both sides at
    /// once. Pressures in Pa absolute.
    ///
    /// The scalar path branches on the sign of x_r; the lanes select
    /// chamber 1's path (1-4 or 4-5) and chamber 2's (2-3 or 1-2) by it,
    /// so one flow of each is formed.
    #[inline(always)]
    pub fn chamber_flows(&self, xr: T, p1: T, p2: T, p_supply: T, p_atm: T) -> ChamberFlows<T> {
        let zero = xr.splat(0.0);
        let (pos, neg) = (xr.gt(zero), xr.lt(zero));
        let law = &self.flow;
        match (T::one_side(pos), T::one_side(neg)) {
            (Some(true), _) => {
                let q14 = law.signed(self.c14_rho, p_supply, p1);
                let q23 = law.signed(self.c23_rho, p2, p_atm);
                return Self::opening(xr, q14, q23);
            }
            (_, Some(true)) => {
                let q45 = law.signed(self.c45_rho, p1, p_atm);
                let q12 = law.signed(self.c12_rho, p_supply, p2);
                return Self::closing(xr, q45, q12);
            }
            _ => {}
        }
        branch!(
            T,
            pos.or(neg),
            {
                let sel = |a, b| T::select(pos, a, b);
                let qa = law.signed(
                    sel(self.c14_rho, self.c45_rho),
                    sel(p_supply, p1),
                    sel(p1, p_atm),
                );
                let qb = law.signed(
                    sel(self.c23_rho, self.c12_rho),
                    sel(p2, p_supply),
                    sel(p_atm, p2),
                );
                branch!(T, pos, Self::opening(xr, qa, qb), Self::closing(xr, qa, qb))
            },
            ChamberFlows {
                into_1: zero,
                out_of_2: zero,
                from_supply: zero,
                d_into_1_d_p1: zero,
                d_out_of_2_d_p2: zero,
                d_supply_d_p1: zero,
                d_supply_d_p2: zero,
                d_into_1_d_xr: zero,
                d_out_of_2_d_xr: zero,
                d_supply_d_xr: zero,
            },
        )
    }

    /// x_r > 0: chamber 1 from the supply (q14), chamber 2 to exhaust (q23).
    #[inline(always)]
    fn opening(xr: T, q14: Flow<T>, q23: Flow<T>) -> ChamberFlows<T> {
        ChamberFlows {
            into_1: xr * q14.q,
            out_of_2: xr * q23.q,
            from_supply: xr * q14.q,
            d_into_1_d_p1: xr * q14.d_second,
            d_out_of_2_d_p2: xr * q23.d_first,
            d_supply_d_p1: xr * q14.d_second,
            d_supply_d_p2: xr.splat(0.0),
            d_into_1_d_xr: q14.q,
            d_out_of_2_d_xr: q23.q,
            d_supply_d_xr: q14.q,
        }
    }

    /// x_r < 0: chamber 1 to exhaust (q45), chamber 2 from the supply (q12).
    #[inline(always)]
    fn closing(xr: T, q45: Flow<T>, q12: Flow<T>) -> ChamberFlows<T> {
        let xm = -xr;
        ChamberFlows {
            into_1: -xm * q45.q,
            out_of_2: -xm * q12.q,
            from_supply: xm * q12.q,
            d_into_1_d_p1: -xm * q45.d_first,
            d_out_of_2_d_p2: -xm * q12.d_second,
            d_supply_d_p1: xr.splat(0.0),
            d_supply_d_p2: xm * q12.d_second,
            // d/dxr of (-xm q) with xm = -xr is +q.
            d_into_1_d_xr: q45.q,
            d_out_of_2_d_xr: q12.q,
            d_supply_d_xr: -q12.q,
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
