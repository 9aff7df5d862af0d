//! One step of a (linearly implicit) Rosenbrock method: Rodas4 (default),
//! Rodas4P2 or Rodas5P.
//!
//! A Rosenbrock method replaces the Newton iterations of an implicit
//! Runge-Kutta method by one linear solve per stage with the exact Jacobian:
//! one LU decomposition of W = I/(γh) − J per step, then one
//! back-substitution per stage (six for Rodas4 and Rodas4P2, eight for
//! Rodas5P). This makes it robust on very stiff problems (all three are
//! L-stable) at the cost of requiring an accurate Jacobian.

use std::marker::PhantomData;

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::dense::DenseStep;
use super::linear::{Structure, StructuredLu};
use super::method::{StepMethod, StepStart, Trial};
use super::options::{Method, Stats};
use super::problem::OdeSystem;
use super::tableau::{RosenbrockTableau, RODAS4, RODAS4P2, RODAS5P};

/// A Rosenbrock tableau chosen at compile time: `K` stages, the
/// coefficients as a constant so that the step loop is specialised to them.
pub trait RosenbrockScheme<const K: usize>: Clone + Copy + std::fmt::Debug {
    /// Which [`Method`] this scheme is.
    const METHOD: Method;
    /// The coefficients (transformed form).
    const TABLEAU: &'static RosenbrockTableau<K>;
}

/// Rodas4 (Hairer-Wanner, 6 stages): see [`RODAS4`].
#[derive(Clone, Copy, Debug)]
pub struct Rodas4;

/// Rodas4P2 (Steinebach 2020, 6 stages): see [`RODAS4P2`].
#[derive(Clone, Copy, Debug)]
pub struct Rodas4p2;

/// Rodas5P (Steinebach 2023, 8 stages): see [`RODAS5P`].
#[derive(Clone, Copy, Debug)]
pub struct Rodas5p;

impl RosenbrockScheme<6> for Rodas4 {
    const METHOD: Method = Method::Rodas4;
    const TABLEAU: &'static RosenbrockTableau<6> = &RODAS4;
}

impl RosenbrockScheme<6> for Rodas4p2 {
    const METHOD: Method = Method::Rodas4p2;
    const TABLEAU: &'static RosenbrockTableau<6> = &RODAS4P2;
}

impl RosenbrockScheme<8> for Rodas5p {
    const METHOD: Method = Method::Rodas5p;
    const TABLEAU: &'static RosenbrockTableau<8> = &RODAS5P;
}

/// What one Rosenbrock step works on besides its start point: ∂f/∂y and
/// ∂f/∂t at the start (with the block structure of ∂f/∂y), the factorised
/// iteration matrix and the `K` stages of the last trial step.
#[derive(Clone, Debug)]
pub(crate) struct RosenbrockWork<const N: usize, const K: usize> {
    pub(crate) jac: SMatrix<f64, N, N>,
    pub(crate) ft: SVector<f64, N>,
    pub(crate) structure: Structure<N>,
    pub(crate) lu: StructuredLu<N>,
    pub(crate) stages: [SVector<f64, N>; K],
    /// `ft` has a non-zero (a non-autonomous system), checked once per
    /// Jacobian rather than once per trial step.
    pub(crate) has_ft: bool,
}

impl<const N: usize, const K: usize> RosenbrockWork<N, K> {
    fn new(structure: Structure<N>) -> Self {
        Self {
            jac: SMatrix::zeros(),
            ft: SVector::zeros(),
            structure,
            lu: StructuredLu::new(),
            stages: [SVector::zeros(); K],
            has_ft: false,
        }
    }

    /// W = I/(γh) − J factorised into `lu`; false if it is singular.
    #[inline]
    pub(crate) fn factor(&mut self, gamma: f64, h: f64) -> bool {
        self.lu
            .refactor(&self.jac, 1.0 / (gamma * h), &self.structure)
    }
}

