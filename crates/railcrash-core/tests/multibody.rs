//! The 3D coupler element against closed-form statics: a compressed bar at a known pitch
//! pushes each car end vertically by F·sin(pitch); past the hinge limit the stop adds a
//! moment k_stop·(angle − limit).

use nalgebra::Matrix3;
use railcrash_core::laws::{AxialLaw, Hinge, HingeParams, SpringDamper};
use railcrash_core::multibody::elements::{Coupler, CouplerState, Kinematics, Loads, V3};

fn hinge(limit: f64, stop: f64) -> Hinge {
    Hinge::linear(0.0, limit, stop).unwrap()
}

/// A coupler from base 0 to base 1 on an axial spring of stiffness `ka`, with `joint` at
/// both ends in both planes.
fn coupler(
    len: f64,
    ka: f64,
    joint: Hinge,
    buckling: Option<railcrash_core::laws::BucklingModel>,
) -> Coupler {
    Coupler {
        name: "c".into(),
        a: 0,
        b: 1,
        law: AxialLaw::SpringDamper(SpringDamper {
            stiffness: ka,
            damping: 0.0,
        }),
        length: len,
        pitch: joint.clone(),
        yaw: joint,
        buckling,
        pushes: true,
        neutral_pitch: [0.0; 2],
    }
}

/// Apply `c` with the two bases at `x`, moving at `v`, unturned: the forces and torques on
/// each base.
fn apply(c: &Coupler, s: &mut CouplerState, x: [V3; 2], v: [V3; 2]) -> ([V3; 2], [V3; 2]) {
    let r = [Matrix3::identity(); 2];
    let w = [V3::zeros(); 2];
    let kin = Kinematics {
        x: &x,
        r: &r,
        v: &v,
        w: &w,
    };
    let mut f = [V3::zeros(); 2];
    let mut t = [V3::zeros(); 2];
    c.apply(
        &kin,
        s,
        &mut Loads {
            f: &mut f,
            t: &mut t,
        },
    );
    (f, t)
}

/// Forces and torques on base a (index 0) and base b (index 1) with b at `pitch` below a.
fn loads(pitch: f64, limit: f64, stop: f64) -> (f64, [V3; 2], [V3; 2]) {
    let (len, k, squeeze) = (2.0, 1e8, 0.01);
    let c = coupler(len, k, hinge(limit, stop), None);
    let l = len - squeeze;
    let x = [
        V3::zeros(),
        V3::new(-l * pitch.cos(), 0.0, -l * pitch.sin()),
    ];
    let (f, t) = apply(&c, &mut CouplerState::default(), x, [V3::zeros(); 2]);
    (k * squeeze, f, t)
}

#[test]
fn pitched_bar_pushes_each_end_by_f_sin_pitch() {
    for deg in [0.5f64, 2.0, 5.0] {
        let p = deg.to_radians();
        let (n, f, t) = loads(p, 10f64.to_radians(), 1e8);
        // b lies below and behind a: compression pushes b down and back, a up and forward.
        assert!(
            (f[1].z + n * p.sin()).abs() < 1e-9 * n,
            "{deg}°: {}",
            f[1].z
        );
        assert!((f[0].z - n * p.sin()).abs() < 1e-9 * n);
        assert!((f[0] + f[1]).norm() < 1e-6, "momentum");
        assert!(
            t[0].norm() < 1e-9 && t[1].norm() < 1e-9,
            "no hinge moment inside the limit"
        );
    }
}

#[test]
fn beyond_the_limit_the_stop_acts() {
    let (limit, stop) = (3f64.to_radians(), 1e7);
    let p = 5f64.to_radians();
    let (n, f, t) = loads(p, limit, stop);
    let moment = stop * (p - limit);
    // Each base feels the stop's moment about y; the pair of moments is balanced by
    // transverse forces 2M/L on the ends, so the vertical force is no longer F·sin(pitch).
    assert!(
        (t[0].y.abs() - moment).abs() < 1e-6 * moment,
        "{} vs {moment}",
        t[0].y
    );
    assert!((t[1].y.abs() - moment).abs() < 1e-6 * moment);
    let transverse = 2.0 * moment / (2.0 - 0.01);
    assert!(((f[1].z + n * p.sin()).abs() - transverse * p.cos()).abs() < 1e-3 * transverse);
    assert!((f[0] + f[1]).norm() < 1e-6, "momentum");
}

/// A coupler of length `len` between two mounting bases held against rotation: base a
/// fixed at the origin, base b at (-(len - squeeze) + dx, y) moving at (vx, vy). Returns the
/// coupler's force on b (N) and the bar's yaw to base a (rad).
#[allow(clippy::too_many_arguments)]
fn on_b(
    joint: &Hinge,
    len: f64,
    ka: f64,
    squeeze: f64,
    dx: f64,
    y: f64,
    v: (f64, f64),
    s: &mut CouplerState,
) -> (V3, f64) {
    let c = coupler(len, ka, joint.clone(), None);
    let x = [V3::zeros(), V3::new(-(len - squeeze) + dx, y, 0.0)];
    let (f, _) = apply(&c, s, x, [V3::zeros(), V3::new(v.0, v.1, 0.0)]);
    (f[1], s.ends[0].yaw.angle)
}

fn lateral(joint: &Hinge, len: f64, force: f64, y: f64) -> f64 {
    let ka = 1e10;
    let mut s = CouplerState::default();
    on_b(joint, len, ka, force / ka, 0.0, y, (0.0, 0.0), &mut s)
        .0
        .y
}

/// Lateral stiffness at b, N/m: the lateral spring's k_s less the coupler's negative
/// stiffness, by central differences at rest.
fn lateral_stiffness(joint: &Hinge, len: f64, force: f64, ks: f64) -> f64 {
    let dy = 1e-6;
    ks - (lateral(joint, len, force, dy) - lateral(joint, len, force, -dy)) / (2.0 * dy)
}

/// A nonlinear joint spring: k at small angles, stiffening beyond 1°.
fn joint_spring(k: f64, limit: f64, stop: f64) -> Hinge {
    Hinge::try_from(HingeParams {
        spring: vec![
            [0.0, 0.0],
            [1f64.to_radians(), k * 1f64.to_radians()],
            [0.1, 3.0 * k * 0.1],
        ],
        damping: 2e4,
        limit_angle: limit,
        stop_stiffness: stop,
        stop_damping: 1e5,
        friction_arm: 0.0,
        friction_stiffness: 1e7,
    })
    .unwrap()
}

