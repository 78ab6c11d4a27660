"""Component tests of the reference study, run in the multibody model.

``car_body_test``: the study's quasi-static car-body test (its Fig. 12 analogue). An
intermediate car stands on its rails against a rigid wall through a stiff platen at one
mounting base, and a force on its body rises slowly past what that end can carry: the end's
force–displacement curve, its maximum load and the way it deflects laterally come out of
the car's own end structure (both halves, their strengths and the underframe's lateral
pivot). The rear end is tested by turning the car round, its left and right swapped.

``joint_map``: the reference train's lateral outcome as the unknowns that decide it vary:
the coupler joints' yaw spring, the free gap at which neighbouring car bodies meet (or that
they never do) and the sign of a seeded imperfection (see ``railcrash.study.design``: a bar under
compression kinks between its joints once the load passes what their springs and the car
ends' suspensions hold; the car bodies' contact then holds neighbouring ends together).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np

from ..errors import RailcrashError, ScenarioError
from ..laws import PiecewiseLinear
from ..run import run
from ..scenario import Device, RigidWall, Scenario, Train
from ..sweep import with_variant
from ..vehicle import Push
from .design import carried_force, check_coupler_matching, end_max_load, kink_check

__all__ = [
    "EndTest",
    "EnsembleResult",
    "MapPoint",
    "Uncertainty",
    "InterfaceMargin",
    "imperfect_trains",
    "imperfection_draws",
    "Draw",
    "end_gap_variant",
    "joint_stiffness_variant",
    "EdgePoint",
    "KnifeEdges",
    "knife_edges",
    "Stability",
    "car_body_test",
    "ensemble",
    "ensemble_of",
    "fit_lateral_pivot",
    "stability",
    "joint_map",
    "with_end_gap",
    "with_joint_stiffness",
]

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
        return {
            "crush_left": float(self.crush_left[i]),
            "crush_right": float(self.crush_right[i]),
            "turn": float(self.turn[i]),
            "hinge_swing": float(self.hinge_swing[i]),
        }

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


def _one_end(
    scenario: Scenario,
    car_index: int,
    end: str,
    ramp_time: float,
    platen_friction: float | None = None,
    up_to: float | None = None,
) -> EndTest:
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
        raise ScenarioError(f"train.cars[{car_index}].{end}_structure = None: expected an end structure to test")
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
    return EndTest(
        end,
        0.5 * (left + right),
        force.copy(),
        lateral.copy(),
        left.copy(),
        right.copy(),
        turn,
        ce.lateral_pivot * turn,
        float(force[k]),
        side,
    )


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
        raise ScenarioError(f"swing = {swing}: expected a positive lateral swing of the hinge, m")
    ce = scenario.vehicle.car_end
    pivot = ce.lateral_pivot
    for _ in range(20):
        variant = scenario.replace(vehicle=scenario.vehicle.replace(car_end=ce.replace(lateral_pivot=pivot)))
        turn = abs(_one_end(variant, car_index, "rear", 2.0, platen_friction=0.0, up_to=force).at(force)["turn"])
        if math.isnan(turn):
            raise ScenarioError(f"force = {force:.6g} N: expected a load the rear end reaches (it carries less)")
        if turn < 1e-6:
            raise ScenarioError(
                f"train.cars[{car_index}].rear_sides: the rear end does not turn at {force:.6g} N "
                "(equal halves), so no pivot gives it a lateral swing"
            )
        new = swing / turn
        if new > max_pivot:
            raise ScenarioError(
                f"swing = {swing}: expected a swing the end reaches with a pivot up to {max_pivot} m "
                f"(it turns {turn:.3g} rad at {force:.6g} N)"
            )
        if abs(new - pivot) <= tol * new:
            return new
        pivot = new
    raise RailcrashError(f"swing = {swing}: the pivot did not settle (last {pivot:.4g} m)")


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
    """The smallest kink load of the train's couplers (``railcrash.study.design.kink_check``), N."""
    check_force: float
    """The force the coupler check holds it against (the buckling load, or what the weaker
    end carries), N."""
    error: str | None = None
    """Why the run failed, if it did (its metrics are then NaN; the others are kept)."""
    outcome: str | None = None
    """The outcome that ended the run early, if one did (crushed through, bodies
    overlapping): a result, its metrics up to then."""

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


