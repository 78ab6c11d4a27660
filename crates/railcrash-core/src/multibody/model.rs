//! The immutable multibody model, built from a `Scenario` and its `vehicle` data.
//!
//! Every car is laid out in its loaded, static pose: the suspensions carry their share of
//! the weight as preload, so a train at rest starts in equilibrium. Elements are built on
//! the perfect geometry; imperfections then move whole cars rigidly.

use nalgebra::{UnitQuaternion, Vector3};

use crate::clock::Clock;
use crate::driver::Units;
use crate::error::{non_negative, positive, Error, Result};
use crate::laws::{AxialLaw, SpringDamper};
use crate::reach::Reach;
use crate::scenario::{self as spec, Obstacle, Scenario, Vehicle};
use serde::Serialize;

use super::elements::{
    Axial, AxialKind, Body, Brake, Bushing, Coupler, FaceGate, Motion, SOLID_FRACTION, V3,
};
use super::wheel::Wheel;

pub use crate::GRAVITY;

/// Stiffness of a car end that has no end structure (rigid), N/m per side.
const RIGID_END: f64 = 1e9;

/// A device head in its guide (`Builder::face_to_face`): lateral and vertical stiffness,
/// N/m, and tilt stiffness, N·m/rad, of a plunger in its housing or a crash box's
/// faceplate on its tube (estimates: 0.2 mm under a 40 kN side load; 5 mrad under a
/// 1 MN push 0.1 m off its axis). Their damping is 20 % of critical on the head.
const GUIDE_STIFFNESS: f64 = 2e8;
const GUIDE_TILT_STIFFNESS: f64 = 2e7;
const GUIDE_DAMPING_RATIO: f64 = 0.2;
/// Stiffness of two faces in contact, N/m: the heads' and faceplates' own compliance
/// (estimate: 4 mm under 2 MN), below a rigid end's so the light heads keep the step.
const FACE_STIFFNESS: f64 = 5e8;
/// Deepest closure at which two faces that are apart engage, m: a head that has passed
/// over the other's face does not snap back onto it (`FaceGate`).
const FACE_ENGAGE_DEPTH: f64 = 0.05;

/// Two-rate stepping as built (`scenario::Subcycling`, `run::open`).
#[derive(Clone, Debug, PartialEq)]
pub struct Subcycled {
    /// Substeps per step, and their length, s.
    pub substeps: usize,
    pub dt: f64,
    /// The longest substep the fast bodies allow (with `dt_safety`), s.
    pub fast_dt: f64,
    /// The bodies that take substeps, and the slow bodies the fast elements also act on,
    /// whose motion the substeps interpolate across the step.
    pub fast: Vec<usize>,
    pub boundary: Vec<usize>,
    /// Per body: whether it takes substeps.
    pub is_fast: Vec<bool>,
    /// The elements that act on a fast body (evaluated at every substep), and the rest
    /// (once a step).
    pub fast_elements: ElementSet,
    pub slow_elements: ElementSet,
}

/// Some of a model's force elements, by index, each kind in ascending order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ElementSet {
    pub bushings: Vec<usize>,
    pub axials: Vec<usize>,
    pub couplers: Vec<usize>,
    pub wheels: Vec<usize>,
}

/// Where each car's parts are.
#[derive(Clone, Debug, PartialEq)]
pub struct CarParts {
    pub name: String,
    pub body: usize,
    /// Its bogies (none for a two-axle car) and wheelsets, front first.
    pub bogies: Vec<usize>,
    pub wheelsets: Vec<usize>,
    /// Front and rear coupler mounting bases.
    pub bases: [usize; 2],
    /// Axial elements: front left, front right, rear left, rear right.
    pub crush: [usize; 4],
    /// Bushings tying the front and rear bases to the body.
    pub ties: [usize; 2],
    /// Its body's length, m (`vehicle.car_length`): its two ends together cannot crush
    /// more.
    pub length: f64,
    /// 0: the moving train, 1: the struck train.
    pub unit: usize,
    /// The crushable length of its front and rear ends, m (`Car::crush_zones`).
    pub crush_zones: [f64; 2],
    /// The front devices on its mounting base (axial indices; a leading car's).
    pub devices: Vec<usize>,
    /// The heads guided on its body where front stacks meet face to face (bodies; a
    /// leading car's): they move with it when an imperfection moves the car.
    pub heads: Vec<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct WheelsetInfo {
    pub name: String,
    pub body: usize,
    /// Left and right wheel.
    pub wheels: [usize; 2],
    /// What its axle boxes hang from: its bogie, or a two-axle car's body.
    pub frame: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    pub bodies: Vec<Body>,
    pub x0: Vec<V3>,
    pub q0: Vec<UnitQuaternion<f64>>,
    pub v0: Vec<V3>,
    /// Initial angular velocity, body frame, rad/s.
    pub w0: Vec<V3>,
    pub bushings: Vec<Bushing>,
    pub axials: Vec<Axial>,
    pub couplers: Vec<Coupler>,
    /// The axials' and then the couplers' reach (the checks between samples).
    pub reach: Vec<Reach>,
    /// Neighbouring car bodies, and how far they may close before they overlap beyond
    /// what their ends, devices and gaps can take (the checks between samples).
    pub body_pairs: Vec<BodyPair>,
    pub wheels: Vec<Wheel>,
    pub cars: Vec<CarParts>,
    /// The train's front devices (axial indices), whose summed force the fine stream keeps.
    pub front_devices: Vec<usize>,
    /// The obstacle's devices (axial indices): with the front devices, what meets the
    /// obstacle (`driver::Settling`).
    pub obstacle_devices: Vec<usize>,
    /// Every car's side buffers (axial indices), those on a leading car's front too.
    pub buffers: Vec<usize>,
    /// The colliding units, for when the collision is over (`driver::Settling`).
    pub units: Units,
    /// What mass scaling added (None without it).
    pub mass_scaling: Option<MassScaled>,
    /// Two-rate stepping (`scenario.subcycling`; None: one step for every body).
    pub subcycling: Option<Subcycled>,
    pub wheelsets: Vec<WheelsetInfo>,
    /// The pushed body, the force (N) and its ramp time (s).
    pub push: Option<(usize, f64, f64)>,
    pub brakes: Vec<Brake>,
    pub criteria: spec::Criteria,
    /// The summary's acceptance limits.
    pub acceptance: spec::Acceptance,
    pub clock: Clock,
    /// The run's size, steps × (bodies + force elements): what it costs.
    pub element_steps: f64,
}

/// Two neighbouring car bodies: `ahead` further along +x at the start than `behind`.
/// They may close by `allowed` (m) from their start; past it, while they also overlap
/// sideways (their centres nearer than `width`), they pass through each other, which no
/// element of the model represents: the run ends as `bodies_overlap`.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPair {
    pub ahead: usize,
    pub behind: usize,
    /// Their x-separation at the start, m.
    pub s0: f64,
    pub allowed: f64,
    pub width: f64,
}

/// The length a law describes, m (0: one with no length, a spring or a stop).
fn law_length(law: Option<&AxialLaw>) -> f64 {
    law.and_then(AxialLaw::length).unwrap_or(0.0)
}

/// Each device of a train's front stack (`spec::Train::front_stack`) by its field path:
/// its front devices, then its leading car's front buffers.
fn stack_paths(t: &spec::Train, train: &str) -> Vec<String> {
    let front = (0..t.front.len()).map(|k| format!("{train}.front[{k}]"));
    let buffers = (0..t.cars.first().map_or(0, |c| c.front_buffers.len()))
        .map(|k| format!("{train}.cars[0].front_buffers[{k}]"));
    front.chain(buffers).collect()
}

/// Whether the two front stacks meet face to face (`Builder::face_to_face`): when every
/// device of both has a face and they meet another train, returning it. A stack with
/// faces on only some of its devices is refused, naming the first without; a stack whose
/// devices all have faces meets one with none (or a wall, or a free mass) at a plate.
fn face_to_face<'s>(
    obstacle: &'s Obstacle,
    own: (&[spec::Device], &[String]),
) -> Result<Option<&'s spec::Train>> {
    let (theirs, their_paths, train) = match obstacle {
        Obstacle::Train { train, .. } => (
            train.front_stack(),
            stack_paths(train, "obstacle.train"),
            Some(train),
        ),
        Obstacle::RigidWall { devices } | Obstacle::FreeMass { devices, .. } => (
            devices.clone(),
            (0..devices.len())
                .map(|k| format!("obstacle.devices[{k}]"))
                .collect(),
            None,
        ),
    };
    let mut all_faced = true;
    for (devices, paths) in [own, (&theirs, &their_paths)] {
        let faced = devices.iter().filter(|d| d.face.is_some()).count();
        if faced > 0 && faced < devices.len() {
            let with = devices
                .iter()
                .position(|d| d.face.is_some())
                .expect("one has");
            let without = devices
                .iter()
                .position(|d| d.face.is_none())
                .expect("one has not");
            return Err(Error::invalid(
                format!("{}.face", paths[without]),
                "None",
                format!(
                    "a face, as {} has one: a stack meets face to face only when every \
                     device in it has a face",
                    paths[with]
                ),
            ));
        }
        all_faced &= faced > 0;
    }
    Ok(train.filter(|_| all_faced))
}

/// The longest device of a stack (they act in parallel), with its gap, m.
fn stack_length(devices: &[spec::Device]) -> f64 {
    devices
        .iter()
        .map(|d| d.gap + law_length(Some(&d.law)))
        .fold(0.0, f64::max)
}

