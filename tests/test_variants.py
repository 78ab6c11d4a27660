"""Structured variants run in one Rust batch (``railcrash.sweep.run_variants``): each is the
scenario ``with_variant`` describes, run as ``railcrash.run`` runs it, and a bad one fails
alone."""

from __future__ import annotations

import math

import pytest

import railcrash
from railcrash.errors import ScenarioError
from railcrash.study import (
    end_gap_variant,
    imperfection_draws,
    joint_stiffness_variant,
    with_end_gap,
    with_joint_stiffness,
)
from railcrash.sweep import run_variants, with_variant
from railcrash.vehicle import Imperfection


@pytest.fixture(scope="module")
def short_3d():
    """The four-stage study model, cut short after its couplers have buckled."""
    return railcrash.presets.get("reference-model-3").replace(end_time=0.12)


def test_each_variant_is_the_scenario_it_describes_run_as_run_runs_it(short_3d):
    one_d = railcrash.presets.get("reference-1d")
    variants = [
        (short_3d, {}),
        (short_3d, {"imperfections": [Imperfection(car="M2", lateral=2e-3, yaw=1e-4)]}),
        (short_3d, joint_stiffness_variant(short_3d, 2e6) | end_gap_variant(short_3d, None)),
        (one_d, {"speed": 5.0, "train.cars[1].mass": 45e3}),
    ]
    ran = run_variants(variants, threads=2)
    assert [r.status for r in ran] == ["ok"] * 4
    for (base, variant), r in zip(variants, ran, strict=True):
        assert r.summary == railcrash.run(with_variant(base, variant)).summary()
    # The variants do change the runs, and one thread gives the same bits as two.
    assert ran[1].summary != ran[0].summary != ran[2].summary
    assert [r.summary for r in run_variants(variants[:2], threads=1)] == [r.summary for r in ran[:2]]


def test_numpy_values_are_set_as_the_numbers_they_hold(short_3d):
    import numpy as np

    s = railcrash.presets.get("reference-1d")
    a, b = run_variants([(s, {"speed": np.float32(5.0), "train.cars[1].mass": np.int64(45000)}), (s, {"speed": 5.0})])
    assert a.status == "ok", a.message
    assert a.summary == run_variants([(s, {"speed": 5.0, "train.cars[1].mass": 45000.0})])[0].summary
    assert a.summary != b.summary


def test_a_bad_variant_fails_alone_naming_its_field(short_3d):
    one_d = railcrash.presets.get("reference-1d")
    ran = run_variants(
        [
            (one_d, {"train.cars[1].mass": -1.0}),
            (one_d, {"train.cars[9].mass": 1.0}),
            (short_3d, {"imperfections": [{"car": "M9", "lateral": 1e-3}]}),
            (one_d, {}),
        ]
    )
    assert [r.status for r in ran] == ["invalid", "invalid", "invalid", "ok"]
    assert "train.cars[1].mass" in ran[0].message and "-1" in ran[0].message
    assert "no item [9]" in ran[1].message
    assert "M9" in ran[2].message
    assert ran[0].error is not None and ran[0].error.startswith("invalid: ")
    assert ran[3].summary is not None and ran[3].error is None


def test_a_run_an_outcome_stops_keeps_its_summary():
    # A train at 40 m/s crushes its front through: a result, up to then.
    s = railcrash.presets.get("reference-1d")
    (r,) = run_variants([(s, {"speed": 40.0})])
    assert r.status != "ok", "the case: 40 m/s crushes the front through"
    assert r.summary is not None and r.summary["stop"] is not None
    assert r.status == r.summary["stop"]["kind"]


def test_with_variant_refuses_a_path_the_scenario_lacks():
    s = railcrash.presets.get("reference-1d")
    with pytest.raises(ScenarioError, match=r"variant\['train.carz'\]: expected a field path"):
        with_variant(s, {"train.carz": 1.0})
    assert with_variant(s, {}) is s


def test_the_joint_and_gap_variants_reach_every_hinge_and_interface(short_3d):
    k = 3.5e6
    s = with_end_gap(with_joint_stiffness(short_3d, k), None)
    assert s.vehicle.yaw_hinge.spring[-1][1] / s.vehicle.yaw_hinge.spring[-1][0] == k
    for i in s.train.interfaces:
        assert i.end_contact is None
        if i.coupler.yaw_hinge is not None:
            assert i.coupler.yaw_hinge.spring[-1][1] == k
    gapped = with_end_gap(short_3d, 0.9)
    assert all(i.end_gap == 0.9 for i in gapped.train.interfaces)


def test_an_imperfect_train_reports_the_inputs_it_was_drawn_with(short_3d):
    for d in imperfection_draws(short_3d, 5, seed=3):
        m2 = next(i for i in d.variant["imperfections"] if i.car == "M2")
        assert (d.inputs["m2_offset"], d.inputs["m2_yaw"]) == (m2.lateral, m2.yaw)
        weak = [(j, c) for j, c in enumerate(short_3d.train.cars) if c.rear_sides.right < c.rear_sides.left]
        if weak:
            j, c = weak[0]
            assert math.isclose(
                d.inputs["weak_side"], d.variant[f"train.cars[{j}].rear_sides.right"] / c.rear_sides.left
            )
