"""LS-DYNA and CSV interoperability: decks in the fixed-width keyword format, read back
field by field; units; curves from CSV through a fitted law to a deck and back."""

from __future__ import annotations

import numpy as np
import pytest

import railcrash
from railcrash import dyna, laws
from railcrash.cli import main

LAWS = {
    "staged": laws.StagedCoupler(buckling_force=4.994e6),
    "three-stage": laws.StagedCoupler(),
    "crush": laws.Crush(plateau_force=1.05e6, stroke=0.385, peak_force=1.3e6, peak_width=0.02),
    "piecewise-stiffness": railcrash.presets.car_body_end(8.246e6),
    "piecewise-quadratic": laws.PiecewiseLinear(
        points=[(0, 0), (0.1, 1e6), (0.3, 2e6)], unloading=laws.QuadraticUnloading(offset=0.3)
    ),
    "piecewise-curve": laws.PiecewiseLinear(
        points=[(0, 0), (0.1, 1e6), (0.3, 2e6)],
        unloading=laws.CurveUnloading(points=[(0.0, 0.0), (0.3, 1e6)], stiffness=1e8),
    ),
    "spring": laws.SpringDamper(stiffness=2e7),
    "bump": laws.BumpStop(gap=0.03, ramp=0.01, stiffness=1e7),
}


def cards(deck: str, keyword: str) -> list[list[str]]:
    return [c for k, c in dyna.parse_keyword_file(deck) if k == keyword]


@pytest.mark.parametrize("name", list(LAWS))
def test_deck_is_fixed_width_and_reads_back_field_by_field(name):
    law = LAWS[name]
    deck = dyna.law_to_dyna(law, name=name)
    lines = deck.splitlines()
    assert lines[0] == "*KEYWORD" and lines[-1] == "*END"
    mats = cards(deck, "*MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM")
    assert len(mats) == 1
    mat = mats[0]
    assert all(len(c) % 10 == 0 for c in mat), "10-character fields"
    head = dyna._fields(mat[0], 10, 8)
    mid, kt, unldopt, offset = int(head[0]), float(head[2]), int(head[4]), float(head[5])
    want = {"ElasticUnloading": 0, "CurveUnloading": 1, "StiffnessUnloading": 2, "QuadraticUnloading": 3}
    if isinstance(law, laws.PiecewiseLinear):
        assert unldopt == want[type(law.unloading).__name__]
        if isinstance(law.unloading, laws.QuadraticUnloading):
            assert offset == pytest.approx(law.unloading.offset, rel=1e-3)
        if isinstance(law.unloading, laws.StiffnessUnloading):
            assert kt == pytest.approx(law.unloading.stiffness, rel=1e-3)
    elif isinstance(law, laws.StagedCoupler):
        assert unldopt == 2 and kt == pytest.approx(law.unloading_stiffness, rel=1e-3)
    assert mid == 1
    lcidtr, lcidtur = int(dyna._fields(mat[1], 10, 6)[0]), int(dyna._fields(mat[2], 10, 6)[0])
    curves = dyna.read_curves(deck)
    for c in cards(deck, "*DEFINE_CURVE"):
        assert all(len(p) == 40 for p in c[1:]), "20-character fields on point cards"
    assert lcidtr in curves and (lcidtur == 0 or lcidtur in curves)
    # The loading curve is the law's own envelope at its breakpoints.
    xs = np.array([p[0] for p in curves[lcidtr]])
    np.testing.assert_allclose([p[1] for p in curves[lcidtr]], law.envelope(xs), rtol=1e-11, atol=1e-6)


def test_units_scale_lengths_forces_and_stiffness():
    law = LAWS["staged"]
    si, mm = dyna.law_to_dyna(law), dyna.law_to_dyna(law, units="mm-ms-kg-kN")
    c_si, c_mm = dyna.read_curves(si)[1], dyna.read_curves(mm)[1]
    for (x, f), (xm, fm) in zip(c_si, c_mm, strict=True):
        assert xm == pytest.approx(1e3 * x) and fm == pytest.approx(1e-3 * f)
    kt_mm = float(dyna._fields(cards(mm, "*MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM")[0][0], 10, 8)[2])
    assert kt_mm == pytest.approx(law.unloading_stiffness * 1e-6, rel=1e-3), "N/m to kN/mm"
    back = dyna.curve_from_dyna(mm, 1, units="mm-ms-kg-kN")
    np.testing.assert_allclose(np.array(back.points), np.array(c_si), rtol=1e-11)


def test_piecewise_round_trip_is_exact():
    law = LAWS["piecewise-stiffness"]
    back = dyna.curve_from_dyna(dyna.law_to_dyna(law), 1)
    np.testing.assert_allclose(np.array(back.points), np.array(law.points), rtol=1e-12)


