//! The error model of the vision system (derived in `spec/uncertainty.md`): the XY error of
//! the drilled hole position at the drill TCP, in mm, as a function of the detector, camera,
//! calibration, workpiece and robot errors, plus the laser-tracker error of the paper's
//! verification (Table 1), and the budget file that assigns distributions to them.
//!
//! The model simulates the measurement the way the paper describes it: the hole's offset from
//! the camera TCP is imaged with the weak-perspective scale of eq. (3) as calibrated by eqs.
//! (12)-(13), read with detector noise and bias, taken to the drill TCP by the hand-eye matrix
//! of eq. (8) (`equations::eq08_hand_eye::PlanarHandEye`) built from the *estimated* parameters
//! (eqs. 9-11 with their errors), compared with the true transform; in iterative mode the
//! servo loop of Section 3 is run `n` times. The conventional calibration of eq. (4) adds
//! the Abbe terms `(z ε_y, -z ε_x)` (`equations::eq04_camera_cs_calibration_error`); the
//! direct calibration of eq. (5) does not. The residual Abbe term of a feature off the TCP
//! plane is `equations::eq01_hole_in_camera_cs::abbe_terms` with the lever Δ, and a camera
//! tilt after calibration the same with the lever z. The robot's tool-side rotation ε_z about
//! the drill axis and the registration angle ψ of the board-defined drill-TCP axes turn the
//! camera about the drill axis against the frame the robot commands in: the true eq. (8) is
//! turned by ψ + ε_z and the servo moves are seen rotated by δα + ψ + ε_z (spec/uncertainty.md,
//! "Rotation about the tool axis").

use super::distributions::{Distribution, InputSet};
use super::montecarlo::Model;
use super::BudgetError;
use crate::equations::eq08_hand_eye::{planar_sensitivities, PlanarHandEye};
use crate::equations::{eq01_hole_in_camera_cs, eq04_camera_cs_calibration_error};
use crate::pose::SmallPoseError;
use crate::units::{Millimetres, PlanePoint, Radians};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How the camera TCP was calibrated.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationMethod {
    /// The paper's direct calibration of the camera TCP (eq. 5): no Abbe term.
    Direct,
    /// Conventional hand-eye calibration of the camera CS, then offset by z (eq. 4): the
    /// orientation errors ε of the estimated camera CS act with the lever z.
    Conventional,
}

/// Non-iterative (one image) or iterative (servo until the hole is on the camera TCP).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasurementMode {
    /// One image; the offset is taken as measured.
    NonIterative,
    /// Servo `iterations` times; the robot's displacement is the result (Section 3).
    Iterative,
}

/// The fixed (non-random) parameters of the model: geometry and procedure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Direct (eq. 5) or conventional (eq. 4) calibration.
    pub calibration: CalibrationMethod,
    /// Non-iterative or iterative measurement.
    pub mode: MeasurementMode,
    /// n, servo iterations in iterative mode (>= 1; the paper: 3-4).
    pub iterations: u32,
    /// z, object distance, mm (the Abbe lever of eq. 4 and the magnification m = f/z of eq. 3).
    pub object_distance_mm: f64,
    /// k_x = k_y nominal, mm/px (eq. 12).
    pub scale_mm_per_px: f64,
    /// Board hole pitch, mm (eq. 12's Δx_i); Δu = pitch / k.
    pub board_pitch_mm: f64,
    /// L of eq. (6), mm.
    pub mandril_offset_mm: f64,
    /// α of eq. (7), rad (nominal).
    pub alpha_rad: f64,
    /// x0, y0 of eq. (9), mm (nominal position of the array centre in the camera TCP frame).
    pub array_centre_mm: [f64; 2],
    /// d0: the hole's offset from the camera TCP before measurement, mm (the robot's error at
    /// the nominal hole position).
    pub hole_offset_mm: [f64; 2],
    /// R, reference hole radius, mm (perspective eccentricity of the ellipse centre).
    pub hole_radius_mm: f64,
    /// Radius of the true-position tolerance zone, mm (the ±0.5 mm requirement: 0.5).
    pub tolerance_radius_mm: f64,
    /// Coverage probability p.
    pub coverage: f64,
}

impl ModelConfig {
    /// Checks the parameters (finite, positive where needed); the error names the key.
    pub fn validate(&self) -> Result<(), ModelConfigError> {
        let bad = |key: &'static str, value: f64, rule: &'static str| {
            Err(ModelConfigError { key, value, rule })
        };
        let pos = [
            ("object_distance_mm", self.object_distance_mm),
            ("scale_mm_per_px", self.scale_mm_per_px),
            ("board_pitch_mm", self.board_pitch_mm),
            ("hole_radius_mm", self.hole_radius_mm),
            ("tolerance_radius_mm", self.tolerance_radius_mm),
        ];
        for (key, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, v, "must be a positive finite number");
            }
        }
        let fin = [
            ("mandril_offset_mm", self.mandril_offset_mm),
            ("alpha_rad", self.alpha_rad),
            ("array_centre_mm[0]", self.array_centre_mm[0]),
            ("array_centre_mm[1]", self.array_centre_mm[1]),
            ("hole_offset_mm[0]", self.hole_offset_mm[0]),
            ("hole_offset_mm[1]", self.hole_offset_mm[1]),
        ];
        for (key, v) in fin {
            if !v.is_finite() {
                return bad(key, v, "must be finite");
            }
        }
        if !(self.coverage > 0.0 && self.coverage < 1.0) {
            return bad("coverage", self.coverage, "must be in (0, 1)");
        }
        if self.iterations == 0 || self.iterations > 100 {
            return bad("iterations", self.iterations as f64, "must be in 1..=100");
        }
        Ok(())
    }
}

