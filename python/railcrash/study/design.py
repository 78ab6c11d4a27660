"""Design checks from the reference study's rules: a coupler's buckling load must stay
below the load at which the car-body ends it pushes on start to deform plastically, and the
two sides of a car-body end should be equally strong.

Why the coupler kinks, in the multibody model's mechanics: a bar of length L under
compression P between two joints has a negative lateral stiffness P/L. Its joints' rotational
springs (k each, against the bar's angle to its base) and the car ends' lateral stiffness to
the ground resist: with the car bodies held, the bar kinks at P_cr = 2k/L + k_s·L (k_s the
two ends' lateral stiffness in series). The car bodies are not held: they slide and yaw on
their suspensions and take the joints' bases with them, so ``kink_load`` solves the two
neighbouring cars' static stability (``critical_load``). Above it the bar kinks until the
car bodies meet or the joint's stop holds it. A weak end's unequal crush turns its base
(``end_swing``): the imperfection that decides which way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ScenarioError
from ..laws import AxialLaw, PiecewiseLinear, StagedCoupler
from ..scenario import Car, Scenario
from ..vehicle import Sides, Vehicle

__all__ = [
    "EndCheck",
    "EndSwing",
    "KinkCheck",
    "CouplerCheck",
    "MatchingReport",
    "bogie_lateral_stiffness",
    "bogie_vertical_stiffness",
    "buckling_load",
    "carried_force",
    "check_coupler_matching",
    "critical_load",
    "end_max_load",
    "end_swing",
    "kink_check",
    "plastic_onset",
]


def plastic_onset(law: AxialLaw | None, scale: float = 1.0) -> float | None:
    """The force at which an end structure's loading curve first bends off its initial
    slope (the underframe's plastic onset), N; None for a rigid end or a law without one."""
    if law is None:
        return None
    if isinstance(law, PiecewiseLinear):
        onset = law.plastic_onset
        return None if onset is None else onset * scale
    plateau = getattr(law, "plateau_force", None)
    if plateau is not None:
        peak = getattr(law, "peak_force", None) or plateau
        return float(min(peak, plateau)) * scale
    return None


def _halves(law: AxialLaw, sides: Sides) -> list[tuple[AxialLaw, float]]:
    """(law, force factor) of the left and the right half: each carries factor × law."""
    return [(h, 0.5 * k) for h, k in (sides.half(law, sides.left), sides.half(law, sides.right))]


def _max_load(law: AxialLaw, factor: float) -> float:
    x = np.linspace(0.0, 2.0, 2001)
    return float(np.max(law.envelope(x))) * factor


def end_max_load(law: AxialLaw, sides: Sides) -> float:
    """Largest load of a car-body end whose halves crush together, N."""
    x = np.linspace(0.0, 2.0, 2001)
    return float(np.max(sum(np.asarray(h.envelope(x)) * k for h, k in _halves(law, sides))))


@dataclass(frozen=True)
class EndSwing:
    """Quasi-static state of a car-body end under a central compressive force."""

    crush_left: float
    """m"""
    crush_right: float
    """m"""
    yaw: float
    """Turn of the mounting base, rad (+: its right half crushes more)."""
    hinge_offset: float
    """Lateral swing of the coupler's hinge, m: ``pivot`` × yaw, toward the side that crushes
    more (+: right)."""


def _inverse_loading(law: AxialLaw, scale: float, force: float, reach: float = 2.0) -> float:
    """The smallest deflection at which the loading curve ``scale``·law first carries
    ``force``, m (inf if it never does)."""
    if force <= 0:
        return 0.0
    x = np.linspace(0.0, reach, 20001)
    f = np.maximum.accumulate(np.asarray(law.envelope(x), dtype=float) * scale)
    if force > f[-1]:
        return math.inf
    i = int(np.searchsorted(f, force))
    if i == 0:
        return 0.0
    return float(np.interp(force, [f[i - 1], f[i]], [x[i - 1], x[i]]))


def end_swing(
    law: AxialLaw, sides: Sides, half_spacing: float, pivot: float, force: float, hinge_moment: float = 0.0
) -> EndSwing:
    """How far a car-body end's mounting base turns under ``force`` (N) on its centre line.

    The end is the multibody model's: a left and a right half at ±``half_spacing`` (m), each
    carrying ½·strength × ``law`` (loading curve), and a lateral hold ``pivot`` (m) inward
    about which the base turns. The halves' forces sum to ``force`` and balance, about the
    centre line, a moment ``hinge_moment`` (N·m) that resists the turn (the coupler joint's,
    where it is known); each half's crush is where its loading curve reaches its force.
    """
    # The moment resists the turn, so the half that would crush more carries less; equal
    # halves do not turn and leave it nothing to resist.
    hold = 0.0 if sides.left == sides.right else min(abs(hinge_moment) / (2.0 * half_spacing), 0.5 * force)
    f_left = 0.5 * force + (hold if sides.right < sides.left else -hold)
    (law_l, k_l), (law_r, k_r) = _halves(law, sides)
    d_left = _inverse_loading(law_l, k_l, f_left)
    d_right = _inverse_loading(law_r, k_r, force - f_left)
    yaw = (d_right - d_left) / (2.0 * half_spacing)
    return EndSwing(d_left, d_right, yaw, pivot * yaw)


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
    """|left − right| / max(left, right) of the two halves' largest loads, -."""


@dataclass(frozen=True)
class KinkCheck:
    """Static stability of one coupler against kinking between its joints in one plane."""

    joint_stiffness: float
    """The yaw joints' spring at small angles, N·m/rad (each end)."""
    length: float
    """Bar length between the joints, m."""
    end_stiffness: float
    """Stiffness of each car end to the ground in the plane (sideways, or up and down) with
    the car body free to slide and turn in it, N/m: its bogies' secondary and primary
    suspensions in series, the wheelsets held by the rails."""
    held_load: float
    """2k/L + k_s·L: the kink load with both car bodies held against turning, N."""
    critical_load: float
    """The kink load with the two car bodies free to slide and turn on their bogies, N."""


@dataclass(frozen=True)
class CouplerCheck:
    name: str
    buckling_load: float | None
    """The coupler's buckling plateau, N (None: a three-stage law that never buckles)."""
    ends: tuple[EndCheck, EndCheck]
    ok: bool
    advice: list[str] = field(default_factory=list)
    check_force: float | None = None
    """Force at which the coupler is checked, N: the buckling load, or for a law that never
    buckles what the weaker end can carry."""
    kink: KinkCheck | None = None
    """The coupler's kink load sideways against ``check_force``."""
    pitch_kink: KinkCheck | None = None
    """… and up and down: above it the bar pitches to its stop."""
    joint_offset: float | None = None
    """Lateral distance the two ends' turns put between the coupler's joints at
    ``check_force``, m (inf: an end gives way first): the imperfection the kink grows from."""

    @property
    def kinks(self) -> bool:
        """Whether the check force exceeds the kink load."""
        return self.kink is not None and self.check_force is not None and self.check_force > self.kink.critical_load


@dataclass(frozen=True)
class MatchingReport:
    couplers: list[CouplerCheck]
    derailment: Any = None
    """The train's ``railcrash.study.EnsembleResult`` (P(derailment) over the documented
    uncertainty), when one is given (``with_derailment``): the check itself runs nothing."""

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.couplers)

    def with_derailment(self, ensemble: Any) -> MatchingReport:
        """The same report with the train's ensemble (``railcrash.study.ensemble_of``) for
        its P(derailment)."""
        from dataclasses import replace

        return replace(self, derailment=ensemble)

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return {
            "ok": self.ok,
            "couplers": [asdict(c) for c in self.couplers],
            "derailment": None if self.derailment is None else self.derailment.as_dict(),
        }

    def __str__(self) -> str:
        lines = [f"coupler matching: {'ok' if self.ok else 'changes needed'}"]
        for c in self.couplers:
            fb = "none (three-stage)" if c.buckling_load is None else f"{c.buckling_load / 1e3:,.0f} kN"
            kink = ""
            if c.kink is not None and c.pitch_kink is not None and c.check_force is not None:
                kink = (
                    f"; kink load sideways {c.kink.critical_load / 1e3:,.0f} kN, up and down "
                    f"{c.pitch_kink.critical_load / 1e3:,.0f} kN, against {c.check_force / 1e3:,.0f} kN"
                )
            if c.kink is not None and c.check_force:
                kink += f" (margin {c.kink.critical_load / c.check_force:.2f})"
            lines.append(f"  {c.name}: buckling load {fb}{kink}")
            # Advice the interface shares with the one above is named once, not repeated.
            for a in c.advice:
                earlier = next((p.name for p in self.couplers[: self.couplers.index(c)] if a in p.advice), None)
                lines.append(f"    - as for {earlier}: {a.split(':')[0]}" if earlier else f"    - {a}")
        if self.derailment is not None:
            e = self.derailment
            lines.append(
                f"  P(derailment) {e.p_derailment:.2f} (95 % {e.ci95[0]:.2f}–{e.ci95[1]:.2f}) over {e.runs} runs "
                f"of the documented uncertainty ({e.failed} failed)"
            )
        return "\n".join(lines)


