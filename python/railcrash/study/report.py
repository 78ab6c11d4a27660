"""The reference study, run and reported: ``railcrash study reference --out DIR``.

Runs the study's four coupler models (presets ``reference-model-1`` … ``-4``), the
quasi-static car-body test and the joint map (the models again over the unknowns that
decide the lateral outcome: joint spring, end gap, seed sign), and writes ``DIR/report.html`` (self-contained: the figures are
embedded), the figures as PNG and the numbers as ``DIR/study.json``. The findings are
generated from the numbers; nothing is keyed to a model's name. ``values`` (``--set
PATH=VALUE``) changes fields of every model, e.g. component data that replaces an estimate.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import presets
from .._io import make_dir, write_bytes_atomic, write_text_atomic
from ..run import run
from ..sweep import with_values
from .calibration import P_HOLDS, PREDICTION_METRICS, evaluate
from .components import KnifeEdges, MapPoint, car_body_test, ensemble, joint_map, knife_edges, stability
from .design import check_coupler_matching

__all__ = ["reference_study"]

MODELS = {1: "buckling coupler (emergent)", 2: "three-stage", 3: "four-stage, 4994 kN", 4: "four-stage, 4000 kN"}
LATERAL_SCALE = 20.0
"""Exaggeration of lateral displacements in the plan views."""


def _figure_png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def _pyplot() -> Any:
    """matplotlib's pyplot on the file-only backend, or an error saying how to install it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - matplotlib comes with the plot extra
        raise ImportError("the study report needs matplotlib: pip install 'railcrash[plot]'") from e
    return plt


def _plots(results: dict[int, Any], test: dict[str, Any]) -> dict[str, bytes]:
    plt = _pyplot()
    figs: dict[str, bytes] = {}

    def per_model(name: str, title: str, ylabel: str, draw: Any) -> None:
        """One panel per model over time, drawn by ``draw(ax, result)``."""
        fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True, sharey=True)
        for ax, (n, r) in zip(axes.flat, results.items()):
            draw(ax, r)
            ax.set_title(f"Model {n}: {title or MODELS[n]}")
            ax.set_ylabel(ylabel)
            ax.legend(fontsize=7)
        for ax in axes[1]:
            ax.set_xlabel("time, s")
        fig.tight_layout()
        figs[name] = _figure_png(fig)

    def forces(ax: Any, r: Any) -> None:
        for c in r.couplers:
            ax.plot(r.time, r.channels[f"force:{c['name']}"] / 1e3, label=c["name"])

    def lifts(ax: Any, r: Any) -> None:
        limit = r.summary()["en15227"]["wheel_lift_limit"]
        for lift in wheel_lifts_on_rail(r).values():
            ax.plot(r.time, lift * 1e3, lw=0.6, color="0.4")
        ax.axhline(limit * 1e3, color="r", ls="--", label=f"limit {limit * 1e3:.0f} mm")

    def energies(ax: Any, r: Any) -> None:
        for term in ("kinetic", "stored", "dissipated"):
            ax.plot(r.time, r.channels[f"energy:{term}"] / 1e6, label=term)

    per_model("coupler_forces.png", "", "coupler force, kN", forces)
    per_model("wheel_lift.png", "wheel lift", "lift, mm", lifts)
    per_model("energy.png", "energy", "MJ", energies)
    # The train from above at 0.3 s and 0.6 s.
    # One lateral scale for every model, so that a train in line looks in line.
    fig, axes = plt.subplots(4, 1, figsize=(12, 9), sharex=True, sharey=True)
    for ax, (n, r) in zip(axes, results.items()):
        s = r.scenario
        length = s.vehicle.car_length
        for t_view, color in ((0.3, "tab:blue"), (0.6, "tab:red")):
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
    figs["plan_view.png"] = _figure_png(fig)
    # The car-body test.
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
    figs["car_body_test.png"] = _figure_png(fig)
    return figs


def _model_numbers(r: Any) -> dict[str, Any]:
    sm = r.summary()
    bogies: dict[str, float] = {}
    for w in sm["wheelsets"]:
        bogies[w["frame"]] = max(bogies.get(w["frame"], -1.0), max(w["max_lift"]))
    return {
        "couplers": [
            {
                "name": c["name"],
                "max_force": c["max_force"],
                "max_interface_load": c["max_interface_load"],
                "onset": c["buckling_onset"],
                "pitch_max_deg": math.degrees(c["pitch_max"]),
                "yaw_max_deg": math.degrees(c["yaw_max"]),
            }
            for c in sm["couplers"]
        ],
        "cars": [
            {"name": c["name"], "lateral_buckling": c["lateral_buckling"], "underframe_crush": c["underframe_crush"]}
            for c in sm["cars"]
        ],
        "bogie_lift": bogies,
        "wheelset_lateral": {w["name"]: w["max_lateral"] for w in sm["wheelsets"]},
        "derailed": sm["derailed_wheelsets"],
        "sawtooth": sm["sawtooth"],
        "wheel_lift_limit": sm["en15227"]["wheel_lift_limit"],
        "energy_balance_error": sm["energy"]["balance_error"],
    }


