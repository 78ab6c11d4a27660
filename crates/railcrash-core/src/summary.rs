//! The summary of a run, computed once, here, for a single run and for a batch row alike:
//! typed structs that serialise to the JSON-ready dict `Result.summary()` returns (SI
//! units). Each engine's summary is in its folder (`longitudinal::summary`,
//! `multibody::summary`); this module holds what both share, and the batch's metrics,
//! which are read from a summary (`Metric`), never computed beside it.

use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::events::Event;
use crate::scenario::Acceptance;
use crate::timestep::Clock;

/// Names of the staged coupler's stages, by number (`stage_reached`).
pub const COUPLER_STAGES: [&str; 6] = ["idle", "buffer", "tube", "rigid", "buckling", "failed"];

/// What a run was: the scenario, the engine, the clock it kept.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunInfo {
    pub scenario: String,
    pub model: &'static str,
    /// Time of the last sample, s.
    pub end_time: f64,
    pub dt: f64,
    pub dt_critical: f64,
    pub dt_limited_by: String,
    pub steps: u64,
}

impl RunInfo {
    pub fn new(scenario: &str, model: &'static str, clock: &Clock, time: &[f64]) -> Self {
        RunInfo {
            scenario: scenario.to_string(),
            model,
            end_time: *time.last().expect("a run records its first sample"),
            dt: clock.dt,
            dt_critical: clock.dt_critical,
            dt_limited_by: clock.dt_limited_by.clone(),
            steps: clock.n_steps,
        }
    }
}

/// One event: its time (s), its kind and the element's name.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EventRow {
    pub time: f64,
    pub kind: &'static str,
    #[serde(rename = "where")]
    pub site: String,
}

pub fn event_rows<'a>(events: impl Iterator<Item = (&'a Event, &'a str)>) -> Vec<EventRow> {
    events
        .map(|(e, name)| EventRow {
            time: e.time,
            kind: e.kind.as_str(),
            site: name.to_string(),
        })
        .collect()
}

/// A staged coupler's stage: its number, written as its name (`COUPLER_STAGES`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stage(pub u8);

impl Stage {
    /// The stage a coupler reached, as the summary gives it: only a staged coupler has
    /// stages.
    pub fn reached(staged: bool, max_stage: u8) -> Option<Stage> {
        staged.then_some(Stage(max_stage))
    }

    /// Its number for a batch's table (NaN: no stages).
    pub fn number(stage: Option<Stage>) -> f64 {
        stage.map_or(f64::NAN, |s| f64::from(s.0))
    }
}

impl Serialize for Stage {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match COUPLER_STAGES.get(usize::from(self.0)) {
            Some(name) => s.serialize_str(name),
            None => s.serialize_str(&self.0.to_string()),
        }
    }
}

/// Work or energy by kind of element, J, in the order the kinds first appear.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ByKind(pub Vec<(&'static str, f64)>);

impl ByKind {
    /// The running total of `kind` (0 when it first appears).
    pub fn entry(&mut self, kind: &'static str) -> &mut f64 {
        let i = match self.0.iter().position(|(k, _)| *k == kind) {
            Some(i) => i,
            None => {
                self.0.push((kind, 0.0));
                self.0.len() - 1
            }
        };
        &mut self.0[i].1
    }
}

impl Serialize for ByKind {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

pub fn max_of(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(f64::NEG_INFINITY, |a, v| a.max(v.abs()))
}

/// Largest sum over samples of a set of force channels, N (0 without channels).
pub fn summed_peak<'a>(n: usize, channels: impl Iterator<Item = &'a [f64]>) -> f64 {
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

/// A car's decelerations from its speed over the samples, m/s²: the largest over one
/// output interval (the interval acts as the filter; negative for a car that only gains
/// speed) and the mean from the start to the time its speed is least (0 without an
/// interval).
pub fn decelerations(time: &[f64], v: &[f64]) -> (f64, f64) {
    if time.len() < 2 {
        return (0.0, 0.0);
    }
    let peak = time
        .windows(2)
        .zip(v.windows(2))
        .map(|(t, v)| -(v[1] - v[0]) / (t[1] - t[0]))
        .fold(f64::NEG_INFINITY, f64::max);
    let k = first_min(v);
    let mean = if time[k] > 0.0 {
        (v[0] - v[k]) / time[k]
    } else {
        0.0
    };
    (peak, mean)
}

/// The index of the first least value (numpy's `argmin`).
fn first_min(v: &[f64]) -> usize {
    let mut k = 0;
    for (i, x) in v.iter().enumerate() {
        if *x < v[k] {
            k = i;
        }
    }
    k
}

/// What both engines' summaries give of each coupler.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CouplerPeaks {
    pub name: String,
    /// N
    pub max_force: f64,
    /// s
    pub time_of_max_force: f64,
    /// m
    pub max_stroke: f64,
    /// The last stage a staged coupler reached (None: another law).
    pub stage_reached: Option<Stage>,
}