#[test]
fn coupler_buckles_at_twice_the_joint_stiffness_over_length_plus_the_lateral_spring() {
    // Closed form: the bar turns by θ = y/L at both joints; compression P does P·L·θ²/2 of
    // work against 2·½kθ² in the joints and ½k_s·y² in the spring: P_cr = 2k/L + k_s·L.
    let (len, k) = (2.0, 2.0e6);
    let joint = joint_spring(k, 0.35, 1e8);
    for ks in [0.0, 1.5e6] {
        let expected = 2.0 * k / len + ks * len;
        // The load at which the lateral stiffness crosses zero, by bisection.
        let (mut lo, mut hi) = (0.5 * expected, 1.5 * expected);
        assert!(lateral_stiffness(&joint, len, lo, ks) > 0.0);
        assert!(lateral_stiffness(&joint, len, hi, ks) < 0.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if lateral_stiffness(&joint, len, mid, ks) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let p_cr = 0.5 * (lo + hi);
        assert!(
            (p_cr / expected - 1.0).abs() < 0.02,
            "k_s = {ks}: P_cr {p_cr} N, closed form {expected} N"
        );
    }
}

/// Base b's motion from a 1 mm sideways offset, integrated (symplectic Euler) for `time`
/// with a constant `force` pushing it towards a (so the bar stays loaded however far it
/// swings) and a lateral spring `ks`: the final yaw of the bar, rad.
fn settle(joint: &Hinge, force: f64, ks: f64, time: f64) -> f64 {
    let (len, ka, m, dt) = (2.0, 1e9, 400.0, 1e-5);
    let (mut dx, mut y, mut vx, mut vy) = (0.0, 1e-3, 0.0, 0.0);
    let mut s = CouplerState::default();
    let mut yaw = 0.0;
    for _ in 0..(time / dt) as usize {
        let (f, a) = on_b(joint, len, ka, force / ka, dx, y, (vx, vy), &mut s);
        yaw = a;
        // The axial motion is damped (4 % critical) so the push settles.
        vx += dt * (f.x + force - 2.0 * 0.04 * (ka * m).sqrt() * vx) / m;
        vy += dt * (f.y - ks * y) / m;
        dx += dt * vx;
        y += dt * vy;
    }
    yaw
}

#[test]
fn below_the_critical_load_the_bar_straightens_above_it_only_the_stop_holds_it() {
    let (len, k, ks) = (2.0, 2.0e6, 1.5e6);
    let p_cr = 2.0 * k / len + ks * len;
    let limit = 20f64.to_radians();
    // A linear spring, so nothing past the critical load holds the bar short of the stop.
    let joint = Hinge::try_from(HingeParams {
        spring: vec![[0.0, 0.0], [1.0, k]],
        ..joint_spring(k, limit, 5e8).params().clone()
    })
    .unwrap();
    let below = settle(&joint, 0.9 * p_cr, ks, 2.0);
    assert!(below.abs() < 1e-3 / len * 0.05, "0.9 P_cr: {below} rad");
    let above = settle(&joint, 1.1 * p_cr, ks, 2.0);
    // Held at the limit: past it by no more than the stop's give under the load's moment.
    let give = 1.1 * p_cr * len * limit.sin() / 5e8;
    assert!(
        above > limit && above < limit + 2.0 * give,
        "1.1 P_cr: {} deg against a {} deg stop",
        above.to_degrees(),
        limit.to_degrees()
    );
}

/// Apply `c` with base b at `squeeze` (m) of compression and `pitch` (rad) below base a;
/// the bar's force, N.
fn squeezed(c: &Coupler, s: &mut CouplerState, squeeze: f64, pitch: f64) -> f64 {
    let l = c.length - squeeze;
    let x = [
        V3::zeros(),
        V3::new(-l * pitch.cos(), 0.0, -l * pitch.sin()),
    ];
    apply(c, s, x, [V3::zeros(); 2]);
    s.f
}

#[test]
fn a_buckled_drawbar_reloaded_at_a_smaller_angle_stays_at_or_below_its_buckled_cap() {
    use railcrash_core::laws::{BucklingModel, BucklingParams};
    let buckling = BucklingModel::try_from(BucklingParams {
        plastic_moment: 3.5e5,
        squash_load: 1e7,
        eccentricity: 0.01,
        eccentricity_per_radian: 2.0,
    })
    .unwrap();
    let c = coupler(2.0, 1e9, hinge(0.5, 1e8), Some(buckling.clone()));
    let (big, small) = (3f64.to_radians(), 0.5f64.to_radians());
    let mut s = CouplerState::default();
    squeezed(&c, &mut s, 0.0, big); // the joints take up the angle
                                    // Load at 3° until the hinge yields, and on past it.
    let mut squeeze = 0.0;
    let mut cap = 0.0;
    while squeeze < 0.02 {
        squeeze += 1e-5;
        let f = squeezed(&c, &mut s, squeeze, big);
        if s.hinge.yielded && cap == 0.0 {
            cap = f;
        }
    }
    assert!(
        cap > 0.0 && (cap / buckling.load(big) - 1.0).abs() < 0.01,
        "yields at N_b(3°)"
    );
    assert!(
        s.hinge.shortening > 0.01,
        "shortened plastically: {}",
        s.hinge.shortening
    );
    let kinked = s.f;
    assert!(
        kinked < cap,
        "the kink lowers what it carries: {kinked} < {cap}"
    );
    // Unload, turn the bar back to 0.5° and reload far past where it buckled.
    while s.f > 0.0 {
        squeeze -= 1e-5;
        squeezed(&c, &mut s, squeeze, small);
    }
    assert!(
        buckling.load(small) > 1.2 * cap,
        "a fresh bar at 0.5° would carry more"
    );
    let mut most: f64 = 0.0;
    for _ in 0..4000 {
        squeeze += 1e-5;
        most = most.max(squeezed(&c, &mut s, squeeze, small));
    }
    assert!(most <= kinked * (1.0 + 1e-9), "reloaded: {most} > {kinked}");
    // Joints with a 4° stop: the kink stops growing at twice that, L·(1 − cos 4°) of
    // shortening, and the bar goes on yielding there, never above its buckled load.
    let stop = 4f64.to_radians();
    let c = Coupler {
        pitch: hinge(stop, 1e8),
        yaw: hinge(stop, 1e8),
        ..c
    };
    let mut s = CouplerState::default();
    squeezed(&c, &mut s, 0.0, big);
    let (mut squeeze, mut cap, mut last) = (0.0, 0.0, 0.0);
    for _ in 0..15000 {
        squeeze += 1e-5;
        last = squeezed(&c, &mut s, squeeze, big);
        if s.hinge.yielded && cap == 0.0 {
            cap = last;
        }
        assert!(cap == 0.0 || last <= cap * (1.0 + 1e-9), "{last} > {cap}");
    }
    let locks = 2.0 * (1.0 - stop.cos());
    assert!(
        (s.hinge.shortening - locks).abs() < 1e-12
            && (s.hinge.kink_angle(2.0) - 2.0 * stop).abs() < 1e-9
    );
    assert!(
        last > 0.0 && last < cap,
        "a plateau below the buckled load: {last}"
    );
    // Folded past three quarters of its length the bar is solid: head bears on head.
    let folded = squeezed(&c, &mut s, 0.8 * 2.0, big);
    assert!(folded >= 1e9 * 0.05 * 2.0, "{folded}");
}

mod wheel_rail {
    use nalgebra::Matrix3;
    use railcrash_core::multibody::elements::{Kinematics, Loads, V3};
    use railcrash_core::multibody::wheel::{Wheel, WheelState};

    fn wheel(mu: f64) -> Wheel {
        let delta = 70f64.to_radians();
        Wheel {
            name: "w".into(),
            body: 0,
            side: 1.0,
            radius: 0.43,
            half_spacing: 0.75,
            flange_offset: 0.035,
            flange_drop: 0.01,
            flange_height: 0.028,
            sin_flange: delta.sin(),
            cos_flange: delta.cos(),
            clearance: 0.009,
            stiffness: 1e9,
            damping: 2e5,
            friction: mu,
            slip_velocity: 0.01,
            flange_shear_stiffness: 1e8,
            mass: 1000.0,
            nadal_limit: (delta.tan() - mu) / (1.0 + mu * delta.tan()),
            nadal_time: 0.05,
            rail_head_width: 0.07,
            rail_height: 0.172,
            rail_flank_slope: 2.5,
            sleeper_friction: 0.5,
            crown_radius: 0.3,
            tread_inboard: 0.03,
            tread_outboard: 0.065,
        }
    }

    /// The rail's force on a wheelset whose left wheel is at lateral offset `y` (m) from
    /// centred and `lift` (m) above the rail top, moving at `v`.
    fn contact_moving(
        w: &Wheel,
        s: &mut WheelState,
        y: f64,
        lift: f64,
        v: V3,
        time: f64,
        dt: f64,
    ) -> V3 {
        let x = [V3::new(0.0, y, 0.43 + lift)];
        let r = [Matrix3::identity()];
        let vv = [v];
        let om = [V3::zeros()];
        let kin = Kinematics {
            x: &x,
            r: &r,
            v: &vv,
            w: &om,
        };
        let mut f = [V3::zeros()];
        let mut t = [V3::zeros()];
        w.apply(
            &kin,
            dt,
            time,
            s,
            &mut Loads {
                f: &mut f,
                t: &mut t,
            },
        );
        f[0]
    }

    fn contact(w: &Wheel, s: &mut WheelState, y: f64, lift: f64, time: f64) -> V3 {
        contact_moving(w, s, y, lift, V3::zeros(), time, 1e-4)
    }

    /// The rail's force and moment on a wheelset at rest at `x`, turned by `r`.
    fn at_rest(w: &Wheel, s: &mut WheelState, x: V3, r: Matrix3<f64>) -> (V3, V3) {
        let (x, r, z) = ([x], [r], [V3::zeros()]);
        let kin = Kinematics {
            x: &x,
            r: &r,
            v: &z,
            w: &z,
        };
        let (mut f, mut t) = ([V3::zeros()], [V3::zeros()]);
        w.apply(
            &kin,
            1e-4,
            0.0,
            s,
            &mut Loads {
                f: &mut f,
                t: &mut t,
            },
        );
        (f[0], t[0])
    }

    #[test]
    fn tread_carries_stiffness_times_penetration() {
        let w = wheel(0.3);
        let mut s = WheelState::default();
        let f = contact(&w, &mut s, 0.0, -1e-4, 0.0);
        assert!((f.z - 1e9 * 1e-4).abs() < 1e-6 && f.y.abs() < 1e-9);
    }

    #[test]
    fn flange_force_is_normal_to_a_face_at_the_flange_angle() {
        // Lifted off the tread and pressed past the clearance: only the flange touches,
        // and without sliding its force is normal to the face: Y/Q = tan δ.
        let w = wheel(0.3);
        let mut s = WheelState::default();
        let f = contact(&w, &mut s, 0.009 + 0.004, 0.001, 0.0);
        assert!(
            f.y < 0.0 && f.z > 0.0,
            "the rail pushes the wheel back and up: {f:?}"
        );
        assert!((-f.y / f.z - 70f64.to_radians().tan()).abs() < 1e-9);
        let pen = 0.004 * 70f64.to_radians().sin() - 0.001 * 70f64.to_radians().cos();
        assert!((f.norm() - 1e9 * pen).abs() < 1e-3 * 1e9 * pen);
    }

    #[test]
    fn the_flange_force_acts_at_the_flange_contact_point() {
        // Inboard of the tread contact by the flange offset and below it by the drop: about
        // the wheelset's centre its moment is that point's arm crossed with the force.
        let w = wheel(0.3);
        let mut s = WheelState::default();
        let x = [V3::new(0.0, 0.013, 0.43 + 0.001)];
        let r = [Matrix3::identity()];
        let z = [V3::zeros()];
        let kin = Kinematics {
            x: &x,
            r: &r,
            v: &z,
            w: &z,
        };
        let mut f = [V3::zeros()];
        let mut t = [V3::zeros()];
        w.apply(
            &kin,
            1e-4,
            0.0,
            &mut s,
            &mut Loads {
                f: &mut f,
                t: &mut t,
            },
        );
        let arm = V3::new(0.0, 0.75 - 0.035, -0.43 - 0.01);
        assert!((t[0] - arm.cross(&f[0])).norm() < 1e-9 * f[0].norm());
    }

    /// A wheel of weight Q on its flange alone, pushed outward by a steady force `h`,
    /// integrated for `time`: its largest lift and whether it climbed.
    fn pushed(w: &Wheel, h: f64, time: f64) -> (f64, bool) {
        let (m, g, dt) = (w.mass, 9.80665, 1e-5);
        let (delta, q) = (70f64.to_radians(), w.mass * 9.80665);
        // Start seated on the flange in static equilibrium with the weight alone.
        let mut lift = 1e-3;
        let mut y =
            w.clearance + (lift * delta.cos() + q / delta.cos() / w.stiffness) / delta.sin();
        let mut v = V3::zeros();
        let mut s = WheelState::default();
        let mut most: f64 = 0.0;
        let mut t = 0.0;
        while t < time && !s.derailed {
            let f = contact_moving(w, &mut s, y, lift, v, t, dt);
            // Ramped over 0.1 s, so that it is steady rather than a blow.
            let push = h * (t / 0.1).min(1.0);
            v += dt * (f + V3::new(0.0, push, -m * g)) / m;
            y += dt * v.y;
            lift += dt * v.z;
            most = most.max(s.lift);
            t += dt;
        }
        (most, s.derailed)
    }

    #[test]
    fn a_wheel_pushed_sideways_climbs_its_flange_above_the_friction_limit_and_holds_below() {
        // Closed form for a wheel sliding (not rolling) on a face at δ with Coulomb
        // friction μ opposing the climb: it holds while H/Q < (tan δ + μ)/(1 − μ tan δ).
        let mu = 0.1;
        let w = wheel(mu);
        let t = 70f64.to_radians().tan();
        let limit = (t + mu) / (1.0 - mu * t);
        let q = w.mass * 9.80665;
        let (below, climbed) = pushed(&w, 0.9 * limit * q, 1.0);
        assert!(!climbed && below < 2e-3, "0.9 × the limit: lift {below} m");
        let (_, climbed) = pushed(&w, 1.1 * limit * q, 1.0);
        assert!(climbed, "1.1 × the limit climbs and derails");
        // Frictionless, the limit is tan δ itself.
        let w0 = wheel(0.0);
        assert!(!pushed(&w0, 0.9 * t * q, 1.0).1 && pushed(&w0, 1.1 * t * q, 1.0).1);
    }

    #[test]
    fn y_over_q_above_nadal_is_reported_not_acted_on() {
        let w = wheel(0.3);
        assert!(70f64.to_radians().tan() > w.nadal_limit);
        let mut s = WheelState::default();
        let mut t = 0.0;
        while t < 0.0799 {
            contact(&w, &mut s, 0.013, 0.001, t);
            t += 1e-4;
        }
        assert!(!s.derailed, "the flange still holds");
        assert!(
            (s.max_over_nadal - 0.08).abs() < 2e-4,
            "{}",
            s.max_over_nadal
        );
    }

    #[test]
    fn lift_above_the_flange_height_derails_at_once() {
        let w = wheel(0.3);
        let mut s = WheelState::default();
        contact(&w, &mut s, 0.0, 0.029, 0.3);
        assert!(s.derailed && s.derail_time == 0.3);
        let mut s = WheelState::default();
        contact(&w, &mut s, 0.0, 0.027, 0.3);
        assert!(!s.derailed);
        // Derailed: no flange restraint any more, and the lift no longer counts; the lift
        // on the rail is counted up to where the wheel left it, the flange height.
        let mut s = WheelState::default();
        contact(&w, &mut s, 0.0, 0.029, 0.3);
        let f = contact(&w, &mut s, 0.013, 0.001, 0.31);
        assert!(
            f.norm() == 0.0 && s.max_lift == w.flange_height,
            "{f:?} {}",
            s.max_lift
        );
    }

    /// The height at which a level wheel at lateral offset `y` first touches, from its
    /// tread force: none just above it, stiffness × 0.1 mm just below.
    fn touches_at(w: &Wheel, y: f64, ground: f64) {
        let mut s = WheelState::default();
        contact(w, &mut s, 0.0, 0.029, 0.0); // derailed: the flange no longer acts
        assert!(s.derailed);
        let above = contact(w, &mut s, y, ground + 1e-4, 0.1);
        assert_eq!(above.z, 0.0, "at y = {y}: touching above {ground}");
        let below = contact(w, &mut s, y, ground - 1e-4, 0.1);
        assert!(
            (below.z - 1e9 * 1e-4).abs() < 1e-3 * 1e5,
            "at y = {y}: {below:?} 0.1 mm below {ground}"
        );
    }

    #[test]
    fn a_wheel_moved_sideways_past_the_head_falls_by_the_height_the_geometry_gives() {
        // The tread runs from 30 mm inside its contact circle to 65 mm outside it; the
        // head (70 mm wide, crowned at R = 0.3 m) falls h²/2R = 2.04 mm by its edges, and
        // 172 mm below its top are the sleepers.
        let w = wheel(0.3);
        let edge = -0.035f64.powi(2) / (2.0 * 0.3);
        // The tread still over the crown's top: no fall.
        touches_at(&w, -0.02, 0.0);
        touches_at(&w, 0.025, 0.0);
        // Its inner edge (outward) or outer edge (inward) at the head's edge.
        touches_at(&w, 0.035 + 0.03, edge);
        touches_at(&w, -0.035 - 0.065, edge);
        // Off the rail either way: on the sleepers.
        touches_at(&w, 0.25, -0.172);
        touches_at(&w, -0.3, -0.172);
    }

    #[test]
    fn a_rolled_wheel_touches_the_crown_where_its_tread_is_tangent() {
        // Rolled by φ its tread rises outward at tan φ: it touches the crown R·tan φ
        // inward of the rail centre, and the contact runs across the head as it rolls.
        let w = wheel(0.3);
        for phi in [0.02f64, 0.05, -0.05, 0.09] {
            let mut s = WheelState::default();
            let r = [
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), phi)
                    .into_inner(),
            ];
            // The contact circle's lowest point 10 mm inward of the rail centre (so that the
            // tread covers the tangency) and 10 mm below the rail top.
            let axle = r[0] * V3::new(0.0, 1.0, 0.0);
            let down = (V3::new(0.0, 0.0, -1.0) + axle.z * axle).normalize();
            let p0 = V3::new(0.0, 0.75 - 0.01, -0.01);
            let x = [p0 - 0.43 * down - 0.75 * axle];
            at_rest(&w, &mut s, x[0], r[0]);
            let expected = -0.3 * phi.tan();
            assert!(
                (s.lateral - expected).abs() < 1e-12 && s.pen > 0.0,
                "φ = {phi}: the contact {} m against {expected}",
                s.lateral
            );
        }
    }

    #[test]
    fn a_rolled_flange_meets_the_rail_at_its_angle_less_the_roll() {
        // Rolled by φ towards its flanging wheel (that wheel's side down), the flange
        // face's normal is at δ − φ: lifted off its tread, it is pushed back and up at
        // Y/Q = tan(δ − φ).
        let w = wheel(0.0);
        for phi in [0.0f64, 0.1, 0.2] {
            let mut s = WheelState::default();
            let r = [
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), -phi)
                    .into_inner(),
            ];
            // Its flange point 0.1 mm into the rail's gauge corner, moved 20 mm up the face:
            // the tread clear of the head.
            let axle = r[0] * V3::new(0.0, 1.0, 0.0);
            let down = (V3::new(0.0, 0.0, -1.0) + axle.z * axle).normalize();
            let de = 70f64.to_radians() - phi;
            let normal = V3::new(0.0, -de.sin(), de.cos());
            let up_the_face = V3::new(0.0, de.cos(), de.sin());
            let corner = V3::new(0.0, 0.75 - 0.035 + 0.009, -0.01);
            let pf = corner - 1e-4 * normal + 0.02 * up_the_face;
            let x = [pf + 0.035 * axle - 0.01 * down - 0.43 * down - 0.75 * axle];
            let (f, _) = at_rest(&w, &mut s, x[0], r[0]);
            assert!(s.flange_force > 0.0 && s.normal == 0.0, "φ = {phi}: {s:?}");
            let expected = (70f64.to_radians() - phi).tan();
            assert!(
                (-f.y / f.z - expected).abs() < 1e-9,
                "φ = {phi}: Y/Q {} against {expected}",
                -f.y / f.z
            );
        }
    }

    #[test]
    fn the_ground_falls_continuously_off_the_rail_head() {
        // A derailed wheel beside the rail, 2 mm above the sleepers, moved towards the rail:
        // it meets the rail's flank, which pushes it back out with a force continuous in its
        // lateral position, never a step up onto the rail top.
        let w = wheel(0.3);
        let mut s = WheelState::default();
        contact(&w, &mut s, 0.0, 0.029, 0.0);
        assert!(s.derailed);
        let mut last: Option<V3> = None;
        let mut touched = false;
        for i in 0..2000 {
            let y = 0.25 - i as f64 * 1e-4;
            let f = contact(&w, &mut s, y, -0.170, 0.1);
            if s.pen > 0.01 {
                break;
            }
            if let Some(prev) = last {
                // The profile's height and slope are continuous: over a 0.1 mm move the
                // force changes by at most k·(1 + slope²)·dy; a step would be k × its height.
                let jump: V3 = f - prev;
                let bound = 1.1 * 1e9 * (1.0 + 2.5f64.powi(2)) * 1e-4;
                assert!(
                    jump.norm() < bound,
                    "a step in the ground at y = {y}: {jump:?}"
                );
            }
            if s.pen > 0.0 {
                touched = true;
                assert!(
                    f.y > 0.0 && f.z > 0.0,
                    "pushed back out and up at y = {y}: {f:?}"
                );
            }
            last = Some(f);
        }
        assert!(touched);
        // On the sleepers, well beyond the rail, the ground is flat again.
        let on_sleepers = contact(&w, &mut s, 0.3, -0.172 - 1e-4, 0.1);
        assert!((on_sleepers.z - 1e9 * 1e-4).abs() < 1e-6 && on_sleepers.y.abs() < 1e-6);
    }
}

