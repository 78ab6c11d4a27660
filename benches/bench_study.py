"""Wall time of `railcrash study reference` (prints figures; no assertions).

    python benches/bench_study.py [--repeats N]

Times `railcrash.study.report.reference_study` end to end (the four models, the car-body test,
the hinge-restraint map, the figures and the files) and each part on its own, median of
repeats (the map runs on every core, the rest on one).
"""

from __future__ import annotations

import argparse
import tempfile

from _timing import median_time

import railcrash
from railcrash import presets
from railcrash.study import car_body_test, joint_map
from railcrash.study.report import reference_study


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    models = [presets.get(f"reference-model-{n}") for n in (1, 2, 3, 4)]
    parts = {
        "four models": lambda: [railcrash.run(s) for s in models],
        "car-body test (both ends)": lambda: car_body_test(models[2]),
        "joint map (192 runs)": lambda: joint_map(),
    }
    for label, fn in parts.items():
        print(f"  {label:<30} {median_time(fn, args.repeats):6.2f} s")
    with tempfile.TemporaryDirectory() as out:
        total = median_time(lambda: reference_study(out), args.repeats)
    print(f"railcrash study reference, end to end (with figures and files): {total:.2f} s (median of {args.repeats})")
    stepping(args.repeats)


ONE_STEP = """
import sys, tempfile, time
from railcrash import presets
if sys.argv[1] == "one":  # the study models with one step for all, as before issue 30's stepping
    presets.study_stepping = lambda s: s
from railcrash.study.report import reference_study
with tempfile.TemporaryDirectory() as out:
    t0 = time.perf_counter()
    reference_study(out)
    print(time.perf_counter() - t0)
"""


def stepping(rounds: int) -> None:
    """The whole study with the study models' two-rate stepping against one step for all,
    each in a fresh process, in turns."""
    import statistics
    import subprocess
    import sys

    times: dict[str, list[float]] = {"one": [], "two-rate": []}
    for _ in range(rounds):
        for k in times:
            out = subprocess.run([sys.executable, "-c", ONE_STEP, k], capture_output=True, text=True, check=True).stdout
            times[k].append(float(out.split()[-1]))
    one, two = (statistics.median(times[k]) for k in ("one", "two-rate"))
    print(
        f"the study, one step for all: {one:.1f} s; two-rate stepping: {two:.1f} s ({two / one:.2f}×), medians of {rounds}"
    )


if __name__ == "__main__":
    main()
