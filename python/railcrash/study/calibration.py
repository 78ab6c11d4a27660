"""Calibrate the unknowns no component data gives, the way an FE model is validated against
tests: fit them to *some* published results, then predict the others without touching
anything, and report both, labelled.

The reference study publishes train-level results for Models 3 and 4 (``STUDY_TARGETS``,
docs/REFERENCE_STUDY.md); its Models 1 and 2 are left to test the prediction. Three inputs
decide the lateral outcome and are given nowhere (``UNKNOWNS``, each in a cited range): the
coupler joints' yaw spring, the free gap at which neighbouring car bodies meet, and the
friction between their faces once they do. Everything component data fixes stays fixed:
the weak rear end (the car-body test), the face half-width (geometry), the drawbar (the
refined model's onset points).

A real train is imperfect everywhere, and the lateral outcome is a race between a growing
mode and the moment the bodies meet, so every target is evaluated as a statistic of an
ensemble of imperfect trains (``railcrash.study.imperfect_trains``: every car's wheelsets
within their flangeway play, the weak side's strength), the same draws for every model and
every trial of the unknowns. The objective, stated:

- a yes/no target holds when its share of the draws is at least ``P_HOLDS`` (0.9: Model 3
  derails) or at most ``1 − P_HOLDS`` (Model 4 does not); each share short of that costs
  ``MISMATCH_COST`` per unit of probability (normalised so that all draws wrong costs it);
- a length target costs the mean over the draws of its squared log ratio (each draw's own
  residual: logs of opposite sign never cancel), plus ``BAND_COST`` × the squared log
  distance of the published value from the ensemble's 5–95 % band (0 inside it).

The optimiser is scipy's differential evolution with a fixed seed, so a fresh install
reproduces the fit. The single-car seed the calibration once used (M2 alone offset by 0 or
±1 mm, ``SENSITIVITY_SEEDS``) stays as a sensitivity case (``evaluate_seeded``).

    railcrash calibrate [--out calibration.json]      # or railcrash.calibrate() in Python
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Hashable, Sequence
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import RailcrashError
from ..run import run
from ..scenario import Scenario
from ..sweep import with_values
from ..vehicle import Imperfection
from .components import SEEDS as _JOINT_MAP_SEEDS

__all__ = [
    "Unknown",
    "Target",
    "Calibration",
    "UNKNOWNS",
    "STUDY_TARGETS",
    "PREDICTION_METRICS",
    "SENSITIVITY_SEEDS",
    "DRAWS",
    "P_HOLDS",
    "PITCH_SPRING",
    "PitchFit",
    "calibrate",
    "fit_pitch",
    "evaluate",
    "evaluate_seeded",
    "summary_metric",
]


@dataclass(frozen=True)
class Unknown:
    """An input no component data gives, with the range physics allows."""

    path: str
    """Field path as ``railcrash.sweep.with_values`` takes it."""
    low: float
    high: float
    unit: str
    why: str
    """Why the range is what it is."""


@dataclass(frozen=True)
class Target:
    """A published result: a summary metric of a named preset."""

    preset: str
    metric: str
    """A path into the summary: ``cars[M2].lateral_buckling``, ``sawtooth.detected``."""
    value: float | bool
    source: str


UNKNOWNS = (
    Unknown(
        "vehicle.yaw_hinge.spring[1][1]",
        0.0,
        4.0e6,
        "N·m/rad",
        "the yaw joints' linear spring (the moment at 1 rad): from a free joint up to 4 MN·m/rad, where 2k/L "
        "alone nearly holds a 2 m bar at 4.5 MN; an elastomer draft gear's conical stiffness is of order "
        "0.1–1 MN·m/rad",
    ),
    Unknown(
        "interfaces.end_gap",
        0.6,
        1.0,
        "m",
        "free gap before neighbouring car bodies meet: at least the coupler's stroke to its buckling load "
        "(0.475 + 0.084 m), at most a wide gangway's 1 m between end walls",
    ),
    Unknown(
        "vehicle.face_friction",
        0.1,
        0.6,
        "-",
        "Coulomb friction of the car bodies' steel end frames on each other once they meet: from greased or wet "
        "steel on steel (about 0.1) to dry, clean steel (about 0.6) (docs/imperfections.md)",
    ),
)

STUDY_TARGETS = (
    Target(
        "reference-model-3", "cars[M2].lateral_buckling", 0.65071, "the study, Model 3: M2 lateral buckling 650.71 mm"
    ),
    Target(
        "reference-model-3", "cars[M2].max_wheelset_lateral", 0.36238, "the study, Model 3: M2's wheelsets 362.38 mm"
    ),
    Target("reference-model-3", "cars[M2].derailed", True, "the study, Model 3: M2's wheel lift beyond 21 mm"),
    Target("reference-model-3", "sawtooth.detected", True, "the study, Model 3: M1–M4 buckle in a sawtooth"),
    Target(
        "reference-model-4", "cars[M2].lateral_buckling", 0.05074, "the study, Model 4: M2 lateral buckling 50.74 mm"
    ),
    Target(
        "reference-model-4", "cars[M2].max_wheelset_lateral", 0.01044, "the study, Model 4: M2's wheelsets 10.44 mm"
    ),
    Target("reference-model-4", "cars[M2].derailed", False, "the study, Model 4: no wheel lift beyond 21 mm"),
    Target("reference-model-4", "sawtooth.detected", False, "the study, Model 4: no sawtooth"),
)
"""The study's train-level results for Models 3 and 4 (the fourth, M2's underframe floor
against its side beam, 84 / 50 mm, needs a deformable car body: railcrash's are rigid, and
it is not a target)."""

PREDICTION_METRICS = tuple(
    Target(f"reference-model-{n}", m, v, "prediction: the study's result is the test")
    for n in (1, 2)
    for m, v in (
        ("cars[M2].lateral_buckling", 1.0),
        ("cars[M2].max_wheelset_lateral", 1.0),
        ("cars[M2].derailed", True),
        ("sawtooth.detected", True),
    )
)
"""What the report predicts for Models 1 and 2 (the ``value`` only says the metric's kind:
nothing is fitted to them, and their residuals mean nothing)."""

DRAWS = 32
"""Imperfect trains per model in each evaluation of the targets."""

DRAW_SEED = 0
"""Seed of the imperfect trains: every evaluation uses the same draws."""

P_HOLDS = 0.9
"""A yes/no target holds when at least this share of the draws agree with it."""

MISMATCH_COST = 4.0
"""Cost of a yes/no target that every draw gets wrong (a factor e² ≈ 7 off on a length)."""

BAND_COST = 4.0
"""Cost per squared log of a published length outside the ensemble's 5–95 % band."""

