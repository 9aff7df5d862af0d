//! `pneuma._pneuma`: the Python edge of pneuma.
//!
//! Thin-edge rule: no physics and no statistics here. Each function
//! extracts its inputs from Python objects, calls pneuma-core / pneuma-doe
//! with the GIL released (`py.detach`), and converts the outputs (numpy
//! arrays, dicts built from the same serde JSON the CLI prints).

use numpy::{IntoPyArray, PyArray1, PyArray2};
use pneuma_core::config::{self, ConfigError as CoreConfigError};
use pneuma_core::{simulate_sampled, Params, Run, SimulationError};
use pneuma_doe::analysis::SnType;
use pneuma_doe::chunks;
use pneuma_doe::design::orthogonal;
use pneuma_doe::runner::RunRecord;
use pneuma_doe::store;
use pneuma_doe::study::Study as CoreStudy;
use pneuma_doe::sweep::{finish, SweepError, SweepResult};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::{Table, Value};

pyo3::create_exception!(
    pneuma,
    ConfigError,
    PyValueError,
    "A parameter, study or analysis input that cannot be used. The message is \
     the one the CLI prints after `error: `; `key` names the key path when \
     there is one."
);
pyo3::create_exception!(
    pneuma,
    SolverError,
    PyRuntimeError,
    "The integrator failed (or ran out of its wall-clock budget)."
);

/// Every error of the edge, mapped to a Python exception in one place.
enum Error {
    Config {
        message: String,
        key: Option<String>,
    },
    Solver(String),
}

impl Error {
    fn input(message: impl Into<String>) -> Self {
        Error::Config {
            message: message.into(),
            key: None,
        }
    }
}

impl From<CoreConfigError> for Error {
    fn from(e: CoreConfigError) -> Self {
        Error::Config {
            key: e.key().map(String::from),
            message: e.to_string(),
        }
    }
}

impl From<SimulationError> for Error {
    fn from(e: SimulationError) -> Self {
        match e {
            SimulationError::Config(c) => c.into(),
            other => Error::Solver(other.to_string()),
        }
    }
}

impl From<SweepError> for Error {
    fn from(e: SweepError) -> Self {
        match e {
            SweepError::Analysis(a) => Error::input(format!("analysis: {a}")),
            other => Error::Solver(other.to_string()),
        }
    }
}

impl From<chunks::ChunkError> for Error {
    fn from(e: chunks::ChunkError) -> Self {
        Error::input(e.to_string())
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Config { message, key } => Python::attach(|py| {
                let err = ConfigError::new_err(message);
                let _ = err.value(py).setattr("key", key);
                err
            }),
            Error::Solver(message) => SolverError::new_err(message),
        }
    }
}

type Result<T, E = Error> = std::result::Result<T, E>;

// ---------------------------------------------------------------- inputs

fn wrong_type(key: &str, reason: String) -> Error {
    CoreConfigError::WrongType {
        key: if key.is_empty() {
            ".".into()
        } else {
            key.into()
        },
        reason,
    }
    .into()
}

fn join(prefix: &str, k: &str) -> String {
    if prefix.is_empty() {
        k.to_string()
    } else {
        format!("{prefix}.{k}")
    }
}

/// A Python value as a TOML value (dicts -> tables, lists/tuples -> arrays,
/// bool/int/float/str as themselves; numpy scalars through `.item()`).
fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> Result<Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(obj.extract::<bool>().unwrap_or(false)));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(Value::Integer)
            .map_err(|_| wrong_type(key, "integer out of range".into()));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(obj.extract::<f64>().unwrap_or(f64::NAN)));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract::<String>().unwrap_or_default()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return dict_to_table(d, key).map(Value::Table);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in obj
            .try_iter()
            .map_err(|e| wrong_type(key, e.to_string()))?
            .enumerate()
        {
            let item = item.map_err(|e| wrong_type(key, e.to_string()))?;
            items.push(to_toml(&item, &format!("{key}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    // numpy scalars and arrays: their Python equivalents.
    if let Ok(item) = obj.call_method0("tolist") {
        if !item.is(obj) {
            return to_toml(&item, key);
        }
    }
    let type_name = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into());
    Err(wrong_type(
        key,
        format!("a Python `{type_name}` has no TOML equivalent"),
    ))
}

fn dict_to_table(d: &Bound<'_, PyDict>, prefix: &str) -> Result<Table> {
    let mut t = Table::new();
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| wrong_type(prefix, "keys must be strings".into()))?;
        let key = join(prefix, &k);
        t.insert(k, to_toml(&v, &key)?);
    }
    Ok(t)
}

