//! The reference study's third-stage method: fit a staged coupler law to a measured or FE
//! force–displacement curve.
//!
//! - Fmax is the peak force and x3 the displacement where it is first reached;
//! - k3 is the least-squares slope of the curve between the maximum stroke x2 and x3;
//! - the tube force is the mean (displacement-weighted) force over the second half of the
//!   stroke, [x2/2, x2], where a collapse tube is on its plateau.
//!
//! The study's slope runs from x2 to the peak, so a rounded peak or smoothing pulls it
//! down (it defines the study's Models 3 and 4, so it is the default); `Slope::Stage`
//! fits the rigid stage's own straight part instead.

use serde::Serialize;

use super::staged::{StagedCoupler, StagedCouplerParams};
use crate::error::{positive, Error, Result};

/// Which points give the rigid stage's slope k3.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slope {
    /// Every point from the maximum stroke x2 to the peak's displacement x3 (the study's).
    Study,
    /// The stage's straight part: the points of [x2, x3] whose force is between 10 % and
    /// 90 % of the way from the tube force to the peak (the knee and the rounded top left
    /// out).
    Stage,
}

/// A fitted law and what the fit chose, for the engineer to judge it.
#[derive(Clone, Debug, PartialEq)]
pub struct StagedFit {
    pub law: StagedCoupler,
    pub report: FitReport,
}

/// The points a fit chose and how far the law lies from the curve on each stage.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitReport {
    /// x3: the first point within 0.2 % of the smoothed peak, m.
    pub peak_displacement: f64,
    /// The range of displacement (m) and the number of points the slope k3 was fitted on.
    pub slope_range: [f64; 2],
    pub slope_points: usize,
    /// The RMS difference between the curve and the law's loading envelope, N, on each
    /// stage's points: the tube window [x2/2, x2] and the rigid stage [x2, x3].
    pub tube_residual: f64,
    pub rigid_residual: f64,
}

/// Fit a staged law to (displacement m, force N) by the study's method; the buffer,
/// unloading and tension parameters come from `base`. The fitted law is four-stage with
/// Fmax at the peak.
pub fn fit_staged(
    x: &[f64],
    f: &[f64],
    max_stroke: f64,
    base: &StagedCouplerParams,
) -> Result<StagedCoupler> {
    fit_staged_with(x, f, max_stroke, base, Slope::Study).map(|fit| fit.law)
}

