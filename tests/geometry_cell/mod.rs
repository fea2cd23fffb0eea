//! The simulated cell without pixels, for the measurement-loop tests: a camera of blank frames
//! of the calibrated size (the tests locate the hole from the cell's geometry instead) and the
//! calibration from the true camera's exact board-hole images.
#![allow(dead_code)]

use drillvision::calib::{Board, BoardEstimator, Calibration, ImageIdentity};
use drillvision::camera::{Camera, CameraError, Frame};
use drillvision::image::GreyImage;
use drillvision::pose::SpacePoint;
use drillvision::robot::TrueCamera;

/// A camera that delivers blank frames of `width` x `height` px.
pub struct BlankCamera(pub usize, pub usize);

impl Camera for BlankCamera {
    fn grab(&mut self) -> Result<Frame, CameraError> {
        Ok(Frame {
            image: GreyImage::from_u8(self.0, self.1, &vec![0u8; self.0 * self.1]).unwrap(),
            frame_id: 0,
            timestamp_ns: 0,
        })
    }
    fn set_exposure_us(&mut self, e: f64) -> Result<f64, CameraError> {
        Ok(e)
    }
    fn exposure_us(&self) -> Result<f64, CameraError> {
        Ok(1000.0)
    }
    fn set_gain_db(&mut self, g: f64) -> Result<f64, CameraError> {
        Ok(g)
    }
    fn gain_db(&self) -> Result<f64, CameraError> {
        Ok(0.0)
    }
}

/// Calibration from the exact board-hole images of the true camera (board L = 60 mm).
pub fn calibration(cam: &TrueCamera) -> Calibration {
    let b = Board::paper();
    let centres: Vec<_> = b
        .holes
        .iter()
        .map(|q| {
            cam.project_drill(SpacePoint::new(q.x, q.y - 60.0, 0.0))
                .unwrap()
        })
        .collect();
    Calibration::from_centres(
        &centres,
        cam.width,
        cam.height,
        &b,
        BoardEstimator::LeastSquares,
        2.0,
        ImageIdentity::of_bytes("geometry", b"exact"),
    )
    .unwrap()
}