def joint_stiffness_variant(s: Scenario, k: float) -> dict[str, Any]:
    """The variant of ``s`` (``railcrash.sweep.Variant``) with the couplers' yaw joints (the
    vehicle's and any coupler's own) on a linear spring of ``k`` N·m/rad, everything else
    about them kept."""
    spring = [(0.0, 0.0), (1.0, float(k))]
    out: dict[str, Any] = {"vehicle.yaw_hinge.spring": spring}
    for i, itf in enumerate(s.train.interfaces):
        if itf.coupler.yaw_hinge is not None:
            out[f"train.interfaces[{i}].coupler.yaw_hinge.spring"] = spring
    return out


def end_gap_variant(s: Scenario, gap: float | None) -> dict[str, Any]:
    """The variant of ``s`` with every interface's car bodies meeting at ``gap`` (m), or
    never (None)."""
    return {
        f"train.interfaces[{i}].end_contact" if gap is None else f"train.interfaces[{i}].end_gap": gap
        for i in range(len(s.train.interfaces))
    }


def with_joint_stiffness(s: Scenario, k: float) -> Scenario:
    """``s`` with its couplers' yaw joints on a linear spring of ``k`` N·m/rad
    (``joint_stiffness_variant``)."""
    return with_variant(s, joint_stiffness_variant(s, k))


def with_end_gap(s: Scenario, gap: float | None) -> Scenario:
    """``s`` with its car bodies meeting at ``gap`` (m), or never (``end_gap_variant``)."""
    return with_variant(s, end_gap_variant(s, gap))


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
    from .. import presets
    from ..sweep import run_variants, with_values
    from ..vehicle import Imperfection

    bases = {n: with_values(presets.get(f"reference-model-{n}"), values or {}) for n in models}
    # The kink check needs the scenario itself, once per joint and gap (not per seed).
    checked: dict[tuple[int, float, float | None], tuple[Any, float]] = {}
    tasks = list(product(models, joint_stiffnesses, end_gaps, seeds))
    variants = []
    for n, k, gap, seed in tasks:
        base = bases[n]
        joints = joint_stiffness_variant(base, k) | end_gap_variant(base, gap)
        if (n, k, gap) not in checked:
            # The interface that kinks at the lowest load, and what it must carry.
            variant = with_variant(base, joints)
            kinks = [
                (kink_check(variant, i), force)
                for i in range(len(variant.train.interfaces))
                if (force := carried_force(variant, i)) is not None
            ]
            kink, force = min(kinks, key=lambda kf: kf[0].critical_load)
            checked[(n, k, gap)] = (kink, float(force))
        imperfection = Imperfection(car=base.train.cars[1].name, lateral=seed)
        variants.append((base, joints | {"imperfections": [imperfection]}))

    points = []
    for (n, k, gap, seed), ran in zip(tasks, run_variants(variants), strict=True):
        kink, check_force = checked[(n, k, gap)]
        common = {
            "model": n,
            "joint_stiffness": k,
            "end_gap": gap,
            "seed": seed,
            "kink_load": kink.critical_load,
            "check_force": check_force,
        }
        sm: Any = ran.summary
        if sm is None:  # one failed run never loses the others
            nan = math.nan
            points.append(
                MapPoint(
                    **common,
                    lateral_buckling=nan,
                    sawtooth=False,
                    derailed=0,
                    derailed_wheelsets=[],
                    max_y_over_q=nan,
                    max_wheel_lift=nan,
                    error=ran.error,
                )
            )
            continue
        points.append(
            MapPoint(
                **common,
                lateral_buckling=max(c["lateral_buckling"] for c in sm["cars"]),
                sawtooth=bool(sm["sawtooth"]["detected"]),
                derailed=len(sm["derailed_wheelsets"]),
                derailed_wheelsets=list(sm["derailed_wheelsets"]),
                max_y_over_q=max(w["max_y_over_q"] for w in sm["wheelsets"]),
                max_wheel_lift=max(max(w["max_lift"]) for w in sm["wheelsets"]),
                outcome=None if sm["stop"] is None else sm["stop"]["message"],
            )
        )
    return points


