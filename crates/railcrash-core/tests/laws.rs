//! Force laws against the reference study's worked values, a plain reference
//! implementation, and the energy properties every law must have.

use proptest::prelude::*;
use railcrash_core::laws::*;

const KN: f64 = 1e3;

fn reference_coupler(buckling: Option<f64>) -> StagedCouplerParams {
    StagedCouplerParams {
        buffer_stroke: 0.07,
        buffer_force: 1000.0 * KN,
        buffer_hysteresis: 0.5,
        tube_force: 1500.0 * KN,
        tube_stroke: 0.4,
        rigid_stiffness: 41.614 * KN / 1e-3,
        buckling_force: buckling,
        unloading_stiffness: 100.0 * KN / 1e-3,
        tension_stiffness: 1000.0 * KN / 0.07,
        tension_failure_force: None,
    }
}

#[test]
fn reference_study_worked_values() {
    // k3 = 41.614 kN/mm from Fct = 1500 kN: the 4994 kN plateau starts (4994-1500)/41.614
    // = 83.96 mm past x2, and the three-stage law carries 1500 + 41.614·200 = 9822.8 kN at
    // 200 mm past x2.
    let four = StagedCoupler::new(reference_coupler(Some(4994.0 * KN))).unwrap();
    let three = StagedCoupler::new(reference_coupler(None)).unwrap();
    let x2 = four.max_stroke();
    assert!(((four.buckling_start().unwrap() - x2) * 1e3 - 83.96).abs() < 0.01);
    assert!((three.envelope(x2 + 0.2) / KN - 9822.8).abs() < 1e-6);
    assert!((four.envelope(x2 + 0.5) / KN - 4994.0).abs() < 1e-6);
    assert!((four.envelope(x2 + 0.05) - three.envelope(x2 + 0.05)).abs() < 1e-6);
}

/// The staged envelope written out stage by stage, as the study describes it.
fn plain_staged_envelope(p: &StagedCouplerParams, d: f64) -> f64 {
    let k1 = p.buffer_force / p.buffer_stroke;
    let x_ts = p.buffer_stroke + (p.tube_force - p.buffer_force) / p.unloading_stiffness;
    let x2 = x_ts + p.tube_stroke;
    let f = if d <= p.buffer_stroke {
        k1 * d
    } else if d <= x_ts {
        p.buffer_force + p.unloading_stiffness * (d - p.buffer_stroke)
    } else if d <= x2 {
        p.tube_force
    } else {
        p.tube_force + p.rigid_stiffness * (d - x2)
    };
    match p.buckling_force {
        Some(fmax) => f.min(fmax),
        None => f,
    }
}

fn staged_params() -> impl Strategy<Value = StagedCouplerParams> {
    (
        0.01f64..0.2,
        100e3f64..2e6,
        0.0f64..1.0,
        1.0f64..3.0,
        0.0f64..0.8,
        1e6f64..1e8,
        1.0f64..3.0,
        1.0f64..5.0,
        proptest::option::of(1.0f64..4.0),
    )
        .prop_map(
            |(x1, f1, eta, tube_ratio, lt, k3, ku_ratio, kt_ratio, buckle_ratio)| {
                let k1 = f1 / x1;
                let fct = f1 * tube_ratio;
                StagedCouplerParams {
                    buffer_stroke: x1,
                    buffer_force: f1,
                    buffer_hysteresis: eta,
                    tube_force: fct,
                    tube_stroke: lt,
                    rigid_stiffness: k3,
                    buckling_force: buckle_ratio.map(|r| fct * r),
                    unloading_stiffness: k3.max(k1) * ku_ratio,
                    tension_stiffness: k1 * kt_ratio,
                    tension_failure_force: None,
                }
            },
        )
}

/// A random deflection history: a few reversals, refined so each step is small.
fn paths() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-0.3f64..1.5, 2..8).prop_map(|turns| {
        let mut path = vec![0.0];
        let mut last = 0.0;
        for t in turns {
            let n = 40;
            for i in 1..=n {
                path.push(last + (t - last) * i as f64 / n as f64);
            }
            last = t;
        }
        path
    })
}

