//! Iterative and non-iterative measurement on the simulated cell's geometry (the hole centre is
//! computed from the robot's actual pose and the true camera; image rendering and detection
//! are exercised in `measure_cell.rs`).

mod geometry_cell;
use geometry_cell::{calibration, BlankCamera};

use drillvision::calib::Calibration;
use drillvision::image::GreyImage;
use drillvision::measure::{
    feature_search, measure_iterative, measure_once, IterativeConfig, Located, MeasureError,
    Measurement, SearchConfig,
};
use drillvision::pose::SpacePoint;
use drillvision::robot::{Pose, Robot, SimRobot, SimRobotConfig, TrueCamera};
use drillvision::units::Radians;

/// A pure translation, mm.
fn tr(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_translation(SpacePoint::new(x, y, z))
}

fn cam() -> TrueCamera {
    TrueCamera::paper(60.0, 0.4, -0.3, 0.012, 0.0, 0.0)
}

/// The workpiece hole, and a pose that puts the calibrated camera TCP at its nominal position.
fn setup(hole_offset: (f64, f64)) -> (SpacePoint, Pose, Pose) {
    let t_w_b = tr(100.0, 200.0, 0.0);
    let nominal = SpacePoint::new(1000.0, 500.0, 800.0);
    let actual = SpacePoint::new(
        nominal.x + hole_offset.0,
        nominal.y + hole_offset.1,
        nominal.z,
    );
    // Tool Z along world Z; camera TCP (approx. (0, -60) in D) at the nominal hole.
    let t_b_d = t_w_b.inverse() * tr(nominal.x, nominal.y + 60.0, nominal.z);
    (actual, t_w_b, t_b_d)
}

/// Runs the iterative measurement with `robot` on a blank camera, the hole located where the
/// true camera sees `hole` from the robot's actual pose (a clone shares the robot's state).
fn servo_on_true_hole(
    c: &TrueCamera,
    cal: &Calibration,
    t_w_b: &Pose,
    start: &Pose,
    hole: SpacePoint,
    robot: &mut SimRobot,
    cfg: &IterativeConfig,
) -> Result<Measurement, MeasureError> {
    let seen = robot.clone();
    let mut locate = |_: &GreyImage| {
        Ok(Some(Located {
            centre: c.project_world(t_w_b, &seen.actual_pose(), hole).unwrap(),
            rms_px: 0.0,
        }))
    };
    measure_iterative(
        &mut BlankCamera(1296, 966),
        robot,
        cal,
        t_w_b,
        start,
        cfg,
        &mut locate,
    )
}

#[test]
fn calibration_from_exact_centres_recovers_the_true_hand_eye() {
    let c = cam();
    let cal = calibration(&c);
    let m = c.t_d_t.matrix().rows;
    for (r, (got, want)) in cal.hand_eye.iter().zip(&m).take(2).enumerate() {
        for k in [0, 1, 3] {
            assert!((got[k] - want[k]).abs() < 1e-9, "({r},{k})");
        }
    }
}

//= spec/measurement.md#iterative-measurement
//= type=test
//# The iterative result MUST be the motion read from the robot since the reference
//# pose, expressed at the camera TCP, plus the deviation left in the last image.
#[test]
fn iterative_measurement_converges_within_four_images_to_the_robot_small_move_error() {
    let c = cam();
    let cal = calibration(&c);
    let (hole, t_w_b, start) = setup((1.2, -0.8));
    let mut robot = SimRobot::new(
        SimRobotConfig {
            seed: 11,
            ..SimRobotConfig::default()
        },
        start,
    )
    .unwrap();
    // What the hole's true deviation is in the camera TCP frame of the actual start pose:
    let truth = c.project_world(&t_w_b, &robot.actual_pose(), hole).unwrap();
    let truth_mm = cal.pixel_to_tcp(truth);
    let m = servo_on_true_hole(
        &c,
        &cal,
        &t_w_b,
        &start,
        hole,
        &mut robot,
        &IterativeConfig::default(),
    )
    .unwrap();
    assert!(
        m.iterations <= 4,
        "{} images: {:?}",
        m.iterations,
        m.history
    );
    // Error = small-move error of ~1.5 mm of motion (2e-4) + repeatability (0.01 mm per move).
    let err = m.deviation_tcp.distance(truth_mm).value();
    assert!(err < 0.05, "error {err} mm");
}

