//! The longitudinal engine's state: everything that changes during a run (the nodes'
//! positions, velocities and forces, the elements' histories, forces, work and running
//! peaks), its energies, and the energies the balance counts from. The model is what
//! does not change (`model.rs`); the step that moves a state is `run.rs`'s.

use crate::laws::AxialHistory;

use super::model::Model;

/// Everything that changes during a run.
#[derive(Clone, Debug)]
pub struct State {
    pub time: f64,
    pub step: u64,
    /// Displacement from the initial position, m.
    pub x: Vec<f64>,
    /// Velocity, m/s.
    pub v: Vec<f64>,
    /// Net force on each node, N.
    pub force: Vec<f64>,
    pub history: Vec<AxialHistory>,
    /// Element force, N (compression positive). (Its deflection, closing minus gap in
    /// m, is its history's: every law's update keeps the deflection it was given.)
    pub element_force: Vec<f64>,
    /// Work done on each element, J.
    pub element_work: Vec<f64>,
    pub brake_force: Vec<f64>,
    pub brake_work: Vec<f64>,
    pub stats: Vec<ElementStats>,
}

/// What a run remembers of each element beyond the samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementStats {
    pub max_force: f64,
    pub min_force: f64,
    pub max_deflection: f64,
    /// Time of the largest force, s.
    pub time_of_max_force: f64,
}

impl ElementStats {
    /// Take in the element's force (N) and deflection (m) at `time` (s).
    #[inline(always)]
    pub fn observe(&mut self, f: f64, d: f64, time: f64) {
        if f > self.max_force {
            self.max_force = f;
            self.time_of_max_force = time;
        }
        // Compared, not `f64::min`/`max`: the same values (a NaN force or deflection is
        // skipped either way, and caught between samples) without their NaN handling,
        // about ten instructions an element.
        if f < self.min_force {
            self.min_force = f;
        }
        if d > self.max_deflection {
            self.max_deflection = d;
        }
    }
}

impl State {
    pub fn new(model: &Model) -> Self {
        let n = model.nodes.len();
        let m = model.elements.len();
        let mut s = State {
            time: 0.0,
            step: 0,
            x: vec![0.0; n],
            v: model.nodes.iter().map(|nd| nd.v0).collect(),
            force: vec![0.0; n],
            history: vec![AxialHistory::default(); m],
            element_force: vec![0.0; m],
            element_work: vec![0.0; m],
            brake_force: vec![0.0; model.brakes.len()],
            brake_work: vec![0.0; model.brakes.len()],
            stats: vec![ElementStats::default(); m],
        };
        // An element that starts loaded (a pre-compressed buffer, a tightened screw
        // coupling) starts with its law already there, so that its work counts from it.
        for (i, e) in model.elements.iter().enumerate() {
            let d0 = -e.gap;
            if d0 > 0.0 || e.law.envelope(d0) != 0.0 {
                s.element_force[i] = e.scale * e.law.update(&mut s.history[i], d0, 0.0);
            }
        }
        s
    }

    pub fn kinetic_energy(&self, model: &Model) -> f64 {
        model
            .nodes
            .iter()
            .zip(&self.v)
            .filter(|(n, _)| n.inv_mass > 0.0)
            .map(|(n, v)| 0.5 * n.mass * v * v)
            .sum()
    }

    /// The kinetic energy the central-difference scheme conserves with the elements'
    /// exact energies, J: ½m·v₋·v₊ of the velocities half a step either side,
    /// ½mv² − dt²F²/(8m). It is what the energy balance counts: a light node ringing near
    /// the stable step swings its whole-step ½mv² by (ω·dt/2)² of its oscillation energy
    /// about it, a swing that is no loss (a 200 kg striker plate rattling between two
    /// stiff devices showed a 1.25 % "error" in a 250 J crash, gone at dt/4).
    pub fn balance_kinetic_energy(&self, model: &Model) -> f64 {
        let h2 = 0.125 * model.clock.dt * model.clock.dt;
        model
            .nodes
            .iter()
            .zip(self.v.iter().zip(&self.force))
            .filter(|(n, _)| n.inv_mass > 0.0)
            .map(|(n, (v, f))| 0.5 * n.mass * v * v - h2 * f * f * n.inv_mass)
            .sum()
    }

    pub fn stored_energy(&self, model: &Model) -> f64 {
        model
            .elements
            .iter()
            .zip(&self.history)
            .map(|(e, h)| e.scale * e.law.stored_energy(h))
            .sum()
    }

    pub fn work(&self) -> f64 {
        self.element_work.iter().sum::<f64>() + self.brake_work.iter().sum::<f64>()
    }
}

/// The energies a run starts with, J: what the balance is reckoned against.
#[derive(Clone, Copy, Debug, Default)]
pub struct Start {
    /// As the balance counts it (`balance_kinetic_energy`).
    pub kinetic: f64,
    /// In elements that start loaded (pre-compressed buffers, a tightened coupling).
    pub stored: f64,
    /// ½mv² of the whole-step velocities (the summary's `energy.initial`).
    pub whole_step: f64,
}
