//! Choosing the hole among the salient blobs (issue 14; spec/detector.md, "Choosing the
//! hole"): by polarity, expected radius, ellipticity and nearness to a position. Every blob
//! becomes a [`Candidate`] with the [`Verdict`] of the first test it failed, or
//! [`Verdict::Kept`], so that an error can say what the detector saw.

use crate::units::{PixelPoint, Pixels};
use std::fmt;

/// The grey-level polarity of a hole relative to its surround.
#[derive(
    Copy, Clone, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Polarity {
    /// Darker than its surround (the bore under the coaxial light of the paper): the default.
    #[default]
    Dark,
    /// Brighter than its surround (back light, a bright fastener).
    Bright,
    /// Either (the paper's saliency is polarity-free).
    Either,
}

impl Polarity {
    /// The CLI / JSON name (`dark`, `bright`, `either`).
    pub fn name(self) -> &'static str {
        match self {
            Polarity::Dark => "dark",
            Polarity::Bright => "bright",
            Polarity::Either => "either",
        }
    }

    /// True when a blob of polarity `seen` passes a selection asking for `self`.
    pub fn admits(self, seen: Polarity) -> bool {
        self == Polarity::Either || self == seen
    }
}

impl fmt::Display for Polarity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a candidate was kept or rejected: the first test it failed, in the order of the
/// variants.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case", tag = "test")]
#[non_exhaustive]
pub enum Verdict {
    /// Passed every test.
    Kept,
    /// Touches the image or region border.
    TouchesBorder,
    /// Its contour is not an ellipse (its fit's area, axis ratio or votes are off).
    NotElliptic,
    /// Its polarity is not the one asked for.
    WrongPolarity,
    /// Its semi-major axis is outside the expected radius range (px).
    RadiusOutOfRange {
        /// The expected smallest radius.
        min_px: f64,
        /// The expected largest radius.
        max_px: f64,
    },
    /// Its axis ratio b/a is below the smallest allowed (the allowed tilt's cosine).
    TooElongated {
        /// The smallest allowed b/a.
        min_ratio: f64,
    },
    /// Its centre is farther than allowed from the given position.
    TooFar {
        /// The position.
        near: PixelPoint,
        /// The largest allowed distance, px.
        max_px: f64,
    },
    /// Smaller than `several_ratio` of the largest kept candidate: left out as dust.
    Small,
}

/// One salient blob as the selection saw it (full-image px).
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// Approximate centre (from the blob's contour, a few px).
    pub center: PixelPoint,
    /// Approximate semi-axes (a >= b), px.
    pub semi_axes: [Pixels; 2],
    /// Angle of the `a` axis from +u towards +v.
    pub angle: crate::units::Radians,
    /// Its polarity (dark or bright) relative to the frame's surface level.
    pub polarity: Polarity,
    /// Kept, or the test it failed.
    pub verdict: Verdict,
}

impl fmt::Display for Candidate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b] = self.semi_axes;
        write!(
            f,
            "centre ({:.1}, {:.1}) px, semi-axes {:.1} x {:.1} px, {}: ",
            self.center.u, self.center.v, a.0, b.0, self.polarity
        )?;
        match self.verdict {
            Verdict::Kept => write!(
                f,
                "kept (elliptic, polarity, radius, axis ratio and position pass)"
            ),
            Verdict::TouchesBorder => write!(f, "rejected: touches the border"),
            Verdict::NotElliptic => write!(f, "rejected: not elliptic"),
            Verdict::WrongPolarity => write!(f, "rejected: polarity"),
            Verdict::RadiusOutOfRange { min_px, max_px } => write!(
                f,
                "rejected: radius {:.1} px outside {min_px:.1}..{max_px:.1} px",
                a.0
            ),
            Verdict::TooElongated { min_ratio } => write!(
                f,
                "rejected: axis ratio {:.2} < {min_ratio:.2}",
                b.0 / a.0.max(1e-12)
            ),
            Verdict::TooFar { near, max_px } => write!(
                f,
                "rejected: {:.1} px from ({:.1}, {:.1}) > {max_px:.1} px",
                self.center.distance(near).0,
                near.u,
                near.v
            ),
            Verdict::Small => write!(f, "rejected: small beside the kept candidate (dust)"),
        }
    }
}

/// The candidates as a numbered list for an error message.
pub struct CandidateList<'a>(pub &'a [Candidate]);

impl fmt::Display for CandidateList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, c) in self.0.iter().enumerate() {
            write!(f, "; [{}] {c}", k + 1)?;
        }
        Ok(())
    }
}
