//! A run's summary as the core computed it (`railcrash_core::engine::Summary`), made a
//! Python dict only when asked: a run that nobody summarises pays nothing for it.

use pyo3::prelude::*;
use railcrash_core::engine;
use railcrash_core::{longitudinal, multibody};

#[pyclass(frozen, module = "railcrash._core")]
#[derive(Debug)]
pub struct Summary(engine::Summary);

impl From<engine::Summary> for Summary {
    fn from(s: engine::Summary) -> Self {
        Summary(s)
    }
}

impl From<longitudinal::Summary> for Summary {
    fn from(s: longitudinal::Summary) -> Self {
        Summary(engine::Summary::Longitudinal(Box::new(s)))
    }
}

impl From<multibody::Summary> for Summary {
    fn from(s: multibody::Summary) -> Self {
        Summary(engine::Summary::Multibody(Box::new(s)))
    }
}

#[pymethods]
impl Summary {
    /// A new JSON-ready dict of the summary (SI units).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.0)?)
    }
}
