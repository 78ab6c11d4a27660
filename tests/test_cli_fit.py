"""`railcrash fit` (issue 28, item 7), through a real process: the study's method stays the
default and says what it chose, the stage's own slope is an option, and bad input is
answered in one line naming the cause."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from railcrash import laws

TRUTH = laws.StagedCoupler(buckling_force=4.994e6)
X2 = TRUTH.buffer_stroke + (TRUTH.tube_force - TRUTH.buffer_force) / TRUTH.unloading_stiffness + TRUTH.tube_stroke
X3 = X2 + (TRUTH.buckling_force - TRUTH.tube_force) / TRUTH.rigid_stiffness


def _fit(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "railcrash.cli", "fit", *args], capture_output=True, text=True)


def _rounded_peak_csv(path: Path, scale_x: float = 1.0, scale_f: float = 1.0) -> Path:
    """The default four-stage law whose rigid stage bends over into its peak from 90 % of
    the rise, along a quarter sine half as long as the rise (a rounded peak)."""
    knee, long = X2 + 0.9 * (X3 - X2), 0.5 * (X3 - X2)
    x = np.linspace(0.0, 0.95, 1901)
    f = TRUTH.envelope(x)
    f0 = float(TRUTH.envelope(np.array([knee]))[0])
    bend = x >= knee
    s = np.minimum((x[bend] - knee) / long, 1.0)
    f[bend] = f0 + (TRUTH.buckling_force - f0) * np.sin(s * math.pi / 2)
    path.write_text("x,f\n" + "\n".join(f"{float(a) * scale_x!r},{float(b) * scale_f!r}" for a, b in zip(x, f)))
    return path


def _value(out: str, key: str) -> float:
    return float(next(line.split("=")[1] for line in out.splitlines() if line.strip().startswith(f"{key} =")))


def test_the_study_method_is_the_default_and_says_what_it_chose_and_the_stage_slope_is_an_option(tmp_path):
    """On a rounded peak the study's slope (x2 to the first point within 0.2 % of the
    peak) comes out well below the law's 41.6 MN/m; the output names the peak's point, the
    slope's points and each stage's residual. ``--slope stage`` recovers the slope."""
    csv = _rounded_peak_csv(tmp_path / "c.csv")
    study = _fit(str(csv), "--max-stroke", repr(X2))
    assert study.returncode == 0, study.stderr
    assert _value(study.stdout, "rigid_stiffness") < 0.85 * TRUTH.rigid_stiffness
    assert "peak at x3 =" in study.stdout and "fitted on" in study.stdout and "residual" in study.stdout
    assert "--slope stage" in study.stdout
    stage = _fit(str(csv), "--max-stroke", repr(X2), "--slope", "stage")
    assert stage.returncode == 0, stage.stderr
    assert _value(stage.stdout, "rigid_stiffness") == pytest.approx(TRUTH.rigid_stiffness, rel=0.01)
    assert _value(stage.stdout, "tube_force") == pytest.approx(TRUTH.tube_force, rel=1e-3)
    # Every number of the law is rounded for reading.
    lines = stage.stdout.splitlines()
    law = [line.split(" = ")[1] for line in lines if line.startswith("  ") and " = " in line and ":" not in line]
    numbers = [v for v in law if v[0].isdigit()]
    assert len(numbers) >= 8 and all(len(v) <= 11 for v in numbers), law


@pytest.mark.parametrize(
    ("content", "args", "says"),
    [
        ("", (), "no data rows"),
        ("x,f\n", (), "a header and no data rows"),
        ("x,f\n0,0\n0.1,1e6\n", ("--x", "7"), "x = 7 (--x): expected a column index below 2"),
    ],
)
def test_an_empty_table_or_a_column_past_its_end_is_one_line_naming_it(tmp_path, content, args, says):
    csv = tmp_path / "c.csv"
    csv.write_text(content)
    r = _fit(str(csv), "--max-stroke", "0.5", *args)
    assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_data_in_mm_and_kn_without_units_names_the_units_option(tmp_path):
    """The same curve in mm and kN, given as SI: the answer says the magnitudes look like
    mm and kN and names --units; with it the fit is the SI one."""
    csv = _rounded_peak_csv(tmp_path / "mm.csv", scale_x=1e3, scale_f=1e-3)
    r = _fit(str(csv), "--max-stroke", repr(X2 * 1e3))
    assert r.returncode == 2 and "look like mm and kN" in r.stderr and "--units mm-ms-kg-kN" in r.stderr
    ok = _fit(str(csv), "--max-stroke", repr(X2), "--units", "mm-ms-kg-kN", "--slope", "stage")
    assert ok.returncode == 0, ok.stderr
    assert _value(ok.stdout, "rigid_stiffness") == pytest.approx(TRUTH.rigid_stiffness, rel=0.01)
