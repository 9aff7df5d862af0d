//! Step-response metrics of one run (MODEL.md section 9, reading R8),
//! computed on the integrator's dense output, never only at step points.

use crate::model::idx;
use crate::ode::DenseStep;
use crate::params::BandCentre;
use serde::{Deserialize, Serialize};

/// Sub-intervals per step scanned for band crossings and extrema. The
/// interpolant is a polynomial of degree <= 4 in each step, so it has at
/// most 4 crossings of a level; 16 samples separate them in practice, and
/// every bracketed crossing is then located by bisection to round-off.
const SAMPLES_PER_STEP: usize = 16;

/// What the metrics are measured against.
#[derive(Debug, Clone, Copy)]
pub struct MetricSpec {
    /// Setpoint r of the total position (m).
    pub target: f64,
    /// Axis references r_a, r_b (m).
    pub target_a: f64,
    pub target_b: f64,
    /// Settling band eps (fraction of the step).
    pub band: f64,
    pub band_centre: BandCentre,
    pub t_end: f64,
}

/// Metrics of one step response. SI units; pressures absolute.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Settling time (s); None unless `settled`.
    pub settling_time: Option<f64>,
    /// What the settling formula gives even when not settled (s).
    pub settling_time_raw: Option<f64>,
    pub settled: bool,
    /// max |x - x(0)| reached 10 % of |r - x(0)| (R8), for x, x_a and x_b.
    pub moved: bool,
    pub moved_a: bool,
    pub moved_b: bool,
    /// Overshoot of x beyond y_final, % of the step; None unless moved.
    pub overshoot_pct: Option<f64>,
    pub overshoot_pct_raw: Option<f64>,
    /// 10-90 % rise time of x towards y_final (s); None unless moved.
    pub rise_time: Option<f64>,
    pub rise_time_raw: Option<f64>,
    /// r - y_final (m).
    pub steady_state_error: f64,
    /// y_final = x(t_end) (m).
    pub y_final: f64,
    pub y_final_a: f64,
    pub y_final_b: f64,
    /// Peak chamber pressures over the run (Pa absolute).
    pub peak_p_a1: f64,
    pub peak_p_a2: f64,
    pub peak_p_b1: f64,
    pub peak_p_b2: f64,
    /// Air drawn from each supply over the run (kg).
    pub air_kg_a: f64,
    pub air_kg_b: f64,
}

/// Total position x = x_a + x_b of a step at time t.
#[inline]
fn position<const N: usize>(s: &DenseStep<N>, t: f64) -> f64 {
    s.eval_component(idx::X_A, t) + s.eval_component(idx::X_B, t)
}

/// A scalar signal of the state: the sum of some components (x = x_a + x_b,
/// or one component).
#[derive(Clone, Copy)]
struct Signal<'a>(&'a [usize]);

impl Signal<'_> {
    #[inline]
    fn at<const N: usize>(self, s: &DenseStep<N>, t: f64) -> f64 {
        self.0.iter().map(|&i| s.eval_component(i, t)).sum()
    }
    #[inline]
    fn start<const N: usize>(self, s: &DenseStep<N>) -> f64 {
        self.0.iter().map(|&i| s.y0()[i]).sum()
    }
    #[inline]
    fn end<const N: usize>(self, s: &DenseStep<N>) -> f64 {
        self.0.iter().map(|&i| s.y1()[i]).sum()
    }
    #[inline]
    fn slope<const N: usize>(self, s: &DenseStep<N>, t: f64) -> f64 {
        self.0.iter().map(|&i| s.derivative_component(i, t)).sum()
    }
    /// Whether the signal may have an interior extremum in the step: its
    /// slope changes sign (or vanishes) between the ends. Only such steps,
    /// and steps whose ends straddle a level, are scanned inside, so most
    /// steps cost two slope evaluations instead of a full scan.
    #[inline]
    fn may_turn<const N: usize>(self, s: &DenseStep<N>) -> bool {
        self.slope(s, s.t0()) * self.slope(s, s.t1()) <= 0.0
    }
}

