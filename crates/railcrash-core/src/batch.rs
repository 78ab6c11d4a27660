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
use serde::Deserialize;
use serde_json::Value;

use crate::engine::{Built, Ran, Summary};
use crate::error::{Error, Result};
use crate::longitudinal;
use crate::multibody;
use crate::recording::Recording;
use crate::scenario::Scenario;
use crate::summary::Metric;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// An outcome that ended the run with its result (its metrics are up to then): an
    /// element or a car crushed through, car bodies overlapping.
    Stopped(crate::StopKind),
    /// The variant's inputs were rejected (including an unstable time step).
    Invalid,
    Diverged,
    /// Ctrl-C arrived before this run started (or while it ran).
    Cancelled,
    /// A bug: the run panicked (the others are unaffected).
    Failed,
}

impl Status {
    /// How a run that failed with `e` ended.
    fn of(e: &Error) -> Self {
        match e {
            Error::Diverged { .. } => Status::Diverged,
            Error::Cancelled => Status::Cancelled,
            _ => Status::Invalid,
        }
    }

    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Stopped(kind) => kind.as_str(),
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

/// What a batch keeps of each run beyond its engine's columns: summary fields by their
/// paths (`columns`, `summary::read_path`) and channels by name, every `every`-th sample
/// (the first and the last always).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Keep {
    pub columns: Vec<String>,
    pub channels: Vec<String>,
    pub every: usize,
}

fn downsample(x: &[f64], every: usize) -> Vec<f64> {
    let every = every.max(1);
    let mut out: Vec<f64> = x.iter().step_by(every).copied().collect();
    if (x.len() - 1) % every != 0 {
        out.push(x[x.len() - 1]);
    }
    out
}

/// Set `path` (dots and `[i]` indices) in `tree` to the number `value`.
pub fn set_path(tree: &mut Value, path: &str, value: f64) -> Result<()> {
    if !value.is_finite() {
        // JSON has no NaN: it would arrive as null, "invalid type: null".
        return Err(Error::invalid(path, value, "a finite number (SI)"));
    }
    let node = node_at(tree, path, value)?;
    if node.is_object() || node.is_array() {
        return Err(Error::invalid(
            path,
            value,
            "a path to a number, not to a table",
        ));
    }
    *node = Value::from(value);
    Ok(())
}

/// Set `path` in `tree` to `value`, whatever it is: a number, a table, a list or null (a
/// structured variant's field; the variant is read and validated as a whole afterwards).
pub fn set_value(tree: &mut Value, path: &str, value: Value) -> Result<()> {
    let node = node_at(tree, path, &value)?;
    *node = value;
    Ok(())
}

/// The node at `path` (dots and `[i]` indices), which must exist; `value` is what the
/// caller sets there, for the error.
fn node_at<'t>(
    tree: &'t mut Value,
    path: &str,
    value: impl std::fmt::Display,
) -> Result<&'t mut Value> {
    let bad = |why: &str| Error::invalid(path, &value, why.to_string());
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
    Ok(node)
}

/// The columns of a batch's table, each read from a run's summary (`summary::Metric`).
#[derive(Debug)]
pub enum Table {
    Longitudinal(Vec<Metric<longitudinal::Summary>>),
    Multibody(Vec<Metric<multibody::Summary>>),
}

impl Table {
    /// The table of the base scenario (every variant has the same columns): the engine's
    /// own columns, then `columns`, any summary field by its path (`summary::read_path`).
    /// A short run of the base (`probe`) lists its ends and units and checks each path.
    pub fn of(base: &Value, columns: &[String]) -> Result<Self> {
        let s = parse(base)?;
        let mut short = s.clone();
        short.end_time = s.end_time.min(PROBE_SAMPLES * s.output_interval);
        let never = AtomicBool::new(false);
        let m = Built::build(&short)?;
        let probe = m.summary(&m.run(&never)?);
        Ok(match (Built::build(&s)?, probe) {
            (Built::Multibody(m), Summary::Multibody(probe)) => {
                let mut t = multibody::summary::metrics(&m, &probe);
                t.extend(paths(&*probe, columns)?);
                Table::Multibody(t)
            }
            (Built::Longitudinal(m), Summary::Longitudinal(probe)) => {
                let mut t = longitudinal::summary::metrics(&m, &probe);
                t.extend(paths(&*probe, columns)?);
                Table::Longitudinal(t)
            }
            _ => unreachable!("the base and its short probe run on one engine"),
        })
    }

