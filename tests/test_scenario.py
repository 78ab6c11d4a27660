"""The scenario schema, TOML files, presets, the result object and the CLI."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import pytest

import railcrash
from railcrash import presets
from railcrash.cli import main


@pytest.mark.parametrize("name", presets.names())
def test_toml_round_trip_is_exact(name, tmp_path):
    s = presets.get(name)
    path = tmp_path / "s.toml"
    s.to_toml(path)
    back = railcrash.Scenario.from_toml(path)
    assert back == s
    assert back.to_toml() == s.to_toml()


def test_scenarios_and_results_pickle():
    s = presets.single_absorber()
    assert pickle.loads(pickle.dumps(s)) == s
    r = railcrash.run(s)
    r2 = pickle.loads(pickle.dumps(r))
    assert r2.summary() == r.summary()


def test_scenario_is_frozen():
    s = presets.single_absorber()
    with pytest.raises(ValueError, match="frozen"):
        s.speed = 1.0  # type: ignore[misc]


def test_malformed_toml_names_line_and_column():
    with pytest.raises(railcrash.ScenarioError) as e:
        railcrash.Scenario.from_toml("speed = 6.9\ntrain = {cars = [}\n")
    assert "line 2" in str(e.value) and "column" in str(e.value)


def test_nested_law_error_names_the_full_path():
    s = presets.reference_1d()
    data = s.model_dump()
    data["train"]["interfaces"][2]["coupler"]["law"]["buckling_force"] = 1.0e6
    with pytest.raises(railcrash.ScenarioError) as e:
        railcrash.Scenario.parse(data)
    msg = str(e.value)
    assert "train.interfaces[2].coupler.law.buckling_force = 1000000" in msg, msg
    assert "tube_force" in msg
    assert e.value.errors[0]["field"] == "train.interfaces[2].coupler.law.buckling_force"


@pytest.mark.parametrize(
    "path,value,fragment",
    [
        (("train", "cars", 3, "mass"), -5.0, "train.cars[3].mass"),
        (("speed",), float("nan"), "speed"),
        (("end_time",), 0.0, "end_time"),
        (("train", "front", 0, "gap"), -0.1, "train.front[0].gap"),
        (("train", "cars"), [], "train.cars"),
    ],
)
def test_bad_fields_name_their_path(path, value, fragment):
    data = presets.reference_1d().model_dump()
    target = data
    for p in path[:-1]:
        target = target[p]
    target[path[-1]] = value
    with pytest.raises(railcrash.ScenarioError) as e:
        railcrash.Scenario.parse(data)
    assert fragment in str(e.value)


def test_interface_count_must_match_the_cars():
    t = presets.reference_train()
    with pytest.raises(railcrash.ScenarioError) as e:
        railcrash.Train(cars=t.cars, interfaces=t.interfaces[:3])
    assert "interfaces" in str(e.value) and "7" in str(e.value)


def test_unknown_preset_suggests_the_closest():
    with pytest.raises(railcrash.ScenarioError) as e:
        presets.get("reference1d")
    assert "reference-1d" in str(e.value)


def test_run_rejects_a_non_scenario():
    with pytest.raises(railcrash.ScenarioError):
        railcrash.run({"speed": 1})  # type: ignore[arg-type]


def test_summary_is_json_ready_and_complete():
    s = railcrash.run(presets.reference_1d()).summary()
    json.dumps(s)
    assert {"couplers", "front", "cars", "energy", "events"} <= s.keys()
    assert {"name", "max_force", "max_stroke", "stage_reached"} <= s["couplers"][0].keys()
    assert {"max_force", "crush"} <= s["front"].keys()
    assert {"name", "max_deceleration", "mean_deceleration"} <= s["cars"][0].keys()
    assert {"initial", "final_kinetic", "stored", "dissipated", "balance_error"} <= s["energy"].keys()
    assert {"time", "kind", "where"} <= s["events"][0].keys()
    # Energy terms add up: kinetic + stored + dissipated = initial (to the balance error),
    # with the kinetic energy the balance counts (of the half-step velocities; it differs
    # from the whole-step one by dt²·ΣF²/8m).
    e = s["energy"]
    assert e["balance_kinetic"] + e["stored"] + e["dissipated"] == pytest.approx(
        e["initial"] * (1 + e["balance_error"]), rel=1e-9
    )
    assert e["balance_kinetic"] == pytest.approx(e["final_kinetic"], rel=1e-3)


def test_dataframe_export():
    pd = pytest.importorskip("pandas")
    r = railcrash.run(presets.single_absorber())
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == len(r.time)
    assert "force:front.absorber" in df.columns
    assert df.attrs["units"]["force:front.absorber"] == "N"


def test_cli_runs_the_reference_by_default(capsys, tmp_path):
    out = tmp_path / "s.json"
    assert main(["run", "--summary-json", str(out), "--out", str(tmp_path / "res")]) == 0
    text = capsys.readouterr().out
    assert "reference-1d" in text and "M1-M2" in text and "Energy" in text
    summary = json.loads(out.read_text())
    assert summary["scenario"] == "reference-1d"
    assert (tmp_path / "res" / "channels.npz").is_file()
    # The main job runs the reference until its collision is over, and saves what it ran.
    saved = railcrash.Scenario.from_toml(tmp_path / "res" / "scenario.toml")
    assert saved == presets.until_over(presets.reference_1d()) and summary["en15227"]["complete"]


def test_cli_runs_a_toml_file(capsys, tmp_path):
    path = tmp_path / "mine.toml"
    presets.single_absorber().to_toml(path)
    assert main(["run", str(path)]) == 0
    assert "single-absorber" in capsys.readouterr().out


def test_cli_reports_bad_input_with_exit_code_2(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(presets.single_absorber().to_toml().replace("mass = 50000.0", "mass = -1.0"))
    assert main(["run", str(path)]) == 2
    assert "train.cars[0].mass" in capsys.readouterr().err


def test_cli_presets_lists_every_preset(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    for name in presets.names():
        assert name in out


def test_console_script_is_installed():
    r = subprocess.run([sys.executable, "-m", "railcrash.cli", "presets"], capture_output=True, text=True, check=True)
    assert "reference-1d" in r.stdout


def test_toml_writes_a_curves_points_as_pairs_and_reads_back_the_same():
    s = railcrash.presets.get("reference-3d")
    text = s.to_toml()
    assert "    [0.01, 4000000.0]," in text
    assert railcrash.Scenario.from_toml(text) == s


def test_a_key_error_inside_a_preset_is_not_an_unknown_preset(monkeypatch):
    """presets.get caught every KeyError, so a bug inside a preset's builder read as
    "unknown preset": only the name is looked up now."""

    def broken():
        return {}["missing"]

    monkeypatch.setitem(presets.PRESETS, "broken", ("a preset with a bug", broken))
    with pytest.raises(KeyError, match="missing"):
        presets.get("broken")
    with pytest.raises(railcrash.ScenarioError, match="did you mean 'broken'"):
        presets.get("brokn")


def test_importing_railcrash_does_not_import_the_study():
    """The study (calibration, ensembles, report) is imported when it is asked for, as
    ``railcrash.calibrate`` still is (issue 31, item 4)."""
    import subprocess
    import sys

    code = "import sys, railcrash; print(any(m.startswith('railcrash.study') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    assert railcrash.calibrate.__name__ == "calibrate"
