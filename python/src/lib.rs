//! `pneuma._pneuma`: the Python edge of pneuma.
//!
//! Thin-edge rule: no physics and no statistics here. Each function
//! extracts its inputs from Python objects, calls pneuma-core / pneuma-doe
//! with the GIL released (`py.detach`), and converts the outputs (numpy
//! arrays, dicts built from the same serde JSON the CLI prints).

use pyo3::prelude::*;

mod analysis;
mod convert;
mod errors;
mod fit;
mod optimize;
mod sensitivity;
mod simulation;
mod studies;
mod sweeps;

use analysis::{analyze, designs, orthogonal_array};
use errors::{ConfigError, SolverError};
use simulation::{simulate, Simulation};
use studies::Study;
use sweeps::{finish_packed, run_chunk_packed, sweep, sweep_plan, PySweepResult};

#[pymodule]
fn _pneuma(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add_class::<Simulation>()?;
    m.add_class::<Study>()?;
    m.add_class::<PySweepResult>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(run_chunk_packed, m)?)?;
    m.add_function(wrap_pyfunction!(finish_packed, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(orthogonal_array, m)?)?;
    m.add_function(wrap_pyfunction!(designs, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_text, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_global_size, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_global_rows, m)?)?;
    m.add_function(wrap_pyfunction!(optimize::optimize_seed, m)?)?;
    m.add_class::<optimize::PyOptimizeResult>()?;
    m.add_function(wrap_pyfunction!(sensitivity::sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity::tolerance, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity::sensitivity_rows, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity::sensitivity_finish, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity::sensitivity_size, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    Ok(())
}
