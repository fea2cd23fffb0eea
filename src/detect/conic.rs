//! Direct least-squares ellipse fitting (Fitzgibbon, Pilu & Fisher 1999) in the numerically
//! stable form of Halir & Flusser (1998), with Hartley-style normalisation of the points.
//!
//! Given `n >= 6` points, minimise `|D a|^2` subject to `4AC - B^2 = 1`, where `D` is the
//! design matrix with rows `[u^2, uv, v^2, u, v, 1]`. Halir & Flusser split `a = [a1; a2]`
//! (quadratic and linear parts) and eliminate `a2 = T a1` with `T = -S3^-1 S2^T`, leaving
//! the 3x3 problem `M a1 = lambda C1 a1` with the reduced scatter matrix
//! `M = S1 - S2 S3^-1 S2^T` (symmetric, positive semi-definite) and the constraint matrix
//! `C1 = [[0,0,2],[0,-1,0],[2,0,0]]`.
//!
//! Instead of the non-symmetric eigenproblem `C1^-1 M` (whose eigenvector choice is the
//! source of the known wrong fits on near-circular data, where two eigenvalues nearly
//! coincide and rounding can pick a hyperbola), this module solves it as a *symmetric*
//! problem: with the Cholesky factor `M = L L^T`, `b = L^T a1` satisfies
//! `L^-1 C1 L^-T b = (1/lambda) b`. By Sylvester's law of inertia `L^-1 C1 L^-T` has the
//! inertia of `C1` (one positive, two negative eigenvalues), so exactly one eigenvalue is
//! positive and its eigenvector is the unique ellipse solution; no sign test on
//! nearly-equal eigenvalues is ever needed. When `M` is singular to working precision (the
//! points lie exactly on a conic), the null vector of `M` is the exact conic; it is
//! accepted only if it is an ellipse.
//!
//! Every result is checked: a conic that is not a real ellipse, or whose semi-axes are
//! absurd relative to the spread of the points (a near-parabola from a short arc), is an
//! error, never a silently wrong fit.

use super::ellipse::{Conic, ConicAxes, Ellipse};
use super::sym3;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Why a conic fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConicError {
    /// Fewer points than the fit needs.
    #[error("ellipse fit needs at least {needed} points, got {got}")]
    TooFewPoints {
        /// Points required.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("ellipse fit got a non-finite point coordinate at index {index}")]
    NonFinite {
        /// Index of the offending point.
        index: usize,
    },
    /// The points are (nearly) collinear or coincident: no conic is determined.
    #[error("ellipse fit: the points are degenerate (collinear or coincident)")]
    Degenerate,
    /// The best conic is not a real ellipse (hyperbola, parabola, imaginary or a point).
    #[error("ellipse fit: the best-fitting conic is not a real ellipse")]
    NotAnEllipse,
    /// The ellipse is far larger than the points' spread: the data do not determine it.
    #[error(
        "ellipse fit is ill-conditioned: semi-major axis {semi_major_px:.1} px from points spread over {spread_px:.1} px"
    )]
    IllConditioned {
        /// Semi-major axis of the rejected fit (px).
        semi_major_px: f64,
        /// Largest distance of a point from the points' centroid (px).
        spread_px: f64,
    },
}

/// The largest ratio of semi-major axis to point spread accepted from a fit.
const MAX_AXIS_OVER_SPREAD: f64 = 20.0;

/// Fits an ellipse to points `[u, v]` (px) by the direct least-squares method.
//= spec/detector.md#conic-fit
//# The direct fit MUST return a real ellipse or an error; it MUST NOT return a hyperbola, a
//# parabola, an imaginary ellipse or an ellipse more than 20 times larger than the spread of the
//# points.
pub fn fit_ellipse_direct(points: &[[f64; 2]]) -> Result<Ellipse, ConicError> {
    let conic = fit_conic_direct(points)?;
    let e = Ellipse::from_conic(&conic).ok_or(ConicError::NotAnEllipse)?;
    let spread = spread(points);
    if !(e.a <= MAX_AXIS_OVER_SPREAD * spread) {
        return Err(ConicError::IllConditioned {
            semi_major_px: e.a,
            spread_px: spread,
        });
    }
    Ok(e)
}

