"""Component tests of the reference study, run in the multibody model.

``car_body_test``: the study's quasi-static car-body test (its Fig. 12 analogue). An
intermediate car stands on its rails against a rigid wall through a stiff platen at one
mounting base, and a force on its body rises slowly past what that end can carry: the end's
force–displacement curve, its maximum load and the way it deflects laterally come out of
the car's own end structure (both halves, their strengths and the underframe's lateral
pivot). The rear end is tested by turning the car round, its left and right swapped.

``joint_map``: the reference train's lateral outcome as the unknowns that decide it vary:
the coupler joints' yaw spring, the free gap at which neighbouring car bodies meet (or that
they never do) and the sign of a seeded imperfection (see ``railcrash.design``: a bar under
compression kinks between its joints once the load passes what their springs and the car
ends' suspensions hold; the car bodies' contact then holds neighbouring ends together).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np

from .design import end_max_load
from .laws import PiecewiseLinear
from .run import run
from .scenario import Device, RigidWall, Scenario, Train
from .vehicle import Push

__all__ = ["EndTest", "MapPoint", "car_body_test", "fit_lateral_pivot", "joint_map", "with_end_gap", "with_joint_stiffness"]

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
    crush_left: np.ndarray
    """Crush of the end's left half, m (the car's left, whichever way the test turns it)."""
    crush_right: np.ndarray
    """Crush of its right half, m."""
    turn: np.ndarray
    """Turn of the mounting base on the car body, rad (+: toward the car's right): the
    halves' crush difference over their spacing."""
    hinge_swing: np.ndarray
    """Lateral swing of the coupler's hinge on the car body, m (+: toward the right):
    turn × the underframe's lateral pivot."""
    max_load: float
    """N"""
    deflects_toward: str
    """"left", "right" or "none" (a turn below 1e-4 rad) at the maximum load."""

    def at(self, force: float) -> dict[str, float]:
        """The halves' crush (m), the base's turn (rad) and the hinge's swing (m) when the
        load first reaches ``force`` (N); NaN if it never does."""
        reached = np.nonzero(self.force >= force)[0]
        if len(reached) == 0:
            return {k: math.nan for k in ("crush_left", "crush_right", "turn", "hinge_swing")}
        i = int(reached[0])
        return {"crush_left": float(self.crush_left[i]), "crush_right": float(self.crush_right[i]),
                "turn": float(self.turn[i]), "hinge_swing": float(self.hinge_swing[i])}

    def as_dict(self) -> dict[str, Any]:
        return {
            "end": self.end,
            "max_load": self.max_load,
            "deflects_toward": self.deflects_toward,
            "displacement": self.displacement.tolist(),
            "force": self.force.tolist(),
            "lateral": self.lateral.tolist(),
            "crush_left": self.crush_left.tolist(),
            "crush_right": self.crush_right.tolist(),
            "hinge_swing": self.hinge_swing.tolist(),
        }


def _one_end(scenario: Scenario, car_index: int, end: str, ramp_time: float, platen_friction: float | None = None,
             up_to: float | None = None) -> EndTest:
    """One end of the car-body test; ``up_to`` (N) stops the push just past that load, at
    the same loading rate."""
    car = scenario.train.cars[car_index]
    if end == "rear":
        # Turned round: the rear end faces the wall, its right half now on the left.
        car = car.replace(
            front_structure=car.rear_structure,
            rear_structure=car.front_structure,
            front_sides=car.rear_sides.mirrored(),
            rear_sides=car.front_sides.mirrored(),
        )
    law = car.front_structure
    if law is None:
        raise ValueError(f"train.cars[{car_index}].{end}_structure = None: expected an end structure to test")
    expected = end_max_load(law, car.front_sides)
    stop = 1.0 if up_to is None else min(1.0, 1.02 * up_to / (1.1 * expected))
    platen = Device(name="platen", law=PiecewiseLinear(points=[(-1.0, 0.0), (0.0, 0.0), (1.0, PLATEN_STIFFNESS)]))
    vehicle = scenario.vehicle if platen_friction is None else scenario.vehicle.replace(face_friction=platen_friction)
    test = scenario.replace(
        vehicle=vehicle,
        name=f"car-body test, {end} end",
        model="multibody",
        speed=0.0,
        train=Train(cars=[car], front=[platen]),
        obstacle=RigidWall(),
        end_time=ramp_time * stop,
        push=Push(force=1.1 * expected, ramp_time=ramp_time),
        imperfections=[],
    )
    r = run(test)
    ch = r.channels
    name = car.name
    left, right = ch[f"crush:{name}.front.left"], ch[f"crush:{name}.front.right"]
    force = ch["force:front.platen"]
    lateral = ch[f"base_y:{name}.front"]
    if end == "rear":
        # Turned round: the tested car's left half is the rear end's right.
        lateral, left, right = -lateral, right, left
    ce = scenario.vehicle.car_end
    turn = (right - left) / (2.0 * ce.half_spacing)
    k = int(np.argmax(force))
    side = "none" if abs(turn[k]) < 1e-4 else ("right" if turn[k] > 0 else "left")
    return EndTest(end, 0.5 * (left + right), force.copy(), lateral.copy(), left.copy(), right.copy(), turn,
                   ce.lateral_pivot * turn, float(force[k]), side)


def car_body_test(
    scenario: Scenario, car_index: int = 1, ramp_time: float = 2.0, platen_friction: float | None = None
) -> dict[str, EndTest]:
    """The quasi-static test of car ``car_index`` of ``scenario`` (its vehicle data and end
    structures): each end pressed against a rigid platen by a force on the car body rising
    over ``ramp_time`` (s) to 1.1 × what the end can carry. The platen grips the base with
    ``platen_friction`` (-; None: the scenario's ``vehicle.face_friction``), which holds
    back its lateral swing; 0 lets the underframe alone decide it."""
    return {end: _one_end(scenario, car_index, end, ramp_time, platen_friction) for end in ("front", "rear")}


def fit_lateral_pivot(
    scenario: Scenario, force: float, swing: float, car_index: int = 1, tol: float = 1e-3, max_pivot: float = 3.0
) -> float:
    """The underframe's lateral pivot (``vehicle.car_end.lateral_pivot``, m) at which the
    quasi-static test's rear end swings its coupler hinge ``swing`` (m, toward its weak side)
    when its load first reaches ``force`` (N): calibrates the pivot against a measured or
    FE quasi-static test of the car body whose base was free to swing (a frictionless
    platen here, so that the rig does not hold the swing back). The swing is pivot × turn,
    and the turn then changes little with the pivot, so a fixed-point iteration on
    pivot = swing / turn converges in a few tests; pivots beyond ``max_pivot`` (m) are
    refused."""
    if not swing > 0:
        raise ValueError(f"swing = {swing}: expected a positive lateral swing of the hinge, m")
    ce = scenario.vehicle.car_end
    pivot = ce.lateral_pivot
    for _ in range(20):
        variant = scenario.replace(vehicle=scenario.vehicle.replace(car_end=ce.replace(lateral_pivot=pivot)))
        turn = abs(_one_end(variant, car_index, "rear", 2.0, platen_friction=0.0, up_to=force).at(force)["turn"])
        if math.isnan(turn):
            raise ValueError(f"force = {force:.6g} N: expected a load the rear end reaches (it carries less)")
        if turn < 1e-6:
            raise ValueError(f"train.cars[{car_index}].rear_sides: the rear end does not turn at {force:.6g} N "
                             "(equal halves), so no pivot gives it a lateral swing")
        new = swing / turn
        if new > max_pivot:
            raise ValueError(f"swing = {swing}: expected a swing the end reaches with a pivot up to {max_pivot} m "
                             f"(it turns {turn:.3g} rad at {force:.6g} N)")
        if abs(new - pivot) <= tol * new:
            return new
        pivot = new
    raise ValueError(f"swing = {swing}: the pivot did not settle (last {pivot:.4g} m)")


@dataclass(frozen=True)
class MapPoint:
    """One run of ``joint_map``."""

    model: int
    joint_stiffness: float
    """The couplers' yaw-joint spring, N·m/rad (linear)."""
    end_gap: float | None
    """Free gap at which neighbouring car bodies meet, m (None: they never do)."""
    seed: float
    """Lateral offset of the second car at the start, m (its sign is the seed's)."""
    lateral_buckling: float
    """Largest lateral buckling of any car (its two bases' lateral offset), m."""
    sawtooth: bool
    derailed: int
    """Derailed wheelsets."""
    derailed_wheelsets: list[str]
    max_y_over_q: float
    max_wheel_lift: float
    """m"""
    kink_load: float
    """The smallest kink load of the train's couplers (``railcrash.design.kink_check``), N."""
    check_force: float
    """The force the coupler check holds it against (the buckling load, or what the weaker
    end carries), N."""

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


JOINT_STIFFNESSES = (0.0, 0.5e6, 1.0e6, 2.0e6, 4.0e6, 8.0e6)
"""Yaw-joint springs of the map, N·m/rad: from a free joint past the ~4.5 MN·m/rad at which
2k/L alone holds a 2 m bar at 4.5 MN."""
END_GAPS = (0.6, 0.8, 1.0, None)
"""End gaps of the map, m: the preset's 0.6 m (just past the coupler's stroke to its
buckling load), two wider, and car bodies that never meet."""
SEEDS = (1e-3, -1e-3)
"""Lateral offsets of the second car at the start, m."""


def with_joint_stiffness(s: Scenario, k: float) -> Scenario:
    """``s`` with the couplers' yaw joints (the vehicle's and any coupler's own) on a linear
    spring of ``k`` N·m/rad, everything else about them kept."""
    spring = [(0.0, 0.0), (1.0, float(k))]
    v = s.vehicle.replace(yaw_hinge=s.vehicle.yaw_hinge.replace(spring=spring))
    itfs = [i if i.coupler.yaw_hinge is None else
            i.replace(coupler=i.coupler.replace(yaw_hinge=i.coupler.yaw_hinge.replace(spring=spring)))
            for i in s.train.interfaces]
    return s.replace(vehicle=v, train=s.train.replace(interfaces=itfs))


def with_end_gap(s: Scenario, gap: float | None) -> Scenario:
    """``s`` with every interface's car bodies meeting at ``gap`` (m), or never (None)."""
    itfs = [i.replace(end_contact=None) if gap is None else i.replace(end_gap=gap) for i in s.train.interfaces]
    return s.replace(train=s.train.replace(interfaces=itfs))


def joint_map(
    models: tuple[int, ...] = (1, 2, 3, 4),
    joint_stiffnesses: tuple[float, ...] = JOINT_STIFFNESSES,
    end_gaps: tuple[float | None, ...] = END_GAPS,
    seeds: tuple[float, ...] = SEEDS,
    values: dict[str, float] | None = None,
) -> list[MapPoint]:
    """The study's models (presets ``reference-model-n``, with the field paths in
    ``values`` set as in ``railcrash.sweep.with_values``) at every combination of yaw-joint
    spring, end gap and seed: how far the train buckles, whether in a sawtooth, and whether
    it derails."""
    from . import presets
    from .design import check_coupler_matching
    from .sweep import with_values
    from .vehicle import Imperfection

    def point(task: tuple[int, float, float | None, float]) -> MapPoint:
        n, k, gap, seed = task
        base = with_values(presets.get(f"reference-model-{n}"), values or {})
        variant = with_end_gap(with_joint_stiffness(base, k), gap)
        variant = variant.replace(imperfections=[Imperfection(car=variant.train.cars[1].name, lateral=seed)])
        sm = run(variant).summary()
        checks = [c for c in check_coupler_matching(variant).couplers if c.kink is not None]
        worst = min(checks, key=lambda c: c.kink.critical_load)
        return MapPoint(
            model=n, joint_stiffness=k, end_gap=gap, seed=seed,
            lateral_buckling=max(c["lateral_buckling"] for c in sm["cars"]),
            sawtooth=bool(sm["sawtooth"]["detected"]),
            derailed=len(sm["derailed_wheelsets"]),
            derailed_wheelsets=list(sm["derailed_wheelsets"]),
            max_y_over_q=max(w["max_y_over_q"] for w in sm["wheelsets"]),
            max_wheel_lift=max(max(w["max_lift"]) for w in sm["wheelsets"]),
            kink_load=worst.kink.critical_load,
            check_force=float(worst.check_force),
        )

    # Each run releases the GIL: one thread per core runs them side by side.
    tasks = list(product(models, joint_stiffnesses, end_gaps, seeds))
    with ThreadPoolExecutor(max_workers=max(1, min(len(tasks), os.cpu_count() or 1))) as pool:
        return list(pool.map(point, tasks))
