//! What real aerospace surfaces add around a hole (issue 14): the coaxial ring light's
//! specular reflection and glints, chamfer or countersink rings, an occluder (pressure foot,
//! clamp) over part of the rim, and scratches across the rim. Each is drawn with exact
//! geometry, so the truth stays exact: the truth ellipse is always the bore's edge.

use super::geometry::TrueEllipse;
use super::{check_range, SimError};
use crate::units::{PixelPoint, Radians};
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A chamfer or countersink: the annulus between the bore's edge and the bore's ellipse
/// scaled by `outer_scale` (concentric, similar), of reflectance `level`.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chamfer {
    /// Outer edge as a multiple of the bore's ellipse (> 1).
    pub outer_scale: f64,
    /// Reflectance (fraction of full scale; brighter or darker than the surface).
    pub level: f64,
}

/// The specular reflection of the coaxial annular light on the machined surface: a bright
/// annulus from `inner_scale` to `outer_scale` times the bore's ellipse, whose reflectance
/// `level (1 + modulation cos(theta - phase))` varies around the hole (theta the direction
/// from the centre), so that part of it saturates.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RingLight {
    /// Inner edge as a multiple of the bore's ellipse (>= 1).
    pub inner_scale: f64,
    /// Outer edge (> inner).
    pub outer_scale: f64,
    /// Mean reflectance (fraction of full scale; above 1 saturates at exposure 1).
    pub level: f64,
    /// Relative modulation around the ring, in `[0, 1)`.
    pub modulation: f64,
    /// Direction of the brightest part, rad.
    pub phase: Radians,
}

/// An occluder over the rim (the drill's pressure foot, a clamp): the half-plane beyond a
/// straight edge, placed so that it covers `covered_fraction` of the rim's eccentric anomaly
/// around `direction`, of flat reflectance `level`.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Occluder {
    /// Direction (from +u towards +v, in the bore's normalised frame) of the middle of the
    /// covered arc, rad.
    pub direction: Radians,
    /// Fraction of the rim covered, in `[0, 0.95]`.
    pub covered_fraction: f64,
    /// Reflectance (dark like the bore or bright).
    pub level: f64,
}

/// The surface phenomena around the reference hole (all off by default).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SurfaceConfig {
    /// A chamfer ring.
    pub chamfer: Option<Chamfer>,
    /// The ring light's reflection.
    pub ring_light: Option<RingLight>,
    /// An occluder over part of the rim.
    pub occluder: Option<Occluder>,
    /// Saturated glints (small discs, radius 1.5-4 px) on the surface within 1.1-2 radii.
    pub glint_count: u32,
    /// Scratches (straight, 0.4-1.2 px half width, 0.5x or 1.5x the surface) across the rim.
    pub scratch_count: u32,
}

/// One drawn surface item (explicit geometry, image px).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Overlay {
    /// An annulus `inner <= r <= outer` of hole `hole`'s normalised radius `r`, reflectance
    /// `level (1 + modulation cos(theta - phase))`.
    Annulus {
        /// Hole index.
        hole: usize,
        /// Inner normalised radius.
        inner: f64,
        /// Outer normalised radius.
        outer: f64,
        /// Mean reflectance.
        level: f64,
        /// Relative modulation around the ring.
        modulation: f64,
        /// Direction of the maximum, rad.
        phase: f64,
    },
    /// The half-plane `normal . p > offset` (unit normal), drawn on top of everything.
    HalfPlane {
        /// Unit normal (pointing into the covered side).
        normal: [f64; 2],
        /// Offset, px.
        offset: f64,
        /// Reflectance.
        level: f64,
    },
    /// A disc of reflectance `level`.
    Glint {
        /// Centre.
        centre: PixelPoint,
        /// Radius, px.
        radius: f64,
        /// Reflectance.
        level: f64,
    },
    /// A straight scratch on the surface (not inside hole `hole`): the surface reflectance
    /// times `factor` within `half_width` of the segment.
    Scratch {
        /// Hole index (the scratch does not enter its bore).
        hole: usize,
        /// One end.
        from: PixelPoint,
        /// The other end.
        to: PixelPoint,
        /// Half width, px.
        half_width: f64,
        /// Factor on the surface reflectance.
        factor: f64,
    },
}

