//! A simulated robot with pose errors, seeded and deterministic.
//!
//! Error model (stated so the experiment's numbers can be read):
//! - *Per-target error*: a move to a pose farther than `target_radius_mm` from the previous one
//!   goes to a new target. Its actual pose is `T_B_D_actual = T_B_D_commanded * E(delta, eps)`,
//!   where `E` is the exact rigid transform with translation `delta` (mm) and rotation vector
//!   `eps` (rad), both in the tool frame. `(delta, eps)` is taken from the configured
//!   [`TargetError`] whose centre is nearest (within `target_radius_mm`), otherwise drawn from
//!   N(0, `delta_sigma_mm`²) and N(0, `eps_sigma_rad`²) per axis.
//! - *Tool-side rotation*: each target also has a rotation `tool_eps_z` about the tool's own
//!   Z axis (a joint-6 angle error, a tool-frame error), drawn from N(0, `tool_eps_z_sigma_rad`²)
//!   unless configured: `T_B_D_actual = B * T_B_D_commanded * Rz(tool_eps_z)`. It stays on the
//!   tool side over small moves, so that the camera TCP, off the drill axis by the hand-eye's
//!   lever, is turned about the drill axis at every pose while the drill point is not: the
//!   drill lands `(I - Rz) t_D_T` from where the camera TCP saw the hole.
//! - *Small moves* (within `target_radius_mm`) are executed relative to the actual pose with
//!   the tool-side rotation taken off and put back (`B` is carried): the actual displacement is
//!   the commanded one times `motion_scale`, plus a translation error
//!   N(0, (`small_move_fraction` * |d|)²) per axis.
//! - *Repeatability*: every move adds N(0, `repeatability_mm`²) per axis to the translation.
//!
//! `motion_scale` = 1 is a healthy robot; other values model a robot that does not move as
//! commanded (0 = stuck), for the tests of the measurement loop's safety checks.

use super::{Pose, Robot, RobotError};
use crate::pose::{SmallPoseError, SpacePoint};
use crate::units::{Millimetres, Radians};
use nalgebra::{Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::sync::{Arc, Mutex, MutexGuard};

/// A configured error for the poses near one target.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TargetError {
    /// Position of the target (drill TCP origin in the base frame), mm.
    pub centre: [f64; 3],
    /// The pose error there, `T_commanded_actual` in the tool frame (exact form applied).
    pub error: SmallPoseError,
    /// The tool-side rotation about the tool Z axis there (kept on the tool side over small
    /// moves), rad.
    pub tool_eps_z: Radians,
}

/// Configuration of the simulated robot.
#[derive(Clone, Debug, PartialEq)]
pub struct SimRobotConfig {
    /// Seed of every random draw.
    pub seed: u64,
    /// Configured per-target errors.
    pub targets: Vec<TargetError>,
    /// Moves shorter than this stay at the same target (small moves), mm.
    pub target_radius_mm: f64,
    /// Standard deviation of drawn per-target translation errors, mm per axis.
    pub delta_sigma_mm: f64,
    /// Standard deviation of drawn per-target rotation errors, rad per axis.
    pub eps_sigma_rad: f64,
    /// Standard deviation of the drawn tool-side rotation about the tool Z axis, rad
    /// (0: none, and no draw is made, so that the other draws are as without it).
    pub tool_eps_z_sigma_rad: f64,
    /// Repeatability: standard deviation of the translation noise of every move, mm per axis.
    pub repeatability_mm: f64,
    /// Small-move error: standard deviation per axis as a fraction of the move length.
    pub small_move_fraction: f64,
    /// Factor on every commanded small move (1 = healthy, 0 = stuck).
    pub motion_scale: f64,
    /// Largest accepted translation of one move, mm (the controller refuses longer moves).
    pub max_move_mm: f64,
}

impl Default for SimRobotConfig {
    /// An industrial robot with typical figures: absolute errors of 0.5 mm and 0.5 mrad (1 sigma
    /// per axis), 0.01 mm repeatability, 0.02 % small-move error.
    fn default() -> Self {
        Self {
            seed: 1,
            targets: vec![],
            target_radius_mm: 120.0,
            delta_sigma_mm: 0.5,
            eps_sigma_rad: 0.5e-3,
            tool_eps_z_sigma_rad: 0.0,
            repeatability_mm: 0.01,
            small_move_fraction: 2e-4,
            motion_scale: 1.0,
            max_move_mm: 5000.0,
        }
    }
}

