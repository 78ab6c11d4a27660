//! Step and run of the multibody engine.
//!
//! Velocity Verlet: half-kick (translation, and Euler's equations with their gyroscopic
//! term for the body-frame angular velocity), drift (positions; orientations by the
//! exponential map), forces at the new pose, half-kick: this engine's kicks, drifts, forces
//! and, with two-rate stepping, the groups' exchange (`driver::Engine`), which the driver's
//! one step takes in its order; it allocates nothing.

use std::sync::atomic::AtomicBool;

use nalgebra::UnitQuaternion;

use crate::driver::{Exchange, Group, Half, Stop};
use crate::error::Result;
pub use crate::events::{Event, EventKind, Events, Site};
use crate::laws::staged;
use crate::recording::{ChannelList, Recording};

use super::channels::{record, Channels};
use super::elements::{AxialKind, Kinematics, Loads, Motion, V3};
use super::model::{ElementSet, Model, Subcycled, GRAVITY};
use super::state::{loaded, Reference, SeenAxial, State};

/// The name of an event's site.
pub fn element_name(m: &Model, site: Site) -> &str {
    match site {
        Site::Coupler(i) => &m.couplers[i].name,
        Site::Axial(i) => &m.axials[i].name,
        Site::Wheel(i) => &m.wheels[i].name,
        Site::Element(_) => unreachable!("a longitudinal site in the multibody model"),
    }
}

/// The forces and torques on every body in state `s` (into `s.f`, `s.t`), advancing the
/// elements' histories and work in `s` as a step would, and nothing else (what they did
/// is `observe`'s): the linear analysis calls it on copies.
pub fn forces_at(m: &Model, s: &mut State) {
    if let Some(sc) = &m.subcycling {
        fast_forces(m, s, sc);
    }
    forces(m, s);
}

fn forces(m: &Model, s: &mut State) {
    if let Some(sc) = &m.subcycling {
        return slow_forces(m, s, sc);
    }
    for (i, b) in m.bodies.iter().enumerate() {
        s.f[i] = if b.motion == Motion::Free {
            V3::new(0.0, 0.0, -b.mass * GRAVITY)
        } else {
            V3::zeros()
        };
        s.t[i] = V3::zeros();
    }
    let k = Kinematics {
        x: &s.x,
        r: &s.r,
        v: &s.v,
        w: &s.w_world,
    };
    let mut out = Loads {
        f: &mut s.f,
        t: &mut s.t,
    };
    let dt = m.clock.dt;
    for (e, st) in m.bushings.iter().zip(s.bushings.iter_mut()) {
        e.apply(&k, st, &mut out, dt);
    }
    for (e, st) in m.axials.iter().zip(s.axials.iter_mut()) {
        e.apply(&k, dt, st, &mut out);
    }
    for (e, st) in m.couplers.iter().zip(s.couplers.iter_mut()) {
        e.apply(&k, st, &mut out);
    }
    for (w, st) in m.wheels.iter().zip(s.wheels.iter_mut()) {
        w.apply(&k, dt, s.time, st, &mut out);
    }
    brakes_and_push(m, s);
}

/// The brakes on their wheelsets and the push on the last car, into `s.f`, `s.t`, at the
/// model's step (both act on slow bodies).
fn brakes_and_push(m: &Model, s: &mut State) {
    let dt = m.clock.dt;
    let k = Kinematics {
        x: &s.x,
        r: &s.r,
        v: &s.v,
        w: &s.w_world,
    };
    let mut out = Loads {
        f: &mut s.f,
        t: &mut s.t,
    };
    for (b, work) in m.brakes.iter().zip(&mut s.brake_work) {
        *work += b.apply(&k, dt, m.bodies[b.wheelset].inertia.y, &mut out);
    }
    if let Some((body, force, ramp)) = m.push {
        let fp = force * (s.time / ramp).min(1.0);
        let dir = s.r[body].column(0).into_owned();
        s.f[body] += fp * dir;
        // Trapezoid over the last drift at the mid-step velocity.
        s.external_work += 0.5 * (s.push_force + fp) * s.v[body].dot(&dir) * dt;
        s.push_force = fp;
    }
}