mod linearised {
    //! The linear analysis (`multibody::linear`) on models built by hand, against closed
    //! forms: its tangent is the model's own, so these test the differencing and the modes.
    use nalgebra::UnitQuaternion;
    use railcrash_core::clock::Clock;
    use railcrash_core::laws::{AxialLaw, Hinge, SpringDamper};
    use railcrash_core::multibody::elements::{Body, Bushing, Coupler, Motion, V3};
    use railcrash_core::multibody::linear::{growing_modes, tangent};
    use railcrash_core::multibody::run::forces_at;
    use railcrash_core::multibody::{Model, State};
    use railcrash_core::scenario::{Acceptance, Criteria};

    pub(super) fn body(name: &str, mass: f64, inertia: f64, motion: Motion) -> Body {
        Body {
            name: name.into(),
            mass,
            inertia: V3::new(inertia, inertia, inertia),
            motion,
        }
    }

    /// A stiff bushing from the fixed ground to body `b` at `at`, with lateral stiffness
    /// `ky` and everything else held.
    fn on_ground(b: usize, at: V3, ky: f64) -> Bushing {
        Bushing {
            name: format!("ground-{b}"),
            a: 0,
            b,
            pa: at,
            pb: V3::zeros(),
            k: V3::new(1e10, ky, 1e10),
            c: V3::zeros(),
            kr: V3::new(1e10, 1e10, 0.0),
            cr: V3::zeros(),
            preload: V3::zeros(),
            tilt_only: false,
            guide: false,
        }
    }

