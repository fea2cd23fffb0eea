//! The renderer: anti-aliased reflectance, light falloff, blur, exposure, noise, clipping.

use super::config::ImagingConfig;
use super::features::{DisturbanceConfig, Disturbances, Dust};
use super::geometry::{HoleSpec, TrueEllipse};
use super::surface::Overlay;
use super::{streams, SimError};
use crate::image::GreyImage;
use crate::units::PlanePoint;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// How much of a hole the image shows.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Visibility {
    /// The whole edge lies inside the image area `[-0.5, W-0.5] x [-0.5, H-0.5]`.
    Full,
    /// The edge is cut by the image border.
    Partial,
    /// No part of the hole is in the image (it is not drawn).
    Outside,
}

/// Ground truth of one rendered hole.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoleTruth {
    /// Hole id: index in the input list (0-based) for [`render_ellipses`], the paper's hole
    /// number 1..=9 for the board, the workpiece hole's id for a scene.
    pub id: usize,
    /// The exact image ellipse of the hole edge (before burrs and dust), px.
    pub ellipse: TrueEllipse,
    /// How much of it the image shows.
    pub visibility: Visibility,
    /// The hole centre in the scene plane (board frame I or workpiece frame), mm, if known.
    pub plane_centre: Option<PlanePoint>,
}

/// A rendered image and everything needed to judge a measurement of it.
#[derive(Clone, Debug)]
pub struct Rendering {
    /// The image.
    pub image: GreyImage,
    /// Truth per hole, in input order.
    pub holes: Vec<HoleTruth>,
    /// The burrs and dust drawn (exact shapes).
    pub disturbances: Disturbances,
    /// The imaging configuration used.
    pub imaging: ImagingConfig,
    /// The seed used.
    pub seed: u64,
}

/// Renders one reference hole with random disturbances crossing its edge.
pub fn render_reference_hole(
    hole: &HoleSpec,
    disturbances: &DisturbanceConfig,
    imaging: &ImagingConfig,
    seed: u64,
) -> Result<Rendering, SimError> {
    imaging.validate()?;
    let e = hole.ellipse()?;
    let d = Disturbances::generate(disturbances, &e, 0, seed)?;
    render_ellipses(&[e], &d, imaging, seed)
}

/// Renders dark holes with the given image ellipses on the bright surface, with the given
/// explicit disturbances. Hole ids are the list indices.
pub fn render_ellipses(
    holes: &[TrueEllipse],
    disturbances: &Disturbances,
    imaging: &ImagingConfig,
    seed: u64,
) -> Result<Rendering, SimError> {
    let truths: Vec<(usize, TrueEllipse, Option<PlanePoint>)> = holes
        .iter()
        .enumerate()
        .map(|(i, e)| (i, *e, None))
        .collect();
    render_truths(&truths, disturbances, imaging, seed)
}

