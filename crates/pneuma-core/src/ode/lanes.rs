//! Lane-batched Rosenbrock integration: many independent problems of the
//! same size integrated side by side, one per SIMD lane.
//!
//! Each lane has its own t, h, step controller, step budget, accept or
//! reject and failure, exactly as a [`Solver`](super::Solver) has them (the
//! same functions decide); a lane whose problem ends takes the next problem
//! of the list. What runs across the lanes at once is the arithmetic of the
//! stages (the stage points, the right-hand sides' combinations, the
//! products with W⁻¹, y1 and the error estimate) and of the step end (the
//! error norms, the controllers' proposals, the interpolants' coefficients:
//! [`step_end`]), in structure-of-arrays form: operations on `[f64; L]`,
//! one AVX-512, AVX or SSE2 instruction each ([`simd`]), the instruction
//! set chosen at run time ([`Isa`]). W is inverted across the lanes when it
//! is small (an axis), or factorised across them when every lane's J is
//! one coupled block and quadratures (the joint model: [`block`]); any
//! other W is factorised lane by lane. The stages' right-hand sides go
//! through [`OdeSystem::rhs_lanes`] for a system with
//! [`OdeSystem::LANE_RATES`] (the axis: its rates in SIMD) on 4 or 8
//! lanes; otherwise they, and the step starts' f and Jacobian, are the
//! scalar functions, called lane by lane; so are the decisions (accept,
//! reject, fail, finish) and the accepted steps' records.
//!
//! Every lane performs the very operations of the scalar step, in the same
//! order (the scalar code is written component by component for this: see
//! `rosenbrock::stages` and `linear::apply_inverse`), and Rust never fuses
//! a multiply and an add by itself: the steps, and so the results, are the
//! same bits as [`integrate`](super::integrate)'s on every CPU.

use nalgebra::{Const, DimMin, SVector};

mod block;
mod real;
mod simd;
mod simd_more;
mod step_end;
use block::{BlockLayout, BlockLu, LayoutCache};
pub(crate) use real::{blend_fields, branch, rare};
pub use real::{gather, gather_mask, Blend, LaneMask, Lanes, Mask, Real};
pub use simd::Simd;
use step_end::{dense_coefficients, error_norms, PredictiveLanes};

use super::control::StepController;
use super::dense::{DenseStep, DENSE_TERMS};
use super::error::SolverError;
use super::method::{StepMethod, StepStart, Trial};
use super::options::{Method, SolverOptions, Stats};
use super::problem::{LaneCache, OdeSystem};
use super::rosenbrock::{
    stiffly_accurate, Rodas4, Rodas4p2, Rodas5p, Rosenbrock, RosenbrockScheme,
};
use super::solver::{
    check_budget, clip_to_end, failure_error, start, too_small, unusable, Failure, MAX_SINGULAR,
};
use super::tableau::RosenbrockTableau;

/// The SIMD instruction set the lanes run on (x86-64; elsewhere only
/// [`Isa::Sse2`], which then means the portable build of the same code).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// 512-bit vectors: 8 lanes.
    Avx512,
    /// 256-bit vectors: 4 lanes.
    Avx2,
    /// 128-bit vectors (every x86-64): 2 lanes.
    Sse2,
}

impl Isa {
    /// Every instruction set, widest first.
    pub const ALL: [Isa; 3] = [Isa::Avx512, Isa::Avx2, Isa::Sse2];

    /// The widest instruction set this CPU has.
    pub fn detect() -> Isa {
        Isa::ALL
            .into_iter()
            .find(|i| i.available())
            .unwrap_or(Isa::Sse2)
    }

    /// The one sweeps use: AVX2 where the CPU has it (measured faster than
    /// AVX-512's 8 lanes on this project's machine: their work arrays
    /// outgrow the registers), else SSE2.
    pub fn preferred() -> Isa {
        if Isa::Avx2.available() {
            Isa::Avx2
        } else {
            Isa::Sse2
        }
    }

    /// Whether this CPU has it.
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
                Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
                Isa::Sse2 => true,
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Isa::Sse2
        }
    }

    /// Problems integrated side by side.
    pub fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            Isa::Avx2 => 4,
            Isa::Sse2 => 2,
        }
    }

    /// Lower-case name ("avx512", "avx2", "sse2").
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Sse2 => "sse2",
        }
    }
}

/// One initial-value problem for the lanes: `system` from (t0, y0) to
/// `t_end` with `options`, as [`integrate`](super::integrate) takes them.
#[derive(Clone, Copy, Debug)]
pub struct LaneProblem<'a, const N: usize, S> {
    /// The system.
    pub system: &'a S,
    /// Start time.
    pub t0: f64,
    /// Initial state.
    pub y0: SVector<f64, N>,
    /// End time (≥ t0).
    pub t_end: f64,
    /// Tolerances and limits.
    pub options: SolverOptions<N>,
}

