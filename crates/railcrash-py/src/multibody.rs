//! Binding of the multibody engine: scenario in, model description or run results out.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use railcrash_core::multibody::{self, Model};
use railcrash_core::scenario::Scenario;

use crate::{errors, from_py, guarded, interrupt};

fn build(scenario: &Bound<'_, PyAny>) -> PyResult<Model> {
    let spec: Scenario = from_py(scenario, "")?;
    Ok(Model::build(&spec).map_err(errors::CoreError)?)
}

pub(crate) fn model_dict<'py>(py: Python<'py>, m: &Model) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("model", "multibody")?;
    crate::put_clock(
        &d,
        &m.clock,
        m.element_steps,
        railcrash_core::multibody::model::SECONDS_PER_ELEMENT_STEP,
    )?;
    let bodies = PyList::empty(py);
    for (i, b) in m.bodies.iter().enumerate() {
        let bd = PyDict::new(py);
        bd.set_item("name", &b.name)?;
        bd.set_item("mass", b.mass)?;
        bd.set_item("inertia", b.inertia.as_slice().to_vec())?;
        bd.set_item("position", m.x0[i].as_slice().to_vec())?;
        bodies.append(bd)?;
    }
    d.set_item("bodies", bodies)?;
    let cars = PyList::empty(py);
    for c in &m.cars {
        let cd = PyDict::new(py);
        cd.set_item("name", &c.name)?;
        cd.set_item("body", &m.bodies[c.body].name)?;
        cd.set_item(
            "wheelsets",
            c.wheelsets
                .iter()
                .map(|&w| m.bodies[w].name.clone())
                .collect::<Vec<_>>(),
        )?;
        cars.append(cd)?;
    }
    d.set_item("cars", cars)?;
    d.set_item(
        "couplers",
        m.couplers
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>(),
    )?;
    let axials = PyList::empty(py);
    for a in &m.axials {
        let ad = PyDict::new(py);
        ad.set_item("name", &a.name)?;
        ad.set_item("kind", a.kind.as_str())?;
        axials.append(ad)?;
    }
    d.set_item("axials", axials)?;
    d.set_item(
        "bushings",
        m.bushings
            .iter()
            .map(|b| b.name.clone())
            .collect::<Vec<_>>(),
    )?;
    let wheelsets = PyList::empty(py);
    for w in &m.wheelsets {
        let wd = PyDict::new(py);
        wd.set_item("name", &w.name)?;
        wd.set_item(
            "wheels",
            w.wheels
                .iter()
                .map(|&i| m.wheels[i].name.clone())
                .collect::<Vec<_>>(),
        )?;
        wheelsets.append(wd)?;
    }
    d.set_item("wheelsets", wheelsets)?;
    let scaling = railcrash_core::multibody::summary::MassScaling::of(m);
    d.set_item("mass_scaling", pythonize::pythonize(py, &scaling)?)?;
    let subcycling = railcrash_core::multibody::summary::Subcycling::of(m);
    d.set_item("subcycling", pythonize::pythonize(py, &subcycling)?)?;
    Ok(d)
}

/// Run a multibody scenario to its end time without the GIL and linearise the train about
/// its state there: the growing modes, their rates and where they act.
#[pyfunction]
#[pyo3(signature = (scenario, keep = 12))]
pub fn linearize_multibody<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    keep: usize,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let model = build(scenario)?;
        let (out, mg) = interrupt::run_detached(py, |cancel| {
            let out = multibody::run(&model, cancel)?;
            let mg = railcrash_core::multibody::linear::margins(&model, &out.state, keep);
            Ok((out, mg))
        })?;
        let d = PyDict::new(py);
        d.set_item("time", out.state.time)?;
        d.set_item(
            "couplers",
            model
                .couplers
                .iter()
                .map(|c| c.name.clone())
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "forces",
            out.state.couplers.iter().map(|c| c.f).collect::<Vec<_>>(),
        )?;
        d.set_item("growth_rates", mg.rates)?;
        d.set_item("undamped_rates", mg.undamped)?;
        d.set_item("lateral", mg.lateral)?;
        d.set_item("vertical", mg.vertical)?;
        d.set_item("body_lateral_share", mg.body_lateral_share)?;
        Ok(d)
    })
}

/// Run a built multibody model without the GIL: the dict `railcrash.MultibodyResult` reads.
pub(crate) fn run_multibody_model<'py>(
    py: Python<'py>,
    model: &Model,
) -> PyResult<Bound<'py, PyDict>> {
    {
        let expected = model.element_steps * multibody::model::SECONDS_PER_ELEMENT_STEP;
        let out = interrupt::run_released(py, expected, |cancel| multibody::run(model, cancel))?;
        let d = model_dict(py, model)?;
        let summary = crate::summary::Summary::from(multibody::Summary::of(model, &out));
        d.set_item("summary", Py::new(py, summary)?)?;
        let events = PyList::empty(py);
        for (e, name) in out.named_events(model) {
            events.append((e.time, e.kind.as_str(), name))?;
        }
        d.set_item("events", events)?;
        d.set_item("events_dropped", out.events.dropped)?;
        d.set_item("stop", pythonize::pythonize(py, &out.stop)?)?;
        let s = &out.state;
        let springs = PyDict::new(py);
        for (b, st) in model.bushings.iter().zip(&s.bushings) {
            springs.set_item(&b.name, b.deflection(st).as_slice().to_vec())?;
        }
        d.set_item("final_spring_deflection", springs)?;
        crate::put_recording(py, &d, out.recording)?;
        Ok(d)
    }
}
