"""The agreement rule for 3D changes that alter rounding (issue 30, item 1): the study's
paired ensemble of a build against a named baseline's.

    python benches/paired_ensemble.py record base.json [--runs 100]   # on the baseline build
    python benches/paired_ensemble.py record new.json                  # on the changed build
    python benches/paired_ensemble.py compare base.json new.json       # exit 1 if the rule fails

After the buckling onset a train is a race that no single run can stand for, so a 3D
change is not judged by bit-identical summaries but by the same imperfect trains
(``railcrash.study.imperfection_draws``, seed 0, every model the same draws) run on both
builds. A change passes when, for every study model:

- the derail verdicts, compared pair by pair, do not differ significantly (McNemar's exact
  test on the discordant pairs, two-sided p ≥ 0.05);
- the paired bootstrap interval (95 %, 2000 resamples of the pairs) of the difference of
  M2's lateral buckling medians holds zero;
- every coupler's median peak force over the draws is within 1 %;

and every preset's verdicts (status, derailed wheelsets, sawtooth, EN 15227 pass) are as
they were. ``record --perturb-dt 1e-9`` shortens every run's step by that share (the
engine's own step, set explicitly): a change of rounding alone, which the rule must pass (and a change of physics it must not: try
``--set interfaces.end_gap=0.76``).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import railcrash
from railcrash.study import imperfection_draws
from railcrash.sweep import run_variants, with_values

MODELS = (1, 2, 3, 4)
ALPHA = 0.05
FORCE_TOLERANCE = 0.01


def _commit() -> str:
    try:
        here = Path(__file__).resolve().parent
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True, cwd=here
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _verdicts(sm: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"status": sm.get("status"), "error": sm.get("error")}
    if "derailed_wheelsets" in sm:
        out["derailed_wheelsets"] = len(sm["derailed_wheelsets"])
        out["sawtooth"] = sm["sawtooth"]["detected"]
    en = sm.get("en15227")
    if en:
        out["en15227_passed"] = en.get("passed")
    return out


def record(path: Path, runs: int, perturb_dt: float, values: dict[str, Any]) -> None:
    t0 = time.perf_counter()

    numbers = {k: v for k, v in values.items() if isinstance(v, (int, float))}
    tables = {k: v for k, v in values.items() if k not in numbers}  # a whole top-level field

    def prepare(s: railcrash.Scenario) -> railcrash.Scenario:
        s = with_values(s, numbers)
        if tables:
            s = railcrash.Scenario.from_dict({**s.model_dump(mode="python"), **tables})
        if not perturb_dt:
            return s
        # The engine rounds its own step to a round number: set it, shortened.
        dt = railcrash.run(s.replace(end_time=s.output_interval)).summary()["dt"]
        return s.replace(dt=dt * (1.0 - perturb_dt))

    jobs = []
    for m in MODELS:
        base = prepare(railcrash.presets.get(f"reference-model-{m}"))
        jobs += [(m, i, base, d.variant) for i, d in enumerate(imperfection_draws(base, runs, seed=0))]

    # One Rust batch: every run on its own core, the GIL released.
    draws = []
    for (m, i, _, _), r in zip(jobs, run_variants([(b, v) for _, _, b, v in jobs]), strict=True):
        sm: Any = r.summary
        if sm is None:
            draws.append({"model": m, "draw": i, "error": r.error})
            continue
        draws.append(
            {
                "model": m,
                "draw": i,
                "derailed": bool(sm["derailed_wheelsets"]),
                "m2_buckling": sm["cars"][1]["lateral_buckling"],
                "peak_forces": {c["name"]: c["max_force"] for c in sm["couplers"]},
            }
        )
    presets = {}
    for name in railcrash.presets.names():
        try:
            presets[name] = _verdicts(railcrash.run(prepare(railcrash.presets.get(name))).summary())
        except railcrash.RailcrashError as e:
            presets[name] = {"error": f"{type(e).__name__}: {e}"}
    doc = {
        "commit": _commit(),
        "runs": runs,
        "perturb_dt": perturb_dt,
        "values": values,
        "draws": draws,
        "presets": presets,
        "wall_time": time.perf_counter() - t0,
    }
    path.write_text(json.dumps(doc, indent=1))
    print(
        f"wrote {path}: {len(draws)} runs and {len(presets)} presets in {doc['wall_time']:.0f} s (commit {doc['commit']})"
    )


def mcnemar(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value for b and c discordant pairs."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def paired_median_interval(a: np.ndarray, b: np.ndarray, seed: int = 0, resamples: int = 2000) -> tuple[float, float]:
    """95 % bootstrap interval of median(b) − median(a), resampling the pairs."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(a), (resamples, len(a)))
    diffs = np.median(b[idx], axis=1) - np.median(a[idx], axis=1)
    return float(np.quantile(diffs, 0.025)), float(np.quantile(diffs, 0.975))


