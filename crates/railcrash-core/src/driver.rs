//! The one run loop both engines share: a clock, the samples, the checks between them,
//! Ctrl-C. An engine says how to start, step, check, and record a sample; the driver
//! does the rest, identically for both.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::clock::Clock;
use crate::error::{Error, Result};
use crate::events::{EventKind, Events, Site};
use crate::reach::Reach;
use crate::recording::{ChannelList, Recording};

/// What an engine gives the driver. `State` is everything that changes during a run;
/// `Reference` what the energy balance counts from.
pub(crate) trait Engine {
    type State;
    type Reference;
    /// The recording's channel layout (each engine's `channels::Channels`), made once per
    /// run and handed to `record`.
    type Channels;
    fn clock(&self) -> &Clock;
    /// The names and units of the channels.
    fn channel_list(ch: &Self::Channels) -> &ChannelList;
    /// The state at t = 0, its first forces evaluated, and the balance's reference.
    fn start(&self, events: &mut Events) -> (Self::State, Self::Reference);
    /// Velocity Verlet's parts, which the driver takes in its order (`step`): `kick` the
    /// velocities of `group` by `h` (s) at the forces held (in the `Half::Closing` kick a
    /// slow body also takes what the fast group gave it over the step), `drift` their
    /// positions by `h`, evaluate the `group`'s `forces` at the state's pose and time.
    fn kick(&self, s: &mut Self::State, group: Group, half: Half, h: f64);
    fn drift(&self, s: &mut Self::State, group: Group, h: f64);
    fn forces(&self, s: &mut Self::State, group: Group, events: &mut Events);
    /// An opening kick by `kick` (s) then a drift by `drift`, in one pass where an engine
    /// can fuse them (the 1D one does: a tenth of its B1 step is these loops).
    #[inline(always)]
    fn kick_drift(&self, s: &mut Self::State, group: Group, kick: f64, drift: f64) {
        self.kick(s, group, Half::Opening, kick);
        self.drift(s, group, drift);
    }
    /// Two-rate stepping: the fast group's substeps in a step and their length (s); None
    /// for one step for all.
    fn substeps(&self) -> Option<(usize, f64)> {
        None
    }
    /// Two-rate stepping's exchange between the groups at `at` (see `Exchange`).
    fn exchange(&self, _s: &mut Self::State, _at: Exchange) {}
    /// Set a state's clock: its time (s) and the steps it has taken.
    fn set_clock(s: &mut Self::State, time: f64, step: u64);
    /// After a step: what its forces showed (events, running peaks), kept apart from the
    /// force pass so that evaluating forces changes nothing else. An engine that does its
    /// bookkeeping in the force pass (the 1D one, for its speed) has nothing here.
    fn observe(&self, _s: &mut Self::State, _events: &mut Events) {}
    /// Between samples: a NaN (an error), the warnings' events, and an outcome that ends
    /// the run with its result (an element crushed through, car bodies overlapping).
    fn check(&self, s: &Self::State, events: &mut Events) -> Result<Option<Stop>>;
    /// Record sample `k` into `buf` (channel-major, `n` samples), the stored energy only
    /// if `stored` (else NaN: it costs a fifth of a 1D run); the balance error (a fraction
    /// of the initial energy) the divergence guard watches.
    fn record(
        &self,
        ch: &Self::Channels,
        s: &Self::State,
        r: &Self::Reference,
        buf: &mut [f64],
        n: usize,
        k: usize,
        stored: bool,
    ) -> f64;
    /// Time (s) and step count of a state.
    fn time_and_step(s: &Self::State) -> (f64, u64);
    /// The values of one sample of the fine stream (`Stream`): each car's longitudinal
    /// speed (m/s), then the front devices' summed force (N), pushed onto `out`.
    fn stream(&self, s: &Self::State, out: &mut Vec<f64>);
    /// How many values `stream` pushes.
    fn stream_width(&self) -> usize;
    /// What says whether the collision is over (`Watch`).
    fn settling(&self, s: &Self::State) -> Settling;
}

