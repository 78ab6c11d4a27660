"""Results of a run: channels as numpy arrays (views of one buffer moved from Rust, not
copied), events, and a JSON-ready summary in SI units."""

from __future__ import annotations

import copy
import functools
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from . import _core
from ._io import make_dir, write_text_atomic
from .errors import ScenarioError
from .scenario import Scenario
from .summary_types import Summary

__all__ = ["Event", "Result"]

COUPLER_STAGES: dict[int, str] = dict(enumerate(_core.COUPLER_STAGES))
"""Names of the staged coupler's stages (`stage_reached`), by number."""


@dataclass(frozen=True)
class Event:
    """Something that happened at a time: ``kind`` at element ``where``."""

    time: float
    """s"""
    kind: str
    where: str

    def as_dict(self) -> dict[str, Any]:
        return {"time": self.time, "kind": self.kind, "where": self.where}


class Result:
    """The outcome of :func:`railcrash.run`.

    ``channels`` maps a channel name to a 1-D array over ``time`` (s): ``force:<element>``
    (N), ``deflection:<element>`` (m), ``displacement:<node>`` (m), ``velocity:<node>``
    (m/s) and ``energy:<term>`` (J; ``energy:balance_error`` as a fraction of the initial energy,
    counted with ``energy:balance_kinetic``, the kinetic energy of the half-step velocities
    ½m·v₋·v₊ that the central-difference scheme conserves with the elements' work).
    ``units`` maps each channel name to its unit.
    """

    _scenario: Scenario | Callable[[], Scenario]

    @property
    def scenario(self) -> Scenario:
        """The scenario this run simulated."""
        if not isinstance(self._scenario, Scenario):
            self._scenario = self._scenario()
        return self._scenario

    def __init__(self, scenario: Scenario | Callable[[], Scenario], raw: dict[str, Any]) -> None:
        self._init_channels(scenario, raw)
        self.elements: list[dict[str, Any]] = list(raw["elements"])
        """The model's elements as built (name, kind, nodes, law); their peaks are the
        summary's."""

    def _init_channels(self, scenario: Scenario | Callable[[], Scenario], raw: dict[str, Any]) -> None:
        # A compiled run's variant is validated in Python only when something asks for it.
        self._scenario = scenario
        self._raw = raw
        self._summary: _core.Summary | dict[str, Any] = raw["summary"]
        data: np.ndarray = raw["channels"]
        data.flags.writeable = False
        self.data = data
        """All channels, shape (n_channels, n_samples)."""
        self.channel_names: list[str] = list(raw["channel_names"])
        self.channels: dict[str, np.ndarray] = {n: data[i] for i, n in enumerate(self.channel_names)}
        self.units: dict[str, str] = dict(zip(self.channel_names, raw["channel_units"], strict=True))
        """Each channel's unit (SI), as the core declares it beside the channel."""
        self.time: np.ndarray = self.channels["time"]
        self.dt: float = float(raw["dt"])
        """Time step used, s."""
        self.dt_critical: float = float(raw["dt_critical"])
        """Stable time-step estimate before the safety factor, s."""

    @functools.cached_property
    def events(self) -> list[Event]:
        """What happened during the run (stages reached, contacts, warnings), in time order.
        Made when first read: wrapping a run's hundreds of events was more than half of
        building its Result."""
        return [Event(float(t), str(k), str(w)) for t, k, w in self._raw["events"]]

    @property
    def status(self) -> str:
        """How the run ended: ``"complete"`` (at ``end_time``), or an outcome that ended it
        with its result up to then: ``"crushed_through"`` (an element past the length it
        has, or a car's two ends past its body's length), ``"bodies_overlap"`` (two car
        bodies overlapping beyond what their ends can crush). Outcomes are results, not
        errors: ``stop`` says where and when, and the channels end there."""
        stop = self._raw.get("stop")
        return "complete" if stop is None else str(stop["kind"])

    @property
    def stop(self) -> dict[str, Any] | None:
        """What ended the run before ``end_time`` (``kind``, ``time`` s, ``element``,
        ``value`` m: the crush or the overlap, ``message``), or None."""
        stop = self._raw.get("stop")
        return None if stop is None else dict(stop)

    @property
    def warnings(self) -> list[str]:
        """What to check in this answer, one sentence each (see :class:`RailcrashWarning`)."""
        out = [
            f"{where} deflected more than 10 % past the last point of its force curve at "
            f"t = {time:.4g} s; its force there is the last segment extrapolated "
            "(extend the curve to the crush the run reaches)"
            for time, kind, where in self._raw["events"]
            if kind == "past_law_range"
        ]
        stop = self._raw.get("stop")
        if stop is not None:
            out.append(f"the run ended early: {stop['message']}; its result stands up to then")
        return out

    def __repr__(self) -> str:
        return f"<Result {self.scenario.name!r}: {len(self.time)} samples, {len(self.events)} events>"

    def __getstate__(self) -> dict[str, Any]:
        raw = dict(self._raw)
        raw["channels"] = np.array(self.data)
        raw["summary"] = self.summary()
        return {"scenario": self.scenario, "raw": raw}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["scenario"], state["raw"])  # type: ignore[misc]

    # --- lookups -----------------------------------------------------------------------
    def force(self, element: str) -> np.ndarray:
        """Force of an element against time, N (compression positive)."""
        return self.channels[f"force:{element}"]

    def deflection(self, element: str) -> np.ndarray:
        """Deflection of an element against time, m (compression positive)."""
        return self.channels[f"deflection:{element}"]

    def velocity(self, node: str) -> np.ndarray:
        """Velocity of a node (a car) against time, m/s."""
        return self.channels[f"velocity:{node}"]

    def elements_of(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.elements if e["kind"] == kind]

    # --- summary -----------------------------------------------------------------------
    def summary(self) -> Summary:
        """A new JSON-ready dict in SI units, computed by the core at the end of the run (the
        very numbers a sweep's row holds): run info, couplers, front, cars, structures,
        energy, the ``en15227`` acceptance section, events; its keys and their types are
        ``railcrash.summary_types``' (``LongitudinalSummary``, ``MultibodySummary``)."""
        s = self._summary
        return cast(Summary, copy.deepcopy(s)) if isinstance(s, dict) else s.to_dict()

    # --- export ------------------------------------------------------------------------
    def to_dataframe(self) -> Any:
        """The channels as a pandas DataFrame indexed by time (s), their units in
        ``attrs['units']``. Needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe() needs pandas: pip install 'railcrash[frames]'") from e
        cols = {n: a for n, a in self.channels.items() if n != "time"}
        df = pd.DataFrame(cols, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = {n: u for n, u in self.units.items() if n != "time"}
        return df

    def to_xarray(self) -> Any:
        """The channels as an xarray Dataset over time (s), each with its ``units``
        attribute. Needs xarray."""
        try:
            import xarray as xr
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_xarray() needs xarray: pip install 'railcrash[frames]'") from e
        data = {n: ("time", a, {"units": self.units[n]}) for n, a in self.channels.items() if n != "time"}
        return xr.Dataset(data, coords={"time": ("time", self.time, {"units": "s"})})

    def save(self, out_dir: str | Path, formats: Sequence[str] = ("npz",)) -> Path:
        """Write ``summary.json``, the channels and ``scenario.toml`` into ``out_dir``
        (atomically each); returns the folder. ``formats``, any of:

        - ``npz``: ``channels.npz``, one array per channel, keyed by the channel's name
          (``force:M1-M2``), with ``units`` (the channels' units, in the order of
          ``names``) and ``names`` beside them;
        - ``csv``: ``channels.csv``, a column per channel, its header ``name [unit]``;
        - ``mat``: ``channels.mat`` for MATLAB (needs scipy). A MATLAB name is an
          identifier of at most 63 characters, which ``force:M1-M2`` is not, so the file
          holds the matrix ``data`` (samples × channels) with the cell arrays ``names`` and
          ``units`` beside it: column j of ``data`` is channel ``names{j}``.
        """
        unknown = [f for f in formats if f not in SAVE_FORMATS]
        if unknown:
            raise ScenarioError(f"formats = {list(formats)!r}: expected any of {', '.join(SAVE_FORMATS)}")
        out = Path(out_dir)
        make_dir(out)
        write_text_atomic(out / "summary.json", json.dumps(self.summary(), indent=2))
        self.scenario.to_toml(out / "scenario.toml")
        import io

        from ._io import write_bytes_atomic

        names = list(self.channel_names)
        units = [self.units[n] for n in names]
        if "npz" in formats:
            buf = io.BytesIO()
            arrays: dict[str, Any] = {**self.channels, "names": np.array(names), "units": np.array(units)}
            np.savez_compressed(buf, **arrays)
            write_bytes_atomic(out / "channels.npz", buf.getvalue())
        if "csv" in formats:
            text = io.StringIO()
            header = ",".join(f'"{n} [{u}]"' for n, u in zip(names, units, strict=True))
            np.savetxt(text, self.data.T, delimiter=",", header=header, comments="", fmt="%.17g")
            write_text_atomic(out / "channels.csv", text.getvalue())
        if "mat" in formats:
            try:
                import scipy.io
            except ImportError as e:  # pragma: no cover - depends on the environment
                raise ImportError("formats=['mat'] needs scipy: pip install 'railcrash[calibrate]'") from e
            buf = io.BytesIO()
            cells = lambda xs: np.array(xs, dtype=object)  # noqa: E731
            scipy.io.savemat(buf, {"data": self.data.T, "names": cells(names), "units": cells(units)})
            write_bytes_atomic(out / "channels.mat", buf.getvalue())
        return out


SAVE_FORMATS = ("npz", "csv", "mat")
"""The formats ``Result.save`` writes the channels in."""