/// The largest distance of a point from the centroid.
fn spread(points: &[[f64; 2]]) -> f64 {
    let n = points.len() as f64;
    let (mu, mv) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    points
        .iter()
        .map(|p| ((p[0] - mu).powi(2) + (p[1] - mv).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// The direct least-squares conic (ellipse-constrained) of the points, in image coordinates.
//= spec/detector.md#conic-fit
//# Points on an exact circle or a near-circle (axis ratio within 1e-12 of 1) MUST be fitted to
//# within 1e-6 px of the true centre and semi-axes.
//= spec/detector.md#conic-fit
//# Fewer than six points, a non-finite coordinate, and collinear or coincident points MUST be
//# errors.
pub fn fit_conic_direct(points: &[[f64; 2]]) -> Result<Conic, ConicError> {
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
    // Normalisation: centroid to the origin, mean distance sqrt(2).
    let n = points.len() as f64;
    let (mu, mv) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let mean_dist = points
        .iter()
        .map(|p| ((p[0] - mu).powi(2) + (p[1] - mv).powi(2)).sqrt())
        .sum::<f64>()
        / n;
    if !(mean_dist > 0.0) || mean_dist < 1e-9 * (mu.abs() + mv.abs() + 1.0) {
        return Err(ConicError::Degenerate);
    }
    let s = std::f64::consts::SQRT_2 / mean_dist;
    // Scatter matrices S1 = D1^T D1, S2 = D1^T D2, S3 = D2^T D2 with D1 rows
    // [x^2, xy, y^2] and D2 rows [x, y, 1]: their entries are the 14 moments
    // sum x^i y^j (1 <= i + j <= 4) and n.
    let mom = moments(points, mu, mv, s);
    let [x4, x3y, x2y2, xy3, y4, x3, x2y, xy2, y3, x2, xy, y2, x1, y1] = mom;
    let s1 = Matrix3::new(x4, x3y, x2y2, x3y, x2y2, xy3, x2y2, xy3, y4);
    let s2 = Matrix3::new(x3, x2y, x2, x2y, xy2, xy, xy2, y3, y2);
    let s3 = Matrix3::new(x2, xy, x1, xy, y2, y1, x1, y1, n);
    if !s3_is_regular(x2, xy, y2, n) {
        return Err(ConicError::Degenerate);
    }
    let s3_inv = s3.try_inverse().ok_or(ConicError::Degenerate)?;
    let t = -s3_inv * s2.transpose();
    let m = s1 + s2 * t;
    let m = 0.5 * (m + m.transpose());
    let c1 = Matrix3::new(0.0, 0.0, 2.0, 0.0, -1.0, 0.0, 2.0, 0.0, 0.0);

    // Is M singular to working precision (smallest eigenvalue <= 1e-13 of the largest)?
    // For a positive semi-definite M, lambda_min >= det / tr^2 and lambda_max <= tr, so
    // det > 1e-13 tr^3 proves that it is not without the eigenvalues (the common case).
    let (tr, det) = (m.trace(), m.determinant());
    let singular = if tr > 0.0 && det > 1e-13 * tr * tr * tr {
        false
    } else {
        let m_values = sym3::eigenvalues(&m);
        let (m_min, m_max) = (m_values[2], m_values[0]);
        if !(m_max > 0.0) {
            return Err(ConicError::Degenerate);
        }
        m_min <= 1e-13 * m_max
    };
    let a1 = if singular {
        // Exact conic through the points: the null vector of M (nalgebra's iterative solver:
        // the null space may be more than one-dimensional).
        let m_eig = SymmetricEigen::new(m);
        let k = (0..3)
            .min_by(|&i, &j| m_eig.eigenvalues[i].total_cmp(&m_eig.eigenvalues[j]))
            .unwrap_or(0);
        let v: Vector3<f64> = m_eig.eigenvectors.column(k).into_owned();
        if !(4.0 * v[0] * v[2] - v[1] * v[1] > 0.0) {
            return Err(ConicError::NotAnEllipse);
        }
        v
    } else {
        let chol = m.cholesky().ok_or(ConicError::Degenerate)?;
        let l = chol.l();
        let l_inv = l.try_inverse().ok_or(ConicError::Degenerate)?;
        let k = l_inv * c1 * l_inv.transpose();
        let k = 0.5 * (k + k.transpose());
        // K has one positive and two negative eigenvalues (see the module docs), so the
        // positive one is separated from the others by at least itself: its vector is
        // well determined and the closed form applies.
        let k_values = sym3::eigenvalues(&k);
        if !(k_values[0] > 0.0) {
            return Err(ConicError::NotAnEllipse);
        }
        let b: Vector3<f64> = sym3::eigenvector(&k, k_values[0]).ok_or(ConicError::Degenerate)?;
        let lt_inv = l_inv.transpose();
        let a1 = lt_inv * b;
        if !(4.0 * a1[0] * a1[2] - a1[1] * a1[1] > 0.0) {
            return Err(ConicError::NotAnEllipse);
        }
        a1
    };
    let a2 = t * a1;
    to_image([a1[0], a1[1], a1[2]], [a2[0], a2[1], a2[2]], s, mu, mv).ok_or(ConicError::Degenerate)
}

/// The 14 moments `sum x^i y^j` (`1 <= i + j <= 4`) of the normalised points
/// `x = s (u - mu)`, `y = s (v - mv)`, in the order
/// `x^4, x^3 y, x^2 y^2, x y^3, y^4, x^3, x^2 y, x y^2, y^3, x^2, x y, y^2, x, y`.
#[inline(always)]
fn moments(points: &[[f64; 2]], mu: f64, mv: f64, s: f64) -> [f64; 14] {
    let mut mom = [0.0f64; 14];
    for p in points {
        let x = (p[0] - mu) * s;
        let y = (p[1] - mv) * s;
        let (xx, xy, yy) = (x * x, x * y, y * y);
        let terms = [
            xx * xx,
            xx * xy,
            xx * yy,
            xy * yy,
            yy * yy, // degree 4
            xx * x,
            xx * y,
            x * yy,
            y * yy, // degree 3
            xx,
            xy,
            yy, // degree 2
            x,
            y, // degree 1
        ];
        for (m, t) in mom.iter_mut().zip(terms) {
            *m += t;
        }
    }
    mom
}

/// Is `S3 = [[Sxx, Sxy, Sx], [Sxy, Syy, Sy], [Sx, Sy, n]]` of centred points regular (its
/// eigenvalue ratio above 1e-10)? S3 is the scatter of `[x, y, 1]`, singular exactly when
/// the points are collinear. With the points centred, S3 is `[[Sxx, Sxy, 0], [Sxy, Syy, 0],
/// [0, 0, n]]` up to rounding: its eigenvalues are n and those of the 2x2 scatter (closed
/// form).
#[inline(always)]
fn s3_is_regular(sxx: f64, sxy: f64, syy: f64, n: f64) -> bool {
    let root = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
    let (l_hi, l_lo) = (0.5 * (sxx + syy + root), 0.5 * (sxx + syy - root));
    let (s3_min, s3_max) = (l_lo.min(n), l_hi.max(n));
    s3_min > 1e-10 * s3_max
}

/// The conic in image coordinates from its coefficients `a1 = (A, B, C)`, `a2 = (D, E, F)`
/// in normalised coordinates `x = s (u - mu)`, `y = s (v - mv)`; `None` when one is not
/// finite.
#[inline(always)]
fn to_image(a1: [f64; 3], a2: [f64; 3], s: f64, mu: f64, mv: f64) -> Option<Conic> {
    let ([qa, qb, qc], [qd, qe, qf]) = (a1, a2);
    let (s2_, mu2, mv2) = (s * s, mu, mv);
    let a = qa * s2_;
    let b = qb * s2_;
    let c = qc * s2_;
    let d = qd * s - 2.0 * a * mu2 - b * mv2;
    let e = qe * s - b * mu2 - 2.0 * c * mv2;
    let f = qa * s2_ * mu2 * mu2 + qb * s2_ * mu2 * mv2 + qc * s2_ * mv2 * mv2
        - qd * s * mu2
        - qe * s * mv2
        + qf;
    let conic = [a, b, c, d, e, f];
    conic.iter().all(|x| x.is_finite()).then_some(conic)
}

/// A 3x3 matrix as rows, for [`fit_ellipse_conic6`].
type M3 = [[f64; 3]; 3];

/// `a b` in nalgebra's order of operations (each entry the left-to-right sum over k).
#[inline(always)]
fn mul3(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// `a x` in nalgebra's order of operations.
#[inline(always)]
fn mul3v(a: &M3, x: &[f64; 3]) -> [f64; 3] {
    let row = |i: usize| a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2];
    [row(0), row(1), row(2)]
}

#[inline(always)]
fn transpose3(a: &M3) -> M3 {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}

/// `0.5 (a + a^T)`, as in [`fit_conic_direct`].
#[inline(always)]
fn symmetrised3(a: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = 0.5 * (a[i][j] + a[j][i]);
        }
    }
    c
}

/// The determinant by nalgebra's 3x3 formula (first-row cofactor expansion).
#[inline(always)]
fn det3(m: &M3) -> f64 {
    let minor_12_23 = m[1][1] * m[2][2] - m[2][1] * m[1][2];
    let minor_11_23 = m[1][0] * m[2][2] - m[2][0] * m[1][2];
    let minor_11_22 = m[1][0] * m[2][1] - m[2][0] * m[1][1];
    m[0][0] * minor_12_23 - m[0][1] * minor_11_23 + m[0][2] * minor_11_22
}

/// The inverse by nalgebra's 3x3 formula (`try_inverse`), `None` for a zero determinant.
#[inline(always)]
fn inverse3(m: &M3) -> Option<M3> {
    let [[m11, m12, m13], [m21, m22, m23], [m31, m32, m33]] = *m;
    let minor_m12_m23 = m22 * m33 - m32 * m23;
    let minor_m11_m23 = m21 * m33 - m31 * m23;
    let minor_m11_m22 = m21 * m32 - m31 * m22;
    let det = m11 * minor_m12_m23 - m12 * minor_m11_m23 + m13 * minor_m11_m22;
    if det == 0.0 {
        return None;
    }
    Some([
        [
            minor_m12_m23 / det,
            (m13 * m32 - m33 * m12) / det,
            (m12 * m23 - m22 * m13) / det,
        ],
        [
            -minor_m11_m23 / det,
            (m11 * m33 - m31 * m13) / det,
            (m13 * m21 - m23 * m11) / det,
        ],
        [
            minor_m11_m22 / det,
            (m12 * m31 - m32 * m11) / det,
            (m11 * m22 - m21 * m12) / det,
        ],
    ])
}

/// The lower Cholesky factor by nalgebra's algorithm (`Cholesky::new`, then `l()`), `None`
/// when a pivot is zero, negative or NaN (not positive).
#[inline(always)]
fn cholesky3(m: &M3) -> Option<M3> {
    let root = |v: f64| (v > 0.0).then(|| v.sqrt());
    let d0 = root(m[0][0])?;
    let (l10, l20) = (m[1][0] / d0, m[2][0] / d0);
    let m11 = -l10 * l10 + m[1][1];
    let m21 = -l10 * l20 + m[2][1];
    let d1 = root(m11)?;
    let l21 = m21 / d1;
    let m22 = -l20 * l20 + m[2][2];
    let m22 = -l21 * l21 + m22;
    let d2 = root(m22)?;
    Some([[d0, 0.0, 0.0], [l10, d1, 0.0], [l20, l21, d2]])
}

/// The largest eigenvalue of the symmetric `a` as [`sym3::eigenvalues`] computes it (its
/// first entry, with the same operations; the other two are not needed).
#[inline(always)]
fn largest_eigenvalue3(a: &M3) -> f64 {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    if p1 == 0.0 {
        // Diagonal (rare): the reference sorts the diagonal.
        return sym3::eigenvalues(&Matrix3::from_fn(|i, j| a[i][j]))[0];
    }
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let (d0, d1, d2) = (a[0][0] - q, a[1][1] - q, a[2][2] - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    if !(p2 > 0.0) {
        return a[0][0];
    }
    let p = (p2 / 6.0).sqrt();
    // (A - q I) / p, the identity times q included as nalgebra forms it.
    let mut b = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            b[i][j] = (a[i][j] - if i == j { q } else { 0.0 * q }) / p;
        }
    }
    let r = (0.5 * det3(&b)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * phi.cos()
}

/// The unit eigenvector of the symmetric `a` for `lambda` as [`sym3::eigenvector`] computes
/// it (same operations), `None` when it would be `None`.
#[inline(always)]
fn eigenvector3(a: &M3, lambda: f64) -> Option<[f64; 3]> {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = a[i][j] - if i == j { lambda } else { 0.0 * lambda };
        }
    }
    let cross = |x: &[f64; 3], y: &[f64; 3]| {
        [
            x[1] * y[2] - x[2] * y[1],
            x[2] * y[0] - x[0] * y[2],
            x[0] * y[1] - x[1] * y[0],
        ]
    };
    let norm2 = |v: &[f64; 3]| 0.0 + (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    let candidates = [
        cross(&m[0], &m[1]),
        cross(&m[0], &m[2]),
        cross(&m[1], &m[2]),
    ];
    // `max_by` keeps the last of equal maxima.
    let mut best = &candidates[0];
    for c in &candidates[1..] {
        if norm2(c).total_cmp(&norm2(best)).is_ge() {
            best = c;
        }
    }
    let n = norm2(best).sqrt();
    // Frobenius norm, column by column.
    let col = |j: usize| m[0][j] * m[0][j] + m[1][j] * m[1][j] + m[2][j] * m[2][j];
    let scale = (0.0 + col(0) + col(1) + col(2)).sqrt();
    (n > 1e-13 * scale * scale && n.is_finite()).then(|| [best[0] / n, best[1] / n, best[2] / n])
}

