//! One step of a (linearly implicit) Rosenbrock method: Rodas4 (default),
//! Rodas4P2 or Rodas5P.
//!
//! A Rosenbrock method replaces the Newton iterations of an implicit
//! Runge-Kutta method by one linear solve per stage with the exact Jacobian:
//! one LU decomposition of W = I/(γh) − J per step, then one
//! back-substitution per stage (six for Rodas4 and Rodas4P2, eight for
//! Rodas5P). This makes it robust on very stiff problems (all three are
//! L-stable) at the cost of requiring an accurate Jacobian.

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::dense::{DenseStep, DENSE_TERMS};
use super::linear::{Structure, StructuredLu};
use super::problem::OdeSystem;
use super::tableau::RosenbrockTableau;

/// The outcome of one Rosenbrock trial step.
#[derive(Clone, Copy, Debug)]
pub struct RosenbrockStep<const N: usize> {
    /// Propagated solution at t + h.
    pub y1: SVector<f64, N>,
    /// Local error estimate (solution minus embedded solution).
    pub err: SVector<f64, N>,
    /// Interpolant over [t, t + h].
    pub dense: DenseStep<N>,
    /// Right-hand-side evaluations spent (f at t is supplied by the caller).
    pub rhs_evals: usize,
}

/// One step of size `h` of the Rosenbrock method `tab` (transformed form,
/// see [`RosenbrockTableau`]) from (t, y), without any step-size logic: the
/// building block the solver's step loop uses, exposed for tests and
/// experiments.
///
/// `f0` = f(t, y), `jac` = ∂f/∂y(t, y) and `ft` = ∂f/∂t(t, y) are supplied
/// by the caller so that they can be reused when a step is retried with a
/// smaller h. Returns `None` if W = I/(γh) − J is singular.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn rosenbrock_step<const N: usize, const S: usize, Sys: OdeSystem<N>>(
    tab: &RosenbrockTableau<S>,
    system: &Sys,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    jac: &SMatrix<f64, N, N>,
    ft: &SVector<f64, N>,
    h: f64,
) -> Option<RosenbrockStep<N>>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let structure = Structure::detect(jac);
    let mut u = [SVector::<f64, N>::zeros(); S];
    let mut lu = StructuredLu::new();
    let (y1, err, rhs_evals) = trial_step(
        tab, system, t, y, f0, jac, &structure, ft, h, &mut lu, &mut u,
    )?;
    Some(RosenbrockStep {
        y1,
        err,
        dense: dense_output(tab, t, h, y, &y1, &u),
        rhs_evals,
    })
}

/// The stages of one step into `u` (`lu` is work space), and (y1, error estimate, rhs
/// evaluations). The driver keeps `u` and forms the interpolant with
/// [`dense_output`] for accepted steps only.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn trial_step<const N: usize, const S: usize, Sys: OdeSystem<N>>(
    tab: &RosenbrockTableau<S>,
    system: &Sys,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    jac: &SMatrix<f64, N, N>,
    structure: &Structure<N>,
    ft: &SVector<f64, N>,
    h: f64,
    lu: &mut StructuredLu<N>,
    u: &mut [SVector<f64, N>; S],
) -> Option<(SVector<f64, N>, SVector<f64, N>, usize)> {
    // W = I/(γh) − J, factorised once for all stages (into `lu`).
    if !lu.refactor(jac, 1.0 / (tab.gamma * h), structure) {
        return None;
    }
    let inv_h = 1.0 / h;
    let has_ft = ft.iter().any(|&v| v != 0.0);
    // Stiffly accurate methods (all three Rodas) evaluate the last stage at
    // the embedded solution and y1 = that + u_S: the sum of the m_i u_i is
    // already known then.
    let stiffly_accurate = tab.m[S - 1] == 1.0 && (0..S - 1).all(|j| tab.m[j] == tab.a[S - 1][j]);
    let mut y_last = *y;
    let mut rhs_evals = 0;
    for i in 0..S {
        let mut rhs = if i == 0 {
            *f0
        } else {
            let mut yi = *y;
            for (j, uj) in u.iter().enumerate().take(i) {
                let a = tab.a[i][j];
                if a != 0.0 {
                    yi.axpy(a, uj, 1.0);
                }
            }
            rhs_evals += 1;
            let r = system.rhs(t + tab.nodes[i] * h, &yi);
            y_last = yi;
            r
        };
        for (j, uj) in u.iter().enumerate().take(i) {
            let c = tab.c[i][j];
            if c != 0.0 {
                rhs.axpy(c * inv_h, uj, 1.0);
            }
        }
        if has_ft && tab.gamma_sum[i] != 0.0 {
            rhs.axpy(tab.gamma_sum[i] * h, ft, 1.0);
        }
        lu.solve_mut(&mut rhs);
        u[i] = rhs;
    }
    let y1 = if stiffly_accurate && S > 1 {
        y_last + u[S - 1]
    } else {
        let mut y1 = *y;
        for (i, ui) in u.iter().enumerate() {
            if tab.m[i] != 0.0 {
                y1.axpy(tab.m[i], ui, 1.0);
            }
        }
        y1
    };
    let mut err = SVector::<f64, N>::zeros();
    for (i, ui) in u.iter().enumerate() {
        if tab.e[i] != 0.0 {
            err.axpy(tab.e[i], ui, 1.0);
        }
    }
    Some((y1, err, rhs_evals))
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
    let mut coeffs = [SVector::<f64, N>::zeros(); DENSE_TERMS];
    coeffs[0] = *y;
    coeffs[1] = y1 - y + q1;
    coeffs[2] = q2 - q1;
    coeffs[3] = q3 - q2;
    coeffs[4] = -q3;
    DenseStep::new(t, t + h, coeffs, *y1)
}
