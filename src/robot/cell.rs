//! The geometry of the simulated cell: where the real camera sees a point, for the robot's
//! actual pose and the true (not calibrated) camera parameters and hand-eye.
//!
//! Frames: `W` world, `B` robot base, `D` drill TCP, `C` camera CS, `T` camera TCP = `C` moved
//! by the object distance `z0` along its optical axis (`T_C_T` = translation (0, 0, z0)).
//! Projection: pinhole with the scales `k_x, k_y` (mm/px) defined at the object distance `z0`:
//! a point at `(x, y, z)` in `C` is imaged at `u = u_c + x z0 / (k_x z)`,
//! `v = v_c + y z0 / (k_y z)`. On the plane `z = z0` (the camera TCP's XY plane) this is exactly
//! the weak-perspective model of eq. (3); off that plane the magnification changes as `z0/z`.

use super::Pose;
use crate::units::PixelPoint;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

/// The true camera of the cell.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TrueCamera {
    /// Scale along u at the object distance, mm/px.
    pub kx: f64,
    /// Scale along v at the object distance, mm/px.
    pub ky: f64,
    /// Object distance `z0` (camera CS origin to the camera TCP), mm.
    pub z0: f64,
    /// Image width, px.
    pub width: usize,
    /// Image height, px.
    pub height: usize,
    /// The true hand-eye `T_D_T`: the camera TCP in the drill TCP frame.
    pub t_d_t: Pose,
}

impl TrueCamera {
    /// The paper's camera: 1296 x 966 px, 28 mm x 21 mm field of view at z0 = 88 mm (18 degrees,
    /// 35 mm lens), mounted beside the spindle so that the camera TCP is `(dx, -L + dy)` in `D`
    /// with a rotation `gamma` about the optical axis and tilts `tilt_x`, `tilt_y` (rad).
    pub fn paper(l: f64, dx: f64, dy: f64, gamma: f64, tilt_x: f64, tilt_y: f64) -> Self {
        let rot = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, gamma))
            * UnitQuaternion::from_scaled_axis(Vector3::new(tilt_x, tilt_y, 0.0));
        Self {
            kx: 0.0216,
            ky: 0.02174,
            z0: 88.0,
            width: 1296,
            height: 966,
            t_d_t: Pose::from_parts(Translation3::new(dx, -l + dy, 0.0), rot),
        }
    }

    /// The camera CS in the drill TCP frame, `T_D_C = T_D_T * T_T_C`.
    pub fn t_d_c(&self) -> Pose {
        self.t_d_t * Pose::translation(0.0, 0.0, -self.z0)
    }

    /// The pixel at which a point given in the drill TCP frame is imaged (full-image pixels),
    /// or `None` behind the camera.
    pub fn project_drill(&self, p_d: Point3<f64>) -> Option<PixelPoint> {
        let p_c = self.t_d_c().inverse() * p_d;
        if p_c.z <= 1e-6 {
            return None;
        }
        let c = PixelPoint::image_centre(self.width, self.height);
        let s = self.z0 / p_c.z;
        Some(PixelPoint::new(
            c.u + p_c.x * s / self.kx,
            c.v + p_c.y * s / self.ky,
        ))
    }

    /// The local magnification factor `z0 / z` of a point given in the drill TCP frame.
    pub fn magnification_drill(&self, p_d: Point3<f64>) -> f64 {
        let p_c = self.t_d_c().inverse() * p_d;
        self.z0 / p_c.z
    }

    /// The pixel at which a world point is imaged when the drill TCP is actually at
    /// `t_b_d_actual`, with the robot base at `t_w_b`.
    pub fn project_world(
        &self,
        t_w_b: &Pose,
        t_b_d_actual: &Pose,
        p_w: Point3<f64>,
    ) -> Option<PixelPoint> {
        let p_d = (t_w_b * t_b_d_actual).inverse() * p_w;
        self.project_drill(p_d)
    }
}