/// A conic from [`fit_ellipse_conic6`] with its centre and its value there.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CentredConic {
    /// The conic, exactly as [`fit_conic_direct`] returns it.
    pub conic: Conic,
    /// Centre column coordinate u (px).
    pub cu: f64,
    /// Centre row coordinate v (px).
    pub cv: f64,
    /// The conic's value at the centre (non-zero, of the sign opposite to `A` and `C`): the
    /// conic is `A x^2 + B x y + C y^2 + f0` with `(x, y)` the point minus the centre.
    pub f0: f64,
}

/// [`fit_ellipse_direct`] of six points without the conversion to centre form: `Some`
/// exactly when `fit_ellipse_direct(points)` is `Ok`, and then the conic is the one
/// [`fit_conic_direct`] returns, bit for bit, so that [`Ellipse::from_conic`] of it is that
/// ellipse. The operations are those of [`fit_conic_direct`], [`Ellipse::from_conic`] and
/// the spread test, in the same order, written out for 3x3 matrices (nalgebra's general
/// routines cost about as much as the arithmetic); the angle, which needs `atan2`, is not
/// computed. The voting fits hundreds of six-point candidates per frame.
//= spec/detector.md#conic-fit
//# The direct fit MUST return a real ellipse or an error; it MUST NOT return a hyperbola, a
//# parabola, an imaginary ellipse or an ellipse more than 20 times larger than the spread of the
//# points.
pub fn fit_ellipse_conic6(points: &[[f64; 2]; 6]) -> Option<CentredConic> {
    fit_ellipse_conic6_inline(points)
}

