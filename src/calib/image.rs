//! Calibration from one image of the board: find the hole regions, detect each hole's centre
//! with the detector ([`crate::detect`]), then [`Calibration::from_centres`].

use super::{Board, BoardEstimator, CalibError, Calibration, ImageIdentity};
use crate::detect::{self, DetectorConfig};
use crate::image::GreyImage;
use crate::units::PixelPoint;
use sha2::{Digest, Sha256};

/// Settings of a calibration from an image.
#[derive(Clone, Debug)]
pub struct ImageCalibrationConfig {
    /// How the parameters are computed.
    pub method: BoardEstimator,
    /// Hole detection method.
    pub detector_method: detect::Method,
    /// Detector settings.
    pub detector: DetectorConfig,
    /// Largest accepted per-hole residual, px (a larger one is a misplaced-hole error).
    pub max_residual_px: f64,
}

impl Default for ImageCalibrationConfig {
    fn default() -> Self {
        Self {
            method: BoardEstimator::LeastSquares,
            detector_method: detect::Method::default(),
            detector: DetectorConfig::default(),
            max_residual_px: super::file::DEFAULT_MAX_RESIDUAL_PX,
        }
    }
}

/// The identity of an in-memory image: SHA-256 of its size, bit depth and pixels.
pub fn image_identity(label: &str, image: &GreyImage) -> ImageIdentity {
    let mut h = Sha256::new();
    h.update((image.width() as u64).to_le_bytes());
    h.update((image.height() as u64).to_le_bytes());
    h.update(image.max_value().to_le_bytes());
    for p in image.pixels() {
        h.update(p.to_le_bytes());
    }
    ImageIdentity {
        path: label.to_string(),
        sha256: h.finalize().iter().map(|b| format!("{b:02x}")).collect(),
    }
}

/// Detects the board holes of `image`: one detection per hole region (full-image pixels,
/// raster order of the regions).
pub fn detect_board_detections(
    image: &GreyImage,
    cfg: &ImageCalibrationConfig,
) -> Result<Vec<detect::HoleDetection>, CalibError> {
    let regions = detect::find_hole_regions(image, &cfg.detector)
        .map_err(|e| CalibError::Image(format!("finding the board holes: {e}")))?;
    let mut found = Vec::with_capacity(regions.len());
    for c in &regions {
        let d = detect::detect_in_region(image, c.region, cfg.detector_method, &cfg.detector)
            .map_err(|e| {
                CalibError::Image(format!(
                    "hole near ({:.0}, {:.0}) px: {e}",
                    c.approx_center.u, c.approx_center.v
                ))
            })?;
        found.push(d);
    }
    Ok(found)
}

/// Detects the board holes of `image` (full-image pixel centres, raster order).
pub fn detect_board_holes(
    image: &GreyImage,
    cfg: &ImageCalibrationConfig,
) -> Result<Vec<PixelPoint>, CalibError> {
    Ok(detect_board_detections(image, cfg)?
        .iter()
        .map(|d| d.center)
        .collect())
}

/// Calibrates from one image of the board; `identity` names the image in the result.
pub fn calibrate_image(
    image: &GreyImage,
    board: &Board,
    cfg: &ImageCalibrationConfig,
    identity: ImageIdentity,
) -> Result<Calibration, CalibError> {
    let centres = detect_board_holes(image, cfg)?;
    Calibration::from_centres(
        &centres,
        image.width(),
        image.height(),
        board,
        cfg.method,
        cfg.max_residual_px,
        identity,
    )
}
