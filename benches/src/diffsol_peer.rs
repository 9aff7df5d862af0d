//! The pneuma model solved by diffsol (crates.io `diffsol` 0.19, nalgebra
//! backend, dense LU).
//!
//! diffsol asks for f(y) and the Jacobian action J(y) v. Both call the
//! very `PneumaticModel<10>` methods pneuma's Rodas4 uses. diffsol builds
//! its dense Jacobian from N products J e_j at the same (t, y), so the
//! analytic Jacobian is cached per (t, y): one `jacobian` evaluation per diffsol Jacobian
//! (as pneuma pays), plus N cheap mat-vec products.

use std::cell::RefCell;

use diffsol::{
    NalgebraContext, NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquationsImplicit,
    OdeSolverMethod, OdeSolverProblem, OdeSolverStopReason,
};
use nalgebra::{SMatrix, SVector};
use pneuma_core::model::{idx, N_STATIC};
use pneuma_core::ode::OdeSystem;

type M = NalgebraMat<f64>;
type V = NalgebraVec<f64>;
type C = NalgebraContext;
/// The linear solver diffsol uses here (nalgebra dense LU).
pub type LS = NalgebraLU<f64>;
const N: usize = N_STATIC;

/// diffsol's stiff methods benchmarked against Rodas4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Variable-order BDF (1-5), diffsol's default stiff solver.
    Bdf,
    /// ESDIRK3(4) (Kennedy-Carpenter), diffsol's higher-order SDIRK.
    Esdirk34,
    /// TR-BDF2, diffsol's second-order ESDIRK.
    TrBdf2,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Bdf, Method::Esdirk34, Method::TrBdf2];

    pub fn name(self) -> &'static str {
        match self {
            Method::Bdf => "diffsol-bdf",
            Method::Esdirk34 => "diffsol-esdirk34",
            Method::TrBdf2 => "diffsol-tr-bdf2",
        }
    }
}

/// Builds the diffsol problem for `model` (the pneumatic model or any
/// other [`OdeSystem`] of D states) from `y0` at t = 0 with tolerances
/// `rtol` and per-component `atol`.
pub fn problem<'a, const D: usize, S: OdeSystem<D>>(
    model: &'a S,
    y0: SVector<f64, D>,
    rtol: f64,
    atol: &SVector<f64, D>,
) -> OdeSolverProblem<impl OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a> {
    type Cached<const D: usize> = Option<(f64, SVector<f64, D>, SMatrix<f64, D, D>)>;
    let cache: RefCell<Cached<D>> = RefCell::new(None);
    OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol(atol.iter().copied())
        .rhs_implicit(
            move |x, _p, t, y| {
                let d = model.rhs(t, &SVector::<f64, D>::from_column_slice(x));
                y.copy_from_slice(d.as_slice());
            },
            move |x, _p, t, v, y| {
                let xs = SVector::<f64, D>::from_column_slice(x);
                let mut c = cache.borrow_mut();
                let j = match c.as_ref() {
                    Some((ct, cx, j)) if *ct == t && *cx == xs => *j,
                    _ => {
                        let j = model.jacobian(t, &xs);
                        *c = Some((t, xs, j));
                        j
                    }
                };
                let r = j * SVector::<f64, D>::from_column_slice(v);
                y.copy_from_slice(r.as_slice());
            },
        )
        .init(move |_p, _t, y| y.copy_from_slice(y0.as_slice()), D)
        .build()
        .expect("diffsol problem")
}

/// Work counters of one diffsol solve.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counters {
    pub steps: usize,
    pub error_test_failures: usize,
    pub linear_solver_setups: usize,
    pub newton_iterations: usize,
}

/// Steps `solver` to `t_end`, calling `on_step(solver, t_prev, t)` after
/// every internal step (the solver can interpolate inside [t_prev, t]).
pub fn drive<'a, Eqn, S>(
    solver: &mut S,
    t_end: f64,
    mut on_step: impl FnMut(&S, f64, f64),
) -> Result<Counters, String>
where
    Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    solver.set_stop_time(t_end).map_err(|e| e.to_string())?;
    let mut t_prev = solver.state().t;
    loop {
        let reason = solver.step().map_err(|e| e.to_string())?;
        let t = solver.state().t;
        on_step(solver, t_prev, t);
        t_prev = t;
        if matches!(reason, OdeSolverStopReason::TstopReached) {
            break;
        }
    }
    let s = solver.get_statistics();
    Ok(Counters {
        steps: s.number_of_steps,
        error_test_failures: s.number_of_error_test_failures,
        linear_solver_setups: s.number_of_linear_solver_setups,
        newton_iterations: s.number_of_nonlinear_solver_iterations,
    })
}

