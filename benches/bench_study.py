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


if __name__ == "__main__":
    main()
