"""The calibration on the study's Models 3 and 4, and what it predicts for Models 1 and 2,
each over imperfect trains.

Nothing here asserts a number taken from a run: the calibration's yes/no targets are the
study's, the predictions are the study's words."""

from __future__ import annotations

import math

import numpy as np
import pytest

import railcrash
from railcrash.study.calibration import (
    P_HOLDS,
    PREDICTION_METRICS,
    SENSITIVITY_SEEDS,
    STUDY_TARGETS,
    UNKNOWNS,
    evaluate,
    evaluate_seeded,
    summary_metric,
)

pytest.importorskip("scipy")


@pytest.fixture(scope="module")
def calibrated():
    return evaluate({})


@pytest.fixture(scope="module")
def predicted():
    return {(t["preset"], t["metric"]): t for t in evaluate({}, PREDICTION_METRICS)["targets"]}


def test_every_target_names_a_summary_metric_of_its_preset():
    """The targets are summary metrics by name: a refactor that moves one breaks this test,
    not silently the calibration."""
    for t in (*STUDY_TARGETS, *PREDICTION_METRICS):
        value = summary_metric(railcrash.run(railcrash.presets.get(t.preset)).summary(), t.metric)
        assert isinstance(value, bool) if isinstance(t.value, bool) else isinstance(value, float), t.metric


def _target(rows, preset, metric):
    return next(t for t in rows if t["preset"] == preset and t["metric"] == metric)


def test_the_calibrated_presets_meet_the_derailment_targets_over_imperfect_trains(calibrated):
    """The study's verdicts the calibration was fitted to: Model 3 derails M2 and Model 4
    does not, each in at least 0.9 of the imperfect trains (the same draws); every run
    completes."""
    rows = calibrated["targets"]
    m3 = _target(rows, "reference-model-3", "cars[M2].derailed")
    m4 = _target(rows, "reference-model-4", "cars[M2].derailed")
    assert m3["share"] >= P_HOLDS and m3["holds"], m3["obtained"]
    assert m4["share"] <= 1 - P_HOLDS and m4["holds"], m4["obtained"]
    assert _target(rows, "reference-model-3", "sawtooth.detected")["holds"]
    assert calibrated["failed_runs"] == 0 and calibrated["draws"] == len(m3["obtained"])


def test_a_yes_no_target_holds_by_its_share_and_a_length_by_its_draws(calibrated):
    """The objective's terms, from their definitions: a yes/no target holds exactly when
    the share of draws agreeing reaches P_HOLDS; a length's residual is the root mean
    square of each draw's own log ratio (never a mean of logs, which cancel), and it lies
    in its band exactly when the 5 % and 95 % of the draws bracket the target."""
    for t in calibrated["targets"]:
        got = [g for g in t["obtained"] if g is not None]
        if isinstance(t["target"], bool):
            agree = sum(bool(g) == t["target"] for g in got) / len(t["obtained"])
            assert t["holds"] == (agree >= P_HOLDS)
        else:
            logs = np.log(np.maximum(got, 1e-3) / t["target"])
            assert t["residual"] == pytest.approx(math.sqrt(np.mean(logs**2)), rel=1e-12)
            assert t["residual"] >= abs(np.mean(logs)) - 1e-12
            lo, med, hi = t["band"]
            assert lo <= med <= hi and t["in_band"] == (lo <= t["target"] <= hi)


def test_the_single_car_seed_is_kept_as_a_sensitivity_case():
    """M2 alone offset by 0 and ±1 mm: one row per seed, evaluated like a draw."""
    e = evaluate_seeded({}, STUDY_TARGETS[:3])
    assert e["seeds"] == list(SENSITIVITY_SEEDS) and all(
        len(t["obtained"]) == len(SENSITIVITY_SEEDS) for t in e["targets"]
    )


def test_the_pitch_fit_is_no_worse_than_its_range_ends_or_the_estimate():
    """The pitch joints' spring is fitted on Model 1's onset angles alone: its objective
    (the log ratios of pitch at onset, interface by interface) is no larger than at either
    end of its range or at the vehicle's 1 MN·m/rad estimate, and every interface the study
    gives is reported."""
    import railcrash.study.calibration as cal

    fit = cal.fit_pitch()
    assert cal.PITCH_SPRING.low <= fit.value <= cal.PITCH_SPRING.high
    names = [i["name"] for i in fit.interfaces]
    assert names == list(railcrash.presets.STUDY_ONSETS)

    def objective(k):
        rows = cal._onsets({**railcrash.presets.CALIBRATED, cal.PITCH_SPRING.path: k})
        return sum(
            cal.MISMATCH_COST if r["pitch"] is None else math.log(r["pitch"] / r["study_pitch"]) ** 2 for r in rows
        )

    for k in (cal.PITCH_SPRING.low, 1.0e6, cal.PITCH_SPRING.high):
        assert fit.objective <= objective(k) + 1e-9, k


