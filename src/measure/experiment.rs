//! The paper's experiment (Section 5, Fig. 18, Table 1), end to end on the simulated cell.
//!
//! Steps (paper numbering):
//! 1. render the calibration board as the true camera sees it (board on the spindle);
//! 2. calibrate k_x, k_y, alpha, x0, y0 and the hand-eye from that image (least squares);
//! 3. "clamp the ball drill": the drill axis differs from the mandril axis by a tool-change
//!    offset (seeded, `tool_change_sigma_mm` per axis);
//! 4. move the calibrated camera TCP to the nominal position of each of six reference holes;
//! 5. feature search, then measure (non-iterative and iterative);
//! 6. move the drill TCP to the measured hole position;
//! 7. a simulated laser tracker measures the optical target in the hole and points along the
//!    ball-drill axis; a total-least-squares line is fitted ([`crate::axis::fit_line`], the
//!    line fit of `verify-axis`);
//! 8. the distance from the target to that line is the measurement error (Table 1).
//!
//! The same run is repeated with a conventional camera-CS hand-eye calibration (eq. 4): the
//! camera CS estimated with pose errors `(delta, eps)` (as from a robot-motion hand-eye method)
//! and then offset by the object distance, so that its camera TCP is off by
//! `(delta_x + z eps_y, delta_y - z eps_x)`: the Abbe error shows next to the camera-TCP result.
//!
//! Cell: the six nominal holes are the paper's Table 1 target centres (laser-tracker frame = world
//! = robot base), the drilling direction is Table 1's mean drill-axis direction; the workpiece is
//! installed with a seeded rigid in-plane error and every hole has a seeded position error.
//!
//! Laser tracker error model: every measured coordinate carries independent N(0, sigma²) noise,
//! `tracker_sigma_mm` = 0.010 mm by default (a tracker of +-15 um + 6 um/m MPE at ~3 m, taken
//! as a 1-sigma of 10 um per coordinate); `tracker_points` points along 40 mm of the drill shank.

use super::{
    feature_search, measure_iterative, measure_once, records, IterativeConfig, Locate, Located,
    MeasureError, Measurement, Mode, SearchConfig,
};
use crate::axis::fit_line;
use crate::calib::{calibrate_image, image_identity, Board, Calibration, ImageCalibrationConfig};
use crate::camera::Camera;
use crate::detect::{self, DetectError, DetectorConfig};
use crate::equations::eq04_camera_cs_calibration_error as eq04;
use crate::equations::eq05_camera_tcp_calibration_error as eq05;
use crate::image::GreyImage;
use crate::pose::{HomogeneousMatrix, SmallPoseError, SpacePoint};
use crate::robot::{
    Pose, Robot, SimCamera, SimLight, SimRobot, SimRobotConfig, SimScene, TargetError, TrueCamera,
};
use crate::sim::ImagingConfig;
use crate::units::{Millimetres, Radians};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

/// The paper's Table 1 target centres (mm), used as the nominal reference-hole positions.
pub const TABLE1_TARGETS: [[f64; 3]; 6] = [
    [-2366.422, 1413.671, 971.788],
    [-2432.467, 1446.628, 1038.065],
    [-2299.542, 1379.751, 970.621],
    [-2365.810, 1412.536, 1036.981],
    [-2433.221, 1447.462, 973.104],
    [-2499.462, 1480.494, 1039.459],
];

/// The paper's Table 1 distances (mm), for comparison.
pub const TABLE1_DISTANCES: [f64; 6] = [0.084, 0.077, 0.079, 0.108, 0.115, 0.141];

/// Table 1's drill-axis direction of hole 1 (as printed): the drilling direction of the cell.
pub const TABLE1_AXIS: [f64; 3] = [12.699, 23.868, 0.039];

