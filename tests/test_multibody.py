"""The multibody model against statics, symmetry, the longitudinal model and itself.

Oracles: the weight each wheel and spring carries (statics of a symmetric car), exact
mirror symmetry, Newton's first law on straight track, the longitudinal model of the same
train, the energy balance and convergence in dt.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest

import railcrash
from railcrash import Device, RigidWall, Scenario, presets
from railcrash.laws import Crush
from railcrash.vehicle import Imperfection, Push, Sides

G = 9.80665


@lru_cache
def reference() -> Scenario:
    return railcrash.presets.get("reference-3d")


def symmetric(s: Scenario) -> Scenario:
    """The same train with laterally symmetric car ends."""
    return s.replace(train=s.train.replace(cars=[c.replace(rear_sides=Sides()) for c in s.train.cars]))


@lru_cache
def run_reference() -> railcrash.MultibodyResult:
    return railcrash.run(reference())


def lateral_channels(r: railcrash.Result) -> dict[str, np.ndarray]:
    kinds = ("y", "yaw", "roll", "base_y", "base_yaw", "lateral", "yaw_a", "yaw_b")
    return {k: a for k, a in r.channels.items() if k.split(":")[0] in kinds}


def far_wall(s: Scenario) -> Scenario:
    """No obstacle within reach: a wall 100 m ahead of a crush front."""
    return s.replace(
        obstacle=RigidWall(),
        train=s.train.replace(front=[Device(name="far", law=Crush(plateau_force=1e6, stroke=0.3), gap=100.0)]),
    )


def test_at_rest_wheels_and_springs_carry_the_weight():
    s = far_wall(reference()).replace(speed=0.0, end_time=1.0)
    r = railcrash.run(s)
    wheelsets = r.summary()["wheelsets"]
    coupler_mass = s.train.interfaces[0].coupler.mass
    veh = s.vehicle
    # An intermediate car hangs half of each coupler on its bases and is symmetric, so
    # each of its 8 wheels carries an eighth of (car + one coupler).
    for car in s.train.cars[1:-1]:
        share = (car.mass + coupler_mass) * G / 8
        loads = [q for w in wheelsets if w["name"].startswith(car.name + "-") for q in w["final_load"]]
        assert len(loads) == 8
        for q in loads:
            assert q == pytest.approx(share, rel=5e-3)
        # The primary spring of each axle box carries the bogie and its share of the body.
        bogie, wheelset = veh.bogie.mass, veh.wheelset.mass
        hung = (car.mass + coupler_mass - 2 * bogie - 4 * wheelset) / 2
        primary = (hung + bogie) * G / 4
        air = hung * G / 2
        springs = r._raw["final_spring_deflection"]
        assert springs[f"{car.name}-B1-W1.primary.L"][2] == pytest.approx(primary / veh.primary.kz, rel=5e-3)
        assert springs[f"{car.name}-B2.air_spring.R"][2] == pytest.approx(air / veh.secondary.kz, rel=5e-3)
    total = sum(sum(w["final_load"]) for w in wheelsets)
    weight = sum(
        b["mass"] for b in r._raw["bodies"] if math.isfinite(b["mass"]) and b["name"] not in ("wall", "interface")
    )
    assert total == pytest.approx(weight * G, rel=5e-3)


def test_running_freely_on_straight_track_stays_on_line():
    s = far_wall(reference()).replace(end_time=2.0)
    r = railcrash.run(s)
    sm = r.summary()
    assert max(w["max_lateral"] for w in sm["wheelsets"]) < 1e-3
    assert max(max(w["max_lift"]) for w in sm["wheelsets"]) < 1e-4
    assert not sm["derailed_wheelsets"]
    v = r.channels["velocity:M1"]
    assert v[-1] == pytest.approx(v[0], rel=1e-3), "no obstacle, no brake: the speed holds"


def test_symmetric_train_stays_symmetric():
    r = railcrash.run(symmetric(reference()))
    worst = max(float(np.abs(a).max()) for a in lateral_channels(r).values())
    assert worst < 1e-9
    assert not r.summary()["derailed_wheelsets"]


def test_weak_side_turns_the_end_toward_it_and_mirrors_exactly():
    right_weak = run_reference()
    s = reference()
    left = s.replace(train=s.train.replace(cars=[c.replace(rear_sides=c.rear_sides.mirrored()) for c in s.train.cars]))
    left_weak = railcrash.run(left)
    for name in ("M1", "M2", "M3", "M4"):
        crush_r = right_weak.channels[f"crush:{name}.rear.right"].max()
        crush_l = right_weak.channels[f"crush:{name}.rear.left"].max()
        assert crush_r > crush_l, name
        # A positive yaw turns a rear base's outward axis (−x) toward −y: the right side.
        k = int(np.argmax(np.abs(right_weak.channels[f"base_yaw:{name}.rear"])))
        assert right_weak.channels[f"base_yaw:{name}.rear"][k] > 0, name
    for k, a in lateral_channels(right_weak).items():
        if k.split(":")[0] in ("y", "base_y", "lateral"):
            np.testing.assert_allclose(left_weak.channels[k], -a, atol=1e-9, err_msg=k)


def free_hinges(s: Scenario) -> Scenario:
    v = s.vehicle
    free = {"friction_arm": 0.0, "spring": [(0.0, 0.0), (1.0, 0.0)]}
    return s.replace(
        vehicle=v.replace(pitch_hinge=v.pitch_hinge.replace(**free), yaw_hinge=v.yaw_hinge.replace(**free))
    )


@pytest.mark.parametrize("hinges", ["restrained", "free"])
def test_no_jackknife_under_a_slow_push(hinges):
    s = reference() if hinges == "restrained" else free_hinges(reference())
    s = symmetric(s).replace(
        speed=0.0,
        end_time=1.5,
        push=Push(force=2.0e6, ramp_time=1.0),
        imperfections=[Imperfection(car="M4", lateral=1e-3)],
    )
    r = railcrash.run(s)
    forces = [r.channels[f"force:{c['name']}"].max() for c in r.summary()["couplers"]]
    assert max(forces) > 1.8e6, "the push reached the couplers"
    worst = max(float(np.abs(r.channels[k]).max()) for k in r.channels if k.split(":")[0] in ("y", "base_y", "lateral"))
    if hinges == "restrained":
        assert worst < 5e-3
    else:
        # The modelling error DESIGN.md warns of: two free hinges are a mechanism.
        assert worst > 5e-2


def test_agrees_with_the_longitudinal_model_when_symmetric():
    s = symmetric(reference())
    three = railcrash.run(s).summary()
    one = railcrash.run(s.replace(model="longitudinal")).summary()
    for a, b in zip(one["couplers"], three["couplers"], strict=True):
        assert b["max_force"] == pytest.approx(a["max_force"], rel=0.10), a["name"]
    assert three["front"]["crush"] == pytest.approx(one["front"]["crush"], rel=0.10)
    assert three["front"]["max_force"] == pytest.approx(one["front"]["max_force"], rel=0.10)


def test_energy_balance_and_dt_convergence():
    base = run_reference()
    sm = base.summary()
    assert abs(sm["energy"]["max_balance_error"]) < 0.01
    half = railcrash.run(reference().replace(dt=base.dt / 2)).summary()
    for a, b in zip(sm["couplers"], half["couplers"], strict=True):
        assert b["max_force"] == pytest.approx(a["max_force"], rel=0.02)
        assert b["max_stroke"] == pytest.approx(a["max_stroke"], rel=0.02)
    assert half["front"]["crush"] == pytest.approx(sm["front"]["crush"], rel=0.02)
    assert half["energy"]["dissipated"] == pytest.approx(sm["energy"]["dissipated"], rel=0.02)


def test_summary_has_every_multibody_field():
    sm = run_reference().summary()
    assert [c["name"] for c in sm["cars"]] == [f"M{i}" for i in range(1, 9)]
    assert len(sm["wheelsets"]) == 32 and sm["wheelsets"][4]["name"] == "M2-B1-W1"
    for w in sm["wheelsets"]:
        assert len(w["max_lift"]) == 2 and isinstance(w["derailed"], bool)
    for c in sm["cars"]:
        assert {"lateral_buckling", "underframe_crush", "yaw_max"} <= set(c)
        assert set(c["underframe_crush"]) == {
            "front_left",
            "front_right",
            "rear_left",
            "rear_right",
            "front_vertical",
            "rear_vertical",
        }
    for c in sm["couplers"]:
        assert {
            "buckling_onset",
            "pitch_max",
            "yaw_max",
            "drawbar_kink_deg",
            "max_force",
            "max_stroke",
            "stage_reached",
        } <= set(c)
    assert sm["en15227"]["wheel_lift_limit"] == pytest.approx(0.75 * 0.028)
    assert isinstance(sm["sawtooth"]["detected"], bool)
    import json

    json.dumps(sm)


def test_multibody_scenario_round_trips_through_toml(tmp_path):
    s = reference().replace(imperfections=[Imperfection(car="M3", lateral=-1e-3)])
    text = s.to_toml()
    assert 'model = "multibody"' in text
    assert Scenario.from_toml(text) == s


def test_train_into_an_identical_standing_train_conserves_momentum():
    """An identical unbraked train at rest: momentum is shared (v_A + v_B = v, equal
    masses), and the structures take at most ¼·M·v², the perfectly plastic limit (the
    buffers and elastic ends give some back)."""
    s = symmetric(reference())
    s = s.replace(obstacle=railcrash.TrainObstacle(train=s.train, speed=0.0), end_time=1.2)
    r = railcrash.run(s)
    v = s.speed
    v_a = np.mean([r.channels[f"velocity:{c.name}"][-1] for c in s.train.cars])
    # Velocities are along the track's +x: the standing train is pushed off along +x.
    v_b = np.mean([r.channels[f"velocity:B.{c.name}"][-1] for c in s.train.cars])
    assert v_a + v_b == pytest.approx(v, rel=0.01)
    assert 0 < v_b and v_a < v
    sm = r.summary()
    mass = sum(b["mass"] for b in r._raw["bodies"] if math.isfinite(b["mass"]))
    taken = sm["energy"]["initial"] - sm["energy"]["final_kinetic"]
    assert 0.5 * 0.25 * mass * v * v < taken <= 1.01 * 0.25 * mass * v * v
    assert abs(sm["energy"]["max_balance_error"]) < 0.01
    assert {c["name"] for c in sm["couplers"]} >= {"M1-M2", "B.M1-B.M2"}


def test_a_braked_second_train_takes_the_brakes_impulse():
    """The standing train brakes every wheelset (a quarter of its car's mass at the
    deceleration, as a torque against its spin that the wheel–rail friction turns into
    force). The rails' only impulse is the brakes': the trains' momentum together with the
    wheelsets' rolling momentum Σ I·ω/r drops by Σ m·a·∫tanh(v/v_s)dt, and the balance
    closes."""
    s = symmetric(reference())
    decel = 1.0
    s = s.replace(obstacle=railcrash.TrainObstacle(train=s.train, speed=0.0, brake_deceleration=decel), end_time=1.0)
    r = railcrash.run(s)
    ch = r.channels
    m_car = s.train.cars[0].mass + s.train.interfaces[0].coupler.mass
    ws = s.vehicle.wheelset
    radius = s.vehicle.wheel_rail.wheel_radius
    spins = [k for k in ch if k.startswith("spin:")]
    assert len(spins) == 64

    def momentum(k: int) -> float:
        linear = sum(m_car * ch[f"velocity:{p}{c.name}"][k] for p in ("", "B.") for c in s.train.cars)
        return linear + sum(ws.iyy * ch[n][k] / radius for n in spins)

    vs = s.obstacle.brake_slip_velocity
    braked = [n for n in spins if n.startswith("spin:B.")]
    assert len(braked) == 32
    # The brake law on the recorded spins: a quarter of a car's m·a per wheelset.
    impulse = sum(s.train.cars[0].mass * decel / 4 * np.trapezoid(np.tanh(ch[n] * radius / vs), r.time) for n in braked)
    assert impulse > 0.3 * m_car * len(s.train.cars) * decel
    # 5 %: the momentum takes each car body's speed for its whole car (the bogies and
    # wheelsets lag it by their suspension travel); without brakes it holds to 0.01 %.
    assert momentum(0) - momentum(-1) == pytest.approx(impulse, rel=0.05)
    sm = r.summary()
    assert sm["energy"]["work_by_kind"]["brakes"] > 0
    assert abs(sm["energy"]["max_balance_error"]) < 0.01


def test_unknown_imperfection_car_names_the_field():
    s = reference().replace(imperfections=[Imperfection(car="M9", lateral=1e-3)])
    with pytest.raises(railcrash.ScenarioError, match=r"imperfections\[0\].car"):
        railcrash.run(s)


def test_an_imperfection_beyond_the_flangeway_clearance_is_refused():
    # Whole cars move with their wheelsets: 20 mm would start them inside the rails.
    s = reference().replace(imperfections=[Imperfection(car="M2", lateral=0.02)])
    with pytest.raises(railcrash.ScenarioError, match=r"imperfections\[0\].lateral"):
        railcrash.run(s)
    railcrash.model_info(reference().replace(imperfections=[Imperfection(car="M2", lateral=0.008)]))


def test_a_body_only_imperfection_leaves_the_running_gear_on_the_track():
    s = reference().replace(end_time=0.01, imperfections=[Imperfection(car="M2", lateral=0.02, body_only=True)])
    r = railcrash.run(s)
    assert r.channels["y:M2"][0] == pytest.approx(0.02)
    assert r.channels["base_y:M2.front"][0] == pytest.approx(0.02)
    assert all(r.channels[f"lateral:M2-B{b}-W{w}"][0] == 0.0 for b in (1, 2) for w in (1, 2))


def test_lateral_stops_report_contact_on_either_side():
    # Bodies pushed 35 mm to the left and to the right both meet their bogies' lateral stops
    # (30 mm free gap): the event does not depend on the side.
    for side in (1, -1):
        s = reference().replace(
            speed=0.0, end_time=0.02, imperfections=[Imperfection(car="M4", lateral=side * 0.035, body_only=True)]
        )
        hits = {e.where for e in railcrash.run(s).events if e.kind == "lateral_stop_hit"}
        assert hits == {"M4-B1.lateral_stop", "M4-B2.lateral_stop"}, side


def test_coupled_cars_stay_together_on_rebound_3d():
    # As in the longitudinal model: run on to 3 s, no two coupled car bodies part by more
    # than the draft gear can stretch with all the energy left at 0.6 s.
    s = reference().replace(end_time=3.0, record_stored_energy=True)
    r = railcrash.run(s)
    itf = s.train.interfaces[0]
    draft_gear = itf.coupler.law.tension_stiffness
    k0 = int(np.searchsorted(r.time, 0.6))
    e = r.channels["energy:kinetic"][k0] + r.channels["energy:stored"][k0]
    bound = math.sqrt(2 * e / draft_gear)
    cars = [c.name for c in s.train.cars]
    for a, b in zip(cars, cars[1:]):
        gap = r.channels[f"x:{a}"] - r.channels[f"x:{b}"]
        stretch = gap - gap[0]
        assert stretch.max() < bound, (a, b, stretch.max(), bound)
    # The cars leave as one train, oscillating in their draft gears (a spread of a few
    # tenths of m/s), not as cars flying apart (with compression-only ends: -0.01 to -2.4 m/s).
    v = [r.channels[f"velocity:{c}"][-1] for c in cars]
    assert max(v) - min(v) < 0.5 * abs(np.mean(v))


def test_car_ends_meeting_at_an_angle_carry_the_moment_their_two_edges_give():
    """Two car bodies whose end faces touch (no gap), the second turned by θ about its
    centre: the faces' right edge closes by a·(cos θ − 1) + w·sin θ (a the face's distance
    from the car centre, w its half-width) and carries half the contact law there, the
    left edge opens and carries nothing: a yaw moment w·F_R, which a point on the centre
    line could not carry."""
    s = reference()
    v = s.vehicle
    law = presets.car_body_end(presets.REAR_END_MAX)
    itfs = [i.replace(end_gap=0.0, end_contact=law) for i in s.train.interfaces]
    theta = 5e-4
    s = s.replace(
        speed=0.0,
        end_time=4e-4,
        output_interval=2e-4,
        train=s.train.replace(interfaces=itfs),
        imperfections=[Imperfection(car="M2", lateral=0.0, yaw=theta)],
    )
    r = railcrash.run(s)
    a, w = 0.5 * v.car_length, v.car_end.face_half_width
    closing = a * (math.cos(theta) - 1.0) + w * math.sin(theta)
    expected = 0.5 * float(law.envelope([closing])[0])
    assert expected > 0
    assert r.channels["force:M1-M2.ends.R"][1] == pytest.approx(expected, rel=1e-3)
    assert r.channels["force:M1-M2.ends.L"][1] == 0.0
    # Mirrored: the other edge.
    m = railcrash.run(s.replace(imperfections=[Imperfection(car="M2", lateral=0.0, yaw=-theta)]))
    assert m.channels["force:M1-M2.ends.L"][1] == pytest.approx(expected, rel=1e-3)
    assert m.channels["force:M1-M2.ends.R"][1] == 0.0


def test_a_car_body_pitches_under_steady_acceleration_as_its_suspension_statics_say():
    """One car pushed at its body's centre of mass by a force ramped up and held: at a
    steady acceleration a the body drags its running gear (bogie frames, wheelsets with
    their spin inertia I/r², mounting bases) along through elements below its centre of
    mass: the traction rods at the bogie frame's height, the air springs' shear at theirs,
    the end structures at the coupler's. Their moment about the centre of mass over the
    body's pitch stiffness is the pitch, closed form (the dive a decelerating car shows, in
    the other direction): each bogie heaves on its two air springs in series with its four
    axle boxes, k_b, so the stiffness is 2·k_b·s²."""
    s = reference()
    v = s.vehicle
    car = s.train.cars[0].replace(name="C1")
    one = s.replace(
        train=railcrash.Train(cars=[car], interfaces=[], front=[]),
        speed=0.0,
        end_time=4.0,
        obstacle=RigidWall(devices=[Device(name="far", law=Crush(plateau_force=1e6, stroke=0.3), gap=100.0)]),
        push=Push(force=60e3, ramp_time=1.5),
        imperfections=[],
    )
    r = railcrash.run(one)
    t = r.time
    late = t > 2.5
    a = float(np.polyfit(t[late], r.channels["velocity:C1"][late], 1)[0])
    pitch = float(np.mean(r.channels["pitch:C1"][late]))
    sec, ws, bog, ce = v.secondary, v.wheelset, v.bogie, v.car_end
    running_gear = 2 * bog.mass + 4 * (ws.mass + ws.iyy / v.wheel_rail.wheel_radius**2)
    rod = sec.traction_stiffness / (sec.traction_stiffness + 2 * sec.kx)  # share through the rods
    moment = a * (
        running_gear
        * (rod * (v.body_cog_height - v.bogie_cog_height) + (1 - rod) * (v.body_cog_height - v.air_spring_height))
        + 2 * ce.base_mass * (v.body_cog_height - v.coupler_height)
    )
    k_bogie = 1 / (1 / (2 * sec.kz) + 1 / (4 * v.primary.kz))
    expected = moment / (2 * k_bogie * (0.5 * v.bogie_spacing) ** 2)
    assert a > 1.0
    # Pushed forward, the running gear pulls back below the centre of mass: nose down (+).
    assert pitch == pytest.approx(expected, rel=0.03), (pitch, expected)


@pytest.mark.slow
def test_the_reference_train_runs_on_to_100_s_with_its_balance_closed():
    """The reference train left to run on to 100 s: its energy balance stays within 1e-3 at
    every sample. It diverged at 91.3 s when issue 17 was filed: with car ends that carried
    no tension, M1's front mounting base came loose on rebound and yawed past 1 rad, where
    its tilt tie fluttered (the next test reproduces that in seconds)."""
    s = reference().replace(end_time=100.0, output_interval=0.05)
    sm = railcrash.run(s).summary()
    assert abs(sm["energy"]["max_balance_error"]) < 1e-3


@pytest.mark.slow
def test_a_loose_mounting_base_yawed_far_does_not_flutter():
    """The mechanism of the 91.3 s divergence. A base whose end halves carry no tension
    hangs on its tilt tie and swings free in yaw. The tie measured its tilt as the
    small-angle vector of Ra^T·Rb, whose stiffness about a large yaw ψ is
    k/2·[[1+cos ψ, −sin ψ], [sin ψ, 1+cos ψ]]: not symmetric, so not conservative, and with
    the tie's damping it grows past a yaw of about 1 rad (217 Hz). With a twentieth of the
    damping the threshold drops to about 0.05 rad, reached in 30 s: the run diverged at
    36.7 s. The tie is now the potential k·(1 − a_z·b_z), exact at any yaw."""
    s = reference()
    end = s.vehicle.car_end.replace(rotational_damping=1.5e3, tension_strength=0.0)
    s = s.replace(end_time=40.0, output_interval=0.01, vehicle=s.vehicle.replace(car_end=end))
    r = railcrash.run(s)
    yaw = max(float(np.max(np.abs(v))) for k, v in r.channels.items() if k.startswith("base_yaw:"))
    assert yaw > 0.05  # the base did swing past the old threshold
    assert abs(r.summary()["energy"]["max_balance_error"]) < 1e-3


def _damped_step(inertia: float, k: float, c: float) -> float:
    """The central-difference stable step of a damped oscillator, 2/ω·(√(1+ζ²) − ζ)."""
    omega = math.sqrt(k / inertia)
    zeta = c / (2 * inertia * omega)
    return 2 / omega * (math.sqrt(1 + zeta**2) - zeta)


def test_the_stable_step_names_the_body_its_degree_of_freedom_and_what_sets_it():
    """The reference train's step is set by the roll of the leading mounting base: the
    message names the field that sets its inertia and the stiffness and damping against
    it, and the step follows from them (2/ω, reduced by the damping ratio ζ:
    2/ω·(√(1+ζ²) − ζ)). Raising that inertia lengthens the step: the field named is the
    one that matters (raising base_mass, which the old message left a user to try, does not)."""
    import re

    s = railcrash.presets.get("reference-3d")
    info = railcrash.model_info(s)
    text = info["dt_limited_by"]
    m = re.match(
        r"roll \(about x\) of M1\.front_base: vehicle\.car_end\.base_inertia ([\d.]+) kg·m² against ([\d.e+]+) N·m/rad "
        r"and ([\d.e+]+) N·m·s/rad \(most from element front\.",
        text,
    )
    assert m, text
    inertia, k, c = (float(g) for g in m.groups())
    assert inertia == s.vehicle.car_end.base_inertia
    assert info["dt_critical"] == pytest.approx(_damped_step(inertia, k, c), rel=2e-3)
    heavier = s.replace(vehicle=s.vehicle.replace(car_end=s.vehicle.car_end.replace(base_inertia=160.0)))
    massive = s.replace(vehicle=s.vehicle.replace(car_end=s.vehicle.car_end.replace(base_mass=1000.0)))
    # Four times the inertia: the step grows until the next limiter sets it.
    assert railcrash.model_info(heavier)["dt_critical"] > 1.1 * info["dt_critical"]
    assert not railcrash.model_info(heavier)["dt_limited_by"].startswith("roll (about x) of M1.front_base")
    assert railcrash.model_info(massive)["dt_critical"] == pytest.approx(info["dt_critical"], rel=1e-9)


def test_the_3d_step_is_not_rounded_and_samples_are_interpolated_to_uniform_times():
    """The multibody step is the stable estimate × dt_safety, not rounded down to divide
    the output interval (2.37e-4 s, not 2e-4: 1.18× the steps): each sample is
    interpolated linearly between the two steps around its time. The samples are uniform
    (the CFC 60 filter and the EN 15227 windows need them); a train running freely keeps
    x = v·t at them (linear interpolation of linear motion is exact); a coupler's stage
    stays a whole number (taken from the nearer step, not averaged)."""
    s = far_wall(reference()).replace(end_time=0.2)
    info = railcrash.model_info(s)
    assert info["dt"] == pytest.approx(s.dt_safety * info["dt_critical"], rel=1e-12)
    per_sample = s.output_interval / info["dt"]
    assert abs(per_sample - round(per_sample)) > 0.01  # the step does not divide the interval
    r = railcrash.run(s)
    k = np.arange(len(r.time))
    assert r.time == pytest.approx(np.minimum(k * s.output_interval, s.end_time), rel=1e-12, abs=1e-15)
    x = r.channels["x:M1"]
    assert x - x[0] == pytest.approx(s.speed * r.time, abs=1e-6)
    stages = np.concatenate([v for name, v in r.channels.items() if name.startswith("stage:")])
    assert (stages == np.round(stages)).all()


def test_a_3d_run_that_ends_early_keeps_its_last_state_with_its_energy():
    """A run stopped once the collision is over ends between two sample times: its last
    sample is its state at the stop (not interpolated towards a state before it, which has
    no stored energy recorded), so the energy terms there are finite."""
    s = railcrash.presets.until_over(railcrash.presets.get("reference-3d"))
    r = railcrash.run(s)
    sm = r.summary()
    assert sm["collision_over_at"] is not None and r.time[-1] < s.end_time
    assert r.time[-2] < r.time[-1] <= r.time[-2] + s.output_interval + sm["dt"]
    for term in ("stored", "dissipated"):
        assert np.isfinite(r.channels[f"energy:{term}"][-1]), term
    assert sm["energy"]["dissipated"] == r.channels["energy:dissipated"][-1]


def test_tread_friction_no_longer_limits_the_step():
    """The tread's regularised friction is bounded by the contact's effective mass (the
    wheelset's translation, spin and yaw: ½/(1/m + r²/I_yy + h²/I_zz)), which keeps its
    damping below 1.8 of that mass per step, stable at any step: so it is no longer counted
    in the step estimate. With the leading base ten times stiffer in roll the next limiter
    is the base's translation on its devices, not a wheelset's spin, and the step is the
    damped oscillator's 2/ω·(√(1+ζ²) − ζ) from the numbers it names."""
    import re

    s = railcrash.presets.get("reference-3d")
    s = s.replace(vehicle=s.vehicle.replace(car_end=s.vehicle.car_end.replace(base_inertia=400.0)))
    info = railcrash.model_info(s)
    text = info["dt_limited_by"]
    assert "-W" not in text.split(":")[0], text
    m = re.match(
        r"translation of M1\.front_base: vehicle\.car_end\.base_mass ([\d.]+) kg against ([\d.e+]+) N/m "
        r"and ([\d.e+]+) N·s/m",
        text,
    )
    assert m, text
    mass, k, c = (float(g) for g in m.groups())
    assert info["dt_critical"] == pytest.approx(_damped_step(mass, k, c), rel=2e-3)


def test_heavy_wheel_loads_keep_the_energy_balance():
    """Ten loaded 80 t wagons (98 kN a wheel, half as much again as the EMU's) behind a
    locomotive into standing wagons: the tread friction, bounded by the contact's effective
    mass, keeps the energy balance (with the old bound, half the wheelset's translational
    mass, it let the friction damping pass the explicit step's limit under these loads:
    1.2 % of the energy lost in the wheel–rail contacts, 48 kJ)."""
    sm = railcrash.run(railcrash.presets.get("loco-wagons-3d")).summary()
    assert abs(sm["energy"]["balance_error"]) < 1e-4
    assert sm["energy"]["work_by_kind"]["wheel_rail"] < 1e-3 * sm["energy"]["initial"]


def test_a_coupling_that_cannot_push_carries_no_compression_in_either_engine():
    """A tension-only coupling (a screw coupling's draw gear, no buffers, no end contact)
    between two cars into a wall: its law carries no compression, so neither engine's
    coupler may (3D once made its folded bar bear on its solid length, 5.5 MN), and with
    nothing between the car bodies both runs end as an outcome naming it: 1D once the crush
    passes the law's length, 3D once the bar has folded far enough for the bases to meet."""
    from railcrash.laws import PiecewiseLinear

    s = reference()
    chain = PiecewiseLinear(points=[(-0.2, -2e6), (0.0, 0.0), (1.0, 0.0)])
    itf = s.train.interfaces[0]
    itf = itf.replace(coupler=itf.coupler.replace(law=chain), end_contact=None)
    pair = s.replace(
        train=s.train.replace(cars=s.train.cars[:2], interfaces=[itf]), speed=5.0, end_time=1.0, imperfections=[]
    )
    for model in ("longitudinal", "multibody"):
        with pytest.warns(railcrash.RailcrashWarning):
            sm = railcrash.run(pair.replace(model=model)).summary()
        assert sm["couplers"][0]["max_force"] == 0.0, model
        assert sm["stop"]["kind"] == "crushed_through" and sm["stop"]["element"] == "M1-M2", (model, sm["stop"])
    assert "carries no compression" in sm["stop"]["message"]


def test_the_interface_load_is_the_coupler_and_the_car_bodies_contact_together():
    """Between two cars the load goes through the coupler and, once the car bodies meet,
    through their end contact too: the summary's interface load is the largest sum of the
    recorded forces, and without an end contact it is the coupler's own largest."""
    s = presets.get("reference-model-4")  # its car bodies meet; Model 3's buckle past each other
    r = railcrash.run(s)
    met = False
    for c in r.summary()["couplers"]:
        n = c["name"]
        total = np.asarray(r.channels[f"force:{n}"], dtype=float)
        for side in ("L", "R"):
            total = total + r.channels[f"force:{n}.ends.{side}"]
        assert c["max_interface_load"] == float(total.max())
        met |= c["max_interface_load"] > float(np.max(r.channels[f"force:{n}"]))
    assert met, "no car bodies met: the end contacts were not counted"
    apart = railcrash.run(
        s.replace(train=s.train.replace(interfaces=[i.replace(end_contact=None) for i in s.train.interfaces]))
    )
    for c in apart.summary()["couplers"]:
        assert c["max_interface_load"] == float(np.max(apart.channels[f"force:{c['name']}"]))