/// What both engines' summaries give of each car's motion.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CarMotion {
    pub name: String,
    /// m/s² (`decelerations`)
    pub max_deceleration: f64,
    /// m/s²
    pub mean_deceleration: f64,
    /// m/s
    pub final_velocity: f64,
}

impl CarMotion {
    /// From the car's speed over the samples.
    pub fn new(name: &str, time: &[f64], v: &[f64]) -> Self {
        let (max_deceleration, mean_deceleration) = decelerations(time, v);
        CarMotion {
            name: name.to_string(),
            max_deceleration,
            mean_deceleration,
            final_velocity: v[v.len() - 1],
        }
    }
}

/// A car's mean deceleration against its limit, m/s².
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CarDeceleration {
    pub name: String,
    pub mean_deceleration: f64,
    pub limit: f64,
    pub passed: bool,
}

/// A car end's crush against its crush zone, m: the intrusion is the crush beyond it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EndIntrusion {
    pub name: String,
    pub crush: f64,
    pub crush_zone: f64,
    pub intrusion: f64,
    pub passed: bool,
}

/// The multibody model's wheel-lift check of the acceptance, m.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct WheelLift {
    /// Flange height × `wheel_lift_fraction`, m.
    pub wheel_lift_limit: f64,
    pub max_wheel_lift: f64,
    pub within_limit: bool,
}

/// The `en15227` section: each car's mean deceleration and each car end's crush against
/// the scenario's acceptance limits, and whether the collision is over at the end.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct En15227 {
    pub decelerations: Vec<CarDeceleration>,
    pub survival_space: Vec<EndIntrusion>,
    #[serde(flatten)]
    pub wheel_lift: Option<WheelLift>,
    pub passed: bool,
    /// Every contact force has fallen to 1e-6 of the largest: a verdict on a collision
    /// still going on at end_time is not a verdict.
    pub complete: bool,
}

impl En15227 {
    /// `cars`: (name, mean deceleration); `ends`: (name, crush); `contact`: the force
    /// channels of the devices that touch the obstacle.
    pub fn new<'a>(
        limits: &Acceptance,
        cars: impl Iterator<Item = (&'a str, f64)>,
        ends: impl Iterator<Item = (String, f64)>,
        contact: impl Iterator<Item = &'a [f64]>,
        wheel_lift: Option<WheelLift>,
    ) -> Self {
        let decelerations: Vec<CarDeceleration> = cars
            .map(|(name, mean)| CarDeceleration {
                name: name.to_string(),
                mean_deceleration: mean,
                limit: limits.max_mean_deceleration,
                passed: mean <= limits.max_mean_deceleration,
            })
            .collect();
        let survival_space: Vec<EndIntrusion> = ends
            .map(|(name, crush)| EndIntrusion {
                name,
                crush,
                crush_zone: limits.crush_zone,
                intrusion: (crush - limits.crush_zone).max(0.0),
                passed: crush <= limits.crush_zone,
            })
            .collect();
        let passed = decelerations.iter().all(|d| d.passed)
            && survival_space.iter().all(|i| i.passed)
            && wheel_lift.as_ref().is_none_or(|w| w.within_limit);
        let contact: Vec<&[f64]> = contact.collect();
        let peak = contact.iter().map(|f| max_abs(f)).fold(0.0, f64::max);
        let complete = contact
            .iter()
            .all(|f| f.last().is_none_or(|l| l.abs() <= 1e-6 * peak));
        En15227 {
            decelerations,
            survival_space,
            wheel_lift,
            passed,
            complete,
        }
    }
}