/// `fit_staged` with the slope fitted on `slope`'s points, and the fit's report.
pub fn fit_staged_with(
    x: &[f64],
    f: &[f64],
    max_stroke: f64,
    base: &StagedCouplerParams,
    slope: Slope,
) -> Result<StagedFit> {
    if x.len() != f.len() {
        return Err(Error::invalid(
            "force",
            format!("{} values", f.len()),
            format!("{} values, one per displacement", x.len()),
        ));
    }
    if x.len() < 4 {
        return Err(Error::invalid(
            "displacement",
            format!("{} points", x.len()),
            "at least 4 points",
        ));
    }
    for i in 0..x.len() {
        if !x[i].is_finite() || !f[i].is_finite() {
            return Err(Error::invalid(
                format!("displacement[{i}]"),
                format!("({}, {})", x[i], f[i]),
                "finite numbers",
            ));
        }
        if i > 0 && x[i] <= x[i - 1] {
            return Err(Error::invalid(
                format!("displacement[{i}]"),
                x[i],
                "strictly increasing displacements",
            ));
        }
    }
    let x2 = positive("max_stroke", max_stroke)?;
    // The peak of measured data is biased upwards by its noise: locate it on a centred
    // moving average (about 1 % of the points, at least 5). The window narrows towards the
    // ends so that it stays centred: a one-sided window would pull a curve that ends at
    // its peak down by half a window of its rise.
    // Prefix sums make each window's mean O(1): the fit is linear in the number of points.
    let half = (x.len() / 200).max(2);
    let mut prefix = Vec::with_capacity(f.len() + 1);
    prefix.push(0.0);
    for v in f {
        prefix.push(prefix.last().unwrap() + v);
    }
    let smooth: Vec<f64> = (0..f.len())
        .map(|i| {
            let h = half.min(i).min(f.len() - 1 - i);
            let (a, b) = (i - h, i + h + 1);
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect();
    let f_max = smooth.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // x3: where the smoothed curve first comes within 0.2 % of the peak, so that a flat
    // buckling plateau after it does not enter the stage-3 fit.
    let i_peak = smooth
        .iter()
        .position(|v| *v >= f_max - 2e-3 * f_max.abs())
        .unwrap_or(0);
    let x3 = x[i_peak];
    if x3 <= x2 {
        return Err(Error::invalid(
            "max_stroke",
            x2,
            format!("a stroke below the displacement of the peak force, {x3} m"),
        ));
    }
    // Mean force over [x2/2, x2] by the trapezoid rule on the curve, interpolated at the ends.
    let lo = 0.5 * x2;
    let interp = |t: f64| -> f64 {
        let j = x.partition_point(|&v| v < t).clamp(1, x.len() - 1);
        f[j - 1] + (f[j] - f[j - 1]) * (t - x[j - 1]) / (x[j] - x[j - 1])
    };
    let mut knots = vec![(lo, interp(lo))];
    knots.extend(
        x.iter()
            .zip(f)
            .filter(|(xi, _)| **xi > lo && **xi < x2)
            .map(|(a, b)| (*a, *b)),
    );
    knots.push((x2, interp(x2)));
    let area: f64 = knots
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    let mut tube_force = area / (x2 - lo);
    if tube_force < base.buffer_force && tube_force >= base.buffer_force * (1.0 - 1e-9) {
        // A plateau equal to the buffer force to round-off is the buffer force.
        tube_force = base.buffer_force;
    }
    let tube_start =
        base.buffer_stroke + (tube_force - base.buffer_force) / base.unloading_stiffness;
    let tube_stroke = x2 - tube_start;
    if tube_stroke < 0.0 {
        return Err(Error::invalid(
            "max_stroke",
            x2,
            format!("at least the buffer's end, {tube_start} m"),
        ));
    }
    // Least-squares slope over [x2, x3], or over the stage's straight part of it.
    let rise = f_max - tube_force;
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(f)
        .filter(|(xi, _)| **xi >= x2 && **xi <= x3)
        .filter(|(_, fi)| {
            slope == Slope::Study || (**fi >= tube_force + 0.1 * rise && **fi <= f_max - 0.1 * rise)
        })
        .map(|(a, b)| (*a, *b))
        .collect();
    if pts.len() < 2 {
        return Err(Error::invalid(
            "displacement",
            format!(
                "{} points between max_stroke and the peak{}",
                pts.len(),
                if slope == Slope::Stage {
                    " on the stage's straight part"
                } else {
                    ""
                }
            ),
            "at least 2",
        ));
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let k3 = sxy / sxx;
    let law = StagedCoupler::new(StagedCouplerParams {
        tube_force,
        tube_stroke,
        rigid_stiffness: k3,
        buckling_force: Some(f_max),
        ..base.clone()
    })?;
    let rms = |lo: f64, hi: f64| {
        let (sum, count) = (x.iter().zip(f))
            .filter(|(xi, _)| **xi >= lo && **xi <= hi)
            .fold((0.0, 0usize), |(s, c), (xi, fi)| {
                (s + (law.envelope(*xi) - fi).powi(2), c + 1)
            });
        (sum / count.max(1) as f64).sqrt()
    };
    let report = FitReport {
        peak_displacement: x3,
        slope_range: [pts[0].0, pts[pts.len() - 1].0],
        slope_points: pts.len(),
        tube_residual: rms(lo, x2),
        rigid_residual: rms(x2, x3),
    };
    Ok(StagedFit { law, report })
}
