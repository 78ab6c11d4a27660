"""`railcrash study reference`: a self-contained report, its figures and numbers."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import railcrash
from railcrash.cli import main


@pytest.mark.slow
def test_study_writes_the_report_figures_and_numbers(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("jinja2")
    out = tmp_path / "report"
    assert main(["study", "reference", "--out", str(out), "--ensemble", "8"]) == 0
    # Each of its eight stages is told on stderr as it starts, in order.
    printed = capsys.readouterr()
    told = [line for line in printed.err.splitlines() if line.startswith("railcrash study: [")]
    assert [line.split("]")[0].split("[")[1] for line in told] == [f"{k}/8" for k in range(1, 9)]
    html = (out / "report.html").read_text()
    # Every finding is whole and its figures rounded (no message cut mid-word, no
    # 9.621404708847279e-4): a sentence that ends, parentheses that close.
    for f in json.loads((out / "study.json").read_text())["findings"]:
        assert f.endswith(".") and f.count("(") == f.count(")"), f
        assert not re.search(r"\d\.\d{6,}|\de-\d", f), f
    figures = ("coupler_forces.png", "wheel_lift.png", "plan_view.png", "energy.png", "car_body_test.png")
    for name in (*figures, "knife_edges.png"):
        assert (out / name).stat().st_size > 1000
        assert name in html
    assert html.count("data:image/png;base64,") == 6, "self-contained: every figure embedded"
    doc = json.loads((out / "study.json").read_text())
    assert set(doc["models"]) == {"1", "2", "3", "4"}
    for m in doc["models"].values():
        assert len(m["couplers"]) == 7 and len(m["cars"]) == 8 and len(m["bogie_lift"]) == 16
        assert abs(m["energy_balance_error"]) < 0.01
        # The coupler is part of it (the interface load comes from the sampled channels, the
        # coupler's peak from every step: a sharp peak may fall between samples).
        assert all(c["max_interface_load"] >= 0.95 * c["max_force"] for c in m["couplers"]), "the coupler is part of it"
    assert doc["car_body_test"]["rear"]["deflects_toward"] == "right"
    assert any(f.startswith("Models that derail") for f in doc["findings"])
    assert any("plastic onset" in f for f in doc["findings"])
    assert sum(f.startswith("Interface load") for f in doc["findings"]) == 1
    # The joint map: every model at every joint spring, end gap and seed sign, in the
    # numbers, the findings and the report.
    from railcrash.study import END_GAPS, JOINT_STIFFNESSES, SEEDS

    assert len(doc["joint_map"]) == 4 * len(JOINT_STIFFNESSES) * len(END_GAPS) * len(SEEDS)
    assert sum(f.startswith("Joint map") for f in doc["findings"]) == len(END_GAPS)
    assert "Joint map" in html and "Kink check" in html and "vehicle.face_friction" in html
    assert any(f.startswith("Coupler pitch at buckling onset") and "0.79–1.84°" in f for f in doc["findings"])
    # Calibration and prediction, labelled: the fitted targets, the predicted models, the
    # ensemble with every run counted.
    assert "Calibration and prediction" in html and "<b>Calibrated</b>" in html and "<b>Predicted</b>" in html
    assert {t["preset"] for t in doc["calibration"]["targets"]} == {"reference-model-3", "reference-model-4"}
    assert {t["preset"] for t in doc["prediction"]} == {"reference-model-1", "reference-model-2"}
    assert [e["model"] for e in doc["ensemble"]] == [1, 2, 3, 4] and all(e["runs"] == 8 for e in doc["ensemble"])
    # The knife edges, over the ensemble's first draws: P(derailment) against the end gap
    # and the fourth-stage force, each with its interval, and their findings.
    edges = doc["knife_edges"]
    assert edges["draws"] == 8 and "Knife edges" in html
    for p in edges["end_gap"] + edges["fourth_stage"]:
        assert p["runs"] == 8 and p["ci95"][0] <= p["p_derailment"] <= p["ci95"][1]
    assert sum(f.startswith("Knife edge") for f in doc["findings"]) == 2
    assert set(doc["stability"]) == {"1", "2", "3", "4"} and "Linearised stability" in html
    assert "published numbers beside railcrash" in html and "3,948 kN at 0.79° pitch" in html
    assert "Design recommendation" in printed.out


@pytest.mark.slow
def test_study_set_changes_every_model_and_is_recorded(tmp_path):
    """``--set`` reaches the runs, the car-body test and the coupler check: with the lateral
    pivot doubled, the check's joint offset doubles (it is pivot × turn of the same crush)
    and the car-body test's swing is 1 m × its turn."""
    pytest.importorskip("matplotlib")
    pytest.importorskip("jinja2")
    import railcrash
    from railcrash.study.design import check_coupler_matching

    out = tmp_path / "report"
    assert (
        main(["study", "reference", "--out", str(out), "--ensemble", "0", "--set", "vehicle.car_end.lateral_pivot=1.0"])
        == 0
    )
    doc = json.loads((out / "study.json").read_text())
    assert doc["inputs"] == {"vehicle.car_end.lateral_pivot": 1.0}
    at = doc["car_body_test"]["rear"]["at_4994_kN"]
    assert at["hinge_swing"] == pytest.approx(1.0 * at["turn"], rel=1e-12)
    before = check_coupler_matching(railcrash.presets.get("reference-model-3")).couplers[1].joint_offset
    assert doc["matching"]["couplers"][1]["joint_offset"] == pytest.approx(2 * before, rel=1e-9)
    assert "vehicle.car_end.lateral_pivot = 1" in (out / "report.html").read_text()
    assert main(["study", "reference", "--out", str(out), "--set", "vehicle.car_end.lateral_pivt=1"]) == 2


def test_the_wheel_lift_figure_draws_what_the_tables_count():
    """Model 3 derails: its wheels off the rail lift by several flange heights, but the figure
    draws each wheel's lift on its rail, so its largest value is the summary's EN 15227
    wheel lift (the tables' and caption's 28 mm), not the sleepers' lift."""
    from railcrash.study.plots import wheel_lifts_on_rail

    r = railcrash.run(railcrash.presets.get("reference-model-3"))
    raw = max(np.max(a) for k, a in r.channels.items() if k.startswith("lift:"))
    drawn = max(np.nanmax(a) for a in wheel_lifts_on_rail(r).values())
    counted = r.summary()["en15227"]["max_wheel_lift"]
    assert raw > 2 * counted, "the case: a derailed wheel lifts far beyond what counts"
    assert drawn == pytest.approx(counted, rel=0.02)


def test_the_coupler_matching_advice_is_given_once_in_full():
    """Every interface of the reference train breaks the same rules: the advice is given
    in full once and named by the first interface after that."""
    from railcrash.study.design import check_coupler_matching

    text = str(check_coupler_matching(railcrash.presets.get("reference-model-3")))
    first = check_coupler_matching(railcrash.presets.get("reference-model-3")).couplers[0].advice[0]
    assert text.count(first) == 1 and text.count("as for M1-M2:") >= 6
