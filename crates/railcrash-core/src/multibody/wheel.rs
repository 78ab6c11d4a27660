//! Wheel–rail contact on straight, level track.
//!
//! Each wheel is a disc of radius r on its wheelset's axle. The tread touches the ground at
//! the disc's lowest point: a unilateral penalty contact with damping, and regularised
//! Coulomb friction on the sliding of that point. The ground is the rail top while the
//! tread is over the rail head, and falls continuously down the rail's flank to the
//! sleepers beyond it (a potential ½k·pen², its force along the gradient: a wheel that
//! slides off the head goes down the flank, and one pushed back meets the flank instead of
//! a step).
//!
//! Beyond the flangeway clearance the flange meets the rail's gauge corner, at the flange
//! contact point (inboard of and below the tread contact: the wheelset's roll moment comes
//! from there), on a face inclined at the flange angle δ: its penetration is
//! u·sin δ − h·cos δ (u: the flange point's lateral advance past the clearance, h: its
//! rise). Friction on the flange is an elastic–slip element: it sticks until the shear
//! reaches μ × the flange force, so a wheel below Nadal's limit (tan δ − μ)/(1 + μ tan δ)
//! holds on the flange and one above it climbs; nothing but the contact decides it.
//!
//! Wheel lift is EN 15227's: the rise of the flange contact point above its seated
//! position while the wheel is still on its rail. A wheel whose flange rises past the
//! flange height has climbed the rail: it is derailed (with its time), loses its flange
//! restraint and runs on the rail head while its tread is over it, else on the sleepers.
//! Y/Q above Nadal's limit is reported, not acted on: its longest spell (s) and the
//! distance the wheel rolled in it (m), against `nadal_time` (the JNR criterion's 0.05 s).
//!
//! Tread friction is regularised Coulomb, μ·N·v/√(v² + v_s²): below the regularisation
//! speed it acts like creep (a damper of μ·N/v_s).

use super::elements::{Kinematics, Loads, V3};

/// Width over which the rail head's corner rounds into its flank, m (its ~13 mm radius).
const RAIL_CORNER: f64 = 0.013;

#[derive(Clone, Debug, PartialEq)]
pub struct Wheel {
    pub name: String,
    /// The wheelset body.
    pub body: usize,
    /// +1: left wheel (+y), −1: right wheel.
    pub side: f64,
    pub radius: f64,
    /// Lateral distance of the tread contact point from the track centre, m.
    pub half_spacing: f64,
    /// The flange contact point: inboard of the tread contact and below it, m.
    pub flange_offset: f64,
    pub flange_drop: f64,
    pub flange_height: f64,
    pub sin_flange: f64,
    pub cos_flange: f64,
    pub clearance: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub friction: f64,
    pub slip_velocity: f64,
    /// Tangential stiffness of the flange contact before it slips, N/m.
    pub flange_shear_stiffness: f64,
    /// Half the wheelset's mass, kg: regularised friction is kept below m/dt of
    /// damping, so that a meganewton tread force cannot make it chatter.
    pub mass: f64,
    pub nadal_limit: f64,
    pub nadal_time: f64,
    pub rail_head_width: f64,
    pub rail_height: f64,
    /// Fall of the rail's flank per metre of lateral travel past the rail head, -.
    pub rail_flank_slope: f64,
    pub sleeper_friction: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelState {
    /// EN 15227 wheel lift: the flange contact point's rise above its seated position, m.
    pub lift: f64,
    /// Lateral position of the tread contact point relative to its rail centre, m (+: outward).
    pub lateral: f64,
    /// Rail forces on the wheel: lateral Y (outward positive) and vertical Q, N.
    pub y_force: f64,
    pub q_force: f64,
    pub flange_force: f64,
    /// Tread penetration and flange penetration at the last step, m; tread normal force, N.
    pub pen: f64,
    pub flange_pen: f64,
    pub normal: f64,
    /// Flange friction force on the wheel (world frame), N.
    pub flange_shear: V3,
    /// The current spell of Y/Q above Nadal's limit: its length (s) and the distance the
    /// wheel rolled in it (m); the longest of each so far.
    pub over_nadal: f64,
    pub climb_distance: f64,
    pub max_over_nadal: f64,
    pub max_climb_distance: f64,
    pub derailed: bool,
    pub derail_time: f64,
    pub max_lift: f64,
    pub max_y_over_q: f64,
    pub work: f64,
}

impl Wheel {
    /// Ground height under the tread at `lateral` (m from the rail centre) and its slope:
    /// the rail top, a rounded corner (its slope growing over `RAIL_CORNER`), the flank
    /// at `rail_flank_slope`, and the sleepers `rail_height` below the rail top. Height and
    /// slope are continuous.
    #[inline]
    fn ground(&self, lateral: f64) -> (f64, f64) {
        let past = lateral.abs() - 0.5 * self.rail_head_width;
        let k = self.rail_flank_slope;
        let b = RAIL_CORNER;
        let (g, slope) = if past <= 0.0 {
            (0.0, 0.0)
        } else if past < b {
            (-0.5 * k * past * past / b, -k * past / b)
        } else {
            (-0.5 * k * b - k * (past - b), -k)
        };
        if g <= -self.rail_height {
            (-self.rail_height, 0.0)
        } else {
            (g, slope * lateral.signum())
        }
    }