/// One whole simulation to `t_end`, returning the final state and the
/// counters (what the benchmark times, with the solver's construction).
pub fn simulate<'a, Eqn>(
    problem: &'a OdeSolverProblem<Eqn>,
    method: Method,
    t_end: f64,
) -> Result<(SVector<f64, N>, Counters), String>
where
    Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
{
    fn run<'a, Eqn, S>(mut s: S, t_end: f64) -> Result<(SVector<f64, N>, Counters), String>
    where
        Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        let c = drive(&mut s, t_end, |_, _, _| {})?;
        let y = SVector::<f64, N>::from_column_slice(s.state().y.batch_as_slice(0));
        Ok((y, c))
    }
    let e = |e: diffsol::DiffsolError| e.to_string();
    match method {
        Method::Bdf => run(problem.bdf::<LS>().map_err(e)?, t_end),
        Method::Esdirk34 => run(problem.esdirk34::<LS>().map_err(e)?, t_end),
        Method::TrBdf2 => run(problem.tr_bdf2::<LS>().map_err(e)?, t_end),
    }
}

/// Accuracy probe: the total position x = x_a + x_b at each of `times`
/// (sorted, within [0, t_end]) from diffsol's interpolant, and the settling
/// time (last exit from the band `band` * |y_final - x(0)| around y_final,
/// located by bisection on the interpolant, as pneuma's metrics do).
pub fn sample_and_settle<'a, Eqn>(
    problem: &'a OdeSolverProblem<Eqn>,
    method: Method,
    t_end: f64,
    times: &[f64],
    band: f64,
) -> Result<(Vec<f64>, f64, Counters), String>
where
    Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
{
    // Pass 1: y_final.
    let (y_end, _) = simulate(problem, method, t_end)?;
    let y_final = y_end[idx::X_A] + y_end[idx::X_B];
    let width = band * y_final.abs();
    fn pass<'a, Eqn, S>(
        mut s: S,
        t_end: f64,
        times: &[f64],
        y_final: f64,
        width: f64,
    ) -> Result<(Vec<f64>, f64, Counters), String>
    where
        Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        let x_at = |s: &S, t: f64| -> f64 {
            let y = s.interpolate(t).expect("interpolate inside the step");
            y.batch_as_slice(0)[idx::X_A] + y.batch_as_slice(0)[idx::X_B]
        };
        let mut xs = Vec::with_capacity(times.len());
        let mut next = 0;
        let mut last_exit = 0.0;
        if let Some(&t) = times.first() {
            if t <= 0.0 {
                xs.push(0.0);
                next = 1;
            }
        }
        let c = drive(&mut s, t_end, |s, t0, t1| {
            while next < times.len() && times[next] <= t1 {
                xs.push(x_at(s, times[next].max(t0)));
                next += 1;
            }
            // Band exits: 16 samples per step, bisection on sign changes.
            let g = |t: f64| (x_at(s, t) - y_final).abs() - width;
            let k = 16;
            let mut ta = t0;
            let mut ga = g(ta);
            for i in 1..=k {
                let tb = if i == k {
                    t1
                } else {
                    t0 + (t1 - t0) * i as f64 / k as f64
                };
                let gb = g(tb);
                if ga > 0.0 && gb <= 0.0 {
                    let (mut lo, mut hi) = (ta, tb);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if g(mid) > 0.0 {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    last_exit = 0.5 * (lo + hi);
                } else if gb > 0.0 {
                    last_exit = last_exit.max(tb);
                }
                ta = tb;
                ga = gb;
            }
        })?;
        Ok((xs, last_exit, c))
    }
    let e = |e: diffsol::DiffsolError| e.to_string();
    match method {
        Method::Bdf => pass(
            problem.bdf::<LS>().map_err(e)?,
            t_end,
            times,
            y_final,
            width,
        ),
        Method::Esdirk34 => pass(
            problem.esdirk34::<LS>().map_err(e)?,
            t_end,
            times,
            y_final,
            width,
        ),
        Method::TrBdf2 => pass(
            problem.tr_bdf2::<LS>().map_err(e)?,
            t_end,
            times,
            y_final,
            width,
        ),
    }
}
