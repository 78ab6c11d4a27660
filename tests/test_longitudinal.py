"""The longitudinal engine against exact results (closed forms and conservation laws)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import railcrash
from railcrash import presets

M = 50_000.0  # kg, every oracle car
V = 25 / 3.6  # m/s
F = 1.5e6  # N


def run(s: railcrash.Scenario) -> tuple[railcrash.Result, dict]:
    r = railcrash.run(s)
    return r, r.summary()


def stop_time(r: railcrash.Result, node: str) -> float:
    """First time the node's velocity reaches zero, interpolated between samples."""
    v = r.velocity(node)
    k = int(np.argmax(v <= 0.0))
    assert k > 0, "never stopped"
    t0, t1, v0, v1 = r.time[k - 1], r.time[k], v[k - 1], v[k]
    return float(t0 + (t1 - t0) * v0 / (v0 - v1))


def test_single_mass_on_constant_force_absorber():
    r, s = run(presets.single_absorber(mass=M, speed=V, force=F))
    assert s["front"]["crush"] == pytest.approx(M * V**2 / (2 * F), rel=0.005)
    assert stop_time(r, "M1") == pytest.approx(M * V / F, rel=0.005)
    assert abs(s["energy"]["balance_error"]) < 0.005


def test_linear_spring_on_a_wall():
    k = 5e7
    r, s = run(presets.spring_wall(mass=M, speed=V, stiffness=k))
    assert s["front"]["max_force"] == pytest.approx(V * math.sqrt(k * M), rel=0.005)
    closed = [e.time for e in r.events if e.kind == "contact_closed"]
    opened = [e.time for e in r.events if e.kind == "contact_opened"]
    assert len(closed) == 1 and len(opened) == 1
    assert opened[0] - closed[0] == pytest.approx(math.pi * math.sqrt(M / k), rel=0.005)
    # Elastic: the mass leaves at its impact speed.
    assert r.velocity("M1")[-1] == pytest.approx(-V, rel=0.005)


@pytest.mark.parametrize("n", [3, 8])
def test_equal_strength_chain_crushes_only_at_the_front(n):
    r, s = run(presets.uniform_chain(n_cars=n, mass=M, speed=V, front_force=F, coupler_force=F, end_time=1.0 + 0.3 * n))
    assert s["front"]["crush"] == pytest.approx(n * M * V**2 / (2 * F), rel=0.01)
    # The couplers stay locked (elastic deflection only) and carry F·(N - i)/N while the
    # front crushes, averaged over the steady part of the crush.
    crush_time = n * M * V / F
    window = (r.time > 0.3 * crush_time) & (r.time < 0.8 * crush_time)
    for i, c in enumerate(s["couplers"], start=1):
        assert c["max_stroke"] < 1e-3
        mean = r.force(c["name"])[window].mean()
        assert mean == pytest.approx(F * (n - i) / n, rel=0.01), c["name"]
    assert abs(s["energy"]["balance_error"]) < 0.005


def test_strong_front_weak_couplers():
    """Front 3000 kN, couplers 1500 kN, unlimited stroke: car 1 decelerates at
    (3000-1500)/50 t = 30 m/s², so it stops at v/30 = 0.2315 s after crushing
    v²/60 = 0.804 m (25 % of the energy); the other seven crush interface 1 by 4.823 m."""
    r, s = run(presets.front_3000())
    e = s["energy"]
    assert s["front"]["crush"] == pytest.approx(V**2 / 60, rel=0.01)
    assert s["couplers"][0]["max_stroke"] == pytest.approx(4.823, rel=0.01)
    assert stop_time(r, "M1") == pytest.approx(V / 30, rel=0.01)
    assert e["dissipated_by_kind"]["front_device"] / e["initial"] == pytest.approx(0.25, rel=0.01)
    assert e["dissipated_by_kind"]["coupler"] / e["initial"] == pytest.approx(0.75, rel=0.01)
    assert all(c["max_stroke"] < 1e-3 for c in s["couplers"][1:])
    assert abs(e["balance_error"]) < 0.005