FLOOR = 1e-3
"""Lengths below this (m) count as this in a log ratio: a millimetre is as good as nothing."""

SENSITIVITY_SEEDS = (0.0, *_JOINT_MAP_SEEDS)
"""The sensitivity case: lateral offsets of the second car alone at the start, m: the
centred train and the joint map's two seeds (``components.SEEDS``), one set of values."""


def summary_metric(summary: dict[str, Any], metric: str) -> Any:
    """The value at ``metric`` in a summary: dotted keys, ``[name]`` picks a list entry by
    its ``name``, ``[i]`` by index."""
    import re

    node: Any = summary
    for part in re.findall(r"[^.\[\]]+|\[[^\]]+\]", metric):
        if part.startswith("["):
            key = part[1:-1]
            if key.isdigit():
                node = node[int(key)]
            else:
                match = [x for x in node if isinstance(x, dict) and x.get("name") == key]
                if not match:
                    raise KeyError(f"{metric}: no entry named {key!r}")
                node = match[0]
        else:
            node = node[part]
    return node


PITCH_SPRING = Unknown(
    "vehicle.pitch_hinge.spring[1][1]",
    0.5e6,
    4.0e6,
    "N·m/rad",
    "the pitch joints' linear spring (the moment at 1 rad): from half the vehicle's 1 MN·m/rad estimate up "
    "to 4 MN·m/rad, where the onsets overshoot the study's loads (4.2–4.7 MN against 3.4–3.9 MN)",
)
"""Fitted first, on Model 1's onset angles alone (``fit_pitch``)."""


