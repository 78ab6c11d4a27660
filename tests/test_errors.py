"""The error hierarchy: classes, pickling, and that no Rust panic escapes as anything else."""

from __future__ import annotations

import pickle
import re

import pytest

import railcrash
from railcrash import _core, laws


def test_hierarchy():
    assert issubclass(railcrash.ScenarioError, railcrash.RailcrashError)
    assert issubclass(railcrash.ScenarioError, ValueError)
    assert issubclass(railcrash.UnstableTimeStep, railcrash.ScenarioError)
    assert issubclass(railcrash.SimulationDiverged, railcrash.RailcrashError)


def test_a_rust_panic_arrives_as_a_railcrash_error():
    with pytest.raises(railcrash.RailcrashError) as e:
        _core._panic_for_test("boom")
    assert "boom" in str(e.value)
    assert type(e.value) is railcrash.RailcrashError


def test_errors_pickle_with_their_fields():
    d = railcrash.SimulationDiverged("blew up", 0.1, 12, 1e-5, "M3", "velocity", float("inf"))
    d2 = pickle.loads(pickle.dumps(d))
    assert (d2.time, d2.step, d2.dt, d2.element, d2.quantity) == (0.1, 12, 1e-5, "M3", "velocity")
    s = railcrash.ScenarioError("bad", [{"field": "speed", "value": -1, "expected": ">= 0"}])
    assert pickle.loads(pickle.dumps(s)).errors == s.errors
    u = railcrash.UnstableTimeStep("too big", 1e-3, 1e-4, "coupler M1-M2")
    u2 = pickle.loads(pickle.dumps(u))
    assert (u2.dt, u2.suggested, u2.element) == (1e-3, 1e-4, "coupler M1-M2")


@pytest.mark.parametrize(
    "make,fragments",
    [
        (lambda: laws.PiecewiseLinear(points=[(0, 0), (0.1, 1e5), (0.1, 2e5)]), ["points[2]", "increasing"]),
        (lambda: laws.StagedCoupler(tube_stroke=-0.1), ["tube_stroke", "-0.1"]),
        (lambda: laws.StagedCoupler(buckling_force=float("nan")), ["buckling_force"]),
        (lambda: laws.PiecewiseLinear(points=[(0, 0), (0.1, float("nan"))]), ["points"]),
        (lambda: laws.StagedCoupler(buckling_force=1.0e6), ["buckling_force", "1000000", "tube_force"]),
        (lambda: laws.StagedCoupler(unloading_stiffness=1e6), ["unloading_stiffness", "steepest"]),
        # (A stiffness below a loading slope is no longer refused: it unloads from the peak.)
        (lambda: laws.PiecewiseLinear(points=[(0, 0), (0.01, 1e6)], damping=-1.0), ["damping", "-1"]),
        (lambda: laws.StagedCoupler(tube_forse=1.0), ["tube_forse"]),
    ],
)
def test_bad_law_parameters_name_the_field_value_and_expectation(make, fragments):
    with pytest.raises(railcrash.ScenarioError) as e:
        make()
    for f in fragments:
        assert f in str(e.value), str(e.value)
    assert e.value.errors and "field" in e.value.errors[0]


def test_nested_errors_keep_their_path_and_are_not_wrapped_twice():
    s = railcrash.presets.get("reference-1d")
    data = s.model_dump()
    data["train"]["cars"][3]["mass"] = -5
    with pytest.raises(railcrash.ScenarioError) as e:
        railcrash.Scenario.parse(data)
    assert str(e.value) == "train.cars[3].mass = -5: Input should be greater than 0"
    with pytest.raises(railcrash.ScenarioError) as e:
        s.replace(speed=-1.0)
    assert str(e.value) == "speed = -1.0: Input should be greater than or equal to 0"
    with pytest.raises(railcrash.ScenarioError) as e:
        s.train.cars[0].replace(front_structure={"kind": "crush", "plateau_force": -1, "stroke": 1})
    assert str(e.value) == "front_structure.plateau_force = -1: Input should be greater than 0"


