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
    left_weak = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=c.rear_sides.mirrored()) for c in s.train.cars]))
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
    assert car_body_test(fitted, platen_friction=0.0)["rear"].at(4.994e6)["hinge_swing"] == pytest.approx(0.020, rel=2e-3)
    assert fit_lateral_pivot(s, 4.994e6, 0.030) > pivot
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    with pytest.raises(ValueError, match="rear_sides"):
        fit_lateral_pivot(sym, 4.994e6, 0.020)
    with pytest.raises(ValueError, match="force"):
        fit_lateral_pivot(s, 9e6, 0.020)
    with pytest.raises(ValueError, match="pivot up to"):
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


@pytest.mark.parametrize("n", MODELS)
def test_buckling_direction_follows_the_weak_side_not_the_seed(n):
    """The same result for every front-half car with a +1 mm, a −1 mm and no seeded
    imperfection: it buckles the same way each time, the weak rear ends deciding it, or it
    stays in line each time (keeps its seed and grows by less than the seed again)."""
    from railcrash.vehicle import Imperfection

    seed = 1e-3
    s = railcrash.presets.get(f"reference-model-{n}")
    outcomes = []
    for imp in ([], [Imperfection(car="M2", lateral=seed)], [Imperfection(car="M2", lateral=-seed)]):
        sm = railcrash.run(s.replace(imperfections=imp)).summary()
        outcomes.append(["in line" if c["lateral_buckling"] < 2 * seed else c["lateral_buckling_sign"] for c in sm["cars"][:5]])
    assert outcomes[0] == outcomes[1] == outcomes[2]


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
    worst3 = max(c["lateral_buckling"] for c in railcrash.run(railcrash.presets.get("reference-model-3")).summary()["cars"])
    assert worst3 > 0
    for n in (1, 4):
        sm = railcrash.run(railcrash.presets.get(f"reference-model-{n}")).summary()
        assert sm["derailed_wheelsets"] == [], n
        assert max(max(w["max_lift"]) for w in sm["wheelsets"]) <= 0.021, n
        assert all(c["lateral_buckling"] < 0.1 * worst3 for c in sm["cars"]), (n, worst3)


@pytest.fixture(scope="module")
def hinge_map():
    from railcrash.study import hinge_restraint_map

    return {(p.model, p.friction_arm, p.lateral_pivot, p.end_contact): p for p in hinge_restraint_map(models=(1, 3, 4))}


def test_the_hinge_restraint_decides_how_far_the_train_buckles(hinge_map):
    """Over the map of yaw-hinge friction arm × lateral pivot × car bodies meeting or not:
    wherever Model 1 or 4 buckles in a sawtooth or derails, Model 3 (the 4994 kN coupler)
    does too, and derails at least as many wheelsets; with the car bodies meeting (the
    presets) Model 3 buckles at least as far as 1 and 4 everywhere; the least restrained
    hinges on the longest swing buckle further than the most restrained on the shortest;
    and nothing buckles in a sawtooth where the quasi-static hinge check says the hinges
    hold."""
    from railcrash.study import FRICTION_ARMS, LATERAL_PIVOTS

    for contact in (True, False):
        for a in FRICTION_ARMS:
            for l in LATERAL_PIVOTS:
                m3 = hinge_map[(3, a, l, contact)]
                for n in (1, 4):
                    other = hinge_map[(n, a, l, contact)]
                    assert m3.sawtooth or not other.sawtooth, (n, a, l, contact)
                    assert other.derailed <= m3.derailed, (n, a, l, contact)
                    if contact:
                        assert other.lateral_buckling <= m3.lateral_buckling, (n, a, l)
        loose = hinge_map[(3, min(FRICTION_ARMS), max(LATERAL_PIVOTS), contact)]
        tight = hinge_map[(3, max(FRICTION_ARMS), min(LATERAL_PIVOTS), contact)]
        assert loose.lateral_buckling > tight.lateral_buckling, contact
    for p in hinge_map.values():
        if p.end_contact and p.hinge_offset < p.hinge_hold:
            assert not p.sawtooth, p
