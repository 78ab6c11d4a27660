"""Force laws of train-crash components, evaluated in Rust.

Every law is a frozen, validated pydantic model (so it can sit in a scenario, go to TOML and
pickle) with two numpy methods computed by the Rust core:

- ``envelope(d)``: the virgin loading force for an array of deflections;
- ``response(path)``: force, work, stored and dissipated energy along a deflection history
  (history dependent: unloading, reloading, plastic set).

Units are SI throughout: deflection m, force N, stiffness N/m, damping N·s/m, angle rad,
moment N·m, energy J. Axial deflection and force are positive in compression.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, PrivateAttr, model_validator

from . import _core
from ._model import Frozen, register_tag
from .errors import ScenarioError

__all__ = [
    "PiecewiseLinear",
    "ElasticUnloading",
    "CurveUnloading",
    "StiffnessUnloading",
    "QuadraticUnloading",
    "StagedCoupler",
    "Crush",
    "SpringDamper",
    "SideBuffer",
    "ScrewCoupling",
    "BumpStop",
    "Hinge",
    "Friction",
    "AxialLaw",
    "LawResponse",
    "fit_staged",
    "fit_staged_report",
]

ArrayLike = npt.ArrayLike


def _f64(x: ArrayLike) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64).ravel())


@dataclass(frozen=True)
class LawResponse:
    """A law's answer along a prescribed history (arrays, one value per point)."""

    force: np.ndarray
    """Force (N) or moment (N·m)."""
    work: np.ndarray
    """Work done on the element since the first point, J."""
    stored: np.ndarray
    """Recoverable energy, J."""
    dissipated: np.ndarray
    """Energy dissipated since the first point (work minus the change in stored), J."""


class _AxialLaw(Frozen):
    """Common behaviour of laws acting along one axis: each owns the core's law, validated
    once when it is built and evaluated through it."""

    _rust: _core.AxialLaw = PrivateAttr()
    _info: dict[str, Any] = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _checked_in_rust(self) -> _AxialLaw:
        # The core re-checks what it relies on (slopes, stiffness order); its message
        # names the parameter.
        self._rust = _core.AxialLaw(self.model_dump())
        self._info = self._rust.info()
        return self

    @property
    def max_stiffness(self) -> float:
        """Steepest tangent stiffness the law can present, N/m (sets the stable dt)."""
        return float(self._info["max_stiffness"])

    def envelope(self, deflection: ArrayLike) -> np.ndarray:
        """Virgin loading force (N) at each deflection (m)."""
        return self._rust.envelope(_f64(deflection))

    def response(self, path: ArrayLike, rates: ArrayLike | None = None) -> LawResponse:
        """Force and energies along a deflection history ``path`` (m) from the virgin
        state; ``rates`` (m/s, one per point) feed viscous terms."""
        p = _f64(path)
        if rates is not None:
            _same_length(_f64(rates), p, "rates", "path")
        r = self._rust.response(p, None if rates is None else _f64(rates))
        return LawResponse(**r)


class ElasticUnloading(Frozen):
    """Unload along the loading curve (nonlinear elastic; *MAT_119 UNLDOPT 0)."""

    rule: Literal["elastic"] = "elastic"


class CurveUnloading(Frozen):
    """Drop with ``stiffness`` onto a separate, non-decreasing unloading curve and follow
    it; reload with the same stiffness (*MAT_119 UNLDOPT 1)."""

    rule: Literal["curve"] = "curve"
    points: list[tuple[float, float]] = Field(description="unloading curve [[deflection m, force N], ...]")
    stiffness: float = Field(gt=0, description="transition stiffness between the curves, N/m")


class StiffnessUnloading(Frozen):
    """Unload with ``stiffness`` down to the plastic set, no force below it (UNLDOPT 2).

    A stiffness below a loading slope (a measured curve with a steep ramp) unloads from the
    largest deflection's force, F = max(0, F(dmax) − k·(dmax − d)), and reloads up the same
    line; where the stiffness is at least every slope the two readings are the same."""

    rule: Literal["stiffness"] = "stiffness"
    stiffness: float = Field(gt=0, description="unloading stiffness, N/m")