fn as_table(obj: &Bound<'_, PyAny>, what: &str) -> Result<Table> {
    match obj.cast::<PyDict>() {
        Ok(d) => dict_to_table(d, ""),
        Err(_) => Err(Error::input(format!("{what} must be a dict"))),
    }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        CoreConfigError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        }
        .into()
    })
}

// ---------------------------------------------------------------- outputs

/// A serde JSON value as Python objects (the content the CLI prints).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value as J;
    Ok(match v {
        J::Null => py.None().into_bound(py),
        J::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        J::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        J::String(s) => PyString::new(py, s).into_any(),
        J::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        J::Object(map) => {
            let d = PyDict::new(py);
            for (k, item) in map {
                d.set_item(k, json_to_py(py, item)?)?;
            }
            d.into_any()
        }
    })
}

/// The metrics and solver counters as one flat object, exactly as
/// `pneuma simulate --json` prints them.
fn metrics_json(run: &Run) -> serde_json::Value {
    let mut v = serde_json::to_value(&run.metrics).unwrap_or_default();
    if let (Some(obj), Ok(serde_json::Value::Object(stats))) =
        (v.as_object_mut(), serde_json::to_value(run.stats))
    {
        obj.extend(stats);
    }
    v
}

// ---------------------------------------------------------------- simulate

/// One simulated step response: the trajectory sampled every `dt` seconds
/// (numpy arrays; SI units, absolute pressures, voltages in V) and the
/// metrics of `pneuma simulate --json`.
#[pyclass(module = "pneuma", name = "Simulation", frozen)]
struct Simulation {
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
    fn columns() -> Vec<&'static str> {
        pneuma_core::Trajectory::COLUMNS.to_vec()
    }

    /// The trajectory as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let data = PyDict::new(py);
        for c in pneuma_core::Trajectory::COLUMNS {
            data.set_item(c, slf.getattr(c)?)?;
        }
        py.import("pandas")?.call_method1("DataFrame", (data,))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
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

fn load_params(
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
fn simulate(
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

// ---------------------------------------------------------------- studies

/// A validated study (the TOML study file of `pneuma sweep`).
#[pyclass(module = "pneuma", name = "Study", frozen)]
struct Study {
    inner: Arc<CoreStudy>,
    /// The study as TOML text (what a distributed worker re-parses).
    text: String,
    /// Folder that a csv design's relative path is resolved against.
    dir: PathBuf,
}

fn absolute(dir: &Path) -> PathBuf {
    std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf())
}

impl Study {
    fn from_text(py: Python<'_>, text: String, dir: PathBuf) -> Result<Self> {
        let d = dir.clone();
        let t = text.clone();
        let inner = py.detach(move || CoreStudy::from_toml(&t, &d))?;
        Ok(Study {
            inner: Arc::new(inner),
            text,
            dir,
        })
    }
}

#[pymethods]
impl Study {
    /// A study from a dict with the keys of a study file; `dir` resolves a
    /// csv design's relative path (default: the current folder).
    #[new]
    #[pyo3(signature = (spec, dir=None))]
    fn new(py: Python<'_>, spec: &Bound<'_, PyAny>, dir: Option<PathBuf>) -> PyResult<Self> {
        let table = as_table(spec, "a study")?;
        let text = toml::to_string(&table)
            .map_err(|e| Error::input(format!("the study cannot be written as TOML: {e}")))?;
        let dir = absolute(&dir.unwrap_or_else(|| PathBuf::from(".")));
        let d = dir.clone();
        let inner = py
            .detach(move || CoreStudy::from_table(table, &d))
            .map_err(Error::from)?;
        Ok(Study {
            inner: Arc::new(inner),
            text,
            dir,
        })
    }

    /// Reads a study file (as `pneuma sweep STUDY.toml` does).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = read_text(&path)?;
        let dir = absolute(path.parent().unwrap_or(Path::new(".")));
        Ok(Self::from_text(py, text, dir)?)
    }

    /// A study from TOML text; `dir` resolves a csv design's relative path.
    #[staticmethod]
    #[pyo3(signature = (text, dir=None))]
    fn from_toml_text(py: Python<'_>, text: String, dir: Option<PathBuf>) -> PyResult<Self> {
        let dir = absolute(&dir.unwrap_or_else(|| PathBuf::from(".")));
        Ok(Self::from_text(py, text, dir)?)
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Number of inner runs.
    #[getter]
    fn n_runs(&self) -> usize {
        self.inner.runs.len()
    }

    /// 1-based run numbers.
    #[getter]
    fn run_numbers(&self) -> Vec<usize> {
        self.inner.runs.iter().map(|r| r.run).collect()
    }

    #[getter]
    fn noise_conditions(&self) -> usize {
        self.inner.noise_conditions.len()
    }

    #[getter]
    fn factors(&self) -> Vec<String> {
        self.inner
            .file
            .factors
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    /// The study as TOML text.
    #[getter]
    fn toml(&self) -> String {
        self.text.clone()
    }

    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// The runs.csv column names.
    #[getter]
    fn columns(&self) -> Vec<String> {
        store::header(&self.inner)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, PathBuf))> {
        let ctor = slf.get_type().getattr("from_toml_text")?;
        let me = slf.get();
        Ok((ctor, (me.text.clone(), me.dir.clone())))
    }

    fn __repr__(&self) -> String {
        format!(
            "Study(name={:?}, runs={}, noise_conditions={})",
            self.inner.name(),
            self.inner.runs.len(),
            self.inner.noise_conditions.len()
        )
    }
}

// ---------------------------------------------------------------- sweeps

/// Text columns of runs.csv; every other column is a number (or empty).
const TEXT_COLUMNS: [&str; 3] = ["treatment", "status", "reason"];

/// A finished sweep: `runs` (runs.csv as columns), `analysis`
/// (analysis.json as a dict) and `rows` (runs.csv cells as text).
#[pyclass(module = "pneuma", name = "SweepResult", frozen)]
struct PySweepResult {
    /// runs.csv column names, in order.
    #[pyo3(get)]
    columns: Py<PyList>,
    /// One entry per column: float numpy arrays (NaN where empty) or lists of str.
    #[pyo3(get)]
    runs: Py<PyDict>,
    /// The content of analysis.json.
    #[pyo3(get)]
    analysis: Py<PyAny>,
    /// The runs.csv rows as text (bit-exact numbers).
    #[pyo3(get)]
    rows: Py<PyList>,
}

#[pymethods]
impl PySweepResult {
    /// `runs` as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", self.columns.bind(py))?;
        py.import("pandas")?
            .getattr("DataFrame")?
            .call((self.runs.bind(py),), Some(&kwargs))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let a = self.analysis.bind(py);
        let get = |k: &str| {
            a.get_item(k)
                .ok()
                .and_then(|v| v.repr().ok().map(|r| r.to_string()))
                .unwrap_or_else(|| "?".into())
        };
        format!("SweepResult(study={}, runs={})", get("study"), get("runs"))
    }
}

