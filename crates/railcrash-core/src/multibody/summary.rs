//! The multibody run's summary (`MultibodyResult.summary()`) and the batch metrics read
//! from it: the longitudinal summary's couplers, front, cars and energy, plus coupler
//! angles and buckling onset, lateral buckling of the car bodies, underframe crush per
//! side, wheel lift, derailment and sawtooth buckling. SI units (angles in rad unless a key
//! ends in `_deg`).

use serde::Serialize;

use super::channels::Channels;
use super::elements::AxialKind;
use super::{Model, Output, State};
use crate::laws::AxialLaw;
use crate::recording::Recording;
use crate::summary::{
    acceptance_columns, car_columns, coupler_columns, energy_columns, event_rows, front_columns,
    max_abs, max_of, summed_peak, Buffer, ByKind, CarMotion, CouplerPeaks, En15227, EnergyByUnit,
    EnergyShares, EventRow, FilteredPeaks, Metric, RunInfo, Shared, Stage, WheelLift, VERDICT_UNIT,
};

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    #[serde(flatten)]
    pub run: RunInfo,
    pub couplers: Vec<Coupler>,
    pub front: Front,
    pub cars: Vec<Car>,
    pub wheelsets: Vec<Wheelset>,
    pub en15227: En15227,
    pub derailed_wheelsets: Vec<String>,
    pub connections: Vec<Connection>,
    pub buckled_connections: Vec<String>,
    pub sawtooth: Sawtooth,
    /// Every car's side buffers (peaks from the samples).
    pub buffers: Vec<Buffer>,
    /// Device heads that met face to face (`scenario::Face`; absent when none do).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub face_contacts: Vec<FaceContact>,
    /// What mass scaling added (None: no mass scaling).
    pub mass_scaling: Option<MassScaling>,
    /// Two-rate stepping, as it stepped (absent without it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subcycling: Option<Subcycling>,
    pub energy: Energy,
    pub events: Vec<EventRow>,
    pub events_dropped: u64,
}

/// Two device heads' face contact, `<train head>|<struck head>`: its largest force
/// (samples), N; the largest vertical offset of the faces' centres while they pushed and
/// the offset at which they part (their half-heights together), m; and whether one head
/// rode over the other (lost its vertical overlap while loaded).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FaceContact {
    pub name: String,
    pub max_force: f64,
    pub max_vertical_offset: f64,
    pub override_offset: f64,
    pub overridden: bool,
}

/// Two-rate stepping as it stepped (`scenario.subcycling`): the model's step and the
/// substeps inside it, s, and the bodies that took them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Subcycling {
    pub dt: f64,
    pub substeps: usize,
    pub substep: f64,
    pub bodies: Vec<String>,
}

impl Subcycling {
    pub fn of(m: &Model) -> Option<Self> {
        let sc = m.subcycling.as_ref()?;
        Some(Subcycling {
            dt: m.clock.dt,
            substeps: sc.substeps,
            substep: sc.dt,
            bodies: sc.fast.iter().map(|&i| m.bodies[i].name.clone()).collect(),
        })
    }
}

/// What mass scaling added (`scenario.mass_scaling`), as explicit crash codes report it:
/// the stable step it brought bodies up to (s), the mass added (kg) and its share of the
/// model's, and each scaled body's additions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MassScaling {
    pub target_dt: f64,
    pub added_mass: f64,
    pub added_mass_share: f64,
    pub bodies: Vec<super::model::AddedMass>,
}

