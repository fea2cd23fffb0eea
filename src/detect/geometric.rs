//! Robust geometric ellipse fit for the sub-pixel stage.
//!
//! Minimises `sum_i w_i d_i^2` over the centre form `(cu, cv, a, b, angle)`, where `d_i` is
//! the Sampson (first-order orthogonal) distance of point `i` from the ellipse
//! ([`Ellipse::sampson_distance`]) and `w_i` are Tukey biweights recomputed from the
//! residuals (iteratively reweighted least squares). Each weighted problem is solved by
//! Levenberg-Marquardt with a numerical Jacobian. Points farther than `c` robust standard
//! deviations (`c` = [`TUKEY_C`] by default, scale = 1.4826 MAD, floored) get weight zero:
//! burrs and dust on the edge are rejected as outliers instead of pulling the fit.
//!
//! The start is the direct least-squares fit of [`super::conic`] unless one is given.

use super::conic::{fit_ellipse_direct, ConicError};
use super::ellipse::Ellipse;
use nalgebra::{Matrix5, Vector5};

/// Tukey biweight tuning constant (95 % efficiency for Gaussian residuals).
pub const TUKEY_C: f64 = 4.685;

/// The result of a robust fit.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustFit {
    /// The fitted ellipse.
    pub ellipse: Ellipse,
    /// RMS distance (px) of the inliers from the ellipse.
    pub rms_px: f64,
    /// Fraction of points with non-zero final weight.
    pub inlier_fraction: f64,
    /// Per-point inlier flags, in input order.
    pub inliers: Vec<bool>,
}

/// Options of the robust fit.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RobustOptions {
    /// Tukey constant in robust standard deviations.
    pub tukey_c: f64,
    /// Smallest residual scale (px) used for the weights, so that noise-free data are not
    /// trimmed to nothing.
    pub min_scale_px: f64,
    /// IRLS rounds.
    pub rounds: usize,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            tukey_c: TUKEY_C,
            min_scale_px: 0.02,
            rounds: 6,
        }
    }
}

fn params(e: &Ellipse) -> Vector5<f64> {
    Vector5::new(e.cu, e.cv, e.a, e.b, e.angle)
}

fn from_params(p: &Vector5<f64>) -> Option<Ellipse> {
    // Keep the raw axis order during iteration; canonicalise only at the end.
    if !(p.iter().all(|x| x.is_finite()) && p[2] > 0.0 && p[3] > 0.0) {
        return None;
    }
    Some(Ellipse {
        cu: p[0],
        cv: p[1],
        a: p[2],
        b: p[3],
        angle: p[4],
    })
}