def _structure(car: Car, end: str) -> tuple[AxialLaw | None, Sides]:
    """The law and side strengths of a car's ``end`` ("front" or "rear")."""
    if end == "front":
        return car.front_structure, car.front_sides
    return car.rear_structure, car.rear_sides


def _end(car: Car, end: str) -> EndCheck:
    law, sides = _structure(car, end)
    if law is None:
        return EndCheck(car=car.name, end=end, plastic_onset=None, max_load=None, side_difference=0.0)
    # Both halves bend off their elastic line at the same deflection (a strength scales a
    # half's force, or only its rise past the onset), so while the base stays square the
    # end yields at the sum of their onsets.
    halves = _halves(law, sides)
    onsets = [o for o in (plastic_onset(h, k) for h, k in halves) if o is not None]
    peaks = [_max_load(h, k) for h, k in halves]
    return EndCheck(
        car=car.name,
        end=end,
        plastic_onset=sum(onsets) if len(onsets) == 2 else None,
        max_load=end_max_load(law, sides),
        side_difference=abs(peaks[0] - peaks[1]) / max(peaks),
    )


def _joint_offset(scenario: Scenario, i: int, force: float) -> float:
    """Distance the two ends' turns put between interface ``i``'s joints at ``force``, m."""
    t, ce = scenario.train, scenario.vehicle.car_end
    y = []
    for car, end in ((t.cars[i], "rear"), (t.cars[i + 1], "front")):
        law, sides = _structure(car, end)
        if law is None:
            y.append(0.0)
            continue
        sw = end_swing(law, sides, ce.half_spacing, ce.lateral_pivot, force)
        y.append(-sw.hinge_offset)  # toward the right: −y, in the track's frame for either end
    return abs(y[0] - y[1])


