//! The immutable longitudinal model: nodes (point masses on one axis), axial elements
//! between them, and brakes to ground, built from a `Scenario`.

use crate::clock::Clock;
use crate::driver::Units;
use crate::error::{non_negative, positive, Error, Result};
use crate::laws::{AxialLaw, Friction};
use crate::reach::Reach;

use super::spec::{self, Obstacle, Scenario};

pub use crate::GRAVITY;

#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub name: String,
    /// kg (infinite for fixed nodes).
    pub mass: f64,
    /// 1/kg (zero for fixed nodes).
    pub inv_mass: f64,
    /// Initial velocity, m/s.
    pub v0: f64,
    /// Index of the car this node is the body of, if any.
    pub car: Option<usize>,
}

/// What an element is, for events, summaries and energy accounting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    Coupler,
    Structure,
    EndContact,
    /// A device between two car bodies (an interface's buffer or anti-climber).
    InterfaceDevice,
    /// A car's side buffer between it and its neighbour (or its buffers' head).
    Buffer,
    FrontDevice,
    ObstacleDevice,
}

impl ElementKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            ElementKind::Coupler => "coupler",
            ElementKind::Structure => "structure",
            ElementKind::EndContact => "end_contact",
            ElementKind::InterfaceDevice => "interface_device",
            ElementKind::Buffer => "buffer",
            ElementKind::FrontDevice => "front_device",
            ElementKind::ObstacleDevice => "obstacle_device",
        }
    }
}

/// An axial element between a front node (further along +x) and a rear node; its
/// deflection is the closing of the two, u_rear - u_front - gap (m), positive in compression.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    pub name: String,
    pub kind: ElementKind,
    pub front: usize,
    pub rear: usize,
    pub law: AxialLaw,
    pub gap: f64,
    /// Factor on the law's force (the mean strength of a car end's two sides).
    pub scale: f64,
    /// From its virgin state the law carries nothing at zero or negative deflection (a
    /// crush zone, a contact): the step skips it until it first closes.
    pub idle_when_open: bool,
    /// Its opening and closing are events: an element that cannot pull.
    pub contact: bool,
}

/// Friction between a node and the track (a braked car), F = μ·m·g·tanh(v / v_slip).
#[derive(Clone, Debug, PartialEq)]
pub struct Brake {
    pub node: usize,
    pub friction: Friction,
    pub normal: f64,
}

/// A car as the summary sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct CarInfo {
    pub name: String,
    pub node: usize,
    /// 0: the moving train, 1: the obstacle train.
    pub unit: usize,
    /// Its end structures (element indices), and the front devices on it (a stack in
    /// parallel): its structures' crush and its devices' largest together cannot pass
    /// `length`.
    pub ends: Vec<usize>,
    pub devices: Vec<usize>,
    /// Its body's length, m (`vehicle.car_length`).
    pub length: f64,
    /// The crushable length of its front and rear ends, m (`Car::crush_zones`).
    pub crush_zones: [f64; 2],
}

#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    pub nodes: Vec<Node>,
    /// The nodes' 1/kg side by side (the kicks read nothing else of a node).
    pub inv_mass: Vec<f64>,
    pub elements: Vec<Element>,
    /// Each element's reach (the checks between samples), in element order.
    pub reach: Vec<Reach>,
    pub brakes: Vec<Brake>,
    pub cars: Vec<CarInfo>,
    /// The train's front devices (element indices), whose summed force the fine stream
    /// keeps.
    pub front_devices: Vec<usize>,
    /// The obstacle's devices (element indices): with the front devices, what meets the
    /// obstacle (`driver::Settling`).
    pub obstacle_devices: Vec<usize>,
    /// Every car's side buffers (element indices), those on a leading car's front too.
    pub buffers: Vec<usize>,
    /// The colliding units, for when the collision is over (`driver::Settling`).
    pub units: Units,
    /// The summary's acceptance limits.
    pub acceptance: super::spec::Acceptance,
    pub clock: Clock,
    /// The run's size, steps × (nodes + elements): what it costs.
    pub element_steps: f64,
}

