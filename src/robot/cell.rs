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
use crate::equations::eq03_weak_perspective::PinholeCamera;
use crate::pose::SpacePoint;
use crate::units::{Millimetres, PixelPoint, Radians};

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
    /// The paper's camera ([`crate::optics::Optics::PAPER`]): 1296 x 966 px, 28 mm x 21 mm
    /// field at the object distance of its 35 mm lens (z0 = 236.6 mm), mounted beside the spindle so that the camera TCP is `(dx, -L + dy)` in `D`
    /// with a rotation `gamma` about the optical axis and tilts `tilt_x`, `tilt_y` (rad).
    pub fn paper(l: f64, dx: f64, dy: f64, gamma: f64, tilt_x: f64, tilt_y: f64) -> Self {
        let rotation =
            |v: [f64; 3]| Pose::from_rotation_vector(v.map(Radians), SpacePoint::default());
        let t_d_t = Pose::from_translation(SpacePoint::new(dx, -l + dy, 0.0))
            * rotation([0.0, 0.0, gamma])
            * rotation([tilt_x, tilt_y, 0.0]);
        let optics = crate::optics::Optics::PAPER;
        Self {
            kx: optics.kx_mm_per_px,
            ky: optics.ky_mm_per_px,
            z0: optics.object_distance_mm(),
            width: optics.width_px,
            height: optics.height_px,
            t_d_t,
        }
    }

    /// The true `T_T_I` of eq. (7): the board's intermediate frame (eq. 6, mandril offset
    /// `l`) in the true camera TCP, what the calibration's alpha, x0, y0 estimate.
    pub fn t_t_i(&self, l: Millimetres) -> Pose {
        self.t_d_t.inverse()
            * crate::equations::eq06_drill_to_intermediate::drill_tcp_to_intermediate(l)
    }

    /// The true alpha of eq. (7), rad: `atan2(R_10, R_00)` of [`TrueCamera::t_t_i`] (its Z
    /// axis is the drill axis up to the camera's small tilts).
    pub fn alpha(&self, l: Millimetres) -> f64 {
        let r = self.t_t_i(l).rotation_matrix();
        r[1][0].atan2(r[0][0])
    }

    /// The camera CS in the drill TCP frame, `T_D_C = T_D_T * T_T_C`.
    pub fn t_d_c(&self) -> Pose {
        self.t_d_t * Pose::along_z(Millimetres(-self.z0))
    }

    /// The true camera as a pinhole of the verified core (`eq03_weak_perspective::PinholeCamera`)
    /// with focal length `z0` and pixel pitch `k_x`, `k_y`: the scales are `k_x`, `k_y` at the
    /// object distance `z0`.
    fn pinhole(&self) -> Option<PinholeCamera> {
        PinholeCamera::new(
            Millimetres(self.z0),
            Millimetres(self.kx),
            Millimetres(self.ky),
        )
        .ok()
    }

    /// The pixel at which a point given in the drill TCP frame is imaged (full-image pixels),
    /// or `None` behind the camera.
    pub fn project_drill(&self, p_d: SpacePoint) -> Option<PixelPoint> {
        let p_c = self.t_d_c().inverse().transform_point(p_d);
        if p_c.z <= 1e-6 {
            return None;
        }
        let offset = self.pinhole()?.project(p_c).ok()?;
        Some(PixelPoint::image_centre(self.width, self.height) + offset)
    }

    /// The local magnification factor `z0 / z` of a point given in the drill TCP frame.
    pub fn magnification_drill(&self, p_d: SpacePoint) -> f64 {
        let p_c = self.t_d_c().inverse().transform_point(p_d);
        self.z0 / p_c.z
    }

    /// The pixel at which a world point is imaged when the drill TCP is actually at
    /// `t_b_d_actual`, with the robot base at `t_w_b`.
    pub fn project_world(
        &self,
        t_w_b: &Pose,
        t_b_d_actual: &Pose,
        p_w: SpacePoint,
    ) -> Option<PixelPoint> {
        let p_d = (*t_w_b * *t_b_d_actual).inverse().transform_point(p_w);
        self.project_drill(p_d)
    }
}

/// What the simulated camera looks at.
#[derive(Clone, Debug, PartialEq)]
pub enum SimScene {
    /// The calibration board mounted on the spindle (fixed in the drill TCP frame, array centre
    /// at `(0, -L)`, board plane = drill TCP XY plane): the robot pose does not matter.
    Board(crate::calib::Board),
    /// A workpiece: reference holes (centre in world mm, diameter mm) on a surface
    /// perpendicular to the tool Z axis.
    Workpiece(Vec<([f64; 3], f64)>),
}

/// Nominal exposure of the simulated camera, us (relative exposure 1 in the simulator).
pub const SIM_NOMINAL_EXPOSURE_US: f64 = 2000.0;

