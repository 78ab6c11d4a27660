"""The run summary's types, declared once (``Result.summary()``, ``_core.Summary.to_dict``).

The Rust core serialises its summary structs (``railcrash_core::summary``,
``longitudinal::summary``, ``multibody::summary``); these TypedDicts say what arrives, key
by key, with SI units (angles in rad unless a key ends in ``_deg``). A test walks every
preset's summary against them (``tests/test_summary_types.py``), so a key the core adds,
drops or retypes fails it until it is declared here.
"""

import sys
from typing import Literal, TypedDict

if sys.version_info >= (3, 11):
    from typing import NotRequired
else:  # pragma: no cover - Python 3.10
    from typing_extensions import NotRequired

# --- shared by both engines --------------------------------------------------------------

PeakFilter = TypedDict("PeakFilter", {"class": str, "description": str, "stream_interval": float})
"""The filter the ``_cfc60`` peaks were read through; ``stream_interval`` in s."""


class Stop(TypedDict):
    """What ended a run early with its result: ``time`` s, ``value`` the crush or overlap, m."""

    kind: Literal["crushed_through", "bodies_overlap"]
    time: float
    element: str
    value: float
    message: str


class Peak(TypedDict):
    """A device's or structure's largest force (N) and crush (m)."""

    name: str
    max_force: float
    crush: float


class Buffer(TypedDict):
    """A side buffer: peak force N, stroke m, energy absorbed and dissipated J."""

    name: str
    max_force: float
    max_stroke: float
    energy_absorbed: float
    energy_dissipated: float


class CarMotion(TypedDict):
    """A car's decelerations (m/s²), its mean's window (s) and final speed (m/s)."""

    name: str
    unit: int
    max_deceleration: float
    max_deceleration_cfc60: float | None
    mean_deceleration: float
    mean_window: tuple[float, float]
    final_velocity: float


class Deceleration(TypedDict):
    """A car's mean deceleration against its limit, m/s²."""

    name: str
    unit: int
    mean_deceleration: float
    limit: float
    passed: bool


class Intrusion(TypedDict):
    """A car end's crush, crush zone, intrusion past it and its allowance, m."""

    name: str
    crush: float
    crush_zone: float
    intrusion: float
    allowed: float
    passed: bool


class En15227(TypedDict):
    """The EN 15227-style acceptance; wheel lift (m) and override in the multibody model."""

    decelerations: list[Deceleration]
    survival_space: list[Intrusion]
    wheel_lift_limit: NotRequired[float]
    max_wheel_lift: NotRequired[float]
    within_limit: NotRequired[bool]
    overridden: NotRequired[list[str]]
    passed: bool
    complete: bool


class CarEnergy(TypedDict):
    """The energy a car's elements took and its brakes' work, J."""

    name: str
    absorbed: float
    braking: float


class UnitEnergy(TypedDict):
    """The same summed over a unit (0: the moving train, 1: the struck one), J."""

    unit: int
    absorbed: float
    braking: float
    cars: list[CarEnergy]


class EnergyByUnit(TypedDict):
    """Each unit's energy, and what went outside them (a wall's devices), J."""

    units: list[UnitEnergy]
    outside: float


class Event(TypedDict):
    """A stage reached, a contact closed or opened, an onset, a derailment: time in s."""

    time: float
    kind: str
    where: str


class _Run(TypedDict):
    """What every summary opens with: the step (s), what set it, the steps taken and how
    the run ended."""

    scenario: str
    end_time: float
    dt: float
    dt_critical: float
    dt_limited_by: str
    steps: int
    status: Literal["complete", "crushed_through", "bodies_overlap"]
    stop: Stop | None
    collision_over_at: float | None
    peak_filter: PeakFilter | None


class Coupler(TypedDict):
    """A coupler's peak compression (N) and its time (s), stroke (m), peak draw (N) and the
    last stage it reached."""

    name: str
    max_force: float
    time_of_max_force: float
    max_stroke: float
    max_tension: float
    stage_reached: str | None


# --- the longitudinal model --------------------------------------------------------------


class LongitudinalCoupler(Coupler):
    """With the energy its law dissipated, J."""

    energy_dissipated: float


class LongitudinalFront(TypedDict):
    """The front devices' summed peak force (N, and through CFC 60), the largest crush (m)."""

    max_force: float
    max_force_cfc60: float | None
    crush: float
    devices: list[Peak]


class LongitudinalEnergy(TypedDict):
    """The energy balance, J, and its error as a fraction of the energy put in."""

    initial: float
    final_kinetic: float
    balance_kinetic: float
    stored: float
    dissipated: float
    dissipated_by_kind: dict[str, float]
    balance_error: float
    max_balance_error: float
    by_unit: EnergyByUnit