/// With two-rate stepping: the slow elements at the step's end (each slow body's weight
/// included) into `s.f`, `s.t`, plus what the fast elements gave at the last substep
/// (`Substeps::f`), so that `s.f` is every body's whole force as without it.
fn slow_forces(m: &Model, s: &mut State, sc: &Subcycled) {
    for (i, b) in m.bodies.iter().enumerate() {
        s.f[i] = if b.motion == Motion::Free && !sc.is_fast[i] {
            V3::new(0.0, 0.0, -b.mass * GRAVITY)
        } else {
            V3::zeros()
        };
        s.t[i] = V3::zeros();
    }
    apply_elements(m, s, &sc.slow_elements, m.clock.dt, false);
    brakes_and_push(m, s);
    for &i in sc.fast.iter().chain(&sc.boundary) {
        s.f[i] += s.sub.f[i];
        s.t[i] += s.sub.t[i];
    }
}

/// With two-rate stepping: the fast elements at the current substep (each fast body's
/// weight included) into `Substeps::f`, `t`.
fn fast_forces(m: &Model, s: &mut State, sc: &Subcycled) {
    for &i in &sc.boundary {
        s.sub.f[i] = V3::zeros();
        s.sub.t[i] = V3::zeros();
    }
    for &i in &sc.fast {
        let b = &m.bodies[i];
        s.sub.f[i] = if b.motion == Motion::Free {
            V3::new(0.0, 0.0, -b.mass * GRAVITY)
        } else {
            V3::zeros()
        };
        s.sub.t[i] = V3::zeros();
    }
    apply_elements(m, s, &sc.fast_elements, sc.dt, true);
}

/// Apply the elements of `set` at the state's pose, over a step `dt` (s), into `s.f`,
/// `s.t`, or into the substeps' `Substeps::f`, `t`. The elements' `apply` are inlined
/// always: called from here and from `forces`, they were not, and the calls cost 3 % of a
/// run without subcycling.
fn apply_elements(m: &Model, s: &mut State, set: &ElementSet, dt: f64, substep: bool) {
    let k = Kinematics {
        x: &s.x,
        r: &s.r,
        v: &s.v,
        w: &s.w_world,
    };
    let mut out = if substep {
        Loads {
            f: &mut s.sub.f,
            t: &mut s.sub.t,
        }
    } else {
        Loads {
            f: &mut s.f,
            t: &mut s.t,
        }
    };
    for &j in &set.bushings {
        m.bushings[j].apply(&k, &mut s.bushings[j], &mut out, dt);
    }
    for &j in &set.axials {
        m.axials[j].apply(&k, dt, &mut s.axials[j], &mut out);
    }
    for &j in &set.couplers {
        m.couplers[j].apply(&k, &mut s.couplers[j], &mut out);
    }
    for &j in &set.wheels {
        m.wheels[j].apply(&k, dt, s.time, &mut s.wheels[j], &mut out);
    }
}

/// Two-rate stepping's exchange between the groups (`driver::Exchange`; the driver takes
/// the step): each boundary body keeps the fast elements' force at the step's start and its
/// pose before and after its drift, is placed along that drift at each substep, and
/// gathers the fast elements' impulse on it (trapezoid over the substeps), which its
/// closing kick takes (`close_slow`). Momentum is kept exactly: every impulse a fast
/// element gives a fast body, its boundary body takes.
fn exchange(m: &Model, s: &mut State, sc: &Subcycled, at: Exchange) {
    let h = sc.dt;
    match at {
        Exchange::Start => {
            for &i in &sc.boundary {
                s.sub.f_start[i] = s.sub.f[i];
                s.sub.t_start[i] = s.sub.t[i];
                s.sub.impulse[i] = 0.5 * h * s.sub.f[i];
                s.sub.angular[i] = 0.5 * h * s.sub.t[i];
                s.sub.x0[i] = s.x[i];
                s.sub.q0[i] = s.q[i];
            }
        }
        Exchange::SlowMoved => {
            for &i in &sc.boundary {
                s.sub.x1[i] = s.x[i];
                s.sub.q1[i] = s.q[i];
            }
        }
        // The boundary bodies where their drift puts them at substep k (at its end,
        // exactly where the step's drift did).
        Exchange::Place { k, n } => {
            for &i in &sc.boundary {
                let (x, q) = if k < n {
                    let tau = k as f64 * h;
                    let mut q = s.sub.q0[i] * UnitQuaternion::from_scaled_axis(tau * s.w[i]);
                    q.renormalize_fast();
                    (s.sub.x0[i] + tau * s.v[i], q)
                } else {
                    (s.sub.x1[i], s.sub.q1[i])
                };
                if m.bodies[i].motion == Motion::AxialOnly {
                    s.x[i].x = x.x;
                } else {
                    s.x[i] = x;
                    s.q[i] = q;
                    s.r[i] = q.to_rotation_matrix().into_inner();
                    s.w_world[i] = s.r[i] * s.w[i];
                }
            }
        }
        Exchange::Gather { k, n } => {
            let weight = if k < n { h } else { 0.5 * h };
            for &i in &sc.boundary {
                s.sub.impulse[i] += weight * s.sub.f[i];
                s.sub.angular[i] += weight * s.sub.t[i];
            }
        }
    }
}

