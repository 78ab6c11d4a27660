//! Wheel–rail contact on straight, level track.
//!
//! Each wheel is a disc of radius r on its wheelset's axle whose tread is a cylinder of
//! finite width: from the flange root, `tread_inboard` inside the nominal contact circle,
//! to the outer face, `tread_outboard` outside it. The rail head is crowned (radius
//! `crown_radius`), rounds into its flank over its ~13 mm corner, and its flank falls at
//! `rail_flank_slope` to the sleepers `rail_height` below the rail top. The tread touches
//! this ground where it penetrates it most: a tilted tread's generator touches the convex
//! head where the head's slope equals the tread's (the contact runs across the head as the
//! wheelset rolls), or at a tread edge once that point leaves the tread; a tread that has
//! left the head falls onto the flank or the sleepers beyond it, so a wheel pushed far
//! enough sideways drops by the height the geometry gives. The contact is a unilateral
//! penalty with damping, its force along the gradient of the potential ½k·pen², and
//! regularised Coulomb friction on the sliding of the contact point (the rail's, or the
//! sleepers' once the tread is beyond the head).
//!
//! Beyond the flangeway clearance the flange meets the rail's gauge corner, at the flange
//! contact point (inboard of and below the nominal tread contact: the wheelset's roll
//! moment comes from there), on the flange's face, inclined at the flange angle δ to the
//! wheel's axle: upright, its penetration is u·sin δ − h·cos δ (u: the flange point's
//! lateral advance past the clearance, h: its rise). The face turns with the wheel, so a
//! wheelset rolled by φ towards its flanging wheel meets the rail at δ − φ. Friction on the flange is an elastic–slip element: it sticks until the shear
//! reaches μ × the flange force, so a wheel below Nadal's limit (tan δ − μ)/(1 + μ tan δ)
//! holds on the flange and one above it climbs; nothing but the contact decides it.
//!
//! Wheel lift is EN 15227's: the rise of the flange contact point above its seated
//! position while the wheel is still on its rail, so at most the flange height (a step
//! that carries it past is counted at that height, not by its overshoot, which grows with
//! the step). A wheel whose flange rises past the flange height has climbed the rail: it is derailed (with its time), loses its flange
//! restraint and runs on whatever its tread finds: the rail head while it is over it, else
//! the flank and sleepers. Y/Q above Nadal's limit is reported, not acted on: its longest
//! spell (s) and the distance the wheel rolled in it (m), against `nadal_time` (the JNR
//! criterion's 0.05 s).
//!
//! Tread friction is regularised Coulomb, μ·N·v/√(v² + v_s²): below the regularisation
//! speed it acts like creep (a damper of μ·N/v_s).

use super::elements::{Kinematics, Loads, V3};

/// Width over which the rail head's corner rounds into its flank, m (its ~13 mm radius).
const RAIL_CORNER: f64 = 0.013;

