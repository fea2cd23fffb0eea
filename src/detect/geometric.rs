//! Robust geometric ellipse fit for the sub-pixel stage.
//!
//! Minimises `sum_i w_i d_i^2` over the centre form `(cu, cv, a, b, angle)`, where `d_i` is
//! the Sampson (first-order orthogonal) distance of point `i` from the ellipse
//! ([`Ellipse::sampson_distance`]) and `w_i` are Tukey biweights recomputed from the
//! residuals (iteratively reweighted least squares). Each weighted problem is solved by
//! Levenberg-Marquardt with the analytic Jacobian of the Sampson distance (chain rule through
//! the point's coordinates (x, y) in the ellipse frame; checked against finite differences in
//! the unit tests), until every parameter step is below [`CONVERGED_STEP_PX`] (1e-5 px, the
//! angle step measured at the end of the major axis) or a step that small no longer lowers
//! the cost. Each evaluation computes the residuals and Jacobian of all points once (stored
//! as columns, so the loops vectorise); it serves the acceptance test of a step, the next
//! normal equations and the next round's weights. Points farther than `c` robust standard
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
    /// Covariance of the centre `(cu, cv)` (px^2): the centre block of
    /// `s^2 (J^T J)^-1` over the inliers at the result, `s^2` the sum of their squared
    /// distances over their number less 5 (the points taken as independent).
    pub center_cov_px2: [[f64; 2]; 2],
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

#[inline(always)]
fn params(e: &Ellipse) -> P5 {
    [e.cu, e.cv, e.a, e.b, e.angle]
}

/// Solves the symmetric positive definite 5x5 system `a x = b` by Cholesky; `None` when `a`
/// is not positive definite to working precision.
#[inline(always)]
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

#[inline(always)]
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

/// An ellipse with its trigonometry and axis powers precomputed, for fast Sampson distances
/// and their analytic gradient with respect to `(cu, cv, a, b, angle)`.
struct Fast {
    cu: f64,
    cv: f64,
    b: f64,
    s: f64,
    c: f64,
    /// `1/a^2, 1/b^2, 1/a^4, 1/b^4, 1/a^3, 1/b^3`.
    ia2: f64,
    ib2: f64,
    ia4: f64,
    ib4: f64,
    ia3: f64,
    ib3: f64,
}

impl Fast {
    fn new(e: &Ellipse) -> Self {
        let (s, c) = e.angle.sin_cos();
        let (ia2, ib2) = (1.0 / (e.a * e.a), 1.0 / (e.b * e.b));
        Self {
            cu: e.cu,
            cv: e.cv,
            b: e.b,
            s,
            c,
            ia2,
            ib2,
            ia4: ia2 * ia2,
            ib4: ib2 * ib2,
            ia3: ia2 / e.a,
            ib3: ib2 / e.b,
        }
    }

    /// Sampson distance `d = f / g` with `f = x^2/a^2 + y^2/b^2 - 1`,
    /// `g = |grad f| = 2 sqrt(x^2/a^4 + y^2/b^4)`, (x, y) the point in the ellipse frame.
    /// (The fit uses [`Fast::distance_grad`]; this plain form checks it in the tests.)
    #[cfg(test)]
    fn distance(&self, p: [f64; 2]) -> f64 {
        let (du, dv) = (p[0] - self.cu, p[1] - self.cv);
        let x = self.c * du + self.s * dv;
        let y = -self.s * du + self.c * dv;
        let f = x * x * self.ia2 + y * y * self.ib2 - 1.0;
        let h = x * x * self.ia4 + y * y * self.ib4;
        if h > 0.0 {
            f / (2.0 * h.sqrt())
        } else {
            -self.b
        }
    }

