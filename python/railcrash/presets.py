"""Ready-made scenarios: the reference study's train and the exact-oracle cases.

Every number below is either from the reference study (Zhang et al. 2023, see
REFERENCE_STUDY.md) or a documented estimate; each says which.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

from .errors import ScenarioError
from .laws import AxialLaw, Crush, PiecewiseLinear, ScrewCoupling, SideBuffer, StagedCoupler, StiffnessUnloading
from .scenario import Car, Coupler, Device, Face, FreeMass, Interface, RigidWall, Scenario, Train, TrainObstacle
from .vehicle import CollisionEnd, MassScaling, Sides, Subcycling, Vehicle

KMH = 1 / 3.6
"""One km/h in m/s."""

# --- the reference study's EMU ---------------------------------------------------------
REFERENCE_SPEED = 25 * KMH
"""Impact speed of the reference study, m/s."""
CAR_MASS = 38_000.0 + 2 * (3_000.0 + 2 * 2_000.0)
"""Car mass, kg: car body 38 t with equipment plus two bogies of a 3 t frame and two 2 t
wheelsets (REFERENCE_STUDY.md defaults) = 52 t."""
CAR_NAMES = [f"M{i}" for i in range(1, 9)]

CAR_BODY_ELASTIC_STIFFNESS = 4.0e8
"""Elastic stiffness of the car-body end at the coupler mounting base, N/m (estimate:
4000 kN reached in 10 mm)."""
CAR_BODY_PLASTIC_ONSET = 4.0e6
"""Load at which the underframe starts to deform plastically, N (reference study)."""
CAR_BODY_HARDENING = 0.1
"""Plastic stroke from onset to the maximum load, m (estimate, REFERENCE_STUDY.md)."""
FRONT_END_MAX = 8.246e6
"""Maximum load of an intermediate car's front end, N (reference study)."""
REAR_END_MAX = 7.643e6
"""Maximum load of its rear end (weaker: a hole in the underframe floor), N (reference study)."""
REAR_RIGHT_STRENGTH = (2 * REAR_END_MAX - FRONT_END_MAX - CAR_BODY_PLASTIC_ONSET) / (
    FRONT_END_MAX - CAR_BODY_PLASTIC_ONSET
)
"""Strength of the rear end's right half past its plastic onset (0.716, ``Sides.weakens =
"hardening"``): the rear end is the front end's structure with the hole weakening its right
side, so that the two halves together carry REAR_END_MAX (reference study: the rear end
deflects toward the hole). The hole lowers the crippling load, not the first yield: the
study's car body, weak rear end included, starts to deform plastically at roughly
CAR_BODY_PLASTIC_ONSET, the load it chose for Model 4 as the one that keeps the car body
elastic. (Scaling the half's whole curve by 0.854 instead would make the rear end yield at
3416 kN.)"""


def car_body_end(max_load: float) -> PiecewiseLinear:
    """Car-body end structure: elastic to the plastic onset, hardening to ``max_load`` over
    CAR_BODY_HARDENING, then a plateau; elastic unloading to the plastic set."""
    d_e = CAR_BODY_PLASTIC_ONSET / CAR_BODY_ELASTIC_STIFFNESS
    return PiecewiseLinear(
        points=[
            (0.0, 0.0),
            (d_e, CAR_BODY_PLASTIC_ONSET),
            (d_e + CAR_BODY_HARDENING, max_load),
            (d_e + CAR_BODY_HARDENING + 1.0, max_load),
        ],
        unloading=StiffnessUnloading(stiffness=CAR_BODY_ELASTIC_STIFFNESS),
    )


def reference_coupler(buckling_force: float | None = 4.994e6) -> StagedCoupler:
    """The study's coupler: Fct = 1500 kN, k3 = 41.614 kN/mm, Fmax = 4994 kN (Model 3,
    the design buckling load) or None (Model 2, three-stage); buffer and strokes are the
    REFERENCE_STUDY.md estimates (StagedCoupler defaults)."""
    return StagedCoupler(buckling_force=buckling_force)


ABSORBER_Y, ABSORBER_Z = 0.6, 1.0
"""Lateral position (±) and height of the two honeycomb absorbers, m (estimate: either side
of the coupler, at its height)."""
ANTI_CLIMBER_Y, ANTI_CLIMBER_Z = 0.5, 1.2
"""Lateral position (±) and height of the two anti-climbers, m (estimate: at floor level)."""


def honeycomb_absorbers() -> list[Device]:
    """Two honeycomb absorbers, 2100 kN together, 385 mm stroke (reference study)."""
    law = Crush(plateau_force=1.05e6, stroke=0.385)
    return [
        Device(name=f"absorber_{s}", law=law, y=y, z=ABSORBER_Z) for s, y in (("L", ABSORBER_Y), ("R", -ABSORBER_Y))
    ]


