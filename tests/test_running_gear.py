"""Running gear per car (issue 29, item 5): a train of a Co'Co' locomotive, a two-axle wagon
and a bogie wagon, each car with its own bogies, axles, length, body inertia and coupler
height. Each oracle is static equilibrium (each wheel's share of its car's weight, the
whole weight on the rails, nothing moving at rest) or a car's own input reaching its own
bodies."""

from __future__ import annotations

import numpy as np
import pytest

import railcrash
from railcrash import Car, Scenario, Train, presets
from railcrash.scenario import RigidWall

G = 9.81

COCO = {"axles_per_bogie": 3, "bogie_spacing": 10.0, "wheelbase": 3.6, "car_length": 20.0}
"""A six-axle locomotive: two three-axle bogies 10 m apart, 3.6 m between each bogie's outer axles (estimates)."""
TWO_AXLE = {
    "bogies": 0,
    "bogie_spacing": 9.0,
    "car_length": 14.0,
    "body_ixx": 2.0e4,
    "body_iyy": 3.0e5,
    "body_izz": 3.0e5,
    "coupler_height": 1.06,
}
"""An empty two-axle wagon: 9 m between its axles, its own light body and a coupler 60 mm higher (estimates)."""


def _mixed(speed: float = 0.0) -> Scenario:
    t = presets.loco_and_wagons(n_wagons=3)
    cars = list(t.cars)
    cars[0] = cars[0].replace(mass=120e3, vehicle=COCO)
    cars[1] = cars[1].replace(mass=14e3, vehicle=TWO_AXLE)
    cars[2] = cars[2].replace(vehicle={"coupler_height": 1.04})
    return Scenario(
        model="multibody",
        speed=speed,
        train=t.replace(cars=cars),
        obstacle=RigidWall(),
        end_time=0.5,
        imperfections=[],
    )


def _single(car: Car, vehicle: dict) -> Scenario:
    return Scenario(
        model="multibody",
        speed=0.0,
        train=Train(cars=[car.replace(vehicle=vehicle)], front=presets.buffer_pair(presets.side_buffer())),
        obstacle=RigidWall(),
        end_time=0.5,
    )


@pytest.mark.parametrize(
    ("vehicle", "wheelsets"),
    [(COCO, ["L-B1-W1", "L-B1-W2", "L-B1-W3", "L-B2-W1", "L-B2-W2", "L-B2-W3"]), (TWO_AXLE, ["L-W1", "L-W2"])],
)
def test_each_wheel_of_a_symmetric_car_carries_its_share_of_the_weight(vehicle, wheelsets):
    """A car alone at rest, symmetric fore and aft: its weight shared equally by its
    wheels, two per wheelset, whatever its running gear (the middle axle of a three-axle
    bogie under the bogie's centre takes as much as the outer two)."""
    mass = 90e3
    r = railcrash.run(_single(Car(name="L", mass=mass), vehicle))
    sm = r.summary()
    assert [w["name"] for w in sm["wheelsets"]] == wheelsets
    loads = [q for w in sm["wheelsets"] for q in w["final_load"]]
    assert len(loads) == 2 * len(wheelsets)
    for q in loads:
        assert q == pytest.approx(mass * G / len(loads), rel=5e-3)
    assert np.ptp(r.channels["z:L"]) < 1e-5


def test_a_train_of_different_running_gear_stands_at_rest_with_its_weight_on_the_rails():
    """The mixed train at rest: every body's weight on the rails, and nothing moves: the
    couplers between cars at different heights start at their hinge points' distance and
    rest at their slope, and each car stands on its own supports."""
    s = _mixed()
    r = railcrash.run(s)
    sm = r.summary()
    names = [w["name"] for w in sm["wheelsets"]]
    assert sum(n.startswith("L1-") for n in names) == 6
    assert [n for n in names if n.startswith("W1-")] == ["W1-W1", "W1-W2"]
    assert sum(n.startswith("W2-") for n in names) == 4
    frames = {w["name"]: w["frame"] for w in sm["wheelsets"]}
    assert frames["W1-W1"] == frames["W1-W2"] == "W1"  # a two-axle car's hang from its body
    assert sorted(f for n, f in frames.items() if n.startswith("L1-")) == ["L1-B1"] * 3 + ["L1-B2"] * 3
    total = sum(sum(w["final_load"]) for w in sm["wheelsets"])
    assert total == pytest.approx(sum(c.mass for c in s.train.cars) * G, rel=2e-3)
    for car in ("L1", "W1", "W2", "W3"):
        assert np.ptp(r.channels[f"z:{car}"]) < 1e-5, car
        assert np.abs(r.channels[f"pitch:{car}"]).max() < 1e-6, car
    assert max(c["max_tension"] for c in sm["couplers"]) < 1.0


def test_each_car_is_built_from_its_own_vehicle_data():
    """The two-axle wagon's body is its mass less its two wheelsets and two bases, with the
    inertia it gives; the locomotive's has six wheelsets and two bogies to lose; a bogie
    wagon keeps the scenario's."""
    s = _mixed()
    bodies = {b["name"]: b for b in railcrash.run(s.replace(end_time=0.01))._raw["bodies"]}
    v = s.vehicle
    base = v.car_end.base_mass
    wagon = bodies["W1"]
    assert wagon["mass"] == pytest.approx(14e3 - 2 * v.wheelset.mass - 2 * base, rel=1e-12)
    assert wagon["inertia"] == [TWO_AXLE["body_ixx"], TWO_AXLE["body_iyy"], TWO_AXLE["body_izz"]]
    loco = bodies["L1"]
    assert loco["mass"] == pytest.approx(120e3 - 2 * v.bogie.mass - 6 * v.wheelset.mass - 2 * base, rel=1e-12)
    assert bodies["W2"]["inertia"] == [v.body_ixx, v.body_iyy, v.body_izz]


def test_the_mixed_train_into_a_wall_keeps_its_energy_and_its_wheels():
    """At 5 km/h into the wall on its buffers: the energy balance holds and no wheelset of
    any kind of running gear leaves the rails."""
    sm = railcrash.run(_mixed(speed=5 / 3.6).replace(end_time=1.0)).summary()
    assert sm["status"] == "complete"
    assert abs(sm["energy"]["balance_error"]) < 0.01
    assert not sm["derailed_wheelsets"]


@pytest.mark.parametrize(
    ("override", "field"),
    [({"bogies": 1}, "bogies"), ({"axles_per_bogie": 4}, "axles_per_bogie"), ({"car_length": -1.0}, "car_length")],
)
def test_running_gear_that_cannot_be_is_refused_naming_the_car(override, field):
    s = _mixed()
    cars = list(s.train.cars)
    cars[2] = cars[2].replace(vehicle=override)
    with pytest.raises(railcrash.ScenarioError, match=rf"train\.cars\[2\]\.vehicle\.{field}"):
        s.replace(train=s.train.replace(cars=cars))


def test_a_car_lighter_than_its_running_gear_is_refused_counting_it():
    s = _mixed()
    cars = list(s.train.cars)
    cars[0] = cars[0].replace(mass=10e3)
    with pytest.raises(railcrash.ScenarioError, match=r"train\.cars\[0\]\.mass.*2 bogies, 6 wheelsets"):
        railcrash.run(s.replace(train=s.train.replace(cars=cars)))