def sequential_locking(n: int, mass: float, v: float, force: float, stroke: float) -> list[float]:
    """Rigid–plastic oracle: the front, then each coupler in turn crushes at `force` while
    the cars behind it decelerate together; a fully stroked element locks and the car in
    front of the moving block stops. Returns the crush of the front and of each coupler."""
    crushes = []
    v2 = v * v
    for moving in range(n, 0, -1):
        a = force / (moving * mass)
        s = min(stroke, v2 / (2 * a))
        crushes.append(s)
        v2 -= 2 * a * s
        if v2 <= 0:
            break
    return crushes + [0.0] * (n - len(crushes))


def test_stroke_limited_chain_locks_in_sequence():
    oracle = sequential_locking(8, M, V, F, 0.5)
    # The numbers quoted in the issue follow from it.
    assert oracle[:6] == [0.5] * 6 and oracle[6] == pytest.approx(0.39, abs=0.005) and oracle[7] == 0.0
    r, s = run(presets.stroke_limited())
    crush = [s["front"]["crush"]] + [c["max_stroke"] for c in s["couplers"]]
    for got, want in zip(crush[:6], oracle[:6], strict=True):
        assert got >= want  # used its full stroke (and a little of the stop)
    # The seventh element crushes with what five lockings left: 6 % of the initial energy.
    # The oracle's lockings are perfectly inelastic; the model's stops give back a little
    # on every re-contact (elastically, on their unloading line), so the energy the last
    # element meets is compared as a share of the initial energy: within 0.5 %.
    ke0 = 0.5 * 8 * M * V**2
    assert F * abs(crush[6] - oracle[6]) < 0.005 * ke0
    assert crush[7] < 0.01
    plateau_energy = F * sum(min(c, 0.5) for c in crush)
    assert plateau_energy == pytest.approx(F * sum(oracle), rel=0.05)
    assert s["energy"]["initial"] == pytest.approx(0.5 * 8 * M * V**2, rel=1e-9)


def test_train_into_standing_train_matches_wall_at_half_speed():
    r, s = run(presets.train_to_train(speed=V))
    total_mass = 8 * M
    # Momentum: both trains end at v/2; energy: ¼·M·v² is dissipated.
    for c in s["cars"]:
        assert c["final_velocity"] == pytest.approx(V / 2, rel=0.005), c["name"]
    assert s["energy"]["dissipated"] == pytest.approx(0.25 * total_mass * V**2, rel=0.005)
    # Each train sees what it would against a rigid wall at v/2.
    w, sw = run(presets.uniform_chain(front_force=3.0e6, coupler_force=1.5e6, speed=V / 2, end_time=1.5))
    a_train = s["couplers"][:7]
    b_train = s["couplers"][7:]
    for ca, cb, cw in zip(a_train, b_train, sw["couplers"], strict=True):
        assert ca["max_stroke"] == pytest.approx(cw["max_stroke"], rel=0.005, abs=1e-3)
        assert cb["max_stroke"] == pytest.approx(cw["max_stroke"], rel=0.005, abs=1e-3)
    # The two fronts in series crush as much together as the two walls would.
    fronts = s["front"]["crush"] + s["obstacle_devices"][0]["crush"]
    assert fronts == pytest.approx(2 * sw["front"]["crush"], rel=0.005)


@pytest.mark.parametrize(
    "name", ["reference-1d", "single-absorber", "equal-strength", "front-3000", "stroke-limited", "wagon"]
)
def test_energy_balance_closes(name):
    _, s = run(presets.get(name))
    assert abs(s["energy"]["max_balance_error"]) < 0.005


