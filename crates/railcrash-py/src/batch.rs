//! Binding of the batch runner: a base scenario, a table of overrides, metrics back.

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use railcrash_core::batch;
use serde_json::Value;

use crate::summary::Summary;
use crate::{errors, from_py, guarded, interrupt};

/// Run every row of `values` (n_runs × len(paths), float64) as a variant of `base` on
/// `threads` rayon workers (0: one per core), without the GIL; Ctrl-C stops between runs.
/// `columns`: summary fields by their paths, kept beside the engine's own columns.
#[pyfunction]
#[pyo3(signature = (base, paths, values, threads = 0, channels = vec![], every = 1, columns = vec![]))]
pub fn run_batch<'py>(
    py: Python<'py>,
    base: &Bound<'py, PyAny>,
    paths: Vec<String>,
    values: PyReadonlyArray2<'py, f64>,
    threads: usize,
    channels: Vec<String>,
    every: usize,
    columns: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let tree: Value = from_py(base, "")?;
        let shape = values.shape();
        let (n_runs, cols) = (shape[0], shape[1]);
        if cols != paths.len() {
            return Err(errors::to_py(
                py,
                railcrash_core::Error::invalid(
                    "values",
                    format!("{cols} columns"),
                    format!("one per path ({})", paths.len()),
                ),
            ));
        }
        let flat = values.as_slice().map_err(|_| {
            pyo3::exceptions::PyValueError::new_err("values: expected a C-contiguous float64 array")
        })?;
        let (table, outcomes) = interrupt::run_detached(py, |cancel| {
            let keep = batch::Keep {
                columns,
                channels,
                every,
            };
            batch::run_batch(&tree, &paths, flat, n_runs, &keep, threads, cancel)
        })?;
        let width = table.width();
        let mut metrics = Vec::with_capacity(n_runs * width);
        let mut status = Vec::with_capacity(n_runs);
        let mut message = Vec::with_capacity(n_runs);
        let kept = pyo3::types::PyList::empty(py);
        for o in outcomes {
            metrics.extend(o.metrics);
            status.push(o.status.as_str());
            message.push(o.message);
            let run = pyo3::types::PyList::empty(py);
            for c in o.channels {
                run.append(c.into_pyarray(py))?;
            }
            kept.append(run)?;
        }
        let d = PyDict::new(py);
        d.set_item("names", table.names())?;
        d.set_item("units", table.units())?;
        d.set_item(
            "metrics",
            metrics.into_pyarray(py).reshape([n_runs, width])?,
        )?;
        d.set_item("status", status)?;
        d.set_item("message", message)?;
        d.set_item("channels", kept)?;
        Ok(d)
    })
}

/// Run every structured variant, `(base index, {field path: value})` with any values
/// (numbers, tables, lists, None), on `threads` rayon workers (0: one per core), without
/// the GIL; Ctrl-C stops between runs. One `(status, message, summary or None)` each, in
/// order.
#[pyfunction]
#[pyo3(signature = (bases, variants, threads = 0))]
pub fn run_variants<'py>(
    py: Python<'py>,
    bases: Vec<Bound<'py, PyAny>>,
    variants: Vec<(usize, Bound<'py, PyDict>)>,
    threads: usize,
) -> PyResult<Vec<(&'static str, String, Option<Summary>)>> {
    guarded(py, || {
        let bases = (bases.iter().enumerate())
            .map(|(i, b)| from_py::<Value>(b, &format!("bases[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        let mut sets = Vec::with_capacity(variants.len());
        for (base, d) in &variants {
            let mut set = Vec::with_capacity(d.len());
            for (k, v) in d.iter() {
                let path: String = k.extract()?;
                let value: Value = from_py(&v, &path)?;
                set.push((path, value));
            }
            sets.push(batch::Variant { base: *base, set });
        }
        let done = interrupt::run_detached(py, |cancel| {
            batch::run_variants(&bases, &sets, threads, cancel)
        })?;
        Ok(done
            .into_iter()
            .map(|f| (f.status.as_str(), f.message, f.summary.map(Summary::from)))
            .collect())
    })
}

/// Read and build every row of `values` as a variant of `base` without running it: each
/// row's error message, or None (a sweep checks its grid before its first run).
#[pyfunction]
#[pyo3(signature = (base, paths, values, threads = 0))]
pub fn check_batch<'py>(
    py: Python<'py>,
    base: &Bound<'py, PyAny>,
    paths: Vec<String>,
    values: PyReadonlyArray2<'py, f64>,
    threads: usize,
) -> PyResult<Vec<Option<String>>> {
    guarded(py, || {
        let tree: Value = from_py(base, "")?;
        let n_runs = values.shape()[0];
        let flat = values.as_slice().map_err(|_| {
            pyo3::exceptions::PyValueError::new_err("values: expected a C-contiguous float64 array")
        })?;
        py.detach(|| batch::check_batch(&tree, &paths, flat, n_runs, threads))
            .map_err(|e| errors::to_py(py, e))
    })
}