const X: Signal<'static> = Signal(&[idx::X_A, idx::X_B]);

/// Sample k of 0..=SAMPLES_PER_STEP in one step, both ends exact.
#[inline]
fn sample_time<const N: usize>(s: &DenseStep<N>, k: usize) -> f64 {
    if k == SAMPLES_PER_STEP {
        s.t1()
    } else {
        s.t0() + s.h() * k as f64 / SAMPLES_PER_STEP as f64
    }
}

/// Bisection for a root of g on [a, b] with g(a), g(b) of opposite signs
/// (or zero): to the last representable time.
fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut ga = g(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let gm = g(m);
        if (gm <= 0.0) == (ga <= 0.0) {
            a = m;
            ga = gm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Earliest t with x(t) crossing `level` (moving from `y0` towards it).
fn first_crossing<const N: usize>(steps: &[DenseStep<N>], level: f64, dir: f64) -> Option<f64> {
    for s in steps {
        if dir * (X.start(s) - level) >= 0.0 {
            return Some(s.t0());
        }
        if dir * (X.end(s) - level) < 0.0 && !X.may_turn(s) {
            continue; // monotone and short of the level throughout
        }
        let g = |t: f64| dir * (position(s, t) - level);
        let mut prev = s.t0();
        for k in 1..=SAMPLES_PER_STEP {
            let t = sample_time(s, k);
            if g(t) >= 0.0 {
                return Some(bisect(g, prev, t));
            }
            prev = t;
        }
    }
    None
}

/// Last time at which |x - centre| leaves the band; the start if it never
/// does.
fn last_band_exit<const N: usize>(steps: &[DenseStep<N>], centre: f64, band: f64) -> f64 {
    for s in steps.iter().rev() {
        if (X.end(s) - centre).abs() - band > 0.0 {
            return s.t1();
        }
        // Inside at the end: it can have been outside earlier in this step
        // only if it starts outside or turns inside the step.
        if (X.start(s) - centre).abs() - band <= 0.0 && !X.may_turn(s) {
            continue;
        }
        let outside = |t: f64| (position(s, t) - centre).abs() - band;
        for k in (0..SAMPLES_PER_STEP).rev() {
            let t = sample_time(s, k);
            if outside(t) > 0.0 {
                return bisect(outside, t, sample_time(s, k + 1));
            }
        }
    }
    steps.first().map_or(0.0, |s| s.t0())
}

/// Smallest and largest value of a signal over the run: step ends, a scan
/// of the steps where it may turn, and golden-section refinement of the
/// best interior sample.
fn run_range<const N: usize>(steps: &[DenseStep<N>], sig: Signal) -> (f64, f64) {
    // (value, step index, time, interior?) of the extremes found so far.
    let mut lo = (f64::INFINITY, 0usize, 0.0f64, false);
    let mut hi = (f64::NEG_INFINITY, 0usize, 0.0f64, false);
    let mut see = |v: f64, i: usize, t: f64, inner: bool| {
        if v < lo.0 {
            lo = (v, i, t, inner);
        }
        if v > hi.0 {
            hi = (v, i, t, inner);
        }
    };
    for (i, s) in steps.iter().enumerate() {
        see(sig.start(s), i, s.t0(), false);
        see(sig.end(s), i, s.t1(), false);
        if sig.may_turn(s) {
            for k in 1..SAMPLES_PER_STEP {
                let t = sample_time(s, k);
                see(sig.at(s, t), i, t, true);
            }
        }
    }
    let refine = |(v, i, t, inner): (f64, usize, f64, bool), sign: f64| -> f64 {
        let Some(s) = steps.get(i).filter(|_| inner) else {
            return v;
        };
        let dt = s.h() / SAMPLES_PER_STEP as f64;
        let f = |t: f64| sign * sig.at(s, t);
        let (mut a, mut b) = ((t - dt).max(s.t0()), (t + dt).min(s.t1()));
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let (c, d) = (b - phi * (b - a), a + phi * (b - a));
            if f(c) > f(d) {
                b = d;
            } else {
                a = c;
            }
        }
        sign * (sign * v).max(f(0.5 * (a + b)))
    };
    (refine(lo, -1.0), refine(hi, 1.0))
}

/// Computes every metric from the accepted steps of a run.
///
/// `steps` must cover [0, t_end] in order (the integrator's observer
/// output); None when there is no step at all.
pub fn compute<const N: usize>(steps: &[DenseStep<N>], spec: &MetricSpec) -> Option<Metrics> {
    let (first, last) = (steps.first()?, steps.last()?);
    let y_start = first.y0();
    let y_end = last.y1();
    let y0 = y_start[idx::X_A] + y_start[idx::X_B];
    let y_final = y_end[idx::X_A] + y_end[idx::X_B];

    let reach = |sig: Signal, start: f64| {
        let (lo, hi) = run_range(steps, sig);
        (hi - start).abs().max((lo - start).abs())
    };
    let (x_lo, x_hi) = run_range(steps, X);
    let reach_x = (x_hi - y0).abs().max((x_lo - y0).abs());
    let moved = reach_x >= 0.1 * (spec.target - y0).abs() && reach_x > 0.0;
    let moved_a = reach(Signal(&[idx::X_A]), y_start[idx::X_A])
        >= 0.1 * (spec.target_a - y_start[idx::X_A]).abs();
    let moved_b = reach(Signal(&[idx::X_B]), y_start[idx::X_B])
        >= 0.1 * (spec.target_b - y_start[idx::X_B]).abs();

    let (centre, band) = match spec.band_centre {
        BandCentre::Final => (y_final, spec.band * (y_final - y0).abs()),
        BandCentre::Setpoint => (spec.target, spec.band * (spec.target - y0).abs()),
    };
    let settling_raw = last_band_exit(steps, centre, band);
    let settled = moved && settling_raw <= 0.9 * spec.t_end;

    let step = y_final - y0;
    let dir = if step >= 0.0 { 1.0 } else { -1.0 };
    let (overshoot_raw, rise_raw) = if step != 0.0 {
        let peak = if dir > 0.0 {
            x_hi - y_final
        } else {
            y_final - x_lo
        };
        let overshoot = (100.0 * peak / step.abs()).max(0.0);
        let t10 = first_crossing(steps, y0 + 0.1 * step, dir);
        let t90 = first_crossing(steps, y0 + 0.9 * step, dir);
        let rise = match (t10, t90) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        (Some(overshoot), rise)
    } else {
        (None, None)
    };
    let peak = |i: usize| run_range(steps, Signal(&[i])).1;

    Some(Metrics {
        settling_time: settled.then_some(settling_raw),
        settling_time_raw: Some(settling_raw),
        settled,
        moved,
        moved_a,
        moved_b,
        overshoot_pct: if moved { overshoot_raw } else { None },
        overshoot_pct_raw: overshoot_raw,
        rise_time: if moved { rise_raw } else { None },
        rise_time_raw: rise_raw,
        steady_state_error: spec.target - y_final,
        y_final,
        y_final_a: y_end[idx::X_A],
        y_final_b: y_end[idx::X_B],
        peak_p_a1: peak(idx::P_A1),
        peak_p_a2: peak(idx::P_A2),
        peak_p_b1: peak(idx::P_B1),
        peak_p_b2: peak(idx::P_B2),
        air_kg_a: y_end[idx::AIR_A],
        air_kg_b: y_end[idx::AIR_B],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{integrate, Method, OdeSystem, SolverOptions};
    use nalgebra::{SMatrix, SVector};
    use std::ops::ControlFlow;

    /// x_a'' + 2 zeta w x_a' + w^2 (x_a - 1) = 0: an underdamped step
    /// response with a closed form, in the model's state layout.
    struct SecondOrder {
        zeta: f64,
        w: f64,
    }

    impl SecondOrder {
        fn exact(&self, t: f64) -> f64 {
            let wd = self.w * (1.0 - self.zeta * self.zeta).sqrt();
            let phi = (self.zeta / (1.0 - self.zeta * self.zeta).sqrt()).atan();
            1.0 - (-self.zeta * self.w * t).exp() * (wd * t - phi).cos() / phi.cos()
        }
    }

    impl OdeSystem<10> for SecondOrder {
        fn rhs(&self, _t: f64, y: &SVector<f64, 10>) -> SVector<f64, 10> {
            let mut d = SVector::zeros();
            d[idx::X_A] = y[idx::V_A];
            d[idx::V_A] =
                -2.0 * self.zeta * self.w * y[idx::V_A] - self.w * self.w * (y[idx::X_A] - 1.0);
            d
        }
        fn jacobian(&self, _t: f64, _y: &SVector<f64, 10>) -> SMatrix<f64, 10, 10> {
            let mut j = SMatrix::zeros();
            j[(idx::X_A, idx::V_A)] = 1.0;
            j[(idx::V_A, idx::V_A)] = -2.0 * self.zeta * self.w;
            j[(idx::V_A, idx::X_A)] = -self.w * self.w;
            j
        }
    }

    /// Bisection on the closed form for g(t) = 0 in [a, b].
    fn root(g: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        bisect(g, a, b)
    }

    #[test]
    fn metrics_of_an_underdamped_response_match_the_closed_form() {
        let sys = SecondOrder { zeta: 0.3, w: 8.0 };
        let t_end = 5.0;
        let opts = SolverOptions::uniform(1e-11, 1e-13);
        let mut steps = Vec::new();
        integrate(
            Method::Rodas4,
            &sys,
            0.0,
            SVector::zeros(),
            t_end,
            &opts,
            |s| {
                steps.push(*s);
                ControlFlow::Continue(())
            },
        )
        .expect("integration");
        let spec = MetricSpec {
            target: 1.0,
            target_a: 1.0,
            target_b: 0.0,
            band: 0.02,
            band_centre: BandCentre::Final,
            t_end,
        };
        let m = compute(&steps, &spec).expect("metrics");
        let yf = sys.exact(t_end);
        assert!((m.y_final - yf).abs() < 1e-9);
        // Settling: the last time |x - yf| = 0.02 yf, found on a fine scan
        // of the closed form and refined by bisection.
        let band = 0.02 * yf;
        let out = |t: f64| (sys.exact(t) - yf).abs() - band;
        let n = 200_000;
        let k = (0..n)
            .rev()
            .find(|&k| out(t_end * k as f64 / n as f64) > 0.0)
            .expect("leaves the band");
        let ts = root(
            out,
            t_end * k as f64 / n as f64,
            t_end * (k + 1) as f64 / n as f64,
        );
        assert!(
            (m.settling_time.expect("settled") - ts).abs() < 1e-8,
            "{:?} vs {ts}",
            m.settling_time
        );
        // Overshoot: first peak at pi / w_d.
        let wd = sys.w * (1.0f64 - 0.09).sqrt();
        let peak = sys.exact(std::f64::consts::PI / wd);
        assert!((m.overshoot_pct.unwrap() - 100.0 * (peak - yf) / yf).abs() < 1e-7);
        // Rise time 10-90 % of yf, on the monotone first rise.
        let t10 = root(|t| sys.exact(t) - 0.1 * yf, 0.0, std::f64::consts::PI / wd);
        let t90 = root(|t| sys.exact(t) - 0.9 * yf, 0.0, std::f64::consts::PI / wd);
        assert!((m.rise_time.unwrap() - (t90 - t10)).abs() < 1e-8);
        assert!(m.moved && m.moved_a && m.settled);
    }
}