@dataclass
class PitchFit:
    """The pitch joints' spring, calibrated on Model 1's onset angles."""

    value: float
    """N·m/rad"""
    objective: float
    """Sum over the interfaces of log(pitch at onset / the study's)²."""
    interfaces: list[dict[str, Any]]
    """Per interface the study gives: its onset load and pitch, the study's and the model's
    (None: it did not reach its onset)."""
    evaluations: int

    def __str__(self) -> str:
        rows = "; ".join(
            f"{i['name']} {_deg(i['pitch'])} against {i['study_pitch']:.2f}° at {_mn(i['force'])} against "
            f"{i['study_force'] / 1e6:.2f} MN"
            for i in self.interfaces
        )
        return (
            f"pitch joints calibrated on Model 1's onset angles: {PITCH_SPRING.path} = {self.value:.4g} N·m/rad "
            f"(objective {self.objective:.3f}, {self.evaluations} runs): {rows}"
        )


def _deg(x: float | None) -> str:
    return "no onset" if x is None else f"{x:.2f}°"


def _mn(x: float | None) -> str:
    return "-" if x is None else f"{x / 1e6:.2f} MN"


def _onsets(values: dict[str, float]) -> list[dict[str, Any]]:
    from .. import presets

    sm = _summary_of(with_values(presets.get("reference-model-1"), values))
    if "error" in sm:
        raise RailcrashError(f"Model 1 at {values}: {sm['error']}")
    got = {c["name"]: c["buckling_onset"] for c in sm["couplers"]}
    return [
        {
            "name": name,
            "study_force": force,
            "study_pitch": pitch,
            "force": None if not got.get(name) else got[name]["force"],
            "pitch": None if not got.get(name) else abs(got[name]["pitch_deg"]),
        }
        for name, (force, pitch, _) in presets.STUDY_ONSETS.items()
    ]


def fit_pitch(values: dict[str, float] | None = None, spring: Unknown = PITCH_SPRING) -> PitchFit:
    """The pitch joints' spring (``spring.path``) within its range that brings Model 1's
    coupler pitch at buckling onset closest to the study's, interface by interface (least
    squares of the log ratios; an interface the study gives that never reaches its onset
    costs as much as a factor e²), with the other unknowns at ``values`` (default:
    ``presets.CALIBRATED``). Model 1 is the study's refined coupler, the one whose onsets it
    publishes (its buckling loads and angles, docs/REFERENCE_STUDY.md)."""
    from scipy.optimize import minimize_scalar

    from .. import presets

    others = {k: v for k, v in (presets.CALIBRATED if values is None else values).items() if k != spring.path}
    runs = 0

    def cost(log_k: float) -> float:
        nonlocal runs
        runs += 1
        rows = _onsets(others | {spring.path: float(f"{math.exp(log_k):.4g}")})
        return sum(
            MISMATCH_COST if r["pitch"] is None else math.log(max(r["pitch"], 1e-3) / r["study_pitch"]) ** 2
            for r in rows
        )

    res = minimize_scalar(
        cost, bounds=(math.log(spring.low), math.log(spring.high)), method="bounded", options={"xatol": 0.01}
    )
    k = float(f"{math.exp(res.x):.4g}")
    return PitchFit(
        value=k, objective=float(res.fun), interfaces=_onsets(others | {spring.path: k}), evaluations=runs + 1
    )


Key = tuple[tuple[str, float], ...]


@lru_cache(maxsize=64)
def _base(preset: str, values: Key, end_time: float | None) -> Scenario:
    from .. import presets

    s = with_values(presets.get(preset), dict(values))
    return s if end_time is None else s.replace(end_time=end_time)


def _summary_of(s: Scenario) -> dict[str, Any]:
    try:
        return dict(run(s).summary())
    except RailcrashError as e:  # a refused or diverged run is a result too
        return {"error": f"{type(e).__name__}: {e}"}


@lru_cache(maxsize=64)
def _draws(preset: str, values: Key, draws: int, end_time: float | None, seed: int) -> tuple[Scenario, list[Any]]:
    """A preset's base and its imperfect trains' variants, made once per evaluation."""
    from .components import imperfection_draws

    base = _base(preset, values, end_time)
    return base, [d.variant for d in imperfection_draws(base, draws, seed)]


_RUNS: dict[Hashable, dict[str, Any]] = {}
"""The summaries already run, by case: a calibration's optimiser evaluates a point again."""
_MAX_RUNS = 16384