def test_per_point_arrays_of_the_wrong_length_name_the_argument():
    from railcrash import laws

    with pytest.raises(railcrash.ScenarioError, match=r"axial_force = 3 values: expected one per angle point \(2\)"):
        laws.Hinge.linear(1e6, 0.1, 1e8).response([0.0, 0.1], [1.0, 2.0, 3.0])
    with pytest.raises(railcrash.ScenarioError, match="rates"):
        laws.Crush(plateau_force=1e6, stroke=0.3).response([0.0, 0.1], rates=[1.0])


def test_saving_never_leaves_the_chosen_folder(tmp_path):
    # A scenario is data: even a name made of path parts only ever lands in the folder given.
    s = railcrash.presets.get("single-absorber").replace(name="../../outside/evil")
    out = tmp_path / "results"
    railcrash.run(s).save(out)
    assert sorted(p.name for p in out.iterdir()) == ["channels.npz", "scenario.toml", "summary.json"]
    assert not (tmp_path / "outside").exists() and not (tmp_path.parent / "outside").exists()


def test_cli_failures_are_one_line_with_a_documented_exit_code(tmp_path, capsys):
    """No traceback where a message belongs: a file that cannot be written, a folder where
    a file goes, a binary file to fit; --debug shows the traceback; --version answers."""
    from railcrash.cli import main

    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert main(["run", "single-absorber", "--summary-json", str(blocker / "s.json")]) == 4
    err = capsys.readouterr().err
    assert err.startswith("railcrash: cannot use") and "Traceback" not in err and err.count("\n") == 1
    assert main(["export", "dyna", "single-absorber", "--out", str(tmp_path)]) == 4
    binary = tmp_path / "b.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    assert main(["fit", str(binary), "--max-stroke", "0.475"]) == 2
    assert "railcrash: invalid input" in capsys.readouterr().err
    with pytest.raises(OSError):
        main(["--debug", "run", "single-absorber", "--summary-json", str(blocker / "s.json")])
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.startswith("railcrash ")


def test_run_check_exits_with_the_acceptance_code_when_it_fails(tmp_path, capsys):
    """The same scenario with a deceleration limit no train meets fails its acceptance:
    --check says so by its exit code, a plain run still exits 0."""
    from railcrash.cli import EXIT_ACCEPTANCE, main

    s = railcrash.presets.get("en15227-2")
    strict = s.replace(acceptance=s.acceptance.replace(max_mean_deceleration=0.01))
    strict.to_toml(tmp_path / "strict.toml")
    assert main(["run", str(tmp_path / "strict.toml"), "--check"]) == EXIT_ACCEPTANCE
    assert "acceptance failed" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "strict.toml")]) == 0
    if railcrash.run(s).summary()["en15227"]["passed"]:
        assert main(["run", "en15227-2", "--check"]) == 0


def test_a_recording_too_large_is_refused_before_it_is_allocated():
    """output_interval = 1e-9 s over 0.6 s would need hundreds of GB: a ScenarioError naming
    the field and the size, not a native abort; an interval below the stable step says it
    sets the step."""
    s = railcrash.presets.get("reference-1d")
    with pytest.raises(
        railcrash.ScenarioError, match=r"output_interval = 0.000000001: expected .*max_recording_bytes.*bytes"
    ):
        railcrash.run(s.replace(output_interval=1e-9, max_element_steps=1e20))
    info = railcrash.model_info(s.replace(output_interval=1e-6))
    assert "output_interval" in info["dt_limited_by"], info["dt_limited_by"]


def test_file_and_sweep_inputs_are_named_not_tracebacks(tmp_path):
    from railcrash import dyna
    from railcrash.sweep import design, sweep

    # A file that cannot be read is a FileAccessError (an OSError too) naming the path.
    with pytest.raises(railcrash.FileAccessError, match=r"missing\.csv: No such file") as e:
        dyna.curve_from_csv(tmp_path / "missing.csv")
    assert isinstance(e.value, OSError) and e.value.filename == str(tmp_path / "missing.csv")
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(railcrash.ScenarioError, match="no data rows"):
        dyna.curve_from_csv(tmp_path / "empty.csv")
    (tmp_path / "cut.k").write_text("*KEYWORD\n*DEFINE_CURVE\n1\n0.0, 0.0\n0.1, 1.0\n")
    with pytest.raises(railcrash.ScenarioError, match=r"no \*END card.*truncated"):
        dyna.read_curves(tmp_path / "cut.k")
    with pytest.raises(railcrash.ScenarioError, match=r"vary\['speed'\] = \['fast'\]: expected numbers"):
        design({"speed": ["fast"]})
    with pytest.raises(railcrash.ScenarioError, match="threads = -1"):
        sweep(railcrash.presets.get("single-absorber"), {"speed": [1.0]}, threads=-1)


