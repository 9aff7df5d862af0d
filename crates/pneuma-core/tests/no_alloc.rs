//! The integrator loop allocates nothing: once a `Solver` is built, its
//! `step()` calls (accepted and rejected trial steps, LU factorisations,
//! dense output) touch no heap. A counting global allocator checks it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use pneuma_core::model::{
    absolute_tolerances, axis_absolute_tolerances, uncoupled_axes, AxisSystem, PneumaticModel,
    AXIS_LAG, AXIS_STATIC, N_LAG, N_STATIC,
};
use pneuma_core::ode::{integrate_lanes, AnySolver, Isa, LaneProblem, Method, SolverOptions};
use pneuma_core::{Params, Profile};

struct Counting;

thread_local! {
    /// Allocations made by this thread. Counting per thread keeps the test
    /// harness's own threads (output capture, timers) out of the count;
    /// const-initialised, so reading it never allocates.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Steps a built solver `steps` times (or to t_end) and returns the
/// allocations counted meanwhile and the steps taken.
fn allocations_while_stepping<const N: usize>(
    p: &Params,
    method: Method,
    t_end: f64,
    steps: usize,
) -> (usize, usize)
where
    nalgebra::Const<N>: nalgebra::DimMin<nalgebra::Const<N>, Output = nalgebra::Const<N>>,
{
    let model = PneumaticModel::<N>::new(p).expect("N matches the spool lag");
    let options = SolverOptions::new(
        p.simulation.rtol,
        absolute_tolerances::<N>(p.simulation.atol_position),
    )
    .with_max_steps(10_000_000);
    let mut solver =
        AnySolver::new(method, &model, 0.0, model.initial_state(), t_end, &options).unwrap();
    let before = allocations();
    let mut taken = 0;
    for _ in 0..steps {
        match solver.step().unwrap() {
            Some(s) => {
                std::hint::black_box(s);
                taken += 1;
            }
            None => break,
        }
    }
    (allocations() - before, taken)
}

// The counter is per thread, so only this test's own allocations count.
#[test]
fn solver_steps_allocate_nothing() {
    // The counter is live.
    let before = allocations();
    std::hint::black_box(vec![0u8; 16]);
    assert!(allocations() > before);
    let paper = Params {
        profile: Profile::Paper,
        ..Params::default()
    };
    let physical = Params {
        profile: Profile::Physical,
        ..Params::default()
    };
    // The whole paper run with Rodas4 (463 steps, rejections included).
    let (allocs, taken) =
        allocations_while_stepping::<N_STATIC>(&paper, Method::Rodas4, 5.0, 100_000);
    assert!(taken > 400, "{taken} steps");
    assert_eq!(
        allocs, 0,
        "Rodas4 paper: {allocs} allocations in {taken} steps"
    );
    let (allocs, taken) =
        allocations_while_stepping::<N_STATIC>(&physical, Method::Rodas4, 5.0, 100_000);
    assert!(taken > 50);
    assert_eq!(
        allocs, 0,
        "Rodas4 physical: {allocs} allocations in {taken} steps"
    );
    // Rodas4P2 and Rodas5P, the whole paper run.
    for method in [Method::Rodas4p2, Method::Rodas5p] {
        let (allocs, taken) = allocations_while_stepping::<N_STATIC>(&paper, method, 5.0, 100_000);
        assert!(taken > 100, "{method}: {taken} steps");
        assert_eq!(
            allocs, 0,
            "{method} paper: {allocs} allocations in {taken} steps"
        );
    }
    // DOPRI5: a few thousand steps of the stiff start.
    let (allocs, taken) =
        allocations_while_stepping::<N_STATIC>(&paper, Method::Dopri5, 5.0, 5_000);
    assert_eq!(taken, 5_000);
    assert_eq!(allocs, 0, "DOPRI5: {allocs} allocations in {taken} steps");
    // The 12-state model with spool lag.
    let mut lag = paper.clone();
    lag.cylinder_a.valve.time_constant = 2e-3;
    lag.cylinder_b.valve.time_constant = 2e-3;
    let (allocs, taken) = allocations_while_stepping::<N_LAG>(&lag, Method::Rodas4, 1.0, 100_000);
    assert!(taken > 10);
    assert_eq!(
        allocs, 0,
        "Rodas4 with spool lag: {allocs} allocations in {taken} steps"
    );
}

/// [`allocations_while_stepping`] for one axis of an uncoupled model
/// integrated on its own (the default path of the paper profile).
fn axis_allocations_while_stepping<const M: usize>(p: &Params, axis: usize) -> (usize, usize)
where
    nalgebra::Const<M>: nalgebra::DimMin<nalgebra::Const<M>, Output = nalgebra::Const<M>>,
{
    let (model, mass) = uncoupled_axes(p).unwrap()[axis].clone();
    let system = AxisSystem::<M>::new(model, mass);
    let options = SolverOptions::new(
        p.simulation.rtol,
        axis_absolute_tolerances::<M>(p.simulation.atol_position),
    );
    let mut solver = AnySolver::new(
        Method::Rodas4,
        &system,
        0.0,
        system.initial_state(),
        p.simulation.t_end,
        &options,
    )
    .unwrap();
    let before = allocations();
    let mut taken = 0;
    while let Some(s) = solver.step().unwrap() {
        std::hint::black_box(s);
        taken += 1;
    }
    (allocations() - before, taken)
}

#[test]
fn axis_solver_steps_allocate_nothing() {
    let paper = Params::default();
    for axis in [0, 1] {
        let (allocs, taken) = axis_allocations_while_stepping::<AXIS_STATIC>(&paper, axis);
        assert!(taken > 20, "axis {axis}: {taken} steps");
        assert_eq!(
            allocs, 0,
            "axis {axis}: {allocs} allocations in {taken} steps"
        );
    }
    let mut lag = paper.clone();
    lag.cylinder_a.valve.time_constant = 2e-3;
    let (allocs, taken) = axis_allocations_while_stepping::<AXIS_LAG>(&lag, 0);
    assert!(taken > 20, "{taken} steps");
    assert_eq!(
        allocs, 0,
        "spool lag: {allocs} allocations in {taken} steps"
    );
}

/// Allocations while `integrate_lanes` runs axis problems to `t_end`
/// (the systems built beforehand), and the accepted steps seen.
fn lane_allocations(p: &Params, isa: Isa, t_end: f64) -> (usize, usize) {
    let systems: Vec<AxisSystem<AXIS_STATIC>> = (0..12)
        .map(|k| {
            let (model, mass) = uncoupled_axes(p).unwrap()[k % 2].clone();
            AxisSystem::new(model, mass * (1.0 + 0.05 * k as f64))
        })
        .collect();
    let options = SolverOptions::new(
        p.simulation.rtol,
        axis_absolute_tolerances::<AXIS_STATIC>(p.simulation.atol_position),
    );
    let problems: Vec<_> = systems
        .iter()
        .map(|system| LaneProblem {
            system,
            t0: 0.0,
            y0: system.initial_state(),
            t_end,
            options,
        })
        .collect();
    let mut steps = 0;
    let before = allocations();
    let out = integrate_lanes(Method::Rodas4, isa, &problems, |_, s| {
        std::hint::black_box(s);
        steps += 1;
    });
    let allocs = allocations() - before;
    assert!(out.unwrap().iter().all(Result::is_ok));
    (allocs, steps)
}

// The lanes allocate once per batch (outcomes, work space), never per
// step: a horizon ten times longer costs not one allocation more.
#[test]
fn lane_steps_allocate_nothing() {
    let paper = Params::default();
    for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
        let (short, short_steps) = lane_allocations(&paper, isa, 0.5);
        let (long, long_steps) = lane_allocations(&paper, isa, 5.0);
        assert!(long_steps > short_steps + 100, "{long_steps} {short_steps}");
        assert_eq!(
            long,
            short,
            "{}: {long} allocations in {long_steps} steps, {short} in {short_steps}",
            isa.name()
        );
    }
}
