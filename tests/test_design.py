"""The coupler-matching check against the reference study's design rules."""

from __future__ import annotations

import math

import numpy as np
import pytest

import railcrash
from railcrash.presets import CAR_BODY_PLASTIC_ONSET, FRONT_END_MAX, REAR_END_MAX, car_body_end
from railcrash.study.design import check_coupler_matching, plastic_onset
from railcrash.vehicle import Sides


def with_buckling(s, fb):
    itfs = [
        i.replace(coupler=i.coupler.replace(law=i.coupler.law.replace(buckling_force=fb))) for i in s.train.interfaces
    ]
    return s.replace(train=s.train.replace(interfaces=itfs))


def test_plastic_onset_is_where_the_curve_leaves_its_elastic_slope():
    assert plastic_onset(car_body_end(FRONT_END_MAX)) == pytest.approx(CAR_BODY_PLASTIC_ONSET)
    assert plastic_onset(None) is None


def test_reference_models_are_judged_by_the_study_rules():
    s = railcrash.presets.get("reference-3d")
    m3 = check_coupler_matching(s)
    assert not m3.ok
    c = m3.couplers[0]
    # The hole lowers the rear end's crippling load, not its first yield: the study's car
    # body starts to deform plastically at roughly 4000 kN, weak rear end included.
    assert c.ends[0].plastic_onset == pytest.approx(CAR_BODY_PLASTIC_ONSET)
    assert c.ends[0].max_load == pytest.approx(REAR_END_MAX, rel=1e-6)
    assert c.ends[1].max_load == pytest.approx(FRONT_END_MAX, rel=1e-6)
    assert any("not below the car-body plastic onset" in a for a in c.advice)
    assert any("sides differ by 14.6%" in a for a in c.advice)
    three = check_coupler_matching(with_buckling(s, None))
    assert any("never buckles" in a for a in three.couplers[0].advice)
    # Model 4 with symmetric ends, a buckling load below the onset and joints stiff enough
    # to hold the bar straight at it (2k/L = 6 MN) passes.
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    spring = [(0.0, 0.0), (1.0, 6e6)]
    v = sym.vehicle.replace(
        yaw_hinge=sym.vehicle.yaw_hinge.replace(spring=spring),
        pitch_hinge=sym.vehicle.pitch_hinge.replace(spring=spring),
    )
    ok = check_coupler_matching(with_buckling(sym.replace(vehicle=v), 3.9e6))
    assert ok.ok and "ok" in str(ok)
    assert ok.as_dict()["ok"] is True


def test_a_hardening_weakness_keeps_the_onset_and_scales_the_rise_past_it():
    """Sides.weakens = "hardening": a half of strength s follows the law to its plastic
    onset F0 and carries F0 + s·(F − F0) beyond it (the closed form, point by point); a
    law without an onset cannot be weakened that way."""
    from railcrash.laws import Crush

    law = car_body_end(FRONT_END_MAX)
    half, factor = Sides(weakens="hardening").half(law, 0.7)
    assert factor == 1.0
    d = [0.0, 0.005, 0.01, 0.06, 0.11, 0.5]
    f, g = law.envelope(d), half.envelope(d)
    expected = [min(x, CAR_BODY_PLASTIC_ONSET) + 0.7 * max(x - CAR_BODY_PLASTIC_ONSET, 0.0) for x in f]
    assert g == pytest.approx(expected, rel=1e-12)
    assert Sides().half(law, 0.7) == (law, 0.7), "load: the whole curve, by its factor"
    with pytest.raises(railcrash.ScenarioError, match=r"rear_sides\.weakens = hardening"):
        Sides(weakens="hardening").half(Crush(plateau_force=1e6, stroke=0.3), 0.7, "train.cars[1].rear_sides")


def test_end_swing_is_the_closed_form_equilibrium_of_two_linear_halves():
    """Linear halves ½·k·strength: their forces N/2 ± M/(2s) (the hinge moment M resists
    the turn) give crushes F/(½·k·strength) and a turn (d_R − d_L)/(2s)."""
    from railcrash.laws import PiecewiseLinear
    from railcrash.study.design import end_swing

    k, s, pivot, n, m = 4e8, 0.35, 0.5, 3e6, 3e4
    law = PiecewiseLinear(points=[(0.0, 0.0), (1.0, k)])
    sides = Sides(left=1.0, right=0.8)
    sw = end_swing(law, sides, s, pivot, n, hinge_moment=m)
    f_left, f_right = n / 2 + m / (2 * s), n / 2 - m / (2 * s)
    d_left, d_right = f_left / (0.5 * k), f_right / (0.5 * k * 0.8)
    assert sw.crush_left == pytest.approx(d_left, rel=1e-4)
    assert sw.crush_right == pytest.approx(d_right, rel=1e-4)
    assert sw.yaw == pytest.approx((d_right - d_left) / (2 * s), rel=1e-3)
    assert sw.hinge_offset == pytest.approx(pivot * sw.yaw)
    assert end_swing(law, Sides(), s, pivot, n, hinge_moment=m).hinge_offset == 0.0
    mirrored = end_swing(law, Sides(left=0.8, right=1.0), s, pivot, n, hinge_moment=m)
    assert mirrored.yaw == pytest.approx(-sw.yaw)


