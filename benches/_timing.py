"""The timing loops the benchmark scripts share."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import railcrash


def median_time(fn: Callable[[], object], repeats: int, warm_up: bool = True) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls (after one untimed call), s."""
    if warm_up:
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench(scenario: railcrash.Scenario, repeats: int) -> tuple[float, railcrash.Result]:
    """Median wall time of `railcrash.run(scenario)` over `repeats` runs after a warm-up, s."""
    return median_time(lambda: railcrash.run(scenario), repeats), railcrash.run(scenario)