def test_the_calibrated_values_lie_in_their_documented_ranges():
    for u in UNKNOWNS:
        assert u.low <= railcrash.presets.CALIBRATED[u.path] <= u.high, u.path


def test_predicted_model_2_derails_and_model_1_stays_on_the_rails(predicted):
    """The study: Models 2 and 3 derail M2, Models 1 and 4 stay on the rails; nothing was
    fitted to Models 1 and 2, and here they meet the calibration's own bounds."""
    assert predicted[("reference-model-2", "cars[M2].derailed")]["share"] >= P_HOLDS
    assert predicted[("reference-model-1", "cars[M2].derailed")]["share"] <= 1 - P_HOLDS


@pytest.mark.xfail(
    strict=True,
    reason="a prediction the model misses: over 32 imperfect trains Model 2's M2 median is 461 mm against "
    "Model 3's 474 mm, where the study has Model 2 the worst (docs/imperfections.md); strict, so that a model "
    "that comes to agree says so",
)
def test_predicted_model_2_buckles_m2_further_than_model_3(calibrated, predicted):
    """The study: Model 2 (the three-stage law) is the worst: its median over the same
    imperfect trains is the larger."""
    m3 = _target(calibrated["targets"], "reference-model-3", "cars[M2].lateral_buckling")
    m2 = predicted[("reference-model-2", "cars[M2].lateral_buckling")]
    assert m2["band"][1] > m3["band"][1]


@pytest.mark.slow
def test_calibrate_fits_within_the_ranges_and_measures_how_well_the_targets_identify_them():
    """A small budget: the fit stays in the ranges, every target has its residual, the
    sensitivity matrix has a rank between 0 and the number of unknowns, each band holds
    the fit, and the 0.8 s check ran."""
    from railcrash.study.calibration import calibrate

    told: list[str] = []
    c = calibrate(maxiter=1, popsize=2, band_scan=(3, 3), draws=4, progress=told.append)
    # Each generation (maxiter of them) and each stage after the fit.
    assert sum(m.startswith("fit: generation") for m in told) == 1
    assert sum(m.startswith("band of") for m in told) == len(UNKNOWNS)
    assert "0.8 s" in told[-2] and "fresh draws" in told[-1]
    assert [t["metric"] for t in c.held_out] == [t.metric for t in STUDY_TARGETS if isinstance(t.value, bool)]
    for u in UNKNOWNS:
        v = c.values[u.path]
        assert u.low <= v <= u.high
        lo, hi = c.bands[u.path]
        assert lo <= v <= hi
    assert len(c.targets) == len(STUDY_TARGETS) and all(math.isfinite(t["residual"]) for t in c.targets)
    assert 0 <= c.rank <= len(UNKNOWNS) and len(c.singular_values) == len(UNKNOWNS)
    assert set(c.robust) == {"holds", "changed"}
    assert "calibrated on the study's Models 3 and 4" in str(c)


def test_imperfect_trains_put_every_wheelset_within_its_play_and_pair_the_models():
    """Each car's outer wheelsets are drawn within ± the flangeway clearance (so every
    wheelset is: the inner ones lie between), over the whole play, and the same seed gives
    every model the same imperfections."""
    from railcrash.study import imperfect_trains

    s3, s4 = (railcrash.presets.get(f"reference-model-{n}") for n in (3, 4))
    play = s3.vehicle.wheel_rail.flange_clearance
    half = 0.5 * (s3.vehicle.bogie_spacing + s3.vehicle.wheelbase)
    trains = imperfect_trains(s3, 200, seed=7)
    outer = np.array([[i.lateral + sign * half * i.yaw for i in t.imperfections] for t in trains for sign in (1, -1)])
    assert np.abs(outer).max() <= play * (1 + 1e-9)
    assert np.abs(outer).max() > 0.95 * play and np.abs(outer).mean() == pytest.approx(play / 2, rel=0.1)
    assert all(len(t.imperfections) == len(s3.train.cars) for t in trains)
    paired = imperfect_trains(s4, 200, seed=7)
    assert [t.imperfections for t in trains] == [t.imperfections for t in paired]
    assert imperfect_trains(s3, 3, seed=8)[0].imperfections != trains[0].imperfections


