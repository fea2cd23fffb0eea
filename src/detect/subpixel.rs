//! Beyond the paper: sub-pixel edge points along the ellipse normals
//! (spec/detector.md, "Sub-pixel refinement", which this module implements).
//!
//! From an ellipse close to the edge (the snake's fit, or the previous pass's), sample the
//! grey-level profile along the outward normals at `round(perimeter / spacing)` equal steps of
//! eccentric anomaly (at least 16), over `[-search, +search]` px with bilinear interpolation
//! every 0.5 px, signed so that the expected polarity (inside to outside) rises ([`polarity`]);
//! a normal whose profile leaves the image gives no point. Per normal:
//!
//! 1. the centroid of the positive part of the derivative (central differences) within
//!    `+-window` px of the derivative's maximum, recentred once, *places* the edge;
//! 2. the inner and outer levels are the means of the profile over the 2 px outwards from
//!    either end of the window around the (rounded) centroid;
//! 3. the *edge point* is where the profile crosses the mid-level, by linear interpolation
//!    between samples, the crossing nearest the centroid and within `+-window` of it (none:
//!    no point). The mid-level is the mean of the inner and outer levels averaged over the
//!    normal and the [`LEVEL_SMOOTHING`] measured normals on either side (cyclically).
//!
//! Normals whose derivative maximum is below a third of the median over the measured normals
//! (dust covering the edge, shadow) give no point, but their levels enter their neighbours'
//! mid-levels. For a step under a symmetric blur the mid-level crossing is the step itself;
//! the derivative centroid alone is biased when the window truncates the derivative or the
//! blur is not symmetric, and surface texture next to the edge shifts a single normal's
//! mid-level, hence the averaging along the contour.
//!
//! The edge points then go to the robust geometric fit ([`super::geometric`]), which rejects
//! burrs and dust as outliers. The pipeline (`refine_subpixel` in [`super`]) runs
//! `subpixel_passes` passes, each along the normals of the previous fit: the passes before the
//! last on every second normal, the passes after the first over
//! `+-min(search, window + 1.5)` px.

use super::ellipse::Ellipse;
use crate::image::GreyImage;

/// Options of the sub-pixel stage.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SubpixelParams {
    /// Distance between normals along the ellipse (px).
    pub spacing_px: f64,
    /// Half-length of each normal profile (px).
    pub search_px: f64,
    /// Half-width of the centroid window (px).
    pub window_px: f64,
}

/// Sample step along a normal (px).
const STEP: f64 = 0.5;

/// Bilinear interpolation; `None` outside the image (also the ring scan of `rings`).
#[inline(always)]
pub(crate) fn bilinear(img: &GreyImage, u: f64, v: f64) -> Option<f64> {
    let (w, h) = (img.width(), img.height());
    if !(u >= 0.0 && v >= 0.0 && u <= (w - 1) as f64 && v <= (h - 1) as f64) {
        return None;
    }
    let (u0, v0) = (u.floor() as usize, v.floor() as usize);
    let (u1, v1) = ((u0 + 1).min(w - 1), (v0 + 1).min(h - 1));
    let (fu, fv) = (u - u0 as f64, v - v0 as f64);
    let p = img.pixels();
    let at = |x: usize, y: usize| f64::from(p[y * w + x]);
    Some(
        (1.0 - fv) * ((1.0 - fu) * at(u0, v0) + fu * at(u1, v0))
            + fv * ((1.0 - fu) * at(u0, v1) + fu * at(u1, v1)),
    )
}

/// Points and outward unit normals of an ellipse at eccentric anomalies given by their
/// cosine and sine: the rotation is computed once, not per point as in
/// [`Ellipse::point_at`] and [`Ellipse::normal_at`] (same formulas).
struct Frame {
    cu: f64,
    cv: f64,
    a: f64,
    b: f64,
    s: f64,
    c: f64,
}

impl Frame {
    fn new(e: &Ellipse) -> Self {
        let (s, c) = e.angle.sin_cos();
        Self {
            cu: e.cu,
            cv: e.cv,
            a: e.a,
            b: e.b,
            s,
            c,
        }
    }

    /// Point and outward unit normal at the anomaly with cosine `ct` and sine `st`.
    #[inline(always)]
    fn at(&self, ct: f64, st: f64) -> ([f64; 2], [f64; 2]) {
        let (s, c) = (self.s, self.c);
        let (x, y) = (self.a * ct, self.b * st);
        let p = [self.cu + c * x - s * y, self.cv + s * x + c * y];
        let (nx, ny) = (ct / self.a, st / self.b);
        let r = 1.0 / (nx * nx + ny * ny).sqrt();
        let (nx, ny) = (nx * r, ny * r);
        (p, [c * nx - s * ny, s * nx + c * ny])
    }
}

/// `(cos t_k, sin t_k)` for `t_k = k 2 pi / n`, by rotation (re-seeded every 64 steps, so
/// the drift stays near machine precision) instead of two trigonometric calls per normal.
struct Anomalies {
    n: usize,
    k: usize,
    ct: f64,
    st: f64,
    dc: f64,
    ds: f64,
}

impl Anomalies {
    fn new(n: usize) -> Self {
        let (ds, dc) = (std::f64::consts::TAU / n as f64).sin_cos();
        Self {
            n,
            k: 0,
            ct: 1.0,
            st: 0.0,
            dc,
            ds,
        }
    }
}

