//! The multibody engine's state: everything that changes during a run (the bodies'
//! poses, velocities and forces, the elements' histories, the running peaks and what
//! `observe` last saw), its energies, and the reference the energy balance counts from.
//! The model is what does not change (`model.rs`); the step that moves a state is
//! `run.rs`'s.

use nalgebra::UnitQuaternion;

use super::elements::{AxialKind, AxialState, BushingState, CouplerState, Motion, M3, V3};
use super::model::{Model, GRAVITY};
use super::wheel::WheelState;

/// What a run remembers of each coupler beyond the samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CouplerStats {
    pub max_force: f64,
    pub time_of_max_force: f64,
    /// The most negative (draw) force, N.
    pub min_force: f64,
    pub max_deflection: f64,
    /// Largest pitch and yaw of the bar to either car, rad (absolute).
    pub max_pitch: f64,
    pub max_yaw: f64,
    /// Kink angle of a buckled drawbar's plastic hinge, rad (0 while it has not yielded).
    pub kink: f64,
    /// Buckling onset: time (s), force (N), pitch and yaw (rad) at the end that turned most.
    pub onset: Option<[f64; 4]>,
}

#[derive(Clone, Debug)]
pub struct State {
    pub time: f64,
    pub step: u64,
    pub x: Vec<V3>,
    pub q: Vec<UnitQuaternion<f64>>,
    pub r: Vec<M3>,
    pub v: Vec<V3>,
    /// Angular velocity, body frame and world frame, rad/s.
    pub w: Vec<V3>,
    pub w_world: Vec<V3>,
    /// Force and torque on each body, world frame, N and N·m.
    pub f: Vec<V3>,
    pub t: Vec<V3>,
    pub bushings: Vec<BushingState>,
    pub axials: Vec<AxialState>,
    pub couplers: Vec<CouplerState>,
    pub wheels: Vec<WheelState>,
    pub push_force: f64,
    pub external_work: f64,
    /// Work dissipated by the brakes, J.
    /// Each brake's work, J.
    pub brake_work: Vec<f64>,
    pub coupler_stats: Vec<CouplerStats>,
    /// Largest lateral displacement of each wheelset, m (absolute).
    pub max_lateral: Vec<f64>,
    /// Largest deflection of a front device over every step, m (0 until one closes).
    pub front_crush: f64,
    /// What `observe` last saw.
    pub seen: Seen,
    /// Two-rate stepping's working arrays.
    pub sub: Substeps,
}

impl State {
    pub fn new(m: &Model) -> Self {
        let nb = m.bodies.len();
        let mut s = State {
            time: 0.0,
            step: 0,
            x: m.x0.clone(),
            q: m.q0.clone(),
            r: m.q0
                .iter()
                .map(|q| q.to_rotation_matrix().into_inner())
                .collect(),
            v: m.v0.clone(),
            w: m.w0.clone(),
            w_world: vec![V3::zeros(); nb],
            f: vec![V3::zeros(); nb],
            t: vec![V3::zeros(); nb],
            bushings: vec![BushingState::default(); m.bushings.len()],
            axials: vec![AxialState::default(); m.axials.len()],
            couplers: vec![CouplerState::default(); m.couplers.len()],
            wheels: vec![WheelState::default(); m.wheels.len()],
            push_force: 0.0,
            external_work: 0.0,
            brake_work: vec![0.0; m.brakes.len()],
            coupler_stats: vec![CouplerStats::default(); m.couplers.len()],
            max_lateral: vec![0.0; m.wheelsets.len()],
            front_crush: 0.0,
            seen: Seen::default(),
            sub: Substeps::new(m),
        };
        for i in 0..nb {
            s.w_world[i] = s.r[i] * s.w[i];
        }
        // Bushings start at their preload; axial elements at their initial separation.
        for (bs, b) in s.bushings.iter_mut().zip(&m.bushings) {
            bs.f = b.preload;
        }
        s.seen = Seen::of(m, &s);
        s
    }

