//! Many variants of one scenario, in parallel.
//!
//! A batch is a base scenario (as a JSON tree) and a table of overrides: one row per run,
//! one column per field path (`train.interfaces[0].coupler.law.buckling_force`). Each run
//! copies the base, sets its row, builds its model and runs it on a rayon worker; its
//! summary metrics land in its own row, so the table is bit-identical for any thread
//! count or chunking. A run that is invalid or diverges records its status and message;
//! the others complete.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::longitudinal::{self, ElementKind};
use crate::multibody::{self, elements::AxialKind};
use crate::scenario::Scenario;
use crate::timestep::Recording;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// The variant's inputs were rejected (including an unstable time step).
    Invalid,
    Diverged,
    /// Ctrl-C arrived before this run started (or while it ran).
    Cancelled,
    /// A bug: the run panicked (the others are unaffected).
    Failed,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Invalid => "invalid",
            Status::Diverged => "diverged",
            Status::Cancelled => "cancelled",
            Status::Failed => "failed",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub status: Status,
    pub message: String,
    /// One value per metric name (NaN when the run did not complete).
    pub metrics: Vec<f64>,
    /// The kept channels, each downsampled (empty when the run did not complete).
    pub channels: Vec<Vec<f64>>,
}

/// What a batch keeps of each run beyond its metrics: channels by name, every `every`-th
/// sample (the first and the last always).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Keep {
    pub channels: Vec<String>,
    pub every: usize,
}

/// Both engines' outputs carry their channels as a `Recording`.
pub trait Recorded {
    fn recording(&self) -> &Recording;
}

impl Recorded for longitudinal::Output {
    fn recording(&self) -> &Recording {
        &self.recording
    }
}

impl Recorded for multibody::Output {
    fn recording(&self) -> &Recording {
        &self.recording
    }
}

fn downsample(x: &[f64], every: usize) -> Vec<f64> {
    let every = every.max(1);
    let mut out: Vec<f64> = x.iter().step_by(every).copied().collect();
    if (x.len() - 1) % every != 0 {
        out.push(x[x.len() - 1]);
    }
    out
}

/// Set `path` (dots and `[i]` indices) in `tree` to `value`.
pub fn set_path(tree: &mut Value, path: &str, value: f64) -> Result<()> {
    let bad = |why: &str| Error::invalid(path, value, why.to_string());
    let mut node = tree;
    for part in path.split('.') {
        let (key, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            node = node
                .get_mut(key)
                .ok_or_else(|| bad(&format!("a field path of the scenario (no field {key:?})")))?;
        }
        for idx in indices.split('[').filter(|s| !s.is_empty()) {
            let i: usize = idx
                .trim_end_matches(']')
                .parse()
                .map_err(|_| bad("an index in [brackets]"))?;
            node = node
                .get_mut(i)
                .ok_or_else(|| bad(&format!("a field path of the scenario (no item [{i}])")))?;
        }
    }
    if node.is_object() || node.is_array() {
        return Err(bad("a path to a number, not to a table"));
    }
    *node = Value::from(value);
    Ok(())
}

