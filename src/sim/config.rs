//! Imaging configuration: sensor, exposure, light, optics, texture and noise.

use super::{check_positive, check_range, SimError};
use crate::image::BitDepth;
use crate::units::{Pixels, Radians};
use serde::{Deserialize, Serialize};

/// The machined-surface texture: parallel milling grooves plus a smooth random roughness.
/// Both are relative modulations of the surface reflectance (0 = none).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextureConfig {
    /// Relative amplitude of the sinusoidal grooves, in `[0, 0.5]`.
    pub groove_amplitude: f64,
    /// Groove period, px (> 1).
    pub groove_period_px: f64,
    /// Direction of the groove normal from +u towards +v, rad.
    pub groove_angle: Radians,
    /// Relative amplitude (RMS) of the random roughness, in `[0, 0.5]`.
    pub roughness_amplitude: f64,
    /// Typical wavelength of the roughness, px (> 1).
    pub roughness_scale_px: f64,
    /// Relative amplitude of a woven carbon-fibre (CFRP) pattern, in `[0, 0.5]` (0 = none):
    /// plain-weave tows of alternating direction, each with fibre striations along it.
    #[serde(default)]
    pub weave_amplitude: f64,
    /// Width of one tow of the weave, px (> 2).
    #[serde(default = "default_weave_period")]
    pub weave_period_px: f64,
    /// Direction of the weave's warp from +u towards +v, rad.
    #[serde(default)]
    pub weave_angle: Radians,
}

fn default_weave_period() -> f64 {
    30.0
}

impl Default for TextureConfig {
    fn default() -> Self {
        Self {
            groove_amplitude: 0.03,
            groove_period_px: 9.0,
            groove_angle: Radians(0.35),
            roughness_amplitude: 0.03,
            roughness_scale_px: 40.0,
            weave_amplitude: 0.0,
            weave_period_px: 30.0,
            weave_angle: Radians(0.0),
        }
    }
}

impl TextureConfig {
    /// No texture at all (uniform surface).
    pub const NONE: Self = Self {
        groove_amplitude: 0.0,
        groove_period_px: 9.0,
        groove_angle: Radians(0.0),
        roughness_amplitude: 0.0,
        roughness_scale_px: 40.0,
        weave_amplitude: 0.0,
        weave_period_px: 30.0,
        weave_angle: Radians(0.0),
    };

    /// Checks every field; the error names the bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        check_range(
            "texture.groove_amplitude",
            self.groove_amplitude,
            0.0,
            0.5,
            "must be in [0, 0.5]",
        )?;
        check_range(
            "texture.groove_period_px",
            self.groove_period_px,
            1.0,
            1e5,
            "must be in [1, 1e5] px",
        )?;
        check_range(
            "texture.groove_angle",
            self.groove_angle.0,
            -100.0,
            100.0,
            "must be finite",
        )?;
        check_range(
            "texture.roughness_amplitude",
            self.roughness_amplitude,
            0.0,
            0.5,
            "must be in [0, 0.5]",
        )?;
        check_range(
            "texture.roughness_scale_px",
            self.roughness_scale_px,
            1.0,
            1e5,
            "must be in [1, 1e5] px",
        )?;
        check_range(
            "texture.weave_amplitude",
            self.weave_amplitude,
            0.0,
            0.5,
            "must be in [0, 0.5]",
        )?;
        check_range(
            "texture.weave_period_px",
            self.weave_period_px,
            2.0,
            1e5,
            "must be in [2, 1e5] px",
        )?;
        check_range(
            "texture.weave_angle",
            self.weave_angle.0,
            -100.0,
            100.0,
            "must be finite",
        )?;
        Ok(())
    }
}

/// Sensor noise: photon shot noise from a finite full-well capacity, and Gaussian read noise.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseConfig {
    /// Electrons at full scale (exposure 1, gain 1, reflectance 1). `None`: no shot noise.
    /// With 10 000 e- an 8-bit pixel at 200 DN has a shot noise of ~2.3 DN.
    pub full_well_electrons: Option<f64>,
    /// Read noise standard deviation in DN of the output bit depth (before gain), >= 0.
    pub read_noise_dn: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self {
            full_well_electrons: Some(10_000.0),
            read_noise_dn: 0.5,
        }
    }
}

impl NoiseConfig {
    /// No noise at all: the image is the exact irradiance, rounded.
    pub const NONE: Self = Self {
        full_well_electrons: None,
        read_noise_dn: 0.0,
    };

    /// Checks every field; the error names the bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        if let Some(fw) = self.full_well_electrons {
            check_range(
                "noise.full_well_electrons",
                fw,
                1.0,
                1e9,
                "must be in [1, 1e9] e-",
            )?;
        }
        check_range(
            "noise.read_noise_dn",
            self.read_noise_dn,
            0.0,
            1e5,
            "must be >= 0 DN and finite",
        )?;
        Ok(())
    }
}