def bogie_lateral_stiffness(vehicle: Vehicle) -> float:
    """Lateral stiffness of a car body on one bogie to the ground, N/m: two air springs in
    series with four axle boxes, the wheelsets held by the rails."""
    return 1.0 / (1.0 / (2.0 * vehicle.secondary.ky) + 1.0 / (4.0 * vehicle.primary.ky))


def bogie_vertical_stiffness(vehicle: Vehicle) -> float:
    """Vertical stiffness of a car body on one bogie to the ground, N/m: two air springs in
    series with four axle boxes (the wheel–rail contact far stiffer)."""
    return 1.0 / (1.0 / (2.0 * vehicle.secondary.kz) + 1.0 / (4.0 * vehicle.primary.kz))


def critical_load(
    k: float, length: float, k_bogie: float, bogie_half_spacing: float, end_distance: float, body_yaw: bool = True
) -> float:
    """Compression at which a coupler of ``length`` (m) with yaw joints of stiffness ``k``
    (N·m/rad) kinks between two car bodies, N.

    Each body stands on two bogies of lateral stiffness ``k_bogie`` (N/m) at ±``bogie_half_spacing``
    (m) and carries the joint's base rigidly ``end_distance`` (m) from its centre. With
    bodies free to slide (y) and yaw (ψ), the bar turns by φ = (e₁ − e₂)/L between the bases'
    lateral positions e, each joint by φ − ψ, and the compression does P·L·φ²/2 of work: the
    load at which the stiffness matrix K − P·L·g·gᵀ (φ = g·q) first loses its positivity,
    P_cr = 1 / (L·gᵀK⁻¹g). ``body_yaw=False`` holds the bodies in yaw: 2k/L + k_s·L.
    """
    s, a, L = bogie_half_spacing, end_distance, length
    # q = (y1, ψ1, y2, ψ2): car 1's rear end at −a, car 2's front end at +a from its centre.
    e1 = np.array([1.0, -a, 0.0, 0.0])
    e2 = np.array([0.0, 0.0, 1.0, a])
    g = (e1 - e2) / L
    yaw1 = np.array([0.0, 1.0, 0.0, 0.0])
    yaw2 = np.array([0.0, 0.0, 0.0, 1.0])
    bogies = 2.0 * k_bogie * np.diag([1.0, s * s, 1.0, s * s])
    joints = k * (np.outer(g - yaw1, g - yaw1) + np.outer(g - yaw2, g - yaw2))
    K = bogies + joints
    if not body_yaw:
        keep = [0, 2]
        K, g = K[np.ix_(keep, keep)], g[keep]
    return float(1.0 / (L * g @ np.linalg.solve(K, g)))