def anti_climbers() -> list[Device]:
    """Two anti-climbers, 900 kN together, 335 mm stroke (reference study)."""
    law = Crush(plateau_force=0.45e6, stroke=0.335)
    return [
        Device(name=f"anti_climber_{s}", law=law, y=y, z=ANTI_CLIMBER_Z)
        for s, y in (("L", ANTI_CLIMBER_Y), ("R", -ANTI_CLIMBER_Y))
    ]


END_GAP = 0.6
"""Free gap before neighbouring car bodies meet, m (estimate: beyond the coupler's
maximum stroke plus its stage-3 travel to the buckling load, 0.475 + 0.084 m)."""


def reference_train(buckling_force: float | None = 4.994e6) -> Train:
    """The study's 8-car EMU (M1 leads) with front absorbers and anti-climbers."""
    cars = [
        Car(
            name=n,
            mass=CAR_MASS,
            front_structure=car_body_end(FRONT_END_MAX),
            rear_structure=car_body_end(FRONT_END_MAX),
            rear_sides=Sides(left=1.0, right=REAR_RIGHT_STRENGTH, weakens="hardening"),
        )
        for n in CAR_NAMES
    ]
    itf = Interface(
        coupler=Coupler(law=reference_coupler(buckling_force), mass=400.0),
        end_gap=END_GAP,
        end_contact=car_body_end(REAR_END_MAX),
    )
    return Train.uniform(cars, itf, front=[*honeycomb_absorbers(), *anti_climbers()])


UNTIL_OVER = CollisionEnd(stop=True)
"""A run that ends when the collision is over (its end_time the cap), so that its
acceptance is a verdict."""

UNTIL_OVER_CAP = 3.0
"""The longest such a run may go on, s."""


def reference_1d() -> Scenario:
    """The reference study's 8-car EMU at 25 km/h into a rigid wall carrying the same
    front devices, four-stage couplers at 4994 kN; longitudinal model, for the study's
    0.6 s (``until_over`` runs it until the collision is over)."""
    return Scenario(
        name="reference-1d",
        speed=REFERENCE_SPEED,
        train=reference_train(4.994e6),
        obstacle=RigidWall(devices=[*honeycomb_absorbers(), *anti_climbers()]),
        end_time=0.6,
    )


def until_over(s: Scenario) -> Scenario:
    """``s`` run until its collision is over (``collision_end.stop``), for at most
    ``UNTIL_OVER_CAP`` or its own end_time, whichever is longer."""
    return s.replace(
        end_time=max(s.end_time, UNTIL_OVER_CAP),
        collision_end=s.collision_end.model_copy(update={"stop": True}),
    )


def reference_3d() -> Scenario:
    """The reference study's train in the multibody model: Model 3 couplers (four-stage at
    4994 kN), every rear end weaker on its right side, into the rigid wall at 25 km/h, for
    the study's 0.6 s."""
    return reference_1d().replace(name="reference-3d", model="multibody", end_time=0.6, collision_end=CollisionEnd())


# --- exact-oracle cases ----------------------------------------------------------------
ORACLE_STIFFNESS = 1e11
"""Elastic stiffness of the oracle cases' rigid–plastic elements, N/m. The oracles are
rigid–plastic; a finite stiffness k delays each element's yield by the time its elastic
deflection F/k takes to build up, during which the cars ahead decelerate harder. At
1e9 N/m that costs 3.8 % of the front crush of `front-3000`, at 1e11 N/m 0.4 %."""
ORACLE_DAMPING = 5e7
"""Damping of their elastic part, N·s/m: half the critical 2·√(k·m) for k = 1e11 N/m and
m = 25 t, so that stress waves die out as the rigid–plastic model assumes (damping acts
only while an element does not crush)."""


def _rigid_plastic(
    force: float, stroke: float = 50.0, stiffness: float = ORACLE_STIFFNESS, damping: float = ORACLE_DAMPING
) -> Crush:
    """A stiff, damped rigid–plastic element: plateau ``force`` over ``stroke``, then a
    hard stop of the same stiffness that unloads ten times stiffer, so that it keeps 90 %
    of what it takes when first struck (the oracle's locking is perfectly inelastic; a
    re-contact below the largest crush is elastic on the unloading line, less what the
    damping takes)."""
    return Crush(
        plateau_force=force,
        stroke=stroke,
        initial_stiffness=stiffness,
        densification_stiffness=stiffness,
        unloading_stiffness=10 * stiffness,
        damping=damping,
    )


