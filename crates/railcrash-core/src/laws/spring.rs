//! Elastic suspension elements: a linear spring-damper and a progressive bump stop.

use serde::{Deserialize, Serialize};

use super::AxialHistory;
use crate::error::{non_negative, positive, Error, Result};

/// Linear spring and viscous damper in parallel: F = k·d + c·v (N; d in m, v in m/s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    deny_unknown_fields,
    try_from = "SpringDamperParams",
    into = "SpringDamperParams"
)]
pub struct SpringDamper {
    pub stiffness: f64,
    pub damping: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDamperParams {
    /// N/m
    pub stiffness: f64,
    /// N·s/m
    pub damping: f64,
}

impl From<SpringDamper> for SpringDamperParams {
    fn from(s: SpringDamper) -> Self {
        SpringDamperParams {
            stiffness: s.stiffness,
            damping: s.damping,
        }
    }
}
impl TryFrom<SpringDamperParams> for SpringDamper {
    type Error = Error;
    fn try_from(p: SpringDamperParams) -> Result<Self> {
        crate::error::validated(SpringDamper::checked(p))
    }
}

impl SpringDamper {
    /// The law from its parameters, each checked (errors name the parameter).
    fn checked(p: SpringDamperParams) -> Result<Self> {
        Ok(SpringDamper {
            stiffness: non_negative("stiffness", p.stiffness)?,
            damping: non_negative("damping", p.damping)?,
        })
    }
}

impl SpringDamper {
    pub fn update(&self, h: &mut AxialHistory, d: f64, v: f64) -> f64 {
        let f = self.stiffness * d + self.damping * v;
        h.deflection = d;
        h.force = f;
        f
    }
    pub fn stored_energy(&self, h: &AxialHistory) -> f64 {
        0.5 * self.stiffness * h.deflection * h.deflection
    }
}

/// A symmetric bump stop: free over ±gap, then a progressive stop whose stiffness grows
/// linearly from zero to `stiffness` over `ramp`, and stays there until, `solid_at` past
/// the gap, its rubber is compressed solid and the structure behind it adds
/// `solid_stiffness`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    deny_unknown_fields,
    try_from = "BumpStopParams",
    into = "BumpStopParams"
)]
pub struct BumpStop {
    pub gap: f64,
    pub ramp: f64,
    pub stiffness: f64,
    pub sides: StopSides,
    pub solid_at: Option<f64>,
    pub solid_stiffness: f64,
}

/// Which ways a bump stop stops: both (a lateral stop, either side of the pin) or only
/// in compression (a vertical stop the car body comes down onto; lifting, it is free).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StopSides {
    #[default]
    Both,
    Compression,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BumpStopParams {
    /// Free gap on each side, m.
    pub gap: f64,
    /// Distance over which the stiffness builds up, m.
    pub ramp: f64,
    /// Final stiffness, N/m.
    pub stiffness: f64,
    /// Both ways, or in compression only.
    #[serde(default)]
    pub sides: StopSides,
    /// Travel past the gap at which the stop is solid, m (None: it never is).
    #[serde(default)]
    pub solid_at: Option<f64>,
    /// Stiffness the solid stop adds, N/m.
    #[serde(default = "BumpStopParams::default_solid_stiffness")]
    pub solid_stiffness: f64,
}

impl BumpStopParams {
    fn default_solid_stiffness() -> f64 {
        1e9
    }
}

impl From<BumpStop> for BumpStopParams {
    fn from(b: BumpStop) -> Self {
        BumpStopParams {
            gap: b.gap,
            ramp: b.ramp,
            stiffness: b.stiffness,
            sides: b.sides,
            solid_at: b.solid_at,
            solid_stiffness: b.solid_stiffness,
        }
    }
}
impl TryFrom<BumpStopParams> for BumpStop {
    type Error = Error;
    fn try_from(p: BumpStopParams) -> Result<Self> {
        crate::error::validated(BumpStop::checked(p))
    }
}

impl BumpStop {
    /// The law from its parameters, each checked (errors name the parameter).
    fn checked(p: BumpStopParams) -> Result<Self> {
        Ok(BumpStop {
            gap: non_negative("gap", p.gap)?,
            ramp: non_negative("ramp", p.ramp)?,
            stiffness: positive("stiffness", p.stiffness)?,
            sides: p.sides,
            solid_at: p
                .solid_at
                .map(|s| non_negative("solid_at", s))
                .transpose()?,
            solid_stiffness: non_negative("solid_stiffness", p.solid_stiffness)?,
        })
    }
}

impl BumpStop {
    pub fn force(&self, d: f64) -> f64 {
        let u = d.abs() - self.gap;
        if u <= 0.0 || (d < 0.0 && self.sides == StopSides::Compression) {
            return 0.0;
        }
        let f = if u < self.ramp {
            0.5 * self.stiffness * u * u / self.ramp
        } else {
            self.stiffness * (u - 0.5 * self.ramp)
        };
        (f + self.solid_stiffness * self.solid(u)).copysign(d)
    }
    /// Travel past the point where the stop is solid, m.
    #[inline]
    fn solid(&self, u: f64) -> f64 {
        self.solid_at.map_or(0.0, |s| (u - s).max(0.0))
    }
    /// Potential energy at deflection d, J.
    pub fn energy(&self, d: f64) -> f64 {
        let u = d.abs() - self.gap;
        let rubber = if u <= 0.0 || (d < 0.0 && self.sides == StopSides::Compression) {
            return 0.0;
        } else if u < self.ramp {
            self.stiffness * u.powi(3) / (6.0 * self.ramp)
        } else {
            let r = self.ramp;
            self.stiffness * r * r / 6.0
                + self.stiffness * ((u - 0.5 * r).powi(2) - (0.5 * r).powi(2)) / 2.0
        };
        rubber + 0.5 * self.solid_stiffness * self.solid(u).powi(2)
    }
    pub fn update(&self, h: &mut AxialHistory, d: f64) -> f64 {
        let f = self.force(d);
        h.stage = u8::from(f != 0.0);
        h.max_stage = h.max_stage.max(h.stage);
        h.deflection = d;
        h.force = f;
        f
    }
}