/// Shared renderer for all entry points.
pub(crate) fn render_truths(
    holes: &[(usize, TrueEllipse, Option<PlanePoint>)],
    disturbances: &Disturbances,
    imaging: &ImagingConfig,
    seed: u64,
) -> Result<Rendering, SimError> {
    //= spec/sim.md#validation
    //# Every configuration MUST be validated before rendering, and an invalid value MUST be
    //# reported as an error that names the field.
    imaging.validate()?;
    for (_, e, _) in holes {
        // Re-validate ellipses that were built field by field.
        TrueEllipse::new(e.centre, e.semi_major, e.semi_minor, e.angle)?;
    }
    disturbances.validate(holes.len())?;
    let (w, h) = (imaging.width, imaging.height);
    let ellipses: Vec<TrueEllipse> = holes.iter().map(|t| t.1).collect();
    let drawn: Vec<bool> = ellipses
        .iter()
        .map(|e| visibility(e, w, h) != Visibility::Outside)
        .collect();
    let scene = Prepared::new(&ellipses, &drawn, disturbances);
    let texture = Texture::new(imaging, seed);

    // 1. Reflectance with anti-aliased edges, times the illumination of the annular light.
    //= spec/sim.md#appearance
    //# Holes MUST be rendered darker than the surrounding surface (reflectance `hole_level`
    //# inside, `surface_level` times the texture outside).
    //= spec/sim.md#geometry
    //# The rendered dark area of a hole MUST have its centroid at the truth ellipse centre
    //# and its area equal to pi a b of the truth ellipse.
    //= spec/sim.md#imaging
    //# Edges MUST be anti-aliased by area coverage: every pixel that an edge may touch is
    //# the mean of `supersampling`^2 stratified samples of the scene.
    let mut irr = vec![0.0f64; w * h];
    let (cu, cv) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let rc2 = (cu * cu + cv * cv).max(1.0);
    let n = imaging.supersampling as usize;
    let step = 1.0 / n as f64;
    let mut cands: Vec<usize> = Vec::new();
    let mut surf_row = vec![0.0; w];
    for j in 0..h {
        let v = j as f64;
        scene.row_candidates(v, &mut cands);
        texture.fill_row(v, &mut surf_row);
        for i in 0..w {
            let u = i as f64;
            let mut edge = false;
            let mut inside = false;
            let mut overlay = false;
            for &k in &cands {
                let s = &scene.shapes[k];
                if !s.bbox.overlaps_pixel(u, v) {
                    continue;
                }
                match &s.kind {
                    Kind::Hole(e, margin) => {
                        let r = e.normalised_radius(u, v);
                        if (r - 1.0).abs() <= *margin {
                            edge = true;
                        } else if r < 1.0 {
                            inside = true;
                        }
                    }
                    Kind::Annulus(ring) => {
                        let r = ring.ellipse.normalised_radius(u, v);
                        overlay = true;
                        if (r - ring.inner).abs() <= ring.margin
                            || (r - ring.outer).abs() <= ring.margin
                        {
                            edge = true;
                        }
                    }
                    Kind::HalfPlane(n, d, _) => {
                        overlay = true;
                        if (n[0] * u + n[1] * v - d).abs() <= 0.7072 {
                            edge = true;
                        }
                    }
                    _ => edge = true,
                }
            }
            let refl = if !edge && overlay {
                // No boundary crosses the pixel: its centre's reflectance is the pixel's.
                scene.reflectance(&cands, u, v, surf_row[i], imaging.hole_level)
            } else if !edge {
                if inside {
                    imaging.hole_level
                } else {
                    surf_row[i]
                }
            } else {
                let s_level = surf_row[i];
                let mut acc = 0.0;
                for sy in 0..n {
                    let vy = v - 0.5 + (sy as f64 + 0.5) * step;
                    for sx in 0..n {
                        let ux = u - 0.5 + (sx as f64 + 0.5) * step;
                        acc += scene.reflectance(&cands, ux, vy, s_level, imaging.hole_level);
                    }
                }
                acc / (n * n) as f64
            };
            let (du, dv) = (u - cu, v - cv);
            let [gu, gv] = imaging.light_gradient_per_px;
            let light = (1.0 - imaging.light_falloff * (du * du + dv * dv) / rc2)
                * (1.0 + gu * du + gv * dv).max(0.0);
            irr[j * w + i] = refl * light;
        }
    }

    // 2. Optics blur.
    if imaging.blur_sigma_px > 0.0 {
        gaussian_blur(&mut irr, w, h, imaging.blur_sigma_px);
    }

    // 3. Exposure, gain, noise, quantisation and clipping.
    //= spec/sim.md#imaging
    //# Pixel values MUST be rounded to integers and clipped to `[0, full scale]` of the
    //# bit depth, so over-exposure saturates at full scale.
    let max = f64::from(imaging.bit_depth.max_value());
    let mut rng = streams::rng(seed, streams::NOISE);
    let noise = imaging.noise;
    let mut data = Vec::with_capacity(w * h);
    for &e in &irr {
        let mut dn = match noise.full_well_electrons {
            Some(fw) => {
                let el = (e * imaging.exposure * fw).max(0.0);
                let z: f64 = StandardNormal.sample(&mut rng);
                (el + el.sqrt() * z) * max / fw
            }
            None => e * imaging.exposure * max,
        };
        if noise.read_noise_dn > 0.0 {
            let z: f64 = StandardNormal.sample(&mut rng);
            dn += noise.read_noise_dn * z;
        }
        dn *= imaging.gain;
        data.push(dn.round().clamp(0.0, max) as u16);
    }
    let image =
        GreyImage::new(w, h, imaging.bit_depth, data).map_err(|e| SimError::Degenerate {
            field: "imaging",
            reason: e.to_string(),
        })?;

    let holes = holes
        .iter()
        .map(|&(id, ellipse, plane_centre)| HoleTruth {
            id,
            ellipse,
            visibility: visibility(&ellipse, w, h),
            plane_centre,
        })
        .collect();
    Ok(Rendering {
        image,
        holes,
        disturbances: disturbances.clone(),
        imaging: *imaging,
        seed,
    })
}

