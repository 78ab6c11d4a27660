"""Design map: derailment and lateral buckling of the reference train over the coupler
buckling load × impact speed × the rear ends' left/right asymmetry.

    python examples/design_map.py [--out design_map.png] [--store DIR]

Each point is one multibody run of reference-3d (0.6 s); the sweep runs in Rust batches on
every core and, with --store, resumes where it stopped.
"""

from __future__ import annotations

import argparse

import numpy as np

import railcrash
from railcrash.presets import REAR_RIGHT_STRENGTH


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--out", default="design_map.png")
    p.add_argument("--store", default=None)
    args = p.parse_args()
    s = railcrash.presets.get("reference-3d")
    vary = {
        "couplers.buckling_force": np.linspace(3.5e6, 6.0e6, 11),
        "speed": np.array([15, 20, 25, 30, 35]) / 3.6,
        # The rear ends' right halves past their plastic onset (the presets weaken the
        # hardening only); REAR_RIGHT_STRENGTH gives the study's 7643 kN rear end.
        "cars.rear_sides.right": [1.0, 0.85, REAR_RIGHT_STRENGTH, 0.5],
    }
    df = railcrash.sweep(
        s, vary, store=args.store, metrics=["derailed_wheelsets", "max_lateral_buckling", "max_wheel_lift"]
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    strengths = vary["cars.rear_sides.right"]
    fig, axes = plt.subplots(2, len(strengths), figsize=(4 * len(strengths), 7), sharex=True, sharey=True)
    for j, k in enumerate(strengths):
        sub = df[np.isclose(df["cars.rear_sides.right"], k)]
        for i, (metric, label, cmap) in enumerate(
            [
                ("max_lateral_buckling", "largest lateral buckling, mm", "viridis"),
                ("derailed_wheelsets", "derailed wheelsets", "Reds"),
            ]
        ):
            grid = sub.pivot(index="speed", columns="couplers.buckling_force", values=metric)
            scale = 1e3 if metric == "max_lateral_buckling" else 1
            ax = axes[i, j]
            top = max(float(df[metric].max()) * scale, 1.0)
            im = ax.pcolormesh(
                grid.columns / 1e6,
                grid.index * 3.6,
                grid.to_numpy() * scale,
                cmap=cmap,
                shading="nearest",
                vmin=0.0,
                vmax=top,
            )
            fig.colorbar(im, ax=ax, label=label)
            if i == 0:
                ax.set_title(f"rear right half: {k:.0%} of the hardening")
            if i == 1:
                ax.set_xlabel("coupler buckling load, MN")
            if j == 0:
                ax.set_ylabel("impact speed, km/h")
    fig.suptitle(f"reference-3d design map: {len(df)} multibody runs")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"{len(df)} runs; wrote {args.out}")


if __name__ == "__main__":
    main()
