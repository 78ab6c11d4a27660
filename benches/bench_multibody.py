"""Throughput of the multibody engine (prints figures; no assertions).

    python benches/bench_multibody.py [--repeats N]

Times `railcrash.run` on reference-3d (0.6 s simulated; median of repeats, one core) with
the engine's own stable dt and with a fixed dt of 1e-4 s, and prints runs per minute and
the cost per body-step (moving bodies × steps), the figure to compare with a
general-purpose rigid-body engine.
"""

from __future__ import annotations

import argparse
import statistics

from _timing import bench, median_time

import railcrash
from railcrash import presets
from railcrash.vehicle import Subcycling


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
    two_rate(args.repeats)


def two_rate(repeats: int) -> None:
    """reference-model-3 as the preset steps it (two-rate, its inner bases' mass scaled:
    docs/performance.md), timed interleaved with one step for all and with two-rate
    stepping alone: the ratio is what a shared machine can report."""
    m3 = presets.get("reference-model-3")
    one = m3.replace(subcycling=None, mass_scaling=None)
    variants = {
        "one step for all": one,
        "Subcycling(7e-4)": one.replace(subcycling=Subcycling(target_dt=presets.STUDY_STEP)),
        "the preset (+ inner bases)": m3,
    }
    times: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        for k, s in variants.items():
            times[k].append(median_time(lambda s=s: railcrash.run(s), 1, warm_up=False))
    base = statistics.median(times["one step for all"])
    print("reference-model-3, interleaved:")
    for k, ts in times.items():
        t = statistics.median(ts)
        print(f"  {k:<26} {t * 1e3:7.1f} ms per run, {60 / t:8,.0f} runs/min on one core, {t / base:5.2f}×")


if __name__ == "__main__":
    main()