    pub(super) fn model(
        bodies: Vec<Body>,
        x0: Vec<V3>,
        bushings: Vec<Bushing>,
        couplers: Vec<Coupler>,
    ) -> Model {
        let n = bodies.len();
        let reach = (couplers.iter())
            .map(|c| railcrash_core::reach::Reach::of(&c.law, 1.0))
            .collect();
        Model {
            name: "hand-built".into(),
            bodies,
            x0,
            q0: vec![UnitQuaternion::identity(); n],
            v0: vec![V3::zeros(); n],
            w0: vec![V3::zeros(); n],
            bushings,
            axials: vec![],
            couplers,
            reach,
            body_pairs: vec![],
            wheels: vec![],
            cars: vec![],
            front_devices: vec![],
            obstacle_devices: vec![],
            buffers: vec![],
            mass_scaling: None,
            subcycling: None,
            units: Default::default(),
            wheelsets: vec![],
            push: None,
            brakes: vec![],
            // Not read by the tangent.
            criteria: Criteria {
                buckled_angle: 0.05,
                buckled_offset: 0.05,
                onset_angle: 0.02,
            },
            acceptance: Acceptance {
                max_mean_deceleration: 50.0,
                wheel_lift_fraction: 0.75,
                crush_zone: 0.1,
                survival_space_reduction: 0.05,
            },
            clock: Clock {
                dt: 1e-5,
                dt_critical: 1e-5,
                dt_limited_by: String::new(),
                n_steps: 1,
                sample_every: 1,
                stream_every: 1,
                end_time: 1e-5,
                energy_limit: 1.0,
                stored_every_sample: false,
                output_interval: 1e-5,
                max_recording_bytes: 1e9,
                crush_allowance: 1.0,
                max_element_steps: 1e12,
                user_dt: false,
                interpolated: false,
                collision_end: Default::default(),
            },
            element_steps: 0.0,
        }
    }

