//! A coupler whose buckling load comes out of its geometry: a drawbar with a plastic hinge
//! at mid-length, loaded through an eccentricity that grows with the bar's angle to the
//! cars (pitch and yaw at the hinges) from an initial imperfection. The hinge yields when
//! the compressive force N times the eccentricity e reaches the plastic moment, reduced by
//! the axial force as for a solid section: N·e = Mp·(1 − (N/Np)²). Solved for N:
//!
//!   N_b(θ) = (√(e² + 4·Mp²/Np²) − e) · Np² / (2·Mp),   e = e0 + a·|θ|.
//!
//! Straight (θ = 0) it carries N_b(0); the more the coupler turns, the less it carries.
//!
//! Once it yields the hinge is plastic and irreversible: it keeps the largest eccentricity
//! it yielded at, and the bar's plastic shortening kinks it, adding (L/2)·sin(φ/2) to the
//! eccentricity. A buckled bar unloaded and reloaded carries at most what it buckled at.
//! The kink grows until its halves reach their joints' stops (a kink of twice the limit
//! angle of the plane it kinked in); then the hinge goes on yielding at that eccentricity:
//! a buckled bar never again carries more than it buckled at (the refined model of the
//! reference study never exceeds its straight buckling load).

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
        crate::error::validated(BucklingModel::checked(p))
    }
}

impl BucklingModel {
    /// The law from its parameters, each checked (errors name the parameter).
    fn checked(p: BucklingParams) -> Result<Self> {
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
        self.load_at(self.eccentricity(angle))
    }

    /// Eccentricity of the load at the hinge with the straight bar at `angle` to the cars, m.
    #[inline]
    pub fn eccentricity(&self, angle: f64) -> f64 {
        self.p.eccentricity + self.p.eccentricity_per_radian * angle.abs()
    }

    /// Compressive force at which the hinge yields under eccentricity `e` (m), N.
    #[inline]
    pub fn load_at(&self, e: f64) -> f64 {
        let p = &self.p;
        let c = p.plastic_moment / (p.squash_load * p.squash_load);
        ((e * e + 4.0 * c * p.plastic_moment).sqrt() - e) / (2.0 * c)
    }

    /// Offset of the mid-length hinge from the line of the load once the bar (of `length`
    /// between its ends, m) has shortened plastically by `shortening` (m): two rigid halves
    /// kinked at the hinge, (L/2)·sin(φ/2) with cos(φ/2) = 1 − shortening/L.
    #[inline]
    pub fn kink_offset(length: f64, shortening: f64) -> f64 {
        let c = (1.0 - shortening / length).clamp(0.0, 1.0);
        0.5 * length * (1.0 - c * c).sqrt()
    }
}

/// What a drawbar's plastic hinge remembers once it has yielded.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlasticHinge {
    /// Whether the hinge has yielded.
    pub yielded: bool,
    /// The largest eccentricity from the bar's angle it has yielded at, m: the hinge keeps
    /// it when the bar turns back.
    pub eccentricity: f64,
    /// Plastic shortening of the bar, m: the kink.
    pub shortening: f64,
    /// The shortening at which the kinked halves reach their joints' stops and the kink
    /// stops growing, m: L·(1 − cos(limit)) for the joint limit of the plane it kinked in.
    pub locks_at: f64,
}

impl PlasticHinge {
    /// Kink angle between the bar's two halves, rad.
    pub fn kink_angle(&self, length: f64) -> f64 {
        2.0 * (1.0 - self.shortening / length).clamp(-1.0, 1.0).acos()
    }
}