impl SurfaceConfig {
    /// Checks every field; the error names the bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        if let Some(c) = self.chamfer {
            check_range(
                "surface.chamfer.outer_scale",
                c.outer_scale,
                1.001,
                5.0,
                "must be in [1.001, 5]",
            )?;
            check_range(
                "surface.chamfer.level",
                c.level,
                0.0,
                10.0,
                "must be in [0, 10]",
            )?;
        }
        if let Some(r) = self.ring_light {
            check_range(
                "surface.ring_light.inner_scale",
                r.inner_scale,
                1.0,
                5.0,
                "must be in [1, 5]",
            )?;
            check_range(
                "surface.ring_light.outer_scale",
                r.outer_scale,
                r.inner_scale + 1e-3,
                10.0,
                "must be above inner_scale and <= 10",
            )?;
            check_range(
                "surface.ring_light.level",
                r.level,
                0.0,
                10.0,
                "must be in [0, 10]",
            )?;
            check_range(
                "surface.ring_light.modulation",
                r.modulation,
                0.0,
                0.99,
                "must be in [0, 0.99]",
            )?;
            check_range(
                "surface.ring_light.phase",
                r.phase.0,
                -1e3,
                1e3,
                "must be finite",
            )?;
        }
        if let Some(o) = self.occluder {
            check_range(
                "surface.occluder.covered_fraction",
                o.covered_fraction,
                0.0,
                0.95,
                "must be in [0, 0.95]",
            )?;
            check_range(
                "surface.occluder.direction",
                o.direction.0,
                -1e3,
                1e3,
                "must be finite",
            )?;
            check_range(
                "surface.occluder.level",
                o.level,
                0.0,
                10.0,
                "must be in [0, 10]",
            )?;
        }
        for (field, n) in [
            ("surface.glint_count", self.glint_count),
            ("surface.scratch_count", self.scratch_count),
        ] {
            if n > 1000 {
                return Err(SimError::InvalidField {
                    field,
                    value: f64::from(n),
                    reason: "must be <= 1000",
                });
            }
        }
        Ok(())
    }

    /// The overlays of one hole, glints and scratches drawn from `rng`.
    pub(crate) fn overlays(
        &self,
        hole: &TrueEllipse,
        hole_index: usize,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) -> Vec<Overlay> {
        let mut out = Vec::new();
        if let Some(r) = self.ring_light {
            out.push(Overlay::Annulus {
                hole: hole_index,
                inner: r.inner_scale,
                outer: r.outer_scale,
                level: r.level,
                modulation: r.modulation,
                phase: r.phase.0,
            });
        }
        if let Some(c) = self.chamfer {
            out.push(Overlay::Annulus {
                hole: hole_index,
                inner: 1.0,
                outer: c.outer_scale,
                level: c.level,
                modulation: 0.0,
                phase: 0.0,
            });
        }
        for _ in 0..self.scratch_count {
            // Through a point of the rim, at 20-70 degrees from the edge's tangent.
            let t = rng.random::<f64>() * TAU;
            let p = hole.point_at(t);
            let (nx, ny) = hole.normal_at(t);
            let tilt =
                (0.35 + 0.85 * rng.random::<f64>()) * if rng.random::<bool>() { 1.0 } else { -1.0 };
            let (s, c) = tilt.sin_cos();
            // Direction: the normal rotated by (90 deg - tilt) towards the tangent.
            let (dx, dy) = (nx * s - ny * c, ny * s + nx * c);
            let len = 60.0 + 140.0 * rng.random::<f64>();
            let off = (rng.random::<f64>() - 0.5) * 0.6 * len;
            let half_width = 0.4 + 0.8 * rng.random::<f64>();
            let factor = if rng.random::<bool>() { 0.5 } else { 1.5 };
            let m = (p.u + off * dx, p.v + off * dy);
            out.push(Overlay::Scratch {
                hole: hole_index,
                from: PixelPoint::new(m.0 - 0.5 * len * dx, m.1 - 0.5 * len * dy),
                to: PixelPoint::new(m.0 + 0.5 * len * dx, m.1 + 0.5 * len * dy),
                half_width,
                factor,
            });
        }
        for _ in 0..self.glint_count {
            let t = rng.random::<f64>() * TAU;
            let rho = 1.1 + 0.9 * rng.random::<f64>();
            let p = hole.point_at(t);
            let c = hole.centre;
            out.push(Overlay::Glint {
                centre: PixelPoint::new(c.u + rho * (p.u - c.u), c.v + rho * (p.v - c.v)),
                radius: 1.5 + 2.5 * rng.random::<f64>(),
                level: 1.6,
            });
        }
        if let Some(o) = self.occluder {
            out.push(occluder_half_plane(hole, &o));
        }
        out
    }
}

