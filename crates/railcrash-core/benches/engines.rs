//! Cost per body-step of each engine, so that a regression shows in numbers:
//! `cargo bench -p railcrash-core` (no timed assertions; the machine is shared, so compare
//! runs made in one sitting). The scenarios are the presets, written by
//! `python benches/make_rust_fixtures.py` into `benches/fixtures/`. Last, the 1D engine on
//! B1 against the same arithmetic written as a plain loop: what being general costs.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use railcrash_core::longitudinal::state::ElementStats;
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
    b1_against_plain(&cancel);
}

/// B1's step written plainly (the way its numba oracle is) over the built model's data:
/// the same arithmetic in the same order as the engine, with the same obligations kept
/// per element (its work, its largest force and when, its smallest force and largest
/// deflection, its contact changes counted), but no law dispatch, no stages or event
/// list, no checks and no recording. What the engine costs beyond it is the price of
/// being general. Every law must be a piecewise-linear curve unloading on a line softer
/// than the curve (B1's); the run must end on the engine's numbers to the bit.
struct PlainElement {
    nodes: (usize, usize),
    gap: f64,
    scale: f64,
    unloading: f64,
    damping: f64,
    curve: railcrash_core::laws::Curve,
}

#[derive(Clone, Default)]
struct PlainState {
    max_deflection: f64,
    peak: f64,
    segment: u32,
    force: f64,
    deflection: f64,
    work: f64,
    stats: ElementStats,
}

fn plain_elements(m: &longitudinal::Model) -> Vec<PlainElement> {
    use railcrash_core::laws::{AxialLaw, Unloading};
    m.elements
        .iter()
        .map(|e| {
            let AxialLaw::PiecewiseLinear(law) = &e.law else {
                panic!("B1's laws are piecewise linear, not {:?}", e.law)
            };
            let Unloading::Stiffness { stiffness } = law.params().unloading else {
                panic!("B1 unloads on a line, not {:?}", law.params().unloading)
            };
            PlainElement {
                nodes: (e.front, e.rear),
                gap: e.gap,
                scale: e.scale,
                unloading: stiffness,
                damping: law.params().damping,
                curve: law.compression().clone(),
            }
        })
        .collect()
}

/// The forces at `x`, `v` into `node_force`; the number of contact changes.
fn plain_forces(
    elements: &[PlainElement],
    states: &mut [PlainState],
    (x, v, node_force): (&[f64], &[f64], &mut [f64]),
    time: f64,
) -> u64 {
    let n = x.len();
    let (v, node_force) = (&v[..n], &mut node_force[..n]);
    node_force.fill(0.0);
    let mut contacts = 0;
    for (e, st) in elements.iter().zip(states.iter_mut()) {
        let (a, b) = e.nodes;
        assert!(a < n && b < n);
        let d = x[b] - x[a] - e.gap;
        if d >= st.max_deflection {
            st.max_deflection = d;
            st.peak = e.curve.eval_near(d, &mut st.segment);
        }
        let spring = (st.peak - e.unloading * (st.max_deflection - d)).max(0.0);
        let damped = if e.damping == 0.0 || spring == 0.0 {
            spring
        } else {
            (spring + e.damping * (v[b] - v[a])).max(0.0)
        };
        let f = e.scale * damped;
        contacts += u64::from((st.force > 0.0) != (f > 0.0));
        st.work += 0.5 * (st.force + f) * (d - st.deflection);
        st.force = f;
        st.deflection = d;
        st.stats.observe(f, d, time);
        node_force[a] += f;
        node_force[b] -= f;
    }
    contacts
}

/// A whole run: the final positions, velocities and element states.
fn plain_run(
    m: &longitudinal::Model,
    elements: &[PlainElement],
) -> (Vec<f64>, Vec<f64>, Vec<PlainState>) {
    let n = m.nodes.len();
    let (dt, im) = (m.clock.dt, &m.inv_mass[..n]);
    let half = 0.5 * dt;
    let mut x = vec![0.0; n];
    let mut v: Vec<f64> = m.nodes.iter().map(|node| node.v0).collect();
    let mut f = vec![0.0; n];
    let mut states = vec![PlainState::default(); elements.len()];
    let mut time = 0.0;
    let mut contacts = plain_forces(elements, &mut states, (&x, &v, &mut f), time);
    for _ in 0..m.clock.n_steps {
        for ((x, v), (f, im)) in x.iter_mut().zip(v.iter_mut()).zip(f.iter().zip(im)) {
            *v += half * (f * im);
            *x += dt * *v;
        }
        time += dt;
        contacts += plain_forces(elements, &mut states, (&x, &v, &mut f), time);
        for (v, (f, im)) in v.iter_mut().zip(f.iter().zip(im)) {
            *v += half * f * im;
        }
    }
    black_box(contacts);
    (x, v, states)
}

/// The engine's B1 run beside `plain_run`, interleaved: their ratio is what being general
/// costs.
fn b1_against_plain(cancel: &AtomicBool) {
    let mut m = longitudinal::Model::build(&scenario("b1")).unwrap();
    m.clock.stored_every_sample = false;
    let elements = plain_elements(&m);
    let (x, v, states) = plain_run(&m, &elements);
    let out = longitudinal::run(&m, cancel).unwrap();
    let flat = |w: f64, s: &ElementStats| {
        [
            w,
            s.max_force,
            s.time_of_max_force,
            s.min_force,
            s.max_deflection,
        ]
    };
    let plain_stats: Vec<[f64; 5]> = states.iter().map(|s| flat(s.work, &s.stats)).collect();
    let engine_stats: Vec<[f64; 5]> = (out.state.element_work.iter().zip(&out.state.stats))
        .map(|(w, s)| flat(*w, s))
        .collect();
    let bits = |a: &[f64]| a.iter().map(|p| p.to_bits()).collect::<Vec<_>>();
    assert!(
        bits(&x) == bits(&out.state.x)
            && bits(&v) == bits(&out.state.v)
            && bits(plain_stats.as_flattened()) == bits(engine_stats.as_flattened()),
        "the plain loop must end on the engine's numbers to the bit"
    );
    let mut ratios = vec![];
    for _ in 0..7 {
        let engine = median(5, || {
            black_box(longitudinal::run(&m, cancel).unwrap());
        });
        let bare = median(5, || {
            black_box(plain_run(&m, &elements));
        });
        ratios.push(engine / bare);
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "b1 engine / the same arithmetic written plainly: {:.2} (median of 7 interleaved rounds)",
        ratios[3]
    );
}