struct Builder<'a> {
    nodes: Vec<Node>,
    elements: Vec<Element>,
    brakes: Vec<Brake>,
    cars: Vec<CarInfo>,
    /// The scenario's vehicle data, for a car without its own: the 1D model reads its
    /// mounting bases' mass (part of the car's, moved to the node between an end structure
    /// and its coupler, as in the multibody model), its ends' draw load
    /// (`CarEnd::tension_strength`) and its body's length.
    vehicle: &'a spec::Vehicle,
    /// Each car's own vehicle data (`spec::own_vehicles`), in the order cars are built.
    own: &'a [Option<spec::Vehicle>],
    /// The crush zone of an end that gives none, m (`acceptance.crush_zone`).
    crush_zone: f64,
    /// The mass of a facing pair of buffer heads, kg (`buffer_head_mass`).
    head_mass: f64,
    /// The side buffers built so far (element indices).
    buffers: Vec<usize>,
}

/// Which way a train faces: the moving train runs towards +x with its leading car first;
/// the obstacle train faces it, its leading car nearest.
#[derive(Clone, Copy, PartialEq)]
enum Facing {
    Forward,
    Backward,
}

impl Builder<'_> {
    fn node(&mut self, name: String, mass: f64, v0: f64, car: Option<usize>) -> usize {
        let inv = if mass.is_finite() { 1.0 / mass } else { 0.0 };
        self.nodes.push(Node {
            name,
            mass,
            inv_mass: inv,
            v0,
            car,
        });
        self.nodes.len() - 1
    }

    /// An element from `ahead` to `behind` in the train's own sense; the facing decides
    /// which is further along +x.
    fn element(
        &mut self,
        facing: Facing,
        name: String,
        kind: ElementKind,
        ahead: usize,
        behind: usize,
        law: AxialLaw,
        gap: f64,
    ) -> Result<()> {
        let (front, rear) = if facing == Facing::Forward {
            (ahead, behind)
        } else {
            (behind, ahead)
        };
        let contact = matches!(
            kind,
            ElementKind::EndContact
                | ElementKind::InterfaceDevice
                | ElementKind::Buffer
                | ElementKind::FrontDevice
                | ElementKind::ObstacleDevice
        );
        // A contact cannot pull: its law's tension branch does not act there.
        let law = if contact { law.pushing_only()? } else { law };
        self.elements.push(Element {
            name,
            kind,
            front,
            rear,
            idle_when_open: law.idle_when_open(),
            contact,
            law,
            gap,
            scale: 1.0,
        });
        Ok(())
    }

    /// Weaken the car-end element just added by its ends' mean side strength, and tie it
    /// to its mounting base with the draw load `tension` (N).
    fn scale_last(&mut self, sides: &spec::Sides, path: &str, tension: f64) -> Result<()> {
        positive(&format!("{path}.left"), sides.left)?;
        positive(&format!("{path}.right"), sides.right)?;
        let e = self.elements.last_mut().expect("an element was just added");
        (e.law, e.scale) = sides.tied_half(&e.law, sides.mean(), tension, path)?;
        e.idle_when_open = e.law.idle_when_open();
        Ok(())
    }

    /// Cars and interfaces of one train; returns the node the front devices act on.
    fn train(
        &mut self,
        t: &spec::Train,
        path: &str,
        prefix: &str,
        unit: usize,
        v0: f64,
        facing: Facing,
    ) -> Result<usize> {
        t.check(path)?;
        let mut car_nodes = Vec::with_capacity(t.cars.len());
        // Each car's own vehicle data: its mounting bases' mass, its ends' draw load, its length.
        let first = self.cars.len();
        let vehicles: Vec<&spec::Vehicle> = (0..t.cars.len())
            .map(|i| self.own[first + i].as_ref().unwrap_or(self.vehicle))
            .collect();
        let base_mass = |i: usize| vehicles[i].car_end.base_mass;
        for (i, c) in t.cars.iter().enumerate() {
            positive(&format!("{path}.cars[{i}].mass"), c.mass)?;
            let idx = self.cars.len();
            let n = self.node(format!("{prefix}{}", c.name), c.mass, v0, Some(idx));
            self.cars.push(CarInfo {
                name: format!("{prefix}{}", c.name),
                node: n,
                unit,
                ends: vec![],
                devices: vec![],
                length: vehicles[i].car_length,
                crush_zones: c.crush_zones(self.crush_zone),
            });
            car_nodes.push(n);
        }
        for (i, itf) in t.interfaces.iter().enumerate() {
            let p = format!("{path}.interfaces[{i}]");
            let (a, b) = (&t.cars[i], &t.cars[i + 1]);
            let name = format!("{prefix}{}-{}", a.name, b.name);
            let m = non_negative(&format!("{p}.coupler.mass"), itf.coupler.mass)?;
            // A structure in series needs a node between it and the coupler: the mounting
            // base with half the coupler. Without one the coupler's half is lumped into the car.
            let mut ahead = car_nodes[i];
            if let Some(law) = &a.rear_structure {
                let base = base_mass(i);
                let n = self.node(format!("{name}.coupler.a"), base + 0.5 * m, v0, None);
                self.nodes[car_nodes[i]].mass -= base;
                self.element(
                    facing,
                    format!("{prefix}{}.rear", a.name),
                    ElementKind::Structure,
                    car_nodes[i],
                    n,
                    law.clone(),
                    0.0,
                )?;
                self.scale_last(
                    &a.rear_sides,
                    &format!("{path}.cars[{i}].rear_sides"),
                    vehicles[i].car_end.tension_strength,
                )?;
                ahead = n;
            } else {
                self.nodes[car_nodes[i]].mass += 0.5 * m;
            }
            let mut behind = car_nodes[i + 1];
            if let Some(law) = &b.front_structure {
                let base = base_mass(i + 1);
                let n = self.node(format!("{name}.coupler.b"), base + 0.5 * m, v0, None);
                self.nodes[car_nodes[i + 1]].mass -= base;
                self.element(
                    facing,
                    format!("{prefix}{}.front", b.name),
                    ElementKind::Structure,
                    n,
                    car_nodes[i + 1],
                    law.clone(),
                    0.0,
                )?;
                self.scale_last(
                    &b.front_sides,
                    &format!("{path}.cars[{}].front_sides", i + 1),
                    vehicles[i + 1].car_end.tension_strength,
                )?;
                behind = n;
            } else {
                self.nodes[car_nodes[i + 1]].mass += 0.5 * m;
            }
            self.element(
                facing,
                name.clone(),
                ElementKind::Coupler,
                ahead,
                behind,
                itf.coupler.law.clone(),
                0.0,
            )?;
            if let Some(law) = &itf.end_contact {
                let gap = non_negative(&format!("{p}.end_gap"), itf.end_gap)?;
                self.element(
                    facing,
                    format!("{name}.ends"),
                    ElementKind::EndContact,
                    car_nodes[i],
                    car_nodes[i + 1],
                    law.clone(),
                    gap,
                )?;
            }
            // Devices between the car bodies act beside the ends' contact.
            for (j, d) in itf.devices.iter().enumerate() {
                let gap = non_negative(&format!("{p}.devices[{j}].gap"), d.gap)?;
                self.element(
                    facing,
                    format!("{name}.{}", d.name),
                    ElementKind::InterfaceDevice,
                    car_nodes[i],
                    car_nodes[i + 1],
                    d.law.clone(),
                    gap,
                )?;
            }
            self.buffers_between(
                t,
                i,
                path,
                prefix,
                facing,
                v0,
                [car_nodes[i], car_nodes[i + 1]],
            )?;
        }
        for (i, n) in car_nodes.iter().enumerate() {
            let node = &mut self.nodes[*n];
            if t.cars[i].mass <= 2.0 * base_mass(i) {
                return Err(Error::invalid(
                    format!("{path}.cars[{i}].mass"),
                    t.cars[i].mass,
                    format!(
                        "more than its two mounting bases ({} kg)",
                        2.0 * base_mass(i)
                    ),
                ));
            }
            node.inv_mass = 1.0 / node.mass;
        }
        let lead = &t.cars[0];
        Ok(match &lead.front_structure {
            Some(law) => {
                let n = self.node(
                    format!("{prefix}{}.front_base", lead.name),
                    base_mass(0),
                    v0,
                    None,
                );
                self.nodes[car_nodes[0]].mass -= base_mass(0);
                self.nodes[car_nodes[0]].inv_mass = 1.0 / self.nodes[car_nodes[0]].mass;
                self.element(
                    facing,
                    format!("{prefix}{}.front", lead.name),
                    ElementKind::Structure,
                    n,
                    car_nodes[0],
                    law.clone(),
                    0.0,
                )?;
                self.scale_last(
                    &lead.front_sides,
                    &format!("{path}.cars[0].front_sides"),
                    vehicles[0].car_end.tension_strength,
                )?;
                n
            }
            None => car_nodes[0],
        })
    }

    /// The side buffers between cars `i` and `i + 1` (nodes `cars`): each facing pair in
    /// series through a node for its heads, a buffer with none facing it between the
    /// bodies (`spec::Train::buffers`).
    #[allow(clippy::too_many_arguments)]
    fn buffers_between(
        &mut self,
        t: &spec::Train,
        i: usize,
        path: &str,
        prefix: &str,
        facing: Facing,
        v0: f64,
        cars: [usize; 2],
    ) -> Result<()> {
        let mut heads: Vec<usize> = vec![];
        for b in t.buffer_elements(i, path, prefix)? {
            let shared = b.head.as_ref().map(|h| {
                if heads.len() == h.index {
                    heads.push(self.node(h.name.clone(), self.head_mass, v0, None));
                }
                heads[h.index]
            });
            let (ahead, behind) = b.between(cars, shared);
            let law = b.device.law.clone();
            self.element(
                facing,
                b.name,
                ElementKind::Buffer,
                ahead,
                behind,
                law,
                b.gap,
            )?;
            self.buffers.push(self.elements.len() - 1);
        }
        Ok(())
    }

    fn devices(
        &mut self,
        devices: &[spec::Device],
        path: &str,
        prefix: &str,
        kind: ElementKind,
        facing: Facing,
        ahead: usize,
        behind: usize,
    ) -> Result<()> {
        for (i, d) in devices.iter().enumerate() {
            let gap = non_negative(&format!("{path}[{i}].gap"), d.gap)?;
            self.element(
                facing,
                format!("{prefix}{}", d.name),
                kind,
                ahead,
                behind,
                d.law.clone(),
                gap,
            )?;
            if d.buffer {
                self.buffers.push(self.elements.len() - 1);
            }
        }
        Ok(())
    }
}

