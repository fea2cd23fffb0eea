//! The reference-hole detector (paper Section 3): the saliency-snake method, its sub-pixel
//! refinement, and the paper's two baselines.
//!
//! Entry points:
//! - [`detect`]: one hole in a whole image;
//! - [`detect_in_region`]: one hole in a rectangular region of interest (results in
//!   full-image pixels);
//! - [`find_hole_regions`]: the candidate hole regions of an image (e.g. the nine holes of
//!   the calibration board), to pass to [`detect_in_region`].
//!
//! One algorithm per module: [`saliency`] (frequency-tuned saliency, downsampling),
//! [`threshold`] (fixed `T_s`, Otsu), [`contours`] (Suzuki-Abe), [`conic`] (direct
//! least-squares ellipse fit), [`geometric`] (robust geometric fit), [`voting`] (six-point
//! voting), [`snake`] (greedy snake), [`subpixel`] (edges along normals), [`hough`] (Xie-Ji).
//! The pipelines that chain them live here. Specification: `spec/detector.md`.
//!
//! Coordinates: ARCHITECTURE.md, "Conventions" (u right, v down, (0, 0) the centre of the top-left pixel). The
//! reported centre is the centre of the *image ellipse*; no perspective correction is applied.

// `!(x > 0.0)` is the NaN-safe form of the checks on fitted values: NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[allow(unsafe_code)] // run-time AVX2 dispatch, sound by the feature check
mod avx2;
pub mod conic;
pub mod contours;
pub mod edge_model;
pub mod ellipse;
pub mod geometric;
pub mod hough;
pub mod reflection;
pub mod rings;
pub mod saliency;
pub mod select;
pub mod snake;
pub mod subpixel;
mod sym3;
pub mod threshold;
pub mod voting;

pub use conic::ConicError;
pub use ellipse::Ellipse;
pub use select::{Candidate, Polarity, Verdict};

use crate::image::GreyImage;
use crate::units::{PixelPoint, Pixels, Radians};
use saliency::ByteImage;
use std::fmt;

/// A detection method.
#[derive(
    Copy, Clone, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's saliency-snake method: saliency, threshold `T_s`, contours, six-point
    /// voting, greedy snake, direct least-squares fit of the snake points.
    SaliencySnake,
    /// The saliency-snake method followed by sub-pixel edges along the ellipse normals and
    /// a robust geometric fit (beyond the paper). The most accurate robust method, and the
    /// default.
    #[default]
    SaliencySnakeSubpixel,
    /// Baseline: Otsu threshold, contours, direct least-squares fit of the largest contour.
    LeastSquares,
    /// Baseline: Hough ellipse transform (Xie & Ji 2002) on the Otsu contours.
    Hough,
}

impl Method {
    /// Every method, in the order of the CLI help.
    pub const ALL: [Method; 4] = [
        Method::SaliencySnake,
        Method::SaliencySnakeSubpixel,
        Method::LeastSquares,
        Method::Hough,
    ];

    /// The CLI / JSON name (`saliency-snake`, `saliency-snake-subpixel`, `least-squares`,
    /// `hough`).
    pub fn name(self) -> &'static str {
        match self {
            Method::SaliencySnake => "saliency-snake",
            Method::SaliencySnakeSubpixel => "saliency-snake-subpixel",
            Method::LeastSquares => "least-squares",
            Method::Hough => "hough",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown detection method {s:?}; use one of saliency-snake, \
                     saliency-snake-subpixel, least-squares, hough"
                )
            })
    }
}

/// Why a detection failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    /// A configuration value is out of range.
    #[error("invalid detector configuration: {field} = {value}: {reason}")]
    InvalidConfig {
        /// The field name.
        field: &'static str,
        /// Its value, formatted.
        value: String,
        /// What is required.
        reason: &'static str,
    },
    /// The image (or region) has no contrast: all black, blank or constant.
    #[error(
        "image is empty: grey levels span only {min}..{max} (no contrast to detect a hole in)"
    )]
    EmptyImage {
        /// Smallest grey level.
        min: u16,
        /// Largest grey level.
        max: u16,
    },
    /// The image is saturated: (almost) every pixel at full scale.
    #[error("image is saturated: {percent:.1} % of the pixels are at full scale {max}")]
    Saturated {
        /// Percentage of pixels at full scale.
        percent: f64,
        /// Full-scale value.
        max: u16,
    },
    /// No region large and elliptic enough to be the hole.
    #[error("no hole found: {reason}{}", select::CandidateList(candidates))]
    NoHole {
        /// What was missing.
        reason: String,
        /// The salient blobs seen, each with the selection test it failed.
        candidates: Vec<Candidate>,
    },
    /// The hole touches or crosses the border of the image or region.
    #[error("the hole is cut by the image/region border (ellipse at u={u:.1}, v={v:.1} px reaches the edge)")]
    CutByBorder {
        /// Approximate centre column (px, full image).
        u: f64,
        /// Approximate centre row (px, full image).
        v: f64,
    },
    /// More than one hole-like region passes the selection: which one is meant is
    /// ambiguous.
    #[error("{count} hole candidates found where one was expected (give the expected radius, polarity or position, or use find_hole_regions / detect_in_region){}", select::CandidateList(candidates))]
    SeveralCandidates {
        /// Number of kept candidates.
        count: usize,
        /// Every salient blob seen, kept or with the test it failed.
        candidates: Vec<Candidate>,
    },
    /// The region of interest is empty or outside the image.
    #[error("region {u0},{v0} {width}x{height} px is empty or outside the {image_width}x{image_height} image")]
    BadRegion {
        /// Left column.
        u0: usize,
        /// Top row.
        v0: usize,
        /// Width.
        width: usize,
        /// Height.
        height: usize,
        /// Image width.
        image_width: usize,
        /// Image height.
        image_height: usize,
    },
    /// Too little of the rim is visible (an occluder over it) to measure the hole.
    #[error("only {:.0} % of the rim of the hole at u={u:.1}, v={v:.1} px is visible; at least {:.0} % is needed (min_rim_fraction)", 100.0 * visible_fraction, 100.0 * minimum)]
    RimHidden {
        /// The visible fraction of the rim (edge points over normals).
        visible_fraction: f64,
        /// The configured minimum.
        minimum: f64,
        /// Approximate centre column (px, full image).
        u: f64,
        /// Approximate centre row (px, full image).
        v: f64,
    },
    /// An ellipse fit failed.
    #[error("ellipse fit failed in the {stage} stage: {source}")]
    Fit {
        /// The pipeline stage.
        stage: &'static str,
        /// The fit's error.
        source: ConicError,
    },
}

/// Tunable parameters of the detector, with the defaults of [`Default`]. Build a validated
/// [`DetectorConfig`] from them with [`DetectorConfig::new`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectorParams {
    /// Integer downsampling factor for the saliency map, thresholds, contours, voting and
    /// Hough (default 4: a 1296x966 frame becomes 324x241). 1..=16.
    pub downsample: usize,
    /// `T_s`: fixed threshold of the 0..255 saliency map (default 96: the hole interior maps
    /// near 255, the surface near 0; 96 leaves room for light falloff). 1..=254.
    pub t_s: u8,
    /// Smallest hole radius accepted (full-resolution px, default 8).
    pub min_radius_px: f64,
    /// `eps_d`: distance (full-resolution px) within which a contour point votes for a
    /// candidate ellipse (default 2 px = half a downsampled pixel at factor 4). > 0.
    pub eps_d_px: f64,
    /// `M`: number of six-point candidate ellipses (default 200: with 80 % of the contour on
    /// the hole, P(no all-inlier draw) = (1 - 0.8^6)^200 < 1e-20). >= 1.
    pub m_candidates: usize,
    /// Seed of the voting's random draws (default 0x5EED).
    pub seed: u64,
    /// Spacing of the snake points along the contour (px, default 3). >= 1.
    pub snake_spacing_px: f64,
    /// Snake continuity weight alpha (default 1, Williams & Shah).
    pub snake_alpha: f64,
    /// Snake curvature weight beta (default 1, Williams & Shah).
    pub snake_beta: f64,
    /// Snake image weight gamma (default 1.2, Williams & Shah).
    pub snake_gamma: f64,
    /// Snake neighbourhood radius (px, default 1: 3x3 as Williams & Shah). 1..=5.
    pub snake_radius: usize,
    /// `eps_n`: the snake stops when fewer than this many points moved (default 3). >= 1.
    pub eps_n: usize,
    /// Snake iteration cap (default 100). >= 1.
    pub snake_max_iterations: usize,
    /// Spacing of the sub-pixel normals along the ellipse (px, default 1). > 0.
    pub subpixel_spacing_px: f64,
    /// Half-length of each normal profile (px, default 5). > window.
    pub subpixel_search_px: f64,
    /// Half-width of the edge centroid window on a profile (px, default 2.5). > 0.
    pub subpixel_window_px: f64,
    /// Sub-pixel passes: edges along the normals of the snake's ellipse, then of the previous
    /// pass's fit (default 2); passes before the last use every second normal. 1..=4.
    pub subpixel_passes: usize,
    /// Tukey constant of the robust fit in robust standard deviations (default 4.685).
    pub tukey_c: f64,
    /// Smallest grey-level range, as a fraction of full scale, for an image to be worth
    /// searching (default 0.04).
    pub min_contrast: f64,
    /// A second hole-like region at least this fraction of the largest one's area makes
    /// [`detect`] fail with [`DetectError::SeveralCandidates`] (default 0.25). 0..=1.
    pub several_ratio: f64,
    /// At most this many edge points enter the Hough transform (default 240).
    pub hough_max_points: usize,
    /// Polarity of the hole against its surround (default dark: the bore under coaxial
    /// light). Blobs of the other polarity are not candidates.
    pub polarity: Polarity,
    /// Expected semi-major axis of the hole, `[min, max]` px (tolerance included; see
    /// [`DetectorParams::expected_radius`]); `None`: any radius from `min_radius_px`.
    pub radius_range_px: Option<[f64; 2]>,
    /// Smallest axis ratio b/a of a candidate (default 0.3; the cosine of the largest
    /// tilt the hole may have). (0, 1].
    pub min_axis_ratio: f64,
    /// A position (full-image px) near which the hole must be, with `near_radius_px`;
    /// `None`: the image centre (the camera TCP).
    pub near_px: Option<[f64; 2]>,
    /// Largest distance of the hole's centre from `near_px` (px); `None`: no test.
    pub near_radius_px: Option<f64>,
    /// Smallest visible fraction of the rim (default 0.5): a hole whose fitted edge points
    /// cover less of its rim is refused ([`DetectError::RimHidden`]). (0, 1].
    pub min_rim_fraction: f64,
}