def compare(base_path: Path, new_path: Path) -> int:
    base, new = json.loads(base_path.read_text()), json.loads(new_path.read_text())
    if base["runs"] != new["runs"]:
        print(f"the two records have {base['runs']} and {new['runs']} runs per model: record them alike")
        return 2
    print(f"baseline {base['commit']} against {new['commit']}, {base['runs']} paired imperfect trains per model")
    ok = True
    for m in MODELS:
        a = {d["draw"]: d for d in base["draws"] if d["model"] == m}
        b = {d["draw"]: d for d in new["draws"] if d["model"] == m}
        pairs = [(a[i], b[i]) for i in sorted(a) if "error" not in a[i] and "error" not in b.get(i, {"error": 1})]
        failed = len(a) - len(pairs)
        da = np.array([x["derailed"] for x, _ in pairs])
        db = np.array([y["derailed"] for _, y in pairs])
        only_base, only_new = int(np.sum(da & ~db)), int(np.sum(~da & db))
        p = mcnemar(only_base, only_new)
        ma = np.array([x["m2_buckling"] for x, _ in pairs])
        mb = np.array([y["m2_buckling"] for _, y in pairs])
        lo, hi = paired_median_interval(ma, mb)
        forces = []
        for name in pairs[0][0]["peak_forces"] if pairs else []:
            fa = float(np.median([x["peak_forces"][name] for x, _ in pairs]))
            fb = float(np.median([y["peak_forces"][name] for _, y in pairs]))
            forces.append((name, fa, fb, abs(fb - fa) / max(abs(fa), 1.0)))
        worst = max(forces, key=lambda f: f[3]) if forces else ("-", 0.0, 0.0, 0.0)
        passes = p >= ALPHA and lo <= 0.0 <= hi and worst[3] <= FORCE_TOLERANCE and failed == 0
        ok &= passes
        print(
            f"  Model {m}: P(derail) {da.mean():.2f} -> {db.mean():.2f} (discordant {only_base} / {only_new}, "
            f"McNemar p = {p:.3f}); M2 median {np.median(ma) * 1e3:.1f} -> {np.median(mb) * 1e3:.1f} mm "
            f"(paired 95 % of the difference {lo * 1e3:+.1f} to {hi * 1e3:+.1f} mm); coupler peaks within "
            f"{worst[3] * 100:.2f} % ({worst[0]}); {failed} failed pairs: {'passes' if passes else 'FAILS'}"
        )
    changed = [
        f"{name}: {base['presets'][name]} -> {new['presets'].get(name)}"
        for name in base["presets"]
        if base["presets"][name] != new["presets"].get(name)
    ]
    ok &= not changed
    print("  presets' verdicts: " + ("unchanged" if not changed else "changed: " + "; ".join(changed)))
    print("the agreement rule " + ("holds" if ok else "FAILS"))
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("out", type=Path)
    r.add_argument("--runs", type=int, default=100)
    r.add_argument("--perturb-dt", type=float, default=0.0, help="shorten every step by this share")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help='a field of every model (SI; VALUE as JSON, e.g. mass_scaling={"target_dt": 2.8e-4})',
    )
    c = sub.add_parser("compare")
    c.add_argument("base", type=Path)
    c.add_argument("new", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "record":
        values = {k: json.loads(v) for k, v in (kv.split("=", 1) for kv in args.set)}
        record(args.out, args.runs, args.perturb_dt, values)
        return 0
    return compare(args.base, args.new)


if __name__ == "__main__":
    sys.exit(main())
