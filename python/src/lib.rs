//! `railimpact._native`: the library's study, evaluation pipeline and workflows, called
//! in-process from Python.
//!
//! In: a study (a TOML file or string with `--set`-style overrides) and tables of cases (columns of
//! `f64` from numpy buffers or from any object with the Arrow PyCapsule interface). Out: the
//! columns of `railimpact eval` (inputs, every output, `status`) as an Arrow table exported through
//! the same interface, or, on the fast path, outputs written into a caller's numpy array. The
//! kernel runs with the interpreter's lock released ([`Python::detach`]), in slices short enough
//! that a KeyboardInterrupt is seen within a second ([`eval`]), on a worker pool of this process
//! ([`pool`]: never rayon's global pool, which a `fork` would leave without its threads).
//! The Python package (`railimpact/__init__.py`) wraps this module.

mod arrow_io;
mod eval;
mod pool;
mod workflows;

use arrow_io::PyTable;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use railimpact::kernel::{CaseOutputs, Status};
use railimpact::sampling::dist::Dist;
use railimpact::study::{gear_fit, load_study, parse_study, topology, CaseTable, Study};
use std::path::{Path, PathBuf};

create_exception!(
    _native,
    RailimpactError,
    PyValueError,
    "Bad input: a study, an override, a case table or an option. The message is the command \
     line's one line, naming the file, the key and the value."
);

/// The library's error as the package's exception (bad input) or a RuntimeError (an output
/// that cannot be written, a worker pool that cannot start).
pub(crate) fn to_py(e: railimpact::Error) -> PyErr {
    let text = format!("{e:#}").replace('\n', " ");
    if e.is_input() {
        RailimpactError::new_err(text)
    } else {
        PyRuntimeError::new_err(text)
    }
}

pub(crate) fn input_err(e: railimpact::InputError) -> PyErr {
    RailimpactError::new_err(e.to_string())
}

pub(crate) fn bad_arg(arg: &str, reason: &str) -> PyErr {
    input_err(railimpact::InputError::BadArgument { arg: arg.to_string(), reason: reason.to_string() })
}

/// A validated study and its draft-gear fit (made once, shared by every evaluation).
#[pyclass(module = "railimpact._native", name = "Study", frozen)]
pub struct PyStudy {
    pub(crate) study: Study,
    pub(crate) fit: railimpact::fit::GearFit,
    /// The file it was read from (`None`: a string).
    pub(crate) path: Option<PathBuf>,
    pub(crate) overrides: Vec<String>,
}

/// One row of `Study.params()`: name, nominal value (file unit), unit, distribution or `None`.
type ParamRow<'py> = (String, f64, &'static str, Option<Bound<'py, PyAny>>);

#[pymethods]
impl PyStudy {
    /// Reads a study from `path`, or parses `text` (then `name` labels it in messages and
    /// `base_dir` resolves its curve file), applying `overrides` (`NAME=VALUE`) in order.
    #[new]
    #[pyo3(signature = (path=None, *, text=None, overrides=Vec::new(), name=None, base_dir=None))]
    fn new(
        path: Option<PathBuf>,
        text: Option<String>,
        overrides: Vec<String>,
        name: Option<String>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let study = match (&path, text) {
            (Some(p), None) => load_study(p, &overrides),
            (None, Some(t)) => {
                let name = name.unwrap_or_else(|| "<string>".into());
                parse_study(&t, &name, base_dir.as_deref().unwrap_or(Path::new(".")), &overrides)
            }
            _ => return Err(bad_arg("Study", "give exactly one of a path or text=")),
        }
        .map_err(input_err)?;
        let fit = gear_fit(&study).map_err(input_err)?;
        Ok(PyStudy { study, fit, path, overrides })
    }

    /// The file the study came from, as given (or the `name` of a string).
    #[getter]
    fn file(&self) -> String {
        self.study.file.clone()
    }

    #[getter]
    fn title(&self) -> String {
        self.study.title.clone()
    }

