//! The robot as the measurement software sees it (paper Section 2.2): read the current pose of
//! the drill TCP, move relative to the tool frame or to an absolute pose. A simulated robot with
//! pose errors implements it for the simulated cell.
//!
//! Poses are the verified core's [`Pose`] (exact SE(3), mm and rad), named `T_B_D` (the drill
//! TCP D in the robot base frame B): the pose maps drill-TCP coordinates to base coordinates.
//! Pose errors are the core's [`SmallPoseError`] `(delta, eps)`.

pub mod cell;
pub mod kuka;
pub mod light;
pub mod sim;

pub use crate::pose::{Pose, SmallPoseError};
pub use cell::{SimCamera, SimScene, TrueCamera};
pub use light::{LightError, LightSource, SimLight};
pub use sim::{SimRobot, SimRobotConfig, TargetError};

/// What went wrong talking to the robot.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The requested motion is not finite.
    #[error("invalid motion: {0}")]
    InvalidMotion(String),
    /// The requested motion exceeds the robot's (or the caller's) limit.
    #[error("motion of {requested_mm:.3} mm exceeds the limit of {limit_mm:.3} mm")]
    TooFar {
        /// Length of the requested translation, mm.
        requested_mm: f64,
        /// The limit, mm.
        limit_mm: f64,
    },
    /// The controller refused or failed.
    #[error("robot controller error: {0}")]
    Controller(String),
    /// The link to the controller failed (KUKAVARPROXY).
    #[error(transparent)]
    Link(#[from] kuka::LinkError),
}

/// A robot that carries the end-effector.
pub trait Robot {
    /// The drill TCP pose `T_B_D` as the controller reports it (its belief, not the truth).
    fn pose(&self) -> Result<Pose, RobotError>;

    /// Moves to the absolute pose `T_B_D = target`.
    fn move_to(&mut self, target: &Pose) -> Result<(), RobotError>;

    /// Moves by `delta` expressed in the current tool (drill TCP) frame:
    /// `T_B_D <- T_B_D * delta`.
    fn move_relative_tool(&mut self, delta: &Pose) -> Result<(), RobotError> {
        let now = self.pose()?;
        self.move_to(&(now * *delta))
    }
}