/// A `K`-stage Rosenbrock method `T` ([`Rodas4`], [`Rodas4p2`] or
/// [`Rodas5p`]) as a [`StepMethod`]: the Jacobian is evaluated once per
/// accepted step and reused by the retries with a smaller h.
#[derive(Clone, Debug)]
pub struct Rosenbrock<const N: usize, const K: usize, T> {
    work: RosenbrockWork<N, K>,
    /// The system's own structure, valid at every state: no re-detection.
    fixed_structure: bool,
    /// `work.jac` and `work.ft` are those of the current start point.
    jac_valid: bool,
    scheme: PhantomData<T>,
}

impl<const N: usize, const K: usize, T> Rosenbrock<N, K, T> {
    /// Stores ∂f/∂y at (t, y) with its structure, and ∂f/∂t.
    fn set_jacobian<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        t: f64,
        y: &SVector<f64, N>,
        jac: SMatrix<f64, N, N>,
        stats: &mut Stats,
    ) {
        self.work.jac = jac;
        if !self.fixed_structure {
            self.work.structure.redetect(&self.work.jac);
        }
        self.work.ft = system.time_derivative(t, y);
        self.work.has_ft = self.work.ft.iter().any(|&v| v != 0.0);
        stats.jacobian_evals += 1;
        self.jac_valid = true;
    }
}

impl<const N: usize, const K: usize, T: RosenbrockScheme<K>> Rosenbrock<N, K, T> {
    /// The first half of a trial step of size `h` from `at`: ∂f/∂y there
    /// (unless known), then W = I/(γh) − J factorised (counted in `stats`);
    /// false if W is singular. The stages follow ([`stages`]).
    #[inline]
    pub(crate) fn prepare<S: OdeSystem<N>>(
        &mut self,
        at: StepStart<'_, N, S>,
        h: f64,
        stats: &mut Stats,
    ) -> bool {
        self.prepare_jacobian(at, stats);
        self.work.factor(T::TABLEAU.gamma, h)
    }

    /// [`Self::prepare`] but the factorisation, which the caller does
    /// (counted here).
    #[inline]
    pub(crate) fn prepare_jacobian<S: OdeSystem<N>>(
        &mut self,
        at: StepStart<'_, N, S>,
        stats: &mut Stats,
    ) {
        if !self.jac_valid {
            let jac = at.system.jacobian(at.t, at.y);
            self.set_jacobian(at.system, at.t, at.y, jac, stats);
        }
        stats.lu_decompositions += 1;
    }

    /// The work space, to factorise W in.
    pub(crate) fn work_mut(&mut self) -> &mut RosenbrockWork<N, K> {
        &mut self.work
    }

    /// The work space: Jacobian, factors, stages of the last trial.
    pub(crate) fn work(&self) -> &RosenbrockWork<N, K> {
        &self.work
    }

    /// [`StepMethod::accept`] for a caller that forms the interpolant
    /// itself (the lanes, from their own stages): the Jacobian at the old
    /// point is forgotten.
    pub(crate) fn accepted_elsewhere(&mut self) {
        self.jac_valid = false;
    }
}

impl<const N: usize, const K: usize, T: RosenbrockScheme<K>> StepMethod<N> for Rosenbrock<N, K, T>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    const METHOD: Method = T::METHOD;

    fn for_system<S: OdeSystem<N>>(system: &S) -> Self {
        Self {
            work: RosenbrockWork::new(system.fixed_structure().unwrap_or_else(Structure::dense)),
            fixed_structure: system.fixed_structure().is_some(),
            jac_valid: false,
            scheme: PhantomData,
        }
    }

    #[inline]
    fn rhs_at_start<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        t: f64,
        y: &SVector<f64, N>,
        stats: &mut Stats,
    ) -> SVector<f64, N> {
        if self.jac_valid {
            return system.rhs(t, y);
        }
        // Both are needed at the same point: one fused evaluation.
        let (f, jac) = system.rhs_and_jacobian(t, y);
        self.set_jacobian(system, t, y, jac, stats);
        f
    }

    #[inline]
    fn trial<S: OdeSystem<N>>(
        &mut self,
        at: StepStart<'_, N, S>,
        h: f64,
        stats: &mut Stats,
    ) -> Option<Trial<N>> {
        if !self.prepare(at, h, stats) {
            return None;
        }
        let (y1, err, rhs_evals) = stages(T::TABLEAU, at, h, &mut self.work);
        stats.rhs_evals += rhs_evals;
        Some(Trial { y1, err, f1: None })
    }

    #[inline]
    fn accept<S>(&mut self, at: StepStart<'_, N, S>, h: f64, y1: &SVector<f64, N>) -> DenseStep<N> {
        self.jac_valid = false;
        dense_output(T::TABLEAU, at.t, h, at.y, y1, &self.work.stages)
    }

    #[inline]
    fn accept_into<S>(
        &mut self,
        at: StepStart<'_, N, S>,
        h: f64,
        y1: &SVector<f64, N>,
        out: &mut DenseStep<N>,
    ) {
        self.jac_valid = false;
        dense_output_into(T::TABLEAU, at.t, h, at.y, y1, &self.work.stages, out);
    }
}

