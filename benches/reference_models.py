"""The four reference models at the defaults, one line each: the table the issues ask for.

    python benches/reference_models.py [--end-time 0.6] [--set PATH=NUMBER ...]

M2's lateral buckling (mm), the largest wheelset lateral displacement (mm), the largest wheel
lift (mm), the derailed wheelsets, each buckled coupler's pitch and yaw at its onset (deg,
beside the study's 0.79–1.84° pitch) and the energy balance error.
"""

from __future__ import annotations

import argparse
import time

import railcrash
from railcrash.sweep import with_values


def row(n: int, end_time: float, values: dict[str, float]) -> str:
    s = with_values(railcrash.presets.reference_model(n), values).replace(end_time=end_time)
    t0 = time.perf_counter()
    out = railcrash.run(s).summary()
    wall = time.perf_counter() - t0
    m2 = next(c for c in out["cars"] if c["name"] == "M2")
    ws = out["wheelsets"]
    lat = max(w["max_lateral"] for w in ws)
    lift = max(max(w["max_lift"]) for w in ws)
    onsets = [
        f"{c['name']} {c['buckling_onset']['pitch_deg']:+.2f}/{c['buckling_onset']['yaw_deg']:+.2f}"
        for c in out["couplers"]
        if c["buckling_onset"]
    ]
    derailed = out["derailed_wheelsets"]
    return (
        f"Model {n}: M2 buckling {m2['lateral_buckling'] * 1e3:7.2f} mm | wheelset lateral {lat * 1e3:6.2f} mm | "
        f"lift {lift * 1e3:6.2f} mm | derailed {len(derailed):2d} {','.join(derailed)[:60]} | "
        f"balance {out['energy']['balance_error']:+.1e} | {wall:.2f} s\n"
        f"         onset pitch/yaw deg: {'; '.join(onsets) or 'none'}"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--end-time", type=float, default=0.6)
    ap.add_argument("--set", action="append", default=[], metavar="PATH=NUMBER")
    ap.add_argument("--models", default="1,2,3,4")
    a = ap.parse_args()
    values = {k: float(v) for k, v in (x.split("=", 1) for x in a.set)}
    for n in map(int, a.models.split(",")):
        print(row(n, a.end_time, values))


if __name__ == "__main__":
    main()
