"""Throughput of the multibody engine (prints figures; no assertions).

    python benches/bench_multibody.py [--repeats N]

Times `railcrash.run` on reference-3d (0.6 s simulated; median of repeats, one core) with
the engine's own stable dt and with a fixed dt of 1e-4 s, and prints runs per minute and
the cost per body-step (moving bodies × steps), the figure to compare with a
general-purpose rigid-body engine.
"""

from __future__ import annotations

import argparse

from _timing import bench

import railcrash
from railcrash import presets


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=20)
    args = p.parse_args()
    base = presets.get("reference-3d")
    info = railcrash.model_info(base)
    bodies = sum(1 for b in info["bodies"] if b["mass"] != float("inf"))
    print(
        f"reference-3d: {bodies} moving bodies, {len(info['bushings'])} spring-dampers, {len(info['axials'])} axial "
        f"elements, {len(info['couplers'])} couplers, {4 * len(info['wheelsets']) // 2} wheels; 0.6 s simulated"
    )
    for label, scenario in [("engine dt", base), ("dt = 1e-4 s", base.replace(dt=1e-4))]:
        t, r = bench(scenario, args.repeats)
        steps = r.summary()["steps"]
        print(
            f"  {label:<12} dt = {r.dt * 1e6:7.1f} µs, {steps:5d} steps: {t * 1e3:7.1f} ms per run "
            f"(median of {args.repeats}), {60 / t:8,.0f} runs/min on one core, "
            f"{t / (steps * bodies) * 1e9:6.1f} ns per body-step"
        )


if __name__ == "__main__":
    main()
