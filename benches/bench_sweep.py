"""Sweep throughput (prints figures; no assertions).

    python benches/bench_sweep.py [--runs-1d N] [--runs-3d N]

Runs reference-1d and reference-3d through `railcrash.sweep` (summary metrics only) with 1
and with every core, and prints runs per minute, the speed-up from 1 to 2 threads, its
parallel efficiency, and the peak memory of the process. With numba installed it also
runs the B1 oracle's serial sweep (`b1/b1_numba.py`) in the same process, before and
after, and prints the 1D sweep's rate as a ratio to it: issue 18's target is at least 11×.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

import railcrash


def oracle_rate(runs: int = 300) -> float | None:
    """Runs a minute of the B1 oracle's serial sweep (None without numba)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent / "b1"))
    try:
        import b1_common as C
        import b1_numba
    except ImportError:
        return None
    grid = C.sweep_grid()
    idx = C.sweep_subset(runs)
    fa = np.array([grid[k][0] for k in idx])
    va = np.array([grid[k][1] for k in idx])
    outs = np.zeros((len(idx), 48))
    b1_numba.sweep_serial(fa[:1], va[:1], 1e-3, C.DT, outs[:1])  # compile
    t0 = time.perf_counter()
    b1_numba.sweep_serial(fa, va, C.T_END, C.DT, outs)
    return 60 * len(idx) / (time.perf_counter() - t0)


def rate(scenario: railcrash.Scenario, n: int, threads: int) -> float:
    vary = {"speed": np.linspace(0.8, 1.2, n) * scenario.speed}
    t0 = time.perf_counter()
    df = railcrash.sweep(scenario, vary, threads=threads, progress=False)
    wall = time.perf_counter() - t0
    assert (df["status"] == "ok").all()
    return 60 * n / wall


def two_rate(n: int, rounds: int = 3) -> None:
    """A 3D sweep of the study's Model 3 as the preset steps it (two-rate, inner bases'
    mass scaled) against one step for all, on every core, in turns (issue 30's target: at
    least 2.5× the runs per minute of the build before it)."""
    m3 = railcrash.presets.get("reference-model-3")
    variants = {"one step for all": m3.replace(subcycling=None, mass_scaling=None), "the preset": m3}
    rates: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(rounds):
        for k, s in variants.items():
            rates[k].append(rate(s, n, 0))
    base = float(np.median(rates["one step for all"]))
    for k, r in rates.items():
        print(f"reference-model-3 sweep, {k:<17} {np.median(r):8,.0f} runs/min ({np.median(r) / base:.2f}×)")


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs-1d", type=int, default=20_000)
    p.add_argument("--runs-3d", type=int, default=400)
    args = p.parse_args()
    cores = os.cpu_count() or 1
    before = oracle_rate()
    rates = {}
    for name, n in [("reference-1d", args.runs_1d), ("reference-3d", args.runs_3d)]:
        s = railcrash.presets.get(name)
        one = rate(s, max(n // 4, 10), 1)
        many = rate(s, n, 0)
        rates[name] = many
        print(
            f"{name}: {one:10,.0f} runs/min on 1 thread, {many:10,.0f} runs/min on {cores} threads "
            f"(speed-up {many / one:.2f}, parallel efficiency {many / one / cores:.0%})"
        )
    after = oracle_rate()
    if before is not None and after is not None:
        oracle = 0.5 * (before + after)
        print(
            f"B1 oracle, serial sweep: {oracle:10,.0f} runs/min (before {before:,.0f}, after {after:,.0f}); "
            f"reference-1d on {cores} threads / oracle serial: {rates['reference-1d'] / oracle:.2f} (target at least 11)"
        )
    print(
        f"reference-3d on {cores} threads: {rates['reference-3d']:,.0f} runs/min "
        "(target at least 2× the issue's 2,400 on 2 threads)"
    )
    two_rate(max(args.runs_3d // 4, 20))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory of this process: {peak:,.0f} MiB")


if __name__ == "__main__":
    main()