    fn coupler(a: usize, b: usize, len: f64, k: f64) -> Coupler {
        Coupler {
            name: "c".into(),
            a,
            b,
            law: AxialLaw::SpringDamper(SpringDamper {
                stiffness: 1e10,
                damping: 0.0,
            }),
            length: len,
            pitch: Hinge::linear(k, 0.5, 0.0).unwrap(),
            yaw: Hinge::linear(k, 0.5, 0.0).unwrap(),
            buckling: None,
            pushes: true,
            neutral_pitch: [0.0; 2],
        }
    }

    /// Whether anything grows in `m` at rest in its initial pose.
    fn grows(m: &Model) -> bool {
        let mut s = State::new(m);
        forces_at(m, &mut s);
        !growing_modes(&tangent(m, &s, 1e-7)).is_empty()
    }

    /// Bisection on the compression at which `build(P)` first grows, N.
    fn critical(build: impl Fn(f64) -> Model, lo: f64, hi: f64) -> f64 {
        let (mut lo, mut hi) = (lo, hi);
        assert!(!grows(&build(lo)) && grows(&build(hi)), "bracket");
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if grows(&build(mid)) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    }

    #[test]
    fn a_coupler_between_held_bases_kinks_at_twice_k_over_l_plus_k_s_l() {
        // Base a fixed; base b held against rotation and in x and z, on a lateral spring
        // k_s; the bar compressed by P through its initial geometry.
        let (len, k, ks) = (2.0, 2.0e6, 1.5e6);
        let build = |p: f64| {
            let xb = V3::new(-(len - p / 1e10), 0.0, 0.0);
            let mut held = on_ground(2, xb, ks);
            held.kr = V3::new(1e10, 1e10, 1e10);
            model(
                vec![
                    body("ground", 1.0, 1.0, Motion::Fixed),
                    body("a", 1.0, 1.0, Motion::Fixed),
                    body("b", 400.0, 40.0, Motion::Free),
                ],
                vec![V3::zeros(), V3::zeros(), xb],
                vec![held],
                vec![coupler(1, 2, len, k)],
            )
        };
        let expected = 2.0 * k / len + ks * len;
        let p = critical(build, 0.5 * expected, 1.5 * expected);
        assert!((p / expected - 1.0).abs() < 0.02, "{p} against {expected}");
    }

