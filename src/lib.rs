//! # drillvision
//!
//! Reference implementation of the monocular vision system for robotic drilling of
//! Zhu, Mei, Yan and Ke, "Development of a monocular vision system for robotic drilling",
//! J. Zhejiang Univ. Sci. C 15(8), 2014, doi:10.1631/jzus.C1300379.
//!
//! A camera on the drilling end-effector looks at a pre-drilled reference hole; the offset of
//! the hole from the *camera TCP* (the camera frame moved along its optical axis by the object
//! distance) tells how far the robot is off, free of Abbe errors (paper Section 2.1).
//!
//! Map of the crate (see ARCHITECTURE.md):
//! - [`units`]: typed quantities (mm, px, rad, mm/px) and image vs plane points;
//! - [`image`]: the grey-level image type, decoding and atomic saving;
//! - [`camera`]: the `Camera` trait;
//! - [`atomic_file`]: never-half-written outputs, locks for read-modify-write;
//! - [`input_file`]: bounded reading of the files a user gives;
//! - [`axis`]: drill-axis verification (Section 5, steps 7-8) and the paper's Table 1;
//! - [`uncertainty`]: Monte Carlo (JCGM 101/102) and GUM uncertainty evaluation, the vision
//!   system's error model and budgets.
//! - [`calib`]: the board calibration (Section 4);
//! - [`robot`]: the `Robot` and light-source traits and the simulated robot;
//! - [`measure`]: measurement, feature search, XML records and compensation (Section 2.2);
//! - [`sim`]: the image simulator with exact ground truth;
//! - [`pose`]: exact rigid poses, small pose errors and the paper's first-order matrices;
//! - [`equations`]: the paper's equations (1)-(13), one module each;
//! - [`detect`]: the reference-hole detector (saliency-snake, sub-pixel, baselines).

#![deny(missing_docs)]

pub mod atomic_file;
pub mod calib;
pub mod camera;
#[cfg(feature = "console")]
pub mod console;
pub mod detect;
pub mod image;
pub mod input_file;
pub mod measure;
pub mod optics;
pub mod robot;
pub mod sim;
pub mod uncertainty;

// The verified core (crate drillvision-core), re-exported under its historical paths: every
// computation of eqs. (1)-(13) in this crate calls these modules.
pub use drillvision_core::{axis, equations, pose, units};

/// The software version recorded in every output file (calibrations, records, reports).
pub const SOFTWARE_VERSION: &str = concat!(env!("CARGO_PKG_NAME"), " ", env!("CARGO_PKG_VERSION"));
