//! Coupler hinge (pitch or yaw joint): centring spring, load-dependent stick–slip friction
//! and a stiff stop beyond the limit angle. Moments in N·m, angles in rad.
//!
//! The friction moment is an elastic–slip element: it follows `friction_stiffness` until
//! it reaches the slip moment `friction_arm` × the coupler's axial compressive force (a
//! loaded spherical or rubber bearing: slip moment = μ·r·F), then slips. Under compression
//! this is what lets a coupler carry meganewtons straight instead of jackknifing.

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, Error, Result};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, try_from = "HingeParams", into = "HingeParams")]
pub struct Hinge {
    p: HingeParams,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HingeParams {
    /// Centring torsion stiffness, N·m/rad.
    pub centring_stiffness: f64,
    /// Slip moment per newton of axial compression (μ·r), m.
    pub friction_arm: f64,
    /// Stiffness of the friction element before it slips, N·m/rad.
    pub friction_stiffness: f64,
    /// Angle at which the stop engages, rad.
    pub limit_angle: f64,
    /// Stiffness of the stop beyond the limit angle, N·m/rad.
    pub stop_stiffness: f64,
}

impl From<Hinge> for HingeParams {
    fn from(h: Hinge) -> Self {
        h.p
    }
}
impl TryFrom<HingeParams> for Hinge {
    type Error = Error;
    fn try_from(p: HingeParams) -> Result<Self> {
        non_negative("centring_stiffness", p.centring_stiffness)?;
        non_negative("friction_arm", p.friction_arm)?;
        positive("friction_stiffness", p.friction_stiffness)?;
        positive("limit_angle", p.limit_angle)?;
        non_negative("stop_stiffness", p.stop_stiffness)?;
        Ok(Hinge { p })
    }
}

/// History of a hinge: the friction element's moment and the last angle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HingeHistory {
    pub angle: f64,
    pub friction_moment: f64,
}

impl Hinge {
    pub fn params(&self) -> &HingeParams {
        &self.p
    }

    fn stop(&self, a: f64) -> f64 {
        let over = a.abs() - self.p.limit_angle;
        if over > 0.0 {
            (self.p.stop_stiffness * over).copysign(a)
        } else {
            0.0
        }
    }

    fn slip_moment(&self, axial_compression: f64) -> f64 {
        self.p.friction_arm * axial_compression.max(0.0)
    }

    /// Moment at angle `a` with axial compressive force `n` (N, tension counts as zero).
    pub fn update(&self, h: &mut HingeHistory, a: f64, n: f64) -> f64 {
        let limit = self.slip_moment(n);
        // A drop in axial force first lets the friction moment snap to the new slip limit.
        let m0 = h.friction_moment.clamp(-limit, limit);
        let mf = (m0 + self.p.friction_stiffness * (a - h.angle)).clamp(-limit, limit);
        h.friction_moment = mf;
        h.angle = a;
        self.p.centring_stiffness * a + mf + self.stop(a)
    }

    /// Virgin moment–angle curve at a constant axial force.
    pub fn envelope(&self, a: f64, n: f64) -> f64 {
        let mf = (self.p.friction_stiffness * a).clamp(-self.slip_moment(n), self.slip_moment(n));
        self.p.centring_stiffness * a + mf + self.stop(a)
    }

    /// Recoverable energy: centring spring, stop and the friction element's elastic part.
    pub fn stored_energy(&self, h: &HingeHistory) -> f64 {
        let over = (h.angle.abs() - self.p.limit_angle).max(0.0);
        0.5 * self.p.centring_stiffness * h.angle * h.angle
            + 0.5 * self.p.stop_stiffness * over * over
            + 0.5 * h.friction_moment * h.friction_moment / self.p.friction_stiffness
    }

    /// Exact work from the state in `h` to angle a1 at constant axial force n.
    pub fn increment_work(&self, h: &HingeHistory, a1: f64, n: f64) -> f64 {
        let a0 = h.angle;
        let spring = 0.5 * self.p.centring_stiffness * (a1 * a1 - a0 * a0);
        let stop = |a: f64| {
            let over = (a.abs() - self.p.limit_angle).max(0.0);
            0.5 * self.p.stop_stiffness * over * over
        };
        // Friction element: the moment first snaps into [-limit, limit] (no work), then
        // moves elastically until it reaches the limit on the side of the motion.
        let limit = self.slip_moment(n);
        let k = self.p.friction_stiffness;
        let m0 = h.friction_moment.clamp(-limit, limit);
        let da = a1 - a0;
        let target = if da >= 0.0 { limit } else { -limit };
        let elastic_span = (target - m0) / k;
        let friction = if elastic_span.abs() >= da.abs() {
            let m1 = m0 + k * da;
            0.5 * (m0 + m1) * da
        } else {
            0.5 * (m0 + target) * elastic_span + target * (da - elastic_span)
        };
        spring + stop(a1) - stop(a0) + friction
    }

    pub fn max_stiffness(&self) -> f64 {
        self.p.centring_stiffness + self.p.friction_stiffness + self.p.stop_stiffness
    }
}