class LongitudinalSummary(_Run):
    """A longitudinal run's summary."""

    model: Literal["longitudinal"]
    couplers: list[LongitudinalCoupler]
    front: LongitudinalFront
    obstacle_devices: list[Peak]
    cars: list[CarMotion]
    structures: list[Peak]
    end_contacts: list[Peak]
    interface_devices: list[Peak]
    buffers: list[Buffer]
    energy: LongitudinalEnergy
    en15227: En15227
    events: list[Event]
    events_dropped: int


# --- the multibody model -----------------------------------------------------------------


class Onset(TypedDict):
    """When and how a compressed coupler began to buckle: s, N and degrees."""

    time: float
    force: float
    pitch_deg: float
    yaw_deg: float


class MultibodyCoupler(Coupler):
    """With its buckling onset, its largest pitch and yaw to either car (rad), its
    drawbar's hinge angle (degrees) and the largest compressive load between its two cars
    (N: the coupler's and the car bodies' end contact's together, from the samples)."""

    buckling_onset: Onset | None
    pitch_max: float
    yaw_max: float
    drawbar_kink_deg: float
    max_interface_load: float


class MultibodyFront(TypedDict):
    """The front devices' summed peak force (N, and through CFC 60), the largest crush (m)."""

    max_force: float
    max_force_cfc60: float | None
    crush: float


class UnderframeCrush(TypedDict):
    """Each end side's crush and each underframe's vertical deflection, m."""

    front_left: float
    front_right: float
    rear_left: float
    rear_right: float
    front_vertical: float
    rear_vertical: float


class MultibodyCar(CarMotion):
    """With its lateral buckling (m, and its sign), lateral motion (m), end crush, yaw
    (rad), its wheelsets' largest lateral motion (m) and whether one derailed."""

    lateral_buckling: float
    lateral_buckling_sign: float
    max_lateral: float
    underframe_crush: UnderframeCrush
    yaw_max: float
    max_wheelset_lateral: float
    derailed: bool


class Wheelset(TypedDict):
    """A wheelset's frame (the body its axle boxes hang from: its bogie, or a two-axle
    car's body), largest lift of each wheel and lateral motion (m), Y/Q, the time over
    Nadal's limit (s), the climb (m), and when it derailed (s)."""

    name: str
    frame: str
    max_lift: list[float]
    max_lateral: float
    max_y_over_q: float
    max_nadal_time: float
    max_climb_distance: float
    nadal_exceeded: bool
    derailed: bool
    final_load: list[float]
    """Each wheel's vertical force on the rail at the end, N (left, right)."""
    derail_time: float | None


class Connection(TypedDict):
    """Two neighbouring cars' largest relative yaw (rad) and lateral offset (m)."""

    name: str
    cars: list[str]
    max_yaw: float
    max_offset: float
    buckled: bool


class Sawtooth(TypedDict):
    """Whether the train buckled in a sawtooth, and where."""

    detected: bool
    connections: list[str]
    cars: list[str]


class FaceContact(TypedDict):
    """Two heads face to face: peak force (N), largest vertical offset and where they part (m)."""

    name: str
    max_force: float
    max_vertical_offset: float
    override_offset: float
    overridden: bool


class AddedMass(TypedDict):
    """What mass scaling gave one body: kg and kg·m² (about x, y, z), and what it had."""

    name: str
    mass: float
    inertia: tuple[float, float, float]
    original_mass: float
    original_inertia: tuple[float, float, float]


class MassScaling(TypedDict):
    """The step mass scaling brought bodies up to (s), the mass it added (kg) and its share."""

    target_dt: float
    added_mass: float
    added_mass_share: float
    bodies: list[AddedMass]


class Subcycling(TypedDict):
    """Two-rate stepping as it stepped: the step and the substep (s), and who took them."""

    dt: float
    substeps: int
    substep: float
    bodies: list[str]


class MultibodyEnergy(TypedDict):
    """The energy balance, J, and its error as a fraction of the energy put in."""

    initial: float
    final_kinetic: float
    balance_kinetic: float
    stored: float
    dissipated: float
    potential_change: float
    external_work: float
    work_by_kind: dict[str, float]
    balance_error: float
    max_balance_error: float
    by_unit: EnergyByUnit


class MultibodySummary(_Run):
    """A multibody run's summary."""

    model: Literal["multibody"]
    couplers: list[MultibodyCoupler]
    front: MultibodyFront
    cars: list[MultibodyCar]
    wheelsets: list[Wheelset]
    en15227: En15227
    derailed_wheelsets: list[str]
    connections: list[Connection]
    buckled_connections: list[str]
    sawtooth: Sawtooth
    buffers: list[Buffer]
    face_contacts: NotRequired[list[FaceContact]]
    mass_scaling: MassScaling | None
    subcycling: NotRequired[Subcycling]
    energy: MultibodyEnergy
    events: list[Event]
    events_dropped: int


Summary = LongitudinalSummary | MultibodySummary
"""Either engine's summary (``model`` says which)."""