def single_absorber(mass: float = 50_000.0, speed: float = 25 * KMH, force: float = 1.5e6) -> Scenario:
    """One mass on a constant-force absorber against a wall: crush m·v²/(2F), stop time m·v/F."""
    return Scenario(
        name="single-absorber",
        speed=speed,
        train=Train(
            cars=[Car(name="M1", mass=mass)], front=[Device(name="absorber", law=_rigid_plastic(force, damping=0.0))]
        ),
        end_time=1.2 * mass * speed / force,
        output_interval=1e-4,
    )


def spring_wall(mass: float = 50_000.0, speed: float = 25 * KMH, stiffness: float = 5e7) -> Scenario:
    """One mass on a linear, compression-only spring against a wall: peak force v·√(k·m),
    contact time π·√(m/k)."""
    spring = PiecewiseLinear(points=[(-1.0, 0.0), (0.0, 0.0), (1.0, stiffness)])
    t_contact = 3.141592653589793 * (mass / stiffness) ** 0.5
    return Scenario(
        name="spring-wall",
        speed=speed,
        train=Train(cars=[Car(name="M1", mass=mass)], front=[Device(name="spring", law=spring)]),
        end_time=1.5 * t_contact,
        output_interval=t_contact / 2000,
        dt=t_contact / 4000,
    )


def uniform_chain(
    n_cars: int = 8,
    mass: float = 50_000.0,
    speed: float = 25 * KMH,
    front_force: float = 1.5e6,
    coupler_force: float = 1.5e6,
    stroke: float = 50.0,
    end_time: float = 2.0,
    name: str = "equal-strength",
) -> Scenario:
    """N equal cars into a wall with rigid–plastic interfaces (a crush front of
    ``front_force`` and couplers of ``coupler_force``, each over ``stroke`` then a stiff
    stop)."""
    cars = [Car(name=f"M{i + 1}", mass=mass) for i in range(n_cars)]
    itf = Interface(coupler=Coupler(law=_rigid_plastic(coupler_force, stroke), mass=0.0))
    return Scenario(
        name=name,
        speed=speed,
        train=Train.uniform(cars, itf, front=[Device(name="front", law=_rigid_plastic(front_force, stroke))]),
        end_time=end_time,
        output_interval=1e-3,
    )


def front_3000() -> Scenario:
    """8 × 50 t at 25 km/h, front 3000 kN, couplers 1500 kN, unlimited stroke."""
    return uniform_chain(front_force=3.0e6, coupler_force=1.5e6, end_time=2.0, name="front-3000")


def stroke_limited() -> Scenario:
    """8 × 50 t at 25 km/h, front and every coupler 1500 kN over 0.5 m, then a stiff stop."""
    return uniform_chain(front_force=1.5e6, coupler_force=1.5e6, stroke=0.5, end_time=3.0, name="stroke-limited")


def train_to_train(speed: float = 25 * KMH) -> Scenario:
    """An 8-car train at v into an identical, standing, unbraked train (rigid–plastic
    interfaces, front crush on both)."""
    base = uniform_chain(front_force=3.0e6, coupler_force=1.5e6, stroke=50.0)
    return Scenario(
        name="train-to-train",
        speed=speed,
        train=base.train,
        obstacle=TrainObstacle(train=base.train, speed=0.0),
        end_time=1.5,
        output_interval=1e-3,
    )


def wagon_with_buffers(speed: float = 25 * KMH) -> Scenario:
    """The reference train into an 80 t free wagon with side buffers (rigid–plastic
    buffers: an example of the free-mass obstacle)."""
    return Scenario(
        name="wagon",
        speed=speed,
        train=reference_train(),
        obstacle=FreeMass(
            name="wagon", mass=80_000.0, devices=[Device(name="buffers", law=_rigid_plastic(1.0e6, 0.2, 2e8))]
        ),
        end_time=0.6,
    )


# --- buffer-and-screw stock: a locomotive and wagons (docs/buffers.md) ---------------------
BUFFER_ENERGY = {"A": 30e3, "B": 50e3, "C": 70e3}
"""Least energy a 105 mm side buffer of each EN 15551 category absorbs, J (EN 15551; UIC 526-1)."""
SHUNTING_SPEED = 7 * KMH
"""The loco-and-wagons presets' impact speed, m/s (a shunting impact; an estimate, not a standard's)."""
LOCO_MASS = 84_000.0
"""A four-axle electric locomotive, kg (Bo'Bo', 21 t axle load)."""
WAGON_MASS = 80_000.0
"""A loaded four-axle wagon, kg (EN 15227's reference wagon is 80 t too)."""