def _kink_geometry(scenario: Scenario, i: int, plane: str) -> tuple[float, float, float, float, float]:
    """Interface ``i``'s joint spring in ``plane`` (N·m/rad), coupler length (m), one bogie's
    stiffness in that plane (N/m), the bogies' half-spacing and the joint's distance from
    the car's centre (m)."""
    veh = scenario.vehicle
    c = scenario.train.interfaces[i].coupler
    if plane == "yaw":
        k, kb = (c.yaw_hinge or veh.yaw_hinge).initial_stiffness, bogie_lateral_stiffness(veh)
    elif plane == "pitch":
        k, kb = (c.pitch_hinge or veh.pitch_hinge).initial_stiffness, bogie_vertical_stiffness(veh)
    else:
        raise ScenarioError(f"plane = {plane!r}: expected 'yaw' or 'pitch'")
    return k, c.length, kb, 0.5 * veh.bogie_spacing, 0.5 * (veh.car_length - c.length)


def _joint_stiffness_for(scenario: Scenario, i: int, load: float, plane: str = "yaw") -> float:
    """The joint spring at which interface ``i``'s kink load in ``plane`` reaches ``load``,
    N·m/rad."""
    _, L, kb, s, a = _kink_geometry(scenario, i, plane)
    lo, hi = 0.0, load * L  # 2k/L alone reaches the load at k = load·L/2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if critical_load(mid, L, kb, s, a) < load else (lo, mid)
    return hi


def kink_check(scenario: Scenario, i: int, plane: str = "yaw") -> KinkCheck:
    """The kink load of interface ``i``'s coupler from the vehicle data, sideways
    (``plane="yaw"``: the yaw joints against the bogies' lateral suspension) or up and down
    (``"pitch"``: the pitch joints against their vertical suspension, the bodies heaving
    and pitching where they slide and yaw sideways)."""
    k, L, kb, s, a = _kink_geometry(scenario, i, plane)
    end = 2.0 * kb / (1.0 + (a / s) ** 2)  # a force at the end slides and turns the body
    return KinkCheck(
        joint_stiffness=k,
        length=L,
        end_stiffness=end,
        held_load=2.0 * k / L + 0.5 * 2.0 * kb * L,
        critical_load=critical_load(k, L, kb, s, a),
    )


def buckling_load(scenario: Scenario, i: int) -> float | None:
    """Interface ``i``'s coupler's buckling load, N: its law's buckling stage, or a
    drawbar's straight load, the lower of the two (None: it never buckles)."""
    c = scenario.train.interfaces[i].coupler
    fb = c.law.buckling_force if isinstance(c.law, StagedCoupler) else None
    if c.buckling is not None:
        # A drawbar whose buckling load falls as it turns: its straight load bounds it.
        straight = float(c.buckling.load([0.0])[0])
        fb = straight if fb is None else min(fb, straight)
    return fb