class QuadraticUnloading(Frozen):
    """Unload along a parabola to a permanent set of ``offset`` × the largest deflection
    (UNLDOPT 3); needs a non-decreasing loading curve."""

    rule: Literal["quadratic"] = "quadratic"
    offset: float = Field(ge=0, lt=1, description="permanent set as a fraction of the largest deflection, -")


Unloading = Annotated[
    ElasticUnloading | CurveUnloading | StiffnessUnloading | QuadraticUnloading,
    Field(discriminator="rule"),
]


class PiecewiseLinear(_AxialLaw):
    """A loading curve through points of strictly increasing deflection (the force need not
    be monotonic), extrapolated linearly past both ends as LS-DYNA does, with one of the
    *MAT_119 unloading rules. The plastic rules describe compression-only elements."""

    kind: Literal["piecewise_linear"] = "piecewise_linear"
    points: list[tuple[float, float]] = Field(description="loading curve [[deflection m, force N], ...]")
    unloading: Unloading = Field(default_factory=ElasticUnloading, description="unloading rule")
    damping: float = Field(
        0.0,
        ge=0,
        description="contact damping, N·s/m: c·(deflection rate) while the curve carries force, never reversing "
        "its sign (a damper that acts only in contact and never pulls)",
    )

    @property
    def plastic_onset(self) -> float | None:
        """The force at which the loading curve first bends off its initial slope (over
        non-negative deflections), N; None if it never does."""
        v = self._info["plastic_onset"]
        return None if v is None else float(v)


class StagedCoupler(_AxialLaw):
    """The reference study's staged coupler: buffer, collapse tube, rigid stage and (when
    ``buckling_force`` is given) the buckling plateau.

    Compression envelope: k1 = buffer_force/buffer_stroke up to the buffer stroke x1; the
    solid buffer then rises with ``unloading_stiffness`` to ``tube_force``; the tube crushes
    at that force over ``tube_stroke`` to the maximum stroke x2; then
    F = tube_force + rigid_stiffness·(d − x2), capped at ``buckling_force``. Unloading from
    stage 2 on follows ``unloading_stiffness``; the buffer springs back along
    (1 − buffer_hysteresis) of its force. Tension: a draft-gear spring, optionally failing.

    Defaults are the reference study's values where it gives them (Fct = 1500 kN,
    k3 = 41.614 kN/mm) and documented estimates elsewhere (REFERENCE_STUDY.md: buffer
    0.07 m up to 1000 kN, tube stroke 0.4 m).
    """

    kind: Literal["staged_coupler"] = "staged_coupler"
    buffer_stroke: float = Field(0.07, gt=0, description="buffer stroke x1, m (estimate)")
    buffer_force: float = Field(1.0e6, gt=0, description="buffer force at full stroke, N (estimate)")
    buffer_hysteresis: float = Field(
        0.5, ge=0, le=1, description="fraction of the buffer force lost on unloading, - (estimate for a rubber buffer)"
    )
    tube_force: float = Field(1.5e6, gt=0, description="collapse-tube force Fct, N (reference study)")
    tube_stroke: float = Field(0.4, ge=0, description="collapse-tube stroke, m (estimate)")
    rigid_stiffness: float = Field(41.614e6, gt=0, description="stage-3 stiffness k3, N/m (reference study)")
    buckling_force: float | None = Field(
        None, gt=0, description="buckling plateau Fmax, N; None for the three-stage law"
    )
    unloading_stiffness: float = Field(
        1.0e8, gt=0, description="unified unloading stiffness (and solid-buffer stiffness), N/m (estimate: 100 kN/mm)"
    )
    tension_stiffness: float = Field(
        2.0e7, ge=0, description="draft-gear stiffness in tension, N/m (estimate); 0: compression only"
    )
    tension_failure_force: float | None = Field(None, gt=0, description="tensile failure force, N; None: never fails")

    @property
    def max_stroke(self) -> float:
        """x2, the end of the collapse tube, m."""
        return float(self._info["max_stroke"])

    @property
    def tube_start(self) -> float:
        """Deflection at which the tube starts to crush, m."""
        return float(self._info["tube_start"])

    @property
    def buckling_start(self) -> float | None:
        """x3, where the buckling plateau starts (four-stage only), m."""
        v = self._info["buckling_start"]
        return None if v is None else float(v)