#[test]
fn non_iterative_error_grows_off_centre_as_the_magnification_says() {
    // Workpiece 1 mm farther than the calibrated object distance: the scale is off by
    // z0/(z0+1) and the non-iterative deviation by |d| / (z0 + 1).
    let c = cam();
    let cal = calibration(&c);
    let quiet = SimRobotConfig {
        delta_sigma_mm: 0.0,
        eps_sigma_rad: 0.0,
        repeatability_mm: 0.0,
        small_move_fraction: 0.0,
        ..SimRobotConfig::default()
    };
    for off in [0.5, 3.0, 8.0] {
        let (mut hole, t_w_b, start) = setup((off, 0.0));
        hole.z += 1.0; // tool Z = world Z here: the camera looks along +Z, so +Z is farther
        let robot = SimRobot::new(quiet.clone(), start).unwrap();
        // True position of the hole in the true camera TCP frame.
        let p_t = (t_w_b * robot.actual_pose() * c.t_d_t)
            .inverse()
            .transform_point(hole);
        let true_dev = p_t.x.hypot(p_t.y);
        let r2 = robot.clone();
        let mut locate = |_: &GreyImage| {
            Ok(Some(Located {
                centre: c.project_world(&t_w_b, &r2.actual_pose(), hole).unwrap(),
                rms_px: 0.0,
            }))
        };
        let mut camera = BlankCamera(1296, 966);
        let m = measure_once(&mut camera, &robot, &cal, &t_w_b, &mut locate).unwrap();
        let d = m.deviation_tcp.norm().value();
        let predicted = true_dev * (c.z0 / (c.z0 + 1.0));
        assert!(
            (d - predicted).abs() < 1e-6,
            "offset {off}: {d} vs {predicted}"
        );
        // and the iterative one is exact (the hole ends on the optical axis)
        let mut robot = SimRobot::new(quiet.clone(), start).unwrap();
        let cfg = IterativeConfig {
            safety_limit_mm: 10.0,
            ..IterativeConfig::default()
        };
        let m = servo_on_true_hole(&c, &cal, &t_w_b, &start, hole, &mut robot, &cfg).unwrap();
        let err = (m.deviation_tcp.norm().value() - true_dev).abs();
        assert!(err < 0.025, "iterative error {err} mm: {:?}", m.history);
    }
}

//= spec/measurement.md#iterative-measurement
//= type=test
//# A move longer than the safety limit, or one that would take the accumulated motion
//# beyond it, MUST NOT be commanded; the measurement MUST stop with an error.
#[test]
fn a_misdetection_beyond_the_safety_limit_never_moves_the_robot() {
    let c = cam();
    let cal = calibration(&c);
    let (_, t_w_b, start) = setup((0.0, 0.0));
    let mut robot = SimRobot::new(SimRobotConfig::default(), start).unwrap();
    let mut locate = |_: &GreyImage| {
        Ok(Some(Located {
            centre: drillvision::units::PixelPoint::new(1200.0, 100.0),
            rms_px: 0.0,
        }))
    };
    let cfg = IterativeConfig {
        safety_limit_mm: 3.0,
        ..IterativeConfig::default()
    };
    let err = measure_iterative(
        &mut BlankCamera(1296, 966),
        &mut robot,
        &cal,
        &t_w_b,
        &start,
        &cfg,
        &mut locate,
    )
    .unwrap_err();
    assert!(matches!(err, MeasureError::SafetyLimit { .. }), "{err}");
    assert_eq!(robot.moves(), 0);
}

//= spec/measurement.md#iterative-measurement
//= type=test
//# A deviation that does not shrink as the commanded move predicts MUST stop the
//# measurement with an error saying that the robot does not follow.
#[test]
fn a_robot_that_does_not_move_as_commanded_is_detected() {
    let c = cam();
    let cal = calibration(&c);
    let (hole, t_w_b, start) = setup((1.0, 0.5));
    let mut robot = SimRobot::new(SimRobotConfig::default(), start).unwrap();
    robot.set_motion_scale(0.0); // stuck
    let cfg = IterativeConfig::default();
    let err = servo_on_true_hole(&c, &cal, &t_w_b, &start, hole, &mut robot, &cfg).unwrap_err();
    assert!(
        matches!(err, MeasureError::RobotNotFollowing { .. }),
        "{err}"
    );
}

//= spec/measurement.md#iterative-measurement
//= type=test
//# A deviation that grows from one image to the next (by more than the tolerance)
//# MUST stop the measurement with an error, without moving the robot again.
#[test]
fn a_robot_moving_the_wrong_way_makes_the_deviation_grow_and_stops() {
    let c = cam();
    let cal = calibration(&c);
    let (hole, t_w_b, start) = setup((1.0, 0.5));
    let mut robot = SimRobot::new(SimRobotConfig::default(), start).unwrap();
    robot.set_motion_scale(3.0); // overshoots: the deviation doubles
    let cfg = IterativeConfig::default();
    let err = servo_on_true_hole(&c, &cal, &t_w_b, &start, hole, &mut robot, &cfg).unwrap_err();
    assert!(matches!(err, MeasureError::DeviationGrows { .. }), "{err}");
    assert_eq!(robot.moves(), 1);
}