@dataclass(frozen=True)
class Uncertainty:
    """The imperfections every real train has, each from a tolerance (docs/imperfections.md;
    SI), that an ensemble samples.

    Each car stands on straight track with each wheelset anywhere within its flangeway
    play: the play between the wheelset's flanges and the rails' gauge faces (gauge minus
    back-to-back minus two flange thicknesses, 10 mm in all for new S1002 wheels on
    1435 mm track, more for worn flanges or a gauge at its tolerance) lets a wheelset sit
    anywhere across it, and on straight track it does. The car's two outer wheelsets are
    drawn uniformly over ± ``wheelset_play`` each, independently, so the car is offset by
    their mean and yawed by their difference over their spacing (the inner wheelsets lie
    between). The car-body test gives the weak rear half's strength to about 2 %.

    Not sampled, for want of a tolerance to cite: the car body's set on its secondary
    suspension, the couplers' mounting, and the track's own alignment (railcrash's rails
    are straight; real straight track wanders by a few millimetres over 3–25 m, which would
    add to the play)."""

    wheelset_play: float | None = None
    """Half the lateral play of each wheelset, m (None: the scenario's
    ``vehicle.wheel_rail.flange_clearance``)."""
    weak_side: float = 0.02
    """Standard deviation of the weak rear half's strength factor, relative (the car-body
    test fixes it to about 2 %: its two ends' loads are given to four digits, their
    structure's scatter is not)."""
    joint_stiffness: tuple[float, float] | None = None
    """Range of the yaw-joint spring, N·m/rad, sampled uniformly (None: the scenario's, as
    calibrated)."""
    end_gap: tuple[float, float] | None = None
    """Range of the end gap, m, sampled uniformly (None: the scenario's, as calibrated)."""


@dataclass(frozen=True)
class Draw:
    """One imperfect train of an ensemble (``imperfection_draws``)."""

    variant: dict[str, Any]
    """What makes the scenario this train (a ``railcrash.sweep.Variant``): every car's
    imperfection, the weak rear half's strength, and the joint spring and end gap when
    their ranges are sampled."""
    inputs: dict[str, float]
    """The drawn inputs by ``INPUTS``'s names (SI; ``weak_side`` the weak half's strength
    over the strong one's, 1 where no half is weaker)."""


def imperfection_draws(
    scenario: Scenario, n: int, seed: int = 0, uncertainty: Uncertainty = Uncertainty()
) -> list[Draw]:
    """``n`` draws of ``scenario`` with every car imperfect as ``uncertainty`` says (see
    ``Uncertainty``), each as the variant that makes it; the same ``seed`` draws the same
    imperfections for any scenario with as many cars, so that two models' ensembles are
    paired draw by draw."""
    from ..vehicle import Imperfection

    rng = np.random.default_rng(seed)
    v = scenario.vehicle
    play = v.wheel_rail.flange_clearance if uncertainty.wheelset_play is None else uncertainty.wheelset_play
    cars = scenario.train.cars
    second = cars[1].name if len(cars) > 1 else cars[0].name
    weak = [j for j, c in enumerate(cars) if c.rear_sides.right < c.rear_sides.left]
    out = []
    for _ in range(n):
        # Drawn in a fixed order whatever is sampled, so that a draw's imperfections do
        # not depend on which ranges are given.
        outer = rng.uniform(-play, play, (len(cars), 2))
        strength = float(rng.normal(1.0, uncertainty.weak_side))
        k = float(rng.uniform(*(uncertainty.joint_stiffness or (0.0, 1.0))))
        gap = float(rng.uniform(*(uncertainty.end_gap or (0.0, 1.0))))
        variant: dict[str, Any] = {}
        if uncertainty.joint_stiffness is not None:
            variant |= joint_stiffness_variant(scenario, k)
        if uncertainty.end_gap is not None:
            variant |= end_gap_variant(scenario, gap)
        imps = []
        for car, (front, rear) in zip(cars, outer, strict=True):
            own = car.vehicle or {}  # the car's own vehicle data, merged over the scenario's
            # Between its outer wheelsets: a two-axle car's are bogie_spacing apart.
            bogies = int(own.get("bogies", v.bogies))
            wheelbase = float(own.get("wheelbase", v.wheelbase)) if bogies else 0.0
            span = float(own.get("bogie_spacing", v.bogie_spacing)) + wheelbase
            imps.append(
                Imperfection(car=car.name, lateral=float(0.5 * (front + rear)), yaw=float((front - rear) / span))
            )
        variant["imperfections"] = imps
        for j in weak:
            variant[f"train.cars[{j}].rear_sides.right"] = cars[j].rear_sides.right * strength
        m2 = next(i for i in imps if i.car == second)
        itfs = scenario.train.interfaces
        out.append(
            Draw(
                variant=variant,
                inputs={
                    "m2_offset": m2.lateral,
                    "m2_yaw": m2.yaw,
                    "weak_side": cars[weak[0]].rear_sides.right * strength / cars[weak[0]].rear_sides.left
                    if weak
                    else 1.0,
                    "joint_stiffness": k if uncertainty.joint_stiffness is not None else _joint_spring(scenario),
                    "end_gap": (gap if uncertainty.end_gap is not None else itfs[0].end_gap) if itfs else math.nan,
                },
            )
        )
    return out