/// The bodies a kick, drift or force pass covers: every one (one step for all), or with
/// two-rate stepping the slow group (and the slow elements) or the fast one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Group {
    All,
    Slow,
    Fast,
}

/// Which of a step's (or substep's) two half kicks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Half {
    Opening,
    Closing,
}

/// Where a two-rate step is when the groups exchange: before the slow group moves (the
/// fast elements' forces at the step's start are kept), after it has drifted (its
/// positions at the step's end are kept), before substep `k`'s forces (the slow bodies the
/// fast elements reach are placed where their drift puts them then), and after them (the
/// fast elements' impulse on those bodies is gathered, trapezoid over the substeps).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Exchange {
    Start,
    SlowMoved,
    Place { k: usize, n: usize },
    Gather { k: usize, n: usize },
}

/// What says whether a collision is over, at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Settling {
    /// The summed force magnitude of the devices that meet the obstacle (front and
    /// obstacle devices), N; None if there are none.
    pub contact: Option<f64>,
    /// The kinetic energy of the motion relative to the centre of mass of everything that
    /// moves (all of it when the obstacle is fixed), J.
    pub relative_kinetic: f64,
    /// The striking unit's and the struck unit's (None: a fixed obstacle) mean speed,
    /// m/s, and braking deceleration, m/s².
    pub units: [Option<[f64; 2]>; 2],
}

impl Settling {
    /// From the devices that meet the obstacle (`front`, `obstacle`: their indices, `force`
    /// of one), the kinetic energy of all that moves, each body's mass and longitudinal
    /// speed (None: a fixed body), and the units' motion.
    pub(crate) fn new(
        [front, obstacle]: [&[usize]; 2],
        force: impl Fn(usize) -> f64,
        kinetic: f64,
        bodies: impl Iterator<Item = Option<(f64, f64)>>,
        units: [Option<[f64; 2]>; 2],
    ) -> Self {
        let contact = front.iter().chain(obstacle).map(|&i| force(i).abs()).sum();
        let (mut momentum, mut mass, mut fixed) = (0.0, 0.0, false);
        for b in bodies {
            match b {
                Some((m, v)) => {
                    momentum += m * v;
                    mass += m;
                }
                None => fixed = true,
            }
        }
        // Against a fixed obstacle all motion is relative; between free bodies the centre
        // of mass keeps its own (along the track).
        let drift = if fixed || mass == 0.0 {
            0.0
        } else {
            0.5 * momentum * momentum / mass
        };
        Settling {
            contact: (front.len() + obstacle.len() > 0).then_some(contact),
            relative_kinetic: (kinetic - drift).max(0.0),
            units,
        }
    }
}

/// The two colliding units as the collision's end sees them: the bodies of each (a car's
/// body, or a free obstacle), their mass (kg) and their brakes' sliding force (N).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Units {
    pub bodies: [Vec<usize>; 2],
    pub mass: [f64; 2],
    pub braking: [f64; 2],
}

impl Units {
    /// From each body's (index, unit, mass in kg) and each brake's (unit, sliding force in N).
    pub(crate) fn new(
        bodies: impl Iterator<Item = (usize, usize, f64)>,
        brakes: impl Iterator<Item = (usize, f64)>,
    ) -> Self {
        let mut units = Units::default();
        for (body, unit, mass) in bodies {
            units.bodies[unit].push(body);
            units.mass[unit] += mass;
        }
        for (unit, force) in brakes {
            units.braking[unit] += force;
        }
        units
    }

    /// Each unit's mean speed (m/s; `v` of a body's index) and braking deceleration.
    pub(crate) fn motion(&self, v: impl Fn(usize) -> f64) -> [Option<[f64; 2]>; 2] {
        std::array::from_fn(|u| {
            let m = self.mass[u];
            (m > 0.0).then(|| {
                let momentum: f64 = self.bodies[u].iter().map(|&b| v(b)).sum();
                [momentum / m, self.braking[u] / m]
            })
        })
    }
}

