"""Type stubs of the Rust extension (the binding crate railcrash-py). SI units throughout."""

from typing import Any, TypeAlias, final

import numpy as np
import numpy.typing as npt

from railcrash.summary_types import Summary as SummaryDict

__all__ = [
    "__version__",
    "axial_info",
    "axial_envelope",
    "half_law",
    "axial_response",
    "hinge_envelope",
    "hinge_response",
    "friction_force",
    "buckling_load",
    "friction_response",
    "fit_staged",
    "model_info",
    "run",
    "linearize_multibody",
    "run_batch",
    "check_batch",
    "run_variants",
    "_panic_for_test",
    "CompiledScenario",
    "Summary",
    "COUPLER_STAGES",
    "VERDICT_UNIT",
    "STAGE_UNIT",
]

__version__: str
COUPLER_STAGES: list[str]
VERDICT_UNIT: str
STAGE_UNIT: str

_Array: TypeAlias = npt.NDArray[np.float64]

def axial_info(law: dict[str, Any]) -> dict[str, Any]: ...
def axial_envelope(law: dict[str, Any], deflection: _Array) -> _Array: ...
def half_law(
    law: dict[str, Any], sides: dict[str, Any], strength: float, path: str
) -> tuple[dict[str, Any], float]: ...
def axial_response(law: dict[str, Any], path: _Array, rates: _Array | None = None) -> dict[str, _Array]: ...
def hinge_envelope(params: dict[str, Any], angle: _Array, axial_force: float) -> _Array: ...
def hinge_response(params: dict[str, Any], angle: _Array, axial_force: _Array) -> dict[str, _Array]: ...
def friction_force(params: dict[str, Any], velocity: _Array, normal_force: float) -> _Array: ...
def friction_response(
    params: dict[str, Any], position: _Array, time: _Array, normal_force: _Array
) -> dict[str, _Array]: ...
def fit_staged(
    displacement: _Array, force: _Array, max_stroke: float, base: dict[str, Any], slope: str = "study"
) -> dict[str, Any]: ...
def model_info(scenario: dict[str, Any]) -> dict[str, Any]: ...
def run(scenario: dict[str, Any]) -> dict[str, Any]: ...
def _panic_for_test(message: str) -> None: ...
def linearize_multibody(scenario: dict[str, Any], keep: int = 12) -> dict[str, Any]: ...
def run_batch(
    base: dict[str, Any],
    paths: list[str],
    values: _Array,
    threads: int = 0,
    channels: list[str] = ...,
    every: int = 1,
    columns: list[str] = ...,
) -> dict[str, Any]: ...
def run_variants(
    bases: list[dict[str, Any]], variants: list[tuple[int, dict[str, Any]]], threads: int = 0
) -> list[tuple[str, str, Summary | None]]: ...
def check_batch(base: dict[str, Any], paths: list[str], values: _Array, threads: int = 0) -> list[str | None]: ...
def buckling_load(params: dict[str, Any], angle: _Array) -> _Array: ...

@final
class CompiledScenario:
    def __new__(cls, scenario: dict[str, Any]) -> CompiledScenario: ...
    def run(self) -> dict[str, Any]: ...
    def run_with(self, paths: list[str], values: list[float]) -> dict[str, Any]: ...

@final
class Summary:
    """A run's summary as the core computed it (``Result.summary()`` reads it); its keys
    and their types are ``railcrash.summary_types``'s."""

    def to_dict(self) -> SummaryDict: ...
