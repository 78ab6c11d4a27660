"""The railcrash error hierarchy.

Every error railcrash raises is a :class:`RailcrashError`. The Rust core's errors are turned
into these classes in one place (the binding crate's ``errors.rs``); a Rust panic arrives as
a plain :class:`RailcrashError` with the panic message, never as anything else.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "RailcrashError",
    "ScenarioError",
    "SimulationDiverged",
    "UnstableTimeStep",
    "StoreMismatch",
]


class RailcrashError(Exception):
    """Base class of every railcrash error."""


class ScenarioError(RailcrashError, ValueError):
    """An input is invalid. ``errors`` lists each problem as a dict with ``field`` (a dotted
    path such as ``interfaces[2].coupler.tube_force``), ``value`` and ``expected``."""

    def __init__(self, message: str, errors: list[dict[str, Any]] | None = None) -> None:
        super().__init__(message)
        self.errors: list[dict[str, Any]] = list(errors or [])

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (str(self), self.errors))


class UnstableTimeStep(ScenarioError):
    """A user-given time step is above the stable estimate. ``suggested`` (s) and
    ``element`` say which element limits it."""

    def __init__(self, message: str, dt: float, suggested: float, element: str) -> None:
        super().__init__(message, [{"field": "dt", "value": dt, "expected": f"<= {suggested:.6g} s"}])
        self.dt = dt
        self.suggested = suggested
        self.element = element

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (str(self), self.dt, self.suggested, self.element))


class SimulationDiverged(RailcrashError):
    """The run blew up: a NaN, an infinity or an energy balance out of bounds.

    Attributes: ``time`` (s), ``step``, ``dt`` (s), ``element`` (the element or body),
    ``quantity`` and ``value`` (SI).
    """

    def __init__(
        self, message: str, time: float, step: int, dt: float, element: str, quantity: str, value: float
    ) -> None:
        super().__init__(message)
        self.time = time
        self.step = step
        self.dt = dt
        self.element = element
        self.quantity = quantity
        self.value = value

    def __reduce__(self) -> tuple[Any, ...]:
        return (
            type(self),
            (str(self), self.time, self.step, self.dt, self.element, self.quantity, self.value),
        )


class StoreMismatch(RailcrashError):
    """A result store was written by a different sweep definition."""


class FileAccessError(RailcrashError, OSError):
    """A file or folder railcrash was asked to read or write cannot be: missing, a folder
    where a file belongs (or the reverse), not permitted, or a full disk. It is an
    :class:`OSError` too, with ``errno``, ``strerror`` and ``filename``."""

    def __str__(self) -> str:
        return f"cannot use {self.filename}: {self.strerror}"


class RailcrashWarning(UserWarning):
    """A run finished, but part of its answer rests on something to check: an element
    deflected past the range its law tabulates, so its force there is extrapolated."""