def _metrics(s: dict) -> dict[str, float]:
    out = {"front.crush": s["front"]["crush"], "front.max_force": s["front"]["max_force"]}
    for c in s["couplers"]:
        out[f"{c['name']}.max_force"] = c["max_force"]
        out[f"{c['name']}.max_stroke"] = c["max_stroke"]
    for c in s["cars"]:
        out[f"{c['name']}.mean_deceleration"] = c["mean_deceleration"]
        out[f"{c['name']}.final_velocity"] = c["final_velocity"]
    out["energy.dissipated"] = s["energy"]["dissipated"]
    return out


@pytest.mark.parametrize("name", ["reference-1d", "front-3000"])
def test_halving_dt_changes_metrics_by_less_than_one_percent(name):
    base = presets.get(name)
    r1 = railcrash.run(base)
    r2 = railcrash.run(base.replace(dt=r1.dt / 2))
    m1, m2 = _metrics(r1.summary()), _metrics(r2.summary())
    # Metrics near zero (a locked coupler's elastic stroke) are compared against the scale
    # of their kind; a car's residual velocity at the end against the impact speed (a
    # rebounding car's 1.15 m/s moves by 0.02 m/s: 0.25 % of the 6.9 m/s it hit at).
    scale = {k: max(abs(v) for kk, v in m1.items() if kk.split(".")[-1] == k.split(".")[-1]) for k in m1}
    for k in scale:
        if k.endswith("final_velocity"):
            scale[k] = 20 * base.speed
    for k in m1:
        assert abs(m2[k] - m1[k]) <= 0.01 * max(abs(m1[k]), 0.05 * scale[k]), (k, m1[k], m2[k])


def test_reference_1d_follows_the_four_stage_law():
    _, s = run(presets.reference_1d())
    names = [c["name"] for c in s["couplers"]]
    assert names == [f"M{i}-M{i + 1}" for i in range(1, 8)]
    for c in s["couplers"]:
        # The four-stage law never carries more than its buckling plateau.
        assert c["max_force"] <= 4.994e6 * (1 + 1e-9)
    # The devices and the tubes cannot take the train's energy (10.7 MJ against 2.2 MJ in
    # the front devices and 0.6 MJ per tube), so couplers go past their tubes; the leading
    # ones carry the most. (Whether M1–M2 itself reaches the plateau is a knife edge: its
    # peak is within 0.1 % of it and flips with the time step.)
    assert s["couplers"][0]["stage_reached"] in ("rigid", "buckling")
    assert any(c["stage_reached"] == "buckling" for c in s["couplers"][:4])
    kinds = {e["kind"] for e in s["events"]}
    assert {"tube_crush_started", "stroke_exhausted", "buckling_plateau_reached"} <= kinds


def test_user_dt_above_the_stable_estimate_names_the_element():
    s = presets.reference_1d()
    dt = railcrash.model_info(s)["dt_critical"] * 2
    with pytest.raises(railcrash.UnstableTimeStep) as e:
        railcrash.run(s.replace(dt=dt))
    assert e.value.suggested < dt
    assert e.value.element in str(e.value) and "dt" in str(e.value)
    # The suggested step runs.
    railcrash.run(s.replace(dt=e.value.suggested))


def test_channels_are_zero_copy_views_of_one_buffer():
    r = railcrash.run(presets.single_absorber())
    f = r.channels["force:front.absorber"]
    assert f.base is not None and np.shares_memory(f, r.data)
    assert not f.flags.writeable


def test_diverging_run_raises_simulation_diverged():
    # A spring far stiffer than the step allows (dt forced by hand below the check's reach
    # is impossible), so provoke the energy check: an energy limit tighter than round-off.
    s = presets.spring_wall().replace(energy_limit=1e-300)
    with pytest.raises(railcrash.SimulationDiverged) as e:
        railcrash.run(s)
    assert e.value.time > 0 and e.value.step > 0 and e.value.dt > 0
    assert "energy" in e.value.quantity


