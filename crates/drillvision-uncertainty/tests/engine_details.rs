//! The engine's smaller parts against hand-computed values: the coverage ellipse's outline and
//! the 2x2 eigen-decomposition, the bivariate summary, the covariance of correlated inputs, the
//! Cholesky factor of a singular covariance, shard ranges, the numerical tolerance of JCGM 101
//! 7.9.2, the adaptive procedure's settings and the GUM framework's fallback to numerical
//! sensitivities. (Mutation testing found these unread: spec/mutants.md.)

use drillvision_uncertainty::bivariate::{eigen_2x2, summarise_xy, CoverageEllipse};
use drillvision_uncertainty::gum::{gum_framework, SensitivitySource};
use drillvision_uncertainty::montecarlo::{
    numerical_tolerance, shard_range, AdaptiveConfig, CHUNK,
};
use drillvision_uncertainty::{
    CorrelatedNormals, Distribution, FnModel, InputEntry, InputSet, Model, MonteCarlo, NormalGroup,
};

#[test]
fn eigen_decomposition_of_a_symmetric_2x2_matrix() {
    // [[4, 1], [1, 2]]: eigenvalues 3 +- sqrt(2); the first eigenvector's angle is
    // atan2(2 b, a - d) / 2 = atan2(2, 2) / 2 = pi / 8 (hand-computed).
    let (l1, l2, angle) = eigen_2x2([[4.0, 1.0], [1.0, 2.0]]);
    assert!((l1 - (3.0 + 2f64.sqrt())).abs() < 1e-12);
    assert!((l2 - (3.0 - 2f64.sqrt())).abs() < 1e-12);
    assert!((angle - std::f64::consts::PI / 8.0).abs() < 1e-12);
}

#[test]
fn the_outline_lies_on_the_ellipse_of_the_covariance_and_closes() {
    // Every outline point x satisfies (x - c)^T U^-1 (x - c) = k_p^2 (U^-1 by hand).
    let u = [[4.0, 1.0], [1.0, 2.0]];
    let det = 4.0 * 2.0 - 1.0;
    let inv = [[2.0 / det, -1.0 / det], [-1.0 / det, 4.0 / det]];
    let (c, k) = ([10.0, -3.0], 2.4477);
    let e = CoverageEllipse::new(c, u, k, 0.95);
    let pts = e.outline(36);
    assert_eq!(pts.len(), 37);
    for p in &pts {
        let d = [p[0] - c[0], p[1] - c[1]];
        let q = d[0] * (inv[0][0] * d[0] + inv[0][1] * d[1])
            + d[1] * (inv[1][0] * d[0] + inv[1][1] * d[1]);
        assert!((q - k * k).abs() < 1e-9, "{p:?}: {q}");
    }
    assert!((pts[0][0] - pts[36][0]).abs() < 1e-12 && (pts[0][1] - pts[36][1]).abs() < 1e-12);
    // The points go round: a quarter of the way is not the start.
    assert!((pts[9][0] - pts[0][0]).hypot(pts[9][1] - pts[0][1]) > 1.0);
}

#[test]
fn the_bivariate_summary_of_a_small_hand_computed_sample() {
    // 25 points: x = i mod 5 - 2, y = x + (i div 5 - 2), i = 0..25; means 0 and 0,
    // var(x) = sum of x^2 over (M - 1) = 5 * 10 / 24, var(y) = 2 var(x), cov = var(x),
    // correlation 1 / sqrt(2).
    let x: Vec<f64> = (0..25).map(|i| (i % 5) as f64 - 2.0 + 1.5).collect();
    let y: Vec<f64> = (0..25)
        .map(|i| (i % 5) as f64 - 2.0 + (i / 5) as f64 - 2.0 - 0.5)
        .collect();
    let s = summarise_xy(&x, &y, 0.9, Some(3.0)).unwrap();
    assert_eq!(s.trials, 25);
    assert!((s.estimate[0] - 1.5).abs() < 1e-12 && (s.estimate[1] + 0.5).abs() < 1e-12);
    let vx = 50.0 / 24.0;
    assert!((s.covariance[0][0] - vx).abs() < 1e-12);
    assert!((s.covariance[1][1] - 2.0 * vx).abs() < 1e-12);
    assert!((s.covariance[0][1] - vx).abs() < 1e-12);
    assert!((s.correlation - 0.5f64.sqrt()).abs() < 1e-12);
    // Within 3 of the origin: count by hand-rule (x^2 + y^2 <= 9).
    let inside = x
        .iter()
        .zip(&y)
        .filter(|(a, b)| a.hypot(**b) <= 3.0)
        .count();
    assert!((s.within_tolerance.unwrap() - inside as f64 / 25.0).abs() < 1e-12);
    assert!(inside > 0 && inside < 25);
}