/// Whether two parted units never meet again, braking at constant decelerations: the
/// striker's remaining travel is no longer than the struck unit's (a fixed obstacle has
/// none). Their gap is then smallest at an end of the braking, so this is exact for
/// constant decelerations; internal motion within a unit is left to the quiet time.
fn parted_for_good(units: [Option<[f64; 2]>; 2]) -> bool {
    let travel = |[v, b]: [f64; 2]| {
        if v <= 0.0 {
            0.0
        } else if b <= 0.0 {
            f64::INFINITY
        } else {
            v * v / (2.0 * b)
        }
    };
    match units {
        [Some(a), None] => a[0] <= 0.0,
        [Some(a), Some(b)] => {
            let (da, db) = (travel(a), travel(b));
            b[0] >= a[0] && (da <= db || (da.is_infinite() && db.is_infinite()))
        }
        _ => true,
    }
}

/// Watches, sample by sample, whether the collision is over: the contact with the
/// obstacle has carried no force (below 1e-6 of its peak, after it first carried one), or
/// the relative motion has been at rest (below `kinetic_fraction` of its initial
/// kinetic energy), for `quiet_time` on end. Trains pressed together meet the second;
/// trains that part, the first.
#[derive(Clone, Debug)]
struct Watch {
    end: crate::scenario::CollisionEnd,
    initial: f64,
    peak_contact: f64,
    parted_since: Option<f64>,
    resting_since: Option<f64>,
    over_at: Option<f64>,
}

impl Watch {
    fn new(end: crate::scenario::CollisionEnd, first: Settling) -> Self {
        Watch {
            end,
            initial: first.relative_kinetic,
            peak_contact: 0.0,
            parted_since: None,
            resting_since: None,
            over_at: None,
        }
    }

    /// Observe a sample at `time`; true once the collision is known to be over (a quiet
    /// time after it ended).
    fn observe(&mut self, time: f64, now: Settling) -> bool {
        if self.over_at.is_some() {
            return true;
        }
        let since = |held: bool, at: &mut Option<f64>| {
            *at = if held { Some(at.unwrap_or(time)) } else { None };
        };
        // Parted (no force where they meet), and so that they never meet again.
        let mut apart = false;
        if let Some(c) = now.contact {
            self.peak_contact = self.peak_contact.max(c);
            apart = self.peak_contact > 0.0 && c <= 1e-6 * self.peak_contact;
        }
        let for_good = parted_for_good(now.units);
        since(apart && for_good, &mut self.parted_since);
        // At rest relative to each other: pressed together, or apart for good (two
        // units drifting apart slowly are not over if brakes will close them again).
        let resting = now.relative_kinetic <= self.end.kinetic_fraction * self.initial;
        since(resting && (!apart || for_good), &mut self.resting_since);
        // A sliver below the quiet time is rounding in the sample times.
        let quiet = self.end.quiet_time * (1.0 - 1e-9);
        // Over since the quiet began: the time it ended, known a quiet time later.
        let held = |at: Option<f64>| at.filter(|t0| time - t0 >= quiet);
        self.over_at = held(self.parted_since).or(held(self.resting_since));
        self.over_at.is_some()
    }
}

/// A few quantities kept at a fine, uniform interval (`Clock::stream_every` steps) for
/// the peaks read through SAE J211's filter, which needs samples far above its class:
/// each car's speed, then the front's summed force (`Engine::stream`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stream {
    /// s
    pub interval: f64,
    pub width: usize,
    /// Sample-major: sample k's values are `data[k * width..(k + 1) * width]`.
    pub data: Vec<f64>,
}

impl Stream {
    /// Value `j` of every sample.
    pub fn column(&self, j: usize) -> Vec<f64> {
        self.data
            .iter()
            .skip(j)
            .step_by(self.width.max(1))
            .copied()
            .collect()
    }
}

/// What a run leaves: its channels, its final state, the balance's reference, its events,
/// and the outcome that ended it early, if one did.
pub(crate) struct Run<E: Engine> {
    pub recording: Recording,
    pub stream: Stream,
    pub state: E::State,
    pub reference: E::Reference,
    pub events: Events,
    pub stop: Option<Stop>,
    /// When the collision ended (`Watch`: the start of the quiet time that followed), if
    /// it had by the run's end.
    pub over_at: Option<f64>,
}

