//! The longitudinal recording: its channels, declared once as blocks (`Channels`), and
//! the recorder that writes a sample through them.

use crate::recording::{position_in, ranks, Block, ChannelList, Quantity};

use super::model::Model;
use super::state::{Start, State};

/// The energy terms of the recording, in order (`energy:<term>`).
pub const ENERGY_TERMS: [Quantity; 6] = [
    ("kinetic", "J"),
    ("stored", "J"),
    ("work", "J"),
    ("dissipated", "J"),
    ("balance_error", "- (fraction of the initial energy)"),
    ("balance_kinetic", "J"),
];

/// The recording's channels, declared once: `time`; per element `force:` then per element
/// `deflection:`; per moving node `displacement:` then `velocity:`; `energy:` terms. The
/// recorder writes through these blocks and a batch reads by them.
#[derive(Clone, Debug, PartialEq)]
pub struct Channels {
    pub list: ChannelList,
    pub time: usize,
    pub force: Block,
    pub deflection: Block,
    pub displacement: Block,
    pub velocity: Block,
    pub energy: Block,
    /// Each node's index among the moving nodes (None: a fixed node, not recorded).
    pub moving: Vec<Option<usize>>,
}

impl Channels {
    pub fn of(model: &Model) -> Self {
        let mut list = ChannelList::default();
        let elements: Vec<&str> = model.elements.iter().map(|e| e.name.as_str()).collect();
        let moving_nodes: Vec<&str> = model
            .nodes
            .iter()
            .filter(|n| n.inv_mass > 0.0)
            .map(|n| n.name.as_str())
            .collect();
        let time = list.single(("time", "s"));
        let force = list.block(&[("force", "N")], &elements);
        let deflection = list.block(&[("deflection", "m")], &elements);
        let displacement = list.block(&[("displacement", "m")], &moving_nodes);
        let velocity = list.block(&[("velocity", "m/s")], &moving_nodes);
        let energy = list.terms("energy", &ENERGY_TERMS);
        let moving = ranks(model.nodes.iter().map(|n| n.inv_mass > 0.0));
        Channels {
            list,
            time,
            force,
            deflection,
            displacement,
            velocity,
            energy,
            moving,
        }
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

pub(super) fn record(
    model: &Model,
    ch: &Channels,
    s: &State,
    r0: &Start,
    buf: &mut [f64],
    n_samples: usize,
    k: usize,
    with_stored: bool,
) -> f64 {
    let mut put = |channel: usize, v: f64| buf[channel * n_samples + k] = v;
    put(ch.time, s.time);
    for (i, (f, h)) in s.element_force.iter().zip(&s.history).enumerate() {
        put(ch.force.at(i, 0), *f);
        put(ch.deflection.at(i, 0), h.deflection);
    }
    for (i, moving) in ch.moving.iter().enumerate() {
        if let Some(j) = *moving {
            put(ch.displacement.at(j, 0), s.x[i]);
            put(ch.velocity.at(j, 0), s.v[i]);
        }
    }
    let ke = s.kinetic_energy(model);
    let stored = if with_stored {
        s.stored_energy(model)
    } else {
        f64::NAN
    };
    let work = s.work();
    let balance_ke = s.balance_kinetic_energy(model);
    // Work counts from the start, where an element may already store some (a
    // pre-compressed buffer): the balance is against the kinetic energy, as a fraction of
    // all the energy there is.
    let scale = r0.kinetic + r0.stored;
    let (err, err_whole) = if scale > 0.0 {
        (
            (balance_ke + work - r0.kinetic) / scale,
            (ke + work - r0.kinetic) / scale,
        )
    } else {
        (0.0, 0.0)
    };
    // In the order of ENERGY_TERMS.
    let terms = [
        ke,
        stored,
        work,
        work - (stored - r0.stored),
        err,
        balance_ke,
    ];
    for (i, v) in terms.into_iter().enumerate() {
        put(ch.energy.at(i, 0), v);
    }
    // The guard against a blow-up watches the whole-step energy: the difference between
    // the two, dt²F²/(8m), grows with the forces of an unstable step.
    err.abs().max(err_whole.abs())
}