def _findings(numbers: dict[int, Any], matching: Any, points: list[MapPoint], end_capacity: float) -> list[str]:
    out = []
    derailing = [n for n, m in numbers.items() if m["derailed"]]
    out.append(
        "Models that derail: "
        + (", ".join(f"Model {n} ({len(numbers[n]['derailed'])} wheelsets)" for n in derailing) or "none")
        + "."
    )
    saw = [n for n, m in numbers.items() if m["sawtooth"]["detected"]]
    out.append(
        "Sawtooth buckling: "
        + (", ".join(f"Model {n} (cars {', '.join(numbers[n]['sawtooth']['cars'])})" for n in saw) or "none")
        + "."
    )
    worst = {n: max(c["lateral_buckling"] for c in m["cars"]) for n, m in numbers.items()}
    out.append(
        "Largest lateral buckling of a car: " + ", ".join(f"Model {n} {v * 1e3:.1f} mm" for n, v in worst.items()) + "."
    )
    if worst.get(3, 0) > 0 and 2 in worst:
        out.append(
            f"Model 2 against Model 3: {worst[2] / worst[3]:.2f}× the lateral buckling (the study found Model 2 worse)."
        )
    onsets = [e.plastic_onset for c in matching.couplers for e in c.ends if e.plastic_onset]
    if onsets:
        lo = min(onsets)

        def versus(load: float) -> str:
            return "at" if abs(load - lo) <= 1e-3 * lo else ("above" if load > lo else "below")

        out.append(
            f"The four-stage load of Model 3 (4994 kN) is {versus(4.994e6)} the car body's plastic onset "
            f"({lo / 1e3:,.0f} kN at the weakest end); Model 4's 4000 kN is {versus(4.0e6)} it."
        )
    m1 = [c["onset"]["force"] for c in numbers[1]["couplers"] if c["onset"]]
    if m1:
        out.append(
            f"Model 1's couplers buckle at {min(m1) / 1e3:,.0f}–{max(m1) / 1e3:,.0f} kN, below the 4994 kN design value."
        )
    kinked = [c for c in matching.couplers if c.kink is not None and c.check_force is not None]
    if kinked:
        c = min(kinked, key=lambda c: c.kink.critical_load / c.check_force)
        k = c.kink
        verdict = "the coupler kinks unless the car bodies meet first" if c.kinks else "the coupler stays straight"
        out.append(
            f"Kink check (Model 3's train, {c.name}): a {k.length:g} m coupler whose yaw joints have "
            f"{k.joint_stiffness / 1e6:.3g} MN·m/rad holds straight up to {k.critical_load / 1e3:,.0f} kN with the car "
            f"bodies free to slide and yaw on their bogies ({k.held_load / 1e3:,.0f} kN with them held: 2k/L + k_s·L), "
            f"against the {c.check_force / 1e3:,.0f} kN it must carry: {verdict}."
        )
    onset_pitch = [abs(c["onset"]["pitch_deg"]) for m in numbers.values() for c in m["couplers"] if c["onset"]]
    if onset_pitch:
        line = (
            f"Coupler pitch at buckling onset: {min(onset_pitch):.2f}–{max(onset_pitch):.2f}° over the models "
            "(the study's refined coupler: 0.79–1.84°; the pitch joints' spring is calibrated on Model 1's onset "
            "angles)."
        )
        pk = [c for c in kinked if c.pitch_kink is not None]
        if pk:
            c = min(pk, key=lambda c: c.pitch_kink.critical_load)
            line += (
                f" Up and down the coupler kinks above {c.pitch_kink.critical_load / 1e3:,.0f} kN (pitch joints "
                f"{c.pitch_kink.joint_stiffness / 1e6:.3g} MN·m/rad against the bogies' vertical suspensions), so it "
                "pitches until its stop holds it: that, not the car bodies' dive under deceleration, sets the pitch."
            )
        out.append(line)
    n_max, load = max(
        ((n, max(c["max_interface_load"] for c in m["couplers"])) for n, m in numbers.items()), key=lambda t: t[1]
    )
    if load > 1.001 * end_capacity:
        out.append(
            f"Interface load: once the car bodies meet, an interface carries up to {load / 1e3:,.0f} kN (Model {n_max}, "
            f"coupler and car-body contact together), more than the {end_capacity / 1e3:,.0f} kN the car-body test's weaker "
            "end carries: the contact (interfaces[].end_contact, an estimate like its gap) is a load path beside the end "
            "structures, not through them."
        )
    else:
        out.append(
            f"Interface load: at most {load / 1e3:,.0f} kN (Model {n_max}), within the {end_capacity / 1e3:,.0f} kN "
            "the car-body test's weaker end carries."
        )
    out.extend(_map_findings(points))
    out.append(
        "Design recommendation (the study's rules, checked on these inputs): keep each coupler's actual buckling load "
        "below the load at which the car body starts to deform plastically, and make both sides of every car-body end "
        "equally strong."
        + ("" if matching.ok else " This train breaks them: " + "; ".join(matching.couplers[0].advice) + ".")
    )
    return out