    /// Elastic energy of the contact: tread and flange penalties and the flange's stuck shear.
    pub fn stored_energy(&self, s: &WheelState) -> f64 {
        0.5 * self.stiffness * (s.pen.max(0.0).powi(2) + s.flange_pen.max(0.0).powi(2))
            + 0.5 * s.flange_shear.norm_squared() / self.flange_shear_stiffness
    }

    #[inline]
    pub fn apply(&self, k: &Kinematics, dt: f64, time: f64, s: &mut WheelState, out: &mut Loads) {
        let b = self.body;
        let rot = &k.r[b];
        let axle = rot.column(1).into_owned();
        let centre = k.x[b] + rot * V3::new(0.0, self.side * self.half_spacing, 0.0);
        // Lowest point of the disc: −z projected into the wheel's plane.
        let mut down = V3::new(0.0, 0.0, -1.0) + axle.z * axle;
        let nd = down.norm();
        down = if nd > 1e-12 {
            down / nd
        } else {
            V3::new(0.0, 0.0, -1.0)
        };
        let p = centre + self.radius * down;
        let vp = k.v[b] + k.w[b].cross(&(p - k.x[b]));
        // The side in the track's frame: a train turned half a turn has its left wheels
        // on the track's right.
        let side = if axle.y >= 0.0 { self.side } else { -self.side };
        let lateral = side * p.y - self.half_spacing;
        let (ground, slope) = self.ground(lateral);
        let on_head = slope == 0.0 && ground == 0.0;
        let mu = if on_head {
            self.friction
        } else {
            self.sleeper_friction
        };

        // Tread: unilateral contact on the ground's profile, its force along the gradient
        // of the penalty potential, and friction on the sliding of the contact point.
        let pen = ground - p.z;
        let mut force = V3::zeros();
        let mut normal = 0.0;
        let mut work = 0.0;
        if pen > 0.0 {
            let n = V3::new(0.0, -slope * side, 1.0);
            let rate = slope * side * vp.y - vp.z;
            normal = (self.stiffness * pen + self.damping * rate).max(0.0);
            let slip = V3::new(vp.x, vp.y, 0.0);
            let vs = self.slip_velocity.max(mu * normal * dt / self.mass);
            let norm = (slip.norm_squared() + vs * vs).sqrt();
            let ff = -mu * normal / norm * slip;
            force += ff + normal * n;
            work -= ff.dot(&slip) * dt;
        }
        work += 0.5 * (s.normal + normal) * (pen.max(0.0) - s.pen.max(0.0));

        // Flange against the gauge corner, at the flange contact point.
        let pf = p - self.side * self.flange_offset * axle + self.flange_drop * down;
        let vf = k.v[b] + k.w[b].cross(&(pf - k.x[b]));
        let lift = pf.z + self.flange_drop;
        let mut flange = 0.0;
        let mut fpen = 0.0;
        let mut shear = V3::zeros();
        let mut fforce = V3::zeros();
        if !s.derailed {
            let advance = side * pf.y - (self.half_spacing - self.flange_offset);
            fpen = (advance - self.clearance) * self.sin_flange - lift * self.cos_flange;
            if fpen > 0.0 {
                let rate = side * vf.y * self.sin_flange - vf.z * self.cos_flange;
                flange = (self.stiffness * fpen + self.damping * rate).max(0.0);
                // Unit normal of the rail corner's push on the wheel: inward and up.
                let nrm = V3::new(0.0, -side * self.sin_flange, self.cos_flange);
                let slide = (vf - vf.dot(&nrm) * nrm) * dt;
                let old = s.flange_shear - s.flange_shear.dot(&nrm) * nrm;
                let trial = old - self.flange_shear_stiffness * slide;
                let limit = self.friction * flange;
                let tn = trial.norm();
                shear = if tn > limit {
                    trial * (limit / tn)
                } else {
                    trial
                };
                work -= 0.5 * (old + shear).dot(&slide);
                fforce = flange * nrm + shear;
            }
        }
        work += 0.5 * (s.flange_force + flange) * (fpen.max(0.0) - s.flange_pen.max(0.0));
        out.at(b, &k.x[b], &p, &force);
        out.at(b, &k.x[b], &pf, &fforce);
        let total = force + fforce;

        s.lateral = lateral;
        s.y_force = -side * total.y;
        s.q_force = total.z;
        s.pen = pen;
        s.flange_pen = fpen;
        s.normal = normal;
        s.flange_force = flange;
        s.flange_shear = shear;
        s.work += work;
        s.lift = lift;
        if !s.derailed {
            s.max_lift = s.max_lift.max(lift);
            // Y/Q of a flanging wheel: its spells above Nadal's limit are reported.
            let yq = if flange > 0.0 && total.z > 0.0 {
                s.y_force / total.z
            } else {
                0.0
            };
            s.max_y_over_q = s.max_y_over_q.max(yq);
            if yq > self.nadal_limit {
                s.over_nadal += dt;
                s.climb_distance += vp.x.hypot(vp.y) * dt;
            } else {
                s.over_nadal = 0.0;
                s.climb_distance = 0.0;
            }
            s.max_over_nadal = s.max_over_nadal.max(s.over_nadal);
            s.max_climb_distance = s.max_climb_distance.max(s.climb_distance);
            // Climbed: the flange has risen past its height onto the rail top.
            if lift > self.flange_height {
                s.derailed = true;
                s.derail_time = time;
            }
        }
    }
}