fn sweep_output(
    py: Python<'_>,
    study: &CoreStudy,
    result: &SweepResult,
) -> PyResult<PySweepResult> {
    let header = store::header(study);
    let rows: Vec<Vec<String>> = result
        .records
        .iter()
        .flat_map(|r| store::rows(study, r))
        .collect();
    let runs = PyDict::new(py);
    for (j, name) in header.iter().enumerate() {
        if TEXT_COLUMNS.contains(&name.as_str()) {
            let cells: Vec<&str> = rows.iter().map(|r| r[j].as_str()).collect();
            runs.set_item(name, PyList::new(py, cells)?)?;
        } else {
            let values: Vec<f64> = rows
                .iter()
                .map(|r| r[j].parse::<f64>().unwrap_or(f64::NAN))
                .collect();
            runs.set_item(name, values.into_pyarray(py))?;
        }
    }
    let analysis = serde_json::to_value(result).unwrap_or_default();
    Ok(PySweepResult {
        columns: PyList::new(py, &header)?.unbind(),
        runs: runs.unbind(),
        analysis: json_to_py(py, &analysis)?.unbind(),
        rows: PyList::new(py, rows)?.unbind(),
    })
}

/// Runs `work` in a dedicated rayon pool of `threads` threads (or in the
/// global pool), without the GIL.
fn in_pool<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    work: impl FnOnce() -> Result<T> + Send,
) -> Result<T> {
    py.detach(|| match threads {
        None => work(),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build()
                .map_err(|e| Error::Solver(format!("cannot start {n} threads: {e}")))?;
            pool.install(work)
        }
    })
}

/// Runs every run of a study, then the analysis, the confirmation run and
/// (when asked or when the study says `check_full`) the full grid, exactly
/// as `pneuma sweep` does, without writing files.
#[pyfunction]
#[pyo3(signature = (study, threads=None, check_full=false))]
fn sweep(
    py: Python<'_>,
    study: &Study,
    threads: Option<usize>,
    check_full: bool,
) -> PyResult<PySweepResult> {
    let s = study.inner.clone();
    let full = check_full || s.file.study.check_full;
    let result = in_pool(py, threads, || {
        let records = chunks::run_all(&s);
        Ok(finish(&s, records, 0, full)?)
    })?;
    sweep_output(py, &s, &result)
}