/// Integrates every problem with the Rosenbrock `method` on the lanes of
/// `isa` (the widest available one below it if the CPU lacks it), calling
/// `observe(problem index, step)` with each accepted step of each problem,
/// in order within a problem. Returns each problem's counters or error,
/// the same bits as [`integrate`](super::integrate) gives for it alone; None
/// for an explicit method (DOPRI5), which has no lanes.
pub fn integrate_lanes<const N: usize, S: OdeSystem<N>>(
    method: Method,
    isa: Isa,
    problems: &[LaneProblem<'_, N, S>],
    observe: impl FnMut(usize, &DenseStep<N>),
) -> Option<Vec<Result<Stats, SolverError>>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    Some(match method {
        Method::Rodas4 => by_isa::<N, 6, Rodas4, S>(isa, problems, observe),
        Method::Rodas4p2 => by_isa::<N, 6, Rodas4p2, S>(isa, problems, observe),
        Method::Rodas5p => by_isa::<N, 8, Rodas5p, S>(isa, problems, observe),
        Method::Dopri5 => return None,
    })
}

type Outcomes = Vec<Result<Stats, SolverError>>;

fn by_isa<const N: usize, const K: usize, T: RosenbrockScheme<K>, S: OdeSystem<N>>(
    isa: Isa,
    problems: &[LaneProblem<'_, N, S>],
    observe: impl FnMut(usize, &DenseStep<N>),
) -> Outcomes
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    #[cfg(target_arch = "x86_64")]
    {
        if isa == Isa::Avx512 && Isa::Avx512.available() {
            // SAFETY: the CPU has AVX-512F (checked just above).
            return unsafe { drive_avx512::<N, K, T, S>(problems, observe) };
        }
        if matches!(isa, Isa::Avx512 | Isa::Avx2) && Isa::Avx2.available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { drive_avx2::<N, K, T, S>(problems, observe) };
        }
    }
    let _ = isa;
    // SAFETY: 2 lanes need SSE2, which every x86-64 has (elsewhere, none).
    drive::<N, K, T, S, 2>(unsafe { Simd::new() }, problems, observe)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn drive_avx512<const N: usize, const K: usize, T: RosenbrockScheme<K>, S: OdeSystem<N>>(
    problems: &[LaneProblem<'_, N, S>],
    observe: impl FnMut(usize, &DenseStep<N>),
) -> Outcomes
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    // SAFETY: the caller checked AVX-512F.
    drive::<N, K, T, S, 8>(unsafe { Simd::new() }, problems, observe)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn drive_avx2<const N: usize, const K: usize, T: RosenbrockScheme<K>, S: OdeSystem<N>>(
    problems: &[LaneProblem<'_, N, S>],
    observe: impl FnMut(usize, &DenseStep<N>),
) -> Outcomes
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    // SAFETY: the caller checked AVX2.
    drive::<N, K, T, S, 4>(unsafe { Simd::new() }, problems, observe)
}

/// One problem on a lane: the state of a [`Solver`](super::Solver) and of
/// its `step()` call in progress.
struct Lane<'a, const N: usize, const K: usize, T, S> {
    problem: usize,
    system: &'a S,
    options: SolverOptions<N>,
    method: Rosenbrock<N, K, T>,
    controller: StepController,
    stats: Stats,
    t: f64,
    t_end: f64,
    y: SVector<f64, N>,
    f: SVector<f64, N>,
    f_valid: bool,
    /// The next step's size (the solver's `h`).
    h_next: f64,
    /// A `step()` is under way: `h`, `failure` and `singular` are its own.
    in_step: bool,
    h: f64,
    failure: Failure,
    singular: usize,
    /// The trial under way ends the integration.
    last: bool,
    /// The layout of W's structure for a factorisation across the lanes.
    layout: LayoutCache<N>,
    /// The interpolant of the last accepted step, built in place as the
    /// solver builds it (a few hundred bytes: returning a new one per step
    /// was two copies, 5% of the lanes' time).
    dense: DenseStep<N>,
}

/// What a lane does next.
enum Next {
    /// Its trial step is ready for the stages.
    Trial,
    /// It retries with a smaller h (singular W) in the next round.
    Retry,
    /// Its problem is finished, or failed.
    Done(Result<Stats, SolverError>),
}

