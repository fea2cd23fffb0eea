//! The robot link over KUKAVARPROXY's protocol against the simulated controller
//! (spec/robot-link.md): a full iterative measurement, a connection dropped mid-move, malformed
//! replies, a controller that stops answering, refused moves.

mod geometry_cell;
use geometry_cell::{calibration, BlankCamera};

use drillvision::image::GreyImage;
use drillvision::measure::{measure_iterative, IterativeConfig, Located};
use drillvision::pose::SpacePoint;
use drillvision::robot::kuka::controller::ControllerConfig;
use drillvision::robot::kuka::{
    status, ControllerFaults, KukaRobot, LinkConfig, LinkError, SimController,
};
use drillvision::robot::{Pose, Robot, RobotError, SimRobot, SimRobotConfig, TrueCamera};
use std::time::{Duration, Instant};

fn tr(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_translation(SpacePoint::new(x, y, z))
}

fn cam() -> TrueCamera {
    TrueCamera::paper(60.0, 0.4, -0.3, 0.012, 0.0, 0.0)
}

fn start_pose() -> Pose {
    tr(1000.0, 560.0, 800.0)
}

fn sim_robot(seed: u64) -> SimRobot {
    SimRobot::new(
        SimRobotConfig {
            seed,
            ..SimRobotConfig::default()
        },
        start_pose(),
    )
    .unwrap()
}

fn fast(config: ControllerConfig) -> ControllerConfig {
    ControllerConfig {
        move_duration: Duration::from_millis(2),
        ..config
    }
}

fn serve(robot: &SimRobot, faults: ControllerFaults) -> SimController {
    SimController::start(
        robot.clone(),
        "127.0.0.1:0",
        fast(ControllerConfig::default().with_faults(faults)),
    )
    .unwrap()
}

fn link(controller: &SimController) -> KukaRobot {
    KukaRobot::connect(
        LinkConfig::new(controller.address().to_string())
            .with_reply_timeout(Duration::from_millis(300))
            .with_move_timeout(Duration::from_secs(5))
            .with_poll_interval(Duration::from_millis(1)),
    )
    .unwrap()
}

/// The iterative measurement of a hole 0.7 mm, -0.4 mm off its nominal position, with `robot`;
/// `seen` is the simulated robot whose actual pose the camera sees.
fn servo(robot: &mut dyn Robot, seen: &SimRobot) -> drillvision::measure::Measurement {
    let c = cam();
    let cal = calibration(&c);
    let t_w_b = tr(100.0, 200.0, 0.0);
    let hole = SpacePoint::new(1100.7, 699.6, 800.0);
    let mut locate = |_: &GreyImage| {
        Ok(Some(Located {
            centre: c.project_world(&t_w_b, &seen.actual_pose(), hole).unwrap(),
            rms_px: 0.0,
        }))
    };
    measure_iterative(
        &mut BlankCamera(1296, 966),
        robot,
        &cal,
        &t_w_b,
        &start_pose(),
        &IterativeConfig::default(),
        &mut locate,
    )
    .unwrap()
}

#[test]
fn an_iterative_measurement_over_the_link_equals_the_one_on_the_robot_itself() {
    // The same simulated robot (same seed, same draws) once directly, once behind the
    // simulated controller: the results differ only by the link's rounding of the targets
    // (0.1 um, 1e-6 degrees).
    let mut direct = sim_robot(5);
    let seen = direct.clone();
    let want = servo(&mut direct, &seen);
    let behind = sim_robot(5);
    let controller = serve(&behind, ControllerFaults::none());
    let mut kuka = link(&controller);
    let got = servo(&mut kuka, &behind);
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let (w, g) = (want.deviation_tcp, got.deviation_tcp);
    assert!(
        d([w.x, w.y], [g.x, g.y]) < 1e-3,
        "direct {w:?}, over the link {g:?}"
    );
    assert_eq!(got.iterations, want.iterations);
    // Each servo move is one command and one executed move.
    assert!(controller.moves() >= 1);
    assert_eq!(controller.moves(), direct.moves());
    assert_eq!(controller.command_writes(), controller.moves());
}

#[test]
fn a_connection_dropped_after_the_command_does_not_command_the_move_twice() {
    //= spec/robot-link.md#move-handshake
    //= type=test
    //# After a lost connection the link MUST read the command number before writing it
    //# again, so that no move is commanded twice.
    //= spec/robot-link.md#move-handshake
    //= type=test
    //# A read that fails because the connection was lost MUST be sent again on a new
    //# connection, up to the configured number of attempts; a timeout MUST NOT be retried.
    let robot = sim_robot(1);
    let controller = serve(
        &robot,
        ControllerFaults {
            drop_after_first_command: true,
            ..ControllerFaults::none()
        },
    );
    let mut kuka = link(&controller);
    let target = start_pose() * tr(1.5, -2.0, 0.0);
    kuka.move_to(&target).unwrap();
    assert_eq!(controller.command_writes(), 1);
    assert_eq!(controller.moves(), 1);
    assert_eq!(robot.moves(), 1);
    let there = kuka.pose().unwrap();
    assert!((there.inverse() * target).translation_part().norm().0 < 1e-4);
    // The link is usable afterwards, on the new connection.
    kuka.move_to(&start_pose()).unwrap();
    assert_eq!((controller.command_writes(), controller.moves()), (2, 2));
}

