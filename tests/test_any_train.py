"""Any train judged right: a train built here from published data (``user_train.py``), not
a preset, through EN 15227's both-unit acceptance, devices that only push, crush-through as
an outcome, the energy by unit and by car, and the run's clock. Each oracle is a closed
form, a conservation law or a property that must hold."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import railcrash
import user_train
from railcrash import Car, Device, Scenario, Train, laws
from railcrash.scenario import RigidWall, TrainObstacle


def _rigid_plastic_device(force: float) -> Device:
    """A front device of constant force once touched: a crush plateau reached within 10 µm."""
    return Device(name="pusher", law=laws.Crush(plateau_force=force, stroke=5.0, initial_stiffness=1e11))


def test_a_standing_car_struck_through_a_constant_force_has_mean_deceleration_f_over_m():
    """A 40 t car at 5 m/s strikes a standing 30 t car through a device of constant force
    F = 1 MN: the struck car gains speed at F/m for as long as the device crushes, the
    striking car loses it at F/M. Each unit's car is judged by the magnitude of its mean
    acceleration over its own window (the struck one used to read 0.0, since it only
    speeds up), and a limit between the two fails the struck car alone."""
    F, M, m = 1.0e6, 40e3, 30e3
    s = Scenario(
        speed=5.0,
        train=Train(cars=[Car(name="A", mass=M)], front=[_rigid_plastic_device(F)]),
        obstacle=TrainObstacle(train=Train(cars=[Car(name="S", mass=m)])),
        end_time=0.3,
        output_interval=1e-4,
        acceptance=railcrash.vehicle.Acceptance(max_mean_deceleration=0.5 * (F / M + F / m)),
    )
    en = railcrash.run(s).summary()["en15227"]
    by = {d["name"]: d for d in en["decelerations"]}
    assert by["B.S"]["unit"] == 1 and by["A"]["unit"] == 0
    # The common speed M·v/(M+m) is reached after m·Δv/F = 86 ms: a window of that length.
    assert by["B.S"]["mean_deceleration"] == pytest.approx(F / m, rel=5e-3)
    assert by["A"]["mean_deceleration"] == pytest.approx(F / M, rel=5e-3)
    assert by["A"]["passed"] and not by["B.S"]["passed"] and not en["passed"]


def test_a_rear_cars_late_pulse_is_not_diluted_by_the_time_before_it():
    """The window of each car starts when its own pulse arrives: in the user's train into a
    wall, the rear car's window opens later than the leading car's, and its mean is its
    speed change over that window."""
    r = railcrash.run(user_train.into_wall())
    cars = {c["name"]: c for c in r.summary()["cars"]}
    lead, rear = cars["C1"], cars["C4"]
    assert rear["mean_window"][0] > lead["mean_window"][0] + 0.01
    t0, t1 = rear["mean_window"]
    v = r.velocity("C4")
    i0, i1 = np.searchsorted(r.time, [t0, t1])
    assert rear["mean_deceleration"] == pytest.approx(abs(v[i1] - v[i0]) / (t1 - t0), rel=1e-12)


def test_identical_trains_in_scenario_1_give_mirror_decelerations_in_both_units():
    """Two identical trains, one standing: by symmetry each car of the struck unit has the
    mean deceleration of its mirror in the moving unit (the plate between them, 200 kg of
    380 t, breaks the symmetry only slightly)."""
    en = railcrash.run(user_train.train_to_train()).summary()["en15227"]
    by = {d["name"]: d["mean_deceleration"] for d in en["decelerations"]}
    for i in range(1, 5):
        assert by[f"B.C{i}"] == pytest.approx(by[f"C{i}"], rel=0.02), i
        assert by[f"C{i}"] > 0


def test_each_car_end_has_its_own_crush_zone():
    """The 3 m head absorber and an intermediate end of 0.8 m stroke are judged each
    against its own length; an explicit zone overrides; crush past the zone passes only
    within the standard's 50 mm survival-space reduction."""
    s = user_train.into_wall(speed=7.0)
    zones = {e["name"]: e["crush_zone"] for e in railcrash.run(s).summary()["en15227"]["survival_space"]}
    assert zones["C2.front"] == 0.8 and zones["C1.rear"] == 0.8
    cars = list(s.train.cars)
    cars[1] = cars[1].replace(front_crush_zone=0.01)
    en = railcrash.run(s.replace(train=s.train.replace(cars=cars))).summary()["en15227"]
    end = next(e for e in en["survival_space"] if e["name"] == "C2.front")
    assert end["crush_zone"] == 0.01
    assert end["intrusion"] == pytest.approx(max(end["crush"] - 0.01, 0.0))
    assert end["passed"] == (end["intrusion"] <= 0.05)


