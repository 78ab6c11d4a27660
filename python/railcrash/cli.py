"""The ``railcrash`` command.

    railcrash run [SCENARIO.toml | PRESET] [--summary-json FILE] [--out DIR]
    railcrash sweep SCENARIO --vary PATH=START:STOP:N ... [--store DIR]
    railcrash export dyna LAW_OR_SCENARIO --out FILE.k [--units SI|mm-ms-kg-kN]
    railcrash fit FILE --max-stroke X2 [--out LAW.toml]
    railcrash study reference [--out DIR] [--set PATH=VALUE ...]
    railcrash presets

With no argument ``run`` simulates the reference scenario (``reference-1d``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import presets
from ._core import __version__
from ._io import check_writable, write_text_atomic
from .errors import (
    FileAccessError,
    RailcrashError,
    RailcrashWarning,
    ScenarioError,
    SimulationDiverged,
    StoreMismatch,
)
from .result import SAVE_FORMATS
from .run import run
from .scenario import Scenario

DEFAULT_PRESET = "reference-1d"


def _load(what: str) -> Scenario:
    if Path(what).is_dir():
        raise ScenarioError(f"scenario = {what!r}: a folder; expected a scenario TOML file or a preset name")
    if what.endswith(".toml") or Path(what).is_file():
        return Scenario.from_toml(Path(what))
    return presets.get(what)


def _table(headers: list[str], rows: list[list[Any]]) -> str:
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    line = lambda r: "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))  # noqa: E731
    return "\n".join([line(cells[0]), line(["-" * w for w in widths])] + [line(r) for r in cells[1:]])


def format_summary(s: Mapping[str, Any], wall_time: float | None = None, speed: float | None = None) -> str:
    kn = lambda f: f"{f / 1e3:,.0f}"  # noqa: E731
    mm = lambda d: f"{d * 1e3:,.1f}"  # noqa: E731
    out = [f"railcrash — {s['scenario']} ({s['model']} model)"]
    if speed is not None:
        # Both units, where a units mistake shows (36 meant as km/h, given as m/s).
        out.append(f"impact speed {speed:.3g} m/s ({speed * 3.6:.3g} km/h)")
    out.append("")
    head = f"simulated {s['end_time']:.3f} s in {s['steps']} steps of {s['dt'] * 1e6:.2f} µs"
    if wall_time is not None:
        head += f" — {wall_time * 1e3:.1f} ms wall time"
    out += [head, f"stable step {s['dt_critical'] * 1e6:.2f} µs, set by {s['dt_limited_by']}", ""]
    if s.get("stop"):
        out += [f"ENDED EARLY ({s['status']}): {s['stop']['message']}; the results below stand up to then", ""]
    # Each list the summary has, as a titled table (absent when it is empty).
    sections = [
        (
            "Couplers",
            ["interface", "peak force kN", "at s", "peak pull kN", "stroke mm", "stage reached"],
            [
                [
                    c["name"],
                    kn(c["max_force"]),
                    f"{c['time_of_max_force']:.3f}",
                    kn(c["max_tension"]),
                    mm(c["max_stroke"]),
                    c["stage_reached"] or "-",
                ]
                for c in s["couplers"]
            ],
        ),
        (
            "Buffers",
            ["buffer", "peak force kN", "stroke mm", "absorbed kJ", "dissipated kJ"],
            [
                [
                    b["name"],
                    kn(b["max_force"]),
                    mm(b["max_stroke"]),
                    f"{b['energy_absorbed'] / 1e3:,.1f}",
                    f"{b['energy_dissipated'] / 1e3:,.1f}",
                ]
                for b in s.get("buffers", [])
            ],
        ),
        (
            # Each pair of heads that met face to face, and how far it was from riding over.
            "Face contacts (heads face to face)",
            ["faces", "peak force kN", "vertical offset mm", "parts at mm", "overridden"],
            [
                [
                    c["name"],
                    kn(c["max_force"]),
                    mm(c["max_vertical_offset"]),
                    mm(c["override_offset"]),
                    "YES" if c["overridden"] else "no",
                ]
                for c in s.get("face_contacts", [])
            ],
        ),
    ]
    for title, headers, rows in sections:
        if rows:
            out += [title, _table(headers, rows), ""]
    f = s["front"]
    filtered = f.get("max_force_cfc60")
    cfc = "" if filtered is None else f" (CFC 60: {kn(filtered)} kN)"
    out.append(f"Front: peak force {kn(f['max_force'])} kN{cfc}, crush {mm(f['crush'])} mm")
    for d in f.get("devices", []):
        out.append(f"  {d['name']}: peak {kn(d['max_force'])} kN, crush {mm(d['crush'])} mm")
    for d in s.get("obstacle_devices", []):
        out.append(f"  obstacle {d['name']}: peak {kn(d['max_force'])} kN, crush {mm(d['crush'])} mm")
    out.append("")
    if s.get("structures"):
        worst = sorted(s["structures"], key=lambda e: -e["max_force"])[:4]
        out.append(
            "Car-body ends (highest loads): "
            + ", ".join(f"{e['name']} {kn(e['max_force'])} kN / {mm(e['crush'])} mm" for e in worst)
        )
        out.append("")
    out.append("Cars")
    out.append(
        _table(
            ["car", "peak decel m/s² (g)", "peak CFC 60 m/s² (g)", "mean decel m/s² (g)", "final speed m/s"],
            [
                [
                    c["name"],
                    _deceleration(c["max_deceleration"]),
                    "-" if c.get("max_deceleration_cfc60") is None else _deceleration(c["max_deceleration_cfc60"]),
                    _deceleration(c["mean_deceleration"]),
                    f"{c['final_velocity']:.3f}",
                ]
                for c in s["cars"]
            ],
        )
    )
    e = s["energy"]
    out += [
        "",
        f"Energy: initial {e['initial'] / 1e6:.3f} MJ, final kinetic {e['final_kinetic'] / 1e6:.3f} MJ, "
        f"stored {e['stored'] / 1e6:.3f} MJ, dissipated {e['dissipated'] / 1e6:.3f} MJ",
        "  "
        + ("dissipated by " if "dissipated_by_kind" in e else "work taken by ")
        + ", ".join(
            f"{k} {v / 1e6:.3f} MJ"
            for k, v in e.get("dissipated_by_kind", e.get("work_by_kind", {})).items()
            if abs(v) > 0
        ),
        f"  balance error {e['balance_error'] * 100:.4f} % (worst {e['max_balance_error'] * 100:.4f} %)",
    ]
    if s["model"] == "multibody":
        out += _multibody_sections(s)
    out += _acceptance_table(s["en15227"], s.get("collision_over_at"), s.get("face_contacts", []))
    key = [ev for ev in s["events"] if ev["kind"] not in ("contact_closed", "contact_opened")]
    if key:
        out += ["", "Events"]
        out += [f"  {ev['time']:.4f} s  {ev['kind']:<26} {ev['where']}" for ev in key[:30]]
        if len(key) > 30:
            out.append(f"  ... {len(key) - 30} more (see --summary-json)")
    return "\n".join(out)


STANDARD_GRAVITY = 9.80665
"""g, m/s²: decelerations are m/s² everywhere (summaries, sweeps); the CLI adds g beside
them because EN 15227 states its limits in g."""


def _deceleration(a: float) -> str:
    return f"{a:.1f} ({a / STANDARD_GRAVITY:.2f} g)"


def _acceptance_table(en: dict[str, Any], over_at: float | None, faces: list[dict[str, Any]]) -> list[str]:
    ok = lambda p: "pass" if p else "FAIL"  # noqa: E731
    unit = lambda d: " (struck unit)" if d.get("unit") == 1 else ""  # noqa: E731
    rows = [
        [
            f"{d['name']} mean deceleration{unit(d)}",
            _deceleration(d["mean_deceleration"]),
            f"<= {_deceleration(d['limit'])}",
            ok(d["passed"]),
        ]
        for d in en["decelerations"]
    ]
    # Each end against its own crush zone: the one that intrudes furthest is shown.
    worst = max(en["survival_space"], key=lambda i: (i["intrusion"], i["crush"]), default=None)
    if worst is not None:
        bad = [i for i in en["survival_space"] if not i["passed"]]
        rows.append(
            [
                f"car-end intrusion past its crush zone (largest: {worst['name']}, crush "
                f"{worst['crush'] * 1e3:.1f} mm of {worst['crush_zone'] * 1e3:.0f} mm)",
                f"{worst['intrusion'] * 1e3:.1f} mm",
                f"<= {worst['allowed'] * 1e3:.0f} mm",
                ok(not bad),
            ]
        )
    if "wheel_lift_limit" in en:
        rows.append(
            [
                "wheel lift (largest)",
                f"{en['max_wheel_lift'] * 1e3:.1f} mm",
                f"<= {en['wheel_lift_limit'] * 1e3:.1f} mm",
                ok(en["within_limit"]),
            ]
        )
    if "overridden" in en:
        # The faces' least margin: how far their centres may still part vertically.
        margin = min((f["override_offset"] - f["max_vertical_offset"] for f in faces), default=math.nan)
        rows.append(
            [
                "override (faces that rode over)",
                ", ".join(en["overridden"]) or f"none (least vertical margin {margin * 1e3:.0f} mm)",
                "none",
                ok(not en["overridden"]),
            ]
        )
    verdict = "PASS" if en["passed"] else "FAIL"
    if not en.get("complete", True):
        verdict += " (not a verdict yet: the collision is not over at end_time; --until-over runs it until it is)"
    elif over_at is not None:
        verdict += f" (the collision was over at {over_at:.3f} s)"
    return ["", f"EN 15227-style acceptance: {verdict}", _table(["check", "value", "limit", "result"], rows)]


def _multibody_sections(s: Mapping[str, Any]) -> list[str]:
    mm = lambda d: f"{d * 1e3:,.1f}"  # noqa: E731
    deg = lambda a: f"{math.degrees(a):.2f}"  # noqa: E731
    out = ["", "Coupler angles and buckling onset"]
    rows = []
    for c in s["couplers"]:
        o = c["buckling_onset"]
        onset = (
            "-"
            if o is None
            else f"{o['time']:.3f} s, {o['force'] / 1e3:,.0f} kN, pitch {o['pitch_deg']:.2f}°, yaw {o['yaw_deg']:.2f}°"
        )
        rows.append([c["name"], deg(c["pitch_max"]), deg(c["yaw_max"]), onset])
    out.append(_table(["interface", "pitch max °", "yaw max °", "buckling onset"], rows))
    out += ["", "Car bodies"]
    rows = []
    for c in s["cars"]:
        u = c["underframe_crush"]
        rows.append(
            [
                c["name"],
                mm(c["lateral_buckling"]),
                deg(c["yaw_max"]),
                f"{mm(u['front_left'])}/{mm(u['front_right'])}",
                f"{mm(u['rear_left'])}/{mm(u['rear_right'])}",
                f"{mm(u['front_vertical'])}/{mm(u['rear_vertical'])}",
            ]
        )
    out.append(
        _table(
            ["car", "lateral buckling mm", "yaw max °", "front crush L/R mm", "rear crush L/R mm", "vertical F/R mm"],
            rows,
        )
    )
    out += ["", "Wheelsets"]
    rows = [
        [
            w["name"],
            "/".join(mm(x) for x in w["max_lift"]),
            mm(w["max_lateral"]),
            f"{w['max_y_over_q']:.2f}",
            "yes" if w["derailed"] else "no",
            "-" if w["derail_time"] is None else f"{w['derail_time']:.3f}",
        ]
        for w in s["wheelsets"]
    ]
    out.append(_table(["wheelset", "max lift L/R mm", "max lateral mm", "max Y/Q", "derailed", "at s"], rows))
    en = s["en15227"]
    saw = s["sawtooth"]
    out += [
        "",
        f"EN 15227 wheel lift limit {mm(en['wheel_lift_limit'])} mm: largest lift {mm(en['max_wheel_lift'])} mm — "
        + ("within the limit" if en["within_limit"] else "EXCEEDED"),
        f"Derailed wheelsets: {', '.join(s['derailed_wheelsets']) or 'none'}",
        f"Buckled connections: {', '.join(s['buckled_connections']) or 'none'}; sawtooth buckling: "
        + (f"yes, cars {', '.join(saw['cars'])}" if saw["detected"] else "no"),
    ]
    return out


def _sets(items: list[str] | None) -> dict[str, float]:
    """--set PATH=NUMBER, each field once (SI units)."""
    values: dict[str, float] = {}
    for item in items or []:
        path, _, text = item.partition("=")
        path = path.strip()
        if path in values:
            raise ScenarioError(f"--set {item!r}: {path} is set twice; expected each field once")
        try:
            values[path] = float(text)
        except ValueError:
            raise ScenarioError(
                f"--set {item!r}: expected PATH=NUMBER (SI units), e.g. vehicle.car_end.lateral_pivot=1.0"
            ) from None
        if not math.isfinite(values[path]):
            raise ScenarioError(f"--set {item!r}: expected a finite number (SI units)")
    return values


def cmd_run(args: argparse.Namespace) -> int:
    from .presets import until_over
    from .run import model_info
    from .sweep import with_values

    scenario = with_values(_load(args.scenario or DEFAULT_PRESET), _sets(args.set))
    # The main job gives a verdict: the reference scenario runs until its collision is over.
    if args.until_over or args.scenario is None:
        scenario = until_over(scenario)
    if args.end_time is not None:
        scenario = scenario.replace(end_time=args.end_time)
    # Where the answer goes is checked before it is computed.
    if args.summary_json:
        check_writable(Path(args.summary_json))
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    if any(f not in SAVE_FORMATS for f in formats):
        raise ScenarioError(f"--formats {args.formats!r}: expected any of {', '.join(SAVE_FORMATS)}")
    if args.out:
        check_writable(Path(args.out), folder=True)
    estimate = model_info(scenario)["estimated_seconds"]
    if estimate > LONG_RUN:
        print(
            f"railcrash: this run will take about {estimate:.0f} s ({scenario.end_time:g} s simulated); "
            "Ctrl-C stops it",
            file=sys.stderr,
        )
    t0 = time.perf_counter()
    result = run(scenario)
    wall = time.perf_counter() - t0
    summary = result.summary()
    print(format_summary(summary, wall, speed=scenario.speed))
    if args.summary_json:
        write_text_atomic(Path(args.summary_json), json.dumps(summary, indent=2))
    if args.out:
        folder = result.save(args.out, formats=formats)
        written = ", ".join(["summary.json", *(f"channels.{f}" for f in formats), "scenario.toml"])
        print(f"\nwrote {folder}/{written}")
    if result.stop is not None:
        print(f"railcrash: the run ended early: {result.stop['message']}", file=sys.stderr)
        return EXIT_OUTCOME
    if args.check and "en15227" in summary and not (summary["en15227"]["passed"] and summary["en15227"]["complete"]):
        what = (
            "failed" if not summary["en15227"]["passed"] else "is not a verdict: the collision is not over at end_time"
        )
        print(f"railcrash: the EN 15227-style acceptance {what} (--check)", file=sys.stderr)
        return EXIT_ACCEPTANCE
    return 0


def _vary(items: list[str]) -> dict[str, Any]:
    """PATH=START:STOP:N (N values from START to STOP) or PATH=V1,V2,..."""
    import numpy as np

    out: dict[str, Any] = {}
    for item in items:
        path, sep, spec = item.partition("=")
        if path in out:
            raise ScenarioError(f"--vary {item!r}: {path} is varied twice; expected each field once")
        try:
            if not sep:
                raise ValueError
            if ":" in spec:
                start, stop, n = spec.split(":")
                if int(n) < 1:
                    raise ValueError
                out[path] = np.linspace(float(start), float(stop), int(n))
            else:
                out[path] = [float(v) for v in spec.split(",")]
        except ValueError:
            raise ScenarioError(
                f"--vary {item!r}: expected PATH=START:STOP:N (N at least 1) or PATH=V1,V2,..."
            ) from None
    return out


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import sweep

    scenario = _load(args.scenario)
    if args.out:
        check_writable(Path(args.out))
    if args.store:
        check_writable(Path(args.store), folder=True)
    t0 = time.perf_counter()
    df = sweep(
        scenario,
        _vary(args.vary),
        method="grid",
        metrics=args.metrics or None,
        store=args.store,
        threads=args.threads,
        progress=True,
        on_invalid="skip" if args.skip_invalid else "refuse",
    )
    wall = time.perf_counter() - t0
    counts = df["status"].value_counts().to_dict() if len(df) else {}
    statuses = ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
    print(f"{len(df)} runs ({statuses}) in {wall:.2f} s: {60 * len(df) / max(wall, 1e-9):,.0f} runs per minute")
    if args.store:
        print(f"results in {args.store}")
    elif args.out:
        df.to_parquet(args.out, index=False)
        print(f"wrote {args.out}")
    else:
        print(df.describe().T.to_string())
    failed = sum(v for k, v in counts.items() if k in FAILED_STATUSES)
    if failed:
        print(f"railcrash: {failed} of {len(df)} runs failed ({statuses})", file=sys.stderr)
        return EXIT_FAILED_RUNS
    return 0


def _law_or_scenario(what: str) -> list[tuple[str, Any]]:
    """The laws named by WHAT: a law TOML file (a table with ``kind``), or a scenario
    (TOML file or preset) whose every distinct law is taken."""
    from pydantic import TypeAdapter, ValidationError

    from ._model import scenario_error
    from .dyna import scenario_laws
    from .laws import AxialLaw

    path = Path(what)
    if path.is_file():
        from .scenario import tomllib

        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{path}: malformed TOML: {e}") from None
        if "kind" in data:
            try:
                return [(path.stem, TypeAdapter(AxialLaw).validate_python(data))]
            except ValidationError as e:
                raise scenario_error(e) from None
    return scenario_laws(_load(what))


def cmd_export(args: argparse.Namespace) -> int:
    from .dyna import laws_to_dyna

    laws = _law_or_scenario(args.source)
    deck = laws_to_dyna(laws, units=args.units)
    write_text_atomic(Path(args.out), deck)
    print(f"wrote {args.out}: {len(laws)} *MAT_119 laws with their curves ({args.units})")
    return 0


def cmd_fit(args: argparse.Namespace) -> int:
    import numpy as np
    import tomli_w

    from .dyna import curve_from_csv, curve_from_dyna
    from .laws import StagedCoupler, fit_staged_report

    if args.curve is not None:
        law = curve_from_dyna(Path(args.file), args.curve, units=args.units)
        x, f = np.array([p[0] for p in law.points]), np.array([p[1] for p in law.points])
    else:
        x, f = curve_from_csv(Path(args.file), args.x, args.y, units=args.units)
    if args.units == "SI" and len(x) and (np.max(np.abs(x)) > 5.0 or np.max(np.abs(f)) < 1e4):
        # No coupler strokes 5 m, and none holds a train at under 10 kN: these are mm and kN.
        raise ScenarioError(
            f"{args.file}: displacements up to {np.max(np.abs(x)):.4g} and forces up to {np.max(np.abs(f)):.4g} "
            "look like mm and kN, not m and N: expected SI, or --units mm-ms-kg-kN"
        )

    base = StagedCoupler()
    buffer = {
        k: v for k, v in (("buffer_stroke", args.buffer_stroke), ("buffer_force", args.buffer_force)) if v is not None
    }
    base = base.replace(**buffer) if buffer else base
    fitted, report = fit_staged_report(x, f, args.max_stroke, base, slope=args.slope)
    print(f"fitted four-stage coupler law (SI) from {len(x)} points of {args.file}:")
    print(
        f"  (buffer stage {base.buffer_stroke:g} m / {base.buffer_force:g} N: "
        + ("given" if buffer else "the StagedCoupler defaults, not fitted: --buffer-stroke and --buffer-force set it")
        + ")"
    )
    for k, v in fitted.model_dump().items():
        print(f"  {k} = {_rounded(v)}")
    lo, hi = report["slope_range"]
    how = "from x2 to the peak, the study's method" if args.slope == "study" else "on the stage's straight part"
    print("what the fit chose, and how far the law lies from the curve (RMS):")
    print(
        f"  tube stage: mean force over [{args.max_stroke / 2:.4g}, {args.max_stroke:.4g}] m; "
        f"residual {report['tube_residual'] / 1e3:.1f} kN"
    )
    print(
        f"  rigid stage: peak at x3 = {report['peak_displacement']:.4g} m (the first point within 0.2 % of the "
        f"smoothed peak); slope {fitted.rigid_stiffness / 1e6:.2f} MN/m fitted on {report['slope_points']} points "
        f"over [{lo:.4g}, {hi:.4g}] m ({how}); residual {report['rigid_residual'] / 1e3:.1f} kN"
    )
    if args.slope == "study":
        print("  (--slope stage fits the stage's own slope, which a rounded peak does not pull down)")
    if args.out:
        write_text_atomic(
            Path(args.out), tomli_w.dumps({k: v for k, v in fitted.model_dump().items() if v is not None})
        )
        print(f"wrote {args.out}")
    return 0


def _rounded(v: Any) -> Any:
    """A number to 6 significant figures (what a table of a fitted law needs)."""
    return f"{v:.6g}" if isinstance(v, float) else v


def _progress(command: str) -> Callable[[str], None]:
    """Each stage of a long command, one line on stderr as it starts (stdout keeps the
    answer)."""

    def say(message: str) -> None:
        print(f"railcrash {command}: {message}", file=sys.stderr, flush=True)

    return say


def cmd_study(args: argparse.Namespace) -> int:
    from .study.report import reference_study

    values = {}
    values.update(_sets(args.set))
    doc = reference_study(args.out, values, ensemble_runs=args.ensemble, progress=_progress("study"))
    print(
        f"reference study: 4 models, the car-body test, the joint map ({len(doc['joint_map'])} runs), the "
        f"calibration and predictions, and an ensemble of {args.ensemble} runs per model in {doc['wall_time']:.2f} s; "
        f"wrote {args.out}/report.html"
    )
    for f in doc["findings"]:
        print(f"  - {f}")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    try:
        import scipy  # noqa: F401
    except ImportError:
        raise ScenarioError(
            "railcrash calibrate needs scipy: pip install 'railcrash[calibrate]' (or '.[calibrate]' in a checkout)"
        ) from None
    from .study.calibration import calibrate

    c = calibrate(maxiter=args.maxiter, popsize=args.popsize, draws=args.draws, progress=_progress("calibrate"))
    print(c)
    if args.out:
        write_text_atomic(Path(args.out), json.dumps(c.as_dict(), indent=1, default=float))
        print(f"wrote {args.out}")
    return 0


def cmd_presets(args: argparse.Namespace) -> int:
    width = max(map(len, presets.PRESETS))
    for name, (desc, _) in presets.PRESETS.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="railcrash",
        description="Train-collision simulation with a Rust core.",
        epilog="exit codes: 0 done; 1 a run that stopped (cancelled, no result); 2 invalid input; "
        "3 a simulation that diverged; 4 a file that cannot be read or written; "
        f"{EXIT_ACCEPTANCE} a failed acceptance (run --check); {EXIT_OUTCOME} a run an outcome ended early "
        "(crushed through, car bodies overlapping: its result up to then is printed); "
        f"{EXIT_FAILED_RUNS} a sweep in which runs failed (the others kept); 130 interrupted",
    )
    p.add_argument("--version", action="version", version=f"railcrash {__version__}")
    p.add_argument("--debug", action="store_true", help="show the traceback of a failure")
    sub = p.add_subparsers(dest="command")
    r = sub.add_parser("run", help="run a scenario (default: the reference scenario)")
    r.add_argument("scenario", nargs="?", help=f"a scenario TOML file or a preset name (default {DEFAULT_PRESET})")
    r.add_argument("--summary-json", metavar="FILE", help="write the summary as JSON")
    r.add_argument("--out", metavar="DIR", help="write summary, channels and scenario into DIR")
    r.add_argument(
        "--formats",
        default="npz",
        metavar="npz,csv,mat",
        help="the channels' formats with --out: npz (numpy, keys the channel names), csv (a column per channel, "
        "its unit in the header), mat (MATLAB: matrix data, its channel names and units beside it); default npz",
    )
    r.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="set a field of the scenario (SI), e.g. speed=10 or couplers.buckling_force=4.5e6; repeatable",
    )
    r.add_argument("--end-time", type=float, default=None, metavar="S", help="simulated time, s")
    r.add_argument(
        "--until-over",
        action="store_true",
        help="end the run when the collision is over (collision_end), end_time (at least 3 s) the longest it may "
        "run; the default scenario runs so",
    )
    r.add_argument(
        "--check",
        action="store_true",
        help=f"exit with code {EXIT_ACCEPTANCE} when the EN 15227-style acceptance fails",
    )
    r.set_defaults(func=cmd_run)
    sw = sub.add_parser("sweep", help="run a grid of variants of a scenario (Rust batches, resumable store)")
    sw.add_argument("scenario", help="a scenario TOML file or a preset name")
    sw.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="PATH=START:STOP:N",
        help="a field by its dotted path (e.g. couplers.buckling_force, speed, cars[1].rear_sides.right)",
    )
    sw.add_argument(
        "--metrics",
        action="append",
        metavar="GLOB_OR_PATH",
        help="columns to keep: globs of the metric names (default all), or any summary field by its path "
        "(cars.M1.max_deceleration_cfc60)",
    )
    sw.add_argument("--store", metavar="DIR", help="resumable Parquet store (a folder of parts)")
    sw.add_argument("--out", metavar="FILE", help="write the table as one Parquet file (without --store)")
    sw.add_argument("--threads", type=int, default=0, help="rayon workers (default: one per core)")
    sw.add_argument(
        "--skip-invalid",
        action="store_true",
        help="run the valid variants and record the invalid ones (default: refuse the sweep, listing them)",
    )
    sw.set_defaults(func=cmd_sweep)
    ex = sub.add_parser("export", help="write laws in another code's format")
    ex.add_argument("format", choices=["dyna"], help="dyna: LS-DYNA *DEFINE_CURVE and *MAT_119 cards")
    ex.add_argument("source", help="a law TOML file, a scenario TOML file or a preset")
    ex.add_argument("--out", required=True, metavar="FILE.k")
    ex.add_argument("--units", default="SI", choices=["SI", "mm-ms-kg-kN"])
    ex.set_defaults(func=cmd_export)
    ft = sub.add_parser("fit", help="fit a four-stage coupler law to a measured or FE curve (the study's method)")
    ft.add_argument("file", help="a CSV table or an LS-DYNA keyword file (with --curve)")
    ft.add_argument("--max-stroke", type=float, required=True, metavar="X2", help="the maximum stroke x2, m")
    ft.add_argument("--x", default="0", help="CSV column of the displacement (name or index)")
    ft.add_argument("--y", default="1", help="CSV column of the force (name or index)")
    ft.add_argument("--curve", type=int, default=None, metavar="LCID", help="read *DEFINE_CURVE LCID from a .k file")
    ft.add_argument("--units", default="SI", choices=["SI", "mm-ms-kg-kN"], help="units of the file")
    ft.add_argument("--out", metavar="LAW.toml", help="write the fitted law as TOML")
    ft.add_argument(
        "--slope",
        default="study",
        choices=["study", "stage"],
        help="the rigid stage's slope: study (default: least squares from x2 to the peak, the study's method, "
        "which a rounded peak pulls down) or stage (the stage's own straight part, 10-90 %% of its rise)",
    )
    ft.add_argument(
        "--buffer-stroke",
        type=float,
        default=None,
        metavar="M",
        help="the buffer stage's stroke, m (default: the StagedCoupler default, 0.07 m)",
    )
    ft.add_argument(
        "--buffer-force",
        type=float,
        default=None,
        metavar="N",
        help="the force at the buffer's end, N (default: the StagedCoupler default, 1000 kN)",
    )
    ft.set_defaults(func=cmd_fit)
    st = sub.add_parser("study", help="run and report a published study")
    st.add_argument("which", choices=["reference"], help="reference: the 8-car EMU's four coupler models")
    st.add_argument("--out", default="report", metavar="DIR", help="folder for report.html, figures and study.json")
    st.add_argument(
        "--ensemble",
        type=int,
        default=100,
        metavar="N",
        help="runs per model over the documented uncertainty (default 100; 0: none)",
    )
    st.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="set a field of every model (SI), e.g. vehicle.car_end.lateral_pivot=1.0 or interfaces.end_gap=0.8; "
        "repeatable",
    )
    st.set_defaults(func=cmd_study)
    ca = sub.add_parser(
        "calibrate",
        help="fit the joint spring, end gap and face friction to the study's Models 3 and 4 over imperfect trains (scipy)",
    )
    ca.add_argument("--out", default=None, metavar="FILE", help="also write the calibration as JSON here")
    ca.add_argument("--maxiter", type=int, default=6, help="differential-evolution generations (default 6)")
    ca.add_argument("--popsize", type=int, default=4, help="population per unknown (default 4)")
    ca.add_argument(
        "--draws",
        type=int,
        default=32,
        help="imperfect trains per model in each evaluation of the targets (default 32)",
    )
    ca.set_defaults(func=cmd_calibrate)
    pr = sub.add_parser("presets", help="list the presets")
    pr.set_defaults(func=cmd_presets)
    args = p.parse_args(argv)
    if args.command is None:
        args = p.parse_args([*(["--debug"] if args.debug else []), "run", *[a for a in (argv or []) if a != "--debug"]])
    try:
        with warnings.catch_warnings():
            # A RailcrashWarning is one line, like a failure, without Python's source line.
            warnings.simplefilter("always", RailcrashWarning)
            warnings.showwarning = _show_warning
            return int(args.func(args))
    except Exception as e:
        if args.debug:
            raise
        code, message = _failure(e)
        if code:
            print(f"railcrash: {message}", file=sys.stderr)
        return code
    except KeyboardInterrupt:
        print("railcrash: interrupted", file=sys.stderr)
        return 130


def _show_warning(message: Warning | str, category: type[Warning], *args: Any, **kwargs: Any) -> None:
    if issubclass(category, RailcrashWarning):
        print(f"railcrash: warning: {message}", file=sys.stderr)
    else:
        _python_showwarning(message, category, *args, **kwargs)


_python_showwarning = warnings.showwarning

LONG_RUN = 5.0
"""A run estimated to take longer than this (s) is announced before it starts."""

EXIT_ACCEPTANCE = 5
"""Exit code of ``railcrash run --check`` when the acceptance fails."""

EXIT_FAILED_RUNS = 7
"""Exit code of a sweep in which runs failed (invalid, diverged, failed, cancelled): every
other row is kept. Outcomes such as ``crushed_through`` are results, not failures."""

FAILED_STATUSES = ("invalid", "diverged", "failed", "cancelled")

EXIT_OUTCOME = 6
"""Exit code of a run that an outcome ended before its end time (an element or a car
crushed through, car bodies overlapping): its result up to then is printed and written."""


def _failure(e: Exception) -> tuple[int, str]:
    """The exit code and the one-line message of a failure (``--debug`` shows its traceback)."""
    if isinstance(e, FileAccessError):
        return 4, str(e)
    if isinstance(e, (ScenarioError, StoreMismatch)):
        return 2, f"invalid input: {e}"
    if isinstance(e, SimulationDiverged):
        return 3, str(e)
    if isinstance(e, RailcrashError):
        return 1, str(e)
    if isinstance(e, BrokenPipeError):
        # The reader went away (`railcrash ... | head`): nothing more to say, and no
        # second error when Python flushes stdout on the way out.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0, "output closed"
    if isinstance(e, OSError):
        where = f" {e.filename}" if e.filename else ""
        return 4, f"cannot use{where}: {e.strerror or e}"
    if isinstance(e, UnicodeDecodeError):
        return 2, f"invalid input: not a text file ({e.reason} at byte {e.start})"
    if isinstance(e, (ValueError, OverflowError, IndexError, KeyError)):
        return 2, f"invalid input: {type(e).__name__}: {e} (--debug shows where)"
    return 1, f"unexpected failure: {type(e).__name__}: {e} (--debug shows the traceback; please report it)"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
