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


def test_nested_errors_keep_their_path_and_are_not_wrapped_twice():
    s = railcrash.presets.get("reference-1d")
    data = s.model_dump()
    data["train"]["cars"][3]["mass"] = -5
    with pytest.raises(railcrash.ScenarioError) as e:
        railcrash.Scenario.parse(data)
    assert str(e.value) == "train.cars[3].mass = -5: Input should be greater than 0"
    with pytest.raises(railcrash.ScenarioError) as e:
        s.replace(speed=-1.0)
    assert str(e.value) == "speed = -1.0: Input should be greater than or equal to 0"
    with pytest.raises(railcrash.ScenarioError) as e:
        s.train.cars[0].replace(front_structure={"kind": "crush", "plateau_force": -1, "stroke": 1})
    assert str(e.value) == "front_structure.plateau_force = -1: Input should be greater than 0"


def test_per_point_arrays_of_the_wrong_length_name_the_argument():
    from railcrash import laws

    with pytest.raises(railcrash.ScenarioError, match=r"axial_force = 3 values: expected one per angle point \(2\)"):
        laws.Hinge.linear(1e6, 0.1, 1e8).response([0.0, 0.1], [1.0, 2.0, 3.0])
    with pytest.raises(railcrash.ScenarioError, match="rates"):
        laws.Crush(plateau_force=1e6, stroke=0.3).response([0.0, 0.1], rates=[1.0])


def test_saving_never_leaves_the_chosen_folder(tmp_path):
    # A scenario is data: even a name made of path parts only ever lands in the folder given.
    s = railcrash.presets.get("single-absorber").replace(name="../../outside/evil")
    out = tmp_path / "results"
    railcrash.run(s).save(out)
    assert sorted(p.name for p in out.iterdir()) == ["channels.npz", "scenario.toml", "summary.json"]
    assert not (tmp_path / "outside").exists() and not (tmp_path.parent / "outside").exists()
