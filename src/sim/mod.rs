//! Image simulator with exact ground truth (issue 3, "The simulator"; spec/sim.md).
//!
//! Renders what the drilling camera sees: dark holes on a bright machined surface under the
//! coaxial annular light (paper Section 2.2 and Figs. 9 and 16), with anti-aliased edges,
//! optics blur, light falloff, surface texture, shot and read noise, exposure and gain with
//! clipping, burrs and dust. Every random choice comes from a seeded `ChaCha8Rng`, so the
//! same inputs and seed give the same image bit for bit.
//!
//! Geometry is the paper's weak-perspective camera (eq. 3) with the rectangular pixels of
//! Section 4: a point `(x, y)` mm of the camera-TCP plane is imaged at
//! `u = (W-1)/2 + x / k_x`, `v = (H-1)/2 + y / k_y` (ARCHITECTURE.md pixel convention). Under this
//! affine model a circle images to an ellipse whose centre is *exactly* the image of the
//! circle's centre, so the ground truth [`TrueEllipse::centre`] is both the ellipse centre and the
//! projected hole centre (no perspective eccentricity exists in the model).
//!
//! Entry points:
//! - [`render_reference_hole`]: one reference hole given in mm and px ([`HoleSpec`]);
//! - [`render_board`]: the calibration board's 3x3 hole array ([`BoardSpec`]);
//! - [`render_scene`]: holes of a workpiece seen from a camera-TCP pose ([`SceneSpec`]);
//! - [`render_ellipses`]: the general renderer on image ellipses;
//! - [`reference_case`]: seeded test cases per disturbance [`Category`].

mod board;
mod config;
mod features;
mod geometry;
mod presets;
mod render;
mod scene;
mod surface;

pub use board::{render_board, BoardSpec, BOARD_HOLE_COUNT};
pub use config::{ImagingConfig, NoiseConfig, TextureConfig};
pub use features::{Blob, Burr, DisturbanceConfig, Disturbances, Dust, Fibre};
pub use geometry::{HoleSpec, TrueEllipse};
pub use presets::{reference_case, reference_case_spec, CaseSpec, Category};
pub use render::{
    render_ellipses, render_reference_hole, visibility, HoleTruth, Rendering, Visibility,
};
pub use scene::{render_scene, CameraModel, SceneSpec, WorkpieceHole};
pub use surface::{
    occluder_half_plane, rim_visible_fraction, Chamfer, Occluder, Overlay, RingLight, SurfaceConfig,
};

/// What is wrong with a simulator input. Every variant names the offending field.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A numeric field is NaN, infinite, or outside its allowed range.
    #[error("invalid simulator field `{field}` = {value}: {reason}")]
    InvalidField {
        /// Field path, e.g. `imaging.blur_sigma_px`.
        field: &'static str,
        /// The value given (as f64; counts and sizes are converted).
        value: f64,
        /// The allowed range or why the value is refused.
        reason: &'static str,
    },
    /// A reference to another item (e.g. a burr on hole 3 when there are 2 holes) is wrong.
    #[error("invalid simulator reference `{field}` = {index}: {reason}")]
    InvalidIndex {
        /// Field path.
        field: &'static str,
        /// The index given.
        index: usize,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The geometry cannot be imaged (e.g. a hole plane seen edge-on).
    #[error("degenerate geometry for `{field}`: {reason}")]
    Degenerate {
        /// Field path.
        field: &'static str,
        /// What is degenerate.
        reason: String,
    },
}

/// Checks that `value` is finite and within `[min, max]`; the error names `field`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    reason: &'static str,
) -> Result<(), SimError> {
    if value.is_finite() && value >= min && value <= max {
        Ok(())
    } else {
        Err(SimError::InvalidField {
            field,
            value,
            reason,
        })
    }
}

/// Checks that `value` is finite and strictly positive (and at most `max`).
pub(crate) fn check_positive(
    field: &'static str,
    value: f64,
    max: f64,
    reason: &'static str,
) -> Result<(), SimError> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(SimError::InvalidField {
            field,
            value,
            reason,
        })
    }
}

/// Independent random streams derived from one seed (ChaCha8 stream ids), so that changing
/// e.g. the number of dust fibres does not change the noise field.
pub(crate) mod streams {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Surface texture phases and directions.
    pub const TEXTURE: u64 = 1;
    /// Random burrs and dust.
    pub const DISTURBANCES: u64 = 2;
    /// Shot and read noise.
    pub const NOISE: u64 = 3;
    /// Random case parameters of the presets.
    pub const CASE: u64 = 4;
    /// Glints and scratches of the real-surface items.
    pub const SURFACE: u64 = 5;

    //= spec/sim.md#determinism
    //# The same inputs and seed MUST give the same image bit for bit.
    /// The generator for `stream` of `seed`.
    pub fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        r.set_stream(stream);
        r
    }
}