def test_an_ensemble_gives_a_probability_with_its_interval_and_counts_every_run():
    from railcrash.study import ensemble

    e3, e4 = ensemble(models=(3, 4), n=6)
    for e in (e3, e4):
        assert e.runs == 6 and e.failed == len(e.errors)
        assert 0.0 <= e.ci95[0] <= e.p_derailment <= e.ci95[1] <= 1.0
        assert e.m2_buckling_band[0] <= e.m2_buckling_median <= e.m2_buckling_band[1]
        # The sampled inputs only: the joint spring and gap are the calibrated values here.
        assert set(e.influence) == {"weak_side", "m2_offset", "m2_yaw"}
    # The four-stage coupler at the design load derails the train at least as often as the
    # one at the car body's plastic onset, on the same samples.
    assert e3.p_derailment >= e4.p_derailment


def test_the_design_check_reports_the_margin_and_the_derailment_probability():
    """The study's design rule shown with what it buys: Model 4's coupler (below the ends'
    plastic onset) against Model 3's (above it), on the same samples."""
    from railcrash.study import ensemble_of
    from railcrash.study.design import check_coupler_matching

    def checked(name: str):
        s = railcrash.presets.get(name)
        return check_coupler_matching(s).with_derailment(ensemble_of({0: s}, n=6)[0])

    m3, m4 = checked("reference-model-3"), checked("reference-model-4")
    assert m3.derailment.runs == 6 and "P(derailment)" in str(m3) and "margin" in str(m3)
    assert m3.derailment.p_derailment >= m4.derailment.p_derailment
    assert m3.as_dict()["derailment"]["runs"] == 6


def test_a_train_at_rest_on_straight_track_has_no_growing_mode():
    """Linearised at rest (no compression anywhere), nothing grows over a crash's seconds: a
    sign error in the tangent would show here as rates of 10–100 /s. (Cylindrical treads on
    crowned rails leave the whole train's sideways drift neutral to within a negative
    gravitational stiffness of order 10 N/m per wheelset: its rate, some 1e-6 /s, is
    allowed.)"""
    from railcrash.study import stability

    s = railcrash.presets.get("reference-3d").replace(speed=0.0)
    st = stability(s, 0.01)
    assert st.sawtooth_rate < 1e-3 and st.vertical_rate < 1e-3
    assert all(i.growth_rate < 1e-3 for i in st.interfaces)


@pytest.mark.parametrize("n", [2, 3])
def test_the_linearised_sawtooth_rate_matches_the_growth_of_m2_in_the_run(n):
    """Over the interval where the mode grows freely (from M2's bases 30 mm apart, the
    lateral stop gap, to the first contact of M2's end faces or its first derailed
    wheelset), the linearised sawtooth rate's mean and the run's own log-slope of M2's base
    offset agree within 30 %."""
    from railcrash.study import stability

    s = railcrash.presets.get(f"reference-model-{n}")
    r = railcrash.run(s)
    t = r.time
    off = np.abs(r.channels["base_y:M2.front"] - r.channels["base_y:M2.rear"])
    a = float(t[np.argmax(off > s.vehicle.secondary.lateral_stop.gap)])
    # Until M2's end faces first touch, or its first wheelset derails (the mode is then
    # no longer the linear one).
    b = min(
        (
            e.time
            for e in r.events
            if (e.kind == "contact_closed" and e.where.split(".")[0] in ("M1-M2", "M2-M3") and ".ends" in e.where)
            or (e.kind == "derailed" and e.where.startswith("M2-"))
        ),
        default=float(t[-1]),
    )
    assert b - a > 0.02
    run_rate = math.log(off[np.searchsorted(t, b)] / off[np.searchsorted(t, a)]) / (b - a)
    # The log growth is the rate's integral over the interval (trapezoids over five
    # linearisations): the rate itself moves by half across it as the couplers' loads change.
    linear = [stability(s, float(x)).sawtooth_rate for x in np.linspace(a, b, 5)]
    integral = float(np.mean([(p + q) / 2 for p, q in zip(linear, linear[1:])]))
    assert integral == pytest.approx(run_rate, rel=0.3), (run_rate, linear)