def side_buffer(category: str = "A") -> SideBuffer:
    """An EN 15551 side buffer of ``category`` ("A", "B" or "C"): 105 mm stroke and the
    category's energy (``BUFFER_ENERGY``, from the standard); the preload, end force,
    dissipated share and solid stiffness are the law's documented estimates."""
    if category not in BUFFER_ENERGY:
        raise ScenarioError(
            f"category = {category!r}: expected one of {', '.join(BUFFER_ENERGY)}",
            [{"field": "category", "value": category, "expected": list(BUFFER_ENERGY)}],
        )
    return SideBuffer(stroke=0.105, energy=BUFFER_ENERGY[category])


def buffer_pair(law: AxialLaw) -> list[Device]:
    """A car end's two side buffers: 1.75 m apart, 1.06 m above the rail (UIC)."""
    return [
        Device(name=side, law=law, y=sign * SIDE_BUFFER_Y, z=SIDE_BUFFER_Z)
        for side, sign in (("left", 1.0), ("right", -1.0))
    ]


LOCO_VEHICLE: dict[str, Any] = {
    "car_length": 19.0,
    "bogie_spacing": 10.4,
    "wheelbase": 2.6,
    "body_iyy": 1.9e6,
    "body_izz": 1.9e6,
    "bogie": {"mass": 12_000.0, "ixx": 8_000.0, "iyy": 12_000.0, "izz": 18_000.0},
}
"""The locomotive's own running gear and body: a Bo'Bo' about 19 m over buffers, bogie
centres 10.4 m apart, 2.6 m bogie wheelbase, motor bogies of 12 t (estimates typical of a
four-axle electric locomotive; suspension: the scenario's)."""
WAGON_VEHICLE: dict[str, Any] = {
    "car_length": 19.7,
    "bogie_spacing": 14.2,
    "wheelbase": 1.8,
    "body_ixx": 1.2e5,
    "body_iyy": 2.3e6,
    "body_izz": 2.3e6,
    "bogie": {"mass": 4_700.0, "ixx": 2_500.0, "iyy": 1_800.0, "izz": 3_100.0},
}
"""A loaded four-axle bogie wagon's: about 19.7 m over buffers, bogie centres 14.2 m apart on
Y25-type bogies (1.8 m wheelbase, 4.7 t), its body's inertias those of a uniform 70 t box of
that length (estimates; suspension: the scenario's)."""


def loco_and_wagons(n_wagons: int = 10, pretension: float = 0.0, slack: float = 0.0) -> Train:
    """A locomotive (category C buffers) and ``n_wagons`` wagons (category A), each car with
    its own running gear (``LOCO_VEHICLE``, ``WAGON_VEHICLE``), each pair of cars joined by
    a screw coupling with ``pretension`` (N) or ``slack`` (m)."""
    buffers = {"L": buffer_pair(side_buffer("C")), "W": buffer_pair(side_buffer("A"))}
    cars = [Car(name="L1", mass=LOCO_MASS, front_buffers=buffers["L"], rear_buffers=buffers["L"], vehicle=LOCO_VEHICLE)]
    cars += [
        Car(
            name=f"W{i + 1}",
            mass=WAGON_MASS,
            front_buffers=buffers["W"],
            rear_buffers=buffers["W"],
            vehicle=WAGON_VEHICLE,
        )
        for i in range(n_wagons)
    ]
    screw = Coupler(law=ScrewCoupling(pretension=pretension, slack=slack), mass=60.0)
    return Train(cars=cars, interfaces=[Interface(coupler=screw)] * n_wagons)


def loco_wagons(model: str = "longitudinal") -> Scenario:
    """A locomotive pushing ten wagons at 7 km/h into ten standing, unbraked wagons:
    a shunting impact on buffers and screw couplings (docs/buffers.md)."""
    # The standing wagons, hand-tight (no pretension, no slack); the engines name them B.W1, ….
    hauled = loco_and_wagons()
    standing = Train(cars=hauled.cars[1:], interfaces=hauled.interfaces[1:])
    return Scenario(
        name="loco-wagons" + ("-3d" if model == "multibody" else ""),
        model=model,
        speed=SHUNTING_SPEED,
        train=loco_and_wagons(pretension=50e3),
        obstacle=TrainObstacle(train=standing),
        # The screw couplings' hooks at the buffers' height.
        vehicle=Vehicle(coupler_height=SIDE_BUFFER_Z),
        end_time=2.0,
        collision_end=CollisionEnd(stop=True),
    )