/// Settings of the simulated experiment.
#[derive(Clone, Debug)]
pub struct ExperimentConfig {
    /// Seed of every random choice (robot, workpiece, tracker, images).
    pub seed: u64,
    /// The true camera (scales, object distance, hand-eye).
    pub camera: TrueCamera,
    /// The calibration board.
    pub board: Board,
    /// Imaging of the simulated camera.
    pub imaging: ImagingConfig,
    /// Detection method.
    pub detector_method: detect::Method,
    /// Iterative measurement settings.
    pub iterative: IterativeConfig,
    /// Robot error model (its `targets` are filled in by the experiment).
    pub robot: SimRobotConfig,
    /// Reference-hole diameter, mm.
    pub hole_diameter_mm: f64,
    /// Workpiece installation error: in-plane translation (1 sigma per axis), mm.
    pub install_shift_sigma_mm: f64,
    /// Workpiece installation error: rotation about the surface normal (1 sigma), rad.
    pub install_rotation_sigma_rad: f64,
    /// Position error of each reference hole (1 sigma per in-plane axis), mm.
    pub hole_position_sigma_mm: f64,
    /// Offset of the ball-drill axis from the mandril axis after the tool change (1 sigma per
    /// in-plane axis), mm.
    pub tool_change_sigma_mm: f64,
    /// Conventional hand-eye: translation error of the estimated camera CS (1 sigma per axis), mm.
    /// Defaults 0.03 mm and 1.5 mrad: the order of robot-motion hand-eye methods with an
    /// industrial robot's motion errors (Strobl and Hirzinger 2008 report mrad-level rotation
    /// errors); z = 236.6 mm (the paper's optics) turns 1.5 mrad into 0.35 mm of Abbe error.
    pub conventional_delta_sigma_mm: f64,
    /// Conventional hand-eye: rotation error of the estimated camera CS (1 sigma per axis), rad.
    pub conventional_eps_sigma_rad: f64,
    /// Laser-tracker noise per coordinate (1 sigma), mm.
    pub tracker_sigma_mm: f64,
    /// Points measured along the drill axis.
    pub tracker_points: usize,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            camera: TrueCamera::paper(60.0, 0.35, -0.22, 0.8f64.to_radians(), 0.4e-3, -0.3e-3),
            board: Board::paper(),
            imaging: ImagingConfig::default(),
            detector_method: detect::Method::default(),
            iterative: IterativeConfig::default(),
            robot: SimRobotConfig {
                // camera pose -> drill pose moves are ~60 mm (small moves, same target);
                // moves between holes are >= 76 mm (a new target each).
                target_radius_mm: 68.0,
                // Part of the orientation error on the tool side, about the drill axis (the
                // budget's robot_eps_z_tool): the lever of the camera-to-drill offset shows.
                tool_eps_z_sigma_rad: 0.5e-3,
                ..SimRobotConfig::default()
            },
            hole_diameter_mm: 5.0,
            install_shift_sigma_mm: 0.5,
            install_rotation_sigma_rad: 0.5e-3,
            hole_position_sigma_mm: 0.01,
            tool_change_sigma_mm: 0.02,
            conventional_delta_sigma_mm: 0.03,
            conventional_eps_sigma_rad: 1.5e-3,
            tracker_sigma_mm: 0.010,
            tracker_points: 12,
        }
    }
}

impl ExperimentConfig {
    /// The true camera of the simulated cell mounted for `board`: the default experiment's
    /// camera with its mounting errors, its camera TCP moved along the drill TCP's Y axis to the
    /// board's lever L (the default camera is mounted for L = 60 mm). The console's simulated
    /// cell and `drillvision render` use it.
    pub fn true_camera_for(board: &Board) -> TrueCamera {
        let default = Self::default();
        let mut cam = default.camera;
        cam.t_d_t = Pose::from_translation(SpacePoint::new(
            0.0,
            default.board.mandril_offset.value() - board.mandril_offset.value(),
            0.0,
        )) * cam.t_d_t;
        cam
    }
}

/// What went wrong in the experiment.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// Calibration failed.
    #[error("step 2 (calibration): {0}")]
    Calibration(#[from] crate::calib::CalibError),
    /// A measurement failed.
    #[error("hole {hole} ({run}): {source}")]
    Measure {
        /// Hole number.
        hole: u32,
        /// Which run.
        run: String,
        /// The error.
        source: MeasureError,
    },
    /// Anything else (simulator, robot, tracker fit, records).
    #[error("{0}")]
    Other(String),
}

