"""The reference study's figures, as PNG, from its typed results and the runs' channels
(matplotlib on its file-only backend: ``pip install 'railcrash[report]'``)."""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np

from ..result import Result
from .components import EdgePoint, EndTest, KnifeEdges
from .results import MODELS, StudyResults, multibody

__all__ = ["LATERAL_SCALE", "FIGURE_CAPTIONS", "figures", "pyplot", "wheel_lifts_on_rail"]

LATERAL_SCALE = 20.0
"""Exaggeration of lateral displacements in the plan views."""

FIGURE_CAPTIONS = {
    "coupler_forces.png": "Coupler forces against time, every interface, one panel per model.",
    "wheel_lift.png": "EN 15227 wheel lift of every wheel while it is on its rail, one panel per model; the dashed "
    "line is the 21 mm limit (75 % of the flange height). A derailed wheel is drawn up to its derailment: its "
    "lift on the sleepers after it is not a wheel lift.",
    "plan_view.png": "The train from above at 0.3 s and 0.6 s, car bodies as bars; the lateral axis is magnified "
    f"{LATERAL_SCALE:g} times, the same for every model, so a train in line looks in line.",
    "energy.png": "Kinetic, stored and dissipated energy of the whole train against time, one panel per model.",
    "car_body_test.png": "The quasi-static car-body test of an intermediate car: load on the mounting base against "
    "the end's crush, each end, and which way it deflects.",
    "knife_edges.png": "P(derailment) with its 95 % interval over imperfect trains: against the end gap (Models 3 "
    "and 4; dotted, the calibrated gap) and against Model 4's fourth-stage force (dashed, the car body's plastic "
    "onset). Shaded: the calibration's bounds, at most 0.1 and at least 0.9.",
}
"""What each figure of the report shows (its caption)."""

PLAN_VIEW_TIMES = ((0.3, "tab:blue"), (0.6, "tab:red"))
"""When the plan view shows the train, s, and in which colour."""


def pyplot() -> Any:
    """matplotlib's pyplot on the file-only backend, or an error saying how to install it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - matplotlib comes with the report extra
        raise ImportError("the study report needs matplotlib: pip install 'railcrash[report]'") from e
    return plt


def _png(fig: Any) -> bytes:
    """The figure as PNG, closed (pyplot keeps every open figure)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def wheel_lifts_on_rail(r: Result) -> dict[str, np.ndarray]:
    """Each wheel's lift (m) while it is on its rail, as the summary and the tables count
    it: a derailed wheelset's lift up to its derailment (NaN after), not on the sleepers,
    and at most the flange height it leaves the rail at (a sample between the last step on
    the rail and the one past it is interpolated beyond)."""
    mb = multibody(r)
    until = {w["name"]: math.inf if w["derail_time"] is None else w["derail_time"] for w in mb.summary()["wheelsets"]}
    flange = r.scenario.vehicle.wheel_rail.flange_height
    return {
        wheel: np.where(r.time <= until[w["name"]], np.minimum(r.channels[f"lift:{wheel}"], flange), np.nan)
        for w in mb.wheelsets
        for wheel in w["wheels"]
    }


def figures(results: StudyResults, runs: dict[int, Result], test: dict[str, EndTest]) -> dict[str, bytes]:
    """Every figure of the report by its file name, in the report's order: the models' runs
    over time and from above, the car-body test, and the knife edges when they were run."""
    plt = pyplot()
    figs: dict[str, bytes] = {}

    def per_model(name: str, title: str, ylabel: str, draw: Any) -> None:
        """One panel per model over time, drawn by ``draw(ax, n, run)``."""
        fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True, sharey=True)
        for ax, (n, r) in zip(axes.flat, runs.items()):
            draw(ax, n, r)
            ax.set_title(f"Model {n}: {title or MODELS[n]}")
            ax.set_ylabel(ylabel)
            ax.legend(fontsize=7)
        for ax in axes[1]:
            ax.set_xlabel("time, s")
        fig.tight_layout()
        figs[name] = _png(fig)

    def forces(ax: Any, n: int, r: Result) -> None:
        for c in results.models[n].couplers:
            ax.plot(r.time, r.channels[f"force:{c.name}"] / 1e3, label=c.name)

    def lifts(ax: Any, n: int, r: Result) -> None:
        limit = results.models[n].wheel_lift_limit
        for lift in wheel_lifts_on_rail(r).values():
            ax.plot(r.time, lift * 1e3, lw=0.6, color="0.4")
        ax.axhline(limit * 1e3, color="r", ls="--", label=f"limit {limit * 1e3:.0f} mm")

    def energies(ax: Any, n: int, r: Result) -> None:
        for term in ("kinetic", "stored", "dissipated"):
            ax.plot(r.time, r.channels[f"energy:{term}"] / 1e6, label=term)

    per_model("coupler_forces.png", "", "coupler force, kN", forces)
    per_model("wheel_lift.png", "wheel lift", "lift, mm", lifts)
    per_model("energy.png", "energy", "MJ", energies)
    figs["plan_view.png"] = _plan_view(plt, runs)
    figs["car_body_test.png"] = _car_body_test(plt, test)
    if results.knife_edges is not None:
        figs["knife_edges.png"] = _knife_edges(
            plt, results.knife_edges, results.calibration.values["interfaces.end_gap"]
        )
    return figs


