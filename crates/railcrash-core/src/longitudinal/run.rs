//! Step and run of the longitudinal engine.
//!
//! Velocity Verlet (explicit central difference): half-kick, drift, forces at the new
//! positions and half-step velocities, half-kick: this engine's parts of the driver's one
//! step (`driver::Engine`'s kicks, drift and forces, in the driver's order), which allocates nothing; the
//! recorder's buffers are sized once from the model.

use std::sync::atomic::AtomicBool;

use crate::driver::{Group, Half, Stop};
use crate::error::Result;
pub use crate::events::{Event, EventKind, Events, Site};
use crate::recording::{ChannelList, Recording};

use super::channels::{record, Channels};
use super::model::{Model, Node};
use super::state::{Start, State};

/// Compute element and brake forces at the current positions and (half-step) velocities,
/// accumulate the node forces, element work and events.
#[inline]
fn forces(model: &Model, s: &mut State, events: &mut Events) {
    // The node arrays cut to one length, so that one test per element that its nodes are
    // in range lets the compiler drop the six bounds checks of its reads and writes.
    let n = s.x.len();
    let (x, v, node_force) = (&s.x[..n], &s.v[..n], &mut s.force[..n]);
    node_force.fill(0.0);
    let time = s.time;
    // One pass over the elements with their state side by side (no index per array).
    let per_element = model
        .elements
        .iter()
        .zip(s.history.iter_mut())
        .zip(s.element_force.iter_mut())
        .zip(s.element_work.iter_mut())
        .zip(s.stats.iter_mut())
        .enumerate();
    for (i, ((((e, h), force), work), st)) in per_element {
        let (front, rear) = (e.front, e.rear);
        assert!(front < n && rear < n, "an element's nodes are the model's");
        let d = x[rear] - x[front] - e.gap;
        let (stage_before, d_old) = (h.max_stage, h.deflection);
        let f = if e.idle_when_open && d <= 0.0 && h.max_deflection <= 0.0 && h.force == 0.0 {
            // Still open and virgin: exactly what the law would answer, without asking it.
            h.deflection = d;
            0.0
        } else {
            let rate = v[rear] - v[front];
            e.scale * e.law.update(h, d, rate)
        };
        if h.max_stage > stage_before {
            for stage in stage_before + 1..=h.max_stage {
                if let Some(kind) = EventKind::of_stage(&e.law, stage) {
                    events.push(time, kind, Site::Element(i));
                }
            }
        }
        let f_old = *force;
        if e.contact && (f_old > 0.0) != (f > 0.0) {
            let kind = if f > 0.0 {
                EventKind::ContactClosed
            } else {
                EventKind::ContactOpened
            };
            events.push(time, kind, Site::Element(i));
        }
        *work += 0.5 * (f_old + f) * (d - d_old);
        *force = f;
        st.observe(f, d, time);
        // Compression pushes the front node forward and the rear node back.
        node_force[front] += f;
        node_force[rear] -= f;
    }
    for (i, b) in model.brakes.iter().enumerate() {
        let v = s.v[b.node];
        let f = b.friction.force(v, b.normal);
        // Work against the motion over the last drift, by the trapezoid rule.
        s.brake_work[i] += 0.5 * (s.brake_force[i] + f) * v * model.clock.dt;
        s.brake_force[i] = f;
        s.force[b.node] -= f;
    }
}

/// The outcome of a run.
#[derive(Clone, Debug)]
pub struct Output {
    pub recording: Recording,
    /// Where each quantity is in the recording.
    pub channels: Channels,
    /// Each car's speed and the front's force at a fine interval (`driver::Stream`).
    pub stream: crate::Stream,
    pub state: State,
    pub events: Events,
    /// The kinetic energy at the start, J.
    pub initial_energy: f64,
    pub dt: f64,
    /// What ended the run before end_time, if anything did (its recording stops there).
    pub stop: Option<Stop>,
    /// When the collision was over (`driver::Settling`), if it was.
    pub over_at: Option<f64>,
}

impl Output {
    /// Events with element names.
    pub fn named_events<'a>(&'a self, m: &'a Model) -> impl Iterator<Item = (&'a Event, &'a str)> {
        self.events.list.iter().map(move |e| {
            let name = match e.site {
                Site::Element(i) => m.elements[i].name.as_str(),
                _ => unreachable!("a multibody site in the longitudinal model"),
            };
            (e, name)
        })
    }
}