impl<'a, const N: usize, const K: usize, T: RosenbrockScheme<K>, S: OdeSystem<N>>
    Lane<'a, N, K, T, S>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// The lane of problem `i`, or its outcome if it ends before a step.
    fn new(i: usize, p: &LaneProblem<'a, N, S>) -> Result<Self, Result<Stats, SolverError>> {
        let s = start(T::METHOD, p.system, p.t0, &p.y0, p.t_end, &p.options).map_err(Err)?;
        if p.t_end == p.t0 {
            return Err(Ok(s.stats));
        }
        Ok(Lane {
            problem: i,
            system: p.system,
            options: p.options,
            method: Rosenbrock::for_system(p.system),
            controller: T::METHOD.controller(),
            stats: s.stats,
            t: p.t0,
            t_end: p.t_end,
            y: p.y0,
            f: s.f,
            f_valid: true,
            h_next: s.h,
            in_step: false,
            h: s.h,
            failure: Failure::ErrorTest,
            singular: 0,
            last: false,
            layout: LayoutCache::new(),
            dense: DenseStep::constant(p.t0, p.y0),
        })
    }

    /// The top of the solver's trial loop, up to ∂f/∂y (W is factorised
    /// by the caller).
    fn begin_trial(&mut self) -> Next {
        if !self.in_step {
            if !self.f_valid {
                self.f = self
                    .method
                    .rhs_at_start(self.system, self.t, &self.y, &mut self.stats);
                self.stats.rhs_evals += 1;
                self.f_valid = true;
                if !self.f.iter().all(|v| v.is_finite()) {
                    let e = failure_error(Failure::NonFinite, self.t, &self.y, self.h_next);
                    return Next::Done(Err(e));
                }
            }
            self.in_step = true;
            self.h = self.h_next;
            self.failure = Failure::ErrorTest;
            self.singular = 0;
        }
        if let Err(e) = check_budget(&self.stats, self.options.max_steps, self.t, &self.y) {
            return Next::Done(Err(e));
        }
        self.last = clip_to_end(&mut self.h, self.t, self.t_end, self.options.h_max);
        if too_small(self.h, self.t) {
            return Next::Done(Err(failure_error(self.failure, self.t, &self.y, self.h)));
        }
        let at = StepStart {
            system: self.system,
            t: self.t,
            y: &self.y,
            f: &self.f,
        };
        self.method.prepare_jacobian(at, &mut self.stats);
        Next::Trial
    }

    /// The layout of W's structure at this trial, if it is one block.
    fn block_layout(&mut self) -> Option<BlockLayout<N>> {
        let work = self.method.work();
        self.layout.layout(&work.structure, &work.jac)
    }

    /// The trial's W is singular: retry smaller, or fail after too many.
    fn singular(&mut self) -> Next {
        self.singular += 1;
        self.stats.rejected += 1;
        if self.singular > MAX_SINGULAR {
            let e = failure_error(Failure::Singular, self.t, &self.y, self.h);
            return Next::Done(Err(e));
        }
        self.failure = Failure::Singular;
        self.h = self.controller.fail(self.h);
        Next::Retry
    }

    /// The bottom of the solver's trial loop for lane `l` of `soa`: the
    /// error test of its trial (`soa.y1`, `soa.err`) with error norm `e`,
    /// and the accepted step given to `observe` with the next step size
    /// `proposal` (the controller's, made across the lanes; None: the
    /// controller makes it) and the interpolant of `soa.dense`. Done when
    /// the problem is finished.
    fn end_trial<const L: usize>(
        &mut self,
        l: usize,
        soa: &Soa<N, K, L>,
        e: f64,
        proposal: Option<f64>,
        observe: &mut impl FnMut(usize, &DenseStep<N>),
    ) -> Option<Result<Stats, SolverError>> {
        self.stats.rhs_evals += K - 1;
        let trial = Trial {
            y1: Soa::<N, K, L>::gather(&soa.y1, l),
            err: Soa::<N, K, L>::gather(&soa.err, l),
            f1: None,
        };
        if let Some(kind) = unusable(self.system, &trial) {
            self.stats.rejected += 1;
            self.failure = kind;
            self.h = self.controller.fail(self.h);
            return None;
        }
        if e > 1.0 {
            self.stats.rejected += 1;
            self.failure = Failure::ErrorTest;
            self.h = self.controller.reject(self.h, e);
            return None;
        }
        let h = self.h;
        self.stats.steps += 1;
        self.h_next = match proposal {
            Some(h_new) => {
                self.controller.note_accept(h, e);
                h_new
            }
            None => self.controller.accept(h, e),
        };
        let t1 = if self.last { self.t_end } else { self.t + h };
        self.method.accepted_elsewhere();
        soa.dense_into(l, self.t, h, &trial.y1, &mut self.dense);
        if self.last {
            self.dense.set_end_time(t1);
        }
        observe(self.problem, &self.dense);
        self.t = t1;
        self.y = trial.y1;
        self.f_valid = false;
        self.in_step = false;
        self.last.then_some(Ok(self.stats))
    }
}

/// The lanes' structure-of-arrays work space: `[component][lane]`.
struct Soa<const N: usize, const K: usize, const L: usize> {
    y: [[f64; L]; N],
    f0: [[f64; L]; N],
    ft: [[f64; L]; N],
    has_ft: [bool; L],
    h: [f64; L],
    inv_h: [f64; L],
    /// ∂f/∂y of each lane, `[row][column][lane]`.
    jac: [[[f64; L]; N]; N],
    /// W⁻¹ of each lane, `[row][column][lane]`.
    inv: [[[f64; L]; N]; N],
    u: [[[f64; L]; N]; K],
    y_last: [[f64; L]; N],
    y1: [[f64; L]; N],
    err: [[f64; L]; N],
    /// Each lane's tolerances (set when it takes a problem).
    rtol: [f64; L],
    atol: [[f64; L]; N],
    /// The interpolant's coefficients of each lane's trial,
    /// `[term][component][lane]`.
    dense: [[[f64; L]; N]; DENSE_TERMS],
    /// The factors of every lane's W when they are of one block.
    block: BlockLu<N, L>,
    /// The layout of this round's block factorisation across the lanes.
    layout: Option<BlockLayout<N>>,
}

