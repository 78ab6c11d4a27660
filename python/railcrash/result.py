"""Results of a run: channels as numpy arrays (views of one buffer moved from Rust, not
copied), events, and a JSON-ready summary in SI units."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._io import make_dir, write_text_atomic
from .scenario import Scenario

__all__ = ["Event", "Result"]

COUPLER_STAGES = {0: "idle", 1: "buffer", 2: "tube", 3: "rigid", 4: "buckling", 5: "failed"}
"""Names of the staged coupler's stages (`stage_reached`)."""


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
        self.elements: list[dict[str, Any]] = [
            {**e, **s} for e, s in zip(raw["elements"], raw["element_stats"], strict=True)
        ]

    def _init_channels(self, scenario: Scenario | Callable[[], Scenario], raw: dict[str, Any]) -> None:
        # A compiled run's variant is validated in Python only when something asks for it.
        self._scenario = scenario
        self._raw = raw
        data: np.ndarray = raw["channels"]
        data.flags.writeable = False
        self.data = data
        """All channels, shape (n_channels, n_samples)."""
        self.channel_names: list[str] = list(raw["channel_names"])
        self.channels: dict[str, np.ndarray] = {n: data[i] for i, n in enumerate(self.channel_names)}
        self.time: np.ndarray = self.channels["time"]
        self.events: list[Event] = [Event(float(t), str(k), str(w)) for t, k, w in raw["events"]]
        self.dt: float = float(raw["dt"])
        """Time step used, s."""
        self.dt_critical: float = float(raw["dt_critical"])
        """Stable time-step estimate before the safety factor, s."""

    @property
    def warnings(self) -> list[str]:
        """What to check in this answer, one sentence each (see :class:`RailcrashWarning`)."""
        return [
            f"{e.where} deflected more than 10 % past the last point of its force curve at "
            f"t = {e.time:.4g} s; its force there is the last segment extrapolated "
            "(extend the curve to the crush the run reaches)"
            for e in self.events
            if e.kind == "past_law_range"
        ]

    def __repr__(self) -> str:
        return f"<Result {self.scenario.name!r}: {len(self.time)} samples, {len(self.events)} events>"

    def __getstate__(self) -> dict[str, Any]:
        raw = dict(self._raw)
        raw["channels"] = np.array(self.data)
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
    def _acceptance(
        self, cars: list[dict[str, Any]], ends: list[tuple[str, float]], extra: dict[str, Any]
    ) -> dict[str, Any]:
        """The ``en15227`` section: each car's mean deceleration and each car end's crush
        against the scenario's acceptance limits (plus ``extra``, e.g. wheel lift)."""
        a = self.scenario.acceptance
        decel = [
            {
                "name": c["name"],
                "mean_deceleration": c["mean_deceleration"],
                "limit": a.max_mean_deceleration,
                "passed": c["mean_deceleration"] <= a.max_mean_deceleration,
            }
            for c in cars
        ]
        intrusion = [
            {
                "name": n,
                "crush": crush,
                "crush_zone": a.crush_zone,
                "intrusion": max(crush - a.crush_zone, 0.0),
                "passed": crush <= a.crush_zone,
            }
            for n, crush in ends
        ]
        passed = (
            all(d["passed"] for d in decel) and all(i["passed"] for i in intrusion) and extra.get("within_limit", True)
        )
        # A verdict on a collision still going on at end_time is not a verdict: say so.
        contact = [
            np.asarray(self.channels[f"force:{e['name']}"], dtype=float)
            for kind in ("front_device", "obstacle_device")
            for e in self.elements_of(kind)
            if f"force:{e['name']}" in self.channels
        ]
        peak = max((float(np.abs(f).max()) for f in contact), default=0.0)
        complete = all(abs(float(f[-1])) <= 1e-6 * peak for f in contact)
        return {
            "decelerations": decel,
            "survival_space": intrusion,
            **extra,
            "passed": bool(passed),
            "complete": bool(complete),
        }

    def _run_info(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario.name,
            "model": self.scenario.model,
            "end_time": float(self.time[-1]),
            "dt": self.dt,
            "dt_critical": self.dt_critical,
            "dt_limited_by": self._raw["dt_limited_by"],
            "steps": int(self._raw["n_steps"]),
        }

    def _car_decelerations(self, node: str) -> tuple[float, float]:
        v = self.velocity(node)
        t = self.time
        if len(t) < 2:
            return 0.0, 0.0
        # Deceleration averaged over each output interval (the interval acts as the filter).
        decel = -np.diff(v) / np.diff(t)
        # Mean deceleration over the collision: from the start to the time the car's speed
        # reaches its minimum.
        k = int(np.argmin(v))
        mean = float((v[0] - v[k]) / t[k]) if t[k] > 0 else 0.0
        return float(decel.max()), mean

    def summary(self) -> dict[str, Any]:
        """A JSON-ready dict in SI units: couplers, front, cars, structures, energy, events."""
        couplers = []
        for e in self.elements_of("coupler"):
            staged = e["law"].get("kind") == "staged_coupler"
            couplers.append(
                {
                    "name": e["name"],
                    "max_force": e["max_force"],
                    "time_of_max_force": e["time_of_max_force"],
                    "max_stroke": e["max_deflection"],
                    "stage_reached": COUPLER_STAGES.get(e["max_stage"], str(e["max_stage"])) if staged else None,
                    "energy_dissipated": e["work"] - e["stored"],
                }
            )
        front_devices = self.elements_of("front_device")
        front_force = sum((self.force(e["name"]) for e in front_devices), np.zeros_like(self.time))
        front = {
            "max_force": float(front_force.max()) if front_devices else 0.0,
            "crush": max((e["max_deflection"] for e in front_devices), default=0.0),
            "devices": [
                {"name": e["name"], "max_force": e["max_force"], "crush": e["max_deflection"]} for e in front_devices
            ],
        }
        obstacle_devices = [
            {"name": e["name"], "max_force": e["max_force"], "crush": e["max_deflection"]}
            for e in self.elements_of("obstacle_device")
        ]
        cars = []
        for c in self._raw["cars"]:
            peak, mean = self._car_decelerations(c["node"])
            v = self.velocity(c["node"])
            cars.append(
                {
                    "name": c["name"],
                    "max_deceleration": peak,
                    "mean_deceleration": mean,
                    "final_velocity": float(v[-1]),
                }
            )
        structures = [
            {"name": e["name"], "max_force": e["max_force"], "crush": e["max_deflection"]}
            for e in self.elements_of("structure")
        ]
        end_contacts = [
            {"name": e["name"], "max_force": e["max_force"], "crush": max(e["max_deflection"], 0.0)}
            for e in self.elements_of("end_contact")
        ]
        by_kind: dict[str, float] = {}
        for e in self.elements:
            by_kind[e["kind"]] = by_kind.get(e["kind"], 0.0) + e["work"] - e["stored"]
        by_kind["brakes"] = float(self._raw["brake_work"])
        ch = self.channels
        initial = float(self._raw["initial_energy"])
        energy = {
            "initial": initial,
            "final_kinetic": float(ch["energy:kinetic"][-1]),
            "balance_kinetic": float(ch["energy:balance_kinetic"][-1]),
            "stored": float(ch["energy:stored"][-1]),
            "dissipated": float(ch["energy:dissipated"][-1]),
            "dissipated_by_kind": by_kind,
            "balance_error": float(ch["energy:balance_error"][-1]),
            "max_balance_error": float(np.abs(ch["energy:balance_error"]).max()),
        }
        return {
            **self._run_info(),
            "couplers": couplers,
            "front": front,
            "obstacle_devices": obstacle_devices,
            "cars": cars,
            "structures": structures,
            "end_contacts": end_contacts,
            "energy": energy,
            "en15227": self._acceptance(cars, [(e["name"], e["crush"]) for e in structures], {}),
            "events": [e.as_dict() for e in self.events],
            "events_dropped": int(self._raw["events_dropped"]),
        }

    # --- export ------------------------------------------------------------------------
    def to_dataframe(self) -> Any:
        """The channels as a pandas DataFrame indexed by time (s). Needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe() needs pandas: pip install 'railcrash[frames]'") from e
        cols = {n: a for n, a in self.channels.items() if n != "time"}
        return pd.DataFrame(cols, index=pd.Index(self.time, name="time"))

    def to_xarray(self) -> Any:
        """The channels as an xarray Dataset over time (s). Needs xarray."""
        try:
            import xarray as xr
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_xarray() needs xarray: pip install 'railcrash[frames]'") from e
        return xr.Dataset({n: ("time", a) for n, a in self.channels.items() if n != "time"}, coords={"time": self.time})

    def save(self, out_dir: str | Path) -> Path:
        """Write ``summary.json``, ``channels.npz`` and ``scenario.toml`` into ``out_dir``
        (atomically each); returns the folder."""
        out = Path(out_dir)
        make_dir(out)
        write_text_atomic(out / "summary.json", json.dumps(self.summary(), indent=2))
        self.scenario.to_toml(out / "scenario.toml")
        import io

        from ._io import write_bytes_atomic

        buf = io.BytesIO()
        arrays: dict[str, Any] = {n.replace(":", "__"): a for n, a in self.channels.items()}
        np.savez_compressed(buf, **arrays)
        write_bytes_atomic(out / "channels.npz", buf.getvalue())
        return out
