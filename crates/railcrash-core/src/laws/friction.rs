//! Regularised Coulomb friction: F = μ·N·tanh(v / slip_velocity), opposing the sliding
//! velocity v (m/s); N is the normal force (N).

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, Error, Result};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    deny_unknown_fields,
    try_from = "FrictionParams",
    into = "FrictionParams"
)]
pub struct Friction {
    pub coefficient: f64,
    pub slip_velocity: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionParams {
    /// Coulomb coefficient μ (-).
    pub coefficient: f64,
    /// Sliding speed at which tanh reaches 76 % of μ·N, m/s.
    pub slip_velocity: f64,
}

impl From<Friction> for FrictionParams {
    fn from(f: Friction) -> Self {
        FrictionParams {
            coefficient: f.coefficient,
            slip_velocity: f.slip_velocity,
        }
    }
}
impl TryFrom<FrictionParams> for Friction {
    type Error = Error;
    fn try_from(p: FrictionParams) -> Result<Self> {
        crate::error::validated(Friction::checked(p))
    }
}

impl Friction {
    /// The law from its parameters, each checked (errors name the parameter).
    fn checked(p: FrictionParams) -> Result<Self> {
        Ok(Friction {
            coefficient: non_negative("coefficient", p.coefficient)?,
            slip_velocity: positive("slip_velocity", p.slip_velocity)?,
        })
    }
}

impl Friction {
    /// Resisting force (same sign as v: it acts against the motion), N.
    #[inline]
    pub fn force(&self, v: f64, normal: f64) -> f64 {
        self.coefficient * normal.max(0.0) * (v / self.slip_velocity).tanh()
    }
    /// The velocity-to-force gradient at v = 0, N·s/m (for the stable time step).
    pub fn max_damping(&self, normal: f64) -> f64 {
        self.coefficient * normal.max(0.0) / self.slip_velocity
    }
}
