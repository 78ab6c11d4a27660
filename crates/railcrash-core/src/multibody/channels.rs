//! The multibody recording: its channels, declared once as blocks (`Channels`), and the
//! recorder that writes a sample through them.

use crate::recording::{position_in, ranks, Block, ChannelList, Quantity};

use super::elements::AxialKind;
use super::model::Model;
use super::state::{Reference, State};

/// The energy terms of the recording, in order (`energy:<term>`).
pub const ENERGY_TERMS: [Quantity; 8] = [
    ("kinetic", "J"),
    ("potential", "J"),
    ("stored", "J"),
    ("work", "J"),
    ("dissipated", "J"),
    ("external", "J"),
    ("balance_error", "- (fraction of the energy put in)"),
    ("balance_kinetic", "J"),
];

/// The recording's channels, declared once (each name's unit is SI): time; per coupler
/// its force, stroke, stage and the bar's pitch and yaw to car a and car b; per car the
/// body's position, attitude and speed; per car end (`M1.front`) its mounting base's
/// lateral position and yaw on the body and the underframe's vertical deflection; per end
/// side (`M1.front.left`) its crush; per wheel its lift; per wheelset its lateral position,
/// then its spin about the track's y axis (rad/s); per device and car-end contact its force
/// and deflection; the energy terms. The recorder writes through these blocks and a batch
/// reads by them.
#[derive(Clone, Debug, PartialEq)]
pub struct Channels {
    pub list: ChannelList,
    pub time: usize,
    pub coupler: Block,
    pub car: Block,
    pub car_end: Block,
    pub crush: Block,
    pub lift: Block,
    pub lateral: Block,
    pub spin: Block,
    pub face: Block,
    pub energy: Block,
    /// Each axial element's index among the faces (None: not a device or contact).
    pub faces: Vec<Option<usize>>,
}

/// The quantities of a car's block, in order.
pub const CAR_QUANTITIES: [Quantity; 7] = [
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    ("roll", "rad"),
    ("pitch", "rad"),
    ("yaw", "rad"),
    ("velocity", "m/s"),
];
/// The quantities of a coupler's block (`a`: the end on the car ahead).
pub const COUPLER_QUANTITIES: [Quantity; 7] = [
    ("force", "N"),
    ("deflection", "m"),
    ("stage", "stage number"),
    ("pitch_a", "rad"),
    ("yaw_a", "rad"),
    ("pitch_b", "rad"),
    ("yaw_b", "rad"),
];
/// The quantities of a car end's block (its items: each car's front, then rear).
pub const CAR_END_QUANTITIES: [Quantity; 3] =
    [("base_y", "m"), ("base_yaw", "rad"), ("underframe_z", "m")];

impl Channels {
    pub fn of(m: &Model) -> Self {
        let mut list = ChannelList::default();
        let ends: Vec<String> = m
            .cars
            .iter()
            .flat_map(|c| ["front", "rear"].map(|e| format!("{}.{e}", c.name)))
            .collect();
        let sides: Vec<String> = ends
            .iter()
            .flat_map(|e| ["left", "right"].map(|s| format!("{e}.{s}")))
            .collect();
        let time = list.single(("time", "s"));
        let coupler = list.block(
            &COUPLER_QUANTITIES,
            m.couplers.iter().map(|c| c.name.as_str()),
        );
        let car = list.block(&CAR_QUANTITIES, m.cars.iter().map(|c| c.name.as_str()));
        let car_end = list.block(&CAR_END_QUANTITIES, &ends);
        let crush = list.block(&[("crush", "m")], &sides);
        let lift = list.block(&[("lift", "m")], m.wheels.iter().map(|w| w.name.as_str()));
        let wheelsets = || m.wheelsets.iter().map(|w| w.name.as_str());
        let lateral = list.block(&[("lateral", "m")], wheelsets());
        let spin = list.block(&[("spin", "rad/s")], wheelsets());
        let face = list.block(
            &[("force", "N"), ("deflection", "m")],
            m.axials
                .iter()
                .filter(|a| is_face(a.kind))
                .map(|a| a.name.as_str()),
        );
        let energy = list.terms("energy", &ENERGY_TERMS);
        let faces = ranks(m.axials.iter().map(|a| is_face(a.kind)));
        Channels {
            list,
            time,
            coupler,
            car,
            car_end,
            crush,
            lift,
            lateral,
            spin,
            face,
            energy,
            faces,
        }
    }

    /// The channel of car `i`'s quantity `name` (one of `CAR_QUANTITIES`).
    pub fn car(&self, i: usize, name: &str) -> usize {
        self.car.at(i, position_in(&CAR_QUANTITIES, name))
    }

    /// The channel of coupler `i`'s quantity `name` (one of `COUPLER_QUANTITIES`).
    pub fn coupler(&self, i: usize, name: &str) -> usize {
        self.coupler.at(i, position_in(&COUPLER_QUANTITIES, name))
    }

