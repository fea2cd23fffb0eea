//! Seeded reference-hole test cases per disturbance category (issue 3 accuracy targets,
//! paper Fig. 9: exposure, noise, burrs, dust).

use super::config::{ImagingConfig, NoiseConfig, TextureConfig};
use super::features::DisturbanceConfig;
use super::geometry::HoleSpec;
use super::render::{render_reference_hole, Rendering};
use super::surface::{Chamfer, Occluder, RingLight};
use super::{streams, SimError};
use crate::image::BitDepth;
use crate::units::{Millimetres, MmPerPixel, PixelPoint, Radians};
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// A category of reference-hole images.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Category {
    /// Nominal exposure, 1 px blur, ~2 DN noise, mild texture and falloff.
    Clean,
    /// Clean plus 3-5 burrs of 3-12 px intruding into the hole.
    Burrs,
    /// Clean plus 2 dust fibres and 2 dust blobs crossing the edge.
    Dust,
    /// Full well 800 e- and 3 DN read noise (~8 DN at the surface).
    HeavyNoise,
    /// Exposure 0.25 (surface ~50 DN).
    UnderExposed,
    /// Exposure 2.5 (surface clipped at full scale, hole ~50 DN).
    OverExposed,
    /// Clean, hole plane tilted by 0.1-0.35 rad about a random axis.
    Tilted,
    /// Clean plus the coaxial ring light's specular reflection: a bright annulus from
    /// 1-1.12 to 1.15-1.57 hole radii, 0.95-1.4 of full scale, modulated by +-30 % around the
    /// hole (partly saturated), and 3-6 saturated glints.
    RingLight,
    /// Clean plus a chamfer ring out to 1.10-1.25 bore radii, brighter (0.95-1.1 of full
    /// scale, even seeds) or darker (0.28-0.45, odd seeds) than the surface.
    Chamfer,
    /// Clean plus an occluder (straight edge) over 20-45 % of the rim, dark like the bore
    /// (odd seeds, 0.03-0.08) or bright (even seeds, 0.95-1.2).
    Occluded,
    /// Clean with strong defocus (blur sigma 2.5-4 px) and an illumination gradient of
    /// 0.04-0.08 % per px in a random direction (the light's fall-off across the edge).
    Defocus,
    /// Clean with a woven CFRP surface (tows 20-40 px, amplitude 0.15-0.25) under primer
    /// (roughness 0.04 at 6 px) instead of the milling texture, and 2-4 scratches across
    /// the rim.
    Cfrp,
    /// Clean with a 3.2 mm pilot hole (radius ~74 px).
    Pilot,
    /// Clean on a 5 MP 16-bit sensor: 2448x2048 px, k_x = 0.0108, k_y = 0.0109 mm/px (radius
    /// 185-278 px), centred within 300 px of the image centre.
    Sensor5Mp,
}

impl Category {
    /// All categories, in a fixed order.
    pub const ALL: [Category; 7] = [
        Category::Clean,
        Category::Burrs,
        Category::Dust,
        Category::HeavyNoise,
        Category::UnderExposed,
        Category::OverExposed,
        Category::Tilted,
    ];

    /// The categories of real aerospace surfaces (issue 14), in a fixed order.
    pub const REAL_SURFACES: [Category; 7] = [
        Category::RingLight,
        Category::Chamfer,
        Category::Occluded,
        Category::Defocus,
        Category::Cfrp,
        Category::Pilot,
        Category::Sensor5Mp,
    ];
}

/// Everything that defines one seeded case; render it with [`CaseSpec::render`].
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseSpec {
    /// Category.
    pub category: Category,
    /// The hole.
    pub hole: HoleSpec,
    /// Disturbances.
    pub disturbances: DisturbanceConfig,
    /// Imaging.
    pub imaging: ImagingConfig,
    /// Seed.
    pub seed: u64,
}

impl CaseSpec {
    /// Renders the case.
    pub fn render(&self) -> Result<Rendering, SimError> {
        render_reference_hole(&self.hole, &self.disturbances, &self.imaging, self.seed)
    }
}

