//! Conformity assessment of the drilled-hole position (JCGM 106:2012) against a true-position
//! tolerance zone (a circle of radius R about the nominal position): the probability of
//! conformity from the Monte Carlo values and from the GUF normal approximation, and the
//! acceptance limit (guard band) of an inspection measurement for a chosen specific consumer's
//! risk (spec/budget-evidence.md, "Conformity").

use super::special::normal_cdf;
use serde::{Deserialize, Serialize};

/// The specific consumer's risk the report uses unless told otherwise (5 %).
pub const DEFAULT_CONSUMER_RISK: f64 = 0.05;

/// P(|X| > r) for X ~ N(mean, cov) in the plane: the probability of lying outside the circle of
/// radius `r` about the origin. Computed directly (not as 1 - P(inside)), so that small
/// probabilities keep their relative accuracy (that of `normal_cdf`, about 1e-7).
///
/// Method: conditioning on x, y | x is normal, so the probability of leaving the circle at a
/// given x is a sum of two normal tail areas; the outer integral over x = r sin t is a smooth
/// integrand in t (composite Simpson, 16 intervals per sd of x, 200 to 4000, over mean ± 40 sd of x, beyond which the
/// normal density underflows), plus the exact
/// mass of |x| > r.
//= spec/budget-evidence.md#conformity
//# The probability of lying outside the circle under a bivariate normal MUST be computed
//# directly, not as one minus the probability inside, so that a small probability of
//# nonconformity keeps its relative accuracy.
pub fn outside_circle(mean: [f64; 2], cov: [[f64; 2]; 2], r: f64) -> f64 {
    let (mut m, mut c) = (mean, cov);
    // Condition on the coordinate with the larger variance (the other may be degenerate).
    if c[0][0] < c[1][1] {
        m = [m[1], m[0]];
        c = [[c[1][1], c[1][0]], [c[0][1], c[0][0]]];
    }
    let sx = c[0][0].max(0.0).sqrt();
    if r <= 0.0 {
        return 1.0;
    }
    if sx == 0.0 {
        return if m[0].hypot(m[1]) <= r { 0.0 } else { 1.0 };
    }
    let beta = c[0][1] / c[0][0];
    let s_cond = (c[1][1] - beta * c[0][1]).max(0.0).sqrt().max(1e-300);
    // |x| > r: outside whatever y.
    let mut q = normal_cdf((-r - m[0]) / sx) + normal_cdf((m[0] - r) / sx);
    let lo = ((m[0] - 40.0 * sx) / r).clamp(-1.0, 1.0).asin();
    let hi = ((m[0] + 40.0 * sx) / r).clamp(-1.0, 1.0).asin();
    if hi > lo {
        // About 16 intervals per standard deviation of x (in t), at least 200, at most 4000.
        let per_sd = (hi - lo) / (sx / r);
        let n = ((16.0 * per_sd).ceil() as usize).clamp(200, 4000) & !1;
        let dt = (hi - lo) / n as f64;
        let f = |t: f64| {
            let x = r * t.sin();
            let h = r * t.cos();
            let my = m[1] + beta * (x - m[0]);
            let z = (x - m[0]) / sx;
            let dens = (-0.5 * z * z).exp() / (sx * (2.0 * std::f64::consts::PI).sqrt());
            // P(y > h | x) + P(y < -h | x)
            let miss = normal_cdf((my - h) / s_cond) + normal_cdf((-h - my) / s_cond);
            dens * miss * h
        };
        let mut acc = f(lo) + f(hi);
        for k in 1..n {
            acc += if k % 2 == 1 { 4.0 } else { 2.0 } * f(lo + dt * k as f64);
        }
        q += acc * dt / 3.0;
    }
    q.clamp(0.0, 1.0)
}

