"""The reference study, run and reported: ``railcrash study reference --out DIR``.

Runs the study's four coupler models (presets ``reference-model-1`` … ``-4``), the
quasi-static car-body test and the joint map (the models again over the unknowns that
decide the lateral outcome: joint spring, end gap, seed sign), the calibration's targets,
the predictions, the stability margins, the ensembles and the knife edges, and writes
``DIR/report.html`` (self-contained: the figures are embedded), the figures as PNG and the
numbers as ``DIR/study.json``. This module only runs the stages; what they found is typed in
``results``, the findings are written from it in ``findings`` (nothing is keyed to a
model's name), the figures drawn in ``plots`` and the page rendered in ``html``. ``values``
(``--set PATH=VALUE``) changes fields of every model, e.g. component data that replaces an
estimate.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import presets
from .._io import make_dir, write_bytes_atomic, write_text_atomic
from ..run import run
from ..sweep import with_values
from .calibration import PREDICTION_METRICS, evaluate
from .components import car_body_test, ensemble, joint_map, knife_edges, stability
from .design import check_coupler_matching
from .findings import MODEL_3_BUCKLING_LOAD, MODEL_4_BUCKLING_LOAD, findings
from .html import environment, render
from .plots import figures, pyplot
from .results import CHECKED_MODEL, MODELS, Calibrated, CarBodyEnd, ModelNumbers, StudyResults, study_json

__all__ = ["reference_study"]

KNIFE_EDGE_DRAWS = 24
"""Imperfect trains per point of the knife edges (fewer when the ensemble has fewer)."""

STABILITY_TIME = 0.35
"""When the report linearises each model, s: the couplers have reached their buckling loads
and M2's car bodies have not met (the interval the sawtooth grows in)."""

CAR_BODY_TEST_LOADS = (MODEL_4_BUCKLING_LOAD, MODEL_3_BUCKLING_LOAD)
"""The loads the car-body test's ends are read at, N: Model 4's and Model 3's buckling loads."""


def reference_study(
    out_dir: str | Path,
    values: dict[str, float] | None = None,
    ensemble_runs: int = 100,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the four models and the car-body test, with the field paths in ``values`` set
    in every model (``railcrash.sweep.with_values``: e.g. ``vehicle.car_end.lateral_pivot``,
    ``interfaces.end_gap``), the calibration's targets and the predictions over imperfect
    trains, an ensemble of ``ensemble_runs`` per model (0: none) and the knife edges
    (``knife_edges``, over at most ``KNIFE_EDGE_DRAWS`` of the same draws per point); write
    the report, figures and numbers into
    ``out_dir``. Returns the numbers (as in ``study.json``) with the wall time (s).
    ``progress`` is told of each stage as it starts (the CLI prints them)."""
    # The report's extra, checked before the minutes of runs rather than after them.
    pyplot()
    environment()
    values = dict(values or {})
    models = {n: with_values(presets.get(f"reference-model-{n}"), values) for n in MODELS}
    out = Path(out_dir)
    make_dir(out)
    t0 = time.perf_counter()
    stages = iter(range(1, 9))

    def stage(what: str) -> None:
        if progress is not None:
            progress(f"[{next(stages)}/8] {what} ({time.perf_counter() - t0:.0f} s)")

    stage("the four models")
    runs = {n: run(s) for n, s in models.items()}
    stage("the car-body test")
    test = car_body_test(models[CHECKED_MODEL])
    stage("the joint map")
    points = joint_map(tuple(MODELS), values=values)
    stage("the calibration's targets")
    calibrated = evaluate(values)
    stage("the predictions")
    predicted = evaluate(values, PREDICTION_METRICS)
    stage("the stability margins")
    margins = {n: stability(s, STABILITY_TIME) for n, s in models.items()}
    stage(f"the ensemble, {ensemble_runs} runs per model")
    ens = ensemble(tuple(MODELS), n=ensemble_runs, values=values) if ensemble_runs > 0 else []
    edge_draws = min(ensemble_runs, KNIFE_EDGE_DRAWS)
    stage(f"the knife edges, {edge_draws} runs per point")
    edges = knife_edges(edge_draws, values) if edge_draws > 0 else None
    wall = time.perf_counter() - t0
    results = StudyResults(
        inputs=values,
        models={n: ModelNumbers.of(r) for n, r in runs.items()},
        car_body_test={e: CarBodyEnd.of(t, CAR_BODY_TEST_LOADS) for e, t in test.items()},
        matching=check_coupler_matching(models[CHECKED_MODEL]),
        joint_map=points,
        calibration=Calibrated(presets.CALIBRATED, calibrated["draws"], calibrated["targets"]),
        prediction=predicted["targets"],
        ensemble=ens,
        knife_edges=edges,
        stability=margins,
        wall_time=wall,
    )
    found = findings(results)
    figs = figures(results, runs, test)
    for name, png in figs.items():
        write_bytes_atomic(out / name, png)
    doc = study_json(results, found)
    write_text_atomic(out / "study.json", json.dumps(doc, indent=1, default=float))
    write_text_atomic(out / "report.html", render(results, found, figs))
    return doc
