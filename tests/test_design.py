"""The coupler-matching check against the reference study's design rules."""

from __future__ import annotations

import pytest

import railcrash
from railcrash.design import check_coupler_matching, plastic_onset
from railcrash.presets import CAR_BODY_PLASTIC_ONSET, FRONT_END_MAX, REAR_END_MAX, car_body_end
from railcrash.vehicle import Sides


def with_buckling(s, fb):
    itfs = [i.replace(coupler=i.coupler.replace(law=i.coupler.law.replace(buckling_force=fb))) for i in s.train.interfaces]
    return s.replace(train=s.train.replace(interfaces=itfs))


def test_plastic_onset_is_where_the_curve_leaves_its_elastic_slope():
    assert plastic_onset(car_body_end(FRONT_END_MAX)) == pytest.approx(CAR_BODY_PLASTIC_ONSET)
    assert plastic_onset(None) is None


def test_reference_models_are_judged_by_the_study_rules():
    s = railcrash.presets.get("reference-3d")
    m3 = check_coupler_matching(s)
    assert not m3.ok
    c = m3.couplers[0]
    # The rear end's halves (1 and 0.854 of half the front end) both reach the onset
    # deflection together: the end yields at their mean share of 4000 kN.
    assert c.ends[0].plastic_onset == pytest.approx(CAR_BODY_PLASTIC_ONSET * REAR_END_MAX / FRONT_END_MAX)
    assert c.ends[0].max_load == pytest.approx(REAR_END_MAX, rel=1e-6)
    assert c.ends[1].max_load == pytest.approx(FRONT_END_MAX, rel=1e-6)
    assert any("not below the car-body plastic onset" in a for a in c.advice)
    assert any("sides differ by 14.6%" in a for a in c.advice)
    three = check_coupler_matching(with_buckling(s, None))
    assert any("never buckles" in a for a in three.couplers[0].advice)
    # Model 4 with symmetric ends and a buckling load below the onset passes.
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    ok = check_coupler_matching(with_buckling(sym, 3.9e6))
    assert ok.ok and "ok" in str(ok)
    assert ok.as_dict()["ok"] is True