    /// The channel of car `i`'s end `end` (0: front, 1: rear) quantity `name` (one of
    /// `CAR_END_QUANTITIES`).
    pub fn car_end(&self, i: usize, end: usize, name: &str) -> usize {
        self.car_end
            .at(2 * i + end, position_in(&CAR_END_QUANTITIES, name))
    }

    /// The channel of the crush of car `i`'s end `end` (0: front, 1: rear) on `side` (0:
    /// left, 1: right).
    pub fn crush(&self, i: usize, end: usize, side: usize) -> usize {
        self.crush.at(4 * i + 2 * end + side, 0)
    }

    /// A recording of `m`'s channels too large to keep is refused (naming
    /// `output_interval`), before a run is announced.
    pub fn check_size(m: &Model) -> crate::error::Result<()> {
        crate::recording::Recording::check_size(Channels::of(m).list.names.len(), &m.clock)
    }

    /// The channel of energy term `name` (one of `ENERGY_TERMS`).
    pub fn energy(&self, name: &str) -> usize {
        self.energy.at(position_in(&ENERGY_TERMS, name), 0)
    }
}

fn is_face(k: AxialKind) -> bool {
    matches!(
        k,
        AxialKind::FrontDevice
            | AxialKind::ObstacleDevice
            | AxialKind::EndContact
            | AxialKind::InterfaceDevice
            | AxialKind::Buffer
            | AxialKind::FaceContact
    )
}

/// Record sample `k` of `s` into `buf` (channel-major, `ns` samples); returns what the
/// divergence guard watches: the larger of the balance error and its form with the
/// whole-step kinetic energy (they differ by dt²F²/(8m), which grows with the forces of an
/// unstable step). Each energy is computed once.
pub(super) fn record(
    m: &Model,
    ch: &Channels,
    s: &State,
    r0: &Reference,
    buf: &mut [f64],
    ns: usize,
    k: usize,
    with_stored: bool,
) -> f64 {
    let mut put = |channel: usize, v: f64| buf[channel * ns + k] = v;
    put(ch.time, s.time);
    for (i, st) in s.couplers.iter().enumerate() {
        let at = |q| ch.coupler.at(i, q);
        put(at(0), st.f);
        put(at(1), st.d);
        put(at(2), st.h.stage as f64);
        for (je, end) in st.ends.iter().enumerate() {
            put(at(3 + 2 * je), end.pitch.angle);
            put(at(4 + 2 * je), end.yaw.angle);
        }
    }
    for (i, car) in m.cars.iter().enumerate() {
        let b = car.body;
        let (roll, pitch, yaw) = s.q[b].euler_angles();
        let values = [
            s.x[b].x - m.x0[b].x,
            s.x[b].y,
            s.x[b].z - m.x0[b].z,
            roll,
            pitch,
            yaw,
            s.v[b].x,
        ];
        for (q, v) in values.into_iter().enumerate() {
            put(ch.car.at(i, q), v);
        }
        for je in 0..2 {
            let end = 2 * i + je;
            let base = car.bases[je];
            put(ch.car_end.at(end, 0), s.x[base].y);
            let rel = s.r[b].transpose() * s.r[base];
            put(ch.car_end.at(end, 1), rel[(1, 0)].atan2(rel[(0, 0)]));
            put(ch.car_end.at(end, 2), s.bushings[car.ties[je]].d.z);
            for side in 0..2 {
                put(
                    ch.crush.at(2 * end + side, 0),
                    s.axials[car.crush[2 * je + side]].d,
                );
            }
        }
    }
    for (i, w) in s.wheels.iter().enumerate() {
        put(ch.lift.at(i, 0), w.lift);
    }
    for (i, w) in m.wheelsets.iter().enumerate() {
        put(ch.lateral.at(i, 0), s.x[w.body].y);
        put(ch.spin.at(i, 0), s.w_world[w.body].y);
    }
    for (face, st) in ch.faces.iter().zip(&s.axials) {
        if let Some(j) = *face {
            put(ch.face.at(j, 0), st.f);
            put(ch.face.at(j, 1), st.d);
        }
    }
    let ke = s.kinetic_energy(m);
    let potential = s.potential_energy(m);
    let pe = potential - r0.potential;
    let stored = if with_stored {
        s.stored_energy(m)
    } else {
        f64::NAN
    };
    let work = s.work();
    let balance_ke = s.balance_kinetic_energy(m);
    let err = r0.error_of(balance_ke, potential, work, s.external_work);
    // In the order of ENERGY_TERMS.
    let terms = [
        ke,
        pe,
        stored,
        work,
        work - (stored - r0.stored),
        s.external_work,
        err,
        balance_ke,
    ];
    for (i, v) in terms.into_iter().enumerate() {
        put(ch.energy.at(i, 0), v);
    }
    // The guard also watches the whole-step form: it grows with an unstable step.
    let whole_step = r0.error_of(ke, potential, work, s.external_work);
    err.abs().max(whole_step.abs())
}