impl DetectorParams {
    /// The radius range of a hole of diameter `diameter_mm` seen at `k_x`, `k_y` (mm/px),
    /// widened by the relative `tolerance` and, for the lower end, by the cosine of the
    /// largest tilt `max_tilt_rad`: `[min(r_u, r_v) cos(tilt) (1 - tol), max(r_u, r_v)
    /// (1 + tol)]` with `r_u = d / (2 k_x)`, `r_v = d / (2 k_y)`.
    pub fn expected_radius(
        diameter_mm: f64,
        k_x: f64,
        k_y: f64,
        tolerance: f64,
        max_tilt_rad: f64,
    ) -> [f64; 2] {
        let (ru, rv) = (0.5 * diameter_mm / k_x, 0.5 * diameter_mm / k_y);
        [
            ru.min(rv) * max_tilt_rad.cos() * (1.0 - tolerance),
            ru.max(rv) * (1.0 + tolerance),
        ]
    }
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            downsample: 4,
            t_s: 96,
            min_radius_px: 8.0,
            eps_d_px: 2.0,
            m_candidates: 200,
            seed: 0x5EED,
            snake_spacing_px: 3.0,
            snake_alpha: 1.0,
            snake_beta: 1.0,
            snake_gamma: 1.2,
            snake_radius: 1,
            eps_n: 3,
            snake_max_iterations: 100,
            subpixel_spacing_px: 1.0,
            subpixel_search_px: 5.0,
            subpixel_window_px: 2.5,
            subpixel_passes: 2,
            tukey_c: geometric::TUKEY_C,
            min_contrast: 0.04,
            several_ratio: 0.25,
            hough_max_points: 240,
            polarity: Polarity::Dark,
            radius_range_px: None,
            min_axis_ratio: 0.3,
            near_px: None,
            near_radius_px: None,
            min_rim_fraction: 0.5,
        }
    }
}

/// A validated detector configuration (`Default` holds the defaults of [`DetectorParams`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DetectorConfig {
    p: DetectorParams,
}

fn bad(field: &'static str, value: impl fmt::Display, reason: &'static str) -> DetectError {
    DetectError::InvalidConfig {
        field,
        value: value.to_string(),
        reason,
    }
}

impl DetectorConfig {
    /// Validates the parameters.
    //= spec/detector.md#configuration
    //# Every parameter MUST be validated when the configuration is built, and a value out
    //# of range MUST be an error that names the field.
    pub fn new(p: DetectorParams) -> Result<Self, DetectError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !(1..=16).contains(&p.downsample) {
            return Err(bad("downsample", p.downsample, "must be 1..=16"));
        }
        if !(1..=254).contains(&p.t_s) {
            return Err(bad("t_s", p.t_s, "must be 1..=254"));
        }
        if !(pos(p.min_radius_px) && p.min_radius_px >= 2.0) {
            return Err(bad(
                "min_radius_px",
                p.min_radius_px,
                "must be finite and >= 2",
            ));
        }
        if !pos(p.eps_d_px) {
            return Err(bad("eps_d_px", p.eps_d_px, "must be finite and > 0"));
        }
        if p.m_candidates == 0 || p.m_candidates > 100_000 {
            return Err(bad("m_candidates", p.m_candidates, "must be 1..=100000"));
        }
        if !(pos(p.snake_spacing_px) && p.snake_spacing_px >= 1.0) {
            return Err(bad(
                "snake_spacing_px",
                p.snake_spacing_px,
                "must be finite and >= 1",
            ));
        }
        for (f, v) in [
            ("snake_alpha", p.snake_alpha),
            ("snake_beta", p.snake_beta),
            ("snake_gamma", p.snake_gamma),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(f, v, "must be finite and >= 0"));
            }
        }
        if !(p.snake_gamma > 0.0) {
            return Err(bad(
                "snake_gamma",
                p.snake_gamma,
                "must be > 0 (the image must pull the snake)",
            ));
        }
        if !(1..=5).contains(&p.snake_radius) {
            return Err(bad("snake_radius", p.snake_radius, "must be 1..=5"));
        }
        if p.eps_n == 0 {
            return Err(bad("eps_n", p.eps_n, "must be >= 1"));
        }
        if p.snake_max_iterations == 0 || p.snake_max_iterations > 10_000 {
            return Err(bad(
                "snake_max_iterations",
                p.snake_max_iterations,
                "must be 1..=10000",
            ));
        }
        if !(pos(p.subpixel_spacing_px) && p.subpixel_spacing_px >= 0.25) {
            return Err(bad(
                "subpixel_spacing_px",
                p.subpixel_spacing_px,
                "must be finite and >= 0.25",
            ));
        }
        if !(pos(p.subpixel_window_px) && p.subpixel_window_px >= 0.5) {
            return Err(bad(
                "subpixel_window_px",
                p.subpixel_window_px,
                "must be finite and >= 0.5",
            ));
        }
        if !(pos(p.subpixel_search_px)
            && p.subpixel_search_px > p.subpixel_window_px
            && p.subpixel_search_px <= 50.0)
        {
            return Err(bad(
                "subpixel_search_px",
                p.subpixel_search_px,
                "must be finite, larger than subpixel_window_px and <= 50",
            ));
        }
        if !(1..=4).contains(&p.subpixel_passes) {
            return Err(bad("subpixel_passes", p.subpixel_passes, "must be 1..=4"));
        }
        if !(pos(p.tukey_c) && p.tukey_c >= 1.0) {
            return Err(bad("tukey_c", p.tukey_c, "must be finite and >= 1"));
        }
        if !(p.min_contrast.is_finite() && (0.0..1.0).contains(&p.min_contrast)) {
            return Err(bad("min_contrast", p.min_contrast, "must be in [0, 1)"));
        }
        if !(p.several_ratio.is_finite() && (0.0..=1.0).contains(&p.several_ratio)) {
            return Err(bad("several_ratio", p.several_ratio, "must be in [0, 1]"));
        }
        if !(12..=2000).contains(&p.hough_max_points) {
            return Err(bad(
                "hough_max_points",
                p.hough_max_points,
                "must be 12..=2000",
            ));
        }
        if let Some([lo, hi]) = p.radius_range_px {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
                return Err(bad(
                    "radius_range_px",
                    format!("[{lo}, {hi}]"),
                    "must be finite with 0 <= min < max",
                ));
            }
        }
        if !(p.min_axis_ratio > 0.0 && p.min_axis_ratio <= 1.0) {
            return Err(bad("min_axis_ratio", p.min_axis_ratio, "must be in (0, 1]"));
        }
        if let Some([u, v]) = p.near_px {
            if !(u.is_finite() && v.is_finite()) {
                return Err(bad("near_px", format!("[{u}, {v}]"), "must be finite"));
            }
        }
        if !(p.min_rim_fraction > 0.0 && p.min_rim_fraction <= 1.0) {
            return Err(bad(
                "min_rim_fraction",
                p.min_rim_fraction,
                "must be in (0, 1]",
            ));
        }
        if let Some(r) = p.near_radius_px {
            if !pos(r) {
                return Err(bad("near_radius_px", r, "must be finite and > 0"));
            }
        }
        Ok(Self { p })
    }

    /// The parameters.
    pub fn params(&self) -> &DetectorParams {
        &self.p
    }

    fn snake_params(&self) -> snake::SnakeParams {
        snake::SnakeParams {
            spacing_px: self.p.snake_spacing_px,
            alpha: self.p.snake_alpha,
            beta: self.p.snake_beta,
            gamma: self.p.snake_gamma,
            radius: self.p.snake_radius,
            eps_n: self.p.eps_n,
            max_iterations: self.p.snake_max_iterations,
        }
    }
}

/// A rectangular region of interest in full-image pixels: columns `u0 .. u0 + width`, rows
/// `v0 .. v0 + height`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Region {
    /// Left column.
    pub u0: usize,
    /// Top row.
    pub v0: usize,
    /// Width in px.
    pub width: usize,
    /// Height in px.
    pub height: usize,
}

