//! `railcrash._core`: the PyO3 binding of railcrash-core. It only converts: Python dicts
//! into the core's serde types, numpy arrays into slices, results back into numpy arrays
//! (moved, not copied) and core errors into `railcrash.errors` exceptions. No physics here.

mod batch;
mod compiled;
mod errors;
mod interrupt;
mod laws;
mod multibody;
mod summary;

use std::panic::{catch_unwind, AssertUnwindSafe};

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use railcrash_core::laws::{self as core_laws, AxialLaw, StagedCouplerParams};
use railcrash_core::recording::Recording;
use railcrash_core::{longitudinal, Built};
use serde::de::DeserializeOwned;

/// Deserialise a Python object (a dict from pydantic's `model_dump`) into a core type;
/// failures name the path inside `what`.
pub(crate) fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    // Nothing stale from before. Valid input, the common case, is read without tracking the
    // path (a tenth of a model's reading and building); input that fails is read again with
    // it, for the message that names the field.
    railcrash_core::error::take_deserialization_error();
    if let Ok(v) = T::deserialize(&mut pythonize::Depythonizer::from_object(obj)) {
        return Ok(v);
    }
    railcrash_core::error::take_deserialization_error();
    let mut de = pythonize::Depythonizer::from_object(obj);
    serde_path_to_error::deserialize(&mut de).map_err(|e| errors::input_error(obj.py(), what, e))
}

/// A run's channels into `d`: `channel_names`, `channel_units` and `channels`, a
/// (channels × samples) array that takes the buffer over without copying.
pub(crate) fn put_recording(py: Python<'_>, d: &Bound<'_, PyDict>, rec: Recording) -> PyResult<()> {
    let shape = [rec.names.len(), rec.n_samples];
    d.set_item("channel_names", rec.names)?;
    d.set_item("channel_units", rec.units)?;
    d.set_item("channels", rec.data.into_pyarray(py).reshape(shape)?)?;
    Ok(())
}

/// A built model's step, its limit and its size into `d` (s, -, element-steps, s).
pub(crate) fn put_clock(
    d: &Bound<'_, PyDict>,
    clock: &railcrash_core::clock::Clock,
    element_steps: f64,
    seconds_per_element_step: f64,
) -> PyResult<()> {
    d.set_item("dt", clock.dt)?;
    d.set_item("dt_critical", clock.dt_critical)?;
    d.set_item("dt_limited_by", &clock.dt_limited_by)?;
    d.set_item("n_steps", clock.n_steps)?;
    d.set_item("element_steps", element_steps)?;
    d.set_item(
        "estimated_seconds",
        element_steps * seconds_per_element_step,
    )?;
    Ok(())
}

/// A law evaluated pointwise over a float64 array called `name`.
fn map_array<'py>(
    py: Python<'py>,
    x: &PyReadonlyArray1<'py, f64>,
    name: &str,
    f: impl Fn(f64) -> f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let out: Vec<f64> = slice(x, name)?.iter().map(|&v| f(v)).collect();
    Ok(out.into_pyarray(py))
}

/// Run `f`, turning a panic into a `RailcrashError`.
pub(crate) fn guarded<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => Err(errors::panic_to_py(py, payload)),
    }
}

fn slice<'a>(a: &'a PyReadonlyArray1<'_, f64>, name: &str) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| {
        pyo3::exceptions::PyValueError::new_err(format!(
            "{name}: expected a contiguous float64 array"
        ))
    })
}

fn same_len(a: &[f64], b: &[f64], name: &str) -> PyResult<()> {
    if a.len() == b.len() {
        Ok(())
    } else {
        Err(pyo3::exceptions::PyValueError::new_err(format!(
            "{name}: expected {} values, got {}",
            a.len(),
            b.len()
        )))
    }
}

fn response_dict<'py>(py: Python<'py>, r: core_laws::Response) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("force", r.force.into_pyarray(py))?;
    d.set_item("work", r.work.into_pyarray(py))?;
    d.set_item("stored", r.stored.into_pyarray(py))?;
    d.set_item("dissipated", r.dissipated.into_pyarray(py))?;
    Ok(d)
}

/// The law and force factor of a car-end half of strength `strength` built on `law`
/// with `sides`' weakening (`Sides::half`).
#[pyfunction]
fn half_law<'py>(
    py: Python<'py>,
    law: &Bound<'py, PyAny>,
    sides: &Bound<'py, PyAny>,
    strength: f64,
    path: &str,
) -> PyResult<(Bound<'py, PyAny>, f64)> {
    guarded(py, || {
        let law: AxialLaw = from_py(law, "law")?;
        let sides: railcrash_core::scenario::Sides = from_py(sides, path)?;
        let (half, factor) = sides
            .half(&law, strength, path)
            .map_err(errors::CoreError)?;
        Ok((pythonize::pythonize(py, &half)?, factor))
    })
}

/// Fit a staged law (the study's third-stage method, or the rigid stage's own slope with
/// `slope = "stage"`); returns the law's parameters and the fit's report.
#[pyfunction]
#[pyo3(signature = (displacement, force, max_stroke, base, slope = "study"))]
fn fit_staged<'py>(
    py: Python<'py>,
    displacement: PyReadonlyArray1<'py, f64>,
    force: PyReadonlyArray1<'py, f64>,
    max_stroke: f64,
    base: &Bound<'py, PyAny>,
    slope: &str,
) -> PyResult<Bound<'py, PyAny>> {
    guarded(py, || {
        let base: StagedCouplerParams = from_py(base, "base")?;
        let slope = match slope {
            "study" => core_laws::fit::Slope::Study,
            "stage" => core_laws::fit::Slope::Stage,
            other => {
                let e = railcrash_core::Error::invalid("slope", other, "'study' or 'stage'");
                return Err(errors::to_py(py, e));
            }
        };
        let fitted = core_laws::fit::fit_staged_with(
            slice(&displacement, "displacement")?,
            slice(&force, "force")?,
            max_stroke,
            &base,
            slope,
        )
        .map_err(errors::CoreError)?;
        let d = PyDict::new(py);
        d.set_item("law", pythonize::pythonize(py, fitted.law.params())?)?;
        d.set_item("report", pythonize::pythonize(py, &fitted.report)?)?;
        Ok(d.into_any())
    })
}

