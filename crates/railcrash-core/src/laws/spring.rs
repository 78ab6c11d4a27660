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
/// linearly from zero to `stiffness` over `ramp`, and stays there.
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
}

impl From<BumpStop> for BumpStopParams {
    fn from(b: BumpStop) -> Self {
        BumpStopParams {
            gap: b.gap,
            ramp: b.ramp,
            stiffness: b.stiffness,
            sides: b.sides,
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
        f.copysign(d)
    }
    /// Potential energy at deflection d, J.
    pub fn energy(&self, d: f64) -> f64 {
        let u = d.abs() - self.gap;
        if u <= 0.0 || (d < 0.0 && self.sides == StopSides::Compression) {
            0.0
        } else if u < self.ramp {
            self.stiffness * u.powi(3) / (6.0 * self.ramp)
        } else {
            let r = self.ramp;
            self.stiffness * r * r / 6.0
                + self.stiffness * ((u - 0.5 * r).powi(2) - (0.5 * r).powi(2)) / 2.0
        }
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
