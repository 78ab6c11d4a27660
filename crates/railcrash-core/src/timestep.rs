//! What both engines share about time: the step they run with and the checks between
//! samples.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{positive, Error, Result};

/// The time step (s) and the steps between samples. A user step above the stable estimate
/// × `safety` is an `UnstableTimeStep` naming the limiting element; without one, the
/// largest step below the estimate that divides the output interval, so that samples fall
/// on its multiples.
pub fn choose(
    user: Option<f64>,
    critical: f64,
    safety: f64,
    interval: f64,
    limiter: &str,
) -> Result<(f64, u64)> {
    let dt = match user {
        Some(dt) => {
            let dt = positive("dt", dt)?;
            if dt > critical * safety {
                return Err(Error::UnstableTimeStep {
                    dt,
                    suggested: critical * safety,
                    element: limiter.to_string(),
                });
            }
            dt
        }
        None => interval / (interval / (critical * safety)).ceil(),
    };
    Ok((dt, ((interval / dt).round() as u64).max(1)))
}

/// Between samples: stop on an energy balance past `limit` (a fraction of the initial
/// energy) or a cancel request.
pub fn check_sample(
    err: f64,
    limit: f64,
    time: f64,
    step: u64,
    dt: f64,
    cancel: &AtomicBool,
) -> Result<()> {
    if err.abs() > limit {
        return Err(Error::Diverged {
            time,
            step,
            dt,
            element: "the whole model".into(),
            quantity: "energy balance error (fraction of the initial energy)".into(),
            value: err,
        });
    }
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    Ok(())
}

/// The channels of a run, channel-major (each channel contiguous), with their names.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    pub names: Vec<String>,
    pub n_samples: usize,
    pub data: Vec<f64>,
}

impl Recording {
    pub fn new(names: Vec<String>, n_samples: usize) -> Self {
        let data = vec![0.0; names.len() * n_samples];
        Recording {
            names,
            n_samples,
            data,
        }
    }

    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.data[i * self.n_samples..(i + 1) * self.n_samples])
    }
}