class Crush(_AxialLaw):
    """An irreversible crush element (honeycomb absorber, anti-climber, car-body end):
    elastic rise to ``peak_force``, then to ``plateau_force`` over ``peak_width``, the
    plateau up to ``stroke``, densification beyond; unloading with
    ``unloading_stiffness``; no tension."""

    kind: Literal["crush"] = "crush"
    plateau_force: float = Field(gt=0, description="mean crushing force, N")
    stroke: float = Field(gt=0, description="usable stroke (densification starts here), m")
    peak_force: float | None = Field(None, gt=0, description="initial peak, N; None: no peak")
    peak_width: float = Field(0.0, ge=0, description="distance from the peak to the plateau, m")
    initial_stiffness: float = Field(
        5.0e8, gt=0, description="stiffness of the elastic rise, N/m (estimate: a 2 MN device loads in 4 mm)"
    )
    densification_stiffness: float = Field(5.0e8, gt=0, description="stiffness past the usable stroke, N/m (estimate)")
    unloading_stiffness: float | None = Field(None, gt=0, description="N/m; None: the steepest loading slope")
    damping: float = Field(
        0.0, ge=0, description="viscous damping while in contact and not crushing (damps ringing), N·s/m"
    )


class SpringDamper(_AxialLaw):
    """Linear spring and viscous damper in parallel: F = k·d + c·v."""

    kind: Literal["spring_damper"] = "spring_damper"
    stiffness: float = Field(ge=0, description="N/m")
    damping: float = Field(0.0, ge=0, description="N·s/m")


class BumpStop(_AxialLaw):
    """Stop: free over ±gap, then a stiffness growing linearly from 0 to ``stiffness`` over
    ``ramp``, and solid (the structure behind the rubber adding ``solid_stiffness``) from
    ``solid_at`` past the gap; on both sides (a lateral stop) or in compression only (a
    vertical stop that the car body comes down onto and lifts off freely)."""

    kind: Literal["bump_stop"] = "bump_stop"
    gap: float = Field(ge=0, description="free gap each side, m")
    stiffness: float = Field(gt=0, description="final stiffness, N/m")
    ramp: float = Field(0.0, ge=0, description="distance over which the stiffness builds up, m")
    sides: Literal["both", "compression"] = Field(
        "both", description="stops both ways, or only in compression (positive deflection)"
    )
    solid_at: float | None = Field(
        None,
        ge=0,
        description="travel past the gap at which the stop is compressed solid and the structure behind it "
        "adds ``solid_stiffness``, m (None: it never is)",
    )
    solid_stiffness: float = Field(1e9, ge=0, description="stiffness the solid stop adds, N/m")


class SideBuffer(_AxialLaw):
    """A side buffer as EN 15551 specifies one (``docs/buffers.md``): it pushes ``preload``
    as soon as it is touched, rises progressively to ``end_force`` at the end of its
    ``stroke`` while absorbing ``energy``, and gives back all but ``dissipated_share`` of
    it; past the stroke it is solid. The core builds one curve from these: the preload
    reached at ``solid_stiffness``, then F0 + (Fe − F0)·ξⁿ with n set by the energy,
    unloading onto (1 − dissipated_share) × that curve. Category presets:
    ``railcrash.presets.side_buffer``."""

    kind: Literal["side_buffer"] = "side_buffer"
    stroke: float = Field(0.105, gt=0, description="stroke, m (EN 15551: 105 mm on wagons and locomotives)")
    preload: float = Field(
        30e3, ge=0, description="force as soon as it is touched, N (estimate: the springs' installed preload)"
    )
    end_force: float = Field(1.0e6, gt=0, description="force at the end of the stroke, N (estimate)")
    energy: float = Field(30e3, gt=0, description="energy absorbed over the stroke, J (EN 15551 category A: 30 kJ)")
    dissipated_share: float = Field(
        0.5, ge=0, lt=1, description="share of that energy dissipated in a full cycle, - (estimate)"
    )
    solid_stiffness: float = Field(
        2e8, gt=0, description="stiffness past the stroke (the housing on the headstock), N/m (estimate)"
    )


