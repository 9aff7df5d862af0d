//! The coupled runs of a batch (MODEL.md section 7, the joint system of
//! both axes: 10 states, or 12 with the R3 spool lag) on the SIMD lanes,
//! each run's steps fed to the metrics tracker of the scalar joint path
//! (`simulate::run_n`), so that each result is the same bits as
//! [`simulate`](crate::simulate)'s. No reuse: a coupled run's axes are one
//! system.

use super::super::split::Clock;
use super::super::{joint_metrics, joint_problem, Run, SimulationError};
use crate::metrics::{MetricsTracker, POSITION_CAP};
use crate::model::{PneumaticModel, N_LAG, N_STATIC};
use crate::ode::{integrate_lanes, Isa, LaneProblem, Method};
use crate::params::Params;
use nalgebra::{Const, DimMin};

/// Whether coupled runs are faster on the lanes of `isa` (what
/// [`lanes_pay_off`](super::lanes_pay_off) asks for sweeps): on AVX2 only,
/// the one sweeps use where the CPU has it ([`Isa::preferred`]). On the
/// project's VM (helper, loaded, CPU time per moving design against the
/// scalar path in the same run, `lanes_cpu`) the joint system's
/// integration measured 1.32-1.34x faster on AVX2, 1.12-1.15x on AVX-512
/// and 1.03-1.06x on SSE2 since the lanes' block LU is one SIMD
/// instruction per operation (before: 1.11x, 0.98-1.01x, 0.96-0.98x; with
/// the metrics 1.0-1.08x, 0.89-1.00x, 0.94-1.03x, not re-measured): SSE2
/// and AVX-512 stay off until measured with the metrics, so that coupled
/// profiles never get slower.
pub fn joint_on_lanes(isa: Isa) -> bool {
    isa == Isa::Avx2
}

/// The joint runs of a batch, by state size.
pub(super) struct JointRuns<'p> {
    statics: Vec<Member<'p, N_STATIC>>,
    lags: Vec<Member<'p, N_LAG>>,
}

/// Where a run is among the [`JointRuns`]: state size and index.
#[derive(Clone, Copy)]
pub(super) enum JointSlot {
    Static(usize),
    Lag(usize),
}

/// One joint run: its parameters and built model.
struct Member<'p, const N: usize> {
    params: &'p Params,
    system: PneumaticModel<N>,
}

impl<'p> JointRuns<'p> {
    /// None yet.
    pub(super) fn new() -> Self {
        JointRuns {
            statics: Vec::new(),
            lags: Vec::new(),
        }
    }

    /// Takes `p` (valid, with a Rosenbrock method and no wall-clock budget)
    /// when its profile is coupled; None leaves it to the caller.
    pub(super) fn take(&mut self, p: &'p Params) -> Option<JointSlot> {
        if !p.resolved_options().coupled {
            return None;
        }
        if p.has_spool_lag() {
            let system = PneumaticModel::new(p).ok()?;
            self.lags.push(Member { params: p, system });
            Some(JointSlot::Lag(self.lags.len() - 1))
        } else {
            let system = PneumaticModel::new(p).ok()?;
            self.statics.push(Member { params: p, system });
            Some(JointSlot::Static(self.statics.len() - 1))
        }
    }

    /// Every run integrated on the lanes of `isa` (grouped by state size and
    /// method), its results to be taken by slot.
    pub(super) fn integrate(&self, isa: Isa) -> JointResults {
        JointResults {
            statics: integrate_all(&self.statics, isa),
            lags: integrate_all(&self.lags, isa),
        }
    }
}

/// The results of [`JointRuns::integrate`].
pub(super) struct JointResults {
    statics: Vec<Option<Result<Run, SimulationError>>>,
    lags: Vec<Option<Result<Run, SimulationError>>>,
}

impl JointResults {
    /// The result of the run at `slot` (once).
    pub(super) fn take(&mut self, slot: JointSlot) -> Result<Run, SimulationError> {
        let r = match slot {
            JointSlot::Static(i) => self.statics[i].take(),
            JointSlot::Lag(i) => self.lags[i].take(),
        };
        r.expect("each joint run's result is taken once")
    }
}

/// The results of `members`, in order, each method's runs together.
fn integrate_all<const N: usize>(
    members: &[Member<'_, N>],
    isa: Isa,
) -> Vec<Option<Result<Run, SimulationError>>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut out: Vec<Option<Result<Run, SimulationError>>> = Vec::new();
    out.resize_with(members.len(), || None);
    let mut groups: Vec<(Method, Vec<usize>)> = Vec::new();
    for (i, m) in members.iter().enumerate() {
        let method = m.params.simulation.method;
        match groups.iter_mut().find(|(k, _)| *k == method) {
            Some((_, group)) => group.push(i),
            None => groups.push((method, vec![i])),
        }
    }
    for (method, group) in groups {
        let results = integrate_group(method, &group, members, isa);
        for (i, r) in group.into_iter().zip(results) {
            out[i] = Some(r);
        }
    }
    out
}

/// The runs `group` of `members` (all with `method`) on the lanes, each
/// into its own tracker, then their metrics as the scalar path forms them.
fn integrate_group<const N: usize>(
    method: Method,
    group: &[usize],
    members: &[Member<'_, N>],
    isa: Isa,
) -> Vec<Result<Run, SimulationError>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let members: Vec<&Member<'_, N>> = group.iter().map(|&i| &members[i]).collect();
    let problems: Vec<LaneProblem<'_, N, PneumaticModel<N>>> = members
        .iter()
        .map(|m| joint_problem(&m.system, &m.params.simulation))
        .collect();
    let mut trackers: Vec<MetricsTracker<N>> = members
        .iter()
        .map(|_| MetricsTracker::with_position_cap(POSITION_CAP))
        .collect();
    let stats = integrate_lanes(method, isa, &problems, |i, s| trackers[i].observe(s))
        .expect("only Rosenbrock methods go on the lanes");
    stats
        .into_iter()
        .zip(trackers)
        .zip(members.iter().zip(&problems))
        .map(|((stats, tracker), (m, problem))| {
            let stats = stats?;
            let clock = Clock::start(&m.params.simulation);
            let metrics = joint_metrics(m.params, &m.system, &problem.options, clock, tracker)?;
            Ok(Run { metrics, stats })
        })
        .collect()
}