/// A detected hole: the fitted image ellipse and quality measures.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HoleDetection {
    /// Centre of the image ellipse in full-image pixels (no perspective correction).
    pub center: PixelPoint,
    /// Semi-major axis.
    pub semi_major: Pixels,
    /// Semi-minor axis.
    pub semi_minor: Pixels,
    /// Angle of the major axis from +u towards +v, in (-pi/2, pi/2].
    pub angle: Radians,
    /// RMS distance of the fitted points (inliers) from the ellipse.
    pub rms_px: Pixels,
    /// Fraction of the fitted points that are inliers (within `eps_d` for the direct fits,
    /// non-zero Tukey weight for the robust fit, voters for Hough).
    pub inlier_fraction: f64,
    /// The method that produced it.
    pub method: Method,
    /// A second edge concentric with the bore's (a chamfer's or countersink's outer edge,
    /// or a ring reflection's), when the default method sees one; the ellipse above is then
    /// the bore's edge.
    pub outer_edge: Option<OuterEdge>,
    /// The fraction of the rim seen (the sub-pixel method: inlier edge points over the
    /// normals of its last pass; less than 1 when an occluder, dust or burrs hide part of it).
    pub rim_visible_fraction: Option<f64>,
    /// Covariance of the centre (px^2, `[[var_u, cov_uv], [cov_uv, var_v]]`) from the
    /// sub-pixel method's robust fit (spec/detector.md, "Per-detection uncertainty"); `None`
    /// for the other methods.
    pub center_cov_px2: Option<[[f64; 2]; 2]>,
}

/// A second edge around the bore (see [`HoleDetection::outer_edge`]).
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OuterEdge {
    /// Centre of its fitted ellipse (full-image px).
    pub center: PixelPoint,
    /// Semi-major axis.
    pub semi_major: Pixels,
    /// Semi-minor axis.
    pub semi_minor: Pixels,
    /// Angle of the major axis from +u towards +v.
    pub angle: Radians,
    /// Distance between its centre and the bore's (px): the concentricity of the two.
    pub concentricity: Pixels,
}

impl HoleDetection {
    /// The fitted ellipse in full-image pixels.
    pub fn ellipse(&self) -> Ellipse {
        Ellipse {
            cu: self.center.u,
            cv: self.center.v,
            a: self.semi_major.0,
            b: self.semi_minor.0,
            angle: self.angle.0,
        }
    }

    //= spec/detector.md#coordinates
    //# The detector MUST report the centre of the fitted image ellipse in full-image pixels, without
    //# any perspective correction.
    fn from_ellipse(e: Ellipse, rms: f64, inlier_fraction: f64, method: Method) -> Self {
        Self {
            center: PixelPoint::new(e.cu, e.cv),
            semi_major: Pixels(e.a),
            semi_minor: Pixels(e.b),
            angle: Radians(e.angle),
            rms_px: Pixels(rms),
            inlier_fraction,
            method,
            outer_edge: None,
            rim_visible_fraction: None,
            center_cov_px2: None,
        }
    }

    fn translated(mut self, du: f64, dv: f64) -> Self {
        self.center.u += du;
        self.center.v += dv;
        if let Some(o) = &mut self.outer_edge {
            o.center.u += du;
            o.center.v += dv;
        }
        self
    }
}

/// A candidate hole region found by [`find_hole_regions`].
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HoleCandidate {
    /// The region to pass to [`detect_in_region`] (the blob's box with a margin, clipped).
    pub region: Region,
    /// Approximate centre (full-image px, accurate to a few px).
    pub approx_center: PixelPoint,
    /// Approximate radius (px): sqrt(area / pi) of the blob.
    pub approx_radius: Pixels,
}

/// Checks that the image has contrast and is not saturated.
//= spec/detector.md#failures
//# An image whose grey levels span less than `min_contrast` of full scale MUST be
//# rejected as empty, and one whose pixels are all at full scale as saturated.
fn check_image(img: &GreyImage, cfg: &DetectorConfig) -> Result<(), DetectError> {
    check_range(&saliency::GreyRange::of(img), img, cfg)
}

/// [`check_image`] from a grey range already gathered (by the downsampling pass).
fn check_range(
    r: &saliency::GreyRange,
    img: &GreyImage,
    cfg: &DetectorConfig,
) -> Result<(), DetectError> {
    let max = img.max_value();
    let n = img.pixels().len();
    let percent = 100.0 * r.at_full_scale as f64 / n as f64;
    if percent >= 99.9 {
        return Err(DetectError::Saturated { percent, max });
    }
    if f64::from(r.max - r.min) < cfg.p.min_contrast * f64::from(max) {
        return Err(DetectError::EmptyImage {
            min: r.min,
            max: r.max,
        });
    }
    Ok(())
}

/// A salient blob of the downsampled binary image.
struct Blob {
    contour: contours::Contour,
    area: f64,
    touches_border: bool,
    /// Direct fit of the contour (downsampled px), when it is an ellipse.
    fit: Option<Ellipse>,
    /// The blob is a plausible hole (see [`is_hole_like`]).
    hole_like: bool,
    /// The blob touches the border and its inner contour is an elliptic arc: a hole cut by
    /// the border.
    cut_hole: bool,
    /// Darker or brighter than the surface level.
    polarity: Polarity,
}

/// The downsampled image, saliency binary and its blobs.
struct Stage1 {
    blobs: Vec<Blob>,
    /// Size of the downsampled image.
    ds_dims: (usize, usize),
}

//= spec/detector.md#coordinates
//# A stage that works on the image downsampled by the factor `f` MUST map downsampled pixel `i`
//# to the full-resolution coordinate `f i + (f - 1) / 2`, the centre of the block it averages.
/// Maps a downsampled coordinate to full resolution: pixel i covers f i .. f i + f - 1.
fn ds_to_full(x: f64, f: usize) -> f64 {
    x * f as f64 + (f as f64 - 1.0) / 2.0
}

/// Vote tolerance in downsampled pixels for blob classification.
fn blob_eps(cfg: &DetectorConfig) -> f64 {
    (cfg.p.eps_d_px / cfg.p.downsample as f64).max(1.0)
}

/// True when an ellipse fit of a blob's contour is a plausible hole: its area is close to
/// the blob's, it is not too elongated, and most of the contour votes for it.
fn is_hole_like(fit: &Ellipse, pts: &[[f64; 2]], area: f64, cfg: &DetectorConfig) -> bool {
    let ratio = fit.area() / area;
    let frac = voting::count_votes(fit, pts, blob_eps(cfg)) as f64 / pts.len() as f64;
    (0.6..=1.6).contains(&ratio) && fit.b / fit.a >= 0.3 && frac >= 0.5
}

/// The polarity of a blob: the sign of the mean deviation from the surface level `iref` of
/// the downsampled image 2 px inside its contour (towards the contour's mean point).
fn blob_polarity(c: &contours::Contour, ds: &saliency::FloatImage, iref: f32) -> Polarity {
    let pts = &c.points;
    let n = pts.len();
    // Signed area: the interior lies to the left of the traversal, (-dv, du), when positive.
    let mut area2 = 0i64;
    for i in 0..n {
        let (p, q) = (pts[i], pts[(i + 1) % n]);
        area2 += i64::from(p[0]) * i64::from(q[1]) - i64::from(q[0]) * i64::from(p[1]);
    }
    let side = if area2 >= 0 { 1.0 } else { -1.0 };
    let mut sum = 0.0f64;
    for i in 0..n {
        let (a, b) = (pts[(i + n - 2) % n], pts[(i + 2) % n]);
        let (du, dv) = (f64::from(b[0] - a[0]), f64::from(b[1] - a[1]));
        let len = du.hypot(dv);
        if len == 0.0 {
            continue;
        }
        let (nu, nv) = (-side * dv / len, side * du / len);
        let (x, y) = (
            (f64::from(pts[i][0]) + 2.0 * nu).round(),
            (f64::from(pts[i][1]) + 2.0 * nv).round(),
        );
        let (x, y) = (
            (x.max(0.0) as usize).min(ds.width - 1),
            (y.max(0.0) as usize).min(ds.height - 1),
        );
        sum += f64::from(ds.data[y * ds.width + x] - iref);
    }
    if sum > 0.0 {
        Polarity::Bright
    } else {
        Polarity::Dark
    }
}

/// Outer contours of a binary image that are large enough, largest first, classified;
/// their polarity is `known`, or measured ([`blob_polarity`]).
fn find_blobs(
    binary: &ByteImage,
    cfg: &DetectorConfig,
    ds: &saliency::FloatImage,
    iref: f32,
    known: Option<Polarity>,
) -> Vec<Blob> {
    let f = cfg.p.downsample as f64;
    let r_min = cfg.p.min_radius_px / f;
    let min_area = std::f64::consts::PI * r_min * r_min;
    let (w, h) = (binary.width as i32, binary.height as i32);
    let mut blobs: Vec<Blob> = contours::find_contours(binary)
        .into_iter()
        .filter(|c| c.outer && c.points.len() >= 6)
        .filter_map(|c| {
            // The border pixels are inside the region: add half a pixel of perimeter.
            let area = c.area() + 0.5 * c.points.len() as f64;
            if area < min_area {
                return None;
            }
            let touches_border = c.touches_border(binary.width, binary.height);
            let pts = c.points_f64();
            let fit = conic::fit_ellipse_direct(&pts).ok();
            let hole_like = !touches_border
                && fit
                    .as_ref()
                    .is_some_and(|e| is_hole_like(e, &pts, area, cfg));
            let cut_hole = touches_border && {
                let inner: Vec<[f64; 2]> = c
                    .points
                    .iter()
                    .filter(|p| p[0] > 0 && p[1] > 0 && p[0] < w - 1 && p[1] < h - 1)
                    .map(|p| [f64::from(p[0]), f64::from(p[1])])
                    .collect();
                inner.len() >= 12
                    && conic::fit_ellipse_direct(&inner).is_ok_and(|e| {
                        e.b >= r_min
                            && e.b / e.a >= 0.3
                            && voting::count_votes(&e, &inner, blob_eps(cfg)) as f64
                                >= 0.6 * inner.len() as f64
                    })
            };
            let polarity = known.unwrap_or_else(|| blob_polarity(&c, ds, iref));
            Some(Blob {
                contour: c,
                area,
                touches_border,
                fit,
                hole_like,
                cut_hole,
                polarity,
            })
        })
        .collect();
    blobs.sort_by(|a, b| b.area.total_cmp(&a.area));
    blobs
}

