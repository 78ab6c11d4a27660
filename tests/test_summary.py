"""One answer whichever way a run is made: for every preset, each metric of a sweep row
equals the single-run summary's value exactly (both are read from the one summary the core
computes; they used to be computed in two languages, and disagreed), and the summary's key
names stay what scripts read."""

from __future__ import annotations

import math
import pickle
from typing import Any

import numpy as np
import pytest

import railcrash
from railcrash import _core
from railcrash.result import COUPLER_STAGES

STAGE_NUMBER = {name: float(k) for k, name in COUPLER_STAGES.items()}


def _row(rows: list[dict[str, Any]], name: str) -> dict[str, Any]:
    return next(r for r in rows if r["name"] == name)


def by_path(tree: Any, path: str) -> Any:
    """The summary field a metric's name is the path of: keys by dots, ``[i]`` an index, a
    list's item by its name (the longest run of words that names one: names hold dots)."""
    words = path.split(".")
    at = 0
    while at < len(words):
        if isinstance(tree, list):
            end = next(e for e in range(len(words), at, -1) if any(r["name"] == ".".join(words[at:e]) for r in tree))
            tree = _row(tree, ".".join(words[at:end]))
            at = end
            continue
        key, *indices = words[at].replace("]", "").split("[")
        tree = tree[key]
        for i in indices:
            tree = tree[int(i)]
        at += 1
    return tree


def summary_value(sm: dict[str, Any], metric: str) -> float:
    """The summary's value of a sweep metric, by the documented correspondence."""
    section, _, rest = metric.partition(".")
    if not rest:  # train-level aggregates of the 3D sweep
        return {
            "derailed_wheelsets": lambda: float(len(sm["derailed_wheelsets"])),
            "max_wheel_lift": lambda: max(max(w["max_lift"]) for w in sm["wheelsets"]),
            "max_lateral_buckling": lambda: max(c["lateral_buckling"] for c in sm["cars"]),
        }[section]()
    if section == "en15227" or rest.startswith("by_unit."):
        return float(by_path(sm, metric))
    if section in ("front", "energy", "sawtooth"):
        return float(sm[section][rest])
    ident, _, key = rest.rpartition(".")
    row = _row(sm[section], ident)
    if section == "couplers" and key == "stage_reached":
        return math.nan if row[key] is None else STAGE_NUMBER[row[key]]
    if section == "couplers" and key in ("onset_force", "onset_time"):
        onset = row["buckling_onset"]
        return math.nan if onset is None else float(onset[key.removeprefix("onset_")])
    if section == "wheelsets" and key == "max_lift":
        return float(max(row[key]))
    return float(row[key])


@pytest.mark.parametrize("name", railcrash.presets.names())
def test_a_sweep_row_is_the_single_run_summary_exactly(name):
    s = railcrash.presets.get(name)
    try:
        sm = railcrash.run(s).summary()
    except railcrash.RailcrashError:
        pytest.skip("the preset stops; the sweep records it as failed")
    out = _core.run_batch(s.to_spec(), [], np.zeros((1, 0)), 1)
    assert list(out["status"]) == ["ok"]
    values = np.asarray(out["metrics"])[0]
    wrong = {}
    for metric, v in zip(out["names"], values):
        want = summary_value(sm, metric)
        if not (v == want or (math.isnan(v) and math.isnan(want))):
            wrong[metric] = (float(v), want)
    assert not wrong, wrong


# The keys a user's script or a calibration reads: renaming one breaks them.
COMMON_TOP = {
    "scenario", "model", "end_time", "dt", "dt_critical", "dt_limited_by", "steps",
    "couplers", "front", "cars", "energy", "en15227", "events", "events_dropped",
}  # fmt: skip
COUPLER_KEYS = {"name", "max_force", "time_of_max_force", "max_stroke", "max_tension", "stage_reached"}
LONGITUDINAL_KEYS = {
    "top": COMMON_TOP | {"structures", "end_contacts", "obstacle_devices"},
    "couplers": COUPLER_KEYS | {"energy_dissipated"},
    "cars": {"name", "max_deceleration", "mean_deceleration", "final_velocity"},
    "front": {"max_force", "crush", "devices"},
}
MULTIBODY_KEYS = {
    "top": COMMON_TOP | {"wheelsets", "derailed_wheelsets", "connections", "buckled_connections", "sawtooth"},
    "couplers": COUPLER_KEYS | {"buckling_onset", "pitch_max", "yaw_max", "drawbar_kink_deg"},
    "wheelsets": {
        "name",
        "max_lift",
        "max_lateral",
        "max_y_over_q",
        "max_nadal_time",
        "max_climb_distance",
        "nadal_exceeded",
        "derailed",
        "derail_time",
    },  # fmt: skip
}