# --- inspired by EN 15227 ------------------------------------------------------------------
EN_SPEED_1_2 = 36 * KMH
"""Impact speed of EN 15227 scenarios 1 and 2, m/s."""
EN_SPEED_3 = 110 * KMH
"""Impact speed of EN 15227 scenario 3 (level crossing), m/s."""
EN_OFFSET = 0.04
"""Vertical offset between the colliding units' interfaces in scenario 1, m."""
SIDE_BUFFER_Y, SIDE_BUFFER_Z = 0.875, 1.06
"""Half-spacing and height of a wagon's side buffers, m (UIC: 1.75 m apart, 1.06 m high)."""


def b1(buckling_force: float = 4.994e6, speed: float = 25 * KMH, dt: float = 1e-5) -> Scenario:
    """Benchmark B1 exactly as its spec states it (``benches/b1/README.md``): 8 × 45 t cars,
    compression-only couplers (buffer 0–60 mm to 1000 kN, a 1 mm ramp to 1500 kN, the tube
    to 560 mm, then 41.614 kN/mm to the buckling force), unloading and reloading at
    100 kN/mm from the largest deflection, a 50 kN·s/m damper acting only in contact; a wall
    absorber (2100 kN after 1 mm, 385 mm stroke, then 100 kN/mm); 0.6 s at dt = 1e-5 s.
    The coupler peaks are per step whatever the output interval (1 ms here)."""
    tube_end = 0.56
    x3 = tube_end + (buckling_force - 1.5e6) / 41.614e6
    coupler = PiecewiseLinear(
        points=[
            (0.0, 0.0),
            (0.06, 1.0e6),
            (0.061, 1.5e6),
            (tube_end, 1.5e6),
            (x3, buckling_force),
            (x3 + 5.0, buckling_force),  # the cap has no end in the spec
        ],
        unloading=StiffnessUnloading(stiffness=1.0e8),
        damping=5.0e4,
    )
    wall = PiecewiseLinear(
        points=[(0.0, 0.0), (0.001, 2.1e6), (0.385, 2.1e6), (1.385, 2.1e6 + 1.0e8)],
        unloading=StiffnessUnloading(stiffness=1.0e8),
    )
    cars = [Car(name=f"car{i + 1}", mass=45_000.0) for i in range(8)]
    return Scenario(
        name="b1",
        speed=speed,
        train=Train.uniform(
            cars, Interface(coupler=Coupler(law=coupler, mass=0.0)), front=[Device(name="absorber", law=wall)]
        ),
        end_time=0.6,
        dt=dt,
        output_interval=1e-3,
    )


def _until_over(model: str, study_time: float) -> dict[str, Any]:
    """A 1D EN 15227 run ends when the collision is over (at most 3 s), so that its
    acceptance is a verdict; a 3D one runs its ``study_time`` (s), as long as it costs."""
    if model == "longitudinal":
        return {"end_time": UNTIL_OVER_CAP, "collision_end": UNTIL_OVER}
    return {"end_time": study_time}


def en15227_1(model: str = "longitudinal") -> Scenario:
    """Inspired by EN 15227 scenario 1: the reference train at 36 km/h into an identical,
    standing, unbraked unit whose interfaces sit 40 mm higher (the offset acts in the
    multibody model). Acceptance: mean deceleration ≤ 5 g per car, wheel lift ≤ 75 % of the
    flange height, no crush beyond the car ends' crush zone."""
    train = reference_train(4.994e6)
    return Scenario(
        name=f"en15227-1{'-3d' if model == 'multibody' else ''}",
        model=model,
        speed=EN_SPEED_1_2,
        train=train,
        obstacle=TrainObstacle(train=train, speed=0.0, vertical_offset=EN_OFFSET),
        **_until_over(model, 0.6),
    )


WAGON_BUFFER_FACE = Face(half_width=0.225, half_height=0.17)
"""A wagon buffer head's face, m: 450 mm wide, 340 mm high (estimate: UIC 527-1's
rectangular heads are of this order; EN 15551's minimum head size is a calculation not
reproduced here)."""
ABSORBER_FACE = Face(half_width=0.2, half_height=0.2)
"""The faceplate of a front honeycomb absorber, m: 400 mm square (estimate)."""
ANTI_CLIMBER_FACE = Face(half_width=0.25, half_height=0.1)
"""A ribbed anti-climber plate, m: 500 mm wide, 200 mm high (estimate)."""


def faced_front() -> list[Device]:
    """The reference train's front devices with their faces (``ABSORBER_FACE``,
    ``ANTI_CLIMBER_FACE``), to meet another train's faced devices head to head."""
    return [
        *(d.replace(face=ABSORBER_FACE) for d in honeycomb_absorbers()),
        *(d.replace(face=ANTI_CLIMBER_FACE) for d in anti_climbers()),
    ]