/// An axial element to build: between a point on body `a` and one on body `b` (world
/// points at the initial pose), acting along `axis` of `a`'s frame with `sign` (+1: `b`
/// ahead of `a` compresses it), its law scaled by `scale`, free until `gap` has closed, with
/// Coulomb `friction` across its face (0: none).
struct AxialSpec {
    name: String,
    kind: AxialKind,
    a: (usize, V3),
    b: (usize, V3),
    axis: usize,
    sign: f64,
    law: AxialLaw,
    gap: f64,
    scale: f64,
    friction: f64,
    face: Option<FaceGate>,
}

impl AxialSpec {
    /// Along x, compressed by `b` moving ahead of `a`, unscaled, no gap, no friction.
    fn new(name: String, kind: AxialKind, a: (usize, V3), b: (usize, V3), law: AxialLaw) -> Self {
        AxialSpec {
            name,
            kind,
            a,
            b,
            axis: 0,
            sign: 1.0,
            law,
            gap: 0.0,
            scale: 1.0,
            friction: 0.0,
            face: None,
        }
    }
    fn along(self, axis: usize, sign: f64) -> Self {
        AxialSpec { axis, sign, ..self }
    }
    fn scaled(self, scale: f64) -> Self {
        AxialSpec { scale, ..self }
    }
    fn with_gap(self, gap: f64) -> Self {
        AxialSpec { gap, ..self }
    }
    fn with_friction(self, friction: f64) -> Self {
        AxialSpec { friction, ..self }
    }
    fn between_faces(self, face: FaceGate) -> Self {
        AxialSpec {
            face: Some(face),
            ..self
        }
    }
}

/// A car's ends as `Builder::car_ends` made them: the mounting bases, the four end-half
/// crush elements (front left, front right, rear left, rear right) and the two tilt ties.
struct CarEnds {
    bases: [usize; 2],
    crush: [usize; 4],
    ties: [usize; 2],
}

/// What `Builder::obstacle` made: the body the train meets, the second train's bodies
/// (`lo..hi`, still facing +x) and its brakes.
struct ObstacleParts {
    body: usize,
    second: Option<(usize, usize)>,
    brakes: Vec<Brake>,
}

struct Builder<'a> {
    veh: &'a Vehicle,
    bodies: Vec<Body>,
    x0: Vec<V3>,
    v0: Vec<V3>,
    w0: Vec<V3>,
    bushings: Vec<Bushing>,
    axials: Vec<Axial>,
    couplers: Vec<Coupler>,
    wheels: Vec<Wheel>,
    cars: Vec<CarParts>,
    wheelsets: Vec<WheelsetInfo>,
    /// Each car's own vehicle data (`spec::own_vehicles`), in the order cars are built.
    own: &'a [Option<Vehicle>],
    /// The unit the cars being built belong to (0: the moving train, 1: the struck one).
    unit: usize,
    /// The crush zone of an end that gives none, m (`acceptance.crush_zone`).
    crush_zone: f64,
    /// The mass of a facing pair of buffer heads, kg (`buffer_head_mass`).
    head_mass: f64,
    /// The side buffers built so far (axial indices).
    buffers: Vec<usize>,
    /// The bodies mass scaling changed.
    scaled: Vec<usize>,
}

fn inertia(i: &spec::Inertia) -> (f64, V3) {
    (i.mass, V3::new(i.ixx, i.iyy, i.izz))
}

impl<'a> Builder<'a> {
    fn body(
        &mut self,
        name: String,
        mass: f64,
        inertia: V3,
        motion: Motion,
        x: V3,
        v: V3,
    ) -> usize {
        self.bodies.push(Body {
            name,
            mass,
            inertia,
            motion,
        });
        self.x0.push(x);
        self.v0.push(v);
        self.w0.push(V3::zeros());
        self.bodies.len() - 1
    }

    /// Local coordinates of world point `p` in body `b` (all bodies start unrotated).
    fn local(&self, b: usize, p: V3) -> V3 {
        p - self.x0[b]
    }

    #[allow(clippy::too_many_arguments)]
    fn bushing(
        &mut self,
        name: String,
        a: usize,
        b: usize,
        at: V3,
        k: V3,
        c: V3,
        preload: V3,
    ) -> usize {
        self.bushings.push(Bushing {
            name,
            a,
            b,
            pa: self.local(a, at),
            pb: self.local(b, at),
            k,
            c,
            kr: V3::zeros(),
            cr: V3::zeros(),
            preload,
            tilt_only: false,
            guide: false,
        });
        self.bushings.len() - 1
    }

    /// The obstacle's body: a fixed wall, a free mass or a second train's leading front
    /// base (the second train built facing +x like the first, its bodies `second`; turned
    /// later by `turn_second_train`), with the second train's brakes.
    fn obstacle(&mut self, obstacle: &'a Obstacle, at: V3) -> Result<ObstacleParts> {
        let mut brakes = vec![];
        let mut second = None;
        let none = V3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let body = match obstacle {
            Obstacle::Train {
                train,
                speed: vb,
                brake_deceleration,
                brake_slip_velocity,
                ..
            } => {
                let vb = non_negative("obstacle.speed", *vb)?;
                let first_body = self.bodies.len();
                self.unit = 1;
                let first_car = self.train(train, "obstacle.train", "B.", vb)?;
                second = Some((first_body, self.bodies.len()));
                // Its leading front base meets the first train's at the meeting plane,
                // whatever the two leading cars' lengths (a rigid shift along the track,
                // which keeps every element's local points).
                let dx = at.x - self.x0[self.cars[first_car].bases[0]].x;
                for p in first_body..self.bodies.len() {
                    self.x0[p].x += dx;
                }
                if let Some(decel) = brake_deceleration {
                    let decel = non_negative("obstacle.brake_deceleration", *decel)?;
                    let vs = positive("obstacle.brake_slip_velocity", *brake_slip_velocity)?;
                    // Each wheelset brakes its share of its car's mass at the deceleration,
                    // its torque reacted by its bogie (or a two-axle car's body).
                    for (c, spec_car) in self.cars[first_car..].to_vec().iter().zip(&train.cars) {
                        let share = 1.0 / c.wheelsets.len() as f64;
                        for &ws in &c.wheelsets {
                            let frame = (self.wheelsets.iter())
                                .find(|w| w.body == ws)
                                .expect("a car's wheelset is listed")
                                .frame;
                            brakes.push(Brake {
                                wheelset: ws,
                                bogie: frame,
                                torque: spec_car.mass
                                    * decel
                                    * share
                                    * self.veh.wheel_rail.wheel_radius,
                                slip_velocity: vs,
                                radius: self.veh.wheel_rail.wheel_radius,
                            });
                        }
                    }
                }
                self.cars[first_car].bases[0]
            }
            Obstacle::FreeMass {
                name,
                mass,
                speed: vm,
                ..
            } => {
                let m = positive("obstacle.mass", *mass)?;
                let vm = non_negative("obstacle.speed", *vm)?;
                self.body(
                    name.clone(),
                    m,
                    none,
                    Motion::AxialOnly,
                    at,
                    V3::new(-vm, 0.0, 0.0),
                )
            }
            _ => self.body(
                "wall".into(),
                f64::INFINITY,
                none,
                Motion::Fixed,
                at,
                V3::zeros(),
            ),
        };
        Ok(ObstacleParts {
            body,
            second,
            brakes,
        })
    }

    /// Turn the second train (bodies `lo..hi`) half a turn about the vertical through the
    /// meeting plane at `face_x`: positions mirrored, velocities reversed, and the devices
    /// between it and the first train (or the plate) made to act along its own axis, which
    /// now points −x, meeting the other body at their point's new place.
    fn turn_second_train(&mut self, (lo, hi): (usize, usize), face_x: f64) {
        let shift = 2.0 * face_x;
        for p in lo..hi {
            let x = self.x0[p];
            self.x0[p] = V3::new(shift - x.x, -x.y, x.z);
            self.v0[p] = -self.v0[p];
        }
        for a in self.axials.iter_mut() {
            if (lo..hi).contains(&a.a) && !(lo..hi).contains(&a.b) {
                a.sign = -a.sign;
                let at = self.x0[a.a] + V3::new(-a.pa.x, -a.pa.y, a.pa.z);
                a.pb = at - self.x0[a.b];
            }
        }
    }