/// A `[model]` parameter of a budget that is out of its range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("[model] {key} = {value} {rule}")]
pub struct ModelConfigError {
    /// The key in `[model]` (with an index for arrays: `hole_offset_mm[1]`).
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// The rule it breaks.
    pub rule: &'static str,
}

/// One input quantity of the vision model: name, unit, meaning.
#[derive(Copy, Clone, Debug)]
pub struct InputInfo {
    /// The name used in budget files.
    pub name: &'static str,
    /// The unit the budget file must state.
    pub unit: &'static str,
    /// What it is.
    pub meaning: &'static str,
}

macro_rules! inputs {
    ($($id:ident = $idx:expr, $name:literal, $unit:literal, $meaning:literal;)*) => {
        $(#[doc = $meaning] pub const $id: usize = $idx;)*
        /// The model's inputs in input-vector order.
        pub const INPUTS: &[InputInfo] = &[$(InputInfo { name: $name, unit: $unit, meaning: $meaning }),*];
    };
}

/// Indices of the inputs in the input vector.
pub mod idx {
    use super::InputInfo;
    inputs! {
        DET_NOISE_U = 0, "detector_noise_u", "px", "Detector centre noise along u in the measurement image.";
        DET_NOISE_V = 1, "detector_noise_v", "px", "Detector centre noise along v in the measurement image.";
        DET_BIAS_U = 2, "detector_bias_u", "px", "Detector centre bias along u (same in every image).";
        DET_BIAS_V = 3, "detector_bias_v", "px", "Detector centre bias along v.";
        BOARD_PITCH_REL = 4, "board_pitch_rel", "1", "Relative error of the board's nominal pitch (nominal minus true, over true): scales k_x and k_y.";
        CAL_SPAN_U = 5, "calib_span_noise_u", "px", "Mean over the 6 pairs of eq. (13) of the centre-noise difference along u, (1/6) sum over rows (n_u3 - n_u1).";
        CAL_SPAN_V = 6, "calib_span_noise_v", "px", "Same along v for k_y.";
        CAL_CENTRE_U = 7, "calib_centre_noise_u", "px", "Centre noise of hole 5 along u (x0 of eq. 9).";
        CAL_CENTRE_V = 8, "calib_centre_noise_v", "px", "Centre noise of hole 5 along v (y0 of eq. 9).";
        CAL_ALPHA = 9, "calib_alpha", "rad", "Error of alpha from eqs. (10)-(11).";
        BOARD_L = 10, "board_mandril_offset", "mm", "Manufacturing error of L (eq. 6), the mandril hole to array centre distance.";
        BOARD_X = 11, "board_mandril_x", "mm", "Manufacturing error of the mandril hole across L (eq. 6 assumes 0).";
        RUNOUT_X = 12, "runout_x", "mm", "Mandril/spindle/drill runout, X component (drill axis vs the calibrated mandril axis).";
        RUNOUT_Y = 13, "runout_y", "mm", "Runout, Y component.";
        FOCUS_Z = 14, "focus_z", "mm", "Error of the camera TCP's Z, defined at the sharpest image of the board (Section 4).";
        OBJECT_DISTANCE = 15, "object_distance", "mm", "Change of the workpiece object distance vs calibration (re-focusing at measurement).";
        RELIEF = 16, "relief", "mm", "Height of the detected hole edge above the workpiece plane (weak-perspective relief).";
        TILT_X = 17, "tilt_x", "rad", "Workpiece tilt from perpendicular about X.";
        TILT_Y = 18, "tilt_y", "rad", "Workpiece tilt from perpendicular about Y.";
        HANDEYE_EPS_X = 19, "handeye_eps_x", "rad", "Orientation error about X of a conventionally calibrated camera CS (eq. 4); unused under eq. 5.";
        HANDEYE_EPS_Y = 20, "handeye_eps_y", "rad", "Orientation error about Y of a conventionally calibrated camera CS (eq. 4).";
        ROBOT_EPS_X = 21, "robot_eps_x", "rad", "Robot orientation error about X at the measurement pose (eqs. 1-2).";
        ROBOT_EPS_Y = 22, "robot_eps_y", "rad", "Robot orientation error about Y at the measurement pose.";
        REPEAT_X = 23, "robot_repeatability_x", "mm", "Robot repeatability at the drilling pose, X.";
        REPEAT_Y = 24, "robot_repeatability_y", "mm", "Robot repeatability at the drilling pose, Y.";
        SHIFT_X = 25, "robot_shift_x", "mm", "Error of the relative move from camera TCP to drill TCP (about L), X.";
        SHIFT_Y = 26, "robot_shift_y", "mm", "Error of that move, Y.";
        SERVO_REL = 27, "servo_move_rel", "1", "Relative error of the robot's small servo moves (iterative mode) as read back from the controller.";
        TRACKER_X = 28, "tracker_x", "mm", "Laser-tracker verification error (target centre and drill-axis fit), X.";
        TRACKER_Y = 29, "tracker_y", "mm", "Laser-tracker verification error, Y.";
        ROBOT_EPS_Z = 30, "robot_eps_z_tool", "rad", "Robot orientation error about the tool (Z) axis on the tool side at the hole (a joint-6 angle error, a tool-frame error; the same at the measurement and drilling poses): it turns the camera about the drill axis, lever t of eq. (8).";
        TCP_AXES_PSI = 31, "tcp_axes_psi", "rad", "Angle about Z between the board-defined drill-TCP axes (eq. 6) and the robot's tool frame the moves are commanded in (registration error).";
        SERVO_POSE_X = 32, "servo_pose_noise_x", "mm", "Non-proportional error of the last servo move: the robot's pose noise at the pose of the last image, X (tool frame).";
        SERVO_POSE_Y = 33, "servo_pose_noise_y", "mm", "Same, Y.";
        HANDEYE_THERMAL_L = 34, "handeye_thermal_l", "mm", "Change of the camera-TCP-to-drill-TCP distance L between calibration and use (thermal growth of the end-effector).";
        CAMERA_TILT_DRIFT_X = 35, "camera_tilt_drift_x", "rad", "Tilt of the camera about X after calibration (mount drift): moves the camera TCP by the full lever z, under both calibrations.";
        CAMERA_TILT_DRIFT_Y = 36, "camera_tilt_drift_y", "rad", "Tilt of the camera about Y after calibration.";
        TARGET_TILT_X = 37, "target_height_tilt_x", "mm", "Verification geometry: the tracker target's height above the surface times the angle between the drill axis and the hole's axis, X (enters the verified error only).";
        TARGET_TILT_Y = 38, "target_height_tilt_y", "mm", "Same, Y.";
    }
    /// The number of inputs.
    pub const COUNT: usize = 39;

    /// The inputs that one calibration session shares between all the holes it measures
    /// (the board and its image, the tool change, the hand-eye and its drift, the
    /// registration of the drill-TCP axes, the detector's bias, the robot's systematic
    /// small-move scale error); the others are drawn anew for every hole. Table 1's six holes
    /// are one session (spec/uncertainty.md, "Table 1 as one draw of six").
    pub const PER_SESSION: &[usize] = &[
        DET_BIAS_U,
        DET_BIAS_V,
        BOARD_PITCH_REL,
        CAL_SPAN_U,
        CAL_SPAN_V,
        CAL_CENTRE_U,
        CAL_CENTRE_V,
        CAL_ALPHA,
        BOARD_L,
        BOARD_X,
        RUNOUT_X,
        RUNOUT_Y,
        FOCUS_Z,
        HANDEYE_EPS_X,
        HANDEYE_EPS_Y,
        SERVO_REL,
        TCP_AXES_PSI,
        HANDEYE_THERMAL_L,
        CAMERA_TILT_DRIFT_X,
        CAMERA_TILT_DRIFT_Y,
    ];
}

/// Names of the outputs.
pub const OUTPUTS: [&str; 4] = ["hole_error_x", "hole_error_y", "verified_x", "verified_y"];

/// The vision-system error model (`spec/uncertainty.md`).
///
/// Outputs (mm, drill TCP frame): the drilled-hole position error `e = (e_x, e_y)`, and
/// `e + tracker error`, what the paper's laser-tracker verification would report (Table 1
/// distances are `|e + tracker|`).
#[derive(Clone, Debug)]
pub struct VisionModel {
    cfg: ModelConfig,
    /// True hand-eye transform of eq. (8) (nominal parameters).
    true_hand_eye: PlanarHandEye,
}

impl VisionModel {
    /// The model with fixed parameters `cfg` (validated).
    pub fn new(cfg: ModelConfig) -> Result<Self, BudgetError> {
        cfg.validate().map_err(|e| BudgetError::Budget {
            path: "<model>".into(),
            message: e.to_string(),
        })?;
        let true_hand_eye = eq8(cfg.alpha_rad, cfg.array_centre_mm, cfg.mandril_offset_mm);
        Ok(Self { cfg, true_hand_eye })
    }

    /// The fixed parameters.
    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// Δu = pitch / k, the pixel distance between adjacent board holes.
    fn pitch_px(&self) -> f64 {
        self.cfg.board_pitch_mm / self.cfg.scale_mm_per_px
    }

    /// The measurement of this trial as an affine map of the true offset: the measured offset
    /// (camera TCP frame, mm) of a hole whose true offset is `d` is `gain ⊙ d + offset`
    /// (computed once per trial; the servo loop applies it n times).
    #[inline]
    fn measurement(&self, x: &[f64]) -> Measurement {
        use idx::*;
        let c = &self.cfg;
        let k = c.scale_mm_per_px;
        let z = c.object_distance_mm;
        let du = self.pitch_px();
        // Depth of the detected feature relative to the camera TCP plane.
        let delta = x[FOCUS_Z] + x[OBJECT_DISTANCE] + x[RELIEF];
        // Apparent offset d + a: eq. (1)'s Abbe terms with the lever z replaced by the residual
        // depth Δ (eq. 2 removes them exactly only for Δ = 0): `eq01::abbe_terms(ε, Δ)`.
        let robot = SmallPoseError {
            eps_x: Radians(x[ROBOT_EPS_X]),
            eps_y: Radians(x[ROBOT_EPS_Y]),
            ..SmallPoseError::ZERO
        };
        let abbe = eq01_hole_in_camera_cs::abbe_terms(&robot, Millimetres(delta));
        // A tilt γ of the camera after calibration turns its view about its projection centre,
        // z behind the camera TCP: eq. (1) with the full lever z, `eq01::abbe_terms(γ, z)`.
        let drift = SmallPoseError {
            eps_x: Radians(x[CAMERA_TILT_DRIFT_X]),
            eps_y: Radians(x[CAMERA_TILT_DRIFT_Y]),
            ..SmallPoseError::ZERO
        };
        let tilt_drift = eq01_hole_in_camera_cs::abbe_terms(&drift, Millimetres(z));
        let mut a = [abbe.x + tilt_drift.x, abbe.y + tilt_drift.y];
        if c.calibration == CalibrationMethod::Conventional {
            //= spec/uncertainty.md#calibration-alternatives
            //# Under the conventional calibration (equation 4) the measured offset MUST carry the
            //# Abbe terms (z ε_y, -z ε_x) of the estimated camera CS orientation error; under the
            //# direct calibration (equation 5) it MUST NOT.
            // eq. (4) to first order with δ = 0 (the δ of eq. 4 are the x0, y0 errors, modelled
            // through eq. 9 below): `eq04::measurement_error_first_order(ε^c, z)`.
            let cal = SmallPoseError {
                eps_x: Radians(x[HANDEYE_EPS_X]),
                eps_y: Radians(x[HANDEYE_EPS_Y]),
                ..SmallPoseError::ZERO
            };
            let e4 = eq04_camera_cs_calibration_error::measurement_error_first_order(
                &cal,
                Millimetres(z),
            );
            a[0] += e4.x;
            a[1] += e4.y;
        }
        // Tilt: foreshortening (cos θ) and the ellipse-centre eccentricity -(R²/z) sin θ cos θ.
        let (sy, cy) = x[TILT_Y].sin_cos();
        let (sx, cx) = x[TILT_X].sin_cos();
        let r2z = c.hole_radius_mm * c.hole_radius_mm / z;
        // Scale: calibrated k̂ over the true scale at the feature's depth (eq. 3: k ∝ z).
        let kx_rel = (1.0 + x[BOARD_PITCH_REL] - x[CAL_SPAN_U] / du) / (1.0 + delta / z);
        let ky_rel = (1.0 + x[BOARD_PITCH_REL] - x[CAL_SPAN_V] / du) / (1.0 + delta / z);
        Measurement {
            gain: [kx_rel * cy, ky_rel * cx],
            offset: [
                kx_rel * (a[0] * cy - r2z * sy * cy + k * (x[DET_NOISE_U] + x[DET_BIAS_U])),
                ky_rel * (a[1] * cx + r2z * sx * cx + k * (x[DET_NOISE_V] + x[DET_BIAS_V])),
            ],
        }
    }

    /// The estimated hand-eye transform (eq. 8 with the parameters of eqs. 9-11 as estimated).
    #[inline]
    fn estimated_eq8(&self, x: &[f64]) -> PlanarHandEye {
        use idx::*;
        let c = &self.cfg;
        let k = c.scale_mm_per_px;
        let du = self.pitch_px();
        // Eq. (9): x0 = k_x u5, with k_x as calibrated (board-plane scale error) and u5 noisy.
        let sx = 1.0 + x[BOARD_PITCH_REL] - x[CAL_SPAN_U] / du;
        let sy = 1.0 + x[BOARD_PITCH_REL] - x[CAL_SPAN_V] / du;
        let x0 = sx * (c.array_centre_mm[0] + k * x[CAL_CENTRE_U]);
        let y0 = sy * (c.array_centre_mm[1] + k * x[CAL_CENTRE_V]);
        eq8(c.alpha_rad + x[CAL_ALPHA], [x0, y0], c.mandril_offset_mm)
    }

    /// The true eq. (8) of this trial in the robot's commanded tool frame: the board-defined
    /// transform with L grown by the thermal change, turned by φ = ψ + ε_z about the drill
    /// axis (spec/uncertainty.md, "Rotation about the tool axis").
    #[inline]
    fn true_hole(&self, x: &[f64], d0: [f64; 2]) -> [f64; 2] {
        use idx::*;
        let c = &self.cfg;
        let board = if x[HANDEYE_THERMAL_L] == 0.0 {
            self.true_hand_eye.apply(d0)
        } else {
            eq8(
                c.alpha_rad,
                c.array_centre_mm,
                c.mandril_offset_mm + x[HANDEYE_THERMAL_L],
            )
            .apply(d0)
        };
        let phi = x[ROBOT_EPS_Z] + x[TCP_AXES_PSI];
        if phi == 0.0 {
            return board;
        }
        let (s, co) = phi.sin_cos();
        [co * board[0] - s * board[1], s * board[0] + co * board[1]]
    }
}

/// One trial's measurement: measured offset = gain ⊙ true offset + offset.
#[derive(Copy, Clone, Debug)]
struct Measurement {
    gain: [f64; 2],
    offset: [f64; 2],
}

impl Measurement {
    #[inline]
    fn apply(&self, d: [f64; 2]) -> [f64; 2] {
        [
            self.gain[0] * d[0] + self.offset[0],
            self.gain[1] * d[1] + self.offset[1],
        ]
    }
}

/// Eq. (8), `T_D_T` in the drill TCP's XY plane (`equations::eq08_hand_eye::PlanarHandEye`).
fn eq8(alpha: f64, xy0: [f64; 2], l: f64) -> PlanarHandEye {
    PlanarHandEye::new(
        Radians(alpha),
        PlanePoint::new(xy0[0], xy0[1]),
        Millimetres(l),
    )
}

impl Model for VisionModel {
    fn input_count(&self) -> usize {
        idx::COUNT
    }

    fn output_count(&self) -> usize {
        4
    }

    fn evaluate(&self, x: &[f64], y: &mut [f64]) {
        use idx::*;
        let c = &self.cfg;
        let d0 = c.hole_offset_mm;
        let estimated_hand_eye = self.estimated_eq8(x);
        let meas = self.measurement(x);
        //= spec/uncertainty.md#measurement
        //# In non-iterative mode the hole position MUST be the single measured offset taken to
        //# the drill TCP with the estimated equation (8); in iterative mode the model MUST run the
        //# servo loop n times and take the robot's commanded displacement as the result.
        let q = match c.mode {
            MeasurementMode::NonIterative => meas.apply(d0),
            MeasurementMode::Iterative => {
                // The robot moves along its estimated camera-TCP axes, rotated by δα from the
                // image axes; the commanded moves are the measured offsets; the actual moves
                // are (1 + μ) times them.
                // The camera is turned by φ = ψ + ε_z about the drill axis against the frame
                // the robot commands its moves in: the moves are seen rotated by δα + φ.
                let (s, co) = (x[CAL_ALPHA] + x[TCP_AXES_PSI] + x[ROBOT_EPS_Z]).sin_cos();
                let mu = 1.0 + x[SERVO_REL];
                let mut d = d0;
                let mut sum = [0.0, 0.0];
                for _ in 0..c.iterations {
                    let p = meas.apply(d);
                    sum[0] += p[0];
                    sum[1] += p[1];
                    // A rotation by δα of the commanded move, seen in the true TCP frame (the
                    // sign follows eq. 8's A = R(-α)).
                    d[0] -= mu * (co * p[0] + s * p[1]);
                    d[1] -= mu * (-s * p[0] + co * p[1]);
                }
                sum
            }
        };
        //= spec/uncertainty.md#drilled-hole-error
        //# The drilled-hole error MUST be the estimated equation (8) applied to the measured offset
        //# minus the true equation (8), in the robot's tool frame, applied to the true offset, plus the
        //# board's manufacturing errors, the runout and the robot's repeatability, shift and last-pose
        //# errors.
        let est = estimated_hand_eye.apply(q);
        let tru = self.true_hole(x, d0);
        // The pose noise of the last image's pose: the hole is measured from the actual pose,
        // the drill is commanded in the robot's coordinates.
        let ex =
            est[0] - tru[0] - x[BOARD_X] + x[RUNOUT_X] + x[REPEAT_X] + x[SHIFT_X] - x[SERVO_POSE_X];
        let ey =
            est[1] - tru[1] + x[BOARD_L] + x[RUNOUT_Y] + x[REPEAT_Y] + x[SHIFT_Y] - x[SERVO_POSE_Y];
        y[0] = ex;
        y[1] = ey;
        y[2] = ex + x[TRACKER_X] + x[TARGET_TILT_X];
        y[3] = ey + x[TRACKER_Y] + x[TARGET_TILT_Y];
    }

    fn sensitivities(&self, x: &[f64]) -> Option<Vec<f64>> {
        // First-order coefficients at zero input errors (spec/uncertainty.md, "Sensitivities").
        // Away from zero errors the GUM framework falls back to central differences.
        if x.iter().any(|v| *v != 0.0) {
            return None;
        }
        Some(self.sensitivities_at_zero())
    }
}

impl VisionModel {
    /// The analytic first-order sensitivity coefficients at zero input errors, 4 × 39
    /// row-major (spec/uncertainty.md#sensitivities).
    pub fn sensitivities_at_zero(&self) -> Vec<f64> {
        //= spec/uncertainty.md#sensitivities
        //# Each input alone, moved from zero by a tenth of its standard uncertainty, MUST move the
        //# output by the analytic sensitivity times that step, to within 1 % plus 1e-7 mm.
        use idx::*;
        let c = &self.cfg;
        let n = COUNT;
        let mut s = vec![0.0; 4 * n];
        let k = c.scale_mm_per_px;
        let z = c.object_distance_mm;
        let du = self.pitch_px();
        let d0 = c.hole_offset_mm;
        let [x0, y0] = c.array_centre_mm;
        let a = self.true_hand_eye.rotation;
        // ∂A/∂α · d0, ∂t/∂α, ∂t/∂x0, ∂t/∂y0 of eq. (8), from its module.
        let eq8_sens = planar_sensitivities(Radians(c.alpha_rad), PlanePoint::new(x0, y0), d0);
        let da_d0 = eq8_sens.rotation_alpha;
        let dt_da = eq8_sens.translation_alpha;
        let dt_dx0 = eq8_sens.x0;
        let dt_dy0 = eq8_sens.y0;
        // One servo move commands exactly the single measured offset: the non-iterative case.
        let iterative = c.mode == MeasurementMode::Iterative && c.iterations >= 2;
        let mut set = |j: usize, v: [f64; 2]| {
            s[j] = v[0];
            s[n + j] = v[1];
            s[2 * n + j] = v[0];
            s[3 * n + j] = v[1];
        };
        let ax = |v: [f64; 2]| -> [f64; 2] {
            [
                a[0][0] * v[0] + a[0][1] * v[1],
                a[1][0] * v[0] + a[1][1] * v[1],
            ]
        };
        let add = |p: [f64; 2], q: [f64; 2]| [p[0] + q[0], p[1] + q[1]];
        let sc = |f: f64, p: [f64; 2]| [f * p[0], f * p[1]];
        // Offset terms c of the measurement (both modes).
        set(DET_NOISE_U, ax([k, 0.0]));
        set(DET_BIAS_U, ax([k, 0.0]));
        set(DET_NOISE_V, ax([0.0, k]));
        set(DET_BIAS_V, ax([0.0, k]));
        let r2z = c.hole_radius_mm * c.hole_radius_mm / z;
        set(TILT_Y, ax([-r2z, 0.0]));
        set(TILT_X, ax([0.0, r2z]));
        if c.calibration == CalibrationMethod::Conventional {
            set(HANDEYE_EPS_Y, ax([z, 0.0]));
            set(HANDEYE_EPS_X, ax([0.0, -z]));
        }
        // Scale terms: on d0 in non-iterative mode only; on x0, y0 always (eq. 9).
        let (fx, fy) = if iterative { (0.0, 0.0) } else { (1.0, 1.0) };
        let t_pitch = add(sc(x0, dt_dx0), sc(y0, dt_dy0));
        set(BOARD_PITCH_REL, add(ax([fx * d0[0], fy * d0[1]]), t_pitch));
        set(
            CAL_SPAN_U,
            add(ax([-fx * d0[0] / du, 0.0]), sc(-x0 / du, dt_dx0)),
        );
        set(
            CAL_SPAN_V,
            add(ax([0.0, -fy * d0[1] / du]), sc(-y0 / du, dt_dy0)),
        );
        for j in [FOCUS_Z, OBJECT_DISTANCE, RELIEF] {
            set(j, ax([-fx * d0[0] / z, -fy * d0[1] / z]));
        }
        set(CAL_CENTRE_U, sc(k, dt_dx0));
        set(CAL_CENTRE_V, sc(k, dt_dy0));
        set(CAL_ALPHA, if iterative { dt_da } else { add(da_d0, dt_da) });
        if iterative {
            set(SERVO_REL, ax([-d0[0], -d0[1]]));
        }
        set(BOARD_X, [-1.0, 0.0]);
        set(BOARD_L, [0.0, 1.0]);
        for (j, v) in [
            (RUNOUT_X, [1.0, 0.0]),
            (RUNOUT_Y, [0.0, 1.0]),
            (REPEAT_X, [1.0, 0.0]),
            (REPEAT_Y, [0.0, 1.0]),
            (SHIFT_X, [1.0, 0.0]),
            (SHIFT_Y, [0.0, 1.0]),
        ] {
            set(j, v);
        }
        // Camera tilt after calibration: eq. (1) with the lever z on the measured offset.
        set(CAMERA_TILT_DRIFT_Y, ax([-z, 0.0]));
        set(CAMERA_TILT_DRIFT_X, ax([0.0, z]));
        // Rotation φ = ψ + ε_z about the drill axis: e = (I - R(φ)) w, w = t (iterative) or
        // A d0 + t (one image), so ∂e/∂φ = (w_y, -w_x).
        let t = self.true_hand_eye.translation;
        let w = if iterative { t } else { add(ax(d0), t) };
        set(ROBOT_EPS_Z, [w[1], -w[0]]);
        set(TCP_AXES_PSI, [w[1], -w[0]]);
        set(HANDEYE_THERMAL_L, [0.0, 1.0]);
        set(SERVO_POSE_X, [-1.0, 0.0]);
        set(SERVO_POSE_Y, [0.0, -1.0]);
        // Robot orientation errors ε_x, ε_y: second order (Δ ε) at zero errors: coefficient 0.
        s[2 * n + TRACKER_X] = 1.0;
        s[3 * n + TRACKER_Y] = 1.0;
        s[2 * n + TARGET_TILT_X] = 1.0;
        s[3 * n + TARGET_TILT_Y] = 1.0;
        s
    }
}

/// One input of a budget file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BudgetInput {
    /// The model input's name (see [`idx::INPUTS`]).
    pub name: String,
    /// Its distribution and parameters.
    pub distribution: Distribution,
    /// Its unit (must be the model's unit for that input).
    pub unit: String,
    /// Where the numbers come from.
    pub source: String,
}

