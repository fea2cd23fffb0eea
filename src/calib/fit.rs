//! The least-squares estimate of the five calibration parameters (k_x, k_y, alpha, x0, y0) from
//! all nine board hole centres, with its covariance.
//!
//! Model (weak perspective, eqs. 3 and 7 of the paper): the centre of board hole j, at
//! `(X_j, Y_j)` in the intermediate frame I, lies at `p = (x0, y0) + R(alpha) (X_j, Y_j)` in
//! the camera TCP frame, and at the pixel (relative to the image centre)
//!
//! ```text
//! u_j = (x0 + cos(alpha) X_j - sin(alpha) Y_j) / k_x
//! v_j = (y0 + sin(alpha) X_j + cos(alpha) Y_j) / k_y
//! ```
//!
//! The 18 pixel residuals are minimised by Gauss-Newton, started from the closed-form affine
//! fit. Unlike eqs. (12)-(13), whose `k_x = Δx/Δu` grows as `1/cos(alpha)`, this estimate has no
//! bias in alpha. The covariance is `s² (JᵀJ)⁻¹` with the unbiased residual variance
//! `s² = RSS / (18 - 5)` (px²).

use crate::units::{Millimetres, MmPerPixel, PixelPoint, PlanePoint, Radians};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::CalibError;

/// The five parameters of the board calibration.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CameraParameters {
    /// Scale along u, mm per pixel.
    pub kx: MmPerPixel,
    /// Scale along v, mm per pixel.
    pub ky: MmPerPixel,
    /// Rotation of frame I relative to the camera TCP (eq. 7), rad.
    pub alpha: Radians,
    /// X of the origin of frame I in the camera TCP frame (eq. 9), mm.
    pub x0: Millimetres,
    /// Y of the origin of frame I in the camera TCP frame (eq. 9), mm.
    pub y0: Millimetres,
}

impl CameraParameters {
    /// The pixel (relative to the image centre) at which the model puts board point `q` (frame I).
    pub fn project(&self, q: PlanePoint) -> PixelPoint {
        let (s, c) = self.alpha.value().sin_cos();
        PixelPoint::new(
            (self.x0.value() + c * q.x - s * q.y) / self.kx.value(),
            (self.y0.value() + s * q.x + c * q.y) / self.ky.value(),
        )
    }

    fn as_vector(&self) -> SVector<f64, 5> {
        SVector::from([
            self.kx.value(),
            self.ky.value(),
            self.alpha.value(),
            self.x0.value(),
            self.y0.value(),
        ])
    }

    fn from_vector(p: &SVector<f64, 5>) -> Self {
        Self {
            kx: MmPerPixel(p[0]),
            ky: MmPerPixel(p[1]),
            alpha: Radians(p[2]),
            x0: Millimetres(p[3]),
            y0: Millimetres(p[4]),
        }
    }
}

/// The least-squares estimate and its uncertainty.
#[derive(Clone, Debug)]
pub struct LeastSquaresFit {
    /// The estimate.
    pub params: CameraParameters,
    /// Covariance of (k_x [mm/px], k_y [mm/px], alpha [rad], x0 [mm], y0 [mm]), row-major 5x5.
    pub covariance: [[f64; 5]; 5],
    /// Unbiased standard deviation of one pixel coordinate, `sqrt(RSS / 13)`, px.
    pub sigma_px: f64,
    /// Gauss-Newton iterations used.
    pub iterations: usize,
}

/// Fits the five parameters to the nine centres `uv` (px, relative to the image centre; hole
/// `i + 1` at index `i`) of the board holes `board` (frame I, mm).
pub fn least_squares(
    uv: &[PixelPoint; 9],
    board: &[PlanePoint; 9],
) -> Result<LeastSquaresFit, CalibError> {
    let mut p = affine_start(uv, board)?.as_vector();
    let mut iterations = 0;
    //= spec/calibration.md#least-squares-estimate
    //# The least-squares estimate MUST minimise the sum of squared pixel residuals of all nine
    //# hole centres over k_x, k_y, alpha, x0 and y0 together.
    for _ in 0..50 {
        iterations += 1;
        let (jtj, jtr, _) = normal_equations(&p, uv, board);
        let Some(step) = jtj.lu().solve(&jtr) else {
            return Err(CalibError::Degenerate {
                reason: "the normal equations are singular".into(),
            });
        };
        p -= step;
        let scale = p.abs().max().max(1e-12);
        if step.abs().max() <= 1e-15 * scale.max(1.0) {
            break;
        }
    }
    let (jtj, _, rss) = normal_equations(&p, uv, board);
    let dof = 18.0 - 5.0;
    let s2 = rss / dof;
    let Some(inv) = jtj.try_inverse() else {
        return Err(CalibError::Degenerate {
            reason: "the information matrix is singular".into(),
        });
    };
    //= spec/calibration.md#least-squares-estimate
    //# The covariance of the estimate MUST be the unbiased residual variance RSS/(18-5) times
    //# the inverse of the Gauss-Newton information matrix JᵀJ at the solution.
    let cov = inv * s2;
    let params = CameraParameters::from_vector(&p);
    if !(params.kx.value() > 0.0 && params.ky.value() > 0.0 && p.iter().all(|x| x.is_finite())) {
        return Err(CalibError::Degenerate {
            reason: format!("the fit gave non-physical scales {params:?}"),
        });
    }
    Ok(LeastSquaresFit {
        params,
        covariance: std::array::from_fn(|r| std::array::from_fn(|c| cov[(r, c)])),
        sigma_px: s2.sqrt(),
        iterations,
    })
}

