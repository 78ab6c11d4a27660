"""The reference study's findings: sentences written from its typed results alone
(``results.StudyResults``), nothing run here; the study's published values they compare
against are the constants below (docs/REFERENCE_STUDY.md)."""

from __future__ import annotations

import math

from .. import presets
from .calibration import P_HOLDS
from .components import KnifeEdges, MapPoint
from .results import CHECKED_MODEL, ModelNumbers, StudyResults, end_gaps

__all__ = [
    "MODEL_3_BUCKLING_LOAD",
    "MODEL_4_BUCKLING_LOAD",
    "STUDY_ONSET_PITCH_DEG",
    "STUDY_WORST_MODEL",
    "STUDY_DERAILING",
    "STUDY_ON_THE_RAILS",
    "findings",
]

MODEL_3_BUCKLING_LOAD = 4.994e6
"""Model 3's fourth-stage load, N: the design buckling load, at most what the refined
coupler carries compressed straight (docs/REFERENCE_STUDY.md, "The coupler laws compared")."""

MODEL_4_BUCKLING_LOAD = 4.0e6
"""Model 4's fourth-stage load, N: the load at which the car body starts to deform
plastically, as the study chose it (docs/REFERENCE_STUDY.md, "The coupler laws compared")."""

STUDY_ONSET_PITCH_DEG = (
    min(pitch for _, pitch, _ in presets.STUDY_ONSETS.values()),
    max(pitch for _, pitch, _ in presets.STUDY_ONSETS.values()),
)
"""The refined coupler's pitch at buckling onset over the interfaces, lowest and highest,
degrees (docs/REFERENCE_STUDY.md, its onsets in ``presets.STUDY_ONSETS``)."""

STUDY_DERAILING = (2, 3)
"""The models the study found to derail: the three-stage law and the four-stage law at the
design buckling load (docs/REFERENCE_STUDY.md, "What the study found")."""

STUDY_ON_THE_RAILS = (1, 4)
"""The models the study found to stay on the rails (docs/REFERENCE_STUDY.md, "What the
study found")."""

STUDY_WORST_MODEL = 2
"""The model the study found worst, "Model 2 is the worst" (docs/REFERENCE_STUDY.md,
"What the study found"): compared with the other one that derails."""


def findings(results: StudyResults) -> list[str]:
    """Every finding, in the report's order: the calibration and ensemble, the knife edges,
    the models, the joint map and the design recommendation."""
    out = _calibration_findings(results)
    if results.knife_edges is not None:
        out += _knife_edge_findings(results.knife_edges, results.calibration.values["interfaces.end_gap"])
    return out + _model_findings(results) + _map_findings(results.joint_map) + [_recommendation(results)]