/// The slow group's closing kick by `half` (s) with two-rate stepping: each slow body
/// kicks at the slow elements' force, and a boundary body takes the rest of the fast
/// elements' impulse over the step (its opening kick gave it `half` of their force at the
/// start).
fn close_slow(m: &Model, s: &mut State, sc: &Subcycled, half: f64) {
    for (i, b) in m.bodies.iter().enumerate() {
        if sc.is_fast[i] {
            continue;
        }
        let (f, t) = (s.f[i] - s.sub.f[i], s.t[i] - s.sub.t[i]);
        let (j, l) = (
            s.sub.impulse[i] - half * s.sub.f_start[i],
            s.sub.angular[i] - half * s.sub.t_start[i],
        );
        match b.motion {
            Motion::Fixed => {}
            Motion::AxialOnly => s.v[i].x += (half * f.x + j.x) / b.mass,
            Motion::Free => {
                s.v[i] += (half * f + j) / b.mass;
                let w = s.w[i];
                let tb = s.r[i].transpose() * t;
                let gyro = w.cross(&b.inertia.component_mul(&w));
                let lb = s.r[i].transpose() * l;
                s.w[i] += (half * (tb - gyro) + lb).component_div(&b.inertia);
                s.w_world[i] = s.r[i] * s.w[i];
            }
        }
    }
}

/// Velocity Verlet's kick of body `i` by `h` (s) at its force in `s.f`, `s.t`.
#[inline(always)]
fn kick_body(b: &super::elements::Body, s: &mut State, i: usize, h: f64) {
    let (f, t) = (s.f[i], s.t[i]);
    kick_at(b, s, i, h, f, t);
}

/// The same at the fast elements' force (`Substeps`).
#[inline(always)]
fn kick_with_sub(b: &super::elements::Body, s: &mut State, i: usize, h: f64) {
    let (f, t) = (s.sub.f[i], s.sub.t[i]);
    kick_at(b, s, i, h, f, t);
}

#[inline(always)]
fn kick_at(b: &super::elements::Body, s: &mut State, i: usize, h: f64, f: V3, t: V3) {
    match b.motion {
        Motion::Fixed => {}
        Motion::AxialOnly => s.v[i].x += h * f.x / b.mass,
        Motion::Free => {
            s.v[i] += h / b.mass * f;
            let w = s.w[i];
            let tb = s.r[i].transpose() * t;
            let gyro = w.cross(&b.inertia.component_mul(&w));
            s.w[i] += h * (tb - gyro).component_div(&b.inertia);
        }
    }
}

/// Velocity Verlet's drift of body `i` by `h` (s).
#[inline(always)]
fn drift_body(b: &super::elements::Body, s: &mut State, i: usize, h: f64) {
    match b.motion {
        Motion::Fixed => {}
        Motion::AxialOnly => s.x[i].x += h * s.v[i].x,
        Motion::Free => {
            s.x[i] += h * s.v[i];
            let mut q = s.q[i] * UnitQuaternion::from_scaled_axis(h * s.w[i]);
            q.renormalize_fast();
            s.q[i] = q;
            s.r[i] = q.to_rotation_matrix().into_inner();
            s.w_world[i] = s.r[i] * s.w[i];
        }
    }
}