    pub fn kinetic_energy(&self, m: &Model) -> f64 {
        m.bodies
            .iter()
            .enumerate()
            .map(|(i, b)| match b.motion {
                Motion::Fixed => 0.0,
                Motion::AxialOnly => 0.5 * b.mass * self.v[i].x * self.v[i].x,
                Motion::Free => {
                    0.5 * b.mass * self.v[i].norm_squared()
                        + 0.5 * b.inertia.dot(&self.w[i].component_mul(&self.w[i]))
                }
            })
            .sum()
    }

    /// The kinetic energy the scheme conserves, J: that of the velocities half a step
    /// either side, ½m·v₋·v₊ = ½mv² − dt²F²/(8m), and likewise for rotation (see the
    /// longitudinal engine's `balance_kinetic_energy`). The energy balance counts it.
    pub fn balance_kinetic_energy(&self, m: &Model) -> f64 {
        let h2_of = |i: usize| {
            // A fast body's half-steps either side are its substep's.
            let dt = match &m.subcycling {
                Some(sc) if sc.is_fast[i] => sc.dt,
                _ => m.clock.dt,
            };
            0.125 * dt * dt
        };
        m.bodies
            .iter()
            .enumerate()
            .map(|(i, b)| (i, b, h2_of(i)))
            .map(|(i, b, h2)| match b.motion {
                Motion::Fixed => 0.0,
                Motion::AxialOnly => {
                    0.5 * b.mass * self.v[i].x * self.v[i].x
                        - h2 * self.f[i].x * self.f[i].x / b.mass
                }
                Motion::Free => {
                    let w = self.w[i];
                    let tb =
                        self.r[i].transpose() * self.t[i] - w.cross(&b.inertia.component_mul(&w));
                    0.5 * b.mass * self.v[i].norm_squared() - h2 * self.f[i].norm_squared() / b.mass
                        + 0.5 * b.inertia.dot(&w.component_mul(&w))
                        - h2 * tb.dot(&tb.component_div(&b.inertia))
                }
            })
            .sum()
    }

    pub fn potential_energy(&self, m: &Model) -> f64 {
        m.bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| b.motion == Motion::Free)
            .map(|(i, b)| b.mass * GRAVITY * self.x[i].z)
            .sum()
    }

    pub fn stored_energy(&self, m: &Model) -> f64 {
        let mut e = 0.0;
        for (el, s) in m.bushings.iter().zip(&self.bushings) {
            e += el.stored_energy(s);
        }
        for (el, s) in m.axials.iter().zip(&self.axials) {
            e += el.stored_energy(s);
        }
        for (el, s) in m.couplers.iter().zip(&self.couplers) {
            e += el.stored_energy(s);
        }
        for (w, s) in m.wheels.iter().zip(&self.wheels) {
            e += w.stored_energy(s);
        }
        e
    }

    pub(super) fn reset_work(&mut self) {
        self.bushings.iter_mut().for_each(|e| e.work = 0.0);
        self.axials.iter_mut().for_each(|e| e.work = 0.0);
        self.couplers.iter_mut().for_each(|e| e.work = 0.0);
        self.wheels.iter_mut().for_each(|e| e.work = 0.0);
        self.brake_work.iter_mut().for_each(|w| *w = 0.0);
        self.external_work = 0.0;
    }

    /// Work done on all elements since the start, J.
    pub fn work(&self) -> f64 {
        self.bushings.iter().map(|s| s.work).sum::<f64>()
            + self.axials.iter().map(|s| s.work).sum::<f64>()
            + self.couplers.iter().map(|s| s.work).sum::<f64>()
            + self.wheels.iter().map(|s| s.work).sum::<f64>()
            + self.brake_work.iter().sum::<f64>()
    }
}