def test_end_swing_matches_the_multibody_car_body_test():
    """The quasi-static equilibrium of the two halves against the multibody model's own
    slow car-body test (a frictionless platen, so that nothing but the halves holds the
    base): each half's crush at 3, 4.5 and 6 MN within 2 %."""
    from railcrash.study import car_body_test
    from railcrash.study.design import end_swing

    s = railcrash.presets.get("reference-3d")
    s = s.replace(vehicle=s.vehicle.replace(face_friction=0.0))
    car = s.train.cars[1]
    rear = car_body_test(s)["rear"]
    for force in (3e6, 4.5e6, 6e6):
        sw = end_swing(
            car.rear_structure, car.rear_sides, s.vehicle.car_end.half_spacing, s.vehicle.car_end.lateral_pivot, force
        )
        got = rear.at(force)
        assert got["crush_left"] == pytest.approx(sw.crush_left, rel=0.02)
        assert got["crush_right"] == pytest.approx(sw.crush_right, rel=0.02)
        assert got["hinge_swing"] == pytest.approx(sw.hinge_offset, rel=0.05)


def test_kink_load_with_bodies_held_in_yaw_is_twice_k_over_l_plus_the_ends_in_series():
    """Closed form: each end on two bogies of k_b (2·k_b), the two ends in series k_s = k_b:
    P_cr = 2k/L + k_s·L."""
    from railcrash.study.design import critical_load

    for k, L, kb in ((1e6, 2.0, 3.5e5), (4e6, 1.5, 1e6), (0.0, 2.0, 3.5e5)):
        assert critical_load(k, L, kb, 8.75, 11.5, body_yaw=False) == pytest.approx(2 * k / L + kb * L, rel=1e-12)


def test_kink_load_is_where_the_two_cars_energy_stops_being_a_minimum():
    """An independent route to the same load: the two cars' potential energy written out
    (bogie springs at ±s under each body, the joints' springs on the bar's angle to each
    body, the compression's work P·L·(1 − cos φ)), its Hessian by finite differences, and
    the load at which its smallest eigenvalue crosses zero."""
    from railcrash.study.design import critical_load

    k, L, kb, s, a = 1e6, 2.0, 3.5e5, 8.75, 11.5

    def energy(q, p):
        y1, p1, y2, p2 = q
        e1, e2 = y1 - a * math.sin(p1), y2 + a * math.sin(p2)
        phi = math.atan2(e1 - e2, L)
        bogies = 0.5 * kb * sum((y + sgn * s * math.sin(ps)) ** 2 for y, ps in ((y1, p1), (y2, p2)) for sgn in (1, -1))
        return bogies + 0.5 * k * ((phi - p1) ** 2 + (phi - p2) ** 2) - p * L * (1 - math.cos(phi))

    def smallest(p, h=1e-4):
        H = np.zeros((4, 4))
        for i in range(4):
            for j in range(4):

                def at(di, dj, i=i, j=j):
                    q = np.zeros(4)
                    q[i] += di
                    q[j] += dj
                    return energy(q, p)

                H[i, j] = (at(h, h) - at(h, -h) - at(-h, h) + at(-h, -h)) / (4 * h * h)
        # Scale the rotations so both kinds of coordinate weigh alike.
        D = np.diag([1.0, 1.0 / a, 1.0, 1.0 / a])
        return np.linalg.eigvalsh(D @ H @ D).min()

    lo, hi = 1e4, 2e7
    assert smallest(lo) > 0 > smallest(hi)
    for _ in range(50):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if smallest(mid) > 0 else (lo, mid)
    assert critical_load(k, L, kb, s, a) == pytest.approx(lo, rel=1e-3)


def test_the_kink_check_speaks_of_joint_springs_and_says_when_the_coupler_kinks():
    s = railcrash.presets.get("reference-model-3")
    c = check_coupler_matching(s).couplers[0]
    k = s.vehicle.yaw_hinge.initial_stiffness
    assert c.kink.joint_stiffness == k and c.check_force == pytest.approx(4.994e6)
    # Free bodies are softer than held ones, and the joints alone already give 2k/L.
    assert 2 * k / 2.0 < c.kink.critical_load < c.kink.held_load
    assert c.kinks and any("the coupler kinks" in a for a in c.advice)
    assert not any("friction" in a for a in c.advice)
    # Up and down the same mechanics, on the pitch joints and the vertical suspensions.
    assert c.check_force > c.pitch_kink.critical_load and any("kinks up and down" in a for a in c.advice)
    # Yaw joints stiff enough that 2k/L alone exceeds the buckling load: no sideways kink.
    stiff = s.vehicle.yaw_hinge.replace(spring=[(0.0, 0.0), (1.0, 6e6)])
    c = check_coupler_matching(s.replace(vehicle=s.vehicle.replace(yaw_hinge=stiff))).couplers[0]
    assert not c.kinks and not any("the coupler kinks" in a for a in c.advice)
    sym = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))
    assert check_coupler_matching(sym).couplers[0].joint_offset == 0.0
