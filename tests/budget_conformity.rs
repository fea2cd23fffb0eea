//! Conformity assessment (spec/budget-evidence.md, "Conformity"), checked against closed forms
//! computed independently of the code: the Rayleigh distribution, a degenerate normal, the
//! noncentral chi-square with 2 degrees of freedom as a Poisson mixture of central ones.

use drillvision::uncertainty::conformity::{acceptance_radius, assess, outside_circle};
use drillvision::uncertainty::special::normal_cdf;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// P(|X| > r) for X ~ N((d, 0), s² I): 1 - F of the noncentral χ²₂ with noncentrality
/// λ = d²/s² at r²/s², as the Poisson(λ/2) mixture of central χ² with 2 + 2j degrees of
/// freedom, each F(x; 2m) = 1 - e^(-x/2) Σ_{i<m} (x/2)^i / i! (Johnson, Kotz, Balakrishnan,
/// Continuous Univariate Distributions 2, ch. 29).
fn rice_outside(d: f64, s: f64, r: f64) -> f64 {
    let half_l = d * d / (2.0 * s * s);
    let half_x = r * r / (2.0 * s * s);
    // Poisson weights in log space (e^(-λ/2) underflows for large λ); the χ² upper tails
    // accumulate one term per j.
    let mut total = 0.0;
    let mut term = (-half_x).exp();
    let mut tail = 0.0;
    let mut ln_fact = 0.0;
    for j in 0..20_000u32 {
        if j > 0 {
            term *= half_x / j as f64;
            ln_fact += (j as f64).ln();
        }
        tail += term;
        let ln_p = -half_l
            + if half_l > 0.0 {
                j as f64 * half_l.ln()
            } else if j == 0 {
                0.0
            } else {
                f64::NEG_INFINITY
            }
            - ln_fact;
        total += ln_p.exp() * tail.min(1.0);
    }
    total
}

#[test]
fn rayleigh_and_degenerate_cases() {
    //= spec/budget-evidence.md#conformity
    //= type=test
    //# The probability of lying outside the circle under a bivariate normal MUST be computed
    //# directly, not as one minus the probability inside, so that a small probability of
    //# nonconformity keeps its relative accuracy.
    // Isotropic zero-mean: |X| is Rayleigh, P(|X| > R) = exp(-R²/2σ²).
    for s in [0.25, 0.1, 0.05, 0.04] {
        let want = (-0.25f64 / (2.0 * s * s)).exp();
        let got = outside_circle([0.0, 0.0], [[s * s, 0.0], [0.0, s * s]], 0.5);
        assert!(
            ((got - want) / want).abs() < 2e-6,
            "sigma {s}: {got:e} vs {want:e}"
        );
    }
    // At sigma = 0.04 the probability outside is 1e-34: 1 - P(inside) would give 0.
    let tiny = outside_circle([0.0, 0.0], [[0.0016, 0.0], [0.0, 0.0016]], 0.5);
    assert!(tiny > 1e-35 && tiny < 1e-33, "{tiny:e}");
    // y degenerate: P(|x| > R) = 2 Φ(-R/σx); Φ(-1.5) = 0.0668072 (standard normal tables).
    let got = outside_circle([0.0, 0.0], [[0.04, 0.0], [0.0, 0.0]], 0.3);
    assert!((got - 2.0 * 0.0668072).abs() < 2e-6, "{got}");
    // The same with the roles exchanged and a nonzero mean along the degenerate axis.
    let got = outside_circle([0.0, 0.1], [[0.0, 0.0], [0.0, 0.04]], 0.5);
    let want = normal_cdf((-0.5 - 0.1) / 0.2) + normal_cdf((0.1 - 0.5) / 0.2);
    assert!((got - want).abs() < 2e-6, "{got} vs {want}");
}

#[test]
fn off_centre_and_correlated_cases() {
    // Noncentral: mean (0.3, 0) rotated to 40 degrees, σ = 0.15, R = 0.5.
    let (c, s) = (40f64.to_radians().cos(), 40f64.to_radians().sin());
    let want = rice_outside(0.3, 0.15, 0.5);
    let got = outside_circle([0.3 * c, 0.3 * s], [[0.0225, 0.0], [0.0, 0.0225]], 0.5);
    assert!(
        (got - want).abs() < 1e-6 * want.max(1e-3),
        "{got} vs {want}"
    );
    // Correlated anisotropic: against 400000 seeded normal draws (standard error < 7e-4).
    let cov = [[0.04, 0.018], [0.018, 0.0225]];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let (l11, l21) = (0.2, 0.018 / 0.2);
    let l22 = (0.0225f64 - l21 * l21).sqrt();
    let n = 400_000;
    let mut out = 0usize;
    for _ in 0..n {
        let (a, b): (f64, f64) = (n01.sample(&mut rng), n01.sample(&mut rng));
        let (x, y) = (0.05 + l11 * a, -0.02 + l21 * a + l22 * b);
        if x.hypot(y) > 0.3 {
            out += 1;
        }
    }
    let q = out as f64 / n as f64;
    let se = (q * (1.0 - q) / n as f64).sqrt();
    let got = outside_circle([0.05, -0.02], cov, 0.3);
    assert!((got - q).abs() < 4.0 * se, "{got} vs MC {q} ± {se}");
}