def imperfect_trains(
    scenario: Scenario, n: int, seed: int = 0, uncertainty: Uncertainty = Uncertainty()
) -> list[Scenario]:
    """The scenarios of ``imperfection_draws(scenario, n, seed, uncertainty)``."""
    return [with_variant(scenario, d.variant) for d in imperfection_draws(scenario, n, seed, uncertainty)]


INPUTS = ("m2_offset", "m2_yaw", "weak_side", "joint_stiffness", "end_gap")
"""The sampled inputs an ensemble reports the influence of (M2's own offset and yaw stand
for the cars' imperfections; the joint spring and end gap when their ranges are sampled)."""


@dataclass(frozen=True)
class EnsembleResult:
    """One model's ensemble."""

    model: int
    runs: int
    failed: int
    """Runs refused or diverged: counted, not dropped silently (they are not in the
    probability)."""
    derailed: int
    p_derailment: float
    """Share of the completed runs in which a wheelset derails."""
    ci95: tuple[float, float]
    """Wilson 95 % interval of that share."""
    m2_buckling_median: float
    """M2's lateral buckling, m: median, and 5 % and 95 % quantiles."""
    m2_buckling_band: tuple[float, float]
    p_sawtooth: float
    influence: dict[str, float]
    """Spearman rank correlation of each input with M2's lateral buckling."""
    errors: list[str]

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


def _wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (0.0 if k == 0 else max(0.0, c - h), 1.0 if k == n else min(1.0, c + h))


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    if ra.std() == 0 or rb.std() == 0:
        return 0.0
    return float(np.corrcoef(ra, rb)[0, 1])


def ensemble(
    models: tuple[int, ...] = (1, 2, 3, 4),
    n: int = 100,
    seed: int = 0,
    uncertainty: Uncertainty = Uncertainty(),
    values: dict[str, float] | None = None,
) -> list[EnsembleResult]:
    """Each model (presets ``reference-model-m``, ``values`` set as in
    ``railcrash.sweep.with_values``) over ``n`` draws of imperfect trains
    (``uncertainty``: every car's wheelsets within their flangeway play, the weak side's
    strength; optionally the joint spring and end gap over ranges). The outcome is a race
    between a growing mode and the moment the bodies meet, so one run is no answer: this
    gives P(derailment) with its interval, M2's buckling band and which input matters most.
    The same ``seed`` draws the same imperfections for every model."""
    from .. import presets
    from ..sweep import with_values

    scenarios = {m: with_values(presets.get(f"reference-model-{m}"), values or {}) for m in models}
    return ensemble_of(scenarios, n=n, seed=seed, uncertainty=uncertainty)


def ensemble_of(
    scenarios: dict[int, Scenario], n: int = 100, seed: int = 0, uncertainty: Uncertainty = Uncertainty()
) -> list[EnsembleResult]:
    """``ensemble`` for any multibody scenarios (keyed by a number that labels them), all
    over the same ``n`` draws of imperfect trains (``imperfect_trains``); the second car's
    lateral buckling is the one reported."""
    from ..sweep import run_variants

    draws = {m: imperfection_draws(s, n, seed, uncertainty) for m, s in scenarios.items()}
    second = next(iter(scenarios.values())).train.cars[1].name
    tasks = [(m, i) for m in scenarios for i in range(n)]
    ran = run_variants([(scenarios[m], draws[m][i].variant) for m, i in tasks])
    out: dict[tuple[int, int], dict[str, Any]] = {}
    for (m, i), r in zip(tasks, ran, strict=True):
        sm: Any = r.summary
        if sm is None:  # a refused or diverged run is counted, not lost
            out[(m, i)] = {"error": r.error}
            continue
        out[(m, i)] = {
            "derailed": bool(sm["derailed_wheelsets"]),
            "m2": next(c for c in sm["cars"] if c["name"] == second)["lateral_buckling"],
            "sawtooth": bool(sm["sawtooth"]["detected"]),
            "inputs": draws[m][i].inputs,
        }
    results = []
    for m in scenarios:
        rows = [out[(m, i)] for i in range(n)]
        ok = [r for r in rows if "error" not in r]
        k = sum(r["derailed"] for r in ok)
        m2 = np.array([r["m2"] for r in ok]) if ok else np.zeros(0)
        influence = {}
        for name in INPUTS:
            values = np.array([r["inputs"][name] for r in ok], dtype=float)
            if len(ok) > 1 and np.ptp(values) > 0:
                influence[name] = _spearman(values, m2)
        results.append(
            EnsembleResult(
                model=m,
                runs=n,
                failed=n - len(ok),
                derailed=k,
                p_derailment=k / len(ok) if ok else math.nan,
                ci95=_wilson(k, len(ok)),
                m2_buckling_median=float(np.median(m2)) if ok else math.nan,
                m2_buckling_band=(float(np.quantile(m2, 0.05)), float(np.quantile(m2, 0.95)))
                if ok
                else (math.nan, math.nan),
                p_sawtooth=sum(r["sawtooth"] for r in ok) / len(ok) if ok else math.nan,
                influence=influence,
                errors=[r["error"] for r in rows if "error" in r],
            )
        )
    return results