#[test]
fn a_coverage_region_needs_more_trials_than_one_over_one_minus_p() {
    // p = 0.95: at least ceil(1 / 0.05) + 1 = 21 pairs.
    let v: Vec<f64> = (0..20).map(f64::from).collect();
    assert!(summarise_xy(&v, &v, 0.95, None).is_err());
    let w: Vec<f64> = (0..21).map(f64::from).collect();
    assert!(summarise_xy(&w, &w, 0.95, None).is_ok());
}

#[test]
fn a_zero_standard_deviation_is_a_constant_not_an_error() {
    assert!(Distribution::Normal { mean: 1.0, sd: 0.0 }
        .validate()
        .is_ok());
    assert!(Distribution::Normal {
        mean: 1.0,
        sd: -1e-9
    }
    .validate()
    .is_err());
}

#[test]
fn a_perfectly_correlated_pair_has_a_singular_cholesky_factor_with_a_zero_column() {
    // V = [[1, 1], [1, 1]]: L = [[1, 0], [1, 0]] (the second pivot is exactly zero).
    let g = CorrelatedNormals {
        mean: vec![0.0, 0.0],
        covariance: vec![1.0, 1.0, 1.0, 1.0],
    };
    let l = g.cholesky().unwrap();
    assert_eq!(l, vec![1.0, 0.0, 1.0, 0.0]);
    // Slightly indefinite beyond the rounding slack: refused.
    let bad = CorrelatedNormals {
        mean: vec![0.0, 0.0],
        covariance: vec![1.0, 1.01, 1.01, 1.0],
    };
    assert!(bad.cholesky().is_err());
}

#[test]
fn the_covariance_of_correlated_scalar_inputs_is_r_times_both_standard_deviations() {
    // sd 2 and 3 with r = 0.5: cov = 0.5 * 2 * 3 = 3 (and 4, 9 on the diagonal).
    let set = InputSet {
        entries: vec![
            InputEntry::Scalar(Distribution::Normal { mean: 0.0, sd: 2.0 }),
            InputEntry::Scalar(Distribution::Rectangular { a: -1.0, b: 1.0 }),
            InputEntry::Scalar(Distribution::Normal { mean: 5.0, sd: 3.0 }),
        ],
        correlated: vec![NormalGroup {
            slots: vec![0, 2],
            correlation: vec![1.0, 0.5, 0.5, 1.0],
        }],
    };
    let u = set.covariance();
    assert_eq!(u.len(), 9);
    assert!((u[0] - 4.0).abs() < 1e-12 && (u[8] - 9.0).abs() < 1e-12);
    assert!((u[2] - 3.0).abs() < 1e-12 && (u[6] - 3.0).abs() < 1e-12);
    // The rectangular input on [-1, 1]: variance 1/3, uncorrelated.
    assert!((u[4] - 1.0 / 3.0).abs() < 1e-12);
    assert_eq!((u[1], u[3], u[5], u[7]), (0.0, 0.0, 0.0, 0.0));
}

#[test]
fn shard_ranges_are_whole_chunks_covering_every_trial_once() {
    // 10 chunks and a partial one over 3 shards: chunk boundaries 0, 3, 7, 11 (floor of
    // 11 i / 3), the last range cut at the number of trials.
    let trials = 10 * CHUNK + 5;
    let r: Vec<_> = (0..3).map(|i| shard_range(trials, i, 3).unwrap()).collect();
    assert_eq!(r[0], 0..3 * CHUNK);
    assert_eq!(r[1], 3 * CHUNK..7 * CHUNK);
    assert_eq!(r[2], 7 * CHUNK..trials);
    assert!(shard_range(trials, 3, 3).is_err());
    assert!(shard_range(trials, 0, 0).is_err());
    assert_eq!(shard_range(100, 0, 1).unwrap(), 0..100);
}

#[test]
fn the_numerical_tolerance_of_jcgm_101_7_9_2() {
    // JCGM 101 7.9.2, example: u(y) = 0.0237 with two significant digits is 24 x 10^-3, so
    // delta = 0.5 x 10^-3. With one digit: 2 x 10^-2, delta = 0.005.
    assert!((numerical_tolerance(0.0237, 2) - 0.0005).abs() < 1e-15);
    assert!((numerical_tolerance(0.0237, 1) - 0.005).abs() < 1e-15);
    // 9.96 with one digit rounds up to 10 = 1 x 10^1: delta = 5.
    assert!((numerical_tolerance(9.96, 1) - 5.0).abs() < 1e-12);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(numerical_tolerance(bad, 2), 0.0, "{bad}");
    }
}

