"""Sweep throughput (prints figures; no assertions).

    python benches/bench_sweep.py [--runs-1d N] [--runs-3d N]

Runs reference-1d and reference-3d through `railcrash.sweep` (summary metrics only) with 1
and with every core, and prints runs per minute, the speed-up from 1 to 2 threads, its
parallel efficiency, and the peak memory of the process.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

import railcrash


def rate(scenario: railcrash.Scenario, n: int, threads: int) -> float:
    vary = {"speed": np.linspace(0.8, 1.2, n) * scenario.speed}
    t0 = time.perf_counter()
    df = railcrash.sweep(scenario, vary, threads=threads, progress=False)
    wall = time.perf_counter() - t0
    assert (df["status"] == "ok").all()
    return 60 * n / wall


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs-1d", type=int, default=20_000)
    p.add_argument("--runs-3d", type=int, default=400)
    args = p.parse_args()
    cores = os.cpu_count() or 1
    for name, n in [("reference-1d", args.runs_1d), ("reference-3d", args.runs_3d)]:
        s = railcrash.presets.get(name)
        one = rate(s, max(n // 4, 10), 1)
        many = rate(s, n, 0)
        print(
            f"{name}: {one:10,.0f} runs/min on 1 thread, {many:10,.0f} runs/min on {cores} threads "
            f"(speed-up {many / one:.2f}, parallel efficiency {many / one / cores:.0%})"
        )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory of this process: {peak:,.0f} MiB")


if __name__ == "__main__":
    main()
