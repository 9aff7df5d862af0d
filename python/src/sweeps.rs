//! `pneuma.sweep`, and the chunk functions behind `pneuma.distributed`.

use crate::convert::json_to_py;
use crate::errors::{Error, Result};
use crate::studies::Study;
use numpy::IntoPyArray;
use pneuma_core::metric_info;
use pneuma_doe::chunks::{self, Gather};
use pneuma_doe::columns::{Column, Columns};
use pneuma_doe::runner::{run_ordered_as_sweep, SweepWay};
use pneuma_doe::store::Cell;
use pneuma_doe::sweep::{finish, SweepResult};
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedBytes;
use pyo3::types::{PyBytes, PyDict, PyList};

// ---------------------------------------------------------------- sweeps

/// Text columns of runs.csv; every other column is a number (or empty).
pub(crate) const TEXT_COLUMNS: [&str; 3] = ["treatment", "status", "reason"];

/// A finished sweep: `runs` (runs.csv as columns), `analysis`
/// (analysis.json as a dict) and `rows` (runs.csv cells as text).
#[pyclass(module = "pneuma", name = "SweepResult", frozen)]
pub(crate) struct PySweepResult {
    /// runs.csv column names, in order.
    #[pyo3(get)]
    columns: Py<PyList>,
    /// One entry per column: float numpy arrays (NaN where empty) or lists of str.
    #[pyo3(get)]
    runs: Py<PyDict>,
    /// The content of analysis.json.
    #[pyo3(get)]
    analysis: Py<PyAny>,
    /// The typed cells, from which `rows` is written on demand.
    table: Columns,
}

#[pymethods]
impl PySweepResult {
    /// The runs.csv rows as text (bit-exact numbers), written anew on each
    /// access from the typed cells.
    #[getter]
    pub(crate) fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let rows = (0..self.table.rows()).map(|i| self.table.row_text(i));
        PyList::new(py, rows)
    }

    /// `runs` as a pandas DataFrame (needs pandas).
    pub(crate) fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", self.columns.bind(py))?;
        py.import("pandas")?
            .getattr("DataFrame")?
            .call((self.runs.bind(py),), Some(&kwargs))
    }

    /// The main effects: mean S/N (`table="sn"`) or mean response
    /// (`"means"`) per level of each factor, one panel a factor (as
    /// main_effects.svg); returns the matplotlib Figure. Needs matplotlib
    /// (`pip install pneuma[plot]`).
    #[pyo3(signature = (table="sn"))]
    pub(crate) fn plot<'py>(slf: &Bound<'py, Self>, table: &str) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("pneuma._plot")?
            .call_method1("main_effects", (slf, table))
    }

    pub(crate) fn __repr__(&self, py: Python<'_>) -> String {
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

/// What a sweep hands to Python, made without the GIL: each runs.csv
/// column as it becomes a numpy array ([`to_arrays`]) and analysis.json
/// as JSON. The two are made side by side (the columns beside the
/// analysis), on two threads where the pool has them.
struct Output {
    table: Columns,
    arrays: Vec<Array>,
    analysis: serde_json::Value,
}

impl Output {
    /// `analyse` (the analysis, `finish`) beside the arrays of `table`.
    fn of(table: Columns, analyse: impl FnOnce() -> Result<SweepResult> + Send) -> Result<Output> {
        let (analysis, arrays) = rayon::join(
            || analyse().map(|r| serde_json::to_value(r).unwrap_or_default()),
            || to_arrays(&table),
        );
        Ok(Output {
            table,
            arrays,
            analysis: analysis?,
        })
    }

    /// The Python objects (numpy arrays, lists of str, a dict).
    fn into_py(self, py: Python<'_>) -> PyResult<PySweepResult> {
        let runs = PyDict::new(py);
        for ((name, column), array) in self.table.iter().zip(self.arrays) {
            match (array, column) {
                (Array::Text, Some(Column::Text(t))) => runs.set_item(name, PyList::new(py, t)?)?,
                (Array::Text, _) => runs.set_item(name, PyList::empty(py))?,
                (Array::Ints(v), _) => runs.set_item(name, v.into_pyarray(py))?,
                (Array::Flags(v), _) => runs.set_item(name, v.into_pyarray(py))?,
                (Array::Reals(v), _) => runs.set_item(name, v.into_pyarray(py))?,
            }
        }
        Ok(PySweepResult {
            columns: PyList::new(py, self.table.names())?.unbind(),
            runs: runs.unbind(),
            analysis: json_to_py(py, &self.analysis)?.unbind(),
            table: self.table,
        })
    }
}

/// One runs.csv column as Python gets it: a list of str (text columns,
/// made from the table under the GIL) or the values of a typed numpy
/// array.
enum Array {
    Text,
    Ints(Vec<i64>),
    Flags(Vec<bool>),
    Reals(Vec<f64>),
}

/// Every column of `table` as an [`Array`].
fn to_arrays(table: &Columns) -> Vec<Array> {
    table
        .iter()
        .map(|(name, column)| to_array(name, column))
        .collect()
}

/// One runs.csv column from the typed cells (no number goes through
/// text): int64 when every cell is a count with a value (run, noise,
/// levels, solver counters), bool for a 0/1 flag metric with a value in
/// every row, float64 otherwise (NaN where a cell is empty: a metric a
/// run does not have, or any metric of a failed run); text columns as
/// str.
fn to_array(name: &str, column: Option<&Column>) -> Array {
    let is_flag = metric_info(name).is_some_and(|m| m.is_flag());
    let cells = match column {
        Some(Column::Text(_)) => return Array::Text,
        Some(Column::Whole(v)) => {
            if let Some(ints) = v
                .iter()
                .map(|n| n.and_then(|n| i64::try_from(n).ok()))
                .collect::<Option<Vec<i64>>>()
            {
                return Array::Ints(ints);
            }
            return Array::Reals(v.iter().map(|n| n.map_or(f64::NAN, |n| n as f64)).collect());
        }
        Some(Column::Real(v)) => {
            let flags: Option<Vec<bool>> = v
                .iter()
                .map(|x| x.filter(|x| *x == 0.0 || *x == 1.0).map(|x| x == 1.0))
                .collect();
            if let (true, Some(flags)) = (is_flag, flags) {
                return Array::Flags(flags);
            }
            return Array::Reals(v.iter().map(|x| x.unwrap_or(f64::NAN)).collect());
        }
        Some(Column::Mixed(cells)) => cells.as_slice(),
        None if TEXT_COLUMNS.contains(&name) => return Array::Text,
        None => &[],
    };
    mixed_array(is_flag, cells)
}

/// [`to_array`] for a column of cells of more than one kind.
fn mixed_array(is_flag: bool, cells: &[Cell]) -> Array {
    let flags: Option<Vec<bool>> = cells
        .iter()
        .map(|c| match c {
            Cell::Real(Some(x)) if *x == 0.0 || *x == 1.0 => Some(*x == 1.0),
            _ => None,
        })
        .collect();
    if let (true, Some(values)) = (is_flag, flags) {
        return Array::Flags(values);
    }
    let ints: Option<Vec<i64>> = cells
        .iter()
        .map(|c| match c {
            Cell::Whole(Some(n)) => i64::try_from(*n).ok(),
            _ => None,
        })
        .collect();
    if let Some(values) = ints {
        return Array::Ints(values);
    }
    Array::Reals(
        cells
            .iter()
            .map(|c| match c {
                Cell::Whole(n) => n.map_or(f64::NAN, |n| n as f64),
                Cell::Real(x) => x.unwrap_or(f64::NAN),
                Cell::Text(_) => f64::NAN,
            })
            .collect(),
    )
}

/// Runs `work` in a dedicated rayon pool of `threads` threads (or in the
/// global pool), without the GIL.
pub(crate) fn in_pool<T: Send>(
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
/// as `pneuma sweep` does (on the SIMD lanes too), without writing files.
/// Each record goes into the outcomes and columns as it is done (none is
/// kept); `reuse=False` simulates every axis in full (`pneuma sweep
/// --no-reuse`).
#[pyfunction]
#[pyo3(signature = (study, threads=None, check_full=false, reuse=true))]
pub(crate) fn sweep(
    py: Python<'_>,
    study: &Study,
    threads: Option<usize>,
    check_full: bool,
    reuse: bool,
) -> PyResult<PySweepResult> {
    let s = study.inner.clone();
    let full = check_full || s.file.study.check_full;
    let output = in_pool(py, threads, || {
        let mut gathered = Gather::new(&s);
        let way = SweepWay { reuse, lanes: true };
        run_ordered_as_sweep(
            &s,
            1..s.run_count() + 1,
            |r| s.run_spec(r),
            way,
            |rec| gathered.push(&rec),
        )?;
        let (outcomes, table) = gathered.finish()?;
        Output::of(table, || Ok(finish(&s, outcomes, 0, full, reuse)?))
    })?;
    output.into_py(py)
}

/// Runs the given 1-based runs of a study (one chunk of a distributed
/// sweep) and returns their records packed into bytes (every number as
/// its bits; `finish_packed` reads them).
#[pyfunction]
#[pyo3(signature = (study, runs, threads=None, reuse=true))]
pub(crate) fn run_chunk_packed<'py>(
    py: Python<'py>,
    study: &Study,
    runs: Vec<usize>,
    threads: Option<usize>,
    reuse: bool,
) -> PyResult<Bound<'py, PyBytes>> {
    let s = study.inner.clone();
    let bytes = in_pool(py, threads, || Ok(chunks::run_packed(&s, &runs, reuse)?))?;
    Ok(PyBytes::new(py, &bytes))
}