//= spec/measurement.md#non-iterative-measurement
//= type=test
//# An image whose size differs from the calibrated image size MUST be refused.
#[test]
fn wrong_image_size_and_no_hole_are_errors() {
    let c = cam();
    let cal = calibration(&c);
    let (_, t_w_b, start) = setup((0.0, 0.0));
    let robot = SimRobot::new(SimRobotConfig::default(), start).unwrap();
    let mut locate = |_: &GreyImage| Ok(None);
    let err = measure_once(
        &mut BlankCamera(640, 480),
        &robot,
        &cal,
        &t_w_b,
        &mut locate,
    )
    .unwrap_err();
    assert!(matches!(err, MeasureError::ImageSize { .. }), "{err}");
    let err = measure_once(
        &mut BlankCamera(1296, 966),
        &robot,
        &cal,
        &t_w_b,
        &mut locate,
    )
    .unwrap_err();
    assert!(matches!(err, MeasureError::NoHole), "{err}");
}

//= spec/measurement.md#feature-search
//= type=test
//# The search step MUST be smaller than the field of view minus the hole diameter.
//= spec/measurement.md#feature-search
//= type=test
//# A search that visits every position of its bounded pattern without seeing a hole MUST
//# end with an error and the robot back at the start pose.
#[test]
fn feature_search_finds_a_hole_outside_the_view_or_fails_cleanly() {
    let c = cam();
    let cal = calibration(&c);
    let (hole, t_w_b, start) = setup((25.0, -14.0));
    let mut robot = SimRobot::new(SimRobotConfig::default(), start).unwrap();
    let r2 = robot.clone();
    let mut locate = |_: &GreyImage| {
        let p = c.project_world(&t_w_b, &r2.actual_pose(), hole).unwrap();
        // "fully in view": the 5 mm hole (about 116 px radius) inside the frame
        let inside = p.u > 120.0 && p.u < 1175.0 && p.v > 120.0 && p.v < 845.0;
        Ok(inside.then_some(Located {
            centre: p,
            rms_px: 0.0,
        }))
    };
    let bad = SearchConfig {
        step_mm: 30.0,
        rings: 2,
    };
    assert!(matches!(
        feature_search(
            &mut BlankCamera(1296, 966),
            &mut robot,
            &cal,
            &bad,
            &mut locate
        ),
        Err(MeasureError::InvalidConfig { .. })
    ));
    let cfg = SearchConfig {
        step_mm: 12.0,
        rings: 3,
    };
    let found = feature_search(
        &mut BlankCamera(1296, 966),
        &mut robot,
        &cal,
        &cfg,
        &mut locate,
    )
    .unwrap();
    assert!(found.images > 1);
    let cfg = SearchConfig {
        step_mm: 5.0,
        rings: 1,
    };
    robot.move_to(&start).unwrap();
    let err = feature_search(
        &mut BlankCamera(1296, 966),
        &mut robot,
        &cal,
        &cfg,
        &mut locate,
    )
    .unwrap_err();
    assert!(
        matches!(err, MeasureError::SearchFailed { positions: 9, .. }),
        "{err}"
    );
    assert_eq!(robot.pose().unwrap(), start);
}

//= spec/measurement.md#frames
//= type=test
//# A deviation measured at the camera TCP MUST be transformed to the drill TCP through the
//# hand-eye matrix T_D_T, and to the world frame through the robot pose T_B_D and T_W_B.
#[test]
fn non_iterative_world_position_is_the_true_hole_for_an_exact_robot() {
    let c = cam();
    let cal = calibration(&c);
    let quiet = SimRobotConfig {
        delta_sigma_mm: 0.0,
        eps_sigma_rad: 0.0,
        repeatability_mm: 0.0,
        small_move_fraction: 0.0,
        ..SimRobotConfig::default()
    };
    let (hole, t_w_b, start) = setup((2.0, -1.5));
    // a rotated tool: the frames must still compose
    let start = start
        * Pose::from_rotation_vector(
            [Radians(0.0), Radians(0.0), Radians(0.7)],
            SpacePoint::default(),
        );
    let robot = SimRobot::new(quiet, start).unwrap();
    let r2 = robot.clone();
    let hole_on_plane = {
        // put the hole on the camera TCP plane (z of the drill TCP)
        let p_d = (t_w_b * start).inverse().transform_point(hole);
        (t_w_b * start).transform_point(SpacePoint::new(p_d.x, p_d.y, 0.0))
    };
    let mut locate = |_: &GreyImage| {
        Ok(Some(Located {
            centre: c
                .project_world(&t_w_b, &r2.actual_pose(), hole_on_plane)
                .unwrap(),
            rms_px: 0.0,
        }))
    };
    let m = measure_once(
        &mut BlankCamera(1296, 966),
        &robot,
        &cal,
        &t_w_b,
        &mut locate,
    )
    .unwrap();
    let [wx, wy, wz] = m.hole_world;
    let err = SpacePoint::new(wx, wy, wz).distance(hole_on_plane).0;
    assert!(err < 1e-9, "world error {err} mm");
}