    /// Imperfections: whole cars (or their bodies only) moved rigidly off the perfect line,
    /// turning their orientations in `q0`; each must keep the wheelsets within the
    /// flangeway clearance.
    fn imperfections(
        &mut self,
        imperfections: &[spec::Imperfection],
        q0: &mut [UnitQuaternion<f64>],
    ) -> Result<()> {
        for (k, imp) in imperfections.iter().enumerate() {
            let Some(car) = self.cars.iter().find(|c| c.name == imp.car) else {
                return Err(Error::invalid(
                    format!("imperfections[{k}].car"),
                    &imp.car,
                    format!(
                        "one of the train's cars ({})",
                        self.cars
                            .iter()
                            .map(|c| c.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            };
            let xc = self.x0[car.body].x;
            // The car moves with its wheelsets: past the flangeway clearance they would
            // start inside the rails and be thrown off by the flange at once.
            let clearance = self.veh.wheel_rail.flange_clearance;
            let worst = car
                .wheelsets
                .iter()
                .map(|&w| (imp.lateral + (self.x0[w].x - xc) * imp.yaw.sin()).abs())
                .fold(0.0, f64::max);
            // Written so that a NaN offset is refused too.
            if !imp.body_only && worst.partial_cmp(&clearance) != Some(std::cmp::Ordering::Less) {
                return Err(Error::invalid(
                    format!("imperfections[{k}].lateral"),
                    imp.lateral,
                    format!(
                        "an offset that keeps every wheelset within the flangeway clearance \
                         ({clearance} m; its wheelsets would be {worst:.4} m off)"
                    ),
                ));
            }
            let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), imp.yaw);
            // A body-only imperfection leaves the bogies on the track and starts the
            // secondary suspension deflected.
            let running_gear: Vec<usize> = if imp.body_only {
                vec![]
            } else {
                car.bogies.iter().chain(&car.wheelsets).copied().collect()
            };
            let parts: Vec<usize> = [car.body]
                .into_iter()
                .chain(car.bases)
                .chain(car.heads.iter().copied())
                .chain(running_gear)
                .collect();
            for p in parts {
                let rel = self.x0[p] - V3::new(xc, 0.0, 0.0);
                self.x0[p] = V3::new(xc, imp.lateral, 0.0) + rot * rel;
                q0[p] = rot * q0[p];
                self.v0[p] = rot * self.v0[p];
            }
        }

        Ok(())
    }

    fn axial(&mut self, spec: AxialSpec) -> Result<usize> {
        let AxialSpec {
            name,
            kind,
            a: (a, at_a),
            b: (b, at_b),
            axis,
            sign,
            law,
            gap,
            scale,
            friction,
            face,
        } = spec;
        let s0 = (at_b - at_a)[axis];
        // A contact cannot pull: its law's tension branch does not act there.
        let law = match kind {
            AxialKind::FrontDevice
            | AxialKind::ObstacleDevice
            | AxialKind::EndContact
            | AxialKind::InterfaceDevice
            | AxialKind::Buffer
            | AxialKind::FaceContact => law.pushing_only()?,
            _ => law,
        };
        let idle_when_open = law.idle_when_open();
        self.axials.push(Axial {
            name,
            kind,
            a,
            b,
            pa: self.local(a, at_a),
            pb: self.local(b, at_b),
            axis,
            sign,
            s0,
            gap,
            law,
            scale,
            friction,
            shear_stiffness: if friction > 0.0 {
                self.veh.face_shear_stiffness
            } else {
                0.0
            },
            idle_when_open,
            face,
        });
        Ok(self.axials.len() - 1)
    }

    /// One car centred at x = `xc`: bodies, suspensions, car-end structures.
    fn car(
        &mut self,
        path: &str,
        c: &spec::Car,
        xc: f64,
        v: f64,
        base_offsets: [f64; 2],
        coupler_masses: [f64; 2],
    ) -> Result<()> {
        let veh = self.veh;
        let g = GRAVITY;
        let (mb, mw) = (veh.bogie.mass, veh.wheelset.mass);
        let end = &veh.car_end;
        let base_mass = [
            end.base_mass + 0.5 * coupler_masses[0],
            end.base_mass + 0.5 * coupler_masses[1],
        ];
        let (nb, nw) = (veh.bogies as f64, veh.wheelsets() as f64);
        let body_mass = c.mass - nb * mb - nw * mw - 2.0 * end.base_mass;
        if body_mass <= 0.0 {
            return Err(Error::invalid(
                format!("{path}.mass"),
                c.mass,
                format!(
                    "more than its {nb} bogies, {nw} wheelsets and 2 mounting bases weigh ({} kg)",
                    nb * mb + nw * mw + 2.0 * end.base_mass
                ),
            ));
        }
        let body_i = V3::new(veh.body_ixx, veh.body_iyy, veh.body_izz);
        let zc = veh.coupler_height;
        let vel = V3::new(v, 0.0, 0.0);

        // Static loads: the body and its bases hang on its two supports, the bogies' air
        // springs or a two-axle car's wheelsets (the bases' unequal masses shift load
        // between them), each bogie on its axle boxes, each wheelset on two wheels.
        let hung = (body_mass + base_mass[0] + base_mass[1]) * g;
        let moment = (base_mass[0] * base_offsets[0] - base_mass[1] * base_offsets[1]) * g;
        let bogie_load = [
            0.5 * hung + moment / veh.bogie_spacing,
            0.5 * hung - moment / veh.bogie_spacing,
        ];

        let body = self.body(
            c.name.clone(),
            body_mass,
            body_i,
            Motion::Free,
            V3::new(xc, 0.0, veh.body_cog_height),
            vel,
        );
        let (bogies, wheelsets) = self.running_gear(&c.name, body, xc, vel, bogie_load)?;

        let ends = self.car_ends(path, c, body, [xc, zc], vel, base_offsets, base_mass)?;
        self.cars.push(CarParts {
            name: c.name.clone(),
            body,
            bogies,
            wheelsets,
            bases: ends.bases,
            crush: ends.crush,
            ties: ends.ties,
            length: veh.car_length,
            unit: self.unit,
            crush_zones: c.crush_zones(self.crush_zone),
            devices: vec![],
            heads: vec![],
        });
        Ok(())
    }

    /// A car's two ends: a mounting base at each (`base_offsets` from the car's centre
    /// `xc`, at the coupler height `zc`), tied to `body` by a left and a right longitudinal
    /// structure element (the car-end halves, their strengths from `c`'s sides) and by
    /// lateral, vertical and tilt ties.
    fn car_ends(
        &mut self,
        path: &str,
        c: &spec::Car,
        body: usize,
        [xc, zc]: [f64; 2],
        vel: V3,
        base_offsets: [f64; 2],
        base_mass: [f64; 2],
    ) -> Result<CarEnds> {
        let end = &self.veh.car_end;
        let g = GRAVITY;
        let hs = end.half_spacing;
        let mut bases = [0; 2];
        let mut crush = [0; 4];
        let mut ties = [0; 2];
        for (je, (sigma, what)) in [(1.0, "front"), (-1.0, "rear")].into_iter().enumerate() {
            let at = V3::new(xc + sigma * base_offsets[je], 0.0, zc);
            let bi = end.base_inertia;
            let base = self.body(
                format!("{}.{what}_base", c.name),
                base_mass[je],
                V3::new(bi, bi, bi),
                Motion::Free,
                at,
                vel,
            );
            bases[je] = base;
            let kr = end.rotational_stiffness;
            let cr = end.rotational_damping;
            ties[je] = self.bushing(
                format!("{}.{what}.underframe", c.name),
                body,
                base,
                at,
                V3::new(0.0, 0.0, end.vertical_stiffness),
                V3::new(0.0, 0.0, end.damping),
                V3::new(0.0, 0.0, base_mass[je] * g),
            );
            // The underframe holds the base laterally where its end stops bending, a
            // distance inward: when one side crushes more, the base turns about that
            // point and its hinge swings toward the weaker side.
            let pivot = end.lateral_pivot;
            self.bushing(
                format!("{}.{what}.underframe_lateral", c.name),
                body,
                base,
                at - V3::new(sigma * pivot, 0.0, 0.0),
                V3::new(0.0, end.lateral_stiffness, 0.0),
                V3::new(0.0, end.damping, 0.0),
                V3::zeros(),
            );
            self.bushings[ties[je]].kr = V3::new(kr, kr, 0.0);
            self.bushings[ties[je]].cr = V3::new(cr, cr, 0.0);
            self.bushings[ties[je]].tilt_only = true;
            let (law, sides, field) = if je == 0 {
                (&c.front_structure, &c.front_sides, "front")
            } else {
                (&c.rear_structure, &c.rear_sides, "rear")
            };
            let rigid = AxialLaw::SpringDamper(SpringDamper {
                stiffness: RIGID_END,
                damping: 0.0,
            });
            for (js, (side, factor, sname)) in
                [(1.0, sides.left, "left"), (-1.0, sides.right, "right")]
                    .into_iter()
                    .enumerate()
            {
                let strength = positive(&format!("{path}.{field}_sides.{sname}"), factor)?;
                // A rigid end (no structure) only scales its stiffness.
                let (law, factor) = match law {
                    Some(l) => sides.tied_half(
                        l,
                        strength,
                        end.tension_strength,
                        &format!("{path}.{field}_sides"),
                    )?,
                    None => (rigid.clone(), strength),
                };
                let pt = at + V3::new(0.0, side * hs, 0.0);
                // Compression: the base moves towards the car's centre.
                crush[2 * je + js] = self.axial(
                    AxialSpec::new(
                        format!("{}.{what}.{sname}", c.name),
                        AxialKind::EndCrush,
                        (body, pt),
                        (base, pt),
                        law.clone(),
                    )
                    .along(0, -sigma)
                    .scaled(0.5 * factor),
                )?;
            }
        }
        Ok(CarEnds { bases, crush, ties })
    }

    /// A car's running gear under `body` (centred at `xc`, moving at `vel`), preloaded so
    /// that the car stands at rest with `support_load` (N) on each of its two supports:
    /// two bogies on their air springs, dampers, traction rods and lateral, vertical and
    /// extension stops, each on `axles_per_bogie` wheelsets in their axle boxes; or, for a
    /// car without bogies, two wheelsets hanging from the body in their axle boxes.
    /// Returns the bogies and the wheelsets, front first.
    fn running_gear(
        &mut self,
        car: &str,
        body: usize,
        xc: f64,
        vel: V3,
        support_load: [f64; 2],
    ) -> Result<(Vec<usize>, Vec<usize>)> {
        let veh = self.veh;
        let g = GRAVITY;
        let (mb, ib) = inertia(&veh.bogie);
        let s = &veh.secondary;
        let mut bogies = vec![];
        let mut wheelsets = vec![];
        if veh.bogies == 0 {
            // Each wheelset carries its support's load on its two axle boxes.
            for (jw, sw) in [1.0, -1.0].into_iter().enumerate() {
                let xw = xc + sw * 0.5 * veh.bogie_spacing;
                let name = format!("{car}-W{}", jw + 1);
                let primary = 0.5 * support_load[jw];
                wheelsets.push(self.wheelset(name, body, xw, vel, primary)?);
            }
            return Ok((bogies, wheelsets));
        }
        // A bogie's wheelsets along it, front first: its outer two `wheelbase` apart, a
        // third under its centre; each carries an equal share.
        let axles: &[f64] = if veh.axles_per_bogie == 3 {
            &[1.0, 0.0, -1.0]
        } else {
            &[1.0, -1.0]
        };
        for (jb, sb) in [1.0, -1.0].into_iter().enumerate() {
            let xb = xc + sb * 0.5 * veh.bogie_spacing;
            let air = 0.5 * support_load[jb];
            let primary = (mb * g + 2.0 * air) / (2 * axles.len()) as f64;
            let bname = format!("{}-B{}", car, jb + 1);
            let bogie = self.body(
                bname.clone(),
                mb,
                ib,
                Motion::Free,
                V3::new(xb, 0.0, veh.bogie_cog_height),
                vel,
            );
            bogies.push(bogie);
            for (jw, sw) in axles.iter().enumerate() {
                let xw = xb + sw * 0.5 * veh.wheelbase;
                let name = format!("{bname}-W{}", jw + 1);
                wheelsets.push(self.wheelset(name, bogie, xw, vel, primary)?);
            }
            for side in [1.0, -1.0] {
                let at = V3::new(
                    xb,
                    side * veh.air_spring_half_spacing,
                    veh.air_spring_height,
                );
                self.bushing(
                    format!("{bname}.air_spring.{}", if side > 0.0 { "L" } else { "R" }),
                    body,
                    bogie,
                    at,
                    V3::new(s.kx, s.ky, s.kz),
                    V3::new(0.0, s.cy, s.cz),
                    V3::new(0.0, 0.0, -air),
                );
                let at = V3::new(xb, side * veh.yaw_damper_half_spacing, veh.bogie_cog_height);
                self.bushing(
                    format!("{bname}.yaw_damper.{}", if side > 0.0 { "L" } else { "R" }),
                    body,
                    bogie,
                    at,
                    V3::zeros(),
                    V3::new(s.yaw_damping, 0.0, 0.0),
                    V3::zeros(),
                );
            }
            let pin = V3::new(xb, 0.0, veh.bogie_cog_height);
            self.bushing(
                format!("{bname}.traction_rod"),
                body,
                bogie,
                pin,
                V3::new(s.traction_stiffness, 0.0, 0.0),
                V3::zeros(),
                V3::zeros(),
            );
            // The extension stop acts the other way: its compression is the body rising.
            for (axis, sign, kind, law, what) in [
                (
                    1,
                    1.0,
                    AxialKind::LateralStop,
                    &s.lateral_stop,
                    "lateral_stop",
                ),
                (
                    2,
                    1.0,
                    AxialKind::VerticalStop,
                    &s.vertical_stop,
                    "vertical_stop",
                ),
                (
                    2,
                    -1.0,
                    AxialKind::VerticalStop,
                    &s.extension_stop,
                    "extension_stop",
                ),
            ] {
                self.axial(
                    AxialSpec::new(
                        format!("{bname}.{what}"),
                        kind,
                        (body, pin),
                        (bogie, pin),
                        law.clone(),
                    )
                    .along(axis, sign),
                )?;
            }
        }
        Ok((bogies, wheelsets))
    }

    /// A wheelset at `xw` under `frame` (its bogie, or the body of a car without bogies),
    /// on two axle boxes each carrying `primary` (N) at rest, with their bump stops, and
    /// on its two wheels.
    fn wheelset(
        &mut self,
        wname: String,
        frame: usize,
        xw: f64,
        vel: V3,
        primary: f64,
    ) -> Result<usize> {
        let veh = self.veh;
        let g = GRAVITY;
        let (mw, iw) = inertia(&veh.wheelset);
        let wr = &veh.wheel_rail;
        let (r, kn) = (wr.wheel_radius, wr.normal_stiffness);
        let p = &veh.primary;
        let wheel_load = (mw * g + 2.0 * primary) / 2.0;
        let ws = self.body(
            wname.clone(),
            mw,
            iw,
            Motion::Free,
            V3::new(xw, 0.0, r - wheel_load / kn),
            vel,
        );
        self.w0[ws] = V3::new(0.0, vel.x / r, 0.0);
        let mut wheel_ids = [0; 2];
        for (k, side) in [1.0, -1.0].into_iter().enumerate() {
            let at = V3::new(xw, side * veh.primary_half_spacing, self.x0[ws].z);
            self.bushing(
                format!("{wname}.primary.{}", if side > 0.0 { "L" } else { "R" }),
                frame,
                ws,
                at,
                V3::new(p.kx, p.ky, p.kz),
                V3::new(0.0, 0.0, p.cz),
                V3::new(0.0, 0.0, -primary),
            );
            if let Some(stop) = &p.vertical_stop {
                // Compressed by the wheelset rising towards its frame.
                self.axial(
                    AxialSpec::new(
                        format!(
                            "{wname}.axle_box_stop.{}",
                            if side > 0.0 { "L" } else { "R" }
                        ),
                        AxialKind::AxleBoxStop,
                        (frame, at),
                        (ws, at),
                        stop.clone(),
                    )
                    .along(2, 1.0),
                )?;
            }
            wheel_ids[k] = self.wheel(
                format!("{wname}.{}", if side > 0.0 { "L" } else { "R" }),
                ws,
                side,
            );
        }
        self.wheelsets.push(WheelsetInfo {
            name: wname,
            body: ws,
            wheels: wheel_ids,
            frame,
        });
        Ok(ws)
    }

    /// A train's cars, couplers and car-end contacts, laid out facing +x with its leading
    /// car centred at x = 0; returns the index of its first car in `cars`.
    fn train(&mut self, t: &'a spec::Train, path: &str, prefix: &str, speed: f64) -> Result<usize> {
        let veh = self.veh;
        t.check(path)?;
        // Each car's own vehicle data (its body, running gear, ends and length), and the
        // car centres they put one behind the other.
        let first_car = self.cars.len();
        let own = self.own;
        let vehicles: Vec<&'a Vehicle> = (0..t.cars.len())
            .map(|i| own[first_car + i].as_ref().unwrap_or(veh))
            .collect();
        let mut centres = vec![0.0];
        for w in vehicles.windows(2) {
            let last = centres[centres.len() - 1];
            centres.push(last - 0.5 * (w[0].car_length + w[1].car_length));
        }
        let first = self.cars.len();
        let n = t.cars.len();
        let outer_len = veh.car_end.outer_coupler_length;
        let lengths: Vec<f64> = t
            .interfaces
            .iter()
            .enumerate()
            .map(|(i, itf)| {
                positive(
                    &format!("{path}.interfaces[{i}].coupler.length"),
                    itf.coupler.length,
                )
            })
            .collect::<Result<_>>()?;
        for (i, c) in t.cars.iter().enumerate() {
            let mut named = c.clone();
            named.name = format!("{prefix}{}", c.name);
            positive(&format!("{path}.cars[{i}].mass"), c.mass)?;
            let front_len = if i == 0 { outer_len } else { lengths[i - 1] };
            let rear_len = if i + 1 == n { outer_len } else { lengths[i] };
            // The coupler ahead of the car and the one behind it (None: an outer end).
            let car_length = vehicles[i].car_length;
            for (len, itf) in [
                (front_len, i.checked_sub(1)),
                (rear_len, (i + 1 < n).then_some(i)),
            ] {
                if len >= car_length {
                    let field = match itf {
                        Some(j) => format!("{path}.interfaces[{j}].coupler.length"),
                        None => "vehicle.car_end.outer_coupler_length".to_string(),
                    };
                    return Err(Error::invalid(
                        field,
                        len,
                        format!("less than vehicle.car_length = {car_length} m"),
                    ));
                }
            }
            let masses = [
                if i == 0 {
                    0.0
                } else {
                    t.interfaces[i - 1].coupler.mass
                },
                if i + 1 == n {
                    0.0
                } else {
                    t.interfaces[i].coupler.mass
                },
            ];
            // The car is built from its own vehicle data.
            self.veh = vehicles[i];
            let built = self.car(
                &format!("{path}.cars[{i}]"),
                &named,
                centres[i],
                speed,
                [
                    0.5 * (car_length - front_len),
                    0.5 * (car_length - rear_len),
                ],
                masses,
            );
            self.veh = veh;
            built?;
        }
        for (i, itf) in t.interfaces.iter().enumerate() {
            let (ca, cb) = (&self.cars[first + i], &self.cars[first + i + 1]);
            // Couplers at different heights (each car's own `coupler_height`): the bar's
            // rest length is its hinge points' distance, its joints' rest angle its slope.
            let dz = self.x0[cb.bases[0]].z - self.x0[ca.bases[1]].z;
            self.couplers.push(Coupler {
                name: format!("{}-{}", ca.name, cb.name),
                a: ca.bases[1],
                b: cb.bases[0],
                law: itf.coupler.law.clone(),
                pushes: itf.coupler.law.pushes(),
                length: if dz == 0.0 {
                    lengths[i]
                } else {
                    lengths[i].hypot(dz)
                },
                neutral_pitch: [0.0; 2],
                pitch: itf
                    .coupler
                    .pitch_hinge
                    .as_ref()
                    .unwrap_or(&veh.pitch_hinge)
                    .hinge()
                    .clone(),
                yaw: itf
                    .coupler
                    .yaw_hinge
                    .as_ref()
                    .unwrap_or(&veh.yaw_hinge)
                    .hinge()
                    .clone(),
                buckling: itf.coupler.buckling.clone(),
            });
            let (ba, bb) = (ca.body, cb.body);
            let name = format!("{}-{}", ca.name, cb.name);
            let x_face = centres[i] - 0.5 * vehicles[i].car_length;
            let p = format!("{path}.interfaces[{i}]");
            if let Some(law) = &itf.end_contact {
                let gap = non_negative(&format!("{p}.end_gap"), itf.end_gap)?;
                let half_width = match itf.end_half_width {
                    Some(w) => positive(&format!("{p}.end_half_width"), w)?,
                    None => veh.car_end.face_half_width,
                };
                // The end faces meet over their width: half the law at each edge, so ends
                // that meet at an angle carry a yaw moment.
                for (side, s) in [(1.0, "L"), (-1.0, "R")] {
                    let pt = V3::new(x_face, side * half_width, veh.coupler_height);
                    self.axial(
                        AxialSpec::new(
                            format!("{name}.ends.{s}"),
                            AxialKind::EndContact,
                            (ba, pt),
                            (bb, pt),
                            law.clone(),
                        )
                        .with_gap(gap)
                        .scaled(0.5)
                        .with_friction(veh.face_friction),
                    )?;
                }
            }
            self.devices(
                &itf.devices,
                &format!("{p}.devices"),
                &format!("{name}."),
                AxialKind::InterfaceDevice,
                ba,
                bb,
                x_face,
                0.0,
            )?;
            self.buffers_between(t, i, path, prefix, speed, [ba, bb], x_face)?;
        }
        Ok(first)
    }

    /// The side buffers between cars `i` and `i + 1` of `t` (bodies `cars`, their end
    /// faces meeting at `x_face`): each facing pair in series through a body for its
    /// heads, which moves only along the track; a buffer with none facing it between the
    /// bodies (`spec::Train::buffers`). Their faces carry no friction: the heads' body
    /// would pass it to the ground.
    #[allow(clippy::too_many_arguments)]
    fn buffers_between(
        &mut self,
        t: &spec::Train,
        i: usize,
        path: &str,
        prefix: &str,
        speed: f64,
        cars: [usize; 2],
        x_face: f64,
    ) -> Result<()> {
        let zc = self.veh.coupler_height;
        let at = |d: &spec::Device| V3::new(x_face, d.y, d.z.unwrap_or(zc));
        let mut heads: Vec<usize> = vec![];
        for b in t.buffer_elements(i, path, prefix)? {
            let shared = b.head.as_ref().map(|h| {
                if heads.len() == h.index {
                    heads.push(self.body(
                        h.name.clone(),
                        self.head_mass,
                        V3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
                        Motion::AxialOnly,
                        0.5 * (at(h.faces[0]) + at(h.faces[1])),
                        V3::new(speed, 0.0, 0.0),
                    ));
                }
                heads[h.index]
            });
            let (ahead, behind) = b.between(cars, shared);
            let pt = at(b.device);
            let spec = AxialSpec::new(
                b.name,
                AxialKind::Buffer,
                (ahead, pt),
                (behind, pt),
                b.device.law.clone(),
            );
            let k = self.axial(spec.with_gap(b.gap))?;
            self.buffers.push(k);
        }
        Ok(())
    }

    fn wheel(&mut self, name: String, body: usize, side: f64) -> usize {
        let wr = &self.veh.wheel_rail;
        let (delta, mu) = (wr.flange_angle, wr.friction);
        self.wheels.push(Wheel {
            name,
            body,
            side,
            radius: wr.wheel_radius,
            half_spacing: wr.contact_half_spacing,
            flange_height: wr.flange_height,
            sin_flange: delta.sin(),
            cos_flange: delta.cos(),
            clearance: wr.flange_clearance,
            stiffness: wr.normal_stiffness,
            damping: wr.normal_damping,
            friction: mu,
            slip_velocity: wr.slip_velocity,
            flange_offset: wr.flange_offset,
            flange_drop: wr.flange_drop,
            flange_shear_stiffness: wr.flange_shear_stiffness,
            mass: {
                let (m, i) = (self.bodies[body].mass, self.bodies[body].inertia);
                let (r, h) = (wr.wheel_radius, wr.contact_half_spacing);
                0.5 / (1.0 / m + r * r / i.y + h * h / i.z)
            },
            nadal_limit: (delta.tan() - mu) / (1.0 + mu * delta.tan()),
            nadal_time: wr.nadal_time,
            rail_head_width: wr.rail_head_width,
            rail_height: wr.rail_height,
            rail_flank_slope: wr.rail_flank_slope,
            sleeper_friction: wr.sleeper_friction,
            crown_radius: wr.rail_crown_radius,
            tread_inboard: wr.tread_inboard,
            tread_outboard: wr.tread_outboard,
        });
        self.wheels.len() - 1
    }

    /// Devices acting along x between body `a` (ahead, at `at_a`) and body `b` (behind);
    /// `at_b` gives each device's point on `b` from its lateral position and height.
    #[allow(clippy::too_many_arguments)]
    /// The car bodies of one train (its cars from `first` in `cars`), pair by pair: each
    /// may close by its end gap (or its coupler's stroke, without an end contact) and its
    /// facing ends' and end contact's lengths, plus the allowance.
    fn interface_pairs(&self, t: &spec::Train, first: usize, allowance: f64) -> Vec<BodyPair> {
        let width = 2.0 * self.veh.car_end.face_half_width;
        (t.interfaces.iter().enumerate())
            .map(|(i, itf)| {
                let (a, b) = (&t.cars[i], &t.cars[i + 1]);
                let (ca, cb) = (&self.cars[first + i], &self.cars[first + i + 1]);
                // The second train stands turned: its car i+1 is the one further along +x.
                let (ahead, behind) = if self.x0[ca.body].x > self.x0[cb.body].x {
                    (ca.body, cb.body)
                } else {
                    (cb.body, ca.body)
                };
                let travel = match &itf.end_contact {
                    Some(law) => itf.end_gap + law_length(Some(law)),
                    None => law_length(Some(&itf.coupler.law)),
                }
                .max(stack_length(&a.rear_buffers) + stack_length(&b.front_buffers));
                let ends =
                    law_length(a.rear_structure.as_ref()) + law_length(b.front_structure.as_ref());
                BodyPair {
                    ahead,
                    behind,
                    s0: self.x0[ahead].x - self.x0[behind].x,
                    allowed: travel + ends + allowance,
                    width,
                }
            })
            .collect()
    }

    /// The two leading car bodies of a train-to-train collision meet as faces, as
    /// intermediate ends do: half a contact at each edge (±`face_half_width`, with face
    /// friction) once both front stacks are spent, its law the moving train's leading
    /// front structure (else the struck one's, else a rigid end). Losing the devices'
    /// contact then does not end the collision. Returns the pair for the overlap check.
    fn lead_faces(
        &mut self,
        t: &spec::Train,
        tb: &spec::Train,
        first_b: usize,
        face_x: f64,
        allowance: f64,
    ) -> Result<BodyPair> {
        let (a, b) = (self.cars[0].body, self.cars[first_b].body);
        let gap = stack_length(&t.front_stack()) + stack_length(&tb.front_stack());
        let law = (t.cars[0].front_structure.clone())
            .or_else(|| tb.cars[0].front_structure.clone())
            .unwrap_or(AxialLaw::SpringDamper(SpringDamper {
                stiffness: 2.0 * RIGID_END,
                damping: 0.0,
            }));
        let half_width = self.veh.car_end.face_half_width;
        let zc = self.veh.coupler_height;
        for (side, name) in [(1.0, "L"), (-1.0, "R")] {
            let pt = V3::new(face_x, side * half_width, zc);
            let j = self.axial(
                AxialSpec::new(
                    format!(
                        "{}-{}.ends.{name}",
                        self.cars[0].name, self.cars[first_b].name
                    ),
                    AxialKind::EndContact,
                    (a, pt),
                    (b, pt),
                    law.clone(),
                )
                .along(0, -1.0)
                .with_gap(gap)
                .scaled(0.5)
                .with_friction(self.veh.face_friction),
            )?;
            // The struck train stands half a turn about z: its point in its own frame.
            let d = pt - self.x0[b];
            self.axials[j].pb = V3::new(-d.x, -d.y, d.z);
        }
        let ends = law_length(t.cars[0].front_structure.as_ref())
            + law_length(tb.cars[0].front_structure.as_ref());
        Ok(BodyPair {
            ahead: b,
            behind: a,
            s0: self.x0[b].x - self.x0[a].x,
            allowed: gap + ends + allowance,
            width: 2.0 * half_width,
        })
    }

    /// Two stacks whose every device has a face (`spec::Face`) meet head to head: each
    /// device pushes its own head (from the leading car's mounting base; a side buffer
    /// from the car body's headstock), held in a guide on the car body, free along the
    /// axis, stiff across it and in tilt; `ends` are each side's [mounting base, car
    /// body]. Every head of one stack meets every
    /// head of the other through a face contact (`FaceGate`, with face friction) that acts
    /// while their faces overlap. A head that slides off vertically while loaded has
    /// overridden. The obstacle's heads are built with its train, facing +x, before it is
    /// turned; `second` grows to hold them.
    #[allow(clippy::too_many_arguments)]
    fn face_to_face(
        &mut self,
        own: (&[spec::Device], &[String]),
        theirs: (&[spec::Device], &[String]),
        ends: [[usize; 2]; 2],
        second: &mut (usize, usize),
        face_x: f64,
        raise: f64,
    ) -> Result<()> {
        let zc = self.veh.coupler_height;
        let (m, g) = (self.head_mass, GRAVITY);
        let face_of = |d: &spec::Device, path: &str| -> Result<spec::Face> {
            let f = d.face.expect("checked: every device has a face");
            positive(&format!("{path}.face.half_width"), f.half_width)?;
            positive(&format!("{path}.face.half_height"), f.half_height)?;
            Ok(f)
        };
        let mut heads = [vec![], vec![]];
        // The struck train's heads first: they belong to it (turned with it), and its
        // bodies `second` were the last built.
        assert_eq!(
            second.1,
            self.bodies.len(),
            "the struck train was built last"
        );
        for (side, (devices, paths), [base, body], prefix, kind, z_shift) in [
            (
                1,
                theirs,
                ends[1],
                "B.front.",
                AxialKind::ObstacleDevice,
                raise,
            ),
            (0, own, ends[0], "front.", AxialKind::FrontDevice, 0.0),
        ] {
            for (d, path) in devices.iter().zip(paths) {
                let f = face_of(d, path)?;
                let gap = non_negative(&format!("{path}.gap"), d.gap)?;
                let pt = V3::new(face_x, d.y, d.z.unwrap_or(zc) + z_shift);
                // A plate's inertia about its centre, the same about every axis.
                let i = m * (f.half_width.powi(2) + f.half_height.powi(2)) / 3.0;
                // It moves with its base (the struck train's as it is before its turn).
                let v0 = self.v0[base];
                let head = self.body(
                    format!("{prefix}{}.head", d.name),
                    m,
                    V3::new(i, i, i),
                    Motion::Free,
                    pt,
                    v0,
                );
                // A side buffer sits on the body's headstock; the other devices on the
                // mounting base.
                let behind = if d.buffer { body } else { base };
                let k = self.axial(
                    AxialSpec::new(
                        format!("{prefix}{}", d.name),
                        kind,
                        (head, pt),
                        (behind, pt),
                        d.law.clone(),
                    )
                    .with_gap(gap),
                )?;
                if d.buffer {
                    self.buffers.push(k);
                }
                let c = 2.0 * GUIDE_DAMPING_RATIO * (GUIDE_STIFFNESS * m).sqrt();
                // The guide holds the head on the car body: what crosses the axis (the
                // faces' friction, an offset's moment) goes into the body, and the light
                // mounting base keeps its stable step.
                let guide = self.bushing(
                    format!("{prefix}{}.guide", d.name),
                    body,
                    head,
                    pt,
                    V3::new(0.0, GUIDE_STIFFNESS, GUIDE_STIFFNESS),
                    V3::new(0.0, c, c),
                    V3::new(0.0, 0.0, m * g),
                );
                let cr = 2.0 * GUIDE_DAMPING_RATIO * (GUIDE_TILT_STIFFNESS * i).sqrt();
                self.bushings[guide].guide = true;
                self.bushings[guide].kr = V3::repeat(GUIDE_TILT_STIFFNESS);
                self.bushings[guide].cr = V3::repeat(cr);
                heads[side].push((head, f, d.name.as_str()));
                if let Some(car) = self.cars.iter_mut().find(|c| c.body == body) {
                    car.heads.push(head);
                }
            }
            if side == 1 {
                second.1 = self.bodies.len();
            }
        }
        // Each pair of heads, at their centres (both start at the meeting plane). The
        // struck train's head turns with it: its centre stays its own point.
        // Heads too far apart across the track ever to meet (further than their faces'
        // widths together, and as much again) are not paired: a contact that never acts
        // would still shorten the stable step.
        for &(ha, fa, na) in &heads[0] {
            for &(hb, fb, nb) in &heads[1] {
                let (pa, pb) = (self.x0[ha], self.x0[hb]);
                // The struck head's lateral place after its train is turned.
                if (pa.y + pb.y).abs() > 2.0 * (fa.half_width + fb.half_width) {
                    continue;
                }
                self.axial(
                    AxialSpec::new(
                        format!("front.{na}|B.front.{nb}"),
                        AxialKind::FaceContact,
                        (ha, pa),
                        (hb, pb),
                        AxialLaw::SpringDamper(SpringDamper {
                            stiffness: FACE_STIFFNESS,
                            damping: 0.0,
                        }),
                    )
                    .along(0, -1.0)
                    .with_friction(self.veh.face_friction)
                    .between_faces(FaceGate {
                        half_width: [fa.half_width, fb.half_width],
                        half_height: [fa.half_height, fb.half_height],
                        engage_depth: FACE_ENGAGE_DEPTH,
                    }),
                )?;
            }
        }
        Ok(())
    }

    fn devices(
        &mut self,
        devices: &[spec::Device],
        path: &str,
        prefix: &str,
        kind: AxialKind,
        a: usize,
        b: usize,
        face_x: f64,
        raise: f64,
    ) -> Result<()> {
        let zc = self.veh.coupler_height;
        for (i, d) in devices.iter().enumerate() {
            let gap = non_negative(&format!("{path}[{i}].gap"), d.gap)?;
            let z = d.z.unwrap_or(zc) + raise;
            let pt = V3::new(face_x, d.y, z);
            self.axial(
                AxialSpec::new(
                    format!("{prefix}{}", d.name),
                    kind,
                    (a, pt),
                    (b, pt),
                    d.law.clone(),
                )
                .with_gap(gap)
                .with_friction(self.veh.face_friction),
            )?;
            if d.buffer {
                self.buffers.push(self.axials.len() - 1);
            }
        }
        Ok(())
    }
}

impl Model {
    pub fn build(s: &Scenario) -> Result<Model> {
        let veh = &s.vehicle;
        veh.check()?;
        let speed = non_negative("speed", s.speed)?;
        let t = &s.train;
        let own = spec::own_vehicles(s)?;
        let mut b = Builder {
            veh,
            bodies: vec![],
            x0: vec![],
            v0: vec![],
            w0: vec![],
            bushings: vec![],
            axials: vec![],
            couplers: vec![],
            wheels: vec![],
            cars: vec![],
            wheelsets: vec![],
            own: &own,
            unit: 0,
            crush_zone: s.acceptance.crush_zone,
            head_mass: positive("buffer_head_mass", s.buffer_head_mass)?,
            buffers: vec![],
            scaled: vec![],
        };
        b.train(t, "train", "", speed)?;
        let front_base = b.cars[0].bases[0];
        let face_x = b.x0[front_base].x;
        let plate_mass = positive("interface_mass", s.interface_mass)?;
        let none = V3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        // A leading car's front buffers are front devices like its train's own.
        let own_front = t.front_stack();
        let obstacle_devices: Vec<spec::Device> = match &s.obstacle {
            Obstacle::RigidWall { devices } => devices.clone(),
            Obstacle::FreeMass { devices, .. } => devices.clone(),
            Obstacle::Train { train, .. } => train.front_stack(),
        };
        // Two trains' leading car bodies meet as faces (`lead_faces`) even with no devices.
        let faces_meet = matches!(s.obstacle, Obstacle::Train { .. });
        if obstacle_devices.is_empty() && own_front.is_empty() && !faces_meet {
            return Err(Error::invalid(
                "obstacle.devices",
                "[]",
                "devices on the obstacle or on the train front (train.front): nothing would meet",
            ));
        }
        let at = V3::new(face_x, 0.0, veh.coupler_height);
        // A second train is built like the first, facing +x, and then turned half a turn
        // about z so that its leading car's front base meets the first train's.
        let raise = match &s.obstacle {
            Obstacle::Train {
                vertical_offset, ..
            } => *vertical_offset,
            _ => 0.0,
        };
        let ObstacleParts {
            body: obstacle,
            mut second,
            brakes,
        } = b.obstacle(&s.obstacle, at)?;
        let own_paths = stack_paths(t, "train");
        if let Some(tb) = face_to_face(&s.obstacle, (&own_front, &own_paths))? {
            let range = second.as_mut().expect("faces meet a train");
            let struck = b.cars[t.cars.len()].clone();
            let their_paths = stack_paths(tb, "obstacle.train");
            b.face_to_face(
                (&own_front, &own_paths),
                (&obstacle_devices, &their_paths),
                [[front_base, b.cars[0].body], [obstacle, struck.body]],
                range,
                face_x,
                raise,
            )?;
        } else {
            let (ahead_of_train, behind_obstacle) =
                if obstacle_devices.is_empty() || own_front.is_empty() {
                    (obstacle, front_base)
                } else {
                    let plate = b.body(
                        "interface".into(),
                        plate_mass,
                        none,
                        Motion::AxialOnly,
                        at,
                        V3::new(speed, 0.0, 0.0),
                    );
                    (plate, plate)
                };
            let prefix = match &s.obstacle {
                Obstacle::FreeMass { name, .. } => format!("{name}."),
                Obstacle::Train { .. } => "B.front.".into(),
                _ => "wall.".into(),
            };
            b.devices(
                &obstacle_devices,
                "obstacle.devices",
                &prefix,
                AxialKind::ObstacleDevice,
                obstacle,
                behind_obstacle,
                face_x,
                raise,
            )?;
            let front_a = if own_front.is_empty() {
                obstacle
            } else {
                ahead_of_train
            };
            b.devices(
                &own_front,
                "train.front",
                "front.",
                AxialKind::FrontDevice,
                front_a,
                front_base,
                face_x,
                0.0,
            )?;
        }
        if let Some(bodies) = second {
            b.turn_second_train(bodies, face_x);
        }
        let mut body_pairs = b.interface_pairs(t, 0, s.crush_allowance);
        if let Obstacle::Train { train: tb, .. } = &s.obstacle {
            let first_b = t.cars.len();
            body_pairs.extend(b.interface_pairs(tb, first_b, s.crush_allowance));
            body_pairs.push(b.lead_faces(t, tb, first_b, face_x, s.crush_allowance)?);
        }

        let mut q0 = vec![UnitQuaternion::identity(); b.bodies.len()];
        if let Some((lo, hi)) = second {
            // The second train was built facing +x: turned half a turn about z.
            let half_turn =
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
            q0[lo..hi].fill(half_turn);
        }
        // The couplers' pitch joints rest at the bar's slope as the train is assembled,
        // before any imperfection turns a car.
        for c in &mut b.couplers {
            let n = (b.x0[c.b] - b.x0[c.a]).normalize();
            for (end, (base, sigma, dir)) in
                [(c.a, -1.0, 1.0), (c.b, 1.0, -1.0)].into_iter().enumerate()
            {
                let u = q0[base].to_rotation_matrix().transpose() * (dir * n);
                c.neutral_pitch[end] = super::elements::bar_angles(&u, sigma).1;
            }
        }
        b.imperfections(&s.imperfections, &mut q0)?;

        let push = match &s.push {
            Some(p) => Some((
                b.cars[t.cars.len() - 1].body,
                p.force,
                positive("push.ramp_time", p.ramp_time)?,
            )),
            None => None,
        };
        // The front devices on each car: those acting on its body or its mounting bases.
        for c in &mut b.cars {
            let own = [c.body, c.bases[0], c.bases[1]];
            c.devices = (b.axials.iter().enumerate())
                .filter(|(_, a)| {
                    matches!(a.kind, AxialKind::FrontDevice | AxialKind::ObstacleDevice)
                })
                .filter(|(_, a)| own.contains(&a.a) || own.contains(&a.b))
                .map(|(j, _)| j)
                .collect();
        }
        let mass_scaling = match &s.mass_scaling {
            Some(scaling) => Some(scale_masses(&mut b, scaling)?),
            None => None,
        };
        let (dt_crit, limiter, mut subcycling) = stepping(&b, s)?;
        let clock = Clock::new(s, dt_crit, limiter, crate::clock::Sampling::Interpolated)?;
        if let Some(sc) = subcycling.as_mut() {
            sc.substeps = (clock.dt / sc.fast_dt).ceil().max(1.0) as usize;
            sc.dt = clock.dt / sc.substeps as f64;
        }
        let parts =
            b.bodies.len() + b.bushings.len() + b.axials.len() + b.couplers.len() + b.wheels.len();
        let element_steps = clock.check_size(parts, SECONDS_PER_ELEMENT_STEP)?;
        let of_kind = |kind| {
            (b.axials.iter().enumerate())
                .filter(|(_, a)| a.kind == kind)
                .map(|(i, _)| i)
                .collect()
        };
        let front_devices = of_kind(AxialKind::FrontDevice);
        let obstacle_devices = of_kind(AxialKind::ObstacleDevice);
        let buffers = std::mem::take(&mut b.buffers);
        // The colliding units: each its cars' bodies (a free obstacle its own), its brakes.
        let free = match &s.obstacle {
            Obstacle::FreeMass { name, .. } => b.bodies.iter().position(|x| &x.name == name),
            _ => None,
        };
        let units = Units::new(
            (b.cars.iter().map(|c| (c.body, c.unit)))
                .chain(free.map(|n| (n, 1)))
                .map(|(n, u)| (n, u, b.bodies[n].mass)),
            (brakes.iter()).filter_map(|br| {
                let c = b.cars.iter().find(|c| c.wheelsets.contains(&br.wheelset))?;
                Some((c.unit, br.torque / br.radius))
            }),
        );
        let model = Model {
            name: s.name.clone(),
            bodies: b.bodies,
            x0: b.x0,
            q0,
            v0: b.v0,
            w0: b.w0,
            bushings: b.bushings,
            body_pairs,
            reach: (b.axials.iter().map(|a| match a.face {
                Some(_) => Reach::unlimited(),
                None => Reach::of(&a.law, clock.crush_allowance),
            }))
            .chain(b.couplers.iter().map(|c| {
                let reach = Reach::of(&c.law, clock.crush_allowance);
                if c.pushes {
                    reach
                } else {
                    reach.folding_at((1.0 - SOLID_FRACTION) * c.length)
                }
            }))
            .collect(),
            axials: b.axials,
            couplers: b.couplers,
            wheels: b.wheels,
            front_devices,
            obstacle_devices,
            buffers,
            mass_scaling,
            subcycling,
            units,
            cars: b.cars,
            wheelsets: b.wheelsets,
            push,
            brakes,
            criteria: s.criteria.clone(),
            acceptance: s.acceptance.clone(),
            clock,
            element_steps,
        };
        Ok(model)
    }
}

/// Row sums of the tangent stiffness (and damping) each body sees, translational and per
/// rotation axis, with the element that contributes most.
struct Rows {
    k: Vec<f64>,
    c: Vec<f64>,
    kr: Vec<V3>,
    cr: Vec<V3>,
    /// The element that adds most to each row: the translation's, then roll, pitch, yaw.
    strongest: Vec<[(f64, String); 4]>,
}

impl Rows {
    /// Element of stiffness k and damping c acting at lever `arm` from body `i`'s centre.
    fn add(&mut self, i: usize, arm: V3, k: f64, c: f64, other_free: bool, name: &str) {
        let w = if other_free { 2.0 } else { 1.0 };
        self.k[i] += w * k;
        self.c[i] += w * c;
        self.note(i, 0, w * k, name);
        let r2 = arm.norm_squared();
        for j in 0..3 {
            let lever = r2 - arm[j] * arm[j];
            self.kr[i][j] += w * k * lever;
            self.cr[i][j] += w * c * lever;
            self.note(i, j + 1, w * k * lever, name);
        }
    }

    /// A rotational stiffness (N·m/rad) and damping of `name` about body `i`'s axis `j`.
    fn add_rotation(&mut self, i: usize, j: usize, k: f64, c: f64, name: &str) {
        self.kr[i][j] += k;
        self.cr[i][j] += c;
        self.note(i, j + 1, k, name);
    }

    fn note(&mut self, i: usize, row: usize, k: f64, name: &str) {
        if k > self.strongest[i][row].0 {
            self.strongest[i][row] = (k, name.to_string());
        }
    }
}

/// What mass scaling added to the model: the step it brought bodies up to (s), body by
/// body, and the model's mass before, kg.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MassScaled {
    pub target_dt: f64,
    pub bodies: Vec<AddedMass>,
    pub original_total: f64,
}

impl MassScaled {
    /// The mass added, kg.
    pub fn added(&self) -> f64 {
        self.bodies.iter().map(|a| a.mass).sum()
    }
}

/// What mass scaling added to one body: kg and kg·m² about each axis, and its own mass
/// and inertia before.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AddedMass {
    pub name: String,
    pub mass: f64,
    pub inertia: [f64; 3],
    pub original_mass: f64,
    pub original_inertia: [f64; 3],
}