def reference_wagon(category: str = "A") -> Train:
    """EN 15227 scenario 2's obstacle as railcrash builds it (``docs/en15227.md``): an 80 t
    four-axle bogie wagon (``WAGON_VEHICLE``: a body that pitches, yaws, lifts and rolls on
    its own bogies) with two EN 15551 side buffers of ``category`` on its struck end, 1.75 m
    apart and 1.06 m above the rail (UIC), their heads' faces ``WAGON_BUFFER_FACE``. Not the
    standard's own wagon definition, which was not available: its data are sourced
    components and marked estimates."""
    buffers = [d.replace(face=WAGON_BUFFER_FACE) for d in buffer_pair(side_buffer(category))]
    return Train(cars=[Car(name="wagon", mass=WAGON_MASS, front_buffers=buffers, vehicle=WAGON_VEHICLE)])


def en15227_2(model: str = "longitudinal") -> Scenario:
    """Inspired by EN 15227 scenario 2: the reference train at 36 km/h into a standing,
    unbraked 80 t wagon with side buffers (``reference_wagon``). In the multibody model each
    buffer head meets the train's absorber and anti-climber faces it overlaps, at their
    real positions and heights, and may slide over them (override is judged); in the
    longitudinal model the two stacks meet in series."""
    train = reference_train(4.994e6).replace(front=faced_front())
    return Scenario(
        name=f"en15227-2{'-3d' if model == 'multibody' else ''}",
        model=model,
        speed=EN_SPEED_1_2,
        train=train,
        obstacle=TrainObstacle(train=reference_wagon(), speed=0.0),
        **_until_over(model, 0.6),
    )


def en15227_3(model: str = "longitudinal") -> Scenario:
    """Inspired by EN 15227 scenario 3: the reference train at 110 km/h into a 15 t
    deformable obstacle at a level crossing (crushing at 0.5 MN over 1.5 m, then stiff: an
    estimate of a lorry's load), with the 7.5 g deceleration limit of that scenario."""
    from .vehicle import Acceptance

    return Scenario(
        name=f"en15227-3{'-3d' if model == 'multibody' else ''}",
        model=model,
        speed=EN_SPEED_3,
        train=reference_train(4.994e6),
        obstacle=FreeMass(
            name="obstacle",
            mass=15_000.0,
            devices=[Device(name="body", law=Crush(plateau_force=0.5e6, stroke=1.5), z=1.2)],
        ),
        **_until_over(model, 0.4),
        acceptance=Acceptance(max_mean_deceleration=7.5 * 9.80665),
    )


# --- the study's four coupler models ------------------------------------------------------
STUDY_ONSETS = {
    "M2-M3": (3947.8e3, 0.79, 0.0),
    "M1-M2": (3802.9e3, 1.71, 1.4),
    "M3-M4": (3791.1e3, 1.80, 0.0),
    "M4-M5": (3365.7e3, 1.84, 0.0),
}
"""The refined coupler's buckling onsets per interface: load (N), pitch and yaw (deg; yaw
given for M1–M2 only) (reference study)."""
STUDY_BUCKLING_POINTS = [(math.hypot(math.radians(p), math.radians(y)), f) for f, p, y in STUDY_ONSETS.values()]
"""The refined coupler's actual buckling loads against its angle at onset (pitch, and yaw
where given: M1–M2's 1.71° and 1.4° combine), N (reference study)."""
DRAWBAR_PLASTIC_MOMENT = 3.5e5
"""Plastic moment of the drawbar, N·m (estimate: a solid 141 mm square steel section, 0.02 m²,
at 500 MPa: Z = b³/4)."""
DRAWBAR_SQUASH_LOAD = 10.0e6
"""Squash load of that section, N (0.02 m² at 500 MPa)."""


def buckling_coupler():
    """Model 1's coupler: a drawbar whose buckling load comes out of its plastic hinge and
    eccentricity, calibrated to carry the design 4994 kN straight and to follow the study's
    buckling loads against angle."""
    from .laws import fit_buckling

    return fit_buckling(4.994e6, STUDY_BUCKLING_POINTS, DRAWBAR_PLASTIC_MOMENT, DRAWBAR_SQUASH_LOAD)


