//! The special functions behind coverage factors and Welch-Satterthwaite intervals, against
//! published values (found weakly tested by mutation testing, spec/mutants.md). References:
//! the standard normal quantiles and erfc as tabulated by NIST DLMF 7 / Abramowitz & Stegun
//! 26.2 (to 16 digits as computed by mpmath), Student's t quantiles of JCGM 100 Table G.2
//! (printed to 3 decimals; to 12 digits from mpmath's `student_t` inverse).

use drillvision_uncertainty::special::{
    normal_cdf, normal_quantile, student_t_cdf, student_t_quantile,
};

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

#[test]
fn normal_quantile_in_the_centre_and_both_tails() {
    // Centre (|p - 0.5| <= 0.425), the near tail and the far tail of AS 241.
    for (p, z) in [
        (0.5, 0.0),
        (0.6, 0.253_347_103_135_799_7),
        (0.975, 1.959_963_984_540_054),
        (0.025, -1.959_963_984_540_054),
        (0.999, 3.090_232_306_167_813_5),
        (1e-10, -6.361_340_902_404_056),
        (1e-6, -4.753_424_308_822_899),
        // The far tail (p < exp(-25)): the root of erfc(-z / sqrt 2) / 2 = p by bisection on
        // the C library's erfc (Python's math.erfc, 200 halvings).
        (1e-12, -7.034_483_825_301_132),
        (1e-20, -9.262_340_089_798_407),
        (1e-50, -14.933_337_534_788_489),
    ] {
        let got = normal_quantile(p);
        assert!(
            close(got, z, 1e-12) || (z == 0.0 && got == 0.0),
            "p = {p}: {got} vs {z}"
        );
    }
}

/// `normal_cdf` goes through a Chebyshev fit of erfc (Numerical Recipes' `erfcc`), relative
/// error below 1.2e-7: checked at that accuracy, and no better (its doc said 1e-14 until this
/// test).
#[test]
fn normal_cdf_through_erfc() {
    // Phi(x) = erfc(-x / sqrt 2) / 2.
    for (x, phi) in [
        (0.0, 0.5),
        (1.0, 0.841_344_746_068_542_9),
        (-3.0, 0.001_349_898_031_630_094_6),
        (-6.0, 9.865_876_450_376_98e-10),
        (2.5, 0.993_790_334_674_223_8),
    ] {
        let got = normal_cdf(x);
        assert!(close(got, phi, 1.2e-7), "x = {x}: {got} vs {phi}");
    }
}

#[test]
fn student_t_quantiles_of_the_gum_table() {
    for (nu, t) in [
        (1.0, 12.706_204_736_174_707),
        (3.0, 3.182_446_305_284_263),
        (10.0, 2.228_138_851_986_274),
        (50.0, 2.008_559_112_100_761),
    ] {
        let got = student_t_quantile(0.975, nu);
        assert!(close(got, t, 1e-9), "nu = {nu}: {got} vs {t}");
        assert!(close(student_t_cdf(t, nu), 0.975, 1e-12), "nu = {nu}");
    }
}