    /// The path it was read from (`None` for a study from a string).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// The `--set` overrides applied, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.overrides.clone()
    }

    /// The table of `railimpact params`: `(name, nominal value, unit, distribution)` per
    /// parameter, in file units; the distribution is `(kind, {parameter: value})` or `None`.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Vec<ParamRow<'py>>> {
        let mut out = Vec::new();
        for p in self.study.params() {
            let dist = match self.study.random.iter().find(|r| r.name == p.name) {
                Some(r) => Some(dist_to_py(py, &r.dist)?),
                None => None,
            };
            out.push((p.name, p.value, p.unit, dist));
        }
        Ok(out)
    }

    /// The random inputs, in file order: `(name, kind, {parameter: value}, describe)`.
    fn random_inputs<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyAny>, String)>> {
        self.study.random.iter().map(|r| Ok((r.name.clone(), dist_to_py(py, &r.dist)?, r.dist.describe()))).collect()
    }

    /// Spearman rank correlations `(i, j, rho_s)` between random inputs (indices into
    /// `random_inputs()`), and whether the design is a Latin hypercube.
    fn sampling(&self) -> (Vec<(usize, usize, f64)>, bool) {
        (self.study.sampling.correlations.clone(), self.study.sampling.latin_hypercube)
    }

    /// `[thresholds]`: `(output name, [values])`.
    fn thresholds(&self) -> Vec<(String, Vec<f64>)> {
        self.study.thresholds.clone()
    }

    /// The per-case output columns of `eval`, in order (`status` follows them).
    fn output_names(&self) -> Vec<String> {
        CaseOutputs::column_names(&topology(&self.study))
    }

    /// The eval table of the cases in columns `names` (file units), each a 1-D float64 buffer.
    #[pyo3(signature = (names, columns, threads=None, label="cases".to_string()))]
    fn evaluate_columns(
        &self,
        py: Python<'_>,
        names: Vec<String>,
        columns: Vec<Bound<'_, PyAny>>,
        threads: Option<usize>,
        label: String,
    ) -> PyResult<PyTable> {
        if names.len() != columns.len() {
            return Err(bad_arg(&label, &format!("{} names for {} columns", names.len(), columns.len())));
        }
        let cols = names
            .iter()
            .zip(&columns)
            .map(|(n, c)| arrow_io::f64_buffer(py, c, &label, n))
            .collect::<PyResult<Vec<_>>>()?;
        let table = CaseTable::new(&self.study, names, cols, &label).map_err(input_err)?;
        let ev = eval::evaluate(py, self, &table, threads)?;
        PyTable::new(ev.table(Vec::new(), &table))
    }

    /// The eval table of the cases of any object with `__arrow_c_stream__` or
    /// `__arrow_c_array__` (a pyarrow Table, a polars or pandas DataFrame).
    #[pyo3(signature = (data, threads=None, label="cases".to_string()))]
    fn evaluate_arrow(
        &self,
        py: Python<'_>,
        data: &Bound<'_, PyAny>,
        threads: Option<usize>,
        label: String,
    ) -> PyResult<PyTable> {
        let (names, cols) = arrow_io::import_columns(data, &label)?;
        let table = CaseTable::new(&self.study, names, cols, &label).map_err(input_err)?;
        let ev = eval::evaluate(py, self, &table, threads)?;
        PyTable::new(ev.table(Vec::new(), &table))
    }

    /// Fast path: the cases are the rows of `x` (C-contiguous float64, one column per name of
    /// `inputs`); writes the outputs `outputs` of case `i` into row `i` of `out` (float64,
    /// `len(x)` x `len(outputs)`) and its status code into `status[i]` (uint8, an index into
    /// `status_names()`). Returns the number of cases whose status is not ok.
    #[pyo3(signature = (x, inputs, outputs, out, status, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate_into(
        &self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        inputs: Vec<String>,
        outputs: Vec<String>,
        out: &Bound<'_, PyAny>,
        status: &Bound<'_, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<usize> {
        eval::evaluate_into(py, self, x, inputs, outputs, out, status, threads)
    }
}

/// A distribution as `(kind, {parameter: value})`, the keys of the study file.
fn dist_to_py<'py>(py: Python<'py>, d: &Dist) -> PyResult<Bound<'py, PyAny>> {
    let p = PyDict::new(py);
    let kind = match d {
        Dist::Normal { mean, sd } => {
            p.set_item("mean", mean)?;
            p.set_item("sd", sd)?;
            "normal"
        }
        Dist::TruncNormal { mean, sd, min, max } => {
            for (k, v) in [("mean", mean), ("sd", sd), ("min", min), ("max", max)] {
                p.set_item(k, v)?;
            }
            "truncnormal"
        }
        Dist::LogNormal { mean, cov } => {
            p.set_item("mean", mean)?;
            p.set_item("cov", cov)?;
            "lognormal"
        }
        Dist::Uniform { min, max } => {
            p.set_item("min", min)?;
            p.set_item("max", max)?;
            "uniform"
        }
        Dist::Triangular { min, mode, max } => {
            for (k, v) in [("min", min), ("mode", mode), ("max", max)] {
                p.set_item(k, v)?;
            }
            "triangular"
        }
        Dist::Beta { alpha, beta, min, max } => {
            for (k, v) in [("alpha", alpha), ("beta", beta), ("min", min), ("max", max)] {
                p.set_item(k, v)?;
            }
            "beta"
        }
        Dist::Weibull { shape, scale } => {
            p.set_item("shape", shape)?;
            p.set_item("scale", scale)?;
            "weibull"
        }
        Dist::Discrete { values, weights } => {
            p.set_item("values", PyList::new(py, values)?)?;
            p.set_item("weights", PyList::new(py, weights)?)?;
            "discrete"
        }
    };
    Ok((kind, p).into_pyobject(py)?.into_any())
}

/// The status names, in the order of the fast path's status codes.
#[pyfunction]
fn status_names() -> Vec<&'static str> {
    Status::ALL.iter().map(|s| s.as_str()).collect()
}

/// A Parquet file written by the library (`cases.parquet`, `levels.parquet`, `sobol.parquet`,
/// ...) as a table.
#[pyfunction]
fn read_table(path: PathBuf) -> PyResult<PyTable> {
    PyTable::new(railimpact::io::table::read_parquet(&path).map_err(to_py)?)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RailimpactError", m.py().get_type::<RailimpactError>())?;
    m.add_class::<PyStudy>()?;
    m.add_class::<PyTable>()?;
    m.add_function(wrap_pyfunction!(status_names, m)?)?;
    m.add_function(wrap_pyfunction!(read_table, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::run, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::rare, m)?)?;
    m.add_function(wrap_pyfunction!(workflows::sensitivity, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The library's bounds on `--threads` and `--bootstrap` (checked by the library itself,
    // `railimpact::analysis::options`), which the package's checks of its arguments' types
    // (railimpact/__init__.py) quote so that a refusal names the Python keyword.
    m.add("MAX_THREADS", railimpact::limits::MAX_THREADS)?;
    m.add("BOOTSTRAP_RANGE", (railimpact::limits::BOOTSTRAP_MIN, railimpact::limits::BOOTSTRAP_MAX))?;
    Ok(())
}