def _run_cases(cases: Sequence[Hashable], variant: Callable[[Any], tuple[Scenario, Any]]) -> list[dict[str, Any]]:
    """Each case's summary (``{"error": …}`` for a run that did not complete), the ones not
    run before in one batch (``railcrash.sweep.run_variants``) of ``variant(case)``."""
    from ..sweep import run_variants

    todo = [c for c in dict.fromkeys(cases) if c not in _RUNS]
    if len(_RUNS) + len(todo) > _MAX_RUNS:
        _RUNS.clear()
        todo = list(dict.fromkeys(cases))
    for c, r in zip(todo, run_variants([variant(c) for c in todo]), strict=True):
        _RUNS[c] = {"error": r.error} if r.summary is None else dict(r.summary)
    return [_RUNS[c] for c in cases]


def _key(values: dict[str, float]) -> Key:
    return tuple(sorted((k, float(v)) for k, v in values.items()))


def _obtained(done: dict[Any, dict[str, Any]], jobs: list[Any], metric: str) -> list[Any]:
    return [None if "error" in done[j] else summary_metric(done[j], metric) for j in jobs]


def _row(t: Target, got: list[Any]) -> tuple[dict[str, Any], float]:
    """A target's row over ``got`` (one value per draw, None: failed) and its cost."""
    ok = [g for g in got if g is not None]
    failed = len(got) - len(ok)
    row: dict[str, Any] = {"preset": t.preset, "metric": t.metric, "target": t.value, "obtained": got}
    if isinstance(t.value, bool):
        share = sum(bool(g) for g in ok) / len(ok) if ok else math.nan
        # Failed runs count as disagreeing.
        agree = (sum(bool(g) == t.value for g in ok)) / len(got)
        residual = max(0.0, P_HOLDS - agree)
        cost = MISMATCH_COST * residual / P_HOLDS
        row |= {
            "share": share,
            "residual": residual,
            "holds": residual == 0.0,
            "kind": f"share of draws short of {P_HOLDS:g} agreeing",
        }
    else:
        logs = np.array([math.log(max(float(g), FLOOR) / t.value) for g in ok])
        if len(logs):
            lo, med, hi = (float(np.quantile([float(g) for g in ok], q)) for q in (0.05, 0.5, 0.95))
            outside = max(0.0, math.log(max(lo, FLOOR) / t.value), math.log(t.value / max(hi, FLOOR)))
            residual = float(np.sqrt(np.mean(logs**2)))
            cost = float(np.mean(logs**2)) + BAND_COST * outside**2 + failed * MISMATCH_COST / len(got)
        else:
            lo = med = hi = outside = residual = cost = math.inf
        row |= {
            "band": (lo, med, hi),
            "in_band": outside == 0.0,
            "median_log": float(np.median(logs)) if len(logs) else math.inf,
            "residual": residual,
            "kind": "root mean square over the draws of log(obtained/target)",
        }
    row["source"] = t.source
    return row, cost


def _scored(
    targets: Sequence[Target], done: dict[Any, dict[str, Any]], cases: Sequence[Any]
) -> tuple[list[Any], float]:
    """Each target's row over its preset's runs ``(preset, case)`` for every case (a draw or
    a seed), and their summed cost."""
    scored = [_row(t, _obtained(done, [(t.preset, c) for c in cases], t.metric)) for t in targets]
    return [row for row, _ in scored], sum(cost for _, cost in scored)


def evaluate(
    values: dict[str, float],
    targets: Sequence[Target] = STUDY_TARGETS,
    draws: int = DRAWS,
    end_time: float | None = None,
    seed: int = DRAW_SEED,
) -> dict[str, Any]:
    """Every target over ``draws`` imperfect trains (drawn with ``seed``) with the unknowns
    at ``values``: each draw's value, the share (yes/no) or the 5 %, median and 95 % of the
    draws (lengths), the residuals and the objective (see the module). Runs go one per
    core."""
    key = _key(values)
    presets_ = sorted({t.preset for t in targets})
    jobs = [(p, i) for p in presets_ for i in range(draws)]

    def drawn(c: Any) -> tuple[Scenario, Any]:
        base, variants = _draws(c[1], key, draws, end_time, seed)
        return base, variants[c[2]]

    ran = _run_cases([("drawn", p, i, key, draws, end_time, seed) for p, i in jobs], drawn)
    done = dict(zip(jobs, ran, strict=True))
    rows, cost = _scored(targets, done, range(draws))
    failed = sum("error" in d for d in done.values())
    return {"values": dict(values), "draws": draws, "targets": rows, "objective": cost, "failed_runs": failed}