/// Weighted Levenberg-Marquardt on the Sampson distances; returns the improved ellipse.
fn lm(points: &[[f64; 2]], w: &[f64], start: Ellipse, iters: usize) -> Ellipse {
    let mut p = params(&start);
    let mut lambda = 1e-3;
    let cost = |e: &Ellipse| -> f64 {
        points
            .iter()
            .zip(w)
            .map(|(q, wi)| wi * e.sampson_distance(*q).powi(2))
            .sum()
    };
    let Some(mut e) = from_params(&p) else {
        return start;
    };
    let mut c = cost(&e);
    let h = [1e-6, 1e-6, 1e-6, 1e-6, 1e-7];
    for _ in 0..iters {
        let mut jtj = Matrix5::<f64>::zeros();
        let mut jtr = Vector5::<f64>::zeros();
        let shifted: Vec<Ellipse> = (0..5)
            .filter_map(|k| {
                let mut q = p;
                q[k] += h[k] * (1.0 + p[k].abs().min(1e3));
                from_params(&q)
            })
            .collect();
        if shifted.len() != 5 {
            break;
        }
        for (q, &wi) in points.iter().zip(w) {
            if wi == 0.0 {
                continue;
            }
            let r = e.sampson_distance(*q);
            let mut j = Vector5::zeros();
            for k in 0..5 {
                let step = h[k] * (1.0 + p[k].abs().min(1e3));
                j[k] = (shifted[k].sampson_distance(*q) - r) / step;
            }
            jtj += wi * j * j.transpose();
            jtr += wi * r * j;
        }
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj;
            for k in 0..5 {
                a[(k, k)] += lambda * (jtj[(k, k)] + 1e-9);
            }
            let Some(delta) = a.lu().solve(&(-jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let q = p + delta;
            if let Some(en) = from_params(&q) {
                let cn = cost(&en);
                if cn <= c {
                    let converged = c - cn <= 1e-14 * c.max(1e-300);
                    p = q;
                    e = en;
                    c = cn;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = !converged;
                    break;
                }
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    e
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m
}

/// Robust geometric fit of an ellipse to the points, starting from `start` (or the direct
/// least-squares fit when `None`).
pub fn fit_ellipse_robust(
    points: &[[f64; 2]],
    start: Option<Ellipse>,
    opts: &RobustOptions,
) -> Result<RobustFit, ConicError> {
    if points.len() < 6 {
        return Err(ConicError::TooFewPoints {
            needed: 6,
            got: points.len(),
        });
    }
    if let Some(index) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(ConicError::NonFinite { index });
    }
    let mut e = match start {
        Some(e) => e,
        None => fit_ellipse_direct(points)?,
    };
    let n = points.len();
    let mut w = vec![1.0; n];
    let mut res: Vec<f64> = Vec::with_capacity(n);
    for round in 0..opts.rounds.max(1) {
        res.clear();
        res.extend(points.iter().map(|q| e.sampson_distance(*q)));
        let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
        let mad = median(&mut abs);
        let scale = (1.4826 * mad).max(opts.min_scale_px);
        let c = opts.tukey_c * scale;
        for (wi, r) in w.iter_mut().zip(&res) {
            let u = r / c;
            *wi = if u.abs() < 1.0 {
                (1.0 - u * u).powi(2)
            } else {
                0.0
            };
        }
        if w.iter().filter(|&&x| x > 0.0).count() < 6 {
            return Err(ConicError::Degenerate);
        }
        e = lm(points, &w, e, if round == 0 { 30 } else { 15 });
    }
    let e = Ellipse::new(e.cu, e.cv, e.a, e.b, e.angle).ok_or(ConicError::NotAnEllipse)?;
    // Final classification with the last scale.
    let res: Vec<f64> = points.iter().map(|q| e.sampson_distance(*q)).collect();
    let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
    let scale = (1.4826 * median(&mut abs)).max(opts.min_scale_px);
    let c = opts.tukey_c * scale;
    let inliers: Vec<bool> = res.iter().map(|r| r.abs() < c).collect();
    let k = inliers.iter().filter(|&&b| b).count();
    if k < 6 {
        return Err(ConicError::Degenerate);
    }
    let rms = (res
        .iter()
        .zip(&inliers)
        .filter(|(_, &i)| i)
        .map(|(r, _)| r * r)
        .sum::<f64>()
        / k as f64)
        .sqrt();
    Ok(RobustFit {
        ellipse: e,
        rms_px: rms,
        inlier_fraction: k as f64 / n as f64,
        inliers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn rejects_a_burr_that_biases_the_direct_fit() {
        let truth = Ellipse::new(600.0, 450.0, 180.0, 170.0, 0.3).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut pts: Vec<[f64; 2]> = (0..1000)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 1000.0;
                let p = truth.point_at(t);
                let n = truth.normal_at(t);
                let d: f64 = rng.random_range(-0.05..0.05);
                [p[0] + d * n[0], p[1] + d * n[1]]
            })
            .collect();
        // A burr: 60 points pushed 4 px inwards.
        for p in pts.iter_mut().take(60) {
            let d = [p[0] - truth.cu, p[1] - truth.cv];
            let r = d[0].hypot(d[1]);
            p[0] -= 4.0 * d[0] / r;
            p[1] -= 4.0 * d[1] / r;
        }
        let direct = fit_ellipse_direct(&pts).unwrap();
        let robust = fit_ellipse_robust(&pts, None, &RobustOptions::default()).unwrap();
        let err = |e: &Ellipse| (e.cu - truth.cu).hypot(e.cv - truth.cv);
        assert!(err(&direct) > 0.1, "direct {}", err(&direct));
        assert!(
            err(&robust.ellipse) < 0.01,
            "robust {}",
            err(&robust.ellipse)
        );
        assert!(robust.inlier_fraction > 0.9 && robust.inlier_fraction < 0.95);
    }
}
