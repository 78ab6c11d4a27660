"""Results of a multibody run: the longitudinal summary's couplers, front, cars and energy,
plus what only a 3D model can show — coupler angles and buckling onset, lateral buckling
of the car bodies, underframe crush per side, wheel lift, derailment and sawtooth
buckling. SI units (angles in rad unless a key ends in ``_deg``)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .result import COUPLER_STAGES, Result
from .scenario import Scenario

__all__ = ["MultibodyResult"]


class MultibodyResult(Result):
    """The outcome of :func:`railcrash.run` for a scenario with ``model = "multibody"``.

    Channels (SI): ``force|deflection|stage|pitch_a|yaw_a|pitch_b|yaw_b:<coupler>`` (N, m,
    -, rad; ``a`` is the car ahead); ``x|y|z|roll|pitch|yaw|velocity:<car>`` (the car
    body's displacement in m, attitude in rad, speed in m/s);
    ``base_y|base_yaw|underframe_z:<car>.<front|rear>`` (mounting base lateral position,
    its yaw on the car body, the underframe's vertical deflection there);
    ``crush:<car>.<end>.<left|right>`` (m); ``lift:<wheel>`` (m above the rail top);
    ``lateral:<wheelset>`` (m); ``force|deflection:<device>``; ``energy:<term>`` (J).
    """

    def __init__(self, scenario: Scenario | Callable[[], Scenario], raw: dict[str, Any]) -> None:
        self._init_channels(scenario, raw)
        self.couplers: list[dict[str, Any]] = list(raw["coupler_stats"])
        self.wheels: dict[str, dict[str, Any]] = {w["name"]: w for w in raw["wheel_stats"]}
        self.car_names: list[str] = [c["name"] for c in raw["cars"]]

    def elements_of(self, kind: str) -> list[dict[str, Any]]:
        return [a for a in self._raw["axials"] if a["kind"] == kind]

    def _peak(self, name: str) -> float:
        return float(np.abs(self.channels[name]).max())

    def _coupler(self, c: dict[str, Any]) -> dict[str, Any]:
        onset = c["onset"]
        return {
            "name": c["name"],
            "max_force": c["max_force"],
            "time_of_max_force": c["time_of_max_force"],
            "max_stroke": c["max_deflection"],
            "stage_reached": COUPLER_STAGES.get(c["max_stage"], str(c["max_stage"]))
            if c["law_kind"] == "staged_coupler"
            else None,
            "buckling_onset": None
            if onset is None
            else {
                "time": onset[0],
                "force": onset[1],
                "pitch_deg": math.degrees(onset[2]),
                "yaw_deg": math.degrees(onset[3]),
            },
            "pitch_max": c["max_pitch"],
            "yaw_max": c["max_yaw"],
            "drawbar_kink_deg": math.degrees(c["kink"]),
        }

    def _car(self, name: str) -> dict[str, Any]:
        ch = self.channels
        peak, mean = self._car_decelerations(name)
        front_y, rear_y = ch[f"base_y:{name}.front"], ch[f"base_y:{name}.rear"]
        crush = {
            f"{end}_{side}": float(ch[f"crush:{name}.{end}.{side}"].max())
            for end in ("front", "rear")
            for side in ("left", "right")
        }
        for end in ("front", "rear"):
            crush[f"{end}_vertical"] = self._peak(f"underframe_z:{name}.{end}")
        return {
            "name": name,
            "max_deceleration": peak,
            "mean_deceleration": mean,
            "final_velocity": float(ch[f"velocity:{name}"][-1]),
            "lateral_buckling": float(np.abs(front_y - rear_y).max()),
            "lateral_buckling_sign": float(np.sign((front_y - rear_y)[np.argmax(np.abs(front_y - rear_y))])),
            "max_lateral": self._peak(f"y:{name}"),
            "underframe_crush": crush,
            "yaw_max": self._peak(f"yaw:{name}"),
        }

    def _wheelsets(self) -> list[dict[str, Any]]:
        out = []
        nadal_time = self.scenario.vehicle.wheel_rail.nadal_time
        for ws, lateral in zip(self._raw["wheelsets"], self._raw["wheelset_max_lateral"], strict=True):
            wheels = [self.wheels[w] for w in ws["wheels"]]
            times = [w["derail_time"] for w in wheels if w["derailed"]]
            out.append(
                {
                    "name": ws["name"],
                    "max_lift": [w["max_lift"] for w in wheels],
                    "max_lateral": lateral,
                    "max_y_over_q": max(w["max_y_over_q"] for w in wheels),
                    "max_nadal_time": max(w["max_over_nadal"] for w in wheels),
                    "max_climb_distance": max(w["max_climb_distance"] for w in wheels),
                    "nadal_exceeded": max(w["max_over_nadal"] for w in wheels) >= nadal_time > 0,
                    "derailed": bool(times),
                    "derail_time": min(times) if times else None,
                }
            )
        return out

    def _connections(self) -> list[dict[str, Any]]:
        crit = self.scenario.criteria
        ch = self.channels
        out = []
        for c in self.couplers:
            a, b = c["cars"]
            # Lateral buckling: the yaw of the coupler to either car (a pitching coupler is
            # not a buckled connection; its pitch is reported as pitch_max).
            angle = max(self._peak(f"yaw_{e}:{c['name']}") for e in ("a", "b"))
            offset = float(np.abs(ch[f"base_y:{a}.rear"] - ch[f"base_y:{b}.front"]).max())
            out.append(
                {
                    "name": c["name"],
                    "cars": [a, b],
                    "max_yaw": angle,
                    "max_offset": offset,
                    "buckled": angle > crit.buckled_angle or offset > crit.buckled_offset,
                }
            )
        return out

    def summary(self) -> dict[str, Any]:
        """A JSON-ready dict in SI units (angles in rad, ``*_deg`` in degrees)."""
        ch = self.channels
        front_devices = self.elements_of("front_device")
        front_force = sum((ch[f"force:{d['name']}"] for d in front_devices), np.zeros_like(self.time))
        front = {
            "max_force": float(front_force.max()) if front_devices else 0.0,
            "crush": max((float(ch[f"deflection:{d['name']}"].max()) for d in front_devices), default=0.0),
        }
        wheelsets = self._wheelsets()
        limit = self.scenario.acceptance.wheel_lift_fraction * self.scenario.vehicle.wheel_rail.flange_height
        cars = [self._car(n) for n in self.car_names]
        for c in cars:
            mine = [w for w in wheelsets if w["name"].startswith(c["name"] + "-B")]
            c["max_wheelset_lateral"] = max((w["max_lateral"] for w in mine), default=0.0)
            c["derailed"] = any(w["derailed"] for w in mine)
        connections = self._connections()
        runs: list[list[dict[str, Any]]] = []
        for c in connections:
            if c["buckled"] and runs and runs[-1][-1] is connections[connections.index(c) - 1]:
                runs[-1].append(c)
            elif c["buckled"]:
                runs.append([c])
        saw = [r for r in runs if len(r) >= 2]
        e = self._raw["energy"]
        initial = e["initial_kinetic"]
        energy = {
            "initial": initial,
            "final_kinetic": e["final_kinetic"],
            "balance_kinetic": float(ch["energy:balance_kinetic"][-1]),
            "stored": e["final_stored"] - e["initial_stored"],
            "dissipated": float(ch["energy:dissipated"][-1]),
            "potential_change": e["potential_change"],
            "external_work": e["external_work"],
            "work_by_kind": e["work_by_kind"],
            "balance_error": e["balance_error"],
            "max_balance_error": float(np.abs(ch["energy:balance_error"]).max()),
        }
        return {
            **self._run_info(),
            "couplers": [self._coupler(c) for c in self.couplers],
            "front": front,
            "cars": cars,
            "wheelsets": wheelsets,
            "en15227": self._acceptance(
                cars,
                [
                    (
                        f"{c['name']}.{end}",
                        max(c["underframe_crush"][f"{end}_left"], c["underframe_crush"][f"{end}_right"]),
                    )
                    for c in cars
                    for end in ("front", "rear")
                ],
                {
                    "wheel_lift_limit": limit,
                    "max_wheel_lift": max(max(w["max_lift"]) for w in wheelsets),
                    "within_limit": all(max(w["max_lift"]) <= limit for w in wheelsets),
                },
            ),
            "derailed_wheelsets": [w["name"] for w in wheelsets if w["derailed"]],
            "connections": connections,
            "buckled_connections": [c["name"] for c in connections if c["buckled"]],
            "sawtooth": {
                "detected": bool(saw),
                "connections": [c["name"] for r in saw for c in r],
                "cars": sorted({car for r in saw for c in r for car in c["cars"]}, key=self.car_names.index),
            },
            "energy": energy,
            "events": [ev.as_dict() for ev in self.events],
            "events_dropped": int(self._raw["events_dropped"]),
        }