/// Work along an increment by fine sub-stepping of the law itself (trapezoid rule).
fn substepped_work(law: &AxialLaw, path: &[f64]) -> f64 {
    let mut h = AxialHistory::default();
    let mut work = 0.0;
    let mut prev = (0.0, law.update(&mut h, 0.0, 0.0));
    for w in path.windows(2) {
        let n = 2000;
        for i in 1..=n {
            let d = w[0] + (w[1] - w[0]) * i as f64 / n as f64;
            let f = law.update(&mut h, d, 0.0);
            work += 0.5 * (prev.1 + f) * (d - prev.0);
            prev = (d, f);
        }
    }
    work
}

#[test]
fn a_tension_only_curve_does_not_push_and_a_coupler_or_crush_zone_does() {
    // Elastic curves that pull alike and, past zero, carry nothing or 1 MN at 1 m.
    let curve = |push: f64| {
        AxialLaw::PiecewiseLinear(
            PiecewiseLinear::new(PiecewiseLinearParams {
                points: vec![[-0.2, -2e6], [0.0, 0.0], [1.0, push]],
                unloading: Unloading::Elastic,
                damping: 0.0,
            })
            .unwrap(),
        )
    };
    assert!(!curve(0.0).pushes());
    assert!(curve(1e6).pushes());
    assert!(compression_law(0, 1e6, 0.3).pushes());
}