/// The outcome of one Rosenbrock trial step (tests).
#[cfg(test)]
#[derive(Clone, Copy, Debug)]
pub(crate) struct RosenbrockStep<const N: usize> {
    /// Propagated solution at t + h.
    pub y1: SVector<f64, N>,
    /// Interpolant over [t, t + h].
    pub dense: DenseStep<N>,
}

/// One step of size `h` of the Rosenbrock method `tab` (transformed form,
/// see [`RosenbrockTableau`]) from `at`, without any step-size logic (tests).
/// `jac` = ∂f/∂y(t, y) and `ft` = ∂f/∂t(t, y). Returns `None` if
/// W = I/(γh) − J is singular.
#[cfg(test)]
pub(crate) fn rosenbrock_step<const N: usize, const S: usize, Sys: OdeSystem<N>>(
    tab: &RosenbrockTableau<S>,
    at: StepStart<'_, N, Sys>,
    jac: &SMatrix<f64, N, N>,
    ft: &SVector<f64, N>,
    h: f64,
) -> Option<RosenbrockStep<N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut work = RosenbrockWork::<N, S>::new(Structure::detect(jac));
    work.jac = *jac;
    work.ft = *ft;
    work.has_ft = ft.iter().any(|&v| v != 0.0);
    let (y1, _, _) = trial_step(tab, at, h, &mut work)?;
    Some(RosenbrockStep {
        y1,
        dense: dense_output(tab, at.t, h, at.y, &y1, &work.stages),
    })
}

/// One trial step from `at` (with `work.jac`, `work.ft` and
/// `work.structure` at `at`): W factorised into `work.lu`, then [`stages`];
/// None if W is singular (tests).
#[cfg(test)]
fn trial_step<const N: usize, const S: usize, Sys: OdeSystem<N>>(
    tab: &RosenbrockTableau<S>,
    at: StepStart<'_, N, Sys>,
    h: f64,
    work: &mut RosenbrockWork<N, S>,
) -> Option<(SVector<f64, N>, SVector<f64, N>, usize)> {
    if !work.factor(tab.gamma, h) {
        return None;
    }
    Some(stages(tab, at, h, work))
}

/// Whether y1 is the last stage's point plus its increment: the stiffly
/// accurate methods (all three Rodas), whose last row of `a` is `m`.
#[inline]
pub(crate) fn stiffly_accurate<const S: usize>(tab: &RosenbrockTableau<S>) -> bool {
    S > 1 && tab.m[S - 1] == 1.0 && (0..S - 1).all(|j| tab.m[j] == tab.a[S - 1][j])
}