def wheel_lifts_on_rail(r: Any) -> dict[str, np.ndarray]:
    """Each wheel's lift (m) while it is on its rail, as the summary and the tables count
    it: a derailed wheelset's lift up to its derailment (NaN after), not on the sleepers,
    and at most the flange height it leaves the rail at (a sample between the last step on
    the rail and the one past it is interpolated beyond)."""
    sm = r.summary()
    derailed = {w["name"]: w["derail_time"] for w in sm["wheelsets"] if w["derailed"]}
    flange = r.scenario.vehicle.wheel_rail.flange_height
    out = {}
    for k, a in r.channels.items():
        if k.startswith("lift:"):
            wheel = k.removeprefix("lift:")
            until = derailed.get(wheel.rsplit(".", 1)[0], math.inf)
            out[wheel] = np.where(r.time <= until, np.minimum(a, flange), np.nan)
    return out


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

KNIFE_EDGE_DRAWS = 24
"""Imperfect trains per point of the knife edges (fewer when the ensemble has fewer)."""

STABILITY_TIME = 0.35
"""When the report linearises each model, s: the couplers have reached their buckling loads
and M2's car bodies have not met (the interval the sawtooth grows in)."""


def _knife_edge_png(edges: KnifeEdges) -> bytes:
    """P(derailment) with its 95 % interval against the end gap (Models 3 and 4) and
    against Model 4's fourth-stage force."""
    fig, (a, b) = _pyplot().subplots(1, 2, figsize=(12, 4))

    def draw(ax: Any, points: list[Any], scale: float, label: str) -> None:
        x = np.array([p.value * scale for p in points])
        p = np.array([p.p_derailment for p in points])
        lo = np.array([p.ci95[0] for p in points])
        hi = np.array([p.ci95[1] for p in points])
        ax.errorbar(x, p, yerr=[p - lo, hi - p], marker="o", capsize=3, label=label)

    for m in (3, 4):
        draw(a, [p for p in edges.end_gap if p.model == m], 1e3, f"Model {m}")
    a.axvline(presets.CALIBRATED["interfaces.end_gap"] * 1e3, color="0.5", ls=":", label="calibrated")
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
    return _figure_png(fig)


def _knife_edge_findings(edges: KnifeEdges) -> list[str]:
    gap = presets.CALIBRATED["interfaces.end_gap"]
    m4 = sorted((p for p in edges.end_gap if p.model == 4), key=lambda p: p.value)
    first = next((p for p in m4 if p.p_derailment > 0.1), None)
    window = (
        "no scanned end gap keeps Model 4 on the rails while Model 3 derails"
        if edges.gap_window is None
        else f"Model 3 derails (P ≥ 0.9) and Model 4 does not (P ≤ 0.1) for end gaps of "
        f"{edges.gap_window[0] * 1e3:.0f}–{edges.gap_window[1] * 1e3:.0f} mm"
    )
    edge = (
        ""
        if first is None
        else f"; at {first.value * 1e3:.0f} mm Model 4 derails in {first.p_derailment:.2f} of the draws, "
        f"{(first.value - gap) * 1e3:+.0f} mm from the calibrated {gap * 1e3:.0f} mm"
    )
    out = [f"Knife edge, end gap ({edges.draws} imperfect trains per point): {window}{edge}."]
    over = sorted(edges.fourth_stage, key=lambda p: p.value)
    onset = edges.plastic_onset
    at = min(over, key=lambda p: abs(p.value - onset))
    above = next((p for p in over if p.value > onset), None)
    if edges.safe_force is None:
        rule = "Model 4 derails in more than 0.1 of the draws at every scanned fourth-stage force"
        verdict = "below the scan's lowest force"
    elif edges.safe_force >= onset:
        rule = f"Model 4 stays on the rails (P ≤ 0.1) with its fourth stage up to the car body's plastic onset of {onset / 1e3:,.0f} kN"
        verdict = "at most at the onset, not above it"
    else:
        below = 1.0 - edges.safe_force / onset
        rule = (
            f"Model 4 stays on the rails (P ≤ 0.1) with its fourth stage up to {edges.safe_force / 1e3:,.0f} kN, "
            f"{below * 100:.1f} % below the car body's plastic onset of {onset / 1e3:,.0f} kN"
        )
        verdict = f"at least {below * 100:.1f} % below it"
    out.append(
        f"Knife edge, fourth-stage force: {rule}; at the onset P = {at.p_derailment:.2f}"
        + (
            ""
            if above is None
            else f", at {above.value / 1e3:,.0f} kN ({(above.value / onset - 1) * 100:+.1f} %) P = {above.p_derailment:.2f}"
        )
        + f". The study's rule keeps the buckling load below the onset; the model says {verdict}."
    )
    return out


