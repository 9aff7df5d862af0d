//! The integrators on the shared test problems of
//! `pneuma_core::ode::problems` (the same systems the crate's tests check
//! against the Bari test set's references): one whole integration per
//! method and problem, at the tolerances of those tests (rtol 1e-6; 1e-10
//! for Arenstorf). Speed claims about the integrators live here, not in
//! tests.
//!
//! Each problem has a peer in the same criterion group: diffsol (crates.io
//! `diffsol` 0.19, nalgebra dense LU, through `pneuma_bench::diffsol_peer`)
//! on the very same `OdeSystem` (its rhs and analytic Jacobian), from the
//! same state, to the same end time, with the same rtol and per-component
//! atol: `rodas4/hires` against `diffsol-bdf/hires` reads as a ratio. The
//! stiff problems get diffsol's BDF and ESDIRK3(4); Arenstorf (non-stiff,
//! DOPRI5's problem) its explicit Tsit5(4).
//!
//! Before any timing, each peer's state at the end time is checked against
//! pneuma's Rodas4 (DOPRI5 for Arenstorf) within a bound made from the
//! difference measured ([`MEASURED`]): a smoke test, also run by CI's
//! `cargo bench -- --test`, that both solved the same problem.

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion};
use diffsol::{OdeEquationsImplicit, OdeSolverMethod, OdeSolverProblem};
use nalgebra::SVector;
use pneuma_bench::diffsol_peer::{self, LS};
use pneuma_core::ode::problems::{Arenstorf, FrictionOscillators, Hires, Robertson, VanDerPol};
use pneuma_core::ode::{integrate, Method, OdeSystem, SolverOptions, Stats};
use std::hint::black_box;
use std::ops::ControlFlow;

// diffsol's nalgebra backend, as `diffsol_peer::problem` builds it.
type M = diffsol::NalgebraMat<f64>;
type V = diffsol::NalgebraVec<f64>;
type C = diffsol::NalgebraContext;

/// The Rosenbrock methods timed on the stiff problems.
const ROSENBROCK: [Method; 3] = [Method::Rodas4, Method::Rodas4p2, Method::Rodas5p];

/// Each peer's state at the end time against pneuma's (`methods[0]` of
/// its case), in error scales `rtol |y| + atol` per component, worst
/// component; measured 2026-12-15 (printed by every run of this bench).
/// Both are global errors of methods held to a local tolerance, and two
/// problems amplify them: in `friction-oscillators` one oscillator is
/// nearly stuck at t = 5 s, its velocity (-4e-6 m/s, a few times the
/// tanh regularisation speed) ill-conditioned, while every position
/// agrees within a few scales; the Arenstorf orbit passes close to the
/// moon twice (7e5 scales there are 7e-5 in a state of size 1).
#[rustfmt::skip]
const MEASURED: &[(&str, f64)] = &[
    ("diffsol-bdf/robertson", 2.90),
    ("diffsol-esdirk34/robertson", 7.44),
    ("diffsol-bdf/hires", 5.10),
    ("diffsol-esdirk34/hires", 71.5),
    ("diffsol-bdf/van-der-pol", 4.48),
    ("diffsol-esdirk34/van-der-pol", 3.02),
    ("diffsol-bdf/friction-oscillators", 15.9),
    ("diffsol-esdirk34/friction-oscillators", 1458.0),
    ("diffsol-tsit45/arenstorf", 7.09e5),
];

/// The smoke bound of a measured difference: 10x it (another libm or
/// compiler moves a step sequence, and a global error, by a factor of up
/// to a few) plus 10 scales. A peer that solved another problem (another
/// horizon, system or tolerance) is off by orders of magnitude more.
fn agreement_bound(measured: f64) -> f64 {
    10.0 * measured + 10.0
}

/// One test problem: a system, its start and end, and the tolerances both
/// solvers get.
struct Case<const N: usize, S> {
    name: &'static str,
    system: S,
    y0: SVector<f64, N>,
    t_end: f64,
    rtol: f64,
    atol: SVector<f64, N>,
}

/// diffsol's methods used as peers.
#[derive(Clone, Copy, Debug)]
enum Peer {
    Bdf,
    Esdirk34,
    Tsit45,
}

impl Peer {
    fn name(self) -> &'static str {
        match self {
            Peer::Bdf => "diffsol-bdf",
            Peer::Esdirk34 => "diffsol-esdirk34",
            Peer::Tsit45 => "diffsol-tsit45",
        }
    }
}

/// One pneuma integration of the case with `method`: the state at t_end.
fn pneuma_solve<const N: usize, S: OdeSystem<N>>(
    method: Method,
    case: &Case<N, S>,
    opts: &SolverOptions<N>,
) -> (SVector<f64, N>, Stats)
where
    nalgebra::Const<N>: nalgebra::DimMin<nalgebra::Const<N>, Output = nalgebra::Const<N>>,
{
    let mut y = case.y0;
    let stats = integrate(method, &case.system, 0.0, case.y0, case.t_end, opts, |s| {
        y = *s.y1();
        ControlFlow::Continue(())
    })
    .unwrap_or_else(|e| panic!("{method}/{}: {e}", case.name));
    (y, stats)
}

