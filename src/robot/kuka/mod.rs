//! The robot link to a KUKA controller over KUKAVARPROXY (spec/robot-link.md), the paper's cell
//! (Section 2.2: the measurement module reads the robot's pose and sends its results to the
//! robot's control).
//!
//! KUKAVARPROXY is a server on the controller's Windows side (TCP port 7000) that reads and
//! writes KRL global variables. The link reads `$POS_ACT` for the pose `T_B_D` and commands a
//! move through four globals of a KRL program that polls them
//! (`data/krl/drillvision_link.src`): the target, a command number, the number of the last move
//! done, and its status. [`SimController`] serves the same protocol on loopback, backed by the
//! simulated robot, so that the measurement loop and the tests run over the real protocol.
//!
//! - [`wire`]: the message format (pure functions over bytes).
//! - [`krl`]: KRL's text form of a pose, and KUKA's `A, B, C` angles.
//! - [`client`]: [`KukaRobot`], the [`crate::robot::Robot`] over the link.
//! - [`controller`]: [`SimController`], the simulated controller.

pub mod client;
pub mod controller;
pub mod krl;
pub mod wire;

pub use client::{KukaRobot, LinkConfig};
pub use controller::{ControllerFaults, SimController};

use std::time::Duration;

/// Names of the KRL variables the link uses (the defaults are those of
/// `data/krl/drillvision_link.dat`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Variables {
    /// The current pose of the TCP in the base (`$POS_ACT`, an `E6POS`).
    pub pose: String,
    /// The target of the next move (a `FRAME` global).
    pub target: String,
    /// The number of the move requested (an `INT` global the link writes).
    pub command: String,
    /// The number of the last move done (an `INT` global the KRL program writes).
    pub ack: String,
    /// The status of the last move, 0 = done (an `INT` global the KRL program writes).
    pub status: String,
}

impl Default for Variables {
    fn default() -> Self {
        Self {
            pose: "$POS_ACT".into(),
            target: "DV_TARGET".into(),
            command: "DV_CMD".into(),
            ack: "DV_ACK".into(),
            status: "DV_STATUS".into(),
        }
    }
}

/// Status codes the KRL program writes to `DV_STATUS`.
pub mod status {
    /// The move was done.
    pub const DONE: i64 = 0;
    /// The target is farther from the current pose than the program's limit `DV_MAX_MOVE`.
    pub const TOO_FAR: i64 = 1;
    /// The controller could not move there (workspace, singularity, software limit switch).
    pub const UNREACHABLE: i64 = 2;
}

/// What went wrong on the link.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// No TCP connection could be made.
    #[error("cannot connect to KUKAVARPROXY at {address}: {source}")]
    Connect {
        /// The controller's address.
        address: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The connection failed during a request.
    #[error("connection to KUKAVARPROXY at {address} lost while {during}: {source}")]
    Io {
        /// The controller's address.
        address: String,
        /// What was being done.
        during: String,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The controller did not answer in time.
    #[error("KUKAVARPROXY at {address} did not answer within {after:?}: waited for {awaited}")]
    Timeout {
        /// The controller's address.
        address: String,
        /// What was awaited.
        awaited: String,
        /// How long.
        after: Duration,
    },
    /// The request cannot be sent (a name or value the protocol cannot carry).
    #[error("cannot send a request for {variable}: {source}")]
    Request {
        /// The variable.
        variable: String,
        /// Why.
        source: wire::WireError,
    },
    /// The reply is not a well-formed reply to the request.
    #[error("malformed reply from KUKAVARPROXY at {address} for {variable}: {detail}")]
    Protocol {
        /// The controller's address.
        address: String,
        /// The variable asked for.
        variable: String,
        /// What is wrong.
        detail: String,
    },
    /// The controller refused the request (an unknown or non-global variable, a bad value).
    #[error(
        "KUKAVARPROXY at {address} refused the request for {variable} (is it a global of \
         $config.dat, and is the value of its type?)"
    )]
    Refused {
        /// The controller's address.
        address: String,
        /// The variable.
        variable: String,
    },
    /// A variable's value is not of the expected form.
    #[error("{variable} = {value:?} is not {expected}")]
    BadValue {
        /// The variable.
        variable: String,
        /// Its value as received.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A move is in progress (the command number is ahead of the acknowledged one).
    #[error(
        "a move is in progress on the controller (command {command}, acknowledged {ack}); \
         no new move was commanded"
    )]
    Busy {
        /// The command number.
        command: i64,
        /// The acknowledged number.
        ack: i64,
    },
    /// The KRL program reported a failed move.
    #[error("the robot program refused the move with status {code} ({})", status_meaning(*code))]
    MoveFailed {
        /// The status code (see [`status`]).
        code: i64,
    },
}

fn status_meaning(code: i64) -> &'static str {
    match code {
        status::TOO_FAR => "target beyond DV_MAX_MOVE",
        status::UNREACHABLE => "target unreachable",
        _ => "unknown code",
    }
}