/// JᵀJ, Jᵀr and the residual sum of squares at `p` (residual = model - measured).
fn normal_equations(
    p: &SVector<f64, 5>,
    uv: &[PixelPoint; 9],
    board: &[PlanePoint; 9],
) -> (SMatrix<f64, 5, 5>, SVector<f64, 5>, f64) {
    let (kx, ky, a, x0, y0) = (p[0], p[1], p[2], p[3], p[4]);
    let (s, c) = a.sin_cos();
    let mut jtj = SMatrix::<f64, 5, 5>::zeros();
    let mut jtr = SVector::<f64, 5>::zeros();
    let mut rss = 0.0;
    for (m, q) in uv.iter().zip(board) {
        let u = (x0 + c * q.x - s * q.y) / kx;
        let v = (y0 + s * q.x + c * q.y) / ky;
        let ju = SVector::<f64, 5>::from([-u / kx, 0.0, (-s * q.x - c * q.y) / kx, 1.0 / kx, 0.0]);
        let jv = SVector::<f64, 5>::from([0.0, -v / ky, (c * q.x - s * q.y) / ky, 0.0, 1.0 / ky]);
        let (ru, rv) = (u - m.u, v - m.v);
        jtj += ju * ju.transpose() + jv * jv.transpose();
        jtr += ju * ru + jv * rv;
        rss += ru * ru + rv * rv;
    }
    (jtj, jtr, rss)
}

/// Closed-form start: the affine map board -> pixel by linear least squares, then its nearest
/// rotation-and-scales reading.
fn affine_start(
    uv: &[PixelPoint; 9],
    board: &[PlanePoint; 9],
) -> Result<CameraParameters, CalibError> {
    let mut ata = Matrix3::<f64>::zeros();
    let mut atu = Vector3::<f64>::zeros();
    let mut atv = Vector3::<f64>::zeros();
    for (m, q) in uv.iter().zip(board) {
        let row = Vector3::new(q.x, q.y, 1.0);
        ata += row * row.transpose();
        atu += row * m.u;
        atv += row * m.v;
    }
    let lu = ata.lu();
    let (Some(a), Some(b)) = (lu.solve(&atu), lu.solve(&atv)) else {
        return Err(CalibError::Degenerate {
            reason: "the board hole positions are collinear".into(),
        });
    };
    // u = a0 X + a1 Y + a2 with a0 = cos/kx, a1 = -sin/kx; v = b0 X + b1 Y + b2 with
    // b0 = sin/ky, b1 = cos/ky.
    let kx = 1.0 / a[0].hypot(a[1]);
    let ky = 1.0 / b[0].hypot(b[1]);
    let alpha = 0.5 * ((-a[1]).atan2(a[0]) + b[0].atan2(b[1]));
    if !(kx.is_finite() && ky.is_finite() && alpha.is_finite()) {
        return Err(CalibError::Degenerate {
            reason: "the hole centres do not span the board".into(),
        });
    }
    Ok(CameraParameters {
        kx: MmPerPixel(kx),
        ky: MmPerPixel(ky),
        alpha: Radians(alpha),
        x0: Millimetres(a[2] * kx),
        y0: Millimetres(b[2] * ky),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::Board;

    #[test]
    fn exact_centres_give_the_parameters_back() {
        let truth = CameraParameters {
            kx: MmPerPixel(0.0216),
            ky: MmPerPixel(0.0218),
            alpha: Radians(0.05),
            x0: Millimetres(0.3),
            y0: Millimetres(-0.2),
        };
        let b = Board::paper();
        let uv = b.holes.map(|q| truth.project(q));
        let fit = least_squares(&uv, &b.holes).unwrap();
        assert!((fit.params.kx.value() / 0.0216 - 1.0).abs() < 1e-12);
        assert!((fit.params.ky.value() / 0.0218 - 1.0).abs() < 1e-12);
        assert!((fit.params.alpha.value() - 0.05).abs() < 1e-12);
        assert!((fit.params.x0.value() - 0.3).abs() < 1e-12);
        assert!((fit.params.y0.value() + 0.2).abs() < 1e-12);
        assert!(fit.sigma_px < 1e-9);
    }
}