class ScrewCoupling(_AxialLaw):
    """A screw coupling (draw hooks, links and screw, the draw gear's spring behind each
    hook): it carries no compression, which the buffers take. ``slack`` is free travel
    before it takes up draw; ``pretension`` the draw force it starts with, the screw
    tightened against the buffers, which the model then starts pre-compressed so that
    the two balance (the car's ``rear_buffers`` and the next car's ``front_buffers``). In
    draw its spring carries it over ``draw_stroke``, then the hooks and links go solid."""

    kind: Literal["screw_coupling"] = "screw_coupling"
    draw_stiffness: float = Field(8e6, gt=0, description="draw-gear spring stiffness, N/m (estimate)")
    draw_stroke: float = Field(0.06, gt=0, description="travel of the draw-gear spring, m (estimate)")
    solid_stiffness: float = Field(
        1e8, gt=0, description="stiffness once the spring is spent (hooks, links, screw), N/m (estimate)"
    )
    slack: float = Field(0.0, ge=0, description="free travel before it takes up draw, m")
    pretension: float = Field(0.0, ge=0, description="draw force it starts with, N (0: hand-tight, no slack)")


AxialLaw = Annotated[
    PiecewiseLinear | StagedCoupler | Crush | SpringDamper | BumpStop | SideBuffer | ScrewCoupling,
    Field(discriminator="kind"),
]

for _tag in (
    "piecewise_linear",
    "staged_coupler",
    "crush",
    "spring_damper",
    "bump_stop",
    "side_buffer",
    "screw_coupling",
    "elastic",
    "curve",
    "stiffness",
    "quadratic",
):
    register_tag(_tag)


class Hinge(Frozen):
    """Coupler pitch or yaw joint, as the reference study models it: a revolute joint with
    a nonlinear rotational spring (``spring``: moment against angle, odd in the angle),
    viscous damping, and a stop beyond ``limit_angle`` with its own stiffness and damping.
    Friction under load (a slip moment ``friction_arm`` × the axial compression, μ·r of a
    loaded bearing) is an option, off by default.

    A file written before the spring curve existed reads as the same joint: its
    ``centring_stiffness`` k becomes the linear spring ``[(0, 0), (1, k)]`` and the
    friction it gave stays; a hinge that left ``friction_arm`` out now has none (it was
    0.01 m)."""

    kind: Literal["hinge"] = "hinge"
    spring: list[tuple[float, float]] = Field(
        description="the spring's [[angle rad, moment N·m], ...] for angles ≥ 0: from (0, 0) with rising angle and "
        "non-decreasing moment; odd in the angle; past the last point it keeps the last slope"
    )
    damping: float = Field(0.0, ge=0, description="viscous damping of the joint, N·m·s/rad")
    limit_angle: float = Field(gt=0, description="angle at which the stop engages, rad")
    stop_stiffness: float = Field(ge=0, description="stiffness of the stop beyond the limit angle, N·m/rad")
    stop_damping: float = Field(0.0, ge=0, description="damping of the engaged stop, N·m·s/rad (it never pulls)")
    friction_arm: float = Field(
        0.0, ge=0, description="slip moment per newton of axial compression, m (0: no friction)"
    )
    friction_stiffness: float = Field(
        1.0e7, gt=0, description="stick stiffness of the friction before it slips, N·m/rad"
    )

    @model_validator(mode="before")
    @classmethod
    def _old_centring_spring(cls, data: Any) -> Any:
        if isinstance(data, dict) and "centring_stiffness" in data:
            data = dict(data)
            k = data.pop("centring_stiffness")
            if "spring" in data:
                raise ValueError("give either spring or (the older) centring_stiffness, not both")
            data["spring"] = [(0.0, 0.0), (1.0, k)]
        return data

    _rust: _core.Hinge = PrivateAttr()

    @model_validator(mode="after")
    def _checked_in_rust(self) -> Hinge:
        self._rust = _core.Hinge(self._params())
        return self

    @classmethod
    def linear(cls, stiffness: float, limit_angle: float, stop_stiffness: float, **kw: Any) -> Hinge:
        """A joint with a linear spring of ``stiffness`` (N·m/rad)."""
        return cls(spring=[(0.0, 0.0), (1.0, stiffness)], limit_angle=limit_angle, stop_stiffness=stop_stiffness, **kw)

    @property
    def initial_stiffness(self) -> float:
        """The spring's slope at zero angle, N·m/rad (what resists a small kink)."""
        (a0, m0), (a1, m1) = self.spring[0], self.spring[1]
        return (m1 - m0) / (a1 - a0)

    def _params(self) -> dict[str, Any]:
        return self.model_dump(exclude={"kind"})

    def envelope(self, angle: ArrayLike, axial_force: float = 0.0) -> np.ndarray:
        """Moment (N·m) at rest at each angle (rad) from the virgin state under a constant
        axial compression (N)."""
        return self._rust.envelope(_f64(angle), float(axial_force))

    def response(self, angle: ArrayLike, axial_force: ArrayLike | float = 0.0) -> LawResponse:
        """Moment and energies along a quasi-static angle history (rad, no damping) under
        axial compression (N, a constant or one value per point)."""
        a = _f64(angle)
        n = _per_point(axial_force, a, "axial_force", "angle")
        return LawResponse(**self._rust.response(a, np.ascontiguousarray(n)))


