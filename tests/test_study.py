"""The reference study's quasi-static car-body test (component data: the study's Fig. 12)."""

from __future__ import annotations

import numpy as np
import pytest

import railcrash
from railcrash.study import car_body_test
from railcrash.vehicle import Sides


def test_car_body_ends_carry_the_study_loads_and_the_rear_turns_to_its_weak_side():
    res = car_body_test(railcrash.presets.get("reference-3d"))
    assert res["front"].max_load == pytest.approx(8246e3, rel=0.01)
    assert res["rear"].max_load == pytest.approx(7643e3, rel=0.01)
    assert res["front"].deflects_toward == "none"
    assert res["rear"].deflects_toward == "right", "the hole is on the rear end's right"
    f = res["rear"].force
    assert np.all(np.diff(res["rear"].displacement[: int(np.argmax(f))]) >= -1e-6), "loaded monotonically"


def test_the_deflection_follows_the_weak_side_not_a_sign_convention():
    s = railcrash.presets.get("reference-3d")
    left_weak = s.replace(
        train=s.train.replace(cars=[c.replace(rear_sides=c.rear_sides.mirrored()) for c in s.train.cars])
    )
    assert car_body_test(left_weak)["rear"].deflects_toward == "left"
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    assert car_body_test(sym)["rear"].deflects_toward == "none"


def test_the_lateral_pivot_calibrates_against_a_measured_swing():
    """A quasi-static test that measured the rear end's hinge swinging 20 mm toward its
    weak side at 4994 kN (base free to swing): the fitted pivot makes the model's car-body
    test do the same,
    a larger swing needs a longer pivot, and an end with equal halves cannot be fitted."""
    from railcrash.study import fit_lateral_pivot

    s = railcrash.presets.get("reference-model-3")
    pivot = fit_lateral_pivot(s, 4.994e6, 0.020)
    fitted = s.replace(vehicle=s.vehicle.replace(car_end=s.vehicle.car_end.replace(lateral_pivot=pivot)))
    assert car_body_test(fitted, platen_friction=0.0)["rear"].at(4.994e6)["hinge_swing"] == pytest.approx(
        0.020, rel=2e-3
    )
    assert fit_lateral_pivot(s, 4.994e6, 0.030) > pivot
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    with pytest.raises(railcrash.ScenarioError, match="rear_sides"):
        fit_lateral_pivot(sym, 4.994e6, 0.020)
    with pytest.raises(railcrash.ScenarioError, match="force"):
        fit_lateral_pivot(s, 9e6, 0.020)
    with pytest.raises(railcrash.ScenarioError, match="pivot up to"):
        fit_lateral_pivot(s, 4.994e6, 0.5)


def test_buckling_coupler_calibration():
    """Model 1's drawbar: 4994 kN straight (the refined model's design value) and a load
    that falls as the coupler turns, through the study's four onset points as well as a
    one-parameter eccentricity growth can (each within 12 %; they scatter: 3791 kN at 1.80°
    but 3366 kN at 1.84°)."""
    from railcrash.presets import STUDY_BUCKLING_POINTS, buckling_coupler

    b = buckling_coupler()
    assert float(b.load([0.0])[0]) == pytest.approx(4.994e6, rel=1e-6)
    angles = np.radians([0.0, 0.5, 1.0, 2.0, 4.0])
    assert np.all(np.diff(b.load(angles)) < 0)
    for angle, load in STUDY_BUCKLING_POINTS:
        assert float(b.load([angle])[0]) == pytest.approx(load, rel=0.12)


def test_model_1_buckles_below_the_design_load_and_lower_the_more_it_pitches():
    sm = railcrash.run(railcrash.presets.get("reference-model-1")).summary()
    onsets = [c["buckling_onset"] for c in sm["couplers"] if c["buckling_onset"] is not None]
    assert len(onsets) >= 3
    assert all(o["force"] < 4.994e6 for o in onsets)
    by_pitch = sorted(onsets, key=lambda o: abs(o["pitch_deg"]))
    loads = [o["force"] for o in by_pitch]
    assert all(a >= b for a, b in zip(loads, loads[1:])), by_pitch


MODELS = [1, 2, 3, 4]


def test_over_imperfect_trains_the_higher_fourth_stage_buckles_m2_further():
    """Paired draw by draw (the same imperfect trains under each coupler law): a fourth
    stage at the design 4994 kN (Model 3) drives the buckling harder than one at the car
    body's 4000 kN plastic onset (Model 4), so over the draws M2 buckles further, in the
    median and in most pairs, and derails at least as often. (One train can buck the
    order: the outcome is a race between the mode and the bodies meeting. Model 2, with no
    buckling stage, is the study's worst; whether it is railcrash's is a prediction,
    ``test_calibration``. With M2 alone seeded and every other car perfect the seed's sign
    can decide a model: ``evaluate_seeded``'s sensitivity case.)"""
    from railcrash.study import imperfect_trains

    runs = {}
    for n in (3, 4):
        trains = imperfect_trains(railcrash.presets.get(f"reference-model-{n}"), 6, seed=3)
        runs[n] = [railcrash.run(t).summary() for t in trains]
    m2 = {n: np.array([sm["cars"][1]["lateral_buckling"] for sm in runs[n]]) for n in runs}
    derails = {n: sum(bool(sm["derailed_wheelsets"]) for sm in runs[n]) for n in runs}
    assert np.median(m2[3]) > np.median(m2[4]), m2
    assert np.sum(m2[3] > m2[4]) >= 5, m2
    assert derails[3] >= derails[4], derails


