//! The lanes give the scalar path's results bit for bit: every design of
//! the 729-run grid on every instruction set this CPU has, the reference
//! cases (spool lag, end stops, dead band...), every Rosenbrock method,
//! failing and invalid designs, coupled designs integrated as joint
//! systems, and with the reuse cache.

use nalgebra::{Const, DimMin};
use pneuma_core::config::params_from_file;
use pneuma_core::model::{PneumaticModel, N_LAG, N_STATIC};
use pneuma_core::ode::{integrate, integrate_lanes, Isa, LaneProblem, Method};
use pneuma_core::params::Profile;
use pneuma_core::simulate::{
    joint_on_lanes, joint_problem, simulate_many, simulate_reusing, AxisCache, DEFAULT_REUSE_BUDGET,
};
use pneuma_core::{simulate, Params, Run, SimulationError};
use std::ops::ControlFlow;

const CASES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/reference/cases/"
);

/// The 3^6 grid of studies/grid-729.toml: bores and strokes of both
/// cylinders, both supply pressures.
fn grid_729() -> Vec<Params> {
    let bores = [(25e-5, 18e-5), (49e-5, 30e-5), (64e-5, 45e-5)];
    let strokes = [0.1, 0.2, 0.3];
    let supply_a = [601325.0, 701325.0, 801325.0];
    let supply_b = [151325.0, 201325.0, 251325.0];
    let mut out = Vec::new();
    for i in 0..729usize {
        let d = |k: u32| (i / 3usize.pow(k)) % 3;
        let mut p = Params::default();
        (p.cylinder_a.area_cap, p.cylinder_a.area_rod) = bores[d(5)];
        p.cylinder_a.stroke = strokes[d(4)];
        (p.cylinder_b.area_cap, p.cylinder_b.area_rod) = bores[d(3)];
        p.cylinder_b.stroke = strokes[d(2)];
        p.cylinder_a.supply_pressure = supply_a[d(1)];
        p.cylinder_b.supply_pressure = supply_b[d(0)];
        out.push(p);
    }
    out
}

/// Every reference case (uncoupled and coupled, with end stops, spool lag,
/// dead band, the physical profile...).
fn reference_cases() -> Vec<Params> {
    let mut names: Vec<_> = std::fs::read_dir(CASES)
        .expect("cases folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    names
        .iter()
        .map(|p| params_from_file(p).expect("a case"))
        .collect()
}

/// A result as text: Debug prints every f64 to its shortest round trip, so
/// equal texts are equal bits.
fn text(r: &Result<Run, SimulationError>) -> String {
    format!("{r:?}")
}

/// Compares the lanes on every available instruction set with `simulate`;
/// returns the scalar results.
fn assert_same(designs: &[Params], what: &str) -> Vec<Result<Run, SimulationError>> {
    let results: Vec<_> = designs.iter().map(simulate).collect();
    let scalar: Vec<String> = results.iter().map(text).collect();
    for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
        let lanes = simulate_many(designs, None, Some(isa));
        assert_eq!(lanes.len(), designs.len());
        for (i, (l, s)) in lanes.iter().zip(&scalar).enumerate() {
            assert_eq!(&text(l), s, "{what}, design {i}, {}", isa.name());
        }
    }
    results
}

#[test]
fn grid_729_is_bit_identical_on_every_isa() {
    let runs = assert_same(&grid_729(), "grid-729");
    // The grid has designs that move and designs that do not: both kinds
    // were compared.
    let moved = runs
        .iter()
        .filter(|r| r.as_ref().is_ok_and(|r| r.metrics.moved))
        .count();
    assert!(
        moved > 0 && moved < runs.len(),
        "{moved} of {} moved",
        runs.len()
    );
}

#[test]
fn reference_cases_and_every_rosenbrock_method_are_bit_identical() {
    let cases = reference_cases();
    let _ = assert_same(&cases, "reference cases");
    for method in [Method::Rodas4p2, Method::Rodas5p, Method::Dopri5] {
        let mut designs: Vec<Params> = cases.clone();
        designs.extend(grid_729().into_iter().step_by(41));
        for p in &mut designs {
            p.simulation.method = method;
        }
        let _ = assert_same(&designs, &format!("{method}"));
    }
}

