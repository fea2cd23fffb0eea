//! Robust geometric ellipse fit for the sub-pixel stage.
//!
//! Minimises `sum_i w_i d_i^2` over the centre form `(cu, cv, a, b, angle)`, where `d_i` is
//! the Sampson (first-order orthogonal) distance of point `i` from the ellipse
//! ([`Ellipse::sampson_distance`]) and `w_i` are Tukey biweights recomputed from the
//! residuals (iteratively reweighted least squares). Each weighted problem is solved by
//! Levenberg-Marquardt with the analytic Jacobian of the Sampson distance (chain rule through
//! the point's coordinates (x, y) in the ellipse frame; checked against finite differences in
//! the unit tests). Points farther than `c` robust standard
//! deviations (`c` = [`TUKEY_C`] by default, scale = 1.4826 MAD, floored) get weight zero:
//! burrs and dust on the edge are rejected as outliers instead of pulling the fit.
//!
//! The start is the direct least-squares fit of [`super::conic`] unless one is given.

// Index loops are the clearest form of the 5x5 Cholesky and normal-equation updates.
#![allow(clippy::needless_range_loop)]

use super::conic::{fit_ellipse_direct, ConicError};
use super::ellipse::Ellipse;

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
            rounds: 4,
        }
    }
}

/// Parameter vector `(cu, cv, a, b, angle)`.
type P5 = [f64; 5];

fn params(e: &Ellipse) -> P5 {
    [e.cu, e.cv, e.a, e.b, e.angle]
}