/// Whether the ellipse lies fully inside, across the border of, or outside the image area
/// `[-0.5, W-0.5] x [-0.5, H-0.5]` of a `w` x `h` px frame.
//= spec/sim.md#scene
//# Holes whose ellipse does not reach into the image MUST be reported as outside the view
//# and MUST NOT change any pixel.
pub fn visibility(e: &TrueEllipse, w: usize, h: usize) -> Visibility {
    let (umin, umax, vmin, vmax) = (-0.5, w as f64 - 0.5, -0.5, h as f64 - 0.5);
    let (hu, hv) = e.half_extents();
    let c = e.centre;
    if c.u - hu >= umin && c.u + hu <= umax && c.v - hv >= vmin && c.v + hv <= vmax {
        return Visibility::Full;
    }
    if c.u + hu < umin || c.u - hu > umax || c.v + hv < vmin || c.v - hv > vmax {
        return Visibility::Outside;
    }
    if c.u >= umin && c.u <= umax && c.v >= vmin && c.v <= vmax {
        return Visibility::Partial;
    }
    // The normalised radius is a convex function (a norm of an affine map): its minimum over
    // each border segment is found by ternary search.
    let corners = [(umin, vmin), (umax, vmin), (umax, vmax), (umin, vmax)];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let f = |t: f64| e.normalised_radius(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..100 {
            let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if f(m1) <= f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        if f(0.5 * (lo + hi)) <= 1.0 {
            return Visibility::Partial;
        }
    }
    Visibility::Outside
}

/// Axis-aligned bounding box, px.
#[derive(Copy, Clone, Debug)]
struct BBox {
    umin: f64,
    umax: f64,
    vmin: f64,
    vmax: f64,
}

impl BBox {
    fn overlaps_pixel(&self, u: f64, v: f64) -> bool {
        self.umin <= u + 0.5 && self.umax >= u - 0.5 && self.vmin <= v + 0.5 && self.vmax >= v - 0.5
    }
    fn of_points(pts: &[(f64, f64)], pad: f64) -> Self {
        let mut b = BBox {
            umin: f64::INFINITY,
            umax: f64::NEG_INFINITY,
            vmin: f64::INFINITY,
            vmax: f64::NEG_INFINITY,
        };
        for &(u, v) in pts {
            b.umin = b.umin.min(u - pad);
            b.umax = b.umax.max(u + pad);
            b.vmin = b.vmin.min(v - pad);
            b.vmax = b.vmax.max(v + pad);
        }
        b
    }
}

enum Kind {
    /// Ellipse and the edge-band margin in normalised radius.
    Hole(TrueEllipse, f64),
    /// Burr triangle (surface material).
    Burr([(f64, f64); 3]),
    /// Fibre segments, squared half width, level.
    Fibre(Vec<((f64, f64), (f64, f64))>, f64, f64),
    /// Blob centre, squared radius, level.
    Blob((f64, f64), f64, f64),
    /// A ring of a hole's normalised radius.
    Annulus(Ring),
    /// Unit normal, offset, level: the half-plane `n . p > offset`.
    HalfPlane([f64; 2], f64, f64),
    /// Segment, squared half width, factor on the surface, the hole it stays out of.
    Scratch(((f64, f64), (f64, f64)), f64, f64, TrueEllipse),
}

struct Ring {
    ellipse: TrueEllipse,
    inner: f64,
    outer: f64,
    level: f64,
    modulation: f64,
    phase: f64,
    /// Edge band in normalised radius (as for holes).
    margin: f64,
}

impl Ring {
    fn level_at(&self, u: f64, v: f64) -> f64 {
        if self.modulation == 0.0 {
            return self.level;
        }
        let th = (v - self.ellipse.centre.v).atan2(u - self.ellipse.centre.u);
        self.level * (1.0 + self.modulation * (th - self.phase).cos())
    }
}

struct Shape {
    bbox: BBox,
    kind: Kind,
}

/// Scene shapes in draw order: holes, then burrs, then dust (later on top).
struct Prepared {
    shapes: Vec<Shape>,
}

impl Prepared {
    /// Holes with `drawn[k] == false` (outside the view) are left out entirely.
    fn new(holes: &[TrueEllipse], drawn: &[bool], d: &Disturbances) -> Self {
        let mut shapes = Vec::new();
        for (e, _) in holes.iter().zip(drawn).filter(|(_, &d)| d) {
            let (hu, hv) = e.half_extents();
            // The pre-image of a pixel square lies within 0.7072 * ||A^-1|| = 0.7072 / b of
            // the pre-image of its centre: outside that band the pixel is entirely in or out.
            let margin = 0.7072 / e.semi_minor.0;
            shapes.push(Shape {
                bbox: BBox {
                    umin: e.centre.u - hu,
                    umax: e.centre.u + hu,
                    vmin: e.centre.v - hv,
                    vmax: e.centre.v + hv,
                },
                kind: Kind::Hole(*e, margin),
            });
        }
        for o in &d.overlays {
            match *o {
                Overlay::Annulus {
                    hole,
                    inner,
                    outer,
                    level,
                    modulation,
                    phase,
                } => {
                    let e = holes[hole];
                    let (hu, hv) = e.half_extents();
                    shapes.push(Shape {
                        bbox: BBox {
                            umin: e.centre.u - outer * hu - 1.0,
                            umax: e.centre.u + outer * hu + 1.0,
                            vmin: e.centre.v - outer * hv - 1.0,
                            vmax: e.centre.v + outer * hv + 1.0,
                        },
                        kind: Kind::Annulus(Ring {
                            ellipse: e,
                            inner,
                            outer,
                            level,
                            modulation,
                            phase,
                            margin: 0.7072 / e.semi_minor.0,
                        }),
                    });
                }
                Overlay::Glint {
                    centre,
                    radius,
                    level,
                } => {
                    let c = (centre.u, centre.v);
                    shapes.push(Shape {
                        bbox: BBox::of_points(&[c], radius),
                        kind: Kind::Blob(c, radius * radius, level),
                    });
                }
                Overlay::Scratch {
                    hole,
                    from,
                    to,
                    half_width,
                    factor,
                } => {
                    let seg = ((from.u, from.v), (to.u, to.v));
                    shapes.push(Shape {
                        bbox: BBox::of_points(&[seg.0, seg.1], half_width),
                        kind: Kind::Scratch(seg, half_width * half_width, factor, holes[hole]),
                    });
                }
                Overlay::HalfPlane { .. } => {}
            }
        }
        for b in &d.burrs {
            let tri = b.triangle(&holes[b.hole]).map(|p| (p.u, p.v));
            shapes.push(Shape {
                bbox: BBox::of_points(&tri, 0.0),
                kind: Kind::Burr(tri),
            });
        }
        for dust in &d.dust {
            match dust {
                Dust::Fibre(f) => {
                    let pts: Vec<(f64, f64)> = f.points.iter().map(|p| (p.u, p.v)).collect();
                    let segs = if pts.len() == 1 {
                        vec![(pts[0], pts[0])]
                    } else {
                        pts.windows(2).map(|w| (w[0], w[1])).collect()
                    };
                    shapes.push(Shape {
                        bbox: BBox::of_points(&pts, f.half_width.0),
                        kind: Kind::Fibre(segs, f.half_width.0 * f.half_width.0, f.level),
                    });
                }
                Dust::Blob(b) => {
                    let c = (b.centre.u, b.centre.v);
                    shapes.push(Shape {
                        bbox: BBox::of_points(&[c], b.radius.0),
                        kind: Kind::Blob(c, b.radius.0 * b.radius.0, b.level),
                    });
                }
            }
        }
        for o in &d.overlays {
            if let Overlay::HalfPlane {
                normal,
                offset,
                level,
            } = *o
            {
                shapes.push(Shape {
                    bbox: BBox {
                        umin: f64::NEG_INFINITY,
                        umax: f64::INFINITY,
                        vmin: f64::NEG_INFINITY,
                        vmax: f64::INFINITY,
                    },
                    kind: Kind::HalfPlane(normal, offset, level),
                });
            }
        }
        Self { shapes }
    }

    /// Indices of the shapes whose bounding box meets the pixel row `v`.
    fn row_candidates(&self, v: f64, out: &mut Vec<usize>) {
        out.clear();
        out.extend(
            self.shapes
                .iter()
                .enumerate()
                .filter(|(_, s)| s.bbox.vmin <= v + 0.5 && s.bbox.vmax >= v - 0.5)
                .map(|(k, _)| k),
        );
    }

    /// Reflectance of the scene at the point (u, v): the topmost shape that contains it.
    fn reflectance(&self, cands: &[usize], u: f64, v: f64, surface: f64, hole: f64) -> f64 {
        for &k in cands.iter().rev() {
            let s = &self.shapes[k];
            if u < s.bbox.umin || u > s.bbox.umax || v < s.bbox.vmin || v > s.bbox.vmax {
                continue;
            }
            match &s.kind {
                Kind::Hole(e, _) => {
                    if e.contains(u, v) {
                        return hole;
                    }
                }
                Kind::Burr(t) => {
                    if in_triangle(t, u, v) {
                        return surface;
                    }
                }
                Kind::Fibre(segs, hw2, level) => {
                    if segs.iter().any(|&(a, b)| seg_dist2(a, b, u, v) <= *hw2) {
                        return *level;
                    }
                }
                Kind::Blob(c, r2, level) => {
                    let (du, dv) = (u - c.0, v - c.1);
                    if du * du + dv * dv <= *r2 {
                        return *level;
                    }
                }
                Kind::Annulus(ring) => {
                    let r = ring.ellipse.normalised_radius(u, v);
                    if r >= ring.inner && r <= ring.outer {
                        return ring.level_at(u, v);
                    }
                }
                Kind::HalfPlane(n, d, level) => {
                    if n[0] * u + n[1] * v > *d {
                        return *level;
                    }
                }
                Kind::Scratch((a, b), hw2, factor, e) => {
                    if seg_dist2(*a, *b, u, v) <= *hw2 && !e.contains(u, v) {
                        return factor * surface;
                    }
                }
            }
        }
        surface
    }
}

fn in_triangle(t: &[(f64, f64); 3], u: f64, v: f64) -> bool {
    let cross = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) * (v - a.1) - (b.1 - a.1) * (u - a.0);
    let d1 = cross(t[0], t[1]);
    let d2 = cross(t[1], t[2]);
    let d3 = cross(t[2], t[0]);
    let neg = d1 < 0.0 || d2 < 0.0 || d3 < 0.0;
    let pos = d1 > 0.0 || d2 > 0.0 || d3 > 0.0;
    !(neg && pos)
}