#[test]
fn a_stop_compressed_solid_adds_the_structure_behind_it() {
    // 30 mm free, a rubber stop reaching 1e7 N/m over 5 mm, solid 20 mm into it.
    let stop = BumpStop::try_from(BumpStopParams {
        gap: 0.03,
        ramp: 0.005,
        stiffness: 1e7,
        sides: StopSides::Both,
        solid_at: Some(0.02),
        solid_stiffness: 1e9,
    })
    .unwrap();
    // Before it is solid: the rubber alone, k·(u − ramp/2).
    assert!((stop.force(0.045) - 1e7 * (0.015 - 0.0025)).abs() < 1e-6);
    // 1 mm past solid: the rubber's force plus the structure's 1e9 N/m × 1 mm, both ways.
    let f = 1e7 * (0.021 - 0.0025) + 1e9 * 0.001;
    assert!((stop.force(0.051) - f).abs() < 1e-6 * f);
    assert!((stop.force(-0.051) + f).abs() < 1e-6 * f);
    // The force is the slope of the energy everywhere (a central difference).
    for d in [0.02, 0.032, 0.04, 0.0499, 0.0501, 0.06] {
        let h = 1e-7;
        let slope = (stop.energy(d + h) - stop.energy(d - h)) / (2.0 * h);
        assert!(
            (slope - stop.force(d)).abs() <= 1e-5 * stop.force(d).abs().max(1.0),
            "at {d}: {slope} against {}",
            stop.force(d)
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
    ))]

    #[test]
    fn staged_envelope_matches_plain_formula(p in staged_params(), d in 0.0f64..2.0) {
        let law = StagedCoupler::new(p.clone()).unwrap();
        let want = plain_staged_envelope(&p, d);
        prop_assert!((law.envelope(d) - want).abs() <= 1e-9 * want.abs().max(1.0));
    }

    #[test]
    fn staged_envelope_non_decreasing_and_four_below_three(p in staged_params(), a in 0.0f64..2.0, b in 0.0f64..2.0) {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let law = StagedCoupler::new(p.clone()).unwrap();
        prop_assert!(law.envelope(lo) <= law.envelope(hi) * (1.0 + 1e-12));
        let three = StagedCoupler::new(StagedCouplerParams { buckling_force: None, ..p.clone() }).unwrap();
        prop_assert!(law.envelope(hi) <= three.envelope(hi) * (1.0 + 1e-12));
        if let Some(fmax) = p.buckling_force {
            if three.envelope(hi) <= fmax {
                prop_assert!((law.envelope(hi) - three.envelope(hi)).abs() <= 1e-9 * fmax);
            }
            if hi >= law.buckling_start().unwrap() {
                prop_assert!((law.envelope(hi) - fmax).abs() <= 1e-9 * fmax);
            }
        }
    }

    #[test]
    fn staged_loading_follows_the_envelope(p in staged_params(), d in 0.0f64..2.0) {
        // Monotonic loading from the virgin state stays on the envelope.
        let law = AxialLaw::StagedCoupler(StagedCoupler::new(p.clone()).unwrap());
        let mut h = AxialHistory::default();
        let mut f = 0.0;
        for i in 1..=50 {
            f = law.update(&mut h, d * i as f64 / 50.0, 0.0);
        }
        prop_assert!((f - law.envelope(d)).abs() <= 1e-6 * f.abs().max(1.0));
    }

    #[test]
    fn staged_energy_is_never_created(p in staged_params(), path in paths()) {
        let law = AxialLaw::StagedCoupler(StagedCoupler::new(p).unwrap());
        check_energy(&law, &path)?;
    }

    #[test]
    fn exact_work_matches_substepping(p in staged_params(), path in paths()) {
        let law = AxialLaw::StagedCoupler(StagedCoupler::new(p).unwrap());
        let exact = *axial_response(&law, &path, None).work.last().unwrap();
        let approx = substepped_work(&law, &path);
        let scale = path.iter().fold(0.0f64, |m, d| m.max(law.envelope(d.abs()).abs() * d.abs())).max(1.0);
        prop_assert!((exact - approx).abs() <= 1e-4 * scale, "exact {exact} substepped {approx}");
    }

    #[test]
    fn crush_energy_is_never_created(plateau in 1e5f64..3e6, peak_ratio in 0.5f64..2.0, stroke in 0.1f64..1.0,
                                     path in paths()) {
        let law = AxialLaw::Crush(Crush::new(CrushParams {
            peak_force: Some(plateau * peak_ratio),
            plateau_force: plateau,
            stroke,
            initial_stiffness: plateau * peak_ratio / 0.01,
            peak_width: 0.02,
            densification_stiffness: 1e8,
            unloading_stiffness: None,
            damping: 0.0,
        }).unwrap());
        check_energy(&law, &path)?;
    }

    #[test]
    fn piecewise_rules_never_create_energy(ys in proptest::collection::vec(0.0f64..2e6, 3..6), rule in 0usize..4,
                                           path in paths()) {
        let mut ys = ys;
        if rule == 2 {
            // Quadratic unloading is defined for non-decreasing loading curves.
            ys.sort_by(f64::total_cmp);
        }
        let mut pts = vec![[0.0, 0.0]];
        for (i, y) in ys.iter().enumerate() {
            pts.push([0.1 * (i + 1) as f64, *y]);
        }
        // End on a rising segment so that extrapolation never turns to tension.
        let top = ys.iter().copied().fold(0.0, f64::max);
        pts.push([0.1 * (ys.len() + 1) as f64, top]);
        let steepest = pts.windows(2).map(|w| ((w[1][1] - w[0][1]) / 0.1).abs()).fold(0.0, f64::max).max(1.0);
        let unloading = match rule {
            0 => Unloading::Elastic,
            1 => Unloading::Stiffness { stiffness: 2.0 * steepest },
            2 => Unloading::Quadratic { offset: 0.3 },
            _ => {
                // An unloading curve below the loading curve: 30 % of its lowest force ahead.
                let mut u: Vec<[f64; 2]> = Vec::new();
                for i in 0..pts.len() {
                    let ahead = pts[i..].iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
                    u.push([pts[i][0], 0.3 * ahead]);
                }
                Unloading::Curve { points: u, stiffness: 2.0 * steepest }
            }
        };
        let law = AxialLaw::PiecewiseLinear(PiecewiseLinear::new(PiecewiseLinearParams { points: pts, unloading, damping: 0.0 }).unwrap());
        check_energy(&law, &path)?;
        let exact = *axial_response(&law, &path, None).work.last().unwrap();
        let approx = substepped_work(&law, &path);
        prop_assert!((exact - approx).abs() <= 1e-4 * 2e6 * 1.5, "exact {exact} substepped {approx}");
    }

    #[test]
    fn hinge_friction_never_creates_energy(angles in proptest::collection::vec(-0.2f64..0.2, 2..40),
                                           axial in proptest::collection::vec(0.0f64..5e6, 40)) {
        let hinge = Hinge::try_from(HingeParams {
            spring: vec![[0.0, 0.0], [0.02, 1e3], [0.1, 5e4]], damping: 0.0,
            friction_arm: 0.01, friction_stiffness: 1e8,
            limit_angle: 0.1, stop_stiffness: 1e9, stop_damping: 0.0,
        }).unwrap();
        let r = hinge_response(&hinge, &angles, &axial[..angles.len()]);
        check_dissipation(&r.dissipated, 1e-6 * 5e6 * 0.2)?;
    }
}