/// Errors of the calibration against the simulator's truth.
#[derive(Clone, Debug, Serialize)]
pub struct CalibrationCheck {
    /// Calibrated k_x and its relative error.
    pub kx_mm_per_px: f64,
    /// Relative error of k_x.
    pub kx_rel_error: f64,
    /// Calibrated k_y.
    pub ky_mm_per_px: f64,
    /// Relative error of k_y.
    pub ky_rel_error: f64,
    /// alpha error, mrad.
    pub alpha_error_mrad: f64,
    /// x0 error, um.
    pub x0_error_um: f64,
    /// y0 error, um.
    pub y0_error_um: f64,
    /// Board residual RMS, px.
    pub residual_rms_px: f64,
    /// XY error of the camera-TCP origin implied by the calibrated hand-eye, mm.
    pub tcp_error_mm: f64,
    /// XY error of the conventional (eq. 4) camera TCP, mm.
    pub conventional_tcp_error_mm: f64,
    /// Its Abbe part `z |eps_xy|`, mm.
    pub conventional_abbe_mm: f64,
    /// Eq. (5)'s prediction of `tcp_error_mm` from the direct calibration's pose error
    /// `E' = T_T_Test`: `|(delta'_x, delta'_y)|`, mm (equal to the simulated value).
    pub tcp_error_predicted_mm: f64,
    /// Eq. (4)'s first-order prediction of `conventional_tcp_error_mm` from the conventional
    /// calibration error `E`: `|(delta_x + z eps_y, delta_y - z eps_x)|`, mm.
    pub conventional_tcp_error_predicted_mm: f64,
    /// Eq. (4)'s bound on the gap between the exact (simulated) and first-order errors, mm.
    pub conventional_prediction_bound_mm: f64,
}

/// One hole measured and drilled in one configuration.
#[derive(Clone, Debug, Serialize)]
pub struct HoleRun {
    /// Hole number 1..6.
    pub hole: u32,
    /// `camera-tcp (eq. 5)` or `camera-cs (eq. 4)`.
    pub calibration: String,
    /// `non-iterative` or `iterative`.
    pub mode: String,
    /// Images used by the measurement (feature-search images not counted).
    pub iterations: usize,
    /// Measured deviation at the camera TCP, mm.
    pub deviation_tcp_mm: [f64; 2],
    /// Target centre as measured by the tracker, mm.
    pub target_mm: [f64; 3],
    /// Fitted drill-axis direction (unit).
    pub axis_direction: [f64; 3],
    /// A point on the fitted drill axis (centroid of the tracker points), mm.
    pub axis_point_mm: [f64; 3],
    /// Tracker distance from the target to the drill axis (the Table 1 number), mm.
    pub distance_mm: f64,
    /// The true distance (no tracker noise), mm.
    pub true_distance_mm: f64,
    /// The true hole error: the drill axis's point at the target's depth minus the target,
    /// in the X and Y axes of the drill's actual frame (no tracker noise), mm.
    pub true_error_mm: [f64; 2],
    /// The simulated robot's tool-side rotation about the drill axis at this hole, rad
    /// (simulation truth).
    pub tool_eps_z_rad: f64,
}

/// Mean and maximum distance of one configuration.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Calibration used.
    pub calibration: String,
    /// Measurement mode.
    pub mode: String,
    /// Mean tracker distance, mm.
    pub mean_distance_mm: f64,
    /// Largest tracker distance, mm.
    pub max_distance_mm: f64,
    /// Mean images per measurement.
    pub mean_iterations: f64,
}

/// The result of the experiment.
#[derive(Clone, Debug, Serialize)]
pub struct ExperimentReport {
    /// Seed used.
    pub seed: u64,
    /// The calibration from the board image.
    pub calibration: CalibrationCheck,
    /// Every hole in every configuration.
    pub runs: Vec<HoleRun>,
    /// Per configuration.
    pub summary: Vec<Summary>,
    /// The paper's Table 1 distances, mm.
    pub paper_distances_mm: [f64; 6],
    /// Software version.
    pub software_version: String,
}