CALIBRATED = {
    "vehicle.pitch_hinge.spring[1][1]": 1718000.0,
    "vehicle.yaw_hinge.spring[1][1]": 926300.0,
    "interfaces.end_gap": 0.7496,
    "vehicle.face_friction": 0.4653,
}
"""The unknowns no component data gives, calibrated by ``railcrash calibrate --draws 32``
(``railcrash.calibrate.calibrate(draws=32)``: 163 evaluations, 10,432 runs, 9 min on a
busy 2-core machine). First the pitch joints' spring, 1.72 MN·m/rad, on Model 1's coupler
pitch at buckling onset (the study's refined coupler: its onsets at M1–M2, M2–M3, M3–M4
come at 1.30, 1.86, 1.07° and 4.00, 3.67, 4.16 MN against the study's 1.71, 0.79, 1.80°
and 3.80, 3.95, 3.79 MN; M4–M5 reaches no onset, against 1.84° at 3.37 MN). Then, with it
held, the three lateral unknowns on the study's Models 3 and 4 (train-level), by
differential evolution over their cited ranges, every target a statistic of 32 imperfect
trains per model (docs/imperfections.md): the coupler joints' yaw spring, 0.926 MN·m/rad
(an elastomer draft gear's conical stiffness is of order 0.1–1 MN·m/rad), the gap at which
neighbouring car bodies meet, 0.750 m, and the friction of their faces, 0.465 (dry steel).
Over the draws Model 3 derails in 32 and buckles in a sawtooth in 32; Model 4 derails in
none, but buckles in a sawtooth in 8 of 32 (the study: none; the verdict's 50 mm threshold
sits on the study's own 50.74 mm for M2). M2's lateral buckling: Model 3 median 474 mm
(5–95 % 310–491 against the study's 651 mm), Model 4 78 mm (15–190 against 51 mm, inside);
its wheelsets: Model 3 95 mm (48–114 against 362 mm), Model 4 9.1 mm (8.0–9.8 against
10.4 mm). The derailment targets hold for a yaw spring of 0.79–1.06 MN·m/rad, an end gap of
0.723–0.763 m and any face friction in its range (the others at their values). Models 1
(its lateral results) and 2 were not used. The fit ran with one step for all; the numbers
above are re-measured at the two-rate step the study models now take (``STUDY_STEP``),
whose paired ensemble agrees with one step for all (docs/performance.md). Run again at that
step (85 s on 2 cores) the fit finds the same three lateral values to four digits; its
pitch fit stops at 1.822 MN·m/rad, whose objective (5.093) is above the calibrated
1.718's there (5.078): the pitch objective is flat, 5.08–5.16 over 1.6–2.0 MN·m/rad, so
the values stand."""


def reference_model(n: int, calibrated: bool = True) -> Scenario:
    """The study's Model n in the multibody model: 1, a coupler that buckles by its own
    geometry (three-stage law capped by a calibrated drawbar hinge); 2, the three-stage
    law; 3, four-stage at 4994 kN; 4, four-stage at 4000 kN. ``calibrated``: with the
    joint springs, end gap and face friction of ``CALIBRATED``; otherwise the estimates of
    ``railcrash.vehicle`` and ``END_GAP``."""
    from .sweep import with_values

    s = _reference_model(n)
    if not calibrated:
        return s.replace(name=f"reference-model-{n}-estimates")
    return with_values(s, CALIBRATED)


STUDY_STEP = 7e-4
"""The study models' step, s: two-rate stepping (``Subcycling``), the leading car's front
base and the interface plate taking substeps inside it, with the other mounting bases'
mass and inertia scaled up to it (0.033 % of the train's mass). It costs 0.44× the
instructions of one step for all; the study's paired ensemble agrees with one step for all
in all four models (docs/performance.md). Past 7e-4 s the wheelsets' own step joins in and
the agreement fails."""


def study_stepping(s: Scenario) -> Scenario:
    """``s`` stepped as the study models are (``STUDY_STEP``): its leading car's front base
    and anything as light take substeps; every other car's bases are mass-scaled up to the
    step (over ``dt_safety``, so that they clear it with the estimate's margin)."""
    cars = [c.name for c in s.train.cars]
    return s.replace(
        subcycling=Subcycling(target_dt=STUDY_STEP),
        mass_scaling=MassScaling(
            target_dt=float(f"{STUDY_STEP / s.dt_safety:.2g}"),
            rotation_only=False,
            bodies=[f"{cars[0]}.rear_base", *(f"{c}.*_base" for c in cars[1:])],
        ),
    )


def _reference_model(n: int) -> Scenario:
    base = study_stepping(reference_3d())
    fmax = {1: None, 2: None, 3: 4.994e6, 4: 4.0e6}[n]
    itfs = []
    for itf in base.train.interfaces:
        c = itf.coupler.replace(law=itf.coupler.law.replace(buckling_force=fmax))
        if n == 1:
            c = c.replace(buckling=buckling_coupler())
        itfs.append(itf.replace(coupler=c))
    return base.replace(name=f"reference-model-{n}", train=base.train.replace(interfaces=itfs))


