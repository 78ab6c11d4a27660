//! The longitudinal run's summary (`Result.summary()`) and the batch metrics read from it.

use serde::Serialize;

use super::{ElementKind, Model, Output};
use crate::laws::AxialLaw;
use crate::summary::{
    acceptance_columns, car_columns, coupler_columns, energy_columns, event_rows, front_columns,
    max_abs, summed_peak, Buffer, ByKind, CarMotion, CouplerPeaks, En15227, EnergyByUnit,
    EnergyShares, EventRow, FilteredPeaks, Metric, RunInfo, Shared, Stage,
};

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    #[serde(flatten)]
    pub run: RunInfo,
    pub couplers: Vec<Coupler>,
    pub front: Front,
    pub obstacle_devices: Vec<Part>,
    pub cars: Vec<CarMotion>,
    pub structures: Vec<Part>,
    pub end_contacts: Vec<Part>,
    /// The devices between car bodies (each interface's), m and N.
    pub interface_devices: Vec<Part>,
    /// Every car's side buffers.
    pub buffers: Vec<Buffer>,
    pub energy: Energy,
    pub en15227: En15227,
    pub events: Vec<EventRow>,
    pub events_dropped: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coupler {
    #[serde(flatten)]
    pub peaks: CouplerPeaks,
    /// Work done on it less the energy it still stores, J.
    pub energy_dissipated: f64,
}

/// An element's peak force (N) and deflection (m).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Part {
    pub name: String,
    pub max_force: f64,
    pub crush: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Front {
    /// Largest sum of the front devices' forces, N.
    pub max_force: f64,
    /// The same read through SAE J211's CFC 60, N (None without a fine enough stream).
    pub max_force_cfc60: Option<f64>,
    /// Largest crush of a front device, m.
    pub crush: f64,
    pub devices: Vec<Part>,
}

/// The energy account at the end, J (`balance_error` a fraction of the initial energy).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Energy {
    /// The kinetic energy at the start, ½mv² of every moving node (as in 3D).
    pub initial: f64,
    pub final_kinetic: f64,
    pub balance_kinetic: f64,
    pub stored: f64,
    pub dissipated: f64,
    pub dissipated_by_kind: ByKind,
    pub balance_error: f64,
    pub max_balance_error: f64,
    /// The work done on each car's elements and by its brakes, J, by unit.
    pub by_unit: EnergyByUnit,
}