impl MassScaling {
    pub fn of(m: &Model) -> Option<Self> {
        let ms = m.mass_scaling.as_ref()?;
        Some(MassScaling {
            target_dt: ms.target_dt,
            added_mass: ms.added(),
            added_mass_share: ms.added() / ms.original_total,
            bodies: ms.bodies.clone(),
        })
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coupler {
    #[serde(flatten)]
    pub peaks: CouplerPeaks,
    pub buckling_onset: Option<Onset>,
    /// Largest pitch of the bar to either car, rad.
    pub pitch_max: f64,
    /// Largest yaw of the bar to either car, rad.
    pub yaw_max: f64,
    /// The drawbar's plastic hinge angle, degrees.
    pub drawbar_kink_deg: f64,
    /// Largest compressive load between its two cars (samples), N: the coupler's and, once
    /// the car bodies meet, their end contact's (`interfaces[].end_contact`) together.
    pub max_interface_load: f64,
}

/// When and how a compressed coupler began to buckle: s, N and degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Onset {
    pub time: f64,
    pub force: f64,
    pub pitch_deg: f64,
    pub yaw_deg: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Front {
    /// Largest sum of the front devices' forces, N.
    pub max_force: f64,
    /// The same read through SAE J211's CFC 60, N (None without a fine enough stream).
    pub max_force_cfc60: Option<f64>,
    /// Largest crush of a front device, m.
    pub crush: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Car {
    #[serde(flatten)]
    pub motion: CarMotion,
    /// Largest lateral offset between the front and rear mounting bases, m.
    pub lateral_buckling: f64,
    /// Its sign (+1: the front base further left).
    pub lateral_buckling_sign: f64,
    /// Largest lateral displacement of the car body, m.
    pub max_lateral: f64,
    pub underframe_crush: UnderframeCrush,
    /// rad
    pub yaw_max: f64,
    /// Largest lateral displacement of one of its wheelsets on the track, m.
    pub max_wheelset_lateral: f64,
    pub derailed: bool,
}

/// Largest crush of each end's side (m) and its underframe's vertical deflection (m).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UnderframeCrush {
    pub front_left: f64,
    pub front_right: f64,
    pub rear_left: f64,
    pub rear_right: f64,
    pub front_vertical: f64,
    pub rear_vertical: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Wheelset {
    pub name: String,
    /// The body its axle boxes hang from: its bogie (`M2-B1`) or a two-axle car's body.
    pub frame: String,
    /// Largest lift of the left and right wheel above the rail top, m.
    pub max_lift: Vec<f64>,
    /// Largest lateral displacement on the track, m.
    pub max_lateral: f64,
    /// Largest ratio of lateral to vertical wheel force, -.
    pub max_y_over_q: f64,
    /// Longest time above the Nadal limit, s.
    pub max_nadal_time: f64,
    /// Longest distance rolled above it, m.
    pub max_climb_distance: f64,
    /// A spell above the Nadal limit lasted `nadal_time` or more.
    pub nadal_exceeded: bool,
    /// A wheel lifted past its flange height.
    pub derailed: bool,
    /// The left and right wheel's vertical force on the rail at the end, N.
    pub final_load: Vec<f64>,
    /// When the first of its wheels did, s.
    pub derail_time: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Connection {
    pub name: String,
    /// The car ahead and the car behind.
    pub cars: Vec<String>,
    /// Largest yaw of the coupler to either car, rad.
    pub max_yaw: f64,
    /// Largest lateral offset between the two mounting bases, m.
    pub max_offset: f64,
    /// Either passed the scenario's `criteria`.
    pub buckled: bool,
}

/// Two or more neighbouring buckled connections.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sawtooth {
    pub detected: bool,
    pub connections: Vec<String>,
    pub cars: Vec<String>,
}

/// The energy account at the end, J (`balance_error` a fraction of the energy put in).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Energy {
    /// The kinetic energy at the start, ½mv² of every moving body (as in 1D).
    pub initial: f64,
    pub final_kinetic: f64,
    pub balance_kinetic: f64,
    pub stored: f64,
    pub dissipated: f64,
    pub potential_change: f64,
    pub external_work: f64,
    /// Work taken by each kind of element (stored and dissipated together).
    pub work_by_kind: ByKind,
    pub balance_error: f64,
    pub max_balance_error: f64,
    /// The work done on each car's elements and by its brakes, J, by unit.
    pub by_unit: EnergyByUnit,
}

impl Summary {
    pub fn of(m: &Model, out: &Output) -> Self {
        let (s, rec, ch) = (&out.state, &out.recording, &out.channels);
        let time = rec.row(ch.time);
        let couplers = couplers(m, s, rec, ch);
        let of_kind = |k: AxialKind| {
            (0..m.axials.len())
                .filter(move |&i| m.axials[i].kind == k)
                .map(|i| ch.faces[i].expect("a device is a face"))
        };
        let peaks = FilteredPeaks::of(&out.stream, m.cars.len());
        let front = Front {
            max_force_cfc60: peaks.as_ref().map(|p| p.front),
            max_force: summed_peak(
                rec.n_samples,
                of_kind(AxialKind::FrontDevice).map(|j| rec.row(ch.face.at(j, 0))),
            ),
            // Over every step, as the longitudinal summary's.
            crush: s.front_crush,
        };
        let wheelsets = wheelsets(m, s);
        let cars = cars(m, rec, ch, &wheelsets, peaks.as_ref(), out.over_at);
        let connections = connections(m, s, rec, ch);
        let flange = m.wheels.first().map_or(0.0, |w| w.flange_height);
        let lift_limit = m.acceptance.wheel_lift_fraction * flange;
        let peak_lift = |w: &Wheelset| w.max_lift[0].max(w.max_lift[1]);
        let wheel_lift = WheelLift {
            wheel_lift_limit: lift_limit,
            max_wheel_lift: wheelsets
                .iter()
                .map(peak_lift)
                .fold(f64::NEG_INFINITY, f64::max),
            within_limit: wheelsets.iter().all(|w| peak_lift(w) <= lift_limit),
        };
        let face_contacts: Vec<FaceContact> = (0..m.axials.len())
            .filter(|&i| m.axials[i].kind == AxialKind::FaceContact)
            .map(|i| {
                let j = ch.faces[i].expect("a face contact is a face");
                let g = m.axials[i].face.expect("a face contact has faces");
                FaceContact {
                    name: m.axials[i].name.clone(),
                    max_force: max_of(rec.row(ch.face.at(j, 0))),
                    max_vertical_offset: s.axials[i].max_rise,
                    override_offset: g.half_height[0] + g.half_height[1],
                    overridden: s.axials[i].overridden,
                }
            })
            .collect();
        let ends = cars.iter().zip(&m.cars).flat_map(|(c, parts)| {
            let u = &c.underframe_crush;
            [
                (
                    format!("{}.front", c.motion.name),
                    u.front_left.max(u.front_right),
                    parts.crush_zones[0],
                ),
                (
                    format!("{}.rear", c.motion.name),
                    u.rear_left.max(u.rear_right),
                    parts.crush_zones[1],
                ),
            ]
        });
        let en15227 = En15227::new(
            &m.acceptance,
            cars.iter().map(|c| &c.motion),
            ends,
            out.over_at.is_some(),
            Some(wheel_lift),
            (!face_contacts.is_empty()).then(|| {
                (face_contacts.iter())
                    .filter(|f| f.overridden)
                    .map(|f| f.name.clone())
                    .collect()
            }),
        );
        let r = &out.reference;
        let mut work_by_kind = ByKind::default();
        *work_by_kind.entry("couplers") = s.couplers.iter().map(|c| c.work).sum();
        *work_by_kind.entry("suspension") = s.bushings.iter().map(|b| b.work).sum();
        *work_by_kind.entry("wheel_rail") = s.wheels.iter().map(|w| w.work).sum();
        *work_by_kind.entry("brakes") = s.brake_work.iter().sum();
        for (a, st) in m.axials.iter().zip(&s.axials) {
            *work_by_kind.entry(a.kind.as_str()) += st.work;
        }
        let last = |term: &str| rec.row(ch.energy(term))[rec.n_samples - 1];
        let energy = Energy {
            initial: r.whole_step_kinetic,
            final_kinetic: s.kinetic_energy(m),
            balance_kinetic: last("balance_kinetic"),
            stored: s.stored_energy(m) - r.stored,
            dissipated: last("dissipated"),
            potential_change: s.potential_energy(m) - r.potential,
            external_work: s.external_work,
            work_by_kind,
            balance_error: r.error(m, s),
            max_balance_error: max_abs(rec.row(ch.energy("balance_error"))),
            by_unit: energy_by_unit(m, s),
        };
        Summary {
            run: RunInfo::new(
                &m.name,
                "multibody",
                &m.clock,
                time,
                out.state.step,
                out.stop.as_ref(),
                out.over_at,
                peaks.as_ref(),
            ),
            couplers,
            front,
            derailed_wheelsets: wheelsets
                .iter()
                .filter(|w| w.derailed)
                .map(|w| w.name.clone())
                .collect(),
            buckled_connections: connections
                .iter()
                .filter(|c| c.buckled)
                .map(|c| c.name.clone())
                .collect(),
            sawtooth: Sawtooth::of(&connections, m),
            buffers: (m.buffers.iter())
                .map(|&i| {
                    let (a, st) = (&m.axials[i], &s.axials[i]);
                    let j = ch.faces[i].expect("a buffer is a face");
                    // Its work counts from the initial pose, where a pre-compressed
                    // buffer already stores some.
                    let stored = a.law.stored_energy(&st.h) - a.law.initial_stored_energy(-a.gap);
                    let (start, max_stroke) =
                        ((-a.gap).max(0.0), max_of(rec.row(ch.face.at(j, 1))));
                    Buffer {
                        name: a.name.clone(),
                        max_force: max_of(rec.row(ch.face.at(j, 0))),
                        max_stroke: max_stroke.max(0.0),
                        energy_absorbed: a.scale * a.law.loading_work(start, max_stroke.max(start)),
                        energy_dissipated: st.work - a.scale * stored,
                    }
                })
                .collect(),
            mass_scaling: MassScaling::of(m),
            subcycling: Subcycling::of(m),
            face_contacts,
            connections,
            wheelsets,
            cars,
            en15227,
            energy,
            events: event_rows(out.named_events(m)),
            events_dropped: out.events.dropped,
        }
    }
}

fn couplers(m: &Model, s: &State, rec: &Recording, ch: &Channels) -> Vec<Coupler> {
    m.couplers
        .iter()
        .enumerate()
        .zip(&s.coupler_stats)
        .zip(&s.couplers)
        .map(|(((i, c), st), cs)| Coupler {
            max_interface_load: interface_load(m, rec, ch, i),
            peaks: CouplerPeaks {
                name: c.name.clone(),
                max_force: st.max_force,
                time_of_max_force: st.time_of_max_force,
                max_stroke: st.max_deflection,
                max_tension: (-st.min_force).max(0.0),
                stage_reached: Stage::reached(
                    matches!(c.law, AxialLaw::StagedCoupler(_)),
                    cs.h.max_stage,
                ),
            },
            buckling_onset: st.onset.map(|o| Onset {
                time: o[0],
                force: o[1],
                pitch_deg: o[2].to_degrees(),
                yaw_deg: o[3].to_degrees(),
            }),
            pitch_max: st.max_pitch,
            yaw_max: st.max_yaw,
            drawbar_kink_deg: st.kink.to_degrees(),
        })
        .collect()
}

/// Largest sum over the samples of coupler `i`'s force and its car bodies' end contacts'
/// (the contacts named `<coupler>.ends.<side>`), N.
fn interface_load(m: &Model, rec: &Recording, ch: &Channels, i: usize) -> f64 {
    let prefix = format!("{}.ends", m.couplers[i].name);
    let contacts: Vec<&[f64]> = (0..m.axials.len())
        .filter(|&j| m.axials[j].kind == AxialKind::EndContact)
        .filter(|&j| m.axials[j].name.starts_with(&prefix))
        .filter_map(|j| ch.faces[j].map(|f| rec.row(ch.face.at(f, 0))))
        .collect();
    let coupler = rec.row(ch.coupler.at(i, 0));
    (0..coupler.len())
        .map(|k| contacts.iter().fold(coupler[k], |f, c| f + c[k]))
        .fold(f64::NEG_INFINITY, f64::max)
}

fn wheelsets(m: &Model, s: &State) -> Vec<Wheelset> {
    m.wheelsets
        .iter()
        .zip(&s.max_lateral)
        .map(|(w, &max_lateral)| {
            let [l, r] = w.wheels.map(|i| &s.wheels[i]);
            let nadal = m.wheels[w.wheels[0]].nadal_time;
            let max_nadal_time = l.max_over_nadal.max(r.max_over_nadal);
            let derail_time = [l, r]
                .iter()
                .filter(|x| x.derailed)
                .map(|x| x.derail_time)
                .reduce(f64::min);
            Wheelset {
                name: w.name.clone(),
                frame: m.bodies[w.frame].name.clone(),
                max_lift: vec![l.max_lift, r.max_lift],
                max_lateral,
                max_y_over_q: l.max_y_over_q.max(r.max_y_over_q),
                max_nadal_time,
                max_climb_distance: l.max_climb_distance.max(r.max_climb_distance),
                nadal_exceeded: max_nadal_time >= nadal && nadal > 0.0,
                derailed: derail_time.is_some(),
                final_load: vec![l.q_force, r.q_force],
                derail_time,
            }
        })
        .collect()
}

/// Each car's motion, lateral buckling, crush and its wheelsets' worst.
fn cars(
    m: &Model,
    rec: &Recording,
    ch: &Channels,
    wheelsets: &[Wheelset],
    peaks: Option<&FilteredPeaks>,
    over_at: Option<f64>,
) -> Vec<Car> {
    let time = rec.row(ch.time);
    m.cars
        .iter()
        .enumerate()
        .map(|(i, car)| {
            let front_y = rec.row(ch.car_end(i, 0, "base_y"));
            let rear_y = rec.row(ch.car_end(i, 1, "base_y"));
            // The first largest |front - rear| and its sign (numpy's argmax and sign).
            let (mut buckling, mut sign) = (f64::NEG_INFINITY, 0.0);
            for (f, r) in front_y.iter().zip(rear_y) {
                if (f - r).abs() > buckling {
                    buckling = (f - r).abs();
                    sign = if f - r == 0.0 { 0.0 } else { (f - r).signum() };
                }
            }
            let crush = |end, side| max_of(rec.row(ch.crush(i, end, side)));
            let mine = wheelsets
                .iter()
                .zip(&m.wheelsets)
                .filter(|(_, w)| car.wheelsets.contains(&w.body))
                .map(|(ws, _)| ws);
            Car {
                motion: CarMotion::new(
                    &car.name,
                    car.unit,
                    time,
                    rec.row(ch.car(i, "velocity")),
                    peaks.map(|p| p.cars[i]),
                    over_at,
                ),
                lateral_buckling: buckling,
                lateral_buckling_sign: sign,
                max_lateral: max_abs(rec.row(ch.car(i, "y"))),
                underframe_crush: UnderframeCrush {
                    front_left: crush(0, 0),
                    front_right: crush(0, 1),
                    rear_left: crush(1, 0),
                    rear_right: crush(1, 1),
                    front_vertical: max_abs(rec.row(ch.car_end(i, 0, "underframe_z"))),
                    rear_vertical: max_abs(rec.row(ch.car_end(i, 1, "underframe_z"))),
                },
                yaw_max: max_abs(rec.row(ch.car(i, "yaw"))),
                max_wheelset_lateral: mine
                    .clone()
                    .map(|w| w.max_lateral)
                    .reduce(f64::max)
                    .unwrap_or(0.0),
                derailed: mine.clone().any(|w| w.derailed),
            }
        })
        .collect()
}

/// Each coupler's connection of two cars and whether it buckled (`criteria`).
fn connections(m: &Model, s: &State, rec: &Recording, ch: &Channels) -> Vec<Connection> {
    let car_of = |base: usize| {
        m.cars
            .iter()
            .position(|car| car.bases.contains(&base))
            .expect("a coupler joins two cars' bases")
    };
    let crit = &m.criteria;
    m.couplers
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let (a, b) = (car_of(c.a), car_of(c.b));
            // Lateral buckling: the yaw of the coupler to either car, its peak over every
            // step (the coupler's `yaw_max`; a pitching coupler is not a buckled
            // connection, its pitch is reported as pitch_max).
            let max_yaw = s.coupler_stats[i].max_yaw;
            let (ra, fb) = (
                rec.row(ch.car_end(a, 1, "base_y")),
                rec.row(ch.car_end(b, 0, "base_y")),
            );
            let max_offset = ra
                .iter()
                .zip(fb)
                .fold(f64::NEG_INFINITY, |x, (p, q)| x.max((p - q).abs()));
            Connection {
                name: c.name.clone(),
                cars: vec![m.cars[a].name.clone(), m.cars[b].name.clone()],
                max_yaw,
                max_offset,
                buckled: max_yaw > crit.buckled_angle || max_offset > crit.buckled_offset,
            }
        })
        .collect()
}