def carried_force(scenario: Scenario, i: int) -> float | None:
    """The compression interface ``i``'s coupler must carry straight, N: its buckling load,
    or for one that never buckles what the weaker of its two car-body ends carries (None:
    neither is known)."""
    fb = buckling_load(scenario, i)
    if fb is not None:
        return fb
    t = scenario.train
    caps = [e.max_load for e in (_end(t.cars[i], "rear"), _end(t.cars[i + 1], "front")) if e.max_load is not None]
    return min(caps) if caps else None


def check_coupler_matching(scenario: Scenario, side_tolerance: float = 0.02) -> MatchingReport:
    """Compare each coupler's buckling load with the plastic onset of the two car-body ends
    it pushes on, each end's left/right strength difference, and its kink load (joints and
    suspensions: the margin it buys) with the force it must carry; say what to change.
    It runs nothing: ``.with_derailment(ensemble_of({0: scenario}, n)[0])`` adds the
    train's P(derailment) over the documented uncertainty."""
    t = scenario.train
    out = []
    for i in range(len(t.interfaces)):
        a, b = t.cars[i], t.cars[i + 1]
        ends = (_end(a, "rear"), _end(b, "front"))
        fb = buckling_load(scenario, i)
        advice = []
        onsets = [e.plastic_onset for e in ends if e.plastic_onset is not None]
        weakest = min(onsets) if onsets else None
        if fb is None:
            advice.append(
                "the three-stage law never buckles: its force keeps rising until the car bodies yield; "
                "give it a buckling stage below the ends' plastic onset"
            )
        elif weakest is not None and fb is not None and fb >= weakest:
            advice.append(
                f"buckling load {fb / 1e3:,.0f} kN is not below the car-body plastic onset {weakest / 1e3:,.0f} kN: "
                f"lower it below {weakest / 1e3:,.0f} kN (or strengthen the ends)"
            )
        check = carried_force(scenario, i)
        offset = kink = pitch_kink = None
        if check is not None and scenario.vehicle is not None:
            offset = _joint_offset(scenario, i, check)
            kink = kink_check(scenario, i)
            pitch_kink = kink_check(scenario, i, "pitch")
            if math.isinf(offset):
                advice.append(
                    f"the weaker half of an end gives way before the ends carry {check / 1e3:,.0f} kN: "
                    "its mounting base turns without limit and the coupler kinks"
                )
            elif check > kink.critical_load:
                need = _joint_stiffness_for(scenario, i, check)
                advice.append(
                    f"at {check / 1e3:,.0f} kN the coupler kinks: its joints ({kink.joint_stiffness / 1e6:.3g} MN·m/rad) "
                    f"and the car ends' suspensions hold it straight only up to {kink.critical_load / 1e3:,.0f} kN; "
                    "unless the car bodies meet first, expect the cars to buckle sideways (joints stiffer than about "
                    f"{need / 1e6:.1f} MN·m/rad, or a buckling load below {kink.critical_load / 1e3:,.0f} kN, hold it)"
                )
        if pitch_kink is not None and check is not None and check > pitch_kink.critical_load:
            need = _joint_stiffness_for(scenario, i, check, "pitch")
            advice.append(
                f"at {check / 1e3:,.0f} kN the coupler also kinks up and down: its pitch joints "
                f"({pitch_kink.joint_stiffness / 1e6:.3g} MN·m/rad) and the bogies' vertical suspensions hold it straight "
                f"only up to {pitch_kink.critical_load / 1e3:,.0f} kN, so it pitches until its stop holds it (pitch "
                f"joints stiffer than about {need / 1e6:.1f} MN·m/rad hold it level)"
            )
        for e in ends:
            if e.side_difference > side_tolerance:
                advice.append(
                    f"{e.car} {e.end} end: its sides differ by {e.side_difference:.1%}; make them equally strong "
                    "(the weaker side yields first and steers the coupler toward it)"
                )
        out.append(
            CouplerCheck(
                name=f"{a.name}-{b.name}",
                buckling_load=fb,
                ends=ends,
                ok=not advice,
                advice=advice,
                check_force=check,
                kink=kink,
                pitch_kink=pitch_kink,
                joint_offset=offset,
            )
        )
    return MatchingReport(out)