/// The mass (or inertia) a degree of freedom of mass `m0` under stiffness `k` and damping
/// `c` needs for its damped stable step to reach `target` (s): found by bisection, since
/// the step grows with the mass.
fn mass_for_step(m0: f64, k: f64, c: f64, target: f64) -> f64 {
    let step =
        |m: f64| crate::clock::damped_stable_step((k / m).sqrt(), c / m).unwrap_or(f64::INFINITY);
    if step(m0) >= target {
        return m0;
    }
    let (mut lo, mut hi) = (m0, m0);
    while step(hi) < target {
        hi *= 2.0;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if step(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Conventional mass scaling (`spec::MassScaling`): each covered free body whose stable
/// step is below the target gets the inertia about each axis (and unless rotation only,
/// the mass) that brings it up to it. Added mass has weight: the suspension's preloads do
/// not carry it, so a scaled body settles a little at the start.
fn scale_masses(b: &mut Builder, scaling: &spec::MassScaling) -> Result<MassScaled> {
    let target = positive("mass_scaling.target_dt", scaling.target_dt)?;
    let rows = rows(b);
    let original_total = (b.bodies.iter())
        .filter(|x| x.motion != Motion::Fixed)
        .map(|x| x.mass)
        .sum();
    let mut added = vec![];
    for (i, body) in b.bodies.iter_mut().enumerate() {
        if body.motion != Motion::Free || !scaling.covers(&body.name) {
            continue;
        }
        let (m0, i0) = (body.mass, body.inertia);
        if !scaling.rotation_only {
            body.mass = mass_for_step(m0, rows.k[i], rows.c[i], target);
        }
        for j in 0..3 {
            body.inertia[j] = mass_for_step(i0[j], rows.kr[i][j], rows.cr[i][j], target);
        }
        if body.mass != m0 || body.inertia != i0 {
            b.scaled.push(i);
            added.push(AddedMass {
                name: body.name.clone(),
                mass: body.mass - m0,
                inertia: (body.inertia - i0).into(),
                original_mass: m0,
                original_inertia: i0.into(),
            });
        }
    }
    Ok(MassScaled {
        target_dt: target,
        bodies: added,
        original_total,
    })
}

/// `x` to three significant figures, for a message.
fn three_figures(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(x.abs().log10().floor() as i32 - 2);
    (x / scale).round() * scale
}

/// The degrees of freedom of a body's rows, as `dt_limited_by` names them.
const DOF_NAMES: [&str; 4] = [
    "translation",
    "roll (about x)",
    "pitch (about y)",
    "yaw (about z)",
];

/// What an element-step of this engine costs, s (measured: `reference-3d` on a 2-core
/// machine in December 2026, about 3.3e-8 s in a quiet hour; kept above it, since these
/// machines run up to 2× slower when busy): for the size check's estimate and for whether
/// the binding runs a call on the caller's thread.
pub const SECONDS_PER_ELEMENT_STEP: f64 = 4.5e-8;

/// Stable step of the explicit scheme, 2/ω (reduced for damping), with ω bounded by
/// Gershgorin row sums of M⁻¹K over every translational and rotational degree of freedom.
fn stable_time_step(b: &Builder) -> (f64, String) {
    limiter(b, &rows(b), |_| true)
}

/// The stable step and what sets it, and with `scenario.subcycling` the two-rate
/// stepping: the bodies whose own stable step (with `dt_safety`) is below the target
/// step take substeps (`Subcycled`); the step is the target, or the slow bodies' own
/// stable step if that is shorter. Its substeps are fixed once the clock has its step.
fn stepping(b: &Builder, s: &Scenario) -> Result<(f64, String, Option<Subcycled>)> {
    let Some(sc) = &s.subcycling else {
        let (dt, limiter) = stable_time_step(b);
        return Ok((dt, limiter, None));
    };
    let target = positive("subcycling.target_dt", sc.target_dt)?;
    let safety = positive("dt_safety", s.dt_safety)?;
    let rows = rows(b);
    let is_fast: Vec<bool> = (0..b.bodies.len())
        .map(|i| limiter(b, &rows, |j| j == i).0 * safety < target)
        .collect();
    let (slow_dt, slow_limiter) = limiter(b, &rows, |i| !is_fast[i]);
    if !is_fast.contains(&true) {
        return Ok((slow_dt, slow_limiter, None));
    }
    let (fast_dt, fast_limiter) = limiter(b, &rows, |i| is_fast[i]);
    let fast: Vec<usize> = (0..b.bodies.len()).filter(|&i| is_fast[i]).collect();
    let touches = |bodies: &[usize]| bodies.iter().any(|&i| is_fast[i]);
    let mut sets = [ElementSet::default(), ElementSet::default()];
    let mut boundary = vec![false; b.bodies.len()];
    let mut sort = |bodies: &[usize], list: fn(&mut ElementSet) -> &mut Vec<usize>, k: usize| {
        let fast = touches(bodies);
        list(&mut sets[usize::from(!fast)]).push(k);
        if fast {
            for &i in bodies.iter().filter(|&&i| !is_fast[i]) {
                boundary[i] = true;
            }
        }
    };
    for (k, e) in b.bushings.iter().enumerate() {
        sort(&[e.a, e.b], |s| &mut s.bushings, k);
    }
    for (k, e) in b.axials.iter().enumerate() {
        sort(&[e.a, e.b], |s| &mut s.axials, k);
    }
    for (k, e) in b.couplers.iter().enumerate() {
        sort(&[e.a, e.b], |s| &mut s.couplers, k);
    }
    for (k, w) in b.wheels.iter().enumerate() {
        sort(&[w.body], |s| &mut s.wheels, k);
    }
    let names = (fast.iter())
        .map(|&i| b.bodies[i].name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let fast_note = format!("substeps for {names} (limited by {fast_limiter})");
    let limiter = if target / safety <= slow_dt {
        format!("subcycling.target_dt = {target} s; {fast_note}")
    } else {
        format!("{slow_limiter}; {fast_note}")
    };
    let [fast_elements, slow_elements] = sets;
    Ok((
        slow_dt.min(target / safety),
        limiter,
        Some(Subcycled {
            substeps: 1,
            dt: 0.0,
            fast_dt: fast_dt * safety,
            boundary: (0..b.bodies.len()).filter(|&i| boundary[i]).collect(),
            fast,
            is_fast,
            fast_elements,
            slow_elements,
        }),
    ))
}

/// The row sums every body sees (`Rows`).
fn rows(b: &Builder) -> Rows {
    let nb = b.bodies.len();
    let mut rows = Rows {
        k: vec![0.0; nb],
        c: vec![0.0; nb],
        kr: vec![V3::zeros(); nb],
        cr: vec![V3::zeros(); nb],
        strongest: vec![std::array::from_fn(|_| (0.0, String::new())); nb],
    };
    let free = |i: usize| b.bodies[i].motion != Motion::Fixed;
    for e in &b.bushings {
        for (me, other, arm) in [(e.a, e.b, e.pa), (e.b, e.a, e.pb)] {
            rows.add(me, arm, e.k.max(), e.c.max(), free(other), &e.name);
            for j in 0..3 {
                let w = if free(other) { 2.0 } else { 1.0 };
                rows.add_rotation(me, j, w * e.kr[j], w * e.cr[j], &e.name);
            }
        }
    }
    for e in &b.axials {
        let k = e.scale * e.law.max_stiffness() + e.shear_stiffness;
        let c = e.scale * e.law.damping();
        // Two faces push where they overlap, anywhere up to a face's edge from its head's
        // centre: the lever that turns the head is as long as that.
        let arms = match &e.face {
            Some(g) => [0, 1].map(|side| {
                let mut arm = V3::zeros();
                arm[(e.axis + 1) % 3] = g.half_width[side];
                arm[(e.axis + 2) % 3] = g.half_height[side];
                arm
            }),
            None => [e.pa, e.pb],
        };
        for (me, other, arm) in [(e.a, e.b, arms[0]), (e.b, e.a, arms[1])] {
            rows.add(me, arm, k, c, free(other), &e.name);
        }
    }
    for c in &b.couplers {
        let k = c.law.max_stiffness();
        let kh = c.pitch.max_stiffness().max(c.yaw.max_stiffness());
        let ch = c.pitch.max_damping().max(c.yaw.max_damping());
        let l2 = c.length * c.length;
        for me in [c.a, c.b] {
            rows.add(
                me,
                V3::zeros(),
                k + 2.0 * kh / l2,
                c.law.damping() + 2.0 * ch / l2,
                true,
                &c.name,
            );
            for j in 0..3 {
                rows.add_rotation(me, j, 2.0 * kh, 2.0 * ch, &c.name);
            }
        }
    }
    for w in &b.wheels {
        let arm = V3::new(0.0, w.side * w.half_spacing, -w.radius);
        // The tread's friction is bounded to be stable at any step (`Wheel::mass`): only
        // the contact's stiffness and damping count.
        let c = w.damping;
        rows.add(
            w.body,
            arm,
            w.stiffness + w.flange_shear_stiffness,
            c,
            false,
            &w.name,
        );
    }
    rows
}

/// The smallest stable step over every body's degrees of freedom, and what sets it.
fn limiter(b: &Builder, rows: &Rows, include: impl Fn(usize) -> bool) -> (f64, String) {
    let nb = b.bodies.len();
    // The limiter names the body, the degree of freedom and what sets it: its mass or
    // inertia against the summed stiffness (and damping), and the element adding most.
    let mut best = (f64::INFINITY, String::from("no element"));
    let mut consider = |row: usize, inertia: f64, k: f64, c: f64, i: usize| {
        let Some(dt) = crate::clock::damped_stable_step((k / inertia).sqrt(), c / inertia) else {
            return;
        };
        if dt < best.0 {
            let (mut what, units) = if row == 0 {
                ("mass", ["kg", "N/m", "N·s/m"])
            } else {
                ("inertia", ["kg·m²", "N·m/rad", "N·m·s/rad"])
            };
            // A mounting base's mass and inertia are the scenario's to set, unless mass
            // scaling has set them.
            if b.scaled.contains(&i) {
                what = if row == 0 {
                    "mass (mass-scaled)"
                } else {
                    "inertia (mass-scaled)"
                };
            } else if b.bodies[i].name.ends_with("_base") {
                what = if row == 0 {
                    "vehicle.car_end.base_mass"
                } else {
                    "vehicle.car_end.base_inertia"
                };
            }
            let damping = if c > 0.0 {
                format!(" and {c:.3e} {}", units[2])
            } else {
                String::new()
            };
            best = (
                dt,
                format!(
                    "{} of {}: {what} {} {} against {k:.3e} {}{damping} (most from element {})",
                    DOF_NAMES[row],
                    b.bodies[i].name,
                    three_figures(inertia),
                    units[0],
                    units[1],
                    rows.strongest[i][row].1,
                ),
            );
        }
    };
    for i in 0..nb {
        let body = &b.bodies[i];
        if body.motion == Motion::Fixed || !include(i) {
            continue;
        }
        consider(0, body.mass, rows.k[i], rows.c[i], i);
        if body.motion == Motion::Free {
            for j in 0..3 {
                consider(j + 1, body.inertia[j], rows.kr[i][j], rows.cr[i][j], i);
            }
        }
    }
    best
}