class Friction(Frozen):
    """Regularised Coulomb friction F = μ·N·tanh(v / slip_velocity), against the motion."""

    kind: Literal["friction"] = "friction"
    coefficient: float = Field(ge=0, description="Coulomb coefficient μ, -")
    slip_velocity: float = Field(0.01, gt=0, description="regularisation speed, m/s")

    _rust: _core.Friction = PrivateAttr()

    @model_validator(mode="after")
    def _checked_in_rust(self) -> Friction:
        self._rust = _core.Friction(self._params())
        return self

    def _params(self) -> dict[str, Any]:
        return self.model_dump(exclude={"kind"})

    def force(self, velocity: ArrayLike, normal_force: float) -> np.ndarray:
        """Friction force (N) at each sliding velocity (m/s) under a normal force (N)."""
        return self._rust.force(_f64(velocity), float(normal_force))

    def envelope(self, velocity: ArrayLike, normal_force: float = 1.0) -> np.ndarray:
        """Same as :meth:`force` (friction has no history)."""
        return self.force(velocity, normal_force)

    def response(self, position: ArrayLike, time: ArrayLike, normal_force: ArrayLike | float) -> LawResponse:
        """Friction force and dissipated energy along a sliding path (m) at times (s)."""
        x = _f64(position)
        n = _per_point(normal_force, x, "normal_force", "position")
        _same_length(_f64(time), x, "time", "position")
        return LawResponse(**self._rust.response(x, _f64(time), n))


class BucklingModel(Frozen):
    """A drawbar with a plastic hinge at mid-length, loaded through an eccentricity that
    grows with the coupler's angle to the cars: the hinge yields when N·e = Mp·(1 −
    (N/Np)²), e = e0 + a·|angle|. Straight it carries its largest load; the more it turns,
    the less. In the multibody model it caps the coupler law's force."""

    plastic_moment: float = Field(gt=0, description="plastic moment of the drawbar section, N·m")
    squash_load: float = Field(gt=0, description="squash load of the section, N")
    eccentricity: float = Field(gt=0, description="eccentricity of the straight coupler (its imperfection), m")
    eccentricity_per_radian: float = Field(ge=0, description="growth of the eccentricity with the angle, m/rad")

    _rust: _core.BucklingModel = PrivateAttr()

    @model_validator(mode="after")
    def _checked_in_rust(self) -> BucklingModel:
        self._rust = _core.BucklingModel(self.model_dump())
        return self

    def load(self, angle: ArrayLike) -> np.ndarray:
        """Buckling load (N) at each angle of the coupler to the cars (rad)."""
        return self._rust.load(_f64(angle))