/// What the elements did at the forces just evaluated (`Engine::observe`): the events of
/// stages first reached, contacts closed or opened, stops hit or released, faces
/// overridden, buckling onsets and derailments, each against what was last seen
/// (`Seen`), and the couplers' and wheelsets' running peaks. The force pass keeps none of
/// this, so the stability analysis can evaluate it on copies (`forces_at`).
fn observe(m: &Model, s: &mut State, ev: &mut Events) {
    let time = s.time;
    for &j in &m.front_devices {
        s.front_crush = s.front_crush.max(s.axials[j].d);
    }
    for (i, (e, st)) in m.axials.iter().zip(&s.axials).enumerate() {
        let seen = &mut s.seen.axials[i];
        if st.overridden && !seen.overridden {
            ev.push(time, EventKind::Overridden, Site::Axial(i));
        }
        for stage in seen.stage + 1..=st.h.max_stage {
            if let Some(kind) = EventKind::of_stage(&e.law, stage) {
                ev.push(time, kind, Site::Axial(i));
            }
        }
        let contact = matches!(
            e.kind,
            AxialKind::FrontDevice
                | AxialKind::ObstacleDevice
                | AxialKind::EndContact
                | AxialKind::InterfaceDevice
                | AxialKind::FaceContact
                | AxialKind::LateralStop
        );
        let now = loaded(e.kind, st.f);
        if contact && seen.loaded != now {
            let kind = match (e.kind, now) {
                (AxialKind::LateralStop, true) => EventKind::LateralStopHit,
                (AxialKind::LateralStop, false) => EventKind::LateralStopReleased,
                (_, true) => EventKind::ContactClosed,
                (_, false) => EventKind::ContactOpened,
            };
            ev.push(time, kind, Site::Axial(i));
        }
        *seen = SeenAxial::of(e.kind, st);
    }
    let onset_angle = m.criteria.onset_angle;
    for (i, (e, st)) in m.couplers.iter().zip(&s.couplers).enumerate() {
        for stage in s.seen.coupler_stages[i] + 1..=st.h.max_stage {
            if let Some(kind) = EventKind::of_stage(&e.law, stage) {
                ev.push(time, kind, Site::Coupler(i));
            }
        }
        s.seen.coupler_stages[i] = st.h.max_stage;
        let cs = &mut s.coupler_stats[i];
        if st.f > cs.max_force {
            cs.max_force = st.f;
            cs.time_of_max_force = time;
        }
        cs.min_force = cs.min_force.min(st.f);
        cs.max_deflection = cs.max_deflection.max(st.d);
        if st.hinge.yielded {
            cs.kink = st.hinge.kink_angle(e.length);
        }
        let mut turned = (0.0f64, 0.0, 0.0);
        let mut yawed = 0.0f64;
        for end in &st.ends {
            let (p, y) = (end.pitch.angle, end.yaw.angle);
            cs.max_pitch = cs.max_pitch.max(p.abs());
            cs.max_yaw = cs.max_yaw.max(y.abs());
            yawed = yawed.max(y.abs());
            let a = p.hypot(y);
            if a > turned.0 {
                turned = (a, p, y);
            }
        }
        // Onset: the law's buckling stage (a plateau, or the drawbar's hinge yielding), or
        // for a law that never buckles, the coupler yawing past the onset angle under
        // compression. Pitch alone is not buckling: the cars dive as they decelerate.
        let buckling = st.h.stage == staged::stage::BUCKLING;
        if cs.onset.is_none() && st.f > 0.0 && (buckling || yawed > onset_angle) {
            cs.onset = Some([time, st.f, turned.1, turned.2]);
            ev.push(time, EventKind::BucklingOnset, Site::Coupler(i));
        }
    }
    for (i, st) in s.wheels.iter().enumerate() {
        if st.derailed && !s.seen.derailed[i] {
            ev.push(time, EventKind::Derailed, Site::Wheel(i));
        }
        s.seen.derailed[i] = st.derailed;
    }
    for (j, ws) in m.wheelsets.iter().enumerate() {
        s.max_lateral[j] = s.max_lateral[j].max(s.x[ws.body].y.abs());
    }
}

#[inline]
fn kick(m: &Model, s: &mut State, h: f64) {
    for (i, b) in m.bodies.iter().enumerate() {
        kick_body(b, s, i, h);
    }
}