/// Two-rate stepping's working arrays, one entry per body (empty without it).
#[derive(Clone, Debug, Default)]
pub struct Substeps {
    /// The fast elements' forces and torques at the last substep (a fast body's weight
    /// included), world frame, N and N·m, and at the step's start.
    pub f: Vec<V3>,
    pub t: Vec<V3>,
    pub(super) f_start: Vec<V3>,
    pub(super) t_start: Vec<V3>,
    /// The impulse and angular impulse the fast elements gave each boundary body over
    /// the step, N·s and N·m·s (world).
    pub(super) impulse: Vec<V3>,
    pub(super) angular: Vec<V3>,
    /// The boundary bodies' poses at the step's start and end.
    pub(super) x0: Vec<V3>,
    pub(super) q0: Vec<UnitQuaternion<f64>>,
    pub(super) x1: Vec<V3>,
    pub(super) q1: Vec<UnitQuaternion<f64>>,
}

impl Substeps {
    pub(super) fn new(m: &Model) -> Self {
        let n = if m.subcycling.is_some() {
            m.bodies.len()
        } else {
            0
        };
        let z = vec![V3::zeros(); n];
        Substeps {
            f: z.clone(),
            t: z.clone(),
            f_start: z.clone(),
            t_start: z.clone(),
            impulse: z.clone(),
            angular: z.clone(),
            x0: z.clone(),
            q0: vec![UnitQuaternion::identity(); n],
            x1: z,
            q1: vec![UnitQuaternion::identity(); n],
        }
    }
}

/// Whether an axial element is loaded: a contact carries compression only; a stop acts
/// on either side (its force is signed), so it is loaded whenever its force is not zero.
pub(super) fn loaded(kind: AxialKind, f: f64) -> bool {
    if kind == AxialKind::LateralStop {
        f != 0.0
    } else {
        f > 0.0
    }
}

/// What `observe` last saw of each element, to find what changed since.
#[derive(Clone, Debug, Default)]
pub struct Seen {
    pub(super) axials: Vec<SeenAxial>,
    pub(super) coupler_stages: Vec<u8>,
    pub(super) derailed: Vec<bool>,
}

#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SeenAxial {
    pub(super) stage: u8,
    pub(super) loaded: bool,
    pub(super) overridden: bool,
}

impl SeenAxial {
    pub(super) fn of(kind: AxialKind, st: &AxialState) -> Self {
        SeenAxial {
            stage: st.h.max_stage,
            loaded: loaded(kind, st.f),
            overridden: st.overridden,
        }
    }
}

impl Seen {
    /// What a state shows before its first forces.
    fn of(m: &Model, s: &State) -> Self {
        Seen {
            axials: (m.axials.iter().zip(&s.axials))
                .map(|(e, st)| SeenAxial::of(e.kind, st))
                .collect(),
            coupler_stages: s.couplers.iter().map(|c| c.h.max_stage).collect(),
            derailed: s.wheels.iter().map(|w| w.derailed).collect(),
        }
    }
}

/// Reference energies of the balance: initial kinetic, potential and stored energy.
#[derive(Clone, Copy, Debug, Default)]
pub struct Reference {
    /// Initial kinetic energy as the balance counts it (`balance_kinetic_energy`), J.
    pub kinetic: f64,
    /// Initial kinetic energy of the whole-step velocities, ½mv², J.
    pub whole_step_kinetic: f64,
    pub potential: f64,
    pub stored: f64,
}

impl Reference {
    /// Energy-balance error as a fraction of the energy put in (initial kinetic and
    /// stored energy plus external work).
    pub fn error(&self, m: &Model, s: &State) -> f64 {
        self.error_with(m, s, s.balance_kinetic_energy(m))
    }

    fn error_with(&self, m: &Model, s: &State, kinetic: f64) -> f64 {
        self.error_of(kinetic, s.potential_energy(m), s.work(), s.external_work)
    }

    /// The error from a state's kinetic and potential energy, the elements' work and the
    /// external work (J), each computed once by a caller that needs them too.
    pub(super) fn error_of(&self, kinetic: f64, potential: f64, work: f64, external: f64) -> f64 {
        let lhs = kinetic + potential - self.potential + work - external;
        let scale = self.kinetic + self.stored + external.abs();
        if scale > 0.0 {
            (lhs - self.kinetic) / scale
        } else {
            0.0
        }
    }
}
