"""Type stubs of the Rust extension (the binding crate railcrash-py). SI units throughout."""

from typing import Any, TypeAlias, final

import numpy as np
import numpy.typing as npt

from railcrash.summary_types import Summary as SummaryDict

__all__ = [
    "__version__",
    "half_law",
    "fit_staged",
    "model_info",
    "run",
    "linearize_multibody",
    "run_batch",
    "check_batch",
    "run_variants",
    "CompiledScenario",
    "Summary",
    "AxialLaw",
    "Hinge",
    "Friction",
    "BucklingModel",
    "COUPLER_STAGES",
    "VERDICT_UNIT",
    "STAGE_UNIT",
]

__version__: str
COUPLER_STAGES: list[str]
VERDICT_UNIT: str
STAGE_UNIT: str

_Array: TypeAlias = npt.NDArray[np.float64]

def half_law(
    law: dict[str, Any], sides: dict[str, Any], strength: float, path: str
) -> tuple[dict[str, Any], float]: ...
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

@final
class AxialLaw:
    """An axial law validated by the core once (``railcrash.laws``' axial laws own one)."""

    def __new__(cls, params: dict[str, Any]) -> AxialLaw: ...
    def info(self) -> dict[str, Any]: ...
    def envelope(self, deflection: _Array) -> _Array: ...
    def response(self, path: _Array, rates: _Array | None = None) -> dict[str, _Array]: ...
    def __reduce__(self) -> tuple[type[AxialLaw], tuple[dict[str, Any]]]: ...

@final
class Hinge:
    """A coupler joint validated by the core once (``railcrash.laws.Hinge`` owns one)."""

    def __new__(cls, params: dict[str, Any]) -> Hinge: ...
    def envelope(self, angle: _Array, axial_force: float) -> _Array: ...
    def response(self, angle: _Array, axial_force: _Array) -> dict[str, _Array]: ...
    def __reduce__(self) -> tuple[type[Hinge], tuple[dict[str, Any]]]: ...

@final
class Friction:
    """Regularised Coulomb friction validated by the core once (``railcrash.laws.Friction``)."""

    def __new__(cls, params: dict[str, Any]) -> Friction: ...
    def force(self, velocity: _Array, normal_force: float) -> _Array: ...
    def response(self, position: _Array, time: _Array, normal_force: _Array) -> dict[str, _Array]: ...
    def __reduce__(self) -> tuple[type[Friction], tuple[dict[str, Any]]]: ...

@final
class BucklingModel:
    """A drawbar with a plastic hinge validated by the core once (``railcrash.laws.BucklingModel``)."""

    def __new__(cls, params: dict[str, Any]) -> BucklingModel: ...
    def load(self, angle: _Array) -> _Array: ...
    def __reduce__(self) -> tuple[type[BucklingModel], tuple[dict[str, Any]]]: ...