/// Stage 1: the image is checked ([`check_range`]) and downsampled in one pass, then the
/// saliency map is thresholded and its blobs classified.
fn stage1(img: &GreyImage, cfg: &DetectorConfig) -> Result<Stage1, DetectError> {
    stage1_at(img, cfg, None)
}

/// The reference level of the fallback saliency map: the 90th percentile of the downsampled
/// image, the surface's level when a dark occluder fills more than half of the frame.
const FALLBACK_PERCENTILE: f64 = 0.9;

/// [`stage1`] with the saliency's reference level given (`None`: the median).
fn stage1_at(
    img: &GreyImage,
    cfg: &DetectorConfig,
    fallback: Option<()>,
) -> Result<Stage1, DetectError> {
    let (ds, range) = saliency::downsample_with_range(img, cfg.p.downsample);
    check_range(&range, img, cfg)?;
    let range_lo_hi = (range.min, range.max);
    //= spec/detector.md#saliency
    //# The saliency map MUST be normalised to integers 0..=255 and thresholded with the
    //# fixed threshold `T_s`.
    let (map, iref) = match fallback {
        None => saliency::frequency_tuned_with_reference(&ds),
        Some(()) => {
            let mut v = ds.data.clone();
            let k = ((v.len() - 1) as f64 * FALLBACK_PERCENTILE) as usize;
            let (_, &mut level, _) = v.select_nth_unstable_by(k, f32::total_cmp);
            (saliency::frequency_tuned_at(&ds, level), level)
        }
    };
    let binary = threshold::fixed(&map, cfg.p.t_s);
    //= spec/detector.md#choosing-the-hole
    //# When a salient region holds both pixels darker than the reference level by more than
    //# half the saliency threshold's deviation and pixels brighter by as much, the dark and
    //# the bright salient pixels MUST be taken as separate regions.
    // The full-resolution range bounds the downsampled one (no extra pass).
    let (lo, hi) = (f32::from(range_lo_hi.0), f32::from(range_lo_hi.1));
    let thr = 0.5 * (iref - lo).max(hi - iref) * f32::from(cfg.p.t_s) / 255.0;
    // Only the blobs' bounding boxes are scanned: the frame is split when a salient region
    // holds both dark and bright salient pixels.
    let blobs = find_blobs(&binary, cfg, &ds, iref, None);
    let mixed = hi > iref + thr
        && blobs
            .iter()
            .any(|b| blob_is_mixed(b, &binary, &ds, iref, thr));
    let blobs = if mixed {
        let split = |want_dark: bool| ByteImage {
            width: binary.width,
            height: binary.height,
            data: binary
                .data
                .iter()
                .zip(&ds.data)
                .map(|(&b, &x)| {
                    if b != 0 && ((x < iref) == want_dark) {
                        255
                    } else {
                        0
                    }
                })
                .collect(),
        };
        let mut blobs = find_blobs(&split(true), cfg, &ds, iref, Some(Polarity::Dark));
        blobs.extend(find_blobs(
            &split(false),
            cfg,
            &ds,
            iref,
            Some(Polarity::Bright),
        ));
        blobs.sort_by(|a, b| b.area.total_cmp(&a.area));
        blobs
    } else {
        blobs
    };
    Ok(Stage1 {
        blobs,
        ds_dims: (ds.width, ds.height),
    })
}