fn check_energy(law: &AxialLaw, path: &[f64]) -> Result<(), TestCaseError> {
    let r = axial_response(law, path, None);
    let scale = r.force.iter().fold(1.0f64, |m, f| m.max(f.abs())) * 2.0;
    check_dissipation(&r.dissipated, 1e-9 * scale)?;
    for s in &r.stored {
        prop_assert!(*s >= -1e-9 * scale, "negative stored energy {s}");
    }
    Ok(())
}

fn check_dissipation(d: &[f64], tol: f64) -> Result<(), TestCaseError> {
    let mut prev = 0.0;
    for &x in d {
        prop_assert!(x >= -tol, "dissipation {x} < 0");
        prop_assert!(x >= prev - tol, "dissipation fell from {prev} to {x}");
        prev = prev.max(x);
    }
    Ok(())
}

proptest! {
    /// A half weakened above its onset: the law's own force up to the knee F0, then
    /// F0 + s·(F − F0) (the closed form), and the energy properties of any law.
    #[test]
    fn hardening_weakness_keeps_the_onset(onset in 1e6f64..3e6, rise in 0.1f64..3.0, s in 0.1f64..1.0,
                                          d in 0.0f64..1.5, path in paths()) {
        let k = 4e8;
        let d0 = onset / k;
        let peak = onset * (1.0 + rise);
        let pts = vec![[0.0, 0.0], [d0, onset], [d0 + 0.1, peak], [d0 + 1.1, peak]];
        let law = PiecewiseLinear::new(PiecewiseLinearParams { points: pts, unloading: Unloading::Stiffness { stiffness: k }, damping: 0.0 }).unwrap();
        prop_assert_eq!(law.plastic_onset(), Some(onset));
        let weak = law.weakened_above_onset(s).unwrap();
        let f = AxialLaw::PiecewiseLinear(law).envelope(d);
        let g = AxialLaw::PiecewiseLinear(weak.clone()).envelope(d);
        let want = f.min(onset) + s * (f - onset).max(0.0);
        prop_assert!((g - want).abs() <= 1e-9 * peak, "{g} vs {want}");
        check_energy(&AxialLaw::PiecewiseLinear(weak), &path)?;
    }
}

#[test]
fn a_straight_curve_has_no_onset_to_weaken_above() {
    let law = PiecewiseLinear::new(PiecewiseLinearParams {
        points: vec![[0.0, 0.0], [1.0, 4e8]],
        unloading: Unloading::Elastic,
        damping: 0.0,
    })
    .unwrap();
    assert_eq!(law.plastic_onset(), None);
    assert!(law.weakened_above_onset(0.8).is_err());
}

#[test]
fn unloading_reaches_zero_at_a_plastic_set_within_the_stroke() {
    let law =
        AxialLaw::StagedCoupler(StagedCoupler::new(reference_coupler(Some(4994.0 * KN))).unwrap());
    for dmax in [0.05, 0.3, 0.6, 0.9] {
        let mut h = AxialHistory::default();
        let n = 400;
        for i in 1..=n {
            law.update(&mut h, dmax * i as f64 / n as f64, 0.0);
        }
        // Unload in small steps until the force is gone.
        let mut d = dmax;
        while h.force > 0.0 && d > -0.1 {
            d -= 1e-5;
            law.update(&mut h, d, 0.0);
        }
        assert!(
            d >= -1e-9 && d <= dmax,
            "plastic set {d} outside [0, {dmax}]"
        );
    }
}

#[test]
fn bad_parameters_name_the_field() {
    let e = StagedCoupler::new(StagedCouplerParams {
        buckling_force: Some(1000.0 * KN),
        ..reference_coupler(None)
    })
    .unwrap_err();
    assert!(e.to_string().starts_with("buckling_force = 1000000"), "{e}");
    let e = StagedCoupler::new(StagedCouplerParams {
        unloading_stiffness: 1e6,
        ..reference_coupler(None)
    })
    .unwrap_err();
    assert!(e.to_string().starts_with("unloading_stiffness"), "{e}");
    let e = StagedCoupler::new(StagedCouplerParams {
        tube_stroke: f64::NAN,
        ..reference_coupler(None)
    })
    .unwrap_err();
    assert!(e.to_string().starts_with("tube_stroke = NaN"), "{e}");
}

