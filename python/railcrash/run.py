"""Running scenarios."""

from __future__ import annotations

import warnings
from typing import Any

from . import _core
from .errors import RailcrashWarning, ScenarioError
from .multibody_result import MultibodyResult
from .result import Result
from .scenario import Scenario

__all__ = ["run", "model_info"]


def _checked(scenario: Any) -> Scenario:
    if not isinstance(scenario, Scenario):
        raise ScenarioError(
            f"scenario = {type(scenario).__name__}: expected a railcrash.Scenario "
            "(see railcrash.presets.get or Scenario.from_toml)"
        )
    return scenario


def run(scenario: Scenario) -> Result:
    """Simulate a scenario. The work runs in Rust without the GIL; Ctrl-C stops it.

    Raises :class:`~railcrash.errors.ScenarioError` for inputs the core rejects (including
    :class:`~railcrash.errors.UnstableTimeStep`) and
    :class:`~railcrash.errors.SimulationDiverged` for a numerical blow-up. Warns with
    :class:`~railcrash.errors.RailcrashWarning` when an element deflects past the range its
    law tabulates (``Result.warnings`` lists them).
    """
    s = _checked(scenario)
    if s.model == "multibody":
        result: Result = MultibodyResult(s, _core.run_multibody(s.to_spec()))
    else:
        result = Result(s, _core.run_longitudinal(s.to_spec()))
    for message in result.warnings:
        warnings.warn(message, RailcrashWarning, stacklevel=2)
    return result


def model_info(scenario: Scenario) -> dict[str, Any]:
    """The built model without running it: nodes, elements, the time step (s) and what
    limits it."""
    s = _checked(scenario)
    if s.model == "multibody":
        return _core.multibody_model(s.to_spec())
    return _core.longitudinal_model(s.to_spec())
