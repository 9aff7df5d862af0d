//! Step-response metrics of one run (MODEL.md section 9, reading R8),
//! computed on the integrator's dense output, never only at step points.
//!
//! A [`MetricsTracker`] takes the accepted steps one at a time, as the
//! integrator produces them: the extremes (reach, overshoot, peak
//! pressures) are tracked on the fly, and only the position components of
//! each step are kept (120 bytes instead of the whole state's 504), for the
//! quantities that need the final value first (settling and rise times).

use crate::model::{axis_idx, idx};
use crate::ode::{for_each_common_interval, DenseStep};
use crate::params::BandCentre;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

mod axis_steps;
mod range;
mod signal;
mod x_step;

pub use axis_steps::{AxisSteps, ByForm};
use range::RangeTracker;
use signal::{bisect, sample_time, Signal, SAMPLES_PER_STEP};
pub use x_step::merged_step;
use x_step::{LastEnd, XStep, X_KEPT};

/// What the metrics are measured against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSpec {
    /// Setpoint r of the total position (m).
    pub target: f64,
    /// Reference r_a of axis A (m).
    pub target_a: f64,
    /// Reference r_b of axis B (m).
    pub target_b: f64,
    /// Settling band eps (fraction of the step).
    pub band: f64,
    /// Where the band is centred: y_final or the setpoint.
    pub band_centre: BandCentre,
    /// Horizon (s); a run settles only before 0.9 t_end.
    pub t_end: f64,
}

/// Metrics of one step response. SI units; pressures absolute.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Settling time (s); None unless `settled`.
    pub settling_time: Option<f64>,
    /// What the settling formula gives even when not settled (s).
    pub settling_time_raw: Option<f64>,
    /// Moved, and left the band for the last time before 0.9 t_end (R8).
    pub settled: bool,
    /// max |x - x(0)| reached 10 % of |r - x(0)| (R8).
    pub moved: bool,
    /// The same for x_a against r_a.
    pub moved_a: bool,
    /// The same for x_b against r_b.
    pub moved_b: bool,
    /// Overshoot of x beyond y_final, % of the step; None unless moved.
    pub overshoot_pct: Option<f64>,
    /// The overshoot even when not moved (%); None for a zero step.
    pub overshoot_pct_raw: Option<f64>,
    /// 10-90 % rise time of x towards y_final (s); None unless moved.
    pub rise_time: Option<f64>,
    /// The rise time even when not moved (s); None if a level is not crossed.
    pub rise_time_raw: Option<f64>,
    /// r - y_final (m).
    pub steady_state_error: f64,
    /// y_final = x(t_end) (m).
    pub y_final: f64,
    /// x_a(t_end) (m).
    pub y_final_a: f64,
    /// x_b(t_end) (m).
    pub y_final_b: f64,
    /// Peak pressure of A's cap-side chamber over the run (Pa absolute).
    pub peak_p_a1: f64,
    /// Peak pressure of A's rod-side chamber (Pa absolute).
    pub peak_p_a2: f64,
    /// Peak pressure of B's cap-side chamber (Pa absolute).
    pub peak_p_b1: f64,
    /// Peak pressure of B's rod-side chamber (Pa absolute).
    pub peak_p_b2: f64,
    /// Air drawn from A's supply over the run (kg).
    pub air_kg_a: f64,
    /// Air drawn from B's supply over the run (kg).
    pub air_kg_b: f64,
}

/// x = x_a + x_b in the joint model's state.
const X: Signal = Signal::Sum(idx::X_A, idx::X_B);

/// The kept position components of a step: x_a, x_b in that order.
type PositionStep = DenseStep<2>;

/// Where x first reaches `level` in step `x`, moving in direction `dir`
/// (its start if it is there already); None if it stays short of it.
#[inline]
fn crossing_in_step(x: &mut XStep, level: f64, dir: f64) -> Option<f64> {
    if dir * (x.start - level) >= 0.0 {
        return Some(x.t0);
    }
    if dir * (x.end - level) < 0.0 && !x.turns {
        return None; // monotone and short of the level throughout
    }
    let s = x.step();
    let g = |t: f64| dir * (X_KEPT.at(s, t) - level);
    let mut prev = s.t0();
    for k in 1..=SAMPLES_PER_STEP {
        let t = sample_time(s, k);
        if g(t) >= 0.0 {
            return Some(bisect(g, prev, t));
        }
        prev = t;
    }
    None
}