@pytest.mark.parametrize("n", MODELS)
def test_rear_cars_stay_in_line_and_symmetric_ends_never_derail(n):
    s = railcrash.presets.get(f"reference-model-{n}")
    sm = railcrash.run(s).summary()
    rear = {"M5-M6", "M6-M7", "M7-M8"}
    assert not rear & set(sm["buckled_connections"])
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    assert railcrash.run(sym).summary()["derailed_wheelsets"] == []


def test_models_1_and_4_stay_on_the_rails_and_buckle_less_than_a_tenth_of_model_3():
    """The study's finding for the couplers that give way at or below the car body's
    plastic onset (Model 1's buckling drawbar, Model 4's 4000 kN): no derailed wheelset,
    every wheel lift within EN 15227's 21 mm, and every car's lateral buckling below a tenth
    of the largest in Model 3."""
    worst3 = max(
        c["lateral_buckling"] for c in railcrash.run(railcrash.presets.get("reference-model-3")).summary()["cars"]
    )
    assert worst3 > 0
    for n in (1, 4):
        sm = railcrash.run(railcrash.presets.get(f"reference-model-{n}")).summary()
        assert sm["derailed_wheelsets"] == [], n
        assert max(max(w["max_lift"]) for w in sm["wheelsets"]) <= 0.021, n
        assert all(c["lateral_buckling"] < 0.1 * worst3 for c in sm["cars"]), (n, worst3)


@pytest.fixture(scope="module")
def corner():
    """A corner of the joint map: Models 3 and 4, free and very stiff yaw joints, car bodies
    that never meet and ones that meet at the presets' gap, both seed signs."""
    from railcrash.study import joint_map

    pts = joint_map(models=(3, 4), joint_stiffnesses=(0.0, 20e6), end_gaps=(None, 0.6))
    return {(p.model, p.joint_stiffness, p.end_gap, p.seed): p for p in pts}


def test_free_joints_without_end_contact_derail_model_3_and_very_stiff_joints_do_not(corner):
    """The mode is the coupler kinking between its joints: with free joints and nothing
    between the car bodies it is a mechanism under any compression (it derails Model 3
    whichever way it is seeded); joints stiff enough that 2k/L (20 MN) is far above the
    4994 kN buckling load hold the train in line."""
    for seed in (1e-3, -1e-3):
        free, stiff = corner[(3, 0.0, None, seed)], corner[(3, 20e6, None, seed)]
        assert free.derailed > 0 and free.kink_load < free.check_force, seed
        assert stiff.derailed == 0 and stiff.kink_load > stiff.check_force, seed
        assert stiff.lateral_buckling < 0.1 * free.lateral_buckling, seed


def test_the_seed_sign_mirrors_the_outcome_not_decides_it(corner):
    """Whether a point derails does not depend on the seed's sign anywhere in the corner;
    where the coupler check says the joints hold the bar straight, neither does how far it
    buckles (within 10 %). Where they do not (free joints) the faces stop a mechanism whose
    amplitude the seed sets: that is what the map's seed axis shows."""
    for (n, k, gap, seed), p in corner.items():
        if seed > 0:
            q = corner[(n, k, gap, -seed)]
            assert (p.derailed > 0) == (q.derailed > 0), (n, k, gap)
            if p.kink_load > p.check_force:
                assert p.lateral_buckling == pytest.approx(q.lateral_buckling, rel=0.1, abs=2e-3), (n, k, gap)


def test_meeting_car_bodies_hold_what_free_joints_let_go(corner):
    """Car bodies meeting at the presets' 0.6 m gap: their end faces hold neighbouring ends
    together, so the same free joints buckle Model 3 less than without them."""
    for seed in (1e-3, -1e-3):
        assert corner[(3, 0.0, 0.6, seed)].lateral_buckling < corner[(3, 0.0, None, seed)].lateral_buckling


def test_a_derailed_train_runs_on_with_its_energy_balance_closed():
    """The map's worst case (Model 3, free joints, car bodies that never meet) to 0.8 s:
    wheelsets derail and run off the rail heads onto the sleepers down the rails' flanks,
    and the energy balance still closes within 1 % at every sample."""
    from railcrash.study import with_end_gap, with_joint_stiffness
    from railcrash.vehicle import Imperfection

    s = with_end_gap(with_joint_stiffness(railcrash.presets.get("reference-model-3"), 0.0), None)
    sm = railcrash.run(s.replace(end_time=0.8, imperfections=[Imperfection(car="M2", lateral=1e-3)])).summary()
    assert len(sm["derailed_wheelsets"]) > 0
    assert abs(sm["energy"]["max_balance_error"]) < 0.01
    # A derailed wheel is reported as derailed with its time; its lift is EN 15227's, taken
    # while it was still on the rail: never above the flange height it climbed past.
    h = s.vehicle.wheel_rail.flange_height
    for w in sm["wheelsets"]:
        assert max(w["max_lift"]) < h + 1e-3
        assert w["derailed"] == (w["derail_time"] is not None)