/// A parsed and validated budget file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// A title for reports.
    pub title: String,
    /// The fixed model parameters.
    pub model: ModelConfig,
    /// The inputs, in the model's input order.
    pub inputs: Vec<BudgetInput>,
    /// Correlations between normal inputs (`[[correlation]]` tables).
    pub correlations: Vec<BudgetCorrelation>,
    /// The correlated groups built from them (slots in the model's input order).
    pub groups: Vec<super::distributions::NormalGroup>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBudget {
    title: String,
    model: toml::Spanned<ModelConfig>,
    input: Vec<toml::Spanned<RawInput>>,
    #[serde(default)]
    correlation: Vec<toml::Spanned<RawCorrelation>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCorrelation {
    a: String,
    b: String,
    r: f64,
}

/// A correlation coefficient between two normal inputs of a budget file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BudgetCorrelation {
    /// First input's name.
    pub a: String,
    /// Second input's name.
    pub b: String,
    /// The correlation coefficient r(a, b) in [-1, 1].
    pub r: f64,
}

#[derive(Deserialize)]
struct RawInput {
    name: String,
    unit: String,
    source: String,
    #[serde(flatten)]
    distribution: Distribution,
}

/// How many standard uncertainties from its estimate `probe_inputs` moves each input.
pub const PROBE_SPAN: f64 = 10.0;

