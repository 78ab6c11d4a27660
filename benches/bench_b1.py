"""Benchmark B1 (benches/b1/README.md is its spec): railcrash against the plain numba loop
that is its oracle, in one process, interleaved repeats, with the issue's targets as ratios.

    pip install numba && python benches/bench_b1.py [--rounds 5] [--repeats 15]

Prints, per round, the median time of one B1 run for the oracle and for railcrash (the
preset ``b1``: the spec's laws exactly, per-step coupler peaks, 1 ms output), the ratio,
reference-1d at the engine's own step against the oracle's B1 run, and the agreement:
peak forces, strokes and final velocities. Conventions differ only in what is reported,
and the script converts: the oracle's peaks leave out its final force evaluation (so
railcrash's are taken from a run one step shorter) and its velocities are half a step
behind (railcrash's whole-step velocity less dt/2 of the final acceleration).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent / "b1"))

import b1_common as C  # noqa: E402
import b1_numba  # noqa: E402
from _timing import median_time  # noqa: E402

import railcrash  # noqa: E402
from railcrash import presets  # noqa: E402

CPL = [f"car{j + 1}-car{j + 2}" for j in range(C.N_CPL)]


def half_step_velocities(r: railcrash.Result, dt: float) -> np.ndarray:
    """v(N − ½) = v(N) − dt/2 · a(N), a from the element forces at the last sample."""
    fc = np.array([r.force(n)[-1] for n in CPL])
    f = np.zeros(C.N_CARS)
    f[:-1] += fc
    f[1:] -= fc
    f[0] -= r.force("front.absorber")[-1]
    v = np.array([r.velocity(f"car{i + 1}")[-1] for i in range(C.N_CARS)])
    return v - 0.5 * dt * f / C.MASS


def agreement() -> float:
    o = b1_numba.run_one()
    s = presets.b1()
    full = railcrash.run(s)
    short = railcrash.run(s.replace(end_time=s.end_time - C.DT, output_interval=C.DT))
    cp = {c["name"]: c for c in short.summary()["couplers"]}
    sm = full.summary()
    rows = [("wall peak force", [o["fpeak_w"]], [short.summary()["front"]["devices"][0]["max_force"]])]
    rows.append(("coupler peak forces", o["fpeak_c"], [cp[n]["max_force"] for n in CPL]))
    strokes = {c["name"]: c["max_stroke"] for c in sm["couplers"]}
    rows.append(("coupler strokes", o["smax_c"], [strokes[n] for n in CPL]))
    rows.append(("wall crush", [o["smax_w"]], [sm["front"]["crush"]]))
    rows.append(("final velocities", o["v_final"], half_step_velocities(full, C.DT)))
    worst = 0.0
    print("agreement with the oracle (largest relative difference):")
    for name, a, b in rows:
        a, b = np.asarray(a, float), np.asarray(b, float)
        d = float(np.max(np.abs(b - a) / np.maximum(np.abs(a), 1e-12)))
        worst = max(worst, d)
        print(f"  {name:<22} {d:.1e}")
    return worst


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--repeats", type=int, default=15)
    args = p.parse_args()
    worst = agreement()
    b1 = presets.b1()
    ref = presets.get("reference-1d")
    b1_numba.run_one()  # compile
    railcrash.run(b1)
    ratios_b1, ratios_ref = [], []
    print(
        f"\n{'round':>5} {'oracle B1':>10} {'railcrash B1':>13} {'ratio':>6} {'reference-1d':>13} {'/ oracle B1':>11}"
    )
    for k in range(args.rounds):
        to = median_time(b1_numba.run_one, args.repeats)
        tr = median_time(lambda: railcrash.run(b1), args.repeats)
        tref = median_time(lambda: railcrash.run(ref), args.repeats)
        ratios_b1.append(tr / to)
        ratios_ref.append(tref / to)
        print(
            f"{k + 1:>5} {to * 1e3:8.2f} ms {tr * 1e3:10.2f} ms {tr / to:6.2f} {tref * 1e3:10.2f} ms {tref / to:11.2f}"
        )
    steps = round(b1.end_time / b1.dt)
    print(f"\nB1, {C.N_CARS} cars, {steps} steps; median over rounds:")
    print(
        f"  railcrash / oracle on B1:            {statistics.median(ratios_b1):.2f}  (target at most 1.0, moonshot 0.5)"
    )
    print(f"  reference-1d (own dt) / oracle B1:   {statistics.median(ratios_ref):.2f}  (target at most 0.3)")
    print(f"  agreement: largest relative difference {worst:.1e} (target 1e-9)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