/// [`fit_ellipse_conic6`], inlined (for callers compiled again for AVX2).
#[inline(always)]
pub(crate) fn fit_ellipse_conic6_inline(points: &[[f64; 2]; 6]) -> Option<CentredConic> {
    if !points.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
        return None;
    }
    let n = 6.0;
    let (mu, mv) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let mut dist = [0.0; 6];
    for (d, p) in dist.iter_mut().zip(points) {
        *d = ((p[0] - mu).powi(2) + (p[1] - mv).powi(2)).sqrt();
    }
    let mean_dist = dist.iter().fold(0.0, |a, d| a + d) / n;
    if !(mean_dist > 0.0) || mean_dist < 1e-9 * (mu.abs() + mv.abs() + 1.0) {
        return None;
    }
    let s = std::f64::consts::SQRT_2 / mean_dist;
    let mom = moments(points, mu, mv, s);
    let [x4, x3y, x2y2, xy3, y4, x3, x2y, xy2, y3, x2, xy, y2, x1, y1] = mom;
    let s1 = [[x4, x3y, x2y2], [x3y, x2y2, xy3], [x2y2, xy3, y4]];
    let s2 = [[x3, x2y, x2], [x2y, xy2, xy], [xy2, y3, y2]];
    let s3 = [[x2, xy, x1], [xy, y2, y1], [x1, y1, n]];
    if !s3_is_regular(x2, xy, y2, n) {
        return None;
    }
    let s3_inv = inverse3(&s3)?;
    let mut neg_s3_inv = s3_inv;
    for x in neg_s3_inv.iter_mut().flatten() {
        *x = -*x;
    }
    let t = mul3(&neg_s3_inv, &transpose3(&s2));
    let s2t = mul3(&s2, &t);
    let mut m = s1;
    for (r, s) in m.iter_mut().zip(&s2t) {
        for (x, y) in r.iter_mut().zip(s) {
            *x += y;
        }
    }
    let m = symmetrised3(&m);
    let tr = 0.0 + m[0][0] + m[1][1] + m[2][2];
    let det = det3(&m);
    if !(tr > 0.0 && det > 1e-13 * tr * tr * tr) {
        // M is (nearly) singular: the rare exact-conic case, left to the general fit.
        return centred(fit_conic_direct(points).ok()?, &dist);
    }
    let l = cholesky3(&m)?;
    let l_inv = inverse3(&l)?;
    let c1 = [[0.0, 0.0, 2.0], [0.0, -1.0, 0.0], [2.0, 0.0, 0.0]];
    let k = symmetrised3(&mul3(&mul3(&l_inv, &c1), &transpose3(&l_inv)));
    let lambda = largest_eigenvalue3(&k);
    if !(lambda > 0.0) {
        return None;
    }
    let b = eigenvector3(&k, lambda)?;
    let a1 = mul3v(&transpose3(&l_inv), &b);
    if !(4.0 * a1[0] * a1[2] - a1[1] * a1[1] > 0.0) {
        return None;
    }
    let a2 = mul3v(&t, &a1);
    let conic = to_image(a1, a2, s, mu, mv)?;
    centred(conic, &dist)
}

