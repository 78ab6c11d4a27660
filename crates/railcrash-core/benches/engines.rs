//! Cost per body-step of each engine, so that a regression shows in numbers:
//! `cargo bench -p railcrash-core` (no assertions; the machine is shared, so compare runs
//! made in one sitting). The scenarios are the presets, written by
//! `python benches/make_rust_fixtures.py` into `benches/fixtures/`.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use railcrash_core::scenario::Scenario;
use railcrash_core::{longitudinal, multibody};

fn scenario(name: &str) -> Scenario {
    let path = format!(
        "{}/benches/fixtures/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text =
        std::fs::read_to_string(&path).expect("a fixture (python benches/make_rust_fixtures.py)");
    serde_json::from_str(&text).expect("a scenario")
}

/// Median seconds of `f` over `runs` calls after one untimed call.
fn median(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[runs / 2]
}

fn report(name: &str, bodies: usize, steps: u64, per_run: f64, build: f64) {
    println!(
        "{name:<14} {bodies:>4} bodies {steps:>6} steps  {:8.3} ms/run (build {:.3} ms)  {:8.0} runs/min/core  {:6.1} ns/body-step",
        per_run * 1e3,
        build * 1e3,
        60.0 / per_run,
        per_run / (bodies as f64 * steps as f64) * 1e9,
    );
}

fn main() {
    let cancel = AtomicBool::new(false);
    for (name, runs) in [("b1", 40), ("reference-1d", 200)] {
        let s = scenario(name);
        let build = median(runs, || {
            black_box(longitudinal::Model::build(&s).unwrap());
        });
        let mut m = longitudinal::Model::build(&s).unwrap();
        m.clock.stored_every_sample = false;
        let per_run = median(runs, || {
            black_box(longitudinal::run(&m, &cancel).unwrap());
        });
        let bodies = m.nodes.iter().filter(|n| n.inv_mass > 0.0).count();
        report(name, bodies, m.clock.n_steps, per_run, build);
    }
    let s = scenario("reference-3d");
    let build = median(10, || {
        black_box(multibody::Model::build(&s).unwrap());
    });
    let mut m = multibody::Model::build(&s).unwrap();
    m.clock.stored_every_sample = false;
    let per_run = median(10, || {
        black_box(multibody::run(&m, &cancel).unwrap());
    });
    report(
        "reference-3d",
        m.bodies.len(),
        m.clock.n_steps,
        per_run,
        build,
    );
}
