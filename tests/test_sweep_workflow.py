"""The workflow around a sweep (issue 28, items 1 to 3): the grid is checked whole before
its first run, output paths before any computing, and a store is a dataset that pandas
and pyarrow read as it is. The command-line cases run through a real process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import railcrash
from railcrash.errors import ScenarioError


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "railcrash.cli", *args], capture_output=True, text=True)


def test_a_grid_with_invalid_variants_is_refused_before_its_first_run_listing_them():
    """A tube force below the buffer force breaks the staged law's rule: the sweep is
    refused whole, naming the runs, their inputs and the rule, before anything runs; asked
    to skip them, it runs the others and records them as invalid."""
    s = railcrash.presets.get("reference-1d")
    vary = {"couplers.tube_force": [0.8e6, 1.6e6, 1.2e6], "speed": [5.0, 6.0]}
    with pytest.raises(ScenarioError) as e:
        railcrash.sweep(s, vary, progress=False)
    text = str(e.value)
    assert "2 of 6 variants are invalid" in text
    assert "run 0 (couplers.tube_force=800000, speed=5)" in text
    assert "train.interfaces[0].coupler.law.tube_force = 800000: expected at least buffer_force" in text
    df = railcrash.sweep(s, vary, progress=False, on_invalid="skip")
    assert list(df["status"]).count("invalid") == 2 and list(df["status"]).count("ok") == 4


def test_nan_in_a_range_and_a_field_varied_twice_are_refused():
    s = railcrash.presets.get("reference-1d")
    with pytest.raises(ScenarioError, match=r"finite numbers"):
        railcrash.sweep(s, {"speed": [float("nan"), 5.0]}, progress=False)
    with pytest.raises(ScenarioError, match=r"finite bounds"):
        railcrash.sweep(s, {"speed": (float("nan"), 9.0)}, method="lhs", samples=4, progress=False)
    with pytest.raises(ScenarioError, match=r"sets train\.interfaces\[0\]\.coupler\.law\.buckling_force, which"):
        railcrash.sweep(
            s,
            {"couplers.buckling_force": [4e6], "interfaces[0].coupler.law.buckling_force": [5e6]},
            progress=False,
        )
    p = _cli("sweep", "reference-1d", "--vary", "speed=3:9:2", "--vary", "speed=4:5:2")
    assert p.returncode == 2 and "varied twice" in p.stderr and "Traceback" not in p.stderr
    p = _cli("sweep", "reference-1d", "--vary", "speed=nan:9:5")
    assert p.returncode == 2 and "finite" in p.stderr


def test_the_command_line_refuses_an_invalid_grid_and_counts_each_status(tmp_path):
    p = _cli("sweep", "reference-1d", "--vary", "couplers.tube_force=0.8e6,1.6e6", "--out", str(tmp_path / "a.pq"))
    assert p.returncode == 2 and "1 of 2 variants are invalid" in p.stderr
    assert not (tmp_path / "a.pq").exists()
    p = _cli(
        "sweep",
        "reference-1d",
        "--vary",
        "couplers.tube_force=0.8e6,1.6e6",
        "--skip-invalid",
        "--out",
        str(tmp_path / "b.pq"),
    )
    from railcrash.cli import EXIT_FAILED_RUNS

    assert p.returncode == EXIT_FAILED_RUNS, p.stderr
    assert "ok 1" in p.stdout and "invalid 1" in p.stdout
    assert len(pd.read_parquet(tmp_path / "b.pq")) == 2


def test_output_paths_are_checked_before_anything_is_computed(tmp_path):
    """An output that cannot be written is refused at once (exit 4, naming it), before a
    run or a sweep is computed."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for args in (
        ["sweep", "reference-1d", "--vary", "speed=3:9:400", "--out", str(blocker / "s.parquet")],
        ["sweep", "reference-1d", "--vary", "speed=3:9:400", "--store", str(blocker)],
        ["run", "reference-3d", "--out", str(blocker)],
        ["run", "reference-3d", "--summary-json", str(tmp_path)],
    ):
        p = _cli(*args)
        assert p.returncode == 4, (args, p.stderr)
        assert "cannot use" in p.stderr and "Traceback" not in p.stderr
        assert "runs per minute" not in p.stdout and "railcrash —" not in p.stdout


def test_a_store_is_a_dataset_pandas_and_pyarrow_read_as_it_is(tmp_path):
    s = railcrash.presets.get("reference-1d")
    store = tmp_path / "s.parquet"
    df = railcrash.sweep(s, {"speed": [4.0, 5.0, 6.0]}, store=store, chunk_size=1, progress=False)
    import pyarrow.dataset as ds

    by_pandas = pd.read_parquet(store).sort_values("run", ignore_index=True)
    by_arrow = ds.dataset(store, format="parquet").to_table().to_pandas().sort_values("run", ignore_index=True)
    for other in (by_pandas, by_arrow):
        assert list(other["run"]) == [0, 1, 2]
        assert list(other["speed"]) == list(df["speed"])
    assert (store / "_sweep.json").exists()
    # A store written before the definition's rename resumes as before.
    (store / "_sweep.json").rename(store / "sweep.json")
    again = railcrash.sweep(s, {"speed": [4.0, 5.0, 6.0]}, store=store, chunk_size=1, progress=False)
    assert list(again["run"]) == [0, 1, 2] and (store / "_sweep.json").exists()
    assert not Path(store / "sweep.json").exists()