def _knife_edge_html(edges: KnifeEdges) -> list[str]:
    rows = [
        [
            f"end gap {p.value * 1e3:.0f} mm",
            f"Model {p.model}",
            f"{p.p_derailment:.2f}",
            f"{p.ci95[0]:.2f}–{p.ci95[1]:.2f}",
        ]
        for p in edges.end_gap
    ] + [
        [
            f"fourth stage {p.value / 1e3:,.0f} kN",
            "Model 4",
            f"{p.p_derailment:.2f}",
            f"{p.ci95[0]:.2f}–{p.ci95[1]:.2f}",
        ]
        for p in edges.fourth_stage
    ]
    return [
        "<h2>Knife edges</h2>",
        f"<p>P(derailment) over {edges.draws} imperfect trains per point (the same draws everywhere), against the "
        "end gap around where the car bodies' closing meets the buckling mode, and against Model 4's fourth-stage "
        f"force around the car body's plastic onset ({edges.plastic_onset / 1e3:,.0f} kN).</p>",
        _table(["input", "model", "P(derailment)", "95 % interval"], rows),
    ]


def _value(v: Any) -> str:
    if v is None:
        return "failed"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{float(v) * 1e3:.1f} mm"


def _statistic(t: dict[str, Any]) -> str:
    """A target's ensemble in a cell: the share of draws (yes/no) or the median and its
    5–95 % band (lengths)."""
    if isinstance(t["target"], bool):
        return f"P = {t['share']:.2f}"
    lo, med, hi = t["band"]
    return f"{med * 1e3:.1f} mm ({lo * 1e3:.1f}–{hi * 1e3:.1f})"


def _verdict(t: dict[str, Any]) -> str:
    if isinstance(t["target"], bool):
        return "holds" if t["holds"] else "does not hold"
    return "inside the band" if t["in_band"] else "outside the band"


def _calibration_findings(calibrated: dict[str, Any], predicted: dict[str, Any], ens: list[Any]) -> list[str]:
    out = []
    fitted = ", ".join(f"{k} = {v:g}" for k, v in presets.CALIBRATED.items())
    yes_no = [t for t in calibrated["targets"] if isinstance(t["target"], bool)]
    failing = [f"{t['preset'].split('-')[-1]}:{t['metric']}" for t in yes_no if not t["holds"]]
    outside = [
        f"{t['preset'].split('-')[-1]}:{t['metric']}"
        for t in calibrated["targets"]
        if not isinstance(t["target"], bool) and not t["in_band"]
    ]
    out.append(
        f"Calibrated on the study's Models 3 and 4 over {calibrated['draws']} imperfect trains each ({fitted}): "
        + (
            f"every yes/no target holds (a share of at least {P_HOLDS:g} of the draws agreeing)"
            if not failing
            else "not every yes/no target holds: " + ", ".join(failing)
        )
        + "; "
        + (
            "every published length lies inside its ensemble's 5–95 % band"
            if not outside
            else "outside its 5–95 % band: " + ", ".join(outside)
        )
        + "."
    )
    words = []
    for t in predicted["targets"]:
        if t["metric"] == "cars[M2].derailed":
            n = t["preset"].split("-")[-1]
            words.append(f"Model {n} derails in a share {t['share']:.2f} of {len(t['obtained'])} draws")
    out.append("Predicted, nothing changed: " + "; ".join(words) + ".")
    for e in ens:
        most = max(e.influence, key=lambda k: abs(e.influence[k])) if e.influence else "none"
        out.append(
            f"Ensemble, Model {e.model}: P(derailment) {e.p_derailment:.2f} (95 % {e.ci95[0]:.2f}–{e.ci95[1]:.2f}, "
            f"{e.runs} runs, {e.failed} failed); M2 lateral buckling median {e.m2_buckling_median * 1e3:.0f} mm "
            f"(90 % {e.m2_buckling_band[0] * 1e3:.0f}–{e.m2_buckling_band[1] * 1e3:.0f} mm); P(sawtooth) "
            f"{e.p_sawtooth:.2f}; most influential input {most}."
        )
    return out


