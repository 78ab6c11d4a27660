"""Sweeps: batch results identical to single runs for any thread count and chunking,
failed variants that do not lose the others, a store that resumes without loss or
duplicates (after a SIGKILL too), and the same rows through executors and Dask."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest

import railcrash
from railcrash.errors import ScenarioError, StoreMismatch
from railcrash.sweep import design, resolve_path, run_table, with_values

VARY = {"couplers.buckling_force": [4.0e6, 4.5e6, 5.0e6], "speed": [4.0, 6.9444]}


def base() -> railcrash.Scenario:
    return railcrash.presets.get("reference-1d")


def same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns)
    cols = [c for c in a.columns if c not in ("run", "message")]
    pd.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)  # exact, NaN == NaN


def test_batch_is_bit_identical_for_any_threads_and_chunking():
    s = base()
    ref = railcrash.sweep(s, VARY, threads=1, chunk_size=1000, progress=False)
    for threads, chunk in [(2, 1000), (4, 2), (1, 1)]:
        same(railcrash.sweep(s, VARY, threads=threads, chunk_size=chunk, progress=False), ref)
    # ... and equal to a plain loop of single runs through railcrash.run.
    for _, row in ref.iterrows():
        single = s.replace(
            speed=row["speed"],
            train=s.train.replace(
                interfaces=[
                    itf.replace(
                        coupler=itf.coupler.replace(
                            law=itf.coupler.law.replace(buckling_force=row["couplers.buckling_force"])
                        )
                    )
                    for itf in s.train.interfaces
                ]
            ),
        )
        sm = railcrash.run(single).summary()
        for c in sm["couplers"]:
            assert row[f"couplers.{c['name']}.max_force"] == c["max_force"]
            assert row[f"couplers.{c['name']}.max_stroke"] == c["max_stroke"]
        assert row["front.crush"] == sm["front"]["crush"]
        assert row["energy.balance_error"] == sm["energy"]["balance_error"]


def test_multibody_batch_is_bit_identical_across_threads():
    s = railcrash.presets.get("reference-3d").replace(end_time=0.15)
    vary = {"cars[1].rear_sides.right": [0.8, 0.9, 1.0], "speed": [6.9444]}
    a = railcrash.sweep(s, vary, threads=1, progress=False)
    b = railcrash.sweep(s, vary, threads=2, chunk_size=1, progress=False)
    same(a, b)
    assert (a["status"] == "ok").all()


def test_a_failed_variant_records_why_and_the_others_complete():
    df = railcrash.sweep(base(), {"cars[2].mass": [52e3, -1.0, 60e3]}, progress=False, on_invalid="skip")
    assert list(df["status"]) == ["ok", "invalid", "ok"]
    assert "mass" in df["message"][1]
    assert np.isnan(df["front.crush"][1]) and not np.isnan(df["front.crush"][2])
    # A worker reuses its copy of the base from row to row: the row after a failed one is
    # the run it would be alone.
    alone = railcrash.sweep(base(), {"cars[2].mass": [60e3]}, threads=1, progress=False)
    one_worker = railcrash.sweep(
        base(), {"cars[2].mass": [52e3, -1.0, 60e3]}, threads=1, progress=False, on_invalid="skip"
    )
    same(one_worker.iloc[2:].reset_index(drop=True).drop(columns="run"), alone.drop(columns="run"))
    unstable = railcrash.sweep(base(), {"dt": [1e-5, 1.0]}, progress=False, on_invalid="skip")
    assert list(unstable["status"]) == ["ok", "invalid"]
    assert "time step" in unstable["message"][1]


def test_paths_resolve_and_bad_ones_are_named():
    spec = base().to_spec()
    assert resolve_path(spec, "couplers.buckling_force")[0] == "train.interfaces[0].coupler.law.buckling_force"
    assert len(resolve_path(spec, "couplers.mass")) == 7 and resolve_path(spec, "couplers.mass")[0].endswith(
        "coupler.mass"
    )
    assert resolve_path(spec, "cars[1].rear_sides.right") == ["train.cars[1].rear_sides.right"]
    with pytest.raises(ScenarioError, match="did you mean"):
        resolve_path(spec, "sped")
    with pytest.raises(ScenarioError, match="number"):
        resolve_path(spec, "train.cars")
    assert resolve_path(spec, "interfaces.end_gap") == [f"train.interfaces[{i}].end_gap" for i in range(7)]


def test_with_values_sets_each_path_once_and_validates_the_whole():
    s = base()
    t = with_values(s, {"interfaces.end_gap": 0.8, "cars[2].mass": 40_000.0, "vehicle.yaw_hinge.friction_arm": 0.0075})
    assert [i.end_gap for i in t.train.interfaces] == [0.8] * 7
    assert t.train.cars[2].mass == 40_000.0 and t.train.cars[1].mass == s.train.cars[1].mass
    assert t.vehicle.yaw_hinge.friction_arm == 0.0075 and s.vehicle.yaw_hinge.friction_arm != 0.0075, "a copy"
    with pytest.raises(ScenarioError, match=r"^set = 'vehicle.yaw_hinge.friction_am'.*did you mean"):
        with_values(s, {"vehicle.yaw_hinge.friction_am": 0.0075})
    with pytest.raises(ScenarioError, match=r"friction_arm = -1"):
        with_values(s, {"vehicle.yaw_hinge.friction_arm": -1.0})


def test_designs():
    names, t = design({"a": [1, 2, 3], "b": [10, 20]})
    assert names == ["a", "b"] and t.shape == (6, 2)
    _, z = design({"a": [1, 2], "b": [3, 4]}, method="list")
    assert z.tolist() == [[1, 3], [2, 4]]
    _, r1 = design({"a": (0, 1), "b": (5, 6)}, method="random", samples=50, seed=3)
    _, r2 = design({"a": (0, 1), "b": (5, 6)}, method="random", samples=50, seed=3)
    assert np.array_equal(r1, r2) and r1[:, 0].min() >= 0 and r1[:, 1].max() <= 6
    _, lhs = design({"a": (0, 1), "b": (0, 10)}, method="lhs", samples=20, seed=1)
    # Latin hypercube: every one of the 20 strata of each input holds exactly one run.
    assert sorted(np.floor(lhs[:, 0] * 20).astype(int)) == list(range(20))
    assert sorted(np.floor(lhs[:, 1] * 2).astype(int)) == list(range(20))


def test_store_resumes_without_loss_or_duplicates(tmp_path):
    store = tmp_path / "sweep.parquet"
    first = railcrash.sweep(base(), VARY, store=store, chunk_size=2, progress=False)
    assert len(first) == 6 and list(first["run"]) == list(range(6))
    parts = sorted(store.glob("part-*.parquet"))
    assert len(parts) == 3
    stamps = {p.name: p.stat().st_mtime_ns for p in parts}
    parts[1].unlink()  # as if the sweep had been interrupted before this chunk
    again = railcrash.sweep(base(), VARY, store=store, chunk_size=2, progress=False)
    same(again, first)
    for p in store.glob("part-*.parquet"):
        if p.name != parts[1].name:
            assert p.stat().st_mtime_ns == stamps[p.name], "finished chunks are not recomputed"
    with pytest.raises(StoreMismatch):
        railcrash.sweep(base(), {"speed": [5.0]}, store=store, progress=False)
    # Without a chunk size the rerun takes the store's own, whatever the default is now.
    parts[0].unlink()
    same(railcrash.sweep(base(), VARY, store=store, progress=False), first)
    assert len(list(store.glob("part-*.parquet"))) == 3


@pytest.mark.slow
def test_store_survives_a_killed_process(tmp_path):
    store = tmp_path / "killed.parquet"
    script = textwrap.dedent(f"""
        import numpy as np, railcrash
        railcrash.sweep(railcrash.presets.get("reference-1d"), {{"speed": np.linspace(3, 9, 400)}},
                        store={str(store)!r}, chunk_size=20, threads=1, progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.time() + 120
    while time.time() < deadline and len(list(store.glob("part-*.parquet"))) < 2:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = len(list(store.glob("part-*.parquet")))
    assert 2 <= done_before
    df = railcrash.sweep(base(), {"speed": np.linspace(3, 9, 400)}, store=store, chunk_size=20, progress=False)
    assert list(df["run"]) == list(range(400))
    assert (df["status"] == "ok").all()
    # Every row equals the same sweep run without interruption.
    same(df, railcrash.sweep(base(), {"speed": np.linspace(3, 9, 400)}, chunk_size=20, progress=False))
    # A part half-written when the process died stays a hidden temporary: never read.
    assert all(p.name.startswith(".part-") for p in store.iterdir() if p.suffix == ".tmp")


def test_any_executor_gives_the_same_rows():
    ref = railcrash.sweep(base(), VARY, chunk_size=2, progress=False)
    with ThreadPoolExecutor(2) as ex:
        same(railcrash.sweep(base(), VARY, chunk_size=2, executor=ex, progress=False), ref)


def test_dask_local_cluster_gives_the_same_rows():
    distributed = pytest.importorskip("distributed")
    ref = railcrash.sweep(base(), VARY, chunk_size=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            got = railcrash.sweep(base(), VARY, chunk_size=2, executor=client, threads=1, progress=False)
    same(got, ref)


def test_run_table_pickles_its_inputs_and_outputs():
    import pickle

    spec = base().to_spec()
    out = run_table(spec, ["speed"], np.array([[5.0]]))
    back = pickle.loads(pickle.dumps(out))
    assert back["status"] == ["ok"] and np.array_equal(back["metrics"], out["metrics"])
    assert pickle.loads(pickle.dumps(spec)) == spec


def test_channels_are_kept_downsampled_and_stored(tmp_path):
    s = base()
    df = railcrash.sweep(
        s,
        {"speed": [5.0, 6.0]},
        channels=["time", "force:M1-M2"],
        channel_every=10,
        store=tmp_path / "ch.parquet",
        progress=False,
    )
    single = railcrash.run(s.replace(speed=6.0))
    np.testing.assert_array_equal(np.asarray(df["channel:force:M1-M2"][1]), single.force("M1-M2")[::10])
    np.testing.assert_array_equal(np.asarray(df["channel:time"][1]), single.time[::10])
    bad = railcrash.sweep(s, {"speed": [5.0]}, channels=["force:nowhere"], progress=False)
    assert bad["status"][0] == "invalid" and "channels" in bad["message"][0]


@pytest.mark.parametrize("name", ["reference-1d", "reference-3d"])
def test_a_sweep_frame_names_every_metrics_unit_and_the_stage_names(name):
    s = railcrash.presets.get(name).model_copy(update={"end_time": 0.01})
    df = railcrash.sweep(s, {"speed": [5.0]}, progress=False)
    units = df.attrs["units"]
    metrics = [c for c in df.columns if c not in ("run", "status", "message", "speed")]
    assert set(units) == set(metrics), "a metric without a unit, or a unit for a column that is not one"
    assert units["front.max_force"] == "N" and units["front.crush"] == "m"
    assert all(units[c] == "m/s²" for c in metrics if c.endswith("max_deceleration"))
    assert all(units[c] == "rad" for c in metrics if c.endswith(("yaw_max", "pitch_max")))
    assert df.attrs["stages"][4] == "buckling"


def test_a_resumed_sweeps_progress_starts_at_the_runs_already_done(tmp_path, monkeypatch):
    """Resumed with half its chunks in the store, the bar starts at that half and ends at
    the whole (it ended at the share that was left)."""
    import importlib

    sw = importlib.import_module("railcrash.sweep")  # the module: railcrash.sweep is the function
    seen = {}

    def spy(n_chunks, n_runs, show, done=0):
        seen.update(n_runs=n_runs, done=done, added=0)

        def update(k):
            if k is not None:
                seen["added"] += k

        return update

    s = railcrash.presets.get("single-absorber")
    vary = {"speed": np.linspace(1.0, 8.0, 8)}
    store = tmp_path / "store"
    railcrash.sweep(s, vary, store=store, chunk_size=2)
    parts = sorted(store.glob("part-*.parquet"))
    for p in parts[2:]:
        p.unlink()
    monkeypatch.setattr(sw, "_progress", spy)
    railcrash.sweep(s, vary, store=store, chunk_size=2)
    assert seen["done"] == 4 and seen["done"] + seen["added"] == seen["n_runs"] == 8


def test_the_progress_of_a_default_sweep_moves_in_steps_of_about_one_percent(monkeypatch):
    """A 1000-run 1D sweep ran as one 2000-run chunk, so its bar jumped from 0 to 100 %.
    Chunks are now about a hundredth of the sweep within bounds: 10 chunks of 100 here."""
    import importlib

    sw = importlib.import_module("railcrash.sweep")
    steps: list[int] = []

    def spy(n_chunks, n_runs, show, done=0):
        return lambda k: steps.append(k) if k is not None else None

    monkeypatch.setattr(sw, "_progress", spy)
    railcrash.sweep(railcrash.presets.get("single-absorber"), {"speed": np.linspace(1.0, 8.0, 1000)})
    assert len(steps) == 10 and sum(steps) == 1000
    assert sw.default_chunk_size(10**6, "longitudinal") == 2000  # a lost chunk stays cheap
    # A 3D chunk is at least 16 runs (a few per cent of it for its batch's probe and frame).
    assert sw.default_chunk_size(1000, "multibody") == 16
    assert sw.default_chunk_size(3000, "multibody") == 30
