//! The 3D coupler element against closed-form statics: a compressed bar at a known pitch
//! pushes each car end vertically by F·sin(pitch); past the hinge limit the stop adds a
//! moment k_stop·(angle − limit).

use nalgebra::Matrix3;
use railcrash_core::laws::{AxialLaw, Hinge, HingeParams, SpringDamper};
use railcrash_core::multibody::elements::{Coupler, CouplerState, Kinematics, Loads, V3};

fn hinge(limit: f64, stop: f64) -> Hinge {
    Hinge::try_from(HingeParams {
        centring_stiffness: 0.0,
        friction_arm: 0.0,
        friction_stiffness: 1.0,
        limit_angle: limit,
        stop_stiffness: stop,
    })
    .unwrap()
}

/// Forces and torques on base a (index 0) and base b (index 1) with b at `pitch` below a.
fn loads(pitch: f64, limit: f64, stop: f64) -> (f64, [V3; 2], [V3; 2]) {
    let (len, k, squeeze) = (2.0, 1e8, 0.01);
    let coupler = Coupler {
        name: "c".into(),
        a: 0,
        b: 1,
        law: AxialLaw::SpringDamper(SpringDamper {
            stiffness: k,
            damping: 0.0,
        }),
        length: len,
        pitch: hinge(limit, stop),
        yaw: hinge(limit, stop),
        buckling: None,
    };
    let l = len - squeeze;
    let x = [
        V3::zeros(),
        V3::new(-l * pitch.cos(), 0.0, -l * pitch.sin()),
    ];
    let r = [Matrix3::identity(); 2];
    let v = [V3::zeros(); 2];
    let kin = Kinematics {
        x: &x,
        r: &r,
        v: &v,
        w: &v,
    };
    let mut f = [V3::zeros(); 2];
    let mut t = [V3::zeros(); 2];
    let mut s = CouplerState::default();
    coupler.apply(
        &kin,
        &mut s,
        &mut Loads {
            f: &mut f,
            t: &mut t,
        },
    );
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

mod wheel_rail {
    use nalgebra::Matrix3;
    use railcrash_core::multibody::elements::{Kinematics, Loads, V3};
    use railcrash_core::multibody::wheel::{Wheel, WheelState};

    fn wheel(nadal_time: f64) -> Wheel {
        let delta = 70f64.to_radians();
        let mu = 0.3;
        Wheel {
            name: "w".into(),
            body: 0,
            side: 1.0,
            radius: 0.43,
            half_spacing: 0.75,
            flange_height: 0.028,
            sin_flange: delta.sin(),
            cos_flange: delta.cos(),
            clearance: 0.009,
            stiffness: 1e9,
            damping: 0.0,
            friction: mu,
            slip_velocity: 0.01,
            flange_slip_velocity: 0.05,
            mass: 1000.0,
            nadal_limit: (delta.tan() - mu) / (1.0 + mu * delta.tan()),
            nadal_time,
            rail_head_width: 0.07,
            rail_height: 0.172,
            sleeper_friction: 0.5,
        }
    }

    /// The rail's force on a wheelset whose left wheel is at lateral offset `y` (m) from
    /// centred and `lift` (m) above the rail top, at rest.
    fn contact(w: &Wheel, s: &mut WheelState, y: f64, lift: f64, time: f64) -> V3 {
        let x = [V3::new(0.0, y, 0.43 + lift)];
        let r = [Matrix3::identity()];
        let v = [V3::zeros()];
        let kin = Kinematics {
            x: &x,
            r: &r,
            v: &v,
            w: &v,
        };
        let mut f = [V3::zeros()];
        let mut t = [V3::zeros()];
        w.apply(
            &kin,
            1e-4,
            time,
            s,
            &mut Loads {
                f: &mut f,
                t: &mut t,
            },
        );
        f[0]
    }

    #[test]
    fn tread_carries_stiffness_times_penetration() {
        let w = wheel(0.05);
        let mut s = WheelState::default();
        let f = contact(&w, &mut s, 0.0, -1e-4, 0.0);
        assert!((f.z - 1e9 * 1e-4).abs() < 1e-6 && f.y.abs() < 1e-9);
    }

    #[test]
    fn flange_force_is_normal_to_a_face_at_the_flange_angle() {
        // Lifted off the tread and pressed past the clearance: only the flange touches,
        // and without sliding its force is normal to the face: Y/Q = tan δ.
        let w = wheel(0.05);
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
    fn y_over_q_above_nadal_derails_after_the_stated_time() {
        let w = wheel(0.05);
        assert!(70f64.to_radians().tan() > w.nadal_limit);
        let mut s = WheelState::default();
        let mut t = 0.0;
        while t < 0.0499 {
            contact(&w, &mut s, 0.013, 0.001, t);
            assert!(!s.derailed, "not before 0.05 s (t = {t})");
            t += 1e-4;
        }
        for _ in 0..5 {
            contact(&w, &mut s, 0.013, 0.001, t);
            t += 1e-4;
        }
        assert!(
            s.derailed && (s.derail_time - 0.05).abs() < 2e-4,
            "{}",
            s.derail_time
        );
        // Derailed: no flange restraint any more.
        let f = contact(&w, &mut s, 0.013, 0.001, t);
        assert!(f.norm() == 0.0);
    }

    #[test]
    fn lift_above_the_flange_height_derails_at_once() {
        let w = wheel(10.0);
        let mut s = WheelState::default();
        contact(&w, &mut s, 0.0, 0.029, 0.3);
        assert!(s.derailed && s.derail_time == 0.3);
        let mut s = WheelState::default();
        contact(&w, &mut s, 0.0, 0.027, 0.3);
        assert!(!s.derailed);
    }
}