#[test]
fn failures_are_the_scalar_failures() {
    let grid = grid_729();
    let mut designs = Vec::new();
    // Step budgets that run out at different points of different axes.
    for (k, budget) in [3, 40, 90, 150, 400].into_iter().enumerate() {
        let mut p = grid[k * 97].clone();
        p.simulation.max_steps = budget;
        designs.push(p);
    }
    // An invalid design, a zero horizon, and a good one between them.
    let mut bad = grid[5].clone();
    bad.cylinder_a.stroke = -1.0;
    designs.push(bad);
    designs.push(grid[6].clone());
    let mut short = grid[7].clone();
    short.simulation.t_end = 1e-3;
    designs.push(short);
    let runs = assert_same(&designs, "failures");
    let failed = runs.iter().filter(|r| r.is_err()).count();
    assert!(failed >= 4, "{failed} of {} failed", runs.len());
}

#[test]
fn with_the_cache_each_axis_is_integrated_once() {
    let grid = grid_729();
    let scalar_cache = AxisCache::new(DEFAULT_REUSE_BUDGET);
    let scalar: Vec<String> = grid
        .iter()
        .map(|p| text(&simulate_reusing(p, &scalar_cache)))
        .collect();
    let cache = AxisCache::new(DEFAULT_REUSE_BUDGET);
    let mut lanes = Vec::new();
    // In batches, as a sweep hands them over: later batches hit the cache.
    for batch in grid.chunks(100) {
        lanes.extend(simulate_many(batch, Some(&cache), Some(Isa::detect())));
    }
    for (i, (l, s)) in lanes.iter().zip(&scalar).enumerate() {
        assert_eq!(&text(l), s, "design {i}");
    }
    // 27 distinct axes A (bore, stroke, supply) times B's 3 bores and 3
    // strokes in A's moving mass... the count the scalar path integrates,
    // at most: each distinct job is integrated once per batch.
    let (_, scalar_misses) = scalar_cache.counts();
    let (_, misses) = cache.counts();
    assert!(misses <= scalar_misses, "{misses} > {scalar_misses}");
    assert!(misses > 0);
}

/// Coupled designs of the 729-run grid: the physical profile, or the paper
/// profile with `coupled = true`; a third with spool lag (the 12-state
/// joint system), some on other Rosenbrock methods in the same batch, some
/// with a horizon too short to settle in.
fn coupled_designs() -> Vec<Params> {
    grid_729()
        .into_iter()
        .step_by(11)
        .enumerate()
        .map(|(k, mut p)| {
            if k % 4 == 3 {
                p.options.coupled = Some(true);
            } else {
                p.profile = Profile::Physical;
            }
            if k % 3 == 1 {
                p.cylinder_a.valve.time_constant = 4e-3;
                p.cylinder_b.valve.time_constant = 2e-3 * (k % 2) as f64;
            }
            if k % 5 == 4 {
                p.simulation.t_end = 1.0;
            }
            p.simulation.method = match k % 7 {
                5 => Method::Rodas4p2,
                6 => Method::Rodas5p,
                _ => p.simulation.method,
            };
            p
        })
        .collect()
}

#[test]
fn coupled_designs_are_bit_identical_on_every_isa() {
    let designs = coupled_designs();
    assert!(designs.iter().all(|p| p.resolved_options().coupled));
    let lag = designs.iter().filter(|p| p.has_spool_lag()).count();
    assert!(lag > 10 && lag < designs.len() - 10, "{lag} with spool lag");
    let runs = assert_same(&designs, "coupled");
    let ok: Vec<&Run> = runs.iter().filter_map(|r| r.as_ref().ok()).collect();
    assert_eq!(ok.len(), runs.len(), "every coupled design runs");
    let moved = ok.iter().filter(|r| r.metrics.moved).count();
    let settled = ok.iter().filter(|r| r.metrics.settled).count();
    assert!(
        moved > 0 && moved < ok.len(),
        "{moved} of {} moved",
        ok.len()
    );
    assert!(
        settled > 0 && settled < moved,
        "{settled} of {moved} moving designs settled"
    );
}