def _calibration_html(
    calibrated: dict[str, Any], predicted: dict[str, Any], ens: list[Any], margins: dict[int, Any], matching: Any
) -> list[str]:
    parts = [
        "<h2>Calibration and prediction</h2>",
        "<p><b>Calibrated</b>: fitted to the study's Models 3 and 4 by <code>railcrash calibrate</code>, the only "
        "inputs fitted being "
        + ", ".join(f"<code>{html.escape(k)}</code> = {v:g}" for k, v in presets.CALIBRATED.items())
        + f" (SI). Every row is a statistic of {calibrated['draws']} imperfect trains (every car's wheelsets within "
        "their flangeway play, the weak side's strength: docs/imperfections.md), the same draws for every model: a "
        f"yes/no target holds when at least {P_HOLDS:g} of the draws agree with the study; a length's row gives "
        "the draws' median and 5–95 % band, and its residual is the root mean square over the draws of "
        "log(obtained/target).</p>",
    ]
    parts.append(
        _table(
            ["calibrated", "target", "ensemble", "verdict", "residual", "source"],
            [
                [
                    f"{t['preset']} {t['metric']}",
                    _value(t["target"]),
                    _statistic(t),
                    _verdict(t),
                    f"{t['residual']:.3f}",
                    t["source"],
                ]
                for t in calibrated["targets"]
            ],
        )
    )
    parts.append(
        "<p>Not modelled: the vertical deformation of M2's underframe floor against its side beam (84 / 50 mm "
        "in the study): railcrash's car bodies are rigid.</p>"
    )
    parts.append(
        "<p><b>Predicted</b>: Models 1 and 2 with nothing changed, over the same draws; the study's words for "
        "them are the test.</p>"
    )
    parts.append(
        _table(
            ["predicted", "ensemble"],
            [[f"{t['preset']} {t['metric']}", _statistic(t)] for t in predicted["targets"]],
        )
    )
    if ens:
        parts.append(
            "<p><b>Ensemble</b>: each model over imperfect trains (<code>railcrash.study.Uncertainty</code>: every "
            "car's wheelsets within their flangeway play, the weak side's strength; docs/imperfections.md). The "
            "sawtooth verdict's 50 mm threshold (<code>criteria.buckled_offset</code>) sits on Model 4's 51 mm "
            "target, so it is given as a probability.</p>"
        )
        parts.append(
            _table(
                [
                    "model",
                    "runs",
                    "failed",
                    "P(derailment)",
                    "95 % interval",
                    "M2 buckling median mm",
                    "90 % band mm",
                    "P(sawtooth)",
                ]
                + [f"ρ {k}" for k in ens[0].influence],
                [
                    [
                        e.model,
                        e.runs,
                        e.failed,
                        f"{e.p_derailment:.2f}",
                        f"{e.ci95[0]:.2f}–{e.ci95[1]:.2f}",
                        f"{e.m2_buckling_median * 1e3:.0f}",
                        f"{e.m2_buckling_band[0] * 1e3:.0f}–{e.m2_buckling_band[1] * 1e3:.0f}",
                        f"{e.p_sawtooth:.2f}",
                    ]
                    + [f"{v:+.2f}" for v in e.influence.values()]
                    for e in ens
                ],
            )
        )
    rows = [
        [
            c.name,
            f"{c.check_force / 1e3:,.0f}",
            f"{c.kink.critical_load / 1e3:,.0f}",
            f"{c.kink.critical_load / c.check_force:.2f}",
            f"{c.pitch_kink.critical_load / 1e3:,.0f}",
        ]
        for c in matching.couplers
        if c.kink is not None and c.check_force
    ]
    if rows:
        parts.append(
            "<p><b>Static stability margins</b> (Model 3's train; two neighbouring cars, "
            "<code>railcrash.study.design.kink_check</code>): the coupler's kink load against the force it must carry. "
            "A margin below 1: the bar kinks unless the car bodies meet first.</p>"
        )
        parts.append(
            _table(["coupler", "force kN", "kink load sideways kN", "margin", "kink load up and down kN"], rows)
        )
    if margins:
        parts.append(
            f"<p><b>Linearised stability at {STABILITY_TIME:g} s</b> (<code>railcrash.study.stability</code>: the "
            "train's tangent stiffness and damping from its own force elements, the growing modes with their "
            "modal damping). Per model, the fastest growing sideways mode of the car bodies (the sawtooth) and "
            "the coupler where it acts most.</p>"
        )
        rows = []
        for n, st in margins.items():
            i = max(st.interfaces, key=lambda x: x.growth_rate)
            rows.append(
                [
                    n,
                    f"{st.sawtooth_rate:.1f}",
                    f"{st.vertical_rate:.0f}",
                    i.name,
                    f"{i.force / 1e3:,.0f}",
                    f"{i.kink_load / 1e3:,.0f}",
                    f"{i.margin:.2f}",
                    f"{i.growth_rate:.1f}",
                    "–" if math.isinf(i.time_to_stop) else f"{i.time_to_stop:.3f}",
                ]
            )
        parts.append(
            _table(
                [
                    "model",
                    "sawtooth λ 1/s",
                    "vertical λ 1/s",
                    "coupler",
                    "force kN",
                    "kink load kN",
                    "margin",
                    "λ there 1/s",
                    "1 mm to the lateral stop s",
                ],
                rows,
            )
        )
    return parts