/// True when the blob's bounding box holds salient pixels more than `thr` below and more
/// than `thr` above the reference level `iref` (downsampled image).
fn blob_is_mixed(
    b: &Blob,
    binary: &ByteImage,
    ds: &saliency::FloatImage,
    iref: f32,
    thr: f32,
) -> bool {
    let (mut u0, mut v0, mut u1, mut v1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for p in &b.contour.points {
        u0 = u0.min(p[0]);
        v0 = v0.min(p[1]);
        u1 = u1.max(p[0]);
        v1 = v1.max(p[1]);
    }
    let (mut dark, mut bright) = (false, false);
    for v in v0.max(0) as usize..=(v1.max(0) as usize).min(ds.height - 1) {
        let row = v * ds.width;
        for u in u0.max(0) as usize..=(u1.max(0) as usize).min(ds.width - 1) {
            if binary.data[row + u] != 0 {
                let x = ds.data[row + u];
                dark |= x < iref - thr;
                bright |= x > iref + thr;
            }
        }
    }
    dark && bright
}

/// The approximate centre (full-resolution px) of a blob: its ellipse fit's centre, or the
/// mean of its contour points.
fn blob_centre(b: &Blob, f: usize) -> [f64; 2] {
    let [u, v] = match &b.fit {
        Some(e) if !b.touches_border => [e.cu, e.cv],
        _ => {
            let n = b.contour.points.len() as f64;
            let (su, sv) = b.contour.points.iter().fold((0.0, 0.0), |(a, c), p| {
                (a + f64::from(p[0]), c + f64::from(p[1]))
            });
            [su / n, sv / n]
        }
    };
    [ds_to_full(u, f), ds_to_full(v, f)]
}

/// The verdict of the selection on one blob (spec/detector.md, "Choosing the hole"),
/// `hole_like` aside: border, fit, polarity, radius, axis ratio, position.
fn verdict(b: &Blob, cfg: &DetectorConfig, origin: [f64; 2], dims: [usize; 2]) -> Verdict {
    let f = cfg.p.downsample as f64;
    let Some(fit) = b.fit.as_ref().filter(|_| !b.touches_border) else {
        return if b.touches_border {
            Verdict::TouchesBorder
        } else {
            Verdict::NotElliptic
        };
    };
    if !cfg.p.polarity.admits(b.polarity) {
        return Verdict::WrongPolarity;
    }
    let (a, bb) = (fit.a * f, fit.b * f);
    if let Some([min_px, max_px]) = cfg.p.radius_range_px {
        if !(a >= min_px && a <= max_px) {
            return Verdict::RadiusOutOfRange { min_px, max_px };
        }
    }
    if bb < cfg.p.min_axis_ratio * a {
        return Verdict::TooElongated {
            min_ratio: cfg.p.min_axis_ratio,
        };
    }
    if let Some(max_px) = cfg.p.near_radius_px {
        let near = match cfg.p.near_px {
            Some([u, v]) => PixelPoint::new(u, v),
            None => PixelPoint::image_centre(dims[0], dims[1]),
        };
        let [u, v] = blob_centre(b, cfg.p.downsample);
        let c = PixelPoint::new(u + origin[0], v + origin[1]);
        if c.distance(near).0 > max_px {
            return Verdict::TooFar { near, max_px };
        }
    }
    Verdict::Kept
}

/// The candidate report of a blob.
fn candidate(b: &Blob, cfg: &DetectorConfig, origin: [f64; 2], verdict: Verdict) -> Candidate {
    let f = cfg.p.downsample as f64;
    let [u, v] = blob_centre(b, cfg.p.downsample);
    let r = (b.area / std::f64::consts::PI).sqrt() * f;
    let (semi_axes, angle) = match (&b.fit, b.touches_border) {
        (Some(e), false) => ([Pixels(e.a * f), Pixels(e.b * f)], e.angle),
        _ => ([Pixels(r), Pixels(r)], 0.0),
    };
    Candidate {
        center: PixelPoint::new(u + origin[0], v + origin[1]),
        semi_axes,
        angle: Radians(angle),
        polarity: b.polarity,
        verdict,
    }
}

/// Six-point candidates of the voting on a partly visible rim, as a multiple of `M`.
const PARTIAL_CANDIDATES_FACTOR: usize = 10;

/// The fraction of 64 equal sectors of eccentric anomaly of `e` that hold a point within
/// `eps` of it.
fn arc_coverage(e: &Ellipse, pts: &[[f64; 2]], eps: f64) -> f64 {
    let (s, c) = e.angle.sin_cos();
    let mut bins = [false; 64];
    for p in pts {
        if e.sampson_distance(*p).abs() <= eps {
            let (du, dv) = (p[0] - e.cu, p[1] - e.cv);
            let (x, y) = ((c * du + s * dv) / e.a, (-s * du + c * dv) / e.b);
            let t = y.atan2(x).rem_euclid(std::f64::consts::TAU);
            bins[((t / std::f64::consts::TAU * 64.0) as usize).min(63)] = true;
        }
    }
    bins.iter().filter(|&&b| b).count() as f64 / 64.0
}

/// The voted ellipse of a blob whose contour is only partly the hole's rim: the hole merged
/// with a dark occluder that reaches the border, or cut by a bright one. The voting runs on
/// the contour points off the border with `PARTIAL_CANDIDATES_FACTOR` times `M` candidates;
/// the voted ellipse must lie inside the image, be large and round enough, and its voters
/// must cover at least `min_rim_fraction` of its eccentric anomaly (64 sectors, a tenth
/// less for the coarse contour).
fn partial_vote(b: &Blob, s1: &Stage1, cfg: &DetectorConfig) -> Option<voting::Vote> {
    let f = cfg.p.downsample as f64;
    let (w, h) = (s1.ds_dims.0 as i32, s1.ds_dims.1 as i32);
    let pts: Vec<[f64; 2]> = b
        .contour
        .points
        .iter()
        .filter(|p| p[0] > 0 && p[1] > 0 && p[0] < w - 1 && p[1] < h - 1)
        .map(|p| [f64::from(p[0]), f64::from(p[1])])
        .collect();
    let eps = cfg.p.eps_d_px / f;
    let limits = partial_limits(s1, cfg);
    let v = voting::vote_constrained(
        &pts,
        eps,
        PARTIAL_CANDIDATES_FACTOR * cfg.p.m_candidates,
        cfg.p.seed,
        &limits,
    )?;
    rim_covered(&v.ellipse, &pts, cfg).then_some(v)
}

/// The shape limits of a partial rim's voted ellipse (downsampled px).
fn partial_limits(s1: &Stage1, cfg: &DetectorConfig) -> voting::Constraints {
    let f = cfg.p.downsample as f64;
    voting::Constraints {
        min_b: cfg.p.min_radius_px / f,
        min_ratio: cfg.p.min_axis_ratio,
        bounds: [(s1.ds_dims.0 - 1) as f64, (s1.ds_dims.1 - 1) as f64],
    }
}

/// True when the points within the vote tolerance of `e` cover at least
/// `min_rim_fraction` less a tenth of its eccentric anomaly (the coarse contour's margin).
fn rim_covered(e: &Ellipse, pts: &[[f64; 2]], cfg: &DetectorConfig) -> bool {
    let eps = (cfg.p.eps_d_px / cfg.p.downsample as f64).max(1.0);
    arc_coverage(e, pts, eps) >= cfg.p.min_rim_fraction - 0.1
}

/// Picks the single hole blob of a stage-1 result, or the error that says why not.
///
/// The hole is the largest hole-like blob that passes the selection; when there is none,
/// the largest blob that passes it (its contour may be disturbed by dust or burrs: the
/// voting decides).
//= spec/detector.md#choosing-the-hole
//# A candidate MUST be rejected when its polarity is not the configured one (dark by
//# default), when its semi-major axis lies outside the configured radius range, when its
//# axis ratio is below `min_axis_ratio`, or when its centre is farther than `near_radius_px`
//# from `near_px` (the image centre by default).
//= spec/detector.md#choosing-the-hole
//# When no candidate or more than one passes, the error MUST list every salient blob with its
//# centre, semi-axes, polarity and the test it failed or that it was kept.
fn single_blob<'a>(
    s1: &'a Stage1,
    cfg: &DetectorConfig,
    origin: [f64; 2],
    dims: [usize; 2],
) -> Result<(&'a Blob, Option<voting::Vote>), DetectError> {
    let f = cfg.p.downsample;
    let verdicts: Vec<Verdict> = s1
        .blobs
        .iter()
        .map(|b| verdict(b, cfg, origin, dims))
        .collect();
    let passes = |k: usize| verdicts[k] == Verdict::Kept;
    let chosen = (0..s1.blobs.len())
        .find(|&k| passes(k) && s1.blobs[k].hole_like)
        .or_else(|| (0..s1.blobs.len()).find(|&k| passes(k)));
    let report = |kept: &dyn Fn(usize) -> Verdict| -> Vec<Candidate> {
        s1.blobs
            .iter()
            .enumerate()
            .map(|(k, b)| candidate(b, cfg, origin, kept(k)))
            .collect()
    };
    //= spec/detector.md#failures
    //# A hole whose fitted ellipse reaches the border of the image or region MUST be
    //# reported as cut by the border, not fitted.
    let cut = s1.blobs.iter().find(|b| {
        b.cut_hole
            && cfg.p.polarity.admits(b.polarity)
            && chosen.is_none_or(|c| b.area >= s1.blobs[c].area)
    });
    if let Some(b) = cut {
        let [u, v] = blob_centre(b, f);
        return Err(DetectError::CutByBorder {
            u: u + origin[0],
            v: v + origin[1],
        });
    }
    //= spec/detector.md#failures
    //# An image with no salient region of at least `min_radius_px` MUST be reported as having no
    //# hole.
    // Partly visible rims: when no blob passes, the largest blob whose contour holds an
    // elliptic arc that passes the selection.
    let partial = if chosen.is_none() {
        s1.blobs.iter().enumerate().find_map(|(k, b)| {
            let arc = matches!(
                verdicts[k],
                Verdict::TouchesBorder | Verdict::NotElliptic | Verdict::Kept
            ) && cfg.p.polarity.admits(b.polarity);
            if !arc {
                return None;
            }
            let v = partial_vote(b, s1, cfg)?;
            let as_blob = Blob {
                contour: b.contour.clone(),
                area: b.area,
                touches_border: false,
                fit: Some(v.ellipse),
                hole_like: true,
                cut_hole: false,
                polarity: b.polarity,
            };
            (verdict(&as_blob, cfg, origin, dims) == Verdict::Kept).then_some((k, v))
        })
    } else {
        None
    };
    if let Some((k, v)) = partial {
        return Ok((&s1.blobs[k], Some(v)));
    }
    let Some(first) = chosen else {
        return Err(DetectError::NoHole {
            reason: format!(
                "no elliptic salient region of radius >= {} px above T_s = {} passes the selection",
                cfg.p.min_radius_px, cfg.p.t_s
            ),
            candidates: report(&|k| {
                if verdicts[k] == Verdict::Kept {
                    Verdict::NotElliptic
                } else {
                    verdicts[k]
                }
            }),
        });
    };
    //= spec/detector.md#failures
    //# When a second hole-like region of at least `several_ratio` of the largest one's area
    //# is present, `detect` MUST fail with "several candidates".
    let first_area = s1.blobs[first].area;
    let kept = |k: usize| {
        passes(k) && s1.blobs[k].hole_like && s1.blobs[k].area >= cfg.p.several_ratio * first_area
    };
    let count = (0..s1.blobs.len()).filter(|&k| kept(k)).count();
    if count > 1 {
        return Err(DetectError::SeveralCandidates {
            count,
            candidates: report(&|k| {
                if kept(k) {
                    Verdict::Kept
                } else if passes(k) && s1.blobs[k].hole_like {
                    Verdict::Small
                } else if passes(k) {
                    Verdict::NotElliptic
                } else {
                    verdicts[k]
                }
            }),
        });
    }
    Ok((&s1.blobs[first], None))
}

/// Fails when the ellipse reaches within one pixel of the image edge.
//= spec/detector.md#failures
//# A hole whose fitted ellipse reaches the border of the image or region MUST be
//# reported as cut by the border, not fitted.
fn check_border(e: &Ellipse, w: usize, h: usize, origin: [f64; 2]) -> Result<(), DetectError> {
    let [hu, hv] = e.half_extent();
    if e.cu - hu < 1.0
        || e.cv - hv < 1.0
        || e.cu + hu > w as f64 - 2.0
        || e.cv + hv > h as f64 - 2.0
    {
        return Err(DetectError::CutByBorder {
            u: e.cu + origin[0],
            v: e.cv + origin[1],
        });
    }
    Ok(())
}

fn rms_and_inliers(e: &Ellipse, pts: &[[f64; 2]], eps: f64) -> (f64, f64) {
    let mut k = 0usize;
    let mut ss = 0.0;
    for p in pts {
        let d = e.sampson_distance(*p);
        if d.abs() <= eps {
            k += 1;
            ss += d * d;
        }
    }
    let rms = if k > 0 {
        (ss / k as f64).sqrt()
    } else {
        f64::NAN
    };
    (rms, k as f64 / pts.len().max(1) as f64)
}

