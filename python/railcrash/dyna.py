"""LS-DYNA keyword interoperability: laws out as ``*DEFINE_CURVE`` cards and a
``*MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM`` (*MAT_119) card, curves in from ``.k`` files
and CSV tables.

The keyword format is fixed-width: 10-character fields on parameter cards, 20-character
fields on curve-point cards, ``$`` comment lines, ``*KEYWORD`` first and ``*END`` last.
Reading also accepts free (comma-separated) format. Units are stated in the deck's header:
``SI`` (m, s, kg, N) or ``mm-ms-kg-kN`` (mm, ms, kg, kN; stiffness in kN/mm).

Only the axial (r) direction of *MAT_119 is used: a railcrash law acts along one axis.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._io import read_text
from .errors import ScenarioError
from .laws import (
    AxialLaw,
    BumpStop,
    Crush,
    CurveUnloading,
    ElasticUnloading,
    PiecewiseLinear,
    QuadraticUnloading,
    SpringDamper,
    StagedCoupler,
    StiffnessUnloading,
)

__all__ = [
    "UNITS",
    "law_to_dyna",
    "laws_to_dyna",
    "read_curves",
    "curve_from_dyna",
    "curve_from_csv",
    "parse_keyword_file",
]

UNITS: dict[str, tuple[float, float]] = {
    "SI": (1.0, 1.0),
    "mm-ms-kg-kN": (1e3, 1e-3),
}
"""Factors (length, force) from SI to each unit system."""


def _units(units: str) -> tuple[float, float]:
    try:
        return UNITS[units]
    except KeyError:
        raise ScenarioError(f"units = {units!r}: expected one of {', '.join(UNITS)}") from None


def _f10(x: float) -> str:
    """A real in a 10-character field (4 significant digits)."""
    if x == 0:
        return f"{0.0:>10.1f}"
    return f"{x:>10.3e}"


def _i10(i: int) -> str:
    return f"{i:>10d}"


def _f20(x: float) -> str:
    return f"{x:>20.12e}"


# --- laws to curves ----------------------------------------------------------------------
def envelope_points(law: AxialLaw) -> list[tuple[float, float]]:
    """Breakpoints of a law's virgin loading curve (m, N), tension side included; the law is
    linear between them (a bump stop's quadratic ramp is sampled)."""
    if isinstance(law, PiecewiseLinear):
        return [(float(x), float(y)) for x, y in law.points]
    if isinstance(law, StagedCoupler):
        xs = [-0.1, 0.0, law.buffer_stroke, law.tube_start, law.max_stroke]
        if law.buckling_start is not None:
            xs += [law.buckling_start, law.buckling_start + 1.0]
        else:
            xs += [law.max_stroke + 1.0]
    elif isinstance(law, Crush):
        peak = law.peak_force or law.plateau_force
        d_peak = peak / law.initial_stiffness
        xs = [-1.0, 0.0, d_peak, d_peak + law.peak_width, law.stroke, law.stroke + 1.0]
    elif isinstance(law, SpringDamper):
        xs = [-1.0, 1.0]
    elif isinstance(law, BumpStop):
        u = np.linspace(0.0, law.ramp, 9) if law.ramp > 0 else np.array([0.0])
        right = list(law.gap + u) + [law.gap + law.ramp + 1.0]
        xs = [-x for x in reversed(right)] + [0.0] + right
    else:  # pragma: no cover - every law kind is listed above
        raise ScenarioError(f"law = {type(law).__name__}: no LS-DYNA export for this kind")
    xs = sorted(set(float(x) for x in xs))
    ys = law.envelope(np.asarray(xs, dtype=np.float64))
    return list(zip(xs, (float(y) for y in ys)))


@dataclass(frozen=True)
class _Mat119:
    unldopt: int
    kt: float
    offset: float
    loading: list[tuple[float, float]]
    unloading: list[tuple[float, float]] | None
    note: str


def _mat119(law: AxialLaw) -> _Mat119:
    load = envelope_points(law)
    zero = [(load[0][0], 0.0), (load[-1][0], 0.0)]
    kmax = law.max_stiffness
    if isinstance(law, PiecewiseLinear):
        u = law.unloading
        if isinstance(u, ElasticUnloading):
            return _Mat119(0, kmax, 0.0, load, None, "unloading along the loading curve")
        if isinstance(u, CurveUnloading):
            return _Mat119(1, u.stiffness, 0.0, load, [(float(x), float(y)) for x, y in u.points], "unloading curve")
        if isinstance(u, StiffnessUnloading):
            return _Mat119(2, u.stiffness, 0.0, load, zero, "unloading stiffness KT to the plastic set")
        if isinstance(u, QuadraticUnloading):
            return _Mat119(3, kmax, u.offset, load, None, "quadratic unloading to OFFSET × largest deflection")
    if isinstance(law, StagedCoupler):
        return _Mat119(
            2,
            law.unloading_stiffness,
            0.0,
            load,
            zero,
            "staged coupler: unloading stiffness to the set (the buffer's hysteresis has no *MAT_119 equivalent)",
        )
    if isinstance(law, Crush):
        return _Mat119(2, law.unloading_stiffness or kmax, 0.0, load, zero, "crush: unloading stiffness to the set")
    return _Mat119(0, kmax, 0.0, load, None, "elastic")


def _curve_cards(lcid: int, points: Iterable[tuple[float, float]], fl: float, ff: float, title: str) -> list[str]:
    out = [f"$ {title}", "*DEFINE_CURVE", "$     LCID      SIDR       SFA       SFO      OFFA      OFFO    DATTYP"]
    out.append(_i10(lcid) + _i10(0) + _f10(1.0) + _f10(1.0) + _f10(0.0) + _f10(0.0) + _i10(0))
    out.append("$                 A1                  O1")
    out += [_f20(x * fl) + _f20(y * ff) for x, y in points]
    return out


def laws_to_dyna(laws: Sequence[tuple[str, AxialLaw]], units: str = "SI", first_id: int = 1) -> str:
    """A keyword deck with one *MAT_119 (and its curves) per named law; material and curve
    ids count up from ``first_id``."""
    fl, ff = _units(units)
    lines = [
        "*KEYWORD",
        "$ written by railcrash: axial laws as *MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM (r direction only)",
        f"$ units: {units} (length x{fl:g}, force x{ff:g} from m and N)",
    ]
    lcid = first_id
    for k, (name, law) in enumerate(laws):
        m = _mat119(law)
        load_id, unload_id = lcid, (lcid + 1 if m.unloading else 0)
        lcid += 2 if m.unloading else 1
        lines += _curve_cards(load_id, m.loading, fl, ff, f"{name}: loading curve")
        if m.unloading:
            lines += _curve_cards(unload_id, m.unloading, fl, ff, f"{name}: unloading curve")
        mid = first_id + k
        lines += [
            f"$ {name}: {m.note}",
            "*MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM",
            "$      MID        RO        KT        KR   UNLDOPT    OFFSET     DAMPF     IFLAG",
            # RO: a nominal 1 kg/m³ (a discrete beam's mass comes from its nodes).
            _i10(mid)
            + _f10(1.0 / fl**3)
            + _f10(m.kt * ff / fl)
            + _f10(0.0)
            + _i10(m.unldopt)
            + _f10(m.offset)
            + _f10(0.0)
            + _i10(0),
            "$   LCIDTR    LCIDTS    LCIDTT    LCIDRR    LCIDRS    LCIDRT",
            _i10(load_id) + _i10(0) * 5,
            "$  LCIDTUR   LCIDTUS   LCIDTUT   LCIDRUR   LCIDRUS   LCIDRUT",
            _i10(unload_id) + _i10(0) * 5,
            "$  LCIDTDR   LCIDTDS   LCIDTDT   LCIDRDR   LCIDRDS   LCIDRDT",
            _i10(0) * 6,
            "$  LCIDTER   LCIDTES   LCIDTET   LCIDRER   LCIDRES   LCIDRET",
            _i10(0) * 6,
            "$  UTFAILR   UTFAILS   UTFAILT   WTFAILR   WTFAILS   WTFAILT     FCRIT",
            _f10(0.0) * 7,
            "$  UCFAILR   UCFAILS   UCFAILT   WCFAILR   WCFAILS   WCFAILT",
            _f10(0.0) * 6,
            "$      IUR       IUS       IUT       IWR       IWS       IWT",
            _f10(0.0) * 6,
        ]
    lines.append("*END")
    return "\n".join(lines) + "\n"


def law_to_dyna(law: AxialLaw, units: str = "SI", name: str = "law") -> str:
    """One law as a keyword deck (its curves and a *MAT_119 card)."""
    return laws_to_dyna([(name, law)], units)


# --- reading -----------------------------------------------------------------------------
def parse_keyword_file(text: str) -> list[tuple[str, list[str]]]:
    """The deck as (keyword, data cards) pairs, comments dropped."""
    blocks: list[tuple[str, list[str]]] = []
    for raw in text.splitlines():
        line = raw.rstrip("\n")
        if not line.strip() or line.startswith("$"):
            continue
        if line.startswith("*"):
            blocks.append((line.strip().upper(), []))
        elif blocks:
            blocks[-1][1].append(line)
    return blocks


def _fields(card: str, width: int, n: int) -> list[str]:
    if "," in card:
        parts = [p.strip() for p in card.split(",")]
    else:
        parts = [card[i * width : (i + 1) * width].strip() for i in range(n)]
    return (parts + [""] * n)[:n]


def _read_text(path: Path, what: str) -> str:
    """The text of ``path``, or a ScenarioError saying why it is not ``what``."""
    try:
        return read_text(path)
    except UnicodeDecodeError:
        raise ScenarioError(f"file = {str(path)!r}: not text (expected {what})") from None


def _num(s: str, default: float = 0.0) -> float:
    return float(s) if s else default


def read_curves(source: str | Path) -> dict[int, list[tuple[float, float]]]:
    """Every *DEFINE_CURVE of a keyword file (a path or text) by id, with its scale
    factors and offsets applied (in the deck's own units)."""
    path = isinstance(source, Path) or (
        isinstance(source, str) and "\n" not in source and source.endswith((".k", ".key", ".dyn"))
    )
    text = _read_text(Path(source), "a keyword file") if path else str(source)
    if not any(line.strip().upper().startswith("*END") for line in text.splitlines()):
        # A deck ends with *END: without it the file was likely cut short, and what is left
        # may be a curve with its last points missing.
        raise ScenarioError(
            f"{source if path else 'deck'}: no *END card: the keyword file looks truncated (add *END if it is complete)"
        )
    curves: dict[int, list[tuple[float, float]]] = {}
    for kw, cards in parse_keyword_file(text):
        if not kw.startswith("*DEFINE_CURVE"):
            continue
        if kw.startswith("*DEFINE_CURVE_TITLE"):
            cards = cards[1:]
        if not cards:
            raise ScenarioError(f"{kw}: expected a parameter card (LCID, SIDR, SFA, SFO, OFFA, OFFO)")
        head = _fields(cards[0], 10, 7)
        try:
            lcid = int(head[0])
            sfa, sfo = _num(head[2], 1.0) or 1.0, _num(head[3], 1.0) or 1.0
            offa, offo = _num(head[4]), _num(head[5])
            pts = []
            for c in cards[1:]:
                a, o = _fields(c, 20, 2)
                pts.append((sfa * (float(a) + offa), sfo * (float(o) + offo)))
        except ValueError as e:
            raise ScenarioError(f"*DEFINE_CURVE: unreadable card ({e})") from None
        curves[lcid] = pts
    return curves


def _law_from_points(points: list[tuple[float, float]], what: str) -> PiecewiseLinear:
    if len(points) < 2:
        raise ScenarioError(f"{what} = {len(points)} point(s): expected at least 2")
    return PiecewiseLinear(points=points)


def curve_from_dyna(source: str | Path, lcid: int, units: str = "SI") -> PiecewiseLinear:
    """Curve ``lcid`` of a keyword file as a PiecewiseLinear law in SI (the deck in ``units``)."""
    fl, ff = _units(units)
    curves = read_curves(source)
    if lcid not in curves:
        raise ScenarioError(f"lcid = {lcid}: expected one of the deck's curves {sorted(curves)}")
    return _law_from_points([(x / fl, y / ff) for x, y in curves[lcid]], f"curve {lcid}")


def curve_from_csv(
    source: str | Path, x: str | int = 0, y: str | int = 1, units: str = "SI", delimiter: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Displacement and force columns of a CSV table (by header name or column index), in
    SI from ``units`` (e.g. ``mm-ms-kg-kN``: mm and kN)."""
    if isinstance(source, Path) or (
        isinstance(source, str) and "\n" not in source and "," not in source and ";" not in source
    ):
        text = _read_text(Path(source), "a CSV table")
    else:
        text = str(source)
    dialect = delimiter or (";" if text.count(";") > text.count(",") else ",")
    rows = [r for r in csv.reader(io.StringIO(text), delimiter=dialect) if r and not r[0].startswith("#")]
    if not rows:
        raise ScenarioError(f"{source}: no data rows: expected a table of displacement and force")
    header: list[str] = []
    try:
        float(rows[0][0])
    except (ValueError, IndexError):
        header, rows = [h.strip() for h in rows[0]], rows[1:]

    def col(c: str | int) -> int:
        if isinstance(c, int) or str(c).isdigit():
            return int(c)
        if c not in header:
            raise ScenarioError(f"column = {c!r}: expected one of the header's names {header}")
        return header.index(c)

    if not rows:
        raise ScenarioError(f"{source}: a header and no data rows: expected a table of displacement and force")
    ix, iy = col(x), col(y)
    width = min(len(r) for r in rows)
    for name, i in (("x", ix), ("y", iy)):
        if i >= width:
            raise ScenarioError(
                f"{name} = {i} (--{name}): expected a column index below {width} (the table has {width} columns, from 0)"
            )
    try:
        data = np.array([[float(r[ix]), float(r[iy])] for r in rows], dtype=float)
    except ValueError as e:
        raise ScenarioError(f"{source}: unreadable row ({e})") from None
    fl, ff = _units(units)
    return data[:, 0] / fl, data[:, 1] / ff


def scenario_laws(scenario: Any) -> list[tuple[str, AxialLaw]]:
    """Every distinct law of a scenario with a name saying where it acts."""
    out: list[tuple[str, AxialLaw]] = []
    seen: list[AxialLaw] = []

    def add(name: str, law: AxialLaw | None) -> None:
        if law is not None and law not in seen:
            seen.append(law)
            out.append((name, law))

    t = scenario.train
    for i, itf in enumerate(t.interfaces):
        add(f"coupler {t.cars[i].name}-{t.cars[i + 1].name}", itf.coupler.law)
        add(f"car ends {t.cars[i].name}-{t.cars[i + 1].name}", itf.end_contact)
        for d in itf.devices:
            add(f"{t.cars[i].name}-{t.cars[i + 1].name} {d.name}", d.law)
    for c in t.cars:
        add(f"{c.name} front structure", c.front_structure)
        add(f"{c.name} rear structure", c.rear_structure)
    for d in t.front:
        add(f"front {d.name}", d.law)
    for d in getattr(scenario.obstacle, "devices", []):
        add(f"obstacle {d.name}", d.law)
    return out