/// Earliest t with x(t) crossing `level` (moving from `y0` towards it).
fn first_crossing(steps: &[PositionStep], level: f64, dir: f64) -> Option<f64> {
    steps
        .iter()
        .find_map(|s| crossing_in_step(&mut XStep::of_step(s), level, dir))
}

/// The last time in step `x` at which |x - centre| leaves the band, if it
/// is outside anywhere in the step.
#[inline]
fn exit_in_step(x: &mut XStep, centre: f64, band: f64) -> Option<f64> {
    if (x.end - centre).abs() - band > 0.0 {
        return Some(x.t1);
    }
    // Inside at the end: it can have been outside earlier in this step
    // only if it starts outside or turns inside the step.
    if (x.start - centre).abs() - band <= 0.0 && !x.turns {
        return None;
    }
    let s = x.step();
    let outside = |t: f64| (X_KEPT.at(s, t) - centre).abs() - band;
    for k in (0..SAMPLES_PER_STEP).rev() {
        let t = sample_time(s, k);
        if outside(t) > 0.0 {
            return Some(bisect(outside, t, sample_time(s, k + 1)));
        }
    }
    None
}

/// Last time at which |x - centre| leaves the band; the start if it never
/// does.
fn last_band_exit(steps: &[PositionStep], centre: f64, band: f64) -> f64 {
    steps
        .iter()
        .rev()
        .find_map(|s| exit_in_step(&mut XStep::of_step(s), centre, band))
        .unwrap_or_else(|| steps.first().map_or(0.0, |s| s.t0()))
}

/// Signals whose ranges the metrics need: x, x_a, x_b, then the pressures.
const TRACKED: [Signal; 7] = [
    X,
    Signal::One(idx::X_A),
    Signal::One(idx::X_B),
    Signal::One(idx::P_A1),
    Signal::One(idx::P_A2),
    Signal::One(idx::P_B1),
    Signal::One(idx::P_B2),
];

/// Most accepted steps whose positions a run keeps for the settling and
/// rise times: 2^16, i.e. at most 7.5 MiB for the joint model's (x_a, x_b)
/// steps (120 bytes each) and 3 MiB for one axis's x steps (48 bytes
/// each, chained: [`AxisSteps`]). A run with more steps drops them and finds those times in a
/// second pass over the same (deterministic) steps, once y_final is known:
/// memory then does not grow with the step count.
pub const POSITION_CAP: usize = 1 << 16;

/// Steps a [`Kept`] makes room for at its first step.
const FIRST_CAPACITY: usize = 256;

/// The steps kept so far, or none once more than `cap` arrived.
#[derive(Debug, Clone)]
struct Kept<T> {
    steps: Vec<T>,
    cap: usize,
    dropped: bool,
}

impl<T> Kept<T> {
    fn new(cap: usize) -> Self {
        Kept {
            steps: Vec::new(),
            cap,
            dropped: false,
        }
    }

    fn push(&mut self, s: T) {
        if self.dropped {
            return;
        }
        if self.steps.len() >= self.cap {
            self.dropped = true;
            self.steps = Vec::new();
            return;
        }
        if self.steps.capacity() == 0 {
            // Past the smallest doublings at once: a default run's axis A
            // takes ~500 steps, B ~50.
            self.steps.reserve(FIRST_CAPACITY.min(self.cap));
        }
        self.steps.push(s);
    }

    /// Every step, unless they were dropped.
    fn into_steps(self) -> Option<Vec<T>> {
        (!self.dropped).then_some(self.steps)
    }
}

