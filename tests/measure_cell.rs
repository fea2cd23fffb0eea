//! Measurement on the simulated cell with rendered images and the real detector.

use drillvision::calib::{calibrate_image, image_identity, Board, ImageCalibrationConfig};
use drillvision::camera::Camera;
use drillvision::detect::{self, DetectorConfig};
use drillvision::measure::experiment::detector_locator;
use drillvision::measure::{measure_iterative, measure_once, IterativeConfig};
use drillvision::pose::SpacePoint;
use drillvision::robot::{
    LightSource, Pose, SimCamera, SimLight, SimRobot, SimRobotConfig, SimScene, TrueCamera,
};
use drillvision::sim::ImagingConfig;

fn quiet() -> SimRobotConfig {
    SimRobotConfig {
        delta_sigma_mm: 0.3,
        eps_sigma_rad: 0.0,
        repeatability_mm: 0.0,
        small_move_fraction: 0.0,
        ..SimRobotConfig::default()
    }
}

#[test]
fn iterative_measurement_on_rendered_frames_reaches_the_detector_accuracy() {
    let cam = TrueCamera::paper(60.0, 0.3, -0.2, 0.015, 0.0, 0.0);
    let board = Board::paper();
    let r0 = SimRobot::new(quiet(), Pose::identity()).unwrap();
    let mut bc = SimCamera::new(
        cam,
        SimScene::Board(board.clone()),
        ImagingConfig::default(),
        Pose::identity(),
        r0,
        SimLight::default(),
        1,
    );
    let img = bc.grab().unwrap().image;
    let cal = calibrate_image(
        &img,
        &board,
        &ImageCalibrationConfig::default(),
        image_identity("b", &img),
    )
    .unwrap();

    // Hole 2 mm off the nominal position; the robot has a 0.3 mm (1 sigma) target error.
    let t_w_b = Pose::identity();
    let hole = SpacePoint::new(500.0, 300.0, 0.0);
    let nominal = SpacePoint::new(502.0, 299.0, 0.0);
    let he = cal.hand_eye;
    let reference = Pose::from_translation(SpacePoint::new(
        nominal.x - he[0][3],
        nominal.y - he[1][3],
        0.0,
    ));
    let mut robot = SimRobot::new(quiet(), reference).unwrap();
    let mut camera = SimCamera::new(
        cam,
        SimScene::Workpiece(vec![([hole.x, hole.y, hole.z], 5.0)]),
        ImagingConfig::default(),
        t_w_b,
        robot.clone(),
        SimLight::default(),
        2,
    );
    // Truth: the hole in the actual camera TCP frame at the start.
    let p_t = (t_w_b * robot.actual_pose() * cam.t_d_t)
        .inverse()
        .transform_point(hole);
    let mut locate = detector_locator(detect::Method::default(), DetectorConfig::default());
    let once = measure_once(&mut camera, &robot, &cal, &t_w_b, &mut locate).unwrap();
    let cfg = IterativeConfig {
        tolerance_mm: 0.002,
        ..IterativeConfig::default()
    };
    let m = measure_iterative(
        &mut camera,
        &mut robot,
        &cal,
        &t_w_b,
        &reference,
        &cfg,
        &mut locate,
    )
    .unwrap();
    let e_once =
        ((once.deviation_tcp.x - p_t.x).powi(2) + (once.deviation_tcp.y - p_t.y).powi(2)).sqrt();
    let e_iter = ((m.deviation_tcp.x - p_t.x).powi(2) + (m.deviation_tcp.y - p_t.y).powi(2)).sqrt();
    eprintln!(
        "non-iterative error {:.5} mm, iterative error {:.5} mm in {} images",
        e_once, e_iter, m.iterations
    );
    assert!(m.iterations <= 4, "{:?}", m.history);
    // 0.002 mm = 0.1 px: the detector (~0.01 px) and the calibration (~0.05 um) are well inside.
    assert!(e_iter < 0.002, "iterative error {e_iter} mm");
    // The non-iterative error is the weak-perspective scale error: the robot's z error puts
    // the workpiece p_t.z off the calibrated object distance, scaling the deviation by
    // z0 / (z0 + p_t.z).
    let predicted = p_t.x.hypot(p_t.y) * p_t.z.abs() / (cam.z0 + p_t.z);
    eprintln!(
        "predicted non-iterative error {predicted:.5} mm (workpiece {:.3} mm off focus)",
        p_t.z
    );
    assert!(
        (e_once - predicted).abs() < 0.001,
        "non-iterative error {e_once} vs {predicted} mm"
    );
}

#[test]
fn light_exposure_and_gain_act_on_the_simulated_frames() {
    let cam = TrueCamera::paper(60.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let robot = SimRobot::new(quiet(), Pose::identity()).unwrap();
    let mut light = SimLight::default();
    let imaging = ImagingConfig::ideal(1296, 966, drillvision::image::BitDepth::Eight);
    let mut c = SimCamera::new(
        cam,
        SimScene::Workpiece(vec![]),
        imaging,
        Pose::identity(),
        robot,
        light.clone(),
        3,
    );
    let mean = |c: &mut SimCamera| {
        let f = c.grab().unwrap();
        f.image.pixels().iter().map(|&p| p as f64).sum::<f64>() / f.image.pixels().len() as f64
    };
    let full = mean(&mut c);
    light.set_intensity(0.5).unwrap();
    let half = mean(&mut c);
    assert!((half / full - 0.5).abs() < 0.01, "{half} vs {full}");
    c.set_exposure_us(4000.0).unwrap();
    let back = mean(&mut c);
    assert!((back / full - 1.0).abs() < 0.01, "{back} vs {full}");
    c.set_gain_db(-6.0).unwrap_err();
    assert!(c.set_exposure_us(f64::NAN).is_err());
}
