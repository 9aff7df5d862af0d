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

/// Sample k of 0..=SAMPLES_PER_STEP in one step, both ends exact.
#[inline]
fn sample_time<const N: usize>(s: &DenseStep<N>, k: usize) -> f64 {
    if k == SAMPLES_PER_STEP {
        s.t1()
    } else {
        s.t0() + s.h() * k as f64 / SAMPLES_PER_STEP as f64
    }
}

/// Sample times of one step, both ends included.
fn sample_times<const N: usize>(s: &DenseStep<N>) -> impl Iterator<Item = f64> + '_ {
    (0..=SAMPLES_PER_STEP).map(move |k| sample_time(s, k))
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
        let g = |t: f64| dir * (position(s, t) - level);
        let mut prev: Option<(f64, f64)> = None;
        for t in sample_times(s) {
            let gt = g(t);
            if gt >= 0.0 {
                return Some(match prev {
                    Some((tp, _)) => bisect(g, tp, t),
                    None => t,
                });
            }
            prev = Some((t, gt));
        }
    }
    None
}

/// Last time at which |x - centre| leaves the band; 0 if it never does.
fn last_band_exit<const N: usize>(steps: &[DenseStep<N>], centre: f64, band: f64) -> f64 {
    let outside = |s: &DenseStep<N>, t: f64| (position(s, t) - centre).abs() - band;
    for s in steps.iter().rev() {
        for k in (0..=SAMPLES_PER_STEP).rev() {
            let t = sample_time(s, k);
            if outside(s, t) > 0.0 {
                // Inside from the next sample on: locate the exit between.
                return if k < SAMPLES_PER_STEP {
                    bisect(|tt| outside(s, tt), t, sample_time(s, k + 1))
                } else {
                    t
                };
            }
        }
    }
    steps.first().map_or(0.0, |s| s.t0())
}

/// Largest value of f over the run, sampled and then refined by golden
/// section around the best sample.
fn run_max<const N: usize>(steps: &[DenseStep<N>], f: impl Fn(&DenseStep<N>, f64) -> f64) -> f64 {
    let mut best = (f64::NEG_INFINITY, 0usize, 0.0f64);
    for (i, s) in steps.iter().enumerate() {
        for t in sample_times(s) {
            let v = f(s, t);
            if v > best.0 {
                best = (v, i, t);
            }
        }
    }
    let Some(s) = steps.get(best.1) else {
        return best.0;
    };
    let dt = s.h() / SAMPLES_PER_STEP as f64;
    let (mut a, mut b) = ((best.2 - dt).max(s.t0()), (best.2 + dt).min(s.t1()));
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - phi * (b - a), a + phi * (b - a));
        if f(s, c) > f(s, d) {
            b = d;
        } else {
            a = c;
        }
    }
    best.0.max(f(s, 0.5 * (a + b)))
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

    let reach =
        |i: usize, start: f64| run_max(steps, |s, t| (s.eval_component(i, t) - start).abs());
    let reach_x = run_max(steps, |s, t| (position(s, t) - y0).abs());
    let moved = reach_x >= 0.1 * (spec.target - y0).abs() && reach_x > 0.0;
    let moved_a =
        reach(idx::X_A, y_start[idx::X_A]) >= 0.1 * (spec.target_a - y_start[idx::X_A]).abs();
    let moved_b =
        reach(idx::X_B, y_start[idx::X_B]) >= 0.1 * (spec.target_b - y_start[idx::X_B]).abs();

    let (centre, band) = match spec.band_centre {
        BandCentre::Final => (y_final, spec.band * (y_final - y0).abs()),
        BandCentre::Setpoint => (spec.target, spec.band * (spec.target - y0).abs()),
    };
    let settling_raw = last_band_exit(steps, centre, band);
    let settled = moved && settling_raw <= 0.9 * spec.t_end;

    let step = y_final - y0;
    let dir = if step >= 0.0 { 1.0 } else { -1.0 };
    let (overshoot_raw, rise_raw) = if step != 0.0 {
        let peak = run_max(steps, |s, t| dir * (position(s, t) - y_final));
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
    let peak = |i: usize| run_max(steps, |s, t| s.eval_component(i, t));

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
