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

use super::ellipse::{Conic, Ellipse};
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
    let [x4, x3y, x2y2, xy3, y4, x3, x2y, xy2, y3, x2, xy, y2, x1, y1] = mom;
    let s1 = Matrix3::new(x4, x3y, x2y2, x3y, x2y2, xy3, x2y2, xy3, y4);
    let s2 = Matrix3::new(x3, x2y, x2, x2y, xy2, xy, xy2, y3, y2);
    let s3 = Matrix3::new(x2, xy, x1, xy, y2, y1, x1, y1, n);
    // S3 is the scatter of [x, y, 1]: singular exactly when the points are collinear.
    // With the points centred, S3 = [[Sxx, Sxy, 0], [Sxy, Syy, 0], [0, 0, n]] up to
    // rounding: its eigenvalues are n and those of the 2x2 scatter (closed form).
    let (sxx, sxy, syy) = (s3[(0, 0)], s3[(0, 1)], s3[(1, 1)]);
    let root = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
    let (l_hi, l_lo) = (0.5 * (sxx + syy + root), 0.5 * (sxx + syy - root));
    let (s3_min, s3_max) = (l_lo.min(n), l_hi.max(n));
    if !(s3_min > 1e-10 * s3_max) {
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
    // Coefficients in normalised coordinates x = s (u - mu), y = s (v - mv).
    let (qa, qb, qc, qd, qe, qf) = (a1[0], a1[1], a1[2], a2[0], a2[1], a2[2]);
    // Back to image coordinates.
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
    if !conic.iter().all(|x| x.is_finite()) {
        return Err(ConicError::Degenerate);
    }
    Ok(conic)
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
}