#[test]
fn acceptance_radius_meets_the_risk() {
    //= spec/budget-evidence.md#conformity
    //= type=test
    //# The acceptance radius MUST be the largest distance of a measured hole from its nominal
    //# position at which, in every direction, the probability that the true position lies outside
    //# the tolerance zone is at most the chosen specific consumer's risk.
    let s = 0.015;
    let cov = [[s * s, 0.0], [0.0, s * s]];
    let a = acceptance_radius(cov, 0.5, 0.05).unwrap();
    // The risk at A is the chosen one (isotropic: any direction), computed independently.
    let risk = rice_outside(a, s, 0.5);
    assert!((risk - 0.05).abs() < 1e-5, "risk at A = {risk}");
    // Near the one-sided normal guard band R - z_0.95 σ (z = 1.6449): the circle's curvature
    // moves it by less than 1e-3 mm here.
    assert!((a - (0.5 - 1.6449 * s)).abs() < 1e-3, "{a}");
    // Anisotropic: the limit is set by the larger standard deviation's direction.
    let aniso = acceptance_radius([[0.03f64.powi(2), 0.0], [0.0, s * s]], 0.5, 0.05).unwrap();
    // Its risk lies between the half plane's (x > R alone) and the isotropic 0.03 mm normal's
    // (more spread across): so A between their limits, R - 1.6449 (0.03) and the isotropic A.
    let iso = acceptance_radius([[0.0009, 0.0], [0.0, 0.0009]], 0.5, 0.05).unwrap();
    assert!((rice_outside(iso, 0.03, 0.5) - 0.05).abs() < 1e-5);
    assert!(
        iso <= aniso && aniso <= 0.5 - 1.6449 * 0.03,
        "{iso} {aniso}"
    );
    assert!(aniso < a);
    // No acceptance possible: σ = 1 mm, even a hole measured on nominal is outside with
    // probability exp(-0.125) = 0.88.
    assert_eq!(acceptance_radius([[1.0, 0.0], [0.0, 1.0]], 0.5, 0.05), None);
}

#[test]
fn assessment_from_samples_and_the_guf() {
    //= spec/budget-evidence.md#conformity
    //= type=test
    //# For each calibration method the report MUST give the probability of conformity with the
    //# true-position tolerance both from the Monte Carlo values and from the bivariate normal of
    //# the GUF estimate and covariance, and the acceptance radius of an inspection measurement for
    //# the chosen specific consumer's risk.
    let s = 0.25;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let n01 = Normal::new(0.0, s).unwrap();
    let n = 200_000;
    let x: Vec<f64> = (0..n).map(|_| n01.sample(&mut rng)).collect();
    let y: Vec<f64> = (0..n).map(|_| n01.sample(&mut rng)).collect();
    let cov = [[s * s, 0.0], [0.0, s * s]];
    let tracker = [[0.015f64.powi(2), 0.0], [0.0, 0.015f64.powi(2)]];
    let c = assess(&x, &y, [0.0, 0.0], cov, tracker, 0.5, 0.05);
    // Rayleigh: p_c = 1 - exp(-2) = 0.864665.
    let want = 1.0 - (-2.0f64).exp();
    assert!(
        (c.probability_guf - want).abs() < 1e-6,
        "{}",
        c.probability_guf
    );
    assert!((c.probability_mc - want).abs() < 4.0 * c.probability_mc_standard_error);
    assert!(
        (c.probability_mc_standard_error - (want * (1.0 - want) / n as f64).sqrt()).abs() < 1e-5
    );
    assert!(!c.conforms, "1 - p_c = 0.135 > 0.05");
    let a = c.acceptance_radius_mm.unwrap();
    assert!((c.guard_band_mm.unwrap() - (0.5 - a)).abs() < 1e-15);
    // A larger risk accepts the same sample.
    let c2 = c.with_risk(0.2, tracker);
    assert!(c2.conforms && c2.acceptance_radius_mm.unwrap() > a);
}

#[test]
fn the_shipped_budget_is_assessed() {
    use drillvision::uncertainty::montecarlo::MonteCarlo;
    use drillvision::uncertainty::report::{evaluate, set_consumer_risk, text_report, Trials};
    use drillvision::uncertainty::vision::Budget;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/budgets/paper.toml");
    let (b, bytes) = Budget::load(path).unwrap();
    let mut e = evaluate(
        &b,
        path,
        &bytes,
        &Trials::Fixed(10_000),
        &MonteCarlo::new(1),
        &|_| {},
    )
    .unwrap();
    let c = &e.primary.conformity;
    // The inspection is the verification: tracker_x, tracker_y of 0.015 mm and the target
    // geometry target_height_tilt_x, _y, rectangular +-0.04 mm (data/budgets/paper.toml).
    let inspection = (0.015f64.powi(2) + 0.04f64.powi(2) / 3.0).sqrt();
    assert!(
        (c.inspection_u_mm[0] - inspection).abs() < 1e-9
            && (c.inspection_u_mm[1] - inspection).abs() < 1e-9
    );
    assert!(c.conforms && c.tolerance_radius_mm == 0.5);
    // GUF: u_c = 0.0714 / 0.0575 mm (README): 1 - p_c is far below 1e-6.
    assert!(c.nonconformity_guf < 1e-6 && c.nonconformity_guf > 0.0);
    // The figures README.md quotes: the GUF's 1 - p_c of both methods, and the inspection's
    // acceptance radius at the default 5 % risk (R - 1.645 x 0.0275 mm plus the curvature).
    assert!(
        (c.nonconformity_guf / 4.24e-12 - 1.0).abs() < 0.005,
        "{:e}",
        c.nonconformity_guf
    );
    let alt = &e.alternative.conformity;
    assert!(
        (alt.nonconformity_guf / 0.125 - 1.0).abs() < 0.004,
        "{:e}",
        alt.nonconformity_guf
    );
    let a = c.acceptance_radius_mm.unwrap();
    assert!((a - 0.4539).abs() < 5e-5, "{a}");
    set_consumer_risk(&mut e, 0.0228);
    let t = text_report(&e);
    assert!(
        t.contains("specific consumer's risk of 0.0228: CONFORMS"),
        "{t}"
    );
    assert!(t.contains("conformity (JCGM 106)"));
}