#[test]
fn fit_recovers_a_synthetic_curve() {
    let truth = StagedCoupler::new(reference_coupler(Some(4994.0 * KN))).unwrap();
    let x: Vec<f64> = (0..=700).map(|i| i as f64 * 1e-3).collect();
    let f: Vec<f64> = x.iter().map(|&d| truth.envelope(d)).collect();
    // The curve goes on 50 mm along the buckling plateau.
    let x3 = truth.buckling_start().unwrap();
    let (x, f): (Vec<f64>, Vec<f64>) = x
        .into_iter()
        .zip(f)
        .filter(|(d, _)| *d <= x3 + 0.05)
        .unzip();
    let fit =
        railcrash_core::laws::fit::fit_staged(&x, &f, truth.max_stroke(), truth.params()).unwrap();
    let p = fit.params();
    assert!(
        (p.tube_force / 1500e3 - 1.0).abs() < 1e-3,
        "{}",
        p.tube_force
    );
    assert!(
        (p.rigid_stiffness / 41.614e6 - 1.0).abs() < 0.01,
        "{}",
        p.rigid_stiffness
    );
    assert!((p.buckling_force.unwrap() / 4994e3 - 1.0).abs() < 1e-3);
}

/// The synthetic curve with its peak rounded: from 90 % of its rise the force bends over
/// into the peak along a quarter sine half as long as the rise. The study's slope, from x2
/// to the first point within 0.2 % of the peak, takes the bend in and falls well short of
/// the true 41.6 MN/m; the stage's own slope, on its straight 10–90 % part, recovers it.
/// The report names the points each chose, and each stage's residual.
#[test]
fn the_stage_slope_survives_a_rounded_peak_that_pulls_the_study_slope_down() {
    use railcrash_core::laws::fit::{fit_staged_with, Slope};
    let truth = StagedCoupler::new(reference_coupler(Some(4994.0 * KN))).unwrap();
    let (x2, x3, f3) = (
        truth.max_stroke(),
        truth.buckling_start().unwrap(),
        4994.0 * KN,
    );
    let (knee, long) = (x2 + 0.9 * (x3 - x2), 0.5 * (x3 - x2));
    let x: Vec<f64> = (0..=900).map(|i| i as f64 * 1e-3).collect();
    let f: Vec<f64> = (x.iter())
        .map(|&d| {
            let f0 = truth.envelope(knee);
            if d < knee {
                truth.envelope(d)
            } else {
                let s = ((d - knee) / long).min(1.0);
                f0 + (f3 - f0) * (s * std::f64::consts::FRAC_PI_2).sin()
            }
        })
        .collect();
    let study = fit_staged_with(&x, &f, x2, truth.params(), Slope::Study).unwrap();
    let stage = fit_staged_with(&x, &f, x2, truth.params(), Slope::Stage).unwrap();
    let k = |fit: &railcrash_core::laws::fit::StagedFit| fit.law.params().rigid_stiffness;
    assert!(k(&study) < 0.85 * 41.614e6, "{}", k(&study));
    assert!((k(&stage) / 41.614e6 - 1.0).abs() < 0.01, "{}", k(&stage));
    let r = &stage.report;
    assert!(
        r.slope_range[0] > x2 && r.slope_range[1] <= knee,
        "{:?}",
        r.slope_range
    );
    assert!(r.peak_displacement > knee && r.peak_displacement <= knee + long);
    assert!(study.report.slope_range == [x2, study.report.peak_displacement]);
    assert!(stage.report.rigid_residual < study.report.rigid_residual);
    assert!(r.tube_residual < 1e-6 * f3, "{}", r.tube_residual);
}

#[test]
fn tension_failure_takes_only_the_energy_up_to_the_break() {
    use railcrash_core::laws::{axial_response, AxialLaw, StagedCoupler, StagedCouplerParams};
    let p: StagedCouplerParams = serde_json::from_value(serde_json::json!({
        "buffer_stroke": 0.07, "buffer_force": 1e6, "buffer_hysteresis": 0.5, "tube_force": 1.5e6,
        "tube_stroke": 0.4, "rigid_stiffness": 41.614e6, "buckling_force": null,
        "unloading_stiffness": 1e8, "tension_stiffness": 2e7, "tension_failure_force": 1e5
    }))
    .unwrap();
    let law = AxialLaw::StagedCoupler(StagedCoupler::try_from(p).unwrap());
    // One increment far past the break: the work is ½·F²/k, all of it dissipated.
    let r = axial_response(&law, &[0.0, -0.1], None);
    let want = 0.5 * 1e5 * 1e5 / 2e7;
    assert!(
        (r.work[1] - want).abs() < 1e-9 * want,
        "{} vs {want}",
        r.work[1]
    );
    assert!(r.force[1] == 0.0 && r.stored[1] == 0.0);
}

