"""Calibrate the unknowns no component data gives, the way an FE model is validated against
tests: fit them to *some* published results, then predict the others without touching
anything, and report both, labelled.

The reference study publishes train-level results for Models 3 and 4 (``STUDY_TARGETS``,
docs/REFERENCE_STUDY.md); its Models 1 and 2 are left to test the prediction. Two inputs
decide the lateral outcome and are given nowhere (``UNKNOWNS``): the coupler joints' yaw
spring and the free gap at which neighbouring car bodies meet. Everything component data
fixes stays fixed: the weak rear end (the car-body test), the face half-width (geometry),
the drawbar (the refined model's onset points).

The fit must hold whatever the seed: every target is evaluated for a +1 mm, a −1 mm and no
lateral offset of the second car, and the objective averages over them. Targets that are
lengths enter as squared log ratios (a factor e off costs 1); yes/no targets as the share of
seeds that disagree, times ``MISMATCH_COST``. The optimiser is scipy's differential
evolution with a fixed seed, so a fresh install reproduces the fit.

    railcrash calibrate [--out calibration.json]      # or railcrash.calibrate() in Python
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import RailcrashError
from ..run import run
from ..scenario import Scenario
from ..sweep import with_values
from ..vehicle import Imperfection

__all__ = [
    "Unknown",
    "Target",
    "Calibration",
    "UNKNOWNS",
    "STUDY_TARGETS",
    "PREDICTION_METRICS",
    "SEEDS",
    "calibrate",
    "evaluate",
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

SEEDS = (0.0, 1e-3, -1e-3)
"""Lateral offsets of the second car at the start, m."""

MISMATCH_COST = 4.0
"""Cost of a yes/no target that every seed gets wrong (a factor e² ≈ 7 off on a length)."""

FLOOR = 1e-3
"""Lengths below this (m) count as this in a log ratio: a millimetre is as good as nothing."""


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


def _variant(preset: str, values: dict[str, float], seed: float, end_time: float | None) -> Scenario:
    from .. import presets

    s = with_values(presets.get(preset), values)
    s = s.replace(imperfections=[] if seed == 0 else [Imperfection(car=s.train.cars[1].name, lateral=seed)])
    return s if end_time is None else s.replace(end_time=end_time)


@lru_cache(maxsize=4096)
def _summary(preset: str, values: tuple[tuple[str, float], ...], seed: float, end_time: float | None) -> dict[str, Any]:
    try:
        return run(_variant(preset, dict(values), seed, end_time)).summary()
    except RailcrashError as e:  # a refused or diverged run is a result too
        return {"error": f"{type(e).__name__}: {e}"}


def evaluate(
    values: dict[str, float],
    targets: Sequence[Target] = STUDY_TARGETS,
    seeds: Sequence[float] = SEEDS,
    end_time: float | None = None,
) -> dict[str, Any]:
    """Every target's value for every seed with the unknowns at ``values``, the residuals
    and the objective. Runs go one per core (each releases the GIL)."""
    key = tuple(sorted((k, float(v)) for k, v in values.items()))
    jobs = sorted({(t.preset, s) for t in targets for s in seeds})
    with ThreadPoolExecutor(max_workers=max(1, min(len(jobs), os.cpu_count() or 1))) as pool:
        done = dict(zip(jobs, pool.map(lambda j: _summary(j[0], key, j[1], end_time), jobs)))
    rows, cost, failed = [], 0.0, 0
    for t in targets:
        got: list[Any] = []
        for s in seeds:
            sm = done[(t.preset, s)]
            if "error" in sm:
                failed += 1
                got.append(None)
            else:
                got.append(summary_metric(sm, t.metric))
        ok = [g for g in got if g is not None]
        if isinstance(t.value, bool):
            wrong = sum(bool(g) != t.value for g in ok) + (len(got) - len(ok))
            residual = wrong / len(got)
            cost += MISMATCH_COST * residual
        else:
            logs = [math.log(max(float(g), FLOOR) / t.value) for g in ok]
            residual = float(np.mean(logs)) if logs else math.inf
            cost += (
                float(np.mean(np.square(logs))) + (len(got) - len(ok)) * MISMATCH_COST / len(got) if logs else math.inf
            )
        rows.append(
            {
                "preset": t.preset,
                "metric": t.metric,
                "target": t.value,
                "obtained": got,
                "residual": residual,
                "kind": "share of seeds wrong" if isinstance(t.value, bool) else "mean log(obtained/target)",
                "source": t.source,
            }
        )
    return {"values": dict(values), "targets": rows, "objective": cost, "failed_runs": failed}


@dataclass
class Calibration:
    """What ``calibrate`` found."""

    values: dict[str, float]
    """The calibrated unknowns (SI)."""
    objective: float
    targets: list[dict[str, Any]]
    """Per target: its value, what each seed obtained, the residual."""
    sensitivity: list[list[float]]
    """d(log metric)/d(unknown as a share of its range), per length target × unknown."""
    singular_values: list[float]
    rank: int
    """Rank of the sensitivity matrix: how many unknowns the length targets identify."""
    bands: dict[str, tuple[float, float]]
    """Per unknown, the range over which (the other held at its value) every yes/no target
    still holds and the objective stays within 1 of the optimum."""
    derailment_bands: dict[str, tuple[float, float]]
    """… and the range over which the derailment targets alone hold for every seed (the
    sawtooth verdict's 50 mm threshold sits on Model 4's 51 mm: it flips first)."""
    robust: dict[str, Any]
    """The yes/no targets run on to 0.8 s: whether each still holds."""
    evaluations: int
    wall_time: float
    unknowns: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def __str__(self) -> str:
        lines = [
            f"calibrated on the study's Models 3 and 4 ({self.evaluations} evaluations, {self.wall_time:.0f} s); "
            f"objective {self.objective:.3f}"
        ]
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
        for t in self.targets:
            got = ", ".join(
                "failed" if g is None else (str(g) if isinstance(g, bool) else f"{g * 1e3:.1f} mm")
                for g in t["obtained"]
            )
            want = str(t["target"]) if isinstance(t["target"], bool) else f"{t['target'] * 1e3:.2f} mm"
            lines.append(
                f"  {t['preset']} {t['metric']}: target {want}, obtained {got} (seeds {', '.join(f'{s * 1e3:+g}' for s in SEEDS)} mm); "
                f"residual {t['residual']:+.3f} ({t['kind']})"
            )
        lines.append(
            f"  on to 0.8 s: {'every yes/no target holds' if self.robust['holds'] else 'changes: ' + '; '.join(self.robust['changed'])}"
        )
        return "\n".join(lines)


def calibrate(
    unknowns: Sequence[Unknown] = UNKNOWNS,
    targets: Sequence[Target] = STUDY_TARGETS,
    maxiter: int = 6,
    popsize: int = 5,
    seed: int = 0,
    band_scan: tuple[int, int] = (11, 21),
    progress: Callable[[str], None] | None = None,
) -> Calibration:
    """Fit ``unknowns`` to ``targets`` by differential evolution (scipy) over the unknowns'
    ranges, then measure how well the targets identify them (sensitivity and its rank, the
    band of each: a scan of ``band_scan[0]`` points over the range and ``band_scan[1]``
    within a tenth of it around the fit) and whether the outcome holds to 0.8 s.
    ``progress`` is told of each generation and stage (the CLI prints them)."""
    from scipy.optimize import differential_evolution

    t0 = time.perf_counter()
    say = progress or (lambda message: None)
    lows = np.array([u.low for u in unknowns])
    spans = np.array([u.high - u.low for u in unknowns])
    evaluations = 0

    def values_at(x: np.ndarray) -> dict[str, float]:
        # Rounded so that the fit is the same on every machine and the cache hits.
        return {u.path: float(f"{lo + xi * sp:.4g}") for u, lo, xi, sp in zip(unknowns, lows, x, spans)}

    def objective(x: np.ndarray) -> float:
        nonlocal evaluations
        evaluations += 1
        return evaluate(values_at(np.clip(x, 0.0, 1.0)), targets)["objective"]

    generations = 0

    def on_generation(intermediate_result: Any) -> None:  # scipy calls it once per generation
        nonlocal generations
        generations += 1
        say(
            f"fit: generation {generations} of {maxiter}, best objective {intermediate_result.fun:.4g}, "
            f"{evaluations} runs ({time.perf_counter() - t0:.0f} s)"
        )

    res = differential_evolution(
        objective,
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
    best = evaluate(values_at(x), targets)

    # Sensitivity of the length targets (mean log over the seeds) to each unknown.
    say(f"sensitivity of the targets to each unknown ({time.perf_counter() - t0:.0f} s)")
    lengths = [i for i, t in enumerate(targets) if not isinstance(t.value, bool)]
    h = 0.05
    sens = np.zeros((len(lengths), len(unknowns)))
    for j in range(len(unknowns)):
        up, dn = x.copy(), x.copy()
        up[j], dn[j] = min(x[j] + h, 1.0), max(x[j] - h, 0.0)
        a, b = evaluate(values_at(up), targets), evaluate(values_at(dn), targets)
        for r, i in enumerate(lengths):
            sens[r, j] = (a["targets"][i]["residual"] - b["targets"][i]["residual"]) / (up[j] - dn[j])
    sv = np.linalg.svd(sens, compute_uv=False)
    rank = int(np.sum(sv > 1e-2 * max(sv.max(), 1e-300)))

    # The band of each unknown: a scan of its range with the other at its value.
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
            ev = evaluate(values_at(xs), targets)
            pairs = [(t, tt) for t, tt in zip(ev["targets"], targets) if isinstance(tt.value, bool)]
            if all(t["residual"] == 0 for t, tt in pairs) and ev["objective"] <= best["objective"] + 1.0:
                inside.append(lows[j] + xi * spans[j])
            if all(t["residual"] == 0 for t, tt in pairs if tt.metric.endswith("derailed")):
                derails.append(lows[j] + xi * spans[j])
        v = best["values"][u.path]
        bands[u.path] = (min(inside + [v]), max(inside + [v]))
        derailment_bands[u.path] = (min(derails + [v]), max(derails + [v]))

    # Robust: the yes/no targets, run on to 0.8 s.
    say(f"the yes/no targets run on to 0.8 s ({time.perf_counter() - t0:.0f} s)")
    yes_no = [t for t in targets if isinstance(t.value, bool)]
    late = evaluate(best["values"], yes_no, end_time=0.8)
    changed = [f"{t['preset']} {t['metric']}" for t in late["targets"] if t["residual"] != 0]
    return Calibration(
        values=best["values"],
        objective=best["objective"],
        targets=best["targets"],
        sensitivity=sens.tolist(),
        singular_values=sv.tolist(),
        rank=rank,
        bands=bands,
        derailment_bands=derailment_bands,
        robust={"holds": not changed, "changed": changed},
        evaluations=evaluations,
        wall_time=time.perf_counter() - t0,
        unknowns=[asdict(u) for u in unknowns],
    )