impl<const N: usize, const K: usize, const L: usize> Soa<N, K, L> {
    fn new() -> Box<Self> {
        Box::new(Soa {
            y: [[0.0; L]; N],
            f0: [[0.0; L]; N],
            ft: [[0.0; L]; N],
            has_ft: [false; L],
            h: [1.0; L],
            inv_h: [1.0; L],
            jac: [[[0.0; L]; N]; N],
            inv: [[[0.0; L]; N]; N],
            u: [[[0.0; L]; N]; K],
            y_last: [[0.0; L]; N],
            y1: [[0.0; L]; N],
            err: [[0.0; L]; N],
            rtol: [0.0; L],
            atol: [[1.0; L]; N],
            dense: [[[0.0; L]; N]; DENSE_TERMS],
            block: BlockLu::new(),
            layout: None,
        })
    }

    /// Lane `l`'s start point, step size and ∂f/∂y into the arrays.
    #[inline(always)]
    fn load<T: RosenbrockScheme<K>, S>(&mut self, l: usize, lane: &Lane<'_, N, K, T, S>) {
        let work = lane.method.work();
        for c in 0..N {
            self.y[c][l] = lane.y[c];
            self.f0[c][l] = lane.f[c];
            self.ft[c][l] = work.ft[c];
            for k in 0..N {
                self.jac[c][k][l] = work.jac[(c, k)];
            }
        }
        self.has_ft[l] = work.has_ft;
        self.h[l] = lane.h;
        self.inv_h[l] = 1.0 / lane.h;
    }

    /// Lane `l`'s tolerances into the arrays.
    fn set_tolerances(&mut self, l: usize, options: &SolverOptions<N>) {
        self.rtol[l] = options.rtol;
        for c in 0..N {
            self.atol[c][l] = options.atol[c];
        }
    }

    /// Lane `l`'s interpolant (`self.dense`) of the step of size `h` from
    /// `t` to `y1` into `out`, as `rosenbrock::dense_output_into` writes it.
    #[inline(always)]
    fn dense_into(&self, l: usize, t: f64, h: f64, y1: &SVector<f64, N>, out: &mut DenseStep<N>) {
        let coeffs = out.reset(t, t + h, y1);
        for (k, ck) in coeffs.iter_mut().enumerate() {
            for c in 0..N {
                ck[c] = self.dense[k][c][l];
            }
        }
    }

    /// Lane `l` of `v`.
    #[inline(always)]
    fn gather(v: &[[f64; L]; N], l: usize) -> SVector<f64, N> {
        SVector::from_fn(|c, _| v[c][l])
    }
}

