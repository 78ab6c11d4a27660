"""The reference study's results, typed: what ``study.json`` holds.

The report's stages fill ``StudyResults`` (``report.reference_study``); the findings, the
figures and the HTML page read it, and ``study_json`` turns it into the dict written to
``study.json``. SI units throughout (N, m, s, rad), angles in degrees where a name ends in
``_deg``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from typing import Any, TypedDict, cast

from ..errors import ScenarioError
from ..multibody_result import MultibodyResult
from ..result import Result
from ..summary_types import Onset, Sawtooth, UnderframeCrush
from .components import EndTest, EnsembleResult, KnifeEdges, MapPoint, Stability
from .design import MatchingReport

__all__ = [
    "MODELS",
    "CHECKED_MODEL",
    "CouplerNumbers",
    "CarNumbers",
    "ModelNumbers",
    "EndState",
    "CarBodyEnd",
    "TargetRow",
    "Calibrated",
    "StudyResults",
    "study_json",
    "end_gaps",
]

MODELS = {1: "buckling coupler (emergent)", 2: "three-stage", 3: "four-stage, 4994 kN", 4: "four-stage, 4000 kN"}
"""The study's four coupler models (presets ``reference-model-n``), by number, with what each one's coupler is."""

CHECKED_MODEL = 3
"""The model whose train the car-body test and the coupler check read: Model 3, its
couplers at the design buckling load."""


def multibody(result: Result) -> MultibodyResult:
    """``result`` as the multibody run every study model is."""
    if not isinstance(result, MultibodyResult):
        raise ScenarioError(f"{result.scenario.name}: expected a multibody run (model = 'multibody')")
    return result


@dataclass(frozen=True)
class CouplerNumbers:
    """One coupler of a model's run."""

    name: str
    max_force: float
    """Its largest force, N."""
    max_interface_load: float
    """The largest compressive load between its two cars, N: the coupler's and the car
    bodies' end contact's together."""
    onset: Onset | None
    """When and how it began to buckle (s, N, degrees); None: it did not."""
    pitch_max_deg: float
    """Its largest pitch to either car, degrees."""
    yaw_max_deg: float
    """Its largest yaw to either car, degrees."""


@dataclass(frozen=True)
class CarNumbers:
    """One car of a model's run."""

    name: str
    lateral_buckling: float
    """Its two coupler mounting bases' largest lateral offset, m."""
    underframe_crush: UnderframeCrush
    """Each end side's crush and each underframe's vertical deflection, m."""


@dataclass(frozen=True)
class ModelNumbers:
    """What the report keeps of one model's run (``study.json``'s ``models[n]``)."""

    couplers: tuple[CouplerNumbers, ...]
    cars: tuple[CarNumbers, ...]
    bogie_lift: dict[str, float]
    """Largest wheel lift on the rail of any wheel of each bogie (a wheelset's frame), m."""
    wheelset_lateral: dict[str, float]
    """Each wheelset's largest lateral motion, m."""
    derailed: list[str]
    """The derailed wheelsets."""
    sawtooth: Sawtooth
    wheel_lift_limit: float
    """EN 15227's wheel-lift limit, m."""
    energy_balance_error: float
    """The run's energy balance error, a share of the initial energy."""

    @classmethod
    def of(cls, result: Result) -> ModelNumbers:
        """The numbers of one run's summary."""
        sm = multibody(result).summary()
        bogies: dict[str, float] = {}
        for w in sm["wheelsets"]:
            bogies[w["frame"]] = max(bogies.get(w["frame"], -1.0), max(w["max_lift"]))
        return cls(
            couplers=tuple(
                CouplerNumbers(
                    name=c["name"],
                    max_force=c["max_force"],
                    max_interface_load=c["max_interface_load"],
                    onset=c["buckling_onset"],
                    pitch_max_deg=math.degrees(c["pitch_max"]),
                    yaw_max_deg=math.degrees(c["yaw_max"]),
                )
                for c in sm["couplers"]
            ),
            cars=tuple(CarNumbers(c["name"], c["lateral_buckling"], c["underframe_crush"]) for c in sm["cars"]),
            bogie_lift=bogies,
            wheelset_lateral={w["name"]: w["max_lateral"] for w in sm["wheelsets"]},
            derailed=sm["derailed_wheelsets"],
            sawtooth=sm["sawtooth"],
            wheel_lift_limit=sm["en15227"]["wheel_lift_limit"],
            energy_balance_error=sm["energy"]["balance_error"],
        )