/// The case of `category` for `seed`: a 4-6 mm hole (k_x = 0.0216, k_y = 0.0218 mm/px, so
/// a radius of ~90-140 px) centred within +-150 px of the image centre at a random sub-pixel
/// position, on the default 1296x966 8-bit camera.
//= spec/sim.md#presets
//# The reference case of every category of `Category::ALL` MUST be a hole of 4 to 6 mm diameter seen at k_x = 0.0216
//# and k_y = 0.0218 mm/px, so of radius 90 to 140 px, centred within 150 px of the image centre
//# along each axis, on a 1296x966 8-bit frame.
//= spec/sim.md#presets
//# The burrs category MUST add 3 to 5 burrs, the dust category 2 fibres and 2 blobs, the heavy-noise
//# category a full well of 800 electrons with 3 grey levels of read noise, the under- and
//# over-exposed categories an exposure of 0.25 and 2.5, and the tilted category a tilt of 0.1 to
//# 0.35 rad about an axis at a random angle; every other setting of a case MUST be that of the
//# clean case of the same seed.
//= spec/sim.md#presets
//# The real-surface categories MUST each change only their own settings of the clean case of
//# the same seed: a ring-light reflection with glints, a chamfer, an occluder over 20 to 45 % of
//# the rim, a blur of 2.5 to 4 px with an illumination gradient, a woven surface with scratches,
//# a 3.2 mm hole, or a 2448x2048 16-bit frame at half the clean case's mm per px.
pub fn reference_case_spec(category: Category, seed: u64) -> CaseSpec {
    let mut rng = streams::rng(seed, streams::CASE);
    let c = PixelPoint::image_centre(1296, 966);
    let centre = PixelPoint::new(
        c.u + (rng.random::<f64>() - 0.5) * 300.0,
        c.v + (rng.random::<f64>() - 0.5) * 300.0,
    );
    let diameter = Millimetres(4.0 + 2.0 * rng.random::<f64>());
    let tilt = 0.1 + 0.25 * rng.random::<f64>();
    let tilt_axis = rng.random::<f64>() * std::f64::consts::PI;
    let mut hole = HoleSpec {
        diameter,
        centre,
        tilt: Radians(0.0),
        tilt_axis: Radians(0.0),
        k_x: MmPerPixel(0.0216),
        k_y: MmPerPixel(0.0218),
    };
    let mut imaging = ImagingConfig::default();
    let mut disturbances = DisturbanceConfig::default();
    match category {
        Category::Clean => {}
        Category::Burrs => {
            disturbances.burr_count = 3 + (rng.random::<f64>() * 3.0) as u32;
        }
        Category::Dust => {
            disturbances.fibre_count = 2;
            disturbances.blob_count = 2;
        }
        Category::HeavyNoise => {
            imaging.noise = NoiseConfig {
                full_well_electrons: Some(800.0),
                read_noise_dn: 3.0,
            };
        }
        Category::UnderExposed => imaging.exposure = 0.25,
        Category::OverExposed => imaging.exposure = 2.5,
        Category::Tilted => {
            hole.tilt = Radians(tilt);
            hole.tilt_axis = Radians(tilt_axis);
        }
        Category::RingLight => {
            let inner = 1.0 + 0.12 * rng.random::<f64>();
            disturbances.surface.ring_light = Some(RingLight {
                inner_scale: inner,
                outer_scale: inner + 0.15 + 0.3 * rng.random::<f64>(),
                level: 0.95 + 0.45 * rng.random::<f64>(),
                modulation: 0.3,
                phase: Radians(rng.random::<f64>() * TAU),
            });
            disturbances.surface.glint_count = 3 + (rng.random::<f64>() * 4.0) as u32;
        }
        Category::Chamfer => {
            let outer_scale = 1.10 + 0.15 * rng.random::<f64>();
            let x = rng.random::<f64>();
            let level = if seed.is_multiple_of(2) {
                0.95 + 0.15 * x
            } else {
                0.28 + 0.17 * x
            };
            disturbances.surface.chamfer = Some(Chamfer { outer_scale, level });
        }
        Category::Occluded => {
            let covered_fraction = 0.20 + 0.25 * rng.random::<f64>();
            let direction = Radians(rng.random::<f64>() * TAU);
            let x = rng.random::<f64>();
            let level = if !seed.is_multiple_of(2) {
                0.03 + 0.05 * x
            } else {
                0.95 + 0.25 * x
            };
            disturbances.surface.occluder = Some(Occluder {
                direction,
                covered_fraction,
                level,
            });
        }
        Category::Defocus => {
            imaging.blur_sigma_px = 2.5 + 1.5 * rng.random::<f64>();
            let g = 0.0004 + 0.0004 * rng.random::<f64>();
            let (s, c) = (rng.random::<f64>() * TAU).sin_cos();
            imaging.light_gradient_per_px = [g * c, g * s];
        }
        Category::Cfrp => {
            imaging.texture = TextureConfig {
                groove_amplitude: 0.0,
                roughness_amplitude: 0.04,
                roughness_scale_px: 6.0,
                weave_amplitude: 0.15 + 0.1 * rng.random::<f64>(),
                weave_period_px: 20.0 + 20.0 * rng.random::<f64>(),
                weave_angle: Radians(rng.random::<f64>() * std::f64::consts::PI),
                ..TextureConfig::default()
            };
            disturbances.surface.scratch_count = 2 + (rng.random::<f64>() * 3.0) as u32;
        }
        Category::Pilot => hole.diameter = Millimetres(3.2),
        Category::Sensor5Mp => {
            imaging.width = 2448;
            imaging.height = 2048;
            imaging.bit_depth = BitDepth::Sixteen;
            hole.k_x = MmPerPixel(0.0108);
            hole.k_y = MmPerPixel(0.0109);
            let c5 = PixelPoint::image_centre(2448, 2048);
            hole.centre = PixelPoint::new(
                c5.u + (hole.centre.u - c.u) * 2.0,
                c5.v + (hole.centre.v - c.v) * 2.0,
            );
        }
    }
    CaseSpec {
        category,
        hole,
        disturbances,
        imaging,
        seed,
    }
}

/// Renders the case of `category` for `seed` (see [`reference_case_spec`]).
pub fn reference_case(category: Category, seed: u64) -> Result<Rendering, SimError> {
    reference_case_spec(category, seed).render()
}