/// The tread friction's largest damping, × the contact's effective mass / dt: 90 % of the
/// 2m/dt below which an explicit step stays stable with a damper.
pub const FRICTION_DAMPING_LIMIT: f64 = 1.8;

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
    /// The mass the tread's friction drives at the contact point, kg: the wheelset's
    /// translation, its spin (the contact a radius below the axle) and its yaw (the
    /// contact half a gauge aside), shared by its two wheels, ½ / (1/m + r²/I_yy +
    /// h²/I_zz). The regularised friction's damping, μN/v_slip, is kept below
    /// `FRICTION_DAMPING_LIMIT` × this mass / dt: stable at any step, so friction never
    /// limits the step and a meganewton tread force cannot make it chatter.
    pub mass: f64,
    pub nadal_limit: f64,
    pub nadal_time: f64,
    pub rail_head_width: f64,
    pub rail_height: f64,
    /// Fall of the rail's flank per metre of lateral travel past the rail head, -.
    pub rail_flank_slope: f64,
    pub sleeper_friction: f64,
    /// Radius of the rail head's crown, m.
    pub crown_radius: f64,
    /// The tread's width inboard of the nominal contact circle (to the flange root) and
    /// outboard of it (to the wheel's outer face), m.
    pub tread_inboard: f64,
    pub tread_outboard: f64,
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
    /// Height and slope of the rail's surface at `lateral` (m from the rail centre, +:
    /// outward), without the sleepers' floor: the crown, the corner (its slope growing
    /// linearly over `RAIL_CORNER` to the flank's) and the flank. Concave, with height and
    /// slope continuous.
    #[inline]
    fn rail_surface(&self, lateral: f64) -> (f64, f64) {
        let (h, r, k, b) = (
            0.5 * self.rail_head_width,
            self.crown_radius,
            self.rail_flank_slope,
            RAIL_CORNER,
        );
        let a = lateral.abs();
        let sh = h / r; // the crown's fall per metre at the head's edge
        let (g, slope) = if a <= h {
            (-0.5 * a * a / r, -a / r)
        } else if a < h + b {
            let u = a - h;
            (
                -0.5 * h * h / r - sh * u - 0.5 * (k - sh) * u * u / b,
                -sh - (k - sh) * u / b,
            )
        } else {
            let u = a - h;
            (-0.5 * h * h / r - 0.5 * (k + sh) * b - k * (u - b), -k)
        };
        (g, slope * lateral.signum())
    }

    /// Where on the rail's surface a straight tread of slope `t` (its rise per metre
    /// outward) touches first: where the surface's slope is `t`, m from the rail centre
    /// (±∞ when the tread is steeper than the flank: then its lower end touches first).
    #[inline]
    fn tangency(&self, t: f64) -> f64 {
        let (h, r, k) = (
            0.5 * self.rail_head_width,
            self.crown_radius,
            self.rail_flank_slope,
        );
        let (m, sh) = (t.abs(), h / r);
        let a = if m <= sh {
            m * r
        } else if m < k {
            h + RAIL_CORNER * (m - sh) / (k - sh)
        } else {
            f64::INFINITY
        };
        -a * t.signum()
    }

    /// Elastic energy of the contact: tread and flange penalties and the flange's stuck shear.
    pub fn stored_energy(&self, s: &WheelState) -> f64 {
        0.5 * self.stiffness * (s.pen.max(0.0).powi(2) + s.flange_pen.max(0.0).powi(2))
            + 0.5 * s.flange_shear.norm_squared() / self.flange_shear_stiffness
    }

    #[inline(always)]
    pub fn apply(&self, k: &Kinematics, dt: f64, time: f64, s: &mut WheelState, out: &mut Loads) {
        let b = self.body;
        let rot = &k.r[b];
        let axle = rot.column(1).into_owned();
        let centre = k.x[b] + rot * V3::new(0.0, self.side * self.half_spacing, 0.0);
        // Lowest point of the disc at the nominal contact circle: −z projected into the
        // wheel's plane.
        let mut down = V3::new(0.0, 0.0, -1.0) + axle.z * axle;
        let nd = down.norm();
        down = if nd > 1e-12 {
            down / nd
        } else {
            V3::new(0.0, 0.0, -1.0)
        };
        let p0 = centre + self.radius * down;
        // The side in the track's frame: a train turned half a turn has its left wheels
        // on the track's right.
        let side = if axle.y >= 0.0 { self.side } else { -self.side };
        let lateral0 = side * p0.y - self.half_spacing;
        // The tread's lowest generator, p0 + a·(outward along the axle), a from
        // −tread_inboard to tread_outboard: in the track's lateral coordinate it runs from
        // `lo` to `hi` at slope `t`.
        let outward = self.side * axle;
        let c = axle.y.abs().max(1e-12);
        let t = outward.z / c;
        let (lo, hi) = (
            lateral0 - c * self.tread_inboard,
            lateral0 + c * self.tread_outboard,
        );
        let at = self.tangency(t).clamp(lo, hi);
        let (rail, rail_slope) = self.rail_surface(at);
        let z_at = |l: f64| p0.z + t * (l - lateral0);
        // The sleepers' floor, met first by the tread's lower end.
        let low_end = if t >= 0.0 { lo } else { hi };
        let floor = -self.rail_height;
        let (lateral, ground, slope, on_rail) = if floor - z_at(low_end) > rail - z_at(at) {
            (low_end, floor, 0.0, false)
        } else {
            let on_head = at.abs() <= 0.5 * self.rail_head_width + RAIL_CORNER;
            (at, rail, rail_slope, on_head)
        };
        let p = p0 + ((lateral - lateral0) / c) * outward;
        let vp = k.v[b] + k.w[b].cross(&(p - k.x[b]));
        let mu = if on_rail {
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
            let vs = self
                .slip_velocity
                .max(mu * normal * dt / (FRICTION_DAMPING_LIMIT * self.mass));
            let norm = (slip.norm_squared() + vs * vs).sqrt();
            let ff = -mu * normal / norm * slip;
            force += ff + normal * n;
            work -= ff.dot(&slip) * dt;
        }
        work += 0.5 * (s.normal + normal) * (pen.max(0.0) - s.pen.max(0.0));

        // Flange against the gauge corner, at the flange contact point.
        let pf = p0 - self.side * self.flange_offset * axle + self.flange_drop * down;
        let vf = k.v[b] + k.w[b].cross(&(pf - k.x[b]));
        let lift = pf.z + self.flange_drop;
        let mut flange = 0.0;
        let mut fpen = 0.0;
        let mut shear = V3::zeros();
        let mut fforce = V3::zeros();
        if !s.derailed {
            // The flange's face turns with the wheel: its normal (the rail corner's push on
            // the wheel, inward and up) is at the flange angle from the wheel's own axis,
            // so a wheelset rolled towards its flanging wheel meets the rail at a flatter
            // angle (δ less the roll) and climbs sooner. The rail's gauge corner is where an
            // upright flange meets it after the clearance.
            let nrm = -self.sin_flange * outward - self.cos_flange * down;
            let corner = V3::new(
                pf.x,
                side * (self.half_spacing - self.flange_offset + self.clearance),
                -self.flange_drop,
            );
            fpen = (corner - pf).dot(&nrm);
            if fpen > 0.0 {
                let rate = -vf.dot(&nrm);
                flange = (self.stiffness * fpen + self.damping * rate).max(0.0);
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
            // Lift on the rail ends at the flange height: the step that carries the flange
            // past it (by up to one step's rise) counts it where it left the rail.
            s.max_lift = s.max_lift.max(lift.min(self.flange_height));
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
