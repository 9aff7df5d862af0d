//! `pneuma.simulate` and its result.

#[allow(unused_imports)]
use super::*;

// ---------------------------------------------------------------- simulate

/// One simulated step response: the trajectory sampled every `dt` seconds
/// (numpy arrays; SI units, absolute pressures, voltages in V) and the
/// metrics of `pneuma simulate --json`.
#[pyclass(module = "pneuma", name = "Simulation", frozen)]
pub(crate) struct Simulation {
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    #[pyo3(get)]
    x: Py<PyArray1<f64>>,
    #[pyo3(get)]
    x_a: Py<PyArray1<f64>>,
    #[pyo3(get)]
    x_b: Py<PyArray1<f64>>,
    #[pyo3(get)]
    v_a: Py<PyArray1<f64>>,
    #[pyo3(get)]
    v_b: Py<PyArray1<f64>>,
    #[pyo3(get)]
    p_a1: Py<PyArray1<f64>>,
    #[pyo3(get)]
    p_a2: Py<PyArray1<f64>>,
    #[pyo3(get)]
    p_b1: Py<PyArray1<f64>>,
    #[pyo3(get)]
    p_b2: Py<PyArray1<f64>>,
    #[pyo3(get)]
    u_a: Py<PyArray1<f64>>,
    #[pyo3(get)]
    u_b: Py<PyArray1<f64>>,
    #[pyo3(get)]
    metrics: Py<PyDict>,
}

#[pymethods]
impl Simulation {
    /// Names of the trajectory arrays, in the CSV order of `pneuma simulate --out`.
    #[classattr]
    pub(crate) fn columns() -> Vec<&'static str> {
        pneuma_core::Trajectory::COLUMNS.to_vec()
    }

    /// The trajectory as a pandas DataFrame (needs pandas).
    pub(crate) fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let data = PyDict::new(py);
        for c in pneuma_core::Trajectory::COLUMNS {
            data.set_item(c, slf.getattr(c)?)?;
        }
        py.import("pandas")?.call_method1("DataFrame", (data,))
    }

    pub(crate) fn __repr__(&self, py: Python<'_>) -> String {
        let m = self.metrics.bind(py);
        let get = |k: &str| {
            m.get_item(k)
                .ok()
                .flatten()
                .and_then(|v| v.repr().ok().map(|r| r.to_string()))
                .unwrap_or_else(|| "?".into())
        };
        format!(
            "Simulation(samples={}, settling_time={}, settled={})",
            self.t.bind(py).len().unwrap_or(0),
            get("settling_time"),
            get("settled")
        )
    }
}

pub(crate) fn load_params(
    params: Option<&Bound<'_, PyAny>>,
    profile: Option<&str>,
    t_end: Option<f64>,
) -> Result<Params> {
    let mut table = match params {
        None => Table::new(),
        Some(p) if p.is_none() => Table::new(),
        Some(p) if p.is_instance_of::<PyDict>() => as_table(p, "params")?,
        Some(p) => {
            // A path (str or os.PathLike) to a TOML parameter file.
            let path: PathBuf = p.extract().map_err(|_| {
                Error::input("params must be a dict of TOML keys or the path of a TOML file")
            })?;
            read_text(&path)?
                .parse::<Table>()
                .map_err(|e| CoreConfigError::Syntax(e.to_string().trim_end().to_string()))?
        }
    };
    if let Some(p) = profile {
        table.insert("profile".into(), Value::String(p.into()));
    }
    if let Some(t) = t_end {
        config::set_path(&mut table, "simulation.t_end", Value::Float(t))?;
    }
    Ok(config::params_from_table(&table)?)
}

/// Simulates one design (the paper's level-2 design by default).
#[pyfunction]
#[pyo3(signature = (params=None, *, profile=None, t_end=None, dt=1e-3))]
pub(crate) fn simulate(
    py: Python<'_>,
    params: Option<&Bound<'_, PyAny>>,
    profile: Option<String>,
    t_end: Option<f64>,
    dt: f64,
) -> PyResult<Simulation> {
    let params = load_params(params, profile.as_deref(), t_end)?;
    let (run, tr) = py
        .detach(|| simulate_sampled(&params, dt))
        .map_err(Error::from)?;
    let metrics = json_to_py(py, &metrics_json(&run))?
        .cast_into::<PyDict>()
        .map_err(PyErr::from)?
        .unbind();
    let arr = |v: Vec<f64>| v.into_pyarray(py).unbind();
    Ok(Simulation {
        t: arr(tr.t),
        x: arr(tr.x),
        x_a: arr(tr.x_a),
        x_b: arr(tr.x_b),
        v_a: arr(tr.v_a),
        v_b: arr(tr.v_b),
        p_a1: arr(tr.p_a1),
        p_a2: arr(tr.p_a2),
        p_b1: arr(tr.p_b1),
        p_b2: arr(tr.p_b2),
        u_a: arr(tr.u_a),
        u_b: arr(tr.u_b),
        metrics,
    })
}