/// The simulated camera of the cell: renders, through [`crate::sim`], what the real camera
/// sees for the robot's *actual* pose, the true camera and the true hand-eye. Exposure (relative
/// to [`SIM_NOMINAL_EXPOSURE_US`]), gain (dB) and the light's intensity scale the image.
#[derive(Clone, Debug)]
pub struct SimCamera {
    /// The true camera.
    pub camera: TrueCamera,
    /// What is in front of it.
    pub scene: SimScene,
    /// Imaging settings (blur, noise, texture, ...); width and height follow `camera`.
    pub imaging: crate::sim::ImagingConfig,
    /// `T_W_B`: the robot base in the world.
    pub t_w_b: Pose,
    robot: super::SimRobot,
    light: super::SimLight,
    exposure_us: f64,
    gain_db: f64,
    seed: u64,
    frames: u64,
}

impl SimCamera {
    /// A simulated camera on `robot`, lit by `light`, with noise seeded by `seed`.
    pub fn new(
        camera: TrueCamera,
        scene: SimScene,
        imaging: crate::sim::ImagingConfig,
        t_w_b: Pose,
        robot: super::SimRobot,
        light: super::SimLight,
        seed: u64,
    ) -> Self {
        Self {
            camera,
            scene,
            imaging,
            t_w_b,
            robot,
            light,
            exposure_us: SIM_NOMINAL_EXPOSURE_US,
            gain_db: 0.0,
            seed,
            frames: 0,
        }
    }

    /// The true image ellipses of the scene's holes for the robot's actual pose (hole index
    /// order), `None` for holes behind the camera.
    pub fn truth(&self) -> Vec<Option<crate::sim::TrueEllipse>> {
        use crate::units::Pixels;
        let cam = &self.camera;
        let ellipse = |p_d: SpacePoint, d: f64| -> Option<crate::sim::TrueEllipse> {
            let c = cam.project_drill(p_d)?;
            let m = cam.magnification_drill(p_d);
            let (a, b) = (0.5 * d * m / cam.kx, 0.5 * d * m / cam.ky);
            crate::sim::TrueEllipse::new(c, Pixels(a), Pixels(b), Radians(0.0)).ok()
        };
        match &self.scene {
            SimScene::Board(board) => board
                .holes
                .iter()
                .map(|q| {
                    ellipse(
                        SpacePoint::new(q.x, q.y - board.mandril_offset.value(), 0.0),
                        board.hole_diameter.value(),
                    )
                })
                .collect(),
            SimScene::Workpiece(holes) => {
                let t_d_w = (self.t_w_b * self.robot.actual_pose()).inverse();
                holes
                    .iter()
                    .map(|(p, d)| {
                        ellipse(t_d_w.transform_point(SpacePoint::new(p[0], p[1], p[2])), *d)
                    })
                    .collect()
            }
        }
    }
}

impl crate::camera::Camera for SimCamera {
    fn grab(&mut self) -> Result<crate::camera::Frame, crate::camera::CameraError> {
        use crate::camera::CameraError;
        let (w, h) = (self.camera.width as f64, self.camera.height as f64);
        // Only holes near the view are handed to the renderer.
        let ellipses: Vec<crate::sim::TrueEllipse> = self
            .truth()
            .into_iter()
            .flatten()
            .filter(|e| {
                let r = e.semi_major.value();
                e.centre.u > -r && e.centre.u < w + r && e.centre.v > -r && e.centre.v < h + r
            })
            .collect();
        let mut imaging = self.imaging;
        imaging.width = self.camera.width;
        imaging.height = self.camera.height;
        imaging.exposure *= self.exposure_us / SIM_NOMINAL_EXPOSURE_US
            * super::LightSource::intensity(&self.light).max(1e-3);
        imaging.gain *= 10f64.powf(self.gain_db / 20.0);
        let seed = self
            .seed
            .wrapping_add(self.frames.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let r = crate::sim::render_ellipses(
            &ellipses,
            &crate::sim::Disturbances::none(),
            &imaging,
            seed,
        )
        .map_err(|e| CameraError::Driver(format!("simulator: {e}")))?;
        self.frames += 1;
        Ok(crate::camera::Frame {
            image: r.image,
            frame_id: self.frames,
            timestamp_ns: 0,
        })
    }

    fn set_exposure_us(&mut self, exposure_us: f64) -> Result<f64, crate::camera::CameraError> {
        if !(exposure_us.is_finite() && exposure_us > 0.0 && exposure_us <= 1e6) {
            return Err(crate::camera::CameraError::InvalidParameter {
                name: "exposure_us",
                value: exposure_us,
                reason: "must be in (0, 1e6] us".into(),
            });
        }
        self.exposure_us = exposure_us;
        Ok(exposure_us)
    }

    fn exposure_us(&self) -> Result<f64, crate::camera::CameraError> {
        Ok(self.exposure_us)
    }

    fn set_gain_db(&mut self, gain_db: f64) -> Result<f64, crate::camera::CameraError> {
        if !(gain_db.is_finite() && (0.0..=24.0).contains(&gain_db)) {
            return Err(crate::camera::CameraError::InvalidParameter {
                name: "gain_db",
                value: gain_db,
                reason: "must be in [0, 24] dB".into(),
            });
        }
        self.gain_db = gain_db;
        Ok(gain_db)
    }

    fn gain_db(&self) -> Result<f64, crate::camera::CameraError> {
        Ok(self.gain_db)
    }
}