def _joint_spring(s: Scenario) -> float:
    """The yaw joints' linear spring, N·m/rad (the moment at 1 rad of the vehicle's joint)."""
    last = s.vehicle.yaw_hinge.spring[-1]
    return float(last[1] / last[0]) if last[0] else math.nan


@dataclass(frozen=True)
class InterfaceMargin:
    """One coupler's stability at a moment of a run."""

    name: str
    force: float
    """Its compression then, N."""
    kink_load: float
    """What its joints and the two cars' suspensions hold straight (``design.kink_check``), N."""
    margin: float
    """kink_load / force (below 1: it kinks)."""
    growth_rate: float
    """Growth rate of the fastest growing sideways mode of the car bodies in which this
    coupler's bases move apart sideways the most, 1/s (0: none grows here)."""
    time_to_stop: float
    """Time that mode needs to grow from a 1 mm seed to the bogies' lateral stop gap, s."""


@dataclass(frozen=True)
class Stability:
    """The train linearised about its state at ``time``."""

    time: float
    sawtooth_rate: float
    """Growth rate of the fastest growing mode whose kinetic energy is mostly the car
    bodies' sideways motion, 1/s (the sawtooth; 0: none grows)."""
    vertical_rate: float
    """… of the fastest growing mode whose bases part mostly up and down, 1/s."""
    interfaces: list[InterfaceMargin]

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self)


def stability(scenario: Scenario, time: float) -> Stability:
    """Run ``scenario`` to ``time`` and linearise the train about its state there, from the
    model's own force elements (``railcrash._core.linearize_multibody``: central
    differences of every force, the symmetric tangent's modes, each with its modal
    damping). Yielding elements enter with the mean of their loading and unloading
    tangents, so a growth rate is if anything low."""
    from .. import _core

    d = _core.linearize_multibody(scenario.replace(end_time=time).model_dump(), 10_000)
    rates = np.asarray(d["growth_rates"], dtype=float)
    share = np.asarray(d["body_lateral_share"], dtype=float)
    lat = np.abs(np.asarray(d["lateral"], dtype=float)).reshape(len(rates), -1)
    ver = np.abs(np.asarray(d["vertical"], dtype=float)).reshape(len(rates), -1)
    sideways = share > 0.5
    upright = (ver.max(axis=1, initial=0.0) > lat.max(axis=1, initial=0.0)) if len(rates) else np.zeros(0, bool)
    gap = scenario.vehicle.secondary.lateral_stop.gap
    out = []
    for i, name in enumerate(d["couplers"]):
        here = sideways & (lat[:, i] >= lat.max(axis=1, initial=0.0) - 1e-12) if len(rates) else np.zeros(0, bool)
        lam = float(rates[here].max()) if here.any() else 0.0
        k = kink_check(scenario, i)
        f = float(d["forces"][i])
        out.append(
            InterfaceMargin(
                name=name,
                force=f,
                kink_load=k.critical_load,
                margin=k.critical_load / f if f > 0 else math.inf,
                growth_rate=lam,
                time_to_stop=math.log(gap / 1e-3) / lam if lam > 0 else math.inf,
            )
        )
    return Stability(
        time=float(d["time"]),
        sawtooth_rate=float(rates[sideways].max()) if sideways.any() else 0.0,
        vertical_rate=float(rates[upright].max()) if upright.any() else 0.0,
        interfaces=out,
    )