#[test]
fn the_adaptive_procedure_refuses_a_coverage_of_one() {
    let model = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0]);
    let inputs = InputSet::independent([Distribution::Normal { mean: 0.0, sd: 1.0 }]);
    let mc = MonteCarlo {
        seed: 1,
        threads: 1,
    };
    for p in [1.0, 0.0, f64::NAN] {
        let cfg = AdaptiveConfig {
            coverage: p,
            ..AdaptiveConfig::new(1)
        };
        assert!(mc.adaptive(&model, &inputs, &cfg, &|_| {}).is_err(), "{p}");
    }
}

#[test]
fn a_model_without_analytic_sensitivities_gets_central_differences() {
    // y = 3 x1 - 5 x2 with u(x1) = 2, u(x2) = 1: u(y) = sqrt(36 + 25) (GUM 5.1.2).
    let model = FnModel::new(2, 1, |x: &[f64], y: &mut [f64]| {
        y[0] = 3.0 * x[0] - 5.0 * x[1]
    });
    assert!(model.sensitivities(&[0.0, 0.0]).is_none());
    let inputs = InputSet::independent([
        Distribution::Normal { mean: 1.0, sd: 2.0 },
        Distribution::Normal { mean: 2.0, sd: 1.0 },
    ]);
    let r = gum_framework(&model, &inputs, 0.95).unwrap();
    assert!(matches!(r.sensitivity_source, SensitivitySource::Numerical));
    assert!((r.sensitivities[0] - 3.0).abs() < 1e-9 && (r.sensitivities[1] + 5.0).abs() < 1e-9);
    assert!((r.standard_uncertainty[0] - 61f64.sqrt()).abs() < 1e-9);
    assert!((r.estimate[0] - (3.0 - 10.0)).abs() < 1e-12);
}

#[test]
fn the_curvilinear_trapezoids_standard_deviation_of_jcgm_101_6_4_3_3() {
    // a = -1, b = 1, d = 0.3: V = (b - a)^2 / 12 + d^2 / 9 = 1/3 + 0.01 (JCGM 101 6.4.3.3).
    let sd = Distribution::CurvilinearTrapezoid {
        a: -1.0,
        b: 1.0,
        d: 0.3,
    }
    .standard_deviation();
    assert!((sd - (1.0f64 / 3.0 + 0.01).sqrt()).abs() < 1e-15);
}

#[test]
fn correlated_normals_are_sampled_with_their_means_and_covariance() {
    // N((10, -5), [[4, 3], [3, 9]]) (r = 0.5): 40000 draws; the sample means and covariance
    // within five standard errors (se of a covariance ~ sqrt((s11 s22 + s12^2) / n)).
    let set = InputSet {
        entries: vec![InputEntry::Joint(CorrelatedNormals::from_correlation(
            vec![10.0, -5.0],
            &[2.0, 3.0],
            &[1.0, 0.5, 0.5, 1.0],
        ))],
        correlated: vec![],
    };
    let model = FnModel::new(2, 2, |x: &[f64], y: &mut [f64]| y.copy_from_slice(x));
    let n = 40_000u64;
    let s = MonteCarlo {
        seed: 3,
        threads: 1,
    }
    .simulate(&model, &set, 0..n, &|_| {})
    .unwrap();
    let (a, b) = (s.column(0), s.column(1));
    let nf = n as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / nf, b.iter().sum::<f64>() / nf);
    assert!((ma - 10.0).abs() < 5.0 * 2.0 / nf.sqrt(), "{ma}");
    assert!((mb + 5.0).abs() < 5.0 * 3.0 / nf.sqrt(), "{mb}");
    let cov = |p: &[f64], mp: f64, q: &[f64], mq: f64| {
        p.iter()
            .zip(q)
            .map(|(x, y)| (x - mp) * (y - mq))
            .sum::<f64>()
            / (nf - 1.0)
    };
    let se = |v: f64| 5.0 * (v / nf).sqrt();
    assert!((cov(&a, ma, &a, ma) - 4.0).abs() < se(2.0 * 16.0), "var a");
    assert!((cov(&b, mb, &b, mb) - 9.0).abs() < se(2.0 * 81.0), "var b");
    assert!((cov(&a, ma, &b, mb) - 3.0).abs() < se(36.0 + 9.0), "cov");
    // Trials 100..110 of column 1 are the same values as the column.
    assert_eq!(s.column_range(1, 100..110), b[100..110].to_vec());
}