    /// Distance and its gradient (chain rule through x, y; see the module docs), written with
    /// one square root and one division per point.
    ///
    /// With `d = f / g`, `dd/dp = (df/dp - d dg/dp) / g`. Through the point's frame
    /// coordinates, `dd/dp = Dx dx/dp + Dy dy/dp` with `Dx = (fx - d gx) / g`,
    /// `fx = 2x / a^2`, `gx = 4x / (a^4 g)` (and y alike); the axes enter directly:
    /// `dd/da = (-2x^2 / a^3 + d 8x^2 / (a^5 g)) / g`, and `dd/db` alike.
    #[inline(always)]
    fn distance_grad(&self, p: [f64; 2]) -> (f64, P5) {
        let (du, dv) = (p[0] - self.cu, p[1] - self.cv);
        let (s, c) = (self.s, self.c);
        let x = c * du + s * dv;
        let y = -s * du + c * dv;
        let (ia2, ib2, ia4, ib4) = (self.ia2, self.ib2, self.ia4, self.ib4);
        let (xx, yy) = (x * x, y * y);
        let f = xx * ia2 + yy * ib2 - 1.0;
        let h = xx * ia4 + yy * ib4;
        // A point at the centre (h = 0) has distance -b and no gradient; selects instead of
        // a branch keep the loop over the points vectorisable.
        let ok = h > 0.0;
        let ig = 0.5 / (if ok { h } else { 1.0 }).sqrt();
        let ig = if ok { ig } else { 0.0 };
        let d = if ok { f * ig } else { -self.b };
        // gx = 4x ig / a^4, so d gx = 2 k x / a^4 with k = 2 d ig (and y, a, b alike).
        let k = 2.0 * d * ig;
        let dx = 2.0 * x * ig * (ia2 - k * ia4);
        let dy = 2.0 * y * ig * (ib2 - k * ib4);
        let ja = -2.0 * xx * ig * self.ia3 * (1.0 - 2.0 * k * ia2);
        let jb = -2.0 * yy * ig * self.ib3 * (1.0 - 2.0 * k * ib2);
        // d(x, y)/d(cu) = (-c, s), d(cv) = (-s, -c), d(angle) = (y, -x).
        (
            d,
            [-c * dx + s * dy, -s * dx - c * dy, ja, jb, y * dx - x * dy],
        )
    }
}

/// Residuals and Jacobian columns (structure of arrays, for vectorised loops) of every point
/// at one parameter vector.
struct Eval {
    p: P5,
    r: Vec<f64>,
    j: [Vec<f64>; 5],
}

/// Sum over `i` of `f(i)` with two interleaved accumulators (even and odd `i`), so that the
/// compiler can keep them in one SIMD register.
#[inline(always)]
fn sum2(n: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [0.0f64; 2];
    let pairs = n / 2;
    for i in 0..pairs {
        acc[0] += f(2 * i);
        acc[1] += f(2 * i + 1);
    }
    if n % 2 == 1 {
        acc[0] += f(n - 1);
    }
    acc[0] + acc[1]
}

impl Eval {
    fn with_capacity(n: usize) -> Self {
        Self {
            p: [0.0; 5],
            r: Vec::with_capacity(n),
            j: std::array::from_fn(|_| Vec::with_capacity(n)),
        }
    }

    /// Evaluates at `p` (a valid ellipse `e`) and returns the weighted cost `sum w r^2`.
    #[inline(always)]
    fn at(&mut self, points: &[[f64; 2]], w: &[f64], p: P5, e: &Ellipse) -> f64 {
        let fe = Fast::new(e);
        let n = points.len();
        self.p = p;
        self.r.resize(n, 0.0);
        for c in &mut self.j {
            c.resize(n, 0.0);
        }
        let r = &mut self.r[..n];
        let [j0, j1, j2, j3, j4] = &mut self.j;
        let (j0, j1, j2, j3, j4) = (
            &mut j0[..n],
            &mut j1[..n],
            &mut j2[..n],
            &mut j3[..n],
            &mut j4[..n],
        );
        for i in 0..n {
            let (d, g) = fe.distance_grad(points[i]);
            r[i] = d;
            j0[i] = g[0];
            j1[i] = g[1];
            j2[i] = g[2];
            j3[i] = g[3];
            j4[i] = g[4];
        }
        self.cost(w)
    }

    /// Weighted cost `sum w r^2` of the stored residuals.
    fn cost(&self, w: &[f64]) -> f64 {
        let n = self.r.len();
        let (r, w) = (&self.r[..n], &w[..n]);
        sum2(n, |i| w[i] * r[i] * r[i])
    }