/// The saliency-snake pipeline up to and including the snake fit; returns the ellipse
/// (full-resolution px) and its quality.
fn saliency_snake(
    img: &GreyImage,
    cfg: &DetectorConfig,
    origin: [f64; 2],
    skip_snake_on_arcs: bool,
) -> Result<(Ellipse, f64, f64, Ellipse), DetectError> {
    let dims = [img.width(), img.height()];
    let mut s1 = stage1(img, cfg)?;
    //= spec/detector.md#partial-rims
    //# When no candidate passes and the polarity asked for is not bright, the stage MUST be run
    //# again with the 90th percentile of the downsampled image as the saliency's reference level.
    if matches!(
        single_blob(&s1, cfg, origin, dims),
        Err(DetectError::NoHole { .. })
    ) && cfg.p.polarity != Polarity::Bright
    {
        let again = stage1_at(img, cfg, Some(()))?;
        if single_blob(&again, cfg, origin, dims).is_ok() {
            s1 = again;
        }
    }
    let (blob, partial) = single_blob(&s1, cfg, origin, dims)?;
    let f = cfg.p.downsample;
    let pts = blob.contour.points_f64();
    //= spec/detector.md#voting
    //# The voting MUST draw six contour points at random from a generator seeded by the
    //# configuration's `seed`, fit an ellipse to them, count the contour points within
    //# `eps_d` of it, and keep the most-voted of `M` candidates.
    //= spec/detector.md#voting
    //# The same image, configuration and seed MUST give the same detection bit for bit.
    let mut arc_only = partial.is_some();
    let v = match partial {
        Some(v) => Some(v),
        None => {
            let v = voting::vote(
                &pts,
                cfg.p.eps_d_px / f as f64,
                cfg.p.m_candidates,
                cfg.p.seed,
            );
            // A blob that is not hole-like may be a rim cut by an occluder: when the vote's
            // winner is not a plausible hole, the constrained vote of a partial rim.
            let plausible = |w: &voting::Vote| {
                partial_limits(&s1, cfg).admit(&w.ellipse) && rim_covered(&w.ellipse, &pts, cfg)
            };
            match v {
                Some(w) if blob.hole_like || plausible(&w) => Some(w),
                other => match partial_vote(blob, &s1, cfg) {
                    Some(w) => {
                        arc_only = true;
                        Some(w)
                    }
                    None => other,
                },
            }
        }
    }
    .ok_or_else(|| DetectError::NoHole {
        reason: "no six contour points of the salient region determine an ellipse".into(),
        candidates: Vec::new(),
    })?;
    let init = v
        .ellipse
        .scaled(f as f64, [(f as f64 - 1.0) / 2.0, (f as f64 - 1.0) / 2.0]);
    check_border(&init, img.width(), img.height(), origin)?;
    if arc_only && skip_snake_on_arcs {
        // A partial rim: the snake would follow the occluder's edge where the rim is
        // hidden; the sub-pixel stage starts from the voted ellipse.
        return Ok((init, f64::NAN, v.vote_fraction, init));
    }
    //= spec/detector.md#snake
    //# The snake MUST start from the voted ellipse discretised on the full-resolution
    //# image and stop when fewer than `eps_n` points moved in an iteration.
    let s = snake::evolve(img, &init, &cfg.snake_params());
    let e = conic::fit_ellipse_direct(&s.points).map_err(|source| DetectError::Fit {
        stage: "snake",
        source,
    })?;
    check_border(&e, img.width(), img.height(), origin)?;
    let (rms, frac) = rms_and_inliers(&e, &s.points, cfg.p.eps_d_px);
    Ok((e, rms, frac, init))
}

/// The smallest distance (px) between the bore's edge and a concentric second edge for the
/// two to be measured apart.
const MIN_RING_GAP_PX: f64 = 8.0;

/// Spacing of the normals of the sub-pixel passes before the last, in units of
/// `subpixel_spacing_px`.
const COARSE_SPACING: f64 = 2.0;

/// Sub-pixel refinement from an ellipse near the edge.
//= spec/detector.md#sub-pixel-refinement
//# Edge points MUST be located along the ellipse normals from the grey-level profile, and the
//# final ellipse MUST be a robust geometric fit that gives zero weight to points farther than
//# `tukey_c` robust standard deviations from it.
//= spec/detector.md#sub-pixel-refinement
//# The stage MUST run `subpixel_passes` passes, the first along the normals of the snake's
//# ellipse and each other along those of the previous pass's fit, with normals
//# `2 subpixel_spacing_px` apart in every pass but the last and `subpixel_spacing_px` apart in
//# the last; the passes after the first MUST search only
//# `+-min(subpixel_search_px, subpixel_window_px + 1.5 px)`, and each pass's robust fit MUST
//# start from the ellipse whose normals it sampled, with 4 IRLS rounds in the first pass and 2
//# in the others; the result is the last pass's fit.
fn refine_subpixel(
    img: &GreyImage,
    start: Ellipse,
    cfg: &DetectorConfig,
    cap_px: f64,
) -> Result<Refined, DetectError> {
    let opts = geometric::RobustOptions {
        tukey_c: cfg.p.tukey_c,
        ..Default::default()
    };
    let mut e = start;
    let mut out = Refined {
        ellipse: start,
        rms: f64::NAN,
        inlier_fraction: 0.0,
        visible: 0.0,
        cov: [[f64::NAN; 2]; 2],
    };
    for pass in 0..cfg.p.subpixel_passes {
        let search = if pass == 0 {
            cfg.p.subpixel_search_px
        } else {
            cfg.p.subpixel_search_px.min(cfg.p.subpixel_window_px + 1.5)
        };
        // Coarse to fine: a pass before the last only places the last pass's normals, so
        // it takes every second normal (half the cost; the last pass sets the accuracy).
        let last = pass + 1 == cfg.p.subpixel_passes;
        let spacing = cfg.p.subpixel_spacing_px * if last { 1.0 } else { COARSE_SPACING };
        let params = subpixel::SubpixelParams {
            spacing_px: spacing,
            search_px: search.min(cap_px),
            window_px: cfg.p.subpixel_window_px.min(cap_px - 1.0),
        };
        let pts = subpixel::edge_points(img, &e, &params);
        let opts = geometric::RobustOptions {
            rounds: if pass == 0 { opts.rounds } else { 2 },
            ..opts
        };
        let fit = geometric::fit_ellipse_robust(&pts, Some(e), &opts).map_err(|source| {
            DetectError::Fit {
                stage: "sub-pixel",
                source,
            }
        })?;
        let normals = ((e.perimeter() / spacing).round() as usize).max(16);
        let inliers = fit.inliers.iter().filter(|&&i| i).count();
        e = fit.ellipse;
        out = Refined {
            ellipse: e,
            rms: fit.rms_px,
            inlier_fraction: fit.inlier_fraction,
            visible: (inliers as f64 / normals as f64).min(1.0),
            cov: fit.center_cov_px2,
        };
    }
    Ok(out)
}

/// Edge width (px, second moment of the derivative over +-6 px) above which the frame's
/// edges are located by the blurred-step model.
pub const MODEL_WIDTH_PX: f64 = 1.8;

/// The blurred-step model pass (spec/detector.md, "Blurred edges on a sloping background"),
/// when the edge is wider than [`MODEL_WIDTH_PX`]; `None` on a sharp edge. `sign` is the
/// profiles' polarity ([`subpixel::polarity`]).
//= spec/detector.md#blurred-edges-on-a-sloping-background
//# When the median edge width over 16 normals exceeds 1.8 px and the two-step pass ("An edge
//# beside a reflection") does not apply, the edge points MUST be located by the least-squares
//# fit of the blurred-step model with a linear background, a change of slope and a curvature
//# beyond the edge over `+-(4 sigma + 1.5 px)`, with one blur for the frame, and refitted by the
//# robust fit.
fn model_pass(
    img: &GreyImage,
    e: &Ellipse,
    cfg: &DetectorConfig,
    sign: f64,
) -> Result<Option<Refined>, DetectError> {
    match edge_model::edge_width(img, e, 16, 6.0, sign) {
        Some(w) if w > MODEL_WIDTH_PX => {}
        _ => return Ok(None),
    }
    let sample_normals = edge_model::normals(e, 24);
    let profiles: Vec<edge_model::Profile> = sample_normals
        .iter()
        .filter_map(|&(p, q)| edge_model::sample(img, p, q, 12.0, sign))
        .collect();
    let Some(sigma) = edge_model::estimate_sigma(&profiles) else {
        return Ok(None);
    };
    // Beyond the blur's reach (4 sigma) on both sides of the search range, so that each
    // side's background is measured where the step no longer contributes.
    let half = (4.0 * sigma + 1.5).max(4.5);
    let n = ((e.perimeter() / cfg.p.subpixel_spacing_px).round() as usize).max(16);
    let pts: Vec<[f64; 2]> = edge_model::normals(e, n)
        .into_iter()
        .filter_map(|(p, q)| {
            let prof = edge_model::sample(img, p, q, half, sign)?;
            let (x0, _) = edge_model::locate_curved(&prof, sigma, -2.0, 2.0)?;
            Some([p[0] + x0 * q[0], p[1] + x0 * q[1]])
        })
        .collect();
    refit(&pts, e, n, cfg, "edge model").map(Some)
}

/// The two-step pass (spec/detector.md, "An edge beside a reflection"), when
/// [`reflection::beside_the_edge`] finds a second step or saturation that varies around the
/// rim beside the edge of `e`; `None` otherwise.
//= spec/detector.md#an-edge-beside-a-reflection
//# When, on at least 6 of 32 normals, the level 5-8 px outside the edge differs from the level
//# 2-4 px outside by more than 15 % of the edge's step, or between 4 and 28 of the 32 normals
//# hold a clipped sample outside the edge (at least 4 when a concentric edge was found outside
//# the bore), and the blur of the two-step model estimated over 24 normals is at most 1.8 px,
//# the edge points MUST be located by the censored least-squares fit of two blurred steps, with
//# one blur for the frame, the bore's edge being the inner step, and refitted by the robust
//# fit, in two passes: on every second normal, then on every normal of the first pass's fit.
fn reflection_pass(
    img: &GreyImage,
    e: &Ellipse,
    cfg: &DetectorConfig,
    sign: f64,
    ring: bool,
) -> Result<Option<Refined>, DetectError> {
    if !reflection::beside_the_edge(img, e, sign, ring) {
        return Ok(None);
    }
    // Profiles reach 8 px to either side (a reflection's inner edge within about 7 px of
    // the rim), but never past half the minor axis.
    let half = REFLECTION_HALF_PX.min(0.5 * e.b);
    let profiles: Vec<edge_model::Profile> = edge_model::normals(e, 24)
        .iter()
        .filter_map(|&(p, q)| edge_model::sample(img, p, q, half, sign))
        .collect();
    // A wide edge (defocus) is the blurred-step model's (a second step beside the edge
    // widens the edge's derivative, so the width is told by the two-step model's blur).
    let Some(sigma) = reflection::estimate_sigma(&profiles).filter(|&s| s <= MODEL_WIDTH_PX) else {
        return Ok(None);
    };
    // Coarse to fine, as the sub-pixel stage: every second normal from `e`, then every
    // normal from that fit (the first places the second's normals on the bore's edge).
    let mut from = *e;
    let mut fit = None;
    for spacing in [COARSE_SPACING, 1.0] {
        let n =
            ((from.perimeter() / (spacing * cfg.p.subpixel_spacing_px)).round() as usize).max(16);
        let pts: Vec<[f64; 2]> = edge_model::normals(&from, n)
            .into_iter()
            .filter_map(|(p, q)| {
                let prof = edge_model::sample(img, p, q, half, sign)?;
                let x1 = reflection::locate(&prof, sigma, -2.5, 2.5)?.x1;
                Some([p[0] + x1 * q[0], p[1] + x1 * q[1]])
            })
            .collect();
        let f = refit(&pts, &from, n, cfg, "reflection")?;
        from = f.ellipse;
        fit = Some(f);
    }
    Ok(fit)
}