#[test]
fn budget_rows_of_the_second_output_use_its_own_sensitivities() {
    // y1 = x1 + x2, y2 = 2 x1 - 3 x2; u(x1) = 1, u(x2) = 2: the rows of y2 have contributions
    // |2 * 1| = 2 and |-3 * 2| = 6, shares 4/40 and 36/40.
    let model = FnModel::new(2, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = x[0] + x[1];
        y[1] = 2.0 * x[0] - 3.0 * x[1];
    });
    let inputs = InputSet::independent([
        Distribution::Normal { mean: 0.0, sd: 1.0 },
        Distribution::Normal { mean: 0.0, sd: 2.0 },
    ]);
    let guf = gum_framework(&model, &inputs, 0.95).unwrap();
    let names = vec!["a".to_string(), "b".to_string()];
    let units = vec!["mm".to_string(), "mm".to_string()];
    let rows = drillvision_uncertainty::gum::budget_rows(&guf, &inputs, &names, &units, 1);
    assert_eq!(rows.len(), 2);
    assert!((rows[0].sensitivity - 2.0).abs() < 1e-9 && (rows[1].sensitivity + 3.0).abs() < 1e-9);
    assert!((rows[0].contribution - 2.0).abs() < 1e-9 && (rows[1].contribution - 6.0).abs() < 1e-9);
    assert!((rows[0].share - 0.1).abs() < 1e-9 && (rows[1].share - 0.9).abs() < 1e-9);
    let first = drillvision_uncertainty::gum::budget_rows(&guf, &inputs, &names, &units, 0);
    assert!((first[1].contribution - 2.0).abs() < 1e-9);
}

#[test]
fn the_adaptive_procedure_stops_at_two_blocks_for_a_constant_output() {
    // A constant output has u(y) = 0, tolerance 0 and block spreads 0: stable at once.
    let model = FnModel::new(1, 1, |_: &[f64], y: &mut [f64]| y[0] = 2.5);
    let inputs = InputSet::independent([Distribution::Normal { mean: 0.0, sd: 1.0 }]);
    let cfg = AdaptiveConfig {
        block_size: Some(1000),
        max_trials: 100_000,
        ..AdaptiveConfig::new(2)
    };
    let run = MonteCarlo {
        seed: 1,
        threads: 1,
    }
    .adaptive(&model, &inputs, &cfg, &|_| {})
    .unwrap();
    assert!(run.converged);
    assert_eq!(run.blocks, 2);
}

#[test]
fn a_correlation_group_naming_a_slot_beyond_the_inputs_is_ignored_by_the_covariance() {
    let set = InputSet {
        entries: vec![InputEntry::Scalar(Distribution::Normal {
            mean: 0.0,
            sd: 1.0,
        })],
        correlated: vec![NormalGroup {
            slots: vec![0, 1],
            correlation: vec![1.0, 0.5, 0.5, 1.0],
        }],
    };
    assert_eq!(set.covariance(), vec![1.0]);
}

#[test]
fn student_t_against_closed_forms_on_both_sides() {
    use drillvision_uncertainty::special::{student_t_cdf, student_t_quantile};
    // nu = 1 (Cauchy): F(t) = 1/2 + atan(t)/pi; nu = 2: F(t) = 1/2 + t / (2 sqrt(2 + t^2)).
    for t in [-30.0, -3.0, -1.0, -0.2, 0.0, 0.7, 1.0, 4.0, 25.0] {
        let cauchy = 0.5 + f64::atan(t) / std::f64::consts::PI;
        assert!(
            (student_t_cdf(t, 1.0) - cauchy).abs() < 1e-12,
            "nu 1, t {t}"
        );
        let two = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
        assert!((student_t_cdf(t, 2.0) - two).abs() < 1e-12, "nu 2, t {t}");
    }
    // Quantiles below and above 1/2 from the same closed forms: t = tan(pi (p - 1/2)) (nu 1),
    // t = (2p - 1) sqrt(2 / (4 p (1 - p))) (nu 2).
    for p in [0.001, 0.025, 0.3, 0.7, 0.975, 0.999] {
        let cauchy = (std::f64::consts::PI * (p - 0.5)).tan();
        assert!(
            (student_t_quantile(p, 1.0) - cauchy).abs() < 1e-9 * cauchy.abs().max(1.0),
            "nu 1, p {p}"
        );
        let two = (2.0 * p - 1.0) * (2.0 / (4.0 * p * (1.0 - p))).sqrt();
        assert!(
            (student_t_quantile(p, 2.0) - two).abs() < 1e-9 * two.abs().max(1.0),
            "nu 2, p {p}"
        );
    }
}