/// Solves the symmetric positive definite 5x5 system `a x = b` by Cholesky; `None` when `a`
/// is not positive definite to working precision.
fn solve_spd(a: &[[f64; 5]; 5], b: &P5) -> Option<P5> {
    let mut l = [[0.0f64; 5]; 5];
    for i in 0..5 {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if !(sum > 0.0) {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; 5];
    for i in 0..5 {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0f64; 5];
    for i in (0..5).rev() {
        let mut sum = y[i];
        for k in i + 1..5 {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

fn from_params(p: &P5) -> Option<Ellipse> {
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

/// An ellipse with its trigonometry precomputed, for fast Sampson distances and their
/// analytic gradient with respect to `(cu, cv, a, b, angle)`.
struct Fast {
    cu: f64,
    cv: f64,
    a: f64,
    b: f64,
    s: f64,
    c: f64,
}

impl Fast {
    fn new(e: &Ellipse) -> Self {
        let (s, c) = e.angle.sin_cos();
        Self {
            cu: e.cu,
            cv: e.cv,
            a: e.a,
            b: e.b,
            s,
            c,
        }
    }

    /// Sampson distance `d = f / g` with `f = x^2/a^2 + y^2/b^2 - 1`,
    /// `g = |grad f| = 2 sqrt(x^2/a^4 + y^2/b^4)`, (x, y) the point in the ellipse frame.
    #[inline]
    fn distance(&self, p: [f64; 2]) -> f64 {
        let (du, dv) = (p[0] - self.cu, p[1] - self.cv);
        let x = self.c * du + self.s * dv;
        let y = -self.s * du + self.c * dv;
        let (a2, b2) = (self.a * self.a, self.b * self.b);
        let f = x * x / a2 + y * y / b2 - 1.0;
        let h = x * x / (a2 * a2) + y * y / (b2 * b2);
        if h > 0.0 {
            f / (2.0 * h.sqrt())
        } else {
            -self.b
        }
    }

    /// Distance and its gradient (chain rule through x, y; see the module docs).
    #[inline]
    fn distance_grad(&self, p: [f64; 2]) -> (f64, P5) {
        let (du, dv) = (p[0] - self.cu, p[1] - self.cv);
        let (s, c) = (self.s, self.c);
        let x = c * du + s * dv;
        let y = -s * du + c * dv;
        let (a, b) = (self.a, self.b);
        let (a2, b2) = (a * a, b * b);
        let (a4, b4) = (a2 * a2, b2 * b2);
        let f = x * x / a2 + y * y / b2 - 1.0;
        let h = x * x / a4 + y * y / b4;
        if !(h > 0.0) {
            return (-b, [0.0; 5]);
        }
        let rh = h.sqrt();
        let g = 2.0 * rh;
        let (fx, fy) = (2.0 * x / a2, 2.0 * y / b2);
        let (gx, gy) = (2.0 * x / (a4 * rh), 2.0 * y / (b4 * rh));
        let fa = -2.0 * x * x / (a2 * a);
        let fb = -2.0 * y * y / (b2 * b);
        let ga = -4.0 * x * x / (a4 * a * rh);
        let gb = -4.0 * y * y / (b4 * b * rh);
        // d(x, y)/d(cu), d(cv), d(angle).
        let dxy = [(-c, s), (-s, -c), (y, -x)];
        let dd = |df: f64, dg: f64| (df * g - f * dg) / (g * g);
        let mut j = [0.0f64; 5];
        for (k, &(xp, yp)) in [0usize, 1, 4].iter().zip(dxy.iter()) {
            j[*k] = dd(fx * xp + fy * yp, gx * xp + gy * yp);
        }
        j[2] = dd(fa, ga);
        j[3] = dd(fb, gb);
        (f / g, j)
    }
}

/// Weighted Levenberg-Marquardt on the Sampson distances; returns the improved ellipse.
fn lm(points: &[[f64; 2]], w: &[f64], start: Ellipse, iters: usize) -> Ellipse {
    let mut p = params(&start);
    let mut lambda = 1e-3;
    let cost = |e: &Ellipse| -> f64 {
        let fe = Fast::new(e);
        points
            .iter()
            .zip(w)
            .filter(|(_, &wi)| wi > 0.0)
            .map(|(q, wi)| wi * fe.distance(*q).powi(2))
            .sum()
    };
    let Some(mut e) = from_params(&p) else {
        return start;
    };
    let mut c = cost(&e);
    for _ in 0..iters {
        let fe = Fast::new(&e);
        let mut jtj = [[0.0f64; 5]; 5];
        let mut jtr = [0.0f64; 5];
        for (q, &wi) in points.iter().zip(w) {
            if wi == 0.0 {
                continue;
            }
            let (r, j) = fe.distance_grad(*q);
            for k in 0..5 {
                for l in 0..=k {
                    jtj[k][l] += wi * j[k] * j[l];
                }
                jtr[k] -= wi * r * j[k];
            }
        }
        for k in 0..5 {
            for l in k + 1..5 {
                jtj[k][l] = jtj[l][k];
            }
        }
        let mut improved = false;
        // Marquardt damping with a floor relative to the largest diagonal entry, so that a
        // direction the data do not determine (the angle of a near-circle) stays damped.
        let dmax = (0..5).map(|k| jtj[k][k]).fold(0.0, f64::max);
        for _ in 0..12 {
            let mut a = jtj;
            for k in 0..5 {
                a[k][k] += lambda * jtj[k][k].max(1e-9 * dmax) + 1e-12 * dmax;
            }
            let Some(delta) = solve_spd(&a, &jtr) else {
                lambda *= 10.0;
                continue;
            };
            // Trust region: the start is within a few px of the answer; a larger step is a
            // wild Gauss-Newton step towards a degenerate conic, never the solution.
            let scale = p[2].min(p[3]);
            if delta[0].hypot(delta[1]) > 0.1 * scale
                || delta[2].abs() > 0.1 * scale
                || delta[3].abs() > 0.1 * scale
                || delta[4].abs() > 0.5
            {
                lambda *= 10.0;
                continue;
            }
            let q: P5 = std::array::from_fn(|k| p[k] + delta[k]);
            if let Some(en) = from_params(&q) {
                let cn = cost(&en);
                if cn <= c {
                    let small =
                        delta.iter().take(4).all(|d| d.abs() < 1e-7) && delta[4].abs() < 1e-9;
                    p = q;
                    e = en;
                    c = cn;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = !small;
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
        let fe = Fast::new(&e);
        res.extend(points.iter().map(|q| fe.distance(*q)));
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
        e = lm(points, &w, e, if round == 0 { 20 } else { 8 });
    }
    let e = Ellipse::new(e.cu, e.cv, e.a, e.b, e.angle).ok_or(ConicError::NotAnEllipse)?;
    // Final classification with the last scale.
    let fe = Fast::new(&e);
    let res: Vec<f64> = points.iter().map(|q| fe.distance(*q)).collect();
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

    #[test]
    fn analytic_gradient_matches_finite_differences() {
        let e = Ellipse::new(100.0, 80.0, 40.0, 25.0, 0.6).unwrap();
        for q in [[150.0, 90.0], [70.0, 60.0], [100.0, 120.0], [131.0, 101.0]] {
            let (_, j) = Fast::new(&e).distance_grad(q);
            let p0 = params(&e);
            for k in 0..5 {
                let h = 1e-6;
                let (mut pp, mut pm) = (p0, p0);
                pp[k] += h;
                pm[k] -= h;
                let dp = Fast::new(&from_params(&pp).unwrap()).distance(q);
                let dm = Fast::new(&from_params(&pm).unwrap()).distance(q);
                let num = (dp - dm) / (2.0 * h);
                assert!(
                    (num - j[k]).abs() < 1e-6 * (1.0 + num.abs()),
                    "{k}: {num} vs {}",
                    j[k]
                );
            }
        }
    }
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