    /// The weighted normal equations `J^T W J` and `-J^T W r`.
    fn normal_equations(&self, w: &[f64]) -> ([[f64; 5]; 5], P5) {
        let n = self.r.len();
        let (w, r) = (&w[..n], &self.r[..n]);
        let [j0, j1, j2, j3, j4] = &self.j;
        let (j0, j1, j2, j3, j4) = (&j0[..n], &j1[..n], &j2[..n], &j3[..n], &j4[..n]);
        // Two passes of ten weighted dot products each (two accumulators per product, even
        // and odd points), so that the accumulators stay in registers.
        let mut a = [[0.0f64; 2]; 10];
        let mut b = [[0.0f64; 2]; 10];
        let pairs = n / 2;
        for i in 0..pairs {
            for h in 0..2 {
                let t = 2 * i + h;
                let (x0, x1, x2, x3) = (j0[t], j1[t], j2[t], j3[t]);
                let (w0, w1, w2, w3) = (w[t] * x0, w[t] * x1, w[t] * x2, w[t] * x3);
                a[0][h] += w0 * x0;
                a[1][h] += w1 * x0;
                a[2][h] += w1 * x1;
                a[3][h] += w2 * x0;
                a[4][h] += w2 * x1;
                a[5][h] += w2 * x2;
                a[6][h] += w3 * x0;
                a[7][h] += w3 * x1;
                a[8][h] += w3 * x2;
                a[9][h] += w3 * x3;
            }
        }
        for i in 0..pairs {
            for h in 0..2 {
                let t = 2 * i + h;
                let (x0, x1, x2, x3, x4) = (j0[t], j1[t], j2[t], j3[t], j4[t]);
                let (w4, wr) = (w[t] * x4, w[t] * r[t]);
                b[0][h] += w4 * x0;
                b[1][h] += w4 * x1;
                b[2][h] += w4 * x2;
                b[3][h] += w4 * x3;
                b[4][h] += w4 * x4;
                b[5][h] += wr * x0;
                b[6][h] += wr * x1;
                b[7][h] += wr * x2;
                b[8][h] += wr * x3;
                b[9][h] += wr * x4;
            }
        }
        let mut a: [f64; 10] = std::array::from_fn(|m| a[m][0] + a[m][1]);
        let mut b: [f64; 10] = std::array::from_fn(|m| b[m][0] + b[m][1]);
        if n % 2 == 1 {
            let t = n - 1;
            let x = [j0[t], j1[t], j2[t], j3[t], j4[t]];
            let mut m = 0;
            for k in 0..4 {
                for l in 0..=k {
                    a[m] += w[t] * x[k] * x[l];
                    m += 1;
                }
            }
            for l in 0..5 {
                b[l] += w[t] * x[4] * x[l];
                b[5 + l] += w[t] * r[t] * x[l];
            }
        }
        let mut jtj = [[0.0f64; 5]; 5];
        let mut m = 0;
        for k in 0..4 {
            for l in 0..=k {
                jtj[k][l] = a[m];
                jtj[l][k] = a[m];
                m += 1;
            }
        }
        for l in 0..5 {
            jtj[4][l] = b[l];
            jtj[l][4] = b[l];
        }
        let jtr = std::array::from_fn(|k| -b[5 + k]);
        (jtj, jtr)
    }
}

/// Convergence of the Levenberg-Marquardt iteration: every parameter step, in px (the angle
/// step times the semi-major axis: the motion of the axis ends), below this. Far below the
/// accuracy of the fit (~0.005 px on clean images); the next step would be smaller still.
pub const CONVERGED_STEP_PX: f64 = 1e-5;