/// The lanes' loop: fill, one trial round for every busy lane, refill.
#[inline(always)]
fn drive<const N: usize, const K: usize, T, S, const L: usize>(
    simd: Simd<L>,
    problems: &[LaneProblem<'_, N, S>],
    mut observe: impl FnMut(usize, &DenseStep<N>),
) -> Outcomes
where
    T: RosenbrockScheme<K>,
    S: OdeSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut outcomes: Vec<Option<Result<Stats, SolverError>>> = vec![None; problems.len()];
    let mut lanes: [Option<Lane<'_, N, K, T, S>>; L] = std::array::from_fn(|_| None);
    let mut soa = Soa::<N, K, L>::new();
    let mut cache = LaneCache::default();
    let mut queue = 0..problems.len();
    loop {
        for (l, slot) in lanes.iter_mut().enumerate().filter(|(_, s)| s.is_none()) {
            *slot = next_lane(&mut queue, problems, &mut outcomes);
            if let Some(lane) = slot {
                soa.set_tolerances(l, &lane.options);
            }
        }
        let Some(first) = lanes.iter().flatten().next() else {
            break;
        };
        // The systems across the lanes for `rhs_lanes` (an idle lane
        // computes with the first busy lane's, its results ignored).
        let systems: [&S; L] =
            std::array::from_fn(|l| lanes[l].as_ref().map_or(first.system, |x| x.system));
        let mut ready = [false; L];
        for (l, slot) in lanes.iter_mut().enumerate() {
            let Some(lane) = slot else { continue };
            match lane.begin_trial() {
                Next::Trial => ready[l] = true,
                Next::Retry => {}
                Next::Done(r) => {
                    outcomes[lane.problem] = Some(r);
                    *slot = None;
                }
            }
        }
        let solve = factor_round(
            simd,
            T::TABLEAU.gamma,
            &mut soa,
            &mut lanes,
            &mut ready,
            &mut outcomes,
        );
        if !ready.contains(&true) {
            continue;
        }
        let rates = simd_rates::<N, S, L>().then_some((&systems, &mut cache));
        stage_round::<N, K, T, S, L>(simd, T::TABLEAU, &mut soa, &lanes, &ready, solve, rates);
        let norms = error_norms(simd, &soa.err, &soa.y, &soa.y1, soa.rtol, &soa.atol);
        let proposals = accept_proposals(simd, &lanes, &ready, soa.h, norms);
        dense_coefficients(simd, T::TABLEAU, &soa.y, &soa.y1, &soa.u, &mut soa.dense);
        for (l, slot) in lanes.iter_mut().enumerate() {
            let Some(lane) = slot.as_mut().filter(|_| ready[l]) else {
                continue;
            };
            let proposal = proposals.map(|p| p[l]);
            if let Some(r) = lane.end_trial(l, &soa, norms[l], proposal, &mut observe) {
                outcomes[lane.problem] = Some(r);
                *slot = None;
            }
        }
    }
    outcomes
        .into_iter()
        .map(|o| o.expect("every problem was integrated"))
        .collect()
}

/// `StepController::accept`'s proposals for the `ready` lanes' trials of
/// sizes `h` with error norms `norms`, made across the lanes from each
/// lane's state (None if the controllers are not predictive: each lane's
/// makes its own).
#[inline(always)]
fn accept_proposals<const N: usize, const K: usize, T, S, const L: usize>(
    simd: Simd<L>,
    lanes: &[Option<Lane<'_, N, K, T, S>>; L],
    ready: &[bool; L],
    h: [f64; L],
    norms: [f64; L],
) -> Option<[f64; L]> {
    let mut states: Option<PredictiveLanes<L>> = None;
    for (l, lane) in lanes.iter().enumerate() {
        let Some(lane) = lane.as_ref().filter(|_| ready[l]) else {
            continue;
        };
        let st = lane.controller.predictive_state()?;
        states
            .get_or_insert_with(|| PredictiveLanes::new(st.exponent))
            .set(l, &st);
    }
    Some(states?.proposals(simd, h, norms))
}

/// Whether the stages' right-hand sides go through
/// [`OdeSystem::rhs_lanes`]: for [`OdeSystem::LANE_RATES`] systems on 4 or
/// 8 lanes. On SSE2's 2 the axis's SIMD rates were slower than its scalar
/// rates lane by lane (`lanes_cpu 4`, helper, loaded VM: 313-317 µs per
/// moving design against 305-306). The step starts keep the scalar
/// `rhs_and_jacobian` lane by lane: f and ∂f/∂y from
/// `rhs_and_jacobian_lanes` handed to each lane's method (as a system of
/// known values) made the lanes slower on every instruction set (AVX2
/// 249-251 -> 271-279 µs, AVX-512 248-249 -> 271-293).
#[inline(always)]
fn simd_rates<const N: usize, S: OdeSystem<N>, const L: usize>() -> bool {
    S::LANE_RATES && L >= 4
}

/// How a round's W⁻¹ r are formed.
#[derive(Clone, Copy, PartialEq)]
enum Solve {
    /// W⁻¹ of every lane, inverted across the lanes (`soa.inv`).
    Direct,
    /// LU factors of one block across the lanes (`soa.block`).
    Block,
    /// Each lane's own factorisation.
    LaneByLane,
}

/// W of every `ready` lane: inverted across the lanes when every one has
/// the direct structure, factorised across them when every one has the
/// same structure of one block, else factorised lane by lane. A lane whose
/// W is singular leaves `ready` (it retries or fails).
#[inline(always)]
fn factor_round<const N: usize, const K: usize, T, S, const L: usize>(
    simd: Simd<L>,
    gamma: f64,
    soa: &mut Soa<N, K, L>,
    lanes: &mut [Option<Lane<'_, N, K, T, S>>; L],
    ready: &mut [bool; L],
    outcomes: &mut [Option<Result<Stats, SolverError>>],
) -> Solve
where
    T: RosenbrockScheme<K>,
    S: OdeSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let solve = round_solve(soa, lanes, ready);
    let mut regular = [true; L];
    for (l, slot) in lanes.iter_mut().enumerate() {
        let Some(lane) = slot.as_mut().filter(|_| ready[l]) else {
            continue;
        };
        soa.load(l, lane);
        if solve == Solve::LaneByLane {
            regular[l] = lane.method.work_mut().factor(gamma, lane.h);
        }
    }
    if solve != Solve::LaneByLane {
        let d = simd.div([1.0; L], simd.mul([gamma; L], soa.h));
        regular = match (solve, &soa.layout) {
            (Solve::Block, Some(layout)) => soa.block.factor(simd, layout, &soa.jac, &d),
            _ => invert_lanes(simd, &soa.jac, &d, &mut soa.inv),
        };
    }
    for (l, slot) in lanes.iter_mut().enumerate() {
        let Some(lane) = slot.as_mut().filter(|_| ready[l] && !regular[l]) else {
            continue;
        };
        ready[l] = false;
        if let Next::Done(r) = lane.singular() {
            outcomes[lane.problem] = Some(r);
            *slot = None;
        }
    }
    solve
}

/// How the `ready` lanes' W are solved this round (`soa.layout` set to the
/// block's for [`Solve::Block`]).
#[inline(always)]
fn round_solve<const N: usize, const K: usize, T, S, const L: usize>(
    soa: &mut Soa<N, K, L>,
    lanes: &mut [Option<Lane<'_, N, K, T, S>>; L],
    ready: &[bool; L],
) -> Solve
where
    T: RosenbrockScheme<K>,
    S: OdeSystem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut busy = lanes
        .iter_mut()
        .zip(ready)
        .filter(|(_, &r)| r)
        .filter_map(|(lane, _)| lane.as_mut());
    let Some(first) = busy.next() else {
        return Solve::LaneByLane;
    };
    if first.method.work().structure.is_direct() {
        let direct = busy.all(|l| l.method.work().structure.is_direct());
        return if direct {
            Solve::Direct
        } else {
            Solve::LaneByLane
        };
    }
    soa.layout = first.block_layout();
    let Some(layout) = soa.layout else {
        return Solve::LaneByLane;
    };
    if busy.all(|l| l.block_layout() == Some(layout)) {
        Solve::Block
    } else {
        Solve::LaneByLane
    }
}

/// W⁻¹ = (d I − J)⁻¹ of every lane whose J has the direct structure, the
/// operations of `StructuredLu::invert_leading` lane by lane (the pivots
/// chosen per lane, rows interchanged by selection, one step per pivot
/// with constant indices, so that both matrices stay in registers); false
/// in a lane with a zero pivot (W singular).
// Index loops: the textbook form of the elimination, lane by lane.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn invert_lanes<const N: usize, const L: usize>(
    s: Simd<L>,
    jac: &[[[f64; L]; N]; N],
    d: &[f64; L],
    out: &mut [[[f64; L]; N]; N],
) -> [bool; L] {
    let c = N - 1;
    let mut a = [[[0.0; L]; N]; N];
    let mut inv = [[[0.0; L]; N]; N];
    for r in 0..c {
        for k in 0..c {
            let w = s.neg(jac[r][k]);
            a[r][k] = if r == k { s.add(w, *d) } else { w };
        }
        inv[r][r] = [1.0; L];
    }
    let mut regular = [true; L];
    gauss_jordan_lanes::<N, L, 0>(s, &mut a, &mut inv, &mut regular);
    gauss_jordan_lanes::<N, L, 1>(s, &mut a, &mut inv, &mut regular);
    gauss_jordan_lanes::<N, L, 2>(s, &mut a, &mut inv, &mut regular);
    gauss_jordan_lanes::<N, L, 3>(s, &mut a, &mut inv, &mut regular);
    gauss_jordan_lanes::<N, L, 4>(s, &mut a, &mut inv, &mut regular);
    debug_assert!(c <= 5, "DIRECT_MAX is 5");
    let inv_d = s.div([1.0; L], *d);
    for j in 0..c {
        let mut v = [0.0; L];
        for k in 0..c {
            v = s.add(v, s.mul(jac[c][k], inv[k][j]));
        }
        inv[c][j] = s.mul(v, inv_d);
    }
    inv[c][c] = inv_d;
    *out = inv;
    regular
}

/// Pivot `K` of `invert_lanes` in each lane, the operations of
/// `linear::gauss_jordan_step`: the first row of largest |a_rK| (r ≥ K)
/// interchanged with row K by selection, row K scaled by its pivot's
/// reciprocal, the other rows eliminated; `regular` false where that
/// pivot is zero. Columns of `a` left of K are dead and not updated.
// Index loops: the textbook form of the elimination, lane by lane.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn gauss_jordan_lanes<const N: usize, const L: usize, const K: usize>(
    s: Simd<L>,
    a: &mut [[[f64; L]; N]; N],
    inv: &mut [[[f64; L]; N]; N],
    regular: &mut [bool; L],
) {
    let c = N - 1;
    if K >= c {
        return;
    }
    // The pivot's row of each lane, as an f64 (exact) to select on.
    let mut p = [K as f64; L];
    let mut best = s.abs(a[K][K]);
    for r in K + 1..c {
        let v = s.abs(a[r][K]);
        p = s.select_gt(v, best, [r as f64; L], p);
        best = s.select_gt(v, best, v, best);
    }
    for l in 0..L {
        regular[l] &= best[l] != 0.0;
    }
    for r in K + 1..c {
        let row = [r as f64; L];
        for j in K..c {
            let (x, y) = (a[K][j], a[r][j]);
            a[K][j] = s.select_eq(p, row, y, x);
            a[r][j] = s.select_eq(p, row, x, y);
        }
        for j in 0..c {
            let (x, y) = (inv[K][j], inv[r][j]);
            inv[K][j] = s.select_eq(p, row, y, x);
            inv[r][j] = s.select_eq(p, row, x, y);
        }
    }
    let scale = s.div([1.0; L], a[K][K]);
    for j in K + 1..c {
        a[K][j] = s.mul(a[K][j], scale);
    }
    for j in 0..c {
        inv[K][j] = s.mul(inv[K][j], scale);
    }
    let (pa, pi) = (a[K], inv[K]);
    for r in 0..c {
        if r != K {
            let m = a[r][K];
            for j in K + 1..c {
                a[r][j] = s.sub(a[r][j], s.mul(m, pa[j]));
            }
            for j in 0..c {
                inv[r][j] = s.sub(inv[r][j], s.mul(m, pi[j]));
            }
        }
    }
}