impl Sawtooth {
    /// Runs of two or more neighbouring buckled connections and the cars they join (in the
    /// train's order).
    fn of(connections: &[Connection], m: &Model) -> Self {
        let mut runs: Vec<Vec<&Connection>> = vec![];
        for (i, c) in connections.iter().enumerate() {
            if !c.buckled {
                continue;
            }
            match runs.last_mut() {
                Some(run) if i > 0 && connections[i - 1].buckled => run.push(c),
                _ => runs.push(vec![c]),
            }
        }
        runs.retain(|r| r.len() >= 2);
        let joined = |car: &str| {
            runs.iter()
                .flatten()
                .any(|c| c.cars.iter().any(|n| n == car))
        };
        Sawtooth {
            detected: !runs.is_empty(),
            connections: runs.iter().flatten().map(|c| c.name.clone()).collect(),
            cars: m
                .cars
                .iter()
                .filter(|car| joined(&car.name))
                .map(|car| car.name.clone())
                .collect(),
        }
    }
}

/// Each element's work shared among the cars whose bodies it acts on (`EnergyShares`);
/// an obstacle's own devices count for the struck train only when they are its cars'.
fn energy_by_unit(m: &Model, s: &State) -> EnergyByUnit {
    let mut owner: Vec<Option<usize>> = vec![None; m.bodies.len()];
    for (c, car) in m.cars.iter().enumerate() {
        let parts = [car.body]
            .into_iter()
            .chain(car.bogies.iter().copied())
            .chain(car.wheelsets.iter().copied());
        for b in parts.chain(car.bases) {
            owner[b] = Some(c);
        }
    }
    let mut shares = EnergyShares::new(m.cars.iter().map(|c| (c.name.as_str(), c.unit)));
    for (b, st) in m.bushings.iter().zip(&s.bushings) {
        shares.add(owner[b.a], owner[b.b], st.work);
    }
    for (c, st) in m.couplers.iter().zip(&s.couplers) {
        shares.add(owner[c.a], owner[c.b], st.work);
    }
    for (a, st) in m.axials.iter().zip(&s.axials) {
        let (mut x, mut y) = (owner[a.a], owner[a.b]);
        if a.kind == AxialKind::ObstacleDevice {
            let struck = |c: Option<usize>| c.filter(|&c| shares.unit_of(c) == 1);
            (x, y) = (struck(x), struck(y));
        }
        shares.add(x, y, st.work);
    }
    for (w, st) in m.wheels.iter().zip(&s.wheels) {
        shares.add(owner[w.body], None, st.work);
    }
    for (b, work) in m.brakes.iter().zip(&s.brake_work) {
        match owner[b.wheelset] {
            Some(c) => shares.add_braking(c, *work),
            None => shares.add(None, None, *work),
        }
    }
    shares.finish()
}