impl Builder<'_> {
    /// The train's front devices against an obstacle node carrying its own devices: two
    /// stacks in series meet at an interface plate; a single stack acts directly.
    fn meet(
        &mut self,
        obstacle: usize,
        devices: &[spec::Device],
        prefix: &str,
        train_devices: &[spec::Device],
        train_front: usize,
        plate_mass: f64,
    ) -> Result<()> {
        if devices.is_empty() && train_devices.is_empty() {
            return Err(Error::invalid(
                "obstacle.devices",
                "[]",
                "devices on the obstacle or on the train front (train.front): nothing would meet",
            ));
        }
        let contact = if devices.is_empty() || train_devices.is_empty() {
            obstacle
        } else {
            self.node("interface".into(), plate_mass, 0.0, None)
        };
        let behind = if train_devices.is_empty() {
            train_front
        } else {
            contact
        };
        self.devices(
            devices,
            "obstacle.devices",
            prefix,
            ElementKind::ObstacleDevice,
            Facing::Forward,
            obstacle,
            behind,
        )?;
        self.front_devices(train_devices, contact, train_front)
    }

    /// The train's own front devices, between the node they meet (`contact`) and its
    /// leading car's node.
    fn front_devices(
        &mut self,
        devices: &[spec::Device],
        contact: usize,
        train_front: usize,
    ) -> Result<()> {
        self.devices(
            devices,
            "train.front",
            "front.",
            ElementKind::FrontDevice,
            Facing::Forward,
            contact,
            train_front,
        )
    }
}

