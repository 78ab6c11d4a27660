//! The one run loop both engines share: a clock, the samples, the checks between them,
//! Ctrl-C. An engine says how to start, step, check, and record a sample; the driver
//! does the rest, identically for both.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
use crate::events::{EventKind, Events, Site};
use crate::timestep::{ChannelList, Clock, Reach, Recording};

/// What an engine gives the driver. `State` is everything that changes during a run;
/// `Reference` what the energy balance counts from.
pub(crate) trait Engine {
    type State;
    type Reference;
    fn clock(&self) -> &Clock;
    /// The recording's channels, declared once (each engine's `channels::Channels`).
    fn channel_list(&self) -> &ChannelList;
    /// The state at t = 0, its first forces evaluated, and the balance's reference.
    fn start(&self, events: &mut Events) -> (Self::State, Self::Reference);
    /// Velocity Verlet, in the order `step` takes it: `open` kicks the velocities by half
    /// a step at the forces held and drifts the positions a whole step (and the clock);
    /// `forces` evaluates every element at the new pose; `close` kicks the second half.
    fn open(&self, s: &mut Self::State);
    fn forces(&self, s: &mut Self::State, events: &mut Events);
    fn close(&self, s: &mut Self::State);
    /// Between samples: a NaN, a crush through an element, and the warnings' events.
    fn check(&self, s: &Self::State, events: &mut Events) -> Result<()>;
    /// Record sample `k` into `buf` (channel-major, `n` samples); the balance error (a
    /// fraction of the initial energy) the divergence guard watches.
    fn record(
        &self,
        s: &Self::State,
        r: &Self::Reference,
        buf: &mut [f64],
        n: usize,
        k: usize,
    ) -> f64;
    /// Time (s) and step count of a state.
    fn time_and_step(s: &Self::State) -> (f64, u64);
}

/// What a run leaves: its channels, its final state, the balance's reference, its events.
pub(crate) struct Run<E: Engine> {
    pub recording: Recording,
    pub state: E::State,
    pub reference: E::Reference,
    pub events: Events,
}

/// Run `engine` to its clock's end time. `cancel` is polled every step (one relaxed load),
/// so that a long sample interval does not make Ctrl-C wait for it.
pub(crate) fn run<E: Engine>(engine: &E, cancel: &AtomicBool) -> Result<Run<E>> {
    let clock = engine.clock();
    let n = clock.n_samples();
    let mut recording = Recording::new(engine.channel_list(), clock)?;
    let mut events = Events::new();
    let (mut s, reference) = engine.start(&mut events);
    engine.record(&s, &reference, &mut recording.data, n, 0);
    for k in 1..n {
        for _ in 0..clock.sample_every {
            step(engine, &mut s, &mut events);
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
        }
        engine.check(&s, &mut events)?;
        let err = engine.record(&s, &reference, &mut recording.data, n, k);
        let (time, step) = E::time_and_step(&s);
        let at = At {
            time,
            step,
            dt: clock.dt,
        };
        if err.abs() > clock.energy_limit {
            return Err(at.diverged(
                "the whole model",
                "energy balance error (fraction of the initial energy)",
                err,
            ));
        }
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
    }
    Ok(Run {
        recording,
        state: s,
        reference,
        events,
    })
}

/// One step of velocity Verlet (kick–drift–kick), the same for both engines; it
/// allocates nothing.
#[inline(always)]
fn step<E: Engine>(engine: &E, s: &mut E::State, events: &mut Events) {
    engine.open(s);
    engine.forces(s, events);
    engine.close(s);
}

/// Where a run is, for the error that stops it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct At {
    pub time: f64,
    pub step: u64,
    pub dt: f64,
}

impl At {
    pub fn diverged(self, element: &str, quantity: &str, value: f64) -> Error {
        Error::Diverged {
            time: self.time,
            step: self.step,
            dt: self.dt,
            element: element.to_string(),
            quantity: quantity.to_string(),
            value,
        }
    }
}

/// The checks both engines make between samples. Every axial element (its name, reach,
/// deflection and event site) is warned of once past the range its law tabulates and stops
/// the run once it has crushed through; then every body (its name and quantities) must be
/// finite, the first that is not named.
pub(crate) fn check<'a, const N: usize>(
    at: At,
    elements: impl Iterator<Item = (&'a str, &'a Reach, f64, Site)>,
    bodies: impl Iterator<Item = (&'a str, [(&'static str, f64); N])>,
    events: &mut Events,
) -> Result<()> {
    for (name, reach, d, site) in elements {
        if reach.past_range(d) {
            events.push_once(at.time, EventKind::PastLawRange, site);
        }
        if let Some(what) = reach.crushed_through(d) {
            return Err(at.diverged(name, &what, d));
        }
    }
    for (name, quantities) in bodies {
        for (q, v) in quantities {
            if !v.is_finite() {
                return Err(at.diverged(name, q, v));
            }
        }
    }
    Ok(())
}