impl Summary {
    pub fn of(m: &Model, out: &Output) -> Self {
        let (s, rec, ch) = (&out.state, &out.recording, &out.channels);
        let time = rec.row(ch.time);
        let peaks = FilteredPeaks::of(&out.stream, m.cars.len());
        let part = |i: usize| Part {
            name: m.elements[i].name.clone(),
            max_force: s.stats[i].max_force,
            crush: s.stats[i].max_deflection,
        };
        // What an element dissipated: its work less the change in what it stores (a
        // pre-compressed buffer, a tightened coupling, starts with some).
        let stored_change = |i: usize| {
            let (e, h) = (&m.elements[i], &s.history[i]);
            e.scale * (e.law.stored_energy(h) - e.law.initial_stored_energy(-e.gap))
        };
        let dissipated = |i: usize| s.element_work[i] - stored_change(i);
        let of_kind =
            |k: ElementKind| (0..m.elements.len()).filter(move |&i| m.elements[i].kind == k);
        let couplers = of_kind(ElementKind::Coupler)
            .map(|i| {
                let e = &m.elements[i];
                Coupler {
                    peaks: CouplerPeaks {
                        name: e.name.clone(),
                        max_force: s.stats[i].max_force,
                        time_of_max_force: s.stats[i].time_of_max_force,
                        max_stroke: s.stats[i].max_deflection,
                        max_tension: (-s.stats[i].min_force).max(0.0),
                        stage_reached: Stage::reached(
                            matches!(e.law, AxialLaw::StagedCoupler(_)),
                            s.history[i].max_stage,
                        ),
                    },
                    energy_dissipated: dissipated(i),
                }
            })
            .collect();
        let devices: Vec<Part> = of_kind(ElementKind::FrontDevice).map(part).collect();
        let front = Front {
            max_force_cfc60: peaks.as_ref().map(|p| p.front),
            max_force: summed_peak(
                rec.n_samples,
                of_kind(ElementKind::FrontDevice).map(|i| rec.row(ch.force.at(i, 0))),
            ),
            crush: devices
                .iter()
                .map(|d| d.crush)
                .reduce(f64::max)
                .unwrap_or(0.0),
            devices,
        };
        let cars: Vec<CarMotion> = m
            .cars
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let j = ch.moving[c.node].expect("a car is a moving node");
                let filtered = peaks.as_ref().map(|p| p.cars[i]);
                CarMotion::new(
                    &c.name,
                    c.unit,
                    time,
                    rec.row(ch.velocity.at(j, 0)),
                    filtered,
                    out.over_at,
                )
            })
            .collect();
        let structures: Vec<Part> = of_kind(ElementKind::Structure).map(part).collect();
        let mut by_kind = ByKind::default();
        for (i, e) in m.elements.iter().enumerate() {
            let total = by_kind.entry(e.kind.as_str());
            // Summed in this order (the total, the work, less the stored change).
            *total = *total + s.element_work[i] - stored_change(i);
        }
        let by_unit = energy_by_unit(m, s);
        *by_kind.entry("brakes") = s.brake_work.iter().sum();
        let last = |term: &str| rec.row(ch.energy(term))[rec.n_samples - 1];
        let energy = Energy {
            initial: out.initial_energy,
            final_kinetic: last("kinetic"),
            balance_kinetic: last("balance_kinetic"),
            stored: last("stored"),
            dissipated: last("dissipated"),
            dissipated_by_kind: by_kind,
            balance_error: last("balance_error"),
            max_balance_error: max_abs(rec.row(ch.energy("balance_error"))),
            by_unit,
        };
        // Every end that has a structure, against its own crush zone.
        let ends = m.cars.iter().flat_map(|c| {
            ["front", "rear"]
                .into_iter()
                .zip(c.crush_zones)
                .filter_map(|(end, zone)| {
                    let name = format!("{}.{end}", c.name);
                    let p = structures.iter().find(|p| p.name == name)?;
                    Some((name, p.crush, zone))
                })
        });
        let en15227 = En15227::new(
            &m.acceptance,
            cars.iter(),
            ends,
            out.over_at.is_some(),
            None,
            None,
        );
        Summary {
            run: RunInfo::new(
                &m.name,
                "longitudinal",
                &m.clock,
                time,
                out.state.step,
                out.stop.as_ref(),
                out.over_at,
                peaks.as_ref(),
            ),
            couplers,
            front,
            obstacle_devices: of_kind(ElementKind::ObstacleDevice).map(part).collect(),
            cars,
            structures,
            end_contacts: of_kind(ElementKind::EndContact)
                .map(|i| Part {
                    crush: s.stats[i].max_deflection.max(0.0),
                    ..part(i)
                })
                .collect(),
            interface_devices: of_kind(ElementKind::InterfaceDevice)
                .map(|i| Part {
                    crush: s.stats[i].max_deflection.max(0.0),
                    ..part(i)
                })
                .collect(),
            buffers: (m.buffers.iter())
                .map(|&i| Buffer {
                    name: m.elements[i].name.clone(),
                    max_force: s.stats[i].max_force,
                    max_stroke: s.stats[i].max_deflection.max(0.0),
                    energy_absorbed: {
                        let e = &m.elements[i];
                        let start = (-e.gap).max(0.0);
                        e.scale
                            * e.law
                                .loading_work(start, s.stats[i].max_deflection.max(start))
                    },
                    energy_dissipated: dissipated(i),
                })
                .collect(),
            energy,
            en15227,
            events: event_rows(out.named_events(m)),
            events_dropped: out.events.dropped,
        }
    }
}

/// Each element's work shared among the cars whose bodies or mounting bases it acts on
/// (`EnergyShares`); an obstacle's own devices count for the struck train only when they
/// are its cars'.
fn energy_by_unit(m: &Model, s: &super::State) -> EnergyByUnit {
    let mut owner: Vec<Option<usize>> = m.nodes.iter().map(|n| n.car).collect();
    for (c, car) in m.cars.iter().enumerate() {
        // A car's end structures tie its body to its mounting bases: those are its too.
        for &e in &car.ends {
            let el = &m.elements[e];
            for node in [el.front, el.rear] {
                owner[node].get_or_insert(c);
            }
        }
    }
    let mut shares = EnergyShares::new(m.cars.iter().map(|c| (c.name.as_str(), c.unit)));
    for (e, work) in m.elements.iter().zip(&s.element_work) {
        let (mut a, mut b) = (owner[e.front], owner[e.rear]);
        if e.kind == ElementKind::ObstacleDevice {
            let struck = |c: Option<usize>| c.filter(|&c| shares.unit_of(c) == 1);
            (a, b) = (struck(a), struck(b));
        }
        shares.add(a, b, *work);
    }
    for (b, work) in m.brakes.iter().zip(&s.brake_work) {
        if let Some(c) = owner[b.node] {
            shares.add_braking(c, *work);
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
        &self.cars[i]
    }
    fn en15227(&self) -> &En15227 {
        &self.en15227
    }
    fn energy_by_unit(&self) -> &EnergyByUnit {
        &self.energy.by_unit
    }
}

/// The columns of a batch's table, each read from the summary; `probe` (a summary of the
/// same model) lists the ends and units.
pub fn metrics(m: &Model, probe: &Summary) -> Vec<Metric<Summary>> {
    let mut t = vec![];
    let couplers = m.elements.iter().filter(|e| e.kind == ElementKind::Coupler);
    for (i, e) in couplers.enumerate() {
        t.extend(coupler_columns(&e.name, i));
    }
    t.extend(front_columns());
    for (i, c) in m.cars.iter().enumerate() {
        t.extend(car_columns(&c.name, i));
    }
    t.extend(acceptance_columns(probe));
    t.extend(energy_columns(probe, "- (fraction of the initial energy)"));
    t
}
