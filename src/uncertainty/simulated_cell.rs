//! The budget of the simulated cell: the vision error model's inputs derived from the
//! experiment's own error parameters ([`ExperimentConfig`]), so that the model and the simulated
//! cell are fed from one source and can be compared (spec/uncertainty.md#model-against-the-simulated-cell).
//!
//! Each input names the field of the experiment it comes from. Sources the simulation does
//! not have (board manufacturing errors, relief, focus, tilts, thermal drift, registration of
//! the drill-TCP axes) are zero there, so they are constants here. The model's distributions
//! are those of the simulation (normal where the simulation draws normals).

use super::vision::{Budget, CalibrationMethod};
use super::BudgetError;
use crate::measure::experiment::ExperimentConfig;
use std::fmt::Write;

/// The detector's centre repeatability on the simulator's frames, px (1 sigma per axis): a
/// round bound of the default method's centre RMS over the sweep's original categories (at
/// most 0.0117 px: README, "Accuracy against the simulator's truth", asserted by
/// `tests/detect_accuracy.rs`), which are the kind of frames the simulated experiment renders.
/// Its effect on the hole error is below 0.5 um (0.02 px x 0.0216 mm/px).
pub const SIMULATED_DETECTOR_SD_PX: f64 = 0.02;

/// The budget file (TOML text) of the simulated cell of `cfg` for `calibration`, in
/// iterative mode with `iterations` servo images.
pub fn budget_toml(
    cfg: &ExperimentConfig,
    calibration: CalibrationMethod,
    iterations: u32,
) -> String {
    let cam = &cfg.camera;
    let l = cfg.board.mandril_offset.value();
    // x0, y0 and alpha of eq. (7): the board's intermediate frame in the true camera TCP.
    let alpha = cam.alpha(cfg.board.mandril_offset);
    let centre = cam.t_t_i(cfg.board.mandril_offset).translation_part();
    let pitch = cfg.board.pitch_x.value();
    let det = SIMULATED_DETECTOR_SD_PX;
    let robot = &cfg.robot;
    let conventional = calibration == CalibrationMethod::Conventional;
    let cal = match calibration {
        CalibrationMethod::Direct => "direct",
        CalibrationMethod::Conventional => "conventional",
    };
    let mut s = String::new();
    let _ = writeln!(s, "title = \"The simulated cell of `drillvision experiment` (seeded errors of ExperimentConfig)\"");
    let _ = writeln!(s, "[model]");
    let _ = writeln!(s, "calibration = \"{cal}\"");
    let _ = writeln!(s, "mode = \"iterative\"");
    let _ = writeln!(s, "iterations = {iterations}");
    let _ = writeln!(s, "object_distance_mm = {}", cam.z0);
    let _ = writeln!(s, "scale_mm_per_px = {}", 0.5 * (cam.kx + cam.ky));
    let _ = writeln!(s, "board_pitch_mm = {pitch}");
    let _ = writeln!(s, "mandril_offset_mm = {l}");
    let _ = writeln!(s, "alpha_rad = {alpha}");
    let _ = writeln!(s, "array_centre_mm = [{}, {}]", centre.x, centre.y);
    // The hole's offset before the servo: the robot's per-target translation error (the
    // workpiece's installation and hole errors are what is measured, not errors of it).
    let _ = writeln!(s, "hole_offset_mm = [{0}, {0}]", robot.delta_sigma_mm);
    let _ = writeln!(s, "hole_radius_mm = {}", 0.5 * cfg.hole_diameter_mm);
    let _ = writeln!(s, "tolerance_radius_mm = 0.5");
    let _ = writeln!(s, "coverage = 0.95");
    let mut input = |name: &str, sd: f64, unit: &str, source: &str| {
        let _ = writeln!(
            s,
            "[[input]]\nname = \"{name}\"\ndistribution = \"normal\"\nmean = 0.0\nsd = {sd}\nunit = \"{unit}\"\nsource = \"{source}\""
        );
    };
    let none = "not in the simulation: zero";
    input(
        "detector_noise_u",
        det,
        "px",
        "SIMULATED_DETECTOR_SD_PX: the detector on the simulator's frames",
    );
    input("detector_noise_v", det, "px", "SIMULATED_DETECTOR_SD_PX");
    input("detector_bias_u", 0.0, "px", none);
    input("detector_bias_v", 0.0, "px", none);
    input("board_pitch_rel", 0.0, "1", "the simulated board is exact");
    // The span of eq. (12) over the board's rows: the difference of two 3-hole means.
    let span = det * (2.0f64 / 3.0).sqrt();
    input(
        "calib_span_noise_u",
        span,
        "px",
        "detector noise on the board's holes (2/3 of a hole's variance)",
    );
    input("calib_span_noise_v", span, "px", "same");
    // u5 of eq. (9) as the mean of nine holes in the least-squares fit.
    let mut centre_sd = det / 3.0;
    let mut alpha_sd = det * cfg.camera.kx / (pitch * 6f64.sqrt());
    let mut centre_source = "detector noise on the nine board holes (their mean)".to_string();
    if conventional {
        // The conventional hand-eye's camera-CS translation error moves the camera TCP by
        // delta: the same lever as an error of x0, y0.
        centre_sd = (centre_sd.powi(2) + (cfg.conventional_delta_sigma_mm / cam.kx).powi(2)).sqrt();
        alpha_sd = (alpha_sd.powi(2) + cfg.conventional_eps_sigma_rad.powi(2)).sqrt();
        centre_source =
            "conventional_delta_sigma_mm over k_x, with the board's detector noise".into();
    }
    input("calib_centre_noise_u", centre_sd, "px", &centre_source);
    input("calib_centre_noise_v", centre_sd, "px", &centre_source);
    input(
        "calib_alpha",
        alpha_sd,
        "rad",
        if conventional {
            "conventional_eps_sigma_rad (about the optical axis), with the board's detector noise"
        } else {
            "detector noise on the board's rows"
        },
    );
    input(
        "board_mandril_offset",
        0.0,
        "mm",
        "the simulated board is exact",
    );
    input("board_mandril_x", 0.0, "mm", "the simulated board is exact");
    input(
        "runout_x",
        cfg.tool_change_sigma_mm,
        "mm",
        "tool_change_sigma_mm: the ball drill's axis after the tool change",
    );
    input(
        "runout_y",
        cfg.tool_change_sigma_mm,
        "mm",
        "tool_change_sigma_mm",
    );
    input("focus_z", 0.0, "mm", none);
    input("object_distance", 0.0, "mm", none);
    input(
        "relief",
        0.0,
        "mm",
        "the simulated workpiece is flat and at the camera TCP plane",
    );
    input("tilt_x", 0.0, "rad", "the simulated holes face the camera");
    input("tilt_y", 0.0, "rad", "the simulated holes face the camera");
    let he = if conventional {
        cfg.conventional_eps_sigma_rad
    } else {
        0.0
    };
    input(
        "handeye_eps_x",
        he,
        "rad",
        "conventional_eps_sigma_rad (zero for the direct calibration)",
    );
    input("handeye_eps_y", he, "rad", "conventional_eps_sigma_rad");
    input(
        "robot_eps_x",
        robot.eps_sigma_rad,
        "rad",
        "robot.eps_sigma_rad",
    );
    input(
        "robot_eps_y",
        robot.eps_sigma_rad,
        "rad",
        "robot.eps_sigma_rad",
    );
    input(
        "robot_repeatability_x",
        robot.repeatability_mm,
        "mm",
        "robot.repeatability_mm (the move to the drilling pose)",
    );
    input(
        "robot_repeatability_y",
        robot.repeatability_mm,
        "mm",
        "robot.repeatability_mm",
    );
    let shift = robot.small_move_fraction * l;
    input(
        "robot_shift_x",
        shift,
        "mm",
        "robot.small_move_fraction times L (the camera-to-drill move)",
    );
    input(
        "robot_shift_y",
        shift,
        "mm",
        "robot.small_move_fraction times L",
    );
    input(
        "servo_move_rel",
        robot.small_move_fraction,
        "1",
        "robot.small_move_fraction",
    );
    input(
        "robot_eps_z_tool",
        robot.tool_eps_z_sigma_rad,
        "rad",
        "robot.tool_eps_z_sigma_rad",
    );
    input(
        "tcp_axes_psi",
        0.0,
        "rad",
        "the simulated robot's tool frame is the board-defined one",
    );
    input(
        "servo_pose_noise_x",
        robot.repeatability_mm,
        "mm",
        "robot.repeatability_mm (the last servo move)",
    );
    input(
        "servo_pose_noise_y",
        robot.repeatability_mm,
        "mm",
        "robot.repeatability_mm",
    );
    input("handeye_thermal_l", 0.0, "mm", none);
    input("camera_tilt_drift_x", 0.0, "rad", none);
    input("camera_tilt_drift_y", 0.0, "rad", none);
    input(
        "tracker_x",
        cfg.tracker_sigma_mm,
        "mm",
        "tracker_sigma_mm (target and axis fit)",
    );
    input("tracker_y", cfg.tracker_sigma_mm, "mm", "tracker_sigma_mm");
    input(
        "target_height_tilt_x",
        0.0,
        "mm",
        "the simulated tracker measures the target at the surface",
    );
    input(
        "target_height_tilt_y",
        0.0,
        "mm",
        "the simulated tracker measures the target at the surface",
    );
    s
}

//= spec/uncertainty.md#model-against-the-simulated-cell
//# The budget derived from the simulated cell's error parameters MUST predict the per-axis
//# standard deviation of the simulated hole errors and the share of them inside its 95 %
//# circle, for both calibrations, within three standard errors of the simulated run.
/// The budget of the simulated cell of `cfg` (see [`budget_toml`]).
pub fn budget(
    cfg: &ExperimentConfig,
    calibration: CalibrationMethod,
    iterations: u32,
) -> Result<Budget, BudgetError> {
    Budget::from_toml_str(
        &budget_toml(cfg, calibration, iterations),
        "<simulated cell>",
    )
}