/// Computes the metrics of a run from its accepted steps, given one at a
/// time in order.
pub struct MetricsTracker<const N: usize> {
    ranges: [RangeTracker<N>; 7],
    positions: Kept<PositionStep>,
    y_start: Option<SVector<f64, N>>,
    y_end: SVector<f64, N>,
}

impl<const N: usize> Default for MetricsTracker<N> {
    fn default() -> Self {
        Self::with_position_cap(POSITION_CAP)
    }
}

impl<const N: usize> MetricsTracker<N> {
    /// A tracker that keeps the positions of at most `cap` steps (see
    /// [`POSITION_CAP`]).
    pub fn with_position_cap(cap: usize) -> Self {
        MetricsTracker {
            ranges: [0, 1, 2, 3, 4, 5, 6].map(|k| {
                // Only the peaks of the pressures are asked for.
                if k < 3 {
                    RangeTracker::new(TRACKED[k])
                } else {
                    RangeTracker::highest(TRACKED[k])
                }
            }),
            positions: Kept::new(cap),
            y_start: None,
            y_end: SVector::zeros(),
        }
    }

    /// Takes the next accepted step.
    pub fn observe(&mut self, s: &DenseStep<N>) {
        self.y_start.get_or_insert(*s.y0());
        self.y_end = *s.y1();
        for r in &mut self.ranges {
            r.observe(s);
        }
        self.positions.push(positions_of(s));
    }

    /// Every metric of the steps seen, which must cover [0, t_end] in
    /// order, or the second pass that finds the settling and rise times
    /// when the steps were too many to keep; None when there was no step.
    pub fn finish(self, spec: &MetricSpec) -> Option<Finished> {
        let y_start = self.y_start.as_ref()?;
        let y_end = &self.y_end;
        let [x, xa, xb, pa1, pa2, pb1, pb2] = self.ranges.map(|r| r.range());
        let summary = |x0, xf, air, x_range, p1: (f64, f64), p2: (f64, f64)| AxisSummary {
            x0,
            xf,
            air,
            x_range,
            peak_p1: p1.1,
            peak_p2: p2.1,
        };
        let a = summary(
            y_start[idx::X_A],
            y_end[idx::X_A],
            y_end[idx::AIR_A],
            xa,
            pa1,
            pa2,
        );
        let b = summary(
            y_start[idx::X_B],
            y_end[idx::X_B],
            y_end[idx::AIR_B],
            xb,
            pb1,
            pb2,
        );
        Some(match self.positions.into_steps() {
            Some(steps) => {
                let times = times_of_steps(&Levels::of(spec, &a, &b), &steps);
                Finished::Metrics(metrics_from(spec, &a, &b, x, &times))
            }
            None => Finished::Replay(Box::new(Replay::new(spec, a, b, XRange::Known(x)))),
        })
    }
}

/// The (x_a, x_b) components of a step of the joint model, as a run keeps
/// them (and as a second pass must give them to [`Replay::observe`]).
pub fn positions_of<const N: usize>(s: &DenseStep<N>) -> DenseStep<2> {
    s.project([idx::X_A, idx::X_B])
}

/// What [`MetricsTracker::finish`] and [`metrics_of_axes`] give: the
/// metrics, or a [`Replay`] to feed the run's steps a second time.
#[derive(Debug, Clone)]
pub enum Finished {
    /// Every metric, from one pass.
    Metrics(Metrics),
    /// Boxed: it is the rare route, and the larger.
    Replay(Box<Replay>),
}

/// What the settling and rise times are measured against, known once
/// y_final is: the band's centre and half width (m), and the 10 % and 90 %
/// levels of the step with its direction (None for no step).
#[derive(Debug, Clone, Copy)]
struct Levels {
    centre: f64,
    band: f64,
    rise: Option<(f64, f64, f64)>,
}

impl Levels {
    fn of(spec: &MetricSpec, a: &AxisSummary, b: &AxisSummary) -> Levels {
        let y0 = a.x0 + b.x0;
        let y_final = a.xf + b.xf;
        let (centre, band) = crate::settling_band(spec, y0, y_final);
        let step = y_final - y0;
        let dir = if step >= 0.0 { 1.0 } else { -1.0 };
        let rise = (step != 0.0).then_some((y0 + 0.1 * step, y0 + 0.9 * step, dir));
        Levels { centre, band, rise }
    }
}