/// Half-length of the two-step pass's profiles (px).
const REFLECTION_HALF_PX: f64 = 8.0;

/// The robust fit of a model pass's edge points from `e` (2 IRLS rounds), with the visible
/// fraction over its `n` normals.
fn refit(
    pts: &[[f64; 2]],
    e: &Ellipse,
    n: usize,
    cfg: &DetectorConfig,
    stage: &'static str,
) -> Result<Refined, DetectError> {
    let opts = geometric::RobustOptions {
        tukey_c: cfg.p.tukey_c,
        rounds: 2,
        ..Default::default()
    };
    let fit = geometric::fit_ellipse_robust(pts, Some(*e), &opts)
        .map_err(|source| DetectError::Fit { stage, source })?;
    let inliers = fit.inliers.iter().filter(|&&i| i).count();
    Ok(Refined {
        ellipse: fit.ellipse,
        rms: fit.rms_px,
        inlier_fraction: fit.inlier_fraction,
        visible: (inliers as f64 / n as f64).min(1.0),
        cov: fit.center_cov_px2,
    })
}

/// The outcome of the sub-pixel stage.
#[derive(Copy, Clone, Debug)]
struct Refined {
    ellipse: Ellipse,
    rms: f64,
    inlier_fraction: f64,
    /// Inlier edge points over the normals of the last pass.
    visible: f64,
    /// Covariance of the centre (px^2).
    cov: [[f64; 2]; 2],
}

/// Otsu binary of an 8-bit view of `values` (the minority class is the foreground).
fn otsu_binary(values: &[u8], width: usize, height: usize) -> Option<ByteImage> {
    let hist = threshold::histogram(values);
    let t = threshold::otsu(&hist)?;
    let below: u64 = hist[..=t as usize].iter().sum();
    let dark_is_fg = below * 2 <= values.len() as u64;
    let data = values
        .iter()
        .map(|&x| if (x <= t) == dark_is_fg { 255 } else { 0 })
        .collect();
    Some(ByteImage {
        width,
        height,
        data,
    })
}

//= spec/detector.md#baselines
//# The least-squares baseline MUST threshold the full-resolution image with Otsu's method and
//# fit the contour of the largest region by the direct fit.
fn least_squares(
    img: &GreyImage,
    cfg: &DetectorConfig,
    origin: [f64; 2],
) -> Result<HoleDetection, DetectError> {
    let bytes = img.to_u8();
    let binary =
        otsu_binary(&bytes, img.width(), img.height()).ok_or_else(|| DetectError::NoHole {
            reason: "Otsu threshold found a single grey level".into(),
            candidates: Vec::new(),
        })?;
    let cs = contours::find_contours(&binary);
    let best = cs
        .iter()
        .filter(|c| c.outer && c.points.len() >= 6)
        .max_by(|a, b| a.area().total_cmp(&b.area()))
        .ok_or_else(|| DetectError::NoHole {
            reason: "Otsu segmentation has no region".into(),
            candidates: Vec::new(),
        })?;
    let r = (best.area() / std::f64::consts::PI).sqrt();
    if r < cfg.p.min_radius_px {
        return Err(DetectError::NoHole {
            reason: format!(
                "largest Otsu region has radius {r:.1} px < {} px",
                cfg.p.min_radius_px
            ),
            candidates: Vec::new(),
        });
    }
    let pts = best.points_f64();
    let e = conic::fit_ellipse_direct(&pts).map_err(|source| DetectError::Fit {
        stage: "least-squares",
        source,
    })?;
    if best.touches_border(img.width(), img.height()) {
        return Err(DetectError::CutByBorder {
            u: e.cu + origin[0],
            v: e.cv + origin[1],
        });
    }
    check_border(&e, img.width(), img.height(), origin)?;
    let (rms, frac) = rms_and_inliers(&e, &pts, cfg.p.eps_d_px);
    Ok(HoleDetection::from_ellipse(
        e,
        rms,
        frac,
        Method::LeastSquares,
    ))
}

fn hough(
    img: &GreyImage,
    cfg: &DetectorConfig,
    origin: [f64; 2],
) -> Result<HoleDetection, DetectError> {
    let f = cfg.p.downsample;
    let ds = saliency::downsample(img, f);
    let scale = 255.0 / f32::from(img.max_value());
    let bytes: Vec<u8> = ds
        .data
        .iter()
        .map(|&x| (x * scale).round().clamp(0.0, 255.0) as u8)
        .collect();
    let binary = otsu_binary(&bytes, ds.width, ds.height).ok_or_else(|| DetectError::NoHole {
        reason: "Otsu threshold found a single grey level".into(),
        candidates: Vec::new(),
    })?;
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let mut on_border: Vec<bool> = Vec::new();
    for c in contours::find_contours(&binary)
        .iter()
        .filter(|c| c.points.len() >= 12)
    {
        let touches = c.touches_border(ds.width, ds.height);
        pts.extend(c.points_f64());
        on_border.extend(std::iter::repeat_n(touches, c.points.len()));
    }
    let a_min = cfg.p.min_radius_px / f as f64;
    let a_max = 0.5 * ds.width.min(ds.height) as f64;
    let r = hough::detect(&pts, a_min, a_max, cfg.p.hough_max_points, 8).ok_or_else(|| {
        DetectError::NoHole {
            reason: "no ellipse in the Hough accumulator".into(),
            candidates: Vec::new(),
        }
    })?;
    // Voters from contours that touch the border: the arc of a hole cut by the border.
    let (mut voters, mut border_voters) = (0usize, 0usize);
    for (p, &b) in pts.iter().zip(&on_border) {
        if r.ellipse.sampson_distance(*p).abs() <= 1.0 {
            voters += 1;
            border_voters += usize::from(b);
        }
    }
    let e = r
        .ellipse
        .scaled(f as f64, [(f as f64 - 1.0) / 2.0, (f as f64 - 1.0) / 2.0]);
    if 2 * border_voters > voters {
        return Err(DetectError::CutByBorder {
            u: e.cu + origin[0],
            v: e.cv + origin[1],
        });
    }
    check_border(&e, img.width(), img.height(), origin)?;
    let full: Vec<[f64; 2]> = pts
        .iter()
        .map(|p| [ds_to_full(p[0], f), ds_to_full(p[1], f)])
        .collect();
    let (rms, _) = rms_and_inliers(&e, &full, cfg.p.eps_d_px.max(f as f64));
    let frac = r.votes as f64 / pts.len().min(cfg.p.hough_max_points).max(1) as f64;
    Ok(HoleDetection::from_ellipse(
        e,
        rms,
        frac.min(1.0),
        Method::Hough,
    ))
}