fn seg_dist2(a: (f64, f64), b: (f64, f64), u: f64, v: f64) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((u - a.0) * dx + (v - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (px, py) = (a.0 + t * dx - u, a.1 + t * dy - v);
    px * px + py * py
}

/// Surface reflectance with milling grooves and random roughness (seeded texture stream).
struct Texture {
    level: f64,
    groove: Option<(f64, f64, f64, f64)>,
    /// Amplitude, wavenumber, sine and cosine of the direction.
    weave: Option<(f64, f64, f64, f64)>,
    waves: Vec<(f64, f64, f64, f64)>,
    /// Per wave: sin(ku u) and cos(ku u) for u = 0..width.
    tables: Vec<(Vec<f64>, Vec<f64>)>,
}

impl Texture {
    const WAVES: usize = 6;

    fn new(img: &ImagingConfig, seed: u64) -> Self {
        let t = &img.texture;
        let mut rng = streams::rng(seed, streams::TEXTURE);
        let groove = (t.groove_amplitude > 0.0).then(|| {
            let k = TAU / t.groove_period_px;
            let (s, c) = t.groove_angle.0.sin_cos();
            (t.groove_amplitude, k * c, k * s, rng.random::<f64>() * TAU)
        });
        let mut waves = Vec::new();
        if t.roughness_amplitude > 0.0 {
            // K unit sinusoids have RMS sqrt(K/2); scale to the requested RMS.
            let amp = t.roughness_amplitude / (Self::WAVES as f64 / 2.0).sqrt();
            for _ in 0..Self::WAVES {
                let lambda = t.roughness_scale_px * (0.6 + rng.random::<f64>());
                let dir = rng.random::<f64>() * TAU;
                let k = TAU / lambda;
                waves.push((amp, k * dir.cos(), k * dir.sin(), rng.random::<f64>() * TAU));
            }
        }
        let weave = (t.weave_amplitude > 0.0).then(|| {
            let (s, c) = t.weave_angle.0.sin_cos();
            (t.weave_amplitude, PI / t.weave_period_px, s, c)
        });
        let mut t = Self {
            level: img.surface_level,
            groove,
            weave,
            waves,
            tables: Vec::new(),
        };
        let tables = t
            .all_waves()
            .map(|(_, ku, _, _)| {
                let su = (0..img.width).map(|i| (ku * i as f64).sin()).collect();
                let cu = (0..img.width).map(|i| (ku * i as f64).cos()).collect();
                (su, cu)
            })
            .collect();
        t.tables = tables;
        t
    }

    /// Fills `out[i]` with the surface reflectance at pixel (i, v). Each plane wave
    /// `sin(ku u + kv v + ph)` is split as `sin(ku u) cos(kv v + ph) + cos(ku u) sin(kv v + ph)`
    /// with the u-factors tabulated once, so a row costs two multiply-adds per wave.
    fn fill_row(&self, v: f64, out: &mut [f64]) {
        out.fill(1.0);
        for (wave, (su, cu)) in self.all_waves().zip(&self.tables) {
            let (a, _, kv, ph) = wave;
            let (sv, cv) = (kv * v + ph).sin_cos();
            let (acv, asv) = (a * cv, a * sv);
            for ((o, &s), &c) in out.iter_mut().zip(su).zip(cu) {
                *o += acv * s + asv * c;
            }
        }
        if let Some((amp, k, s, c)) = self.weave {
            // Plain weave: tows of width pi / k along x' (warp) and y' (weft) alternate over
            // and under, each with fibre striations along it (period 3 px).
            let kf = TAU / 3.0;
            for (i, o) in out.iter_mut().enumerate() {
                let u = i as f64;
                let (x, y) = (c * u + s * v, -s * u + c * v);
                let over = (4.0 * (k * x).sin() * (k * y).sin()).tanh();
                let fibres = if over > 0.0 {
                    (kf * y).sin()
                } else {
                    (kf * x).sin()
                };
                *o += amp * (0.5 * over + 0.3 * fibres * over.abs());
            }
        }
        for o in out.iter_mut() {
            *o = (self.level * *o).max(0.0);
        }
    }

    fn all_waves(&self) -> impl Iterator<Item = (f64, f64, f64, f64)> + '_ {
        self.groove
            .iter()
            .copied()
            .chain(self.waves.iter().copied())
    }
}

