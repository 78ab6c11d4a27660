"""Component tests of the reference study, run in the multibody model.

``car_body_test``: the study's quasi-static car-body test (its Fig. 12 analogue). An
intermediate car stands on its rails against a rigid wall through a stiff platen at one
mounting base, and a force on its body rises slowly past what that end can carry: the end's
force–displacement curve, its maximum load and the way it deflects laterally come out of
the car's own end structure (both halves, their strengths and the underframe's lateral
pivot). The rear end is tested by turning the car round, its left and right swapped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .laws import PiecewiseLinear
from .run import run
from .scenario import Device, RigidWall, Scenario, Train
from .vehicle import Push, Sides

__all__ = ["EndTest", "car_body_test"]

PLATEN_STIFFNESS = 1e9
"""Stiffness of the test rig's platen, N/m (stiff against the 4e8 N/m car end)."""


@dataclass(frozen=True)
class EndTest:
    """One end of the quasi-static car-body test."""

    end: str
    displacement: np.ndarray
    """Crush of the end (mean of its two halves), m."""
    force: np.ndarray
    """Load on the mounting base, N."""
    lateral: np.ndarray
    """Lateral displacement of the mounting base, m (+: the car's left)."""
    max_load: float
    """N"""
    deflects_toward: str
    """"left", "right" or "none" (below 0.1 mm) at the maximum load."""

    def as_dict(self) -> dict[str, Any]:
        return {
            "end": self.end,
            "max_load": self.max_load,
            "deflects_toward": self.deflects_toward,
            "displacement": self.displacement.tolist(),
            "force": self.force.tolist(),
            "lateral": self.lateral.tolist(),
        }


def _one_end(scenario: Scenario, car_index: int, end: str, ramp_time: float) -> EndTest:
    car = scenario.train.cars[car_index]
    if end == "rear":
        # Turned round: the rear end faces the wall, its right half now on the left.
        car = car.replace(
            front_structure=car.rear_structure,
            rear_structure=car.front_structure,
            front_sides=Sides(left=car.rear_sides.right, right=car.rear_sides.left),
            rear_sides=Sides(left=car.front_sides.right, right=car.front_sides.left),
        )
    law = car.front_structure
    if law is None:
        raise ValueError(f"train.cars[{car_index}].{end}_structure = None: expected an end structure to test")
    sides = car.front_sides
    expected = float(np.max(law.envelope(np.linspace(0, 2, 2001)))) * 0.5 * (sides.left + sides.right)
    platen = Device(name="platen", law=PiecewiseLinear(points=[(-1.0, 0.0), (0.0, 0.0), (1.0, PLATEN_STIFFNESS)]))
    test = scenario.replace(
        name=f"car-body test, {end} end",
        model="multibody",
        speed=0.0,
        train=Train(cars=[car], front=[platen]),
        obstacle=RigidWall(),
        end_time=ramp_time,
        push=Push(force=1.1 * expected, ramp_time=ramp_time),
        imperfections=[],
    )
    r = run(test)
    ch = r.channels
    name = car.name
    crush = 0.5 * (ch[f"crush:{name}.front.left"] + ch[f"crush:{name}.front.right"])
    force = ch["force:front.platen"]
    lateral = ch[f"base_y:{name}.front"]
    if end == "rear":
        lateral = -lateral
    k = int(np.argmax(force))
    side = "none" if abs(lateral[k]) < 1e-4 else ("left" if lateral[k] > 0 else "right")
    return EndTest(end, crush.copy(), force.copy(), lateral.copy(), float(force[k]), side)


def car_body_test(scenario: Scenario, car_index: int = 1, ramp_time: float = 2.0) -> dict[str, EndTest]:
    """The quasi-static test of car ``car_index`` of ``scenario`` (its vehicle data and end
    structures): each end pressed against a rigid platen by a force on the car body rising
    over ``ramp_time`` (s) to 1.1 × what the end can carry."""
    return {end: _one_end(scenario, car_index, end, ramp_time) for end in ("front", "rear")}