def _study_beside(numbers: dict[int, Any], test: dict[str, Any]) -> list[str]:
    """The study's published numbers beside railcrash's, row by row."""
    rows = []
    m1 = {c["name"]: c for c in numbers[1]["couplers"]}
    for name, (load, pitch, yaw) in presets.STUDY_ONSETS.items():
        c = m1.get(name)
        got = c and c["onset"]
        rows.append(
            [
                f"Model 1 {name} buckling onset (its pitch calibrated: the pitch joints' spring)",
                f"{load / 1e3:,.0f} kN at {pitch:.2f}° pitch" + (f", {yaw:.1f}° yaw" if yaw else ""),
                "no onset"
                if not got
                else f"{got['force'] / 1e3:,.0f} kN at {abs(got['pitch_deg']):.2f}° pitch, "
                f"{abs(got['yaw_deg']):.2f}° yaw",
            ]
        )
    worst = max(m1.values(), key=lambda c: c["max_force"])
    rows.append(
        [
            "Model 1 largest coupler force",
            "3,803 kN (M1-M2's actual buckling load)",
            f"{worst['max_force'] / 1e3:,.0f} kN ({worst['name']})",
        ]
    )
    for end, study in (("front", 8246e3), ("rear", 7643e3)):
        if end in test:
            rows.append(
                [
                    f"car-body test, {end} end's largest load",
                    f"{study / 1e3:,.0f} kN",
                    f"{test[end].max_load / 1e3:,.0f} kN (calibrated to it)",
                ]
            )
    return [
        "<p><b>The study's published numbers beside railcrash's</b> (docs/REFERENCE_STUDY.md; the calibration's "
        "targets are in the table above).</p>",
        _table(["quantity", "the study", "railcrash"], rows),
    ]


def _gap(g: float | None) -> str:
    return "never" if g is None else f"{g:g} m"


def _study_like(points: list[MapPoint], gap: float | None) -> list[float]:
    """The joint springs at which, for car bodies meeting at ``gap`` and with both seed
    signs, the map shows the study's finding: Models 2 and 3 derail a wheelset of the
    second car while Models 1 and 4 derail none."""
    at = {(p.model, p.joint_stiffness, p.seed): p for p in points if p.end_gap == gap}
    if not {1, 2, 3, 4} <= {n for n, _, _ in at}:
        return []
    second = presets.CAR_NAMES[1] + "-"
    out = []
    for k in sorted({k for _, k, _ in at}):
        seeds = sorted({sd for n, kk, sd in at if kk == k})
        p = {(n, sd): at[(n, k, sd)] for n in (1, 2, 3, 4) for sd in seeds}
        if all(
            any(w.startswith(second) for w in p[(n, sd)].derailed_wheelsets) for n in (2, 3) for sd in seeds
        ) and all(p[(n, sd)].derailed == 0 for n in (1, 4) for sd in seeds):
            out.append(k)
    return out


def _map_findings(points: list[MapPoint]) -> list[str]:
    """What the joint map shows, from its numbers."""
    if not points:
        return []
    out = []
    for gap in sorted({p.end_gap for p in points}, key=lambda g: math.inf if g is None else g):
        mine = [p for p in points if p.end_gap == gap]
        where = "car bodies never meeting" if gap is None else f"car bodies meeting after {gap:g} m"
        study = _study_like(points, gap)
        derailing = sorted({p.model for p in mine if p.derailed})
        split = [
            k
            for k in sorted({p.joint_stiffness for p in mine})
            if len({p.derailed > 0 for p in mine if p.joint_stiffness == k and p.model in (2, 3)}) > 1
        ]
        line = (
            f"Joint map, {where}: models that derail somewhere: {', '.join(map(str, derailing)) or 'none'}; "
            + (
                f"Models 2 and 3 derail the second car and Models 1 and 4 nothing, for either seed sign, at joint "
                f"springs {', '.join(f'{k / 1e6:g}' for k in study)} MN·m/rad"
                if study
                else "no joint spring gives the study's split (Models 2 and 3 derail, 1 and 4 do not)"
            )
            + (
                f"; the outcome depends on the seed at {', '.join(f'{k / 1e6:g}' for k in split)} MN·m/rad"
                if split
                else ""
            )
            + f". Largest Y/Q {max((p.max_y_over_q for p in mine if not p.error), default=math.nan):.2f}, wheel "
            f"lift {max((p.max_wheel_lift for p in mine if not p.error), default=math.nan) * 1e3:.0f} mm"
            + (
                # The first message whole, to its first clause: a cut one reads as a typo.
                f"; {sum(1 for p in mine if p.error)} runs failed ({next(p.error for p in mine if p.error)})"
                if any(p.error for p in mine)
                else ""
            )
            + (
                f"; {sum(1 for p in mine if p.outcome)} runs ended early as an outcome, their results up to then "
                f"({next(p.outcome for p in mine if p.outcome).split(';')[0]})"
                if any(p.outcome for p in mine)
                else ""
            )
            + "."
        )
        out.append(line)
    return out