    /// A run's row: its summary's columns and the channels `keep` asks for.
    fn outcome(&self, summary: Summary, ran: &Ran, keep: &Keep) -> Outcome {
        let (rec, stop) = (ran.recording(), ran.stop());
        match (self, summary) {
            (Table::Multibody(t), Summary::Multibody(s)) => outcome(t, *s, rec, keep, stop),
            (Table::Longitudinal(t), Summary::Longitudinal(s)) => outcome(t, *s, rec, keep, stop),
            _ => unreachable!("every variant of a batch runs on its base's engine"),
        }
    }

    pub fn names(&self) -> Vec<String> {
        match self {
            Table::Longitudinal(t) => t.iter().map(|m| m.name.clone()).collect(),
            Table::Multibody(t) => t.iter().map(|m| m.name.clone()).collect(),
        }
    }

    /// Each column's unit (SI), in the order of `names`.
    pub fn units(&self) -> Vec<&'static str> {
        match self {
            Table::Longitudinal(t) => t.iter().map(|m| m.unit).collect(),
            Table::Multibody(t) => t.iter().map(|m| m.unit).collect(),
        }
    }

    pub fn width(&self) -> usize {
        match self {
            Table::Longitudinal(t) => t.len(),
            Table::Multibody(t) => t.len(),
        }
    }
}

/// Samples of the base's short run that lists a table's columns (`Table::of`).
const PROBE_SAMPLES: f64 = 4.0;

/// The columns named by their summary paths, each checked on the probe's summary.
fn paths<S: serde::Serialize>(probe: &S, columns: &[String]) -> Result<Vec<Metric<S>>> {
    let tree = serde_json::to_value(probe)
        .map_err(|e| Error::invalid("columns", "the summary", e.to_string()))?;
    columns
        .iter()
        .map(|c| match crate::summary::read_path(&tree, c) {
            Ok(_) => Ok(Metric::path(c)),
            Err(why) => Err(Error::invalid(
                "columns",
                c,
                format!("a path to a number, a verdict or a stage in the run's summary: {why}"),
            )),
        })
        .collect()
}

/// A finished run's row: its metrics and the kept channels; its status says whether an
/// outcome ended it early (`stop`).
fn outcome<S: serde::Serialize>(
    table: &[Metric<S>],
    summary: S,
    rec: &Recording,
    keep: &Keep,
    stop: Option<&crate::Stop>,
) -> Outcome {
    let mut channels = Vec::with_capacity(keep.channels.len());
    for name in &keep.channels {
        match rec.channel(name) {
            Some(c) => channels.push(downsample(c, keep.every)),
            None => {
                return failed(
                    Error::invalid("channels", name, "a channel name of this model's runs"),
                    table.len(),
                )
            }
        }
    }
    // The summary's JSON, made only for the columns read by their paths.
    let tree = table
        .iter()
        .any(Metric::is_path)
        .then(|| serde_json::to_value(&summary).ok())
        .flatten();
    let (status, message) = ended(stop);
    Outcome {
        status,
        message,
        metrics: table
            .iter()
            .map(|m| m.of(&summary, tree.as_ref()))
            .collect(),
        channels,
    }
}

fn failed(e: Error, width: usize) -> Outcome {
    Outcome {
        status: Status::of(&e),
        message: e.to_string(),
        metrics: vec![f64::NAN; width],
        channels: vec![],
    }
}

/// A scenario tree (a variant) read into the core's types. Valid input is read without
/// tracking its path; input that fails is read again with it, for an error that names the
/// field ("train.interfaces[0].coupler.law.tube_force = 800000: expected at least ...").
pub fn parse(tree: &Value) -> Result<Scenario> {
    crate::error::take_deserialization_error();
    if let Ok(s) = Scenario::deserialize(tree) {
        return Ok(s);
    }
    crate::error::take_deserialization_error();
    serde_path_to_error::deserialize(tree).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        crate::error::located(&path, &inner)
            .unwrap_or_else(|| Error::invalid(path, "the variant's value", inner))
    })
}