def test_a_verdict_on_a_collision_still_going_on_says_so(tmp_path, capsys):
    """The single absorber run only 0.05 s: still crushing, so its acceptance is flagged as
    incomplete, and --check refuses it; run until the collision is over it is complete."""
    from railcrash.cli import EXIT_ACCEPTANCE, main

    s = railcrash.presets.get("single-absorber")
    assert railcrash.run(railcrash.presets.until_over(s)).summary()["en15227"]["complete"]
    short = s.replace(end_time=0.05, output_interval=1e-3)
    assert not railcrash.run(short).summary()["en15227"]["complete"]
    short.to_toml(tmp_path / "short.toml")
    assert main(["run", str(tmp_path / "short.toml"), "--check"]) == EXIT_ACCEPTANCE
    assert "the collision is not over at end_time" in capsys.readouterr().out


def test_a_crush_through_the_length_an_element_has_ends_the_run_as_an_outcome():
    """At 110 m/s the leading car's front would crush tens of metres of a 25 m car: the run
    ends as the outcome ``crushed_through`` (a result, not a divergence) naming the
    element, at the time it passes its law's length plus the allowance, with its channels
    and summary up to then."""
    s = railcrash.presets.get("reference-1d").replace(speed=110.0)
    with pytest.warns(railcrash.RailcrashWarning) as warned:
        r = railcrash.run(s)
    assert any("crushed through" in str(w.message) for w in warned)
    assert r.status == "crushed_through" and r.stop is not None
    assert r.stop["element"] and 0 < r.stop["time"] < s.end_time
    assert r.time[-1] == pytest.approx(r.stop["time"]) and r.summary()["status"] == "crushed_through"
    # Rounded, with units: "crush 6.00 m, past the element's length (... 5.00 m ...)".
    assert re.search(r"crush \d+\.\d\d m, past", r.stop["message"]), r.stop["message"]
    # The allowance is an input: a larger one lets it crush further before stopping.
    with pytest.warns(railcrash.RailcrashWarning):
        later = railcrash.run(s.replace(crush_allowance=5.0))
    assert later.stop is not None and later.stop["time"] > r.stop["time"]


def test_a_strength_the_law_cannot_take_is_named_as_the_strength():
    """rear_sides.right = 50 steepens the weak half's hardening past its unloading
    stiffness: the error names rear_sides.right and its value, not the law's field."""
    s = railcrash.presets.get("reference-3d")
    c = s.train.cars[1]
    bad = c.replace(rear_sides=c.rear_sides.replace(right=50.0))
    with pytest.raises(railcrash.ScenarioError, match=r"train\.cars\[1\]\.rear_sides\.right = 50"):
        railcrash.run(s.replace(train=s.train.replace(cars=[s.train.cars[0], bad, *s.train.cars[2:]])))


