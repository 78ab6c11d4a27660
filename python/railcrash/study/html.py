"""The reference study's page, ``report.html``: ``templates/report.html.j2`` rendered with
the typed results, the findings and the figures (embedded, so that the page stands alone),
autoescaped. Needs jinja2: ``pip install 'railcrash[report]'``."""

from __future__ import annotations

import base64
import functools
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import presets
from .calibration import P_HOLDS
from .components import InterfaceMargin, MapPoint, Stability
from .plots import FIGURE_CAPTIONS
from .results import CHECKED_MODEL, MODELS, CarBodyEnd, CouplerNumbers, StudyResults, TargetRow, end_gaps

if TYPE_CHECKING:
    import jinja2

__all__ = ["TEMPLATES", "environment", "render"]

TEMPLATES = Path(__file__).with_name("templates")
"""Where the page's template lives, beside this module."""

STUDY_END_MAX_LOADS = {"front": presets.FRONT_END_MAX, "rear": presets.REAR_END_MAX}
"""The largest loads of the study's quasi-static car-body test, N, by end
(docs/REFERENCE_STUDY.md, "Car body")."""


@functools.cache
def environment() -> jinja2.Environment:
    """The page's template environment, or an error saying how to install jinja2."""
    try:
        import jinja2
    except ImportError as e:  # pragma: no cover - jinja2 comes with the report extra
        raise ImportError("the study report needs jinja2: pip install 'railcrash[report]'") from e
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        autoescape=True,
        trim_blocks=True,
        lstrip_blocks=True,
        undefined=jinja2.StrictUndefined,
    )
    env.filters |= {
        "fmt": format,
        "kN": _kn,
        "mm": _mm,
        "interval": _interval,
        "affixed": _affixed,
        "target_value": _target_value,
        "statistic": _statistic,
        "verdict": _verdict,
    }
    env.globals |= {
        "isinf": math.isinf,
        "folded": _folded,
        "fastest": _fastest,
        "by_name": _by_name,
        "at_cells": _at_cells,
        "joint_map_tables": _joint_map_tables,
    }
    return env


def render(results: StudyResults, findings: list[str], figures: dict[str, bytes]) -> str:
    """The page: the findings, then every table of ``results``, then ``figures`` (PNG by
    file name) with their captions."""
    return (
        environment()
        .get_template("report.html.j2")
        .render(
            r=results,
            findings=findings,
            figures=[(name, base64.b64encode(png).decode()) for name, png in figures.items()],
            captions=FIGURE_CAPTIONS,
            models=MODELS,
            checked_model=CHECKED_MODEL,
            p_holds=P_HOLDS,
            study_onsets=presets.STUDY_ONSETS,
            study_end_max_loads=STUDY_END_MAX_LOADS,
        )
    )


def _kn(force: float) -> str:
    """A force (N) in kN, to the kN: 3,999."""
    return f"{force / 1e3:,.0f}"


def _mm(length: float, digits: int = 1) -> str:
    """A length (m) in mm."""
    return f"{length * 1e3:.{digits}f}"


def _interval(bounds: tuple[float, float], spec: str, scale: float = 1.0) -> str:
    """``lo–hi``, each scaled and formatted with ``spec``."""
    lo, hi = bounds
    return f"{lo * scale:{spec}}–{hi * scale:{spec}}"


def _affixed(names: Any, prefix: str = "", suffix: str = "") -> list[str]:
    """Each of ``names`` between ``prefix`` and ``suffix``: column headers."""
    return [f"{prefix}{n}{suffix}" for n in names]


def _target_value(v: Any) -> str:
    """A target's published value: yes/no, or a length in mm (None: its runs failed)."""
    if v is None:
        return "failed"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{float(v) * 1e3:.1f} mm"


def _statistic(t: TargetRow) -> str:
    """A target's ensemble in a cell: the share of draws (yes/no) or the median and its
    5–95 % band (lengths)."""
    if isinstance(t["target"], bool):
        return f"P = {t['share']:.2f}"
    lo, med, hi = t["band"]
    return f"{med * 1e3:.1f} mm ({lo * 1e3:.1f}–{hi * 1e3:.1f})"


def _verdict(t: TargetRow) -> str:
    if isinstance(t["target"], bool):
        return "holds" if t["holds"] else "does not hold"
    return "inside the band" if t["in_band"] else "outside the band"


def _folded(values: dict[str, float]) -> tuple[dict[str, float], int]:
    """The entries that are not zero to the tables' 0.01 mm, and how many are: the zero
    rows are folded into one line."""
    shown = {k: v for k, v in values.items() if round(v * 1e3, 2) != 0}
    return shown, len(values) - len(shown)


def _fastest(st: Stability) -> InterfaceMargin:
    """The coupler where the fastest growing sideways mode acts most."""
    return max(st.interfaces, key=lambda i: i.growth_rate)


def _by_name(couplers: tuple[CouplerNumbers, ...]) -> dict[str, CouplerNumbers]:
    return {c.name: c for c in couplers}


def _at_cells(end: CarBodyEnd) -> list[str]:
    """A car-body end at each of the report's loads: crush L / R (mm), turn (mrad), hinge
    swing (mm)."""
    return [
        cell
        for s in end.at.values()
        for cell in (
            f"{s['crush_left'] * 1e3:.1f} / {s['crush_right'] * 1e3:.1f}",
            f"{s['turn'] * 1e3:.1f}",
            f"{s['hinge_swing'] * 1e3:.1f}",
        )
    ]


def _joint_map_tables(points: list[MapPoint]) -> tuple[list[str], list[list[list[str]]]]:
    """The joint map's column headers (its end gaps) and one table per model: a row per
    joint spring, a cell per end gap with each seed's largest lateral buckling (mm), S for a
    sawtooth, Dn for n wheelsets derailed, E for a stopped run and K when the coupler
    check's kink load is below the force it must carry."""
    gaps = end_gaps(points)
    ks = sorted({p.joint_stiffness for p in points})
    seeds = sorted({p.seed for p in points}, reverse=True)
    at = {(p.model, p.joint_stiffness, p.end_gap, p.seed): p for p in points}

    def seed_cell(p: MapPoint) -> str:
        if p.error:
            return "E"
        return (
            f"{p.lateral_buckling * 1e3:.0f}" + (" S" if p.sawtooth else "") + (f" D{p.derailed}" if p.derailed else "")
        )

    def cell(n: int, k: float, g: float | None) -> str:
        first = at[(n, k, g, seeds[0])]
        return " | ".join(seed_cell(at[(n, k, g, sd)]) for sd in seeds) + (
            " K" if first.kink_load < first.check_force else ""
        )

    headers = [f"end gap {'never' if g is None else f'{g:g} m'}" for g in gaps]
    tables = [
        [[f"Model {n}", f"{k / 1e6:g}", *(cell(n, k, g) for g in gaps)] for k in ks]
        for n in sorted({p.model for p in points})
    ]
    return headers, tables