def _calibration_findings(results: StudyResults) -> list[str]:
    """The calibration's targets, the predictions and the ensembles."""
    calibrated = results.calibration
    out = []
    fitted = ", ".join(f"{k} = {v:g}" for k, v in calibrated.values.items())
    yes_no = [t for t in calibrated.targets if isinstance(t["target"], bool)]
    failing = [f"{t['preset'].split('-')[-1]}:{t['metric']}" for t in yes_no if not t["holds"]]
    outside = [
        f"{t['preset'].split('-')[-1]}:{t['metric']}"
        for t in calibrated.targets
        if not isinstance(t["target"], bool) and not t["in_band"]
    ]
    out.append(
        f"Calibrated on the study's Models 3 and 4 over {calibrated.draws} imperfect trains each ({fitted}): "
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
    for t in results.prediction:
        if t["metric"] == "cars[M2].derailed":
            n = t["preset"].split("-")[-1]
            words.append(f"Model {n} derails in a share {t['share']:.2f} of {len(t['obtained'])} draws")
    out.append("Predicted, nothing changed: " + "; ".join(words) + ".")
    for e in results.ensemble:
        most = max(e.influence, key=lambda k: abs(e.influence[k])) if e.influence else "none"
        out.append(
            f"Ensemble, Model {e.model}: P(derailment) {e.p_derailment:.2f} (95 % {e.ci95[0]:.2f}–{e.ci95[1]:.2f}, "
            f"{e.runs} runs, {e.failed} failed); M2 lateral buckling median {e.m2_buckling_median * 1e3:.0f} mm "
            f"(90 % {e.m2_buckling_band[0] * 1e3:.0f}–{e.m2_buckling_band[1] * 1e3:.0f} mm); P(sawtooth) "
            f"{e.p_sawtooth:.2f}; most influential input {most}."
        )
    return out


def _knife_edge_findings(edges: KnifeEdges, gap: float) -> list[str]:
    """The two knife edges, against the calibrated end gap ``gap`` (m)."""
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


def _largest_lateral_buckling(m: ModelNumbers) -> float:
    """The largest lateral buckling of any of the model's cars, m."""
    return max(c.lateral_buckling for c in m.cars)


def _model_findings(results: StudyResults) -> list[str]:
    """What the four models' runs, the car-body test and the coupler check show."""
    numbers, matching = results.models, results.matching
    out = []
    derailing = [n for n, m in numbers.items() if m.derailed]
    out.append(
        "Models that derail: "
        + (", ".join(f"Model {n} ({len(numbers[n].derailed)} wheelsets)" for n in derailing) or "none")
        + "."
    )
    saw = [n for n, m in numbers.items() if m.sawtooth["detected"]]
    out.append(
        "Sawtooth buckling: "
        + (", ".join(f"Model {n} (cars {', '.join(numbers[n].sawtooth['cars'])})" for n in saw) or "none")
        + "."
    )
    worst = {n: _largest_lateral_buckling(m) for n, m in numbers.items()}
    out.append(
        "Largest lateral buckling of a car: " + ", ".join(f"Model {n} {v * 1e3:.1f} mm" for n, v in worst.items()) + "."
    )
    other = next(n for n in STUDY_DERAILING if n != STUDY_WORST_MODEL)
    if worst.get(other, 0) > 0 and STUDY_WORST_MODEL in worst:
        out.append(
            f"Model {STUDY_WORST_MODEL} against Model {other}: {worst[STUDY_WORST_MODEL] / worst[other]:.2f}× the "
            f"lateral buckling (the study found Model {STUDY_WORST_MODEL} worse)."
        )
    onsets = [e.plastic_onset for c in matching.couplers for e in c.ends if e.plastic_onset]
    if onsets:
        lo = min(onsets)

        def versus(load: float) -> str:
            return "at" if abs(load - lo) <= 1e-3 * lo else ("above" if load > lo else "below")

        out.append(
            f"The four-stage load of Model 3 ({MODEL_3_BUCKLING_LOAD / 1e3:.0f} kN) is "
            f"{versus(MODEL_3_BUCKLING_LOAD)} the car body's plastic onset ({lo / 1e3:,.0f} kN at the weakest end); "
            f"Model 4's {MODEL_4_BUCKLING_LOAD / 1e3:.0f} kN is {versus(MODEL_4_BUCKLING_LOAD)} it."
        )
    m1 = [c.onset["force"] for c in numbers[1].couplers if c.onset]
    if m1:
        out.append(
            f"Model 1's couplers buckle at {min(m1) / 1e3:,.0f}–{max(m1) / 1e3:,.0f} kN, below the "
            f"{MODEL_3_BUCKLING_LOAD / 1e3:.0f} kN design value."
        )
    kinked = [(c, c.kink, c.check_force) for c in matching.couplers if c.kink is not None and c.check_force is not None]
    if kinked:
        c, k, force = min(kinked, key=lambda ckf: ckf[1].critical_load / ckf[2])
        verdict = "the coupler kinks unless the car bodies meet first" if c.kinks else "the coupler stays straight"
        out.append(
            f"Kink check (Model {CHECKED_MODEL}'s train, {c.name}): a {k.length:g} m coupler whose yaw joints have "
            f"{k.joint_stiffness / 1e6:.3g} MN·m/rad holds straight up to {k.critical_load / 1e3:,.0f} kN with the car "
            f"bodies free to slide and yaw on their bogies ({k.held_load / 1e3:,.0f} kN with them held: 2k/L + k_s·L), "
            f"against the {force / 1e3:,.0f} kN it must carry: {verdict}."
        )
    onset_pitch = [abs(c.onset["pitch_deg"]) for m in numbers.values() for c in m.couplers if c.onset]
    if onset_pitch:
        lo_deg, hi_deg = STUDY_ONSET_PITCH_DEG
        line = (
            f"Coupler pitch at buckling onset: {min(onset_pitch):.2f}–{max(onset_pitch):.2f}° over the models "
            f"(the study's refined coupler: {lo_deg:.2f}–{hi_deg:.2f}°; the pitch joints' spring is calibrated on "
            "Model 1's onset angles)."
        )
        pitch_kinks = [c.pitch_kink for c, _, _ in kinked if c.pitch_kink is not None]
        if pitch_kinks:
            pk = min(pitch_kinks, key=lambda p: p.critical_load)
            line += (
                f" Up and down the coupler kinks above {pk.critical_load / 1e3:,.0f} kN (pitch joints "
                f"{pk.joint_stiffness / 1e6:.3g} MN·m/rad against the bogies' vertical suspensions), so it "
                "pitches until its stop holds it: that, not the car bodies' dive under deceleration, sets the pitch."
            )
        out.append(line)
    end_capacity = min(t.max_load for t in results.car_body_test.values())
    n_max, load = max(
        ((n, max(c.max_interface_load for c in m.couplers)) for n, m in numbers.items()), key=lambda t: t[1]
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
    return out


def _recommendation(results: StudyResults) -> str:
    """The study's design rules, and how the checked train breaks them."""
    matching = results.matching
    return (
        "Design recommendation (the study's rules, checked on these inputs): keep each coupler's actual buckling load "
        "below the load at which the car body starts to deform plastically, and make both sides of every car-body end "
        "equally strong."
        + ("" if matching.ok else " This train breaks them: " + "; ".join(matching.couplers[0].advice) + ".")
    )


def _models(ns: tuple[int, ...]) -> str:
    """ "2 and 3"."""
    return " and ".join(map(str, ns))


def _study_like(points: list[MapPoint], gap: float | None) -> list[float]:
    """The joint springs (N·m/rad) at which, for car bodies meeting at ``gap`` (m; None:
    never) and with every seed sign, the map shows the study's finding: the models that
    derail in the study derail a wheelset of the second car while the others derail none."""
    at = {(p.model, p.joint_stiffness, p.seed): p for p in points if p.end_gap == gap}
    models = STUDY_DERAILING + STUDY_ON_THE_RAILS
    if not set(models) <= {n for n, _, _ in at}:
        return []
    second = presets.CAR_NAMES[1] + "-"
    out = []
    for k in sorted({k for _, k, _ in at}):
        seeds = sorted({sd for n, kk, sd in at if kk == k})
        p = {(n, sd): at[(n, k, sd)] for n in models for sd in seeds}
        if all(
            any(w.startswith(second) for w in p[(n, sd)].derailed_wheelsets) for n in STUDY_DERAILING for sd in seeds
        ) and all(p[(n, sd)].derailed == 0 for n in STUDY_ON_THE_RAILS for sd in seeds):
            out.append(k)
    return out


def _map_findings(points: list[MapPoint]) -> list[str]:
    """What the joint map shows, from its numbers."""
    out = []
    for gap in end_gaps(points):
        mine = [p for p in points if p.end_gap == gap]
        where = "car bodies never meeting" if gap is None else f"car bodies meeting after {gap:g} m"
        study = _study_like(points, gap)
        derailing = sorted({p.model for p in mine if p.derailed})
        split = [
            k
            for k in sorted({p.joint_stiffness for p in mine})
            if len({p.derailed > 0 for p in mine if p.joint_stiffness == k and p.model in STUDY_DERAILING}) > 1
        ]
        line = (
            f"Joint map, {where}: models that derail somewhere: {', '.join(map(str, derailing)) or 'none'}; "
            + (
                f"Models {_models(STUDY_DERAILING)} derail the second car and Models {_models(STUDY_ON_THE_RAILS)} "
                f"nothing, for either seed sign, at joint springs {', '.join(f'{k / 1e6:g}' for k in study)} MN·m/rad"
                if study
                else f"no joint spring gives the study's split (Models {_models(STUDY_DERAILING)} derail, "
                f"{_models(STUDY_ON_THE_RAILS)} do not)"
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