    #[test]
    fn two_cars_on_lateral_springs_kink_where_their_energy_stops_being_a_minimum() {
        // Two car bodies on lateral springs k_b at ±s (free to slide and yaw), each with a
        // light base held rigidly at its end, a distance a from its centre; the coupler of
        // length L between the bases with joints k. Closed form (the bodies' y and ψ):
        // P_cr = 1/(L·gᵀK⁻¹g), K = 2k_b·diag(1, s², 1, s²) + k·Σ(g − e_ψ)(g − e_ψ)ᵀ.
        let (len, k, kb, s, a) = (2.0, 1.0e6, 3.5e5, 8.75, 11.5);
        type V4 = nalgebra::Vector4<f64>;
        let g: V4 = V4::new(1.0, -a, -1.0, -a) / len;
        let (y1, y2): (V4, V4) = (V4::new(0.0, 1.0, 0.0, 0.0), V4::new(0.0, 0.0, 0.0, 1.0));
        let springs: nalgebra::Matrix4<f64> =
            nalgebra::Matrix4::from_diagonal(&V4::new(1.0, s * s, 1.0, s * s)) * (2.0 * kb);
        let joints: nalgebra::Matrix4<f64> =
            ((g - y1) * (g - y1).transpose() + (g - y2) * (g - y2).transpose()) * k;
        let kmat = springs + joints;
        let expected = 1.0 / (len * g.dot(&(kmat.try_inverse().unwrap() * g)));
        let build = |p: f64| {
            let c1 = V3::zeros();
            let c2 = V3::new(-(2.0 * a + len - p / 1e10), 0.0, 0.0);
            let (b1, b2) = (c1 - V3::new(a, 0.0, 0.0), c2 + V3::new(a, 0.0, 0.0));
            let mut bushings = vec![];
            for (car, c) in [(1, c1), (2, c2)] {
                for side in [1.0, -1.0] {
                    let mut bs = on_ground(car, c + V3::new(side * s, 0.0, 0.0), kb);
                    bs.pb = V3::new(side * s, 0.0, 0.0);
                    bs.kr = V3::new(1e10, 1e10, 0.0);
                    bushings.push(bs);
                }
            }
            for (car, base) in [(1, 3), (2, 4)] {
                bushings.push(Bushing {
                    name: format!("tie-{car}"),
                    a: car,
                    b: base,
                    pa: if car == 1 {
                        V3::new(-a, 0.0, 0.0)
                    } else {
                        V3::new(a, 0.0, 0.0)
                    },
                    pb: V3::zeros(),
                    k: V3::new(1e10, 1e10, 1e10),
                    c: V3::zeros(),
                    kr: V3::new(1e10, 1e10, 1e10),
                    cr: V3::zeros(),
                    preload: V3::zeros(),
                    tilt_only: false,
                    guide: false,
                });
            }
            model(
                vec![
                    body("ground", 1.0, 1.0, Motion::Fixed),
                    body("car1", 30e3, 1.5e6, Motion::Free),
                    body("car2", 30e3, 1.5e6, Motion::Free),
                    body("base1", 400.0, 40.0, Motion::Free),
                    body("base2", 400.0, 40.0, Motion::Free),
                ],
                vec![V3::zeros(), c1, c2, b1, b2],
                bushings,
                vec![coupler(3, 4, len, k)],
            )
        };
        let p = critical(build, 0.5 * expected, 1.5 * expected);
        assert!((p / expected - 1.0).abs() < 0.02, "{p} against {expected}");
    }
}