/// One run of the batch: `tree` (a worker's copy of the base, its `paths` holding the
/// last row it ran) with `row` set at `paths`. Every row sets every path, so a run's
/// scenario is the base and its row whichever rows the worker ran before.
pub fn run_one(
    tree: &mut Value,
    paths: &[String],
    row: &[f64],
    table: &Table,
    keep: &Keep,
    cancel: &AtomicBool,
) -> Outcome {
    let done = (paths.iter().zip(row))
        .try_for_each(|(p, v)| set_path(tree, p, *v))
        .and_then(|()| run_tree(tree, cancel))
        .map(|(m, ran)| table.outcome(m.summary(&ran), &ran, keep));
    done.unwrap_or_else(|e| failed(e, table.width()))
}

/// Read, build and run a variant's tree: one run of a batch, which keeps no channels of
/// energy (the stored energy only at the last sample). Ctrl-C before it starts cancels it.
fn run_tree(tree: &Value, cancel: &AtomicBool) -> Result<(Built, Ran)> {
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    let mut m = Built::build(&parse(tree)?)?;
    m.clock_mut().stored_every_sample = false;
    let ran = m.run(cancel)?;
    Ok((m, ran))
}

/// How a run that completed ended: ok, or the outcome that stopped it with its message.
fn ended(stop: Option<&crate::Stop>) -> (Status, String) {
    stop.map_or((Status::Ok, String::new()), |s| {
        (Status::Stopped(s.kind), s.message.clone())
    })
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
) -> Result<(Table, Vec<Outcome>)> {
    let table = Table::of(base, &keep.columns)?;
    let width = table.width();
    let rows = rows(values, n_runs, paths.len())?;
    let pool = pool(threads)?;
    let outcomes = pool.install(|| {
        // One copy of the base per worker, not one per run (a deep copy of the tree).
        rows.par_iter()
            .map_init(
                || base.clone(),
                |tree, row| {
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        run_one(tree, paths, row, &table, keep, cancel)
                    }))
                    .unwrap_or_else(|payload| Outcome {
                        status: Status::Failed,
                        message: panic_message(payload.as_ref()),
                        metrics: vec![f64::NAN; width],
                        channels: vec![],
                    })
                },
            )
            .collect()
    });
    Ok((table, outcomes))
}

/// A structured variant: one of a batch's bases (`base`, its index) with field paths set
/// to any values (`set_value`: numbers, tables, lists, null), such as an imperfect train's
/// imperfections and weakened car ends, or interfaces whose car bodies never meet.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Variant {
    pub base: usize,
    pub set: Vec<(String, Value)>,
}

/// How a structured variant ran: its status and message (as a table row's) and, when it
/// completed (or an outcome stopped it with its result), its whole summary.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    pub status: Status,
    pub message: String,
    pub summary: Option<Summary>,
}

/// Run every variant on `threads` workers (0: one per core); each comes back in its place,
/// bit-identical for any thread count. A variant that is invalid, diverges or panics
/// records why; the others complete. Only a base index out of range refuses the batch.
pub fn run_variants(
    bases: &[Value],
    variants: &[Variant],
    threads: usize,
    cancel: &AtomicBool,
) -> Result<Vec<Finished>> {
    if let Some((i, v)) = variants
        .iter()
        .enumerate()
        .find(|(_, v)| v.base >= bases.len())
    {
        return Err(Error::invalid(
            format!("variants[{i}].base"),
            v.base,
            format!("the index of one of the {} bases", bases.len()),
        ));
    }
    Ok(pool(threads)?.install(|| {
        variants
            .par_iter()
            .map(|v| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_variant(&bases[v.base], v, cancel)
                }))
                .unwrap_or_else(|payload| Finished {
                    status: Status::Failed,
                    message: panic_message(payload.as_ref()),
                    summary: None,
                })
            })
            .collect()
    }))
}

