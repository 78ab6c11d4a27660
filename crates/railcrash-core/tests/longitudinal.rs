//! The longitudinal engine from Rust, against closed forms.

use std::sync::atomic::AtomicBool;

use railcrash_core::laws::{AxialLaw, Crush, CrushParams};
use railcrash_core::longitudinal::spec::{Car, Device, Obstacle, Scenario, Train};
use railcrash_core::longitudinal::{run, Model};

fn absorber(force: f64) -> AxialLaw {
    AxialLaw::Crush(
        Crush::new(CrushParams {
            peak_force: None,
            plateau_force: force,
            stroke: 50.0,
            initial_stiffness: 1e11,
            peak_width: 0.0,
            densification_stiffness: 1e11,
            unloading_stiffness: None,
            damping: 0.0,
        })
        .unwrap(),
    )
}

fn one_mass(mass: f64, speed: f64, force: f64) -> Scenario {
    Scenario {
        name: "one".into(),
        speed,
        train: Train {
            cars: vec![Car {
                name: "M1".into(),
                mass,
                front_structure: None,
                rear_structure: None,
                front_sides: Default::default(),
                rear_sides: Default::default(),
            }],
            interfaces: vec![],
            front: vec![Device {
                name: "absorber".into(),
                law: absorber(force),
                gap: 0.0,
                y: 0.0,
                z: None,
            }],
        },
        obstacle: Obstacle::RigidWall { devices: vec![] },
        end_time: 1.2 * mass * speed / force,
        output_interval: 1e-4,
        dt: None,
        dt_safety: 0.9,
        energy_limit: 0.05,
        record_stored_energy: true,
        max_recording_bytes: railcrash_core::scenario::default_max_recording_bytes(),
        crush_allowance: 1.0,
        max_element_steps: 1e12,
        interface_mass: 200.0,
        vehicle: None,
        imperfections: vec![],
        push: None,
        criteria: Default::default(),
    }
}

#[test]
fn mass_on_constant_force_absorber() {
    let (m, v, f) = (50e3, 25.0 / 3.6, 1.5e6);
    let model = Model::build(&one_mass(m, v, f)).unwrap();
    let out = run(&model, &AtomicBool::new(false)).unwrap();
    let crush = out
        .recording
        .channel("deflection:front.absorber")
        .unwrap()
        .iter()
        .fold(0.0f64, |a, b| a.max(*b));
    let want = m * v * v / (2.0 * f);
    assert!((crush / want - 1.0).abs() < 5e-3, "crush {crush} vs {want}");
    let err = *out
        .recording
        .channel("energy:balance_error")
        .unwrap()
        .last()
        .unwrap();
    assert!(err.abs() < 1e-6, "balance error {err}");
}

#[test]
fn runs_are_deterministic() {
    let model = Model::build(&one_mass(40e3, 5.0, 1e6)).unwrap();
    let a = run(&model, &AtomicBool::new(false)).unwrap();
    let b = run(&model, &AtomicBool::new(false)).unwrap();
    assert_eq!(a.recording, b.recording);
}

#[test]
fn cancel_stops_the_run() {
    let model = Model::build(&one_mass(40e3, 5.0, 1e6)).unwrap();
    let err = run(&model, &AtomicBool::new(true)).unwrap_err();
    assert_eq!(err, railcrash_core::Error::Cancelled);
}

#[test]
fn too_large_a_dt_names_the_element() {
    let mut s = one_mass(40e3, 5.0, 1e6);
    s.dt = Some(1.0);
    let err = Model::build(&s).unwrap_err().to_string();
    assert!(err.contains("front.absorber"), "{err}");
}

#[test]
fn empty_train_is_rejected_with_its_path() {
    let mut s = one_mass(40e3, 5.0, 1e6);
    s.train.cars.clear();
    let err = Model::build(&s).unwrap_err().to_string();
    assert!(err.starts_with("train.cars"), "{err}");
}
