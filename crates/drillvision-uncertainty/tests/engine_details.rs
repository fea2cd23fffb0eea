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