fn run_variant(base: &Value, v: &Variant, cancel: &AtomicBool) -> Finished {
    // A deep copy of the base per variant: its paths differ from the last one's.
    let mut tree = base.clone();
    let done = (v.set.iter())
        .try_for_each(|(path, value)| set_value(&mut tree, path, value.clone()))
        .and_then(|()| run_tree(&tree, cancel));
    match done {
        Ok((m, ran)) => {
            let (status, message) = ended(ran.stop());
            Finished {
                status,
                message,
                summary: Some(m.summary(&ran)),
            }
        }
        Err(e) => Finished {
            status: Status::of(&e),
            message: e.to_string(),
            summary: None,
        },
    }
}

/// Read and build every row of `values` (as `run_batch` would, without running it) on
/// `threads` workers: each row's error message, or None for a valid one. A sweep checks its
/// whole grid with it before its first run.
pub fn check_batch(
    base: &Value,
    paths: &[String],
    values: &[f64],
    n_runs: usize,
    threads: usize,
) -> Result<Vec<Option<String>>> {
    let rows = rows(values, n_runs, paths.len())?;
    Ok(pool(threads)?.install(|| {
        rows.par_iter()
            .map_init(
                || base.clone(),
                |tree, row| {
                    let built = (paths.iter().zip(*row))
                        .try_for_each(|(p, v)| set_path(tree, p, *v))
                        .and_then(|()| parse(tree))
                        .and_then(|s| Built::build(&s).map(|_| ()));
                    built.err().map(|e| e.to_string())
                },
            )
            .collect()
    }))
}

/// The `n_runs` rows of `values` (row-major, `cols` columns).
fn rows(values: &[f64], n_runs: usize, cols: usize) -> Result<Vec<&[f64]>> {
    if values.len() != n_runs * cols {
        return Err(Error::invalid(
            "values",
            format!("{} numbers", values.len()),
            format!("{n_runs} runs × {cols} paths = {}", n_runs * cols),
        ));
    }
    Ok((0..n_runs)
        .map(|i| &values[i * cols..(i + 1) * cols])
        .collect())
}