def evaluate_seeded(
    values: dict[str, float],
    targets: Sequence[Target] = STUDY_TARGETS,
    seeds: Sequence[float] = SENSITIVITY_SEEDS,
    end_time: float | None = None,
) -> dict[str, Any]:
    """The sensitivity case: every target with only the second car offset, by each of
    ``seeds`` (m), every other car perfect; rows as ``evaluate``'s (a seed for a draw)."""
    key = _key(values)
    jobs = sorted({(t.preset, s) for t in targets for s in seeds})

    def seeded(c: Any) -> tuple[Scenario, Any]:
        base = _base(c[1], key, end_time)
        return base, {"imperfections": [] if c[2] == 0 else [Imperfection(car=base.train.cars[1].name, lateral=c[2])]}

    ran = _run_cases([("seeded", p, s, key, end_time) for p, s in jobs], seeded)
    done = dict(zip(jobs, ran, strict=True))
    rows, cost = _scored(targets, done, seeds)
    return {"values": dict(values), "seeds": list(seeds), "targets": rows, "objective": cost}


@dataclass
class Calibration:
    """What ``calibrate`` found."""

    values: dict[str, float]
    """The calibrated unknowns (SI)."""
    objective: float
    targets: list[dict[str, Any]]
    """Per target: its value, what each draw obtained, its share or band, the residual."""
    draws: int
    """Imperfect trains per model in each evaluation."""
    sensitivity: list[list[float]]
    """d(median log(metric/target))/d(unknown as a share of its range), per length target
    × unknown."""
    singular_values: list[float]
    rank: int
    """Rank of the sensitivity matrix: how many unknowns the length targets identify."""
    bands: dict[str, tuple[float, float]]
    """Per unknown, the range over which (the others held at their values) every yes/no
    target that holds at the fit still holds and the objective stays within 1 of the
    optimum."""
    derailment_bands: dict[str, tuple[float, float]]
    """… and the range over which the derailment targets alone hold."""
    robust: dict[str, Any]
    """The yes/no targets run on to 0.8 s: which change their verdict."""
    evaluations: int
    runs: int
    """Runs the fit and its checks took (each evaluation is ``draws`` runs per model)."""
    wall_time: float
    unknowns: list[dict[str, Any]] = field(default_factory=list)
    pitch: PitchFit | None = None
    """The pitch joints' spring, fitted first on Model 1's onset angles and then held (its
    value is in ``values``); None: not fitted."""
    held_out: list[dict[str, Any]] = field(default_factory=list)
    """The yes/no targets over as many fresh imperfect trains (another seed), none of them
    seen by the fit: a fit tuned to its own draws shows here."""

    @property
    def fits(self) -> bool:
        """Every yes/no target holds at the fit."""
        return not self.failing

    @property
    def failing(self) -> list[str]:
        """The yes/no targets that do not hold at the fit."""
        return [
            f"{t['preset']} {t['metric']}" for t in self.targets if isinstance(t["target"], bool) and not t["holds"]
        ]

    def as_dict(self) -> dict[str, Any]:
        return asdict(self) | {"fits": self.fits, "failing": self.failing}

    def __str__(self) -> str:
        lines = [
            f"calibrated on the study's Models 3 and 4 over {self.draws} imperfect trains each "
            f"({self.evaluations} evaluations, {self.runs} runs, {self.wall_time:.0f} s); objective {self.objective:.3f}"
        ]
        if self.pitch is not None:
            lines.append(f"  {self.pitch}")
        for u in self.unknowns:
            lo, hi = self.bands[u["path"]]
            dlo, dhi = self.derailment_bands[u["path"]]
            lines.append(
                f"  {u['path']} = {self.values[u['path']]:.6g} {u['unit']} (every yes/no target holds over "
                f"{lo:.4g}–{hi:.4g}, the derailment targets over {dlo:.4g}–{dhi:.4g}; range "
                f"{u['low']:g}–{u['high']:g})"
            )
        lines.append(
            f"  sensitivity rank {self.rank} of {len(self.unknowns)} (singular values "
            + ", ".join(f"{s:.3g}" for s in self.singular_values)
            + ")"
        )
        lines.extend("  " + describe(t) for t in self.targets)
        if not self.fits:
            lines.append(
                "  not every yes/no target holds at the best the fit found within the ranges: "
                + "; ".join(self.failing)
                + " (docs/imperfections.md says why)"
            )
        if self.held_out:
            lines.append(
                "  on fresh draws: "
                + "; ".join(
                    f"{t['preset']} {t['metric']} share {t['share']:.2f} ({'holds' if t['holds'] else 'does not hold'})"
                    for t in self.held_out
                )
            )
        lines.append(
            "  on to 0.8 s: "
            + (
                "every verdict as at the end time"
                if self.robust["holds"]
                else "changes: " + "; ".join(self.robust["changed"])
            )
        )
        return "\n".join(lines)