//= spec/sim.md#imaging
//# The optics blur MUST be a normalised, symmetric Gaussian, so it moves neither edges nor
//# centres.
/// Separable Gaussian blur with a sampled, normalised kernel of radius ceil(4 sigma) and
/// clamp-to-edge borders. The kernel is symmetric, so it moves no edge or centre.
/// Written as whole-row multiply-adds so that it is fast even in unoptimised test builds.
fn gaussian_blur(buf: &mut [f64], w: usize, h: usize, sigma: f64) {
    let r = (4.0 * sigma).ceil() as usize;
    let mut k: Vec<f64> = (0..=2 * r)
        .map(|x| {
            let d = x as f64 - r as f64;
            (-d * d / (2.0 * sigma * sigma)).exp()
        })
        .collect();
    let s: f64 = k.iter().sum();
    k.iter_mut().for_each(|x| *x /= s);
    // Horizontal pass: pad each row by r clamped samples, then out += k[t] * padded[t..].
    let mut padded = vec![0.0; w + 2 * r];
    let mut out = vec![0.0; w];
    for j in 0..h {
        let row = &mut buf[j * w..(j + 1) * w];
        padded[..r].fill(row[0]);
        padded[r..r + w].copy_from_slice(row);
        padded[r + w..].fill(row[w - 1]);
        out.fill(0.0);
        for (t, &kv) in k.iter().enumerate() {
            for (o, &p) in out.iter_mut().zip(&padded[t..t + w]) {
                *o += kv * p;
            }
        }
        row.copy_from_slice(&out);
    }
    // Vertical pass, row by row: out_row(j) = sum_t k[t] * row(clamp(j + t - r)).
    let src = buf.to_vec();
    for j in 0..h {
        out.fill(0.0);
        for (t, &kv) in k.iter().enumerate() {
            let jj = (j + t).saturating_sub(r).min(h - 1);
            for (o, &p) in out.iter_mut().zip(&src[jj * w..(jj + 1) * w]) {
                *o += kv * p;
            }
        }
        buf[j * w..(j + 1) * w].copy_from_slice(&out);
    }
}
