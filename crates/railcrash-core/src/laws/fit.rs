//! The reference study's third-stage method: fit a staged coupler law to a measured or FE
//! force–displacement curve.
//!
//! - Fmax is the peak force and x3 the displacement where it is first reached;
//! - k3 is the least-squares slope of the curve between the maximum stroke x2 and x3;
//! - the tube force is the mean (displacement-weighted) force over the second half of the
//!   stroke, [x2/2, x2], where a collapse tube is on its plateau.

use super::staged::{StagedCoupler, StagedCouplerParams};
use crate::error::{positive, Error, Result};

/// Fit a staged law to (displacement m, force N); the buffer, unloading and tension
/// parameters come from `base`. The fitted law is four-stage with Fmax at the peak.
pub fn fit_staged(
    x: &[f64],
    f: &[f64],
    max_stroke: f64,
    base: &StagedCouplerParams,
) -> Result<StagedCoupler> {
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
    // Least-squares slope over [x2, x3].
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(f)
        .filter(|(xi, _)| **xi >= x2 && **xi <= x3)
        .map(|(a, b)| (*a, *b))
        .collect();
    if pts.len() < 2 {
        return Err(Error::invalid(
            "displacement",
            "fewer than 2 points between max_stroke and the peak",
            "at least 2",
        ));
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let k3 = sxy / sxx;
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
    StagedCoupler::new(StagedCouplerParams {
        tube_force,
        tube_stroke,
        rigid_stiffness: k3,
        buckling_force: Some(f_max),
        ..base.clone()
    })
}