/// What ended a run before its end time with a result: not a numerical failure but what
/// the engineer needs to know (the run's channels and summary stand up to `time`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Stop {
    pub kind: StopKind,
    /// s
    pub time: f64,
    /// The element, car or pair of car bodies.
    pub element: String,
    /// The crush or the overlap, m.
    pub value: f64,
    /// One line, rounded, with units.
    pub message: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopKind {
    /// An element crushed past the length it physically has, or a car's two ends past
    /// its body's length.
    CrushedThrough,
    /// Two car bodies overlap beyond what their end structures can crush.
    BodiesOverlap,
}

impl StopKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            StopKind::CrushedThrough => "crushed_through",
            StopKind::BodiesOverlap => "bodies_overlap",
        }
    }
}

/// Run `engine` to its clock's end time. `cancel` is polled every step (one relaxed load),
/// so that a long sample interval does not make Ctrl-C wait for it.
pub(crate) fn run<E: Engine>(engine: &E, ch: &E::Channels, cancel: &AtomicBool) -> Result<Run<E>> {
    let clock = engine.clock();
    let n = clock.n_samples();
    let list = E::channel_list(ch);
    let mut recording = Recording::new(list, clock)?;
    let mut events = Events::new();
    let (mut s, reference) = engine.start(&mut events);
    let stored_at = |k: usize, n: usize| clock.stored_every_sample || k + 1 == n;
    engine.record(
        ch,
        &s,
        &reference,
        &mut recording.data,
        n,
        0,
        stored_at(0, n),
    );
    let every = clock.stream_every;
    let mut stepper = Stepper {
        stream: Stream {
            interval: every as f64 * clock.dt,
            width: engine.stream_width(),
            data: Vec::with_capacity((clock.n_steps / every + 2) as usize * engine.stream_width()),
        },
        every,
        countdown: every,
    };
    engine.stream(&s, &mut stepper.stream.data);
    let mut watch = Watch::new(clock.collision_end, engine.settling(&s));
    // Interpolated samples: the state before the step past a sample's time (`before`)
    // and after it, and the channels that are counts (a stage), taken from the nearer.
    let width = list.names.len();
    let (mut before, mut after) = (vec![0.0; width], vec![0.0; width]);
    // The step (and whether with its stored energy) of the state in `after`: when the next
    // sample's `before` is that state, it is copied, not recorded again (at a step a little
    // shorter than the output interval, every other record).
    let mut after_of: Option<(u64, bool)> = None;
    let counts: Vec<bool> = (list.units.iter())
        .map(|u| u.starts_with("stage number"))
        .collect();
    for k in 1..n {
        // The weight of the state after the last step in an interpolated sample (None: the
        // sample falls on a step). The last sample may come sooner: the run ends at
        // end_time, not at the last multiple of the output interval before it.
        let mut weight = None;
        if clock.interpolated {
            let t = clock.sample_time(k);
            let slack = 1e-9 * clock.dt;
            while E::time_and_step(&s).0 + clock.dt <= t + slack {
                stepper.step(engine, &mut s, &mut events, cancel)?;
            }
            let t0 = E::time_and_step(&s).0;
            if t0 < t - slack {
                let this = (E::time_and_step(&s).1, stored_at(k, n));
                if after_of == Some(this) {
                    before.copy_from_slice(&after);
                } else {
                    engine.record(ch, &s, &reference, &mut before, 1, 0, this.1);
                }
                stepper.step(engine, &mut s, &mut events, cancel)?;
                weight = Some((t - t0) / clock.dt);
            }
        } else {
            for _ in 0..clock.steps_before_sample(k) {
                stepper.step(engine, &mut s, &mut events, cancel)?;
            }
        }
        let stop = engine.check(&s, &mut events)?;
        let over = watch.observe(E::time_and_step(&s).0, engine.settling(&s));
        let ends = stop.is_some() || (over && clock.collision_end.stop);
        // A run that ends early keeps its samples so far, this one its last (the one that
        // has the stored energy).
        let n = if ends {
            recording.truncate(k + 1);
            k + 1
        } else {
            n
        };
        // A run that ends here keeps its state as its last sample (at its own time): the
        // state before the step has no stored energy to interpolate from.
        let weight = if ends { None } else { weight };
        let err = match weight {
            None => engine.record(
                ch,
                &s,
                &reference,
                &mut recording.data,
                n,
                k,
                stored_at(k, n),
            ),
            Some(w) => {
                let err = engine.record(ch, &s, &reference, &mut after, 1, 0, stored_at(k, n));
                after_of = Some((E::time_and_step(&s).1, stored_at(k, n)));
                for (c, ((a, b), count)) in before.iter().zip(&after).zip(&counts).enumerate() {
                    recording.data[c * n + k] = match (count, w < 0.5) {
                        (true, true) => *a,
                        (true, false) => *b,
                        (false, _) => a + w * (b - a),
                    };
                }
                err
            }
        };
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
        if ends {
            return Ok(Run {
                recording,
                stream: stepper.stream,
                state: s,
                reference,
                events,
                stop,
                over_at: watch.over_at,
            });
        }
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
    }
    Ok(Run {
        recording,
        stream: stepper.stream,
        state: s,
        reference,
        events,
        stop: None,
        over_at: watch.over_at,
    })
}