impl Model {
    pub fn build(s: &Scenario) -> Result<Model> {
        let speed = non_negative("speed", s.speed)?;
        let plate_mass = positive("interface_mass", s.interface_mass)?;
        let own = spec::own_vehicles(s)?;
        let mut b = Builder {
            nodes: vec![],
            elements: vec![],
            brakes: vec![],
            cars: vec![],
            vehicle: &s.vehicle,
            own: &own,
            crush_zone: s.acceptance.crush_zone,
            head_mass: positive("buffer_head_mass", s.buffer_head_mass)?,
            buffers: vec![],
        };
        // The vehicle as a whole (the 1D model reads its car ends' base mass and strength).
        s.vehicle.check()?;
        let train_front = b.train(&s.train, "train", "", 0, speed, Facing::Forward)?;
        // The leading car's front buffers are front devices like the train's own.
        let own_front = s.train.front_stack();
        let has_front = !own_front.is_empty();
        let fixed =
            |b: &mut Builder, name: &str| b.node(name.to_string(), f64::INFINITY, 0.0, None);
        // The node the train's front devices act on, and the obstacle's devices behind it.
        match &s.obstacle {
            Obstacle::RigidWall { devices } => {
                let wall = fixed(&mut b, "wall");
                b.meet(wall, devices, "wall.", &own_front, train_front, plate_mass)?;
            }
            Obstacle::Train {
                train,
                speed: v_b,
                brake_deceleration,
                brake_slip_velocity,
                // The longitudinal model has no heights.
                vertical_offset: _,
            } => {
                let v_b = non_negative("obstacle.speed", *v_b)?;
                let first_car = b.cars.len();
                let other_front =
                    b.train(train, "obstacle.train", "B.", 1, -v_b, Facing::Backward)?;
                if let Some(decel) = brake_deceleration {
                    let decel = non_negative("obstacle.brake_deceleration", *decel)?;
                    let vs = positive("obstacle.brake_slip_velocity", *brake_slip_velocity)?;
                    for c in first_car..b.cars.len() {
                        let node = b.cars[c].node;
                        let normal = b.nodes[node].mass * GRAVITY;
                        b.brakes.push(Brake {
                            node,
                            friction: Friction {
                                coefficient: decel / GRAVITY,
                                slip_velocity: vs,
                            },
                            normal,
                        });
                    }
                }
                let other_front_stack = train.front_stack();
                let other_has = !other_front_stack.is_empty();
                if !other_has && !has_front {
                    return Err(Error::invalid(
                        "obstacle.train.front",
                        "[]",
                        "front devices on at least one of the two trains",
                    ));
                }
                let contact = match (has_front, other_has) {
                    (true, true) => b.node("interface".into(), plate_mass, 0.0, None),
                    (true, false) => other_front,
                    _ => train_front,
                };
                // In the obstacle train's own sense the contact lies ahead of its leading car.
                b.devices(
                    &other_front_stack,
                    "obstacle.train.front",
                    "B.front.",
                    ElementKind::ObstacleDevice,
                    Facing::Backward,
                    if has_front { contact } else { train_front },
                    other_front,
                )?;
                b.front_devices(&own_front, contact, train_front)?;
            }
            Obstacle::FreeMass {
                name,
                mass,
                devices,
                speed: v_m,
            } => {
                let m = positive("obstacle.mass", *mass)?;
                let v_m = non_negative("obstacle.speed", *v_m)?;
                let body = b.node(name.clone(), m, -v_m, None);
                b.meet(
                    body,
                    devices,
                    &format!("{name}."),
                    &own_front,
                    train_front,
                    plate_mass,
                )?;
            }
        }
        // The interface plate starts at the speed of the train it sits on.
        if let Some(p) = b.nodes.iter().position(|n| n.name == "interface") {
            b.nodes[p].v0 = speed;
        }
        // A car's end structures are those that act on its body's node; its front devices
        // those on its body or on a base of its own (a node one of its structures ties to it).
        for car in &mut b.cars {
            let acts_on = |e: &Element, n: usize| e.front == n || e.rear == n;
            car.ends = (b.elements.iter().enumerate())
                .filter(|(_, e)| e.kind == ElementKind::Structure && acts_on(e, car.node))
                .map(|(i, _)| i)
                .collect();
            let mut own = vec![car.node];
            own.extend(car.ends.iter().map(|&i| {
                let e = &b.elements[i];
                if e.front == car.node {
                    e.rear
                } else {
                    e.front
                }
            }));
            car.devices = (b.elements.iter().enumerate())
                .filter(|(_, e)| {
                    matches!(
                        e.kind,
                        ElementKind::FrontDevice | ElementKind::ObstacleDevice
                    )
                })
                .filter(|(_, e)| own.iter().any(|&n| acts_on(e, n)))
                .map(|(i, _)| i)
                .collect();
        }
        let (dt_crit, limiter) = stable_time_step(&b.nodes, &b.elements, &b.brakes);
        let clock = Clock::new(s, dt_crit, limiter, crate::clock::Sampling::OnSteps)?;
        let element_steps =
            clock.check_size(b.nodes.len() + b.elements.len(), SECONDS_PER_ELEMENT_STEP)?;
        let of_kind = |kind| {
            (b.elements.iter().enumerate())
                .filter(|(_, e)| e.kind == kind)
                .map(|(i, _)| i)
                .collect()
        };
        let front_devices = of_kind(ElementKind::FrontDevice);
        let obstacle_devices = of_kind(ElementKind::ObstacleDevice);
        // The colliding units: each its cars' bodies (a free obstacle its own), its brakes.
        let free = match &s.obstacle {
            Obstacle::FreeMass { name, .. } => b.nodes.iter().position(|n| &n.name == name),
            _ => None,
        };
        let units = Units::new(
            (b.cars.iter().map(|c| (c.node, c.unit)))
                .chain(free.map(|n| (n, 1)))
                .map(|(n, u)| (n, u, b.nodes[n].mass)),
            (b.brakes.iter()).filter_map(|br| {
                let c = b.nodes[br.node].car?;
                Some((b.cars[c].unit, br.friction.coefficient * br.normal))
            }),
        );
        let model = Model {
            name: s.name.clone(),
            inv_mass: b.nodes.iter().map(|n| n.inv_mass).collect(),
            reach: (b.elements.iter())
                .map(|e| Reach::of(&e.law, clock.crush_allowance))
                .collect(),
            nodes: b.nodes,
            elements: b.elements,
            brakes: b.brakes,
            front_devices,
            obstacle_devices,
            buffers: std::mem::take(&mut b.buffers),
            units,
            cars: b.cars,
            acceptance: s.acceptance.clone(),
            clock,
            element_steps,
        };
        Ok(model)
    }
}