impl SimRobotConfig {
    /// Checks every field; the error names the bad one.
    pub fn validate(&self) -> Result<(), RobotError> {
        let bad = |name: &str, v: f64| {
            Err(RobotError::InvalidMotion(format!(
                "simulated robot: {name} = {v} must be finite and non-negative"
            )))
        };
        for (name, v) in [
            ("target_radius_mm", self.target_radius_mm),
            ("delta_sigma_mm", self.delta_sigma_mm),
            ("eps_sigma_rad", self.eps_sigma_rad),
            ("tool_eps_z_sigma_rad", self.tool_eps_z_sigma_rad),
            ("repeatability_mm", self.repeatability_mm),
            ("small_move_fraction", self.small_move_fraction),
            ("motion_scale", self.motion_scale),
            ("max_move_mm", self.max_move_mm),
        ] {
            if !v.is_finite() || v < 0.0 {
                return bad(name, v);
            }
        }
        Ok(())
    }
}

#[derive(Debug)]
struct State {
    config: SimRobotConfig,
    rng: ChaCha8Rng,
    commanded: Pose,
    actual: Pose,
    moves: usize,
    target: Option<usize>,
    /// `Rz(tool_eps_z)` of the current target.
    tool: Pose,
}

/// The simulated robot; clones share one robot (the simulated camera keeps a clone to see the
/// actual pose), also across threads (a simulated controller serves it over the robot link).
#[derive(Clone, Debug)]
pub struct SimRobot {
    state: Arc<Mutex<State>>,
}

fn normal(sigma: f64) -> Normal<f64> {
    Normal::new(0.0, sigma).expect("sigma validated finite and non-negative")
}

impl SimRobot {
    /// A robot at `start` (commanded), with the error of the target there.
    pub fn new(config: SimRobotConfig, start: Pose) -> Result<Self, RobotError> {
        config.validate()?;
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        let robot = Self {
            state: Arc::new(Mutex::new(State {
                config,
                rng,
                commanded: start,
                actual: start,
                moves: 0,
                target: None,
                tool: Pose::identity(),
            })),
        };
        {
            let mut s = robot.lock();
            s.target = nearest_target(&s.config, &start);
            let (e, tool) = target_error(&mut s, &start);
            s.tool = tool;
            s.actual = start * e.exact() * tool;
        }
        Ok(robot)
    }

    /// The robot's state. A panic while it was held (only a bug could cause one) leaves the
    /// state as it was after the last completed statement, so the lock is taken regardless.
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The true pose `T_B_D` of the drill TCP (simulation only: a real controller cannot know it).
    pub fn actual_pose(&self) -> Pose {
        self.lock().actual
    }

    /// Number of moves executed.
    pub fn moves(&self) -> usize {
        self.lock().moves
    }

    /// Changes the factor applied to small moves (fault injection: 0 = stuck robot).
    pub fn set_motion_scale(&self, scale: f64) {
        self.lock().config.motion_scale = scale;
    }
}

/// Index of the configured target nearest to `pose` within the target radius.
fn nearest_target(config: &SimRobotConfig, pose: &Pose) -> Option<usize> {
    let p = pose.translation_part();
    config
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| (i, centre_of(t).distance(p).0))
        .filter(|(_, d)| *d <= config.target_radius_mm)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

fn centre_of(t: &TargetError) -> SpacePoint {
    SpacePoint::new(t.centre[0], t.centre[1], t.centre[2])
}

/// The rotation by `angle` about the tool Z axis (through the drill TCP).
fn about_tool_z(angle: Radians) -> Pose {
    Pose::from_rotation_vector([Radians(0.0), Radians(0.0), angle], SpacePoint::default())
}

/// The target's pose error and its tool-side rotation `Rz(tool_eps_z)`.
fn target_error(s: &mut State, pose: &Pose) -> (SmallPoseError, Pose) {
    let p = pose.translation_part();
    let near = s
        .config
        .targets
        .iter()
        .map(|t| (t, centre_of(t).distance(p).0))
        .filter(|(_, d)| *d <= s.config.target_radius_mm)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(t, _)| (t.error, t.tool_eps_z));
    if let Some((e, tool)) = near {
        return (e, about_tool_z(tool));
    }
    let nd = normal(s.config.delta_sigma_mm);
    let ne = normal(s.config.eps_sigma_rad);
    let sigma_tool = s.config.tool_eps_z_sigma_rad;
    let rng = &mut s.rng;
    let delta = [nd.sample(rng), nd.sample(rng), nd.sample(rng)].map(Millimetres);
    let eps = [ne.sample(rng), ne.sample(rng), ne.sample(rng)].map(Radians);
    let tool = if sigma_tool > 0.0 {
        about_tool_z(Radians(normal(sigma_tool).sample(rng)))
    } else {
        Pose::identity()
    };
    (SmallPoseError::new(delta, eps), tool)
}

impl Robot for SimRobot {
    fn pose(&self) -> Result<Pose, RobotError> {
        Ok(self.lock().commanded)
    }