@dataclass(frozen=True)
class EdgePoint:
    """One point of a knife edge: a model's P(derailment) over imperfect trains at one
    value of the input scanned."""

    model: int
    value: float
    """The scanned input's value (SI)."""
    runs: int
    failed: int
    p_derailment: float
    ci95: tuple[float, float]
    """Wilson 95 % interval."""


@dataclass(frozen=True)
class KnifeEdges:
    """Where the study's verdicts sit on edges: P(derailment) against the end gap (the
    bodies meeting before or after the buckling mode has grown), and against Model 4's
    fourth-stage force around the car body's plastic onset (the study's design rule keeps
    the buckling load below the onset; Model 4 sits at it)."""

    draws: int
    end_gap: list[EdgePoint]
    """Models 3 and 4 at each end gap, m."""
    gap_window: tuple[float, float] | None
    """The scanned end gaps over which Model 3 derails in at least 0.9 of the draws and
    Model 4 in at most 0.1 (None: none), m."""
    fourth_stage: list[EdgePoint]
    """Model 4 at each fourth-stage (buckling) force, N."""
    plastic_onset: float
    """The weakest car-body end's plastic onset, N."""
    safe_force: float | None
    """The largest scanned fourth-stage force at and below which Model 4 derails in at most
    0.1 of the draws at every scanned force, N (None: not even the lowest)."""

    @property
    def margin(self) -> float | None:
        """How far below the plastic onset the fourth stage must sit, as a share of it."""
        return None if self.safe_force is None else 1.0 - self.safe_force / self.plastic_onset

    def as_dict(self) -> dict[str, Any]:
        from dataclasses import asdict

        return asdict(self) | {"margin": self.margin}


END_GAP_SCAN = (0.70, 0.72, 0.73, 0.74, 0.75, 0.76, 0.77, 0.78, 0.80)
"""End gaps of the knife-edge scan, m: around the calibrated 0.747 m."""
FOURTH_STAGE_SCAN = (3.4e6, 3.6e6, 3.8e6, 3.9e6, 4.0e6, 4.1e6, 4.2e6)
"""Fourth-stage forces of the scan, N: around the car body's 4 MN plastic onset."""


def knife_edges(
    draws: int = 24,
    values: dict[str, float] | None = None,
    end_gaps: tuple[float, ...] = END_GAP_SCAN,
    forces: tuple[float, ...] = FOURTH_STAGE_SCAN,
    seed: int = 0,
    uncertainty: Uncertainty = Uncertainty(),
) -> KnifeEdges:
    """P(derailment) of Models 3 and 4 against the end gap and of Model 4 against its
    fourth-stage force, each over the same ``draws`` imperfect trains (presets
    ``reference-model-n`` with ``values`` set as in ``railcrash.sweep.with_values``)."""
    from .. import presets
    from ..sweep import with_values

    base = {m: with_values(presets.get(f"reference-model-{m}"), values or {}) for m in (3, 4)}
    cases: dict[tuple[str, int, float], Scenario] = {}
    for gap in end_gaps:
        for m in (3, 4):
            cases[("gap", m, gap)] = with_end_gap(base[m], gap)
    for f in forces:
        cases[("force", 4, f)] = with_values(base[4], {"interfaces.coupler.law.buckling_force": f})
    results = ensemble_of(dict(enumerate(cases.values())), n=draws, seed=seed, uncertainty=uncertainty)
    points = {
        key: EdgePoint(m, value, e.runs, e.failed, e.p_derailment, e.ci95)
        for (key, (_, m, value)), e in zip(enumerate(cases), results)
    }
    at = dict(zip(cases, points.values()))
    gap_points = [at[("gap", m, g)] for g in end_gaps for m in (3, 4)]
    window = [g for g in end_gaps if at[("gap", 3, g)].p_derailment >= 0.9 and at[("gap", 4, g)].p_derailment <= 0.1]
    force_points = [at[("force", 4, f)] for f in forces]
    safe = None
    for p in sorted(force_points, key=lambda p: p.value):
        if not p.p_derailment <= 0.1:
            break
        safe = p.value
    onsets = [
        e.plastic_onset for c in check_coupler_matching(base[4]).couplers for e in c.ends if e.plastic_onset is not None
    ]
    return KnifeEdges(
        draws=draws,
        end_gap=gap_points,
        gap_window=(min(window), max(window)) if window else None,
        fourth_stage=force_points,
        plastic_onset=float(min(onsets)) if onsets else math.nan,
        safe_force=safe,
    )