#[test]
fn a_malformed_reply_is_a_protocol_error_naming_the_variable_and_nothing_moves() {
    //= spec/robot-link.md#wire-format
    //= type=test
    //# A reply whose body ends inside a field it announces, or that lacks the three status bytes,
    //# MUST be refused as a protocol error.
    let robot = sim_robot(1);
    let controller = serve(
        &robot,
        ControllerFaults {
            malformed_replies_to: Some("DV_ACK".into()),
            ..ControllerFaults::none()
        },
    );
    let mut kuka = link(&controller);
    let err = kuka
        .move_to(&(start_pose() * tr(1.0, 0.0, 0.0)))
        .unwrap_err();
    assert!(
        matches!(&err, RobotError::Link(LinkError::Protocol { variable, .. }) if variable == "DV_ACK"),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("malformed reply") && msg.contains("DV_ACK"),
        "{msg}"
    );
    assert_eq!(controller.command_writes(), 0);
    assert_eq!(robot.moves(), 0);
}

#[test]
fn a_reply_to_another_message_is_refused_naming_both_ids() {
    //= spec/robot-link.md#wire-format
    //= type=test
    //# A reply whose message id differs from the request's MUST be refused as a protocol error
    //# naming both ids.
    let robot = sim_robot(1);
    let controller = serve(
        &robot,
        ControllerFaults {
            reply_id_offset: 7,
            ..ControllerFaults::none()
        },
    );
    let err = KukaRobot::connect(LinkConfig::new(controller.address().to_string())).unwrap_err();
    let msg = err.to_string();
    // The first request has id 0, its reply id 7.
    assert!(
        matches!(err, LinkError::Protocol { .. }) && msg.contains("id 7") && msg.contains("had 0"),
        "{msg}"
    );
}

#[test]
fn a_controller_that_stops_answering_ends_in_a_timeout_in_bounded_time() {
    //= spec/robot-link.md#move-handshake
    //= type=test
    //# Every request MUST end within the reply timeout, and every move within the move
    //# timeout, with an error naming the controller's address and what was awaited.
    // Requests: 1 `$POS_ACT` at connect; the move reads DV_ACK (2) and DV_CMD (3), writes
    // DV_TARGET (4) and DV_CMD (5), then polls DV_ACK (6). A silent controller applies nothing
    // it does not answer.
    for (silent_after, commanded) in [(5, 1), (4, 0), (3, 0)] {
        let robot = sim_robot(1);
        let controller = serve(
            &robot,
            ControllerFaults {
                silent_after: Some(silent_after),
                ..ControllerFaults::none()
            },
        );
        let mut kuka = link(&controller);
        let t0 = Instant::now();
        let err = kuka
            .move_to(&(start_pose() * tr(1.0, 0.0, 0.0)))
            .unwrap_err();
        let took = t0.elapsed();
        let msg = err.to_string();
        assert!(
            matches!(err, RobotError::Link(LinkError::Timeout { .. })),
            "{silent_after}: {msg}"
        );
        assert!(msg.contains(&controller.address().to_string()), "{msg}");
        assert!(msg.contains("waited for"), "{msg}");
        // One reply timeout (300 ms), not one per retry; generous bound for a loaded machine.
        assert!(took < Duration::from_secs(3), "{silent_after}: {took:?}");
        assert!(
            took >= Duration::from_millis(250),
            "{silent_after}: {took:?}"
        );
        assert_eq!(controller.command_writes(), commanded, "{silent_after}");
    }
}

#[test]
fn a_move_that_is_never_acknowledged_ends_at_the_move_timeout() {
    let robot = sim_robot(1);
    let slow = ControllerConfig {
        move_duration: Duration::from_millis(1500),
        ..ControllerConfig::default()
    };
    let controller = SimController::start(robot.clone(), "127.0.0.1:0", slow).unwrap();
    let mut kuka = KukaRobot::connect(
        LinkConfig::new(controller.address().to_string())
            .with_move_timeout(Duration::from_millis(200))
            .with_poll_interval(Duration::from_millis(5)),
    )
    .unwrap();
    let t0 = Instant::now();
    let err = kuka
        .move_to(&(start_pose() * tr(1.0, 0.0, 0.0)))
        .unwrap_err();
    assert!(t0.elapsed() < Duration::from_secs(3));
    let msg = err.to_string();
    assert!(
        msg.contains("DV_ACK = 1") && msg.contains("end of the move"),
        "{msg}"
    );
    // A second move is refused while the first one runs: nothing is commanded twice.
    //= spec/robot-link.md#move-handshake
    //= type=test
    //# A move MUST be requested only when the command number equals the acknowledged
    //# number (no move in progress), by writing the target before the command number.
    let busy = kuka.move_to(&start_pose()).unwrap_err();
    assert!(
        matches!(
            busy,
            RobotError::Link(LinkError::Busy { command: 1, ack: 0 })
        ),
        "{busy}"
    );
    assert_eq!(controller.command_writes(), 1);
    drop(controller);
}