@pytest.mark.parametrize("preset, schema", [("reference-1d", LONGITUDINAL_KEYS), ("reference-3d", MULTIBODY_KEYS)])
def test_the_summary_keeps_its_key_names(preset, schema):
    sm = railcrash.run(railcrash.presets.get(preset)).summary()
    assert schema["top"] <= set(sm), schema["top"] - set(sm)
    for section, keys in schema.items():
        if section != "top":
            rows = sm[section] if isinstance(sm[section], list) else [sm[section]]
            assert keys <= set(rows[0]), (section, keys - set(rows[0]))


@pytest.mark.parametrize("preset", ["reference-1d", "reference-3d", "en15227-1-3d"])
def test_every_channel_has_one_name(preset):
    """Channels are declared once, as blocks that name them and place their values; a
    sweep reads them by block while the summary reads them by name, and the sweep-row test
    above finds the two equal. Here: no name is declared twice."""
    r = railcrash.run(railcrash.presets.get(preset))
    assert len(set(r.channel_names)) == len(r.channel_names)
    assert r.data.shape[0] == len(r.channel_names)


@pytest.mark.parametrize("preset", ["reference-1d", "reference-3d"])
def test_a_compiled_scenario_and_its_variants_answer_as_a_run_of_each(preset):
    """compile() reads and builds once; run() is railcrash.run's answer, and a variant
    (changed by sweep paths, built in Rust) is railcrash.run's answer for the scenario
    with those fields set, to the bit."""
    from railcrash.sweep import with_values

    s = railcrash.presets.get(preset)
    compiled = railcrash.compile(s)
    assert compiled.run().summary() == railcrash.run(s).summary()
    changes = {"speed": 0.9 * s.speed, "couplers.buckling_force": 4.5e6}
    variant = compiled.run(changes)
    assert variant.summary() == railcrash.run(with_values(s, changes)).summary()
    assert variant.scenario.speed == pytest.approx(0.9 * s.speed)
    with pytest.raises(railcrash.ScenarioError, match="changes"):
        compiled.run({"speeed": 1.0})


@pytest.mark.parametrize("name", ["reference-1d", "reference-3d"])
def test_a_summary_is_a_fresh_dict_and_survives_pickling(name):
    """A caller may edit the dict it gets; the result's summary stays as the run left it,
    and a pickled result (a Dask worker's) gives the same summary."""
    s = railcrash.presets.get(name).model_copy(update={"end_time": 0.02})
    r = railcrash.run(s)
    first = r.summary()
    first["couplers"].clear()
    assert r.summary()["couplers"], "the edit reached the result"
    again = pickle.loads(pickle.dumps(r))
    assert again.summary() == r.summary()


@pytest.mark.parametrize("name", ["reference-1d", "reference-3d"])
def test_every_channel_has_its_unit(name):
    """Channel units are declared beside the channels in the core: every channel has one,
    and the quantities read as what they are."""
    r = railcrash.run(railcrash.presets.get(name).model_copy(update={"end_time": 0.01}))
    assert list(r.units) == r.channel_names
    want = {"force": "N", "deflection": "m", "velocity": "m/s", "time": "s", "yaw": "rad", "lift": "m"}
    for channel, unit in r.units.items():
        quantity = channel.split(":")[0]
        if quantity in want:
            assert unit == want[quantity], channel
    assert r.units["energy:kinetic"] == "J" and r.units["energy:balance_error"].startswith("- (fraction")