def fit_buckling(
    straight_load: float,
    points: Sequence[tuple[float, float]],
    plastic_moment: float,
    squash_load: float,
) -> BucklingModel:
    """Calibrate a BucklingModel of the given section: the eccentricity that makes the
    straight coupler carry ``straight_load`` (N), and the growth with angle that fits the
    (angle in rad, buckling load in N) ``points`` by least squares on the eccentricities
    the yield condition asks for."""

    def needed(n: float) -> float:
        if not 0 < n < squash_load:
            raise ScenarioError(f"load = {n}: expected between 0 and the squash load {squash_load} N")
        return plastic_moment * (1 - (n / squash_load) ** 2) / n

    e0 = needed(straight_load)
    a = np.array([abs(p[0]) for p in points], dtype=float)
    de = np.array([needed(p[1]) - e0 for p in points], dtype=float)
    slope = float(a @ de / (a @ a)) if a.any() else 0.0
    return BucklingModel(
        plastic_moment=plastic_moment, squash_load=squash_load, eccentricity=e0, eccentricity_per_radian=max(slope, 0.0)
    )


def _same_length(a: np.ndarray, ref: np.ndarray, name: str, ref_name: str) -> None:
    if a.shape != ref.shape:
        raise ScenarioError(f"{name} = {a.size} values: expected one per {ref_name} point ({ref.size})")


def _per_point(value: ArrayLike | float, ref: np.ndarray, name: str, ref_name: str) -> np.ndarray:
    """A constant or one value per point of ``ref``, as a contiguous float64 array."""
    v = np.asarray(value, dtype=np.float64)
    if v.ndim == 0:
        return np.full(ref.shape, float(v))
    v = np.ascontiguousarray(v.ravel())
    _same_length(v, ref, name, ref_name)
    return v


def fit_staged(
    displacement: ArrayLike,
    force: ArrayLike,
    max_stroke: float,
    base: StagedCoupler | None = None,
    slope: str = "study",
) -> StagedCoupler:
    """Fit a four-stage coupler law to a force–displacement curve by the reference study's
    third-stage method: Fmax is the peak force, k3 the least-squares slope between the
    maximum stroke x2 (``max_stroke``, m) and the displacement x3 of the peak (the first
    point within 0.2 % of the smoothed peak), the tube force the mean force over
    [x2/2, x2]. Buffer, unloading and tension parameters come from ``base`` (default:
    :class:`StagedCoupler` defaults). ``slope="stage"`` fits k3 on the stage's own straight
    part instead (its points between 10 % and 90 % of the rise from the tube force to the
    peak), which a rounded peak or smoothing does not pull down; the study's slope is the
    default because it defines the study's Models 3 and 4."""
    return fit_staged_report(displacement, force, max_stroke, base, slope)[0]


def fit_staged_report(
    displacement: ArrayLike,
    force: ArrayLike,
    max_stroke: float,
    base: StagedCoupler | None = None,
    slope: str = "study",
) -> tuple[StagedCoupler, dict[str, Any]]:
    """:func:`fit_staged`, and what the fit chose: ``peak_displacement`` (x3, m),
    ``slope_range`` (m) and ``slope_points``, and each stage's RMS residual between the
    curve and the law's loading envelope (``tube_residual`` over [x2/2, x2],
    ``rigid_residual`` over [x2, x3], N)."""
    base = base or StagedCoupler()
    out = _core.fit_staged(_f64(displacement), _f64(force), float(max_stroke), base.model_dump(exclude={"kind"}), slope)
    return StagedCoupler(**out["law"]), dict(out["report"])
