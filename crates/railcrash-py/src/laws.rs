//! The laws as Python objects that own their validated core law (as tokenizers' bindings
//! hold the core object): a pydantic law makes one when it is built (the core validates it
//! then, once) and evaluates through it, with nothing converted per call. Each pickles as
//! its parameters, which it is rebuilt from.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};
use railcrash_core::laws::{self, AxialLaw, BucklingModel, Friction, Hinge};
use serde::Serialize;

use crate::{from_py, guarded, map_array, response_dict, same_len, slice};

/// `(type, (parameters,))`: how a law pickles (and copies), rebuilt from its parameters.
fn reduce<'py, T: Serialize>(
    ty: Bound<'py, PyType>,
    law: &T,
) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
    let py = ty.py();
    let params = pythonize::pythonize(py, law)?;
    Ok((ty, PyTuple::new(py, [params])?))
}

/// A law class: the core law it owns, made (and validated) from its parameters, pickled
/// as them, and the methods that evaluate it.
macro_rules! law_class {
    ($(#[$doc:meta])* $class:ident($core:ty) as $name:literal { $($methods:tt)* }) => {
        $(#[$doc])*
        #[pyclass(frozen, eq, module = "railcrash._core", name = $name)]
        #[derive(Debug, PartialEq)]
        pub struct $class($core);

        #[pymethods]
        impl $class {
            /// The law of `params` (the pydantic law's parameters), validated by the core.
            #[new]
            fn new(py: Python<'_>, params: &Bound<'_, PyAny>) -> PyResult<Self> {
                guarded(py, || Ok($class(from_py(params, "")?)))
            }

            fn __reduce__<'py>(
                slf: &Bound<'py, Self>,
            ) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
                reduce(slf.get_type(), &slf.get().0)
            }

            $($methods)*
        }
    };
}

law_class! {
/// An axial law (`railcrash.laws` of kind piecewise_linear, staged_coupler, crush, …).
PyAxialLaw(AxialLaw) as "AxialLaw" {
    /// What the law implies: its steepest stiffness (N/m), and where it has them its
    /// plastic onset (N), a staged coupler's stroke and the deflections its tube and
    /// buckling stages start at (m).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("max_stiffness", self.0.max_stiffness())?;
        if let AxialLaw::PiecewiseLinear(l) = &self.0 {
            d.set_item("plastic_onset", l.plastic_onset())?;
        }
        if let AxialLaw::StagedCoupler(c) = &self.0 {
            d.set_item("max_stroke", c.max_stroke())?;
            d.set_item("tube_start", c.tube_start())?;
            d.set_item("buckling_start", c.buckling_start())?;
        }
        Ok(d)
    }

    /// Virgin loading force (N) at each deflection (m).
    fn envelope<'py>(
        &self,
        py: Python<'py>,
        deflection: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(py, || {
            map_array(py, &deflection, "deflection", |d| self.0.envelope(d))
        })
    }

    /// Force (N), work, stored and dissipated energy (J) along a deflection history
    /// (m) from the virgin state; `rates` (m/s, one per point) feed viscous terms.
    #[pyo3(signature = (path, rates = None))]
    fn response<'py>(
        &self,
        py: Python<'py>,
        path: PyReadonlyArray1<'py, f64>,
        rates: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guarded(py, || {
            let p = slice(&path, "path")?;
            let r = match &rates {
                Some(r) => {
                    let r = slice(r, "rates")?;
                    same_len(p, r, "rates")?;
                    Some(r)
                }
                None => None,
            };
            response_dict(py, laws::axial_response(&self.0, p, r))
        })
    }
}
}

law_class! {
/// A coupler's pitch or yaw joint (`railcrash.laws.Hinge`).
PyHinge(Hinge) as "Hinge" {
    /// Moment (N·m) at rest at each angle (rad) under a constant axial compression (N).
    fn envelope<'py>(
        &self,
        py: Python<'py>,
        angle: PyReadonlyArray1<'py, f64>,
        axial_force: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(py, || {
            map_array(py, &angle, "angle", |a| self.0.envelope(a, axial_force))
        })
    }

    /// Moment and energies along a quasi-static angle history (rad) under axial
    /// compression (N, one value per point).
    fn response<'py>(
        &self,
        py: Python<'py>,
        angle: PyReadonlyArray1<'py, f64>,
        axial_force: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guarded(py, || {
            let (a, n) = (slice(&angle, "angle")?, slice(&axial_force, "axial_force")?);
            same_len(a, n, "axial_force")?;
            response_dict(py, laws::hinge_response(&self.0, a, n))
        })
    }
}
}

law_class! {
/// Regularised Coulomb friction (`railcrash.laws.Friction`).
PyFriction(Friction) as "Friction" {
    /// Friction force (N) at each sliding velocity (m/s) under a normal force (N).
    fn force<'py>(
        &self,
        py: Python<'py>,
        velocity: PyReadonlyArray1<'py, f64>,
        normal_force: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(py, || {
            map_array(py, &velocity, "velocity", |v| self.0.force(v, normal_force))
        })
    }

    /// Friction force and dissipated energy along a sliding path (m) at times (s) under
    /// normal forces (N), one per point.
    fn response<'py>(
        &self,
        py: Python<'py>,
        position: PyReadonlyArray1<'py, f64>,
        time: PyReadonlyArray1<'py, f64>,
        normal_force: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guarded(py, || {
            let (x, t, n) = (
                slice(&position, "position")?,
                slice(&time, "time")?,
                slice(&normal_force, "normal_force")?,
            );
            same_len(x, t, "time")?;
            same_len(x, n, "normal_force")?;
            response_dict(py, laws::friction_response(&self.0, x, t, n))
        })
    }
}
}

law_class! {
/// A drawbar with a plastic hinge (`railcrash.laws.BucklingModel`).
PyBucklingModel(BucklingModel) as "BucklingModel" {
    /// Buckling load (N) at each angle of the coupler to the cars (rad).
    fn load<'py>(
        &self,
        py: Python<'py>,
        angle: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(py, || map_array(py, &angle, "angle", |a| self.0.load(a)))
    }
}
}
