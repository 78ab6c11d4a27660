//! The scenario as the longitudinal engine reads it: a serde mirror of the Python
//! `railcrash.Scenario` schema (which documents every field and its unit).

use serde::{Deserialize, Serialize};

use crate::laws::AxialLaw;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub name: String,
    /// Initial speed of the train, m/s (it runs towards +x, into the obstacle).
    pub speed: f64,
    pub train: Train,
    pub obstacle: Obstacle,
    /// Simulated time, s.
    pub end_time: f64,
    /// Interval between recorded samples, s.
    pub output_interval: f64,
    /// Time step, s (None: the stable estimate × dt_safety).
    pub dt: Option<f64>,
    /// Fraction of the stable time step used when dt is None.
    pub dt_safety: f64,
    /// Largest energy-balance error (fraction of the initial energy) before the run is
    /// stopped as diverged.
    pub energy_limit: f64,
    /// Mass of the striker plates between two device stacks in series, kg.
    pub interface_mass: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Train {
    /// Cars from the leading car backwards.
    pub cars: Vec<Car>,
    /// One interface per pair of neighbouring cars (cars[i] and cars[i+1]).
    pub interfaces: Vec<Interface>,
    /// Devices on the leading car's front, acting in parallel.
    pub front: Vec<Device>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Car {
    pub name: String,
    /// kg
    pub mass: f64,
    /// Car-body end structure behind the front coupler mounting base (None: rigid).
    pub front_structure: Option<AxialLaw>,
    /// Car-body end structure behind the rear coupler mounting base (None: rigid).
    pub rear_structure: Option<AxialLaw>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interface {
    pub coupler: Coupler,
    /// Free gap before the car-body ends meet, m (only with `end_contact`).
    pub end_gap: f64,
    /// Law of the car-body ends once the gap has closed (None: they never meet).
    pub end_contact: Option<AxialLaw>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Coupler {
    pub law: AxialLaw,
    /// kg
    pub mass: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Device {
    pub name: String,
    pub law: AxialLaw,
    /// Free travel before the device engages, m.
    pub gap: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Obstacle {
    /// An immovable wall, optionally carrying its own devices.
    RigidWall { devices: Vec<Device> },
    /// A second train, facing the first; `speed` (m/s) is towards the first train.
    Train {
        train: Train,
        speed: f64,
        brake_deceleration: Option<f64>,
        brake_slip_velocity: f64,
    },
    /// A free mass with buffers (e.g. a wagon), moving at `speed` towards the train.
    FreeMass {
        name: String,
        mass: f64,
        devices: Vec<Device>,
        speed: f64,
    },
}