/// The `reference-3d` preset as the core reads it (the benches' fixture).
fn reference_3d_tree() -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/fixtures/reference-3d.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every number of the vehicle (outside its laws, which check themselves) is checked once,
/// whichever builder reads it: a negative value of any one of them is refused, naming it.
#[test]
fn every_vehicle_number_out_of_range_is_refused_by_name() {
    use railcrash_core::scenario::Scenario;
    use serde_json::Value;
    let base = reference_3d_tree();
    let mut leaves = vec![];
    fn walk(v: &Value, at: String, out: &mut Vec<String>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    // Laws validate themselves as they are read.
                    if !(k.ends_with("_stop") || k.ends_with("_hinge")) {
                        walk(x, format!("{at}.{k}"), out);
                    }
                }
            }
            Value::Number(_) => out.push(at),
            _ => {}
        }
    }
    walk(&base["vehicle"], "vehicle".into(), &mut leaves);
    assert!(leaves.len() > 50, "{leaves:?}");
    for leaf in leaves {
        let mut tree = base.clone();
        let mut node = &mut tree;
        for part in leaf.split('.') {
            node = node.get_mut(part).unwrap();
        }
        // A count (bogies, axles per bogie) out of range is 1; any other number -1.
        *node = if node.is_u64() {
            Value::from(1)
        } else {
            Value::from(-1.0)
        };
        let s: Scenario = serde_json::from_value(tree).unwrap();
        let err = railcrash_core::multibody::Model::build(&s).expect_err(&leaf);
        match err {
            railcrash_core::Error::InvalidParameter { field, .. } => assert_eq!(field, leaf),
            other => panic!("{leaf}: {other:?}"),
        }
    }
}

/// Two neighbouring car bodies that close past what their ends, devices and gaps can take
/// while they still overlap sideways end the run as `bodies_overlap`, naming both; beside
/// each other (a side-swipe past), or within what they can take, they do not.
#[test]
fn car_bodies_closing_past_what_their_ends_can_take_overlap() {
    use railcrash_core::multibody::{Model, State};
    use railcrash_core::scenario::Scenario;
    let s: Scenario = serde_json::from_value(reference_3d_tree()).unwrap();
    let m = Model::build(&s).unwrap();
    let p = m.body_pairs[0].clone();
    assert!(p.allowed > 0.0 && p.width > 0.0);
    let mut st = State::new(&m);
    assert!(m.overlap(&st, 0.0).is_none(), "at the start");
    // The car behind moved up by all it may close, less a millimetre: still within.
    st.x[p.behind].x += p.allowed - 1e-3;
    assert!(m.overlap(&st, 0.1).is_none());
    st.x[p.behind].x += 0.5;
    let stop = m.overlap(&st, 0.2).expect("past what the ends can take");
    assert_eq!(stop.kind, railcrash_core::StopKind::BodiesOverlap);
    assert!((stop.value - (0.5 - 1e-3)).abs() < 1e-9, "{}", stop.value);
    let (a, b) = (&m.bodies[p.ahead].name, &m.bodies[p.behind].name);
    assert!(stop.message.contains(&format!(
        "car bodies {a} and {b} overlap by 0.50 m at 0.200 s"
    )));
    // Beside each other, they pass without touching.
    st.x[p.behind].y += p.width + 0.01;
    assert!(m.overlap(&st, 0.3).is_none());
}

/// A wheelset rolled on its bogie frame by θ moves its axle boxes (at ±b) by ±b·sin θ:
/// within the stops' gap they add nothing, beyond it each box's stop carries its law's
/// force and together they hold the roll with the moment 2·b·F(b·sin θ)·cos θ.
#[test]
fn a_wheelset_rolled_against_its_axle_box_stops_carries_their_moment() {
    use nalgebra::{UnitQuaternion, Vector3};
    use railcrash_core::laws::{BumpStop, BumpStopParams, StopSides};
    use railcrash_core::multibody::run::forces_at;
    use railcrash_core::multibody::{Model, State};
    use railcrash_core::scenario::Scenario;
    let params = BumpStopParams {
        gap: 0.03,
        ramp: 0.01,
        stiffness: 1e7,
        sides: StopSides::Both,
        solid_at: Some(0.02),
        solid_stiffness: 1e9,
    };
    let law = BumpStop::try_from(params.clone()).unwrap();
    let roll_moment = |stop: Option<&BumpStopParams>, theta: f64| {
        let mut tree = reference_3d_tree();
        tree["vehicle"]["primary"]["vertical_stop"] = match stop {
            Some(p) => {
                let mut v = serde_json::to_value(p).unwrap();
                v["kind"] = "bump_stop".into();
                v
            }
            None => serde_json::Value::Null,
        };
        let s: Scenario = serde_json::from_value(tree).unwrap();
        let m = Model::build(&s).unwrap();
        let ws = m.wheelsets[0].body;
        let mut st = State::new(&m);
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), theta) * st.q[ws];
        st.q[ws] = q;
        st.r[ws] = *q.to_rotation_matrix().matrix();
        forces_at(&m, &mut st);
        (st.t[ws].x, s.vehicle.primary_half_spacing)
    };
    for theta in [0.01, 0.02, 0.04, 0.05, -0.06] {
        let (with, b) = roll_moment(Some(&params), theta);
        let (without, _) = roll_moment(None, theta);
        let d: f64 = b * f64::sin(theta);
        let expected = -2.0 * b * law.force(d) * theta.cos();
        let stops = with - without;
        assert!(
            (stops - expected).abs() <= 1e-6 * expected.abs().max(1.0),
            "θ = {theta}: the stops' moment {stops} N·m against {expected}"
        );
        if d.abs() <= 0.03 {
            assert_eq!(stops, 0.0, "within the gap at θ = {theta}");
        }
    }
}

/// Evaluating forces changes the elements' histories and nothing else: a coupler pushed
/// hard by moving its car's rear base shows its force in its state, but its running
/// peak and the events are `observe`'s, so the stability analysis's copies leave them.
#[test]
fn evaluating_forces_keeps_no_statistics() {
    use railcrash_core::multibody::run::forces_at;
    use railcrash_core::multibody::{Model, State};
    use railcrash_core::scenario::Scenario;
    let s: Scenario = serde_json::from_value(reference_3d_tree()).unwrap();
    let m = Model::build(&s).unwrap();
    let mut st = State::new(&m);
    let c = &m.couplers[0];
    // Close the coupler by 5 cm: its rear car's front base moves forward.
    st.x[c.b].x += 0.05;
    let before = st.coupler_stats.clone();
    forces_at(&m, &mut st);
    assert!(st.couplers[0].f > 0.0, "the coupler carries the push");
    assert_eq!(st.coupler_stats, before);
}

mod subcycling {
    //! Two-rate stepping (`scenario::Subcycling`) on a chain built by hand: a light stiff
    //! body (1 kg on 1e6 N/m, 159 Hz) on a heavy soft one (1000 kg on 1e5 N/m to the
    //! ground), along the track. The light body takes substeps inside the heavy one's step.
    use std::sync::atomic::AtomicBool;

    use nalgebra::{Matrix2, Vector2};
    use railcrash_core::multibody::elements::{Bushing, Motion, V3};
    use railcrash_core::multibody::model::{ElementSet, Subcycled};
    use railcrash_core::multibody::Model;

