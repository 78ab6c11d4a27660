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
    left_weak = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides(left=0.854, right=1.0)) for c in s.train.cars]))
    assert car_body_test(left_weak)["rear"].deflects_toward == "left"
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    assert car_body_test(sym)["rear"].deflects_toward == "none"
