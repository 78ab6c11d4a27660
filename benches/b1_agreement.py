"""B1 (benches/b1/, its README is the spec) expressed in railcrash as closely as the schema
allows, against the plain numba loop that is its oracle: peak forces, strokes and final
velocities side by side, and what railcrash still cannot express.

    pip install numba && python benches/b1_agreement.py

What differs by construction (the schema cannot say it yet):
- the 1 mm ramps (coupler 1000 -> 1500 kN, wall 0 -> 2100 kN) are 5 mm and 21 mm: an
  unloading stiffness (100 kN/mm) below a loading slope is refused;
- B1's coupler damper acts only while the coupler carries force and never pulls;
  railcrash's nearest is a parallel viscous damper (an end contact) that acts always;
- railcrash reports whole-step velocities, the oracle half-step ones (a dt/2 offset).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "b1"))

import b1_common as C  # noqa: E402
import b1_numba  # noqa: E402

import railcrash  # noqa: E402
from railcrash import Car, Coupler, Device, Interface, Scenario, Train  # noqa: E402
from railcrash.laws import Crush, PiecewiseLinear, SpringDamper, StiffnessUnloading  # noqa: E402


def b1_scenario(fmax: float = C.FMAX, v0: float = C.V0_KMH / 3.6) -> Scenario:
    ramp = (C.FCT - C.F1) / C.KU  # the steepest ramp the unloading line allows, m
    x3 = C.X2 + (fmax - C.FCT) / C.K3
    coupler = PiecewiseLinear(
        points=[(0.0, 0.0), (C.X1, C.F1), (C.X1 + ramp, C.FCT), (C.X2, C.FCT), (x3, fmax), (x3 + 1.0, fmax)],
        unloading=StiffnessUnloading(stiffness=C.KU),
    )
    wall = Crush(
        plateau_force=C.W_F,
        stroke=C.W_STROKE,
        initial_stiffness=C.W_KU,
        densification_stiffness=C.W_K,
        unloading_stiffness=C.W_KU,
    )
    damper = SpringDamper(stiffness=1e-6, damping=C.C_CPL)
    cars = [Car(name=f"car{i + 1}", mass=C.MASS) for i in range(C.N_CARS)]
    itf = Interface(coupler=Coupler(law=coupler, mass=0.0), end_contact=damper, end_gap=0.0)
    return Scenario(
        name="b1",
        speed=v0,
        train=Train.uniform(cars, itf, front=[Device(name="absorber", law=wall)]),
        end_time=C.T_END,
        dt=C.DT,
        output_interval=1e-3,
    )


def main() -> int:
    oracle = b1_numba.run_one()
    s = b1_scenario()
    r = railcrash.run(s)
    sm = r.summary()
    peaks = {c["name"]: c for c in sm["couplers"]}
    print(
        f"{'interface':>12} {'F peak oracle':>14} {'railcrash':>10} {'diff':>7}   {'stroke oracle':>13} {'railcrash':>10} {'diff':>7}"
    )
    rows = [("wall", oracle["fpeak_w"], sm["front"]["max_force"], oracle["smax_w"], sm["front"]["crush"])]
    for j in range(C.N_CPL):
        c = peaks[f"car{j + 1}-car{j + 2}"]
        f_total = max(r.force(c["name"]) + r.force(c["name"] + ".ends"))
        rows.append(
            (c["name"], oracle["fpeak_c"][j], max(c["max_force"], f_total), oracle["smax_c"][j], c["max_stroke"])
        )
    worst_f = worst_s = 0.0
    for name, fo, fr, so, sr in rows:
        df, ds = (fr - fo) / fo, (sr - so) / so
        worst_f, worst_s = max(worst_f, abs(df)), max(worst_s, abs(ds))
        print(
            f"{name:>12} {fo / 1e3:11.1f} kN {fr / 1e3:7.1f} kN {df * 100:+6.2f} %   {so * 1e3:10.1f} mm {sr * 1e3:7.1f} mm {ds * 100:+6.2f} %"
        )
    vo = oracle["v_final"]
    vr = [c["final_velocity"] for c in sm["cars"]]
    print("final velocities, m/s (oracle / railcrash):", " ".join(f"{a:.3f}/{b:.3f}" for a, b in zip(vo, vr)))
    print(f"largest difference: peak force {worst_f * 100:.2f} %, stroke {worst_s * 100:.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
