//! `drillvision simulate-robot`: a simulated KUKA controller serving KUKAVARPROXY's protocol
//! (spec/robot-link.md), backed by the simulated robot, for trying `measure --robot` and the
//! robot link without a cell.
//!
//! ```text
//! drillvision simulate-robot [--address 127.0.0.1:7000] [--allow-remote] [--seed N]
//!                            [--start X,Y,Z,A,B,C] [--move-ms 20] [--max-move-mm 50]
//!                            [--seconds S]
//! ```
//!
//! Prints `serving KUKAVARPROXY on ADDRESS` once listening (port 0 picks a free one), then
//! serves until Ctrl-C or for `--seconds`. The robot starts at `--start` (KUKA's `X, Y, Z` in
//! mm, `A, B, C` in degrees) with the simulated robot's default errors.

use super::CliError;
use drillvision::robot::kuka::controller::ControllerConfig;
use drillvision::robot::kuka::krl::pose_from_xyzabc;
use drillvision::robot::kuka::SimController;
use drillvision::robot::{SimRobot, SimRobotConfig};
use std::io::Write;
use std::net::ToSocketAddrs;
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `drillvision simulate-robot`.
#[derive(clap::Args, Debug)]
pub struct SimulateRobotArgs {
    /// Address to listen on, host:port.
    #[arg(long, default_value = "127.0.0.1:7000")]
    pub address: String,
    /// Listen on an address other than loopback (anyone who reaches it can move the simulated
    /// robot).
    #[arg(long)]
    pub allow_remote: bool,
    /// Seed of the simulated robot's errors.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Start pose of the drill TCP in the base: X,Y,Z (mm),A,B,C (degrees).
    #[arg(
        long,
        value_name = "X,Y,Z,A,B,C",
        default_value = "1000,500,800,0,0,0",
        allow_hyphen_values = true
    )]
    pub start: String,
    /// Duration of each simulated move, ms.
    #[arg(long, default_value_t = 20)]
    pub move_ms: u64,
    /// The robot program's limit on one move (DV_MAX_MOVE), mm.
    #[arg(long, default_value_t = 50.0)]
    pub max_move_mm: f64,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long)]
    pub seconds: Option<f64>,
}

/// Runs `simulate-robot`.
pub fn run(args: SimulateRobotArgs) -> Result<ExitCode, CliError> {
    let v = super::numbers("--start", &args.start, 6)?;
    if !(args.max_move_mm.is_finite() && args.max_move_mm >= 0.0) {
        return Err(CliError::usage(format!(
            "--max-move-mm must be a finite non-negative number, got {}",
            args.max_move_mm
        )));
    }
    if let Some(s) = args.seconds {
        if !(s.is_finite() && s >= 0.0) {
            return Err(CliError::usage(format!(
                "--seconds must be finite and non-negative, got {s}"
            )));
        }
    }
    //= spec/robot-link.md#simulated-controller
    //# The simulated controller MUST listen on a loopback address unless the user allows
    //# another one explicitly.
    let addresses: Vec<_> = args
        .address
        .to_socket_addrs()
        .map_err(|e| CliError::usage(format!("--address {}: {e}", args.address)))?
        .collect();
    if !args.allow_remote && addresses.iter().any(|a| !a.ip().is_loopback()) {
        return Err(CliError::usage(format!(
            "--address {} is not a loopback address: anyone who reaches it could move the \
             simulated robot; add --allow-remote to listen there",
            args.address
        )));
    }
    let start = pose_from_xyzabc([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    let robot = SimRobot::new(
        SimRobotConfig {
            seed: args.seed,
            ..SimRobotConfig::default()
        },
        start,
    )
    .map_err(CliError::failed)?;
    let config = ControllerConfig {
        move_duration: Duration::from_millis(args.move_ms),
        max_move_mm: args.max_move_mm,
        ..ControllerConfig::default()
    };
    let controller = SimController::start(robot, &args.address, config)
        .map_err(|e| CliError::failed(format!("cannot listen on {}: {e}", args.address)))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "serving KUKAVARPROXY on {}", controller.address())
        .and_then(|()| out.flush())
        .map_err(CliError::stdout)?;
    drop(out);
    match args.seconds {
        Some(s) => std::thread::sleep(Duration::from_secs_f64(s)),
        None => loop {
            std::thread::sleep(Duration::from_secs(3600));
        },
    }
    controller.stop();
    Ok(ExitCode::SUCCESS)
}
