"""Design checks from the reference study's rules: a coupler's buckling load must stay
below the load at which the car-body ends it pushes on start to deform plastically, and the
two sides of a car-body end should be equally strong."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .laws import AxialLaw, PiecewiseLinear, StagedCoupler
from .scenario import Car, Scenario

__all__ = ["EndCheck", "CouplerCheck", "MatchingReport", "check_coupler_matching", "plastic_onset"]


def plastic_onset(law: AxialLaw | None, scale: float = 1.0) -> float | None:
    """The force at which an end structure's loading curve first bends off its initial
    slope (the underframe's plastic onset), N; None for a rigid end or a law without one."""
    if law is None:
        return None
    if isinstance(law, PiecewiseLinear):
        pts = np.asarray(law.points, dtype=float)
        pts = pts[pts[:, 0] >= 0]
        if len(pts) < 3:
            return None
        slopes = np.diff(pts[:, 1]) / np.diff(pts[:, 0])
        for i in range(1, len(slopes)):
            if slopes[i] < slopes[0] * (1 - 1e-9):
                return float(pts[i, 1]) * scale
        return None
    plateau = getattr(law, "plateau_force", None)
    if plateau is not None:
        peak = getattr(law, "peak_force", None) or plateau
        return float(min(peak, plateau)) * scale
    return None


def _max_load(law: AxialLaw | None, scale: float) -> float | None:
    if law is None:
        return None
    x = np.linspace(0.0, 2.0, 2001)
    return float(np.max(law.envelope(x))) * scale


@dataclass(frozen=True)
class EndCheck:
    """One car-body end a coupler pushes on."""

    car: str
    end: str
    plastic_onset: float | None
    """Load at which the end starts to deform plastically, N."""
    max_load: float | None
    """Largest load of the end, N."""
    side_difference: float
    """|left − right| / max(left, right) of the two halves' strengths, -."""


@dataclass(frozen=True)
class CouplerCheck:
    name: str
    buckling_load: float | None
    """The coupler's buckling plateau, N (None: a three-stage law that never buckles)."""
    ends: tuple[EndCheck, EndCheck]
    ok: bool
    advice: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class MatchingReport:
    couplers: list[CouplerCheck]

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.couplers)

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return {"ok": self.ok, "couplers": [asdict(c) for c in self.couplers]}

    def __str__(self) -> str:
        lines = [f"coupler matching: {'ok' if self.ok else 'changes needed'}"]
        for c in self.couplers:
            fb = "none (three-stage)" if c.buckling_load is None else f"{c.buckling_load / 1e3:,.0f} kN"
            lines.append(f"  {c.name}: buckling load {fb}")
            for a in c.advice:
                lines.append(f"    - {a}")
        return "\n".join(lines)


def _end(car: Car, end: str) -> EndCheck:
    law = car.front_structure if end == "front" else car.rear_structure
    sides = car.front_sides if end == "front" else car.rear_sides
    # Each half is the end's law scaled by its strength, so both reach the onset deflection
    # together (while the base stays square): the end yields at the mean strength's share.
    mean = 0.5 * (sides.left + sides.right)
    onset = plastic_onset(law)
    return EndCheck(
        car=car.name,
        end=end,
        plastic_onset=None if onset is None else onset * mean,
        max_load=_max_load(law, 0.5 * (sides.left + sides.right)),
        side_difference=abs(sides.left - sides.right) / max(sides.left, sides.right),
    )


def check_coupler_matching(scenario: Scenario, side_tolerance: float = 0.02) -> MatchingReport:
    """Compare each coupler's buckling load with the plastic onset of the two car-body ends
    it pushes on, and each end's left/right strength difference; say what to change."""
    t = scenario.train
    out = []
    for i, itf in enumerate(t.interfaces):
        a, b = t.cars[i], t.cars[i + 1]
        ends = (_end(a, "rear"), _end(b, "front"))
        law = itf.coupler.law
        fb = law.buckling_force if isinstance(law, StagedCoupler) else None
        advice = []
        onsets = [e.plastic_onset for e in ends if e.plastic_onset is not None]
        weakest = min(onsets) if onsets else None
        if isinstance(law, StagedCoupler) and fb is None:
            advice.append(
                "the three-stage law never buckles: its force keeps rising until the car bodies yield; "
                "give it a buckling stage below the ends' plastic onset"
            )
        elif weakest is not None and fb is not None and fb >= weakest:
            advice.append(
                f"buckling load {fb / 1e3:,.0f} kN is not below the car-body plastic onset {weakest / 1e3:,.0f} kN: "
                f"lower it below {weakest / 1e3:,.0f} kN (or strengthen the ends)"
            )
        for e in ends:
            if e.side_difference > side_tolerance:
                advice.append(
                    f"{e.car} {e.end} end: its sides differ by {e.side_difference:.1%}; make them equally strong "
                    "(the weaker side yields first and steers the coupler toward it)"
                )
        out.append(CouplerCheck(name=f"{a.name}-{b.name}", buckling_load=fb, ends=ends, ok=not advice, advice=advice))
    return MatchingReport(out)