/// A scenario read and its model built by the engine its `model` names.
fn built(scenario: &Bound<'_, PyAny>) -> PyResult<Built> {
    let spec: railcrash_core::scenario::Scenario = from_py(scenario, "")?;
    Ok(Built::build(&spec).map_err(errors::CoreError)?)
}

/// Build a scenario's model (validation and time step) without running it.
#[pyfunction]
fn model_info<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || match &built(scenario)? {
        Built::Longitudinal(m) => model_dict(py, m),
        Built::Multibody(m) => multibody::model_dict(py, m),
    })
}

/// Run a scenario without the GIL; Ctrl-C stops it.
#[pyfunction]
fn run<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || run_built(py, &built(scenario)?))
}

/// Run a built model without the GIL: the dict `railcrash.Result` (or `MultibodyResult`)
/// reads.
pub(crate) fn run_built<'py>(py: Python<'py>, b: &Built) -> PyResult<Bound<'py, PyDict>> {
    match b {
        Built::Longitudinal(m) => run_longitudinal_model(py, m),
        Built::Multibody(m) => multibody::run_multibody_model(py, m),
    }
}

fn model_dict<'py>(py: Python<'py>, m: &longitudinal::Model) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    put_clock(
        &d,
        &m.clock,
        m.element_steps,
        longitudinal::model::SECONDS_PER_ELEMENT_STEP,
    )?;
    let nodes = PyList::empty(py);
    for n in &m.nodes {
        let nd = PyDict::new(py);
        nd.set_item("name", &n.name)?;
        nd.set_item("mass", n.mass)?;
        nd.set_item("v0", n.v0)?;
        nd.set_item("car", n.car)?;
        nodes.append(nd)?;
    }
    d.set_item("nodes", nodes)?;
    let elements = PyList::empty(py);
    for e in &m.elements {
        let ed = PyDict::new(py);
        ed.set_item("name", &e.name)?;
        ed.set_item("kind", e.kind.as_str())?;
        ed.set_item("law", pythonize::pythonize(py, &e.law)?)?;
        ed.set_item("front", &m.nodes[e.front].name)?;
        ed.set_item("rear", &m.nodes[e.rear].name)?;
        ed.set_item("gap", e.gap)?;
        elements.append(ed)?;
    }
    d.set_item("elements", elements)?;
    let cars = PyList::empty(py);
    for c in &m.cars {
        let cd = PyDict::new(py);
        cd.set_item("name", &c.name)?;
        cd.set_item("node", &m.nodes[c.node].name)?;
        cd.set_item("unit", c.unit)?;
        cars.append(cd)?;
    }
    d.set_item("cars", cars)?;
    Ok(d)
}

/// Run a built longitudinal model without the GIL: the dict `railcrash.Result` reads.
fn run_longitudinal_model<'py>(
    py: Python<'py>,
    model: &longitudinal::Model,
) -> PyResult<Bound<'py, PyDict>> {
    {
        let expected = model.element_steps * longitudinal::model::SECONDS_PER_ELEMENT_STEP;
        let out = interrupt::run_released(py, expected, |cancel| longitudinal::run(model, cancel))?;
        let d = model_dict(py, model)?;
        let summary = summary::Summary::from(longitudinal::Summary::of(model, &out));
        d.set_item("summary", Py::new(py, summary)?)?;
        let events = PyList::empty(py);
        for (e, name) in out.named_events(model) {
            events.append((e.time, e.kind.as_str(), name))?;
        }
        d.set_item("events", events)?;
        d.set_item("events_dropped", out.events.dropped)?;
        d.set_item("stop", pythonize::pythonize(py, &out.stop)?)?;
        put_recording(py, &d, out.recording)?;
        Ok(d)
    }
}

/// A deliberate panic, so that tests can check that no panic ever reaches Python as
/// anything but a `RailcrashError`.
#[pyfunction]
fn _panic_for_test(py: Python<'_>, message: &str) -> PyResult<()> {
    guarded(py, || panic!("{message}"))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(half_law, m)?)?;
    m.add_function(wrap_pyfunction!(fit_staged, m)?)?;
    m.add_function(wrap_pyfunction!(model_info, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(batch::check_batch, m)?)?;
    m.add_function(wrap_pyfunction!(multibody::linearize_multibody, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_variants, m)?)?;
    m.add_class::<compiled::CompiledScenario>()?;
    m.add_class::<summary::Summary>()?;
    m.add_class::<laws::PyAxialLaw>()?;
    m.add_class::<laws::PyHinge>()?;
    m.add_class::<laws::PyFriction>()?;
    m.add_class::<laws::PyBucklingModel>()?;
    m.add(
        "COUPLER_STAGES",
        railcrash_core::summary::COUPLER_STAGES.to_vec(),
    )?;
    m.add("VERDICT_UNIT", railcrash_core::summary::VERDICT_UNIT)?;
    m.add("STAGE_UNIT", railcrash_core::summary::STAGE_UNIT)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    // Private: in the module, for the tests, but not in what it exports.
    m.index()?.call_method1("remove", ("_panic_for_test",))?;
    Ok(())
}
