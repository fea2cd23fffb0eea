//! Calibration of the camera and of the hand-eye relationship from one image of the dedicated
//! board (paper Section 4, Figs. 13-16): the board description, ordering the nine detected
//! holes into the grid, the parameters k_x, k_y, x0, y0, alpha (eqs. 9-13, or the unbiased
//! least-squares estimate with its covariance), the hand-eye matrix of eq. (8), per-hole
//! residuals, and the saved calibration file that measurement reads.
//!
//! Frames (ARCHITECTURE.md, "Conventions"): `T` camera TCP (origin at the scene point imaged at the image centre,
//! X along +u, Y along +v), `I` the intermediate board frame (origin at the array centre),
//! `D` drill TCP (origin at the mandril hole). The hand-eye matrix is `T_D_T`, the pose of the
//! camera TCP in the drill TCP frame: it maps a point measured at the camera TCP to the drill TCP.

pub mod board;
pub mod file;
pub mod fit;
pub mod grid;
pub mod image;

pub use board::Board;
pub use file::{BoardEstimator, Calibration, HoleResidual, ImageIdentity};
pub use fit::{least_squares, CameraParameters, LeastSquaresFit};
pub use grid::{order_grid, order_grid_in};
pub use image::{
    calibrate_image, detect_board_detections, detect_board_holes, image_identity,
    ImageCalibrationConfig,
};

/// What went wrong in calibration (board file, hole grid, estimate, calibration file).
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum CalibError {
    /// The board file could not be read.
    #[error("cannot read board file {path}: {message}")]
    BoardFile {
        /// The path given.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The board file is not valid TOML or has a missing, unknown or mistyped key.
    #[error("invalid board description: {message}")]
    BoardSyntax {
        /// The TOML parser's message (it names the key and line).
        message: String,
    },
    /// A board value is out of range.
    #[error("invalid board description: key `{key}`: {reason}")]
    BoardValue {
        /// The offending key.
        key: String,
        /// Why it is refused.
        reason: String,
    },
    /// Fewer than nine holes were found.
    #[error("found {found} board holes, expected 9{}", missing_text(.missing))]
    MissingHoles {
        /// How many were found.
        found: usize,
        /// The grid positions (1..9) without a hole, when the grid could be recognised.
        missing: Vec<usize>,
    },
    /// More than nine holes, or holes outside the 3x3 window.
    #[error("found {found} board holes, expected 9: extra hole(s) at {extra_px:?} px")]
    ExtraHoles {
        /// How many were found.
        found: usize,
        /// Pixel positions (u, v) of the holes that do not belong to the grid.
        extra_px: Vec<(f64, f64)>,
    },
    /// A detected hole lies between grid nodes.
    #[error("hole at ({u:.1}, {v:.1}) px is off the 3x3 grid by {offset_steps:.2} steps")]
    OffGrid {
        /// Column of the hole, px.
        u: f64,
        /// Row of the hole, px.
        v: f64,
        /// Distance from the nearest grid node in grid steps.
        offset_steps: f64,
    },
    /// No lattice could be recognised in the centres.
    #[error("cannot recognise the 3x3 hole grid: {reason}")]
    GridNotFound {
        /// Why.
        reason: String,
    },
    /// A hole is where the board says it is not (its residual exceeds the limit).
    #[error(
        "hole {hole} is misplaced: residual {residual_px:.3} px > limit {limit_px} px \
         (wrong board file, damaged hole or misdetection)"
    )]
    Misplaced {
        /// Hole number 1..9.
        hole: usize,
        /// Its residual, px.
        residual_px: f64,
        /// The limit, px.
        limit_px: f64,
    },
    /// The estimate cannot be computed from these centres.
    #[error("degenerate calibration: {reason}")]
    Degenerate {
        /// Why.
        reason: String,
    },
    /// The board image could not be used (detection failed, image unreadable).
    #[error("board image: {0}")]
    Image(String),
    /// A calibration file could not be read, parsed or written.
    #[error("calibration file {path}: {message}")]
    CalibrationFile {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
}

fn missing_text(missing: &[usize]) -> String {
    if missing.is_empty() {
        String::new()
    } else {
        format!(": missing hole(s) {missing:?} (row-major 1..9)")
    }
}
