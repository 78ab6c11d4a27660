"""The error hierarchy: classes, pickling, and that no Rust panic escapes as anything else."""

from __future__ import annotations

import pickle

import pytest

import railcrash
from railcrash import _core, laws


def test_hierarchy():
    assert issubclass(railcrash.ScenarioError, railcrash.RailcrashError)
    assert issubclass(railcrash.ScenarioError, ValueError)
    assert issubclass(railcrash.UnstableTimeStep, railcrash.ScenarioError)
    assert issubclass(railcrash.SimulationDiverged, railcrash.RailcrashError)


def test_a_rust_panic_arrives_as_a_railcrash_error():
    with pytest.raises(railcrash.RailcrashError) as e:
        _core._panic_for_test("boom")
    assert "boom" in str(e.value)
    assert type(e.value) is railcrash.RailcrashError


def test_errors_pickle_with_their_fields():
    d = railcrash.SimulationDiverged("blew up", 0.1, 12, 1e-5, "M3", "velocity", float("inf"))
    d2 = pickle.loads(pickle.dumps(d))
    assert (d2.time, d2.step, d2.dt, d2.element, d2.quantity) == (0.1, 12, 1e-5, "M3", "velocity")
    s = railcrash.ScenarioError("bad", [{"field": "speed", "value": -1, "expected": ">= 0"}])
    assert pickle.loads(pickle.dumps(s)).errors == s.errors
    u = railcrash.UnstableTimeStep("too big", 1e-3, 1e-4, "coupler M1-M2")
    u2 = pickle.loads(pickle.dumps(u))
    assert (u2.dt, u2.suggested, u2.element) == (1e-3, 1e-4, "coupler M1-M2")


@pytest.mark.parametrize(
    "make,fragments",
    [
        (lambda: laws.PiecewiseLinear(points=[(0, 0), (0.1, 1e5), (0.1, 2e5)]), ["points[2]", "increasing"]),
        (lambda: laws.StagedCoupler(tube_stroke=-0.1), ["tube_stroke", "-0.1"]),
        (lambda: laws.StagedCoupler(buckling_force=float("nan")), ["buckling_force"]),
        (lambda: laws.PiecewiseLinear(points=[(0, 0), (0.1, float("nan"))]), ["points"]),
        (lambda: laws.StagedCoupler(buckling_force=1.0e6), ["buckling_force", "1000000", "tube_force"]),
        (lambda: laws.StagedCoupler(unloading_stiffness=1e6), ["unloading_stiffness", "steepest"]),
        (
            lambda: laws.PiecewiseLinear(points=[(0, 0), (0.01, 1e6)], unloading=laws.StiffnessUnloading(stiffness=1e7)),
            ["unloading.stiffness", "steepest"],
        ),
        (lambda: laws.StagedCoupler(tube_forse=1.0), ["tube_forse"]),
    ],
)
def test_bad_law_parameters_name_the_field_value_and_expectation(make, fragments):
    with pytest.raises(railcrash.ScenarioError) as e:
        make()
    for f in fragments:
        assert f in str(e.value), str(e.value)
    assert e.value.errors and "field" in e.value.errors[0]