/// The settling time as the formula gives it (s) and the 10 % and 90 %
/// crossing times (s).
#[derive(Debug, Clone, Copy)]
struct Times {
    settling_raw: f64,
    t10: Option<f64>,
    t90: Option<f64>,
}

/// The times from every step, kept.
fn times_of_steps(l: &Levels, steps: &[PositionStep]) -> Times {
    let crossing = |k: usize| {
        l.rise.and_then(|(l10, l90, dir)| {
            let level = if k == 0 { l10 } else { l90 };
            first_crossing(steps, level, dir)
        })
    };
    Times {
        settling_raw: last_band_exit(steps, l.centre, l.band),
        t10: crossing(0),
        t90: crossing(1),
    }
}

/// The range of x: known from the first pass, or tracked in the second.
#[derive(Debug, Clone, Copy)]
#[allow(clippy::large_enum_variant)] // one per run, on the stack
enum XRange {
    Known((f64, f64)),
    Tracking(RangeTracker<2>),
}

/// The second pass of a run whose steps were too many to keep: takes the
/// same (x_a, x_b) steps again, one at a time in order, and finds the last
/// band exit and the first 10 % and 90 % crossings on the fly, with the
/// per-step code of the one-pass route: the metrics are the same bits, in
/// memory that does not grow with the steps.
#[derive(Debug, Clone)]
pub struct Replay {
    spec: MetricSpec,
    a: AxisSummary,
    b: AxisSummary,
    levels: Levels,
    x: XRange,
    start: Option<f64>,
    last_exit: Option<f64>,
    t10: Option<f64>,
    t90: Option<f64>,
    last_ends: [LastEnd; 2],
}

impl Replay {
    fn new(spec: &MetricSpec, a: AxisSummary, b: AxisSummary, x: XRange) -> Replay {
        Replay {
            spec: *spec,
            levels: Levels::of(spec, &a, &b),
            a,
            b,
            x,
            start: None,
            last_exit: None,
            t10: None,
            t90: None,
            last_ends: Default::default(),
        }
    }

    /// Takes the run's next (x_a, x_b) step.
    pub fn observe(&mut self, s: &DenseStep<2>) {
        self.observe_x(&mut XStep::of_step(s));
    }

    /// Takes the run's next step of the common refinement of both axes'
    /// steps: the interval [s0, s1] of the axes' steps `sa`, `sb`, the
    /// same bits as [`Replay::observe`] of their [`merged_step`], which is
    /// formed only when a test looks inside the interval.
    pub fn observe_axes(&mut self, s0: f64, s1: f64, sa: &DenseStep<1>, sb: &DenseStep<1>) {
        let mut slot = None;
        let x = &mut XStep::of_axes(s0, s1, sa, sb, &mut slot, &mut self.last_ends);
        self.observe_x(x);
    }

    fn observe_x(&mut self, x: &mut XStep) {
        let l = self.levels;
        self.start.get_or_insert(x.t0);
        if let XRange::Tracking(r) = &mut self.x {
            r.observe_x(x);
        }
        if let Some(t) = exit_in_step(x, l.centre, l.band) {
            self.last_exit = Some(t);
        }
        if let Some((l10, l90, dir)) = l.rise {
            if self.t10.is_none() {
                self.t10 = crossing_in_step(x, l10, dir);
            }
            if self.t90.is_none() {
                self.t90 = crossing_in_step(x, l90, dir);
            }
        }
    }

    /// Every metric of the run.
    pub fn finish(self) -> Metrics {
        let times = Times {
            settling_raw: self.last_exit.or(self.start).unwrap_or(0.0),
            t10: self.t10,
            t90: self.t90,
        };
        let x = match self.x {
            XRange::Known(x) => x,
            XRange::Tracking(r) => r.range(),
        };
        metrics_from(&self.spec, &self.a, &self.b, x, &times)
    }
}

