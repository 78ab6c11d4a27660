//! The longitudinal engine from Rust, against closed forms.

use std::sync::atomic::AtomicBool;

use railcrash_core::laws::{AxialLaw, Crush, CrushParams};
use railcrash_core::longitudinal::spec::Scenario;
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

/// The preset `single-absorber` (written by `benches/make_rust_fixtures.py`: the schema's
/// defaults come from Python, never repeated here) with this mass, speed and absorber.
fn one_mass(mass: f64, speed: f64, force: f64) -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/fixtures/single-absorber.json"
    );
    let mut s: Scenario = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    s.speed = speed;
    s.train.cars[0].mass = mass;
    s.train.front[0].law = absorber(force);
    s.end_time = 1.2 * mass * speed / force;
    s.record_stored_energy = true;
    s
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