def test_messages_name_the_real_cause():
    """Issue 28, item 9: a tiny dt is named as dt, a recording too large is refused before
    a run is announced, a folder given as the scenario is called a folder, a NaN in a
    variant is refused as not finite, a store mismatch is invalid input (exit 2), and
    ``Scenario.from_dict`` answers with a ScenarioError."""
    s = railcrash.presets.get("reference-1d")
    with pytest.raises(ScenarioError, match=r"^dt = 0\.000000001: expected a run within max_element_steps"):
        railcrash.run(s.replace(dt=1e-9))
    with pytest.raises(ScenarioError, match=r"^output_interval = 0\.00000001: expected an interval that keeps"):
        railcrash.model_info(s.replace(output_interval=1e-8, end_time=2.0, max_element_steps=1e13))
    p = _cli("run", str(Path(__file__).parent))
    assert p.returncode == 2 and "a folder; expected a scenario TOML file" in p.stderr
    with pytest.raises(ScenarioError, match=r"speed = NaN: expected a finite number"):
        railcrash.compile(s).run({"speed": float("nan")})
    with pytest.raises(ScenarioError, match=r"^speed = -1\.0: "):
        railcrash.Scenario.from_dict({**s.model_dump(), "speed": -1.0})


def test_a_store_of_another_sweep_is_refused_as_invalid_input(tmp_path):
    store = str(tmp_path / "s.parquet")
    assert _cli("sweep", "single-absorber", "--vary", "speed=3:4:2", "--store", store).returncode == 0
    p = _cli("sweep", "single-absorber", "--vary", "speed=3:5:2", "--store", store)
    assert p.returncode == 2 and "different sweep" in p.stderr


# --- item 4: the metrics a sweep keeps ----------------------------------------------------
def test_a_sweep_keeps_each_criterion_s_verdict_stage_names_and_any_summary_field_by_path(tmp_path):
    """On the user's train against an identical standing train (EN 15227 scenario 1), a
    sweep's row holds what the same run's summary holds: each acceptance criterion's
    verdict as True/False, each car's mean deceleration (both units), each end's crush,
    the energy each unit and car absorbed, stages by name, and a field asked for by its
    path; the store keeps those types for pandas."""
    import user_train

    s = user_train.train_to_train()
    # The struck train's cars are B.C1 ...: names with dots, read whole.
    extra = ["cars.B.C1.max_deceleration_cfc60", "en15227.survival_space.B.C2.front.intrusion"]
    store = tmp_path / "s.parquet"
    df = railcrash.sweep(s, {"speed": [10.0]}, metrics=["*", *extra], store=store, progress=False)
    row = df.iloc[0]
    summary = railcrash.run(s).summary()
    acceptance = summary["en15227"]
    assert row["en15227.passed"] == acceptance["passed"] and row["en15227.complete"] == acceptance["complete"]
    assert df["en15227.passed"].dtype == "boolean"
    for d in acceptance["decelerations"]:  # both units' cars
        assert row[f"en15227.decelerations.{d['name']}.passed"] == d["passed"]
        assert row[f"cars.{d['name']}.mean_deceleration"] == d["mean_deceleration"]
    assert {d["unit"] for d in acceptance["decelerations"]} == {0, 1}
    for e in acceptance["survival_space"]:
        assert row[f"en15227.survival_space.{e['name']}.crush"] == e["crush"]
        assert row[f"en15227.survival_space.{e['name']}.passed"] == e["passed"]
    for u, unit in enumerate(summary["energy"]["by_unit"]["units"]):
        assert row[f"energy.by_unit.units[{u}].absorbed"] == unit["absorbed"]
        for c in unit["cars"]:
            assert row[f"energy.by_unit.units[{u}].cars.{c['name']}.absorbed"] == c["absorbed"]
    for c in summary["couplers"]:
        assert row[f"couplers.{c['name']}.stage_reached"] == c["stage_reached"]
    cars = {c["name"]: c for c in summary["cars"]}
    assert row[extra[0]] == cars["B.C1"]["max_deceleration_cfc60"]
    ends = {e["name"]: e for e in acceptance["survival_space"]}
    assert row[extra[1]] == ends["B.C2.front"]["intrusion"]
    assert df.attrs["units"][extra[0]] == "m/s²" and df.attrs["units"]["en15227.passed"].startswith("verdict")
    back = pd.read_parquet(store)
    assert back["en15227.passed"].dtype == "boolean" and back.iloc[0][extra[0]] == row[extra[0]]
    assert (
        back[f"couplers.{summary['couplers'][0]['name']}.stage_reached"].iloc[0]
        == summary["couplers"][0]["stage_reached"]
    )


def test_a_summary_path_that_is_not_there_is_refused_before_any_run_naming_what_is():
    s = railcrash.presets.get("reference-1d")
    with pytest.raises(ScenarioError) as e:
        railcrash.sweep(s, {"speed": [5.0]}, metrics=["cars.M9.mean_deceleration"], progress=False)
    assert "cars.M9.mean_deceleration" in str(e.value) and "M1, M2" in str(e.value)
    r = _cli("sweep", "reference-1d", "--vary", "speed=5", "--metrics", "energy.nope")
    assert r.returncode == 2 and "energy.nope" in r.stderr and "Traceback" not in r.stderr