impl Iterator for Anomalies {
    type Item = (f64, f64);

    #[inline(always)]
    fn next(&mut self) -> Option<(f64, f64)> {
        if self.k >= self.n {
            return None;
        }
        if self.k.is_multiple_of(64) {
            let t = self.k as f64 * std::f64::consts::TAU / self.n as f64;
            (self.st, self.ct) = t.sin_cos();
        }
        let out = (self.ct, self.st);
        (self.ct, self.st) = (
            self.ct * self.dc - self.st * self.ds,
            self.st * self.dc + self.ct * self.ds,
        );
        self.k += 1;
        Some(out)
    }
}

/// The sign of `outside - inside` grey levels around the ellipse (+1 for a dark hole on a
/// bright surface), from profiles at +-search px.
#[inline(always)]
pub fn polarity(img: &GreyImage, e: &Ellipse, search_px: f64) -> f64 {
    let frame = Frame::new(e);
    let mut diff = 0.0;
    for (ct, st) in Anomalies::new(64) {
        let (p, q) = frame.at(ct, st);
        let inside = bilinear(img, p[0] - search_px * q[0], p[1] - search_px * q[1]);
        let outside = bilinear(img, p[0] + search_px * q[0], p[1] + search_px * q[1]);
        if let (Some(i), Some(o)) = (inside, outside) {
            diff += o - i;
        }
    }
    if diff >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Half-width (normals) of the running mean of the flank levels along the contour.
pub const LEVEL_SMOOTHING: usize = 8;

/// Normals measured together, one per lane: the per-normal arithmetic (sampling,
/// derivative, peak, centroid, levels, crossing) runs on `[f64; LANES]` arrays, which
/// vectorise across the normals (four f64 per AVX2 vector), where along one normal it
/// is short, serial (the centroid's running sums) and branchy (windows that differ per
/// normal). Windows become per-lane masks over the samples that any lane's window holds;
/// the masked-out samples add exact zeros, so the sums are the same as over the windows
/// alone. 16 lanes (four AVX2 vectors per operation) measured fastest: the stage took
/// 0.100, 0.097, 0.081 and 0.084 ms (min) with 4, 8, 16 and 32 lanes.
const LANES: usize = 16;

/// One value per normal of a group.
type Lanes = [f64; LANES];

/// `f(l)` for each lane `l`.
#[inline(always)]
fn lanes(f: impl FnMut(usize) -> f64) -> Lanes {
    std::array::from_fn(f)
}

/// 1 or 0: a mask weight. Masking by a product rather than a branch or a select of a
/// load keeps the masked loops vectorised; for the finite samples the product is the
/// sample or an exact zero.
#[inline(always)]
fn unit(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// The indices `0 <= j < len` with `lo[l] <= j <= hi[l]` for some lane `l` (perhaps a
/// few more): outside them every lane's mask is zero, so the masked sums may skip them
/// (their leading terms are exact zeros added to zero). NaN bounds count as none.
#[inline(always)]
fn any_lane(lo: &Lanes, hi: &Lanes, len: usize) -> std::ops::Range<usize> {
    let a = lo.iter().fold(f64::INFINITY, |a, &x| a.min(x));
    let b = hi.iter().fold(f64::NEG_INFINITY, |b, &x| b.max(x));
    // Saturating conversions: floor(a) and floor(b) + 1, within 0..=len.
    let end = if b >= 0.0 {
        (b as usize + 1).min(len)
    } else {
        0
    };
    let start = if a >= 0.0 { (a as usize).min(end) } else { 0 };
    start..end
}

/// A group of `LANES` consecutive normals and their first-phase measurements.
struct Group {
    /// Points on the ellipse and outward unit normals (components).
    cu: Lanes,
    cv: Lanes,
    qu: Lanes,
    qv: Lanes,
    /// Whether the lane holds a measured normal: not padding (the last group), profile
    /// inside the image, derivative peak and centroid windows and flanks valid.
    ok: [bool; LANES],
    /// Approximate edge (sample index): centroid of the derivative around its peak.
    centre: Lanes,
    /// Inner and outer levels (signed profile) from the flanks.
    lin: Lanes,
    lout: Lanes,
    /// Peak of the signed derivative.
    peak: Lanes,
}

/// Per-sample buffers of a group, one entry per profile sample.
struct Scratch {
    /// Offsets along the normal of the samples, `(j - m) STEP` px.
    t: Vec<f64>,
    idx: Vec<[usize; LANES]>,
    fu: Vec<Lanes>,
    fv: Vec<Lanes>,
    /// The four pixels of the bilinear cells, as from [`cell`].
    cells: Vec<[[i32; LANES]; 4]>,
    /// Positive part of the derivative.
    deriv: Vec<Lanes>,
}

impl Scratch {
    fn new(len: usize, m: isize) -> Self {
        Self {
            t: (0..len).map(|j| (j as isize - m) as f64 * STEP).collect(),
            idx: vec![[0; LANES]; len],
            fu: vec![[0.0; LANES]; len],
            fv: vec![[0.0; LANES]; len],
            cells: vec![[[0; LANES]; 4]; len],
            deriv: vec![[0.0; LANES]; len],
        }
    }
}

/// 2^52: adding it to a float in `[0, 2^51)` rounds it to an integer held in the low
/// mantissa bits.
const MAGIC: f64 = 4_503_599_627_370_496.0;

/// `(x.floor(), x.floor() as u64)` for `0 <= x < 2^51`, in float and bit operations only
/// (they vectorise, unlike the saturating float to integer conversions).
#[inline(always)]
fn floor_magic(x: f64) -> (f64, u64) {
    let r = x + MAGIC;
    let rf = r - MAGIC;
    let down = rf > x;
    let n = (r.to_bits() & ((1 << 52) - 1)) - u64::from(down);
    (if down { rf - 1.0 } else { rf }, n)
}

/// The four pixels of the bilinear cell whose top-left pixel has index `i`, as
/// `[p00, p10, p01, p11]` (`p10` to the right, `p01` below).
#[inline(always)]
fn cell(p: &[u16], w: usize, i: usize) -> [i32; 4] {
    // One bounds check per row pair.
    let (r0, r1) = (&p[i..i + 2], &p[i + w..i + w + 2]);
    [r0[0], r0[1], r1[0], r1[1]].map(i32::from)
}

/// The signed profiles of a group whose samples are all strictly inside the image (see
/// [`sample_group`]): the same arithmetic as [`bilinear`] per sample, in three passes so
/// that the coordinate and interpolation arithmetic vectorises (the pixel reads between
/// them cannot).
#[inline(always)]
fn sample_inside(img: &GreyImage, g: &Group, sign: f64, prof: &mut [Lanes], s: &mut Scratch) {
    let len = prof.len();
    let (idx, fu, fv) = (&mut s.idx[..len], &mut s.fu[..len], &mut s.fv[..len]);
    let cells = &mut s.cells[..len];
    let w = img.width();
    let wf = w as f64;
    for (((&t, idx), fu), fv) in s.t[..len].iter().zip(&mut *idx).zip(&mut *fu).zip(&mut *fv) {
        for l in 0..LANES {
            let (u, v) = (g.cu[l] + t * g.qu[l], g.cv[l] + t * g.qv[l]);
            // 0 <= u < w - 1 and 0 <= v < h - 1, and w h < 2^51 (caller).
            let (u0, _) = floor_magic(u);
            let (v0, _) = floor_magic(v);
            fu[l] = u - u0;
            fv[l] = v - v0;
            // Exact: an integer below w h.
            idx[l] = floor_magic(v0 * wf + u0).1 as usize;
        }
    }
    let p = img.pixels();
    for (idx, cells) in idx.iter().zip(&mut *cells) {
        for l in 0..LANES {
            let c = cell(p, w, idx[l]);
            for k in 0..4 {
                cells[k][l] = c[k];
            }
        }
    }
    for (((pj, fu), fv), c) in prof.iter_mut().zip(&*fu).zip(&*fv).zip(&*cells) {
        for l in 0..LANES {
            let (fu, fv) = (fu[l], fv[l]);
            let at = |k: usize| f64::from(c[k][l]);
            pj[l] = sign
                * ((1.0 - fv) * ((1.0 - fu) * at(0) + fu * at(1))
                    + fv * ((1.0 - fu) * at(2) + fu * at(3)));
        }
    }
}

/// Samples the signed profiles of a group into `prof` (`prof.len()` samples from
/// `-m STEP`); per lane, `false` when a sample falls outside the image.
///
/// A whole profile is inside when both ends are (the sample coordinates are monotone in
/// the offset, also in floating point); when all are, the samples need no clamping.
#[inline(always)]
fn sample_group(
    img: &GreyImage,
    g: &Group,
    m: isize,
    sign: f64,
    prof: &mut [Lanes],
    scratch: &mut Scratch,
) -> [bool; LANES] {
    let (w, h) = (img.width(), img.height());
    let smax = m as f64 * STEP;
    let (wl, hl) = ((w - 1) as f64, (h - 1) as f64);
    let strictly_inside = |u: f64, v: f64| u >= 0.0 && v >= 0.0 && u < wl && v < hl;
    let inside: [bool; LANES] = std::array::from_fn(|l| {
        let (ua, va) = (g.cu[l] - smax * g.qu[l], g.cv[l] - smax * g.qv[l]);
        let (ub, vb) = (g.cu[l] + smax * g.qu[l], g.cv[l] + smax * g.qv[l]);
        strictly_inside(ua, va) && strictly_inside(ub, vb)
    });
    // For [`floor_magic`] on coordinates and pixel indices (any real image).
    let small = w * h < 1 << 51;
    if small && inside.iter().all(|&i| i) {
        sample_inside(img, g, sign, prof, scratch);
        return [true; LANES];
    }
    // Touching the last row or column, or outside: the clamped, checked interpolation,
    // one normal at a time.
    let mut ok = [true; LANES];
    for (l, ok) in ok.iter_mut().enumerate() {
        for (j, x) in prof.iter_mut().enumerate() {
            let s = (j as isize - m) as f64 * STEP;
            match bilinear(img, g.cu[l] + s * g.qu[l], g.cv[l] + s * g.qv[l]) {
                Some(v) => x[l] = sign * v,
                None => {
                    *ok = false;
                    break;
                }
            }
        }
        if !*ok {
            // Finite values in the unused lane.
            prof.iter_mut().for_each(|x| x[l] = 0.0);
        }
    }
    ok
}

/// Phase 1 on the sampled profiles of a group: derivative peak, centroid, levels (see
/// [`edge_points`]). Sets `g.ok`, `g.centre`, `g.lin`, `g.lout` and `g.peak`.
#[inline(always)]
fn measure_group(g: &mut Group, prof: &[Lanes], deriv: &mut [Lanes], half_w: f64, hw: f64) {
    let len = prof.len();
    let deriv = &mut deriv[..len];
    // Central differences (the step is 0.5 px, so 2 STEP = 1), their positive part (only
    // it is used, by the centroid) and their maximum, at the last of equal maxima as
    // `Iterator::max_by` would give: the last index where the derivative reaches the
    // running maximum.
    let (mut dmax, mut jmax) = ([0.0; LANES], [0.0; LANES]);
    deriv[0] = [0.0; LANES];
    deriv[len - 1] = [0.0; LANES];
    for (j, (dj, pw)) in deriv[1..len - 1]
        .iter_mut()
        .zip(prof.windows(3))
        .enumerate()
    {
        let jf = (j + 1) as f64;
        let (a, b) = (&pw[0], &pw[2]);
        for l in 0..LANES {
            let d = (b[l] - a[l]) / (2.0 * STEP);
            let ge = d >= dmax[l];
            dmax[l] = if ge { d } else { dmax[l] };
            jmax[l] = if ge { jf } else { jmax[l] };
            dj[l] = if d > 0.0 { d } else { 0.0 };
        }
    }
    // Centroid of the positive derivative within +-half_w of the peak, twice; sample j is
    // in the window [ceil(centre - half_w), floor(centre + half_w)] exactly when
    // centre - half_w <= j <= centre + half_w.
    let mut centre = jmax;
    let mut ok: [bool; LANES] = std::array::from_fn(|l| g.ok[l] && dmax[l] > 0.0);
    for _ in 0..2 {
        let (lo, hi) = (lanes(|l| centre[l] - half_w), lanes(|l| centre[l] + half_w));
        let (mut sw, mut sj) = ([0.0; LANES], [0.0; LANES]);
        for j in any_lane(&lo, &hi, len) {
            let (dj, jf) = (&deriv[j], j as f64);
            for l in 0..LANES {
                let d = dj[l] * unit(jf >= lo[l] && jf <= hi[l]);
                sw[l] += d;
                sj[l] += d * jf;
            }
        }
        for l in 0..LANES {
            ok[l] &= sw[l] > 0.0;
            centre[l] = sj[l] / sw[l];
        }
    }
    // The levels: means over the flanks [a0, a1] and [b0, b1] beyond the window around
    // the rounded centroid (half away from zero; centre >= 0 in the lanes that count).
    let flank = 2.0 / STEP;
    let last = (len - 1) as f64;
    let jc = lanes(|l| {
        let (f, _) = floor_magic(centre[l]);
        if centre[l] - f >= 0.5 {
            f + 1.0
        } else {
            f
        }
    });
    let a0 = lanes(|l| (jc[l] - hw - flank).max(0.0));
    let a1 = lanes(|l| (jc[l] - hw).max(0.0));
    let b0 = lanes(|l| (jc[l] + hw).min(last));
    let b1 = lanes(|l| (jc[l] + hw + flank).min(last));
    let (mut sa, mut sb) = ([0.0; LANES], [0.0; LANES]);
    for (j, pj) in prof.iter().enumerate() {
        let jf = j as f64;
        for l in 0..LANES {
            sa[l] += pj[l] * unit(jf >= a0[l] && jf <= a1[l]);
            sb[l] += pj[l] * unit(jf >= b0[l] && jf <= b1[l]);
        }
    }
    for l in 0..LANES {
        ok[l] &= a1[l] > a0[l] && b1[l] > b0[l];
    }
    g.ok = ok;
    g.centre = centre;
    g.lin = lanes(|l| sa[l] / (a1[l] - a0[l] + 1.0));
    g.lout = lanes(|l| sb[l] / (b1[l] - b0[l] + 1.0));
    g.peak = dmax;
}

//= spec/detector.md#sub-pixel-refinement
//# The edge point of a normal MUST be the crossing of its profile with its mid-level, by linear
//# interpolation between samples, nearest to the centroid of the positive part of the profile's
//# derivative (central differences) within `+-subpixel_window_px` of the derivative's maximum,
//# recentred once; a normal with no crossing within `+-subpixel_window_px` of the centroid MUST
//# give no point.
/// Phase 2 on a group: the crossing of `half` (per lane; NaN for none) nearest to the
/// centroid, as a sample index, or NaN when there is none within `+-half_w` of it.
#[inline(always)]
fn crossings(g: &Group, prof: &[Lanes], half: &Lanes, half_w: f64) -> Lanes {
    // Only a crossing within +-half_w of the centroid is kept, and the nearest crossing
    // is within it when any is: the segments [k, k + 1) with
    // floor(centre - half_w) <= k <= floor(centre + half_w) suffice, that is
    // centre - half_w < k + 1 and k <= centre + half_w.
    let lo = lanes(|l| g.centre[l] - half_w);
    let hi = lanes(|l| g.centre[l] + half_w);
    let (mut best, mut dist) = ([f64::NAN; LANES], [f64::INFINITY; LANES]);
    // k > lo - 1 and k <= hi, for k < len - 1.
    for k in any_lane(&lanes(|l| lo[l] - 1.0), &hi, prof.len() - 1) {
        let kf = k as f64;
        let (p0, p1) = (&prof[k], &prof[k + 1]);
        for l in 0..LANES {
            let x = kf + (half[l] - p0[l]) / (p1[l] - p0[l]);
            let dx = (x - g.centre[l]).abs();
            let take = (kf + 1.0 > lo[l])
                & (kf <= hi[l])
                & (p0[l] <= half[l])
                & (half[l] < p1[l])
                & (dx < dist[l]);
            best[l] = if take { x } else { best[l] };
            dist[l] = if take { dx } else { dist[l] };
        }
    }
    lanes(|l| if dist[l] <= half_w { best[l] } else { f64::NAN })
}

/// Sub-pixel edge points along the normals of `e`.
///
/// Phase 1, per normal: signed profile, derivative peak, centroid of the positive derivative
/// within `+-window` (recentred once), and the two grey levels as means over 2 px flanks
/// beyond the window. Phase 2: the levels are averaged over `+-LEVEL_SMOOTHING` neighbouring
/// normals (surface texture next to the edge otherwise shifts the local mid-level), and the
/// edge is where the profile crosses the mid-level, by linear interpolation, nearest to the
/// centroid.
pub fn edge_points(img: &GreyImage, e: &Ellipse, p: &SubpixelParams) -> Vec<[f64; 2]> {
    super::avx2::with_avx2(
        #[inline(always)]
        || edge_points_impl(img, e, p),
    )
}

#[inline(always)]
fn edge_points_impl(img: &GreyImage, e: &Ellipse, p: &SubpixelParams) -> Vec<[f64; 2]> {
    //= spec/detector.md#sub-pixel-refinement
    //# A pass with normal spacing s MUST sample `round(P / s)` normals (at least 16; P the
    //# ellipse's perimeter) at equal steps of eccentric anomaly, each profile by bilinear
    //# interpolation at 0.5 px steps from `-subpixel_search_px` to `+subpixel_search_px` (to the
    //# nearest step) along the outward normal, signed so that the grey level rises from inside to
    //# outside; a normal whose profile leaves the image MUST give no point.
    let sign = polarity(img, e, p.search_px);
    let n = ((e.perimeter() / p.spacing_px).round() as usize).max(16);
    let m = (p.search_px / STEP).round() as isize;
    let len = (2 * m + 1) as usize;
    let half_w = p.window_px / STEP;
    let hw = half_w.round();
    let frame = Frame::new(e);
    // Phase 1, a group of LANES consecutive normals at a time (the last one padded with
    // copies of the last normal, marked not ok); the profiles of group `i` are rows
    // `i len..(i + 1) len`.
    let n_groups = n.div_ceil(LANES);
    let mut groups: Vec<Group> = Vec::with_capacity(n_groups);
    let mut profiles: Vec<Lanes> = vec![[0.0; LANES]; n_groups * len];
    let mut scratch = Scratch::new(len, m);
    let mut anomalies = Anomalies::new(n);
    for prof in profiles.chunks_exact_mut(len) {
        let mut g = Group {
            cu: [0.0; LANES],
            cv: [0.0; LANES],
            qu: [0.0; LANES],
            qv: [0.0; LANES],
            ok: [false; LANES],
            centre: [0.0; LANES],
            lin: [0.0; LANES],
            lout: [0.0; LANES],
            peak: [0.0; LANES],
        };
        for l in 0..LANES {
            if let Some((ct, st)) = anomalies.next() {
                let (c, q) = frame.at(ct, st);
                (g.cu[l], g.cv[l], g.qu[l], g.qv[l]) = (c[0], c[1], q[0], q[1]);
                g.ok[l] = true;
            } else {
                (g.cu[l], g.cv[l], g.qu[l], g.qv[l]) = (g.cu[0], g.cv[0], g.qu[0], g.qv[0]);
            }
        }
        let inside = sample_group(img, &g, m, sign, prof, &mut scratch);
        for (ok, inside) in g.ok.iter_mut().zip(inside) {
            *ok &= inside;
        }
        measure_group(&mut g, prof, &mut scratch.deriv, half_w, hw);
        groups.push(g);
    }
    // The measured normals, in order, as (group, lane).
    let measured: Vec<(usize, usize)> = groups
        .iter()
        .enumerate()
        .flat_map(|(i, g)| (0..LANES).filter(|&l| g.ok[l]).map(move |l| (i, l)))
        .collect();
    if measured.is_empty() {
        return Vec::new();
    }
    let mut peaks: Vec<f64> = measured.iter().map(|&(i, l)| groups[i].peak[l]).collect();
    let mid = peaks.len() / 2;
    let (_, med, _) = peaks.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    //= spec/detector.md#sub-pixel-refinement
    //# A normal whose derivative maximum is below a third of the median over the measured normals
    //# MUST give no point; its levels still enter its neighbours' mid-levels.
    let min_peak = *med / 3.0;
    //= spec/detector.md#sub-pixel-refinement
    //# The mid-level of a normal MUST be the mean of the inner and outer levels averaged over the
    //# normal and the `min(8, floor((N - 1) / 2))` measured normals on either side of it along the
    //# ellipse (cyclically; N the number of measured normals), a normal's inner and outer levels
    //# being the means of its profile over the 2 px outwards from either end of the window around
    //# its centroid.
    let nn = measured.len();
    let kk = LEVEL_SMOOTHING.min((nn - 1) / 2);
    let lin = |k: usize| {
        let (i, l) = measured[k];
        groups[i].lin[l]
    };
    let lout = |k: usize| {
        let (i, l) = measured[k];
        groups[i].lout[l]
    };
    // Phase 2: the mid-levels, from running sums of the levels (cyclic) over the
    // smoothing window, per lane (NaN: no point), then the crossings a group at a time.
    let mut halves = vec![[f64::NAN; LANES]; n_groups];
    let (mut sin, mut sout) = (0.0, 0.0);
    for i in 0..=2 * kk {
        let j = (i + nn - kk) % nn;
        sin += lin(j);
        sout += lout(j);
    }
    let wn = (2 * kk + 1) as f64;
    for (k, &(i, l)) in measured.iter().enumerate() {
        if k > 0 {
            let (add, drop) = ((k + kk) % nn, (k + nn - kk - 1) % nn);
            sin += lin(add) - lin(drop);
            sout += lout(add) - lout(drop);
        }
        if groups[i].peak[l] >= min_peak {
            halves[i][l] = 0.5 * (sin + sout) / wn;
        }
    }
    let mut out = Vec::with_capacity(nn);
    for ((g, prof), half) in groups.iter().zip(profiles.chunks_exact(len)).zip(&halves) {
        let x = crossings(g, prof, half, half_w);
        for (l, &x) in x.iter().enumerate() {
            if x.is_nan() {
                continue;
            }
            let s = (x - m as f64) * STEP;
            out.push([g.cu[l] + s * g.qu[l], g.cv[l] + s * g.qv[l]]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::BitDepth;

    /// Per-normal measurements of the first phase.
    struct Normal {
        /// Point on the ellipse and outward unit normal.
        c: [f64; 2],
        q: [f64; 2],
        /// Approximate edge (sample index): centroid of the derivative around its peak.
        centre: f64,
        /// Inner and outer levels (signed profile) from the flanks.
        lin: f64,
        lout: f64,
        /// Peak of the signed derivative.
        peak: f64,
        /// Offset of this normal's profile in the shared buffer.
        offset: usize,
    }

    // Float to integer roundings of non-negative indices without the libm calls that `floor`,
    // `ceil` and `round` are on baseline x86-64; through i64, whose conversions are single
    // instructions (usize ones are not).

    /// `x.floor().max(0)`.
    #[inline(always)]
    fn floor_pos(x: f64) -> usize {
        (x as i64).max(0) as usize
    }

    /// `x.ceil().max(0)`.
    #[inline(always)]
    fn ceil_pos(x: f64) -> usize {
        let t = (x as i64).max(0);
        (if (t as f64) < x { t + 1 } else { t }) as usize
    }

    /// `x.round()` (half away from zero) for `x >= 0`.
    #[inline(always)]
    fn round_pos(x: f64) -> usize {
        let t = (x as i64).max(0);
        (if x - t as f64 >= 0.5 { t + 1 } else { t }) as usize
    }

    /// The profile of one normal with the checked [`bilinear`] at every sample.
    fn reference_profile(
        img: &GreyImage,
        c: [f64; 2],
        q: [f64; 2],
        m: isize,
        sign: f64,
        prof: &mut [f64],
    ) -> bool {
        for (j, x) in prof.iter_mut().enumerate() {
            let s = (j as isize - m) as f64 * STEP;
            match bilinear(img, c[0] + s * q[0], c[1] + s * q[1]) {
                Some(g) => *x = sign * g,
                None => return false,
            }
        }
        true
    }

    /// The implementation before the vectorised sampling (and fused per-normal passes):
    /// the straightforward definition, for comparison.
    fn reference_edge_points(img: &GreyImage, e: &Ellipse, p: &SubpixelParams) -> Vec<[f64; 2]> {
        let sign = polarity(img, e, p.search_px);
        let n = ((e.perimeter() / p.spacing_px).round() as usize).max(16);
        let m = (p.search_px / STEP).round() as isize;
        let len = (2 * m + 1) as usize;
        let mut profiles: Vec<f64> = Vec::with_capacity(n * len);
        let mut deriv = vec![0f64; len];
        let mut normals: Vec<Normal> = Vec::with_capacity(n);
        let half_w = p.window_px / STEP;
        let flank = (2.0 / STEP) as isize;
        let hw = half_w.round() as isize;
        let frame = Frame::new(e);
        for (ct, st) in Anomalies::new(n) {
            let (c, q) = frame.at(ct, st);
            let offset = profiles.len();
            profiles.resize(offset + len, 0.0);
            if !reference_profile(img, c, q, m, sign, &mut profiles[offset..]) {
                profiles.truncate(offset);
                continue;
            }
            let prof = &profiles[offset..offset + len];
            // Central differences (the step is 0.5 px, so 2 STEP = 1) and their maximum (a
            // select, not a branch: the flanks' noise makes branches unpredictable), at the last
            // of equal maxima, as `Iterator::max_by` would give.
            let mut dmax = 0.0;
            deriv[0] = 0.0;
            deriv[len - 1] = 0.0;
            for j in 1..len - 1 {
                let d = (prof[j + 1] - prof[j - 1]) / (2.0 * STEP);
                deriv[j] = d;
                dmax = if d > dmax { d } else { dmax };
            }
            if !(dmax > 0.0) {
                profiles.truncate(offset);
                continue;
            }
            let jmax = deriv.iter().rposition(|&d| d == dmax).unwrap_or(0);
            let mut centre = jmax as f64;
            let mut ok = true;
            for _ in 0..2 {
                let lo = ceil_pos(centre - half_w);
                let hi = floor_pos(centre + half_w).min(len - 1);
                let (mut sw, mut sj) = (0.0, 0.0);
                let mut jf = lo as f64;
                for &d in deriv.iter().take(hi + 1).skip(lo) {
                    // The positive part (an exact zero otherwise), as stored.
                    let d = if d > 0.0 { d } else { 0.0 };
                    sw += d;
                    sj += d * jf;
                    jf += 1.0;
                }
                if sw <= 0.0 {
                    ok = false;
                    break;
                }
                centre = sj / sw;
            }
            if !ok {
                profiles.truncate(offset);
                continue;
            }
            let jc = round_pos(centre) as isize;
            let (a0, a1) = ((jc - hw - flank).max(0), (jc - hw).max(0));
            let (b0, b1) = (
                (jc + hw).min(len as isize - 1),
                (jc + hw + flank).min(len as isize - 1),
            );
            if a1 <= a0 || b1 <= b0 {
                profiles.truncate(offset);
                continue;
            }
            let mean = |x0: isize, x1: isize| {
                prof[x0 as usize..=x1 as usize].iter().sum::<f64>() / (x1 - x0 + 1) as f64
            };
            normals.push(Normal {
                c,
                q,
                centre,
                lin: mean(a0, a1),
                lout: mean(b0, b1),
                peak: dmax,
                offset,
            });
        }
        if normals.is_empty() {
            return Vec::new();
        }
        let mut peaks: Vec<f64> = normals.iter().map(|f| f.peak).collect();
        let mid = peaks.len() / 2;
        let (_, med, _) = peaks.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
        let min_peak = *med / 3.0;
        let nn = normals.len();
        let kk = LEVEL_SMOOTHING.min((nn - 1) / 2);
        // Running sums of the levels (cyclic) for the smoothing window.
        let mut out = Vec::with_capacity(nn);
        let (mut sin, mut sout) = (0.0, 0.0);
        for i in 0..=2 * kk {
            let j = (i + nn - kk) % nn;
            sin += normals[j].lin;
            sout += normals[j].lout;
        }
        let wn = (2 * kk + 1) as f64;
        for i in 0..nn {
            if i > 0 {
                let (add, drop) = ((i + kk) % nn, (i + nn - kk - 1) % nn);
                sin += normals[add].lin - normals[drop].lin;
                sout += normals[add].lout - normals[drop].lout;
            }
            let nrm = &normals[i];
            if nrm.peak < min_peak {
                continue;
            }
            let half = 0.5 * (sin + sout) / wn;
            let prof = &profiles[nrm.offset..nrm.offset + len];
            // Only a crossing within +-half_w of the centroid is kept, and the nearest crossing
            // is within it when any is: the segments [k, k + 1) that can hold one suffice.
            let k0 = floor_pos(nrm.centre - half_w);
            let k1 = floor_pos(nrm.centre + half_w).min(len - 2);
            let mut best: Option<f64> = None;
            for k in k0..=k1 {
                let (p0, p1) = (prof[k], prof[k + 1]);
                if p0 <= half && half < p1 {
                    let x = k as f64 + (half - p0) / (p1 - p0);
                    if best.is_none_or(|b| (x - nrm.centre).abs() < (b - nrm.centre).abs()) {
                        best = Some(x);
                    }
                }
            }
            let Some(x) = best else {
                continue;
            };
            if (x - nrm.centre).abs() > half_w {
                continue;
            }
            let s = (x - m as f64) * STEP;
            out.push([nrm.c[0] + s * nrm.q[0], nrm.c[1] + s * nrm.q[1]]);
        }
        out
    }

    #[test]
    fn floor_magic_is_floor() {
        let mut xs = vec![
            0.0,
            0.5,
            1.0,
            1.5,
            2.5,
            3.0 - 1e-12,
            1e6 + 0.5,
            2f64.powi(50) + 1.0,
        ];
        let mut x = 0.123_f64;
        for _ in 0..10_000 {
            x = (x * 1.618_033 + 0.377).fract();
            xs.push(x * 5000.0);
            xs.push((x * 5000.0).floor());
            xs.push((x * 5000.0).floor() - f64::EPSILON * 4096.0);
        }
        for x in xs.into_iter().filter(|&x| x >= 0.0) {
            let (f, n) = floor_magic(x);
            assert_eq!(f, x.floor(), "{x}");
            assert_eq!(n, x.floor() as u64, "{x}");
        }
    }

    /// Blurred dark disc on a textured bright surface, with noise (deterministic).
    fn scene(w: usize, h: usize, depth: BitDepth, e: &Ellipse, seed: u64) -> GreyImage {
        let full = if depth == BitDepth::Eight {
            255.0
        } else {
            65535.0
        };
        let mut r = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let data: Vec<u16> = (0..w * h)
            .map(|i| {
                r ^= r << 13;
                r ^= r >> 7;
                r ^= r << 17;
                let noise = (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                let (du, dv) = (u - e.cu, v - e.cv);
                let (s, c) = e.angle.sin_cos();
                let (x, y) = ((c * du + s * dv) / e.a, (-s * du + c * dv) / e.b);
                let d = ((x * x + y * y).sqrt() - 1.0) * e.a.min(e.b);
                let t = (d / 1.5).tanh() * 0.5 + 0.5;
                let tex = 0.05 * (u * 0.31).sin() * (v * 0.17).cos();
                let g = full * (0.15 + 0.7 * t + tex + 0.08 * noise);
                g.round().clamp(0.0, full) as u16
            })
            .collect();
        GreyImage::new(w, h, depth, data).unwrap()
    }

    #[test]
    fn edge_points_equal_the_straightforward_definition() {
        let mut cases = 0;
        for (k, depth) in [BitDepth::Eight, BitDepth::Sixteen].into_iter().enumerate() {
            for (i, &(cu, cv, a, b, angle)) in [
                (80.3, 70.7, 40.2, 33.9, 0.3),
                (60.0, 60.0, 25.0, 25.0, 0.0),
                (150.5, 90.25, 60.0, 45.0, -1.1),
                // Normals crossing the image borders (the checked path).
                (30.0, 40.0, 35.0, 28.0, 0.7),
                (190.0, 130.0, 30.0, 20.0, 2.0),
            ]
            .iter()
            .enumerate()
            {
                let e = Ellipse::new(cu, cv, a, b, angle).unwrap();
                let img = scene(211, 157, depth, &e, (10 * k + i) as u64);
                for (spacing_px, search_px, window_px) in [
                    (1.0, 5.0, 3.0),
                    (2.0, 4.0, 2.0),
                    (0.7, 6.0, 3.5),
                    (1.3, 3.0, 1.0),
                ] {
                    let p = SubpixelParams {
                        spacing_px,
                        search_px,
                        window_px,
                    };
                    // Also from a guess off the edge and a dark-on-bright inversion.
                    for de in [0.0, 1.7] {
                        let g = Ellipse::new(cu + de, cv - de, a + de, b, angle).unwrap();
                        let fast = edge_points(&img, &g, &p);
                        let slow = reference_edge_points(&img, &g, &p);
                        assert_eq!(fast.len(), slow.len());
                        for (x, y) in fast.iter().zip(&slow) {
                            assert!(
                                (x[0] - y[0]).abs() <= 1e-9 && (x[1] - y[1]).abs() <= 1e-9,
                                "{x:?} {y:?}"
                            );
                        }
                        cases += usize::from(!slow.is_empty());
                    }
                }
            }
        }
        assert!(cases > 60, "{cases}");
    }

    //= spec/detector.md#run-time-dispatch
    //= type=test
    //# The AVX2 copies of the downsampling, the reference level, the saliency map, the sub-pixel edge
    //# points and the robust fit MUST give the results of the baseline copies: the same block means,
    //# level and map, and edge points and ellipses within 1e-9 px.
    #[test]
    fn edge_points_are_those_of_the_baseline_build() {
        let mut cases = 0;
        for (k, depth) in [BitDepth::Eight, BitDepth::Sixteen].into_iter().enumerate() {
            for (i, &(cu, cv, a, b, angle)) in [
                (80.3, 70.7, 40.2, 33.9, 0.3),
                (150.5, 90.25, 60.0, 45.0, -1.1),
                (30.0, 40.0, 35.0, 28.0, 0.7),
            ]
            .iter()
            .enumerate()
            {
                let e = Ellipse::new(cu, cv, a, b, angle).unwrap();
                let img = scene(211, 157, depth, &e, (10 * k + i) as u64);
                let g = Ellipse::new(cu + 0.8, cv - 0.6, a + 0.5, b, angle).unwrap();
                let p = SubpixelParams {
                    spacing_px: 1.0,
                    search_px: 5.0,
                    window_px: 2.5,
                };
                // `edge_points` runs the AVX2 copy where the CPU has it; `edge_points_impl`
                // called directly is the baseline build.
                let (chosen, baseline) =
                    (edge_points(&img, &g, &p), edge_points_impl(&img, &g, &p));
                assert_eq!(chosen.len(), baseline.len());
                assert!(!baseline.is_empty());
                for (x, y) in chosen.iter().zip(&baseline) {
                    assert!((x[0] - y[0]).abs() <= 1e-9 && (x[1] - y[1]).abs() <= 1e-9);
                }
                cases += 1;
            }
        }
        assert_eq!(cases, 6);
    }

    /// A vertical blurred step edge at u = x0 with an analytic (erf-free, linear-ramp)
    /// profile: level 20 for u < x0 - 1, 220 for u > x0 + 1, linear in between.
    #[test]
    fn edge_of_a_linear_ramp_is_its_midpoint() {
        let (w, h) = (200, 200);
        let cu = 100.0;
        let cv = 100.0;
        let r0 = 50.3;
        // Radial ramp: the grey level is a function of the distance to the centre.
        let data: Vec<u16> = (0..w * h)
            .map(|i| {
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                let r = (u - cu).hypot(v - cv);
                let x = ((r - r0) / 4.0 + 0.5).clamp(0.0, 1.0);
                (20.0 + 200.0 * x).round() as u16
            })
            .collect();
        let img = GreyImage::new(w, h, BitDepth::Eight, data).unwrap();
        let e = Ellipse::new(101.0, 99.0, 52.0, 49.0, 0.0).unwrap();
        let pts = edge_points(
            &img,
            &e,
            &SubpixelParams {
                spacing_px: 1.0,
                search_px: 6.0,
                window_px: 3.0,
            },
        );
        assert!(pts.len() > 300);
        let mean_r = pts
            .iter()
            .map(|p| (p[0] - cu).hypot(p[1] - cv))
            .sum::<f64>()
            / pts.len() as f64;
        assert!((mean_r - r0).abs() < 0.05, "{mean_r}");
    }
}
