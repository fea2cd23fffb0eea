//! The `drillvision` command-line program: a thin layer over the library. Each subcommand
//! lives in its own module under `src/cli/`; errors go to stderr with a non-zero exit status.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cli;

/// Monocular vision system for robotic drilling (Zhu et al. 2014): reference implementation.
#[derive(Parser, Debug)]
#[command(name = "drillvision", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands; each variant's arguments and behaviour live in `src/cli/<name>.rs`.
#[derive(Subcommand, Debug)]
enum Command {
    /// Detect the reference hole in images (paper Section 3).
    Detect(cli::detect::DetectArgs),
    /// Calibrate the camera and the hand-eye from one board image (paper Section 4).
    Calibrate(cli::calibrate::CalibrateArgs),
    /// Measure the reference hole in one image with a calibration (paper Section 2.2).
    Measure(cli::measure::MeasureArgs),
    /// Render simulator frames with their exact truth: a hole, the board, a measurement.
    Render(cli::render::RenderArgs),
    /// Correct nominal drilling positions from measured reference holes.
    Compensate(cli::compensate::CompensateArgs),
    /// The paper's experiment (Section 5, Table 1) end to end on the simulated cell.
    Experiment(cli::experiment::ExperimentArgs),
    /// Re-compute the paper's Table 1 (target-to-drill-axis distances) from data/table1.csv.
    Table1(cli::table1::Table1Args),
    /// Fit the drill axis to laser-tracker points and give the target's distance to it.
    VerifyAxis(cli::verify_axis::VerifyAxisArgs),
    /// GUM budget and Monte Carlo (JCGM 101/102) of an uncertainty budget file.
    Budget(cli::budget::BudgetArgs),
    /// List the GenICam cameras (feature `aravis`).
    Cameras(cli::cameras::CamerasArgs),
    /// Grab frames from a camera into PNG files (feature `aravis`).
    Capture(cli::capture::CaptureArgs),
    /// Live verification: detect the hole in every frame and print its deviation from the
    /// camera TCP (feature `aravis`).
    Live(cli::live::LiveArgs),
    /// Run a simulated GigE Vision camera showing a reference hole (feature `aravis`).
    SimulateCamera(cli::simulate_camera::SimulateCameraArgs),
    /// The operator console: calibration and measurement in a web browser (feature `console`).
    Serve(cli::serve::ServeArgs),
    /// Run a simulated KUKA controller serving KUKAVARPROXY's protocol on loopback.
    SimulateRobot(cli::simulate_robot::SimulateRobotArgs),
}

/// Rust ignores SIGPIPE, so printing to a pipe whose reader has gone (`drillvision ... | head`)
/// makes `println!` panic. A command-line filter should instead end quietly, as `cat` does: the
/// default action of SIGPIPE terminates the process. Network I/O (GigE Vision is UDP) never
/// raises SIGPIPE, and every output file is written atomically, so nothing is left half-written.
#[allow(unsafe_code)]
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called once at the start of main, before any thread exists; SIG_DFL is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Runs one subcommand. Each arm delegates to its module's `run`.
fn run(command: Command) -> Result<ExitCode, cli::CliError> {
    match command {
        Command::Detect(args) => cli::detect::run(args),
        Command::Calibrate(args) => cli::calibrate::run(args),
        Command::Measure(args) => cli::measure::run(args),
        Command::Render(args) => cli::render::run(args),
        Command::Compensate(args) => cli::compensate::run(args),
        Command::Experiment(args) => cli::experiment::run_cli(args),
        Command::Table1(args) => cli::table1::run(args),
        Command::VerifyAxis(args) => cli::verify_axis::run(args),
        Command::Budget(args) => cli::budget::run(args),
        Command::Cameras(args) => cli::cameras::run(args),
        Command::Capture(args) => cli::capture::run(args),
        Command::Live(args) => cli::live::run(args),
        Command::SimulateCamera(args) => cli::simulate_camera::run(args),
        Command::Serve(args) => cli::serve::run(args),
        Command::SimulateRobot(args) => cli::simulate_robot::run(args),
    }
}

fn main() -> ExitCode {
    use std::io::Write as _;
    restore_default_sigpipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version go to stdout, usage errors to stderr; a failed write is an
            // error too.
            let code = if e.use_stderr() { 2 } else { 0 };
            if let Err(w) = e.print() {
                eprintln!("drillvision: error: cannot write to standard output: {w}");
                return ExitCode::from(1);
            }
            return ExitCode::from(code);
        }
    };
    let result = run(cli.command).and_then(|code| {
        std::io::stdout()
            .flush()
            .map_err(cli::CliError::stdout)
            .map(|()| code)
    });
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("drillvision: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