def test_free_format_title_and_scale_factors():
    deck = """*KEYWORD
$ a hand-written deck
*DEFINE_CURVE_TITLE
absorber
7, 0, 2.0, 1000.0, 0.0, 0.0
0.0, 0.0
0.1, 1.0
0.5, 1.2
*END
"""
    curve = dyna.read_curves(deck)[7]
    assert curve == [(0.0, 0.0), (0.2, 1000.0), (1.0, 1200.0)]
    with pytest.raises(railcrash.ScenarioError, match="lcid = 3"):
        dyna.curve_from_dyna(deck, 3)


def test_csv_to_fitted_law_to_deck_and_back(tmp_path):
    truth = laws.StagedCoupler(buckling_force=4.994e6)
    x = np.linspace(0.0, 0.75, 301)
    f = truth.envelope(x)
    path = tmp_path / "coupler.csv"
    path.write_text("stroke_mm;force_kN\n" + "\n".join(f"{a * 1e3:.9f};{b * 1e-3:.9f}" for a, b in zip(x, f)))
    xs, fs = dyna.curve_from_csv(path, "stroke_mm", "force_kN", units="mm-ms-kg-kN")
    np.testing.assert_allclose(xs, x, atol=1e-9)
    fitted = laws.fit_staged(xs, fs, 0.475)
    assert fitted.buckling_force == pytest.approx(4.994e6, rel=0.02)
    assert fitted.rigid_stiffness == pytest.approx(41.614e6, rel=0.02)
    deck = dyna.law_to_dyna(fitted)
    back = dyna.curve_from_dyna(deck, 1)
    np.testing.assert_allclose(np.array(back.points), np.array(dyna.envelope_points(fitted)), rtol=1e-11)


def test_cli_export_and_fit(tmp_path, capsys):
    out = tmp_path / "ref.k"
    assert main(["export", "dyna", "reference-1d", "--out", str(out), "--units", "mm-ms-kg-kN"]) == 0
    deck = out.read_text()
    assert deck.startswith("*KEYWORD") and deck.rstrip().endswith("*END")
    assert len(cards(deck, "*MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM")) == len(
        dyna.scenario_laws(railcrash.presets.get("reference-1d"))
    )
    csv = tmp_path / "c.csv"
    x = np.linspace(0, 0.7, 200)
    csv.write_text(
        "x,f\n" + "\n".join(f"{a},{b}" for a, b in zip(x, laws.StagedCoupler(buckling_force=5e6).envelope(x)))
    )
    law_toml = tmp_path / "law.toml"
    assert main(["fit", str(csv), "--max-stroke", "0.475", "--x", "x", "--y", "f", "--out", str(law_toml)]) == 0
    assert "buckling_force" in capsys.readouterr().out
    out2 = tmp_path / "law.k"
    assert main(["export", "dyna", str(law_toml), "--out", str(out2)]) == 0
    assert len(cards(out2.read_text(), "*MAT_GENERAL_NONLINEAR_6DOF_DISCRETE_BEAM")) == 1


def test_fit_takes_the_buffer_stage_it_is_given_and_says_which(tmp_path, capsys):
    """Data from a coupler with a 0.04 m / 600 kN buffer: fitted with the defaults'
    0.07 m / 1000 kN buffer the tube's stroke and k3 come out wrong; given the buffer, the
    fit recovers the law the data came from; the output says which buffer it used."""
    from railcrash.cli import main

    truth = laws.StagedCoupler(buffer_stroke=0.04, buffer_force=6e5, buckling_force=4.994e6)
    x = np.linspace(0.0, 0.75, 3001)
    f = truth.envelope(x)
    path = tmp_path / "curve.csv"
    path.write_text("x,f\n" + "\n".join(f"{a},{b}" for a, b in zip(x, f)))
    out = tmp_path / "law.toml"
    x2 = truth.buffer_stroke + (truth.tube_force - truth.buffer_force) / truth.unloading_stiffness + truth.tube_stroke
    assert (
        main(
            [
                "fit",
                str(path),
                "--max-stroke",
                str(x2),
                "--buffer-stroke",
                "0.04",
                "--buffer-force",
                "6e5",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert "buffer stage 0.04 m / 600000 N: given" in capsys.readouterr().out
    import tomllib

    fitted = tomllib.loads(out.read_text())
    assert fitted["tube_stroke"] == pytest.approx(truth.tube_stroke, rel=1e-3)
    assert fitted["rigid_stiffness"] == pytest.approx(truth.rigid_stiffness, rel=1e-2)
    assert main(["fit", str(path), "--max-stroke", str(x2)]) == 0
    assert "the StagedCoupler defaults, not fitted" in capsys.readouterr().out