/// The acceptance radius A of an inspection measurement whose error is N(0, `cov`): a hole
/// measured at a distance a <= A from the nominal position, in any direction, has a specific
/// consumer's risk (the probability that its true position is outside the circle of radius
/// `r`) of at most `risk`. Searched over 72 directions (the covariance makes the risk depend
/// on the direction; the smallest limit is kept) by bisection to 1e-9 r. `None` when even a
/// hole measured exactly at the nominal position has a risk above `risk`.
//= spec/budget-evidence.md#conformity
//# The acceptance radius MUST be the largest distance of a measured hole from its nominal
//# position at which, in every direction, the probability that the true position lies outside
//# the tolerance zone is at most the chosen specific consumer's risk.
pub fn acceptance_radius(cov: [[f64; 2]; 2], r: f64, risk: f64) -> Option<f64> {
    let risk_at = |a: f64, th: f64| outside_circle([a * th.cos(), a * th.sin()], cov, r);
    if risk_at(0.0, 0.0) > risk {
        return None;
    }
    let mut best = r;
    // An isotropic covariance needs one direction.
    let isotropic = cov[0][1] == 0.0 && cov[0][0] == cov[1][1];
    for k in 0..if isotropic { 1 } else { 72 } {
        // Directions over a half turn suffice: the risk is even in the direction.
        let th = std::f64::consts::PI * k as f64 / 72.0;
        let (mut lo, mut hi) = (0.0, r + 40.0 * (cov[0][0] + cov[1][1]).sqrt());
        if risk_at(hi, th) <= risk {
            continue;
        }
        while hi - lo > 1e-9 * r {
            let mid = 0.5 * (lo + hi);
            if risk_at(mid, th) <= risk {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        best = best.min(lo);
    }
    Some(best)
}

/// The conformity assessment of one calibration method's hole error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Conformity {
    /// R, the true-position tolerance radius (mm).
    pub tolerance_radius_mm: f64,
    /// M, the Monte Carlo trials the fractions are taken over.
    pub trials: usize,
    /// p_c from the Monte Carlo values: the fraction of trials with |e| <= R.
    pub probability_mc: f64,
    /// The standard error of that fraction, sqrt(p (1 - p) / M).
    pub probability_mc_standard_error: f64,
    /// 1 - p_c from the Monte Carlo values (the fraction of trials outside).
    pub nonconformity_mc: f64,
    /// p_c from the GUF: the bivariate normal with the GUF estimate and covariance of (e_x, e_y).
    pub probability_guf: f64,
    /// 1 - p_c from the GUF (computed directly, accurate for small values).
    pub nonconformity_guf: f64,
    /// The specific consumer's risk chosen for the decision and the acceptance limit.
    pub consumer_risk: f64,
    /// The decision rule: the hole position conforms when 1 - p_c (Monte Carlo) <= the risk.
    pub conforms: bool,
    /// The inspection measurement's standard uncertainties per axis (mm): the covariance of
    /// the verification outputs minus the hole error (the tracker's part of the budget).
    pub inspection_u_mm: [f64; 2],
    /// The acceptance radius for a measured hole (mm), `None` if no measured value can be
    /// accepted at that risk.
    pub acceptance_radius_mm: Option<f64>,
    /// R - A, the guard band (mm).
    pub guard_band_mm: Option<f64>,
}

/// The conformity assessment from the Monte Carlo hole errors (`x`, `y`), the GUF estimate
/// and covariance of the hole error, the covariance of the inspection measurement's error,
/// the tolerance radius and the chosen specific consumer's risk.
//= spec/budget-evidence.md#conformity
//# For each calibration method the report MUST give the probability of conformity with the
//# true-position tolerance both from the Monte Carlo values and from the bivariate normal of
//# the GUF estimate and covariance, and the acceptance radius of an inspection measurement for
//# the chosen specific consumer's risk.
pub fn assess(
    x: &[f64],
    y: &[f64],
    guf_mean: [f64; 2],
    guf_cov: [[f64; 2]; 2],
    inspection_cov: [[f64; 2]; 2],
    r: f64,
    risk: f64,
) -> Conformity {
    let m = x.len().min(y.len());
    let outside = x.iter().zip(y).filter(|(a, b)| a.hypot(**b) > r).count();
    let q_mc = if m == 0 {
        0.0
    } else {
        outside as f64 / m as f64
    };
    let p_mc = 1.0 - q_mc;
    let q_guf = outside_circle(guf_mean, guf_cov, r);
    let a = acceptance_radius(inspection_cov, r, risk);
    Conformity {
        trials: m,
        tolerance_radius_mm: r,
        probability_mc: p_mc,
        probability_mc_standard_error: if m == 0 {
            0.0
        } else {
            (p_mc * q_mc / m as f64).sqrt()
        },
        nonconformity_mc: q_mc,
        probability_guf: 1.0 - q_guf,
        nonconformity_guf: q_guf,
        consumer_risk: risk,
        conforms: q_mc <= risk,
        inspection_u_mm: [
            inspection_cov[0][0].max(0.0).sqrt(),
            inspection_cov[1][1].max(0.0).sqrt(),
        ],
        acceptance_radius_mm: a,
        guard_band_mm: a.map(|a| r - a),
    }
}

/// The 2x2 block `(i, j)` of a row-major `n x n` covariance: `[[U_ii, U_ij], [U_ji, U_jj]]`
/// with the outputs `i0, i0+1` against `j0, j0+1`.
fn block(u: &[f64], n: usize, i0: usize, j0: usize) -> [[f64; 2]; 2] {
    [
        [u[i0 * n + j0], u[i0 * n + j0 + 1]],
        [u[(i0 + 1) * n + j0], u[(i0 + 1) * n + j0 + 1]],
    ]
}

/// From the GUF's 4x4 output covariance (e_x, e_y, v_x, v_y): the covariance of (e_x, e_y)
/// and that of the inspection error v - e.
pub fn covariances_from_guf(u: &[f64]) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
    let ee = block(u, 4, 0, 0);
    let vv = block(u, 4, 2, 2);
    let ev = block(u, 4, 0, 2);
    let ve = block(u, 4, 2, 0);
    let mut d = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            d[i][j] = vv[i][j] - ev[i][j] - ve[i][j] + ee[i][j];
        }
    }
    (ee, d)
}

impl Conformity {
    /// 1 - p_c from the Monte Carlo values as text: the fraction with its standard error, or,
    /// when no trial fell outside, the 95 % upper bound 3/M (the "rule of three").
    pub fn mc_nonconformity_text(&self) -> String {
        if self.nonconformity_mc == 0.0 {
            format!(
                "0 of {} trials outside (1 - p_c < {:.1e}, 95 % upper bound 3/M)",
                self.trials,
                3.0 / self.trials.max(1) as f64
            )
        } else {
            format!(
                "1 - p_c = {:.3e} (standard error {:.1e})",
                self.nonconformity_mc, self.probability_mc_standard_error
            )
        }
    }

    /// The same assessment for another specific consumer's risk (the probabilities do not
    /// change; the decision and the acceptance limit do).
    pub fn with_risk(&self, risk: f64, inspection_cov: [[f64; 2]; 2]) -> Self {
        let a = acceptance_radius(inspection_cov, self.tolerance_radius_mm, risk);
        Self {
            consumer_risk: risk,
            conforms: self.nonconformity_mc <= risk,
            acceptance_radius_mm: a,
            guard_band_mm: a.map(|a| self.tolerance_radius_mm - a),
            ..self.clone()
        }
    }
}