fn n(sigma: f64) -> Normal<f64> {
    Normal::new(0.0, sigma.max(0.0)).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("0 is valid"))
}

/// The drilling pose `T_W_D` at the world point `at`: tool Z along the drilling direction
/// (Table 1's mean drill axis), X horizontal.
pub fn drilling_pose(at: SpacePoint) -> Pose {
    let z = Vector3::from(TABLE1_AXIS).normalize();
    let x = Vector3::z().cross(&z).normalize();
    let y = z.cross(&x);
    let m = HomogeneousMatrix::from_rows([
        [x.x, y.x, z.x, at.x],
        [x.y, y.y, z.y, at.y],
        [x.z, y.z, z.z, at.z],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    Pose::from_matrix(&m).expect("orthonormal columns built from a cross product")
}

/// The hand-eye `T_D_T` of a calibration as a pose (a computed calibration is rigid).
fn hand_eye_pose(c: &Calibration) -> Result<Pose, ExperimentError> {
    Pose::from_matrix(&HomogeneousMatrix::from_rows(c.hand_eye))
        .map_err(|e| ExperimentError::Other(format!("calibrated hand-eye: {e}")))
}

fn vector(p: SpacePoint) -> Vector3<f64> {
    Vector3::new(p.x, p.y, p.z)
}

/// The hole locator used in the experiment: the detector on the whole frame; no hole or a
/// hole cut by the border means "not in view".
pub fn detector_locator(
    method: detect::Method,
    cfg: DetectorConfig,
) -> impl FnMut(&GreyImage) -> Result<Option<Located>, String> {
    move |img: &GreyImage| match detect::detect(img, method, &cfg) {
        Ok(d) => Ok(Some(Located {
            centre: d.center,
            rms_px: d.rms_px.value(),
        })),
        Err(DetectError::NoHole { .. })
        | Err(DetectError::CutByBorder { .. })
        | Err(DetectError::RimHidden { .. }) => Ok(None),
        Err(e) => Err(e.to_string()),
    }
}

/// Runs the experiment. Writes nothing: the `experiment` command writes the files of `--out`.
pub fn run(
    cfg: &ExperimentConfig,
) -> Result<(ExperimentReport, Calibration, GreyImage, records::Records), ExperimentError> {
    let other = |e: &dyn std::fmt::Display| ExperimentError::Other(e.to_string());
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let r_w_d = drilling_pose(SpacePoint::default());
    let t_w_b = Pose::identity();
    let cam = cfg.camera;

    // Steps 1-2: the board image and the calibration (eq. 5, camera TCP directly).
    let board_robot = SimRobot::new(cfg.robot.clone(), Pose::identity()).map_err(|e| other(&e))?;
    let mut board_cam = SimCamera::new(
        cam,
        SimScene::Board(cfg.board.clone()),
        cfg.imaging,
        t_w_b,
        board_robot,
        SimLight::default(),
        cfg.seed ^ 0xB0A2D,
    );
    let board_image = board_cam.grab().map_err(|e| other(&e))?.image;
    let ical = ImageCalibrationConfig {
        detector_method: cfg.detector_method,
        ..ImageCalibrationConfig::default()
    };
    let cal = calibrate_image(
        &board_image,
        &cfg.board,
        &ical,
        image_identity("simulated board image", &board_image),
    )?;

    // Truth of the calibration: T_T_I = T_D_T^-1 T_D_I (eq. 6 for T_D_I).
    let t_t_i = cam.t_t_i(cfg.board.mandril_offset);
    let he = hand_eye_pose(&cal)?;
    // The direct calibration's error E' (eq. 5): the estimated camera TCP in the true one.
    let e_direct = SmallPoseError::of_pose(&(cam.t_d_t.inverse() * he));
    let tcp_err = e_direct.delta().xy().norm().0;

    // The conventional hand-eye (eq. 4): camera CS estimated with (delta, eps), then offset.
    let (nd, ne) = (
        n(cfg.conventional_delta_sigma_mm),
        n(cfg.conventional_eps_sigma_rad),
    );
    let delta = [
        nd.sample(&mut rng),
        nd.sample(&mut rng),
        nd.sample(&mut rng),
    ];
    let eps = [
        ne.sample(&mut rng),
        ne.sample(&mut rng),
        ne.sample(&mut rng),
    ];
    let e_conv = SmallPoseError::new(delta.map(Millimetres), eps.map(Radians));
    let z = Millimetres(cam.z0);
    // T_D_Test = T_D_C * T_C_Test, T_C_Test of eq. (4) composed exactly.
    let t_d_t_conv = cam.t_d_c() * eq04::estimated_tcp_exact(&e_conv, z);
    let mut cal_conv = cal.clone();
    cal_conv.hand_eye = t_d_t_conv.matrix().rows;
    let conv_err = (cam.t_d_t.inverse() * t_d_t_conv)
        .translation_part()
        .xy()
        .norm()
        .0;
    let check = CalibrationCheck {
        kx_mm_per_px: cal.kx_mm_per_px,
        kx_rel_error: cal.kx_mm_per_px / cam.kx - 1.0,
        ky_mm_per_px: cal.ky_mm_per_px,
        ky_rel_error: cal.ky_mm_per_px / cam.ky - 1.0,
        alpha_error_mrad: (cal.alpha_rad - cam.alpha(cfg.board.mandril_offset)) * 1e3,
        x0_error_um: (cal.x0_mm - t_t_i.translation_part().x) * 1e3,
        y0_error_um: (cal.y0_mm - t_t_i.translation_part().y) * 1e3,
        residual_rms_px: cal.residual_rms_px,
        tcp_error_mm: tcp_err,
        tcp_error_predicted_mm: eq05::measurement_error_first_order(&e_direct).norm().0,
        conventional_tcp_error_mm: conv_err,
        conventional_tcp_error_predicted_mm: eq04::measurement_error_first_order(&e_conv, z)
            .norm()
            .0,
        conventional_prediction_bound_mm: eq04::measurement_error_bound(&e_conv, z).0,
        conventional_abbe_mm: eq04::abbe_terms(&e_conv, z).norm().0,
    };

    // The workpiece: installation error (rigid, in the surface plane) and hole errors.
    let (ns, nr, nh) = (
        n(cfg.install_shift_sigma_mm),
        n(cfg.install_rotation_sigma_rad),
        n(cfg.hole_position_sigma_mm),
    );
    let axis = |x: f64, y: f64, z: f64| vector(r_w_d.rotate_vector(SpacePoint::new(x, y, z)));
    let (ex, ey, normal) = (
        axis(1.0, 0.0, 0.0),
        axis(0.0, 1.0, 0.0),
        axis(0.0, 0.0, 1.0),
    );
    let centroid = TABLE1_TARGETS
        .iter()
        .fold(Vector3::zeros(), |a, p| a + Vector3::from(*p))
        / 6.0;
    let shift = ex * ns.sample(&mut rng) + ey * ns.sample(&mut rng);
    let install_angle = normal * nr.sample(&mut rng);
    let rot = Pose::from_rotation_vector(
        [install_angle.x, install_angle.y, install_angle.z].map(Radians),
        SpacePoint::default(),
    );
    let actual: Vec<Vector3<f64>> = TABLE1_TARGETS
        .iter()
        .map(|p| {
            let v = Vector3::from(*p) - centroid;
            let v = vector(rot.rotate_vector(SpacePoint::new(v.x, v.y, v.z))) + centroid + shift;
            v + ex * nh.sample(&mut rng) + ey * nh.sample(&mut rng)
        })
        .collect();
    let scene = SimScene::Workpiece(
        actual
            .iter()
            .map(|p| ([p.x, p.y, p.z], cfg.hole_diameter_mm))
            .collect(),
    );

    // Robot: one error per reference hole (target centre between the camera and drill poses).
    let (rd, re) = (n(cfg.robot.delta_sigma_mm), n(cfg.robot.eps_sigma_rad));
    // The tool-side rotations from a stream of their own: the other draws of the cell are
    // those of a robot without them.
    let mut tool_rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x7001_E752);
    let rt = n(cfg.robot.tool_eps_z_sigma_rad);
    let targets: Vec<TargetError> = TABLE1_TARGETS
        .iter()
        .map(|p| {
            let mid = Vector3::from(*p) + ey * (0.5 * cfg.board.mandril_offset.value());
            TargetError {
                centre: mid.into(),
                error: {
                    let delta = [
                        rd.sample(&mut rng),
                        rd.sample(&mut rng),
                        rd.sample(&mut rng),
                    ];
                    let eps = [
                        re.sample(&mut rng),
                        re.sample(&mut rng),
                        re.sample(&mut rng),
                    ];
                    SmallPoseError::new(delta.map(Millimetres), eps.map(Radians))
                },
                tool_eps_z: Radians(rt.sample(&mut tool_rng)),
            }
        })
        .collect();
    let robot_cfg = SimRobotConfig {
        targets,
        seed: cfg.seed ^ 0x0B07,
        ..cfg.robot.clone()
    };
    // Step 3: the ball drill's axis relative to the mandril axis (drill TCP frame).
    let nt = n(cfg.tool_change_sigma_mm);
    let tool = Pose::from_translation(SpacePoint::new(
        nt.sample(&mut rng),
        nt.sample(&mut rng),
        0.0,
    ));
    let tracker_seed = rng.next_u64_compat();

    let detector_cfg = DetectorConfig::default();
    let mut runs = Vec::new();
    let mut recs = records::Records::default();
    //= spec/measurement.md#experiment
    //# The experiment MUST run the same cell, seed and holes with the camera-TCP calibration (equation 5)
    //# and with a conventional camera-CS calibration (equation 4), so that the two can be compared.
    let configs = [
        ("camera-tcp (eq. 5)", &cal),
        ("camera-cs (eq. 4)", &cal_conv),
    ];
    for (ci, (cal_name, c)) in configs.iter().enumerate() {
        for (mi, mode) in [Mode::Iterative, Mode::NonIterative].iter().enumerate() {
            let start = Pose::from_translation(SpacePoint::new(
                TABLE1_TARGETS[0][0],
                TABLE1_TARGETS[0][1],
                TABLE1_TARGETS[0][2] + 500.0,
            ));
            let mut robot = SimRobot::new(robot_cfg.clone(), start).map_err(|e| other(&e))?;
            let mut camera = SimCamera::new(
                cam,
                scene.clone(),
                cfg.imaging,
                t_w_b,
                robot.clone(),
                SimLight::default(),
                cfg.seed ^ ((ci as u64) << 8 | mi as u64),
            );
            let mut tracker_rng = ChaCha8Rng::seed_from_u64(tracker_seed ^ ((ci * 2 + mi) as u64));
            let mut locate = detector_locator(cfg.detector_method, detector_cfg.clone());
            for (h, nominal) in TABLE1_TARGETS.iter().enumerate() {
                let hole = h as u32 + 1;
                let run_name = format!("{cal_name}, {}", mode.name());
                let wrap = |source: MeasureError| ExperimentError::Measure {
                    hole,
                    run: run_name.clone(),
                    source,
                };
                // Step 4: calibrated camera TCP to the nominal hole.
                let t_w_h = drilling_pose(SpacePoint::new(nominal[0], nominal[1], nominal[2]));
                let reference = t_w_b.inverse() * t_w_h * hand_eye_pose(c)?.inverse();
                robot.move_to(&reference).map_err(|e| wrap(e.into()))?;
                // Step 5: feature search, then the measurement (relative to the nominal pose).
                let search = SearchConfig {
                    step_mm: 10.0,
                    rings: 2,
                };
                feature_search(
                    &mut camera,
                    &mut robot,
                    c,
                    &search,
                    &mut locate as &mut Locate<'_>,
                )
                .map_err(wrap)?;
                let m: Measurement = match mode {
                    Mode::Iterative => measure_iterative(
                        &mut camera,
                        &mut robot,
                        c,
                        &t_w_b,
                        &reference,
                        &cfg.iterative,
                        &mut locate,
                    ),
                    Mode::NonIterative => {
                        robot.move_to(&reference).map_err(|e| wrap(e.into()))?;
                        measure_once(&mut camera, &robot, c, &t_w_b, &mut locate)
                    }
                }
                .map_err(wrap)?;
                // Step 6: drill TCP to the measured hole.
                let [hx, hy, hz] = m.hole_world;
                let drill = t_w_b.inverse() * drilling_pose(SpacePoint::new(hx, hy, hz));
                robot.move_to(&drill).map_err(|e| wrap(e.into()))?;
                // Steps 7-8: laser tracker.
                let axis_pose = t_w_b * robot.actual_pose() * tool;
                let o = vector(axis_pose.translation_part());
                let d = vector(axis_pose.rotate_vector(SpacePoint::new(0.0, 0.0, 1.0)));
                let nt = n(cfg.tracker_sigma_mm);
                let mut noisy = |v: Vector3<f64>| {
                    SpacePoint::new(
                        v.x + nt.sample(&mut tracker_rng),
                        v.y + nt.sample(&mut tracker_rng),
                        v.z + nt.sample(&mut tracker_rng),
                    )
                };
                let k = cfg.tracker_points.max(2);
                let pts: Vec<SpacePoint> = (0..k)
                    .map(|i| noisy(o - d * (5.0 + 35.0 * i as f64 / (k - 1) as f64)))
                    .collect();
                let target_true = actual[h];

                let target = noisy(target_true);
                //= spec/measurement.md#experiment
                //# The experiment MUST compute the error of each hole as the distance from the laser-tracker
                //# target to the total-least-squares line fitted to the tracker points on the drill axis.
                let fit = fit_line(&pts).map_err(|e| other(&e))?;
                let distance = fit.line.distance_to(target).value();
                let true_distance = (target_true - o).cross(&d).norm();
                // Drill axis minus target, in the drill frame's X and Y.
                let local = axis_pose.inverse().transform_point(SpacePoint::new(
                    target_true.x,
                    target_true.y,
                    target_true.z,
                ));
                let true_error = [-local.x, -local.y];
                let dir = fit.line.direction();
                let sign = if dir.x * d.x + dir.y * d.y + dir.z * d.z < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                runs.push(HoleRun {
                    hole,
                    calibration: cal_name.to_string(),
                    mode: mode.name().to_string(),
                    iterations: m.iterations,
                    deviation_tcp_mm: [m.deviation_tcp.x, m.deviation_tcp.y],
                    target_mm: [target.x, target.y, target.z],
                    axis_direction: [sign * dir.x, sign * dir.y, sign * dir.z],
                    axis_point_mm: [fit.line.point().x, fit.line.point().y, fit.line.point().z],
                    distance_mm: distance,
                    true_distance_mm: true_distance,
                    true_error_mm: true_error,
                    tool_eps_z_rad: robot_cfg.targets[h].tool_eps_z.0,
                });
                if ci == 0 {
                    recs.records.push(records::Record::from_measurement(
                        &m,
                        hole,
                        &format!("R{hole}"),
                        *nominal,
                        c,
                    ));
                }
            }
        }
    }
    let mut summary = Vec::new();
    for (cal_name, _) in configs.iter() {
        for mode in [Mode::Iterative, Mode::NonIterative] {
            let sel: Vec<&HoleRun> = runs
                .iter()
                .filter(|r| r.calibration == *cal_name && r.mode == mode.name())
                .collect();
            let k = sel.len().max(1) as f64;
            summary.push(Summary {
                calibration: cal_name.to_string(),
                mode: mode.name().to_string(),
                mean_distance_mm: sel.iter().map(|r| r.distance_mm).sum::<f64>() / k,
                max_distance_mm: sel.iter().map(|r| r.distance_mm).fold(0.0, f64::max),
                mean_iterations: sel.iter().map(|r| r.iterations as f64).sum::<f64>() / k,
            });
        }
    }
    Ok((
        ExperimentReport {
            seed: cfg.seed,
            calibration: check,
            runs,
            summary,
            paper_distances_mm: TABLE1_DISTANCES,
            software_version: crate::SOFTWARE_VERSION.to_string(),
        },
        cal,
        board_image,
        recs,
    ))
}

/// A small extension so the tracker seed is drawn from the same stream.
trait NextU64 {
    fn next_u64_compat(&mut self) -> u64;
}

impl NextU64 for ChaCha8Rng {
    fn next_u64_compat(&mut self) -> u64 {
        use rand::Rng;
        self.next_u64()
    }
}

impl ExperimentReport {
    /// The readable table (Table 1 form, with the other configurations beside it).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let c = &self.calibration;
        s.push_str(&format!(
            "drillvision experiment: Zhu et al. (2014) Section 5 on the simulated cell (seed {})\n\n",
            self.seed
        ));
        s.push_str("Steps 1-2, calibration from the rendered board image (least squares):\n");
        s.push_str(&format!(
            "  k_x {:.7} mm/px (rel. error {:+.1e}), k_y {:.7} mm/px (rel. error {:+.1e})\n",
            c.kx_mm_per_px, c.kx_rel_error, c.ky_mm_per_px, c.ky_rel_error
        ));
        s.push_str(&format!(
            "  alpha error {:+.4} mrad, x0 error {:+.3} um, y0 error {:+.3} um, board residual {:.4} px RMS\n",
            c.alpha_error_mrad, c.x0_error_um, c.y0_error_um, c.residual_rms_px
        ));
        s.push_str(&format!(
            "  camera TCP error: {:.4} mm (camera-TCP calibration, eq. 5) vs {:.4} mm (camera-CS \
             calibration, eq. 4; its Abbe term z*eps alone is {:.4} mm)\n\n",
            c.tcp_error_mm, c.conventional_tcp_error_mm, c.conventional_abbe_mm
        ));
        s.push_str(
            "Steps 4-8, six reference holes, distance from the target to the drill axis (mm):\n",
        );
        s.push_str(
            "hole | target centre (tracker)        | drill axis direction / point (eq. 5, iterative)          | eq.5 iter | eq.5 non-it | eq.4 iter | eq.4 non-it | images | paper\n",
        );
        for h in 1..=6u32 {
            let get = |cal: &str, mode: &str| {
                self.runs
                    .iter()
                    .find(|r| r.hole == h && r.calibration.starts_with(cal) && r.mode == mode)
            };
            let (Some(a), Some(b), Some(cc), Some(d)) = (
                get("camera-tcp", "iterative"),
                get("camera-tcp", "non-iterative"),
                get("camera-cs", "iterative"),
                get("camera-cs", "non-iterative"),
            ) else {
                continue;
            };
            s.push_str(&format!(
                "{h:4} | ({:9.3}, {:8.3}, {:8.3}) | ({:.4}, {:.4}, {:.4})/({:9.3}, {:8.3}, {:8.3}) | {:9.3} | {:11.3} | {:9.3} | {:11.3} | {:6} | {:5.3}\n",
                a.target_mm[0], a.target_mm[1], a.target_mm[2],
                a.axis_direction[0], a.axis_direction[1], a.axis_direction[2],
                a.axis_point_mm[0], a.axis_point_mm[1], a.axis_point_mm[2],
                a.distance_mm, b.distance_mm, cc.distance_mm, d.distance_mm, a.iterations,
                self.paper_distances_mm[(h - 1) as usize]
            ));
        }
        s.push('\n');
        for m in &self.summary {
            s.push_str(&format!(
                "  {:20} {:13}: mean {:.3} mm, max {:.3} mm, {:.1} images per hole\n",
                m.calibration, m.mode, m.mean_distance_mm, m.max_distance_mm, m.mean_iterations
            ));
        }
        s.push_str(&format!(
            "  paper Table 1 (real cell): mean {:.3} mm, max {:.3} mm; requirement +-0.5 mm\n",
            self.paper_distances_mm.iter().sum::<f64>() / 6.0,
            self.paper_distances_mm.iter().cloned().fold(0.0, f64::max)
        ));
        s
    }
}