#[derive(Clone, Debug)]
pub struct Output {
    pub recording: Recording,
    /// Where each quantity is in the recording.
    pub channels: Channels,
    /// Each car body's speed and the front's force at a fine interval (`driver::Stream`).
    pub stream: crate::Stream,
    pub state: State,
    pub events: Events,
    pub reference: Reference,
    pub dt: f64,
    /// What ended the run before end_time, if anything did (its recording stops there).
    pub stop: Option<Stop>,
    /// When the collision was over (`driver::Settling`), if it was.
    pub over_at: Option<f64>,
}

impl Output {
    /// Events with element names.
    pub fn named_events<'a>(&'a self, m: &'a Model) -> impl Iterator<Item = (&'a Event, &'a str)> {
        self.events
            .list
            .iter()
            .map(move |e| (e, element_name(m, e.site)))
    }
}

impl crate::driver::Engine for Model {
    type State = State;
    type Reference = Reference;
    type Channels = Channels;
    fn clock(&self) -> &crate::clock::Clock {
        &self.clock
    }
    fn channel_list(ch: &Channels) -> &ChannelList {
        &ch.list
    }
    fn start(&self, ev: &mut Events) -> (State, Reference) {
        let mut s = State::new(self);
        forces_at(self, &mut s);
        observe(self, &mut s, ev);
        // The first force evaluation sets the elements' histories at the initial pose;
        // work counts from there.
        s.reset_work();
        let r0 = Reference {
            kinetic: s.balance_kinetic_energy(self),
            whole_step_kinetic: s.kinetic_energy(self),
            potential: s.potential_energy(self),
            stored: s.stored_energy(self),
        };
        (s, r0)
    }
    fn kick(&self, s: &mut State, group: Group, half: Half, h: f64) {
        // A closing kick leaves the world-frame spin the forces will read (an opening one
        // is followed by a drift, which sets it).
        let spin = |s: &mut State, i: usize| {
            if half == Half::Closing && self.bodies[i].motion == Motion::Free {
                s.w_world[i] = s.r[i] * s.w[i];
            }
        };
        match (group, &self.subcycling) {
            (Group::Slow, Some(sc)) if half == Half::Closing => close_slow(self, s, sc, h),
            (Group::Slow, Some(sc)) => {
                for (i, b) in self.bodies.iter().enumerate() {
                    if !sc.is_fast[i] {
                        kick_body(b, s, i, h);
                    }
                }
            }
            (Group::Fast, Some(sc)) => {
                for &i in &sc.fast {
                    kick_with_sub(&self.bodies[i], s, i, h);
                    spin(s, i);
                }
            }
            _ => {
                kick(self, s, h);
                if half == Half::Closing {
                    for (i, b) in self.bodies.iter().enumerate() {
                        if b.motion == Motion::Free {
                            s.w_world[i] = s.r[i] * s.w[i];
                        }
                    }
                }
            }
        }
    }
    fn drift(&self, s: &mut State, group: Group, h: f64) {
        match (group, &self.subcycling) {
            (Group::Fast, Some(sc)) => {
                for &i in &sc.fast {
                    drift_body(&self.bodies[i], s, i, h);
                }
            }
            (Group::Slow, Some(sc)) => {
                for (i, b) in self.bodies.iter().enumerate() {
                    if !sc.is_fast[i] {
                        drift_body(b, s, i, h);
                    }
                }
            }
            _ => {
                for (i, b) in self.bodies.iter().enumerate() {
                    drift_body(b, s, i, h);
                }
            }
        }
    }
    fn forces(&self, s: &mut State, group: Group, _: &mut Events) {
        match (group, &self.subcycling) {
            (Group::Fast, Some(sc)) => fast_forces(self, s, sc),
            _ => forces(self, s),
        }
    }
    fn observe(&self, s: &mut State, ev: &mut Events) {
        observe(self, s, ev);
    }
    fn substeps(&self) -> Option<(usize, f64)> {
        self.subcycling.as_ref().map(|sc| (sc.substeps, sc.dt))
    }
    fn exchange(&self, s: &mut State, at: Exchange) {
        if let Some(sc) = &self.subcycling {
            exchange(self, s, sc, at);
        }
    }
    fn set_clock(s: &mut State, time: f64, step: u64) {
        s.time = time;
        s.step = step;
    }
    fn check(&self, s: &State, ev: &mut Events) -> Result<Option<Stop>> {
        let at = crate::driver::At {
            time: s.time,
            step: s.step,
            dt: self.clock.dt,
        };
        let axials = self.axials.iter().zip(&s.axials).enumerate();
        let couplers = self.couplers.iter().zip(&s.couplers).enumerate();
        assert_eq!(
            self.reach.len(),
            axials.len() + couplers.len(),
            "a reach per element"
        );
        let elements = axials
            .map(|(i, (e, st))| (e.name.as_str(), st.d, Site::Axial(i)))
            .chain(couplers.map(|(i, (c, st))| (c.name.as_str(), st.d, Site::Coupler(i))))
            .zip(&self.reach)
            .map(|((name, d, site), reach)| (name, reach, d, site));
        let bodies = self.bodies.iter().enumerate().map(|(i, b)| {
            let q = [
                ("velocity", s.v[i].norm()),
                ("position", s.x[i].norm()),
                ("angular velocity", s.w[i].norm()),
            ];
            (b.name.as_str(), q)
        });
        // A car end crushes as far as its more crushed half; the front devices on a car
        // (a stack in parallel) as far as the most crushed.
        let cars = self.cars.iter().map(|c| {
            let d = |k: usize| s.axials[c.crush[k]].d.max(0.0);
            let devices = (c.devices.iter()).fold(0.0_f64, |a, &j| a.max(s.axials[j].d.max(0.0)));
            (
                c.name.as_str(),
                d(0).max(d(1)) + d(2).max(d(3)) + devices,
                c.length,
            )
        });
        if let Some(stop) = crate::driver::check(at, elements, cars, bodies, ev)? {
            return Ok(Some(stop));
        }
        Ok(self.overlap(s, at.time))
    }