class EndState(TypedDict):
    """A car-body end when the test's load first reaches a force (``EndTest.at``): its
    halves' crush (m), its base's turn (rad) and its coupler hinge's swing (m); NaN if the
    load never reaches it."""

    crush_left: float
    crush_right: float
    turn: float
    hinge_swing: float


@dataclass(frozen=True)
class CarBodyEnd:
    """One end of the quasi-static car-body test, as the report keeps it."""

    max_load: float
    """N"""
    deflects_toward: str
    """"left", "right" or "none" at the maximum load."""
    at: dict[float, EndState]
    """The end when the load first reaches each of the report's loads (N, the key)."""

    @classmethod
    def of(cls, test: EndTest, loads: Iterable[float]) -> CarBodyEnd:
        """The test's end read at each of ``loads`` (N)."""
        return cls(test.max_load, test.deflects_toward, {f: cast(EndState, test.at(f)) for f in loads})

    def as_dict(self) -> dict[str, Any]:
        """As ``study.json`` has it: each load a key ``at_<kN>_kN``."""
        return {"max_load": self.max_load, "deflects_toward": self.deflects_toward} | {
            f"at_{f / 1e3:.0f}_kN": dict(s) for f, s in self.at.items()
        }


class _TargetRowBase(TypedDict):
    preset: str
    metric: str
    target: bool | float
    """The published value: yes/no, or a length (m)."""
    obtained: list[Any]
    """What each draw obtained (None: the run failed)."""
    residual: float
    kind: str
    """What the residual is."""
    source: str


class TargetRow(_TargetRowBase, total=False):
    """A calibration target or a prediction over imperfect trains (a row of
    ``calibration.evaluate``): a yes/no target has ``share`` and ``holds``, a length its
    draws' 5 %, median and 95 % (``band``, m) and whether the published value is inside."""

    share: float
    holds: bool
    band: tuple[float, float, float]
    in_band: bool
    median_log: float


@dataclass(frozen=True)
class Calibrated:
    """The calibration's targets with the calibrated unknowns."""

    values: dict[str, float]
    """The calibrated unknowns the presets use (``presets.CALIBRATED``), SI."""
    draws: int
    """Imperfect trains per model the targets are evaluated over."""
    targets: list[TargetRow]


@dataclass(frozen=True)
class StudyResults:
    """Everything the study's stages found, before the findings are written from it."""

    inputs: dict[str, float]
    """The field paths set in every model (``--set``), SI."""
    models: dict[int, ModelNumbers]
    car_body_test: dict[str, CarBodyEnd]
    """Each end ("front", "rear") of the test of ``CHECKED_MODEL``'s intermediate car."""
    matching: MatchingReport
    """The coupler check of ``CHECKED_MODEL``'s train (it runs nothing)."""
    joint_map: list[MapPoint]
    calibration: Calibrated
    prediction: list[TargetRow]
    """Models 1 and 2 with nothing changed, over the calibration's draws."""
    ensemble: list[EnsembleResult]
    """Each model over imperfect trains (empty: none run)."""
    knife_edges: KnifeEdges | None
    stability: dict[int, Stability]
    """Each model linearised at the report's stability time."""
    wall_time: float
    """Time the stages took, s."""


def study_json(results: StudyResults, findings: list[str]) -> dict[str, Any]:
    """The dict written to ``study.json``: ``results`` with the findings written from them."""
    return {
        "inputs": results.inputs,
        "models": {str(n): asdict(m) for n, m in results.models.items()},
        "car_body_test": {e: t.as_dict() for e, t in results.car_body_test.items()},
        "matching": results.matching.as_dict(),
        "joint_map": [p.as_dict() for p in results.joint_map],
        "calibration": {"values": results.calibration.values, "targets": results.calibration.targets},
        "prediction": results.prediction,
        "ensemble": [e.as_dict() for e in results.ensemble],
        "knife_edges": None if results.knife_edges is None else results.knife_edges.as_dict(),
        "stability": {str(n): m.as_dict() for n, m in results.stability.items()},
        "findings": findings,
        "wall_time": results.wall_time,
    }


def end_gaps(points: list[MapPoint]) -> list[float | None]:
    """The joint map's end gaps, m, in order, car bodies that never meet (None) last."""
    return sorted({p.end_gap for p in points}, key=lambda g: math.inf if g is None else g)