/// Moves each input alone to its estimate ± [`PROBE_SPAN`] standard uncertainties (farther
/// than any Monte Carlo trial draws in practice) and requires finite model outputs under
/// both calibration methods, so that an uncertainty too large for the arithmetic (sd = 1e308)
/// is an error naming the input and its line, not a failure at some trial.
//= spec/uncertainty.md#budget-file
//# An input whose estimate plus or minus ten standard uncertainties makes the model's output
//# non-finite MUST be rejected with an error that names the input and its line.
fn probe_inputs(
    model: &ModelConfig,
    inputs: &[BudgetInput],
    lines: &[usize],
) -> Result<(), String> {
    let means: Vec<f64> = inputs.iter().map(|i| i.distribution.mean()).collect();
    let mut y = [0.0; 4];
    for method in [CalibrationMethod::Direct, CalibrationMethod::Conventional] {
        let m = VisionModel::new(ModelConfig {
            calibration: method,
            ..model.clone()
        })
        .map_err(|e| e.to_string())?;
        for (j, input) in inputs.iter().enumerate() {
            let u = input.distribution.standard_deviation();
            for sign in [-1.0, 1.0] {
                let mut x = means.clone();
                x[j] = means[j] + sign * PROBE_SPAN * u;
                m.evaluate(&x, &mut y);
                if !(x[j].is_finite() && y.iter().all(|v| v.is_finite())) {
                    return Err(format!(
                        "line {}: input `{}`: the model's output is not finite at the estimate \
                         {} {} {PROBE_SPAN} x u = {u:e} {}; the uncertainty is far too large",
                        lines[j],
                        input.name,
                        means[j],
                        if sign < 0.0 { "-" } else { "+" },
                        input.unit
                    ));
                }
            }
        }
    }
    Ok(())
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl Budget {
    /// Parses a budget file's text; `path` names it in errors. Every error names the line:
    /// unknown distribution or input, missing field (unit, source), wrong unit, NaN, negative
    /// width, missing or repeated input.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Self, BudgetError> {
        //= spec/uncertainty.md#budget-file
        //# An invalid budget file (unknown distribution or input, negative width, missing unit or
        //# source, NaN, wrong unit, missing or repeated input) MUST be rejected with an error that
        //# names the line.
        let err = |message: String| BudgetError::Budget {
            path: path.to_string(),
            message,
        };
        let raw: RawBudget = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            let msg = e.message().trim().to_string();
            match line {
                Some(l) => err(format!("line {l}: {msg}")),
                None => err(msg),
            }
        })?;
        let model_line = line_of(text, raw.model.span().start);
        let model = raw.model.into_inner();
        model.validate().map_err(|m| {
            // Point at the offending key's line inside [model] when it is there.
            let key = m.key.split('[').next().unwrap_or(m.key);
            let line = text
                .lines()
                .enumerate()
                .skip(model_line - 1)
                .find(|(_, l)| {
                    l.trim_start()
                        .strip_prefix(key)
                        .is_some_and(|r| r.trim_start().starts_with('='))
                })
                .map(|(i, _)| i + 1)
                .unwrap_or(model_line);
            err(format!("line {line}: {m}"))
        })?;
        let mut slots: Vec<Option<BudgetInput>> = vec![None; idx::COUNT];
        let mut input_lines = vec![0usize; idx::COUNT];
        for spanned in raw.input {
            let line = line_of(text, spanned.span().start);
            let r = spanned.into_inner();
            let Some(j) = idx::INPUTS.iter().position(|i| i.name == r.name) else {
                return Err(err(format!(
                    "line {line}: unknown input `{}`; the model's inputs are: {}",
                    r.name,
                    idx::INPUTS
                        .iter()
                        .map(|i| i.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            };
            let want = idx::INPUTS[j].unit;
            if r.unit != want {
                return Err(err(format!(
                    "line {line}: input `{}` has unit `{}` but the model takes `{want}`",
                    r.name, r.unit
                )));
            }
            r.distribution
                .validate()
                .map_err(|e| err(format!("line {line}: input `{}`: {e}", r.name)))?;
            if slots[j].is_some() {
                return Err(err(format!(
                    "line {line}: input `{}` is given twice",
                    r.name
                )));
            }
            input_lines[j] = line;
            slots[j] = Some(BudgetInput {
                name: r.name,
                distribution: r.distribution,
                unit: r.unit,
                source: r.source,
            });
        }
        let missing: Vec<&str> = slots
            .iter()
            .zip(idx::INPUTS)
            .filter(|(s, _)| s.is_none())
            .map(|(_, i)| i.name)
            .collect();
        if !missing.is_empty() {
            return Err(err(format!(
                "missing inputs (each needs an [[input]] table): {}",
                missing.join(", ")
            )));
        }
        let inputs: Vec<BudgetInput> = slots.into_iter().map(|s| s.expect("checked")).collect();
        probe_inputs(&model, &inputs, &input_lines).map_err(err)?;
        // Correlations: only between normal inputs; connected inputs form one group.
        let mut pairs = Vec::new();
        let mut correlations = Vec::new();
        let mut first_line = Vec::new();
        for c in raw.correlation {
            let line = line_of(text, c.span().start);
            let c = c.into_inner();
            let find = |name: &str| {
                idx::INPUTS
                    .iter()
                    .position(|i| i.name == name)
                    .ok_or_else(|| {
                        err(format!(
                            "line {line}: correlation names unknown input `{name}`"
                        ))
                    })
            };
            let (i, j) = (find(&c.a)?, find(&c.b)?);
            if i == j {
                return Err(err(format!(
                    "line {line}: a correlation needs two different inputs"
                )));
            }
            if !(c.r.is_finite() && (-1.0..=1.0).contains(&c.r)) {
                return Err(err(format!(
                    "line {line}: correlation r = {} must be in [-1, 1]",
                    c.r
                )));
            }
            for (k, name) in [(i, &c.a), (j, &c.b)] {
                if !matches!(inputs[k].distribution, Distribution::Normal { .. }) {
                    return Err(err(format!(
                        "line {line}: input `{name}` is {}, but correlations are supported between normal inputs only",
                        inputs[k].distribution.name()
                    )));
                }
            }
            pairs.push((i, j, c.r));
            first_line.push(line);
            correlations.push(BudgetCorrelation {
                a: c.a,
                b: c.b,
                r: c.r,
            });
        }
        let mut comp: Vec<usize> = (0..idx::COUNT).collect();
        fn root(c: &mut [usize], mut i: usize) -> usize {
            while c[i] != i {
                c[i] = c[c[i]];
                i = c[i];
            }
            i
        }
        for &(i, j, _) in &pairs {
            let (ri, rj) = (root(&mut comp, i), root(&mut comp, j));
            comp[ri] = rj;
        }
        let mut groups = Vec::new();
        for r0 in 0..idx::COUNT {
            let members: Vec<usize> = (0..idx::COUNT)
                .filter(|&k| pairs.iter().any(|p| p.0 == k || p.1 == k) && root(&mut comp, k) == r0)
                .collect();
            if members.len() < 2 {
                continue;
            }
            let m = members.len();
            let mut corr = vec![0.0; m * m];
            for a in 0..m {
                corr[a * m + a] = 1.0;
            }
            let mut line = 0;
            for (p, &(i, j, r)) in pairs.iter().enumerate() {
                if let (Some(a), Some(b)) = (
                    members.iter().position(|&k| k == i),
                    members.iter().position(|&k| k == j),
                ) {
                    corr[a * m + b] = r;
                    corr[b * m + a] = r;
                    if line == 0 {
                        line = first_line[p];
                    }
                }
            }
            let g = super::distributions::NormalGroup {
                slots: members,
                correlation: corr,
            };
            let test = InputSet {
                entries: inputs
                    .iter()
                    .map(|i| super::distributions::InputEntry::Scalar(i.distribution.clone()))
                    .collect(),
                correlated: vec![g.clone()],
            };
            test.sampler().map_err(|e| {
                err(format!("line {line}: the correlations of this group are not a valid correlation matrix: {e}"))
            })?;
            groups.push(g);
        }
        Ok(Budget {
            title: raw.title,
            model,
            inputs,
            correlations,
            groups,
        })
    }

    /// Reads and parses a budget file.
    pub fn load(path: &str) -> Result<(Self, Vec<u8>), BudgetError> {
        let bytes =
            crate::input_file::read_bounded(Path::new(path), crate::input_file::SETTINGS_LIMIT)
                .map_err(|source| BudgetError::Io {
                    path: path.to_string(),
                    source,
                })?;
        let text = std::str::from_utf8(&bytes).map_err(|e| BudgetError::Budget {
            path: path.to_string(),
            message: format!("not UTF-8 text: {e}"),
        })?;
        Ok((Self::from_toml_str(text, path)?, bytes))
    }

    /// The input set in the model's order.
    pub fn input_set(&self) -> InputSet {
        let mut set = InputSet::independent(self.inputs.iter().map(|i| i.distribution.clone()));
        set.correlated = self.groups.clone();
        set
    }

    /// The model.
    pub fn model(&self) -> Result<VisionModel, BudgetError> {
        VisionModel::new(self.model.clone())
    }

    /// The same budget with another calibration method (for the side-by-side comparison).
    pub fn with_calibration(&self, method: CalibrationMethod) -> Self {
        let mut b = self.clone();
        b.model.calibration = method;
        b
    }

    /// The input names in order.
    pub fn names(&self) -> Vec<String> {
        self.inputs.iter().map(|i| i.name.clone()).collect()
    }

    /// The input units in order.
    pub fn units(&self) -> Vec<String> {
        self.inputs.iter().map(|i| i.unit.clone()).collect()
    }
}