fn max_of(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Largest deceleration over each output interval, m/s²: negative for a car that only
/// gains speed (a struck car), as the single-run summary gives it; 0 without an interval.
fn max_deceleration(time: &[f64], v: &[f64]) -> f64 {
    if time.len() < 2 {
        return 0.0;
    }
    time.windows(2)
        .zip(v.windows(2))
        .map(|(t, v)| -(v[1] - v[0]) / (t[1] - t[0]))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The stage a coupler reached, as the summary numbers it: only a staged coupler has
/// stages (NaN for any other law, whose summary stage is None).
fn stage_reached(law: &crate::laws::AxialLaw, max_stage: u8) -> f64 {
    match law {
        crate::laws::AxialLaw::StagedCoupler(_) => f64::from(max_stage),
        _ => f64::NAN,
    }
}

/// The summary metrics a batch keeps, by engine.
trait Metrics {
    fn names(&self) -> Vec<String>;
    fn values(&self, out: &Self::Output) -> Vec<f64>;
    type Output: Recorded;
}

impl Metrics for longitudinal::Model {
    type Output = longitudinal::Output;
    fn names(&self) -> Vec<String> {
        let mut n = vec![];
        for e in self
            .elements
            .iter()
            .filter(|e| e.kind == ElementKind::Coupler)
        {
            n.push(format!("couplers.{}.max_force", e.name));
            n.push(format!("couplers.{}.max_stroke", e.name));
            n.push(format!("couplers.{}.stage_reached", e.name));
        }
        n.push("front.max_force".into());
        n.push("front.crush".into());
        for c in &self.cars {
            n.push(format!("cars.{}.max_deceleration", c.name));
        }
        n.extend(energy_names());
        n
    }
    fn values(&self, out: &longitudinal::Output) -> Vec<f64> {
        let s = &out.state;
        let mut m = vec![];
        for (i, e) in self.elements.iter().enumerate() {
            if e.kind == ElementKind::Coupler {
                m.push(s.stats[i].max_force);
                m.push(s.stats[i].max_deflection);
                m.push(stage_reached(&e.law, s.history[i].max_stage));
            }
        }
        let front: Vec<usize> = (0..self.elements.len())
            .filter(|&i| self.elements[i].kind == ElementKind::FrontDevice)
            .collect();
        let (rec, ch) = (&out.recording, self.channels());
        m.push(front_force(
            rec.n_samples,
            front.iter().map(|&i| rec.row(ch.force.at(i, 0))),
        ));
        m.push(
            front
                .iter()
                .map(|&i| s.stats[i].max_deflection)
                .fold(0.0, f64::max),
        );
        let time = rec.row(ch.time);
        for c in &self.cars {
            let j = ch.moving[c.node].expect("a car is a moving node");
            m.push(max_deceleration(time, rec.row(ch.velocity.at(j, 0))));
        }
        let last = |term: &str| *rec.row(ch.energy(term)).last().expect("a sample");
        m.extend([last("kinetic"), last("dissipated"), last("balance_error")]);
        m
    }
}

fn energy_names() -> [String; 3] {
    [
        "energy.final_kinetic".into(),
        "energy.dissipated".into(),
        "energy.balance_error".into(),
    ]
}

/// Largest sum over samples of the front devices' forces, N (0 without devices).
fn front_force<'a>(n: usize, channels: impl Iterator<Item = &'a [f64]>) -> f64 {
    let mut sum = vec![0.0; n];
    let mut any = false;
    for c in channels {
        any = true;
        sum.iter_mut().zip(c).for_each(|(s, f)| *s += f);
    }
    if any {
        max_of(&sum)
    } else {
        0.0
    }
}

impl Metrics for multibody::Model {
    type Output = multibody::Output;
    fn names(&self) -> Vec<String> {
        let mut n = vec![];
        for c in &self.couplers {
            for q in [
                "max_force",
                "max_stroke",
                "stage_reached",
                "pitch_max",
                "yaw_max",
                "onset_force",
                "onset_time",
            ] {
                n.push(format!("couplers.{}.{q}", c.name));
            }
        }
        n.push("front.max_force".into());
        n.push("front.crush".into());
        for c in &self.cars {
            for q in ["max_deceleration", "lateral_buckling", "yaw_max"] {
                n.push(format!("cars.{}.{q}", c.name));
            }
        }
        for w in &self.wheelsets {
            for q in ["max_lift", "max_lateral", "derailed"] {
                n.push(format!("wheelsets.{}.{q}", w.name));
            }
        }
        n.extend([
            "derailed_wheelsets".to_string(),
            "max_wheel_lift".into(),
            "max_lateral_buckling".into(),
        ]);
        n.extend(energy_names());
        n
    }
    fn values(&self, out: &multibody::Output) -> Vec<f64> {
        let s = &out.state;
        let (rec, ch) = (&out.recording, self.channels());
        let mut m = vec![];
        for (i, cs) in s.coupler_stats.iter().enumerate() {
            m.push(cs.max_force);
            m.push(cs.max_deflection);
            m.push(stage_reached(
                &self.couplers[i].law,
                s.couplers[i].h.max_stage,
            ));
            m.push(cs.max_pitch);
            m.push(cs.max_yaw);
            m.push(cs.onset.map_or(f64::NAN, |o| o[1]));
            m.push(cs.onset.map_or(f64::NAN, |o| o[0]));
        }
        // A front device is a face: its channels are the face block's.
        let front: Vec<usize> = self
            .axials
            .iter()
            .zip(&ch.faces)
            .filter(|(a, _)| a.kind == AxialKind::FrontDevice)
            .map(|(_, f)| f.expect("a front device is a face"))
            .collect();
        m.push(front_force(
            rec.n_samples,
            front.iter().map(|&j| rec.row(ch.face.at(j, 0))),
        ));
        m.push(
            front
                .iter()
                .map(|&j| max_of(rec.row(ch.face.at(j, 1))))
                .fold(0.0, f64::max),
        );
        let time = rec.row(ch.time);
        let mut worst_buckling = 0.0f64;
        for i in 0..self.cars.len() {
            m.push(max_deceleration(time, rec.row(ch.car(i, "velocity"))));
            let (f, r) = (
                rec.row(ch.car_end.at(2 * i, 0)),
                rec.row(ch.car_end.at(2 * i + 1, 0)),
            );
            let b = f
                .iter()
                .zip(r)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            worst_buckling = worst_buckling.max(b);
            m.push(b);
            m.push(
                rec.row(ch.car(i, "yaw"))
                    .iter()
                    .fold(0.0f64, |a, y| a.max(y.abs())),
            );
        }
        let (mut derailed, mut lift) = (0.0, f64::NEG_INFINITY);
        for (j, w) in self.wheelsets.iter().enumerate() {
            let wl = w.wheels.map(|i| s.wheels[i].max_lift);
            let off = w.wheels.iter().any(|&i| s.wheels[i].derailed);
            lift = lift.max(wl[0].max(wl[1]));
            derailed += f64::from(u8::from(off));
            m.push(wl[0].max(wl[1]));
            m.push(s.max_lateral[j]);
            m.push(f64::from(u8::from(off)));
        }
        m.extend([derailed, lift, worst_buckling]);
        let last = |term: &str| *rec.row(ch.energy(term)).last().expect("a sample");
        m.extend([last("kinetic"), last("dissipated"), last("balance_error")]);
        m
    }
}

fn outcome<M: Metrics>(model: &M, out: Result<M::Output>, width: usize, keep: &Keep) -> Outcome {
    match out {
        Ok(o) => {
            let mut channels = Vec::with_capacity(keep.channels.len());
            for name in &keep.channels {
                match o.recording().channel(name) {
                    Some(c) => channels.push(downsample(c, keep.every)),
                    None => {
                        return failed(
                            Error::invalid("channels", name, "a channel name of this model's runs"),
                            width,
                        )
                    }
                }
            }
            Outcome {
                status: Status::Ok,
                message: String::new(),
                metrics: model.values(&o),
                channels,
            }
        }
        Err(e) => failed(e, width),
    }
}

fn failed(e: Error, width: usize) -> Outcome {
    let status = match e {
        Error::Diverged { .. } => Status::Diverged,
        Error::Cancelled => Status::Cancelled,
        _ => Status::Invalid,
    };
    Outcome {
        status,
        message: e.to_string(),
        metrics: vec![f64::NAN; width],
        channels: vec![],
    }
}

/// Whether a scenario tree is for the multibody engine.
pub fn is_multibody(tree: &Value) -> bool {
    tree.get("model").and_then(Value::as_str) == Some("multibody")
}

/// A scenario tree (a variant) read into the core's types.
pub fn parse(tree: Value) -> Result<Scenario> {
    serde_json::from_value(tree)
        .map_err(|e| Error::invalid("scenario", "the variant", e.to_string()))
}

/// The metric names of the base scenario (every variant has the same).
pub fn metric_names(base: &Value) -> Result<Vec<String>> {
    let s = parse(base.clone())?;
    Ok(if is_multibody(base) {
        multibody::Model::build(&s)?.names()
    } else {
        longitudinal::Model::build(&s)?.names()
    })
}

/// One run of the batch: the base with `row` set at `paths`.
pub fn run_one(
    base: &Value,
    paths: &[String],
    row: &[f64],
    width: usize,
    keep: &Keep,
    cancel: &AtomicBool,
) -> Outcome {
    if cancel.load(Ordering::Relaxed) {
        return failed(Error::Cancelled, width);
    }
    let mut tree = base.clone();
    for (p, v) in paths.iter().zip(row) {
        if let Err(e) = set_path(&mut tree, p, *v) {
            return failed(e, width);
        }
    }
    let s = match parse(tree) {
        Ok(s) => s,
        Err(e) => return failed(e, width),
    };
    if is_multibody(base) {
        match multibody::Model::build(&s) {
            Ok(mut m) => {
                m.clock.stored_every_sample = false;
                let out = multibody::run(&m, cancel);
                outcome(&m, out, width, keep)
            }
            Err(e) => failed(e, width),
        }
    } else {
        match longitudinal::Model::build(&s) {
            Ok(mut m) => {
                m.clock.stored_every_sample = false;
                let out = longitudinal::run(&m, cancel);
                outcome(&m, out, width, keep)
            }
            Err(e) => failed(e, width),
        }
    }
}

/// Run `n_runs` rows of `values` (row-major, `paths.len()` columns) on `threads`
/// workers (0: rayon's default). Rows come back in order.
pub fn run_batch(
    base: &Value,
    paths: &[String],
    values: &[f64],
    n_runs: usize,
    keep: &Keep,
    threads: usize,
    cancel: &AtomicBool,
) -> Result<(Vec<String>, Vec<Outcome>)> {
    let names = metric_names(base)?;
    let width = names.len();
    let cols = paths.len();
    if values.len() != n_runs * cols {
        return Err(Error::invalid(
            "values",
            format!("{} numbers", values.len()),
            format!("{n_runs} runs × {cols} paths = {}", n_runs * cols),
        ));
    }
    let rows: Vec<&[f64]> = (0..n_runs)
        .map(|i| &values[i * cols..(i + 1) * cols])
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::invalid("threads", threads, e.to_string()))?;
    let outcomes = pool.install(|| {
        rows.par_iter()
            .map(|row| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_one(base, paths, row, width, keep, cancel)
                }))
                .unwrap_or_else(|payload| Outcome {
                    status: Status::Failed,
                    message: panic_message(payload.as_ref()),
                    metrics: vec![f64::NAN; width],
                    channels: vec![],
                })
            })
            .collect()
    });
    Ok((names, outcomes))
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (a bug; please report it): {what}")
}