    fn record(
        &self,
        ch: &Channels,
        s: &State,
        r0: &Reference,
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
        stream(self, s, out);
    }
    fn stream_width(&self) -> usize {
        self.cars.len() + 1
    }
    fn settling(&self, s: &State) -> crate::driver::Settling {
        let bodies = (self.bodies.iter().zip(&s.v))
            .map(|(b, v)| (!matches!(b.motion, Motion::Fixed)).then_some((b.mass, v.x)));
        crate::driver::Settling::new(
            [&self.front_devices, &self.obstacle_devices],
            |j| s.axials[j].f,
            s.kinetic_energy(self),
            bodies,
            self.units.motion(|b| self.bodies[b].mass * s.v[b].x),
        )
    }
}

impl Model {
    /// Two neighbouring car bodies that have closed past what their ends, devices and gaps
    /// can take while they still overlap sideways: they would pass through each other.
    pub fn overlap(&self, s: &State, time: f64) -> Option<Stop> {
        self.body_pairs.iter().find_map(|p| {
            let (a, b) = (s.x[p.ahead], s.x[p.behind]);
            let past = (p.s0 - (a.x - b.x)) - p.allowed;
            let sideways = (a.y - b.y).abs() < p.width;
            (past > 0.0 && sideways).then(|| {
                let (na, nb) = (&self.bodies[p.ahead].name, &self.bodies[p.behind].name);
                Stop {
                    kind: crate::StopKind::BodiesOverlap,
                    time,
                    element: format!("{na}/{nb}"),
                    value: past,
                    message: format!(
                        "car bodies {na} and {nb} overlap by {past:.2} m at {time:.3} s, past the {:.2} m \
                         their ends, devices and gaps can take (the model has no contact for what happens next)",
                        p.allowed
                    ),
                }
            })
        })
    }
}

/// Each car body's speed along x, then the front devices' summed force.
fn stream(m: &Model, s: &State, out: &mut Vec<f64>) {
    out.extend(m.cars.iter().map(|c| s.v[c.body].x));
    out.push(m.front_devices.iter().map(|&j| s.axials[j].f).sum());
}

/// Run the model to its end time. `cancel` is polled every step.
pub fn run(m: &Model, cancel: &AtomicBool) -> Result<Output> {
    let channels = Channels::of(m);
    let r = crate::driver::run(m, &channels, cancel)?;
    Ok(Output {
        recording: r.recording,
        channels,
        stream: r.stream,
        state: r.state,
        events: r.events,
        reference: r.reference,
        dt: m.clock.dt,
        stop: r.stop,
        over_at: r.over_at,
    })
}
