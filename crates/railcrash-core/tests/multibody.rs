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