/// The checks of [`Ellipse::from_conic`] ([`ConicAxes::of`]; the angle is not computed) and
/// the spread test of [`fit_ellipse_direct`], with the distances from the centroid that the
/// fit computed (the same expressions as in [`spread`]).
#[inline(always)]
fn centred(conic: Conic, dist: &[f64; 6]) -> Option<CentredConic> {
    let axes = ConicAxes::of(&conic)?;
    let semi_major = axes.major.max(axes.minor);
    let spread = dist.iter().copied().fold(0.0, f64::max);
    if !(semi_major <= MAX_AXIS_OVER_SPREAD * spread) {
        return None;
    }
    Some(CentredConic {
        conic,
        cu: axes.cu,
        cv: axes.cv,
        f0: axes.f0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(e: &Ellipse, n: usize, t0: f64, t1: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| e.point_at(t0 + (t1 - t0) * i as f64 / n as f64))
            .collect()
    }

    #[test]
    fn exact_points_give_the_exact_ellipse() {
        let e = Ellipse::new(640.3, 480.7, 150.0, 120.0, 0.4).unwrap();
        let f = fit_ellipse_direct(&sample(&e, 50, 0.0, std::f64::consts::TAU)).unwrap();
        assert!(
            (f.cu - e.cu).abs() < 1e-8 && (f.cv - e.cv).abs() < 1e-8,
            "{f:?}"
        );
        assert!((f.a - e.a).abs() < 1e-8 && (f.b - e.b).abs() < 1e-8);
        assert!((f.angle - e.angle).abs() < 1e-8);
    }

    #[test]
    fn near_circles_fit_without_error_or_hyperbola() {
        for eps in [0.0, 1e-12, 1e-9, 1e-6, 1e-3] {
            let e = Ellipse::new(5000.25, 3000.5, 200.0 * (1.0 + eps), 200.0, 1.1).unwrap();
            let pts = sample(&e, 400, 0.0, std::f64::consts::TAU);
            let f = fit_ellipse_direct(&pts).unwrap();
            assert!(
                (f.cu - e.cu).abs() < 1e-6 && (f.cv - e.cv).abs() < 1e-6,
                "{eps} {f:?}"
            );
            assert!(
                (f.a - e.a).abs() < 1e-6 && (f.b - e.b).abs() < 1e-6,
                "{eps} {f:?}"
            );
        }
    }

    #[test]
    fn degenerate_sets_are_errors() {
        let line: Vec<[f64; 2]> = (0..10).map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
        assert_eq!(fit_ellipse_direct(&line), Err(ConicError::Degenerate));
        let same = vec![[3.0, 4.0]; 10];
        assert_eq!(fit_ellipse_direct(&same), Err(ConicError::Degenerate));
        assert!(matches!(
            fit_ellipse_direct(&same[..5]),
            Err(ConicError::TooFewPoints { needed: 6, got: 5 })
        ));
        let mut nan = line.clone();
        nan[3][1] = f64::NAN;
        assert_eq!(
            fit_ellipse_direct(&nan),
            Err(ConicError::NonFinite { index: 3 })
        );
    }

    #[test]
    fn hyperbola_points_are_not_an_ellipse() {
        // Points exactly on the hyperbola u^2 - v^2 = 1: the null vector is a hyperbola.
        let pts: Vec<[f64; 2]> = (0..12)
            .map(|i| {
                let t = -1.0 + i as f64 * 0.2;
                let s = if i % 2 == 0 { 1.0 } else { -1.0 };
                [s * f64::cosh(t), f64::sinh(t)]
            })
            .collect();
        assert!(fit_ellipse_direct(&pts).is_err());
    }

    /// Six-point sets of the kinds the voting draws: points of a random ellipse, rounded
    /// to the pixel grid or with noise, mixed with clutter, plus near-degenerate sets.
    fn random_six(rng: &mut rand_chacha::ChaCha8Rng) -> [[f64; 2]; 6] {
        use rand::RngExt;
        let e = Ellipse::new(
            rng.random_range(0.0..400.0),
            rng.random_range(0.0..300.0),
            rng.random_range(2.0..80.0),
            rng.random_range(1.0..80.0),
            rng.random_range(-2.0..2.0),
        )
        .unwrap();
        let kind = rng.random_range(0..6u32);
        std::array::from_fn(|i| {
            let t: f64 = if kind == 4 {
                // A short arc.
                0.05 * i as f64
            } else {
                rng.random_range(0.0..std::f64::consts::TAU)
            };
            let p = e.point_at(t);
            match kind {
                0 => [p[0].round(), p[1].round()],
                1 => p,
                2 => [
                    p[0] + rng.random_range(-1.0..1.0),
                    p[1] + rng.random_range(-1.0..1.0),
                ],
                3 if i % 2 == 0 => [
                    rng.random_range(0.0..400.0f64).round(),
                    rng.random_range(0.0..300.0f64).round(),
                ],
                // Collinear, rounded.
                5 if i < 4 => [(10.0 + 3.0 * i as f64).round(), (20.0 + 2.0 * i as f64)],
                _ => [p[0].round(), p[1].round()],
            }
        })
    }

    #[test]
    fn six_point_fit_is_the_direct_fit_bit_for_bit() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut ok, mut err) = (0, 0);
        for _ in 0..200_000 {
            let six = random_six(&mut rng);
            let want = fit_ellipse_direct(&six);
            let got = fit_ellipse_conic6(&six);
            match (&want, got) {
                (Ok(e), Some(c)) => {
                    ok += 1;
                    let conic = fit_conic_direct(&six).unwrap();
                    assert_eq!(c.conic.map(f64::to_bits), conic.map(f64::to_bits));
                    assert_eq!(Ellipse::from_conic(&c.conic).as_ref(), Some(e));
                    assert!(c.cu.to_bits() == e.cu.to_bits() && c.cv.to_bits() == e.cv.to_bits());
                }
                (Err(_), None) => err += 1,
                _ => panic!("{six:?}: {want:?} but {got:?}"),
            }
        }
        // Both outcomes are exercised.
        assert!(ok > 100_000 && err > 10_000, "{ok} {err}");
        // Degenerate and non-finite sets.
        let same = [[3.0, 4.0]; 6];
        assert!(fit_ellipse_conic6(&same).is_none());
        let mut nan = [
            [1.0, 2.0],
            [3.0, 1.0],
            [5.0, 7.0],
            [2.0, 9.0],
            [0.0, 5.0],
            [4.0, 4.0],
        ];
        assert!(fit_ellipse_conic6(&nan).is_some());
        nan[2][0] = f64::NAN;
        assert!(fit_ellipse_conic6(&nan).is_none());
    }
}