/// One diffsol integration of `problem` to `t_end` with `peer`, the
/// solver's construction included: the state at t_end.
fn peer_solve<'a, Eqn>(problem: &'a OdeSolverProblem<Eqn>, peer: Peer, t_end: f64) -> Vec<f64>
where
    Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
{
    fn to_end<'a, Eqn, S>(mut solver: S, t_end: f64) -> Vec<f64>
    where
        Eqn: OdeEquationsImplicit<M = M, V = V, T = f64, C = C> + 'a,
        S: OdeSolverMethod<'a, Eqn>,
    {
        diffsol_peer::drive(&mut solver, t_end, |_, _, _| {}).expect("diffsol solve");
        solver.state().y.batch_as_slice(0).to_vec()
    }
    let built = "diffsol solver";
    match peer {
        Peer::Bdf => to_end(problem.bdf::<LS>().expect(built), t_end),
        Peer::Esdirk34 => to_end(problem.esdirk34::<LS>().expect(built), t_end),
        Peer::Tsit45 => to_end(problem.tsit45().expect(built), t_end),
    }
}

/// The largest difference of `peer` from `ours`, in error scales
/// `rtol |ours| + atol` per component.
fn scaled_difference<const N: usize>(
    ours: &SVector<f64, N>,
    peer: &[f64],
    rtol: f64,
    atol: &SVector<f64, N>,
) -> f64 {
    assert_eq!(peer.len(), N, "the peer's state has N components");
    (0..N)
        .map(|i| (peer[i] - ours[i]).abs() / (rtol * ours[i].abs() + atol[i]))
        .fold(0.0, f64::max)
}

/// Benchmarks `methods` and `peers` on one case, after checking that each
/// peer ends where `methods[0]` does.
fn bench_case<const N: usize, S: OdeSystem<N>>(
    g: &mut BenchmarkGroup<WallTime>,
    case: &Case<N, S>,
    methods: &[Method],
    peers: &[Peer],
) where
    nalgebra::Const<N>: nalgebra::DimMin<nalgebra::Const<N>, Output = nalgebra::Const<N>>,
{
    let opts = SolverOptions::new(case.rtol, case.atol);
    let problem = diffsol_peer::problem(&case.system, case.y0, case.rtol, &case.atol);
    let (ours, _) = pneuma_solve(methods[0], case, &opts);
    for &peer in peers {
        let who = format!("{}/{}", peer.name(), case.name);
        let theirs = peer_solve(&problem, peer, case.t_end);
        let d = scaled_difference(&ours, &theirs, case.rtol, &case.atol);
        eprintln!("{who} ends {d:.3e} error scales from {}", methods[0]);
        let measured = MEASURED.iter().find(|(n, _)| *n == who).map(|m| m.1);
        let bound = agreement_bound(measured.unwrap_or_else(|| panic!("{who}: no measured row")));
        assert!(
            d <= bound,
            "{who}: {d:.3e} error scales (bound {bound:.3e}): {theirs:?} against {}'s {ours:?}",
            methods[0]
        );
    }
    for &method in methods {
        g.bench_function(format!("{method}/{}", case.name), |b| {
            b.iter(|| pneuma_solve(method, black_box(case), &opts))
        });
    }
    for &peer in peers {
        g.bench_function(format!("{}/{}", peer.name(), case.name), |b| {
            b.iter(|| peer_solve(&problem, peer, black_box(case.t_end)))
        });
    }
}

fn problems(c: &mut Criterion) {
    let mut g = c.benchmark_group("problems");
    let rtol = 1e-6;
    let stiff = [Peer::Bdf, Peer::Esdirk34];
    let robertson = Case {
        name: "robertson",
        system: Robertson,
        y0: Robertson::initial_state(),
        t_end: Robertson::T_END,
        rtol,
        atol: SVector::<f64, 3>::new(1e-10, 1e-16, 1e-10) * rtol,
    };
    bench_case(&mut g, &robertson, &ROSENBROCK, &stiff);
    let hires = Case {
        name: "hires",
        system: Hires,
        y0: Hires::initial_state(),
        t_end: Hires::T_END,
        rtol,
        atol: SVector::repeat(1e-4 * rtol),
    };
    bench_case(&mut g, &hires, &ROSENBROCK, &stiff);
    let vdp = Case {
        name: "van-der-pol",
        system: VanDerPol,
        y0: VanDerPol::initial_state(),
        t_end: VanDerPol::T_END,
        rtol,
        atol: SVector::repeat(rtol),
    };
    bench_case(&mut g, &vdp, &ROSENBROCK, &stiff);
    let friction = Case {
        name: "friction-oscillators",
        system: FrictionOscillators,
        y0: SVector::zeros(),
        t_end: 5.0,
        rtol,
        atol: SVector::repeat(1e-9),
    };
    bench_case(&mut g, &friction, &ROSENBROCK, &stiff);
    let arenstorf = Case {
        name: "arenstorf",
        system: Arenstorf,
        y0: Arenstorf::initial_state(),
        t_end: Arenstorf::PERIOD,
        rtol: 1e-10,
        atol: SVector::repeat(1e-12),
    };
    bench_case(&mut g, &arenstorf, &[Method::Dopri5], &[Peer::Tsit45]);
    g.finish();
}

criterion_group!(benches, problems);
criterion_main!(benches);