/// The runs of a study cut into at most `parts` chunks, each in run order,
/// those that share axis runs together (`pneuma_doe::chunks::plan`).
#[pyfunction]
pub(crate) fn sweep_plan(study: &Study, parts: usize) -> Vec<Vec<usize>> {
    chunks::plan(&study.inner, parts)
}

/// The analysis of a sweep whose runs were computed elsewhere: `chunks`
/// are the bytes of `run_chunk_packed`, each in increasing run order,
/// together covering every run once (merged into run order). The
/// runs.csv columns and their arrays are made beside the analysis
/// (`unpack_apart`), not before it.
#[pyfunction]
#[pyo3(signature = (study, chunks, threads=None, check_full=false, reuse=true))]
pub(crate) fn finish_packed(
    py: Python<'_>,
    study: &Study,
    chunks: Vec<PyBackedBytes>,
    threads: Option<usize>,
    check_full: bool,
    reuse: bool,
) -> PyResult<PySweepResult> {
    let s = study.inner.clone();
    let full = check_full || s.file.study.check_full;
    let output = in_pool(py, threads, || {
        let chunks: Vec<&[u8]> = chunks.iter().map(|c| &c[..]).collect();
        let (analysis, (table, arrays)) = chunks::unpack_apart(
            &s,
            &chunks,
            |outcomes| -> Result<serde_json::Value> {
                let result = finish(&s, outcomes, 0, full, reuse)?;
                Ok(serde_json::to_value(result).unwrap_or_default())
            },
            |table| {
                let arrays = to_arrays(&table);
                (table, arrays)
            },
        )?;
        Ok(Output {
            table,
            arrays,
            analysis,
        })
    })?;
    output.into_py(py)
}
