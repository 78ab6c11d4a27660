"""What decides the lateral mode: the reference study's four models over the coupler joints'
yaw spring × the free gap at which neighbouring car bodies meet × the sign of a seeded
imperfection, and where each derails.

    python examples/joint_map.py [--out joint_map.png] [--json joint_map.json]

Each point is one multibody run (0.6 s) of preset reference-model-n with every coupler's yaw
joint on a linear spring k and every interface's car bodies meeting after the gap (or
never), the second car set 1 mm to the left or to the right at the start
(``railcrash.study.joint_map``). The runs release the GIL and go one per core. No default is
chosen from this map: it shows which unknowns the outcome hangs on, for the calibration to
settle. The dashed line is the coupler check's kink load (``railcrash.study.design.kink_check``):
joints to its right hold the bar straight at the force it must carry, before any contact.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from railcrash.study import joint_map

STIFFNESSES = (0.0, 0.25e6, 0.5e6, 1.0e6, 1.5e6, 2.0e6, 3.0e6, 4.0e6, 6.0e6, 8.0e6)
"""Yaw-joint springs, N·m/rad."""
GAPS = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, None)
"""End gaps, m (None: the car bodies never meet)."""


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--out", default="joint_map.png")
    p.add_argument("--json", default=None, help="also write every point's numbers here")
    args = p.parse_args()
    points = joint_map(joint_stiffnesses=STIFFNESSES, end_gaps=GAPS)
    if args.json:
        with open(args.json, "w") as f:
            json.dump([pt.as_dict() for pt in points], f, indent=1)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    models = sorted({pt.model for pt in points})
    seeds = sorted({pt.seed for pt in points}, reverse=True)
    at = {(pt.model, pt.joint_stiffness, pt.end_gap, pt.seed): pt for pt in points}
    top = max(pt.derailed for pt in points) or 1
    fig, axes = plt.subplots(
        len(seeds), len(models), figsize=(4.2 * len(models), 3.6 * len(seeds)), sharex=True, sharey=True, squeeze=False
    )
    x = np.arange(len(STIFFNESSES))
    y = np.arange(len(GAPS))
    for i, seed in enumerate(seeds):
        for j, n in enumerate(models):
            ax = axes[i, j]
            grid = np.array([[at[(n, k, g, seed)].derailed for k in STIFFNESSES] for g in GAPS], dtype=float)
            im = ax.pcolormesh(x, y, grid, cmap="Reds", vmin=0, vmax=top, shading="nearest")
            for gi, g in enumerate(GAPS):
                for ki, k in enumerate(STIFFNESSES):
                    pt = at[(n, k, g, seed)]
                    label = "E" if pt.error else f"{pt.lateral_buckling * 1e3:.0f}"
                    ax.text(
                        ki,
                        gi,
                        label,
                        ha="center",
                        va="center",
                        fontsize=6,
                        color="white" if pt.derailed > 0.6 * top else "black",
                    )
            # The kink check: the smallest spring whose kink load exceeds the check force.
            held = [
                ki
                for ki, k in enumerate(STIFFNESSES)
                if at[(n, k, GAPS[0], seed)].kink_load > at[(n, k, GAPS[0], seed)].check_force
            ]
            if held:
                ax.axvline(held[0] - 0.5, color="k", ls="--", lw=1)
            ax.set_title(f"Model {n}, seed {seed * 1e3:+.0f} mm", fontsize=10)
            if i == len(seeds) - 1:
                ax.set_xticks(x, [f"{k / 1e6:g}" for k in STIFFNESSES], fontsize=7)
                ax.set_xlabel("yaw joint spring, MN·m/rad")
            if j == 0:
                ax.set_yticks(y, ["never" if g is None else f"{g:g}" for g in GAPS], fontsize=7)
                ax.set_ylabel("end gap, m")
    fig.colorbar(
        im,
        ax=axes,
        label="derailed wheelsets (cell text: largest lateral buckling, mm; E: the run stopped)",
        shrink=0.8,
    )
    fig.suptitle(f"What decides the lateral mode: {len(points)} multibody runs of the reference study's models")
    fig.savefig(args.out, dpi=110, bbox_inches="tight")
    derailing = sorted({pt.model for pt in points if pt.derailed})
    stopped = [pt for pt in points if pt.error]
    print(
        f"{len(points)} runs; models that derail somewhere: {derailing or 'none'}; {len(stopped)} runs stopped"
        + (f" (e.g. Model {stopped[0].model}: {stopped[0].error[:100]})" if stopped else "")
        + f"; wrote {args.out}"
    )
    for n in models:
        for g in GAPS:
            both = [k for k in STIFFNESSES if all(at[(n, k, g, sd)].derailed for sd in seeds)]
            split = [k for k in STIFFNESSES if len({at[(n, k, g, sd)].derailed > 0 for sd in seeds}) > 1]
            label = "never" if g is None else f"{g:g} m"
            mn = lambda ks: ", ".join(f"{k / 1e6:g}" for k in ks) or "none"  # noqa: E731
            print(
                f"  Model {n}, end gap {label}: derails for both seeds at {mn(both)} MN·m/rad; "
                f"for one seed only at {mn(split)}"
            )


if __name__ == "__main__":
    main()