def _map_tables(points: list[MapPoint]) -> list[str]:
    parts = []
    gaps = sorted({p.end_gap for p in points}, key=lambda g: math.inf if g is None else g)
    ks = sorted({p.joint_stiffness for p in points})
    seeds = sorted({p.seed for p in points}, reverse=True)
    at = {(p.model, p.joint_stiffness, p.end_gap, p.seed): p for p in points}
    for n in sorted({p.model for p in points}):
        rows = []
        for k in ks:
            row = [f"Model {n}", f"{k / 1e6:g}"]
            for g in gaps:
                cell = []
                for sd in seeds:
                    p = at[(n, k, g, sd)]
                    if p.error:
                        cell.append("E")
                        continue
                    cell.append(
                        f"{p.lateral_buckling * 1e3:.0f}"
                        + (" S" if p.sawtooth else "")
                        + (f" D{p.derailed}" if p.derailed else "")
                    )
                row.append(
                    " | ".join(cell)
                    + (" K" if at[(n, k, g, seeds[0])].kink_load < at[(n, k, g, seeds[0])].check_force else "")
                )
            rows.append(row)
        parts.append(_table(["model", "yaw joint MN·m/rad"] + [f"end gap {_gap(g)}" for g in gaps], rows))
    return parts


def _at_cells(a: dict[str, float]) -> list[str]:
    return [
        f"{a['crush_left'] * 1e3:.1f} / {a['crush_right'] * 1e3:.1f}",
        f"{a['turn'] * 1e3:.1f}",
        f"{a['hinge_swing'] * 1e3:.1f}",
    ]


