"""The timing loop both throughput scripts share."""

from __future__ import annotations

import statistics
import time

import railcrash


def bench(scenario: railcrash.Scenario, repeats: int) -> tuple[float, railcrash.Result]:
    """Median wall time of `railcrash.run(scenario)` over `repeats` runs after a warm-up, s."""
    result = railcrash.run(scenario)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = railcrash.run(scenario)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result
