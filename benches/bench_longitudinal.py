"""Throughput of the longitudinal engine (prints figures; no assertions).

    python benches/bench_longitudinal.py [--repeats N]

Times `railcrash.run` on the reference-1d scenario (median of repeats) with the engine's
own stable dt and with a fixed dt of 1e-5 s, and prints runs per minute on one core and
the cost per body-step (nodes × steps).
"""

from __future__ import annotations

import argparse

from _timing import bench

import railcrash
from railcrash import presets


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=200)
    args = p.parse_args()
    base = presets.reference_1d()
    info = railcrash.model_info(base)
    bodies = sum(1 for n in info["nodes"] if n["mass"] != float("inf"))
    print(f"reference-1d: {bodies} moving nodes, {len(info['elements'])} elements, 0.6 s simulated")
    for label, scenario in [("engine dt", base), ("dt = 1e-5 s", base.replace(dt=1e-5))]:
        reps = args.repeats if scenario.dt is None else max(5, args.repeats // 20)
        t, r = bench(scenario, reps)
        steps = r.summary()["steps"]
        print(
            f"  {label:<12} dt = {r.dt * 1e6:8.2f} µs, {steps:6d} steps: {t * 1e3:7.3f} ms per run "
            f"(median of {reps}), {60 / t:10,.0f} runs/min on one core, "
            f"{t / (steps * bodies) * 1e9:6.1f} ns per body-step (incl. Python call and summary-free result)"
        )


if __name__ == "__main__":
    main()