    use super::linearised::{body, model};

    const M: f64 = 1000.0;
    const K: f64 = 1e5;
    const LIGHT: f64 = 1.0;
    const STIFF: f64 = 1e6;

    fn spring(name: &str, a: usize, b: usize, k: f64) -> Bushing {
        Bushing {
            name: name.into(),
            a,
            b,
            pa: V3::zeros(),
            pb: V3::zeros(),
            k: V3::new(k, 0.0, 0.0),
            c: V3::zeros(),
            kr: V3::zeros(),
            cr: V3::zeros(),
            preload: V3::zeros(),
            tilt_only: false,
            guide: false,
        }
    }

    /// The chain (ground, heavy, light) at step `dt` with `substeps` for the light body
    /// (None: one step for both), run to `end` s from the heavy body's offset `x0` (the
    /// light one with it) and speeds `v0`; `grounded`: the heavy body on its spring.
    fn chain(
        dt: f64,
        substeps: Option<usize>,
        end: f64,
        x0: f64,
        v0: [f64; 2],
        grounded: bool,
    ) -> Model {
        let bodies = vec![
            body("ground", f64::INFINITY, f64::INFINITY, Motion::Fixed),
            body("heavy", M, 1.0, Motion::AxialOnly),
            body("light", LIGHT, 1.0, Motion::AxialOnly),
        ];
        let start = V3::new(x0, 0.0, 0.0);
        let mut springs = vec![spring("light-heavy", 1, 2, STIFF)];
        if grounded {
            springs.insert(0, spring("heavy-ground", 0, 1, K));
        }
        let mut m = model(bodies, vec![V3::zeros(), start, start], springs, vec![]);
        m.v0 = vec![
            V3::zeros(),
            V3::new(v0[0], 0.0, 0.0),
            V3::new(v0[1], 0.0, 0.0),
        ];
        m.clock.dt = dt;
        m.clock.n_steps = (end / dt).round() as u64;
        m.clock.end_time = m.clock.n_steps as f64 * dt;
        m.clock.sample_every = m.clock.n_steps;
        m.clock.output_interval = m.clock.end_time;
        m.clock.energy_limit = 1e9;
        let light = usize::from(grounded);
        m.subcycling = substeps.map(|n| Subcycled {
            substeps: n,
            dt: dt / n as f64,
            fast_dt: dt / n as f64,
            fast: vec![2],
            boundary: vec![1],
            is_fast: vec![false, false, true],
            fast_elements: ElementSet {
                bushings: vec![light],
                ..Default::default()
            },
            slow_elements: ElementSet {
                bushings: if grounded { vec![0] } else { vec![] },
                ..Default::default()
            },
        });
        m
    }

    /// Positions of the heavy and light bodies at the end.
    fn end_positions(m: &Model) -> ([f64; 2], [f64; 2]) {
        let out = railcrash_core::multibody::run(m, &AtomicBool::new(false)).unwrap();
        let s = &out.state;
        ([s.x[1].x, s.x[2].x], [s.v[1].x, s.v[2].x])
    }

    /// The chain's exact motion from rest at offset x0 (both bodies): its two modes.
    fn exact(x0: f64, t: f64) -> [f64; 2] {
        let mass = Matrix2::new(M, 0.0, 0.0, LIGHT);
        let stiff = Matrix2::new(K + STIFF, -STIFF, -STIFF, STIFF);
        // M^-1/2 K M^-1/2 is symmetric: its eigenvectors are the mass-normalised modes.
        let root = Matrix2::new(M.sqrt().recip(), 0.0, 0.0, LIGHT.sqrt().recip());
        let eig = (root * stiff * root).symmetric_eigen();
        let q0 = mass.map(f64::sqrt) * Vector2::new(x0, x0);
        let mut x = Vector2::zeros();
        for j in 0..2 {
            let (w, phi) = (eig.eigenvalues[j].sqrt(), eig.eigenvectors.column(j));
            x += root * phi * (phi.dot(&q0) * (w * t).cos());
        }
        [x[0], x[1]]
    }

    #[test]
    fn the_light_body_in_substeps_follows_the_exact_motion() {
        // The heavy body's step (2e-3 s) is beyond the light one's stable step (2e-3 s is
        // 2 / 1000 rad/s); ten substeps of 2e-4 s are within it.
        let (dt, end, x0) = (2e-3, 0.5, 0.01);
        let (x, _) = end_positions(&chain(dt, Some(10), end, x0, [0.0, 0.0], true));
        let want = exact(x0, end);
        for (got, want) in x.iter().zip(want) {
            assert!(
                (got - want).abs() < 2e-3 * x0,
                "{got} m against the exact {want} m"
            );
        }
        // Without substeps that step is unstable: the light body blows up (NaN or far off).
        let (x, _) = end_positions(&chain(dt, None, end, x0, [0.0, 0.0], true));
        let bounded = x[1].abs().partial_cmp(&1.0) == Some(std::cmp::Ordering::Less);
        assert!(!bounded, "one step for both stays bounded: {}", x[1]);
    }

    #[test]
    fn substeps_keep_momentum_exactly_and_energy_bounded_at_every_ratio() {
        let energy = |x: [f64; 2], v: [f64; 2]| {
            0.5 * M * v[0] * v[0] + 0.5 * LIGHT * v[1] * v[1] + 0.5 * STIFF * (x[1] - x[0]).powi(2)
        };
        // Free of the ground: the pair moves at 1 m/s with the light body rattling.
        let v0 = [1.0, 3.0];
        let p0 = M * v0[0] + LIGHT * v0[1];
        let e0 = energy([0.0, 0.0], v0);
        // The heavy body's step is 4e-3 s, twice the light body's stable step (2/ω with
        // ω = 1000 rad/s) and beyond half its period (3.1 ms), where multirate schemes can
        // resonate; the light one takes n substeps, each within its own stable step.
        for n in [3, 4, 5, 8, 16, 40] {
            let m = chain(4e-3, Some(n), 0.4, 0.0, v0, false);
            let (x, v) = end_positions(&m);
            let p = M * v[0] + LIGHT * v[1];
            assert!(
                (p - p0).abs() <= 1e-12 * p0,
                "{n} substeps: momentum {p} against {p0}"
            );
            let e = energy(x, v);
            assert!(
                (e - e0).abs() < 0.02 * e0,
                "{n} substeps: energy {e} against {e0}"
            );
        }
    }
}
