//! Shared fixtures of the pneuma benchmarks, and the diffsol peer: the same
//! `PneumaticModel<10>` (its rhs and analytic Jacobian) solved by diffsol's
//! BDF and SDIRK methods at the same tolerances as pneuma's Rodas4.

pub mod diffsol_peer;

use nalgebra::SVector;
use pneuma_core::model::{absolute_tolerances, PneumaticModel, N_STATIC};
use pneuma_core::{Params, Profile};

/// Default parameters in the given profile.
pub fn params(profile: Profile) -> Params {
    Params {
        profile,
        ..Params::default()
    }
}

/// The model, initial state, rtol and per-component atol pneuma's
/// `simulate` uses for `p` (static spool, 10 states).
pub fn problem(
    p: &Params,
) -> (
    PneumaticModel<N_STATIC>,
    SVector<f64, N_STATIC>,
    f64,
    SVector<f64, N_STATIC>,
) {
    let m = PneumaticModel::<N_STATIC>::new(p).expect("no spool lag");
    let y0 = m.initial_state();
    let atol = absolute_tolerances::<N_STATIC>(p.simulation.atol_position);
    (m, y0, p.simulation.rtol, atol)
}

/// A state in the middle of the paper profile's stroke (both valves open,
/// piston A moving, friction in its steep region): a representative point
/// for the rhs and Jacobian benchmarks.
pub fn mid_stroke_state() -> SVector<f64, N_STATIC> {
    SVector::<f64, N_STATIC>::from_column_slice(&[
        0.03, 0.15, 4.1e5, 2.2e5, 1.0e-5, 2.0e-4, 1.6e5, 1.02e5, 1.5e-4, 2.0e-6,
    ])
}

/// Every `step`-th design of `studies/grid-6561.toml` whose pistons move
/// (the lanes' throughput sample: a design at rest costs a few steps).
pub fn moving_grid_designs(step: usize) -> Vec<Params> {
    moving(grid_6561_designs(), step)
}

/// [`moving_grid_designs`] under the physical profile (coupled: the joint
/// system of 10 states), from every `step`-th design of the grid.
pub fn moving_physical_designs(step: usize) -> Vec<Params> {
    let designs = grid_6561_designs()
        .into_iter()
        .step_by(step)
        .map(|mut p| {
            p.profile = Profile::Physical;
            p
        })
        .collect();
    moving(designs, 1)
}

fn grid_6561_designs() -> Vec<Params> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../studies/grid-6561.toml");
    let study = pneuma_doe::study::Study::from_file(&path).expect("grid-6561");
    (1..=study.run_count())
        .map(|r| study.params(&study.run_spec(r).unwrap(), 0).unwrap())
        .collect()
}

/// Every `step`-th of the `designs` that move.
fn moving(designs: Vec<Params>, step: usize) -> Vec<Params> {
    use pneuma_core::{ode::Isa, simulate::simulate_many};
    simulate_many(&designs, None, Some(Isa::detect()))
        .into_iter()
        .zip(designs)
        .filter(|(r, _)| r.as_ref().is_ok_and(|r| r.metrics.moved))
        .map(|(_, p)| p)
        .step_by(step)
        .collect()
}