#[test]
fn buckling_load_satisfies_the_hinge_yield_condition_and_falls_with_angle() {
    use railcrash_core::laws::{BucklingModel, BucklingParams};
    let p = BucklingParams {
        plastic_moment: 3.5e5,
        squash_load: 1e7,
        eccentricity: 0.05,
        eccentricity_per_radian: 2.0,
    };
    let b = BucklingModel::try_from(p.clone()).unwrap();
    let mut last = f64::INFINITY;
    for deg in [0.0f64, 0.5, 1.0, 2.0, 5.0] {
        let a = deg.to_radians();
        let n = b.load(a);
        let e = p.eccentricity + p.eccentricity_per_radian * a;
        // N·e = Mp·(1 − (N/Np)²)
        let residual = n * e - p.plastic_moment * (1.0 - (n / p.squash_load).powi(2));
        assert!(
            residual.abs() < 1e-6 * p.plastic_moment,
            "{deg}°: {residual}"
        );
        assert!(n < last && n > 0.0 && n < p.squash_load);
        last = n;
    }
}

/// The compression-only laws of a train (crush devices, car-body ends, contacts) as the
/// property tests below draw them: 0 crush, 1 stiffness unloading, 2 curve unloading,
/// 3 quadratic unloading.
fn compression_law(kind: usize, plateau: f64, stroke: f64) -> AxialLaw {
    let pts = vec![
        [0.0, 0.0],
        [0.01, plateau],
        [stroke, 1.2 * plateau],
        [stroke + 1.0, 1.2 * plateau + 1e8],
    ];
    let steepest = 1e8f64.max(plateau / 0.01);
    let piecewise = |unloading| {
        AxialLaw::PiecewiseLinear(
            PiecewiseLinear::new(PiecewiseLinearParams {
                points: pts.clone(),
                unloading,
                damping: 0.0,
            })
            .unwrap(),
        )
    };
    match kind {
        0 => AxialLaw::Crush(
            Crush::new(CrushParams {
                peak_force: Some(1.3 * plateau),
                plateau_force: plateau,
                stroke,
                initial_stiffness: 1.3 * plateau / 0.01,
                peak_width: 0.02,
                densification_stiffness: 1e8,
                unloading_stiffness: Some(3.0 * steepest.max(1.3 * plateau / 0.01)),
                damping: 0.0,
            })
            .unwrap(),
        ),
        1 => piecewise(Unloading::Stiffness {
            stiffness: 2.0 * steepest,
        }),
        2 => piecewise(Unloading::Curve {
            points: vec![[0.0, 0.0], [0.05, 0.0], [stroke + 1.0, 0.5 * plateau]],
            stiffness: 2.0 * steepest,
        }),
        _ => piecewise(Unloading::Quadratic { offset: 0.3 }),
    }
}