def test_a_run_too_large_to_finish_is_refused_before_it_starts_and_a_long_one_announced(monkeypatch, capsys):
    """dt = 1e-9 s on the reference train: hours of work; refused with its size and an
    estimate of its time, naming dt (the step the user chose is what makes it long). A run
    past a few seconds is announced (here the threshold is lowered so that a short run
    stands for a long one)."""
    import railcrash.cli
    from railcrash.cli import main

    s = railcrash.presets.get("reference-1d")
    with pytest.raises(
        railcrash.ScenarioError, match=r"dt = 0\.000000001: expected a run within max_element_steps.*about \d+ s"
    ):
        railcrash.model_info(s.replace(dt=1e-9))
    info = railcrash.model_info(s)
    assert info["element_steps"] == info["n_steps"] * (len(info["nodes"]) + len(info["elements"]))
    assert 0 < info["estimated_seconds"] < 5
    assert railcrash.model_info(s.replace(end_time=6.0))["estimated_seconds"] > 9 * info["estimated_seconds"]
    monkeypatch.setattr(railcrash.cli, "LONG_RUN", 0.0)
    assert main(["run", "reference-1d"]) == 0
    assert "this run will take about" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, code",
    [
        (["run", "single-absorber", "--summary-json", "{blocked}/s.json"], 4),
        (["fit", "{binary}", "--max-stroke", "0.475"], 2),
        (["fit", "{missing}", "--max-stroke", "0.475"], 4),
        (["sweep", "single-absorber", "--vary", "speed=3:9:0"], 2),
        (["run", "single-absorber", "--out", "{blocked}"], 4),
        (["run", "{missing}.toml"], 4),
        (["export", "dyna", "single-absorber", "--out", "{folder}"], 4),
        (["sweep", "single-absorber", "--vary", "speed=3:9:2", "--threads", "-1"], 2),
        (["sweep", "single-absorber", "--vary", "speed=3:9:2", "--store", "{blocked}"], 4),
        (["sweep", "single-absorber", "--vary", "speed=fast"], 2),
        (["fit", "{empty}", "--max-stroke", "0.475"], 2),
        (["fit", "{truncated}", "--curve", "1", "--max-stroke", "0.475"], 2),
        (["study", "reference", "--ensemble", "0", "--out", "{blocked}/report"], 4),
    ],
)
def test_cli_failures_through_a_real_process_are_one_stderr_line(tmp_path, argv, code):
    """As a user meets them: the command's exit code, one line on stderr, no traceback."""
    import subprocess
    import sys

    blocked = tmp_path / "a_file"
    blocked.write_text("x")
    binary = tmp_path / "b.csv"
    binary.write_bytes(bytes(range(256)))
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "cut.k").write_text("*KEYWORD\n*DEFINE_CURVE\n1\n0.0, 0.0\n0.1, 1.0\n")
    subs = {
        "blocked": str(blocked),
        "binary": str(binary),
        "missing": str(tmp_path / "missing.csv"),
        "folder": str(tmp_path),
        "empty": str(tmp_path / "empty.csv"),
        "truncated": str(tmp_path / "cut.k"),
    }
    args = [a.format(**subs) for a in argv]
    p = subprocess.run([sys.executable, "-m", "railcrash.cli", *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == code, p.stderr
    assert p.stderr.count("\n") == 1 and p.stderr.startswith("railcrash: ") and "Traceback" not in p.stderr
    assert ".tmp" not in p.stderr  # the path the user gave, not a temporary file's


def short_curve_crash(speed: float) -> railcrash.Scenario:
    """One 40 t car into a wall on a 1 MN plateau curve that ends at 0.2 m: ½mv² = 1 MN ×
    crush puts it at 0.1 m at 2.24 m/s (inside the curve) and 0.4 m at 4.47 m/s (twice it)."""
    from railcrash import Car, Device, Train
    from railcrash.laws import PiecewiseLinear

    end = railcrash.presets.car_body_end(8e6)
    car = Car(name="C", mass=40_000.0, front_structure=end, rear_structure=end)
    curve = PiecewiseLinear(points=[(0.0, 0.0), (0.01, 1e6), (0.2, 1e6)])
    return railcrash.Scenario(
        name="short curve", speed=speed, end_time=0.5, train=Train(cars=[car], front=[Device(name="block", law=curve)])
    )


def test_a_warning_on_the_cli_is_one_line_and_the_run_still_succeeds(tmp_path):
    """A scenario whose curve is too short for its crash: exit 0, and the warning is one
    "railcrash: warning:" line naming the device, without Python's source line."""
    import subprocess
    import sys

    short_curve_crash(4.47).to_toml(tmp_path / "short.toml")
    p = subprocess.run(
        [sys.executable, "-m", "railcrash.cli", "run", str(tmp_path / "short.toml")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("railcrash: warning: front.block"), p.stderr


def test_a_crush_far_past_a_curve_s_last_point_warns_and_one_within_it_does_not():
    """A measured curve ends where the test ended: past its last point the law's force is
    its last segment extrapolated. Crushed to 0.4 m on a 0.2 m curve it warns naming the
    device; at 0.1 m, well inside, no warning."""
    railcrash.run(short_curve_crash(2.24))  # pytest turns any warning into an error
    with pytest.warns(railcrash.RailcrashWarning, match=r"front\.block .*last point of its force curve"):
        r = railcrash.run(short_curve_crash(4.47))
    assert r.warnings and "front.block" in r.warnings[0]


def test_a_field_of_another_law_is_not_suggested_as_itself():
    """Crush(force=1e6) used to answer "unknown field (did you mean 'force'?)": the hint came
    from every model's fields, this one's included. Now it names the law's own fields and
    whose field the name is; a misspelling still gets the close name."""
    with pytest.raises(railcrash.ScenarioError) as e:
        laws.Crush(force=1e6, plateau_force=1e6, stroke=0.3)
    assert "did you mean 'force'" not in str(e.value)
    assert "Crush has" in str(e.value) and "plateau_force" in str(e.value)
    with pytest.raises(railcrash.ScenarioError, match="did you mean 'plateau_force'"):
        laws.Crush(plateau_forc=1e6, stroke=0.3)
    with pytest.raises(railcrash.ScenarioError, match=r"stroke = \(missing\): Field required"):
        laws.Crush(plateau_force=1e6)


def test_a_law_s_own_check_crosses_the_seam_as_data_not_text():
    """The core's structured error (field, value, expected) reaches Python as such, through
    serde (which carries text only) and through pydantic, with the law's place prefixed:
    no message is parsed back. A value holding ': expected' cannot confuse it."""
    with pytest.raises(railcrash.ScenarioError) as e:
        _core.AxialLaw(laws.StagedCoupler().model_dump() | {"buckling_force": 1e6})
    assert e.value.errors == [
        {"field": "buckling_force", "value": "1000000", "expected": "at least tube_force = 1500000 N"}
    ]
    s = railcrash.presets.get("reference-1d")
    itf = s.train.interfaces[0]
    with pytest.raises(railcrash.ScenarioError) as e:
        itf.replace(coupler=itf.coupler.replace(law={"kind": "staged_coupler", "buckling_force": 1e6}))
    (problem,) = e.value.errors
    assert problem["field"] == "law.buckling_force" and problem["value"] == "1000000"
    assert problem["expected"] == "at least tube_force = 1500000 N"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"vehicle.car_end.outer_coupler_length": 30.0}, "vehicle.car_end.outer_coupler_length"),
        ({"train.interfaces[2].coupler.length": 30.0}, "train.interfaces[2].coupler.length"),
    ],
)
def test_a_coupler_longer_than_a_car_names_the_length_that_is(change, field):
    """The mounting bases sit half a coupler inside the car ends: a length past the car's
    is refused by the one field that sets it, an interface's or the train ends'."""
    c = railcrash.compile(railcrash.presets.get("reference-3d"))
    with pytest.raises(railcrash.ScenarioError) as e:
        c.run(change)
    assert e.value.errors[0]["field"] == field