def _tension_bound(r: railcrash.Result, t0: float, stiffness: float) -> float:
    """The furthest a spring of this stiffness can stretch after t0: all the energy still
    in the train at t0 (kinetic and stored) put into it, √(2E/k), m."""
    k = int(np.searchsorted(r.time, t0))
    e = r.channels["energy:kinetic"][k] + r.channels["energy:stored"][k]
    return math.sqrt(2 * e / stiffness)


def test_coupled_cars_stay_together_on_rebound():
    # The reference crash run on to 3 s: the train rebounds off the wall, and its car ends
    # carry the draw load, so no two coupled cars part by more than their draft gear can
    # stretch with every joule left in the train (they used to drift apart by metres).
    s = presets.reference_1d().replace(end_time=3.0, record_stored_energy=True)
    r = railcrash.run(s)
    itf = s.train.interfaces[0]
    draft_gear = itf.coupler.law.tension_stiffness
    end = s.train.cars[0].rear_structure.unloading.stiffness
    k = 1 / (1 / draft_gear + 2 / end)  # coupler and the two car ends in series
    bound = _tension_bound(r, 0.6, k)
    for a, b in zip(s.train.cars, s.train.cars[1:]):
        name = f"{a.name}-{b.name}"
        closing = r.deflection(f"{name}.ends") + itf.end_gap
        assert -closing.min() < bound, (name, -closing.min(), bound)
        assert r.force(f"{a.name}.rear").min() < 0  # the end carried tension
    assert abs(r.summary()["energy"]["balance_error"]) < 1e-3


def test_a_rebounding_chain_leaves_with_one_velocity():
    # Four cars with crushable ends and damped couplers bounce off a wall at 2 m/s. Once
    # the last device has let go, the train's momentum P stays what it is; once the
    # couplers' oscillation has died out, every car moves at P / M.
    from railcrash import Car, Coupler, Device, Interface, Train
    from railcrash.laws import Crush, SpringDamper

    mass = 40_000.0
    cars = [
        Car(
            name=f"C{i}", mass=mass, front_structure=presets.car_body_end(8e6), rear_structure=presets.car_body_end(8e6)
        )
        for i in range(4)
    ]
    itf = Interface(coupler=Coupler(law=SpringDamper(stiffness=2e7, damping=4e5), mass=0.0))
    s = railcrash.Scenario(
        name="rebound",
        speed=2.0,
        train=Train.uniform(cars, itf, front=[Device(name="buffer", law=Crush(plateau_force=2e6, stroke=0.3))]),
        end_time=6.0,
    )
    r = railcrash.run(s)
    contact = np.nonzero(r.force("front.buffer") > 0)[0]
    k = contact[-1] + 1  # the first sample after the wall has let go for good
    assert r.time[k] < 1.0
    # The cars' momentum there; their mounting bases (200 kg of each 40 t) move with them.
    p = sum(mass * r.velocity(c.name)[k] for c in cars)
    common = p / (4 * mass)
    assert common < 0  # it rebounded
    for c in cars:
        assert r.velocity(c.name)[-1] == pytest.approx(common, rel=0.01, abs=1e-3)


def test_stored_energy_is_recorded_where_asked_and_the_final_answer_is_the_same():
    """Every element's stored energy at every sample costs a fifth of a 1D run: by default
    only the last sample has it. The balance is still checked at every sample (its channel
    is full either way) and the summary is the same to the bit."""
    s = presets.reference_1d()
    lean, full = railcrash.run(s), railcrash.run(s.replace(record_stored_energy=True))
    assert np.all(np.isnan(lean.channels["energy:stored"][:-1])) and np.isfinite(lean.channels["energy:stored"][-1])
    assert np.all(np.isfinite(full.channels["energy:stored"]))
    np.testing.assert_array_equal(lean.channels["energy:balance_error"], full.channels["energy:balance_error"])
    assert lean.summary()["energy"] == full.summary()["energy"]
    assert lean.summary()["couplers"] == full.summary()["couplers"]