PRESETS: dict[str, tuple[str, Callable[[], Scenario]]] = {
    "reference-1d": (
        "the reference study's 8-car EMU at 25 km/h into a rigid wall, four-stage couplers at 4994 kN",
        reference_1d,
    ),
    "reference-3d": (
        "the same train in the multibody model: bogies, wheel–rail contact, 3D couplers, weak rear ends",
        reference_3d,
    ),
    "b1": (
        "benchmark B1 as its spec states it: 8 cars, compression-only couplers, 1 mm ramps, "
        "a contact damper, dt = 1e-5 s",
        b1,
    ),
    "reference-model-1": (
        "study Model 1: a coupler whose buckling load falls as it turns (3D, calibrated joints, gap and face friction)",
        lambda: reference_model(1),
    ),
    "reference-model-2": (
        "study Model 2: three-stage coupler law (3D, calibrated joints, gap and face friction)",
        lambda: reference_model(2),
    ),
    "reference-model-3": (
        "study Model 3: four-stage law at the design buckling load 4994 kN (3D, calibrated joints, gap and face friction)",
        lambda: reference_model(3),
    ),
    "reference-model-4": (
        "study Model 4: four-stage law at the car body's plastic onset, 4000 kN (3D, calibrated joints, gap and face friction)",
        lambda: reference_model(4),
    ),
    **{
        f"reference-model-{n}-estimates": (
            f"study Model {n} at the estimates, before the calibration (3D)",
            functools.partial(reference_model, n, calibrated=False),
        )
        for n in (1, 2, 3, 4)
    },
    "single-absorber": ("one 50 t mass on a 1500 kN constant-force absorber (oracle: m·v²/2F)", single_absorber),
    "spring-wall": ("one 50 t mass on a linear spring against a wall (oracle: v·√(km), π·√(m/k))", spring_wall),
    "equal-strength": (
        "8 × 50 t, every interface 1500 kN rigid–plastic (oracle: only the front crushes)",
        uniform_chain,
    ),
    "front-3000": ("8 × 50 t, front 3000 kN, couplers 1500 kN, unlimited stroke (oracle: 25 % / 75 %)", front_3000),
    "stroke-limited": (
        "8 × 50 t, front and couplers 1500 kN over 0.5 m then a stop (oracle: sequential locking)",
        stroke_limited,
    ),
    "train-to-train": (
        "8-car train at 25 km/h into an identical standing unbraked train (oracle: v/2, ¼·M·v²)",
        train_to_train,
    ),
    "wagon": ("the reference train at 25 km/h into a free 80 t wagon with buffers", wagon_with_buffers),
    "loco-wagons": (
        "a locomotive and 10 wagons at 7 km/h into 10 standing wagons: EN 15551 buffers, screw couplings (1D)",
        loco_wagons,
    ),
    "loco-wagons-3d": ("the loco-wagons shunting impact in the multibody model", lambda: loco_wagons("multibody")),
    "en15227-1": ("inspired by EN 15227 scenario 1: identical standing unit at 36 km/h (1D)", en15227_1),
    "en15227-2": (
        "inspired by EN 15227 scenario 2: a standing 80 t wagon with side buffers at 36 km/h (1D)",
        en15227_2,
    ),
    "en15227-3": ("inspired by EN 15227 scenario 3: 15 t deformable obstacle at 110 km/h (1D)", en15227_3),
    "en15227-1-3d": (
        "EN 15227 scenario 1 in the multibody model, 40 mm interface offset",
        lambda: en15227_1("multibody"),
    ),
    "en15227-2-3d": (
        "EN 15227 scenario 2 in the multibody model: the wagon's buffer heads meet the train's faces, override judged",
        lambda: en15227_2("multibody"),
    ),
    "en15227-3-3d": ("EN 15227 scenario 3 in the multibody model", lambda: en15227_3("multibody")),
}


def names() -> list[str]:
    return list(PRESETS)


def get(name: str) -> Scenario:
    """The preset called ``name``; an unknown name is a ScenarioError suggesting the
    closest one."""
    if name not in PRESETS:
        # Only the name is looked up here: a KeyError inside a preset's builder is a bug
        # to see, not an "unknown preset".
        import difflib

        close = difflib.get_close_matches(name, PRESETS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ScenarioError(
            f"preset = {name!r}: expected one of {', '.join(PRESETS)}{hint}",
            [{"field": "preset", "value": name, "expected": list(PRESETS)}],
        )
    return PRESETS[name][1]()