#[test]
fn central_differences_use_a_step_of_a_thousandth_of_the_uncertainty() {
    // y = x^3 at x = 1 with u = 1: the central difference with h = 1e-3 is 3 + h^2 = 3.000001;
    // a step of the size of u would give 4.
    let model = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0].powi(3));
    let c = drillvision_uncertainty::gum::numerical_sensitivities(&model, &[1.0], &[1.0]);
    assert!((c[0] - 3.000_001).abs() < 1e-9, "{}", c[0]);
}

#[test]
fn a_singular_three_by_three_covariance_has_zero_columns_not_nan() {
    // All ones: V = v v^T with v = (1, 1, 1): L = [[1, 0, 0], [1, 0, 0], [1, 0, 0]].
    let g = CorrelatedNormals {
        mean: vec![0.0; 3],
        covariance: vec![1.0; 9],
    };
    assert_eq!(
        g.cholesky().unwrap(),
        vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    );
}

#[test]
fn a_correlated_group_of_scalar_normals_is_sampled_with_its_correlation() {
    // Slots 0 and 2 (sd 1 and 2, r = -0.6) correlated, slot 1 rectangular, slot 3 a constant
    // normal (sd 0) in the same group: the constant stays exactly its mean.
    let set = InputSet {
        entries: vec![
            InputEntry::Scalar(Distribution::Normal { mean: 1.0, sd: 1.0 }),
            InputEntry::Scalar(Distribution::Rectangular { a: 0.0, b: 1.0 }),
            InputEntry::Scalar(Distribution::Normal {
                mean: -2.0,
                sd: 2.0,
            }),
            InputEntry::Scalar(Distribution::Normal { mean: 7.0, sd: 0.0 }),
        ],
        correlated: vec![NormalGroup {
            slots: vec![0, 2, 3],
            correlation: vec![1.0, -0.6, 0.0, -0.6, 1.0, 0.0, 0.0, 0.0, 1.0],
        }],
    };
    let model = FnModel::new(4, 4, |x: &[f64], y: &mut [f64]| y.copy_from_slice(x));
    let n = 40_000u64;
    let total = std::sync::atomic::AtomicU64::new(0);
    let s = MonteCarlo {
        seed: 9,
        threads: 2,
    }
    .simulate(&model, &set, 0..n, &|t| {
        total.fetch_max(t, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    // The progress callback reaches the number of trials.
    assert_eq!(total.load(std::sync::atomic::Ordering::Relaxed), n);
    let (a, c, d) = (s.column(0), s.column(2), s.column(3));
    assert!(d.iter().all(|v| *v == 7.0));
    let nf = n as f64;
    let (ma, mc) = (a.iter().sum::<f64>() / nf, c.iter().sum::<f64>() / nf);
    assert!((ma - 1.0).abs() < 5.0 / nf.sqrt() && (mc + 2.0).abs() < 10.0 / nf.sqrt());
    let cov = a
        .iter()
        .zip(&c)
        .map(|(x, y)| (x - ma) * (y - mc))
        .sum::<f64>()
        / (nf - 1.0);
    // cov = -0.6 * 1 * 2 = -1.2; se ~ sqrt((1 * 4 + 1.44) / n).
    assert!((cov + 1.2).abs() < 5.0 * (5.44 / nf).sqrt(), "{cov}");
}

#[test]
fn the_adaptive_procedure_stops_at_the_trial_limit_when_not_stable() {
    // Six significant digits of u(y) need far more than 4500 trials: blocks of 1000 stop at
    // four (a fifth would pass the limit), not converged.
    let model = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0]);
    let inputs = InputSet::independent([Distribution::Normal { mean: 0.0, sd: 1.0 }]);
    let cfg = AdaptiveConfig {
        block_size: Some(1000),
        max_trials: 4500,
        coverage: 0.9,
        ..AdaptiveConfig::new(6)
    };
    let run = MonteCarlo {
        seed: 1,
        threads: 1,
    }
    .adaptive(&model, &inputs, &cfg, &|_| {})
    .unwrap();
    assert!(!run.converged);
    assert_eq!(run.blocks, 4);
}

#[test]
fn the_shortest_interval_takes_the_first_of_equally_short_ones() {
    use drillvision_uncertainty::summary::{coverage_interval, IntervalKind};
    // M = 10 equally spaced values, p = 0.5: q = 5, every [y_(r), y_(r+5)] has length 5; the
    // first (r = 1) is [0, 5].
    let v: Vec<f64> = (0..10).map(f64::from).collect();
    let i = coverage_interval(&v, 0.5, IntervalKind::Shortest).unwrap();
    assert_eq!((i.low, i.high), (0.0, 5.0));
}

#[test]
fn a_joint_group_followed_by_a_scalar_fills_the_right_slots() {
    // Slots 0-1: a joint pair; slot 2: a constant normal after it. Its covariance block and
    // its samples are where the input vector says.
    let set = InputSet {
        entries: vec![
            InputEntry::Scalar(Distribution::Normal { mean: 0.0, sd: 3.0 }),
            InputEntry::Joint(CorrelatedNormals::from_correlation(
                vec![1.0, 2.0],
                &[1.0, 2.0],
                &[1.0, 0.25, 0.25, 1.0],
            )),
            InputEntry::Scalar(Distribution::Normal {
                mean: 100.0,
                sd: 0.0,
            }),
        ],
        correlated: vec![],
    };
    let u = set.covariance();
    #[rustfmt::skip]
    let want = [
        9.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 0.5, 0.0,
        0.0, 0.5, 4.0, 0.0,
        0.0, 0.0, 0.0, 0.0,
    ];
    assert_eq!(u, want.to_vec());
    let sampler = set.sampler().unwrap();
    assert!(!sampler.is_empty() && sampler.len() == 4);
    assert!(InputSet::default().sampler().unwrap().is_empty());
    let model = FnModel::new(4, 4, |x: &[f64], y: &mut [f64]| y.copy_from_slice(x));
    let s = MonteCarlo {
        seed: 2,
        threads: 1,
    }
    .simulate(&model, &set, 0..1000, &|_| {})
    .unwrap();
    assert!(s.column(3).iter().all(|v| *v == 100.0));
    let m1 = s.column(1).iter().sum::<f64>() / 1000.0;
    assert!((m1 - 1.0).abs() < 0.2, "{m1}");
}

#[test]
fn the_coverage_ellipse_radius_is_the_pm_th_mahalanobis_distance() {
    // A fixed, skewed sample of 40 pairs; U from it (M - 1), U^-1 by hand, k_p the
    // ceil(0.9 * 40) = 36th smallest distance.
    let x: Vec<f64> = (0..40)
        .map(|i| ((i * 7) % 13) as f64 * 0.1 + 0.01 * i as f64)
        .collect();
    let y: Vec<f64> = (0..40)
        .map(|i| ((i * 5) % 11) as f64 * 0.2 - x[i])
        .collect();
    let s = summarise_xy(&x, &y, 0.9, None).unwrap();
    let (mx, my) = (s.estimate[0], s.estimate[1]);
    let u = s.covariance;
    let det = u[0][0] * u[1][1] - u[0][1] * u[1][0];
    let mut d: Vec<f64> = x
        .iter()
        .zip(&y)
        .map(|(a, b)| {
            let (dx, dy) = (a - mx, b - my);
            ((u[1][1] * dx * dx - 2.0 * u[0][1] * dx * dy + u[0][0] * dy * dy) / det).sqrt()
        })
        .collect();
    d.sort_by(f64::total_cmp);
    assert!(
        (s.ellipse.k_p - d[35]).abs() < 1e-12,
        "{} vs {}",
        s.ellipse.k_p,
        d[35]
    );
}

#[test]
fn budget_shares_are_zero_when_the_output_has_no_uncertainty() {
    let model = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = 2.0 * x[0]);
    let inputs = InputSet::independent([Distribution::Normal { mean: 1.0, sd: 0.0 }]);
    let guf = gum_framework(&model, &inputs, 0.95).unwrap();
    let rows = drillvision_uncertainty::gum::budget_rows(
        &guf,
        &inputs,
        &["a".to_string()],
        &["mm".to_string()],
        0,
    );
    assert_eq!(rows[0].share, 0.0);
}