/// How the scene becomes pixel values.
///
/// Pipeline (spec/sim.md#imaging): reflectance with anti-aliased edges (`supersampling`^2
/// stratified samples in every pixel an edge touches) -> times the light's illumination
/// `1 - light_falloff (r / r_corner)^2` -> Gaussian optics blur `blur_sigma_px` -> times
/// `exposure * gain * full scale` -> shot and read noise -> rounding and clipping to
/// `[0, full scale]` of `bit_depth`.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImagingConfig {
    /// Image width, px (1296 for the paper's Baumer camera).
    pub width: usize,
    /// Image height, px (966).
    pub height: usize,
    /// 8- or 16-bit output.
    pub bit_depth: BitDepth,
    /// Reflectance of the machined surface, as a fraction of full scale at exposure 1.
    pub surface_level: f64,
    /// Reflectance of the hole interior (and countersink), fraction of full scale.
    pub hole_level: f64,
    /// Relative exposure: 1 is nominal, < 1 under-, > 1 over-exposed (clipping).
    pub exposure: f64,
    /// Linear analogue gain (multiplies signal and noise), > 0.
    pub gain: f64,
    /// Optics blur: standard deviation of the Gaussian point-spread function, px (0 = none).
    pub blur_sigma_px: f64,
    /// Illumination falloff of the annular light at the image corners, in `[0, 1)`.
    pub light_falloff: f64,
    /// Linear illumination gradient (relative change per px along u and v from the image
    /// centre; the illumination is clamped at 0): the light's fall-off across a hole.
    #[serde(default)]
    pub light_gradient_per_px: [f64; 2],
    /// Samples per pixel side on edge pixels (area coverage by `n x n` stratified samples).
    pub supersampling: u32,
    /// Surface texture.
    pub texture: TextureConfig,
    /// Sensor noise.
    pub noise: NoiseConfig,
}

impl Default for ImagingConfig {
    /// The paper's camera (1296x966, 8-bit) at nominal exposure with the clean-set
    /// disturbances of issue 3: 1 px blur, ~2 DN noise, mild texture and falloff.
    fn default() -> Self {
        Self {
            width: 1296,
            height: 966,
            bit_depth: BitDepth::Eight,
            surface_level: 0.78,
            hole_level: 0.08,
            exposure: 1.0,
            gain: 1.0,
            blur_sigma_px: 1.0,
            light_falloff: 0.15,
            light_gradient_per_px: [0.0, 0.0],
            supersampling: 16,
            texture: TextureConfig::default(),
            noise: NoiseConfig::default(),
        }
    }
}

impl ImagingConfig {
    /// An ideal sensor: no blur, noise, texture or falloff (for exact-geometry tests).
    pub fn ideal(width: usize, height: usize, bit_depth: BitDepth) -> Self {
        Self {
            width,
            height,
            bit_depth,
            blur_sigma_px: 0.0,
            light_falloff: 0.0,
            texture: TextureConfig::NONE,
            noise: NoiseConfig::NONE,
            ..Self::default()
        }
    }

    /// Validates and returns the configuration (validation on construction).
    pub fn checked(self) -> Result<Self, SimError> {
        self.validate()?;
        Ok(self)
    }

    /// Checks every field; the error names the bad one. Every renderer calls this first.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.width == 0 || self.width > 16384 {
            return Err(SimError::InvalidField {
                field: "imaging.width",
                value: self.width as f64,
                reason: "must be in 1..=16384 px",
            });
        }
        if self.height == 0 || self.height > 16384 {
            return Err(SimError::InvalidField {
                field: "imaging.height",
                value: self.height as f64,
                reason: "must be in 1..=16384 px",
            });
        }
        check_range(
            "imaging.surface_level",
            self.surface_level,
            0.0,
            10.0,
            "must be in [0, 10]",
        )?;
        check_range(
            "imaging.hole_level",
            self.hole_level,
            0.0,
            10.0,
            "must be in [0, 10]",
        )?;
        check_positive(
            "imaging.exposure",
            self.exposure,
            1e3,
            "must be > 0 and <= 1000",
        )?;
        check_positive("imaging.gain", self.gain, 1e4, "must be > 0 and <= 10000")?;
        check_range(
            "imaging.blur_sigma_px",
            self.blur_sigma_px,
            0.0,
            50.0,
            "must be in [0, 50] px",
        )?;
        check_range(
            "imaging.light_falloff",
            self.light_falloff,
            0.0,
            0.99,
            "must be in [0, 0.99]",
        )?;
        for g in self.light_gradient_per_px {
            check_range(
                "imaging.light_gradient_per_px",
                g,
                -0.1,
                0.1,
                "must be in [-0.1, 0.1] per px",
            )?;
        }
        if self.supersampling == 0 || self.supersampling > 64 {
            return Err(SimError::InvalidField {
                field: "imaging.supersampling",
                value: f64::from(self.supersampling),
                reason: "must be in 1..=64",
            });
        }
        self.texture.validate()?;
        self.noise.validate()?;
        Ok(())
    }

    /// The blur as a typed length.
    pub fn blur_sigma(&self) -> Pixels {
        Pixels(self.blur_sigma_px)
    }
}