/// One column of a batch's table: its name, its unit and how it is read from a summary
/// `S` (`item` picks the coupler, car or wheelset).
#[derive(Debug)]
pub struct Metric<S> {
    pub name: String,
    pub unit: &'static str,
    item: usize,
    get: fn(&S, usize) -> f64,
}

/// The unit of a coupler's stage in a batch's table.
pub const STAGE_UNIT: &str = "stage number (COUPLER_STAGES names it)";

/// What both engines' summaries hold alike: the columns their tables share are declared
/// once, over it (`coupler_columns`, `front_columns`, `energy_columns`).
pub trait Shared {
    fn coupler(&self, i: usize) -> &CouplerPeaks;
    /// The front's largest summed force (N) and largest crush (m).
    fn front(&self) -> [f64; 2];
    /// The final kinetic and the dissipated energy (J), and the balance error.
    fn energy_end(&self) -> [f64; 3];
}

/// Coupler `i`'s columns both engines give: peak force, stroke, stage.
pub fn coupler_columns<S: Shared>(coupler: &str, i: usize) -> [Metric<S>; 3] {
    let name = |q: &str| format!("couplers.{coupler}.{q}");
    [
        Metric::new(name("max_force"), "N", i, |s: &S, i| s.coupler(i).max_force),
        Metric::new(name("max_stroke"), "m", i, |s: &S, i| {
            s.coupler(i).max_stroke
        }),
        Metric::new(name("stage_reached"), STAGE_UNIT, i, |s: &S, i| {
            Stage::number(s.coupler(i).stage_reached)
        }),
    ]
}

pub fn front_columns<S: Shared>() -> [Metric<S>; 2] {
    [
        Metric::new("front.max_force".into(), "N", 0, |s: &S, _| s.front()[0]),
        Metric::new("front.crush".into(), "m", 0, |s: &S, _| s.front()[1]),
    ]
}

/// The energy columns; `balance_unit` says what the balance error is a fraction of.
pub fn energy_columns<S: Shared>(balance_unit: &'static str) -> [Metric<S>; 3] {
    [
        Metric::new("energy.final_kinetic".into(), "J", 0, |s: &S, _| {
            s.energy_end()[0]
        }),
        Metric::new("energy.dissipated".into(), "J", 0, |s: &S, _| {
            s.energy_end()[1]
        }),
        Metric::new(
            "energy.balance_error".into(),
            balance_unit,
            0,
            |s: &S, _| s.energy_end()[2],
        ),
    ]
}

impl<S> Metric<S> {
    pub fn new(name: String, unit: &'static str, item: usize, get: fn(&S, usize) -> f64) -> Self {
        Metric {
            name,
            unit,
            item,
            get,
        }
    }

    pub fn of(&self, s: &S) -> f64 {
        (self.get)(s, self.item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_steady_braking_has_its_deceleration_as_peak_and_mean() {
        // v = 10 - 2t until it stops at t = 5 s, then rests: both measures are 2 m/s².
        let t: Vec<f64> = (0..=8).map(f64::from).collect();
        let v: Vec<f64> = t.iter().map(|t| (10.0 - 2.0 * t).max(0.0)).collect();
        assert_eq!(decelerations(&t, &v), (2.0, 2.0));
        assert_eq!(decelerations(&t[..1], &v[..1]), (0.0, 0.0));
    }

    #[test]
    fn a_stage_is_written_by_name_and_tabled_by_number() {
        for (k, name) in COUPLER_STAGES.iter().enumerate() {
            let s = Stage::reached(true, k as u8);
            assert_eq!(serde_json::to_value(s).unwrap(), serde_json::json!(name));
            assert_eq!(Stage::number(s), k as f64);
        }
        assert!(Stage::number(Stage::reached(false, 3)).is_nan());
    }

    #[test]
    fn work_by_kind_keeps_the_order_kinds_first_appear() {
        let mut by = ByKind::default();
        for (k, w) in [("b", 1.0), ("a", 2.0), ("b", 3.0)] {
            *by.entry(k) += w;
        }
        assert_eq!(by.0, vec![("b", 4.0), ("a", 2.0)]);
    }
}