#[test]
fn coupled_failures_are_the_scalar_failures() {
    let coupled = coupled_designs();
    let mut designs = Vec::new();
    // Step budgets that run out at different points, with and without lag.
    for (k, budget) in [2, 30, 75, 120, 260, 500].into_iter().enumerate() {
        let mut p = coupled[k * 5 + 1].clone();
        p.simulation.max_steps = budget;
        designs.push(p);
        let mut p = coupled[k * 5 + 2].clone();
        p.simulation.max_steps = budget;
        designs.push(p);
    }
    // A horizon too short to settle, a zero horizon, an invalid design, a
    // good one between them.
    let mut short = coupled[4].clone();
    short.simulation.t_end = 0.05;
    designs.push(short);
    let mut zero = coupled[5].clone();
    zero.simulation.t_end = 0.0;
    designs.push(zero);
    let mut bad = coupled[6].clone();
    bad.cylinder_b.stroke = -1.0;
    designs.push(bad);
    designs.push(coupled[7].clone());
    let runs = assert_same(&designs, "coupled failures");
    let failed = runs.iter().filter(|r| r.is_err()).count();
    assert!(failed >= 6, "{failed} of {} failed", runs.len());
}

/// The joint systems of `designs` (all of `N` states and one method) on
/// the lanes of every available instruction set, sweeps using them or not
/// ([`joint_on_lanes`]): every step the same bits as `integrate`'s.
fn assert_joint_steps<const N: usize>(designs: &[&Params])
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let systems: Vec<PneumaticModel<N>> = designs
        .iter()
        .map(|p| PneumaticModel::new(p).expect("a joint model"))
        .collect();
    let problems: Vec<LaneProblem<'_, N, PneumaticModel<N>>> = systems
        .iter()
        .zip(designs)
        .map(|(system, p)| joint_problem(system, &p.simulation))
        .collect();
    let method = designs[0].simulation.method;
    let scalar: Vec<(Vec<String>, String)> = problems
        .iter()
        .map(|q| {
            let mut steps = Vec::new();
            let r = integrate(method, q.system, q.t0, q.y0, q.t_end, &q.options, |s| {
                steps.push(format!("{s:?}"));
                ControlFlow::Continue(())
            });
            (steps, format!("{r:?}"))
        })
        .collect();
    assert!(scalar.iter().map(|(s, _)| s.len()).sum::<usize>() > 100 * designs.len());
    for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
        let mut steps = vec![Vec::new(); problems.len()];
        let out = integrate_lanes(method, isa, &problems, |i, s| {
            steps[i].push(format!("{s:?}"))
        })
        .expect("a Rosenbrock method");
        for (i, ((s, r), (ls, lr))) in scalar.iter().zip(steps.iter().zip(&out)).enumerate() {
            assert!(s == ls, "{N} states, {}, design {i}: steps", isa.name());
            assert_eq!(
                r,
                &format!("{lr:?}"),
                "{N} states, {}, design {i}",
                isa.name()
            );
        }
    }
}

#[test]
fn joint_systems_take_the_scalar_steps_on_every_isa() {
    let designs = coupled_designs();
    let of = |lag: bool| -> Vec<&Params> {
        designs
            .iter()
            .filter(|p| p.has_spool_lag() == lag && p.simulation.method == Method::Rodas4)
            .collect()
    };
    let (statics, lags) = (of(false), of(true));
    assert!(statics.len() > 10 && lags.len() > 10);
    assert_joint_steps::<N_STATIC>(&statics);
    assert_joint_steps::<N_LAG>(&lags);
    assert!(joint_on_lanes(Isa::Avx2));
}