/// Unload from the state in `h` in small steps until the force reaches zero: the
/// permanent set, found from the law's forces alone. Returns it and the (d, f) pairs met.
fn unload_to_set(law: &AxialLaw, h: &mut AxialHistory, from: f64) -> (f64, Vec<(f64, f64)>) {
    let mut seen = vec![];
    let mut d = from;
    loop {
        let f = law.update(h, d, 0.0);
        seen.push((d, f));
        if f <= 0.0 || d < -1.0 {
            return (d, seen);
        }
        d -= 1e-4;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
    ))]

    /// After any history, a compression-only element pulled back past its permanent set
    /// carries nothing below it however it moves there, and pushed back it retraces its
    /// unloading line (stiffness, crush, quadratic rules) or rises no higher than its
    /// envelope (curve rule) — never the virgin envelope from wherever it was pushed.
    #[test]
    fn no_force_below_the_permanent_set(kind in 0usize..4, plateau in 2e5f64..3e6, stroke in 0.1f64..0.6,
                                        path in paths(), dips in proptest::collection::vec(0.0f64..0.3, 1..6)) {
        let law = compression_law(kind, plateau, stroke);
        let mut h = AxialHistory::default();
        for &d in &path {
            law.update(&mut h, d, 0.0);
        }
        let top = path.last().copied().unwrap().max(h.max_deflection.min(1.4) * 0.5);
        law.update(&mut h, top, 0.0);
        let (set, unloading) = unload_to_set(&law, &mut h, top);
        // Wander below the set: nothing, whatever the steps.
        let mut d = set;
        for &dip in &dips {
            for target in [set - dip, set - 0.5 * dip] {
                while (d - target).abs() > 1e-9 {
                    d += (target - d).clamp(-7e-3, 7e-3);
                    let f = law.update(&mut h, d, 0.0);
                    prop_assert!(f <= 0.0, "{f} N at {d} m, below the set {set} m (kind {kind})");
                }
            }
        }
        // Back up along the unloading points, highest last.
        for &(du, fu) in unloading.iter().rev() {
            let f = law.update(&mut h, du, 0.0);
            // (A quadratic unloading parabola from past densification may pass above
            // the envelope's knee: it is bounded by the energy, not by the curve.)
            prop_assert!(kind == 3 || f <= law.envelope(du) * (1.0 + 1e-9) + 1e-6, "{f} N above the envelope {} N at {du} m (kind {kind})", law.envelope(du));
            if kind != 2 && du > set + 1e-3 {
                prop_assert!((f - fu).abs() <= 1e-6 * plateau, "reloading gives {f} N at {du} m, unloading gave {fu} N (kind {kind})");
            }
        }
    }

    /// A car end bolted to its base: below its set it pulls with its elastic stiffness up
    /// to its strength and then yields; no path creates energy.
    #[test]
    fn a_tied_end_carries_tension_up_to_its_strength(kind in 0usize..2, plateau in 2e5f64..3e6, stroke in 0.1f64..0.6,
                                                     strength in 1e5f64..3e6, path in paths()) {
        let law = compression_law(kind, plateau, stroke).with_tension(strength).unwrap();
        check_energy(&law, &path)?;
        let exact = *axial_response(&law, &path, None).work.last().unwrap();
        let approx = substepped_work(&law, &path);
        prop_assert!((exact - approx).abs() <= 1e-4 * 3e6 * 1.5, "exact {exact} substepped {approx}");
        let mut h = AxialHistory::default();
        for &d in &path {
            let f = law.update(&mut h, d, 0.0);
            prop_assert!(f >= -strength * (1.0 + 1e-12));
        }
    }
}