/// What the metrics need of one axis besides the total position x: start
/// and end position (m), air drawn (kg), range of x_c (m), peak chamber
/// pressures (Pa absolute).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisSummary {
    /// Position at t = 0 (m).
    pub x0: f64,
    /// Position at t_end (m).
    pub xf: f64,
    /// Air drawn from the supply (kg).
    pub air: f64,
    /// Smallest and largest position over the run (m).
    pub x_range: (f64, f64),
    /// Peak cap-side pressure (Pa absolute).
    pub peak_p1: f64,
    /// Peak rod-side pressure (Pa absolute).
    pub peak_p2: f64,
}

/// The metrics from both axes' summaries, the range of x = x_a + x_b and
/// the settling and crossing times.
fn metrics_from(
    spec: &MetricSpec,
    a: &AxisSummary,
    b: &AxisSummary,
    x: (f64, f64),
    times: &Times,
) -> Metrics {
    let y0 = a.x0 + b.x0;
    let y_final = a.xf + b.xf;
    let reach = |(lo, hi): (f64, f64), start: f64| (hi - start).abs().max((lo - start).abs());
    let (x_lo, x_hi) = x;
    let reach_x = reach(x, y0);
    let moved = reach_x >= 0.1 * (spec.target - y0).abs() && reach_x > 0.0;
    let moved_a = reach(a.x_range, a.x0) >= 0.1 * (spec.target_a - a.x0).abs();
    let moved_b = reach(b.x_range, b.x0) >= 0.1 * (spec.target_b - b.x0).abs();

    let settling_raw = times.settling_raw;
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
        let rise = match (times.t10, times.t90) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        (Some(overshoot), rise)
    } else {
        (None, None)
    };

    Metrics {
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
        y_final_a: a.xf,
        y_final_b: b.xf,
        peak_p_a1: a.peak_p1,
        peak_p_a2: a.peak_p2,
        peak_p_b1: b.peak_p1,
        peak_p_b2: b.peak_p2,
        air_kg_a: a.air,
        air_kg_b: b.air,
    }
}

/// The part of the metrics one axis integrated on its own determines,
/// tracked from its accepted steps (axis state layout
/// [`axis_idx`](crate::model::axis_idx)), and its position x_c over every
/// step, kept for the metrics of x = x_a + x_b.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisRecord {
    /// What the axis's own steps determine.
    pub summary: AxisSummary,
    /// x_c on each accepted step, in order, covering [0, t_end]; None when
    /// the axis took more than its tracker's position cap (or, never seen,
    /// a step did not continue the one before: see [`AxisSteps`]).
    pub positions: Option<AxisSteps>,
}

/// Builds an [`AxisRecord`] from one axis's accepted steps.
pub struct AxisTracker<const M: usize> {
    ranges: [RangeTracker<M>; 3],
    /// None once dropped (see [`AxisRecord::positions`]).
    positions: Option<AxisSteps>,
    cap: usize,
    x0: Option<f64>,
    /// x_c and the air drawn at the end of the last step (only these of
    /// its end state: copying all of it per step was 2 % of the lanes'
    /// time, a load that waited on the step's stores).
    end: (f64, f64),
}

impl<const M: usize> Default for AxisTracker<M> {
    fn default() -> Self {
        Self::with_position_cap(POSITION_CAP)
    }
}

impl<const M: usize> AxisTracker<M> {
    /// A tracker that keeps x_c of at most `cap` steps (see
    /// [`POSITION_CAP`]).
    pub fn with_position_cap(cap: usize) -> Self {
        AxisTracker {
            ranges: [
                RangeTracker::new(Signal::One(axis_idx::X)),
                // Only the peaks of the pressures are asked for.
                RangeTracker::highest(Signal::One(axis_idx::P1)),
                RangeTracker::highest(Signal::One(axis_idx::P2)),
            ],
            positions: Some(AxisSteps::new()),
            cap,
            x0: None,
            end: (0.0, 0.0),
        }
    }