def test_a_staged_coupler_facing_a_wall_only_pushes():
    """A head coupler (a StagedCoupler with its default 20 MN/m draft gear) given as the
    front device, of one car and of the user's train: against a rigid wall it never pulls,
    in either engine, so the train leaves the wall and the collision ends."""
    coupler = laws.StagedCoupler(buffer_force=0.5e6, tube_force=0.6e6, tube_stroke=0.6)
    s = Scenario(
        speed=2.0,
        train=Train(cars=[Car(name="C1", mass=40e3)], front=[Device(name="head_coupler", law=coupler)]),
        obstacle=RigidWall(),
        end_time=0.8,
    )
    users = user_train.into_wall(2.0)
    # It leaves the wall at about 1.1 s: 1.5 s gives the collision's quiet time to pass.
    users = users.replace(train=users.train.replace(front=[Device(name="head_coupler", law=coupler)]), end_time=1.5)
    for model in ("longitudinal", "multibody"):
        for case in (s, users):
            r = railcrash.run(case.replace(model=model))
            assert r.force("front.head_coupler").min() >= 0.0, (case.name, model)
            assert r.summary()["en15227"]["complete"], (case.name, model)


def test_a_crush_through_is_an_outcome_with_its_result(tmp_path):
    """The user's train at 36 m/s (36 given as m/s, not km/h) crushes through: the run ends
    as ``crushed_through`` with its result up to then, in Python and on the command line
    (its own exit code, one line on stderr, the summary printed, the files written)."""
    s = user_train.into_wall(speed=36.0)
    with pytest.warns(railcrash.RailcrashWarning, match="ended early"):
        r = railcrash.run(s)
    assert r.status == "crushed_through" and r.time[-1] < s.end_time
    sm = r.summary()
    assert sm["stop"]["element"] and sm["energy"]["balance_error"] < 1e-9
    path = tmp_path / "fast.toml"
    s.to_toml(path)
    p = subprocess.run(
        [sys.executable, "-m", "railcrash.cli", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
    )
    from railcrash.cli import EXIT_OUTCOME

    assert p.returncode == EXIT_OUTCOME, p.stderr
    assert p.stderr.count("\n") == 2 and "crushed through" in p.stderr and "Traceback" not in p.stderr
    assert "ENDED EARLY (crushed_through)" in p.stdout
    assert (tmp_path / "out" / "summary.json").exists()


def test_a_cars_two_ends_cannot_crush_more_than_its_body_whatever_the_allowance():
    """With an allowance that lets every element crush 100 m, a car whose ends (and front
    devices) together crush more than its body's length still ends the run, naming the car."""
    s = user_train.into_wall(speed=36.0)
    short = s.replace(crush_allowance=100.0, vehicle=s.vehicle.replace(car_length=3.0))
    with pytest.warns(railcrash.RailcrashWarning):
        r = railcrash.run(short)
    assert r.status == "crushed_through"
    assert r.stop["element"] == "C1" and r.stop["value"] > 3.0
    assert "body's length, 3.00 m" in r.stop["message"]


@pytest.mark.parametrize("model", ["longitudinal", "multibody"])
def test_the_energy_by_unit_and_by_car_adds_up_to_all_the_work(model):
    """Every element's work shared among the cars it acts on, by unit: the parts add up to
    all the work done (1D: dissipated plus stored; 3D: the work by kind), and the struck
    unit takes a share."""
    s = user_train.train_to_train().replace(model=model, end_time=0.6 if model == "multibody" else 1.5)
    e = railcrash.run(s).summary()["energy"]
    by = e["by_unit"]
    total = sum(u["absorbed"] + u["braking"] for u in by["units"]) + by["outside"]
    work = e["dissipated"] + e["stored"] if model == "longitudinal" else sum(e["work_by_kind"].values())
    assert total == pytest.approx(work, rel=1e-9)
    for u in by["units"]:
        assert u["absorbed"] == pytest.approx(sum(c["absorbed"] for c in u["cars"]), rel=1e-12)
    assert [u["unit"] for u in by["units"]] == [0, 1] and by["units"][1]["absorbed"] > 0


def test_the_run_ends_at_end_time_and_counts_the_steps_it_took():
    """An end time that is not a multiple of the output interval ends there, not at the
    last multiple before it; ``steps`` is the steps taken (a run an outcome ends early
    took fewer than planned)."""
    s = railcrash.presets.get("reference-1d").replace(end_time=0.3333, output_interval=0.01)
    r = railcrash.run(s)
    sm = r.summary()
    assert r.time[-1] == pytest.approx(0.3333, abs=sm["dt"])
    assert np.all(np.diff(r.time) > 0)
    assert sm["steps"] == round(r.time[-1] / sm["dt"])
    with pytest.warns(railcrash.RailcrashWarning):
        early = railcrash.run(user_train.into_wall(speed=36.0))
    info = railcrash.model_info(user_train.into_wall(speed=36.0))
    assert early.summary()["steps"] < info["n_steps"]
    assert early.summary()["steps"] == round(early.time[-1] / early.dt)


def test_a_diverged_message_gives_rounded_numbers():
    s = railcrash.presets.spring_wall().replace(energy_limit=1e-300)
    with pytest.raises(railcrash.SimulationDiverged) as e:
        railcrash.run(s)
    value = str(e.value).rsplit(" is ", 1)[1]
    assert len(value) <= len("-1.2345e-300"), value
    assert math.isfinite(e.value.time)


def _with_car_vehicle(s: Scenario, i: int, vehicle: dict) -> Scenario:
    cars = list(s.train.cars)
    cars[i] = cars[i].replace(vehicle=vehicle)
    return s.replace(train=s.train.replace(cars=cars))


def test_a_head_car_with_its_own_inertia_pitches_as_its_inertia_says_and_no_other_changes():
    """The head car's body given twice the pitch inertia (``cars[0].vehicle``, merged over
    the scenario's): just after it meets the wall its pitch, θ ≈ M·t²/(2·I_yy) for the
    front force's moment M, is half as large; only its body changes in the built model, and
    the last car's pitch moves by less than 1 % of itself."""
    s = user_train.into_wall(5.0).replace(model="multibody", end_time=0.3)
    heavy = _with_car_vehicle(s, 0, {"body_iyy": 2 * s.vehicle.body_iyy})
    a, b = railcrash.model_info(s)["bodies"], railcrash.model_info(heavy)["bodies"]
    changed = [x["name"] for x, y in zip(a, b, strict=True) if x != y]
    assert changed == ["C1"]
    r1, r2 = railcrash.run(s), railcrash.run(heavy)
    k0 = int(np.argmax(r1.force("front.absorber") > 0))
    k = int(np.searchsorted(r1.time, r1.time[k0] + 0.005))
    p1, p2 = r1.channels["pitch:C1"], r2.channels["pitch:C1"]
    assert (p2[k] - p2[k0]) / (p1[k] - p1[k0]) == pytest.approx(0.5, abs=0.03)
    last1, last2 = r1.channels["pitch:C4"], r2.channels["pitch:C4"]
    assert np.max(np.abs(last2 - last1)) < 0.01 * np.max(np.abs(last1))


def test_a_cars_own_vehicle_data_is_validated_with_the_car_named_and_kept_in_toml(tmp_path):
    s = user_train.into_wall()
    with pytest.raises(railcrash.ScenarioError, match=r"train\.cars\[1\]\.vehicle\.body_iyy = -1"):
        _with_car_vehicle(s, 1, {"body_iyy": -1.0})
    with pytest.raises(railcrash.ScenarioError, match=r"train\.cars\[0\]\.vehicle\.car_end\.bas_mass.*base_mass"):
        _with_car_vehicle(s, 0, {"car_end": {"bas_mass": 300.0}})
    own = _with_car_vehicle(s, 0, {"car_end": {"base_mass": 300.0}})
    own.to_toml(tmp_path / "own.toml")
    back = Scenario.from_toml(tmp_path / "own.toml")
    assert back == own and back.train.cars[0].vehicle == {"car_end": {"base_mass": 300.0}}


def test_a_cars_own_length_bounds_its_own_crush():
    """In 1D a car's own ``car_length`` bounds the crush of its two ends: the short car is
    the one named, whatever the allowance."""
    s = _with_car_vehicle(user_train.into_wall(speed=36.0), 1, {"car_length": 1.0}).replace(crush_allowance=100.0)
    with pytest.warns(railcrash.RailcrashWarning):
        r = railcrash.run(s)
    assert r.stop is not None and r.stop["element"] == "C2" and r.stop["value"] > 1.0


def test_two_leading_car_bodies_meet_face_to_face_and_leave_as_their_law_gives():
    """Two equal one-car trains with no devices, in 3D: their leading bodies meet as faces
    through the moving car's crush end. The two keep their momentum, and they part no
    faster than the law's own restitution lets them: the crush law gives back only the
    elastic energy F²/(2k) of its unloading line, e = √(F²/(2k) / (½·(M/2)·v²)) = 0.25
    here, and the suspensions only take more."""
    end = laws.Crush(plateau_force=1.0e6, stroke=0.5, initial_stiffness=2e8)
    car = Car(name="A", mass=40e3, front_structure=end)
    s = Scenario(
        model="multibody",
        speed=2.0,
        train=Train(cars=[car]),
        obstacle=TrainObstacle(train=Train(cars=[car.replace(name="S")])),
        end_time=0.6,
    )
    r = railcrash.run(s)
    va, vb = r.velocity("A")[-1], r.velocity("B.S")[-1]
    assert va + vb == pytest.approx(2.0, rel=5e-3)
    e = math.sqrt((1.0e6**2 / (2 * 2e8)) / (0.5 * 20e3 * 2.0**2))
    assert 0.0 <= vb - va <= e * 2.0 + 1e-3
    assert r.force("A-B.S.ends.L").max() > 0 and r.status == "complete"


def test_spent_front_stacks_leave_the_leading_bodies_in_contact_not_passing_through():
    """The user's trains at 15 m/s (54 km/h, past what their 3 m absorbers take): once both
    stacks are spent the leading bodies meet as faces, so they close by the 6 m of the two
    stacks and barely more, never through each other."""
    s = user_train.train_to_train(15.0).replace(model="multibody", end_time=1.0)
    r = railcrash.run(s)
    closing = r.channels["x:C1"] - r.channels["x:B.C1"]
    gap = 2 * user_train.HEAD_ABSORBER_STROKE
    assert r.status == "complete" and gap < closing.max() < gap + 0.1
    assert r.force("C1-B.C1.ends.L").max() > 0


def test_a_variant_of_the_scenarios_vehicle_reaches_a_car_with_overrides_of_its_own():
    """A car that overrides only its yaw inertia still takes a variant of the scenario's
    pitch inertia (the core merges the car's overrides over the varied vehicle): doubled,
    the head car pitches half as far just after it meets the wall, in a compiled variant
    as in a scenario set by hand."""
    s = user_train.into_wall(5.0).replace(model="multibody", end_time=0.05)
    s = _with_car_vehicle(s, 0, {"body_izz": 1.6e6})
    double = {"vehicle.body_iyy": 2 * s.vehicle.body_iyy}
    compiled = railcrash.compile(s)
    base, varied = compiled.run(), compiled.run(double)
    from railcrash.sweep import with_values

    by_hand = railcrash.run(with_values(s, double))

    def early_pitch(r: railcrash.Result) -> float:
        k0 = int(np.argmax(r.force("front.absorber") > 0))
        k = int(np.searchsorted(r.time, r.time[k0] + 0.005))
        return float(r.channels["pitch:C1"][k] - r.channels["pitch:C1"][k0])

    assert early_pitch(varied) / early_pitch(base) == pytest.approx(0.5, abs=0.03)
    assert early_pitch(by_hand) == early_pitch(varied)


def test_a_coupler_s_pull_on_rebound_is_reported_beside_its_push():
    """The user's train into a wall at 10 m/s through its elastic head absorber... the cars
    spring back and the couplers pull: each coupler's ``max_tension`` is the largest draw
    force it carried (its channel, sampled, reads no more than the per-step peak, within a
    sample's change of it), in both engines, and a coupler that never pulled reads 0."""
    for model in ("longitudinal", "multibody"):
        r = railcrash.run(user_train.into_wall(10.0).replace(model=model, output_interval=1e-4, end_time=1.5))
        pulled = 0
        for c in r.summary()["couplers"]:
            sampled = max(0.0, -float(np.min(r.force(c["name"]))))
            assert c["max_tension"] >= sampled * (1 - 1e-9), (model, c["name"])
            assert c["max_tension"] <= sampled + 0.02 * max(c["max_force"], 1.0), (model, c["name"])
            pulled += c["max_tension"] > 0
        assert pulled > 0, f"{model}: no coupler pulled on the rebound"


def test_device_stacks_that_cannot_be_right_are_refused_or_warned():
    """Two devices of one stack with one name (the channels would keep one), a buffer
    outside the car body (y = 8 m on a 2.8 m end), refused naming the field; a pair of
    buffers both on one side of the centre line, warned."""
    s = user_train.into_wall()
    buffer = Device(name="buffer", law=laws.Crush(plateau_force=1e6, stroke=0.1), y=0.875)
    with pytest.raises(railcrash.ScenarioError, match=r"train.front = names \['buffer'\] given twice"):
        s.replace(train=s.train.replace(front=[buffer, buffer.replace(y=-0.875)]))
    with pytest.raises(railcrash.ScenarioError, match=r"train.front\[1\].y = 8.0: expected within the car body"):
        s.replace(train=s.train.replace(front=[buffer, buffer.replace(name="other", y=8.0)]))
    with pytest.warns(railcrash.RailcrashWarning, match="every device sits on one side"):
        s.replace(train=s.train.replace(front=[buffer, buffer.replace(name="other", y=0.5)]))


def test_buffers_between_cars_are_filed_under_their_own_kind():
    """Side buffers between the user's cars (rigid–plastic at 400 kN, under the coupler's
    1 MN so that they crush) and no end contact: their dissipation is filed under
    ``interface_device``, not ``end_contact`` (which the user never defined), in both
    engines, and in 1D each buffer is listed with its crush, their energy bounded by the work
    of their law to that crush (the buffers bottom out: past their stroke they densify)."""
    s = user_train.into_wall()
    force = 0.4e6
    buffers = [
        Device(name=f"buffer_{side}", law=laws.Crush(plateau_force=force, stroke=0.15, initial_stiffness=1e10), y=y)
        for side, y in (("L", 0.875), ("R", -0.875))
    ]
    interfaces = [itf.replace(devices=buffers, end_contact=None) for itf in s.train.interfaces]
    s = s.replace(train=s.train.replace(interfaces=interfaces))
    for model in ("longitudinal", "multibody"):
        sm = railcrash.run(s.replace(model=model)).summary()
        by_kind = sm["energy"]["dissipated_by_kind" if model == "longitudinal" else "work_by_kind"]
        assert by_kind.get("interface_device", 0.0) > 0.0, (model, by_kind)
        assert by_kind.get("end_contact", 0.0) == 0.0, (model, by_kind)
        if model == "longitudinal":
            listed = sm["interface_devices"]
            assert len(listed) == 2 * len(interfaces)

            def work(crush: float, law: laws.Crush = buffers[0].law) -> float:
                x = np.linspace(0.0, crush, 2001)
                return float(np.trapezoid(law.envelope(x), x))

            # No more than the loading work to each buffer's largest crush (what it still
            # holds at the end is stored, not dissipated), and most of it.
            loading = sum(work(d["crush"]) for d in listed)
            assert 0.9 * loading <= by_kind["interface_device"] <= loading * (1 + 1e-3)