/// Takes the steps and keeps the fine stream every `every` of them.
struct Stepper {
    stream: Stream,
    every: u64,
    countdown: u64,
}

impl Stepper {
    /// One step, the stream's sample when it is due, and a look at Ctrl-C (one relaxed
    /// load a step, so that a long sample interval does not make it wait).
    #[inline(always)]
    fn step<E: Engine>(
        &mut self,
        engine: &E,
        s: &mut E::State,
        events: &mut Events,
        cancel: &AtomicBool,
    ) -> Result<()> {
        step(engine, s, events);
        self.countdown -= 1;
        if self.countdown == 0 {
            engine.stream(s, &mut self.stream.data);
            self.countdown = self.every;
        }
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        Ok(())
    }
}

/// One step of velocity Verlet (kick–drift–kick), the same for both engines, then what
/// its forces showed (`observe`); it allocates nothing. With two-rate stepping the slow
/// group kicks and drifts the whole step, the fast group takes its substeps against the
/// slow bodies' motion interpolated across it, and the slow group closes the step at its
/// own forces and the fast group's impulse (docs/theory.md).
#[inline(always)]
fn step<E: Engine>(engine: &E, s: &mut E::State, events: &mut Events) {
    let dt = engine.clock().dt;
    let (start, steps) = E::time_and_step(s);
    match engine.substeps() {
        None => {
            engine.kick_drift(s, Group::All, 0.5 * dt, dt);
            E::set_clock(s, start + dt, steps + 1);
            engine.forces(s, Group::All, events);
            engine.kick(s, Group::All, Half::Closing, 0.5 * dt);
        }
        Some((n, h)) => {
            engine.exchange(s, Exchange::Start);
            engine.kick_drift(s, Group::Slow, 0.5 * dt, dt);
            engine.exchange(s, Exchange::SlowMoved);
            for k in 1..=n {
                engine.kick_drift(s, Group::Fast, 0.5 * h, h);
                engine.exchange(s, Exchange::Place { k, n });
                // The last substep ends where the step does, not where n·h rounds to.
                let t = if k < n {
                    start + k as f64 * h
                } else {
                    start + dt
                };
                E::set_clock(s, t, steps);
                engine.forces(s, Group::Fast, events);
                engine.kick(s, Group::Fast, Half::Closing, 0.5 * h);
                engine.exchange(s, Exchange::Gather { k, n });
            }
            E::set_clock(s, start + dt, steps + 1);
            engine.forces(s, Group::Slow, events);
            engine.kick(s, Group::Slow, Half::Closing, 0.5 * dt);
        }
    }
    engine.observe(s, events);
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

/// The checks both engines make between samples. Every body (its name and quantities)
/// must be finite, the first that is not named as diverged; every axial element (its name,
/// reach, deflection and event site) is warned of once past the range its law tabulates
/// and ends the run once it has crushed through, as does a car whose two ends (its name,
/// their crush and its body's length, m) have crushed more than its body is long.
pub(crate) fn check<'a, const N: usize>(
    at: At,
    elements: impl Iterator<Item = (&'a str, &'a Reach, f64, Site)>,
    cars: impl Iterator<Item = (&'a str, f64, f64)>,
    bodies: impl Iterator<Item = (&'a str, [(&'static str, f64); N])>,
    events: &mut Events,
) -> Result<Option<Stop>> {
    for (name, quantities) in bodies {
        for (q, v) in quantities {
            if !v.is_finite() {
                return Err(at.diverged(name, q, v));
            }
        }
    }
    let mut stop = None;
    for (name, reach, d, site) in elements {
        if reach.past_range(d) {
            events.push_once(at.time, EventKind::PastLawRange, site);
        }
        if stop.is_none() {
            stop = reach.crushed_through(d).map(|why| Stop {
                kind: StopKind::CrushedThrough,
                time: at.time,
                element: name.to_string(),
                value: d,
                message: format!("{name} crushed through at {:.3} s: {why}", at.time),
            });
        }
    }
    if stop.is_some() {
        return Ok(stop);
    }
    for (name, crush, length) in cars {
        if crush > length {
            return Ok(Some(Stop {
                kind: StopKind::CrushedThrough,
                time: at.time,
                element: name.to_string(),
                value: crush,
                message: format!(
                    "car {name} crushed through at {:.3} s: its two ends crushed {crush:.2} m, more than its \
                     body's length, {length:.2} m",
                    at.time
                ),
            }));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Constant decelerations from a parting at speeds va (striker) < vb (struck): the
    /// striker travels va²/2a, the struck vb²/2b; they meet again iff the first is longer.
    #[test]
    fn parted_units_meet_again_exactly_when_the_striker_travels_further() {
        let unit = |v: f64, b: f64| Some([v, b]);
        // Both coasting, the struck faster: never. Only the struck braked: always.
        assert!(parted_for_good([unit(4.0, 0.0), unit(5.0, 0.0)]));
        assert!(!parted_for_good([unit(4.0, 0.0), unit(5.0, 1.0)]));
        // 4²/(2·1) = 8 m against 5²/(2·1.5) = 8.33 m: apart; against 5²/(2·2) = 6.25 m: not.
        assert!(parted_for_good([unit(4.0, 1.0), unit(5.0, 1.5)]));
        assert!(!parted_for_good([unit(4.0, 1.0), unit(5.0, 2.0)]));
        // Still closing: not parted. A fixed obstacle: the striker must be going back.
        assert!(!parted_for_good([unit(5.0, 1.0), unit(4.0, 0.0)]));
        assert!(parted_for_good([unit(-0.5, 1.0), None]));
        assert!(!parted_for_good([unit(0.1, 1.0), None]));
    }

    fn settling(contact: f64, relative_kinetic: f64) -> Settling {
        Settling {
            contact: Some(contact),
            relative_kinetic,
            units: [Some([-1.0, 0.0]), None],
        }
    }

    /// The collision ends when the contact parts for good and is known a quiet time later;
    /// a contact that closes again within it starts the quiet time over.
    #[test]
    fn the_end_is_the_start_of_a_quiet_time_that_held() {
        let end = crate::scenario::CollisionEnd {
            stop: true,
            quiet_time: 0.1,
            kinetic_fraction: 1e-3,
        };
        let mut w = Watch::new(end, settling(0.0, 100.0));
        assert!(
            !w.observe(0.0, settling(0.0, 100.0)),
            "no contact yet is not an end"
        );
        assert!(!w.observe(0.05, settling(1e6, 50.0)));
        assert!(!w.observe(0.10, settling(0.0, 40.0)));
        assert!(!w.observe(0.15, settling(2e5, 40.0)), "it closed again");
        assert!(!w.observe(0.20, settling(0.0, 40.0)));
        assert!(!w.observe(0.25, settling(0.0, 40.0)));
        assert!(w.observe(0.30, settling(0.0, 40.0)));
        assert_eq!(w.over_at, Some(0.20));
    }
}