/// The next problem of `queue` that needs a lane (the others' outcomes go
/// straight to `outcomes`).
fn next_lane<'a, const N: usize, const K: usize, T: RosenbrockScheme<K>, S: OdeSystem<N>>(
    queue: &mut std::ops::Range<usize>,
    problems: &[LaneProblem<'a, N, S>],
    outcomes: &mut [Option<Result<Stats, SolverError>>],
) -> Option<Lane<'a, N, K, T, S>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    for i in queue.by_ref() {
        match Lane::new(i, &problems[i]) {
            Ok(lane) => return Some(lane),
            Err(done) => outcomes[i] = Some(done),
        }
    }
    None
}

/// The stages of one trial of every `ready` lane, the operations of
/// `rosenbrock::stages` lane by lane: into `soa.u`, `soa.y1`, `soa.err`.
// Index loops: component by component, lane by lane, as the scalar step.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn stage_round<const N: usize, const K: usize, T, S, const L: usize>(
    simd: Simd<L>,
    tab: &RosenbrockTableau<K>,
    soa: &mut Soa<N, K, L>,
    lanes: &[Option<Lane<'_, N, K, T, S>>; L],
    ready: &[bool; L],
    solve: Solve,
    mut rates: Option<(&[&S; L], &mut LaneCache)>,
) where
    T: RosenbrockScheme<K>,
    S: OdeSystem<N>,
{
    let any_ft = (0..L).any(|l| ready[l] && soa.has_ft[l]);
    for i in 0..K {
        let mut rhs = if i == 0 {
            soa.f0
        } else {
            let mut yi = soa.y;
            for j in 0..i {
                let a = tab.a[i][j];
                if a != 0.0 {
                    for c in 0..N {
                        yi[c] = simd.add(yi[c], simd.mul([a; L], soa.u[j][c]));
                    }
                }
            }
            let mut rhs = [[0.0; L]; N];
            let mut t = [0.0; L];
            for (l, lane) in lanes.iter().enumerate() {
                let Some(lane) = lane.as_ref().filter(|_| ready[l]) else {
                    continue;
                };
                t[l] = lane.t + tab.nodes[i] * lane.h;
                if rates.is_none() {
                    let y = Soa::<N, K, L>::gather(&yi, l);
                    let r = lane.system.rhs(t[l], &y);
                    for c in 0..N {
                        rhs[c][l] = r[c];
                    }
                }
            }
            if let Some((systems, cache)) = rates.as_mut() {
                rhs = S::rhs_lanes(simd, systems, cache, &t, &yi);
            }
            if i == K - 1 {
                soa.y_last = yi;
            }
            rhs
        };
        for j in 0..i {
            let c = tab.c[i][j];
            if c != 0.0 {
                let s = simd.mul([c; L], soa.inv_h);
                for k in 0..N {
                    rhs[k] = simd.add(rhs[k], simd.mul(s, soa.u[j][k]));
                }
            }
        }
        if any_ft && tab.gamma_sum[i] != 0.0 {
            for l in (0..L).filter(|&l| soa.has_ft[l]) {
                let s = tab.gamma_sum[i] * soa.h[l];
                for k in 0..N {
                    rhs[k][l] += s * soa.ft[k][l];
                }
            }
        }
        soa.u[i] = match (solve, &soa.layout) {
            (Solve::Direct, _) => apply_inverses(simd, &soa.inv, &rhs),
            (Solve::Block, Some(layout)) => soa.block.solve(simd, layout, &rhs),
            _ => {
                let mut u = [[0.0; L]; N];
                solve_lane_by_lane(lanes, ready, &rhs, &mut u);
                u
            }
        };
    }
    combine_end(simd, tab, soa);
}