#[test]
fn a_crushed_device_pulled_clear_carries_nothing_until_pushed_past_its_set() {
    // The case: crushed to 0.1 m, pulled clear, pushed back to 0.05 m.
    let crush = AxialLaw::Crush(
        Crush::new(CrushParams {
            peak_force: None,
            plateau_force: 1.05e6,
            stroke: 0.3,
            initial_stiffness: 1e9,
            peak_width: 0.0,
            densification_stiffness: 1e8,
            unloading_stiffness: None,
            damping: 0.0,
        })
        .unwrap(),
    );
    let r = axial_response(&crush, &[0.0, 0.1, 0.0, 0.05, 0.1], None);
    assert_eq!(&r.force[..4], &[0.0, 1.05e6, 0.0, 0.0]);
    // Pushed back to where it was, it carries its crush force again, on its elastic line.
    assert!((r.force[4] - 1.05e6).abs() < 1e-6);
    let pl = AxialLaw::PiecewiseLinear(
        PiecewiseLinear::new(PiecewiseLinearParams {
            points: vec![[0.0, 0.0], [0.01, 1.5e6], [1.0, 1.5e6]],
            unloading: Unloading::Stiffness { stiffness: 1e9 },
            damping: 0.0,
        })
        .unwrap(),
    );
    let r = axial_response(&pl, &[0.0, 0.1, 0.09, 0.085, 0.0, 0.02, 0.05], None);
    // Set at 0.1 - 1.5e6/1e9 = 0.0985 m: nothing at 0.085, 0, 0.02 and 0.05 m.
    assert_eq!(&r.force[3..], &[0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn a_tied_end_is_elastic_in_tension_then_yields() {
    let k = 4e8;
    let end = PiecewiseLinear::new(PiecewiseLinearParams {
        points: vec![[0.0, 0.0], [0.01, 4e6], [0.11, 8e6], [1.11, 8e6]],
        unloading: Unloading::Stiffness { stiffness: k },
        damping: 0.0,
    })
    .unwrap();
    let tied = AxialLaw::PiecewiseLinear(end.with_tension(1.5e6).unwrap());
    // Crushed 50 mm (5.6 MN on the hardening line), the set is 0.05 - 5.6e6/k.
    let set = 0.05 - 5.6e6 / k;
    let r = axial_response(
        &tied,
        &[0.0, 0.05, set - 0.001, set - 0.01, set - 0.001],
        None,
    );
    assert!((r.force[1] - 5.6e6).abs() < 1e-3);
    assert!(
        (r.force[2] + k * 0.001).abs() < 1e-3,
        "elastic tension {}",
        r.force[2]
    );
    assert!(
        (r.force[3] + 1.5e6).abs() < 1e-6,
        "yields at its strength {}",
        r.force[3]
    );
    // Yielded by 0.01 - 1.5e6/k in tension: back 9 mm it is 3.6 MN less in tension.
    assert!((r.force[4] - (-1.5e6 + k * 0.009)).abs() < 1e-3);
    // The elastic tension stores f²/2k.
    assert!((r.stored[2] - 0.5 * (k * 0.001f64).powi(2) / k).abs() < 1e-6);
    // Laws with no elastic line in tension say so.
    let quad = PiecewiseLinear::new(PiecewiseLinearParams {
        points: vec![[0.0, 0.0], [0.01, 4e6], [1.0, 5e6]],
        unloading: Unloading::Quadratic { offset: 0.2 },
        damping: 0.0,
    })
    .unwrap();
    assert!(quad.with_tension(1e6).is_none());
}

#[test]
fn a_compression_only_stop_never_pulls() {
    let both = BumpStop::try_from(BumpStopParams {
        gap: 0.04,
        ramp: 0.01,
        stiffness: 1e7,
        sides: StopSides::Both,
        solid_at: None,
        solid_stiffness: 1e9,
    })
    .unwrap();
    let down = BumpStop::try_from(BumpStopParams {
        sides: StopSides::Compression,
        ..both.clone().into()
    })
    .unwrap();
    for d in [0.03, 0.045, 0.06, 0.2] {
        // In compression both stop alike; lifted the same distance only the symmetric one holds.
        assert_eq!(down.force(d), both.force(d));
        assert_eq!(down.energy(d), both.energy(d));
        assert_eq!(down.force(-d), 0.0);
        assert_eq!(down.energy(-d), 0.0);
        assert!(both.force(-d) <= 0.0);
    }
    // Past the ramp the force is k·(u − ramp/2) (closed form of the linear build-up).
    assert!((down.force(0.1) - 1e7 * (0.06 - 0.005)).abs() < 1e-6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
    ))]

    /// Every law's update keeps the deflection it was given, whatever the path: the 1D
    /// engine reads an element's deflection (its channel, its checks, the trapezoid of its
    /// work over the next step) from the history, so a law that kept anything else would
    /// corrupt the energy balance without a word. Each kind is drawn: crush, the three
    /// plastic piecewise rules, an elastic curve, a staged coupler (with a draw failure
    /// in some), a spring-damper and a bump stop.
    #[test]
    fn every_law_keeps_the_deflection_it_was_given(kind in 0usize..8, plateau in 2e5f64..3e6,
                                                   stroke in 0.1f64..0.6, staged in staged_params(),
                                                   breaks in any::<bool>(), path in paths()) {
        let law = match kind {
            0..=3 => compression_law(kind, plateau, stroke),
            4 => AxialLaw::PiecewiseLinear(PiecewiseLinear::new(PiecewiseLinearParams {
                points: vec![[-0.1, -plateau], [0.0, 0.0], [stroke, plateau]],
                unloading: Unloading::Elastic,
                damping: 1e4,
            }).unwrap()),
            5 => AxialLaw::StagedCoupler(StagedCoupler::try_from(StagedCouplerParams {
                tension_failure_force: breaks.then_some(0.1 * plateau),
                ..staged
            }).unwrap()),
            6 => AxialLaw::SpringDamper(SpringDamper::try_from(SpringDamperParams {
                stiffness: plateau / stroke,
                damping: 1e4,
            }).unwrap()),
            _ => AxialLaw::BumpStop(BumpStop::try_from(BumpStopParams {
                gap: 0.01,
                ramp: 0.01,
                stiffness: plateau / stroke,
                sides: if breaks { StopSides::Both } else { StopSides::Compression },
                solid_at: breaks.then_some(0.02),
                solid_stiffness: 1e9,
            }).unwrap()),
        };
        let mut h = AxialHistory::default();
        for (i, &d) in path.iter().enumerate() {
            law.update(&mut h, d, 0.5);
            prop_assert_eq!(h.deflection.to_bits(), d.to_bits(), "step {} of {:?}", i, law);
        }
    }
}