/// What an element-step of this engine costs, s (measured: `reference-1d` on a 2-core
/// machine in December 2026, about 8.5e-9 s in a quiet hour; kept above it, since these
/// machines run up to 2× slower when busy): for the size check's estimate and for whether
/// the binding runs a call on the caller's thread.
pub const SECONDS_PER_ELEMENT_STEP: f64 = 1.2e-8;

/// Stable step of the central-difference scheme, 2/ω_max, with ω_max bounded by
/// Gershgorin's theorem on M⁻¹K (row sums of the tangent stiffness) and reduced for
/// viscous damping by (√(1+ζ²) − ζ). Returns the step and the element that dominates the
/// limiting node.
pub fn stable_time_step(nodes: &[Node], elements: &[Element], brakes: &[Brake]) -> (f64, String) {
    let n = nodes.len();
    let mut k_row = vec![0.0; n];
    let mut c_row = vec![0.0; n];
    let mut strongest: Vec<(f64, usize)> = vec![(0.0, usize::MAX); n];
    for (ie, e) in elements.iter().enumerate() {
        let k = e.scale * e.law.max_stiffness();
        let c = e.scale * e.law.damping();
        for (me, other) in [(e.front, e.rear), (e.rear, e.front)] {
            // Diagonal term, plus the off-diagonal one when the other end can move.
            let w = if nodes[other].inv_mass > 0.0 {
                2.0
            } else {
                1.0
            };
            k_row[me] += w * k;
            c_row[me] += w * c;
            if k > strongest[me].0 {
                strongest[me] = (k, ie);
            }
        }
    }
    for br in brakes {
        c_row[br.node] += br.friction.max_damping(br.normal);
    }
    let mut best = (f64::INFINITY, String::from("no element"));
    for i in 0..n {
        if nodes[i].inv_mass == 0.0 {
            continue;
        }
        let omega = (k_row[i] * nodes[i].inv_mass).sqrt();
        let c_over_m = c_row[i] * nodes[i].inv_mass;
        let Some(dt) = crate::clock::damped_stable_step(omega, c_over_m) else {
            continue;
        };
        if dt < best.0 {
            let el = strongest[i].1;
            let what = if el == usize::MAX {
                "a brake".to_string()
            } else {
                format!("element {} at node {}", elements[el].name, nodes[i].name)
            };
            best = (dt, what);
        }
    }
    best
}