//= spec/detector.md#robust-geometric-fit
//# Each weighted problem MUST be solved by Levenberg-Marquardt from the previous round's
//# ellipse, stopping when every parameter step is below 1e-5 px (the angle's step multiplied by
//# the semi-major axis), when 12 ever more damped steps all raise the weighted cost, or after 20
//# iterations in the first round and 8 in the others.
/// Weighted Levenberg-Marquardt on the Sampson distances from `cur` (evaluated at its
/// parameters); leaves the improved parameters and their evaluation in `cur`. `trial` is
/// scratch space. Returns the number of evaluations.
#[inline(always)]
fn lm(points: &[[f64; 2]], w: &[f64], cur: &mut Eval, trial: &mut Eval, iters: usize) -> usize {
    let mut lambda = 1e-3;
    let mut c = cur.cost(w);
    let mut evals = 0;
    for _ in 0..iters {
        let p = cur.p;
        let (jtj, jtr) = cur.normal_equations(w);
        let mut improved = false;
        let mut converged = false;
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
            let small = delta.iter().take(4).all(|d| d.abs() < CONVERGED_STEP_PX)
                && delta[4].abs() * p[2].max(p[3]) < CONVERGED_STEP_PX;
            let q: P5 = std::array::from_fn(|k| p[k] + delta[k]);
            if let Some(en) = from_params(&q) {
                let cn = trial.at(points, w, q, &en);
                evals += 1;
                if cn <= c {
                    std::mem::swap(cur, trial);
                    c = cn;
                    lambda = (lambda * 0.3).max(1e-12);
                    improved = true;
                    converged = small;
                    break;
                }
            }
            if small {
                // Not even a step this small lowers the cost: converged to rounding.
                converged = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved || converged {
            break;
        }
    }
    evals
}

/// Median of non-negative values (reorders them). For non-negative floats the bit patterns
/// order like the values (and like `total_cmp`), and integer comparisons are cheaper.
#[inline(always)]
fn median_abs(v: &mut [u64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable(mid);
    f64::from_bits(*m)
}

/// Tukey scale `c` (px) from the residuals: `tukey_c` times 1.4826 MAD, floored.
#[inline(always)]
fn tukey_cutoff(res: &[f64], buf: &mut Vec<u64>, opts: &RobustOptions) -> f64 {
    buf.clear();
    buf.extend(res.iter().map(|r| r.abs().to_bits()));
    let scale = (1.4826 * median_abs(buf)).max(opts.min_scale_px);
    opts.tukey_c * scale
}

/// Robust geometric fit of an ellipse to the points, starting from `start` (or the direct
/// least-squares fit when `None`).
pub fn fit_ellipse_robust(
    points: &[[f64; 2]],
    start: Option<Ellipse>,
    opts: &RobustOptions,
) -> Result<RobustFit, ConicError> {
    super::avx2::with_avx2(
        #[inline(always)]
        || fit_robust_impl(points, start, opts),
    )
}

//= spec/detector.md#robust-geometric-fit
//# The robust fit MUST minimise `sum_i w_i d_i^2`, d_i the Sampson distance `f / |grad f|` of
//# point i, `f = (x/a)^2 + (y/b)^2 - 1` in the ellipse's frame, and report as `rms_px` the root
//# mean square of the inliers' distances at the result.
//= spec/detector.md#robust-geometric-fit
//# In each IRLS round the weight of point i MUST be `(1 - (d_i/c)^2)^2` when `|d_i| < c` and 0
//# otherwise, with d_i its distance from the current ellipse and
//# `c = tukey_c max(1.4826 MAD, 0.02 px)`, MAD the median of the `|d_i|` of all points; the
//# inliers reported are the points with `|d_i| < c` at the result.
#[inline(always)]
fn fit_robust_impl(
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
    let e = match start {
        Some(e) => e,
        None => fit_ellipse_direct(points)?,
    };
    let n = points.len();
    let mut w = vec![1.0; n];
    let mut buf: Vec<u64> = Vec::with_capacity(n);
    let mut cur = Eval::with_capacity(n);
    let mut trial = Eval::with_capacity(n);
    let p0 = params(&e);
    let Some(e0) = from_params(&p0) else {
        return Err(ConicError::NotAnEllipse);
    };
    cur.at(points, &w, p0, &e0);
    for round in 0..opts.rounds.max(1) {
        let c = tukey_cutoff(&cur.r, &mut buf, opts);
        let mut k = 0;
        for (wi, r) in w.iter_mut().zip(&cur.r) {
            let u = r / c;
            *wi = if u.abs() < 1.0 {
                k += 1;
                (1.0 - u * u).powi(2)
            } else {
                0.0
            };
        }
        if k < 6 {
            return Err(ConicError::Degenerate);
        }
        lm(
            points,
            &w,
            &mut cur,
            &mut trial,
            if round == 0 { 20 } else { 8 },
        );
    }
    let p = cur.p;
    let e = Ellipse::new(p[0], p[1], p[2], p[3], p[4]).ok_or(ConicError::NotAnEllipse)?;
    // Final classification with the last scale, from the residuals at the result.
    let res = &cur.r;
    let c = tukey_cutoff(res, &mut buf, opts);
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
        center_cov_px2: centre_covariance(&cur, &inliers, rms * rms * k as f64),
        inliers,
    })
}