def _plan_view(plt: Any, runs: dict[int, Result]) -> bytes:
    """The train from above, one lateral scale for every model, so that a train in line
    looks in line."""
    fig, axes = plt.subplots(4, 1, figsize=(12, 9), sharex=True, sharey=True)
    for ax, (n, r) in zip(axes, runs.items()):
        s = r.scenario
        length = s.vehicle.car_length
        for t_view, color in PLAN_VIEW_TIMES:
            k = int(np.argmin(np.abs(r.time - t_view)))
            for i, c in enumerate(s.train.cars):
                x = -i * length + r.channels[f"x:{c.name}"][k]
                y = r.channels[f"y:{c.name}"][k] * LATERAL_SCALE
                yaw = r.channels[f"yaw:{c.name}"][k] * LATERAL_SCALE
                dx, dy = 0.5 * (length - 1.0) * math.cos(yaw), 0.5 * (length - 1.0) * math.sin(yaw)
                ax.plot(
                    [x - dx, x + dx],
                    [y - dy, y + dy],
                    color=color,
                    lw=4,
                    alpha=0.7,
                    label=f"{t_view} s" if i == 0 else None,
                )
        ax.set_title(f"Model {n} from above (lateral ×{LATERAL_SCALE:g})")
        ax.set_ylabel(f"lateral ×{LATERAL_SCALE:g}, m")
        ax.legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("x, m")
    fig.tight_layout()
    return _png(fig)


def _car_body_test(plt: Any, test: dict[str, EndTest]) -> bytes:
    """Load against crush, each end of the car-body test."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for end, t in test.items():
        ax.plot(
            t.displacement * 1e3,
            t.force / 1e3,
            label=f"{end} end: max {t.max_load / 1e3:,.0f} kN, deflects {t.deflects_toward}",
        )
    ax.set_xlabel("crush of the end, mm")
    ax.set_ylabel("load, kN")
    ax.set_title("quasi-static car-body test (intermediate car)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def _knife_edges(plt: Any, edges: KnifeEdges, calibrated_gap: float) -> bytes:
    """P(derailment) with its 95 % interval against the end gap (Models 3 and 4; the
    calibrated gap ``calibrated_gap``, m, marked) and against Model 4's fourth-stage force."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4))

    def draw(ax: Any, points: list[EdgePoint], scale: float, label: str) -> None:
        x = np.array([p.value * scale for p in points])
        p = np.array([p.p_derailment for p in points])
        lo = np.array([p.ci95[0] for p in points])
        hi = np.array([p.ci95[1] for p in points])
        ax.errorbar(x, p, yerr=[p - lo, hi - p], marker="o", capsize=3, label=label)

    for m in (3, 4):
        draw(a, [p for p in edges.end_gap if p.model == m], 1e3, f"Model {m}")
    a.axvline(calibrated_gap * 1e3, color="0.5", ls=":", label="calibrated")
    a.set_xlabel("end gap, mm")
    a.set_title("P(derailment) against the end gap")
    draw(b, edges.fourth_stage, 1e-3, "Model 4")
    b.axvline(edges.plastic_onset / 1e3, color="r", ls="--", label="car body's plastic onset")
    b.set_xlabel("fourth-stage force, kN")
    b.set_title("P(derailment) against the fourth-stage force")
    for ax in (a, b):
        ax.axhspan(0.0, 0.1, color="g", alpha=0.08)
        ax.axhspan(0.9, 1.0, color="r", alpha=0.08)
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel(f"P(derailment), {edges.draws} imperfect trains")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)