/// The stages of one step of size `h` from `at` into `work.stages`, with
/// W already factorised in `work.lu`, and (y1, error estimate, rhs
/// evaluations). The driver keeps the stages and forms the interpolant
/// with [`dense_output`] for accepted steps only. Component by component,
/// each update `a u + y` in this order: the lanes repeat exactly these
/// operations.
// Index loops: one component at a time, as the lanes do it.
#[allow(clippy::needless_range_loop)]
#[inline]
pub(crate) fn stages<const N: usize, const S: usize, Sys: OdeSystem<N>>(
    tab: &RosenbrockTableau<S>,
    at: StepStart<'_, N, Sys>,
    h: f64,
    work: &mut RosenbrockWork<N, S>,
) -> (SVector<f64, N>, SVector<f64, N>, usize) {
    let StepStart {
        system,
        t,
        y,
        f: f0,
    } = at;
    let RosenbrockWork {
        ft,
        lu,
        stages: u,
        has_ft,
        ..
    } = work;
    let inv_h = 1.0 / h;
    let mut y_last = *y;
    let mut rhs_evals = 0;
    for i in 0..S {
        let mut rhs = if i == 0 {
            *f0
        } else {
            let mut yi = *y;
            for j in 0..i {
                let a = tab.a[i][j];
                if a != 0.0 {
                    for c in 0..N {
                        yi[c] += a * u[j][c];
                    }
                }
            }
            rhs_evals += 1;
            let r = system.rhs(t + tab.nodes[i] * h, &yi);
            y_last = yi;
            r
        };
        for j in 0..i {
            let c = tab.c[i][j];
            if c != 0.0 {
                let s = c * inv_h;
                for k in 0..N {
                    rhs[k] += s * u[j][k];
                }
            }
        }
        if *has_ft && tab.gamma_sum[i] != 0.0 {
            let s = tab.gamma_sum[i] * h;
            for k in 0..N {
                rhs[k] += s * ft[k];
            }
        }
        lu.solve_mut(&mut rhs);
        u[i] = rhs;
    }
    let y1 = if stiffly_accurate(tab) {
        let mut y1 = y_last;
        for k in 0..N {
            y1[k] = y_last[k] + u[S - 1][k];
        }
        y1
    } else {
        let mut y1 = *y;
        for i in 0..S {
            if tab.m[i] != 0.0 {
                for k in 0..N {
                    y1[k] += tab.m[i] * u[i][k];
                }
            }
        }
        y1
    };
    (y1, error_estimate(tab, u), rhs_evals)
}

/// Σ e_i u_i from zero, stage by stage.
// Index loops: one component at a time, as the lanes do it.
#[allow(clippy::needless_range_loop)]
#[inline]
pub(crate) fn error_estimate<const N: usize, const S: usize>(
    tab: &RosenbrockTableau<S>,
    u: &[SVector<f64, N>; S],
) -> SVector<f64, N> {
    let mut err = SVector::<f64, N>::zeros();
    for i in 0..S {
        let e = tab.e[i];
        if e != 0.0 {
            for k in 0..N {
                err[k] += e * u[i][k];
            }
        }
    }
    err
}

/// The interpolant of a step of size `h` from (t, y) to y1 with stages `u`.
#[inline]
pub(crate) fn dense_output<const N: usize, const S: usize>(
    tab: &RosenbrockTableau<S>,
    t: f64,
    h: f64,
    y: &SVector<f64, N>,
    y1: &SVector<f64, N>,
    u: &[SVector<f64, N>; S],
) -> DenseStep<N> {
    let mut out = DenseStep::constant(t, *y);
    dense_output_into(tab, t, h, y, y1, u, &mut out);
    out
}

/// [`dense_output`] written into `out`.
#[inline]
pub(crate) fn dense_output_into<const N: usize, const S: usize>(
    tab: &RosenbrockTableau<S>,
    t: f64,
    h: f64,
    y: &SVector<f64, N>,
    y1: &SVector<f64, N>,
    u: &[SVector<f64, N>; S],
    out: &mut DenseStep<N>,
) {
    let mut q = [SVector::<f64, N>::zeros(); 3];
    for (qk, dk) in q.iter_mut().zip(&tab.dense) {
        for (ui, &d) in u.iter().zip(dk) {
            if d != 0.0 {
                qk.axpy(d, ui, 1.0);
            }
        }
    }
    let [q1, q2, q3] = q;
    // (1−θ) y0 + θ (y1 + (1−θ)(q1 + θ (q2 + θ q3))) in monomials:
    // y0 + θ (y1 − y0 + q1) + θ² (q2 − q1) + θ³ (q3 − q2) − θ⁴ q3.
    let coeffs = out.reset(t, t + h, y1);
    coeffs[0] = *y;
    coeffs[1] = y1 - y + q1;
    coeffs[2] = q2 - q1;
    coeffs[3] = q3 - q2;
    coeffs[4] = -q3;
}
