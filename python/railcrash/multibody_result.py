"""Results of a multibody run. Its summary (computed by the core,
``crates/railcrash-core/src/multibody/summary.rs``) has the longitudinal summary's couplers,
front, cars and energy, plus what only a 3D model can show — coupler angles and buckling
onset, lateral buckling of the car bodies, underframe crush per side, wheel lift, derailment
and sawtooth buckling. SI units (angles in rad unless a key ends in ``_deg``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

from .result import Result
from .scenario import Scenario
from .summary_types import MultibodySummary

__all__ = ["MultibodyResult"]


class MultibodyResult(Result):
    """The outcome of :func:`railcrash.run` for a scenario with ``model = "multibody"``.

    Channels (SI): ``force|deflection|stage|pitch_a|yaw_a|pitch_b|yaw_b:<coupler>`` (N, m,
    -, rad; ``a`` is the car ahead); ``x|y|z|roll|pitch|yaw|velocity:<car>`` (the car
    body's displacement in m, attitude in rad, speed in m/s);
    ``base_y|base_yaw|underframe_z:<car>.<front|rear>`` (mounting base lateral position,
    its yaw on the car body, the underframe's vertical deflection there);
    ``crush:<car>.<end>.<left|right>`` (m); ``lift:<wheel>`` (m above the rail top);
    ``lateral:<wheelset>`` (m); ``spin:<wheelset>`` (about the track's y axis, rad/s);
    ``force|deflection:<device>``; ``energy:<term>`` (J).
    """

    def __init__(self, scenario: Scenario | Callable[[], Scenario], raw: dict[str, Any]) -> None:
        self._init_channels(scenario, raw)
        self.car_names: list[str] = [c["name"] for c in raw["cars"]]
        self.wheelsets: list[dict[str, Any]] = list(raw["wheelsets"])
        """The model's wheelsets as built: each one's ``name`` and its left and right
        ``wheels`` (the names of their ``lift:`` channels)."""

    def summary(self) -> MultibodySummary:
        """The multibody summary (``railcrash.summary_types.MultibodySummary``; see
        ``Result.summary``)."""
        return cast(MultibodySummary, super().summary())

    def elements_of(self, kind: str) -> list[dict[str, Any]]:
        return [a for a in self._raw["axials"] if a["kind"] == kind]