/// A pool of `threads` rayon workers (0: one per core).
fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::invalid("threads", threads, e.to_string()))
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    format!("internal error (a bug; please report it): {what}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base(fixture: &str) -> Value {
        let path = format!(
            "{}/benches/fixtures/{fixture}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    /// Every engine column named like a summary path reads, by that path, the value its
    /// typed getter reads: the names are the summary's own, one mechanism for both.
    #[test]
    fn engine_columns_named_as_paths_read_their_own_values() {
        let base = base("reference-1d");
        let cancel = AtomicBool::new(false);
        let engine = Table::of(&base, &[]).unwrap().names();
        let s = longitudinal::Model::build(&parse(&base).unwrap()).unwrap();
        let tree = serde_json::to_value(longitudinal::Summary::of(
            &s,
            &longitudinal::run(&s, &cancel).unwrap(),
        ))
        .unwrap();
        let as_paths: Vec<String> = engine
            .iter()
            .filter(|n| crate::summary::read_path(&tree, n).is_ok())
            .cloned()
            .collect();
        for must in [
            "en15227.passed",
            "cars.M1.mean_deceleration",
            "couplers.M1-M2.stage_reached",
        ] {
            assert!(as_paths.iter().any(|n| n == must), "{must} is not a path");
        }
        assert!(as_paths
            .iter()
            .any(|n| n.starts_with("en15227.survival_space.M1.front.")));
        assert!(as_paths
            .iter()
            .any(|n| n.starts_with("energy.by_unit.units[0].cars.M1.")));
        let keep = Keep {
            columns: as_paths.clone(),
            every: 1,
            ..Keep::default()
        };
        let (table, out) = run_batch(&base, &[], &[], 1, &keep, 1, &cancel).unwrap();
        let names = table.names();
        let row = &out[0].metrics;
        for p in &as_paths {
            let engine_col = names.iter().position(|n| n == p).unwrap();
            let path_col = names.iter().rposition(|n| n == p).unwrap();
            assert!(path_col > engine_col);
            assert_eq!(row[engine_col].to_bits(), row[path_col].to_bits(), "{p}");
        }
    }

    /// A structured variant that sets a number runs as the table row that sets it, and one
    /// that sets a table (a list of imperfections) runs as the scenario written with it:
    /// the batch adds nothing of its own to either.
    #[test]
    fn structured_variants_run_as_the_scenarios_they_describe() {
        let cancel = AtomicBool::new(false);
        let b1 = base("b1");
        let (table, rows) = run_batch(
            &b1,
            &["speed".into()],
            &[5.0],
            1,
            &Keep::default(),
            1,
            &cancel,
        )
        .unwrap();
        let mut m3 = base("reference-3d");
        m3["end_time"] = Value::from(0.05);
        let imperfections = serde_json::json!([{"car": "M2", "lateral": 0.002, "yaw": 0.0}]);
        let mut written = m3.clone();
        written["imperfections"] = imperfections.clone();
        let variants = [
            Variant {
                base: 0,
                set: vec![("speed".into(), Value::from(5.0))],
            },
            Variant {
                base: 1,
                set: vec![("imperfections".into(), imperfections)],
            },
            Variant {
                base: 1,
                set: vec![],
            },
        ];
        let out = run_variants(&[b1, m3.clone()], &variants, 2, &cancel).unwrap();
        let Some(Summary::Longitudinal(s)) = &out[0].summary else {
            panic!("{:?}", out[0].status)
        };
        let Table::Longitudinal(columns) = &table else {
            panic!()
        };
        for (m, want) in columns.iter().zip(&rows[0].metrics) {
            assert_eq!(m.of(s, None).to_bits(), want.to_bits(), "{}", m.name);
        }
        let run = |tree: &Value| {
            let m = Built::build(&parse(tree).unwrap()).unwrap();
            m.summary(&m.run(&cancel).unwrap())
        };
        assert_eq!(out[1].summary.as_ref(), Some(&run(&written)));
        assert_eq!(out[2].summary.as_ref(), Some(&run(&m3)));
        assert_ne!(
            out[1].summary, out[2].summary,
            "the imperfection was not set"
        );
    }

    /// A variant that names no field, or sets one to what the scenario refuses, records
    /// why (naming the field) beside the others; only a base that does not exist refuses
    /// the batch.
    #[test]
    fn a_bad_variant_fails_alone_naming_its_field() {
        let cancel = AtomicBool::new(false);
        let set = |p: &str, v: Value| Variant {
            base: 0,
            set: vec![(p.into(), v)],
        };
        let variants = [
            set("train.cars[9].mass", Value::from(1.0)),
            set("speed", Value::from("fast")),
            set("speed", Value::from(4.0)),
        ];
        let out = run_variants(&[base("b1")], &variants, 1, &cancel).unwrap();
        assert_eq!(out[0].status, Status::Invalid);
        assert!(
            out[0].message.contains("train.cars[9].mass"),
            "{}",
            out[0].message
        );
        assert!(out[0].message.contains("no item [9]"), "{}", out[0].message);
        assert_eq!(out[1].status, Status::Invalid);
        assert!(out[1].message.contains("speed"), "{}", out[1].message);
        assert_eq!(out[2].status, Status::Ok);
        assert!(out[2].summary.is_some() && out[0].summary.is_none());
        let e = run_variants(
            &[base("b1")],
            &[Variant {
                base: 1,
                set: vec![],
            }],
            1,
            &cancel,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("variants[0].base = 1"), "{e}");
    }

    #[test]
    fn a_path_the_summary_lacks_is_refused_naming_what_is_there() {
        let keep = Keep {
            columns: vec!["cars.M9.mean_deceleration".into()],
            ..Keep::default()
        };
        let e = run_batch(&base("b1"), &[], &[], 0, &keep, 1, &AtomicBool::new(false)).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("columns = cars.M9.mean_deceleration"),
            "{text}"
        );
        assert!(text.contains("no item named \"M9\""), "{text}");
    }
}