    /// Takes the axis's next accepted step.
    pub fn observe(&mut self, s: &DenseStep<M>) {
        self.x0.get_or_insert(s.y0()[axis_idx::X]);
        let y1 = s.y1();
        self.end = (y1[axis_idx::X], y1[axis_idx::air(M)]);
        for r in &mut self.ranges {
            r.observe(s);
        }
        if let Some(p) = &mut self.positions {
            // Past the smallest doublings at the first step, as `Kept`.
            let first = FIRST_CAPACITY.min(self.cap);
            if p.len() >= self.cap || !p.push(&axis_position_of(s), first) {
                self.positions = None;
            }
        }
    }

    /// The record of the steps seen, its steps in an allocation of their
    /// exact size (for a record a sweep's axis cache may keep); None when
    /// there was no step.
    pub fn finish(self) -> Option<AxisRecord> {
        self.finish_with(AxisSteps::exact)
    }

    /// [`AxisTracker::finish`] for a record used once and dropped: its
    /// steps stay in the buffer they grew in (no copy).
    pub fn finish_transient(self) -> Option<AxisRecord> {
        self.finish_with(|p| p)
    }

    fn finish_with(self, steps: impl FnOnce(AxisSteps) -> AxisSteps) -> Option<AxisRecord> {
        let x0 = self.x0?;
        let [x_range, p1, p2] = self.ranges.map(|r| r.range());
        Some(AxisRecord {
            summary: AxisSummary {
                x0,
                xf: self.end.0,
                air: self.end.1,
                x_range,
                peak_p1: p1.1,
                peak_p2: p2.1,
            },
            positions: self.positions.map(steps),
        })
    }
}

/// The x_c component of a step of one axis, as an [`AxisTracker`] keeps it.
pub fn axis_position_of<const M: usize>(s: &DenseStep<M>) -> DenseStep<1> {
    s.project([axis_idx::X])
}

/// Every metric of a run whose two axes were integrated apart, from their
/// records: x = x_a + x_b on the common refinement of both step grids; or,
/// when an axis's steps were too many to keep, the [`Replay`] to feed the
/// merged steps of a second pass over both axes
/// ([`merged_step`] of their common refinement, in order).
///
/// y_final is known from the summaries before any step is merged, so the
/// merged steps are taken one at a time ([`Replay::observe`], the per-step
/// code of the joint path's one-pass route) and never stored.
pub fn metrics_of_axes(a: &AxisRecord, b: &AxisRecord, spec: &MetricSpec) -> Finished {
    use axis_steps::ByForm::{Packed, Plain};
    let x = XRange::Tracking(RangeTracker::new(X_KEPT));
    let mut replay = Replay::new(spec, a.summary, b.summary, x);
    let (Some(pa), Some(pb)) = (&a.positions, &b.positions) else {
        return Finished::Replay(Box::new(replay));
    };
    let observe =
        |s0, s1, sa: &DenseStep<1>, sb: &DenseStep<1>| replay.observe_axes(s0, s1, sa, sb);
    // Matched on the steps' forms: each pair is its own loop (see
    // `AxisSteps::by_form`).
    match (pa.by_form(), pb.by_form()) {
        (Plain(a), Plain(b)) => for_each_common_interval(a, b, observe),
        (Plain(a), Packed(b)) => for_each_common_interval(a, b, observe),
        (Packed(a), Plain(b)) => for_each_common_interval(a, b, observe),
        (Packed(a), Packed(b)) => for_each_common_interval(a, b, observe),
    }
    Finished::Metrics(replay.finish())
}

/// Computes every metric from the accepted steps of a run.
///
/// `steps` must cover [0, t_end] in order (the integrator's observer
/// output); None when there is no step at all.
pub fn compute<const N: usize>(steps: &[DenseStep<N>], spec: &MetricSpec) -> Option<Metrics> {
    let mut tracker = MetricsTracker::with_position_cap(usize::MAX);
    for s in steps {
        tracker.observe(s);
    }
    match tracker.finish(spec)? {
        Finished::Metrics(m) => Some(m),
        Finished::Replay(_) => None,
    }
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