#[test]
fn a_move_beyond_the_programs_limit_is_refused_with_its_status_and_the_robot_stays() {
    //= spec/robot-link.md#move-handshake
    //= type=test
    //# A non-zero status after a move MUST be reported as a controller error with its
    //# code.
    //= spec/robot-link.md#simulated-controller
    //= type=test
    //# The simulated program MUST check the target against DV_MAX_MOVE before moving, and
    //# MUST write the status before the acknowledgement.
    let robot = sim_robot(1);
    let controller = serve(&robot, ControllerFaults::none());
    let mut kuka = link(&controller);
    let err = kuka
        .move_to(&(start_pose() * tr(60.0, 0.0, 0.0)))
        .unwrap_err();
    assert!(
        matches!(err, RobotError::Link(LinkError::MoveFailed { code }) if code == status::TOO_FAR),
        "{err}"
    );
    assert!(err.to_string().contains("DV_MAX_MOVE"), "{err}");
    assert_eq!(robot.moves(), 0);
    let here = kuka.pose().unwrap();
    assert!((here.inverse() * start_pose()).translation_part().norm().0 < 1e-4);
}

#[test]
fn writes_the_program_does_not_declare_or_of_the_wrong_type_are_refused() {
    //= spec/robot-link.md#simulated-controller
    //= type=test
    //# The simulated controller MUST refuse writes to system variables and to names the
    //# program does not declare, and writes whose value is not of the variable's type.
    let robot = sim_robot(1);
    let controller = serve(&robot, ControllerFaults::none());
    let kuka = link(&controller);
    for (name, value) in [
        ("$POS_ACT", "{X 0, Y 0, Z 0, A 0, B 0, C 0}"),
        ("DV_NOPE", "1"),
        ("DV_CMD", "one"),
        ("DV_TARGET", "{X 0, Y 0}"),
    ] {
        let err = kuka.write_variable(name, value).unwrap_err();
        assert!(
            matches!(&err, LinkError::Refused { variable, .. } if variable == name),
            "{name}: {err}"
        );
    }
    assert!(matches!(
        kuka.read_variable("DV_NOPE"),
        Err(LinkError::Refused { .. })
    ));
    assert_eq!(controller.command_writes(), 0);
    assert_eq!(robot.moves(), 0);
}

#[test]
fn a_controller_that_is_gone_is_a_connection_error_after_bounded_retries() {
    let robot = sim_robot(1);
    let controller = serve(&robot, ControllerFaults::none());
    let address = controller.address().to_string();
    let kuka = link(&controller);
    controller.stop();
    let t0 = Instant::now();
    let err = kuka.pose().unwrap_err();
    assert!(t0.elapsed() < Duration::from_secs(5));
    let msg = err.to_string();
    assert!(msg.contains(&address), "{msg}");
    assert!(
        matches!(
            err,
            RobotError::Link(LinkError::Connect { .. } | LinkError::Io { .. })
        ),
        "{msg}"
    );
    let refused = KukaRobot::connect(LinkConfig::new(address.clone())).unwrap_err();
    assert!(matches!(refused, LinkError::Connect { .. }), "{refused}");
}

#[test]
fn pose_reads_the_controllers_pos_act_as_t_b_d() {
    let robot = sim_robot(1);
    let controller = serve(&robot, ControllerFaults::none());
    let kuka = link(&controller);
    let raw = kuka.read_variable("$POS_ACT").unwrap();
    assert!(
        raw.starts_with("{E6POS: X 1000.0000, Y 560.0000, Z 800.0000,"),
        "{raw}"
    );
    let p = kuka.pose().unwrap();
    assert!(
        (p.inverse() * robot.pose().unwrap())
            .translation_part()
            .norm()
            .0
            < 1e-9
    );
}

#[test]
fn a_long_running_controller_keeps_only_the_open_connections() {
    // 40 clients connect, read the pose and go: the controller holds none of them afterwards
    // (each connection's thread drops its handle when the client closes).
    let robot = sim_robot(1);
    let controller = serve(&robot, ControllerFaults::none());
    for _ in 0..40 {
        let kuka = link(&controller);
        kuka.pose().unwrap();
    }
    let t0 = Instant::now();
    while controller.open_connections() > 0 && t0.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(controller.open_connections(), 0);
    // And it still serves.
    assert!(link(&controller).pose().is_ok());
}