def describe(t: dict[str, Any]) -> str:
    """One target's row in words: its share of the draws or its band, against the study."""
    if isinstance(t["target"], bool):
        want = f"at least {P_HOLDS:g}" if t["target"] else f"at most {1 - P_HOLDS:g}"
        return (
            f"{t['preset']} {t['metric']}: share true {t['share']:.2f} of {len(t['obtained'])} (the study: "
            f"{'yes' if t['target'] else 'no'}, so {want}): {'holds' if t['holds'] else 'does not hold'}"
        )
    lo, med, hi = t["band"]
    return (
        f"{t['preset']} {t['metric']}: median {med * 1e3:.1f} mm, 5–95 % {lo * 1e3:.1f}–{hi * 1e3:.1f} mm against "
        f"{t['target'] * 1e3:.2f} mm ({'inside' if t['in_band'] else 'outside'} the band; rms log residual "
        f"{t['residual']:.2f})"
    )


def calibrate(
    unknowns: Sequence[Unknown] = UNKNOWNS,
    targets: Sequence[Target] = STUDY_TARGETS,
    maxiter: int = 6,
    popsize: int = 4,
    seed: int = 0,
    band_scan: tuple[int, int] = (7, 7),
    draws: int = DRAWS,
    progress: Callable[[str], None] | None = None,
    pitch: Unknown | None = PITCH_SPRING,
) -> Calibration:
    """Fit ``unknowns`` to ``targets`` over ``draws`` imperfect trains per model by
    differential evolution (scipy) over the unknowns' ranges, then measure how well the
    targets identify them (sensitivity and its rank, the band of each: a scan of
    ``band_scan[0]`` points over its range and ``band_scan[1]`` within a tenth of it around
    the fit) and whether the outcome holds to 0.8 s. ``progress`` is told of each
    generation and stage (the CLI prints them). Every evaluation is ``draws`` runs per
    model (about 0.1 s each on one core): the default fit is some 150 evaluations.

    First ``pitch`` (None: not fitted) is fitted on Model 1's onset angles alone
    (``fit_pitch``, with the other unknowns at ``presets.CALIBRATED``) and then held: the
    couplers reach their onsets before the lateral mode has grown, so the two fits barely
    interact; Model 1's lateral results stay predictions."""
    from scipy.optimize import differential_evolution

    t0 = time.perf_counter()
    say = progress or (lambda message: None)
    pitched = None
    held: dict[str, float] = {}
    if pitch is not None:
        say("the pitch joints on Model 1's onset angles")
        pitched = fit_pitch(spring=pitch)
        held = {pitch.path: pitched.value}
        say(f"pitch joints: {pitched.value:.4g} N·m/rad ({time.perf_counter() - t0:.0f} s)")
    lows = np.array([u.low for u in unknowns])
    spans = np.array([u.high - u.low for u in unknowns])
    evaluations = 0
    models = len({t.preset for t in targets})

    def values_at(x: np.ndarray) -> dict[str, float]:
        # Rounded so that the fit is the same on every machine and the cache hits.
        return held | {u.path: float(f"{lo + xi * sp:.4g}") for u, lo, xi, sp in zip(unknowns, lows, x, spans)}

    def at(x: np.ndarray, **kw: Any) -> dict[str, Any]:
        nonlocal evaluations
        evaluations += 1
        return evaluate(values_at(np.clip(x, 0.0, 1.0)), targets, draws, **kw)

    generations = 0

    def on_generation(intermediate_result: Any) -> None:  # scipy calls it once per generation
        nonlocal generations
        generations += 1
        say(
            f"fit: generation {generations} of {maxiter}, best objective {intermediate_result.fun:.4g}, "
            f"{evaluations} evaluations ({time.perf_counter() - t0:.0f} s)"
        )

    res = differential_evolution(
        lambda x: at(x)["objective"],
        [(0.0, 1.0)] * len(unknowns),
        seed=seed,
        maxiter=maxiter,
        popsize=popsize,
        tol=0.0,
        polish=False,
        init="sobol",
        updating="immediate",
        callback=on_generation,
    )
    x = np.clip(res.x, 0.0, 1.0)
    best = at(x)

    # Sensitivity of the length targets (the draws' median log ratio) to each unknown.
    say(f"sensitivity of the targets to each unknown ({time.perf_counter() - t0:.0f} s)")
    lengths = [i for i, t in enumerate(targets) if not isinstance(t.value, bool)]
    h = 0.05
    sens = np.zeros((len(lengths), len(unknowns)))
    for j in range(len(unknowns)):
        up, dn = x.copy(), x.copy()
        up[j], dn[j] = min(x[j] + h, 1.0), max(x[j] - h, 0.0)
        a, b = at(up), at(dn)
        for r, i in enumerate(lengths):
            sens[r, j] = (a["targets"][i]["median_log"] - b["targets"][i]["median_log"]) / (up[j] - dn[j])
    sv = np.linalg.svd(sens, compute_uv=False)
    rank = int(np.sum(sv > 1e-2 * max(sv.max(), 1e-300)))

    # The band of each unknown: a scan of its range with the others at their values.
    bands, derailment_bands = {}, {}
    for j, u in enumerate(unknowns):
        say(f"band of {u.path}: a scan of its range ({time.perf_counter() - t0:.0f} s)")
        inside, derails = [], []
        coarse, fine = band_scan
        for xi in sorted(
            set(np.linspace(0.0, 1.0, coarse)) | set(np.clip(x[j] + np.linspace(-0.1, 0.1, fine), 0.0, 1.0))
        ):
            xs = x.copy()
            xs[j] = xi
            ev = at(xs)
            yes_no = [t for t, b in zip(ev["targets"], best["targets"]) if isinstance(t["target"], bool) and b["holds"]]
            if all(t["holds"] for t in yes_no) and ev["objective"] <= best["objective"] + 1.0:
                inside.append(lows[j] + xi * spans[j])
            if all(t["holds"] for t in yes_no if t["metric"].endswith("derailed")):
                derails.append(lows[j] + xi * spans[j])
        v = best["values"][u.path]
        bands[u.path] = (min(inside + [v]), max(inside + [v]))
        derailment_bands[u.path] = (min(derails + [v]), max(derails + [v]))

    # Robust: the yes/no targets, run on to 0.8 s.
    say(f"the yes/no targets run on to 0.8 s ({time.perf_counter() - t0:.0f} s)")
    yes_no = [t for t in targets if isinstance(t.value, bool)]
    late = evaluate(best["values"], yes_no, draws, end_time=0.8)
    evaluations += 1
    say(f"the yes/no targets on fresh draws ({time.perf_counter() - t0:.0f} s)")
    fresh = evaluate(best["values"], yes_no, draws, seed=DRAW_SEED + 1)
    evaluations += 1
    then = {(t["preset"], t["metric"]): t["holds"] for t in best["targets"] if isinstance(t["target"], bool)}
    changed = [
        f"{t['preset']} {t['metric']} ({'holds' if t['holds'] else 'no longer holds'})"
        for t in late["targets"]
        if t["holds"] != then[(t["preset"], t["metric"])]
    ]
    return Calibration(
        values=best["values"],
        objective=best["objective"],
        targets=best["targets"],
        draws=draws,
        sensitivity=sens.tolist(),
        singular_values=sv.tolist(),
        rank=rank,
        bands=bands,
        derailment_bands=derailment_bands,
        robust={"holds": not changed, "changed": changed},
        evaluations=evaluations,
        runs=evaluations * draws * models,
        wall_time=time.perf_counter() - t0,
        unknowns=[asdict(u) for u in unknowns],
        pitch=pitched,
        held_out=fresh["targets"],
    )