def _table(headers: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _html(
    numbers: dict[int, Any],
    test: dict[str, Any],
    findings: list[str],
    figs: dict[str, bytes],
    matching: Any,
    points: list[MapPoint],
    wall: float,
    values: dict[str, float],
    calibration: tuple[dict[str, Any], dict[str, Any], list[Any], dict[int, Any]] | None = None,
    edges: KnifeEdges | None = None,
) -> str:
    changed = (
        "the presets' documented estimates"
        if not values
        else "the presets with " + ", ".join(f"{html.escape(k)} = {v:g}" for k, v in values.items())
    )
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>railcrash: reference study</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse;margin:8px 0}"
        "td,th{border:1px solid #bbb;padding:2px 6px;font-size:12px;text-align:right}th{background:#eee}</style></head><body>",
        "<h1>Reference study: coupler models of an 8-car EMU into a rigid wall at 25 km/h</h1>",
        f"<p>Multibody model, 0.6 s per model; the four models, the car-body test and the {len(points)} runs of the "
        f"joint map took {wall:.2f} s. Inputs: {changed} (SI units).</p>",
        "<h2>Findings</h2><ul>" + "".join(f"<li>{html.escape(f)}</li>" for f in findings) + "</ul>",
    ]
    if calibration is not None:
        parts.extend(_calibration_html(*calibration, matching))
        if edges is not None:
            parts.extend(_knife_edge_html(edges))
        parts.extend(_study_beside(numbers, test))
    for n, m in numbers.items():
        parts.append(f"<h2>Model {n}: {MODELS[n]}</h2>")
        parts.append(
            _table(
                [
                    "coupler",
                    "peak force kN",
                    "interface load kN",
                    "onset force kN",
                    "pitch at onset °",
                    "yaw at onset °",
                ],
                [
                    [
                        c["name"],
                        f"{c['max_force'] / 1e3:,.0f}",
                        f"{c['max_interface_load'] / 1e3:,.0f}",
                        "-" if not c["onset"] else f"{c['onset']['force'] / 1e3:,.0f}",
                        "-" if not c["onset"] else f"{c['onset']['pitch_deg']:.2f}",
                        "-" if not c["onset"] else f"{c['onset']['yaw_deg']:.2f}",
                    ]
                    for c in m["couplers"]
                ],
            )
        )
        parts.append(
            _table(
                ["car", "lateral buckling mm", "front crush L/R mm", "rear crush L/R mm", "vertical F/R mm"],
                [
                    [
                        c["name"],
                        f"{c['lateral_buckling'] * 1e3:.1f}",
                        f"{c['underframe_crush']['front_left'] * 1e3:.1f} / {c['underframe_crush']['front_right'] * 1e3:.1f}",
                        f"{c['underframe_crush']['rear_left'] * 1e3:.1f} / {c['underframe_crush']['rear_right'] * 1e3:.1f}",
                        f"{c['underframe_crush']['front_vertical'] * 1e3:.1f} / {c['underframe_crush']['rear_vertical'] * 1e3:.1f}",
                    ]
                    for c in m["cars"]
                ],
            )
        )
        limit = m["wheel_lift_limit"]
        # Rows that are all zero to the table's precision are folded into one line.
        lifts = {b: v for b, v in m["bogie_lift"].items() if round(v * 1e3, 2) != 0}
        rows = [[b, f"{v * 1e3:.2f}", "exceeded" if v > limit else "within"] for b, v in lifts.items()]
        if len(lifts) < len(m["bogie_lift"]):
            rows.append([f"{len(m['bogie_lift']) - len(lifts)} other bogies", "0.00", "within"])
        parts.append(_table(["bogie", "largest wheel lift mm", f"limit {limit * 1e3:.0f} mm"], rows))
        lat = {w: v for w, v in m["wheelset_lateral"].items() if round(v * 1e3, 2) != 0}
        rows = [[w, f"{v * 1e3:.2f}"] for w, v in lat.items()]
        if len(lat) < len(m["wheelset_lateral"]):
            rows.append([f"{len(m['wheelset_lateral']) - len(lat)} other wheelsets", "0.00"])
        parts.append(_table(["wheelset", "largest lateral mm"], rows))
        parts.append(
            f"<p>Derailed wheelsets: {html.escape(', '.join(m['derailed']) or 'none')}. "
            f"Sawtooth: {'yes' if m['sawtooth']['detected'] else 'no'}. "
            f"Energy balance error {m['energy_balance_error'] * 100:.4f} %.</p>"
        )
    parts.append("<h2>Car-body test</h2>")
    loads = (4.0e6, 4.994e6)
    parts.append(
        _table(
            ["end", "maximum load kN", "deflects toward"]
            + [f"{h} at {f / 1e3:,.0f} kN" for f in loads for h in ("crush L/R mm", "turn mrad", "hinge swing mm")],
            [
                [e, f"{t.max_load / 1e3:,.0f}", t.deflects_toward] + [v for f in loads for v in _at_cells(t.at(f))]
                for e, t in test.items()
            ],
        )
    )
    parts.append(
        "<h2>Joint map</h2><p>Two unknowns decide the lateral outcome: the coupler joints' yaw spring k (a coupler "
        "of length L under compression P kinks between its joints once P passes 2k/L plus what the car ends' "
        "suspensions add) and the free gap at which neighbouring car bodies meet (their end faces then hold the ends "
        "together sideways). Each cell: largest lateral buckling of a car, mm, for a +1 mm and a −1 mm seed on the "
        "second car; S: sawtooth; Dn: n wheelsets derailed; E: the run stopped (its reason is in the findings); K: the coupler check's kink load is below the force "
        "it must carry. The presets use the calibrated joint spring and gap (presets.CALIBRATED).</p>"
    )
    parts.extend(_map_tables(points))
    parts.append("<h2>Coupler matching</h2><pre>" + html.escape(str(matching)) + "</pre>")
    parts.append("<h2>Figures</h2>")
    for name, png in figs.items():
        data = base64.b64encode(png).decode()
        caption = FIGURE_CAPTIONS.get(name, "")
        parts.append(
            f"<h3>{html.escape(name)}</h3><img style='max-width:100%' src='data:image/png;base64,{data}'>"
            f"<p><i>{html.escape(caption)}</i></p>"
        )
    parts.append("</body></html>")
    return "\n".join(parts)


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
    results = {n: run(s) for n, s in models.items()}
    stage("the car-body test")
    test = car_body_test(models[3])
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
    numbers = {n: _model_numbers(r) for n, r in results.items()}
    matching = check_coupler_matching(models[3])
    findings = _findings(numbers, matching, points, min(t.max_load for t in test.values()))
    findings[:0] = _calibration_findings(calibrated, predicted, ens) + (
        _knife_edge_findings(edges) if edges is not None else []
    )
    figs = _plots(results, test)
    if edges is not None:
        figs["knife_edges.png"] = _knife_edge_png(edges)
    for name, png in figs.items():
        write_bytes_atomic(out / name, png)
    doc = {
        "inputs": values,
        "models": {str(n): m for n, m in numbers.items()},
        "car_body_test": {
            e: {
                "max_load": t.max_load,
                "deflects_toward": t.deflects_toward,
                "at_4000_kN": t.at(4.0e6),
                "at_4994_kN": t.at(4.994e6),
            }
            for e, t in test.items()
        },
        "matching": matching.as_dict(),
        "joint_map": [p.as_dict() for p in points],
        "calibration": {"values": presets.CALIBRATED, "targets": calibrated["targets"]},
        "prediction": predicted["targets"],
        "ensemble": [e.as_dict() for e in ens],
        "knife_edges": None if edges is None else edges.as_dict(),
        "stability": {str(n): m.as_dict() for n, m in margins.items()},
        "findings": findings,
        "wall_time": wall,
    }
    write_text_atomic(out / "study.json", json.dumps(doc, indent=1, default=float))
    write_text_atomic(
        out / "report.html",
        _html(
            numbers, test, findings, figs, matching, points, wall, values, (calibrated, predicted, ens, margins), edges
        ),
    )
    return doc
