//! Wheel–rail contact on straight, level track.
//!
//! Each wheel is a disc of radius r on its wheelset's axle. The tread touches the rail top
//! (z = 0) at the disc's lowest point: a unilateral penalty contact with damping, and
//! regularised Coulomb friction on the sliding of that point. Beyond the flangeway
//! clearance the flange meets the rail's gauge corner on a face inclined at the flange
//! angle δ: its penetration is u·sin δ − h·cos δ (u: lateral advance past the clearance,
//! h: lift of the tread), so a large lateral force lifts the wheel up the flange and
//! Nadal's limit emerges from the contact itself. A flanging wheel derails when its Y/Q
//! stays above the Nadal limit (tan δ − μ)/(1 + μ tan δ) for `nadal_time`, or when its lift
//! passes the flange height; a derailed wheel has no flange restraint and runs on the rail
//! head while its tread is over it, else on the sleepers, with sleeper friction.
//!
//! Friction is regularised Coulomb, μ·N·v/√(v² + v_s²): below the regularisation speed
//! it acts like creep (a damper of μ·N/v_s).

use super::elements::{Kinematics, Loads, V3};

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
    pub flange_height: f64,
    pub sin_flange: f64,
    pub cos_flange: f64,
    pub clearance: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub friction: f64,
    pub slip_velocity: f64,
    pub flange_slip_velocity: f64,
    /// Half the wheelset's mass, kg: regularised friction is kept below m/dt of
    /// damping, so that a meganewton flange force cannot make it chatter.
    pub mass: f64,
    pub nadal_limit: f64,
    pub nadal_time: f64,
    pub rail_head_width: f64,
    pub rail_height: f64,
    pub sleeper_friction: f64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelState {
    /// Height of the tread contact point above the rail top, m.
    pub lift: f64,
    /// Lateral position of the contact point relative to its rail centre, m (+: outward).
    pub lateral: f64,
    /// Rail forces on the wheel: lateral Y (outward positive) and vertical Q, N.
    pub y_force: f64,
    pub q_force: f64,
    pub flange_force: f64,
    /// Tread penetration and flange penetration at the last step, m; normal forces, N.
    pub pen: f64,
    pub flange_pen: f64,
    pub normal: f64,
    /// How long Y/Q has stayed above the Nadal limit, s.
    pub over_nadal: f64,
    pub derailed: bool,
    pub derail_time: f64,
    pub max_lift: f64,
    pub max_y_over_q: f64,
    pub work: f64,
}

impl Wheel {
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
        let lift = p.z;
        // The side in the track's frame: a train turned half a turn has its left wheels
        // on the track's right.
        let side = if axle.y >= 0.0 { self.side } else { -self.side };
        let lateral = side * p.y - self.half_spacing;
        let on_head = lateral.abs() <= 0.5 * self.rail_head_width;
        let ground = if !s.derailed || on_head {
            0.0
        } else {
            -self.rail_height
        };
        let mu = if s.derailed && !on_head {
            self.sleeper_friction
        } else {
            self.friction
        };

        // Tread: unilateral normal contact and friction on the sliding of the contact point.
        let pen = ground - lift;
        let mut force = V3::zeros();
        let mut normal = 0.0;
        let mut work = 0.0;
        if pen > 0.0 {
            normal = (self.stiffness * pen - self.damping * vp.z).max(0.0);
            let slip = V3::new(vp.x, vp.y, 0.0);
            let vs = self.slip_velocity.max(mu * normal * dt / self.mass);
            let norm = (slip.norm_squared() + vs * vs).sqrt();
            let ff = -mu * normal / norm * slip;
            force += ff + V3::new(0.0, 0.0, normal);
            work -= ff.dot(&slip) * dt;
        }
        work += 0.5 * (s.normal + normal) * (pen.max(0.0) - s.pen.max(0.0));

        // Flange against the gauge corner, on a face inclined at the flange angle.
        let mut flange = 0.0;
        let mut fpen = 0.0;
        if !s.derailed {
            fpen = (lateral - self.clearance) * self.sin_flange - lift * self.cos_flange;
            if fpen > 0.0 {
                let rate = side * vp.y * self.sin_flange - vp.z * self.cos_flange;
                flange = (self.stiffness * fpen + self.damping * rate).max(0.0);
                // Unit normal of the rail corner's push on the wheel: inward and up.
                let nrm = V3::new(0.0, -side * self.sin_flange, self.cos_flange);
                let slip = vp - vp.dot(&nrm) * nrm;
                let vs = self
                    .flange_slip_velocity
                    .max(self.friction * flange * dt / self.mass);
                let norm = (slip.norm_squared() + vs * vs).sqrt();
                let ff = -self.friction * flange / norm * slip;
                force += flange * nrm + ff;
                work -= ff.dot(&slip) * dt;
            }
        }
        work += 0.5 * (s.flange_force + flange) * (fpen.max(0.0) - s.flange_pen.max(0.0));
        out.at(b, &k.x[b], &p, &force);

        s.lift = lift;
        s.lateral = lateral;
        s.y_force = -side * force.y;
        s.q_force = force.z;
        s.pen = pen;
        s.flange_pen = fpen;
        s.normal = normal;
        s.flange_force = flange;
        s.work += work;
        s.max_lift = s.max_lift.max(lift);
        if !s.derailed {
            // Flange climb: Y/Q of a flanging wheel above Nadal's limit for long enough,
            // or a lift past the flange height.
            let yq = if flange > 0.0 && force.z > 0.0 {
                -side * force.y / force.z
            } else {
                0.0
            };
            s.max_y_over_q = s.max_y_over_q.max(yq);
            s.over_nadal = if yq > self.nadal_limit {
                s.over_nadal + dt
            } else {
                0.0
            };
            if s.over_nadal >= self.nadal_time || lift > self.flange_height {
                s.derailed = true;
                s.derail_time = time;
            }
        }
    }
}
