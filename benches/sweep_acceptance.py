"""Issue 6's acceptance run (prints what it did and how long it took; no assertions of
speed): a 10,000-run sweep of reference-1d and a 1,000-run sweep of reference-3d, each with
a progress bar and a Parquet store, killed with SIGKILL part-way and resumed, then checked
row by row against the same sweep on a Dask LocalCluster of two worker processes.

    python benches/sweep_acceptance.py [--dir DIR]
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

import railcrash

CASES = {
    "reference-1d": {
        "couplers.buckling_force": np.linspace(3.5e6, 6e6, 100).tolist(),
        "speed": np.linspace(3, 10, 100).tolist(),
    },
    "reference-3d": {
        "couplers.buckling_force": np.linspace(3.5e6, 6e6, 25).tolist(),
        "speed": np.linspace(3, 10, 40).tolist(),
    },
}


def killed_then_resumed(name: str, store: Path) -> float:
    script = textwrap.dedent(f"""
        import railcrash
        railcrash.sweep(railcrash.presets.get({name!r}), {CASES[name]!r}, store={str(store)!r}, progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    while len(list(store.glob("part-*.parquet"))) < 3:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = len(list(store.glob("part-*.parquet")))
    t0 = time.perf_counter()
    df = railcrash.sweep(railcrash.presets.get(name), CASES[name], store=store)
    wall = time.perf_counter() - t0
    n = len(df)
    assert list(df["run"]) == list(range(n)), "every row once"
    print(f"{name}: killed after {done} parts; resumed to {n} rows ({(df['status'] == 'ok').sum()} ok) in {wall:.1f} s")
    return wall


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--dir", default=None)
    args = p.parse_args()
    root = Path(args.dir or tempfile.mkdtemp(prefix="railcrash-acceptance-"))
    results = {}
    for name in CASES:
        store = root / f"{name}.parquet"
        killed_then_resumed(name, store)
        results[name] = railcrash.sweep(railcrash.presets.get(name), CASES[name], store=store, progress=False)
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        for name in CASES:
            t0 = time.perf_counter()
            df = railcrash.sweep(railcrash.presets.get(name), CASES[name], executor=client, threads=1, progress=False)
            wall = time.perf_counter() - t0
            ref = results[name]
            cols = [c for c in ref.columns if c not in ("status", "message")]
            same = np.array_equal(ref[cols].to_numpy(), df[cols].to_numpy(), equal_nan=True)
            print(
                f"{name} on a 2-worker Dask LocalCluster: {len(df)} rows in {wall:.1f} s, identical to the local store: {same}"
            )
    print(f"stores in {root}")


if __name__ == "__main__":
    main()
