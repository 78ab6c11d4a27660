"""How a run's cost grows with the train and with the simulated time (prints figures; no
assertions). Issue 18 asks for cost linear in both.

    python benches/bench_scaling.py [--repeats N]

For each engine, times reference-1d and reference-3d (through a compiled handle, so that
the figure is the engine's and the result's, not the scenario's conversion) with the
train cut to 2 and 4 cars, as it is (8), and doubled to 16 (its cars repeated, renamed),
at 0.6 s; then the 8-car train at 0.3, 0.6 and 1.2 s. Prints each time per car and per
simulated second, as a ratio to the 8-car, 0.6 s run: 1.00 everywhere is linear.
"""

from __future__ import annotations

import argparse

from _timing import median_time

import railcrash
from railcrash import presets


def with_cars(s: railcrash.Scenario, n: int) -> railcrash.Scenario:
    """`s` with a train of `n` cars: its own cars cut or repeated (renamed), the interfaces
    between them taken in the same order."""
    cars, links = list(s.train.cars), list(s.train.interfaces)
    out_cars = [cars[i % len(cars)].model_copy(update={"name": f"C{i + 1}"}) for i in range(n)]
    out_links = [links[i % len(links)] for i in range(n - 1)]
    train = s.train.model_copy(update={"cars": out_cars, "interfaces": out_links})
    return s.replace(train=train, imperfections=[])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    args = p.parse_args()
    for name in ("reference-1d", "reference-3d"):
        base = presets.get(name).replace(imperfections=[])
        cases = [(n, 0.6) for n in (2, 4, 8, 16)] + [(8, t) for t in (0.3, 1.2)]
        per = {}
        for cars, end in cases:
            handle = railcrash.compile(with_cars(base, cars).replace(end_time=end))
            repeats = args.repeats * (20 if name == "reference-1d" else 1)
            per[(cars, end)] = median_time(handle.run, repeats) / (cars * end)
        ref = per[(8, 0.6)]
        print(f"{name}: time per car and simulated second, / the 8-car 0.6 s run ({ref * 1e3:.2f} ms per car-s)")
        for (cars, end), t in per.items():
            print(f"  {cars:2d} cars, {end:.1f} s: {t / ref:5.2f}")


if __name__ == "__main__":
    main()