impl Shared for Summary {
    fn coupler(&self, i: usize) -> &CouplerPeaks {
        &self.couplers[i].peaks
    }
    fn front(&self) -> [f64; 2] {
        [self.front.max_force, self.front.crush]
    }
    fn energy_end(&self) -> [f64; 3] {
        let e = &self.energy;
        [e.final_kinetic, e.dissipated, e.balance_error]
    }
    fn car(&self, i: usize) -> &CarMotion {
        &self.cars[i].motion
    }
    fn en15227(&self) -> &En15227 {
        &self.en15227
    }
    fn energy_by_unit(&self) -> &EnergyByUnit {
        &self.energy.by_unit
    }
}

type M = Metric<Summary>;

/// The columns of a batch's table, each read from the summary; `probe` (a summary of the
/// same model) lists the ends and units.
pub fn metrics(m: &Model, probe: &Summary) -> Vec<Metric<Summary>> {
    let mut t = vec![];
    for (i, c) in m.couplers.iter().enumerate() {
        let name = |q: &str| format!("couplers.{}.{q}", c.name);
        t.extend(coupler_columns(&c.name, i));
        t.extend([
            M::new(name("pitch_max"), "rad", i, |s, i| s.couplers[i].pitch_max),
            M::new(name("yaw_max"), "rad", i, |s, i| s.couplers[i].yaw_max),
            M::new(name("onset_force"), "N", i, |s, i| {
                onset(s, i).map_or(f64::NAN, |o| o.force)
            }),
            M::new(name("onset_time"), "s", i, |s, i| {
                onset(s, i).map_or(f64::NAN, |o| o.time)
            }),
        ]);
    }
    t.extend(front_columns());
    for (i, c) in m.cars.iter().enumerate() {
        let name = |q: &str| format!("cars.{}.{q}", c.name);
        t.extend(car_columns(&c.name, i));
        t.extend([
            M::new(name("lateral_buckling"), "m", i, |s, i| {
                s.cars[i].lateral_buckling
            }),
            M::new(name("yaw_max"), "rad", i, |s, i| s.cars[i].yaw_max),
        ]);
    }
    for (i, w) in m.wheelsets.iter().enumerate() {
        let name = |q: &str| format!("wheelsets.{}.{q}", w.name);
        t.extend([
            M::new(name("max_lift"), "m", i, |s, i| {
                s.wheelsets[i].max_lift[0].max(s.wheelsets[i].max_lift[1])
            }),
            M::new(name("max_lateral"), "m", i, |s, i| {
                s.wheelsets[i].max_lateral
            }),
            M::new(name("derailed"), VERDICT_UNIT, i, |s, i| {
                f64::from(u8::from(s.wheelsets[i].derailed))
            }),
        ]);
    }
    t.extend([
        M::new("derailed_wheelsets".into(), "count", 0, |s, _| {
            s.derailed_wheelsets.len() as f64
        }),
        M::new("max_wheel_lift".into(), "m", 0, |s, _| {
            s.en15227
                .wheel_lift
                .as_ref()
                .map_or(f64::NAN, |w| w.max_wheel_lift)
        }),
        M::new("max_lateral_buckling".into(), "m", 0, |s, _| {
            s.cars
                .iter()
                .map(|c| c.lateral_buckling)
                .fold(0.0, f64::max)
        }),
        M::new("sawtooth.detected".into(), VERDICT_UNIT, 0, |s, _| {
            f64::from(u8::from(s.sawtooth.detected))
        }),
    ]);
    t.extend(acceptance_columns(probe));
    t.extend(energy_columns(probe, "- (fraction of the energy put in)"));
    t
}

fn onset(s: &Summary, i: usize) -> Option<&Onset> {
    s.couplers[i].buckling_onset.as_ref()
}