fn detect_impl(
    img: &GreyImage,
    method: Method,
    cfg: &DetectorConfig,
    origin: [f64; 2],
) -> Result<HoleDetection, DetectError> {
    // The saliency methods check the image in their downsampling pass (stage 1).
    if matches!(method, Method::LeastSquares | Method::Hough) {
        check_image(img, cfg)?;
    }
    match method {
        Method::SaliencySnake => {
            let (e, rms, frac, _) = saliency_snake(img, cfg, origin, false)?;
            Ok(HoleDetection::from_ellipse(e, rms, frac, method))
        }
        //= spec/detector.md#accuracy
        //# On the fixed seeded simulator set, the saliency-snake and saliency-snake-subpixel methods
        //# MUST detect every image of every category with a centre error below 0.5 px.
        //= spec/detector.md#accuracy
        //# On clean images (noise about 2 grey levels, 1 px blur, no texture) the
        //# saliency-snake-subpixel method MUST reach a centre RMS error of at most 0.005 px.
        //= spec/detector.md#accuracy
        //# The saliency-snake-subpixel method MUST reach a centre RMS error of at most 0.05 px with
        //# burrs or dust and at most 0.02 px under heavy noise or extreme exposure.
        Method::SaliencySnakeSubpixel => {
            let (e0, _, _, voted) = saliency_snake(img, cfg, origin, true)?;
            let mut fit = refine_subpixel(img, e0, cfg, f64::INFINITY)?;
            //= spec/detector.md#partial-rims
            //# When the sub-pixel fit from the snake's ellipse sees less than `min_rim_fraction` of
            //# the rim, the stage MUST be run again from the voted ellipse, and the fit that sees
            //# more of the rim kept.
            if fit.visible < cfg.p.min_rim_fraction && voted != e0 {
                if let Ok(again) = refine_subpixel(img, voted, cfg, f64::INFINITY) {
                    if again.visible > fit.visible {
                        fit = again;
                    }
                }
            }
            let mut e = fit.ellipse;
            check_border(&e, img.width(), img.height(), origin)?;
            // Chamfers and countersinks: a second concentric edge (cheap test first).
            let mut outer = None;
            match rings::second_edge(img, &e, MIN_RING_GAP_PX) {
                Some(rings::SecondEdge::Inside(rho)) => {
                    let cap = 0.45 * (1.0 - rho) * e.b;
                    if let Ok(fb) = refine_subpixel(img, rings::concentric(&e, rho), cfg, cap) {
                        outer = Some(e);
                        fit = fb;
                        e = fb.ellipse;
                    }
                }
                Some(rings::SecondEdge::Outside(rho)) => {
                    let cap = 0.45 * (rho - 1.0) * e.b;
                    if let Ok(fo) = refine_subpixel(img, rings::concentric(&e, rho), cfg, cap) {
                        outer = Some(fo.ellipse);
                    }
                }
                None => {}
            }
            // Defocus: a wide edge is located by the blurred-step model instead; a sharp one
            // beside a reflection or varying saturation by the two-step model.
            // Both passes sample their profiles with the polarity of the edge of `e`.
            let sign = subpixel::polarity(img, &e, cfg.p.subpixel_search_px);
            let model = match reflection_pass(img, &e, cfg, sign, outer.is_some())? {
                Some(m) => Some(m),
                None => model_pass(img, &e, cfg, sign)?,
            };
            if let Some(m) = model {
                fit = Refined {
                    visible: fit.visible.min(m.visible),
                    ..m
                };
                e = fit.ellipse;
            }
            //= spec/detector.md#partial-rims
            //# A hole whose final edge points, inliers of the robust fit, number less than
            //# `min_rim_fraction` of the final pass's normals MUST be refused as hidden, with its
            //# visible fraction in the error.
            if fit.visible < cfg.p.min_rim_fraction {
                return Err(DetectError::RimHidden {
                    visible_fraction: fit.visible,
                    minimum: cfg.p.min_rim_fraction,
                    u: e.cu + origin[0],
                    v: e.cv + origin[1],
                });
            }
            let mut d = HoleDetection::from_ellipse(e, fit.rms, fit.inlier_fraction, method);
            d.rim_visible_fraction = Some(fit.visible);
            d.center_cov_px2 = Some(fit.cov);
            d.outer_edge = outer.map(|o| OuterEdge {
                center: PixelPoint::new(o.cu, o.cv),
                semi_major: Pixels(o.a),
                semi_minor: Pixels(o.b),
                angle: Radians(o.angle),
                concentricity: Pixels((o.cu - e.cu).hypot(o.cv - e.cv)),
            });
            Ok(d)
        }
        Method::LeastSquares => least_squares(img, cfg, origin),
        Method::Hough => hough(img, cfg, origin),
    }
}

/// Detects the one reference hole of an image with the given method.
pub fn detect(
    img: &GreyImage,
    method: Method,
    cfg: &DetectorConfig,
) -> Result<HoleDetection, DetectError> {
    detect_impl(img, method, cfg, [0.0, 0.0])
}

/// Crops a region (checked) out of an image.
fn crop(img: &GreyImage, r: Region) -> Result<GreyImage, DetectError> {
    let bad = DetectError::BadRegion {
        u0: r.u0,
        v0: r.v0,
        width: r.width,
        height: r.height,
        image_width: img.width(),
        image_height: img.height(),
    };
    let fits = r.width > 0
        && r.height > 0
        && r.u0.checked_add(r.width).is_some_and(|e| e <= img.width())
        && r.v0
            .checked_add(r.height)
            .is_some_and(|e| e <= img.height());
    if !fits {
        return Err(bad);
    }
    let mut data = Vec::with_capacity(r.width * r.height);
    for v in r.v0..r.v0 + r.height {
        data.extend_from_slice(&img.row(v)[r.u0..r.u0 + r.width]);
    }
    GreyImage::new(r.width, r.height, img.bit_depth(), data).map_err(|_| bad)
}

/// Detects the one hole inside a rectangular region of interest; the result is in
/// full-image pixels. A hole cut by the region's border is [`DetectError::CutByBorder`].
//= spec/detector.md#api
//# `detect_in_region` MUST report its result in full-image pixel coordinates.
pub fn detect_in_region(
    img: &GreyImage,
    region: Region,
    method: Method,
    cfg: &DetectorConfig,
) -> Result<HoleDetection, DetectError> {
    let sub = crop(img, region)?;
    let origin = [region.u0 as f64, region.v0 as f64];
    detect_impl(&sub, method, cfg, origin).map(|d| d.translated(origin[0], origin[1]))
}

/// Finds the hole-like salient regions of an image (e.g. the nine holes of the calibration
/// board), in raster order of their approximate centres (by row of `approx_center.v`
/// rounded to the approximate radius, then by u). Regions touching the image border are
/// left out. Each region is the blob's bounding box grown by half the blob's radius plus
/// 8 px (clipped to the image), so that [`detect_in_region`] sees the whole edge.
//= spec/detector.md#api
//# `find_hole_regions` MUST return one region per hole-like salient blob that does not
//# touch the image border.
pub fn find_hole_regions(
    img: &GreyImage,
    cfg: &DetectorConfig,
) -> Result<Vec<HoleCandidate>, DetectError> {
    let s1 = stage1(img, cfg)?;
    let f = cfg.p.downsample;
    let mut out: Vec<HoleCandidate> = s1
        .blobs
        .iter()
        .filter(|b| b.hole_like && cfg.p.polarity.admits(b.polarity))
        .map(|b| {
            let (mut u0, mut v0, mut u1, mut v1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
            for p in &b.contour.points {
                u0 = u0.min(p[0]);
                v0 = v0.min(p[1]);
                u1 = u1.max(p[0]);
                v1 = v1.max(p[1]);
            }
            let r_full = (b.area / std::f64::consts::PI).sqrt() * f as f64;
            let margin = 0.5 * r_full + 8.0;
            let lo_u = (f64::from(u0) * f as f64 - margin).max(0.0) as usize;
            let lo_v = (f64::from(v0) * f as f64 - margin).max(0.0) as usize;
            let hi_u = ((f64::from(u1 + 1) * f as f64 + margin) as usize).min(img.width());
            let hi_v = ((f64::from(v1 + 1) * f as f64 + margin) as usize).min(img.height());
            HoleCandidate {
                region: Region {
                    u0: lo_u,
                    v0: lo_v,
                    width: hi_u - lo_u,
                    height: hi_v - lo_v,
                },
                approx_center: {
                    let [u, v] = blob_centre(b, f);
                    PixelPoint::new(u, v)
                },
                approx_radius: Pixels(r_full),
            }
        })
        .collect();
    // Raster order: sort by v, cut into rows where v jumps by more than the radius, then
    // sort each row by u.
    out.sort_by(|a, b| a.approx_center.v.total_cmp(&b.approx_center.v));
    let mut rows: Vec<Vec<HoleCandidate>> = Vec::new();
    for c in out {
        match rows.last_mut() {
            Some(row)
                if c.approx_center.v - row[row.len() - 1].approx_center.v
                    < c.approx_radius.0.max(1.0) =>
            {
                row.push(c)
            }
            _ => rows.push(vec![c]),
        }
    }
    let mut out = Vec::new();
    for mut row in rows {
        row.sort_by(|a, b| a.approx_center.u.total_cmp(&b.approx_center.u));
        out.extend(row);
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod testimg {
    //! Hand-drawn test images for the unit tests (the simulator in `src/sim` is the real
    //! source of test images; these only exercise the stages before it exists).
    use crate::image::{BitDepth, GreyImage};

    /// A dark elliptic disc (level `inside`) on a bright ground (`outside`), 4x4
    /// supersampled area coverage, plus deterministic pseudo-noise of amplitude `noise`.
    pub fn disc(
        w: usize,
        h: usize,
        e: &crate::detect::Ellipse,
        inside: f64,
        outside: f64,
        noise: f64,
    ) -> GreyImage {
        let mut data = vec![0u16; w * h];
        let mut state = 0x1234_5678_u64;
        for v in 0..h {
            for u in 0..w {
                let mut c = 0;
                for sv in 0..4 {
                    for su in 0..4 {
                        let x = u as f64 - 0.375 + su as f64 * 0.25;
                        let y = v as f64 - 0.375 + sv as f64 * 0.25;
                        if e.sampson_distance([x, y]) < 0.0 {
                            c += 1;
                        }
                    }
                }
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = ((state >> 33) as f64 / (1u64 << 31) as f64) - 0.5;
                let f = c as f64 / 16.0;
                let x = outside + (inside - outside) * f + noise * r;
                data[v * w + u] = x.round().clamp(0.0, 255.0) as u16;
            }
        }
        GreyImage::new(w, h, BitDepth::Eight, data).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_finds_a_clean_disc() {
        let truth = Ellipse::new(300.3, 200.7, 80.0, 70.0, 0.3).unwrap();
        let img = testimg::disc(640, 480, &truth, 30.0, 200.0, 4.0);
        let cfg = DetectorConfig::default();
        for m in Method::ALL {
            let d = detect(&img, m, &cfg).unwrap();
            let err = d.center.distance(PixelPoint::new(truth.cu, truth.cv)).0;
            let tol = match m {
                Method::SaliencySnakeSubpixel => 0.02,
                Method::LeastSquares | Method::SaliencySnake => 0.3,
                Method::Hough => 3.0,
            };
            eprintln!("{m}: centre error {err:.5} px, rms {:.4}", d.rms_px.0);
            assert!(err < tol, "{m}: {err} {d:?}");
        }
    }
}