/// The centre block of `s^2 (J^T J)^-1` over the inliers (`ss` their sum of squared
/// distances, `s^2 = ss / (k - 5)`); NaN when the normal matrix is singular.
//= spec/detector.md#per-detection-uncertainty
//# The covariance of the centre MUST be the centre block of `s^2 (J^T J)^-1`, J the Jacobian of
//# the inliers' distances with respect to the five ellipse parameters at the result and `s^2`
//# the sum of their squared distances divided by their number less five.
fn centre_covariance(cur: &Eval, inliers: &[bool], ss: f64) -> [[f64; 2]; 2] {
    let k = inliers.iter().filter(|&&b| b).count();
    let w: Vec<f64> = inliers.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
    let (jtj, _) = cur.normal_equations(&w);
    let s2 = ss / (k as f64 - 5.0).max(1.0);
    let col = |i: usize| {
        let mut e = [0.0; 5];
        e[i] = 1.0;
        solve_spd(&jtj, &e)
    };
    match (col(0), col(1)) {
        (Some(c0), Some(c1)) => {
            // The two solves give the off-diagonal twice; their mean keeps it symmetric.
            let off = 0.5 * s2 * (c0[1] + c1[0]);
            [[s2 * c0[0], off], [off, s2 * c1[1]]]
        }
        _ => [[f64::NAN; 2]; 2],
    }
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
    #[test]
    fn converges_on_exact_points_well_within_ten_step_tolerances() {
        let truth = Ellipse::new(412.3, 301.7, 95.0, 80.0, -0.4).unwrap();
        let pts: Vec<[f64; 2]> = (0..700)
            .map(|i| truth.point_at(i as f64 * std::f64::consts::TAU / 700.0))
            .collect();
        let start = Ellipse::new(412.6, 301.5, 94.7, 80.4, -0.35).unwrap();
        for rounds in [1, 2, 4] {
            let opts = RobustOptions {
                rounds,
                ..Default::default()
            };
            let e = fit_ellipse_robust(&pts, Some(start), &opts)
                .unwrap()
                .ellipse;
            let errs = [
                e.cu - truth.cu,
                e.cv - truth.cv,
                e.a - truth.a,
                e.b - truth.b,
                (e.angle - truth.angle) * truth.a,
            ];
            assert!(
                errs.iter().all(|d| d.abs() < 10.0 * CONVERGED_STEP_PX),
                "{rounds}: {errs:?}"
            );
        }
    }

    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    //= spec/detector.md#run-time-dispatch
    //= type=test
    //# The AVX2 copies of the downsampling, the reference level, the saliency map, the sub-pixel edge
    //# points and the robust fit MUST give the results of the baseline copies: the same block means,
    //# level and map, and edge points and ellipses within 1e-9 px.
    #[test]
    fn baseline_and_avx2_builds_agree() {
        let truth = Ellipse::new(300.0, 250.0, 120.0, 90.0, 0.4).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let pts: Vec<[f64; 2]> = (0..700)
            .map(|i| {
                let p = truth.point_at(i as f64 * std::f64::consts::TAU / 700.0);
                let d: f64 = if i % 50 == 0 {
                    3.0
                } else {
                    rng.random_range(-0.1..0.1)
                };
                [p[0] + d, p[1] - d]
            })
            .collect();
        let opts = RobustOptions::default();
        let chosen = fit_ellipse_robust(&pts, None, &opts).unwrap();
        let baseline = fit_robust_impl(&pts, None, &opts).unwrap();
        let (a, b) = (chosen.ellipse, baseline.ellipse);
        // The angle as the motion of the axis ends (px).
        for (x, y) in [
            (a.cu, b.cu),
            (a.cv, b.cv),
            (a.a, b.a),
            (a.b, b.b),
            (a.angle * a.a, b.angle * a.a),
        ] {
            assert!((x - y).abs() < 1e-9, "{a:?} vs {b:?}");
        }
        assert_eq!(chosen.inliers, baseline.inliers);
    }

    //= spec/detector.md#robust-geometric-fit
    //= type=test
    //# Each weighted problem MUST be solved by Levenberg-Marquardt from the previous round's
    //# ellipse, stopping when every parameter step is below 1e-5 px (the angle's step multiplied by
    //# the semi-major axis), when 12 ever more damped steps all raise the weighted cost, or after 20
    //# iterations in the first round and 8 in the others.
    #[test]
    fn levenberg_marquardt_stops_at_the_first_step_below_ten_micropixels() {
        // Very noisy points on a small ellipse: the iteration converges only linearly, with
        // steps shrinking about sixfold, so that one step falls between 1e-5 and 1e-4 px and
        // the next below 1e-5 px. `lm` run with a cap of k iterations leaves the parameters
        // after k steps (or fewer, when it stopped): the k-th step is their difference to
        // k - 1.
        let truth = Ellipse::new(250.0, 200.0, 25.0, 10.0, 0.7).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let pts: Vec<[f64; 2]> = (0..400)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 400.0;
                let (p, n) = (truth.point_at(t), truth.normal_at(t));
                let d: f64 = rng.random_range(-4.0..4.0);
                [p[0] + d * n[0], p[1] + d * n[1]]
            })
            .collect();
        let start = [251.2, 199.1, 26.5, 8.8, 0.66];
        let w = vec![1.0; pts.len()];
        let after = |iters: usize| -> P5 {
            let (mut cur, mut trial) = (
                Eval::with_capacity(pts.len()),
                Eval::with_capacity(pts.len()),
            );
            cur.at(&pts, &w, start, &from_params(&start).unwrap());
            lm(&pts, &w, &mut cur, &mut trial, iters);
            cur.p
        };
        let runs: Vec<P5> = (0..=40).map(after).collect();
        // Step k in px: the centre, the axes, and the angle's step times the semi-major axis.
        let step = |k: usize| -> f64 {
            let (p, q) = (runs[k - 1], runs[k]);
            let a = p[2].max(p[3]);
            (0..4)
                .map(|i| (q[i] - p[i]).abs())
                .fold((q[4] - p[4]).abs() * a, f64::max)
        };
        let first_small = (1..=40)
            .find(|&k| step(k) < CONVERGED_STEP_PX)
            .expect("a step below 1e-5 px");
        // Stopped by the step rule (an accepted step, not a rejected one), not by the cap,
        // after a few steps.
        assert!((3..20).contains(&first_small), "{first_small}");
        assert!(step(first_small) > 0.0);
        // The step before was below 1e-4 px: a looser rule would have stopped there.
        assert!(step(first_small - 1) < 1e-4, "{}", step(first_small - 1));
        for k in 1..first_small {
            assert!(step(k) >= CONVERGED_STEP_PX, "step {k}: {}", step(k));
        }
        // Nothing changes after the first step below 1e-5 px.
        for (k, run) in runs.iter().enumerate().skip(first_small) {
            assert_eq!(*run, runs[first_small], "cap {k}");
        }
        assert_eq!(CONVERGED_STEP_PX, 1e-5);
        // The stop is near the truth (noise 2.3 px RMS on 400 points: the centre is within
        // about 0.6 px).
        let p = runs[first_small];
        assert!((p[0] - 250.0).hypot(p[1] - 200.0) < 1.0, "{p:?}");
    }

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