/// The half-plane of an occluder over `hole`: in the bore's normalised frame (the unit
/// circle) the line `x . d = cos(pi f)` cuts off the arc of fraction `f` around `d`; the
/// affine map of the ellipse keeps lines, so the image half-plane is its image.
pub fn occluder_half_plane(hole: &TrueEllipse, o: &Occluder) -> Overlay {
    let (sd, cd) = o.direction.0.sin_cos();
    let k = (PI * o.covered_fraction).cos();
    // Ellipse map p = c + R diag(a, b) x; a point x of the unit circle frame satisfies
    // d . x > k. With x = diag(1/a, 1/b) R^T (p - c): n_img = R diag(1/a, 1/b) d.
    let (a, b) = (hole.semi_major.0, hole.semi_minor.0);
    let (s, c) = hole.angle.0.sin_cos();
    let (lx, ly) = (cd / a, sd / b);
    let (nu, nv) = (c * lx - s * ly, s * lx + c * ly);
    let norm = (nu * nu + nv * nv).sqrt();
    let normal = [nu / norm, nv / norm];
    let offset = (k + normal_dot_centre(&normal, hole) * norm) / norm;
    Overlay::HalfPlane {
        normal,
        offset,
        level: o.level,
    }
}

fn normal_dot_centre(n: &[f64; 2], hole: &TrueEllipse) -> f64 {
    n[0] * hole.centre.u + n[1] * hole.centre.v
}

/// The fraction of `hole`'s rim (by arc length) that no half-plane of `overlays` covers.
pub fn rim_visible_fraction(hole: &TrueEllipse, overlays: &[Overlay]) -> f64 {
    const N: usize = 7200;
    let (mut vis, mut all) = (0.0, 0.0);
    for k in 0..N {
        let t = (k as f64 + 0.5) * TAU / N as f64;
        let p = hole.point_at(t);
        let (sa, ca) = t.sin_cos();
        // |dp/dt| for the arc length element.
        let (a, b) = (hole.semi_major.0, hole.semi_minor.0);
        let dl = (a * a * sa * sa + b * b * ca * ca).sqrt();
        let covered = overlays.iter().any(|o| match o {
            Overlay::HalfPlane { normal, offset, .. } => {
                normal[0] * p.u + normal[1] * p.v > *offset
            }
            _ => false,
        });
        all += dl;
        if !covered {
            vis += dl;
        }
    }
    vis / all
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::Pixels;

    #[test]
    fn occluder_covers_the_requested_fraction_of_a_circle() {
        let c = TrueEllipse::circle(PixelPoint::new(100.0, 80.0), Pixels(50.0)).unwrap();
        for f in [0.2, 0.3, 0.45] {
            let o = Occluder {
                direction: Radians(0.7),
                covered_fraction: f,
                level: 0.0,
            };
            let vis = rim_visible_fraction(&c, &[occluder_half_plane(&c, &o)]);
            assert!((vis - (1.0 - f)).abs() < 1e-3, "{f}: {vis}");
            // The covered arc is centred on the direction.
            if let Overlay::HalfPlane { normal, .. } = occluder_half_plane(&c, &o) {
                assert!((normal[1].atan2(normal[0]) - 0.7).abs() < 1e-12);
            }
        }
    }
}