#[test]
fn the_adaptive_run_keeps_every_blocks_trials() {
    let model = FnModel::new(1, 1, |_: &[f64], y: &mut [f64]| y[0] = 2.5);
    let inputs = InputSet::independent([Distribution::Normal { mean: 0.0, sd: 1.0 }]);
    let cfg = AdaptiveConfig {
        block_size: Some(1000),
        max_trials: 100_000,
        ..AdaptiveConfig::new(2)
    };
    let seen = std::sync::atomic::AtomicU64::new(0);
    let run = MonteCarlo {
        seed: 1,
        threads: 1,
    }
    .adaptive(&model, &inputs, &cfg, &|t| {
        seen.fetch_max(t, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    // Progress counts the trials of every block, up to the total.
    assert_eq!(seen.load(std::sync::atomic::Ordering::Relaxed), 4000);
    // The block is at least J(0.95) = 2000 trials (JCGM 101 7.9.4), whatever is asked.
    assert_eq!(run.block_size, 2000);
    assert_eq!(run.samples.trials() as u64, run.blocks * run.block_size);
    assert_eq!(run.samples.trials(), 4000);
}

#[test]
fn numerical_tolerance_rounds_up_to_one_more_digit_below_one() {
    // 0.0996 with one significant digit: c = 9.96 x 10^-2 rounds to 10 x 10^-2 = 1 x 10^-1,
    // so delta = 0.05 (JCGM 101 7.9.2's rule with the carry).
    assert!((numerical_tolerance(0.0996, 1) - 0.05).abs() < 1e-15);
}

#[test]
fn ln_gamma_on_both_sides_of_one_half() {
    use drillvision_uncertainty::special::ln_gamma;
    // Python's math.lgamma (the C library's): ln Gamma(0.25), ln Gamma(0.1), and
    // ln Gamma(5) = ln 24.
    assert!((ln_gamma(0.25) - 1.288_022_524_698_077_2).abs() < 1e-12);
    assert!((ln_gamma(0.1) - 2.252_712_651_734_205_5).abs() < 1e-12);
    assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
}

#[test]
fn the_t_quantile_of_an_impossible_probability_or_dof_is_nan() {
    use drillvision_uncertainty::special::student_t_quantile;
    for (p, nu) in [
        (1.5, 3.0),
        (-0.1, 3.0),
        (0.0, 3.0),
        (0.5, 0.0),
        (0.7, -1.0),
        (0.7, f64::NAN),
    ] {
        assert!(student_t_quantile(p, nu).is_nan(), "{p} {nu}");
    }
}

#[test]
fn a_coverage_interval_says_how_many_trials_it_needs() {
    use drillvision_uncertainty::summary::{coverage_interval, IntervalKind};
    use drillvision_uncertainty::UncertaintyError;
    let v: Vec<f64> = (0..10).map(f64::from).collect();
    match coverage_interval(&v, 0.95, IntervalKind::Symmetric) {
        // ceil(1 / 0.05) + 1 = 21.
        Err(UncertaintyError::TooFewTrials { needed, .. }) => assert_eq!(needed, 21),
        other => panic!("{other:?}"),
    }
}

#[test]
fn histogram_bins_and_the_fraction_at_most() {
    use drillvision_uncertainty::summary::{fraction_at_most, Histogram};
    // 0..=9 in 5 bins: width 9/5 = 1.8 from 0; two values per bin.
    let v: Vec<f64> = (0..10).map(f64::from).collect();
    let h = Histogram::of(&v, 5);
    assert_eq!((h.low, h.width), (0.0, 1.8));
    assert_eq!(h.counts, vec![2, 2, 2, 2, 2]);
    // All equal: width 1 (a bin of unit width), every value in the first bin.
    let c = Histogram::of(&[3.0; 4], 5);
    assert_eq!((c.width, c.counts[0]), (1.0, 4));
    assert_eq!(fraction_at_most(&[1.0, 2.0, 3.0, 4.0], 2.5), 0.5);
}

#[test]
fn a_curvilinear_trapezoid_may_have_the_largest_d_but_not_more() {
    // d = (b - a) / 2 is the triangle-like limit (JCGM 101 6.4.3): allowed; beyond it refused.
    let ok = Distribution::CurvilinearTrapezoid {
        a: 0.0,
        b: 2.0,
        d: 1.0,
    };
    assert!(ok.validate().is_ok());
    let bad = Distribution::CurvilinearTrapezoid {
        a: 0.0,
        b: 2.0,
        d: 1.0 + 1e-9,
    };
    assert!(bad.validate().is_err());
}

#[test]
fn cholesky_of_a_full_three_by_three_matrix_reproduces_it() {
    // V = [[4, 2, 2], [2, 5, 3], [2, 3, 6]]: L by hand = [[2, 0, 0], [1, 2, 0], [1, 1, 2]].
    let g = CorrelatedNormals {
        mean: vec![0.0; 3],
        covariance: vec![4.0, 2.0, 2.0, 2.0, 5.0, 3.0, 2.0, 3.0, 6.0],
    };
    let l = g.cholesky().unwrap();
    let want = [2.0, 0.0, 0.0, 1.0, 2.0, 0.0, 1.0, 1.0, 2.0];
    for (a, b) in l.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{l:?}");
    }
    // An asymmetry above the rounding slack (1e-12 relative) is refused, one below it is not.
    let mut asym = g.clone();
    asym.covariance[1] = 2.0 + 1e-9;
    assert!(asym.cholesky().is_err());
    let mut round = g.clone();
    round.covariance[1] = 2.0 + 1e-15;
    assert!(round.cholesky().is_ok());
}

#[test]
fn a_joint_group_larger_than_sixteen_is_sampled() {
    // 20 independent unit normals as one joint group (the sampler's heap path).
    let n = 20;
    let mut cov = vec![0.0; n * n];
    for i in 0..n {
        cov[i * n + i] = 1.0;
    }
    let set = InputSet {
        entries: vec![InputEntry::Joint(CorrelatedNormals {
            mean: (0..n).map(|i| i as f64).collect(),
            covariance: cov,
        })],
        correlated: vec![],
    };
    assert!(!set.is_empty() && InputSet::default().is_empty());
    let model = FnModel::new(n, n, |x: &[f64], y: &mut [f64]| y.copy_from_slice(x));
    let s = MonteCarlo {
        seed: 4,
        threads: 1,
    }
    .simulate(&model, &set, 0..2000, &|_| {})
    .unwrap();
    for j in 0..n {
        let m = s.column(j).iter().sum::<f64>() / 2000.0;
        assert!((m - j as f64).abs() < 0.15, "{j}: {m}");
    }
}

#[test]
fn welch_satterthwaite_with_only_normal_inputs_is_infinite() {
    let model = FnModel::new(2, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0] + x[1]);
    let inputs = InputSet::independent([
        Distribution::Normal { mean: 0.0, sd: 1.0 },
        Distribution::Normal { mean: 0.0, sd: 0.0 },
    ]);
    let g = gum_framework(&model, &inputs, 0.95).unwrap();
    assert!(g.effective_dof[0].is_infinite());
    // With no uncertainty at all (u_c = 0): still infinite, not 0/0.
    let none = InputSet::independent([
        Distribution::Normal { mean: 0.0, sd: 0.0 },
        Distribution::Normal { mean: 1.0, sd: 0.0 },
    ]);
    let g = gum_framework(&model, &none, 0.95).unwrap();
    assert!(g.effective_dof[0].is_infinite(), "{}", g.effective_dof[0]);
}

#[test]
fn a_non_finite_output_names_its_trial_and_output() {
    use drillvision_uncertainty::UncertaintyError;
    // Output 1 is infinite when x > 2 (about 2.3 % of the trials): the first such trial is named.
    let model = FnModel::new(1, 2, |x: &[f64], y: &mut [f64]| {
        y[0] = x[0];
        y[1] = if x[0] > 2.0 { f64::INFINITY } else { 0.0 };
    });
    let inputs = InputSet::independent([Distribution::Normal { mean: 0.0, sd: 1.0 }]);
    let mc = MonteCarlo {
        seed: 8,
        threads: 1,
    };
    let s = mc
        .simulate(
            &FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0]),
            &inputs,
            0..5000,
            &|_| {},
        )
        .unwrap();
    let first = s.column(0).iter().position(|v| *v > 2.0).unwrap() as u64;
    match mc.simulate(&model, &inputs, 0..5000, &|_| {}) {
        Err(UncertaintyError::NonFiniteOutput { output, trial }) => {
            assert_eq!((output, trial), (1, first));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_coverage_probability_outside_zero_one_is_refused() {
    use drillvision_uncertainty::summary::{coverage_interval, IntervalKind};
    let v: Vec<f64> = (0..100).map(f64::from).collect();
    for p in [0.0, 1.0, 1.5, -0.5, f64::NAN] {
        assert!(
            coverage_interval(&v, p, IntervalKind::Symmetric).is_err(),
            "{p}"
        );
    }
}

#[test]
fn the_adaptive_history_records_the_trials_of_each_step() {
    let model = FnModel::new(1, 1, |x: &[f64], y: &mut [f64]| y[0] = x[0]);
    let inputs = InputSet::independent([Distribution::Normal { mean: 0.0, sd: 1.0 }]);
    let cfg = AdaptiveConfig {
        block_size: Some(3000),
        max_trials: 60_000,
        ..AdaptiveConfig::new(1)
    };
    let run = MonteCarlo {
        seed: 2,
        threads: 1,
    }
    .adaptive(&model, &inputs, &cfg, &|_| {})
    .unwrap();
    assert!(run.converged);
    for step in &run.history {
        assert_eq!(step.trials, step.blocks * 3000);
    }
}

#[test]
fn the_normal_quantile_outside_zero_one_is_nan() {
    use drillvision_uncertainty::special::normal_quantile;
    for p in [1.5, -0.5, f64::NAN, f64::INFINITY] {
        assert!(normal_quantile(p).is_nan(), "{p}");
    }
    assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
    assert_eq!(normal_quantile(1.0), f64::INFINITY);
}