/// Runs the given 1-based runs of a study (one chunk of a distributed
/// sweep) and returns their runs.csv rows (text, bit-exact numbers).
#[pyfunction]
#[pyo3(signature = (study, runs, threads=None))]
fn run_chunk(
    py: Python<'_>,
    study: &Study,
    runs: Vec<usize>,
    threads: Option<usize>,
) -> PyResult<Vec<Vec<String>>> {
    let s = study.inner.clone();
    let rows = in_pool(py, threads, || {
        let recs: Vec<RunRecord> = chunks::run_subset(&s, &runs)?;
        Ok(recs.iter().flat_map(|r| store::rows(&s, r)).collect())
    })?;
    Ok(rows)
}

/// The analysis of a sweep whose runs were computed elsewhere: `rows` are
/// runs.csv rows (as `run_chunk` returns them) covering every run once.
#[pyfunction]
#[pyo3(signature = (study, rows, threads=None, check_full=false))]
fn finish_rows(
    py: Python<'_>,
    study: &Study,
    rows: Vec<Vec<String>>,
    threads: Option<usize>,
    check_full: bool,
) -> PyResult<PySweepResult> {
    let s = study.inner.clone();
    let full = check_full || s.file.study.check_full;
    let result = in_pool(py, threads, || {
        let records = chunks::records_from_rows(&s, &rows)?;
        let records = chunks::complete_in_order(&s, records)?;
        Ok(finish(&s, records, 0, full)?)
    })?;
    sweep_output(py, &s, &result)
}

// ---------------------------------------------------------------- analysis

fn extract_responses(obj: &Bound<'_, PyAny>) -> Result<Vec<Vec<f64>>> {
    let obj = match obj.call_method0("tolist") {
        Ok(list) => list,
        Err(_) => obj.clone(),
    };
    let bad = || Error::input("responses must be a sequence of numbers or of sequences of numbers");
    let mut rows = Vec::new();
    for item in obj.try_iter().map_err(|_| bad())? {
        let item = item.map_err(|_| bad())?;
        let row: Vec<f64> = match item.extract::<f64>() {
            Ok(v) => vec![v],
            Err(_) => item.extract::<Vec<f64>>().map_err(|_| bad())?,
        };
        // NaN marks a missing replicate (an empty cell of the CLI's CSV).
        rows.push(row.into_iter().filter(|v| !v.is_nan()).collect());
    }
    Ok(rows)
}

/// The statistics alone on responses measured elsewhere (`pneuma analyze
/// --json`): `responses[i]` is the value (or the replicates) of run i of
/// the orthogonal array `design`.
#[pyfunction]
#[pyo3(signature = (design, responses, sn="smaller-is-better", factors=None))]
fn analyze<'py>(
    py: Python<'py>,
    design: &str,
    responses: &Bound<'py, PyAny>,
    sn: &str,
    factors: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyAny>> {
    let sn: SnType = sn
        .parse()
        .map_err(|e: pneuma_doe::analysis::AnalysisError| Error::input(e.to_string()))?;
    let array =
        orthogonal::lookup(design).map_err(|e| Error::input(format!("design {design}: {e}")))?;
    let ys: Vec<Vec<f64>> = extract_responses(responses)?
        .into_iter()
        .filter(|r| !r.is_empty())
        .collect();
    if ys.len() != array.n_runs() {
        return Err(Error::input(format!(
            "responses has {} rows but {design} has {} runs",
            ys.len(),
            array.n_runs()
        ))
        .into());
    }
    let names: Vec<String> =
        factors.unwrap_or_else(|| (1..=array.n_factors()).map(|j| format!("P{j}")).collect());
    let counts: Vec<usize> = array.level_counts()[..names.len().min(array.n_factors())].to_vec();
    let d = array
        .assign(names.len(), &counts, None)
        .map_err(|e| Error::input(format!("factors: {e}")))?;
    let analysis = py
        .detach(|| pneuma_doe::analyze::analyze(&d, &names, &ys, sn))
        .map_err(|e| Error::input(e.to_string()))?;
    json_to_py(py, &serde_json::to_value(&analysis).unwrap_or_default())
}

/// A standard orthogonal array as a (runs x columns) int array of 1-based levels.
#[pyfunction]
fn orthogonal_array<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let d = orthogonal::lookup(name).map_err(|e| Error::input(e.to_string()))?;
    let rows: Vec<Vec<i64>> = d
        .to_rows()
        .into_iter()
        .map(|r| r.into_iter().map(|l| l as i64).collect())
        .collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Names of the standard orthogonal arrays.
#[pyfunction]
fn designs() -> Vec<&'static str> {
    orthogonal::names()
}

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
    m.add_function(wrap_pyfunction!(run_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(finish_rows, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(orthogonal_array, m)?)?;
    m.add_function(wrap_pyfunction!(designs, m)?)?;
    Ok(())
}