impl crate::driver::Engine for Model {
    type State = State;
    type Reference = Start;
    type Channels = Channels;
    fn clock(&self) -> &crate::clock::Clock {
        &self.clock
    }
    fn channel_list(ch: &Channels) -> &ChannelList {
        &ch.list
    }
    fn start(&self, events: &mut Events) -> (State, Start) {
        let mut s = State::new(self);
        forces(self, &mut s, events);
        let start = Start {
            kinetic: s.balance_kinetic_energy(self),
            stored: s.stored_energy(self),
            whole_step: s.kinetic_energy(self),
        };
        (s, start)
    }
    // One group: the 1D model has no two-rate stepping. The kicks keep their forms: the
    // opening one multiplies the force by the inverse mass first.
    #[inline(always)]
    fn kick(&self, s: &mut State, _: Group, half: Half, h: f64) {
        let im = &self.inv_mass[..];
        let n = im.len();
        let (v, f) = (&mut s.v[..n], &s.force[..n]);
        match half {
            Half::Opening => {
                for i in 0..n {
                    v[i] += h * (f[i] * im[i]);
                }
            }
            Half::Closing => {
                for i in 0..n {
                    v[i] += h * f[i] * im[i];
                }
            }
        }
    }
    #[inline(always)]
    fn drift(&self, s: &mut State, _: Group, h: f64) {
        let n = self.inv_mass.len();
        let (x, v) = (&mut s.x[..n], &s.v[..n]);
        for i in 0..n {
            x[i] += h * v[i];
        }
    }
    #[inline(always)]
    fn kick_drift(&self, s: &mut State, _: Group, kick: f64, drift: f64) {
        let im = &self.inv_mass[..];
        let n = im.len();
        let (v, x, f) = (&mut s.v[..n], &mut s.x[..n], &s.force[..n]);
        for i in 0..n {
            v[i] += kick * (f[i] * im[i]);
            x[i] += drift * v[i];
        }
    }
    #[inline(always)]
    fn forces(&self, s: &mut State, _: Group, events: &mut Events) {
        forces(self, s, events);
    }
    fn set_clock(s: &mut State, time: f64, step: u64) {
        s.time = time;
        s.step = step;
    }
    fn check(&self, s: &State, events: &mut Events) -> Result<Option<Stop>> {
        let at = crate::driver::At {
            time: s.time,
            step: s.step,
            dt: self.clock.dt,
        };
        assert_eq!(self.reach.len(), self.elements.len(), "a reach per element");
        let elements = (self.elements.iter().zip(&self.reach).enumerate()).map(|(i, (e, r))| {
            (
                e.name.as_str(),
                r,
                s.history[i].deflection,
                Site::Element(i),
            )
        });
        let cars = self.cars.iter().map(|c| {
            let crush = |i: &usize| s.history[*i].deflection.max(0.0);
            let devices = c.devices.iter().map(crush).fold(0.0, f64::max);
            (
                c.name.as_str(),
                c.ends.iter().map(crush).sum::<f64>() + devices,
                c.length,
            )
        });
        let nodes = self.nodes.iter().enumerate().map(|(i, n)| {
            let q = [("velocity", s.v[i]), ("displacement", s.x[i])];
            (n.name.as_str(), q)
        });
        crate::driver::check(at, elements, cars, nodes, events)
    }
    fn record(
        &self,
        ch: &Channels,
        s: &State,
        r0: &Start,
        buf: &mut [f64],
        n: usize,
        k: usize,
        stored: bool,
    ) -> f64 {
        record(self, ch, s, r0, buf, n, k, stored)
    }
    fn time_and_step(s: &State) -> (f64, u64) {
        (s.time, s.step)
    }
    fn stream(&self, s: &State, out: &mut Vec<f64>) {
        out.extend(self.cars.iter().map(|c| s.v[c.node]));
        out.push(self.front_devices.iter().map(|&i| s.element_force[i]).sum());
    }
    fn settling(&self, s: &State) -> crate::driver::Settling {
        let moving = |(n, v): (&Node, &f64)| (n.inv_mass > 0.0).then_some((n.mass, *v));
        let kinetic = (self.nodes.iter().zip(&s.v))
            .filter_map(moving)
            .map(|(m, v)| 0.5 * m * v * v)
            .sum();
        crate::driver::Settling::new(
            [&self.front_devices, &self.obstacle_devices],
            |i| s.element_force[i],
            kinetic,
            self.nodes.iter().zip(&s.v).map(moving),
            self.units.motion(|n| self.nodes[n].mass * s.v[n]),
        )
    }
    fn stream_width(&self) -> usize {
        self.cars.len() + 1
    }
}

/// Run the model to its end time. `cancel` is polled every step.
pub fn run(model: &Model, cancel: &AtomicBool) -> Result<Output> {
    let channels = Channels::of(model);
    let r = crate::driver::run(model, &channels, cancel)?;
    Ok(Output {
        recording: r.recording,
        channels,
        stream: r.stream,
        state: r.state,
        events: r.events,
        // The kinetic energy, as the 3D summary's.
        initial_energy: r.reference.whole_step,
        dt: model.clock.dt,
        stop: r.stop,
        over_at: r.over_at,
    })
}