@pytest.mark.parametrize(("preset", "end_time"), [("reference-1d", 20000.0), ("reference-3d", 600.0)])
def test_ctrl_c_stops_a_long_run_promptly(preset, end_time):
    """A long run goes to a worker thread that the caller watches for Ctrl-C (a short one
    runs on the caller's thread): SIGINT must end it as a KeyboardInterrupt within
    seconds, not when the run would have ended (about half a minute later on a 2-core
    machine in December 2026)."""
    import signal
    import subprocess
    import sys
    import textwrap
    import time

    # The child installs Python's Ctrl-C handler itself: started from a background job
    # (`cmd &` in a script), it would inherit SIGINT ignored, and Python then installs none.
    script = textwrap.dedent(f"""
        import signal, sys, time, railcrash
        signal.signal(signal.SIGINT, signal.default_int_handler)
        s = railcrash.presets.get({preset!r})
        s = s.replace(end_time={end_time}, output_interval=0.5)
        print("started", flush=True)
        t0 = time.perf_counter()
        try:
            railcrash.run(s)
        except KeyboardInterrupt:
            print(f"interrupted after {{time.perf_counter() - t0:.3f}}", flush=True)
            sys.exit(0)
        print("finished", flush=True)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "started"
        time.sleep(1.0)
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert out.startswith("interrupted"), out
    assert time.perf_counter() - sent < 5.0
