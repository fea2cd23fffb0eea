//! Concentric edges around a fitted hole edge (issue 14; spec/detector.md, "Chamfers and
//! countersinks"): a chamfer or countersink ring between the bore and the surface shows as
//! a second edge, concentric with the first. The detector measures the bore (the edge whose
//! inside is the bore's own level), and reports the other edge when it sees one.
//!
//! Levels are medians over 64 directions of the image sampled on ellipses concentric and
//! similar to the fitted one (normalised radius `rho`), so that burrs, dust, glints and
//! scratches (a few directions) do not move them.

use super::ellipse::Ellipse;
use super::subpixel::bilinear;
use crate::image::GreyImage;

/// Directions sampled per level.
const DIRECTIONS: usize = 64;

/// The median level on the ellipse of normalised radius `rho` (`None`: fewer than half of
/// the directions inside the image).
pub fn level_at(img: &GreyImage, e: &Ellipse, rho: f64) -> Option<f64> {
    let (s, c) = e.angle.sin_cos();
    let mut vals = [0.0f64; DIRECTIONS];
    let mut n = 0;
    // (cos t, sin t) by rotation: 64 steps from exact values stay within 1e-14.
    let (ds, dc) = (std::f64::consts::TAU / DIRECTIONS as f64).sin_cos();
    let (mut ct, mut st) = (1.0f64, 0.0f64);
    for _ in 0..DIRECTIONS {
        let (x, y) = (rho * e.a * ct, rho * e.b * st);
        (ct, st) = (ct * dc - st * ds, st * dc + ct * ds);
        if let Some(v) = bilinear(img, e.cu + c * x - s * y, e.cv + s * x + c * y) {
            vals[n] = v;
            n += 1;
        }
    }
    if n < DIRECTIONS / 2 {
        return None;
    }
    let vals = &mut vals[..n];
    vals.sort_unstable_by(f64::total_cmp);
    Some(if n % 2 == 1 {
        vals[n / 2]
    } else {
        0.5 * (vals[n / 2 - 1] + vals[n / 2])
    })
}

/// A second edge concentric with the fitted one, as a normalised radius of the fitted
/// ellipse.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum SecondEdge {
    /// The fitted edge's inside is not the bore's level: the bore's edge lies inside, at
    /// this normalised radius (< 1).
    Inside(f64),
    /// The fitted edge is the bore's, and another edge lies outside at this normalised
    /// radius (> 1).
    Outside(f64),
}

/// Distance (px) from the fitted edge at which its two sides' levels are read.
pub const NEAR_PX: f64 = 6.0;

/// Relative level change that makes a ring: 0.15 of the edge's contrast.
pub const RING_FRACTION: f64 = 0.15;

/// Looks for a second concentric edge: inside when the level `NEAR_PX` inside the fitted
/// edge differs from the bore's level (at `rho = 0.5`) by more than [`RING_FRACTION`] of
/// the edge's contrast, else outside when the level at `rho = 1.35` differs by as much from
/// the level `NEAR_PX` outside. The edge is where the median radial profile crosses the mean
/// of the two levels, the first crossing from the fitted edge's side towards the other.
/// Only a second edge at least `min_gap_px` from the fitted one counts.
//= spec/detector.md#chamfers-and-countersinks
//# The level `NEAR_PX` = 6 px inside the fitted edge MUST be compared with the bore's level at
//# half the fitted ellipse's normalised radius, and when they differ by more than 0.15 of
//# the edge's contrast the bore's edge MUST be measured where the median radial profile
//# first crosses their mean level outwards from the bore.
pub fn second_edge(img: &GreyImage, e: &Ellipse, min_gap_px: f64) -> Option<SecondEdge> {
    let b = e.b;
    let near = NEAR_PX / b;
    let deep = level_at(img, e, 0.5)?;
    let inn = level_at(img, e, 1.0 - near)?;
    let out = level_at(img, e, 1.0 + near)?;
    let contrast = (out - deep).abs();
    if !(contrast > 0.0) {
        return None;
    }
    let step = 0.5 / b;
    if (inn - deep).abs() > RING_FRACTION * contrast {
        let mid = 0.5 * (deep + inn);
        let above = inn > deep;
        let mut rho = 0.5;
        let mut prev = deep;
        while rho < 1.0 - near {
            let r = rho + step;
            let l = level_at(img, e, r)?;
            if (l > mid) == above && (prev > mid) != above {
                // Linear interpolation between the two samples.
                let x = rho + step * (mid - prev) / (l - prev);
                return ((1.0 - x) * b >= min_gap_px).then_some(SecondEdge::Inside(x));
            }
            prev = l;
            rho = r;
        }
        return None;
    }
    let far_rho = 1.35;
    let far = level_at(img, e, far_rho)?;
    if (far - out).abs() > RING_FRACTION * contrast {
        let mid = 0.5 * (out + far);
        let above = far > out;
        let mut rho = 1.0 + near;
        let mut prev = out;
        while rho < far_rho {
            let r = rho + step;
            let l = level_at(img, e, r)?;
            if (l > mid) == above && (prev > mid) != above {
                let x = rho + step * (mid - prev) / (l - prev);
                return ((x - 1.0) * b >= min_gap_px).then_some(SecondEdge::Outside(x));
            }
            prev = l;
            rho = r;
        }
    }
    None
}

/// `e` scaled by `rho` about its centre.
pub fn concentric(e: &Ellipse, rho: f64) -> Ellipse {
    Ellipse {
        a: e.a * rho,
        b: e.b * rho,
        ..*e
    }
}
