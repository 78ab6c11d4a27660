//! A coupler whose buckling load comes out of its geometry: a drawbar with a plastic hinge
//! at mid-length, loaded through an eccentricity that grows with the bar's angle to the
//! cars (pitch and yaw at the hinges) from an initial imperfection. The hinge yields when
//! the compressive force N times the eccentricity e reaches the plastic moment, reduced by
//! the axial force as for a solid section: N·e = Mp·(1 − (N/Np)²). Solved for N:
//!
//!   N_b(θ) = (√(e² + 4·Mp²/Np²) − e) · Np² / (2·Mp),   e = e0 + a·|θ|.
//!
//! Straight (θ = 0) it carries N_b(0); the more the coupler turns, the less it carries.

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, Error, Result};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BucklingParams", into = "BucklingParams")]
pub struct BucklingModel {
    p: BucklingParams,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BucklingParams {
    /// Plastic moment of the drawbar section, N·m.
    pub plastic_moment: f64,
    /// Squash load of the section, N.
    pub squash_load: f64,
    /// Eccentricity of the straight coupler (its initial imperfection), m.
    pub eccentricity: f64,
    /// Growth of the eccentricity with the coupler's angle to the cars, m/rad.
    pub eccentricity_per_radian: f64,
}

impl From<BucklingModel> for BucklingParams {
    fn from(b: BucklingModel) -> Self {
        b.p
    }
}

impl TryFrom<BucklingParams> for BucklingModel {
    type Error = Error;
    fn try_from(p: BucklingParams) -> Result<Self> {
        positive("plastic_moment", p.plastic_moment)?;
        positive("squash_load", p.squash_load)?;
        positive("eccentricity", p.eccentricity)?;
        non_negative("eccentricity_per_radian", p.eccentricity_per_radian)?;
        Ok(BucklingModel { p })
    }
}

impl BucklingModel {
    pub fn params(&self) -> &BucklingParams {
        &self.p
    }

    /// Compressive force at which the hinge yields with the coupler at `angle` (rad) to
    /// the cars, N.
    #[inline]
    pub fn load(&self, angle: f64) -> f64 {
        let p = &self.p;
        let e = p.eccentricity + p.eccentricity_per_radian * angle.abs();
        let c = p.plastic_moment / (p.squash_load * p.squash_load);
        ((e * e + 4.0 * c * p.plastic_moment).sqrt() - e) / (2.0 * c)
    }
}
