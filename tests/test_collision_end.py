"""When a collision is over (issue 28, item 5): a run can end there, with end_time as
its cap, so that an acceptance is a verdict and not "still in contact at end_time". The
criterion holds for trains that part and for trains pressed together, and a parting that
brakes will close again is not taken for the end."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import railcrash
import user_train
from railcrash.scenario import TrainObstacle
from railcrash.vehicle import CollisionEnd

UNTIL_OVER = CollisionEnd(stop=True)


def test_a_mass_bouncing_off_a_spring_is_over_a_quiet_time_after_the_contact_ends():
    """Closed form: a mass on a linear compression-only spring leaves the wall after half
    a period, π·√(m/k), moving away: the collision ended then (to a sample). It is known
    a quiet time q later, where the run stops when asked; or it goes on to end_time and
    says when the collision ended."""
    s = railcrash.presets.get("spring-wall")
    m, k = 50_000.0, 5e7
    t_contact, q = math.pi * math.sqrt(m / k), 0.02
    end = CollisionEnd(stop=True, quiet_time=q)
    stopped = railcrash.run(s.replace(end_time=1.0, collision_end=end)).summary()
    over = stopped["collision_over_at"]
    assert t_contact <= over <= t_contact + 2 * s.output_interval
    assert stopped["end_time"] == pytest.approx(over + q, abs=s.output_interval)
    assert stopped["status"] == "complete" and stopped["en15227"]["complete"]
    full = railcrash.run(s.replace(end_time=0.3, collision_end=end.model_copy(update={"stop": False}))).summary()
    assert full["collision_over_at"] == over and full["end_time"] == pytest.approx(0.3, abs=s.output_interval)


def _pressed(brake: float | None, **kw) -> railcrash.Scenario:
    """The user's train into an identical standing one whose brakes (m/s²) hold it."""
    return user_train.train_to_train().replace(
        obstacle=TrainObstacle(train=user_train.regional_emu(), brake_deceleration=brake), **kw
    )


def test_trains_pressed_together_are_over_when_they_move_as_one_at_the_braked_rate():
    """Only the struck train brakes, at b: pressed together the two (each of mass M)
    decelerate as one at b·M/(2M), so the contact carries M·b/2 (momentum balance of the
    striking train). The collision is over there while they are still pressed."""
    b = 3.0
    r = railcrash.run(_pressed(b, end_time=8.0, collision_end=UNTIL_OVER))
    s = r.summary()
    assert s["collision_over_at"] is not None and s["en15227"]["complete"]
    mass = sum(c.mass for c in user_train.regional_emu().cars)
    t, contact = r.channels["time"], r.channels["force:front.absorber"]
    window = t >= s["collision_over_at"]  # the quiet time the run ended with
    assert np.mean(contact[window]) == pytest.approx(mass * b / 2, rel=0.05)
    assert np.mean(contact[window] > 0) > 0.9, "pressed (the stiff contact rattles), not parted"
    # At rest relative to each other: the cars' kinetic energy about their common speed
    # is within the criterion's share of the collision's, ½·(M/2)·v² between equal trains.
    cars = user_train.regional_emu().cars * 2
    v = np.array([c["final_velocity"] for c in s["cars"]])
    m = np.array([c.mass for c in cars])
    relative = 0.5 * np.sum(m * (v - np.sum(m * v) / np.sum(m)) ** 2)
    assert relative <= UNTIL_OVER.kinetic_fraction * 0.5 * (mass / 2) * 10.0**2


@pytest.mark.parametrize("brake", [None, 1.0, 3.0])
def test_a_run_that_ends_with_the_collision_has_the_verdict_of_one_run_on(brake):
    """Stopped when the collision is over, a run gives the acceptance a run on to 8 s
    gives: every end's crush to 1 mm, every car's mean deceleration to 2 %, every verdict
    alike. With the struck train braked at 1 m/s², the two part after the first impact and
    meet again (the striker is not braked): that parting is not the end."""
    ended = railcrash.run(_pressed(brake, end_time=8.0, collision_end=UNTIL_OVER)).summary()
    r = railcrash.run(_pressed(brake, end_time=8.0))
    on = r.summary()
    t, contact = r.channels["time"], r.channels["force:front.absorber"]
    if brake == 1.0:
        first_parting = t[np.argmax((t > 0.2) & (contact == 0.0))]
        again = t[(t > first_parting) & (contact > 0.0)]
        assert len(again), "the braked train is struck again"
        assert ended["collision_over_at"] is None or ended["collision_over_at"] > again[0]
    a, b = ended["en15227"], on["en15227"]
    assert a["passed"] == b["passed"]
    for x, y in zip(a["survival_space"], b["survival_space"], strict=True):
        assert x["crush"] == pytest.approx(y["crush"], abs=1e-3) and x["passed"] == y["passed"]
    for x, y in zip(a["decelerations"], b["decelerations"], strict=True):
        assert x["mean_deceleration"] == pytest.approx(y["mean_deceleration"], rel=0.02)


@pytest.mark.parametrize("name", ["reference-1d", "en15227-1", "en15227-2", "en15227-3"])
def test_the_en15227_presets_and_the_default_run_give_a_verdict(name):
    """The 1D EN 15227 presets run until the collision is over; so does the reference
    scenario as the CLI's main job runs it (the preset keeps the study's 0.6 s)."""
    s = railcrash.presets.get(name)
    if name == "reference-1d":
        assert s.end_time == 0.6 and not s.collision_end.stop
        s = railcrash.presets.until_over(s)
    summary = railcrash.run(s).summary()
    assert summary["en15227"]["complete"]
    over = summary["collision_over_at"]
    assert summary["end_time"] == pytest.approx(over + s.collision_end.quiet_time, abs=s.output_interval)
    assert summary["end_time"] < s.end_time


def test_the_cli_says_how_to_run_until_the_collision_is_over():
    main_job = subprocess.run([sys.executable, "-m", "railcrash.cli", "run"], capture_output=True, text=True)
    assert main_job.returncode == 0 and "PASS (the collision was over at" in main_job.stdout
    cli = [sys.executable, "-m", "railcrash.cli", "run", "wagon"]
    short = subprocess.run(cli, capture_output=True, text=True)
    assert short.returncode == 0 and "not a verdict yet" in short.stdout and "--until-over" in short.stdout
    long = subprocess.run([*cli, "--until-over"], capture_output=True, text=True)
    assert long.returncode == 0 and "the collision was over at" in long.stdout
