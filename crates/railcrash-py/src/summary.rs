//! A run's summary as the core computed it (`railcrash_core::summary`), made a Python dict
//! only when asked: a run that nobody summarises pays nothing for it.

use pyo3::prelude::*;
use railcrash_core::{longitudinal, multibody};

#[derive(Debug)]
enum Of {
    Longitudinal(Box<longitudinal::Summary>),
    Multibody(Box<multibody::Summary>),
}

#[pyclass(frozen, module = "railcrash._core")]
#[derive(Debug)]
pub struct Summary(Of);

impl From<longitudinal::Summary> for Summary {
    fn from(s: longitudinal::Summary) -> Self {
        Summary(Of::Longitudinal(Box::new(s)))
    }
}

impl From<multibody::Summary> for Summary {
    fn from(s: multibody::Summary) -> Self {
        Summary(Of::Multibody(Box::new(s)))
    }
}

#[pymethods]
impl Summary {
    /// A new JSON-ready dict of the summary (SI units).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.0 {
            Of::Longitudinal(s) => pythonize::pythonize(py, s)?,
            Of::Multibody(s) => pythonize::pythonize(py, s)?,
        })
    }
}