    //= spec/measurement.md#simulated-cell
    //# A move of the simulated robot to a target farther than the target radius MUST put the drill
    //# TCP at the commanded pose composed with the target's pose error, the rotation by eps followed
    //# by the translation delta applied in the tool frame, then the repeatability noise, then the
    //# target's tool-side rotation about the tool Z axis.
    //= spec/measurement.md#simulated-cell
    //# A move within the target radius MUST move the actual pose, its tool-side rotation taken off
    //# and put back, by the commanded relative move in the tool frame, plus the small-move error and
    //# the repeatability noise, so that the target's pose error and tool-side rotation are kept.
    //= spec/measurement.md#simulated-cell
    //# A move longer than the robot's largest move MUST be refused and MUST leave the robot where it
    //# was.
    fn move_to(&mut self, target: &Pose) -> Result<(), RobotError> {
        let mut s = self.lock();
        if !target.is_finite() {
            return Err(RobotError::InvalidMotion(format!(
                "target pose is not finite: {target}"
            )));
        }
        let rel = s.commanded.inverse() * *target;
        let dist = rel.translation_part().norm().0;
        if dist > s.config.max_move_mm {
            return Err(RobotError::TooFar {
                requested_mm: dist,
                limit_mm: s.config.max_move_mm,
            });
        }
        let rep = normal(s.config.repeatability_mm);
        let target_index = nearest_target(&s.config, target);
        let new_actual = if dist <= s.config.target_radius_mm {
            let scale = s.config.motion_scale;
            let sm = normal(s.config.small_move_fraction * dist);
            let rng = &mut s.rng;
            let err = nalgebra::Vector3::new(
                sm.sample(rng) + rep.sample(rng),
                sm.sample(rng) + rep.sample(rng),
                sm.sample(rng) + rep.sample(rng),
            );
            // The commanded relative motion scaled by `motion_scale` (translation, and the
            // rotation angle along the same axis), plus the translation errors.
            let rel = rel.to_isometry();
            let scaled = Pose::from_isometry(nalgebra::Isometry3::from_parts(
                Translation3::from(rel.translation.vector * scale + err),
                UnitQuaternion::identity().slerp(&rel.rotation, scale),
            ));
            // The tool-side rotation taken off, the move carried, the rotation put back.
            s.actual * s.tool.inverse() * scaled * s.tool
        } else {
            s.target = target_index;
            let (e, tool) = target_error(&mut s, target);
            s.tool = tool;
            let rng = &mut s.rng;
            let noise = SpacePoint::new(rep.sample(rng), rep.sample(rng), rep.sample(rng));
            *target * e.exact() * Pose::from_translation(noise) * tool
        };
        s.commanded = *target;
        s.actual = new_actual;
        s.moves += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shift(x: f64, y: f64, z: f64) -> Pose {
        Pose::from_translation(SpacePoint::new(x, y, z))
    }

    fn quiet() -> SimRobotConfig {
        SimRobotConfig {
            repeatability_mm: 0.0,
            small_move_fraction: 0.0,
            ..SimRobotConfig::default()
        }
    }

    #[test]
    fn small_moves_keep_the_target_error_and_large_moves_draw_a_new_one() {
        let mut r = SimRobot::new(quiet(), Pose::identity()).unwrap();
        let e0 = r.pose().unwrap().inverse() * r.actual_pose();
        r.move_relative_tool(&shift(3.0, -2.0, 0.0)).unwrap();
        let e1 = r.pose().unwrap().inverse() * r.actual_pose();
        // Same target error, seen through the small rotation of the tool frame: the change is
        // at most |eps| * |move| (here ~1 mrad * 3.6 mm).
        let eps = e0.rotation_angle().0;
        let bound = 2.0 * eps * 13f64.sqrt() + 1e-12;
        let t = |e: Pose| e.translation_part();
        assert!(t(e0).distance(t(e1)).0 <= bound);
        r.move_to(&shift(500.0, 0.0, 0.0)).unwrap();
        let e2 = r.pose().unwrap().inverse() * r.actual_pose();
        assert!(t(e0).distance(t(e2)).0 > 1e-3);
    }

    #[test]
    fn same_seed_same_errors() {
        let run = || {
            let mut r = SimRobot::new(SimRobotConfig::default(), Pose::identity()).unwrap();
            r.move_to(&shift(1000.0, 0.0, 0.0)).unwrap();
            r.move_relative_tool(&shift(1.0, 1.0, 0.0)).unwrap();
            r.actual_pose()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn refuses_non_finite_and_too_long_moves() {
        let mut r = SimRobot::new(SimRobotConfig::default(), Pose::identity()).unwrap();
        assert!(r.move_to(&shift(f64::NAN, 0.0, 0.0)).is_err());
        assert!(matches!(
            r.move_to(&shift(1e5, 0.0, 0.0)),
            Err(RobotError::TooFar { .. })
        ));
        let bad = SimRobotConfig {
            repeatability_mm: -1.0,
            ..SimRobotConfig::default()
        };
        assert!(SimRobot::new(bad, Pose::identity()).is_err());
    }
}
