//! The engine a scenario names (`Scenario::model`), chosen in one place: the batch, the
//! binding's runs and compiled handle, and the profiler build, run and summarise through
//! `Built`.

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::clock::Clock;
use crate::error::Result;
use crate::scenario::Scenario;
use crate::{longitudinal, multibody};

/// Which engine runs a scenario: cars as point masses on one axis, or every body in 3D.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    #[default]
    Longitudinal,
    Multibody,
}

impl ModelKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Longitudinal => "longitudinal",
            ModelKind::Multibody => "multibody",
        }
    }
}

/// A scenario's model, built by the engine it names.
#[derive(Clone, Debug)]
pub enum Built {
    Longitudinal(Box<longitudinal::Model>),
    Multibody(Box<multibody::Model>),
}

/// What a run of a `Built` gave.
#[derive(Clone, Debug)]
pub enum Ran {
    Longitudinal(Box<longitudinal::Output>),
    Multibody(Box<multibody::Output>),
}

impl Ran {
    pub fn recording(&self) -> &crate::recording::Recording {
        match self {
            Ran::Longitudinal(out) => &out.recording,
            Ran::Multibody(out) => &out.recording,
        }
    }

    /// What ended the run before its end time, if anything did.
    pub fn stop(&self) -> Option<&crate::Stop> {
        match self {
            Ran::Longitudinal(out) => out.stop.as_ref(),
            Ran::Multibody(out) => out.stop.as_ref(),
        }
    }
}

/// A run's summary, as its engine computed it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Summary {
    Longitudinal(Box<longitudinal::Summary>),
    Multibody(Box<multibody::Summary>),
}

impl Built {
    pub fn build(s: &Scenario) -> Result<Built> {
        // A recording too large to keep is refused now, before a run is announced.
        Ok(match s.model {
            ModelKind::Longitudinal => {
                let m = longitudinal::Model::build(s)?;
                longitudinal::channels::Channels::check_size(&m)?;
                Built::Longitudinal(Box::new(m))
            }
            ModelKind::Multibody => {
                let m = multibody::Model::build(s)?;
                multibody::channels::Channels::check_size(&m)?;
                Built::Multibody(Box::new(m))
            }
        })
    }

    pub fn kind(&self) -> ModelKind {
        match self {
            Built::Longitudinal(_) => ModelKind::Longitudinal,
            Built::Multibody(_) => ModelKind::Multibody,
        }
    }

    pub fn clock_mut(&mut self) -> &mut Clock {
        match self {
            Built::Longitudinal(m) => &mut m.clock,
            Built::Multibody(m) => &mut m.clock,
        }
    }

    /// Run it to its end time; `cancel` is polled every step.
    pub fn run(&self, cancel: &AtomicBool) -> Result<Ran> {
        Ok(match self {
            Built::Longitudinal(m) => Ran::Longitudinal(Box::new(longitudinal::run(m, cancel)?)),
            Built::Multibody(m) => Ran::Multibody(Box::new(multibody::run(m, cancel)?)),
        })
    }

    /// The summary of `ran`, a run of this model.
    pub fn summary(&self, ran: &Ran) -> Summary {
        match (self, ran) {
            (Built::Longitudinal(m), Ran::Longitudinal(out)) => {
                Summary::Longitudinal(Box::new(longitudinal::Summary::of(m, out)))
            }
            (Built::Multibody(m), Ran::Multibody(out)) => {
                Summary::Multibody(Box::new(multibody::Summary::of(m, out)))
            }
            _ => unreachable!("a run of one engine summarised by the other"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_engine_is_the_scenarios_model_field_and_nothing_else() {
        let text = include_str!("../benches/fixtures/single-absorber.json");
        let mut tree: serde_json::Value = serde_json::from_str(text).unwrap();
        let built =
            |tree: &serde_json::Value| crate::batch::parse(tree).and_then(|s| Built::build(&s));
        assert_eq!(built(&tree).unwrap().kind(), ModelKind::Longitudinal);
        tree["model"] = "multibody".into();
        let b = built(&tree).unwrap();
        assert_eq!(b.kind(), ModelKind::Multibody);
        // Its run and summary are that engine's.
        let never = AtomicBool::new(false);
        let mut short = crate::batch::parse(&tree).unwrap();
        short.end_time = 0.01;
        let m = Built::build(&short).unwrap();
        assert!(matches!(
            m.summary(&m.run(&never).unwrap()),
            Summary::Multibody(_)
        ));
        tree["model"] = "quantum".into();
        let e = built(&tree).unwrap_err().to_string();
        assert!(e.contains("model"), "{e}");
    }
}