/// W⁻¹ r lane by lane, in the order of `linear::apply_inverse`.
// Index loops: the order of the scalar product.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn apply_inverses<const N: usize, const L: usize>(
    s: Simd<L>,
    inv: &[[[f64; L]; N]; N],
    r: &[[f64; L]; N],
) -> [[f64; L]; N] {
    let c = N - 1;
    let mut u = [[0.0; L]; N];
    for i in 0..c {
        let mut v = s.mul(inv[i][0], r[0]);
        for j in 1..c {
            v = s.add(v, s.mul(inv[i][j], r[j]));
        }
        u[i] = v;
    }
    let mut v = s.mul(inv[c][0], r[0]);
    for j in 1..N {
        v = s.add(v, s.mul(inv[c][j], r[j]));
    }
    u[c] = v;
    u
}

/// The solves of lanes whose W was factorised, not inverted: each with its
/// own factors (the scalar solve).
fn solve_lane_by_lane<const N: usize, const K: usize, T, S, const L: usize>(
    lanes: &[Option<Lane<'_, N, K, T, S>>; L],
    ready: &[bool; L],
    rhs: &[[f64; L]; N],
    u: &mut [[f64; L]; N],
) where
    T: RosenbrockScheme<K>,
    S: OdeSystem<N>,
{
    for (l, lane) in lanes.iter().enumerate() {
        let Some(lane) = lane.as_ref().filter(|_| ready[l]) else {
            continue;
        };
        let mut x = Soa::<N, K, L>::gather(rhs, l);
        lane.method.work().lu.solve_mut(&mut x);
        for c in 0..N {
            u[c][l] = x[c];
        }
    }
}

/// y1 and the error estimate from the stages, as `rosenbrock::stages` and
/// `rosenbrock::error_estimate` form them.
// Index loops: component by component, lane by lane, as the scalar step.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn combine_end<const N: usize, const K: usize, const L: usize>(
    s: Simd<L>,
    tab: &RosenbrockTableau<K>,
    soa: &mut Soa<N, K, L>,
) {
    if stiffly_accurate(tab) {
        for k in 0..N {
            soa.y1[k] = s.add(soa.y_last[k], soa.u[K - 1][k]);
        }
    } else {
        soa.y1 = soa.y;
        for i in 0..K {
            let m = tab.m[i];
            if m != 0.0 {
                for k in 0..N {
                    soa.y1[k] = s.add(soa.y1[k], s.mul([m; L], soa.u[i][k]));
                }
            }
        }
    }
    soa.err = [[0.0; L]; N];
    for i in 0..K {
        let e = tab.e[i];
        if e != 0.0 {
            for k in 0..N {
                soa.err[k] = s.add(soa.err[k], s.mul([e; L], soa.u[i][k]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::integrate;
    use crate::ode::problems::{Analytic, Hires, Robertson, VanDerPol};
    use std::ops::ControlFlow;

    /// Every problem alone through `integrate`, and all of them on the
    /// lanes of every available ISA: the same steps (as text: shortest
    /// round-trip f64s) and the same counters or errors.
    fn assert_same<const N: usize, S: OdeSystem<N>>(
        method: Method,
        problems: &[LaneProblem<'_, N, S>],
    ) where
        Const<N>: DimMin<Const<N>, Output = Const<N>>,
    {
        let scalar: Vec<(Vec<String>, String)> = problems
            .iter()
            .map(|p| {
                let mut steps = Vec::new();
                let r = integrate(method, p.system, p.t0, p.y0, p.t_end, &p.options, |s| {
                    steps.push(format!("{s:?}"));
                    ControlFlow::Continue(())
                });
                (steps, format!("{r:?}"))
            })
            .collect();
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            let mut steps = vec![Vec::new(); problems.len()];
            let out = integrate_lanes(method, isa, problems, |i, s| {
                steps[i].push(format!("{s:?}"))
            })
            .expect("a Rosenbrock method");
            for (i, ((s, r), (ls, lr))) in scalar.iter().zip(steps.iter().zip(&out)).enumerate() {
                assert_eq!(s, ls, "{method} {} problem {i}: steps", isa.name());
                assert_eq!(r, &format!("{lr:?}"), "{method} {} problem {i}", isa.name());
            }
        }
    }

    fn problem<const N: usize, S>(
        system: &S,
        y0: SVector<f64, N>,
        t_end: f64,
        rtol: f64,
    ) -> LaneProblem<'_, N, S> {
        LaneProblem {
            system,
            t0: 0.0,
            y0,
            t_end,
            options: SolverOptions::uniform(rtol, rtol * 1e-3),
        }
    }

    // Dense Jacobians (no direct structure: W factorised lane by lane), a
    // non-autonomous system (the f_t terms), step budgets that run out,
    // zero and invalid intervals, more problems than lanes.
    #[test]
    fn lanes_take_the_scalar_steps_on_the_test_problems() {
        for method in [Method::Rodas4, Method::Rodas4p2, Method::Rodas5p] {
            let a = Analytic;
            let mut ps: Vec<_> = (0..7)
                .map(|k| {
                    problem(
                        &a,
                        Analytic::exact(0.0) * (1.0 + 0.1 * k as f64),
                        1.0 + k as f64,
                        1e-6,
                    )
                })
                .collect();
            ps.push(problem(&a, Analytic::exact(0.0), 0.0, 1e-6));
            ps.push(problem(&a, Analytic::exact(0.0), -1.0, 1e-6));
            ps[2].options = ps[2].options.with_max_steps(7);
            assert_same(method, &ps);
            let v = VanDerPol;
            let ps: Vec<_> = (0..5)
                .map(|k| {
                    problem(
                        &v,
                        VanDerPol::initial_state(),
                        0.5 + 0.4 * k as f64,
                        10f64.powi(-4 - k),
                    )
                })
                .collect();
            assert_same(method, &ps);
            let r = Robertson;
            let ps: Vec<_> = (0..3)
                .map(|k| problem(&r, Robertson::initial_state(), 10f64.powi(k * 3), 1e-6))
                .collect();
            assert_same(method, &ps);
            let h = Hires;
            assert_same(
                method,
                &[problem(&h, Hires::initial_state(), 321.8122, 1e-7)],
            );
        }
        assert!(
            integrate_lanes::<3, Analytic>(Method::Dopri5, Isa::Sse2, &[], |_, _| {}).is_none()
        );
    }
}
